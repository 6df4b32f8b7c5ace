"""A fuzzy quantity: premises, 2^s rules and their consequents ([B24] eq. (1)).

.. math::  k = \\sum_{j=1}^{2^s} h_j A_k^j,\\qquad
           h_j = \\prod_{h=1}^{s} \\mu^{i_h}_{h},

Rules are numbered as the paper's tables number them: the first premise
varies slowest (Table 1: h1 = M1 N1, h2 = M1 N2, h3 = M2 N1, h4 = M2 N2).
(Eq. (1) prints the opposite index order; the tables are what a reader
checks, so they win.)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import InvalidInput
from .memberships import SectorMembership

__all__ = ["Premise", "FuzzyQuantity"]


@dataclass(frozen=True)
class Premise:
    """A premise variable with its membership type."""

    variable: str
    membership: SectorMembership


class FuzzyQuantity:
    """One table of [B24] (Tables 1-13): a nonlinear term as fuzzy rules.

    Parameters
    ----------
    name : str
        The term (``"alpha"``, ``"C_L1"``, ...).
    table : str
        Where it is printed (``"Table 1"``).
    function : str
        The nonlinear function, as text.
    premises : sequence of Premise
    consequents : callable
        ``consequents(*premise_values)`` -> tuple of the 2^s rule consequents
        in rule order (constants or first-order expressions).
    exact : callable
        ``exact(*premise_values)``: the nonlinear term evaluated directly.
    """

    def __init__(
        self,
        name: str,
        table: str,
        function: str,
        premises: Sequence[Premise],
        consequents: Callable[..., tuple],
        exact: Callable[..., Any],
    ):
        if not 1 <= len(premises) <= 2:
            raise InvalidInput("a fuzzy quantity of [B24] has one or two premises")
        self.name = name
        self.table = table
        self.function = function
        self.premises = tuple(premises)
        self._consequents = consequents
        self._exact = exact

    @property
    def n_rules(self) -> int:
        return 2 ** len(self.premises)

    def rule_weights(self, *values) -> tuple:
        """h_j for j = 1..2^s."""
        g = [p.membership.grades(v) for p, v in zip(self.premises, values, strict=True)]
        if len(g) == 1:
            return g[0]
        (a1, a2), (b1, b2) = g
        return (a1 * b1, a1 * b2, a2 * b1, a2 * b2)

    def consequents(self, *values) -> tuple:
        return self._consequents(*values)

    def evaluate(self, *values):
        """The defuzzified value sum_j h_j A^j ([B24] eq. (28))."""
        h = self.rule_weights(*values)
        a = self._consequents(*values)
        out = h[0] * a[0]
        for hj, aj in zip(h[1:], a[1:], strict=True):
            out = out + hj * aj
        return out

    def exact(self, *values):
        return self._exact(*values)

    def explain(self, *values) -> dict[str, Any]:
        """Premises, memberships, rules and values at one point (scalars)."""
        grades = [p.membership.grades(v) for p, v in zip(self.premises, values, strict=True)]
        h = self.rule_weights(*values)
        a = self._consequents(*values)
        labels = []
        for j in range(self.n_rules):
            idx = [(j >> (len(self.premises) - 1 - k)) & 1 for k in range(len(self.premises))]
            parts = [
                f"{p.variable} is {p.membership.symbol}{i + 1}" for p, i in zip(self.premises, idx, strict=True)
            ]
            labels.append("IF " + " and ".join(parts))
        return {
            "name": self.name,
            "table": self.table,
            "function": self.function,
            "premises": [
                {
                    "variable": p.variable,
                    "type": p.membership.type_label,
                    "value": float(v),
                    "bounds": p.membership.bounds,
                    "memberships": [float(g[0]), float(g[1])],
                }
                for p, v, g in zip(self.premises, values, grades, strict=True)
            ],
            "rules": [
                {"rule": j + 1, "if": labels[j], "weight": float(h[j]), "consequent": float(a[j])}
                for j in range(self.n_rules)
            ],
            "value": float(self.evaluate(*values)),
            "exact": float(self.exact(*values)),
        }

    def format(self, *values) -> str:
        """A readable rendering of :meth:`explain`."""
        e = self.explain(*values)
        lines = [f"{e['name']} ({e['table']}): {e['function']}"]
        for p in e["premises"]:
            lo, hi = p["bounds"]
            lines.append(
                f"  premise {p['variable']} = {p['value']:.6g} in [{lo:.6g}, {hi:.6g}], "
                f"type {p['type']}, memberships {p['memberships'][0]:.6f}, {p['memberships'][1]:.6f}"
            )
        for r in e["rules"]:
            lines.append(f"  rule {r['rule']}: {r['if']}  h = {r['weight']:.6f}  THEN {r['consequent']:.6g}")
        lines.append(f"  fuzzy value {e['value']:.12g}   nonlinear value {e['exact']:.12g}")
        return "\n".join(lines)


