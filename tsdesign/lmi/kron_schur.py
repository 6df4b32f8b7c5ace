"""The structured Schur complement: LMI blocks whose matrix variables enter as pieces.

A symmetric block F(x) = N(x) + N(x)ᵀ whose half N is a sum of pieces
U Y Vᵀ (:class:`tsdesign.lmi.factored.PieceGroups`) has, for the entry
e = (k, l) of Y, the coefficient A_e = g hᵀ + h gᵀ with g = U[:, k],
h = V[:, l].  The HKM Schur entry M_ee' = tr(A_e X A_e' Z) (Z = S⁻¹) is
then the sum of four products of bilinear forms,

.. math::

    (h^T X g')(h'^T Z g) + (g^T X h')(g'^T Z h)
    + (h^T X h')(g'^T Z g) + (g^T X g')(h'^T Z h),

so with W = [U_1 … U_T  V_1 … V_T] (all pieces' columns) every entry comes
from P = Wᵀ X W and Q = Wᵀ Z W.  By the symmetry of P and Q the first two
products have one index layout and the last two another, so each pair of
variables costs two batched matrix products, contracting over the pairs of
their pieces (P·Q and Q·P) and over the blocks that update the same pair of
decision variables (R with R in every Θ_ij): O(s² n_D + (Σ n)²·T) per block
against O(k s³) for the general formula (k variable entries, s the block
size).  Most columns of W are scaled unit vectors (the block positions), so P
and Q come from Bᵀ X B with the basis B = [D, I] (D: the other distinct
columns).

A symmetric variable's entries (k, l) and (l, k) are one decision variable:
their rows and columns are added before the result is scattered.  Blocks
with the same signature (pieces, variable shapes) are computed together as
arrays of shape (blocks, …); all gathers are precomputed flat indices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

__all__ = ["KronGroup", "RestColumns", "kron_groups"]


@dataclass
class _Operand:
    """One contraction operand: entries of [P; Q] of the padded blocks at
    ``index`` (flat), times ``scale``, shaped (nd, C, x·y)."""

    index: np.ndarray         # (nd, C·x·y) flat indices into PQ
    scale: np.ndarray | None  # the same shape; None: all ones

    def take(self, PQflat: np.ndarray) -> np.ndarray:
        out = PQflat.take(self.index)
        if self.scale is not None:
            out *= self.scale  # in place: a second large temporary costs more than the product
        return out


@dataclass
class _Pair:
    """Two variables (slots a ≤ b) of a signature, both layouts."""

    same: bool
    shape: tuple[int, int, int, int]   # n1, n2 (slot a's variable), n1', n2' (slot b's)
    ops: tuple[_Operand, _Operand, _Operand, _Operand]  # left A, right A, left B, right B
    red_a: tuple[np.ndarray, np.ndarray, np.ndarray] | None  # symmetric variable: (first, offdiag pos, mirror)
    red_b: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    rows: np.ndarray                   # (nd, x_a) decision variables of slot a's variable per distinct pair
    cols: np.ndarray                   # (nd, x_b)
    ranges: list[tuple[slice, slice]] | None = None  # the same as slices, when every one is contiguous

    def __post_init__(self) -> None:
        def contiguous(ix):
            return bool(np.all(np.diff(ix, axis=1) == 1))

        if contiguous(self.rows) and contiguous(self.cols):
            xa, xb = self.rows.shape[1], self.cols.shape[1]
            self.ranges = [(slice(int(r), int(r) + xa), slice(int(c), int(c) + xb))
                           for r, c in zip(self.rows[:, 0], self.cols[:, 0], strict=True)]


def _reduce(out: np.ndarray, red, axis: int) -> np.ndarray:
    """Add the rows (axis 1) or columns (axis 2) of a symmetric variable's
    mirrored entries: one per decision variable."""
    if red is None:
        return out
    first, off, mirror = red
    r = out.take(first, axis=axis)
    if axis == 1:
        r[:, off] += out[:, mirror]
    else:
        r[:, :, off] += out[:, :, mirror]
    return r


@dataclass
class KronGroup:
    """Blocks of one size with one piece signature.  W's columns are scaled
    columns of a basis B = [D, I_s], so P = Wᵀ X W comes from
    Bᵀ X B = [[Dᵀ X D, Dᵀ X], [X D, X]]."""

    members: np.ndarray       # positions of the blocks in their group
    D: np.ndarray             # (nb, s, n_D)
    pairs: list[_Pair]

    def add_schur(self, M: np.ndarray, X: np.ndarray, Z: np.ndarray) -> None:
        """M += the members' matrix-variable part, in the form whose symmetric
        part ½(M + Mᵀ) is the contribution (a pair of distinct variables is
        added in one triangle, twice)."""
        D = self.D
        nb, s, nD = D.shape
        nB = nD + s
        PQ = np.empty((nb + 1, 2 * nB, nB))
        PQ[nb] = 0.0  # the padding block
        for off, Y in ((0, X), (nB, Z)):
            YD = np.matmul(Y, D)
            np.matmul(D.transpose(0, 2, 1), YD, out=PQ[:nb, off:off + nD, :nD])
            PQ[:nb, off:off + nD, nD:] = YD.transpose(0, 2, 1)
            PQ[:nb, off + nD:off + nB, :nD] = YD
            PQ[:nb, off + nD:off + nB, nD:] = Y
        flat = PQ.ravel()
        for pr in self.pairs:
            n1, n2, m1, m2 = pr.shape
            LA, RA, LB, RB = (o.take(flat) for o in pr.ops)
            nd = LA.shape[0]
            # layout A: C[l, K, L, k] = Σ P[h+l, g'+K] Q[h'+L, g+k] + Q[h+l, g'+K] P[h'+L, g+k]
            CA = np.matmul(LA.reshape(nd, -1, n2 * m1).transpose(0, 2, 1), RA.reshape(nd, -1, m2 * n1))
            # layout B: C[l, L, K, k] = Σ P[h+l, h'+L] Q[g'+K, g+k] + Q[h+l, h'+L] P[g'+K, g+k]
            CB = np.matmul(LB.reshape(nd, -1, n2 * m2).transpose(0, 2, 1), RB.reshape(nd, -1, m1 * n1))
            out = (CA.reshape(nd, n2, m1, m2, n1).transpose(0, 4, 1, 2, 3)
                   + CB.reshape(nd, n2, m2, m1, n1).transpose(0, 4, 1, 3, 2)).reshape(nd, n1 * n2, m1 * m2)
            out = _reduce(_reduce(out, pr.red_a, 1), pr.red_b, 2)
            if not pr.same:
                out *= 2.0  # ½(M + Mᵀ) restores it
            if pr.ranges is not None:  # (slices: a fancy-index update costs several times more)
                for u, (rs, cs) in enumerate(pr.ranges):
                    M[rs, cs] += out[u]
            else:
                M[pr.rows[:, :, None], pr.cols[:, None, :]] += out  # distinct pairs: disjoint rectangles


def _basis(W: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """W (nb, s, w) = B Σ: (D, the basis column of each column of W, its scale
    per block with a last row of ones for the padding block)."""
    nb, s, w = W.shape
    nz = W != 0
    pos = np.argmax(nz, axis=1)                            # (nb, w) row of the first nonzero
    unit = np.all(nz.sum(axis=1) == 1, axis=0) & np.all(pos == pos[:1], axis=0)
    dense: dict[bytes, int] = {}
    basis = np.zeros(w, dtype=np.int64)
    sigma = np.ones((nb + 1, w))
    cols = []
    for j in np.flatnonzero(~unit):
        key = W[:, :, j].tobytes()
        if key not in dense:
            dense[key] = len(cols)
            cols.append(W[:, :, j])
        basis[j] = dense[key]
    nD = len(cols)
    basis[unit] = nD + pos[0, unit]
    sigma[:nb, unit] = W[np.arange(nb)[:, None], pos[:, unit], np.flatnonzero(unit)[None, :]]
    D = np.stack(cols, axis=2) if cols else np.zeros((nb, s, 0))
    return D, basis, sigma


def _pattern(idx: np.ndarray):
    """(first, offdiag positions, mirror) of a variable whose index map repeats
    entries (symmetric), or None: x_j's full entries are first[j] and, for
    j in offdiag, mirror."""
    flat = idx.ravel()
    uniq, first = np.unique(flat, return_index=True)
    if uniq.size == flat.size:
        return None
    mirror = np.full(uniq.size, -1)
    for j, u in enumerate(uniq):
        where = np.flatnonzero(flat == u)
        if where.size > 2:
            raise RuntimeError("a variable entry repeated more than twice")
        if where.size == 2:
            mirror[j] = where[1]
    off = np.flatnonzero(mirror >= 0)
    return first, off, mirror[off]


def kron_groups(size: int, structs: list[tuple[int, list, dict[int, np.ndarray]]]) -> list[KronGroup]:
    """The KronGroups of one block size from (position, half pieces, variable
    index maps) per block."""
    patterns: dict[int, tuple] = {}
    by_key: dict = {}
    for q, pieces, vidx in structs:
        slot_of: dict[int, int] = {}
        for v, _U, _V in pieces:
            slot_of.setdefault(v, len(slot_of))
            if v not in patterns:
                patterns[v] = (vidx[v].shape, _pattern(vidx[v]))
        pieces = sorted(pieces, key=lambda p: slot_of[p[0]])
        key = (tuple((slot_of[v], U.shape[1], V.shape[1]) for v, U, V in pieces),
               tuple((patterns[v][0], None if patterns[v][1] is None else patterns[v][1][0].tobytes())
                     for v in slot_of))
        by_key.setdefault(key, []).append((q, list(slot_of), pieces, vidx))
    return [_kron_group(members, patterns) for members in by_key.values()]


def _kron_group(members, patterns) -> KronGroup:
    _q, slots, pieces0, _vidx = members[0]
    nslot = len(slots)
    W = np.stack([np.concatenate([U for _v, U, _V in p] + [V for _v, _U, V in p], axis=1)
                  for _q, _s, p, _vi in members])
    D, basis, sigma = _basis(W)
    nb, s, nD = D.shape
    nB = nD + s
    # per slot: its pieces' U columns (g) and V columns (h) in W, contiguous
    slot_index = {v: a for a, v in enumerate(slots)}
    counts = [0] * nslot
    for v, _U, _V in pieces0:
        counts[slot_index[v]] += 1
    shapes = [patterns[v][0] for v in slots]
    gcol, hcol, go = [], [], 0
    ho = sum(U.shape[1] for _v, U, _V in pieces0)
    for a in range(nslot):
        n1, n2 = shapes[a]
        gcol.append(np.arange(go, go + counts[a] * n1).reshape(counts[a], n1))
        hcol.append(np.arange(ho, ho + counts[a] * n2).reshape(counts[a], n2))
        go += counts[a] * n1
        ho += counts[a] * n2
    pairs = []
    for a in range(nslot):
        for b in range(a, nslot):
            by_pair: dict[tuple[int, int], list[int]] = {}
            for i, (_q, p_slots, _p, _vi) in enumerate(members):
                by_pair.setdefault((p_slots[a], p_slots[b]), []).append(i)
            distinct, groups = list(by_pair), list(by_pair.values())
            blk = np.full((len(distinct), max(len(x) for x in groups)), nb)  # nb: the zero block
            for u, x in enumerate(groups):
                blk[u, :len(x)] = x

            ops = tuple(_operand(r, c, q_first, of_b, blk, basis, sigma, nB) for r, c, q_first, of_b in (
                (hcol[a], gcol[b], False, False),   # left A: P/Q[h + l, g' + K]
                (hcol[b], gcol[a], True, True),     # right A: Q/P[h' + L, g + k]
                (hcol[a], hcol[b], False, False),   # left B: P/Q[h + l, h' + L]
                (gcol[b], gcol[a], True, True)))    # right B: Q/P[g' + K, g + k]
            rows = np.stack([_decision(members[groups[u][0]][3], va, patterns) for u, (va, _vb) in enumerate(distinct)])
            cols = np.stack([_decision(members[groups[u][0]][3], vb, patterns) for u, (_va, vb) in enumerate(distinct)])
            pairs.append(_Pair(a == b, (*shapes[a], *shapes[b]), ops, patterns[slots[a]][1], patterns[slots[b]][1],
                               rows, cols))
    return KronGroup(np.array([m[0] for m in members]), D, pairs)


def _operand(rows: np.ndarray, cols: np.ndarray, q_first: bool, rows_of_b: bool, blk: np.ndarray,
             basis: np.ndarray, sigma: np.ndarray, nB: int) -> _Operand:
    """The entries (block, P/Q, t_a, t_b, x, y) of [P; Q] at W's rows ``rows``
    (pieces × x) and columns ``cols`` (pieces × y) as flat indices into the
    padded (nb + 1, 2 n_B, n_B) array and scales; ``rows_of_b``: the rows are
    slot b's pieces (and the columns slot a's)."""
    if rows_of_b:  # entry (t_a, t_b, x, y) ← rows[t_b, x], cols[t_a, y]
        (tb, x), (ta, y) = rows.shape, cols.shape
        Rw = np.broadcast_to(rows[None, :, :, None], (ta, tb, x, 1))
        Cw = np.broadcast_to(cols[:, None, None, :], (ta, tb, 1, y))
    else:          # ← rows[t_a, x], cols[t_b, y]
        (ta, x), (tb, y) = rows.shape, cols.shape
        Rw = np.broadcast_to(rows[:, None, :, None], (ta, tb, x, 1))
        Cw = np.broadcast_to(cols[None, :, None, :], (ta, tb, 1, y))
    halves = (nB, 0) if q_first else (0, nB)
    rr = np.stack([off + basis[Rw] for off in halves])[None, None]   # (1, 1, 2, T_a, T_b, x, 1)
    cc = basis[Cw][None, None, None]                               # (1, 1, 1, T_a, T_b, 1, y)
    bb = blk[:, :, None, None, None, None, None]                   # (nd, g, 1, 1, 1, 1, 1)
    index = bb * (2 * nB * nB) + rr * nB + cc                      # (nd, g, 2, T_a, T_b, x, y)
    scale = sigma[bb, Rw[None, None, None]] * sigma[bb, Cw[None, None, None]]
    nd = blk.shape[0]
    # (int64: numpy converts narrower indices on every take, measured 25 % slower with int32)
    full = np.broadcast_to(scale, index.shape).reshape(nd, -1)
    return _Operand(index.reshape(nd, -1), None if np.all(full == 1.0) else full.copy())


def _decision(vidx: dict[int, np.ndarray], v: int, patterns) -> np.ndarray:
    """The decision-variable columns of variable v, one per entry after the reduction."""
    idx = vidx[v].ravel()
    pat = patterns[v][1]
    return idx if pat is None else idx[pat[0]]


@dataclass
class RestColumns:
    """The columns of factored blocks outside their pieces (δ, the margin t):
    M_xr = Σ_b ⟨A_bx, Z_b A_br X_b⟩ for every variable x, one sparse product
    with the group's coefficient rows per group (G_r stacks Z_b A_br X_b over
    the blocks that have r among their rest columns, zero elsewhere)."""

    members: np.ndarray    # (nr,) positions of the blocks in their group
    A: np.ndarray          # (nr, kr, s, s) the rest columns' coefficients (zero padded)
    slot: np.ndarray       # (nr, kr) which of ``cols`` each is (−1: padding)
    cols: np.ndarray       # (n_r,) the distinct rest columns
    n_blocks: int          # blocks in the group

    @classmethod
    def of(cls, size: int, n_blocks: int, blocks: list[tuple[int, np.ndarray, sp.csr_array, np.ndarray]]
           ) -> RestColumns:
        """From (position, active columns, flat coefficients, rest positions) per block."""
        kr = max(r.size for _q, _a, _f, r in blocks)
        cols = np.unique(np.concatenate([a[r] for _q, a, _f, r in blocks]))
        A = np.zeros((len(blocks), kr, size, size))
        slot = np.full((len(blocks), kr), -1)
        for b, (_q, active, flat, rest) in enumerate(blocks):
            A[b, :rest.size] = flat[rest].toarray().reshape(rest.size, size, size)
            slot[b, :rest.size] = np.searchsorted(cols, active[rest])
        return cls(np.array([q for q, *_ in blocks]), A, slot, cols, n_blocks)

    def add_schur(self, M: np.ndarray, X: np.ndarray, Z: np.ndarray, rows_t: sp.csr_array) -> None:
        """M += the rest columns and rows (``rows_t``: the group's Σ_b ⟨A_bx, ·⟩ map)."""
        nr, kr, s, _ = self.A.shape
        G = np.matmul(np.matmul(Z[:, None], self.A), X[:, None]).reshape(nr, kr, s * s)  # Z A_r X
        Gfull = np.zeros((self.n_blocks, s * s, self.cols.size))
        for j in range(kr):
            used = self.slot[:, j] >= 0
            Gfull[self.members[used], :, self.slot[used, j]] = G[used, j]
        C = rows_t @ Gfull.reshape(self.n_blocks * s * s, self.cols.size)            # (n, n_r)
        M[:, self.cols] += C
        other = np.ones(M.shape[0], dtype=bool)
        other[self.cols] = False
        M[np.ix_(self.cols, np.flatnonzero(other))] += C[other].T
