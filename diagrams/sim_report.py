"""The JSON report of a closed-loop mission (`mission simulate --report sim.json`).

    {"scenario": {...every parameter in force...},
     "capture": "arm" | "pose", "method": ...,
     "plan": {"method", "order", "sequence", "predicted_reward", "fine_reward", "solves",
              "store_hits"},
     "captures": [{"task", "time", "reward", "leg_time", "reach_s", "grasp_error",
                   "drift_position", "drift_attitude", "phase_drift_position",
                   "phase_drift_attitude", "release_speed", "reaches", "replanned"}],
     "replans": [{"time", "reason", "deviation", "sequence", "succeeded", "failure"}],
     "arm_aborts": [{"task", "time", "reason"}],
     "totals": {...}}

SI units throughout: times in s, distances in m, angles in rad (but for the scenario block's
fields named `*_deg`), torques in N m. A capture's `time`
is the base's arrival (when the leg's reward is earned), `reward` R exp(-alpha leg_time);
`reach_s` runs from the start of the reach to the grasp, `grasp_error` is the tool point's
distance from the target when the gripper closed, `drift_position` / `drift_attitude` are how far
the base moved and turned from the reach start to the grasp (the arm's reaction),
`phase_drift_*` the same to the end of the stow (where the next leg starts: the stow retraces
the reach, so it is mostly the release's residual motion, `release_speed`), `reaches` counts the
reach and its corrections, and `replanned` says
whether the supervisor replanned right after it (its true state beyond xi of the plan). An arm
abort is a grasp given up (a disturbance pushed the floating base beyond the arm's corrective
reaches); a "regrasp" replan follows it and the capture starts over. Pose
captures have no arm phases: those fields are null. See docs/method.md, section 11.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from mission.reporting.files import write_text_atomic


def check_result_of(result, scenario) -> None:
    """A `SimulationResult` read with its own scenario (ValueError otherwise: a report or a
    figure of one run under another scenario's name and model)."""
    if result.scenario != scenario.name:
        raise ValueError(
            f"result: a simulation of {result.scenario!r}, not of the scenario {scenario.name!r}"
        )
    flown = sorted(getattr(getattr(result, "plan", None), "sequence", []))
    if flown and flown != sorted(scenario.task_ids):  # one name, other tasks (a shrunk copy)
        raise ValueError(
            f"result: a simulation of tasks {flown}, the scenario {scenario.name!r} has "
            f"{scenario.task_ids}"
        )


def simulation_report(result, scenario) -> dict:
    """The report of a `SimulationResult` of `scenario` as JSON-ready data."""
    check_result_of(result, scenario)
    arm = {record.task: record for record in result.arm_captures}
    captures = []
    for index, capture in enumerate(result.captures):
        end = result.captures[index + 1].time if index + 1 < len(result.captures) else math.inf
        record = arm.get(capture.task)
        captures.append(
            {
                "task": capture.task,
                "time": capture.time,
                "reward": capture.reward,
                "leg_time": capture.leg_time,
                "reach_s": None if record is None else record.reach_s,
                "grasp_error": None if record is None else record.grasp_error,
                "drift_position": None if record is None else record.drift_position,
                "drift_attitude": None if record is None else record.drift_attitude,
                "phase_drift_position": None if record is None else record.phase_drift_position,
                "phase_drift_attitude": None if record is None else record.phase_drift_attitude,
                "release_speed": None if record is None else record.release_speed,
                "reaches": None if record is None else record.reaches,
                "replanned": any(
                    r.reason == "arrival" and r.succeeded and capture.time <= r.time < end
                    for r in result.replans
                ),
            }
        )
    replans = [
        {
            "time": r.time,
            "reason": r.reason,
            "deviation": r.deviation,
            "sequence": list(r.sequence),
            "succeeded": r.succeeded,
            "failure": r.failure,
        }
        for r in result.replans
    ]
    plan = result.plan
    return {
        "scenario": scenario.to_dict(),
        "capture": result.capture,
        "method": result.method,
        "plan": {
            "method": result.method,
            "order": int(plan.order),
            "sequence": [int(task) for task in plan.sequence],
            "predicted_reward": float(plan.predicted_reward),
            "fine_reward": float(plan.fine_reward),
            "solves": int(plan.solves),
            "store_hits": int(plan.store_hits),  # of those, read from the leg store
        },
        "captures": captures,
        "replans": replans,
        "arm_aborts": [
            {"task": r.task, "time": r.time, "reason": r.reason} for r in result.arm_aborts
        ],
        "totals": totals(result),
    }


def totals(result) -> dict:
    """Mission totals: reward, captures, times, and for arm captures the worst grasp and torque."""
    capture_phase = sum(r.end_time - r.start_time for r in result.arm_captures)
    data = {
        "reward": result.total_reward,
        "captures": len(result.captures),
        "tasks": len(result.plan.sequence),
        "complete": result.complete,
        "failure": result.failure,
        "final_time": result.final_time,
        "capture_phase_time": capture_phase,
        "transfer_time": result.final_time - capture_phase,
        "replans": sum(r.succeeded for r in result.replans),
        "arm_aborts": len(result.arm_aborts),
        "solves": result.solves,
        "disturbance": result.disturbance,
        "planning_wall_s": result.planning_wall_s,
        "simulation_wall_s": result.simulation_wall_s,
        "max_grasp_error": None,
        "max_drift_position": None,
        "max_drift_attitude": None,
        "max_joint_torque": None,
        "joint_torque_limits": None,
    }
    if result.arm_captures:
        data["max_grasp_error"] = max(r.grasp_error for r in result.arm_captures)
        data["max_drift_position"] = max(r.drift_position for r in result.arm_captures)
        data["max_drift_attitude"] = max(r.drift_attitude for r in result.arm_captures)
    torque = result.logs.arm_torque
    if torque.size:
        data["max_joint_torque"] = np.abs(torque).max(axis=0).tolist()
    if result.torque_limits is not None:
        data["joint_torque_limits"] = np.asarray(result.torque_limits, float).tolist()
    return data


def write_simulation_report(path: str | Path, result, scenario) -> Path:
    """Writes the report atomically (a temporary file renamed into place)."""
    text = json.dumps(simulation_report(result, scenario), indent=2, allow_nan=False)
    return write_text_atomic(path, text + "\n")
