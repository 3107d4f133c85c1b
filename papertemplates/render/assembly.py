"""Assembly pages: how to put the model together.

The first page has the steps in words and an overview drawing: six orthographic
views of the model (front, back, left, right, top, bottom; the up axis is
``Fabrication.up``, the profile's ``model.up``: 'x', 'y' (default) or 'z') with each
template's faces in its own tint (or, for a textured or coloured model, in the
model's own colours) and its number on it. The build-order table
follows (for each template: its sheet, its faces, and which earlier templates it
is glued onto at which seam ids), on as many pages as it needs, then the seams
that have no tab.

The views are drawn back to front (painter's algorithm, vectorised ordering); a
coarse z-buffer finds what each view shows, and each template's number goes at
the point of its visible region farthest from the region's border (for a convex
region that is near its visible centroid), so the number sits on the template.
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.ndimage import distance_transform_edt

from ..drawing import FACE, FLAT, LINE, MOUNTAIN, VALLEY, Backend, FillStyle, LineStyle
from ..fabricate.model import Fabrication
from ..mesh import Mesh
from .headers import SEP, model_size_text, scale_text
from .raster import triangle_cells
from .style import RenderStyle

A4 = (210.0, 297.0)
TITLE_CAP = 4.5
TEXT_CAP = 2.2
LINE_GAP = 1.9          # line pitch / cap height for body text
NUMBER_CAP = 2.2        # template numbers in the views
VIEW_CELL = 0.4         # mm, z-buffer cell

def view_rotation(azimuth: float, elevation: float) -> tuple:
    """Rows of the world-to-view rotation (view x right, y up, z towards the viewer) for a camera
    at `azimuth` degrees around the up axis y (0: on +z) and `elevation` degrees above it."""
    az, el = math.radians(azimuth), math.radians(elevation)
    d = np.array([math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)])
    x = np.array([math.cos(az), 0.0, -math.sin(az)])
    y = np.cross(d, x)
    return tuple(tuple(float(v) for v in row) for row in (x, y, d))


#: the six views, each turned a little (30 degrees round, 20 up) so that a box shows three
#: sides and the shape reads as solid; top and bottom look straight down and up
VIEWS = {
    "front": view_rotation(30, 20),
    "back": view_rotation(210, 20),
    "left": view_rotation(-60, 20),
    "right": view_rotation(120, 20),
    "top": view_rotation(0, 90),
    "bottom": view_rotation(0, -90),
}
#: rotation taking the model's up axis (Fabrication.up, default 'y') to +y
UP = {
    "y": ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
    "z": ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
    "x": ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
}
LIGHT = np.array([-0.35, 0.55, 1.0]) / np.linalg.norm([-0.35, 0.55, 1.0])

STEPS = (
    "Cut out every template along its solid outline, glue tabs included.",
    "Crease every fold line before gluing. Mountain folds (dash-dot) get the ridge up, valley folds "
    "(dashed) the ridge down, as seen from the printed side; the printed side ends up outside.",
    "Glue the templates in number order, each onto the ones before it: put glue on a grey tab and "
    "tuck it under the edge that carries the same seam id.",
    "The table says where each template goes: which earlier templates it is glued onto and at which "
    "seam ids. The views show each template's number on the finished model.",
)


def template_number(index: int) -> str:
    """The number a person reads for the template with build-order index `index` (0-based)."""
    return str(int(index) + 1)


def palette(n: int) -> np.ndarray:
    """(n, 3) float64 distinct light tints, deterministic: golden-ratio hue steps."""
    out = np.empty((n, 3))
    for i in range(n):
        h = (0.08 + i * 0.6180339887) % 1.0
        s = (0.45, 0.32, 0.58)[i % 3]
        v = (0.98, 0.90, 0.94)[(i // 3) % 3]
        out[i] = colorsys.hsv_to_rgb(h, s, v)
    return out


# ---------------------------------------------------------------- page geometry


@dataclass(frozen=True)
class _Page:
    width: float
    height: float
    x0: float
    y0: float
    x1: float
    y1: float


def _page_of(fab: Fabrication) -> _Page:
    if fab.sheets:
        s = fab.sheets[0]
        x0, y0, x1, y1 = s.printable
        return _Page(s.width, s.height, x0, y0, x1, y1)
    return _Page(A4[0], A4[1], 10.0, 10.0, A4[0] - 10.0, A4[1] - 10.0)


def wrap(style: RenderStyle, text: str, cap: float, width: float) -> list[str]:
    """Greedy word wrap of `text` into lines at most `width` mm wide."""
    lines, cur = [], ""
    for word in text.split():
        trial = f"{cur} {word}" if cur else word
        if cur and style.text_width(trial, cap) > width:
            lines.append(cur)
            cur = word
        else:
            cur = trial
    if cur:
        lines.append(cur)
    return lines or [""]


# ---------------------------------------------------------------- the table


def _rows(fab: Fabrication):
    """One row per template in build order: (number, sheet, faces, [(onto, seams)])."""
    tabless = set(int(s) for s in fab.tabless)
    rows = []
    for k, sheet in enumerate(fab.sheets):
        for t in sheet.templates:
            joins = []
            for onto, seams in t.attaches_to:
                ids = ", ".join(f"{int(s)}{'*' if int(s) in tabless else ''}" for s in seams)
                joins.append((template_number(onto), ids))
            rows.append((int(t.index), k + 1, len(t.faces), joins))
    rows.sort(key=lambda r: r[0])
    return rows


COLS = (("template", 0.0), ("sheet", 0.16), ("faces", 0.28), ("glue onto", 0.40), ("at seams", 0.58))
#: above this many templates the build order runs in two columns a page
TWO_COLUMNS = 40
COLUMN_GAP = 6.0


def _table_cells(style, fab, width: float):
    """Laid-out rows for a table `width` mm wide: list of (height, [(x offset, lines)])."""
    seam_w = width * (1 - COLS[4][1]) - 1
    out = []
    for number, sheet, faces, joins in _rows(fab):
        onto_lines, seam_lines = [], []
        if not joins:
            onto_lines, seam_lines = ["start here"], ["-"]
        for onto, ids in joins:
            wrapped = wrap(style, ids, TEXT_CAP, seam_w)
            onto_lines += [onto] + [""] * (len(wrapped) - 1)
            seam_lines += wrapped
        cells = [(COLS[0][1] * width, [template_number(number)]), (COLS[1][1] * width, [str(sheet)]),
                 (COLS[2][1] * width, [str(faces)]), (COLS[3][1] * width, onto_lines),
                 (COLS[4][1] * width, seam_lines)]
        n = max(len(c[1]) for c in cells)
        out.append((n * TEXT_CAP * LINE_GAP + 1.0, cells))
    return out


def _draw_table(backend, style, x0: float, width: float, rows, y: float) -> float:
    """Column heads and `rows` in the column [x0, x0 + width] from y down; returns the y below."""
    rule = LineStyle(width=0.15, rgb=(0.5, 0.5, 0.5))
    pitch = TEXT_CAP * LINE_GAP
    for name, fx in COLS:
        backend.text(name, x0 + fx * width, y + pitch / 2, TEXT_CAP, 0.0, "note", anchor="start")
    y += pitch
    backend.polyline(np.array([[x0, y], [x0 + width, y]]), False, LINE, rule)
    y += 0.6
    for h, cells in rows:
        for dx, lines in cells:
            for i, line in enumerate(lines):
                if line:
                    backend.text(line, x0 + dx, y + (i + 0.5) * pitch, TEXT_CAP, 0.0, "note", anchor="start")
        y += h
        backend.polyline(np.array([[x0, y - 0.5], [x0 + width, y - 0.5]]), False, LINE,
                         LineStyle(width=0.08, rgb=(0.75, 0.75, 0.75)))
    return y


# ---------------------------------------------------------------- the overview drawing


def _face_template(fab: Fabrication, n_faces: int) -> np.ndarray:
    """(n_faces,) int64 build-order index per face, -1 where no template holds it."""
    out = np.full(n_faces, -1, dtype=np.int64)
    for sheet in fab.sheets:
        for t in sheet.templates:
            f = np.asarray(t.faces, dtype=np.int64)
            out[f[(f >= 0) & (f < n_faces)]] = int(t.index)
    return out


def _fold_edges(fab: Fabrication) -> np.ndarray:
    """(k,) int64 mesh edges drawn as folds on the sheets (empty when strokes carry no edge ids)."""
    folds = [s.edge for sheet in fab.sheets for s in sheet.strokes
             if s.role in (MOUNTAIN, VALLEY, FLAT) and s.edge >= 0]
    return np.unique(np.asarray(folds, dtype=np.int64))


def _seam_sides(mesh: Mesh, ftemp: np.ndarray, folds: np.ndarray | None = None) -> np.ndarray:
    """(f, 3) bool: side k of a face is cut: a template border, an open edge, or (when the
    sheets' fold edges are known) any edge that is not folded, slits inside a template too."""
    nb = mesh.neighbor
    other = np.where(nb >= 0, ftemp[np.maximum(nb, 0)], -2)
    border = other != ftemp[:, None]
    if folds is not None and len(folds):
        border |= ~np.isin(mesh.face_edges, folds)
    return border


def draw_views(backend: Backend, style: RenderStyle, mesh: Mesh, ftemp: np.ndarray,
               boxes: list[tuple[str, float, float, float, float]], folds: np.ndarray | None = None,
               face_rgb: np.ndarray | None = None) -> None:
    """Draw the named views of `mesh`, one into each box (name, x, y, w, h) in mm.

    ftemp : (f,) int64 template index per face (-1: none)
    folds : (k,) int64 mesh edges that are folded (others are drawn as seams), optional
    face_rgb : (f, 3) float64 in [0, 1], the model's own colour per face (its texture at the
      face's centre); None tints each template
    """
    V = np.asarray(mesh.vertices, dtype=np.float64)
    F = np.asarray(mesh.faces, dtype=np.int64)
    n_t = int(ftemp.max()) + 1 if len(ftemp) and ftemp.max() >= 0 else 0
    tint = np.vstack([palette(n_t), [[0.8, 0.8, 0.8]]])          # last row: faces of no template
    base = tint[np.where(ftemp >= 0, ftemp, n_t)] if face_rgb is None else face_rgb
    seam = _seam_sides(mesh, ftemp, folds)
    centre = 0.5 * (V.min(0) + V.max(0))
    rots = {name: np.array(VIEWS[name], dtype=np.float64) for name, *_ in boxes}
    s = _views_scale(V - centre, rots, boxes)
    numbers = _Numbers(backend, style, n_t)
    for name, bx, by, bw, bh in boxes:
        backend.text(name, bx + bw / 2, by + TEXT_CAP, TEXT_CAP, 0.0, "note")
        view = _project(V - centre, F, rots[name], s, (bx, by + TEXT_CAP * 2.5, bw, bh - TEXT_CAP * 2.5), base)
        _fill_faces(backend, view.tri[view.drawn], view.rgb[view.drawn])
        _draw_borders(backend, view, seam, ftemp)
        numbers.place_in(view, ftemp)
    numbers.place_fallbacks()


def _views_scale(p0: np.ndarray, rots: dict, boxes) -> float:
    """One scale (mm per model mm) for every view, so the views compare; p0 : (v, 3) centred."""
    s = math.inf
    for name, _, _, bw, bh in boxes:
        ext = np.ptp((p0 @ rots[name].T)[:, :2], axis=0)
        s = min(s, bw / max(ext[0], 1e-12), (bh - TEXT_CAP * 2.5) / max(ext[1], 1e-12))
    return s


@dataclass(frozen=True)
class _View:
    """One view projected into its box, with the z-buffer's answer of what it shows.

    tri : (f, 3, 2) float64 page mm; rgb : (f, 3) shaded colours; front : (f,) bool seen from
    outside; drawn : face indices to fill, far to near; win_cell / win_face : (c,) int64 each
    covered z-buffer cell and the face it shows; box : (x, top, w, h) of the drawing area;
    nx, ny : z-buffer cells across and down
    """

    tri: np.ndarray
    rgb: np.ndarray
    front: np.ndarray
    drawn: np.ndarray
    win_cell: np.ndarray
    win_face: np.ndarray
    box: tuple[float, float, float, float]
    nx: int
    ny: int


def _project(p0: np.ndarray, F: np.ndarray, rot: np.ndarray, s: float, box, base: np.ndarray) -> _View:
    """The faces of the centred vertices `p0` seen through `rot` at scale `s` in `box`."""
    bx, top, bw, vh = box
    p = p0 @ rot.T                                                    # (v, 3) view coords
    page = np.stack([bx + bw / 2 + p[:, 0] * s, top + vh / 2 - p[:, 1] * s], axis=1)
    tri = page[F]                                                    # (f, 3, 2)
    depth = p[F, 2]                                                  # (f, 3)
    # y-down page: a face seen from its outside (ccw in y-up) has negative shoelace area
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    front = (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) < 0
    n3 = np.cross(p[F[:, 1]] - p[F[:, 0]], p[F[:, 2]] - p[F[:, 0]])
    n3 /= np.maximum(np.linalg.norm(n3, axis=1), 1e-300)[:, None]
    shade = 0.62 + 0.38 * np.abs(n3 @ LIGHT)
    rgb = base * shade[:, None]
    rgb[~front] *= 0.6                                              # inside seen through a hole

    # z-buffer: which face each cell shows
    nx, ny = int(math.ceil(bw / VIEW_CELL)), int(math.ceil(vh / VIEW_CELL))
    cells_tri = (tri - [bx, top]) / VIEW_CELL
    t_idx, iy, ix, w0, w1, w2 = triangle_cells(cells_tri, (ny, nx), centres_only=True)
    z = w0 * depth[t_idx, 0] + w1 * depth[t_idx, 1] + w2 * depth[t_idx, 2]
    # a view that sees the model edge-on (a flat mesh whose plane holds the view axis)
    # covers no cell: nothing wins, the faces are still drawn as lines of zero width
    win_cell, win_pair = _front_most(iy * nx + ix, z, ny * nx)
    win_face = t_idx[win_pair]
    shown = np.zeros(len(F), dtype=bool)
    shown[win_face] = True
    drawn = np.nonzero(front | shown)[0]
    drawn = drawn[np.argsort(depth[drawn].mean(1), kind="stable")]     # far to near
    return _View(tri, rgb, front, drawn, win_cell, win_face, (bx, top, bw, vh), nx, ny)


_SEAM_LINE = LineStyle(width=0.2, rgb=(0.15, 0.15, 0.15))


def _draw_borders(backend: Backend, view: _View, seam: np.ndarray, ftemp: np.ndarray) -> None:
    """Template borders: a seam side shows when the z-buffer, just inside the face next to the
    side's middle, sees this template."""
    tri, (bx, top, _, _), nx, ny = view.tri, view.box, view.nx, view.ny
    fs, ks = np.nonzero(seam & view.front[:, None])
    if not len(fs):
        return
    a, b = tri[fs, ks], tri[fs, (ks + 1) % 3]
    inner = 0.5 * (a + b) + 0.15 * (tri[fs].mean(1) - 0.5 * (a + b))
    cx = np.clip(((inner[:, 0] - bx) / VIEW_CELL).astype(np.int64), 0, nx - 1)
    cy = np.clip(((inner[:, 1] - top) / VIEW_CELL).astype(np.int64), 0, ny - 1)
    seen = np.full(ny * nx, -1, dtype=np.int64)
    seen[view.win_cell] = ftemp[view.win_face]
    vis = seen[cy * nx + cx] == ftemp[fs]
    _lines(backend, np.stack([a[vis], b[vis]], axis=1), _SEAM_LINE)


def _number_spots(view: _View, ftemp: np.ndarray) -> list[tuple[int, float, float, float]]:
    """Each template's visible point farthest from its region's border in `view`:
    (template, distance mm, x, y), roomiest first."""
    nx, ny, (bx, top, _, _) = view.nx, view.ny, view.box
    flat = np.full(ny * nx, -1, dtype=np.int64)
    flat[view.win_cell] = np.where(view.front[view.win_face], ftemp[view.win_face], -1)
    img = flat.reshape(ny, nx)
    pad = np.pad(img, 1, constant_values=-1)
    interior = ((pad[1:-1, 1:-1] == pad[:-2, 1:-1]) & (pad[1:-1, 1:-1] == pad[2:, 1:-1])
                & (pad[1:-1, 1:-1] == pad[1:-1, :-2]) & (pad[1:-1, 1:-1] == pad[1:-1, 2:])
                & (img >= 0))
    dist = (distance_transform_edt(interior) * VIEW_CELL).reshape(-1)
    idx = np.nonzero(flat >= 0)[0]
    if not len(idx):
        return []
    idx = idx[np.lexsort((-dist[idx], flat[idx]))]
    firsts = idx[np.r_[True, flat[idx][1:] != flat[idx][:-1]]]
    firsts = firsts[np.argsort(-dist[firsts], kind="stable")]
    return [(int(flat[c]), float(dist[c]), bx + (c % nx + 0.5) * VIEW_CELL, top + (c // nx + 0.5) * VIEW_CELL)
            for c in firsts]


class _Numbers:
    """The template numbers over all views: each where its template has room, never covering
    another number; a template with room in no view gets one where it shows most."""

    def __init__(self, backend: Backend, style: RenderStyle, n_templates: int):
        self.backend, self.style = backend, style
        self.done = np.zeros(n_templates, dtype=bool)
        self.fallback: dict[int, tuple[float, float, float, float, str]] = {}
        self.discs: list[tuple[float, float, float]] = []          # numbers placed so far: x, y, radius

    def _free(self, x: float, y: float, r: float) -> bool:
        if not self.discs:
            return True
        d = np.asarray(self.discs)
        return bool((np.hypot(d[:, 0] - x, d[:, 1] - y) >= d[:, 2] + r + 0.3).all())

    def _put(self, t: int, text: str, x: float, y: float, r: float) -> None:
        _number(self.backend, self.style, text, x, y, r)
        self.discs.append((x, y, r))
        self.done[t] = True

    def place_in(self, view: _View, ftemp: np.ndarray) -> None:
        for t, d, x, y in _number_spots(view, ftemp):
            text = template_number(t)
            r = max(self.style.text_width(text, NUMBER_CAP) / 2, NUMBER_CAP * 0.6) + 0.5
            if d >= r * 0.9 and self._free(x, y, r):
                self._put(t, text, x, y, r)
            elif t not in self.fallback or d > self.fallback[t][0]:
                self.fallback[t] = (d, x, y, r, text)

    def place_fallbacks(self) -> None:
        for t, (_, x, y, r, text) in sorted(self.fallback.items(), key=lambda kv: -kv[1][0]):
            if not self.done[t] and self._free(x, y, r):
                self._put(t, text, x, y, r)


def _front_most(cell: np.ndarray, z: np.ndarray, n_cells: int) -> tuple[np.ndarray, np.ndarray]:
    """The z-buffer's winners: each covered cell (ascending) and the pair nearest the viewer
    there (largest z; on a tie the last pair, as a stable sort by cell then z ends with).

    Two scatter-maxima instead of sorting every pair (a lexsort of ~150 000 pairs per view).
    cell : (p,) int64 cell of each pair, z : (p,) float64 its depth. Returns (c,) int64 twice."""
    zmax = np.full(n_cells, -np.inf)
    np.maximum.at(zmax, cell, z)
    top = np.nonzero(z == zmax[cell])[0]
    win = np.full(n_cells, -1, dtype=np.int64)
    np.maximum.at(win, cell[top], top)
    win_cell = np.nonzero(win >= 0)[0]
    return win_cell, win[win_cell]


def _fill_faces(backend: Backend, tri: np.ndarray, rgb: np.ndarray) -> None:
    """Filled faces in the order given. tri : (m, 3, 2) float64 mm; rgb : (m, 3) float64"""
    backend.triangles(tri, rgb, FACE)


def _lines(backend: Backend, seg: np.ndarray, style: LineStyle) -> None:
    """Straight segments in one style. seg : (m, 2, 2) float64 mm"""
    backend.segments(seg, LINE, style)


def _number(backend, style, text, x, y, r):
    ang = np.linspace(0, 2 * math.pi, 20, endpoint=False)
    disc = np.stack([x + r * np.cos(ang), y + r * np.sin(ang)], axis=1)
    backend.polygon(disc, FACE, FillStyle(rgb=(1.0, 1.0, 1.0)), LineStyle(width=0.12, rgb=(0.2, 0.2, 0.2)))
    backend.text(text, x, y, NUMBER_CAP, 0.0, "template")


# ---------------------------------------------------------------- the pages


#: up to this many templates, the six views share the first page; more get larger views
SMALL_MODEL = 24


def _pair_boxes(mesh: Mesh, names, x0, y0, w, h):
    """Two views side by side or one above the other, whichever draws the model larger."""
    V = np.asarray(mesh.vertices, dtype=np.float64)
    ext = [np.ptp(V @ np.array(VIEWS[n], dtype=np.float64).T[:, :2], axis=0) for n in names]
    label = TEXT_CAP * 2.5

    def scale(bw, bh):
        return min(min(bw / max(e[0], 1e-12), (bh - label) / max(e[1], 1e-12)) for e in ext)

    side = scale(w / 2 - 2, h - 2)
    stack = scale(w - 2, h / 2 - 2)
    if side >= stack:
        return [(n, x0 + i * w / 2, y0, w / 2 - 2, h - 2) for i, n in enumerate(names)]
    return [(n, x0, y0 + i * h / 2, w - 2, h / 2 - 2) for i, n in enumerate(names)]


def _stood_up(mesh_mm: Mesh, up: str) -> Mesh:
    """`mesh_mm` turned so that its axis `up` ('x', 'y' or 'z') points along +y, the views' up."""
    if up == "y":
        return mesh_mm
    return replace(mesh_mm, vertices=np.asarray(mesh_mm.vertices) @ np.array(UP[up], dtype=np.float64).T)


def draw_assembly(fab: Fabrication, mesh_mm: Mesh, backend: Backend, style: RenderStyle) -> int:
    """Draw the assembly pages into `backend`; returns how many pages were drawn.

    mesh_mm : the model in millimetres (faces indexed as in the templates)
    """
    mesh_mm = _stood_up(mesh_mm, fab.up)
    plan = _plan(fab, mesh_mm, style)
    ftemp = _face_template(fab, mesh_mm.n_faces)
    folds = _fold_edges(fab)
    # the model in its own colours when it has them and they are printed
    face_rgb = None
    if fab.paint is not None and style.printing.texture and fab.paint.n_faces == mesh_mm.n_faces:
        face_rgb = np.clip(np.asarray(fab.paint.face_rgb, dtype=np.float64), 0.0, 1.0)
    first_table = next(i for i, (_, r) in enumerate(plan.pages) if r is not None)
    total = len(plan.pages)
    page, pitch = plan.page, plan.pitch
    for k, (boxes, page_rows) in enumerate(plan.pages):
        head = SEP.join([fab.model_name, "assembly", f"page {k + 1} of {total}"])
        backend.begin_page(page.width, page.height, head)
        if k == 0:
            y = _draw_title(backend, style, fab, plan, head)
        else:
            backend.text(head, page.x0, page.y0 + pitch / 2, TEXT_CAP, 0.0, "header", anchor="start")
            y = plan.top_of_page
        if boxes:
            draw_views(backend, style, mesh_mm, ftemp, boxes, folds, face_rgb)
            y = plan.table_y if plan.table_y is not None else y
        if page_rows is not None:
            if k == first_table:
                backend.text("Build order", page.x0, y, TEXT_CAP * 1.2, 0.0, "header", anchor="start")
                y += pitch
            y = max([_draw_table(backend, style, page.x0 + c * (plan.col_w + COLUMN_GAP), plan.col_w, col, y)
                     for c, col in enumerate(page_rows) if col] or [y])
        if k == total - 1 and plan.tabless_lines:
            y += pitch * 0.5
            for line in plan.tabless_lines:
                backend.text(line, page.x0, y, TEXT_CAP, 0.0, "note", anchor="start")
                y += pitch
        backend.end_page()
    return total


@dataclass(frozen=True)
class _Plan:
    """What goes on which assembly page.

    pages : per page (view boxes (name, x, y, w, h) or None, table columns of rows or None);
    steps : the wrapped lines of each building step; table_y : where the table starts under
    the views on page 1 (None: the views fill their pages); tabless_lines : the closing note
    """

    page: _Page
    pitch: float
    col_w: float
    steps: list[list[str]]
    n_templates: int
    top_of_page: float
    table_y: float | None
    tabless_lines: list[str]
    pages: list[tuple[list | None, list | None]]


def _plan(fab: Fabrication, mesh_mm: Mesh, style: RenderStyle) -> _Plan:
    """Lay out the views and split the build-order table into columns and pages."""
    page = _page_of(fab)
    width = page.x1 - page.x0
    pitch = TEXT_CAP * LINE_GAP
    n_templates = sum(len(sh.templates) for sh in fab.sheets)
    n_cols = 2 if n_templates > TWO_COLUMNS else 1
    col_w = (width - COLUMN_GAP * (n_cols - 1)) / n_cols
    small = n_templates <= SMALL_MODEL
    # page 1: title, steps, views; the table starts below the views when there is room
    steps = [wrap(style, f"{i + 1}. {s}", TEXT_CAP, width - 4) for i, s in enumerate(STEPS)]
    y_views = page.y0 + TITLE_CAP * 2.2 + pitch * 1.5 + sum(len(s) for s in steps) * pitch + pitch
    top_of_page = page.y0 + pitch * 2
    names = list(VIEWS)
    table_y: float | None
    if small:
        view_h = min(page.y1 - y_views, (page.y1 - page.y0) * 0.62)
        bw, bh = width / 3, view_h / 2
        view_pages = [[(names[i], page.x0 + (i % 3) * bw, y_views + (i // 3) * bh, bw - 2, bh - 2)
                       for i in range(6)]]
        table_y = y_views + view_h + pitch
    else:
        view_pages = [_pair_boxes(mesh_mm, names[0:2], page.x0, y_views, width, page.y1 - y_views)]
        for pair in (names[2:4], names[4:6]):
            view_pages.append(_pair_boxes(mesh_mm, pair, page.x0, top_of_page, width, page.y1 - top_of_page))
        table_y = None
    tabless_lines = []
    if fab.tabless:
        tabless_lines = wrap(style, "* no tab, no room for one: join these seams with a strip of tape "
                             "or glue paper behind them: " + ", ".join(str(int(s)) for s in fab.tabless),
                             TEXT_CAP, width)
    col_start = (table_y if table_y is not None else top_of_page) + 2 * pitch + 0.6
    closing = pitch * (len(tabless_lines) + 1) if tabless_lines else None
    table_pages = _table_pages(_table_cells(style, fab, col_w), n_cols, col_start,
                               top_of_page + pitch + 0.6, page.y1, closing)
    pages: list[tuple[list | None, list | None]]
    if small:
        pages = [(view_pages[0], table_pages[0])] + [(None, r) for r in table_pages[1:]]
    else:
        pages = [(v, None) for v in view_pages] + [(None, r) for r in table_pages]
    return _Plan(page, pitch, col_w, steps, n_templates, top_of_page, table_y, tabless_lines, pages)


def _table_pages(rows, n_cols: int, col_start: float, fresh: float, bottom: float,
                 closing: float | None) -> list[list[list]]:
    """The table's rows (height, cells) split into pages of `n_cols` columns: the first column
    starts at `col_start`, a fresh page's at `fresh`; a closing note `closing` mm tall (None: no
    note) that no longer fits under the last row gets a page of its own."""
    table_pages: list[list[list]] = [[[]]]
    y = col_start
    for h, cells in rows:
        if y + h > bottom:
            cols = table_pages[-1]
            if cols[-1] and len(cols) < n_cols:              # next column, same page
                cols.append([])
                y = col_start
            elif cols[-1] or col_start != fresh:             # next page
                table_pages.append([[]])
                col_start = y = fresh
        table_pages[-1][-1].append((h, cells))
        y += h
    if closing is not None and y + closing > bottom:
        table_pages.append([[]])
    return table_pages


def _draw_title(backend: Backend, style: RenderStyle, fab: Fabrication, plan: _Plan, head: str) -> float:
    """Page 1's title, header, the model's scale and size, and the steps; returns the y below."""
    page, pitch = plan.page, plan.pitch
    y = page.y0 + TITLE_CAP
    backend.text(f"How to build {fab.model_name}", page.x0, y, TITLE_CAP, 0.0, "header", anchor="start")
    backend.text(head, page.x1 - style.text_width(head, TEXT_CAP), page.y0 + TEXT_CAP / 2, TEXT_CAP,
                 0.0, "header", anchor="start")
    y += TITLE_CAP * 1.2 + pitch
    info = SEP.join(p for p in (scale_text(fab), model_size_text(fab),
                                f"{plan.n_templates} templates on {len(fab.sheets)} sheets") if p)
    backend.text(info, page.x0, y, TEXT_CAP, 0.0, "header", anchor="start")
    y += pitch * 1.5
    for lines in plan.steps:
        for i, line in enumerate(lines):
            backend.text(line, page.x0 + (0 if i == 0 else 3.5), y, TEXT_CAP, 0.0, "note", anchor="start")
            y += pitch
    return y
