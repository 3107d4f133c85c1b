"""Which faces can hold their labels, decided with the label placer's own functions.

A face of the printed model carries a hex vertex label in each corner and, beside
the sides that are cut, seam ids (one side of each seam prints its id in the face,
the other on its tab when the tab has room). Which sides are cut is only known
after unfolding, so :func:`faces_fit` asks whether a face laid flat on its own holds
its three corner labels alone, with the id of any one cut side, or with an id beside
every side. The boxes, margins, sizes and the greedy-with-retries choice are those of
:mod:`.labels` (Helvetica advance widths, ``labels.size`` down to ``labels.min_size``,
``labels.margin``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..config.profile import LabelsProfile
from ..mesh import Mesh
from .labels import Options, choose, edge_options, vertex_options

#: faces tested in one go (the placer's arrays grow with faces x options)
_CHUNK = 4000


def flat_faces(mesh: Mesh) -> np.ndarray:
    """Every face laid flat on its own (f, 3, 2): vertex 0 at the origin, side 0 along +x,
    vertex 2 on the side that keeps the face's winding counter-clockwise."""
    return _flat(mesh.side_length)


def flat_triangles(tri: np.ndarray) -> np.ndarray:
    """Triangles (k, 3, 3) laid flat on their own (k, 3, 2), as :func:`flat_faces` lays faces."""
    return _flat(np.linalg.norm(np.roll(tri, -1, axis=1) - tri, axis=2))


def _flat(side: np.ndarray) -> np.ndarray:
    """Triangles of side lengths `side` (k, 3) (side i from corner i to i+1) laid flat (k, 3, 2)."""
    a, b, c = side[:, 0], side[:, 1], side[:, 2]
    with np.errstate(invalid="ignore", divide="ignore"):
        x = np.where(a > 0, (a * a + c * c - b * b) / (2 * a), 0.0)
    y = np.sqrt(np.maximum(c * c - x * x, 0.0))
    out = np.zeros((len(side), 3, 2))
    out[:, 1, 0] = a
    out[:, 2, 0] = x
    out[:, 2, 1] = y
    return out


def corners_kept(tri: np.ndarray, vertex_ids: np.ndarray, cfg: LabelsProfile,
                 seam_text: str | None = None) -> np.ndarray:
    """How many of their three corner labels (k,) int 0-3 triangles `tri` (k, 3, 3) mm place, each
    laid flat on its own, the labels reading `vertex_ids` (k, 3) (the placer's own choice, as
    :func:`labels_kept`; for faces not yet in a :class:`Mesh`).

    seam_text : when given, each face also places a seam id of this text beside whichever one of its
      sides is cut (each side tried in turn, the fewest corners kept counted: ONE_SEAM)"""
    k = len(tri)
    if not k or not cfg.vertex:
        return np.full(k, 3 if cfg.vertex else 0, np.int64)
    variants: list[tuple[int, ...]] = [()] if seam_text is None or not cfg.edge else [(0,), (1,), (2,)]
    nv = len(variants)
    out = np.full(k, 3, np.int64)
    chunk = max(1, _CHUNK // nv)
    for s in range(0, k, chunk):
        flat = flat_triangles(tri[s:s + chunk])
        m = len(flat)
        opts = _variant_options(flat, vertex_ids[s:s + chunk], cfg, seam_text or "", variants)
        _, lost = choose(opts, 0.5 * cfg.margin, cfg.min_size)
        is_corner = opts.corner[lost] >= 0
        lost_c = np.bincount(opts.key[lost][is_corner], minlength=m * nv).reshape(m, nv)
        out[s:s + chunk] -= lost_c.max(axis=1)
    return out


def corner_room(tri: np.ndarray, vertex_ids: np.ndarray, cfg: LabelsProfile, seam_text: str) -> np.ndarray:
    """Which corner labels (k, 3) bool triangles `tri` (k, 3, 3) mm place, each laid flat on its own,
    beside a seam id `seam_text` at whichever one of its sides is cut (each side tried in turn; a
    corner counts only where it is placed in every variant), the labels reading `vertex_ids` (k, 3)."""
    k = len(tri)
    out = np.ones((k, 3), bool)
    if not k or not cfg.vertex:
        return out
    variants = [(0,), (1,), (2,)] if cfg.edge else [()]
    nv = len(variants)
    chunk = max(1, _CHUNK // nv)
    for s in range(0, k, chunk):
        flat = flat_triangles(tri[s:s + chunk])
        opts = _variant_options(flat, vertex_ids[s:s + chunk], cfg, seam_text, variants)
        _, lost = choose(opts, 0.5 * cfg.margin, cfg.min_size)
        lost = lost[opts.corner[lost] >= 0]
        out[s + opts.key[lost] // nv, opts.corner[lost]] = False
    return out


def _variant_options(flat: np.ndarray, vertex_ids: np.ndarray, cfg: LabelsProfile, seam_text: str,
                     variants: list) -> Options:
    """The corner labels of faces `flat` (m, 3, 2) laid flat, once per variant (a tuple of the one
    side whose seam id `seam_text` goes beside them, or () for none), each variant keyed apart
    (face * len(variants) + variant) so each is placed on its own."""
    m, nv = len(flat), len(variants)
    local = np.arange(m)
    corners = vertex_options(flat, local, np.asarray(vertex_ids, np.int64), cfg)
    parts = []
    for j, sides in enumerate(variants):
        if sides:
            parts.append(edge_options([seam_text] * m, local * nv + j, flat, np.full(m, sides[0]),
                                      np.zeros(m, np.int64), cfg))
        parts.append(replace(corners, key=corners.key * nv + j))
    return Options.concat(parts)


def point_share(faces: np.ndarray, room: np.ndarray) -> float:
    """Share of the corners of `faces` (k, 3) whose vertex has a label in at least one of its corners
    (`room` (k, 3) bool, :func:`corner_room`): the corners a label would show at their point on the
    paper if no cut ran through their vertex (a cut splits a point: fab's own count is lower)."""
    if not len(faces):
        return 1.0
    shown = np.zeros(int(faces.max()) + 1, bool)
    shown[faces[room]] = True
    return float(shown[faces].mean())


def rim_faces(mesh: Mesh) -> np.ndarray:
    """(f,) bool: faces with a corner on an open border (a hole's rim). A simplification keeps
    the rim where it is, so around a hole small for the model's triangles these faces are as
    thin as the hole makes them, at any face count."""
    from ..mesh import OPEN

    rim = np.zeros(len(mesh.vertices), bool)
    rim[mesh.edges[mesh.edge_kind == OPEN].reshape(-1)] = True
    return rim[mesh.faces].any(axis=1)


def seam_id_text(mesh: Mesh) -> str:
    """A seam id as wide as the widest the model can need: as many digits as it has edges
    (Helvetica's digits all have one advance width; '5' reads the same way up only)."""
    return "5" * len(str(max(len(mesh.edges), 1)))


#: what a face must hold besides its three corner labels (`seams` of :func:`faces_fit`)
CORNERS, ONE_SEAM, ALL_SEAMS = 0, 1, 3


def id_room(mesh: Mesh, cfg: LabelsProfile) -> np.ndarray:
    """(f, 3) bool: whether each face, laid flat on its own, holds a seam id (as wide as the
    model's widest, :func:`seam_id_text`) beside its side k, alone, at any size down to
    ``labels.min_size``."""
    n = mesh.n_faces
    out = np.ones((n, 3), bool)
    if not n or not cfg.edge:
        return out
    flat, text = flat_faces(mesh), seam_id_text(mesh)
    for k in range(3):
        opts = edge_options([text] * n, np.arange(n), flat, np.full(n, k), np.zeros(n, np.int64), cfg)
        out[:, k] = opts.fits()
    return out


def no_id_room_edges(mesh: Mesh, cfg: LabelsProfile) -> frozenset[int]:
    """Joinable edges (mesh edge indices) with a face that has no room for a seam id beside them
    (:func:`id_room`): cut there, the seam's id is missing on that side (or only on its tab)."""
    bad = ~id_room(mesh, cfg) & (mesh.neighbor >= 0)
    return frozenset(int(e) for e in np.unique(mesh.face_edges[bad]))


def faces_fit(mesh: Mesh, cfg: LabelsProfile, faces: np.ndarray | None = None,
              points: np.ndarray | None = None, seams: int = ONE_SEAM, first_failure: bool = False) -> np.ndarray:
    """Whether each face (of `faces`, default all) of `mesh` (in mm) holds its labels: (k,) bool.

    points : (f, 3, 2) float64 mm, the faces laid flat (default :func:`flat_faces`); scaling
      them tests the faces at another model size
    seams : besides the three corner labels, CORNERS: nothing (what every face needs whatever
      is cut); ONE_SEAM: the id of whichever one side is cut (each side tried in turn; a
      fabricated face seldom prints more than one seam id, the other side of a seam and most
      tabs carry the rest); ALL_SEAMS: an id beside every side (enough whatever is cut)
    first_failure : stop after the first group of faces with a failure (the rest read True)
    """
    if faces is None:
        faces = np.arange(mesh.n_faces)
    faces = np.asarray(faces, dtype=np.int64)
    if points is None:
        points = flat_faces(mesh)
    out = np.ones(len(faces), bool)
    variants = [()] if seams == CORNERS or not cfg.edge else [(0,), (1,), (2,)] if seams == ONE_SEAM else [(0, 1, 2)]
    if not cfg.vertex and variants == [()]:
        return out
    text = seam_id_text(mesh)
    nv = len(variants)
    chunk = max(1, _CHUNK // nv)
    for s in range(0, len(faces), chunk):
        sel = faces[s:s + chunk]
        tri = points[sel]
        local = np.arange(len(sel))
        parts = []
        for j, sides in enumerate(variants):
            key = local * nv + j                 # each variant of a face is placed on its own
            if sides:
                rows = np.repeat(local, len(sides))
                side = np.tile(np.asarray(sides), len(sel))
                parts.append(edge_options([text] * len(rows), key[rows], tri[rows], side,
                                          np.zeros(len(rows), np.int64), cfg))
            if cfg.vertex:
                parts.append(vertex_options(tri, key, mesh.faces[sel], cfg))
        opts = Options.concat(parts)
        _, lost = choose(opts, 0.5 * cfg.margin, cfg.min_size)
        bad = np.zeros(len(sel), bool)
        bad[np.unique(opts.face[lost] // nv)] = True
        out[s:s + chunk] = ~bad
        if first_failure and bad.any():
            break
    return out


def corner_options(mesh: Mesh, cfg: LabelsProfile, faces: np.ndarray) -> Options:
    """The corner labels' options of `faces` (k,) of `mesh` (in mm), each laid flat on its own
    (keys 0..k-1): made once and reused by :func:`labels_kept` for every level."""
    faces = np.asarray(faces, dtype=np.int64)
    return vertex_options(flat_faces(mesh)[faces], np.arange(len(faces)), mesh.faces[faces], cfg)


def labels_kept(mesh: Mesh, cfg: LabelsProfile, faces: np.ndarray | None = None,
                seams: int = ONE_SEAM, corners: Options | None = None) -> tuple[np.ndarray, np.ndarray]:
    """How many of its labels each face (of `faces`, default all) of `mesh` (in mm) places, laid
    flat on its own: corner labels (k,) int 0-3 and seam ids (k,) int, each the fewest over the
    variants of `seams` (see :func:`faces_fit`: with ONE_SEAM, whichever one side is cut).

    corners : :func:`corner_options` of these faces, when already made (saves making them again)

    This is what ``model.faces: auto`` counts: the share of corner labels a count keeps, as the
    issue asks of the whole model, rather than whether every face keeps all three."""
    if faces is None:
        faces = np.arange(mesh.n_faces)
    faces = np.asarray(faces, dtype=np.int64)
    variants = [()] if seams == CORNERS or not cfg.edge else [(0,), (1,), (2,)] if seams == ONE_SEAM else [(0, 1, 2)]
    n_ids = max(len(v) for v in variants)
    kept_c = np.full(len(faces), 3 if cfg.vertex else 0, np.int64)
    kept_s = np.full(len(faces), n_ids, np.int64)
    if not len(faces) or (not cfg.vertex and not n_ids):
        return kept_c, kept_s
    if cfg.vertex and corners is None:
        corners = corner_options(mesh, cfg, faces)
    tri = flat_faces(mesh)[faces]
    text = seam_id_text(mesh)
    nv = len(variants)
    local = np.arange(len(faces))
    parts = []
    for j, sides in enumerate(variants):
        if sides:
            rows = np.repeat(local, len(sides))
            side = np.tile(np.asarray(sides), len(faces))
            parts.append(edge_options([text] * len(rows), rows * nv + j, tri[rows], side,
                                      np.zeros(len(rows), np.int64), cfg))
        if corners is not None:
            parts.append(replace(corners, key=corners.key * nv + j))   # each variant placed on its own
    opts = Options.concat(parts)
    _, lost = choose(opts, 0.5 * cfg.margin, cfg.min_size)
    is_corner = opts.corner[lost] >= 0
    where = opts.key[lost]                                             # face * nv + variant
    lost_c = np.bincount(where[is_corner], minlength=len(faces) * nv).reshape(len(faces), nv)
    lost_s = np.bincount(where[~is_corner], minlength=len(faces) * nv).reshape(len(faces), nv)
    return kept_c - lost_c.max(axis=1), kept_s - lost_s.max(axis=1)


#: faces :func:`fitting_scale` tests at its largest factor before anything else
PROBE = 64
#: the largest factor :func:`fitting_scale` looks for
FIT_LIMIT = 16.0


def fitting_scale(mesh: Mesh, cfg: LabelsProfile, limit: float = FIT_LIMIT, steps: int = 7,
                  group: int = 1500, seams: int = ONE_SEAM, first: np.ndarray | None = None) -> float:
    """The smallest factor (1 to `limit`) by which `mesh` (in mm) must grow for every face to hold
    its labels (see :func:`faces_fit`; 1.0: they already do; inf: not within `limit`).

    The factor is bisected per face on a log scale (to 2**(log2(limit) / 2**steps)), first for
    `first` (faces known to lack room, e.g. those a fabrication dropped labels on) or else the
    `group` faces with the smallest incircles (they decide it); then every face is tested at the
    factor found, and any that still fail are bisected in turn."""
    base = flat_faces(mesh)
    per = mesh.side_length.sum(axis=1)
    inr = np.where(per > 0, 2.0 * mesh.area / np.where(per > 0, per, 1.0), 0.0)
    todo = np.arange(mesh.n_faces) if first is None or not len(first) else np.unique(np.asarray(first, np.int64))
    todo = todo[np.argsort(inr[todo], kind="stable")][:group]          # smallest incircles first
    # the thinnest faces first, at the largest factor: a mesh whose needles hold no labels at any
    # size looked for is answered in one small test
    if not faces_fit(mesh, cfg, todo[:PROBE], base * limit, seams, first_failure=True).all():
        return float("inf")
    factor = 1.0
    for _ in range(4):
        fails = todo[~faces_fit(mesh, cfg, todo, base * factor, seams)]
        if len(fails):
            if not faces_fit(mesh, cfg, fails, base * limit, seams, first_failure=True).all():
                return float("inf")
            lo = np.full(len(fails), math.log2(factor))      # log2 of a factor that does not fit
            hi = np.full(len(fails), math.log2(limit))       # ... and of one that does
            for _ in range(steps):
                mid = 0.5 * (lo + hi)
                pts = base.copy()
                pts[fails] *= (2.0 ** mid)[:, None, None]
                fit = faces_fit(mesh, cfg, fails, pts, seams)
                hi = np.where(fit, mid, hi)
                lo = np.where(fit, lo, mid)
            factor = float(2.0 ** hi.max())
        ok = faces_fit(mesh, cfg, points=base * factor, seams=seams, first_failure=True)
        if ok.all():
            return factor
        todo = np.nonzero(~ok)[0]
    return factor
