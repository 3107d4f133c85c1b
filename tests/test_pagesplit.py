"""Split for pages (issue 9): a thin sheet emptied into the others' room, templates cut along
folds where a whole one has no room; the new seams carry tabs, nothing overlaps, the pieces
fall out of the virtual cut and fold back onto the mesh, and the step keeps still when it
cannot save a page, when ``layout.page_splits`` is 0 and for the paper's strategies."""

from __future__ import annotations

import math
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import shapely

from papertemplates.config.profile import load_profile
from papertemplates.devices import load_device
from papertemplates.errors import ConfigError
from papertemplates.fabricate import build
from papertemplates.fabricate.pagesplit import Area, Steps, best_fold, cut_template, split_for_pages
from papertemplates.layout.holes import SheetRoom, place_in_holes
from papertemplates.mesh import load_mesh
from papertemplates.plot import fold_actions, write_sheet
from papertemplates.verify import job_strokes, virtual_cut
from papertemplates.verify.fold import LAND_TOL, fold_sheet

DATA = Path(__file__).parent / "data"
#: the bunny's net at these fixed optimizer steps is 48 pieces on 6 sheets, 2.38 sheets of area
STEPS = "300"


@pytest.fixture(scope="module")
def bunny():
    """(profile, state handed to the split, result) of the bunny at 200 mm, a4-print,
    300 optimizer steps, ``layout.page_splits=8``."""
    profile = load_profile("a4-print", ["model.height=200mm", "layout.page_splits=8"])
    seen: list = []
    real = build._split_for_pages

    def spy(*args):
        seen.append(args)
        return real(*args)

    old = os.environ.get(build.STEPS_ENV)
    os.environ[build.STEPS_ENV] = STEPS
    build._split_for_pages = spy
    try:
        result = build.fabricate(load_mesh(DATA / "bunny-mc1908.obj"), profile)
    finally:
        build._split_for_pages = real
        if old is None:
            del os.environ[build.STEPS_ENV]
        else:
            os.environ[build.STEPS_ENV] = old
    return profile, seen[0], result


def _split(state, profile):
    """The split of a captured state under `profile`: (tabbed, outlines, placements)."""
    mm, sheet, _, eps, tol, tabbed, outlines, placements, _ = state
    return build._split_for_pages(mm, sheet, profile, eps, tol, tabbed, outlines, placements, [])


def test_the_bunny_goes_on_one_sheet_fewer(bunny):
    profile, state, result = bunny
    tabbed, placements = state[5], state[7]
    before = max(p.sheet for p in placements) + 1
    assert (len(tabbed.templates), before) == (48, 6)
    assert len(result.fabrication.sheets) == 5
    # 5 cuts since the tabs too small for their seam id are reshaped (4 before)
    assert result.stats.page_split_templates == 5
    assert len(result.net.templates) == 48 + 5
    assert result.stats.to_json()["page_split_templates"] == 5
    assert any("5 templates cut in two along a fold" in n and "5 sheets instead of 6" in n for n in result.notes)
    # every template lies on one of the 5 sheets and every sheet holds some
    assert sorted({p.sheet for p in result.stats.placements}) == [0, 1, 2, 3, 4]


def test_each_new_seam_is_a_fold_cut_with_a_tab(bunny):
    profile, state, result = bunny
    before = state[5].roles
    new = sorted(set(result.roles.seam_edge.tolist()) - set(before.seam_edge.tolist()))
    assert len(new) == 5
    assert set(before.fold_edge.tolist()) >= set(new)          # each was a fold before
    tabs = [t for s in result.fabrication.sheets for t in s.tabs]
    tabbed_edges = {t.edge for t in tabs}
    assert all(e in tabbed_edges for e in new)
    assert not set(result.roles.seam_id[new].tolist()) & set(result.fabrication.tabless)
    assert len(result.fabrication.tabless) <= len(state[5].tabless)
    t = profile.tabs
    for tab in tabs:
        if tab.edge in new:
            hinge = tab.polygon[1] - tab.polygon[0]
            side = tab.polygon[2] - tab.polygon[0]
            depth = abs(hinge[0] * side[1] - hinge[1] * side[0]) / np.linalg.norm(hinge)
            assert depth >= t.min_width - 1e-6
            assert np.linalg.norm(hinge) >= t.min_length - 1e-6


def test_no_overlap_gap_kept_inside_the_printable_area(bunny):
    """On the real geometry: outlines with their tabs keep the gap on every sheet, lie inside the
    printable area, and no tab lies on a face of its own template."""
    profile, _, result = bunny
    x0, y0, x1, y1 = profile.printable
    area = shapely.box(x0 - 1e-6, y0 - 1e-6, x1 + 1e-6, y1 + 1e-6)
    gap = profile.layout.gap
    for sheet in result.fabrication.sheets:
        polys = [shapely.make_valid(shapely.Polygon(t.outline)) for t in sheet.templates]
        for p in polys:
            assert area.contains(p)
        for a in range(len(polys)):
            for b in range(a + 1, len(polys)):
                assert polys[a].distance(polys[b]) >= gap - 1e-6
        face_of = {}
        for t in sheet.templates:
            faces = shapely.union_all(shapely.polygons(np.concatenate([t.points, t.points[:, :1]], axis=1)))
            for f in t.faces.tolist():
                face_of[f] = faces
        for tab in sheet.tabs:
            own = face_of[tab.face]
            assert own.intersection(shapely.Polygon(tab.polygon)).area <= 1e-3


def test_split_sheets_fall_out_of_the_virtual_cut_and_fold_back(bunny):
    _, _, result = bunny
    device = load_device("silhouette-cameo")
    folds = fold_actions(device, ())
    for sheet in result.fabrication.sheets:
        strokes = job_strokes(write_sheet(sheet, device, folds), sheet, device)
        report = virtual_cut(sheet, strokes, device, folds)
        assert report.ok, f"sheet {sheet.index + 1}: " + "; ".join(report.problems[:8])
        assert report.pieces_out == len(sheet.templates)
        for t in report.templates:
            assert t.pieces == 1 and t.loose_tabs == 0 and t.cut_faces == 0
        folded = fold_sheet(sheet, result.mesh)
        assert folded.ok, "; ".join(folded.problems[:8])
        assert folded.unreached == 0 and folded.max_deviation <= LAND_TOL
        assert len(folded.tabs) == len(sheet.tabs)


def test_nothing_happens_with_the_key_at_0_or_the_papers_strategies(bunny):
    profile, state, _ = bunny
    tabbed, outlines, placements = state[5], state[6], state[7]
    for p in (replace(profile, layout=replace(profile.layout, page_splits=0)),
              replace(profile, unfold=replace(profile.unfold, strategy=1)),
              replace(profile, unfold=replace(profile.unfold, strategy=2)),
              replace(profile, unfold=replace(profile.unfold, strategy="best")),
              replace(profile, unfold=replace(profile.unfold, time_budget=0.0)),
              replace(profile, layout=replace(profile.layout, one_per_sheet=True))):
        got = _split(state, p)
        assert got[0] is tabbed and got[1] is outlines and got[2] is placements


def test_too_few_cuts_allowed_keep_the_net_as_it_was(bunny):
    """The thinnest sheet needs 5 cuts to empty: with 3 allowed nothing is kept."""
    profile, state, _ = bunny
    got = _split(state, replace(profile, layout=replace(profile.layout, page_splits=3)))
    assert got[0] is state[5] and got[2] is state[7]


def test_the_area_needs_every_sheet_then_nothing_is_tried(bunny):
    profile, state, _ = bunny
    mm, _, _, _, _, tabbed, outlines, placements, _ = state
    x0, y0, x1, y1 = profile.printable
    # the same templates on a printable area a third as large: 6 sheets are fewer than its area needs
    small = Area((x1 - x0) / 3, y1 - y0, (x0, y0), profile.layout.gap)
    steps = Steps(retab=lambda *a: pytest.fail("nothing to retab"), outline=lambda *a: pytest.fail("no outlines"))
    got = split_for_pages(mm, tabbed, outlines, placements, 8, small, profile.tabs.min_length, steps)
    assert got.tabbed is tabbed and got.placements is placements and got.tried == 0


def test_the_split_is_deterministic(bunny):
    profile, state, result = bunny
    a = _split(state, profile)
    b = _split(state, profile)
    assert len(a[0].templates) == len(b[0].templates) == len(result.net.templates)
    for s, t in zip(a[0].templates, b[0].templates):
        assert np.array_equal(s.faces, t.faces) and np.array_equal(s.points, t.points)
    assert [(p.sheet, p.rotation, p.offset) for p in a[2]] == [(p.sheet, p.rotation, p.offset) for p in b[2]]
    assert [(p.sheet, p.rotation, p.offset) for p in a[2]] == \
        [(p.sheet, p.rotation, p.offset) for p in result.stats.placements]


def test_a_cut_leaves_two_connected_parts_that_cover_the_template(bunny):
    profile, state, _ = bunny
    mm, tabbed = state[0], state[5]
    big = max(range(len(tabbed.templates)), key=lambda i: len(tabbed.templates[i].faces))
    cut = best_fold(mm, tabbed.templates[big], big, profile.tabs.min_length)
    assert cut is not None and mm.edge_length[cut.edge] >= profile.tabs.min_length
    out = cut_template(list(tabbed.templates), cut)
    assert len(out) == len(tabbed.templates) + 1
    a, b = out[big], out[big + 1]
    whole = tabbed.templates[big]
    assert sorted(np.r_[a.faces, b.faces].tolist()) == sorted(whole.faces.tolist())
    for part in (a, b):
        assert int(np.sum(part.parent < 0)) == 1                         # one root: connected
        assert all(p < i for i, p in enumerate(part.parent.tolist()))
    # the fold cut is the one shared by the two parts
    fa, fb = set(a.faces.tolist()), set(b.faces.tolist())
    on_edge = set(np.nonzero((mm.face_edges == cut.edge).any(axis=1))[0].tolist())
    assert len(on_edge & fa) == 1 and len(on_edge & fb) == 1
    assert [t.sheet for t in out] == list(range(len(out)))


def test_a_shape_goes_into_the_room_beside_placed_ones_keeping_the_gap():
    sheet = [np.array([[0.0, 0.0], [60.0, 0.0], [60.0, 100.0], [0.0, 100.0]])]
    room = SheetRoom(sheet, 100.0, 100.0, 3.0)
    piece = np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 80.0], [0.0, 80.0]])
    got = room.fit(room.turned(piece))
    assert got is not None
    rot, off = got
    c, s = math.cos(rot), math.sin(rot)
    placed = piece @ np.array([[c, s], [-s, c]]) + off
    poly = shapely.Polygon(placed)
    assert shapely.box(0, 0, 100, 100).buffer(1e-9).contains(poly)
    assert poly.distance(shapely.Polygon(sheet[0])) >= 3.0
    # 40 mm of room less a 3 mm gap: a 38 mm wide piece fits no way
    assert place_in_holes(np.array([[0.0, 0.0], [38.0, 0.0], [38.0, 95.0], [0.0, 95.0]]), sheet, 100.0, 100.0,
                          3.0) is None


@pytest.mark.parametrize("value", [-1, 11, "two", 1.5])
def test_page_splits_key_is_bounded(value):
    with pytest.raises(ConfigError, match="layout.page_splits"):
        load_profile("a4-print", [f"layout.page_splits={value}"])
