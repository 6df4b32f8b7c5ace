"""The block-SDP interior-point solver (tsdesign.lmi.sdp) against Clarabel,
its own dual certificate, and the conic-data unpacking."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
import scipy.sparse as sp
from test_lmi import random_ts_aug

from tsdesign.lmi import DesignStatus, synthesize
from tsdesign.lmi.sdp import BlockSDP, _smat, solve_block_sdp
from tsdesign.lmi.sdp_cvxpy import TsdesignIPM


def _random_problem(seed: int):
    """A few coupled LMIs (Lyapunov inequalities of random stable matrices
    sharing variables), a nonnegative variable, an equality and a bound."""
    rng = np.random.default_rng(seed)
    n = 4
    P = cp.Variable((n, n), symmetric=True)
    Q = cp.Variable((n, n), symmetric=True)
    t = cp.Variable(nonneg=True)
    cons = [P >> np.eye(n), Q >> 0.1 * np.eye(n), P[0, 0] == Q[1, 1] + 1.0, cp.abs(Q[0, 1]) <= 0.5]
    for _ in range(3):
        A = rng.standard_normal((n, n))
        A -= (np.max(np.linalg.eigvals(A).real) + 1.0) * np.eye(n)  # stable: the problem is feasible
        cons.append(A.T @ P + P @ A + Q << -t * np.eye(n))
    cons.append(t <= 2.0)
    obj = cp.Minimize(cp.trace(P) + 0.3 * cp.trace(Q) - t + rng.standard_normal() * P[0, 1])
    return cp.Problem(obj, cons), P


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_ipm_matches_clarabel_on_random_lmi_problems(seed):
    prob, P = _random_problem(seed)
    prob.solve(solver="CLARABEL", tol_gap_abs=1e-8, tol_gap_rel=1e-8, tol_feas=1e-8)
    assert prob.status == "optimal"
    ref_val, ref_P = prob.value, P.value.copy()
    prob.solve(solver=TsdesignIPM())
    assert prob.status == "optimal"
    assert prob.value == pytest.approx(ref_val, rel=1e-6, abs=1e-7)
    assert np.max(np.abs(P.value - ref_P)) < 1e-4 * max(1.0, np.max(np.abs(ref_P)))


def test_dual_certificate_and_gap():
    """X ⪰ 0 with A(X) + c = 0 (weak duality makes −⟨B, X⟩ a lower bound):
    the returned pair brackets the optimum independently of the stopping test."""
    prob, _ = _random_problem(7)
    data, _, _ = prob.get_problem_data(TsdesignIPM())
    d = data["dims"]
    sdp = BlockSDP.from_conic(data["c"], data["A"], data["b"], d.zero, d.nonneg, list(d.psd))
    res = solve_block_sdp(sdp, tol_gap=1e-9, tol_feas=1e-9)
    assert res.status == "Solved"
    for Xg in res.X:
        assert np.linalg.eigvalsh(Xg).min() > -1e-12
    resid = sdp.adjoint(res.X) + sdp.c + (sdp.A_eq.T @ res.nu if sdp.A_eq is not None else 0.0)
    assert np.linalg.norm(resid) < 1e-7 * (1 + np.linalg.norm(sdp.c))
    lower = -sum(float(np.sum(g.B * Xg)) for g, Xg in zip(sdp.groups, res.X, strict=True)) - (
        float(sdp.b_eq @ res.nu) if sdp.b_eq is not None else 0.0)
    assert lower <= res.primal_objective + 1e-9
    assert res.primal_objective - lower < 1e-7 * (1 + abs(lower))
    # the primal point is feasible: every slack block is PSD
    for Sg in sdp.slack(res.x):
        assert np.linalg.eigvalsh(Sg).min() > -1e-8


def test_conic_unpacking_reproduces_the_rows():
    """svec rows → blocks → svec rows again equals b − A x for random x."""
    prob, _ = _random_problem(3)
    data, _, _ = prob.get_problem_data(TsdesignIPM())
    d = data["dims"]
    sdp = BlockSDP.from_conic(data["c"], data["A"], data["b"], d.zero, d.nonneg, list(d.psd))
    x = np.random.default_rng(0).standard_normal(sdp.n)
    s = data["b"] - sp.csr_array(data["A"]) @ x
    row = d.zero + d.nonneg
    blocks = [S for Sg in sdp.slack(x) for S in Sg]
    nonneg = [B[0, 0] for B in blocks if B.shape == (1, 1)]
    np.testing.assert_allclose(nonneg, s[d.zero:row], atol=1e-12)
    psd = [B for B in blocks if B.shape != (1, 1)]
    for size, S in zip(d.psd, psd, strict=True):
        ns = size * (size + 1) // 2
        np.testing.assert_allclose(_smat(s[row:row + ns][None], size)[0], S, atol=1e-12)
        row += ns


def test_ipm_reports_infeasible():
    P = cp.Variable((3, 3), symmetric=True)
    prob = cp.Problem(cp.Minimize(cp.trace(P)), [P >> np.eye(3), P << -np.eye(3)])
    prob.solve(solver=TsdesignIPM())
    assert prob.status == "infeasible"


def test_ipm_iteration_limit_hands_cvxpy_its_last_iterate():
    """cvxpy treats "user_limit" as a status with a point (SOLUTION_PRESENT): the
    adapter must return the iterate, not a failure record (which crashed cvxpy's
    inversion), and synthesize reports the iteration limit."""
    rng = np.random.default_rng(0)
    G = rng.standard_normal((4, 4))
    P = cp.Variable((4, 4), symmetric=True)
    prob = cp.Problem(cp.Minimize(cp.trace(G @ G.T @ P)), [P >> np.eye(4), P << 1e3 * np.eye(4)])
    with pytest.warns(UserWarning, match="inaccurate"):
        prob.solve(solver=TsdesignIPM(), max_iter=1)
    assert prob.status == "user_limit" and P.value is not None
    d = synthesize(random_ts_aug(4), condition="quadratic", solver="TSDESIGN-IPM",
                   solver_options={"max_iter": 1}, throw=False)
    assert d.status is DesignStatus.ITERATION_LIMIT


@pytest.mark.parametrize("condition", ["T1-Q", "quadratic"])
def test_synthesize_with_ipm_agrees_with_clarabel(condition):
    aug = random_ts_aug(4)
    a = synthesize(aug, condition=condition, mu=0.3)
    b = synthesize(aug, condition=condition, mu=0.3, solver="TSDESIGN-IPM")
    assert a.status is DesignStatus.VERIFIED and b.status is DesignStatus.VERIFIED
    assert b.solver == "TSDESIGN_IPM"
    assert b.gamma == pytest.approx(a.gamma, rel=1e-4)


def _full_max_step(Li, dZ):
    """The step-length definition, every block's eigenvalues computed."""
    amax = np.inf
    for Lg, dg in zip(Li, dZ, strict=True):
        T = Lg @ dg @ Lg.transpose(0, 2, 1)
        lam = np.linalg.eigvalsh(0.5 * (T + T.transpose(0, 2, 1)))[:, 0].min()
        if lam < 0:
            amax = min(amax, -1.0 / lam)
    return amax


@pytest.mark.parametrize("seed", range(6))
def test_step_length_search_equals_the_full_eigenvalue_computation(seed):
    """sdp._max_step skips blocks whose eigenvalue bound cannot decide; the
    answer, clipped where its callers clip it, is bitwise the full
    computation's, and its bound is a true lower bound."""
    from tsdesign.lmi.sdp import _lower_bounds, _max_step

    rng = np.random.default_rng(seed)
    groups = []
    for nb, s in ((1, 1), (3, 5), (200, 12)):
        G = rng.standard_normal((nb, s, s))
        Z = G @ G.transpose(0, 2, 1) + 0.1 * np.eye(s)
        Li = np.linalg.inv(np.linalg.cholesky(Z))
        # most blocks far from limiting the step, a few close (as near an optimum)
        D = rng.standard_normal((nb, s, s)) * rng.choice([0.01, 0.1, 3.0], size=(nb, 1, 1), p=[0.7, 0.25, 0.05])
        groups.append((Li, 0.5 * (D + D.transpose(0, 2, 1)) * 10.0 ** rng.uniform(-2, 2)))
    Li, dZ = [g[0] for g in groups], [g[1] for g in groups]
    full = _full_max_step(Li, dZ)
    assert _max_step(Li, dZ) == full
    for frac in (1.0, 0.9, 0.99):
        assert min(1.0, frac * _max_step(Li, dZ, cap=1.0 / frac)) == min(1.0, frac * full)
    for Lg, dg in zip(Li, dZ, strict=True):
        T = Lg @ dg @ Lg.transpose(0, 2, 1)
        T = 0.5 * (T + T.transpose(0, 2, 1))
        assert np.all(_lower_bounds(T) <= np.linalg.eigvalsh(T)[:, 0])
    # a positive definite direction never limits the step
    assert _max_step([Li[2]], [np.broadcast_to(np.eye(12), (200, 12, 12)).copy()]) == np.inf


def test_step_length_search_on_a_mutated_bound_is_caught():
    """Mutation: a lower bound that is not one (here the diagonal's least entry)
    prunes the block that limits the step, and the answer moves."""
    import tsdesign.lmi.sdp as sdp

    rng = np.random.default_rng(7)
    s, nb = 6, 50
    Li = np.broadcast_to(np.eye(s), (nb, s, s)).copy()
    D = rng.standard_normal((nb, s, s))
    D = 0.5 * (D + D.transpose(0, 2, 1))
    D[:, np.arange(s), np.arange(s)] = 1.0  # positive diagonals, indefinite blocks
    full = _full_max_step([Li], [D])
    assert np.isfinite(full)
    orig = sdp._lower_bounds
    try:
        sdp._lower_bounds = lambda T: np.min(np.diagonal(T, axis1=1, axis2=2), axis=1)
        assert sdp._max_step([Li], [D]) != full
    finally:
        sdp._lower_bounds = orig
    assert sdp._max_step([Li], [D]) == full


def test_the_solver_path_is_the_full_step_length_computations(monkeypatch):
    """End to end: a 9-rule T1-Q design (45 Θ_ij blocks) solved with the pruned
    step-length search and with every block's eigenvalues gives the same
    iterations, the same γ and the same gains, bit for bit."""
    import tsdesign.lmi.sdp as sdp
    from tsdesign.lmi import ReferenceModel, model_reference
    from tsdesign.polytope import GridWeights, TSModel

    rng = np.random.default_rng(11)
    n, m = 3, 1
    A0, B0 = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    A0 -= (np.max(np.linalg.eigvals(A0).real) + 0.5) * np.eye(n)
    A = np.stack([A0 + 0.1 * rng.standard_normal((n, n)) for _ in range(9)])
    B = np.stack([B0 + 0.1 * rng.standard_normal((n, m)) for _ in range(9)])
    w = [GridWeights(p, np.linspace(-1.0, 1.0, 3), np.eye(3)) for p in ("x1", "x2")]
    ts = TSModel(A, B, w, ("x1", "x2", "x3"), ("u",), premise_states=("x1", "x2"))
    aug = model_reference(ts, ReferenceModel([[-0.5]], [[0.5]], [[1.0]]), outputs=["x1"])
    pruned = synthesize(aug, condition="T1-Q", mu=0.3, solver="TSDESIGN-IPM")
    monkeypatch.setattr(sdp, "_max_step", lambda Li, dZ, cap=np.inf: _full_max_step(Li, dZ))
    full = synthesize(aug, condition="T1-Q", mu=0.3, solver="TSDESIGN-IPM")
    assert pruned.status is DesignStatus.VERIFIED and full.status is DesignStatus.VERIFIED
    assert pruned.n_lmis == 46 and pruned.iterations == full.iterations
    assert pruned.gamma == full.gamma
    for Kp, Kf in zip(pruned.K, full.K, strict=True):
        np.testing.assert_array_equal(Kp, Kf)


def test_a_round_off_plateau_of_the_feasible_objective_stops_the_solve(monkeypatch):
    """The solver's own steps to a near-optimal feasible iterate, then steps that
    leave X, S alone and raise c'x by 1e-13 each (c'x moving at round-off, never
    a new minimum, as on the 54-vertex F-16 problem): with the tolerances out of
    reach, the solve stops 3 stall_iterations after the last real decrease of
    the feasible c'x, returning the lowest feasible iterate, instead of running
    to the iteration limit."""
    import tsdesign.lmi.sdp as sdp_mod

    prob, _ = _random_problem(7)
    data, _, _ = prob.get_problem_data(TsdesignIPM())
    d = data["dims"]
    sdp = BlockSDP.from_conic(data["c"], data["A"], data["b"], d.zero, d.nonneg, list(d.psd))
    real_steps = solve_block_sdp(sdp).iterations  # the default tolerances' solve
    real, calls = sdp_mod._newton_step, []
    drift = 1e-13 * sdp.c / float(sdp.c @ sdp.c)

    def step(prob_, X, S, x, nu, *args, **kwargs):
        calls.append(1)
        if len(calls) <= real_steps:
            return real(prob_, X, S, x, nu, *args, **kwargs)
        return X, x + drift, nu, S, 1.0, 1.0, 0.0

    monkeypatch.setattr(sdp_mod, "_newton_step", step)
    res = solve_block_sdp(sdp, tol_gap=1e-15, loose_dual=0.0, max_iter=200)
    assert res.status == "AlmostSolved"
    assert res.iterations <= real_steps + 1 + 3 * 6 < 200
    feasible = [h["pobj"] for h in res.history if h["pinf"] <= 1e-8 and h["relgap"] <= 1e-4]
    assert feasible and res.primal_objective == min(feasible)
