"""The one geometry kernel: separating-axis tests, convex hull, spatial hash, and the packer's
exact collision tests, each against an independent reference (shapely, scipy, brute force)."""

import math

import numpy as np
import pytest
import shapely
from scipy import ndimage
from scipy.spatial import ConvexHull

from papertemplates.geometry import (convex_apart, convex_hull, grid_insert, grid_near, grid_remove_last,
                                     polygons_apart, triangles_overlap)
from papertemplates.layout.raster import RasterPacker, _core, _longest_run, _row_runs

EPS = 1e-9


def _random_convex(rng, k_max=7):
    """A random convex polygon (k, 2), counter-clockwise, 3..k_max vertices."""
    while True:
        pts = rng.normal(size=(rng.integers(3, 12), 2)) * rng.uniform(0.2, 2.0) + rng.uniform(-1.5, 1.5, 2)
        hull = ConvexHull(pts)
        if 3 <= len(hull.vertices) <= k_max and hull.volume > 1e-3:
            return pts[hull.vertices]


def _pad(poly, k):
    """Repeat the last vertex up to k vertices (a zero-length side gives no axis)."""
    return np.concatenate([poly, np.repeat(poly[-1:], k - len(poly), axis=0)])


def _pairs(seed=0, n=400):
    """Random convex pairs: general ones, and ones moved to touch or nearly touch along the
    separating direction (distance -1e-6 .. +1e-6 around contact, and exactly touching)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        p, q = _random_convex(rng), _random_convex(rng)
        if i % 2:
            # slide q along a random direction until it just touches p, then nudge
            d = rng.normal(size=2)
            d /= np.hypot(*d)
            gap = (p @ d).max() - (q @ d).min()
            q = q + d * (gap + rng.choice([0.0, 1e-6, -1e-6, 1e-3, -1e-3]))
        out.append((p, q))
    return out


def test_convex_apart_matches_shapely_on_random_pairs():
    pairs = _pairs()
    p = np.array([_pad(a, 7) for a, _ in pairs])
    q = np.array([_pad(b, 7) for _, b in pairs])
    got = convex_apart(p, q, EPS)
    disagree = 0
    for (a, b), apart in zip(pairs, got):
        inter = shapely.Polygon(a).intersection(shapely.Polygon(b)).area
        dist = shapely.Polygon(a).distance(shapely.Polygon(b))
        if dist > 1e-7:
            assert apart, "disjoint polygons reported overlapping"
        elif inter > 1e-6:
            assert not apart, "overlapping polygons reported apart"
        else:
            disagree += 1              # within tolerance of contact: either answer is fine
    assert disagree < len(pairs) // 4
    assert got.any() and not got.all()


def test_touching_within_tolerance_is_apart_and_overlap_beyond_it_is_not():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    for shift, apart in [(1.0, True), (1.0 - 0.5 * 1e-6, True), (1.0 - 2e-6, False), (1.0 + 1e-9, True)]:
        other = sq + [shift, 0.3]
        assert convex_apart(sq[None], other[None], 1e-6)[0] == apart
        assert polygons_apart(sq.tolist(), other.tolist(), 1e-6) == apart
    # shared vertex only, diamond to square
    diamond = np.array([[1, 0.5], [1.5, 0], [2, 0.5], [1.5, 1]], dtype=float) + [0.0, 0.5]
    assert convex_apart(sq[None], diamond[None], EPS)[0]
    # identical and contained polygons overlap
    assert not convex_apart(sq[None], sq[None], EPS)[0]
    assert not convex_apart(sq[None], (sq * 0.2 + 0.3)[None], EPS)[0]


def test_the_scalar_forms_agree_with_the_batch_test():
    pairs = _pairs(seed=1, n=300)
    p = np.array([_pad(a, 7) for a, _ in pairs])
    q = np.array([_pad(b, 7) for _, b in pairs])
    batch = convex_apart(p, q, EPS)
    for (a, b), apart in zip(pairs, batch):
        assert polygons_apart(a.tolist(), b.tolist(), EPS) == apart
    # triangles: the unrolled hot-loop form, and the batch with a 4th vertex repeated (broadcast m=1)
    rng = np.random.default_rng(2)
    tri_a = rng.normal(size=(200, 3, 2))
    tri_b = rng.normal(size=(200, 3, 2)) * 0.5 + 0.8
    batch = convex_apart(tri_a, tri_b, EPS)
    assert batch.any() and not batch.all()
    for a, b, apart in zip(tri_a, tri_b, batch):
        assert triangles_overlap(tuple(a.ravel()), tuple(b.ravel()), EPS) == (not apart)
    one = convex_apart(_pad(tri_a[0], 4)[None], tri_b, EPS)
    assert np.array_equal(one, convex_apart(np.repeat(tri_a[:1], 200, axis=0), tri_b, EPS))


def test_thin_polygons():
    """A sliver thicker than eps overlaps where it crosses; one no thicker than eps (a segment)
    is apart from everything: along its own normal the overlap is at most its width."""
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    sliver = np.array([[-1, 0.5], [2, 0.5], [2, 0.501]])
    assert not convex_apart(sq[None], sliver[None], 1e-6)[0]
    assert convex_apart(sq[None], (sliver + [0, 2])[None], 1e-6)[0]
    segment = np.array([[-1, 0.5], [2, 0.5], [2, 0.5]])
    assert convex_apart(sq[None], segment[None], 1e-6)[0]
    assert not triangles_overlap(tuple(segment.ravel()), (0, 0, 1, 0, 0, 1), 1e-6)


def test_convex_hull_matches_scipy_and_shapely():
    rng = np.random.default_rng(3)
    for _ in range(50):
        pts = rng.normal(size=(rng.integers(3, 200), 2))
        hull = convex_hull(pts)
        ref = pts[ConvexHull(pts).vertices]
        assert {tuple(x) for x in hull} == {tuple(x) for x in ref}
        poly = shapely.Polygon(hull)
        assert poly.is_valid and poly.exterior.is_ccw
        assert math.isclose(poly.area, shapely.MultiPoint(pts).convex_hull.area, rel_tol=1e-12)
    # no area: the points as they are (their extents are the hull's)
    line = np.array([[0, 0], [1, 1], [2, 2], [3, 3.0]])
    assert np.array_equal(convex_hull(line), line)
    assert np.array_equal(convex_hull(line[:2]), line[:2])


def test_grid_query_equals_brute_force_and_undo():
    rng = np.random.default_rng(4)
    lo = rng.uniform(-10, 10, size=(500, 2))
    hi = lo + rng.uniform(0, 3, size=(500, 2)) * (rng.random((500, 1)) < 0.9)   # some zero-size boxes
    boxes = [(*a, *b) for a, b in zip(lo.tolist(), hi.tolist())]
    grid: dict = {}
    inv = 1 / 1.7
    for k, box in enumerate(boxes):
        grid_insert(grid, k, box, inv)
    for _ in range(200):
        x0, y0 = rng.uniform(-12, 12, 2)
        box = (x0, y0, x0 + rng.uniform(0, 4), y0 + rng.uniform(0, 4))
        for eps, since, skip in [(0.0, 0, -1), (1e-3, 100, 7)]:
            got = list(grid_near(grid, box, inv, boxes, eps, since, skip))
            want = [k for k, b in enumerate(boxes) if k >= since and k != skip
                    and b[0] < box[2] - eps and b[2] > box[0] + eps and b[1] < box[3] - eps and b[3] > box[1] + eps]
            assert len(got) == len(set(got))
            assert sorted(got) == want
    # undoing the last insertions leaves the grid as before them
    before = {key: list(cell) for key, cell in grid.items()}
    extra = [(0.0, 0.0, 5.0, 5.0), (-20.0, -20.0, -19.0, -19.0)]
    for k, box in enumerate(extra, len(boxes)):
        grid_insert(grid, k, box, inv)
    for k, box in reversed(list(enumerate(extra, len(boxes)))):
        grid_remove_last(grid, k, box, inv)
    assert grid == before


def _brute_spot(sheet, mask, last_row=None):
    """Top-most, left-most offset where mask lies on free pixels only (brute force)."""
    nh, nw = sheet.shape
    mh, mw = mask.shape
    for dj in range(nh - mh + 1):
        if last_row is not None and dj > last_row:
            break
        for di in range(nw - mw + 1):
            if not (sheet[dj:dj + mh, di:di + mw] & mask).any():
                return dj, di
    return None


@pytest.mark.parametrize("seed", range(3))
def test_packer_collision_tests_equal_brute_force(seed):
    rng = np.random.default_rng(seed)
    packer = RasterPacker(37.0, 23.0, 1.0)
    sheet = rng.random((packer.nh, packer.nw)) < 0.45
    sheet = ndimage.binary_opening(sheet)                    # blobs with holes, like a packed sheet
    packer.sheets.append(sheet)
    for lst in (packer.free, packer._fft, packer._spans, packer._rooms, packer._cores, packer._longest):
        lst.append(None)
    packer.free[0] = int((~sheet).sum())
    for _ in range(40):
        mask = rng.random(tuple(rng.integers(1, 9, 2))) < 0.8
        if not mask.any():
            continue
        runs = _row_runs(mask)
        h = packer.nh - mask.shape[0] + 1
        by_runs = packer._collisions_by_runs(0, runs.tolist(), *mask.shape, h)
        by_fft = packer._collisions_by_fft(0, mask, {}, 0) > 0.5
        assert np.array_equal(by_fft, by_runs)           # an early stop only when every offset collides
        want = _brute_spot(sheet, mask)
        assert packer._spot(0, mask, {}, 0) == want
        if want is not None:
            assert packer._spot(0, mask, {}, 0, last_row=want[0]) == want
            assert packer._spot(0, mask, {}, 0, last_row=max(want[0] - 1, 0)) == (want if want[0] == 0 else None)


def test_raster_helpers():
    m = np.array([[1, 1, 0, 1], [0, 1, 1, 1], [0, 0, 0, 0]], dtype=bool)
    assert _row_runs(m).tolist() == [[0, 0, 2], [0, 3, 1], [1, 1, 3]]
    assert _longest_run(m) == 3 and _longest_run(m.T) == 2
    rng = np.random.default_rng(5)
    for _ in range(100):
        a = rng.random(tuple(rng.integers(1, 20, 2))) < 0.8
        if a.any():
            want = int(ndimage.distance_transform_cdt(np.pad(a, 1), metric="chessboard").max())
            assert _core(a) == want


def test_box_pairs_holds_every_overlapping_pair_of_a_group_once():
    from papertemplates.geometry import box_pairs

    rng = np.random.default_rng(7)
    lo = rng.uniform(0, 100, (300, 2))
    hi = lo + rng.uniform(0.1, 8, (300, 2))
    group = rng.integers(0, 3, 300)
    pairs = box_pairs(lo, hi, group)
    assert (pairs[:, 0] < pairs[:, 1]).all()
    assert len({tuple(p) for p in pairs.tolist()}) == len(pairs)
    got = {tuple(p) for p in pairs.tolist()}
    for i in range(300):
        for j in range(i + 1, 300):
            if group[i] == group[j] and (lo[i] < hi[j]).all() and (lo[j] < hi[i]).all():
                assert (i, j) in got
    assert box_pairs(lo[:1], hi[:1], group[:1]).shape == (0, 2)
