"""A certified computation/transport delay for a law flown sampled: the largest whole number of
samples its command may arrive late with the loop still stable, for arbitrarily time-varying weights.

A law sampled every T seconds whose command u_k = K(β_k) ξ_k reaches the surfaces N samples
later (N ≥ 1: the flight computer's frame, a bus, an actuator's electronics) gives, at the
samples, with the vertex i's exact ZOH discretisation (Φ_i, Γ_i) (:mod:`tsdesign.lmi.sampled`),

    χ_{k+1} = A(β_k) χ_k,   χ = (ξ, u_{k−1}, …, u_{k−N}),

    A(β) = [[Φ(β), 0, …, 0, Γ(β)],
            [K(β), 0, …, 0, 0  ],
            [0,    I, …, 0, 0  ],
            …
            [0,    0, …, I, 0  ]]                                            (eq. D-1)

affine in β (each block is one vertex quantity), so A(β) = Σβ_i A_i.  The loop is stable for
every sequence β_k if one P ≻ 0 satisfies A_iᵀ P A_i − P ≺ 0 at every vertex (the set of A with
AᵀPA ≺ P is convex: it is [[P, AᵀP], [PA, P]] ≻ 0), which is what is checked, N = 1, 2, …: the
certified delay is the largest N·T found before the first N without such a P
(docs/sampled_design.md, §5).  The frozen vertices' spectral radii are reported beside it (a
necessary condition: a frozen loop unstable at N + 1 samples shows how far the certificate is from
the frozen loops').
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import InvalidInput
from .reference import AugmentedTS
from .sampled import discretize

__all__ = ["CERTIFIED_DELAY_MAX_S", "certified_delay", "delayed_vertices"]

CERTIFIED_DELAY_MAX_S = 0.3  # the engineering verdict tries delays up to this (twice the 150 ms asked of a law)


def delayed_vertices(design, aug: AugmentedTS, sample_time_s: float, samples: int) -> list[np.ndarray]:
    """The vertex matrices A_i of eq. (D-1) for a command ``samples`` ≥ 1 samples late."""
    if not (isinstance(samples, int | np.integer) and samples >= 1):
        raise InvalidInput(f"samples (the delay in samples) must be an integer >= 1, got {samples!r}")
    T = float(sample_time_s)
    d = discretize(aug, T)
    na, m, N = aug.n_a, aug.m, int(samples)
    out = []
    for i in range(aug.r):
        K, _ = design.gains(np.eye(aug.r)[i])
        A = np.zeros((na + N * m, na + N * m))
        A[:na, :na] = np.eye(na) + T * d.A[i]
        A[:na, na + (N - 1) * m:] = T * d.Bu[i]
        A[na:na + m, :na] = K
        for k in range(1, N):
            A[na + k * m:na + (k + 1) * m, na + (k - 1) * m:na + k * m] = np.eye(m)
        out.append(A)
    return out


def _common_lyapunov(As: list[np.ndarray], solver: str = "CLARABEL") -> tuple[bool, float]:
    """Whether one P has AᵢᵀPAᵢ − P ≺ 0 at every vertex: the solver looks for P ⪰ I with
    P − AᵢᵀPAᵢ ⪰ I (any P, scaled up, meets these), minimising trace P; the answer is then checked
    with numpy.  (found, the smallest eigenvalue of P − AᵢᵀPAᵢ over the vertices, relative to P's
    largest)."""
    import warnings

    import cvxpy as cp

    n = As[0].shape[0]
    P = cp.Variable((n, n), symmetric=True)
    eye = np.eye(n)
    cons = [P >> eye] + [P - A.T @ P @ A >> eye for A in As]
    prob = cp.Problem(cp.Minimize(cp.trace(P)), cons)
    try:
        with warnings.catch_warnings():  # "may be inaccurate": the numpy check below decides
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver=solver)
    except cp.error.SolverError:
        return False, -math.inf
    if P.value is None:
        return False, -math.inf
    Pv = 0.5 * (P.value + P.value.T)
    top = float(np.linalg.eigvalsh(Pv)[-1])
    if float(np.linalg.eigvalsh(Pv)[0]) <= 0:
        return False, -math.inf
    worst = min(float(np.linalg.eigvalsh(Pv - A.T @ Pv @ A)[0]) for A in As) / top
    return worst > 1e-9, worst


def certified_delay(design, aug: AugmentedTS, sample_time_s: float, *, max_samples: int = 20) -> dict[str, Any]:
    """The certified delay of ``design`` flown every ``sample_time_s`` (module docstring): the
    largest N ≤ ``max_samples`` with a common Lyapunov matrix for the loop N samples late, N·T in
    seconds, and each tried N's frozen spectral radius (the largest over the vertices)."""
    T = float(sample_time_s)
    if not (math.isfinite(T) and T > 0):
        raise InvalidInput(f"sample_time_s must be a positive number of seconds, got {sample_time_s!r}")
    tried = []
    certified = 0
    for N in range(1, int(max_samples) + 1):
        As = delayed_vertices(design, aug, T, N)
        rho = max(float(np.max(np.abs(np.linalg.eigvals(A)))) for A in As)
        ok = rho < 1 and _common_lyapunov(As)[0]
        tried.append({"samples": N, "delay_s": N * T, "certified": bool(ok), "frozen_spectral_radius": rho})
        if not ok:
            break
        certified = N
    return {"sample_time_s": T, "certified_samples": certified, "certified_delay_s": certified * T,
            "reached_max": certified == int(max_samples), "tried": tried,
            "certifies": "the loop stable with every command arriving N samples late, for arbitrarily "
                         "time-varying weights (one Lyapunov matrix on the sampled vertices, eq. D-1)"}
