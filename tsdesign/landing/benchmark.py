"""The CALC landing task as data: dispersions and touchdown requirements
(docs/a310_benchmark.md §4; Biannic & Boada-Bauxell 2016, Tables 5 and 6).

Each run's parameters come from its own random stream, seeded by
``(seed, run index)`` (``numpy.random.SeedSequence``), so a campaign's
results for a seed do not depend on how the runs are batched or on how many
workers fly them.  SI units inside; the benchmark's knots and feet are
converted here and say so in the names.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import touchdown as _td
from .gear import benchmark_outputs
from .guidance import north_speed

__all__ = ["KT_M_S", "FT_M", "Requirement", "REQUIREMENTS", "DISPERSIONS", "NOT_FLOWN", "CRASH_SINK_RATE_M_S",
           "CALC_DISPERSIONS", "CALC_WIND_STEPS", "CRASH_BANK_RAD", "CRASH_DEFINITION", "DISPERSION_SETS",
           "approach_speed_m_s", "calc_case",
           "LIMIT_PARAMETERS", "PARAMETER_KEYS", "RUNWAY_ALTITUDE_BINS_FT", "check_limits", "crash_reason", "draw_calc",
           "fix_limits",
           "draw_runs", "nominal", "requirement", "touchdown"]

KT_M_S = 1852.0 / 3600.0  # one knot in m/s
FT_M = 0.3048             # one foot in m


@dataclass(frozen=True)
class Requirement:
    """A touchdown requirement of [CALC] Table 6: ``low <= value <= high`` (SI), with the
    function that computes its quantity from a :class:`~.touchdown.Touchdown`.

    ``quantity``: the record's key (a column of runs.csv); ``label`` and ``display`` (the
    unit shown, its factor from SI): how the reports' tables show it; ``lateral``: the
    requirement concerns the lateral axis, which a longitudinal (plane-of-symmetry) plant
    cannot evaluate.  Adding a requirement is one entry of :data:`REQUIREMENTS`: the
    records, runs.csv, the violation table and the reports' columns follow it."""

    name: str
    quantity: str
    low: float
    high: float
    unit: str
    compute: Callable[[Any], float]
    label: str
    display: tuple[str, float] = ("", 1.0)
    lateral: bool = False

    def met(self, value: float) -> bool:
        return bool(math.isfinite(value) and self.low <= value <= self.high)

    def shown(self, value: float) -> float:
        """The value in the unit the reports show."""
        return value * self.display[1]

    def as_dict(self) -> dict[str, Any]:
        """The requirement as data (results.json)."""
        return {"name": self.name, "quantity": self.quantity, "low": self.low, "high": self.high, "unit": self.unit,
                "lateral": self.lateral}


_DEG = ("deg", 180.0 / math.pi)
REQUIREMENTS = (
    Requirement("touchdown point 0-915 m past the threshold", "touchdown_x_m", 0.0, 915.0, "m", _td.touchdown_x_m,
                "touchdown x", ("m", 1.0)),
    Requirement("sink rate at touchdown below 12 ft/s", "sink_rate_m_s", -math.inf, 12.0 * FT_M, "m/s",
                _td.sink_rate_at, "sink rate", ("m/s", 1.0)),
    Requirement("lateral deviation |Y| < 15 m", "lateral_deviation_m", -15.0, 15.0, "m", _td.lateral_deviation_m,
                "lateral y", ("m", 1.0), lateral=True),
    Requirement("bank |phi| < 12 deg", "bank_rad", -math.radians(12.0), math.radians(12.0), "rad", _td.bank_rad,
                "bank", _DEG, lateral=True),
    Requirement("sideslip |beta| < 14 deg", "sideslip_rad", -math.radians(14.0), math.radians(14.0), "rad",
                _td.sideslip_rad, "sideslip", _DEG, lateral=True),
)


def touchdown(res, plant, wind: np.ndarray | None = None, shear=None) -> dict[str, float]:
    """Every requirement's quantity at the touchdown of ``res`` (a run that ended on the runway;
    :func:`~.touchdown.touchdown_state`; NaN for a lateral quantity of the plane of symmetry), and
    beside them the touchdown time [s], pitch [rad], ground speed along the runway [m/s] and,
    with a lateral axis, the heading [rad]."""
    td = _td.touchdown_state(res, plant, wind, shear)
    out = {"touchdown_t_s": td.t_s, "pitch_rad": td.state("theta")}
    out.update({r.quantity: r.compute(td) for r in REQUIREMENTS})
    out.update(benchmark_outputs(plant, res.x, td.x))  # the gear's, as the benchmark reads them
    if td.lateral:
        out.update(ground_speed_m_s=float(north_speed(td.x, td.state_names)), heading_rad=td.state("psi"))
    else:
        u, w, theta = td.state("u"), td.state("w"), td.state("theta")
        out["ground_speed_m_s"] = float(u * math.cos(theta) + w * math.sin(theta))
    return out


def requirement(quantity: str) -> Requirement:
    """The requirement on ``quantity`` (e.g. "sink_rate_m_s")."""
    for r in REQUIREMENTS:
        if r.quantity == quantity:
            return r
    raise KeyError(f"no requirement on {quantity!r}; there are {[r.quantity for r in REQUIREMENTS]}")
MEAN_SINK_RATE_LIMIT_M_S = 10.0 * FT_M  # [CALC] Table 6: below 10 ft/s on average (a campaign figure)

# What tsdesign calls a crash (the benchmark counts requirement violations only; a crash is also one).
# Sink: 1.5 x the 10 ft/s landing-gear design sink speed of CS/FAR 25.473 (the ultimate-load factor
# over the limit case): 15 ft/s.  Bank: 20 deg at ground contact puts a wing-mounted engine's pod or
# a wing tip of a transport of the A310's geometry near the runway (a round figure, not a certified one).
CRASH_SINK_RATE_M_S = 15.0 * FT_M
CRASH_BANK_RAD = math.radians(20.0)
CRASH_DEFINITION = (f"a crash: ground contact with a sink rate above {CRASH_SINK_RATE_M_S:.3g} m/s (15 ft/s, "
                    "1.5 times the 10 ft/s landing-gear design sink speed of CS/FAR 25.473) or a bank above "
                    f"{math.degrees(CRASH_BANK_RAD):.0f} deg, or ground contact before the runway threshold; "
                    "a hard landing (above the 12 ft/s requirement) short of that is a requirement violation")


def crash_reason(record: dict) -> str | None:
    """Why a run's touchdown record is a crash (:data:`CRASH_DEFINITION`), or None."""
    if record.get("status") != "touched down":
        return None
    sink, bank, x = (record.get(k) for k in ("sink_rate_m_s", "bank_rad", "touchdown_x_m"))
    if sink is not None and math.isfinite(sink) and sink > CRASH_SINK_RATE_M_S:
        return f"crash: sink rate {sink:.3g} m/s"
    if bank is not None and math.isfinite(bank) and abs(bank) > CRASH_BANK_RAD:
        return f"crash: bank {math.degrees(bank):.3g} deg"
    if x is not None and math.isfinite(x) and x < 0.0:
        return f"crash: ground contact {-x:.4g} m before the threshold"
    return None

# drawn and recorded, not applied: the crosswind, by the longitudinal plant only
NOT_FLOWN = ("crosswind_m_s",)


def _draw(rng: np.random.Generator) -> dict[str, Any]:
    """One run's parameters ([CALC] Table 5 where it gives a distribution)."""
    return {
        "mass_kg": float(rng.uniform(120e3, 180e3)),
        "xcg_percent_mac": float(rng.uniform(15.0, 41.0)),
        # mean wind at 33 ft along the runway, positive from ahead: N(7.5 kt, 7.5 kt)
        "headwind_m_s": float(rng.normal(7.5, 7.5) * KT_M_S),
        "crosswind_m_s": float(rng.normal(0.0, 7.0) * KT_M_S),
        # ISA -69 ... +40 degC about 15 degC at the runway
        "runway_temperature_degC": float(rng.uniform(15.0 - 69.0, 15.0 + 40.0)),
        "runway_slope": float(rng.normal(0.0, 0.004)),
        "glide_slope_deg": float(rng.normal(-3.0, 0.075)),
        # initial vertical offset from the beam: uniform over the trim range +-30 m (Table 5's law not public)
        "beam_offset_m": float(rng.uniform(-30.0, 30.0)),
        # the seed of the run's own turbulence and ILS-noise streams (drawn last: the draws above do not move)
        "disturbance_seed": int(rng.integers(0, 2**32)),
    }


DISPERSIONS = {
    "mass_kg": "U[120 000, 180 000] kg", "xcg_percent_mac": "U[15, 41] % MAC",
    "headwind_m_s": "N(7.5 kt, 7.5 kt) along the runway", "crosswind_m_s": "N(0, 7 kt) (flown by the 6-DOF plant only)",
    "runway_temperature_degC": "U[ISA-69, ISA+40] degC",
    "runway_slope": "N(0, 0.4 %) (uphill positive; gear height, ground effect, glide path and flare count from it)",
    "glide_slope_deg": "N(-3 deg, 0.075 deg)", "beam_offset_m": "U[-30, 30] m (assumed law over the trim range)",
    "disturbance_seed": "the run's turbulence and ILS-noise streams (their sizes: the recipe's [landing])",
}


def nominal(**changes: float) -> dict[str, Any]:
    """The nominal landing: 150 t, 21 % c.g., no wind, 15 degC, -3 deg, on the beam (``changes`` replace entries)."""
    out = {"mass_kg": 150e3, "xcg_percent_mac": 21.0, "headwind_m_s": 0.0, "crosswind_m_s": 0.0,
           "runway_temperature_degC": 15.0, "runway_slope": 0.0, "glide_slope_deg": -3.0, "beam_offset_m": 0.0,
           "disturbance_seed": 0}
    unknown = set(changes) - set(out)
    if unknown:
        from ..errors import InvalidInput

        raise InvalidInput(f"nominal(): unknown parameter(s) {sorted(unknown)}; known: {sorted(out)}")
    out.update({k: (int(v) if k == "disturbance_seed" else float(v)) for k, v in changes.items()})
    return out


DISPERSION_SETS = ("campaign", "calc")
# every parameter a run's record may carry from its draw (a run re-flown from its record keeps them all)
PARAMETER_KEYS = ("mass_kg", "xcg_percent_mac", "headwind_m_s", "crosswind_m_s", "runway_temperature_degC",
                  "runway_slope", "glide_slope_deg", "beam_offset_m", "lateral_offset_m", "runway_elevation_m",
                  "isa_deviation_degC", "loc_displacement_uA", "approach_speed_m_s", "disturbance_seed")
CALC_DISPERSIONS = {
    "mass_kg": "U[120 000, 180 000] kg", "xcg_percent_mac": "U[15, 41] % MAC",
    "headwind_m_s": "N(7.5 kt, 7.5 kt) clipped to 10 kt tail .. 30 kt head",
    "crosswind_m_s": "N(0, 7 kt) clipped to +-20 kt", "runway_elevation_m": "piecewise uniform -1000 .. 9200 ft",
    "runway_temperature_degC": "15 degC + U[-69, 40] (ISA deviation)",
    "runway_slope": "N(0, 0.4 %) clipped to +-2 %", "glide_slope_deg": "N(-3, 0.075) deg clipped to -3.15 .. -2.85",
    "beam_offset_m": "-30 m (the gear at the start height, the glide path 30 m above it)",
    "lateral_offset_m": "+20 m (the start right of the localizer; the 6-DOF plant)",
    "loc_displacement_uA": "N(0, 2.5) clipped to +-5 uA (a bias of the localizer current with the benchmark's ILS)",
    "approach_speed_m_s": "V_ref + max(2.572, headwind / 3) (calibrated)",
}


# the parameters a limit-risk campaign may fix ([CALC] §1, step 2): name -> (run key, factor to SI, allowed range
# in the name's unit)
LIMIT_PARAMETERS = {
    "crosswind_kt": ("crosswind_m_s", KT_M_S, (-60.0, 60.0)),
    "headwind_kt": ("headwind_m_s", KT_M_S, (-30.0, 60.0)),
    "mass_t": ("mass_kg", 1000.0, (100.0, 200.0)),
    "xcg_percent_mac": ("xcg_percent_mac", 1.0, (10.0, 45.0)),
    "runway_altitude_ft": ("runway_elevation_m", FT_M, (-1500.0, 12000.0)),
    "isa_deviation_degC": ("isa_deviation_degC", 1.0, (-80.0, 50.0)),
    "runway_slope_percent": ("runway_slope", 0.01, (-3.0, 3.0)),
    "glide_slope_deg": ("glide_slope_deg", 1.0, (-4.0, -2.0)),
}


def check_limits(limits: dict[str, float]) -> None:
    """Refuse a limit-risk parameter not in :data:`LIMIT_PARAMETERS` or outside its range."""
    from ..errors import InvalidInput

    for name, value in limits.items():
        if name not in LIMIT_PARAMETERS:
            raise InvalidInput(f"--limit {name}: not one of {sorted(LIMIT_PARAMETERS)}")
        lo, hi = LIMIT_PARAMETERS[name][2]
        if not (isinstance(value, int | float) and math.isfinite(value) and lo <= value <= hi):
            raise InvalidInput(f"--limit {name}={value!r}: must be a number in [{lo:g}, {hi:g}]")


def fix_limits(run: dict[str, Any], limits: dict[str, float]) -> dict[str, Any]:
    """A run with the limit parameters fixed (the approach speed of draw_calc recomputed)."""
    for name, value in limits.items():
        key, factor, _ = LIMIT_PARAMETERS[name]
        run[key] = float(value * factor)
        if name == "isa_deviation_degC":
            run["runway_temperature_degC"] = 15.0 + float(value)
    if "approach_speed_m_s" in run:
        run["approach_speed_m_s"] = approach_speed_m_s(run["mass_kg"], run["headwind_m_s"])
    return run


def draw_runs(n: int, seed: int, *, start: int = 0, dispersions: str = "campaign",
              limits: dict[str, float] | None = None, crosswind_max_kt: float = 20.0) -> list[dict[str, Any]]:
    """Parameters of runs ``start .. start + n - 1`` of the campaign with ``seed``
    (each from its own stream; module docstring).  ``dispersions``: "campaign" (tsdesign's
    campaign: Table 5's laws without its clipping, on the beam) or "calc" (:func:`draw_calc`:
    Table 5 with its clipping, the runway altitude and the approach-speed rule).  ``limits``:
    parameters fixed in every run (:data:`LIMIT_PARAMETERS`: a limit-risk campaign, [CALC] §1
    step 2), the other draws unchanged.  ``crosswind_max_kt``: the "calc" draws' crosswind clipped
    to ±this (20 kt: Table 5; wider for the average risk at a crosswind level sought, step 1)."""
    from ..errors import InvalidInput

    if not (isinstance(n, int) and n >= 0) or not (isinstance(seed, int) and seed >= 0):
        raise InvalidInput(f"runs and seed must be integers >= 0, got runs={n!r}, seed={seed!r}")
    if dispersions not in DISPERSION_SETS:
        raise InvalidInput(f"dispersions must be one of {DISPERSION_SETS}, got {dispersions!r}")
    limits = dict(limits or {})
    check_limits(limits)
    if not (isinstance(crosswind_max_kt, int | float) and 0.0 < crosswind_max_kt <= 60.0):
        raise InvalidInput(f"crosswind_max_kt must be a number in (0, 60] kt, got {crosswind_max_kt!r}")
    draw = _draw if dispersions == "campaign" else (lambda rng: draw_calc(rng, crosswind_max_kt))
    return [fix_limits({"run": i, **draw(np.random.default_rng(np.random.SeedSequence([seed, i])))}, limits)
            for i in range(start, start + n)]


# [CALC] Table 5's runway altitude: piecewise uniform, (low ft, high ft, probability)
RUNWAY_ALTITUDE_BINS_FT = ((-1000.0, 250.0, 0.5), (250.0, 750.0, 0.2833), (750.0, 1250.0, 0.1333),
                           (1250.0, 1750.0, 0.0333), (1750.0, 2500.0, 0.0167), (2500.0, 3500.0, 0.01),
                           (3500.0, 4500.0, 0.0067), (4500.0, 9200.0, 0.0167))


def approach_speed_m_s(mass_kg: float, headwind_m_s: float) -> float:
    """[CALC] §3's calibrated approach speed: V_ref = 0.5144 max(119 √(m / 140 t), 118) and
    V_app = V_ref + max(2.572, headwind / 3) in a headwind, V_ref + 2.572 otherwise [m/s]."""
    v_ref = 0.5144 * max(119.0 * math.sqrt(mass_kg / 140e3), 118.0)
    return v_ref + max(2.572, headwind_m_s / 3.0)


# [CALC] §3's deterministic wind-step case: -8, +5, +1 m/s on the wind's three axes at 30, 50 and 70 s, as
# (t_s, north, east, down) changes of the NED wind (the runway's axes: x along the landing direction, y to the
# right, z down; our reading: the steps are of the wind vector in those axes, so the first one is 8 m/s more
# headwind, the second 5 m/s more wind from the left, the third a 1 m/s downdraught)
CALC_WIND_STEPS = ((30.0, -8.0, 0.0, 0.0), (50.0, 0.0, 5.0, 0.0), (70.0, 0.0, 0.0, 1.0))


def calc_case(*, headwind_m_s: float = 0.0, crosswind_m_s: float = 0.0, disturbance_seed: int = 0,
              lateral: bool = True) -> dict[str, Any]:
    """A deterministic landing of [CALC] §3 (the nominal aircraft, :func:`nominal`, at the
    benchmark's start: 30 m below the glide path and, ``lateral``, 20 m right of the localizer;
    the approach-speed rule; a sea-level runway in standard air; no LOC displacement)."""
    return {**nominal(headwind_m_s=headwind_m_s, crosswind_m_s=crosswind_m_s, disturbance_seed=disturbance_seed,
                      beam_offset_m=-30.0),
            **({"lateral_offset_m": 20.0} if lateral else {}),
            "runway_elevation_m": 0.0, "isa_deviation_degC": 0.0, "loc_displacement_uA": 0.0,
            "approach_speed_m_s": approach_speed_m_s(150e3, headwind_m_s)}


def draw_calc(rng: np.random.Generator, crosswind_max_kt: float = 20.0) -> dict[str, Any]:
    """One run's parameters by [CALC] Table 5 with its clipping (winds at 33 ft: 10 kt tail to
    30 kt head, ±20 kt across; runway slope ±2 %; glide slope −3.15 … −2.85°; LOC displacement
    ±5 µA), the runway altitude (its piecewise-uniform law; the density follows it), the ISA
    deviation (the sea-level temperature 15 °C + deviation), the approach-speed rule
    (:func:`approach_speed_m_s`), the start 30 m below the glide path and 20 m right of the
    localizer, and the LOC displacement (a bias of the benchmark's ILS model,
    :meth:`~.ils.ILSReceiver.calc`)."""
    head = float(np.clip(rng.normal(7.5, 7.5), -10.0, 30.0) * KT_M_S)
    cross = float(np.clip(rng.normal(0.0, 7.0), -crosswind_max_kt, crosswind_max_kt) * KT_M_S)
    mass = float(rng.uniform(120e3, 180e3))
    xcg = float(rng.uniform(15.0, 41.0))
    probs = np.array([b[2] for b in RUNWAY_ALTITUDE_BINS_FT])
    k = int(rng.choice(len(probs), p=probs / probs.sum()))
    lo, hi, _ = RUNWAY_ALTITUDE_BINS_FT[k]
    elevation_m = float(rng.uniform(lo, hi) * FT_M)
    isa = float(rng.uniform(-69.0, 40.0))
    return {
        "mass_kg": mass, "xcg_percent_mac": xcg, "headwind_m_s": head, "crosswind_m_s": cross,
        "runway_temperature_degC": 15.0 + isa,
        "runway_slope": float(np.clip(rng.normal(0.0, 0.004), -0.02, 0.02)),
        "glide_slope_deg": float(np.clip(rng.normal(-3.0, 0.075), -3.15, -2.85)),
        "beam_offset_m": -30.0, "lateral_offset_m": 20.0,
        "runway_elevation_m": elevation_m, "isa_deviation_degC": isa,
        "loc_displacement_uA": float(np.clip(rng.normal(0.0, 2.5), -5.0, 5.0)),
        "approach_speed_m_s": approach_speed_m_s(mass, head),
        "disturbance_seed": int(rng.integers(0, 2**32)),
    }
