"""The learned leg model (docs/method.md, section 4.4): a leg's TOA, with an honest uncertainty,
and its arrival state, predicted from the legs solved so far in the planning run.

Features of a leg (start state x0 -> capture of target p_WT), all in the frame of the straight
line from the start to the capture point, asked of the vehicle where the vehicles differ
(`headings_towards`, `capture_poses`, `attitude_changes`, `position`, for all legs at once):
    sqrt(L)      L the length of the path around the keep-outs (mission.planning.leg_geometry);
                 the energy-time optimum of a rest-to-rest transfer has TOA ~ sqrt(L)
    detour       L minus the straight length
    turn         the attitude change from x0 to the capture pose's heading [rad]
    v_along      start velocity along the line [m/s]
    v_across     start velocity across it [m/s]
    rate         norm of the start attitude rates [rad/s]
    axis         largest |component| of the line's direction (per-axis bounds favour diagonals)
The arrival state predicted is the capture pose at rest whose heading looks at the target from
the path's last waypoint: the straight line's, or the tangent point leaving the last keep-out.

The TOA model is a Gaussian process with an explicit linear mean in (1, sqrt(L))
(Rasmussen and Williams 2006, section 2.7: the mean's coefficients have a flat prior and their
uncertainty enters the prediction's variance) and a squared-exponential kernel on the
features in fixed units (FEATURE_SCALES). Its two shape hyperparameters (length scale, noise-to-signal ratio) are
the best of a fixed grid by restricted marginal likelihood, with the signal variance profiled out,
so that a fit is deterministic and costs a few Cholesky factorisations of the n x n kernel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mission.planning.leg_geometry import KeepOuts, keep_out_paths

FEATURES = ("sqrt_length", "detour", "turn", "v_along", "v_across", "rate", "axis")
BASIS = (0,)  # the features in the linear mean, after the constant: TOA = a + b sqrt(L)
# The kernel's unit of each feature: [sqrt(m), m, rad, m/s, m/s, rad/s, -]. Fixed, not the data's
# spread, so that a length scale means the same whatever legs the model has seen so far.
FEATURE_SCALES = np.array([0.5, 0.5, 1.0, 0.05, 0.05, 0.1, 0.2])
LENGTH_SCALES = (0.5, 1.0, 2.0, 4.0, 8.0)  # kernel length scales [standardised units]
NOISE_RATIOS = (1e-3, 1e-2, 1e-1, 1.0, 10.0)  # noise variance over signal variance
MIN_LEGS = 8  # fewer legs fit the linear mean only (a GP needs some data to shape)
CHUNK = 4096  # predictions per block (memory)


class LegFeatures:
    """Features and predicted arrival states of legs, for one vehicle among fixed keep-outs."""

    def __init__(self, vehicle, keep_outs: KeepOuts):
        self.vehicle = vehicle
        self.keep_outs = keep_outs

    def __call__(self, starts, targets) -> tuple[np.ndarray, np.ndarray]:
        """(features (N, 7), predicted arrival states (N, nx)) of the legs starts[i] -> targets[i]."""
        vehicle = self.vehicle
        starts = np.atleast_2d(np.asarray(starts, float))
        targets = np.atleast_2d(np.asarray(targets, float))
        nq = vehicle.num_positions
        p0 = vehicle.position(starts)
        aim = vehicle.position(
            vehicle.capture_poses(targets, vehicle.headings_towards(p0, targets))
        )
        first = keep_out_paths(p0, aim, self.keep_outs)
        headings = vehicle.headings_towards(first.waypoint, targets)
        q_arrival = vehicle.capture_poses(targets, headings)
        paths = keep_out_paths(p0, vehicle.position(q_arrival), self.keep_outs)
        turn = np.linalg.norm(vehicle.attitude_changes(starts[:, :nq], headings), axis=1)
        line = vehicle.position(q_arrival) - p0
        direction = line / np.maximum(np.linalg.norm(line, axis=1), 1e-9)[:, None]
        velocity = starts[:, nq : nq + vehicle.position_dims]
        along = np.einsum("ij,ij->i", velocity, direction)
        across = np.linalg.norm(velocity - along[:, None] * direction, axis=1)
        rates = starts[:, nq + np.array(vehicle.attitude_indices, dtype=int)]
        features = np.column_stack(
            [
                np.sqrt(paths.length),
                paths.length - paths.straight,
                turn,
                along,
                across,
                np.linalg.norm(rates, axis=1),
                np.abs(direction).max(axis=1),
            ]
        )
        arrival = np.hstack([q_arrival, np.zeros((len(starts), vehicle.num_velocities))])
        return features, arrival


@dataclass(frozen=True)
class TOAPrediction:
    mean: np.ndarray  # (N,) predicted TOA [s]
    std: np.ndarray  # (N,) its standard deviation, the model's unexplained scatter included [s]


class TOAModel:
    """GP regression of TOA on leg features with an explicit linear mean (module docstring).

    Each fit searches the hyperparameter grid from the previous fit's point: its neighbours on
    the grid (3 x 3) while one of them is better, so a refit after a few more legs costs about
    nine factorisations, and a fit is a deterministic function of the legs and the previous fit.
    """

    def __init__(self):
        self.fitted = False
        self._grid_point = (len(LENGTH_SCALES) // 2, len(NOISE_RATIOS) // 2)

    def fit(self, features: np.ndarray, toa: np.ndarray) -> TOAModel:
        X = np.asarray(features, float)
        y = np.asarray(toa, float)
        self.shift = X.mean(axis=0)  # centres the linear mean (its conditioning only)
        Z = (X - self.shift) / FEATURE_SCALES
        H = _basis(Z)
        if len(y) < max(MIN_LEGS, H.shape[1] + 2):
            self._fit_linear(Z, H, y)
        else:
            squared = _squared_distances(Z, Z)
            scores: dict[tuple[int, int], float] = {}
            point = self._grid_point
            while True:
                for neighbour in _neighbours(point):
                    if neighbour not in scores:
                        fit = _gp_fit(squared, H, y, *_grid_values(neighbour))
                        scores[neighbour] = -np.inf if fit is None else fit.likelihood
                best = max(_neighbours(point), key=lambda p: (scores[p], p))
                if best == point:
                    break
                point = best
            self._grid_point = point
            self._use(Z, _gp_fit(squared, H, y, *_grid_values(point)))
        self.fitted = True
        return self

    def _fit_linear(self, Z, H, y) -> None:
        """Least squares on the basis, its residual scatter as the noise (no kernel)."""
        beta, *_ = np.linalg.lstsq(H, y, rcond=None)
        dof = max(len(y) - H.shape[1], 1)
        residual = y - H @ beta
        self.length_scale, self.ratio = None, None
        self.noise = max(float(residual @ residual / dof), 1e-6)
        self.beta, self.Z = beta, Z
        self.cov_beta = self.noise * np.linalg.pinv(H.T @ H)

    def _use(self, Z, fit: _GPFit) -> None:
        self.length_scale, self.ratio = fit.length_scale, fit.ratio
        # Leave-one-out check of the stated uncertainty (closed form for a GP: residual
        # alpha_i / [K^-1]_ii, variance signal / [K^-1]_ii): where the legs left out miss by more
        # than their standard deviations say, the variance is scaled up to match them.
        diagonal = (fit.L_inv**2).sum(axis=0)
        z2 = fit.alpha**2 / (diagonal * fit.signal)
        self.calibration = max(1.0, float(np.mean(z2)))
        self.signal = fit.signal * self.calibration
        self.noise = self.signal * fit.ratio
        self.Z, self.L_inv, self.Ki_H = Z, fit.L_inv, fit.Ki_H
        self.A_inv, self.beta, self.alpha = np.linalg.inv(fit.A), fit.beta, fit.alpha

    def predict(self, features: np.ndarray) -> TOAPrediction:
        """Mean and standard deviation of the TOA of legs with these features."""
        X = np.atleast_2d(np.asarray(features, float))
        means, stds = [np.zeros(0)], [np.zeros(0)]
        for start in range(0, len(X), CHUNK):
            mean, var = self._predict_block(
                (X[start : start + CHUNK] - self.shift) / FEATURE_SCALES
            )
            means.append(mean)
            stds.append(np.sqrt(np.maximum(var, 0.0)))
        return TOAPrediction(np.concatenate(means), np.concatenate(stds))

    def _predict_block(self, Z: np.ndarray):
        H = _basis(Z)
        if self.length_scale is None:
            mean = H @ self.beta
            return mean, self.noise + np.einsum("ij,jk,ik->i", H, self.cov_beta, H)
        k = np.exp(-0.5 * _squared_distances(Z, self.Z) / self.length_scale**2)  # (N, n)
        mean = H @ self.beta + k @ self.alpha
        v = self.L_inv @ k.T  # L^-1 k*
        R = H.T - self.Ki_H.T @ k.T  # (p, N)
        explained = 1.0 - np.einsum("ij,ij->j", v, v)
        basis_var = np.einsum("ij,ik,kj->j", R, self.A_inv, R)
        return mean, self.signal * (explained + basis_var + self.ratio)


@dataclass(frozen=True)
class _GPFit:
    length_scale: float
    ratio: float
    signal: float  # profiled signal variance [s^2]
    likelihood: float  # restricted log marginal likelihood
    L_inv: np.ndarray  # inverse Cholesky factor of the unit-signal kernel plus noise
    Ki_H: np.ndarray
    A: np.ndarray  # H^T K^-1 H
    beta: np.ndarray
    alpha: np.ndarray  # K^-1 (y - H beta)


def _gp_fit(squared, H, y, ell: float, ratio: float) -> _GPFit | None:
    """The GP of one hyperparameter point, its signal variance profiled; None if singular."""
    K = np.exp(-0.5 * squared / ell**2) + ratio * np.eye(len(y))
    try:
        L_inv = np.linalg.inv(np.linalg.cholesky(K))
    except np.linalg.LinAlgError:
        return None
    Ki_H = L_inv.T @ (L_inv @ H)
    A = H.T @ Ki_H
    sign, logdet_A = np.linalg.slogdet(A)
    if sign <= 0:
        return None
    beta = np.linalg.solve(A, Ki_H.T @ y)
    residual = y - H @ beta
    alpha = L_inv.T @ (L_inv @ residual)
    dof = max(len(y) - H.shape[1], 1)
    signal = float(residual @ alpha) / dof
    if signal <= 0:
        return None
    logdet_K = -2.0 * np.log(np.diag(L_inv)).sum()
    likelihood = -0.5 * (dof * np.log(signal) + logdet_K + logdet_A)
    return _GPFit(ell, ratio, signal, likelihood, L_inv, Ki_H, A, beta, alpha)


def _grid_values(point: tuple[int, int]) -> tuple[float, float]:
    return LENGTH_SCALES[point[0]], NOISE_RATIOS[point[1]]


def _neighbours(point: tuple[int, int]) -> list[tuple[int, int]]:
    i, j = point
    return [
        (a, b)
        for a in range(max(i - 1, 0), min(i + 2, len(LENGTH_SCALES)))
        for b in range(max(j - 1, 0), min(j + 2, len(NOISE_RATIOS)))
    ]


def _basis(Z: np.ndarray) -> np.ndarray:
    return np.column_stack([np.ones(len(Z)), Z[:, BASIS]])


def _squared_distances(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    d2 = (A**2).sum(1)[:, None] + (B**2).sum(1)[None, :] - 2.0 * A @ B.T
    return np.maximum(d2, 0.0)


@dataclass(frozen=True)
class LegPrediction:
    toa: np.ndarray  # (N,) mean TOA [s]
    toa_std: np.ndarray  # (N,) [s]
    arrival: np.ndarray  # (N, nx) predicted arrival states


class LegModel:
    """Predicts legs from the legs solved so far: TOA with its uncertainty, and arrival states.

    Args:
        vehicle: the scenario's vehicle (mission.vehicles).
        keep_outs: the scenario's keep-out spheres.
    """

    def __init__(self, vehicle, keep_outs: KeepOuts):
        self.features = LegFeatures(vehicle, keep_outs)
        self.toa = TOAModel()
        self.legs = 0  # legs the model was fitted on

    @classmethod
    def of(cls, scenario, vehicle) -> LegModel:
        return cls(vehicle, KeepOuts.of(scenario))

    @property
    def fitted(self) -> bool:
        return self.toa.fitted

    def fit(self, legs) -> LegModel:
        """Fits the TOA model to the successful legs (LegResult, from their own start states)."""
        solved = [leg for leg in legs if leg.success]
        if len(solved) < 2:
            return self
        features, _ = self.features(
            [leg.start_state for leg in solved], [leg.target for leg in solved]
        )
        self.toa.fit(features, np.array([leg.toa for leg in solved]))
        self.legs = len(solved)
        return self

    def predict(self, starts, targets) -> LegPrediction:
        features, arrival = self.features(starts, targets)
        toa = self.toa.predict(features)
        return LegPrediction(toa.mean, toa.std, arrival)


def held_out_error(model: LegModel, legs, reward) -> dict:
    """The model's errors on legs it was not fitted on (successful ones): TOA, reward and
    arrival-position errors, and whether the stated TOA uncertainty is calibrated (the shares
    of legs within one and two standard deviations: 0.683 and 0.954 for a calibrated normal).

    Args:
        model: a fitted LegModel.
        legs: LegResults not among the model's training legs.
        reward: TOA [s] -> reward (the scenario's R exp(-alpha TOA)).
    """
    solved = [leg for leg in legs if leg.success]
    prediction = model.predict([leg.start_state for leg in solved], [leg.target for leg in solved])
    toa = np.array([leg.toa for leg in solved])
    error = prediction.toa - toa
    z = np.abs(error) / np.maximum(prediction.toa_std, 1e-9)
    dims = model.features.vehicle.position_dims
    arrival = np.array([leg.arrival_state[:dims] for leg in solved])
    position_error = np.linalg.norm(prediction.arrival[:, :dims] - arrival, axis=1)
    reward_error = np.array([reward(p) - reward(t) for p, t in zip(prediction.toa, toa)])
    return {
        "legs": len(solved),
        "toa_mae": float(np.mean(np.abs(error))),
        "toa_rmse": float(np.sqrt(np.mean(error**2))),
        "toa_bias": float(np.mean(error)),
        "reward_mae": float(np.mean(np.abs(reward_error))),
        "reward_relative_mae": float(
            np.mean(np.abs(reward_error) / np.array([reward(t) for t in toa]))
        ),
        "arrival_median": float(np.median(position_error)),
        "arrival_p90": float(np.quantile(position_error, 0.9)),
        "within_1_sigma": float(np.mean(z <= 1.0)),
        "within_2_sigma": float(np.mean(z <= 2.0)),
    }
