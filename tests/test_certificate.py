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
from tsdesign.lmi.certificate import infeasibility_certificate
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
    assert cert.margin_bound == pytest.approx(t_star, rel=0.05)
    assert cert.radius > 1e8  # the solver's stopping rule: ‖r‖ / d < 1e-8
    assert sum(w for _n, w in cert.shares) == pytest.approx(1.0)
    assert cert.probe_error < 1e-12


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
