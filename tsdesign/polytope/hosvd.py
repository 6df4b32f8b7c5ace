"""HOSVD over the parameter modes of a sampled tensor (De Lathauwer et al.
2000; TPtool ``hosvd_lpv``), and the mode products used by the TP builder.

The sampled tensor has shape (N_1, …, N_P, *value_shape); only the first P
(parameter) modes are decomposed.  The singular values of mode k are those
of the mode-k unfolding (N_k × everything else); TPtool prints them
normalised by √(∏ N_l), and so do we.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput

__all__ = ["ModeSVD", "hosvd_modes", "mode_product", "truncation_ranks"]


@dataclass(frozen=True)
class ModeSVD:
    """Left singular vectors U (N_k × N_k or fewer) and normalised singular
    values of one parameter mode."""

    U: np.ndarray
    singular_values: np.ndarray  # normalised: sigma / sqrt(prod N)


def unfold(T: np.ndarray, k: int) -> np.ndarray:
    """Mode-k unfolding: N_k rows, the other indices (C order) as columns."""
    return np.moveaxis(T, k, 0).reshape(T.shape[k], -1)


def hosvd_modes(T: np.ndarray, n_params: int) -> list[ModeSVD]:
    """SVD of every parameter-mode unfolding of ``T``."""
    n_total = int(np.prod(T.shape[:n_params]))
    out = []
    for k in range(n_params):
        M = unfold(T, k)
        # the Gram route would square the condition number (ranks need ~1e-9)
        U, s, _ = np.linalg.svd(M, full_matrices=False)
        out.append(ModeSVD(U, s / np.sqrt(n_total)))
    return out


def truncation_ranks(
    modes: Sequence[ModeSVD], keep: Sequence[int] | int | None, tol: float | None
) -> list[int]:
    """Ranks per mode from an explicit ``keep`` (int or one per mode) or an
    absolute tolerance on the normalised singular values (TPtool
    ``svdtrunc``: keep σ > tol); default tol 1e-6 · σ₁ per mode."""
    P = len(modes)
    if keep is not None:
        ks = [int(keep)] * P if np.isscalar(keep) else [int(k) for k in keep]
        if len(ks) != P:
            raise InvalidInput(f"keep must be an int or {P} ints (one per parameter), got {keep!r}")
        for k, (r, m) in enumerate(zip(ks, modes, strict=True)):
            if not 1 <= r <= m.singular_values.size:
                raise InvalidInput(f"keep[{k}] = {r} must be in [1, {m.singular_values.size}]")
        return ks
    out = []
    for m in modes:
        s = m.singular_values
        thr = tol if tol is not None else 1e-6 * s[0]
        out.append(max(1, int(np.sum(s > thr))))
    return out


def mode_product(T: np.ndarray, M: np.ndarray, k: int) -> np.ndarray:
    """T ×_k M: contract mode k of T (size N_k) with the columns of M (r × N_k)."""
    out = np.tensordot(M, T, axes=(1, k))  # new axis first
    return np.moveaxis(out, 0, k)
