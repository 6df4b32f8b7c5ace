"""The closed loop of a scheduled model-reference law, for R runs at once: the
one set of loop equations every entry point integrates.

The loop's state is z = [x, d, x_m, e_i] (plant state, actuator states,
reference-model state, output-error integrals), one row per run.  The law is
[C] eq. (14)::

    u = u0(p) + K1(p)(x − x0(p)) + K2(p)(x_m − x_m0) + K3(p) e_i + N(p)(r − y0)

with x_m0 = y0 (the outputs at the initial trim; least squares for a general
C_m), the reference model ẋ_m = A_m x_m + B_m r, y_m = C_m x_m + D_m r and the
integrals ė_i = y − y_m.  ``K(p) = [K1 K2 K3]``, ``N(p)`` and the offsets come
from the law block (:mod:`.laws`: the PDC blend Σβ_j(p)K_j of a Design or the
interpolated gains of a classical gain schedule).  The integral is of the
error and the scheduled gain multiplies it (``K3(p)·∫e``, as in eq. 14).  The
law, the guidance and the output-error integrals read the plant state as the
sensors report it (the sensor block; the true state without one); the plant
flies its true state.

Actuators (:class:`~tsdesign.aircraft.actuators.ActuatorSet`): position limits
clip the command, first-order lag with a rate limit, lag-free channels pass the
clipped command.  Anti-windup: back-calculation (default) adds
K3⁺(sat(u_c) − u_c)/T_t to ė_i, so K3·e_i is driven back towards the limits
with the tracking time T_t (Åström & Hägglund, *Advanced PID Control*, ISA 2006,
§3.5); conditional integration ("clamp") freezes channel k (ė_k = 0) while some
actuator j is commanded beyond a position limit and K3[j, k]·ė_k would push it
further; "none".  Rate limiting acts on neither.  Back-calculation is
continuous in the state, clamping is not (docs/integration.md).

An estimator (:class:`~tsdesign.sim.estimator.Estimator`, the observer of
:mod:`tsdesign.lmi.observer`) appends the estimate x̂ of the TS states, z = [x, d, x_m, e_i, x̂]:
the law then feeds back x̂ (its weights still from the premises as sensed), and x̂ follows the
observer's equation from the command and the measured states.

A law with states of its own (a classical law's integrators and mode holds:
``law.controller_states`` > 0, :class:`DynamicLaw`) appends them to the loop's
state, z = [x, d, x_m, e_i, x_c], and computes its commands and ẋ_c itself from
what the loop hands it: the sensed and true plant states, the plant's state
derivative at the actuators' positions (its accelerometers' source), the wind
and the references.  Such a law needs lagged actuators (its command does not
reach the plant within the same evaluation) and is continuous only (no
sample-and-hold); the loop's output-error integrals are still integrated (the
convergence check reads them) but no anti-windup acts on them.

Every product is row-wise (:mod:`.rows`), so a run's numbers do not depend on
the runs beside it.  :class:`tsdesign.landing.compiled.CompiledLandingLoop` is
a second implementation of :meth:`ClosedLoop.evaluate` for the 6-DOF landing,
compiled, tested against this one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidInput
from ..polytope.actuators import POSITION_SUFFIX
from .blocks import PlantRows, Wind
from .rows import FixedProduct, least_squares_rows, matvec, take_rows

__all__ = ["ANTI_WINDUP", "ClosedLoop", "DynamicLaw", "Evaluation"]

_BLOCKS = ("plant", "law", "reference", "wind", "sensor", "end")

ANTI_WINDUP = ("clamp", "back-calculation", "none")

_FIRST = np.zeros(1, dtype=int)  # the one row of a single run


class DynamicLaw:
    """What the loop needs of a law with states of its own (module docstring): ``name``,
    ``state_names`` (empty: the law reads the plant through :meth:`evaluate`),
    ``premise_names``, ``controller_states`` (n_c > 0), ``controller_state_names``, ``take(idx)``,
    ``initial(x_trim (R, n), u_trim (R, m)) -> (R, n_c)`` and ``evaluate(t, x, x_seen, xdot,
    wind, x_c, r) -> (u_cmd (R, m), ẋ_c (R, n_c))``."""

    controller_states = 0
    controller_state_names: tuple[str, ...] = ()


@dataclass(slots=True)
class Evaluation:
    """The loop at (t, z) of R runs: ż (R, n_z), the commands u_c (R, m), the references
    r (R, n_y), the schedule's K (R, m, n_ξ) and ``outside`` (R,); ``frozen`` (R, n_y): the
    integrators anti-windup acts on (when asked for); ``left`` (R,) messages of the runs whose
    plant could not be evaluated (their rows NaN; None when every row was); ``u`` (R, m): what
    the plant received (None where not computed)."""

    zdot: np.ndarray
    u_cmd: np.ndarray
    r: np.ndarray
    K: np.ndarray | None
    outside: np.ndarray
    beta: np.ndarray | None = None
    p: np.ndarray | None = None
    frozen: np.ndarray | None = None
    left: list[str | None] | None = None
    u: np.ndarray | None = None



class ClosedLoop:
    """The loop equations of R runs (module docstring).

    Parameters
    ----------
    plant : a plant block (:class:`~tsdesign.sim.blocks.PlantRows`), or a NonlinearModel
        (wrapped); with ``actuators``
    law : a law block (:class:`~tsdesign.sim.laws.PDCLaw`, ...)
    reference_model : ReferenceModel (A_m, B_m, C_m, D_m)
    outputs : the tracked outputs, plant states in the reference model's order
    x_trim, u_trim : (R, n), (R, m): each run's initial trim (the actuators start at u_trim)
    reference : r(t (R,), X_seen (R, n)) -> (R, n_y), a rows block (``take``; ``time_varying``:
        whether r depends on t itself, default True)
    wind : a :class:`~tsdesign.sim.blocks.Wind`, or None
    sensor : X_seen = sensor(t (R,), X (R, n)) (``take``; ``time_varying``), or None
    anti_windup : "back-calculation", "clamp" or "none"
    tracking_time_s : T_t of the back-calculation
    end : ended = end(t (R,), X) -> (R,) bool with ``reason(i)`` and ``take``, or None
    single_run : the loop of the single-run runtime (:func:`~tsdesign.sim.closed_loop.closed_loop`):
        its one run is evaluated with single-state arithmetic — the plant's ``derivatives`` on a
        1-D state, the reference's ``single(t, x)`` where it has one, the design's ``gains(β)``
        and BLAS products of 1-D vectors — several times faster for one state than the row-wise
        kernels, and the arithmetic that runtime has always flown.  The Jacobians' tiled copies
        (more than one row) and every batch use the row-wise arithmetic, whose rows are each
        run's own whatever the batch.
    """

    def __init__(self, plant, law, reference_model, outputs: Sequence[str], x_trim: np.ndarray, u_trim: np.ndarray,
                 reference, *, wind: Wind | None = None, sensor=None, anti_windup: str = "back-calculation",
                 tracking_time_s: float = 1.0, end=None, single_run: bool = False, estimator=None):
        self.single_run = bool(single_run)
        self.estimator = estimator
        self.plant = plant if isinstance(plant, PlantRows) else PlantRows(plant)
        self.law, self.reference, self.wind, self.sensor, self.end = law, reference, wind, sensor, end
        names = tuple(self.plant.state_names)
        law_names = names + tuple(u + POSITION_SUFFIX for u in self.plant.input_names)
        try:
            self.yi = np.array([names.index(s) for s in outputs], dtype=int)
            self.ti = np.array([law_names.index(s) for s in law.state_names], dtype=int)
        except ValueError as exc:
            raise InvalidInput(f"outputs must be plant states {names} and law states plant states or actuator "
                               f"positions {law_names[len(names):]}: {exc}") from None
        self.act = self.plant.actuators
        if self.act is None:
            raise InvalidInput("the plant has no actuator models (plant.actuators is None)")
        self.outputs = tuple(outputs)
        self.n, self.m = len(names), len(self.plant.input_names)
        self.Am, self.Bm, self.Cm, self.Dm = (np.asarray(getattr(reference_model, k), float)
                                              for k in ("A_m", "B_m", "C_m", "D_m"))
        self.nm, self.ny = self.Am.shape[0], len(self.yi)
        if self.Cm.shape[0] != self.ny:
            raise InvalidInput(f"the reference model has {self.Cm.shape[0]} outputs, outputs lists {self.ny}")
        self._Am, self._Bm, self._Cm, self._Dm = (FixedProduct(M) for M in (self.Am, self.Bm, self.Cm, self.Dm))
        anti_windup = {True: "clamp", False: "none"}.get(anti_windup, anti_windup)
        if anti_windup not in ANTI_WINDUP:
            raise InvalidInput(f"anti_windup must be one of {ANTI_WINDUP} (or True = 'clamp', False = 'none'), "
                               f"got {anti_windup!r}")
        if not (isinstance(tracking_time_s, int | float) and tracking_time_s > 0 and math.isfinite(tracking_time_s)):
            raise InvalidInput(f"tracking_time_s (back-calculation) must be a positive number of seconds, "
                               f"got {tracking_time_s}")
        self.anti_windup, self.tt = anti_windup, float(tracking_time_s)
        x_trim = np.atleast_2d(np.asarray(x_trim, float))
        u_trim = np.atleast_2d(np.asarray(u_trim, float))
        if x_trim.shape[1] != self.n or u_trim.shape != (x_trim.shape[0], self.m):
            raise InvalidInput(f"x_trim must be (runs, {self.n}) and u_trim (runs, {self.m}), got "
                               f"{x_trim.shape} and {u_trim.shape}")
        self.u_trim = u_trim
        law_rows = getattr(law, "runs", None)
        if law_rows not in (None, x_trim.shape[0]):
            raise InvalidInput(f"the law's offsets have {law_rows} rows; the loop has {x_trim.shape[0]} runs "
                               "(one row of x_trim each)")
        lims = [self.act.limits(u) for u in u_trim]
        self.lo, self.hi = np.array([a for a, _ in lims]), np.array([b for _, b in lims])
        self.y0 = x_trim[:, self.yi]
        self.xm0 = np.linalg.lstsq(self.Cm, self.y0.T, rcond=None)[0].T  # x_m0 = y0 for C_m = I
        self.nts = self.ti.size
        self._ti = _as_slice(self.ti)  # a view where the columns are contiguous (the same numbers)
        self._yi = _as_slice(self.yi)
        self.nc = int(getattr(law, "controller_states", 0) or 0)
        parts = [x_trim, u_trim, self.xm0, np.zeros((x_trim.shape[0], self.ny))]
        if self.nc:
            if getattr(self.act, "_any_direct", False):
                raise InvalidInput(f"the law {law.name!r} has states of its own: every actuator must have a lag "
                                   "(its command reaches the plant through the actuator state)")
            parts.append(np.asarray(law.initial(x_trim, u_trim), dtype=float).reshape(x_trim.shape[0], self.nc))
        self.ne = 0
        if estimator is not None:
            if self.nc:
                raise InvalidInput(f"the law {law.name!r} has states of its own: an estimator feeds a PDC law")
            if tuple(estimator.state_names) != tuple(law.state_names):
                raise InvalidInput(f"the estimator's states {list(estimator.state_names)} are not the law's "
                                   f"{list(law.state_names)}")
            start = np.concatenate(parts, axis=1)
            parts.append(start[:, self.ti])  # x̂(0): the trim's TS states (the aircraft starts trimmed)
            self.ne = estimator.n
        self.z0 = np.concatenate(parts, axis=1)
        self._tiled: dict[int, ClosedLoop] = {}

    # -- rows ----------------------------------------------------------------------------------

    @property
    def runs(self) -> int:
        return self.z0.shape[0]

    @property
    def time_varying(self) -> bool:
        """Whether ż depends on t itself (not only through z): a time-varying reference, a sensor
        with noise or a wind that changes in time."""
        return (bool(getattr(self.reference, "time_varying", True))
                or bool(getattr(self.sensor, "time_varying", self.sensor is not None))
                or (self.wind is not None and self.wind.varies_in_time))

    @property
    def time_through_wind_only(self) -> bool:
        """Whether ż depends on t only through a wind whose rate is known (``wind.rate``)."""
        return (self.wind is not None and self.wind.has_rate
                and not bool(getattr(self.reference, "time_varying", True))
                and not bool(getattr(self.sensor, "time_varying", self.sensor is not None)))

    def take(self, idx: np.ndarray) -> ClosedLoop:
        """The loop of runs ``idx`` (repeats allowed): every block's ``take`` and the per-run
        arrays indexed — what building the loop of those runs computes, row by row."""
        idx = np.asarray(idx)
        new = object.__new__(type(self))
        state = dict(self.__dict__)
        # the blocks are indexed when first read (__getattr__; a Jacobian's tiled loop of the compiled
        # landing evaluates without them); a take of a take not yet read indexes the first loop's once
        pending = state.pop("_blocks_from", None)
        blocks = {k: state.pop(k) for k in _BLOCKS if k in state}
        state["_blocks_from"] = (pending[0], pending[1][idx]) if pending is not None else (blocks, idx)
        new.__dict__.update(state)
        for k in ("lo", "hi", "y0", "xm0", "z0", "u_trim"):
            setattr(new, k, getattr(self, k)[idx])
        new._tiled = {}
        return new

    def tiled(self, copies: int) -> ClosedLoop:
        """The same runs ``copies`` times over (copy c, run i at row c·R + i): one call evaluates
        every forward difference of every run's Jacobian (built once per count, then kept)."""
        if copies not in self._tiled:
            self._tiled[copies] = self.take(np.tile(np.arange(self.runs), copies))
        return self._tiled[copies]

    def __getattr__(self, name: str):
        """A block of a loop taken from another (:meth:`take`), indexed when first read."""
        state = self.__dict__
        pending = state.get("_blocks_from")
        if name not in _BLOCKS or pending is None:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        source, idx = pending
        for k in _BLOCKS:
            state[k] = take_rows(source[k], idx)
        state["_blocks_from"] = None
        return state[name]

    # -- the equations -------------------------------------------------------------------------

    def seen(self, t: np.ndarray, z: np.ndarray) -> np.ndarray:
        """z with the plant states replaced by the sensor's (z itself without one)."""
        if self.sensor is None:
            return z
        zs = z.copy()
        zs[:, :self.n] = self.sensor(t, z[:, :self.n])
        return zs

    def _one(self, z: np.ndarray) -> bool:
        """Whether this evaluation is the single-run runtime's one state (``single_run``)."""
        return self.single_run and z.shape[0] == 1

    def references(self, t: np.ndarray, zs: np.ndarray, one: bool) -> np.ndarray:
        """r (R, n_y) at the sensed states; one state by the reference's ``single`` where it has it."""
        single = self.__dict__.get("_reference_single")
        if single is None or single[0] is not self.reference:
            single = self.__dict__["_reference_single"] = (self.reference, getattr(self.reference, "single", None))
        if one and single[1] is not None:
            return single[1](float(t[0]), zs[0, :self.n])[None]
        return self.reference(t, zs[:, :self.n])

    def law_at(self, t: np.ndarray, zs: np.ndarray, one: bool | None = None):
        """(u_cmd, schedule, r) of the law at the sensed loop state zs."""
        n, m, nm = self.n, self.m, self.nm
        one = self._one(zs) if one is None else one
        ny = self.ny
        xs, xm, ei = zs[:, self._ti], zs[:, n + m:n + m + nm], zs[:, n + m + nm:n + m + nm + ny]
        r = self.references(t, zs, one)
        sch = self.law.schedule(xs, xm, single=one)  # the weights from the premises as measured
        # with an estimator the law feeds back x̂ (or the measured states as sensed and x̂ of the others)
        fed = xs if not self.ne else self.estimator.fed(xs, zs[:, n + m + nm + ny:])
        xi = np.concatenate([fed - sch.x0, xm - self.xm0, ei], axis=1)
        if one:  # (u0 (1, m) + K ξ (m,)) + N (r − y0) (m,): the single-state products, broadcast to the row
            return sch.u0 + sch.K[0] @ xi[0] + sch.N[0] @ (r[0] - self.y0[0]), sch, r
        return sch.u0 + matvec(sch.K, xi) + matvec(sch.N, r - self.y0), sch, r

    def command(self, t: np.ndarray, z: np.ndarray):
        """(u_cmd, schedule, r) of the law at z as sensed (the held value of a sampled law)."""
        if self.nc:
            raise InvalidInput(f"the law {self.law.name!r} has states of its own: it runs continuously "
                               "(no sample-and-hold)")
        return self.law_at(t, self.seen(t, z))

    def _dynamic(self, t: np.ndarray, z: np.ndarray, zs: np.ndarray, free: bool, wind_offset, frozen: bool
                 ) -> Evaluation:
        """:meth:`evaluate` of a law with states of its own (module docstring)."""
        n, m, nm, ny = self.n, self.m, self.nm, self.ny
        lo, hi = (np.full_like(self.lo, -np.inf), np.full_like(self.hi, np.inf)) if free else (self.lo, self.hi)
        x, d, xm, xc = z[:, :n], z[:, n:n + m], z[:, n + m:n + m + nm], z[:, n + m + nm + ny:]
        w = None if self.wind is None else self.wind.at(t, x, wind_offset)
        dx, left = self.plant.evaluate(t, x, d, w)  # lagged actuators: the plant receives their positions
        r = self.references(t, zs, False)
        u_cmd, dxc = self.law.evaluate(t, x, zs[:, :n], dx, w, xc, r)
        target = np.minimum(np.maximum(u_cmd, lo), hi)
        u, dd = self.act.output_and_rates(d, target)
        dxm = self._Am(xm) + self._Bm(r)
        de = zs[:, self._yi] - (self._Cm(xm) + self._Dm(r))
        fro = np.zeros(de.shape, dtype=bool) if frozen else None
        return Evaluation(np.concatenate([dx, dd, dxm, de, dxc], axis=1), u_cmd, r, None,
                          np.zeros(z.shape[0], dtype=bool), None, None, fro, left, None if free else u)

    def evaluate(self, t: np.ndarray, z: np.ndarray, *, free: bool = False, wind_offset: np.ndarray | None = None,
                 held=None, frozen: bool = False) -> Evaluation:
        """The loop at times t (R,) and states z (R, n_z).  ``free``: position limits removed
        (the spectral radius of the unsaturated loop); ``wind_offset`` (R, k): added to the
        wind (the Jacobian's wind columns); ``held``: (u_cmd, schedule) of a sampled law, used
        instead of evaluating it; ``frozen``: also report the integrators anti-windup acts on.
        Rows whose z is not finite (a run diverging inside a step) get NaN ż and u_cmd, the
        others their own numbers, so that the loop stops that run alone (the single-run
        runtime's one non-finite state gives NaN without being evaluated)."""
        one = self.single_run and z.shape[0] == 1
        # the single run diverged (or left its plant's envelope) in a step; the sum of the floats
        # (the cheapest test of one state): NaN or ±inf for a non-finite entry (beyond 1e308: diverged)
        if one and not math.isfinite(sum(z[0].tolist())):
            nan = np.full((1, self.m), np.nan)
            return Evaluation(np.full(z.shape, np.nan), nan, np.full((1, self.ny), np.nan), None,
                              np.zeros(1, dtype=bool), frozen=np.zeros((1, self.ny), dtype=bool) if frozen else None)
        if not one and not np.isfinite(z).all():  # a diverged run (inside a step): evaluated at its start, NaN
            bad = ~np.isfinite(z).all(axis=1)
            ev = self.evaluate(t, np.where(bad[:, None], self.z0, z), free=free, wind_offset=wind_offset,
                               held=held, frozen=frozen)
            ev.zdot[bad], ev.u_cmd[bad] = np.nan, np.nan
            return ev
        n, m, nm = self.n, self.m, self.nm
        zs = z if self.sensor is None else self.seen(t, z)
        if self.nc:
            return self._dynamic(t, z, zs, free, wind_offset, frozen)
        lo, hi = (np.full_like(self.lo, -np.inf), np.full_like(self.hi, np.inf)) if free else (self.lo, self.hi)
        x, d, xm = z[:, :n], z[:, n:n + m], z[:, n + m:n + m + nm]
        if held is None:
            u_cmd, sch, r = self.law_at(t, zs, one)
        else:
            (u_cmd, sch), r = held, self.references(t, zs, one)
        K = sch.K
        target = np.minimum(np.maximum(u_cmd, lo), hi)  # the command within the position limits
        u, dd = self.act.output_and_rates(d, target)
        w = None if self.wind is None else self.wind.at(t, x, wind_offset)
        dx, left = self.plant.evaluate(t, x, u, w, single=one)
        if one:
            xm1, r1 = xm[0], r[0]
            dxm = (self.Am @ xm1 + self.Bm @ r1)[None]
            de = (zs[0, self._yi] - (self.Cm @ xm1 + self.Dm @ r1))[None]
        else:
            dxm = self._Am(xm) + self._Bm(r)
            de = zs[:, self._yi] - (self._Cm(xm) + self._Dm(r))
        fro = np.zeros(de.shape, dtype=bool) if frozen else None
        if self.anti_windup == "clamp":
            push = K[:, :, self.nts + nm:] * de[:, None, :]
            stop = np.any(((u_cmd > hi)[:, :, None] & (push > 0)) | ((u_cmd < lo)[:, :, None] & (push < 0)), axis=1)
            de = np.where(stop, 0.0, de)
            if frozen:
                fro = stop
        elif self.anti_windup == "back-calculation":
            excess = target - u_cmd
            rows = () if not excess.any() else _FIRST if one else np.flatnonzero(excess.any(axis=1))
            if len(rows):
                K3 = K[rows][:, :, self.nts + nm:]
                de = de.copy()
                de[rows] += least_squares_rows(K3, excess[rows]) / self.tt
                if frozen:
                    fro[rows] = np.abs(np.einsum("rji,rj->ri", K3, excess[rows])) > 0.0
        parts = [dx, dd, dxm, de]
        if self.ne:  # the estimate (sim/estimator.py): the command within its limits, the measured states
            off = n + m + nm + self.ny
            parts.append(self.estimator.derivative(z[:, off:off + self.ne], zs[:, self._ti], target, sch.beta,
                                                   sch.x0, sch.u0))
        return Evaluation(np.concatenate(parts, axis=1), u_cmd, r, K, sch.outside, sch.beta, sch.p, fro,
                          left, None if free else u)

    def __call__(self, t, z, free: bool = False, wind_offset: np.ndarray | None = None, held=None) -> np.ndarray:
        """ż alone (:meth:`evaluate`)."""
        return self.evaluate(t, z, free=free, wind_offset=wind_offset, held=held).zdot

    def output_of(self, z: np.ndarray, u_cmd: np.ndarray) -> np.ndarray:
        """What the plant receives (R, m) at loop states z and commands u_cmd."""
        return self.act.output(z[:, self.n:self.n + self.m], u_cmd, self.lo, self.hi)

    def limit_pattern(self, z: np.ndarray, u_cmd: np.ndarray) -> np.ndarray:
        """(R, 4m) bool: each input commanded above/below its position limit, or on its rate limit up/down."""
        return self.act.limit_pattern(z[:, self.n:self.n + self.m], u_cmd, self.lo, self.hi)

    rhs_note: str | None = None  # why a loop is evaluated by numpy where a compiled kernel exists

    def describe_rhs(self) -> str:
        """How :meth:`evaluate` is computed (the record says so)."""
        return self.rhs_note or "numpy"


def _as_slice(idx: np.ndarray):
    """``idx`` as a slice when it is a run of consecutive columns, else ``idx`` itself."""
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


def as_rows(value: Any, runs: int) -> np.ndarray:
    """A per-run array (runs, ...) of ``value``: given per run, or broadcast from one row."""
    a = np.atleast_2d(np.asarray(value, float))
    return a if a.shape[0] == runs else np.broadcast_to(a, (runs,) + a.shape[1:]).copy()

