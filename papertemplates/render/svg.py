"""The SVG writer: one SVG per sheet, in millimetres, with print / score / cut layers.

Each sheet's SVG has ``width="210mm" height="297mm" viewBox="0 0 210 297"`` (the
sheet's paper size), so one user unit is one millimetre, and three groups that
Inkscape shows as layers and Silhouette Studio / Cricut Design Space import as
groups:

* ``<g id="print">``: everything to print: the model's look (one embedded JPEG per
  sheet, or vector fills; first, so under everything), tab shading, labels,
  header, legend, registration marks;
* ``<g id="score">``: the fold lines (mountain, valley, near-flat), styled as on
  paper; score them, or print them with the print layer;
* ``<g id="cut">``: every cut line, solid, nothing else.

Pure: :func:`render_svgs` returns bytes, writes nothing.
"""

from __future__ import annotations

import base64
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from ..drawing import CUT, FOLD_ROLES, MOUNTAIN, VALLEY, Batches, FillStyle, LineStyle
from ..fabricate.model import Fabrication
from ..mesh import Mesh
from .frontend import draw_sheet, sheet_paints
from .headers import sheet_header, with_model_size
from .style import FONTS, RenderStyle
from .texture import SheetImage, SheetPaint

SVG_NS = "http://www.w3.org/2000/svg"
XLINK_NS = "http://www.w3.org/1999/xlink"
INKSCAPE_NS = "http://www.inkscape.org/namespaces/inkscape"
LAYERS = ("print", "score", "cut")       # bottom to top
#: fold roles a cut job works by default (plot.fold_actions of a device that scores)
SCORED = (MOUNTAIN, VALLEY)


def _num(v: float) -> str:
    s = f"{v:.3f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _rgb(rgb) -> str:
    return "#" + "".join(f"{int(round(max(0.0, min(1.0, c)) * 255)):02x}" for c in rgb)


def _d(points: np.ndarray, closed: bool) -> str:
    """Path data in mm to 0.001 mm (one format call: sheets hold many thousands of paths)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    d = ("M%.3f %.3f" + " L%.3f %.3f" * (len(p) - 1)) % tuple(p.reshape(-1).tolist())
    return d + " Z" if closed else d


def _stroke_attrs(ls: LineStyle) -> str:
    a = f'stroke="{_rgb(ls.rgb)}" stroke-width="{_num(ls.width)}" stroke-linejoin="{ls.join}"'
    if ls.dash:
        a += f' stroke-dasharray="{" ".join(_num(d) for d in ls.dash)}"'
    a += f' stroke-linecap="{ls.line_cap}"'
    return a


class SvgBackend(Batches):
    """Collects one page into three layers. One page per backend: a second begin_page is an error."""

    def __init__(self, style: RenderStyle, scored=SCORED):
        self.style = style
        # the layers hold what the cut job does: cuts, the folds it scores; every other line is print
        self._layer_of = {CUT: "cut", **{r: "score" for r in scored if r in FOLD_ROLES}}
        self._layers: dict[str, list[str]] = {name: [] for name in LAYERS}
        self._size: tuple[float, float] | None = None
        self._title = ""
        self._done = False

    def begin_page(self, width: float, height: float, title: str) -> None:
        if self._size is not None:
            raise ValueError("an SVG holds one page; use one SvgBackend per sheet")
        self._size = (width, height)
        self._title = title

    def polyline(self, points: np.ndarray, closed: bool, role: str, style: LineStyle) -> None:
        if not style.visible or len(points) < 2:
            return
        layer = self._layer_of.get(role, "print")
        self._layers[layer].append(
            f'<path class="{role}" d="{_d(points, closed)}" fill="none" {_stroke_attrs(style)}/>')

    def polygon(self, points: np.ndarray, role: str, fill: FillStyle, edge: LineStyle | None) -> None:
        if len(points) < 3:
            return
        stroke = edge if edge is not None and edge.visible else None
        if not fill.visible and stroke is None:
            return
        f = _rgb(fill.rgb) if fill.visible else "none"
        s = _stroke_attrs(stroke) if stroke else 'stroke="none"'
        self._layers["print"].append(f'<path class="{role}" d="{_d(points, True)}" fill="{f}" {s}/>')

    def image(self, image: SheetImage, role: str) -> None:
        """The sheet's raster layer: its JPEG embedded as a data URI, stretched over its box."""
        x0, y0, x1, y1 = image.box
        data = base64.b64encode(image.jpeg).decode("ascii")
        self._layers["print"].append(
            f'<image class="{role}" x="{_num(x0)}" y="{_num(y0)}" width="{_num(x1 - x0)}" '
            f'height="{_num(y1 - y0)}" preserveAspectRatio="none" '
            f'xlink:href="data:image/jpeg;base64,{data}"/>')

    def text(self, text: str, x: float, y: float, size: float, angle: float, role: str,
             anchor: str = "middle", halo: float = 0.0, halo_rgb=(1.0, 1.0, 1.0)) -> None:
        font_size = size / self.style.cap_ratio
        # baseline half a cap height below the centre, in the text's own (turned) frame
        t = f' transform="rotate({_num(-angle)} {_num(x)} {_num(y)})"' if angle else ""
        rgb = self.style.text_color(role)
        fill = f' fill="{_rgb(rgb)}"' if rgb != tuple(self.style.text_rgb) else ""
        if halo > 0:
            # stroke painted under the fill: an outline beyond the glyphs only
            fill += (f' stroke="{_rgb(halo_rgb)}" stroke-width="{_num(2 * halo)}" stroke-linejoin="round" '
                     'paint-order="stroke"')
        # font family, weight and colour are set once on the print layer and inherited
        self._layers["print"].append(
            f'<text class="{role}" x="{_num(x)}" y="{_num(y + size / 2)}" font-size="{_num(font_size)}"{fill} '
            f'text-anchor="{"middle" if anchor == "middle" else "start"}"{t}>{escape(text)}</text>')

    def end_page(self) -> None:
        if self._size is None:
            raise ValueError("end_page without begin_page")
        self._done = True

    def finish(self) -> bytes:
        if self._size is None:
            raise ValueError("nothing drawn")
        w, h = self._size
        out = [
            '<?xml version="1.0" encoding="UTF-8" standalone="no"?>',
            f'<svg xmlns="{SVG_NS}" xmlns:inkscape="{INKSCAPE_NS}" xmlns:xlink="{XLINK_NS}" version="1.1" '
            f'width="{_num(w)}mm" height="{_num(h)}mm" viewBox="0 0 {_num(w)} {_num(h)}">',
            f"<title>{escape(self._title)}</title>",
        ]
        _, family, weight = FONTS[self.style.font]
        text_attrs = (f' font-family={quoteattr(family)} font-weight="{weight}" '
                      f'fill="{_rgb(self.style.text_rgb)}"')
        for name in LAYERS:
            extra = text_attrs if name == "print" else ""
            out.append(f'<g id="{name}" inkscape:groupmode="layer" inkscape:label="{name}"{extra}>')
            out.extend(self._layers[name])
            out.append("</g>")
        out.append("</svg>")
        return ("\n".join(out) + "\n").encode("utf-8")


def render_svgs(fab: Fabrication, style: RenderStyle | None = None, *rest, scored=SCORED,
                paints: tuple[SheetPaint | None, ...] | None = None) -> list[bytes]:
    """One SVG document per sheet, in sheet order.

    scored : the fold roles the cut job scores (``plot.fold_actions``): their strokes go in the
      score layer, so the cut and score layers hold what the cutter does.
    paints : each sheet's look, as for :func:`~papertemplates.render.pdf.render_pdf` (None: computed)

    Also callable like :func:`render_pdf`, as ``render_svgs(fab, mesh_mm, style)``: the mesh
    then only gives the finished size for the header.
    """
    if isinstance(style, Mesh):
        fab = with_model_size(fab, style)
        style = rest[0] if rest else None
    style = style if style is not None else RenderStyle()
    if paints is None:
        paints = sheet_paints(fab, style)
    out = []
    for k, sheet in enumerate(fab.sheets):
        backend = SvgBackend(style, scored)
        draw_sheet(sheet, backend, style, sheet_header(fab, k), paints[k])
        out.append(backend.finish())
    return out


__all__ = ["SvgBackend", "render_svgs", "LAYERS", "SCORED"]
