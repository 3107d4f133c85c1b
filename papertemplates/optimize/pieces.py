"""Growing templates with edge priorities, restricted to a set of faces.

The same geometry as :mod:`papertemplates.unfold.grow` (embedding of 2.2,
bounding test of 2.1 through :class:`~papertemplates.unfold.orientations.OrientationTracker`,
separating-axis overlap test on a spatial hash), but organised for search:

* a :class:`Piece` is one template in its own unfolding frame (y up, faces
  counter-clockwise) that can be grown, tested, snapshotted and rolled back;
* :func:`grow_region` grows pieces over any set of free faces, with a weighted
  priority (shared edge length, flatness of the fold, how many sides the face
  already shares with the piece, distance from the piece's centre) and a seed
  policy that starts new pieces where the free region is most confined, so few
  stranded faces are left behind.

Every piece keeps the total 3-D length of its folds, so the boundary length of
a set of pieces is known without rebuilding a net.
"""

from __future__ import annotations

import heapq
import math
import random
from dataclasses import dataclass

import numpy as np

from ..geometry import convex_hull, find_fit_angle, grid_remove_last, triangles_overlap
from ..mesh import Mesh
from ..tolerance import TOL, Tolerance
from ..unfold.embedding import bbox_of, embed, grid_insert, grid_overlaps, seed_coords
from ..unfold.net import Sheet
from ..unfold.orientations import OrientationTracker, sample_orientations


@dataclass(frozen=True)
class TabRoom:
    """The smallest glue tab the fabrication may place on a seam, in mesh units (mm when
    the optimizer runs inside ``fab``).

    min_length : shortest seam that can carry a tab (the profile's ``tabs.min_length``, or
      longer where a ``min_width`` tab with the profile's side angle needs more base)
    min_width : how far that tab reaches out from the seam
    run : how far each side of that tab leans in along the seam
    """

    min_length: float
    min_width: float
    run: float
    #: whether a tab may leave part of its seam bare (pulled back from one end)
    pull_back: bool = True
    #: mesh edges that fold first and count against the objective as an edge too short for a
    #: tab does (the fabrication's seams whose faces have no room for the seam id)
    fold_first: frozenset[int] = frozenset()

    @staticmethod
    def of(min_length: float, min_width: float, angle_deg: float, pull_back: bool = True) -> "TabRoom":
        """From the profile's tab bounds; `angle_deg` the steepest side the fabrication tries.
        The fabrication keeps a tab's top at least a fifth of
        its base (see :func:`papertemplates.fabricate.tabs.candidate_shapes`), so a
        `min_width` tab leaning at `angle_deg` needs a base of ``2.5 * run``."""
        run = 0.0 if angle_deg >= 89.999 else min_width / math.tan(math.radians(angle_deg))
        return TabRoom(max(min_length, 2.5 * run), min_width, run, pull_back)


def tab_triangles(c, k: int, room: TabRoom) -> list[tuple[tuple, tuple]]:
    """The smallest tabs tried on side k of a placed face, each as two triangles (six floats).

    c : the face's six coordinates. Tried: the whole side, and pulled back from either end
    (room at the mouth of a narrow V), as :mod:`papertemplates.fabricate.tabs` does.
    Empty when the side is too short to carry a tab."""
    k1, k2 = (k + 1) % 3, (k + 2) % 3
    ax, ay, bx, by = c[2 * k], c[2 * k + 1], c[2 * k1], c[2 * k1 + 1]
    dx, dy = bx - ax, by - ay
    L = math.hypot(dx, dy)
    if L < room.min_length or L == 0.0:
        return []
    dx, dy = dx / L, dy / L
    nx, ny = dy, -dx
    if nx * (c[2 * k2] - ax) + ny * (c[2 * k2 + 1] - ay) > 0:     # outwards: away from the third vertex
        nx, ny = -nx, -ny
    w, r = room.min_width, room.run
    out = []
    for s0, s1 in ((0.0, 0.0), (L - room.min_length, 0.0), (0.0, L - room.min_length)):
        p0x, p0y = ax + dx * s0, ay + dy * s0
        p1x, p1y = bx - dx * s1, by - dy * s1
        p2x, p2y = p1x + nx * w - dx * r, p1y + ny * w - dy * r
        p3x, p3y = p0x + nx * w + dx * r, p0y + ny * w + dy * r
        out.append(((p0x, p0y, p1x, p1y, p2x, p2y), (p0x, p0y, p2x, p2y, p3x, p3y)))
        if L - room.min_length < 1e-9 or not room.pull_back:
            break
    return out


def sides_coincide(coords, m: int, c, jj: int, eps: float) -> bool:
    """Whether side `m` of a laid-flat face (six floats `coords`) lies on side `jj` of its
    neighbour's `c`, end to end within `eps` (the two faces close flat there: a fold)."""
    m1, j1 = (m + 1) % 3, (jj + 1) % 3
    return (abs(coords[2 * m] - c[2 * j1]) <= eps and abs(coords[2 * m + 1] - c[2 * j1 + 1]) <= eps
            and abs(coords[2 * m1] - c[2 * jj]) <= eps and abs(coords[2 * m1 + 1] - c[2 * jj + 1]) <= eps)


@dataclass(frozen=True)
class Priority:
    """Weights of the candidate score (higher score joins first).

    length : shared edge length / mean edge length (the paper's strategy 1)
    flat : 1 - |dihedral| / pi of the shared edge (EPM-style: cut sharp edges)
    close : per extra side the face already shares with the piece (closes fans)
    compact : distance of the new vertex from the piece's centre / sheet diagonal
    noise : uniform random jitter, for diversity
    seeds : 'confined' (start where the free region is most enclosed) or 'queue'
      (the paper's L_todo order)
    """

    length: float = 1.0
    flat: float = 0.0
    close: float = 0.0
    compact: float = 0.0
    noise: float = 0.0
    seeds: str = "confined"

    @staticmethod
    def random(rng: random.Random) -> "Priority":
        return Priority(
            length=rng.uniform(0.0, 1.5),
            flat=rng.uniform(0.0, 2.0),
            close=rng.uniform(0.0, 3.0),
            compact=rng.choice((0.0, rng.uniform(0.0, 8.0), rng.uniform(0.0, 30.0))),
            noise=rng.choice((0.0, 0.0, rng.uniform(0.0, 0.5))),
            seeds=rng.choice(("confined", "confined", "queue")),
        )


def mean_edge_length(mesh: Mesh) -> float:
    """The unit of the search's costs: the mean length of the joinable sides (each inner edge
    counted from both of its faces); 1.0 on a mesh with no joinable side. The judge of the
    finished nets (``fabricate/build.py _fewest_pieces``) weighs in the same unit."""
    joinable = mesh.side_length[mesh.neighbor >= 0]
    return float(joinable.mean()) if len(joinable) else 1.0


class Context:
    """Per-mesh, per-sheet constants shared by all pieces (plain Python lists for speed)."""

    def __init__(self, mesh: Mesh, sheet: Sheet, angles: str = "exact", n_angles: int = 20,
                 tol: Tolerance = TOL, tabs: TabRoom | None = None):
        self.mesh = mesh
        #: with tabs: joins that close a slit no tab fits are refused, short edges fold first
        self.tabs = tabs
        self.short_len = tabs.min_length if tabs is not None else 0.0
        self.sheet = sheet
        self.n = mesh.n_faces
        self.w, self.h = sheet.width, sheet.height
        scale = max(self.w, self.h)
        self.eps = tol.length("overlap", scale)
        self.slack = tol.length("inside", scale)
        self.coincident = tol.length("coincident", scale)
        #: a fan may close round a vertex only this exactly: a gap the fold test still calls
        #: closed but a cut outline shows as a hairline slit would be neither fold nor seam
        self.closes_flat = 1e-3 * self.coincident
        self.thetas = sample_orientations(angles, n_angles)
        self.exact = angles == "exact"
        self.nb = mesh.neighbor.tolist()
        self.nbs = mesh.neighbor_side.tolist()
        self.sl = mesh.side_length.tolist()
        self.area = mesh.area.tolist()
        flat = 1.0 - np.abs(mesh.fold_angle) / math.pi
        self.flat = flat.tolist()
        self.mean_len = mean_edge_length(mesh)
        self.diag = math.hypot(self.w, self.h)
        med = float(np.median(mesh.side_length)) if self.n else 1.0
        self.cell = max(2.0 * med, scale / 256.0)
        self.inv = 1.0 / self.cell
        # faces with a side that can never join count as enclosed there
        self.closed_sides = (mesh.neighbor < 0).sum(axis=1).tolist()
        # joinable edges too short for a tab (or listed to fold first): each left as a seam is a
        # seam without glue (or without its id)
        short_edge = mesh.edge_length < self.short_len
        if tabs is not None and tabs.fold_first:
            short_edge[np.fromiter(tabs.fold_first, np.int64)] = True
        #: (f, 3) bool: side k of face f is such an edge
        self.short_side = short_edge[mesh.face_edges]
        self.short = self.short_side.tolist()
        self.n_short = int((short_edge & (mesh.edge_faces >= 2)).sum()) if tabs else 0
        #: the joinable edges too short for a tab, as (face, face across) with the lower face first:
        #: where the search's short-seam move looks for seams to fold
        self._joinable: tuple | None = None
        self.short_pairs: list[tuple[int, int]] = []
        if tabs is not None:
            f, k = np.nonzero(self.short_side & (mesh.neighbor >= 0))
            g = mesh.neighbor[f, k]
            self.short_pairs = [(a, b) for a, b in zip(f.tolist(), g.tolist()) if a < b]


    @property
    def joinable(self) -> tuple:
        """:func:`~.merge.joinable_edges` of the mesh, computed on first use (island merging
        sorts them once a construction)."""
        if self._joinable is None:
            from .merge import joinable_edges        # merge builds on this module
            self._joinable = joinable_edges(self)
        return self._joinable


class Piece:
    """One template in its unfolding frame; grows face by face, can roll back."""

    __slots__ = ("ctx", "tri", "bbox", "axes", "order", "parent", "slot_of", "grid", "tracker",
                 "fold_length", "short_folds", "sx", "sy")

    def __init__(self, ctx: Context):
        self.ctx = ctx
        self.tri: list[tuple] = []
        self.bbox: list[tuple] = []
        #: separating axes per slot (:func:`~papertemplates.unfold.embedding.tri_axes`, None until
        #: first needed), a cache for the overlap tests: a face is tested against many candidates
        self.axes: list[tuple] = []
        self.order: list[int] = []
        self.parent: list[int] = []
        self.slot_of: dict[int, int] = {}
        self.grid: dict[tuple[int, int], list[int]] = {}
        self.tracker = OrientationTracker(ctx.thetas, ctx.w, ctx.h, ctx.exact, ctx.slack)
        self.fold_length = 0.0
        self.short_folds = 0             # folds of edges too short for a tab
        self.sx = self.sy = 0.0          # sums of vertex coordinates (centre)

    # --- building -----------------------------------------------------------
    @classmethod
    def seeded(cls, ctx: Context, face: int) -> "Piece":
        p = cls(ctx)
        coords = seed_coords(ctx.sl[face])
        for i in range(3):
            p.tracker.add(coords[2 * i], coords[2 * i + 1])
        if not p.tracker.feasible:
            theta = find_fit_angle(np.array(coords).reshape(3, 2), ctx.w, ctx.h)
            p.tracker.add_orientation(theta if theta is not None else 0.0)
        p._insert(face, coords, -1)
        p.sx = sum(coords[0::2])
        p.sy = sum(coords[1::2])
        return p

    @classmethod
    def from_points(cls, ctx: Context, faces, points, parent) -> "Piece":
        """A piece from a finished template: faces (k,), points (k, 3, 2) y up, parent (k,)."""
        p = cls(ctx)
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3, 2)
        flat = pts.reshape(-1, 2)
        # whether a point set fits depends on its convex hull alone
        for x, y in (convex_hull(flat) if len(flat) > 8 else flat).tolist():
            p.tracker.add(x, y)
        if not p.tracker.feasible:
            theta = find_fit_angle(flat, ctx.w + ctx.slack, ctx.h + ctx.slack)
            p.tracker.add_orientation(theta if theta is not None else 0.0)
        for f, c, par in zip(np.asarray(faces).tolist(), pts.reshape(-1, 6).tolist(), np.asarray(parent).tolist()):
            p._insert(int(f), tuple(c), int(par))
        p.sx = float(flat[:, 0].sum())
        p.sy = float(flat[:, 1].sum())
        return p

    def __len__(self) -> int:
        return len(self.order)

    def _insert(self, face, coords, par):
        ctx = self.ctx
        slot = len(self.tri)
        self.tri.append(coords)
        box = bbox_of(coords)
        self.bbox.append(box)
        self.axes.append(None)
        grid_insert(self.grid, slot, box, ctx.inv)
        self.order.append(face)
        self.parent.append(par)
        self.slot_of[face] = slot
        # folds: sides whose neighbour is in this piece with coinciding ends
        row, rows, sl, short = ctx.nb[face], ctx.nbs[face], ctx.sl[face], ctx.short[face]
        eps = ctx.coincident
        for m in range(3):
            q = self.slot_of.get(row[m], -1) if row[m] >= 0 else -1
            if q < 0 or q == slot:
                continue
            jj = rows[m]
            c = self.tri[q]
            m1, j1 = (m + 1) % 3, (jj + 1) % 3
            # g's vertex m = h's vertex j+1, g's vertex m+1 = h's vertex j
            if (abs(coords[2 * m] - c[2 * j1]) <= eps and abs(coords[2 * m + 1] - c[2 * j1 + 1]) <= eps
                    and abs(coords[2 * m1] - c[2 * jj]) <= eps and abs(coords[2 * m1 + 1] - c[2 * jj + 1]) <= eps):
                self.fold_length += sl[m]
                if short[m]:
                    self.short_folds += 1
        return slot

    def overlaps(self, coords, skip, since=0) -> bool:
        ctx = self.ctx
        return grid_overlaps(coords, self.grid, self.bbox, self.tri, ctx.inv, ctx.eps, skip, since, self.axes)

    def try_join(self, g: int, j: int, f: int, k: int, since: int = 0):
        """Embed face g across its side j onto this piece's face f (side k); None if it cannot join."""
        slot = self.slot_of[f]
        coords, px, py = embed(self.tri[slot], k, g, j, self.ctx.sl)
        if not self.tracker.accepts(px, py) or self.overlaps(coords, slot, since):
            return None
        if self.ctx.tabs is not None and not self.slits_ok(g, coords, j):
            return None
        return coords, px, py, slot

    def slits_ok(self, g: int, coords, j: int) -> bool:
        """Whether face g placed at `coords` (joined across its side j) leaves room for a tab on
        every other side it shares with this piece without folding there (a slit)."""
        ctx = self.ctx
        room = ctx.tabs
        if room is None:
            return True                           # no tabs: a slit needs no room
        row, rows = ctx.nb[g], ctx.nbs[g]
        eps = ctx.closes_flat
        for m in range(3):
            h = row[m]
            if m == j or h < 0:
                continue
            q = self.slot_of.get(h, -1)
            if q < 0:
                continue
            c = self.tri[q]
            jj = rows[m]
            if sides_coincide(coords, m, c, jj, eps):
                continue                          # closes flat: a fold
            if not (self._tab_fits(room, coords, m, -1, None) or self._tab_fits(room, c, jj, q, coords)):
                return False
        return True

    def _tab_fits(self, room: TabRoom, c, k: int, skip: int, extra) -> bool:
        """Whether a smallest tab (sized by `room`) on side k of the face at `c` clears this
        piece (less slot `skip`) and the triangle `extra`."""
        ctx = self.ctx
        for t0, t1 in tab_triangles(c, k, room):
            if extra is not None and (triangles_overlap(t0, extra, ctx.eps) or triangles_overlap(t1, extra, ctx.eps)):
                continue
            if self.overlaps(t0, skip) or self.overlaps(t1, skip):
                continue
            return True
        return False

    def add(self, g: int, coords, px: float, py: float, parent_slot: int) -> None:
        self.tracker.add(px, py)
        self._insert(g, coords, parent_slot)
        self.sx += px
        self.sy += py

    # --- rollback -----------------------------------------------------------
    def snapshot(self):
        return (len(self.tri), self.fold_length, self.short_folds, self.sx, self.sy, self.tracker.state())

    def restore(self, snap) -> None:
        n, self.fold_length, self.short_folds, self.sx, self.sy, ts = snap
        inv = self.ctx.inv
        while len(self.tri) > n:
            slot = len(self.tri) - 1
            grid_remove_last(self.grid, slot, self.bbox.pop(), inv)
            self.tri.pop()
            self.axes.pop()
            del self.slot_of[self.order.pop()]
            self.parent.pop()
        self.tracker.restore(ts)

    # --- output ---------------------------------------------------------------
    def arrays(self):
        """faces (k,) int64, points (k, 3, 2) float64 (y up), parent (k,) int64, rotation."""
        return (np.array(self.order, dtype=np.int64),
                np.array(self.tri, dtype=np.float64).reshape(-1, 3, 2),
                np.array(self.parent, dtype=np.int64),
                self.tracker.best_orientation())


#: priority bonus of an edge too short for a tab (it joins before any longer edge)
SHORT_BONUS = 100.0


def side_to(nb, g: int, f: int) -> int:
    """The side of face g that it shares with face f."""
    row = nb[g]
    return 0 if row[0] == f else (1 if row[1] == f else 2)


def grow_region(ctx: Context, free: bytearray, prio: Priority, rng: random.Random | None = None,
                region: list | None = None, first: int | None = None) -> list[Piece]:
    """Grow pieces over the faces with ``free[f] == 1`` until none is free.

    free : bytearray (n_faces,), set to 0 as faces are taken (modified in place)
    region : the free faces, if the caller knows them (saves a scan of the mesh)
    first : the first seed (default: chosen by the seed policy)

    Returns the pieces in build order.
    """
    nb, nbs, sl, flat = ctx.nb, ctx.nbs, ctx.sl, ctx.flat
    short = ctx.short
    inv_len = 1.0 / ctx.mean_len
    inv_diag = 1.0 / ctx.diag
    w_len, w_flat, w_close, w_comp = prio.length, prio.flat, prio.close, prio.compact
    noise = prio.noise
    rnd = rng.random if (rng is not None and noise > 0) else None
    confined = prio.seeds == "confined"

    if region is None:
        region = [f for f in range(ctx.n) if free[f]]
    # seed heap: (-enclosed sides, order, face); enclosed = sides not touching free faces
    seed_heap: list = []
    queue: list[int] = []
    qpos = 0
    enclosed = {}
    if confined:
        for i, f in enumerate(region):
            row = nb[f]
            e = sum(1 for g in row if g < 0 or not free[g])
            enclosed[f] = e
            seed_heap.append((-e, i, f))
        heapq.heapify(seed_heap)
    counter = 0
    pieces: list[Piece] = []
    scan = 0

    def take_seed():
        nonlocal qpos, scan
        if first is not None and not pieces and free[first]:
            return first
        if confined:
            while seed_heap:
                e, _, f = heapq.heappop(seed_heap)
                if free[f] and -e == enclosed[f]:
                    return f
            return -1
        while qpos < len(queue):
            f = queue[qpos]
            qpos += 1
            if free[f]:
                return f
        while scan < len(region):
            f = region[scan]
            if free[f]:
                return f
            scan += 1
        return -1

    def taken(f):
        free[f] = 0
        if confined:
            for g in nb[f]:
                if g >= 0 and free[g]:
                    enclosed[g] += 1
                    heapq.heappush(seed_heap, (-enclosed[g], g, g))

    while True:
        seed = take_seed()
        if seed < 0:
            break
        piece = Piece.seeded(ctx, seed)
        pieces.append(piece)
        taken(seed)
        heap: list = []
        slot_of = piece.slot_of

        def discover(f):
            nonlocal counter
            row, rows = nb[f], nbs[f]
            for k in range(3):
                g = row[k]
                if g < 0 or not free[g]:
                    continue
                j = rows[k]
                got = piece.try_join(g, j, f, k)
                if got is None:
                    continue
                coords, px, py, fslot = got
                if not confined:
                    queue.append(g)
                score = w_len * sl[g][j] * inv_len + w_flat * flat[g][j]
                if short[g][j]:
                    score += SHORT_BONUS          # fold it: as a seam it could carry no tab
                if w_close:
                    c = -1
                    for h in nb[g]:
                        if h >= 0 and h in slot_of:
                            c += 1
                    score += w_close * c
                if w_comp:
                    nv = 3 * len(piece.tri)
                    score -= w_comp * math.hypot(px - piece.sx / nv, py - piece.sy / nv) * inv_diag
                if rnd is not None:
                    score += noise * rnd()
                heapq.heappush(heap, (-score, counter, g, fslot, coords, px, py, len(piece.tri)))
                counter += 1

        discover(seed)
        while heap:
            _, _, g, fslot, coords, px, py, since = heapq.heappop(heap)
            if not free[g]:
                continue
            if since != len(piece.tri):
                if not piece.tracker.accepts(px, py) or piece.overlaps(coords, fslot, since):
                    continue
                if ctx.tabs is not None and not piece.slits_ok(g, coords, side_to(nb, g, piece.order[fslot])):
                    continue
            piece.add(g, coords, px, py, fslot)
            taken(g)
            discover(g)
    return pieces
