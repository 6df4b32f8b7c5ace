"""Nonlinear aircraft plants: equations only; parameters come from ``models/``."""

from .a310 import A310Model
from .a310_data import A310Parameters, parse_a310
from .base import NonlinearModel, Trim
from .f16 import F16Model
from .f16_data import F16Parameters, parse_f16
from .loader import Aircraft, load_aircraft, register_plant
from .trim import TrimFamily, TrimmablePlant


def _build_a310(params: A310Parameters, *, attitude: str = "quaternion", aero_axes: str = "stability") -> A310Model:
    return A310Model(params, attitude=attitude, aero_axes=aero_axes)


def _build_f16(params: F16Parameters, *, engine: str = "static", equations: str = "wind") -> F16Model:
    return F16Model(params, engine=engine, equations=equations)


register_plant("a310", parse_a310, _build_a310)
register_plant("f16", parse_f16, _build_f16)

__all__ = [
    "Aircraft", "A310Model", "A310Parameters", "F16Model", "F16Parameters", "NonlinearModel", "Trim",
    "TrimFamily", "TrimmablePlant", "load_aircraft",
]
