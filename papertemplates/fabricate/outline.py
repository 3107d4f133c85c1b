"""Cut paths of a template: its outer boundary with the tabs joined in, holes, inner slits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: snapping grid (mm), used only when a plain union leaves pieces that should touch apart
GRID = 1e-6


@dataclass(frozen=True, eq=False)
class Outline:
    """What the blade does to one template, and the shape the layout keeps clear.

    outer : (n, 2) float64 the outer boundary of faces and tabs (last point not repeated),
      counter-clockwise as printed
    cuts : tuple of ((m, 2) float64 path, closed) — every cut once: the outer boundary, holes,
      slits; never a fold, never a tab hinge
    footprint : (p, 2) the shape the layout must keep clear: `outer`, or the hull of every part
      when the faces and tabs fall apart into parts touching only at points
    """

    outer: np.ndarray
    cuts: tuple
    footprint: np.ndarray | None = None


def _sunk(tab: np.ndarray, depth: float) -> np.ndarray:
    """The tab (4, 2) with its base pushed `depth` into its face, so the union joins them even
    where the base lies inside a face side (a shortened tab) and rounding separates the two."""
    out = tab.copy()
    up = (tab[2] + tab[3]) / 2 - (tab[0] + tab[1]) / 2
    ln = float(np.hypot(*up))
    if ln > 0:
        out[:2] -= up / ln * depth
    return out


def template_outline(tri: np.ndarray, tabs: list[np.ndarray], tab_sides: np.ndarray,
                     cut_sides: np.ndarray) -> Outline:
    """The cut paths of a template and its outer boundary.

    The cuts are built from the net's topology, not from a union of shapes: every face
    side that is no fold (a seam side without a tab, an open border) is cut, a side with
    a tab is cut only beside the tab and around it, and the tab's base, the hinge, is
    not cut. Sides that lie on each other on paper (a slit between two faces of one
    template) are cut once. A union of the faces would instead leave rounding hairlines
    along folds, and a cut around those would cut the folds.

    Parameters
    ----------
    tri : (k, 3, 2) float64 faces of the template
    tabs : list of (4, 2) float64 tab polygons (first two points on the seam, in the
      direction of the side they are on)
    tab_sides : (t, 2, 2) float64 the face side each tab is on
    cut_sides : (c, 2, 2) float64 the other face sides to cut (seams without a tab, open borders)
    """
    segs = [np.asarray(cut_sides, dtype=np.float64).reshape(-1, 2, 2)]
    for tab, side in zip(tabs, np.asarray(tab_sides, dtype=np.float64).reshape(-1, 2, 2)):
        a, b = side
        a2, b2, q2, q3 = np.asarray(tab, dtype=np.float64)
        # along the seam beside a shortened tab, then around the tab; the base a2-b2 stays
        segs.append(np.array([[a, a2], [b2, b], [b2, q2], [q2, q3], [q3, a2]]))
    cuts = _cut_once(np.concatenate(segs) if segs else np.zeros((0, 2, 2)))
    outer, footprint = _outer_of_cuts(cuts)
    if outer is None:
        outer, footprint = _outer(tri, tabs)
    return Outline(outer, cuts, footprint)


def _outer_of_cuts(cuts: tuple) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The outer boundary the cuts enclose (so outline and cut agree by construction), and the
    footprint: that boundary, or the hull of every enclosed part when there are several."""
    import shapely

    lines = [np.vstack([p, p[:1]]) if closed else p for p, closed in cuts]
    if not lines:
        return None, None
    faces = shapely.polygonize([shapely.LineString(p) for p in lines])
    filled = shapely.union_all([shapely.Polygon(g.exterior) for g in shapely.get_parts(faces)])
    parts = sorted(shapely.get_parts(filled), key=lambda g: -g.area)
    if not parts or parts[0].is_empty or parts[0].geom_type != "Polygon":
        return None, None
    outer = np.asarray(shapely.geometry.polygon.orient(parts[0], sign=1.0).exterior.coords)[:-1]
    footprint = outer
    if len(parts) > 1:
        hull = shapely.union_all(parts).convex_hull
        footprint = np.asarray(shapely.geometry.polygon.orient(hull, sign=1.0).exterior.coords)[:-1]
    return outer, footprint


def _cut_once(segs: np.ndarray) -> tuple:
    """Segments (s, 2, 2) snapped to GRID, overlaps dissolved, chained into paths.

    Returns a tuple of ((m, 2) float64, closed) pairs."""
    import shapely

    length = np.hypot(*(segs[:, 1] - segs[:, 0]).T) if len(segs) else np.zeros(0)
    segs = segs[length > 10 * GRID]
    if not len(segs):
        return ()
    lines = shapely.set_precision(shapely.linestrings(segs), GRID)
    lines = lines[~shapely.is_empty(lines)]
    merged = shapely.line_merge(shapely.union_all(lines))
    out = []
    for g in shapely.get_parts(merged):
        if g.is_empty or g.length <= 10 * GRID:
            continue
        pts = np.asarray(g.coords, dtype=np.float64)
        closed = len(pts) > 3 and bool(np.all(np.abs(pts[0] - pts[-1]) <= GRID))
        out.append((pts[:-1] if closed else pts, closed))
    return tuple(out)


def _outer(tri: np.ndarray, tabs: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Outer boundary of the faces and tabs, and the footprint the layout keeps clear."""
    import shapely
    from shapely.geometry import Polygon

    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area2 = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    keep = area2 > 1e-12
    polys = list(shapely.polygons(tri[keep])) if keep.any() else []
    # a sliver may be all that joins two parts of a template: keep it as a thin strip
    polys += [shapely.LineString(t).buffer(100 * GRID) for t in tri[~keep]]
    parts = polys + [Polygon(_sunk(t, 100 * GRID)) for t in tabs]
    arr = np.asarray(parts, dtype=object)
    merged = shapely.union_all(arr)
    if merged.geom_type != "Polygon":
        merged = shapely.union_all(shapely.set_precision(arr, GRID))
    if merged.geom_type != "Polygon":
        # rounding split a corner contact: close it with a hair-thin mitred buffer
        d = 100 * GRID
        merged = merged.buffer(d, join_style="mitre").buffer(-d, join_style="mitre")
    extra = []
    if merged.geom_type != "Polygon":
        # parts that only touch at points: the biggest gives the outline, the hull the footprint
        geoms = sorted(shapely.get_parts(merged), key=lambda g: -g.area)
        merged, extra = geoms[0], geoms[1:]
    outer = np.asarray(shapely.geometry.polygon.orient(merged, sign=1.0).exterior.coords)[:-1]
    footprint = outer
    if extra:
        hull = shapely.union_all([merged, *extra]).convex_hull
        footprint = np.asarray(shapely.geometry.polygon.orient(hull, sign=1.0).exterior.coords)[:-1]
    return outer, footprint
