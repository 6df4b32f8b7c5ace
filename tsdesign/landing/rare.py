"""Landing risks far below what counting reaches: the campaign's dispersions as standard normal
variables, a Table 6 event as a limit state, and the estimators of :mod:`.risk` on it
(``tsdesign risk``).

The dispersions of :func:`~.benchmark.draw_runs` map from u ~ N(0, I_d) through their CDFs
(:class:`DispersionSpace`, the one of the landing's settings): a uniform on [a, b] is
a + (b − a) Φ(u_k), a normal N(μ, σ) is μ + σ u_k — under the benchmark's protocol clipped to
Table 5's range, as its draws are (d = 9: the winds, mass, c.g., the runway altitude through the
inverse CDF of its piecewise-uniform law, the ISA deviation, the runway and glide slopes, the LOC
displacement; the start and the approach speed follow as in :func:`~.benchmark.draw_calc`); the
campaign set has d = 8.  The turbulence and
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
from .benchmark import FT_M, KT_M_S, RUNWAY_ALTITUDE_BINS_FT, approach_speed_m_s, fix_limits
from .calc_risk import CALC_RISKS, CalcRisk, calc_risks
from .risk import clopper_pearson, design_point, importance_sampling, subset_simulation

__all__ = ["CALC_DIMENSIONS", "DIMENSIONS", "DispersionSpace", "landing_risk", "limit_state", "params_from_normal",
           "risk_event"]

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


# the benchmark's protocol's dispersions ([CALC] Table 5 with its clipping, as benchmark.draw_calc), in u's order:
# (name, law, a, b, clipping) with law "U" (a, b the bounds), "N" (a, b the mean and standard deviation, clipped
# to the range given) or "R" (the runway altitude's piecewise-uniform law, benchmark.RUNWAY_ALTITUDE_BINS_FT), SI
CALC_DIMENSIONS = (
    ("headwind_m_s", "N", 7.5 * KT_M_S, 7.5 * KT_M_S, (-10.0 * KT_M_S, 30.0 * KT_M_S)),
    ("crosswind_m_s", "N", 0.0, 7.0 * KT_M_S, (-20.0 * KT_M_S, 20.0 * KT_M_S)),
    ("mass_kg", "U", 120e3, 180e3, None),
    ("xcg_percent_mac", "U", 15.0, 41.0, None),
    ("runway_elevation_m", "R", -1000.0 * FT_M, 9200.0 * FT_M, None),
    ("isa_deviation_degC", "U", -69.0, 40.0, None),
    ("runway_slope", "N", 0.0, 0.004, (-0.02, 0.02)),
    ("glide_slope_deg", "N", -3.0, 0.075, (-3.15, -2.85)),
    ("loc_displacement_uA", "N", 0.0, 2.5, (-5.0, 5.0)),
)


def _runway_altitude_m(p: np.ndarray) -> np.ndarray:
    """The inverse CDF of Table 5's piecewise-uniform runway altitude at probabilities p, in m."""
    bins = np.array(RUNWAY_ALTITUDE_BINS_FT)
    prob = bins[:, 2] / bins[:, 2].sum()
    cum = np.concatenate([[0.0], np.cumsum(prob)])
    k = np.clip(np.searchsorted(cum, p, side="right") - 1, 0, len(prob) - 1)
    return (bins[k, 0] + (bins[k, 1] - bins[k, 0]) * np.clip((p - cum[k]) / prob[k], 0.0, 1.0)) * FT_M


class DispersionSpace:
    """A campaign's dispersions as standard normal variables (``tsdesign risk``) and as a box
    (``tsdesign worst-case``): the "campaign" set (:data:`DIMENSIONS`) or the benchmark's protocol
    (:data:`CALC_DIMENSIONS`, the crosswind clipped to ±``crosswind_max_kt``, the start and the
    approach-speed rule of :func:`~.benchmark.draw_calc`), with the parameters ``limits`` fixes
    (:data:`~.benchmark.LIMIT_PARAMETERS`) set in every sample."""

    def __init__(self, dispersions: str = "campaign", *, crosswind_max_kt: float = 20.0,
                 limits: dict[str, float] | None = None):
        if dispersions not in ("campaign", "calc"):
            raise InvalidInput(f"dispersions must be 'campaign' or 'calc', got {dispersions!r}")
        self.dispersions, self.limits = dispersions, dict(limits or {})
        if dispersions == "campaign":
            self.dims = tuple((n, law, a, b, None) for n, law, a, b in DIMENSIONS)
        else:
            cw = crosswind_max_kt * KT_M_S
            self.dims = tuple((n, law, a, b, (-cw, cw) if n == "crosswind_m_s" else clip)
                              for n, law, a, b, clip in CALC_DIMENSIONS)

    @classmethod
    def of(cls, settings) -> DispersionSpace:
        """The space of a landing's settings (LandingSettings: dispersions, crosswind range, limits)."""
        return cls(settings.dispersions, crosswind_max_kt=settings.crosswind_max_kt, limits=dict(settings.limits))

    @property
    def dim(self) -> int:
        return len(self.dims)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(d[0] for d in self.dims)

    @property
    def box(self) -> tuple[tuple[float, float], ...]:
        """Each dimension's range (SI): a uniform's bounds, a normal's clipping range (the
        "campaign" set: Table 5's), the runway altitude's."""
        clip = {"headwind_m_s": (-10.0 * KT_M_S, 30.0 * KT_M_S), "crosswind_m_s": (-20.0 * KT_M_S, 20.0 * KT_M_S),
                "runway_slope": (-0.02, 0.02), "glide_slope_deg": (-3.15, -2.85)}
        return tuple((a, b) if law in ("U", "R") else (c if c is not None else clip[name])
                     for name, law, a, b, c in self.dims)

    def _complete(self, cols: dict[str, np.ndarray], disturbance_seed: int) -> list[dict[str, Any]]:
        n = len(next(iter(cols.values())))
        out = []
        for i in range(n):
            run = {"run": i, **{k: float(v[i]) for k, v in cols.items()}}
            if self.dispersions == "calc":  # benchmark.draw_calc's derived fields
                run["runway_temperature_degC"] = 15.0 + run["isa_deviation_degC"]
                run.update(beam_offset_m=-30.0, lateral_offset_m=20.0)
                run["approach_speed_m_s"] = approach_speed_m_s(run["mass_kg"], run["headwind_m_s"])
            run["disturbance_seed"] = int(disturbance_seed)
            out.append(fix_limits(run, self.limits) if self.limits else run)
        return out

    def from_normal(self, u: np.ndarray, disturbance_seed: int = 0) -> list[dict[str, Any]]:
        """The landing parameters of each row of u (N, dim) (module docstring)."""
        u = np.atleast_2d(np.asarray(u, dtype=float))
        if u.shape[1] != self.dim:
            raise InvalidInput(f"u must have {self.dim} columns (one per dispersion), got {u.shape}")
        cols = {}
        for k, (name, law, a, b, clip) in enumerate(self.dims):
            if law == "U":
                cols[name] = a + (b - a) * norm.cdf(u[:, k])
            elif law == "R":
                cols[name] = _runway_altitude_m(norm.cdf(u[:, k]))
            else:
                v = a + b * u[:, k]
                cols[name] = v if clip is None else np.clip(v, *clip)
        return self._complete(cols, disturbance_seed)

    def from_box(self, x: np.ndarray, disturbance_seed: int = 0) -> list[dict[str, Any]]:
        """The landing parameters of each row of x (N, dim), the dimensions' values themselves (SI)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if x.shape[1] != self.dim:
            raise InvalidInput(f"x must have {self.dim} columns (one per dispersion), got {x.shape}")
        return self._complete({n: x[:, k] for k, n in enumerate(self.names)}, disturbance_seed)


def params_from_normal(u: np.ndarray, disturbance_seed: int = 0, space: DispersionSpace | None = None
                       ) -> list[dict[str, Any]]:
    """The landing parameters of each row of u (N, dim) in ``space`` (None: the "campaign" set's 8)."""
    return (space or DispersionSpace()).from_normal(u, disturbance_seed)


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

    space = DispersionSpace.of(bundle.settings)

    def g(u: np.ndarray) -> np.ndarray:
        params = space.from_normal(u, disturbance_seed)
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
    space = DispersionSpace.of(bundle.settings)
    sus = subset_simulation(g, space.dim, n_per_level=runs_per_level, p0=p0, seed=seed, max_levels=levels)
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
            row["importance"] = importance_sampling(g, space.dim, n=runs_per_level, shift=shift,
                                                    seed=seed + 1).as_dict()
            row["importance"]["design_point"] = space.from_normal(shift[None])[0]
        except InvalidInput as exc:
            row["importance"] = {"method": "importance sampling", "p": None, "note": str(exc)}
    row["landings"] = len(log)
    row["wall_s"] = time.perf_counter() - t0
    last = sus.levels[-1]
    failed = np.unique(last["u"][last["g"] <= 0], axis=0)  # a chain repeats a sample it did not move from
    row["failed_samples"] = space.from_normal(failed[:5], disturbance_seed) if failed.size else []
    row["dispersions"] = space.dispersions
    if gauss["mean"] is not None and gauss["std"]:
        row["gaussian_check"] = risk.tail(gauss["mean"], gauss["std"])
    return row
