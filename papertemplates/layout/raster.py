"""True-shape packing on a pixel grid, with rotations.

Each shape is grown by ``r = pixel * sqrt(2) / 2 + gap / 2`` and rasterised by
pixel centres. That raster is *conservative*: every point of the shape lies in
a marked pixel (a point is at most half a pixel diagonal from its pixel's
centre), and two shapes closer than `gap` mark a common pixel (the pixel of the
midpoint of their closest points is within r of both). So rasters placed
without a common pixel, on whole-pixel offsets, inside the area's grid, are
shapes that never overlap, keep `gap` apart and stay inside the area, whatever
the pixel size; the pixel size only trades density for time.

Placement is first fit by decreasing area: each shape goes on the first sheet
where some candidate rotation has a free spot, at the top-most, then left-most
free spot. All free spots of a raster are found at once and exactly: from its
row runs against a table of the sheet's occupied spans (small rasters), or from an
FFT correlation of the sheet's occupancy with the raster (large ones).

Checked spots: given the true shape at each spot (:meth:`RasterPacker.place`'s `exact`), the
rasters may be grown less than the conservative reach (``gap / 2`` and a tenth of a pixel in
:mod:`papertemplates.layout`) and only propose spots: one is taken when the true shape keeps
more than `gap` from every true shape on its sheet, so the guarantee above rests on that check
and the room the conservative raster wastes between shapes (about 1.9 pixel) is mostly used.
A raster still spans its grown shape's bounding box, so a spot inside the grid is inside the area.
"""


from __future__ import annotations

import heapq
import math

import numpy as np
import shapely
from scipy import fft as sfft
from scipy import ndimage
from shapely import affinity


def candidate_angles(geom, fit_angle: float | None, extra: int = 4) -> list[float]:
    """Rotations worth trying: the fit orientation and the minimum-area rectangle's (of `geom`, a
    shapely geometry: its hull gives the same rectangle), each with its quarter turns, and `extra`
    evenly spread ones (radians)."""
    base = []
    if fit_angle is not None:
        base.append(-fit_angle)
    try:
        rect = shapely.minimum_rotated_rectangle(geom)
        xy = np.asarray(rect.exterior.coords) if rect.geom_type == "Polygon" else None
    except (shapely.errors.GEOSException, AttributeError):
        xy = None
    if xy is not None and len(xy) >= 3:
        e = xy[1] - xy[0]
        base.append(-math.atan2(e[1], e[0]))
    out: list[float] = []
    for b in base:
        out.extend(b + k * math.pi / 2 for k in range(4))
    out.extend(k * 2 * math.pi / extra for k in range(extra))
    uniq: list[float] = []
    for a in out:
        a = a % (2 * math.pi)
        if all(min(abs(a - u), 2 * math.pi - abs(a - u)) > 1e-6 for u in uniq):
            uniq.append(a)
    return uniq


def grown(geom, grow: float):
    """`geom` grown by `grow` (the raster's reach), once per shape: growing commutes with turning."""
    with np.errstate(invalid="ignore"):      # GEOS meets degenerate slivers; the result still covers them
        return geom.buffer(grow, quad_segs=4)


def rasterise(geom, angle: float, pixel: float, grow: float | None = None):
    """Conservative raster of `geom` turned by `angle` and grown by `grow`.

    With ``grow=None`` `geom` is already grown (:func:`grown`), so a shape tried at
    many angles is buffered once.

    Returns (mask (mh, mw) bool, x0, y0): pixel (j, i) has its centre at
    (x0 + (i + 0.5) pixel, y0 + (j + 0.5) pixel) in the turned frame.
    """
    if grow is not None:
        geom = grown(geom, grow)
    g = affinity.rotate(geom, angle, origin=(0.0, 0.0), use_radians=True)
    minx, miny, maxx, maxy = g.bounds
    mw = max(1, int(math.ceil((maxx - minx) / pixel)))
    mh = max(1, int(math.ceil((maxy - miny) / pixel)))
    xs = minx + (np.arange(mw) + 0.5) * pixel
    ys = miny + (np.arange(mh) + 0.5) * pixel
    shapely.prepare(g)
    mask = shapely.intersects_xy(g, np.tile(xs, mh), np.repeat(ys, mw)).reshape(mh, mw)
    return mask, minx, miny


#: spot scores :meth:`RasterPacker.place` knows
TOP_LEFT = "top-left"
SCORES = (TOP_LEFT, "box", "contact")


class RasterPacker:
    """Sheets of nw x nh pixels filled shape by shape.

    Collisions of a shape with a sheet at every offset come from the raster's row
    runs ORed over the sheet's span table (one or two array ORs a run), or for large
    rasters from one FFT correlation; each sheet's table, transform, free regions,
    core and longest free runs are kept until the sheet changes.
    """

    def __init__(self, width: float, height: float, pixel: float, gap: float | None = None):
        self.pixel = pixel
        #: with a gap, a spot whose shape is given exactly (:meth:`place`'s `exact`) is taken only
        #: when the shape keeps more than `gap` from every shape placed so on its sheet
        self.gap = gap
        #: per sheet, the exact shapes placed on it (prepared shapely geometries)
        self.placed: list[list] = []
        self.nw = max(1, int(math.floor(width / pixel + 1e-9)))
        self.nh = max(1, int(math.floor(height / pixel + 1e-9)))
        # a circular correlation of period >= the sheet's size already gives every offset at which
        # the raster lies wholly inside the sheet without wrap-around (no zero padding to 2x needed)
        self.shape = (sfft.next_fast_len(self.nh, real=True), sfft.next_fast_len(self.nw, real=True))
        self.sheets: list[np.ndarray] = []
        self.free: list[int] = []
        self._fft: list[np.ndarray | None] = []
        self._spans: list[list[np.ndarray] | None] = []
        self._rooms: list[list | None] = []
        self._cores: list[int | None] = []
        self._longest: list[tuple[int, int] | None] = []
        #: (j0, i0, j1, i1) of each sheet's placed rasters (end exclusive)
        self._bbox: list[tuple[int, int, int, int]] = []
        self._frame_shape = (sfft.next_fast_len(self.nh + 2, real=True), sfft.next_fast_len(self.nw + 2, real=True))
        self._frame_fft: list[np.ndarray | None] = []

    def _sheet_core(self, s) -> int:
        """Largest chessboard distance from an occupied pixel or the edge over sheet s's free pixels."""
        if self._cores[s] is None:
            self._cores[s] = _core(~self.sheets[s])
        return self._cores[s]

    def _sheet_longest(self, s) -> tuple[int, int]:
        """Longest run of free pixels in a row and in a column of sheet s."""
        if self._longest[s] is None:
            free = ~self.sheets[s]
            self._longest[s] = (_longest_run(free), _longest_run(free.T))
        return self._longest[s]

    def _sheet_rooms(self, s) -> list[tuple[int, int, int]]:
        """(pixel count, height, width) of each free region of sheet s (8-connected), largest first."""
        if self._rooms[s] is None:
            free = ~self.sheets[s]
            lab, n = ndimage.label(free, structure=np.ones((3, 3), dtype=bool))
            if n == 0:
                self._rooms[s] = []
            else:
                sizes = np.bincount(lab.ravel(), minlength=n + 1)[1:]
                boxes = ndimage.find_objects(lab)
                rooms = [(int(c), b[0].stop - b[0].start, b[1].stop - b[1].start) for c, b in zip(sizes, boxes)]
                self._rooms[s] = sorted(rooms, reverse=True)
        return self._rooms[s]

    def _may_fit(self, s, count, mh, mw) -> bool:
        """A free region of sheet s could hold a connected raster of `count` pixels, mh x mw."""
        for c, h, w in self._sheet_rooms(s):
            if c < count:
                return False             # the rest are smaller still
            if h >= mh and w >= mw:
                return True
        return False

    def _sheet_fft(self, s):
        if self._fft[s] is None:
            self._fft[s] = sfft.rfft2(self.sheets[s].astype(np.float32), s=self.shape)
        return self._fft[s]

    def _sheet_spans(self, s) -> list[np.ndarray]:
        """Sheet s's run table: level k, (nh, nw - 2**k + 1) bool, says whether any of the 2**k
        pixels from (j, i) rightwards is occupied."""
        if self._spans[s] is None:
            levels = [self.sheets[s]]
            while 2 ** len(levels) <= self.nw:
                prev, half = levels[-1], 2 ** (len(levels) - 1)
                levels.append(prev[:, :-half] | prev[:, half:])
            self._spans[s] = levels
        return self._spans[s]

    def _spot(self, s: int, mask: np.ndarray, cache: dict, r: int, last_row: int | None = None):
        """Top-most, then left-most (dj, di) where mask fits on sheet s, or None.

        last_row : look no lower than this row (a spot found at another rotation is as good)
        """
        hits = self._hits(s, mask, cache, r, last_row)
        if hits is None:
            return None
        if not isinstance(hits, np.ndarray):
            return hits                  # the empty sheet's corner
        first = int(np.argmin(hits))      # row-major: smallest row, then column
        if hits.flat[first]:
            return None
        dj, di = divmod(first, hits.shape[1])
        return dj, di

    def _compact_spot(self, s: int, mask: np.ndarray, cache: dict, r: int):
        """The free (dj, di) on sheet s that grows the bounding box of its occupied pixels least
        (then top-most, left-most), as (growth, dj, di), or None.

        Growing the occupied box least keeps one large free region for the shapes still to
        come and puts a shape into a concavity of those placed (a tree into another's arms).
        """
        hits = self._hits(s, mask, cache, r, None)
        if hits is None:
            return None
        mh, mw = mask.shape
        if not isinstance(hits, np.ndarray):
            return 0, 0, 0
        j0, i0, j1, i1 = self._bbox[s]
        dj = np.arange(hits.shape[0])[:, None]
        di = np.arange(hits.shape[1])[None, :]
        box = ((np.maximum(j1, dj + mh) - np.minimum(j0, dj)) * (np.maximum(i1, di + mw) - np.minimum(i0, di)))
        growth = np.where(hits, np.iinfo(np.int64).max, box - (j1 - j0) * (i1 - i0))
        best = int(np.argmin(growth))     # row-major on a tie: top-most, then left-most
        if hits.flat[best]:
            return None
        a, b = divmod(best, hits.shape[1])
        return int(growth.flat[best]), a, b

    def _contact_spot(self, s: int, mask: np.ndarray, cache: dict, r: int):
        """The free (dj, di) on sheet s where the raster touches most occupied pixels and sheet
        edges (then top-most, left-most), as (-contact, dj, di), or None.

        Touching placed shapes and the edges is what nests a sprawling template: it turns
        into another's concavities and hugs the corner instead of sitting anywhere free.
        """
        hits = self._hits(s, mask, cache, r, None)
        if hits is None:
            return None
        if not isinstance(hits, np.ndarray):
            hits = np.zeros((self.nh - mask.shape[0] + 1, self.nw - mask.shape[1] + 1), dtype=bool)
        touch = self._touch(s, mask, cache, r)[:hits.shape[0], :hits.shape[1]]
        score = np.where(hits, np.inf, -touch)
        best = int(np.argmin(score))      # row-major on a tie: top-most, then left-most
        if hits.flat[best]:
            return None
        a, b = divmod(best, hits.shape[1])
        return -int(round(touch[a, b])), a, b

    def _touch(self, s: int, mask: np.ndarray, cache: dict, r: int) -> np.ndarray:
        """(nh - mh + 1, nw - mw + 1) float: pixels of the raster's one-pixel ring that are occupied
        on sheet s or outside it, per offset (an FFT correlation with the sheet framed as occupied)."""
        mh, mw = mask.shape
        key = ("ring", r)
        rf = cache.get(key)
        if rf is None:
            ring = np.zeros((mh + 2, mw + 2), dtype=bool)
            ring[1:-1, 1:-1] = mask
            ring = ndimage.binary_dilation(ring, structure=_CROSS) & ~ring
            rf = cache[key] = sfft.rfft2(ring[::-1, ::-1].astype(np.float32), s=self._frame_shape)
        if self._frame_fft[s] is None:
            framed = np.ones((self.nh + 2, self.nw + 2), dtype=np.float32)
            framed[1:-1, 1:-1] = self.sheets[s]
            self._frame_fft[s] = sfft.rfft2(framed, s=self._frame_shape)
        conv = sfft.irfft2(self._frame_fft[s] * rf, s=self._frame_shape)
        # ring pixel (a, b) sits on framed pixel (dj + a, di + b): the full overlap starts at mh + 1
        return conv[mh + 1:self.nh + 2, mw + 1:self.nw + 2]

    def _hits(self, s: int, mask: np.ndarray, cache: dict, r: int, last_row: int | None):
        """(rows, nw - mw + 1) bool collisions of mask with sheet s at each offset, (0, 0) for an
        empty sheet, or None when the mask cannot fit anywhere (too big, or a row or column of it
        longer than any free run of the sheet)."""
        mh, mw = mask.shape
        if mh > self.nh or mw > self.nw:
            return None
        occ = self.sheets[s]
        if not occ.any():
            return 0, 0
        runs = cache.get(("runs", r))
        if runs is None:
            runs = _row_runs(mask)
            # longest runs first: they rule most offsets out, so a full sheet is seen early
            runs = cache[("runs", r)] = runs[np.argsort(-runs[:, 2], kind="stable")].tolist()
            cache[("longest", r)] = (runs[0][2] if runs else 0, _longest_run(mask.T))
        # a row (column) of the raster needs as long a free run in some row (column) of the sheet
        long_row, long_col = cache[("longest", r)]
        free_row, free_col = self._sheet_longest(s)
        if long_row > free_row or long_col > free_col:
            return None
        rows = self.nh - mh + 1 if last_row is None else min(self.nh - mh + 1, last_row + 1)
        # both tests are exact; the run test costs one or two array ORs per run, the FFT a
        # fixed ~40 of them, so small rasters (most templates) take the runs
        if 2 * len(runs) * rows * (self.nw - mw + 1) <= _FFT_COST * self.nh * self.nw:
            hits = self._collisions_by_runs(s, runs, mh, mw, rows)
        else:
            hits = self._collisions_by_fft(s, mask, cache, r)[:rows] > 0.5
        return hits

    def _collisions_by_runs(self, s: int, runs: list, mh: int, mw: int, h: int) -> np.ndarray:
        """(h, nw - mw + 1) bool: offsets (of the first h rows) at which a raster with these row
        runs meets sheet s's occupied pixels (each run is the OR of two overlapping power-of-two spans)."""
        levels = self._sheet_spans(s)
        w = self.nw - mw + 1
        hits = None
        check = 1
        for n, (a, b, length) in enumerate(runs, 1):
            k = length.bit_length() - 1
            level = levels[k]
            span = level[a:a + h, b:b + w]
            if length != 1 << k:
                b2 = b + length - (1 << k)
                span = span | level[a:a + h, b2:b2 + w]
            if hits is None:
                hits = span if span.base is None else span.copy()    # a new array, never the table
            else:
                hits |= span
            if n == check:               # after 1, 2, 4, ... runs: stop once every offset is ruled out
                if hits.all():
                    break
                check *= 2
        if hits is None:
            return np.zeros((h, w), dtype=bool)
        return hits

    def _collisions_by_fft(self, s: int, mask: np.ndarray, cache: dict, r: int) -> np.ndarray:
        """(nh - mh + 1, nw - mw + 1) float: count of the raster's pixels on occupied ones per offset."""
        mh, mw = mask.shape
        mf = cache.get(r)
        if mf is None:
            mf = cache[r] = sfft.rfft2(mask[::-1, ::-1].astype(np.float32), s=self.shape)
        conv = sfft.irfft2(self._sheet_fft(s) * mf, s=self.shape)
        return conv[mh - 1:self.nh, mw - 1:self.nw]

    def place(self, masks, new_sheet_ok: bool = True, bounds=None, score: str = TOP_LEFT,
              cache: dict | None = None, exact=None):
        """Place one shape given its rasters per rotation; returns (sheet, rotation index, dj, di) or None.

        The shape goes on the first sheet where some rotation fits; on a new sheet when none
        does. There it takes, over all rotations, the spot `score` prefers: ``"top-left"`` the
        top-most, then left-most; ``"box"`` the one growing the sheet's occupied bounding box
        least (:meth:`_compact_spot`); ``"contact"`` the one touching most placed shapes and
        edges (:meth:`_contact_spot`).

        masks : list of (mh, mw) bool rasters, or of callables making them (made only when needed)
        bounds : optional list of (pixel count, mh, mw) lower bounds per rotation, used to skip
          sheets before a raster is made
        cache : the shape's own dict of what its rasters give (transforms, runs, cores), kept by
          the caller to reuse over packers of the same grid (a new one per call when None)
        exact : optional callable(r, dj, di) -> the shape as placed there (a shapely geometry in
          the area's frame); then the rasters need not be conservative: a spot is taken only once
          the true shape keeps more than the packer's gap from those on the sheet (spots tried in
          the order `score` prefers, at most :data:`EXACT_TRIES` a sheet)
        """
        if score not in SCORES:
            raise ValueError(f"score {score!r}: expected one of {', '.join(SCORES)}")
        made: dict = {}

        def mask(r):
            if r not in made:
                m = masks[r]
                made[r] = m() if callable(m) else m
            return made[r]

        if bounds is None:
            bounds = [(int(mask(r).sum()), *mask(r).shape) for r in range(len(masks))]
        need = min(b[0] for b in bounds)
        if cache is None:
            cache = {}
        cache.setdefault("cores", {})
        for s in range(len(self.sheets)):
            if self.free[s] < need:
                continue
            best = self._best_on(s, len(masks), mask, bounds, cache, score, exact)
            if best is not None:
                r, dj, di = best
                self._fill(s, made[r], dj, di, None if exact is None else exact(r, dj, di))
                return s, r, dj, di
        if not new_sheet_ok:
            return None
        fits = [r for r in range(len(masks)) if bounds[r][1] <= self.nh and bounds[r][2] <= self.nw
                and mask(r).shape[0] <= self.nh and mask(r).shape[1] <= self.nw]
        if not fits:
            return None
        s = self.add_sheet()
        # top-left: the first rotation that fits, in the corner; else the score chooses on the empty sheet
        best = (fits[0], 0, 0) if score == TOP_LEFT else self._best_on(s, len(masks), mask, bounds, cache, score)
        r, dj, di = best
        self._fill(s, made[r], dj, di, None if exact is None else exact(r, dj, di))
        return s, r, dj, di

    def _best_on(self, s: int, n: int, mask, bounds, cache: dict, score: str, exact=None):
        """(rotation, dj, di) of the spot `score` prefers on sheet s over n rotations, or None."""
        checked = exact is not None and self.gap is not None and bool(self.placed[s])
        if checked and score != TOP_LEFT:
            return self._best_checked(s, n, mask, bounds, cache, score, exact)
        best = self._best_raster(s, n, mask, bounds, cache, score)
        if not checked or best is None or self._clear(s, exact(*best)):
            return best
        # the raster's top-left spot is too near on the true shapes: the spots in order, checked
        return self._best_checked(s, n, mask, bounds, cache, score, exact)

    def _clear(self, s: int, geom) -> bool:
        """Whether `geom` keeps more than the gap from every shape placed on sheet s."""
        return not shapely.dwithin(self.placed[s], geom, self.gap).any()

    def _best_raster(self, s: int, n: int, mask, bounds, cache: dict, score: str):
        """(rotation, dj, di) of the spot `score` prefers on sheet s by the rasters alone, or None."""
        cores = cache["cores"]
        best = None
        for r in range(n):
            if not self._may_fit(s, *bounds[r]):
                continue
            m = mask(r)
            if r not in cores:
                cores[r] = _core(m)
            if not self._may_fit(s, int(m.sum()), *m.shape) or cores[r] > self._sheet_core(s):
                continue
            if score == TOP_LEFT:
                spot = self._spot(s, m, cache, r, None if best is None else best[1][0])
                got = None if spot is None else (*spot,)
            elif score == "box":
                got = self._compact_spot(s, m, cache, r)
            else:
                got = self._contact_spot(s, m, cache, r)
            if got is not None and (best is None or got < best[1]):
                best = (r, got)
                if score == TOP_LEFT and got == (0, 0):
                    break
        if best is None:
            return None
        return best[0], best[1][-2], best[1][-1]

    def _fits_raster(self, s: int, r: int, mask, bounds, cache: dict) -> bool:
        """Whether rotation r may fit sheet s at all, by its free regions and cores."""
        if not self._may_fit(s, *bounds[r]):
            return False
        m = mask(r)
        cores = cache["cores"]
        if r not in cores:
            cores[r] = _core(m)
        return self._may_fit(s, int(m.sum()), *m.shape) and cores[r] <= self._sheet_core(s)

    def _best_checked(self, s: int, n: int, mask, bounds, cache: dict, score: str, exact):
        """(rotation, dj, di) of the spot `score` prefers on sheet s, over n rotations, among those
        where the true shape keeps the gap from the shapes on the sheet, or None.

        Each rotation's free spots come in the score's order; the best head over all rotations is
        checked on the true shapes, and a failed one gives way to its rotation's next spot.
        """
        heads, spots = [], {}
        for r in range(n):
            if not self._fits_raster(s, r, mask, bounds, cache):
                continue
            spots[r] = self._ranked_spots(s, mask(r), cache, r, score)
            head = next(spots[r], None)
            if head is not None:
                heads.append((head[0], r, head[1], head[2]))
        heapq.heapify(heads)
        for _ in range(EXACT_TRIES):
            if not heads:
                return None
            _, r, dj, di = heapq.heappop(heads)
            if self._clear(s, exact(r, dj, di)):
                return r, dj, di
            head = next(spots[r], None)
            if head is not None:
                heapq.heappush(heads, (head[0], r, head[1], head[2]))
        return None

    def _ranked_spots(self, s: int, mask: np.ndarray, cache: dict, r: int, score: str):
        """The free (dj, di) of `mask` on sheet s as (key, dj, di), best first by `score` (the keys
        of :meth:`_spot`, :meth:`_compact_spot` and :meth:`_contact_spot`)."""
        hits = self._hits(s, mask, cache, r, None)
        if hits is None:
            return
        if not isinstance(hits, np.ndarray):
            hits = np.zeros((self.nh - mask.shape[0] + 1, self.nw - mask.shape[1] + 1), dtype=bool)
        w = hits.shape[1]
        free = np.flatnonzero(~hits)
        if score == TOP_LEFT:
            for k in free.tolist():
                dj, di = divmod(k, w)
                yield (dj, di), dj, di
            return
        if score == "box":
            mh, mw = mask.shape
            j0, i0, j1, i1 = self._bbox[s]
            dj = free // w
            di = free % w
            value = ((np.maximum(j1, dj + mh) - np.minimum(j0, dj)) * (np.maximum(i1, di + mw) - np.minimum(i0, di))
                     - (j1 - j0) * (i1 - i0))
        else:
            touch = self._touch(s, mask, cache, r)[:hits.shape[0], :w]
            value = -np.rint(touch.ravel()[free]).astype(np.int64)
        for k in np.argsort(value, kind="stable").tolist():     # stable: ties row-major
            dj, di = divmod(int(free[k]), w)
            yield (int(value[k]), dj, di), dj, di

    def add_sheet(self) -> int:
        """Open an empty sheet; returns its index."""
        self.placed.append([])
        self.sheets.append(np.zeros((self.nh, self.nw), dtype=bool))
        self.free.append(self.nh * self.nw)
        for cached in (self._fft, self._spans, self._rooms, self._cores, self._longest, self._frame_fft):
            cached.append(None)
        self._bbox.append((self.nh, self.nw, 0, 0))
        return len(self.sheets) - 1

    def put(self, s: int, mask: np.ndarray, dj: int, di: int, geom=None) -> None:
        """Place `mask` at pixel (dj, di) of sheet s unchecked (the caller knows it is free and
        inside), with its true shape `geom` for later checks when spots are checked exactly."""
        self._fill(s, mask, dj, di, geom)

    def _fill(self, s, mask, dj, di, geom=None):
        if geom is not None:
            shapely.prepare(geom)
            self.placed[s].append(geom)
        mh, mw = mask.shape
        self.sheets[s][dj:dj + mh, di:di + mw] |= mask
        self.free[s] -= int(mask.sum())
        j0, i0, j1, i1 = self._bbox[s]
        self._frame_fft[s] = None
        self._bbox[s] = (min(j0, dj), min(i0, di), max(j1, dj + mh), max(i1, di + mw))
        self._fft[s] = None
        self._spans[s] = None
        self._rooms[s] = None
        self._cores[s] = None
        self._longest[s] = None


#: spots checked on the true shapes per shape and sheet before the sheet counts as full for it
EXACT_TRIES = 60

#: what one FFT collision test costs, in array ORs over the sheet (measured: ~300 us against ~8 us)
_FFT_COST = 40


def _longest_run(mask: np.ndarray) -> int:
    """Length of the longest run of True pixels in any row of `mask` (nh, nw) bool."""
    if mask.size == 0 or not mask.any():
        return 0
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    edges = np.diff(padded, axis=1)
    _, starts = np.nonzero(edges == 1)
    _, ends = np.nonzero(edges == -1)
    return int((ends - starts).max())


def _row_runs(mask: np.ndarray) -> np.ndarray:
    """(k, 3) int64: row, first column and length of every run of True pixels in each row of `mask`."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    edges = np.diff(padded, axis=1)
    rows, starts = np.nonzero(edges == 1)
    _, ends = np.nonzero(edges == -1)        # row-major like the starts, so they pair up
    return np.column_stack([rows, starts, ends - starts]).astype(np.int64)


def _core(mask: np.ndarray) -> int:
    """Half-size of the largest square of True pixels in `mask` (chessboard distance transform).

    A raster fits a free region only if its largest square does: the sheet's
    core must be at least the shape's.
    """
    if not mask.any():
        return 0
    padded = np.zeros((mask.shape[0] + 2, mask.shape[1] + 2), dtype=bool)
    padded[1:-1, 1:-1] = mask
    return int(ndimage.distance_transform_cdt(padded, metric=_CHESSBOARD).max())


#: the chessboard metric's structure, made once (scipy would build it on every call)
_CHESSBOARD = np.ones((3, 3), dtype=bool)
#: 4-neighbours: a raster's ring are the pixels sharing a side with it
_CROSS = ndimage.generate_binary_structure(2, 1)


def rasterise_triangles(tri: np.ndarray, angle: float, pixel: float, grow: float):
    """Conservative raster of the union of triangles turned by `angle` and grown by `grow`.

    The same contract as :func:`rasterise`, computed directly: a pixel is marked
    when its centre lies within `grow` of some triangle (degenerate ones included).

    tri : (k, 3, 2) float64
    """
    c, s = math.cos(angle), math.sin(angle)
    x, y = tri[..., 0], tri[..., 1]
    t = np.stack([c * x - s * y, s * x + c * y], axis=-1)               # (k, 3, 2)
    lo = t.min(axis=1) - grow                                           # (k, 2)
    hi = t.max(axis=1) + grow
    x0, y0 = float(lo[:, 0].min()), float(lo[:, 1].min())
    mw = max(1, int(math.ceil((float(hi[:, 0].max()) - x0) / pixel)))
    mh = max(1, int(math.ceil((float(hi[:, 1].max()) - y0) / pixel)))
    # pixel index ranges whose centres can be within reach of each triangle
    i0 = np.clip(np.floor((lo[:, 0] - x0) / pixel - 0.5).astype(np.int64), 0, mw - 1)
    i1 = np.clip(np.ceil((hi[:, 0] - x0) / pixel - 0.5).astype(np.int64), 0, mw - 1)
    j0 = np.clip(np.floor((lo[:, 1] - y0) / pixel - 0.5).astype(np.int64), 0, mh - 1)
    j1 = np.clip(np.ceil((hi[:, 1] - y0) / pixel - 0.5).astype(np.int64), 0, mh - 1)
    nx, ny = i1 - i0 + 1, j1 - j0 + 1
    reps = nx * ny
    k = np.repeat(np.arange(len(t)), reps)
    local = np.arange(int(reps.sum())) - np.repeat(np.cumsum(reps) - reps, reps)
    ii = i0[k] + local % nx[k]
    jj = j0[k] + local // nx[k]
    px = x0 + (ii + 0.5) * pixel
    py = y0 + (jj + 0.5) * pixel
    d = _point_triangle_distance(px, py, t[k])
    mask = np.zeros((mh, mw), dtype=bool)
    hit = d <= grow
    mask[jj[hit], ii[hit]] = True
    return mask, x0, y0


def _point_triangle_distance(px, py, tri):
    """Distance of points (m,) to triangles (m, 3, 2); 0 inside."""
    best = np.full(len(px), np.inf)
    sides = []
    for a in range(3):
        ax, ay = tri[:, a, 0], tri[:, a, 1]
        bx, by = tri[:, (a + 1) % 3, 0], tri[:, (a + 1) % 3, 1]
        ex, ey = bx - ax, by - ay
        wx, wy = px - ax, py - ay
        ll = ex * ex + ey * ey
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.where(ll > 0, np.clip((wx * ex + wy * ey) / ll, 0.0, 1.0), 0.0)
        dx, dy = wx - u * ex, wy - u * ey
        best = np.minimum(best, np.sqrt(dx * dx + dy * dy))
        sides.append(ex * wy - ey * wx)
    s0, s1, s2 = sides
    inside = ((s0 >= 0) & (s1 >= 0) & (s2 >= 0)) | ((s0 <= 0) & (s1 <= 0) & (s2 <= 0))
    return np.where(inside, 0.0, best)
