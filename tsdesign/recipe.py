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
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ._paths import resolve_data_file
from .aircraft.reader import TableReader, load_toml
from .errors import ModelDefinitionError

__all__ = ["Recipe", "PlantSpec", "PolytopeSpec", "load_recipe", "split_unit", "ReferenceSpec", "LMISpec",
           "ControllerSpec", "SimulationSpec", "ManoeuvreSpec", "BaselineSpec", "VariantSpec", "OFFSET_MODES",
           "InputBoundsSpec", "input_bounds_spec"]

# longest first: "_rad_s" before "_s"-free "_rad"
_UNITS: tuple[tuple[str, float], ...] = (
    ("_deg_s", math.pi / 180.0), ("_rad_s", 1.0), ("_m_s", 1.0), ("_ft_s", 0.3048),
    ("_deg", math.pi / 180.0), ("_rad", 1.0), ("_ft", 0.3048), ("_m", 1.0), ("_percent", 1.0), ("_1", 1.0),
)


# the SI unit each suffix converts to (checked against the model's layouts in design.py)
SUFFIX_SI_UNIT = {"_deg_s": "rad/s", "_rad_s": "rad/s", "_m_s": "m/s", "_ft_s": "m/s", "_deg": "rad", "_rad": "rad",
                  "_ft": "m", "_m": "m", "_percent": "%", "_1": "-"}


def split_unit(key: str, *, where: str = "") -> tuple[str, float]:
    """``"alpha_deg"`` → ("alpha", π/180): the name and the factor to SI."""
    for suffix, factor in _UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)], factor
    units = ", ".join(s for s, _ in _UNITS)
    raise ModelDefinitionError(f"{where}field {key!r} must end in a unit ({units}), e.g. V_m_s or alpha_deg")


@dataclass(frozen=True)
class PlantSpec:
    """The plant: an aircraft file, model options, overrides and the channel designed on
    (a view the aircraft's plant registers: the A310's "longitudinal" 5-state channel, its
    6-DOF "runway" model in the runway frame; None: the model itself)."""

    aircraft: str
    options: dict[str, Any]
    overrides: dict[str, Any]
    channel: str | None = None
    source: str = ""  # the recipe file, for messages

    def build(self):
        """The recipe's nonlinear plant: the aircraft's model with the options, seen through the channel."""
        from .aircraft import load_aircraft

        aircraft = load_aircraft(self.aircraft, overrides=self.overrides or None)
        channel = aircraft.channel(self.channel)
        try:
            model = aircraft.model(**self.options)
        except (TypeError, ModelDefinitionError) as exc:
            raise ModelDefinitionError(f"{self.source}: field 'plant.options': {exc}") from None
        return model if channel is None else channel.design(model)

    def landing_channel(self):
        """The plant's channel, which must have a flight model a landing flies (``Channel.flight``)."""
        from .aircraft import load_aircraft

        aircraft = load_aircraft(self.aircraft, overrides=self.overrides or None)
        channel = aircraft.channel(self.channel)
        if channel is None or channel.for_run is None:
            raise ModelDefinitionError(f"{self.source}: field 'plant': tsdesign landing flies a plant channel with a "
                                       f"flight model (the A310's 'longitudinal' or 'runway'); aircraft "
                                       f"{self.aircraft!r} channel {self.channel!r} has none")
        return channel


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
    trim_flight_path_rad: float = 0.0  # the trim family's flight-path angle (0: level trims)
    jacobian_side: str = "central"
    scale: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    seed: int = 0
    trim: dict[str, float] = field(default_factory=dict)
    deviation_box: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Recipe:
    """A validated design recipe: every section parsed once, at load, into its typed spec
    (None for an optional section the recipe does not have; :meth:`require` names a
    missing one the caller needs)."""

    name: str
    path: Path
    plant: PlantSpec
    polytope: PolytopeSpec
    reference: ReferenceSpec | None = None
    lmi: LMISpec | None = None
    controller: ControllerSpec = field(default_factory=lambda: ControllerSpec("fixed", None, "back-calculation"))
    simulation: SimulationSpec | None = None
    baselines: BaselineSpec = field(default_factory=lambda: BaselineSpec(None, None, False, (), ()))
    landing: Any = None  # tsdesign.landing.LandingSettings
    landing_baseline: Any = None  # tsdesign.landing.baseline.BaselineSettings
    title: str = ""

    def require(self, section: str) -> Any:
        """The spec of ``section`` ("reference", "lmi", "simulation", "landing"), which the caller needs."""
        spec = getattr(self, section)
        if spec is None:
            raise ModelDefinitionError(f"{self.path.name}: section [{section}] is missing (needed to design and fly)")
        return spec


KNOWN_SECTIONS = ("recipe", "plant", "polytope", "reference", "lmi", "controller", "simulation", "manoeuvres",
                  "baselines", "report", "landing")


def _plant(t: TableReader) -> PlantSpec:
    from .aircraft import load_aircraft

    aircraft = t.string("aircraft")
    options = t.mapping("options") if t.has("options") else {}
    overrides = t.mapping("overrides") if t.has("overrides") else {}
    channel = t.string("channel") if t.has("channel") else None
    if channel is not None:
        try:
            load_aircraft(aircraft, overrides=overrides or None).channel(channel)
        except ModelDefinitionError as exc:
            raise ModelDefinitionError(f"{t.source}: field 'plant.channel': {exc}") from None
    return PlantSpec(aircraft, options, overrides, channel, t.source)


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
        v = t.raw(key)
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
    fam_gamma = 0.0
    if t.has("trim_family"):
        tf = t.table("trim_family")
        fam = (int(tf.number("airspeeds", low=1)), int(tf.number("altitudes", low=1)))
        fam_gamma = math.radians(tf.number("flight_path_deg", low=-10.0, high=10.0, default=0.0))
    side = t.string("jacobian_side") if t.has("jacobian_side") else "central"
    if side not in ("central", "right", "left"):
        raise ModelDefinitionError(f"{t.source}: field 'polytope.jacobian_side' must be central, right or left")
    scale = None
    if t.has("scale"):
        st = t.table("scale")
        scale = (tuple(float(v) for v in st.array("states")), tuple(float(v) for v in st.array("inputs")))
    return PolytopeSpec(method="tp", params=names, domain=domain, grid=grid, keep=keep, tol=tol, hull=hull,
                        trim_family=fam, jacobian_side=side, scale=scale, seed=int(t.number("seed", default=0)),
                        trim_flight_path_rad=fam_gamma)


def load_recipe(name_or_path: str | Path) -> Recipe:
    """Load and validate ``synthesis/<name>.toml`` or a path: every section the recipe has is
    parsed into its typed spec here, so that a typo or a bad value in any of them is an error
    at load time, before any expensive step; then unknown keys anywhere are rejected.  (The
    commands still require the sections they use: :meth:`Recipe.require`.)"""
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
    baseline_only = (root.has("landing") and root.table("landing").has("law")
                     and root.table("landing").raw("law") == "calc-baseline")
    if not root.has("polytope") and not baseline_only:
        raise ModelDefinitionError(f"{path.name}: section [polytope] is missing (a recipe without one flies "
                                   "the benchmark's baseline: [landing] law = \"calc-baseline\")")
    poly = _polytope(root.table("polytope")) if root.has("polytope") else None
    for key in ("recipe", "plant", "polytope"):
        if root.has(key):
            root.table(key).finish()  # typos in the parsed sections are errors now

    def section(key: str) -> TableReader | None:
        return root.table(key) if root.has(key) else None

    reference = None
    if section("reference") is not None:
        reference = _reference(root.table("reference"))
        states = plant.build().state_names  # cheap: the plant's tables, no trim
        missing = [o for o in reference.outputs if o not in states]
        if missing:
            raise ModelDefinitionError(f"{path.name}: field 'reference.outputs': {missing} are not states of "
                                       f"the plant; its states are {list(states)}")
    if root.has("manoeuvres") and section("simulation") is None:
        raise ModelDefinitionError(f"{path.name}: '[[manoeuvres]]' needs a [simulation] section (its output "
                                   "interval dt_s and initial trim: [simulation.initial] V_m_s, h_m)")
    landing = _landing(section("landing")) if section("landing") is not None else None
    lmi = _lmi(section("lmi")) if section("lmi") is not None else None
    controller = _controller(section("controller"))
    if landing is not None:  # the landing runtime flies a continuous law (on its states or an observer's estimate)
        flown = [k for k, v in (("controller.sample_time_s", controller.sample_time_s),
                                ("lmi.sample_time_s", lmi.sample_time_s if lmi is not None else None)) if v is not None]
        if flown:
            raise ModelDefinitionError(f"{path.name}: field '{flown[0]}': the landing runtime flies continuous laws "
                                       "on true, ILS-sensed or estimated states; a sampled law is flown by "
                                       "tsdesign design/simulate only")
        if controller.observer is not None and landing.law == "calc-baseline":
            raise ModelDefinitionError(f"{path.name}: field 'controller.observer': the benchmark's baseline "
                                       "(landing.law = 'calc-baseline') reads its measured signals; an observer "
                                       "feeds a TS/LMI law")
    obs = controller.observer
    if lmi is not None and lmi.coverage and obs is not None and not (obs.law_reads == "measured" and obs.model_only):
        raise ModelDefinitionError(f"{path.name}: field 'controller.observer' with 'lmi.coverage': the observer is "
                                   "designed on the nominal TS model, so its estimate serves the covered corners "
                                   "only when the law reads its measured states as measured (law_reads = "
                                   "'measured') and estimates the others by their model alone (model_only, e.g. "
                                   "the actuators' positions); give that, or one of the two tables")
    if lmi is not None and lmi.sample_time_s is not None and controller.observer is not None:
        raise ModelDefinitionError(f"{path.name}: field 'controller.observer' with 'lmi.sample_time_s': the "
                                   "observer-based sampled law's verdict is not written; give one of them")
    if lmi is not None and lmi.sample_time_s is not None:  # the sampled design flies at its own period
        if controller.sample_time_s is None:
            controller = replace(controller, sample_time_s=lmi.sample_time_s)
        elif controller.sample_time_s != lmi.sample_time_s:
            raise ModelDefinitionError(f"{path.name}: field 'controller.sample_time_s' = {controller.sample_time_s} "
                                       f"differs from 'lmi.sample_time_s' = {lmi.sample_time_s}: the sampled "
                                       "design is certified at its own period; give one of them")
    recipe = Recipe(
        name=name, path=path, plant=plant, polytope=poly, reference=reference,
        lmi=lmi,
        controller=controller,
        simulation=(_simulation(root, section("simulation"), () if reference is None else reference.outputs)
                    if section("simulation") is not None else None),
        baselines=_baselines(section("baselines")),
        landing=landing,
        landing_baseline=(_landing_baseline(root.table("landing"))
                          if landing is not None and root.table("landing").has("baseline") else None),
        title=_title(section("report"), name))
    root.finish()
    return recipe


# the largest values of [landing]'s settings an approach to the CALC runway can use (checked at load, before
# the design): a start at most 1500 m up (about 28 km out on a 3° glide), an aiming point on the touchdown zone
# the requirement names (0-915 m past the threshold), a commanded sink below its 12 ft/s limit, ...
LANDING_LIMITS = {"start_gear_height_m": 1500.0, "aim_point_m": 915.0, "flare_height_m": 100.0,
                  "touchdown_sink_m_s": 3.6576, "dt_s": 1.0, "extra_time_s": 600.0, "check_rtol": 1.0,
                  "fade_s": 600.0, "ils_filter_s": 60.0, "flare_time_s": 60.0}


def _landing(t: TableReader):
    """``[landing]``: the approach of ``tsdesign landing`` (:class:`tsdesign.landing.LandingSettings`)."""
    from .landing.air_data import PREMISE_FRAMES
    from .landing.benchmark import DISPERSION_SETS
    from .landing.flight import GLIDE_REFERENCES, ILS_MODELS, LAWS, LEADS, MAX_REFINEMENTS, LandingSettings
    from .landing.protocol import PROTOCOLS, with_protocol
    from .landing.turbulence import TURBULENCE_MODELS
    from .landing.wind_profile import WIND_PROFILES

    d = LandingSettings()
    kw = {k: t.number(k, low=0.0, low_open=True, high=LANDING_LIMITS[k], default=getattr(d, k))
          for k in ("start_gear_height_m", "aim_point_m", "flare_height_m", "touchdown_sink_m_s", "dt_s",
                    "extra_time_s", "check_rtol")}
    if not kw["flare_height_m"] < kw["start_gear_height_m"]:
        raise ModelDefinitionError(f"{t.source}: field 'landing.flare_height_m' ({kw['flare_height_m']:g} m) must be "
                                   f"below 'landing.start_gear_height_m' ({kw['start_gear_height_m']:g} m)")
    refinements = t.number("max_refinements", low=1, high=MAX_REFINEMENTS, default=d.max_refinements)
    if refinements != int(refinements):
        raise ModelDefinitionError(f"{t.source}: field 'landing.max_refinements' must be an integer in "
                                   f"[1, {MAX_REFINEMENTS}], got {refinements:g}")
    kw["max_refinements"] = int(refinements)
    kw["fade_s"] = t.number("fade_s", low=0.0, high=LANDING_LIMITS["fade_s"], default=d.fade_s)
    kw["decrab_height_m"] = t.number("decrab_height_m", low=0.0, high=kw["start_gear_height_m"],
                                     default=d.decrab_height_m)
    kw["ils_filter_s"] = t.number("ils_filter_s", low=0.0, high=LANDING_LIMITS["ils_filter_s"],
                                  default=d.ils_filter_s)
    kw["flare_time_s"] = t.number("flare_time_s", low=0.0, high=LANDING_LIMITS["flare_time_s"],
                                  default=d.flare_time_s)
    for key, allowed in (("turbulence", TURBULENCE_MODELS), ("wind_profile", WIND_PROFILES),
                         ("lead", LEADS), ("premises", PREMISE_FRAMES), ("dispersions", DISPERSION_SETS),
                         ("ils_model", ILS_MODELS), ("protocol", PROTOCOLS), ("law", LAWS),
                         ("glide_reference", GLIDE_REFERENCES)):
        if t.has(key):
            kw[key] = t.string(key)
            if kw[key] not in allowed:
                raise ModelDefinitionError(f"{t.source}: field 'landing.{key}' must be one of {allowed}, "
                                           f"got {kw[key]!r}")
    noise = [t.optional_number(k, low=0.0)
             for k in ("ils_localizer_noise_uA", "ils_glide_slope_noise_uA")]
    if (noise[0] is None) != (noise[1] is None):
        raise ModelDefinitionError(f"{t.source}: fields 'landing.ils_localizer_noise_uA' and "
                                   "'landing.ils_glide_slope_noise_uA' go together (both, or neither to fly "
                                   f"from the true positions), got {noise[0]!r} and {noise[1]!r}")
    if noise[0] is not None:
        kw["ils_noise_ua"] = (noise[0], noise[1])
    if t.has("baseline"):
        _landing_baseline(t)  # (checked here; the Recipe keeps its own parse)
    t.finish()
    protocol = kw.pop("protocol", "tsdesign")
    settings = with_protocol(LandingSettings(**kw), protocol)
    if protocol != "tsdesign":  # the protocol sets these: a recipe may not set them otherwise
        for key in ("turbulence", "wind_profile", "dispersions", "ils_model", "ils_noise_ua"):
            if key in kw and kw[key] != getattr(settings, key):
                raise ModelDefinitionError(f"{t.source}: field 'landing.{key}' ({kw[key]!r}) contradicts "
                                           f"'landing.protocol' = {protocol!r}, which sets it to "
                                           f"{getattr(settings, key)!r}")
    return settings


def _landing_baseline(land: TableReader):
    """``[landing.baseline]``: the classical gain-scheduled baseline flown beside the law
    (:class:`tsdesign.landing.baseline.BaselineSettings`)."""
    from .landing.baseline import BASELINE_KINDS, BaselineSettings

    t = land.table("baseline")
    d = BaselineSettings()
    kind = t.string("kind") if t.has("kind") else d.kind
    if kind not in BASELINE_KINDS:
        raise ModelDefinitionError(f"{t.source}: field 'landing.baseline.kind' must be one of {BASELINE_KINDS}, "
                                   f"got {kind!r}")
    airspeed = t.number("airspeed_m_s", low=0.0, low_open=True, default=d.airspeed_m_s)
    heights = tuple(t.array("heights_m")) if t.has("heights_m") else d.heights_m
    runs = t.raw("runs") if t.has("runs") else None
    t.finish()
    try:
        return BaselineSettings(airspeed, heights, runs, kind)
    except ValueError as exc:
        raise ModelDefinitionError(f"{t.source}: {exc}") from None


def _title(t: TableReader | None, name: str) -> str:
    """``[report] title`` (default: the recipe's name)."""
    title = t.string("title") if t is not None and t.has("title") else name
    if t is not None:
        t.finish()
    return title


# -- the later stages ------------------------------------------------------------------

OFFSET_MODES = ("fixed", "reference-trim", "model")


@dataclass(frozen=True)
class ReferenceSpec:
    outputs: tuple[str, ...]
    A_m: np.ndarray
    B_m: np.ndarray
    C_m: np.ndarray


@dataclass(frozen=True)
class LMISpec:
    condition: str
    mu: float | None  # None: automatic search
    phi: float | None
    effort_weight: float
    solver: str
    margin: float | None
    relaxation: str
    pole_region: Any = None  # tsdesign.lmi.PoleRegion or None
    actuator_lags: bool = False  # design on the TS model with the actuators' first-order lags
    input_bounds: Any = None  # InputBoundsSpec or None
    output_weights: dict[str, float] | None = None  # W_e of z = [W_e e_i; W_u u], by output name
    input_weights: dict[str, float] | None = None  # W_u = effort_weight diag(w), by input name (missing: 1)
    gain_bound: Any = None  # tsdesign.lmi.GainBound or None ([lmi.gain_bound])
    disturbance: dict[str, dict[str, float]] | None = None  # [lmi.disturbance]: w name -> {state: dx/dt per unit}
    h2_bound: float | None = None  # ||T_wz||_2 <= h2_bound (needs [lmi.disturbance])
    sample_time_s: float | None = None  # a sampled (discrete-time) design at this period; the controller flies it
    rate_weights: dict[str, float] | None = None  # w·(actuator rate) added to z, by input name (lags in the model)
    coverage: dict[str, tuple[float, float]] | None = None  # [lmi.coverage]: aircraft key -> (low, high)
    command_weights: dict[str, tuple[float, float]] | None = None  # input -> (gain, corner rad/s): k s/(s + w) in z


COVERAGE_MAX_KEYS = 3  # 2^3 = 8 corners, each sampled like the nominal aircraft (its cost is said first)


# [controller] observer's law_reads: "estimate", the law feeds back the observer's estimate of every TS state
# (the full-order observer-based law); "measured", the measured states as measured and the estimate of the
# others (docs/observer.md, section 3)
LAW_READS = ("estimate", "measured")


@dataclass(frozen=True)
class ObserverSpec:
    """``[controller] observer = { measured = [...], decay_rad_s = 1.0, law_reads = "estimate",
    model_only = [] }``: the PDC laws read an observer's estimate (tsdesign.lmi.observer) of every TS
    state, or with ``law_reads = "measured"`` the measured states as measured and the estimate of the
    others; ``model_only``: unmeasured states the observer estimates by its model alone."""

    measured: tuple[str, ...]
    decay_rad_s: float
    law_reads: str = "estimate"  # LAW_READS: what the law feeds back of the measured states
    model_only: tuple[str, ...] = ()  # unmeasured states estimated by the observer's model alone (no innovation)


@dataclass(frozen=True)
class ControllerSpec:
    offsets: str
    sample_time_s: float | None
    anti_windup: str  # "clamp", "back-calculation" or "none"
    tracking_time_s: float = 1.0
    observer: ObserverSpec | None = None


@dataclass(frozen=True)
class ManoeuvreSpec:
    name: str
    t_final_s: float
    commands: tuple[tuple[float, str, float, float], ...]  # (t_s, output, target SI, rate SI/s)


@dataclass(frozen=True)
class SimulationSpec:
    dt_s: float
    initial_airspeed_m_s: float
    initial_altitude_m: float
    manoeuvres: tuple[ManoeuvreSpec, ...]


@dataclass(frozen=True)
class BaselineSpec:
    gs_airspeeds_m_s: tuple[float, ...] | None
    gs_altitudes_m: tuple[float, ...] | None
    vertex_blend: bool
    conditions: tuple[str, ...]
    variants: tuple[VariantSpec, ...] = ()


@dataclass(frozen=True)
class VariantSpec:
    """``[[baselines.variants]]``: an extra LMI design (name, condition, optional pole region,
    input bounds, output and input weights; the weights given replace the [lmi] ones)."""

    name: str
    condition: str
    pole_region: Any = None
    input_bounds: Any = None  # InputBoundsSpec or None
    output_weights: dict[str, float] | None = None
    input_weights: dict[str, float] | None = None  # replace [lmi] input_weights for this design


def output_weights_spec(t: TableReader, key: str = "output_weights") -> dict[str, float]:
    """``output_weights = { V = 1.5, h = 1.0 }``: a positive weight per tracked output (dimensionless)."""
    sub = t.table(key)
    out = {k: sub.number(k, low=0.0, low_open=True) for k in sub.keys()}
    sub.finish()
    if not out:
        raise ModelDefinitionError(f"{t.source}: table '{t.prefix}{key}' is empty (one weight per output)")
    return out


@dataclass(frozen=True)
class InputBoundsSpec:
    """``[lmi.input_bounds]``: ``limits``, ``initial_box`` and ``rates`` inline tables whose
    keys are input / augmented-state names with a unit suffix
    (``elevator_deg = 10``, ``throttle_1 = 0.2``, ``V_m_s = 5``; integrator
    states ``int_<output>`` in SI with ``_1``; rates ``elevator_deg_s = 30``, the actuator
    position's rate), converted to SI here.
    ``units`` maps each name to the SI unit its suffix claims and ``fields``
    to the recipe key it came from (checked against the model in design.py)."""

    bounds: Any  # tsdesign.lmi.InputBounds
    units: dict[str, str]
    fields: dict[str, str]


def input_bounds_spec(t: TableReader) -> InputBoundsSpec:
    from .lmi import InputBounds

    vals: dict[str, dict[str, float]] = {}
    units: dict[str, str] = {}
    fields: dict[str, str] = {}
    for part, low_open in (("limits", True), ("initial_box", False), ("rates", True)):
        vals[part] = {}
        if part == "rates" and not t.has(part):
            continue
        if part == "limits" and not t.has(part) and t.has("rates"):
            continue
        sub = t.table(part)
        for key in sub.keys():
            try:
                name, factor = split_unit(key)
            except ModelDefinitionError:
                units = ", ".join(u for u, _ in _UNITS)
                raise ModelDefinitionError(f"{sub.source}: field '{sub.prefix}{key}' must end in a unit ({units}), "
                                           "e.g. elevator_deg or throttle_1") from None
            value = sub.number(key, low=0.0, low_open=low_open)
            if name in vals[part]:
                raise ModelDefinitionError(f"{sub.source}: field '{sub.prefix}{key}': {name!r} is given twice")
            vals[part][name] = value * factor
            unit = SUFFIX_SI_UNIT[next(s for s, _ in _UNITS if key.endswith(s))]
            label = f"rate of {name}" if part == "rates" else name
            if part == "rates" and not unit.endswith("/s"):
                raise ModelDefinitionError(f"{sub.source}: field '{sub.prefix}{key}' must be a rate: end it in _deg_s, "
                                           "_rad_s or _m_s")
            units[label] = unit
            fields[label] = f"{sub.prefix}{key}"
        sub.finish()
    level = t.number("level", low=0.0, low_open=True) if t.has("level") else None  # None: searched
    t.finish()
    try:
        bounds = InputBounds(vals["limits"], vals["initial_box"], rates=vals["rates"], level=level)
    except ValueError as exc:
        raise ModelDefinitionError(f"{t.source}: field '{t.prefix.rstrip('.')}': {exc}") from None
    return InputBoundsSpec(bounds, units, fields)


def _matrix(t: TableReader, key: str, shape: tuple[int, int] | None = None) -> np.ndarray:
    M = np.asarray(t.array(key, ndim=2), dtype=float)
    if shape is not None and M.shape != shape:
        raise ModelDefinitionError(f"{t.source}: field {t._key(key)!r} must be {shape[0]} x {shape[1]}, got "
                                   f"{M.shape[0]} x {M.shape[1]}")
    return M


def _reference(t: TableReader) -> ReferenceSpec:
    outputs = tuple(t.strings("outputs"))
    if not outputs:
        raise ModelDefinitionError(f"{t.source}: field 'reference.outputs' must list at least one state name")
    ny = len(outputs)
    A = _matrix(t, "A_m")
    nm = A.shape[0]
    if A.shape != (nm, nm):
        raise ModelDefinitionError(f"{t.source}: field 'reference.A_m' must be square, got {A.shape}")
    eig = np.linalg.eigvals(A)
    if np.max(eig.real) >= 0:
        raise ModelDefinitionError(f"{t.source}: field 'reference.A_m' must be Hurwitz (a stable reference model), "
                                   f"its eigenvalues are {np.round(eig, 6).tolist()}")
    B = _matrix(t, "B_m", (nm, ny))
    C = _matrix(t, "C_m", (ny, nm))
    t.finish()
    return ReferenceSpec(outputs, A, B, C)


def _lmi(t: TableReader) -> LMISpec:
    from .lmi import REGISTRY

    cond = t.string("condition")
    if cond not in REGISTRY:
        raise ModelDefinitionError(f"{t.source}: field 'lmi.condition' must be one of {tuple(REGISTRY)}, "
                                   f"got {cond!r}")
    mu: float | None = None
    if t.has("mu"):
        if t.raw("mu") != "auto":
            mu = t.number("mu", low=0.0, low_open=True)
    phi = t.optional_number("phi", low=0.0)
    if REGISTRY[cond].needs_phi and phi is None:
        raise ModelDefinitionError(f"{t.source}: field 'lmi.phi' is missing (condition {cond} needs the bound "
                                   "|d beta_k/dt| <= phi, 1/s)")
    w = t.number("effort_weight", low=0.0, default=0.1)
    solver = t.string("solver") if t.has("solver") else "CLARABEL"
    from .lmi.problem import check_solver

    try:
        check_solver(solver)
    except ValueError as exc:
        raise ModelDefinitionError(f"{t.source}: field 'lmi.solver': {exc}") from None
    margin = t.optional_number("margin", low=0.0, low_open=True)
    rel = t.string("relaxation") if t.has("relaxation") else "tanaka-wang"
    if rel not in ("tanaka-wang", "tuan"):
        raise ModelDefinitionError(f"{t.source}: field 'lmi.relaxation' must be 'tanaka-wang' or 'tuan'")
    region = pole_region_spec(t.table("pole_region"), cond) if t.has("pole_region") else None
    lags = t.boolean("actuator_lags") if t.has("actuator_lags") else False
    bounds = input_bounds_spec(t.table("input_bounds")) if t.has("input_bounds") else None
    weights = output_weights_spec(t) if t.has("output_weights") else None
    in_weights = output_weights_spec(t, "input_weights") if t.has("input_weights") else None
    gain = gain_bound_spec(t.table("gain_bound")) if t.has("gain_bound") else None
    dist = disturbance_spec(t.table("disturbance")) if t.has("disturbance") else None
    h2 = t.optional_number("h2_bound", low=0.0, low_open=True)
    if h2 is not None and dist is None:
        raise ModelDefinitionError(f"{t.source}: field 'lmi.h2_bound' needs the disturbance inputs it bounds "
                                   "([lmi.disturbance])")
    if h2 is not None and not REGISTRY[cond].supports_h2:
        raise ModelDefinitionError(f"{t.source}: field 'lmi.h2_bound' is available with the conditions of one "
                                   f"Lyapunov matrix ('quadratic', 'lti'), not {cond!r}")
    sample = t.optional_number("sample_time_s", low=0.0, low_open=True)
    if sample is not None and cond not in ("quadratic", "lti"):
        raise ModelDefinitionError(f"{t.source}: field 'lmi.sample_time_s' (a sampled design) is available with the "
                                   f"conditions 'quadratic' and 'lti', not {cond!r}")
    if sample is not None and (region is not None or bounds is not None or h2 is not None):
        raise ModelDefinitionError(f"{t.source}: field 'lmi.sample_time_s' cannot be combined with pole_region, "
                                   "input_bounds or h2_bound")
    rates = output_weights_spec(t, "rate_weights") if t.has("rate_weights") else None
    if rates is not None and not lags:
        raise ModelDefinitionError(f"{t.source}: field 'lmi.rate_weights' weighs the actuators' rates: it needs "
                                   "actuator_lags = true (the positions as states of the design model)")
    cover = coverage_spec(t.table("coverage")) if t.has("coverage") else None
    shaped = command_weights_spec(t.table("command_weights")) if t.has("command_weights") else None
    if shaped is not None:
        if cond not in ("quadratic", "lti"):
            raise ModelDefinitionError(f"{t.source}: field 'lmi.command_weights' is available with the conditions "
                                       f"'quadratic' and 'lti', not {cond!r}")
        given = [k for k, v in (("input_bounds", bounds), ("gain_bound", gain),
                                ("h2_bound", h2), ("sample_time_s", sample), ("coverage", cover)) if v is not None]
        if given:
            raise ModelDefinitionError(f"{t.source}: field 'lmi.command_weights' cannot be combined with "
                                       f"{', '.join(given)} (docs/frequency_weights.md)")
    t.finish()
    return LMISpec(cond, mu, phi, w, solver, margin, rel, region, lags, bounds, weights, in_weights, gain, dist, h2,
                   sample, rates, cover, shaped)


def command_weights_spec(t: TableReader) -> dict[str, tuple[float, float]]:
    """``[lmi] command_weights = { de = { gain = 1.0, corner_rad_s = 12.6 } }``: a high-pass weight
    gain·s/(s + corner) on each named input's command in z (tsdesign.lmi.frequency_weights); the
    inputs are checked against the TS model at design."""
    out: dict[str, tuple[float, float]] = {}
    for name in t.keys():
        sub = t.table(name)
        out[name] = (sub.number("gain", low=0.0, low_open=True), sub.number("corner_rad_s", low=0.0, low_open=True))
        sub.finish()
    t.finish()
    if not out:
        raise ModelDefinitionError(f"{t.source}: table '{t.prefix.rstrip('.')}' is empty (one inline table "
                                   "{ gain, corner_rad_s } per weighted input)")
    return out


def coverage_spec(t: TableReader) -> dict[str, tuple[float, float]]:
    """``[lmi.coverage]``: the aircraft file's keys to cover, each ``[low, high]`` in the file's own
    units (``"mass.mass_kg" = [130000.0, 170000.0]``): the LMIs are imposed on the TS model of the
    aircraft at every corner of that box too (tsdesign.lmi.coverage).  The keys are checked against
    the aircraft file before any sampling."""
    out: dict[str, tuple[float, float]] = {}
    for key in t.keys():
        out[key] = t.interval(key)
    t.finish()
    if not out or len(out) > COVERAGE_MAX_KEYS:
        raise ModelDefinitionError(f"{t.source}: table '{t.prefix.rstrip('.')}' must give 1 to {COVERAGE_MAX_KEYS} "
                                   f"aircraft keys to cover (2^k corners), got {len(out)}")
    return out


def disturbance_spec(t: TableReader) -> dict[str, dict[str, float]]:
    """``[lmi.disturbance]``: one inline table per disturbance input w, named by its key, giving
    the column of B_w by TS-model state: ``gust_w = { alpha = -0.01, q = 0.02 }`` (SI: each
    state's derivative per unit of w).  The states are checked against the TS model at design."""
    out: dict[str, dict[str, float]] = {}
    for name in t.keys():
        sub = t.table(name)
        out[name] = {k: sub.number(k) for k in sub.keys()}
        sub.finish()
        if not out[name] or not any(out[name].values()):
            raise ModelDefinitionError(f"{t.source}: table '{t.prefix}{name}' must give a non-zero entry of B_w "
                                       "(state = d(state)/dt per unit of the disturbance)")
    t.finish()
    if not out:
        raise ModelDefinitionError(f"{t.source}: table '{t.prefix.rstrip('.')}' is empty (one inline table per "
                                   "disturbance input)")
    return out


def gain_bound_spec(t: TableReader):
    """``[lmi.gain_bound]``: ``kappa`` (> 0), optional ``inputs`` and ``states`` inline tables of
    positive SI sizes (the command allowed per input, the typical size per entry of ξ) and
    ``anchor`` (> 0; default: searched) — :class:`tsdesign.lmi.GainBound`."""
    from .lmi import GainBound

    kappa = t.number("kappa", low=0.0, low_open=True)
    sizes = {}
    for key in ("inputs", "states"):
        sizes[key] = {}
        if t.has(key):
            sub = t.table(key)
            sizes[key] = {k: sub.number(k, low=0.0, low_open=True) for k in sub.keys()}
            sub.finish()
    anchor = t.optional_number("anchor", low=0.0, low_open=True)
    t.finish()
    return GainBound(kappa, sizes["inputs"], sizes["states"], anchor)


def pole_region_spec(t: TableReader, condition: str):
    """``pole_region`` tables: ``min_decay_rad_s``, ``max_radius_rad_s``, ``max_angle_deg``
    (the sector only where ``condition`` supports it)."""
    from .lmi import REGISTRY, PoleRegion

    decay = t.number("min_decay_rad_s", low=0.0, default=0.0)
    radius = t.optional_number("max_radius_rad_s", low=decay, low_open=True)
    angle = t.optional_number("max_angle_deg", low=0.0, high=90.0, low_open=True)
    if angle is not None and angle >= 90.0:
        raise ModelDefinitionError(f"{t.source}: field '{t.prefix}max_angle_deg' must be below 90, got {angle}")
    if angle is not None and not REGISTRY[condition].supports_sector:
        raise ModelDefinitionError(f"{t.source}: field '{t.prefix}max_angle_deg': the damping sector is available "
                                   f"with the conditions that support it, not {condition!r}")
    t.finish()
    return PoleRegion(decay, radius, angle)


def _controller(t: TableReader | None) -> ControllerSpec:
    if t is None:
        return ControllerSpec("fixed", None, "back-calculation")
    off = t.string("offsets") if t.has("offsets") else "fixed"
    if off not in OFFSET_MODES:
        raise ModelDefinitionError(f"{t.source}: field 'controller.offsets' must be one of {OFFSET_MODES}, "
                                   f"got {off!r}")
    ts = t.optional_number("sample_time_s", low=0.0, low_open=True)
    aw = "back-calculation"  # the default chosen by measurement (README, "Closing the loop")
    if t.has("anti_windup"):
        raw = t.raw("anti_windup")
        aw = {True: "clamp", False: "none"}.get(raw, raw) if isinstance(raw, bool) else raw
        if aw not in ("clamp", "back-calculation", "none"):
            raise ModelDefinitionError(f"{t.source}: field 'controller.anti_windup' must be one of 'clamp', "
                                       f"'back-calculation', 'none' (or true/false), got {raw!r}")
    tt = t.number("tracking_time_s", low=0.0, low_open=True, default=1.0)
    obs = None
    if t.has("observer"):
        sub = t.table("observer")
        measured = tuple(sub.strings("measured"))
        if not measured:
            raise ModelDefinitionError(f"{t.source}: field 'controller.observer.measured' must name the measured "
                                       "TS states")
        reads = sub.string("law_reads") if sub.has("law_reads") else "estimate"
        if reads not in LAW_READS:
            raise ModelDefinitionError(f"{t.source}: field 'controller.observer.law_reads' must be one of "
                                       f"{list(LAW_READS)}, got {reads!r}")
        model_only = tuple(sub.strings("model_only")) if sub.has("model_only") else ()
        odd = [s for s in model_only if s in measured]
        if odd:
            raise ModelDefinitionError(f"{t.source}: field 'controller.observer.model_only' names unmeasured states "
                                       f"the observer estimates by its model alone; {odd} are in 'measured'")
        obs = ObserverSpec(measured, sub.number("decay_rad_s", low=0.0, default=1.0), reads, model_only)
        sub.finish()
    t.finish()
    return ControllerSpec(off, ts, aw, tt, obs)


def _quantity(t: TableReader, name: str, si_unit: str, where: str, **limits: Any) -> float:
    """The one field ``<name>_<unit>`` of ``t`` (any unit suffix of that dimension: ``V_m_s`` or
    ``V_ft_s``), converted to SI; refused when missing, given twice or in a unit of another kind."""
    keys = [k for k in t.keys() if k.startswith(name + "_")]
    units = [s for s, _ in _UNITS if SUFFIX_SI_UNIT[s] == si_unit]
    if not keys:
        raise ModelDefinitionError(f"{where}: field '{name}' is missing (give {' or '.join(name + u for u in units)})")
    if len(keys) > 1:
        raise ModelDefinitionError(f"{where}: field '{name}' is given twice ({keys}); give one of them")
    key = keys[0]
    base, factor = split_unit(key, where=f"{where}: ")
    suffix = key[len(base):]
    if base != name or SUFFIX_SI_UNIT.get(suffix) != si_unit:
        raise ModelDefinitionError(f"{where}: field {key!r}: {name} is in {si_unit}, so its suffix must be one of "
                                   f"{units}")
    low, high = limits.get("low", -math.inf), limits.get("high", math.inf)
    v = t.number(key, low=low / factor if math.isfinite(low) else low,
                 high=high / factor if math.isfinite(high) else high, low_open=limits.get("low_open", False))
    return v * factor


def _simulation(root: TableReader, t: TableReader, outputs: tuple[str, ...]) -> SimulationSpec:
    source = root.source
    dt = t.number("dt_s", low=0.0, low_open=True, high=1.0, default=0.02)
    ini = t.table("initial")
    V0 = _quantity(ini, "V", "m/s", f"{source}: [simulation.initial]", low=0.0, low_open=True)
    h0 = _quantity(ini, "h", "m", f"{source}: [simulation.initial]")
    ini.finish()
    t.finish()
    if not root.has("manoeuvres") or not root.tables("manoeuvres"):
        raise ModelDefinitionError(f"{source}: '[[manoeuvres]]' is missing (at least one manoeuvre)")
    mans = []
    for k, m in enumerate(root.tables("manoeuvres")):
        name = m.string("name")
        tf = m.number("t_final_s", low=0.0, low_open=True)
        cmds = []
        for j, cr in enumerate(m.tables("commands") if m.has("commands") else []):
            out = cr.string("output")
            if out not in outputs:
                raise ModelDefinitionError(f"{source}: field 'manoeuvres[{k}].commands[{j}].output' "
                                           f"must be one of the reference outputs {list(outputs)}, got {out!r}")
            cmds.append((cr.number("t_s", low=0.0, high=tf), out, cr.number("target"),
                         cr.number("rate_per_s", low=0.0, low_open=True) if cr.has("rate_per_s") else math.inf))
            cr.finish()
        m.finish()
        mans.append(ManoeuvreSpec(name, tf, tuple(cmds)))
    return SimulationSpec(dt, V0, h0, tuple(mans))


def _baselines(t: TableReader | None) -> BaselineSpec:
    if t is None:
        return BaselineSpec(None, None, False, (), ())
    Vs = hs = None
    if t.has("gain_schedule"):
        g = t.table("gain_schedule")
        Vs = tuple(g.array("airspeeds_m_s"))
        hs = tuple(g.array("altitudes_m"))
        for key, v in (("airspeeds_m_s", Vs), ("altitudes_m", hs)):
            if len(v) < 2 or any(b <= a for a, b in zip(v, v[1:], strict=False)):
                raise ModelDefinitionError(f"{t.source}: field 'baselines.gain_schedule.{key}' must be an "
                                           "increasing list of at least 2 values")
    vb = t.boolean("vertex_blend") if t.has("vertex_blend") else False
    conds = tuple(t.strings("conditions")) if t.has("conditions") else ()
    from .lmi import REGISTRY

    bad = [c for c in conds if c not in REGISTRY]
    if bad:
        raise ModelDefinitionError(f"{t.source}: field 'baselines.conditions': {bad} not in {tuple(REGISTRY)}")
    variants = []
    for k, v in enumerate(t.tables("variants") if t.has("variants") else []):
        cond = v.string("condition")
        if cond not in REGISTRY:
            raise ModelDefinitionError(f"{t.source}: field 'baselines.variants[{k}].condition' must be one of "
                                       f"{tuple(REGISTRY)}, got {cond!r}")
        region = pole_region_spec(v.table("pole_region"), cond) if v.has("pole_region") else None
        bounds = input_bounds_spec(v.table("input_bounds")) if v.has("input_bounds") else None
        weights = output_weights_spec(v) if v.has("output_weights") else None
        in_weights = output_weights_spec(v, "input_weights") if v.has("input_weights") else None
        variants.append(VariantSpec(v.string("name"), cond, region, bounds, weights, in_weights))
        v.finish()
    names = [v.name for v in variants]
    if len(set(names)) != len(names):
        raise ModelDefinitionError(f"{t.source}: field 'baselines.variants': names must be unique, got {names}")
    t.finish()
    return BaselineSpec(Vs, hs, vb, conds, tuple(variants))

