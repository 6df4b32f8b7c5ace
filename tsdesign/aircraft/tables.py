"""Piecewise-linear look-up tables with the Stevens & Lewis extrapolation rule.

Stevens & Lewis (2nd ed., Appendix A) interpolate linearly between
breakpoints and **extrapolate linearly from the end interval** past the table
ends (their index rule ``k = fix(s)`` clamped to the first/last interval).
``numpy.interp`` clamps instead, which is wrong for these tables.  Each axis
may instead clamp on one side (S&L's thrust tables replace h < 0 by 0.01 ft).

All look-ups are vectorised over arbitrary leading shapes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput

__all__ = ["Axis", "Table1D", "Table2D"]


@dataclass(frozen=True)
class Axis:
    """Strictly increasing breakpoints and the rule at each end.

    ``below`` / ``above`` are ``"linear"`` (extrapolate from the end interval)
    or ``"clamp"`` (hold the end value).
    """

    breakpoints: np.ndarray
    below: str = "linear"
    above: str = "linear"

    def __post_init__(self) -> None:
        bp = np.asarray(self.breakpoints, dtype=float)
        if bp.ndim != 1 or bp.size < 2 or not np.all(np.diff(bp) > 0):
            raise InvalidInput(f"breakpoints must be >= 2 strictly increasing numbers, got {bp}")
        for side in (self.below, self.above):
            if side not in ("linear", "clamp"):
                raise InvalidInput(f"extrapolation must be 'linear' or 'clamp', got {side!r}")
        object.__setattr__(self, "breakpoints", bp)
        step = np.diff(bp)
        # uniform grids (all S&L tables) take the index by arithmetic, not a search
        uniform = bool(np.allclose(step, step[0], rtol=1e-12, atol=0.0))
        object.__setattr__(self, "_uniform", uniform)
        object.__setattr__(self, "_inv_step", 1.0 / step[0])
        object.__setattr__(self, "_bp_list", bp.tolist())

    def locate_scalar(self, x: float) -> tuple[int, float]:
        """:meth:`locate` for one Python float (the simulation fast path)."""
        bp = self._bp_list
        n = len(bp)
        if self.below == "clamp" and x < bp[0]:
            x = bp[0]
        if self.above == "clamp" and x > bp[-1]:
            x = bp[-1]
        if self._uniform:
            s = (x - bp[0]) * self._inv_step
            k = min(max(math.floor(s), 0), n - 2)
            return k, s - k
        k = 0
        while k < n - 2 and x >= bp[k + 1]:
            k += 1
        return k, (x - bp[k]) / (bp[k + 1] - bp[k])

    def locate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Interval index ``k`` (0 .. n-2) and fraction ``f`` with
        ``x = bp[k] + f (bp[k+1] - bp[k])``; ``f`` leaves [0, 1] only where
        the axis extrapolates."""
        bp = self.breakpoints
        n = bp.size
        if self.below == "clamp":
            x = np.maximum(x, bp[0])
        if self.above == "clamp":
            x = np.minimum(x, bp[-1])
        if self._uniform:
            s = (x - bp[0]) * self._inv_step
            k = np.clip(np.floor(s), 0, n - 2).astype(np.intp)
            return k, s - k
        k = np.clip(np.searchsorted(bp, x, side="right") - 1, 0, n - 2)
        return k, (x - bp[k]) / (bp[k + 1] - bp[k])


@dataclass(frozen=True)
class Table1D:
    """y(x) on one axis."""

    axis: Axis
    values: np.ndarray

    def __post_init__(self) -> None:
        v = np.asarray(self.values, dtype=float)
        if v.shape != self.axis.breakpoints.shape:
            raise InvalidInput(f"table has {v.shape} values for {self.axis.breakpoints.size} breakpoints")
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "_list", v.tolist())

    def scalar(self, x: float) -> float:
        k, f = self.axis.locate_scalar(x)
        v = self._list
        return v[k] + f * (v[k + 1] - v[k])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        k, f = self.axis.locate(np.asarray(x, dtype=float))
        v = self.values
        return v[k] + f * (v[k + 1] - v[k])


@dataclass(frozen=True)
class Table2D:
    """z(x, y), bilinear inside, linear extrapolation per axis rule outside.

    ``values[i, j]`` belongs to ``(x_axis[i], y_axis[j])``.
    """

    x_axis: Axis
    y_axis: Axis
    values: np.ndarray

    def __post_init__(self) -> None:
        v = np.asarray(self.values, dtype=float)
        shape = (self.x_axis.breakpoints.size, self.y_axis.breakpoints.size)
        if v.shape != shape:
            raise InvalidInput(f"table has shape {v.shape}, the breakpoints need {shape}")
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "_list", v.tolist())

    def scalar(self, x: float, y: float) -> float:
        i, fx = self.x_axis.locate_scalar(x)
        j, fy = self.y_axis.locate_scalar(y)
        v0, v1 = self._list[i], self._list[i + 1]
        lo = v0[j] + fx * (v1[j] - v0[j])
        hi = v0[j + 1] + fx * (v1[j + 1] - v0[j + 1])
        return lo + fy * (hi - lo)

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        i, fx = self.x_axis.locate(np.asarray(x, dtype=float))
        j, fy = self.y_axis.locate(np.asarray(y, dtype=float))
        v = self.values
        lo = v[i, j] + fx * (v[i + 1, j] - v[i, j])
        hi = v[i, j + 1] + fx * (v[i + 1, j + 1] - v[i, j + 1])
        return lo + fy * (hi - lo)
