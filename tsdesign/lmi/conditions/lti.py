"""The bounded-real lemma of one LTI model (Boyd et al. 1994, §7.5.1; exact
for state feedback)."""

from __future__ import annotations

from typing import final

from ...errors import InvalidInput
from ._dual import DualCondition
from .base import CITATIONS

__all__ = ["LTI"]


@final
class LTI(DualCondition):
    direct_assembly = True
    supports_h2 = True
    name = "lti"
    certifies = "H-infinity bound of the single LTI model (bounded-real lemma, exact for state feedback)"

    def __init__(self, *, relaxation: str = "tanaka-wang", phi=None):
        super().__init__(relaxation="tanaka-wang", phi=None)  # one rule: no relaxation, no phi

    def check(self, aug) -> None:
        if aug.r != 1:
            raise InvalidInput(f"condition 'lti' needs a one-vertex model (r = 1), got r = {aug.r}; "
                             "use TSModel.from_lti on a vertex or a trim linearisation")

    @property
    def relaxation_used(self):
        return None

    def citations(self):
        return [CITATIONS["BRL"]]
