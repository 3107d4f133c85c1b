"""Which order and which spot: the search over first-fit packings that keeps the fewest sheets.

One packing (:func:`_attempt`) places shapes one by one, each on the first sheet
where one of its rotations fits (:class:`.raster.RasterPacker`). What it gives
depends on the order and on the spot chosen on a sheet, so :func:`nest` runs
:data:`ATTEMPTS` (by default only the packer of old: decreasing area, top-most then
left-most spot, so the search is never worse than it) and keeps the fewest sheets.

When two or more shapes sprawl (:data:`SEED_SHARE`) and first fit's sheets are thinly
filled (:data:`SEED_FILL`), :func:`_seeded` packs sheet by sheet too, in the orders of
:data:`SEED_ORDERS`, each sheet opened at the rotation of its largest shape that lets most of
the next sprawling shapes join it; such a packing is kept when it has fewer sheets.

A light last sheet (:data:`LIGHT`) may vanish on a grid of half the pixel, whose
rasters waste less room around each shape (the conservative raster keeps about
``gap + 1.9 pixel`` between shapes): the shapes are packed once more on it. Then
:func:`_drain` empties a still light last sheet into the earlier ones: the shapes
of sheet k and of the last sheet are packed afresh onto one empty sheet of the
finer grid, in several orders and with several spot scores. A repack that leaves
out less area than the last sheet holds replaces sheet k, and what it leaves out
is the new last sheet; once that is empty it is gone.

How much work the search does is fixed by the input (a budget of shape placements
times rotations), never by the clock, so the same shapes give the same packing.
Every packing keeps the raster's guarantee, whatever grid a sheet was packed on,
so shapes never overlap and keep the gap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .raster import TOP_LEFT, RasterPacker

#: packings tried, in this order: (order, spot score for the large shapes); orders
#: "area" and "box" are by decreasing area and decreasing smallest enclosing rectangle
ATTEMPTS = (("area", TOP_LEFT),)
#: what the drain may spend, in shape placements times their rotations over all its repacks
#: (a repack of the dinosaur's fullest sheet, ~110 templates, is ~1200 of them)
DRAIN_BUDGET = 2000
#: a last sheet is light, worth the finer grid and the drain, when its rasters take at most this
#: share of all sheets' rasters: the finer grid saves 6-12 % of the rasters' area (bunny, dinosaur),
#: so a heavier last sheet rarely goes (measured: the cutter bunny's 12.6 % of a sheet against
#: 2.5 sheets of rasters went; the dinosaur's 19 % against 1.8 did not)
LIGHT = 0.06
#: jittered orders a repack tries after the fixed ones, and how far their areas are scaled
SHUFFLES = 6
JITTER = 0.35
#: spot scores a repack with large shapes tries, in this order
REPACK_SCORES = ("contact", TOP_LEFT, "box")

#: a spot: (sheet, rotation index, dj, di, grid), grid 0 the packing's, 1 the drain's finer one
Spot = tuple[int, int, int, int, int]


@dataclass(frozen=True)
class Packing:
    """Per shape its spot, or None for a shape no grid holds; `sheets` counts the sheets
    (shapes placed alone come after them)."""

    spots: tuple[Spot | None, ...]
    sheets: int

    def on(self, sheet: int) -> list[int]:
        """The shapes on `sheet`, in index order."""
        return [i for i, s in enumerate(self.spots) if s is not None and s[0] == sheet]


class ShapeRasters:
    """One shape's rotations and their rasters, made on first use and shared by every packing.

    make : callable(r) -> (mask (mh, mw) bool, x0, y0), the raster at rotation r
    bounds : (pixel count, mh, mw) lower bounds per rotation (to skip sheets before a raster is made)
    large : whether spot scores other than top-left apply (small shapes just fill holes, and
      would cost an FFT per spot test where row runs do)
    turn : optional callable(r) -> the true shape turned to rotation r (a shapely geometry in the
      rasters' frame): then spots are checked on it (:meth:`.raster.RasterPacker.place`'s `exact`)
    """

    def __init__(self, make, bounds: list[tuple[int, int, int]], large: bool = True, turn=None):
        self._make = make
        self.bounds = bounds
        self.large = large
        self.turn = turn
        self._turned: dict[int, object] = {}
        self._rasters: dict[int, tuple[np.ndarray, float, float]] = {}
        self._counts: dict[int, int] = {}
        #: what the packer derives from the rasters (transforms, runs, cores): the grid is the same
        self.cache: dict = {}
        self.makers = [lambda r=r: self.raster(r)[0] for r in range(len(bounds))]

    def raster(self, r: int) -> tuple[np.ndarray, float, float]:
        if r not in self._rasters:
            self._rasters[r] = self._make(r)
        return self._rasters[r]

    def at(self, r: int, dj: int, di: int, pixel: float):
        """The true shape at rotation r placed with its raster at pixel (dj, di) of the area."""
        from shapely import affinity

        if r not in self._turned:
            self._turned[r] = self.turn(r)
        _, x0, y0 = self.raster(r)
        return affinity.translate(self._turned[r], di * pixel - x0, dj * pixel - y0)

    def count(self, r: int) -> int:
        """Pixels of the raster at rotation r."""
        if r not in self._counts:
            self._counts[r] = int(self.raster(r)[0].sum())
        return self._counts[r]


@dataclass(frozen=True)
class Grid:
    """The rasters of every shape on one pixel grid of the width x height area."""

    shapes: list[ShapeRasters]
    width: float
    height: float
    pixel: float
    #: the gap the true shapes keep when the shapes are checked exactly (their `turn` given)
    gap: float | None = None

    @property
    def cells(self) -> int:
        """Pixels of a sheet (as :class:`.raster.RasterPacker` makes it)."""
        return (max(1, int(math.floor(self.width / self.pixel + 1e-9)))
                * max(1, int(math.floor(self.height / self.pixel + 1e-9))))

    def packer(self) -> RasterPacker:
        return RasterPacker(self.width, self.height, self.pixel, self.gap)

    def exact(self, i: int):
        """Shape i's exact placement for :meth:`.raster.RasterPacker.place`, or None."""
        sh = self.shapes[i]
        if sh.turn is None or self.gap is None:
            return None
        return lambda r, dj, di: sh.at(r, dj, di, self.pixel)


def _shares(grids: list[Grid], packing: Packing) -> np.ndarray:
    """(sheets,) share of each sheet its shapes' rasters take."""
    fill = np.zeros(max(1, packing.sheets))
    for i, s in enumerate(packing.spots):
        if s is not None:
            g = grids[s[4]]
            fill[s[0]] += g.shapes[i].count(s[1]) / g.cells
    return fill


def _light(shares: np.ndarray) -> bool:
    """Whether the last of these sheets' raster shares is light (see :data:`LIGHT`)."""
    return len(shares) > 1 and shares[-1] <= LIGHT * shares.sum()


def _key(grids: list[Grid], packing: Packing) -> tuple[int, float]:
    """Fewer sheets first; then the lighter last sheet (the one the drain may empty)."""
    alone = sum(1 for s in packing.spots if s is None)
    return packing.sheets + alone, float(_shares(grids, packing)[-1])


def _attempt(grid: Grid, order, score: str, index: int = 0) -> Packing:
    """One first-fit packing of all shapes in `order` on `grid` (`index` in the spots)."""
    packer = grid.packer()
    spots: list = [None] * len(grid.shapes)
    for i in order:
        sh = grid.shapes[i]
        got = packer.place(sh.makers, new_sheet_ok=True, bounds=sh.bounds,
                           score=score if sh.large else TOP_LEFT, cache=sh.cache, exact=grid.exact(i))
        spots[i] = None if got is None else (*got, index)
    return Packing(tuple(spots), len(packer.sheets))


def _one_sheet(grid: Grid, order, score: str) -> dict[int, tuple[int, int, int]]:
    """Shapes of `order` that one empty sheet takes, first fit: shape -> (rotation, dj, di)."""
    packer = grid.packer()
    packer.add_sheet()
    got = {}
    for i in order:
        sh = grid.shapes[i]
        spot = packer.place(sh.makers, new_sheet_ok=False, bounds=sh.bounds,
                            score=score if sh.large else TOP_LEFT, cache=sh.cache, exact=grid.exact(i))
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
    # then decreasing area, each shape's area scaled by a random factor: shapes of like size trade places
    rng = np.random.default_rng(len(pool))
    weights = np.asarray([areas[i] for i in pool], dtype=np.float64)
    jittered = [[pool[j] for j in np.lexsort((np.asarray(pool), -weights * f)).tolist()]
                for f in rng.uniform(1.0 - JITTER, 1.0 + JITTER, (SHUFFLES, len(pool)))]
    out: list[list[int]] = []
    for o in (by_area, last_first, by_box, *jittered):
        if o not in out:
            out.append(o)
    return out


class _Budget:
    """Shape placements times rotations left to the drain."""

    def __init__(self, grid: Grid, left: int):
        self.grid, self.left = grid, left

    def one_sheet(self, order, score) -> dict[int, tuple[int, int, int]]:
        self.left -= sum(len(self.grid.shapes[i].bounds) for i in order)
        return _one_sheet(self.grid, order, score)


def _drain(grids: list[Grid], best: Packing, areas, boxes, budget: int) -> Packing:
    """`best` with its light last sheet emptied into the earlier ones as far as repacks on
    ``grids[1]`` manage.

    A repack of sheet k with the last sheet's shapes is taken when what it leaves out
    has less area than the last sheet had, and one sheet holds it (then it is the new
    last sheet): the last sheet's area only ever shrinks, so the loop ends.
    """
    spots = list(best.spots)
    sheets = best.sheets
    money = _Budget(grids[1], budget)
    large = [s.large for s in grids[1].shapes]
    while sheets > 1 and money.left > 0:
        last = sheets - 1
        here = Packing(tuple(spots), sheets)
        if not _light(_shares(grids, here)):
            break                       # too much to spread over the earlier sheets' holes
        rest = here.on(last)
        left = sum(areas[i] for i in rest)
        step = None
        # each order on every earlier sheet before the next order; the emptiest sheets first
        ks = sorted(range(last), key=lambda k: (sum(areas[i] for i in here.on(k)), k))
        orders = {k: _repack_orders(here.on(k), rest, areas, boxes) for k in ks}
        for v in range(max(len(o) for o in orders.values())):
            for k in ks:
                if v < len(orders[k]) and money.left > 0:
                    step = _repack(money, orders[k][v], here.on(k), rest, left, areas, large)
                    if step is not None:
                        break
            if step is not None:
                break
        if step is None:
            break
        got, out = step
        for i, (r, dj, di) in got.items():
            spots[i] = (k, r, dj, di, 1)
        for i, spot in out.items():
            if spot is not None:
                spots[i] = (last, *spot, 1)
        if not Packing(tuple(spots), sheets).on(last):
            sheets -= 1                 # the last sheet is empty: it is no more
    return Packing(tuple(spots), sheets)


def _repack(money: _Budget, order: list[int], own: list[int], rest: list[int], left: float, areas, large):
    """The repack of sheet k's shapes `own` with the last sheet's `rest`, in `order`, that leaves
    out least area, if less than `left`: (shape -> (rotation, dj, di) on sheet k, shape -> its new
    spot on the last sheet, None where it keeps its spot there), or None."""
    best = None
    # small shapes take the top-left spot whatever the score: one score is enough without large ones
    scores = REPACK_SCORES if any(large[i] for i in order) else (TOP_LEFT,)
    for score in scores:
        if money.left <= 0:
            break
        got = money.one_sheet(order, score)
        out = [i for i in order if i not in got]
        out_area = sum(areas[i] for i in out)
        if out_area >= left - 1e-9 or (best is not None and out_area >= best[2] - 1e-9):
            continue
        moved = _fits_last(money, out, rest)
        if moved is not None:
            best = (got, moved, out_area)
            if not out:
                break                   # the whole last sheet moved: nothing beats that
    return None if best is None else best[:2]


def _fits_last(money: _Budget, out: list[int], rest: list[int]):
    """New spots for `out` on the last sheet: each keeps its own when all were there, else one
    sheet packed afresh; None when one sheet does not take them all."""
    if all(i in rest for i in out):
        return {i: None for i in out}
    for score in REPACK_SCORES:
        got = money.one_sheet(out, score)
        if len(got) == len(out):
            return got
    return None


#: a sheet opened by a sprawling shape tries it at each rotation in these corners of the empty
#: sheet ("top-left", "top-right"; with every rotation turned half a turn too the other two are
#: the same packings turned over): the top-right corner too cost twice the time and won no page
#: on the bunny's outlines (tests/data/outlines)
SEED_CORNERS = ("top-left",)
#: the sprawling shapes still to place that an opening is judged by (the largest first): 3 left the
#: default-run bunny at 200 mm on 7 pages, 6 and 10 gave 6
SEED_PARTNERS = 6
#: orders of the seeded packings, each kept when it has fewer sheets than the best before it
#: (decreasing area, then decreasing enclosing rectangle: 7 -> 6 pages on a 28-piece bunny net
#: at 200 mm where decreasing area stayed on 7)
SEED_ORDERS = ("area", "box")
#: the seeded packings run only when one sheet fewer than first fit's needs a mean fill of at
#: most this share of a sheet: where they saved a sheet on the bunny at 200 mm that was 0.39
#: (2.35 sheets of paper on 6); where one fewer needed 0.45-0.58 they saved none and cost 3-9 s
#: CPU (tests/data/outlines: `-compact`, `-w300-seed2`, `steps2000`, the cutter bunny)
SEED_FILL = 0.42
#: shapes whose smallest enclosing rectangle covers this share of the area open sheets by the
#: search of :func:`_opening` (the share of :data:`papertemplates.layout.LARGE_SHARE`'s 24 rotations)
SEED_SHARE = 0.08


def _seeded(grid: Grid, order: list[int], areas, boxes, index: int = 0, beat: int | None = None) -> Packing | None:
    """Sheet by sheet: each sheet opens with the largest shape left, at the rotation and corner
    (:func:`_opening`) that lets the most area of the next sprawling shapes join it, and then takes
    every shape left that fits, in `order` (first fit on this one sheet).

    First fit opens a sheet with its shape at the first rotation that fits, in the corner; two
    sprawling trees share a sheet only at a few rotations of both (the bunny at 200 mm), which
    the opening search tries.

    boxes : (n,) float64 areas of the shapes' smallest enclosing rectangles (which shapes sprawl:
      :data:`SEED_SHARE`)
    beat : optional sheet count to beat: None is returned once the sheets so far and the area
      of the shapes left show the packing cannot have fewer
    """
    cells = grid.width * grid.height
    sprawl = [boxes[i] >= SEED_SHARE * cells for i in range(len(grid.shapes))]
    spots: list = [None] * len(grid.shapes)
    left = list(order)
    sheet = 0
    while left:
        if beat is not None and sheet + math.ceil(sum(areas[i] for i in left) / cells - 1e-9) >= beat:
            return None
        packer, got = _opening(grid, left, areas, sprawl)
        if packer is None:
            left = left[1:]              # the largest shape left fits no empty sheet: it goes alone
            continue
        for i in left:
            if i not in got:
                sh = grid.shapes[i]
                spot = packer.place(sh.makers, new_sheet_ok=False, bounds=sh.bounds,
                                    score=TOP_LEFT, cache=sh.cache, exact=grid.exact(i))
                if spot is not None:
                    got[i] = spot[1:]
        for i, (r, dj, di) in got.items():
            spots[i] = (sheet, r, dj, di, index)
        left = [i for i in left if i not in got]
        sheet += 1
    return Packing(tuple(spots), sheet)


def _opening(grid: Grid, left: list[int], areas, sprawl: list[bool]):
    """A one-sheet packer holding ``left[0]`` and the sprawling shapes of `left` it lets in, and
    what they got (shape -> (rotation, dj, di)); (None, {}) when ``left[0]`` fits no empty sheet.

    A sprawling ``left[0]`` tries each rotation in each of :data:`SEED_CORNERS`, judged by the area
    of the next :data:`SEED_PARTNERS` sprawling shapes that then fit (first fit, top-left spots, in
    `left`'s order); the first best wins. Another takes its first rotation that fits, top-left.
    """
    first = left[0]
    sh = grid.shapes[first]
    partners = [i for i in left[1:] if sprawl[i]][:SEED_PARTNERS] if sprawl[first] else []
    total = sum(areas[i] for i in partners)
    best: tuple[RasterPacker | None, dict[int, tuple[int, int, int]], float] = (None, {}, -1.0)
    for r in range(len(sh.bounds)):
        mask, _, _ = sh.raster(r)
        for corner in SEED_CORNERS if partners else SEED_CORNERS[:1]:
            got = _open_at(grid, first, r, mask, corner, partners, areas, total, best[2])
            if got is not None and got[2] > best[2] + 1e-9:
                best = got
        if best[0] is not None and (not partners or best[2] >= total - 1e-9):
            break                        # nothing to judge by, or every partner joined: none does better
    return best[0], best[1]


def _open_at(grid: Grid, first: int, r: int, mask: np.ndarray, corner: str, partners: list[int], areas,
             total: float, beat: float):
    """(packer, shape -> (rotation, dj, di), area joined) of shape `first` at rotation r in
    `corner` of an empty sheet with `partners` placed after it, or None when it does not fit
    the sheet or the partners cannot join more than `beat` (they are tried no further)."""
    packer = grid.packer()
    if mask.shape[0] > packer.nh or mask.shape[1] > packer.nw:
        return None
    packer.add_sheet()
    di = 0 if corner == "top-left" else packer.nw - mask.shape[1]
    exact = grid.exact(first)
    packer.put(0, mask, 0, di, None if exact is None else exact(r, 0, di))
    got = {first: (r, 0, di)}
    joined, missed = 0.0, 0.0
    for i in partners:
        if total - missed <= beat + 1e-9:
            return None                  # what is left to join cannot beat the best opening
        p = grid.shapes[i]
        spot = packer.place(p.makers, new_sheet_ok=False, bounds=p.bounds, score=TOP_LEFT,
                            cache=p.cache, exact=grid.exact(i))
        if spot is None:
            missed += areas[i]
        else:
            got[i] = spot[1:]
            joined += areas[i]
    return packer, got, joined


def _worth_seeding(grid: Grid, areas, boxes, sheets: int) -> bool:
    """Whether the seeded packings may save a sheet of the `sheets` first fit took: two shapes
    or more sprawl, and one sheet fewer needs a mean fill of at most :data:`SEED_FILL`."""
    cells = grid.width * grid.height
    sprawling = sum(b >= SEED_SHARE * cells for b in boxes)
    return sprawling >= 2 and sheets > 1 and sum(areas) / ((sheets - 1) * cells) <= SEED_FILL + 1e-9


def nest(grid: Grid, fine: Grid, areas, boxes, budget: int = DRAIN_BUDGET, attempts=ATTEMPTS) -> Packing:
    """The packing with the fewest sheets this search finds (see the module's docstring).

    grid : the shapes' rasters the packings use; fine : the same shapes on a finer grid for a
      light last sheet (spots say which of the two, 0 or 1, their sheet was packed on)
    areas : (n,) float64 shape areas; boxes : (n,) float64 areas of their smallest enclosing rectangles
    budget : what the drain may spend (see :data:`DRAIN_BUDGET`)
    attempts : (order, score) pairs (see :data:`ATTEMPTS`)
    """
    n = len(grid.shapes)
    orders = {"area": sorted(range(n), key=lambda i: (-areas[i], i)),
              "box": sorted(range(n), key=lambda i: (-boxes[i], -areas[i], i))}
    floor = max(1, math.ceil(sum(areas) / (grid.width * grid.height) - 1e-9))
    grids = [grid, fine]
    tries = [(grid, order, score, 0) for order, score in attempts]
    best = _attempt(grid, orders[tries[0][1]], tries[0][2], 0)
    best_key = _key(grids, best)
    if best_key[0] > floor and _worth_seeding(grid, areas, boxes, best_key[0]):
        # sheets opened so that sprawling shapes pair up (see :func:`_seeded`); kept only with
        # fewer sheets: a lighter last sheet alone wins no page but costs the finer grid's packing
        # and the drain (~7 s CPU, none won on the bunny's outlines)
        for order in SEED_ORDERS:
            got = _seeded(grid, orders[order], areas, boxes, 0, beat=best_key[0])
            if got is not None and _key(grids, got)[0] < best_key[0]:
                best, best_key = got, _key(grids, got)
    k = 0
    while best_key[0] > floor:          # no packing has fewer sheets than the area needs
        if k == len(attempts) - 1 and fine is not grid and _light(_shares(grids, best)):
            # a light last sheet may go on the finer grid: its rasters waste less room round each shape
            tries.append((fine, "area", TOP_LEFT, 1))
        k += 1
        if k >= len(tries):
            break
        g, order, score, index = tries[k]
        got = _attempt(g, orders[order], score, index)
        key = _key(grids, got)
        if key < best_key:
            best, best_key = got, key
    if best_key[0] <= floor or not _light(_shares(grids, best)):
        return best                     # done, or too much to spread over the earlier sheets' holes
    return _drain(grids, best, areas, boxes, budget)
