"""Realistic FabSheets for the writer tests, built from a real unfolding.

A deliberately plain stand-in for the fabrication stage (tabs on one side of
every seam without overlap repair, labels at fixed offsets), enough to exercise
every writer path: cut outlines with tabs joined in, mountain/valley/flat folds,
hex vertex labels, seam ids on both sides, template numbers.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon

from papertemplates.drawing import CUT, FLAT, MOUNTAIN, TAB, VALLEY
from papertemplates.fabricate.model import Fabrication, FabSheet, FabTemplate, Fill, Label, Stroke, Tab
from papertemplates.layout import pack
from papertemplates.mesh import Mesh, load_mesh, mesh_from_arrays
from papertemplates.unfold import unfold
from papertemplates.unfold.net import Sheet

FLIP = {"0": "0", "1": "1", "6": "9", "8": "8", "9": "6"}


def reads_upside_down(text: str) -> bool:
    """True when the text turned half round reads as a (possibly different) number: 6/9, 66, 99."""
    return all(c in FLIP for c in text) and any(c in "69" for c in text)


def scaled(mesh: Mesh, size_mm: float) -> tuple[Mesh, float]:
    """The mesh scaled so its largest extent is `size_mm`, and the scale (mm per unit)."""
    k = size_mm / float(np.ptp(mesh.vertices, axis=0).max())
    return mesh_from_arrays(mesh.vertices * k, mesh.faces, name=mesh.name), k


def cube_mesh() -> Mesh:
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    f = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    return mesh_from_arrays(v, np.array(f), name="cube")


def build(mesh: Mesh, size_mm: float = 80.0, paper=(210.0, 297.0), margin: float = 10.0,
          tab_width: float = 5.0, flat_deg: float = 2.0, one_per_sheet: bool = False):
    """(Fabrication, mesh_mm) of `mesh` scaled to `size_mm`, on paper of `paper` mm."""
    mesh_mm, k = scaled(mesh, size_mm)
    pw, ph = paper[0] - 2 * margin, paper[1] - 2 * margin
    net = unfold(mesh_mm, Sheet(pw - 2 * tab_width, ph - 2 * tab_width))
    ftemp = net.face_template()
    parent_face = {}
    for t in net.templates:
        for i, p in enumerate(t.parent):
            if p >= 0:
                parent_face[int(t.faces[i])] = int(t.faces[p])

    # seams: every edge that is not a parent-child fold; ids 1.. in edge order
    fold_edge = set()
    for f, p in parent_face.items():
        for s in range(3):
            if mesh_mm.neighbor[f, s] == p:
                fold_edge.add(int(mesh_mm.face_edges[f, s]))
    edge_face = {}
    for f in range(mesh_mm.n_faces):
        for e in mesh_mm.face_edges[f]:
            edge_face.setdefault(int(e), []).append(f)
    seam_id, tab_face = {}, {}
    for e in range(len(mesh_mm.edges)):
        if e not in fold_edge and mesh_mm.edge_faces[e] == 2:
            seam_id[e] = len(seam_id) + 1
            tab_face[e] = max(edge_face[e], key=lambda f: (ftemp[f], f))

    # local geometry per template, tabs on the side of the later face of each seam
    local = []
    for ti, t in enumerate(net.templates):
        pts = t.points
        tabs, strokes, labels = [], [], []
        for i, f in enumerate(t.faces):
            f = int(f)
            c = pts[i].mean(0)
            for s in range(3):
                e = int(mesh_mm.face_edges[f, s])
                a, b = pts[i, s], pts[i, (s + 1) % 3]
                if e in fold_edge:
                    if mesh_mm.neighbor[f, s] < f:
                        continue                                   # each fold once
                    ang = math.degrees(mesh_mm.fold_angle[f, s])
                    role = FLAT if abs(ang) < flat_deg else (MOUNTAIN if ang > 0 else VALLEY)
                    strokes.append(Stroke(np.array([a, b]), False, role, e, ang))
                elif e in seam_id:
                    mid = (a + b) / 2
                    d = b - a
                    ln = float(np.linalg.norm(d))
                    inward = c - mid
                    n = np.array([-d[1], d[0]]) / ln
                    if n @ inward > 0:
                        n = -n                                     # outward normal
                    labels.append(Label(str(seam_id[e]), *(mid - n * 2.2), 1.8,
                                        _upright(-math.degrees(math.atan2(d[1], d[0]))), "edge",
                                        ambiguous=reads_upside_down(str(seam_id[e]))))
                    if tab_face[e] == f:
                        w = min(tab_width, 0.3 * ln)
                        u = d / ln
                        poly = np.array([a, b, b - u * w + n * w, a + u * w + n * w])
                        tabs.append(Tab(seam_id[e], e, f, poly))
            for s in range(3):
                p = pts[i, s]
                off = c - p
                dist = float(np.linalg.norm(off))
                q = p + off * min(0.45, 3.2 / max(dist, 1e-9))
                v = int(mesh_mm.faces[f, s])
                labels.append(Label(f"{v:x}", float(q[0]), float(q[1]), 1.6, 0.0, "vertex"))
        c = pts[0].mean(0)
        labels.append(Label(str(ti + 1), float(c[0]), float(c[1] + 2.6), 3.0, 0.0, "template"))
        shape = shapely.unary_union([Polygon(p).buffer(1e-6, join_style=2) for p in pts]
                                    + [Polygon(tb.polygon) for tb in tabs])
        if shape.geom_type != "Polygon":
            shape = max(shape.geoms, key=lambda g: g.area)
        outline = np.asarray(shape.simplify(1e-4).exterior.coords)[:-1]
        local.append((t, tabs, strokes, labels, outline))

    placements = pack([o for *_, o in local], pw, ph, gap=3.0, one_per_sheet=one_per_sheet,
                      origin=(margin, margin))
    n_sheets = max(p.sheet for p in placements) + 1
    per_sheet = [dict(templates=[], tabs=[], strokes=[], fills=[], labels=[]) for _ in range(n_sheets)]
    for ti, ((t, tabs, strokes, labels, outline), pl) in enumerate(zip(local, placements)):
        dst = per_sheet[pl.sheet]
        rot = math.degrees(pl.rotation)
        attaches = {}
        for e, sid in seam_id.items():
            fa, fb = edge_face[e][:2]
            ta, tb_ = ftemp[fa], ftemp[fb]
            if ti in (ta, tb_) and ta != tb_:
                other = tb_ if ta == ti else ta
                if other < ti:
                    attaches.setdefault(int(other), []).append(sid)
        dst["templates"].append(FabTemplate(ti, t.faces.copy(), pl.apply(t.points), pl.apply(outline),
                                            tuple((o, tuple(v)) for o, v in sorted(attaches.items()))))
        for tb in tabs:
            poly = pl.apply(tb.polygon)
            dst["tabs"].append(Tab(tb.seam, tb.edge, tb.face, poly))
            dst["fills"].append(Fill(poly, TAB))
        dst["strokes"].append(Stroke(pl.apply(outline), True, CUT))
        dst["strokes"] += [Stroke(pl.apply(s.points), False, s.role, s.edge, s.angle) for s in strokes]
        for lab in labels:
            x, y = pl.apply(np.array([lab.x, lab.y]))
            ang = lab.angle if lab.role == "vertex" else _upright(lab.angle - rot)
            dst["labels"].append(Label(lab.text, float(x), float(y), lab.size, ang, lab.role,
                                       ambiguous=lab.ambiguous))
    sheets = tuple(FabSheet(i, paper[0], paper[1], (margin, margin, paper[0] - margin, paper[1] - margin),
                            tuple(d["templates"]), tuple(d["tabs"]), tuple(d["strokes"]), tuple(d["fills"]),
                            tuple(d["labels"])) for i, d in enumerate(per_sheet))
    size = tuple(float(x) for x in np.ptp(mesh_mm.vertices, axis=0))
    fab = Fabrication(mesh.name, k, sheets, tabless=(), size_mm=(size[0], size[1], size[2]))
    return fab, mesh_mm


def _upright(angle: float) -> float:
    """An angle in (-90, 90]: text never upside down."""
    a = (angle + 180.0) % 360.0 - 180.0
    if a > 90:
        a -= 180
    elif a <= -90:
        a += 180
    return a


def sphere(size_mm: float = 80.0, **kw):
    import os

    here = os.path.dirname(__file__)
    return build(load_mesh(os.path.join(here, "data", "sphere56.obj")), size_mm, **kw)
