"""Batched closed loops (tsdesign.sim.batch): the same runs as the single-run
runtime, results independent of the batch, the convergence verdicts, and the
A310 batch plant against the one-aircraft model."""

from __future__ import annotations

import numpy as np
import pytest
from test_closed_loop import REF, LinearPlant, _plant_and_design

from tsdesign.aircraft.base import Trim
from tsdesign.sim import IntegrationSettings, PDCLaw, RunStatus, closed_loop
from tsdesign.sim.batch import BatchLoop, BatchPDCLaw, closed_loop_batch, matvec
from tsdesign.sim.references import Command, RampSequence


class _Plants:
    """R linear plants ẋ = A_i x + B u with the test actuators (limits ±0.6, lag-free)."""

    def __init__(self, A: np.ndarray, B: np.ndarray):
        self.A, self.B = A, B
        one = LinearPlant(A[0], B, limits=0.6)
        self.state_names, self.input_names, self.actuators = one.state_names, one.input_names, one.actuators

    def take(self, idx):
        return _Plants(self.A[idx], self.B)

    def derivatives(self, t, x, u, wind):
        return matvec(self.A, x) + matvec(self.B, u)


class _Refs:
    """One RampSequence per run, evaluated row by row."""

    def __init__(self, refs):
        self.refs = refs

    def take(self, idx):
        return _Refs([self.refs[i] for i in idx])

    def __call__(self, t, x):
        return np.array([r(float(tt)) for r, tt in zip(self.refs, t, strict=True)])


class _Above:
    """Ends a run when x1 passes a level of its own."""

    def __init__(self, level):
        self.level = np.asarray(level, float)

    def take(self, idx):
        return _Above(self.level[idx])

    def __call__(self, t, x):
        return x[:, 0] > self.level


def _case(runs=4, seed=11):
    plant, ts, aug, d = _plant_and_design()
    rng = np.random.default_rng(seed)
    A = np.array([plant.A + 0.15 * rng.standard_normal(plant.A.shape) for _ in range(runs)])
    refs = [RampSequence([0.0, 0.0], [Command(0.2, 0, float(a), 2.0), Command(1.0, 1, float(b), 1.0)])
            for a, b in zip(rng.uniform(0.5, 1.5, runs), rng.uniform(-1.0, 1.0, runs), strict=True)]
    t_final = rng.uniform(3.0, 5.0, runs)
    return plant, ts, d, A, refs, t_final


def _batch(ts, d, A, B, refs, t_final, end=None):
    R = A.shape[0]
    n, m = B.shape
    law = BatchPDCLaw(d, ts, np.zeros((R, n)), np.zeros((R, m)))
    return BatchLoop(_Plants(A, B), law, _Refs(refs), np.zeros((R, n)), np.zeros((R, m)), t_final, end=end)


def _single(plant, ts, d, A, ref, t_final, settings):
    p = LinearPlant(A, plant.B, limits=0.6)
    n, m = plant.B.shape
    trim = Trim(np.zeros(n), np.zeros(m), 0.0, p.state_names, p.input_names, {})
    return closed_loop(p, PDCLaw(d, ts, offset=(np.zeros(n), np.zeros(m))), REF, outputs=["x1", "x2"], trim=trim,
                       reference=ref, t_final=t_final, dt=0.02, integration=settings)


@pytest.mark.parametrize("anti_windup", ["back-calculation", "clamp", "none"])
def test_a_batch_flies_each_run_as_the_single_run_runtime_does(anti_windup):
    """Same substeps (each run's own spectral radius), same check: the batch's runs equal
    closed_loop's RK4 runs to round-off, saturated inputs and anti-windup included."""
    plant, ts, d, A, refs, t_final = _case()
    settings = IntegrationSettings(method="rk4", rtol=1e-3)
    loop = _batch(ts, d, A, plant.B, refs, t_final)
    runs = closed_loop_batch(loop, REF, outputs=["x1", "x2"], dt=0.02, anti_windup=anti_windup,
                             integration=settings)
    assert len(runs) == 4 and any(r.saturated.any() for r in runs)
    for i, r in enumerate(runs):
        one = closed_loop(LinearPlant(A[i], plant.B, limits=0.6), PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2))),
                          REF, outputs=["x1", "x2"], trim=Trim(np.zeros(3), np.zeros(2), 0.0, ("x1", "x2", "x3"),
                                                                ("u1", "u2"), {}),
                          reference=refs[i], t_final=float(t_final[i]), dt=0.02, anti_windup=anti_windup,
                          integration=settings)
        assert r.status == one.status and (anti_windup == "clamp" or r.status == RunStatus.FLOWN)
        assert r.integration["refinements"] == one.integration["refinements"]
        assert r.integration["step_min_s"] == pytest.approx(one.integration["step_min_s"])
        np.testing.assert_allclose(r.t, one.t)
        np.testing.assert_allclose(r.x, one.x, rtol=1e-9, atol=1e-11)
        np.testing.assert_array_equal(r.saturated, one.saturated)
        assert r.saturated_fraction == pytest.approx(one.metrics()["saturated_fraction"])


def test_a_runs_result_does_not_depend_on_its_batch():
    plant, ts, d, A, refs, t_final = _case(runs=5)
    whole = closed_loop_batch(_batch(ts, d, A, plant.B, refs, t_final), REF, outputs=["x1", "x2"], dt=0.02)
    for idx in ([3], [4, 0], [1, 2, 3]):
        idx = np.array(idx)
        part = closed_loop_batch(_batch(ts, d, A[idx], plant.B, [refs[i] for i in idx], t_final[idx]), REF,
                                 outputs=["x1", "x2"], dt=0.02)
        for j, i in enumerate(idx):
            assert np.array_equal(part[j].x, whole[i].x) and np.array_equal(part[j].u, whole[i].u)
            assert part[j].integration == whole[i].integration


def test_batch_verdicts_ended_and_not_converged():
    plant, ts, d, A, refs, t_final = _case()
    level = np.array([0.3, 0.5, 9.0, 0.4])  # run 2 never gets there
    runs = closed_loop_batch(_batch(ts, d, A, plant.B, refs, t_final, end=_Above(level)), REF,
                             outputs=["x1", "x2"], dt=0.02)
    assert [r.status for r in runs] == [RunStatus.ENDED, RunStatus.ENDED, RunStatus.FLOWN, RunStatus.ENDED]
    for r, lv in zip(runs, level, strict=True):
        if r.status == RunStatus.ENDED:  # stopped at the first output sample past the level
            assert r.x[-1, 0] > lv and np.all(r.x[:-1, 0] <= lv) and "ended at t" in r.message
    strict = closed_loop_batch(_batch(ts, d, A, plant.B, refs, t_final), REF, outputs=["x1", "x2"], dt=0.02,
                               integration=IntegrationSettings(rtol=1e-15, max_refinements=1))
    assert all(r.status == RunStatus.NOT_CONVERGED and "not converged" in r.message for r in strict)


def test_batch_refuses_what_it_does_not_integrate():
    plant, ts, d, A, refs, t_final = _case(runs=2)
    loop = _batch(ts, d, A, plant.B, refs, t_final)
    with pytest.raises(ValueError, match="RK4 only"):
        closed_loop_batch(loop, REF, outputs=["x1", "x2"], dt=0.02, integration=IntegrationSettings(method="lsoda"))
    with pytest.raises(ValueError, match="anti_windup must be one of"):
        closed_loop_batch(loop, REF, outputs=["x1", "x2"], dt=0.02, anti_windup="freeze")
    with pytest.raises(ValueError, match="t_final_s"):
        closed_loop_batch(_batch(ts, d, A, plant.B, refs, np.array([1.0, -1.0])), REF, outputs=["x1", "x2"], dt=0.02)
    with pytest.raises(ValueError, match=r"BatchLoop.t_final_s must have one value per run \(2 runs.*shape \(3,\)"):
        closed_loop_batch(_batch(ts, d, A, plant.B, refs, np.array([1.0, 2.0, 3.0])), REF, outputs=["x1", "x2"],
                          dt=0.02)
    bad = _batch(ts, d, A, plant.B, refs, t_final)
    bad.law.x0 = bad.law.x0[:1]
    with pytest.raises(ValueError, match=r"BatchLoop.law.x0 must have one row per run"):
        closed_loop_batch(bad, REF, outputs=["x1", "x2"], dt=0.02)


def test_the_a310_batch_plant_is_the_one_aircraft_model_per_run(rng):
    """Mass, inertia, c.g. and density differ per run: the stacked-parameter model gives each
    run's derivatives and gear clearance as its own aircraft does."""
    from tsdesign.landing.benchmark import draw_runs
    from tsdesign.landing.flight import _BatchPlant, _plant

    plants = [_plant("a310", p) for p in draw_runs(5, 4)]
    batch = _BatchPlant(plants)
    tr = [p.trim(flight_path_angle_rad=-0.05, altitude_m=150.0) for p in plants]
    X = np.array([t.x for t in tr]) + rng.normal(0.0, 0.05, (5, 6))
    U = np.array([t.u for t in tr]) + rng.normal(0.0, 0.01, (5, 2))
    W = rng.normal(0.0, 3.0, (5, 2))
    one = np.array([p.derivatives(0.0, x, u, w) for p, x, u, w in zip(plants, X, U, W, strict=True)])
    np.testing.assert_allclose(batch.derivatives(np.zeros(5), X, U, W), one, rtol=1e-13, atol=1e-12)
    clear = np.array([float(p.ground_clearance_m(x)) for p, x in zip(plants, X, strict=True)])
    np.testing.assert_allclose(batch.ground_clearance_m(X), clear, rtol=1e-13)
    sub = batch.take(np.array([4, 1]))
    np.testing.assert_allclose(sub.derivatives(np.zeros(2), X[[4, 1]], U[[4, 1]], W[[4, 1]]), one[[4, 1]],
                               rtol=1e-13, atol=1e-12)
