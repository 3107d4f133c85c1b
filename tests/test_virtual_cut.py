"""What falls out of the cutter is the model: the virtual cut and the virtual fold on every
shipped device and every shared mesh, and the oracle itself shown to catch each defect."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from papertemplates.config.profile import load_profile
from papertemplates.devices import load_device
from papertemplates.drawing import CUT, FLAT, MOUNTAIN, TAB_HINGE, VALLEY
from papertemplates.fabricate.build import fabricate
from papertemplates.mesh import load_mesh
from papertemplates.plot import fold_actions, write_sheet
from papertemplates.resources import shipped
from papertemplates.verify import job_strokes, virtual_cut
from papertemplates.verify.cut import BladeStroke
from papertemplates.verify.fold import LAND_TOL, fold_sheet

DATA = Path(__file__).parent / "data"
DEVICES = sorted(shipped("devices"))
CASES = [("sphere56", "150mm"), ("bunny-mc1908", "150mm"), ("bunny-mc1908", "200mm"), ("dino-mc5492", "200mm")]

_cache: dict = {}


def _fab(mesh: str, height: str):
    key = (mesh, height)
    if key not in _cache:
        profile = load_profile("a4-cutter.yaml", [f"model.height={height}"])
        _cache[key] = (profile, fabricate(load_mesh(DATA / f"{mesh}.obj"), profile))
    return _cache[key]


def _cut(sheet, device, folds):
    return virtual_cut(sheet, job_strokes(write_sheet(sheet, device, folds), sheet, device), device, folds)


@pytest.mark.parametrize("device_name", DEVICES)
@pytest.mark.parametrize("mesh,height", CASES, ids=[f"{m}@{h}" for m, h in CASES])
def test_each_sheet_falls_out_as_its_templates(mesh, height, device_name):
    profile, result = _fab(mesh, height)
    device = load_device(device_name)
    folds = fold_actions(device, profile.folds.score)
    for sheet in result.fabrication.sheets:
        report = _cut(sheet, device, folds)
        assert report.ok, f"{device_name}, sheet {sheet.index + 1}: " + "; ".join(report.problems[:8])
        assert report.pieces_out == len(sheet.templates)
        for t in report.templates:
            assert t.pieces == 1 and t.loose_tabs == 0 and t.cut_faces == 0


@pytest.mark.parametrize("mesh,height", CASES, ids=[f"{m}@{h}" for m, h in CASES])
def test_each_template_folds_back_onto_the_mesh(mesh, height):
    _, result = _fab(mesh, height)
    n_tabs = 0
    for sheet in result.fabrication.sheets:
        report = fold_sheet(sheet, result.mesh)
        assert report.ok, "; ".join(report.problems[:8])
        assert report.unreached == 0
        assert report.max_deviation <= LAND_TOL
        assert len(report.tabs) == len(sheet.tabs)
        for tab in report.tabs:
            assert tab.off_plane <= LAND_TOL and tab.facing > 0.99
        n_tabs += len(report.tabs)
    assert n_tabs > 0


def test_the_print_is_solid_only_where_the_blade_cuts():
    """The sheet's CUT strokes are the cut job's blade strokes, one for one in length."""
    profile, result = _fab("sphere56", "150mm")
    device = load_device("silhouette-cameo")
    folds = fold_actions(device, profile.folds.score)
    for sheet in result.fabrication.sheets:
        printed = sum(float(np.hypot(*np.diff(np.vstack([s.points, s.points[:1]]) if s.closed else s.points,
                                              axis=0).T).sum()) for s in sheet.strokes if s.role == CUT)
        blade = [s for s in job_strokes(write_sheet(sheet, device, folds), sheet, device) if s.tool == "cut"]
        cut = sum(float(np.hypot(*np.diff(s.points, axis=0).T).sum()) for s in blade)
        n_closed = sum(1 for s in sheet.strokes if s.role == CUT and s.closed)
        # the blade cuts what is printed solid, plus its overcut on each closed path
        assert cut == pytest.approx(printed + n_closed * device.overcut, abs=0.5 + 0.05 * len(blade))
        hinges = [s for s in sheet.strokes if s.role == TAB_HINGE]
        assert len(hinges) == len(sheet.tabs)


# ------------------------------------------------------------------ the oracle catches defects

@pytest.fixture(scope="module")
def sphere_sheet():
    profile, result = _fab("sphere56", "150mm")
    return profile, result, result.fabrication.sheets[0]


def _blade_of(sheet, device, folds):
    return job_strokes(write_sheet(sheet, device, folds), sheet, device)


@pytest.fixture(scope="module")
def cameo_job(sphere_sheet):
    """The sphere's first sheet with its Cameo job: (sheet, result, device, folds, blade strokes)."""
    profile, result, sheet = sphere_sheet
    device = load_device("silhouette-cameo")
    folds = fold_actions(device, profile.folds.score)
    return sheet, result, device, folds, _blade_of(sheet, device, folds)


def test_a_cut_tab_hinge_leaves_the_tab_loose(cameo_job):
    sheet, _, device, folds, strokes = cameo_job
    hinge = next(s for s in sheet.strokes if s.role == TAB_HINGE)
    report = virtual_cut(sheet, strokes + [BladeStroke("cut", hinge.points)], device, folds)
    assert not report.ok
    assert sum(t.loose_tabs for t in report.templates) == 1
    assert any("tab-hinge" in p for p in report.problems)


def test_a_cut_fold_is_seen(cameo_job):
    sheet, _, device, folds, strokes = cameo_job
    fold = next(s for s in sheet.strokes if s.role in (MOUNTAIN, VALLEY))
    report = virtual_cut(sheet, strokes + [BladeStroke("cut", fold.points)], device, folds)
    assert any(f"mesh edge {fold.edge}" in p for p in report.problems)


def test_a_stroke_cut_twice_is_seen(cameo_job):
    sheet, _, device, folds, strokes = cameo_job
    outline = next(s for s in strokes if s.tool == "cut")
    report = virtual_cut(sheet, strokes + [outline], device, folds)
    assert report.cut_twice > 10.0
    assert any("cut twice" in p for p in report.problems)
    assert virtual_cut(sheet, strokes, device, folds).cut_twice < 0.1


def test_a_stray_score_and_a_stray_cut_are_seen(cameo_job):
    sheet, _, device, folds, strokes = cameo_job
    t = sheet.templates[0]
    # inside the template's largest face, clear of its sides (the template's vertex mean may lie
    # on a fold, which a cut there would be, not a stray one)
    u, v = t.points[:, 1] - t.points[:, 0], t.points[:, 2] - t.points[:, 0]
    tri = t.points[int(np.argmax(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])))]
    c = tri.mean(axis=0)
    slash = np.array([c - [3.0, 1.0], c + [3.0, 1.0]])
    report = virtual_cut(sheet, strokes + [BladeStroke("score", slash)], device, folds)
    assert report.stray_scores > 5.0
    report = virtual_cut(sheet, strokes + [BladeStroke("cut", slash)], device, folds)
    assert report.stray_cuts > 5.0


def test_a_template_cut_in_two_is_seen(cameo_job):
    """Cutting along every fold of one face takes that face off its template."""
    sheet, result, device, folds, strokes = cameo_job
    t = sheet.templates[0]
    mesh = result.mesh
    f = int(t.faces[len(t.faces) // 2])
    k = list(t.faces).index(f)
    tri = t.points[k]
    extra = [BladeStroke("cut", np.array([tri[j], tri[(j + 1) % 3]])) for j in range(3)]
    report = virtual_cut(sheet, strokes + extra, device, folds)
    assert report.templates[0].pieces >= 2 and report.templates[0].cut_faces >= 1
    assert mesh.n_faces > f


def test_a_fold_printed_the_wrong_way_does_not_fold_back(sphere_sheet):
    _, result, sheet = sphere_sheet
    strokes = list(sheet.strokes)
    k = next(i for i, s in enumerate(strokes) if s.role == MOUNTAIN)
    strokes[k] = replace(strokes[k], role=VALLEY)
    report = fold_sheet(replace(sheet, strokes=tuple(strokes)), result.mesh)
    assert report.max_deviation > 1.0 and not report.ok


def test_a_missing_fold_leaves_faces_unreached(sphere_sheet):
    _, result, sheet = sphere_sheet
    folds = [s for s in sheet.strokes if s.role in (MOUNTAIN, VALLEY, FLAT)]   # flat folds join faces too
    keep = tuple(s for s in sheet.strokes if s not in folds)
    report = fold_sheet(replace(sheet, strokes=keep), result.mesh)
    assert report.unreached == len(sheet.templates[0].faces) - 1


def test_a_tab_on_the_wrong_side_is_seen(sphere_sheet):
    _, result, sheet = sphere_sheet
    tab = sheet.tabs[0]
    p = tab.polygon
    base = p[1] - p[0]
    n = np.array([-base[1], base[0]]) / np.hypot(*base)
    # mirror the tab across its own base: it now lies over its own face
    mirrored = p - 2 * np.outer((p - p[0]) @ n, n)
    bad = replace(sheet, tabs=(replace(tab, polygon=mirrored),) + sheet.tabs[1:])
    report = fold_sheet(bad, result.mesh)
    assert not report.ok
    assert report.tabs[0].off_plane > LAND_TOL or report.tabs[0].facing < 0.99


def test_hand_made_cut_with_no_strokes_drops_nothing(sphere_sheet):
    _, _, sheet = sphere_sheet
    report = virtual_cut(sheet, [], None)
    assert report.pieces_out == 0 and not report.ok



def test_a_needle_sharp_tab_corner_on_a_thin_face_is_measured():
    """Two thin faces and a tab meeting at a needle-sharp corner (from a dinosaur sheet): the
    template's shape must stay valid for the oracle (a mitred offset once crossed itself there and
    the virtual cut raised a GEOS TopologyException instead of answering)."""
    from papertemplates.fabricate.model import FabSheet, FabTemplate, Tab
    from papertemplates.verify.cut import _template_shapes

    tri = np.array([[[29.26541508021485, 101.64733971961118], [27.1189525710992, 104.32337099017819],
                     [30.652022859925182, 101.65907648564685]],
                    [[24.445167030934442, 101.25433162949977], [29.26541508021485, 101.64733971961118],
                     [26.077978658535585, 97.03609574454558]]])
    tab = np.array([[27.1189525710992, 104.32337099017819], [30.652022859925182, 101.65907648564685],
                    [30.30451254620732, 104.13802240298979], [29.59789848844214, 104.67088130389605]])
    template = FabTemplate(0, np.array([0, 1]), tri, np.vstack([tri[1], tri[0][1:]]), ())
    sheet = FabSheet(0, 210.0, 297.0, (10.0, 10.0, 200.0, 287.0), (template,), (Tab(1, 0, 0, tab),), (), (), ())
    shapes, _, _ = _template_shapes(sheet)
    assert shapes[0].is_valid
    # the shape is the faces and the tab, nothing lost to the repair
    from shapely.geometry import Polygon
    assert abs(shapes[0].area - sum(Polygon(p).area for p in [*tri, tab])) < 1e-4


def _corner_slash(tab: np.ndarray, d: float, out: float) -> np.ndarray:
    """A cut across a tab's far corner, `d` mm from it along both sides, `out` mm past them."""
    p = tab[2]
    u = (tab[1] - p) / np.hypot(*(tab[1] - p))
    v = (tab[3] - p) / np.hypot(*(tab[3] - p))
    a, b = p + d * u, p + d * v
    w = (b - a) / np.hypot(*(b - a))
    return np.array([a - out * w, b + out * w])


def test_a_speck_below_one_device_step_is_dust_but_a_corner_cut_off_is_a_piece(cameo_job):
    """Two cut lines meeting at a sharp corner can cross once rounded to a coarse device step and
    nick a speck of paper off: that is dust, not a second piece; a real corner cut off is caught."""
    sheet, _, device, folds, strokes = cameo_job
    tab = np.asarray(sheet.tabs[0].polygon)
    # whether a nick this small leaves a speck at all depends on where the corner falls between the
    # device's steps (the packing moves it): 0.2 mm legs leave one on this sheet, 0.1 mm none,
    # 0.3 mm (this test's first value) a triangle a step wide once the sheet moved by ~1 mm
    speck = virtual_cut(sheet, strokes + [BladeStroke("cut", _corner_slash(tab, 0.2, 0.1))], device, folds)
    assert speck.ok, speck.problems
    assert speck.dust == 1
    corner = virtual_cut(sheet, strokes + [BladeStroke("cut", _corner_slash(tab, 1.5, 0.1))], device, folds)
    assert not corner.ok
    assert any("pieces fall out instead of 1" in p for p in corner.problems)


def test_the_tip_of_a_narrow_slit_is_not_cut_twice_but_a_retraced_line_is():
    """In and out of a slit 0.6 degrees wide: the two sides are one line near the tip at the
    device's step, which is no second pass; a path that turns straight back along itself is."""
    from papertemplates.verify.cut import _cut_twice

    slit = np.array([[10.0, 0.0], [0.0, 0.0], [10.0, 0.1]])
    assert _cut_twice([BladeStroke("cut", slit)], 0.0, 0.05) < 0.05
    retrace = np.array([[10.0, 0.0], [0.0, 0.0], [10.0, 0.0]])
    assert _cut_twice([BladeStroke("cut", retrace)], 0.0, 0.05) > 9.9


def test_a_cut_leaving_a_needle_tip_beside_its_fold_is_no_cut_fold_but_one_along_it_is():
    """A needle face (3.5 degree tip) of bunny-mc1908 at 150 mm on the CE6000: its seam leaves the
    tip 2.7 degrees off its fold for 1.96 mm, then turns away along a tab. Rounded to the device's
    0.1 mm step that short cut looks 0.55 degrees off the fold, as if it ran along it; the oracle
    takes the angle from the cut as drawn. A blade running along the fold farther on is caught."""
    from papertemplates.fabricate.model import FabSheet, Stroke
    from papertemplates.verify.cut import KERF, _folds_cut

    fold = np.array([[64.13517859, 78.24146107], [54.722673, 69.92981385]])
    drawn = np.array([[52.76924335265306, 72.30341104436967], [54.72267335265306, 69.92981404436966],
                      [56.249163352653056, 71.15423204436966]])
    sheet = FabSheet(0, 210.0, 297.0, (10.0, 10.0, 200.0, 287.0), (), (),
                     (Stroke(fold, False, FLAT, 1063), Stroke(drawn, False, CUT)), (), ())
    rounded = [BladeStroke("cut", np.round(drawn, 1))]
    assert _folds_cut(sheet, rounded, KERF, 0.1 + 1e-6, set()) == []
    along = fold[1] + np.outer([0.3, 0.7], fold[0] - fold[1])          # 30 % to 70 % of the fold
    cut = _folds_cut(sheet, rounded + [BladeStroke("cut", np.round(along, 1))], KERF, 0.1 + 1e-6, set())
    assert [e for e, _, _ in cut] == [1063] and cut[0][1] > 3.0


@pytest.mark.parametrize("mesh,height,share", [("sphere56", "150mm", 0.0), ("bunny-mc1908", "200mm", 0.05)])
def test_tabs_fold_under_their_partner_face(mesh, height, share):
    """A tab that reaches past its partner face once folded pokes out past the partner's other
    edges on a convex part: tab shapes that stay inside the partner are tried first (before
    this, 13 % of the sphere's tabs and 49 % of the bunny's reached beyond their partner)."""
    _, result = _fab(mesh, height)
    folded = [t for sheet in result.fabrication.sheets for t in fold_sheet(sheet, result.mesh).tabs]
    beyond = [t for t in folded if t.outside > 0.01]
    assert folded and len(beyond) <= share * len(folded), (len(beyond), len(folded))
