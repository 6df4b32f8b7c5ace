"""Disturbance channels in the H∞ problem and the H2 bound on them (tsdesign.lmi.h2,
docs/disturbance_channels.md), each checked against an independent computation: python-control's
norms, a Lyapunov equation, the Riccati optimum of H2 state feedback, and a simulation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_continuous_are

from tsdesign.errors import InfeasibleDesign, InvalidInput, SolverFailed
from tsdesign.lmi import ReferenceModel, frozen_h2, frozen_hinf, h2_norm, model_reference, synthesize
from tsdesign.lmi.analysis import frozen_closed_loop
from tsdesign.polytope.ts_model import GridWeights, TSModel

REF = ReferenceModel([[-0.5]], [[0.5]], [[1.0]])


def _ts(seed: int, spread: float = 0.1) -> TSModel:
    rng = np.random.default_rng(seed)
    A0, B0 = rng.standard_normal((2, 2)), rng.standard_normal((2, 1))
    A = np.stack([A0 + spread * rng.standard_normal((2, 2)) for _ in range(2)])
    B = np.stack([B0 + spread * rng.standard_normal((2, 1)) for _ in range(2)])
    return TSModel(A, B, [GridWeights("x1", np.array([-1.0, 1.0]), np.eye(2))], ("x1", "x2"), ("u",),
                   premise_states=("x1",))


def _lti_aug(seed: int):
    """One LTI model with two disturbances and a reference channel too weak to couple (B_m = 1e-3)."""
    rng = np.random.default_rng(seed)
    ts = TSModel.from_lti(rng.standard_normal((3, 3)), rng.standard_normal((3, 2)))
    ref = ReferenceModel(-np.eye(2), 1e-3 * np.eye(2), np.eye(2))
    return model_reference(ts, ref, outputs=["x1", "x2"], disturbance_input=rng.standard_normal((3, 2)),
                           disturbance_names=["gust_u", "gust_w"])


# -- the disturbance input -----------------------------------------------------------------------

def test_disturbance_input_places_columns_and_keeps_names():
    ts = _ts(4)
    per_rule = np.stack([[[0.0], [1.0]], [[0.0], [2.0]]])  # (r, n, n_w): one column per rule
    aug = model_reference(ts, REF, outputs=["x1"], disturbance_input=per_rule, disturbance_names=["gust"])
    assert aug.n_w == 1 and aug.disturbance_names == ("gust",)
    np.testing.assert_array_equal(aug.Bw0[:, :2, 1:], per_rule)  # after the reference's column
    np.testing.assert_array_equal(aug.Bw0[:, 2:, 1:], 0.0)  # nothing on x_m, e_i
    old = model_reference(ts, REF, outputs=["x1"], disturbance=per_rule[0])
    new = model_reference(ts, REF, outputs=["x1"], disturbance_input=per_rule[0])
    np.testing.assert_array_equal(old.Bw0, new.Bw0)
    assert new.disturbance_names == ("w1",)


@pytest.mark.parametrize("kw, match", [
    ({"disturbance_input": np.zeros((3, 1))}, "must be"),
    ({"disturbance_input": np.ones((2, 1)), "disturbance_names": ["a", "b"]}, "2 distinct|1 distinct"),
    ({"disturbance_input": np.ones((2, 2)), "disturbance_names": ["a", "a"]}, "distinct"),
    ({"disturbance_input": np.ones((2, 1)), "disturbance": np.ones((2, 1))}, "not both"),
    ({"disturbance_names": ["a"]}, "without disturbance_input"),
    ({"disturbance_input": np.array([[np.nan], [1.0]])}, "non-finite"),
])
def test_disturbance_input_refuses_bad_shapes(kw, match):
    with pytest.raises(InvalidInput, match=match):
        model_reference(_ts(4), REF, outputs=["x1"], **kw)


def test_gamma_bounds_the_frozen_gain_from_reference_and_disturbance():
    """γ bounds ‖T_[r; w]→z‖∞ of every frozen loop (python-control), and the disturbance costs γ."""
    ts = _ts(4)
    aug = model_reference(ts, REF, outputs=["x1"], disturbance_input=[[0.0], [1.0]], disturbance_names=["gust"])
    plain = synthesize(model_reference(ts, REF, outputs=["x1"]), condition="quadratic")
    d = synthesize(aug, condition="quadratic")
    fro = frozen_hinf(d, aug, grid=7)
    assert fro["unstable"] == 0 and fro["max"] <= d.gamma * (1 + 1e-4)
    assert d.gamma >= plain.gamma * (1 - 1e-6)  # one more input cannot lower the bound


# -- the H2 norm and its bound -------------------------------------------------------------------

def test_h2_norm_matches_python_control_and_an_impulse_response():
    import control
    from scipy.integrate import quad

    rng = np.random.default_rng(0)
    A = rng.standard_normal((3, 3)) - 3.0 * np.eye(3)
    B, C = rng.standard_normal((3, 2)), rng.standard_normal((2, 3))
    ours = h2_norm(A, B, C)
    assert ours == pytest.approx(control.norm(control.ss(A, B, C, 0), 2), rel=1e-8)
    from scipy.linalg import expm

    energy = quad(lambda t: float(np.sum((C @ expm(A * t) @ B) ** 2)), 0.0, 40.0, limit=200)[0]
    assert ours == pytest.approx(np.sqrt(energy), rel=1e-6)  # ‖T‖₂² = ∫ ‖C e^{At} B‖_F² dt
    assert h2_norm(np.eye(2), np.ones((2, 1)), np.ones((1, 2))) == np.inf


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_h2_bound_meets_the_riccati_optimum_on_one_lti_model(seed):
    """Common-X H2 state feedback is exact for one LTI model: the bound is infeasible below the
    optimum ν* = √trace(B_wᵀ P B_w) of the Riccati equation and met just above it."""
    aug = _lti_aug(seed)
    A, Bu, Bw = aug.A[0], aug.Bu[0], aug.disturbance_columns()[0]
    P = solve_continuous_are(A, Bu, aug.Cz.T @ aug.Cz + 1e-12 * np.eye(A.shape[0]), aug.Dzu.T @ aug.Dzu)
    nu_star = float(np.sqrt(np.trace(Bw.T @ P @ Bw)))
    with pytest.raises((InfeasibleDesign, SolverFailed)):
        synthesize(aug, condition="lti", h2_bound=0.99 * nu_star)
    d = synthesize(aug, condition="lti", h2_bound=1.05 * nu_star)
    achieved = frozen_h2(d, aug)["max"]
    assert nu_star * (1 - 1e-6) <= achieved <= 1.05 * nu_star
    assert d.constraints["h2_bound"]["nu"] == pytest.approx(1.05 * nu_star)
    assert d.constraints["h2_bound"]["disturbances"] == ["gust_u", "gust_w"]


def test_h2_bound_holds_on_frozen_loops_and_lowers_the_h2_norm():
    ts = _ts(4)
    aug = model_reference(ts, REF, outputs=["x1"], disturbance_input=[[0.0], [1.0]], disturbance_names=["gust"])
    free = synthesize(aug, condition="quadratic")
    before = frozen_h2(free, aug, grid=9)["max"]
    nu = 0.3 * before
    d = synthesize(aug, condition="quadratic", h2_bound=nu)
    after = frozen_h2(d, aug, grid=9)
    assert after["max"] <= nu and after["max"] < 0.5 * before
    fro = frozen_hinf(d, aug, grid=7)  # γ still bounds the H∞ gain
    assert fro["unstable"] == 0 and fro["max"] <= d.gamma * (1 + 1e-4)
    assert d.gamma >= free.gamma * (1 - 1e-6)


def test_h2_bound_covers_time_varying_weights_by_a_simulated_variance():
    """Unit white noise on w, β switching every 0.5 s between the vertices: the stationary E[zᵀz]
    estimated by an exact discretisation of each frozen loop stays below ν² (module docstring)."""
    from scipy.linalg import expm, solve_continuous_lyapunov

    ts = _ts(4, spread=0.3)
    aug = model_reference(ts, REF, outputs=["x1"], disturbance_input=[[0.0], [1.0]], disturbance_names=["gust"])
    free = synthesize(aug, condition="quadratic")
    nu = 0.5 * frozen_h2(free, aug)["max"]
    d = synthesize(aug, condition="quadratic", h2_bound=nu)
    h, hold = 0.01, 50
    # exact covariance propagation (no sampling noise): Σ⁺ = Φ Σ Φᵀ + Q over a step h at a vertex,
    # Q = ∫₀ʰ e^{As} B Bᵀ e^{Aᵀs} ds = Σ∞ − Φ Σ∞ Φᵀ with Σ∞ that vertex's Gramian (stiff-safe)
    steps = []
    for i in range(aug.r):
        A, B, C, _ = frozen_closed_loop(d, aug, np.eye(aug.r)[i])
        Bw = B[:, aug.n_r:]
        G = solve_continuous_lyapunov(A, -Bw @ Bw.T)
        Phi = expm(A * h)
        steps.append((Phi, G - Phi @ G @ Phi.T, C))
    S = np.zeros((aug.n_a, aug.n_a))
    rng = np.random.default_rng(1)
    variances = []
    for _ in range(60):  # 60 holds of 0.5 s, each at a vertex drawn at random
        Phi, Q, C = steps[int(rng.integers(0, aug.r))]
        for _ in range(hold):
            S = Phi @ S @ Phi.T + Q
            variances.append(np.trace(C @ S @ C.T))
    assert max(variances) <= nu**2 * (1 + 1e-9)
    assert max(variances) > 0.05 * nu**2  # the test measures something


@pytest.mark.parametrize("kw, match", [
    ({"condition": "T1-Q", "mu": 0.1, "h2_bound": 1.0}, "one Lyapunov matrix"),
    ({"condition": "quadratic", "h2_bound": -1.0}, "positive number"),
])
def test_h2_bound_refusals(kw, match):
    aug = model_reference(_ts(4), REF, outputs=["x1"], disturbance_input=[[0.0], [1.0]])
    with pytest.raises(InvalidInput, match=match):
        synthesize(aug, **kw)


def test_h2_bound_needs_disturbance_inputs():
    with pytest.raises(InvalidInput, match="needs disturbance inputs"):
        synthesize(model_reference(_ts(4), REF, outputs=["x1"]), condition="quadratic", h2_bound=1.0)


def test_an_h2_design_saves_and_loads_with_its_bound(tmp_path):
    from tsdesign.lmi import Design

    aug = model_reference(_ts(4), REF, outputs=["x1"], disturbance_input=[[0.0], [1.0]], disturbance_names=["gust"])
    d = synthesize(aug, condition="quadratic", h2_bound=40.0)
    back = Design.load(d.save(tmp_path / "law"))
    assert back.constraints["h2_bound"] == d.constraints["h2_bound"]
    assert back.constraints["h2_bound"]["disturbances"] == ["gust"]
    np.testing.assert_array_equal(back.K[0], d.K[0])
