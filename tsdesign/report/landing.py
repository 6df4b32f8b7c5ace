"""The landing-campaign report: touchdown scatter with the requirement box,
sink-rate histogram with its limit, violation probabilities with their
Clopper–Pearson intervals, how the runs were integrated, the worst runs
re-flown with their trajectories, the design's certificate and run times."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..landing.benchmark import (
    CALC_DISPERSIONS,
    CRASH_DEFINITION,
    DISPERSIONS,
    MEAN_SINK_RATE_LIMIT_M_S,
    REQUIREMENTS,
    crash_reason,
)
from ..landing.risk import violation_table
from ..landing.touchdown import sink_rate_of
from ..layout import display_unit
from .html import HtmlReport, figure_png
from .scope import SCOPE_HEADER, Scope, coverage_phrase, scope_rows

__all__ = ["landing_report", "requirement_usage", "touchdown_figure", "trajectory_figure", "worst_runs"]


def requirement_usage(r: dict[str, Any]) -> float:
    """How close a landed run came to its evaluated requirements: the largest share of
    a requirement's allowance that it used (1 at a limit; an interval requirement
    counts from its centre, a one-sided one from zero)."""
    worst = 0.0
    for req in REQUIREMENTS:
        if r["verdicts"].get(req.name) is None:
            continue
        v = r.get(req.quantity)
        if v is None or not math.isfinite(v):
            return math.inf
        if math.isfinite(req.low):
            mid, half = 0.5 * (req.low + req.high), 0.5 * (req.high - req.low)
            worst = max(worst, abs(v - mid) / half)
        else:
            worst = max(worst, v / req.high)
    return worst


def worst_runs(runs: list[dict[str, Any]], count: int = 3) -> list[dict[str, Any]]:
    """The ``count`` runs closest to failing: those that did not touch down (or did not
    converge) first, then the largest :func:`requirement_usage`."""
    def key(r: dict[str, Any]) -> tuple[int, float]:
        landed = r["status"] == "touched down" and bool(r.get("converged"))
        return (0 if not landed else 1, -requirement_usage(r) if landed else 0.0)

    return sorted(runs, key=key)[:count]


def _lateral(flights_or_runs) -> bool:
    return any(isinstance(r, dict) and r.get("verdicts", {}).get(REQUIREMENTS[2].name) is not None
               for r in flights_or_runs)


def trajectory_figure(flights: list[tuple[str, Any]]):
    """Height above the runway against the distance past the threshold, the sink rate and
    the inputs against time, for the re-flown runs (label, ClosedLoopResult); states and
    inputs found by name (either landing plant: A310_APPROACH_STATES or
    A310_RUNWAY_APPROACH_STATES); with the lateral axis also the lateral deviation,
    heading and bank, and the aileron and rudder."""
    from matplotlib.figure import Figure

    lateral = any("y" in res.state_names for _, res in flights)
    inputs = list(flights[0][1].input_names)
    panels = (4 if lateral else 2) + len(inputs)
    rows = (panels + 1) // 2
    fig = Figure(figsize=(10, 2.6 * rows + 0.5))
    ax = fig.subplots(rows, 2).ravel()
    surface = {n: ax[(4 if lateral else 2) + j] for j, n in enumerate(inputs)}
    for label, res in flights:
        names = list(res.state_names)
        x, h = res.x[:, names.index("x")], res.x[:, names.index("h")]
        color = ax[0].plot(x, h, lw=1, label=label)[0].get_color()
        ax[1].plot(res.t, sink_rate_of(res.x, names), lw=1, label=label, color=color)
        if lateral and "y" in names:
            ax[2].plot(x, res.x[:, names.index("y")], lw=1, label=label, color=color)
            ax[3].plot(res.t, np.degrees(res.x[:, names.index("psi")]), lw=1, color=color, label=f"{label} heading")
            ax[3].plot(res.t, np.degrees(res.x[:, names.index("phi")]), lw=1, ls="--", color=color,
                       label=f"{label} bank")
        for j, n in enumerate(res.input_names):
            if n in surface:
                f = display_unit(res.unit_of(n))[1]
                surface[n].plot(res.t, res.u[:, j] * f, lw=1, color=color, label=label)
    ax[0].set_xlabel("distance past the threshold [m]")
    ax[0].set_ylabel("c.g. height above the runway [m]")
    ax[1].axhline(REQUIREMENTS[1].high, color="r", lw=0.8)
    ax[1].set_ylabel("sink rate [m/s]")
    ax[1].set_xlabel("t [s]")
    if lateral:
        ax[2].set_xlabel("distance past the threshold [m]")
        ax[2].set_ylabel("lateral deviation y [m] (right of the centreline)")
        ax[3].set_xlabel("t [s]")
        ax[3].set_ylabel("heading, bank [deg]")
        ax[3].legend(fontsize=6)
    res0 = flights[0][1]
    for j, n in enumerate(inputs):
        lo, hi = res0.limits
        shown, f = display_unit(res0.unit_of(n))
        a = surface[n]
        a.axhline(lo[j] * f, color="r", lw=0.5)
        a.axhline(hi[j] * f, color="r", lw=0.5)
        a.set_ylabel(f"{_SURFACES.get(n, n)} [{shown}]" if shown not in ("", "-") else _SURFACES.get(n, n))
        a.set_xlabel("t [s]")
    for a in ax[panels:]:
        a.set_visible(False)
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


# what the A310's inputs are, for axis labels (actuator outputs; red lines: position limits)
_SURFACES = {"epr": "EPR", "da": "aileron", "de": "elevator", "dr": "rudder"}


def touchdown_figure(runs: list[dict[str, Any]]):
    """Touchdown scatter with the requirement box and histograms with the limits: with the
    lateral axis, distance past the threshold × lateral deviation and the histograms of
    sink rate, bank and sideslip; for the plane of symmetry, distance × sink rate and the
    sink-rate histogram."""
    from matplotlib.figure import Figure

    lateral = _lateral(runs)
    fig = Figure(figsize=(10, 8 if lateral else 4))
    ax = fig.subplots(2 if lateral else 1, 2).ravel()
    down = [r for r in runs if r["status"] == "touched down"]
    x = np.array([r["touchdown_x_m"] for r in down])
    v = np.array([r["sink_rate_m_s"] for r in down])
    lim_x, lim_v, lim_y, lim_phi, lim_beta = REQUIREMENTS
    bins = min(30, max(5, len(down) // 5))
    if lateral:
        y = np.array([r["lateral_deviation_m"] for r in down])
        ax[0].plot(x, y, "k.", ms=4)
        ax[0].add_patch(_box(lim_x.low, lim_y.low, lim_x.high - lim_x.low, lim_y.high - lim_y.low))
        ax[0].set_ylabel("lateral deviation at touchdown [m]")
    else:
        ax[0].plot(x, v, "k.", ms=4)
        ax[0].add_patch(_box(lim_x.low, 0.0, lim_x.high - lim_x.low, lim_v.high))
        ax[0].set_ylabel("sink rate at touchdown [m/s]")
    ax[0].set_xlabel("touchdown point past the threshold [m]")
    ax[0].set_title(f"{len(down)} of {len(runs)} runs touched down")
    if v.size:
        ax[1].hist(v, bins=bins, color="0.6")
    ax[1].axvline(lim_v.high, color="r", label="limit 12 ft/s")
    ax[1].axvline(MEAN_SINK_RATE_LIMIT_M_S, color="r", ls="--", label="mean limit 10 ft/s")
    ax[1].set_xlabel("sink rate at touchdown [m/s]")
    ax[1].set_ylabel("runs")
    ax[1].legend(fontsize=7)
    if lateral:
        for a, req, key, label in ((ax[2], lim_phi, "bank_rad", "bank"), (ax[3], lim_beta, "sideslip_rad", "sideslip")):
            vals = np.degrees([r[key] for r in down])
            if vals.size:
                a.hist(vals, bins=bins, color="0.6")
            for b in (req.low, req.high):
                a.axvline(math.degrees(b), color="r")
            a.set_xlabel(f"{label} at touchdown [deg] (limits ±{math.degrees(req.high):.0f} deg)")
            a.set_ylabel("runs")
    fig.tight_layout()
    return fig


def calc_risk_figure(runs: list[dict[str, Any]], risks: list[dict[str, Any]]):
    """Each evaluated output's histogram (as a density) with its fitted Gaussian and its limit(s),
    as the benchmark draws them."""
    from matplotlib.figure import Figure

    from ..landing.calc_risk import CALC_RISKS

    shown = [(c, r) for c, r in zip(CALC_RISKS, risks, strict=True) if r["mean"] is not None and r["std"]]
    seen: set[str] = set()
    shown = [(c, r) for c, r in shown if not (c.quantity in seen or seen.add(c.quantity))]
    if not shown:
        return None
    fig = Figure(figsize=(10, 2.8 * ((len(shown) + 1) // 2)))
    axes = fig.subplots((len(shown) + 1) // 2, 2, squeeze=False).ravel()
    for ax, (c, r) in zip(axes, shown, strict=False):
        f = 1.0  # the benchmark's outputs are in the units they are shown in
        v = np.array([x.get(c.quantity, math.nan) for x in runs if x["status"] == "touched down"], dtype=float)
        v = v[np.isfinite(v)]
        ax.hist(v, bins=min(40, max(8, v.size // 20)), density=True, color="0.7")
        mu, sd = r["mean"] * f, r["std"] * f
        lim = c.limit * f
        lo, hi = min(v.min(), mu - 5 * sd, -lim if c.two_sided else mu - 5 * sd), max(v.max(), mu + 5 * sd, lim)
        xs = np.linspace(lo, hi, 400)
        ax.plot(xs, np.exp(-0.5 * ((xs - mu) / sd) ** 2) / (sd * math.sqrt(2 * math.pi)), "b-", lw=1,
                label=f"N({mu:.3g}, {sd:.3g}²)")
        for b in ((-lim, lim) if c.two_sided else (lim,)):
            ax.axvline(b, color="r", lw=1)
        ax.set_xlabel(f"{c.event.split()[0].strip('|')} [{c.unit}]")
        ax.set_ylabel("density")
        ax.legend(fontsize=7)
    for ax in axes[len(shown):]:
        ax.set_visible(False)
    fig.tight_layout()
    return fig


def _calc_risk_section(rep: HtmlReport, runs: list[dict[str, Any]], risks: list[dict[str, Any]],
                       gaps: list[str]) -> None:
    """The benchmark's reading of the campaign: Gaussian tails against Table 6, beside the counts;
    ``gaps``: how the campaign is softer than the benchmark's protocol."""
    rep.heading("Risks read as the benchmark reads them")
    rep.paragraph("Each of the benchmark's touchdown outputs (the main gear's: HTP60, XTP, VZTP relative to the "
                  "runway, YTP, PHI, SSTP) gives a Gaussian from its mean and standard deviation; its tail beyond "
                  "the limit is the risk, against Table 6 of the benchmark (average risk: every parameter "
                  "dispersed; limit risk: one at its extreme). Beside it the count and its 95 % Clopper-Pearson "
                  "interval. This campaign is softer than the benchmark's protocol where: " + "; ".join(gaps) + ".",
                  cls="note")
    rows = []
    for r in risks:
        thr = " / ".join("–" if t is None else f"{t:.0e}" for t in (r["threshold_average"], r["threshold_limit"]))
        p = r["p_gaussian"]
        rows.append([r["risk"], r["event"], "–" if r["mean"] is None else f"{r['mean']:.4g}",
                     "–" if r["std"] is None else f"{r['std']:.4g}", "–" if p is None else f"{p:.3g}", thr,
                     "–" if r["violations"] is None else f"{r['violations']}/{r['runs']}",
                     "–" if r["clopper_pearson_95"] is None else
                     f"[{r['clopper_pearson_95'][0]:.3g}, {r['clopper_pearson_95'][1]:.3g}]",
                     "–" if r["margin_decades"] is None else f"{r['margin_decades']:+.2f}", _tail_cell(r.get("tail")),
                     r["note"]])
    rep.table(["risk", "event", "mean", "std", "Gaussian risk", "threshold average / limit",
               "count", "95 % interval", "margin (decades)", "tail: normality p, skewness, beyond 2.5 sigma "
               "(observed / Gaussian)", "note"], rows)
    fig = calc_risk_figure(runs, risks)
    if fig is not None:
        rep.image(figure_png(fig), "each output's histogram, its Gaussian fit (blue) and the limit (red)")


def _tail_cell(t: dict[str, Any] | None) -> str:
    """The tail diagnostics of a calc_risks row, in one cell (heavier than Gaussian: said so)."""
    if not t or t.get("normality_p") is None:
        return "–"
    heavy = t["observed_beyond"] > max(3.0, 2.0 * t["expected_beyond"])
    return (f"p = {t['normality_p']:.2g}, skew {t['skewness']:+.2f}, {t['observed_beyond']} / "
            f"{t['expected_beyond']:.3g}" + (" (heavier than Gaussian)" if heavy else ""))


def _box(x0: float, y0: float, w: float, h: float):
    from matplotlib.patches import Rectangle

    return Rectangle((x0, y0), w, h, fill=False, ec="g", lw=1.2, label="requirements")


def landing_report(path: str | Path, *, title: str, campaign: dict[str, Any], nominal: list[dict[str, Any]],
                   design, timings: dict[str, float], seed: int,
                   worst: list[dict[str, Any]] | None = None, baseline: dict[str, Any] | None = None,
                   law_info: dict[str, Any] | None = None, turbulence: str = "none",
                   ils_noise_ua: tuple[float, float] | None = None, ils_filter_s: float = 0.0,
                   lead: str = "reference-model", premises: str = "ground-relative",
                   wind_profile: str = "constant", engineering: tuple[dict, list] | None = None,
                   unit_of=None, risks: list[dict[str, Any]] | None = None,
                   dispersions: str = "campaign", limits: tuple = (), settings=None) -> Path:
    """Write the campaign's HTML report; ``worst``: runs re-flown with ``keep_trajectory``
    (:func:`worst_runs`), shown with their trajectories; ``baseline``: the gain-scheduled
    baseline's campaign (results.json's "baseline"), compared requirement by requirement;
    ``law_info``: the landing bundle's info (its ``weights`` are listed with the certificate);
    ``turbulence``: the campaign's Dryden intensity (``landing.turbulence``); ``ils_noise_ua``,
    ``ils_filter_s``: the ILS beam noise and complementary filter (None: true positions); ``lead``:
    the guidance's lead (``landing.lead``; the leads each nominal landing flew are in its record);
    ``premises``: where the law evaluates its weights (``landing.premises``); ``wind_profile``: the
    mean wind's variation with height (``landing.wind_profile``); ``engineering``: results.json's
    ``engineering`` and ``noise_to_command`` (the margins section), ``unit_of`` their units;
    ``risks``: results.json's ``calc_risks`` (None: computed from the runs)."""
    runs = campaign["runs"]
    ils_model = getattr(settings, "ils_model", "agard")
    fed = ("the benchmark's measured outputs only (ILS deviations with its noise and LOC displacement, inertial "
           "and air data, load factors, radio altimeter)" if getattr(settings, "protocol", "") == "calc" else
           "true positions and states (no sensor model)" if ils_noise_ua is None and ils_model != "calc" else
           "ILS deviations with the benchmark's beam noise and LOC displacement, the other states true"
           if ils_model == "calc" else
           "ILS deviations with beam noise" + (" through a complementary filter" if ils_filter_s > 0 else ""))
    if getattr(settings, "glide_reference", "path") == "deviation":  # the glide deviation reaches the reference
        fed += "; the glide deviation through the glide reference (r_h = H - dZ), h from the altimeter"
    observer = (law_info or {}).get("observer")
    if observer:  # [controller] observer: the law feeds back the estimate of what it does not measure
        fed += (f"; {', '.join(observer['estimated'])} estimated by a TS observer (decay "
                f"{observer['decay_rad_s']:g} rad/s) from the measured states")
    rep = HtmlReport(f"{title} — the law fed {fed}")
    rep.heading("Summary")
    down = sum(1 for r in runs if r["status"] == "touched down")
    crashes = [r for r in runs if crash_reason(r)]
    rows = [["runs", len(runs)], ["seed", seed], ["touched down", down],
            ["crashes (see the definition below)", f"{len(crashes)} of {len(runs)}"]]
    shares = [r["outside_fraction"] for r in runs if r.get("outside_fraction") is not None]
    if shares:
        left = sum(1 for v in shares if v > 0)
        rows.append([f"runs with a premise ({premises}) outside the TS model's domain (weights clamped: not "
                     "covered by the certificate)", f"{left} of {len(shares)}; at most {max(shares):.0%} of an "
                     "approach"])
    rows += [["workers / scheduler", f"{campaign['workers']} / {campaign['scheduler'] or '-'}"],
             ["batch size", campaign["batch_size"]]]
    rep.table(["item", "value"], rows)
    rep.paragraph(f"Definition: {CRASH_DEFINITION}. A run that does not touch down is not flown to the end "
                  "(left the envelope, stopped, not converged) and is counted against every requirement.",
                  cls="note")
    rep.paragraph("What the certificate covers, and what the campaign's flights add:")
    rep.table(SCOPE_HEADER, scope_rows(_scope(design, law_info, fed, turbulence, wind_profile, _lateral(runs))))
    if _lateral(runs):
        rep.paragraph("Plant: the A310's 6-DOF model in the runway frame, trimmed in the crab of each run's mean "
                      "crosswind and flown with glide path, localizer, flare and decrab guidance; every requirement "
                      "is evaluated. Each run's runway slope is flown (gear height, ground effect, glide path and "
                      "flare); the wind is each run's mean wind" + _profile(wind_profile) + (
                          ", without turbulence" if turbulence == "none" else
                          " plus the benchmark's turbulence (first order in time, sigma_u = sigma_v = 0.15 |W33|, "
                          "sigma_w = 0.77 m/s, each run's own seed)" if turbulence == "calc" else
                          f" plus {turbulence} Dryden turbulence (MIL-F-8785C low-altitude model, each run's own "
                          "seed; the field along the nominal path)") +
                      ". " + _sensing(ils_noise_ua, ils_filter_s, ils_model) + " " + _lead(lead, nominal) + " " +
                      _premises(premises) +
                      " A run that does not touch down (or whose integration does not converge) counts as "
                      "violating every requirement.", cls="note")
    else:
        rep.paragraph("Plant: the A310's plane of symmetry with the along-track position (longitudinal channel): "
                      "the lateral requirements are not evaluated, and each run's crosswind is drawn and recorded "
                      "but not flown (its runway slope is flown)" + (
                          "" if turbulence == "none" else
                          f"; {turbulence} Dryden turbulence is flown in the plane of symmetry (north and down)") +
                      "; the headwind" + _profile(wind_profile) +
                      ". A run that does not touch down (or whose integration does not converge) counts as "
                      "violating every evaluated requirement.", cls="note")
    rep.heading("Nominal landings")
    rep.table(["case", "status", *_requirement_headers(), "every evaluated requirement met", "integration converged"],
              [[r.get("case", "-"), r["status"][:160], *_requirement_cells(r),
                all(v for v in r["verdicts"].values() if v is not None), r.get("converged")] for r in nominal])
    _benchmark_outputs(rep, nominal)
    _flight_qualities(rep, nominal)
    rep.heading("Violation probabilities")
    rep.table(["requirement", "runs evaluated", "violations", "estimate", "95 % Clopper-Pearson interval", "note"],
              [[v["requirement"], v["evaluated"], "-" if v["violations"] is None else v["violations"],
                "-" if v["probability"] is None else f"{v['probability']:.3g}",
                "-" if v["interval"] is None else f"[{v['interval'][0]:.3g}, {v['interval'][1]:.3g}]", v["note"]]
               for v in violation_table(runs)])
    if crashes:
        rep.paragraph(f"{len(crashes)} runs are crashes" + (" (the first 20 below)" if len(crashes) > 20 else "")
                      + "; each also violates the requirements it exceeds.")
        rep.table(["run", "crash", *_requirement_headers()],
                  [[r.get("run"), crash_reason(r), *_requirement_cells(r)] for r in crashes[:20]])
    sinks = [r["sink_rate_m_s"] for r in runs if r["status"] == "touched down"]
    if sinks:
        rep.paragraph(f"Mean sink rate at touchdown {np.mean(sinks):.3g} m/s (requirement: below "
                      f"{MEAN_SINK_RATE_LIMIT_M_S:.3g} m/s = 10 ft/s on average).")
    rep.image(figure_png(touchdown_figure(runs)), "touchdown values (green box, red lines: the requirements)")
    from ..landing.calc_risk import calc_risks
    from ..landing.protocol import protocol_gaps

    gaps = (["its settings are not recorded"] if settings is None else
            protocol_gaps(settings, law_states=getattr(design, "state_names", None)))
    _calc_risk_section(rep, runs, calc_risks(runs) if risks is None else risks, gaps)
    rep.heading("Integration")
    counts: dict[tuple[str, str, bool], int] = {}
    for r in runs:
        k = (str(r.get("integration", "-")), str(r.get("integration_check", "-")), bool(r.get("converged")))
        counts[k] = counts.get(k, 0) + 1
    rep.table(["method", "check", "converged", "runs"], [[m, c, ok, n] for (m, c, ok), n in sorted(counts.items())])
    if worst:
        rep.heading("The worst runs, re-flown")
        rep.paragraph("Ranked by the largest share of a requirement's allowance used (1 = at a limit; an interval "
                      "counts from its centre).")
        rep.table(["run", "status", *_requirement_headers(),
                   "mass kg", "c.g. % MAC", "headwind m/s", "crosswind m/s", "glide slope deg", "beam offset m"],
                  [[r.get("run"), crash_reason(r) or r["status"][:120], *_requirement_cells(r),
                    _num(r["mass_kg"]), _num(r["xcg_percent_mac"]), _num(r["headwind_m_s"]),
                    _num(r["crosswind_m_s"]), _num(r["glide_slope_deg"]), _num(r["beam_offset_m"])] for r in worst])
        flights = [(f"run {r.get('run')}", r["trajectory"]) for r in worst if r.get("trajectory") is not None]
        if flights:
            rep.image(figure_png(trajectory_figure(flights)),
                      "the worst runs: path, sink rate, and every surface and the thrust (actuator outputs; red: "
                      "position limits), re-flown by the single-run runtime")
    if baseline:
        _baseline_section(rep, runs, baseline)
    rep.heading("Dispersions")
    table = CALC_DISPERSIONS if dispersions == "calc" else DISPERSIONS
    rep.paragraph("The benchmark's Table 5 with its clipping, the runway altitude and the approach-speed rule"
                  if dispersions == "calc" else "Table 5's laws without its clipping; every run starts on the beam")
    rep.table(["parameter", "law"], [[k, v] for k, v in table.items()]
              + [[k, f"fixed at {v:g} in every run (a limit-risk campaign)"] for k, v in limits])
    rep.heading("Controller")
    rows = [["condition", design.condition],
            ["gamma (verified)", f"{design.gamma:.4g}" if math.isfinite(design.gamma) else "–"],
            ["status", design.status.value], ["certifies", design.certifies],
            ["vertices", getattr(design, "r", "–")]]
    for kind, params in (design.constraints or {}).items():
        for k, v in params.items():
            if not isinstance(v, dict | list):
                rows.append([f"constraint {kind}: {k}", v])
    for k, v in ((law_info or {}).get("weights") or {}).items():
        shown = ", ".join(f"{a} {b:g}" for a, b in v.items()) if isinstance(v, dict) else v
        rows.append([f"weight {k} (z = [W_e e_i; W_u u])", shown if shown != "" else "none"])
    rep.table(["item", "value"], rows)
    if engineering is not None and engineering[0] is None:
        rep.paragraph("Engineering verdict: not computed for this law (tsdesign's frozen-loop analysis builds the "
                      "loops of TS/LMI designs; a classical law's margins are not derived here).", cls="note")
    elif engineering is not None:
        from .engineering import engineering_section

        engineering_section(rep, engineering[0], engineering[1], unit_of)
    rep.heading("Run times")
    rep.table(["stage", "wall time s"], [[k, float(v)] for k, v in timings.items()])
    return rep.write(path)


def _scope(design, law_info, fed: str, turbulence: str, wind_profile: str, lateral: bool) -> Scope:
    """The covers / leaves-out facts of a landing campaign."""
    lags = bool(((law_info or {}).get("weights") or {}).get("actuator_lags"))
    wind = "each run's mean wind" + ("" if wind_profile != "log" else " (log profile)")
    wind = wind if wind_profile != "calc" else "each run's mean wind (the benchmark's build-up)"
    flown = wind + (", no turbulence" if turbulence == "none" else ", the benchmark's turbulence"
                    if turbulence == "calc" else f", {turbulence} Dryden turbulence")
    if not fed.startswith("true"):
        flown += ", ILS beam noise"
    constraints = ", ".join(design.constraints) if design.constraints else ""
    model = ("none: a classical law with published gains" if getattr(design, "r", None) == "-" else
             f"the TS model, {getattr(design, 'r', '?')} vertices")
    return Scope(certifies=design.certifies, model=model,
                 plant="the A310 " + ("6-DOF model in the runway frame" if lateral else "plane of symmetry"),
                 actuator_lags=lags, flown_actuators="first-order lags, position and rate limits",
                 law_reads=fed, flown_disturbances=flown, constraints=constraints,
                 dispersions="the benchmark's: mass, c.g., winds, glide slope, beam offset, runway slope "
                             "(see Dispersions)",
                 design_dispersions=coverage_phrase(getattr(design, "constraints", None)))


def _benchmark_outputs(rep: HtmlReport, nominal: list[dict[str, Any]]) -> None:
    """The benchmark's six outputs (the main gear's, [CALC] §1) of the nominal and deterministic landings."""
    from ..landing.calc_risk import CALC_RISKS

    shown = [r for r in nominal if r.get("vztp_ft_s") is not None]
    if not shown:
        return

    def cell(v, fmt):
        return "-" if v is None or not math.isfinite(v) else format(v, fmt)

    rep.paragraph("The benchmark's outputs of the same landings (the main gear's, runway-relative: HTP60 the gear "
                  "height 60 m past the threshold, XTP the touchdown distance, VZTP the gear's sink rate, YTP its "
                  "lateral deviation, PHI the bank, SSTP the gear sideslip; Table 6's events: "
                  + ", ".join(c.event for c in CALC_RISKS) + "). A wind-step case lists its steps in its record "
                  "(wind_steps: t_s, north, east, down m/s).", cls="note")
    rep.table(["case", "HTP60 (m)", "XTP (m)", "VZTP (ft/s)", "YTP (m)", "PHI (deg)", "SSTP (deg)"],
              [[r.get("case", "-"), *(cell(r.get(k), ".3g") for k in ("htp60_m", "xtp_m", "vztp_ft_s", "ytp_m",
                                                                        "phi_deg", "sstp_deg"))] for r in shown])


def _flight_qualities(rep: HtmlReport, nominal: list[dict[str, Any]]) -> None:
    """The nominal landings' flight qualities (tsdesign.landing.flight_quality)."""
    from ..landing.flight_quality import MAX_HIGH_FREQUENCY_SHARE, MAX_LOAD_FACTOR_G

    shown = [r for r in nominal if isinstance(r.get("flight_metrics"), dict) and "inputs" in r["flight_metrics"]]
    if not shown:
        return

    def pct(v):
        return f"{100.0 * v:.3g} %"

    rows = []
    for r in shown:
        m = r["flight_metrics"]
        top = m["largest_power_above_2_hz"]
        pos = max(m["inputs"].items(), key=lambda kv: kv[1]["time_on_position_limit_share"])
        rate = max(m["inputs"].items(), key=lambda kv: kv[1]["time_on_rate_limit_share"])
        osc = m.get("oscillation", {})
        rows.append([r.get("case", "-"), f"{pct(top['power_above_2_hz_share'])} ({top['input']})",
                     f"{pct(pos[1]['time_on_position_limit_share'])} ({pos[0]})",
                     f"{pct(rate[1]['time_on_rate_limit_share'])} ({rate[0]})", f"{m['peak_load_factor_g']:.3g}",
                     *(f"{osc[a]['rate_reversals_per_min']:.3g} ({osc[a]['largest_swing_deg_s']:.2g} deg/s)"
                       if a in osc else "-" for a in ("pitch", "bank"))])
    rep.paragraph("Flight qualities of the same landings: the largest share of a surface's motion power above 2 Hz "
                  f"(read against {100 * MAX_HIGH_FREQUENCY_SHARE:g} %), the longest time on a position and on a "
                  f"rate limit, the peak normal load factor (limit {MAX_LOAD_FACTOR_G:g} g), and the pitch- and "
                  "roll-rate reversals of more than 1 deg/s per minute with the largest swing "
                  "(docs/margins.md, flight qualities).", cls="note")
    rep.table(["case", "power above 2 Hz", "on a position limit", "on a rate limit", "peak n_z (g)",
               "pitch reversals / min", "bank reversals / min"], rows)


def _lead(lead: str, nominal: list[dict[str, Any]]) -> str:
    """The guidance's lead, in one sentence, with the first nominal landing's values."""
    first = next((r for r in nominal if "lead_s" in r), None)
    values = ("" if first is None else
              f" ({first['lead_s']:.2f} s on h, {first['speed_lead_s']:.2f} s from the vertical rate to u "
              "on the first nominal landing)")
    if lead == "closed-loop":
        return ("The guidance leads its references by the frozen closed loop's ramp lag at each run's trim"
                f"{values}, so the aircraft itself is on the glide path.")
    return f"The guidance leads the height reference by the reference model's time constant{values}."


def _profile(wind_profile: str) -> str:
    """How the mean wind varies with height, for the report's plant note."""
    if wind_profile == "log":
        return (" at 33 ft, growing with height by MIL-F-8785C's logarithmic profile (1.63 times it at 300 m, "
                "0.87 times at 5 m; the trim, the crab and the speed reference follow it)")
    if wind_profile == "calc":
        return (" built up along the descent as the benchmark does (1.6 times the along-runway wind at 33 ft and "
                "no crosswind at the start, both at their 33-ft values from 15 m of gear height; the trim, the "
                "crab and the speed reference follow it)")
    return ", constant with height"


def _premises(premises: str) -> str:
    """Where the law evaluates its TS weights, in one sentence."""
    if premises == "air-relative":
        return ("The law evaluates its TS weights at air-relative body velocities (the state's less the run's "
                "mean wind: air data; the polytope's trims are still-air ones).")
    return "The law evaluates its TS weights at the flight model's (ground-relative) body velocities."


def _sensing(ils_noise_ua: tuple[float, float] | None, ils_filter_s: float, ils_model: str = "agard") -> str:
    """What the law and the guidance see, in one sentence."""
    if ils_model == "calc":
        return ("The law and the guidance see h and y derived from the benchmark's ILS deviations (first-order "
                "noise of 0.5 s, 2.5 uA on the localizer and 10 uA on the glide slope, the run's LOC displacement "
                "as a bias, 625 uA per degree of glide); the radio altimeter takes over the height below twice the "
                "flare height; every other state is read true.")
    if ils_noise_ua is None:
        return "The law and the guidance see the true positions."
    filt = (f"through a {ils_filter_s:g} s complementary filter with inertial velocity" if ils_filter_s > 0
            else "raw (no complementary filter)")
    return (f"The law and the guidance see h and y derived from the ILS deviations with beam noise of "
            f"{ils_noise_ua[0]:g} uA (localizer) and {ils_noise_ua[1]:g} uA (glide slope), {filt}; the radio "
            "altimeter takes over the height below twice the flare height.")


def _baseline_section(rep: HtmlReport, runs: list[dict[str, Any]], baseline: dict[str, Any]) -> None:
    """The baseline's campaign beside the law's: per requirement the violations and intervals of
    both (the baseline flies the first ``baseline['runs']`` runs of the same seed)."""
    b_runs = baseline["campaign"]
    rep.heading("Baseline: classical gain schedule")
    st = baseline["settings"]
    gam = ", ".join(f"{g:.4g}" for g in baseline["design"]["gamma"])
    rep.paragraph(f"{baseline['name']}: LTI H-infinity designs at {st['airspeed_m_s']:.4g} m/s on the glide slope "
                  f"at c.g. heights {st['heights_m']} m (gamma {gam}; "
                  f"{', '.join(baseline['design'].get('statuses', [])) or 'status not recorded'}), with the law's "
                  "reference model, weights, actuator lags and pole region, interpolated linearly in h; the same "
                  f"guidance, offsets and runtime. It flew the first {len(b_runs)} runs of the seed.")
    law = {v["requirement"]: v for v in violation_table([r for r in runs if r["run"] < len(b_runs)])}

    def cell(v: dict[str, Any]) -> str:
        if v["probability"] is None:
            return "not evaluated"
        return f"{v['violations']}/{v['evaluated']} [{v['interval'][0]:.3g}, {v['interval'][1]:.3g}]"

    rep.table(["requirement", f"TS/LMI law, the same {len(b_runs)} runs", "gain schedule"],
              [[v["requirement"], cell(law[v["requirement"]]), cell(v)] for v in baseline["violations"]])
    down = [r for r in b_runs if r["status"] == "touched down"]
    if down:
        sinks = [r["sink_rate_m_s"] for r in down]
        rep.paragraph(f"Gain schedule: {len(down)} of {len(b_runs)} runs touched down; sink rates "
                      f"{min(sinks):.3g}-{max(sinks):.3g} m/s (mean {np.mean(sinks):.3g}).")
    rep.image(figure_png(touchdown_figure(b_runs)), "the gain schedule's touchdown values (the same requirements)")


def _requirement_headers() -> list[str]:
    """The requirements' columns (:data:`~tsdesign.landing.benchmark.REQUIREMENTS`), label and unit shown."""
    return [f"{req.label} {req.display[0]}".strip() for req in REQUIREMENTS]


def _requirement_cells(r: dict[str, Any]) -> list[str]:
    """A record's requirement quantities in the units shown (angles to 3 digits, the rest to 4)."""
    out = []
    for req in REQUIREMENTS:
        v = r.get(req.quantity)
        if v is None or not math.isfinite(v):
            out.append("-")
        else:
            out.append(f"{req.shown(v):.3g}" if req.display[0] == "deg" else f"{req.shown(v):.4g}")
    return out


def _num(v: float) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.4g}"

