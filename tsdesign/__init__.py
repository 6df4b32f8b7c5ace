"""tsdesign: Takagi-Sugeno fuzzy modelling and LMI-based flight-control design."""

from .aircraft import Aircraft, NonlinearModel, Trim, load_aircraft
from .errors import (
    InfeasibleDesign,
    ModelDefinitionError,
    OutOfValidityDomain,
    SimulationError,
    SolverFailed,
    TrimError,
    TsdesignError,
)

__version__ = "0.1.0"

__all__ = [
    "Aircraft",
    "NonlinearModel",
    "Trim",
    "load_aircraft",
    "TsdesignError",
    "ModelDefinitionError",
    "OutOfValidityDomain",
    "TrimError",
    "SimulationError",
    "InfeasibleDesign",
    "SolverFailed",
    "__version__",
]
