"""A helper of the noise tests (not a test module): Monte Carlo paths of a linear loop driven by
first-order noise, sampled exactly."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm


def noise_walk(A_loop: np.ndarray, b_noise: np.ndarray, sigma: float, tau: float, dt: float, x: np.ndarray,
               steps: int, rng: np.random.Generator) -> np.ndarray:
    """The paths x (N, n + 1) of the state (q, n) of q' = A_loop q + b_noise n with the noise
    n' = −n/τ + √(2/τ) σ w, after ``steps`` exact samples of ``dt`` (the transition and the
    noise covariance by Van Loan's block exponential, 1978)."""
    n = A_loop.shape[0]
    A = np.zeros((n + 1, n + 1))
    A[:n, :n], A[:n, n], A[n, n] = A_loop, b_noise, -1.0 / tau
    Bw = np.zeros((n + 1, 1))
    Bw[n, 0] = np.sqrt(2.0 / tau) * sigma
    E = expm(np.block([[-A, Bw @ Bw.T], [np.zeros_like(A), A.T]]) * dt)
    Phi = E[n + 1:, n + 1:].T
    Q = Phi @ E[:n + 1, n + 1:]
    Lq = np.linalg.cholesky(0.5 * (Q + Q.T) + 1e-15 * np.eye(n + 1))
    for _ in range(steps):
        x = x @ Phi.T + rng.standard_normal(x.shape) @ Lq.T
    return x
