"""Parse ``models/f16.toml`` (+ its tables file) into SI :class:`F16Parameters`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ModelDefinitionError
from .actuators import ActuatorSet, ActuatorSpec
from .reader import TableReader, load_toml
from .sensors import read_sensors
from .tables import Axis, Table1D, Table2D

__all__ = ["F16Parameters", "F16Tables", "parse_f16", "FT", "SLUG", "LBF"]

FT = 0.3048  # m
SLUG = 14.59390293720636  # kg
LBF = 4.4482216152605  # N
SLUG_PER_FT3 = SLUG / FT**3  # kg/m^3 (515.3788184)


@dataclass(frozen=True)
class F16Tables:
    """Aerodynamic tables (degrees in, coefficients out) and thrust tables
    (altitude in m, Mach in, thrust in N)."""

    CX: Table2D
    Cm: Table2D
    CZ: Table1D
    CXq: Table1D
    CZq: Table1D
    Cmq: Table1D
    thrust_idle: Table2D
    thrust_military: Table2D
    thrust_maximum: Table2D
    sources: dict[str, str]


@dataclass(frozen=True)
class F16Parameters:
    """F-16 longitudinal data in SI (converted once from [SL] units)."""

    mass_kg: float
    Iyy_kg_m2: float
    wing_area_m2: float
    mean_chord_m: float
    xcg_mac: float
    xcg_ref_mac: float
    CZ_elevator_per_deg: float
    degrees_per_radian: float
    gravity_m_s2: float
    # atmosphere ([SL] ADC), SI
    rho0_kg_m3: float
    lapse_per_m: float
    T0_K: float
    tropopause_m: float
    T_trop_K: float
    density_exponent: float
    gas_constant_J_kg_K: float
    heat_capacity_ratio: float
    # engine ([SL] TGEAR, PDOT)
    military_throttle: float
    gearing_low: float
    gearing_high: float
    gearing_high_offset: float
    military_power: float
    ab_rate: float
    ab_light_target: float
    ab_drop_target: float
    rtau_fast: float
    rtau_slow: float
    rtau_knee_low: float
    rtau_knee_high: float
    envelope: dict[str, tuple[float, float]]
    tables: F16Tables
    actuators: ActuatorSet
    sensors: dict[str, tuple[float, str]] = field(default_factory=dict)  # [sensors]: state -> (sigma SI, basis)


def _read_tables(path: Path) -> F16Tables:
    if not path.is_file():
        raise ModelDefinitionError(f"field 'aircraft.tables_file': no file {path}")
    root = TableReader(load_toml(path), path.name)
    sources: dict[str, str] = {}

    def axis(t: TableReader, key: str, scale: float = 1.0, below: str = "linear") -> Axis:
        bp = np.asarray(t.array(key), dtype=float) * scale
        if bp.size < 2 or not np.all(np.diff(bp) > 0):
            raise ModelDefinitionError(f"{path.name}: field {key!r} must be >= 2 strictly increasing breakpoints")
        return Axis(bp, below=below)

    def tab1(name: str) -> Table1D:
        t = root.table(name)
        sources[name] = t.string("source")
        t.string("unit")
        ax = axis(t, "alpha_deg")
        v = np.asarray(t.array("values"), dtype=float)
        if v.shape != ax.breakpoints.shape:
            raise ModelDefinitionError(f"{path.name}: field '{name}.values' needs {ax.breakpoints.size} entries")
        return Table1D(ax, v)

    def tab2(name: str, xkey: str, ykey: str, *, x_scale: float = 1.0, x_below: str = "linear",
             v_scale: float = 1.0) -> Table2D:
        t = root.table(name)
        sources[name] = t.string("source")
        t.string("unit")
        ax, ay = axis(t, xkey, x_scale, x_below), axis(t, ykey)
        v = np.asarray(t.array("values", ndim=2), dtype=float) * v_scale
        shape = (ax.breakpoints.size, ay.breakpoints.size)
        if v.shape != shape:
            raise ModelDefinitionError(f"{path.name}: field '{name}.values' must have shape {shape}, got {v.shape}")
        return Table2D(ax, ay, v)

    thrust = {"x_scale": FT, "x_below": "clamp", "v_scale": LBF}
    out = F16Tables(
        CX=tab2("CX", "alpha_deg", "elevator_deg"),
        Cm=tab2("Cm", "alpha_deg", "elevator_deg"),
        CZ=tab1("CZ"),
        CXq=tab1("CXq"),
        CZq=tab1("CZq"),
        Cmq=tab1("Cmq"),
        thrust_idle=tab2("thrust_idle", "altitude_ft", "mach", **thrust),
        thrust_military=tab2("thrust_military", "altitude_ft", "mach", **thrust),
        thrust_maximum=tab2("thrust_maximum", "altitude_ft", "mach", **thrust),
        sources=sources,
    )
    root.finish()
    return out


def parse_f16(root: TableReader, path: Path) -> F16Parameters:
    """Validate an F-16 aircraft file (see ``models/f16.toml``) and convert to SI."""
    head = root.table("aircraft")
    tables = _read_tables(path.parent / head.string("tables_file"))

    mass = root.table("mass")
    m = mass.number("mass_slug", low=0.0, low_open=True) * SLUG
    xcg = mass.number("xcg_mac", low=0.0, high=1.0)
    iyy = root.table("inertia").number("Iyy_slug_ft2", low=0.0, low_open=True) * SLUG * FT**2
    geo = root.table("geometry")
    S = geo.number("wing_area_ft2", low=0.0, low_open=True) * FT**2
    cbar = geo.number("mean_chord_ft", low=0.0, low_open=True) * FT
    geo.number("span_ft", low=0.0, low_open=True)

    aero = root.table("aerodynamics")
    xcg_ref = aero.number("xcg_ref_mac", low=0.0, high=1.0)
    cz_de = aero.number("CZ_elevator_per_deg")
    dpr = aero.number("degrees_per_radian", low=57.0, high=57.5)

    atm = root.table("atmosphere")
    rho0 = atm.number("sea_level_density_slug_ft3", low=0.0, low_open=True) * SLUG_PER_FT3
    lapse = atm.number("lapse_per_ft", low=0.0) / FT
    T0 = atm.number("sea_level_temperature_R", low=0.0, low_open=True) * 5.0 / 9.0
    h_trop = atm.number("tropopause_ft", low=0.0) * FT
    T_trop = atm.number("tropopause_temperature_R", low=0.0, low_open=True) * 5.0 / 9.0
    expo = atm.number("density_exponent", low=0.0)
    # ft^2/(s^2 R) -> m^2/(s^2 K): ft^2 -> m^2 and 1/R -> 9/5 per K
    R = atm.number("gas_constant_ft2_s2_R", low=0.0, low_open=True) * FT**2 * 9.0 / 5.0
    gam = atm.number("heat_capacity_ratio", low=1.0, low_open=True)
    g = atm.number("gravity_ft_s2", low=0.0, low_open=True) * FT

    eng = root.table("engine")
    e = {k: eng.number(k) for k in (
        "military_throttle", "gearing_low_percent", "gearing_high_percent", "gearing_high_offset_percent",
        "military_power_percent", "afterburner_rate_per_s", "afterburner_light_target_percent",
        "afterburner_drop_target_percent", "rtau_fast_per_s", "rtau_slow_per_s", "rtau_knee_low_percent",
        "rtau_knee_high_percent")}
    if not 0.0 < e["military_throttle"] < 1.0:
        raise ModelDefinitionError(
            f"{root.source}: field 'engine.military_throttle' must be in (0, 1), got {e['military_throttle']:g}"
        )
    if not e["rtau_knee_low_percent"] < e["rtau_knee_high_percent"]:
        raise ModelDefinitionError(f"{root.source}: field 'engine.rtau_knee_low_percent' must be < rtau_knee_high")

    env = root.table("envelope")
    deg = math.pi / 180.0
    v_lo, v_hi = env.interval("airspeed_m_s", low=0.0)
    if v_lo <= 0.0:
        raise ModelDefinitionError(f"{root.source}: field 'envelope.airspeed_m_s' needs a lower bound > 0 "
                                   f"(V divides), got {v_lo:g}")
    a_lo, a_hi = env.interval("alpha_deg", low=-90.0, high=90.0)
    h_lo, h_hi = env.interval("altitude_m")
    if 1.0 - lapse * h_hi <= 0.0:
        raise ModelDefinitionError(f"{root.source}: field 'envelope.altitude_m' upper bound {h_hi:g} m is above "
                                   f"the atmosphere model's range (< {1.0 / lapse:.0f} m)")
    envelope = {"V": (v_lo, v_hi), "alpha": (a_lo * deg, a_hi * deg), "h": (h_lo, h_hi)}

    acts = root.table("actuators")
    specs = []
    for name in ("throttle", "elevator"):
        a_t = acts.table(name)
        tau = a_t.number("time_constant_s", low=0.0)
        rel = a_t.boolean("limits_relative_to_trim")
        if name == "throttle":
            lo, hi = a_t.number("lower"), a_t.number("upper")
            rate = a_t.number("rate_limit_per_s", low=0.0, low_open=True, default=math.inf)
        else:
            lo = math.radians(a_t.number("lower_deg", low=-90.0, high=90.0))
            hi = math.radians(a_t.number("upper_deg", low=-90.0, high=90.0))
            rate_deg = a_t.optional_number("rate_limit_deg_s", low=0.0, low_open=True)
            rate = math.inf if rate_deg is None else math.radians(rate_deg)
        if not lo < hi:
            raise ModelDefinitionError(f"{root.source}: actuator {name!r} needs lower < upper, got [{lo:g}, {hi:g}]")
        specs.append(ActuatorSpec(name, tau, lo, hi, rate, rel))

    return F16Parameters(
        mass_kg=m, Iyy_kg_m2=iyy, wing_area_m2=S, mean_chord_m=cbar, xcg_mac=xcg, xcg_ref_mac=xcg_ref,
        CZ_elevator_per_deg=cz_de, degrees_per_radian=dpr, gravity_m_s2=g,
        rho0_kg_m3=rho0, lapse_per_m=lapse, T0_K=T0, tropopause_m=h_trop, T_trop_K=T_trop,
        density_exponent=expo, gas_constant_J_kg_K=R, heat_capacity_ratio=gam,
        military_throttle=e["military_throttle"], gearing_low=e["gearing_low_percent"],
        gearing_high=e["gearing_high_percent"], gearing_high_offset=e["gearing_high_offset_percent"],
        military_power=e["military_power_percent"], ab_rate=e["afterburner_rate_per_s"],
        ab_light_target=e["afterburner_light_target_percent"], ab_drop_target=e["afterburner_drop_target_percent"],
        rtau_fast=e["rtau_fast_per_s"], rtau_slow=e["rtau_slow_per_s"], rtau_knee_low=e["rtau_knee_low_percent"],
        rtau_knee_high=e["rtau_knee_high_percent"],
        envelope=envelope, tables=tables, actuators=ActuatorSet(tuple(specs)),
        sensors=read_sensors(root.table("sensors")) if root.has("sensors") else {},
    )
