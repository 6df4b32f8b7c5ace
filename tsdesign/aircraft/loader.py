"""``load_aircraft``: an aircraft definition file becomes an :class:`Aircraft`.

The file's ``aircraft.plant`` names the equations (``"a310"``); the plant's
parser validates the rest.  Names resolve to ``models/<name>.toml`` (checkout
or installed); a path is used as is.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._paths import resolve_data_file
from ..errors import ModelDefinitionError
from .base import NonlinearModel
from .reader import TableReader, apply_overrides, load_toml

__all__ = ["Aircraft", "load_aircraft", "register_plant"]


@dataclass(frozen=True)
class _Plant:
    parse: Callable[[TableReader, Path], Any]
    build: Callable[..., NonlinearModel]


_PLANTS: dict[str, _Plant] = {}


def register_plant(
    name: str, parse: Callable[[TableReader, Path], Any], build: Callable[..., NonlinearModel]
) -> None:
    """Make a plant's equations available to aircraft files (``aircraft.plant = name``).

    ``parse(reader, path)`` validates the file (``path`` locates side files
    such as tables) and returns the SI parameters; ``build(params, **options)``
    returns the :class:`NonlinearModel`.
    """
    _PLANTS[name] = _Plant(parse, build)


@dataclass(frozen=True)
class Aircraft:
    """A validated aircraft definition.

    Attributes
    ----------
    name : str
        Human-readable name from the file.
    plant : str
        The equations it uses.
    source : Path
        The file it came from.
    params : object
        The plant's SI parameter set (e.g. :class:`A310Parameters`).
    """

    name: str
    plant: str
    source: Path
    params: Any
    overrides: Mapping[str, Any]

    def model(self, **options: Any) -> NonlinearModel:
        """The nonlinear model; options depend on the plant (A310: ``attitude``,
        ``aero_axes``; F-16: ``engine``, ``equations``).  An option the plant
        does not have is refused naming the ones it has."""
        import inspect

        build = _PLANTS[self.plant].build
        sig = inspect.signature(build)
        known = [n for n, p in list(sig.parameters.items())[1:] if p.kind is not p.VAR_KEYWORD]
        unknown = sorted(set(options) - set(known))
        if unknown and not any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values()):
            raise ModelDefinitionError(f"{self.name}: unknown model option(s) {unknown}; the {self.plant} plant has "
                                       f"{known}")
        return build(self.params, **options)

    def __repr__(self) -> str:
        return f"Aircraft({self.name!r}, plant={self.plant!r}, source={str(self.source)!r})"


def load_aircraft(name_or_path: str | Path, *, overrides: Mapping[str, Any] | None = None) -> Aircraft:
    """Load and validate an aircraft definition.

    Parameters
    ----------
    name_or_path : str or Path
        ``"a310"`` or ``"f16"`` (resolves to ``models/<name>.toml``) or a path to a TOML file.
    overrides : mapping, optional
        Dotted TOML keys to replace before validation, e.g.
        ``{"mass.mass_kg": 140000.0, "atmosphere.density_kg_m3": 1.2}``.

    Raises
    ------
    ModelDefinitionError
        Missing field, wrong type, non-physical value or unknown key; the
        message names the field, the expectation and the value.
    """
    path = resolve_data_file(name_or_path, "models")
    doc = apply_overrides(load_toml(path), overrides)
    source = path.name if not overrides else f"{path.name} (with overrides)"
    root = TableReader(doc, source)
    head = root.table("aircraft")
    name = head.string("name")
    plant = head.string("plant")
    if plant not in _PLANTS:
        raise ModelDefinitionError(
            f"{source}: field 'aircraft.plant' must be one of {sorted(_PLANTS)}, got {plant!r}"
        )
    params = _PLANTS[plant].parse(root, path)
    root.finish()
    return Aircraft(name=name, plant=plant, source=path, params=params, overrides=dict(overrides or {}))
