"""The landing runtime with an observer (synthesis/a310_autoland_observer.toml; docs/observer.md, §5):
the law reads the measured states as measured and a TS observer's estimate of the actuators'
positions, in the batched and the single-run loops alike."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tsdesign.landing.benchmark import nominal

POSITIONS = ["epr_position", "da_position", "de_position", "dr_position"]


@pytest.fixture(scope="module")
def observed():
    """(the observer recipe's landing bundle, the recipe)."""
    from tsdesign.autoland import design_autoland

    return design_autoland("a310_autoland_observer", progress=False)


def test_the_recipe_designs_an_observer_of_the_positions_and_the_rule_no_longer_lists_them(observed):
    """The bundle carries the observer of [controller] observer (its certificate checked: every LMI's
    margin > 0); the law reads the measured states, so the measured-output rule of protocol "calc"
    lists the positions no longer (what it still lists: the premises' mean wind and x)."""
    from tsdesign.autoland import law_states
    from tsdesign.landing.protocol import unmeasured_signals, with_protocol

    bundle, recipe = observed
    obs = bundle.info["observer"]
    assert obs["estimated"] == POSITIONS and obs["law_reads"] == "measured" and obs["min_margin"] > 0
    assert bundle.estimator is not None and list(bundle.estimator.estimated) == POSITIONS
    calc = with_protocol(bundle.settings, "calc")
    missing = unmeasured_signals(law_states(recipe), calc)
    assert not any("position" in m for m in missing)
    assert any(m.startswith("x (") for m in missing) and any("mean wind" in m for m in missing)
    full = unmeasured_signals([*recipe.controller.observer.measured, *POSITIONS], calc)
    assert any("epr_position" in m for m in full)  # (the rule itself still refuses a law reading them)


def test_the_landing_loop_feeds_back_the_measured_states_and_the_estimated_positions(observed):
    """The batched landing loop of two dispersed runs: with the estimate on the true positions its
    command is the full-state law's (the same bundle without its observer) at a state off the trim;
    moving the estimate of a measured state changes nothing, moving a position's estimate moves the
    command as the full-state law's moving the position does; the estimate's rate is eq. (O-1)'s."""
    from tsdesign.landing.benchmark import draw_runs
    from tsdesign.landing.flight import batch_loop, set_up_run

    bundle, _ = observed
    params = draw_runs(2, 3)
    aps = [set_up_run(bundle, p) for p in params]
    loop = batch_loop(bundle, aps)
    full = batch_loop(dataclasses.replace(bundle, estimator=None), aps)
    assert loop.describe_rhs() == "numpy"
    n, m = full.n, full.m
    z = full.z0.copy()
    rng = np.random.default_rng(0)
    z[:, :n] += 0.01 * rng.standard_normal((2, n)) * np.maximum(1.0, np.abs(z[:, :n]))
    z[:, n:n + m] += 0.02 * rng.standard_normal((2, m))
    ti = full.ti
    zo = np.concatenate([z, z[:, ti]], axis=1)  # the estimate on the state
    t = np.full(2, 3.0)
    ev_o, ev_f = loop.evaluate(t, zo), full.evaluate(t, z)
    np.testing.assert_allclose(ev_o.u_cmd, ev_f.u_cmd, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ev_o.zdot[:, :z.shape[1]], ev_f.zdot, rtol=1e-12, atol=1e-12)
    off = z.shape[1]
    names = list(bundle.ts_model.state_names)
    for name, delta in (("q", 0.01), ("h", 2.0), ("de_position", 0.01), ("epr_position", 0.05)):
        k = names.index(name)
        zk = zo.copy()
        zk[:, off + k] += delta
        du = loop.evaluate(t, zk).u_cmd - ev_o.u_cmd
        if name.endswith("_position"):
            zf = z.copy()
            zf[:, ti[k]] += delta
            np.testing.assert_allclose(du, full.evaluate(t, zf).u_cmd - ev_f.u_cmd, rtol=1e-9, atol=1e-12)
            assert np.abs(du).max() > 0
        else:
            np.testing.assert_allclose(du, 0.0, atol=1e-12)
    # the estimate's rate from a position estimate off its true value: eq. (O-1) with the run's weights
    k = names.index("de_position")
    zk = zo.copy()
    zk[:, off + k] += 0.01
    ev = loop.evaluate(t, zk)
    est = bundle.estimator
    beta = loop.law.schedule(zk[:, ti], zk[:, n + m:n + m + full.nm], single=False).beta
    sch = loop.law.schedule(zk[:, ti], zk[:, n + m:n + m + full.nm], single=False)
    target = np.minimum(np.maximum(ev.u_cmd, loop.lo), loop.hi)
    want = est.derivative(zk[:, off:], zk[:, ti], target, beta, sch.x0, sch.u0)
    np.testing.assert_allclose(ev.zdot[:, off:], want, rtol=1e-12, atol=1e-12)


@pytest.mark.slow
def test_an_observed_landing_touches_down_within_the_requirements_and_the_estimate_follows(observed):
    """The nominal landing from 60 m (still air) by the single-run runtime, the law on the estimated
    positions: converged, touched down within every requirement; the positions are estimated by the
    observer's model alone (model_only), so each estimate's error is the actuator's own: zero where
    the actuator follows its lag, non-increasing once it leaves a rate limit (the engagement's
    elevator step, where the model has none), gone after 2 s.  (The batched loop's equations are the
    single-run loop's: the test above and tests/test_compiled.py.)"""
    from tsdesign.landing.flight import fly_landing

    bundle, _ = observed
    short = dataclasses.replace(bundle, settings=dataclasses.replace(bundle.settings, start_gear_height_m=60.0,
                                                                      extra_time_s=15.0, turbulence="none"))
    one = fly_landing(short, nominal(), keep_trajectory=True)
    assert one["status"] == "touched down" and one["converged"], one.get("integration")
    assert all(v for v in one["verdicts"].values() if v is not None), one["verdicts"]
    tr = one["trajectory"]
    xh = np.asarray(tr.info["x_hat"])
    names = list(tr.info["estimate_names"])
    assert not np.any(bundle.estimator.observer.L[:, [names.index(p) for p in POSITIONS], :])
    for k, u in enumerate(("epr", "da", "de", "dr")):
        err = np.abs(xh[:, names.index(f"{u}_position")] - tr.u[:, k])
        peak = int(np.argmax(err))
        assert np.all(np.diff(err[peak:]) <= 1e-12), u
        assert np.max(err[tr.t >= 2.0]) < 1e-9, u


def test_with_the_glide_deviation_through_the_reference_the_verdict_says_so(tmp_path):
    """The landing's verdict with landing.glide_reference = "deviation" (on the plane-of-symmetry
    autoland, the cheapest design that reads h): the glide deviation's rows (the model file's h
    sensor) are the reference path's (lmi.engineering.reference_noise), in the RMS table and the
    held-error table, and the RMS elevator they give is below 1 deg where the state path's is above
    it; the other sensors' rows are unchanged.  `tsdesign analyze` of the saved law under a recipe
    whose [landing] reads the deviation gives the same rows as the landing's verdict."""
    import math
    from pathlib import Path

    from tsdesign.autoland import _design, _engineering
    from tsdesign.design import analyze_saved

    bundle, recipe, step, aug = _design("a310_autoland_longitudinal", False)
    path_eng, path_noise = _engineering(bundle, recipe, step, aug)
    dev = dataclasses.replace(bundle, settings=dataclasses.replace(bundle.settings, glide_reference="deviation",
                                                                    ils_noise_ua=(2.5, 10.0)))
    eng, noise = _engineering(dev, recipe, step, aug)
    assert "deviation" in eng["glide_reference"] and "glide_reference" not in path_eng
    h_rms = {r["input"]: r for r in eng["noise_rms"] if r["sensor"] == "h"}
    assert h_rms and all(r["path"] == "reference" for r in h_rms.values())
    state_de = next(r["rms_SI"] for r in path_eng["noise_rms"] if r["sensor"] == "h" and r["input"] == "de")
    assert math.degrees(h_rms["de"]["rms_SI"]) < 1.0 < math.degrees(state_de)
    assert all(r.get("path") == "reference" for r in noise if r["sensor"] == "h")
    others = [r for r in eng["noise_rms"] if r["sensor"] != "h"]
    assert others == [r for r in path_eng["noise_rms"] if r["sensor"] != "h"]
    assert [r for r in noise if r["sensor"] != "h"] == [r for r in path_noise if r["sensor"] != "h"]
    # the saved law analysed under the recipe with the deviation in its [landing]: the landing's rows
    bundle.design.save(tmp_path / "controller")
    bundle.ts_model.save(tmp_path / "ts_model")
    text = Path("synthesis/a310_autoland_longitudinal.toml").read_text()
    assert "\n[landing]\n" in text
    dev_recipe = tmp_path / "dev.toml"
    dev_recipe.write_text(text.replace("\n[landing]\n", '\n[landing]\nglide_reference = "deviation"\n'
                                       "ils_localizer_noise_uA = 2.5\nils_glide_slope_noise_uA = 10.0\n"))
    an = analyze_saved(dev_recipe, tmp_path)
    assert an.engineering["noise_rms"] == eng["noise_rms"] and an.noise == noise
    assert analyze_saved("synthesis/a310_autoland_longitudinal.toml", tmp_path).engineering["noise_rms"] == \
        path_eng["noise_rms"]


def test_the_covered_measured_autoland_s_observer_serves_its_density_corners():
    """synthesis/a310_autoland_measured_covered.toml: the A310's actuator-position rows are the lags of
    Table 15 on the aircraft at 0.9 and 1.7 kg/m³ as on the nominal (each corner's TS model sampled on
    the nominal weights), so the nominal observer serves the law on both (observer_covers empty); the
    corners' aircraft rows differ (what the coverage is for), and a corner whose elevator lag differs
    is named."""
    from tsdesign.lmi.observer import observer_covers
    from tsdesign.recipe import load_recipe
    from tsdesign.stages import coverage_models, design_polytope, recipe_estimator

    recipe = load_recipe("a310_autoland_measured_covered")
    step = design_polytope(recipe, progress=False)
    est = recipe_estimator(recipe, step.ts_model, step.plant)
    corners = coverage_models(recipe, step, progress=False)
    assert [c.label for c in corners] == ["density_kg_m3=0.9", "density_kg_m3=1.7"]
    pairs = [(c.label, c.ts_model) for c in corners]
    assert observer_covers(est.observer, step.ts_model, pairs) == []
    names = list(step.ts_model.state_names)
    u = names.index("u")
    for c in corners:  # the aircraft's rows move with the density
        assert np.max(np.abs(c.ts_model.A[:, u] - step.ts_model.A[:, u])) > 1e-3
    A = corners[0].ts_model.A.copy()
    k = names.index("de_position")
    A[:, k, k] *= 1.1  # another elevator lag at the thin-air corner
    bad = dataclasses.replace(corners[0].ts_model, A=A)
    assert "differ from the nominal's" in observer_covers(est.observer, step.ts_model, [("thin", bad)])[0]
