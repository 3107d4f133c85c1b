"""Coarse rasters of sheet contents, vectorised: which grid cells a set of triangles covers.

Used to find free room on a sheet (for the header and legend) and as a z-buffer
for the assembly overview. Coordinates are in cell units: cell (iy, ix) spans
[ix, ix + 1) x [iy, iy + 1).
"""

from __future__ import annotations

import numpy as np

#: cap on (triangle, cell) pairs handled at once, to bound memory
_CHUNK_PAIRS = 4_000_000


def triangle_cells(tri: np.ndarray, shape: tuple[int, int], centres_only: bool = False):
    """Cells covered by triangles.

    Parameters
    ----------
    tri : (m, 3, 2) float64, cell units (x, y)
    shape : (ny, nx) grid size
    centres_only : if True, a cell counts only when its centre lies inside the
      triangle (a z-buffer); otherwise the cells holding a vertex count as well,
      so no triangle is lost however small (an occupancy map).

    Returns
    -------
    tri_index, iy, ix, w0, w1, w2 : (p,) arrays, one entry per covered (triangle, cell)
      pair; w are the barycentric weights of the cell centre (clipped to the
      triangle for vertex cells).
    """
    tri = np.asarray(tri, dtype=np.float64)
    ny, nx = shape
    out = []
    if len(tri) == 0:
        return tuple(np.zeros(0, dtype=np.int64) for _ in range(3)) + tuple(np.zeros(0) for _ in range(3))
    lo = np.floor(tri.min(axis=1)).astype(np.int64)
    hi = np.floor(tri.max(axis=1)).astype(np.int64)
    lo = np.clip(lo, 0, [nx - 1, ny - 1])
    hi = np.clip(hi, 0, [nx - 1, ny - 1])
    inside_grid = (tri.max(axis=1) >= 0).all(1) & (tri.min(axis=1)[:, 0] < nx) & (tri.min(axis=1)[:, 1] < ny)
    w = np.where(inside_grid, hi[:, 0] - lo[:, 0] + 1, 0)
    h = np.where(inside_grid, hi[:, 1] - lo[:, 1] + 1, 0)
    count = w * h
    start = 0
    while start < len(tri):
        cum = np.cumsum(count[start:])
        stop = start + max(1, int(np.searchsorted(cum, _CHUNK_PAIRS, side="right")))
        out.append(_cells_chunk(tri, lo, w, count, start, stop, centres_only))
        start = stop
    parts = list(zip(*out))
    result = [np.concatenate(p) for p in parts]
    if not centres_only:
        # vertex cells: no triangle, however thin, disappears from the map
        vt = np.repeat(np.arange(len(tri)), 3)
        v = tri.reshape(-1, 2)
        vx, vy = np.floor(v[:, 0]).astype(np.int64), np.floor(v[:, 1]).astype(np.int64)
        ok = (vx >= 0) & (vx < nx) & (vy >= 0) & (vy < ny)
        wv = np.zeros((len(v), 3))
        wv[np.arange(len(v)), np.tile(np.arange(3), len(tri))] = 1.0
        result[0] = np.concatenate([result[0], vt[ok]])
        result[1] = np.concatenate([result[1], vy[ok]])
        result[2] = np.concatenate([result[2], vx[ok]])
        for k in range(3):
            result[3 + k] = np.concatenate([result[3 + k], wv[ok, k]])
    return tuple(result)


def _cells_chunk(tri, lo, w, count, start, stop, centres_only):
    """The (triangle, cell) pairs of triangles start..stop whose cell centre lies inside.

    The triangle's edges and determinant are computed once per triangle and gathered per pair
    (the same numbers as computing them per pair, in a fraction of the memory traffic);
    zero-area triangles, which hold no centre, are left out before the pairs are made."""
    idx = np.arange(start, stop)
    a, b, c = tri[idx, 0], tri[idx, 1], tri[idx, 2]
    ax, ay = a[:, 0], a[:, 1]
    ex1, ey1 = b[:, 0] - ax, b[:, 1] - ay
    ex2, ey2 = c[:, 0] - ax, c[:, 1] - ay
    det = ex1 * ey2 - ey1 * ex2
    ok = det != 0
    idx, ax, ay, ex1, ey1, ex2, ey2, det = (v[ok] for v in (idx, ax, ay, ex1, ey1, ex2, ey2, det))
    cnt = count[idx]
    total = int(cnt.sum())
    r = np.repeat(np.arange(len(idx)), cnt)                 # pair -> position in idx
    # int32 where it holds: numpy's int64 division is several times slower
    small = np.int32 if total < 2 ** 31 else np.int64
    off = np.arange(total, dtype=small) - np.repeat((np.cumsum(cnt) - cnt).astype(small), cnt)
    row, col = np.divmod(off, np.maximum(w[idx], 1).astype(small)[r])
    ix = lo[idx, 0][r] + col
    iy = lo[idx, 1][r] + row
    dx, dy = (ix + 0.5) - ax[r], (iy + 0.5) - ay[r]
    d = det[r]
    w1 = (dx * ey2[r] - dy * ex2[r]) / d
    w2 = (ex1[r] * dy - ey1[r] * dx) / d
    w0 = 1.0 - w1 - w2
    eps = -1e-9
    keep = (w0 >= eps) & (w1 >= eps) & (w2 >= eps)
    return idx[r][keep], iy[keep], ix[keep], w0[keep], w1[keep], w2[keep]


def segment_cells(seg: np.ndarray, shape: tuple[int, int], step: float = 0.5):
    """Cells that straight segments pass through (sampled every `step` cells).

    seg : (m, 2, 2) float64, cell units. Returns iy, ix : (p,) int64.
    """
    seg = np.asarray(seg, dtype=np.float64).reshape(-1, 2, 2)
    a, b = seg[:, 0], seg[:, 1]
    n = np.maximum(np.ceil(np.linalg.norm(b - a, axis=1) / step).astype(np.int64), 1) + 1
    which = np.repeat(np.arange(len(a)), n)
    first = np.repeat(np.cumsum(n) - n, n)
    frac = (np.arange(int(n.sum())) - first) / np.repeat(n - 1, n)
    p = a[which] + (b[which] - a[which]) * frac[:, None]
    ix, iy = np.floor(p[:, 0]).astype(np.int64), np.floor(p[:, 1]).astype(np.int64)
    ny, nx = shape
    ok = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    return iy[ok], ix[ok]


def fans(polygons) -> np.ndarray:
    """Fan triangles of many convex polygons at once, grouped by vertex count: (t, 3, 2)."""
    groups: dict[int, list] = {}
    for p in polygons:
        p = np.asarray(p, dtype=np.float64).reshape(-1, 2)
        if len(p) >= 3:
            groups.setdefault(len(p), []).append(p)
    out = [np.zeros((0, 3, 2))]
    for n, ps in groups.items():
        a = np.stack(ps)                                   # (g, n, 2)
        k = np.arange(1, n - 1)
        tri = np.stack([np.repeat(a[:, :1], len(k), axis=1), a[:, k], a[:, k + 1]], axis=2)
        out.append(tri.reshape(-1, 3, 2))
    return np.concatenate(out)


def box_cells(lo: np.ndarray, hi: np.ndarray, shape: tuple[int, int]):
    """Every cell of inclusive cell boxes lo..hi, clipped to the grid.

    lo, hi : (m, 2) int64 (x, y). Returns iy, ix : (p,) int64.
    """
    ny, nx = shape
    lo = np.clip(lo, 0, [nx - 1, ny - 1])
    hi = np.clip(hi, 0, [nx - 1, ny - 1])
    w = np.maximum(hi[:, 0] - lo[:, 0] + 1, 0)
    h = np.maximum(hi[:, 1] - lo[:, 1] + 1, 0)
    cnt = w * h
    which = np.repeat(np.arange(len(lo)), cnt)
    off = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    ww = np.maximum(w[which], 1)
    return lo[which, 1] + off // ww, lo[which, 0] + off % ww
