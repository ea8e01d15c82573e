"""Independent re-check of solved legs (issue 2, item 6).

Nothing here reuses the solver's constraint code (no mission.legs.residuals, .transcription or .guess):
the dynamics come from the SDF's MultibodyPlant (its mass matrix), integrated here with a fixed-step
RK4 under first-order-hold inputs, and every constraint of docs/method.md section 2 is re-evaluated from the
leg's knots with formulas written out below.

Tolerances and why:
- dynamics: Hermite-Simpson with first-order-hold inputs is EXACT for this plant (a double
  integrator with a constant mass matrix: on each interval the acceleration is linear, v quadratic
  and q cubic, which Simpson's rule and the Hermite midpoint reproduce exactly), and RK4 integrates
  such polynomials exactly too. So integrated and knot states differ only by how well IPOPT met the
  defect rows (linear equalities, met to round-off: measured 1e-14) and by round-off. 1e-5 m, rad,
  m/s is 10 x IPOPT's constraint tolerance of 1e-6, while a 1 % error in the mass or in the knot
  times shows up as more than 1e-3;
- clearance: on the knots' cubic Hermite path 50 points per interval, >= keep-out radius - 1e-6 m
  (the solver's constraint tolerance); on the integrated path, within the dynamics tolerance;
- cone at knots with t >= 0.7 TOA: <= 4 deg + 1e-3 deg; capture distance within 1e-4 m; zero
  arrival velocity within 1e-9; bounds within 1e-6; cost within 1e-6 relative.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mission.legs import active_set, integration
from mission.legs.capture_room import check_capture_room
from mission.legs.solver import TransferSolver
from mission.scenario.loading import load_scenario
from mission.scenario.types import Bounds, Obstacle, Task
from mission.vehicles.registry import make_vehicle

SUBSTEPS = 20  # RK4 steps per knot interval
FINE = 50  # clearance points per interval
TOL_Q = np.array([1e-5, 1e-5, 1e-5])  # [m, m, rad]
TOL_V = 1e-5  # [m/s, rad/s]
TOL_CONSTRAINT = 1e-6


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("table1")


@pytest.fixture(scope="module")
def solver(scenario):
    return TransferSolver(scenario)


@pytest.fixture(scope="module")
def mass_matrix(scenario):
    vehicle = make_vehicle(scenario)
    plant, context = vehicle.make_transfer_plant()
    index = vehicle.plant_indices(plant)  # the base block: the arm is locked stowed
    return plant.CalcMassMatrix(context)[np.ix_(index, index)]


@pytest.fixture(scope="module")
def start_legs(scenario, solver):
    x0 = solver.start_state()
    return {m: solver.solve(x0, scenario.task(m).position) for m in scenario.task_ids}


# --- the independent check --------------------------------------------------------------------
def integrate_foh(mass_matrix, t, x0, u, substeps=SUBSTEPS):
    """RK4 of x' = [v, M^-1 u(t)], u linear between knots (the independent checker's integrator,
    mission.legs.check), `substeps` steps per interval. Returns the knot states (N, 6) and the
    states at every step (S, 6)."""
    M_inv = np.linalg.inv(mass_matrix)
    step = float(np.diff(t).min()) / substeps
    samples, _, states, _ = integration.integrate_foh(
        lambda x, force: np.concatenate([x[3:], M_inv @ force]), t, x0, u, step
    )
    return samples, states


def hermite_path(t, q, v, points=FINE):
    """Positions (N-1, points + 1, 2) on the cubic Hermite of (p, v) between knots (the
    independent checker's own, mission.legs.check, shared by the planar and spatial checks)."""
    return integration.hermite_path(t, q[:, :2], v[:, :2], points)


def keep_out(scenario):
    return [(np.array(o.center), scenario.keep_out_radius(o)) for o in scenario.obstacles]


def check_leg(scenario, mass_matrix, leg, x0, target) -> list[str]:
    """Every violated requirement of docs/method.md section 2, as messages (empty: the leg passes)."""
    failures = []
    t, q, v, u = leg.t, leg.q, leg.v, leg.u
    x = np.hstack([q, v])
    target = np.asarray(target, float)
    b, cap = scenario.bounds, scenario.capture
    if not np.allclose(x[0], x0, rtol=0, atol=1e-12):
        failures.append(f"start state {x[0]} != {x0}")
    # Dynamics: integrate from the first knot with first-order-hold inputs.
    integrated, path = integrate_foh(mass_matrix, t, x[0], u)
    dq = np.abs(integrated[:, :3] - q).max(axis=0)
    dv = np.abs(integrated[:, 3:] - v).max()
    if np.any(dq > TOL_Q) or dv > TOL_V:
        failures.append(f"dynamics: integrated vs knots differ by q {dq}, v {dv:.2e}")
    # Obstacle clearance between knots, on the Hermite path and on the integrated path.
    for j, (center, radius) in enumerate(keep_out(scenario)):
        fine = np.linalg.norm(hermite_path(t, q, v) - center, axis=-1).min()
        if fine < radius - TOL_CONSTRAINT:
            failures.append(f"obstacle {j}: Hermite path at {fine:.6f} m < {radius:.6f} m")
        flown = np.linalg.norm(path[..., :2] - center, axis=-1).min()
        if flown < radius - TOL_Q[0]:
            failures.append(f"obstacle {j}: integrated path at {flown:.6f} m < {radius:.6f} m")
    # Line of sight r_ct from the mount at r_c along body +x; cone over the final approach.
    c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
    axis = np.stack([c, s], axis=1)
    r_ct = target - (q[:, :2] + scenario.spacecraft.mount_offset * axis)
    distance = np.linalg.norm(r_ct, axis=1)
    angle = np.degrees(np.arccos(np.clip(np.sum(axis * r_ct, 1) / distance, -1, 1)))
    final = t >= (1 - cap.final_approach_fraction) * t[-1] - 1e-12
    if angle[final].max() > cap.cone_half_angle_deg + 1e-3:
        failures.append(f"cone: {angle[final].max():.4f} deg > {cap.cone_half_angle_deg} deg")
    if abs(distance[-1] - cap.distance) > 1e-4:
        failures.append(f"capture distance {distance[-1]:.6f} m != {cap.distance} m")
    if np.abs(v[-1]).max() > 1e-9:
        failures.append(f"arrival velocity {v[-1]}")
    # Bounds at the knots.
    limits_u = np.array([b.force, b.force, b.torque])
    limits_v = np.array([b.speed, b.speed, b.angular_rate])
    if np.any(np.abs(u) > limits_u + TOL_CONSTRAINT):
        failures.append(f"input bound: max |u| {np.abs(u).max(0)}")
    if np.any(np.abs(v) > limits_v + TOL_CONSTRAINT):
        failures.append(f"velocity bound: max |v| {np.abs(v).max(0)}")
    r = scenario.spacecraft.body_radius
    (x_lo, x_hi), (y_lo, y_hi) = scenario.workspace.x, scenario.workspace.y
    if not (
        np.all(q[:, 0] >= x_lo + r - 1e-9)
        and np.all(q[:, 0] <= x_hi - r + 1e-9)
        and np.all(q[:, 1] >= y_lo + r - 1e-9)
        and np.all(q[:, 1] <= y_hi - r + 1e-9)
    ):
        failures.append("workspace bound")
    # Duration, reward, cost (exact integral of u'u under first-order hold, plus w_T T).
    if not b.duration[0] - 1e-9 <= leg.toa <= b.duration[1] + 1e-9 or leg.toa != t[-1]:
        failures.append(f"TOA {leg.toa} outside {b.duration} or != t[-1]")
    reward = scenario.reward.R * math.exp(-scenario.reward.alpha * leg.toa)
    if not math.isclose(leg.reward, reward, rel_tol=1e-12):
        failures.append(f"reward {leg.reward} != {reward}")
    h = np.diff(t)
    energy = np.sum(
        h / 3 * (np.sum(u[:-1] ** 2, 1) + np.sum(u[:-1] * u[1:], 1) + np.sum(u[1:] ** 2, 1))
    )
    cost = energy + scenario.cost.time_weight * t[-1]
    if not math.isclose(leg.cost, cost, rel_tol=1e-6):
        failures.append(f"cost {leg.cost} != exact FOH integral {cost}")
    return failures


# --- tests ------------------------------------------------------------------------------------
def test_the_check_catches_a_wrong_leg(scenario, solver, mass_matrix, start_legs):
    """The check is not vacuous: perturbed legs fail it."""
    leg = start_legs[3]
    x0 = solver.start_state()
    target = scenario.task(3).position
    assert check_leg(scenario, mass_matrix, leg, x0, target) == []
    heavier = mass_matrix * 1.01
    assert any("dynamics" in f for f in check_leg(scenario, heavier, leg, x0, target))
    late = dataclasses.replace(leg, t=leg.t * 1.01, toa=leg.toa * 1.01)
    assert check_leg(scenario, mass_matrix, late, x0, target)
    turned = dataclasses.replace(leg, q=leg.q + np.array([0.0, 0.0, 0.1]))
    assert any("cone" in f for f in check_leg(scenario, mass_matrix, turned, x0, target))


@pytest.mark.parametrize("task_id", range(1, 11))
def test_start_legs_succeed_and_pass_the_independent_check(
    scenario, solver, mass_matrix, start_legs, task_id
):
    leg = start_legs[task_id]
    assert leg.success, leg.status
    assert leg.q.shape[1] == 3 and leg.u.shape == leg.v.shape == leg.q.shape
    assert len(leg.t) == scenario.solver.knots and leg.refinements == 0  # exact: none needed
    assert leg.check["passed"] and leg.check["position_error"] < 1e-9
    failures = check_leg(
        scenario, mass_matrix, leg, solver.start_state(), scenario.task(task_id).position
    )
    assert failures == []


def test_chain_0_5_3_starts_each_leg_at_the_previous_arrival(
    scenario, solver, mass_matrix, start_legs
):
    first = start_legs[5]
    second = solver.solve(first.arrival_state, scenario.task(3).position)
    assert second.success, second.status
    assert np.array_equal(second.start_state, first.arrival_state)
    assert (
        check_leg(scenario, mass_matrix, second, first.arrival_state, scenario.task(3).position)
        == []
    )


def test_warm_start_from_a_nearby_leg_to_the_same_target(scenario, solver, mass_matrix, start_legs):
    """A solved leg moved to a nearby start: the warm attempt is the one accepted, it passes the
    check, and it reaches the cold solve's cost."""
    start = solver.start_state() + np.array([0.03, -0.02, 0.1, 0.0, 0.0, 0.0])
    target = scenario.task(3).position
    leg = solver.solve(start, target, warm_start=start_legs[3])
    assert leg.success and leg.guess == "warm", leg.status
    assert check_leg(scenario, mass_matrix, leg, start, target) == []
    cold = solver.solve(start, target)
    assert cold.guess == "cold"
    assert leg.cost == pytest.approx(cold.cost, rel=5e-3)
    assert leg.iterations < cold.iterations


def test_same_leg_twice_gives_identical_results(scenario, solver):
    x0 = solver.start_state()
    a = solver.solve(x0, scenario.task(7).position)
    b = solver.solve(x0, scenario.task(7).position)
    for name in ("t", "q", "v", "u"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.cost, a.toa, a.status, a.iterations) == (b.cost, b.toa, b.status, b.iterations)


def recording_additions(solver, monkeypatch) -> list:
    """The items the lazy active set adds in `solver`'s solves, as it adds them."""
    added = []
    violated = solver.active_set.violated

    def record(*args):
        items = violated(*args)
        added.extend(items)
        return items

    monkeypatch.setattr(solver.active_set, "violated", record)
    return added


def test_lazily_added_constraints_still_hold(scenario, mass_matrix, monkeypatch):
    """With no obstacle or bound in the first program, the re-solves must add what binds."""
    monkeypatch.setattr(active_set, "PRUNE_BAND", -math.inf)
    monkeypatch.setattr(active_set, "BOUND_SHARE", math.inf)
    solver = TransferSolver(scenario)
    added = recording_additions(solver, monkeypatch)
    x0 = solver.start_state()
    for task_id in (1, 2):  # unconstrained, they cross obstacle 0 (task 1) and 1 (task 2)
        leg = solver.solve(x0, scenario.task(task_id).position)
        assert leg.success, leg.status
        assert check_leg(scenario, mass_matrix, leg, x0, scenario.task(task_id).position) == []
    assert ("obstacle", 0) in added and ("obstacle", 1) in added


def test_a_bound_the_path_crosses_between_knots_is_added_there(scenario, monkeypatch):
    """A short turn at the rate bound (0.5 rad/s), from an arrival near task 4 at rest to task 1:
    its knots held the bound while the cubic between two of them turned at 0.505 rad/s, and the
    plant flew that. The re-solve adds a bound sample on the rate (state row 5) where the path
    crossed, and the leg passes the check (rate included) without a refinement."""
    solver = TransferSolver(scenario)
    added = recording_additions(solver, monkeypatch)
    x0 = np.array([1.156525523, 0.912266778, -4.860324162, 0.0, 0.0, 0.0])
    leg = solver.solve(x0, scenario.task(1).position)
    assert leg.success and leg.check["passed"] and leg.refinements == 0, leg.status
    rows = {item[3] for item in added if item[0] == "bound"}
    assert rows == {5}, added
    assert np.abs(leg.v[:, 2]).max() <= scenario.bounds.angular_rate + 1e-6


def test_a_wall_the_path_crosses_between_knots_is_held_there(scenario, monkeypatch):
    """A start 0.26 m from the x wall (x >= -3 + 0.15 m) drifting towards it at 0.11 m/s, to task
    5: the knots kept inside while the cubic between two of them went 1.4 mm beyond. The re-solve
    adds a bound sample on x (state row 0), and the leg passes the check without a refinement."""
    solver = TransferSolver(scenario)
    added = recording_additions(solver, monkeypatch)
    x0 = np.array([-2.443576101, -0.575165082, 4.165795946, -0.110627802, -0.054600438, -0.5])
    leg = solver.solve(x0, scenario.task(5).position)
    assert leg.success and leg.check["passed"] and leg.refinements == 0, leg.status
    assert 0 in {item[3] for item in added if item[0] == "bound"}, added
    wall = scenario.workspace.x[0] + scenario.spacecraft.body_radius
    assert leg.q[:, 0].min() >= wall - 1e-6


def test_a_bound_sample_is_the_worst_fraction_of_its_interval(scenario, solver):
    """Of a path's states between the nodes (intervals, fractions, rows), the bound samples are
    the worst fraction of each interval and row beyond its bound by more than constraint_tol;
    a row without a bound (the planar heading) and an excess within the tolerance add none."""
    active, tol = solver.active_set, scenario.solver.constraint_tol
    taus = active_set.INNER_TAUS
    upper = active.vehicle.state_bounds()[1]
    states = np.zeros((3, len(taus), 6))
    states[1, 10, 4] = upper[4] + 1e-3  # v_y over its bound at fraction taus[10] of interval 1
    states[1, 12, 4] = upper[4] + 5e-4  # over by less in the same interval: no second sample
    states[2, 5, 1] = upper[1] + 0.5 * tol  # y within the tolerance
    states[0, :, 2] = 1e6  # the heading is unbounded
    assert active._bounds_between_nodes(states, tol) == {("bound", 1, float(taus[10]), 4)}


def test_target_out_of_reach_within_the_duration_bound_fails_cleanly(scenario):
    short = scenario.replace(bounds=Bounds(duration=[1.0, 3.0]))
    solver = TransferSolver(short)
    leg = solver.solve(solver.start_state(), short.task(1).position)  # 2.9 m away, 0.2 m/s
    assert not leg.success
    assert isinstance(leg.status, str) and leg.status
    assert leg.reward == 0.0


def walled_in(scenario, task_position):
    """Six obstacles 0.51 m around (0, 0), keep-out radius 0.5 m: every capture pose (0.25 m from
    it) is inside one of them; the scenario's one task at `task_position`."""
    centre = np.array([0.0, 0.0])
    ring = [
        Obstacle(center=(centre + 0.51 * np.array([math.cos(a), math.sin(a)])).tolist(), radius=0.3)
        for a in np.radians(np.arange(0, 360, 60))
    ]
    return scenario.replace(
        tasks=[Task(id=1, position=list(task_position))],
        obstacles=ring,
        planner=dataclasses.replace(scenario.planner, order=1),
    )


def test_walled_in_target_fails_cleanly(scenario):
    solver = TransferSolver(walled_in(scenario, [-1.7, -0.8]))  # its task has room
    leg = solver.solve(solver.start_state(), np.array([0.0, 0.0]))  # this point has none
    assert not leg.success
    assert isinstance(leg.status, str) and leg.status


def test_a_task_without_room_for_a_capture_pose_is_named_before_any_solve(scenario):
    """Every leg to it would end infeasible after all its attempts (seconds each): the planner
    says so when it is made; the solver itself takes any target."""
    from mission.errors import ScenarioError
    from mission.planning.planner import MissionPlanner

    walled = walled_in(scenario, [0.0, 0.0])
    vehicle = make_vehicle(walled)
    check_capture_room(walled, vehicle, [])  # no task asked for
    for check in (
        lambda: check_capture_room(walled, vehicle),
        lambda: MissionPlanner(walled, progress=False),
    ):
        with pytest.raises(ScenarioError) as raised:
            check()
        assert str(raised.value).startswith(
            "tasks[0].position [0.0, 0.0] (task 1) has no room for a capture pose: 0.250 m "
            "short of it (spacecraft.mount_offset + capture.distance), in every direction the "
            "planar vehicle can capture along"
        )


def test_a_spatial_task_without_room_for_a_capture_pose_is_named():
    """Six small spheres 0.65 m around the task on its axes: their keep-outs (0.59 m) swallow
    every capture pose 0.60 m from it, in every direction (the nearest axis is at most 54.7 deg
    away); five of them leave room."""
    from mission.errors import ScenarioError

    debris3d = load_scenario("debris3d")
    task = Task(id=1, position=[0.0, 0.0, 0.0])
    ring = [
        Obstacle(center=(0.65 * d).tolist(), radius=0.09)
        for d in np.vstack([np.eye(3), -np.eye(3)])
    ]

    def around(obstacles):
        return debris3d.replace(obstacles=obstacles, tasks=[task], planner={"order": 1})

    check_capture_room(around(ring[1:]), make_vehicle(debris3d))  # no sphere on +x: room there
    with pytest.raises(
        ScenarioError, match=r"tasks\[0\].position \[0.0, 0.0, 0.0\] \(task 1\) has no"
    ):
        check_capture_room(around(ring), make_vehicle(debris3d))


def test_a_start_inside_the_clearance_inflation_band_still_solves(scenario, mass_matrix):
    """The start 0.2 mm outside a keep-out (valid), closer than `solver.clearance_inflation` (1 mm)
    added at the clearance samples: the geometry of a random layout whose first leg was
    Local_infeasibility while the samples next to the start asked for the inflated radius."""
    obstacle = Obstacle(center=[0.710, -0.414], radius=0.133)
    keep_out = scenario.keep_out_radius(obstacle)
    start = np.array([0.710, -0.414]) + (keep_out + 2e-4) * np.array([0.888, -0.459]) / np.hypot(
        0.888, 0.459
    )
    near = scenario.replace(
        start=dataclasses.replace(scenario.start, position=start.tolist(), attitude=0.0),
        tasks=[Task(id=1, position=[1.461, -0.848])],
        obstacles=[obstacle],
        planner=dataclasses.replace(scenario.planner, order=1),
    )
    solver = TransferSolver(near)
    x0 = solver.start_state()
    leg = solver.solve(x0, near.task(1).position)
    assert leg.success, leg.status
    assert check_leg(near, mass_matrix, leg, x0, near.task(1).position) == []


class _ImportRecorder:
    """A meta-path finder that records every module looked up and finds none itself."""

    def __init__(self):
        self.names: list[str] = []

    def find_spec(self, name, path=None, target=None):
        self.names.append(name)
        return None


@pytest.mark.parametrize("transcription", ["hermite_simpson", "radau"])
def test_building_a_leg_program_looks_up_no_module(scenario, transcription):
    """Every matrix reaches pydrake in the layout its dense overloads take as they are
    (`transcriptions.base.column_major`): otherwise pybind11 tries the sparse overload first and
    imports scipy (not installed) at each such binding, searching the whole import path."""
    import sys

    chosen = dataclasses.replace(
        scenario, solver=dataclasses.replace(scenario.solver, transcription=transcription)
    )
    solver = TransferSolver(chosen)
    x0, target = solver.start_state(), np.asarray(chosen.task(5).position, float)
    everything = frozenset(
        [("obstacle", j) for j in range(len(solver.circles))]
        + [(kind, i) for kind in ("v", "u") for i in range(solver.vehicle.num_positions)]
    )
    mesh = solver.transcription.initial_mesh(chosen.solver)
    solver.programs.build(x0, target, 30.0, everything, mesh)  # any first-use imports
    recorder = _ImportRecorder()
    sys.meta_path.insert(0, recorder)
    try:
        leg = solver.programs.build(x0, target, 30.0, everything, mesh)
    finally:
        sys.meta_path.remove(recorder)
    assert len(leg.prog.GetAllConstraints()) > 100  # the families are all there
    assert recorder.names == []


@pytest.mark.parametrize(
    "start, target, message",
    [
        ([math.nan] * 6, [0.5, 0.5], "x0: expected a finite state"),
        (None, [math.nan, 0.0], "target: expected a finite point of 2 coordinates"),
        (None, [0.5, 0.5, 0.5], "target: expected a finite point of 2 coordinates"),
        ([0.0, 0.0], [0.5, 0.5], "x0: expected a finite state .q, v. of 6 numbers"),
    ],
)
def test_a_start_or_target_that_is_no_state_or_point_is_a_value_error(
    solver, start, target, message
):
    """Not a Drake assertion that aborts the process (SystemExit in a notebook)."""
    with pytest.raises(ValueError, match=message):
        solver.solve(solver.start_state() if start is None else start, target)


def test_a_leg_on_the_iteration_limit_reports_it_without_drakes_hint(scenario, caplog):
    """The leg carries IPOPT's status; Drake's warning at each such solve (a hint about unbounded
    variables, which a leg has none of) is not printed as well."""
    capped = scenario.replace(solver=dataclasses.replace(scenario.solver, max_iter=3, attempts=1))
    solver = TransferSolver(capped)
    with caplog.at_level("WARNING"):
        leg = solver.solve(solver.start_state(), capped.task(1).position)
    assert not leg.success
    assert leg.status == "Max_iteration_exceeded", leg.status
    assert not [r for r in caplog.records if "maximum iteration limit" in r.getMessage()]
