"""Named layouts of state and input vectors, defined once per model."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

__all__ = ["Layout"]


@dataclass(frozen=True)
class Layout:
    """An ordered tuple of names with index look-up.

    >>> Layout(("V", "alpha")).index("alpha")
    1
    """

    names: tuple[str, ...]

    def __post_init__(self) -> None:
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"layout names must be unique, got {self.names}")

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
            raise ValueError(f"expected {len(self.names)} values for {self.names}, got {len(values)}")
        return {n: float(v) for n, v in zip(self.names, values, strict=True)}
