"""The one front end shared by the PDF and SVG writers: a FabSheet -> Backend calls.

Z-order, bottom to top: the model's look (one raster image, or vector fills; see
render/texture.py), fills (tab shading), near-flat folds, valley and mountain
folds, cuts, registration marks, other lines, labels (with a thin halo on a
painted sheet), then the header and the legend. The header and legend go where the sheet has free room: first inside the
printable area clear of everything on the sheet, else in a margin band, so they
never cover a template.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
from scipy.ndimage import binary_dilation

from ..drawing import (CUT, FACE, FLAT, FOLD_ROLES, LINE, MARK, MOUNTAIN, TAB, TAB_HINGE, VALLEY, Backend,
                       FillStyle, LineStyle)
from ..fabricate.model import Fabrication, FabSheet, Label
from .raster import box_cells, fans, segment_cells, triangle_cells
from .style import RenderStyle
from .texture import SheetImage, SheetPaint, sheet_paint

#: mm the halo reaches beyond a label's glyphs on a painted sheet
HALO = 0.25


class ImageBackend(Backend, Protocol):
    """A print writer that can also draw a painted sheet (PDF, SVG): its raster layer, and
    labels with a halo."""

    def image(self, image: SheetImage, role: str) -> None:
        """Place `image` (its rgb (h, w, 3) uint8 / jpeg) over its box (x0, y0, x1, y1) mm."""

    def text(self, text: str, x: float, y: float, size: float, angle: float, role: str,
             anchor: str = "middle", halo: float = 0.0,
             halo_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> None:
        """As Backend.text; halo > 0: first an outline `halo` mm wide around the glyphs in halo_rgb."""


def sheet_paints(fab: Fabrication, style: RenderStyle) -> tuple[SheetPaint | None, ...]:
    """The paint layer of every sheet (None where nothing but lines is printed).

    Computed once and given to both the PDF and the SVG writer.
    """
    if fab.paint is None or not style.printing.texture:
        return tuple(None for _ in fab.sheets)
    tab_rgb = style.fill(TAB).rgb
    return tuple(sheet_paint(sheet, fab.paint, style.printing, tab_rgb) for sheet in fab.sheets)

#: stroke roles in drawing order
STROKE_ORDER = {FLAT: 0, TAB_HINGE: 1, VALLEY: 2, MOUNTAIN: 3, CUT: 4, MARK: 5, LINE: 6}

#: legend entries: (stroke role or None for the tab sample, words)
LEGEND = (
    (CUT, "cut"),
    (MOUNTAIN, "mountain fold (ridge up)"),
    (VALLEY, "valley fold (ridge down)"),
    (None, "glue tab"),
    ("scale", "20 mm (print at 100 %)"),
)
FLAT_LEGEND = (FLAT, "nearly flat, no crease")
HINGE_LEGEND = (TAB_HINGE, "tab fold: fold the tab under, never cut")
#: entries shown when the sheet has such labels or marks (samples drawn as text, never cut)
VERTEX_LEGEND = ("sample-vertex", "corner number (hex): equal numbers meet")
EDGE_LEGEND = ("sample-edge", "blue number: seam id, glue to the same id")
TEMPLATE_LEGEND = ("sample-template", "green number: template, glue in this order")
AMBIGUOUS_LEGEND = ("sample-ambiguous", "underline marks the bottom (6 / 9)")
MARKS_LEGEND = ("sample-marks", "cutter marks: keep clean, square at top left")

HEADER_CAP = 2.5        # mm cap height of the header line
LEGEND_CAP = 2.0        # mm cap height of legend words (the readable minimum)
SAMPLE = 9.0            # mm length of a legend line sample
SCALE_BAR = 20.0        # mm, a ruler to check the print scale (never scaled down)
PAD = 0.8               # mm padding inside the header/legend block
CLEARANCE = 1.0         # mm kept free around the block
CELL = 1.0              # mm raster cell for the free-room search
PRINTER_EDGE = 3.0      # mm at the paper's edge most printers cannot reach


def draw_sheet(sheet: FabSheet, backend: ImageBackend, style: RenderStyle, header: str,
               paint: SheetPaint | None = None) -> None:
    """Draw one sheet as one page of `backend`.

    Parameters
    ----------
    sheet : the fabricated sheet (mm, origin top-left, y down)
    header : the header line, e.g. 'sphere56 · 1 unit = 60 mm · sheet 1 of 3'; the
      header and legend are left out when the style turns them off, or when the
      sheet already carries labels with role 'header' / 'legend'.
    paint : the sheet's look under the lines (:func:`sheet_paints`)
    """
    backend.begin_page(sheet.width, sheet.height, header)
    if paint is not None:
        draw_paint(backend, paint)
    tabs_painted = paint is not None and paint.covers_tabs
    has_tab_fill = any(f.role == TAB for f in sheet.fills)
    for f in sheet.fills:
        fs = style.fill(f.role)
        if fs.visible and not (tabs_painted and f.role == TAB):
            backend.polygon(np.asarray(f.points, dtype=np.float64), f.role, fs, None)
    if not has_tab_fill and not tabs_painted:  # tabs given only as Tab records: shade them here
        fs = style.fill(TAB)
        if fs.visible:
            for t in sheet.tabs:
                backend.polygon(np.asarray(t.polygon, dtype=np.float64), TAB, fs, None)
    mark_style = _mark_style(sheet, style)
    line_rgb = style.printing.line_color if paint is not None else None
    for s in sorted(sheet.strokes, key=lambda s: STROKE_ORDER.get(s.role, len(STROKE_ORDER))):
        ls = mark_style if s.role == MARK else style.line(s.role)
        if line_rgb is not None and (s.role == CUT or s.role in FOLD_ROLES):
            ls = replace(ls, rgb=line_rgb)     # the profile's line colour on a painted sheet
        if ls.visible:
            backend.polyline(np.asarray(s.points, dtype=np.float64), s.closed, s.role, ls)
    if sheet.origin is not None:
        draw_origin_mark(backend, style, origin_mark(sheet, style))
    halo = HALO if paint is not None and style.printing.halo else 0.0
    for lab in sheet.labels:
        if halo > 0:
            draw_label_with_halo(backend, style, lab, halo)
        else:
            draw_label(backend, style, lab)
    roles = {lab.role for lab in sheet.labels}
    want_header = style.header and bool(header) and "header" not in roles
    want_legend = style.legend and "legend" not in roles
    if want_header or want_legend:
        legend = list(LEGEND)
        if style.line(FLAT).visible and any(s.role == FLAT for s in sheet.strokes):
            legend.append(FLAT_LEGEND)
        if style.line(TAB_HINGE).visible and any(s.role == TAB_HINGE for s in sheet.strokes):
            legend.insert(legend.index((None, "glue tab")) + 1, HINGE_LEGEND)
        if any(lab.role == "vertex" for lab in sheet.labels):
            legend.append(VERTEX_LEGEND)
        if any(lab.role == "edge" for lab in sheet.labels):
            legend.append(EDGE_LEGEND)
        if any(lab.role == "template" for lab in sheet.labels):
            legend.append(TEMPLATE_LEGEND)
        if any(lab.ambiguous for lab in sheet.labels):
            legend.append(AMBIGUOUS_LEGEND)
        if sheet.registration is not None:
            legend.append(MARKS_LEGEND)
        for block in place_blocks(sheet, style, header if want_header else "", legend if want_legend else []):
            draw_block(backend, style, block)
    backend.end_page()


def _mark_style(sheet: FabSheet, style: RenderStyle) -> LineStyle:
    """Registration marks as the cutter expects them: the frame's stroke width, butt ends,
    mitred corner (the mark strokes are centre lines inset by half that width)."""
    ls = style.line(MARK)
    width = sheet.registration.stroke if sheet.registration is not None else ls.width
    return replace(ls, width=float(width), cap="butt", join="miter")


# ---------------------------------------------------------------- origin mark

ORIGIN_INSET = 5.0      # mm from the paper edges to the corner of the origin mark (beyond PRINTER_EDGE)
ORIGIN_ARM = 8.0        # mm, the mark's arms: along the device's axes, from the corner
ORIGIN_CAP = 2.0        # mm cap height of the mark's words
ORIGIN_CROSS = 3.0      # mm, half the cross drawn on the device's 0,0 when a printer reaches it
ORIGIN_LINE = LineStyle(width=0.25, rgb=(0.0, 0.0, 0.0), cap="butt", join="miter")


@dataclass(frozen=True)
class OriginMark:
    """The origin mark laid out: polylines (points (n, 2) mm, closed?), words, and the boxes it covers.

    texts : (text, x, y, cap height) tuples, (x, y) the middle of the line's start (anchor 'start')
    boxes : (x0, y0, x1, y1) mm rectangles nothing else is printed in
    """

    lines: tuple
    texts: tuple
    boxes: tuple


def origin_mark(sheet: FabSheet, style: RenderStyle) -> OriginMark:
    """Where a sheet goes into a device that reads no marks: an L in the paper corner the device
    counts from, its arms along the device's two axes (arrows, X and Y), a cross on the device's
    0,0 when a printer reaches it, and the device's few words along the paper edge. A sheet with
    no ``origin`` gets an empty mark."""
    o = sheet.origin
    if o is None:
        return OriginMark((), (), ())
    W, H = sheet.width, sheet.height
    cx, cy = o.corner
    inward = np.array([1.0 if cx == 0 else -1.0, 1.0 if cy == 0 else -1.0])
    v = np.array([cx, cy]) + inward * ORIGIN_INSET
    lines, texts, boxes = [], [], []
    tips = []
    for axis, name in zip(o.axes, "XY"):
        d = np.asarray(axis, dtype=np.float64)
        tip = v + d * ORIGIN_ARM
        side = np.array([-d[1], d[0]])
        lines.append((np.array([v, tip]), False))
        lines.append((np.array([tip - d * 1.4 + side * 0.7, tip, tip - d * 1.4 - side * 0.7]), False))
        label_at = tip + d * (ORIGIN_CAP * 0.9)
        w = style.text_width(name, ORIGIN_CAP * 0.9)
        texts.append((name, float(label_at[0] - w / 2), float(label_at[1]), ORIGIN_CAP * 0.9))
        tips.append(label_at + d * ORIGIN_CAP)
    px, py = o.point
    if min(px, py, W - px, H - py) >= PRINTER_EDGE + ORIGIN_CROSS:
        p = np.array([px, py])
        lines.append((np.array([p - (ORIGIN_CROSS, 0), p + (ORIGIN_CROSS, 0)]), False))
        lines.append((np.array([p - (0, ORIGIN_CROSS), p + (0, ORIGIN_CROSS)]), False))
        ring = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        lines.append((p + 1.2 * np.stack([np.cos(ring), np.sin(ring)], axis=1), True))
    pts = np.vstack([seg for seg, _ in lines] + [np.array(tips)])
    boxes.append((*pts.min(axis=0), *pts.max(axis=0)))
    # the words run along the horizontal paper edge, beyond the arm lying along it
    label = o.label
    width = style.text_width(label, ORIGIN_CAP)
    along = max(abs(t[0] - v[0]) for t in tips) + 1.5
    x0 = v[0] + along if inward[0] > 0 else v[0] - along - width
    box = (x0, v[1] - ORIGIN_CAP / 2, x0 + width, v[1] + ORIGIN_CAP / 2)
    px0, py0, px1, py1 = sheet.printable
    inside_printable = box[0] < px1 and box[2] > px0 and box[1] < py1 and box[3] > py0
    if label and not inside_printable and PRINTER_EDGE <= x0 and x0 + width <= W - PRINTER_EDGE:
        texts.append((label, float(x0), float(v[1]), ORIGIN_CAP))
        boxes.append(box)
    return OriginMark(tuple(lines), tuple(texts), tuple(boxes))


def draw_origin_mark(backend: Backend, style: RenderStyle, mark: OriginMark) -> None:
    """Thin black lines (role LINE: printed, never cut) and words (role legend)."""
    for pts, closed in mark.lines:
        backend.polyline(pts, closed, LINE, ORIGIN_LINE)
    for text, x, y, cap in mark.texts:
        backend.text(text, x, y, cap, 0.0, "legend", anchor="start")


def draw_paint(backend: ImageBackend, paint: SheetPaint) -> None:
    """The sheet's look: its raster image, or its vector fills in order (role FACE: printed, never cut)."""
    if paint.image is not None:
        backend.image(paint.image, FACE)
    for f in paint.fills:
        backend.polygon(f.points, FACE, FillStyle(rgb=f.rgb), None)


def draw_label(backend: Backend, style: RenderStyle, lab: Label) -> None:
    """A label; one that reads the same upside down (6/9) is underlined."""
    backend.text(lab.text, lab.x, lab.y, lab.size, lab.angle, lab.role, lab.anchor)
    _underline(backend, style, lab, 0.0)


def draw_label_with_halo(backend: ImageBackend, style: RenderStyle, lab: Label, halo: float) -> None:
    """As :func:`draw_label`, the glyphs (and underline) outlined `halo` mm wide in the contrasting
    colour, for a dark texture."""
    backend.text(lab.text, lab.x, lab.y, lab.size, lab.angle, lab.role, lab.anchor,
                 halo=halo, halo_rgb=style.halo_color(lab.role))
    _underline(backend, style, lab, halo)


def _underline(backend: Backend, style: RenderStyle, lab: Label, halo: float) -> None:
    """The underline of a label that reads the same upside down (6/9), with its halo first."""
    if not lab.ambiguous:
        return
    w = style.text_width(lab.text, lab.size)
    x0 = -w / 2 if lab.anchor == "middle" else 0.0
    local = np.array([[x0, 0.8 * lab.size], [x0 + w, 0.8 * lab.size]])
    pts = _place(local, lab.x, lab.y, lab.angle)
    width = max(0.08 * lab.size, 0.12)
    if halo > 0:
        backend.polyline(pts, False, LINE, LineStyle(width=width + 2 * halo, rgb=style.halo_color(lab.role)))
    backend.polyline(pts, False, LINE, LineStyle(width=width, rgb=style.text_color(lab.role)))


def _place(local: np.ndarray, x: float, y: float, angle: float) -> np.ndarray:
    """Local text-frame points (x right, y down) turned by `angle` (ccw on the page) to (x, y)."""
    a = math.radians(angle)
    c, s = math.cos(a), math.sin(a)
    return np.stack([x + local[:, 0] * c + local[:, 1] * s, y - local[:, 0] * s + local[:, 1] * c], axis=1)


# ---------------------------------------------------------------- header + legend


@dataclass(frozen=True)
class Block:
    """The header and legend laid out: rows of items, placed with top-left (x, y), scaled by k."""

    x: float
    y: float
    width: float
    height: float
    scale: float
    rows: tuple            # ((kind, text, role, width), ...) per row, kind 'header' | 'entry'
    row_heights: tuple


def _sample_width(role, k):
    return SCALE_BAR if role == "scale" else SAMPLE * k


def _entry_width(style, text, role, k):
    return _sample_width(role, k) + 1.5 * k + style.text_width(text, LEGEND_CAP * k)


def _layouts(style, header, legend, k):
    """Candidate arrangements, widest first: (rows, row_heights, width, height)."""
    head = [("header", header, None, style.text_width(header, HEADER_CAP * k))] if header else []
    entries = [("entry", text, role, _entry_width(style, text, role, k)) for role, text in legend]
    gap = 4.0 * k
    arrangements = [[head + entries]] if head else [[entries]]
    if head and entries:
        arrangements.append([head, entries])
    if len(entries) > 2:
        for n_rows in range(2, min(len(entries), 5) + 1):
            per = -(-len(entries) // n_rows)
            rows = [entries[i:i + per] for i in range(0, len(entries), per)]
            if len(rows) == n_rows:
                arrangements.append(([head] if head else []) + rows)
        arrangements.append(([head] if head else []) + [[e] for e in entries])
    out = []
    for rows in arrangements:
        rows = [r for r in rows if r]
        # entry rows as a grid: each column as wide as its widest entry
        grid = [r for r in rows if r[0][0] == "entry"]
        if len(grid) > 1:
            cols = [max(r[c][3] for r in grid if c < len(r)) for c in range(max(len(r) for r in grid))]
            rows = [r if r[0][0] != "entry" else [it[:3] + (cols[c],) for c, it in enumerate(r)] for r in rows]
        heights = [(HEADER_CAP * 1.7 if r[0][0] == "header" else LEGEND_CAP * 2.0) * k for r in rows]
        widths = [sum(it[3] for it in r) + gap * (len(r) - 1) for r in rows]
        out.append((tuple(tuple(r) for r in rows), tuple(heights),
                    max(widths) + 2 * PAD * k, sum(heights) + 2 * PAD * k))
    return out


#: sheet -> {(id(style), cell): (style, raster)}: the PDF and the SVG of one sheet place their
#: header and legend on the same raster, made once (entries go with their sheet)
_OCCUPANCY: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _occupancy_once(sheet: FabSheet, style: RenderStyle, cell: float = CELL) -> np.ndarray:
    """:func:`occupancy`, a copy of the raster made for this sheet and style if there is one."""
    per_sheet = _OCCUPANCY.setdefault(sheet, {})
    got = per_sheet.get((id(style), cell))
    if got is None or got[0] is not style:
        got = per_sheet[(id(style), cell)] = (style, occupancy(sheet, style, cell))
    return got[1].copy()


def occupancy(sheet: FabSheet, style: RenderStyle, cell: float = CELL) -> np.ndarray:
    """(ny, nx) bool raster of the sheet: True where something is drawn (cells of `cell` mm)."""
    shape = (int(math.ceil(sheet.height / cell)), int(math.ceil(sheet.width / cell)))
    occ = np.zeros(shape, dtype=bool)
    tris = [np.asarray(t.points, dtype=np.float64).reshape(-1, 3, 2) for t in sheet.templates]
    tris.append(fans([t.polygon for t in sheet.tabs] + [f.points for f in sheet.fills]))
    allt = np.concatenate(tris) / cell
    lo = np.floor(allt.min(axis=1)).astype(np.int64)
    hi = np.floor(allt.max(axis=1)).astype(np.int64)
    # small triangles (most, on a big mesh) and labels: their bounding cells, a cheap
    # over-estimate; large triangles exactly
    small = ((hi - lo) <= 3).all(axis=1)
    if sheet.labels:
        boxes = label_boxes(sheet.labels, style).reshape(-1, 6, 2) / cell
        lo = np.concatenate([lo[small], np.floor(boxes.min(axis=1)).astype(np.int64)])
        hi = np.concatenate([hi[small], np.floor(boxes.max(axis=1)).astype(np.int64)])
    else:
        lo, hi = lo[small], hi[small]
    iy, ix = box_cells(lo, hi, shape)
    occ[iy, ix] = True
    _, iy, ix, *_ = triangle_cells(allt[~small], shape)
    occ[iy, ix] = True
    if sheet.strokes:
        segs = []
        for s in sheet.strokes:
            p = np.asarray(s.points, dtype=np.float64).reshape(-1, 2)
            if s.closed and len(p) > 2:
                p = np.vstack([p, p[:1]])
            if len(p) == 1:
                p = np.vstack([p, p])
            segs.append(np.stack([p[:-1], p[1:]], axis=1))
        iy, ix = segment_cells(np.concatenate(segs) / cell, shape)
        occ[iy, ix] = True
    return occ


def label_boxes(labels, style: RenderStyle) -> np.ndarray:
    """(n, 2, 3, 2) float64: each label's cap-height box as two triangles, on the sheet in mm."""
    x = np.array([lab.x for lab in labels], dtype=np.float64)
    y = np.array([lab.y for lab in labels], dtype=np.float64)
    h = np.array([lab.size for lab in labels], dtype=np.float64)
    a = np.radians([lab.angle for lab in labels])
    w = np.array([style.text_width(lab.text, lab.size) for lab in labels])
    x0 = np.where([lab.anchor == "middle" for lab in labels], -w / 2, 0.0)
    lx = np.stack([x0, x0 + w, x0 + w, x0], axis=1)                      # (n, 4) text frame
    ly = np.stack([-h / 2, -h / 2, h / 2, h / 2], axis=1)
    c, s = np.cos(a)[:, None], np.sin(a)[:, None]
    px = x[:, None] + lx * c + ly * s
    py = y[:, None] - lx * s + ly * c
    corners = np.stack([px, py], axis=2)                                 # (n, 4, 2)
    return np.stack([corners[:, [0, 1, 2]], corners[:, [0, 2, 3]]], axis=1)


def _find_room(bad: np.ndarray, w: int, h: int, region: tuple[int, int, int, int]):
    """Top-left cell of a free w x h window (cells) in `region` (x0, y0, x1, y1 cells), or None.

    Preference: hugging the top or bottom edge of the region, then the left or right edge, top first.
    """
    ny, nx = bad.shape
    if w > nx or h > ny:
        return None
    sat = np.zeros((ny + 1, nx + 1), dtype=np.int64)
    sat[1:, 1:] = np.cumsum(np.cumsum(bad, axis=0), axis=1)
    win = sat[h:, w:] - sat[:-h, w:] - sat[h:, :-w] + sat[:-h, :-w]   # (ny-h+1, nx-w+1)
    free = win == 0
    if not free.any():
        return None
    iy, ix = np.nonzero(free)
    x0, y0, x1, y1 = region
    top, bottom = iy - y0, y1 - (iy + h)
    left, right = ix - x0, x1 - (ix + w)
    score = np.minimum(top, bottom) + 0.25 * np.minimum(left, right) + 0.01 * top
    best = int(np.lexsort((ix, iy, score))[0])
    return int(ix[best]), int(iy[best])


def place_block(sheet: FabSheet, style: RenderStyle, header: str, legend) -> Block:
    """The header and legend as one block (see :func:`place_blocks`); the first block found."""
    return place_blocks(sheet, style, header, legend)[0]


def place_blocks(sheet: FabSheet, style: RenderStyle, header: str, legend) -> list[Block]:
    """Lay out and place the header and legend where they cover nothing on the sheet.

    Tried in order: both together inside the printable area, then anywhere the
    printer reaches (the margin bands), at full and at 85 % size; then the header
    and the legend apart (e.g. header in the top band, legend in the bottom band);
    last, squeezed into the top and bottom bands whatever they touch.
    """
    occ = _occupancy_once(sheet, style)
    ny, nx = occ.shape
    clear = int(math.ceil(CLEARANCE / CELL))
    busy = binary_dilation(occ, iterations=clear) if occ.any() else occ
    # nothing printed near the registration marks (it could mislead the cutter's eye) or over
    # the origin mark
    keep = list(sheet.registration.keepout) if sheet.registration is not None else []
    if sheet.origin is not None:
        keep.extend((x0 - CLEARANCE, y0 - CLEARANCE, x1 + CLEARANCE, y1 + CLEARANCE)
                    for x0, y0, x1, y1 in origin_mark(sheet, style).boxes)
    for kx0, ky0, kx1, ky1 in keep:
        busy[max(int(ky0 // CELL), 0):max(int(math.ceil(ky1 / CELL)), 0),
             max(int(kx0 // CELL), 0):max(int(math.ceil(kx1 / CELL)), 0)] = True
    px0, py0, px1, py1 = sheet.printable
    inner = np.ones_like(occ)
    c0, r0 = int(math.ceil(px0 / CELL)), int(math.ceil(py0 / CELL))
    c1, r1 = int(math.floor(px1 / CELL)), int(math.floor(py1 / CELL))
    inner[r0:r1, c0:c1] = False
    e = int(math.ceil(PRINTER_EDGE / CELL))
    page = np.ones_like(occ)
    page[e:ny - e, e:nx - e] = False
    regions = [((c0, r0, c1, r1), inner),                 # inside the margins
               ((e, e, nx - e, ny - e), page)]            # anywhere the printer reaches

    def find(head, entries, bad_extra=None):
        for k in (1.0, 0.85):
            for region, outside in regions:
                bad = busy | outside
                if bad_extra is not None:
                    bad = bad | bad_extra
                for rows, heights, w, h in _layouts(style, head, entries, k):
                    spot = _find_room(bad, int(math.ceil(w / CELL)), int(math.ceil(h / CELL)), region)
                    if spot is not None:
                        return Block(spot[0] * CELL, spot[1] * CELL, w, h, k, rows, heights)
        return None

    both = find(header, legend)
    if both is not None:
        return [both]
    if header and legend:
        first = find(header, [])
        if first is not None:
            taken = np.zeros_like(occ)
            ys, xs = int(first.y / CELL), int(first.x / CELL)
            taken[max(ys - clear, 0):ys + int(math.ceil(first.height / CELL)) + clear,
                  max(xs - clear, 0):xs + int(math.ceil(first.width / CELL)) + clear] = True
            second = find("", legend, taken)
            if second is not None:
                return [first, second]
    # nowhere free: header in the top band, legend in the bottom band, sized to the bands
    out = []
    top_band = max(py0 - PRINTER_EDGE, 2.0)
    bottom_band = max(sheet.height - py1 - PRINTER_EDGE, 2.0)
    for head, entries, y_of in ((header, [], lambda h: PRINTER_EDGE),
                                ("", legend, lambda h: sheet.height - PRINTER_EDGE - h)):
        if not head and not entries:
            continue
        band = top_band if head else bottom_band
        room = sheet.width - 2 * PRINTER_EDGE
        k = 1.0
        while True:                          # the ruler keeps its length: shrink step by step
            rows, heights, w, h = _layouts(style, head, entries, k)[0]
            if (w <= room and h <= band) or k < 0.3:
                break
            k *= 0.95
        x = max(PRINTER_EDGE, min(px0, sheet.width - PRINTER_EDGE - w))
        out.append(Block(x, y_of(h), w, h, k, rows, heights))
    return out


def draw_block(backend: Backend, style: RenderStyle, block: Block) -> None:
    """Draw the header line and the legend samples with their words."""
    k = block.scale
    frame = LineStyle(width=0.15, rgb=(0.6, 0.6, 0.6))
    x0, y0 = block.x, block.y
    rect = np.array([[x0, y0], [x0 + block.width, y0], [x0 + block.width, y0 + block.height],
                     [x0, y0 + block.height]])
    backend.polyline(rect, True, LINE, frame)
    y = y0 + PAD * k
    gap = 4.0 * k
    for row, rh in zip(block.rows, block.row_heights):
        yc = y + rh / 2
        x = x0 + PAD * k
        for kind, text, role, width in row:
            if kind == "header":
                backend.text(text, x, yc, HEADER_CAP * k, 0.0, "header", anchor="start")
            else:
                _sample(backend, style, role, x, yc, k)
                backend.text(text, x + _sample_width(role, k) + 1.5 * k, yc, LEGEND_CAP * k, 0.0, "legend",
                             anchor="start")
            x += width + gap
        y += rh


def _sample(backend, style, role, x, yc, k):
    """A short sample of a line role, a glue tab, or the ruler. Drawn with role LINE / FACE: never cut."""
    if role == "scale":
        t = LEGEND_CAP * 0.45 * k
        ruler = LineStyle(width=0.2, rgb=(0.0, 0.0, 0.0))
        backend.polyline(np.array([[x, yc], [x + SCALE_BAR, yc]]), False, LINE, ruler)
        for dx in (0.0, SCALE_BAR / 2, SCALE_BAR):
            h = t if dx != SCALE_BAR / 2 else t * 0.6
            backend.polyline(np.array([[x + dx, yc - h], [x + dx, yc + h]]), False, LINE, ruler)
        return
    if role in ("sample-vertex", "sample-template"):
        text, kind = ("1A", "vertex") if role == "sample-vertex" else ("12", "template")
        backend.text(text, x + SAMPLE * k / 2, yc, LEGEND_CAP * k, 0.0, kind)
        return
    if role in ("sample-edge", "sample-ambiguous"):
        text = "7" if role == "sample-edge" else "6"
        cap = LEGEND_CAP * k
        backend.text(text, x + SAMPLE * k / 2, yc - 0.3 * cap, cap, 0.0, "edge")
        if role == "sample-edge":          # the seam the id belongs to, just below it
            backend.polyline(np.array([[x, yc + 0.55 * cap], [x + SAMPLE * k, yc + 0.55 * cap]]), False,
                             LINE, style.line(CUT))
        else:
            w = style.text_width(text, cap)
            backend.polyline(np.array([[x + SAMPLE * k / 2 - w / 2, yc + 0.5 * cap],
                                       [x + SAMPLE * k / 2 + w / 2, yc + 0.5 * cap]]), False,
                             LINE, LineStyle(width=max(0.08 * cap, 0.12), rgb=style.text_rgb))
        return
    if role == "sample-marks":
        h = LEGEND_CAP * k
        sq = np.array([[x, yc - h / 2], [x + h, yc - h / 2], [x + h, yc + h / 2], [x, yc + h / 2]])
        backend.polygon(sq, FACE, FillStyle(rgb=(0.0, 0.0, 0.0)), None)
        ell = np.array([[x + SAMPLE * k - 2 * h, yc - h / 2], [x + SAMPLE * k, yc - h / 2],
                        [x + SAMPLE * k, yc + h / 2 + 0.5]])
        backend.polyline(ell, False, LINE, LineStyle(width=0.3, rgb=(0.0, 0.0, 0.0), cap="butt", join="miter"))
        return
    if role is None:
        h = LEGEND_CAP * 1.3 * k
        tab = np.array([[x, yc + h / 2], [x + SAMPLE * k, yc + h / 2],
                        [x + SAMPLE * k - h * 0.6, yc - h / 2], [x + h * 0.6, yc - h / 2]])
        fs = style.fill(TAB)
        backend.polygon(tab, FACE, fs if fs.visible else FillStyle(rgb=(1.0, 1.0, 1.0)), None)
        # as on the sheet: cut around the tab, its base (the hinge) is a fold
        backend.polyline(tab[[1, 2, 3, 0]], False, LINE, style.line(CUT))
        backend.polyline(tab[[0, 1]], False, LINE, style.line(TAB_HINGE))
        return
    ls = style.line(role)
    if not ls.visible:
        ls = LineStyle(width=ls.width, dash=ls.dash, rgb=ls.rgb)
    # a sample long enough to show one whole dash period
    backend.polyline(np.array([[x, yc], [x + SAMPLE * k, yc]]), False, LINE, ls)
