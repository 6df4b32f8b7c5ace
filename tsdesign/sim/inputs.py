"""Input and wind signals with known breakpoints.

A signal is a callable of t returning an array, with a ``breakpoints``
tuple: the times where it is not smooth.  The adaptive integrator restarts at
each breakpoint (never hand a discontinuous input to one adaptive solve).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput

__all__ = ["Signal", "Constant", "Table", "Pulses", "as_signal"]


class Signal:
    """Base of the signals: ``signal(t) -> ndarray``, ``signal.breakpoints``."""

    breakpoints: tuple[float, ...] = ()
    size: int

    def __call__(self, t: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


class Constant(Signal):
    def __init__(self, value):
        self.value = np.array(value, dtype=float).reshape(-1)
        self.size = self.value.size
        self.breakpoints = ()

    def __call__(self, t: float) -> np.ndarray:
        return self.value


class _Callable(Signal):
    def __init__(self, fun: Callable[[float], np.ndarray], size: int, breakpoints: Sequence[float] = ()):
        self.fun = fun
        self.size = size
        self.breakpoints = tuple(sorted(float(b) for b in breakpoints))

    def __call__(self, t: float) -> np.ndarray:
        return np.asarray(self.fun(t), dtype=float)


class Table(Signal):
    """Piecewise-linear table (t_k, U_k); held constant outside [t_0, t_end]."""

    def __init__(self, t, values, name: str = "inputs"):
        t = np.asarray(t, dtype=float)
        values = np.asarray(values, dtype=float)
        if values.ndim == 1:
            values = values[:, None]
        if t.ndim != 1 or t.size < 1 or values.shape[0] != t.size:
            raise InvalidInput(
                f"{name} table needs times of shape (k,) and values of shape (k, m), "
                f"got {t.shape} and {values.shape}"
            )
        if np.any(np.diff(t) < 0) or not np.all(np.isfinite(t)) or not np.all(np.isfinite(values)):
            raise InvalidInput(f"{name} table times must be finite and non-decreasing, values finite")
        self.t, self.values = t, values
        self.size = values.shape[1]
        self.breakpoints = tuple(float(v) for v in t)

    def __call__(self, t: float) -> np.ndarray:
        tk = self.t
        if t <= tk[0]:
            return self.values[0]
        if t >= tk[-1]:
            return self.values[-1]
        k = int(np.searchsorted(tk, t, side="right")) - 1
        t0, t1 = tk[k], tk[k + 1]
        w = (t - t0) / (t1 - t0)
        return (1.0 - w) * self.values[k] + w * self.values[k + 1]


@dataclass(frozen=True)
class _Pulse:
    channel: int
    t_on: float
    t_off: float
    amplitude: float


class Pulses(Signal):
    """``base`` plus rectangular pulses, each active for t_on <= t < t_off.

    Parameters
    ----------
    base : array (m,)
        The value outside the pulses (e.g. the trim inputs).
    pulses : sequence of (channel, t_on, t_off, amplitude)
        ``channel`` is an index or a name of ``names``.
    names : sequence of str, optional
        Channel names (``model.input_names``).
    """

    def __init__(self, base, pulses: Sequence[tuple], names: Sequence[str] | None = None):
        self.base = np.array(base, dtype=float).reshape(-1)
        self.size = self.base.size
        parsed = []
        for k, (ch, t_on, t_off, amp) in enumerate(pulses):
            if isinstance(ch, str):
                if names is None or ch not in names:
                    raise InvalidInput(f"pulse {k}: unknown channel {ch!r} (known: {list(names or [])})")
                ch = list(names).index(ch)
            if not 0 <= int(ch) < self.size:
                raise InvalidInput(f"pulse {k}: channel index {ch} outside [0, {self.size - 1}]")
            if not float(t_off) > float(t_on):
                raise InvalidInput(f"pulse {k}: t_off must be > t_on, got [{t_on}, {t_off})")
            parsed.append(_Pulse(int(ch), float(t_on), float(t_off), float(amp)))
        self.pulses = tuple(parsed)
        self.breakpoints = tuple(sorted({p.t_on for p in parsed} | {p.t_off for p in parsed}))

    def __call__(self, t: float) -> np.ndarray:
        out = self.base.copy()
        for p in self.pulses:
            if p.t_on <= t < p.t_off:
                out[p.channel] += p.amplitude
        return out


def as_signal(value, size: int, name: str) -> Signal:
    """Normalise ``value`` (None, constant array, callable, (t, U) table or a
    Signal) to a :class:`Signal` of ``size`` channels."""
    if value is None:
        sig: Signal = Constant(np.zeros(size))
    elif isinstance(value, Signal):
        sig = value
    elif callable(value):
        sig = _Callable(value, size)
    elif isinstance(value, tuple) and len(value) == 2 and np.ndim(value[0]) == 1 and np.size(value[0]) > 1:
        sig = Table(value[0], value[1], name)
    else:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (size,):
            raise InvalidInput(
                f"{name} must be a callable of t, a table (t, U), or a constant of shape ({size},); "
                f"got an array of shape {arr.shape}"
            )
        sig = Constant(arr)
    probe = np.asarray(sig(0.0), dtype=float)
    if probe.shape != (size,):
        raise InvalidInput(f"{name}(t) must return shape ({size},), got {probe.shape}")
    if not np.all(np.isfinite(probe)):
        raise InvalidInput(f"{name}(0) is not finite: {probe}")
    return sig
