"""Seeded Dryden turbulence along an approach (docs/a310_benchmark.md §6).

The low-altitude Dryden model of MIL-F-8785C §3.7.2 (the same spectra as
MIL-HDBK-1797, which writes them with halved v and w scale lengths and
doubled factors), in a frame aligned with the mean wind: u_g along it, v_g
across it (horizontal), w_g vertical.  For an aircraft at airspeed V through
a frozen field (ω = VΩ), with T = L/V:

* u_g: H_u(s) = σ_u √(2T) / (1 + Ts), correlation σ_u² e^{−|τ|/T};
* v_g, w_g: H(s) = σ √T (1 + √3 Ts) / (1 + Ts)²,
  correlation σ² (1 − |τ|/(2T)) e^{−|τ|/T},

both for unit white noise (E η(t)η(t′) = δ(t − t′)), so that the output's
variance is σ².  Low altitude (h in feet, clamped to [10, 1000] ft):
L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2, σ_w = 0.1 W₂₀,
σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4, with W₂₀ the wind speed at
20 ft: 15 kt light, 30 kt moderate, 45 kt severe.

Sampling: each process is discretised exactly over the sample interval
(Φ = e^{A Δt} and the noise covariance Q = ∫₀^Δt e^{As}BBᵀe^{Aᵀs} ds by Van
Loan's block exponential, 1978, IEEE TAC 23(3):395–404), its scale T
taken at the start of each interval along the run's *nominal* path (height
falling at the glide path's rate at the trim airspeed: the field does not
depend on how the aircraft flies it); the state starts stationary.  For a
constant T the samples have exactly the Dryden correlation above (a test
checks it from the recursion's own covariance).  Between samples the field
is linear in time, so an integrator whose steps end on the sample instants
sees a smooth wind within each step.  Turbulence rates (p_g, q_g, r_g) are
not modelled: the benchmark's wind inputs are translational.  A field is the
loop's wind for R runs at once (:class:`Turbulence`: a single run's field is
one row; :meth:`Turbulence.of` stacks runs' fields).

The benchmark's own turbulence ([CALC] §3; intensity ``"calc"``) is simpler:
first-order shaping in time (not through a frozen field), time constants
2.5 s for the along- and across-runway components and 0.125 s for the
vertical one, each of unit variance scaled by σ_u = σ_v = 0.15 |W33| (the
run's mean wind at 33 ft) and σ_w = 0.77 m/s.  The benchmark filters white
noise sampled every 0.05 s with the gain √(2τ/0.05); here the same spectrum is
sampled exactly, x₊ = a x + √(1 − a²) ξ with a = e^{−Δt/τ}
(:func:`gauss_markov`), started stationary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import scipy.linalg

from ..errors import InvalidInput
from .benchmark import FT_M, KT_M_S

__all__ = ["CALC_SIGMA_W_M_S", "CALC_TIME_CONSTANTS_S", "INTENSITIES_W20_M_S", "TURBULENCE_MODELS", "Turbulence",
           "calc_series", "dryden_scales", "dryden_series",
           "dryden_correlation", "gauss_markov", "interpolate_cell", "stack_held", "step_series", "unit_processes",
           "unit_processes_batch"]

# MIL-F-8785C §3.7.2.3: the wind speed at 20 ft of each intensity (0: no turbulence)
INTENSITIES_W20_M_S = {"none": 0.0, "light": 15.0 * KT_M_S, "moderate": 30.0 * KT_M_S, "severe": 45.0 * KT_M_S}
# LandingSettings.turbulence: a Dryden intensity, or the benchmark's own model (module docstring)
TURBULENCE_MODELS = (*INTENSITIES_W20_M_S, "calc")
CALC_TIME_CONSTANTS_S = (2.5, 2.5, 0.125)  # [CALC] §3: along, across, vertical
CALC_HORIZONTAL_FACTOR = 0.15               # σ_u = σ_v = 0.15 |W33|
CALC_SIGMA_W_M_S = 0.77


def calc_series(mean33_ned_m_s, *, seed: int, duration_s: float, dt_s: float) -> np.ndarray:
    """The benchmark's turbulence (module docstring), samples (K + 1, 3) NED m/s every ``dt_s``
    from the stream ``seed``, for the run's 33-ft mean wind ``mean33_ned_m_s``."""
    K = math.ceil(duration_s / dt_s - 1e-9)
    w = np.asarray(mean33_ned_m_s, dtype=float)
    sigma = (CALC_HORIZONTAL_FACTOR * math.hypot(w[0], w[1]),) * 2 + (CALC_SIGMA_W_M_S,)
    xi = np.random.default_rng(seed).standard_normal((3, K + 1))
    return np.stack([sd * gauss_markov(np.full(K, math.exp(-dt_s / tau)), e)
                     for sd, tau, e in zip(sigma, CALC_TIME_CONSTANTS_S, xi, strict=True)], axis=1)


def step_series(steps, *, duration_s: float, dt_s: float) -> np.ndarray:
    """Deterministic wind steps as samples (K + 1, 3) NED m/s every ``dt_s`` (the field's grid):
    ``steps`` is a sequence of (t_s, north, east, down), each a change of the wind that stays;
    sample k holds the sum of the steps with t_s <= (k − 1)·dt_s, so that, the field being linear
    between samples, a step at t_s is completed over the one interval that starts at t_s (the
    benchmark's fixed-step ode1 at 0.05 s first sees it at the step after t_s) and the wind is
    exactly the pre-step one up to t_s."""
    K = math.ceil(duration_s / dt_s - 1e-9)
    out = np.zeros((K + 1, 3))
    k = np.arange(K + 1)
    for t_s, *dw in steps:
        out[(k - 1) * dt_s >= t_s - 1e-9 * dt_s] += np.asarray(dw, dtype=float)
    return out


_H_FT = (10.0, 1000.0)  # the low-altitude model's range of heights, ft


def dryden_scales(height_m, w20_m_s: float) -> tuple[np.ndarray, ...]:
    """(L_u, L_v, L_w) [m] and (σ_u, σ_v, σ_w) [m/s] of the low-altitude model at
    ``height_m`` (floats or arrays; clamped to 10–1000 ft; module docstring)."""
    h_ft = np.clip(np.asarray(height_m, dtype=float) / FT_M, *_H_FT)
    k = 0.177 + 0.000823 * h_ft
    L_w = h_ft * FT_M
    L_u = L_w / k**1.2
    s_w = 0.1 * w20_m_s + 0.0 * h_ft
    s_u = s_w / k**0.4
    return L_u, L_u, L_w, s_u, s_u, s_w


def dryden_correlation(tau_s, T_s: float, component: str) -> np.ndarray:
    """The unit-variance Dryden correlation at lag τ for T = L/V: e^{−|τ|/T} for "u",
    (1 − |τ|/(2T)) e^{−|τ|/T} for "v" and "w"."""
    a = np.abs(np.asarray(tau_s, dtype=float)) / T_s
    return np.exp(-a) if component == "u" else (1.0 - 0.5 * a) * np.exp(-a)


def _second_order(T: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A (K, 2, 2), B (K, 2), C (K, 2) of √T(1 + √3Ts)/(1 + Ts)²: x₁' = x₂,
    x₂' = (η − x₁ − 2T x₂)/T², y = √T (x₁ + √3 T x₂)."""
    K = T.size
    A = np.zeros((K, 2, 2))
    A[:, 0, 1] = 1.0
    A[:, 1, 0] = -1.0 / T**2
    A[:, 1, 1] = -2.0 / T
    B = np.zeros((K, 2))
    B[:, 1] = 1.0 / T**2
    return A, B, _output_map(T)


def _output_map(T: np.ndarray) -> np.ndarray:
    """C (K, 2) of :func:`_second_order`, y = √T (x₁ + √3 T x₂) (the series need only it)."""
    return np.sqrt(T)[:, None] * np.stack([np.ones_like(T), math.sqrt(3.0) * T], axis=1)


def _discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Φ = e^{AΔt} and Q = ∫₀^Δt e^{As}BBᵀe^{Aᵀs} ds of every (A_k, B_k), by Van Loan's
    exponential of [[−A, BBᵀ], [0, Aᵀ]]Δt: its lower-right block is Φᵀ, Q = Φ·(upper right).
    (The reference for :func:`_discretise_dryden`, which the series use.)"""
    K, n, _ = A.shape
    M = np.zeros((K, 2 * n, 2 * n))
    M[:, :n, :n] = -A
    M[:, :n, n:] = B[:, :, None] * B[:, None, :]
    M[:, n:, n:] = np.transpose(A, (0, 2, 1))
    E = scipy.linalg.expm(M * dt)
    Phi = np.transpose(E[:, n:, n:], (0, 2, 1))
    Q = Phi @ E[:, :n, n:]
    return Phi, 0.5 * (Q + np.transpose(Q, (0, 2, 1)))


def _discretise_dryden(T: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Φ and Q of :func:`_second_order` in closed form.  A has the double eigenvalue −1/T
    and N = A + I/T is nilpotent, so e^{As} = e^{−s/T}(I + Ns) and
    e^{As}B = e^{−s/T}(s/T², 1/T² − s/T³); with I_j = ∫₀^Δt s^j e^{−2s/T} ds,
    Q₁₁ = I₂/T⁴, Q₁₂ = I₁/T⁴ − I₂/T⁵, Q₂₂ = I₀/T⁴ − 2I₁/T⁵ + I₂/T⁶."""
    T = np.asarray(T, dtype=float)
    e = np.exp(-dt / T)
    Phi = np.empty(T.shape + (2, 2))
    Phi[..., 0, 0] = e * (1.0 + dt / T)
    Phi[..., 0, 1] = e * dt
    Phi[..., 1, 0] = -e * dt / T**2
    Phi[..., 1, 1] = e * (1.0 - dt / T)
    b = 2.0 / T
    x = b * dt
    ex = np.exp(-x)
    i0 = -np.expm1(-x) / b
    i1 = (1.0 - ex * (1.0 + x)) / b**2
    i2 = (2.0 - ex * (2.0 + 2.0 * x + x * x)) / b**3
    Q = np.empty_like(Phi)
    T4, T5 = T**4, T**5  # each power once (the same numbers as written out three and two times)
    Q[..., 0, 0] = i2 / T4
    Q[..., 0, 1] = Q[..., 1, 0] = i1 / T4 - i2 / T5
    Q[..., 1, 1] = i0 / T4 - 2.0 * i1 / T5 + i2 / T**6
    return Phi, Q


def _chol2(Q: np.ndarray) -> np.ndarray:
    """Lower Cholesky factors of 2×2 covariances (K, 2, 2), clipped at 0 against round-off."""
    L = np.zeros_like(Q)
    a = np.sqrt(np.maximum(Q[:, 0, 0], 0.0))
    L[:, 0, 0] = a
    L[:, 1, 0] = np.where(a > 0, Q[:, 1, 0] / np.where(a > 0, a, 1.0), 0.0)
    L[:, 1, 1] = np.sqrt(np.maximum(Q[:, 1, 1] - L[:, 1, 0] ** 2, 0.0))
    return L


def gauss_markov(a: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """The unit-variance first-order Gauss–Markov samples x₀ = ξ₀,
    x_{k+1} = a_k x_k + √(1 − a_k²) ξ_{k+1} (a (K,), ξ (K + 1,) standard normal): with
    a = e^{−Δt/T} the exact samples of 1/(1 + Ts) white noise scaled to unit variance.
    a (K, R) and ξ (K + 1, R): R independent series (a batch's runs), each the same
    numbers as alone (one series runs compiled, :func:`_gauss_markov_series`: the same two
    products and one sum per sample as the batch's rows)."""
    a, xi = np.asarray(a, dtype=float), np.asarray(xi, dtype=float)
    b = np.sqrt(1.0 - a * a)
    if a.ndim == 1:
        out = np.empty(a.size + 1)
        _gauss_markov_series(np.ascontiguousarray(a), np.ascontiguousarray(b), np.ascontiguousarray(xi), out)
        return out
    av, bv, e = np.ascontiguousarray(a), np.ascontiguousarray(b), np.ascontiguousarray(xi)  # one row per step
    x = e[0]
    out = [x]
    for k in range(len(av)):
        x = av[k] * x + bv[k] * e[k + 1]
        out.append(x)
    return np.array(out)


@numba.njit(cache=True)
def _gauss_markov_series(a, b, e, out):
    """:func:`gauss_markov`'s recursion of one series into ``out`` (K + 1,) (a campaign draws
    five per run: as a Python loop it was a tenth of a protocol batch's time)."""
    x = e[0]
    out[0] = x
    for k in range(a.size):
        x = a[k] * x + b[k] * e[k + 1]
        out[k + 1] = x


def unit_processes(T: np.ndarray, dt: float, rng: np.random.Generator) -> np.ndarray:
    """Samples (K + 1, 3) of the three unit-variance Dryden processes (u, v, w) whose
    scales T (K + 1, 3) [s] hold over each sample interval (module docstring)."""
    return unit_processes_batch([T], dt, [rng])[0]


def unit_processes_batch(T_runs: list[np.ndarray], dt: float, rngs: list[np.random.Generator]) -> list[np.ndarray]:
    """:func:`unit_processes` of several runs, run i from its scales ``T_runs[i]`` (K_i + 1, 3)
    and its own stream ``rngs[i]``: the recursions step every run at once (arrays of shape
    (runs,) per sample, each run held after its last sample), with the same floating-point
    operations in the same order per run as alone, so a run's samples do not depend on the
    runs beside it (tests/test_turbulence.py).  A campaign's batch draws its fields so (a
    Python loop per run had cost ~25 ms of set-up per landing)."""
    Ts = [np.asarray(T, dtype=float) for T in T_runs]
    Ks = [T.shape[0] - 1 for T in Ts]
    R, K = len(Ts), max(Ks)
    Tp = stack_held(Ts)  # (R, K + 1, 3)
    xi = np.zeros((R, K + 1, 5))  # per sample: u, then two per second-order process
    for i, (rng, k) in enumerate(zip(rngs, Ks, strict=True)):
        xi[i, :k + 1] = rng.standard_normal((k + 1, 5))
    e = np.ascontiguousarray(xi.transpose(1, 2, 0))  # (K + 1, 5, R): one sample of every run contiguous
    out = np.empty((R, K + 1, 3))
    out[:, :, 0] = gauss_markov(np.exp(-dt / Tp[:, :-1, 0]).T, e[:, 0]).T  # u, every run at once
    for j, c0 in ((1, 1), (2, 3)):
        C = _output_map(Tp[:, :, j].reshape(-1)).reshape(R, K + 1, 2)
        Phi, Q = _discretise_dryden(Tp[:, :-1, j].reshape(-1), dt)
        ph = np.ascontiguousarray(Phi.reshape(R, K, 4).transpose(1, 2, 0))  # (K, 4, R)
        lo = np.ascontiguousarray(_chol2(Q).reshape(R, K, 4).transpose(1, 2, 0))
        # the stationary covariance at the start, A P + P Aᵀ + BBᵀ = 0: P = diag(1/(4T), 1/(4T³))
        # (each run's scalars as numpy scalars, as one run alone computes them)
        s1 = np.array([xi[i, 0, c0] / (2.0 * Tp[i, 0, j] ** 0.5) for i in range(R)])
        s2 = np.array([xi[i, 0, c0 + 1] / (2.0 * Tp[i, 0, j] ** 1.5) for i in range(R)])
        S1, S2 = [s1], [s2]
        for k in range(K):
            p, q, n1, n2 = ph[k], lo[k], e[k + 1, c0], e[k + 1, c0 + 1]
            s1, s2 = p[0] * s1 + p[1] * s2 + q[0] * n1, p[2] * s1 + p[3] * s2 + q[2] * n1 + q[3] * n2
            S1.append(s1)
            S2.append(s2)
        out[:, :, j] = C[:, :, 0] * np.array(S1).T + C[:, :, 1] * np.array(S2).T
    return [out[i, :k + 1] for i, k in enumerate(Ks)]


def dryden_series(rng: np.random.Generator, *, duration_s: float, dt_s: float, airspeed_m_s: float,
                  height_m: np.ndarray, w20_m_s: float) -> np.ndarray:
    """Turbulence velocities (K + 1, 3) [m/s] in the mean-wind frame (u along the mean
    wind, v across it, w down) at t_k = k·dt_s, k = 0 … ceil(duration/dt), for heights
    ``height_m`` (K + 1,) along the path (module docstring)."""
    K = math.ceil(duration_s / dt_s - 1e-9)
    h = np.asarray(height_m, dtype=float)
    if h.shape != (K + 1,):
        raise InvalidInput(f"dryden_series: height_m must have {K + 1} samples (one per t_k), got {h.shape}")
    T, sigma = _scales_along(h, w20_m_s, airspeed_m_s)
    return unit_processes(T, dt_s, rng) * sigma


def _scales_along(height_m: np.ndarray, w20_m_s: float, airspeed_m_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(T = L/V, σ), each (K + 1, 3) for u, v, w, at the heights of a path flown at ``airspeed_m_s``."""
    L_u, L_v, L_w, s_u, s_v, s_w = dryden_scales(height_m, w20_m_s)
    return np.stack([L_u, L_v, L_w], axis=1) / airspeed_m_s, np.stack([s_u, s_v, s_w], axis=1)


def stack_held(series: list[np.ndarray]) -> np.ndarray:
    """Runs' sample series (K_i + 1, ...) stacked to (R, max K + 1, ...), each held at its last sample."""
    n = max(a.shape[0] for a in series)
    return np.stack([np.concatenate([a, np.repeat(a[-1:], n - a.shape[0], axis=0)]) for a in series])


def interpolate_cell(t: np.ndarray, dt: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample index k and weight a of t in [t_k, t_{k+1}] of n ≥ 2 samples (held after the last)."""
    s = np.minimum(np.maximum(t / dt, 0.0), n - 1.0)  # np.clip's values, without its dispatch cost
    k = np.minimum(np.floor(s + 1e-9).astype(int), n - 2)
    return k, np.minimum(np.maximum(s - k, 0.0), 1.0)


@dataclass(frozen=True)
class Turbulence:
    """The winds of R runs: each run's mean (NED, m/s) plus its Dryden turbulence sampled
    every ``dt_s`` (one series of ``samples`` per run, NED m/s, held after each series'
    last sample), linear between samples: ``wind(t (R,)) -> (R, 3)`` — or the components
    ``columns`` the plant takes ((0, 2): north and down for the plane of symmetry; None: all
    three).  ``rows`` (R,): which series of ``samples`` each run reads (None: run i reads
    series i).  ``take`` only re-indexes ``rows`` and shares ``samples``: the loop's
    Jacobians take subsets and tiled copies of the runs many times per landing, and copying
    every series each time cost ~1 ms."""

    mean_ned_m_s: np.ndarray  # (R, 3)
    samples: np.ndarray       # (S, K + 1, 3)
    dt_s: float
    columns: tuple[int, ...] | None = None
    rows: np.ndarray | None = None  # (R,) int: run i's series in samples

    time_varying = True

    @classmethod
    def along_approach(cls, mean_ned_m_s, *, intensity: str, seed: int, duration_s: float, dt_s: float,
                       airspeed_m_s: float, start_height_m: float, sink_rate_m_s: float,
                       floor_height_m: float, steps=()) -> Turbulence:
        """The field of one run: ``intensity`` one of :data:`INTENSITIES_W20_M_S`, its own
        stream ``seed``, heights falling from ``start_height_m`` at ``sink_rate_m_s`` to
        ``floor_height_m`` (the nominal path, module docstring); u_g along the mean
        wind's horizontal direction (the runway axis, north, in still air); ``steps``: deterministic
        wind steps added (:func:`step_series`)."""
        return cls.along_approaches([dict(mean_ned_m_s=mean_ned_m_s, intensity=intensity, seed=seed,
                                          duration_s=duration_s, dt_s=dt_s, airspeed_m_s=airspeed_m_s,
                                          start_height_m=start_height_m, sink_rate_m_s=sink_rate_m_s,
                                          floor_height_m=floor_height_m, steps=steps)])[0]

    @classmethod
    def along_approaches(cls, runs: list[dict]) -> list[Turbulence]:
        """:meth:`along_approach` of several runs (its keywords, one dict per run), their
        Dryden recursions stepped together (:func:`unit_processes_batch`): each run's field
        is the one it gets alone.  A dict's optional ``steps`` adds deterministic wind steps
        (:func:`step_series`) to its run's field."""
        plans, todo = [], []
        steps_of: dict[int, np.ndarray] = {}  # the runs' deterministic steps (key "steps": step_series')
        for r in runs:
            intensity, duration_s, dt_s = r["intensity"], r["duration_s"], r["dt_s"]
            if intensity not in TURBULENCE_MODELS:
                raise InvalidInput(f"turbulence intensity must be one of {TURBULENCE_MODELS}, got {intensity!r}")
            if not (duration_s > 0 and dt_s > 0):
                raise InvalidInput(f"turbulence: duration_s and dt_s must be > 0, got {duration_s!r}, {dt_s!r}")
            mean = np.asarray(r["mean_ned_m_s"], dtype=float)
            K = math.ceil(duration_s / dt_s - 1e-9)
            if r.get("steps"):
                steps_of[len(plans)] = step_series(r["steps"], duration_s=duration_s, dt_s=dt_s)
            if intensity == "none":
                plans.append((mean, np.zeros((K + 1, 3)), dt_s))
                continue
            if intensity == "calc":
                plans.append((mean, calc_series(mean, seed=int(r["seed"]), duration_s=duration_s, dt_s=dt_s), dt_s))
                continue
            t = np.arange(K + 1) * dt_s
            h = np.maximum(r["start_height_m"] - r["sink_rate_m_s"] * t, r["floor_height_m"])
            T, sigma = _scales_along(h, INTENSITIES_W20_M_S[intensity], r["airspeed_m_s"])
            todo.append((len(plans), T, sigma, int(r["seed"])))
            plans.append((mean, None, dt_s))
        by_dt: dict[float, list] = {}
        for item, r in ((item, runs[item[0]]) for item in todo):
            by_dt.setdefault(r["dt_s"], []).append(item)
        for dt_s, items in by_dt.items():
            units = unit_processes_batch([T for _, T, _, _ in items], dt_s,
                                         [np.random.default_rng(seed) for *_, seed in items])
            for (i, _, scale, _), unit in zip(items, units, strict=True):
                mean = plans[i][0]
                g = unit * scale
                chi = math.atan2(mean[1], mean[0]) if math.hypot(mean[0], mean[1]) > 0.1 else 0.0
                c, s = math.cos(chi), math.sin(chi)
                plans[i] = (mean, np.stack([c * g[:, 0] - s * g[:, 1], s * g[:, 0] + c * g[:, 1], g[:, 2]], axis=1),
                            dt_s)
        return [cls(mean[None], (samples + steps_of[i] if i in steps_of else samples)[None], dt_s)
                for i, (mean, samples, dt_s) in enumerate(plans)]

    @classmethod
    def of(cls, fields: list[Turbulence], columns: tuple[int, ...] | None = None) -> Turbulence:
        """The fields of several runs (each its own series) as one, taking ``columns``."""
        dts = {f.dt_s for f in fields}
        if len(dts) != 1:
            raise InvalidInput(f"Turbulence.of: every run's samples must share one interval, got {sorted(dts)}")
        series = [f.samples[i] for f in fields for i in f.series()]
        return cls(np.concatenate([f.mean_ned_m_s for f in fields]), stack_held(series), dts.pop(), columns)

    def with_columns(self, columns: tuple[int, ...] | None) -> Turbulence:
        """The same field, giving the components ``columns``."""
        return Turbulence(self.mean_ned_m_s, self.samples, self.dt_s, columns, self.rows)

    @property
    def runs(self) -> int:
        return self.mean_ned_m_s.shape[0]

    def series(self) -> np.ndarray:
        """(R,) int: the series of ``samples`` each run reads (the compiled landing loop's packing)."""
        return np.arange(self.samples.shape[0]) if self.rows is None else self.rows

    def take(self, idx: np.ndarray) -> Turbulence:
        idx = np.asarray(idx)
        return Turbulence(self.mean_ned_m_s[idx], self.samples, self.dt_s, self.columns, self.series()[idx])

    def __call__(self, t: np.ndarray) -> np.ndarray:
        k, a = interpolate_cell(np.asarray(t, dtype=float), self.dt_s, self.samples.shape[1])
        rows = self.series()
        w = self.mean_ned_m_s + (1.0 - a)[:, None] * self.samples[rows, k] + a[:, None] * self.samples[rows, k + 1]
        return w if self.columns is None else w[:, list(self.columns)]

    def rate(self, t: np.ndarray) -> np.ndarray:
        """dw/dt (R, k) at t (R,), m/s²: the slope of each run's cell [t_k, t_k+1) that
        starts at or before t (the cell a step from t integrates over when the steps end on
        the sample instants); zero once the field is held after its last sample."""
        t = np.asarray(t, dtype=float)
        n = self.samples.shape[1]
        k, _ = interpolate_cell(t, self.dt_s, n)
        rows = self.series()
        inside = (t / self.dt_s < n - 1.0 - 1e-9)[:, None]
        d = np.where(inside, (self.samples[rows, k + 1] - self.samples[rows, k]) / self.dt_s, 0.0)
        return d if self.columns is None else d[:, list(self.columns)]
