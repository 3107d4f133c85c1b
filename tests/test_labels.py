"""Labels on fabricated sheets: inside their face or tab by the margin, apart, large enough, and kept."""

from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from papertemplates.config import load_profile
from papertemplates.config.profile import LabelsProfile
from papertemplates.fabricate.build import fabricate
from papertemplates.fabricate.labels import (box_offsets, boxes_apart, label_box, reads_upside_down, text_width,
                                             vertex_options)
from papertemplates.fabricate.model import Label
from papertemplates.mesh import load_mesh

DATA = Path(__file__).parent / "data"

#: (mesh, model.height) -> least kept fractions (vertex labels, seam-id copies). The bunny's
#: marching-cubes mesh keeps faces with 3 mm sides at 300 mm: under the rules (2 mm cap height,
#: 0.4 mm from every line, inside the face) no box at any of the angles tried fits in 20 % of its
#: corners nor in 24 % of its seam sides (on the tab or beside the seam), so at most 80 % and 77 %.
CASES = {"sphere": ("sphere56.obj", "150mm", 1.0, 1.0), "bunny": ("bunny-mc1908.obj", "300mm", 0.62, 0.73),
         # small faces: most template numbers go on a tab or across folds (measured 9.6 % and 52.9 %)
         "bunny150": ("bunny-mc1908.obj", "150mm", 0.09, 0.5)}


@pytest.fixture(scope="module", params=list(CASES))
def sheets(request):
    name, height, _, _ = CASES[request.param]
    profile = load_profile("a4-print", [f"model.height={height}"])
    result = fabricate(load_mesh(DATA / name), profile)
    return request.param, result, profile.labels


def _shrunk(points: np.ndarray, margin: float):
    return Polygon(points).buffer(-margin + 1e-6, join_style="mitre")


def test_every_label_lies_inside_its_face_or_tab_by_the_margin(sheets):
    _, result, cfg = sheets
    for sheet in result.fabrication.sheets:
        faces = {int(f): p for t in sheet.templates for f, p in zip(t.faces, t.points)}
        for lab in sheet.labels:
            if lab.role not in ("vertex", "edge", "template"):
                continue
            box = Polygon(label_box(lab))
            if lab.face >= 0:
                assert _shrunk(faces[lab.face], cfg.margin).contains(box), (lab, faces[lab.face])
            elif lab.role == "template":
                # a number no face holds: on its piece (a tab, or across folds), never across a cut
                piece = Polygon(next(t for t in sheet.templates if t.index == lab.ref).outline)
                # the outline is not convex: the margin is the box's distance to it
                assert piece.contains(box) and box.distance(piece.exterior) >= cfg.margin - 1e-6, lab
                assert min(shapely.LineString(c).distance(box) for c in _cuts(sheet)) >= cfg.margin - 1e-6, lab
            elif lab.role == "vertex":
                # a vertex label on a tab: inside a tab by the margin (which tab: see the paper-point test)
                assert any(_shrunk(t.polygon, cfg.margin).contains(box) for t in sheet.tabs), lab
            else:
                tabs = [t for t in sheet.tabs if t.seam == lab.ref]
                assert tabs and any(_shrunk(t.polygon, cfg.margin).contains(box) for t in tabs), lab


def _cuts(sheet) -> list[np.ndarray]:
    return [np.vstack([s.points, s.points[:1]]) if s.closed else s.points for s in sheet.strokes if s.role == "cut"]


def test_every_template_is_numbered_where_its_piece_has_room(sheets):
    name, result, cfg = sheets
    share, dropped = result.stats.labels.template, set(result.stats.labels.dropped_template)
    labs = [lab for s in result.fabrication.sheets for lab in s.labels if lab.role == "template"]
    assert sorted(lab.ref for lab in labs) == sorted(set(range(share.total)) - dropped)
    # bunny150: 70 of 74 (tabs reshaped to hold their seam ids leave less room for numbers)
    assert share.kept / share.total >= {"sphere": 1.0, "bunny": 0.95, "bunny150": 0.9}[name], share
    if name != "bunny150":
        return
    # at 150 mm most pieces are too small for a number in a face: it went on a tab or across folds
    on_tab = across = 0
    for sheet in result.fabrication.sheets:
        tabs_of: dict[int, list] = {}
        for t in sheet.templates:
            faces = set(t.faces.tolist())
            tabs_of[t.index] = [tab.polygon for tab in sheet.tabs if tab.face in faces]
        for lab in sheet.labels:
            if lab.role == "template" and lab.face < 0:
                box = Polygon(label_box(lab))
                if any(_shrunk(p, cfg.margin).contains(box) for p in tabs_of[lab.ref]):
                    on_tab += 1
                    assert lab.size >= cfg.min_size - 1e-9 and lab.size <= cfg.size + 1e-9
                else:
                    across += 1
    assert on_tab >= 3 and across > 5 and on_tab + across > share.total / 2, (on_tab, across)   # 4 and 37


def test_no_two_labels_overlap(sheets):
    _, result, cfg = sheets
    for sheet in result.fabrication.sheets:
        labs = [lab for lab in sheet.labels if lab.role in ("vertex", "edge", "template")]
        boxes = shapely.polygons([label_box(lab) for lab in labs])
        tree = shapely.STRtree(boxes)
        a, b = tree.query(boxes, predicate="intersects")
        pairs = a < b
        assert not pairs.any(), [(labs[i], labs[j]) for i, j in zip(a[pairs], b[pairs])][:3]


def test_sizes_and_upside_down_marks(sheets):
    _, result, cfg = sheets
    for sheet in result.fabrication.sheets:
        for lab in sheet.labels:
            if lab.role in ("vertex", "edge", "template"):
                assert lab.size >= cfg.min_size - 1e-9
                assert lab.size <= max(cfg.size, cfg.template_size) + 1e-9
                assert lab.ambiguous == reads_upside_down(lab.text)


def test_kept_fractions(sheets):
    name, result, _ = sheets
    _, _, want_v, want_e = CASES[name]
    labs = [lab for s in result.fabrication.sheets for lab in s.labels]
    dropped = result.stats.labels.dropped_json()
    nv = sum(lab.role == "vertex" and lab.face >= 0 for lab in labs)         # in corners (not on tabs)
    ne = sum(lab.role == "edge" for lab in labs)
    assert nv + len(dropped["vertex"]) == 3 * result.mesh.n_faces
    assert nv / (nv + len(dropped["vertex"])) >= want_v
    assert ne / (ne + len(dropped["edge"])) >= want_e
    # every seam id is printed at least once where its seam has a label at all
    if name == "sphere":
        count = {}
        for lab in labs:
            if lab.role == "edge":
                count[lab.ref] = count.get(lab.ref, 0) + 1
        assert set(count.values()) == {2}


def test_text_width_is_helveticas():
    from reportlab.pdfbase.pdfmetrics import stringWidth

    for text in ("1A", "3F0", "1090"):
        assert text_width(text, 2.0) == pytest.approx(stringWidth(text, "Helvetica", 2.0 / 0.718))


def test_box_of_an_upside_down_id_covers_its_underline():
    plain = box_offsets(4.0, 2.0, 0.0, False)
    marked = box_offsets(4.0, 2.0, 0.0, True)
    assert plain[:, 1].max() == pytest.approx(1.0)          # y down: half a cap height below the centre
    assert marked[:, 1].max() >= 0.8 * 2.0                  # the underline, 0.8 cap heights below
    assert marked[:, 1].min() == pytest.approx(-1.0)


def test_corner_labels_sit_tight_in_their_corners():
    cfg = LabelsProfile()
    tri = np.array([[[0.0, 0.0], [12.0, 0.0], [6.0, 10.4]]])
    opts = vertex_options(tri, np.array([0]), np.array([[0x1A, 0x2B, 0x3C]]), cfg)
    assert opts.fits().all()
    poly = Polygon(tri[0])
    for i in range(3):
        box = Polygon(opts.boxes[i, 0])
        # the first option touches the margin of both sides of its corner ...
        assert poly.exterior.distance(box) == pytest.approx(cfg.margin, abs=1e-6)
        assert _shrunk(tri[0], cfg.margin).contains(box)
        # ... and is the nearest of the three to its corner
        near = [Polygon(opts.boxes[j, 0]).distance(shapely.Point(tri[0, i])) for j in range(3)]
        assert int(np.argmin(near)) == i
        assert opts.size[i, 0] == pytest.approx(cfg.size)


def test_label_box_follows_the_label():
    lab = Label("2B", 10.0, 20.0, 2.0, 90.0, "vertex")
    box = label_box(lab)
    w = text_width("2B", 2.0)
    # turned a quarter left on the page: the text runs up the sheet (y down)
    assert np.ptp(box[:, 1]) == pytest.approx(w)
    assert np.ptp(box[:, 0]) == pytest.approx(2.0)


def test_boxes_apart_agrees_with_shapely():
    rng = np.random.default_rng(1)
    n = 400
    p = box_offsets(rng.uniform(1, 6, n), rng.uniform(1, 3, n), rng.uniform(-90, 90, n), rng.random(n) < 0.3)
    q = box_offsets(rng.uniform(1, 6, n), rng.uniform(1, 3, n), rng.uniform(-90, 90, n), rng.random(n) < 0.3)
    q = q + rng.uniform(-6, 6, (n, 1, 2))
    gap = 0.2
    got = boxes_apart(p, q, gap)
    for i in range(n):
        d = Polygon(p[i]).distance(Polygon(q[i]))
        if abs(d - gap) > 1e-6:
            # apart along a side's normal implies that far apart; overlapping is never apart
            assert not got[i] or d >= gap - 1e-9
            if Polygon(p[i]).intersects(Polygon(q[i])):
                assert not got[i]
    assert got.any() and not got.all()


def test_faces_too_thin_for_any_label_get_no_options_and_the_rest_are_unchanged():
    """The incircle test that skips faces which cannot hold a label box loses no option: the
    options of a mix of thin and roomy faces equal those of the roomy faces alone."""
    import numpy as np

    from papertemplates.config.profile import load_profile
    from papertemplates.fabricate.labels import edge_options, vertex_options

    cfg = load_profile("a4-print.yaml").labels
    roomy = np.array([[[0.0, 0.0], [30.0, 0.0], [0.0, 30.0]], [[40.0, 0.0], [70.0, 5.0], [50.0, 28.0]]])
    thin = np.array([[[0.0, 50.0], [30.0, 50.0], [15.0, 50.8]]])          # 0.8 mm tall: no 2 mm label
    pts = np.concatenate([roomy[:1], thin, roomy[1:]])
    ids = np.array([[0, 1, 2], [3, 4, 5], [6, 7, 8]])
    mixed = vertex_options(pts, np.array([0, 1, 2]), ids, cfg)
    alone = vertex_options(roomy, np.array([0, 2]), ids[[0, 2]], cfg)
    assert not mixed.ok[3:6].any()
    for a, b in ((mixed.ok[[0, 1, 2, 6, 7, 8]], alone.ok), (mixed.boxes[[0, 1, 2, 6, 7, 8]], alone.boxes),
                 (mixed.prio[[0, 1, 2, 6, 7, 8]], alone.prio)):
        assert np.array_equal(a, b)
    e_mixed = edge_options(["12", "13", "14"], np.array([0, 1, 2]), pts, np.array([0, 0, 0]),
                           np.array([12, 13, 14]), cfg)
    e_alone = edge_options(["12", "14"], np.array([0, 2]), roomy, np.array([0, 0]), np.array([12, 14]), cfg)
    assert not e_mixed.ok[1].any() and e_alone.ok.any()
    assert np.array_equal(e_mixed.boxes[[0, 2]], e_alone.boxes) and np.array_equal(e_mixed.ok[[0, 2]], e_alone.ok)
    assert list(e_mixed.face) == [0, 1, 2] and list(e_mixed.ref) == [12, 13, 14]


def _paper_points_shown(result):
    """Per face corner, whether a vertex label on its sheet names its vertex at its point on the
    paper: in a face's corner at that point (the label nearest that corner of its face) or on a tab
    whose seam side ends there (nearer that end); worked out from the labels alone."""
    mm = result.mesh
    shown = np.zeros((mm.n_faces, 3), bool)
    for sheet in result.fabrication.sheets:
        pts = {int(f): p for t in sheet.templates for f, p in zip(t.faces, t.points)}
        at = set()                      # (vertex, x, y) rounded to 1e-4 mm where a label names the vertex
        for lab in sheet.labels:
            if lab.role != "vertex":
                continue
            assert lab.text == f"{lab.ref:X}"
            if lab.face >= 0:
                tri = pts[lab.face]
                c = int(np.argmin(np.linalg.norm(tri - [lab.x, lab.y], axis=1)))
                assert mm.faces[lab.face, c] == lab.ref
                at.add((lab.ref, *np.round(tri[c], 4)))
                continue
            box = Polygon(label_box(lab))
            ends = []
            for t in sheet.tabs:
                if Polygon(t.polygon).buffer(1e-6).contains(box):
                    k = int(np.nonzero(mm.face_edges[t.face] == t.edge)[0][0])
                    for corner, far in ((k, (k + 1) % 3), ((k + 1) % 3, k)):
                        # nearer the vertex than the other end of the seam side the tab is on
                        d = np.linalg.norm(pts[t.face][corner] - [lab.x, lab.y])
                        other = np.linalg.norm(pts[t.face][far] - [lab.x, lab.y])
                        if mm.faces[t.face, corner] == lab.ref and d <= other:
                            ends.append((lab.ref, *np.round(pts[t.face][corner], 4)))
            assert ends, lab                # on a tab, at the end where its vertex is
            at.update(ends)
        for f, tri in pts.items():
            for c in range(3):
                shown[f, c] = (int(mm.faces[f, c]), *np.round(tri[c], 4)) in at
    return shown


def test_corners_identified_at_their_paper_point(sheets):
    """The share of corners with a label at their paper point, as the report gives it, is what the
    sheets show: a corner counts when a label in any corner meeting at that point of the template,
    or on a tab ending there, names its vertex; never fewer than the corners labelled themselves."""
    name, result, _ = sheets
    rep = result.stats.labels
    shown = _paper_points_shown(result)
    assert rep.vertex_points.total == 3 * result.mesh.n_faces
    assert rep.vertex_points.kept == int(shown.sum())
    assert rep.vertex_points.kept >= rep.vertex.kept
    unshown = {(f, c) for f, c in zip(*np.nonzero(~shown))}
    assert unshown == set(rep.unshown_vertex)
    on_tabs = sum(lab.role == "vertex" and lab.face < 0 for s in result.fabrication.sheets for lab in s.labels)
    assert on_tabs == rep.vertex_on_tabs
    if name == "bunny":
        # its 3 mm faces: many corners have no room of their own, most of them share a point with one that has
        assert rep.vertex_points.kept_percent >= rep.vertex.kept_percent + 10
        assert rep.vertex_on_tabs > 0


def test_paper_points_join_one_vertex_at_one_place_only():
    from papertemplates.fabricate.labels import paper_points

    ids = np.array([7, 7, 7, 8, 7])
    pts = np.array([[1.0, 2.0], [1.0 + 1e-7, 2.0], [5.0, 2.0], [1.0, 2.0], [1.0, 2.0]])
    got = paper_points(ids, pts)
    # the same vertex at the same point is one point; elsewhere (a cut through it) or another vertex is not
    assert got[0] == got[1] == got[4]
    assert len({got[0], got[2], got[3]}) == 3


def test_vertex_labels_on_a_tab_sit_at_the_vertex_end_inside_by_the_margin():
    from papertemplates.fabricate.labels import tab_corner_options

    cfg = LabelsProfile()
    # a 14 mm seam side from (0, 0) to (14, 0), its tab below it (y up here; the sides slant 45 degrees)
    tab = np.array([[0.5, 0.0], [13.5, 0.0], [9.5, -4.0], [4.5, -4.0]])
    side = np.array([[0.0, 0.0], [14.0, 0.0]])
    polys = np.stack([tab, tab[[1, 0, 3, 2]]])           # the same tab listed from either end
    sides = np.stack([side, side])                       # both labels name the vertex at (0, 0)
    opts = tab_corner_options(["1A", "1A"], polys, sides, np.array([26, 26]), np.array([-1, -1]), cfg)
    assert opts.fits().all()
    for i in range(2):
        for j in np.nonzero(opts.ok[i])[0]:
            box = Polygon(opts.boxes[i, j])
            assert _shrunk(tab, cfg.margin).contains(box)
            c = np.array([opts.cx[i, j], opts.cy[i, j]])
            assert np.linalg.norm(c - side[0]) <= np.linalg.norm(c - side[1])       # reads as that vertex's
    # the same options whichever end the tab is listed from
    assert np.allclose(opts.cx, opts.cx[[1, 0]]) and np.allclose(opts.cy, opts.cy[[1, 0]])
    # at the smallest size a label gets nearer the vertex's end than the tab's middle (7 mm)
    small = opts.ok[0] & (opts.size[0] <= cfg.min_size + 1e-9)
    assert small.any() and opts.cx[0][small].min() < 6.0
    # a tab too shallow for a 2 mm label with its margins holds none
    low = np.array([[[0.5, 0.0], [13.5, 0.0], [12.0, -2.5], [2.0, -2.5]]])
    assert not tab_corner_options(["1A"], low, side[None], np.array([26]), np.array([-1]), cfg).fits().any()
