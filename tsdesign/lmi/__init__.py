"""LMI synthesis: model-reference H∞ by Theorem 1 of [C] (corrected, sound
variants), non-PDC, quadratic PDC and LTI baselines; frozen-weight analysis.

The conditions are objects (:mod:`tsdesign.lmi.conditions`); ``synthesize``
takes their registered names or instances."""

from .analysis import frozen_hinf
from .conditions import CERTIFIES, CONDITIONS, REGISTRY, Condition, make_condition
from .design_record import Design, DesignStatus
from .gain_bounds import GainBound
from .gain_scheduling import GainSchedule, VertexBlend, gain_schedule, vertex_blend
from .h2 import H2Bound, frozen_h2, h2_norm
from .input_bounds import InputBounds
from .mu_search import MU_GRID
from .reference import DEFAULT_EFFORT_WEIGHT, AugmentedTS, ReferenceModel, model_reference
from .regions import PoleRegion
from .sdp import SOLVER_NAME
from .sdp_cvxpy import TsdesignIPM
from .synthesis import synthesize

__all__ = [
    "AugmentedTS", "CERTIFIES", "CONDITIONS", "Condition", "DEFAULT_EFFORT_WEIGHT", "Design", "DesignStatus",
    "MU_GRID", "GainBound", "H2Bound", "GainSchedule", "InputBounds", "PoleRegion", "REGISTRY", "ReferenceModel",
    "SOLVER_NAME", "TsdesignIPM", "VertexBlend",
    "frozen_h2", "frozen_hinf", "gain_schedule", "h2_norm", "make_condition", "model_reference", "synthesize",
    "vertex_blend",
]
