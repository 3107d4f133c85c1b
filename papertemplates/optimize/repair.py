"""Folding seams too short for a tab by moving one face across (with tabs; issue 9).

A seam shorter than the smallest tab is a seam without glue. The face on one side of such a
seam can move to the template across: it joins there across the short edge, which becomes a
fold, its other sides with its old template become cuts, and the faces of its old template
that only it joined to the rest move with it. The move is kept when it leaves fewer
short seams, no more templates (a template of that one face disappears) and costs no more
with short seams weighted :data:`REPAIR_SHORT_WEIGHT` mean edge lengths: a long cut with a
tab for a seam no tab fits.
"""

from __future__ import annotations

import numpy as np

from .pieces import Piece, side_to, sides_coincide
from .solution import Solution

#: mean edge lengths one seam too short for a tab costs when a repair weighs it against the
#: cut length it adds (the search weighs it 1: :data:`~.search.SHORT_WEIGHT`)
REPAIR_SHORT_WEIGHT = 3.0

#: most faces a repair moves with the face on a short seam (the part of its template that only
#: that face joined to the rest)
BRANCH_LIMIT = 40

#: passes over the short seams (a move can open another)
REPAIR_PASSES = 2


def _folds_of(piece: Piece, slot: int):
    """Slots of the faces joined to the face at `slot` by a fold (the shared side's ends
    coincide in the piece's frame, as :meth:`Piece._insert` counts a fold)."""
    ctx = piece.ctx
    face, coords = piece.order[slot], piece.tri[slot]
    row, rows, eps = ctx.nb[face], ctx.nbs[face], ctx.coincident
    for m in range(3):
        q = piece.slot_of.get(row[m], -1) if row[m] >= 0 else -1
        if q < 0:
            continue
        if sides_coincide(coords, m, piece.tri[q], rows[m], eps):
            yield q


def _split_at(piece: Piece, face: int) -> tuple[list[int], list[int], list[int]]:
    """The piece cut at its face `face`: (slots that stay, breadth first over folds from the
    largest part left, parent slot of each in that list or -1; slots that leave with the face,
    breadth first from it, the face first). The part that stays is the largest of those the
    folds still join once the face is gone; the others leave with it."""
    gone = piece.slot_of[face]
    seen = {gone}
    parts = []
    for q in _folds_of(piece, gone):
        if q in seen:
            continue
        seen.add(q)
        part = [q]
        for s in part:                                # breadth first; grows as it goes
            for r in _folds_of(piece, s):
                if r not in seen:
                    seen.add(r)
                    part.append(r)
        parts.append(part)
    if not parts:
        return [], [], [gone]
    stay = max(parts, key=len)                        # the first of the largest: deterministic
    inside = set(stay)
    parent_of = {stay[0]: -1}
    order = [stay[0]]
    for s in order:
        for q in _folds_of(piece, s):
            if q in inside and q not in parent_of:
                parent_of[q] = s
                order.append(q)
    where = {s: i for i, s in enumerate(order)}
    parents = [where[parent_of[s]] if parent_of[s] >= 0 else -1 for s in order]
    leave = [gone] + [s for part in parts if part is not stay for s in part]
    return order, parents, leave


def _rebuilt(piece: Piece, order: list[int], parents: list[int]) -> Piece:
    """The faces at `order` (slots of `piece`) as a piece in the same frame, fold tree `parents`."""
    pts = np.array([piece.tri[s] for s in order], dtype=np.float64).reshape(-1, 3, 2)
    return Piece.from_points(piece.ctx, [piece.order[s] for s in order], pts, parents)


def _cost(sol: Solution, weight: float, per_template: float) -> float:
    return sol.boundary + sol.ctx.mean_len * (per_template * sol.templates + weight * sol.short_seams)


def move_face(sol: Solution, g: int, f: int) -> bool:
    """Move face g out of its template into face f's template, joined across the side they
    share, inside a transaction the caller opened. Faces of g's template that only g joined
    to the rest (the smaller parts left once g is gone, at most :data:`BRANCH_LIMIT` faces)
    move with it, each joined across a side it shares with a face moved before it (breadth
    first, so mostly the fold it had). False when something does not fit,
    overlaps or closes a slit there (the caller rolls back)."""
    ctx = sol.ctx
    q, p = sol.owner[g], sol.owner[f]
    if q == p or q < 0 or p < 0:
        return False
    target = sol.pieces[p]
    j = side_to(ctx.nb, g, f)
    got = target.try_join(g, j, f, ctx.nbs[g][j])
    if got is None:
        return False
    old = sol.pieces[q]
    order, parents, leave = _split_at(old, g)
    if len(leave) > BRANCH_LIMIT:
        return False
    sol.remove(q)
    if order:
        sol.add(_rebuilt(old, order, parents))
    sol.extend(p, g, got)
    # the rest of the branch, breadth first from g: each across a side to a face already moved
    moved = {g}
    pending = [old.order[s] for s in leave[1:]]
    while pending:
        rest = []
        for h in pending:
            for m in range(3):
                e = ctx.nb[h][m]
                if e in moved:
                    joined = target.try_join(h, m, e, ctx.nbs[h][m])
                    if joined is not None:
                        sol.extend(p, h, joined)
                        moved.add(h)
                        break
            else:
                rest.append(h)
        if len(rest) == len(pending):
            return False
        pending = rest
    return True


def fold_short_seams(sol: Solution, per_template: float, weight: float = REPAIR_SHORT_WEIGHT,
                     passes: int = REPAIR_PASSES) -> int:
    """Move faces across seams too short for a tab where that pays (see the module docstring);
    `per_template` is what a template costs in mean edge lengths (the search's weight with tabs).
    Returns how many moves were kept. Deterministic: seams in the order of
    :attr:`~.pieces.Context.short_pairs`, the lower face moved first."""
    kept = 0
    for _ in range(passes):
        before = kept
        for a, b in sol.ctx.short_pairs:
            for g, f in ((a, b), (b, a)):
                if sol.owner[g] == sol.owner[f]:
                    break
                templates, short, cost = sol.templates, sol.short_seams, _cost(sol, weight, per_template)
                sol.begin()
                if (move_face(sol, g, f) and sol.short_seams < short and sol.templates <= templates
                        and _cost(sol, weight, per_template) <= cost + 1e-9 * abs(cost)):
                    sol.commit()
                    kept += 1
                    break
                sol.rollback()
        if kept == before:
            break
    return kept
