"""The virtual fold: fold each printed template back into 3-D and see where it lands.

Each template is folded the way a person follows the print: starting from its
first face, across every fold printed on the sheet, mountain folds away from the
printed side and valley folds towards it, by the mesh's dihedral angle (the print
gives the direction, the shape the amount; near-flat folds by their own small
angle). The folded vertices must land on the (scaled) mesh. Each glue tab is then
folded along its hinge the way its seam bends: it must come to lie in the plane
of the partner face across its seam, printed side against that face's back (on
the inside of the model), and within that face, so it is hidden once glued.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..drawing import FLAT, MOUNTAIN, VALLEY
from ..fabricate.model import FabSheet
from ..mesh import Mesh

#: mm: how far a folded vertex may land from the mesh
LAND_TOL = 0.05


@dataclass(frozen=True)
class TabFold:
    """A folded tab. off_plane : mm, farthest tab point from the partner face's plane;
    facing : cosine between the tab's printed side and the partner's outside (1: glued
    under it); outside : mm², tab area beyond the partner face."""

    seam: int
    face: int
    partner: int
    off_plane: float
    facing: float
    outside: float


@dataclass(frozen=True)
class FoldReport:
    """The outcome of folding one sheet.

    deviation : per template, mm, the farthest any folded vertex lands from its mesh vertex
    unreached : faces of a template that no printed fold connects to its first face
    tabs : every tab, folded
    problems : one sentence per defect
    """

    sheet: int
    deviation: tuple[float, ...]
    unreached: int
    tabs: tuple[TabFold, ...]
    problems: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def max_deviation(self) -> float:
        return max(self.deviation, default=0.0)


def _frame(p: np.ndarray) -> np.ndarray:
    """(3, 3) columns u, w, n of a triangle p : (3, 3): u along side 0, n its normal (right hand)."""
    u = p[1] - p[0]
    n = np.cross(u, p[2] - p[0])
    u = u / max(np.linalg.norm(u), 1e-300)
    n = n / max(np.linalg.norm(n), 1e-300)
    return np.stack([u, np.cross(n, u), n], axis=1)


def _lift(points2: np.ndarray) -> np.ndarray:
    """(n, 2) paper points -> (n, 3) in the paper's 3-D frame (x right, y down, z into the paper)."""
    return np.column_stack([points2, np.zeros(len(points2))])


def _seed_transform(paper: np.ndarray, mesh_tri: np.ndarray) -> np.ndarray:
    """(4, 4) rigid motion taking a paper triangle (3, 2) onto its mesh triangle (3, 3)."""
    p = _lift(paper)
    r = _frame(mesh_tri) @ _frame(p).T
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = mesh_tri[0] - r @ p[0]
    return m


def _hinge(a2: np.ndarray, b2: np.ndarray, away: np.ndarray, role_sign: float, angle: float) -> np.ndarray:
    """(4, 4) rotation of the paper's 3-D frame about the line a2-b2 (paper points (2,)).

    The side holding `away` turns into the paper (+z, away from the printed side) when
    role_sign > 0 (a mountain fold), out of it when role_sign < 0, by `angle` radians."""
    a, b = np.r_[a2, 0.0], np.r_[b2, 0.0]
    u = b - a
    u /= max(np.linalg.norm(u), 1e-300)
    s = np.r_[away, 0.0] - a
    s -= u * (s @ u)
    phi = abs(angle) * role_sign * np.sign(np.cross(u, s)[2] or 1.0)
    k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    r = np.eye(3) + np.sin(phi) * k + (1 - np.cos(phi)) * (k @ k)
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = a - r @ a
    return m


def _apply(m: np.ndarray, points2: np.ndarray) -> np.ndarray:
    p = _lift(points2)
    return p @ m[:3, :3].T + m[:3, 3]


def fold_sheet(sheet: FabSheet, mesh: Mesh, tol: float = LAND_TOL) -> FoldReport:
    """Fold every template and tab of `sheet` (mm) onto `mesh` (the mesh scaled to mm)."""
    folds = {}
    for s in sheet.strokes:
        if s.role in (MOUNTAIN, VALLEY, FLAT) and s.edge >= 0:
            sign = 1.0 if s.role == MOUNTAIN else -1.0 if s.role == VALLEY else float(np.sign(s.angle) or 1.0)
            folds[int(s.edge)] = sign
    problems: list[str] = []
    deviation = []
    unreached = 0
    motion: dict[int, np.ndarray] = {}
    paper: dict[int, np.ndarray] = {}
    for t in sheet.templates:
        faces = [int(f) for f in np.asarray(t.faces)]
        pts = np.asarray(t.points, dtype=np.float64)
        paper.update({f: pts[k] for k, f in enumerate(faces)})
        placed, worst = _fold_template(faces, pts, mesh, folds, motion)
        deviation.append(worst)
        missing = len(faces) - placed
        unreached += missing
        if missing:
            problems.append(f"template {t.index + 1}: {missing} of {len(faces)} faces are joined to it by no "
                            "printed fold")
        if worst > tol:
            problems.append(f"template {t.index + 1}: folded, a vertex lands {worst:.3f} mm from the mesh")
    tabs = []
    for tab in sheet.tabs:
        tf = _fold_tab(tab, mesh, motion, paper)
        if tf is None:
            continue
        tabs.append(tf)
        if tf.off_plane > tol:
            problems.append(f"tab of seam {tf.seam}: folded, it lies {tf.off_plane:.3f} mm off face {tf.partner}")
        if tf.facing < 0.99:
            problems.append(f"tab of seam {tf.seam}: folded, it does not lie under face {tf.partner}")
    return FoldReport(int(sheet.index), tuple(deviation), unreached, tuple(tabs), tuple(problems))


def _fold_template(faces, pts, mesh: Mesh, folds: dict, motion: dict) -> tuple[int, float]:
    """Fold one template from its first face; fills `motion` (face -> (4, 4)). Returns
    (faces reached, worst landing distance mm)."""
    pos = {f: k for k, f in enumerate(faces)}
    first = faces[0]
    motion[first] = _seed_transform(pts[0], mesh.vertices[mesh.faces[first]])
    queue = [first]
    worst = 0.0
    seen = {first}
    while queue:
        f = queue.pop()
        landed = _apply(motion[f], pts[pos[f]])
        worst = max(worst, float(np.max(np.linalg.norm(landed - mesh.vertices[mesh.faces[f]], axis=1))))
        for k in range(3):
            g = int(mesh.neighbor[f, k])
            e = int(mesh.face_edges[f, k])
            if g < 0 or g in seen or g not in pos or e not in folds:
                continue
            pf, pg = pts[pos[f]], pts[pos[g]]
            a2, b2 = pf[k], pf[(k + 1) % 3]
            third = pg[(int(mesh.neighbor_side[f, k]) + 2) % 3]
            angle = float(mesh.fold_angle[f, k])
            motion[g] = motion[f] @ _hinge(a2, b2, third, folds[e], angle)
            seen.add(g)
            queue.append(g)
    return len(seen), worst


def _fold_tab(tab, mesh: Mesh, motion: dict, paper: dict) -> TabFold | None:
    f = int(tab.face)
    if f not in motion:
        return None
    poly = np.asarray(tab.polygon, dtype=np.float64)
    # the side of f the tab is on: the one its base lies along
    pf = paper[f]
    k = _side_of(pf, poly[0], poly[1])
    g = int(mesh.neighbor[f, k])
    if g < 0:
        return None
    angle = float(mesh.fold_angle[f, k])
    sign = 1.0 if angle >= 0 else -1.0
    m = motion[f] @ _hinge(pf[k], pf[(k + 1) % 3], poly[2:].mean(axis=0), sign, angle)
    folded = _apply(m, poly)
    tri = mesh.vertices[mesh.faces[g]]
    n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
    n /= max(np.linalg.norm(n), 1e-300)
    off = float(np.max(np.abs((folded - tri[0]) @ n)))
    # the tab's printed side (-z in the paper's frame) against the partner's back
    printed = m[:3, :3] @ np.array([0.0, 0.0, -1.0])
    facing = float(printed @ n)
    outside = _area_outside(folded, tri, n)
    return TabFold(int(tab.seam), f, g, off, facing, outside)


def _side_of(tri2: np.ndarray, a: np.ndarray, b: np.ndarray) -> int:
    """The side of paper triangle tri2 (3, 2) that segment a-b lies along."""
    best, best_d = 0, np.inf
    for k in range(3):
        p, q = tri2[k], tri2[(k + 1) % 3]
        d = q - p
        ln = max(float(np.hypot(*d)), 1e-300)
        wa, wb = a - p, b - p
        dist = max(abs(d[0] * wa[1] - d[1] * wa[0]), abs(d[0] * wb[1] - d[1] * wb[0])) / ln
        if dist < best_d:
            best, best_d = k, dist
    return best


def _area_outside(folded: np.ndarray, tri: np.ndarray, n: np.ndarray) -> float:
    """mm² of a folded tab (4, 3) beyond triangle tri (3, 3), both projected into tri's plane."""
    from shapely.geometry import Polygon

    u = tri[1] - tri[0]
    u /= max(np.linalg.norm(u), 1e-300)
    w = np.cross(n, u)

    def to2(p: np.ndarray) -> np.ndarray:
        """(k, 3) points in the triangle's plane -> (k, 2) in its frame (u, w)."""
        return np.column_stack([(p - tri[0]) @ u, (p - tri[0]) @ w])

    t = Polygon(to2(folded)).buffer(0)
    return float(t.difference(Polygon(to2(tri)).buffer(0)).area)


def describe(reports) -> str:
    lines = []
    for r in reports:
        out = sum(1 for t in r.tabs if t.outside > 0.01)
        head = (f"sheet {r.sheet + 1}: folded within {r.max_deviation:.4f} mm; {len(r.tabs)} tabs"
                f" ({out} reach beyond their partner face)")
        lines.append(head + ("" if r.ok else ": " + "; ".join(r.problems[:5])))
    return "\n".join(lines)
