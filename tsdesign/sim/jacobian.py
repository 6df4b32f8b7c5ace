"""Each run's forward-difference Jacobian of the closed loop, its spectral radius and
eigenvalues: what the steppers choose their steps from (docs/integration.md §2-3)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["BOUND_MARGIN", "WIND_STEP", "eigenvalues", "jacobian", "radius_bound", "radius_of", "spectral_radius",
           "take_held"]

WIND_STEP = 1e-6  # m/s: the forward-difference step of the Jacobian's wind columns


def jacobian(loop, t: np.ndarray, z: np.ndarray, free: bool, wind_columns: int = 0,
             rows: np.ndarray | None = None, held=None):
    """Each run's forward-difference Jacobian ∂ż/∂z (R, n_z, n_z) of ``loop``
    (:class:`~tsdesign.sim.loop.ClosedLoop`); ``free``: position limits removed.  All
    n_z + 1 evaluations in one call of the tiled loop (a row's arithmetic does not depend
    on the rows beside it).  ``wind_columns`` = k > 0: also ∂ż/∂w (R, n_z, k) with respect to
    the k wind components, from k more evaluations in the same call; returns (∂ż/∂z, ∂ż/∂w)
    then.  ``rows``: only those runs (the leading axis is then theirs), evaluated by a loop of
    those runs alone — the same numbers, at the cost of the rows asked for.  ``held``: the
    (u_cmd, schedule) of a sampled law, held through the differences (rows of the loop)."""
    if rows is not None and rows.size < z.shape[0]:
        loop, t, z = loop.take(rows), t[rows], z[rows]
        held = take_held(held, rows)
    R, nz = z.shape
    nw = wind_columns
    copies = nz + 1 + nw
    step = 1e-7 * np.maximum(1.0, np.abs(z))  # (R, n_z): the step of column k of run i
    Z = np.tile(z, (copies, 1)).reshape(copies, R, nz)
    Z[np.arange(1, nz + 1), :, np.arange(nz)] += step.T
    offset = None
    if nw:
        offset = np.zeros((copies, R, nw))
        offset[np.arange(nz + 1, copies), :, np.arange(nw)] = WIND_STEP
        offset = offset.reshape(-1, nw)
    tiled_held = take_held(held, np.tile(np.arange(R), copies))
    F = loop.tiled(copies)(np.tile(t, copies), Z.reshape(-1, nz), free=free, wind_offset=offset,
                           held=tiled_held).reshape(copies, R, nz)
    J = ((F[1:nz + 1] - F[0][None]) / step.T[:, :, None]).transpose(1, 2, 0)
    if not nw:
        return J
    return J, ((F[nz + 1:] - F[0][None]) / WIND_STEP).transpose(1, 2, 0)



def take_held(held, idx: np.ndarray):
    """Rows ``idx`` of a sampled law's held (u_cmd (R, m), schedule) pair; None stays None."""
    return None if held is None else (held[0][idx], held[1].take(idx))


def spectral_radius(loop, t: np.ndarray, z: np.ndarray, held=None, *, enough: float | None = None) -> np.ndarray:
    """ρ of each run's forward-difference Jacobian of ż(z), position limits removed (the
    stiffest the loop can be when no actuator saturates); inf where the Jacobian is not finite.

    ``enough``: the caller reads ρ only where it exceeds ``enough`` (a stepper's step is the same
    for every ρ at most that); a run whose :func:`radius_bound` is at most :data:`BOUND_MARGIN`
    times ``enough`` gets that bound instead (ρ ≤ bound ≤ enough), and its eigenvalues are not
    computed."""
    J = jacobian(loop, t, z, free=True, held=held)
    if enough is None:
        return radius_of(eigenvalues(J))
    bound = radius_bound(J)
    rho = bound.copy()
    exact = ~(bound <= BOUND_MARGIN * enough)  # NaN and inf bounds (a non-finite J) among them
    if exact.any():
        rho[exact] = radius_of(eigenvalues(J[exact]))
    return rho


BOUND_MARGIN = 0.99  # a bound within 1 % of ``enough`` is not trusted against the eigenvalues' round-off
BOUND_POWER = 8  # k of the bound ‖J^k‖∞^(1/k): three squarings (within 1.3 ρ on the landing loops)


def radius_of(lam: np.ndarray) -> np.ndarray:
    """Each row's spectral radius from its eigenvalues (R, n); inf where they are not finite."""
    return np.where(np.all(np.isfinite(lam), axis=1), np.max(np.abs(lam), axis=1), math.inf)


def radius_bound(J: np.ndarray) -> np.ndarray:
    """An upper bound on each row's spectral radius, ‖J^k‖∞^(1/k) with k = :data:`BOUND_POWER`
    (Gelfand: ρ(J)^k = ρ(J^k) ≤ ‖J^k‖ for every induced norm, and the bound tends to ρ as k grows),
    computed on J/‖J‖∞ so that the powers cannot overflow; NaN where J is not finite."""
    s = np.linalg.norm(J, np.inf, axis=(1, 2))
    ok = np.isfinite(s) & (s > 0)
    M = J / np.where(ok, s, 1.0)[:, None, None]
    k = 1
    while k < BOUND_POWER:
        M = M @ M
        k *= 2
    b = s * np.linalg.norm(M, np.inf, axis=(1, 2)) ** (1.0 / k)
    return np.where(ok, b, np.where(s == 0, 0.0, np.nan))


def eigenvalues(J: np.ndarray) -> np.ndarray:
    """Each row's eigenvalues (R, n) of J (R, n, n); NaN for a row whose J is not finite."""
    lam = np.full(J.shape[:2], np.nan + 0.0j)
    good = np.all(np.isfinite(J), axis=(1, 2))
    if good.any():
        lam[good] = np.linalg.eigvals(J[good])
    return lam
