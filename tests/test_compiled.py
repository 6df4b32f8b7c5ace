"""The compiled right-hand side of the 6-DOF landing loop (tsdesign.landing.compiled) against
the numpy loop it re-implements (tsdesign.sim.loop.ClosedLoop.evaluate): every output at random and
saturated states, with free limits, wind offsets, diverged rows and row subsets; its
square solver against numpy's; and — slow — whole landings by both, and a campaign's
results whatever the batch size on the compiled path."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import tsdesign.landing.flight as flight
from tsdesign.landing import draw_runs
from tsdesign.landing.compiled import CompiledLandingLoop, _solve_square, landing_loop

OUTPUTS = ("zdot", "u_cmd", "r", "outside", "frozen")


def _short(bundle):
    """Flown from 40 m with 5 s to spare (short runs)."""
    s = dataclasses.replace(bundle.settings, start_gear_height_m=40.0, extra_time_s=5.0)
    return dataclasses.replace(bundle, settings=s)


@pytest.fixture(scope="module")
def designed():
    """The 6-DOF autoland recipe designed: (bundle, recipe, design step, augmented model)."""
    from tsdesign.autoland import _design

    return _design("a310_autoland", False)


@pytest.fixture(scope="module")
def runway_bundle(designed):
    return _short(designed[0])


def _loop(bundle, runs: int, seed: int, monkeypatch, dispersions: str = "campaign"):
    """The numpy ClosedLoop that fly_landings builds for ``runs`` dispersed landings (not flown)."""
    got = {}

    def grab(loop, *args, **kw):
        got["loop"] = loop
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(flight, "closed_loop_batch", grab)
        with pytest.raises(KeyboardInterrupt):
            flight.fly_landings(bundle, draw_runs(runs, seed, dispersions=dispersions), compiled=False)
    return got["loop"]


def _both(bundle, loop):
    comp = landing_loop(loop)
    assert isinstance(comp, CompiledLandingLoop) and comp.describe_rhs() == "compiled (numba)"
    return loop, comp


def _out(loop, t, z, **kw):
    """The outputs the two implementations share, by name."""
    ev = loop.evaluate(t, z, frozen=True, **kw)
    return ev.zdot, ev.u_cmd, ev.r, ev.outside, ev.frozen


def _close(a, b, what):
    """Equal to round-off: each column within 1e-11 of its own scale (or 1e-13 absolute)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, what
    assert np.array_equal(np.isnan(a), np.isnan(b)), what
    scale = np.nanmax(np.abs(a), axis=0, keepdims=True) if a.ndim == 2 else np.nanmax(np.abs(a))
    ok = np.isnan(a) | (np.abs(a - b) <= 1e-11 * scale + 1e-13)
    assert ok.all(), f"{what}: worst {np.nanmax(np.abs(a - b))}"


def _offset_and_diverged_row(ref, comp, t, z, rng, outputs: int) -> None:
    """Both loops with a wind offset (the Jacobian's wind columns), and with a diverged row (NaN, the others
    their own numbers): the first ``outputs`` of OUTPUTS to round-off."""
    off = rng.normal(0.0, 1e-6, (z.shape[0], 3))
    _close(ref(t, z, wind_offset=off), comp(t, z, wind_offset=off), "zdot with a wind offset")
    zb = z.copy()
    zb[2, 5] = np.nan
    a, b = _out(ref, t, zb), _out(comp, t, zb)
    assert np.all(np.isnan(b[0][2])) and np.all(np.isnan(b[1][2]))
    for k in range(outputs):
        _close(a[k], b[k], f"{OUTPUTS[k]} with a diverged row")


def test_the_compiled_right_hand_side_is_the_numpy_one(runway_bundle, monkeypatch):
    """Six dispersed runs (turbulence, log wind profile, air-relative premises, back-calculation):
    ż, u_cmd, r and the outside flag at states around the trims, and far enough from them that
    inputs saturate (the back-calculation's solve), with and without position limits, with
    wind offsets (the Jacobian's wind columns), with a diverged row, and for row subsets with
    repeats (the Jacobians' tiled copies and takes of takes)."""
    loop = _loop(runway_bundle, 6, 11, monkeypatch)
    ref, comp = _both(runway_bundle, loop)
    rng = np.random.default_rng(0)
    R = ref.z0.shape[0]
    t = rng.uniform(0.0, 60.0, R)
    saturated = frozen = 0
    for spread in (0.0, 0.01, 0.2):
        z = ref.z0 + spread * rng.normal(size=ref.z0.shape) * np.maximum(np.abs(ref.z0), 1.0)
        for free in (False, True):
            a, b = _out(ref, t, z, free=free), _out(comp, t, z, free=free)
            for k, what in enumerate(OUTPUTS):
                _close(a[k], b[k], f"{what} (spread {spread}, free {free})")
            saturated += int(np.sum((a[1] > ref.hi) | (a[1] < ref.lo)))
            frozen += int(np.sum(a[4]))
    assert saturated > 0 and frozen > 0  # the back-calculation was exercised
    _offset_and_diverged_row(ref, comp, t, z, rng, 4)
    idx = np.array([4, 1, 4, 0])
    sub_ref, sub = ref.take(np.array([4, 1, 0])).take(np.array([0, 1, 0, 2])), comp.take(np.array([4, 1, 0]))
    sub = sub.take(np.array([0, 1, 0, 2]))
    for k in range(5):
        _close(_out(sub_ref, t[idx], z[idx])[k], _out(sub, t[idx], z[idx])[k], f"{OUTPUTS[k]} of a take of a take")
    # a row's numbers are its own: the subset's rows are bit for bit the full batch's
    assert np.array_equal(sub(t[idx], z[idx]), comp(t, z)[idx])
    assert np.array_equal(sub.z0, ref.z0[idx]) and np.array_equal(sub.k_rows["P"], comp.k_rows["P"][idx])
    tiled = comp.tiled(3)
    assert np.array_equal(tiled(np.tile(t, 3), np.tile(z, (3, 1))), np.tile(comp(t, z), (3, 1)))
    # a row without airspeed (in still air): NaN, and the numpy model's own words for it
    import copy

    still = copy.copy(ref)
    still.wind, still._tiled = None, {}
    zn = z.copy()
    zn[1, :3] = 0.0
    ev, evn = landing_loop(still).evaluate(t, zn), still.evaluate(t, zn)
    assert np.all(np.isnan(ev.zdot[1, :12])) and not np.isnan(ev.zdot[0]).any()
    assert ev.left[1] == evn.left[1] and "airspeed must be positive" in ev.left[1] and ev.left[0] is None


@pytest.mark.parametrize("law_reads", ["estimate", "measured"])
def test_the_compiled_right_hand_side_carries_the_observer_as_numpy_does(runway_bundle, monkeypatch, law_reads):
    """With an estimator (docs/observer.md, §5) the kernel covers the loop: ż (the estimate's rows
    included), u_cmd, r and the flags equal the numpy loop's to round-off at states where the
    estimate is off the state, with and without position limits, for the law reading the estimate of
    every state or the measured states as measured.  (The observer's gains are random here: the
    check is of the equations, not of a certificate.)"""
    from tsdesign.lmi.observer import ObserverDesign
    from tsdesign.sim.estimator import Estimator

    ts = runway_bundle.ts_model
    names = tuple(ts.state_names)
    measured = tuple(s for s in names if not s.endswith("_position"))
    C = np.zeros((len(measured), len(names)))
    C[np.arange(len(measured)), [names.index(s) for s in measured]] = 1.0
    rng = np.random.default_rng(3)
    L = 0.1 * rng.normal(size=(ts.n_vertices, len(names), len(measured)))
    obs = ObserverDesign(L, C, measured, 1.0, np.eye(len(names)), {"check": 1.0}, 1.0, names, law_reads=law_reads)
    bundle = dataclasses.replace(runway_bundle, estimator=Estimator(ts, obs))
    ref, comp = _both(bundle, _loop(bundle, 4, 5, monkeypatch))
    assert ref.ne == len(names)
    t = rng.uniform(0.0, 60.0, 4)
    off = ref.n + ref.m + ref.nm + ref.ny
    for spread in (0.0, 0.01, 0.2):
        z = ref.z0 + spread * rng.normal(size=ref.z0.shape) * np.maximum(np.abs(ref.z0), 1.0)
        z[:, off:] += 0.01 * rng.normal(size=(4, len(names)))  # the estimate off the state
        for free in (False, True):
            a, b = _out(ref, t, z, free=free), _out(comp, t, z, free=free)
            for k, what in enumerate(OUTPUTS):
                _close(a[k], b[k], f"{what} (spread {spread}, free {free}, law reads {law_reads})")
        assert np.abs(a[0][:, off:]).max() > 0


def test_the_baselines_vertex_blend_is_compiled_as_numpy_evaluates_it(designed, monkeypatch):
    """The gain-scheduled baseline (independent LTI designs blended over a grid in h): the kernel
    covers it, and gives numpy's numbers at states around the trims and saturating ones."""
    from tsdesign.autoland import design_baseline
    from tsdesign.lmi.gain_scheduling import VertexBlend

    bundle, recipe, step, _ = designed
    gs = _short(design_baseline(recipe, bundle, step.plant))
    assert isinstance(gs.design, VertexBlend)
    loop = _loop(gs, 5, 7, monkeypatch)
    ref, comp = _both(gs, loop)
    rng = np.random.default_rng(4)
    t = rng.uniform(0.0, 60.0, ref.z0.shape[0])
    for spread in (0.0, 0.2):
        z = ref.z0 + spread * rng.normal(size=ref.z0.shape) * np.maximum(np.abs(ref.z0), 1.0)
        a, b = _out(ref, t, z), _out(comp, t, z)
        for k in range(5):
            _close(a[k], b[k], f"baseline {OUTPUTS[k]} (spread {spread})")


def test_what_the_kernel_does_not_cover_is_left_to_numpy_and_the_record_says_why(runway_bundle, monkeypatch):
    import copy

    loop = _loop(runway_bundle, 2, 1, monkeypatch)
    for field, value, why in (("sensor", lambda t, x: x, "sensor"), ("reference", lambda t, x: x[:, :4], "guidance")):
        other = copy.copy(loop)
        setattr(other, field, value)
        assert landing_loop(other) is other and why in other.describe_rhs()
        assert other.describe_rhs().startswith("numpy (not compiled: ")


def test_the_square_solve_is_numpys_and_refuses_singular_systems():
    rng = np.random.default_rng(3)
    lu, x = np.empty((4, 5)), np.empty(4)
    for _ in range(50):
        A, b = rng.normal(size=(4, 4)), rng.normal(size=4)
        assert _solve_square(A, b, x, lu)
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-9, atol=1e-12)
    A[3] = 2.0 * A[1]  # rank 3: the minimum-norm least-squares solution is not a solve
    x[:] = 7.0
    assert not _solve_square(A, b, x, lu) and np.all(x == 7.0)
    assert not _solve_square(np.zeros((4, 4)), b, x, lu)


@pytest.mark.slow
def test_landings_by_the_compiled_and_numpy_right_hand_sides_agree(runway_bundle):
    """Two dispersed 6-DOF landings by both paths: the same outcomes, touchdown values within
    round-off's growth over a landing (the step-halving check's tolerance is 2 %)."""
    from tsdesign.landing.flight import fly_landings

    params = draw_runs(2, 5)
    fast, slow = fly_landings(runway_bundle, params), fly_landings(runway_bundle, params, compiled=False)
    for a, b in zip(fast, slow, strict=True):
        assert a["status"] == b["status"] == "touched down" and a["verdicts"] == b["verdicts"]
        for k in ("touchdown_x_m", "lateral_deviation_m", "sink_rate_m_s", "bank_rad", "sideslip_rad"):
            assert abs(a[k] - b[k]) <= 1e-6 * max(1.0, abs(b[k])), k


@pytest.mark.slow
def test_a_6dof_campaign_does_not_depend_on_its_batches(runway_bundle):
    """On the compiled path a run's record is the same alone and in a batch (bit for bit)."""
    from tsdesign.landing.campaign import run_campaign

    def strip(c):
        return json.dumps([{k: v for k, v in r.items() if k != "wall_s"} for r in c["runs"]], sort_keys=True)

    assert strip(run_campaign(runway_bundle, 3, seed=2, batch_size=1)) == strip(
        run_campaign(runway_bundle, 3, seed=2, batch_size=3))


@pytest.fixture(scope="module")
def protocol_baseline():
    """The benchmark's baseline under its protocol (the ILS receiver, the build-up, its turbulence), from 40 m."""
    from tsdesign.autoland import _design

    bundle, *_ = _design("a310_calc_baseline", False, protocol="calc")
    return dataclasses.replace(bundle, settings=dataclasses.replace(bundle.settings, start_gear_height_m=40.0,
                                                                    extra_time_s=5.0))


def _protocol_loop(bundle, runs, seed, monkeypatch):
    return _loop(bundle, runs, seed, monkeypatch, dispersions="calc")


def test_the_benchmarks_baseline_under_its_protocol_is_compiled_as_numpy_evaluates_it(protocol_baseline,
                                                                                       monkeypatch):
    """The baseline's loop (a law with states of its own, read through the ILS receiver, in the
    build-up and the benchmark's turbulence): ż, u_cmd and r at states around the trims, in the
    flare and decrab (the gear below 15 and 9 m) and far from them, with and without limits,
    with a wind offset, a diverged row and a take of a take; and without the ILS block (the true
    deviations); both flare holds."""
    from tsdesign.landing.compiled import CompiledBaselineLoop

    loop = _protocol_loop(protocol_baseline, 6, 11, monkeypatch)
    comp = landing_loop(loop)
    assert isinstance(comp, CompiledBaselineLoop) and comp.describe_rhs() == "compiled (numba)"
    rng = np.random.default_rng(2)
    R = loop.z0.shape[0]
    t = rng.uniform(0.0, 30.0, R)
    ih = list(loop.plant.state_names).index("h")
    low = loop.z0.copy()
    low[:3, ih] -= 32.0  # the gear near 8 m: flare and decrab
    flared = 0
    for base in (loop.z0, low):
        for spread in (0.0, 0.01, 0.2):
            z = base + spread * rng.normal(size=base.shape) * np.maximum(np.abs(base), 1.0)
            for free in (False, True):
                a, b = _out(loop, t, z, free=free), _out(comp, t, z, free=free)
                for k in range(3):
                    _close(a[k], b[k], f"{OUTPUTS[k]} (spread {spread}, free {free})")
        flared += int(np.sum(loop.plant.ground_clearance_m(base[:, :loop.n]) < 15.0))
    assert flared == 3
    _offset_and_diverged_row(loop, comp, t, z, rng, 3)
    idx = np.array([4, 1, 4, 0])
    sub_ref = loop.take(np.array([4, 1, 0])).take(np.array([0, 1, 0, 2]))
    sub = comp.take(np.array([4, 1, 0])).take(np.array([0, 1, 0, 2]))
    for k in range(3):
        _close(_out(sub_ref, t[idx], z[idx])[k], _out(sub, t[idx], z[idx])[k], f"{OUTPUTS[k]} of a take of a take")
    assert np.array_equal(sub(t[idx], z[idx]), comp(t, z)[idx])
    for settings in (dict(ils_model="agard", ils_noise_ua=None), dict(protocol="calc-true-states")):
        other = dataclasses.replace(protocol_baseline, settings=dataclasses.replace(protocol_baseline.settings,
                                                                                      **settings))
        ref = _protocol_loop(other, 3, 4, monkeypatch)
        c = landing_loop(ref)
        assert isinstance(c, CompiledBaselineLoop)
        zz = ref.z0 + 0.01 * rng.normal(size=ref.z0.shape) * np.maximum(np.abs(ref.z0), 1.0)
        for k in range(3):
            _close(_out(ref, t[:3], zz)[k], _out(c, t[:3], zz)[k], f"{OUTPUTS[k]} ({settings})")
    outputs_hold = dataclasses.replace(protocol_baseline, design=dataclasses.replace(protocol_baseline.design,
                                                                                     flare_holds="outputs"))
    ref = _protocol_loop(outputs_hold, 3, 4, monkeypatch)
    assert ref.law.flare_holds == "outputs"  # the design's reading reaches the law flown
    zz = ref.z0.copy()
    zz[:, ih] -= 32.0
    for k in range(3):
        _close(_out(ref, t[:3], zz)[k], _out(landing_loop(ref), t[:3], zz)[k], f"{OUTPUTS[k]} (holds: outputs)")


@pytest.mark.slow
def test_protocol_landings_of_the_baseline_by_both_right_hand_sides_agree(protocol_baseline):
    """Two protocol landings (from 40 m): the same outcomes, the benchmark's outputs within round-off's growth."""
    from tsdesign.landing.flight import fly_landings

    params = draw_runs(2, 5, dispersions="calc")
    fast, slow = fly_landings(protocol_baseline, params), fly_landings(protocol_baseline, params, compiled=False)
    for a, b in zip(fast, slow, strict=True):
        assert a["status"] == b["status"] == "touched down"
        for k in ("xtp_m", "vztp_ft_s", "ytp_m", "phi_deg", "sstp_deg"):
            assert abs(a[k] - b[k]) <= 1e-6 * max(1.0, abs(b[k])), k


def test_the_baselines_fused_rk4_substeps_are_the_numpy_steps_bit_for_bit(protocol_baseline, monkeypatch):
    """CompiledBaselineLoop.fused_substeps (one compiled call per output interval) against the
    stepper's numpy substeps on the same compiled right-hand side: rows with 1, 2 and 3 substeps,
    an inactive row (kept as it is), and in still air a row without airspeed (its NaNs carried
    alike; the pass stops such a row at the interval's start), the same states to the last bit."""
    import copy

    from tsdesign.sim.steppers.base import Stages
    from tsdesign.sim.steppers.rk4 import rk4_step

    rng = np.random.default_rng(7)
    dt, k = 0.05, 17
    sub = np.array([1, 2, 3, 2, 1])
    active = np.array([True, True, True, True, False])
    h = dt / np.maximum(sub, 1)
    loop = _protocol_loop(protocol_baseline, 5, 3, monkeypatch)
    still = copy.copy(loop)
    still.wind, still._tiled = None, {}
    for numpy_loop, airless in ((loop, None), (still, 3)):
        comp = landing_loop(numpy_loop)
        z = comp.z0 + 0.01 * rng.normal(size=comp.z0.shape) * np.maximum(np.abs(comp.z0), 1.0)
        if airless is not None:
            z[airless, :3] = 0.0
        ev = comp.evaluate(np.full(5, k * dt), z)
        assert (ev.left is not None and ev.left[3] is not None) == (airless is not None)
        f = Stages(comp, None)
        want = z.copy()
        for q in range(int(sub[active].max())):  # ExplicitStepper.advance's numpy branch, written out
            go = f.go = active & (q < sub)
            new = rk4_step(f, k * dt + q * h, want, h, k1=ev.zdot if q == 0 else None, hx=h[:, None])
            want = np.where(go[:, None], new, want)
        got, left = comp.fused_substeps("rk4", k * dt, h, z, sub, active, ev.zdot)
        assert np.array_equal(got, want, equal_nan=True) and np.array_equal(got[4], z[4])
        assert np.isnan(got[3]).any() == (airless is not None)
        assert left == sorted(f.left)
        assert comp.fused_substeps("ros2", k * dt, h, z, sub, active, ev.zdot) is None


def test_the_convergence_checks_two_levels_in_one_pass_are_the_two_passes_bit_for_bit(protocol_baseline,
                                                                                      monkeypatch):
    """Levels 0 and 1 of the step-halving check flown as one pass over the runs twice
    (Stepper.level_pair, on the compiled baseline's fused RK4) against the two passes flown one
    after the other: every record of four protocol landings the same (the wall time apart), and
    the pairing did run (a test that passed without it would show nothing)."""
    from tsdesign.landing.flight import fly_landings
    from tsdesign.sim.steppers.base import ExplicitStepper
    from tsdesign.sim.steppers.rk4 import RK4

    params = draw_runs(4, 3, dispersions="calc")
    made = []
    pair = ExplicitStepper.level_pair.__func__
    with monkeypatch.context() as m:
        m.setattr(ExplicitStepper, "level_pair", classmethod(lambda cls, *a: made.append(cls) or pair(cls, *a)))
        paired = fly_landings(protocol_baseline, params)
    assert made == [RK4]
    with monkeypatch.context() as m:
        m.setattr(RK4, "pairs_levels", classmethod(lambda cls, loop, hold: False))
        apart = fly_landings(protocol_baseline, params)

    def strip(runs):
        return json.dumps([{k: v for k, v in r.items() if k != "wall_s"} for r in runs], default=str)

    assert strip(paired) == strip(apart)
    assert all(r["status"] == "touched down" for r in paired)
