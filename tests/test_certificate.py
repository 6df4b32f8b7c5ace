"""The solver's infeasibility certificate as the diagnosis of a failed design
(tsdesign.lmi.certificate), against the independent computation it replaces:
the bounded phase-1 problem solved, whose t* it bounds from above; and its
checks, which must reject a certificate of the wrong data."""

from __future__ import annotations

import re

import numpy as np
import pytest
from test_lmi import random_ts_aug

from tsdesign.lmi import DesignStatus, PoleRegion, synthesize
from tsdesign.lmi.certificate import EARLY_RADIUS, EarlyInfeasibility, infeasibility_certificate
from tsdesign.lmi.conditions import make_condition
from tsdesign.lmi.direct import DirectProblem
from tsdesign.lmi.problem import DIAG_BOX, balanced, default_solver_options
from tsdesign.lmi.sdp import solve_block_sdp

# infeasible designs: two rules 5 standard deviations apart; every pole within 0.05 rad/s or none
CASES = [(0, "quadratic", PoleRegion(max_radius=0.05)), (1, "quadratic", None),
         (2, "T1-Q", PoleRegion(max_radius=0.05)), (1, "T1-Q", PoleRegion(max_radius=0.05))]


def _design_problem(seed, condition, region):
    aug, _ = balanced(random_ts_aug(seed, spread=5.0))
    cond = make_condition(condition).with_region(region)
    return DirectProblem(aug, cond, 1e-6, "TSDESIGN_IPM", default_solver_options("TSDESIGN_IPM"))


@pytest.mark.parametrize("seed,condition,region", CASES)
def test_certificate_bounds_the_phase1_margin_from_above(seed, condition, region):
    """(C2): t* of the bounded phase-1 problem, solved, is at most the certificate's
    bound, and the bound is negative and close (these are well-posed cases)."""
    dp = _design_problem(seed, condition, region)
    res = dp.solve(0.1)
    assert res["status"] == "infeasible"
    cert = res["certificate"]
    assert cert is not None and cert.box == DIAG_BOX
    diag = dp.with_margin(diagnose=True)
    assert diag.solve(0.1)["status"] in ("optimal", "optimal_inaccurate")
    t_star = float(diag.t.value)
    assert t_star <= cert.margin_bound + 1e-6 * abs(t_star)  # the phase-1 solve meets its gap tolerance
    assert cert.margin_bound < 0
    # the solver stops at the first iterate that proves it (EARLY_RADIUS), where the bound is
    # 4-10 % above t* on these cases (1-2 % at the later iterate of the old stopping rule)
    assert cert.margin_bound == pytest.approx(t_star, rel=0.12)
    assert cert.radius >= EARLY_RADIUS
    assert sum(w for _n, w in cert.shares) == pytest.approx(1.0)
    assert cert.probe_error < 1e-12


@pytest.mark.parametrize("seed,condition,region", CASES[::3])
def test_early_stop_decides_what_the_stopping_rule_decided_in_fewer_iterations(seed, condition, region):
    """The solver stops at the first iterate that certifies the infeasibility
    (EarlyInfeasibility); without that test it runs on to the old rule (‖r‖/d < 1e-8).
    Same verdict, fewer iterations; the early certificate's (C2) bound, recomputed
    here from its blocks and per-LMI margins, is negative; and the test never fires
    on a feasible design (a well-posed plant, seed 1, no pole region)."""
    dp = _design_problem(seed, condition, region)
    dp.mu.value = 0.1
    prob = dp.block_sdp()
    test = EarlyInfeasibility(dp, prob)
    early = solve_block_sdp(prob, **dp.solver_opts, infeasible_test=test)
    full = solve_block_sdp(prob, **dp.solver_opts)
    assert early.status == full.status == "PrimalInfeasible"
    assert early.iterations < full.iterations
    r = prob.adjoint(early.X) + (prob.A_eq.T @ early.nu if prob.A_eq is not None else 0.0)
    d = -sum(float(np.sum(g.B * X)) for g, X in zip(prob.groups, early.X, strict=True)) - (
        float(prob.b_eq @ early.nu) if prob.A_eq is not None else 0.0)
    tr = {}  # each LMI's tr X_q: the blocks of one size are in the order of the LMIs
    for k, g in enumerate(prob.groups):
        if g.size > 1:
            of_size = [q for q, blk in enumerate(dp._blocks) if blk[0] == g.size]
            tr.update({q: float(np.trace(early.X[k][b])) for b, q in enumerate(of_size)})
    margins = sum(dp._blocks[q][1] * t for q, t in tr.items())
    strict = sum(t for q, t in tr.items() if dp.names[q][1] in ("<", ">"))
    assert (-d + margins + DIAG_BOX * np.abs(r).sum()) / strict < 0
    assert d / np.linalg.norm(r) >= EARLY_RADIUS
    feasible = DirectProblem(balanced(random_ts_aug(1))[0], make_condition(condition), 1e-6, "TSDESIGN_IPM",
                             default_solver_options("TSDESIGN_IPM"))
    calls: list[bool] = []
    feasible.mu.value = 0.1
    fprob = feasible.block_sdp()
    ftest = EarlyInfeasibility(feasible, fprob)
    res = solve_block_sdp(fprob, **feasible.solver_opts,
                          infeasible_test=lambda X, r, d: calls.append(ftest(X, r, d)) or calls[-1])
    assert res.status in ("Solved", "AlmostSolved") and not any(calls)


def test_certificate_of_other_data_is_rejected():
    """The probe of (C1) rebuilds the LMIs with numpy: a certificate read against
    data that are not the condition's (one LMI's constant term moved) is refused,
    and so is a block that is not positive semidefinite."""
    dp = _design_problem(0, "quadratic", PoleRegion(max_radius=0.05))
    dp.mu.value = 0.1
    prob = dp.block_sdp()
    res = solve_block_sdp(prob, **dp.solver_opts)
    assert res.status == "PrimalInfeasible"
    assert infeasibility_certificate(dp, prob, res, 0.1) is not None
    g = max(prob.groups, key=lambda g: g.size)
    g.B[0] += 1e-3 * np.eye(g.size)
    assert infeasibility_certificate(dp, prob, res, 0.1) is None
    g.B[0] -= 1e-3 * np.eye(g.size)
    assert infeasibility_certificate(dp, prob, res, 0.1) is not None
    k = prob.groups.index(g)
    res.X[k][0] -= 2.0 * np.abs(np.linalg.eigvalsh(res.X[k][0])).max() * np.eye(g.size)
    assert infeasibility_certificate(dp, prob, res, 0.1) is None


@pytest.mark.parametrize("seed,condition,first", [(0, "quadratic", "Xi["), (2, "T1-Q", "Theta[")])
def test_failed_design_is_diagnosed_from_the_certificate_without_a_second_solve(monkeypatch, seed, condition, first):
    """synthesize (T1-Q: the automatic μ search, diagnosed at the grid's last μ): the
    certificate decides INFEASIBLE and names its LMIs; the phase-1 problem is neither
    built nor solved."""
    from tsdesign.lmi import direct
    from tsdesign.lmi.mu_search import MU_GRID

    def refuse(*_a, **_k):
        raise AssertionError("the phase-1 problem was built")

    monkeypatch.setattr(direct.DirectProblem, "with_margin", refuse)
    d = synthesize(random_ts_aug(seed, spread=5.0), condition=condition, solver="TSDESIGN-IPM", throw=False,
                   pole_region=PoleRegion(max_radius=0.05))
    assert d.status is DesignStatus.INFEASIBLE
    assert "infeasibility certificate" in d.diagnostics
    assert float(re.search(r"t\* <= (-?[0-9.e+-]+) with", d.diagnostics).group(1)) < -0.05
    assert f"LMIs carrying the certificate {first}" in d.diagnostics
    if condition == "T1-Q":
        assert d.mu == MU_GRID[-1] and f"certificate at mu={MU_GRID[-1]}" in d.diagnostics


def test_without_a_certificate_the_phase1_problem_decides():
    """A design the solver stops on without a certificate (numerical trouble)
    still gets the phase-1 diagnosis (its t* in the message)."""
    d = synthesize(random_ts_aug(4, spread=5.0), condition="quadratic", solver="TSDESIGN-IPM", throw=False)
    assert d.status is DesignStatus.INFEASIBLE
    assert "t* = -" in d.diagnostics and "certificate" not in d.diagnostics
