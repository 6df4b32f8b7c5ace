"""Named layouts of state and input vectors, defined once per model, with
the SI unit of every entry (used by plots and reports: :func:`display_unit`)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from math import pi

from .errors import InvalidInput

__all__ = ["Layout", "display_unit"]

_DISPLAY = {"rad": ("deg", 180.0 / pi), "rad/s": ("deg/s", 180.0 / pi)}


def display_unit(si_unit: str) -> tuple[str, float]:
    """(unit shown, factor from SI): angles in degrees, the rest as they are.

    >>> display_unit("rad")[0], display_unit("m/s")
    ('deg', ('m/s', 1.0))
    """
    return _DISPLAY.get(si_unit, (si_unit, 1.0))


@dataclass(frozen=True)
class Layout:
    """An ordered tuple of names with index look-up.

    >>> Layout(("V", "alpha")).index("alpha")
    1
    """

    names: tuple[str, ...]
    units: tuple[str, ...] | None = None  # SI unit of each entry ("-" dimensionless); None: unknown

    def __post_init__(self) -> None:
        if len(set(self.names)) != len(self.names):
            raise InvalidInput(f"layout names must be unique, got {self.names}")
        if self.units is not None and len(self.units) != len(self.names):
            raise InvalidInput(f"layout units {self.units} do not match the names {self.names}")

    def unit(self, name: str) -> str:
        """The SI unit of ``name`` ("" when the layout has none)."""
        return "" if self.units is None else self.units[self.index(name)]

    def __len__(self) -> int:
        return len(self.names)

    def __iter__(self):
        return iter(self.names)

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"{name!r} is not in the layout {self.names}") from None

    def indices(self, names: Iterable[str]) -> list[int]:
        return [self.index(n) for n in names]

    def as_dict(self, values: Sequence[float]) -> dict[str, float]:
        if len(values) != len(self.names):
            raise InvalidInput(f"expected {len(self.names)} values for {self.names}, got {len(values)}")
        return {n: float(v) for n, v in zip(self.names, values, strict=True)}
