"""Frozen-weight analysis: the closed-loop H∞ norm at fixed β, to set beside γ."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInput
from .design_record import Design
from .reference import AugmentedTS

__all__ = ["frozen_closed_loop", "frozen_hinf", "hinf_norm", "pole_summary", "ramp_lag"]


def hinf_norm(A, B, C, D, *, tol: float = 1e-6, dt: float | None = None) -> float:
    """‖C(sI − A)⁻¹B + D‖∞ by python-control (Hamiltonian bisection; inf if A
    is not Hurwitz); with ``dt`` the discrete-time system's ‖C(zI − A)⁻¹B + D‖∞ (inf if A
    has an eigenvalue on or outside the unit circle).  D is padded with zero rows/columns to a
    square shape: python-control 0.10's scipy method needs square D, and zero channels do
    not change the norm."""
    import control

    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    lam = np.linalg.eigvals(A)
    if (np.max(np.abs(lam)) >= 1.0) if dt is not None else (np.max(lam.real) >= 0):
        return float("inf")
    p, m = D.shape
    k = max(p, m)
    Bp = np.hstack([B, np.zeros((A.shape[0], k - m))])
    Cp = np.vstack([C, np.zeros((k - p, A.shape[0]))])
    Dp = np.zeros((k, k))
    Dp[:p, :m] = D
    sys = control.ss(A, Bp, Cp, Dp) if dt is None else control.ss(A, Bp, Cp, Dp, float(dt))
    return float(control.norm(sys, "inf", tol=tol))


def frozen_closed_loop(design: Design, aug: AugmentedTS, beta: np.ndarray):
    """(A, B, C, D) of the closed loop with the weights frozen at β:
    A = Ā(β) + B̄_u(β)K(β), B = B̄_w⁰(β) + B̄_u(β)N(β)E_r, C = C_z + D_zu K(β),
    D = D_zu N(β) E_r."""
    beta = np.asarray(beta, dtype=float)
    A = np.tensordot(beta, aug.A, axes=1)
    Bu = np.tensordot(beta, aug.Bu, axes=1)
    Bw0 = np.tensordot(beta, aug.Bw0, axes=1)
    K, N = design.gains(beta)
    return A + Bu @ K, Bw0 + Bu @ N @ aug.Er, aug.Cz + aug.Dzu @ K, aug.Dzu @ N @ aug.Er


def frozen_hinf(design: Design, aug: AugmentedTS, grid: int | np.ndarray = 5, *, tol: float = 1e-6) -> dict:
    """Closed-loop H∞ norms (python-control) on a grid of frozen weights.

    Parameters
    ----------
    grid : int or (N, P) array
        Premise points; an int gives that many points per premise over the
        TS model's box (plus the vertices themselves, β = e_i).

    Returns
    -------
    dict with ``norms`` (per point), ``max``, ``unstable`` (count), ``points``,
    the design's ``gamma`` for comparison, ``poles`` ((points, n_a) complex: the
    eigenvalues of each frozen closed loop's A) and ``vertex_points`` (the first
    ``r`` points are the vertices).  A sampled design (``constraints["sampled"]``) is
    checked on the loop sampled exactly at each point (the continuous model interpolated, then
    discretised: :func:`~tsdesign.lmi.sampled.frozen_discrete_loop`), its discrete-time norm, and its
    poles are given as s-plane equivalents ln(z)/T.
    """
    from .sampled import frozen_discrete_loop

    sampled = (design.constraints or {}).get("sampled")
    T = None if sampled is None else float(sampled["sample_time_s"])
    ts = aug.ts_model
    betas = [np.eye(aug.r)[i] for i in range(aug.r)]
    if ts.modes:
        if np.isscalar(grid):
            axes = [np.linspace(lo, hi, int(grid)) for lo, hi in ts.bounds]
            P = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(axes))
        else:
            P = np.asarray(grid, dtype=float)
        betas += list(ts.weights(P))
    norms, unstable, poles = [], 0, []
    for b in betas:
        if T is None:
            loop = frozen_closed_loop(design, aug, b)
            poles.append(np.linalg.eigvals(loop[0]))
        else:
            loop = frozen_discrete_loop(design, aug, b, T)
            poles.append(np.log(np.linalg.eigvals(loop[0]).astype(complex)) / T)
        h = hinf_norm(*loop, tol=tol, dt=T)
        unstable += int(not np.isfinite(h))
        norms.append(h)
    norms_arr = np.array(norms)
    return {"norms": norms_arr, "max": float(np.max(norms_arr)), "unstable": unstable, "points": len(betas),
            "gamma": design.gamma, "poles": np.array(poles), "vertex_points": aug.r}


def pole_summary(poles: np.ndarray) -> dict[str, float]:
    """What a pole map says in three numbers, over every frozen loop's poles ``poles`` (any shape,
    complex): the largest real part [rad/s] (the slowest decay; ≥ 0: a frozen loop not stable),
    the smallest damping ratio ζ = −Re λ / |λ| among the poles λ ≠ 0, and the largest |λ| [rad/s]
    (the fastest mode, what an integrator step and an actuator bandwidth must follow)."""
    lam = np.asarray(poles, dtype=complex).ravel()
    mod = np.abs(lam)
    nz = lam[mod > 1e-12]
    return {"max_real_rad_s": float(np.max(lam.real)),
            "min_damping": float(np.min(-nz.real / np.abs(nz))) if nz.size else float("nan"),
            "max_modulus_rad_s": float(np.max(mod))}


def ramp_lag(design: Design, aug: AugmentedTS, beta: np.ndarray) -> np.ndarray:
    """The lag matrix L (n_y × n_r, seconds) of the frozen closed loop from the
    references r to the tracked outputs y = C x: on ramps, in steady state,
    y(t) = r(t) − L ṙ, so the reference r = r_path + L ṙ_path puts y on the path.

    With T(s) = C̄ (sI − A)⁻¹ B_r the closed loop of :func:`frozen_closed_loop`
    (B_r its columns of r; C̄ = [C 0 0] picks y from ξ = (x, x_m, e_i)), the
    expansion T(s) = T(0) + T'(0) s + … about s = 0 gives, for a ramp r = r₀ + ṙ t,
    y(t) → T(0) r(t) + T'(0) ṙ, with T(0) = −C̄ A⁻¹ B_r (the identity when the law
    integrates y_m − y and the reference model has unit DC gain) and
    T'(0) = −C̄ A⁻² B_r; L = −T(0)⁻¹ T'(0).  For the reference model alone
    (ẏ_m = (r − y_m)/τ) L = τ.  Raises :class:`~tsdesign.errors.InvalidInput` (a
    ValueError) when the loop is not Hurwitz, so that a landing run at such weights is
    recorded as not flown instead of stopping its campaign."""
    A, B, _, _ = frozen_closed_loop(design, aug, beta)
    worst = float(np.max(np.linalg.eigvals(A).real))
    if worst >= 0:
        raise InvalidInput(f"ramp_lag: the frozen closed loop is not stable (largest real part of its "
                           f"eigenvalues {worst:.3g} rad/s, must be < 0)")
    Br = B[:, :aug.n_r]
    Cy = np.zeros((aug.n_y, aug.n_a))
    Cy[:, :aug.n] = aug.C
    AiB = np.linalg.solve(A, Br)
    T0 = -Cy @ AiB
    T1 = -Cy @ np.linalg.solve(A, AiB)
    return -np.linalg.solve(T0, T1)


def first_order_noise_covariance(A_loop: np.ndarray, b_noise: np.ndarray, sigma: float, tau: float) -> np.ndarray:
    """The stationary covariance S of (q, n) for q' = A_loop q + b_noise n driven by first-order
    noise n' = −n/τ + √(2/τ) σ w (variance σ², correlation time τ): the solution of
    A S + S Aᵀ + B Bᵀ = 0 with A = [[A_loop, b_noise], [0, −1/τ]], B = [0; √(2/τ) σ] (A_loop
    Hurwitz).  The noise-to-command table (:func:`tsdesign.lmi.engineering.noise_rms`) and the
    noise in an observer's estimate (:func:`tsdesign.lmi.observer.estimate_noise`) read it."""
    import math

    from scipy.linalg import solve_continuous_lyapunov

    n = A_loop.shape[0]
    A = np.zeros((n + 1, n + 1))
    A[:n, :n], A[:n, n] = A_loop, b_noise
    A[n, n] = -1.0 / tau
    Bw = np.zeros((n + 1, 1))
    Bw[n, 0] = math.sqrt(2.0 / tau) * sigma
    return solve_continuous_lyapunov(A, -Bw @ Bw.T)
