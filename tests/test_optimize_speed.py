"""Issue 9: the optimizer's faster search step gives the same geometry, and its budget goes where
improvements come from (cheap moves, no hopeless dissolving)."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest

from papertemplates.config import load_profile
from papertemplates.fabricate.build import unfolding_sheet
from papertemplates.fabricate.scale import model_scale, scaled_mesh
from papertemplates.fabricate.tabs import PULL_BACK, STEEP_SIDES
from papertemplates.geometry import convex_hull_small, grid_insert, triangles_overlap
from papertemplates.mesh import load_mesh
from papertemplates.optimize import TabRoom
from papertemplates.optimize import merge as merge_mod
from papertemplates.optimize.merge import kruskal
from papertemplates.optimize.pieces import Context
from papertemplates.optimize.search import LNS_ABSORB_LIMIT, MOVE_COST, Search, run_search
from papertemplates.optimize.solution import Solution
from papertemplates.slivers import remove_slivers
from papertemplates.unfold.embedding import bbox_of, grid_overlaps, tri_axes

DATA = Path(__file__).parent / "data"
_ctx: dict[str, Context] = {}


def fab_context(name: str) -> Context:
    """The optimizer's context as ``fab --profile a4-print --set model.height=200mm`` builds it."""
    if name not in _ctx:
        profile = load_profile("a4-print", ["model.height=200mm"])
        mesh = load_mesh(DATA / name)
        mm, _ = remove_slivers(scaled_mesh(mesh, model_scale(mesh, profile.model, profile.source)),
                               profile.model.sliver_width)
        t = profile.tabs
        room = TabRoom.of(t.min_length, t.min_width, max(t.angle, STEEP_SIDES[-1]), PULL_BACK)
        _ctx[name] = Context(mm, unfolding_sheet(profile), tabs=room)
    return _ctx[name]


def _random_triangles(rng: random.Random, n: int) -> list[tuple]:
    """Triangles of every kind the growth meets: random, sharing an edge or a vertex with an
    earlier one (touching, not overlapping), and degenerate (two points equal, collinear)."""
    out: list[tuple] = []
    for i in range(n):
        kind = i % 5
        if kind == 0 or not out:
            t = tuple(rng.uniform(0.0, 10.0) for _ in range(6))
        elif kind == 1:                                   # across an edge of an earlier one
            a = out[rng.randrange(len(out))]
            mx, my = (a[0] + a[2]) / 2, (a[1] + a[3]) / 2
            t = (a[2], a[3], a[0], a[1], 2 * mx - a[4], 2 * my - a[5])
        elif kind == 2:                                   # sharing a vertex
            a = out[rng.randrange(len(out))]
            t = (a[0], a[1], a[0] + rng.uniform(-3, 3), a[1] + rng.uniform(-3, 3),
                 a[0] + rng.uniform(-3, 3), a[1] + rng.uniform(-3, 3))
        elif kind == 3:                                   # two corners in one point
            x, y = rng.uniform(0, 10), rng.uniform(0, 10)
            t = (x, y, x, y, rng.uniform(0, 10), rng.uniform(0, 10))
        else:                                             # collinear
            x, y, dx, dy = rng.uniform(0, 10), rng.uniform(0, 10), rng.uniform(-2, 2), rng.uniform(-2, 2)
            t = (x, y, x + dx, y + dy, x + 2 * dx, y + 2 * dy)
        out.append(t)
    return out


def test_cached_axes_give_the_same_answer_as_the_plain_separating_axis_test():
    rng = random.Random(7)
    tris = _random_triangles(rng, 400)
    inv, eps = 1.0 / 1.5, 1e-9
    grid: dict = {}
    boxes = [bbox_of(t) for t in tris]
    for slot, box in enumerate(boxes):
        grid_insert(grid, slot, box, inv)
    cache: list = [None] * len(tris)
    hits = 0
    for q in _random_triangles(random.Random(8), 300) + tris[:50]:
        skip = tris.index(q) if q in tris else -1
        expected = any(triangles_overlap(q, t, eps) for s, t in enumerate(tris)
                       if s != skip and not (boxes[s][0] >= bbox_of(q)[2] - eps or boxes[s][2] <= bbox_of(q)[0] + eps
                                             or boxes[s][1] >= bbox_of(q)[3] - eps
                                             or boxes[s][3] <= bbox_of(q)[1] + eps))
        assert grid_overlaps(q, grid, boxes, tris, inv, eps, skip) is expected
        assert grid_overlaps(q, grid, boxes, tris, inv, eps, skip, axes=cache) is expected
        hits += expected
    assert 50 < hits < 350                            # both answers were exercised
    filled = [s for s, a in enumerate(cache) if a is not None]
    assert filled and all(cache[s] == tri_axes(tris[s]) for s in filled)
    # a degenerate triangle (a point) has no axis; an edge-neighbour only touches
    assert tri_axes((1.0, 1.0, 1.0, 1.0, 1.0, 1.0)) == ()
    a = (0.0, 0.0, 4.0, 0.0, 0.0, 3.0)
    assert not triangles_overlap(a, (4.0, 0.0, 0.0, 0.0, 2.0, -3.0), eps)


def test_box_fit_shortcut_merges_exactly_the_same_islands(monkeypatch):
    """The quick box test in island merging only skips the sampled-orientation test where that
    test would pass: forcing the full test on every edge gives the same islands, bit for bit."""
    ctx = fab_context("bunny-mc1908.obj")
    region = sorted(random.Random(3).sample(range(ctx.n), ctx.n // 2))

    def islands():
        out = []
        for weights, reg in (((0.5, 1.0, 0.05, 0.0), None), ((1.0, 0.7, 0.2, 0.05), region)):
            for p in kruskal(ctx, *weights, rng=random.Random(1), region=reg):
                faces, pts, parent, rot = p.arrays()
                out.append((faces.tobytes(), pts.tobytes(), parent.tobytes(), rot))
        return out

    fast = islands()
    monkeypatch.setattr(merge_mod, "_moved_box", lambda box, bp, c, s, tx, ty: (-np.inf, -np.inf, np.inf, np.inf))
    assert islands() == fast
    assert len(fast) > 50


def test_moved_box_holds_every_moved_point():
    rng = np.random.default_rng(4)
    pts = rng.uniform(-5, 5, size=(7, 2))
    c, s = np.cos(0.7), np.sin(0.7)
    joined = merge_mod._joined_points(np.zeros((0, 2)), pts, c, s, 1.5, -2.0)
    box = merge_mod._moved_box((np.inf, np.inf, -np.inf, -np.inf), pts, c, s, 1.5, -2.0)
    assert box == (joined[:, 0].min(), joined[:, 1].min(), joined[:, 0].max(), joined[:, 1].max())


def test_neighbourhood_search_dissolves_only_templates_up_to_the_limit(monkeypatch):
    ctx = fab_context("bunny-mc1908.obj")
    sizes: list[tuple[str, int]] = []
    absorb = Solution.absorb

    def recording(self, pid):
        sizes.append((search.phase, len(self.pieces[pid])))
        return absorb(self, pid)

    monkeypatch.setattr(Solution, "absorb", recording)
    search = Search(ctx, seed=2)
    for _ in range(60):
        search.step()
    in_search = [n for phase, n in sizes if phase == "search"]
    assert in_search and max(in_search) <= LNS_ABSORB_LIMIT
    # the starts still try the small ones of a whole net (ABSORB_LIMIT), and some do dissolve
    assert any(phase == "starts" for phase, _ in sizes)


def test_moves_are_chosen_by_improvements_per_unit_of_work():
    ctx = fab_context("sphere56.obj")
    search = Search(ctx, seed=0)
    search.moves = {"merge": [100, 10], "grow": [100, 10]}     # the same rate per try
    picks = [search._pick_move() for _ in range(4000)]
    share = picks.count("grow") / len(picks)
    expected = MOVE_COST["merge"] / (MOVE_COST["merge"] + MOVE_COST["grow"])
    assert abs(share - expected) < 0.03
    search.moves = {"merge": [100, 40], "grow": [100, 1]}      # merging wins 20 times as often
    picks = [search._pick_move() for _ in range(4000)]
    assert picks.count("merge") > picks.count("grow")


@pytest.mark.parametrize("name", ["sphere56.obj", "bunny-mc1908.obj"])
def test_improvements_are_logged_and_the_run_is_reproducible(name):
    ctx = fab_context(name)
    a = run_search(ctx, seed=5, iterations=40)
    b = run_search(ctx, seed=5, iterations=40)
    assert a.best_record()[1] == b.best_record()[1]
    assert a.gains == b.gains and a.moves == b.moves
    steps = [g[0] for g in a.gains]
    assert steps == sorted(set(steps)) and steps[0] == 1
    assert a.gains[0][1] == "start"
    assert all(what in ("start", "sweep", *a.moves) for _, what, _, _ in a.gains)
    assert all(gain > 0 for _, _, _, gain in a.gains)
    # a run of one step logs its first construction, from nothing
    one = run_search(ctx, seed=5, iterations=1)
    assert [(g[0], g[1]) for g in one.gains] == [(1, "start")]


def test_small_hull_keeps_the_same_corners_as_qhull():
    from papertemplates.geometry import convex_hull
    rng = np.random.default_rng(11)
    for n in (3, 5, 9, 20, 64):
        pts = rng.uniform(-1, 1, size=(n, 2))
        ours, qhull = convex_hull_small(pts), convex_hull(pts)
        assert sorted(map(tuple, ours.tolist())) == sorted(map(tuple, qhull.tolist()))
        x, y = ours[:, 0], ours[:, 1]
        assert 0.5 * (x * np.roll(y, -1) - np.roll(x, -1) * y).sum() > 0     # counter-clockwise
    square = np.array([(0, 0), (1, 0), (1, 1), (0, 1), (0.5, 0), (0.5, 0.5)], dtype=float)
    assert sorted(map(tuple, convex_hull_small(square).tolist())) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    line = np.array([(0, 0), (1, 1), (2, 2), (2, 2)], dtype=float)
    assert convex_hull_small(line) is line           # no area: the points as they are
