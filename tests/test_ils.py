"""ILS deviations (tsdesign.landing.ils) and the runtimes' sensor hook: the receiver's
geometry and sensitivities against their definitions, the identity without noise, the
first-order effect of noise, the radio-altimeter blend, the batch row for row, and a
closed loop whose law sees a biased state against the augmented LTI closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsdesign.landing.ils import GLIDE_SLOPE_SENSITIVITY_UA, LOCALIZER_FULL_SCALE_UA, ILSReceiver

GEOMETRY = dict(aim_point_m=300.0, glide_slope_rad=math.radians(-3.0), touchdown_cg_height_m=4.5,
                flare_height_m=12.0, h_index=9, x_index=11, y_index=10)


def _receiver(sigma=(0.0, 0.0), seed=3, **changes):
    return ILSReceiver.along_approach(seed=seed, sigma_ua=sigma, duration_s=120.0, dt_s=0.05, ground_speed_m_s=66.0,
                                      **{**GEOMETRY, **changes})


def _state(h, y, x):
    s = np.zeros(12)
    s[9], s[10], s[11] = h, y, x
    return s


def test_the_currents_follow_the_beam_geometry_and_sensitivities():
    r = _receiver()
    gam = math.radians(3.0)
    # on the glide path and the centreline: no deviation
    on = _state(4.5 + 2000.0 * math.tan(gam), 0.0, 300.0 - 2000.0)
    np.testing.assert_allclose(r.currents_ua(0.0, on), (0.0, 0.0), atol=1e-9)
    # full scale of the localizer at 105 m from the centreline at the threshold
    assert float(r.currents_ua(0.0, _state(60.0, 105.0, 0.0))[0]) == pytest.approx(LOCALIZER_FULL_SCALE_UA)
    assert float(r.currents_ua(0.0, _state(60.0, -105.0, 0.0))[0]) == pytest.approx(-LOCALIZER_FULL_SCALE_UA)
    # 75 uA at 0.12 gamma above the path (the elevation seen from the aiming point)
    d = 2500.0
    above = _state(4.5 + d * math.tan(1.12 * gam), 0.0, 300.0 - d)
    assert float(r.currents_ua(0.0, above)[1]) == pytest.approx(GLIDE_SLOPE_SENSITIVITY_UA)


def test_without_noise_the_autoland_sees_the_true_positions(rng):
    r = _receiver()
    X = np.zeros((200, 12))
    X[:, 9] = rng.uniform(2.0, 320.0, 200)
    X[:, 10] = rng.uniform(-60.0, 60.0, 200)
    X[:, 11] = rng.uniform(-6500.0, 800.0, 200)
    np.testing.assert_allclose(r(7.0, X), X, rtol=1e-12, atol=1e-9)


def test_noise_moves_the_sensed_positions_by_distance_times_angle():
    """To first order y_seen − y = (x_L − x) n_L / S_L and, above twice the flare height,
    h_seen − h = (x_aim − x) n_G / S_G / cos²θ; below the flare height h is the true one."""
    r = _receiver(sigma=(2.5, 10.0))
    t = 30.0
    n_l, n_g = r.noise_at(t)
    for x, h in ((-4000.0, 4.5 + 4300.0 * math.tan(math.radians(3.0))), (-1000.0, 4.5 + 1300 * 0.0524)):
        s = _state(h, 0.0, x)
        seen = r(t, s)
        dy = (3300.0 - x) * n_l / r.localizer_sensitivity_ua_per_rad
        assert seen[10] == pytest.approx(dy, rel=1e-3)
        theta = math.atan2(h - 4.5, 300.0 - x)
        dh = (300.0 - x) * n_g / r.glide_slope_sensitivity_ua_per_rad / math.cos(theta) ** 2
        assert seen[9] - h == pytest.approx(dh, rel=2e-2)
    low = _state(4.5 + 11.0, 0.5, 100.0)  # inside the flare: the radio altimeter's height
    assert r(t, low)[9] == low[9] and r(t, low)[10] != low[10]
    mid = _state(4.5 + 18.0, 0.0, 300.0 - 18.0 / 0.0524)  # halfway through the blend: half the glide slope's error
    full = ILSReceiver(**{**r.__dict__, "flare_height_m": 1.0})
    assert r(t, mid)[9] - mid[9] == pytest.approx(0.5 * (full(t, mid)[9] - mid[9]), rel=1e-9)
    # the noise has the asked size and its own stream
    long = ILSReceiver.along_approach(seed=4, sigma_ua=(2.5, 10.0), duration_s=4000.0, dt_s=0.05,
                                      ground_speed_m_s=66.0, **GEOMETRY)
    np.testing.assert_allclose(long.noise_ua[0].std(axis=0), (2.5, 10.0), rtol=0.1)
    assert not np.allclose(_receiver(sigma=(2.5, 10.0), seed=5).noise_ua, r.noise_ua)
    with pytest.raises(ValueError, match="two standard deviations"):
        _receiver(sigma=(-1.0, 2.0))


def test_the_batch_receiver_is_each_runs_row_for_row(rng):
    a = _receiver(sigma=(2.5, 10.0), seed=1)
    b = ILSReceiver.along_approach(seed=2, sigma_ua=(5.0, 5.0), duration_s=30.0, dt_s=0.05, ground_speed_m_s=60.0,
                                   **{**GEOMETRY, "glide_slope_rad": math.radians(-2.9), "touchdown_cg_height_m": 5.0})
    both = ILSReceiver.of([a, b])
    X = np.stack([_state(150.0, 3.0, -2500.0), _state(40.0, -2.0, -400.0)])
    for t in (0.0, 12.34, 29.99, 80.0):
        got = both(np.array([t, t]), X)
        np.testing.assert_array_equal(got, np.stack([a(t, X[0]), b(t, X[1])]))
    np.testing.assert_array_equal(both.take(np.array([1]))(np.array([5.0]), X[1:]), b(5.0, X[1])[None])


def test_the_law_sees_the_sensed_state_in_both_runtimes():
    """A sensor reporting x + c: the single-run loop is the augmented LTI closed loop driven by
    the offset as well, ξ̇ = A_cl ξ + B_cl r + B̄_u K_1 c + [0; 0; c_y], and the batch with the
    same sensor flies the same run."""
    from scipy.integrate import solve_ivp
    from test_closed_loop import REF, _plant_and_design, _trim

    from tsdesign.sim import ClosedLoop, PDCLaw, PlantRows, closed_loop, closed_loop_batch
    from tsdesign.sim.references import Command, RampSequence

    plant, ts, aug, d = _plant_and_design()
    c = np.array([0.3, -0.2, 0.1])

    class Biased:
        time_varying = False

        def take(self, idx):
            return self

        def __call__(self, t, x):
            return x + c

    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0), Command(0.0, 1, -0.5)])
    res = closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=5.0, dt=0.005,
                      anti_windup=False, sensor=Biased())
    Acl, Bcl, _, _ = aug.closed_loop(0, d.K[0], d.N[0])
    K1 = aug.partition(d.K[0])[0]
    drive = Bcl[:, :aug.n_r] @ np.array([1.0, -0.5]) + aug.Bu[0] @ (K1 @ c)
    drive[aug.n + aug.n_m:] += c[:2]
    sol = solve_ivp(lambda t, xi: Acl @ xi + drive, (0, 5.0), np.zeros(aug.n_a), t_eval=res.t, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(np.hstack([res.x, res.x_m, res.e_i]), sol.y.T, atol=1e-6 * np.abs(sol.y).max())
    # the law holds the sensed output on the reference: the true one settles c below it
    assert np.abs(res.x[-1, :2] + c[:2] - res.x_m[-1]).max() < 0.05

    class Refs:
        def take(self, idx):
            return self

        def __call__(self, t, x):
            return np.array([ref(float(tt)) for tt in t])

    class Plants:
        state_names, input_names, actuators = plant.state_names, plant.input_names, plant.actuators

        def take(self, idx):
            return self

        def derivatives(self, t, x, u, wind=None):
            return x @ plant.A.T + u @ plant.B.T

    loop = ClosedLoop(PlantRows(Plants()), PDCLaw(d, ts, offset=(np.zeros((1, 3)), np.zeros((1, 2)))), REF,
                      ["x1", "x2"], np.zeros((1, 3)), np.zeros((1, 2)), Refs(), sensor=Biased(), anti_windup="none")
    from tsdesign.sim import IntegrationSettings

    settings = IntegrationSettings(method="rk4", rtol=1e-3)
    one = closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=5.0, dt=0.02,
                      anti_windup="none", sensor=Biased(), integration=settings)
    batch = closed_loop_batch(loop, t_final_s=5.0, dt=0.02, integration=settings)
    np.testing.assert_allclose(batch[0].x, one.x, rtol=1e-9, atol=1e-11)


def test_the_complementary_filter_is_a_first_order_lag_of_the_interpolated_noise(rng):
    """Against scipy.signal.lsim, which integrates 1/(1 + τs) exactly for an input linear
    between samples; τ = 0 leaves the noise alone."""
    from scipy.signal import lsim

    from tsdesign.landing.ils import complementary_filtered

    t = np.arange(400) * 0.05
    n = np.cumsum(rng.standard_normal(400)) * 0.3
    y = complementary_filtered(n, 0.05, 2.0)
    _, ref, _ = lsim(([1.0], [2.0, 1.0]), n, t, X0=[n[0] * 2.0])  # the state of 1/(2s + 1) with y0 = n0
    np.testing.assert_allclose(y, ref, rtol=1e-9, atol=1e-9)
    assert complementary_filtered(n, 0.05, 0.0) is not None and np.array_equal(complementary_filtered(n, 0.05, 0.0), n)
    filtered = ILSReceiver.along_approach(seed=4, sigma_ua=(2.5, 10.0), duration_s=2000.0, dt_s=0.05,
                                          ground_speed_m_s=66.0, filter_s=5.0, **GEOMETRY)
    # the filter passes the slow part: variance T_n / (T_n + tau) of the raw noise's (first-order noise, T_n = L/V)
    T_n = np.array([130.0, 85.0]) / 66.0
    np.testing.assert_allclose(filtered.noise_ua[0].std(axis=0), np.array([2.5, 10.0]) * np.sqrt(T_n / (T_n + 5.0)),
                               rtol=0.15)


def test_the_glide_height_from_the_deviation_is_the_altimeters_less_the_sensed_deviation(rng):
    """landing.glide_reference = "deviation" (ils.GlideFromDeviation): the receiver passes h unchanged
    (the law reads the altimeter) and still senses y; on the glide path the guidance's r_h is
    h − ΔZ_sensed plus the path's own lead, with the same noise the sensed h carried in the other
    mode (h_seen − h there = h_path − r_h here, wherever the blend is full); in the flare r_h is the
    path's; a batch is each run's row for row and keeps the mode."""
    import dataclasses

    from tsdesign.landing.guidance import GlidePath
    from tsdesign.landing.ils import GlideFromDeviation

    sensed = _receiver(sigma=(2.5, 10.0), seed=4)
    alt = dataclasses.replace(sensed, senses_h=False)
    names = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "h", "y", "x")
    path = GlidePath(u_approach_m_s=66.0, glide_slope_rad=math.radians(-3.0), aim_point_m=300.0,
                     touchdown_cg_height_m=4.5, lead_s=5.0, flare_height_m=12.0, state_names=names)
    X = np.zeros((60, 12))
    X[:, 0], X[:, 7] = 66.0, 0.02
    X[:, 11] = rng.uniform(-6000.0, 200.0, 60)
    X[:, 9] = 4.5 + (300.0 - X[:, 11]) * math.tan(math.radians(3.0)) + rng.uniform(-20.0, 20.0, 60)
    X[:, 9] = np.maximum(X[:, 9], 5.0)
    X[:, 10] = rng.uniform(-30.0, 30.0, 60)
    t = rng.uniform(0.0, 100.0, 60)
    seen = alt(t, X)
    np.testing.assert_array_equal(seen[:, 9], X[:, 9])
    np.testing.assert_array_equal(seen[:, 10], sensed(t, X)[:, 10])
    ref = GlideFromDeviation(path, alt)
    r, r0 = ref(t, seen), path(t, seen)
    dz = alt.deviations_m(t, seen)[1]
    on = X[:, 9] - 4.5 > 12.0
    assert on.sum() > 20 and (~on).sum() > 0
    np.testing.assert_allclose(r[on, 1], X[on, 9] - dz[on] + (r0[on, 1] - path.path_height(X[on, 11])),
                               rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(r[~on, 1], r0[~on, 1])
    np.testing.assert_array_equal(r[:, 0], r0[:, 0])
    full = X[:, 9] - 4.5 >= 24.0  # the sensed h's blend is 1 above twice the flare height
    np.testing.assert_allclose((path(t, X)[:, 1] - r[:, 1])[full], (sensed(t, X)[:, 9] - X[:, 9])[full],
                               rtol=1e-9, atol=1e-9)
    both = ILSReceiver.of([alt, alt])
    assert both.senses_h is False
    with pytest.raises(Exception, match="share senses_h"):
        ILSReceiver.of([alt, sensed])
    two = GlideFromDeviation(GlidePath.of([path, path]), both).take(np.array([1]))
    np.testing.assert_array_equal(two(t[:1], seen[:1]), ref(t[:1], seen[:1]))
