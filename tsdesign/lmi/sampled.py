"""The sampled TS model a discrete-time law is certified on: each vertex's exact ZOH discretisation.

A law evaluated every T seconds and held in between (the flight computer's frame) sees, at its
samples, ξ_{k+1} = Φ_i ξ_k + Γ_ui u_k + Γ_wi w_k for a vertex i frozen over the sample, with

    [[Φ_i, Γ_ui, Γ_wi], [0, I, 0], [0, 0, I]] = expm(T · [[Ā_i, B̄_ui, B̄_wi⁰], [0, 0, 0], [0, 0, 0]])

(Van Loan 1978): exact for u held, and for w_a = [r; w] taken constant over the sample, as the
law's own sample sees it.  The sampled TS model is Σβ_i(Φ_i, Γ_ui, Γ_wi): at a vertex it is the
exact sampled-data loop; inside the polytope it differs from the discretisation of the
interpolated model by O(T²) (Σβ_i e^{Ā_i T} against e^{Ā(β) T}), which the design's checks
measure on a premise grid (docs/sampled_design.md).

The LMIs are written on the delta-operator form of the sampled model (:func:`discretize`).
The balanced coordinates commute with the discretisation (T⁻¹ e^{ĀT} T = e^{T⁻¹ĀT T}), so a
balanced model is discretised as it is.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import InvalidInput
from .reference import AugmentedTS

__all__ = ["discretize", "frozen_discrete_loop"]


def discretize(aug: AugmentedTS, sample_time_s: float) -> AugmentedTS:
    """``aug`` in the delta-operator form of its sampled model: (Ā_i, B̄_ui, B̄_wi⁰) replaced by
    A_δi = (Φ_i − I)/T, B_δui = Γ_ui/T, B_δwi = Γ_wi/T (module docstring), so that
    ξ_{k+1} = ξ_k + T(A_δ ξ_k + B_δu u_k + B_δw w_k); C_z, D_zu, E_r unchanged (z read at the
    samples); ``info["sample_time_s"]`` set.  The delta form keeps the LMIs scaled as T → 0,
    where Φ → I makes the shift form's bounded-real lemma singular (Middleton & Goodwin 1990);
    A_δ = Ā S/T with S = ∫₀ᵀ e^{Ās} ds, never Φ − I."""
    from scipy.linalg import expm

    T = float(sample_time_s)
    if not (math.isfinite(T) and T > 0):
        raise InvalidInput(f"sample_time_s must be a positive number of seconds, got {sample_time_s!r}")
    na, m, nw = aug.n_a, aug.m, aug.n_wa
    Ad, Bu, Bw = np.empty_like(aug.A), np.empty_like(aug.Bu), np.empty_like(aug.Bw0)
    k = na + m + nw + na
    for i in range(aug.r):
        M = np.zeros((k, k))
        M[:na, :na], M[:na, na:na + m], M[:na, na + m:na + m + nw] = aug.A[i], aug.Bu[i], aug.Bw0[i]
        M[:na, na + m + nw:] = np.eye(na)
        E = expm(M * T)
        S = E[:na, na + m + nw:]  # ∫₀ᵀ e^{Ās} ds
        Ad[i], Bu[i], Bw[i] = aug.A[i] @ S / T, E[:na, na:na + m] / T, E[:na, na + m:na + m + nw] / T
    return replace(aug, A=Ad, Bu=Bu, Bw0=Bw, info={**aug.info, "sample_time_s": T})


def frozen_discrete_loop(design, aug: AugmentedTS, beta: np.ndarray, sample_time_s: float):
    """(Φ_cl, Γ_cl, C_cl, D_cl) of the loop frozen at β and sampled exactly: the continuous
    model interpolated at β, then discretised (not the interpolation of the discretised vertices),
    with the design's gains at β — the independent check of a sampled design."""
    beta = np.asarray(beta, dtype=float)
    one = replace(aug, A=np.tensordot(beta, aug.A, 1)[None], Bu=np.tensordot(beta, aug.Bu, 1)[None],
                  Bw0=np.tensordot(beta, aug.Bw0, 1)[None])
    T = float(sample_time_s)
    d = discretize(one, T)
    K, N = design.gains(beta)
    Phi, Gu, Gw = np.eye(aug.n_a) + T * d.A[0], T * d.Bu[0], T * d.Bw0[0]
    return Phi + Gu @ K, Gw + Gu @ N @ aug.Er, aug.Cz + aug.Dzu @ K, aug.Dzu @ N @ aug.Er
