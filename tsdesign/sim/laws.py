"""Scheduled model-reference control laws for the closed loop of [C] eq. (14).

A law maps the plant state (the TS model's states, SI) and the reference
model's state to the matrices of

    u = u0(p) + K(p) [x − x0(p); x_m − x_m0; e_i] + N(p)(r − y0)

at that instant (:class:`Schedule`).  Any object with ``name``,
``state_names`` and ``schedule(x_ts, x_m)`` is a law (:class:`ScheduledLaw`);
the three here are the PDC blend of a Design (non-PDC designs included
through ``Design.gains``), its offsets, and classical gain scheduling.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import InvalidInput

__all__ = ["GainBlend", "Schedule", "ScheduledLaw", "PDCLaw", "TrimOffsets", "GainScheduledLaw"]


class GainBlend(Protocol):
    """Gains as a function of the weights: a Design, a VertexBlend."""

    def gains(self, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass
class Schedule:
    """The law's matrices at one state."""

    K: np.ndarray
    N: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    beta: np.ndarray | None = None
    p: np.ndarray | None = None
    outside: bool = False


@runtime_checkable
class ScheduledLaw(Protocol):
    """What :func:`~tsdesign.sim.closed_loop.closed_loop` needs of a control law."""

    name: str
    state_names: Sequence[str]
    premise_names: Sequence[str]  # the scheduling variables recorded as p (plots, reports)

    def schedule(self, x_ts: np.ndarray, x_m: np.ndarray | None = None) -> Schedule: ...


class PDCLaw:
    """Gains blended by the TS weights: K(β) = Σβ_j K_j (or F(β)X(β)⁻¹ for a
    non-PDC design), offsets x0(p), u0(p) of the TS model ([C] eq. 14).

    Parameters
    ----------
    gains : Design, or a callable β -> (K, N)
        A :class:`~tsdesign.lmi.Design` (its ``gains``) or any blend, e.g.
        the vertex-blend baseline.
    ts_model : TSModel
        Premises, weights and offsets.
    offset : None, (x0, u0), or callable x -> (x0, u0)
        None: the TS model's x0(p), u0(p) ([C] eq. 14 as printed; zeros for
        a model without offsets).  A pair: fixed offsets (an LTI design about
        a trim).  A callable, e.g. :class:`TrimOffsets`: equilibria scheduled
        on the slow variables, as classical gain scheduling does.
    premises : None or callable x_ts -> p
        Where the weights are evaluated: None, the TS model's premise map; a
        callable, e.g. the landing's air-relative premises
        (:class:`tsdesign.landing.air_data.AirRelativePremises`).
    """

    def __init__(self, gains: GainBlend | Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], ts_model, *,
                 name: str = "PDC", offset=None, premises: Callable[[np.ndarray], np.ndarray] | None = None):
        self.name = name
        self._gains: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] = gains if callable(gains) else gains.gains
        self.ts = ts_model
        self.state_names = ts_model.state_names
        self.premise_names = tuple(ts_model.premise_names)
        self._offset = offset
        self._premises = premises if premises is not None else ts_model.premises

    def schedule(self, x_ts: np.ndarray, x_m: np.ndarray | None = None) -> Schedule:
        ts = self.ts
        if ts.modes:
            p = self._premises(x_ts)
            out = bool(ts.outside(p).any())
            beta = ts.weights(p, outside="clamp")
        else:
            p, out, beta = np.zeros(0), False, np.ones(1)
        K, N = self._gains(beta)
        if callable(self._offset):
            x0, u0 = self._offset(x_ts, x_m)
        elif self._offset is not None:
            x0, u0 = self._offset
        elif ts.offsets is not None:
            x0, u0 = ts.offset(p)
        else:
            x0, u0 = np.zeros(ts.n_states), np.zeros(ts.n_inputs)
        return Schedule(K, N, np.asarray(x0, float), np.asarray(u0, float), beta, p, out)


class TrimOffsets:
    """x0, u0 = the trim family interpolated (multilinear) at (V, h), held at
    the family's edge outside it.

    ``source="reference"`` (default) reads (V, h) from the reference-model
    state x_m (C_m = I: y_m = x_m), so x − x0 keeps the true V and h errors
    and the offsets move with the commanded flight condition (scheduling on
    the exogenous reference, free of the hidden coupling of Rugh & Shamma
    2000).  ``source="state"`` reads the measured V, h: then the V and h
    components of x − x0 vanish and only the integrators act on them."""

    def __init__(self, family, state_names: Sequence[str], *, speed: str = "V", altitude: str = "h",
                 source: str = "reference", reference_index: tuple[int, int] = (0, 1)):
        from scipy.interpolate import RegularGridInterpolator

        self.family = family
        grid = (np.asarray(family.airspeeds_m_s, float), np.asarray(family.altitudes_m, float))
        self._lo = np.array([g[0] for g in grid])
        self._hi = np.array([g[-1] for g in grid])
        self._fx = RegularGridInterpolator(grid, np.asarray(family.x, float))
        self._fu = RegularGridInterpolator(grid, np.asarray(family.u, float))
        names = tuple(state_names)
        self._iv, self._ih = names.index(speed), names.index(altitude)
        if source not in ("reference", "state"):
            raise InvalidInput(f"source must be 'reference' or 'state', got {source!r}")
        self.source = source
        self._ref_idx = reference_index

    def __call__(self, x: np.ndarray, x_m: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        if self.source == "reference" and x_m is not None:
            v = np.array([x_m[self._ref_idx[0]], x_m[self._ref_idx[1]]])
        else:
            v = np.array([x[self._iv], x[self._ih]])
        q = np.clip(v, self._lo, self._hi)[None]
        return self._fx(q)[0], self._fu(q)[0]


class GainScheduledLaw:
    """Classical gain scheduling: K, N, x0, u0 tabulated on a grid of
    scheduling states and interpolated multilinearly (held at the grid edge
    outside it, which is flagged).

    Parameters
    ----------
    axes : dict name -> 1-D increasing array
        Scheduling states (names of ``state_names``) and their grids.
    K, N, x0, u0 : arrays with leading grid shape
    """

    def __init__(self, axes: dict[str, np.ndarray], K: np.ndarray, N: np.ndarray, x0: np.ndarray, u0: np.ndarray,
                 state_names: Sequence[str], *, name: str = "GS", offset=None):
        from scipy.interpolate import RegularGridInterpolator

        self.name = name
        self._offset = offset
        self.state_names = tuple(state_names)
        self.axes = {k: np.asarray(v, dtype=float) for k, v in axes.items()}
        self.premise_names = tuple(self.axes)
        missing = [k for k in self.axes if k not in self.state_names]
        if missing:
            raise InvalidInput(f"scheduling variables {missing} are not states {self.state_names}")
        self._idx = [self.state_names.index(k) for k in self.axes]
        grid = tuple(self.axes.values())
        gshape = tuple(a.size for a in grid)
        self.tables = {"K": np.asarray(K, float), "N": np.asarray(N, float), "x0": np.asarray(x0, float),
                       "u0": np.asarray(u0, float)}
        self._interp = {}
        for key, tab in self.tables.items():
            if tab.shape[:len(gshape)] != gshape:
                raise InvalidInput(f"{key} has shape {tab.shape}; its leading axes must be the grid {gshape}")
            self._interp[key] = (RegularGridInterpolator(grid, tab.reshape(gshape + (-1,)), method="linear"),
                                 tab.shape[len(gshape):])
        self._lo = np.array([a[0] for a in grid])
        self._hi = np.array([a[-1] for a in grid])

    def schedule(self, x_ts: np.ndarray, x_m: np.ndarray | None = None) -> Schedule:
        p = np.asarray(x_ts, float)[self._idx]
        out = bool(np.any((p < self._lo) | (p > self._hi)))
        pc = np.clip(p, self._lo, self._hi)[None]
        vals = {k: f(pc)[0].reshape(shape) for k, (f, shape) in self._interp.items()}
        x0, u0 = vals["x0"], vals["u0"]
        if callable(self._offset):
            x0, u0 = self._offset(x_ts, x_m)
        elif self._offset is not None:
            x0, u0 = self._offset
        return Schedule(vals["K"], vals["N"], np.asarray(x0, float), np.asarray(u0, float), None, p, out)

    @classmethod
    def from_schedule(cls, gs, *, offset=None, name: str = "GS") -> GainScheduledLaw:
        """From a :class:`~tsdesign.lmi.gain_scheduling.GainSchedule`."""
        return cls(gs.axes, gs.K, gs.N, gs.x0, gs.u0, gs.state_names, name=name, offset=offset)
