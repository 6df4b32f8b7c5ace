"""Sector-nonlinearity membership types I-VII of [B24] Section 4.1.

Each type rewrites one static nonlinear term k(x) exactly, on its validity
interval, as a two-rule fuzzy quantity

.. math::  k(x) = \\mu_1(x)\\,A_1(x) + \\mu_2(x)\\,A_2(x),
           \\qquad \\mu_1 + \\mu_2 = 1,\\ \\mu_i \\in [0, 1],

with constant (zero-order) or linear (first-order) consequents A_i.  The
memberships are computed from the nonlinear term itself: the rewrite is exact,
not an approximation.  All methods broadcast over arrays and accept numpy
scalars.

===========  =====================  =================================  ==========
type         term k(x)              memberships                        consequents
===========  =====================  =================================  ==========
I   (M)      arctan(s)              M1 = arctan(s)/s  (1 at s = 0)     s, 0
II  (E)      arcsin(x)              eq. (29)                           pi/2 x, x
III (F)      sqrt(x)                F1 = sqrt(x)/z_max                 z_max, 0
IV  (N)      x                      N1 = (x - x_min)/(x_max - x_min)   x_max, x_min
V   (G)      exp(-x)                corrected, see :class:`TypeV`
VI  (H)      x^2                    as IV                              x_max x, x_min x
VII (J)      a x + b                as IV                              a x_max + b, a x_min + b
===========  =====================  =================================  ==========
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar, Literal

import numpy as np

from ..errors import InvalidInput

__all__ = [
    "SectorMembership",
    "TypeI",
    "TypeII",
    "TypeIII",
    "TypeIV",
    "TypeV",
    "TypeVI",
    "TypeVII",
]

_HALF_PI = 0.5 * math.pi


class SectorMembership(ABC):
    """A two-rule exact fuzzy rewrite of one nonlinear term on [lower, upper].

    Attributes
    ----------
    lower, upper : float
        Validity interval of the premise variable x.
    """

    type_label: ClassVar[str]
    symbol: ClassVar[str]
    term: ClassVar[str]

    def __init__(self, lower: float, upper: float):
        lower, upper = float(lower), float(upper)
        if not lower < upper:
            raise InvalidInput(f"{type(self).__name__} needs lower < upper, got [{lower}, {upper}]")
        self.lower, self.upper = lower, upper

    @property
    def bounds(self) -> tuple[float, float]:
        return (self.lower, self.upper)

    @abstractmethod
    def grades(self, x):
        """Membership grades (mu_1, mu_2) at x."""

    @abstractmethod
    def consequents(self, x):
        """Rule consequents (A_1, A_2) at x."""

    @abstractmethod
    def exact(self, x):
        """The nonlinear term k(x) itself (for checks)."""

    def _interval_grades(self, x):
        """(x - lower) / (upper - lower) and its complement: the grades of
        types IV, VI and VII."""
        g1 = (x - self.lower) / (self.upper - self.lower)
        return g1, 1.0 - g1

    def value(self, x):
        """The fuzzy quantity mu_1 A_1 + mu_2 A_2 (equal to :meth:`exact`)."""
        m1, m2 = self.grades(x)
        a1, a2 = self.consequents(x)
        return m1 * a1 + m2 * a2

    def __repr__(self) -> str:
        return f"{type(self).__name__}([{self.lower:g}, {self.upper:g}])"


class TypeI(SectorMembership):
    """arctan(s) in the global sector [0, 1] s, [B24] eqs. (21)-(24).

    M1 = arctan(s)/s ("Zero"), M2 = 1 - M1 ("Not zero"); M1 = 1 at s = 0.
    """

    type_label = "I"
    symbol = "M"
    term = "arctan(s)"

    def grades(self, s):
        safe = np.where(s == 0.0, 1.0, s)
        m1 = np.where(s == 0.0, 1.0, np.arctan(s) / safe)
        return m1, 1.0 - m1

    def consequents(self, s):
        return s, 0.0 * s

    def exact(self, s):
        return np.arctan(s)


class TypeII(SectorMembership):
    """arcsin(x) in the global sector [1, pi/2] x, [B24] eq. (29).

    E1 = (beta - sin beta) / (sin beta (pi/2 - 1)), E2 = 1 - E1 with
    beta = arcsin(x); at x = 0 the limits E1 = 0, E2 = 1.
    """

    type_label = "II"
    symbol = "E"
    term = "arcsin(x)"

    def grades(self, x):
        b = np.arcsin(np.clip(x, -1.0, 1.0))
        sb = np.where(x == 0.0, 1.0, x)
        e1 = np.where(x == 0.0, 0.0, (b - x) / (sb * (_HALF_PI - 1.0)))
        e2 = np.where(x == 0.0, 1.0, (_HALF_PI * x - b) / (sb * (_HALF_PI - 1.0)))
        return e1, e2

    def consequents(self, x):
        return _HALF_PI * x, x

    def exact(self, x):
        return np.arcsin(x)


class TypeIII(SectorMembership):
    """sqrt(x) on x in [0, z_max^2], [B24] eq. (30).

    F1 = sqrt(x)/z_max, F2 = (z_max - sqrt(x))/z_max, consequents z_max and 0.
    The bound is on the root: [B24] Table 16 gives V_a in [1, 500] m/s (its
    unit m^2/s^2 is a misprint, docs/a310_benchmark.md), so the membership is built with
    z_max = 500 m/s.  ``lower``/``upper`` are the bounds of sqrt(x).
    """

    type_label = "III"
    symbol = "F"
    term = "sqrt(x)"

    def __init__(self, lower: float, upper: float):
        if lower < 0:
            raise InvalidInput(f"TypeIII bounds are on sqrt(x) and must be >= 0, got lower={lower}")
        super().__init__(lower, upper)

    @property
    def bounds(self) -> tuple[float, float]:
        """Domain of x (the squares of the root bounds)."""
        return (self.lower**2, self.upper**2)

    def grades(self, x):
        f1 = np.sqrt(x) / self.upper
        return f1, 1.0 - f1

    def consequents(self, x):
        zero = 0.0 * np.asarray(x, dtype=float)
        return zero + self.upper, zero

    def exact(self, x):
        return np.sqrt(x)


class TypeIV(SectorMembership):
    """The bounded variable x itself (quotients such as V_az/V_ax), eqs. (25)-(27)."""

    type_label = "IV"
    symbol = "N"
    term = "x"

    def grades(self, x):
        return self._interval_grades(x)

    def consequents(self, x):
        zero = 0.0 * np.asarray(x, dtype=float)
        return zero + self.upper, zero + self.lower

    def exact(self, x):
        return x


class TypeV(SectorMembership):
    """exp(-x) on x in [x_min, x_max] (ground effect), corrected.

    As printed, eq. (31) G1 = exp(-x)/(1 - x) is >= 1 for x > 0 (since
    exp(-x) >= 1 - x) and singular at x = 1, and G2 <= 0: not a membership
    (docs/a310_benchmark.md).  Two true sectors are offered:

    ``form="constant"`` (default, zero order)
        exp(-x) between exp(-x_max) and exp(-x_min):
        G1 = (exp(-x) - exp(-x_max)) / (exp(-x_min) - exp(-x_max)),
        consequents exp(-x_min), exp(-x_max).
    ``form="tangent-chord"`` (first order, closest to the paper's 1 - x)
        between the tangent y0 (1 - (x - x_min)) at x_min and the chord through
        (x_min, y0), (x_max, exp(-x_max)), y0 = exp(-x_min); by convexity
        exp(-x) lies between them, G1 = 1 at x = x_min.
    """

    type_label = "V"
    symbol = "G"
    term = "exp(-x)"

    def __init__(self, lower: float, upper: float, form: Literal["constant", "tangent-chord"] = "constant"):
        if lower < 0:
            raise InvalidInput(f"TypeV is the ground-effect exponential: x >= 0, got lower={lower}")
        if form not in ("constant", "tangent-chord"):
            raise InvalidInput(f"TypeV form must be 'constant' or 'tangent-chord', got {form!r}")
        super().__init__(lower, upper)
        self.form = form
        self._y0 = math.exp(-lower)
        self._y1 = math.exp(-upper)
        self._chord_slope = (self._y1 - self._y0) / (upper - lower)

    def grades(self, x):
        if self.form == "constant":
            g1 = (np.exp(-x) - self._y1) / (self._y0 - self._y1)
            return g1, 1.0 - g1
        d = x - self.lower
        sd = np.where(d == 0.0, 1.0, d)
        num = self._y0 * np.expm1(-d) - self._chord_slope * d
        g1 = np.where(d == 0.0, 1.0, num / ((-self._y0 - self._chord_slope) * sd))
        return g1, 1.0 - g1

    def consequents(self, x):
        if self.form == "constant":
            zero = 0.0 * np.asarray(x, dtype=float)
            return zero + self._y0, zero + self._y1
        d = x - self.lower
        return self._y0 * (1.0 - d), self._y0 + self._chord_slope * d

    def exact(self, x):
        return np.exp(-x)

    def __repr__(self) -> str:
        return f"TypeV([{self.lower:g}, {self.upper:g}], form={self.form!r})"


class TypeVI(SectorMembership):
    """x^2 = H1 x_max x + H2 x_min x with the Type IV grades (Section 4.1.4)."""

    type_label = "VI"
    symbol = "H"
    term = "x^2"

    def grades(self, x):
        return self._interval_grades(x)

    def consequents(self, x):
        return self.upper * x, self.lower * x

    def exact(self, x):
        return x * x


class TypeVII(SectorMembership):
    """a x + b with the Type IV grades, consequents a x_max + b, a x_min + b."""

    type_label = "VII"
    symbol = "J"
    term = "a x + b"

    def __init__(self, lower: float, upper: float, slope: float = 1.0, intercept: float = 0.0):
        super().__init__(lower, upper)
        self.slope, self.intercept = float(slope), float(intercept)

    def grades(self, x):
        return self._interval_grades(x)

    def consequents(self, x):
        zero = 0.0 * np.asarray(x, dtype=float)
        return (
            zero + self.slope * self.upper + self.intercept,
            zero + self.slope * self.lower + self.intercept,
        )

    def exact(self, x):
        return self.slope * x + self.intercept

    def __repr__(self) -> str:
        return f"TypeVII([{self.lower:g}, {self.upper:g}], a={self.slope:g}, b={self.intercept:g})"
