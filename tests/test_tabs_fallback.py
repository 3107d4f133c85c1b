"""Issue 9, session 11: tab fallbacks before a split (the gap tab) and the repair smaller than a
split (faces moved so a blocked slit opens without a new piece)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Polygon

from papertemplates.config import load_profile
from papertemplates.fabricate.tabs import (GAP_CLEAR, _corner_conflict, _trapezoid_list, candidate_shapes, gap_shapes,
                                           tab_size)
from papertemplates.geometry import polygons_apart

DATA = Path(__file__).parent / "data"
TABS = load_profile("a4-print").tabs
EPS = 1e-6


def _square(u0, u1, v0, v1):
    return [(u0, v0), (u1, v0), (u1, v1), (u0, v1)]


def _poly(length, shape):
    """The tab of `shape` on a seam from (0, 0) to (length, 0), reaching up (+v)."""
    return _trapezoid_list([0.0, 0.0], [length, 0.0], [1.0, 0.0], [0.0, 1.0], shape)


def _clear(poly, obstacles):
    return all(polygons_apart(poly, o, EPS) and not _corner_conflict(poly, o, EPS) for o in obstacles)


def _within_sizes(poly):
    length, width = tab_size(poly)
    return length >= TABS.min_length and width >= TABS.min_width


def test_gap_tab_slides_between_two_obstacles_where_no_listed_shape_fits():
    """A 10 mm seam with obstacles over its first 3.2 mm and its last 3 mm (a face of its own
    template on each side, reaching 6 mm out): every listed shape (centred, pulled back by 15,
    30, 45 or 60 % from one or both ends) meets one; the gap tab fills the 3.8 mm between, but
    for GAP_CLEAR of paper each side (a cut a blade can follow apart from the face's)."""
    length = 10.0
    obstacles = [_square(-2.0, 3.2, 0.0, 6.0), _square(7.0, 12.0, 0.0, 6.0)]
    listed = [s for _, s in candidate_shapes(length, TABS)]
    assert listed and not any(_clear(_poly(length, s), obstacles) for s in listed)
    shapes = gap_shapes(length, obstacles, TABS)
    assert shapes
    area, best = shapes[0]
    poly = _poly(length, best)
    assert _clear(poly, obstacles) and _within_sizes(poly)
    # the whole gap, less GAP_CLEAR of paper to each obstacle, at full width with square ends
    gap = 3.8 - 2 * GAP_CLEAR
    assert tab_size(poly) == pytest.approx((gap, TABS.width), abs=1e-5)
    assert area == pytest.approx(gap * TABS.width, abs=1e-4)
    assert min(Polygon(poly).distance(Polygon(o)) for o in obstacles) == pytest.approx(GAP_CLEAR, abs=1e-6)
    for _, s in shapes:                                   # every shape offered keeps the rules
        p = _poly(length, s)
        assert _within_sizes(p) and _clear(p, obstacles)


def test_no_gap_tab_where_the_gap_is_shorter_than_min_length_or_narrower_than_min_width():
    length = 10.0
    # a 2.9 mm gap: under tabs.min_length 3 mm
    assert gap_shapes(length, [_square(-1.0, 3.6, 0.0, 6.0), _square(6.5, 11.0, 0.0, 6.0)], TABS) == []
    # a bar 1.4 mm out along the whole seam: under tabs.min_width 1.5 mm everywhere
    assert gap_shapes(length, [_square(-1.0, 11.0, 1.4, 6.0)], TABS) == []
    # 1.6 mm out: min_width and GAP_CLEAR above it do not fit under it
    assert gap_shapes(length, [_square(-1.0, 11.0, 1.6, 6.0)], TABS) == []
    # 1.8 mm out: a min_width tab along the whole seam, GAP_CLEAR under the bar
    bar = [_square(-1.0, 11.0, 1.8, 6.0)]
    shapes = gap_shapes(length, bar, TABS)
    assert shapes and all(s[0] <= 1.8 - GAP_CLEAR + 1e-9 for _, s in shapes)
    assert all(_clear(_poly(length, s), bar) for _, s in shapes)
    # too short a seam
    assert gap_shapes(2.9, [], TABS) == []


def test_a_tab_on_the_seam_as_obstacle_splits_the_gap():
    """Another tab's corner pokes in at the middle of a 12 mm seam: the gap tab takes the longer
    free side (each part would have to be >= min_length anyway, see docs/fabrication.md)."""
    length = 12.0
    obstacles = [[(5.0, 3.0), (6.0, 0.5), (7.0, 3.0)]]    # a corner 0.5 mm out at u = 6
    shapes = gap_shapes(length, obstacles, TABS)
    assert shapes
    for _, s in shapes[:6]:
        p = _poly(length, s)
        assert _within_sizes(p) and _clear(p, obstacles)
    # the biggest: full width, beside the corner, not across it
    _, best = shapes[0]
    p = np.array(_poly(length, best))
    assert best[0] == pytest.approx(TABS.width)
    assert p[:, 0].max() <= 6.0 + 1e-6 or p[:, 0].min() >= 6.0 - 1e-6 or best[0] < 0.5


@pytest.fixture(scope="module")
def dino_strategy1():
    """The dinosaur at 200 mm, strategy 1: its templates, frames and seams (many tab-less seams)."""
    from papertemplates.fabricate.build import _clean_mesh, _face_points, _face_template, unfolding_sheet
    from papertemplates.fabricate.scale import model_scale, scaled_mesh
    from papertemplates.fabricate.seams import edge_roles
    from papertemplates.mesh import load_mesh
    from papertemplates.tolerance import TOL
    from papertemplates.unfold import UnfoldOptions, unfold

    profile = load_profile("a4-print", ["model.height=200mm"])
    mesh = load_mesh(DATA / "dino-mc5492.obj")
    mm, _ = _clean_mesh(scaled_mesh(mesh, model_scale(mesh, profile.model)), profile, [])
    sheet = unfolding_sheet(profile)
    local = list(unfold(mm, sheet, UnfoldOptions(strategy=1)).templates)
    ft, fp = _face_template(mm.n_faces, local), _face_points(mm.n_faces, local)
    roles = edge_roles(mm, ft, fp, max(sheet.width, sheet.height))
    eps = TOL.length("overlap", max(profile.paper.width, profile.paper.height))
    return mm, roles, ft, fp, profile.tabs, eps


def test_gap_tabs_on_the_dinosaur_keep_their_sizes_and_overlap_nothing(dino_strategy1, monkeypatch):
    """On the dinosaur's strategy-1 net the gap fallback gives tabs to seams no listed shape fits
    (more tabs than without it), and every tab, those included, keeps its minimum sizes, overlaps
    no face and no other tab of its template (the separating-axis test)."""
    from papertemplates.fabricate import tabs as tabs_mod

    mm, roles, ft, fp, tabs, eps = dino_strategy1
    # the placement and free_tabless (which reshapes tabs into gap tabs too), as fab runs them
    placed, tabless = tabs_mod.place_all_tabs(mm, roles, ft, fp, tabs, eps)
    monkeypatch.setattr(tabs_mod, "GAP_TRIES", 0)
    _, tabless_listed = tabs_mod.place_all_tabs(mm, roles, ft, fp, tabs, eps)
    monkeypatch.undo()
    assert len(tabless) < len(tabless_listed) - 10
    seams = [t.seam for t in placed]
    assert len(set(seams)) == len(seams) and sorted(seams + tabless) == list(range(1, len(roles.seam_edge) + 1))
    by_template: dict[int, list] = {}
    for t in placed:
        by_template.setdefault(t.template, []).append(t)
    for tid, group in by_template.items():
        faces = np.nonzero(ft == tid)[0]
        for i, t in enumerate(group):
            length, width = tab_size(t.polygon)
            assert length >= tabs.min_length and width >= tabs.min_width, t
            poly = t.polygon.tolist()
            assert all(polygons_apart(poly, fp[f].tolist(), 1e-3) for f in faces if f != t.face)
            assert all(polygons_apart(poly, u.polygon.tolist(), 1e-3) for u in group[i + 1:])


def _cone_with_flap():
    """An almost flat open cone (10 faces round an apex, 40 mm across) wrapped whole onto one
    template, whose last radial seam is a slit about 0.6 mm wide at the rim: no tab fits on either
    flank. One flank face borders, across its rim edge, a one-face template (a flap). Returns the
    mesh, the two templates and the slit's faces."""
    from papertemplates.fabricate.build import _blocked_slits, _tab_net, unfolding_sheet
    from papertemplates.fabricate.refine import _branch, growth_order
    from papertemplates.mesh import mesh_from_arrays
    from papertemplates.tolerance import TOL
    from papertemplates.unfold import UnfoldOptions, unfold
    from papertemplates.unfold.net import Template

    n, r, h = 10, 20.0, 2.0
    v = [(0.0, 0.0, h)] + [(r * np.cos(2 * np.pi * i / n), r * np.sin(2 * np.pi * i / n), 0.0) for i in range(n)]
    f = [(0, 1 + i, 1 + (i + 1) % n) for i in range(n)]
    cone = mesh_from_arrays(np.array(v), np.array(f), name="cone")
    profile = load_profile("a4-print")
    sheet = unfolding_sheet(profile)
    (tpl,) = unfold(cone, sheet, UnfoldOptions(strategy=1)).templates
    eps = TOL.length("overlap", 297.0)
    tabbed = _tab_net(cone, [tpl], sheet, profile, eps, TOL)
    (slit,) = _blocked_slits(tabbed.roles, tabbed.ft, list(tabbed.tabless))
    grown = growth_order(tpl)
    leaf = next(x for x in slit if len(_branch(grown.parent, int(np.nonzero(grown.faces == x)[0][0]))) == 1)
    _, vi, vj = f[leaf]
    out = 1.25 * (np.array(v[vi]) + np.array(v[vj])) / 2
    out[2] = 0.0
    mesh = mesh_from_arrays(np.array(v + [tuple(out)]), np.array(f + [(vj, vi, len(v))]), name="cone+flap")
    p = mesh.vertices[[vj, vi, len(v)]]
    e = p[1] - p[0]
    ex = e / np.linalg.norm(e)
    flat = np.array([[0.0, 0.0], [np.linalg.norm(e), 0.0],
                     [(p[2] - p[0]) @ ex, -np.linalg.norm((p[2] - p[0]) - ((p[2] - p[0]) @ ex) * ex)]])
    # with the winding the unfolder gives its faces (the mirror image would fold inside out)
    flap = Template(np.array([n]), flat[None], np.array([-1]), 1, 0.0)
    return mesh, [tpl, flap], slit, sheet, profile, eps


def test_a_blocked_slit_opens_by_moving_its_face_to_the_neighbouring_template(monkeypatch):
    """The repair smaller than a split: the slit's leaf face moves onto the flap across its rim
    edge; the slit becomes a seam between two templates with a tab within its sizes, clear of
    every face, and the piece count stays 2. Without the move the cone is split (3 pieces)."""
    from papertemplates.fabricate import build
    from papertemplates.tolerance import TOL

    mesh, local, slit, sheet, profile, eps = _cone_with_flap()
    tabbed, _ = build._split_for_tabs(mesh, local, sheet, profile, eps, TOL)
    assert tabbed.n_unslit == 1 and tabbed.n_split == 0 and len(tabbed.templates) == 2
    assert not build._blocked_slits(tabbed.roles, tabbed.ft, list(tabbed.tabless))
    # the slit's edge now carries a tab, within the sizes and clear of its template's faces
    a, b = slit
    edge = mesh.face_edges[a][np.isin(mesh.face_edges[a], mesh.face_edges[b])][0]
    (tab,) = [t for t in tabbed.tabs if t.edge == edge]
    length, width = tab_size(tab.polygon)
    assert length >= profile.tabs.min_length and width >= profile.tabs.min_width
    mates = np.nonzero(tabbed.ft == tab.template)[0]
    assert all(polygons_apart(tab.polygon.tolist(), tabbed.fp[x].tolist(), 1e-3) for x in mates if x != tab.face)
    assert int(tabbed.ft[a]) != int(tabbed.ft[b])
    assert not tabbed.tabless

    monkeypatch.setattr(build, "SLIT_MOVE_ROUNDS", 0)
    split, _ = build._split_for_tabs(mesh, local, sheet, profile, eps, TOL)
    assert split.n_split >= 1 and len(split.templates) >= 3 and split.n_unslit == 0
