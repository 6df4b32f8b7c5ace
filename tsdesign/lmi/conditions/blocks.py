"""The LMI blocks of every design condition, written once for four back-ends:
cvxpy expressions (synthesis), :class:`~tsdesign.lmi.affine.Affine` (direct assembly for the
built-in solver), :class:`~tsdesign.lmi.factored.Factored` (the matrix-variable structure the
solver's Schur complement uses) and numpy arrays (independent verification).

Each builder returns the **lower** blocks of a symmetric block matrix;
:func:`symmetric` fills the upper part with exact transposes, so a
transposition slip cannot be averaged away by cvxpy's symmetric-part rule
(cvxpy issue #674; docs/theorem1.md §2).

Theorem 1 ([C] eq. 6, corrected as in docs/theorem1.md §2):

.. math::

    \\Theta_{ij} = \\begin{bmatrix}
      \\Delta - \\mathrm{He}(\\bar A_i R + \\bar B_{ui} S_j) & * & * & * \\\\
      \\tilde P_i + R^T - \\mu(\\bar A_i R + \\bar B_{ui} S_j) & \\mu\\,\\mathrm{He}(R) & * & * \\\\
      -\\bar B_{w,ij}^T & -\\mu \\bar B_{w,ij}^T & -I & * \\\\
      C_z R + D_{zu} S_j & 0 & D_{zw,ij} & -\\gamma^2 I \\end{bmatrix}

The (2,1) block has R^T (R there gives false certificates); the (4,1) block
has the effort term D_zu S_j and (4,3) the feedthrough D_zu N_j E_r that the
printed (6) omits for z = e_i; Δ is the membership-derivative term, replaced
per condition (0, or Σ φ_k (P̃_k + X)).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["block", "symmetric", "theta_blocks", "upsilon_blocks"]


def symmetric(lower: list[list[Any]], backend: str):
    """Full symmetric block matrix from its lower blocks (``None`` above)."""
    k = len(lower)
    return block([[lower[a][b] if b <= a else lower[b][a].T for b in range(k)] for a in range(k)], backend)


def block(rows: list[list[Any]], backend: str):
    """A block matrix from all its blocks (no symmetry implied), in either back-end."""
    if backend == "numpy":
        return np.block(rows)
    if backend == "affine":
        from ..affine import Affine, bmat

        n = next(b.n for row in rows for b in row if isinstance(b, Affine))
        return bmat(rows, n)
    if backend == "factored":
        from ..factored import fbmat

        return fbmat(rows)
    import cvxpy as cp

    return cp.bmat(rows)


def _zeros(shape, backend):
    return np.zeros(shape)


def theta_blocks(aug, i: int, j: int, R, S_j, N_j, P_i, delta, mu, Delta, backend: str):
    """Lower blocks of Θ_ij (Theorem 1, corrected)."""
    na, nwa, nz = aug.n_a, aug.n_wa, aug.n_z
    AR = aug.A[i] @ R + aug.Bu[i] @ S_j
    Bw = aug.Bw0[i] + aug.Bu[i] @ N_j @ aug.Er
    Dzw = aug.Dzu @ N_j @ aug.Er
    L11 = -(AR + AR.T) if Delta is None else Delta - (AR + AR.T)
    return [
        [L11],
        [P_i + R.T - mu * AR, mu * (R + R.T)],
        [-Bw.T, -mu * Bw.T, -np.eye(nwa)],
        [aug.Cz @ R + aug.Dzu @ S_j, _zeros((nz, na), backend), Dzw, -delta * np.eye(nz)],
    ]


def upsilon_blocks(aug, i: int, j: int, X_j, F_j, N_j, delta, Xphi, backend: str):
    """Lower blocks of the dual (V = ξᵀX⁻¹ξ) H∞ LMI for rule pair (i, j):

    [[X_φ + He(Ā_i X_j + B̄_ui F_j), B̄_w,ij, (C_z X_j + D_zu F_j)ᵀ],
     [*, −I, D_zw,ijᵀ], [*, *, −γ² I]]

    (non-PDC with rule-dependent X_j; quadratic PDC and the LTI bounded-real
    lemma with X_j = X, X_φ = 0).  docs/theorem1.md §3.
    """
    nwa, nz = aug.n_wa, aug.n_z
    AX = aug.A[i] @ X_j + aug.Bu[i] @ F_j
    Bw = aug.Bw0[i] + aug.Bu[i] @ N_j @ aug.Er
    Dzw = aug.Dzu @ N_j @ aug.Er
    L11 = AX + AX.T if Xphi is None else Xphi + AX + AX.T
    return [
        [L11],
        [Bw.T, -np.eye(nwa)],
        [aug.Cz @ X_j + aug.Dzu @ F_j, Dzw, -delta * np.eye(nz)],
    ]
