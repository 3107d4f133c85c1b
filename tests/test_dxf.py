"""DXF for laser cutters: read back with ezdxf, its layers and strokes equal the cut file's.

The cut file is parsed (plot/parse.py) and mapped back to sheet millimetres
(Frame.to_sheet); the DXF's polylines are flipped back to the sheet's y-down
frame. Every DXF cut line lies on a recorded cut and every recorded cut on a DXF
cut line (within one device unit), the same for scores; the closed cut
polylines bound exactly the templates.
"""

from __future__ import annotations

import io
from collections import Counter
from pathlib import Path

import ezdxf
import numpy as np
import pytest
import shapely
from cut_fixtures import recorded_on_sheet, sample, segments, tiny_sheet
from shapely.geometry import Polygon

from papertemplates.cli import main
from papertemplates.cli.fab_cmd import job_folds
from papertemplates.config import load_profile
from papertemplates.drawing import CUT, FLAT, MOUNTAIN, TAB_HINGE, VALLEY
from papertemplates.errors import ConfigError
from papertemplates.fabricate.build import fabricate
from papertemplates.fabricate.model import Fabrication, FabSheet, Label, Stroke
from papertemplates.mesh import load_mesh
from papertemplates.plot import file_suffix, parse_gpgl, parse_hpgl, write_sheets
from papertemplates.render.dxf import DEFAULT_FOLDS, DxfBackend, draw_dxf_sheet, render_dxfs
from papertemplates.render.style import RenderStyle

DATA = Path(__file__).parent / "data"
SPHERE = str(DATA / "sphere56.obj")
BUNNY = str(DATA / "bunny-mc1908.obj")
NO_PRINT = ["--set", "outputs.pdf=false", "--set", "outputs.svg=false"]
LAYER_NAMES = ("CUT", "SCORE-MOUNTAIN", "SCORE-VALLEY", "TAB-HINGE", "PRINT")


def read(data: bytes):
    return ezdxf.read(io.StringIO(data.decode("utf-8")))


def polylines(doc, height: float, layers) -> list[tuple[np.ndarray, bool]]:
    """The LWPOLYLINEs on `layers`, back on the sheet: (points (n, 2) mm, y down, closed)."""
    out = []
    for e in doc.modelspace().query("LWPOLYLINE"):
        if e.dxf.layer in layers:
            p = np.array(e.get_points("xy"), dtype=np.float64)
            out.append((np.stack([p[:, 0], height - p[:, 1]], axis=1), bool(e.closed)))
    return out


def lines(paths) -> list[np.ndarray]:
    """Polylines as open point lists, closed ones with their closing segment."""
    return [np.vstack([p, p[:1]]) if closed else p for p, closed in paths]


def covered(a_paths: list[np.ndarray], b_paths: list[np.ndarray], tol: float) -> float:
    """The largest distance from a 0.5 mm sample of the a paths to the nearest b segment (mm)."""
    if not a_paths:
        return 0.0
    ba, bb = segments(b_paths)
    tree = shapely.STRtree(shapely.linestrings(np.stack([ba, bb], axis=1)))
    pts = shapely.points(np.vstack([sample(p, False, step=0.5) for p in a_paths]))
    _, dist = tree.query_nearest(pts, return_distance=True, all_matches=False)
    return float(dist.max())


def length(paths: list[np.ndarray]) -> float:
    return float(sum(np.hypot(*np.diff(p, axis=0).T).sum() for p in paths))


@pytest.fixture(scope="module")
def sphere_cutter(tmp_path_factory):
    """The sphere through `fab` on the a4-cutter profile with outputs.dxf: (profile, result, output folder)."""
    out = tmp_path_factory.mktemp("dxf")
    profile = load_profile("a4-cutter", ["outputs.dxf=true"])
    assert main(["fab", SPHERE, "--profile", "a4-cutter", "--set", "outputs.dxf=true", "-o", str(out), *NO_PRINT]) == 0
    return profile, fabricate(load_mesh(SPHERE), profile), out


def check_against_cut_file(sheet: FabSheet, dxf: bytes, job: bytes, device) -> None:
    doc = read(dxf)
    H = sheet.height
    tol = device.unit_mm + 1e-9
    parse = parse_gpgl if device.protocol == "gpgl" else parse_hpgl
    rec = recorded_on_sheet(parse(job), sheet, device)
    rec_cut = [p for t, p in rec if t in ("cut", "any")]
    rec_score = [p for t, p in rec if t in ("score", "any")]
    dxf_cut = lines(polylines(doc, H, {"CUT"}))
    dxf_score = lines(polylines(doc, H, {"SCORE-MOUNTAIN", "SCORE-VALLEY", "TAB-HINGE", "SCORE-FLAT"}))
    assert dxf_cut and rec_cut
    # both ways: every DXF cut on a recorded cut, every recorded cut on a DXF cut line
    assert covered(dxf_cut, rec_cut, tol) <= tol
    assert covered(rec_cut, dxf_cut, tol) <= tol
    assert covered(dxf_score, rec_score, tol) <= tol
    assert covered(rec_score, dxf_score, tol) <= tol
    # nothing twice: the lengths agree once the cut file's overcut is taken off (each closed cut runs
    # `overcut` past its start, at most once round); points closer than one device step are merged
    # in the cut file, which shortens it a little
    loops = [p for p, closed in polylines(doc, H, {"CUT"}) if closed]
    overcut = sum(min(device.overcut, length(lines([(p, True)]))) for p in loops)
    assert length(rec_cut) - overcut == pytest.approx(length(dxf_cut), abs=20 * tol + 2e-4 * length(dxf_cut))
    assert length(rec_score) == pytest.approx(length(dxf_score), abs=20 * tol + 2e-4 * length(dxf_score))


def test_dxf_opens_in_mm_with_the_layers(sphere_cutter):
    profile, result, out = sphere_cutter
    n = len(result.fabrication.sheets)
    files = sorted(out.glob("*.dxf"))
    assert [f.name for f in files] == [f"sphere56-sheet{k + 1}.dxf" for k in range(n)]
    for f in files:
        doc = ezdxf.readfile(str(f))
        assert doc.header["$INSUNITS"] == 4 and doc.header["$MEASUREMENT"] == 1
        assert set(LAYER_NAMES) <= {layer.dxf.name for layer in doc.layers}
        assert doc.header["$EXTMAX"][:2] == pytest.approx((210.0, 297.0))
        assert {e.dxf.layer for e in doc.modelspace()} <= set(LAYER_NAMES)


def test_dxf_strokes_equal_the_cut_files(sphere_cutter):
    profile, result, out = sphere_cutter
    device = profile.load_device()
    for k, sheet in enumerate(result.fabrication.sheets):
        dxf = (out / f"sphere56-sheet{k + 1}.dxf").read_bytes()
        job = (out / f"sphere56-sheet{k + 1}{file_suffix(device)}").read_bytes()
        check_against_cut_file(sheet, dxf, job, device)


@pytest.mark.parametrize("device_name", ["hp-7475a", "graphtec-ce6000"])
def test_dxf_equals_the_cut_file_of_other_devices(device_name, tmp_path):
    """A pen plotter (y up, folds drawn with pen 2, origin offset) and a CE6000 (y up, 0.1 mm steps)."""
    args = [f"device={device_name}", "outputs.dxf=true"]
    assert main(["fab", SPHERE, "--profile", "a4-cutter", "--set", args[0], "--set", args[1],
                 "-o", str(tmp_path), *NO_PRINT]) == 0
    profile = load_profile("a4-cutter", args)
    device = profile.load_device()
    for k, sheet in enumerate(fabricate(load_mesh(SPHERE), profile).fabrication.sheets):
        check_against_cut_file(sheet, (tmp_path / f"sphere56-sheet{k + 1}.dxf").read_bytes(),
                               (tmp_path / f"sphere56-sheet{k + 1}{file_suffix(device)}").read_bytes(), device)


def test_dxf_equals_the_cut_file_on_the_bunny():
    """1908 faces at 150 mm: thousands of short edges, some shorter than a device step."""
    profile = load_profile("a4-cutter", ["outputs.dxf=true"])
    device = profile.load_device()
    fab = fabricate(load_mesh(BUNNY), profile).fabrication
    assert len(fab.sheets) >= 3
    folds = job_folds(profile, device)          # what fab gives both writers
    dxfs = render_dxfs(fab, folds)
    for sheet, dxf, job in zip(fab.sheets, dxfs, write_sheets(fab, device, folds), strict=True):
        check_against_cut_file(sheet, dxf, job, device)


def test_closed_outlines_are_closed_polylines_and_bound_the_pieces(sphere_cutter):
    profile, result, out = sphere_cutter
    for k, sheet in enumerate(result.fabrication.sheets):
        doc = ezdxf.readfile(str(out / f"sphere56-sheet{k + 1}.dxf"))
        cut = polylines(doc, sheet.height, {"CUT"})
        closed = [p for p, c in cut if c]
        # the virtual cut run on the CUT layer: exactly the templates fall out, tabs attached
        from papertemplates.verify import virtual_cut
        from papertemplates.verify.cut import BladeStroke
        device = profile.load_device()
        blade = [BladeStroke("cut", np.vstack([p, p[:1]]) if c else p) for p, c in cut]
        report = virtual_cut(sheet, blade, device, job_folds(profile, device))
        assert report.ok, report.problems[:5]
        assert report.pieces_out == len(sheet.templates)
        # the pieces the closed cuts cut out: each template, nothing else (holes lie inside a piece)
        polys = [Polygon(p) for p in closed]
        pieces = [q for q in polys if not any(o is not q and o.area > q.area and o.contains(q.representative_point())
                                                for o in polys)]
        assert len(pieces) == len(sheet.templates)
        for t in sheet.templates:
            want = Polygon(t.outline)
            assert any(q.symmetric_difference(want).area < 1e-6 * want.area for q in pieces)


def test_mountain_and_valley_scores_on_their_layers_labels_as_text(sphere_cutter):
    profile, result, out = sphere_cutter
    for k, sheet in enumerate(result.fabrication.sheets):
        doc = ezdxf.readfile(str(out / f"sphere56-sheet{k + 1}.dxf"))
        H = sheet.height
        for role, layer in ((MOUNTAIN, "SCORE-MOUNTAIN"), (VALLEY, "SCORE-VALLEY")):
            want = sorted(np.round(s.points, 6).tobytes() for s in sheet.strokes if s.role == role)
            got = sorted(np.round(p, 6).tobytes() for p, _ in polylines(doc, H, {layer}))
            assert got == want
        assert not polylines(doc, H, {"TAB-HINGE"})          # a4-cutter does not score tab hinges
        texts = doc.modelspace().query("TEXT")
        assert all(e.dxf.layer == "PRINT" for e in texts)
        got = Counter((e.dxf.text, round(e.dxf.align_point[0], 6), round(H - e.dxf.align_point[1], 6),
                       round(e.dxf.height, 6), round(e.dxf.rotation, 6)) for e in texts)
        want = Counter((lab.text, round(lab.x, 6), round(lab.y, 6), round(lab.size, 6), round(lab.angle, 6))
                       for lab in sheet.labels)
        assert got == want and sum(want.values()) > 10


def test_y_is_flipped_once_text_keeps_its_angle_and_output_is_reproducible():
    sheet = FabSheet(0, 210.0, 297.0, (10.0, 10.0, 200.0, 287.0), (), (),
                     (Stroke(np.array([[10.0, 20.0], [30.0, 20.0], [30.0, 50.0]]), True, CUT),), (),
                     (Label("A7", 40.0, 60.0, 2.5, 30.0, "vertex"), Label("12", 5.0, 5.0, 2.0, 0.0, "edge", "start")))
    data = render_dxfs(Fabrication("t", 1.0, (sheet,)))[0]
    assert data == render_dxfs(Fabrication("t", 1.0, (sheet,)))[0]
    msp = read(data).modelspace()
    (pl,) = msp.query("LWPOLYLINE")
    assert pl.closed and pl.get_points("xy") == [(10.0, 277.0), (30.0, 277.0), (30.0, 247.0)]
    a7, t12 = sorted(msp.query("TEXT"), key=lambda e: e.dxf.text)[::-1]
    assert (a7.dxf.text, tuple(a7.dxf.align_point)[:2], a7.dxf.height, a7.dxf.rotation) == ("A7", (40.0, 237.0), 2.5, 30.0)
    assert (a7.dxf.halign, a7.dxf.valign) == (1, 2)              # middle centre: the cap box centred
    assert (t12.dxf.halign, t12.dxf.valign, tuple(t12.dxf.align_point)[:2]) == (0, 2, (5.0, 292.0))


def test_fold_actions_pick_the_layer_tab_hinges_only_when_asked():
    sheet = tiny_sheet()
    hinge = Stroke(np.array([[10.0, 10.0], [20.0, 10.0]]), False, TAB_HINGE, edge=0)
    sheet = FabSheet(sheet.index, sheet.width, sheet.height, sheet.printable, sheet.templates, sheet.tabs,
                     sheet.strokes + (hinge,), sheet.fills, sheet.labels)

    def layers(folds):
        b = DxfBackend(folds)
        draw_dxf_sheet(sheet, b, RenderStyle())
        doc = read(b.finish())
        return Counter(e.dxf.layer for e in doc.modelspace()), doc

    got, _ = layers(DEFAULT_FOLDS)
    assert got == Counter({"CUT": 2, "SCORE-MOUNTAIN": 1, "SCORE-VALLEY": 1})    # flat and hinge skipped
    got, doc = layers({MOUNTAIN: "cut", VALLEY: "perforate", FLAT: "score", TAB_HINGE: "score"})
    assert got == Counter({"CUT": 3, "SCORE-VALLEY": 1, "SCORE-FLAT": 1, "TAB-HINGE": 1})
    # a perforated fold is one whole line in the DXF (the laser's power makes the score, not dashes)
    (valley,) = polylines(doc, sheet.height, {"SCORE-VALLEY"})
    assert np.allclose(valley[0], [[10, 10], [20, 20]])
    assert doc.layers.get("SCORE-FLAT").color == 6
    (h,) = polylines(doc, sheet.height, {"TAB-HINGE"})
    assert np.allclose(h[0], hinge.points) and not h[1]


def test_an_empty_sheet_is_a_valid_dxf():
    empty = FabSheet(0, 100.0, 50.0, (0.0, 0.0, 100.0, 50.0), (), (), (), (), ())
    doc = read(render_dxfs(Fabrication("e", 1.0, (empty,)))[0])
    assert len(doc.modelspace()) == 0 and set(LAYER_NAMES) <= {layer.dxf.name for layer in doc.layers}
    assert doc.header["$EXTMAX"][:2] == (100.0, 50.0)


def test_profile_key_and_print_profile(tmp_path, capsys):
    assert load_profile("a4-print").outputs.dxf is False
    assert load_profile("a4-print", ["outputs.dxf=true"]).outputs.dxf is True
    with pytest.raises(ConfigError, match="outputs.dxf"):
        load_profile("a4-print", ["outputs.dxf=maybe"])
    # without a device: the laser's default folds (mountain and valley scored, near-flat skipped)
    assert main(["fab", SPHERE, "--profile", "a4-print", "-o", str(tmp_path), *NO_PRINT]) == 0
    assert not list(tmp_path.glob("*.dxf"))
    assert main(["fab", SPHERE, "--profile", "a4-print", "--set", "outputs.dxf=true", "-o", str(tmp_path),
                 *NO_PRINT]) == 0
    assert "wrote " + str(tmp_path / "sphere56-sheet1.dxf") in capsys.readouterr().out
    profile = load_profile("a4-print")
    fab = fabricate(load_mesh(SPHERE), profile).fabrication
    assert job_folds(profile) == {MOUNTAIN: "score", VALLEY: "score"}
    for k, sheet in enumerate(fab.sheets):
        doc = ezdxf.readfile(str(tmp_path / f"sphere56-sheet{k + 1}.dxf"))
        n = Counter(e.dxf.layer for e in doc.modelspace().query("LWPOLYLINE"))
        assert n["SCORE-MOUNTAIN"] == sum(s.role == MOUNTAIN for s in sheet.strokes) > 0
        assert n["SCORE-VALLEY"] == sum(s.role == VALLEY for s in sheet.strokes)
        assert "SCORE-FLAT" not in n
        # every template's outline runs along the CUT layer, all the way round
        import shapely
        cut = shapely.union_all([shapely.LineString(np.vstack([p, p[:1]]) if c else p)
                                 for p, c in polylines(doc, sheet.height, {"CUT"})])
        for t in sheet.templates:
            ring = shapely.LineString(np.vstack([t.outline, t.outline[:1]]))
            assert ring.difference(cut.buffer(1e-3)).length < 1e-3


_DXF_OF_A_SHEET = """
import hashlib, sys
import numpy as np
from papertemplates.drawing import CUT, MOUNTAIN
from papertemplates.fabricate.model import Fabrication, FabSheet, Label, Stroke
from papertemplates.render.dxf import render_dxfs
sheet = FabSheet(0, 210.0, 297.0, (10.0, 10.0, 200.0, 287.0), (), (),
                 (Stroke(np.array([[10.0, 20.0], [30.0, 20.0], [30.0, 50.0]]), True, CUT),
                  Stroke(np.array([[10.0, 20.0], [30.0, 50.0]]), False, MOUNTAIN, angle=30.0)), (),
                 (Label("A7", 40.0, 60.0, 2.5, 30.0, "vertex"),))
sys.stdout.write(hashlib.sha256(render_dxfs(Fabrication("t", 1.0, (sheet,)))[0]).hexdigest())
"""


def test_dxf_bytes_do_not_depend_on_the_process():
    # ezdxf lists some CLASSES in the order of a set of names, that is of Python's per-process
    # string hashes: the writer fixes it, so the same sheet gives the same file in every run
    # (before the fix, hash seeds 1 and 4 gave different bytes for this sheet)
    import os
    import subprocess
    import sys

    root = str(Path(__file__).resolve().parents[1])
    digests = set()
    for seed in ("1", "4", "7"):
        env = dict(os.environ, PYTHONHASHSEED=seed, PYTHONPATH=root)
        r = subprocess.run([sys.executable, "-c", _DXF_OF_A_SHEET], capture_output=True, text=True, env=env,
                           cwd=root, check=True)
        digests.add(r.stdout)
    assert len(digests) == 1, digests
