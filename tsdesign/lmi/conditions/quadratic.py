"""Quadratic PDC: one X for all rules (Tanaka & Wang 2001, Tuan et al. 2001)."""

from __future__ import annotations

from typing import final

from ._dual import DualCondition
from .base import CITATIONS

__all__ = ["Quadratic"]


@final
class Quadratic(DualCondition):
    direct_assembly = True
    supports_h2 = True
    name = "quadratic"
    certifies = "stability and the H-infinity bound for arbitrarily time-varying weights (quadratic PDC)"

    def citations(self):
        return [CITATIONS["Tuan" if self.relaxation == "tuan" else "TW"]]
