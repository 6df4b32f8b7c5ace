"""One landing: the aircraft of a run's parameters, trimmed on the glide
path, flown by the TS/LMI law under glide-path and flare guidance to
touchdown on the nonlinear model (converged integration, benchmark
actuators), and the touchdown evaluated.

The plant is the recipe's channel:

* ``"longitudinal"``: the A310's plane of symmetry with the along-track
  position (:class:`~tsdesign.aircraft.a310_longitudinal.A310Approach`); the
  lateral requirements are reported as not evaluated and the crosswind is
  recorded but not flown;
* ``"runway"``: the 6-DOF model in the runway frame
  (:class:`~tsdesign.aircraft.a310_runway.A310RunwayApproach`), trimmed in
  the crab that the mean crosswind asks for, flown with the localizer and
  the decrab (:class:`~.guidance.RunwayPath`); every requirement is evaluated.

Wind: each run's mean wind (at 33 ft), constant with height or, with
``LandingSettings.wind_profile = "log"``, growing with height by the
logarithmic profile of MIL-F-8785C (:mod:`.wind_profile`), plus — with
``LandingSettings.turbulence`` other than "none" — the run's own seeded
Dryden turbulence (:mod:`.turbulence`, from its ``disturbance_seed``).
Sensing: with ``LandingSettings.ils_noise_ua`` the law and the guidance see
h and y as derived from the run's noisy ILS deviations (:mod:`.ils`);
without it, the true positions.
Each run's runway slope is flown: in the plant's gear height and ground
effect, the glide path and the flare (:mod:`.guidance`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..aircraft import load_aircraft
from ..aircraft.a310_longitudinal import A310Approach
from ..errors import InvalidInput, TsdesignError
from ..polytope.actuators import POSITION_SUFFIX
from ..sim.blocks import PlantRows, Wind
from ..sim.closed_loop import IntegrationSettings, closed_loop, closed_loop_batch
from ..sim.laws import PDCLaw
from ..sim.loop import ClosedLoop
from ..status import RunStatus
from .air_data import PREMISE_FRAMES, AirRelativePremises
from .benchmark import REQUIREMENTS, touchdown
from .guidance import GlidePath, RunwayPath, north_speed
from .ils import GlideFromDeviation, ILSReceiver
from .protocol import PROTOCOLS
from .turbulence import TURBULENCE_MODELS, Turbulence
from .wind_profile import CALC_START_FACTOR, WIND_PROFILES, CalcBuildUp, WindShear, log_profile_factor

__all__ = ["AutolandDesign", "LandingSettings", "OUTPUTS", "OnGround", "batch_loop", "flight_model", "flight_models",
           "fly_landing", "fly_landings", "refly_landing", "set_up_run"]

# How a campaign's batches are integrated (tsdesign.sim.closed_loop_batch): ROS2, L-stable (the law designed
# with the actuator lags has frozen poles of tens to hundreds of rad/s, where RK4 needs tens of
# substeps per interval), BATCH_STEPS_PER_INTERVAL steps per output interval, checked by one
# halving (and a second one for the runs whose first check fails); a run still not converged is
# flown again by the single-run runtime.  Measured on the first runs of campaign 0 (light
# turbulence): with one step per interval 19 of 32 runs failed the first check (the heading and
# lateral channels, whose tracking errors are a few mrad and tenths of a metre), with two steps 1 of
# 32 and 15 of 250, in the flare and decrab.  Each run's W-matrix is renewed every
# BATCH_JACOBIAN_INTERVAL_S and wherever its actuators' limits change: at 1 s instead of 0.25 s the
# 64 first runs took 0.8x the time with the same checks passed and touchdowns within 1e-3 m/s; at 2 s
# instead of 1 s (with the compiled right-hand side, where the Jacobians' eigenvalues, inverses and
# tiled evaluations had become a quarter of a batch) the 1000 runs of campaign 0 took 0.83x the time,
# every outcome and both violation tables the same, touchdown points within 7.5 cm and sink rates
# within 1.7e-2 m/s (both on run 608, the pitch limit cycle; 1.4e-3 m/s on every other run).
BATCH_METHOD = "ros2"
BATCH_STEPS_PER_INTERVAL = 2
BATCH_REFINEMENTS = 2
BATCH_JACOBIAN_INTERVAL_S = 2.0
# The benchmark's baseline is not stiff (its loop linearised along the approach, landing.linearized: fastest
# pole 16 rad/s, |h lambda| = 0.8 at the output interval, inside RK4's 2.785): its batches are integrated by RK4
# at one step per output interval, with the same step-halving check.  Measured on the protocol's first 200 runs
# (seed 0, batches of 200): 0.040 s per landing instead of ROS2's 0.080, every run converged by both, the same
# outcomes, the benchmark's outputs within 0.05 ft/s (VZTP), 0.9 m (XTP), 0.02 m (YTP) of ROS2's.
BASELINE_BATCH_METHOD = ("rk4", 1)


# the guidance's leads (LandingSettings.lead)
LEADS = ("reference-model", "closed-loop")
ILS_MODELS = ("agard", "calc")  # LandingSettings.ils_model
LAWS = ("ts-lmi", "calc-baseline")  # LandingSettings.law
# LandingSettings.glide_reference: "path", the guidance's glide height from the run's distance, the law reading h
# from the ILS block; "deviation", the glide height as the altimeter's less the ILS deviation (ils.GlideFromDeviation),
# the law reading h from the altimeter
GLIDE_REFERENCES = ("path", "deviation")


MAX_REFINEMENTS = 8  # a landing's step-halving check: at most 2^8 times the first run's steps


@dataclass(frozen=True)
class LandingSettings:
    """The approach flown (recipe ``[landing]``; SI)."""

    start_gear_height_m: float = 300.0
    aim_point_m: float = 300.0
    flare_height_m: float = 12.0
    touchdown_sink_m_s: float = 0.6
    # > 0: each run's flare starts at the height this time constant gives at its ground speed in the 33-ft wind,
    # flare_time_s * (V_g (tan|gamma| + slope) - touchdown_sink_m_s) (run_flare_height_m: every run's exponential
    # flare the same time constant, its initial pitch-up in proportion to its sink rate); 0: every run at
    # flare_height_m
    flare_time_s: float = 0.0
    fade_s: float = 0.0  # the glide path's lead faded in over this time (GlidePath.fade_s; 0: none)
    # the guidance's lead on the commanded vertical rate (GlidePath.lead_s, speed_lead_s): "reference-model"
    # leads h by the reference model's time constant (y_m on the path), "closed-loop" by the frozen closed
    # loop's ramp lag at the run's trim (ramp_lag: the aircraft on the path, and the speed error the descent
    # induces cancelled)
    lead: str = "reference-model"
    # where the law reads its TS premises u, v, w (air_data.PREMISE_FRAMES): "ground-relative", the flight
    # model's body velocities; "air-relative", less the run's mean wind (air data; the polytope's trims are
    # still-air ones, so its box is one of air-relative velocities)
    premises: str = "ground-relative"
    decrab_height_m: float = 6.0  # the 6-DOF approach's heading goes from the crab to the runway axis below it
    # the turbulence (turbulence.TURBULENCE_MODELS), each run seeded: a Dryden intensity, or "calc", the benchmark's
    turbulence: str = "none"
    # deterministic wind steps added to every run's wind, as (t_s, north, east, down) m/s: each a change that stays
    # from t_s on (turbulence.step_series; the benchmark's wind-step case, benchmark.CALC_WIND_STEPS)
    wind_steps: tuple[tuple[float, float, float, float], ...] = ()
    # the mean wind's variation with height (wind_profile.WIND_PROFILES): "constant", the run's mean wind at every
    # height; "log", MIL-F-8785C's logarithmic profile through the run's mean wind at 33 ft; "calc", the
    # benchmark's build-up along the descent (wind_profile.CalcBuildUp)
    wind_profile: str = "constant"
    # the campaign's dispersions (benchmark.DISPERSION_SETS): "campaign", Table 5's laws without its clipping, on
    # the beam; "calc", Table 5 with its clipping, the runway altitude, the approach-speed rule, 30 m below the beam
    dispersions: str = "campaign"
    # parameters fixed in every run of a campaign (benchmark.LIMIT_PARAMETERS: a limit-risk campaign), as pairs
    limits: tuple[tuple[str, float], ...] = ()
    # the "calc" draws' crosswind clipped to +-this (kt): Table 5's 20, or wider (an average risk at that level)
    crosswind_max_kt: float = 20.0
    # the ILS beam noise's standard deviations (localizer, glide slope) in uA: the law then flies from the
    # ILS-derived positions (ils.ILSReceiver); None: from the true positions
    ils_noise_ua: tuple[float, float] | None = None
    ils_filter_s: float = 0.0  # the complementary filter's time constant (ils.complementary_filtered; 0: raw)
    # the ILS noise model with ils_noise_ua: "agard", Gauss-Markov in distance with Annex 10's glide sensitivity;
    # "calc", the benchmark's (ils.ILSReceiver.calc: first order in time, the LOC displacement, 625 uA/deg)
    ils_model: str = "agard"
    # where the glide deviation (and its noise) reaches a TS/LMI law (GLIDE_REFERENCES; docs/decisions/autoland_ils.md):
    # "path", through its state (h from the ILS block); "deviation", through its reference (needs the ILS block)
    glide_reference: str = "path"
    # the evaluation protocol (protocol.PROTOCOLS): "tsdesign", the settings as given; "calc" and "calc-true-states",
    # the benchmark's (protocol.with_protocol sets the fields it implies), the first with its measured-output rule
    protocol: str = "tsdesign"
    # the law flown (LAWS): "ts-lmi", the recipe's TS/LMI design; "calc-baseline", the benchmark's own classical
    # autoland with its published gains (calc_baseline.py; no design)
    law: str = "ts-lmi"
    dt_s: float = 0.05
    extra_time_s: float = 40.0  # flown beyond the nominal time to the aiming point before giving up
    # The convergence check of a landing: step-halved runs agree to 2 % of the peak tracking error, up to
    # five halvings.  Measured on a dispersed run with the EPR on its idle limit: RK4 converges at first
    # order through the actuator limits (differences 0.024, 0.018 of the tracking error at 2x, 4x), so the
    # comparison's 1 % is out of reach there at any affordable step; 2 % is reached at 8x.  Five, not
    # three: run 940 of the 6-DOF campaign (seed 0), whose loop diverges laterally in the last metres, is
    # still moving at 8x (its touchdown 0.2 s later) and agrees within five halvings; the check stops at its first
    # agreement, so a run decided within three halvings is the same run with five.
    check_rtol: float = 0.02
    max_refinements: int = 5

    def __post_init__(self) -> None:
        for k in ("start_gear_height_m", "flare_height_m", "touchdown_sink_m_s", "dt_s", "extra_time_s", "check_rtol"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInput(f"landing.{k} must be a number > 0, got {v!r}")
        if isinstance(self.max_refinements, bool) or not isinstance(self.max_refinements, int) or not (
                1 <= self.max_refinements <= MAX_REFINEMENTS):
            raise InvalidInput(f"landing.max_refinements must be an integer in [1, {MAX_REFINEMENTS}], "
                               f"got {self.max_refinements!r}")
        if not (math.isfinite(self.crosswind_max_kt) and 0.0 < self.crosswind_max_kt <= 60.0):
            raise InvalidInput(f"landing.crosswind_max_kt must be a number in (0, 60] kt, "
                               f"got {self.crosswind_max_kt!r}")
        for k in ("fade_s", "decrab_height_m", "ils_filter_s", "flare_time_s"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise InvalidInput(f"landing.{k} must be a number >= 0, got {v!r}")
        if self.ils_noise_ua is not None and not (
                len(self.ils_noise_ua) == 2 and all(math.isfinite(v) and v >= 0 for v in self.ils_noise_ua)):
            raise InvalidInput(f"landing.ils_noise_ua must be two numbers >= 0 (localizer, glide slope; uA), "
                               f"got {self.ils_noise_ua!r}")
        if self.lead not in LEADS:
            raise InvalidInput(f"landing.lead must be one of {LEADS}, got {self.lead!r}")
        if self.premises not in PREMISE_FRAMES:
            raise InvalidInput(f"landing.premises must be one of {PREMISE_FRAMES}, got {self.premises!r}")
        if self.wind_profile not in WIND_PROFILES:
            raise InvalidInput(f"landing.wind_profile must be one of {WIND_PROFILES}, got {self.wind_profile!r}")
        if self.turbulence not in TURBULENCE_MODELS:
            raise InvalidInput(f"landing.turbulence must be one of {TURBULENCE_MODELS}, got {self.turbulence!r}")
        for step in self.wind_steps:
            if not (len(step) == 4 and all(isinstance(v, (int, float)) and math.isfinite(v) for v in step)
                    and step[0] >= 0.0 and all(abs(v) <= 50.0 for v in step[1:])):
                raise InvalidInput("landing.wind_steps must be (t_s >= 0, north, east, down) with each change "
                                   f"within +-50 m/s, got {step!r}")
        if self.ils_model not in ILS_MODELS:
            raise InvalidInput(f"landing.ils_model must be one of {ILS_MODELS}, got {self.ils_model!r}")
        if self.glide_reference not in GLIDE_REFERENCES:
            raise InvalidInput(f"landing.glide_reference must be one of {GLIDE_REFERENCES}, "
                               f"got {self.glide_reference!r}")
        if self.glide_reference == "deviation" and self.law == "calc-baseline":
            raise InvalidInput("landing.glide_reference = 'deviation' is for a TS/LMI law; the benchmark's baseline "
                               "(landing.law = 'calc-baseline') has its own glide coupler")
        if self.law not in LAWS:
            raise InvalidInput(f"landing.law must be one of {LAWS}, got {self.law!r}")
        if self.protocol not in PROTOCOLS:
            raise InvalidInput(f"landing.protocol must be one of {PROTOCOLS}, got {self.protocol!r}")


# the tracked outputs the guidance of each plant channel commands (GlidePath, RunwayPath)
OUTPUTS = {"longitudinal": ("u", "h"), "runway": ("u", "h", "y", "psi")}


@dataclass(frozen=True)
class AutolandDesign:
    """What a worker needs to fly landings: the law's design and TS model, the
    reference model, the aircraft and the approach (picklable)."""

    design: Any
    ts_model: Any
    reference: Any
    aircraft: str
    settings: LandingSettings
    anti_windup: str = "back-calculation"
    tracking_time_s: float = 1.0
    info: dict[str, Any] = field(default_factory=dict)
    channel: str = "longitudinal"  # the recipe's plant.channel: "longitudinal" or "runway" (module docstring)
    # the recipe's observer ([controller] observer; tsdesign.sim.estimator.Estimator): the law feeds back its
    # estimate of the states it does not measure (docs/observer.md, section 5); None: the law reads its states
    estimator: Any = None

    @property
    def outputs(self) -> list[str]:
        """The tracked outputs the guidance commands."""
        return list(OUTPUTS[self.channel])


def flight_models(aircraft: str, channel: str = "longitudinal") -> Callable[[dict[str, float]], Any]:
    """The flight model of a run's parameters p -> model: the plant's channel's, with the
    run's dispersions (the plant's own ``Channel.for_run``; tsdesign.aircraft.loader).  The
    aircraft file is read here once; each call builds one run's model."""
    ch = load_aircraft(aircraft).channel(channel)
    if ch is None or ch.for_run is None:
        raise InvalidInput(f"aircraft {aircraft!r}: channel {channel!r} has no flight model for landings")
    return lambda p: ch.for_run(aircraft, p)


def flight_model(aircraft: str, p: dict[str, float], channel: str = "longitudinal"):
    """The flight model of one run (:func:`flight_models` for one run)."""
    return flight_models(aircraft, channel)(p)



@dataclass
class _Approach:
    """One run set up: its aircraft, trim on the beam, guidance, offsets, duration, wind."""

    plant: A310Approach
    trim: Any
    guide: GlidePath
    offset: tuple[np.ndarray, np.ndarray]
    t_final_s: float
    wind: np.ndarray  # (north, down) m/s for the plane of symmetry, (north, east, down) for the 6-DOF plant
    field: Turbulence | None = None  # the mean wind plus the run's turbulence (NED), None without turbulence
    sensor: ILSReceiver | None = None  # the ILS-derived positions the law sees, None: the true ones
    premises: AirRelativePremises | None = None  # where the law evaluates its weights (None: the TS model's map)
    shear: WindShear | None = None  # the mean wind's change with height (None: constant with height)
    field_spec: dict[str, Any] | None = None  # the turbulent field still to build (_approach's build_field=False)
    trim_wind: np.ndarray | None = None  # the NED mean wind the start trim flies in

    @property
    def wind_columns(self) -> tuple[int, ...] | None:
        """The components of the NED wind the plant takes (None: all three)."""
        return None if self.wind.size == 3 else (0, 2)

    def wind_block(self) -> Wind:
        """The wind the plant flies: the mean (or the run's field) plus its shear with height."""
        base = self.wind[None] if self.field is None else self.field.with_columns(self.wind_columns)
        return Wind(base, self.shear)


def _approach(bundle: AutolandDesign, params: dict[str, float], *, build_field: bool = True,
              models: Callable[[dict[str, float]], Any] | None = None) -> _Approach:
    """The run's aircraft trimmed on the glide path at the start height (raises
    :class:`~tsdesign.errors.TsdesignError` when it cannot start, e.g. no trim).
    The 6-DOF plant starts in the crab of the run's mean crosswind, on the centreline.
    ``build_field=False``: a turbulent run's field is left to the caller (``field_spec``,
    :meth:`~.turbulence.Turbulence.along_approach`'s keywords; a batch builds its runs' fields at once).
    ``models``: :func:`flight_models` of the bundle (a batch reads the aircraft file once)."""
    s = bundle.settings
    plant = (models or flight_models(bundle.aircraft, bundle.channel))(params)
    names = plant.state_names
    runway = "y" in names  # the lateral axis: crab, localizer, decrab
    gamma = math.radians(params["glide_slope_deg"])
    # NED: a headwind blows from the north; a positive crosswind blows to the east (from the left)
    wind_ned = (-params["headwind_m_s"], params["crosswind_m_s"] if runway else 0.0, 0.0)
    h_index = plant.state_names.index("h")
    slope = float(params.get("runway_slope", 0.0))
    sheared = s.wind_profile == "log"
    build_up = s.wind_profile == "calc"
    # with the log profile the trim flies in the mean wind at its start height (the probe's: about 300 m); with
    # the benchmark's build-up in 1.6 times the along-runway wind at 33 ft and no crosswind
    start = float(log_profile_factor(s.start_gear_height_m)) if sheared else 1.0
    # the run's calibrated approach speed where its dispersions set one (draw_calc), else the plant's default
    speed = ({"calibrated_airspeed_m_s": float(params["approach_speed_m_s"])} if "approach_speed_m_s" in params
             else {})
    trim_wind = (CALC_START_FACTOR * wind_ned[0], 0.0, 0.0) if build_up else tuple(start * w for w in wind_ned)
    probe = plant.trim(flight_path_angle_rad=gamma, gear_height_m=s.start_gear_height_m, wind_ned_m_s=trim_wind,
                       **speed)
    # the c.g. height with the gear on a flat runway (the probe's trim is at x = 0, where the surface is at 0)
    h_td = float(probe.x[h_index] - plant.ground_clearance_m(probe.x))
    beam = float(params["beam_offset_m"])
    if s.dispersions == "calc":
        # [CALC] §3: the gear at the start height, the glide path |beam offset| above it (30 m)
        h0 = float(probe.x[h_index])
        on_beam = h0 - beam
    else:  # on the beam at the probe height, then offset from it
        on_beam = float(probe.x[h_index])
        h0 = on_beam + beam
    # on the beam at the height on_beam (the beam passes h_td + s·x_aim over the aiming point)
    x0 = s.aim_point_m - (on_beam - h_td - slope * s.aim_point_m) / math.tan(-gamma)
    if sheared:
        start = float(log_profile_factor(h0 - slope * x0))
    wind_start = trim_wind if build_up else tuple(start * w for w in wind_ned)
    if runway:
        trim = plant.crab_trim(flight_path_angle_rad=gamma, altitude_m=h0, wind_ned_m_s=wind_start, x_m=x0, **speed)
        lateral = float(params.get("lateral_offset_m", 0.0))
        if lateral:  # [CALC] §3: the start beside the localizer (the dynamics do not depend on y)
            x_start = trim.x.copy()
            x_start[names.index("y")] = lateral
            trim = dataclasses.replace(trim, x=x_start)
        vg = float(north_speed(trim.x))
    else:
        trim = plant.trim(flight_path_angle_rad=gamma, altitude_m=h0, wind_ned_m_s=wind_start, x_m=x0, **speed)
        u0, w0, th0 = (float(trim.x[names.index(k)]) for k in ("u", "w", "theta"))
        vg = u0 * math.cos(th0) + w0 * math.sin(th0)
    values = dict(zip(names, trim.x, strict=True))
    values.update({u + POSITION_SUFFIX: v for u, v in zip(plant.input_names, trim.u, strict=True)})
    offset = ((np.array([values[n] for n in bundle.ts_model.state_names]), trim.u) if bundle.ts_model is not None
              else (trim.x, trim.u))
    wind = np.array(wind_ned) if runway else np.array([wind_ned[0], 0.0])  # the plant's components
    start_above = h0 - slope * x0 - h_td  # the start's gear height (the build-up's H0)
    shear = (WindShear(wind, h_index, names.index("x"), slope) if sheared else
             CalcBuildUp(wind, h_index, names.index("x"), slope, h_td, start_above) if build_up else None)
    # with the build-up the premises read the run's 33-ft mean wind (a scheduling choice the certificate,
    # quadratic in the weights, does not depend on)
    premises = (AirRelativePremises(bundle.ts_model, wind, wind_shear=sheared)
                if s.premises == "air-relative" and bundle.ts_model is not None else None)
    lead, speed_lead = float(-1.0 / bundle.reference.A_m[1, 1]), 0.0
    if s.lead == "closed-loop" and bundle.ts_model is not None:
        lead, speed_lead = closed_loop_lead(bundle, offset[0], premises)
    # the ground speed at the flare: the trim's, in the 33-ft mean wind instead of the start's
    flare_h = run_flare_height_m(s, vg + wind_ned[0] - wind_start[0], gamma, slope)
    path = dict(u_approach_m_s=float(trim.x[names.index("u")]), glide_slope_rad=gamma, aim_point_m=s.aim_point_m,
                touchdown_cg_height_m=h_td, lead_s=lead, speed_lead_s=speed_lead, flare_height_m=flare_h,
                touchdown_sink_m_s=s.touchdown_sink_m_s, fade_s=s.fade_s, runway_slope=slope)
    if sheared:
        # hold the trim's airspeed: the body-x component of the mean wind (W_ref) at the trim's attitude
        theta0, psi0 = float(trim.x[names.index("theta")]), float(trim.x[names.index("psi")]) if runway else 0.0
        path.update(wind_shear=True, shear_start_factor=start,
                    shear_speed_m_s=math.cos(theta0) * (math.cos(psi0) * wind_ned[0] + math.sin(psi0) * wind_ned[1]))
    if build_up:
        theta0 = float(trim.x[names.index("theta")])
        path.update(build_up=True, build_up_start_m=start_above, build_up_north_m_s=wind_ned[0],
                    build_up_east_m_s=wind_ned[1] if runway else 0.0, build_up_cos_theta=math.cos(theta0),
                    build_up_airspeed_m_s=plant.airspeed_m_s(trim.x, np.array(trim_wind) if runway else
                                                             np.array([trim_wind[0], 0.0])) * math.cos(gamma))
    guide = (RunwayPath(crab_rad=float(trim.x[names.index("psi")]), decrab_height_m=s.decrab_height_m,
                        state_names=names, **path) if runway else GlidePath(state_names=names, **path))
    t_final = (s.aim_point_m - x0) / max(vg, 1.0) + s.extra_time_s
    field, field_spec = None, None
    if s.turbulence != "none" or s.wind_steps:
        # the field along the nominal path: the c.g. height above the runway falls at the glide path's rate; the
        # deterministic steps added to it (still air apart from them with turbulence "none")
        field_spec = dict(mean_ned_m_s=np.array(wind_ned), intensity=s.turbulence,
                          seed=int(params.get("disturbance_seed", 0)), duration_s=t_final + s.dt_s, dt_s=s.dt_s,
                          airspeed_m_s=plant.airspeed_m_s(trim.x, start * wind), start_height_m=h0,
                          sink_rate_m_s=vg * math.tan(-gamma), floor_height_m=h_td, steps=s.wind_steps)
        if build_field:
            field, field_spec = Turbulence.along_approach(**field_spec), None
    sensor = None
    geometry = dict(aim_point_m=s.aim_point_m, glide_slope_rad=gamma, touchdown_cg_height_m=h_td,
                    flare_height_m=flare_h, runway_slope=slope, h_index=names.index("h"),
                    x_index=names.index("x"), y_index=names.index("y") if "y" in names else None)
    seed = int(params.get("disturbance_seed", 0))
    if s.glide_reference == "deviation":
        why = glide_reference_problem(s)
        if why is not None:
            raise InvalidInput(why)
        geometry["senses_h"] = False  # the law reads h from the altimeter; the deviation goes to the guidance
    if s.ils_model == "calc":
        sensor = ILSReceiver.calc(seed=seed, duration_s=t_final + s.dt_s, dt_s=s.dt_s,
                                  loc_bias_ua=float(params.get("loc_displacement_uA", 0.0)),
                                  filter_s=s.ils_filter_s, **geometry)
    elif s.ils_noise_ua is not None:
        sensor = ILSReceiver.along_approach(seed=seed, sigma_ua=tuple(s.ils_noise_ua), duration_s=t_final + s.dt_s,
                                            dt_s=s.dt_s, ground_speed_m_s=vg, filter_s=s.ils_filter_s, **geometry)
    return _Approach(plant, trim, guide, offset, t_final, wind, field, sensor, premises, shear, field_spec,
                     np.array(wind_start, dtype=float))


def run_flare_height_m(settings: LandingSettings, ground_speed_m_s: float, glide_slope_rad: float,
                       runway_slope: float = 0.0) -> float:
    """The c.g. height above its touchdown height where a run's flare starts: ``flare_height_m``, or with
    ``flare_time_s`` = τ > 0 the height h_f = τ (V_g (tan|γ| + s) − V_td) at which the exponential flare of
    time constant τ (:meth:`~.guidance.GlidePath.flare_time_constant`: τ = h_f / (V_g (tan|γ| + s) − V_td))
    joins the glide path with a continuous sink rate, at least 1 m (``ground_speed_m_s`` V_g, the runway
    slope s, the touchdown sink V_td).
    Its initial vertical acceleration (V_g tan|γ| − V_td)/τ then grows with the sink rate, not with its
    square as at a fixed height: a heavy aircraft in hot air flies the same flare as a light one in cold
    air, begun higher (docs/a310_benchmark.md)."""
    if settings.flare_time_s <= 0.0:
        return settings.flare_height_m
    rate = ground_speed_m_s * (math.tan(abs(glide_slope_rad)) + runway_slope) - settings.touchdown_sink_m_s
    return max(settings.flare_time_s * rate, 1.0)


def set_up_run(bundle: AutolandDesign, params: dict[str, float]) -> _Approach:
    """One run set up as a landing flies it: its aircraft trimmed at the start, guidance, ILS
    receiver and wind (raises :class:`~tsdesign.errors.TsdesignError` when it cannot start)."""
    return _approach(bundle, params)


def _law(bundle: AutolandDesign, aps: list[_Approach], plant, guide, sensor):
    """The law block of runs ``aps`` (one, or a batch with its stacked ``plant``, ``guide`` and
    ``sensor``): the PDC blend of the bundle's design with each run's offsets and premise map, or
    the benchmark's baseline (:class:`~.calc_baseline.CalcBaselineLaw`)."""
    from .calc_baseline import CalcBaseline, CalcBaselineLaw

    if isinstance(bundle.design, CalcBaseline):
        if bundle.channel != "runway":
            raise InvalidInput("the CALC baseline flies the 6-DOF runway channel")
        return CalcBaselineLaw(plant, np.array([a.trim.x for a in aps]), np.array([a.trim.u for a in aps]),
                               np.array([a.trim_wind for a in aps]), guide, sensor, name=bundle.design.name,
                               flare_holds=bundle.design.flare_holds)
    if len(aps) == 1:
        return PDCLaw(bundle.design, bundle.ts_model, offset=aps[0].offset, name="autoland", premises=aps[0].premises)
    return PDCLaw(bundle.design, bundle.ts_model, offset=(np.array([a.offset[0] for a in aps]),
                                                          np.array([a.offset[1] for a in aps])),
                  name="autoland", premises=None if aps[0].premises is None else  # each run's map, stacked
                  AirRelativePremises(bundle.ts_model, np.array([a.wind for a in aps]),
                                      wind_shear=isinstance(aps[0].shear, WindShear)))


def closed_loop_lead(bundle: AutolandDesign, x_ts: np.ndarray, premises=None) -> tuple[float, float]:
    """(L_hh, L_uh) [s]: the h and u rows of the h column of the frozen closed loop's ramp
    lag (:func:`tsdesign.lmi.analysis.ramp_lag`) at the TS state ``x_ts`` (the run's trim),
    its weights at ``premises(x_ts)`` (None: the TS model's premise map):
    a reference led by L ḣ on a steady descent at ḣ puts h on the path and holds u."""
    from ..lmi import model_reference
    from ..lmi.analysis import ramp_lag

    ts = bundle.ts_model
    aug = model_reference(ts, bundle.reference, outputs=bundle.outputs)
    p = ts.premises(x_ts) if premises is None else premises(x_ts)
    L = ramp_lag(bundle.design, aug, ts.weights(p, outside="clamp"))
    iu, ih = bundle.outputs.index("u"), bundle.outputs.index("h")
    return float(L[ih, ih]), float(L[iu, ih])


def _not_flown(out: dict[str, Any], exc: Exception, t0: float, lateral: bool = False) -> dict[str, Any]:
    out.update(status=f"not flown: {exc}", converged=False, wall_s=time.perf_counter() - t0)
    out.update({r.quantity: math.nan for r in REQUIREMENTS})
    out["verdicts"] = {r.name: (None if r.lateral and not lateral else False) for r in REQUIREMENTS}
    return out


def outside_fraction(ts_model, plant, x: np.ndarray, air_wind: np.ndarray | None = None,
                     wind_shear: bool = False) -> float | None:
    """The share of the output samples ``x`` (plant states, (T, n)) at which a premise of
    ``ts_model`` lies outside its validity box (the law's weights are then clamped to the
    box's edge and its certificate does not cover the flight); None when the premises are
    not plant states.  ``air_wind``: the premises the law reads are air-relative, with
    this mean wind (the plant's components; :class:`~.air_data.AirRelativePremises`; ``wind_shear``:
    with its logarithmic profile)."""
    names = ts_model.premise_states
    if names is None or any(n not in plant.state_names for n in names):
        return None
    x = np.asarray(x, dtype=float)
    if air_wind is not None:
        p = AirRelativePremises(ts_model, np.broadcast_to(air_wind, (x.shape[0], air_wind.size)),
                                plant.state_names, wind_shear=wind_shear)(x)
    else:
        p = x[:, [plant.state_names.index(n) for n in names]]
    return float(np.mean(ts_model.outside(p).any(axis=1)))


def _judged(out: dict[str, Any], res, ap: _Approach, s: LandingSettings, saturated_fraction: float,
            method: str, ts_model=None) -> dict[str, Any]:
    """The outcome, touchdown values and verdicts of a flown run ``res`` (ClosedLoopResult or BatchRun)."""
    out["converged"] = bool(res.integration.get("converged"))
    out["integration"] = method
    out["rhs"] = res.integration.get("rhs", "numpy")
    out["integration_check"] = f"step halving up to {s.max_refinements}x, rtol {s.check_rtol} of the tracking error"
    if "after RK4 did not converge" in str(res.integration.get("method", "")):
        out["integration_check"] += "; RK4 never agreed, LSODA with a tenth of the tolerance per refinement decided"
    if res.status == RunStatus.ENDED and UPSET in (res.message or ""):
        out["status"] = f"{UPSET} ({res.message.split(': ', 1)[0]})"
        out.update({r.quantity: math.nan for r in REQUIREMENTS})
    elif res.status == RunStatus.ENDED:
        out["status"] = "touched down"
        out.update(touchdown(res, ap.plant, (ap.field or ap.wind) if ap.wind.size == 3 else None, ap.shear))
    else:
        out["status"] = f"{res.status}: {res.message}" if res.message else str(res.status)
        out.update({r.quantity: math.nan for r in REQUIREMENTS})
    out["saturated_fraction"] = saturated_fraction  # time with any input on a limit
    out["lead_s"], out["speed_lead_s"] = ap.guide.lead_s, ap.guide.speed_lead_s  # the guidance's leads
    out["outside_fraction"] = (None if ts_model is None else
                               outside_fraction(ts_model, ap.plant, res.x, None if ap.premises is None else ap.wind,
                                                isinstance(ap.shear, WindShear)))
    out["premises"] = s.premises
    out["wind_profile"] = s.wind_profile
    lateral = "y" in ap.plant.state_names
    out["verdicts"] = {r.name: (None if r.lateral and not lateral else
                                (out["status"] == "touched down" and r.met(out[r.quantity])))
                       for r in REQUIREMENTS}
    return out


def _integration(s: LandingSettings) -> IntegrationSettings:
    return IntegrationSettings(rtol=s.check_rtol, max_refinements=s.max_refinements)


def fly_landing(bundle: AutolandDesign, params: dict[str, float], *, keep_trajectory: bool = False,
                metrics: bool = False) -> dict[str, Any]:
    """Fly one landing with ``params`` (a run of :func:`~.benchmark.draw_runs`
    or :func:`~.benchmark.nominal`) by the single-run runtime; returns the
    parameters, the outcome (``status``: "touched down" or why not), the
    touchdown values, each requirement's verdict (None where not evaluated),
    the integration record and, with ``keep_trajectory``, the ClosedLoopResult; with
    ``metrics``, ``flight_metrics`` (:func:`~.flight_quality.flight_metrics`: activity above 2 Hz,
    time on the limits, load factor, oscillation).
    Campaigns fly their batches with :func:`fly_landings` instead."""
    t0 = time.perf_counter()
    s = bundle.settings
    out: dict[str, Any] = {**params}
    try:
        ap = _approach(bundle, params)
        law = _law(bundle, [ap], ap.plant, ap.guide, ap.sensor)
        plant = ap.plant

        ends = OnGround(plant)

        def on_ground(t: float, x: np.ndarray) -> str | None:
            return ends.reason(0) if bool(ends(np.array([t]), np.asarray(x, float)[None])[0]) else None

        res = closed_loop(plant, law, bundle.reference, outputs=bundle.outputs, trim=ap.trim,
                          reference=loop_reference(ap.guide, ap.sensor, s),
                          t_final=ap.t_final_s, dt=s.dt_s, anti_windup=bundle.anti_windup,
                          tracking_time_s=bundle.tracking_time_s, wind=ap.wind_block(), end=on_ground,
                          progress=False, integration=_integration(s), sensor=ap.sensor,
                          evaluation=_single_run_evaluation(bundle), estimator=bundle.estimator)
    except TsdesignError as exc:  # the run could not start (e.g. no trim for these parameters)
        return _not_flown(out, exc, t0, bundle.channel == "runway")
    _judged(out, res, ap, s, res.metrics()["saturated_fraction"], res.integration.get("method", "").split(",")[0],
            bundle.ts_model)
    if metrics:
        from .flight_quality import flight_metrics

        params_of = getattr(getattr(plant, "full", plant), "params", None)
        out["flight_metrics"] = flight_metrics(res, plant.actuators, float(getattr(params_of, "gravity_m_s2", 9.80665)))
    out["wall_s"] = time.perf_counter() - t0
    if keep_trajectory:
        out["trajectory"] = res
    return out


def _single_run_evaluation(bundle: AutolandDesign):
    """How the single-run runtime evaluates the loop: the benchmark's baseline by the compiled kernel
    (:class:`~.compiled.CompiledBaselineLoop`, where it covers the loop); a TS/LMI law by the numpy
    loop's single-state arithmetic (the arithmetic that runtime has always flown)."""
    from .calc_baseline import CalcBaseline
    from .compiled import landing_loop

    return landing_loop if isinstance(bundle.design, CalcBaseline) else None


ON_GROUND = "main gear on the runway"
# A run ends as lost before the ground when its bank passes the upset limit of the Airplane Upset
# Recovery Training Aid (FAA/industry, rev. 2, 2008: bank beyond 45 deg is an upset): below 300 m on
# the approach there is no recovery to a landing, and integrating the departure on would cost minutes.
UPSET_BANK_RAD = math.radians(45.0)
UPSET = "departed: an upset (bank beyond 45 deg) before touchdown"


class OnGround:
    """The landing's end condition (the loop's end block): the runs' main gear on the runway, or
    (a run with a bank angle) an upset before it (:data:`UPSET_BANK_RAD`)."""

    def __init__(self, plant):
        self.plant = plant
        names = tuple(plant.state_names)
        self._phi = names.index("phi") if "phi" in names else None
        self._upset = np.zeros(0, dtype=bool)

    def take(self, idx: np.ndarray) -> OnGround:
        return OnGround(self.plant.take(idx))

    def __call__(self, t: np.ndarray, x: np.ndarray) -> np.ndarray:
        down = self.plant.ground_clearance_m(x) <= 0.0
        if self._phi is None:
            return down
        self._upset = ~down & (np.abs(x[..., self._phi]) > UPSET_BANK_RAD)
        return down | self._upset

    def reason(self, i: int) -> str:
        return UPSET if i < self._upset.size and self._upset[i] else ON_GROUND


def _batch_wind(aps: list[_Approach]):
    """The batch's winds: (R, k) constant means, or the runs' fields (:class:`~.turbulence.Turbulence`)."""
    if all(a.field is None for a in aps):
        return np.array([a.wind for a in aps])
    return Turbulence.of([a.field for a in aps], columns=aps[0].wind_columns)


def _batch_method(bundle: AutolandDesign) -> tuple[str, int]:
    """(method, steps per output interval) of a batch: :data:`BASELINE_BATCH_METHOD` for the
    benchmark's baseline, else ROS2 at :data:`BATCH_STEPS_PER_INTERVAL` (the constants' comments)."""
    from .calc_baseline import CalcBaseline

    if isinstance(bundle.design, CalcBaseline):
        return BASELINE_BATCH_METHOD
    return BATCH_METHOD, BATCH_STEPS_PER_INTERVAL


def batch_loop(bundle: AutolandDesign, aps: list[_Approach]) -> ClosedLoop:
    """The numpy closed loop (:class:`~tsdesign.sim.loop.ClosedLoop`) of the runs ``aps`` as one batch:
    their plants, guidance, ILS receivers, winds and law stacked (a run's turbulence still to build
    is drawn here, the runs' together)."""
    pending = [a for a in aps if a.field_spec is not None]  # the runs' turbulence, drawn together
    for a, f in zip(pending, Turbulence.along_approaches([a.field_spec for a in pending]), strict=True):
        a.field, a.field_spec = f, None
    plant = type(aps[0].plant).stack([a.plant for a in aps])
    shear = None if aps[0].shear is None else type(aps[0].shear).of([a.shear for a in aps])
    guide = type(aps[0].guide).of([a.guide for a in aps])
    sensor = None if aps[0].sensor is None else ILSReceiver.of([a.sensor for a in aps])
    law = _law(bundle, aps, plant, guide, sensor)
    return ClosedLoop(PlantRows(plant), law, bundle.reference, bundle.outputs, np.array([a.trim.x for a in aps]),
                      np.array([a.trim.u for a in aps]), loop_reference(guide, sensor, bundle.settings),
                      wind=Wind(_batch_wind(aps), shear), sensor=sensor,
                      anti_windup=bundle.anti_windup, tracking_time_s=bundle.tracking_time_s, end=OnGround(plant),
                      estimator=bundle.estimator)


def glide_reference_problem(settings: LandingSettings) -> str | None:
    """Why ``settings``' glide reference cannot be flown (one line naming the field), or None:
    "deviation" reads the ILS glide deviation, so it needs the ILS block."""
    if settings.glide_reference == "deviation" and settings.ils_model != "calc" and settings.ils_noise_ua is None:
        return ("field 'landing.glide_reference' = 'deviation' reads the ILS glide deviation: it needs the ILS "
                "block (landing.ils_model = 'calc', the ILS noise fields, or a benchmark protocol)")
    return None


def loop_reference(guide, sensor, settings: LandingSettings):
    """The loop's references block: the guidance ``guide``, or with ``glide_reference = "deviation"``
    its glide height from the ILS receiver's deviation (:class:`~.ils.GlideFromDeviation`)."""
    if settings.glide_reference == "deviation":
        return GlideFromDeviation(guide, sensor)
    return guide


def refly_landing(bundle: AutolandDesign, params: dict[str, float]) -> dict[str, Any]:
    """A run the batched integration did not converge, flown by the single-run runtime
    (:func:`fly_landing`), its record saying so."""
    out = fly_landing(bundle, params)
    out["integration"] += f" (the batched {_batch_method(bundle)[0].upper()} did not converge)"
    return out


def fly_landings(bundle: AutolandDesign, params: list[dict[str, float]], *, refly: bool = True,
                 compiled: bool = True) -> list[dict[str, Any]]:
    """Fly the landings ``params`` as one batch, every array of shape (runs, states)
    (:func:`~tsdesign.sim.closed_loop.closed_loop_batch`: each run's steps and check are its
    own, so a run's result does not depend on the batch); the same records as
    :func:`fly_landing`, in order.  ``wall_s`` is the batch's time shared equally.

    The batch is integrated by :data:`BATCH_METHOD` (ROS2: the recipe's law has frozen
    poles of tens to hundreds of rad/s) with :data:`BATCH_STEPS_PER_INTERVAL` steps per
    output interval; the benchmark's baseline by :data:`BASELINE_BATCH_METHOD`.  A run whose
    batched integration does not converge after :data:`BATCH_REFINEMENTS` halving(s) is flown
    again by the single-run runtime (:func:`fly_landing`: LSODA where the loop is stiff), which
    decides its verdict;
    ``integration`` says which one did (the constants' comment gives the measurement
    behind them).  ``refly=False`` leaves those runs to the caller: their records are the
    run's parameters with ``"refly": True`` (a Dask campaign flies each as its own task,
    :func:`refly_landing`, so that one batch's hard runs do not hold up its worker).  ``compiled``: the
    right-hand side evaluated by :mod:`.compiled` where it covers the loop (the 6-DOF channel; the
    same equations, round-off apart); False: by numpy (:class:`~tsdesign.sim.loop.ClosedLoop`)."""
    from .compiled import landing_loop

    t0 = time.perf_counter()
    s = bundle.settings
    outs: list[dict[str, Any]] = [{**p} for p in params]
    ready: list[tuple[int, _Approach]] = []
    models = None
    for k, p in enumerate(params):
        try:
            models = models or flight_models(bundle.aircraft, bundle.channel)
            ready.append((k, _approach(bundle, p, build_field=False, models=models)))
        except TsdesignError as exc:
            _not_flown(outs[k], exc, t0, bundle.channel == "runway")
    if ready:
        aps = [a for _, a in ready]
        loop = batch_loop(bundle, aps)
        if compiled:
            loop = landing_loop(loop)
        method, per_interval = _batch_method(bundle)
        batch_settings = IntegrationSettings(method="rk4", rtol=s.check_rtol, max_refinements=BATCH_REFINEMENTS,
                                             max_step_s=s.dt_s / per_interval,
                                             jacobian_interval_s=BATCH_JACOBIAN_INTERVAL_S)
        runs = closed_loop_batch(loop, t_final_s=np.array([a.t_final_s for a in aps]), dt=s.dt_s,
                                 integration=batch_settings, method=method)
        for (k, a), res in zip(ready, runs, strict=True):
            if res.status == RunStatus.NOT_CONVERGED:
                if refly:
                    outs[k] = refly_landing(bundle, params[k])
                else:
                    outs[k]["refly"] = True
                continue
            _judged(outs[k], res, a, s, res.saturated_fraction, f"{method} (batched)", bundle.ts_model)
            outs[k]["integration_check"] = (f"step halving up to {BATCH_REFINEMENTS}x, rtol {s.check_rtol} of the "
                                            "tracking error")
    wall = (time.perf_counter() - t0) / max(len(params), 1)
    for o in outs:
        o["wall_s"] = wall
    return outs
