"""The flight qualities read off a landing (tsdesign.landing.flight_quality) on signals whose
answers are known, and the load factor of a flown landing against the plant's specific force."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from tsdesign.landing.flight_quality import high_frequency_share, normal_load_factor, reversals


def test_the_power_above_2_hz_is_the_two_tones_split():
    dt = 0.05
    t = np.arange(0.0, 120.0, dt)
    for a_low, a_high in ((1.0, 0.0), (1.0, 0.5), (0.2, 1.0)):
        x = a_low * np.sin(2 * np.pi * 0.5 * t) + a_high * np.sin(2 * np.pi * 4.0 * t) + 0.01 * t  # a trend too
        expected = a_high**2 / (a_low**2 + a_high**2)
        assert high_frequency_share(x, dt) == pytest.approx(expected, abs=0.01)
    assert high_frequency_share(np.full(t.size, 0.3), dt) == 0.0


def test_reversals_count_a_sines_swings_and_ignore_small_ones():
    t = np.arange(0.0, 60.0, 0.05)
    q = math.radians(3.0) * np.sin(2 * np.pi * 0.25 * t)  # 0.25 Hz: 30 reversals a minute, swing 6 deg/s
    per_min, swing = reversals(q, t)
    assert per_min == pytest.approx(30.0, abs=1.5) and math.degrees(swing) == pytest.approx(6.0, rel=0.01)
    small = math.radians(0.3) * np.sin(2 * np.pi * 0.25 * t)
    assert reversals(small, t)[0] == 0.0


def test_the_load_factor_of_a_steady_pull_up_and_of_level_flight():
    t = np.arange(0.0, 10.0, 0.05)
    g, u, q = 9.81, 70.0, 0.05  # a steady pull-up at q with w constant: n_z = 1 + q u / g at theta = 0
    x = np.zeros((t.size, 6))
    x[:, 0], x[:, 4] = u, q
    res = SimpleNamespace(t=t, x=x, state_names=("u", "v", "w", "p", "q", "theta"))
    np.testing.assert_allclose(normal_load_factor(res, g), 1.0 + q * u / g, rtol=1e-12)
    x[:, 4] = 0.0
    x[:, 5] = 0.1  # level, pitched up, w steady: cos(theta)
    np.testing.assert_allclose(normal_load_factor(res, g), math.cos(0.1), rtol=1e-12)


@pytest.mark.slow
def test_a_landings_load_factor_is_the_plants_specific_force():
    """The baseline's nominal landing (still air, no ILS noise): n_z from the recorded states against
    −(F_z / m)/g of the flight model's own derivative at the same samples, away from touchdown."""
    import dataclasses

    from tsdesign.autoland import _design
    from tsdesign.landing.benchmark import nominal
    from tsdesign.landing.flight import fly_landing

    bundle, *_ = _design("a310_calc_baseline", progress=False)
    bundle = dataclasses.replace(bundle, settings=dataclasses.replace(bundle.settings, turbulence="none",
                                                                      ils_model="agard", ils_noise_ua=None))
    out = fly_landing(bundle, nominal(), keep_trajectory=True, metrics=True)
    res = out["trajectory"]
    from tsdesign.landing.flight import set_up_run

    ap = set_up_run(bundle, nominal())
    names = list(res.state_names)
    g = ap.plant.full.params.gravity_m_s2
    i = np.arange(5, res.t.size - 40)
    xd = np.array([ap.plant.derivatives(0.0, res.x[k], res.u[k], np.zeros(3)) for k in i])
    u, v, p, q = (res.x[i, names.index(k)] for k in ("u", "v", "p", "q"))
    phi, theta = res.x[i, names.index("phi")], res.x[i, names.index("theta")]
    exact = np.cos(phi) * np.cos(theta) - (xd[:, 2] + p * v - q * u) / g
    assert np.max(np.abs(normal_load_factor(res, g)[i] - exact)) < 0.01
    m = out["flight_metrics"]
    assert m["peak_load_factor_g"] == pytest.approx(float(np.max(normal_load_factor(res, g))))
    assert set(m["inputs"]) == {"epr", "da", "de", "dr"} and 0.9 < m["least_load_factor_g"] < 1.1
