"""Glue tabs: one trapezoid on one side of every seam, clear of every face and tab.

Tabs are placed per template in the template's own frame, before layout: a tab
only ever meets faces and tabs of its own template there, and the layout keeps
whole templates (tabs included) apart. The unfolding sheet was reduced by the
tab width on every side, so a template with its tabs still fits the printable
area.

Greedy, longest seam first. For each seam the candidates of both sides (full
size, then shortened along the seam, then narrowed down to the profile's
minimum) are tried biggest glue area first, the preferred side first among
equals; the first that collides with nothing is kept. A seam with no candidate
left is tab-less.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..config.profile import TabsProfile
from ..geometry import grid_insert, grid_near, polygon_axes, polygons_meet
from ..mesh import Mesh
from .seams import EdgeRoles

#: tabs whose sides meet another outline at a shared corner must leave at least
#: this angle (radians) between them, or the cut would not separate them
MIN_CORNER_ANGLE = math.radians(3.0)


@dataclass(frozen=True, eq=False)
class LocalTab:
    """A tab in its template's frame. polygon : (4, 2) float64 mm, first two points on the seam."""

    seam: int
    edge: int
    face: int
    side: int
    template: int
    polygon: np.ndarray


def tab_size(polygon) -> tuple[float, float]:
    """(length along the seam, width away from it) in mm of a tab polygon (4, 2), base first."""
    p = np.asarray(polygon, dtype=np.float64)
    base = p[1] - p[0]
    length = float(np.hypot(*base))
    n = np.array([-base[1], base[0]]) / max(length, 1e-300)
    return length, float(np.max(np.abs((p - p[0]) @ n)))


def _corner_conflict(cand: list, obstacle: list, eps: float) -> bool:
    """True where a tab side and an obstacle edge leave a shared corner in (almost) one direction.

    Such a pair only touches along a segment, which a cut cannot separate.
    """
    for ci, cj in ((0, 3), (1, 2)):                      # the tab's two sides, from the seam outwards
        px, py = cand[ci]
        dx, dy = cand[cj][0] - px, cand[cj][1] - py
        dl = math.hypot(dx, dy)
        if dl == 0.0:
            continue
        n = len(obstacle)
        for i in range(n):
            ox, oy = obstacle[i]
            if abs(ox - px) > eps or abs(oy - py) > eps:
                continue
            for j in ((i + 1) % n, (i - 1) % n):
                ex, ey = obstacle[j][0] - ox, obstacle[j][1] - oy
                el = math.hypot(ex, ey)
                if el == 0.0:
                    continue
                cos = (dx * ex + dy * ey) / (dl * el)
                if cos > math.cos(MIN_CORNER_ANGLE):
                    return True
    return False


def _trapezoid(a, b, n, shape):
    """(4, 2) tab on segment a-b reaching out along n.

    shape = (width, shorten at a, shorten at b, run at a, run at b): the base is
    pulled in from each end by its shorten, and each side leans in by its run
    (width / tan of that side's angle)."""
    w, s0, s1, r0, r1 = shape
    d = b - a
    d = d / float(np.hypot(*d))
    a2 = a + d * s0
    b2 = b - d * s1
    return np.array([a2, b2, b2 + n * w - d * r1, a2 + n * w + d * r0])


def _trapezoid_list(a, b, d, n, shape) -> list:
    """:func:`_trapezoid` in plain floats, the same numbers bit for bit (the same operations in
    the same order): a, b the seam's ends, d its unit direction (as :func:`_trapezoid` divides
    it), n the outward normal, each (x, y). Returns the 4 corners as lists."""
    w, s0, s1, r0, r1 = shape
    ax, ay = a
    bx, by = b
    dx, dy = d
    nx, ny = n
    a2x, a2y = ax + dx * s0, ay + dy * s0
    b2x, b2y = bx - dx * s1, by - dy * s1
    return [[a2x, a2y], [b2x, b2y], [b2x + nx * w - dx * r1, b2y + ny * w - dy * r1],
            [a2x + nx * w + dx * r0, a2y + ny * w + dy * r0]]


def _box(poly: list) -> tuple:
    """(x0, y0, x1, y1) of a polygon given as a list of (x, y)."""
    xs = [p[0] for p in poly]
    ys = [p[1] for p in poly]
    return (min(xs), min(ys), max(xs), max(ys))


#: mm kept above the minimum sizes: the JSON keeps 4 decimals, so a tab exactly at a minimum
#: could read a hair under it there
SIZE_SLACK = 2e-4

#: whether a tab may leave part of its seam bare (pulled back along it). False avoids a cut that
#: runs straight on into the hinge (a drag knife may overshoot there) but costs many tabs
PULL_BACK = True

#: steeper side angles (degrees) tried after the profile's, for seams too short for its angle
STEEP_SIDES = (60.0, 75.0)

#: side angle (degrees) tried where the profile's angle collides at a corner or in a narrow V
_STEEP = 15.0


@functools.lru_cache(maxsize=1 << 16)
def candidate_shapes(length: float, tabs: TabsProfile) -> tuple[tuple[float, tuple], ...]:
    """(glue area, shape) of every tab tried on a seam of `length`, biggest glue area first.

    Cached: the fabrication places the tabs of the same seams several times (split, merge and
    move trials)."""
    return tuple(_candidate_shapes(length, tabs))


def _candidate_shapes(length: float, tabs: TabsProfile) -> list[tuple[float, tuple]]:
    """The shapes of :func:`candidate_shapes`.

    A shape is (width, shorten_a, shorten_b, run_a, run_b), see :func:`_trapezoid`.
    Full width first; then shortened along the seam, a gentler side at one or both
    corners, narrower, down to the profile's minimum width."""
    def run(angle):
        return 0.0 if angle >= 89.999 else 1.0 / math.tan(math.radians(angle))

    main = run(tabs.angle)
    gentle = run(min(tabs.angle, _STEEP))
    min_length = tabs.min_length + SIZE_SLACK
    if length < min_length:
        return []                    # no tab within bounds fits along this seam
    shortens = [0.0]
    for frac in (0.15, 0.3):
        if length * (1 - 2 * frac) >= min_length:
            shortens.append(frac * length)
    pairs = [(s, s) for s in shortens] + [(s, 0.0) for s in shortens[1:]] + [(0.0, s) for s in shortens[1:]]
    # pulled far back from one end only: room at the mouth of a narrow V
    for frac in (0.45, 0.6):
        if length * (1 - frac) >= min_length:
            pairs += [(frac * length, 0.0), (0.0, frac * length)]
    if not PULL_BACK:
        pairs = [(0.0, 0.0)]
    ends = [(main, main), (main, gentle), (gentle, main), (gentle, gentle)]
    # steeper sides last: a seam just over min_length can then still carry a min_width tab
    for angle in STEEP_SIDES:
        if angle > tabs.angle:
            ends.append((run(angle), run(angle)))
    out = {}
    for s0, s1 in pairs:
        base = length - s0 - s1
        for r0, r1 in ends:
            # keep the top at least a fifth of the base: no needle tabs
            w_max = min(tabs.width, 0.8 * base / (r0 + r1)) if r0 + r1 > 0 else tabs.width
            w_min = tabs.min_width + SIZE_SLACK
            if w_max < w_min:
                continue             # this shape would be narrower than the profile allows
            ws = sorted({w for w in (w_max, w_max * 0.75, w_max * 0.55, w_max * 0.4, w_min) if w >= w_min - 1e-12},
                        reverse=True)
            for w in ws:
                top = base - w * (r0 + r1)
                shape = (w, s0, s1, r0 * w, r1 * w)
                out[tuple(round(x, 9) for x in shape)] = (0.5 * (base + top) * w, shape)
    return sorted(out.values(), key=lambda c: -c[0])


def _tries(length: float, sides: list[int], tabs: TabsProfile):
    """(side, shape) pairs to try, best first: the full tab on each side, then every smaller shape.

    Lazy, because almost every seam takes the first."""
    if length < tabs.min_length + SIZE_SLACK:
        return
    first = _full_shape(length, tabs)
    if first[0] >= tabs.min_width + SIZE_SLACK:
        for q in sides:
            yield q, first
    for _, shape in candidate_shapes(length, tabs)[1:]:
        for q in sides:
            yield q, shape


def _full_shape(length: float, tabs: TabsProfile) -> tuple:
    run = 0.0 if tabs.angle >= 89.999 else 1.0 / math.tan(math.radians(tabs.angle))
    w = min(tabs.width, 0.8 * length / (2 * run)) if run > 0 else tabs.width
    return (w, 0.0, 0.0, run * w, run * w)


def _partner_corners(mesh: Mesh, roles: EdgeRoles) -> np.ndarray:
    """For each seam side (q,): (sin, cos) of the partner face's corner angles at the side's
    start and end, (q, 4) float64 — the partner being the face across the seam, which the tab
    is glued under. A side with no partner gets a straight angle (no limit)."""
    q = len(roles.side_face)
    out = np.tile(np.array([0.0, -1.0, 0.0, -1.0]), (q, 1))          # 180 degrees: no limit
    if q == 0:
        return out
    faces, verts = mesh.faces, mesh.vertices
    f, k = roles.side_face.astype(np.int64), roles.side_k.astype(np.int64)
    va, vb = faces[f, k], faces[f, (k + 1) % 3]
    has = mesh.neighbor[f, k] >= 0
    g = np.where(has, mesh.neighbor[f, k], 0)
    # the partner runs the seam the other way: side j of g goes vb -> va, its far vertex is j + 2
    third = faces[g, (np.where(has, mesh.neighbor_side[f, k], 0) + 2) % 3]

    def angle_at(v, w1, w2):
        e1, e2 = verts[w1] - verts[v], verts[w2] - verts[v]
        c = np.einsum("ij,ij->i", e1, e2) / np.maximum(np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1),
                                                         1e-300)
        return np.arccos(np.clip(c, -1.0, 1.0))

    ang_a, ang_b = angle_at(va, vb, third), angle_at(vb, va, third)
    out[has] = np.stack([np.sin(ang_a), np.cos(ang_a), np.sin(ang_b), np.cos(ang_b)], axis=1)[has]
    return out


def _under_partner_first(tries, under: list, length: float):
    """`tries` (side, shape) reordered: first those whose tab, folded under the partner face,
    stays inside it (so it cannot poke out past the partner's other edges on a convex part),
    then the rest in their order. under : :func:`_partner_corners` as a list of (q,) 4-tuples
    (plain floats: faster here than numpy scalars)."""
    later = []
    for q, shape in tries:
        if _under_partner(shape, under[q], length):
            yield q, shape
        else:
            later.append((q, shape))
    yield from later


def _under_partner(shape: tuple, under_q: tuple, length: float) -> bool:
    """Whether a tab `shape` on a seam side of `length`, folded under the partner face (its corner
    angles `under_q`, a row of :func:`_partner_corners`), stays inside it."""
    w, s0, s1, r0, r1 = shape
    sa, ca, sb, cb = under_q
    x0, x1 = s0 + r0, length - s1 - r1                 # the tab's top corners along the seam
    return (sa * x0 - ca * w >= -1e-9 and sb * (length - x0) - cb * w >= -1e-9
            and sa * x1 - ca * w >= -1e-9 and sb * (length - x1) - cb * w >= -1e-9)


def place_tabs(mesh: Mesh, roles: EdgeRoles, face_template: np.ndarray, face_points: np.ndarray,
               tabs: TabsProfile, eps: float, only: np.ndarray | None = None,
               placed: Sequence[LocalTab] = ()) -> tuple[list[LocalTab], list[int]]:
    """Tabs for every seam of a net, in each template's own frame (see :func:`_place`)."""
    out, tabless, _ = _place(mesh, roles, face_template, face_points, tabs, eps, only, placed)
    return out, tabless


def place_all_tabs(mesh: Mesh, roles: EdgeRoles, face_template: np.ndarray, face_points: np.ndarray,
                   tabs: TabsProfile, eps: float, only: np.ndarray | None = None,
                   placed: Sequence[LocalTab] = ()) -> tuple[list[LocalTab], list[int]]:
    """:func:`place_tabs`, then :func:`free_tabless` on what it left, on the same grid of
    faces and tabs (built once)."""
    out, tabless, grid = _place(mesh, roles, face_template, face_points, tabs, eps, only, placed)
    return free_tabless(mesh, roles, face_template, face_points, tabs, eps, out, tabless, grid)


def _place(mesh: Mesh, roles: EdgeRoles, face_template: np.ndarray, face_points: np.ndarray,
           tabs: TabsProfile, eps: float, only: np.ndarray | None,
           placed: Sequence[LocalTab]) -> tuple[list[LocalTab], list[int], _Obstacles | None]:
    """Tabs for every seam of a net, in each template's own frame.

    Parameters
    ----------
    face_template : (f,) int64
    face_points : (f, 3, 2) float64 mm, each template in its frame
    eps : overlap tolerance, mm
    only : (s,) int64 seam ids to place tabs on (default: every seam)
    placed : tabs already placed on other seams, kept (obstacles for the new ones)

    Returns
    -------
    tabs : list of LocalTab, `placed` and the new ones, by seam
    tabless : seam ids (of those placed) that got no tab
    grid : the faces and tabs the tabs were tested against (None when no tab was tried)
    """
    n_seams = len(roles.seam_edge)
    if not tabs.enabled or n_seams == 0:
        return [], list(range(1, n_seams + 1)) if not tabs.enabled else [], None
    sf, sk, sid = roles.side_face, roles.side_k, roles.side_seam
    # faces and placed tabs of every template on one grid each, for the collision tests; with
    # `only`, of the templates those seams lie on
    where = None if only is None else _templates_of(roles, face_template, only)
    obstacles = _face_obstacles(mesh, face_template, face_points, tabs, where)
    for old in placed:
        if where is None or where[old.template]:
            obstacles.add_tab(old)
    a, b, length, nrm = _side_frames(roles, face_points)
    # the loop below runs on plain floats (one tab at a time, see _fits)
    a_l, b_l, d_l, n_l = a.tolist(), b.tolist(), _side_dirs(a, b).tolist(), nrm.tolist()
    side_t, sf_l = face_template[sf].tolist(), sf.tolist()

    prefer = _preferred_sides(mesh, roles, face_template, tabs.zigzag).tolist()    # (q,) bool
    under = _partner_corners(mesh, roles).tolist()                                  # (q, 4)
    len_l, sk_l, edge_l = length.tolist(), sk.tolist(), roles.seam_edge.tolist()

    # sides grouped by seam, seams longest first
    by_seam = np.argsort(sid, kind="stable")
    starts = np.searchsorted(sid[by_seam], np.arange(1, n_seams + 2)).tolist()
    by_seam_l = by_seam.tolist()
    seam_len = mesh.edge_length[roles.seam_edge]
    out: list[LocalTab] = list(placed)
    tabless: list[int] = []
    order = np.argsort(-seam_len, kind="stable")
    if only is not None:
        wanted = np.zeros(n_seams, bool)
        wanted[np.asarray(only, dtype=np.int64) - 1] = True
        order = order[wanted[order]]
    shortest = tabs.min_length + SIZE_SLACK
    for s_idx in order.tolist():
        seam = s_idx + 1
        sides = [q for q in by_seam_l[starts[s_idx]:starts[s_idx + 1]] if len_l[q] > 0]
        if not sides or len_l[sides[0]] < shortest:   # no tab within bounds fits
            tabless.append(seam)
            continue
        sides.sort(key=lambda q: not prefer[q])
        done = False
        for q, shape in _under_partner_first(_tries(len_l[sides[0]], sides, tabs), under, len_l[sides[0]]):
            t = side_t[q]
            cand = _trapezoid_list(a_l[q], b_l[q], d_l[q], n_l[q], shape)
            box = _box(cand)
            if _fits(cand, box, t, sf_l[q], obstacles, eps):
                tab = LocalTab(seam, edge_l[s_idx], sf_l[q], sk_l[q], t, np.array(cand))
                obstacles.add_tab(tab, cand, box)
                out.append(tab)
                done = True
                break
        if not done:
            # no shape of the list fits: the biggest tab in a gap between the obstacles, if any
            for q in sides:
                t = side_t[q]
                gap = _gap_fit(q, len_l[q], a_l[q], b_l[q], d_l[q], n_l[q], t, sf_l[q], obstacles, tabs, eps)
                if gap is not None:
                    tab = LocalTab(seam, edge_l[s_idx], sf_l[q], sk_l[q], t, np.array(gap))
                    obstacles.add_tab(tab, gap, _box(gap))
                    out.append(tab)
                    done = True
                    break
        if not done:
            tabless.append(seam)
    out.sort(key=lambda t: t.seam)
    return out, sorted(tabless), obstacles


class _Obstacles:
    """Faces and placed tabs (convex polygons as lists of points) on one spatial hash per template."""

    def __init__(self, cell: float):
        self.inv = 1.0 / cell
        self.grids: dict[int, dict] = {}
        self.lists: list[list] = []
        self.boxes: list[tuple] = []
        self.face: list[int] = []
        #: separating axes of each slot's polygon (geometry.polygon_axes), made when first needed
        self.axes: list[tuple | None] = []
        #: grid slot -> the tab there
        self.tab_at: dict[int, LocalTab] = {}

    def add_tab(self, tab: LocalTab, poly: list | None = None, box: tuple | None = None) -> None:
        """Add a placed tab (its polygon as a list and its box, if the caller has them)."""
        self.tab_at[len(self.lists)] = tab
        self.add(tab.template, tab.polygon.tolist() if poly is None else poly,
                 (*tab.polygon.min(0), *tab.polygon.max(0)) if box is None else box, -1)

    def add(self, t: int, poly: list, box: tuple, face: int) -> None:
        k = len(self.lists)
        self.lists.append(poly)
        self.boxes.append(box)
        self.face.append(face)
        self.axes.append(None)
        grid = self.grids.get(t)
        if grid is None:
            grid = self.grids[t] = {}
        grid_insert(grid, k, box, self.inv)

    def meets(self, k: int, cand: list, cand_axes: tuple, eps: float) -> bool:
        """Whether `cand` (with its polygon_axes) overlaps slot k's polygon, as
        ``not polygons_apart(cand, polygon, eps)`` answers, on cached axes."""
        axes = self.axes[k]
        if axes is None:
            axes = self.axes[k] = polygon_axes(self.lists[k])
        return polygons_meet(cand, cand_axes, self.lists[k], axes, eps)

    def near(self, t: int, box: tuple, eps: float, face: int):
        """Obstacles of template t whose boxes overlap `box`, except those of `face` itself."""
        grid = self.grids.get(t)
        if grid is None:
            return
        for k in grid_near(grid, box, self.inv, self.boxes, eps):
            if self.face[k] != face:
                yield k


def _face_obstacles(mesh: Mesh, face_template: np.ndarray, face_points: np.ndarray, tabs: TabsProfile,
                    templates: np.ndarray | None = None) -> _Obstacles:
    """Every face with area, on its template's grid (cells about a tab or an edge wide); only
    the faces of `templates` ((t,) bool, by template) if given."""
    obstacles = _Obstacles(max(tabs.width, float(np.median(mesh.edge_length)) if len(mesh.edge_length) else 1.0))
    keep = mesh.area > 0
    if templates is not None:
        keep &= templates[face_template]
    idx = np.nonzero(keep)[0]
    pts = face_points[idx]
    boxes = np.concatenate([pts.min(axis=1), pts.max(axis=1)], axis=1).tolist()
    for f, t, poly, box in zip(idx.tolist(), face_template[idx].tolist(), pts.tolist(), boxes):
        obstacles.add(t, poly, tuple(box), f)
    return obstacles


def _templates_of(roles: EdgeRoles, face_template: np.ndarray, seams) -> np.ndarray:
    """(t,) bool: the templates with a side on one of `seams` (ids)."""
    on = np.isin(roles.side_seam, np.asarray(seams, dtype=np.int64))
    out = np.zeros(int(face_template.max()) + 1 if len(face_template) else 0, bool)
    out[face_template[roles.side_face[on]]] = True
    return out


def _side_frames(roles: EdgeRoles, face_points: np.ndarray):
    """Each seam side's start and end (q, 2), length (q,) and outward unit normal (q, 2): away
    from its face's third vertex, where a tab goes."""
    sf, sk = roles.side_face, roles.side_k
    a = face_points[sf, sk]
    b = face_points[sf, (sk + 1) % 3]
    c = face_points[sf, (sk + 2) % 3]
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    nrm = np.stack([d[:, 1], -d[:, 0]], axis=1) / np.where(length > 0, length, 1.0)[:, None]
    nrm[np.einsum("ij,ij->i", nrm, c - a) > 0] *= -1.0
    return a, b, length, nrm


def _side_dirs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(q, 2) unit direction a -> b of each side, as :func:`_trapezoid` computes it (zero-length
    sides give nan: no tab is tried on them)."""
    d = b - a
    with np.errstate(invalid="ignore", divide="ignore"):
        return d / np.hypot(d[:, 0], d[:, 1])[:, None]


def _fits(cand: list, box: tuple, template: int, face: int, obstacles: _Obstacles, eps: float) -> bool:
    """Whether tab `cand` on `face` collides with no face and no tab of its template.

    One tab at a time in plain Python: most tries fail on the first obstacle tested, which a
    batched numpy test cannot exploit (it measured 4x slower here, see benchmarks/RESULTS.md).
    The axes of the candidate are made once for all obstacles, those of each obstacle once for
    all candidates (the same answers as polygons_apart)."""
    axes = None
    for k in obstacles.near(template, box, eps, face):
        if axes is None:
            axes = polygon_axes(cand)
        if obstacles.meets(k, cand, axes, eps) or _corner_conflict(cand, obstacles.lists[k], eps):
            return False
    return True


def _preferred_sides(mesh: Mesh, roles: EdgeRoles, face_template: np.ndarray, zigzag: bool) -> np.ndarray:
    """(q,) bool: the side of each seam that gets its tab when both have room.

    Default: the side on the later template, so each new template brings the tabs
    that glue it onto the model built so far. With zig-zag, consecutive seams of
    one chain (seams between the same two templates, sharing a vertex) alternate.
    """
    sf, sid = roles.side_face, roles.side_seam
    t = face_template[sf]
    by_seam = np.argsort(sid, kind="stable")
    s_sorted = sid[by_seam]
    first = np.ones(len(sid), bool)
    first[1:] = s_sorted[1:] != s_sorted[:-1]
    # the later template of each seam (for same-template seams: the later face)
    key = t * (mesh.n_faces + 1) + sf
    best = np.full(len(roles.seam_edge) + 1, -1, np.int64)
    np.maximum.at(best, sid, key)
    prefer = key == best[sid]
    if not zigzag:
        return prefer
    # chains: seams between the same pair of templates, linked through shared mesh vertices
    lo_t = np.full(len(roles.seam_edge) + 1, np.iinfo(np.int64).max)
    hi_t = np.full(len(roles.seam_edge) + 1, -1)
    np.minimum.at(lo_t, sid, t)
    np.maximum.at(hi_t, sid, t)
    groups: dict[tuple[int, int], list[int]] = {}
    for s in range(1, len(roles.seam_edge) + 1):
        groups.setdefault((int(lo_t[s]), int(hi_t[s])), []).append(s)
    flip = np.zeros(len(roles.seam_edge) + 1, bool)
    for members in groups.values():
        if len(members) < 2:
            continue
        at_vertex: dict[int, list[int]] = {}
        for s in members:
            for v in mesh.edges[roles.seam_edge[s - 1]].tolist():
                at_vertex.setdefault(v, []).append(s)
        seen: set[int] = set()
        for s0 in members:
            if s0 in seen:
                continue
            stack = [(s0, False)]
            while stack:
                s, parity = stack.pop()
                if s in seen:
                    continue
                seen.add(s)
                flip[s] = parity
                for v in mesh.edges[roles.seam_edge[s - 1]].tolist():
                    stack.extend((o, not parity) for o in at_vertex[v] if o not in seen)
    # flipping a seam gives its tab to the side that was not preferred
    return prefer ^ flip[sid]


#: a tab-less seam is given a tab by reshaping at most this many tabs in its way
MAX_BLOCKERS = 2
#: and tries at most this many tabs for it that need reshaping others (time)
MAX_RESHAPES = 8


def free_tabless(mesh: Mesh, roles: EdgeRoles, face_template: np.ndarray, face_points: np.ndarray,
                 tabs: TabsProfile, eps: float, placed: list[LocalTab], tabless: list[int],
                 grid: _Obstacles | None = None) -> tuple[list[LocalTab], list[int]]:
    """Give tab-less seams a tab by making room among the tabs already placed.

    :func:`place_tabs` is greedy, longest seam first, so a short seam often finds its room
    taken by a neighbour's full-size tab although a smaller one there would leave room for
    both. For each tab-less seam long enough for a tab, a candidate (biggest first) that meets
    no face, only at most :data:`MAX_BLOCKERS` tabs, is kept when every tab in its way can be
    reshaped (any of its own candidates, either side of its seam) clear of everything: every
    tab stays within the profile's minimum sizes and no two tabs or tab and face overlap.

    face_template : (f,) int64 ; face_points : (f, 3, 2) float64 mm, each template in its frame
    placed, tabless : what :func:`place_tabs` returned. Returns (tabs sorted by seam, tab-less ids).
    grid : the grid :func:`place_tabs` tested against, reused (it is changed)
    """
    if not tabs.enabled or not tabless:
        return placed, tabless
    seam_len = mesh.edge_length[roles.seam_edge]
    todo = [s for s in tabless if seam_len[s - 1] >= tabs.min_length + SIZE_SLACK]
    if not todo:
        return placed, tabless
    room = _Room(mesh, roles, face_template, face_points, tabs, eps, placed,
                 _templates_of(roles, face_template, todo), grid)
    freed = set()
    for seam in sorted(todo, key=lambda s: -seam_len[s - 1]):
        if room.rescue(seam):
            freed.add(seam)
    if not freed:
        return placed, tabless
    return sorted(room.live(), key=lambda t: t.seam), [s for s in tabless if s not in freed]


def room_for_ids(mesh: Mesh, roles: EdgeRoles, face_template: np.ndarray, face_points: np.ndarray,
                 tabs: TabsProfile, eps: float, placed: list[LocalTab], id_box, margin: float, holds,
                 fitted: bool = False) -> list[LocalTab]:
    """Tabs too small for their seam id reshaped to one that holds it, where one fits.

    The seam id on the tab is what tells the person where the tab goes; a short seam's tab at
    the profile's angle is often too low or too narrow at the top for the id (2 mm at a 0.4 mm
    margin needs 2.8 mm of height along most of the seam), and the id then goes into the face
    on the tab's side, crowding its corner labels. Each such tab is replaced by the biggest
    listed tab of its seam (either side: steeper sides, pulled back, narrower) that holds the id,
    stays under its partner face when folded and meets no face and no other tab. Tabs are never
    removed, so no seam loses its tab.

    id_box : callable(seam) -> (width, height) mm of its id's box at the smallest label size
    margin : mm the box keeps from the tab's sides
    holds : callable(seams (n,) int64, polygons (n, 4, 2) float64 mm) -> (n,) bool, whether a tab
      holds its seam's id (the label placer's own test; the box test above only picks candidates)
    fitted : also try, after the listed tabs, tabs fitted to the partner face's corner angles
      (:func:`_id_shapes`); they leave less room on tabs for template numbers (bunny-mc1908 at
      150 mm: 65 of 74 numbers placed instead of 70), so fab asks for them on simplified models only
    Returns the tabs sorted by seam.
    """
    if not tabs.enabled or not placed:
        return placed
    # only seams long enough for the id beside the margins can carry it on any tab
    seam_len = mesh.edge_length[roles.seam_edge]
    box = {t.seam: id_box(t.seam) for t in placed}
    could = [t for t in placed if seam_len[t.seam - 1] >= box[t.seam][0] + 2.0 * margin]
    if not could:
        return placed
    ok = holds(np.array([t.seam for t in could], np.int64), np.array([t.polygon for t in could]))
    todo = [t for t, o in zip(could, ok) if not o]
    if not todo:
        return placed
    where = _templates_of(roles, face_template, [t.seam for t in todo])
    room = _Room(mesh, roles, face_template, face_points, tabs, eps, placed, where)
    slot = {id(t): k for k, t in room.tab_at.items()}
    under = _partner_corners(mesh, roles).tolist()
    for t in todo:
        room.hold_id(slot[id(t)], box[t.seam], margin, holds, under, fitted)
    return sorted(room.live(), key=lambda t: t.seam)


#: degrees a tab fitted to its partner face (:func:`_id_shapes`) keeps inside the partner's corner angles
ID_SHAPE_SLACK = 0.5


def _id_shapes(length: float, under_q: tuple, box: tuple[float, float], margin: float, tabs: TabsProfile
               ) -> list[tuple]:
    """Tabs on a seam of `length` fitted to hold an id box (width, height) and stay under the
    partner face (`under_q`, a row of :func:`_partner_corners`): each side leans at the partner's
    corner angle at its end (at most :data:`STEEP_SIDES`' steepest), tallest first, from
    ``tabs.width`` down to the height the box needs with its margins; none below the profile's
    minimum sizes or with a top shorter than a fifth of the seam. The listed shapes
    (:func:`candidate_shapes`) lean both sides alike, so where one corner of the partner is sharp
    and the other blunt none of them is both tall enough and under the partner."""
    if length < tabs.min_length + SIZE_SLACK:
        return []
    steep = STEEP_SIDES[-1]
    sa, ca, sb, cb = under_q
    runs = []
    for s_, c_ in ((sa, ca), (sb, cb)):
        angle = min(math.degrees(math.atan2(s_, c_)) - ID_SHAPE_SLACK, steep)
        if angle <= 0.0:
            return []
        runs.append(1.0 / math.tan(math.radians(angle)))
    low = max(tabs.min_width + SIZE_SLACK, 2.0 * margin + box[1] + 1e-6)
    out = []
    for w in sorted({tabs.width, 0.5 * (tabs.width + low), low}, reverse=True):
        if w < low - 1e-12 or w > tabs.width + 1e-12:
            continue
        r0, r1 = runs[0] * w, runs[1] * w
        if length - r0 - r1 >= 0.2 * length:
            out.append((w, 0.0, 0.0, r0, r1))
    return out


def _box_fits(shape: tuple, length: float, box: tuple[float, float], margin: float) -> bool:
    """Whether a box (width, height) along the seam fits in a tab `shape` on a seam of `length`,
    `margin` from every side, resting `margin` above the seam (where the tab is widest)."""
    w, s0, s1, r0, r1 = shape
    bw, bh = box
    top = margin + bh
    if w < top + margin:
        return False
    c0, c1 = r0 / w, r1 / w                      # run per unit of height of each side
    inset = s0 + s1 + top * (c0 + c1) + margin * (math.hypot(1.0, c0) + math.hypot(1.0, c1))
    return length - inset >= bw


class _Room:
    """Faces and tabs in one grid where tabs can be taken out again (see :func:`free_tabless`)."""

    def __init__(self, mesh, roles, face_template, face_points, tabs, eps, placed, where, grid=None):
        self.tabs, self.eps, self.roles, self.ft = tabs, eps, roles, face_template
        a, b, self.length, nrm = _side_frames(roles, face_points)
        self.a, self.b, self.d, self.nrm = a.tolist(), b.tolist(), _side_dirs(a, b).tolist(), nrm.tolist()
        # plain ints for the loops below: side -> face, face -> template
        self.sf, self.ft_l = roles.side_face.tolist(), face_template.tolist()
        self.sides: dict[int, list[int]] = {}
        for q, s in enumerate(roles.side_seam.tolist()):
            if self.length[q] > 0:
                self.sides.setdefault(s, []).append(q)
        self.dead: set[int] = set()
        if grid is None:
            # only the templates of the seams to rescue: tabs in their way lie there, and so do theirs
            grid = _face_obstacles(mesh, face_template, face_points, tabs, where)
            for t in placed:
                if where[t.template]:
                    grid.add_tab(t)
        self.grid = grid
        self.tab_at = grid.tab_at                       # grid slot -> tab
        inside = {id(t) for t in self.tab_at.values()}
        self.outside = [t for t in placed if id(t) not in inside]

    def _put(self, t: LocalTab) -> None:
        self.grid.add_tab(t)

    def live(self) -> list[LocalTab]:
        return self.outside + [t for k, t in self.tab_at.items() if k not in self.dead]

    def _hits(self, cand: list, box: tuple, template: int, face: int, skip: set[int], axes: tuple | None = None):
        """Grid slots `cand` (a tab on `face`; its polygon_axes if known) collides with, leaving
        out dead ones and `skip`."""
        for k in self.grid.near(template, box, self.eps, face):
            if k in self.dead or k in skip:
                continue
            if axes is None:
                axes = polygon_axes(cand)
            if self.grid.meets(k, cand, axes, self.eps) or _corner_conflict(cand, self.grid.lists[k], self.eps):
                yield k

    def _shapes(self, seam: int, keys: set | None = None, narrowest: bool = False):
        """(side, polygon (4 [x, y] lists), box, key) of every tab tried on `seam`, biggest first; only
        those whose key (side, where it is pulled back, side angles) is in `keys` if given,
        only the `narrowest` (min_width) ones if asked."""
        sides = self.sides.get(seam, [])
        if not sides:
            return
        w_min = self.tabs.min_width + SIZE_SLACK
        want_key = keys is not None or narrowest
        for q, shape in _tries(float(self.length[sides[0]]), sides, self.tabs):
            w, s0, s1, r0, r1 = shape
            if narrowest and abs(w - w_min) > 1e-9:
                continue
            key = (q, round(s0, 6), round(s1, 6), round(r0 / w, 6), round(r1 / w, 6)) if want_key else None
            if keys is not None and key not in keys:
                continue
            poly = _trapezoid_list(self.a[q], self.b[q], self.d[q], self.nrm[q], shape)
            yield q, poly, _box(poly), key

    def _face_free(self, seam: int) -> set:
        """Keys of the narrowest tabs on `seam` that meet no face. A wider tab of the same key
        contains the narrowest, so only these keys can meet tabs alone."""
        out = set()
        for q, poly, box, key in self._shapes(seam, narrowest=True):
            if key in out:
                continue
            f = self.sf[q]
            if all(self.grid.face[k] < 0 for k in self._hits(poly, box, self.ft_l[f], f, set())):
                out.add(key)
        return out

    def _tab(self, seam: int, q: int, poly: list) -> LocalTab:
        f = int(self.roles.side_face[q])
        return LocalTab(seam, int(self.roles.seam_edge[seam - 1]), f, int(self.roles.side_k[q]),
                        int(self.ft[f]), np.array(poly))

    def rescue(self, seam: int) -> bool:
        """Place a tab on `seam` by reshaping the tabs in its way; whether it got one."""
        keys = self._face_free(seam)
        tries = 0
        listed = ((q, poly, box) for q, poly, box, _ in self._shapes(seam, keys))
        for q, poly, box in itertools.chain(listed, self._gap_shapes(seam, tabs_too=False)):
            f = self.sf[q]
            t = self.ft_l[f]
            cand = poly
            hits = list(self._hits(cand, box, t, f, set()))
            if len(hits) > MAX_BLOCKERS or any(self.grid.face[k] >= 0 for k in hits):
                continue                           # a face in the way, or too much to move
            tries += 1
            if tries > MAX_RESHAPES:
                break
            moved = self._reshape(hits, (t, cand))
            if moved is None:
                continue
            self.dead.update(hits)
            for m in moved:
                self._put(m)
            self._put(self._tab(seam, q, poly))
            return True
        return False

    def hold_id(self, k: int, box: tuple[float, float], margin: float, holds, under: list,
                fitted: bool = False) -> bool:
        """Replace the tab in grid slot `k` by the biggest listed tab of its seam, then (if `fitted`)
        the tabs fitted to its partner face (:func:`_id_shapes`), whose box test (:func:`_box_fits`)
        passes, that stays under its partner face when folded (`under`: the rows of
        :func:`_partner_corners`), hits nothing and `holds` its id (see :func:`room_for_ids`);
        whether it was replaced."""
        old = self.tab_at[k]
        sides = self.sides.get(old.seam, [])
        if not sides:
            return False
        length = float(self.length[sides[0]])
        extra = ((q, shape) for q in sides for shape in _id_shapes(length, under[q], box, margin, self.tabs)) \
            if fitted else ()
        for q, shape in itertools.chain(_tries(length, sides, self.tabs), extra):
            if not _box_fits(shape, length, box, margin) or not _under_partner(shape, under[q], length):
                continue
            poly = _trapezoid_list(self.a[q], self.b[q], self.d[q], self.nrm[q], shape)
            pbox = _box(poly)
            f = self.sf[q]
            if next(self._hits(poly, pbox, self.ft_l[f], f, {k}), None) is None and \
                    holds(np.array([old.seam]), np.array([poly]))[0]:
                self.dead.add(k)
                self._put(self._tab(old.seam, q, poly))
                return True
        return False

    def _gap_shapes(self, seam: int, tabs_too: bool, skip=frozenset(), extra=()):
        """(side, polygon, box) of the gap tabs (:func:`gap_shapes`) on `seam`'s sides, biggest
        first per side, at most GAP_TRIES each: in the gaps between the faces of its template
        (and its live tabs but those in `skip` if `tabs_too`, and the polygons of `extra`:
        (template, polygon, axes) triples)."""
        for q in self.sides.get(seam, []):
            f = self.sf[q]
            t = self.ft_l[f]
            a, b, d, n = self.a[q], self.b[q], self.d[q], self.nrm[q]
            box = _box(_trapezoid_list(a, b, d, n, (self.tabs.width, 0.0, 0.0, 0.0, 0.0)))
            polys = [self.grid.lists[k] for k in self.grid.near(t, box, self.eps, f)
                     if self.grid.face[k] >= 0 or (tabs_too and k not in self.dead and k not in skip)]
            polys += [p for ot, p, _ in extra if ot == t]
            length = float(self.length[q])
            for _, shape in gap_shapes(length, _frame_polys(polys, a, d, n), self.tabs)[:GAP_TRIES]:
                poly = _trapezoid_list(a, b, d, n, shape)
                yield q, poly, _box(poly)

    def _all_shapes(self, seam: int, skip: set, extra: list):
        """(side, polygon, box) of the listed tabs on `seam`, then of its gap tabs among the live
        tabs but `skip` and the `extra` ones."""
        for q, poly, box, _ in self._shapes(seam):
            yield q, poly, box
        yield from self._gap_shapes(seam, True, skip, extra)

    def _reshape(self, hits: list[int], keep: tuple) -> list[LocalTab] | None:
        """New shapes for the tabs in grid slots `hits`, clear of the new tab `keep` =
        (template, polygon) and of each other; None when one has none."""
        new: list[LocalTab] = []
        gone = set(hits)
        eps = self.eps
        keep_axes = (keep[0], keep[1], polygon_axes(keep[1]))
        for k in hits:
            old = self.tab_at[k]
            got = None
            others = [keep_axes] + [(m.template, p, polygon_axes(p)) for m in new for p in [m.polygon.tolist()]]
            for q, poly, box in self._all_shapes(old.seam, gone, others):
                f = self.sf[q]
                t = self.ft_l[f]
                cand = poly
                axes = polygon_axes(cand)
                # the new tab first: one test, and the one most shapes fail
                if any(ot == t and (polygons_meet(cand, axes, op, oa, eps) or _corner_conflict(cand, op, eps))
                       for ot, op, oa in others):
                    continue
                if next(self._hits(cand, box, t, f, gone, axes), None) is not None:
                    continue
                got = self._tab(old.seam, q, poly)
                break
            if got is None:
                return None
            new.append(got)
        return new


#: side angles (degrees) the gap search (:func:`gap_shapes`) tries at each end of a tab: the
#: profile's, steeper up to square ends (a short gap between two obstacles), gentler (a narrow V)
GAP_ANGLES = (60.0, 75.0, 90.0, 30.0, 15.0)
#: widths the gap search tries, as fractions of the way from tabs.min_width up to tabs.width
GAP_WIDTHS = (1.0, 0.5, 0.0)
#: mm of paper kept between a gap tab and the faces and tabs beside and above it: the gap tab is
#: pushed right against them, and a cut along another cut (or a hair from it) is one a blade
#: cannot follow twice and the outline cannot tell apart (outline.GRID)
GAP_CLEAR = 0.2
#: mm: a face reaching less than this over the seam's line is rounding, not an obstacle
GAP_MARGIN = 1e-6
#: gap tabs verified per side (the collision test of every other tab), biggest first
GAP_TRIES = 6


def _clip_band(poly: list, w: float) -> list:
    """The part of convex polygon `poly` ((u, v) lists, the seam frame) with 0 < v < w, as the
    list of its corners (empty when it misses the band). Sutherland-Hodgman on two lines; the
    band starts GAP_MARGIN off the seam's line, so a face that only touches it (a float's error
    across) does not count, and reaches GAP_CLEAR past the tab's top, so the tab keeps that
    clearance above too."""
    def clip(pts, keep, cross):
        out = []
        n = len(pts)
        for i in range(n):
            p, q = pts[i], pts[(i + 1) % n]
            kp, kq = keep(p), keep(q)
            if kp:
                out.append(p)
            if kp != kq:
                out.append(cross(p, q))
        return out

    def at(level):
        return lambda p, q: (p[0] + (q[0] - p[0]) * (level - p[1]) / (q[1] - p[1]), level)

    lo, hi = GAP_MARGIN, w + GAP_CLEAR
    pts = clip(poly, lambda p: p[1] > lo, at(lo))
    return clip(pts, lambda p: p[1] < hi, at(hi)) if pts else []


@functools.lru_cache(maxsize=16)
def _gap_cots(angle: float) -> tuple[float, ...]:
    """Side runs per mm of width (cot of the side angle) the gap search tries: the profile's
    `angle` and :data:`GAP_ANGLES`."""
    return tuple(0.0 if a >= 89.999 else 1.0 / math.tan(math.radians(a)) for a in (angle, *GAP_ANGLES))


def gap_shapes(length: float, obstacles: list, tabs: TabsProfile) -> list[tuple[float, tuple]]:
    """(glue area, shape) of the biggest tab in each gap between `obstacles` along a seam, for
    every width and pair of side angles tried, biggest first (at most one per width and angles).

    obstacles : convex polygons as lists of (u, v): u along the seam from its start, v away from
    it (the tab's side), mm. A shape is (width, shorten_a, shorten_b, run_a, run_b) as
    :func:`_trapezoid` takes it.

    A tab reaches across the whole band 0 < v < width, so an obstacle's part in that band lies
    wholly before its side at the seam's start or wholly past its side at the end (the tab
    separates the band in two); with side runs c0, c1 (per mm of width) that is
    u0 >= max(u - c0 v) or u1 <= min(u + c1 v) over the part's corners. The tab starts at the
    seam's start or just past one obstacle and runs up to the first obstacle it cannot pass:
    every such gap is measured, not sampled. Shapes keep the profile's minimum sizes and a top
    at least a fifth of the base (as :func:`candidate_shapes`); the caller still tests each
    against every face and tab (the corners it shares with them, the tolerance)."""
    lo_len = tabs.min_length + SIZE_SLACK
    if length < lo_len:
        return []
    w_min = tabs.min_width + SIZE_SLACK
    # narrowest first: a wider tab of the same base and sides contains the narrower one, so where
    # no min_width tab fits no wider one does (most calls are on seams with no room at all)
    widths = sorted({w_min + f * max(0.0, tabs.width - w_min) for f in GAP_WIDTHS})
    cots = _gap_cots(tabs.angle)
    best: dict[tuple, tuple[float, tuple]] = {}
    for w in widths:
        if w > w_min and not best:
            break
        parts = [p for p in (_clip_band(o, w) for o in obstacles) if p]
        for c0 in cots:
            left = [max(u - c0 * v for u, v in p) + GAP_CLEAR for p in parts]
            starts = sorted({0.0, *(x for x in left if 0.0 < x < length)})
            for c1 in cots:
                if w * (c0 + c1) > 0.8 * length:
                    continue
                right = [min(u + c1 * v for u, v in p) - GAP_CLEAR for p in parts]
                need = max(lo_len, w * (c0 + c1) / 0.8)     # the top at least a fifth of the base
                for u0 in starts:
                    u1 = min([length] + [r for x, r in zip(left, right) if x > u0])
                    base = u1 - u0
                    if base < need:
                        continue
                    area = w * (base - 0.5 * w * (c0 + c1))
                    key = (w, c0, c1)
                    if key not in best or area > best[key][0]:
                        best[key] = (area, (w, u0, length - u1, c0 * w, c1 * w))
    return sorted(best.values(), key=lambda c: -c[0])


def _frame_polys(polys, a: list, d: list, n: list) -> list:
    """`polys` (lists of (x, y)) in the seam frame of a side from `a` along unit `d`, `n` outward."""
    ax, ay = a
    return [[((x - ax) * d[0] + (y - ay) * d[1], (x - ax) * n[0] + (y - ay) * n[1]) for x, y in p]
            for p in polys]


def _gap_fit(q: int, length: float, a: list, b: list, d: list, n: list, template: int, face: int,
             obstacles: _Obstacles, tabs: TabsProfile, eps: float, skip=frozenset()) -> list | None:
    """A tab on side q (start a, end b, unit direction d, outward normal n, `length` mm) in a gap
    between the faces and tabs of its template (:func:`gap_shapes`), tested against every one of
    them (:func:`_fits`); its polygon (4 [x, y] lists) or None. skip : grid slots left out."""
    reach = tabs.width
    strip = _trapezoid_list(a, b, d, n, (reach, 0.0, 0.0, 0.0, 0.0))
    box = _box(strip)
    near = [k for k in obstacles.near(template, box, eps, face) if k not in skip]
    polys = _frame_polys([obstacles.lists[k] for k in near], a, d, n)
    for _, shape in gap_shapes(length, polys, tabs)[:GAP_TRIES]:
        cand = _trapezoid_list(a, b, d, n, shape)
        if _fits_except(cand, _box(cand), template, face, obstacles, eps, skip):
            return cand
    return None


def _fits_except(cand: list, box: tuple, template: int, face: int, obstacles: _Obstacles, eps: float,
                 skip) -> bool:
    """:func:`_fits`, leaving out the grid slots in `skip`."""
    if not skip:
        return _fits(cand, box, template, face, obstacles, eps)
    axes = None
    for k in obstacles.near(template, box, eps, face):
        if k in skip:
            continue
        if axes is None:
            axes = polygon_axes(cand)
        if obstacles.meets(k, cand, axes, eps) or _corner_conflict(cand, obstacles.lists[k], eps):
            return False
    return True
