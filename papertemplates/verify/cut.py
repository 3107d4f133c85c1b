"""The virtual cut: run a cut file's blade over its sheet and see what falls out.

This is the project's physical oracle for cut paths. It does not trust the
fabrication's own outlines: the expected pieces are rebuilt from the sheet's
faces and tabs, the blade strokes come from the cut file as the device would
execute it (parsed back and mapped to sheet millimetres), and the paper left
after the blade has passed (every cut stroke widened by the kerf) is split into
its connected parts. Specks with no part one device step wide (nicked off where two
cut lines meet at a sharp corner) are dust, not pieces.

A sheet passes when
- exactly one piece falls out per template, and it is that template's faces plus
  its tabs (area within ``area_tol`` of the faces-and-tabs shape less the kerf);
- every face and every tab is on its template's piece (no tab loose, no face cut off);
- no fold and no tab hinge is cut along (a perforated fold keeps its bridges);
- no length is cut twice beyond each closed path's overcut (the tip of a narrow slit, where
  the two sides are one line at the device's step, is no second pass);
- every score stroke lies on a fold the device scores;
- no cut stroke strays off the faces' and tabs' sides.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon, box

from ..devices import Device
from ..drawing import CUT, FOLD_ROLES, MOUNTAIN, VALLEY
from ..fabricate.model import FabSheet
from ..plot.parse import parse
from ..plot.paths import Frame

#: blade kerf (mm): the width of paper a cut removes, for the polygonizing only
KERF = 0.05
#: a piece may differ from its template's faces and tabs by this fraction of their area
AREA_TOL = 0.01
#: a piece with no part this wide (mm) is too small to cut, hold or glue
MIN_PIECE_WIDTH = 1.0
#: sample step (mm) along strokes for the distance tests
STEP = 0.25
#: mm at each end of a fold where cuts may come close (more where a cut leaves it at a small angle)
END_TRIM = 0.5
#: mm a blade may run beside a fold (within the kerf and one device step) before it counts
ALONG_MIN = 0.25
#: degrees: a cut leaving a fold's end closer to it than this runs along the fold
ALONG_ANGLE = 1.0
#: a perforated fold may be cut along at most this fraction of its length
PERFORATION_MAX = 0.8


@dataclass(frozen=True, eq=False)
class BladeStroke:
    """One tool-down path as the device executes it.

    tool : 'cut' (the blade at cutting force), 'score' (a lighter pass, a pen), or
      'cut?' where the device uses one tool setting for both (it cuts)
    points : (n, 2) float64 sheet mm
    """

    tool: str
    points: np.ndarray


@dataclass(frozen=True, eq=False)
class Piece:
    """A part of the sheet that falls out. polygon : shapely Polygon in sheet mm."""

    polygon: Polygon
    #: index (FabTemplate.index) of the template it belongs to, -1 for none
    template: int

    @property
    def area(self) -> float:
        return float(self.polygon.area)


@dataclass(frozen=True)
class TemplateCut:
    """What became of one template.

    pieces : how many pieces of the sheet overlap its shape
    area, expected : mm² of its biggest piece and of its faces and tabs less the kerf
    loose_tabs, cut_faces : tabs and faces not on that piece
    """

    template: int
    pieces: int
    area: float
    expected: float
    loose_tabs: int
    cut_faces: int


@dataclass(frozen=True)
class CutReport:
    """The outcome of a virtual cut of one sheet.

    pieces : every piece that falls out (waste from holes included)
    templates : one entry per template on the sheet
    folds_cut : (edge, mm of its length the blade ran along) for folds and tab hinges cut along
    cut_twice : mm cut twice beyond the overcut allowance
    stray_cuts, stray_scores : mm of blade or score strokes off the geometry they may follow
    problems : one sentence per defect, empty when the sheet comes out as its templates
    dust : specks narrower than one device step cut off at sharp corners (not pieces)
    """

    sheet: int
    pieces: tuple[Piece, ...]
    templates: tuple[TemplateCut, ...]
    folds_cut: tuple[tuple[int, float], ...]
    cut_twice: float
    stray_cuts: float
    stray_scores: float
    problems: tuple[str, ...]
    dust: int = 0

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def pieces_out(self) -> int:
        """Pieces that belong to a template (waste from holes not counted)."""
        return sum(1 for p in self.pieces if p.template >= 0)

    def tiny(self, width: float = MIN_PIECE_WIDTH) -> int:
        """Template pieces with no part as wide as `width` mm: too small to cut, hold or glue."""
        return sum(1 for p in self.pieces if p.template >= 0 and p.polygon.buffer(-width / 2).is_empty)

    @property
    def waste(self) -> int:
        """Pieces of scrap paper (from holes and closed bays) that fall out too."""
        return sum(1 for p in self.pieces if p.template == -1)


# ------------------------------------------------------------------ reading a cut file

def job_strokes(data: bytes, sheet: FabSheet, device: Device) -> list[BladeStroke]:
    """The tool-down strokes of a cut job, mapped back onto the sheet.

    Strokes are told apart by the pen and force the device was set to when they were
    drawn: the cut tool's settings are 'cut', the score tool's 'score'; a device whose two
    tools are set alike (a drag knife without force control) cuts with both: 'cut?'.
    """
    frame = Frame.of_sheet(sheet, device)
    same = device.cut.pen == device.score.pen and device.cut.force == device.score.force
    out = []
    for r in parse(data, device.protocol):
        pts = frame.to_sheet(r.points, device)
        if same:
            tool = "cut?"
        elif r.pen == device.cut.pen and (device.cut.force is None or r.force == device.cut.force):
            tool = "cut"
        else:
            tool = "score"
        out.append(BladeStroke(tool, pts))
    return out


def toolpath_strokes(paths: Iterable[tuple[str, np.ndarray]], same_tool: bool = False) -> list[BladeStroke]:
    """Strokes from (tool, (n, 2) sheet mm) pairs, e.g. plot.sheet_toolpaths or a DXF's layers."""
    return [BladeStroke("cut?" if same_tool else tool, np.asarray(p, dtype=np.float64)) for tool, p in paths]


# ------------------------------------------------------------------ geometry helpers

def sample_polyline(points: np.ndarray, step: float = STEP, closed: bool = False) -> np.ndarray:
    """Points at most `step` mm apart along a polyline (back to its start when `closed`).

    points : (n, 2) float64 -> (m, 2) float64, the vertices included
    """
    pts = np.vstack([points, points[:1]]) if closed else points
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + (b - a) * t)
    return np.vstack(out)


def _template_shapes(sheet: FabSheet) -> tuple[list[Polygon], list[list[np.ndarray]], list[list[np.ndarray]]]:
    """Per template: the union of its faces and tabs, its face triangles, its tab polygons."""
    face_of: dict[int, int] = {}
    for i, t in enumerate(sheet.templates):
        for f in np.asarray(t.faces).tolist():
            face_of[int(f)] = i
    tabs: list[list[np.ndarray]] = [[] for _ in sheet.templates]
    for tab in sheet.tabs:
        owner = face_of.get(int(tab.face))
        if owner is not None:
            tabs[owner].append(np.asarray(tab.polygon, dtype=np.float64))
    shapes, faces = [], []
    for i, t in enumerate(sheet.templates):
        tri = np.asarray(t.points, dtype=np.float64)
        faces.append(list(tri))
        parts = list(shapely.polygons(tri)) + [Polygon(p) for p in tabs[i]]
        # faces that share a side on paper may leave a rounding hairline between them: close it
        u = shapely.union_all(shapely.buffer(np.asarray(parts, dtype=object), 1e-6, join_style="mitre"))
        shapes.append(_valid(u.buffer(-1e-6, join_style="mitre")))
    return shapes, faces, tabs


def _valid(shape):
    """`shape` as a valid polygonal geometry: mitred offsets of a needle-sharp corner (a tab's
    corner on a thin face's corner) can cross themselves by a rounding step."""
    if shape.is_valid:
        return shape
    fixed = shapely.make_valid(shape)
    parts = [g for g in getattr(fixed, "geoms", [fixed]) if g.geom_type in ("Polygon", "MultiPolygon")]
    return shapely.union_all(parts) if parts else Polygon()


def _representative(poly: np.ndarray) -> shapely.Point:
    p = Polygon(poly)
    if p.area > 1e-12:
        return p.representative_point()
    return shapely.Point(*np.asarray(poly).mean(axis=0))


class _Segments:
    """Straight segments with a spatial index, for distances from many points at once.

    a, b : (k, 2) float64 segment ends"""

    def __init__(self, polylines):
        polylines = [np.asarray(p, dtype=np.float64) for p in polylines if len(p) >= 2]
        self.a = np.concatenate([p[:-1] for p in polylines]) if polylines else np.zeros((0, 2))
        self.b = np.concatenate([p[1:] for p in polylines]) if polylines else np.zeros((0, 2))
        lo, hi = np.minimum(self.a, self.b), np.maximum(self.a, self.b)
        self.tree = shapely.STRtree(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))

    def near(self, lo, hi, reach: float) -> np.ndarray:
        """Indices of segments whose box comes within `reach` of the box lo..hi."""
        if not len(self.a):
            return np.zeros(0, np.int64)
        return self.tree.query(shapely.box(lo[0] - reach, lo[1] - reach, hi[0] + reach, hi[1] + reach))

    def distance(self, points: np.ndarray, reach: float, chunk: int = 64) -> np.ndarray:
        """(m,) distance of each point to the nearest segment; inf beyond `reach`."""
        out = np.full(len(points), np.inf)
        for k in range(0, len(points), chunk):
            p = points[k:k + chunk]
            idx = self.near(p.min(axis=0), p.max(axis=0), reach)
            if len(idx):
                out[k:k + chunk] = _point_segment_distance(p, self.a[idx], self.b[idx]).min(axis=1)
        return out


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(m, k) distances of points p (m, 2) to segments a-b (k, 2)."""
    d = b - a
    length2 = np.maximum((d * d).sum(axis=1), 1e-300)
    t = np.clip(((p[:, None, :] - a[None]) * d[None]).sum(axis=2) / length2[None], 0.0, 1.0)
    q = a[None] + t[..., None] * d[None]
    return np.hypot(p[:, None, 0] - q[..., 0], p[:, None, 1] - q[..., 1])


# ------------------------------------------------------------------ the cut

def virtual_cut(sheet: FabSheet, strokes: Sequence[BladeStroke], device: Device | None = None,
                folds: dict[str, str] | None = None, kerf: float = KERF,
                area_tol: float = AREA_TOL) -> CutReport:
    """Cut `sheet` with `strokes` and report what falls out.

    Parameters
    ----------
    sheet : the fabricated sheet the cut file was made for
    strokes : the blade's strokes in sheet mm (:func:`job_strokes`)
    device : gives the overcut allowance, the perforation pattern and the position tolerance
    folds : what the job does with each fold role ('score', 'perforate' or 'skip'), as
      :func:`papertemplates.plot.fold_actions` gave it to the writer; default the device's
    kerf : mm of paper one cut removes
    """
    unit = device.unit_mm if device is not None else 0.01
    tol = unit + 1e-6
    overcut = device.overcut if device is not None else 0.0
    if folds is None:
        folds = dict(device.folds) if device is not None else {MOUNTAIN: "score", VALLEY: "score"}
    scored = {r for r, a in folds.items() if a in ("score", "perforate")}
    perforated = {r for r, a in folds.items() if a == "perforate"}
    problems: list[str] = []
    blade = [s for s in strokes if s.tool in ("cut", "cut?") and len(s.points) >= 2]
    scores = [s for s in strokes if s.tool == "score" and len(s.points) >= 2]

    shapes, faces, tabs = _template_shapes(sheet)
    pieces, dust = _without_dust(_pieces(sheet, blade, kerf), unit)
    owners = _assign(pieces, shapes, unit)
    piece_objs = tuple(Piece(p, o) for p, o in zip(pieces, owners))

    results = []
    for i, t in enumerate(sheet.templates):
        mine = [p for p, o in zip(pieces, owners) if o == i]
        expected = float(shapes[i].buffer(-kerf / 2, join_style="mitre").area)
        big = max(mine, key=lambda g: g.area) if mine else None
        # slits and perforation dashes inside the piece take no paper away: close them first
        area = float(big.buffer(kerf, quad_segs=2).buffer(-kerf, quad_segs=2).area) if big is not None else 0.0
        grown = big.buffer(kerf) if big is not None else None
        loose = sum(1 for tp in tabs[i] if grown is None or not grown.contains(_representative(tp)))
        cut_faces = sum(1 for tri in faces[i] if grown is None or not grown.contains(_representative(tri)))
        results.append(TemplateCut(int(t.index), len(mine), area, expected, loose, cut_faces))
        name = f"template {t.index + 1}"
        if len(mine) != 1:
            problems.append(f"{name}: {len(mine)} pieces fall out instead of 1")
        if loose:
            problems.append(f"{name}: {loose} of {len(tabs[i])} tabs cut loose")
        if cut_faces:
            problems.append(f"{name}: {cut_faces} of {len(faces[i])} faces cut off its piece")
        # a device places the blade to one step: over the perimeter that is the area it can miss by
        slack = max(area_tol * expected, float(shapes[i].length) * unit)
        if big is not None and expected > 0 and abs(area - expected) > slack:
            problems.append(f"{name}: the piece has {area:.1f} mm², its faces and tabs {expected:.1f} mm²")
    for p, o in zip(pieces, owners):
        if o == -2:
            c = p.representative_point()
            problems.append(f"a piece of {p.area:.2f} mm² falls out that is part of no single template "
                            f"(at {c.x:.1f}, {c.y:.1f} mm)")

    folds_cut = _folds_cut(sheet, blade, kerf, tol, perforated)
    for edge, mm, role in folds_cut:
        problems.append(f"{role} on mesh edge {edge}: the blade runs {mm:.2f} mm along it")
    twice = _cut_twice(blade, overcut, tol)
    if twice > 10 * tol:
        problems.append(f"{twice:.2f} mm cut twice beyond the overcut")
    stray_cut = _stray_cuts(sheet, blade, faces, tabs, tol + overcut, perforated)
    if stray_cut > 10 * tol:
        problems.append(f"{stray_cut:.2f} mm of cuts off every face and tab side")
    stray_score = _stray_scores(sheet, scores, scored, tol)
    if stray_score > 10 * tol:
        problems.append(f"{stray_score:.2f} mm of scoring off the folds the job scores")
    return CutReport(int(sheet.index), piece_objs, tuple(results),
                     tuple((e, mm) for e, mm, _ in folds_cut), twice, stray_cut, stray_score, tuple(problems), dust)


def _pieces(sheet: FabSheet, blade: list[BladeStroke], kerf: float) -> list[Polygon]:
    """The parts of the sheet the blade separates from the sheet's outer frame."""
    paper = box(0.0, 0.0, float(sheet.width), float(sheet.height))
    if not blade:
        return []
    lines = [LineString(s.points) for s in blade]
    gone = shapely.union_all(shapely.buffer(np.asarray(lines, dtype=object), kerf / 2, quad_segs=2))
    left = paper.difference(gone)
    parts = [g for g in shapely.get_parts(left) if g.geom_type == "Polygon" and not g.is_empty]
    edge = paper.exterior.buffer(kerf)
    # what still touches the paper's border stays in the machine as waste
    return [g for g in parts if not g.intersects(edge) and g.area > 0.25 * kerf * kerf]


def _without_dust(pieces: list[Polygon], unit: float) -> tuple[list[Polygon], int]:
    """The pieces, less paper dust: specks with no part one device step wide, where two cut
    lines meeting at a sharp corner cross after rounding to the device's step (a 0.1 mm step
    device nicks a few hundredths of a mm² off such a corner; the template's area check still
    sees what it loses)."""
    keep = [p for p in pieces if not p.buffer(-unit / 2, quad_segs=2).is_empty]
    return keep, len(pieces) - len(keep)


def _assign(pieces: list[Polygon], shapes: list[Polygon], unit: float) -> list[int]:
    """Template of each piece: the shape it overlaps most; -1 for waste (paper from a hole or a
    bay closed at a point, overlapping no template), -2 for a piece that takes part of a template."""
    tree = shapely.STRtree(shapes) if shapes else None
    out = []
    for p in pieces:
        best, best_a = -1, 0.0
        if tree is not None:
            for k in tree.query(p):
                a = shapes[int(k)].intersection(p).area
                if a > best_a:
                    best, best_a = int(k), a
        if best >= 0 and best_a > 0.5 * p.area:
            out.append(best)
        elif best_a <= max(0.01 * p.area, p.length * unit):
            out.append(-1)           # what overlaps is within the device's step of the outline
        else:
            out.append(-2)
    return out


def _folds_cut(sheet: FabSheet, blade, kerf, tol, perforated) -> list[tuple[int, float, str]]:
    """Folds and tab hinges the blade runs along: (edge, mm, role) each.

    A fold the job perforates may be cut along up to its dashes, as long as bridges
    remain (at least a third of its length uncut)."""
    folds = [s for s in sheet.strokes if s.role in FOLD_ROLES and len(s.points) >= 2]
    if not folds or not blade:
        return []
    cuts = _Segments([s.points for s in blade])
    # lines that may leave a fold's end: the cuts, as the blade runs them and as the sheet draws
    # them (rounded to the device's step, a cut of 2 mm beside a needle's tip turns by degrees
    # and can look like one running along the fold), and the folds the blade perforates (their
    # dashes start half a gap from the shared corner)
    drawn = [s.points for s in sheet.strokes if s.role == CUT and len(s.points) >= 2]
    leaving = _Segments([s.points for s in blade] + drawn + [s.points for s in folds if s.role in perforated])
    out = []
    near = tol + kerf / 2
    for s in folds:
        pts = np.asarray(s.points, dtype=np.float64)
        length = float(np.hypot(*np.diff(pts, axis=0).T).sum())
        # the fold's ends meet cut lines by design, at any angle: look only where a cut that
        # meets an end has left the fold by more than the kerf
        t0 = _end_trim(pts[0], pts[1] - pts[0], leaving, near, tol)
        t1 = _end_trim(pts[-1], pts[-2] - pts[-1], leaving, near, tol)
        # a fold between two lines meeting it at an acute corner is narrower than the blade near
        # that corner, whatever the cut does: only what lies beyond both corners counts
        t0, t1 = min(t0, length / 2), min(t1, length / 2)
        samples = sample_polyline(pts, min(STEP / 5, length / 50))
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(samples, axis=0).T))])
        inside = (along > t0) & (along < along[-1] - t1)
        if s.role not in perforated and not inside.any():
            continue
        if s.role in perforated:
            # a perforation keeps paper bridges between its dashes, over the whole fold
            d = cuts.distance(samples, near)
            covered = float(np.mean(d <= near)) * length
            if covered > PERFORATION_MAX * length:
                out.append((int(s.edge), covered, s.role))
            continue
        d = cuts.distance(samples[inside], near)
        covered = float(np.mean(d <= near)) * (length - t0 - t1)
        if covered > ALONG_MIN:
            out.append((int(s.edge), covered, s.role))
    return out


def _end_trim(end: np.ndarray, direction: np.ndarray, lines: _Segments, near: float, tol: float) -> float:
    """How far along a fold from `end` a line leaving that end stays within `near`.

    direction : (2,) along the fold, away from `end`; lines : the cut (and perforated) segments."""
    trim = END_TRIM
    u = direction / max(float(np.hypot(*direction)), 1e-300)
    idx = lines.near(end, end, tol)
    seg_a, seg_b = lines.a[idx], lines.b[idx]
    for p, q in ((seg_a, seg_b), (seg_b, seg_a)):
        at = np.hypot(*(p - end).T) <= tol
        if not at.any():
            continue
        w = q[at] - p[at]
        ln = np.hypot(*w.T)
        ok = ln > tol
        if not ok.any():
            continue
        cos = (w[ok] @ u) / ln[ok]
        sin = np.sqrt(np.maximum(0.0, 1.0 - cos * cos))
        # lines leaving the fold's end at an angle below 90 degrees run beside it for near / sin;
        # one leaving within ALONG_ANGLE of it runs along it: that is a cut fold, not a corner
        ahead = (cos > 0) & (sin > math.sin(math.radians(ALONG_ANGLE)))
        if ahead.any():
            trim = max(trim, float(np.max(2 * near / np.maximum(sin[ahead], 1e-3))))
    return trim


def _cut_twice(blade: list[BladeStroke], overcut: float, tol: float) -> float:
    """Length (mm) cut more than once, less each closed path's overcut."""
    if not blade:
        return 0.0
    total = 0.0
    allowance = 0.0
    lines = []
    for s in blade:
        pts = np.round(np.asarray(s.points, dtype=np.float64) / tol) * tol
        seg = np.hypot(*np.diff(pts, axis=0).T)
        total += float(seg.sum())
        lines.append(LineString(pts))
        if len(pts) > 2 and np.any(np.hypot(*(pts[1:] - pts[0]).T) <= tol):
            allowance += overcut + tol
        allowance += _apex_allowance(pts, tol)
    covered = shapely.union_all(shapely.set_precision(np.asarray(lines, dtype=object), tol)).length
    return max(0.0, total - float(covered) - allowance)


#: radians: a path that turns back sharper than this retraces its own line (a doubled stroke),
#: not two sides of a slit
RETRACE_ANGLE = math.radians(0.1)


def _apex_allowance(pts: np.ndarray, tol: float) -> float:
    """mm that the two legs of each sharp turn of a path lie within `tol` of each other: at the
    tip of a narrow slit the blade goes in along one side and out along the other, and near the
    tip the two sides are one line at the device's step (at an angle a the legs stay within tol
    for tol / (2 sin(a/2)) mm). A path that turns straight back along itself gets none.

    pts : (n, 2) float64 mm, the path as rounded to the device's step
    """
    if len(pts) < 3:
        return 0.0
    u, v = pts[:-2] - pts[1:-1], pts[2:] - pts[1:-1]
    lu, lv = np.hypot(*u.T), np.hypot(*v.T)
    ok = (lu > 0) & (lv > 0)
    cos = np.einsum("ij,ij->i", u[ok], v[ok]) / (lu[ok] * lv[ok])
    a = np.arccos(np.clip(cos, -1.0, 1.0))
    sharp = (a < math.pi / 2) & (a >= RETRACE_ANGLE)
    near = tol / (2.0 * np.sin(a[sharp] / 2.0))
    return float(np.minimum(near, np.minimum(lu[ok][sharp], lv[ok][sharp])).sum())


def _stray_cuts(sheet: FabSheet, blade, faces, tabs, tol, perforated) -> float:
    """mm of blade strokes farther than `tol` from every face side, tab side and perforated fold."""
    if not blade:
        return 0.0
    polylines = [np.vstack([tri, tri[:1]]) for tri_list in faces for tri in tri_list]
    polylines += [np.vstack([tp, tp[:1]]) for tab_list in tabs for tp in tab_list]
    polylines += [s.points for s in sheet.strokes if s.role in perforated and len(s.points) >= 2]
    if not polylines:
        return float(sum(LineString(s.points).length for s in blade))
    return _off(blade, _Segments(polylines), tol)


def _stray_scores(sheet: FabSheet, scores, scored, tol) -> float:
    if not scores:
        return 0.0
    ok = [s.points for s in sheet.strokes if s.role in scored and len(s.points) >= 2]
    if not ok:
        return float(sum(LineString(s.points).length for s in scores))
    return _off(scores, _Segments(ok), tol)


def _off(strokes, allowed, tol) -> float:
    off = 0.0
    for s in strokes:
        pts = sample_polyline(np.asarray(s.points, dtype=np.float64))
        d = allowed.distance(pts, 2 * tol)
        steps = np.hypot(*np.diff(pts, axis=0).T)
        bad = (d[1:] > tol) & (d[:-1] > tol)
        off += float(steps[bad].sum())
    return off


def describe(reports: Sequence[CutReport]) -> str:
    """One line per sheet: pieces that fall out against templates, and the first problems."""
    lines = []
    for r in reports:
        head = f"sheet {r.sheet + 1}: {r.pieces_out} pieces for {len(r.templates)} templates"
        lines.append(head + ("" if r.ok else ": " + "; ".join(r.problems[:5])
                             + (f" (+{len(r.problems) - 5} more)" if len(r.problems) > 5 else "")))
    return "\n".join(lines)


__all__ = [
    "AREA_TOL",
    "KERF",
    "BladeStroke",
    "CutReport",
    "Piece",
    "TemplateCut",
    "describe",
    "job_strokes",
    "toolpath_strokes",
    "virtual_cut",
]
