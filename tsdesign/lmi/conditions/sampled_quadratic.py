"""Quadratic PDC on the sampled TS model: one X for all rules, the discrete bounded-real lemma
(:mod:`._sampled`; Tanaka & Wang 2001 for the relaxation, Boyd et al. 1994 for the lemma)."""

from __future__ import annotations

from typing import final

from ._sampled import SampledDual
from .base import CITATIONS

__all__ = ["SampledQuadratic"]


@final
class SampledQuadratic(SampledDual):
    name = "quadratic"
    certifies = ("the l2 gain bound of the sampled TS model (each vertex's exact ZOH discretisation at the "
                 "law's sample time) for arbitrarily time-varying weights (quadratic PDC, discrete time)")

    def citations(self):
        return [CITATIONS["Tuan" if self.relaxation == "tuan" else "TW"], CITATIONS["BRL"]]
