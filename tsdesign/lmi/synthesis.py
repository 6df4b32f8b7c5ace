"""``synthesize``: model-reference H∞ controllers for a TS polytope.

Orchestration only: the condition (:mod:`tsdesign.lmi.conditions`) states
the variables and LMIs, :mod:`.problem` compiles and solves them in balanced
coordinates, :mod:`.mu_search` chooses Theorem 1's μ, :mod:`.verification`
re-checks every solution with numpy, and :mod:`.design_record` holds the
result.

Strict LMIs are imposed as ⪯ −εI (ε = ``strictness``, default 1e-6, ten
times Clarabel's feasibility tolerance 1e-7 used here); a design is
VERIFIED when every LMI holds with at least a tenth of its imposed margin
(:mod:`.verification`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InfeasibleDesign, InvalidInput, SolverFailed
from ..progress import progress_bar
from ..status import design_status
from .certificate import Certificate
from .conditions import CERTIFIES, CONDITIONS, Condition, make_condition, sampled_condition
from .coverage import CoveredCondition, check_coverage, scaled_by
from .design_record import Design, DesignStatus
from .direct import DirectProblem, direct_supported
from .frequency_weights import CommandWeight, StructuredWeights, weighted_system
from .gain_bounds import GainBound
from .h2 import H2Bound
from .input_bounds import InputBounds
from .mu_search import (
    ANCHOR_GRID,
    ANCHOR_LIMITS,
    LEVEL_GRID,
    LEVEL_LIMITS,
    MU_GRID,
    n_search_steps,
    search_log,
    search_mu,
)
from .problem import DIAG_BOX, Problem, balanced, check_solver, default_solver_options
from .reference import AugmentedTS
from .regions import PoleRegion
from .sampled import discretize
from .verification import verify

__all__ = ["CONDITIONS", "CERTIFIES", "Design", "DesignStatus", "synthesize", "MU_GRID"]


def synthesize(
    aug: AugmentedTS,
    *,
    condition: str | Condition,
    mu: float | Sequence[float] | None = None,
    phi: float | Sequence[float] | None = None,
    solver: str = "CLARABEL",
    margin: float | None = None,
    throw: bool = True,
    relaxation: str = "tanaka-wang",
    strictness: float = 1e-6,
    solver_options: dict[str, Any] | None = None,
    scaling: bool = True,
    progress: bool | None = None,
    pole_region: PoleRegion | None = None,
    input_bounds: InputBounds | None = None,
    assembly: str = "auto",
    gain_bound: float | GainBound | None = None,
    h2_bound: float | None = None,
    sample_time_s: float | None = None,
    coverage: Sequence[AugmentedTS] | None = None,
    coverage_labels: Sequence[str] | None = None,
    command_weights: Sequence[CommandWeight] | None = None,
) -> Design:
    """Synthesise and verify a model-reference H∞ controller.

    Parameters
    ----------
    aug : AugmentedTS
        From :func:`~tsdesign.lmi.model_reference`.
    condition : str or Condition
        One of :data:`CONDITIONS` (built with ``phi`` and ``relaxation``), or
        a :class:`~tsdesign.lmi.conditions.Condition` object.
    mu : float, sequence, or None
        Theorem 1's scalar (μ > 0): one value, a list to try, or None for the
        automatic search of :mod:`tsdesign.lmi.mu_search`.  Every point is
        verified; the best verified one is returned and all are listed in
        ``Design.mu_search``.  Ignored by conditions without μ.
    phi : float or sequence of r floats
        Bounds |β̇_k| ≤ φ_k (required by ``"T1-phi"`` and ``"nonPDC-phi"``).
    solver : str
        ``"CLARABEL"`` (default; tolerances 1e-7), ``"TSDESIGN-IPM"``
        (:mod:`tsdesign.lmi.sdp`; relative gap 1e-5, i.e. γ within ~5e-6 of
        the optimum at that μ, primal residual 1e-8 — the many-rule problems),
        ``"SCS"`` or ``"MOSEK"`` when installed; never trusted without the
        verification.
    margin : float, optional
        Back-off fraction η: re-solve with γ² fixed at (1 + η)γ*² maximising
        the common margin t (Θ ⪯ −tI, P ⪰ tI, t ≤ 1), for better-conditioned
        gains.  ``gamma`` then reports the backed-off value.
    throw : bool
        Raise :class:`InfeasibleDesign` / :class:`SolverFailed` (with the
        diagnostics) instead of returning an unverified design.
    relaxation : {"tanaka-wang", "tuan"}
        Relaxation of the double sum over (i, j).
    strictness : float
        ε of ⪯ −εI (saved in the Design).
    solver_options : dict, optional
        Added to (and overriding) :func:`~tsdesign.lmi.problem.default_solver_options`.
    scaling : bool
        Solve in balanced state coordinates (a diagonal similarity of ξ; the
        certificate and γ are the same, the conditioning is much better for
        plants with mixed units such as V in m/s and h in m).  The LMIs are
        verified in the coordinates they were solved in; the gains are
        returned for the original ξ.
    pole_region : PoleRegion, optional
        Closed-loop poles of the feedback-movable modes in this region for
        every frozen weight vector (:mod:`tsdesign.lmi.regions`); recorded in
        ``Design.constraints``.
    input_bounds : InputBounds, optional
        |u_k − u_k,trim| ≤ ū_k on an invariant ellipsoid containing the
        declared box of initial deviations (:mod:`tsdesign.lmi.input_bounds`);
        recorded in ``Design.constraints``.
    gain_bound : float or GainBound, optional
        Every vertex gain with ‖K_j‖₂ ≤ κ (a float), or the scaled bound of a
        :class:`~tsdesign.lmi.gain_bounds.GainBound` (a sufficient LMI per vertex);
        recorded in ``Design.constraints``.
    h2_bound : float, optional
        ‖T_wz‖₂ ≤ ν from the disturbance inputs w of ``aug`` to z, for every frozen weight
        vector (mixed H2/H∞, :mod:`tsdesign.lmi.h2`; the conditions of one Lyapunov matrix:
        quadratic, lti); γ is then minimised under it.  Recorded in ``Design.constraints``.
    sample_time_s : float, optional
        A discrete-time law for a flight computer sampling every T seconds (ZOH): the
        conditions ``quadratic`` and ``lti`` written on the sampled TS model (each vertex's
        exact discretisation, :mod:`tsdesign.lmi.sampled`; the discrete bounded-real lemma), so
        γ bounds the sampled loop's ℓ2 gain.  The gains act on ξ at the samples; fly the law
        with ``[controller] sample_time_s`` equal to T.  Recorded in ``Design.constraints``.
    coverage : sequence of AugmentedTS, optional
        Further vertex sets of the same TS rules and weighting functions (the aircraft at the
        corners of its mass, c.g. and density dispersions): the condition's LMIs are imposed on
        each with the same variables, so the law and its certificate cover every plant in the
        convex hull of the nominal and covered sets (:mod:`tsdesign.lmi.coverage`, eq. C-1 of
        docs/coverage.md).  Recorded in ``Design.constraints``.
    coverage_labels : sequence of str, optional
        The covered sets' names in the LMIs (``X[1]@label``) and the record (default cover1, ...).
    command_weights : sequence of CommandWeight, optional
        High-pass weights k·s/(s + ω) on commands, with states of their own, in z (eq. W-1 of
        :mod:`tsdesign.lmi.frequency_weights`): γ then bounds the gain to [z; z_w]; the law does
        not read the filters' states (structured X and F_j, eq. W-3).  Conditions ``quadratic``
        and ``lti``, continuous, with a pole region but no bounds or coverage.  Recorded in
        ``Design.constraints``.

    Returns
    -------
    Design
    """
    if not isinstance(aug, AugmentedTS):
        raise InvalidInput(f"synthesize: aug must be the augmented system model_reference(ts_model, reference, "
                           f"outputs=...) returns (an AugmentedTS), got {type(aug).__name__}")
    bad = [k for k in ("A", "Bu", "Bw0", "Cz", "Dzu") if not np.all(np.isfinite(getattr(aug, k)))]
    if bad:
        raise InvalidInput(f"synthesize: the augmented system's {', '.join(bad)} have non-finite entries (NaN or "
                           "inf); check the TS model's vertices and the reference model")
    covers, cover_labels = check_coverage(aug, coverage, coverage_labels) if coverage is not None else ([], [])
    cond = make_condition(condition, phi=phi, relaxation=relaxation)
    n_plain = aug.n_a  # the law's ξ (command weights append their filters' states after it)
    if command_weights is not None:
        others = {"coverage": coverage, "sample_time_s": sample_time_s, "input_bounds": input_bounds,
                  "gain_bound": gain_bound, "h2_bound": h2_bound}
        given = [k for k, v in others.items() if v is not None]
        if given:
            raise InvalidInput(f"command_weights cannot be combined with {', '.join(given)} (not written for the "
                               "structured variables of docs/frequency_weights.md)")
        aug = weighted_system(aug, command_weights)
    if sample_time_s is not None:
        cond = sampled_condition(cond)
    cond = cond.with_region(pole_region)
    if not strictness > 0:
        raise InvalidInput(f"strictness (epsilon of the strict LMIs) must be > 0, got {strictness}")
    if margin is not None and not margin > 0:
        raise InvalidInput(f"margin (the back-off fraction) must be > 0, got {margin}")
    r = aug.r
    for a in [aug, *covers]:
        if sample_time_s is not None:
            cond.check(discretize(a, sample_time_s))  # the sample time's own check, before any work
        else:
            cond.check(a)
    if h2_bound is not None:
        cond = cond.with_h2_bound(H2Bound.for_design(h2_bound, aug))
    resolved = input_bounds.resolve(aug) if input_bounds is not None else None
    phi_arr = cond.phi_vector(r)
    if cond.uses_mu:
        if mu is None:
            mus, search = list(MU_GRID), True
        else:
            mus = [float(v) for v in np.atleast_1d(np.asarray(mu, dtype=float))]
            search = False
            if any(not v > 0 for v in mus):
                raise InvalidInput(f"mu must be > 0 (mu <= 0 makes mu He(R) < 0 infeasible), got {mus}")
    else:
        mus, search = [None], False
    solver = check_solver(solver)
    opts = default_solver_options(solver)
    opts.update(solver_options or {})

    tvec = np.ones(aug.n_a)
    if scaling:
        aug, tvec = balanced(aug)
        covers = [scaled_by(c, tvec) for c in covers]  # the nominal's coordinates: one X, one law
    if sample_time_s is not None:  # the balanced coordinates commute with the discretisation (sampled.py)
        aug = discretize(aug, sample_time_s)
        covers = [discretize(c, sample_time_s) for c in covers]
    if resolved is not None:
        cond = cond.with_input_bounds(resolved.scaled(tvec))
    gb = None
    if gain_bound is not None:
        gb = gain_bound if isinstance(gain_bound, GainBound) else GainBound(gain_bound)
        cond = cond.with_gain_bound(gb.resolve(aug, tvec))
    if covers:
        cond = CoveredCondition(cond, covers, cover_labels)
    if aug.n_a > n_plain:  # the law does not read the weights' filter states (eq. W-3)
        cond = StructuredWeights(cond, aug.n_a - n_plain)
    t0 = time.perf_counter()
    prob = _problem(aug, cond, strictness, solver, opts, assembly)
    timing = {"compile": time.perf_counter() - t0, "solve": 0.0}
    trials: list[dict[str, Any]] = []
    outcomes: dict[Any, tuple] = {}

    def account(res: dict[str, Any]) -> None:
        timing["compile"] += res["compile_s"]
        timing["solve"] += res["solve_s"]

    def attempt(m: float | None) -> float:
        res = prob.solve(m)
        account(res)
        vals = res["values"]
        has = vals.get("delta") is not None and all(v is not None for v in vals["N"])
        margins, diag, ok = ({}, res["error"], False)
        if has:
            margins, diag, ok = verify(cond, aug, vals, m if m is not None else 0.0, strictness)
        st = design_status(res["status"], ok, has)
        gamma = math.sqrt(vals["delta"]) if has else math.inf
        trials.append({"mu": m, "gamma": gamma if st is DesignStatus.VERIFIED else None, "status": st.value,
                       "solver_status": res["status"], "solve_s": res["solve_s"], "iterations": res["iters"]})
        if "level" in prob.V:
            trials[-1]["level"] = float(prob.V["level"].value)
        outcomes[m] = (st, gamma, vals, margins, diag, res)
        if bar is not None:
            bar.update(1)
            if m is not None:
                best_g = min((t["gamma"] for t in trials if t["gamma"] is not None), default=math.inf)
                bar.set_postfix_str(f"mu {m:.3g}, best gamma {best_g:.4g}")
        return gamma if st is DesignStatus.VERIFIED else math.inf

    search_level = resolved is not None and input_bounds.level is None
    at_levels: dict[float, tuple] = {}  # the level search's outcomes (μ-free conditions reuse the chosen one's)
    n_steps = n_search_steps(len(mus), search) + (n_search_steps(len(LEVEL_GRID), True) if search_level else 0)
    bar = progress_bar(n_steps, progress, unit="solve", desc=f"{cond.name} mu")
    level = None
    if search_level:  # the level of the input-bound set first, at one μ (input_bounds.py)
        mu0 = mus[len(mus) // 2]

        def at_level(lv: float) -> float:
            prob.set_level(lv)
            g_lv = attempt(mu0)
            at_levels[lv] = outcomes[mu0]
            return g_lv

        found = search_log(at_level, LEVEL_GRID, limits=LEVEL_LIMITS)
        ok_levels = [lv for lv, g in found.items() if math.isfinite(g)]
        level = min(ok_levels, key=lambda lv: found[lv]) if ok_levels else LEVEL_GRID[0]
        prob.set_level(level)
    elif resolved is not None:
        level = resolved.level
    if gb is not None and gb.anchor is None:  # the gain bound's anchor τ at one μ (gain_bounds.py)
        mu0 = mus[len(mus) // 2]
        base_cond = cond

        def at_anchor(tau: float) -> float:
            nonlocal prob, cond
            cond = base_cond.with_gain_bound(gb.resolve(aug, tvec, anchor=tau))
            prob = _problem(aug, cond, strictness, solver, opts, assembly)
            if level is not None:
                prob.set_level(level)
            g_tau = attempt(mu0)
            trials[-1]["anchor"] = tau
            return g_tau

        found = search_log(at_anchor, ANCHOR_GRID, limits=ANCHOR_LIMITS)
        ok_anchors = [a for a, g in found.items() if math.isfinite(g)]
        at_anchor(min(ok_anchors, key=lambda a: found[a]) if ok_anchors else 1.0)
    if cond.uses_mu:
        done = search_mu(attempt, mus, search=search)
    elif gb is None and level in at_levels:  # solved at this level by the search: the same problem, not again
        outcomes[None] = at_levels[level]
        done = {None: at_levels[level][1] if at_levels[level][0] is DesignStatus.VERIFIED else math.inf}
    else:
        done = {None: attempt(None)}
    if bar is not None:
        bar.close()
    verified = [m for m, g in done.items() if math.isfinite(g)]
    common = dict(condition=cond.name, certifies=cond.certifies, phi=phi_arr, solver=solver,
                  citations=cond.citations(), n_lmis=prob.n_lmis, lmi_size=prob.lmi_size,
                  relaxation=cond.relaxation_used, mu_search=trials, partition_sizes=(aug.n, aug.n_m, aug.n_y),
                  strictness=strictness, solver_options=dict(opts),
                  constraints=_constraints(cond, input_bounds, level, sample_time_s, cover_labels, aug))
    if not verified:
        last_check = outcomes[trials[-1]["mu"]][4]
        design = _failure(aug, cond, strictness, solver, opts, trials, mus, timing, common, last_check, level,
                          assembly, base=prob, certificate={m: o[5].get("certificate") for m, o in outcomes.items()})
        if throw:
            if design.status in (DesignStatus.SOLVER_FAILED, DesignStatus.ITERATION_LIMIT):
                raise SolverFailed(design.diagnostics)
            raise InfeasibleDesign(design.diagnostics)
        return design

    chosen_mu = min(verified, key=lambda m: done[m])
    st, gamma, vals, margins, diag, res = outcomes[chosen_mu]
    backoff = None
    if margin is not None:
        t1 = time.perf_counter()
        mprob = _problem(aug, cond, strictness, solver, opts, assembly, margin_delta=(1.0 + margin) * gamma**2,
                         base=prob)
        if level is not None:
            mprob.set_level(level)
        timing["compile"] += time.perf_counter() - t1
        mres = mprob.solve(chosen_mu)
        account(mres)
        mv = mres["values"]
        if mv.get("delta") is not None and all(v is not None for v in mv["N"]):
            m2, d2, ok2 = verify(cond, aug, mv, chosen_mu if chosen_mu is not None else 0.0, strictness)
            if ok2:
                vals, margins, diag, res = mv, m2, d2, mres
                gamma = math.sqrt(mv["delta"])
                backoff = float(margin)
    g = cond.gains(aug, vals)
    # back to the original coordinates: u = K_s xi_s = K_s T^-1 xi
    K = [Kj / tvec[None, :] for Kj in g.K]
    if aug.n_a > n_plain:  # the command weights' filter states: columns zero by construction (eq. W-3)
        for Kj in K:
            if np.max(np.abs(Kj[:, n_plain:]), initial=0.0) > 1e-9 * max(np.max(np.abs(Kj)), 1.0):
                raise SolverFailed("command_weights: the gains read the weight filters' states (the structured "
                                   "solution was not recovered)")
        K = [Kj[:, :n_plain].copy() for Kj in K]
    X = [tvec[:, None] * Xk for Xk in g.X] if g.X is not None else None  # F (T X)^-1 = F X^-1 T^-1
    return Design(status=st, gamma=gamma, K=K, N=list(vals["N"]), mu=chosen_mu, margins=margins,
                  min_margin=min(margins.values()) if margins else -math.inf, cond_R=g.cond,
                  solver_status=str(res["status"]), iterations=res["iters"], compile_time_s=timing["compile"],
                  solve_time_s=timing["solve"], F=g.F, X=X, backoff=backoff, diagnostics=diag,
                  state_scaling=tvec.tolist() if scaling else None, **common)


ASSEMBLIES = ("auto", "direct", "cvxpy")


def _problem(aug: AugmentedTS, cond: Condition, strictness: float, solver: str, opts: dict[str, Any],
             assembly: str, base: Problem | DirectProblem | None = None, **mode: Any) -> Problem | DirectProblem:
    """The design (or back-off, diagnosis: ``mode``) problem, assembled directly
    where that applies (``assembly``); a back-off or diagnosis problem of a directly
    assembled design problem ``base`` reuses its blocks (:meth:`DirectProblem.with_margin`)."""
    if isinstance(base, DirectProblem) and mode and not base._margin_mode:
        return base.with_margin(**mode)
    if assembly not in ASSEMBLIES:
        raise InvalidInput(f"assembly must be one of {ASSEMBLIES}, got {assembly!r}")
    if assembly == "direct" and not direct_supported(cond, solver):
        raise InvalidInput(f"assembly 'direct' needs solver TSDESIGN-IPM and a built-in condition "
                           f"(T1-Q, T1-phi, quadratic, nonPDC-phi, lti); got {cond.name!r} with {solver!r}")
    if assembly != "cvxpy" and direct_supported(cond, solver):
        return DirectProblem(aug, cond, strictness, solver, opts, **mode)
    return Problem(aug, cond, strictness, solver, opts, **mode)


def _constraints(cond: Condition, bounds: InputBounds | None, level: float | None,
                 sample_time_s: float | None = None, cover_labels: Sequence[str] = (),
                 aug: AugmentedTS | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    weights = (aug.info or {}).get("command_weights") if aug is not None else None
    if weights:
        out["command_weights"] = {"weights": weights["weights"],
                                  "certifies": "gamma bounds the gain from [r; w] to [z; W(s) u] with the weights' "
                                               "filters as states of the certificate, not of the law"}
    if cover_labels:
        out["coverage"] = {"covered": list(cover_labels), "vertex_sets": 1 + len(cover_labels),
                           "certifies": "the bound and the certificate for every plant in the convex hull of the "
                                        "nominal and covered vertex sets (same weighting functions, constant "
                                        "parameters; docs/coverage.md)"}
    if getattr(cond, "sampled", False):
        out["sampled"] = {"sample_time_s": float(sample_time_s),
                          "certifies": "the l2 gain of the sampled TS model (exact ZOH discretisation of every "
                                       "vertex); between the vertices the sampled interpolated model differs by "
                                       "O(T^2) (checked on a premise grid by frozen_hinf)"}
    if cond.h2 is not None:
        out["h2_bound"] = cond.h2.as_dict()
    if cond.gain_bound is not None:
        out["gain_bound"] = cond.gain_bound.as_dict()
    if cond.region is not None:
        out["pole_region"] = cond.region.as_dict()
    if bounds is not None:
        out["input_bounds"] = bounds.as_dict(level)
    return out


def _failure(aug, cond, strictness, solver, opts, trials, mus, timing, common, last_check: str,
             level: float | None, assembly: str = "auto", base: Problem | DirectProblem | None = None,
             certificate: dict[Any, Certificate | None] | None = None) -> Design:
    """The Design of a search without a verified point, with its diagnosis at the
    last μ of the list: the solver's infeasibility certificate there where it
    passed its checks and bounds the phase-1 margin below 0
    (:mod:`tsdesign.lmi.certificate`), else the bounded phase-1 problem solved."""
    last = trials[-1]
    st = DesignStatus(last["status"])
    msg = (f"{cond.name}: no verified design; attempts: "
           + ", ".join(f"mu={t['mu']}: {t['status']} ({t['solver_status']})" for t in trials))
    if last_check:
        msg += f"; last verification: {last_check}"
    diag_mu = mus[-1]
    cert = certificate.get(diag_mu) if certificate else None
    if cert is not None and cert.margin_bound < 0:  # the solver's certificate, checked, decides: no second solve
        msg += "; " + cert.describe()
        return Design(status=DesignStatus.INFEASIBLE, gamma=math.inf, K=[], N=[], mu=diag_mu, margins={},
                      min_margin=-math.inf, cond_R=None, solver_status=str(last["solver_status"]),
                      iterations=last["iterations"], compile_time_s=timing["compile"],
                      solve_time_s=timing["solve"], diagnostics=msg, **common)
    t1 = time.perf_counter()
    dprob = _problem(aug, cond, strictness, solver, opts, assembly, base=base, diagnose=True)
    if level is not None:
        dprob.set_level(level)
    dres = dprob.solve(diag_mu)
    timing["compile"] += time.perf_counter() - t1 - dres["solve_s"]
    timing["solve"] += dres["solve_s"]
    tval = None if dprob.t.value is None else float(dprob.t.value)
    if tval is not None and dres["status"] in ("optimal", "optimal_inaccurate"):
        margins_d, _, _ = verify(cond, aug, dres["values"], diag_mu if diag_mu is not None else 0.0, strictness)
        worst = sorted(margins_d.items(), key=lambda kv: kv[1])[:5]
        msg += (f"; diagnosis (max common margin t with |variables| <= {DIAG_BOX:g}, mu={diag_mu}): "
                f"t* = {tval:.3g}; tightest LMIs " + ", ".join(f"{k} margin {v:.3g}" for k, v in worst))
        if tval < 0:
            st = DesignStatus.INFEASIBLE
            msg += " -> no strictly feasible point: infeasible"
    else:
        msg += f"; diagnosis problem: {dres['status']}"
    return Design(status=st, gamma=math.inf, K=[], N=[], mu=diag_mu, margins={}, min_margin=-math.inf,
                  cond_R=None, solver_status=str(last["solver_status"]), iterations=last["iterations"],
                  compile_time_s=timing["compile"], solve_time_s=timing["solve"], diagnostics=msg, **common)
