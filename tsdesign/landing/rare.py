"""Landing risks far below what counting reaches: the campaign's dispersions as standard normal
variables, a Table 6 event as a limit state, and the estimators of :mod:`.risk` on it
(``tsdesign risk``).

The dispersions of :func:`~.benchmark.draw_runs` map from u ~ N(0, I₈) through their CDFs:
a uniform on [a, b] is a + (b − a) Φ(u_k), a normal N(μ, σ) is μ + σ u_k.  The turbulence and
ILS noise are held: every sample flies the same disturbance seed (the estimate is the risk given
that realisation; ``disturbance_seed`` names it), so that the limit state is a function of u
alone, as the Markov chains of subset simulation need.

The limit state of a risk "quantity > L" is g = L − quantity, of "|quantity| > L" it is
g = L − |quantity|; a landing that does not touch down (or whose integration does not converge)
fails (g = −∞).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from scipy.stats import norm

from ..errors import InvalidInput
from .benchmark import KT_M_S
from .calc_risk import CALC_RISKS, CalcRisk, calc_risks
from .risk import clopper_pearson, design_point, importance_sampling, subset_simulation

__all__ = ["DIMENSIONS", "landing_risk", "limit_state", "params_from_normal", "risk_event"]

# the dispersed parameters, in the order of u's components: (name, law, a, b) with law "U" (a, b the
# bounds) or "N" (a, b the mean and standard deviation), SI
DIMENSIONS = (
    ("mass_kg", "U", 120e3, 180e3),
    ("xcg_percent_mac", "U", 15.0, 41.0),
    ("headwind_m_s", "N", 7.5 * KT_M_S, 7.5 * KT_M_S),
    ("crosswind_m_s", "N", 0.0, 7.0 * KT_M_S),
    ("runway_temperature_degC", "U", 15.0 - 69.0, 15.0 + 40.0),
    ("runway_slope", "N", 0.0, 0.004),
    ("glide_slope_deg", "N", -3.0, 0.075),
    ("beam_offset_m", "U", -30.0, 30.0),
)


def params_from_normal(u: np.ndarray, disturbance_seed: int = 0) -> list[dict[str, Any]]:
    """The landing parameters of each row of u (N, 8) (module docstring)."""
    u = np.atleast_2d(np.asarray(u, dtype=float))
    if u.shape[1] != len(DIMENSIONS):
        raise InvalidInput(f"u must have {len(DIMENSIONS)} columns (one per dispersion), got {u.shape}")
    cols = {}
    for k, (name, law, a, b) in enumerate(DIMENSIONS):
        cols[name] = a + (b - a) * norm.cdf(u[:, k]) if law == "U" else a + b * u[:, k]
    return [{"run": i, **{n: float(cols[n][i]) for n in cols}, "disturbance_seed": int(disturbance_seed)}
            for i in range(u.shape[0])]


def risk_event(name: str) -> CalcRisk:
    """The Table 6 risk ``name`` (:data:`~.calc_risk.CALC_RISKS`)."""
    for c in CALC_RISKS:
        if c.risk == name:
            return c
    raise InvalidInput(f"no risk {name!r}; Table 6's are {[c.risk for c in CALC_RISKS]}")


def _fly(bundle, params: list[dict[str, Any]]) -> list[dict[str, Any]]:
    from .flight import fly_landings

    return fly_landings(bundle, params)


def limit_state(bundle, risk: CalcRisk, *, disturbance_seed: int = 0, workers: int = 1, log: list | None = None):
    """g(u) of ``risk`` for the landing ``bundle`` (module docstring): each call flies its rows as
    batches (split over ``workers`` processes); every record is appended to ``log``."""
    from ..parallel import map_tasks

    if risk.quantity is None:
        raise InvalidInput(f"risk {risk.risk!r} is not evaluated by tsdesign's landing ({risk.note})")

    def g(u: np.ndarray) -> np.ndarray:
        params = params_from_normal(u, disturbance_seed)
        chunks = max(1, min(workers, len(params)))
        size = math.ceil(len(params) / chunks)
        parts = [params[i:i + size] for i in range(0, len(params), size)]
        recs = [r for part in map_tasks(_fly, [(bundle, p) for p in parts], workers=chunks) for r in part]
        out = np.empty(len(recs))
        for i, r in enumerate(recs):
            q = r.get(risk.quantity)
            landed = r.get("status") == "touched down" and r.get("converged", True) and q is not None
            if not landed or not math.isfinite(q):
                out[i] = -math.inf
            else:
                out[i] = float(risk.margin(q))
        if log is not None:
            log.extend(recs)
        return out

    return g


def landing_risk(bundle, risk: CalcRisk, *, method: str = "subset", target_p: float = 1e-6,
                 runs_per_level: int = 1000, seed: int = 0, workers: int = 1, disturbance_seed: int = 0
                 ) -> dict[str, Any]:
    """One row of ``tsdesign risk``: the event's probability by subset simulation (and, with
    ``method`` "importance" or "both", importance sampling centred at the design point subset
    simulation found), beside the Gaussian tail and the Clopper–Pearson interval of the level-0
    samples (a direct campaign of ``runs_per_level`` landings over the dispersions)."""
    if method not in ("subset", "importance", "both"):
        raise InvalidInput(f"--method must be 'subset', 'importance' or 'both', got {method!r}")
    if not (isinstance(target_p, float) and 0 < target_p < 0.5):
        raise InvalidInput(f"--target-p must be a probability in (0, 0.5), got {target_p!r}")
    t0 = time.perf_counter()
    log: list[dict[str, Any]] = []
    g = limit_state(bundle, risk, disturbance_seed=disturbance_seed, workers=workers, log=log)
    p0 = 0.1
    levels = max(1, math.ceil(math.log(target_p) / math.log(p0)))
    sus = subset_simulation(g, len(DIMENSIONS), n_per_level=runs_per_level, p0=p0, seed=seed, max_levels=levels)
    direct = log[:runs_per_level]
    gauss = next(x for x in calc_risks(direct) if x["risk"] == risk.risk)
    down = [r for r in direct if r.get("status") == "touched down"]
    k = int(np.count_nonzero(sus.levels[0]["g"] <= 0))
    row: dict[str, Any] = {
        "risk": risk.risk, "event": risk.event, "quantity": risk.quantity,
        "threshold_average": risk.threshold_average, "threshold_limit": risk.threshold_limit,
        "direct_runs": runs_per_level, "direct_violations": k,
        "clopper_pearson_95": list(clopper_pearson(k, runs_per_level)),
        "p_gaussian": gauss["p_gaussian"] if down else None,
        "subset": sus.as_dict(), "importance": None, "disturbance_seed": disturbance_seed,
        "note": risk.note,
    }
    if method in ("importance", "both"):
        try:
            shift = design_point(sus)
            row["importance"] = importance_sampling(g, len(DIMENSIONS), n=runs_per_level, shift=shift,
                                                    seed=seed + 1).as_dict()
            row["importance"]["design_point"] = params_from_normal(shift[None])[0]
        except InvalidInput as exc:
            row["importance"] = {"method": "importance sampling", "p": None, "note": str(exc)}
    row["landings"] = len(log)
    row["wall_s"] = time.perf_counter() - t0
    last = sus.levels[-1]
    failed = np.unique(last["u"][last["g"] <= 0], axis=0)  # a chain repeats a sample it did not move from
    row["failed_samples"] = params_from_normal(failed[:5], disturbance_seed) if failed.size else []
    if gauss["mean"] is not None and gauss["std"]:
        row["gaussian_check"] = risk.tail(gauss["mean"], gauss["std"])
    return row
