"""The model-reference augmented TS system ([C] eq. 1, corrected).

Plant (TS, r rules): ẋ = Σβ_i (A_i x + B_ui u + B_wi w), y = C x (+ D_u u).
Reference model: ẋ_m = A_m x_m + B_m r, y_m = C_m x_m + D_m r.
Augmented state ξ = [x; x_m; e_i] (that order), ė_i = y − y_m, exogenous
input w_a = [r; w], and the law u = K_j ξ + N_j r ([C] eq. 2, its sign).

.. math::

    \\bar A_i = \\begin{bmatrix} A_i & 0 & 0 \\\\ 0 & A_m & 0 \\\\ C & -C_m & 0 \\end{bmatrix},\\quad
    \\bar B_{ui} = \\begin{bmatrix} B_{ui} \\\\ 0 \\\\ D_u \\end{bmatrix},\\quad
    \\bar B_{w,ij} = \\begin{bmatrix} B_{ui}N_j & B_{wi} \\\\ B_m & 0 \\\\ D_u N_j - D_m & D_w \\end{bmatrix}

Corrections to the printed eq. (1) (docs/theorem1.md §1): B̄_w depends on (i, j)
through B_ui N_j, and its third block row is D_u N_j − D_m (the paper prints
−D_m; equal when D_u = 0, as in the F-16).

Performance output z = [e_i; W_u u] with W_u = ``effort_weight``·I, so
z = (C_z + D_zu K_j) ξ + D_zu N_j E_r w_a.  The paper's z = e_i (effort 0)
makes the H∞ problem ill-posed (cheap control: γ → 0 with unbounded gains,
docs/theorem1.md §1), so the effort channel is on by default with weight 0.1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInput
from ..polytope.ts_model import TSModel

__all__ = ["ReferenceModel", "AugmentedTS", "model_reference", "DEFAULT_EFFORT_WEIGHT"]

DEFAULT_EFFORT_WEIGHT = 0.1


@dataclass(frozen=True)
class ReferenceModel:
    """ẋ_m = A_m x_m + B_m r, y_m = C_m x_m + D_m r."""

    A_m: np.ndarray
    B_m: np.ndarray
    C_m: np.ndarray
    D_m: np.ndarray | float = 0.0

    def __post_init__(self) -> None:
        A = np.atleast_2d(np.asarray(self.A_m, dtype=float))
        n = A.shape[0]
        if A.shape != (n, n):
            raise InvalidInput(f"A_m must be square, got {A.shape}")
        B = np.asarray(self.B_m, dtype=float).reshape(n, -1)
        C = np.atleast_2d(np.asarray(self.C_m, dtype=float))
        if C.shape[1] != n:
            raise InvalidInput(f"C_m must have {n} columns (the reference-model states), got {C.shape}")
        D = np.asarray(self.D_m, dtype=float)
        D = np.zeros((C.shape[0], B.shape[1])) if D.ndim == 0 and D == 0 else np.broadcast_to(
            D, (C.shape[0], B.shape[1])).copy()
        if np.max(np.linalg.eigvals(A).real) >= 0:
            raise InvalidInput(f"A_m must be Hurwitz (a stable reference model), eigenvalues {np.linalg.eigvals(A)}")
        object.__setattr__(self, "A_m", A)
        object.__setattr__(self, "B_m", B)
        object.__setattr__(self, "C_m", C)
        object.__setattr__(self, "D_m", D)

    @property
    def n_states(self) -> int:
        return self.A_m.shape[0]

    @property
    def n_references(self) -> int:
        return self.B_m.shape[1]

    @property
    def n_outputs(self) -> int:
        return self.C_m.shape[0]


@dataclass
class AugmentedTS:
    """The augmented system of [C] eq. (1) for every rule i (numeric data).

    Attributes
    ----------
    A, Bu : (r, n_a, n_a), (r, n_a, m)
    Bw0 : (r, n_a, n_r + n_w)
        B̄_wi⁰ (without the N_j term).
    Cz, Dzu : (n_z, n_a), (n_z, m)
        z = C_z ξ + D_zu u = [e_i; W_u u].
    Er : (n_r, n_r + n_w)
        r = E_r w_a.
    C, Du : (n_y, n), (n_y, m)
        The plant outputs y = C x + D_u u.
    disturbance_names : tuple of n_w str
        The names of w (the last n_w columns of B̄_w⁰), in order.
    """

    A: np.ndarray
    Bu: np.ndarray
    Bw0: np.ndarray
    Cz: np.ndarray
    Dzu: np.ndarray
    Er: np.ndarray
    C: np.ndarray
    Du: np.ndarray
    n: int
    n_m: int
    n_y: int
    ts_model: TSModel
    reference: ReferenceModel
    effort_weight: float
    output_names: tuple[str, ...]
    info: dict = field(default_factory=dict)
    disturbance_names: tuple[str, ...] = ()

    @property
    def r(self) -> int:
        return self.A.shape[0]

    @property
    def n_a(self) -> int:
        return self.A.shape[1]

    @property
    def m(self) -> int:
        return self.Bu.shape[2]

    @property
    def n_wa(self) -> int:
        return self.Bw0.shape[2]

    @property
    def n_r(self) -> int:
        return self.Er.shape[0]

    @property
    def n_w(self) -> int:
        """The number of disturbance inputs w (the columns of w_a after r)."""
        return self.Bw0.shape[2] - self.Er.shape[0]

    def disturbance_columns(self) -> np.ndarray:
        """B̄_wi⁰ restricted to w: (r, n_a, n_w), the same for every j (N_j acts on r only)."""
        return self.Bw0[:, :, self.n_r:]

    @property
    def n_z(self) -> int:
        return self.Cz.shape[0]

    def Bw(self, i: int, N: np.ndarray) -> np.ndarray:
        """B̄_w,ij = B̄_wi⁰ + B̄_ui N_j E_r (numeric)."""
        return self.Bw0[i] + self.Bu[i] @ N @ self.Er

    def Dzw(self, N: np.ndarray) -> np.ndarray:
        return self.Dzu @ N @ self.Er

    def closed_loop(self, i: int, K: np.ndarray, N: np.ndarray):
        """(A_cl, B_cl, C_cl, D_cl) of rule i under the gains (K, N) of one rule."""
        return (self.A[i] + self.Bu[i] @ K, self.Bw(i, N), self.Cz + self.Dzu @ K, self.Dzw(N))

    def partition(self, K: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K_1, K_2, K_3) on (x, x_m, e_i), [C] eq. (7)."""
        n, nm = self.n, self.n_m
        return K[:, :n], K[:, n:n + nm], K[:, n + nm:]


def _diagonal_weights(values: Sequence[float] | None, names: Sequence[str], key: str, what: str) -> np.ndarray:
    """diag(values), one positive finite number per name (None: the identity)."""
    if values is None:
        return np.eye(len(names))
    w = np.asarray(values, dtype=float)
    if w.shape != (len(names),) or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise InvalidInput(f"{key} must be {len(names)} numbers > 0 (one per {what} {list(names)}), "
                           f"got {list(np.atleast_1d(w))}")
    return np.diag(w)


def model_reference(
    ts_model: TSModel,
    reference: ReferenceModel,
    *,
    outputs: Sequence[str] | np.ndarray,
    effort_weight: float = DEFAULT_EFFORT_WEIGHT,
    disturbance: np.ndarray | None = None,
    output_weights: Sequence[float] | None = None,
    input_weights: Sequence[float] | None = None,
    disturbance_input: np.ndarray | None = None,
    disturbance_names: Sequence[str] | None = None,
    rate_weights: dict[str, float] | None = None,
) -> AugmentedTS:
    """Build the augmented system of [C] eq. (1) for every vertex of ``ts_model``.

    Parameters
    ----------
    ts_model : TSModel
    reference : ReferenceModel
    outputs : list of state names, or matrix C (n_y × n)
        The tracked outputs y = C x (the paper: ``["V", "h"]``).
    effort_weight : float
        W_u = effort_weight · I in z = [e_i; W_u u]; 0 gives the paper's
        z = e_i (ill-posed, see the module docstring).  Default 0.1.
    disturbance_input : (n, n_w) or (r, n, n_w) array, optional
        B_w of the plant ẋ = Σβ_i(A_i x + B_ui u + B_wi w): one matrix for every rule or
        one per rule, in SI units of ẋ per unit of w; w_a = [r; w].  γ then bounds the
        frozen loop's gain from [r; w] to z (docs/disturbance_channels.md).
    disturbance_names : sequence of n_w str, optional
        The names of w's entries (default ``w1``, ``w2``, ...), kept in the design's record.
    disturbance : (n, n_w) array, optional
        The same as ``disturbance_input`` (its earlier name; give one of the two).
    rate_weights : {input name: w > 0}, optional
        Adds w·δ̇ to z for the actuator position δ of each named input (a state ``<input>_position``
        of a design model with its lags): δ̇ = a ξ + b u is the model's own row, the same at every
        vertex, so the weight is a high-pass (s·w) weight on the surface's motion with no state of
        its own (docs/disturbance_channels.md, §5).  In the input's unit per second.
    output_weights : sequence of n_y positive numbers, optional
        W_e in z = [W_e e_i; W_u u] (default: the identity): the relative
        price of each tracked output's integrated error.
    input_weights : sequence of m positive numbers, optional
        W_u = effort_weight · diag(input_weights) (default: ones): the relative
        price of each input, in its own unit.  A channel whose tracking needs a
        large steady input (the A310's heading held against the localizer: a
        steady sideslip, held by the rudder) otherwise sets γ ≥ effort_weight ×
        that input's steady gain, and the bound then leaves the other channels
        unconstrained.
    """
    n, m, r = ts_model.n_states, ts_model.n_inputs, ts_model.n_vertices
    if isinstance(outputs, np.ndarray) and outputs.dtype.kind == "f":
        C = np.atleast_2d(outputs.astype(float))
        names = tuple(f"y{i + 1}" for i in range(C.shape[0]))
    else:
        names = tuple(outputs)
        unknown = [s for s in names if s not in ts_model.state_names]
        if unknown:
            raise InvalidInput(f"outputs {unknown} are not states of the TS model {ts_model.state_names}")
        C = np.zeros((len(names), n))
        for k, s in enumerate(names):
            C[k, ts_model.state_names.index(s)] = 1.0
    if C.shape[1] != n:
        raise InvalidInput(f"outputs: C must have {n} columns, got {C.shape}")
    ny = C.shape[0]
    if reference.n_outputs != ny:
        raise InvalidInput(f"the reference model has {reference.n_outputs} outputs, the plant {ny} tracked outputs")
    if not (np.isfinite(effort_weight) and effort_weight >= 0):
        raise InvalidInput(f"effort_weight must be >= 0, got {effort_weight}")
    nm, nr = reference.n_states, reference.n_references
    Bw_p, dnames = _disturbance(disturbance_input, disturbance, disturbance_names, n, r)
    nw = Bw_p.shape[2]
    Du = np.zeros((ny, m))
    na = n + nm + ny
    A = np.zeros((r, na, na))
    A[:, :n, :n] = ts_model.A
    A[:, n:n + nm, n:n + nm] = reference.A_m
    A[:, n + nm:, :n] = C
    A[:, n + nm:, n:n + nm] = -reference.C_m
    Bu = np.zeros((r, na, m))
    Bu[:, :n] = ts_model.B
    Bu[:, n + nm:] = Du
    Bw0 = np.zeros((r, na, nr + nw))
    Bw0[:, :n, nr:] = Bw_p
    Bw0[:, n:n + nm, :nr] = reference.B_m
    Bw0[:, n + nm:, :nr] = -reference.D_m
    Er = np.hstack([np.eye(nr), np.zeros((nr, nw))])
    We = _diagonal_weights(output_weights, names, "output_weights", "output")
    Wu = _diagonal_weights(input_weights, ts_model.input_names, "input_weights", "input")
    if effort_weight > 0:
        Cz = np.vstack([np.hstack([np.zeros((ny, n + nm)), We]), np.zeros((m, na))])
        Dzu = np.vstack([np.zeros((ny, m)), effort_weight * Wu])
    else:
        Cz = np.hstack([np.zeros((ny, n + nm)), We])
        Dzu = np.zeros((ny, m))
    if rate_weights:
        Cr, Dr = _rate_rows(ts_model, rate_weights, na)
        Cz, Dzu = np.vstack([Cz, Cr]), np.vstack([Dzu, Dr])
    return AugmentedTS(A=A, Bu=Bu, Bw0=Bw0, Cz=Cz, Dzu=Dzu, Er=Er, C=C, Du=Du, n=n, n_m=nm, n_y=ny,
                       ts_model=ts_model, reference=reference, effort_weight=float(effort_weight),
                       output_names=names, disturbance_names=dnames)


def _rate_rows(ts: TSModel, weights: dict[str, float], na: int) -> tuple[np.ndarray, np.ndarray]:
    """The rows w·(a ξ + b u) of z for the rate of each weighted input's actuator position."""
    rows_c, rows_d = [], []
    for u, w in weights.items():
        pos = f"{u}_position"
        if u not in ts.input_names:
            raise InvalidInput(f"rate_weights: {u!r} is not an input of the TS model {list(ts.input_names)}")
        if pos not in ts.state_names:
            raise InvalidInput(f"rate_weights: {u!r} has no position state {pos!r} (design with the actuators' "
                               "lags: [lmi] actuator_lags = true)")
        if not (isinstance(w, int | float) and np.isfinite(w) and w > 0):
            raise InvalidInput(f"rate_weights[{u!r}] must be a number > 0, got {w!r}")
        k = ts.state_names.index(pos)
        a, b = ts.A[:, k, :], ts.B[:, k, :]
        if not (np.allclose(a, a[0]) and np.allclose(b, b[0])):
            raise InvalidInput(f"rate_weights: the row of {pos!r} differs between the vertices")
        c = np.zeros(na)
        c[:ts.n_states] = a[0]
        rows_c.append(w * c)
        rows_d.append(w * b[0])
    return np.array(rows_c), np.array(rows_d)


def _disturbance(given: np.ndarray | None, old: np.ndarray | None, names: Sequence[str] | None, n: int,
                 r: int) -> tuple[np.ndarray, tuple[str, ...]]:
    """(B_w per rule (r, n, n_w), the names of w) from model_reference's arguments, checked."""
    if given is not None and old is not None:
        raise InvalidInput("model_reference: give disturbance_input or disturbance (its earlier name), not both")
    Bw = given if given is not None else old
    if Bw is None:
        if names:
            raise InvalidInput(f"disturbance_names {list(names)} given without disturbance_input")
        return np.zeros((r, n, 0)), ()
    Bw = np.asarray(Bw, dtype=float)
    if Bw.ndim == 1:
        Bw = Bw[:, None]
    if Bw.ndim == 2 and Bw.shape[0] == n:
        Bw = np.broadcast_to(Bw, (r, *Bw.shape)).copy()
    if Bw.ndim != 3 or Bw.shape[:2] != (r, n) or Bw.shape[2] == 0:
        raise InvalidInput(f"disturbance_input must be (n, n_w) = ({n}, n_w) or (r, n, n_w) = ({r}, {n}, n_w) "
                           f"with n_w >= 1, got shape {Bw.shape}")
    if not np.all(np.isfinite(Bw)):
        raise InvalidInput("disturbance_input has non-finite entries (NaN or inf)")
    nw = Bw.shape[2]
    labels = tuple(f"w{k + 1}" for k in range(nw)) if names is None else tuple(str(x) for x in names)
    if len(labels) != nw or len(set(labels)) != nw or not all(labels):
        raise InvalidInput(f"disturbance_names must be {nw} distinct non-empty names (one per column of "
                           f"disturbance_input), got {list(labels)}")
    return Bw, labels
