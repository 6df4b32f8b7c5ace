"""What the sampled (discrete-time) dual conditions share: the discrete bounded-real lemma with
one X on the delta-operator form of the sampled TS model (:func:`tsdesign.lmi.sampled.discretize`:
ξ_{k+1} = ξ_k + T(A_δi ξ_k + B_δui u_k + B_δwi w_k)), and K_j = F_j X⁻¹.

For a rule pair (i, j) (docs/sampled_design.md, eq. S-1), with A X_ij = A_δi X + B_δui F_j,
B_w,ij = B_δwi + B_δui N_j E_r, C X_j = C_z X + D_zu F_j and D_zw,j = D_zu N_j E_r:

    [[He(A X_ij), B_w,ij, (C X_j)ᵀ, √T (A X_ij)ᵀ],
     [·, −I, D_zw,jᵀ, √T B_w,ijᵀ],
     [·, ·, −γ² I, 0],
     [·, ·, ·, −X]]  ≺ 0

Its Schur complement on −X is the dissipation inequality V(ξ_{k+1}) − V(ξ_k) < T(|w_k|² −
|z_k|²/γ²) of V = ξᵀX⁻¹ξ, so the sampled loop's ℓ2 gain is below γ, for arbitrarily
time-varying β_k (one X).  The first three block rows are the continuous dual LMI
(:func:`~.blocks.upsilon_blocks`), to which it tends as T → 0.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...errors import InvalidInput
from ._dual import DualCondition
from .base import LMI, relaxation_pairs
from .blocks import symmetric, upsilon_blocks

__all__ = ["SampledDual"]


class SampledDual(DualCondition):
    """Base of the sampled quadratic and lti conditions (not registered: ``synthesize(...,
    sample_time_s=T)`` chooses them)."""

    direct_assembly = False
    supports_sector = False
    sampled = True
    lmi_label = "Sd"

    def check(self, aug) -> None:
        if "sample_time_s" not in aug.info:
            raise InvalidInput(f"condition {self.name!r} (sampled) needs the sampled model "
                               "(tsdesign.lmi.sampled.discretize): use synthesize(..., sample_time_s=T)")

    def with_region(self, region: Any):
        if region is not None and region.active:
            raise InvalidInput("pole_region is not available with a sampled design (its regions are in the s-plane)")
        return self

    def with_input_bounds(self, bounds: Any):
        if bounds is not None:
            raise InvalidInput("input_bounds is not available with a sampled design")
        return self

    def with_h2_bound(self, bound: Any):
        if bound is not None:
            raise InvalidInput("h2_bound is not available with a sampled design")
        return self

    def lmis(self, aug, V, mu, backend) -> list[LMI]:
        X, Fs, N, delta = V["Xs"][0], V["Fs"], V["N"], V["delta"]
        rt = math.sqrt(float(aug.info["sample_time_s"]))
        out = []
        for name, terms in relaxation_pairs(aug.r, self.relaxation):
            mats = []
            for i, j, c in terms:
                rows = upsilon_blocks(aug, i, j, X, Fs[j], N[j], delta, None, backend)
                AX = aug.A[i] @ X + aug.Bu[i] @ Fs[j]
                Bw = aug.Bw0[i] + aug.Bu[i] @ N[j] @ aug.Er
                rows.append([rt * AX, rt * Bw, np.zeros((aug.n_a, aug.n_z)), -X])
                mats.append(c * symmetric(rows, backend))
            out.append(LMI(f"{self.lmi_label}{name}", "<", sum(mats[1:], mats[0])))
        return out + self.positivity(aug, V) + self.gain_bound_lmis(V, backend)
