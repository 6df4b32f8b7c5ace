"""Input-amplitude LMIs (tsdesign.lmi.input_bounds): exact Schur complements
at their boundary, the Theorem 1 containment sound (and exact at R = −P̃),
a double integrator where the bound binds — checked by integrating the
closed loop from every box vertex, not by the LMIs — the certified output
energy against the observability Gramian, two-rule TS designs on a grid of
frozen weights, and mutations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_lyapunov
from test_lmi import random_ts_aug

from tsdesign.lmi import InputBounds, ReferenceModel, model_reference, synthesize
from tsdesign.lmi.input_bounds import ResolvedInputBounds, augmented_state_names
from tsdesign.polytope.ts_model import TSModel

BOX = {"pos": 1.0, "vel": 0.5}


def double_integrator():
    ts = TSModel.from_lti(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]),
                          state_names=("pos", "vel"), input_names=("u",))
    return model_reference(ts, ReferenceModel([[-0.5]], [[0.5]], [[1.0]]), outputs=["pos"], effort_weight=1.0)


def box_vertices(aug, box):
    names = augmented_state_names(aug)
    out = []
    for signs in np.array(np.meshgrid(*[[-1.0, 1.0]] * len(box))).T.reshape(-1, len(box)):
        v = np.zeros(aug.n_a)
        for s, (k, d) in zip(signs, box.items(), strict=True):
            v[names.index(k)] = s * d
        out.append(v)
    return out


def peak_input(A_cl, K, x0s, t_final=40.0, dt=0.01):
    """max_t |K ξ(t)| of ξ̇ = A_cl ξ from each ξ₀ (matrix exponential on a grid)."""
    E = expm(A_cl * dt)
    peak = 0.0
    for x0 in x0s:
        x = np.array(x0, dtype=float)
        for _ in range(int(t_final / dt) + 1):
            peak = max(peak, float(np.max(np.abs(K @ x))))
            x = E @ x
    return peak


def _min_eig(M):
    return float(np.linalg.eigvalsh(0.5 * (M + M.T))[0])


# -- the LMIs themselves ------------------------------------------------------------------

def test_dual_lmis_are_exact_schur_complements_at_their_boundary():
    rng = np.random.default_rng(3)
    n = 4
    G = rng.standard_normal((n, n))
    X = G @ G.T + 0.1 * np.eye(n)
    F = rng.standard_normal((1, n))
    x0 = rng.standard_normal(n)
    c = float(x0 @ np.linalg.solve(X, x0))
    peak = math.sqrt(float((F @ np.linalg.solve(X, F.T))[0, 0]))
    for f, holds in ((0.99, True), (1.01, False)):
        rb = ResolvedInputBounds((0,), np.array([peak / f]), (f / math.sqrt(c) * x0)[None, :], ("u",))
        (_, contain), (_, bound) = rb.lmis([X], [F], "numpy")
        assert (_min_eig(contain) >= 0) is holds
        assert (_min_eig(bound) >= 0) is holds


def test_theorem1_containment_is_sound_and_exact_at_R_equal_minus_P():
    rng = np.random.default_rng(4)
    n = 3
    for trial in range(200):
        G = rng.standard_normal((n, n))
        P = G @ G.T + 0.1 * np.eye(n)
        R = -P + 0.5 * rng.standard_normal((n, n)) if trial else -P
        x0 = rng.standard_normal(n)
        rb = ResolvedInputBounds((0,), np.array([1.0]), x0[None, :], ("u",))
        (_, contain), _ = rb.lmis([P], [np.zeros((1, n))], "numpy", theorem1_R=R)
        Rinv_x0 = np.linalg.solve(R, x0)
        exact = float(Rinv_x0 @ P @ Rinv_x0)  # ξ₀ᵀ R⁻ᵀ P̃ R⁻¹ ξ₀
        if _min_eig(contain) >= 0:
            assert exact <= 1 + 1e-9
        if trial == 0:  # R = −P̃: the LMI holds iff the exact condition does
            scale = 1 / math.sqrt(exact)
            for f, holds in ((0.99, True), (1.01, False)):
                rb = ResolvedInputBounds((0,), np.array([1.0]), (f * scale * x0)[None, :], ("u",))
                (_, m), _ = rb.lmis([P], [np.zeros((1, n))], "numpy", theorem1_R=R)
                assert (_min_eig(m) >= 0) is holds


# -- the double integrator: the bound binds -----------------------------------------------

@pytest.mark.parametrize("condition,mu", [("lti", None), ("quadratic", None), ("T1-Q", 0.1)])
def test_double_integrator_input_bound_binds_and_holds_along_the_trajectories(condition, mu):
    aug = double_integrator()
    x0s = box_vertices(aug, BOX)
    free = synthesize(aug, condition=condition, mu=mu)
    A_free = aug.A[0] + aug.Bu[0] @ free.K[0]
    ubar = 0.3
    assert peak_input(A_free, free.K[0], x0s) > 10 * ubar  # the free design saturates from the box
    d = synthesize(aug, condition=condition, mu=mu, input_bounds=InputBounds({"u": ubar}, BOX))
    assert d.ok and d.constraints["input_bounds"]["limits_SI"] == {"u": ubar}
    A_cl = aug.A[0] + aug.Bu[0] @ d.K[0]
    assert np.max(np.linalg.eigvals(A_cl).real) < 0
    p = peak_input(A_cl, d.K[0], x0s)
    assert p <= ubar * (1 + 1e-6), p   # never beyond the limit ...
    assert p >= 0.85 * ubar, p         # ... and the limit is what shapes the design
    assert d.gamma > free.gamma
    # the certified transient energy: ∫|z|² = ξ₀ᵀ W_o ξ₀ <= ρ γ² (W_o: observability Gramian, ρ: the level)
    level = d.constraints["input_bounds"]["level"]
    assert d.constraints["input_bounds"]["level_searched"] and level > 0
    C_cl = aug.Cz + aug.Dzu @ d.K[0]
    Wo = solve_continuous_lyapunov(A_cl.T, -C_cl.T @ C_cl)
    assert max(float(x @ Wo @ x) for x in x0s) <= level * d.gamma**2 * (1 + 1e-6)
    # the searched level beats the unit level set
    fixed = synthesize(aug, condition=condition, mu=mu, input_bounds=InputBounds({"u": ubar}, BOX, level=1.0))
    assert fixed.ok and fixed.gamma >= d.gamma * (1 - 1e-6)
    # the searched level given (a recipe's `level` key): the searched design again, gains bit for bit
    again = synthesize(aug, condition=condition, mu=mu, input_bounds=InputBounds({"u": ubar}, BOX, level=level))
    assert not again.constraints["input_bounds"]["level_searched"] and again.gamma == d.gamma
    assert all(np.array_equal(a, b) for a, b in zip(again.K, d.K, strict=True))


def test_a_larger_limit_costs_less_gamma():
    aug = double_integrator()
    g = [synthesize(aug, condition="lti", input_bounds=InputBounds({"u": u}, BOX, level=1.0)).gamma
         for u in (0.3, 1.0, 3.0)]
    assert g[0] > g[1] > g[2]


@pytest.mark.parametrize("condition", ["quadratic", "nonPDC-phi", "T1-phi"])
def test_two_rule_designs_keep_every_frozen_loop_within_the_limit(condition):
    aug = random_ts_aug(1)
    box = {"x1": 1.0, "x2": 1.0}
    x0s = box_vertices(aug, box)
    free = synthesize(aug, condition=condition, mu=0.1, phi=0.5)
    ubar = 0.5 * max(peak_input(aug.A[0] + aug.Bu[0] @ free.gains(np.eye(2)[0])[0],
                                free.gains(np.eye(2)[0])[0], x0s, t_final=20.0, dt=0.02), 1e-3)
    d = synthesize(aug, condition=condition, mu=0.1, phi=0.5, input_bounds=InputBounds({"u": ubar}, box))
    assert d.ok
    for b1 in np.linspace(0, 1, 5):
        beta = np.array([b1, 1 - b1])
        K = d.gains(beta)[0]
        A = np.tensordot(beta, aug.A, axes=1) + np.tensordot(beta, aug.Bu, axes=1) @ K
        assert peak_input(A, K, x0s, t_final=20.0, dt=0.02) <= ubar * (1 + 1e-6), b1


# -- mutations: each breaks the certificate, and the trajectory check sees it ---------------

def _mutant(monkeypatch, how):
    orig = ResolvedInputBounds.lmis

    def lmis(self, lyap, gain, backend, **kw):
        out = orig(self, lyap, gain, backend, **kw)
        if how == "no containment":
            return [x for x in out if not x[0].startswith("contain")]
        if how == "ubar not squared":
            return orig(ResolvedInputBounds(self.inputs, np.sqrt(self.ubar), self.vertices, self.names),
                        lyap, gain, backend, **kw)
        if how == "half box":
            return orig(ResolvedInputBounds(self.inputs, self.ubar, 0.5 * self.vertices, self.names),
                        lyap, gain, backend, **kw)
        raise AssertionError(how)

    monkeypatch.setattr(ResolvedInputBounds, "lmis", lmis)


@pytest.mark.parametrize("how", ["no containment", "ubar not squared", "half box"])
def test_mutated_input_bound_lmis_are_caught_by_the_trajectory_check(monkeypatch, how):
    aug = double_integrator()
    _mutant(monkeypatch, how)
    ubar = 0.3
    d = synthesize(aug, condition="lti", input_bounds=InputBounds({"u": ubar}, BOX, level=1.0), throw=False)
    assert d.ok  # the mutated LMIs verify against themselves ...
    A_cl = aug.A[0] + aug.Bu[0] @ d.K[0]
    assert peak_input(A_cl, d.K[0], box_vertices(aug, BOX)) > 1.05 * ubar  # ... but the aircraft saturates


# -- arguments ------------------------------------------------------------------------------

def test_input_bound_arguments_are_checked_by_name():
    aug = double_integrator()
    for kw, msg in [({"limits": {"u": 0.0}, "initial_box": BOX}, r"limits\['u'\]"),
                    ({"limits": {}, "initial_box": BOX}, "at least one input"),
                    ({"limits": {"u": 1.0}, "initial_box": {}}, "nonzero"),
                    ({"limits": {"u": 1.0}, "initial_box": {"pos": math.nan}}, r"initial_box\['pos'\]"),
                    ({"limits": {"u": 1.0}, "initial_box": BOX, "level": -1.0}, "level")]:
        with pytest.raises(ValueError, match=msg):
            InputBounds(**kw)
    with pytest.raises(ValueError, match="'throttle' is not an input"):
        synthesize(aug, condition="lti", input_bounds=InputBounds({"throttle": 1.0}, BOX))
    with pytest.raises(ValueError, match="'alpha' is not an augmented state"):
        synthesize(aug, condition="lti", input_bounds=InputBounds({"u": 1.0}, {"alpha": 1.0}))
    assert augmented_state_names(aug) == ("pos", "vel", "xm1", "int_pos")
    for ib in (InputBounds({"u": 0.3}, BOX), InputBounds({"u": 0.3}, BOX, level=20.0)):
        assert InputBounds.from_dict(ib.as_dict()) == ib


# -- rate bounds on the actuator positions ----------------------------------------------------------

def _lagged_double_integrator(tau=0.2):
    """pos'' = δ, δ̇ = (u − δ)/τ: the actuator position a state of the design model."""
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau]])
    B = np.array([[0.0], [0.0], [1.0 / tau]])
    ts = TSModel.from_lti(A, B, state_names=("pos", "vel", "u_position"), input_names=("u",))
    return model_reference(ts, ReferenceModel([[-0.5]], [[0.5]], [[1.0]]), outputs=["pos"], effort_weight=1.0)


def _peak_rate(aug, d, x0s):
    """max_t |δ̇(t)| of the closed loop from each ξ₀ (r = 0), δ̇ = row of (A + B K) ξ."""
    A_cl = aug.A[0] + aug.Bu[0] @ d.K[0]
    row = A_cl[2:3, :]  # the position state's derivative
    return peak_input(A_cl, row, x0s)


@pytest.mark.parametrize("condition, kw", [("lti", {}), ("T1-Q", {"mu": 0.3})])
@pytest.mark.parametrize("rbar", [2.0, 0.5])
def test_a_rate_bound_keeps_the_actuator_within_its_rate_from_every_box_vertex(condition, kw, rbar):
    """Flown from the box's vertices (the linear loop integrated, not the LMIs), the certified
    design's actuator rate stays within r̄ and comes within a factor 2 of it (the bound binds); the
    unbounded design's rate exceeds it; two solvers agree on γ at a fixed level."""
    aug = _lagged_double_integrator()
    box = {"pos": 1.0, "vel": 0.5}
    x0s = box_vertices(aug, box)
    free = synthesize(aug, condition=condition, **kw)
    assert _peak_rate(aug, free, x0s) > 10 * rbar
    bounds = InputBounds({}, box, level=1.0, rates={"u": rbar})
    d = synthesize(aug, condition=condition, input_bounds=bounds, **kw)
    peak = _peak_rate(aug, d, x0s)
    assert 0.5 * rbar <= peak <= rbar * (1 + 1e-6)
    assert d.constraints["input_bounds"]["rates_SI_per_s"] == {"u": rbar}
    assert any(name.startswith("rbound[u,") for name in d.margins)
    other = synthesize(aug, condition=condition, input_bounds=bounds, solver="TSDESIGN-IPM", **kw)
    assert other.gamma == pytest.approx(d.gamma, rel=1e-3)


def test_a_rate_bound_needs_the_actuator_in_the_design_model():
    aug = double_integrator()
    with pytest.raises(Exception, match="no position state 'u_position'"):
        synthesize(aug, condition="lti", input_bounds=InputBounds({}, BOX, rates={"u": 1.0}))
    with pytest.raises(Exception, match="rates\\['u'\\] must be a number > 0"):
        InputBounds({}, BOX, rates={"u": -1.0})


# -- rate weights in the performance output ------------------------------------------------------------

def test_a_rate_weight_is_the_actuators_rate_in_z_and_slows_the_surface():
    """model_reference(rate_weights=...) adds w·δ̇ to z: the row equals w times the design model's
    own derivative of the position (random states and commands); a heavy weight lowers the surface's
    peak rate from the box's vertices (the loop integrated), at a cost in γ."""
    aug0 = _lagged_double_integrator()
    ts = aug0.ts_model
    ref = ReferenceModel([[-0.5]], [[0.5]], [[1.0]])
    aug = model_reference(ts, ref, outputs=["pos"], effort_weight=1.0, rate_weights={"u": 3.0})
    assert aug.n_z == aug0.n_z + 1
    rng = np.random.default_rng(0)
    for _ in range(5):
        xi, u = rng.standard_normal(aug.n_a), rng.standard_normal(1)
        dpos = (ts.A[0] @ xi[:3] + ts.B[0] @ u)[2]
        assert (aug.Cz[-1] @ xi + aug.Dzu[-1] @ u) == pytest.approx(3.0 * dpos, rel=1e-12)
    x0s = box_vertices(aug, {"pos": 1.0, "vel": 0.5})
    peaks = {}
    for w in (None, 30.0):
        a = aug0 if w is None else model_reference(ts, ref, outputs=["pos"], effort_weight=1.0, rate_weights={"u": w})
        d = synthesize(a, condition="quadratic")
        peaks[w] = (_peak_rate(aug0, d, x0s), d.gamma)
    assert peaks[30.0][0] < 0.1 * peaks[None][0] and peaks[30.0][1] > peaks[None][1]
    with pytest.raises(Exception, match="no position state"):
        model_reference(double_integrator().ts_model, ref, outputs=["pos"], rate_weights={"u": 1.0})


def test_the_chosen_level_is_not_solved_twice_and_is_the_fixed_level_design():
    """A μ-free design's level search ends with the chosen level solved once (its last trial, not a
    repeat), and its gains are those of the design with that level fixed (one solve, independent)."""
    aug = double_integrator()
    d = synthesize(aug, condition="quadratic", input_bounds=InputBounds({"u": 0.3}, BOX))
    levels = [t["level"] for t in d.mu_search]
    assert len(levels) == len(set(levels))  # every trial at its own level
    chosen = d.constraints["input_bounds"]["level"]
    fixed = synthesize(aug, condition="quadratic", input_bounds=InputBounds({"u": 0.3}, BOX, level=chosen))
    assert fixed.gamma == pytest.approx(d.gamma, rel=1e-9)
    np.testing.assert_allclose(fixed.K[0], d.K[0], rtol=1e-6, atol=1e-9)
