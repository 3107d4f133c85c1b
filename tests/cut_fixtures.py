"""Hand-built fabricated sheets for the cutter tests (a cube net in mm, tabs joined in),
and helpers the simulator and driver tests share."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from papertemplates import sim

from papertemplates.drawing import CUT, FLAT, MOUNTAIN, VALLEY
from papertemplates.fabricate.model import Fabrication, FabSheet, FabTemplate, Stroke, Tab
from papertemplates.fabricate.registration import registration_marks
from papertemplates.verify.cut import sample_polyline

A4 = (210.0, 297.0)


def _tab(a, b, width=6.0, inset=0.3):
    """Trapezoid on the right of a->b (outside of a counter-clockwise-on-screen... y-down loop)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    n = np.array([d[1], -d[0]]) / np.hypot(*d)
    return [a, a + d * inset + n * width, b - d * inset + n * width, b]


def cube_template(x0: float, y0: float, s: float = 30.0, tabs=(0, 2, 5, 8, 11, 13, 16)):
    """A cube's cross net with its top-left grid corner at (x0, y0).

    Returns (outline (n, 2), faces points (6, 3, 2)... simplified, fold strokes, tab polygons).
    """
    cells = [(1, 0), (0, 1), (1, 1), (2, 1), (3, 1), (1, 2)]
    # boundary of the cross, clockwise on screen (y down): walk the grid corners
    corners = [(1, 0), (2, 0), (2, 1), (3, 1), (4, 1), (4, 2), (3, 2), (2, 2), (2, 3), (1, 3),
               (1, 2), (0, 2), (0, 1), (1, 1)]
    # split long straight runs so each boundary edge is one face side
    ring = []
    for k in range(len(corners)):
        a, b = np.array(corners[k], float), np.array(corners[(k + 1) % len(corners)], float)
        steps = int(round(np.abs(b - a).sum()))
        for t in range(steps):
            ring.append(a + (b - a) * t / steps)
    ring = np.array(ring) * s + [x0, y0]
    outline, tab_polys = [], []
    for k in range(len(ring)):
        a, b = ring[k], ring[(k + 1) % len(ring)]
        if k in tabs:
            poly = _tab(a, b)
            tab_polys.append(np.array(poly))
            outline.extend(poly[:-1])
        else:
            outline.append(a)
    outline = np.array(outline)
    folds = []
    g = lambda p: np.array(p, float) * s + [x0, y0]  # noqa: E731
    for (p, q), role in [(((1, 1), (2, 1)), VALLEY), (((1, 2), (2, 2)), VALLEY),
                         (((1, 1), (1, 2)), MOUNTAIN), (((2, 1), (2, 2)), MOUNTAIN),
                         (((3, 1), (3, 2)), FLAT)]:
        folds.append(Stroke(np.array([g(p), g(q)]), False, role, edge=len(folds), angle=90.0))
    tri = np.array([[g(c), g((c[0] + 1, c[1])), g((c[0], c[1] + 1))] for c in cells])
    return outline, tri, folds, tab_polys


def cube_sheet(index: int = 0, registered: bool = False, hole: bool = True,
               shift: tuple[float, float] = (0.0, 0.0)) -> FabSheet:
    W, H = A4
    outline, tri, folds, tab_polys = cube_template(40.0 + shift[0], 50.0 + shift[1])
    strokes = [Stroke(outline, True, CUT)]
    strokes += folds
    # an inner slit (a seam inside the template) and a hole (closed inner cut)
    strokes.append(Stroke(np.array([[65.0, 110.0], [75.0, 118.0]]), False, CUT, edge=40))
    if hole:
        strokes.append(Stroke(np.array([[100.0, 100.0], [108.0, 100.0], [104.0, 106.0]]), True, CUT))
    # a second, small template: a triangle with one tab
    t2 = np.array([[60.0, 200.0], [120.0, 200.0], [90.0, 240.0]])
    t2_out = np.vstack([t2[:1], _tab(t2[0], t2[1])[1:3], t2[1:]])
    strokes.append(Stroke(t2_out, True, CUT))
    templates = (
        FabTemplate(0, np.arange(6), tri, outline),
        FabTemplate(1, np.array([6]), t2[None], t2_out, attaches_to=((0, (1,)),)),
    )
    tabs = tuple(Tab(seam=i, edge=i, face=0, polygon=p) for i, p in enumerate(tab_polys))
    fills, reg = (), None
    if registered:
        mstrokes, mfills, reg = registration_marks(W, H)
        strokes += list(mstrokes)
        fills = tuple(mfills)
    return FabSheet(index=index, width=W, height=H, printable=(10.0, 10.0, W - 10.0, H - 10.0),
                    templates=templates, tabs=tabs, strokes=tuple(strokes), fills=fills, labels=(),
                    registration=reg)


def cube_fabrication(n_sheets: int = 1, registered: bool = False) -> Fabrication:
    return Fabrication("cube", 1.0, tuple(cube_sheet(i, registered) for i in range(n_sheets)))


def tiny_sheet(registered: bool = False, offset: float = 0.0) -> FabSheet:
    """One 10 mm square template with a tab on top, a valley, a mountain, a flat fold and a slit."""
    W, H = A4
    if offset:
        s = tiny_sheet(registered)
        move = lambda p: np.asarray(p) + offset  # noqa: E731
        return FabSheet(s.index, W, H, s.printable,
                        tuple(FabTemplate(t.index, t.faces, move(t.points), move(t.outline)) for t in s.templates),
                        tuple(Tab(t.seam, t.edge, t.face, move(t.polygon)) for t in s.tabs),
                        tuple(Stroke(move(k.points), k.closed, k.role, k.edge, k.angle) if k.role != "mark" else k
                              for k in s.strokes), s.fills, (), registration=s.registration)
    outline = np.array([[10, 10], [12, 7], [18, 7], [20, 10], [20, 20], [10, 20]], float)
    strokes = (
        Stroke(outline, True, CUT),
        Stroke(np.array([[10, 10], [20, 20]], float), False, VALLEY, edge=1, angle=90),
        Stroke(np.array([[10, 20], [20, 10]], float), False, MOUNTAIN, edge=2, angle=-90),
        Stroke(np.array([[15, 10], [15, 20]], float), False, FLAT, edge=3, angle=1),
        Stroke(np.array([[12, 15], [14, 15]], float), False, CUT, edge=4),
    )
    tri = np.array([[[10, 10], [20, 10], [20, 20]], [[10, 10], [20, 20], [10, 20]]], float)
    fills, reg, marks = (), None, ()
    if registered:
        marks, fills, reg = registration_marks(W, H)
    return FabSheet(0, W, H, (10.0, 10.0, W - 10, H - 10), (FabTemplate(0, np.arange(2), tri, outline),),
                    (Tab(0, 0, 0, np.array([[10, 10], [12, 7], [18, 7], [20, 10]], float)),),
                    strokes + tuple(marks), tuple(fills), (), registration=reg)


# ------------------------------------------------------------------ round trip

def _seg_dist(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points p (m, 2) to every segment a->b (k, 2): (m, k)"""
    d = b - a
    L = np.maximum((d * d).sum(1), 1e-30)
    t = np.clip(((p[:, None, :] - a[None]) * d[None]).sum(2) / L[None], 0.0, 1.0)
    q = a[None] + t[..., None] * d[None]
    return np.hypot(*(p[:, None, :] - q).transpose(2, 0, 1))


def sample(points: np.ndarray, closed: bool, step: float = 0.5) -> np.ndarray:
    return sample_polyline(points, step, closed)


def segments(strokes) -> tuple[np.ndarray, np.ndarray]:
    a = [s[:-1] for s in strokes if len(s) >= 2]
    b = [s[1:] for s in strokes if len(s) >= 2]
    if not a:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.vstack(a), np.vstack(b)


def recorded_on_sheet(recorded, sheet, device):
    """Recorded device strokes -> (tool, (n, 2) sheet mm) with tool 'cut'/'score' by pen and force."""
    from papertemplates.plot import Frame
    frame = Frame.of_sheet(sheet, device)
    out = []
    for r in recorded:
        pts = frame.to_sheet(r.points, device)
        is_cut = (r.pen == device.cut.pen and r.force == device.cut.force)
        if device.cut.pen == device.score.pen and device.cut.force == device.score.force:
            is_cut = None       # same tool: cannot tell apart
        out.append(("cut" if is_cut else "score" if is_cut is False else "any", pts))
    return out


def check_round_trip(sheet, device, recorded) -> None:
    """Every cut and score stroke of `sheet` is in `recorded` within one device unit; tabs are cut."""
    from papertemplates.drawing import CUT, MOUNTAIN, VALLEY
    tol = device.unit_mm * 1.0 + 1e-9
    rec = recorded_on_sheet(recorded, sheet, device)
    cut_a, cut_b = segments([p for t, p in rec if t in ("cut", "any")])
    score_a, score_b = segments([p for t, p in rec if t in ("score", "any")])
    all_a, all_b = segments([p for _, p in rec])
    for s in sheet.strokes:
        if np.ptp(s.points, axis=0).max() < device.unit_mm:
            continue        # smaller than one device step: nothing a blade can cut
        if s.role == CUT:
            samples = sample(s.points, s.closed)
            d = _seg_dist(samples, cut_a, cut_b).min(1)
            assert d.max() <= tol, f"cut stroke missing: {d.max():.4f} mm from the recorded cuts"
        elif s.role in (MOUNTAIN, VALLEY):
            action = device.folds[s.role]
            if action == "skip":
                continue
            if action == "perforate":
                # every recorded dash near this fold lies on it; together they cover their share
                L = np.hypot(*np.diff(s.points, axis=0).T).sum()
                samples = sample(s.points, False, step=0.1)
                d = _seg_dist(samples, score_a, score_b).min(1)
                covered = np.mean(d <= tol)
                perf = device.score.perforation
                if L > 3 * (perf.cut + perf.gap):
                    assert covered >= 0.8 * perf.cut / (perf.cut + perf.gap), (covered, L)
                else:
                    assert covered * L >= min(L, perf.cut) * 0.8, (covered, L)
                continue
            a, b = (cut_a, cut_b) if action == "cut" else (score_a, score_b)
            d = _seg_dist(sample(s.points, False), a, b).min(1)
            assert d.max() <= tol, f"{s.role} fold missing: {d.max():.4f} mm from the recorded scores"
    # tabs: their outer corners lie on a recorded cut (the tab is part of the outline, not cut off)
    for tab in sheet.tabs:
        if np.ptp(tab.polygon, axis=0).max() < device.unit_mm:
            continue
        d = _seg_dist(tab.polygon, cut_a, cut_b).min(1)
        assert d.max() <= tol, "a tab corner is not on the cut outline"
    # nothing recorded away from the sheet's cut and score geometry (no marks, no flat folds cut)
    wanted = [s for s in sheet.strokes if s.role == CUT or
              (s.role in (MOUNTAIN, VALLEY) and device.folds[s.role] != "skip")]
    ga, gb = segments([np.vstack([s.points, s.points[:1]]) if s.closed else s.points for s in wanted])
    for _, p in rec:
        d = _seg_dist(sample(p, False, step=1.0), ga, gb).min(1)
        assert d.max() <= tol + device.overcut + 1e-6, f"stray stroke {d.max():.3f} mm off the geometry"


# ------------------------------------------------------------------ simulator and strokes

TOY_H = "tests/devices/toy-hpgl.yaml"
TOY_G = "tests/devices/toy-gpgl.yaml"


@pytest.fixture
def fresh_sim():
    """The sim:// handler registered, and no simulated device left over from another test."""
    sim.register()
    sim.forget()
    yield
    sim.forget()


def segment_counts(strokes, nd=6) -> Counter:
    """How often each straight segment (rounded to `nd` decimals, either direction) occurs in strokes."""
    c = Counter()
    for s in strokes:
        p = np.round(s.points, nd)
        for a, b in zip(p[:-1], p[1:]):
            if np.any(a != b):
                c[tuple(sorted((tuple(a), tuple(b))))] += 1
    return c
