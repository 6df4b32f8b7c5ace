"""The engineering verdict's tables: margins at the actuators and the sensors (the worst of each
break over the frozen points, then every point), the frozen poles, and the noise-to-command
table; the same section in ``tsdesign analyze``'s report and in the design report."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..layout import display_unit
from .html import HtmlReport

__all__ = ["engineering_section", "analysis_report", "GUIDE"]

# what a flight-control engineer reads these against (classical single-loop guidance, e.g. MIL-F-9490D's
# 6 dB / 45 deg; the figures are the reader's yardstick, not a certificate)
GUIDE = "6 dB and 45 deg (MIL-F-9490D's classical guidance for each loop broken alone)"


def _f(v: Any, digits: int = 3) -> str:
    if v is None:
        return "–"
    if isinstance(v, float | int) and not isinstance(v, bool):
        if math.isinf(v):
            return "∞"
        return f"{v:.{digits}g}"
    return str(v)


def engineering_section(rep: HtmlReport, eng: dict[str, Any], noise: list[dict[str, Any]] | None,
                        unit_of=None) -> None:
    """Write the section: a verdict sentence, the worst margin of each break with its point, the
    frozen poles, the noise-to-command table, and every break at every point."""
    unit_of = unit_of or (lambda name: "")
    rep.heading("Engineering verdict")
    worst = eng["worst"]
    low = [b for b, v in worst.items() if v["gain_margin_db"] < 6.0 or v["phase_margin_deg"] < 45.0]
    every = [worst[b] for b in ("all actuators", "all sensors") if b in worst]
    delay = min((v["delay_margin_s"] for v in worst.values()), default=math.inf)
    scope = eng.get("scope") or (
        f"Frozen loops at {len(eng['points'])} points (the vertices, the box centre and the initial trim where "
        f"there is one), the actuators' lags {'added' if eng.get('actuator_lags_s') else 'of the design model'}.")
    rep.paragraph(
        f"{scope} Smallest time-delay margin {_f(delay * 1000)} ms; "
        + (f"{len(low)} of {len(worst)} breaks below {GUIDE}: {', '.join(low)}." if low else
           f"every break meets {GUIDE}.")
        + (f" All loops at once: disk margin {_f(min(v['disk_margin_db'] for v in every))} dB." if every else ""),
        cls="note")
    rep.table(["break", "gain margin dB", "at", "phase margin deg", "at", "disk margin dB", "at",
               "delay margin ms", "at"],
              [[b, _f(v["gain_margin_db"]), v["gain_margin_db_point"], _f(v["phase_margin_deg"]),
                v["phase_margin_deg_point"], _f(v["disk_margin_db"]), v["disk_margin_db_point"],
                _f(v["delay_margin_s"] * 1000), v["delay_margin_s_point"]] for b, v in worst.items()])
    cov = eng.get("coverage")
    if cov:
        rep.paragraph("At the covered corners of [lmi.coverage] (their TS models, the same frozen weights): the "
                      "all-loop margins of the same law.", cls="note")
        rep.table(["corner", "all actuators: disk dB", "delay ms", "all sensors: disk dB"],
                  [[label, _f(v["all actuators"]["disk_margin_db"]) if "all actuators" in v else "-",
                    _f(v["all actuators"]["delay_margin_s"] * 1000) if "all actuators" in v else "-",
                    _f(v["all sensors"]["disk_margin_db"]) if "all sensors" in v else "-"] for label, v in cov.items()])
    ss = eng.get("sensor_set")
    if ss:
        if ss.get("estimated"):
            text = (f"Sensors: {', '.join(ss['measured'])} measured; {', '.join(ss['estimated'])} estimated by the "
                    f"recipe's observer (docs/observer.md). {ss.get('note', '')}.")
        elif not ss["read_unmeasured"]:
            text = (f"Sensors ({ss['declared_by']}): {', '.join(ss['measured'])}: every state the law feeds back is "
                    "measured (the reference model and the integrators are the law's own states).")
        else:
            text = (f"Sensors ({ss['declared_by']}): {', '.join(ss['measured']) or 'none'}. The law also reads "
                    f"{', '.join(ss['read_unmeasured'])}, which no declared sensor gives: it is not a "
                    "measured-output law as flown here (it reads them true).")
        rep.paragraph(text, cls="note")
    if low:
        rep.paragraph("Why these margins can fall short: the LMIs bound the gain from the references (and any "
                      "declared disturbance) to the tracking errors and commands; they say nothing about the "
                      "loop's tolerance of gain, phase or delay at its actuators or sensors, which are measured "
                      "here on the frozen loops, not designed for (docs/margins.md).", cls="note")
    rep.paragraph("Loop at a time: one channel broken, the others closed; all loops: every channel perturbed "
                  "at once (disk margin: gain and phase together, a guaranteed lower bound; delay: the same delay "
                  "in every channel). " + (f"Sensors: {eng['sensor_breaks']}." if eng.get("sensor_breaks") else
                                           "Sensors: the states the law reads, each broken where it enters the law "
                                           "and its integrators."), cls="note")
    if eng.get("sample_time_s"):
        rep.paragraph(f"The law is sampled every {_f(eng['sample_time_s'] * 1000)} ms: these are the sampled-data "
                      "loops' margins (the hold's lag included), on the unit circle up to the Nyquist frequency.",
                      cls="note")
    cd = eng.get("certified_delay")
    if cd:
        more = " (the largest tried)" if cd["reached_max"] else ""
        rep.paragraph(f"Certified delay: every command may arrive {cd['certified_samples']} samples "
                      f"({_f(cd['certified_delay_s'] * 1000)} ms){more} late with the sampled loop stable for "
                      "arbitrarily time-varying weights (one Lyapunov matrix on the sampled vertices, "
                      "docs/sampled_design.md §5); the frozen margins above are not a certificate.", cls="note")
    p = eng.get("poles") or {}
    if p:
        rep.table(["slowest frozen pole: max Re λ [rad/s]", "least damping ζ", "fastest: max |λ| [rad/s]"],
                  [[_f(p["max_real_rad_s"], 4), _f(p["min_damping"]), _f(p["max_modulus_rad_s"], 4)]])
    nr = eng.get("noise_rms")
    if nr:
        rows = []
        for r in nr:
            where = " (through the reference)" if r.get("path") == "reference" else ""
            rows.append([r["sensor"] + where, _shown(r["sigma_SI"], r["sensor"], unit_of), _f(r["tau_s"]), r["input"],
                         _shown(r["rms_SI"], r["input"], unit_of), r["point"]])
        rep.paragraph("RMS command the sensors' noise makes through the closed loop (first-order noise of the "
                      "given σ and correlation time, the frozen loop's stationary covariance; the largest over the "
                      "frozen points):", cls="note")
        if eng.get("glide_reference"):
            rep.paragraph(f"Glide reference: {eng['glide_reference']}.", cls="note")
        rep.table(["sensor", "noise σ", "τ s", "command", "RMS", "at"], rows)
    est = eng.get("estimate_noise")
    if est:
        shown_states = set((eng.get("sensor_set") or {}).get("estimated") or [r["state"] for r in est])
        rows = [[r["sensor"], _shown(r["sigma_SI"], r["sensor"], unit_of), r["state"],
                 _shown(r["steady_SI"], r["state"], unit_of),
                 "-" if r["rms_SI"] is None else _shown(r["rms_SI"], r["state"], unit_of), r["steady_point"]]
                for r in est if r["state"] in shown_states]
        if rows:
            rep.paragraph("What the sensors' errors do to the observer's estimate of the states the law does not "
                          "measure (docs/observer.md §7): the estimation error from a 1-σ error held constant, and "
                          "the RMS from first-order noise where the sensor has a correlation time; the largest over "
                          "the frozen points.", cls="note")
            rep.table(["sensor", "error σ", "estimated state", "held σ: estimate error", "noise: RMS", "at"], rows)
    if noise:
        rows = []
        for r in noise:
            rows.append([r["sensor"], _shown(r["error_SI"], r["sensor"], unit_of), r["basis"], r["input"],
                         _shown(r["command_SI"], r["input"], unit_of), r["point"]])
        rep.paragraph("Noise to command: the surface command the law's proportional gains make of a typical "
                      "sensor error (1 sigma), the largest over the frozen points.")
        rep.table(["sensor", "typical error", "basis", "input", "command", "at"], rows)


def _shown(value_si: float, name: str, unit_of) -> str:
    """A value of ``name``'s SI unit in its display unit, with the unit (none for a dimensionless one)."""
    unit, factor = display_unit(unit_of(name))
    return f"{_f(value_si * factor)}{'' if unit in ('', '-') else ' ' + unit}"


def analysis_report(path: str | Path, *, title: str, eng: dict[str, Any], noise: list[dict[str, Any]],
                    unit_of, law: str) -> Path:
    """``tsdesign analyze``'s report.html: the verdict section and every break at every point."""
    rep = HtmlReport(title)
    covers = ("the frozen linear loops of the design model with the actuators' first-order lags; not the position "
              "and rate limits, the nonlinear aircraft between the frozen points, sampling or sensor dynamics. "
              "`tsdesign simulate --input-gain` and `--input-delay-s` fly the nonlinear loop with a gain or a delay "
              "on the commands to confirm a margin." if not eng.get("scope") else
              eng["scope"] + " Not the position and rate limits, the flare and decrab, sampling or sensor noise.")
    rep.paragraph(f"Law: {law}. What these figures cover: {covers}", cls="note")
    engineering_section(rep, eng, noise, unit_of)
    rep.heading("Every break at every point")
    rep.table(["point", "break", "gain margin dB", "phase margin deg", "disk margin dB", "disk margin deg",
               "delay margin ms", "crossover rad/s", "note"],
              [[r["point"], r["break"], _f(r["gain_margin_db"]), _f(r["phase_margin_deg"]), _f(r["disk_margin_db"]),
                _f(r["disk_margin_deg"]), _f(r["delay_margin_s"] * 1000), _f(r.get("crossover_rad_s")),
                r.get("note", "")] for r in eng["loops"]])
    return rep.write(path)
