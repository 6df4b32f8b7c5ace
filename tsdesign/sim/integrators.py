"""Fixed-step explicit Runge-Kutta steps.

=======  ==========================  =====
method   scheme                      order
=======  ==========================  =====
ode1     explicit Euler (CALC)       1
ode2     Heun (explicit trapezoid)   2
ode3     Bogacki-Shampine            3
rk4      classical Runge-Kutta       4
=======  ==========================  =====

[B24] calls its solvers ODE1/2/3 after MATLAB's fixed-step ode1/ode2/ode3,
which are exactly these schemes (ode3 is Bogacki-Shampine without its error
estimate).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import InvalidInput

__all__ = ["FIXED_STEP_METHODS", "ORDER", "RK4_REAL_STABILITY", "fixed_step", "rk4_step"]

RK4_REAL_STABILITY = 2.785  # |h λ| bound of classical RK4's stability region on the negative real axis

Rhs = Callable[[float, np.ndarray], np.ndarray]


def _ode1(f: Rhs, t: float, x: np.ndarray, h: float) -> np.ndarray:
    return x + h * f(t, x)


def _ode2(f: Rhs, t: float, x: np.ndarray, h: float) -> np.ndarray:
    k1 = f(t, x)
    k2 = f(t + h, x + h * k1)
    return x + 0.5 * h * (k1 + k2)


def _ode3(f: Rhs, t: float, x: np.ndarray, h: float) -> np.ndarray:
    k1 = f(t, x)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = f(t + 0.75 * h, x + 0.75 * h * k2)
    return x + h * (2.0 * k1 + 3.0 * k2 + 4.0 * k3) / 9.0


def rk4_step(f: Rhs, t: float, x: np.ndarray, h: float, k1: np.ndarray | None = None) -> np.ndarray:
    """One classical RK4 step (the only RK4 of the package); ``k1`` = f(t, x) when already known."""
    if k1 is None:
        k1 = f(t, x)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = f(t + h, x + h * k3)
    return x + h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0


FIXED_STEP_METHODS: dict[str, Callable[[Rhs, float, np.ndarray, float], np.ndarray]] = {
    "ode1": _ode1,
    "ode2": _ode2,
    "ode3": _ode3,
    "rk4": rk4_step,
}
ORDER = {"ode1": 1, "ode2": 2, "ode3": 3, "rk4": 4}


def fixed_step(method: str) -> Callable[[Rhs, float, np.ndarray, float], np.ndarray]:
    """The one-step map of ``method``."""
    try:
        return FIXED_STEP_METHODS[method]
    except KeyError:
        raise InvalidInput(
            f"method must be one of {sorted(FIXED_STEP_METHODS)} or 'adaptive', got {method!r}"
        ) from None
