"""Island merging in edge-priority order (Kruskal style, as Export Paper Model does).

Every face starts as its own island. Joinable edges are visited in order of a
priority (flat and long edges first, convex and concave folds weighted apart);
the two islands on an edge are joined across it when the joined island still
fits the sheet at some orientation and no two of its faces overlap. Unlike
growing one template at a time, islands of any size merge, so few faces are
left stranded.
"""

from __future__ import annotations

import math
import random

import numpy as np

from ..geometry import convex_hull, convex_hull_small, find_fit_angle, grid_insert
from ..unfold.embedding import grid_overlaps, seed_coords
from .pieces import Context, Piece, TabRoom, tab_triangles

#: priority lead of edges too short for a tab over every other edge
SHORT_FIRST = 100.0


class _Island:
    __slots__ = ("faces", "tri", "bbox", "axes", "parent", "grid", "pts", "box", "slot_of")

    def __init__(self, face, coords, cell_inv):
        self.faces = [face]
        self.tri = [coords]
        self.parent = [-1]
        self.slot_of = {face: 0}
        x0, y0, x1, y1, x2, y2 = coords
        self.bbox = [(min(x0, x1, x2), min(y0, y1, y2), max(x0, x1, x2), max(y0, y1, y2))]
        self.axes = [None]        # overlap-test cache, parallel to tri (filled by grid_overlaps)
        self.grid = {}
        grid_insert(self.grid, 0, self.bbox[0], cell_inv)
        self.pts = np.array(coords, dtype=np.float64).reshape(3, 2)
        #: (x0, y0, x1, y1) around every point the island has had: a quick sufficient fit test
        self.box = self.bbox[0]


def joinable_edges(ctx: Context) -> tuple[np.ndarray, ...]:
    """Each joinable edge once, as (f, k, g, j) arrays (face f's side k is face g's side j,
    f * 3 + k < g * 3 + j), with its fold angle and length: (f, k, g, j, angle, length)."""
    mesh = ctx.mesh
    f, k = np.nonzero(mesh.neighbor >= 0)
    g, j = mesh.neighbor[f, k], mesh.neighbor_side[f, k]
    once = f * 3 + k < g * 3 + j
    f, k, g, j = f[once], k[once], g[once], j[once]
    return f, k, g, j, mesh.fold_angle[f, k], mesh.side_length[f, k]


def edge_priorities(ctx: Context, convex: float = 0.5, concave: float = 1.0, length: float = 0.05,
                    noise: float = 0.0, rng: random.Random | None = None, inside: np.ndarray | None = None):
    """Joinable edges as (f, k, g, j) arrays, sorted by priority (join first = lowest).

    inside : optional (n_faces,) bool: only the edges between two such faces (sorted as they
      are among all edges: the noise is drawn for every edge and the sort is stable)
    """
    f, k, g, j, ang, side = ctx.joinable
    if noise > 0 and rng is not None:
        gen = np.random.default_rng(rng.randrange(2 ** 32))
        jitter = noise * gen.random(len(f))
    if inside is not None:
        keep = inside[f] & inside[g]
        f, k, g, j, ang, side = f[keep], k[keep], g[keep], j[keep], ang[keep], side[keep]
        if noise > 0 and rng is not None:
            jitter = jitter[keep]
    pr = np.where(ang > 0, convex * ang, -concave * ang) / math.pi
    pr = pr - length * side / ctx.mean_len
    if ctx.tabs is not None:
        # an edge too short for a tab folds first: left as a seam it would have no glue
        pr = pr - SHORT_FIRST * ctx.short_side[f, k]
    if noise > 0 and rng is not None:
        pr = pr + jitter
    order = np.argsort(pr, kind="stable")
    return f[order], k[order], g[order], j[order]


def kruskal(ctx: Context, convex: float = 0.5, concave: float = 1.0, length: float = 0.05,
            noise: float = 0.0, rng: random.Random | None = None, region=None) -> list[Piece]:
    """Merge islands in edge-priority order; returns the islands as pieces.

    region : optional (r,) face indices to unfold (edges leaving it stay cut); default all faces
    """
    inv = ctx.inv
    eps = ctx.eps
    w, h = ctx.w + ctx.slack, ctx.h + ctx.slack
    thetas = np.array(ctx.thetas)
    cos_t, sin_t = np.cos(thetas), np.sin(thetas)
    faces: range | list[int]
    if region is None:
        faces = range(ctx.n)
        ef, ek, eg, ej = edge_priorities(ctx, convex, concave, length, noise, rng)
    else:
        picked = np.asarray(region, dtype=np.int64)
        inside = np.zeros(ctx.n, dtype=bool)
        inside[picked] = True
        ef, ek, eg, ej = edge_priorities(ctx, convex, concave, length, noise, rng, inside)
        faces = picked.tolist()
    islands = {f: _Island(f, seed_coords(ctx.sl[f]), inv) for f in faces}
    of = {f: f for f in faces}                    # island id (its first face) of each face
    ef, ek, eg, ej = ef.tolist(), ek.tolist(), eg.tolist(), ej.tolist()

    for fa, ka, fb, kb in zip(ef, ek, eg, ej):
        ia, ib = of[fa], of[fb]
        if ia == ib:
            continue
        A, B = islands[ia], islands[ib]
        if len(B.faces) > len(A.faces):             # move the smaller island
            A, B, ia, ib, fa, ka, fb, kb = B, A, ib, ia, fb, kb, fa, ka
        # rigid motion of B's frame onto A's: B's side kb runs opposite to A's side ka
        ca = A.tri[A.slot_of[fa]]
        cb = B.tri[B.slot_of[fb]]
        px, py = ca[2 * ka], ca[2 * ka + 1]                     # A vertex ka   = B vertex kb+1
        qx, qy = ca[2 * ((ka + 1) % 3)], ca[2 * ((ka + 1) % 3) + 1]
        b0x, b0y = cb[2 * kb], cb[2 * kb + 1]                   # B vertex kb -> Q
        b1x, b1y = cb[2 * ((kb + 1) % 3)], cb[2 * ((kb + 1) % 3) + 1]
        rot = math.atan2(py - qy, px - qx) - math.atan2(b1y - b0y, b1x - b0x)
        c, s = math.cos(rot), math.sin(rot)
        tx, ty = qx - (c * b0x - s * b0y), qy - (s * b0x + c * b0y)
        # fit: a box in A's frame round both first (what orientation 0 of the sampled ones
        # sees, or more), then the sampled orientations, the exact search only when close
        bp = B.pts
        around = _moved_box(A.box, bp, c, s, tx, ty)
        allp = None
        if around[2] - around[0] > w or around[3] - around[1] > h:
            allp = _joined_points(A.pts, bp, c, s, tx, ty)
            pu = allp[:, :1] * cos_t + allp[:, 1:2] * sin_t
            pv = allp[:, 1:2] * cos_t - allp[:, :1] * sin_t
            slack = np.maximum(np.ptp(pu, axis=0) - w, np.ptp(pv, axis=0) - h)
            if slack.min() > 0:
                if slack.min() > 0.05 * max(w, h) or find_fit_angle(allp, w, h) is None:
                    continue
        # overlap of B's moved faces with A's
        new_tri = []
        ok = True
        for t in B.tri:
            x0, y0, x1, y1, x2, y2 = t
            m = (c * x0 - s * y0 + tx, s * x0 + c * y0 + ty, c * x1 - s * y1 + tx, s * x1 + c * y1 + ty,
                 c * x2 - s * y2 + tx, s * x2 + c * y2 + ty)
            if grid_overlaps(m, A.grid, A.bbox, A.tri, inv, eps, axes=A.axes):
                ok = False
                break
            new_tri.append((m, (min(m[0], m[2], m[4]), min(m[1], m[3], m[5]),
                                max(m[0], m[2], m[4]), max(m[1], m[3], m[5]))))
        if not ok:
            continue
        if ctx.tabs is not None and not _slits_ok(ctx, A, B, new_tri, of, ia, fa, ka, fb, (c, s, tx, ty)):
            continue
        # join: B's faces follow A's; B's tree hangs from A's face fa
        base = len(A.faces)
        for (m, box), face, par in zip(new_tri, B.faces, B.parent):
            slot = len(A.tri)
            A.tri.append(m)
            A.bbox.append(box)
            A.axes.append(None)
            A.faces.append(face)
            A.slot_of[face] = slot
            A.parent.append(par + base if par >= 0 else -2)
            grid_insert(A.grid, slot, box, inv)
            of[face] = ia
        # re-root B's tree at fb, hanging from fa (parents must be folds: reverse the path root..fb)
        _reroot(A, base, A.slot_of[fb], A.slot_of[fa])
        if allp is None:
            allp = _joined_points(A.pts, bp, c, s, tx, ty)
        A.pts = allp if len(allp) <= 8 else (convex_hull_small(allp) if len(allp) <= 64 else convex_hull(allp))
        A.box = around
        del islands[ib]

    pieces = []
    for isl in islands.values():
        pieces.append(Piece.from_points(ctx, isl.faces, np.array(isl.tri).reshape(-1, 3, 2), _build_order_parent(isl)))
    return pieces


def _moved_box(box, bp: np.ndarray, c: float, s: float, tx: float, ty: float) -> tuple:
    """`box` (x0, y0, x1, y1) grown round the points `bp` (n, 2) float64 moved by the rotation
    (c, s) and translation (tx, ty), each coordinate rounded as :func:`_joined_points` rounds it."""
    x0, y0, x1, y1 = box
    for x, y in bp.tolist():
        mx, my = c * x - s * y + tx, s * x + c * y + ty
        if mx < x0:
            x0 = mx
        if mx > x1:
            x1 = mx
        if my < y0:
            y0 = my
        if my > y1:
            y1 = my
    return x0, y0, x1, y1


def _joined_points(a: np.ndarray, bp: np.ndarray, c: float, s: float, tx: float, ty: float) -> np.ndarray:
    """Points `a` (m, 2) and `bp` (n, 2) moved by rotation (c, s), translation (tx, ty): (m + n, 2)."""
    moved = np.stack([c * bp[:, 0] - s * bp[:, 1] + tx, s * bp[:, 0] + c * bp[:, 1] + ty], axis=1)
    return np.concatenate([a, moved])


def _slits_ok(ctx: Context, A: _Island, B: _Island, new_tri, of, ia, fa, ka, fb, motion) -> bool:
    """Whether joining B onto A (across A's face fa side ka) leaves room for a tab on every other
    edge between them that does not close flat (each becomes a slit inside one template).

    new_tri : B's faces moved into A's frame, (six floats, bbox) in B's order
    motion : (cos, sin, tx, ty) of that move
    """
    room = ctx.tabs
    if room is None:
        return True                                        # no tabs: a slit needs no room
    nb, nbs = ctx.nb, ctx.nbs
    tol = ctx.closes_flat
    for slot, face in enumerate(B.faces):
        row = nb[face]
        for m in range(3):
            h = row[m]
            if h < 0 or of.get(h) != ia or (face == fb and h == fa):
                continue
            cb = new_tri[slot][0]
            ca = A.tri[A.slot_of[h]]
            jj = nbs[face][m]
            m1, j1 = (m + 1) % 3, (jj + 1) % 3
            if (abs(cb[2 * m] - ca[2 * j1]) <= tol and abs(cb[2 * m + 1] - ca[2 * j1 + 1]) <= tol
                    and abs(cb[2 * m1] - ca[2 * jj]) <= tol and abs(cb[2 * m1 + 1] - ca[2 * jj + 1]) <= tol):
                continue                                   # closes flat: a fold
            if not (_tab_clear(ctx, room, A, B, cb, m, -1, slot, motion)
                    or _tab_clear(ctx, room, A, B, ca, jj, A.slot_of[h], -1, motion)):
                return False
    return True


def _tab_clear(ctx: Context, room: TabRoom, A: _Island, B: _Island, coords, k, skip_a, skip_b, motion) -> bool:
    """Whether a smallest tab (sized by `room`) on side k of a face at `coords` (A's frame) clears
    A's faces but slot `skip_a` and B's faces but slot `skip_b` (B tested in its own frame)."""
    c, s, tx, ty = motion
    inv, eps = ctx.inv, ctx.eps
    for t0, t1 in tab_triangles(coords, k, room):
        if grid_overlaps(t0, A.grid, A.bbox, A.tri, inv, eps, skip_a, axes=A.axes) or \
                grid_overlaps(t1, A.grid, A.bbox, A.tri, inv, eps, skip_a, axes=A.axes):
            continue
        back = []
        for t in (t0, t1):
            u = []
            for i in (0, 2, 4):
                x, y = t[i] - tx, t[i + 1] - ty
                u += [c * x + s * y, -s * x + c * y]
            back.append(tuple(u))
        if grid_overlaps(back[0], B.grid, B.bbox, B.tri, inv, eps, skip_b, axes=B.axes) or \
                grid_overlaps(back[1], B.grid, B.bbox, B.tri, inv, eps, skip_b, axes=B.axes):
            continue
        return True
    return False


def _reroot(A: _Island, base: int, new_root: int, hang_from: int) -> None:
    """Make `new_root` (slot in A) the root of the subtree added at `base`, child of `hang_from`."""
    par = A.parent
    # walk from new_root up to the old root (parent -2), reversing the links
    prev = hang_from
    cur = new_root
    while True:
        nxt = par[cur]
        par[cur] = prev
        if nxt == -2:
            break
        prev, cur = cur, nxt


def _build_order_parent(isl: _Island) -> list[int]:
    """Parents as slots (the tree is already stored by slot); -1 for the root."""
    return [p if p >= 0 else -1 for p in isl.parent]
