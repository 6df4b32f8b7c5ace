"""Reference shaping: steps and rate-limited ramps per channel, in sequence.

A manoeuvre is a list of commands ``(t_s, channel, target, rate)``: at
``t_s`` the reference of ``channel`` starts moving from its current value to
``target`` at ``rate`` (units/s; ``inf`` for a step).  A later command on the
same channel starts from wherever the ramp has got to.  This covers the
paper's Figure 2 manoeuvres (speed and altitude changes with ramps) and
descent-rate limits (a ramp on h at the limiting rate).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput

__all__ = ["Command", "RampSequence", "StateReference", "one_minus_cosine_gust", "wind_step"]


class StateReference(ABC):
    """A reference that depends on the plant state as well as on time
    (guidance: a glide path is an altitude as a function of the distance to
    the runway).  ``closed_loop`` calls ``r(t, x)`` with the plant state x."""

    @abstractmethod
    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """The reference (SI units of the tracked outputs) at time t and plant state x."""


@dataclass(frozen=True)
class Command:
    t_s: float
    channel: int
    target: float
    rate: float = math.inf


class RampSequence:
    """r(t) from initial values and :class:`Command` s (piecewise linear)."""

    def __init__(self, initial: Sequence[float], commands: Sequence[Command | tuple], *,
                 channel_names: Sequence[str] | None = None) -> None:
        self.initial = np.asarray(initial, dtype=float).ravel()
        n = self.initial.size
        cmds = [c if isinstance(c, Command) else Command(*c) for c in commands]
        for k, c in enumerate(cmds):
            if not 0 <= c.channel < n:
                raise InvalidInput(f"command {k}: channel must be in [0, {n - 1}], got {c.channel}")
            if not (c.rate > 0):
                raise InvalidInput(f"command {k}: rate must be > 0 (inf for a step), got {c.rate}")
            if not (math.isfinite(c.t_s) and c.t_s >= 0):
                raise InvalidInput(f"command {k}: t_s must be finite and >= 0, got {c.t_s}")
        self.commands = sorted(cmds, key=lambda c: c.t_s)
        self.channel_names = tuple(channel_names) if channel_names is not None else None
        # breakpoints per channel: (t_start, v_start, t_end, v_end)
        self._segments: list[list[tuple[float, float, float, float]]] = [[] for _ in range(n)]
        value = self.initial.copy()
        last_t = np.zeros(n)
        for c in self.commands:
            v0 = self._value(c.channel, c.t_s) if self._segments[c.channel] else value[c.channel]
            if self._segments[c.channel]:
                ts, vs, te, ve = self._segments[c.channel][-1]
                if c.t_s < te:  # cut the running ramp where the new command starts
                    self._segments[c.channel][-1] = (ts, vs, c.t_s, v0)
            dur = 0.0 if math.isinf(c.rate) else abs(c.target - v0) / c.rate
            self._segments[c.channel].append((c.t_s, v0, c.t_s + dur, c.target))
            last_t[c.channel] = c.t_s

    def _value(self, ch: int, t: float) -> float:
        v = self.initial[ch]
        for ts, vs, te, ve in self._segments[ch]:
            if t < ts:
                break
            if t >= te:
                v = ve
            else:
                v = vs + (ve - vs) * (t - ts) / (te - ts)
        return v

    def __call__(self, t: float) -> np.ndarray:
        return np.array([self._value(k, t) for k in range(self.initial.size)])

    def breakpoints(self) -> list[float]:
        """Times where r(t) has a kink or a jump (integration restarts there)."""
        return sorted({b for seg in self._segments for s in seg for b in (s[0], s[2])})


def one_minus_cosine_gust(t_start_s: float, duration_s: float, amplitude: Sequence[float]):
    """w(t) = A/2 (1 − cos(2π (t − t0)/T)) on [t0, t0 + T], zero elsewhere
    (the discrete "1 − cosine" gust of the certification specifications);
    ``amplitude`` is the wind vector at the peak in the plant's wind layout
    (m/s)."""
    A = np.asarray(amplitude, dtype=float)
    if not duration_s > 0:
        raise InvalidInput(f"duration_s must be > 0, got {duration_s}")

    def wind(t: float) -> np.ndarray:
        s = (t - t_start_s) / duration_s
        if 0.0 <= s <= 1.0:
            return A * 0.5 * (1.0 - math.cos(2.0 * math.pi * s))
        return np.zeros_like(A)

    return wind


def wind_step(t_start_s: float, value: Sequence[float]):
    """w(t) = value for t ≥ t0, zero before (m/s, the plant's wind layout)."""
    V = np.asarray(value, dtype=float)

    def wind(t: float) -> np.ndarray:
        return V if t >= t_start_s else np.zeros_like(V)

    return wind
