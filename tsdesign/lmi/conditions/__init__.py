"""LMI design conditions as objects, and the registry of their names.

=================  ==================================================  ==============
name               class                                               file
=================  ==================================================  ==============
``"T1-Q"``         :class:`T1Q` (one Lyapunov matrix)                  t1_q.py
``"T1-phi"``       :class:`T1Phi` (fuzzy Lyapunov, |β̇_k| ≤ φ_k)        t1_phi.py
``"T1-LI"``        :class:`T1LI` (line-integral structure)             t1_li.py
``"T1-printed"``   :class:`T1Printed` (frozen weights only)            t1_printed.py
``"nonPDC-phi"``   :class:`NonPDCPhi` (non-PDC law, dual)               nonpdc_phi.py
``"quadratic"``    :class:`Quadratic` (quadratic PDC)                  quadratic.py
``"lti"``          :class:`LTI` (bounded-real lemma, r = 1)            lti.py
=================  ==================================================  ==============

``synthesize(..., sample_time_s=T)`` replaces ``quadratic`` and ``lti`` by their sampled
(discrete-time) forms :class:`SampledQuadratic` and :class:`SampledLTI` (sampled_quadratic.py,
sampled_lti.py), which are not registered names of their own.

A new condition is a new file with a :class:`Condition` subclass and one line
in :data:`REGISTRY` (or an instance passed to ``synthesize`` directly).
"""

from __future__ import annotations

from collections.abc import Sequence

from ...errors import InvalidInput
from .base import CITATIONS, LMI, Condition, Gains, relaxation_pairs
from .blocks import symmetric, theta_blocks, upsilon_blocks
from .lti import LTI
from .nonpdc_phi import NonPDCPhi
from .quadratic import Quadratic
from .sampled_lti import SampledLTI
from .sampled_quadratic import SampledQuadratic
from .t1_li import T1LI, line_integral_ties
from .t1_phi import T1Phi
from .t1_printed import T1Printed
from .t1_q import T1Q

__all__ = ["CERTIFIES", "CITATIONS", "CONDITIONS", "LMI", "REGISTRY", "Condition", "Gains", "LTI", "NonPDCPhi",
           "Quadratic", "SampledLTI", "SampledQuadratic", "T1LI", "T1Phi", "T1Printed", "T1Q", "line_integral_ties",
           "make_condition",
           "relaxation_pairs", "sampled_condition", "symmetric", "theta_blocks", "upsilon_blocks"]

REGISTRY: dict[str, type[Condition]] = {
    "T1-Q": T1Q,
    "T1-phi": T1Phi,
    "T1-LI": T1LI,
    "T1-printed": T1Printed,
    "nonPDC-phi": NonPDCPhi,
    "quadratic": Quadratic,
    "lti": LTI,
}

CONDITIONS = tuple(REGISTRY)
CERTIFIES = {name: cls.certifies for name, cls in REGISTRY.items()}


def make_condition(condition: str | Condition, *, phi: float | Sequence[float] | None = None,
                   relaxation: str = "tanaka-wang") -> Condition:
    """A condition object from its registered name (with ``phi`` and
    ``relaxation``), or ``condition`` itself when it already is one."""
    if isinstance(condition, Condition):
        return condition
    try:
        cls = REGISTRY[condition]
    except (KeyError, TypeError):
        raise InvalidInput(f"condition must be one of {tuple(REGISTRY)} or a Condition object, "
                         f"got {condition!r}") from None
    return cls(relaxation=relaxation, phi=phi if cls.needs_phi else None)


SAMPLED: dict[type[Condition], type[Condition]] = {Quadratic: SampledQuadratic, LTI: SampledLTI}


def sampled_condition(condition: Condition) -> Condition:
    """The sampled (discrete-time) form of ``condition`` (quadratic, lti), or InvalidInput naming the choices."""
    if isinstance(condition, tuple(SAMPLED.values())):
        return condition
    cls = SAMPLED.get(type(condition))
    if cls is None:
        raise InvalidInput(f"sample_time_s (a sampled design) is available with the conditions 'quadratic' and "
                           f"'lti', not {condition.name!r}")
    return cls(relaxation=condition.relaxation)
