"""Controller runtime and closed loop: the law reproduces the LTI closed loop
for r = 1, anti-windup, reference shaping, gain-schedule interpolation,
metrics, saved controllers, recipe errors, the report."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tsdesign.aircraft.actuators import ActuatorSet, ActuatorSpec
from tsdesign.aircraft.base import Trim
from tsdesign.errors import ModelDefinitionError
from tsdesign.lmi import Design, ReferenceModel, model_reference, synthesize
from tsdesign.polytope import TSModel
from tsdesign.sim import GainScheduledLaw, PDCLaw, closed_loop
from tsdesign.sim.references import Command, RampSequence


def _trapezoid_sum(v, t):
    """The trapezoid rule written out (independent of the scipy call the metrics use)."""
    return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)))


REF = ReferenceModel(-0.5 * np.eye(2), 0.5 * np.eye(2), np.eye(2))


class LinearPlant:
    """ẋ = A x + B u with lag-free actuators (a test plant)."""

    def __init__(self, A, B, limits=1e9, tau=0.0):
        self.A, self.B = np.asarray(A, float), np.asarray(B, float)
        n, m = self.B.shape
        self.state_names = tuple(f"x{i + 1}" for i in range(n))
        self.input_names = tuple(f"u{j + 1}" for j in range(m))
        self.actuators = ActuatorSet(tuple(ActuatorSpec(nm, tau, -limits, limits, 1e9, False)
                                           for nm in self.input_names))

    def derivatives(self, t, x, u):  # x (n,) or (R, n): one state or a batch's
        return x @ self.A.T + u @ self.B.T


def _plant_and_design(seed=3, effort=0.3):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((3, 3)) - 1.0 * np.eye(3)
    B = rng.standard_normal((3, 2))
    plant = LinearPlant(A, B)
    ts = TSModel.from_lti(A, B, state_names=plant.state_names, input_names=plant.input_names)
    aug = model_reference(ts, REF, outputs=["x1", "x2"], effort_weight=effort)
    d = synthesize(aug, condition="lti")
    return plant, ts, aug, d


def _trim(plant):
    n, m = plant.B.shape
    return Trim(np.zeros(n), np.zeros(m), 0.0, plant.state_names, plant.input_names, {})


def test_runtime_law_reproduces_the_lti_closed_loop():
    """Eq. (14) with r = 1, zero offsets, y0 = 0 is u = Kξ + Nr: the
    simulated (x, x_m, e_i) equal the augmented closed loop ξ̇ = (Ā + B̄K)ξ + (B̄_w + B̄N)r."""
    plant, ts, aug, d = _plant_and_design()
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    r_const = np.array([1.0, -0.5])
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0), Command(0.0, 1, -0.5)])
    res = closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=5.0, dt=0.005,
                      anti_windup=False)
    Acl, Bcl, _, _ = aug.closed_loop(0, d.K[0], d.N[0])
    nr = aug.n_r
    sol = solve_ivp(lambda t, xi: Acl @ xi + Bcl[:, :nr] @ r_const, (0, 5.0), np.zeros(aug.n_a),
                    t_eval=res.t, rtol=1e-11, atol=1e-12)
    xi = np.hstack([res.x, res.x_m, res.e_i])
    assert res.completed
    np.testing.assert_allclose(xi, sol.y.T, atol=1e-6 * max(1.0, np.abs(sol.y).max()))
    # and the law tracks: the model-following error decays
    assert abs(res.y[-1] - res.y_m[-1]).max() < 0.05 * abs(r_const).max()


def test_zoh_converges_to_continuous_law():
    plant, ts, aug, d = _plant_and_design()
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0, 2.0)])
    kw = dict(outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=3.0, dt=0.001, anti_windup=False)
    cont = closed_loop(plant, law, REF, **kw)
    errs = []
    for T in (0.02, 0.01, 0.005):
        z = closed_loop(plant, law, REF, sample_time=T, **kw)
        errs.append(np.abs(z.y - cont.y).max())
    assert errs[0] > errs[1] > errs[2]
    assert errs[1] / errs[2] == pytest.approx(2.0, rel=0.35)  # first order in the hold period
    with pytest.raises(ValueError, match="multiple of dt"):
        closed_loop(plant, law, REF, sample_time=0.0015, **kw)


def test_anti_windup_keeps_the_integral_bounded_under_saturation():
    rng = np.random.default_rng(5)
    A = -np.eye(2) + 0.2 * rng.standard_normal((2, 2))
    B = np.eye(2)
    ref_model = ReferenceModel(-0.5 * np.eye(2), 0.5 * np.eye(2), np.eye(2))
    plant = LinearPlant(A, B, limits=0.2)  # the command 1.0 needs |u| ~ 1: saturated for good
    ts = TSModel.from_lti(A, B, state_names=plant.state_names, input_names=plant.input_names)
    aug = model_reference(ts, ref_model, outputs=["x1", "x2"], effort_weight=0.3)
    d = synthesize(aug, condition="lti")
    law = PDCLaw(d, ts, offset=(np.zeros(2), np.zeros(2)))
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0), Command(0.0, 1, 1.0)])
    kw = dict(outputs=["x1", "x2"], trim=Trim(np.zeros(2), np.zeros(2), 0.0, plant.state_names,
                                              plant.input_names, {}), reference=ref, dt=0.01)
    short_on = closed_loop(plant, law, ref_model, t_final=20.0, anti_windup=True, **kw)
    long_on = closed_loop(plant, law, ref_model, t_final=40.0, anti_windup=True, **kw)
    long_off = closed_loop(plant, law, ref_model, t_final=40.0, anti_windup=False, **kw)
    assert short_on.metrics()["saturated_fraction"] > 0.9
    assert long_on.metrics()["integrator_frozen_fraction"] > 0.5
    # clamped: the integral stops growing; without anti-windup it grows linearly in time
    assert np.abs(long_on.e_i[-1]).max() == pytest.approx(np.abs(short_on.e_i[-1]).max(), rel=1e-6)
    assert np.abs(long_off.e_i[-1]).max() > 1.8 * np.abs(long_off.e_i[len(long_off.t) // 2]).max()


def test_back_calculation_brings_the_command_back_to_the_limit():
    """Back-calculation (T_t = 0.5 s): in lasting saturation the integrator settles where
    its input vanishes, (y − y_m) + K3⁻¹(sat(u_c) − u_c)/T_t = 0 (K3 square here), so the
    command's excess over the limit is T_t·K3·(y − y_m), smaller than clamping leaves."""
    rng = np.random.default_rng(5)
    A = -np.eye(2) + 0.2 * rng.standard_normal((2, 2))
    B = np.eye(2)
    ref_model = ReferenceModel(-0.5 * np.eye(2), 0.5 * np.eye(2), np.eye(2))
    plant = LinearPlant(A, B, limits=0.2)
    ts = TSModel.from_lti(A, B, state_names=plant.state_names, input_names=plant.input_names)
    aug = model_reference(ts, ref_model, outputs=["x1", "x2"], effort_weight=0.3)
    law = PDCLaw(synthesize(aug, condition="lti"), ts, offset=(np.zeros(2), np.zeros(2)))
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0), Command(0.0, 1, 1.0)])
    kw = dict(outputs=["x1", "x2"], trim=Trim(np.zeros(2), np.zeros(2), 0.0, plant.state_names,
                                              plant.input_names, {}), reference=ref, dt=0.01, t_final=30.0)
    bc = closed_loop(plant, law, ref_model, anti_windup="back-calculation", tracking_time_s=0.5, **kw)
    cl = closed_loop(plant, law, ref_model, anti_windup="clamp", **kw)
    assert bc.completed and bc.info["anti_windup"] == "back-calculation"
    excess = np.clip(bc.u_command[-1], -0.2, 0.2) - bc.u_command[-1]
    K3 = law.schedule(bc.x[-1][None]).K[0, :, 2 + 2:]
    e = bc.y[-1] - bc.y_m[-1]
    np.testing.assert_allclose(excess, -0.5 * K3 @ e, rtol=1e-3, atol=1e-6)
    excess_cl = np.abs(cl.u_command[-1] - np.clip(cl.u_command[-1], -0.2, 0.2)).max()
    assert np.abs(excess).max() < excess_cl
    assert np.abs(bc.e_i[-1] - bc.e_i[-500]).max() < 1e-3 * max(1.0, np.abs(bc.e_i[-1]).max())  # settled
    with pytest.raises(ValueError, match="anti_windup must be one of"):
        closed_loop(plant, law, ref_model, anti_windup="freeze", **kw)


@pytest.mark.parametrize("shape", [(2, 2), (3, 3), (3, 2), (2, 1)])
def test_back_calculation_least_squares_equals_numpy_lstsq(rng, shape):
    """K3⁺·excess: the direct solves (Cramer for 2×2, LU for square) against numpy's
    minimum-norm lstsq, on random, badly scaled and singular K3."""
    from tsdesign.sim.rows import least_squares_rows

    cases = [rng.standard_normal(shape) * 10.0 ** rng.uniform(-3, 3) for _ in range(200)]
    if shape[0] == shape[1]:
        singular = rng.standard_normal((shape[0], 1)) @ rng.standard_normal((1, shape[1]))  # rank one
        cases += [singular, np.zeros(shape)]
    for A in cases:
        b = rng.standard_normal(shape[0])
        ref = np.linalg.lstsq(A, b, rcond=None)[0]
        got = least_squares_rows(A[None], b[None])[0]
        np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-10 * (1 + np.abs(ref).max()))
    # a batch of them: each row its own solve
    A = np.array(cases[:20])
    b = rng.standard_normal((20, shape[0]))
    rows = least_squares_rows(A, b)
    for i in range(20):
        np.testing.assert_array_equal(rows[i], least_squares_rows(A[i:i + 1], b[i:i + 1])[0])


def test_design_gains_blend_every_rule(rng):
    """Design.gains (one flat product per call) against Σ β_j K_j, and F(β)X(β)⁻¹ of a
    non-PDC law, written out."""
    import dataclasses

    d = _plant_and_design()[3]
    K = [rng.standard_normal((2, 5)) for _ in range(4)]
    N = [rng.standard_normal((2, 2)) for _ in range(4)]
    F = [rng.standard_normal((2, 5)) for _ in range(4)]
    X = [np.eye(5) + 0.1 * rng.standard_normal((5, 5)) for _ in range(4)]
    pdc, npdc = dataclasses.replace(d, K=K, N=N), dataclasses.replace(d, K=K, N=N, F=F, X=X)
    for beta in (rng.dirichlet(np.ones(4)), np.array([0.0, 1.0, 0.0, 0.0])):
        Kb, Nb = pdc.gains(beta)
        np.testing.assert_allclose(Kb, sum(b * k for b, k in zip(beta, K, strict=True)), rtol=1e-13)
        np.testing.assert_allclose(Nb, sum(b * n for b, n in zip(beta, N, strict=True)), rtol=1e-13)
        Fb, Xb = (sum(b * f for b, f in zip(beta, M, strict=True)) for M in (F, X))
        np.testing.assert_allclose(npdc.gains(beta)[0], Fb @ np.linalg.inv(Xb), rtol=1e-10)
    rows = rng.dirichlet(np.ones(4), size=3)  # gains_rows: each row as gains() of that row
    for d_ in (pdc, npdc):
        Kr, Nr = d_.gains_rows(rows)
        for j in range(3):
            np.testing.assert_allclose(Kr[j], d_.gains(rows[j])[0], rtol=1e-10)
            np.testing.assert_allclose(Nr[j], d_.gains(rows[j])[1], rtol=1e-13)


def test_substeps_follow_the_spectral_radius_and_a_non_finite_one_stops_the_run():
    from tsdesign.sim import IntegrationSettings
    from tsdesign.sim.steppers import RK4_REAL_STABILITY, substeps_for

    s, b = IntegrationSettings(), RK4_REAL_STABILITY
    assert substeps_for(1000.0, 0.02, 0.02, s, b) == 15  # 0.02 / (0.5 * 2.785 / 1000) = 14.4
    assert substeps_for(0.0, 0.02, 0.02, s, b) == 1 and substeps_for(10.0, 0.02, 0.005, s, b) == 4
    assert substeps_for(1000.0, 0.02, 0.02, s, 2.0) == 20  # explicit Euler's bound: 0.02 / (0.5 * 2 / 1000)
    assert (substeps_for(float("inf"), 0.02, 0.02, s, b) == substeps_for(float("nan"), 0.02, 0.02, s, b)
            == s.max_substeps + 1)


class _LinearRows:
    """ż = A_i z per row (a loop the Jacobian helpers can read: take, tiled)."""

    def __init__(self, A):
        self.A = A

    def take(self, rows):
        return _LinearRows(self.A[rows])

    def tiled(self, copies):
        A = np.tile(self.A, (copies, 1, 1))
        return lambda t, Z, free, wind_offset, held: np.einsum("rij,rj->ri", A, Z)


def test_the_spectral_radius_bound_is_above_rho_and_rho_is_exact_where_it_decides():
    """radius_bound (‖J⁸‖∞^(1/8)) is an upper bound on ρ for normal, non-normal (a Jordan-like
    shear), rotation-dominated and scaled matrices; spectral_radius(enough=τ) gives each row's
    exact ρ where the bound does not certify ρ ≤ τ, a value in [ρ, τ] where it does, and so the
    same substeps as the eigenvalues everywhere; a non-finite Jacobian stays inf."""
    from tsdesign.sim import IntegrationSettings
    from tsdesign.sim.jacobian import radius_bound, spectral_radius
    from tsdesign.sim.steppers import RK4_REAL_STABILITY, substeps_for

    rng = np.random.default_rng(4)
    n, mats = 6, []
    for k in range(60):
        Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
        lam = -rng.uniform(1.0, 60.0, n)
        if k % 3 == 0:  # non-normal: eigenvalues on the diagonal of a sheared triangle
            T = np.diag(lam) + np.triu(rng.normal(scale=30.0, size=(n, n)), 1)
            mats.append(Q @ T @ Q.T)
        elif k % 3 == 1:  # a lightly damped rotation beside the real modes
            D = np.diag(lam)
            D[:2, :2] = [[-0.5, 40.0], [-40.0, -0.5]]
            mats.append(Q @ D @ Q.T * 10.0 ** rng.uniform(-3, 3))
        else:
            mats.append(Q @ np.diag(lam) @ Q.T)
    A = np.array(mats)
    rho = np.abs(np.linalg.eigvals(A)).max(axis=1)
    b = radius_bound(A)
    assert np.all(b >= rho * (1 - 1e-12)) and np.all(np.isfinite(b))
    assert np.median(b / rho) < 1.5  # and useful: within half of ρ for most
    loop, z, t = _LinearRows(A), rng.normal(size=(A.shape[0], n)), np.zeros(A.shape[0])
    exact = spectral_radius(loop, t, z)
    s, dt = IntegrationSettings(), 0.05
    for tau in (20.0, 27.85, 45.0, np.inf):
        got = spectral_radius(loop, t, z, enough=tau)
        bounded = got != exact
        assert np.all(got[bounded] <= tau) and np.all(got[bounded] >= exact[bounded] * (1 - 1e-9))
        assert np.all(exact[bounded] < tau)  # the exact ρ is never replaced where it exceeds τ
        # the caller's τ = safety·stability/h_cap (an implicit method's stability is unbounded: τ = inf)
        stab = RK4_REAL_STABILITY if np.isfinite(tau) else np.inf
        h_cap = s.safety * stab / tau if np.isfinite(tau) else dt
        assert [substeps_for(r, dt, h_cap, s, stab) for r in got] == [substeps_for(r, dt, h_cap, s, stab)
                                                                      for r in exact]
        if tau in (27.85, 45.0):
            assert 0 < bounded.sum() < A.shape[0]  # both kinds of row present
    bad = A[:3].copy()
    bad[1, 0, 0] = np.nan
    assert np.isnan(radius_bound(bad)[1]) and np.isinf(spectral_radius(_LinearRows(bad), t[:3], z[:3],
                                                                          enough=1e9)[1])
    rows = np.array([5, 2])  # a loop of some runs (the stepper's subset) gives those runs' ρ exactly
    assert np.array_equal(spectral_radius(loop.take(rows), t[rows], z[rows]), exact[rows])


def test_a_level_pairs_steps_are_chosen_by_level_0_and_by_level_1_only_where_level_0_is_not_flying():
    """Stepper.level_pair's rows r (run r at level 0) and R + r (level 1) share run r's schedule:
    when both need an interval's steps the level-0 row's choice is kept (as the level-0 pass had
    made it before level 1 flew); a run whose level-0 row has ended takes its level-1 row's."""
    from tsdesign.sim import IntegrationSettings
    from tsdesign.sim.steppers.rk4 import RK4

    R = 3
    schedule = np.zeros((R, 4), dtype=int)
    st = RK4.level_pair(IntegrationSettings(), schedule)
    st.steps_at = lambda loop, k, t, z, need, g, held: 10 * (np.flatnonzero(need) + 1)  # the row that chose
    runs, refine = st.runs_of(np.arange(2 * R))
    assert runs.tolist() == [0, 1, 2, 0, 1, 2] and refine.tolist() == [1, 1, 1, 2, 2, 2]
    active = np.ones(2 * R, dtype=bool)
    st.choose_steps(None, 0, None, None, active, runs, None)
    assert schedule[:, 0].tolist() == [10, 20, 30]  # rows 0-2: level 0
    active[1] = False  # run 1's level-0 row has ended
    st.choose_steps(None, 1, None, None, active, runs, None)
    assert schedule[:, 1].tolist() == [10, 50, 30]  # run 1: its level-1 row (row 4)
    st.dt = 0.05  # (set by start() in a pass) each row's steps: dt / (its refinement x the run's substeps)
    h_min, h_max = st.step_range(np.full(2 * R, 2))
    assert np.allclose(h_min, 0.05 / np.array([10, 50, 30, 20, 100, 60]))
    assert np.allclose(h_max, 0.05 / np.array([10, 20, 30, 20, 40, 60]))


def test_ramp_sequence():
    r = RampSequence([100.0, 3000.0], [(5.0, 0, 110.0, 2.0), (6.0, 0, 90.0, 1.0), (1.0, 1, 3100.0, float("inf"))])
    assert r(0.0).tolist() == [100.0, 3000.0]
    assert r(1.0)[1] == 3100.0
    assert r(5.5)[0] == pytest.approx(101.0)
    # the second command starts from 102 at t = 6 and runs down at 1/s
    assert r(7.0)[0] == pytest.approx(101.0)
    assert r(6.0 + 12.0)[0] == pytest.approx(90.0)
    assert r(100.0)[0] == 90.0
    with pytest.raises(ValueError, match="channel"):
        RampSequence([0.0], [(1.0, 3, 1.0, 1.0)])
    with pytest.raises(ValueError, match="rate"):
        RampSequence([0.0], [(1.0, 0, 1.0, -1.0)])


def test_gain_schedule_interpolates_multilinearly():
    V = np.array([100.0, 160.0])
    h = np.array([2000.0, 4000.0])
    K = np.zeros((2, 2, 1, 3))
    K[1, 0], K[0, 1], K[1, 1] = 1.0, 2.0, 3.0
    law = GainScheduledLaw({"V": V, "h": h}, K, np.zeros((2, 2, 1, 1)), np.zeros((2, 2, 2)),
                           np.zeros((2, 2, 1)), ("V", "h"))
    s = law.schedule(np.array([[130.0, 3000.0], [200.0, 3000.0]]))  # two runs
    assert s.K[0, 0, 0] == pytest.approx(1.5)  # the mean of the four corners
    assert not s.outside[0]
    assert s.outside[1] and s.K[1, 0, 0] == pytest.approx(2.0)  # held at the V = 160 edge


def test_gain_schedule_prices_errors_and_inputs_as_the_ts_design_does():
    """With output and input weights, every gain-schedule point is the LTI design
    of model_reference with those weights (the baseline of a weighted recipe
    is designed on the same terms as its TS laws)."""
    import tsdesign
    from tsdesign.lmi.gain_scheduling import _lti_design, gain_schedule

    plant = tsdesign.load_aircraft("f16").model()
    ref = ReferenceModel(-0.2 * np.eye(2), 0.2 * np.eye(2), np.eye(2))
    kw = dict(output_weights=[2.0, 1.0], input_weights=[3.0, 1.0])
    gs = gain_schedule(plant, ref, outputs=["V", "h"], airspeeds_m_s=[120.0, 140.0], altitudes_m=[2500.0, 3500.0],
                       effort_weight=10.0, margin=None, **kw)
    tr = plant.trim(airspeed_m_s=140.0, altitude_m=2500.0)
    A, B = plant.linearize(tr.x, tr.u)
    direct = _lti_design(A, B, plant.state_names, plant.input_names, ref, ["V", "h"], 10.0, None, "CLARABEL", "",
                         kw["output_weights"], kw["input_weights"])
    plain = _lti_design(A, B, plant.state_names, plant.input_names, ref, ["V", "h"], 10.0, None, "CLARABEL", "")
    np.testing.assert_allclose(gs.K[1, 0], direct.K[0], rtol=1e-6, atol=1e-9)
    assert gs.gamma[1, 0] == pytest.approx(direct.gamma, rel=1e-9)
    assert not np.allclose(direct.K[0], plain.K[0], rtol=1e-2)  # the weights matter


def test_metrics_on_a_known_response():
    plant, ts, aug, d = _plant_and_design()
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    ref = RampSequence([0.0, 0.0], [Command(1.0, 0, 1.0)])
    res = closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=20.0,
                      dt=0.01)
    m = res.metrics()
    e = res.y - res.y_m
    assert m["channels"]["x1"]["IAE"] == pytest.approx(_trapezoid_sum(np.abs(e[:, 0]), res.t), rel=1e-9)
    assert m["channels"]["x1"]["ISE"] == pytest.approx(_trapezoid_sum(e[:, 0] ** 2, res.t), rel=1e-9)
    assert "cross_coupling_peak" in m["channels"]["x2"] and "overshoot_percent" in m["channels"]["x1"]
    assert m["channels"]["x1"]["settling_time_s"] < 20.0
    assert 0 < m["empirical_l2_gain"] <= 1.0


def test_design_save_load_roundtrip(tmp_path):
    _, _, _, d = _plant_and_design()
    d.save(tmp_path / "c")
    e = Design.load(tmp_path / "c")
    assert e.condition == d.condition and e.gamma == d.gamma and e.status is d.status
    np.testing.assert_array_equal(e.K[0], d.K[0])
    np.testing.assert_array_equal(e.gains(np.ones(1))[1], d.gains(np.ones(1))[1])


@pytest.mark.parametrize("section, text, match", [
    ("lmi", 'condition = "T1-Z"', "lmi.condition"),
    ("lmi", 'condition = "T1-phi"', "lmi.phi"),
    ("lmi", 'condition = "T1-Q"\nmu = -1.0', "lmi.mu"),
    ("lmi", 'condition = "T1-Q"\nmistake = 1', "lmi.mistake"),
    ("controller", 'offsets = "sometimes"', "controller.offsets"),
])
def test_recipe_errors_name_the_key(tmp_path, section, text, match):
    from tsdesign.design import run_design

    base = (__import__("tsdesign")._paths.data_dir("synthesis") / "f16_mrc_hinf.toml").read_text()
    # replace the section body
    head, rest = base.split(f"[{section}]", 1)
    tail = rest.split("\n[", 1)[1]
    p = tmp_path / "bad.toml"
    p.write_text(f"{head}[{section}]\n{text}\n\n[{tail}")
    with pytest.raises(ModelDefinitionError, match=match):
        run_design(p, tmp_path / "out")


def test_recipe_manoeuvre_output_checked(tmp_path):
    from tsdesign.design import run_design

    base = (__import__("tsdesign")._paths.data_dir("synthesis") / "f16_mrc_hinf.toml").read_text()
    p = tmp_path / "bad.toml"
    p.write_text(base.replace('output = "V", target = 145.0', 'output = "alpha", target = 145.0'))
    with pytest.raises(ModelDefinitionError, match="commands.0..output"):
        run_design(p, tmp_path / "out")


def test_report_has_every_section(tmp_path):
    from tsdesign.report.closed_loop import REPORT_SECTIONS, design_report

    plant, ts, aug, d = _plant_and_design()
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    ref = RampSequence([0.0, 0.0], [Command(1.0, 0, 1.0)])
    res = closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=5.0)
    from tsdesign.lmi import frozen_hinf
    from tsdesign.lmi.engineering import analyze_design

    fz = frozen_hinf(d, aug, 2)
    path = design_report(tmp_path / "r.html", title="t", summary={"a": 1}, design=d, polytope_summary="lti",
                         weights_png=None, runs={"step": {"PDC": res}}, frozen=None, timings={"x": 1.0},
                         comparison={"PDC": {"what": "w", "cost": "c"}}, augmented=aug, frozen_poles=fz["poles"],
                         engineering=(analyze_design(d, aug, {"lti": np.ones(1)}, np.full(2, 0.05)), []))
    html = path.read_text()
    for s in REPORT_SECTIONS:
        assert f"<h2>{s}</h2>" in html
    assert html.count("data:image/png;base64") >= 1


@pytest.mark.slow
def test_cli_compare_end_to_end(tmp_path, capsys):
    """`tsdesign compare` on the GS-vs-PDC recipe (manoeuvres cut to 5 %, one
    extra condition and one constrained variant to keep the suite short): every
    output file, every report section, metrics for every law, each saved TS law
    re-flown by `simulate --law`, the README table from results.json."""
    import json
    import re

    from tsdesign.cli import main
    from tsdesign.recipe import load_recipe
    from tsdesign.report.closed_loop import REPORT_SECTIONS

    text = load_recipe("f16_gs_vs_pdc").path.read_text()
    text = text.replace('conditions = ["T1-phi", "nonPDC-phi", "quadratic"]', 'conditions = ["quadratic"]')
    keep = text.split("\n[[baselines.variants]]\n")  # the tables, not the header comment's mention
    text = keep[0] + "\n[[baselines.variants]]\n" + keep[1] + "\n[report]" + text.split("\n[report]", 1)[1]
    recipe = tmp_path / "f16_gs_vs_pdc_short.toml"
    recipe.write_text(text)
    out = tmp_path / "cmp"
    assert main(["compare", str(recipe), "--out", str(out), "--time-scale", "0.05"]) == 0
    for f in ("report.html", "results.json", "controller.npz", "controller.json", "controller.mat",
              "ts_model.npz", "ts_model.json", "weights.png"):
        assert (out / f).is_file(), f
    html = (out / "report.html").read_text()
    for s in REPORT_SECTIONS:
        assert f"<h2>{s}</h2>" in html
    res = json.loads((out / "results.json").read_text())
    laws = set(next(iter(res["manoeuvres"].values())))
    variant = "T1-Q, poles within 10 rad/s"
    assert {"PDC T1-Q", "gain scheduling", "vertex blend", "quadratic", variant} <= laws
    assert res["design"]["status"] == "verified"
    assert res["baselines"][variant]["constraints"]["pole_region"]["max_radius_rad_s"] == 10.0
    cost = res["baselines"][variant]["constraint_cost"]  # what the region costs in γ, against the main design
    assert cost["against"] == "PDC T1-Q" and cost["gamma_without"] == res["design"]["gamma"]
    assert cost["gamma"] == res["baselines"][variant]["gamma"] and cost["ratio"] > 1.0 - 1e-4
    ce = res["comparison_engineering"]  # every compared law's verdict, or why not (the gain schedule)
    assert set(ce) == laws - {"PDC T1-Q"} and "note" in ce["gain scheduling"]
    for law in ("vertex blend", "quadratic", variant):
        assert ce[law]["all actuators"]["disk_margin_db"] > 0 and ce[law]["all sensors"]["delay_margin_s"] > 0
    assert "The engineering verdict of every compared law" in html
    for law in laws:
        m = next(iter(res["manoeuvres"].values()))[law]
        assert m["status"] in ("flown", "left the envelope", "numerically unstable", "not converged")
        assert m["integration"]["method"] and "converged" in m["integration"]
    # the saved controllers fly again through `tsdesign simulate`
    capsys.readouterr()
    assert main(["simulate", str(recipe), str(out), "--time-scale", "0.02"]) == 0
    assert "PDC T1-Q" in next(iter(json.loads(capsys.readouterr().out).values()))
    for law in (variant, "gain scheduling", "vertex blend"):  # every law of the comparison is saved
        assert main(["simulate", str(recipe), str(out), "--time-scale", "0.02", "--law", law]) == 0
        flown = next(iter(json.loads(capsys.readouterr().out).values()))[law]
        first = next(iter(res["manoeuvres"].values()))[law]
        assert flown["status"] == "flown" and first["status"] == "flown"
    assert main(["simulate", str(recipe), str(out), "--law", "nope"]) == 2
    # each saved law is the one of its name (the file names once cut at the first dot)
    from tsdesign.design import saved_law

    index = json.loads((out / "controllers" / "index.json").read_text())
    assert {e["name"] for e in index["laws"]} == laws - {"PDC T1-Q"}
    for e in index["laws"]:
        g = res["baselines"][e["name"]]["gamma"] if e["kind"] == "design" else None
        assert g is None or saved_law(out, e["name"]).gamma == g
    # a manoeuvre the aircraft cannot fly: exit code 3, the verdict in the JSON
    wild = tmp_path / "wild.toml"
    dive = '{ t_s = 1.0, output = "h", target = 0.0, rate_per_s = 3000.0 }'  # a 3000 m step down at 1 s
    wild.write_text(text.replace('{ t_s = 40.0, output = "h", target = 3300.0, rate_per_s = 10.0 }', dive))
    capsys.readouterr()
    assert main(["simulate", str(wild), str(out), "--time-scale", "0.1", "--out", str(tmp_path / "w.json")]) == 3
    verdict = next(iter(json.loads((tmp_path / "w.json").read_text()).values()))["PDC T1-Q"]
    assert verdict["status"] == "left the envelope" and "alpha" in verdict["message"]
    assert main(["table", str(out)]) == 0
    table = capsys.readouterr().out
    assert re.search(r"^\| law \| γ \|", table, re.M) and variant in table and table.count("\n") >= 6


@pytest.mark.slow
def test_a310_recipe_designs_and_flies(tmp_path):
    """The A310 recipe end to end (manoeuvres cut to 20 %): a verified T1-Q
    design on the TP polytope that tracks on the nonlinear model with the
    benchmark actuators."""
    from tsdesign.design import run_design

    run = run_design("a310_longitudinal", tmp_path / "a310", t_final_scale=0.2)
    assert run.design.ok and run.polytope.ts_model.n_vertices == 4
    for laws in run.runs.values():
        for res in laws.values():
            assert res.completed, res.message
            m = res.metrics()
            assert m["channels"]["u"]["peak_error"] < 2.0 and m["channels"]["h"]["peak_error"] < 10.0
    assert (tmp_path / "a310" / "report.html").is_file()
    # the flights on two worker processes: the same numbers
    par = run_design("a310_longitudinal", tmp_path / "a310_par", t_final_scale=0.2, workers=2)
    for man, laws in run.runs.items():
        for law, res in laws.items():
            assert par.runs[man][law].metrics() == res.metrics()


def test_gust_and_wind_step_shapes():
    from tsdesign.sim import one_minus_cosine_gust, wind_step

    g = one_minus_cosine_gust(2.0, 4.0, [0.0, 6.0])
    assert g(1.9).tolist() == [0.0, 0.0] and g(4.0)[1] == pytest.approx(6.0) and g(6.5)[1] == 0.0
    assert g(3.0)[1] == pytest.approx(3.0)
    s = wind_step(1.0, [2.0, 0.0])
    assert s(0.5)[0] == 0.0 and s(1.0)[0] == 2.0


def test_closed_loop_rejects_a_gust_on_the_a310_like_the_open_loop():
    """A head-wind gust on the A310's longitudinal channel under the LTI design:
    the wind enters the plant and the loop stays bounded.  (It does not settle:
    a ±0.05 m/s limit cycle of ~40 s period remains, from the EPR actuator's
    2 s lag and rate limit that the design model lacks.)"""
    import tsdesign
    from tsdesign.aircraft.a310_longitudinal import A310Longitudinal
    from tsdesign.sim import one_minus_cosine_gust

    plant = A310Longitudinal(tsdesign.load_aircraft("a310").model(attitude="euler"))
    tr = plant.trim(airspeed_m_s=70.0, altitude_m=500.0)
    A, B = plant.linearize(tr.x, tr.u)
    ts = TSModel.from_lti(A, B, state_names=plant.state_names, input_names=plant.input_names)
    ref = ReferenceModel(-0.2 * np.eye(2), 0.2 * np.eye(2), np.eye(2))
    aug = model_reference(ts, ref, outputs=["u", "h"], effort_weight=10.0)
    d = synthesize(aug, condition="lti")
    law = PDCLaw(d, ts, offset=(tr.x, tr.u))
    r = RampSequence(tr.x[[0, 4]], [])
    kw = dict(outputs=["u", "h"], trim=tr, reference=r, t_final=120.0, dt=0.02)
    calm = closed_loop(plant, law, ref, **kw)
    gust = closed_loop(plant, law, ref, wind=one_minus_cosine_gust(5.0, 6.0, [-5.0, 0.0]), **kw)
    assert calm.completed and gust.completed
    assert np.abs(calm.y - calm.y_m).max() < 1e-6
    peak = np.abs(gust.y[:, 0] - gust.y_m[:, 0]).max()
    assert peak > 0.02  # the gust is felt (u is the inertial speed the law holds)
    late = gust.t > 60.0
    assert np.abs(gust.y[late, 0] - gust.y_m[late, 0]).max() <= peak  # bounded, no growth
    assert np.abs(gust.y[:, 1] - gust.y_m[:, 1]).max() < 1.0  # altitude held within 1 m


def test_simulate_names_the_missing_controller_files(tmp_path, capsys):
    from tsdesign.cli import main

    assert main(["simulate", "f16_gs_vs_pdc", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "controller.npz" in err and "ts_model.json" in err


# -- the integration chooses its own steps and checks them ------------------------------------

def _gain_loop(gain: float, name: str):
    """A 2-state plant under u = -gain (x - r): closed-loop poles near -1 - gain and -2 - gain rad/s."""
    A = np.array([[-1.0, 0.5], [0.0, -2.0]])
    plant = LinearPlant(A, np.eye(2))
    ts = TSModel.from_lti(A, np.eye(2), state_names=plant.state_names, input_names=plant.input_names)
    K = np.zeros((2, 6))
    K[:, :2] = -gain * np.eye(2)
    law = PDCLaw(lambda beta: (K, gain * np.eye(2)), ts, offset=(np.zeros(2), np.zeros(2)), name=name)
    return plant, law, A, K


def _stiff_loop():
    """A 2-state plant under u = -1000 (x - r): closed-loop poles near -1001 and -1002 rad/s."""
    return _gain_loop(1000.0, "stiff")


@pytest.mark.parametrize("method", ["auto", "rk4", "lsoda"])
def test_a_loop_with_1000_rad_s_poles_is_integrated_stably_at_a_20_ms_output_interval(method):
    from tsdesign.sim import IntegrationSettings, RunStatus

    plant, law, A, K = _stiff_loop()
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0, 5.0), Command(0.1, 1, -0.5, 5.0)])
    res = closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=1.0,
                      dt=0.02, anti_windup=False, integration=IntegrationSettings(method=method))
    assert res.status == RunStatus.FLOWN and res.integration["converged"]
    assert ("LSODA" in res.integration["method"]) == (method != "rk4")  # auto: stiff -> LSODA
    if method == "rk4":  # |lambda| h within half of RK4's real-axis stability bound
        assert res.integration["step_max_s"] * 1002.0 <= 0.5 * 2.785 * 1.01

    def rhs(t, x):  # the same closed loop, written directly, by a stiff solver
        return (A - 1000.0 * np.eye(2)) @ x + 1000.0 * ref(t)

    sol = solve_ivp(rhs, (0.0, 1.0), np.zeros(2), method="Radau", t_eval=res.t, rtol=1e-10, atol=1e-12,
                    max_step=0.005)
    np.testing.assert_allclose(res.x, sol.y.T, atol=1e-5)


@pytest.mark.parametrize("method", ["auto", "lsoda", "rk4"])
def test_a_growing_mode_beside_a_stiff_one_is_resolved_not_damped(method):
    """A closed loop with a -1001 rad/s mode and a +3 /s one: the adaptive
    integrator (chosen by "auto": the loop is stiff) must follow the growth
    e^{3t} as a stiff reference solver does, so an unstable loop is never
    shown as one that holds (what the batch's growing-mode guard catches for
    the L-stable ROS2 step, tsdesign.sim.steppers.ros2)."""
    from tsdesign.sim import IntegrationSettings, RunStatus

    A = np.array([[3.0, 0.0], [0.0, -1.0]])
    plant = LinearPlant(A, np.eye(2))
    ts = TSModel.from_lti(A, np.eye(2), state_names=plant.state_names, input_names=plant.input_names)
    K = np.zeros((2, 6))
    K[1, 1] = -1000.0
    N = np.diag([1.0, 1000.0])
    law = PDCLaw(lambda beta: (K, N), ts, offset=(np.zeros(2), np.zeros(2)), name="growing")
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0, 5.0), Command(0.1, 1, -0.5, 5.0)])
    res = closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=2.0,
                      dt=0.02, anti_windup=False, integration=IntegrationSettings(method=method))
    assert res.status == RunStatus.FLOWN and res.integration["converged"]
    assert ("LSODA" in res.integration["method"]) == (method != "rk4")

    def rhs(t, x):
        return (A + K[:, :2]) @ x + N @ ref(t)

    sol = solve_ivp(rhs, (0.0, 2.0), np.zeros(2), method="Radau", t_eval=res.t, rtol=1e-10, atol=1e-12,
                    max_step=0.005)
    assert sol.y[0, -1] > 100.0  # e^{3t}: the mode grows by e^6 over the run
    np.testing.assert_allclose(res.x[:, 0], sol.y[0], rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(res.x[:, 1], sol.y[1], atol=1e-5)


def test_a_run_whose_answer_changes_under_step_halving_is_reported_not_converged():
    from tsdesign.sim import IntegrationSettings, RunStatus

    plant, law, _, _ = _stiff_loop()
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0, 5.0)])
    res = closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=0.5,
                      dt=0.02, anti_windup=False,
                      integration=IntegrationSettings(method="rk4", rtol=1e-15, max_refinements=1))
    assert res.status == RunStatus.NOT_CONVERGED and not res.completed
    assert "not converged" in res.message and res.integration["refinements"] == 1
    assert res.metrics()["status"] == RunStatus.NOT_CONVERGED


def test_reference_feasibility_flags_a_deceleration_below_idle_thrust():
    """Across the box, V is commanded down 155 -> 110 m/s at 1 m/s^2 in level flight
    (t = 110-155 s): that needs the thrust of a descent with sin(gamma) = -1/g, which the
    F-16's trim puts below idle; the moderate manoeuvre is feasible throughout."""
    import math

    from tsdesign.recipe import load_recipe
    from tsdesign.sim.feasibility import G0_M_S2, reference_feasibility

    rec = load_recipe("f16_gs_vs_pdc")
    plant = rec.plant.build()
    rs = rec.require("reference")
    limits = plant.actuators.limits(plant.trim(airspeed_m_s=130.0, altitude_m=3000.0).u)
    found = {}
    for man in rec.require("simulation").manoeuvres:
        r = RampSequence([130.0, 3000.0], [(t, rs.outputs.index(o), g, k) for t, o, g, k in man.commands])
        found[man.name] = reference_feasibility(plant, r, man.t_final_s, limits)
    assert found["speed and altitude steps (moderate)"] == []
    (warning,) = found["speed and altitude across the box"]
    start, end = (float(v) for v in re.search(r"t = (\d+)-(\d+) s", warning).groups())
    assert 110.0 <= start <= 135.0 and 140.0 <= end <= 160.0 and "throttle" in warning
    # the same demand computed by hand: level flight at 130 m/s decelerating at 1 m/s^2 needs
    # the trim of sin(gamma) = -1/g, which the F-16 refuses for a throttle below idle
    from tsdesign.errors import TrimError

    with pytest.raises(TrimError, match="needs throttle -"):
        plant.trim(airspeed_m_s=130.0, altitude_m=3800.0, flight_path_angle_rad=math.asin(-1.0 / G0_M_S2))


# -- actuator lags in the design model ----------------------------------------------------

def _lagged_design(tau=0.1, effort=0.3):
    rng = np.random.default_rng(3)
    A = rng.standard_normal((2, 2)) - np.eye(2)
    plant = LinearPlant(A, np.eye(2), tau=tau)
    ts = TSModel.from_lti(A, np.eye(2), state_names=plant.state_names, input_names=plant.input_names)
    from tsdesign.polytope import with_actuator_lags

    ts_lag = with_actuator_lags(ts, {"u1": tau, "u2": tau})
    aug = model_reference(ts_lag, REF, outputs=["x1", "x2"], effort_weight=effort)
    return plant, A, ts_lag, aug, synthesize(aug, condition="lti")


def _lagged_loop(A, K, N, tau, effort):
    """s = [x, delta, x_m, e_i] under u_c = K s + N r, written from the plant and the lag directly."""
    n = 2
    Am, Bm, Cm = REF.A_m, REF.B_m, REF.C_m
    M = np.zeros((8, 8))
    M[:2, :2], M[:2, 2:4] = A, np.eye(n)
    M[2:4, 2:4] = -np.eye(n) / tau
    M[4:6, 4:6] = Am
    M[6:8, :2], M[6:8, 4:6] = np.eye(n), -Cm
    M[2:4] += K / tau
    G = np.zeros((8, 2))
    G[2:4], G[4:6] = N / tau, Bm
    Cz = np.vstack([np.hstack([np.zeros((2, 6)), np.eye(2)]), effort * K])
    Dz = np.vstack([np.zeros((2, 2)), effort * N])
    return M, G, Cz, Dz


def test_a_design_with_actuator_lags_certifies_the_lagged_loop():
    from tsdesign.lmi.analysis import hinf_norm

    tau, effort = 0.1, 0.3
    plant, A, ts_lag, aug, d = _lagged_design(tau, effort)
    assert ts_lag.state_names == ("x1", "x2", "u1_position", "u2_position") and d.ok
    M, G, Cz, Dz = _lagged_loop(A, d.K[0], d.N[0], tau, effort)
    assert np.max(np.linalg.eigvals(M).real) < 0
    assert hinf_norm(M, G, Cz, Dz, tol=1e-9) <= d.gamma * (1 + 1e-6)


def test_the_runtime_feeds_back_the_actuator_positions_of_a_lagged_design():
    tau, effort = 0.1, 0.3
    plant, A, ts_lag, aug, d = _lagged_design(tau, effort)
    law = PDCLaw(d, ts_lag, offset=(np.zeros(4), np.zeros(2)))
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0), Command(0.0, 1, -0.5)])
    res = closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=5.0,
                      dt=0.005, anti_windup=False)
    M, G, _, _ = _lagged_loop(A, d.K[0], d.N[0], tau, effort)
    sol = solve_ivp(lambda t, s: M @ s + G @ np.array([1.0, -0.5]), (0, 5.0), np.zeros(8), t_eval=res.t,
                    rtol=1e-11, atol=1e-12)
    assert res.status == "flown"
    np.testing.assert_allclose(res.x, sol.y[:2].T, atol=1e-6 * max(1.0, np.abs(sol.y).max()))


@pytest.mark.slow
def test_f16_recipe_with_the_elevator_lag_in_the_design_model(tmp_path):
    """[lmi] actuator_lags = true: the TS model gains the elevator position (throttle is lag-free),
    T1-Q verifies on it, and the saved controller flies again through `tsdesign simulate`."""
    import json

    from tsdesign.cli import main
    from tsdesign.recipe import load_recipe

    text = load_recipe("f16_mrc_hinf").path.read_text()
    text = text.replace("effort_weight = 10.0", "effort_weight = 10.0\nactuator_lags = true")
    text = text.replace('mu = "auto"', "mu = 0.1637")  # skip the search: the test is about the model
    recipe = tmp_path / "f16_lag.toml"
    recipe.write_text(text)
    out = tmp_path / "lag"
    assert main(["design", str(recipe), "--out", str(out), "--time-scale", "0.1"]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["design"]["status"] == "verified"
    ts = json.loads((out / "ts_model.json").read_text())
    assert ts["state_names"][-1] == "elevator_position" and len(ts["state_names"]) == 6
    assert main(["simulate", str(recipe), str(out), "--time-scale", "0.05"]) == 0


def test_more_halvings_allowed_only_decide_more_runs():
    """The step-halving check stops at its first agreement: a run decided at the
    third halving is the same run, bit for bit, whether three or five are allowed
    (what raising the landings' max_refinements relies on), and with two it is
    not converged."""
    from tsdesign.sim import IntegrationSettings, RunStatus

    plant, law, _, _ = _stiff_loop()
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0, 5.0)])

    def fly(k):
        return closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=0.5,
                           dt=0.02, anti_windup=False,
                           integration=IntegrationSettings(method="rk4", rtol=3e-13, max_refinements=k))

    two, three, five = fly(2), fly(3), fly(5)
    assert two.status == RunStatus.NOT_CONVERGED
    assert three.status == five.status == RunStatus.FLOWN
    assert [c["refine"] for c in three.integration["checks"]] == [c["refine"] for c in five.integration["checks"]] \
        == [2, 4, 8]
    np.testing.assert_array_equal(three.x, five.x)


def test_auto_hands_a_run_rk4_never_decides_to_lsoda(monkeypatch):
    """method="auto": when RK4 (the automatic choice for a non-stiff loop) never agrees
    with itself, LSODA with its own check decides the run — the same result as
    method="lsoda" — and the record keeps RK4's checks.  RK4 is made to disagree by
    moving each of its runs' states by an amount that grows with the refinement."""
    import tsdesign.sim.convergence as convergence
    from tsdesign.sim import IntegrationSettings, RunStatus

    plant, law, _, _ = _gain_loop(2.0, "slow")
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0, 5.0)])
    real = convergence.fly_pass

    def drifting(loop, stepper, dt, steps, **kw):
        out = real(loop, stepper, dt, steps, **kw)
        if stepper.name == "rk4":
            out.Z = out.Z + 1e-2 * stepper.refine
        return out

    def fly(method):
        settings = IntegrationSettings(method=method, max_refinements=2)
        return closed_loop(plant, law, REF, outputs=["x1", "x2"], trim=_trim(plant), reference=ref, t_final=1.0,
                           dt=0.02, anti_windup=False, integration=settings)

    monkeypatch.setattr(convergence, "fly_pass", drifting)
    assert fly("rk4").status == RunStatus.NOT_CONVERGED
    res, lsoda = fly("auto"), fly("lsoda")
    assert res.status == RunStatus.FLOWN and res.integration["converged"]
    assert res.integration["method"].startswith("LSODA")
    assert "after RK4 did not converge in 2 halvings" in res.integration["method"]
    assert [c.get("method") for c in res.integration["checks"]][:2] == ["rk4", "rk4"]
    np.testing.assert_array_equal(res.x, lsoda.x)


@pytest.mark.parametrize("method", ["rk4", "lsoda"])
def test_a_run_that_leaves_its_plants_envelope_stops_there_in_both_runtimes(method):
    """A plant that refuses states beyond x1 = 0.5 (OutOfValidityDomain, as the F-16's tables do)
    under a law that saturates its inputs (back-calculation acting): the single run stops as
    having left the envelope, at the interval where it did, with the model's own words — no
    exception, no solver error on the non-finite stages after it — and the same run in a batch
    beside a run that stays inside stops alike while its neighbour flies on."""
    from tsdesign import OutOfValidityDomain
    from tsdesign.sim import ClosedLoop, IntegrationSettings, PlantRows, RunStatus, closed_loop_batch

    class Fenced(LinearPlant):
        def derivatives(self, t, x, u):
            if np.any(np.asarray(x)[..., 0] > 0.5):
                raise OutOfValidityDomain("x1", float(np.max(np.asarray(x)[..., 0])), (-np.inf, 0.5), "the test fence")
            return super().derivatives(t, x, u)

    from tsdesign.polytope import GridWeights

    plant, ts0, aug, d0 = _plant_and_design()
    fenced = Fenced(plant.A, plant.B, limits=0.3)
    # two equal vertices weighted by x1: a non-finite x1 (the stages after the fence) makes the weights
    # and gains non-finite, which the back-calculation's least squares must never be handed
    ts = TSModel(np.stack([plant.A, plant.A]), np.stack([plant.B, plant.B]),
                 [GridWeights("x1", np.array([-2.0, 2.0]), np.eye(2))], plant.state_names, plant.input_names,
                 premise_states=("x1",))

    class Blend:
        def gains(self, beta):
            return sum(beta) * d0.K[0], sum(beta) * d0.N[0]

        def gains_rows(self, beta):
            s_ = beta.sum(axis=1)[:, None, None]
            return s_ * d0.K[0], s_ * d0.N[0]

    d = Blend()
    law = PDCLaw(d, ts, offset=(np.zeros(3), np.zeros(2)))
    ref = RampSequence([0.0, 0.0], [Command(0.0, 0, 1.0), Command(0.0, 1, -0.5)])
    settings = IntegrationSettings(method=method)
    one = closed_loop(fenced, law, REF, outputs=["x1", "x2"], trim=_trim(fenced), reference=ref, t_final=8.0,
                      dt=0.02, integration=settings)
    assert one.status == RunStatus.LEFT_ENVELOPE and "x1 = " in one.message and "the test fence" in one.message
    assert one.integration["converged"] and one.saturated.any()
    assert one.x[-1, 0] <= 0.5 and one.t[-1] < 8.0
    if method == "lsoda":
        return

    class Refs:  # one reference per run, kept with its rows
        def __init__(self, refs):
            self.refs = refs

        def take(self, idx):
            return Refs([self.refs[i] for i in idx])

        def __call__(self, t, x):
            return np.array([r(float(tt)) for r, tt in zip(self.refs, t, strict=True)])

    small = RampSequence([0.0, 0.0], [Command(0.0, 0, 0.1), Command(0.0, 1, -0.05)])
    loop = ClosedLoop(PlantRows(fenced), PDCLaw(d, ts, offset=(np.zeros((2, 3)), np.zeros((2, 2)))), REF,
                      ["x1", "x2"], np.zeros((2, 3)), np.zeros((2, 2)), Refs([ref, small]))
    runs = closed_loop_batch(loop, t_final_s=8.0, dt=0.02, integration=settings)
    assert runs[0].status == RunStatus.LEFT_ENVELOPE and "the test fence" in runs[0].message
    assert runs[1].status == RunStatus.FLOWN and runs[1].t[-1] == pytest.approx(8.0)
    assert abs(runs[0].t[-1] - one.t[-1]) <= 0.04
