"""Plane geometry shared by every stage, the one kernel: rectangle fits, rotations, the
separating-axis test (batched :func:`convex_apart`; :func:`polygons_apart`,
:func:`triangles_overlap` and :func:`rects_apart` the same test for one pair, two triangles and
label rectangles; :func:`polygons_meet` and :func:`triangles_meet` on cached axes), the convex
hull, and the spatial hash (:func:`grid_insert` / :func:`grid_near`, batched :func:`box_pairs`).

Orientation convention: a rectangle at angle ``theta`` has its w side along
``u = (cos t, sin t)`` and its h side along ``v = (-sin t, cos t)``. Because a
rectangle is symmetric under a half turn, ``theta`` in [0, pi) covers every
orientation; the paper's w/h swap at ``theta`` is the orientation ``theta + pi/2``.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import SheetError
from .tolerance import TOL

HALF_TURN = math.pi


def extents(points: np.ndarray, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Extent of `points` along u(theta) and v(theta).

    Parameters
    ----------
    points : (n, 2) float64
    thetas : (k,) float64

    Returns
    -------
    along_u, along_v : (k,) float64
    """
    c, s = np.cos(thetas), np.sin(thetas)
    pu = points[:, :1] * c + points[:, 1:2] * s          # (n, k)
    pv = points[:, 1:2] * c - points[:, :1] * s
    return pu.max(0) - pu.min(0), pv.max(0) - pv.min(0)


def _slack(points, thetas, w, h):
    """How far `points` at each theta are from fitting (<= 0 means it fits)."""
    eu, ev = extents(points, thetas)
    return np.maximum(eu - w, ev - h)


def find_fit_angle(points: np.ndarray, w: float, h: float, samples: int = 64,
                   max_depth: int = 48) -> float | None:
    """An orientation at which `points` fit a w x h rectangle, or None if none does.

    Exact over every orientation in [0, pi), not a sampling: a branch-and-bound
    search that discards an angle interval only when a Lipschitz bound proves no
    angle in it fits. Each extent changes with theta at most as fast as 2R, R the
    largest distance of a point from the centroid, so a sample of slack s rules
    out the interval of half-width s / (2R) around it.

    Parameters
    ----------
    points : (n, 2) float64
    """
    points = np.asarray(points, dtype=np.float64)
    if len(points) == 0:
        return 0.0
    centred = points - points.mean(axis=0)
    radius = float(np.sqrt((centred ** 2).sum(1).max()))
    if radius == 0.0:
        return 0.0 if (w >= 0 and h >= 0) else None
    lipschitz = 2.0 * radius
    half = HALF_TURN / samples / 2.0
    thetas = (np.arange(samples) + 0.5) * (2 * half)
    for _ in range(max_depth):
        slack = _slack(centred, thetas, w, h)
        best = int(np.argmin(slack))
        if slack[best] <= 0.0:
            return float(thetas[best] % HALF_TURN)
        alive = slack - lipschitz * half <= 0.0
        if not alive.any():
            return None
        thetas = thetas[alive]
        half /= 2.0
        thetas = np.concatenate([thetas - half, thetas + half])
        if len(thetas) > 200_000:  # pathological near-tangent case: keep the most promising
            keep = np.argsort(_slack(centred, thetas, w, h))[:100_000]
            thetas = thetas[keep]
    return None


def smallest_scale(points: np.ndarray, w: float, h: float) -> float:
    """Smallest factor s such that `points` fit an (s*w) x (s*h) rectangle.

    Parameters
    ----------
    points : (n, 2) float64
    """
    points = np.asarray(points, dtype=np.float64)
    span = float(np.ptp(points, axis=0).max()) if len(points) else 0.0
    # squared distances must stay finite (the fit test uses them)
    if not (np.isfinite(points).all() and span <= 1e150 and all(math.isfinite(v) and v > 0 for v in (w, h))):
        raise SheetError(f"cannot size a sheet for points {span:.3g} across and a {w:g} x {h:g} sheet: "
                         "the numbers are too large to compute with")
    lo, hi = 0.0, 1.0
    # doubling reaches any finite size in at most ~2100 steps; past float64's range nothing fits
    for _ in range(2200):
        if find_fit_angle(points, hi * w, hi * h) is not None:
            break
        lo, hi = hi, hi * 2.0
        if not (math.isfinite(hi * w) and math.isfinite(hi * h)):
            raise SheetError(f"points {np.ptp(points, axis=0).max():.3g} across fit no finite multiple of a "
                             f"{w:g} x {h:g} sheet")
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if find_fit_angle(points, mid * w, mid * h) is None:
            lo = mid
        else:
            hi = mid
    return hi


def rotate(points: np.ndarray, theta: float) -> np.ndarray:
    """Coordinates of `points` in the frame (u(theta), v(theta)).

    Parameters
    ----------
    points : (..., 2) float64
    """
    c, s = math.cos(theta), math.sin(theta)
    x, y = points[..., 0], points[..., 1]
    return np.stack([x * c + y * s, y * c - x * s], axis=-1)


def signed_area(tri: np.ndarray) -> np.ndarray:
    """Signed area of triangles, positive when counter-clockwise in a y-up frame.

    Parameters
    ----------
    tri : (..., 3, 2) float64
    """
    a, b, c = tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]
    return 0.5 * ((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
                  - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))


def triangles_overlap(p, q, eps: float) -> bool:
    """Whether two plane triangles overlap in their interiors (pure Python, for hot loops;
    :func:`triangles_meet` is the same test on axes cached with :func:`tri_axes`, kept apart so
    this one builds no tuples).

    Separating-axis test: the triangles are apart unless, on every edge normal of
    both, their projections overlap by more than `eps`. So triangles that touch
    along an edge or at a vertex do not overlap, and a degenerate (zero-area)
    triangle overlaps only where it actually crosses an interior.

    p, q : six floats each, (x0, y0, x1, y1, x2, y2)
    """
    for t in (p, q):
        for i in (0, 2, 4):
            j = (i + 2) % 6
            nx, ny = t[j + 1] - t[i + 1], t[i] - t[j]
            ln = math.hypot(nx, ny)
            if ln == 0.0:
                continue
            nx /= ln
            ny /= ln
            p0, p1, p2 = p[0] * nx + p[1] * ny, p[2] * nx + p[3] * ny, p[4] * nx + p[5] * ny
            q0, q1, q2 = q[0] * nx + q[1] * ny, q[2] * nx + q[3] * ny, q[4] * nx + q[5] * ny
            lo = max(min(p0, p1, p2), min(q0, q1, q2))
            hi = min(max(p0, p1, p2), max(q0, q1, q2))
            if hi - lo <= eps:
                return False
    return True


def tri_axes(c):
    """The separating axes of triangle `c` (six floats) with its extent on each:
    a tuple of (nx, ny, lo, hi) per side of non-zero length, computed exactly as
    :func:`triangles_overlap` does, so a test on cached axes
    gives the same answer bit for bit."""
    out = []
    x0, y0, x1, y1, x2, y2 = c
    # the sides 0-1, 1-2, 2-0; min/max as comparisons: the builtins cost more than the
    # arithmetic in the optimizer's hottest loop (the same floats come out)
    for ax, ay, bx, by in ((x0, y0, x1, y1), (x1, y1, x2, y2), (x2, y2, x0, y0)):
        nx, ny = by - ay, ax - bx
        ln = math.hypot(nx, ny)
        if ln == 0.0:
            continue
        nx /= ln
        ny /= ln
        lo, hi = x0 * nx + y0 * ny, x1 * nx + y1 * ny
        if lo > hi:
            lo, hi = hi, lo
        p2 = x2 * nx + y2 * ny
        if p2 > hi:
            hi = p2
        elif p2 < lo:
            lo = p2
        out.append((nx, ny, lo, hi))
    return tuple(out)


def triangles_meet(p, pa, q, qa, eps: float) -> bool:
    """Separating-axis test of triangles p and q given their :func:`tri_axes` `pa`, `qa`
    (the same answer as :func:`triangles_overlap`)."""
    q0x, q0y, q1x, q1y, q2x, q2y = q
    for nx, ny, lo, hi in pa:
        a, b = q0x * nx + q0y * ny, q1x * nx + q1y * ny
        if a > b:
            a, b = b, a
        c = q2x * nx + q2y * ny
        if c > b:
            b = c
        elif c < a:
            a = c
        # overlap of [lo, hi] and [a, b]: min(hi, b) - max(lo, a)
        if (hi if hi < b else b) - (lo if lo > a else a) <= eps:
            return False
    p0x, p0y, p1x, p1y, p2x, p2y = p
    for nx, ny, lo, hi in qa:
        a, b = p0x * nx + p0y * ny, p1x * nx + p1y * ny
        if a > b:
            a, b = b, a
        c = p2x * nx + p2y * ny
        if c > b:
            b = c
        elif c < a:
            a = c
        if (hi if hi < b else b) - (lo if lo > a else a) <= eps:
            return False
    return True


def _polygon_axes(p: list):
    """Yield (nx, ny, lo, hi) per side of non-zero length of convex polygon `p` (list of (x, y)):
    the side's unit normal and p's extent on it. Lazily, so a test that stops at the first
    separating axis projects no more than it needs."""
    n = len(p)
    for i in range(n):
        x0, y0 = p[i]
        x1, y1 = p[(i + 1) % n]
        nx, ny = y1 - y0, x0 - x1
        ln = math.hypot(nx, ny)
        if ln == 0.0:
            continue
        nx /= ln
        ny /= ln
        pa = [x * nx + y * ny for x, y in p]
        yield nx, ny, min(pa), max(pa)


def polygons_apart(p: list, q: list, eps: float) -> bool:
    """:func:`convex_apart` for one pair, in plain Python (for loops that test one pair at a time
    and mostly stop at the first axis). p, q : lists of (x, y), convex, either winding."""
    return not polygons_meet(p, _polygon_axes(p), q, _polygon_axes(q), eps)


def polygon_axes(p: list) -> tuple:
    """The separating axes of convex polygon `p` (list of (x, y)) with its extent on each: a
    tuple of (nx, ny, lo, hi) per side of non-zero length, as :func:`polygons_apart` computes
    them, so :func:`polygons_meet` on cached axes gives its answer bit for bit (a polygon
    tested against many others pays for its axes once)."""
    return tuple(_polygon_axes(p))


def polygons_meet(p: list, pa, q: list, qa, eps: float) -> bool:
    """``not polygons_apart(p, q, eps)`` given their :func:`polygon_axes` `pa`, `qa` (tuples, or
    iterators of the same): whether convex polygons p and q overlap by more than `eps` on every
    axis of both."""
    for nx, ny, lo, hi in pa:
        qp = [x * nx + y * ny for x, y in q]
        if min(hi, max(qp)) - max(lo, min(qp)) <= eps:
            return False
    for nx, ny, lo, hi in qa:
        pp = [x * nx + y * ny for x, y in p]
        if min(max(pp), hi) - max(min(pp), lo) <= eps:
            return False
    return True


def convex_apart(p: np.ndarray, q: np.ndarray, eps: float) -> np.ndarray:
    """Separating-axis test for many pairs of convex polygons at once.

    Polygons p[i] and q[i] are apart when, on the normal of some side of either,
    their projections overlap by at most `eps` (so polygons that touch along a
    side or at a corner are apart). Zero-length sides give no axis, so a polygon
    may repeat a vertex to pad it to a common vertex count (a triangle as four
    points); a polygon no thicker than `eps` is apart from everything.
    :func:`polygons_apart` is the same test for one pair and :func:`triangles_overlap` the
    same for two triangles, unrolled, both in plain Python for hot loops.

    Parameters
    ----------
    p : (m, k, 2) float64, k >= 2, vertices in order (either winding)
    q : (m, l, 2) float64, l >= 2; either may have m = 1 and broadcast

    Returns
    -------
    (m,) bool
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    m = max(len(p), len(q))
    # every side of both polygons gives an axis: (m, k + l)
    sides = [np.concatenate([poly[:, 1:], poly[:, :1]], axis=1) - poly for poly in (p, q)]
    if len(p) != len(q):
        sides = [np.broadcast_to(sd, (m, sd.shape[1], 2)) for sd in sides]
    side = np.concatenate(sides, axis=1)                                    # (m, k + l, 2)
    nx, ny = side[..., 1], -side[..., 0]
    ln = np.hypot(nx, ny)
    valid = ln > 0
    ln = np.where(valid, ln, 1.0)
    nx, ny = (nx / ln)[..., None], (ny / ln)[..., None]                   # (m, k + l, 1)
    pa = p[:, None, :, 0] * nx + p[:, None, :, 1] * ny                     # (m, k + l, k)
    qa = q[:, None, :, 0] * nx + q[:, None, :, 1] * ny                     # (m, k + l, l)
    gap = np.minimum(pa.max(-1), qa.max(-1)) - np.maximum(pa.min(-1), qa.min(-1))
    return (valid & (gap <= eps)).any(axis=1)


# Rectangles (label boxes) in closed form: the separating-axis test of two rectangles needs only
# their four side directions, which the label placer tests by the million.

#: floating-point slack of :func:`rects_apart` (mm)
RECT_EPS = TOL.coincident


def rects_of(boxes: np.ndarray) -> np.ndarray:
    """Rectangles (..., 4, 2) as (..., 6): centre x, y, unit direction of the first side x, y, and
    half lengths along that side and across it."""
    c = boxes.mean(axis=-2)
    s1 = boxes[..., 1, :] - boxes[..., 0, :]
    h1 = np.linalg.norm(s1, axis=-1)
    h2 = np.linalg.norm(boxes[..., 2, :] - boxes[..., 1, :], axis=-1)
    u = s1 / np.where(h1 > 0, h1, 1.0)[..., None]
    return np.concatenate([c, u, 0.5 * h1[..., None], 0.5 * h2[..., None]], axis=-1)


def rects_apart(p: np.ndarray, q: np.ndarray, gap: float) -> np.ndarray:
    """Whether rectangles p and q (..., 6) (see :func:`rects_of`, broadcasting) are `gap` apart along
    one of their sides' directions (separating axes)."""
    dx, dy = q[..., 0] - p[..., 0], q[..., 1] - p[..., 1]
    pux, puy, qux, quy = p[..., 2], p[..., 3], q[..., 2], q[..., 3]
    cos = np.abs(pux * qux + puy * quy)
    sin = np.abs(pux * quy - puy * qux)
    p1, p2, q1, q2 = p[..., 4], p[..., 5], q[..., 4], q[..., 5]
    g = gap - RECT_EPS
    return ((np.abs(dx * pux + dy * puy) - p1 - q1 * cos - q2 * sin >= g)
            | (np.abs(dy * pux - dx * puy) - p2 - q1 * sin - q2 * cos >= g)
            | (np.abs(dx * qux + dy * quy) - q1 - p1 * cos - p2 * sin >= g)
            | (np.abs(dy * qux - dx * quy) - q2 - p1 * sin - p2 * cos >= g))


def boxes_apart(p: np.ndarray, q: np.ndarray, gap: float) -> np.ndarray:
    """Whether rectangles p and q (..., 4, 2) (broadcasting) are at least `gap` apart along one of
    their sides' normals (separating axes), i.e. do not overlap and keep that clearance."""
    return rects_apart(rects_of(p), rects_of(q), gap)



def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices of the convex hull of `points`, counter-clockwise (y up).

    Points that span no area (fewer than three, collinear or coincident) are
    returned as they are: their extents in every direction are those of the hull.

    Parameters
    ----------
    points : (n, 2) float64

    Returns
    -------
    (h, 2) float64
    """
    from scipy.spatial import ConvexHull, QhullError

    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(points) < 3:
        return points
    try:
        return points[ConvexHull(points).vertices]
    except QhullError:          # no area: every point is on the "hull"
        return points


def convex_hull_small(points: np.ndarray) -> np.ndarray:
    """:func:`convex_hull` of a few points (m, 2) float64, counter-clockwise, by monotone chain
    (Qhull's set-up costs five times as much for the 10-60 points of an optimizer island's
    outline; the vertices may start elsewhere on the ring). Points that span no area come back
    as they are, as :func:`convex_hull` does."""
    pts = sorted(map(tuple, points.tolist()))

    def half(seq) -> list:
        h: list = []
        for x, y in seq:
            while len(h) >= 2 and ((h[-1][0] - h[-2][0]) * (y - h[-2][1])
                                   - (h[-1][1] - h[-2][1]) * (x - h[-2][0])) <= 0:
                h.pop()
            h.append((x, y))
        return h

    ring = half(pts)[:-1] + half(reversed(pts))[:-1]
    return np.array(ring, dtype=np.float64) if len(ring) >= 3 else points


# --- spatial hash -----------------------------------------------------------------------------
# One uniform grid of square cells (side 1 / inv) over axis-aligned boxes (x0, y0, x1, y1),
# kept in a plain dict {(ix, iy): [slot, ...]} and plain Python: the unfolding and the
# optimizer insert and query single boxes in their innermost loops. :func:`box_pairs` is the
# same grid for a whole set of boxes at once, in numpy (the net checker).


def box_pairs(lo: np.ndarray, hi: np.ndarray, group: np.ndarray) -> np.ndarray:
    """Candidate pairs of boxes in the same group that share a grid cell (cells twice the
    median box size), each pair once.

    Parameters
    ----------
    lo, hi : (n, 2) float64 box corners
    group : (n,) int64, e.g. the sheet of each box

    Returns
    -------
    (p, 2) int64 pairs (i < j); a superset of the pairs whose boxes overlap
    """
    n = len(lo)
    if n < 2:
        return np.zeros((0, 2), np.int64)
    size = np.median(hi - lo, axis=0).max()
    cell = max(float(size) * 2.0, 1e-300)
    c0 = np.floor(lo / cell).astype(np.int64)
    c1 = np.floor(hi / cell).astype(np.int64)
    span = c1 - c0 + 1
    reps = span[:, 0] * span[:, 1]
    idx = np.repeat(np.arange(n), reps)
    # enumerate the cells each box covers
    start = np.repeat(np.cumsum(reps) - reps, reps)
    local = np.arange(len(idx)) - start
    sx = span[idx, 0]
    cx = c0[idx, 0] + local % sx
    cy = c0[idx, 1] + local // sx
    key = np.stack([group[idx], cx, cy], axis=1)
    order = np.lexsort((idx, key[:, 2], key[:, 1], key[:, 0]))
    key, idx = key[order], idx[order]
    same_run = np.ones(len(idx), dtype=bool)
    same_run[1:] = (key[1:] != key[:-1]).any(axis=1)
    run_id = np.cumsum(same_run) - 1
    cand = []
    d = 1
    while d < len(idx):
        ok = run_id[d:] == run_id[:-d]
        if not ok.any():
            break
        cand.append(np.stack([idx[:-d][ok], idx[d:][ok]], axis=1))
        d += 1
    if not cand:
        return np.zeros((0, 2), np.int64)
    pairs = np.unique(np.sort(np.concatenate(cand), axis=1), axis=0)
    return pairs[pairs[:, 0] != pairs[:, 1]]


def grid_cells(box, inv: float):
    """The (ix, iy) cells a box (x0, y0, x1, y1) covers on a grid of cells 1 / inv wide."""
    iy0, iy1 = math.floor(box[1] * inv), math.floor(box[3] * inv) + 1
    for ix in range(math.floor(box[0] * inv), math.floor(box[2] * inv) + 1):
        for iy in range(iy0, iy1):
            yield ix, iy


def grid_insert(grid: dict, slot: int, box, inv: float) -> None:
    """Register `slot` with bounding box `box` in every cell it covers (the cells of
    :func:`grid_cells`, enumerated inline: the optimizer inserts every face it places)."""
    fl = math.floor
    iy0, iy1 = fl(box[1] * inv), fl(box[3] * inv) + 1
    get = grid.get
    for ix in range(fl(box[0] * inv), fl(box[2] * inv) + 1):
        for iy in range(iy0, iy1):
            cell = get((ix, iy))
            if cell is None:
                grid[(ix, iy)] = [slot]
            else:
                cell.append(slot)


def grid_remove_last(grid: dict, slot: int, box, inv: float) -> None:
    """Undo the latest :func:`grid_insert` of `slot` (it must be the last slot in its cells)."""
    for key in grid_cells(box, inv):
        cell = grid[key]
        if cell and cell[-1] == slot:
            cell.pop()
        if not cell:
            del grid[key]


def grid_near(grid: dict, box, inv: float, boxes, eps: float, since: int = 0, skip: int = -1):
    """Each slot (once) whose box, `boxes[slot]`, overlaps `box` by more than `eps` in x and y.

    Only slots >= `since` other than `skip` are given (a caller that already tested
    the earlier slots passes `since`).
    """
    bx0, by0, bx1, by1 = box
    seen = set()
    for key in grid_cells(box, inv):
        for q in grid.get(key, ()):
            if q < since or q == skip or q in seen:
                continue
            seen.add(q)
            qb = boxes[q]
            if qb[0] >= bx1 - eps or qb[2] <= bx0 + eps or qb[1] >= by1 - eps or qb[3] <= by0 + eps:
                continue
            yield q
