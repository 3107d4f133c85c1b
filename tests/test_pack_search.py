"""The packing search on real template outlines: the guarantee (checked on the true geometry),
the pages it reaches, determinism, and what the spot scores and the drain do."""

import math
import os

import numpy as np
import pytest
import shapely

from papertemplates.layout import pack, search
from papertemplates.layout.raster import RasterPacker

OUTLINES = os.path.join(os.path.dirname(__file__), "data", "outlines")


def _load(name):
    with np.load(os.path.join(OUTLINES, name)) as d:
        shapes = [np.asarray(d[f"s{i}"], dtype=np.float64) for i in range(int(d["n"]))]
        return shapes, float(d["width"]), float(d["height"]), float(d["gap"]), tuple(map(float, d["origin"]))


@pytest.fixture(scope="module")
def bunny():
    shapes, w, h, gap, origin = _load("bunny-200mm-steps2000.npz")
    return shapes, w, h, gap, origin, pack(shapes, w, h, gap=gap, origin=origin)


@pytest.fixture(scope="module")
def dino():
    shapes, w, h, gap, origin = _load("dino-200mm.npz")
    return shapes, w, h, gap, origin, pack(shapes, w, h, gap=gap, origin=origin)


@pytest.fixture(scope="module")
def cutter():
    shapes, w, h, gap, origin = _load("bunny-150mm-cutter-steps10.npz")
    return shapes, w, h, gap, origin, pack(shapes, w, h, gap=gap, origin=origin)


def _problems(shapes, placed, w, h, gap, origin):
    """Shapes outside the area, and pairs on one sheet closer than the gap, on the true outlines."""
    bad = []
    by_sheet = {}
    for i, (p, s) in enumerate(zip(placed, shapes)):
        q = p.apply(s)
        if (q[:, 0].min() < origin[0] - 1e-9 or q[:, 0].max() > origin[0] + w + 1e-9
                or q[:, 1].min() < origin[1] - 1e-9 or q[:, 1].max() > origin[1] + h + 1e-9):
            bad.append(("outside", i))
        by_sheet.setdefault(p.sheet, []).append((i, shapely.make_valid(shapely.Polygon(q))))
    for group in by_sheet.values():
        geoms = [g for _, g in group]
        tree = shapely.STRtree(geoms)
        # every pair nearer than the gap (a hair less: float noise on touching rasters' shapes)
        a, b = tree.query(geoms, predicate="dwithin", distance=gap * (1 - 1e-6))
        bad.extend(("near", group[x][0], group[y][0]) for x, y in zip(a, b) if x < y)
    return bad, by_sheet


def test_bunny_for_the_cutter_keeps_the_gap_inside_the_area_on_four_pages(cutter):
    shapes, w, h, gap, origin, placed = cutter
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == []
    # the packer of commit a4c11b7 needed 5 pages for these 75 outlines (the 5th 5 % full)
    assert sorted(by_sheet) == [0, 1, 2, 3]
    assert sum(len(g) for g in by_sheet.values()) == len(shapes)


def test_dino_outlines_keep_the_gap_inside_the_area(dino):
    shapes, w, h, gap, origin, placed = dino
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == []
    # 193 small templates: 3 pages with the packer of a4c11b7 (the third held one small piece) and
    # with conservative rasters alone; 2 with the spots checked on the true outlines
    assert len(by_sheet) == 2


def test_bunny_big_templates_keep_the_gap_and_no_more_pages_than_before(bunny):
    shapes, w, h, gap, origin, placed = bunny
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == []
    # 34 templates of up to 20 % of a sheet: 6 pages, as the packer of a4c11b7 (issue 9 asks 5)
    assert len(by_sheet) == 6


def test_rotations_stay_proper_turns(bunny):
    shapes, *_, placed = bunny
    for p, s in zip(placed, shapes):
        q = p.apply(s)
        assert shapely.Polygon(q).area == pytest.approx(shapely.Polygon(s).area, rel=1e-9)
        assert 0.0 <= p.rotation < 2 * math.pi


def test_same_outlines_same_packing(bunny):
    shapes, w, h, gap, origin, placed = bunny
    again = pack(shapes, w, h, gap=gap, origin=origin)
    assert again == placed


def test_the_fifth_page_goes_by_the_finer_grid_or_by_checking_spots_on_the_true_outlines(monkeypatch):
    import papertemplates.layout as layout

    shapes, w, h, gap, origin = _load("bunny-150mm-cutter-steps10.npz")
    monkeypatch.setattr(search, "LIGHT", -1.0)      # no last sheet is light: one packing, no drain
    placed = pack(shapes, w, h, gap=gap, origin=origin)
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == [] and len(by_sheet) == 4          # spots checked on the true outlines
    monkeypatch.setattr(layout, "EXACT_REACH", None)  # conservative rasters alone
    placed = pack(shapes, w, h, gap=gap, origin=origin)
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == [] and len(by_sheet) == 5
    monkeypatch.setattr(search, "LIGHT", 0.06)       # ... need the finer grid for the light fifth sheet
    placed = pack(shapes, w, h, gap=gap, origin=origin)
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == [] and len(by_sheet) == 4


def test_the_drain_empties_last_sheets_into_earlier_ones(monkeypatch):
    # six 3 x 3 pixel squares, one per sheet of 10 x 10 pixels: the drain repacks them onto one
    square = np.ones((3, 3), dtype=bool)
    shapes = [search.ShapeRasters(lambda r: (square, 0.0, 0.0), [(9, 3, 3)], large=False) for _ in range(6)]
    grid = search.Grid(shapes, 10.0, 10.0, 1.0)
    alone = search.Packing(tuple((k, 0, 0, 0, 0) for k in range(6)), 6)
    monkeypatch.setattr(search, "LIGHT", 1.0)      # every last sheet is light
    got = search._drain([grid, grid], alone, [9.0] * 6, [9.0] * 6, budget=10 ** 6)
    assert got.sheets == 1 and got.on(0) == list(range(6))
    cover = np.zeros((10, 10), dtype=int)
    for _sheet, _r, dj, di, _grid in got.spots:
        cover[dj:dj + 3, di:di + 3] += 1
    assert cover.max() == 1 and cover.sum() == 54


def _packer_with_notch():
    """A 10 x 10 pixel sheet whose lower half is occupied but for a 2 x 2 notch at columns 6-7."""
    packer = RasterPacker(10.0, 10.0, 1.0)
    s = packer.add_sheet()
    block = np.ones((5, 10), dtype=bool)
    block[0:2, 6:8] = False
    packer._fill(s, block, 5, 0)
    return packer


def test_contact_score_puts_a_square_into_the_notch():
    square = np.ones((2, 2), dtype=bool)
    # top-left: the sheet's corner; contact: the notch, touching three sides (6 ring pixels, not 4)
    assert _packer_with_notch().place([square], new_sheet_ok=False) == (0, 0, 0, 0)
    assert _packer_with_notch().place([square], new_sheet_ok=False, score="contact") == (0, 0, 5, 6)


def test_box_score_keeps_the_occupied_box():
    square = np.ones((2, 2), dtype=bool)
    # the occupied box is the lower half: the notch adds nothing to it, the corner doubles it
    assert _packer_with_notch().place([square], new_sheet_ok=False, score="box") == (0, 0, 5, 6)


def test_unknown_score_is_refused():
    with pytest.raises(ValueError, match="score"):
        _packer_with_notch().place([np.ones((1, 1), dtype=bool)], score="nearest")


def _exact_square(x, y, size):
    return shapely.box(x, y, x + size, y + size)


def test_a_spot_the_raster_allows_is_refused_when_the_true_shapes_are_nearer_than_the_gap():
    # a 1 x 1 sheet pixel grid of 10 x 10; a 2 x 2 square placed at the corner; the next square's
    # raster (no growth: not conservative) is free right beside it, at pixel column 2, but the true
    # squares would then be 0 apart, less than the gap of 1.5: the check moves it to column 4
    packer = RasterPacker(10.0, 10.0, 1.0, gap=1.5)
    square = np.ones((2, 2), dtype=bool)

    def at(r, dj, di):
        return _exact_square(di * 1.0, dj * 1.0, 2.0)

    assert packer.place([square], exact=at) == (0, 0, 0, 0)
    assert packer.place([square], exact=at) == (0, 0, 0, 4)
    assert packer.place([square], exact=at) == (0, 0, 0, 8)
    # the row is full for the gap: the next goes below, two rows down (1.5 apart needs 2 pixels)
    assert packer.place([square], exact=at) == (0, 0, 4, 0)
    geoms = packer.placed[0]
    assert min(a.distance(b) for k, a in enumerate(geoms) for b in geoms[k + 1:]) >= 1.5
    # without the exact shape the raster alone decides: right beside the first
    plain = RasterPacker(10.0, 10.0, 1.0, gap=1.5)
    plain.place([square])
    assert plain.place([square]) == (0, 0, 0, 2)


def test_the_check_tries_other_rotations_and_spots_in_the_scores_order():
    # an L-shaped occupied area: a 1 x 6 bar fits upright in the notch only; the exact check
    # refuses every spot nearer than the gap to the placed block, and the other rotation is taken
    packer = RasterPacker(10.0, 10.0, 1.0, gap=0.5)
    block = np.ones((10, 6), dtype=bool)
    packer.place([block], exact=lambda r, dj, di: shapely.box(di, dj, di + 6, dj + 10))
    flat, upright = np.ones((1, 6), dtype=bool), np.ones((6, 1), dtype=bool)
    shapes = {0: (6, 1), 1: (1, 6)}          # (width, height) of rotation r

    def at(r, dj, di):
        w, h = shapes[r]
        return shapely.box(di, dj, di + w, dj + h)

    got = packer.place([flat, upright], new_sheet_ok=False, exact=at)
    # columns 6..9 are free; the upright bar at column 6 would touch the block (0 < 0.5): column 7
    assert got == (0, 1, 0, 7)
    assert packer.placed[0][1].distance(packer.placed[0][0]) >= 0.5


def test_forty_compacter_bunny_templates_go_on_five_pages():
    # 40 outlines of a net grown with a compactness weight of 300 (no free hull, seed 2): the
    # packer of session 9 (conservative rasters alone) needed a sixth page for 5 % of a sheet
    shapes, w, h, gap, origin = _load("bunny-200mm-steps2000-w300-seed2.npz")
    placed = pack(shapes, w, h, gap=gap, origin=origin)
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == [] and sorted(by_sheet) == [0, 1, 2, 3, 4]
    assert sum(len(g) for g in by_sheet.values()) == len(shapes) == 40


def test_the_compacter_bunny_net_on_six_pages():
    # fab's net at 2000 steps with the compactness term at 1000 (32 pieces): 6 pages, as the
    # session 9 packer; issue 9 asks 5 (not reached on this net)
    shapes, w, h, gap, origin = _load("bunny-200mm-steps2000-compact.npz")
    placed = pack(shapes, w, h, gap=gap, origin=origin)
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == [] and len(by_sheet) == 6 and len(shapes) == 32


def test_many_shapes_are_packed_on_the_conservative_rasters_alone(monkeypatch):
    """Above EXACT_MAX_SHAPES shapes the spots are not checked on the true outlines: the packing
    is the conservative rasters' one, and it keeps the gap by itself."""
    import papertemplates.layout as layout

    shapes, w, h, gap, origin = _load("dino-200mm.npz")
    monkeypatch.setattr(layout, "EXACT_MAX_SHAPES", len(shapes) - 1)
    capped = pack(shapes, w, h, gap=gap, origin=origin)
    bad, by_sheet = _problems(shapes, capped, w, h, gap, origin)
    assert bad == [] and sum(len(g) for g in by_sheet.values()) == len(shapes)
    # the 3 pages the conservative rasters give these 193 templates (2 when checked exactly)
    assert len(by_sheet) == 3
    monkeypatch.setattr(layout, "EXACT_MAX_SHAPES", len(shapes))
    monkeypatch.setattr(layout, "EXACT_REACH", None)
    assert pack(shapes, w, h, gap=gap, origin=origin) == capped


def _cross_or_corner():
    """Shape A on a 10 x 10 pixel sheet: at rotation 0 a cross of bars 2 pixels wide through the
    middle (the four 4 x 4 quarters it leaves hold no 5 x 5 square), at rotation 1 the same 36
    pixels as bars along the top and left edges (a 8 x 8 corner free)."""
    cross = np.zeros((10, 10), dtype=bool)
    cross[4:6, :] = cross[:, 4:6] = True
    corner = np.zeros((10, 10), dtype=bool)
    corner[0:2, :] = corner[:, 0:2] = True
    square = np.ones((5, 5), dtype=bool)
    a = search.ShapeRasters(lambda r: ((cross, corner)[r], 0.0, 0.0), [(36, 10, 10), (36, 10, 10)])
    b = search.ShapeRasters(lambda r: (square, 0.0, 0.0), [(25, 5, 5)])
    return search.Grid([a, b], 10.0, 10.0, 1.0), [36.0, 25.0], [100.0, 25.0]


def test_a_seeded_sheet_opens_with_the_rotation_that_lets_the_next_sprawling_shape_in(monkeypatch):
    grid, areas, boxes = _cross_or_corner()
    # first fit: the cross (the first rotation that fits) in the corner, the square on a sheet of its own
    first_fit = search._attempt(grid, [0, 1], search.TOP_LEFT)
    assert first_fit.sheets == 2 and first_fit.spots[0][:2] == (0, 0)
    seeded = search._seeded(grid, [0, 1], areas, boxes)
    assert seeded.sheets == 1
    assert seeded.spots[0] == (0, 1, 0, 0, 0)           # the corner bars, at the sheet's corner
    _, r, dj, di, _ = seeded.spots[1]
    cover = np.zeros((10, 10), dtype=int)
    cover[0:2, :] += 1
    cover[2:, 0:2] += 1
    cover[dj:dj + 5, di:di + 5] += 1
    assert cover.max() == 1 and cover.sum() == 36 + 25
    # the search runs it only where one sheet fewer needs a mean fill of at most SEED_FILL: these
    # two shapes on one sheet fill 61 % of it, more than the 42 % the bunny's wins needed
    assert search.nest(grid, grid, areas, boxes).sheets == 2
    monkeypatch.setattr(search, "SEED_FILL", 0.61)
    assert search.nest(grid, grid, areas, boxes).sheets == 1      # kept: fewer sheets than first fit


def test_shapes_that_do_not_sprawl_are_not_seeded(monkeypatch):
    grid, areas, _ = _cross_or_corner()
    monkeypatch.setattr(search, "SEED_FILL", 1.0)
    # enclosing rectangles under SEED_SHARE of the sheet: first fit alone, the two sheets it gives
    assert search.nest(grid, grid, areas, [5.0, 5.0]).sheets == 2


def test_the_default_run_bunny_net_on_six_pages_not_seven(monkeypatch):
    # fab's default run (30 s optimizer, quiet machine, 37 pieces; session 11): first fit and the
    # drain gave 7 pages, the seeded packing 6; issue 9 asks 5 (not reached on this net)
    shapes, w, h, gap, origin = _load("bunny-200mm-default.npz")
    placed = pack(shapes, w, h, gap=gap, origin=origin)
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == [] and len(by_sheet) == 6 and sum(len(g) for g in by_sheet.values()) == len(shapes) == 37
    assert pack(shapes, w, h, gap=gap, origin=origin) == placed          # deterministic
    monkeypatch.setattr(search, "SEED_SHARE", 2.0)                       # no shape sprawls: no seeding
    unseeded = pack(shapes, w, h, gap=gap, origin=origin)
    bad, by_sheet = _problems(shapes, unseeded, w, h, gap, origin)
    assert bad == [] and len(by_sheet) == 7


def test_a_28_piece_bunny_net_on_six_pages_by_the_seeded_packing_in_box_order(monkeypatch):
    # fab's net at 2000 steps, seed 1 (28 pieces, session 11): first fit, the drain and the seeded
    # packing by decreasing area give 7 pages; by decreasing enclosing rectangle 6
    shapes, w, h, gap, origin = _load("bunny-200mm-steps2000-seed1.npz")
    placed = pack(shapes, w, h, gap=gap, origin=origin)
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == [] and sorted(by_sheet) == [0, 1, 2, 3, 4, 5] and len(shapes) == 28
    monkeypatch.setattr(search, "SEED_ORDERS", ("area",))
    bad, by_sheet = _problems(shapes, pack(shapes, w, h, gap=gap, origin=origin), w, h, gap, origin)
    assert bad == [] and len(by_sheet) == 7


def test_a_207_piece_dinosaur_net_goes_on_two_pages_when_checked_on_the_true_outlines(monkeypatch):
    # fab's net at 300 steps (207 pieces, session 11): above the cap of 200 outlines the
    # conservative rasters alone give 3 pages (the third 6 % full); checked on the true outlines, 2
    import papertemplates.layout as layout

    shapes, w, h, gap, origin = _load("dino-200mm-steps300.npz")
    assert len(shapes) == 207 > layout.EXACT_MAX_SHAPES
    bad, by_sheet = _problems(shapes, pack(shapes, w, h, gap=gap, origin=origin), w, h, gap, origin)
    assert bad == [] and len(by_sheet) == 3
    monkeypatch.setattr(layout, "EXACT_MAX_SHAPES", 250)
    placed = pack(shapes, w, h, gap=gap, origin=origin)
    bad, by_sheet = _problems(shapes, placed, w, h, gap, origin)
    assert bad == [] and sorted(by_sheet) == [0, 1]
