"""The mission Diagram: structure and names, and whole missions run to completion.

The structure tests and the recording use hand-made legs (fast); one test per vehicle flies a
two-task mission planned by the real MissionPlanner and solved by IPOPT, with arm captures (the
default). Tests about tracking and disturbances fly pose captures, where nothing but the base moves.
"""

import dataclasses
import math
import os
import signal

import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator

from diagrams import names, simulate
from diagrams.arm_controller import ArmController
from diagrams.builder import make_mission_diagram
from diagrams.coordinates import set_vehicle_state
from diagrams.mission_progress import ActiveLeg
from diagrams.simulate import simulate_mission
from diagrams.tracker import TrajectoryTracker
from mission import interruption
from mission.errors import OutputError, ScenarioError
from mission.legs.result import LegResult
from mission.scenario.loading import load_scenario
from mission.vehicles.registry import make_vehicle
from tests.fake_legs import FakePlanner

TASKS = (5, 3)


@pytest.fixture(scope="module")
def scenario():
    table1 = load_scenario("table1")
    return table1.replace(tasks=[table1.task(i) for i in TASKS])


class CubicPlan:
    """Cubic Hermite legs along straight lines from x0 (its velocity too) to rest at the capture
    pose, slow enough for the input bounds. They ignore obstacles: fine for testing the wiring."""

    method = "fake"
    order = 1

    def __init__(self, scenario, x0, sequence):
        vehicle = make_vehicle(scenario)
        mass = np.array([vehicle.mass, vehicle.mass, vehicle.inertia])
        self.sequence, self.legs = list(sequence), []
        x0 = np.asarray(x0, float)
        for task in sequence:
            p_WT = np.asarray(scenario.task(task).position, float)
            heading = math.atan2(p_WT[1] - x0[1], p_WT[0] - x0[0])
            q0, v0, q1 = x0[:3], x0[3:], vehicle.capture_pose(p_WT, heading)
            length = float(np.linalg.norm(q1[:2] - q0[:2]))
            T = max(10.0, 1.5 * math.sqrt(6 * length * vehicle.mass / 0.3), 1.5 * length / 0.1)
            s = np.linspace(0.0, 1.0, 21)[:, None]
            q = (
                (2 * s**3 - 3 * s**2 + 1) * q0
                + (s**3 - 2 * s**2 + s) * T * v0
                + (3 * s**2 - 2 * s**3) * q1
            )
            v = (
                (6 * s**2 - 6 * s) * q0 + (3 * s**2 - 4 * s + 1) * T * v0 + (6 * s - 6 * s**2) * q1
            ) / T
            a = ((12 * s - 6) * q0 + (6 * s - 4) * T * v0 + (6 - 12 * s) * q1) / T**2
            leg = LegResult(
                success=True,
                status="fake",
                iterations=0,
                toa=T,
                cost=0.0,
                reward=100 * math.exp(-0.05 * T),
                t=s[:, 0] * T,
                q=q,
                v=v,
                u=a * mass,
                wall_s=0.0,
                attempts=1,
                target=p_WT,
            )
            self.legs.append(leg)
            x0 = leg.arrival_state
        self.predicted_states = [leg.arrival_state for leg in self.legs]
        self.fine_reward = sum(leg.reward for leg in self.legs)


class CubicPlanner:
    def __init__(self, scenario):
        self.scenario, self.calls, self.plans = scenario, [], 0

    def plan(self):
        self.plans += 1
        start = self.scenario.start
        return CubicPlan(
            self.scenario,
            make_vehicle(self.scenario).rest_state(start.position, start.attitude),
            TASKS,
        )

    def replan(self, state, remaining):
        self.calls.append((np.array(state), list(remaining)))
        return CubicPlan(self.scenario, np.asarray(state, float), remaining)

    @property
    def solves(self):
        return 0


def build(scenario, **options):
    planner = CubicPlanner(scenario)
    return make_mission_diagram(scenario, plan=planner.plan(), planner=planner, **options)


def test_systems_and_ports_are_named(scenario):
    diagram = build(scenario, capture="pose")
    assert diagram.get_name() == "mission_table1"
    systems = {system.get_name() for system in diagram.GetSystems()}
    assert {
        names.PLANT,
        names.SCENE_GRAPH,
        names.TRACKER,
        names.SUPERVISOR,
        names.STATE_LOGGER,
        names.COMMAND_LOGGER,
        names.STATUS_LOGGER,
        names.DEBRIS,
        names.DEBRIS_CARRIER,
    } <= systems
    assert names.DISTURBANCE not in systems and names.VISUALIZER not in systems
    outputs = {diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())}
    assert outputs == {"state", "reference", "command", "status", "generalized_force"}
    plant = diagram.GetSubsystemByName(names.PLANT)
    assert plant.time_step() == 0.0  # continuous
    # The debris is its own geometry source (diagrams/debris.py), one frame per task, fed by the
    # plant's body poses; the carrier is constant zero for now (each debris at its task point).
    debris = diagram.GetSubsystemByName(names.DEBRIS)
    inspector = diagram.GetSubsystemByName(names.SCENE_GRAPH).model_inspector()
    assert [inspector.GetName(frame) for frame in debris.frame_ids] == [
        f"debris_task_{task}" for task in TASKS
    ]
    context = diagram.CreateDefaultContext()
    carrier = diagram.GetSubsystemByName(names.DEBRIS_CARRIER)
    np.testing.assert_array_equal(
        carrier.get_output_port().Eval(carrier.GetMyContextFromRoot(context)), np.zeros(len(TASKS))
    )
    poses = debris.geometry_pose_port.Eval(debris.GetMyContextFromRoot(context))
    for task, frame in zip(TASKS, debris.frame_ids):
        np.testing.assert_allclose(
            poses.value(frame).translation()[:2], scenario.task(task).position
        )
    assert not plant.HasModelInstanceNamed(f"debris_task_{TASKS[0]}")  # no longer welded


def test_arm_captures_add_the_arm_loop(scenario):
    diagram = build(scenario)  # capture="arm", the default
    systems = {system.get_name() for system in diagram.GetSystems()}
    assert {names.CAPTURE_SEQUENCER, names.ARM_CONTROLLER, names.THRUSTER_SWITCH} <= systems
    assert names.DEBRIS_CARRIER not in systems and names.ARM_ACTUATION not in systems
    plant = diagram.GetSubsystemByName(names.PLANT)
    assert plant.num_actuators() == 3  # the arm's joints; the thrusters are generalized forces
    with pytest.raises(ScenarioError, match="capture: must be one of arm, pose"):
        build(scenario, capture="hand")


def saturate(diagram, name, u):
    saturation = diagram.GetSubsystemByName(name)
    context = saturation.CreateDefaultContext()
    saturation.get_input_port().FixValue(context, np.asarray(u, float))
    return saturation.get_output_port().Eval(context)


@pytest.mark.parametrize("capture", ["arm", "pose"])
def test_commands_are_saturated_to_the_vehicles_bounds(scenario, capture):
    diagram = build(scenario, capture=capture)
    u_min, u_max = make_vehicle(scenario).input_bounds()
    np.testing.assert_array_equal(
        saturate(diagram, names.THRUST_SATURATION, [1, -1, 1]), [u_max[0], u_min[1], u_max[2]]
    )
    np.testing.assert_array_equal(
        saturate(diagram, names.THRUST_SATURATION, [0.01, 0, -1e-3]), [0.01, 0, -1e-3]
    )
    tracker = diagram.GetSubsystemByName(names.TRACKER)
    saturation = diagram.GetSubsystemByName(names.THRUST_SATURATION)
    assert diagram.AreConnected(tracker.generalized_force_port, saturation.get_input_port())


def test_arm_torques_are_saturated_to_the_joints_effort_limits(scenario):
    diagram = build(scenario)
    plant = diagram.GetSubsystemByName(names.PLANT)
    limits = make_vehicle(scenario).joint_torque_limits(plant)
    torque = saturate(diagram, names.ARM_TORQUE_SATURATION, [10.0, -10.0, 1e-4])
    np.testing.assert_array_equal(torque, [limits[0], -limits[1], 1e-4])
    controller = diagram.GetSubsystemByName(names.ARM_CONTROLLER)
    saturation = diagram.GetSubsystemByName(names.ARM_TORQUE_SATURATION)
    hold = diagram.GetSubsystemByName(names.ARM_TORQUE_HOLD)
    assert diagram.AreConnected(controller.arm_torque_port, saturation.get_input_port())
    assert diagram.AreConnected(saturation.get_output_port(), hold.get_input_port())
    assert diagram.AreConnected(hold.get_output_port(), plant.get_actuation_input_port())


@pytest.mark.parametrize("capture", ["arm", "pose"])
def test_the_controllers_are_held_at_the_control_period(scenario, capture):
    """The thrusters' command and the arm torques reach the plant through ZeroOrderHolds of
    period simulation.control_period, after their saturations (and the thruster switch)."""
    diagram = build(scenario, capture=capture)
    period = scenario.simulation.control_period
    holds = [names.THRUST_HOLD] + ([names.ARM_TORQUE_HOLD] if capture == "arm" else [])
    for name in holds:
        hold = diagram.GetSubsystemByName(name)
        assert hold.period() == period and hold.offset() == 0.0
    thrust_hold = diagram.GetSubsystemByName(names.THRUST_HOLD)
    before = names.THRUSTER_SWITCH if capture == "arm" else names.THRUST_SATURATION
    assert diagram.AreConnected(
        diagram.GetSubsystemByName(before).get_output_port(), thrust_hold.get_input_port()
    )
    force_selector = diagram.GetSubsystemByName(names.FORCE_SELECTOR)
    assert diagram.AreConnected(thrust_hold.get_output_port(), force_selector.get_input_port())
    if capture == "arm":
        # The arm's bias takes the thrusters' command of the same step, before its hold.
        controller = diagram.GetSubsystemByName(names.ARM_CONTROLLER)
        commanded = diagram.GetSubsystemByName(names.COMMANDED_FORCE_SELECTOR)
        switch = diagram.GetSubsystemByName(names.THRUSTER_SWITCH)
        assert diagram.AreConnected(switch.get_output_port(), commanded.get_input_port())
        assert diagram.AreConnected(commanded.get_output_port(), controller.applied_force_port)


def test_python_runs_once_per_control_step_not_per_derivative(scenario, monkeypatch):
    """Between two control steps the integrator evaluates the plant and C++ systems only: the
    tracker's and the arm controller's laws (and the references they read) run once per step."""
    calls = {"tracker": 0, "arm": 0}

    def counting(name, law):
        def wrapper(*args, **kwargs):
            calls[name] += 1
            return law(*args, **kwargs)

        return wrapper

    monkeypatch.setattr(
        TrajectoryTracker, "control", counting("tracker", TrajectoryTracker.control)
    )
    monkeypatch.setattr(ArmController, "control", counting("arm", ArmController.control))
    diagram = build(scenario)
    simulator, context = simulate._make_simulator(scenario, diagram, "arm")
    duration, period = 2.0, scenario.simulation.control_period
    simulator.AdvanceTo(duration)
    steps = round(duration / period)  # updates at 0, T, ..., duration - T
    assert steps <= calls["tracker"] <= steps + 1 and steps <= calls["arm"] <= steps + 1, calls
    derivatives = simulator.get_integrator().get_num_derivative_evaluations()
    assert derivatives >= 2 * steps, derivatives  # the plant's were many more


def test_the_first_command_is_the_controllers_not_zero(scenario):
    """The holds start from the controllers' first sample: the command logged at t = 0 is the
    plan's feed-forward (the leg starts accelerating), not the hold's default zero."""
    planner = CubicPlanner(scenario)
    plan = planner.plan()
    result = simulate_mission(scenario, planner=planner, plan=plan, progress=False, capture="pose")
    assert result.logs.t[0] == 0.0
    np.testing.assert_allclose(result.logs.command[0], plan.legs[0].u[0], atol=1e-12)
    assert np.linalg.norm(plan.legs[0].u[0]) > 1e-3


def drop_in_each_chunk(monkeypatch, interrupt) -> list[float]:
    """Simulator.AdvanceTo wrapped so that `interrupt()` comes after each chunk, as from a
    callback whose exception Drake's C++ drops; returns the list of the times advanced to."""
    advanced = []
    original = Simulator.AdvanceTo

    def advance(simulator, time):
        advanced.append(time)
        status = original(simulator, time)
        interrupt()
        return status

    monkeypatch.setattr(Simulator, "AdvanceTo", advance)
    monkeypatch.setattr(interruption, "received", [])
    return advanced


def test_an_interrupt_drake_dropped_stops_the_run_at_its_next_chunk(scenario, monkeypatch):
    """A signal the `mission` command took while Drake's C++ ran a callback, whose exception
    Drake caught and dropped: the simulation loop raises it again after that chunk."""
    planner = CubicPlanner(scenario)
    plan = planner.plan()
    # as the command's handler does, its exception lost
    advanced = drop_in_each_chunk(monkeypatch, lambda: interruption.received.append(signal.SIGINT))
    with pytest.raises(interruption.Interrupted):
        simulate_mission(scenario, planner=planner, plan=plan, progress=False, capture="pose")
    assert advanced == [1.0]  # one chunk, not the mission


def _real_sigint_dropped():
    try:  # the signal arrives in a callback, and Drake's C++ drops its exception
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):
            math.sqrt(2.0)  # Python runs the handler between bytecodes
    except KeyboardInterrupt:
        pass


def test_a_scripts_ctrl_c_that_drake_dropped_stops_the_run_too(scenario, monkeypatch):
    """Outside the `mission` command (a script, a notebook kernel: Python's default SIGINT
    handler), a real SIGINT whose KeyboardInterrupt a callback lost still ends the run."""
    planner = CubicPlanner(scenario)
    plan = planner.plan()
    advanced = drop_in_each_chunk(monkeypatch, _real_sigint_dropped)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            simulate_mission(scenario, planner=planner, plan=plan, progress=False, capture="pose")
    finally:
        signal.signal(signal.SIGINT, previous)
    assert advanced == [1.0]
    assert signal.getsignal(signal.SIGINT) is previous


def test_the_builder_plans_nothing_and_simulate_mission_plans_once(scenario):
    planner = CubicPlanner(scenario)
    plan = planner.plan()
    make_mission_diagram(scenario, plan=plan, planner=planner, capture="pose")
    assert planner.plans == 1 and planner.calls == []
    with pytest.raises(TypeError, match="plan"):
        make_mission_diagram(scenario, planner=planner)  # the caller plans
    result = simulate_mission(scenario, planner=planner, progress=False, capture="pose")
    assert planner.plans == 2 and result.complete  # one plan for the one mission
    simulate_mission(scenario, planner=planner, plan=plan, progress=False, capture="pose")
    assert planner.plans == 2  # a plan given: none made


def test_disturbance_and_visualizer_are_added_when_asked(scenario):
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    diagram = build(scenario, disturbance=0.05, meshcat=meshcat)
    systems = {system.get_name() for system in diagram.GetSystems()}
    assert {names.DISTURBANCE, names.FORCE_ADDER, names.VISUALIZER} <= systems
    assert meshcat.HasPath("/mission/planned_path")


def test_rejects_a_negative_disturbance_and_bad_simulation_fields(scenario):
    with pytest.raises(ScenarioError, match="disturbance"):
        build(scenario, disturbance=-0.1)
    # Rejected when the scenario is made (load or replace), before any diagram is built.
    for field in ("supervisor_period", "control_period"):
        bad = dataclasses.replace(scenario.simulation, **{field: 0.0})
        with pytest.raises(ScenarioError, match=f"simulation.{field}: must be > 0"):
            scenario.replace(simulation=bad)


def test_a_plan_of_another_vehicle_or_an_unwritable_record_is_refused_up_front(
    scenario, tmp_path, monkeypatch
):
    planner = CubicPlanner(scenario)
    plan = planner.plan()
    spatial = load_scenario("debris3d")
    spatial = spatial.replace(tasks=[spatial.task(i) for i in TASKS])
    with pytest.raises(ValueError, match="plan: its legs have 3 coordinates, the spatial vehicle"):
        simulate_mission(spatial, plan=plan, progress=False, capture="pose")
    (tmp_path / "a_file").write_text("")

    def fly(*args):
        raise AssertionError("the mission was flown before its record path was checked")

    monkeypatch.setattr(Simulator, "AdvanceTo", fly)
    with pytest.raises(OutputError, match="a_file is a file, not a folder"):
        simulate_mission(
            scenario, planner=planner, plan=plan, progress=False, record=tmp_path / "a_file/r.html"
        )
    with pytest.raises(OutputError, match=r"m.txt: a Meshcat recording is an HTML page; name it"):
        simulate_mission(
            scenario, planner=planner, plan=plan, progress=False, record=tmp_path / "m.txt"
        )


def test_the_builder_refuses_a_plan_that_leaves_a_task_out(scenario):
    """Else the mission would end complete with the task never flown to."""
    planner = CubicPlanner(scenario)
    start = make_vehicle(scenario).rest_state(scenario.start.position, scenario.start.attitude)
    partial = CubicPlan(scenario, start, TASKS[:1])
    with pytest.raises(ValueError, match=r"plan: visits tasks \[5\], the scenario has \[3, 5\]"):
        make_mission_diagram(scenario, plan=partial, planner=planner, capture="pose")


def test_an_integrator_pydrake_does_not_know_is_refused_before_planning(scenario, monkeypatch):
    bad = scenario.replace(
        simulation=dataclasses.replace(scenario.simulation, integrator="leapfrog")
    )

    class NoPlanning:
        def __init__(self, *args, **kwargs):
            raise AssertionError("planned before the integrator was checked")

    monkeypatch.setattr(simulate, "MissionPlanner", NoPlanning)
    with pytest.raises(ScenarioError, match="simulation.integrator: must be one of"):
        simulate_mission(bad, progress=False, capture="pose")


def test_the_plant_starts_at_the_scenario_start_with_its_mass(scenario):
    planner = CubicPlanner(scenario)
    result = simulate_mission(
        scenario, planner=planner, plan=planner.plan(), progress=False, capture="pose"
    )
    start = scenario.start
    np.testing.assert_allclose(result.logs.state[0], [*start.position, start.attitude, 0, 0, 0])
    # Exact feed-forward on the right mass: the flown path stays on the cubic.
    assert result.logs.status[:, 6].max() < 0.02
    assert result.complete and result.sequence == list(TASKS)


def test_a_disturbed_mission_differs_and_still_completes(scenario):
    planner = CubicPlanner(scenario)
    calm = simulate_mission(
        scenario, planner=planner, plan=planner.plan(), progress=False, capture="pose"
    )
    windy = simulate_mission(
        scenario,
        planner=planner,
        plan=planner.plan(),
        disturbance=0.05,
        progress=False,
        capture="pose",
    )
    assert windy.complete, windy.failure
    n = min(len(calm.logs.t), len(windy.logs.t))
    assert np.abs(windy.logs.state[:n, :2] - calm.logs.state[:n, :2]).max() > 1e-3


def test_a_strong_disturbance_replans_and_still_completes(scenario):
    planner = CubicPlanner(scenario)
    result = simulate_mission(
        scenario,
        planner=planner,
        plan=planner.plan(),
        disturbance=0.2,
        progress=False,
        capture="pose",
    )
    assert result.replans and all(r.reason == "tracking" for r in result.replans)
    assert planner.calls, "the planner was asked to replan"
    assert result.complete, result.failure


def test_recording_is_written(scenario, tmp_path):
    planner = CubicPlanner(scenario)
    path = tmp_path / "nested" / "mission.html"
    result = simulate_mission(
        scenario, planner=planner, plan=planner.plan(), record=path, progress=False
    )
    assert result.recording == path and path.exists()
    text = path.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:1000].lower()
    assert len(text) > 100_000
    assert not list(path.parent.glob(".*.tmp"))  # the temporary file was renamed away


def check_arm_captures(result, scenario):
    """Every task grasped by the arm within grasp_distance; the controller never saturated (so
    the torques are its law's, within the bounds); while the base floated free the arm's
    reaction moved it by millimetres and the momentum it conserves stayed put."""
    assert [record.task for record in result.arm_captures] == result.sequence
    for record in result.arm_captures:
        assert record.grasp_error <= scenario.arm.grasp_distance, record
        assert record.reach_s >= scenario.arm.reach_time, record
        # The base reacted (a held one would move by micrometres): millimetres, degrees.
        assert record.drift_position > 2e-4 and record.drift_attitude > 2e-3, record
    torque = np.abs(result.logs.arm_torque)
    assert torque.size and np.any(torque > 0)
    assert np.all(torque < result.torque_limits), torque.max(axis=0)
    vehicle = make_vehicle(scenario)
    plant = MultibodyPlant(time_step=0.0)
    vehicle.add_model(plant, collision=False)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    vehicle.prepare_context(plant, context, lock_arm=False)
    conserved = list(vehicle.free_momentum_indices)
    for record in result.arm_captures:
        # Thrusters off from the reach start to the end of the stow (no disturbance here).
        window = (result.logs.t >= record.start_time) & (result.logs.t <= record.end_time)
        momenta = []
        for x in result.logs.plant_state[window]:
            plant.SetPositionsAndVelocities(context, x)
            h = plant.CalcSpatialMomentumInWorldAboutPoint(context, np.zeros(3)).get_coeffs()
            momenta.append(h[conserved])
        momenta = np.array(momenta)
        assert len(momenta) > 100 and np.abs(momenta - momenta[0]).max() < 1e-6, record


def test_two_task_mission_with_the_real_planner_completes(scenario):
    result = simulate_mission(scenario, method="evolution", progress=False)
    assert result.complete, result.failure
    assert sorted(result.sequence) == sorted(TASKS)
    assert result.sequence == result.plan.sequence
    assert result.replans == []
    check_arm_captures(result, scenario)
    # Captured within the tolerances where the plan arrives, about when it arrives (each leg's
    # TOA counts from the end of the previous capture phase).
    planned = np.array([leg.toa for leg in result.plan.legs])
    flown = np.array([capture.leg_time for capture in result.captures])
    assert np.all(flown <= planned + scenario.simulation.settle_timeout)
    assert np.all(flown >= planned - 3.0)
    R, alpha = scenario.reward.R, scenario.reward.alpha
    expected = sum(R * math.exp(-alpha * c.leg_time) for c in result.captures)
    assert result.total_reward == pytest.approx(expected)
    # The flown path keeps clear of the obstacles (contact at r_obs + r_body).
    for obstacle in scenario.obstacles:
        distance = np.linalg.norm(result.logs.state[:, :2] - obstacle.center, axis=1).min()
        assert distance > obstacle.radius + scenario.spacecraft.body_radius


def test_simulator_runs_the_diagram_directly(scenario):
    diagram = build(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant = diagram.GetSubsystemByName(names.PLANT)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    vehicle = make_vehicle(scenario)
    # Mass properties, the arm stowed and free (arm captures: the ArmController holds it).
    vehicle.prepare_context(plant, plant_context, lock_arm=False)
    start = scenario.start
    set_vehicle_state(
        vehicle, plant, plant_context, vehicle.rest_state(start.position, start.attitude)
    )
    simulator.AdvanceTo(1.0)
    status = diagram.GetOutputPort("status").Eval(context)
    assert status[0] == TASKS[0] and status[1] == 0


# --- the spatial vehicle --------------------------------------------------------------------------

SPATIAL_TASKS = (6, 1)


@pytest.fixture(scope="module")
def debris3d():
    scenario = load_scenario("debris3d")
    planner = dataclasses.replace(scenario.planner, order=1)
    return scenario.replace(tasks=[scenario.task(i) for i in SPATIAL_TASKS], planner=planner)


def test_spatial_diagram_maps_the_plant_to_the_vehicle_coordinates(debris3d):
    planner = FakePlanner(debris3d, SPATIAL_TASKS)
    diagram = make_mission_diagram(debris3d, plan=planner.plan(), planner=planner)
    plant = diagram.GetSubsystemByName(names.PLANT)
    assert plant.num_positions() == 9  # base chain and the three arm joints
    assert diagram.GetOutputPort("state").size() == 12
    assert diagram.GetOutputPort("command").size() == 6
    systems = {system.get_name() for system in diagram.GetSystems()}
    assert {names.STATE_SELECTOR, names.FORCE_SELECTOR} <= systems


def test_spatial_mission_tracks_all_six_coordinates_with_the_arm_stowed(debris3d):
    planner = FakePlanner(debris3d, SPATIAL_TASKS)
    plan = planner.plan()
    result = simulate_mission(debris3d, planner=planner, plan=plan, progress=False, capture="pose")
    assert result.complete, result.failure
    assert result.sequence == list(SPATIAL_TASKS) and result.replans == []
    logs, worst = result.logs, np.zeros(6)
    starts = [0.0] + [capture.time for capture in result.captures[:-1]]
    for task, leg, start, capture in zip(plan.sequence, plan.legs, starts, result.captures):
        active = ActiveLeg.start(task, leg, start)
        # Until the capture: the next leg starts there (captures come a little before the TOA).
        during = (logs.t >= start) & (logs.t < min(start + leg.toa, capture.time))
        reference = np.array([active.reference(t)[:6] for t in logs.t[during]])
        worst = np.maximum(worst, np.abs(logs.state[during, :6] - reference).max(axis=0))
    assert np.all(worst[:3] < 0.03), worst  # [m]
    assert np.all(worst[3:] < 0.02), worst  # [rad]
    # Every coordinate moved: the legs turn in yaw and pitch and climb or sink in z.
    assert np.ptp(logs.state[:, 2]) > 0.5 and np.ptp(logs.state[:, 5]) > 0.5


def one_task(debris3d):
    """debris3d with its first test task alone (a diagram flies a plan of every task)."""
    return debris3d.replace(tasks=[debris3d.task(SPATIAL_TASKS[0])])


def test_spatial_arm_stays_stowed_in_the_simulation(debris3d):
    debris3d = one_task(debris3d)
    planner = FakePlanner(debris3d, SPATIAL_TASKS[:1])
    diagram = make_mission_diagram(debris3d, plan=planner.plan(), planner=planner, capture="pose")
    simulator, context = simulate._make_simulator(debris3d, diagram, "pose")
    simulator.AdvanceTo(5.0)
    plant = diagram.GetSubsystemByName(names.PLANT)
    plant_context = plant.GetMyContextFromRoot(context)
    vehicle = make_vehicle(debris3d)
    for name, angle in zip(
        ("shoulder_yaw", "shoulder_pitch", "elbow_pitch"), vehicle.stowed_joints
    ):
        joint = plant.GetJointByName(name)
        assert joint.is_locked(plant_context)
        assert joint.get_angle(plant_context) == pytest.approx(angle, abs=1e-12)
    assert np.linalg.norm(diagram.GetOutputPort("state").Eval(context)[6:9]) > 1e-3  # moving


def test_spatial_free_arm_is_held_stowed_while_the_thrusters_push(debris3d):
    debris3d = one_task(debris3d)
    planner = FakePlanner(debris3d, SPATIAL_TASKS[:1])
    diagram = make_mission_diagram(debris3d, plan=planner.plan(), planner=planner)
    simulator, context = simulate._make_simulator(debris3d, diagram, "arm")
    simulator.AdvanceTo(5.0)
    plant = diagram.GetSubsystemByName(names.PLANT)
    plant_context = plant.GetMyContextFromRoot(context)
    vehicle = make_vehicle(debris3d)
    arm = vehicle.arm_indices(plant)
    assert not any(
        plant.GetJointByName(name).is_locked(plant_context) for name in vehicle.arm_joints
    )
    # The controller puts the thrusters' force into the arm's bias: the arm does not lag.
    np.testing.assert_allclose(
        plant.GetPositions(plant_context)[arm], vehicle.stowed_joints, atol=1e-6
    )
    assert np.linalg.norm(diagram.GetOutputPort("state").Eval(context)[6:9]) > 1e-3  # moving


def test_two_task_spatial_mission_with_the_real_planner_completes(debris3d):
    result = simulate_mission(debris3d, method="evolution", progress=False)
    assert result.complete, result.failure
    assert sorted(result.sequence) == sorted(SPATIAL_TASKS)
    assert result.sequence == result.plan.sequence and result.replans == []
    check_arm_captures(result, debris3d)
    # Each leg captured about when its plan arrives (within the capture tolerances a little
    # early: the final approach creeps in).
    planned = np.array([leg.toa for leg in result.plan.legs])
    flown = np.array([capture.leg_time for capture in result.captures])
    assert np.all(flown <= planned + debris3d.simulation.settle_timeout)
    assert np.all(flown >= planned - 3.0), (flown, planned)
    for obstacle in debris3d.obstacles:  # contact at r_obs + r_body
        distance = np.linalg.norm(result.logs.state[:, :3] - obstacle.center, axis=1).min()
        assert distance > obstacle.radius + debris3d.spacecraft.body_radius


def test_a_disturbed_spatial_mission_is_pushed_off_and_still_completes(debris3d):
    planner = FakePlanner(debris3d, SPATIAL_TASKS)
    calm = simulate_mission(
        debris3d, planner=planner, plan=planner.plan(), progress=False, capture="pose"
    )
    windy = simulate_mission(
        debris3d,
        planner=planner,
        plan=planner.plan(),
        disturbance=0.1,
        progress=False,
        capture="pose",
    )
    assert windy.complete, windy.failure
    n = min(len(calm.logs.t), len(windy.logs.t))
    assert np.abs(windy.logs.state[:n, 2] - calm.logs.state[:n, 2]).max() > 1e-3  # z too


def test_no_scenario_is_named_as_such(tmp_path):
    """A notebook passing None (or a scenario's name) where a Scenario goes: a TypeError naming
    the argument, not an AttributeError from inside."""
    for call in (
        lambda: simulate_mission(None),
        lambda: simulate_mission("table1"),
        lambda: make_mission_diagram(None, plan=None, planner=None),
    ):
        with pytest.raises(TypeError, match="scenario: expected a Scenario .* got (NoneType|str)"):
            call()


def test_a_recording_is_named_html_or_htm(scenario, tmp_path):
    """Checked with the other arguments, before any planning or flight."""
    for name in ("m.html", "m.HTM"):
        simulate._checked_arguments(scenario, "evolution", "pose", None, tmp_path / name)
    with pytest.raises(OutputError, match="a Meshcat recording is an HTML page"):
        simulate._checked_arguments(scenario, "evolution", "pose", None, tmp_path / "m.json")


def test_a_plan_that_is_no_plan_is_a_type_error_before_flying(scenario):
    with pytest.raises(TypeError, match="plan: expected a MissionPlan, got str"):
        simulate_mission(scenario, plan="report.json", progress=False, capture="pose")
