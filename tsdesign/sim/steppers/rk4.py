"""Classical fourth-order Runge–Kutta (the closed loop's default method for continuous laws)."""

from __future__ import annotations

from .base import ExplicitStepper

__all__ = ["RK4", "RK4_REAL_STABILITY", "rk4_step"]

RK4_REAL_STABILITY = 2.785  # |h λ| bound of classical RK4's stability region on the negative real axis


def rk4_step(f, t, x, h, k1=None, hx=None):
    """One classical RK4 step of x' = f(t, x) (the package's only RK4): ``t``, ``h`` floats, or
    (R,) arrays with ``hx`` = h[:, None] for states (R, n); ``k1`` = f(t, x) when already known."""
    hx = h if hx is None else hx
    if k1 is None:
        k1 = f(t, x)
    k2 = f(t + 0.5 * h, x + 0.5 * hx * k1)
    k3 = f(t + 0.5 * h, x + 0.5 * hx * k2)
    k4 = f(t + h, x + hx * k3)
    return x + hx * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0


class RK4(ExplicitStepper):
    """RK4 with substeps from each run's spectral radius (:class:`~.base.ExplicitStepper`)."""

    name = "rk4"
    order = 4
    stability = RK4_REAL_STABILITY
    step = staticmethod(rk4_step)
    fused = "rk4"
