"""Sampled (discrete-time) designs: synthesize(..., sample_time_s=T) on the sampled TS model
(tsdesign.lmi.sampled, docs/sampled_design.md), checked against scipy's ZOH discretisation,
python-control's discrete-time H∞ norm, the continuous design as T → 0 and a simulation of the
sampled-data loop (the continuous plant integrated between samples, the command held)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import cont2discrete

from tsdesign.errors import InvalidInput
from tsdesign.lmi import PoleRegion, ReferenceModel, frozen_hinf, model_reference, synthesize
from tsdesign.lmi.analysis import frozen_closed_loop, hinf_norm
from tsdesign.lmi.sampled import discretize, frozen_discrete_loop
from tsdesign.polytope.ts_model import GridWeights, TSModel

REF = ReferenceModel([[-0.5]], [[0.5]], [[1.0]])


def _ts_aug(seed: int):
    rng = np.random.default_rng(seed)
    A0, B0 = rng.standard_normal((2, 2)), rng.standard_normal((2, 1))
    A = np.stack([A0 + 0.1 * rng.standard_normal((2, 2)) for _ in range(2)])
    B = np.stack([B0 + 0.1 * rng.standard_normal((2, 1)) for _ in range(2)])
    ts = TSModel(A, B, [GridWeights("x1", np.array([-1.0, 1.0]), np.eye(2))], ("x1", "x2"), ("u",),
                 premise_states=("x1",))
    return model_reference(ts, REF, outputs=["x1"], disturbance_input=[[0.0], [0.5]])


def _lti_aug(seed: int):
    rng = np.random.default_rng(seed)
    ts = TSModel.from_lti(rng.standard_normal((3, 3)), rng.standard_normal((3, 2)))
    return model_reference(ts, ReferenceModel(-np.eye(2), np.eye(2), np.eye(2)), outputs=["x1", "x2"])


def test_the_delta_form_is_scipys_zoh_discretisation():
    aug = _ts_aug(4)
    T = 0.07
    d = discretize(aug, T)
    for i in range(aug.r):
        B = np.hstack([aug.Bu[i], aug.Bw0[i]])
        Phi, Gam, *_ = cont2discrete((aug.A[i], B, np.eye(aug.n_a), 0.0), T, method="zoh")
        np.testing.assert_allclose(np.eye(aug.n_a) + T * d.A[i], Phi, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(T * np.hstack([d.Bu[i], d.Bw0[i]]), Gam, rtol=1e-10, atol=1e-12)
    assert d.info["sample_time_s"] == T
    np.testing.assert_array_equal(d.Cz, aug.Cz)


@pytest.mark.parametrize("seed", [0, 1])
def test_one_lti_model_sampled_is_exact_and_tends_to_the_continuous_design(seed):
    """State feedback by the discrete bounded-real lemma is exact for one model: the loop it gives
    has a discrete H∞ norm (python-control) just below γ; and γ_T → γ_continuous as T → 0."""
    aug = _lti_aug(seed)
    cont = synthesize(aug, condition="lti")
    gammas = {}
    for T in (0.2, 0.05, 0.01):
        d = synthesize(aug, condition="lti", sample_time_s=T)
        achieved = hinf_norm(*frozen_discrete_loop(d, aug, np.ones(1), T), tol=1e-9, dt=T)
        assert d.gamma * (1 - 1e-2) <= achieved <= d.gamma * (1 + 1e-6)
        assert d.constraints["sampled"]["sample_time_s"] == T
        gammas[T] = d.gamma
    assert abs(gammas[0.01] / cont.gamma - 1) < 2e-3


def test_a_sampled_ts_design_bounds_every_frozen_sampled_loop():
    aug = _ts_aug(4)
    T = 0.1
    d = synthesize(aug, condition="quadratic", sample_time_s=T)
    fro = frozen_hinf(d, aug, grid=9)  # each point's continuous model interpolated, then sampled exactly
    assert fro["unstable"] == 0
    assert np.all(fro["norms"][:aug.r] <= d.gamma * (1 + 1e-5))  # the vertices: the certificate's own loops
    assert fro["max"] <= d.gamma * (1 + 1e-2)  # between them: the O(T²) difference, measured
    assert np.all(fro["poles"].real < 0)  # ln(z)/T of stable sampled poles


def test_the_sampled_data_loop_flies_as_the_sampled_model_says():
    """The continuous plant integrated between samples (solve_ivp), the command u = Kξ_k + N r
    held over each sample: the states at the samples are Φ_cl^k ξ_0 (one vertex, r = 0)."""
    aug = _lti_aug(1)
    T = 0.2
    d = synthesize(aug, condition="lti", sample_time_s=T)
    K = d.K[0]
    A, Bu = aug.A[0], aug.Bu[0]
    xi = np.array([1.0, -0.5, 0.3, 0.0, 0.0, 0.2, -0.1])
    Phi_cl = frozen_discrete_loop(d, aug, np.ones(1), T)[0]
    pred, flown = xi.copy(), xi.copy()
    for _ in range(25):
        u = K @ flown
        flown = solve_ivp(lambda t, x, u=u: A @ x + Bu @ u, (0.0, T), flown, rtol=1e-11, atol=1e-13).y[:, -1]
        pred = Phi_cl @ pred
    np.testing.assert_allclose(flown, pred, rtol=1e-7, atol=1e-9)


def test_a_continuous_design_flown_slowly_sampled_is_worse_than_the_sampled_design():
    """Why the certificate must know T: the continuous law's gains held over a long sample lose
    what the sampled design keeps."""
    aug = _lti_aug(0)
    T = 0.5
    cont = synthesize(aug, condition="lti")
    d = synthesize(aug, condition="lti", sample_time_s=T)
    beta = np.ones(1)
    sampled_cont = frozen_discrete_loop(cont, aug, beta, T)
    rho_cont = float(np.max(np.abs(np.linalg.eigvals(sampled_cont[0]))))
    h_cont = hinf_norm(*sampled_cont, dt=T) if rho_cont < 1 else np.inf
    h_samp = hinf_norm(*frozen_discrete_loop(d, aug, beta, T), dt=T)
    assert h_samp <= d.gamma * (1 + 1e-6) < h_cont
    assert np.isfinite(hinf_norm(*frozen_closed_loop(cont, aug, beta)))  # the continuous loop itself is fine


@pytest.mark.parametrize("kw, match", [
    ({"condition": "T1-Q", "mu": 0.1, "sample_time_s": 0.1}, "'quadratic' and 'lti'"),
    ({"condition": "quadratic", "sample_time_s": 0.0}, "positive number of seconds"),
    ({"condition": "quadratic", "sample_time_s": 0.1, "pole_region": PoleRegion(1.0)}, "s-plane"),
    ({"condition": "quadratic", "sample_time_s": 0.1, "h2_bound": 1.0}, "sampled design"),
])
def test_sampled_refusals(kw, match):
    with pytest.raises(InvalidInput, match=match):
        synthesize(_ts_aug(4), **kw)


# -- the engineering verdict of a sampled law -----------------------------------------------------

@pytest.mark.parametrize("num, den", [([4.0], [1, 3, 3, 1]), ([1.0], [1, 1, 0]), ([0.5, 2.0], [1, 0.8, 4, 0.5])])
def test_sampled_loop_margins_are_python_controls(num, den):
    """A textbook loop sampled with a hold (T = 0.2 s): our discrete response, gain and phase
    margins against python-control's on the discrete-time system."""
    import math

    import control

    from tsdesign.lmi.margins import frequency_grid, frequency_response, siso_margins

    T = 0.2
    Lz = control.c2d(control.ss(control.tf(num, den)), T, "zoh")
    w = frequency_grid(Lz.A, dt=T)
    assert w[-1] < np.pi / T
    resp = frequency_response(Lz.A, Lz.B, Lz.C, Lz.D, w, dt=T)[:, 0, 0]
    np.testing.assert_allclose(resp[::97], [complex(Lz(np.exp(1j * x * T))) for x in w[::97]], rtol=1e-9)

    def response(x):
        return frequency_response(Lz.A, Lz.B, Lz.C, Lz.D, x, dt=T)[:, 0, 0]

    m = siso_margins(resp, w, response)
    gm, pm, *_ = control.stability_margins(Lz)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-2)
    assert m.gain_margin_db == (pytest.approx(20 * math.log10(gm), abs=1e-2) if np.isfinite(gm) else math.inf)


def test_a_sampled_designs_verdict_is_the_sampled_loops():
    """The actuator break of a sampled design: scaling the held command by its gain margin puts the
    sampled closed loop on the unit circle, and the sampled loop keeps less phase than the same
    gains read continuously, by about the hold's lag ω_c T/2."""
    import dataclasses
    import math

    from tsdesign.lmi.engineering import analyze_design, frozen_loop

    aug = _lti_aug(0)
    T = 0.05
    d = synthesize(aug, condition="lti", sample_time_s=T)
    beta = np.ones(1)
    fl = frozen_loop(d, aug, beta, sample_time_s=T)
    out = analyze_design(d, aug, {"trim": beta})
    assert out["sample_time_s"] == T and "sampled-data loops" in out["method"]
    rows = {r["break"]: r for r in out["loops"]}
    Phi, Gam, C, _ = fl.actuators
    for j, name in enumerate(aug.ts_model.input_names):
        r = rows[f"actuator:{name}"]
        if not math.isfinite(r["gain_margin_db"]):
            continue
        g = np.ones(aug.m)
        g[j] = 10 ** (r["gain_margin_db"] / 20)
        up = max(abs(np.linalg.eigvals(Phi - Gam @ np.diag(g) @ C)))
        g[j] = 10 ** (-r["gain_margin_db"] / 20)
        down = max(abs(np.linalg.eigvals(Phi - Gam @ np.diag(g) @ C)))
        assert min(abs(up - 1.0), abs(down - 1.0)) < 1e-3  # one of the two edges is the margin's
    plain = dataclasses.replace(d, constraints={})  # the same gains, read as a continuous law
    crow = {r["break"]: r for r in analyze_design(plain, aug, {"trim": beta})["loops"]}
    for name in aug.ts_model.input_names:
        s, c = rows[f"actuator:{name}"], crow[f"actuator:{name}"]
        if c["crossover_rad_s"] is None or s["crossover_rad_s"] is None:
            continue
        lag = math.degrees(c["crossover_rad_s"] * T / 2)
        assert c["phase_margin_deg"] - s["phase_margin_deg"] == pytest.approx(lag, rel=0.25, abs=0.2)


# -- the certified delay ---------------------------------------------------------------------------

def test_the_delayed_vertex_matrix_is_the_late_command_recursion():
    from tsdesign.lmi.delay import delayed_vertices

    aug = _lti_aug(1)
    T, N = 0.05, 3
    d = synthesize(aug, condition="lti", sample_time_s=T)
    (A,) = delayed_vertices(d, aug, T, N)
    Phi, Gam = np.eye(aug.n_a) + T * discretize(aug, T).A[0], T * discretize(aug, T).Bu[0]
    rng = np.random.default_rng(0)
    xi, past = rng.standard_normal(aug.n_a), [rng.standard_normal(aug.m) for _ in range(N)]  # u_{k-1}..u_{k-N}
    chi = np.concatenate([xi, *past])
    for _ in range(12):
        u = d.K[0] @ xi
        xi = Phi @ xi + Gam @ past[-1]  # the command computed N samples ago reaches the plant
        past = [u, *past[:-1]]
        chi = A @ chi
        np.testing.assert_allclose(chi, np.concatenate([xi, *past]), rtol=1e-12, atol=1e-12)


def test_one_models_certified_delay_is_where_its_delayed_loop_loses_stability_and_its_margin_says():
    """For one LTI model a common P exists iff the delayed loop is Schur-stable, so the certified N
    is the last N before the spectral radius reaches 1 — and the sampled verdict's all-actuator
    delay margin (a frequency-domain figure) says the same within one sample."""
    from tsdesign.lmi.delay import certified_delay, delayed_vertices
    from tsdesign.lmi.engineering import analyze_design

    aug = _lti_aug(0)
    T = 0.01
    d = synthesize(aug, condition="lti", sample_time_s=T)
    out = certified_delay(d, aug, T, max_samples=30)
    N = out["certified_samples"]
    assert 1 <= N < 30 and out["certified_delay_s"] == pytest.approx(N * T)
    rho = [max(abs(np.linalg.eigvals(delayed_vertices(d, aug, T, k)[0]))) for k in (N, N + 1)]
    assert rho[0] < 1 <= rho[1]
    tau = {r["break"]: r for r in analyze_design(d, aug, {"trim": np.ones(1)})["loops"]}["all actuators"]
    assert abs(tau["delay_margin_s"] / T - N) <= 1.0


def test_a_ts_laws_certified_delay_holds_under_random_switching():
    """A continuous TS law with a pole region (well damped), flown every 20 ms: its certified delay
    grows as the region's radius (its bandwidth) shrinks, and any switching sequence at the
    certified delay decays."""
    from tsdesign.lmi.delay import certified_delay, delayed_vertices

    aug = _ts_aug(4)
    T = 0.02
    found = []
    for radius in (10.0, 3.0):
        d = synthesize(aug, condition="quadratic", pole_region=PoleRegion(0.5, radius))
        out = certified_delay(d, aug, T, max_samples=15)
        N = out["certified_samples"]
        assert N >= 1 and out["tried"][-1]["certified"] is (N == 15)
        found.append(N)
        As = delayed_vertices(d, aug, T, N)
        rng = np.random.default_rng(2)
        for _ in range(10):  # any switching sequence decays (the common P)
            chi = rng.standard_normal(As[0].shape[0])
            start = np.linalg.norm(chi)
            for _ in range(1500):
                chi = As[int(rng.integers(0, aug.r))] @ chi
            assert np.linalg.norm(chi) < 1e-2 * start
    assert found[1] > found[0]
