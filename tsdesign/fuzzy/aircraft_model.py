"""The exact fuzzy aircraft model of [B24] Section 4 (Tables 1-13, Algorithm 1).

Every nonlinear term of eqs. (14)-(17) goes through its fuzzy rules: the air
data alpha, beta, V_a (Tables 1-3) and the coefficient sub-terms of eq. (32)
(Tables 4-13).  The rigid-body equations (8)-(13), (16) are those of
:class:`~tsdesign.aircraft.a310.A310Model`, with quaternion attitude.

Corrections to the printed tables (docs/a310_benchmark.md and derivations here):

* Type V (Tables 5, 10) uses a true sector, see :class:`TypeV`.
* beta uses its own rules (Table 2: Type II and IV on V_ay/V_a).
* Table 3 / Table 16: the V_a bound is on V_a in m/s.
* Tables 8 and 12 omit the chord: C_l2 = c (r/V_a)(C_lr0 + C_lra alpha) has
  consequents c (r/V_a)_max/min (C_lr0 + C_lra alpha_max/min), and likewise
  C_n2 with p/V_a; C_l2 uses the r/V_a bounds (not p/V_a).
* Table 4 prints "C_L2" for C_Lq in its consequents; Table 6 prints "C_L2"
  for its second consequent; Table 13's beta premise is Type IV.
* Table 16's H_LG in [0, 40] m does not cover the validation flight; the
  bounds come from ``models/a310.toml`` ([0, 8000] m there).

Validity: a state whose premise variables leave the bounds raises
:class:`~tsdesign.errors.OutOfValidityDomain` naming the variable, its value
and its bounds (a tolerance of 1e-12 of the interval width absorbs round-off).
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from ..aircraft.a310 import A310Model, AeroTerms
from ..aircraft.a310_data import A310Parameters
from ..errors import InvalidType, OutOfValidityDomain
from .memberships import TypeI, TypeII, TypeIII, TypeIV, TypeV, TypeVI, TypeVII
from .rules import FuzzyQuantity, Premise

__all__ = ["FuzzyTerms", "FuzzyAircraftModel", "fuzzy_model"]

# Premise values may exceed their bounds by this fraction of the interval
# width (round-off of quotients such as V_ay/V_a = 1 + eps) and are clipped.
_BOUND_SLACK = 1e-12


class FuzzyTerms(AeroTerms):
    """The fuzzy rules of Tables 1-13 for the A310 coefficients."""

    def __init__(self, params: A310Parameters, ground_effect_sector: Literal["constant", "tangent-chord"] = "constant"):
        a = params.aero
        b = params.fuzzy_bounds
        self.bounds = dict(b)
        c = params.mean_chord_m
        self.cbar = c
        al_lo, al_hi = b["alpha"]
        be_lo, be_hi = b["beta"]
        s_lo, s_hi = b["Vaz/Vax"]
        y_lo, y_hi = b["Vay/Va"]
        v_lo, v_hi = b["Va"]
        h_lo, h_hi = b["H_LG"]
        pv, qv, rv = b["p/Va"], b["q/Va"], b["r/Va"]
        lam_l, lam_m = a.lambda_L_per_m, a.lambda_m_per_m

        def alpha_lin(slope, intercept):
            return TypeVII(al_lo, al_hi, slope, intercept)

        def rate_table(name, table, text, variable, bounds, coefficient):
            """Tables 4, 7, 9, 11: c C_x (rate / V_a), type IV on rate / V_a."""
            lo, hi = bounds
            return FuzzyQuantity(
                name, table, text, [Premise(variable, TypeIV(lo, hi))],
                lambda x: (c * coefficient * hi + 0 * x, c * coefficient * lo + 0 * x),
                lambda x: c * coefficient * x,
            )

        def rate_alpha_table(name, table, text, variable, bounds, slope, intercept):
            """Tables 8, 12: c (rate / V_a)(C_0 + C_a alpha), types IV and VII."""
            lo, hi = bounds
            lin = alpha_lin(slope, intercept)
            return FuzzyQuantity(
                name, table, text, [Premise(variable, TypeIV(lo, hi)), Premise("alpha", lin)],
                _product(lambda x: (c * hi, c * lo), lin.consequents),
                lambda x, al: c * x * (intercept + slope * al),
            )

        q = {}
        # Table 1: alpha = arctan(V_az/V_ax), types I and IV; A = (40, -40, 0, 0)
        q["alpha"] = FuzzyQuantity(
            "alpha", "Table 1", "arctan(V_az / V_ax)",
            [Premise("Vaz/Vax", TypeI(s_lo, s_hi)), Premise("Vaz/Vax", TypeIV(s_lo, s_hi))],
            lambda s1, s2: (s_hi + 0 * s1, s_lo + 0 * s1, 0 * s1, 0 * s1),
            lambda s1, s2: np.arctan(s1),
        )
        # Table 2: beta = arcsin(V_ay/V_a), types II and IV; A = (pi/2, -pi/2, 1, -1) x bounds
        q["beta"] = FuzzyQuantity(
            "beta", "Table 2", "arcsin(V_ay / V_a)",
            [Premise("Vay/Va", TypeII(y_lo, y_hi)), Premise("Vay/Va", TypeIV(y_lo, y_hi))],
            lambda x1, x2: (0.5 * math.pi * y_hi + 0 * x1, 0.5 * math.pi * y_lo + 0 * x1, y_hi + 0 * x1, y_lo + 0 * x1),
            lambda x1, x2: np.arcsin(x1),
        )
        # Table 3: V_a = sqrt(V_ax^2 + V_ay^2 + V_az^2), type III; A = (V_a,max, 0)
        t3 = TypeIII(0.0, v_hi)
        q["Va"] = FuzzyQuantity(
            "Va", "Table 3", "sqrt(V_ax^2 + V_ay^2 + V_az^2)",
            [Premise("Vax^2+Vay^2+Vaz^2", t3)],
            t3.consequents,
            np.sqrt,
        )
        # Table 4: C_L1 = c C_Lq q/V_a, type IV
        q["C_L1"] = rate_table("C_L1", "Table 4", "c/V_a C_Lq q", "q/Va", qv, a.CL_q)
        # Table 5: C_L2 = C_LH exp(-lambda_L H_LG), type V (corrected)
        g_l = TypeV(lam_l * h_lo, lam_l * h_hi, ground_effect_sector)
        q["C_L2"] = FuzzyQuantity(
            "C_L2", "Table 5", "C_LH exp(-lambda_L H_LG)",
            [Premise("lambda_L*H_LG", g_l)],
            lambda x: tuple(a.CL_H * ci for ci in g_l.consequents(x)),
            lambda x: a.CL_H * np.exp(-x),
        )
        # Table 6: C_D2 = C_Da2 alpha^2, type VI
        q["C_D2"] = FuzzyQuantity(
            "C_D2", "Table 6", "C_Da2 alpha^2",
            [Premise("alpha", TypeVI(al_lo, al_hi))],
            lambda x: (a.CD_alpha2 * al_hi * x, a.CD_alpha2 * al_lo * x),
            lambda x: a.CD_alpha2 * x * x,
        )
        # Table 7: C_l1 = c C_lp p/V_a, type IV
        q["C_l1"] = rate_table("C_l1", "Table 7", "c/V_a C_lp p", "p/Va", pv, a.Cl_p)
        # Table 8: C_l2 = c r/V_a (C_lr0 + C_lra alpha), types IV and VII (chord restored)
        q["C_l2"] = rate_alpha_table("C_l2", "Table 8", "c/V_a r (C_lr0 + C_lra alpha)", "r/Va", rv,
                                     a.Cl_r_alpha, a.Cl_r0)
        # Table 9: C_m1 = c C_mq q/V_a, type IV
        q["C_m1"] = rate_table("C_m1", "Table 9", "c/V_a C_mq q", "q/Va", qv, a.Cm_q)
        # Table 10: C_m2 = (C_mH0 + C_mHa alpha) exp(-lambda_m H_LG), types V and VII
        g_m = TypeV(lam_m * h_lo, lam_m * h_hi, ground_effect_sector)
        j_mh = alpha_lin(a.Cm_H_alpha, a.Cm_H0)
        q["C_m2"] = FuzzyQuantity(
            "C_m2", "Table 10", "(C_mH0 + C_mHa alpha) exp(-lambda_m H_LG)",
            [Premise("lambda_m*H_LG", g_m), Premise("alpha", j_mh)],
            _product(g_m.consequents, j_mh.consequents),
            lambda x, al: (a.Cm_H0 + a.Cm_H_alpha * al) * np.exp(-x),
        )
        # Table 11: C_n1 = c C_nr r/V_a, type IV
        q["C_n1"] = rate_table("C_n1", "Table 11", "c/V_a C_nr r", "r/Va", rv, a.Cn_r)
        # Table 12: C_n2 = c p/V_a (C_np0 + C_npa alpha), types IV and VII (chord restored)
        q["C_n2"] = rate_alpha_table("C_n2", "Table 12", "c/V_a p (C_np0 + C_npa alpha)", "p/Va", pv,
                                     a.Cn_p_alpha, a.Cn_p0)
        # Table 13: C_n3 = (C_nb0 + C_nba alpha) beta, types IV and VII
        j_nb = alpha_lin(a.Cn_beta_alpha, a.Cn_beta0)
        q["C_n3"] = FuzzyQuantity(
            "C_n3", "Table 13", "(C_nb0 + C_nba alpha) beta",
            [Premise("beta", TypeIV(be_lo, be_hi)), Premise("alpha", j_nb)],
            _product(lambda x: (be_hi, be_lo), j_nb.consequents),
            lambda be, al: (a.Cn_beta0 + a.Cn_beta_alpha * al) * be,
        )
        self.quantities: dict[str, FuzzyQuantity] = q
        self.aero = a
        self._lam = (lam_l, lam_m)

    # -- validity ----------------------------------------------------------
    def _check(self, name: str, value, bounds: tuple[float, float], context: str):
        lo, hi = bounds
        slack = _BOUND_SLACK * (hi - lo)
        if np.ndim(value) == 0:  # the single-state simulation path: plain floats
            v = float(value)
            if lo <= v <= hi:
                return value
            if lo - slack <= v <= hi + slack:
                return min(max(v, lo), hi)
            raise OutOfValidityDomain(name, v, bounds, context)
        vmin, vmax = np.min(value), np.max(value)
        if not (vmin >= lo - slack and vmax <= hi + slack):  # also catches NaN
            bad = vmin if not vmin >= lo - slack else vmax
            raise OutOfValidityDomain(name, bad, bounds, context)
        if vmin < lo or vmax > hi:
            return np.clip(value, lo, hi)
        return value

    # -- AeroTerms ---------------------------------------------------------
    def air_data(self, vax, vay, vaz):
        q = self.quantities
        if not np.all(vax > 0.0):
            raise OutOfValidityDomain(
                "Vax", np.min(vax), (0.0, math.inf), "the fuzzy alpha rules need V_ax > 0 (|alpha| < 90 deg)"
            )
        s = self._check("Vaz/Vax", vaz / vax, self.bounds["Vaz/Vax"], "Table 1 / Table 16")
        alpha = q["alpha"].evaluate(s, s)
        self._check("alpha", alpha, self.bounds["alpha"], "Table 16")
        va = q["Va"].evaluate(vax * vax + vay * vay + vaz * vaz)
        self._check("Va", va, self.bounds["Va"], "Table 3 / Table 16")
        y = self._check("Vay/Va", vay / va, self.bounds["Vay/Va"], "Table 2 / Table 16")
        beta = q["beta"].evaluate(y, y)
        self._check("beta", beta, self.bounds["beta"], "Table 16")
        return va, alpha, beta

    def coefficients(self, alpha, beta, va, p, q, r, h_lg, da, de, dr):
        a = self.aero
        Q = self.quantities
        b = self.bounds
        h_lg = self._check("H_LG", h_lg, b["H_LG"], "Table 16 (bounds from the aircraft file)")
        pv = self._check("p/Va", p / va, b["p/Va"], "Table 16")
        qv = self._check("q/Va", q / va, b["q/Va"], "Table 16")
        rv = self._check("r/Va", r / va, b["r/Va"], "Table 16")
        lam_l, lam_m = self._lam
        CL = a.CL0 + a.CL_alpha * alpha + Q["C_L1"].evaluate(qv) + a.CL_de * de + Q["C_L2"].evaluate(lam_l * h_lg)
        CY = a.CY_beta * beta + a.CY_dr * dr
        CD = a.CD0 + a.CD_alpha * alpha + Q["C_D2"].evaluate(alpha)
        Cl = a.Cl_beta * beta + Q["C_l1"].evaluate(pv) + Q["C_l2"].evaluate(rv, alpha) + a.Cl_da * da + a.Cl_dr * dr
        Cm = (
            a.Cm0 + a.Cm_alpha * alpha + Q["C_m1"].evaluate(qv) + a.Cm_de * de
            + Q["C_m2"].evaluate(lam_m * h_lg, alpha)
        )
        Cn = (
            Q["C_n3"].evaluate(beta, alpha) + Q["C_n1"].evaluate(rv) + Q["C_n2"].evaluate(pv, alpha)
            + a.Cn_da * da + a.Cn_dr * dr
        )
        return CL, CY, CD, Cl, Cm, Cn


def _product(first, second):
    """Consequents of a two-premise table whose term is the product of the two
    premises' terms: A_(i,k) = first_i(x) second_k(y), first premise slowest."""

    def consequents(x, y):
        f1, f2 = first(x)
        s1, s2 = second(y)
        return (f1 * s1, f1 * s2, f2 * s1, f2 * s2)

    return consequents


class FuzzyAircraftModel(A310Model):
    """The exact fuzzy A310: rigid-body equations of [B24] eq. (8) with the
    nonlinear terms of Tables 1-13, quaternion attitude.

    Same interface as :class:`~tsdesign.aircraft.NonlinearModel`
    (``derivatives``, ``linearize``, ``trim``, ``state_names``, ...), plus
    :meth:`rules`, which shows every fuzzy quantity evaluated at a state.
    """

    def __init__(
        self,
        params: A310Parameters,
        *,
        aero_axes: Literal["stability", "wind"] = "stability",
        ground_effect_sector: Literal["constant", "tangent-chord"] = "constant",
    ):
        self.fuzzy_terms = FuzzyTerms(params, ground_effect_sector)
        super().__init__(params, attitude="quaternion", aero_axes=aero_axes, terms=self.fuzzy_terms)

    @property
    def bounds(self) -> dict[str, tuple[float, float]]:
        """Validity box of the premise variables (SI)."""
        return dict(self.fuzzy_terms.bounds)

    def premise_values(self, x: np.ndarray, wind: np.ndarray | None = None) -> dict[str, float]:
        """The premise variables of Tables 1-13 at state ``x`` (one state)."""
        d = self._evaluate(np.asarray(x, dtype=float), np.zeros(4), wind, detail=True)
        vax, vay, vaz = d["air_velocity_body"]
        va, alpha, beta = d["Va"], d["alpha"], d["beta"]
        p, q, r = np.asarray(x, dtype=float)[3:6]
        lam_l, lam_m = self.params.aero.lambda_L_per_m, self.params.aero.lambda_m_per_m
        return {
            "Vaz/Vax": float(vaz / vax),
            "Vay/Va": float(vay / va),
            "Vax^2+Vay^2+Vaz^2": float(vax * vax + vay * vay + vaz * vaz),
            "alpha": float(alpha),
            "beta": float(beta),
            "p/Va": float(p / va),
            "q/Va": float(q / va),
            "r/Va": float(r / va),
            "lambda_L*H_LG": float(lam_l * d["H_LG"]),
            "lambda_m*H_LG": float(lam_m * d["H_LG"]),
        }

    def rules(self, x: np.ndarray, wind: np.ndarray | None = None) -> list[dict[str, Any]]:
        """Every fuzzy quantity at state ``x``: premises with values, bounds and
        memberships; rules with weights and consequents; fuzzy and nonlinear
        values (see :meth:`FuzzyQuantity.explain`)."""
        v = self.premise_values(x, wind)
        out = []
        for q in self.fuzzy_terms.quantities.values():
            out.append(q.explain(*(v[p.variable] for p in q.premises)))
        return out

    def format_rules(self, x: np.ndarray, wind: np.ndarray | None = None) -> str:
        v = self.premise_values(x, wind)
        return "\n\n".join(
            q.format(*(v[p.variable] for p in q.premises)) for q in self.fuzzy_terms.quantities.values()
        )


def fuzzy_model(aircraft, **options: Any) -> FuzzyAircraftModel:
    """The exact fuzzy model of an aircraft (``tsdesign.fuzzy_model``).

    Parameters
    ----------
    aircraft : Aircraft
        From :func:`tsdesign.load_aircraft`; its plant must be ``"a310"``-type
        (the fixed-wing model of [B24] eqs. (2)-(18)).
    **options
        ``aero_axes``, ``ground_effect_sector``.
    """
    if not isinstance(aircraft.params, A310Parameters):
        raise InvalidType(
            f"the fuzzy aircraft model of [B24] needs a fixed-wing 6-DOF plant of type 'a310', "
            f"got plant {aircraft.plant!r}"
        )
    return FuzzyAircraftModel(aircraft.params, **options)
