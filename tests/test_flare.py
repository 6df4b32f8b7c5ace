"""The flare scaled with the run's ground speed (landing.flare_time_s, flight.run_flare_height_m):
every run's exponential flare has the time constant asked for, joins the glide path with a
continuous commanded sink rate, and the ILS receiver blends to the altimeter at the same height."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tsdesign.errors import InvalidInput
from tsdesign.landing.benchmark import nominal
from tsdesign.landing.flight import LandingSettings, run_flare_height_m, set_up_run
from tsdesign.landing.guidance import north_speed


@pytest.fixture(scope="module")
def baseline_bundle():
    from tsdesign.autoland import _design

    bundle, *_ = _design("a310_calc_baseline", progress=False)
    return bundle


def _commanded_rate(guide, above: float, vg: float) -> float:
    """dr_h/dt of the guidance at gear-height ``above`` (x = 0, t late: no fade) without the lead:
    the glide path's -V_g tan|γ| above the flare, the exponential flare's rate below it."""
    h = above + float(np.asarray(guide.touchdown_cg_height_m).ravel()[0])
    led, unled = dataclasses.replace(guide, lead_s=1.0), dataclasses.replace(guide, lead_s=0.0)
    return float(np.asarray(led.references(1e6, h, 0.0, vg)[1]).ravel()[0]
                 - np.asarray(unled.references(1e6, h, 0.0, vg)[1]).ravel()[0])


def test_each_runs_flare_has_the_time_constant_asked_for(baseline_bundle):
    tau = 9.5
    bundle = dataclasses.replace(baseline_bundle, settings=dataclasses.replace(baseline_bundle.settings,
                                                                               flare_time_s=tau))
    heights = []
    for changes in ({"mass_kg": 125e3, "runway_temperature_degC": -20.0, "headwind_m_s": 10.0},
                    {"mass_kg": 175e3, "runway_temperature_degC": 40.0, "headwind_m_s": 0.0}):
        ap = set_up_run(bundle, nominal(**changes))
        g = ap.guide
        hf = float(np.asarray(g.flare_height_m).ravel()[0])
        heights.append(hf)
        # the trim's ground speed less the start wind's change to the 33-ft wind (here no build-up: the same)
        vg = float(north_speed(ap.trim.x)) + float(ap.wind[0] - ap.trim_wind[0])
        assert float(np.asarray(g.flare_time_constant(vg)).ravel()[0]) == pytest.approx(tau, rel=1e-12)
        # the commanded sink rate is continuous where the flare takes over from the glide path
        above_rate = _commanded_rate(g, hf + 1e-4, vg)
        below_rate = _commanded_rate(g, hf - 1e-4, vg)
        assert above_rate == pytest.approx(-vg * math.tan(-float(np.asarray(g.glide_slope_rad).ravel()[0])),
                                           rel=1e-9)
        assert below_rate == pytest.approx(above_rate, abs=1e-4 / tau * 2)
        # the ILS receiver's blend to the altimeter starts at the same height
        assert ap.sensor is None or float(np.asarray(ap.sensor.flare_height_m).ravel()[0]) == hf
    # the faster approach (heavy, hot, no headwind) flares higher, in proportion to its sink rate
    assert heights[1] > heights[0] * 1.3


def test_without_flare_time_every_run_flares_at_the_recipes_height(baseline_bundle):
    s = baseline_bundle.settings
    assert s.flare_time_s == 0.0
    ap = set_up_run(baseline_bundle, nominal(mass_kg=175e3))
    assert float(np.asarray(ap.guide.flare_height_m).ravel()[0]) == s.flare_height_m
    assert run_flare_height_m(dataclasses.replace(s, flare_time_s=5.0), 60.0, math.radians(-3.0)) == \
        pytest.approx(5.0 * (60.0 * math.tan(math.radians(3.0)) - s.touchdown_sink_m_s), rel=1e-12)
    # at a ground speed whose glide sink is below the touchdown sink the flare still starts 1 m up
    assert run_flare_height_m(dataclasses.replace(s, flare_time_s=5.0), 5.0, math.radians(-3.0)) == 1.0


def test_a_negative_flare_time_is_refused_naming_the_field():
    with pytest.raises(InvalidInput, match="flare_time_s"):
        LandingSettings(flare_time_s=-1.0)
