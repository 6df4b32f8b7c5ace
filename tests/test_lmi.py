"""LMI synthesis: the tests of docs/theorem1.md (r = 1 recipe, assembly
identity and mutations, the counterexample), orderings implied by the
conditions' nesting, and failure reporting."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tsdesign.errors import InfeasibleDesign
from tsdesign.lmi import (
    CERTIFIES,
    DesignStatus,
    ReferenceModel,
    frozen_hinf,
    model_reference,
    synthesize,
)
from tsdesign.lmi.analysis import hinf_norm
from tsdesign.lmi.conditions import symmetric, theta_blocks
from tsdesign.polytope import GridWeights, TSModel

REF2 = ReferenceModel(-0.5 * np.eye(2), 0.5 * np.eye(2), np.eye(2))


def random_lti_aug(seed, n=3, m=2):
    rng = np.random.default_rng(seed)
    ts = TSModel.from_lti(rng.standard_normal((n, n)), rng.standard_normal((n, m)))
    return model_reference(ts, REF2, outputs=["x1", "x2"])


def random_ts_aug(seed, spread=0.1, n=2, m=1, premise_states=("x1",)):
    """Two-rule TS plant around a random stabilisable pair; one premise."""
    rng = np.random.default_rng(seed)
    A0, B0 = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    A = np.stack([A0 + spread * rng.standard_normal((n, n)) for _ in range(2)])
    B = np.stack([B0 + spread * rng.standard_normal((n, m)) for _ in range(2)])
    name = premise_states[0] if premise_states else "p"
    ts = TSModel(A, B, [GridWeights(name, np.array([-1.0, 1.0]), np.eye(2))], ("x1", "x2"), ("u",),
                 premise_states=premise_states)
    ref = ReferenceModel([[-0.5]], [[0.5]], [[1.0]])
    return model_reference(ts, ref, outputs=["x1"])


# -- the r = 1 recipe (docs/theorem1.md §2) ------------------------------------------------

@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5])
def test_r1_theorem1_bounds_true_norm_and_approaches_brl(seed):
    aug = random_lti_aug(seed)
    brl = synthesize(aug, condition="lti")
    assert brl.ok and brl.certifies == CERTIFIES["lti"]
    gammas = {}
    for mu in (0.01, 0.1, 1.0):
        d = synthesize(aug, condition="T1-Q", mu=mu)
        assert d.status is DesignStatus.VERIFIED
        h = hinf_norm(*aug.closed_loop(0, d.K[0], d.N[0]), tol=1e-9)
        assert h <= d.gamma * (1 + 1e-4)
        assert d.gamma >= brl.gamma * (1 - 1e-3)
        gammas[mu] = d.gamma
    assert gammas[0.01] <= 1.05 * brl.gamma


def test_brl_gamma_is_the_true_norm_of_its_gains():
    aug = random_lti_aug(7)
    d = synthesize(aug, condition="lti")
    h = hinf_norm(*aug.closed_loop(0, d.K[0], d.N[0]), tol=1e-9)
    assert h <= d.gamma * (1 + 1e-4)


# -- assembly identity (docs/theorem1.md §2) -------------------------------------------------

def _finsler_vs_theta(aug, mutate=None, seed=0):
    """T (Q + He(X L)) T' (descriptor/Finsler form) against the Schur complement
    of the assembled Theta, for random numeric P, F, K, N, mu, gamma, Pdot."""
    rng = np.random.default_rng(seed)
    na, nwa = aug.n_a, aug.n_wa
    Pc = rng.standard_normal((na, na))
    Pc = Pc @ Pc.T + na * np.eye(na)
    Pdot = rng.standard_normal((na, na))
    Pdot = Pdot + Pdot.T
    F = rng.standard_normal((na, na)) + 3 * np.eye(na)
    K = rng.standard_normal((aug.m, na))
    N = rng.standard_normal((aug.m, aug.n_r))
    mu, gamma = 0.37, 1.9
    Acl, Bcl, Ccl, Dcl = aug.closed_loop(0, K, N)
    g2 = gamma**-2
    I = np.eye
    Q = np.block([[Pdot + g2 * Ccl.T @ Ccl, Pc, g2 * Ccl.T @ Dcl],
                  [Pc, np.zeros((na, na)), np.zeros((na, nwa))],
                  [g2 * Dcl.T @ Ccl, np.zeros((nwa, na)), g2 * Dcl.T @ Dcl - I(nwa)]])
    L = np.hstack([Acl, -I(na), Bcl])
    X = -np.vstack([F, mu * F, np.zeros((nwa, na))])
    XL = X @ L
    G = np.linalg.inv(F)
    T = np.block([[G, np.zeros((na, na + nwa))], [np.zeros((na, na)), G, np.zeros((na, nwa))],
                  [np.zeros((nwa, 2 * na)), I(nwa)]])
    lhs = T @ (Q + XL + XL.T) @ T.T
    R = G.T
    blocks = theta_blocks(aug, 0, 0, R, K @ R, N, R.T @ Pc @ R, gamma**2, mu, R.T @ Pdot @ R, "numpy")
    if mutate is not None:
        mutate(blocks, R, K @ R, R.T @ Pc @ R, mu, aug, N)
    Th = symmetric(blocks, "numpy")
    k = 2 * na + nwa
    schur = Th[:k, :k] - Th[:k, k:] @ np.linalg.inv(Th[k:, k:]) @ Th[k:, :k]
    return float(np.max(np.abs(lhs - schur))), float(np.max(np.abs(lhs)))


def test_assembly_identity_matches_the_finsler_form():
    for seed in range(3):
        aug = random_lti_aug(seed)
        err, scale = _finsler_vs_theta(aug, seed=seed)
        assert err < 1e-10 * scale


def _m_R_not_RT(b, R, S, P, mu, aug, N):
    b[1][0] = P + R - mu * (aug.A[0] @ R + aug.Bu[0] @ S)


def _m_plus_mu(b, R, S, P, mu, aug, N):
    b[1][0] = P + R.T + mu * (aug.A[0] @ R + aug.Bu[0] @ S)


def _m_sign_32(b, R, S, P, mu, aug, N):
    b[2][1] = -b[2][1]


def _m_drop_feedthrough(b, R, S, P, mu, aug, N):
    b[3][2] = np.zeros_like(b[3][2])


def _m_drop_BuN(b, R, S, P, mu, aug, N):
    b[2][0] = -aug.Bw0[0].T
    b[2][1] = -mu * aug.Bw0[0].T


@pytest.mark.parametrize("mutation", [_m_R_not_RT, _m_plus_mu, _m_sign_32, _m_drop_feedthrough, _m_drop_BuN])
def test_assembly_identity_catches_mutations(mutation):
    aug = random_lti_aug(1)
    err, scale = _finsler_vs_theta(aug, mutate=mutation, seed=1)
    assert err > 1e-6 * scale  # the correct assembly agrees to < 1e-10 * scale


# -- the counterexample (docs/theorem1.md §3) ------------------------------------------------

def _switched_aug(k=10.0):
    S1 = np.array([[-0.1, -1.0], [2.0, -0.1]])
    S2 = np.array([[-0.1, -2.0], [1.0, -0.1]])

    def blk(S):
        A = np.zeros((3, 3))
        A[:2, :2] = S
        A[2, 2] = -1.0
        return A

    A = np.stack([blk(S2), blk(S1)])  # p = -1 -> rule 1 (S2), p = +1 -> rule 2 (S1)
    B = np.zeros((2, 3, 1))
    B[:, 2, 0] = 1.0

    def premise(X):
        return np.tanh(k * X[..., 0] * X[..., 1])[..., None]

    ts = TSModel(A, B, [GridWeights("tanh(k x1 x2)", np.array([-1.0, 1.0]), np.eye(2))], ("x1", "x2", "x3"),
                 ("u",), premise=premise)
    Bw = np.zeros((3, 2))
    Bw[:2, :2] = 0.1 * np.eye(2)
    ref = ReferenceModel([[-0.2]], [[0.2]], [[1.0]])
    return model_reference(ts, ref, outputs=["x3"], effort_weight=0.0, disturbance=Bw)


def test_counterexample_printed_theorem_certifies_a_diverging_loop():
    aug = _switched_aug()
    printed = synthesize(aug, condition="T1-printed", mu=1.0)
    assert printed.status is DesignStatus.VERIFIED  # the LMIs as printed hold ...
    assert "FROZEN WEIGHTS ONLY" in printed.certifies
    fro = frozen_hinf(printed, aug, grid=11)
    assert fro["unstable"] == 0 and fro["max"] <= printed.gamma * (1 + 1e-4)  # ... for frozen weights
    ts = aug.ts_model

    def rhs(t, xi):
        b = ts.weights(ts.premises(xi[:3]))
        K, _ = printed.gains(b)
        return (np.tensordot(b, aug.A, 1) + np.tensordot(b, aug.Bu, 1) @ K) @ xi

    sol = solve_ivp(rhs, (0.0, 60.0), [1.0, 0, 0, 0, 0], rtol=1e-8, atol=1e-10)
    assert np.linalg.norm(sol.y[:, -1]) > 1e3  # but the time-varying TS loop diverges
    with pytest.raises(InfeasibleDesign, match="infeasible"):
        synthesize(aug, condition="T1-Q", mu=1.0)


# -- nesting of the conditions and failures ---------------------------------------------------

def test_conditions_nest_as_derived():
    aug = random_ts_aug(7)
    mu = 0.1
    q = synthesize(aug, condition="T1-Q", mu=mu)
    ph = synthesize(aug, condition="T1-phi", mu=mu, phi=0.1)
    pr = synthesize(aug, condition="T1-printed", mu=mu)
    tol = 1e-3
    assert pr.gamma <= ph.gamma * (1 + tol) and ph.gamma <= q.gamma * (1 + tol)
    quad = synthesize(aug, condition="quadratic")
    tuan = synthesize(aug, condition="quadratic", relaxation="tuan")
    npdc = synthesize(aug, condition="nonPDC-phi", phi=0.1)
    assert tuan.gamma <= quad.gamma * (1 + tol) and npdc.gamma <= quad.gamma * (1 + tol)
    for d in (q, ph, pr, quad, tuan, npdc):
        assert d.ok
        fro = frozen_hinf(d, aug, grid=7)
        assert fro["unstable"] == 0 and fro["max"] <= d.gamma * (1 + 1e-4), d.condition


def test_nonpdc_law_and_partition():
    aug = random_ts_aug(4)
    d = synthesize(aug, condition="nonPDC-phi", phi=0.2)
    beta = np.array([0.3, 0.7])
    K, N = d.gains(beta)
    F = 0.3 * d.F[0] + 0.7 * d.F[1]
    X = 0.3 * d.X[0] + 0.7 * d.X[1]
    np.testing.assert_allclose(K, F @ np.linalg.inv(X), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(N, 0.3 * d.N[0] + 0.7 * d.N[1])
    K1, K2, K3, Nj = d.partitioned(0)
    assert K1.shape == (1, 2) and K2.shape == (1, 1) and K3.shape == (1, 1) and Nj.shape == (1, 1)


def test_line_integral_condition_checked():
    aug = random_ts_aug(7, premise_states=("x2",))  # premise: a state that is not the tracked output
    d = synthesize(aug, condition="T1-LI", mu=0.1)
    assert d.ok
    printed = synthesize(aug, condition="T1-printed", mu=0.1)
    assert d.gamma >= printed.gamma * (1 - 1e-3)  # LI is a restriction of the printed LMIs
    fro = frozen_hinf(d, aug, grid=7)
    assert fro["unstable"] == 0 and fro["max"] <= d.gamma * (1 + 1e-4)
    no_premise_states = random_ts_aug(7, premise_states=None)
    with pytest.raises(ValueError, match="condition 1"):
        synthesize(no_premise_states, condition="T1-LI", mu=0.1)


def test_backed_off_resolve_improves_the_margin():
    aug = random_ts_aug(6)
    d = synthesize(aug, condition="T1-Q", mu=0.1)
    b = synthesize(aug, condition="T1-Q", mu=0.1, margin=0.05)
    assert b.ok and b.backoff == 0.05
    assert b.gamma <= d.gamma * np.sqrt(1.05) * (1 + 1e-6)
    assert b.min_margin > 10 * d.min_margin


def test_infeasible_problem_is_a_clear_error_never_a_none_gain():
    # an unstable mode the input cannot reach: no controller exists
    A = np.array([[1.0, 0.0], [0.0, -1.0]])
    B = np.array([[0.0], [1.0]])
    ts = TSModel.from_lti(A, B)
    aug = model_reference(ts, ReferenceModel([[-0.5]], [[0.5]], [[1.0]]), outputs=["x2"])
    for cond in ("lti", "T1-Q", "quadratic"):
        with pytest.raises(InfeasibleDesign, match="no verified design"):
            synthesize(aug, condition=cond, mu=0.1)
        d = synthesize(aug, condition=cond, mu=0.1, throw=False)
        assert d.status is DesignStatus.INFEASIBLE and d.K == [] and not d.ok


def test_argument_errors():
    aug = random_ts_aug(1)
    with pytest.raises(ValueError, match="condition"):
        synthesize(aug, condition="T2")
    with pytest.raises(ValueError, match="phi"):
        synthesize(aug, condition="T1-phi", mu=0.1)
    with pytest.raises(ValueError, match="mu must be > 0"):
        synthesize(aug, condition="T1-Q", mu=-1.0)
    with pytest.raises(ValueError, match="one-vertex"):
        synthesize(aug, condition="lti")
    with pytest.raises(ValueError, match="outputs"):
        model_reference(aug.ts_model, REF2, outputs=["x9"])
    with pytest.raises(ValueError, match="Hurwitz"):
        ReferenceModel([[0.1]], [[1.0]], [[1.0]])


@pytest.mark.parametrize("condition", ["T1-phi", "nonPDC-phi"])
def test_lifted_phi_term_is_the_same_problem(condition, monkeypatch):
    """From Condition.lift_min_rules rules the term Σφ_k(P_k + X) is a variable tied by an
    equality; the optimum must not change (Clarabel both ways)."""
    from tsdesign.lmi.conditions import Condition

    rng = np.random.default_rng(11)
    n, m = 2, 1
    A0, B0 = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    A = np.stack([A0 + 0.1 * rng.standard_normal((n, n)) for _ in range(4)])
    B = np.stack([B0 + 0.1 * rng.standard_normal((n, m)) for _ in range(4)])
    ts = TSModel(A, B, [GridWeights("x1", np.linspace(-1, 1, 4), np.eye(4))], ("x1", "x2"), ("u",),
                 premise_states=("x1",))
    aug = model_reference(ts, ReferenceModel([[-0.5]], [[0.5]], [[1.0]]), outputs=["x1"])
    kw = dict(condition=condition, phi=0.3, mu=0.3 if condition == "T1-phi" else None)
    lifted = synthesize(aug, **kw)
    monkeypatch.setattr(Condition, "lift_min_rules", 100)
    plain = synthesize(aug, **kw)
    assert lifted.ok and plain.ok
    assert lifted.gamma == pytest.approx(plain.gamma, rel=2e-4)



def test_output_weights_scale_the_integrated_errors_in_z():
    """z = [W_e e_i; W_u u]: W_e = diag(w) scales exactly the e_i rows of C_z, the
    certified gamma bounds the weighted loop's norm (python-control), and bad
    weights are refused."""
    aug = random_lti_aug(1)
    wa = model_reference(aug.ts_model, REF2, outputs=["x1", "x2"], output_weights=[2.0, 0.5])
    assert np.allclose(wa.Cz[:2], np.diag([2.0, 0.5]) @ aug.Cz[:2]) and np.allclose(wa.Cz[2:], aug.Cz[2:])
    d = synthesize(wa, condition="lti")
    h = hinf_norm(*wa.closed_loop(0, d.K[0], d.N[0]), tol=1e-9)
    assert h <= d.gamma * (1 + 1e-4)
    for bad in ([1.0], [1.0, 0.0], [1.0, float("nan")]):
        with pytest.raises(ValueError, match="output_weights"):
            model_reference(aug.ts_model, REF2, outputs=["x1", "x2"], output_weights=bad)
