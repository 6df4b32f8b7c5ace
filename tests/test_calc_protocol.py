"""The benchmark's protocol (tsdesign.landing.protocol) and its parts — the benchmark's turbulence,
ILS noise and mean-wind build-up — its measured-output rule, the closed loop of a law with states
of its own, and the benchmark's baseline autoland (tsdesign.landing.calc_baseline).  Each part is
checked against what defines it: the sampled statistics of its stated spectrum, the calibration it
states, eq. (2) of the build-up at its ends, an independent integration of a linear loop, and
the trim (where every deviation the baseline reads is zero)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tsdesign.aircraft.actuators import ActuatorSet, ActuatorSpec
from tsdesign.aircraft.base import Trim
from tsdesign.errors import InvalidInput, ModelDefinitionError
from tsdesign.landing.benchmark import KT_M_S, draw_runs, nominal
from tsdesign.landing.flight import LandingSettings
from tsdesign.landing.ils import CALC_GLIDE_UA_PER_DEG, ILSReceiver
from tsdesign.landing.protocol import PROTOCOLS, protocol_gaps, unmeasured_signals, with_protocol
from tsdesign.landing.turbulence import CALC_SIGMA_W_M_S, CALC_TIME_CONSTANTS_S, calc_series
from tsdesign.landing.wind_profile import CALC_START_FACTOR, CalcBuildUp, build_up_fraction
from tsdesign.lmi import ReferenceModel
from tsdesign.sim import closed_loop
from tsdesign.sim.loop import DynamicLaw
from tsdesign.sim.references import Command, RampSequence


def test_the_protocol_sets_what_the_benchmark_does_and_says_what_is_left_out():
    s = with_protocol(LandingSettings(), "calc")
    assert (s.dispersions, s.turbulence, s.wind_profile, s.ils_model, s.protocol) == ("calc",) * 5
    assert s.ils_noise_ua == (2.5, 10.0)
    soft = with_protocol(LandingSettings(), "calc-true-states")
    assert any("measured-output rule is not applied" in g for g in protocol_gaps(soft))
    assert not any("measured-output" in g for g in protocol_gaps(s))
    assert protocol_gaps(s) == []  # the wind-step cases are flown (autoland.nominal_cases), the rest is set
    assert len(protocol_gaps(soft)) == 1
    assert "ILS-derived h, y" in protocol_gaps(soft)[0]
    deviation = dataclasses.replace(soft, glide_reference="deviation")  # h from the altimeter, dZ through r_h
    assert "h from the altimeter" in protocol_gaps(deviation)[0] and "ILS-derived h" not in protocol_gaps(deviation)[0]
    assert len(protocol_gaps(LandingSettings())) == 6  # every part missing, and the wind steps
    with pytest.raises(InvalidInput, match="protocol must be one of"):
        with_protocol(LandingSettings(), "benchmark")
    assert set(PROTOCOLS) == {"tsdesign", "calc", "calc-true-states"}


def test_the_measured_output_rule_names_every_unmeasured_signal():
    states = ["u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "h", "y", "de_position", "dr_position"]
    s = dataclasses.replace(with_protocol(LandingSettings(), "calc"), premises="air-relative")
    out = unmeasured_signals(states, s)
    assert any(line.startswith("de_position, dr_position") for line in out)
    assert any("mean wind" in line for line in out) and any(line.startswith("x ") for line in out)
    assert not any(line.startswith(("u ", "v ", "h ", "y ")) for line in out)  # computable from measured outputs
    assert any(line.startswith("alpha_dot") for line in unmeasured_signals(["alpha_dot"], s, guidance_reads=()))


def test_with_the_glide_height_from_the_deviation_the_guidance_reads_no_distance(tmp_path):
    """landing.glide_reference = "deviation": the guidance's glide height is the altimeter's less the
    deviation (ils.GlideFromDeviation), so the rule no longer lists x; the measured recipe (observer,
    ground-relative premises) is admitted under protocol "calc" with nothing unmeasured; the mode
    needs the ILS block (refused before any design, naming the field) and is refused beside the
    benchmark's baseline."""
    from tsdesign.autoland import landing_settings, law_states
    from tsdesign.recipe import load_recipe

    s = with_protocol(LandingSettings(glide_reference="deviation"), "calc")
    states = ["u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "h", "y"]
    assert unmeasured_signals(states, s) == []
    assert any(line.startswith("x ") for line in unmeasured_signals(states, with_protocol(LandingSettings(), "calc")))
    rec = load_recipe("a310_autoland_measured")
    got = landing_settings(rec)
    assert (got.protocol, got.glide_reference, got.premises) == ("calc", "deviation", "ground-relative")
    assert unmeasured_signals(law_states(rec), got) == []
    text = rec.path.read_text().replace('protocol = "calc"', 'protocol = "tsdesign"', 1)
    bare = tmp_path / "bare.toml"
    bare.write_text(text)
    with pytest.raises(ModelDefinitionError, match="'landing.glide_reference' = 'deviation' reads the ILS glide"):
        landing_settings(load_recipe(bare))
    with pytest.raises(InvalidInput, match="the benchmark's baseline .* has its own glide coupler"):
        LandingSettings(glide_reference="deviation", law="calc-baseline")
    with pytest.raises(InvalidInput, match="landing.glide_reference must be one of"):
        LandingSettings(glide_reference="beam")


def test_the_benchmarks_turbulence_has_its_variances_and_time_constants():
    """Stationary first-order samples: the standard deviations 0.15 |W33| and 0.77 m/s, and the lag
    correlations e^{-k dt / tau} of the stated time constants."""
    w33 = np.array([-6.0, 8.0, 0.0])  # |W33| = 10 m/s
    dt = 0.05
    x = calc_series(w33, seed=11, duration_s=40000.0, dt_s=dt)
    assert np.std(x, axis=0) == pytest.approx([1.5, 1.5, CALC_SIGMA_W_M_S], rel=0.03)
    for j, tau in enumerate(CALC_TIME_CONSTANTS_S):
        lag = max(1, round(0.5 * tau / dt))
        rho = np.corrcoef(x[:-lag, j], x[lag:, j])[0, 1]
        assert rho == pytest.approx(math.exp(-lag * dt / tau), abs=0.02)


def _receiver(**kw):
    geometry = dict(aim_point_m=300.0, glide_slope_rad=math.radians(-3.0), touchdown_cg_height_m=5.0,
                    flare_height_m=15.0, h_index=0, x_index=1, y_index=2)
    return ILSReceiver.calc(seed=3, duration_s=4000.0, dt_s=0.05, **geometry, **kw)


def test_the_benchmarks_ils_noise_bias_and_calibration():
    rx = _receiver(loc_bias_ua=4.0)
    n = rx.noise_ua[0]
    assert np.mean(n[:, 0]) == pytest.approx(4.0, abs=0.3) and np.std(n[:, 0]) == pytest.approx(2.5, rel=0.08)
    assert np.mean(n[:, 1]) == pytest.approx(0.0, abs=1.2) and np.std(n[:, 1]) == pytest.approx(10.0, rel=0.08)
    # 1 deg above the glide path reads 625 uA (the noise at that instant taken off)
    d = 3000.0
    gamma = math.radians(3.0)
    h = 5.0 + 300.0 * 0.0 + d * math.tan(gamma + math.radians(1.0))
    x = np.array([[h, 300.0 - d, 0.0]])
    _, i_g = rx.currents_ua(np.zeros(1), x)
    assert float(i_g[0] - rx.noise_at(np.zeros(1))[0, 1]) == pytest.approx(CALC_GLIDE_UA_PER_DEG, rel=1e-9)
    with pytest.raises(InvalidInput, match="LOC displacement"):
        _receiver(loc_bias_ua=math.nan)


def test_the_mean_wind_builds_up_as_eq_2_says():
    """At the start the along-runway wind is 1.6 W_X33 and no crosswind; from 15 m of gear height
    both are their 33-ft values; in between s = ((H - H0)/(H0 - 15))^2."""
    w33 = np.array([-7.0, 4.0, 0.0])
    b = CalcBuildUp(w33, h_index=0, x_index=1, runway_slope=0.0, touchdown_cg_height_m=5.0, start_m=300.0)
    states = np.array([[305.0, -5000.0], [20.0, 0.0], [10.0, 100.0], [162.5, -2000.0]])
    w = w33 + b.increment(states)
    assert w[0] == pytest.approx([CALC_START_FACTOR * -7.0, 0.0, 0.0])
    assert w[1] == pytest.approx(w33) and w[2] == pytest.approx(w33)
    s = ((157.5 - 300.0) / 285.0) ** 2
    assert w[3] == pytest.approx([-7.0 * (1.6 - 0.6 * s), 4.0 * s, 0.0])
    assert float(build_up_fraction(15.0, 300.0)) == 1.0


class _LaggedLinear:
    """ẋ = A x + B δ with one first-order actuator δ̇ = (u − δ)/τ (no limits)."""

    def __init__(self):
        self.A = np.array([[-0.3, 1.0], [-2.0, -0.8]])
        self.B = np.array([[0.0], [1.5]])
        self.state_names, self.input_names = ("x1", "x2"), ("u1",)
        self.actuators = ActuatorSet((ActuatorSpec("u1", 0.2, -1e9, 1e9, 1e9, False),))

    def derivatives(self, t, x, u):
        return x @ self.A.T + u @ self.B.T


@dataclasses.dataclass
class _PI(DynamicLaw):
    """u = −k_p (x1 − 1) − k_i ∫(x1 − 1): a law with one state of its own."""

    kp: float = 0.8
    ki: float = 0.5
    name: str = "PI"
    controller_states = 1
    controller_state_names = ("int_e",)
    state_names = ()
    premise_names = ()

    def take(self, idx):
        return self

    def initial(self, x_trim, u_trim):
        return np.zeros((np.atleast_2d(x_trim).shape[0], 1))

    def evaluate(self, t, x, x_seen, xdot, wind, xc, r):
        e = x_seen[:, :1] - 1.0
        return -self.kp * e - self.ki * xc, e


def test_a_law_with_states_of_its_own_flies_the_loop_an_independent_integration_gives():
    plant = _LaggedLinear()
    ref = ReferenceModel(-0.5 * np.eye(1), 0.5 * np.eye(1), np.eye(1))
    trim = Trim(np.zeros(2), np.zeros(1), 0.0, plant.state_names, plant.input_names, {})
    res = closed_loop(plant, _PI(), ref, outputs=["x1"], trim=trim, reference=RampSequence([0.0], [Command(0, 0, 0)]),
                      t_final=8.0, dt=0.01, anti_windup="none")
    assert res.completed

    def f(t, z):  # [x1, x2, delta, int_e]
        x, d, i = z[:2], z[2], z[3]
        u = -0.8 * (x[0] - 1.0) - 0.5 * i
        return [*(plant.A @ x + plant.B[:, 0] * d), (u - d) / 0.2, x[0] - 1.0]

    sol = solve_ivp(f, (0.0, 8.0), np.zeros(4), t_eval=res.t, rtol=1e-11, atol=1e-12)
    assert np.max(np.abs(res.x - sol.y[:2].T)) < 1e-5
    assert np.max(np.abs(res.u_command[:, 0] - (-0.8 * (sol.y[0] - 1.0) - 0.5 * sol.y[3]))) < 1e-5


@pytest.fixture(scope="module")
def baseline_bundle():
    from tsdesign.autoland import _design

    bundle, *_ = _design("a310_calc_baseline", progress=False)
    return bundle


def _baseline_law(bundle, params):
    from tsdesign.landing.flight import _approach, _law

    ap = _approach(bundle, params)
    return ap, _law(bundle, [ap], ap.plant, ap.guide, ap.sensor)


def test_the_baseline_at_its_trim_commands_the_trim_and_holds_its_states(baseline_bundle):
    """At the start trim every deviation the baseline reads is zero (its load factors from the
    flight model's specific force included): it commands the trim and its states do not move."""
    bundle = dataclasses.replace(baseline_bundle, settings=dataclasses.replace(
        baseline_bundle.settings, protocol="tsdesign", turbulence="none", wind_profile="constant", ils_model="agard",
        ils_noise_ua=None))
    for p in (nominal(), nominal(crosswind_m_s=12.0 * KT_M_S, headwind_m_s=8.0)):
        ap, law = _baseline_law(bundle, p)
        x, u = ap.trim.x[None], ap.trim.u[None]
        w = ap.wind[None]
        xdot = ap.plant.derivatives(0.0, ap.trim.x, ap.trim.u, ap.wind)[None]
        u_cmd, dxc = law.evaluate(np.zeros(1), x, x, xdot, w, np.zeros((1, 6)), None)
        assert np.max(np.abs(u_cmd - u)) < 1e-6
        assert np.max(np.abs(dxc)) < 1e-5


def test_the_baselines_lateral_load_factor_has_the_sign_of_the_sideslip(baseline_bundle):
    """N_y enters the benchmark's lateral loop with the sign that makes it a sideslip suppressor on
    the model (CY_beta < 0): in a sideslip from the right (beta > 0) the law reads N_y > 0."""
    ap, law = _baseline_law(baseline_bundle, nominal())
    x = ap.trim.x.copy()
    names = ap.plant.state_names
    x[names.index("v")] += 3.0  # beta > 0
    assert ap.plant.sideslip_rad(x, np.zeros(3)) > 0
    xdot = ap.plant.derivatives(0.0, x, ap.trim.u, np.zeros(3))
    ny = -((xdot[1] + x[5] * x[0] - x[3] * x[2]) / 9.81 - math.sin(x[6]) * math.cos(x[7]))
    assert ny > 0


@pytest.mark.slow
def test_the_baseline_lands_in_still_air_and_captures_the_benchmarks_start(baseline_bundle):
    """Still air, the benchmark's start 30 m below the glide path and 20 m right of the localizer:
    it touches down inside the runway's requirement box (converged integration)."""
    from tsdesign.landing.flight import fly_landing

    bundle = dataclasses.replace(baseline_bundle, settings=dataclasses.replace(
        baseline_bundle.settings, turbulence="none", ils_model="agard", ils_noise_ua=None))
    p = dict(draw_runs(1, 0, dispersions="calc")[0], headwind_m_s=0.0, crosswind_m_s=0.0)
    out = fly_landing(bundle, p)
    assert out["status"] == "touched down" and out["converged"]
    assert 0.0 < out["xtp_m"] < 915.0 and abs(out["ytp_m"]) < 5.0 and abs(out["phi_deg"]) < 5.0


def test_a_protocol_in_the_recipe_may_not_be_contradicted(tmp_path):
    from tsdesign.recipe import load_recipe

    text = (load_recipe("a310_calc_baseline").path.read_text()
            .replace('protocol = "calc"', 'protocol = "calc"\nturbulence = "light"'))
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ModelDefinitionError, match="contradicts 'landing.protocol'"):
        load_recipe(path)


def test_the_crosswind_search_stops_at_the_first_level_that_misses_table_6(monkeypatch):
    """Campaigns whose gear sink rate grows with the crosswind: the capability is the last level
    before the first miss, and the levels above it are not flown."""
    import tsdesign.landing.campaign as campaign
    from tsdesign.landing.crosswind import crosswind_capability, meets_table6
    from tsdesign.landing.flight import AutolandDesign

    flown = []

    def fake(bundle, runs, seed, **kw):
        s = bundle.settings
        k = dict(s.limits).get("crosswind_kt", s.crosswind_max_kt)
        flown.append((k, "limit" if s.limits else "average"))
        rng = np.random.default_rng(int(k))
        v = rng.normal(2.0 + 0.25 * k, 0.5, runs)  # P(VZTP > 10) crosses 1e-6 between 20 and 25 kt
        return {"runs": [{"status": "touched down", "htp60_m": 12.0, "xtp_m": 400.0, "vztp_ft_s": float(x),
                          "ytp_m": 0.0, "phi_deg": 0.0, "sstp_deg": 0.0} for x in v], "wall_s": 0.0}

    monkeypatch.setattr(campaign, "run_campaign", fake)
    bundle = AutolandDesign(None, None, None, "a310", with_protocol(LandingSettings(), "calc"), channel="runway")
    res = crosswind_capability(bundle, runs=400, seed=0, levels=(10, 15, 20, 25, 30))
    assert res["crosswind_capability_kt"] == 20.0
    assert [lv["crosswind_kt"] for lv in res["levels"]] == [10.0, 15.0, 20.0, 25.0]
    assert (30.0, "average") not in flown and (25.0, "limit") in flown
    ok, missed = meets_table6(res["levels"][-1]["average"]["calc_risks"], "average")
    assert not ok and missed == ["VZTP > 10 ft/s"]
    assert meets_table6(res["levels"][-1]["limit"]["calc_risks"], "limit") == (True, [])
    with pytest.raises(InvalidInput, match="'calc' dispersions"):
        crosswind_capability(dataclasses.replace(bundle, settings=LandingSettings()), runs=10, seed=0)


def test_without_noise_the_receivers_deviations_are_the_true_ones():
    """ILSReceiver.deviations_m (what the baseline reads): with the noise removed, ΔY is y and ΔZ the
    height above the glide path at the aircraft's distance, h − h_gs(x)."""
    rx = dataclasses.replace(_receiver(loc_bias_ua=0.0), noise_ua=np.zeros_like(_receiver().noise_ua))
    x = np.array([[5.0 + 3000.0 * math.tan(math.radians(3.0)) + 12.0, 300.0 - 3000.0, -7.5],
                  [5.0 + 800.0 * math.tan(math.radians(3.0)) - 4.0, 300.0 - 800.0, 3.0]])
    dy, dz = rx.deviations_m(np.zeros(2), x)
    assert dy == pytest.approx([-7.5, 3.0], abs=1e-9) and dz == pytest.approx([12.0, -4.0], abs=1e-9)
    assert rx(np.zeros(2), x)[:, 2] == pytest.approx(dy, abs=1e-12)


def test_the_wind_steps_change_the_wind_the_plant_flies_exactly_at_their_times(baseline_bundle):
    """[CALC] §3's wind-step case: the wind block the plant reads is the run's own wind (its
    build-up, its turbulence) plus the steps that have occurred, exact up to each step's time and
    completed one sample interval later; in the batch's field as in the single run's."""
    from tsdesign.landing.benchmark import CALC_WIND_STEPS, calc_case
    from tsdesign.landing.flight import _approach
    from tsdesign.landing.turbulence import Turbulence, step_series

    s = step_series(CALC_WIND_STEPS, duration_s=80.0, dt_s=0.05)
    assert s.shape == (1601, 3)
    assert np.array_equal(s[600], [0.0, 0.0, 0.0]) and np.array_equal(s[601], [-8.0, 0.0, 0.0])
    assert np.array_equal(s[1001], [-8.0, 5.0, 0.0]) and np.array_equal(s[1401], [-8.0, 5.0, 1.0])
    p = calc_case(headwind_m_s=6.0, crosswind_m_s=4.0, disturbance_seed=5)
    for turbulence in ("none", "calc"):
        settings = dataclasses.replace(baseline_bundle.settings, turbulence=turbulence)
        plain = _approach(dataclasses.replace(baseline_bundle, settings=settings), p)
        stepped = _approach(dataclasses.replace(baseline_bundle, settings=dataclasses.replace(
            settings, wind_steps=CALC_WIND_STEPS)), p)
        spec = _approach(dataclasses.replace(baseline_bundle, settings=dataclasses.replace(
            settings, wind_steps=CALC_WIND_STEPS)), p, build_field=False).field_spec
        batch = Turbulence.along_approaches([spec, spec])[1]
        x = np.tile(plain.trim.x, (7, 1))
        x[:, plain.plant.state_names.index("h")] -= np.linspace(0.0, 250.0, 7)  # the build-up moves on
        t = np.array([29.99, 30.0, 30.05, 49.99, 50.05, 69.99, 70.05])
        expected = np.array([[0, 0, 0], [0, 0, 0], [-8, 0, 0], [-8, 0, 0], [-8, 5, 0], [-8, 5, 0], [-8, 5, 1]])
        base = plain.wind_block()
        w0 = base.at(t, x) if plain.field is not None else np.array([base.at(t[i:i + 1], x[i:i + 1])[0]
                                                                      for i in range(7)])
        np.testing.assert_allclose(stepped.wind_block().at(t, x) - w0, expected, atol=1e-12)
        np.testing.assert_allclose(batch.take(np.zeros(7, dtype=int))(t) - Turbulence.of([plain.field or
                                   Turbulence.along_approach(**{**spec, "steps": ()})]).take(
                                   np.zeros(7, dtype=int))(t), expected, atol=1e-12)
    with pytest.raises(InvalidInput, match="wind_steps"):
        LandingSettings(wind_steps=((-1.0, 0.0, 0.0, 0.0),))
    with pytest.raises(InvalidInput, match="wind_steps"):
        LandingSettings(wind_steps=((10.0, float("nan"), 0.0, 0.0),))
