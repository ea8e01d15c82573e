"""Constraint functions as MathematicalProgram callbacks: vectorised values with their Jacobians.

A `Residual` maps a flat vector z of decision variables to values that must be >= 0 (or = 0) and
gives the Jacobian d(values)/dz with its sparsity pattern. `autodiff` is the callback handed to
MathematicalProgram: IPOPT calls it with AutoDiffXd inputs, and one numpy evaluation per family
replaces hundreds of per-knot Python calls. The vehicles' capture constraints
(`mission.vehicles.constraints`) and the leg transcription's residuals (`mission.legs.residuals`)
are Residuals.

Values are scaled to be dimensionless and O(1) near activity (distances over their limit), so one
constraint tolerance means the same for every family.
"""

from __future__ import annotations

import abc

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff


class Residual(abc.ABC):
    """A family of constraint values with its Jacobian; subclasses set `num_values`,
    `num_variables` and implement `values_and_jacobian`."""

    num_values: int
    num_variables: int

    @abc.abstractmethod
    def values_and_jacobian(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values (num_values,) and Jacobian (num_values, num_variables) at z."""

    def values(self, z) -> np.ndarray:
        return self.values_and_jacobian(np.asarray(z, float))[0]

    def autodiff(self, z):
        if z.dtype != object:
            return self.values(z)
        value, jacobian = self.values_and_jacobian(ExtractValue(z).ravel())
        gradient = ExtractGradient(z)
        # Solvers seed a binding's variables with the identity: then the chain rule is a no-op
        # (and a BLAS product of this size, threaded, costs more than the residual itself).
        if not _is_identity(gradient):
            jacobian = jacobian @ gradient
        return InitializeAutoDiff(value, jacobian).ravel()

    def scalar_autodiff(self, z):
        """`autodiff` for a one-value family used as a cost (MathematicalProgram wants a scalar)."""
        return self.autodiff(z)[0]

    def sparsity(self) -> list[tuple[int, int]]:
        """(row, column) pairs of the Jacobian's structural nonzeros."""
        rows, cols = np.nonzero(self._pattern())
        return list(zip(rows.tolist(), cols.tolist()))

    def _pattern(self) -> np.ndarray:
        """The Jacobian's nonzeros at three seeded probes: one probe could meet a true derivative
        that happens to vanish there, and a pattern that drops it would zero it in the solver.
        Beyond the first probe, entries below 1e-12 of the largest count as rounding (the complex
        step leaves ~1e-16 at structural zeros)."""
        rng = np.random.default_rng(0)
        pattern = self.values_and_jacobian(rng.uniform(0.3, 0.7, self.num_variables))[1] != 0
        for _ in range(2):
            jacobian = self.values_and_jacobian(rng.uniform(-1.0, 1.0, self.num_variables))[1]
            pattern |= np.abs(jacobian) > 1e-12 * max(1.0, float(np.abs(jacobian).max()))
        return pattern


def _is_identity(matrix: np.ndarray) -> bool:
    # n ones on the diagonal and nothing else, without allocating an identity to compare with.
    n = matrix.shape[0]
    return (
        matrix.shape == (n, n)
        and np.count_nonzero(matrix) == n
        and bool((matrix.diagonal() == 1.0).all())
    )
