"""Labels on the sheets: hex vertex indices in the corners, seam ids beside the seams, template numbers.

Every label box lies wholly inside the face (or tab) it belongs to, at least the
profile's label margin away from each of its sides, so it never crosses a line
it does not belong to; no two label boxes come closer than half that margin.
Sizes start at the profile's label size and go down only to its minimum; what
does not fit even then is dropped and listed.

Placement is exact rather than sampled: for a box of given size and angle, the
centres that keep it inside a convex polygon by the margin form the polygon with
every side pushed inwards by the margin plus the box's reach towards that side
(for a triangle: a smaller triangle with the same sides' directions). A corner
label goes to the vertex of that region nearest its corner, a seam id onto the
side of the region along its seam, a tab's id into the middle of the region.
Several angles (along either side of the corner, along the bisector, across it)
and sizes give each label its options, best first; a label takes the first
option that keeps clear of the labels placed before it in the same face.

One vertex label names its vertex for every corner meeting at its point on the paper (a
template folds around the vertex there): :func:`share_points` lets crowded faces give up corners
another face's label already shows, and :func:`tab_corner_options` / :func:`place_on_tabs` put
labels for points still unshown on a tab beside them, at the tab's end at the vertex.

Sizes are cap heights in mm. Text widths are Helvetica's advance widths
(``reportlab.pdfbase.pdfmetrics.stringWidth``), which is what the PDF writer
sets labels in and centres them by. A box spans the advance width and the cap
height; an id that reads as another id upside down (6/9) also spans the
underline the writers draw under it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..config.profile import LabelsProfile
from ..geometry import boxes_apart, rects_apart, rects_of
from ..tolerance import TOL
from .model import Label

_FONT = "Helvetica"
_CAP = 0.718            # Helvetica's cap height / font size

#: 180-degree rotation of the characters that survive it
_TURN = {"0": "0", "1": "1", "6": "9", "8": "8", "9": "6"}

#: where the writers draw the underline of an upside-down-ambiguous id, below the
#: label's centre, in cap heights, and its half width (see render.frontend.draw_label)
_UNDERLINE = 0.8
_UNDERLINE_HALF = 0.04

#: feasibility slack in mm (floating-point rounding only)
_EPS = TOL.coincident

#: options kept per label, and how many the conflict test looks at in one go
_KEEP = 64
_BLOCK = 8


def _cross2(u, v):
    """z of the cross product of 2-D vectors (..., 2)."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


@lru_cache(maxsize=4096)
def _unit_width(text: str) -> float:
    from reportlab.pdfbase.pdfmetrics import stringWidth

    return stringWidth(text, _FONT, 1.0 / _CAP)


def text_width(text: str, cap: float) -> float:
    """Width in mm of `text` set in Helvetica with cap height `cap` mm (advance widths)."""
    return _unit_width(text) * cap


def reads_upside_down(text: str) -> bool:
    """Whether `text` turned half around reads as a different id (6/9, 66/99, 68/89, 10/01)."""
    if not text or any(ch not in _TURN for ch in text):
        return False
    turned = "".join(_TURN[ch] for ch in reversed(text))
    return turned != text


def vertex_text(v: int) -> str:
    return format(int(v), "X")


def readable(angle_deg: np.ndarray) -> np.ndarray:
    """Angles turned by half a turn where needed so text never reads upside down: (-90, 90]."""
    a = (np.asarray(angle_deg, dtype=np.float64) + 180.0) % 360.0 - 180.0
    a = np.where(a > 90.0, a - 180.0, a)
    return np.where(a <= -90.0, a + 180.0, a)


def _page_angle(d: np.ndarray) -> np.ndarray:
    """Readable text angle (degrees ccw as seen on the page, y down) along directions d (..., 2)."""
    return readable(np.degrees(np.arctan2(-d[..., 1], d[..., 0])))


def box_offsets(width, size, angle_deg, ambiguous) -> np.ndarray:
    """Corners (..., 4, 2) of label boxes relative to the label's centre (the writers' anchor).

    width, size (cap height), angle_deg and ambiguous broadcast together. The box
    spans the advance width and the cap height, and for ambiguous ids reaches down
    to the underline."""
    width, size, angle_deg, ambiguous = np.broadcast_arrays(
        np.asarray(width, np.float64), np.asarray(size, np.float64), np.asarray(angle_deg, np.float64),
        np.asarray(ambiguous, bool))
    t = np.radians(angle_deg)
    ux, uy = np.cos(t), -np.sin(t)            # reading direction on the page
    vx, vy = -np.sin(t), -np.cos(t)           # up the letters
    hw = 0.5 * width
    up = 0.5 * size
    down = np.where(ambiguous, (_UNDERLINE + _UNDERLINE_HALF) * size, 0.5 * size)
    sx = np.stack([-hw, hw, hw, -hw], axis=-1)
    sy = np.stack([-down, -down, up, up], axis=-1)
    x = sx * ux[..., None] + sy * vx[..., None]
    y = sx * uy[..., None] + sy * vy[..., None]
    return np.stack([x, y], axis=-1)


def box_corners(cx, cy, width, size, angle_deg, ambiguous=False) -> np.ndarray:
    """Corners (..., 4, 2) of label boxes centred on (cx, cy); see :func:`box_offsets`."""
    off = box_offsets(width, size, angle_deg, ambiguous)
    return off + np.stack(np.broadcast_arrays(np.asarray(cx, np.float64), np.asarray(cy, np.float64)),
                          axis=-1)[..., None, :]


def label_box(lab: Label) -> np.ndarray:
    """The box (4, 2) a placed label covers on its sheet."""
    return box_corners(lab.x, lab.y, text_width(lab.text, lab.size), lab.size, lab.angle, lab.ambiguous)


def _inward_planes(poly: np.ndarray):
    """Sides of convex polygons (..., m, 2): unit inward normals (..., m, 2), offsets n.a (..., m),
    and whether the side has a length (..., m)."""
    a = poly
    d = np.roll(poly, -1, axis=-2) - a
    ln = np.linalg.norm(d, axis=-1)
    n = np.stack([-d[..., 1], d[..., 0]], axis=-1) / np.where(ln > 0, ln, 1.0)[..., None]
    # towards the centroid
    c = poly.mean(axis=-2, keepdims=True)
    s = np.sign(np.einsum("...j,...j->...", n, c - a))
    n = n * np.where(s == 0, 1.0, s)[..., None]
    return n, np.einsum("...j,...j->...", n, a), ln > 0


def boxes_inside(boxes: np.ndarray, poly: np.ndarray, margin: float) -> np.ndarray:
    """Whether each box (..., c, 4, 2) lies inside its convex polygon (..., m, 2) by `margin`
    (less floating-point slack). Boxes broadcast over a candidate axis c."""
    n, na, valid = _inward_planes(poly)
    dist = np.einsum("...ckj,...mj->...ckm", boxes, n) - na[..., None, None, :]
    dist = np.where(valid[..., None, None, :], dist, np.inf)
    return np.asarray((dist >= margin - _EPS).all(axis=(-1, -2)), dtype=bool)


@dataclass
class Options:
    """Placement options of n labels, best first, padded to c options.

    text, role : n strings; face : (n,) int (-1 on a tab); ref : (n,) int (vertex index,
    seam id, template index); corner : (n,) int (corner of the face for vertex labels, else -1);
    key : (n,) int, labels with the same key share a face or tab and must keep apart;
    prio : (n,) float, lower is placed first; cx, cy, size, angle : (n, c) float64;
    boxes : (n, c, 4, 2) float64; ok : (n, c) bool, which options exist.
    """

    text: list
    role: list
    face: np.ndarray
    ref: np.ndarray
    corner: np.ndarray
    key: np.ndarray
    prio: np.ndarray
    cx: np.ndarray
    cy: np.ndarray
    size: np.ndarray
    angle: np.ndarray
    boxes: np.ndarray
    ok: np.ndarray
    #: (n, c) int: which position along its side an option of a seam id takes (0: the middle), -1 else
    #: (left out: -1 everywhere)
    slot: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.int64))

    def __post_init__(self):
        if self.slot.shape != self.ok.shape:
            self.slot = np.full(self.ok.shape, -1, np.int64)

    def __len__(self) -> int:
        return len(self.text)

    def fits(self) -> np.ndarray:
        """(n,) whether a label has any option at all."""
        return np.asarray(self.ok.any(axis=1), dtype=bool)

    def take(self, rows) -> "Options":
        rows = np.asarray(rows, dtype=np.int64)
        return Options([self.text[i] for i in rows], [self.role[i] for i in rows], self.face[rows],
                       self.ref[rows], self.corner[rows], self.key[rows], self.prio[rows], self.cx[rows],
                       self.cy[rows], self.size[rows], self.angle[rows], self.boxes[rows], self.ok[rows],
                       self.slot[rows])

    @staticmethod
    def concat(parts: list["Options"]) -> "Options":
        parts = [p for p in parts if len(p)]
        if not parts:
            return _empty()
        c = max(p.ok.shape[1] for p in parts)

        def pad(a, fill):
            w = [(0, 0), (0, c - a.shape[1])] + [(0, 0)] * (a.ndim - 2)
            return np.pad(a, w, constant_values=fill)

        cat = np.concatenate
        return Options(sum((p.text for p in parts), []), sum((p.role for p in parts), []),
                       cat([p.face for p in parts]), cat([p.ref for p in parts]), cat([p.corner for p in parts]),
                       cat([p.key for p in parts]), cat([p.prio for p in parts]),
                       cat([pad(p.cx, 0.0) for p in parts]), cat([pad(p.cy, 0.0) for p in parts]),
                       cat([pad(p.size, 0.0) for p in parts]), cat([pad(p.angle, 0.0) for p in parts]),
                       cat([pad(p.boxes, 0.0) for p in parts]), cat([pad(p.ok, False) for p in parts]),
                       cat([pad(p.slot, -1) for p in parts]))


def _empty() -> Options:
    z = np.zeros(0, np.int64)
    f = np.zeros((0, 1))
    return Options([], [], z, z, z, z, z, f, f, f, f, np.zeros((0, 1, 4, 2)), np.zeros((0, 1), bool))


def _sizes(cfg: LabelsProfile, top: float | None = None, steps: int = 5) -> np.ndarray:
    """Cap heights to try, largest first: from `top` (the label size) down to the minimum."""
    hi = cfg.size if top is None else top
    lo = min(cfg.min_size, hi)
    return np.unique(np.round(np.linspace(hi, lo, steps), 6))[::-1]


def _best_first(score: np.ndarray, keep: int):
    """Indices (n, keep) of the `keep` smallest scores per row, in order, and whether each exists."""
    keep = min(keep, score.shape[1])
    order = np.argsort(score, axis=1, kind="stable")[:, :keep]
    return order, np.isfinite(np.take_along_axis(score, order, axis=1))


def _meet(n1, r1, n2, r2):
    """Points (...) where lines n1.x = r1 and n2.x = r2 meet (n: (..., 2)); nan where parallel."""
    det = _cross2(n1, n2)
    with np.errstate(invalid="ignore", divide="ignore"):
        x = (r1 * n2[..., 1] - r2 * n1[..., 1]) / det
        y = (n1[..., 0] * r2 - n2[..., 0] * r1) / det
    bad = np.abs(det) < 1e-12
    return np.where(bad[..., None], np.nan, np.stack([x, y], axis=-1))


def _triangle_planes(tri: np.ndarray):
    """Inward unit normals (k, 3, 2) and offsets (k, 3) of the sides p_j -> p_j+1 of triangles (k, 3, 2),
    and whether the triangle has an area."""
    d = np.roll(tri, -1, axis=1) - tri
    ln = np.linalg.norm(d, axis=-1)
    s = np.sign(_cross2(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))
    n = np.stack([-d[..., 1], d[..., 0]], axis=-1) * s[:, None, None] / np.where(ln > 0, ln, 1.0)[..., None]
    area_ok = (s != 0) & (ln > 0).all(axis=1)
    return n, np.einsum("kjd,kjd->kj", n, tri), area_ok


def _room_for_boxes(points: np.ndarray, least: np.ndarray) -> np.ndarray:
    """Whether each triangle (k, 3, 2) could hold a box whose shorter side, margin included, is
    `least` (k,) mm: a box inside a triangle holds a circle as wide as its shorter side, so the
    triangle's incircle (diameter 4 area / perimeter) must be at least that wide. A necessary
    test only, exact in what it refuses: no box is lost by it."""
    e = np.roll(points, -1, axis=1) - points
    per = np.hypot(e[..., 0], e[..., 1]).sum(axis=1)
    area2 = np.abs(_cross2(points[:, 1] - points[:, 0], points[:, 2] - points[:, 0]))
    return 2.0 * area2 >= (least - 1e-9) * per


def _spread(sub: Options, keep: np.ndarray, texts: list, role: str, face: np.ndarray, ref: np.ndarray,
            corner: np.ndarray, prio: float) -> Options:
    """The options `sub` of the labels `keep` (n,) bool placed back among all n labels (with
    their `face`, `ref`, `corner` (n,) each, key = face), the others with no option at all."""
    n = len(keep)
    rows = np.nonzero(keep)[0]
    c = sub.ok.shape[1] if len(sub) else 1

    def full(a, fill, tail=()):
        out = np.full((n, c, *tail), fill, dtype=np.float64)
        if len(sub):
            out[rows] = a
        return out

    prio_all = np.full(n, float(prio))
    ok = np.zeros((n, c), bool)
    slot = np.full((n, c), -1, np.int64)
    if len(sub):
        prio_all[rows] = sub.prio
        ok[rows] = sub.ok
        slot[rows] = sub.slot
    face = np.asarray(face, np.int64)
    return Options(list(texts), [role] * n, face, np.asarray(ref, np.int64), np.asarray(corner, np.int64),
                   face.copy(), prio_all, full(sub.cx, 0.0), full(sub.cy, 0.0), full(sub.size, 0.0),
                   full(sub.angle, 0.0), full(sub.boxes, 0.0, (4, 2)), ok, slot)


def vertex_options(points: np.ndarray, faces: np.ndarray, vertex_ids: np.ndarray, cfg: LabelsProfile,
                   prio: int = 2) -> Options:
    """Options of the hex vertex labels in the corners of faces `faces` (k,), placed points (k, 3, 2),
    vertex indices (k, 3): 3k labels, corner 0, 1, 2 of each face in turn.

    Angles: along either side of the corner, along the bisector, across it; sizes from
    the label size down to the minimum; positions in the corner of the feasible region,
    then part way towards its middle."""
    k = len(faces)
    if k == 0:
        return _empty()
    sizes = _sizes(cfg)
    texts = [vertex_text(v) for v in vertex_ids.ravel()]
    w1 = np.array([_unit_width(t) for t in texts]).reshape(k, 3)
    room = _room_for_boxes(points, sizes.min() * np.minimum(1.0, w1.min(axis=1)) + 2 * cfg.margin)
    if not room.all():
        sub = vertex_options(points[room], faces[room], vertex_ids[room], cfg, prio)
        return _spread(sub, np.repeat(room, 3), texts, "vertex", np.repeat(faces, 3), vertex_ids.ravel(),
                       np.tile(np.arange(3), k), prio)
    lams = np.array([0.0, 0.3, 0.6])
    m = cfg.margin
    n, na, area_ok = _triangle_planes(points)                          # (k, 3, 2), (k, 3)
    P = points
    e_next = np.roll(P, -1, axis=1) - P                                # corner i -> i+1
    e_prev = np.roll(P, 1, axis=1) - P                                 # corner i -> i-1
    with np.errstate(invalid="ignore", divide="ignore"):
        u1 = e_next / np.linalg.norm(e_next, axis=-1, keepdims=True)
        u2 = e_prev / np.linalg.norm(e_prev, axis=-1, keepdims=True)
    bis = u1 + u2
    across = np.stack([-bis[..., 1], bis[..., 0]], axis=-1)
    ang = np.stack([_page_angle(u1), _page_angle(u2), _page_angle(bis), _page_angle(across)], axis=2)  # (k,3,O)
    ang = np.nan_to_num(ang)
    amb = np.array([reads_upside_down(t) for t in texts]).reshape(k, 3)
    S = sizes[None, None, None, :]                                     # (1, 1, 1, S)
    off = box_offsets(w1[..., None, None] * S, S, ang[..., None], amb[..., None, None])   # (k,3,O,S,4,2)
    # reach of each box towards each side, and the pushed-in sides: (k, 3, O, S, 3 sides)
    reach = np.max(-np.einsum("kiosjd,kmd->kiosjm", off, n), axis=-2)
    r = na[:, None, None, None, :] + m + reach
    nn = n[:, None, None, None, :, :]                                  # (k,1,1,1,3,2)
    idx = np.arange(3)
    # vertices of the feasible triangle: V_j where pushed sides j-1 and j meet
    V = _meet(nn[..., idx - 1, :], r[..., idx - 1], nn[..., idx, :], r[..., idx])  # (k,3,O,S,3 verts,2)
    # for corner i's own box, its corner vertex V_i and the region's centre G
    Vi = V[:, idx, :, :, idx]                                          # (3, k, O, S, 2) by fancy indexing
    Vi = np.moveaxis(Vi, 0, 1)                                         # (k, 3, O, S, 2)
    G = V.mean(axis=-2)
    # the side opposite corner i is side i+1: its constraint decides whether the region exists
    n_opp = n[:, (idx + 1) % 3][:, :, None, None, :]                  # (k,3,1,1,2)
    r_opp = np.take_along_axis(r, ((idx + 1) % 3)[None, :, None, None, None], axis=-1)[..., 0]
    exists = (np.einsum("kiosd,kiosd->kios", Vi, np.broadcast_to(n_opp, Vi.shape)) >= r_opp - _EPS)
    exists &= area_ok[:, None, None, None] & np.isfinite(Vi).all(-1)
    L = lams[None, None, None, None, :, None]
    C = Vi[..., None, :] + L * (G - Vi)[..., None, :]                 # (k,3,O,S,L,2)
    boxes = C[..., None, :] + off[:, :, :, :, None]                   # (k,3,O,S,L,4,2)
    # order: closer to the corner (lam) first, then larger, then the angle that reaches deepest
    dist = np.linalg.norm(C - P[:, :, None, None, None, :], axis=-1)  # (k,3,O,S,L)
    scale = np.maximum(np.linalg.norm(e_next, axis=-1) + np.linalg.norm(e_prev, axis=-1), 1e-9)[:, :, None, None, None]
    li = np.arange(len(lams))[None, None, None, None, :]
    si = np.arange(len(sizes))[None, None, None, :, None]
    score = li * 100.0 + si * 10.0 + np.minimum(dist / scale, 9.0)
    score = np.where(exists[..., None] & np.isfinite(dist), score, np.inf)
    nopt = score.shape[2] * score.shape[3] * score.shape[4]
    score = score.transpose(0, 1, 4, 3, 2).reshape(3 * k, nopt)
    order, ok = _best_first(score, _KEEP)
    def flat(a, extra=()):
        return a.transpose(0, 1, 4, 3, 2, *range(5, a.ndim)).reshape(3 * k, nopt, *extra)

    Cf = np.take_along_axis(flat(C, (2,)), order[..., None], axis=1)
    Bf = np.take_along_axis(flat(boxes, (4, 2)), order[..., None, None], axis=1)
    def full(a):
        return np.broadcast_to(a, C.shape[:-1])

    Sf = np.take_along_axis(flat(full(S[..., None])), order, axis=1)
    Af = np.take_along_axis(flat(full(ang[..., None, None])), order, axis=1)
    # a last check of the exact construction, on the options kept
    ok &= boxes_inside(Bf, np.repeat(points, 3, axis=0), m)
    # a corner label must read as its own corner's: nearer to it than to either other corner
    own = np.linalg.norm(Cf - P.reshape(3 * k, 1, 2), axis=-1)
    others = np.linalg.norm(Cf[:, :, None, :] - np.repeat(P, 3, axis=0)[:, None, :, :], axis=-1).min(axis=-1)
    ok &= own <= others + 1e-9
    return Options(texts, ["vertex"] * (3 * k), np.repeat(faces, 3).astype(np.int64),
                   vertex_ids.ravel().astype(np.int64), np.tile(np.arange(3), k), np.repeat(faces, 3).astype(np.int64),
                   prio + ok.sum(axis=1) / (2.0 * _KEEP), Cf[..., 0], Cf[..., 1], Sf, Af, Bf, ok)


def edge_options(texts: list[str], faces: np.ndarray, tri: np.ndarray, side: np.ndarray, refs: np.ndarray,
                 cfg: LabelsProfile, prio: int = 0) -> Options:
    """Options of seam ids inside faces (q,) with placed points tri (q, 3, 2), beside side
    `side` (q,) (from corner side to side+1), the box `margin` from that side.

    Text along the seam at every size first (largest first, from the middle of the
    side outwards), then along either other side of the face, still hugging the seam."""
    q = len(texts)
    if q == 0:
        return _empty()
    sizes = _sizes(cfg)
    w1 = np.array([_unit_width(t) for t in texts])
    room = _room_for_boxes(tri, sizes.min() * np.minimum(1.0, w1) + 2 * cfg.margin)
    if not room.all():
        keep = np.nonzero(room)[0]
        sub = edge_options([texts[i] for i in keep], np.asarray(faces)[keep], tri[keep], side[keep],
                           np.asarray(refs)[keep], cfg, prio)
        return _spread(sub, room, texts, "edge", faces, refs, np.full(q, -1), prio)
    mus = np.array([0.5, 0.35, 0.65, 0.2, 0.8, 0.0, 1.0])
    m = cfg.margin
    n, na, area_ok = _triangle_planes(tri)
    rows = np.arange(q)
    k0, k1, k2 = side, (side + 1) % 3, (side + 2) % 3
    d = tri[rows, k1] - tri[rows, k0]
    ang = np.stack([_page_angle(d), _page_angle(tri[rows, k2] - tri[rows, k1]),
                    _page_angle(tri[rows, k0] - tri[rows, k2])], axis=1)            # (q, O)
    amb = np.array([reads_upside_down(t) for t in texts])
    S = sizes[None, None, :]
    off = box_offsets(w1[:, None, None] * S, S, ang[..., None], amb[:, None, None])  # (q, O, S, 4, 2)
    reach = np.max(-np.einsum("qosjd,qmd->qosjm", off, n), axis=-2)     # (q, O, S, 3)
    r = na[:, None, None, :] + m + reach
    def nk(kk):
        return n[rows, kk][:, None, None, :]

    def rk(kk):
        return r[rows, :, :, kk]

    A = _meet(nk(k2), rk(k2), nk(k0), rk(k0))                        # (q, O, S, 2): start of the side
    B = _meet(nk(k0), rk(k0), nk(k1), rk(k1))                        # end of the side
    # the segment A..B exists where it runs the same way as the side (else the region is empty)
    exists = (np.einsum("qosd,qd->qos", B - A, d) >= -_EPS) & area_ok[:, None, None] & np.isfinite(A).all(-1)
    C = A[..., None, :] + mus[:, None] * (B - A)[..., None, :]          # (q, O, S, M, 2)
    boxes = C[..., None, :] + off[:, :, :, None]                      # (q, O, S, M, 4, 2)
    oi = np.arange(3)[None, :, None, None]
    si = np.arange(len(sizes))[None, None, :, None]
    mi = np.arange(len(mus))[None, None, None, :]
    score = np.where(exists[..., None], oi * 1000.0 + si * 10.0 + mi, np.inf).reshape(q, -1)
    order, ok = _best_first(score, _KEEP)
    Cf = np.take_along_axis(C.reshape(q, -1, 2), order[..., None], axis=1)
    Bf = np.take_along_axis(boxes.reshape(q, -1, 4, 2), order[..., None, None], axis=1)
    Sf = np.take_along_axis(np.broadcast_to(S[..., None], C.shape[:-1]).reshape(q, -1), order, axis=1)
    Af = np.take_along_axis(np.broadcast_to(ang[:, :, None, None], C.shape[:-1]).reshape(q, -1), order, axis=1)
    ok &= boxes_inside(Bf, tri, m)
    faces = np.asarray(faces, np.int64)
    return Options(list(texts), ["edge"] * q, faces, np.asarray(refs, np.int64), np.full(q, -1), faces,
                   np.full(q, prio), Cf[..., 0], Cf[..., 1], Sf, Af, Bf, ok,
                   np.take_along_axis(np.broadcast_to(mi, C.shape[:-1]).reshape(q, -1), order, axis=1))


@dataclass(frozen=True, eq=False)
class _TabRoom:
    """Where a label's centre may go on each of t tabs, for S sizes and F heights across the tab:
    c = a + x u + y nrm with lo <= x <= hi (mm along the seam from the tab's first point).

    sizes : (S,); ang : (t,) text angle along the seam; off : (t, S, 4, 2) box offsets;
    a, u, nrm : (t, 2) first point, along the seam, into the tab; length : (t,) of the seam side;
    y : (t, S, F); lo, hi : (t, S, F); exists : (t, S, F) whether there is room at all."""

    sizes: np.ndarray
    ang: np.ndarray
    off: np.ndarray
    a: np.ndarray
    u: np.ndarray
    nrm: np.ndarray
    length: np.ndarray
    y: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    exists: np.ndarray


#: heights across a tab a label is tried at: from hugging the seam (0) to hugging the far side (1)
_TAB_HEIGHTS = np.array([0.5, 0.3, 0.7, 0.0, 1.0])


def _tab_room(texts: list[str], polys: np.ndarray, cfg: LabelsProfile) -> _TabRoom:
    """The room labels `texts` (text along the seam) have on tabs `polys` (t, 4, 2), convex,
    first two points on the seam (see :class:`_TabRoom`)."""
    sizes = _sizes(cfg)
    fr = _TAB_HEIGHTS
    m = cfg.margin
    n, na, valid = _inward_planes(polys)                               # (t, 4, 2), (t, 4)
    a = polys[:, 0]
    d = polys[:, 1] - polys[:, 0]
    ln = np.linalg.norm(d, axis=-1)
    u = d / np.where(ln > 0, ln, 1.0)[:, None]
    nrm = n[:, 0]                                                      # into the tab from the seam
    ang = _page_angle(d)
    amb = np.array([reads_upside_down(x) for x in texts])
    w1 = np.array([_unit_width(x) for x in texts])
    S = sizes[None, :]
    off = box_offsets(w1[:, None] * S, S, ang[:, None], amb[:, None])  # (t, S, 4, 2)
    reach = np.max(-np.einsum("tsjd,tmd->tsjm", off, n), axis=-2)      # (t, S, 4)
    r = na[:, None, :] + m + reach
    # c = a + x u + y nrm: across the tab, y from hugging the seam to hugging the far side
    height = np.max(np.einsum("tpd,td->tp", polys - a[:, None], nrm), axis=1)
    y_lo = m + np.max(-np.einsum("tsjd,td->tsj", off, nrm), axis=-1)
    y_hi = height[:, None] - m - np.max(np.einsum("tsjd,td->tsj", off, nrm), axis=-1)
    Y = y_lo[..., None] + fr * (y_hi - y_lo)[..., None]                # (t, S, F)
    # along the seam each side bounds x: (n.u) x >= r - n.a - y (n.nrm)
    nu = np.einsum("tmd,td->tm", n, u)[:, None, None, :]
    nv = np.einsum("tmd,td->tm", n, nrm)[:, None, None, :]
    rhs = r[:, :, None, :] - np.einsum("tmd,td->tm", n, a)[:, None, None, :] - Y[..., None] * nv
    big = np.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = np.where(nu > 1e-12, rhs / nu, np.where(np.abs(nu) <= 1e-12, np.where(rhs <= _EPS, -big, big), -big))
        hi = np.where(nu < -1e-12, rhs / nu, big)
    lo = np.where(valid[:, None, None, :], lo, -big).max(-1)
    hi = np.where(valid[:, None, None, :], hi, big).min(-1)
    exists = ((hi >= lo - _EPS) & np.isfinite(lo) & np.isfinite(hi) & (y_hi >= y_lo - _EPS)[..., None]
              & (ln > 0)[:, None, None])
    return _TabRoom(sizes, ang, off, a, u, nrm, ln, Y, lo, hi, exists)


def _tab_pick(room: _TabRoom, X: np.ndarray, exists: np.ndarray, polys: np.ndarray, cfg: LabelsProfile):
    """Centres (t, c, 2), sizes (t, c), boxes (t, c, 4, 2) and ok (t, c) of the options at `X`
    (t, S, F') along the seam, best first: larger sizes first, then the heights in order."""
    t = len(X)
    F = X.shape[2]
    C = room.a[:, None, None, :] + X[..., None] * room.u[:, None, None, :]
    C = C + room.y[..., None] * room.nrm[:, None, None, :]
    boxes = C[..., None, :] + room.off[:, :, None]                    # (t, S, F', 4, 2)
    si = np.arange(len(room.sizes))[None, :, None]
    fi = np.arange(F)[None, None, :]
    score = np.where(exists, si * 10.0 + fi, np.inf).reshape(t, -1)
    order, ok = _best_first(score, _KEEP)
    Cf = np.take_along_axis(C.reshape(t, -1, 2), order[..., None], axis=1)
    Bf = np.take_along_axis(boxes.reshape(t, -1, 4, 2), order[..., None, None], axis=1)
    S = np.broadcast_to(room.sizes[None, :, None], X.shape).reshape(t, -1)
    Sf = np.take_along_axis(S, order, axis=1)
    ok &= boxes_inside(Bf, polys, cfg.margin)
    return Cf, Sf, Bf, ok


def tab_options(texts: list[str], polys: np.ndarray, refs: np.ndarray, keys: np.ndarray,
                cfg: LabelsProfile, prio: int = 0) -> Options:
    """Options of seam ids on their tabs, polys (t, 4, 2) convex, first two points on the seam:
    text along the seam, in the middle of the room the tab leaves, sizes from the label size down."""
    t = len(texts)
    if t == 0:
        return _empty()
    room = _tab_room(texts, polys, cfg)
    X = np.where(room.exists, 0.5 * (room.lo + room.hi), 0.0)
    Cf, Sf, Bf, ok = _tab_pick(room, X, room.exists, polys, cfg)
    return Options(list(texts), ["edge"] * t, np.full(t, -1, np.int64), np.asarray(refs, np.int64),
                   np.full(t, -1), np.asarray(keys, np.int64), np.full(t, prio), Cf[..., 0], Cf[..., 1], Sf,
                   np.repeat(room.ang[:, None], Cf.shape[1], 1), Bf, ok)


def _tab_spots(room: _TabRoom, lam: np.ndarray, polys: np.ndarray, cfg: LabelsProfile):
    """:func:`_tab_pick` at the shares `lam` ((P,) or (t, 1, 1, P)) of each tab's room along the
    seam, the spots before the heights across the tab."""
    t = len(polys)
    with np.errstate(invalid="ignore"):                                # no room: lo, hi infinite
        X = room.lo[..., None] + lam * (room.hi - room.lo)[..., None]  # (t, S, F, P)
    exists = room.exists[..., None] & np.isfinite(X)
    X = np.where(exists, X, 0.0)
    spots = X.shape[-1]
    # spots first, then heights: (t, S, P, F) flattened to (t, S, P*F)
    X = X.transpose(0, 1, 3, 2).reshape(t, len(room.sizes), -1)
    exists = exists.transpose(0, 1, 3, 2).reshape(X.shape)
    room = _TabRoom(room.sizes, room.ang, room.off, room.a, room.u, room.nrm, room.length,
                    np.tile(room.y, (1, 1, spots)), room.lo, room.hi, room.exists)
    return _tab_pick(room, X, exists, polys, cfg)


#: where along its room on a tab a template number is tried (share of the room): the middle, the ends
_NUMBER_SPOTS = np.array([0.5, 0.0, 1.0, 0.25, 0.75])


def tab_number_options(texts: list[str], polys: np.ndarray, refs: np.ndarray, keys: np.ndarray,
                       cfg: LabelsProfile) -> Options:
    """Options of template numbers on tabs `polys` (t, 4, 2) (convex, first two points on the seam):
    text along the seam, in the middle of the room the tab leaves, else at its ends or a quarter
    of the way in (beside the seam id there), sizes from the label size down. `refs` : template
    indices."""
    t = len(texts)
    if t == 0:
        return _empty()
    room = _tab_room(texts, polys, cfg)
    Cf, Sf, Bf, ok = _tab_spots(room, _NUMBER_SPOTS, polys, cfg)
    return Options(list(texts), ["template"] * t, np.full(t, -1, np.int64), np.asarray(refs, np.int64),
                   np.full(t, -1), np.asarray(keys, np.int64), np.full(t, -10), Cf[..., 0], Cf[..., 1], Sf,
                   np.repeat(room.ang[:, None], Cf.shape[1], 1), Bf, ok)


#: how far along its room a vertex label on a tab may sit from the end at its vertex (share of the room)
_TAB_ENDS = np.array([0.0, 0.25])


def tab_corner_options(texts: list[str], polys: np.ndarray, sides: np.ndarray, refs: np.ndarray,
                       keys: np.ndarray, cfg: LabelsProfile) -> Options:
    """Options of hex vertex labels on tabs `polys` (t, 4, 2) (convex, first two points on the seam),
    each at the end of its tab where its vertex is: `sides` (t, 2, 2) the seam side the tab is on,
    from the vertex to the side's other end (the tab's hinge may be shorter than the side). Text
    along the seam, as near that end as the tab's slanted side lets it, then a quarter of the way
    in; only nearer the vertex than the side's other end (so it reads as that vertex's while the
    tab is glued), sizes from the label size down. `refs` : vertex indices."""
    t = len(texts)
    if t == 0:
        return _empty()
    room = _tab_room(texts, polys, cfg)
    at, other = sides[:, 0], sides[:, 1]
    end = np.linalg.norm(polys[:, 1] - at, axis=-1) < np.linalg.norm(polys[:, 0] - at, axis=-1)
    at_end = end[:, None, None, None]
    lam = np.where(at_end, 1.0 - _TAB_ENDS, _TAB_ENDS)                 # (t, 1, 1, E)
    Cf, Sf, Bf, ok = _tab_spots(room, lam, polys, cfg)
    ok &= np.linalg.norm(Cf - at[:, None], axis=-1) <= np.linalg.norm(Cf - other[:, None], axis=-1)
    return Options(list(texts), ["vertex"] * t, np.full(t, -1, np.int64), np.asarray(refs, np.int64),
                   np.full(t, -1), np.asarray(keys, np.int64), np.full(t, 3), Cf[..., 0], Cf[..., 1], Sf,
                   np.repeat(room.ang[:, None], Cf.shape[1], 1), Bf, ok)


def template_options(text: str, faces: np.ndarray, tri: np.ndarray, cfg: LabelsProfile, ref: int,
                     prio: int = -10, candidates: int = 1) -> Options:
    """Options of a template number: upright at the incentre (else turned along a side) of the
    roomiest of its faces (m,) with placed points tri (m, 3, 2) that holds it; with `candidates` > 1, one row for
    each of that many roomiest faces that hold it, roomiest first (each row keyed by its face)."""
    rows = []
    p0, p1, p2 = tri[:, 0], tri[:, 1], tri[:, 2]
    la = np.linalg.norm(p1 - p2, axis=1)
    lb = np.linalg.norm(p2 - p0, axis=1)
    lc = np.linalg.norm(p0 - p1, axis=1)
    per = la + lb + lc
    area = 0.5 * np.abs(_cross2(p1 - p0, p2 - p0))
    with np.errstate(invalid="ignore", divide="ignore"):
        inr = np.where(per > 0, 2 * area / per, 0.0)
    top = max(cfg.template_size, cfg.size)
    sizes = np.unique(np.round(np.linspace(top, min(cfg.min_size, top), 7), 6))[::-1]
    amb = reads_upside_down(text)
    w = _unit_width(text) * sizes
    # the six roomiest faces at once: upright at the incentre at every size; then, where the
    # face is too small for that, turned along each of its sides at the middle of the room the
    # box leaves (the centroid of the face pushed in by the margin and the box's reach)
    top6 = np.argsort(-inr, kind="stable")[:6]
    top6 = top6[per[top6] > 0]
    T = tri[top6]                                                                 # (k, 3, 2)
    inc = (la[top6, None] * p0[top6] + lb[top6, None] * p1[top6] + lc[top6, None] * p2[top6]) / per[top6, None]
    ang = np.concatenate([np.zeros((len(top6), 1)), _page_angle(np.roll(T, -1, axis=1) - T)], axis=1)  # (k, A)
    off = box_offsets(w[None, None], sizes[None, None], ang[..., None], amb)          # (k, A, S, 4, 2)
    n, na, _ = _triangle_planes(T)
    reach = np.max(-np.einsum("kasjd,kmd->kasjm", off, n), axis=-2)              # (k, A, S, 3)
    r = na[:, None, None, :] + cfg.margin + reach
    nn = n[:, None, None]
    idx = np.arange(3)
    V = _meet(nn[..., idx - 1, :], r[..., idx - 1], nn[..., idx, :], r[..., idx])  # (k, A, S, 3, 2)
    C = np.where((np.arange(ang.shape[1]) == 0)[None, :, None, None], inc[:, None, None], V.mean(axis=-2))
    C = np.nan_to_num(C, nan=-1e9)
    boxes = C[..., None, :] + off                                                 # (k, A, S, 4, 2)
    ok = boxes_inside(boxes.reshape(len(top6), -1, 4, 2), T, cfg.margin)         # (k, A*S)
    c = ok.shape[1]
    A = np.broadcast_to(ang[..., None], C.shape[:-1]).reshape(len(top6), c)
    Sz = np.broadcast_to(sizes, C.shape[:-1]).reshape(len(top6), c)
    Cf = C.reshape(len(top6), c, 2)
    Bf = boxes.reshape(len(top6), c, 4, 2)
    for q in np.nonzero(ok.any(axis=1))[0][:candidates]:
        f = top6[q]
        rows.append(Options([text], ["template"], np.array([faces[f]], np.int64), np.array([ref], np.int64),
                            np.array([-1]), np.array([faces[f]], np.int64), np.array([prio]),
                            Cf[q, None, :, 0], Cf[q, None, :, 1], Sz[q][None], A[q][None], Bf[q][None], ok[q][None]))
    return Options.concat(rows)


def place_template_numbers(opts: Options, labels: list[Label], lost: np.ndarray, numbers: list[Options],
                           gap: float, small: float | None) -> tuple[list[Label], np.ndarray, list[int]]:
    """Template numbers added to labels already placed from `opts` (with `lost`, rows of `opts`
    dropped): each number (`numbers`: one :func:`template_options` with candidate faces per
    template) goes into the first candidate face where it keeps clear of the labels there,
    largest size first; where none has room, its roomiest face is filled again with the number
    first (:func:`choose`), so the number, which a person looks for first, only displaces what
    must make way. Returns the labels, the rows of `opts` dropped and the templates (ref)
    whose number fits nowhere."""
    by_face: dict[int, list[np.ndarray]] = {}
    for lab in labels:
        if lab.face >= 0:
            by_face.setdefault(lab.face, []).append(label_box(lab))
    lost_set = {int(i) for i in lost}
    no_room: list[int] = []
    for cand in numbers:
        if not len(cand):
            continue
        placed = None
        for r in range(len(cand)):
            there = by_face.get(int(cand.face[r]))
            for j in np.nonzero(cand.ok[r])[0]:
                box = cand.boxes[r, j]
                if there is None or boxes_apart(box[None], np.array(there), gap).all():
                    placed = (r, j)
                    break
            if placed is not None:
                break
        if placed is not None:
            r, j = placed
            lab = Label(text=cand.text[r], x=float(cand.cx[r, j]), y=float(cand.cy[r, j]),
                        size=float(cand.size[r, j]), angle=float(cand.angle[r, j]), role="template", anchor="middle",
                        ambiguous=reads_upside_down(cand.text[r]), face=int(cand.face[r]), ref=int(cand.ref[r]))
            labels.append(lab)
            by_face.setdefault(lab.face, []).append(label_box(lab))
            continue
        # no room anywhere: the roomiest face again, the number placed first
        f = int(cand.face[0])
        rows = np.nonzero(opts.key == f)[0]
        again, lost_f = choose(Options.concat([cand.take([0]), opts.take(rows)]), gap, small)
        labels[:] = [lab for lab in labels if lab.face != f] + again
        by_face[f] = [label_box(lab) for lab in again]
        lost_set -= set(rows.tolist())
        lost_set |= {int(rows[i - 1]) for i in lost_f if i > 0}
        if 0 in lost_f:
            no_room.append(int(cand.ref[0]))
    return labels, np.array(sorted(lost_set), np.int64), no_room


def _greedy(key: np.ndarray, prio: np.ndarray, ok: np.ndarray, boxes: np.ndarray, gap: float) -> np.ndarray:
    """Chosen option per label (n,), -1 for none; see :func:`choose`."""
    n = len(key)
    pick = np.full(n, -1, np.int64)
    if not n:
        return pick
    order = np.lexsort((np.arange(n), prio, key))
    keys = key[order]
    first = np.r_[True, keys[1:] != keys[:-1]]
    gid_sorted = np.cumsum(first) - 1
    start = np.nonzero(first)[0]
    rank = np.empty(n, np.int64)
    rank[order] = np.arange(n) - start[gid_sorted]
    gid = np.empty(n, np.int64)
    gid[order] = gid_sorted
    n_rank = int(rank.max()) + 1
    # a rank without a label in some face holds a box far outside every sheet there
    far = np.array([-1e9, -1e9, 1.0, 0.0, 0.5, 0.5])
    placed = np.broadcast_to(far, (len(start), n_rank, 6)).copy()
    rects = rects_of(boxes)                                                         # (n, c, 6)
    c = ok.shape[1]
    for rr in range(n_rank):
        rows = np.nonzero((rank == rr) & ok.any(axis=1))[0]
        g = gid[rows]
        for j0 in range(0, c, _BLOCK):
            todo = pick[rows] < 0
            if not todo.any():
                break
            rw, gw = rows[todo], g[todo]
            free = ok[rw, j0:j0 + _BLOCK]
            if rr:
                apart = rects_apart(rects[rw, j0:j0 + _BLOCK][:, :, None], placed[gw, :rr][:, None, :], gap)
                free = free & apart.all(-1)
            has = free.any(axis=1)
            pick[rw[has]] = j0 + np.argmax(free[has], axis=1)
        got = rows[pick[rows] >= 0]
        placed[gid[got], rr] = rects[got, pick[got]]
    return pick


#: weights of a kept label when two ways of filling a face are compared: a seam id
#: matters most (it says what to glue), then the template number
_WEIGHT = {"edge": 100.0, "template": 10.0, "vertex": 1.0}
_RETRIES = 2


def _retry(opts: Options, pick: np.ndarray, gap: float, small: float | None) -> np.ndarray:
    """Better picks (n,) for the faces of `opts` where the first pass `pick` dropped labels: the
    same greedy pass with the labels of each priority class in other orders, with and without
    every label at cap height `small`; per face the way that keeps the most weight wins."""
    _, inv = np.unique(opts.key, return_inverse=True)
    w = np.array([_WEIGHT.get(r, 1.0) for r in opts.role])
    best = np.bincount(inv, weights=w * (pick >= 0))
    ok_small = opts.ok
    if small is not None:
        # template numbers keep their size: they are what a person looks for first
        ok_small = opts.ok & ((opts.size <= small + 1e-9) | (np.array(opts.role) == "template")[:, None])
        ok_small = np.where(ok_small.any(axis=1, keepdims=True), ok_small, opts.ok)
    rng = np.random.default_rng(0)           # deterministic for a given sheet
    base = np.floor(opts.prio)
    # corners first: the seam ids then slide along their seams between the corner labels
    corners_first = np.where(np.array(opts.role) == "vertex", -5.0, base)
    # then each seam id in a face held to one position along its seam in turn
    n_slot = int(opts.slot.max()) + 1
    variants = [(True, 0, -1), (False, 1, -1), (True, 1, -1)]
    variants += [(True, 0, q) for q in range(1, n_slot)]
    variants += [(v % 2 == 0, 2 + v % 2, -1) for v in range(_RETRIES)]
    in_face = opts.slot >= 0
    for use_small, how, q in variants:
        ok = ok_small if use_small else opts.ok
        if q >= 0:
            held = ok & ((opts.slot == q) | ~in_face)
            ok = np.where(held.any(axis=1, keepdims=True), held, ok)
        prio = (opts.prio, corners_first + opts.prio - base)[how % 2]
        if how >= 2:
            prio = np.floor(prio) + rng.random(len(opts))
        again = _greedy(opts.key, prio, ok, opts.boxes, gap)
        got = np.bincount(inv, weights=w * (again >= 0), minlength=len(best))
        better = got > best
        take = better[inv]
        pick = np.where(take, again, pick)
        best = np.where(better, got, best)
    return pick


#: search nodes one face may take in :func:`_search` (a face of 7 labels rarely needs 200)
SEARCH_NODES = 4000


@dataclass
class _SearchState:
    """What :func:`_face_search`'s depth-first walk has found so far."""

    best: float
    pick: list[int] | None
    left: int


def _face_search(rects: np.ndarray, ok: np.ndarray, weight: np.ndarray, best: float, gap: float,
                 budget: int = SEARCH_NODES) -> np.ndarray | None:
    """The best way to fill one face: picks (n,) (-1: dropped) keeping more weight than `best`,
    or None when there is none within `budget` nodes.

    rects : (n, c, 6) the labels' option boxes (see :func:`papertemplates.geometry.rects_of`); ok : (n, c) which exist;
    weight : (n,) what each label is worth. Depth-first over the labels, heaviest (then
    fewest options) first, each trying its options best first and then going without; a
    branch stops where even every label left would not beat the best so far. Options that
    come closer than `gap` to a chosen one are masked out with one AND of bit sets."""
    rows, cols = np.nonzero(ok)
    if not len(rows):
        return None
    r = rects[rows, cols]                                                       # (N, 6)
    apart = rects_apart(r[:, None], r[None, :], gap)                          # (N, N)
    compat = [int.from_bytes(np.packbits(a, bitorder="little").tobytes(), "little") for a in apart]
    n = len(weight)
    counts = np.bincount(rows, minlength=n)
    order = [i for i in sorted(range(n), key=lambda i: (-weight[i], counts[i], i)) if counts[i]]
    nodes_of = [np.nonzero(rows == i)[0].tolist() for i in order]
    # each label's options as a bit set: the bound counts only labels with one still allowed
    mask_of = [sum(1 << q for q in nodes) for nodes in nodes_of]
    w = [float(weight[i]) for i in order]
    m = len(order)
    state = _SearchState(float(best), None, budget)
    chosen = [-1] * m

    def visit(d: int, allowed: int, got: float) -> None:
        if state.left <= 0:
            return
        bound = got
        for e in range(d, m):
            if allowed & mask_of[e]:
                bound += w[e]
        if bound <= state.best + 1e-9:
            return
        if d == m:
            state.best, state.pick = got, list(chosen)
            return
        state.left -= 1
        for node in nodes_of[d]:
            if allowed >> node & 1:
                chosen[d] = node
                visit(d + 1, allowed & compat[node], got + w[d])
        chosen[d] = -1
        visit(d + 1, allowed, got)

    visit(0, (1 << len(rows)) - 1, 0.0)
    if state.pick is None:
        return None
    out = np.full(n, -1, np.int64)
    for d, node in enumerate(state.pick):
        if node >= 0:
            out[order[d]] = cols[node]
    return out


def _search(opts: Options, pick: np.ndarray, gap: float, budget: int) -> np.ndarray:
    """Picks (n,) improved by an exact search (:func:`_face_search`) in every face where a label
    that has options is still dropped; at most `budget` nodes in all, faces with the fewest
    labels first (the cheapest to settle)."""
    lost = (pick < 0) & opts.ok.any(axis=1)
    if not lost.any():
        return pick
    w = np.array([_WEIGHT.get(r, 1.0) for r in opts.role])
    faces = np.unique(opts.key[lost])
    order = np.argsort(opts.key, kind="stable")
    keys = opts.key[order]
    lo, hi = np.searchsorted(keys, faces), np.searchsorted(keys, faces, side="right")
    rects = rects_of(opts.boxes)
    pick = pick.copy()
    for k in np.argsort(hi - lo, kind="stable"):
        if budget <= 0:
            break
        rows = order[lo[k]:hi[k]]
        best = float(w[rows][pick[rows] >= 0].sum())
        # a crowded face: each label at its smallest size only (the smaller box fits where a
        # larger one does, and the pairs to test shrink fivefold)
        size = np.where(opts.ok[rows], opts.size[rows], np.inf)
        ok = opts.ok[rows] & (size <= size.min(axis=1, keepdims=True) + 1e-9)
        got = _face_search(rects[rows], ok, w[rows], best, gap, min(SEARCH_NODES, budget))
        budget -= SEARCH_NODES
        if got is not None:
            pick[rows] = got
    return pick


#: search nodes one call of :func:`choose` may spend on the faces its greedy passes left short
SEARCH_BUDGET = 400 * SEARCH_NODES


def choose(opts: Options, gap: float, small: float | None = None,
           search: int = SEARCH_BUDGET) -> tuple[list[Label], np.ndarray]:
    """Pick one option per label so that labels sharing a face (or tab) stay `gap` apart
    (:func:`choose_picks`). Returns the labels and the rows (into `opts`) of the labels dropped
    for want of room."""
    pick = choose_picks(opts, gap, small, search)
    return labels_of(opts, pick), np.nonzero(pick < 0)[0]


def choose_picks(opts: Options, gap: float, small: float | None = None,
                 search: int = SEARCH_BUDGET) -> np.ndarray:
    """The option (n,) each label of `opts` takes, -1 where it is dropped.

    Labels are taken in order of `prio` within each face, every face at once: the
    first label of every face, then the second, and so on; each takes its first
    option clear of those placed before it. Where that drops labels, the face is
    tried again (see :func:`_retry`), with every label at cap height `small` (the
    minimum) and in other orders, and then searched exactly (:func:`_search`, at most
    `search` nodes in all; 0: no search)."""
    pick = _greedy(opts.key, opts.prio, opts.ok, opts.boxes, gap)
    if len(opts):
        lost_keys = np.unique(opts.key[(pick < 0) & opts.ok.any(axis=1)])
        rows = np.nonzero(np.isin(opts.key, lost_keys))[0]
        if len(rows):
            sub = opts.take(rows)
            again = _retry(sub, pick[rows], gap, small)
            pick[rows] = _search(sub, again, gap, search) if search > 0 else again
    return pick


def labels_of(opts: Options, pick: np.ndarray) -> list[Label]:
    """The labels of `opts` at their picked options (`pick` (n,), -1: dropped)."""
    labels = []
    for i in np.nonzero(pick >= 0)[0]:
        j = pick[i]
        labels.append(Label(text=opts.text[i], x=float(opts.cx[i, j]), y=float(opts.cy[i, j]),
                            size=float(opts.size[i, j]), angle=float(opts.angle[i, j]), role=opts.role[i],
                            anchor="middle", ambiguous=reads_upside_down(opts.text[i]), face=int(opts.face[i]),
                            ref=int(opts.ref[i])))
    return labels


# --- paper points: one vertex label identifies every corner that meets at its point on the paper

#: mm: corners of one vertex this close on a sheet are one paper point (a template's faces
#: share their unfolded points exactly; this only absorbs rounding)
POINT_TOLERANCE = 1e-4


def paper_points(vertex_ids: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(n,) int64: the same id for corners of the same vertex at the same point of one sheet.

    vertex_ids : (n,) int mesh vertex of each corner; points : (n, 2) float64 mm on the sheet.
    Corners of one vertex meet at one point where the template folds around it; where a cut
    runs through the vertex they lie at two or more points (or on two templates) and need a
    label each."""
    if not len(vertex_ids):
        return np.zeros(0, np.int64)
    q = np.round(np.asarray(points, np.float64) / POINT_TOLERANCE).astype(np.int64)
    rows = np.column_stack([np.asarray(vertex_ids, np.int64), q])
    _, inv = np.unique(rows, axis=0, return_inverse=True)
    return inv.reshape(-1).astype(np.int64)


def _point_score(opts: Options, rows: np.ndarray, kept: np.ndarray, point: np.ndarray,
                 elsewhere: np.ndarray) -> float:
    """What filling one face with `kept` (bool over `rows`) is worth: seam ids and template
    numbers as :data:`_WEIGHT` says, and one for each paper point its corner labels show that no
    label outside the face shows (`elsewhere` (points,) bool)."""
    w = sum(_WEIGHT.get(opts.role[r], 1.0) for r, k in zip(rows.tolist(), kept.tolist())
            if k and opts.role[r] != "vertex")
    shown = {int(point[r]) for r, k in zip(rows.tolist(), kept.tolist()) if k and point[r] >= 0}
    return w + sum(1 for p in shown if not elsewhere[p])


def share_points(opts: Options, pick: np.ndarray, point: np.ndarray, gap: float,
                 small: float | None = None) -> np.ndarray:
    """Picks (n,) where faces that dropped labels are filled again without the corner labels whose
    paper point a label in another face already shows (its vertex is identified there for every
    corner meeting at that point), so that their room goes to the corners, seam ids that still lack
    one. `point` : (n,) paper point of each vertex label (:func:`paper_points`), -1 for other labels.

    A face is refilled only when that shows more (seam ids first, then paper points shown by no
    other face's label) and prints no fewer corner labels (the corners given up go back where the
    room left allows). Faces are refilled in rounds of faces that share no paper point (one call of
    the placer a round), each judged against the labels as they are then, so a point never loses
    its last label."""
    pick = pick.copy()
    if not len(opts) or not (point >= 0).any():
        return pick
    n_points = int(point.max()) + 1
    vertex = point >= 0
    order = np.argsort(opts.key, kind="stable")
    keys = opts.key[order]
    todo = np.unique(opts.key[(pick < 0) & opts.ok.any(axis=1) & (opts.key >= 0)]).tolist()
    rows_of = {f: order[np.searchsorted(keys, f):np.searchsorted(keys, f, side="right")] for f in todo}
    while todo:
        count = np.bincount(point[vertex & (pick >= 0)], minlength=n_points)
        used = np.zeros(n_points, bool)
        batch, later = [], []
        for f in todo:
            rows = rows_of[f]
            pts = point[rows[vertex[rows]]]
            if used[pts].any():
                later.append(f)                      # shares a point with a face of this round
                continue
            used[pts] = True
            own = rows[vertex[rows] & (pick[rows] >= 0)]
            mine = np.zeros(n_points, np.int64)
            np.add.at(mine, point[own], 1)
            elsewhere = (count - mine) > 0
            spare = vertex[rows] & elsewhere[np.maximum(point[rows], 0)]
            if spare.any():
                batch.append((f, rows, spare, elsewhere))
        todo = later
        if not batch:
            continue
        keep_rows = np.concatenate([rows[~spare] for _, rows, spare, _ in batch])
        again = np.full(len(opts), -1, np.int64)
        again[keep_rows] = choose_picks(opts.take(keep_rows), gap, small)
        for _, rows, spare, elsewhere in batch:
            new = again[rows]
            _add_back(opts, rows, spare, new, gap)
            before, after = pick[rows] >= 0, new >= 0
            # more shown, and no fewer corner labels printed: neither count the report gives goes down
            if (_point_score(opts, rows, after, point, elsewhere)
                    > _point_score(opts, rows, before, point, elsewhere)
                    and (after & vertex[rows]).sum() >= (before & vertex[rows]).sum()):
                pick[rows] = new
    return pick


def _add_back(opts: Options, rows: np.ndarray, spare: np.ndarray, new: np.ndarray, gap: float) -> None:
    """The corners a refilled face gave up (`spare` over `rows`) put back into `new` (its picks,
    updated) where the room left allows, in their order."""
    taken = [opts.boxes[r, j] for r, j in zip(rows.tolist(), new.tolist()) if j >= 0]
    for q in np.nonzero(spare)[0][np.argsort(opts.prio[rows[spare]], kind="stable")].tolist():
        r = int(rows[q])
        cols = np.nonzero(opts.ok[r])[0]
        if not len(cols):
            continue
        free = (boxes_apart(opts.boxes[r, cols][:, None], np.array(taken)[None], gap).all(axis=1)
                if taken else np.ones(len(cols), bool))
        if free.any():
            new[q] = int(cols[np.argmax(free)])
            taken.append(opts.boxes[r, new[q]])


def place_on_tabs(cands: Options, point: np.ndarray, shown: np.ndarray, taken: dict[int, list[np.ndarray]],
                  gap: float) -> np.ndarray:
    """Picks (n,) of vertex labels on tabs (:func:`tab_corner_options`) for paper points no label
    shows yet: candidates in turn, each point labelled once, each label clear by `gap` of the
    boxes already on its tab (`taken`: tab key -> boxes (4, 2), updated).

    point : (n,) the paper point each candidate would show; shown : (points,) bool, points
    already shown (updated)."""
    pick = np.full(len(cands), -1, np.int64)
    for i in range(len(cands)):
        p = int(point[i])
        if shown[p]:
            continue
        there = taken.get(int(cands.key[i]), [])
        cols = np.nonzero(cands.ok[i])[0]
        if not len(cols):
            continue
        free = (boxes_apart(cands.boxes[i, cols][:, None], np.array(there)[None], gap).all(axis=1)
                if there else np.ones(len(cols), bool))
        if free.any():
            pick[i] = int(cols[np.argmax(free)])
            shown[p] = True
            taken.setdefault(int(cands.key[i]), []).append(cands.boxes[i, pick[i]])
    return pick
