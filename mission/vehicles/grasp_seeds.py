"""The canonical grasps that seed every grasp IK, and the check that the arm reaches as far as a
capture may leave the target (docs/method.md, sections 11.2 and 12.3): functions of a
`mission.vehicles.grasp.GraspPlanner`, run once when it is made.
"""

from __future__ import annotations

import math

import numpy as np

from mission.errors import ScenarioError

AXIS_TOL = math.radians(0.5)  # the planar arm's axis constraint (the cost takes it to ~0)

SEED_SAMPLES = 1000  # arm configurations sampled within the joint limits (the same every time)
SEED_CANDIDATES = 6  # samples near the canonical point that an IK starts from ...
SEED_SPREAD = 1.0  # [rad] ... each this far from the others in some joint (other elbow branches)
MAX_SEEDS = 3  # distinct canonical grasps kept as seeds, the shortest reach from stowed first
DISTINCT = 0.2  # [rad] grasps closer than this in every joint are one


def canonical_grasps(planner) -> tuple[list[np.ndarray], bool]:
    """The grasps of the canonical capture point and whether the gripper axis can lie along
    the line of sight there (then `solve` constrains it to AXIS_TOL).

    The canonical point is p_BT = p_BM + d_cap x_B, where the capture pose puts every target.
    With the base at the origin and the arm free, SEED_SAMPLES arm configurations are drawn
    within the joint limits (a fixed seed; unlimited joints within +-pi); from SEED_CANDIDATES
    of them whose tool point is near it, an IK puts the tool on the point (no axis term: fast);
    from each distinct reach (SEED_SPREAD apart, at most MAX_SEEDS, nearest the stowed angles
    first: the shortest reach) the full IK, with the axis cost, gives a grasp. When the best grasp
    aligns the axis to AXIS_TOL, the aligned ones are kept and `solve` constrains the axis.

    Raises:
        ScenarioError: naming capture.distance, when the arm reaches no grasp of that point.
    """
    positions = planner.plant.GetPositions(planner.context).copy()  # base at the origin, stowed
    p_WT = planner.canonical_point(positions)
    candidates = _nearest_samples(planner, positions, p_WT)
    u = planner.line_of_sight(positions, p_WT)
    reaches = [planner.solve_from(positions, p_WT, u, c, axis=False) for c in candidates]
    reaches = [reach for reach in reaches if reach.success]
    reaches = _distinct(planner, reaches, SEED_SPREAD)[:MAX_SEEDS]
    grasps = [planner.solve_from(positions, p_WT, u, reach.joints) for reach in reaches]
    planner.plant.SetPositions(planner.context, positions)  # as prepare_context left it
    grasps = [grasp for grasp in grasps if grasp.success]
    if not grasps:
        raise ScenarioError(
            f"capture.distance: the arm of {planner.vehicle.model.name} reaches no grasp of the "
            f"point {planner.vehicle.capture_distance} m in front of its mount (IK from "
            f"{len(candidates)} sampled configurations)"
        )
    attainable = min(grasp.axis_angle for grasp in grasps) <= AXIS_TOL
    if attainable:
        grasps = [grasp for grasp in grasps if grasp.axis_angle <= AXIS_TOL]
    return [grasp.joints for grasp in _distinct(planner, grasps, DISTINCT)], attainable


def check_reach(planner, capture_distance_tol: float, capture_angle: float = 0.0) -> None:
    """Raises ScenarioError unless the arm grasps the targets where a capture may leave them:
    d_cap + `capture_distance_tol` from the mount (simulation.capture_distance_tol), straight
    ahead and `capture_angle` off the line of sight to each side (capture_angle [rad]: the
    cone's half angle + simulation.capture_angle_tol_deg; sideways in the plane for the planar
    vehicle, along body y and z for the spatial one). An arm that reaches d_cap only at full
    stretch, or only straight ahead (a user's arm of two pitch joints), would miss such captures
    and regrasp until the mission fails."""
    positions = planner.plant.GetPositions(planner.context).copy()  # base at the origin, stowed
    p_WT = planner.canonical_point(positions)
    distance = planner.vehicle.capture_distance
    reach = distance + capture_distance_tol
    name = planner.vehicle.model.name
    u = planner.line_of_sight(positions, p_WT)  # body x: the base is unturned
    p_WM = p_WT - distance * u
    misses = (
        f"the arm of {name} grasps the point {distance:g} m in front of its mount but not "
        f"{reach:g} m"
    )
    if capture_distance_tol > 0.0:
        _refuse_a_miss(
            planner,
            positions,
            p_WM + reach * u,
            f"capture.distance: {misses} (d_cap + simulation.capture_distance_tol, where a "
            f"capture may leave it",
            "shorten capture.distance or give the arm more reach",
        )
    if capture_angle <= 0.0:
        return
    for axis in range(1, planner.vehicle.position_dims):  # body y (and z)
        for sign in (1.0, -1.0):
            side = np.zeros(3)
            side[axis] = sign
            _refuse_a_miss(
                planner,
                positions,
                p_WM + reach * (math.cos(capture_angle) * u + math.sin(capture_angle) * side),
                f"capture.cone_half_angle_deg: {misses} away "
                f"{math.degrees(capture_angle):.1f} deg to its {'+-'[sign < 0]}{'xyz'[axis]} side "
                f"(d_cap + simulation.capture_distance_tol, at the cone's half angle + "
                f"simulation.capture_angle_tol_deg: where a capture may leave it",
                "narrow the cone or give the arm a joint that moves the tool sideways",
            )


def _refuse_a_miss(planner, positions, p_WT, message: str, remedy: str) -> None:
    """Raises ScenarioError(message ...: remedy) unless the arm grasps p_WT from `positions`."""
    grasp = planner.solve(positions, p_WT)
    planner.plant.SetPositions(planner.context, positions)  # as prepare_context left it
    if not grasp.success:
        miss = (
            f"; the closest IK leaves the tool {grasp.tool_error * 1e3:.1f} mm from it"
            if math.isfinite(grasp.tool_error)
            else ""
        )
        raise ScenarioError(f"{message}{miss}): {remedy}")


def _distinct(planner, solutions: list, spread: float) -> list:
    """`solutions` nearest the stowed angles first, without those within `spread` [rad] (in
    every joint) of one kept before."""
    stowed = np.asarray(planner.vehicle.stowed_joints, float)
    kept = []
    for solution in sorted(solutions, key=lambda s: float(np.linalg.norm(s.joints - stowed))):
        if all(np.abs(solution.joints - other.joints).max() > spread for other in kept):
            kept.append(solution)
    return kept


def _nearest_samples(planner, positions, p_WT) -> list[np.ndarray]:
    """SEED_CANDIDATES sampled arm configurations whose tool point is near p_WT: the nearest,
    then the next nearest at least SEED_SPREAD from those chosen in some joint."""
    lower = np.clip(planner.plant.GetPositionLowerLimits()[planner.arm_index], -math.pi, math.pi)
    upper = np.clip(planner.plant.GetPositionUpperLimits()[planner.arm_index], -math.pi, math.pi)
    samples = np.random.default_rng(0).uniform(lower, upper, (SEED_SAMPLES, len(lower)))
    dims = planner.vehicle.position_dims
    sample_positions = positions.copy()
    distances = np.empty(SEED_SAMPLES)
    for k, arm in enumerate(samples):
        sample_positions[planner.arm_index] = arm
        offset = p_WT - planner.tool_pose(sample_positions).translation()
        distances[k] = float(np.linalg.norm(offset[:dims]))
    chosen: list[np.ndarray] = []
    for k in np.argsort(distances, kind="stable"):
        if all(np.abs(samples[k] - other).max() > SEED_SPREAD for other in chosen):
            chosen.append(samples[k])
        if len(chosen) == SEED_CANDIDATES:
            break
    return chosen
