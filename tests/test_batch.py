"""Closed loops of many runs (tsdesign.sim.loop, closed_loop_batch): the same runs as
the single-run runtime, results independent of the batch, the convergence verdicts,
the stacked A310 plant against the one-aircraft model, and ROS2."""

from __future__ import annotations

import numpy as np
import pytest
from test_closed_loop import REF, LinearPlant, _plant_and_design

from tsdesign.aircraft.base import Trim
from tsdesign.sim import ClosedLoop, IntegrationSettings, PDCLaw, PlantRows, RunStatus, Wind, closed_loop
from tsdesign.sim import closed_loop_batch as _closed_loop_batch
from tsdesign.sim.references import Command, RampSequence
from tsdesign.sim.rows import matvec, matvec_transposed
from tsdesign.sim.steppers.ros2 import ROS2_GAMMA, ros2_step


class _Plants:
    """R linear plants ẋ = A_i x + B u with the test actuators (lag-free; position limits ±0.6 by default)."""

    def __init__(self, A: np.ndarray, B: np.ndarray, limits: float = 0.6):
        self.A, self.B, self.limits = A, B, limits
        one = LinearPlant(A[0], B, limits=limits)
        self.state_names, self.input_names, self.actuators = one.state_names, one.input_names, one.actuators

    def take(self, idx):
        return _Plants(self.A[idx], self.B, self.limits)

    def derivatives(self, t, x, u, wind=None):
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

    def reason(self, i):
        return "ended"


def _case(runs=4, seed=11):
    plant, ts, aug, d = _plant_and_design()
    rng = np.random.default_rng(seed)
    A = np.array([plant.A + 0.15 * rng.standard_normal(plant.A.shape) for _ in range(runs)])
    refs = [RampSequence([0.0, 0.0], [Command(0.2, 0, float(a), 2.0), Command(1.0, 1, float(b), 1.0)])
            for a, b in zip(rng.uniform(0.5, 1.5, runs), rng.uniform(-1.0, 1.0, runs), strict=True)]
    t_final = rng.uniform(3.0, 5.0, runs)
    return plant, ts, d, A, refs, t_final


def _batch(ts, d, A, B, refs, t_final, end=None, *, plants=None, reference=None, wind=None):
    """(loop, durations) of R runs of the linear plants A_i."""
    R = A.shape[0]
    n, m = B.shape
    law = PDCLaw(d, ts, offset=(np.zeros((R, n)), np.zeros((R, m))))
    return {"plants": plants or _Plants(A, B), "law": law, "reference": reference or _Refs(refs), "R": R, "n": n,
            "m": m, "end": end, "wind": wind, "t_final_s": t_final}


def closed_loop_batch(spec, ref_model, *, outputs, dt, anti_windup="back-calculation", integration=None,
                      method="rk4"):
    """The runs of ``spec`` (:func:`_batch`) as a ClosedLoop, flown by closed_loop_batch."""
    R, n, m = spec["R"], spec["n"], spec["m"]
    loop = ClosedLoop(PlantRows(spec["plants"]), spec["law"], ref_model, outputs, np.zeros((R, n)), np.zeros((R, m)),
                      spec["reference"], anti_windup=anti_windup, end=spec["end"], wind=spec["wind"])
    return _closed_loop_batch(loop, t_final_s=spec["t_final_s"], dt=dt, integration=integration, method=method)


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


def test_a_take_of_a_take_is_the_loop_built_from_those_runs(monkeypatch):
    """ClosedLoop.take indexes the blocks when first read (and a take of a take the first
    loop's once): its evaluation is the loop built from those runs, bit for bit, and a loop
    that is never read (a compiled Jacobian's tiled copies) never indexes them."""
    plant, ts, d, A, refs, t_final = _case(runs=5)
    R, n, m = 5, 3, 2

    def loop_of(idx):
        spec = _batch(ts, d, A[idx], plant.B, [refs[i] for i in idx], t_final[idx])
        return ClosedLoop(PlantRows(spec["plants"]), spec["law"], REF, ["x1", "x2"], np.zeros((idx.size, n)),
                          np.zeros((idx.size, m)), spec["reference"])

    whole = loop_of(np.arange(R))
    first, second = np.array([4, 1, 0, 2]), np.array([0, 1, 0, 3])
    taken = whole.take(first).take(second)
    rng = np.random.default_rng(3)
    z = taken.z0 + 0.4 * rng.standard_normal(taken.z0.shape)
    t = np.full(4, 0.7)
    direct = loop_of(first[second])
    for frozen in (False, True):
        a, b = taken.evaluate(t, z, frozen=frozen), direct.evaluate(t, z, frozen=frozen)
        for f in ("zdot", "u_cmd", "r", "K", "outside", "frozen"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    calls = []
    monkeypatch.setattr(_Plants, "take", lambda self, idx: calls.append(idx) or _Plants(self.A[idx], self.B))
    unread = whole.take(first).take(second)
    assert calls == [] and unread.runs == 4  # nothing indexed yet
    assert np.array_equal(unread.plant.model.A, A[first[second]]) and len(calls) == 1  # once, composed


def test_matvec_is_the_product_and_each_rows_own(rng):
    """matvec against numpy's @, and each row's bits the same alone, among 300 copies of
    itself, in a strided view and from a 2-D matrix (what makes a run independent of its batch)."""
    for a, b_ in ((27, 27), (4, 23), (4, 4), (1, 9)):
        A, x, A2 = rng.standard_normal((37, a, b_)), rng.standard_normal((37, b_)), rng.standard_normal((a, b_))
        y, y2 = matvec(A, x), matvec(A2, x)
        np.testing.assert_allclose(y, (A @ x[:, :, None])[:, :, 0], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(y2, x @ A2.T, rtol=1e-13, atol=1e-13)
        for i in (0, 5, 36):
            assert np.array_equal(matvec(A[i:i + 1], x[i:i + 1])[0], y[i])
            assert np.all(matvec(np.repeat(A[i:i + 1], 300, axis=0), np.repeat(x[i:i + 1], 300, axis=0)) == y[i])
            assert np.array_equal(matvec(A2, x[i:i + 1])[0], y2[i])
        assert np.array_equal(matvec(A[::3], x[::3]), y[::3])
        # the compiled product from each row's transpose (ROS2's W-matrices in the batch): the same
        # product, and a row's bits its own alone, among copies and in a strided view
        At = A.transpose(0, 2, 1)
        yt = matvec_transposed(At, x)
        np.testing.assert_allclose(yt, y, rtol=1e-13, atol=1e-13)
        for i in (0, 5, 36):
            assert np.array_equal(matvec_transposed(At[i:i + 1], x[i:i + 1])[0], yt[i])
            assert np.all(matvec_transposed(np.repeat(At[i:i + 1], 300, axis=0),
                                            np.repeat(x[i:i + 1], 300, axis=0)) == yt[i])
        assert np.array_equal(matvec_transposed(At[::3], x[::3]), yt[::3])


@pytest.mark.parametrize("method", ["rk4", "ros2"])
def test_dropping_the_rows_of_ended_runs_changes_no_number(monkeypatch, method):
    """The batch drops the rows of the runs that ended (COMPACT_FRACTION); with it and with
    no dropping at all every run's trajectory and integration record are bit for bit the
    same, runs ending at their end condition and at their own durations."""
    import tsdesign.sim.passes as passes

    plant, ts, d, A, refs, t_final = _case(runs=6, seed=5)
    level = np.array([0.3, 9.0, 0.5, 9.0, 0.4, 9.0])
    kw = dict(outputs=["x1", "x2"], dt=0.02, method=method,
              integration=IntegrationSettings(rtol=1e-3, max_step_s=0.01))
    takes = []
    real_take = ClosedLoop.take
    monkeypatch.setattr(ClosedLoop, "take", lambda self, idx: takes.append(len(idx)) or real_take(self, idx))
    dropped = closed_loop_batch(_batch(ts, d, A, plant.B, refs, t_final, end=_Above(level)), REF, **kw)
    assert any(k < 6 for k in takes)  # the batch did drop rows
    monkeypatch.setattr(passes, "COMPACT_FRACTION", 0.0)
    kept = closed_loop_batch(_batch(ts, d, A, plant.B, refs, t_final, end=_Above(level)), REF, **kw)
    assert sum(r.status == RunStatus.ENDED for r in dropped) >= 2 and len({r.t.size for r in dropped}) >= 4
    for a, b in zip(dropped, kept, strict=True):
        assert a.status == b.status and a.message == b.message and a.integration == b.integration
        assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u) and np.array_equal(a.u_command, b.u_command)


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
    with pytest.raises(ValueError, match="LSODA integrates one run"):
        closed_loop_batch(loop, REF, outputs=["x1", "x2"], dt=0.02, integration=IntegrationSettings(method="lsoda"))
    with pytest.raises(ValueError, match="method must be one of"):
        closed_loop_batch(loop, REF, outputs=["x1", "x2"], dt=0.02, method="lsoda")
    with pytest.raises(ValueError, match="anti_windup must be one of"):
        closed_loop_batch(loop, REF, outputs=["x1", "x2"], dt=0.02, anti_windup="freeze")
    with pytest.raises(ValueError, match="t_final_s"):
        closed_loop_batch(_batch(ts, d, A, plant.B, refs, np.array([1.0, -1.0])), REF, outputs=["x1", "x2"], dt=0.02)
    with pytest.raises(ValueError, match=r"t_final_s must have one value per run \(2 runs\).*shape \(3,\)"):
        closed_loop_batch(_batch(ts, d, A, plant.B, refs, np.array([1.0, 2.0, 3.0])), REF, outputs=["x1", "x2"],
                          dt=0.02)
    bad = _batch(ts, d, A, plant.B, refs, t_final)
    bad["law"] = PDCLaw(d, ts, offset=(np.zeros((3, 3)), np.zeros((3, 2))))
    with pytest.raises(ValueError, match=r"law's offsets have 3 rows; the loop has 2 runs"):
        closed_loop_batch(bad, REF, outputs=["x1", "x2"], dt=0.02)


@pytest.mark.parametrize("channel", ["longitudinal", "runway"])
def test_the_a310_batch_plant_is_the_one_aircraft_model_per_run(rng, channel):
    """Mass, inertia, c.g. and density differ per run: the stacked-parameter model gives each
    run's derivatives and gear clearance as its own aircraft does (plane of symmetry and 6-DOF)."""
    from tsdesign.landing.benchmark import draw_runs
    from tsdesign.landing.flight import flight_model

    plants = [flight_model("a310", p, channel) for p in draw_runs(5, 4)]
    batch = type(plants[0]).stack(plants)
    if channel == "runway":
        tr = [p.crab_trim(flight_path_angle_rad=-0.05, altitude_m=150.0, wind_ned_m_s=(-3.0, 4.0, 0.0))
              for p in plants]
        n, m, nw = 12, 4, 3
    else:
        tr = [p.trim(flight_path_angle_rad=-0.05, altitude_m=150.0) for p in plants]
        n, m, nw = 6, 2, 2
    X = np.array([t.x for t in tr]) + rng.normal(0.0, 0.05, (5, n))
    U = np.array([t.u for t in tr]) + rng.normal(0.0, 0.01, (5, m))
    W = rng.normal(0.0, 3.0, (5, nw))
    one = np.array([p.derivatives(0.0, x, u, w) for p, x, u, w in zip(plants, X, U, W, strict=True)])
    np.testing.assert_allclose(batch.derivatives(np.zeros(5), X, U, W), one, rtol=1e-13, atol=1e-12)
    clear = np.array([float(p.ground_clearance_m(x)) for p, x in zip(plants, X, strict=True)])
    np.testing.assert_allclose(batch.ground_clearance_m(X), clear, rtol=1e-13)
    sub = batch.take(np.array([4, 1]))
    np.testing.assert_allclose(sub.derivatives(np.zeros(2), X[[4, 1]], U[[4, 1]], W[[4, 1]]), one[[4, 1]],
                               rtol=1e-13, atol=1e-12)
    # take() indexes the stacked parameters: bit for bit the plant built from those runs
    # (repeats and takes of takes included, as the loop's tiled Jacobians use them)
    idx = np.array([4, 1, 4, 0])
    built = type(plants[0]).stack([plants[i] for i in idx])
    taken = batch.take(np.array([4, 1, 0])).take(np.array([0, 1, 0, 2]))
    np.testing.assert_array_equal(taken.derivatives(np.zeros(4), X[idx], U[idx], W[idx]),
                                  built.derivatives(np.zeros(4), X[idx], U[idx], W[idx]))
    same = batch.take(np.array([2, 2]))  # one run twice: its parameters are floats again, as when built
    assert same.full.params == type(plants[0]).stack([plants[2], plants[2]]).full.params
    assert same.full.params.mass_kg == plants[2].full.params.mass_kg and isinstance(same.full.params.mass_kg, float)
    # a run that cannot be evaluated (NaN state; no airspeed) gives NaN rows, the others their numbers, and
    # the plant block says why for the row it could not evaluate (the one-aircraft model raises there: one
    # diverging run must not stop its batch)
    Xb = X.copy()
    Xb[1, 0] = np.nan
    Xb[3, :3] = 0.0
    W0 = W.copy()
    W0[3] = 0.0
    with pytest.raises(ValueError, match="airspeed must be positive"):
        plants[3].derivatives(0.0, Xb[3], U[3], W0[3])
    block = PlantRows(batch)
    full, left = block.evaluate(np.zeros(5), X, U, W0)
    assert left is None
    got, left = block.evaluate(np.zeros(5), Xb, U, W0)
    assert np.all(np.isnan(got[[1, 3]]))
    np.testing.assert_array_equal(got[[0, 2, 4]], full[[0, 2, 4]])
    assert left[3] is not None and "airspeed must be positive" in left[3] and left[0] is None


# -- ROS2: the batch's stiff method -------------------------------------------------------------

def _pendulum(t, y):
    return np.column_stack([y[:, 1], -np.sin(y[:, 0]) + 0.3 * np.cos(t)])


def test_ros2_is_second_order_whatever_its_w_matrix(rng):
    """The W-method property: the exact Jacobian, a random matrix or zero in I − γhA all give
    global errors that fall 4× per halved step (against a 1e-12 reference)."""
    from scipy.integrate import solve_ivp

    y0 = np.array([1.0, 0.0])
    ref = solve_ivp(lambda t, y: _pendulum(np.array([t]), y[None])[0], (0.0, 2.0), y0, rtol=1e-12, atol=1e-13).y[:, -1]
    mats = [np.array([[0.0, 1.0], [-np.cos(1.0), 0.0]]), rng.standard_normal((2, 2)), np.zeros((2, 2))]
    errs = []
    for n in (40, 80, 160):
        h = np.full(3, 2.0 / n)
        M = np.linalg.inv(np.eye(2)[None] - ROS2_GAMMA * h[:, None, None] * np.array(mats))
        y = np.tile(y0, (3, 1))
        for k in range(n):
            y = ros2_step(_pendulum, k * h, y, h, M)
        errs.append(np.abs(y - ref).max(axis=1))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 3.3) & (ratios < 4.8)), ratios


def test_ros2_follows_a_stiff_time_varying_solution_with_its_time_derivative():
    """Prothero–Robinson y' = λ(y − sin t) + cos t, λ = −1000, y(0) = 0, exact y = sin t: with
    ∂f/∂t in the stages (the autonomous form) the error at t = 1 is second order and 1e-4 at
    h = 20 ms; without it the stiff solution lags by O(h) (≈ 7e-3 there, first order)."""
    lam = -1000.0

    def f(t, y):
        return lam * (y - np.sin(t)[:, None]) + np.cos(t)[:, None]

    def run(n, with_ft):
        h = np.full(1, 1.0 / n)
        M = np.array([[[1.0 / (1.0 - ROS2_GAMMA * h[0] * lam)]]])
        y = np.zeros((1, 1))
        for k in range(n):
            t = k * h
            ft = (-lam * np.cos(t) - np.sin(t))[:, None] if with_ft else None
            y = ros2_step(f, t, y, h, M, ft=ft)
        return abs(y[0, 0] - np.sin(1.0))

    e = [run(n, True) for n in (50, 100, 200)]
    assert e[0] < 2e-4 and e[0] / e[1] > 3.5 and e[1] / e[2] > 3.5
    lag = [run(n, False) for n in (50, 100)]
    assert lag[0] > 30 * e[0] and 1.7 < lag[0] / lag[1] < 2.3


def test_ros2_damps_a_stiff_mode_in_one_step():
    """L-stability: y' = λy with hλ = −1e8 leaves |y₁| ≲ 1/(hλ) of y₀ (RK4 would multiply it by ~1e31)."""
    lam, h = -1e9, np.array([0.1])
    M = np.array([[[1.0 / (1.0 - ROS2_GAMMA * h[0] * lam)]]])
    y1 = ros2_step(lambda t, y: lam * y, np.zeros(1), np.ones((1, 1)), h, M)
    assert abs(y1[0, 0]) < 1e-7


class _FixedGains:
    """design.gains_rows for a law with one gain pair (the stiff loop's u = -1000 (x - r))."""

    def __init__(self, K, N):
        self.K, self.N = K, N

    def gains_rows(self, beta):
        R = beta.shape[0]
        return np.broadcast_to(self.K, (R, *self.K.shape)), np.broadcast_to(self.N, (R, *self.N.shape))


def test_ros2_flies_a_1000_rad_s_loop_at_the_output_interval_and_matches_a_stiff_solver():
    """Three runs of the 1000 rad/s loop (test_closed_loop) with perturbed plants, one ROS2
    step per 20 ms output interval (|λ|h ≈ 20; RK4 there needs 15 substeps): converged under
    the step-halving check and within 1e-3 of Radau at rtol 1e-10; each run bitwise the same
    alone."""
    from scipy.integrate import solve_ivp
    from test_closed_loop import _stiff_loop

    plant, law, A0, K = _stiff_loop()
    rng = np.random.default_rng(5)
    A = np.array([A0 + 0.2 * rng.standard_normal((2, 2)) for _ in range(3)])
    design = _FixedGains(K, 1000.0 * np.eye(2))
    refs = [RampSequence([0.0, 0.0], [Command(0.0, 0, float(a), 5.0), Command(0.1, 1, -0.5, 5.0)])
            for a in (1.0, 0.6, 1.4)]

    def batch(idx):
        R = len(idx)
        spec = _batch(law.ts, design, A[idx], np.eye(2), [refs[i] for i in idx], np.full(R, 1.0),
                      plants=_Plants(A[idx], np.eye(2), 1e9))
        return spec

    kw = dict(outputs=["x1", "x2"], dt=0.02, anti_windup="none")
    runs = closed_loop_batch(batch([0, 1, 2]), REF, **kw, method="ros2")
    for i, r in enumerate(runs):
        assert r.status == RunStatus.FLOWN and r.integration["converged"] and "ros2" in r.integration["method"]
        sol = solve_ivp(lambda t, x, i=i: (A[i] - 1000.0 * np.eye(2)) @ x + 1000.0 * refs[i](t), (0.0, 1.0),
                        np.zeros(2), method="Radau", t_eval=r.t, rtol=1e-10, atol=1e-12, max_step=0.005)
        np.testing.assert_allclose(r.x, sol.y.T, atol=1e-3)
    alone = closed_loop_batch(batch([1]), REF, **kw, method="ros2")[0]
    assert np.array_equal(alone.x, runs[1].x) and alone.integration == runs[1].integration
    with pytest.raises(ValueError, match="method must be one of"):
        closed_loop_batch(batch([0]), REF, **kw, method="bdf")


def test_the_limit_pattern_flags_exactly_the_clipped_terms_of_the_actuator_rates():
    """ActuatorSet.limit_pattern marks a channel where rates() clips: the command beyond a
    position limit, or the lag's rate beyond the rate limit (what renews ROS2's matrix)."""
    from tsdesign.aircraft.actuators import ActuatorSet, ActuatorSpec

    act = ActuatorSet((ActuatorSpec("a", 0.1, -1.0, 1.0, 2.0, False), ActuatorSpec("b", 0.5, 0.0, 2.0, 10.0, False)))
    lo, hi = act.limits(np.zeros(2))
    delta = np.array([[0.0, 1.0], [0.9, 1.0], [0.0, 1.0]])
    command = np.array([[1.5, 1.0], [0.9, -0.5], [0.1, 1.2]])
    pat = act.limit_pattern(delta, command, lo, hi)
    # row 0: a above its limit, and its rate (1 - 0)/0.1 = 10 > 2; row 1: b below its limit (rate -2 < 10);
    # row 2: a's rate 1 < 2, b's 0.4: nothing clipped
    np.testing.assert_array_equal(pat, [[True, False, False, False, True, False, False, False],
                                        [False, False, False, True, False, False, False, False],
                                        [False] * 8])
    clipped = act.rates(delta, command, lo, hi) != (np.clip(command, lo, hi) - delta) * np.array([10.0, 2.0])
    np.testing.assert_array_equal(clipped, pat[:, 4:6] | pat[:, 6:8])


class _WindPlants(_Plants):
    """The linear plants with an additive wind, ẋ = A_i x + B u + w (w has the state's size)."""

    def take(self, idx):
        return _WindPlants(self.A[idx], self.B, self.limits)

    def derivatives(self, t, x, u, wind=None):
        return matvec(self.A, x) + matvec(self.B, u) + wind


class _RampWind:
    """w(t) = c_i · max(0, t − t0_i) per run (one kink), with its rate; ``rated`` False hides the rate."""

    def __init__(self, c, t0, rated=True):
        self.c, self.t0, self.rated = np.asarray(c, float), np.asarray(t0, float), rated
        if rated:
            self.rate = lambda t: self.c * (np.asarray(t)[:, None] >= self.t0[:, None])

    runs = property(lambda self: self.c.shape[0])

    def take(self, idx):
        return _RampWind(self.c[idx], self.t0[idx], self.rated)

    def __call__(self, t):
        return self.c * np.maximum(0.0, np.asarray(t)[:, None] - self.t0[:, None])


def test_ros2_takes_the_time_derivative_from_the_winds_rate_and_the_jacobian():
    """A stiff loop (the 1000 rad/s one) driven only by a ramping wind: ROS2 with ∂ż/∂t =
    (∂ż/∂w)·ẇ (no extra evaluation per step) meets Radau as closely as with the forward
    difference in t; the Jacobian's wind columns are ∂ż/∂w = [I; 0], and a Jacobian of some
    rows is bitwise those rows of the batch's."""
    from scipy.integrate import solve_ivp
    from test_closed_loop import _stiff_loop

    from tsdesign.sim.jacobian import jacobian

    plant, law, A0, K = _stiff_loop()
    rng = np.random.default_rng(8)
    A = np.array([A0 + 0.2 * rng.standard_normal((2, 2)) for _ in range(3)])
    c, t0 = rng.uniform(-2.0, 2.0, (3, 2)), np.array([0.1, 0.33, 0.5])
    design = _FixedGains(K, 1000.0 * np.eye(2))

    class _Still:  # r = 0: the wind is the only time dependence
        time_varying = False

        def take(self, idx):
            return self

        def __call__(self, t, x):
            return np.zeros((x.shape[0], 2))

    def loop(rated):
        return _batch(law.ts, design, A, np.eye(2), None, np.full(3, 1.0), plants=_WindPlants(A, np.eye(2), 1e9),
                      reference=_Still(), wind=Wind(_RampWind(c, t0, rated)))

    kw = dict(outputs=["x1", "x2"], dt=0.02, anti_windup="none", method="ros2")
    by_rate = closed_loop_batch(loop(True), REF, **kw)
    by_difference = closed_loop_batch(loop(False), REF, **kw)
    for i in range(3):
        sol = solve_ivp(lambda t, x, i=i: (A[i] - 1000.0 * np.eye(2)) @ x + c[i] * max(0.0, t - t0[i]), (0.0, 1.0),
                        np.zeros(2), method="Radau", t_eval=by_rate[i].t, rtol=1e-10, atol=1e-12, max_step=0.005)
        err_rate = np.max(np.abs(by_rate[i].x - sol.y.T))
        err_diff = np.max(np.abs(by_difference[i].x - sol.y.T))
        assert by_rate[i].status == RunStatus.FLOWN and by_rate[i].integration["converged"]
        assert err_rate < 1e-3 * np.max(np.abs(sol.y)) and err_rate < 2.0 * err_diff + 1e-12
    spec = loop(True)
    rhs = ClosedLoop(PlantRows(spec["plants"]), spec["law"], REF, ["x1", "x2"], np.zeros((3, 2)), np.zeros((3, 2)),
                     spec["reference"], anti_windup="none", wind=spec["wind"])
    z = rng.standard_normal(rhs.z0.shape)
    t = np.full(3, 0.4)
    J, Jw = jacobian(rhs, t, z, free=False, wind_columns=2)
    np.testing.assert_allclose(Jw[:, :2, :], np.broadcast_to(np.eye(2), (3, 2, 2)), atol=1e-6)
    np.testing.assert_allclose(Jw[:, 2:, :], 0.0, atol=1e-6)
    np.testing.assert_allclose(J[:, :2, :2], A - 1000.0 * np.eye(2), rtol=1e-5, atol=1e-3)
    rows = np.array([2, 0])
    Jr, Jwr = jacobian(rhs, t, z, free=False, wind_columns=2, rows=rows)
    assert np.array_equal(Jr, J[rows]) and np.array_equal(Jwr, Jw[rows])


@pytest.mark.parametrize("method", ["rk4", "ros2"])
def test_a_run_that_diverges_stops_alone_and_leaves_its_batch_unchanged(method):
    """One run's plant is violently unstable (+400 /s).  RK4 (steps from the spectral radius)
    follows it until its state overflows inside a step, its inputs on their limits under
    back-calculation: the run ends non-finite, never as an exception.  ROS2 at 20 ms would damp
    that mode (L-stability: both halvings agree on a decay): the run is stopped as unresolved,
    not converged.  Every other run is bitwise what it is in a batch without it."""
    plant, ts, d, A, refs, t_final = _case(runs=3)
    A = A.copy()
    A[1] = A[1] + 400.0 * np.eye(A.shape[1])
    kw = dict(outputs=["x1", "x2"], dt=0.02, method=method,
              integration=IntegrationSettings(method="rk4", max_refinements=1, max_substeps=100000))
    runs = closed_loop_batch(_batch(ts, d, A, plant.B, refs, t_final), REF, **kw)
    assert runs[1].status in (RunStatus.NUMERICALLY_UNSTABLE, RunStatus.NOT_CONVERGED)
    assert ("non-finite" if method == "rk4" else "faster than ROS2 resolves") in runs[1].message
    keep = np.array([0, 2])
    alone = closed_loop_batch(_batch(ts, d, A[keep], plant.B, [refs[i] for i in keep], t_final[keep]), REF, **kw)
    for j, i in enumerate(keep):
        assert runs[i].status == RunStatus.FLOWN
        assert np.array_equal(runs[i].x, alone[j].x) and runs[i].integration == alone[j].integration


def test_a_pass_record_array_is_a_writable_zero_float_array_of_its_shape():
    """record_array (tsdesign.sim.passes): small and large (an anonymous mapping on Linux) alike."""
    from tsdesign.sim.passes import record_array

    for shape in ((3, 4, 5), (40, 3001, 30)):  # 480 B and 29 MB
        a = record_array(shape)
        assert a.shape == shape and a.dtype == np.float64 and a.flags.writeable and not a.any()
        a[:, 2] = 1.5
        assert a.sum() == 1.5 * shape[0] * shape[2]
        b = a[np.array([2, 0])]  # a take copies into ordinary memory
        assert np.array_equal(b[1], a[0]) and b.base is not a
