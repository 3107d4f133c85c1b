"""Tool paths of one sheet: what to cut and score, in which order, in device units.

The :class:`PlotBackend` receives a sheet through the drawing protocol
(:mod:`papertemplates.drawing`), ignores text and fills, and sorts each stroke
by role into scores, inner cuts and outlines. Sheet millimetres become device
units here and only here (:class:`Frame`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..devices import Device
from ..drawing import CUT, FLAT, MOUNTAIN, TAB_HINGE, VALLEY, Batches, FillStyle, LineStyle
from ..errors import ConfigError, PapertemplatesError


class PlotError(PapertemplatesError):
    """A sheet cannot be written for this device (e.g. it does not fit the cutting area)."""


FOLD_ROLES = (MOUNTAIN, VALLEY, FLAT, TAB_HINGE)


def fold_actions(device: Device, score: tuple[str, ...] | None = None) -> dict[str, str]:
    """What a cut job does with each fold role: 'score', 'perforate', 'cut' or 'skip'.

    Without `score` the device's own choice stands. With it (the profile's
    ``folds.score``: the fold roles a person wants worked) those roles are scored the
    way the device scores (perforated where the device can only perforate) and every
    other role is skipped. A tab hinge is never cut: that would cut the tab off.
    """
    dev = dict(device.folds)
    if score is None:
        out = {r: dev.get(r, "skip") for r in FOLD_ROLES}
    else:
        how = "perforate" if "perforate" in dev.values() and "score" not in dev.values() else "score"
        out = {r: ((dev.get(r) if dev.get(r) not in (None, "skip") else how) if r in score else "skip")
               for r in FOLD_ROLES}
    if out[TAB_HINGE] == "cut":
        out[TAB_HINGE] = "skip"
    return out


@dataclass(frozen=True)
class ToolPath:
    """points : (n, 2) float64 mm on the sheet; tool 'cut' or 'score'; kind 'score'|'inner'|'outline'."""

    points: np.ndarray
    closed: bool
    tool: str
    kind: str


@dataclass(frozen=True)
class Frame:
    """The coordinate frame of a cut file on one sheet: where the device's 0,0 is and which way it counts.

    origin : (x, y) mm on the sheet of the device's 0,0 (the registration square's corner, or
      the point the device file's ``frame`` documents)
    axes : page directions (unit vectors, page coordinates x right, y down) of the device's
      first and second coordinate
    width, height : mm, the registration frame or the sheet
    registered : coordinates count from print-and-cut marks the device finds itself
    """

    origin: tuple[float, float]
    axes: tuple[tuple[float, float], tuple[float, float]]
    width: float
    height: float
    registered: bool = False

    @staticmethod
    def of_sheet(sheet, device: Device) -> Frame:
        """The registration frame when the sheet has marks and the device reads them, else the
        device's documented origin on the sheet; axes as the device file documents them."""
        axes = device.frame.directions()
        reg = sheet.registration
        if reg is not None and device.registration:
            return Frame((float(reg.origin[0]), float(reg.origin[1])), axes, float(reg.width),
                         float(reg.height), True)
        return Frame(device.frame.origin_on(float(sheet.width), float(sheet.height)), axes,
                     float(sheet.width), float(sheet.height), False)

    def matrix(self) -> np.ndarray:
        """(2, 2) float64: rows are the page directions of the device's first and second axis."""
        return np.asarray(self.axes, dtype=np.float64)

    def to_device(self, points: np.ndarray, device: Device) -> np.ndarray:
        """points : (n, 2) float64 sheet mm -> (n, 2) int64 device units, device axis order"""
        return np.rint(self.to_device_float(points, device)).astype(np.int64)

    def to_device_float(self, points: np.ndarray, device: Device) -> np.ndarray:
        """points : (n, 2) float64 sheet mm -> (n, 2) float64 device units (not rounded)"""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2) - np.asarray(self.origin)
        return (p @ self.matrix().T) / device.unit_mm

    def to_sheet(self, units: np.ndarray, device: Device) -> np.ndarray:
        """Inverse of :meth:`to_device`: (n, 2) device units -> (n, 2) float64 sheet mm"""
        q = np.asarray(units, dtype=np.float64).reshape(-1, 2) * device.unit_mm
        # the axes are orthonormal: the inverse is the transpose
        return q @ self.matrix() + np.asarray(self.origin)


def points_in_polygon(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd test. points : (m, 2), poly : (n, 2) -> (m,) bool"""
    px, py = points[:, 0:1], points[:, 1:2]
    a, b = poly, np.roll(poly, -1, axis=0)
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    crosses = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = ax + (py - ay) * (bx - ax) / (by - ay)
    return np.count_nonzero(crosses & (px < xint), axis=1) % 2 == 1


class PlotBackend(Batches):
    """Collects the cut and score paths of one page (a :class:`~papertemplates.drawing.Backend`).

    Text and fills are ignored; CUT strokes are cut, fold strokes scored,
    perforated, cut or skipped as ``folds`` says (from the device, or the profile).
    """

    def __init__(self, folds: dict):
        self.folds = dict(folds)
        self.pages: list[list[ToolPath]] = []
        self._page: list[ToolPath] | None = None

    def begin_page(self, width: float, height: float, title: str) -> None:
        self._page = []

    def _current(self) -> list[ToolPath]:
        if self._page is None:
            raise PapertemplatesError("PlotBackend: a primitive outside begin_page/end_page")
        return self._page

    def polyline(self, points: np.ndarray, closed: bool, role: str, style: LineStyle | None = None) -> None:
        pts = np.asarray(points, dtype=np.float64)
        if len(pts) < 2:
            return
        if role == CUT:
            self._current().append(ToolPath(pts, closed, "cut", "cut"))
        elif role in FOLD_ROLES:
            action = self.folds.get(role, "skip")
            if action == "skip":
                return
            tool = "cut" if action == "cut" else "score"
            kind = "perforate" if action == "perforate" else "score"
            self._current().append(ToolPath(pts, closed, tool, kind if action != "cut" else "inner"))
        # marks and decoration are printed, never cut

    def polygon(self, points, role, fill: FillStyle | None = None, edge: LineStyle | None = None) -> None:
        return None

    def text(self, text, x, y, size, angle, role, anchor="middle") -> None:
        return None

    def end_page(self) -> None:
        self.pages.append(_classify(self._current()))
        self._page = None

    def finish(self) -> bytes:
        return b""


def _area(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _classify(paths: list[ToolPath]) -> list[ToolPath]:
    """Closed cuts inside another closed cut are holes (inner cuts); the rest are outlines."""
    closed = [p for p in paths if p.kind == "cut" and p.closed]
    boxes = (np.array([np.concatenate([q.points.min(0), q.points.max(0)]) for q in closed])
             if closed else np.zeros((0, 4)))
    index = {id(q): k for k, q in enumerate(closed)}
    out = []
    for p in paths:
        if p.kind != "cut":
            out.append(p)
            continue
        kind = "inner"
        if p.closed:
            x, y = p.points[0]
            # only outlines whose bounding box holds the probe can contain it
            cand = np.nonzero((boxes[:, 0] <= x) & (x <= boxes[:, 2]) & (boxes[:, 1] <= y) & (y <= boxes[:, 3]))[0]
            me = index[id(p)]
            # a hole has (most of) its vertices inside a larger outline; outlines of
            # neighbouring templates may touch but never hold each other
            area = _area(p.points)
            inside = any(_area(closed[k].points) > area and
                         points_in_polygon(p.points, closed[k].points).mean() > 0.5
                         for k in cand if k != me)
            kind = "inner" if inside else "outline"
        out.append(ToolPath(p.points, p.closed, "cut", kind))
    return out


def draw_sheet(sheet, backend) -> None:
    """Walk one FabSheet's strokes and fills through a drawing backend.

    The cut strokes are the whole cut: nothing else (template outlines included) is added
    here, so what is printed solid is exactly what the blade cuts."""
    backend.begin_page(sheet.width, sheet.height, f"sheet {sheet.index}")
    for s in sheet.strokes:
        backend.polyline(s.points, s.closed, s.role, LineStyle())
    for f in sheet.fills:
        backend.polygon(f.points, f.role, FillStyle(), None)
    backend.end_page()


# ------------------------------------------------------------ path shaping

def perforate(points: np.ndarray, closed: bool, cut: float, gap: float) -> list[np.ndarray]:
    """Split a polyline into dashes `cut` mm long, `gap` mm apart. -> list of (k, 2)"""
    pts = np.vstack([points, points[:1]]) if closed else points
    seg = np.hypot(*np.diff(pts, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
    if total <= 0:
        return []
    period = cut + gap
    # whole dashes only, centred, with at least half a gap of paper at each end: the ends
    # meet the outline, and a dash there would cut the fold through (a fold shorter than one
    # period is left for the person to crease)
    n = int(total // period)
    lead = (total - (n * period - gap)) / 2.0
    dashes = []
    for k in range(n):
        a = lead + k * period
        b = min(a + cut, total)
        a = max(a, 0.0)
        inner = (s > a) & (s < b)
        ts = np.concatenate([[a], s[inner], [b]])
        xy = np.stack([np.interp(ts, s, pts[:, 0]), np.interp(ts, s, pts[:, 1])], axis=1)
        dashes.append(xy)
    return dashes


def with_overcut(points: np.ndarray, overcut: float) -> np.ndarray:
    """A closed path as an open one that returns to its start and runs `overcut` mm further."""
    loop = np.vstack([points, points[:1]])
    if overcut <= 0:
        return loop
    extra = [points[0]]
    left = overcut
    for k in range(1, len(loop)):
        a, b = loop[k - 1], loop[k]
        d = float(np.hypot(*(b - a)))
        if d >= left:
            extra.append(a + (b - a) * (left / d) if d > 0 else b)
            break
        extra.append(b)
        left -= d
    return np.vstack([loop, np.array(extra[1:])])


def order_paths(paths: list[ToolPath], start: np.ndarray) -> tuple[list[tuple[ToolPath, np.ndarray]], np.ndarray]:
    """Greedy nearest neighbour: open paths may run backwards, closed ones start at their nearest vertex.

    Returns each path with its points in cutting order ((n, 2) float64; closed paths rotated,
    not yet closed), in the order cut, and the end point.
    """
    out: list[tuple[ToolPath, np.ndarray]] = []
    cur = np.asarray(start, dtype=np.float64)
    if not paths:
        return out, cur
    # candidate entry points: both ends of open paths, every vertex of closed ones
    entries = [np.arange(len(p.points)) if p.closed else np.array([0, len(p.points) - 1]) for p in paths]
    owner = np.concatenate([np.full(len(idx), i) for i, idx in enumerate(entries)])
    vertex = np.concatenate(entries)
    pts = np.concatenate([p.points[idx] for p, idx in zip(paths, entries)])
    alive = np.ones(len(paths), dtype=bool)
    for _ in range(len(paths)):
        d = np.hypot(pts[:, 0] - cur[0], pts[:, 1] - cur[1])
        d[~alive[owner]] = np.inf
        j = int(np.argmin(d))
        i, v = int(owner[j]), int(vertex[j])
        alive[i] = False
        p = paths[i]
        if p.closed:
            seq = np.roll(p.points, -v, axis=0)
            cur = seq[0]
        else:
            seq = p.points if v == 0 else p.points[::-1]
            cur = seq[-1]
        out.append((p, seq))
    return out, cur


def sheet_toolpaths(sheet, device: Device, folds: dict | None = None
                    ) -> tuple[list[tuple[str, np.ndarray]], Frame]:
    """The ordered tool paths of one sheet.

    Returns ([(tool, points (n, 2) sheet mm)], frame): scores first, then inner
    cuts, then outlines; each group in nearest-neighbour order, closed paths
    closed (with the device's overcut).
    """
    backend = PlotBackend(folds if folds is not None else device.folds)
    draw_sheet(sheet, backend)
    paths = backend.pages[0]
    frame = Frame.of_sheet(sheet, device)
    cur = np.asarray(frame.origin, dtype=np.float64)
    result: list[tuple[str, np.ndarray]] = []
    for kinds, tool in ((("score", "perforate"), "score"), (("inner",), "cut"), (("outline",), "cut")):
        group = [p for p in paths if p.kind in kinds]
        ordered, cur = order_paths(group, cur)
        for p, seq in ordered:
            if p.kind == "perforate":
                perf = device.score.perforation
                if perf is None:
                    raise ConfigError(f"{device.name}: folds: 'perforate' needs tools.score.perforation (cut, gap)")
                for dash in perforate(seq, p.closed, perf.cut, perf.gap):
                    result.append((tool, dash))
                continue
            if p.closed:
                seq = with_overcut(seq, device.overcut if p.tool == "cut" else 0.0)
            result.append((p.tool, seq))
    _check_area(result, frame, sheet, device)
    return result, frame


def _check_area(paths, frame: Frame, sheet, device: Device) -> None:
    """Refuse a sheet whose cut paths leave what the device reaches from its origin (device.area)."""
    if not paths:
        return
    allp = np.concatenate([p for _, p in paths])
    dev = frame.to_device_float(allp, device) * device.unit_mm
    lo, hi = dev.min(axis=0), dev.max(axis=0)
    reach = np.asarray(device.area)
    eps = device.unit_mm
    bad = [k for k in (0, 1) if lo[k] < -eps or hi[k] > reach[k] + eps]
    if not bad:
        return
    k = bad[0]
    axis, page_dir = "xy"[k], device.frame.axes[k]
    # the page region the device reaches, to say which part of the sheet is out of reach
    corners = frame.to_sheet(np.array([[0.0, 0.0], reach]) / device.unit_mm, device)
    (x0, y0), (x1, y1) = corners.min(axis=0), corners.max(axis=0)
    raise PlotError(
        f"sheet {sheet.index + 1}: the cut paths run {lo[k]:.1f}..{hi[k]:.1f} mm along the {device.name}'s "
        f"{axis} axis (page {page_dir}) but it reaches only 0..{reach[k]:g} mm from its origin "
        f"({device.source}: area.{axis}); on this sheet it reaches x {x0:.1f}..{x1:.1f}, y {y0:.1f}..{y1:.1f} mm: "
        "keep the templates inside (larger paper.margins) or use another device")
