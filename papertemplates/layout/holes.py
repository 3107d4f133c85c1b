"""Put one more shape on a packed sheet, into the room its shapes leave, without moving them.

Used by the fabrication's split for pages (:mod:`papertemplates.fabricate.pagesplit`): a part
cut off a template goes beside another sheet's templates. Conservative rasters, as in
:mod:`.raster`: every shape is grown by half the gap plus half a pixel's diagonal and marks
the pixels whose centres it covers, so a shape whose raster meets none of the sheet's marked
pixels, on a whole-pixel offset inside the area's grid, keeps at least `gap` from every shape
already there and lies inside the area. The free offsets of each rotation come at once from an
FFT correlation; the spot taken is then checked on the true outlines with shapely as well.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import fft as sfft

from .raster import rasterise

#: rotations a shape is tried at, every 10 degrees: a hole takes a part only at the right angle
#: (every 5 degrees found the same rooms on the bunny for 1.5 times the time)
TURNS = 36
#: pixel of the grid, mm: finer than the packer's (1/160 of the longer side), as the holes are tight
PIXEL = 1.0
#: free spots of one rotation checked on the true outlines (the rasters' spots are conservative:
#: the first nearly always holds)
CHECKS = 8


class SheetRoom:
    """The room a packed sheet's shapes leave, for more shapes put in without moving them.

    placed : (m_i, 2) float64 polygons as they lie on the sheet; the area is width x height
    from `origin`. The sheet's raster and its FFT are made once and kept until :meth:`add`.
    """

    def __init__(self, placed: list[np.ndarray], width: float, height: float, gap: float,
                 origin: tuple[float, float] = (0.0, 0.0), pixel: float = PIXEL):
        self.width, self.height, self.gap, self.origin, self.pixel = width, height, gap, origin, pixel
        self.grow = gap / 2.0 + pixel * math.sqrt(2.0) / 2.0
        self.nh = int(math.floor(height / pixel + 1e-9))
        self.nw = int(math.floor(width / pixel + 1e-9))
        self.shape = (sfft.next_fast_len(self.nh, real=True), sfft.next_fast_len(self.nw, real=True))
        self.placed = list(placed)
        self._fft: np.ndarray | None = None
        self._others = None

    def add(self, polygon: np.ndarray) -> None:
        """One more shape on the sheet: (n, 2) float64 as it lies there."""
        self.placed.append(polygon)
        self._fft, self._others = None, None

    def _sheet_fft(self) -> np.ndarray:
        if self._fft is None:
            taken = _sheet_raster(self.placed, self.nw, self.nh, self.origin, self.pixel, self.grow)
            self._fft = sfft.rfft2(taken.astype(np.float64), self.shape)
        return self._fft

    def _union(self):
        import shapely

        if self._others is None and self.placed:
            self._others = shapely.union_all([shapely.make_valid(shapely.Polygon(p)) for p in self.placed])
            shapely.prepare(self._others)
        return self._others

    def turned(self, shape: np.ndarray, turns: int = TURNS) -> TurnedShape:
        """`shape` ((n, 2) float64 in its own frame) made ready for :meth:`fit` on this sheet or
        any other of the same area, gap and pixel."""
        return TurnedShape(shape, self.grow, self.pixel, self.shape, turns)

    def fit(self, piece: TurnedShape) -> tuple[float, tuple[float, float]] | None:
        """Where `piece` goes among the placed shapes: (rotation, offset) with
        p' = R(rotation) @ p + offset, or None when no spot keeps `gap` from them. Of the free
        spots, the one nearest the area's top-left corner (row, then column) over all rotations;
        on a tie the first rotation (0 first)."""
        best = None
        sheet = self._sheet_fft()
        for r, theta in enumerate(piece.angles):
            mask, x0, y0 = piece.raster(r)
            mh, mw = mask.shape
            if mh > self.nh or mw > self.nw:
                continue
            # hits[dj, di]: taken pixels the raster meets with its corner at sheet pixel (dj, di);
            # a correlation of period >= the sheet's size: no wrap-around reaches those offsets
            full = sfft.irfft2(sheet * piece.kernel(r), self.shape)
            hits = full[mh - 1:self.nh, mw - 1:self.nw]
            free = np.argwhere(hits < 0.5)
            for dj, di in free[:CHECKS].tolist():        # top-left first, checked on the true outlines
                if best is not None and (dj, di) >= best[0]:
                    break
                off = (self.origin[0] + di * self.pixel - x0, self.origin[1] + dj * self.pixel - y0)
                if self._clear(piece.geom, theta, off):
                    best = ((dj, di), theta, off)
                    break
        if best is None:
            return None
        return best[1], (float(best[2][0]), float(best[2][1]))

    def _clear(self, piece, theta: float, off: tuple[float, float]) -> bool:
        """Whether `piece` turned by theta and moved by `off` lies inside the area and keeps more
        than `gap` from the placed shapes (true outlines)."""
        import shapely
        from shapely import affinity

        moved = affinity.translate(affinity.rotate(piece, theta, origin=(0.0, 0.0), use_radians=True), off[0], off[1])
        x0, y0, x1, y1 = moved.bounds
        ox, oy = self.origin
        if x0 < ox - 1e-9 or y0 < oy - 1e-9 or x1 > ox + self.width + 1e-9 or y1 > oy + self.height + 1e-9:
            return False
        others = self._union()
        return others is None or not shapely.dwithin(moved, others, self.gap)


class TurnedShape:
    """One shape's conservative rasters at `turns` rotations and their FFTs, made on first use
    (a part is tried on several sheets). geom : the true shape (shapely)."""

    def __init__(self, shape: np.ndarray, grow: float, pixel: float, fft_shape: tuple[int, int], turns: int):
        import shapely

        self.geom = shapely.make_valid(shapely.Polygon(shape))
        self._reach = self.geom.buffer(grow, quad_segs=4)
        self.pixel, self.fft_shape = pixel, fft_shape
        self.angles = [2.0 * math.pi * r / turns for r in range(turns)]
        self._rasters: dict[int, tuple[np.ndarray, float, float]] = {}
        self._kernels: dict[int, np.ndarray] = {}

    def raster(self, r: int) -> tuple[np.ndarray, float, float]:
        if r not in self._rasters:
            self._rasters[r] = rasterise(self._reach, self.angles[r], self.pixel)
        return self._rasters[r]

    def kernel(self, r: int) -> np.ndarray:
        if r not in self._kernels:
            mask = self.raster(r)[0]
            self._kernels[r] = sfft.rfft2(mask[::-1, ::-1].astype(np.float64), self.fft_shape)
        return self._kernels[r]


def place_in_holes(shape: np.ndarray, placed: list[np.ndarray], width: float, height: float, gap: float,
                   origin: tuple[float, float] = (0.0, 0.0), pixel: float = PIXEL, turns: int = TURNS
                   ) -> tuple[float, tuple[float, float]] | None:
    """:meth:`SheetRoom.fit` of `shape` on a sheet holding `placed` (one shape, one sheet)."""
    room = SheetRoom(placed, width, height, gap, origin, pixel)
    return room.fit(room.turned(shape, turns))


def _sheet_raster(placed: list[np.ndarray], nw: int, nh: int, origin: tuple[float, float], pixel: float,
                  grow: float) -> np.ndarray:
    """(nh, nw) bool: pixels whose centre lies within `grow` of a placed shape."""
    import shapely

    taken = np.zeros((nh, nw), bool)
    if not placed:
        return taken
    union = shapely.union_all([shapely.make_valid(shapely.Polygon(p)) for p in placed]).buffer(grow, quad_segs=4)
    xs = origin[0] + (np.arange(nw) + 0.5) * pixel
    ys = origin[1] + (np.arange(nh) + 0.5) * pixel
    gx, gy = np.meshgrid(xs, ys)
    shapely.prepare(union)
    taken[:] = shapely.contains_xy(union, gx, gy) | shapely.intersects_xy(union, gx, gy)
    return taken


