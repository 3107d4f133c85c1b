"""A net under search: pieces owning faces, changed in transactions that can roll back.

The objective counts templates and boundary length; boundary length is the
total length of joinable edges minus the fold length the pieces keep, so a move
is scored from the pieces it touched alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import UnfoldError
from ..geometry import convex_hull
from .pieces import Context, Piece

#: one piece as :meth:`Solution.copy_pieces` keeps it: (faces, six floats per face y up,
#: parent slot per face, rotation in radians)
CopiedPiece = tuple[list[int], list[tuple], list[int], float]


#: share of a sheet a template's convex hull may take before :func:`hull_waste` counts it
HULL_FREE = 0.25


def hull_waste(piece: Piece) -> float:
    """Sheets of room a template claims beyond its paper: its convex hull's area less its faces'
    (less :data:`HULL_FREE` of a sheet, when more than its faces).

    A sprawling tree of a template leaves its concavities to smaller shapes at best (the
    packer nests by true shape, with a gap and a raster's margin between shapes), so what
    its hull holds beyond its paper is what packs badly (issue 9: bunny-mc1908 at 200 mm,
    36 templates of 2.36 sheets of paper in hulls of 4.69 sheets on 7 pages).
    """
    ctx = piece.ctx
    hull = convex_hull(np.asarray(piece.tracker.points, dtype=np.float64))
    if len(hull) < 3:
        return 0.0
    x, y = hull[:, 0], hull[:, 1]
    hull_area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
    sheet = ctx.w * ctx.h
    paper = sum(ctx.area[f] for f in piece.order)
    return max(0.0, hull_area - max(paper, HULL_FREE * sheet)) / sheet


@dataclass
class _Journal:
    """What one open transaction changed, enough to undo it (mutable: it fills as moves run).

    snap : piece id -> :meth:`Piece.snapshot` taken before the piece first grew
    removed : piece id -> the removed piece
    added : ids of pieces attached in the transaction
    owner : (face, previous owner id) in the order the owners changed
    fold, short : :attr:`Solution.fold_total` and :attr:`Solution.short_fold_total` at the start
    """

    fold: float
    short: int
    snap: dict[int, tuple] = field(default_factory=dict)
    removed: dict[int, Piece] = field(default_factory=dict)
    added: list[int] = field(default_factory=list)
    owner: list[tuple[int, int]] = field(default_factory=list)


class Solution:
    """Pieces covering every face once.

    owner : list (n_faces,) of piece ids; pieces : dict id -> Piece.
    """

    def __init__(self, ctx: Context, pieces: list[Piece]):
        self.ctx = ctx
        mesh = ctx.mesh
        self.joinable_length = float(mesh.edge_length[mesh.edge_faces >= 2].sum())
        self.pieces: dict[int, Piece] = {}
        self.owner = [-1] * ctx.n
        self.next_id = 0
        self.fold_total = 0.0
        self.short_fold_total = 0
        self._journal: _Journal | None = None
        self._outer: list[_Journal] = []
        #: :func:`hull_waste` of the live pieces measured since they last changed, filled only
        #: when :attr:`hull_waste` is read (nothing reads it while ``search.COMPACT_WEIGHT`` is 0);
        #: a change drops its piece's entry, so it never holds more than the live pieces
        self._waste: dict[int, float] = {}
        for p in pieces:
            self._attach(p)

    # --- measures -------------------------------------------------------------
    @property
    def templates(self) -> int:
        return len(self.pieces)

    @property
    def short_seams(self) -> int:
        """Seams too short to carry a tab (0 without tabs)."""
        return self.ctx.n_short - self.short_fold_total

    @property
    def boundary(self) -> float:
        return self.joinable_length - self.fold_total

    @property
    def hull_waste(self) -> float:
        """Sum of :func:`hull_waste` over the pieces (sheets); only pieces changed since the last
        read are measured again."""
        waste = self._waste
        for pid in self.pieces:
            if pid not in waste:
                waste[pid] = hull_waste(self.pieces[pid])
        return sum(waste[pid] for pid in sorted(waste))

    def neighbours(self, pid: int) -> set[int]:
        """Ids of pieces sharing an edge with piece `pid`."""
        nb, owner = self.ctx.nb, self.owner
        out = set()
        for f in self.pieces[pid].order:
            for g in nb[f]:
                if g >= 0:
                    q = owner[g]
                    if q != pid:
                        out.add(q)
        return out

    # --- changes ----------------------------------------------------------------
    def _attach(self, piece: Piece) -> int:
        pid = self.next_id
        self.next_id += 1
        self.pieces[pid] = piece
        for f in piece.order:
            self.owner[f] = pid
        self.fold_total += piece.fold_length
        self.short_fold_total += piece.short_folds
        if self._journal is not None:
            self._journal.added.append(pid)
        return pid

    def begin(self) -> None:
        """Open a transaction (they nest: an inner commit folds into the outer one)."""
        if self._journal is not None:
            self._outer.append(self._journal)
        self._journal = _Journal(self.fold_total, self.short_fold_total)

    def remove(self, pid: int) -> Piece:
        piece = self.pieces.pop(pid)
        self.fold_total -= piece.fold_length
        self.short_fold_total -= piece.short_folds
        self._waste.pop(pid, None)
        if self._journal is not None:
            self._journal.removed[pid] = piece
        return piece

    def add(self, piece: Piece) -> int:
        return self._attach(piece)

    def extend(self, pid: int, g: int, joined) -> None:
        """Add face g to piece `pid` as :meth:`Piece.try_join` returned `joined`."""
        piece = self.pieces[pid]
        j = self._journal
        if j is not None and pid not in j.snap and pid not in j.added:
            j.snap[pid] = piece.snapshot()
        before, short_before = piece.fold_length, piece.short_folds
        coords, px, py, slot = joined
        piece.add(g, coords, px, py, slot)
        self._waste.pop(pid, None)
        self.fold_total += piece.fold_length - before
        self.short_fold_total += piece.short_folds - short_before
        if j is not None:
            j.owner.append((g, self.owner[g]))
        self.owner[g] = pid

    def _close(self, what: str) -> _Journal:
        """End the innermost transaction; returns its journal (the outer one, if any, reopens)."""
        j = self._journal
        if j is None:
            raise UnfoldError(f"optimizer bug: {what} without an open transaction (call begin() first)")
        self._journal = self._outer.pop() if self._outer else None
        return j

    def commit(self) -> None:
        j = self._close("commit")
        up = self._journal
        if up is None:
            return
        for pid, snap in j.snap.items():
            if pid not in up.snap and pid not in up.added:
                up.snap[pid] = snap
        up.added.extend(j.added)
        for pid, piece in j.removed.items():
            if pid not in up.added and pid not in up.removed:
                up.removed[pid] = piece
        up.owner.extend(j.owner)

    def rollback(self) -> None:
        j = self._close("rollback")
        for pid in j.added:
            self.pieces.pop(pid, None)
            self._waste.pop(pid, None)
        for pid, piece in j.removed.items():
            self.pieces[pid] = piece
        for pid, snap in j.snap.items():
            self.pieces[pid].restore(snap)
            self._waste.pop(pid, None)
        for g, old in reversed(j.owner):
            self.owner[g] = old
        for pid, piece in j.removed.items():
            for f in piece.order:
                self.owner[f] = pid
        self.fold_total = j.fold
        self.short_fold_total = j.short

    @property
    def in_transaction(self) -> bool:
        return self._journal is not None

    # --- moves --------------------------------------------------------------------
    def absorb(self, pid: int) -> bool:
        """Move every face of piece `pid` into neighbouring pieces; undo unless all fit.

        Call inside a transaction. Returns whether the piece was dissolved.
        """
        j = self._journal
        if j is None:
            raise UnfoldError("optimizer bug: absorb() outside a transaction could not be undone")
        ctx = self.ctx
        nb, nbs = ctx.nb, ctx.nbs
        piece = self.remove(pid)
        pending = list(piece.order)
        for f in pending:
            self.owner[f] = -1
        for f in pending:
            j.owner.append((f, pid))
        # a join refused here stays refused: pieces only grow while one dissolves, and each
        # refusal (no fit, an overlap, a slit without room) holds for any superset of faces
        refused: set[tuple[int, int]] = set()
        while pending:
            rest = []
            for f in pending:
                row, rows = nb[f], nbs[f]
                done = False
                for k in range(3):
                    g = row[k]
                    if g < 0 or (f, k) in refused:
                        continue
                    q = self.owner[g]
                    if q < 0:
                        continue
                    got = self.pieces[q].try_join(f, k, g, rows[k])
                    if got is None:
                        refused.add((f, k))
                        continue
                    self.extend(q, f, got)
                    done = True
                    break
                if not done:
                    rest.append(f)
            if len(rest) == len(pending):
                return False
            pending = rest
        return True

    def face_arrays(self):
        """For building a net: list of (faces, points y-up, parent, rotation) per piece, in id order."""
        return [self.pieces[pid].arrays() for pid in sorted(self.pieces)]

    def copy_pieces(self) -> list[CopiedPiece]:
        """A cheap frozen copy of the pieces (lists of immutable items); see :func:`arrays_of`."""
        out: list[CopiedPiece] = []
        for pid in sorted(self.pieces):
            p = self.pieces[pid]
            out.append((list(p.order), list(p.tri), list(p.parent), p.tracker.best_orientation()))
        return out


def arrays_of(copied: list[CopiedPiece]):
    """(faces, points y-up, parent, rotation) per piece from :meth:`Solution.copy_pieces`."""
    return [(np.array(o, dtype=np.int64), np.array(t, dtype=np.float64).reshape(-1, 3, 2),
             np.array(par, dtype=np.int64), rot) for o, t, par, rot in copied]
