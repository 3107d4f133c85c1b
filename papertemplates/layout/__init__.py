"""Layout: place templates on sheets, several per sheet.

:func:`pack` is the one entry point. The shapes may be any polygons (template
outlines with their tabs); the result places each with a rotation and a
translation so that it lies inside the area and no two shapes on one sheet
overlap (they keep at least `gap` apart). Shapes are packed by their true
outlines with rotations (:mod:`.raster`); ``one_per_sheet=True`` is the paper's
mode. :func:`pack_net` packs a net's templates onto sheets of the net's sheet size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SheetError
from ..geometry import convex_hull, find_fit_angle
from .search import Grid, ShapeRasters, nest
from .raster import candidate_angles, grown, rasterise, rasterise_triangles

#: default pixel of the packing grid, as a fraction of the area's longer side
PIXEL_FRACTION = 1.0 / 160.0
#: shapes whose smallest enclosing rectangle covers this share of the area get 24 rotations
LARGE_SHARE = 0.08
#: ... this share take the spot scores of the search (smaller ones the top-left spot)
MIDDLE_SHARE = 0.02
#: outlines given as polygons are packed on rasters grown by gap / 2 + EXACT_REACH pixels, not
#: conservative, and every spot is checked on the true outlines (see :mod:`.raster`); None: the
#: conservative rasters alone
EXACT_REACH: float | None = 0.1
#: more shapes than this are packed on the conservative rasters alone: checking the spots of
#: many small templates on the true outlines costs more than it saves (dino-mc5492 at 150 mm,
#: strategy 1, 277 templates: packing 1.1 -> 8 s CPU for the same 2 sheets), while the
#: optimizer's nets, where the check saves pages, have fewer. At 250 a 207-template dinosaur
#: net (200 mm, 300 steps) went on 2 pages instead of 3, but the strategy-1 dinosaur at 150 mm
#: (225 templates since the session-11 tab repairs) took fab from 5.0 to 10.5 s wall for the
#: same 2 sheets, against issue 9's 5 s
EXACT_MAX_SHAPES = 200


@dataclass(frozen=True)
class Placement:
    """Where one shape goes: p' = R(rotation) @ p + offset, on `sheet`."""

    sheet: int
    rotation: float
    offset: tuple[float, float]

    def apply(self, points: np.ndarray) -> np.ndarray:
        """points : (..., 2) float64 -> placed (..., 2) float64"""
        c, s = math.cos(self.rotation), math.sin(self.rotation)
        x, y = points[..., 0], points[..., 1]
        return np.stack([c * x - s * y + self.offset[0], s * x + c * y + self.offset[1]], axis=-1)


def _bbox_after(points, theta):
    c, s = math.cos(theta), math.sin(theta)
    x = c * points[:, 0] - s * points[:, 1]
    y = s * points[:, 0] + c * points[:, 1]
    return x.min(), y.min(), x.max(), y.max()


def pack(shapes, width: float, height: float, gap: float = 0.0, rotate: bool = True,
         one_per_sheet: bool = False, origin: tuple[float, float] = (0.0, 0.0),
         pixel: float | None = None) -> list[Placement]:
    """Place `shapes` on as few width x height areas as this packer manages.

    True-shape packing with rotations, largest first, first fit, on a
    conservative pixel grid (see :mod:`.raster`): shapes on one sheet never come
    closer than `gap` and stay inside the area. A shape too big for the grid at
    every tried rotation gets a sheet of its own at an orientation that fits.
    ``one_per_sheet=True`` gives each shape its own sheet, centred.

    Parameters
    ----------
    shapes : sequence of (n_i, 2) float64 polygons (or (k, 3, 2) triangles: their union)
    origin : top-left corner of the area on the sheet (e.g. the margins)
    pixel : grid pixel size (default: the longer side / 160)

    Returns
    -------
    list of Placement, one per shape, in the order given
    """
    if one_per_sheet:
        return _one_per_sheet(shapes, width, height, rotate, origin)
    return _pack_shapes([_as_geometry(s) for s in shapes], [np.asarray(s, dtype=np.float64).reshape(-1, 2)
                                                             for s in shapes],
                        width, height, gap, rotate, origin, pixel)


def _as_geometry(shape):
    """A shapely geometry for a polygon (n, 2) or a set of triangles (k, 3, 2)."""
    import shapely

    a = np.asarray(shape, dtype=np.float64)
    if a.ndim == 3:
        tris = shapely.polygons(np.concatenate([a, a[:, :1]], axis=1))
        g = shapely.union_all(shapely.make_valid(tris))
    else:
        g = shapely.Polygon(a)
        if not g.is_valid:
            g = shapely.make_valid(g)
    if g.is_empty or g.area == 0.0:
        g = shapely.MultiPoint(a.reshape(-1, 2)).convex_hull
    return g


def _pack_shapes(geoms, points, width, height, gap, rotate, origin, pixel, keep=None, triangles=None):
    """Raster packing; `keep[i]` (optional) is a placement used when shape i gets a sheet alone.

    triangles : optional list of (k_i, 3, 2) arrays; when given, shape i is their union and
      `geoms[i]` need only be a geometry with the same area and convex hull
    """
    fixed_pixel = pixel is not None
    pixel = pixel or max(width, height) * PIXEL_FRACTION
    angles, boxes = [], []
    for i in range(len(geoms)):
        a, box = _angles(i, geoms[i], points[i], width, height, rotate)
        angles.append(a)
        boxes.append(box)
    areas = [g.area for g in geoms]
    large = [box >= MIDDLE_SHARE * width * height for box in boxes]

    exact = triangles is None and EXACT_REACH is not None and len(geoms) <= EXACT_MAX_SHAPES

    def rasters(px):
        grow = gap / 2.0 + (EXACT_REACH * px if exact else px * math.sqrt(2.0) / 2.0)
        return [_shape_rasters(geoms[i], points[i], None if triangles is None else triangles[i],
                               angles[i], px, grow, large[i], exact) for i in range(len(geoms))]

    check = gap if exact else None
    # the drain repacks on a grid of half the pixel, unless the caller fixed the pixel
    grids = [Grid(rasters(pixel), width, height, pixel, check)]
    grids.append(grids[0] if fixed_pixel else Grid(rasters(pixel / 2), width, height, pixel / 2, check))
    best = nest(grids[0], grids[1], areas, boxes)
    placements: list[Placement | None] = [None] * len(geoms)
    alone: list[int] = []
    for i, spot in enumerate(best.spots):
        if spot is None:
            alone.append(i)
            continue
        s, r, dj, di, g = spot
        _, x0, y0 = grids[g].shapes[i].raster(r)
        px = grids[g].pixel
        placements[i] = Placement(s, float(angles[i][r] % (2 * math.pi)),
                                  (float(origin[0] + di * px - x0), float(origin[1] + dj * px - y0)))
    # shapes the grid cannot hold go alone, after the packed sheets
    k = best.sheets
    for n, i in enumerate(alone):
        if keep is not None and keep[i] is not None:
            placements[i] = Placement(k + n, keep[i].rotation, keep[i].offset)
        else:
            try:
                one = _one_per_sheet([points[i]], width, height, rotate, origin)[0]
            except SheetError:
                raise SheetError(f"template {i} does not fit the {width:.4g} x {height:.4g} area "
                                 f"{'at any orientation' if rotate else 'without turning it'}") from None
            placements[i] = Placement(k + n, one.rotation, one.offset)
    return placements


def _angles(i, geom, pts, width, height, rotate) -> tuple[list[float], float]:
    """Shape i's candidate rotations (radians) and the area of its smallest enclosing rectangle.

    Large shapes get a turn every 15 degrees as well: a sprawling template nests into
    another's concavities only at the right angle, and they are few. The others keep
    the fit and rectangle orientations with their quarter turns and four spread angles
    (more for middling shapes too turned a fragile template where a cutter's 0.1 mm
    steps run the blade along a flat fold: docs/optimize.md, "Packing").
    """
    import shapely

    fit = find_fit_angle(pts, width, height)
    if fit is None:
        raise SheetError(f"template {i} does not fit the {width:.4g} x {height:.4g} area at any orientation")
    hull = geom.hull if isinstance(geom, _HullArea) else geom
    box = float(shapely.minimum_rotated_rectangle(hull).area)
    if not rotate:
        return [0.0], box
    share = box / (width * height)
    extra = 24 if share >= LARGE_SHARE else 4
    return candidate_angles(hull, fit, extra=extra), box


def _shape_rasters(geom, pts, tris, angles, pixel, grow, large: bool, exact: bool = False) -> ShapeRasters:
    """Lazy rasters of one shape at each of `angles` (grown once for all of them), conservative
    for the `grow` of :mod:`.raster`; with `exact` the shape itself turned, to check spots on."""
    reach: list = []

    def make(r):
        if tris is not None:
            return rasterise_triangles(tris, angles[r], pixel, grow)
        if not reach:
            reach.append(grown(geom, grow))
        return rasterise(reach[0], angles[r], pixel)

    # lower bounds of each raster (it covers the shape and its turned bounding box)
    area = int(geom.area / pixel ** 2)
    bounds = []
    for a in angles:
        c, s_ = math.cos(a), math.sin(a)
        xs = c * pts[:, 0] - s_ * pts[:, 1]
        ys = s_ * pts[:, 0] + c * pts[:, 1]
        bounds.append((area, max(1, int((ys.max() - ys.min()) / pixel)), max(1, int((xs.max() - xs.min()) / pixel))))

    def turn(r):
        from shapely import affinity

        return affinity.rotate(geom, angles[r], origin=(0.0, 0.0), use_radians=True)

    return ShapeRasters(make, bounds, large, turn if exact else None)


def _one_per_sheet(shapes, width, height, rotate, origin) -> list[Placement]:
    """Each shape alone, turned to fit, centred (the paper's mode)."""
    boxes = []
    for i, pts in enumerate(shapes):
        pts = np.asarray(pts, dtype=np.float64)
        options = [0.0, math.pi / 2] if rotate else [0.0]
        if rotate:
            t = find_fit_angle(pts, width, height)
            if t is not None:
                options.append(-t)           # fit frame -> upright
                options.append(-t + math.pi / 2)
        best = None
        for th in options:
            x0, y0, x1, y1 = _bbox_after(pts, th)
            bw, bh = x1 - x0, y1 - y0
            if bw <= width + 1e-9 and bh <= height + 1e-9:
                if best is None or bw * bh < best[0] - 1e-12:
                    best = (bw * bh, th, x0, y0, bw, bh)
        if best is None:
            raise SheetError(f"template {i} does not fit the {width:.1f} x {height:.1f} mm printable area")
        _, th, x0, y0, bw, bh = best
        # lay wide side horizontal when that still fits: shelves fill better
        if rotate and bh > bw and bh <= width + 1e-9 and bw <= height + 1e-9:
            th += math.pi / 2
            x0, y0, x1, y1 = _bbox_after(pts, th)
            bw, bh = x1 - x0, y1 - y0
        boxes.append((i, th, x0, y0, bw, bh))

    placements: list[Placement | None] = [None] * len(boxes)
    for k, (i, th, x0, y0, bw, bh) in enumerate(boxes):
        dx = origin[0] + (width - bw) / 2 - x0
        dy = origin[1] + (height - bh) / 2 - y0
        placements[i] = Placement(k, float(th), (float(dx), float(dy)))
    return [p for p in placements if p is not None]


class _HullArea:
    """Stands in for a template's outline where only its area and hull matter."""

    def __init__(self, tri: np.ndarray):
        import shapely

        a = 0.5 * np.abs((tri[:, 1, 0] - tri[:, 0, 0]) * (tri[:, 2, 1] - tri[:, 0, 1])
                         - (tri[:, 1, 1] - tri[:, 0, 1]) * (tri[:, 2, 0] - tri[:, 0, 0]))
        self.area = float(a.sum())
        hull = convex_hull(tri.reshape(-1, 2))
        self.hull = shapely.Polygon(hull) if len(hull) >= 3 else shapely.MultiPoint(hull).convex_hull


def pack_net(net, gap: float | None = None, pixel: float | None = None, one_per_sheet: bool = False):
    """A copy of `net` with its templates packed onto sheets of the net's sheet size.

    Templates keep their order, faces and shape; their points are turned and
    moved onto the packed sheets, ``Template.sheet`` says which, and
    ``metrics.sheets`` counts the sheets.

    gap : distance kept between templates on a sheet (default 1/200 of the shorter side)
    """
    import dataclasses

    from ..unfold.net import Template

    w, h = net.sheet.width, net.sheet.height
    if one_per_sheet:
        templates = tuple(dataclasses.replace(t, sheet=i) for i, t in enumerate(net.templates))
    else:
        if gap is None:
            gap = min(w, h) / 200.0
        geoms = [_HullArea(t.points) for t in net.templates]
        points = [t.points.reshape(-1, 2) for t in net.templates]
        # a template that cannot share a sheet keeps the place it has on its own sheet
        keep = [Placement(0, 0.0, (0.0, 0.0)) for _ in net.templates]
        placed = _pack_shapes(geoms, points, w, h, gap, True, (0.0, 0.0), pixel, keep,
                              triangles=[t.points for t in net.templates])
        packed: list[Template] = []
        for t, p in zip(net.templates, placed):
            pts = p.apply(t.points)
            # rounding of the turn must not push a point past the sheet's edge
            pts[..., 0] = np.clip(pts[..., 0], 0.0, w)
            pts[..., 1] = np.clip(pts[..., 1], 0.0, h)
            turn = float((t.rotation - p.rotation) % (2 * math.pi))
            packed.append(Template(t.faces, pts, t.parent, int(p.sheet), turn))
        templates = tuple(packed)
    sheets = len({t.sheet for t in templates})
    metrics = dataclasses.replace(net.metrics, sheets=sheets)
    settings = dict(net.settings)
    settings["layout"] = "one-per-sheet" if one_per_sheet else "packed"
    return dataclasses.replace(net, templates=templates, metrics=metrics, settings=settings)
