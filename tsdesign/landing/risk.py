"""Violation probabilities of a campaign with exact (Clopper–Pearson) intervals.

Clopper & Pearson (1934), Biometrika 26(4):404–413: for k violations in n
runs the two-sided interval at level 1 − α is
[B(α/2; k, n − k + 1), B(1 − α/2; k + 1, n − k)] with B the beta quantile
(0 and 1 at the ends k = 0, k = n).
"""

from __future__ import annotations

from typing import Any

from scipy.stats import beta

from ..errors import InvalidInput
from .benchmark import REQUIREMENTS

__all__ = ["clopper_pearson", "violation_table"]


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The exact two-sided interval of a binomial proportion k/n."""
    if not (isinstance(n, int) and n >= 1 and isinstance(k, int) and 0 <= k <= n):
        raise InvalidInput(f"clopper_pearson needs integers 0 <= k <= n, n >= 1; got k={k!r}, n={n!r}")
    if not 0 < confidence < 1:
        raise InvalidInput(f"confidence must be in (0, 1), got {confidence}")
    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def violation_table(runs: list[dict[str, Any]], confidence: float = 0.95) -> list[dict[str, Any]]:
    """Per requirement: runs evaluated, violations, the estimate k/n and its
    interval; a run that did not touch down violates every evaluated
    requirement; lateral requirements of a longitudinal plant are 'not evaluated'."""
    out = []
    for req in REQUIREMENTS:
        verdicts = [r["verdicts"][req.name] for r in runs]
        evaluated = [v for v in verdicts if v is not None]
        if not evaluated:
            out.append({"requirement": req.name, "evaluated": 0, "violations": None, "probability": None,
                        "interval": None, "note": "not evaluated (longitudinal plant)"})
            continue
        k = sum(1 for v in evaluated if not v)
        n = len(evaluated)
        out.append({"requirement": req.name, "evaluated": n, "violations": k, "probability": k / n,
                     "interval": clopper_pearson(k, n, confidence), "note": ""})
    return out
