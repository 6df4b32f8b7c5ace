"""The discrete bounded-real lemma of one sampled LTI model (exact for state feedback)."""

from __future__ import annotations

from typing import final

from ...errors import InvalidInput
from ._sampled import SampledDual
from .base import CITATIONS

__all__ = ["SampledLTI"]


@final
class SampledLTI(SampledDual):
    name = "lti"
    certifies = "the l2 gain bound of the single LTI model sampled exactly (ZOH) at the law's sample time"

    def __init__(self, *, relaxation: str = "tanaka-wang", phi=None):
        super().__init__(relaxation="tanaka-wang", phi=None)

    def check(self, aug) -> None:
        super().check(aug)
        if aug.r != 1:
            raise InvalidInput(f"condition 'lti' needs a one-vertex model (r = 1), got r = {aug.r}")

    @property
    def relaxation_used(self):
        return None

    def citations(self):
        return [CITATIONS["BRL"]]
