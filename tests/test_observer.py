"""The TS observer (tsdesign.lmi.observer, docs/observer.md): its decay against eigenvalues and a
switching simulation, the separation of the observer-based loop against python-control, and its
refusals."""

from __future__ import annotations

import numpy as np
import pytest
from noise_paths import noise_walk
from scipy.linalg import expm

from tsdesign.errors import InfeasibleDesign, InvalidInput
from tsdesign.lmi import ReferenceModel, model_reference, synthesize
from tsdesign.lmi.analysis import frozen_closed_loop, hinf_norm
from tsdesign.lmi.observer import design_observer, observer_loop
from tsdesign.polytope.ts_model import GridWeights, TSModel


def _ts(seed: int = 4, spread: float = 0.3, n: int = 3) -> TSModel:
    rng = np.random.default_rng(seed)
    A0, B0 = rng.standard_normal((n, n)), rng.standard_normal((n, 1))
    A = np.stack([A0 + spread * rng.standard_normal((n, n)) for _ in range(2)])
    B = np.stack([B0 + spread * rng.standard_normal((n, 1)) for _ in range(2)])
    names = tuple(f"x{k + 1}" for k in range(n))
    return TSModel(A, B, [GridWeights("x1", np.array([-1.0, 1.0]), np.eye(2))], names, ("u",), premise_states=("x1",))


def test_the_observer_error_decays_at_its_certified_rate_at_every_vertex_and_when_switching():
    ts = _ts()
    obs = design_observer(ts, ["x1"], decay_rad_s=1.6)
    assert obs.measured == ("x1",) and obs.C.shape == (1, 3)
    for i in range(ts.n_vertices):  # each frozen error loop: eigenvalues left of -α
        assert np.max(np.linalg.eigvals(ts.A[i] - obs.L[i] @ obs.C).real) <= -1.6 + 1e-6
    rng = np.random.default_rng(0)
    Es = [expm((ts.A[i] - obs.L[i] @ obs.C) * 0.05) for i in range(ts.n_vertices)]
    for _ in range(10):  # switching every 0.05 s at random: V = e'Pe within e^{-2αt} V(0)
        e = rng.standard_normal(3)
        V0 = e @ obs.P @ e
        for k in range(1, 201):
            e = Es[int(rng.integers(0, 2))] @ e
            assert e @ obs.P @ e <= V0 * np.exp(-2 * 1.6 * 0.05 * k) * (1 + 1e-9)
    assert obs.gain_bound == pytest.approx(max(np.linalg.norm(x, 2) for x in obs.L))
    assert obs.gain_bound > 0.1  # the plant alone does not decay this fast: the gains do work
    assert max(np.max(np.linalg.eigvals(ts.A[i]).real) for i in range(2)) > -1.6


def test_the_observer_based_loop_separates_and_keeps_the_reference_to_z_gain():
    """Frozen at a vertex: the loop (ξ, e)'s poles are the state-feedback loop's and the
    observer's, and its H∞ gain from w_a to z is the state-feedback loop's (python-control)."""
    ts = _ts()
    aug = model_reference(ts, ReferenceModel([[-0.5]], [[0.5]], [[1.0]]), outputs=["x1"])
    d = synthesize(aug, condition="quadratic")
    obs = design_observer(ts, ["x1"], decay_rad_s=1.6)
    for beta in (np.array([1.0, 0.0]), np.array([0.3, 0.7])):
        A, B, C, D = observer_loop(d, aug, obs, beta)
        A_cl = frozen_closed_loop(d, aug, beta)[0]
        A_err = np.tensordot(beta, ts.A, 1) - obs.gains(beta) @ obs.C
        got = np.sort_complex(np.linalg.eigvals(A))
        want = np.sort_complex(np.concatenate([np.linalg.eigvals(A_cl), np.linalg.eigvals(A_err)]))
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-9)
        sf = hinf_norm(*frozen_closed_loop(d, aug, beta), tol=1e-9)
        assert hinf_norm(A, B, C, D, tol=1e-9) == pytest.approx(sf, rel=1e-6)
        assert sf <= d.gamma * (1 + 1e-4)


def test_a_faster_observer_needs_larger_gains():
    ts = _ts()
    slow, fast = (design_observer(ts, ["x1"], decay_rad_s=a) for a in (1.2, 2.0))
    assert fast.gain_bound > slow.gain_bound


def test_observer_refusals():
    ts = _ts()
    with pytest.raises(InvalidInput, match=r"premises \['x1'\] are not measured"):
        design_observer(ts, ["x2", "x3"])
    with pytest.raises(InvalidInput, match="measured must name states"):
        design_observer(ts, ["x9"])
    # an unstable mode that the measured state does not see cannot be estimated
    A = np.stack([np.array([[-1.0, 0.0], [0.0, 0.5]])] * 2)
    B = np.ones((2, 2, 1))
    blind = TSModel(A, B, [GridWeights("x1", np.array([-1.0, 1.0]), np.eye(2))], ("x1", "x2"), ("u",),
                    premise_states=("x1",))
    with pytest.raises(InfeasibleDesign, match="observer"):
        design_observer(blind, ["x1"], decay_rad_s=0.1)


def test_an_f16_without_its_rate_gyro_gets_an_observer_for_q():
    """The F-16's TS model (its premises V, alpha, theta, h measured), q estimated: every vertex's
    error loop decays at the certified 1 rad/s."""
    from tsdesign.recipe import load_recipe
    from tsdesign.stages import build_polytope

    ts = build_polytope(load_recipe("f16_mrc_hinf"), progress=False).ts_model
    obs = design_observer(ts, ["V", "alpha", "theta", "h"], decay_rad_s=1.0)
    worst = max(float(np.max(np.linalg.eigvals(ts.A[i] - obs.L[i] @ obs.C).real)) for i in range(ts.n_vertices))
    assert worst <= -1.0 + 1e-6
    assert obs.as_dict()["estimated"] == ["q"]


# -- the estimator as a block of the simulated loop --------------------------------------------------

def _linear_loop_parts():
    from test_closed_loop import REF, _plant_and_design, _trim

    plant, ts, aug, d = _plant_and_design()
    obs = design_observer(ts, ["x1", "x2"], decay_rad_s=1.5)
    return plant, ts, aug, d, obs, REF, _trim(plant)


def test_the_reference_does_not_excite_the_estimation_error_in_flight():
    """On a linear plant the TS model is exact, so from x̂(0) = x(0) the estimate stays on the state
    and the flight with the estimator is the full-state flight (to integration error)."""
    from tsdesign.sim import PDCLaw, closed_loop
    from tsdesign.sim.estimator import Estimator
    from tsdesign.sim.references import Command, RampSequence

    plant, ts, aug, d, obs, REF, trim = _linear_loop_parts()
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0, 0.5), Command(1.0, 1, -0.5, 0.5)])
    kw = dict(outputs=["x1", "x2"], trim=trim, reference=ref, t_final=8.0, dt=0.01, anti_windup=False)
    full = closed_loop(plant, law, REF, **kw)
    est = closed_loop(plant, law, REF, estimator=Estimator(ts, obs), **kw)
    assert est.completed and est.info["estimated_states"] == ["x3"]
    scale = np.abs(full.x).max()
    np.testing.assert_allclose(est.x, full.x, atol=1e-6 * scale)
    np.testing.assert_allclose(est.info["x_hat"], est.x, atol=1e-6 * scale)


def test_an_initial_estimation_error_decays_as_the_observer_says():
    """The loop's own right-hand side, x̂(0) = x(0) + δ, integrated by solve_ivp: e = x − x̂ is
    exp((A − LC)t) δ, whatever the reference does, and the tracking error it causes dies out."""
    from scipy.integrate import solve_ivp

    from tsdesign.sim import PDCLaw
    from tsdesign.sim.blocks import TimeFunction
    from tsdesign.sim.estimator import Estimator
    from tsdesign.sim.loop import ClosedLoop

    plant, ts, aug, d, obs, REF, trim = _linear_loop_parts()
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    loop = ClosedLoop(plant, law, REF, ["x1", "x2"], trim.x[None], trim.u[None],
                      TimeFunction(lambda t: np.array([0.3 * np.sin(t), 0.2])), anti_windup="none",
                      estimator=Estimator(ts, obs))
    delta = np.array([0.0, 0.0, 0.4])
    z0 = loop.z0[0].copy()
    off = loop.n + loop.m + loop.nm + loop.ny
    z0[off:] += delta
    t = np.linspace(0.0, 6.0, 61)
    sol = solve_ivp(lambda tt, z: loop(np.array([tt]), z[None])[0], (0.0, 6.0), z0, t_eval=t, rtol=1e-10, atol=1e-12)
    e = sol.y[:loop.n].T - sol.y[off:].T
    A_err = ts.A[0] - obs.L[0] @ obs.C
    want = np.array([expm(A_err * tk) @ -delta for tk in t])  # e(0) = x(0) − x̂(0) = −δ
    np.testing.assert_allclose(e, want, atol=1e-7)
    assert np.linalg.norm(e[-1]) < np.exp(-1.5 * 6.0) * 10 * np.linalg.norm(delta)


def test_the_estimator_needs_a_pdc_law_and_its_own_states():
    from tsdesign.sim import PDCLaw
    from tsdesign.sim.blocks import TimeFunction
    from tsdesign.sim.estimator import Estimator
    from tsdesign.sim.loop import ClosedLoop

    plant, ts, aug, d, obs, REF, trim = _linear_loop_parts()
    other = TSModel.from_lti(ts.A[0], ts.B[0], state_names=("a", "b", "c"), input_names=("u1", "u2"))
    with pytest.raises(InvalidInput, match="designed for the states"):
        Estimator(other, obs)
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    loop = ClosedLoop(plant, law, REF, ["x1", "x2"], trim.x[None], trim.u[None], TimeFunction(lambda t: np.zeros(2)),
                      estimator=Estimator(ts, obs))
    assert loop.z0.shape[1] == loop.n + loop.m + loop.nm + loop.ny + 3


# -- the engineering verdict of the observer-based law ----------------------------------------------

def _cascade_loop(d, aug, ts, obs):
    """The observer-based frozen loop at the one vertex, its poles checked to be the state-feedback
    loop's and the observer's (the cascade)."""
    from tsdesign.lmi.engineering import observer_frozen_loop

    beta = np.ones(1)
    fl = observer_frozen_loop(d, aug, beta, obs)
    A_cl = frozen_closed_loop(d, aug, beta)[0]
    want = np.concatenate([np.linalg.eigvals(A_cl), np.linalg.eigvals(ts.A[0] - obs.L[0] @ obs.C)])
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(fl.closed_A)), np.sort_complex(want),
                               rtol=1e-7, atol=1e-9)
    return fl


def test_the_observer_based_verdicts_loops_are_the_interconnection_solved_by_hand():
    """The frozen observer-based loop: its closed-loop poles are the state-feedback loop's and the
    observer's (with no lags), and its actuator and sensor loop transfers at a few frequencies equal
    the interconnection's equations solved directly (plant, integrators, observer, law)."""
    from tsdesign.lmi.margins import frequency_response

    plant, ts, aug, d, obs, REF, trim = _linear_loop_parts()
    fl = _cascade_loop(d, aug, ts, obs)
    A, B = ts.A[0], ts.B[0]
    K = d.K[0]
    n, m = 3, 2
    K1, K3 = K[:, :n], K[:, n + aug.n_m:]
    Cy = aug.C  # the tracked outputs x1, x2
    L, Co = obs.L[0], obs.C
    for w in (0.1, 1.0, 7.0):
        s = 1j * w
        # actuators: plant input u' injected; x = (s−A)⁻¹B u', e_i = Cy x / s, x̂ from the observer fed u_c
        Lu = np.zeros((m, m), dtype=complex)
        for k in range(m):
            u_in = np.eye(m)[k]
            x = np.linalg.solve(s * np.eye(n) - A, B @ u_in)
            ei = Cy @ x / s
            # (s − A + LC − B K1) x̂ = L C x + B K3 e_i  (x_m = 0: the reference is not an input)
            xh = np.linalg.solve(s * np.eye(n) - A + L @ Co - B @ K1, L @ Co @ x + B @ K3 @ ei)
            Lu[:, k] = -(K1 @ xh + K3 @ ei)
        got = frequency_response(*fl.actuators, np.array([w]))[0]
        np.testing.assert_allclose(got, Lu, rtol=1e-8, atol=1e-10)
        # sensors: the measured y' injected where the integrators and the observer read it
        p = Co.shape[0]
        Ly = np.zeros((p, p), dtype=complex)
        for k in range(p):
            y_in = np.eye(p)[k]
            ei = (Cy @ Co.T @ y_in) / s
            xh = np.linalg.solve(s * np.eye(n) - A + L @ Co - B @ K1, L @ y_in + B @ K3 @ ei)
            u = K1 @ xh + K3 @ ei
            x = np.linalg.solve(s * np.eye(n) - A, B @ u)
            Ly[:, k] = -(Co @ x)
        got = frequency_response(*fl.sensors, np.array([w]))[0]
        np.testing.assert_allclose(got, Ly, rtol=1e-8, atol=1e-10)


def test_the_sensors_noise_in_the_estimate_matches_a_simulation():
    """estimate_noise (eqs. O-3, O-4): the steady estimation error from a held sensor error against
    the error dynamics integrated to rest (solve_ivp), and the RMS from first-order noise against a
    Monte Carlo of the exactly sampled error and noise (8000 paths, within 5 %)."""
    from scipy.integrate import solve_ivp

    from tsdesign.lmi.observer import estimate_noise

    ts = _ts()
    obs = design_observer(ts, ["x1"], decay_rad_s=1.6)
    beta = np.array([0.3, 0.7])
    sigma, tau = 0.2, 0.5
    rows = estimate_noise(obs, ts, {"inside": beta, "vertex 1": np.array([1.0, 0.0])},
                          {"x1": (sigma, "a test sensor")}, {"x1": tau})
    assert {r["state"] for r in rows} == {"x1", "x2", "x3"} and all(r["sensor"] == "x1" for r in rows)
    one = estimate_noise(obs, ts, {"inside": beta}, {"x1": (sigma, "a test sensor")}, {"x1": tau})
    Ao = np.tensordot(beta, ts.A, 1) - obs.gains(beta) @ obs.C
    L = obs.gains(beta)[:, 0]
    rest = solve_ivp(lambda t, e: Ao @ e - L * sigma, (0.0, 60.0), np.zeros(3), rtol=1e-10, atol=1e-12).y[:, -1]
    for r in one:
        k = ["x1", "x2", "x3"].index(r["state"])
        assert r["steady_SI"] == pytest.approx(abs(rest[k]), rel=1e-6)
    # Monte Carlo: (e, n) sampled exactly every 0.05 s for 20 s (a dozen of the slowest time constants),
    # the noise started stationary and the error at rest
    rng = np.random.default_rng(2)
    X = np.zeros((8000, 4))
    X[:, 3] = sigma * rng.standard_normal(8000)
    X = noise_walk(Ao, -L, sigma, tau, 0.05, X, 400, rng)
    for r in one:
        k = ["x1", "x2", "x3"].index(r["state"])
        assert r["rms_SI"] == pytest.approx(float(np.std(X[:, k])), rel=0.05)
    # without a correlation time only the held-error figure; a sensor the errors do not list is left out
    held = estimate_noise(obs, ts, {"inside": beta}, {"x1": (sigma, "a test sensor")})
    assert all(r["rms_SI"] is None and r["steady_SI"] > 0 for r in held)
    assert estimate_noise(obs, ts, {"inside": beta}, {}) == []


# -- the law reading its measured states as measured (law_reads = "measured") ---------------------------

def _reading_measured(obs):
    import dataclasses

    return dataclasses.replace(obs, law_reads="measured")


def test_a_law_reading_measured_states_takes_them_from_the_sensors_and_the_rest_from_the_estimate():
    """law_reads = "measured": the command is K₁(S x + (I − S) x̂) + ...: moving the estimate of a
    measured state leaves it alone, moving the estimate of the unmeasured one moves it by K₁'s column;
    with law_reads = "estimate" both move it.  The estimation error's own dynamics are unchanged
    (it is autonomous whatever the law reads)."""
    from tsdesign.sim import PDCLaw
    from tsdesign.sim.blocks import TimeFunction
    from tsdesign.sim.estimator import Estimator
    from tsdesign.sim.loop import ClosedLoop

    plant, ts, aug, d, obs, REF, trim = _linear_loop_parts()
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))

    def loop_of(o):
        return ClosedLoop(plant, law, REF, ["x1", "x2"], trim.x[None], trim.u[None],
                          TimeFunction(lambda t: np.array([0.3, 0.2])), anti_windup="none", estimator=Estimator(ts, o))

    K1 = d.K[0][:, :3]
    for o, moves in ((obs, (True, True, True)), (_reading_measured(obs), (False, False, True))):
        loop = loop_of(o)
        off = loop.n + loop.m + loop.nm + loop.ny
        z = loop.z0.copy()
        z[0, :3] += [0.1, -0.2, 0.05]  # the aircraft off its trim, the estimate still there
        base = loop.evaluate(np.zeros(1), z).u_cmd[0]
        for k, moved in enumerate(moves):
            zk = z.copy()
            zk[0, off + k] += 0.5
            du = loop.evaluate(np.zeros(1), zk).u_cmd[0] - base
            np.testing.assert_allclose(du, 0.5 * K1[:, k] if moved else 0.0, atol=1e-12)
        # the error's rate: (A − LC) e whatever the law reads (x̂ starts 0.5 off in x3)
        zk = z.copy()
        zk[0, off + 2] += 0.5
        zd = loop.evaluate(np.zeros(1), zk).zdot[0]
        e = zk[0, :3] - zk[0, off:]
        np.testing.assert_allclose(zd[:3] - zd[off:], (ts.A[0] - obs.L[0] @ obs.C) @ e, atol=1e-10)


def test_the_verdicts_loops_of_a_law_reading_measured_states_are_the_interconnection_solved_by_hand():
    """observer_frozen_loop with law_reads = "measured": its closed-loop poles are still the
    state-feedback loop's and the observer's (the cascade), and its loop transfers at three frequencies
    equal the interconnection solved directly, the law reading the measured states where it is cut."""
    from tsdesign.lmi.margins import frequency_response

    plant, ts, aug, d, obs, REF, trim = _linear_loop_parts()
    obs = _reading_measured(obs)
    fl = _cascade_loop(d, aug, ts, obs)
    A, B = ts.A[0], ts.B[0]
    K = d.K[0]
    n, m = 3, 2
    K1, K3 = K[:, :n], K[:, n + aug.n_m:]
    Cy = aug.C
    L, Co = obs.L[0], obs.C
    S = Co.T @ Co
    Ah = np.eye(n) - S  # what the law reads of x̂
    for w in (0.1, 1.0, 7.0):
        s = 1j * w
        Lu = np.zeros((m, m), dtype=complex)
        for k in range(m):
            x = np.linalg.solve(s * np.eye(n) - A, B @ np.eye(m)[k])
            ei = Cy @ x / s
            # (s − A + LC − B K1 (I − S)) x̂ = L C x + B K1 S x + B K3 e_i
            xh = np.linalg.solve(s * np.eye(n) - A + L @ Co - B @ K1 @ Ah, L @ Co @ x + B @ K1 @ S @ x + B @ K3 @ ei)
            Lu[:, k] = -(K1 @ (S @ x + Ah @ xh) + K3 @ ei)
        np.testing.assert_allclose(frequency_response(*fl.actuators, np.array([w]))[0], Lu, rtol=1e-8, atol=1e-10)
        p = Co.shape[0]
        Ly = np.zeros((p, p), dtype=complex)
        for k in range(p):
            y_in = np.eye(p)[k]
            ei = (Cy @ Co.T @ y_in) / s
            xh = np.linalg.solve(s * np.eye(n) - A + L @ Co - B @ K1 @ Ah,
                                 L @ y_in + B @ K1 @ Co.T @ y_in + B @ K3 @ ei)
            u = K1 @ (Co.T @ y_in + Ah @ xh) + K3 @ ei
            x = np.linalg.solve(s * np.eye(n) - A, B @ u)
            Ly[:, k] = -(Co @ x)
        np.testing.assert_allclose(frequency_response(*fl.sensors, np.array([w]))[0], Ly, rtol=1e-8, atol=1e-10)
    # the command from the sensors at the sensor break: u_c = C_u q + D_u y with D_u = K₁ S Cᵀ
    Cu, Du = fl.sensor_command
    np.testing.assert_allclose(Du, K1 @ Co.T, atol=1e-14)
    assert not np.any(Cu[:, :n])


def test_a_model_only_state_gets_no_innovation_and_decays_at_its_own_rate():
    """model_only: a lag state (x3' = -2 x3 + u, driving an unstable pair) estimated by the model
    alone: its rows of every L_i are zero, the certified decay holds at the vertices (eigenvalues of
    A_i − L_iC left of −α), and beyond the lag's own rate (2 rad/s) no observer of that structure
    exists; a measured state named model_only is refused."""
    A1 = np.array([[0.3, 1.0, 0.5], [0.0, 0.2, 1.0], [0.0, 0.0, -2.0]])
    A2 = A1.copy()
    A2[0, 0] = -0.1
    B = np.array([[0.0], [0.0], [1.0]])
    ts = TSModel(np.stack([A1, A2]), np.stack([B, B]), [GridWeights("x1", np.array([-1.0, 1.0]), np.eye(2))],
                 ("x1", "x2", "x3"), ("u",), premise_states=("x1",))
    obs = design_observer(ts, ["x1", "x2"], decay_rad_s=1.5, model_only=["x3"])
    assert obs.model_only == ("x3",) and not np.any(obs.L[:, 2, :])
    for Ai, Li in zip(ts.A, obs.L, strict=True):
        assert np.linalg.eigvals(Ai - Li @ obs.C).real.max() < -1.5
    with pytest.raises(InfeasibleDesign):
        design_observer(ts, ["x1", "x2"], decay_rad_s=2.5, model_only=["x3"])
    assert design_observer(ts, ["x1", "x2"], decay_rad_s=2.5).decay_rad_s == 2.5  # with the innovation: it does
    with pytest.raises(InvalidInput, match="model_only must name unmeasured states"):
        design_observer(ts, ["x1", "x2"], model_only=["x2"])


def test_a_model_only_estimate_serves_every_covered_model_and_the_check_says_when_it_does_not():
    """observer_covers: an observer designed on the nominal model, estimating the lag state x3 by its
    model alone, serves a corner model whose aircraft rows differ but whose lag row is the nominal's —
    simulated with the corner as the plant and the nominal estimator, the error of x3 is exactly
    e3(0)·exp(−2t) whatever the input and the weights — and the check names each way it can fail:
    the lag row moved, a lag row reading another state, the law reading every estimate, an unmeasured
    state with innovation."""
    from scipy.integrate import solve_ivp

    from tsdesign.lmi.observer import observer_covers

    A1 = np.array([[0.3, 1.0, 0.5], [0.0, 0.2, 1.0], [0.0, 0.0, -2.0]])
    A2 = A1.copy()
    A2[0, 0] = -0.1
    B = np.array([[0.0], [0.0], [1.0]])
    g = [GridWeights("x1", np.array([-1.0, 1.0]), np.eye(2))]

    def model(As, Bs=(B, B)):
        return TSModel(np.stack(As), np.stack(Bs), g, ("x1", "x2", "x3"), ("u",), premise_states=("x1",))

    nominal = model([A1, A2])
    obs = design_observer(nominal, ["x1", "x2"], decay_rad_s=1.5, model_only=["x3"])
    obs.law_reads = "measured"
    C1, C2 = A1.copy(), A2.copy()
    C1[:2] *= 1.4  # the corner's aircraft rows: another density, say
    C2[:2, :2] += 0.3
    corner = model([C1, C2])
    assert observer_covers(obs, nominal, [("corner", corner)]) == []

    def error(plant, t_end=3.0):
        def f(t, s):
            x, xh = s[:3], s[3:]
            beta = np.array([0.5 + 0.4 * np.sin(1.3 * t), 0.5 - 0.4 * np.sin(1.3 * t)])
            u = np.array([np.sin(2.0 * t)])
            Ap, A0 = np.tensordot(beta, plant.A, 1), np.tensordot(beta, nominal.A, 1)
            Bp, B0 = np.tensordot(beta, plant.B, 1), np.tensordot(beta, nominal.B, 1)
            L = obs.gains(beta)
            return np.concatenate([Ap @ x + Bp @ u, A0 @ xh + B0 @ u + L @ (obs.C @ x - obs.C @ xh)])
        s0 = np.array([0.1, -0.2, 0.3, 0.0, 0.0, 0.0])
        sol = solve_ivp(f, (0.0, t_end), s0, rtol=1e-10, atol=1e-12)
        return sol.y[2, -1] - sol.y[5, -1], 0.3 * np.exp(-2.0 * t_end)

    e3, exact = error(corner)
    assert e3 == pytest.approx(exact, rel=1e-6)
    moved = model([C1, C2], (B, 1.2 * B))  # the lag's input gain differs at one vertex
    assert "differ from the nominal's" in observer_covers(obs, nominal, [("moved", moved)])[0]
    e3, exact = error(moved)
    assert abs(e3 - exact) > 1e-3 * exact  # ... and its estimate is then wrong: the check is needed
    C3 = C1.copy()
    C3[2, 0] = 0.2
    assert "read the other states" in observer_covers(obs, nominal, [("coupled", model([C3, C2]))])[0]
    obs.law_reads = "estimate"
    assert "law_reads" in observer_covers(obs, nominal, [("corner", corner)])[0]
    obs.law_reads = "measured"
    free = design_observer(nominal, ["x1", "x2"], decay_rad_s=1.5)
    free.law_reads = "measured"
    assert "list them in model_only" in observer_covers(free, nominal, [("corner", corner)])[0]
