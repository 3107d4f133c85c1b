"""The PDF writer, read back with pypdf; the shared front end; the assembly pages; the style."""

from __future__ import annotations

import os

import numpy as np
import pytest
from shapely.geometry import Polygon, box

import fab_fixture as ff
from papertemplates.drawing import CUT, FACE, FLAT, LINE, MOUNTAIN, TAB, VALLEY
from papertemplates.errors import ConfigError
from papertemplates.fabricate.model import Fabrication, FabSheet, FabTemplate, Label, Stroke
from papertemplates.render import RenderStyle, draw_sheet, render_pdf
from papertemplates.render.assembly import draw_assembly
from papertemplates.render.frontend import FLAT_LEGEND, LEGEND, place_block, place_blocks
from papertemplates.render.headers import sheet_header
from render_helpers import RecordingBackend, pdf_page_texts, pdf_reader

A4_PT = (595.28, 841.89)


@pytest.fixture(scope="module")
def sphere():
    """The shared sphere at 150 mm: several templates over several sheets."""
    return ff.sphere(150.0)


@pytest.fixture(scope="module")
def sphere_pdf(sphere):
    fab, mesh_mm = sphere
    return render_pdf(fab, mesh_mm, RenderStyle())


def _assembly_pages(fab, mesh_mm):
    rec = RecordingBackend()
    return draw_assembly(fab, mesh_mm, rec, RenderStyle())


def test_pages_are_a4_and_counted(sphere, sphere_pdf):
    fab, mesh_mm = sphere
    assert len(fab.sheets) >= 2
    reader = pdf_reader(sphere_pdf)
    n_assembly = _assembly_pages(fab, mesh_mm)
    assert n_assembly >= 1
    assert len(reader.pages) == len(fab.sheets) + n_assembly
    for page in reader.pages:
        w, h = float(page.mediabox.width), float(page.mediabox.height)
        assert abs(w - A4_PT[0]) < 0.5 and abs(h - A4_PT[1]) < 0.5


def test_each_sheet_page_holds_its_labels_and_header(sphere, sphere_pdf):
    fab, mesh_mm = sphere
    texts = pdf_page_texts(sphere_pdf)
    for k, sheet in enumerate(fab.sheets):
        shown = set(texts[k])
        faces = np.concatenate([t.faces for t in sheet.templates])
        hex_labels = {f"{v:x}" for v in np.unique(mesh_mm.faces[faces])}
        assert hex_labels <= shown, hex_labels - shown
        seam_ids = {str(t.seam) for t in sheet.tabs}
        seam_ids |= {lab.text for lab in sheet.labels if lab.role == "edge"}
        assert seam_ids and seam_ids <= shown, seam_ids - shown
        header = sheet_header(fab, k)
        assert header in shown
        assert f"sheet {k + 1} of {len(fab.sheets)}" in header and fab.model_name in header
        for words in ("cut", "mountain fold (ridge up)", "valley fold (ridge down)", "glue tab"):
            assert words in shown


def test_assembly_pages_list_build_order(sphere, sphere_pdf):
    fab, mesh_mm = sphere
    texts = pdf_page_texts(sphere_pdf)[len(fab.sheets):]
    everything = [t for page in texts for t in page]
    assert f"How to build {fab.model_name}" in everything
    assert "start here" in everything
    templates = [t for s in fab.sheets for t in s.templates]
    for t in templates:
        for onto, seams in t.attaches_to:
            joined = " ".join(everything)
            for s in seams:
                assert str(s) in joined
    # every template number appears on the overview page (views) and in the table
    first = texts[0]
    for t in templates:
        assert first.count(str(t.index + 1)) >= 2


def test_pdf_is_vector_and_reproducible(sphere, sphere_pdf):
    fab, mesh_mm = sphere
    assert render_pdf(fab, mesh_mm, RenderStyle()) == sphere_pdf
    reader = pdf_reader(sphere_pdf)
    assert "/XObject" not in str(reader.pages[0].get("/Resources", {}))   # no embedded images


def test_front_end_z_order_and_ambiguous_underline(sphere):
    fab, _ = sphere
    sheet = fab.sheets[0]
    rec = RecordingBackend()
    draw_sheet(sheet, rec, RenderStyle(), "header line")
    kinds = []
    for c in rec.calls:
        if c[0] == "polygon" and c[2] == TAB:
            kinds.append(0)
        elif c[0] == "polyline" and c[3] in (FLAT, VALLEY, MOUNTAIN):
            kinds.append(1)
        elif c[0] == "polyline" and c[3] == CUT:
            kinds.append(2)
        elif c[0] == "text" and c[6] in ("vertex", "edge", "template"):
            kinds.append(3)
    assert kinds == sorted(kinds) and set(kinds) == {0, 1, 2, 3}
    n_cut = sum(1 for s in sheet.strokes if s.role == CUT)
    assert sum(1 for c in rec.calls if c[0] == "polyline" and c[3] == CUT) == n_cut
    # an id that reads the same upside down gets an underline
    lab = Label("69", 50.0, 50.0, 2.0, 0.0, "edge", ambiguous=True)
    bare = FabSheet(0, 210, 297, (10, 10, 200, 287), (), (), (), (), (lab,))
    rec = RecordingBackend()
    draw_sheet(bare, rec, RenderStyle(), "")
    under = [c for c in rec.calls if c[0] == "polyline" and c[3] == LINE and len(c[1]) == 2
             and abs(c[1][0, 1] - c[1][1, 1]) < 1e-9 and 50 < c[1][0, 1] < 52.5]
    assert len(under) == 1


def test_header_and_legend_never_cover_a_template(sphere):
    fab, _ = sphere
    style = RenderStyle()
    for k, sheet in enumerate(fab.sheets):
        b = place_block(sheet, style, sheet_header(fab, k), [(CUT, "cut"), (None, "glue tab")])
        rect = box(b.x, b.y, b.x + b.width, b.y + b.height)
        assert 0 <= b.x and b.x + b.width <= sheet.width and 0 <= b.y and b.y + b.height <= sheet.height
        for t in sheet.templates:
            for tri in t.points:
                assert rect.intersection(Polygon(tri)).area < 1e-9
        for tab in sheet.tabs:
            assert rect.intersection(Polygon(tab.polygon)).area < 1e-9


def test_full_sheet_puts_header_in_the_margin_band():
    # a template covering the whole printable area leaves only the margins
    pts = np.array([[[10, 10], [200, 10], [200, 287]], [[10, 10], [200, 287], [10, 287]]], dtype=float)
    outline = np.array([[10, 10], [200, 10], [200, 287], [10, 287]], dtype=float)
    t = FabTemplate(0, np.array([0, 1]), pts, outline)
    sheet = FabSheet(0, 210, 297, (10, 10, 200, 287), (t,), (), (Stroke(outline, True, CUT),), (), ())
    b = place_block(sheet, RenderStyle(), "cube · sheet 1 of 1", [(CUT, "cut")])
    assert b.y + b.height <= 10 + 1e-9 or b.y >= 287 - 1e-9
    assert b.y >= 3.0 - 1e-9 and b.y + b.height <= 297 - 3.0 + 1e-9
    # the whole legend is too long for one band: header and legend go apart
    header = "a-model-with-a-long-name · scale 12.5 mm per model unit · about 150 x 150 x 150 mm · sheet 12 of 12"
    blocks = place_blocks(sheet, RenderStyle(), header, list(LEGEND) + [FLAT_LEGEND])
    assert len(blocks) == 2
    rects = [box(b.x, b.y, b.x + b.width, b.y + b.height) for b in blocks]
    assert rects[0].intersection(rects[1]).area == 0
    for b in blocks:
        assert b.y + b.height <= 10 + 1e-9 or b.y >= 287 - 1e-9
        assert 3.0 - 1e-9 <= b.x and b.x + b.width <= 210 - 3.0 + 1e-9
        assert b.scale >= 0.85


def test_long_build_order_spans_pages():
    sphere_mesh = ff.scaled(ff.load_mesh(os.path.join(os.path.dirname(__file__), "data", "sphere56.obj")), 100)[0]
    templates = []
    for f in range(sphere_mesh.n_faces):
        attaches = () if f == 0 else ((f - 1, tuple(range(100 + 30 * f, 100 + 30 * f + 30))),)
        templates.append(FabTemplate(f, np.array([f]), np.zeros((1, 3, 2)), np.zeros((3, 2)), attaches))
    sheet = FabSheet(0, 210, 297, (10, 10, 200, 287), tuple(templates), (), (), (), ())
    fab = Fabrication("sphere56", 50.0, (sheet,), tabless=(131, 162))
    data = render_pdf(fab, sphere_mesh, RenderStyle())
    texts = pdf_page_texts(data)
    assert len(texts) >= 3
    n = len(texts) - 1
    assert any(f"page {n} of {n}" in t for t in texts[-1])
    joined = " ".join(t for page in texts for t in page)
    assert "131*" in joined and "no tab" in joined


def test_render_style_from_mapping():
    s = RenderStyle.from_mapping({
        "font": "Times-Roman", "header": False,
        "lines": {"cut": {"width": "0.5mm", "color": "#ff0000"}, "flat": {"visible": False},
                  "valley": {"dash": ["2mm", "0.04in"]}},
        "fills": {"tab": {"color": [0.9, 0.8, 0.7]}},
    }, "profiles/x.yaml: render")
    assert s.font == "Times-Roman" and s.header is False and s.legend is True
    assert s.line(CUT).width == pytest.approx(0.5) and s.line(CUT).rgb == (1.0, 0.0, 0.0)
    assert s.line(FLAT).visible is False
    assert s.line(VALLEY).dash == pytest.approx((2.0, 1.016))
    assert s.fill(TAB).rgb == (0.9, 0.8, 0.7)
    assert s.fill(FACE) == RenderStyle().fill(FACE)
    assert RenderStyle.from_mapping(None, "x") == RenderStyle()


@pytest.mark.parametrize("bad, words", [
    ({"colour": "red"}, "render.colour: unknown key"),
    ({"lines": {"fold": {}}}, "render.lines.fold: unknown key"),
    ({"lines": {"cut": {"wdth": 1}}}, "render.lines.cut.wdth: unknown key (did you mean 'width'?)"),
    ({"lines": {"cut": {"width": -1}}}, "render.lines.cut.width"),
    ({"lines": {"cut": {"width": "3 parsecs"}}}, "render.lines.cut.width"),
    ({"lines": {"valley": {"dash": "2mm"}}}, "render.lines.valley.dash"),
    ({"fills": {"tab": {"color": "teal-ish"}}}, "render.fills.tab.color"),
    ({"font": "Comic Sans"}, "render.font"),
    ({"header": "yes"}, "render.header"),
    ([1, 2], "render"),
])
def test_render_style_errors_name_file_and_key(bad, words):
    with pytest.raises(ConfigError) as err:
        RenderStyle.from_mapping(bad, "profiles/x.yaml: render")
    msg = str(err.value)
    assert msg.startswith("profiles/x.yaml: render") and words in msg and "\n" not in msg


def test_tabs_without_fills_are_shaded_and_own_header_is_kept():
    tri = np.array([[[50, 50], [90, 50], [70, 80]]], dtype=float)
    outline = np.array([[50, 50], [90, 50], [70, 80]], dtype=float)
    tab = ff.Tab(7, 0, 0, np.array([[50, 50], [90, 50], [85, 45], [55, 45]], dtype=float))
    t = FabTemplate(0, np.array([0]), tri, outline)
    own = Label("my own header", 100, 20, 2.5, 0.0, "header")
    sheet = FabSheet(0, 210, 297, (10, 10, 200, 287), (t,), (tab,), (Stroke(outline, True, CUT),), (), (own,))
    rec = RecordingBackend()
    draw_sheet(sheet, rec, RenderStyle(), "generated header")
    assert [c for c in rec.calls if c[0] == "polygon" and c[2] == TAB]
    texts = [c[1] for c in rec.calls if c[0] == "text"]
    assert "my own header" in texts and "generated header" not in texts
    assert "glue tab" in texts                      # the legend is still drawn


def test_pdf_text_escapes_and_encodes():
    sheet = FabSheet(0, 210, 297, (10, 10, 200, 287), (), (), (), (),
                     (Label("a (b) \\ c", 50, 50, 2.0, 30.0, "note"), Label("5\u00b0 \u00e9", 50, 80, 2.0, 0.0, "note")))
    fab = Fabrication("odd (name)", 1.0, (sheet,))
    mesh_mm = ff.scaled(ff.cube_mesh(), 50)[0]
    data = render_pdf(fab, mesh_mm, RenderStyle(font="Courier"))
    shown = pdf_page_texts(data)[0]
    assert "a (b) \\ c" in shown and "5\u00b0 \u00e9" in shown
    assert any("odd (name)" in t for t in shown)


def test_style_from_profile_reads_fold_style_names(tmp_path):
    from papertemplates.config import load_profile
    from papertemplates.render.style import style_from_profile

    p = tmp_path / "p.yaml"
    p.write_text("folds: {mountain: dashed, valley: dotted, flat: hidden}\n")
    s = style_from_profile(load_profile(str(p)))
    assert s.line(MOUNTAIN).dash == (3.0, 1.5) and s.line(MOUNTAIN).rgb == RenderStyle().line(MOUNTAIN).rgb
    assert s.line(VALLEY).dash == (0.6, 1.0)
    assert s.line(FLAT).visible is False
    # a line the render section styles explicitly wins over its fold style name
    p.write_text("folds: {mountain: dashed, valley: dotted, flat: hidden}\n"
                 "render: {lines: {flat: {width: 0.2mm}}}\n")
    s = style_from_profile(load_profile(str(p)))
    assert s.line(FLAT).visible is True and s.line(FLAT).width == pytest.approx(0.2)
    p.write_text("folds: {valley: wavy}\n")
    with pytest.raises(ConfigError, match="p.yaml: folds.valley: expected one of dashed"):
        load_profile(str(p))
    # the profile's print: section reaches the style
    p.write_text("print: {dpi: 150}\n")
    assert style_from_profile(load_profile(str(p))).printing.dpi == 150.0


def test_writers_accept_default_style_and_mesh_argument(sphere):
    from papertemplates.render import render_svgs

    fab, mesh_mm = sphere
    bare = Fabrication(fab.model_name, fab.scale, fab.sheets)            # no size given
    assert pdf_page_texts(render_pdf(bare, mesh_mm, None))[0]
    plain = render_svgs(bare, None)
    sized = render_svgs(bare, mesh_mm, RenderStyle())
    assert len(plain) == len(sized) == len(fab.sheets)
    assert b"about 150 x 150 x 150 mm" in sized[0] and b"about" not in plain[0]


def test_overview_honours_the_up_axis():
    # a box tall along z: with up = z the front view is taller than wide
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 4)], dtype=float)
    f = ff.cube_mesh().faces
    mesh_mm = ff.mesh_from_arrays(v * 20, f, name="post")
    t = FabTemplate(0, np.arange(12), np.zeros((12, 3, 2)), np.zeros((3, 2)))
    sheet = FabSheet(0, 210, 297, (10, 10, 200, 287), (t,), (), (), (), ())
    for up, tall in (("z", True), ("y", False)):
        rec = RecordingBackend()
        draw_assembly(Fabrication("post", 20.0, (sheet,), up=up), mesh_mm, rec, RenderStyle())
        faces = [c[1] for c in rec.calls if c[0] == "polygon" and c[2] == FACE and len(c[1]) == 3]
        front = np.concatenate(faces[: len(faces) // 6 or 1])
        w, h = np.ptp(front, axis=0)
        assert (h > 1.5 * w) == tall


def test_raster_helpers():
    from papertemplates.render.raster import box_cells, fans, segment_cells, triangle_cells

    tri = np.array([[[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]], [[7.2, 7.2], [7.3, 7.2], [7.2, 7.3]]])
    t, iy, ix, *_ = triangle_cells(tri, (10, 10))
    big = set(zip(iy[t == 0].tolist(), ix[t == 0].tolist()))
    assert (0, 0) in big and (3, 0) in big and (0, 3) in big and (3, 3) not in big
    assert (7, 7) in set(zip(iy[t == 1].tolist(), ix[t == 1].tolist()))    # tiny, not lost
    t, iy, ix, *_ = triangle_cells(tri, (10, 10), centres_only=True)
    assert 1 not in set(t.tolist())
    iy, ix = box_cells(np.array([[1, 2]]), np.array([[2, 4]]), (10, 10))
    assert sorted(zip(iy.tolist(), ix.tolist())) == [(y, x) for y in (2, 3, 4) for x in (1, 2)]
    iy, ix = segment_cells(np.array([[[0.5, 0.5], [5.5, 0.5]]]), (10, 10))
    assert set(ix.tolist()) == {0, 1, 2, 3, 4, 5} and set(iy.tolist()) == {0}
    quads = fans([np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)])
    assert quads.shape == (2, 3, 2)


def test_pages_take_the_sheet_paper_size():
    letter = FabSheet(0, 215.9, 279.4, (10, 10, 205.9, 269.4), (), (), (), (), ())
    a3 = FabSheet(1, 297.0, 420.0, (10, 10, 287, 410), (), (), (), (), ())
    fab = Fabrication("sizes", 1.0, (letter, a3))
    reader = pdf_reader(render_pdf(fab, ff.scaled(ff.cube_mesh(), 50)[0]))
    sizes = [(round(float(p.mediabox.width), 1), round(float(p.mediabox.height), 1)) for p in reader.pages]
    assert sizes[0] == (612.0, 792.0) and sizes[1] == (841.9, 1190.6)
    assert all(s == (612.0, 792.0) for s in sizes[2:])          # assembly pages: the first sheet's paper
