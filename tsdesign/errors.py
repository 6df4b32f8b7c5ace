"""The tsdesign error hierarchy.

Every error raised on bad user input or an unusable result is a
:class:`TsdesignError`; each subclass also subclasses the matching built-in, so
``except ValueError`` keeps working for callers that do not know tsdesign
(the pattern of python-control's ``ControlDimension(ValueError)``).
Messages name the field, the expected range and the value received.
"""

from __future__ import annotations

__all__ = [
    "TsdesignError",
    "ModelDefinitionError",
    "OutOfValidityDomain",
    "TrimError",
    "SimulationError",
    "InfeasibleDesign",
    "SolverFailed",
    "SavedFileError",
    "InvalidInput",
    "InvalidType",
]


class TsdesignError(Exception):
    """Base class of every error tsdesign raises on purpose."""


class ModelDefinitionError(TsdesignError, ValueError):
    """An aircraft or recipe file (or an override) is missing a field, has a
    wrong type, or holds a non-physical value."""


class OutOfValidityDomain(TsdesignError, ValueError):
    """A state, input or premise variable left the box in which a model is
    defined (a fuzzy model's bounds, a table envelope, a positive airspeed).

    Attributes
    ----------
    variable : str
        Name of the offending quantity.
    value : float
        The value found (the worst one over a batch).
    bounds : tuple of float
        The allowed closed interval.
    """

    def __init__(self, variable: str, value: float, bounds: tuple[float, float], context: str = ""):
        self.variable = variable
        self.value = float(value)
        self.bounds = (float(bounds[0]), float(bounds[1]))
        where = f" ({context})" if context else ""
        super().__init__(
            f"{variable} = {self.value:.6g} is outside its validity domain "
            f"[{self.bounds[0]:.6g}, {self.bounds[1]:.6g}]{where}"
        )

    def __reduce__(self):  # keep the error picklable (parallel sweeps)
        return (type(self), (self.variable, self.value, self.bounds))


class TrimError(TsdesignError, RuntimeError):
    """The trim search did not reach an equilibrium within tolerance."""


class SimulationError(TsdesignError, RuntimeError):
    """A simulation could not proceed (non-finite state, bad input table)."""


class InfeasibleDesign(TsdesignError, RuntimeError):
    """An LMI problem is infeasible or its certificate failed verification."""


class SolverFailed(TsdesignError, RuntimeError):
    """The numerical solver failed (error, inaccurate, iteration limit)."""


class SavedFileError(TsdesignError, ValueError):
    """A saved controller, TS model or schedule file is missing, damaged,
    truncated or not what tsdesign wrote (the message names the file)."""


class InvalidInput(TsdesignError, ValueError):
    """An argument of a tsdesign function is outside what it accepts (the
    message names it, the value and what is allowed)."""


class InvalidType(TsdesignError, TypeError):
    """An argument of a tsdesign function has the wrong kind."""
