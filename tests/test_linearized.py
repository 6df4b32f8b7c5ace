"""The landing loop linearised where it flies (tsdesign.landing.linearized): the linear model
predicts the nonlinear loop's response to a small perturbation (an independent integration of
the nonlinear blocks), the actuators' column is their lags, and the baseline's verdict has a
row for every break at every point."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from tsdesign.errors import InvalidInput
from tsdesign.landing.benchmark import nominal


@pytest.fixture(scope="module")
def baseline_bundle():
    from tsdesign.autoland import _design

    bundle, *_ = _design("a310_calc_baseline", progress=False)
    return bundle


@pytest.mark.parametrize("params", [nominal(mass_kg=180e3, xcg_percent_mac=41.0),
                                    nominal(crosswind_m_s=7.0)])
def test_the_linearised_loop_predicts_the_nonlinear_loops_response(baseline_bundle, params):
    """A perturbation of u, theta, r and y at 300 m: exp(A_cl t) δ against the difference of two
    nonlinear runs of the loop's own blocks (LSODA at tight tolerances), 1 to 6 s later."""
    from tsdesign.landing.flight import batch_loop, set_up_run
    from tsdesign.landing.linearized import linearized_loop

    lin = linearized_loop(baseline_bundle, params, 300.0)
    settings = dataclasses.replace(baseline_bundle.settings, turbulence="none", ils_noise_ua=None, ils_model="agard")
    bundle = dataclasses.replace(baseline_bundle, settings=settings)
    loop = batch_loop(bundle, [set_up_run(bundle, params)])
    two = loop.take(np.zeros(2, dtype=int))
    names, plant_names = list(lin["names"]), list(loop.plant.state_names)
    nz = loop.z0.shape[1]
    kept = ([i for i, s in enumerate(plant_names) if s != "x"] + list(range(loop.n, loop.n + loop.m))
            + list(range(nz - loop.nc, nz)))
    assert len(kept) == len(names)
    delta = np.zeros(len(kept))
    for name, v in (("u", 0.3), ("theta", 0.003), ("r", 0.002), ("y", 1.0)):
        delta[names.index(name)] = v
    Z0 = np.stack([loop.z0[0], loop.z0[0]])
    Z0[0, kept] += delta

    def f(t, zz):
        return two.evaluate(np.full(2, t), zz.reshape(2, -1)).zdot.ravel()

    times = [1.0, 3.0, 6.0]
    sol = solve_ivp(f, (0.0, 6.0), Z0.ravel(), t_eval=times, rtol=1e-9, atol=1e-11, method="LSODA")
    for k, t in enumerate(times):
        Z = sol.y[:, k].reshape(2, -1)
        nonlinear = (Z[0] - Z[1])[kept]
        linear = expm(lin["A_cl"] * t) @ delta
        assert np.linalg.norm(nonlinear - linear) < 0.03 * np.linalg.norm(linear)
    # the command's column: the actuators' first-order lags, 1/tau on their own positions' rows
    tau = np.array([s.time_constant_s for s in loop.act.specs])
    rows = [names.index(f"{u}_position") for u in lin["input_names"]]
    np.testing.assert_allclose(lin["B"][rows], np.diag(1.0 / tau), rtol=1e-6)
    assert np.count_nonzero(np.delete(lin["B"], rows, axis=0)) == 0
    # and the split is the loop's: A_ol + B C_u = A_cl
    np.testing.assert_allclose(lin["A_ol"] + lin["B"] @ lin["C_u"], lin["A_cl"], atol=1e-12)


def test_the_baselines_verdict_has_every_actuator_break_at_every_point(baseline_bundle):
    from tsdesign.landing.linearized import LINEARIZATION_POINTS, linearized_loop, loop_verdict

    v, noise = loop_verdict(baseline_bundle, LINEARIZATION_POINTS[:2])
    assert {r["sensor"] for r in noise} >= {"dY", "dZ", "q", "n_z"}
    assert v["points"] == [p[0] for p in LINEARIZATION_POINTS[:2]]
    breaks = {(r["point"], r["break"]) for r in v["loops"]}
    for point in v["points"]:
        for b in ("actuator:epr", "actuator:da", "actuator:de", "actuator:dr", "all actuators", "sensor:dZ",
                  "sensor:q", "all sensors"):
            assert (point, b) in breaks
    for r in v["loops"]:
        assert r["gain_margin_db"] > 0 and r["delay_margin_s"] > 0
    assert v["poles"]["max_real_rad_s"] < 0
    with pytest.raises(InvalidInput, match="above the flare"):
        linearized_loop(baseline_bundle, nominal(), 10.0)


def test_the_baselines_gain_margin_is_where_its_linearised_loop_loses_stability(baseline_bundle):
    """The elevator's loop-at-a-time gain margin at the aft-c.g. point: the loop with that channel's
    gain scaled by the margin's factor (up or down) is on the edge of stability, 2 % inside it
    stable and 2 % outside it not (the other channels closed)."""
    from tsdesign.landing.linearized import linearized_loop, loop_verdict

    point = ("180 t, 41 % MAC, 300 m", nominal(mass_kg=180e3, xcg_percent_mac=41.0), 300.0)
    lin = linearized_loop(baseline_bundle, point[1], point[2])
    row = next(r for r in loop_verdict(baseline_bundle, [point])[0]["loops"] if r["break"] == "actuator:de")
    j = lin["input_names"].index("de")

    def unstable(k):
        g = np.ones(len(lin["input_names"]))
        g[j] = k
        return np.max(np.linalg.eigvals(lin["A_ol"] + lin["B"] @ np.diag(g) @ lin["C_u"]).real) > 0

    assert not unstable(1.0)
    edges = [f for f in (10 ** (row["gain_margin_db"] / 20), 10 ** (-row["gain_margin_db"] / 20))
             if not unstable(f * (1 - 0.02) if f > 1 else f * 1.02) and unstable(f * 1.02 if f > 1 else f * 0.98)]
    assert edges, row


def test_tsdesign_analyze_gives_the_baselines_verdict_without_a_controller(tmp_path):
    import json

    from tsdesign.cli import main

    assert main(["analyze", "a310_calc_baseline", "--out", str(tmp_path / "an")]) == 0
    res = json.loads((tmp_path / "an" / "results.json").read_text())
    assert res["law"] == "calc-baseline" and "all actuators" in res["engineering"]["worst"]
    assert "linearised" in (tmp_path / "an" / "report.html").read_text()


def test_the_baselines_sensor_breaks_close_to_the_same_loop_and_read_the_published_gains(baseline_bundle):
    """Broken at its measured signals the loop closes to the actuator break's A_cl; the commands'
    proportional answer to the glide deviation is the published gains' (H_LON column 2 times the
    glide coupler's -0.13), and to the localizer deviation the lateral path's (H_LAT column 2
    times -0.0006)."""
    from tsdesign.landing.calc_baseline import CALC_BASELINE_GAINS as G
    from tsdesign.landing.linearized import sensor_loop

    lin = sensor_loop(baseline_bundle, nominal(), 300.0)
    np.testing.assert_allclose(lin["A_s"] + lin["B_s"] @ lin["C_s"], lin["A_cl"], atol=1e-7)
    sig, inp = list(lin["signal_names"]), list(lin["input_names"])
    D = lin["D_u"]
    kz, ky = sig.index("dZ"), sig.index("dY")
    for u, row in (("epr", 0), ("de", 1)):
        assert D[inp.index(u), kz] == pytest.approx(G["H_LON"][row][1] * -G["glide_gain_1_s"], rel=1e-5)
    for u, row in (("da", 0), ("dr", 1)):
        assert D[inp.index(u), ky] == pytest.approx(G["H_LAT"][row][1] * -G["localizer_gain_rad_m"], rel=1e-5,
                                                    abs=1e-12)
