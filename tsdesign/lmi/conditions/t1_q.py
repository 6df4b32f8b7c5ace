"""T1-Q: Theorem 1 with one Lyapunov matrix P̃ (sound as printed)."""

from __future__ import annotations

from typing import Any, final

from ._theorem1 import Theorem1

__all__ = ["T1Q"]


@final
class T1Q(Theorem1):
    direct_assembly = True
    name = "T1-Q"
    certifies = ("stability and ||z||_2 < gamma ||w_a||_2 for arbitrarily time-varying weights "
                 "(common quadratic Lyapunov function; Theorem 1 with one P)")

    def lyapunov(self, aug) -> dict[str, Any]:
        import cvxpy as cp

        P = cp.Variable((aug.n_a, aug.n_a), symmetric=True, name="P")
        return {"P": [P] * aug.r}

    def positivity(self, aug, V):
        return super().positivity(aug, {"P": V["P"][:1]})
