"""The held base (arm.base "held", docs/method.md 11.3): the base force that cancels the arm's
reaction, and the check that the thrusters can give it.

With the thrusters holding the base while the arm moves, the base force that keeps the base's
acceleration at zero while the arm accelerates by a is the first row of the equations of motion,

    u_react = M_ba a + C_b(q, v) - C_b(q, [v_b; 0]),

less the bias the base has without the arm's motion (which a transfer's feed-forward already
holds, and which is zero at rest). Its forces and torques scale as 1 / T^2 for a motion of
duration T (the accelerations, and the rates squared), so one peak over the reach gives the stow's
(the reach reversed) and the duration that fits.
"""

from __future__ import annotations

import math

import numpy as np

from mission.errors import ScenarioError
from mission.vehicles.joint_motion import JointMotion

REACTION_SAMPLES = 41  # points of the reach at which the reaction is checked


def reaction_force(plant, context, state, base, arm, accelerations) -> np.ndarray:
    """u_react at the base's velocity indices `base` (in their order) for the plant `state`
    ([q, v]) and the arm's accelerations at its indices `arm`; `context` is overwritten."""
    state = np.asarray(state, float)
    nq = plant.num_positions()
    plant.SetPositionsAndVelocities(context, state)
    M, bias = plant.CalcMassMatrix(context), plant.CalcBiasTerm(context)
    still = state[nq:].copy()
    still[arm] = 0.0  # the base's own motion, the arm's rates taken out (the positions stay)
    plant.SetVelocities(context, still)
    bias_still = plant.CalcBiasTerm(context)
    return M[np.ix_(base, arm)] @ accelerations + bias[base] - bias_still[base]


def check_held_reaction(planner) -> None:
    """arm.base "held": raises ScenarioError naming arm.reach_time or arm.stow_time (the shorter)
    when the thrusters cannot cancel the arm's reaction over the reach to the canonical grasp or
    the stow back: its peak, sampled along the minimum-jerk motion, beyond the vehicle's input
    bounds. Saturated, the base would no longer be held where the reach is planned for. The
    corrective reaches (arm.correction_time) move the arm by the base's drift only."""
    settings = planner.settings
    if not planner.base_held:
        return
    plant, context = planner.plant, planner.context
    positions = plant.GetPositions(context).copy()  # base at the origin, stowed
    # the canonical grasp the planner found once (`canonical_grasps`: the shortest reach first)
    motion = JointMotion(positions[planner.arm_index], planner.seeds[0], settings.reach_time)
    peak = np.zeros(len(planner.base_index))
    for tau in np.linspace(0.0, motion.duration, REACTION_SAMPLES):
        angles, rates, accelerations = motion.at(tau)
        q, v = positions.copy(), np.zeros(plant.num_velocities())
        q[planner.arm_index], v[planner.arm_index] = angles, rates
        state = np.concatenate([q, v])
        force = reaction_force(
            plant, context, state, planner.base_index, planner.arm_index, accelerations
        )
        peak = np.maximum(peak, np.abs(force))
    plant.SetPositionsAndVelocities(context, np.concatenate([positions, np.zeros(len(v))]))
    field, duration = min(
        ("arm.reach_time", settings.reach_time),
        ("arm.stow_time", settings.stow_time),
        key=lambda item: item[1],
    )
    needed = peak * (settings.reach_time / duration) ** 2
    _refuse_beyond_bounds(planner.vehicle, needed, field, duration)


def _refuse_beyond_bounds(vehicle, needed: np.ndarray, field: str, duration: float) -> None:
    _, upper = vehicle.input_bounds()
    worst = int(np.argmax(needed / upper))
    if needed[worst] <= upper[worst]:
        return
    torque = worst in vehicle.attitude_indices
    unit, bound = ("N m", "bounds.torque") if torque else ("N", "bounds.force")
    motion = "reach" if field == "arm.reach_time" else "stow"
    raise ScenarioError(
        f"{field}: with arm.base held the thrusters cancel the arm's reaction, which over a "
        f"{duration:g} s {motion} needs {needed[worst]:.3g} {unit} "
        f"({'a torque' if torque else 'a force'}), above {bound} = {upper[worst]:g} {unit}: "
        f"a {motion} of at least {duration * math.sqrt(needed[worst] / upper[worst]):.1f} s "
        f"fits (or fly arm.base floating)"
    )
