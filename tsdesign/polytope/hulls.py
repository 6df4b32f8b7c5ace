"""Convex hulls of TP weighting functions (TPtool ``genhull``; the reference
note ``docs/tp_model_transformation.md`` §1.3).

Every function takes the discretised singular functions U (N × r, columns
orthonormal, from the HOSVD) and returns weights W (N × q) that are

* SN (sum normalised): every row sums to 1, and
* NN (non-negative),

with span(W) ⊇ span(U), so the least-squares core on the sampled data
reproduces at least what U did.  ``"rno-ino"``, ``"ino"`` and ``"cno"`` add
their normality properties.  q = r when the constant function lies in
span(U), else r + 1 (SN needs it).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..errors import InvalidInput

__all__ = ["HULLS", "sn", "snnn", "ino", "rno_ino", "cno", "close", "hull_weights"]

HULLS = ("snnn", "rno-ino", "ino", "cno", "close")

_CONST_TOL = 1e-5  # TPtool: "1 in span(U)" when max |U U^T 1 - 1| < 1e-5


def sn(U: np.ndarray) -> np.ndarray:
    """Sum normalisation [Baranyi 1999]: [C, 1 − C·1], C a basis of the
    non-constant part of span(U).

    If the constant is in span(U) (to 1e-5, TPtool's test), C are the r − 1
    leading directions of the centred U and the result has r columns, with
    span exactly span(U) ∪ {1} (the 1e-5 discrepancy is absorbed into the
    constant).  Otherwise C = U and the result has r + 1 columns.
    """
    U = np.asarray(U, dtype=float)
    N, r = U.shape
    one = np.ones(N)
    coef, *_ = np.linalg.lstsq(U, one, rcond=None)
    if np.max(np.abs(U @ coef - one)) < _CONST_TOL:
        if r == 1:
            return one[:, None]
        Uc = U - U.mean(axis=0)
        Q, _s, _ = np.linalg.svd(Uc, full_matrices=False)
        C = Q[:, : r - 1]
    else:
        C = U
    return np.column_stack([C, one - C.sum(axis=1)])


def _nn(W: np.ndarray) -> np.ndarray:
    """Non-negativeness on an SN matrix: W·(c I + d 11ᵀ), c + n d = 1, with
    the largest |c| that keeps every entry ≥ 0 [Baranyi 1999]."""
    n = W.shape[1]
    if n == 1:
        return W
    u_min = min(float(W.min()), 0.0)
    u_max = max(float(W.max()), 2.0 / n)
    c1 = 1.0 / (1.0 - n * u_min)
    c2 = 1.0 / (1.0 - n * u_max)
    c = c2 if c1 < -c2 else c1
    return c * W + (1.0 - c) / n


def _clean(W: np.ndarray) -> np.ndarray:
    """Round-off below zero (≥ −1e-12) to zero; leaves SN to round-off."""
    return np.where((W < 0) & (W > -1e-12), 0.0, W)


def snnn(U: np.ndarray) -> np.ndarray:
    """SN then NN ([Baranyi 1999]; TPtool ``'snnn'`` / ``'hull'``)."""
    return _clean(_nn(sn(U)))


def _minmax2(W: np.ndarray) -> np.ndarray:
    """Two SN weights: the affine min–max rescaling (RNO + INO = normal)."""
    u = W[:, 0]
    span = u.max() - u.min()
    if span <= 0:
        raise InvalidInput("a constant weighting function cannot be normalised")
    w1 = (u - u.min()) / span
    return np.column_stack([w1, 1.0 - w1])


def ino(U: np.ndarray) -> np.ndarray:
    """INO (inverted normality): every weight reaches 0 — SNNN, then the
    enclosing simplex with faces at the column minima, W ← (W − 1 m)/(1 − Σm)."""
    W = snnn(U)
    if W.shape[1] == 1:
        return W
    if W.shape[1] == 2:
        return _minmax2(W)
    m = W.min(axis=0)
    return _clean((W - m) / (1.0 - m.sum()))


def _rno_step(U0: np.ndarray, a: float) -> tuple[np.ndarray, float]:
    """One evaluation of TPtool's ``rnodiff``: expand/shrink the first i
    columns about the simplex centre by a, make them INO, equalise their
    maxima, scale so the complementary column reaches 0; D = 0 is RNO."""
    i = U0.shape[1]
    s = U0.sum(axis=1)
    U1 = U0 + ((a - 1.0) / i) * s[:, None]
    U2 = U1 - U1.min(axis=0)
    mx = U2.max(axis=0)
    if np.any(mx <= 0):
        return U2, np.nan
    U3 = U2 / mx
    U4 = U3 / U3.sum(axis=1).max()
    rs = U4.sum(axis=1)
    return U4, float(1.0 - rs.min() - U4[:, 0].max())


def rno_ino(U: np.ndarray) -> np.ndarray:
    """RNO-INO weights (Várkonyi, Tikk, Korondi, Baranyi, INES 2005; TPtool
    ``rnoino``) from an SNNN start: all column minima 0 (INO) and all column
    maxima equal (RNO).

    The SNNN simplex is projected down to two columns, then grown back one
    dimension at a time; at each step the scalar a of :func:`_rno_step` is
    bracketed by doubling, then found by Brent's method (brentq).  Two weights: the
    min–max rescaling (TPtool returns SNNN unchanged there, which is not INO).
    """
    W = snnn(U)
    r = W.shape[1]
    if r == 1:
        return W
    if r == 2:
        return _minmax2(W)
    V = W.copy()
    saved: dict[int, np.ndarray] = {}
    for i in range(r - 1, 1, -1):
        saved[i] = V[:, i].copy()
        V = V[:, :i] + saved[i][:, None] / i
    for i in range(2, r):
        V = V - saved[i][:, None] / i
        U0 = V[:, :i] if V.shape[1] >= i else V
        a = _find_root(lambda aa, U0=U0: _rno_step(U0, aa)[1])
        U4, _ = _rno_step(U0, a)
        V = np.column_stack([U4, 1.0 - U4.sum(axis=1)])
    return _clean(V)


def _find_root(D) -> float:
    """Root of D(a) near a = 1: bracket by doubling the step, then ``scipy.optimize.brentq``."""
    a0 = 1.0
    d0 = D(a0)
    if d0 == 0.0:
        return a0
    bracket = None
    step = 0.01
    for _ in range(80):
        for cand in (a0 + step, a0 - step):
            dc = D(cand)
            if np.isfinite(dc) and np.sign(dc) != np.sign(d0):
                bracket = (a0, cand) if cand > a0 else (cand, a0)
                break
        if bracket is not None:
            break
        step *= 2.0
    if bracket is None:
        raise RuntimeError("RNO-INO: no root of the normality condition found (degenerate weights)")
    lo, hi = bracket
    return float(brentq(D, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))


def cno(U: np.ndarray, *, seed: int = 0, starts: int = 8) -> np.ndarray:
    """CNO ("close to normal"): weights whose maxima come close to 1.

    In the spirit of TPtool's ``cno``: W = INO(SNNN · T) over SN-preserving
    transformations T (rows summing to 1), minimising Σ_j |log max_i W_ij|
    by Nelder–Mead from ``starts`` seeded random starts (TPtool: 50, clock
    seeded) and the SNNN start.  Every candidate is SN, NN and INO; the
    result is reproducible for a given seed.  Two weights: min–max rescaling.
    """
    from scipy.optimize import minimize

    W0 = snnn(U)
    r = W0.shape[1]
    if r <= 2:
        return W0 if r == 1 else _minmax2(W0)

    def weights(theta: np.ndarray) -> np.ndarray | None:
        T = np.empty((r, r))
        T[:, : r - 1] = theta.reshape(r, r - 1)
        T[:, r - 1] = 1.0 - T[:, : r - 1].sum(axis=1)
        W = W0 @ T
        m = W.min(axis=0)
        denom = 1.0 - m.sum()
        if not np.isfinite(denom) or denom <= 1e-9:
            return None
        W = (W - m) / denom
        return W

    def cost(theta: np.ndarray) -> float:
        W = weights(theta)
        if W is None:
            return 1e6
        mx = W.max(axis=0)
        if np.any(mx <= 1e-12):
            return 1e6
        return float(np.sum(np.abs(np.log(mx))))

    rng = np.random.default_rng(seed)
    eye = np.eye(r)[:, : r - 1].ravel()
    best_theta, best = eye, cost(eye)
    for k in range(starts + 1):
        start = eye if k == 0 else eye + 0.3 * rng.standard_normal(eye.size)
        res = minimize(cost, start, method="Nelder-Mead",
                       options={"maxiter": 150 * eye.size, "xatol": 1e-8, "fatol": 1e-10})
        if res.fun < best:
            best, best_theta = float(res.fun), res.x
    W = weights(best_theta)
    return _clean(W if W is not None else ino(U))


def close(U: np.ndarray) -> np.ndarray:
    """TPtool's default ``'close'``: W = [U 1]·M with W ≥ 0, W·1 = 1, each
    weight pulled to 1 at one of q equally spaced grid rows (least squares,
    a small QP solved with cvxpy/Clarabel)."""
    import cvxpy as cp

    base = sn(U)  # spans span(U) ∪ {1} with q columns
    N, q = base.shape
    if q == 1:
        return base
    rows = np.round(np.linspace(0, N - 1, q)).astype(int)
    M = cp.Variable((q, q))
    W = base @ M
    cons = [W >= 0, cp.sum(W, axis=1) == 1]
    obj = cp.Minimize(cp.sum_squares(cp.hstack([W[rows[j], j] for j in range(q)]) - 1.0))
    prob = cp.Problem(obj, cons)
    prob.solve(solver="CLARABEL")
    if M.value is None:
        return snnn(U)
    Wv = base @ M.value
    Wv = np.maximum(Wv, 0.0)
    return Wv / Wv.sum(axis=1, keepdims=True)


def hull_weights(U: np.ndarray, hull: str, *, seed: int = 0) -> np.ndarray:
    """Dispatch by name (one of :data:`HULLS`)."""
    if hull == "snnn":
        return snnn(U)
    if hull == "rno-ino":
        return rno_ino(U)
    if hull == "ino":
        return ino(U)
    if hull == "cno":
        return cno(U, seed=seed)
    if hull == "close":
        return close(U)
    raise InvalidInput(f"hull must be one of {HULLS}, got {hull!r}")
