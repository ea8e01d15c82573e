"""One arm capture close up: joint angles, the base's drift, and the momentum of base + arm.

    fig = plot_capture(result, scenario)            # the first arm capture
    fig = plot_capture(result, scenario, task=7)

From the logged plant states of a `SimulationResult` (capture="arm") over the capture phase of one
task (reach -> grasp -> stow, the base floating free): the arm's joint angles with the reach, grasp
and stow marked; the base's displacement [mm] and rotation [deg] from where the reach began (the
arm's reaction); and the components of the total momentum of base + arm about the world origin
that a free-floating base conserves (`vehicle.free_momentum_indices`: planar h_z, l_x, l_y, the
air bearing carrying the rest; spatial all six), which stay at their values while the thrusters
are off (docs/method.md, section 11).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from diagrams.arm_logic import base_displacement
from diagrams.sim_report import check_result_of
from mission.vehicles.registry import make_vehicle

# Drake's SpatialMomentum coefficients: angular about the point, then linear.
MOMENTUM_NAMES = ("h_x [kg m^2/s]", "h_y [kg m^2/s]", "h_z [kg m^2/s]", "l_x [kg m/s]",
                  "l_y [kg m/s]", "l_z [kg m/s]")  # fmt: skip


def capture_window(result, task: int | None = None):
    """The arm record of `task` (the first capture when None) and the log samples of its phase."""
    if not result.arm_captures:
        raise ValueError("the result has no arm captures (simulate with capture='arm')")
    records = {record.task: record for record in result.arm_captures}
    if task is None:
        record = result.arm_captures[0]
    elif task in records:
        record = records[task]
    else:
        raise ValueError(f"task {task}: no arm capture (captured: {sorted(records)})")
    t = result.logs.t
    window = (t >= record.start_time) & (t <= record.end_time)
    return record, window


def capture_signals(result, scenario, task: int | None = None) -> dict:
    """Time series of one capture phase: t [s], joints [rad] (N, na), base drift [m] (N,),
    base turn [rad] (N,), and `momentum` (N, k): the conserved components of the spatial
    momentum about the world origin (`momentum_names` names them; kg m^2/s and kg m/s)."""
    check_result_of(result, scenario)
    record, window = capture_window(result, task)
    vehicle = make_vehicle(scenario)
    plant = MultibodyPlant(time_step=0.0)
    vehicle.add_model(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    vehicle.prepare_context(plant, context, lock_arm=False)
    base = plant.GetBodyByName(vehicle.body_name)
    arm = np.asarray(vehicle.arm_indices(plant), int)

    states = result.logs.plant_state[window]
    conserved = list(vehicle.free_momentum_indices)
    poses, momenta = [], []
    for x in states:
        plant.SetPositionsAndVelocities(context, x)
        X_WB = plant.EvalBodyPoseInWorld(context, base)
        poses.append((X_WB.translation(), X_WB.rotation().matrix()))
        momentum = plant.CalcSpatialMomentumInWorldAboutPoint(context, np.zeros(3))
        momenta.append(momentum.get_coeffs()[conserved])
    drift, turn = np.array([base_displacement(poses[0], pose) for pose in poses]).T
    return {
        "record": record,
        "t": result.logs.t[window],
        "joints": states[:, arm],
        "drift": drift,
        "turn": turn,
        "momentum": np.array(momenta).reshape(len(states), len(conserved)),
        "momentum_names": [MOMENTUM_NAMES[i] for i in conserved],
    }


def plot_capture(result, scenario, task: int | None = None):
    """Three panels of one capture phase (see the module); returns the matplotlib Figure."""
    import matplotlib.pyplot as plt

    data = capture_signals(result, scenario, task)
    record, t = data["record"], data["t"]
    grasp = record.start_time + record.reach_s
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax = axes[0]
    names = make_vehicle(scenario).arm_joints
    for j, name in enumerate(names):
        ax.plot(t, np.degrees(data["joints"][:, j]), label=name)
    ax.set_ylabel("joint angle [deg]")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(
        f"task {record.task}: reach {record.reach_s:.1f} s, grasp error "
        f"{1e3 * record.grasp_error:.1f} mm, base drift {1e3 * record.drift_position:.1f} mm / "
        f"{math.degrees(record.drift_attitude):.2f} deg"
    )
    ax = axes[1]
    ax.plot(t, 1e3 * data["drift"], color="tab:blue", label="displacement [mm]")
    ax.set_ylabel("base displacement [mm]")
    twin = ax.twinx()
    twin.plot(t, np.degrees(data["turn"]), color="tab:orange", label="rotation [deg]")
    twin.set_ylabel("base rotation [deg]")
    ax = axes[2]
    momentum = data["momentum"]
    for k, name in enumerate(data["momentum_names"]):
        ax.plot(t, momentum[:, k] - momentum[0, k], label=name)
    ax.set_ylabel("momentum change")
    ax.set_xlabel("simulation time [s]")
    ax.legend(fontsize=8, loc="best")
    for ax in axes:
        ax.axvline(grasp, color="k", ls=":", lw=0.8)
        ax.grid(alpha=0.3)
    axes[0].annotate("grasp", (grasp, 0.02), xycoords=("data", "axes fraction"), fontsize=8)
    fig.tight_layout()
    return fig
