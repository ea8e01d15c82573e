"""Arm joint control on a free-floating base: computed torque on the reduced arm dynamics.

The plant's equations of motion, split into the base coordinates b (the vehicle's q) and the arm
joints a (both index sets of the plant's velocities):

    [M_bb M_ba] [v_b']   [C_b]   [u_b]
    [M_ab M_aa] [v_a'] + [C_a] = [tau]       C = C(q, v) v - tau_g (the bias; no gravity here)

With the base floating free (u_b = 0, thrusters off during a capture) the first row gives
v_b' = -M_bb^-1 (M_ba v_a' + C_b), and the arm joints feel

    H v_a' + c = tau,    H = M_aa - M_ab M_bb^-1 M_ba,    c = C_a - M_ab M_bb^-1 C_b,

so the base's reaction to the arm (it recoils as the arm swings) is inside H and c. The law is
computed torque on these reduced dynamics:

    tau = H (a_ref + K_p e + K_d e') + c,   e = q_ref - q_a,   K_p = wn^2, K_d = 2 zeta wn,

which makes every joint's error a critically damped (zeta = 1) second-order system of bandwidth
wn. The mission Diagram saturates tau to the actuators' effort limits with Drake's `Saturation`
after this system (diagrams/arm_loop.py). Using M_aa alone (the fixed-base law) would mistake
the arm's inertia: H < M_aa, as part of each joint's torque goes into moving the base.

With the thrusters on (a transfer, the arm held stowed) the base's generalized force u_b enters
the arm's side as M_ab M_bb^-1 u_b. Left out, it is a disturbance the PD terms reject only to
|H^-1 M_ab M_bb^-1 u_b| / wn^2 in steady state: on the spatial model stowed, up to 0.07 rad of
shoulder yaw at the 1 N force bound with wn = 4 rad/s (the folded arm's yaw inertia H is small). So the law
reads the plant's applied generalized force (optional input `applied_generalized_force`, nv; zero
when unconnected) and puts it into the bias, c = (C_a - u_a) - M_ab M_bb^-1 (C_b - u_b): the arm's
acceleration is then the commanded one whatever the thrusters do, and the stowed pose holds. The
mission Diagram feeds it the thrusters' command of the same control step (what the flight
computer knows), not the disturbance.

With the base held (arm.base "held": the thrusters keep holding the pose while the arm moves)
the optional output `base_reaction` gives the base force that cancels the arm's reaction at the
commanded acceleration a_cmd = a_ref + K_p e + K_d e' (`mission.vehicles.held_base`). The
mission Diagram adds it to the tracker's hold command before the saturation, so the base stays
still up to the hold's PD, and feeds the sum back as the applied force above, so the arm's law
stays exact (diagrams/arm_loop.py). It reads no applied force itself (no algebraic loop), and it
is zero while the arm rests stowed.

M and C are evaluated in the controller's own context of the plant (created once, so no
allocation per step), with its parameters set once by `configure_context` (e.g. the planar
vehicle's composite mass properties, which `vehicle.prepare_context` writes into a context).
The plant's actuators must be exactly the arm joints, in `arm_indices` order: the output feeds
the plant's actuation input port.

The law is a function of its inputs only (no state of its own): the mission Diagram makes it
digital by sampling its output with a ZeroOrderHold every `simulation.control_period`
(diagrams/arm_loop.py), so it runs once per control step, not at every derivative of the plant.
Cost per evaluation of `control` (this project's 2-core machine, load average about 1): 36 us on
the planar model, 44-46 us on the spatial one, of which M and C take 6-9 us and the vector solve
with M_bb 6-10 us; the rest is NumPy's per-call overhead on small arrays, which is why the law
makes one product and one solve and permutes nothing when the base comes first. The port
evaluations add about 4 us.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from mission.number_kinds import is_number
from mission.vehicles.held_base import reaction_force


class ArmController(LeafSystem):
    """Inputs `state` (nq + nv, the plant's state), `arm_reference` (3 na = [q_ref, v_ref, a_ref]
    of the arm joints) and, optional, `applied_generalized_force` (nv, what the plant's port of
    that name receives: thrusters, disturbance); output `arm_torque` (na, unsaturated), for the
    plant's actuation input."""

    def __init__(
        self,
        plant: MultibodyPlant,
        arm_indices,
        natural_frequency: float,
        damping_ratio: float,
        *,
        configure_context: Callable | None = None,
        reaction_map=None,
    ):
        """
        Args:
            plant: a finalized plant of the simulated model (the Diagram's own plant will do: the
                controller only reads it through its own context).
            arm_indices: the arm joints' indices in the plant's positions (= velocities), in the
                plant's actuator order.
            natural_frequency: wn [rad/s] > 0.
            damping_ratio: zeta > 0.
            configure_context: called once as `configure_context(plant, context)` on the
                controller's context, to give it the simulation context's parameters.
            reaction_map: (n, nv) from the plant's generalized forces to the n the
                `base_reaction` output is in (the vehicle's); no such output when None.
        """
        super().__init__()
        if plant.num_positions() != plant.num_velocities():
            raise ValueError("ArmController needs q' = v (as many positions as velocities)")
        nv = plant.num_velocities()
        arm = np.asarray(arm_indices).ravel()
        if arm.size and not np.issubdtype(arm.dtype, np.integer):
            raise ValueError(f"arm_indices must be integer velocity indices, got {arm_indices}")
        arm = arm.astype(int)
        na = len(arm)
        if na == 0 or len(set(arm.tolist())) != na or arm.min() < 0 or arm.max() >= nv:
            raise ValueError(f"arm_indices must be distinct velocity indices (< {nv}), got {arm}")
        self._check_actuators(plant, arm)
        gains = (natural_frequency, damping_ratio)
        if not all(is_number(x) and 0 < x < math.inf for x in gains):
            raise ValueError(
                f"natural_frequency and damping_ratio must be finite and > 0, got {natural_frequency}, "
                f"{damping_ratio}"
            )
        self.plant = plant
        self.arm_indices = arm
        self.base_indices = np.setdiff1d(np.arange(nv), arm)
        # M and the bias in [base, arm] order. Every built-in vehicle already has its base first,
        # so then nothing is permuted; otherwise one `take` (cheaper than four np.ix_ selections).
        self._order = np.concatenate([self.base_indices, arm])
        identity = np.array_equal(self._order, np.arange(nv))
        self._flat_order = None if identity else (self._order[:, None] * nv + self._order).ravel()
        self._nb = nv - na
        # No gravity in free space: skip its (small) cost then, keep it for a general plant.
        self._gravity = bool(np.any(plant.gravity_field().gravity_vector()))
        # The arm's [q, v] in the plant state, gathered in one `take`.
        self._arm_state = np.concatenate([arm, plant.num_positions() + arm])
        # [0_b, a]: the commanded arm acceleration padded with the base's zeros, so that one
        # product M w + bias gives both M_ba a + C_b and M_aa a + C_a (a buffer: no allocation).
        self._padded = np.zeros(nv)
        self.kp = float(natural_frequency) ** 2
        self.kd = 2.0 * float(damping_ratio) * float(natural_frequency)
        self.plant_context = plant.CreateDefaultContext()
        if configure_context is not None:
            configure_context(plant, self.plant_context)
        self.state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self.arm_reference_port = self.DeclareVectorInputPort("arm_reference", 3 * na)
        self.applied_force_port = self.DeclareVectorInputPort("applied_generalized_force", nv)
        self.arm_torque_port = self.DeclareVectorOutputPort(
            "arm_torque",
            BasicVector(na),
            self._calc_arm_torque,
            # The torque depends on the inputs only (no state, time or parameters of its own).
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )
        self.base_reaction_port = None
        if reaction_map is not None:
            self._declare_base_reaction(np.asarray(reaction_map, float))

    def _declare_base_reaction(self, reaction_map: np.ndarray) -> None:
        nv = self.plant.num_velocities()
        if reaction_map.ndim != 2 or reaction_map.shape[1] != nv:
            raise ValueError(f"reaction_map must be (n, {nv}), got shape {reaction_map.shape}")
        self._reaction_map = reaction_map
        self.base_reaction_port = self.DeclareVectorOutputPort(
            "base_reaction",
            BasicVector(reaction_map.shape[0]),
            self._calc_base_reaction,
            # Not the applied force: the thrusters' command it joins feeds that input.
            prerequisites_of_calc={
                self.input_port_ticket(self.state_port.get_index()),
                self.input_port_ticket(self.arm_reference_port.get_index()),
            },
        )

    @staticmethod
    def _check_actuators(plant: MultibodyPlant, arm: np.ndarray) -> None:
        """The actuation matrix B (nv, nu) must select exactly the arm joints, in order."""
        expected = np.zeros((plant.num_velocities(), len(arm)))
        expected[arm, np.arange(len(arm))] = 1.0
        actual = plant.MakeActuationMatrix()
        if actual.shape != expected.shape or not np.array_equal(actual, expected):
            names = [
                plant.get_joint_actuator(index).joint().name()
                for index in plant.GetJointActuatorIndices()
            ]
            raise ValueError(
                "ArmController: the plant's actuators must be the arm joints (velocity indices "
                f"{arm.tolist()}) in that order; the plant actuates {names}"
            )

    def _dynamics(self, state, applied_force) -> tuple[np.ndarray, np.ndarray]:
        """M and the bias C - tau_g - tau_applied at this plant state, both in [base, arm]
        order."""
        plant, context = self.plant, self.plant_context
        plant.SetPositionsAndVelocities(context, state)
        M = plant.CalcMassMatrix(context)
        bias = plant.CalcBiasTerm(context)
        if self._gravity:
            bias = bias - plant.CalcGravityGeneralizedForces(context)
        if applied_force is not None:
            bias = bias - applied_force
        if self._flat_order is None:
            return M, bias
        return M.take(self._flat_order).reshape(M.shape), bias[self._order]

    def reduced_dynamics(self, state, applied_force=None) -> tuple[np.ndarray, np.ndarray]:
        """(H, c) of the arm joints on the free-floating base at this plant state, with the
        plant's applied generalized force (nv; zero when None) inside c."""
        nb = self._nb
        M, bias = self._dynamics(state, applied_force)
        M_ab = M[nb:, :nb]
        # One solve with M_bb for both M_ba and C_b.
        X = np.linalg.solve(M[:nb, :nb], np.column_stack([M[:nb, nb:], bias[:nb]]))
        H = M[nb:, nb:] - M_ab @ X[:, :-1]
        c = bias[nb:] - M_ab @ X[:, -1]
        return H, c

    def control(self, state, arm_reference, applied_force=None) -> np.ndarray:
        """The arm torque (na) [N m] for one plant state, [q_ref, v_ref, a_ref] and applied
        generalized force (nv; zero when None)."""
        state, acceleration, applied_force = self._commanded(state, arm_reference, applied_force)
        nb = self._nb
        # H a + c without forming H: with r = M [0; a] + bias = [M_ba a + C_b; M_aa a + C_a] and
        # y = M_bb^-1 r_b, tau = r_a - M_ab y (one product, one vector solve per control step).
        M, bias = self._dynamics(state, applied_force)
        padded = self._padded
        padded[nb:] = acceleration
        r = M @ padded + bias
        y = np.linalg.solve(M[:nb, :nb], r[:nb])
        return r[nb:] - M[nb:, :nb] @ y

    def base_reaction(self, state, arm_reference) -> np.ndarray:
        """u_react (n, through `reaction_map`): the base force that keeps the base still while
        the arm follows its commanded acceleration (`mission.vehicles.held_base`)."""
        state, acceleration, _ = self._commanded(state, arm_reference, None)
        base = self._order[: self._nb]
        force = np.zeros(len(self._order))
        force[base] = reaction_force(
            self.plant, self.plant_context, state, base, self.arm_indices, acceleration
        )
        return self._reaction_map @ force

    def _commanded(self, state, arm_reference, applied_force):
        """(state, the commanded arm acceleration a_cmd, applied force) as float arrays, each
        checked for its size and finiteness."""
        state = np.asarray(state, float)
        reference = np.asarray(arm_reference, float)
        na, nv = len(self.arm_indices), len(self._order)
        sizes = [("state", state, 2 * nv), ("arm_reference", reference, 3 * na)]
        if applied_force is not None:
            applied_force = np.asarray(applied_force, float)
            sizes.append(("applied_force", applied_force, nv))
        for name, value, size in sizes:
            if value.shape != (size,):
                raise ValueError(
                    f"ArmController: {name} has shape {value.shape}, expected ({size},)"
                )
        if not np.isfinite(state).all():  # Drake would stop the process on it (SystemExit)
            raise ValueError(f"ArmController: the plant state is not finite: {state}")
        for name, value, _ in sizes[1:]:  # a NaN torque would make the next state NaN
            if not np.isfinite(value).all():
                raise ValueError(f"ArmController: {name} is not finite: {value}")
        arm = state.take(self._arm_state)
        error = reference[: 2 * na] - arm  # [q_ref - q, v_ref - v]
        acceleration = reference[2 * na :] + self.kp * error[:na] + self.kd * error[na:]
        return state, acceleration, applied_force

    def _calc_arm_torque(self, context, output) -> None:
        applied = self.applied_force_port
        output.SetFromVector(
            self.control(
                self.state_port.Eval(context),
                self.arm_reference_port.Eval(context),
                applied.Eval(context) if applied.HasValue(context) else None,
            )
        )

    def _calc_base_reaction(self, context, output) -> None:
        output.SetFromVector(
            self.base_reaction(self.state_port.Eval(context), self.arm_reference_port.Eval(context))
        )
