"""The PDF writer: a reportlab canvas backend, vector output, real (extractable) text.

:func:`render_pdf` gives the whole document: one page per sheet, in the sheet's
paper size, then the assembly pages. Pure: returns bytes, writes nothing. The
output is byte-for-byte reproducible for the same input. The catalog's
ViewerPreferences ask for ``/PrintScaling /None`` (print at 100 %).
"""

from __future__ import annotations

import io
import math
from contextlib import contextmanager
from functools import lru_cache

import numpy as np
from reportlab import rl_config
from reportlab.lib.units import mm
from reportlab.pdfgen.canvas import Canvas

from ..drawing import FillStyle, LineStyle
from ..fabricate.model import Fabrication
from ..mesh import Mesh
from .assembly import draw_assembly
from .frontend import draw_sheet, sheet_paints
from .headers import sheet_header, with_model_size
from .style import RenderStyle
from .texture import SheetImage, SheetPaint

#: PDF line cap and join codes
_CAPS = {"butt": 0, "round": 1, "square": 2}
_JOINS = {"miter": 0, "round": 1, "bevel": 2}


@lru_cache(maxsize=65536)
def _pdf_string(text: str) -> str:
    """`text` as a PDF literal string in the standard fonts' WinAnsi encoding."""
    raw = text.encode("cp1252", "replace")
    out = []
    for byte in raw:
        ch = chr(byte)
        if ch in "()\\":
            out.append("\\" + ch)
        elif 32 <= byte < 127:
            out.append(ch)
        else:
            out.append(f"\\{byte:03o}")
    return "(" + "".join(out) + ")"


def _path_ops(xy: np.ndarray) -> str:
    """'x y m x y l ...' for (n, 2) points in pt (one format call: paths are many)."""
    flat = xy.reshape(-1).tolist()
    return ("%.2f %.2f m " + "%.2f %.2f l " * (len(xy) - 1)) % tuple(flat)


class PdfBackend:
    """Draws on a reportlab canvas. Page coordinates in mm, y down; the flip to PDF's y-up is here.

    Content operators are written directly (reportlab's per-number formatting would
    dominate on sheets with tens of thousands of labels); runs of text calls are
    gathered into one text object, which keeps the drawing order.
    """

    def __init__(self, style: RenderStyle, title: str = "", author: str = "papertemplates"):
        self.style = style
        self._buf = io.BytesIO()
        # invariant: no timestamps or random ids, so equal input gives equal bytes
        self._canvas = Canvas(self._buf, invariant=1, pageCompression=1)
        self._canvas.setTitle(title)
        self._canvas.setAuthor(author)
        self._canvas.setCreator("papertemplates")
        # the sheets must print at 100 %: a viewer's default "fit to page" shrinks them to ~97 %
        self._canvas.setViewerPreference("PrintScaling", "None")
        self._height = 0.0
        self._open = False
        self._pages = 0
        # last (width, rgb, dash, cap, join) set on this page
        self._stroke_state: tuple | None = None
        self._fill_state = None
        self._text_ops: list[str] = []
        self._font_ref = ""

    # ---- helpers
    def _xy(self, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return p * (mm, -mm) + (0.0, self._height * mm)

    def _emit(self, ops: str) -> None:
        self._flush_text()
        self._canvas.addLiteral(ops)

    def _stroke_ops(self, ls: LineStyle) -> str:
        state = (ls.width, ls.rgb, ls.dash, ls.line_cap, ls.join)
        if state == self._stroke_state:        # thousands of fold lines share a style
            return ""
        self._stroke_state = state
        r, g, b = ls.rgb
        dash = " ".join(f"{d * mm:.3f}" for d in ls.dash)
        cap = _CAPS.get(ls.line_cap, 1)
        join = _JOINS.get(ls.join, 1)
        return f"{r:.3f} {g:.3f} {b:.3f} RG {ls.width * mm:.3f} w {cap} J {join} j [{dash}] 0 d "

    def _fill_ops(self, rgb) -> str:
        if rgb == self._fill_state:
            return ""
        self._fill_state = rgb
        return "%.3f %.3f %.3f rg " % tuple(rgb)

    def _flush_text(self) -> None:
        if self._text_ops:
            fill = "%.3f %.3f %.3f rg " % tuple(self.style.text_rgb)
            self._canvas.addLiteral("q " + fill + "\n".join(self._text_ops) + "\nQ")
            self._text_ops = []
            self._text_size = None

    # ---- Backend protocol
    def begin_page(self, width: float, height: float, title: str) -> None:
        if self._open:
            raise ValueError("begin_page called twice without end_page")
        c = self._canvas
        c.setPageSize((width * mm, height * mm))
        # registers the font with the document and puts it into the page resources
        c.setFont(self.style.font, 10)
        self._font_ref = c._doc.getInternalFontName(self.style.font)
        self._height = height
        self._open = True
        self._stroke_state = self._fill_state = None
        self._text_size = None

    def polyline(self, points: np.ndarray, closed: bool, role: str, style: LineStyle) -> None:
        if not style.visible or len(points) < 2:
            return
        self._emit(self._stroke_ops(style) + _path_ops(self._xy(points)) + ("s" if closed else "S"))

    def polygon(self, points: np.ndarray, role: str, fill: FillStyle, edge: LineStyle | None) -> None:
        if len(points) < 3:
            return
        stroke = edge if edge is not None and edge.visible else None
        if not fill.visible and stroke is None:
            return
        ops = (self._fill_ops(fill.rgb) if fill.visible else "") + (self._stroke_ops(stroke) if stroke else "")
        paint = "b" if (fill.visible and stroke) else ("f" if fill.visible else "s")
        self._emit(ops + _path_ops(self._xy(points)) + "h " + paint)

    def image(self, image: SheetImage, role: str) -> None:
        """The sheet's raster layer, embedded as its JPEG (DCTDecode, no re-encoding)."""
        from reportlab.lib.utils import ImageReader

        self._flush_text()
        x0, y0, x1, y1 = image.box
        c = self._canvas
        # drawImage changes no state we track, but keep it in its own q/Q all the same
        c.saveState()
        c.drawImage(ImageReader(io.BytesIO(image.jpeg)), x0 * mm, (self._height - y1) * mm,
                    (x1 - x0) * mm, (y1 - y0) * mm)
        c.restoreState()

    def text(self, text: str, x: float, y: float, size: float, angle: float, role: str,
             anchor: str = "middle", halo: float = 0.0, halo_rgb=(1.0, 1.0, 1.0)) -> None:
        font_size = size / self.style.cap_ratio * mm
        dx = -self.style.text_width(text, size) * mm / 2 if anchor == "middle" else 0.0
        dy = -size * mm / 2                      # baseline half a cap height below the centre
        a = math.radians(angle)
        c, s = math.cos(a), math.sin(a)
        tx = x * mm + dx * c - dy * s
        ty = (self._height - y) * mm + dx * s + dy * c
        if font_size != self._text_size:
            self._text_ops.append(f"{self._font_ref} {font_size:.3f} Tf")
            self._text_size = font_size
        # one text object per label: text extractors then keep labels apart
        op = "BT %.4f %.4f %.4f %.4f %.2f %.2f Tm %s Tj ET" % (c, s, -s, c, tx, ty, _pdf_string(text))
        rgb = self.style.text_color(role)
        if rgb != tuple(self.style.text_rgb):
            op = ("%.3f %.3f %.3f rg " % tuple(rgb)) + op + (" %.3f %.3f %.3f rg" % tuple(self.style.text_rgb))
        if halo > 0:
            # the outline first (render mode 1: stroke only, centred on the glyph edges), then the glyphs
            outline = "BT 1 Tr %.4f %.4f %.4f %.4f %.2f %.2f Tm %s Tj ET" % (c, s, -s, c, tx, ty, _pdf_string(text))
            op = ("q %.3f %.3f %.3f RG %.3f w 1 j 1 J [] 0 d " % (*halo_rgb, 2 * halo * mm)) + outline + " Q " + op
        self._text_ops.append(op)

    def triangles(self, tri: np.ndarray, rgb: np.ndarray, role: str) -> None:
        """Many filled triangles, drawn in the order given, each filled and edged in its own colour
        (the edge closes the hairline cracks viewers show between abutting fills).

        One batch: the overview drawings' thousands of faces.

        tri : (m, 3, 2) float64 mm; rgb : (m, 3) float64 in [0, 1]
        """
        tri = np.asarray(tri, dtype=np.float64)
        if len(tri) == 0:
            return
        xy = self._xy(tri.reshape(-1, 2)).reshape(-1, 6)
        col = np.clip(np.asarray(rgb, dtype=np.float64), 0.0, 1.0)
        rows = np.column_stack([col, col, xy]).tolist()
        fmt = "%.3f %.3f %.3f rg %.3f %.3f %.3f RG %.2f %.2f m %.2f %.2f l %.2f %.2f l b"
        body = "\n".join(fmt % tuple(r) for r in rows)
        self._emit(f"q [] 0 d 1 j {0.05 * mm:.3f} w\n{body}\nQ")

    def segments(self, seg: np.ndarray, role: str, style: LineStyle) -> None:
        """Many straight segments in one style, in one batch. seg : (m, 2, 2) float64 mm"""
        seg = np.asarray(seg, dtype=np.float64)
        if len(seg) == 0 or not style.visible:
            return
        xy = self._xy(seg.reshape(-1, 2)).reshape(-1, 4).tolist()
        body = "\n".join("%.2f %.2f m %.2f %.2f l" % tuple(r) for r in xy)
        r, g, b = style.rgb
        dash = " ".join(f"{d * mm:.3f}" for d in style.dash)
        self._emit(f"q {r:.3f} {g:.3f} {b:.3f} RG {style.width * mm:.3f} w 1 J 1 j [{dash}] 0 d\n"
                   f"{body}\nS\nQ")

    def end_page(self) -> None:
        if not self._open:
            raise ValueError("end_page without begin_page")
        self._flush_text()
        self._canvas.showPage()
        self._open = False
        self._pages += 1

    def finish(self) -> bytes:
        if self._open:
            self.end_page()
        self._canvas.save()
        return self._buf.getvalue()


def render_pdf(fab: Fabrication, mesh_mm: Mesh, style: RenderStyle | None = None,
               paints: tuple[SheetPaint | None, ...] | None = None) -> bytes:
    """The PDF: every sheet, then the assembly pages.

    Parameters
    ----------
    fab : the fabricated model
    mesh_mm : the mesh, already scaled to millimetres (for the overview drawing)
    style : None for the defaults
    paints : each sheet's look (:func:`~papertemplates.render.frontend.sheet_paints`), when the
      caller has it already (the SVGs share it); None computes it
    """
    style = style if style is not None else RenderStyle()
    fab = with_model_size(fab, mesh_mm)
    if paints is None:
        paints = sheet_paints(fab, style)
    with _binary_streams():
        backend = PdfBackend(style, title=f"{fab.model_name}: paper templates")
        for k, sheet in enumerate(fab.sheets):
            draw_sheet(sheet, backend, style, sheet_header(fab, k), paints[k])
        draw_assembly(fab, mesh_mm, backend, style)
        return backend.finish()


@contextmanager
def _binary_streams():
    """Compressed streams without the ASCII85 layer: pure-Python ASCII85 costs seconds on big
    models and makes the file 25 % larger. Restored afterwards (it is a reportlab-wide setting)."""
    old = rl_config.useA85
    rl_config.useA85 = 0
    try:
        yield
    finally:
        rl_config.useA85 = old


__all__ = ["PdfBackend", "render_pdf"]
