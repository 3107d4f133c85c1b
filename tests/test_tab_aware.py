"""Issue 9: the optimizer unfolds with the tabs in mind, and fab uses it by default."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from papertemplates.config import load_profile
from papertemplates.fabricate.build import fabricate, unfolding_sheet
from papertemplates.fabricate.refine import build_order
from papertemplates.fabricate.scale import model_scale, scaled_mesh
from papertemplates.fabricate.tabs import candidate_shapes
from papertemplates.geometry import triangles_overlap
from papertemplates.mesh import load_mesh, mesh_from_arrays
from papertemplates.optimize import TabRoom, optimize
from papertemplates.optimize.pieces import tab_triangles
from papertemplates.unfold import UnfoldOptions, unfold
from papertemplates.unfold.net import Sheet

DATA = Path(__file__).parent / "data"

ROOM = TabRoom.of(3.0, 1.5, 75.0)


def _cone(n: int = 10, r: float = 20.0, h: float = 2.0):
    """An open, almost flat cone (mm): its apex's angle deficit is about 1.8 degrees, so
    wrapped whole onto one piece its last radial edge is a slit about 0.6 mm wide at the rim."""
    v = [(0.0, 0.0, h)] + [(r * math.cos(2 * math.pi * i / n), r * math.sin(2 * math.pi * i / n), 0.0)
                           for i in range(n)]
    f = [(0, 1 + i, 1 + (i + 1) % n) for i in range(n)]
    return mesh_from_arrays(np.array(v), np.array(f), name="cone")


def _short_seams(mesh, net, min_length):
    ft = net.face_template()
    fp = net.face_points()
    from papertemplates.unfold.metrics import fold_mask

    joined, (f, k, _, _) = fold_mask(mesh, ft, fp, max(net.sheet.width, net.sheet.height))
    short = mesh.side_length[f, k] < min_length
    return int((short & ~joined).sum()), int(short.sum())


def test_smallest_tab_lies_outside_its_face_and_needs_min_length():
    c = (0.0, 0.0, 10.0, 0.0, 4.0, 6.0)                 # side 0 runs along the x axis, apex above
    assert tab_triangles((0.0, 0.0, 2.9, 0.0, 1.0, 2.0), 0, ROOM) == []
    shapes = tab_triangles(c, 0, ROOM)
    assert len(shapes) == 3                              # whole side, pulled back from either end
    assert len(tab_triangles(c, 0, TabRoom.of(3.0, 1.5, 75.0, pull_back=False))) == 1
    for t0, t1 in shapes:
        for t in (t0, t1):
            assert max(t[1::2]) <= 1e-12                 # below the side: away from the apex
            assert not triangles_overlap(t, c, 1e-9)
        assert min(min(t0[1::2]), min(t1[1::2])) == pytest.approx(-1.5)
        base = math.hypot(t0[2] - t0[0], t0[3] - t0[1])
        assert base >= 3.0 - 1e-9


def test_seams_just_over_min_length_get_a_tab_within_bounds():
    """3.2 mm is too short for a 1.5 mm tab with 45 degree sides; steeper sides make room."""
    tabs = load_profile("a4-print").tabs
    shapes = candidate_shapes(3.2, tabs)
    assert shapes
    for _, (w, s0, s1, r0, r1) in shapes:
        assert w >= tabs.min_width and 3.2 - s0 - s1 >= tabs.min_length
        assert 3.2 - s0 - s1 - r0 - r1 > 0                # the top keeps a length
    assert candidate_shapes(2.9, tabs) == ()


def test_optimizer_never_closes_a_slit_without_room_for_a_tab():
    mesh = _cone()
    sheet = Sheet(200.0, 200.0)
    paper = unfold(mesh, sheet, UnfoldOptions(strategy=1))
    assert len(paper.templates) == 1                     # the paper's algorithm wraps the whole fan
    net = optimize(mesh, sheet, iterations=30, workers=1, pack=False, tabs=ROOM)
    assert len(net.templates) == 2
    ft = net.face_template()
    # every cut edge between radial faces lies between the two templates: no slit
    for i in range(10):
        a, b = i, (i + 1) % 10
        if ft[a] == ft[b]:
            pa, pb = net.face_points()[a], net.face_points()[b]
            # shared vertices: apex (0) and rim vertex 2 of a == 1 of b, both placed together (a fold)
            assert np.allclose(pa[0], pb[0], atol=1e-6) and np.allclose(pa[2], pb[1], atol=1e-6)
    without = optimize(mesh, sheet, iterations=30, workers=1, pack=False)
    assert len(without.templates) == 1                   # without tabs the slit is fine


@pytest.fixture(autouse=True)
def _the_shipped_budget(monkeypatch):
    """These tests are about the optimizer's own budget and stop: no fixed step count."""
    monkeypatch.delenv("PAPERTEMPLATES_OPTIMIZE_STEPS", raising=False)


def test_fixed_steps_from_the_environment(monkeypatch):
    from papertemplates.errors import ConfigError

    mesh = load_mesh(DATA / "sphere56.obj")
    monkeypatch.setenv("PAPERTEMPLATES_OPTIMIZE_STEPS", "5")
    a = fabricate(mesh, load_profile("a4-print"))
    assert a.net.settings.get("iterations") == 5
    for bad in ("many", "-1"):
        monkeypatch.setenv("PAPERTEMPLATES_OPTIMIZE_STEPS", bad)
        with pytest.raises(ConfigError, match="PAPERTEMPLATES_OPTIMIZE_STEPS"):
            fabricate(mesh, load_profile("a4-print"))


def test_fab_of_the_cone_needs_no_split_with_the_optimizer_but_does_with_strategy_1():
    mesh = _cone()
    sets = ["model.size=40mm", "unfold.time_budget=20", "labels.vertex=false"]
    opt = fabricate(mesh, load_profile("a4-print", sets))
    paper = fabricate(mesh, load_profile("a4-print", sets + ["unfold.strategy=1"]))
    assert paper.stats.split_templates >= 1
    assert opt.stats.split_templates == 0
    assert opt.stats.unfolded_templates == 2
    assert not opt.fabrication.tabless


def test_short_edges_fold_first():
    mesh = load_mesh(DATA / "sphere56.obj")
    profile = load_profile("a4-print", ["model.height=20mm"])
    mm = scaled_mesh(mesh, model_scale(mesh, profile.model, profile.source))
    sheet = unfolding_sheet(profile)
    with_tabs = optimize(mm, sheet, iterations=40, workers=1, pack=False, tabs=ROOM)
    plain = optimize(mm, sheet, iterations=40, workers=1, pack=False)
    left, total = _short_seams(mm, with_tabs, ROOM.min_length)
    left_plain, _ = _short_seams(mm, plain, ROOM.min_length)
    assert total > 0
    assert left < left_plain
    assert left == 0                                     # all 56 faces on one small piece


def test_default_is_the_optimizer_and_strategy_1_is_the_paper_exactly():
    p = load_profile("a4-print")
    assert p.unfold.strategy == "optimize" and 0 < p.unfold.time_budget <= 30
    assert load_profile("a4-cutter").unfold.strategy == "optimize"
    mesh = load_mesh(DATA / "sphere56.obj")
    profile = load_profile("a4-print", ["unfold.strategy=1"])
    result = fabricate(mesh, profile)
    mm = scaled_mesh(mesh, model_scale(mesh, profile.model, profile.source))
    paper = unfold(mm, unfolding_sheet(profile), UnfoldOptions(strategy=1))
    assert result.stats.unfolded_templates == len(paper.templates)
    assert "mode" not in result.net.settings


def test_default_fab_is_reproducible_for_a_seed():
    """The run ends by patience (counted in steps) long before the budget: same net twice."""
    mesh = load_mesh(DATA / "sphere56.obj")
    sets = ["model.height=100mm", "unfold.time_budget=60"]
    a = fabricate(mesh, load_profile("a4-print", sets))
    b = fabricate(mesh, load_profile("a4-print", sets))
    fa = [sorted(t.faces.tolist()) for s in a.fabrication.sheets for t in s.templates]
    fb = [sorted(t.faces.tolist()) for s in b.fabrication.sheets for t in s.templates]
    assert fa == fb


def test_build_order_glues_each_template_onto_an_earlier_one():
    mesh = _cone(n=12, h=6.0)
    sheet = Sheet(30.0, 30.0)
    net = optimize(mesh, sheet, iterations=20, workers=1, pack=False)
    ordered = build_order(mesh, list(net.templates))
    assert sorted(f for t in ordered for f in t.faces.tolist()) == list(range(mesh.n_faces))
    owner = np.full(mesh.n_faces, -1)
    for i, t in enumerate(ordered):
        owner[t.faces] = i
    assert len(ordered[0].faces) == max(len(t.faces) for t in ordered)
    for i in range(1, len(ordered)):
        nbrs = {int(owner[g]) for f in ordered[i].faces for g in mesh.neighbor[f] if g >= 0}
        assert any(j < i for j in nbrs), i


def test_tracker_rollback_forgets_the_hull_of_points_it_dropped():
    """The "finished template no longer fits its sheet" defect: the exact search's hull was
    cached by point count only, so after a rollback the same count of *other* points reused
    the old hull and a point that does not fit was accepted."""
    from papertemplates.unfold.orientations import OrientationTracker, sample_orientations

    # sheet 10 x 1; only the two axis orientations are sampled, so anything diagonal needs the
    # exact search
    t = OrientationTracker(sample_orientations("full", 1), 10.0, 1.0, True, 1e-9)
    saved = t.state()
    for i in range(9):                                            # a short diagonal sliver
        t.add(0.15 * i + 0.05 * (i % 2), 0.15 * i)
    assert not t.feasible
    assert t.accepts(1.5, 1.5)                                    # exact search: hull of 9 points cached
    t.restore(saved)
    # nine other points: a 6 x 6 diagonal band (fits turned by 45 degrees only)
    band = [(0.0, 0.0), (6.0, 6.0), (0.35, 0.0), (6.0, 5.65), (3.0, 3.0), (3.2, 3.0), (1.0, 1.2),
            (5.0, 4.9), (2.0, 2.0)]
    for x, y in band:
        t.add(x, y)
    assert not t.feasible
    # (-4, -4) makes the band 14 long: no orientation of a 10 x 1 sheet holds it (the stale
    # hull, the sliver, said it fits)
    assert not t.accepts(-4.0, -4.0)
    assert t.accepts(6.2, 6.1)                                    # along the band: still fits
    t.add(6.2, 6.1)
    theta = t.best_orientation()
    pts = np.array(band + [(6.2, 6.1)])
    c, s = math.cos(theta), math.sin(theta)
    u, v = pts @ [c, s], pts @ [-s, c]
    assert np.ptp(u) <= 10.0 + 1e-6 and np.ptp(v) <= 1.0 + 1e-6


def test_optimizer_results_fit_after_rollbacks_on_a_simplified_bunny():
    """Many rolled-back absorbs on a small mesh: every template's rotation holds it on the sheet."""
    from papertemplates.simplify import simplify

    profile = load_profile("a4-print", ["model.height=200mm"])
    mesh = simplify(load_mesh(DATA / "bunny-mc1908.obj"), 300).mesh
    mm = scaled_mesh(mesh, model_scale(mesh, profile.model))
    sheet = unfolding_sheet(profile)
    from papertemplates.unfold.check import net_problems

    for seed in (2, 4):
        net = optimize(mm, sheet, seed=seed, pack=False, tabs=ROOM, iterations=40, workers=1)
        assert net_problems(mm, net) == []


def test_tabless_seams_get_a_tab_where_a_neighbours_tab_can_shrink():
    """place_tabs is greedy (longest seam first); free_tabless reshapes the tabs in a short
    seam's way. On the dinosaur (strategy 1, 200 mm) some seams gain a tab, none loses one,
    and every tab still keeps its minimum sizes and overlaps no face and no tab."""
    from papertemplates.fabricate.build import _clean_mesh, _face_points, _face_template
    from papertemplates.fabricate.seams import edge_roles
    from papertemplates.fabricate.tabs import free_tabless, place_tabs, tab_size
    from papertemplates.geometry import polygons_apart
    from papertemplates.tolerance import TOL

    profile = load_profile("a4-print", ["model.height=200mm"])
    mesh = load_mesh(DATA / "dino-mc5492.obj")
    mm, _ = _clean_mesh(scaled_mesh(mesh, model_scale(mesh, profile.model)), profile, [])
    sheet = unfolding_sheet(profile)
    local = list(unfold(mm, sheet, UnfoldOptions(strategy=1)).templates)
    ft, fp = _face_template(mm.n_faces, local), _face_points(mm.n_faces, local)
    roles = edge_roles(mm, ft, fp, max(sheet.width, sheet.height))
    eps = TOL.length("overlap", max(profile.paper.width, profile.paper.height))
    tabs0, tabless0 = place_tabs(mm, roles, ft, fp, profile.tabs, eps)
    tabs, tabless = free_tabless(mm, roles, ft, fp, profile.tabs, eps, tabs0, tabless0)

    assert len(tabless) < len(tabless0) - 5
    assert set(tabless) <= set(tabless0)
    seams = [t.seam for t in tabs]
    assert len(set(seams)) == len(seams)
    assert sorted(seams + tabless) == list(range(1, len(roles.seam_edge) + 1))
    by_template: dict[int, list] = {}
    for t in tabs:
        by_template.setdefault(t.template, []).append(t)
    for tid, group in by_template.items():
        faces = np.nonzero(ft == tid)[0]
        for i, t in enumerate(group):
            length, width = tab_size(t.polygon)
            assert length >= profile.tabs.min_length - 1e-6 and width >= profile.tabs.min_width - 1e-6
            poly = t.polygon.tolist()
            assert all(polygons_apart(poly, fp[f].tolist(), 1e-3) for f in faces if f != t.face)
            assert all(polygons_apart(poly, u.polygon.tolist(), 1e-3) for u in group[i + 1:])
