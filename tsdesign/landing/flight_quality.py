"""What a flight-control engineer reads off a landing's time histories beside its touchdown values
(docs/margins.md §5): the surfaces' activity above 2 Hz, the time on the actuators' position and
rate limits, the peak normal load factor, and the oscillation of pitch and bank.

* **Activity above 2 Hz** — the share of an actuator position's motion power above
  :data:`HIGH_FREQUENCY_HZ` ([CALC] §1 asks for little activity outside 0–2 Hz): the position
  less its linear trend, Welch's periodogram (Hann windows of :data:`WELCH_WINDOW_S`, half
  overlapping), the power above 2 Hz over the power above 0 Hz.  A surface that does not move
  (power below 1e-18) has share 0.
* **Time on the limits** — the fraction of the samples with the command beyond a position limit,
  and with the rate the lag asks, (sat(δ_c) − δ)/τ, beyond the rate limit (the rate law of
  :class:`~tsdesign.aircraft.actuators.ActuatorSet`).
* **Peak normal load factor** — n_z = cos φ cos θ − (ẇ + p v − q u)/g, the accelerometer's
  (1 in steady level flight), with ẇ by central differences of the recorded w; the benchmark's
  limit is 2 g.
* **Oscillation** — the reversals per minute of the pitch rate q (and the roll rate p) whose swing
  between successive extrema exceeds :data:`REVERSAL_SWING_RAD_S` (1°/s), and the largest swing:
  a sustained pitch or bank oscillation a pilot would disconnect for shows as many large swings.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.signal import welch

__all__ = ["HIGH_FREQUENCY_HZ", "MAX_HIGH_FREQUENCY_SHARE", "MAX_LOAD_FACTOR_G", "REVERSAL_SWING_RAD_S",
           "flight_metrics", "high_frequency_share", "normal_load_factor", "reversals"]

HIGH_FREQUENCY_HZ = 2.0
WELCH_WINDOW_S = 12.8
REVERSAL_SWING_RAD_S = math.radians(1.0)
MAX_HIGH_FREQUENCY_SHARE = 0.05  # the share of a surface's motion power above 2 Hz read as "little activity"
MAX_LOAD_FACTOR_G = 2.0          # [CALC] §1


def high_frequency_share(x: np.ndarray, dt_s: float, above_hz: float = HIGH_FREQUENCY_HZ) -> float:
    """The share of the power of the uniformly sampled signal ``x`` (its linear trend removed) above
    ``above_hz`` (module docstring)."""
    x = np.asarray(x, dtype=float)
    if x.size < 8:
        return 0.0
    n = np.arange(x.size)
    x = x - np.polyval(np.polyfit(n, x, 1), n)
    per = min(x.size, max(8, int(round(WELCH_WINDOW_S / dt_s))))
    f, pxx = welch(x, fs=1.0 / dt_s, window="hann", nperseg=per, noverlap=per // 2, detrend=False)
    total = float(np.sum(pxx[f > 0.0]))
    return 0.0 if total < 1e-18 else float(np.sum(pxx[f > above_hz]) / total)


def reversals(rate: np.ndarray, t: np.ndarray, swing: float = REVERSAL_SWING_RAD_S) -> tuple[float, float]:
    """(reversals per minute, largest swing) of a rate signal: its successive extrema (the
    turning points of the samples) whose difference exceeds ``swing`` count one each."""
    rate, t = np.asarray(rate, dtype=float), np.asarray(t, dtype=float)
    if rate.size < 3 or t[-1] <= t[0]:
        return 0.0, 0.0
    d = np.diff(rate)
    turning = np.flatnonzero(np.sign(d[1:]) * np.sign(d[:-1]) < 0) + 1
    ext = np.concatenate([[rate[0]], rate[turning], [rate[-1]]])
    swings = np.abs(np.diff(ext))
    count = 0
    last = ext[0]
    for v in ext[1:]:  # hysteresis: a reversal is a move of more than ``swing`` from the last counted extremum
        if abs(v - last) > swing:
            count += 1
            last = v
    return float(count / ((t[-1] - t[0]) / 60.0)), float(swings.max(initial=0.0))


def normal_load_factor(res, gravity_m_s2: float) -> np.ndarray:
    """n_z along the recorded landing ``res`` (module docstring): (K,)."""
    names = list(res.state_names)

    def col(k):
        return res.x[:, names.index(k)] if k in names else np.zeros(res.t.size)

    u, v, w, p, q = (col(k) for k in ("u", "v", "w", "p", "q"))
    phi, theta = col("phi"), col("theta")
    wdot = np.gradient(w, res.t)
    return np.cos(phi) * np.cos(theta) - (wdot + p * v - q * u) / gravity_m_s2


def flight_metrics(res, actuators, gravity_m_s2: float) -> dict[str, Any]:
    """The figures of the module docstring for the landing ``res`` (a ClosedLoopResult) flown with
    ``actuators`` (the plant's :class:`~tsdesign.aircraft.actuators.ActuatorSet`)."""
    t = res.t
    if t.size < 3:
        return {"note": "too short to read"}
    dt = float(np.median(np.diff(t)))
    lo, hi = (np.asarray(v, dtype=float) for v in res.limits)
    per_input = {}
    for j, name in enumerate(res.input_names):
        spec = actuators.specs[j]
        pos, cmd = res.u[:, j], res.u_command[:, j]
        at_position = (cmd > hi[..., j]) | (cmd < lo[..., j])
        if spec.time_constant_s > 0:
            asked = (np.clip(cmd, lo[..., j], hi[..., j]) - pos) / spec.time_constant_s
            at_rate = np.abs(asked) > spec.rate_limit
        else:
            at_rate = np.zeros(t.size, dtype=bool)
        per_input[name] = {"power_above_2_hz_share": high_frequency_share(pos, dt),
                           "time_on_position_limit_share": float(np.mean(at_position)),
                           "time_on_rate_limit_share": float(np.mean(at_rate))}
    nz = normal_load_factor(res, gravity_m_s2)
    names = list(res.state_names)
    osc = {}
    for axis, k in (("pitch", "q"), ("bank", "p")):
        if k in names:
            per_min, swing = reversals(res.x[:, names.index(k)], t)
            osc[axis] = {"rate_reversals_per_min": per_min, "largest_swing_deg_s": math.degrees(swing)}
    worst = max(per_input, key=lambda n: per_input[n]["power_above_2_hz_share"])
    return {"inputs": per_input, "peak_load_factor_g": float(np.max(nz)), "least_load_factor_g": float(np.min(nz)),
            "oscillation": osc, "largest_power_above_2_hz": {"input": worst, **per_input[worst]},
            "checks": {"power_above_2_hz_share_at_most": MAX_HIGH_FREQUENCY_SHARE,
                       "load_factor_at_most_g": MAX_LOAD_FACTOR_G,
                       "little_activity_above_2_hz": bool(per_input[worst]["power_above_2_hz_share"]
                                                          <= MAX_HIGH_FREQUENCY_SHARE),
                       "load_factor_within_limit": bool(np.max(nz) <= MAX_LOAD_FACTOR_G)}}
