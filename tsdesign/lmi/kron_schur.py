"""The structured Schur complement: LMI blocks whose matrix variables enter as pieces.

A symmetric block F(x) = N(x) + N(x)ᵀ whose half N is a sum of pieces
U Y Vᵀ (:func:`tsdesign.lmi.factored.half_pieces`) has, for the entry e = (k, l)
of Y, the coefficient A_e = g hᵀ + h gᵀ with g = U[:, k], h = V[:, l].  The
HKM Schur entry M_ee' = tr(A_e X A_e' Z) (Z = S⁻¹) is then the sum of four
products of bilinear forms,

.. math::

    (h^T X g')(h'^T Z g) + (g^T X h')(g'^T Z h)
    + (h^T X h')(g'^T Z g) + (g^T X g')(h'^T Z h),

so with W = [U_1 … U_T  V_1 … V_T] (all pieces' columns, a few times the
state dimension) every entry comes from P = Wᵀ X W and Q = Wᵀ Z W.  By the
symmetry of P and Q the first two products have one index layout and the last
two another, so each pair of variables costs two batched matrix products
(contracting over the pairs of their pieces, both P·Q and Q·P) and two
transposed additions: O(s² w + (Σ n)²·T) per block against O(k s³) for the
general formula (k variable entries, s the block size, w = W's width).

The entries are those of the full matrices Y (a symmetric variable's two
entries (k, l), (l, k) are one decision variable): the sums go into a matrix
over all full entries of the problem, reduced once per Schur complement
(:class:`FullEntries`).  Blocks with the same signature (pieces, variable
shapes) are computed together as arrays of shape (blocks, …), and their
contributions to the same pair of variables (R with R in every Θ_ij) are
summed before they are scattered.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

__all__ = ["FullEntries", "KronGroup", "RestColumns", "kron_groups"]



@dataclass
class FullEntries:
    """The full entries of the matrix variables: ``index[vid]`` (n1 × n2) their
    positions, E (N × n) the map from decision variables (x_j = Y_kl)."""

    index: dict[int, np.ndarray]
    E: sp.csr_array

    @classmethod
    def of(cls, vidx: list[np.ndarray], n: int) -> FullEntries:
        index, rows, cols, off = {}, [], [], 0
        for v, idx in enumerate(vidx):
            index[v] = off + np.arange(idx.size).reshape(idx.shape)
            rows.append(index[v].ravel())
            cols.append(idx.ravel())
            off += idx.size
        r, c = np.concatenate(rows), np.concatenate(cols)
        return cls(index, sp.csr_array((np.ones(r.size), (r, c)), shape=(off, n)))

    @property
    def size(self) -> int:
        return int(self.E.shape[0])

    def reduce(self, Mf: np.ndarray) -> np.ndarray:
        """Eᵀ (Mf + Mfᵀ) E: the decision-variable Schur matrix of an
        accumulated upper half over full entries."""
        S = Mf + Mf.T
        return np.asarray(self.E.T @ np.asarray(self.E.T @ S).T)


@dataclass
class _Pair:
    """Two variables (slots a ≤ b) of a signature: where their pieces' columns
    are in W, and which blocks update the same pair of decision variables
    (side by side on the contraction axis, so their sum is part of one
    matrix product)."""

    a: int
    b: int
    shape: tuple[int, int, int, int]   # n1, n2 (slot a's variable), n1', n2' (slot b's)
    ga: slice                          # slot a's U columns in W (T_a pieces × n1)
    ha: slice                          # its V columns (T_a × n2)
    gb: slice
    hb: slice
    blk: np.ndarray | None             # (nd, g) blocks per distinct pair (padding: the zero block); None: all
    rows: np.ndarray                   # (nd, n1 n2) full entries of slot a's variable per distinct pair
    cols: np.ndarray                   # (nd, n1' n2')


def _operand(PQ: np.ndarray, w: int, rows: slice, cols: slice, q_first: bool, blk: np.ndarray | None,
             ta: int, x: int, tb: int, y: int, swap: bool) -> np.ndarray:
    """[P; Q][rows, cols] of every block as a (nd, g·2·T_a·T_b, x·y) contraction
    operand, ordered (block, P/Q, piece of a, piece of b); ``swap``: the rows
    belong to slot b's pieces (T_b × x) and the columns to slot a's (T_a × y)."""
    nd, g = (1, PQ.shape[0] - 1) if blk is None else blk.shape
    out = np.empty((nd, g, 2, ta, tb, x, y))
    for half, off in enumerate((w, 0) if q_first else (0, w)):
        r = slice(off + rows.start, off + rows.stop)
        src = PQ[None, :-1, r, cols] if blk is None else PQ[blk, r, cols]   # (nd, g, rows, cols)
        if swap:
            out[:, :, half] = src.reshape(nd, g, tb, x, ta, y).transpose(0, 1, 4, 2, 3, 5)
        else:
            out[:, :, half] = src.reshape(nd, g, ta, x, tb, y).transpose(0, 1, 2, 4, 3, 5)
    return out.reshape(nd, g * 2 * ta * tb, x * y)


@dataclass
class KronGroup:
    """Blocks of one size with one piece signature."""

    members: np.ndarray       # positions of the blocks in their group
    W: np.ndarray             # (nb, s, w)
    pairs: list[_Pair]
    counts: list[int]         # pieces per slot

    def add_schur(self, Mf: np.ndarray, X: np.ndarray, Z: np.ndarray) -> None:
        """Mf (over full entries, upper half) += the members' matrix-variable part."""
        W = self.W
        nb, _s, w = W.shape
        Wt = W.transpose(0, 2, 1)
        PQ = np.empty((nb + 1, 2 * w, w))
        PQ[nb] = 0.0  # the padding block
        np.matmul(Wt, np.matmul(X, W), out=PQ[:nb, :w])
        np.matmul(Wt, np.matmul(Z, W), out=PQ[:nb, w:])
        for pr in self.pairs:
            n1, n2, m1, m2 = pr.shape
            ta, tb = self.counts[pr.a], self.counts[pr.b]
            # layout A: C[l, K, L, k] = Σ P[h+l, g'+K] Q[h'+L, g+k] + Q[h+l, g'+K] P[h'+L, g+k]
            LA = _operand(PQ, w, pr.ha, pr.gb, False, pr.blk, ta, n2, tb, m1, False)
            RA = _operand(PQ, w, pr.hb, pr.ga, True, pr.blk, ta, m2, tb, n1, True)
            CA = np.matmul(LA.transpose(0, 2, 1), RA).reshape(-1, n2, m1, m2, n1)
            # layout B: C[l, L, K, k] = Σ P[h+l, h'+L] Q[g'+K, g+k] + Q[h+l, h'+L] P[g'+K, g+k]
            LB = _operand(PQ, w, pr.ha, pr.hb, False, pr.blk, ta, n2, tb, m2, False)
            RB = _operand(PQ, w, pr.gb, pr.ga, True, pr.blk, ta, m1, tb, n1, True)
            CB = np.matmul(LB.transpose(0, 2, 1), RB).reshape(-1, n2, m2, m1, n1)
            out = (CA.transpose(0, 4, 1, 2, 3) + CB.transpose(0, 4, 1, 3, 2)).reshape(-1, n1 * n2, m1 * m2)
            if pr.a == pr.b:
                out *= 0.5  # Mf + Mfᵀ restores it
            Mf[pr.rows[:, :, None], pr.cols[:, None, :]] += out  # distinct pairs: disjoint rectangles


def _signature(pieces, vidx):
    slot_of: dict[int, int] = {}
    for v, _U, _V in pieces:
        slot_of.setdefault(v, len(slot_of))
    pieces = sorted(pieces, key=lambda p: slot_of[p[0]])
    shapes = tuple(vidx[v].shape for v in slot_of)
    key = (tuple((slot_of[v], U.shape[1], V.shape[1]) for v, U, V in pieces), shapes)
    return slot_of, pieces, key


def kron_groups(size: int, structs: list[tuple[int, list, dict[int, np.ndarray]]],
                full: FullEntries) -> list[KronGroup]:
    """The KronGroups of one block size from (position, half pieces, variable
    index maps) per block."""
    by_key: dict = {}
    for q, pieces, vidx in structs:
        slot_of, pieces, key = _signature(pieces, vidx)
        by_key.setdefault(key, []).append((q, list(slot_of), pieces))
    out = []
    for members in by_key.values():
        _q, slots, pieces0 = members[0]
        nslot = len(slots)
        W = np.stack([np.concatenate([U for _v, U, _V in p] + [V for _v, _U, V in p], axis=1)
                      for _q, _s, p in members])
        # per slot: its pieces' U columns (g) and V columns (h) in W, contiguous
        slot_index = {v: a for a, v in enumerate(slots)}
        counts = [0] * nslot
        for v, _U, _V in pieces0:
            counts[slot_index[v]] += 1
        shapes = [full.index[v].shape for v in slots]
        gsl, hsl, go = [], [], 0
        ho = sum(U.shape[1] for _v, U, _V in pieces0)
        for a in range(nslot):
            n1, n2 = shapes[a]
            gsl.append(slice(go, go + counts[a] * n1))
            hsl.append(slice(ho, ho + counts[a] * n2))
            go += counts[a] * n1
            ho += counts[a] * n2
        nb = len(members)
        pairs = []
        for a in range(nslot):
            for b in range(a, nslot):
                keys = [(p_slots[a], p_slots[b]) for _q, p_slots, _p in members]
                distinct = list(dict.fromkeys(keys))
                blk = None
                if len(distinct) > 1:
                    groups = [[i for i, k in enumerate(keys) if k == d] for d in distinct]
                    blk = np.full((len(distinct), max(len(x) for x in groups)), nb)  # nb: the zero block
                    for u, x in enumerate(groups):
                        blk[u, :len(x)] = x
                rows = np.stack([full.index[va].ravel() for va, _vb in distinct])
                cols = np.stack([full.index[vb].ravel() for _va, vb in distinct])
                pairs.append(_Pair(a, b, (*shapes[a], *shapes[b]), gsl[a], hsl[a], gsl[b], hsl[b], blk, rows, cols))
        out.append(KronGroup(np.array([m[0] for m in members]), W, pairs, counts))
    return out


@dataclass
class RestColumns:
    """The columns of factored blocks outside their pieces (δ, the margin t):
    M_ir = ⟨A_i, Z A_r X⟩ for every variable i of the block, all blocks of a
    group at once (one batched product and one sparse product)."""

    members: np.ndarray    # (nr,) positions of the blocks in their group
    A: np.ndarray          # (nr, kr, s, s) the rest columns' coefficients (zero padded)
    flat: sp.csr_array     # (Σ k_b, nr·s²) block-diagonal of the blocks' coefficient rows
    row_col: np.ndarray    # (Σ k_b,) global column of each row
    rest_col: np.ndarray   # (Σ k_b, kr) global column of each rest column of the row's block
    mirror: np.ndarray     # (Σ k_b, kr) whether (rest, row) is added too (row not a rest column)

    @classmethod
    def of(cls, size: int, blocks: list[tuple[int, np.ndarray, sp.csr_array, np.ndarray]]) -> RestColumns:
        """From (position, active columns, flat coefficients, rest positions) per block."""
        kr = max(r.size for _q, _a, _f, r in blocks)
        nr = len(blocks)
        A = np.zeros((nr, kr, size, size))
        row_col, rest_col, mirror = [], [], []
        for b, (_q, active, flat, rest) in enumerate(blocks):
            A[b, :rest.size] = flat[rest].toarray().reshape(rest.size, size, size)
            rc = np.zeros(kr, dtype=int)
            rc[:rest.size] = active[rest]
            row_col.append(active)
            rest_col.append(np.broadcast_to(rc, (active.size, kr)))
            m = np.ones((active.size, kr), dtype=bool)
            m[rest] = False
            m[:, rest.size:] = False
            mirror.append(m)
        return cls(np.array([q for q, *_ in blocks]), A, sp.csr_array(sp.block_diag([f for _q, _a, f, _r in blocks])),
                   np.concatenate(row_col), np.concatenate(rest_col), np.concatenate(mirror))

    def add_schur(self, M: np.ndarray, X: np.ndarray, Z: np.ndarray) -> None:
        nr, kr, s, _ = self.A.shape
        G = np.matmul(np.matmul(Z[:, None], self.A), X[:, None])          # Z A_r X
        C = self.flat @ G.reshape(nr, kr, s * s).transpose(0, 2, 1).reshape(nr * s * s, kr)
        n = M.shape[0]
        idx = np.concatenate([(self.row_col[:, None] * n + self.rest_col).ravel(),
                              (self.rest_col * n + self.row_col[:, None])[self.mirror]])
        vals = np.concatenate([C.ravel(), C[self.mirror]])
        M += np.bincount(idx, weights=vals, minlength=n * n).reshape(n, n)
