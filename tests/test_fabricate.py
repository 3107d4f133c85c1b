"""Geometry of fabricated sheets, checked on the JSON the fab command writes."""

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from papertemplates.config import load_profile
from papertemplates.fabricate.build import fabricate
from papertemplates.fabricate.labels import reads_upside_down
from papertemplates.fabricate.tabs import tab_size
from papertemplates.fabricate.netjson import fabrication_json
from papertemplates.mesh import load_mesh, mesh_from_arrays
from papertemplates.unfold.check import net_problems
from papertemplates.unfold.net import net_from_dict

DATA = Path(__file__).parent / "data"
CASES = {"sphere": "sphere56.obj", "bunny": "bunny-mc1908.obj", "dino": "dino-mc5492.obj"}


@pytest.fixture(scope="module", params=list(CASES))
def fabricated(request):
    mesh = load_mesh(DATA / CASES[request.param])
    result = fabricate(mesh, load_profile("a4-print"))
    return request.param, result, json.loads(fabrication_json(result))


def test_json_is_a_valid_net_in_mm(fabricated):
    _, result, data = fabricated
    assert data["units"] == "mm" and data["scale"] == pytest.approx(result.fabrication.scale)
    assert net_problems(result.mesh, net_from_dict(data)) == []
    # model scaled to the profile's 150 mm height
    assert np.ptp(result.mesh.vertices[:, 1]) == pytest.approx(150.0)


def test_every_seam_has_one_tab_or_is_listed_tabless(fabricated):
    name, result, data = fabricated
    seams = {s["id"] for s in data["seams"]}
    tab_count = {}
    for t in data["tabs"]:
        tab_count[t["seam"]] = tab_count.get(t["seam"], 0) + 1
    tabless = set(data["tabless"])
    assert all(c == 1 for c in tab_count.values())
    assert set(tab_count) | tabless == seams and not (set(tab_count) & tabless)
    if name == "sphere":
        assert len(tabless) < 0.01 * len(seams), f"{name}: {len(tabless)} of {len(seams)} seams tab-less"
    # a seam too short for a tab of the minimum length is tab-less (never a tab out of bounds)
    mesh = result.mesh
    for s in data["seams"]:
        if mesh.edge_length[s["edge"]] < 3.0 - 1e-9:
            assert s["id"] in tabless
    # a tab sits on one of its seam's faces, with its base on the seam
    faces_of = {s["id"]: s["faces"] for s in data["seams"]}
    for t in data["tabs"]:
        assert t["face"] in faces_of[t["seam"]]


def test_tabs_keep_their_minimum_sizes(fabricated):
    """No tab narrower than tabs.min_width (1.5 mm) or shorter along its seam than tabs.min_length (3 mm)."""
    _, _, data = fabricated
    assert data["tabs"]
    for t in data["tabs"]:
        length, width = tab_size(t["polygon"])
        assert length >= 3.0 - 1e-6 and width >= 1.5 - 1e-6, (length, width)


def test_tabs_overlap_nothing_and_everything_is_inside(fabricated):
    _, _, data = fabricated
    tol = 1e-6
    for sheet in data["sheets"]:
        x0, y0, x1, y1 = sheet["printable"]
        frame = shapely.box(x0 - tol, y0 - tol, x1 + tol, y1 + tol)
        faces = []
        for i in sheet["templates"]:
            t = data["templates"][i]
            faces.extend(np.asarray(t["points"]).reshape(-1, 3, 2))
            assert frame.contains(Polygon(t["outline"]))
        tabs = [np.asarray(t["polygon"]) for t in data["tabs"] if t["sheet"] == sheet["index"]]
        face_polys = shapely.polygons(np.asarray(faces))
        tree = shapely.STRtree(face_polys)
        # shrunk by a hair: the JSON rounds to 0.1 micrometre, and tabs touch their faces
        tab_polys = [Polygon(t).buffer(-1e-3) for t in tabs]
        for tp in tab_polys:
            assert frame.contains(tp)
            for j in tree.query(tp):
                assert tp.intersection(face_polys[j]).area < 1e-6
        tab_tree = shapely.STRtree(tab_polys)
        for i, tp in enumerate(tab_polys):
            for j in tab_tree.query(tp):
                if j != i:
                    assert tp.intersection(tab_polys[j]).area < 1e-6


def test_outline_joins_tabs_and_covers_the_template(fabricated):
    _, _, data = fabricated
    by_sheet = {s["index"]: s for s in data["sheets"]}
    for i, t in enumerate(data["templates"]):
        outline = Polygon(t["outline"]).buffer(1e-3)  # the JSON rounds to 1e-4 mm
        faces = shapely.union_all(shapely.polygons(np.asarray(t["points"])))
        assert faces.difference(outline).area < 1e-3
        mine = set(t["faces"])
        for tab in data["tabs"]:
            if tab["face"] in mine:
                assert Polygon(tab["polygon"]).difference(outline).area < 1e-3
        # the outline runs along the sheet's cuts, all the way round
        cuts = shapely.union_all([shapely.LineString(np.vstack([c["points"], c["points"][:1]]) if c["closed"]
                                                     else c["points"])
                                  for c in by_sheet[t["placement"]["sheet"]]["cuts"]])
        ring = shapely.LineString(np.vstack([t["outline"], t["outline"][:1]]))
        assert ring.difference(cuts.buffer(1e-3)).length < 1e-3


def test_sheet_labels_hold_vertices_and_seam_ids(fabricated):
    name, result, data = fabricated
    mesh = result.mesh
    dropped_v = {tuple(x) for x in data["dropped_labels"]["vertex"]}
    dropped_e = {tuple(x) for x in data["dropped_labels"]["edge"]}
    seam_faces = {s["id"]: s["faces"] for s in data["seams"]}
    for sheet in data["sheets"]:
        texts = {lab["text"] for lab in sheet["labels"]}
        vertex_labels = {(lab["face"], lab["text"]) for lab in sheet["labels"] if lab["role"] == "vertex"}
        edge_ids = {lab["text"] for lab in sheet["labels"] if lab["role"] == "edge"}
        for i in sheet["templates"]:
            for f in data["templates"][i]["faces"]:
                for k, v in enumerate(mesh.faces[f]):
                    if (f, k) not in dropped_v:
                        assert (f, format(int(v), "X")) in vertex_labels
        sheet_faces = {f for i in sheet["templates"] for f in data["templates"][i]["faces"]}
        for sid, faces in seam_faces.items():
            here = [f for f in faces if f in sheet_faces]
            if here and not all((sid, f) in dropped_e for f in here):
                assert str(sid) in edge_ids
        for lab in sheet["labels"]:
            assert lab["size"] >= 2.0 - 1e-9
            assert lab["ambiguous"] == reads_upside_down(lab["text"])
    if name == "sphere":
        assert all(len(sheet["labels"]) for sheet in data["sheets"])
        assert not dropped_v and not dropped_e
        # each seam id is printed on both of its sides (on a tab or beside the seam)
        count = {}
        for sheet in data["sheets"]:
            for lab in sheet["labels"]:
                if lab["role"] == "edge":
                    count[lab["text"]] = count.get(lab["text"], 0) + 1
        assert all(count.get(str(s), 0) == 2 for s in seam_faces)


def test_build_order_attaches_to_earlier_templates(fabricated):
    _, _, data = fabricated
    for i, t in enumerate(data["templates"]):
        for a in t["attaches_to"]:
            assert a["template"] < i and a["seams"]
    assert all(t["attaches_to"] for t in data["templates"][1:2])


def test_upside_down_ids():
    for text in ("6", "9", "66", "99", "68", "89", "10", "106"):
        assert reads_upside_down(text), text
    for text in ("1", "8", "69", "88", "11", "3", "6A", "2B"):
        assert not reads_upside_down(text), text


def _fold_types(vertices, faces, **sets):
    mesh = mesh_from_arrays(np.asarray(vertices, float), np.asarray(faces))
    over = [f"{k.replace('__', '.')}={v}" for k, v in sets.items()]
    result = fabricate(mesh, load_profile("a4-print", over))
    data = json.loads(fabrication_json(result))
    return result.mesh, {tuple(sorted(mesh.edges[f["edge"]].tolist())): f["type"] for f in data["folds"]}


def _quad(a, b, c, d):
    return [(a, b, c), (a, c, d)]


def test_cube_folds_are_all_mountains():
    v = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    idx = {p: i for i, p in enumerate(v)}
    q = lambda *ps: _quad(*(idx[p] for p in ps))
    faces = (q((0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)) + q((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1))
             + q((0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)) + q((0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0))
             + q((0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)) + q((1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)))
    mesh, types = _fold_types(v, faces, model__size="60mm")
    cube_edges = {e for e, t in types.items() if np.isclose(np.linalg.norm(mesh.vertices[e[0]] - mesh.vertices[e[1]]), 60)}
    assert cube_edges, "no cube edge became a fold"
    assert all(types[e] == "mountain" for e in cube_edges)
    assert all(t == "flat" for e, t in types.items() if e not in cube_edges)


def test_l_prism_concave_edge_is_a_valley():
    outline = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
    n = len(outline)
    v = [(x, y, 0.0) for x, y in outline] + [(x, y, 1.0) for x, y in outline]
    caps = [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5)]
    faces = [tuple(reversed(c)) for c in caps] + [tuple(i + n for i in c) for c in caps]
    for i in range(n):
        j = (i + 1) % n
        faces += _quad(i, j, j + n, i + n)
    for start in range(len(faces)):
        mesh, types = _fold_types(v, faces, model__size="50mm", unfold__start=start, unfold__strategy=2)
        if any(np.allclose(mesh.vertices[a, :2], 25) and np.allclose(mesh.vertices[b, :2], 25) for a, b in types):
            break
    xy = mesh.vertices[:, :2] / 25.0                      # back to the outline's units
    def edge_kind(e):
        a, b = xy[e[0]], xy[e[1]]
        if np.allclose(a, (1, 1)) and np.allclose(b, (1, 1)):
            return "valley"                                # the inner corner of the L
        la, lb = mesh.vertices[e[0]], mesh.vertices[e[1]]
        d = np.abs(lb - la) > 1e-9
        return "mountain" if d.sum() == 1 else "flat"     # box edges are axis-parallel, diagonals are not
    concave = [e for e in types if edge_kind(e) == "valley"]
    assert concave, "the concave edge became a seam"
    for e, t in types.items():
        assert t == edge_kind(e), (e, t)
    assert sum(t == "mountain" for t in types.values()) >= 6


def _sphere(*sets):
    mesh = load_mesh(DATA / "sphere56.obj")
    result = fabricate(mesh, load_profile("a4-print", list(sets)))
    return result, json.loads(fabrication_json(result))


def test_zigzag_alternates_tab_sides_along_a_chain():
    plain, d0 = _sphere()
    zig, d1 = _sphere("tabs.zigzag=true")
    assert not d1["tabless"]
    ft = zig.net.face_template()
    side = {t["seam"]: int(ft[t["face"]]) for t in d1["tabs"]}
    # seams between the same two templates that share a vertex: some neighbours alternate
    mesh = zig.mesh
    seams = {s["id"]: s for s in d1["seams"]}
    alternating = 0
    for a in seams.values():
        for b in seams.values():
            if a["id"] < b["id"] and set(mesh.edges[a["edge"]]) & set(mesh.edges[b["edge"]]):
                pa = {int(ft[f]) for f in a["faces"]}
                if len(pa) == 2 and pa == {int(ft[f]) for f in b["faces"]} and side[a["id"]] != side[b["id"]]:
                    alternating += 1
    assert alternating > 0
    assert [t["face"] for t in d0["tabs"]] != [t["face"] for t in d1["tabs"]]


def test_no_tabs_and_best_strategy():
    _, data = _sphere("tabs.enabled=false", "unfold.strategy=best", "unfold.starts=3")
    assert not data["tabs"] and len(data["tabless"]) == len(data["seams"])
    assert all(len(t["outline"]) >= 3 for t in data["templates"])


def test_registration_marks_keep_templates_inside_their_frame():
    result, data = _sphere("registration.marks=true")
    for sheet in result.fabrication.sheets:
        assert sheet.registration is not None
        roles = {s.role for s in sheet.strokes} | {f.role for f in sheet.fills}
        assert {"mark", "mark-fill"} <= roles
        x0, y0, x1, y1 = sheet.printable
        assert x0 >= 18 and y0 >= 18 and x1 <= 192 and y1 <= 279
        for t in sheet.templates:
            assert t.outline[:, 0].min() >= x0 - 1e-6 and t.outline[:, 1].max() <= y1 + 1e-6


def test_splitting_handles_trees_in_any_order():
    from papertemplates.fabricate.refine import growth_order, split_templates
    from papertemplates.unfold.net import Template
    # a path 0-1-2-3 stored backwards: parents after their children
    faces = np.array([13, 12, 11, 10])
    pts = np.arange(24, dtype=float).reshape(4, 3, 2)
    tpl = Template(faces, pts, np.array([1, 2, 3, -1]), 0)
    ordered = growth_order(tpl)
    assert ordered.faces.tolist() == [10, 11, 12, 13]
    assert all(p < i for i, p in enumerate(ordered.parent.tolist()))
    ft = np.full(14, -1)
    ft[faces] = 0
    out = split_templates([tpl], ft, [(10, 13)])
    # each link on the path opens the slit: the one cutting off the smallest branch is cut
    assert [len(t.faces) for t in out] == [3, 1]
    assert out[1].faces.tolist() == [13]
    assert sorted(np.concatenate([t.faces for t in out]).tolist()) == [10, 11, 12, 13]
