"""The faster forms of fab's own steps give the answers of the plain forms they replace, bit for
bit, on real geometry (the tabs and faces of a fabricated bunny) and on the edge cases (touching,
collinear, degenerate): cached separating axes (geometry.polygon_axes / polygons_meet), tab
trapezoids on floats (fabricate/tabs.py), the triangle raster (render/raster.py), the sliver
normals (slivers.py), the per-sheet occupancy raster (render/frontend.py) and the CLI's GC
setting. No timing here: speed is in benchmarks/RESULTS.md."""

from __future__ import annotations

import gc
import math

import numpy as np
import pytest

from conftest import mesh as shared_mesh
from papertemplates.config import load_profile
from papertemplates.geometry import polygon_axes, polygons_apart, polygons_meet


@pytest.fixture(scope="module")
def bunny_fab():
    from papertemplates.fabricate.build import fabricate

    profile = load_profile("a4-print", ["unfold.strategy=1", "model.height=120mm"])
    return fabricate(shared_mesh("bunny-mc1908"), profile), profile


def _sheet_polygons(sheet) -> list[list]:
    """Every face triangle and tab quad of a sheet, as lists of (x, y)."""
    polys = [tri.tolist() for t in sheet.templates for tri in np.asarray(t.points)]
    polys += [np.asarray(t.polygon).tolist() for t in sheet.tabs]
    return polys


def _meet_agrees(p: list, q: list, eps: float) -> bool:
    """polygons_meet on cached axes, both ways round, against polygons_apart."""
    want = not polygons_apart(p, q, eps)
    pa, qa = polygon_axes(p), polygon_axes(q)
    return polygons_meet(p, pa, q, qa, eps) == want and polygons_meet(q, qa, p, pa, eps) == want


def test_cached_axes_agree_with_polygons_apart_on_a_fabricated_sheet(bunny_fab):
    fab = bunny_fab[0].fabrication
    eps = 1e-3
    n_pairs = n_meet = 0
    for sheet in fab.sheets:
        polys = _sheet_polygons(sheet)
        arr = [np.asarray(p) for p in polys]
        lo = np.array([a.min(0) for a in arr])
        hi = np.array([a.max(0) for a in arr])
        # the pairs whose boxes come within 0.5 mm: neighbours, touching faces, tabs on their seams
        near = ((lo[:, None] < hi[None] + 0.5) & (hi[:, None] > lo[None] - 0.5)).all(-1)
        i, j = np.nonzero(np.triu(near, 1))
        shifts = np.random.default_rng(sheet.index).normal(scale=0.4, size=(len(i), 2)).tolist()
        for a, b, (dx, dy) in zip(i.tolist(), j.tolist(), shifts):
            # as laid out (apart or touching along a shared side), and nudged into each other
            moved = [[x + dx, y + dy] for x, y in polys[b]]
            for q in (polys[b], moved):
                assert _meet_agrees(polys[a], q, eps), (sheet.index, a, b)
                n_pairs += 1
                n_meet += not polygons_apart(polys[a], q, eps)
    assert n_pairs > 1000
    assert 100 < n_meet < n_pairs - 100          # both answers, many times


def test_cached_axes_edge_cases_touching_collinear_degenerate():
    eps = 1e-6
    sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    cases = [
        (sq, [[1.0, 0.2], [2.0, 0.2], [2.0, 0.8], [1.0, 0.8]]),            # touching along a side
        (sq, [[1.0 - 0.5e-6, 0.2], [2.0, 0.2], [2.0, 0.8]]),               # within eps of touching
        (sq, [[1.0 - 2e-6, 0.2], [2.0, 0.2], [2.0, 0.8]]),                 # just beyond eps: overlap
        (sq, [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]),                        # corner to corner
        (sq, [[0.2, 0.5], [0.8, 0.5], [0.5, 0.5]]),                        # collinear (zero-area) inside
        (sq, [[0.5, 0.5], [0.5, 0.5], [0.5, 0.5]]),                        # a point inside
        (sq, [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 0.0]]),            # a doubled side on the edge
        (sq, [[-1.0, 0.5], [2.0, 0.5], [2.0, 0.5 + 1e-9], [-1.0, 0.5 + 1e-9]]),   # thinner than eps, across
        (sq, sq),                                                          # identical
        ([[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]], [[0.25, -1.0], [0.25, 1.0], [0.3, 1.0]]),  # both degenerate-ish
    ]
    answers = []
    for p, q in cases:
        assert _meet_agrees(p, q, eps), (p, q)
        answers.append(polygons_apart(p, q, eps))
    assert answers[0] and answers[1] and not answers[2] and answers[3] and not answers[8]
    # a zero-length side gives no axis, as in polygons_apart; a polygon of one point has none
    assert len(polygon_axes([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])) == 3
    assert polygon_axes([[0.5, 0.5]] * 3) == ()


def test_float_trapezoids_are_the_numpy_ones_bit_for_bit(bunny_fab):
    from papertemplates.fabricate.tabs import _side_dirs, _trapezoid, _trapezoid_list, candidate_shapes

    result, profile = bunny_fab
    fab = result.fabrication
    pts = np.concatenate([np.asarray(t.points) for s in fab.sheets for t in s.templates])[:400]
    a = pts.reshape(-1, 2)
    b = pts[:, [1, 2, 0]].reshape(-1, 2)
    d = b - a
    ln = np.hypot(d[:, 0], d[:, 1])
    n = np.stack([d[:, 1], -d[:, 0]], axis=1) / ln[:, None]
    dirs = _side_dirs(a, b)
    n_shapes = 0
    for q in range(len(a)):
        one = b[q] - a[q]
        assert np.array_equal(dirs[q], one / float(np.hypot(*one)))
        for _, shape in candidate_shapes(float(ln[q]), profile.tabs):
            want = _trapezoid(a[q], b[q], n[q], shape)
            got = np.array(_trapezoid_list(a[q].tolist(), b[q].tolist(), dirs[q].tolist(), n[q].tolist(), shape))
            assert got.dtype == want.dtype and np.array_equal(got, want), (q, shape)
            n_shapes += 1
    assert n_shapes > 1000
    # a zero-length side: nan directions, never used (no tab is tried on it)
    assert np.isnan(_side_dirs(np.zeros((1, 2)), np.zeros((1, 2)))).all()


def _cells_reference(tri: np.ndarray, shape, centres_only: bool):
    """triangle_cells' (triangle, cell) pairs as a plain loop, per pair, with its formulas."""
    ny, nx = shape
    out = []
    for t, (a, b, c) in enumerate(tri.tolist()):
        xs, ys = (a[0], b[0], c[0]), (a[1], b[1], c[1])
        if max(xs) < 0 or max(ys) < 0 or min(xs) >= nx or min(ys) >= ny:
            continue
        x0, x1 = min(max(math.floor(min(xs)), 0), nx - 1), min(max(math.floor(max(xs)), 0), nx - 1)
        y0, y1 = min(max(math.floor(min(ys)), 0), ny - 1), min(max(math.floor(max(ys)), 0), ny - 1)
        det = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        if det == 0:
            continue
        for iy in range(y0, y1 + 1):
            for ix in range(x0, x1 + 1):
                px, py = ix + 0.5, iy + 0.5
                w1 = ((px - a[0]) * (c[1] - a[1]) - (py - a[1]) * (c[0] - a[0])) / det
                w2 = ((b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])) / det
                w0 = 1.0 - w1 - w2
                if w0 >= -1e-9 and w1 >= -1e-9 and w2 >= -1e-9:
                    out.append((t, iy, ix, w0, w1, w2))
    return out


def test_triangle_cells_match_the_per_pair_loop():
    from papertemplates.render.raster import triangle_cells

    rng = np.random.default_rng(3)
    tri = rng.uniform(-3, 23, size=(300, 1, 2)) + rng.normal(scale=2.5, size=(300, 3, 2))
    tri[::9, 2] = tri[::9, 1]                                   # degenerate: two corners equal
    tri[1::9, 2] = 0.5 * (tri[1::9, 0] + tri[1::9, 1])          # collinear
    tri[2::9] = np.floor(tri[2::9]) + 0.5                        # corners on cell centres: touching
    for centres_only in (True, False):
        got = triangle_cells(tri, (20, 20), centres_only)
        ref = _cells_reference(tri, (20, 20), centres_only)
        n = len(ref)
        assert n > 500
        pairs = list(zip(*(g[:n].tolist() for g in got)))
        assert pairs == ref                                     # the same pairs, order and weights
        if not centres_only:
            assert len(got[0]) > n                              # then the vertex cells
    empty = triangle_cells(np.zeros((0, 3, 2)), (5, 5), True)
    assert all(len(e) == 0 for e in empty)


def test_sliver_normals_are_np_cross_ones():
    from papertemplates.slivers import _unit_normal

    rng = np.random.default_rng(4)
    for p in rng.normal(size=(500, 3, 3)) * rng.uniform(1e-6, 1e3, size=(500, 1, 1)):
        n = np.cross(p[1] - p[0], p[2] - p[0])
        ln = float(np.linalg.norm(n))
        assert np.array_equal(_unit_normal(*p), n / ln)
    flat = np.array([[0.0, 0, 0], [1, 1, 1], [2, 2, 2]])
    assert np.array_equal(_unit_normal(*flat), np.zeros(3))


def test_occupancy_is_made_once_per_sheet_and_handed_out_as_a_copy(bunny_fab):
    from papertemplates.render import frontend
    from papertemplates.render.style import style_from_profile

    result, profile = bunny_fab
    sheet = result.fabrication.sheets[0]
    style = style_from_profile(profile)
    first = frontend._occupancy_once(sheet, style)
    assert np.array_equal(first, frontend.occupancy(sheet, style)) and first.any()
    first[:] = False                                            # a caller's change stays its own
    again = frontend._occupancy_once(sheet, style)
    assert np.array_equal(again, frontend.occupancy(sheet, style))
    assert len(frontend._OCCUPANCY[sheet]) == 1


def test_the_cli_sets_the_gc_threshold_for_a_command_and_restores_it():
    from papertemplates import cli

    before = gc.get_threshold()
    with cli._fewer_collections():
        assert gc.get_threshold() == (cli.GC_YOUNG, *before[1:])
    assert gc.get_threshold() == before
    with pytest.raises(RuntimeError), cli._fewer_collections():
        raise RuntimeError("a failing command")
    assert gc.get_threshold() == before


def test_z_buffer_winners_are_the_sorted_ones_ties_included():
    from papertemplates.render.assembly import _front_most

    rng = np.random.default_rng(5)
    n_cells = 400
    cell = rng.integers(0, n_cells - 50, 5000)                 # the last 50 cells stay empty
    z = np.round(rng.normal(size=5000), 1)                     # many equal depths in a cell: ties
    z[::97] = -0.0
    z[1::97] = 0.0                                              # signed zeros compare equal
    order = np.lexsort((z, cell))                               # the sort it replaces
    last = np.r_[cell[order][1:] != cell[order][:-1], True]
    want_cell, want_pair = cell[order][last], order[last]
    got_cell, got_pair = _front_most(cell, z, n_cells)
    assert np.array_equal(got_cell, want_cell) and np.array_equal(got_pair, want_pair)
    assert len(got_cell) == len(np.unique(cell)) < n_cells
    empty = _front_most(np.zeros(0, np.int64), np.zeros(0), 10)
    assert len(empty[0]) == len(empty[1]) == 0


def _cuts_by_max(paths, users, size):
    """The split's greedy multicut as it was written before the heap: max over the links each time."""
    count = {c: len(u) for c, u in users.items()}
    together = [True] * len(paths)
    cuts = []
    while count:
        best = max(count, key=lambda c: (count[c], -size[c]))
        cuts.append(best)
        for n in users[best]:
            if together[n]:
                together[n] = False
                for c in paths[n]:
                    count[c] -= 1
        count = {c: v for c, v in count.items() if v > 0}
    return cuts


def test_split_cuts_are_those_of_the_max_loop_on_random_trees():
    from papertemplates.fabricate.refine import _greedy_cuts, _path_links, _subtree_sizes

    rng = np.random.default_rng(6)
    n_cuts = 0
    for trial in range(60):
        k = int(rng.integers(2, 400))
        # trees from bushy to a long chain (a big mesh's templates grow long paths)
        reach = 1 + int(rng.integers(0, 3) * k // 2)
        parent = [-1] + [int(rng.integers(max(0, i - reach), i)) for i in range(1, k)]
        alive = [p >= 0 for p in parent]
        pairs = rng.integers(0, k, size=(int(rng.integers(1, 3 * k)), 2)).tolist()
        paths = [p for p in (_path_links(parent, alive, a, b) for a, b in pairs) if p]
        users: dict[int, list[int]] = {}
        for n, path in enumerate(paths):
            for c in path:
                users.setdefault(c, []).append(n)
        size = _subtree_sizes(parent, alive)
        want = _cuts_by_max(paths, users, size)
        assert _greedy_cuts(paths, users, size) == want, trial
        n_cuts += len(want)
    assert n_cuts > 500
    assert _greedy_cuts([], {}, []) == []
