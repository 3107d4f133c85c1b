"""Which order and which spot: the search over first-fit packings that keeps the fewest sheets.

One packing (:func:`_attempt`) places shapes one by one, each on the first sheet
where one of its rotations fits (:class:`.raster.RasterPacker`). What it gives
depends on the order and on the spot chosen on a sheet, so :func:`nest` runs a
few and keeps the one with the fewest sheets:

1. decreasing area, top-most then left-most spot (the packer of old: never worse than it);
2. decreasing area, the spot touching most placed shapes and sheet edges (``contact``);
3. decreasing area of the smallest enclosing rectangle, ``contact``.

Then :func:`_drain` empties the last sheet into the earlier ones: the shapes of
sheet k and of the last sheet are packed afresh onto one empty sheet, in several
orders and with several spot scores; a repack that holds all of sheet k's shapes
and more of the last sheet's than before replaces sheet k, and the last sheet keeps
what is left where it was. Once the last sheet is empty it is gone.

How much work the search does is fixed by the input (a budget of shape placements),
never by the clock, so the same shapes give the same packing. Every packing keeps
the raster's guarantee, so whichever is kept, shapes never overlap and keep the gap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .raster import TOP_LEFT, RasterPacker

#: shape placements the drain may spend (repacks x shapes in a repack)
DRAIN_BUDGET = 3000
#: spot scores a repack tries, in this order
REPACK_SCORES = ("contact", TOP_LEFT, "box")


@dataclass(frozen=True)
class Packing:
    """Per shape (sheet, rotation index, dj, di), or None for a shape the grid cannot hold;
    `sheets` counts the packer's sheets (shapes placed alone come after them)."""

    spots: tuple[tuple[int, int, int, int] | None, ...]
    sheets: int

    def key(self, cells: np.ndarray) -> tuple[int, float]:
        """Fewer sheets first; then the most uneven fill (the sum of squared fills: a nearly
        empty last sheet is the one the drain can empty).

        cells : (n,) raster pixel counts of each shape at its placed rotation, any scale
        """
        alone = sum(1 for s in self.spots if s is None)
        fill = np.zeros(max(1, self.sheets))
        for i, s in enumerate(self.spots):
            if s is not None:
                fill[s[0]] += cells[i]
        return self.sheets + alone, -float((fill ** 2).sum())

    def on(self, sheet: int) -> list[int]:
        """The shapes on `sheet`, in index order."""
        return [i for i, s in enumerate(self.spots) if s is not None and s[0] == sheet]


class ShapeRasters:
    """One shape's rotations and their rasters, made on first use and shared by every packing.

    make : callable(r) -> (mask (mh, mw) bool, x0, y0), the raster at rotation r
    bounds : (pixel count, mh, mw) lower bounds per rotation (to skip sheets before a raster is made)
    """

    def __init__(self, make, bounds: list[tuple[int, int, int]]):
        self._make = make
        self.bounds = bounds
        self._rasters: dict[int, tuple[np.ndarray, float, float]] = {}
        self._counts: dict[int, int] = {}
        #: what the packer derives from the rasters (transforms, runs, cores): the grid is the same
        self.cache: dict = {}
        self.makers = [lambda r=r: self.raster(r)[0] for r in range(len(bounds))]

    def raster(self, r: int) -> tuple[np.ndarray, float, float]:
        if r not in self._rasters:
            self._rasters[r] = self._make(r)
        return self._rasters[r]

    def count(self, r: int) -> int:
        """Pixels of the raster at rotation r."""
        if r not in self._counts:
            self._counts[r] = int(self.raster(r)[0].sum())
        return self._counts[r]


def _cells(shapes: list[ShapeRasters], packing: Packing) -> np.ndarray:
    return np.array([0 if s is None else shapes[i].count(s[1]) for i, s in enumerate(packing.spots)], float)


def _attempt(shapes: list[ShapeRasters], order, width: float, height: float, pixel: float,
             score: str) -> Packing:
    """One first-fit packing of all shapes in `order`."""
    packer = RasterPacker(width, height, pixel)
    spots: list = [None] * len(shapes)
    for i in order:
        spots[i] = packer.place(shapes[i].makers, new_sheet_ok=True, bounds=shapes[i].bounds, score=score,
                             cache=shapes[i].cache)
    return Packing(tuple(spots), len(packer.sheets))


def _one_sheet(shapes: list[ShapeRasters], order, width: float, height: float, pixel: float,
               score: str) -> dict[int, tuple[int, int, int]]:
    """Shapes of `order` that one empty sheet takes, first fit: shape -> (rotation, dj, di)."""
    packer = RasterPacker(width, height, pixel)
    packer.add_sheet()
    got = {}
    for i in order:
        spot = packer.place(shapes[i].makers, new_sheet_ok=False, bounds=shapes[i].bounds, score=score,
                             cache=shapes[i].cache)
        if spot is not None:
            got[i] = spot[1:]
    return got


def _repack_orders(own: list[int], last: list[int], areas, boxes) -> list[list[int]]:
    """Orders of sheet k's shapes `own` and the last sheet's `last` for a repack."""
    pool = own + last
    by_area = sorted(pool, key=lambda i: (-areas[i], i))
    by_box = sorted(pool, key=lambda i: (-boxes[i], -areas[i], i))
    # the last sheet's shapes first: they take the good spots, sheet k's own fill around them
    last_first = sorted(last, key=lambda i: (-areas[i], i)) + sorted(own, key=lambda i: (-areas[i], i))
    out: list[list[int]] = []
    for o in (by_area, last_first, by_box):
        if o not in out:
            out.append(o)
    return out


def _drain(shapes: list[ShapeRasters], best: Packing, areas, boxes, width: float, height: float,
           pixel: float, budget: int) -> Packing:
    """`best` with its last sheet emptied into the earlier ones as far as repacks manage.

    A repack of sheet k with the last sheet's shapes is taken when what it leaves out
    has less area than the last sheet had, and one sheet holds it (then it is the new
    last sheet): the last sheet's area only ever shrinks, so the loop ends.
    """
    spots = list(best.spots)
    sheets = best.sheets
    spent = [0]

    def one(order, score):
        spent[0] += len(order)
        return _one_sheet(shapes, order, width, height, pixel, score)

    while sheets > 1 and spent[0] < budget:
        last = sheets - 1
        here = Packing(tuple(spots), sheets)
        rest = here.on(last)
        left = sum(areas[i] for i in rest)
        step = None
        # the emptiest earlier sheets first: they have the room
        for k in sorted(range(last), key=lambda k: (sum(areas[i] for i in here.on(k)), k)):
            step = _repack(one, here.on(k), rest, left, areas, boxes, budget - spent[0], spent)
            if step is not None:
                got, out = step
                for i, (r, dj, di) in got.items():
                    spots[i] = (k, r, dj, di)
                for i, spot in out.items():
                    spots[i] = (last, *spot) if spot is not None else spots[i]
                break
        if step is None:
            break
        if not Packing(tuple(spots), sheets).on(last):
            sheets -= 1                 # the last sheet is empty: it is no more
    return Packing(tuple(spots), sheets)


def _repack(one, own: list[int], rest: list[int], left: float, areas, boxes, budget: int, spent: list[int]):
    """The repack of sheet k's shapes `own` with the last sheet's `rest` that leaves out least area,
    if less than `left`: (shape -> (rotation, dj, di) on sheet k, shape -> its new spot on the last
    sheet, None where it keeps its spot there), or None."""
    start = spent[0]
    best = None
    for order in _repack_orders(own, rest, areas, boxes):
        for score in REPACK_SCORES:
            if spent[0] - start >= budget:
                return best
            got = one(order, score)
            out = [i for i in order if i not in got]
            out_area = sum(areas[i] for i in out)
            if out_area >= left - 1e-9 or (best is not None and out_area >= best[2] - 1e-9):
                continue
            moved = _fits_last(one, out, rest)
            if moved is not None:
                best = (got, moved, out_area)
                if not out:
                    return best[:2]     # the whole last sheet moved: nothing beats that
    return None if best is None else best[:2]


def _fits_last(one, out: list[int], rest: list[int]):
    """New spots for `out` on the last sheet: each keeps its own when all were there, else one
    sheet packed afresh; None when one sheet does not take them all."""
    if all(i in rest for i in out):
        return {i: None for i in out}
    for score in REPACK_SCORES:
        got = one(out, score)
        if len(got) == len(out):
            return got
    return None


def nest(shapes: list[ShapeRasters], areas, boxes, width: float, height: float, pixel: float,
         budget: int = DRAIN_BUDGET) -> Packing:
    """The packing with the fewest sheets this search finds (see the module's docstring).

    areas : (n,) float64 shape areas; boxes : (n,) float64 areas of their smallest enclosing rectangles
    budget : shape placements the drain may spend
    """
    n = len(shapes)
    by_area = sorted(range(n), key=lambda i: (-areas[i], i))
    by_box = sorted(range(n), key=lambda i: (-boxes[i], -areas[i], i))
    floor = max(1, math.ceil(sum(areas) / (width * height) - 1e-9))
    best: Packing | None = None
    best_key = None
    for order, score in ((by_area, TOP_LEFT), (by_area, "contact"), (by_box, "contact")):
        got = _attempt(shapes, order, width, height, pixel, score)
        key = got.key(_cells(shapes, got))
        if best is None or key < best_key:
            best, best_key = got, key
        if best_key[0] <= floor:
            return best                 # no packing has fewer sheets than the area needs
    return _drain(shapes, best, areas, boxes, width, height, pixel, budget)
