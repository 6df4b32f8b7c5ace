"""Stability margins of a frozen loop: gain, phase, disk and time-delay margins, loop at a time
and all loops at once, from the loop's frequency response ([docs/margins.md](../../docs/margins.md)).

Convention: L(s) is the loop transfer of a negative-feedback loop broken at one point (the
actuator commands, or the sensor outputs), so the closed loop's sensitivity is S = (I + L)⁻¹.

- Loop at a time, channel j with the others closed: the scalar l_j = 1/S_jj − 1 (the loop seen at
  that one break: 1 + l_j = 1/S_jj).
- Gain margin: at each phase crossover (∠l = −180°) the factor 1/|l| that puts l on −1; the
  margin is the smaller of the upward one (|l| < 1 there) and the downward one (|l| > 1), in dB,
  positive.  Phase margin: 180° + ∠l at each gain crossover (|l| = 1), the smallest.  Delay
  margin: the smallest PM/ω over the gain crossovers (a pure delay τ turns the phase by −ωτ).
- Disk margin (balanced, skew 0; Blight, Dailey & Gangsaas 1994; Seiler, Packard & Gahinet
  2020): α = 1 / max_ω |S − ½| (SISO), 1 / max_ω μ(S − ½I) with a diagonal complex
  perturbation (all loops at once; μ bounded above by its diagonally scaled largest singular
  value, so the α reported is a guaranteed lower bound).  Gain within [(2−α)/(2+α), (2+α)/(2−α)]
  and phase within ±2 arctan(α/2) together, every loop independently.
- All-loop delay margin: the same delay τ in every channel; the loop fails first where an
  eigenvalue λ of L(jω) crosses the unit circle: τ = (π + ∠λ)/ω, the smallest over crossings.

Every figure is computed on a logarithmic frequency grid wide enough for the loop's poles and
zeros and refined at each crossing by interpolation; the tests check them against
python-control (``stability_margins``, ``disk_margins``) on textbook loops.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import InvalidInput

__all__ = ["LoopMargins", "all_loop_delay_margin", "disk_margin", "frequency_grid", "frequency_response",
           "loop_at_a_time", "multiloop_disk_margin", "siso_margins"]


@dataclass(frozen=True)
class LoopMargins:
    """The margins of one break (results.json keys as named; inf where the loop has none)."""

    gain_margin_db: float
    phase_margin_deg: float
    disk_margin_db: float
    disk_margin_deg: float
    delay_margin_s: float
    crossover_rad_s: float | None = None  # the gain crossover that sets the delay margin

    def as_dict(self) -> dict[str, float | None]:
        return asdict(self)


def frequency_grid(A: np.ndarray, points: int = 2000, dt: float | None = None) -> np.ndarray:
    """ω [rad/s], log-spaced from a hundredth of the slowest nonzero pole to a hundred times the
    fastest (at least 1e-3 .. 1e3); with ``dt`` (A of a sampled loop, its poles z) the poles'
    s-plane equivalents |ln z|/dt set the range, which stops just below the Nyquist frequency π/dt."""
    lam = np.linalg.eigvals(np.atleast_2d(A)) if np.size(A) else np.array([1.0])
    if dt is not None:
        lam = np.log(lam.astype(complex)) / dt
    lam = np.abs(lam)
    lam = lam[lam > 1e-9]
    lo = min(1e-3, 0.01 * lam.min()) if lam.size else 1e-3
    hi = max(1e3, 100.0 * lam.max()) if lam.size else 1e3
    if dt is not None:
        hi = (1.0 - 1e-6) * math.pi / dt
        lo = min(lo, 1e-3 * hi)
    return np.logspace(math.log10(lo), math.log10(hi), points)


def frequency_response(A, B, C, D, w: np.ndarray, dt: float | None = None) -> np.ndarray:
    """C (jωI − A)⁻¹ B + D at each ω: (len(w), p, m) complex; through A's eigenvectors when they
    are well conditioned (one decomposition for the whole grid), by a solve per ω otherwise.
    With ``dt`` (a sampled loop) C (zI − A)⁻¹ B + D at z = e^{jω dt}."""
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    w = np.asarray(w, dtype=float)
    s = 1j * w if dt is None else np.exp(1j * w * dt)
    n = A.shape[0]
    if n == 0:
        return np.broadcast_to(D.astype(complex), (w.size, *D.shape)).copy()
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e6:
        CV, W = C @ V, np.linalg.solve(V, B.astype(complex))
        inv = 1.0 / (s[:, None] - lam[None, :])  # (len(w), n)
        return np.einsum("pn,kn,nm->kpm", CV, inv, W, optimize=True) + D
    eye = np.eye(n)
    out = np.empty((w.size, C.shape[0], B.shape[1]), dtype=complex)
    for k, sk in enumerate(s):
        out[k] = C @ np.linalg.solve(sk * eye - A, B) + D
    return out


def _crossings(v: np.ndarray) -> np.ndarray:
    """Indices k where the real sequence v changes sign between k and k+1."""
    s = np.sign(v)
    return np.flatnonzero(s[:-1] * s[1:] < 0)


def _interp(f0: float, f1: float) -> float:
    """The fraction of the way between two grid points (in log ω) where f, linear between its
    values f0 and f1 there, crosses zero."""
    return f0 / (f0 - f1)


def _bisect(f, lo: float, hi: float, steps: int = 40) -> float:
    """The ω in [lo, hi] (bisected in log ω) where f changes sign, f(lo) and f(hi) of opposite signs."""
    flo = f(lo)
    for _ in range(steps):
        mid = math.sqrt(lo * hi)
        fm = f(mid)
        if fm == 0:
            return mid
        if (fm > 0) == (flo > 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return math.sqrt(lo * hi)


def siso_margins(l: np.ndarray, w: np.ndarray, response: Callable[[np.ndarray], np.ndarray] | None = None
                 ) -> LoopMargins:
    """The margins of a SISO loop from its response l(jω) on the grid w (the closed loop
    1/(1 + l) assumed stable: check it first).  ``response(ω) -> l(jω)``, when given, refines
    every crossing by bisection (otherwise: linear interpolation between grid points)."""
    l = np.asarray(l, dtype=complex).ravel()
    mag, ph = np.abs(l), np.unwrap(np.angle(l))
    up, down = math.inf, math.inf
    g = (ph + np.pi) / (2 * np.pi)  # an integer where ∠l = −180° (mod 360°)
    fl = np.floor(g)
    for k in np.flatnonzero(fl[:-1] != fl[1:]):
        level = max(fl[k], fl[k + 1])
        if response is not None:
            ref = ph[k]

            def phase_gap(x, ref=ref, level=level):
                v = complex(response(np.array([x]))[0])
                p = ref + (np.angle(v) - ref + np.pi) % (2 * np.pi) - np.pi  # the branch next to ph[k]
                return (p + np.pi) / (2 * np.pi) - level

            wk = _bisect(phase_gap, w[k], w[k + 1])
            m = abs(complex(response(np.array([wk]))[0]))
        else:
            a = (level - g[k]) / (g[k + 1] - g[k])
            m = math.exp((1 - a) * math.log(mag[k] + 1e-300) + a * math.log(mag[k + 1] + 1e-300))
        if m == 0.0:  # a loop of zero gain there (a signal the law does not read at this point): no limit
            continue
        if m < 1:
            up = min(up, -20 * math.log10(m))
        elif m > 1:
            down = min(down, 20 * math.log10(m))
    pm, dm, wc = math.inf, math.inf, None
    lm = np.log(mag + 1e-300)
    for k in _crossings(lm):
        if response is not None:
            wk = _bisect(lambda x: math.log(abs(complex(response(np.array([x]))[0])) + 1e-300), w[k], w[k + 1])
            v = complex(response(np.array([wk]))[0])
            phase = ph[k] + (np.angle(v) - ph[k] + np.pi) % (2 * np.pi) - np.pi
        else:
            a = _interp(lm[k], lm[k + 1])
            wk = math.exp((1 - a) * math.log(w[k]) + a * math.log(w[k + 1]))
            phase = (1 - a) * ph[k] + a * ph[k + 1]
        p = (phase + np.pi) % (2 * np.pi)  # 180° + ∠l, in [0, 2π)
        pm_k = math.degrees(p if p <= np.pi else p - 2 * np.pi)
        if abs(pm_k) < abs(pm):
            pm = pm_k
        delay = (p / wk) if p > 0 else 0.0  # a delay only lags: the phase left before −180°
        if delay < dm:
            dm, wc = delay, wk
    alpha = disk_margin(1.0 / (1.0 + l))
    dgm, dpm = _disk_gain_phase(alpha)
    return LoopMargins(min(up, down), pm, dgm, dpm, float(dm), wc)


def disk_margin(S: np.ndarray) -> float:
    """α = 1 / max_ω |S − ½| of a SISO sensitivity response S(jω)."""
    peak = float(np.max(np.abs(np.asarray(S) - 0.5)))
    return math.inf if peak == 0 else 1.0 / peak


def _disk_gain_phase(alpha: float) -> tuple[float, float]:
    """(gain margin dB, phase margin deg) of a balanced disk of size α."""
    if alpha >= 2:
        return math.inf, math.degrees(2 * math.atan(alpha / 2))
    return 20 * math.log10((2 + alpha) / (2 - alpha)), math.degrees(2 * math.atan(alpha / 2))


def loop_at_a_time(L: np.ndarray) -> np.ndarray:
    """l_j(jω) = 1/S_jj − 1 for each channel j: (len(w), m) from L (len(w), m, m)."""
    m = L.shape[1]
    if L.shape[2] != m:
        raise InvalidInput(f"a loop transfer is square, got {L.shape[1:]}")
    S = np.linalg.inv(np.eye(m)[None] + L)
    d = np.einsum("kjj->kj", S)
    return 1.0 / d - 1.0


def _mu_upper(M: np.ndarray, iterations: int = 20) -> np.ndarray:
    """Upper bounds on μ(M_k) for a diagonal complex perturbation, M (N, n, n): min over diagonal
    D > 0 of σ̄(D M D⁻¹), D by Osborne's balancing of |M| (exact for diagonal M), and never above
    σ̄(M) itself."""
    N, n = M.shape[0], M.shape[1]
    plain = np.linalg.norm(M, 2, axis=(1, 2))
    if n == 1:
        return np.abs(M[:, 0, 0])
    off = np.abs(M) * (1.0 - np.eye(n))[None]
    d = np.ones((N, n))
    for _ in range(iterations):
        for i in range(n):
            r = np.einsum("kj,kj->k", off[:, i, :], 1.0 / d) * d[:, i]  # row i of D|M|D⁻¹
            c = np.einsum("kj,kj->k", off[:, :, i], d) / d[:, i]  # column i
            ok = (r > 0) & (c > 0)
            d[ok, i] *= np.sqrt(c[ok] / r[ok])
    scaled = np.linalg.norm(d[:, :, None] * M / d[:, None, :], 2, axis=(1, 2))
    return np.minimum(scaled, plain)


def multiloop_disk_margin(L: np.ndarray) -> tuple[float, float, float]:
    """(α, gain margin dB, phase margin deg) for independent simultaneous perturbations of every
    channel: α = 1 / max_ω μ(S − ½I) (μ bounded above: the α is a guaranteed lower bound)."""
    m = L.shape[1]
    eye = np.eye(m)
    S = np.linalg.inv(eye[None] + L)
    peak = float(np.max(_mu_upper(S - 0.5 * eye[None])))
    alpha = math.inf if peak == 0 else 1.0 / peak
    return (alpha, *_disk_gain_phase(alpha))


def all_loop_delay_margin(L: np.ndarray, w: np.ndarray) -> tuple[float, float | None]:
    """(τ, ω): the smallest delay that, the same in every channel, puts an eigenvalue of
    e^{−jωτ} L(jω) on −1; inf when no eigenvalue of L(jω) crosses the unit circle."""
    lam = np.linalg.eigvals(L)  # (len(w), m), unordered: follow each by nearest neighbour
    m = lam.shape[1]
    track = np.empty_like(lam)
    track[0] = lam[0]
    for k in range(1, lam.shape[0]):
        prev, cur = track[k - 1], list(lam[k])
        for j in range(m):
            i = int(np.argmin([abs(c - prev[j]) for c in cur]))
            track[k, j] = cur.pop(i)
    best, wbest = math.inf, None
    for j in range(m):
        lm = np.log(np.abs(track[:, j]) + 1e-300)
        for k in _crossings(lm):
            a = _interp(lm[k], lm[k + 1])
            wk = math.exp((1 - a) * math.log(w[k]) + a * math.log(w[k + 1]))
            z = (1 - a) * track[k, j] + a * track[k + 1, j]
            p = (np.angle(z) + np.pi) % (2 * np.pi)
            if p / wk < best:
                best, wbest = p / wk, wk
    return best, wbest
