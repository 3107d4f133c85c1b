"""Typed stage contracts: the fabrication's stats, model.up reaching the assembly views, one
backend protocol, and the net JSON's file vertex indices on a mesh whose file winds some faces
the wrong way."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import fab_fixture as ff
from papertemplates.cli import main
from papertemplates.config import load_profile
from papertemplates.drawing import FACE, LineStyle
from papertemplates.errors import ConfigError
from papertemplates.fabricate.build import fabricate
from papertemplates.fabricate.model import FabSheet, FabTemplate, Fabrication
from papertemplates.fabricate.netjson import fabrication_to_dict
from papertemplates.mesh import load_mesh
from papertemplates.render import RenderStyle
from papertemplates.render.assembly import draw_assembly
from papertemplates.render.pdf import PdfBackend
from papertemplates.render.svg import SvgBackend
from papertemplates.unfold import unfold
from papertemplates.unfold.net import FileFaces, Sheet, file_vertex_problems
from render_helpers import RecordingBackend

NO_LABELS = ["labels.vertex=false", "labels.edge=false"]
DATA_DIR = Path(__file__).parent / "data"

# an octahedron; the file winds faces 2 and 5 against the rest (as a few faces of a public
# beetle model are), and lists an unused vertex first, so file and mesh numbering differ
OCTA_V = [(9.0, 9.0, 9.0), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1.5), (0, 0, -1.5)]
OCTA_F = [(1, 3, 5), (3, 2, 5), (5, 4, 2), (4, 1, 5), (1, 6, 3), (2, 6, 3), (2, 6, 4), (4, 6, 1)]
FLIPPED_IN_FILE = (2, 5)


def _octahedron_obj(tmp_path, with_uv: bool = False):
    lines = [f"v {x} {y} {z}" for x, y, z in OCTA_V]
    if with_uv:
        lines += ["vt 0 0", "vt 1 0", "vt 0 1"]
        lines += [f"f {a + 1}/1 {b + 1}/2 {c + 1}/3" for a, b, c in OCTA_F]
    else:
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in OCTA_F]
    path = tmp_path / ("octa-uv.obj" if with_uv else "octa.obj")
    path.write_text("\n".join(lines) + "\n")
    return path


def _outward_flips() -> set[int]:
    """Faces of OCTA_F whose normal points inwards (the ones a consistent, outward mesh reverses)."""
    v = np.array(OCTA_V, dtype=float)
    out = set()
    for i, (a, b, c) in enumerate(OCTA_F):
        n = np.cross(v[b] - v[a], v[c] - v[a])
        if np.dot(n, (v[a] + v[b] + v[c]) / 3) < 0:
            out.add(i)
    return out


def test_the_test_mesh_has_faces_wound_against_the_rest():
    # the fixture itself: exactly the two faces named are wound inwards
    assert _outward_flips() == set(FLIPPED_IN_FILE)


@pytest.mark.parametrize("with_uv", [False, True])
def test_mesh_keeps_the_files_vertex_numbers_and_its_flips(tmp_path, with_uv):
    mesh = load_mesh(_octahedron_obj(tmp_path, with_uv))
    assert mesh.n_faces == 8 and len(mesh.vertices) == 6          # the unused vertex is gone
    assert np.nonzero(mesh.flipped)[0].tolist() == list(FLIPPED_IN_FILE)
    for f, row in enumerate(OCTA_F):
        want = list(row[::-1]) if f in FLIPPED_IN_FILE else list(row)
        # same cyclic order as the mesh's corners: compare as a rotation of the reversed/kept line
        got = mesh.file_faces[f].tolist()
        assert any(got == want[k:] + want[:k] for k in range(3)), (f, got, want)
        # each corner sits at its file vertex's position
        np.testing.assert_array_equal(mesh.vertices[mesh.faces[f]], np.array(OCTA_V, dtype=float)[got])


def _pairing_errors(points: np.ndarray, file_vertices: np.ndarray, scale: float) -> float:
    """Largest error of the paper's edge lengths when points are paired with the file's vertices."""
    v = np.array(OCTA_V, dtype=float) * scale
    worst = 0.0
    for p, fv in zip(points, file_vertices):
        for j in range(3):
            k = (j + 1) % 3
            worst = max(worst, abs(np.linalg.norm(p[j] - p[k]) - np.linalg.norm(v[fv[j]] - v[fv[k]])))
    return worst


def _file_lines_paired_naively(points: np.ndarray, faces: list[int], scale: float) -> float:
    """The same, pairing points with the file's face lines as they are written (the old way)."""
    return _pairing_errors(points, np.array([OCTA_F[f] for f in faces]), scale)


def test_unfold_json_pairs_points_with_the_files_vertices(tmp_path, capsys):
    obj = _octahedron_obj(tmp_path)
    out = tmp_path / "net.json"
    assert main(["unfold", str(obj), "--sheet", "10x10", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["mesh"]["flipped"] == list(FLIPPED_IN_FILE)
    for t in data["templates"]:
        pts, fv = np.array(t["points"]), np.array(t["file_vertices"])
        assert _pairing_errors(pts, fv, 1.0) < 1e-9
        for f, row in zip(t["faces"], fv.tolist()):
            # the printed side's order: the file's line, reversed for the faces the file winds inwards
            line = list(OCTA_F[f][::-1] if f in FLIPPED_IN_FILE else OCTA_F[f])
            assert any(row == line[k:] + line[:k] for k in range(3))
    capsys.readouterr()
    assert main(["check", str(obj), str(out)]) == 0
    assert "file vertex indices match" in capsys.readouterr().out


def test_check_fails_on_wrong_file_vertices(tmp_path, capsys):
    obj = _octahedron_obj(tmp_path)
    mesh = load_mesh(obj)
    net = unfold(mesh, Sheet(10, 10))
    data = net.to_dict(FileFaces.of(mesh))
    assert file_vertex_problems(mesh, data) == []
    t = data["templates"][0]
    f = t["faces"][1]
    a, b, c = t["file_vertices"][1]
    t["file_vertices"][1] = [b, a, c]                      # the file's winding, not the points'
    problems = file_vertex_problems(mesh, data, where="n.json")
    assert len(problems) == 1 and f"face {f} lists file vertices [{b}, {a}, {c}]" in problems[0]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    assert main(["check", str(obj), str(path)]) == 1
    assert f"face {f} lists file vertices" in capsys.readouterr().out
    data["templates"][0]["file_vertices"][1] = [a, b, c]
    data["mesh"]["flipped"] = [2]
    assert any("mesh.flipped" in p for p in file_vertex_problems(mesh, data))


@pytest.fixture(scope="module")
def octa_fab(tmp_path_factory):
    obj = _octahedron_obj(tmp_path_factory.mktemp("octa"))
    mesh = load_mesh(obj)
    return obj, mesh, fabricate(mesh, load_profile("a4-print", ["model.size=60mm", *NO_LABELS]))


def test_fab_json_pairs_points_with_the_files_vertices_and_checks(octa_fab, tmp_path, capsys):
    obj, mesh, result = octa_fab
    data = fabrication_to_dict(result)
    assert data["mesh"]["flipped"] == list(FLIPPED_IN_FILE)
    # what the old JSON allowed a consumer: pairing points with the file's face lines gets edges wrong
    naive = max(_file_lines_paired_naively(np.array(t["points"]), t["faces"], data["scale"])
                for t in data["templates"])
    fixed = max(_pairing_errors(np.array(t["points"]), np.array(t["file_vertices"]), data["scale"])
                for t in data["templates"])
    assert fixed < 1e-6 < naive
    path = tmp_path / "fab.json"
    path.write_text(json.dumps(data))
    assert main(["check", str(obj), str(path)]) == 0
    assert "file vertex indices match" in capsys.readouterr().out


def test_fab_json_keys_and_typed_stats(octa_fab):
    _, mesh, result = octa_fab
    stats = result.stats
    assert result.fabrication.stats is stats
    data = fabrication_to_dict(result)
    # the keys users' scripts and `check` read, unchanged in name and shape
    assert data["profile"] == "a4-print" and data["paper"]["size"] == "A4"
    assert data["paper"]["printable"] == list(stats.paper.printable)
    assert data["unfold_sheet"] == {"width": stats.unfold_sheet[0], "height": stats.unfold_sheet[1]}
    assert (data["unfolded_templates"], data["split_templates"], data["merged_templates"]) == \
        (stats.unfolded_templates, stats.split_templates, stats.merged_templates)
    assert data["page_split_templates"] == stats.page_split_templates
    assert stats.unfolded_templates + stats.split_templates + stats.page_split_templates - stats.merged_templates \
        == len(result.net.templates)
    assert set(data["dropped_labels"]) == {"vertex", "edge", "template"}
    assert set(data["labels_kept"]) == {"template"}                 # vertex and edge labels are off
    share = data["labels_kept"]["template"]
    assert share["total"] == len(result.net.templates) and share["kept"] + share["dropped"] == share["total"]
    for i, t in enumerate(data["templates"]):
        p = stats.placements[i]
        assert t["placement"] == {"sheet": p.sheet, "rotation": p.rotation, "offset": list(p.offset)}
    # the sheets really are where the placements say
    for s in result.fabrication.sheets:
        for t in s.templates:
            assert stats.placements[t.index].sheet == s.index
    assert result.fabrication.size_mm == pytest.approx(tuple(np.ptp(result.mesh.vertices, axis=0)))


def test_labels_report_counts_what_was_printed():
    result = ff_fab_sphere()
    rep = result.stats.labels
    labs = [lab for s in result.fabrication.sheets for lab in s.labels]
    assert rep.vertex is not None and rep.vertex.total == 3 * result.mesh.n_faces
    assert rep.vertex.kept == sum(lab.role == "vertex" and lab.face >= 0 for lab in labs)   # not those on tabs
    assert rep.edge is not None and rep.edge.kept == sum(lab.role == "edge" for lab in labs)
    assert rep.n_dropped == len(rep.dropped_vertex) + len(rep.dropped_edge) + len(rep.dropped_template)


def ff_fab_sphere():
    return fabricate(load_mesh("example:sphere56"), load_profile("a4-print", ["model.height=150mm"]))


def _tall_box():
    """A box 4 times as tall along z as it is wide."""
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 4)], dtype=float)
    return ff.mesh_from_arrays(v, ff.cube_mesh().faces, name="post")


def _front_view_aspect(fab: Fabrication, mesh_mm) -> float:
    """Height / width of the front overview drawing on the first assembly page."""
    rec = RecordingBackend()
    draw_assembly(fab, mesh_mm, rec, RenderStyle())
    faces = [c[1] for c in rec.calls if c[0] == "polygon" and c[2] == FACE and len(c[1]) == 3]
    front = np.concatenate(faces[: len(faces) // 6 or 1])
    w, h = np.ptp(front, axis=0)
    return float(h / w)


def test_model_up_reaches_the_assembly_views():
    mesh = _tall_box()
    aspect = {}
    for up in ("z", "y"):
        result = fabricate(mesh, load_profile("a4-print", ["model.size=80mm", f"model.up={up}", *NO_LABELS]))
        assert result.fabrication.up == up
        aspect[up] = _front_view_aspect(result.fabrication, result.mesh)
    # standing on z the post is drawn upright (tall), with y up it lies on its side
    assert aspect["z"] > 1.5 and aspect["y"] < 1.0


def test_fabrication_refuses_an_unknown_up_axis():
    with pytest.raises(ConfigError, match="model.up"):
        Fabrication("m", 1.0, (), up="w")


def test_batches_draw_one_primitive_each():
    # writers without a batch path of their own draw triangles and segments one by one
    rec = RecordingBackend()
    tri = np.array([[[0, 0], [1, 0], [0, 1]], [[1, 1], [2, 1], [1, 2]]], dtype=float)
    rec.triangles(tri, np.array([[1, 0, 0], [0, 1, 0]], dtype=float), FACE)
    rec.segments(np.array([[[0, 0], [3, 4]]], dtype=float), "line", LineStyle(width=0.3))
    kinds = [c[0] for c in rec.calls]
    assert kinds == ["polygon", "polygon", "polyline"]
    assert rec.calls[1][3].rgb == (0.0, 1.0, 0.0)
    np.testing.assert_array_equal(rec.calls[2][1], [[0, 0], [3, 4]])


def _cube_fab():
    mesh_mm = ff.mesh_from_arrays(np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)],
                                           dtype=float) * 20, ff.cube_mesh().faces, name="cube")
    t = FabTemplate(0, np.arange(12), np.zeros((12, 3, 2)), np.zeros((3, 2)))
    sheet = FabSheet(0, 210, 297, (10, 10, 200, 287), (t,), (), (), (), ())
    return Fabrication("cube", 20.0, (sheet,)), mesh_mm


def test_every_writer_draws_the_assembly_page():
    # one protocol: the PDF's batch path and the SVG/DXF writers' one-by-one path both draw
    # every face of the six overview views (12 faces each; some hidden faces may be culled)
    fab, mesh_mm = _cube_fab()
    style = RenderStyle()
    rec = RecordingBackend()
    draw_assembly(fab, mesh_mm, rec, style)
    n_faces = sum(c[0] == "polygon" and c[2] == FACE and len(c[1]) == 3 for c in rec.calls)
    assert n_faces >= 6 * 3                                   # at least three sides of the box per view
    svg = SvgBackend(style)
    draw_assembly(fab, mesh_mm, svg, style)
    assert svg.finish().count(b"<path") >= n_faces
    pdf = PdfBackend(style)
    assert draw_assembly(fab, mesh_mm, pdf, style) >= 1
    assert pdf.finish().startswith(b"%PDF")


def test_optimize_cli_takes_one_step_count_per_worker(tmp_path, capsys):
    out = tmp_path / "net.json"
    sphere = str(DATA_DIR / "sphere56.obj")
    assert main(["optimize", sphere, "--sheet", "3x2", "--iterations", "3,4", "--json", str(out)]) == 0
    settings = json.loads(out.read_text())["settings"]
    assert settings["iterations"] == [3, 4] and settings["workers"] == 2
    assert main(["check", sphere, str(out)]) == 0
