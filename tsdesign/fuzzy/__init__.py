"""Membership types I-VII and the exact fuzzy aircraft model of [B24]."""

from .aircraft_model import FuzzyAircraftModel, FuzzyTerms, fuzzy_model
from .memberships import SectorMembership, TypeI, TypeII, TypeIII, TypeIV, TypeV, TypeVI, TypeVII
from .rules import FuzzyQuantity, Premise

__all__ = [
    "FuzzyAircraftModel",
    "FuzzyTerms",
    "FuzzyQuantity",
    "Premise",
    "SectorMembership",
    "TypeI",
    "TypeII",
    "TypeIII",
    "TypeIV",
    "TypeV",
    "TypeVI",
    "TypeVII",
    "fuzzy_model",
]
