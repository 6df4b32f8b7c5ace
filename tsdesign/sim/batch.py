"""Closed loops of many aircraft at once: every array has a leading axis of runs.

:func:`closed_loop_batch` integrates R closed loops of the same structure —
one law design, one reference model, one actuator set — whose plants,
trims, offsets, references, winds and durations differ per run (a Monte
Carlo batch).  The equations are those of
:func:`~tsdesign.sim.closed_loop.closed_loop` (its module docstring): the
PDC law of [C] eq. (14) with fixed offsets per run, the reference model,
the output-error integrals, actuators with position and rate limits, and
back-calculation, clamping or no anti-windup.

Integration: the same rule as the single-run runtime, applied per run.
Each run splits every output interval into its own k_i RK4 substeps, with
h_i = dt/k_i ≤ ``safety``·2.785/ρ_i from the spectral radius ρ_i of its own
finite-difference Jacobian (evaluated every ``jacobian_interval_s``, all
runs' Jacobians in one batched evaluation and one stacked eigenvalue call).
The batch takes max_i k_i substeps and a run is advanced only on its first
k_i of them (masked update), so a run's arithmetic is the same whatever
else is in its batch: a run's result does not depend on the batch size or
composition (a test checks this exactly).  Each run is then repeated with
halved steps, and the runs whose two answers disagree (outputs beyond
``rtol`` of the peak tracking error, another outcome, or an end time moved by
more than two output intervals) are refined again, as a smaller batch, up
to ``max_refinements`` times; the rest are reported at their finest step.

``method="ros2"``: the linearly implicit two-stage Rosenbrock W-method
ROS2 (docs/integration.md §3) of Verwer, Spee, Blom & Hundsdorfer (1999, SIAM J. Sci. Comput.
20(4):1456–1480; :func:`ros2_step`), L-stable (γ = 1 + 1/√2) and of order 2
for any matrix A in I − γhA — so A can be a Jacobian evaluated earlier.
Each run takes ``ceil(dt / max_step_s)`` steps per output interval (one,
by default) whatever its loop's stiffness; A is each run's own
finite-difference Jacobian (with its position limits), evaluated every
``jacobian_interval_s`` and at the start of every output interval where
the run's set of actuators on a position or rate limit has changed (for
those runs alone: a right-hand side of their rows, the same numbers).  The
stages carry ∂ż/∂t (a forward difference, one more evaluation per step)
unless the reference says it does not depend on t itself
(``reference.time_varying = False``, e.g. glide-path guidance) and the wind is
constant (a wind function — turbulence — makes ż depend on t).  When the
wind is the only time dependence and gives its rate (``wind.rate(t)``),
∂ż/∂t is (∂ż/∂w)·ẇ(t) with ∂ż/∂w from the Jacobian's evaluation (k more
columns): no extra evaluation per step, and the order is kept (a W-method's
A, time column included, may be any matrix; docs/integration.md §3).  The same
step-halving check decides convergence, with one guard: an L-stable step
damps a *growing* mode it does not resolve, and both halvings could then
agree on a decay where the loop diverges; so a run whose Jacobian has a
growing eigenvalue with |λ|h > :data:`ROS2_MAX_GROWING_LH` stops there as not
converged (no verdict; the landing campaign re-flies it by the single-run
runtime) — on the refined passes, whose results are the ones reported (the
first pass is only compared with them).  (Measured on 64 dispersed A310
landings: renewing A at every substep and adding ∂ż/∂t there cost 1.6×
the time and converged no more runs.)  This is the method for stiff loops (the A310 autoland law
designed with its actuator lags: frozen poles of hundreds of rad/s, where
RK4 would need tens of substeps per interval).

RK4 only with a continuous law: a run whose loop needs more than
``max_substeps`` substeps per interval stops as "too stiff" (the
single-run runtime would switch to LSODA there).  A run whose state turns
non-finite stops there (numerically unstable unless halving changes that);
the plant must return numbers, not raise, for states of any run (the A310
model does; the F-16 model raises outside its envelope and is flown by the
single-run runtime).

Every matrix–vector product here is numpy's einsum loop (:func:`matvec`) or, for
ROS2's W-matrices, a compiled loop over the rows (:func:`matvec_transposed`), not a
BLAS call, so that a row's result cannot depend on how many rows the call has.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numba
import numpy as np

from ..errors import InvalidInput
from ..polytope.actuators import POSITION_SUFFIX
from .closed_loop import ANTI_WINDUP, IntegrationSettings, _agreement, substeps_for
from .closed_loop_result import RunStatus

__all__ = ["BATCH_METHODS", "BatchLoop", "BatchPDCLaw", "BatchRhs", "BatchRun", "ROS2_GAMMA", "closed_loop_batch",
           "matvec", "matvec_transposed", "ros2_step"]

BATCH_METHODS = ("rk4", "ros2")
ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)  # ROS2's γ: L-stable (Verwer et al. 1999, §2)


def matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Row-wise A x for A (R, a, b) or (a, b) and x (R, b): numpy's own einsum loop, a sum
    over b per output element (the same per row whatever R is and wherever the row sits
    in memory, module docstring; no BLAS).  3-4x faster than the broadcast product and
    sum it replaced (no (R, a, b) temporary; measured on (250, 27, 27) and (250, 4, 23))."""
    return np.einsum("rij,rj->ri" if A.ndim == 3 else "ij,rj->ri", A, x)


@numba.njit(cache=True)
def _matvec_transposed(At: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    R, n = x.shape
    m = At.shape[2]
    for r in range(R):
        for i in range(m):
            out[r, i] = 0.0
        for j in range(n):
            xj = x[r, j]
            for i in range(m):
                out[r, i] += At[r, j, i] * xj


def matvec_transposed(At: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Row-wise A x from At (R, b, a) = each row's Aᵀ and x (R, b): every element summed over
    b in order, in a compiled loop over the rows (so a row's result is its own whatever R is).
    The batch keeps ROS2's W-matrices transposed for it: the loop then reads each row's
    memory in order, 3-5x faster than :func:`matvec` on (500, 24, 24)."""
    out = np.empty((x.shape[0], At.shape[2]))
    _matvec_transposed(np.ascontiguousarray(At, dtype=float), np.ascontiguousarray(x, dtype=float), out)
    return out


class BatchPDCLaw:
    """u = u0 + K(β)[x − x0; x_m − x_m0; e_i] + N(β)(r − y0) per run, K(β) = Σβ_j K_j
    (or F(β)X(β)⁻¹ of a non-PDC design), β from the TS model's weights held at
    the box edge outside it; x0 (R, n_ts), u0 (R, m): each run's fixed offsets;
    ``premises``: None (the TS model's premise map) or a per-run map xs (R, n_ts) ->
    p (R, P) with ``take(idx)`` (as :class:`~tsdesign.sim.laws.PDCLaw`'s)."""

    def __init__(self, design, ts_model, x0: np.ndarray, u0: np.ndarray, *, name: str = "PDC", premises=None):
        self.design, self.ts, self.name = design, ts_model, name
        self.state_names = tuple(ts_model.state_names)
        self.premise_names = tuple(ts_model.premise_names)
        self.x0, self.u0 = np.atleast_2d(np.asarray(x0, float)), np.atleast_2d(np.asarray(u0, float))
        self.premises = premises

    def take(self, idx: np.ndarray) -> BatchPDCLaw:
        return BatchPDCLaw(self.design, self.ts, self.x0[idx], self.u0[idx], name=self.name,
                           premises=None if self.premises is None else self.premises.take(idx))

    def schedule(self, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K (R, m, n_ξ), N (R, m, n_r), outside (R,)) at the TS states xs (R, n_ts)."""
        ts = self.ts
        R = xs.shape[0]
        if ts.modes:
            p = ts.premises(xs) if self.premises is None else self.premises(xs)
            out = ts.outside(p).any(axis=1)
            beta = ts.weights(p, outside="clamp")
        else:
            out, beta = np.zeros(R, dtype=bool), np.ones((R, 1))
        K, N = self.design.gains_rows(beta)
        return K, N, out


@dataclass
class BatchLoop:
    """What :func:`closed_loop_batch` flies, per run (R runs).

    plant : ``derivatives(t, X, U, wind)`` on (R, n) states and (R, m) inputs,
        ``actuators`` (one :class:`~tsdesign.aircraft.actuators.ActuatorSet`),
        ``state_names``, ``input_names``, and ``take(idx)``
    law : :class:`BatchPDCLaw`
    reference : r(t (R,), X (R, n)) -> (R, n_y), with ``take(idx)``; optional ``time_varying``
        (False: r depends on t only through X; default True)
    x_trim, u_trim : (R, n), (R, m): the initial trims
    t_final_s : (R,) durations
    wind : (R, k) constant wind per run, or a function ``wind(t (R,)) -> (R, k)`` with
        ``take(idx)`` and ``runs`` (e.g. :class:`~tsdesign.landing.turbulence.TurbulenceBatch`;
        ROS2 then carries ∂ż/∂t), or None
    end : (t (R,), X) -> (R,) bool, with ``take(idx)``: the run ends there (e.g. touchdown), or None
    sensor : (t (R,), X) -> X_seen, with ``take(idx)``: the plant state as the law, the guidance and
        the output-error integrals see it (the single-run runtime's ``sensor``), or None
    """

    plant: Any
    law: BatchPDCLaw
    reference: Any
    x_trim: np.ndarray
    u_trim: np.ndarray
    t_final_s: np.ndarray
    wind: np.ndarray | None = None
    end: Any = None
    end_reason: str = "ended"
    sensor: Any = None

    def take(self, idx: np.ndarray) -> BatchLoop:
        return BatchLoop(self.plant.take(idx), self.law.take(idx), self.reference.take(idx), self.x_trim[idx],
                         self.u_trim[idx], self.t_final_s[idx], _take(self.wind, idx),
                         None if self.end is None else self.end.take(idx), self.end_reason,
                         None if self.sensor is None else self.sensor.take(idx))

    @property
    def runs(self) -> int:
        return self.x_trim.shape[0]


def _take(wind, idx: np.ndarray):
    """Rows ``idx`` of a constant (R, k) wind or of a wind function (its ``take``)."""
    if wind is None:
        return None
    return wind.take(idx) if callable(wind) else wind[idx]


@dataclass
class BatchRun:
    """One run of a batch, on the output grid (SI)."""

    status: str
    message: str
    t: np.ndarray
    x: np.ndarray
    u_command: np.ndarray
    u: np.ndarray
    saturated: np.ndarray
    integration: dict[str, Any] = field(default_factory=dict)

    @property
    def saturated_fraction(self) -> float:
        """Time with any input commanded beyond a position limit (as ``ClosedLoopResult.metrics``)."""
        return float(np.mean(np.any(self.saturated, axis=1)))


class BatchRhs:
    """ż of every run on z = [x, d, x_m, e_i] (the layout of the single-run runtime)."""

    def __init__(self, loop: BatchLoop, reference_model, outputs: Sequence[str], anti_windup: str,
                 tracking_time_s: float):
        plant = loop.plant
        names = tuple(plant.state_names)
        law_names = names + tuple(u + POSITION_SUFFIX for u in plant.input_names)
        self.yi = np.array([names.index(s) for s in outputs])
        self.ti = np.array([law_names.index(s) for s in loop.law.state_names])
        self.loop, self.act = loop, plant.actuators
        self.n, self.m = len(names), len(plant.input_names)
        self.Am, self.Bm, self.Cm, self.Dm = (np.asarray(getattr(reference_model, k), float)
                                              for k in ("A_m", "B_m", "C_m", "D_m"))
        self.nm, self.ny = self.Am.shape[0], len(outputs)
        lims = [self.act.limits(u) for u in loop.u_trim]
        self.lo, self.hi = np.array([a for a, _ in lims]), np.array([b for _, b in lims])
        self.y0 = loop.x_trim[:, self.yi]
        self.xm0 = np.linalg.lstsq(self.Cm, self.y0.T, rcond=None)[0].T  # x_m0 = y0 for C_m = I
        self.nts = self.ti.size
        self.anti_windup, self.tt = anti_windup, tracking_time_s
        self.z0 = np.concatenate([loop.x_trim, loop.u_trim, self.xm0, np.zeros((loop.runs, self.ny))], axis=1)
        self._args = (reference_model, outputs, anti_windup, tracking_time_s)
        self._tiled: dict[int, BatchRhs] = {}

    @property
    def loop(self) -> BatchLoop:
        """The runs' :class:`BatchLoop`; a :meth:`take`'s is the parent loop's ``take``, made when
        first read (a right-hand side that evaluates from its own arrays, such as
        :class:`tsdesign.landing.compiled.CompiledLandingRhs`, never reads it for the Jacobians'
        row subsets, and a loop's ``take`` rebuilds e.g. a stacked aircraft model)."""
        if self._loop is None:
            src, idx = self._loop_from
            self._loop, self._loop_from = src.take(idx), None
        return self._loop

    @loop.setter
    def loop(self, value: BatchLoop) -> None:
        self._loop, self._loop_from = value, None

    def take(self, idx: np.ndarray) -> BatchRhs:
        """The right-hand side of runs ``idx`` (repeats allowed): the loop's ``take`` (when first
        read, :attr:`loop`) and this one's per-run arrays indexed — what
        ``BatchRhs(loop.take(idx), ...)`` computes, row by row, without redoing the per-run
        limits and reference-model trims."""
        idx = np.asarray(idx)
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        if self._loop is None:  # a take of a take: the first loop indexed once
            src, first = self._loop_from
            new._loop, new._loop_from = None, (src, first[idx])
        else:
            new._loop, new._loop_from = None, (self._loop, idx)
        for k in ("lo", "hi", "y0", "xm0", "z0"):
            setattr(new, k, getattr(self, k)[idx])
        new._tiled = {}
        return new

    def tiled(self, copies: int) -> BatchRhs:
        """The same runs ``copies`` times over (copy c, run i at row c·R + i): one call evaluates
        every forward difference of every run's Jacobian (built once per count, then kept)."""
        if copies not in self._tiled:
            self._tiled[copies] = self.take(np.tile(np.arange(self.z0.shape[0]), copies))
        return self._tiled[copies]

    def seen(self, t, z):
        """z with the plant states replaced by the sensor's (z itself without one)."""
        if self.loop.sensor is None:
            return z
        zs = z.copy()
        zs[:, :self.n] = self.loop.sensor(t, z[:, :self.n])
        return zs

    def command(self, t, z):
        """(u_cmd, K, r, outside) of the law at the sensed state of z."""
        return self._command(t, self.seen(t, z))

    def _command(self, t, z):
        n, m, nm = self.n, self.m, self.nm
        law = self.loop.law
        xs, xm, ei = z[:, :n + m][:, self.ti], z[:, n + m:n + m + nm], z[:, n + m + nm:]
        r = self.loop.reference(t, z[:, :n])
        K, N, out = law.schedule(xs)
        xi = np.concatenate([xs - law.x0, xm - self.xm0, ei], axis=1)
        return law.u0 + matvec(K, xi) + matvec(N, r - self.y0), K, r, out

    def __call__(self, t, z, free: bool = False, wind_offset: np.ndarray | None = None):
        """(ż, u_cmd, r, outside) at times t (R,) and states z (R, n_z); ``free``:
        position limits removed (the spectral radius of the unsaturated loop);
        ``wind_offset`` (R, k): added to the wind (the Jacobian's wind columns).  Rows whose
        z is not finite (a run diverging inside a step) get NaN ż and u_cmd, the others
        their own numbers, so that the batch stops that run alone."""
        bad = ~np.all(np.isfinite(z), axis=1)
        if bad.any():  # a diverged run (inside a step): evaluated at its start, returned as NaN
            zd, u_cmd, r, out = self(t, np.where(bad[:, None], self.z0, z), free, wind_offset)
            zd[bad], u_cmd[bad] = np.nan, np.nan
            return zd, u_cmd, r, out
        n, m, nm = self.n, self.m, self.nm
        lo, hi = (np.full_like(self.lo, -np.inf), np.full_like(self.hi, np.inf)) if free else (self.lo, self.hi)
        x, d, xm = z[:, :n], z[:, n:n + m], z[:, n + m:n + m + nm]
        zs = self.seen(t, z)
        u_cmd, K, r, out = self._command(t, zs)
        u = self.act.output(d, u_cmd, lo, hi)
        wind = self.loop.wind
        w = wind(t) if callable(wind) else wind
        if wind_offset is not None:
            w = w + wind_offset
        dx = self.loop.plant.derivatives(t, x, u, w)
        dd = self.act.rates(d, u_cmd, lo, hi)
        dxm = matvec(self.Am, xm) + matvec(self.Bm, r)
        de = zs[:, self.yi] - (matvec(self.Cm, xm) + matvec(self.Dm, r))
        if self.anti_windup == "clamp":
            push = K[:, :, self.nts + nm:] * de[:, None, :]
            frozen = np.any(((u_cmd > hi)[:, :, None] & (push > 0)) | ((u_cmd < lo)[:, :, None] & (push < 0)), axis=1)
            de = np.where(frozen, 0.0, de)
        elif self.anti_windup == "back-calculation":
            excess = np.minimum(np.maximum(u_cmd, lo), hi) - u_cmd
            rows = np.flatnonzero(excess.any(axis=1))
            if rows.size:
                de = de.copy()
                de[rows] += _least_squares_rows(K[rows][:, :, self.nts + nm:], excess[rows]) / self.tt
        return np.concatenate([dx, dd, dxm, de], axis=1), u_cmd, r, out


def _least_squares_rows(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise minimum-norm least squares A_i x_i = b_i; 2×2 rows by Cramer's rule where the
    determinant is well away from round-off (as the single-run runtime's ``_least_squares``)."""
    out = np.empty((A.shape[0], A.shape[2]))
    todo = np.ones(A.shape[0], dtype=bool)
    if A.shape[1:] == (2, 2):
        a, c, d, e = A[:, 0, 0], A[:, 0, 1], A[:, 1, 0], A[:, 1, 1]
        det = a * e - c * d
        ok = np.abs(det) > 1e-10 * (a * a + c * c + d * d + e * e)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[:, 0] = (e * b[:, 0] - c * b[:, 1]) / det
            out[:, 1] = (a * b[:, 1] - d * b[:, 0]) / det
        todo = ~ok
    for i in np.flatnonzero(todo):
        out[i] = np.linalg.lstsq(A[i], b[i], rcond=None)[0]
    return out


def _jacobian(rhs: BatchRhs, t: np.ndarray, z: np.ndarray, free: bool, wind_columns: int = 0,
              rows: np.ndarray | None = None):
    """Each run's forward-difference Jacobian ∂ż/∂z (R, n_z, n_z); ``free``: position limits
    removed.  All n_z + 1 evaluations in one call of the tiled right-hand side (a row's
    arithmetic does not depend on the rows beside it).  ``wind_columns`` = k > 0: also
    ∂ż/∂w (R, n_z, k) with respect to the k wind components, from k more evaluations in
    the same call; returns (∂ż/∂z, ∂ż/∂w) then.  ``rows``: only those runs (the leading
    axis is then theirs), evaluated by a right-hand side of those runs alone — the same
    numbers, at the cost of the rows asked for (a Jacobian renewed where one run's
    actuator limits changed need not evaluate the batch)."""
    if rows is not None and rows.size < z.shape[0]:
        rhs, t, z = rhs.take(rows), t[rows], z[rows]
    R, nz = z.shape
    nw = wind_columns
    step = 1e-7 * np.maximum(1.0, np.abs(z))  # (R, n_z): the step of column k of run i
    Z = np.tile(z, (nz + 1 + nw, 1)).reshape(nz + 1 + nw, R, nz)
    Z[np.arange(1, nz + 1), :, np.arange(nz)] += step.T
    offset = None
    if nw:
        offset = np.zeros((nz + 1 + nw, R, nw))
        offset[np.arange(nz + 1, nz + 1 + nw), :, np.arange(nw)] = _WIND_STEP
        offset = offset.reshape(-1, nw)
    F = rhs.tiled(nz + 1 + nw)(np.tile(t, nz + 1 + nw), Z.reshape(-1, nz), free=free,
                               wind_offset=offset)[0].reshape(nz + 1 + nw, R, nz)
    J = ((F[1:nz + 1] - F[0][None]) / step.T[:, :, None]).transpose(1, 2, 0)
    if not nw:
        return J
    return J, ((F[nz + 1:] - F[0][None]) / _WIND_STEP).transpose(1, 2, 0)


_WIND_STEP = 1e-6  # m/s: the forward-difference step of the Jacobian's wind columns


def _spectral_radius(rhs: BatchRhs, t: np.ndarray, z: np.ndarray) -> np.ndarray:
    """ρ of each run's forward-difference Jacobian of ż(z), position limits removed."""
    lam = _eigenvalues(_jacobian(rhs, t, z, free=True))
    return np.where(np.all(np.isfinite(lam), axis=1), np.max(np.abs(lam), axis=1), math.inf)


def _eigenvalues(J: np.ndarray) -> np.ndarray:
    """Each row's eigenvalues (R, n) of J (R, n, n); NaN for a row whose J is not finite."""
    lam = np.full(J.shape[:2], np.nan + 0.0j)
    good = np.all(np.isfinite(J), axis=(1, 2))
    if good.any():
        lam[good] = np.linalg.eigvals(J[good])
    return lam


def ros2_step(f, t: np.ndarray, z: np.ndarray, h: np.ndarray, M: np.ndarray,
              k1: np.ndarray | None = None, ft: np.ndarray | None = None, *,
              transposed: bool = False) -> np.ndarray:
    r"""One ROS2 step of every row (Verwer, Spee, Blom & Hundsdorfer 1999, §2):

    .. math::  (I - γhA) k_1 = f(t, z), \quad (I - γhA) k_2 = f(t + h, z + h k_1) - 2 k_1,
               \quad z_{+} = z + \tfrac{3}{2} h k_1 + \tfrac{1}{2} h k_2,

    γ = 1 + 1/√2.  ``M`` (R, n, n) holds each row's (I − γh_iA_i)⁻¹, ``h`` (R,) the
    steps, ``f(t (R,), z (R, n))`` the right-hand side; ``k1`` = f(t, z) when known.
    Second order for any A (a W-method: expanding, z₊ = z + hf + h²/2 f′f + O(h³)
    whatever A is), L-stable for A = ∂f/∂z.  ``ft`` (R, n), ∂f/∂t at (t, z): the scheme applied
    to the autonomous system (z, t)′ = (f, 1) with the time column in A, which adds
    +γh·ft to the first stage's right-hand side and −γh·ft to the second's — what a
    stiff loop that tracks a time-varying reference needs (without it the stiff
    components lag the reference by O(h) until |λ|h < 1: measured on a 1000 rad/s loop
    tracking ramps at h = 20 ms, 2e-4 against 7e-2 off a Radau solution, tests/test_batch.py).
    ``transposed``: ``M`` holds each row's matrix transposed (:func:`matvec_transposed`)."""
    hh = h[:, None]
    f0 = f(t, z) if k1 is None else k1
    g = 0.0 if ft is None else ROS2_GAMMA * hh * ft
    mv = matvec_transposed if transposed else matvec
    k1 = mv(M, f0 + g)
    k2 = mv(M, f(t + h, z + hh * k1) - 2.0 * k1 - g)
    return z + hh * (1.5 * k1 + 0.5 * k2)


# ROS2's stability function on a growing mode: R(λh) against e^{λh} for real λh = 0.1, 0.2, 0.3 is
# 1.103/1.105, 1.19/1.22, 1.16/1.35, with a pole at 1/γ ≈ 0.59, and it damps a growing mode whose |λ|h
# is large (L-stability) — so the step-halving check could agree on a decay where the loop diverges.
ROS2_MAX_GROWING_LH = 0.2


def _unresolved_growth(J: np.ndarray, h: np.ndarray) -> list[complex | None]:
    """Per row, the fastest growing eigenvalue of J (R, n, n) that a ROS2 step h (R,) does not
    resolve (Re λ > 1e-6 + 1e-3|λ| and |λ|h > :data:`ROS2_MAX_GROWING_LH`), or None."""
    out: list[complex | None] = [None] * J.shape[0]
    lam = _eigenvalues(J)  # NaN rows compare False: no verdict from this guard there
    with np.errstate(invalid="ignore"):
        growing = (lam.real > 1e-6 + 1e-3 * np.abs(lam)) & (np.abs(lam) * h[:, None] > ROS2_MAX_GROWING_LH)
    for i in np.flatnonzero(growing.any(axis=1)):
        cand = np.where(growing[i], np.abs(lam[i]), -1.0)
        out[i] = complex(lam[i, int(np.argmax(cand))])
    return out


def _limit_pattern(rhs: BatchRhs, z: np.ndarray, u_cmd: np.ndarray) -> np.ndarray:
    """(R, 4m) bool: each input commanded above/below its position limit, or on its rate limit up/down."""
    return rhs.act.limit_pattern(z[:, rhs.n:rhs.n + rhs.m], u_cmd, rhs.lo, rhs.hi)


# _fly evaluates only the rows of the runs still flying: when the flying runs are at most this share of
# the rows, the ended ones are dropped (each row's arithmetic is its own, so this changes no number;
# a landing batch's runs end over a spread of ~1.5-3 min, and at R = 250 the batch had spent a third of
# its evaluations on runs already on the ground)
COMPACT_FRACTION = 0.9


def _fly(rhs: BatchRhs, dt: float, steps: np.ndarray, settings: IntegrationSettings, refine: int,
         schedule: np.ndarray, method: str = "rk4") -> dict[str, Any]:
    """RK4 or ROS2 of every run over its own output grid with refine·k_i substeps per
    interval; ``schedule`` (R, max steps) holds each run's k_i (0: not chosen yet;
    filled here: from the spectral radius for RK4, ceil(dt / max step) for ROS2)."""
    R, nz = rhs.z0.shape
    n, m = rhs.n, rhs.m
    kmax = int(steps.max())
    g = np.arange(R)  # the run (row of the outputs) of each row of rhs, z, M, ...: compacted as runs end
    every, h_cap = settings.cadence(dt)
    ros2 = method == "ros2"
    k_ros2 = max(1, math.ceil(dt / h_cap - 1e-9))
    M = np.zeros((R, nz, nz))  # ROS2: each run's (I − γhA)⁻¹ transposed, A its Jacobian at the last evaluation
    pattern = np.zeros((R, 4 * m), dtype=bool)
    h_of_M = np.zeros(R)
    # ż depends on t itself: through the reference, a time-varying wind or a sensor's noise
    wind = rhs.loop.wind
    by_reference = (bool(getattr(rhs.loop.reference, "time_varying", True))
                    or bool(getattr(rhs.loop.sensor, "time_varying", rhs.loop.sensor is not None)))
    timed = by_reference or callable(wind)
    # ż depends on t only through a wind with a known rate: ∂ż/∂t = (∂ż/∂w)·ẇ(t), ∂ż/∂w from the
    # Jacobian's evaluation (ros2_step's time column; module docstring), no extra evaluation per step
    nw = int(np.shape(wind(np.zeros(R)))[1]) if ros2 and timed and not by_reference and hasattr(wind, "rate") else 0
    Jw = np.zeros((R, nw, nz))  # each run's ∂ż/∂w transposed (matvec_transposed)
    Z = np.zeros((R, kmax + 1, nz))
    U_cmd = np.zeros((R, kmax + 1, m))
    U = np.zeros((R, kmax + 1, m))
    SAT = np.zeros((R, kmax + 1, m), dtype=bool)
    Rr = np.zeros((R, kmax + 1, rhs.ny))
    z = rhs.z0.copy()
    active = np.ones(R, dtype=bool)
    k_done = np.zeros(R, dtype=int)
    how = np.array(["completed"] * R, dtype=object)
    msg = np.array([""] * R, dtype=object)
    rows = np.arange(R)
    with np.errstate(all="ignore"):
        for k in range(kmax + 1):
            if 0 < active.sum() <= COMPACT_FRACTION * g.size:  # drop the rows of the runs that ended
                keep = rows[active]
                rhs, g, z, M, pattern, h_of_M, Jw = (rhs.take(keep), g[keep], z[keep], M[keep], pattern[keep],
                                                     h_of_M[keep], Jw[keep])
                wind, active, rows = rhs.loop.wind, np.ones(keep.size, dtype=bool), np.arange(keep.size)
            t = np.full(g.size, k * dt)
            f0, u_cmd, r, _ = rhs(t, z)  # also the first RK4 stage of this interval's first substep
            a = rows[active]
            ga = g[a]
            Z[ga, k], U_cmd[ga, k], Rr[ga, k] = z[a], u_cmd[a], r[a]
            U[ga, k] = rhs.act.output(z[a, n:n + m], u_cmd[a], rhs.lo[a], rhs.hi[a])
            SAT[ga, k] = (u_cmd[a] > rhs.hi[a]) | (u_cmd[a] < rhs.lo[a])
            k_done[ga] = k
            active &= k < steps[g]
            if not active.any():
                break
            need = active & (schedule[g, k] == 0)
            if need.any():
                if ros2:
                    schedule[g[need], k] = k_ros2
                elif k % every == 0 or k == 0:
                    rho = _spectral_radius(rhs, t, z)
                    schedule[g[need], k] = [substeps_for(float(rho[i]), dt, h_cap, settings) for i in rows[need]]
                else:
                    schedule[g[need], k] = schedule[g[need], k - 1]
            sub = refine * schedule[g, k]
            stiff = active & (sub > settings.max_substeps)
            for i in rows[stiff]:
                how[g[i]] = "too stiff"
                msg[g[i]] = (f"stopped at t = {k * dt:.3f} s: the loop needs {sub[i]} substeps per {dt:g} s "
                          f"(more than {settings.max_substeps})")
            active &= ~stiff
            h = dt / np.maximum(sub, 1)
            for q in range(int(sub[active].max()) if active.any() else 0):
                go = active & (q < sub)
                tq = k * dt + q * h
                hh = h[:, None]
                if q == 0:
                    k1, uq = f0, u_cmd
                else:
                    k1, uq = rhs(tq, z)[:2]
                if ros2:
                    if q == 0:  # a new A where the run's limits changed, every Jacobian interval, or a new h
                        now = _limit_pattern(rhs, z, uq)
                        fresh = go & (np.any(now != pattern, axis=1) | (h != h_of_M) | (k % every == 0))
                        if fresh.any():
                            f = rows[fresh]
                            if nw:
                                J, jw = _jacobian(rhs, tq, z, free=False, wind_columns=nw, rows=f)
                                Jw[f] = jw.transpose(0, 2, 1)
                            else:
                                J = _jacobian(rhs, tq, z, free=False, rows=f)
                            M[f] = np.linalg.inv(np.eye(nz)[None] - ROS2_GAMMA * h[f, None, None] * J
                                                 ).transpose(0, 2, 1)
                            # the guard on the refined passes only: a run's verdict always comes from
                            # one of them (closed_loop_batch), and a first pass that damped a growing mode
                            # disagrees with the refined pass that resolves it (or stops on it)
                            growth = _unresolved_growth(J, h[f]) if refine > 1 else [None] * f.size
                            for i, lam in zip(f, growth, strict=True):
                                if lam is not None:  # ROS2 would damp what grows: no verdict from it
                                    how[g[i]] = "unresolved"
                                    msg[g[i]] = (f"stopped at t = {k * dt:.3f} s: a mode grows (eigenvalue "
                                              f"{lam.real:.3g}{lam.imag:+.3g}j /s of the loop's Jacobian) "
                                              f"faster than ROS2 resolves at h = {h[i]:.3g} s (|λ|h > "
                                              f"{ROS2_MAX_GROWING_LH:g})")
                                    active[i] = go[i] = False
                            pattern[f], h_of_M[f] = now[f], h[f]
                    ft_now = None
                    if nw:
                        ft_now = matvec_transposed(Jw, wind.rate(tq))
                    elif timed:  # ∂ż/∂t now, by a forward difference (the reference's ramps)
                        dtf = 1e-7 * np.maximum(1.0, np.abs(tq))
                        ft_now = (rhs(tq + dtf, z)[0] - k1) / dtf[:, None]
                    z = np.where(go[:, None], ros2_step(lambda tt, zz, f=rhs: f(tt, zz)[0], tq, z, h, M, k1=k1,
                                                        ft=ft_now, transposed=True), z)
                    continue
                k2 = rhs(tq + 0.5 * h, z + 0.5 * hh * k1)[0]
                k3 = rhs(tq + 0.5 * h, z + 0.5 * hh * k2)[0]
                k4 = rhs(tq + h, z + hh * k3)[0]
                z = np.where(go[:, None], z + hh * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0, z)
            bad = active & ~np.all(np.isfinite(z), axis=1)
            for i in rows[bad]:
                how[g[i]], msg[g[i]] = "non-finite", f"stopped at t = {k * dt:.3f} s: non-finite state"
                z[i] = Z[g[i], k]  # keep a finite state in the batch (the run is stopped)
            active &= ~bad
            if rhs.loop.end is not None:
                ended = active & rhs.loop.end(np.full(g.size, (k + 1) * dt), z[:, :n])
                if ended.any():
                    e = rows[ended]
                    ge = g[e]
                    _, u_end, r_end, _ = rhs(np.full(g.size, (k + 1) * dt), z)
                    Z[ge, k + 1], U_cmd[ge, k + 1], Rr[ge, k + 1] = z[e], u_end[e], r_end[e]
                    U[ge, k + 1] = rhs.act.output(z[e, n:n + m], u_end[e], rhs.lo[e], rhs.hi[e])
                    SAT[ge, k + 1] = (u_end[e] > rhs.hi[e]) | (u_end[e] < rhs.lo[e])
                    k_done[ge] = k + 1
                    for i in ge:
                        how[i] = "ended"
                        msg[i] = f"ended at t = {(k + 1) * dt:.3f} s: {rhs.loop.end_reason}"
                    active &= ~ended
    used = [schedule[i, :max(int(k_done[i]), 1)] for i in range(R)]
    return {"Z": Z, "U_cmd": U_cmd, "U": U, "SAT": SAT, "R": Rr, "k_done": k_done, "how": how, "message": msg,
            "h_min": np.array([dt / (refine * u.max()) for u in used]),
            "h_max": np.array([dt / (refine * u.min()) for u in used])}


def _agree(rhs: BatchRhs, coarse: dict[str, Any], fine: dict[str, Any], i: int, rtol: float,
           dt: float) -> tuple[bool, float, str]:
    """Whether run i's two integrations tell the same story: the single-run runtime's
    ``_agreement`` on that run's rows."""
    view = SimpleNamespace(n=rhs.n, m=rhs.m, nm=rhs.nm, yi=rhs.yi, Cm=rhs.Cm, Dm=rhs.Dm, y0=rhs.y0[i])

    def run(res: dict[str, Any]) -> dict[str, Any]:
        return {"how": res["how"][i], "k_done": int(res["k_done"][i]), "Z": res["Z"][i], "R": res["R"][i]}

    return _agreement(view, run(coarse), run(fine), rtol, dt)


def closed_loop_batch(loop: BatchLoop, reference_model, *, outputs: Sequence[str], dt: float,
                      anti_windup: str = "back-calculation", tracking_time_s: float = 1.0,
                      integration: IntegrationSettings | None = None, method: str = "rk4",
                      rhs_factory: type[BatchRhs] | None = None) -> list[BatchRun]:
    """Fly every run of ``loop`` (module docstring) by ``method`` (one of
    :data:`BATCH_METHODS`); one :class:`BatchRun` per run, in order.  ``rhs_factory``:
    a :class:`BatchRhs` subclass that evaluates the same right-hand side faster (e.g.
    :class:`tsdesign.landing.compiled.CompiledLandingRhs`); default :class:`BatchRhs`."""
    settings = integration or IntegrationSettings()
    if method not in BATCH_METHODS:
        raise InvalidInput(f"closed_loop_batch: method must be one of {BATCH_METHODS}, got {method!r}")
    if not (dt > 0 and math.isfinite(dt)):
        raise InvalidInput(f"dt (the output interval) must be a positive number of seconds, got {dt}")
    if anti_windup not in ANTI_WINDUP:
        raise InvalidInput(f"anti_windup must be one of {ANTI_WINDUP}, got {anti_windup!r}")
    if settings.method == "lsoda":
        raise InvalidInput("closed_loop_batch integrates by RK4 only (IntegrationSettings.method 'auto' or 'rk4')")
    tf = np.asarray(loop.t_final_s, float)
    if not np.all(np.isfinite(tf) & (tf > 0)):
        raise InvalidInput(f"t_final_s must be positive numbers of seconds, got {tf}")
    R = loop.runs
    shapes = {"x_trim": (loop.x_trim, 2), "u_trim": (loop.u_trim, 2), "t_final_s": (tf, 1),
              "law.x0": (loop.law.x0, 2), "law.u0": (loop.law.u0, 2)}
    if callable(loop.wind):
        if loop.wind.runs != R:
            raise InvalidInput(f"BatchLoop.wind must give one row per run ({R} runs, from x_trim), "
                               f"got {loop.wind.runs}")
    elif loop.wind is not None:
        shapes["wind"] = (np.asarray(loop.wind), 2)
    for name, (arr, nd) in shapes.items():
        if arr.ndim != nd or arr.shape[0] != R:
            raise InvalidInput(f"BatchLoop.{name} must have one {'row' if nd == 2 else 'value'} per run "
                               f"({R} runs, from x_trim), got shape {arr.shape}")
    steps = np.ceil(tf / dt - 1e-9).astype(int)
    results: list[BatchRun | None] = [None] * R
    todo = np.arange(R)  # runs (indices into loop) still being refined
    make = BatchRhs if rhs_factory is None else rhs_factory
    sub_loop, rhs = loop, make(loop, reference_model, outputs, anti_windup, tracking_time_s)
    schedule = np.zeros((R, int(steps.max())), dtype=int)
    prev = _fly(rhs, dt, steps, settings, 1, schedule, method)
    checks: list[list[dict[str, Any]]] = [[] for _ in range(R)]
    for level in range(1, settings.max_refinements + 1):
        sched = schedule[todo]
        fine = _fly(rhs, dt, steps[todo], settings, 2**level, sched, method)
        schedule[todo] = sched  # intervals first reached at this level keep their k_i (as the single-run runtime)
        keep = []
        for j, i in enumerate(todo):
            ok, worst, why = _agree(rhs, prev, fine, j, settings.rtol, dt)
            checks[i].append({"refine": 2**level, "agree": ok,
                              "difference": worst if math.isfinite(worst) else None, "why": why})
            last = level == settings.max_refinements
            if ok or last:
                results[i] = _run(rhs, fine, j, dt, ok, checks[i], settings, method)
            else:
                keep.append(j)
        if not keep:
            break
        sel = np.array(keep)
        todo = todo[sel]
        sub_loop = sub_loop.take(sel)
        rhs = make(sub_loop, reference_model, outputs, anti_windup, tracking_time_s)
        prev = {k: (v[sel] if isinstance(v, np.ndarray) else v) for k, v in fine.items()}
    return [r for r in results if r is not None]


def _run(rhs: BatchRhs, res: dict[str, Any], j: int, dt: float, converged: bool, checks: list[dict[str, Any]],
         settings: IntegrationSettings, method: str) -> BatchRun:
    how, message = res["how"][j], res["message"][j]
    if not converged:
        status = RunStatus.NOT_CONVERGED
        message = (f"not converged: with {len(checks)} refinement(s) the answer still changes "
                   f"({checks[-1]['why']}); finest run: {message or 'completed'}")
    else:
        status = {"completed": RunStatus.FLOWN, "ended": RunStatus.ENDED,
                  "unresolved": RunStatus.NOT_CONVERGED}.get(how, RunStatus.NUMERICALLY_UNSTABLE)
        if status == RunStatus.NUMERICALLY_UNSTABLE:
            message = f"numerically unstable: {message}"
        elif status == RunStatus.NOT_CONVERGED:
            message = f"not converged: {message}"
    kd = int(res["k_done"][j])
    sl = slice(0, kd + 1)
    Z = res["Z"][j, sl]
    steps = (f"substeps from each run's spectral radius (safety {settings.safety})" if method == "rk4" else
             "W-matrix each run's Jacobian, renewed every "
             f"{settings.jacobian_interval_s:g} s and where its actuators' limits change")
    integ = {"method": f"{method} (batched), {steps}, step-halving check (rtol {settings.rtol})",
             "output_interval_s": dt, "step_min_s": float(res["h_min"][j]), "step_max_s": float(res["h_max"][j]),
             "refinements": len(checks), "converged": converged, "checks": checks}
    return BatchRun(status=status, message=message, t=np.arange(kd + 1) * dt, x=Z[:, :rhs.n],
                    u_command=res["U_cmd"][j, sl], u=res["U"][j, sl], saturated=res["SAT"][j, sl], integration=integ)
