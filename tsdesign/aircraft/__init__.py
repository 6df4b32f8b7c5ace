"""Nonlinear aircraft plants: equations only; parameters come from ``models/``."""

from .a310 import A310Model
from .a310_data import A310Parameters, parse_a310
from .base import NonlinearModel, Trim
from .loader import Aircraft, load_aircraft, register_plant


def _build_a310(params: A310Parameters, *, attitude: str = "quaternion", aero_axes: str = "stability") -> A310Model:
    return A310Model(params, attitude=attitude, aero_axes=aero_axes)


register_plant("a310", parse_a310, _build_a310)

__all__ = ["Aircraft", "A310Model", "A310Parameters", "NonlinearModel", "Trim", "load_aircraft"]
