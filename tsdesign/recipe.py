"""Design recipes (``synthesis/*.toml``): validated on load.

A recipe names the plant, the polytope method, the reference model, the LMI
options and the manoeuvres of one design.  Every problem — an unknown key, a
missing field, a wrong shape, a range with low >= high — is a
:class:`~tsdesign.errors.ModelDefinitionError` naming the key.

Quantities carry their unit in the key (``V_m_s``, ``alpha_deg``, ``h_m``);
the loader converts to SI once.  A state or input name is the key without its
unit suffix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ._paths import resolve_data_file
from .aircraft._reader import TableReader, load_toml
from .errors import ModelDefinitionError

__all__ = ["Recipe", "PlantSpec", "PolytopeSpec", "load_recipe", "split_unit"]

# longest first: "_rad_s" before "_s"-free "_rad"
_UNITS: tuple[tuple[str, float], ...] = (
    ("_deg_s", math.pi / 180.0), ("_rad_s", 1.0), ("_m_s", 1.0), ("_ft_s", 0.3048),
    ("_deg", math.pi / 180.0), ("_rad", 1.0), ("_ft", 0.3048), ("_m", 1.0), ("_percent", 1.0), ("_1", 1.0),
)


def split_unit(key: str, *, where: str = "") -> tuple[str, float]:
    """``"alpha_deg"`` → ("alpha", π/180): the name and the factor to SI."""
    for suffix, factor in _UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)], factor
    units = ", ".join(s for s, _ in _UNITS)
    raise ModelDefinitionError(f"{where}field {key!r} must end in a unit ({units}), e.g. V_m_s or alpha_deg")


@dataclass(frozen=True)
class PlantSpec:
    """The plant: an aircraft file, model options and overrides."""

    aircraft: str
    options: dict[str, Any]
    overrides: dict[str, Any]
    channel: str | None = None  # "longitudinal" for the A310's 5-state channel


@dataclass(frozen=True)
class PolytopeSpec:
    """How to build the TS polytope (SI units throughout)."""

    method: str  # "tp" or "sector"
    params: tuple[str, ...] = ()
    domain: tuple[tuple[float, float], ...] = ()
    grid: tuple[int, ...] = ()
    keep: tuple[int, ...] | None = None
    tol: float | None = None
    hull: str = "rno-ino"
    trim_family: tuple[int, int] = (11, 11)
    jacobian_side: str = "central"
    scale: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    seed: int = 0
    trim: dict[str, float] = field(default_factory=dict)
    deviation_box: tuple[tuple[float, float], ...] = ()


@dataclass
class Recipe:
    """A validated design recipe; sections beyond the polytope are kept as
    readers for the later stages (``reference``, ``lmi``, ``simulation``, ...)."""

    name: str
    path: Path
    plant: PlantSpec
    polytope: PolytopeSpec
    sections: dict[str, TableReader]
    root: TableReader

    def section(self, name: str) -> TableReader | None:
        return self.sections.get(name)


KNOWN_SECTIONS = ("recipe", "plant", "polytope", "reference", "lmi", "controller", "simulation", "manoeuvres",
                  "baselines", "report")


def _plant(t: TableReader) -> PlantSpec:
    aircraft = t.string("aircraft")
    options = dict(t.table("options")._doc) if t.has("options") else {}
    if t.has("options"):
        for k in options:
            t.table("options")._used.add(k)
    overrides = {}
    if t.has("overrides"):
        ov = t.table("overrides")
        for k in ov.keys():
            overrides[k] = ov._doc[k]
            ov._used.add(k)
    channel = t.string("channel") if t.has("channel") else None
    if channel not in (None, "longitudinal"):
        raise ModelDefinitionError(f"{t.source}: field 'plant.channel' must be 'longitudinal', got {channel!r}")
    return PlantSpec(aircraft, options, overrides, channel)


def _box(t: TableReader, key: str) -> tuple[tuple[str, ...], tuple[tuple[float, float], ...]]:
    box = t.table(key)
    names, bounds = [], []
    for k in box.keys():
        name, factor = split_unit(k, where=f"{t.source}: {key}: ")
        lo, hi = box.interval(k)
        names.append(name)
        bounds.append((lo * factor, hi * factor))
    if not names:
        raise ModelDefinitionError(f"{t.source}: table 'polytope.{key}' is empty")
    return tuple(names), tuple(bounds)


def _polytope(t: TableReader) -> PolytopeSpec:
    method = t.string("method")
    if method not in ("tp", "sector"):
        raise ModelDefinitionError(f"{t.source}: field 'polytope.method' must be 'tp' or 'sector', got {method!r}")
    if method == "sector":
        names, box = _box(t, "deviation_box")
        trim = {}
        if t.has("trim"):
            tt = t.table("trim")
            for k in tt.keys():
                trim[k] = tt.number(k)
        return PolytopeSpec(method="sector", params=names, deviation_box=box, trim=trim,
                            seed=int(t.number("seed", default=0)))
    names, domain = _box(t, "domain")
    P = len(names)

    def ints(key: str, default=None, low: int = 1) -> tuple[int, ...] | None:
        if not t.has(key):
            return default
        v = t._doc[key]
        t._used.add(key)
        vals = [v] * P if isinstance(v, int) and not isinstance(v, bool) else v
        if not (isinstance(vals, list) and len(vals) == P and all(isinstance(x, int) and x >= low for x in vals)):
            raise ModelDefinitionError(
                f"{t.source}: field 'polytope.{key}' must be an integer >= {low} or {P} of them "
                f"(one per {names}), got {v!r}")
        return tuple(vals)

    grid = ints("grid", low=2)
    if grid is None:
        raise ModelDefinitionError(f"{t.source}: field 'polytope.grid' is missing (points per parameter)")
    keep = ints("keep")
    tol = t.optional_number("tol", low=0.0)
    hull = t.string("hull") if t.has("hull") else "rno-ino"
    from .polytope import HULLS

    if hull not in HULLS:
        raise ModelDefinitionError(f"{t.source}: field 'polytope.hull' must be one of {HULLS}, got {hull!r}")
    fam = (11, 11)
    if t.has("trim_family"):
        tf = t.table("trim_family")
        fam = (int(tf.number("airspeeds", low=1)), int(tf.number("altitudes", low=1)))
    side = t.string("jacobian_side") if t.has("jacobian_side") else "central"
    if side not in ("central", "right", "left"):
        raise ModelDefinitionError(f"{t.source}: field 'polytope.jacobian_side' must be central, right or left")
    scale = None
    if t.has("scale"):
        st = t.table("scale")
        scale = (tuple(float(v) for v in st.array("states")), tuple(float(v) for v in st.array("inputs")))
    return PolytopeSpec(method="tp", params=names, domain=domain, grid=grid, keep=keep, tol=tol, hull=hull,
                        trim_family=fam, jacobian_side=side, scale=scale, seed=int(t.number("seed", default=0)))


def load_recipe(name_or_path: str | Path) -> Recipe:
    """Load and validate ``synthesis/<name>.toml`` or a path."""
    path = resolve_data_file(name_or_path, "synthesis")
    root = TableReader(load_toml(path), path.name)
    unknown = [k for k in root.keys() if k not in KNOWN_SECTIONS]
    if unknown:
        raise ModelDefinitionError(f"{path.name}: unknown section(s) {unknown}; allowed: {list(KNOWN_SECTIONS)}")
    head = root.table("recipe")
    name = head.string("name")
    if head.has("description"):
        head.string("description")
    if head.has("source"):
        head.string("source")
    plant = _plant(root.table("plant"))
    poly = _polytope(root.table("polytope"))
    for key in ("recipe", "plant", "polytope"):
        root.table(key).finish()  # typos in the parsed sections are errors now
    sections = {k: root.table(k) for k in root.keys() if k not in ("recipe", "plant", "polytope")}
    return Recipe(name=name, path=path, plant=plant, polytope=poly, sections=sections, root=root)
