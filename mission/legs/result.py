"""A solved (or failed) leg, and its one plain-data form, which reports, the leg store and saved
plans share (`LegResult.to_dict` / `LegResult.from_dict`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mission.number_kinds import is_integer, is_number

# The scalar fields of a leg in a report, in the report's order (then the sample arrays).
REPORT_FIELDS = (
    "toa",
    "cost",
    "reward",
    "status",
    "iterations",
    "wall_s",
    "guess",
    "refinements",
    "check",
)
ARRAY_FIELDS = ("t", "q", "v", "u")
START_TOLERANCE = 1e-6  # [m, rad, m/s, rad/s] a leg starts at a state: its first knot is it
TOA_TOLERANCE = 1e-9  # relative: a leg's TOA is its last knot's time (written from it)


@dataclass(frozen=True)
class LegResult:
    """A solved (or failed) transfer: samples of q, v = q', u (first-order hold between them) in
    the vehicle's coordinates, e.g. planar q [m, m, rad], u [N, N, N m]; spatial q [m x3, rad x3],
    u [N x3, N m x3]. A successful leg has passed the independent check (mission.legs.check)."""

    success: bool
    # the solver's status of the last attempt, e.g. "Solve_Succeeded", or the independent check's
    # ("Independent_check_failed: ...") when the plant misses the leg after every refinement
    status: str
    iterations: int  # IPOPT iterations, summed over attempts
    toa: float  # time of arrival = duration of the leg
    cost: float  # J = int (u'u + w_T) dt
    reward: float  # R exp(-alpha TOA); 0 when the leg failed
    t: np.ndarray = field(repr=False)  # (N,) sample times from 0 (the transcription's nodes)
    q: np.ndarray = field(repr=False)  # (N, n)
    v: np.ndarray = field(repr=False)  # (N, n)
    u: np.ndarray = field(repr=False)  # (N, n), first-order hold between knots
    wall_s: float  # wall time of all attempts
    attempts: int
    target: np.ndarray = field(repr=False)  # p_WT [m]
    guess: str = "cold"  # the accepted attempt's start: "cold" (a route) or "warm" (a solved leg)
    refinements: int = 0  # mesh refinements after the first solve until the check passed
    # the independent check's figures (LegCheck.to_dict)
    check: dict = field(default_factory=dict, repr=False)

    @property
    def start_state(self) -> np.ndarray:
        return np.concatenate([self.q[0], self.v[0]])

    def starts_at(self, state, tolerance: float = START_TOLERANCE) -> bool:
        """Whether the first knot [q, v] is `state`, each coordinate within `tolerance`."""
        return bool(np.allclose(self.start_state, state, rtol=0.0, atol=tolerance))

    @property
    def arrival_state(self) -> np.ndarray:
        return np.concatenate([self.q[-1], self.v[-1]])

    def to_dict(self, fields: tuple[str, ...] = REPORT_FIELDS) -> dict:
        """Plain JSON-ready data: `fields` (the report's by default), then t, q, v, u as lists."""
        data = {name: getattr(self, name) for name in fields}
        data.update({name: getattr(self, name).tolist() for name in ARRAY_FIELDS})
        return data

    @classmethod
    def from_dict(cls, data: dict, target) -> LegResult:
        """The leg that `to_dict` wrote (a report's or a leg store's), for the target p_WT [m].

        A missing `reward` reads as 0.0 (the leg store keeps none: its reader recomputes it from
        its own scenario), a missing `attempts` (a report's leg) as 1. Every number must be
        finite and of its type (a count an integer, not a string or a bool), the knot times
        must increase from 0 to the TOA, and q, v and u must have one row per knot and equal
        widths. A
        missing `guess`, `refinements` or `check` (a report written before they existed) reads as
        "cold", 0 and {}.

        Raises:
            KeyError, TypeError, ValueError: naming the field that is missing or malformed.
        """
        t = _finite_array(data, "t")
        if t.ndim != 1 or len(t) < 2:
            raise ValueError(f"t has shape {t.shape}")
        if t[0] != 0.0 or not np.all(np.diff(t) > 0):
            raise ValueError("t does not increase from 0")
        arrays = {name: _finite_array(data, name) for name in ("q", "v", "u")}
        dofs = arrays["q"].shape[-1] if arrays["q"].ndim == 2 else -1
        for name, array in arrays.items():
            if array.shape != (len(t), dofs):
                raise ValueError(
                    f"{name} has shape {array.shape}: q, v and u need one row per knot "
                    f"({len(t)}) and as many columns as q"
                )
        success, status = data["success"], data["status"]
        if not isinstance(success, bool) or not isinstance(status, str):
            raise TypeError("success must be a bool and status a string")
        toa = number_field(data, "toa")
        if abs(toa - t[-1]) > TOA_TOLERANCE * max(1.0, t[-1]):
            raise ValueError(f"toa {toa} is not the last knot's time {t[-1]}")
        check = data.get("check", {})
        if not isinstance(check, dict):
            raise TypeError("check must be an object")
        return cls(
            success=success,
            status=status,
            iterations=count_field(data, "iterations"),
            toa=toa,
            cost=number_field(data, "cost"),
            reward=number_field(data, "reward", 0.0),
            t=t,
            **arrays,
            wall_s=number_field(data, "wall_s"),
            attempts=count_field(data, "attempts", 1),
            target=np.asarray(target, dtype=float),
            guess=str(data.get("guess", "cold")),
            refinements=count_field(data, "refinements", 0),
            check=check,
        )


_MISSING = object()


def number_field(data: dict, name: str, default=_MISSING) -> float:
    """data[name], a finite number (int or float, not a bool), or `default` when missing."""
    value = data[name] if default is _MISSING else data.get(name, default)
    if not is_number(value):
        raise TypeError(f"{name} must be a number, got {type(value).__name__}")
    number = float(value) if isinstance(value, float) or abs(value) < 2**1023 else math.inf
    if not math.isfinite(number):
        raise ValueError(f"{name} is {value!r:.40}, not a finite number")
    return number


def count_field(data: dict, name: str, default=_MISSING) -> int:
    """data[name], an integer >= 0 (not a bool), or `default` when missing."""
    value = data[name] if default is _MISSING else data.get(name, default)
    if not is_integer(value) or value < 0:
        raise TypeError(f"{name} must be an integer >= 0, got {value!r:.40}")
    return value


def _finite_array(data: dict, name: str) -> np.ndarray:
    """data[name] as a float array: nested lists of numbers only, every one finite."""
    try:
        array = np.asarray(data[name])
    except ValueError as error:  # ragged lists
        raise ValueError(f"{name}: {error}") from None
    if array.dtype.kind not in "iuf":  # not strings, bools, None or mixed objects
        raise TypeError(f"{name} must hold numbers only")
    array = array.astype(float)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} holds a non-finite number")
    return array
