"""Risks read the way the CALC benchmark reads them: a Gaussian fitted to each touchdown output
over the runs, its tail beyond the limit, against Table 6's average and limit risks
([docs/a310_benchmark.md](../../docs/a310_benchmark.md) §4; Biannic & Boada-Bauxell 2016).

For an output with sample mean μ and standard deviation σ (at least 100 runs) the risk of
"output > L" is P = 1 − Φ((L − μ)/σ), of "|output| > L" the two tails
1 − Φ((L − μ)/σ) + Φ((−L − μ)/σ); ``margin_decades`` = log₁₀(threshold) − log₁₀(P), positive
when the risk is below the threshold (the benchmark's tie-breaker).  Beside it the count of
runs beyond the limit and its 95 % Clopper–Pearson interval: with n runs a count cannot resolve
risks below about 3/n, which is why the benchmark reads tails.

The outputs are the benchmark's own, of the main gear (:mod:`.gear`, runs.csv's columns in the
benchmark's units): HTP60 (its height 60 m past the threshold), XTP, VZTP (its sink rate relative
to the runway, ft/s), YTP, PHI and SSTP (its ground track's angle to the body axis, deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import norm

from .risk import clopper_pearson

__all__ = ["CALC_RISKS", "CalcRisk", "MIN_RUNS", "TAIL_SIGMAS", "calc_risks", "gaussian_tail", "tail_diagnostics"]

MIN_RUNS = 100  # the benchmark fits its Gaussians to at least 100 runs


@dataclass(frozen=True)
class CalcRisk:
    """One row of the benchmark's Table 6: ``quantity`` (a campaign record's key, in ``unit``)
    beyond ``limit`` (``two_sided``: |quantity| > limit; ``below``: quantity < limit), with its
    average and limit risk thresholds (None where Table 6 has none)."""

    risk: str
    event: str
    quantity: str | None
    limit: float
    two_sided: bool
    threshold_average: float | None
    threshold_limit: float | None
    note: str = ""
    unit: str = ""
    below: bool = False
    lateral: bool = False  # the event concerns the lateral axis (not evaluated on the plane of symmetry)

    def margin(self, values):
        """The distance of ``values`` (floats or an array) inside the limit: negative beyond it."""
        v = np.asarray(values, dtype=float)
        return v - self.limit if self.below else self.limit - (np.abs(v) if self.two_sided else v)

    def tail(self, mean: float, std: float) -> float:
        """The Gaussian reading of the event for N(mean, std²) (:func:`gaussian_tail`)."""
        if self.below:  # P(X < L) is the upper tail of −X beyond −L
            return gaussian_tail(-mean, std, -self.limit, False)
        return gaussian_tail(mean, std, self.limit, self.two_sided)


_GEAR = "the main gear's"
CALC_RISKS = (
    CalcRisk("short landing", "HTP60 < 0", "htp60_m", 0.0, False, 1e-6, 1e-5,
             f"{_GEAR} height 60 m past the threshold", "m", below=True),
    CalcRisk("long landing", "XTP > 915 m", "xtp_m", 915.0, False, 1e-6, 1e-5, f"{_GEAR} touchdown point", "m"),
    CalcRisk("hard landing (average)", "VZTP > 10 ft/s", "vztp_ft_s", 10.0, False, 1e-6, None,
             f"{_GEAR} sink rate relative to the runway", "ft/s"),
    CalcRisk("hard landing (limit)", "VZTP > 12 ft/s", "vztp_ft_s", 12.0, False, None, 1e-5,
             f"{_GEAR} sink rate relative to the runway", "ft/s"),
    CalcRisk("decentred landing", "|YTP| > 15 m", "ytp_m", 15.0, True, 1e-6, 1e-5, f"{_GEAR} lateral deviation",
             "m", lateral=True),
    CalcRisk("steep bank", "|PHI| > 12 deg", "phi_deg", 12.0, True, 1e-8, 1e-7, "", "deg", lateral=True),
    CalcRisk("steep sideslip", "|SSTP| > 14 deg", "sstp_deg", 14.0, True, 1e-6, 1e-5,
             f"{_GEAR} ground track to the body axis", "deg", lateral=True),
)


def gaussian_tail(mean: float, std: float, limit: float, two_sided: bool) -> float:
    """P(X > limit) for X ~ N(mean, std²), or P(|X| > limit) (computed from the log tails: no
    underflow to 0 before 1e-300)."""
    if not (std > 0 and math.isfinite(std)):
        return 0.0 if (abs(mean) if two_sided else mean) <= limit else 1.0
    p = math.exp(norm.logsf((limit - mean) / std))
    if two_sided:
        p += math.exp(norm.logcdf((-limit - mean) / std))
    return min(p, 1.0)


TAIL_SIGMAS = 2.5  # the tail diagnostics count the runs beyond this many standard deviations on the event's side


def tail_diagnostics(values: np.ndarray, risk: CalcRisk) -> dict[str, Any]:
    """Whether the Gaussian reading of ``values`` can be trusted in its tail: D'Agostino and
    Pearson's K² test of normality (its p-value; from 20 runs), the sample skewness, and the runs
    beyond :data:`TAIL_SIGMAS` standard deviations on the event's side(s) against the count a
    Gaussian expects there (more observed than expected: a heavier tail than the reading assumes)."""
    from scipy.stats import normaltest, skew

    v = np.asarray(values, dtype=float)
    out: dict[str, Any] = {"normality_p": None, "skewness": None, "beyond_sigmas": TAIL_SIGMAS,
                           "observed_beyond": None, "expected_beyond": None}
    if v.size < 20 or not np.std(v) > 1e-9 * max(1.0, abs(float(np.mean(v)))):  # (nearly) constant: no shape
        return out
    mu, sd = float(np.mean(v)), float(np.std(v, ddof=1))
    z = (v - mu) / sd
    if risk.two_sided:
        observed, share = int(np.count_nonzero(np.abs(z) > TAIL_SIGMAS)), 2.0 * float(norm.sf(TAIL_SIGMAS))
    else:
        side = z < -TAIL_SIGMAS if risk.below else z > TAIL_SIGMAS
        observed, share = int(np.count_nonzero(side)), float(norm.sf(TAIL_SIGMAS))
    out.update(normality_p=float(normaltest(v).pvalue), skewness=float(skew(v)), observed_beyond=observed,
               expected_beyond=share * v.size)
    return out


def calc_risks(runs: list[dict[str, Any]], *, confidence: float = 0.95,
               step: str = "average") -> list[dict[str, Any]]:
    """results.json's ``calc_risks``: a row per Table 6 risk with ``risk``, ``event``, ``mean``,
    ``std``, ``p_gaussian``, ``threshold_average``, ``threshold_limit``, ``violations``, ``runs``,
    ``clopper_pearson_95``, ``margin_decades``, ``tail`` (:func:`tail_diagnostics`) and ``note``.
    ``step``: "average" (every parameter
    dispersed: the margin against the average threshold, else the limit one) or "limit" (one
    parameter at its extreme: against the limit threshold only).  A run that
    did not touch down counts as a violation of every risk and the Gaussian reading is then not
    given (the tail of a fit to the others would hide it)."""
    if step not in ("average", "limit"):
        raise ValueError(f"calc_risks: step must be 'average' or 'limit', got {step!r}")
    rows = []
    down = [r for r in runs if r.get("status") == "touched down"]
    lost = len(runs) - len(down)
    for c in CALC_RISKS:
        row: dict[str, Any] = {"risk": c.risk, "event": c.event, "mean": None, "std": None, "p_gaussian": None,
                               "threshold_average": c.threshold_average, "threshold_limit": c.threshold_limit,
                               "violations": None, "runs": len(runs), "clopper_pearson_95": None,
                               "margin_decades": None, "note": c.note}
        values = np.array([r.get(c.quantity, math.nan) for r in down], dtype=float) if c.quantity else np.array([])
        values = values[np.isfinite(values)]
        if c.quantity is None or values.size == 0:
            if c.quantity is not None:
                row["note"] = "not evaluated (longitudinal plant)" if not values.size else row["note"]
            rows.append(row)
            continue
        beyond = c.margin(values) < 0
        k = int(np.count_nonzero(beyond)) + lost
        n = values.size + lost
        row.update(violations=k, runs=n, clopper_pearson_95=list(clopper_pearson(k, n, confidence)))
        mu, sd = float(np.mean(values)), float(np.std(values, ddof=1)) if values.size > 1 else 0.0
        row.update(mean=mu, std=sd)
        notes = [c.note] if c.note else []
        if lost:
            notes.append(f"{lost} runs did not touch down: no Gaussian reading")
        elif values.size < MIN_RUNS:
            notes.append(f"{values.size} runs: the benchmark fits its Gaussians to at least {MIN_RUNS}")
        row["tail"] = tail_diagnostics(values, c)
        if not lost:
            p = c.tail(mu, sd)
            row["p_gaussian"] = p
            # a limit campaign is read against the limit risks only (an average-only row has none)
            threshold = (c.threshold_limit if step == "limit" else
                         c.threshold_average if c.threshold_average is not None else c.threshold_limit)
            if threshold is None:
                notes.append("no limit risk in Table 6 for this event")
            else:
                row["margin_decades"] = (math.inf if p == 0 else math.log10(threshold) - math.log10(p))
        row["note"] = "; ".join(notes)
        rows.append(row)
    return rows
