"""The mean wind's logarithmic profile (tsdesign.landing.wind_profile): MIL-F-8785C's form in
its own units, its slope against a finite difference, the flight model's wind at the
aircraft's height, the start trim in the sheared wind, the guidance holding airspeed and the
crab of the local wind (single run = batch), the air-relative premises, the recipe field, and
— slow — a sheared crosswind landing flown batched and singly."""

from __future__ import annotations

import dataclasses
import math
import re
from types import SimpleNamespace

import numpy as np
import pytest

from tsdesign.aircraft.rotations import euler_to_dcm
from tsdesign.landing.air_data import AirRelativePremises
from tsdesign.landing.benchmark import KT_M_S, nominal
from tsdesign.landing.flight import LandingSettings, flight_model
from tsdesign.landing.guidance import RunwayPath
from tsdesign.landing.wind_profile import (
    PROFILE_HEIGHTS_M,
    REFERENCE_HEIGHT_M,
    WindShear,
    log_profile_factor,
)

FT = 0.3048


def test_the_profile_is_mil_f_8785c_in_feet_referenced_at_33_ft():
    """W(h)/W20 = ln(h/0.15 ft)/ln(20 ft/0.15 ft) (Category C) evaluated in feet, divided by its
    value at 33 ft, is the factor computed in metres; held outside 3-1000 ft."""
    h_ft = np.array([3.0, 10.0, 20.0, 33.0, 50.0, 200.0, 1000.0])
    w20 = np.log(h_ft / 0.15) / np.log(20.0 / 0.15)
    np.testing.assert_allclose(log_profile_factor(h_ft * FT), w20 / (np.log(33.0 / 0.15) / np.log(20.0 / 0.15)),
                               rtol=1e-14)
    assert log_profile_factor(REFERENCE_HEIGHT_M) == pytest.approx(1.0, abs=1e-15)
    # 1000 ft is 1.80 W20 (the specification's profile), 1.63 W33
    assert float(np.log(1000.0 / 0.15) / np.log(20.0 / 0.15)) == pytest.approx(1.7995, abs=1e-4)
    lo, hi = PROFILE_HEIGHTS_M
    assert log_profile_factor(0.1) == log_profile_factor(lo) and log_profile_factor(900.0) == log_profile_factor(hi)


def test_the_shear_is_the_profiles_slope_where_it_applies():
    """dW/dh = W_ref / (h ln(h_ref/z0)), against a central difference, and zero where held."""
    w_ref = 8.0
    for h in (2.0, 10.0, 60.0, 250.0):
        d = 1e-4
        fd = w_ref * (log_profile_factor(h + d) - log_profile_factor(h - d)) / (2 * d)
        assert fd == pytest.approx(w_ref / (h * math.log(REFERENCE_HEIGHT_M / (0.15 * FT))), rel=1e-7)
    assert log_profile_factor(0.5) - log_profile_factor(0.4) == 0.0


def test_the_shear_adds_the_profiles_change_at_the_height_above_the_sloped_runway():
    mean = np.array([[-4.0, 7.0, 0.0], [3.0, -2.0, 0.0]])
    shear = WindShear(mean, h_index=9, x_index=11, runway_slope=np.array([0.0, 0.01]))
    x = np.zeros((2, 12))
    x[:, 9], x[:, 11] = (REFERENCE_HEIGHT_M, REFERENCE_HEIGHT_M + 0.01 * 500.0), (-3000.0, 500.0)
    np.testing.assert_allclose(shear.increment(x), 0.0, atol=1e-14)  # both at h_ref above their runway
    x[:, 9] = 150.0
    f = log_profile_factor(150.0 - np.array([0.0, 5.0]))
    np.testing.assert_allclose(shear.increment(x), mean * (f - 1.0)[:, None], rtol=1e-14)
    one = WindShear(mean[1], 9, 11, 0.01)
    np.testing.assert_allclose(shear.take(np.array([1])).increment(x[1:]), one.increment(x[1:])[None, 0], rtol=0)
    np.testing.assert_array_equal(WindShear.of([WindShear(mean[0], 9, 11, 0.0), one]).increment(x),
                                  shear.increment(x))


@pytest.fixture(scope="module")
def runway():
    return flight_model("a310", nominal(), "runway")


def test_the_sheared_plant_flies_the_wind_of_its_height(runway, rng):
    """The loop's wind block with the shear gives the wind W_ref·W(h)/W_ref (+ the gust given) at
    each run's height above its runway, and the plant flies it."""
    from tsdesign.sim import Wind

    mean = np.array([-5.0, 7.5, 0.0])
    tr = runway.crab_trim(flight_path_angle_rad=math.radians(-3.0), altitude_m=120.0, wind_ned_m_s=tuple(mean))
    gust = rng.normal(0.0, 1.0, 3)
    wind = Wind((mean + gust)[None], WindShear(mean, 9, 11, 0.004))
    for h, x_m in ((120.0, -2000.0), (8.0, 100.0), (300.0, -5500.0)):
        x = tr.x.copy()
        x[9], x[11] = h, x_m
        expected = mean * float(log_profile_factor(h - 0.004 * x_m)) + gust
        w = wind.at(np.zeros(1), x[None])
        np.testing.assert_allclose(w[0], expected, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(runway.derivatives(0.0, x, tr.u, w[0]), runway.derivatives(0.0, x, tr.u, expected),
                                   rtol=1e-13, atol=1e-12)
    # without the shear's increment the rates differ (the profile is flown, not ignored)
    x = tr.x.copy()
    x[9] = 300.0
    w = Wind(mean[None], WindShear(mean, 9, 11, 0.0)).at(np.zeros(1), x[None])[0]
    assert np.max(np.abs(runway.derivatives(0.0, x, tr.u, w) - runway.derivatives(0.0, x, tr.u, mean))) > 0.05


def _bundle_of(settings: LandingSettings):
    ts = SimpleNamespace(state_names=("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "h", "y"),
                         premise_states=("u", "w", "h"))
    reference = SimpleNamespace(A_m=np.diag([-0.2, -0.2, -0.2, -0.5]))
    return SimpleNamespace(settings=settings, aircraft="a310", channel="runway", ts_model=ts, reference=reference)


@pytest.mark.parametrize("slope", [0.0, 0.006])
def test_a_sheared_run_starts_trimmed_in_the_wind_of_its_start_height(slope):
    """The run's start (flight._approach): a steady state of the sheared flight model — no
    acceleration, no drift off the centreline — in the crab of the crosswind at that height."""
    from tsdesign.landing.flight import _approach

    params = nominal(crosswind_m_s=15.0 * KT_M_S, headwind_m_s=5.0, runway_slope=slope)
    settings = LandingSettings(wind_profile="log", lead="reference-model")
    ap = _approach(_bundle_of(settings), params)
    w = ap.wind_block().at(np.zeros(1), ap.trim.x[None])[0]
    d = ap.plant.derivatives(0.0, ap.trim.x, ap.trim.u, w)
    assert np.max(np.abs(d[:9])) < 1e-8 and abs(d[10]) < 1e-8
    start = float(log_profile_factor(ap.trim.x[9] - slope * ap.trim.x[11]))
    assert start > 1.55
    flat = _approach(_bundle_of(LandingSettings(lead="reference-model")), params)
    # the crab of the wind at the start height: sin ψ scales with it (the airspeed is the same)
    assert math.sin(ap.trim.x[8]) == pytest.approx(math.sin(flat.trim.x[8]) * start, rel=2e-3)
    assert ap.guide.wind_shear and ap.guide.shear_start_factor == pytest.approx(start, rel=1e-12)


def test_the_guidance_holds_the_trims_airspeed_and_the_local_crab(rng):
    """At the trim's attitude, r_u − (R W(h))_x is the same at every height (the airspeed held);
    the crab's sine follows the crosswind's profile; the batch gives the single runs' numbers."""
    mean = np.array([-6.0, 7.7, 0.0])
    theta, psi, h0 = 0.05, -0.16, 310.0
    f0 = float(log_profile_factor(h0))
    R = euler_to_dcm(0.0, theta, psi)  # R_{b->v} row by row; the body-x row of R_{v->b} is (r11, r21, r31)
    r1 = (R[0], R[3], R[6])
    k = math.cos(theta) * (math.cos(psi) * mean[0] + math.sin(psi) * mean[1])
    assert k == pytest.approx(r1[0] * mean[0] + r1[1] * mean[1], rel=1e-14)
    p = RunwayPath(u_approach_m_s=66.0, glide_slope_rad=math.radians(-3.0), aim_point_m=300.0,
                   touchdown_cg_height_m=5.8, lead_s=5.0, crab_rad=psi, decrab_height_m=20.0,
                   wind_shear=True, shear_start_factor=f0, shear_speed_m_s=k)
    for h in (h0, 150.0, 40.0):
        x = np.zeros(12)
        x[[0, 2, 7, 8, 9, 11]] = 66.0, 3.0, theta, psi, h, -(h - 5.8) / math.tan(math.radians(3.0)) + 300.0
        r = p(0.0, x)
        f = float(log_profile_factor(h))
        air = r[0] - (r1[0] * mean[0] + r1[1] * mean[1]) * f
        assert air == pytest.approx(66.0 - (r1[0] * mean[0] + r1[1] * mean[1]) * f0, abs=1e-12)
        assert math.sin(r[3]) == pytest.approx(math.sin(psi) * f / f0, rel=1e-12)
    paths = [dataclasses.replace(p, crab_rad=float(c), wind_shear=bool(s), shear_start_factor=float(f),
                                 shear_speed_m_s=float(kk))
             for c, s, f, kk in zip(rng.uniform(-0.2, 0.2, 12), rng.integers(0, 2, 12), rng.uniform(1.5, 1.63, 12),
                                    rng.uniform(-8, 8, 12), strict=True)]
    X = np.zeros((12, 12))
    X[:, 0], X[:, 7], X[:, 9], X[:, 11] = 66.0, 0.05, rng.uniform(2, 300, 12), rng.uniform(-5000, 300, 12)
    t = rng.uniform(0, 60, 12)
    one = np.array([q(tt, xx) for q, tt, xx in zip(paths, t, X, strict=True)])
    np.testing.assert_allclose(RunwayPath.of(paths)(t, X), one, rtol=1e-13, atol=1e-13)


def test_sheared_air_relative_premises_read_the_wind_at_the_height():
    names = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "h", "y")
    ts = SimpleNamespace(state_names=names, premise_states=("u", "w", "h"))
    rng = np.random.default_rng(2)
    X = np.zeros((4, 11))
    X[:, 0], X[:, 2], X[:, 7], X[:, 8] = 68.0, 4.0, rng.uniform(0, 0.1, 4), rng.uniform(-0.2, 0.2, 4)
    X[:, 9] = (REFERENCE_HEIGHT_M, 40.0, 200.0, 300.0)
    wind = np.array([-6.0, 5.0, 0.0])
    got = AirRelativePremises(ts, wind, wind_shear=True)(X)
    for i in range(4):
        local = AirRelativePremises(ts, wind * float(log_profile_factor(X[i, 9])))(X[i])
        np.testing.assert_allclose(got[i], local, rtol=1e-14)
    np.testing.assert_allclose(got[0], AirRelativePremises(ts, wind)(X[0]), rtol=1e-14)
    assert abs(got[3, 0] - AirRelativePremises(ts, wind)(X[3])[0]) > 2.0
    batch = AirRelativePremises(ts, np.tile(wind, (4, 1)), wind_shear=True)
    np.testing.assert_array_equal(batch.take(np.array([2, 3]))(X[2:]), got[2:])


def test_a_bad_wind_profile_is_refused_in_the_recipe_and_the_settings(tmp_path):
    from pathlib import Path

    from tsdesign.errors import InvalidInput, ModelDefinitionError
    from tsdesign.recipe import load_recipe

    text = (Path(__file__).resolve().parents[1] / "synthesis" / "a310_autoland.toml").read_text()
    path = tmp_path / "bad.toml"
    assert 'wind_profile = "log"' in text
    path.write_text(text.replace('wind_profile = "log"', 'wind_profile = "power"', 1))
    with pytest.raises(ModelDefinitionError, match=re.escape("field 'landing.wind_profile' must be one of "
                                                             "('constant', 'log', 'calc'), got 'power'")):
        load_recipe(path)
    with pytest.raises(InvalidInput, match="landing.wind_profile"):
        LandingSettings(wind_profile="1/7 power")


@pytest.mark.slow
def test_a_sheared_crosswind_landing_is_decided_alike_batched_and_singly():
    """The 6-DOF recipe's law from 60 m in 15 kt of crosswind at 33 ft (still air otherwise):
    with the log profile the batched ROS2 and the single-run runtime, both converged, give
    the same touchdown to within their checks' tolerance, and every requirement is met; the
    touchdown sideslip is smaller than in the constant wind, the crosswind at the c.g.'s
    touchdown height being 0.87 of the one at 33 ft."""
    from pathlib import Path

    from tsdesign.autoland import design_autoland
    from tsdesign.landing.flight import fly_landing, fly_landings

    bundle, _ = design_autoland(Path(__file__).resolve().parents[1] / "synthesis" / "a310_autoland.toml",
                                progress=False)
    settings = dataclasses.replace(bundle.settings, start_gear_height_m=60.0, extra_time_s=20.0, turbulence="none")
    params = nominal(crosswind_m_s=15.0 * KT_M_S)
    out = {}
    for profile in ("constant", "log"):
        b = dataclasses.replace(bundle, settings=dataclasses.replace(settings, wind_profile=profile))
        out[profile] = fly_landing(b, params)
        if profile == "log":
            batched = fly_landings(b, [params])[0]
    single = out["log"]
    for r in (single, batched):
        assert r["status"] == "touched down" and r["converged"] and all(r["verdicts"].values()), r
        assert r["wind_profile"] == "log"
    assert "batched" in batched["integration"]
    assert batched["touchdown_x_m"] == pytest.approx(single["touchdown_x_m"], abs=3.0)
    assert batched["sink_rate_m_s"] == pytest.approx(single["sink_rate_m_s"], abs=0.05)
    assert batched["sideslip_rad"] == pytest.approx(single["sideslip_rad"], abs=math.radians(0.2))
    assert out["constant"]["converged"] and out["constant"]["sideslip_rad"] < 0 and single["sideslip_rad"] < 0
    assert abs(single["sideslip_rad"]) < abs(out["constant"]["sideslip_rad"]) - math.radians(0.3)
