"""The 6-DOF landing (plant channel "runway"): the runway-frame model against the
12-state model it rewrites and against the plane-of-symmetry model, its mirror
symmetry, the crab trim, the localizer/decrab guidance (single run and batch),
the 6-DOF touchdown values against the model's own derivatives, per-input effort
weights, the gain-scheduled baseline's grid and report section (the 15 kt
crosswind landing of synthesis/a310_autoland.toml meeting every requirement is
checked by the end-to-end test of ``tsdesign landing`` in tests/test_landing.py)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from conftest import random_euler_states, random_inputs

from tsdesign.aircraft.a310_longitudinal import A310Approach
from tsdesign.aircraft.a310_runway import A310Runway, A310RunwayApproach, crab_angle_rad
from tsdesign.landing.benchmark import KT_M_S, REQUIREMENTS, nominal
from tsdesign.landing.guidance import RunwayPath, north_speed


def _runway_state(X12):
    """The runway-frame state (…, y, h … x) of 12-state Euler states: h = −z."""
    return np.concatenate([X12[:, :9], -X12[:, 11:12], X12[:, 10:11], X12[:, 9:10]], axis=1)


def test_the_runway_frame_model_is_the_12_state_model_rewritten(euler_model, rng):
    X = random_euler_states(rng, 30)
    U = random_inputs(rng, 30)
    W = rng.uniform(-8, 8, (30, 3))
    plant = A310RunwayApproach(euler_model)
    d12 = euler_model.derivatives(0.0, X, U, W)
    d = plant.derivatives(0.0, _runway_state(X), U, W)
    np.testing.assert_allclose(d, _runway_state(d12), rtol=1e-12, atol=1e-12)
    # the design model is the same without x
    np.testing.assert_allclose(A310Runway(euler_model).derivatives(0.0, _runway_state(X)[:, :11], U, W), d[:, :11],
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(plant.ground_clearance_m(_runway_state(X)), euler_model.ground_clearance_m(X),
                               rtol=1e-12)
    with pytest.raises(ValueError, match="north, east, down"):
        plant.derivatives(0.0, _runway_state(X)[0], U[0], np.zeros(2))


def test_in_the_plane_of_symmetry_it_is_the_longitudinal_approach_model(euler_model, rng):
    n = 20
    lon = np.column_stack([rng.uniform(55, 75, n), rng.uniform(2, 10, n), rng.uniform(-0.1, 0.1, n),
                           rng.uniform(-0.1, 0.2, n), rng.uniform(1, 300, n), rng.uniform(-5e3, 500, n)])
    u_lon = np.column_stack([rng.uniform(0.95, 1.6, n), rng.uniform(-0.3, 0.2, n)])
    wind = np.column_stack([rng.uniform(-8, 2, n), rng.uniform(-2, 2, n)])  # (north, down)
    full = np.zeros((n, 12))
    full[:, [0, 2, 4, 7, 9, 11]] = lon  # u w q theta h x; v p r phi psi y = 0
    u4 = np.column_stack([u_lon[:, 0], np.zeros(n), u_lon[:, 1], np.zeros(n)])
    w3 = np.column_stack([wind[:, 0], np.zeros(n), wind[:, 1]])
    d = A310RunwayApproach(euler_model).derivatives(0.0, full, u4, w3)
    d_lon = A310Approach(euler_model).derivatives(0.0, lon, u_lon, wind)
    np.testing.assert_allclose(d[:, [0, 2, 4, 7, 9, 11]], d_lon, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d[:, [1, 3, 5, 6, 8, 10]], 0.0, atol=1e-9)  # no lateral motion arises


def test_the_aircraft_is_mirror_symmetric(euler_model, rng):
    """Mirroring the lateral variables (v, p, r, φ, ψ, y, aileron, rudder, east wind) mirrors the derivatives."""
    plant = A310RunwayApproach(euler_model)
    X = _runway_state(random_euler_states(rng, 25))
    U = random_inputs(rng, 25)
    W = rng.uniform(-8, 8, (25, 3))
    lat = [1, 3, 5, 6, 8, 10]
    Xm, Um, Wm = X.copy(), U.copy(), W.copy()
    Xm[:, lat] *= -1
    Um[:, [1, 3]] *= -1
    Wm[:, 1] *= -1
    d, dm = plant.derivatives(0.0, X, U, W), plant.derivatives(0.0, Xm, Um, Wm)
    sign = np.ones(12)
    sign[lat] = -1
    np.testing.assert_allclose(dm, d * sign, rtol=1e-9, atol=1e-9)


def test_the_crab_trim_flies_the_runway_axis_with_no_sideslip(euler_model):
    plant = A310RunwayApproach(euler_model)
    gamma = math.radians(-3.0)
    wind = np.array([-4.0, 15.0 * KT_M_S, 0.0])
    tr = plant.crab_trim(flight_path_angle_rad=gamma, altitude_m=200.0, wind_ned_m_s=wind, x_m=-3000.0)
    d = plant.derivatives(0.0, tr.x, tr.u, wind)
    assert tr.residual < 1e-9 and np.max(np.abs(d[:9])) < 1e-9
    assert abs(d[10]) < 1e-9                     # no drift off the centreline: ẏ = 0
    X12 = np.concatenate([tr.x[:9], [tr.x[11], tr.x[10], -tr.x[9]]])
    air = euler_model.air_data(X12, wind)
    still = euler_model.trim(flight_path_angle_rad=gamma, altitude_m=200.0)
    assert abs(float(air["beta"])) < 1e-12
    assert float(air["Va"]) == pytest.approx(float(np.linalg.norm(still.x[:3])), rel=1e-12)
    # the heading turns into the wind (from the left: nose left), by asin(W_E / (V_a cos γ))
    va = float(air["Va"])
    assert tr.x[8] == pytest.approx(-math.asin(wind[1] / (va * math.cos(gamma))), rel=1e-12) and tr.x[8] < 0
    assert crab_angle_rad(va, gamma, 0.0) == 0.0
    assert d[9] == pytest.approx(va * math.sin(gamma), rel=1e-9)  # γ is the air-path angle (still vertical air)
    with pytest.raises(ValueError, match="crosswind"):
        crab_angle_rad(50.0, 0.0, 60.0)


def _paths(rng, n):
    return [RunwayPath(u_approach_m_s=float(u), glide_slope_rad=math.radians(float(gs)), aim_point_m=300.0,
                       touchdown_cg_height_m=float(td), lead_s=5.0, flare_height_m=12.0, touchdown_sink_m_s=0.6,
                       crab_rad=float(c), decrab_height_m=float(dh), runway_slope=float(rs), speed_lead_s=float(sl))
            for u, gs, td, c, dh, rs, sl in zip(rng.uniform(60, 75, n), rng.uniform(-3.3, -2.7, n),
                                                rng.uniform(4, 7, n), rng.uniform(-0.15, 0.15, n),
                                                rng.choice([0.0, 20.0], n), rng.normal(0.0, 0.01, n),
                                                rng.uniform(-1.0, 0.5, n), strict=True)]


def test_the_decrab_ramps_the_heading_reference_and_the_batch_agrees(rng):
    from tsdesign.landing import GlidePath

    p = RunwayPath(u_approach_m_s=66.0, glide_slope_rad=math.radians(-3.0), aim_point_m=300.0,
                   touchdown_cg_height_m=5.8, lead_s=5.0, crab_rad=-0.1, decrab_height_m=20.0)
    g = GlidePath(u_approach_m_s=66.0, glide_slope_rad=math.radians(-3.0), aim_point_m=300.0,
                  touchdown_cg_height_m=5.8, lead_s=5.0)
    for h, share in ((100.0, 1.0), (25.8, 1.0), (20.8, 0.5), (15.8, 0.0), (6.0, 0.0)):
        x = np.zeros(12)
        x[[0, 2, 7, 9, 11]] = 66.0, 3.0, 0.05, h, -400.0
        r = p(3.0, x)
        assert r[3] == pytest.approx(-0.1 * share) and r[2] == 0.0
        # wings level on the axis: the height reference is the plane-of-symmetry guidance's
        assert r[1] == pytest.approx(g(3.0, np.array([66.0, 3.0, 0.0, 0.05, h, -400.0]))[1], rel=1e-12)
    with pytest.raises(ValueError, match="decrab_height_m"):
        RunwayPath(u_approach_m_s=66.0, glide_slope_rad=-0.05, aim_point_m=300.0, touchdown_cg_height_m=5.8,
                   lead_s=5.0, decrab_height_m=-1.0)
    paths = _paths(rng, 40)
    X = np.zeros((40, 12))
    X[:, :3] = np.column_stack([rng.uniform(60, 75, 40), rng.uniform(-5, 5, 40), rng.uniform(0, 8, 40)])
    X[:, 6:9] = rng.uniform(-0.2, 0.2, (40, 3))
    X[:, 9], X[:, 11] = rng.uniform(0, 40, 40), rng.uniform(-800, 200, 40)
    t = rng.uniform(0, 30, 40)
    one = np.array([q(tt, xx) for q, tt, xx in zip(paths, t, X, strict=True)])
    batch = RunwayPath.of(paths)
    np.testing.assert_allclose(batch(t, X), one, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(batch.take(np.array([4, 9]))(t[[4, 9]], X[[4, 9]]), one[[4, 9]], rtol=1e-12)


def test_6dof_touchdown_values_come_from_the_models_own_rates(euler_model, rng):
    """Sink rate = −ḣ of the plant's derivatives; β = the model's air data; y, φ, ψ interpolated."""
    from types import SimpleNamespace

    from tsdesign.landing.benchmark import touchdown
    from tsdesign.landing.touchdown import sink_rate_of

    plant = A310RunwayApproach(euler_model)
    X = _runway_state(random_euler_states(rng, 10, va=(60, 75), angle=0.2))
    U = random_inputs(rng, 10)
    d = plant.derivatives(0.0, X, U)
    np.testing.assert_allclose(sink_rate_of(X, plant.state_names), -d[:, 9], rtol=1e-12)
    np.testing.assert_allclose(north_speed(X), d[:, 11], rtol=1e-12)
    # two samples straddling the runway: the gear goes from +0.2 to -0.2 m
    x0 = X[0].copy()
    x0[9] += 0.2 - float(plant.ground_clearance_m(x0))
    x1 = x0.copy()
    x1[9] -= 0.4
    x1[10] += 1.0
    wind = np.array([-3.0, 4.0, 0.0])
    td = touchdown(SimpleNamespace(x=np.array([x0, x1]), t=np.array([10.0, 10.2])), plant, wind)
    mid = 0.5 * (x0 + x1)
    assert td["touchdown_t_s"] == pytest.approx(10.1) and td["lateral_deviation_m"] == pytest.approx(mid[10])
    X12 = np.concatenate([mid[:9], [mid[11], mid[10], -mid[9]]])
    assert td["sideslip_rad"] == pytest.approx(float(euler_model.air_data(X12, wind)["beta"]), rel=1e-12)
    assert td["bank_rad"] == pytest.approx(mid[6]) and td["heading_rad"] == pytest.approx(mid[8])


def test_input_weights_price_each_input_in_the_performance_output():
    from tsdesign.lmi.reference import ReferenceModel, model_reference
    from tsdesign.polytope import GridWeights, TSModel

    rng = np.random.default_rng(0)
    ts = TSModel(rng.normal(size=(2, 3, 3)), rng.normal(size=(2, 3, 2)),
                 [GridWeights("a", np.array([-1.0, 1.0]), np.eye(2))], ("a", "b", "c"), ("u1", "u2"),
                 premise_states=("a",))
    ref = ReferenceModel(A_m=-np.eye(1), B_m=np.eye(1), C_m=np.eye(1))
    plain = model_reference(ts, ref, outputs=["a"], effort_weight=10.0)
    weighted = model_reference(ts, ref, outputs=["a"], effort_weight=10.0, input_weights=[1.0, 0.1])
    np.testing.assert_array_equal(plain.Dzu[1:], 10.0 * np.eye(2))
    np.testing.assert_allclose(weighted.Dzu[1:], np.diag([10.0, 1.0]))
    np.testing.assert_array_equal(weighted.Cz, plain.Cz)
    with pytest.raises(ValueError, match="input_weights must be 2 numbers"):
        model_reference(ts, ref, outputs=["a"], effort_weight=10.0, input_weights=[1.0, 0.0])


def test_requirement_usage_ranks_the_runs_closest_to_a_limit():
    from tsdesign.report.landing import requirement_usage, worst_runs

    every = {r.name: True for r in REQUIREMENTS}
    base = {"status": "touched down", "converged": True, "verdicts": every, "touchdown_x_m": 457.5,
            "sink_rate_m_s": 0.0, "lateral_deviation_m": 0.0, "bank_rad": 0.0, "sideslip_rad": 0.0}
    assert requirement_usage(base) == 0.0
    assert requirement_usage({**base, "lateral_deviation_m": -7.5}) == pytest.approx(0.5)
    assert requirement_usage({**base, "sink_rate_m_s": 12 * 0.3048}) == pytest.approx(1.0)
    assert requirement_usage({**base, "touchdown_x_m": 0.0}) == pytest.approx(1.0)
    lon = {**base, "verdicts": {r.name: (None if r.lateral else True) for r in REQUIREMENTS},
           "lateral_deviation_m": math.nan}
    assert requirement_usage(lon) == 0.0  # lateral values not evaluated: not counted
    runs = [{**base, "run": 0, "bank_rad": 0.1}, {**base, "run": 1, "status": "not flown"},
            {**base, "run": 2, "sideslip_rad": 0.2}, {**base, "run": 3}]
    assert [r["run"] for r in worst_runs(runs, 3)] == [1, 2, 0]


def test_the_baseline_grid_interpolates_the_linearisations_in_height(euler_model):
    """The gain schedule's design model: at each operating height its vertex is the plant's
    linearisation there (with the lags appended), and between two heights the weights are the
    linear-interpolation hats; the blended gains of a batch are the single-run blend per row."""
    from tsdesign.landing.baseline import BaselineSettings, height_grid_model
    from tsdesign.lmi.gain_scheduling import VertexBlend

    plant = A310Runway(euler_model)
    spec = BaselineSettings(airspeed_m_s=66.0, heights_m=(10.0, 100.0))
    lags = {"epr": 2.0, "da": 0.06, "de": 0.07, "dr": 0.2}
    grid = height_grid_model(plant, spec, math.radians(-3.0), lags)
    assert grid.n_vertices == 2 and grid.state_names[-4:] == ("epr_position", "da_position", "de_position",
                                                                "dr_position")
    tr = plant.trim(airspeed_m_s=66.0, flight_path_angle_rad=math.radians(-3.0), altitude_m=100.0)
    a, b = plant.linearize(tr.x, tr.u)
    np.testing.assert_allclose(grid.A[1][:11, :11], a, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(grid.A[1][:11, 11:], b, rtol=1e-12, atol=1e-12)  # the plant reads the positions
    x = np.zeros((3, grid.n_states))
    x[:, grid.state_names.index("h")] = [10.0, 32.5, 400.0]
    np.testing.assert_allclose(grid.weights(grid.premises(x), outside="clamp"), [[1, 0], [0.75, 0.25], [0, 1]],
                               atol=1e-12)
    rng = np.random.default_rng(3)
    vb = VertexBlend([rng.normal(size=(4, 7)) for _ in range(2)], [rng.normal(size=(4, 2)) for _ in range(2)],
                     [1.0, 2.0])
    beta = np.array([[1.0, 0.0], [0.3, 0.7]])
    K, N = vb.gains_rows(beta)
    for i in range(2):
        k1, n1 = vb.gains(beta[i])
        np.testing.assert_allclose(K[i], k1, rtol=1e-14)
        np.testing.assert_allclose(N[i], n1, rtol=1e-14)
    with pytest.raises(ValueError, match="heights_m must be at least two increasing"):
        BaselineSettings(heights_m=(30.0, 6.0))
    with pytest.raises(ValueError, match="runs must be an integer"):
        BaselineSettings(runs=0)


def test_the_report_compares_the_baseline_on_the_same_runs(tmp_path):
    """The baseline section counts the law's violations on the runs the baseline flew (the first
    ones of the seed), beside the baseline's own."""
    from types import SimpleNamespace

    from tsdesign.landing.risk import violation_table
    from tsdesign.report.landing import landing_report

    ok = {"status": "touched down", "converged": True, "touchdown_x_m": 600.0, "sink_rate_m_s": 0.7,
          "lateral_deviation_m": 0.1, "bank_rad": 0.0, "sideslip_rad": 0.0, "integration": "ros2",
          "verdicts": {r.name: True for r in REQUIREMENTS}, **nominal()}
    hard = {**ok, "sink_rate_m_s": 5.0, "verdicts": {**ok["verdicts"], REQUIREMENTS[1].name: False}}
    law = [{**ok, "run": i} for i in range(4)] + [{**hard, "run": 4}]  # the law's violation is in run 4
    gs = [{**hard, "run": 0}, {**ok, "run": 1}]
    baseline = {"name": "GS", "settings": {"airspeed_m_s": 66.0, "heights_m": [6.0, 350.0]},
                "design": {"gamma": [1.0, 2.0], "statuses": ["verified", "verified"]}, "runs": 2,
                "violations": violation_table(gs), "campaign": gs}
    design = SimpleNamespace(condition="quadratic", gamma=1.0, status=SimpleNamespace(value="verified"),
                             certifies="x", constraints={})
    path = landing_report(tmp_path / "r.html", title="t", campaign={"runs": law, "workers": 1, "scheduler": None,
                                                                       "batch_size": 5},
                          nominal=[{**ok, "case": "nominal"}], design=design, timings={}, seed=0, baseline=baseline)
    html = path.read_text()
    assert "Baseline: classical gain schedule" in html
    assert "<td>0/2 [0, 0.842]</td><td>1/2 [0.0126, 0.987]</td>" in html.replace("\n", "")
    # the title says how the law is fed; run 4's 5 m/s sink is a crash, so named; the certificate's scope
    assert "<title>t — the law fed true positions and states (no sensor model)</title>" in html
    assert "<td>crashes (see the definition below)</td><td>1 of 5</td>" in html
    assert "<td>crash: sink rate 5 m/s</td>" in html and "Definition: a crash: ground contact" in html
    assert "<td>signals the law reads</td>" in html and "<td>condition</td><td>quadratic</td>" in html


@pytest.mark.parametrize("record, reason", [
    ({"sink_rate_m_s": 4.5}, None),                          # hard (above 12 ft/s), not a crash (15 ft/s)
    ({"sink_rate_m_s": 4.6}, "crash: sink rate 4.6 m/s"),
    ({"bank_rad": -0.36}, "crash: bank -20.6 deg"),
    ({"bank_rad": 0.34}, None),
    ({"touchdown_x_m": -12.0}, "crash: ground contact 12 m before the threshold"),
    ({"status": "left the envelope", "sink_rate_m_s": 30.0}, None),  # did not touch down: not flown, not a crash
])
def test_a_crash_is_a_touchdown_beyond_the_gear_or_the_bank_or_short_of_the_runway(record, reason):
    from tsdesign.landing.benchmark import CRASH_BANK_RAD, CRASH_SINK_RATE_M_S, crash_reason

    assert CRASH_SINK_RATE_M_S == pytest.approx(15 * 0.3048) and CRASH_BANK_RAD == pytest.approx(math.radians(20))
    base = {"status": "touched down", "sink_rate_m_s": 1.0, "bank_rad": 0.0, "touchdown_x_m": 400.0}
    assert crash_reason({**base, **record}) == reason


@pytest.mark.parametrize("old, new, fragment", [
    ("heights_m = [6.0, 30.0, 100.0, 350.0]", "heights_m = [30.0, 6.0]", "heights_m must be at least two increasing"),
    ("runs = 50 ", "runs = 0 ", "runs must be an integer >= 1, got 0"),
    ("decrab_height_m = 20.0", "decrab_height_m = -1.0", "decrab_height_m"),
    ('channel = "runway"', 'channel = "lateral"',
     "has no channel 'lateral'; its channels are ['longitudinal', 'runway']"),
    ('turbulence = "light"', 'turbulence = "strong"', "field 'landing.turbulence' must be one of ('none', 'light', "
                                                      "'moderate', 'severe', 'calc'), got 'strong'"),
    ('turbulence = "light"', 'turbulence = "light"\nils_localizer_noise_uA = 2.5',
     "'landing.ils_localizer_noise_uA' and 'landing.ils_glide_slope_noise_uA' go together"),
    ('turbulence = "light"', 'turbulence = "light"\nils_filter_s = -5.0', "ils_filter_s"),
    ('lead = "closed-loop"', 'lead = "model"', "field 'landing.lead' must be one of ('reference-model', "
                                               "'closed-loop'), got 'model'"),
    ('lead = "closed-loop"', 'lead = "closed-loop"\nmax_refinements = 2.5',
     "field 'landing.max_refinements' must be an integer in [1, 8], got 2.5"),
    ('lead = "closed-loop"', 'lead = "closed-loop"\nmax_refinements = 12', "max_refinements"),
])
def test_the_6dof_landing_recipe_refuses_bad_fields_when_loaded(tmp_path, old, new, fragment):
    """Each new field of synthesis/a310_autoland.toml is checked when the recipe loads, before any design."""
    from pathlib import Path

    from tsdesign.errors import ModelDefinitionError
    from tsdesign.recipe import load_recipe

    text = (Path(__file__).resolve().parents[1] / "synthesis" / "a310_autoland.toml").read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new))
    with pytest.raises(ModelDefinitionError, match=re.escape(fragment)):
        load_recipe(path)


def test_the_benchmarks_dispersions_clip_table_5_draw_the_runway_altitude_and_set_the_approach_speed():
    """draw_runs(dispersions="calc"): every draw inside Table 5's clipping, the runway altitude's
    piecewise law (50 % below 250 ft, 1.67 % above 4500 ft), the start 30 m below the beam, the
    calibrated approach speed V_ref + max(2.572, headwind/3); the campaign's own draws unchanged."""
    from tsdesign.landing.benchmark import FT_M, KT_M_S, draw_runs

    runs = draw_runs(6000, 3, dispersions="calc")
    get = {k: np.array([r[k] for r in runs]) for k in runs[0] if k != "run"}
    assert get["headwind_m_s"].min() >= -10 * KT_M_S - 1e-12 and get["headwind_m_s"].max() <= 30 * KT_M_S + 1e-12
    assert np.abs(get["crosswind_m_s"]).max() <= 20 * KT_M_S + 1e-12
    assert np.abs(get["runway_slope"]).max() <= 0.02 and np.all(np.abs(get["glide_slope_deg"] + 3.0) <= 0.15)
    assert np.mean(get["headwind_m_s"] == -10 * KT_M_S) > 0.01  # the clip is reached (2.3 % of a normal)
    elev_ft = get["runway_elevation_m"] / FT_M
    assert abs(np.mean(elev_ft < 250.0) - 0.5) < 0.02 and abs(np.mean(elev_ft > 4500.0) - 0.0167) < 0.006
    assert elev_ft.min() >= -1000.0 and elev_ft.max() <= 9200.0 and np.all(get["beam_offset_m"] == -30.0)
    v_ref = 0.5144 * np.maximum(119.0 * np.sqrt(get["mass_kg"] / 140e3), 118.0)
    np.testing.assert_allclose(get["approach_speed_m_s"], v_ref + np.maximum(2.572, get["headwind_m_s"] / 3.0))
    assert draw_runs(5, 0) == draw_runs(5, 0, dispersions="campaign") and "runway_elevation_m" not in draw_runs(1, 0)[0]
    with pytest.raises(ValueError, match="dispersions must be one of"):
        draw_runs(1, 0, dispersions="table5")


def test_a_runway_at_altitude_flies_the_approach_speed_in_thinner_air():
    """The same calibrated speed at a 9000 ft runway: the density of the CALC formula there, and
    the true airspeed of the trim higher by √(ρ₀/ρ)."""
    from tsdesign.landing.benchmark import FT_M, approach_speed_m_s
    from tsdesign.landing.flight import flight_models

    p = {**nominal(), "approach_speed_m_s": approach_speed_m_s(150e3, 0.0)}
    models = flight_models("a310", "runway")
    sea = models(p).full
    high = models({**p, "runway_elevation_m": 9000 * FT_M}).full
    t_sl = 15.0 + 273.15  # the CALC density at the runway: (353 / T)(T / T0)^5.25, T = T0 - 6.5e-3 H
    t_rw = t_sl - 6.5e-3 * 9000 * FT_M
    assert high.params.density_kg_m3 == pytest.approx(353.0 / t_rw * (t_rw / t_sl) ** 5.25, rel=1e-3)
    t0 = sea.trim(calibrated_airspeed_m_s=p["approach_speed_m_s"], flight_path_angle_rad=-0.05, gear_height_m=300.0)
    t1 = high.trim(calibrated_airspeed_m_s=p["approach_speed_m_s"], flight_path_angle_rad=-0.05, gear_height_m=300.0)
    ratio = t1.info["airspeed_m_s"] / t0.info["airspeed_m_s"]
    assert ratio == pytest.approx(math.sqrt(sea.params.density_kg_m3 / high.params.density_kg_m3), rel=1e-6)
