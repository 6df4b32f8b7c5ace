"""The design report: responses against the reference model, controls,
weights along the trajectory, metrics, the certificate and what it covers,
citations, run times, versions."""

from __future__ import annotations

import math
import platform
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..layout import display_unit
from .design_figures import error_figure, premises_panel, small_multiples_figure, weights_heatmap_figure
from .html import HtmlReport, figure_png
from .scope import SCOPE_HEADER, Scope, scope_rows
from .tables import comparison_rows

__all__ = ["response_figure", "weights_figure", "design_report", "REPORT_SECTIONS"]

REPORT_SECTIONS = ("Summary", "Certificate", "Gains", "Frozen closed-loop poles", "Engineering verdict", "Polytope",
                   "Closed loop", "Metrics", "Comparison", "Run times", "Citations", "Versions")


def response_figure(results: Sequence, title: str = ""):
    """Outputs vs reference model (and r), inputs, for one or more laws."""
    from matplotlib.figure import Figure

    r0 = results[0]
    ny, m = len(r0.output_names), len(r0.input_names)
    fig = Figure(figsize=(9, 2.1 * (ny + m)))
    axes = fig.subplots(ny + m, 1, sharex=True, squeeze=False)[:, 0]
    out_disp = [display_unit(r0.unit_of(n)) for n in r0.output_names]
    in_disp = [display_unit(r0.unit_of(n)) for n in r0.input_names]
    for res in results:
        for k in range(ny):
            axes[k].plot(res.t, res.y[:, k] * out_disp[k][1], label=f"{res.law}: y")
        for j in range(m):
            axes[ny + j].plot(res.t, res.u[:, j] * in_disp[j][1], label=res.law)
    for k in range(ny):
        f = out_disp[k][1]
        axes[k].plot(r0.t, r0.y_m[:, k] * f, "k--", lw=1, label="reference model y_m")
        axes[k].plot(r0.t, r0.r[:, k] * f, ":", color="grey", lw=1, label="r")
        axes[k].set_ylabel(_label(r0.output_names[k], out_disp[k][0]))
    for j in range(m):
        lo, hi = r0.limits
        f = in_disp[j][1]
        axes[ny + j].axhline(lo[j] * f, color="r", lw=0.6)
        axes[ny + j].axhline(hi[j] * f, color="r", lw=0.6)
        axes[ny + j].set_ylabel(_label(r0.input_names[j], in_disp[j][0]))
    axes[0].legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("t [s]")
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    return fig


def _label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


def weights_figure(res):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 4.5))
    ax = fig.subplots(2, 1, sharex=True)
    if res.beta is not None:
        lines = ax[0].plot(res.t, res.beta, lw=0.8)
        for j, line in enumerate(lines):
            line.set_label(f"β{j + 1}")
        ax[0].legend(fontsize=6, ncol=min(8, len(lines)), loc="upper right", title="vertex", title_fontsize=6)
    ax[0].set_ylabel("β_j(p(t))")
    premises_panel(ax[1], res)
    fig.tight_layout()
    return fig


def _flight_summary(runs: dict[str, dict[str, Any]]) -> list[list[object]]:
    """One summary row per manoeuvre: how many laws flew it, and the others with their verdicts."""
    rows = []
    for man, laws in runs.items():
        bad = [f"{law}: {r.status}" for law, r in laws.items() if r.status != "flown"]
        text = f"{len(laws) - len(bad)} of {len(laws)} flown (converged)"
        rows.append([f"manoeuvre '{man}'", text + (f"; not flown: {'; '.join(bad)}" if bad else "")])
    return rows


def _constraint_text(kind: str, params: dict[str, Any]) -> str:
    """What a design constraint is and what it certifies, in one sentence."""
    if kind == "pole_region":
        parts = ", ".join(f"{k} = {v}" for k, v in params.items() if v is not None)
        return (f"Constraint pole region: {parts}; holds for every frozen weight vector, on the modes feedback can "
                "move (the reference model's own poles excluded).")
    if kind == "input_bounds":
        lim = ", ".join(f"{k} {v:.4g}" for k, v in params.get("limits_SI", {}).items())
        box = ", ".join(f"{k} ±{v:.4g}" for k, v in params.get("initial_box_SI", {}).items())
        return (f"Constraint input bounds (SI): |u - u_trim| within {lim} from every initial deviation {box}, "
                f"with the reference held; invariant level {params.get('level')}"
                f"{' (searched)' if params.get('level_searched') else ''}. {params.get('certifies', '')}.")
    if kind == "h2_bound":
        return (f"Constraint H2 bound: the H2 norm from the disturbances {', '.join(params.get('disturbances', []))} "
                f"to z at most {params.get('nu'):.4g}. {params.get('certifies', '')}.")
    return f"Constraint {kind}: " + ", ".join(f"{k} = {v}" for k, v in params.items() if v is not None)


def _metric_rows(metrics: dict[tuple[str, str], dict[str, Any]], unit_of) -> list[list[object]]:
    """Per law (its name on its first row), per manoeuvre and channel: the tracking figures of
    e = y − y_m in the channel's display unit, the final y − r, the settling time or why none."""
    rows = []
    by_law: dict[str, list[tuple[str, dict[str, Any]]]] = {}
    for (man, law), m in metrics.items():
        by_law.setdefault(law, []).append((man, m))
    for law, items in by_law.items():
        first = True
        for man, m in items:
            for ch, v in m["channels"].items():
                shown, f = display_unit(unit_of(ch))
                u = "" if shown in ("", "-") else shown
                settle = v.get("settling_time_s")
                if settle is None:
                    settle_text = "– (not commanded)"
                elif math.isinf(settle):
                    settle_text = "none: " + v.get("settling_note", "outside the band at the end")
                else:
                    settle_text = f"{settle:.4g}"
                rows.append([law if first else "", man, f"{ch} [{u}]" if u else ch, _g(v["IAE"] * f),
                             _g(v["peak_error"] * f), _g(v.get("overshoot_percent")), settle_text,
                             _g(v["steady_state_error"] * f), f"{m['saturated_fraction']:.1%}",
                             m.get("status", "flown" if m["completed"] else "stopped")])
                first = False
    return rows


def _g(v: Any, digits: int = 4) -> str:
    """A figure to ``digits`` significant figures ("–" for none)."""
    if v is None:
        return "–"
    return f"{v:.{digits}g}" if isinstance(v, float | int) else str(v)


def _vertex_gains(design) -> tuple[np.ndarray, np.ndarray]:
    """(K (r, m, n_ξ), N (r, m, n_r)) at each vertex, β = e_i."""
    eye = np.eye(design.r)
    pairs = [design.gains(eye[i]) for i in range(design.r)]
    return np.stack([k for k, _ in pairs]), np.stack([n for _, n in pairs])


def _gains_section(rep: HtmlReport, design, aug, unit_of) -> None:
    """The law's gains: a heat map of K per input over the vertices, and every entry's range with its unit."""
    from .design_figures import augmented_states, gain_rows, gains_figure

    if design is None or aug is None or not design.N:
        return
    rep.heading("Gains")
    xi = augmented_states(aug.ts_model.state_names, aug.output_names, aug.n_m, unit_of)
    inputs = [(n, unit_of(n)) for n in aug.ts_model.input_names]
    refs = [(f"r_{y}", unit_of(y)) for y in aug.output_names]
    K, N = _vertex_gains(design)
    rep.paragraph("The law u − u_trim = K(β) ξ + N(β) r ([C] eq. (6)) on ξ = (x − x_trim, x_m, e_i), "
                  "e_i = ∫(y − y_m) dt; each vertex's gains below (a non-PDC law's K_i = F_i X_i⁻¹ at β = e_i). "
                  "Angles in degrees.", cls="note")
    rep.image(figure_png(gains_figure(K, xi, inputs)), "K at each vertex, per input (cell: the gain in the "
              "column's unit)")
    rep.table(["input", "gain on", "unit", "min over vertices", "median", "max"], gain_rows(K, N, xi, inputs, refs))


def _poles_section(rep: HtmlReport, design, poles, frozen) -> None:
    """The frozen closed loops' poles: a map and what it says."""
    from ..lmi.analysis import pole_summary
    from .design_figures import pole_map_figure

    if design is None or poles is None:
        return
    rep.heading("Frozen closed-loop poles")
    region = (design.constraints or {}).get("pole_region", {})
    rep.image(figure_png(pole_map_figure(poles, design.r, max_radius=region.get("max_radius"),
                                         min_decay=region.get("min_decay"))),
              f"Poles of A(β) + B_u(β)K(β) at {len(poles)} frozen weight vectors (the vertices and 3 points "
              "per premise)")
    ps = pole_summary(poles)
    rep.table(["slowest pole: max Re λ [rad/s]", "least damping ζ", "fastest pole: max |λ| [rad/s]",
               "frozen loops not stable"],
              [[_g(ps["max_real_rad_s"]), _g(ps["min_damping"], 3), _g(ps["max_modulus_rad_s"]),
                f"{frozen.get('unstable', 0) if frozen else 0} of {len(poles)}"]])
    rep.paragraph("Frozen poles describe each constant-β loop; they do not by themselves certify the "
                  "time-varying loop (the certificate above does, on the model).", cls="note")


def design_report(path: str | Path, *, title: str, summary: dict[str, Any], design, polytope_summary: str,
                  weights_png: bytes | None, runs: dict[str, dict[str, Any]], frozen: dict[str, Any] | None,
                  timings: dict[str, float], comparison: dict[str, Any] | None = None,
                  setup: dict[str, tuple[list[str], list[list[object]]]] | None = None, augmented=None,
                  frozen_poles: np.ndarray | None = None, scope: Scope | None = None,
                  results: dict[str, Any] | None = None, engineering: tuple[dict, list] | None = None) -> Path:
    """Write the self-contained HTML report.

    ``runs`` maps manoeuvre name -> {law name -> ClosedLoopResult}; ``augmented`` (the
    AugmentedTS the design was made on) and ``frozen_poles`` ((points, n_a), the first r at
    the vertices) add the gains and pole-map sections; ``scope`` the certificate's covers /
    leaves-out table; ``results`` (the run's results.json) the side-by-side law table of a
    comparison; ``engineering`` (results.json's ``engineering`` and ``noise_to_command``) the
    margins section (:mod:`tsdesign.report.engineering`).
    """
    import cvxpy
    import scipy

    import tsdesign

    rep = HtmlReport(title)
    rep.heading("Summary")
    rep.table(["item", "value"], [[k, v] for k, v in summary.items()] + _flight_summary(runs))
    for caption, (header, rows) in (setup or {}).items():
        rep.paragraph(caption)
        rep.table(header, rows)
    rep.heading("Certificate")
    if design is None:
        rep.paragraph("The flown law is a classical gain schedule or a vertex blend of independent LTI designs: "
                      "it has no common certificate (each point's design is certified alone, at its frozen "
                      "point).", cls="note")
    else:
        rep.paragraph(f"Condition {design.condition}: {design.certifies}.")
        rep.table(["gamma (verified)", "mu", "min LMI margin", "cond(R)", "LMIs", "solver", "solver status",
                   "iterations"],
                  [[design.gamma, design.mu if design.mu is not None else "-", design.min_margin,
                    design.cond_R if design.cond_R is not None else "-", f"{design.n_lmis} x {design.lmi_size}",
                    design.solver, design.solver_status, design.iterations if design.iterations else "-"]])
        if str(design.solver_status).endswith("inaccurate") or design.solver_status == "user_limit":
            rep.paragraph(f"Solver status '{design.solver_status}' is the solver's own word: it stopped at a looser "
                          "tolerance than asked. The design is reported as verified only because every LMI, rebuilt "
                          "with numpy from the returned variables, holds with at least a tenth of its imposed margin "
                          "(the 'min LMI margin' above).", cls="note")
        for kind, params in (design.constraints or {}).items():
            rep.paragraph(_constraint_text(kind, params))
        rep.paragraph("The certificate covers the TS polytope (the model), not the nonlinear aircraft: the "
                      "polytope's approximation error and the offsets of eq. (14) are outside it, and so is "
                      "everything the table below marks as outside the LMIs. Every LMI was rebuilt with numpy "
                      "from the returned variables and its eigenvalues checked.", cls="note")
        if design.mu_search:
            rep.table(["mu", "gamma", "status", "solve s", "iterations"],
                      [[t["mu"], t["gamma"] if t["gamma"] else "-", t["status"], t["solve_s"],
                        t["iterations"] if t["iterations"] else "-"] for t in design.mu_search])
        if frozen is not None:
            rep.paragraph(f"Frozen-weight closed-loop H-infinity norm (python-control) on {frozen['points']} "
                          f"weight vectors: max {frozen['max']:.4g}, median {frozen['median']:.4g}, against "
                          f"gamma = {design.gamma:.4g}.")
            if frozen.get("coverage"):
                cov = (design.constraints or {}).get("coverage") or {}
                res = {c["label"]: c["projection_residual"] for c in cov.get("corners", [])}
                rep.paragraph("The covered corners of [lmi.coverage] (docs/coverage.md): the same check on each "
                              "corner's TS model (its Jacobians fitted on the nominal weighting functions; the fit's "
                              "residual is outside the certificate).")
                fit = {k: r.get("relative_frobenius", "-") for k, r in res.items()}
                rep.table(["corner", "frozen max", "median", "unstable", "fit residual (rel. Frobenius)"],
                          [[name, v["max"], v["median"], v["unstable"], fit.get(name, "-")]
                           for name, v in frozen["coverage"].items()])
    if scope is not None:
        rep.paragraph("What the certificate covers, and what the flights add:")
        rep.table(SCOPE_HEADER, scope_rows(scope))
    first_run = next(iter(next(iter(runs.values())).values()), None) if runs else None
    unit_of = first_run.unit_of if first_run is not None else (lambda name: "")
    _gains_section(rep, design, augmented, unit_of)
    _poles_section(rep, design, frozen_poles, frozen)
    if engineering is not None:
        from .engineering import engineering_section

        engineering_section(rep, engineering[0], engineering[1], unit_of)
    rep.heading("Polytope")
    rep.preformatted(polytope_summary)
    if weights_png is not None:
        rep.image(weights_png, "Weighting functions of the TS model ([C] Figure 1)")
    rep.heading("Closed loop")
    aw = first_run.info.get("anti_windup", "-") if first_run is not None else "-"
    rep.paragraph("Nonlinear plant, actuators with lag, position and rate limits, anti-windup "
                  f"'{aw}'; reference shaped by rate-limited ramps.  A verdict (flown / left the envelope) is "
                  "stated only for a run whose integration passed its convergence check (the run repeated with "
                  "halved steps or a tenth of the tolerance gives the same outputs to 1 % of the tracking "
                  "error); otherwise the run is 'not converged' or 'numerically unstable'.", cls="note")
    integ_rows = []
    for man, laws in runs.items():
        for law_name, res in laws.items():
            ig = res.integration
            integ_rows.append([f"{man} / {law_name}", res.status, ig.get("method", "-"),
                               f"{ig.get('step_min_s', 0):.3g} .. {ig.get('step_max_s', 0):.3g}",
                               "passed" if ig.get("converged") else "FAILED",
                               "; ".join(f"{c.get('difference')}" for c in ig.get("checks", [])) or "-"])
    rep.table(["run", "verdict", "integration", "step s (min .. max)", "convergence check",
               "difference / tracking error"], integ_rows)
    for man, laws in runs.items():
        res_list = list(laws.values())
        first = res_list[0]
        if len(res_list) <= 3:
            rep.image(figure_png(response_figure(res_list, man)), f"{man}: outputs against the reference model, "
                      "inputs (red: position limits)")
            rep.image(figure_png(error_figure(res_list, man)), f"{man}: tracking error y − y_m")
        else:
            rep.image(figure_png(response_figure(res_list[:1], man)), f"{man}: {first.law}, outputs against the "
                      "reference model, inputs (red: position limits)")
            rep.image(figure_png(small_multiples_figure(res_list, man)), f"{man}: every law, one row each: "
                      "tracking errors y − y_m and inputs on common scales (red: position limits)")
        for w in first.info.get("reference_feasibility", []):
            rep.paragraph(f"{man}: the reference cannot be held in quasi-steady flight: {w}. Inputs on their "
                          "limits there are the aircraft's answer, not the law's failure.", cls="note")
        moving = [ch for ch, v in first.metrics()["channels"].items() if "still moves" in v.get("settling_note", "")]
        if moving:
            rep.paragraph(f"{man}: the reference of {', '.join(moving)} is still moving when the run ends at "
                          f"t = {first.t[-1]:.4g} s (a command's ramp is cut by t_final_s): final errors against "
                          "r and settling are not steady-state figures.", cls="note")
        if first.beta is not None:
            fig = weights_figure(first) if first.beta.shape[1] <= 6 else weights_heatmap_figure(first)
            rep.image(figure_png(fig), f"{man}: weights and premises along the trajectory ({first.law})")
        for res in res_list:
            if res.status != "flown":
                rep.paragraph(f"{man} / {res.law}: {res.status}: {res.message}", cls="note")
    rep.heading("Metrics")
    metrics = {(man, k): v.metrics() for man, laws in runs.items() for k, v in laws.items()}
    rep.paragraph("Errors e = y − y_m are against the reference model's output; the final error is y − r "
                  "against the command. IAE in the channel's unit times seconds; settling: the last entry into "
                  "±2 % of the commanded change.", cls="note")
    rep.table(["law", "manoeuvre", "channel", "IAE |y − y_m|", "peak |y − y_m|", "overshoot %", "settling s",
               "final y − r", "saturated", "verdict"], _metric_rows(metrics, unit_of))
    metrics = {f"{man} / {law}": m for (man, law), m in metrics.items()}
    inputs = list(next(iter(metrics.values()))["max_input_rate"]) if metrics else []
    rate_units = [display_unit(first_run.unit_of(n) + "/s" if first_run.unit_of(n) not in ("", "-") else "1/s")
                  for n in inputs] if first_run is not None else []
    extra = [[key, m["effort_integral"]] + [m["max_input_rate"][n] * f for n, (_, f) in zip(inputs, rate_units,
                                                                                          strict=True)]
             + [m["integrator_frozen_fraction"], m["outside_box_fraction"], m.get("max_abs_beta_rate", "-")]
             for key, m in metrics.items()]
    rep.table(["run", "effort ∫|u-u_trim|²"] + [f"max |d{n}/dt| [{u}]" for n, (u, _) in zip(inputs, rate_units,
                                                                                          strict=True)]
              + ["integrator frozen frac.", "outside box frac.", "max |dβ/dt| [1/s]"], extra)
    rep.heading("Comparison")
    if comparison:
        if results is not None and results.get("manoeuvres"):
            rep.paragraph("Every law side by side (what `tsdesign table results.json` prints): γ, and per "
                          "manoeuvre the verdict, peak |y − y_m| in SI units and the time on a limit.")
            head, rows = comparison_rows(results)
            rep.table(head, rows)
        rep.table(["law", "what it is", "design cost"], [[k, v["what"], v["cost"]] for k, v in comparison.items()])
        ce = (results or {}).get("comparison_engineering")
        if ce:
            rep.paragraph("The engineering verdict of every compared law, on the same frozen points as the design's "
                          "(the worst over the points, every loop at once; docs/margins.md):")
            rows = []
            for law, v in ce.items():
                if "note" in v:
                    rows.append([law, v["note"], "", "", ""])
                    continue
                a, s_ = v.get("all actuators", {}), v.get("all sensors", {})
                rows.append([law, a.get("disk_margin_db"), a.get("delay_margin_s", 0.0) * 1000,
                             s_.get("disk_margin_db"), s_.get("delay_margin_s", 0.0) * 1000])
            rep.table(["law", "all actuators: disk margin dB", "delay margin ms", "all sensors: disk margin dB",
                       "delay margin ms"], rows)
    else:
        rep.paragraph("No baselines in this recipe (see [baselines]; `tsdesign compare`).")
    rep.heading("Run times")
    rep.table(["stage", "wall time s"], [[k, float(v)] for k, v in timings.items()])
    rep.heading("Citations")
    for c in ([] if design is None else design.citations):
        rep.paragraph(c)
    rep.heading("Versions")
    rep.table(["package", "version"], [["tsdesign", tsdesign.__version__], ["python", platform.python_version()],
                                       ["numpy", np.__version__], ["scipy", scipy.__version__],
                                       ["cvxpy", cvxpy.__version__]])
    return rep.write(path)
