"""T1-printed: the LMIs of [C] Theorem 1 as printed (rule-dependent P̃_i,
no membership-derivative term): a frozen-weight guarantee only."""

from __future__ import annotations

from typing import Any, final

from ._theorem1 import Theorem1

__all__ = ["T1Printed"]


@final
class T1Printed(Theorem1):
    name = "T1-printed"
    certifies = ("FROZEN WEIGHTS ONLY: every constant beta gives a stable loop with ||T||_inf < gamma; "
                 "nothing for time-varying beta (the printed Theorem 1 drops the membership-derivative term)")

    def lyapunov(self, aug) -> dict[str, Any]:
        import cvxpy as cp

        return {"P": [cp.Variable((aug.n_a, aug.n_a), symmetric=True, name=f"P{k}") for k in range(aug.r)]}
