"""Laying faces flat: the embedding formula of the paper's 2.2 and the overlap test on a spatial hash
(the grid is :mod:`papertemplates.geometry`'s, re-exported here for the growth loops).

Plain Python on tuples of six floats (x0, y0, x1, y1, x2, y2), one per face in its
mesh vertex order: these run once or more per candidate face in the growth loops
of :mod:`.grow` and of the optimizer, where numpy's per-call overhead would dominate.
"""

from __future__ import annotations

import math

from ..geometry import grid_insert, tri_axes, triangles_meet

__all__ = ["bbox_of", "embed", "grid_insert", "grid_overlaps", "seed_coords", "tri_axes"]


def seed_coords(sl_f):
    """A lone face laid flat: its longest side on the x axis, the apex above (counter-clockwise).

    sl_f : the face's three side lengths (side k runs from vertex k to k+1)
    """
    k = max(range(3), key=lambda i: sl_f[i])
    a, b, cc = sl_f[k], sl_f[(k + 2) % 3], sl_f[(k + 1) % 3]
    if a > 0:
        d = (a * a + b * b - cc * cc) / (2.0 * a)
        hh = math.sqrt(max(b * b - d * d, 0.0))
    else:
        d = hh = 0.0
    pts = [0.0] * 6
    pts[2 * ((k + 1) % 3)] = a
    pts[2 * ((k + 2) % 3)], pts[2 * ((k + 2) % 3) + 1] = d, hh
    return tuple(pts)


def embed(c, k, g, j, sl):
    """Face g joined across its side j to the placed face with coordinates `c`, at that face's side k.

    The new vertex goes to the left of g's side j (g's winding), which is the
    paper's sign rule for a consistently wound mesh, and is defined even when the
    neighbour is degenerate.

    Returns (coords: six floats in g's vertex order, apex x, apex y).
    """
    ax, ay = c[2 * k], c[2 * k + 1]                       # f's vertex k   = g's vertex j+1
    k1 = (k + 1) % 3
    bx, by = c[2 * k1], c[2 * k1 + 1]                     # f's vertex k+1 = g's vertex j
    ex, ey = ax - bx, ay - by                             # g's side j: from B to A
    el = math.hypot(ex, ey)
    gl = sl[g]
    a = gl[j]
    b = gl[(j + 2) % 3]                                   # g's vertex j+2 .. j
    cc = gl[(j + 1) % 3]                                  # g's vertex j+1 .. j+2
    d = (a * a + b * b - cc * cc) / (2.0 * a)
    hh = math.sqrt(max(b * b - d * d, 0.0))
    ux, uy = ex / el, ey / el
    px, py = bx + d * ux - hh * uy, by + d * uy + hh * ux   # to the left of B->A
    pts = [0.0] * 6
    j1, j2 = (j + 1) % 3, (j + 2) % 3
    pts[2 * j], pts[2 * j + 1] = bx, by
    pts[2 * j1], pts[2 * j1 + 1] = ax, ay
    pts[2 * j2], pts[2 * j2 + 1] = px, py
    return tuple(pts), px, py


def bbox_of(coords):
    """(x0, y0, x1, y1) of six floats."""
    x0, y0, x1, y1, x2, y2 = coords
    return min(x0, x1, x2), min(y0, y1, y2), max(x0, x1, x2), max(y0, y1, y2)


def grid_overlaps(coords, grid: dict, bbox: list, tri: list, inv: float, eps: float,
                  skip: int = -1, since: int = 0, axes: list | None = None) -> bool:
    """Whether triangle `coords` overlaps (2.3, separating axes) a registered triangle.

    Only triangles in the cells its bounding box covers are tested (as
    :func:`papertemplates.geometry.grid_near` selects them), and of those only slots >= `since`
    (the ones added after an earlier test) other than `skip`.

    axes : optional list parallel to `tri` of :func:`tri_axes` per slot or None where not yet
      known (a cache the caller keeps, filled here); the answer is the same with or without
      it, the cache saves the square roots.
      The query triangle's own axes are computed once for all the triangles it meets.
    """
    x0, y0, x1, y1, x2, y2 = coords
    # the box by comparisons (the builtins min/max cost more here than the rest of a miss)
    bx0, bx1 = (x0, x1) if x0 <= x1 else (x1, x0)
    if x2 < bx0:
        bx0 = x2
    elif x2 > bx1:
        bx1 = x2
    by0, by1 = (y0, y1) if y0 <= y1 else (y1, y0)
    if y2 < by0:
        by0 = y2
    elif y2 > by1:
        by1 = y2
    own = None
    seen = None
    fl = math.floor
    ix0, ix1 = fl(bx0 * inv), fl(bx1 * inv) + 1
    iy0, iy1 = fl(by0 * inv), fl(by1 * inv) + 1
    several = ix1 - ix0 > 1 or iy1 - iy0 > 1
    if several:
        seen = set()
    get = grid.get
    for ix in range(ix0, ix1):
        for iy in range(iy0, iy1):
            cell = get((ix, iy))
            if cell is None:
                continue
            for q in cell:
                if q < since or q == skip:
                    continue
                if several:
                    if q in seen:
                        continue
                    seen.add(q)
                qb = bbox[q]
                if qb[0] >= bx1 - eps or qb[2] <= bx0 + eps or qb[1] >= by1 - eps or qb[3] <= by0 + eps:
                    continue
                if own is None:
                    own = tri_axes(coords)
                if axes is None:
                    qa = tri_axes(tri[q])
                else:
                    qa = axes[q]
                    if qa is None:          # filled on first use: many slots are never met
                        qa = axes[q] = tri_axes(tri[q])
                if triangles_meet(coords, own, tri[q], qa, eps):
                    return True
    return False
