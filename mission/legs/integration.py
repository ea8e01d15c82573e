"""The integration of a leg's plant under its inputs, for the independent check
(mission.legs.check): RK4 with the inputs a first-order hold between the leg's samples, and the
cubic Hermite path through states and rates.

RK4 steps are at most SUBSTEP seconds, aligned with the samples (the input's kinks): the error on
the project's legs is about 1e-6 m and rad (checked against 20 steps per interval and Drake's RK3
at accuracy 1e-10, which agree to 5e-10), three orders below the check's tolerances. The
integrated path between steps is the cubic Hermite of the step states and their derivatives. A
state that is not finite stops the integration with `IntegrationDiverged` before the plant sees it
(Drake refuses one with a C++ failure that ends the process's command).
"""

from __future__ import annotations

import math

import numpy as np

SUBSTEP = 0.4  # [s] longest RK4 step (0.5 s left 1.5e-6 m on a debris3d leg)


class IntegrationDiverged(ArithmeticError):
    """The plant, integrated under a leg's inputs, left the finite numbers (a model whose
    composite inertia is tiny about an axis turns faster than any step can follow)."""

    def __init__(self, time: float):
        super().__init__(f"the plant's integration diverged at t = {time:.2f} s")
        self.time = time


def _finite(x: np.ndarray, time: float) -> np.ndarray:
    if not np.all(np.isfinite(x)):  # the plant refuses a non-finite state with a C++ failure
        raise IntegrationDiverged(time)
    return x


def integrate_foh(derivatives, t, x0, u, substep: float = SUBSTEP):
    """RK4 of x' = derivatives(x, u(t)) with u linear between the samples t, in steps of at most
    `substep` aligned with the samples. Returns the states at the samples (N, m), and the step
    times, states and derivatives (S,), (S, m), (S, m) of the whole path.

    Raises:
        IntegrationDiverged: a state on the way is not finite.
    """
    t, u = np.asarray(t, float), np.asarray(u, float)
    x = np.array(x0, float)
    samples, times, states, rates = [x.copy()], [t[0]], [x.copy()], []
    for k in range(len(t) - 1):
        steps = max(1, math.ceil((t[k + 1] - t[k]) / substep - 1e-9))
        h = (t[k + 1] - t[k]) / steps
        for j in range(steps):
            a, b = j / steps, (j + 1) / steps
            u_a, u_m, u_b = (u[k] + (u[k + 1] - u[k]) * f for f in (a, 0.5 * (a + b), b))
            time = t[k] + a * (t[k + 1] - t[k])
            k1 = derivatives(_finite(x, time), u_a)
            k2 = derivatives(_finite(x + h / 2 * k1, time), u_m)
            k3 = derivatives(_finite(x + h / 2 * k2, time), u_m)
            k4 = derivatives(_finite(x + h * k3, time), u_b)
            rates.append(k1)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            times.append(t[k] + b * (t[k + 1] - t[k]))
            states.append(x.copy())
        samples.append(x.copy())
    rates.append(derivatives(_finite(x, t[-1]), u[-1]))
    return np.array(samples), np.array(times), np.array(states), np.array(rates)


def hermite_path(t, p, w, points: int) -> np.ndarray:
    """Positions (N-1, points + 1, d) on the cubic Hermite of positions p and rates w at t."""
    s = np.linspace(0.0, 1.0, points + 1)[None, :, None]
    h = np.diff(np.asarray(t, float))[:, None, None]
    p, w = np.asarray(p, float)[:, None, :], np.asarray(w, float)[:, None, :]
    return (
        (2 * s**3 - 3 * s**2 + 1) * p[:-1]
        + (s**3 - 2 * s**2 + s) * h * w[:-1]
        + (-2 * s**3 + 3 * s**2) * p[1:]
        + (s**3 - s**2) * h * w[1:]
    )
