"""ArmController: computed torque on the free-floating arm; hold, momentum, ports. (Its torques
are saturated by the Diagram's `arm_torque_saturation`: tests/diagrams/test_diagram.py.)"""

import math

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, ZeroOrderHold

from diagrams.arm_controller import ArmController
from mission.scenario.loading import load_scenario
from mission.vehicles.models import configure_parser
from mission.vehicles.registry import make_vehicle
from mission.vehicles.spatial import ARM_JOINTS

WN, ZETA = 4.0, 1.0


@pytest.fixture(scope="module")
def vehicle():
    return make_vehicle(load_scenario("debris3d"))


def make_plant(vehicle):
    """The spatial model, continuous, no gravity; arm joints free (nothing locked)."""
    plant = MultibodyPlant(time_step=0.0)
    vehicle.add_model(plant, configure_parser(Parser(plant)))
    plant.Finalize()
    return plant


def arm_indices(plant):
    return np.array([plant.GetJointByName(name).position_start() for name in ARM_JOINTS])


def torque_limits(plant):
    return np.array(
        [plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()]
    )


def make_controller(plant):
    return ArmController(plant, arm_indices(plant), WN, ZETA)


def plant_state(vehicle, plant, arm, arm_rates=(0.0, 0.0, 0.0), base=None, base_rates=None):
    """A plant state with the arm at `arm` (rad) and the base at `base` (plant order)."""
    q, v = np.zeros(plant.num_positions()), np.zeros(plant.num_velocities())
    indices = arm_indices(plant)
    q[indices], v[indices] = arm, arm_rates
    base_indices = vehicle.plant_indices(plant)
    if base is not None:
        q[base_indices] = base
    if base_rates is not None:
        v[base_indices] = base_rates
    return np.concatenate([q, v])


def evaluate(controller, state, reference, applied=None):
    context = controller.CreateDefaultContext()
    controller.state_port.FixValue(context, np.asarray(state, float))
    controller.arm_reference_port.FixValue(context, np.asarray(reference, float))
    if applied is not None:
        controller.applied_force_port.FixValue(context, np.asarray(applied, float))
    return controller.arm_torque_port.Eval(context)


def plant_accelerations(plant, state, torque, applied=None):
    """v' of the free-floating plant under these arm torques (and applied generalized force)."""
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, state)
    plant.get_actuation_input_port().FixValue(context, torque)
    if applied is not None:
        plant.get_applied_generalized_force_input_port().FixValue(context, applied)
    return plant.EvalTimeDerivatives(context).CopyToVector()[plant.num_positions() :]


def arm_acceleration(plant, state, torque, applied=None):
    """v_a' of the free-floating plant under these arm torques (and applied generalized force)."""
    return plant_accelerations(plant, state, torque, applied)[arm_indices(plant)]


def held_controller(vehicle, plant):
    """(a controller with the `base_reaction` output in the vehicle's coordinates, the matrix
    from those to the plant's generalized forces)."""
    to_plant = np.zeros((plant.num_velocities(), 6))
    to_plant[vehicle.plant_indices(plant), np.arange(6)] = 1.0
    controller = ArmController(plant, arm_indices(plant), WN, ZETA, reaction_map=to_plant.T)
    return controller, to_plant


def test_ports(vehicle):
    plant = make_plant(vehicle)
    controller = make_controller(plant)
    assert controller.state_port.get_name() == "state" and controller.state_port.size() == 18
    assert controller.arm_reference_port.get_name() == "arm_reference"
    assert controller.arm_reference_port.size() == 9
    assert controller.applied_force_port.get_name() == "applied_generalized_force"
    assert controller.applied_force_port.size() == 9
    assert controller.arm_torque_port.get_name() == "arm_torque"
    assert controller.arm_torque_port.size() == 3
    assert controller.kp == WN**2 and controller.kd == 2 * ZETA * WN


def test_a_state_that_is_not_finite_is_a_value_error_not_drakes_exit(vehicle):
    plant = make_plant(vehicle)
    controller = make_controller(plant)
    state = np.full(plant.num_multibody_states(), np.nan)
    with pytest.raises(ValueError, match="the plant state is not finite"):
        evaluate(controller, state, np.zeros(9))
    state = np.zeros(plant.num_multibody_states())  # a NaN reference: no NaN torque either
    with pytest.raises(ValueError, match="arm_reference is not finite"):
        controller.control(state, np.full(9, np.nan))


def test_inputs_of_the_wrong_size_are_named(vehicle):
    plant = make_plant(vehicle)
    controller = make_controller(plant)
    state = np.zeros(plant.num_multibody_states())  # 18: 9 positions, 9 velocities
    with pytest.raises(ValueError, match=r"state has shape \(9,\), expected \(18,\)"):
        controller.control(state[:9], np.zeros(9))
    with pytest.raises(ValueError, match=r"arm_reference has shape \(6,\), expected \(9,\)"):
        controller.control(state, np.zeros(6))
    with pytest.raises(ValueError, match=r"applied_force has shape \(6,\), expected \(9,\)"):
        controller.control(state, np.zeros(9), np.zeros(6))
    assert controller.control(state, np.zeros(9), np.zeros(9)).shape == (3,)


def test_the_arm_accelerates_as_commanded_on_the_floating_base(vehicle):
    """The torque makes the plant's own arm acceleration a_ref + K_p e + K_d e' (unsaturated):
    the reduced inertia carries the base's recoil, the bias its Coriolis terms."""
    plant = make_plant(vehicle)
    controller = make_controller(plant)
    state = plant_state(
        vehicle,
        plant,
        arm=[0.3, -1.2, 2.0],
        arm_rates=[0.05, -0.02, 0.04],
        base=[0.5, -0.3, 1.0, 0.1, -0.2, 0.7],
        base_rates=[0.01, 0.02, -0.01, 0.03, -0.02, 0.05],
    )
    q_ref, v_ref, a_ref = [0.32, -1.19, 1.99], [0.04, -0.01, 0.05], [0.01, -0.02, 0.015]
    torque = evaluate(controller, state, q_ref + v_ref + a_ref)
    assert np.all(np.abs(torque) < torque_limits(plant))  # this case is not saturated
    q, v = state[:9][arm_indices(plant)], state[9:][arm_indices(plant)]
    expected = np.array(a_ref) + WN**2 * (q_ref - q) + 2 * ZETA * WN * (v_ref - v)
    np.testing.assert_allclose(arm_acceleration(plant, state, torque), expected, atol=1e-9)
    # The fixed-base law (M_aa alone) would get it wrong: the base's reaction matters.
    H, _ = controller.reduced_dynamics(state)
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, state)
    M_aa = plant.CalcMassMatrix(context)[np.ix_(arm_indices(plant), arm_indices(plant))]
    assert np.linalg.norm(M_aa - H) > 0.1 * np.linalg.norm(H)


def test_thruster_force_on_the_base_is_compensated(vehicle):
    """With the base's applied force on the optional input, the arm still accelerates as
    commanded: here it holds the stowed pose at rest while the thrusters push at their bounds."""
    plant = make_plant(vehicle)
    controller = make_controller(plant)
    state = plant_state(vehicle, plant, arm=vehicle.stowed_joints)
    applied = np.zeros(9)
    applied[vehicle.plant_indices(plant)] = [1.0, -1.0, 0.5, 0.1, -0.1, 0.1]
    hold = [*vehicle.stowed_joints, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    torque = evaluate(controller, state, hold, applied)
    assert np.any(np.abs(torque) > 1e-4)  # it pushes back against the base's acceleration
    np.testing.assert_allclose(arm_acceleration(plant, state, torque, applied), 0.0, atol=1e-9)
    # Unconnected, the input counts as zero: at rest and on target, no torque.
    np.testing.assert_allclose(evaluate(controller, state, hold), 0.0, atol=1e-12)


def test_rejects_a_plant_whose_actuators_are_not_the_arm_joints(vehicle):
    plant = make_plant(vehicle)
    with pytest.raises(ValueError, match="actuators must be the arm joints"):
        ArmController(plant, arm_indices(plant)[::-1], WN, ZETA)
    with pytest.raises(ValueError, match="actuators must be the arm joints"):
        ArmController(plant, arm_indices(plant)[:2], WN, ZETA)
    for wn in (0.0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="natural_frequency"):
            ArmController(plant, arm_indices(plant), wn, ZETA)
    with pytest.raises(ValueError, match="arm_indices must be integer"):
        ArmController(plant, np.asarray(arm_indices(plant), float) + 0.5, WN, ZETA)


def interleaved_plant():
    """A carriage on x carrying an arm link (revolute, actuated, centre of mass off the axis) and
    a slider on y, the arm's joint added first: its velocity index 1 lies between the base's 0
    and 2, so the controller must reorder M and the bias to [base, arm]."""
    plant = MultibodyPlant(time_step=0.0)
    carriage = plant.AddRigidBody("carriage", SpatialInertia.SolidBoxWithMass(5.0, 0.5, 0.5, 0.5))
    plant.AddJoint(PrismaticJoint("x", plant.world_frame(), carriage.body_frame(), [1.0, 0, 0]))
    link = plant.AddRigidBody(
        "link", SpatialInertia.SolidBoxWithMass(2.0, 0.6, 0.1, 0.1).Shift([-0.3, 0.0, 0.0])
    )
    elbow = plant.AddJoint(
        RevoluteJoint("elbow", carriage.body_frame(), link.body_frame(), [0, 0, 1.0])
    )
    plant.AddJointActuator("elbow_motor", elbow)
    slider = plant.AddRigidBody("slider", SpatialInertia.SolidBoxWithMass(1.0, 0.2, 0.2, 0.2))
    plant.AddJoint(PrismaticJoint("y", carriage.body_frame(), slider.body_frame(), [0, 1.0, 0]))
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    return plant, elbow.velocity_start()


def test_the_arm_accelerates_as_commanded_when_its_joints_are_not_last():
    plant, elbow = interleaved_plant()
    assert elbow == 1 and plant.num_velocities() == 3  # the case this test is for
    controller = ArmController(plant, [elbow], WN, ZETA)
    state = np.array([0.2, 0.7, -0.1, 0.05, 0.3, -0.02])
    reference = [0.9, -0.1, 0.2]  # q_ref, v_ref, a_ref of the elbow
    torque = evaluate(controller, state, reference)
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, state)
    plant.get_actuation_input_port().FixValue(context, torque)
    acceleration = plant.EvalTimeDerivatives(context).CopyToVector()[3:]
    expected = 0.2 + WN**2 * (0.9 - 0.7) + 2 * ZETA * WN * (-0.1 - 0.3)
    np.testing.assert_allclose(acceleration[elbow], expected, atol=1e-9)
    # The carriage recoils: the base's coupling is in the law, not left out.
    assert abs(acceleration[0]) > 1e-3


class MinimumJerkReference(LeafSystem):
    """[q, v, a] of a quintic rest-to-rest joint motion from `start` to `end` over `duration`."""

    def __init__(self, start, end, duration):
        super().__init__()
        self.start, self.end, self.duration = np.asarray(start), np.asarray(end), duration
        self.DeclareVectorOutputPort("arm_reference", BasicVector(3 * len(start)), self._calc)

    def _calc(self, context, output):
        T = self.duration
        s = min(max(context.get_time() / T, 0.0), 1.0)
        delta = self.end - self.start
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        output.SetFromVector(np.concatenate([self.start + p * delta, dp * delta, ddp * delta]))


def simulate_free_floating(vehicle, reference, arm_start, duration, accuracy, period=None):
    """Plant (base free, no thruster force) + controller + `reference`, the controller digital
    (its torque sampled and held every `period` s, as in the mission Diagram) when a period is
    given; returns the plant, its context, the torque log and the momenta at every step after
    `duration` s."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(make_plant(vehicle))
    controller = builder.AddSystem(make_controller(plant))
    source = builder.AddSystem(reference)
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(plant.num_velocities())))
    builder.Connect(plant.get_state_output_port(), controller.state_port)
    builder.Connect(source.get_output_port(), controller.arm_reference_port)
    torque = controller.arm_torque_port
    if period is not None:
        hold = builder.AddSystem(ZeroOrderHold(period, torque.size()))
        builder.Connect(torque, hold.get_input_port())
        torque = hold.get_output_port()
    builder.Connect(torque, plant.get_actuation_input_port())
    builder.Connect(zero.get_output_port(), plant.get_applied_generalized_force_input_port())
    builder.Connect(zero.get_output_port(), controller.applied_force_port)
    torque_log = LogVectorOutput(torque, builder, 0.01)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    integrator = simulator.get_mutable_integrator()
    integrator.set_target_accuracy(accuracy)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositionsAndVelocities(plant_context, plant_state(vehicle, plant, arm_start))
    momenta = []

    def monitor(root):
        plant_root = plant.GetMyContextFromRoot(root)
        momenta.append(
            plant.CalcSpatialMomentumInWorldAboutPoint(plant_root, np.zeros(3)).get_coeffs()
        )

    simulator.set_monitor(monitor)
    simulator.AdvanceTo(duration)
    return plant, plant_context, torque_log.FindLog(context), np.array(momenta)


def test_holds_a_joint_target_against_the_free_floating_base(vehicle):
    target = np.array(vehicle.stowed_joints)
    start = target + np.array([0.3, -0.3, 0.3])
    reference = ConstantVectorSource(np.concatenate([target, np.zeros(6)]))
    plant, context, torques, _ = simulate_free_floating(vehicle, reference, start, 6.0, 1e-6)
    q = plant.GetPositions(context)[arm_indices(plant)]
    v = plant.GetVelocities(context)[arm_indices(plant)]
    # e(t) = e0 (1 + wn t) exp(-wn t) when unsaturated: 0.3 rad -> 2e-10 rad after 6 s. The
    # torques stay inside the effort limits: in the mission the Saturation would not act.
    np.testing.assert_allclose(q, target, atol=1e-4)
    np.testing.assert_allclose(v, 0.0, atol=1e-4)
    limits = torque_limits(plant)[:, None]
    assert np.all(np.abs(torques.data()) <= limits + 1e-12)
    assert np.abs(torques.data()).max() > 0.01  # it did work to get there
    base = plant.GetPositions(context)[vehicle.plant_indices(plant)]
    assert np.abs(base[3:]).max() > 1e-3  # the base turned in reaction: it floats


def test_momentum_is_conserved_during_a_free_floating_reach(vehicle):
    stowed = np.array(vehicle.stowed_joints)
    reach = np.array([0.4, -0.3, 0.9])  # swung out in yaw and unfolded
    reference = MinimumJerkReference(stowed, reach, 5.0)
    plant, context, torques, momenta = simulate_free_floating(vehicle, reference, stowed, 6.0, 1e-6)
    assert len(momenta) > 50
    # Internal torques only: the spatial momentum of base + arm about the world origin stays zero.
    assert np.abs(momenta).max() < 1e-6, np.abs(momenta).max()
    assert np.all(np.abs(torques.data()) <= torque_limits(plant)[:, None] + 1e-12)
    q = plant.GetPositions(context)
    np.testing.assert_allclose(q[arm_indices(plant)], reach, atol=1e-3)
    base = q[vehicle.plant_indices(plant)]
    assert np.linalg.norm(base[:3]) > 5e-3, base  # the base recoiled by millimetres or more
    assert np.abs(base[3:]).max() > math.radians(0.5), base


def test_held_at_the_control_period_the_reach_ends_where_the_continuous_law_does(vehicle):
    """The mission's digital controller (torque sampled and held every control_period): the
    free-floating reach ends on its target as the continuous law's does (the difference, the
    hold's, is far below the grasp distance at the tool), and the held torques, internal, still
    conserve the momentum."""
    period = load_scenario("debris3d").simulation.control_period
    stowed = np.array(vehicle.stowed_joints)
    reach = np.array([0.4, -0.3, 0.9])
    runs = {}
    for label, hold in (("continuous", None), ("held", period)):
        reference = MinimumJerkReference(stowed, reach, 5.0)
        runs[label] = simulate_free_floating(vehicle, reference, stowed, 6.0, 1e-6, hold)
    plant, context, torques, momenta = runs["held"]
    assert np.abs(momenta).max() < 1e-6, np.abs(momenta).max()
    assert np.all(np.abs(torques.data()) <= torque_limits(plant)[:, None] + 1e-12)
    # Piecewise constant: logged every 0.01 s, the torque changes at most once per control step.
    changes = np.count_nonzero(np.any(np.diff(torques.data(), axis=1) != 0, axis=0))
    assert 0 < changes <= round(6.0 / period), changes
    q_held = plant.GetPositions(context)
    q_continuous = runs["continuous"][0].GetPositions(runs["continuous"][1])
    # 1 s after the reach: 0.09 mrad from the target and from the continuous law's configuration
    # (base included) at the default 0.05 s, about proportional to the period.
    np.testing.assert_allclose(q_held[arm_indices(plant)], reach, atol=3e-4)
    np.testing.assert_allclose(q_held, q_continuous, atol=3e-4)


@pytest.mark.parametrize("gains", [(0.0, ZETA), (WN, np.inf), ("4", ZETA), (WN, None)])
def test_gains_that_are_not_finite_positive_numbers_are_named(vehicle, gains):
    plant = make_plant(vehicle)
    with pytest.raises(ValueError, match="natural_frequency and damping_ratio must be finite"):
        ArmController(plant, arm_indices(plant), *gains)


def test_the_base_reaction_keeps_a_resting_base_still_while_the_arm_moves(vehicle):
    """arm.base "held": with `base_reaction` applied to the base at rest, the arm accelerates as
    commanded and the base not at all (the arm's swing, its Coriolis terms included, is
    cancelled); the output is in the coordinates `reaction_map` gives."""
    plant = make_plant(vehicle)
    base = vehicle.plant_indices(plant)
    controller, to_plant = held_controller(vehicle, plant)
    assert controller.base_reaction_port.size() == 6
    state = plant_state(
        vehicle,
        plant,
        arm=[0.3, -1.2, 2.0],
        arm_rates=[0.2, -0.1, 0.15],
        base=[0.5, -0.3, 1.0, 0.1, -0.2, 0.7],
    )
    reference = [0.35, -1.15, 1.95, 0.25, -0.12, 0.1, 0.3, -0.2, 0.25]
    context = controller.CreateDefaultContext()
    controller.state_port.FixValue(context, state)
    controller.arm_reference_port.FixValue(context, reference)
    reaction = controller.base_reaction_port.Eval(context)
    assert np.abs(reaction).max() > 1e-3  # the arm's swing pushes the base
    applied = to_plant @ reaction
    torque = controller.control(state, reference, applied)
    accelerations = plant_accelerations(plant, state, torque, applied)
    np.testing.assert_allclose(accelerations[base], 0.0, atol=1e-9)
    q, v = state[:9][arm_indices(plant)], state[9:][arm_indices(plant)]
    reference = np.array(reference)
    expected = reference[6:] + WN**2 * (reference[:3] - q) + 2 * ZETA * WN * (reference[3:6] - v)
    np.testing.assert_allclose(accelerations[arm_indices(plant)], expected, atol=1e-9)


def test_the_base_reaction_is_zero_while_the_arm_rests_stowed(vehicle):
    """During a transfer the base turns and the arm rests stowed: no reaction to cancel (the
    transfer's feed-forward already carries the body's own bias), and no such port unless asked."""
    plant = make_plant(vehicle)
    assert make_controller(plant).base_reaction_port is None
    controller, _ = held_controller(vehicle, plant)
    state = plant_state(
        vehicle,
        plant,
        arm=vehicle.stowed_joints,
        base=[0.5, -0.3, 1.0, 0.1, -0.2, 0.7],
        base_rates=[0.01, 0.02, -0.01, 0.03, -0.02, 0.05],
    )
    hold = [*vehicle.stowed_joints, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(controller.base_reaction(state, hold), 0.0, atol=1e-12)


def test_the_base_reaction_leaves_a_turning_base_its_own_motion(vehicle):
    """Base and arm both moving: the reaction cancels the arm's share only (its swing and the
    Coriolis terms of base and arm rates together), so the base accelerates as it would with the
    arm rigid: -M_bb^-1 C_b(q, [v_b; 0])."""
    plant = make_plant(vehicle)
    base = vehicle.plant_indices(plant)
    controller, to_plant = held_controller(vehicle, plant)
    state = plant_state(
        vehicle,
        plant,
        arm=[0.3, -1.2, 2.0],
        arm_rates=[0.2, -0.1, 0.15],
        base=[0.5, -0.3, 1.0, 0.1, -0.2, 0.7],
        base_rates=[0.01, 0.02, -0.01, 0.05, -0.04, 0.06],
    )
    reference = [0.35, -1.15, 1.95, 0.25, -0.12, 0.1, 0.3, -0.2, 0.25]
    applied = to_plant @ controller.base_reaction(state, reference)
    torque = controller.control(state, reference, applied)
    context = plant.CreateDefaultContext()
    still = state.copy()
    still[9 + arm_indices(plant)] = 0.0
    plant.SetPositionsAndVelocities(context, still)
    M = plant.CalcMassMatrix(context)
    own = -np.linalg.solve(M[np.ix_(base, base)], plant.CalcBiasTerm(context)[base])
    assert np.abs(own).max() > 1e-4  # the turning base has a motion of its own
    accelerations = plant_accelerations(plant, state, torque, applied)
    np.testing.assert_allclose(accelerations[base], own, atol=1e-9)
