"""Reduce a mesh to a face count before unfolding, keeping its shape and its topology.

Papercraft builders reduce a scanned or marching-cubes mesh first (Blender's
Decimate, then Pepakura or EPM): nobody glues 2596 templates. This module does
that step: quadric edge collapse by fast-simplification (the decimator trimesh's
``simplify_quadric_decimation`` uses), which removes edges where the surface is
flattest first, so features and the silhouette go last.

:func:`bounded_collapse` goes further where labels need room: from a faithful decimation it
collapses, flips or moves only where faces lack room for their labels, each change kept only
while the shape stays within a bound of the original (``model.faces: auto``'s third rule).

:func:`close_holes` closes the holes small enough to be a scanner's gaps (``fab`` does so
before simplifying: a paper model is glued shut, and a hole's rim makes thin faces).

What the decimator does not promise is checked and repaired here:

* the result is compared with the input's topology (connected pieces, boundary
  loops, Euler characteristic: a closed mesh stays closed, a hole stays a hole)
  and must be manifold (no edge with three faces, no vertex where two fans of
  faces touch, consistent winding) wherever the input was;
* the decimator leaves "fins" (two faces on the same three vertices, back to
  back) where a collapse breaks the link condition: both are removed, which is
  what the surface would have been;
* open borders: the decimator either keeps every border vertex (so a hole's rim
  keeps its 1 mm edges and its faces can hold no labels) or lets holes zip shut.
  Here the inside is decimated first with the border locked, then each rim is
  thinned to about the target edge length by removing the rim vertices that stray
  least from their neighbours' chord (none is moved), then the rest is decimated
  to the count with the border locked;
* slivers the quadric error is blind to are flipped wider where the surface is flat;
* the face count is the one asked for within :data:`FACE_TOLERANCE`; several
  settings (:data:`ATTEMPTS`) are run and, of those that pass every check, the one
  nearest the original is kept (or the best by a caller's `rank`, within
  :data:`RANK_SLACK`).

The mesh is decimated in a normalised frame (centred, bounding-box diagonal 1):
fast-simplification's collapse thresholds are absolute, so without it a mesh in
metres and the same mesh in millimetres would decimate differently.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import MeshError
from .mesh import Mesh, mesh_from_arrays

#: the smallest face count asked for (a tetrahedron)
MIN_FACES = 4
#: the result has the asked face count within this fraction
FACE_TOLERANCE = 0.02


@dataclass(frozen=True)
class Topology:
    """What a decimation must not change.

    components : connected pieces (through shared vertices)
    boundary_loops : loops of edges with one face (holes, open rims)
    euler : V - E + F of the referenced vertices
    bad_edges : edges with three or more faces, or whose two faces disagree on winding
    bad_vertices : vertices where two or more separate fans of faces meet
    """

    components: int
    boundary_loops: int
    euler: int
    bad_edges: int
    bad_vertices: int

    @property
    def manifold(self) -> bool:
        return self.bad_edges == 0 and self.bad_vertices == 0

    @property
    def closed(self) -> bool:
        return self.manifold and self.boundary_loops == 0

    def describe(self) -> str:
        kind = "closed" if self.closed else (f"open ({self.boundary_loops} boundary loops)"
                                             if self.manifold else "not manifold")
        return f"{kind}, {self.components} piece(s), Euler characteristic {self.euler}"


@dataclass(frozen=True)
class ShapeError:
    """Distance between a mesh and its simplification, both ways, in the meshes' units.

    max : the larger of the two one-sided maxima (Hausdorff distance, an upper bound)
    mean : mean distance over the samples of both surfaces
    samples : points measured (on both surfaces together)
    """

    max: float
    mean: float
    samples: int

    def scaled(self, factor: float) -> ShapeError:
        return ShapeError(self.max * factor, self.mean * factor, self.samples)


@dataclass(frozen=True, eq=False)
class Simplification:
    """A mesh reduced by :func:`simplify`.

    mesh : the simplified mesh (named like the original); what is unfolded, and what
      :func:`obj_bytes` writes so that loading the file gives this same mesh back
    original_faces : face count of the input
    target : the face count asked for
    topology : of the result (equal to the input's where the input was manifold)
    aggressiveness : the fast-simplification setting that gave it (0: nothing removed)
    rank : what the caller's `rank` said of it (None without one)
    """

    mesh: Mesh
    original_faces: int
    target: int
    topology: Topology
    aggressiveness: float
    rank: int | None = None


# --- topology -----------------------------------------------------------------

def topology(faces: np.ndarray, n_vertices: int | None = None) -> Topology:
    """The :class:`Topology` of triangles `faces` (f, 3) int."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    faces = np.asarray(faces, dtype=np.int64)
    nv = int(faces.max()) + 1 if n_vertices is None else int(n_vertices)
    nf = len(faces)
    a, b = faces.reshape(-1), np.roll(faces, -1, axis=1).reshape(-1)      # side s: a[s] -> b[s]
    key = np.minimum(a, b) * nv + np.maximum(a, b)
    uniq, edge_of, count = np.unique(key, return_inverse=True, return_counts=True)
    edge_of = edge_of.reshape(-1)
    order = np.argsort(edge_of, kind="stable")
    pairs = order[count[edge_of[order]] == 2].reshape(-1, 2)
    s0, s1 = pairs[:, 0], pairs[:, 1]
    same_way = a[s0] == a[s1]
    bad_edges = int((count > 2).sum() + same_way.sum())

    used = np.unique(faces)
    ea, eb = uniq // nv, uniq % nv
    euler = len(used) - len(uniq) + nf
    graph = coo_matrix((np.ones(len(uniq)), (ea, eb)), shape=(nv, nv))
    _, comp = connected_components(graph, directed=False)
    components = len(np.unique(comp[used]))

    open_e = count == 1
    loops = 0
    if open_e.any():
        bg = coo_matrix((np.ones(int(open_e.sum())), (ea[open_e], eb[open_e])), shape=(nv, nv))
        _, bcomp = connected_components(bg, directed=False)
        loops = len(np.unique(bcomp[np.unique(np.r_[ea[open_e], eb[open_e]])]))

    # fans: corners of one vertex joined across the edges with two faces
    corner_v = faces.reshape(-1)
    f0, f1 = s0 // 3, s1 // 3
    links = []
    for end in (a, b):
        v = end[s0]
        c0 = np.where(faces[f0, s0 % 3] == v, s0, f0 * 3 + (s0 + 1) % 3)
        c1 = np.where(faces[f1, s1 % 3] == v, s1, f1 * 3 + (s1 + 1) % 3)
        links.append((c0, c1))
    li = np.concatenate([link[0] for link in links])
    lj = np.concatenate([link[1] for link in links])
    cg = coo_matrix((np.ones(len(li)), (li, lj)), shape=(3 * nf, 3 * nf))
    _, ccomp = connected_components(cg, directed=False)
    fans = np.unique(corner_v * (3 * nf) + ccomp)
    fans_per_vertex = np.bincount(fans // (3 * nf), minlength=nv)
    bad_vertices = int((fans_per_vertex > 1).sum())
    return Topology(components, loops, int(euler), bad_edges, bad_vertices)


def _acceptable(got: Topology, want: Topology) -> bool:
    """Whether a simplification keeps what matters of the input's topology."""
    if want.manifold:
        return got == want
    # a broken input: the result may not be more broken, nor change its pieces or holes
    return (got.components == want.components and got.boundary_loops == want.boundary_loops
            and got.bad_edges <= want.bad_edges and got.bad_vertices <= want.bad_vertices)


# --- repairs ------------------------------------------------------------------

def _drop_fins(faces: np.ndarray) -> np.ndarray:
    """Faces (f, 3) without those that repeat a vertex or share all three vertices with another face.

    A fin (two faces on the same vertices, back to back) is left by a collapse that
    breaks the link condition; removing both leaves the surface around it as it was."""
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]
    key = np.sort(faces, axis=1)
    _, inv, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return faces[count[inv.reshape(-1)] == 1]


def _compact(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    used, inv = np.unique(faces, return_inverse=True)
    return vertices[used], inv.reshape(faces.shape).astype(np.int64)


def _min_angles(p: np.ndarray) -> np.ndarray:
    """Smallest angle (radians) of each triangle p (..., 3, 3); 0 where degenerate."""
    out = np.full(p.shape[:-2], np.pi)
    for i in range(3):
        u, w = p[..., (i + 1) % 3, :] - p[..., i, :], p[..., (i + 2) % 3, :] - p[..., i, :]
        lu, lw = np.linalg.norm(u, axis=-1), np.linalg.norm(w, axis=-1)
        ok = (lu > 0) & (lw > 0)
        with np.errstate(invalid="ignore", divide="ignore"):
            c = np.clip(np.einsum("...d,...d->...", u, w) / (lu * lw), -1.0, 1.0)
        out = np.minimum(out, np.where(ok, np.arccos(c), 0.0))
    return out


def _unit_normals(p: np.ndarray) -> np.ndarray:
    n = np.cross(p[..., 1, :] - p[..., 0, :], p[..., 2, :] - p[..., 0, :])
    ln = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.divide(n, ln, out=np.zeros_like(n), where=ln > 0)


def flip_slivers(vertices: np.ndarray, faces: np.ndarray, deviation: float, passes: int = 4) -> np.ndarray:
    """Faces (f, 3) with diagonals flipped where that widens thin triangles: labels need room.

    The edge between two faces (a, b, c) and (b, a, d) becomes c-d when that raises the
    smaller of the pair's smallest angles, the two diagonals lie at most `deviation` apart
    (so the surface moves that little: on a flat region not at all), neither new face turns
    over (normals within 60 degrees of the old ones) and c-d is not an edge already.
    Quadric decimation leaves such slivers where the surface is flat (its error is blind to
    triangle shape), e.g. between a locked rim and the decimated inside. Candidates are
    judged all at once per pass; non-adjacent improving flips are made, worst pair first.

    vertices : (v, 3) float64; faces : (f, 3) int64, consistently wound
    """
    faces = np.array(faces, dtype=np.int64)
    nv = len(vertices)
    for _ in range(passes):
        a, b = faces.reshape(-1), np.roll(faces, -1, axis=1).reshape(-1)       # side s: a -> b
        key = np.minimum(a, b) * nv + np.maximum(a, b)
        order = np.argsort(key, kind="stable")
        ks = key[order]
        pair = np.nonzero((ks[1:] == ks[:-1]) & np.r_[ks[2:] != ks[1:-1], True] & np.r_[True, ks[1:-1] != ks[:-2]])[0]
        s1, s2 = order[pair], order[pair + 1]
        keep = a[s1] == b[s2]                                                  # consistently wound
        s1, s2 = s1[keep], s2[keep]
        f1, k1, f2, k2 = s1 // 3, s1 % 3, s2 // 3, s2 % 3
        pa, pb = faces[f1, k1], faces[f1, (k1 + 1) % 3]
        pc, pd = faces[f1, (k1 + 2) % 3], faces[f2, (k2 + 2) % 3]
        new1 = np.stack([pa, pd, pc], axis=1)
        new2 = np.stack([pd, pb, pc], axis=1)
        face_angle = _min_angles(vertices[faces])
        old = np.minimum(face_angle[f1], face_angle[f2])
        new = np.minimum(_min_angles(vertices[new1]), _min_angles(vertices[new2]))
        u, w = vertices[pb] - vertices[pa], vertices[pd] - vertices[pc]
        cr = np.cross(u, w)
        ln = np.linalg.norm(cr, axis=1)
        gap = np.abs(np.einsum("ij,ij->i", vertices[pc] - vertices[pa], cr)) / np.where(ln > 0, ln, 1.0)
        n1, n2 = _unit_normals(vertices[faces[f1]]), _unit_normals(vertices[faces[f2]])
        m1, m2 = _unit_normals(vertices[new1]), _unit_normals(vertices[new2])
        agree = np.minimum.reduce([np.einsum("ij,ij->i", x, y) for x in (n1, n2) for y in (m1, m2)])
        good = (new > old + 1e-3) & (gap <= deviation) & (agree >= 0.5) & (pc != pd)
        if not good.any():
            break
        existing = set(key.tolist())
        touched = np.zeros(len(faces), bool)
        flips = 0
        for i in np.nonzero(good)[0][np.argsort(old[good], kind="stable")]:
            c, d = int(pc[i]), int(pd[i])
            if touched[f1[i]] or touched[f2[i]] or min(c, d) * nv + max(c, d) in existing:
                continue
            faces[f1[i]], faces[f2[i]] = new1[i], new2[i]
            touched[f1[i]] = touched[f2[i]] = True
            existing.add(min(c, d) * nv + max(c, d))
            flips += 1
        if not flips:
            break
    return faces


def _face_normal(p: np.ndarray) -> np.ndarray:
    n = np.cross(p[1] - p[0], p[2] - p[0])
    ln = float(np.linalg.norm(n))
    return n / ln if ln > 0 else n


def coarsen_boundary(vertices: np.ndarray, faces: np.ndarray, length: float,
                     deviation: float | None = None) -> np.ndarray:
    """Faces (f', 3) with border loops thinned to edges of about `length` (same units as `vertices`).

    A border vertex is removed (its faces are joined onto the border neighbour, the
    face on that border edge goes) in order of how far it lies from the chord
    between its two border neighbours, while that chord is at most `length` long, the
    loop keeps three vertices, the collapse keeps the surface manifold (link
    condition) and no face turns over (its normal moves by less than ~78 degrees, the
    decimator's own test). Vertices are not moved: the rim stays on the original rim.

    vertices : (v, 3) float64; faces : (f, 3) int64, manifold along the border
    """
    faces = np.array(faces, dtype=np.int64)
    nv = len(vertices)
    a, b = faces.reshape(-1), np.roll(faces, -1, axis=1).reshape(-1)
    key = np.minimum(a, b) * nv + np.maximum(a, b)
    _, inv, count = np.unique(key, return_inverse=True, return_counts=True)
    border = count[inv] == 1
    if not border.any():
        return faces
    nxt: dict[int, int] = {}
    for u, w in zip(a[border].tolist(), b[border].tolist()):
        if u in nxt:                                   # two border edges leave u: not manifold here
            return faces
        nxt[u] = w
    prv = {w: u for u, w in nxt.items()}
    if len(prv) != len(nxt):
        return faces
    on_border = np.zeros(nv, bool)
    on_border[list(nxt)] = True
    faces_of: dict[int, set[int]] = {v: set() for v in nxt}
    for fi, corner in zip(*np.nonzero(on_border[faces])):
        faces_of[int(faces[fi, corner])].add(int(fi))
    alive = np.ones(len(faces), bool)
    loop_size: dict[int, int] = {}
    loop_of: dict[int, int] = {}
    for start in nxt:
        if start in loop_of:
            continue
        members, v = [], start
        while v not in loop_of:
            loop_of[v] = start
            members.append(v)
            v = nxt[v]
        loop_size[start] = len(members)

    # the original border vertices each remaining border edge v -> nxt[v] stands for
    covered: dict[int, list[int]] = {v: [] for v in nxt}
    limit = math.inf if deviation is None else deviation

    def cost(v: int) -> float | None:
        """How far the original rim strays from the chord that would replace v's two edges."""
        p, n = prv[v], nxt[v]
        chord = vertices[n] - vertices[p]
        ln = float(np.linalg.norm(chord))
        if ln > length or loop_size[loop_of[v]] <= 3:
            return None
        pts = vertices[covered[p] + [v] + covered[v]] - vertices[p]
        t = np.clip(pts @ chord / (ln * ln), 0.0, 1.0) if ln > 0 else np.zeros(len(pts))
        dev = float(np.linalg.norm(pts - t[:, None] * chord, axis=1).max())
        return dev if dev <= limit else None

    def neighbours(v: int) -> set[int]:
        return {int(x) for fi in faces_of[v] for x in faces[fi]} - {v}

    def try_collapse(v: int, t: int) -> bool:
        """Join v onto its border neighbour t (t keeps its position)."""
        gone = [fi for fi in faces_of[v] if t in faces[fi]]
        if len(gone) != 1:
            return False
        apex = [int(x) for x in faces[gone[0]] if x != v and x != t]
        if neighbours(v) & neighbours(t) != set(apex):
            return False                                   # link condition: the collapse would pinch
        for fi in faces_of[v]:
            if fi == gone[0]:
                continue
            old = vertices[faces[fi]]
            new = old.copy()
            new[faces[fi] == v] = vertices[t]
            n_old, n_new = _face_normal(old), _face_normal(new)
            if not np.any(n_new) or float(np.dot(n_old, n_new)) < 0.2:
                return False
            d1, d2 = new[1] - new[0], new[2] - new[0]
            if abs(float(np.dot(d1, d2))) > 0.999 * float(np.linalg.norm(d1) * np.linalg.norm(d2)):
                return False
        g = gone[0]
        alive[g] = False
        for x in apex:
            if x in faces_of:
                faces_of[x].discard(g)
        for fi in faces_of[v]:
            if fi != g:
                faces[fi][faces[fi] == v] = t
        faces_of[t] = (faces_of[t] | faces_of[v]) - {g}
        del faces_of[v]
        return True

    version = dict.fromkeys(nxt, 0)
    heap = []
    for v in nxt:
        c = cost(v)
        if c is not None:
            heap.append((c, v, 0))
    heapq.heapify(heap)
    while heap:
        c, v, ver = heapq.heappop(heap)
        if v not in version or version[v] != ver:
            continue
        p, n = prv[v], nxt[v]
        # join onto the nearer neighbour first: the faces around v move least
        near = sorted((p, n), key=lambda t: float(np.linalg.norm(vertices[t] - vertices[v])))
        if not any(try_collapse(v, t) for t in near):
            continue
        nxt[p], prv[n] = n, p
        covered[p] = covered[p] + [v] + covered.pop(v)
        del nxt[v], prv[v], version[v]
        loop_size[loop_of[v]] -= 1
        for w in (p, n):
            version[w] += 1
            cw = cost(w)
            if cw is not None:
                heapq.heappush(heap, (cw, w, version[w]))
    return faces[alive]


# --- holes --------------------------------------------------------------------

#: holes closed by :func:`close_holes`: those whose opening (the area of the rim's vector
#: area) is at most this share of the surface; a wider opening is the model's (a bowl, a mask)
HOLE_SHARE = 0.10
#: rims longer than this (vertices) are left open: the ear clipping is quadratic
HOLE_MAX_RIM = 400


@dataclass(frozen=True)
class ClosedHoles:
    """A mesh with its small holes closed by :func:`close_holes`.

    mesh : the input's vertices and faces, then the faces closing each hole (no vertex added)
    closed : holes closed
    left_open : holes left open (too wide for the model, a rim that is not a simple loop
      seen from its normal, or a closing face that would repeat an edge)
    """

    mesh: Mesh
    closed: int
    left_open: int


def border_loops(faces: np.ndarray, n_vertices: int) -> list[list[int]] | None:
    """Each open border of `faces` (f, 3) int as its vertices in the faces' winding order
    (edge v[i] -> v[i+1] belongs to a face); None where a vertex has two border edges
    leaving it (the border is not a set of simple loops)."""
    faces = np.asarray(faces, dtype=np.int64)
    a, b = faces.reshape(-1), np.roll(faces, -1, axis=1).reshape(-1)
    key = np.minimum(a, b) * n_vertices + np.maximum(a, b)
    _, inv, count = np.unique(key, return_inverse=True, return_counts=True)
    border = count[inv.reshape(-1)] == 1
    nxt: dict[int, int] = {}
    for u, w in zip(a[border].tolist(), b[border].tolist()):
        if u in nxt:
            return None
        nxt[u] = w
    loops, seen = [], set()
    for start in nxt:
        if start in seen:
            continue
        loop, v = [], start
        while v not in seen:
            if v not in nxt:
                return None
            seen.add(v)
            loop.append(v)
            v = nxt[v]
        if v != start:
            return None
        loops.append(loop)
    return loops


def _smallest_angle(a, b, c) -> float:
    """Smallest angle (radians) of the 2-D triangle a, b, c."""
    out = math.pi
    for o, u, w in ((a, b, c), (b, c, a), (c, a, b)):
        ux, uy, wx, wy = u[0] - o[0], u[1] - o[1], w[0] - o[0], w[1] - o[1]
        lu, lw = math.hypot(ux, uy), math.hypot(wx, wy)
        if lu == 0 or lw == 0:
            return 0.0
        out = min(out, math.acos(max(-1.0, min(1.0, (ux * wx + uy * wy) / (lu * lw)))))
    return out


def _ear_clip(p: np.ndarray) -> list[tuple[int, int, int]] | None:
    """Triangles (indices into `p`) filling the simple polygon `p` (n, 2), counter-clockwise;
    None when it is not simple enough to clip. Of the ears, the one with the largest smallest
    angle goes first, so the fill has few slivers."""
    idx = list(range(len(p)))
    tris: list[tuple[int, int, int]] = []

    def cross(o, u, w):
        return (u[0] - o[0]) * (w[1] - o[1]) - (u[1] - o[1]) * (w[0] - o[0])

    while len(idx) > 3:
        q = p[idx]
        prev, nxt = np.roll(q, 1, axis=0), np.roll(q, -1, axis=0)
        turn = (q[:, 0] - prev[:, 0]) * (nxt[:, 1] - prev[:, 1]) - (q[:, 1] - prev[:, 1]) * (nxt[:, 0] - prev[:, 0])
        convex = turn > 1e-18
        best, best_q = -1, -1.0
        for i in np.nonzero(convex)[0].tolist():
            a, b, c = prev[i], q[i], nxt[i]
            # no other rim vertex inside (or on) the ear
            others = np.ones(len(q), bool)
            others[[(i - 1) % len(q), i, (i + 1) % len(q)]] = False
            r = q[others]
            d1 = (b[0] - a[0]) * (r[:, 1] - a[1]) - (b[1] - a[1]) * (r[:, 0] - a[0])
            d2 = (c[0] - b[0]) * (r[:, 1] - b[1]) - (c[1] - b[1]) * (r[:, 0] - b[0])
            d3 = (a[0] - c[0]) * (r[:, 1] - c[1]) - (a[1] - c[1]) * (r[:, 0] - c[0])
            if ((d1 >= 0) & (d2 >= 0) & (d3 >= 0)).any():
                continue
            quality = _smallest_angle(a, b, c)
            if quality > best_q:
                best, best_q = i, quality
        if best < 0:
            return None
        n = len(idx)
        tris.append((idx[(best - 1) % n], idx[best], idx[(best + 1) % n]))
        del idx[best]
    a, b, c = p[idx[0]], p[idx[1]], p[idx[2]]
    if cross(a, b, c) <= 0:
        return None
    tris.append((idx[0], idx[1], idx[2]))
    return tris


def close_holes(mesh: Mesh, share: float = HOLE_SHARE) -> ClosedHoles:
    """`mesh` with every hole whose opening is at most `share` of its surface closed.

    A papercraft model is glued shut: the five holes under the Stanford bunny are where the
    scanner saw nothing, and their rims, kept by any decimation, make thin faces that hold no
    label. Each rim is seen along its vector area's normal (the direction it faces) and
    clipped into triangles there (a rim that is not a simple polygon seen so is left open);
    the closing faces run against the rim's faces, so the winding stays consistent, and a
    hole is left open where a closing face would repeat an existing edge. No vertex is added
    or moved: the rim is where it was, the fill is the flattest surface over it."""
    nv = len(mesh.vertices)
    loops = border_loops(mesh.faces, nv)
    if not loops:
        return ClosedHoles(mesh, 0, 0 if loops is not None else topology(mesh.faces, nv).boundary_loops)
    area = float(mesh.area.sum())
    a, b = mesh.faces.reshape(-1), np.roll(mesh.faces, -1, axis=1).reshape(-1)
    edges = set((np.minimum(a, b) * nv + np.maximum(a, b)).tolist())
    new: list[tuple[int, int, int]] = []
    closed = 0
    for loop in loops:
        p = mesh.vertices[loop]
        vector_area = 0.5 * np.cross(p, np.roll(p, -1, axis=0)).sum(axis=0)
        size = float(np.linalg.norm(vector_area))
        if len(loop) < 3 or len(loop) > HOLE_MAX_RIM or size <= 0 or size > share * area:
            continue
        normal = vector_area / size
        # (u, w, normal) is right-handed, so the rim runs counter-clockwise in (u, w); the
        # rim's faces run along it the other way round, so each clipped triangle is reversed
        u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        w = np.cross(normal, u)
        flat = np.c_[(p - p.mean(axis=0)) @ u, (p - p.mean(axis=0)) @ w]
        tris = _ear_clip(flat)
        if tris is None:
            continue
        fill = [(loop[k], loop[j], loop[i]) for i, j, k in tris]
        chords = {min(x, y) * nv + max(x, y) for t in fill for x, y in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
        rim = {min(x, y) * nv + max(x, y) for x, y in zip(loop, loop[1:] + loop[:1])}
        if (chords - rim) & edges:
            continue                             # a chord already joins two rim vertices elsewhere
        edges |= chords
        new.extend(fill)
        closed += 1
    if not new:
        return ClosedHoles(mesh, 0, len(loops))
    faces = np.concatenate([mesh.faces, np.asarray(new, dtype=np.int64)])
    out = mesh_from_arrays(mesh.vertices, faces, name=mesh.name)
    return ClosedHoles(out, closed, len(loops) - closed)


# --- simplify -----------------------------------------------------------------

#: decimation attempts, (aggressiveness, starting stretch); each is run and the one that
#: lies closest to the original wins. The stretch scales the normalised mesh, which moves
#: fast-simplification's absolute collapse thresholds: a large stretch and a low
#: aggressiveness follow the quadric error closely but stop short, so a pass that stops
#: short is followed by another at half the stretch until the count is reached. Which
#: setting keeps a thin feature (a tail, an ear) differs from mesh to mesh and count to
#: count, hence several.
ATTEMPTS = ((3.0, 4.0), (3.0, 16.0), (4.0, 4.0), (4.0, 16.0), (5.0, 1.0), (5.0, 16.0), (7.0, 1.0), (7.0, 2.0))
#: a mesh of more faces than this (and more than 4x the target) is first reduced once to that
#: many (aggressiveness 5), so the attempts run on a small mesh
PRE_REDUCE = 20_000
#: how far (a fraction of the target edge length) a coarsened border may stray from the
#: original rim: 0.15 keeps a hole's rim within the interior's error (69k bunny at 1000 faces:
#: largest distance 1.1 % of its height, against 2.6 % with no bound)
BORDER_DEVIATION = 0.15
#: slivers are flipped wider (:func:`flip_slivers`) where the surface moves by at most this
#: fraction of the target edge length, in results of at most FLIP_MAX_FACES faces
FLIP_DEVIATION = 0.02
FLIP_MAX_FACES = 6000
#: an attempt ranked better (`rank` of :func:`simplify`) is taken over the nearest only when
#: its largest distance from the original is at most this many times the nearest one's
RANK_SLACK = 1.3
#: points per surface for the error that picks the best attempt, and the candidate faces per
#: point (the nearest dense samples' faces; the reported error uses 8)
_QUICK_SAMPLES = 1500
_QUICK_NEIGHBOURS = 4


def target_edge_length(mesh: Mesh, faces: int) -> float:
    """Edge length (mesh units) of equilateral triangles covering the mesh's area with `faces` faces."""
    return math.sqrt(4.0 * float(mesh.area.sum()) / (math.sqrt(3.0) * max(faces, 1)))


@dataclass(frozen=True, eq=False)
class Reference:
    """Dense samples of an original surface, made once and reused to measure its simplifications.

    triangles : (f, 3, 3) float64, the original's faces
    points : (k, 3) float64, points on it (every vertex, then area-weighted random points)
    dense_face : (d,) int64, the faces of denser samples, and tree, a KD-tree of those
      samples, for finding which of its faces lie near a point
    """

    triangles: np.ndarray
    points: np.ndarray
    dense_face: np.ndarray
    tree: object

    @staticmethod
    def of(mesh: Mesh, samples: int = 60_000, seed: int = 0) -> Reference:
        rng = np.random.default_rng(seed)
        pts, _ = _sample(mesh.vertices, mesh.faces, samples, rng)
        dense, dense_face = _sample(mesh.vertices, mesh.faces, max(samples, 3 * mesh.n_faces), rng)
        from scipy.spatial import cKDTree

        return Reference(mesh.vertices[mesh.faces], pts, dense_face, cKDTree(dense))

    def error(self, vertices: np.ndarray, faces: np.ndarray, samples: int | None = None,
              seed: int = 1, k: int = 8) -> ShapeError:
        """Distance between this surface and triangles `faces` (g, 3) over `vertices` (w, 3), both ways."""
        rng = np.random.default_rng(seed)
        count = len(self.points) if samples is None else samples
        n = len(self.points)
        here = self.points if samples is None else self.points[rng.choice(n, min(samples, n), replace=False)]
        there, _ = _sample(vertices, faces, count, rng)
        dense, dense_face = _sample(vertices, faces, max(count, 20 * len(faces)), rng)
        from scipy.spatial import cKDTree

        d_here = _distances(here, vertices[faces], cKDTree(dense), dense_face, k)
        d_there = _distances(there, self.triangles, self.tree, self.dense_face, k)
        both = np.concatenate([d_here, d_there])
        return ShapeError(float(both.max()), float(both.mean()), len(both))


def simplify(mesh: Mesh, faces: int, reference: Reference | None = None, rank=None,
             best_rank: int = 1, attempts: tuple[tuple[float, float], ...] = ATTEMPTS) -> Simplification:
    """`mesh` reduced to `faces` faces (within :data:`FACE_TOLERANCE` or 2 faces, whichever is
    more: a closed mesh has an even count), topology kept.

    Every setting of :data:`ATTEMPTS` is tried; of those that keep the topology and the
    count, the one nearest the original (largest distance, then mean distance, on a few
    thousand points each way) is returned. `reference` (:meth:`Reference.of` the original)
    saves sampling the original again when one mesh is simplified many times, and is what
    the attempts are measured against (so `mesh` may itself be a simplification of it).

    rank : callable(Mesh) -> int, higher is better (e.g. how well the faces hold labels);
      when given, the attempt of the highest rank wins, the nearest among equals. Attempts
      are ranked nearest first, and ranking stops at one of `best_rank` or at attempts
      further from the original than :data:`RANK_SLACK` times the nearest one.
    attempts : the (aggressiveness, stretch) settings to try (default :data:`ATTEMPTS`)

    Raises :class:`MeshError` when `faces` is out of range or no attempt keeps the
    mesh's topology (the message says which counts to try instead)."""
    n = mesh.n_faces
    if faces < MIN_FACES:
        raise MeshError(f"{mesh.name}: cannot simplify to {faces} faces; ask for at least {MIN_FACES}")
    if faces > n:
        raise MeshError(f"{mesh.name}: cannot simplify to {faces} faces, the mesh has only {n}")
    want = topology(mesh.faces, len(mesh.vertices))
    if faces == n:
        return Simplification(mesh, n, faces, want, 0.0, rank(mesh) if rank is not None else None)

    centre = 0.5 * (mesh.vertices.min(axis=0) + mesh.vertices.max(axis=0))
    size = float(np.linalg.norm(np.ptp(mesh.vertices, axis=0))) or 1.0
    unit = (mesh.vertices - centre) / size
    start = mesh.faces
    lock = want.boundary_loops > 0
    slack = max(FACE_TOLERANCE * faces, 2.0)
    lo, hi = faces - slack, faces + slack
    if len(start) > PRE_REDUCE and len(start) > 4 * faces:
        unit, start = _reduce(unit, start, max(PRE_REDUCE, 4 * faces), lock, want)
    if lock:
        # a rim vertex can only be joined onto its neighbour when the faces around it are about as
        # large as the new rim edge (else they turn over): decimate the inside first, border locked
        if len(start) > 3 * faces:
            unit, start = _reduce(unit, start, 3 * faces, lock, want)
        edge = target_edge_length(mesh, faces) / size
        unit, start = _compact(unit, coarsen_boundary(unit, start, edge, BORDER_DEVIATION * edge))
    if reference is None:
        reference = Reference.of(mesh, samples=_QUICK_SAMPLES)
    found = []
    tried: list[str] = []
    fewest = None
    for agg, stretch in attempts:
        v, f = _decimate(unit, start, faces, agg, stretch, lock, lo)
        fewest = len(f) if fewest is None else min(fewest, len(f))
        if not lo <= len(f) <= hi:
            tried.append(f"stopped at {len(f)} faces")
            continue
        v, f = _compact(v, f)
        topo = topology(f, len(v))
        if not _acceptable(topo, want):
            tried.append("not manifold" if not topo.manifold and want.manifold else
                         f"{topo.components} pieces" if topo.components != want.components else
                         f"{topo.boundary_loops} boundary loops" if topo.boundary_loops != want.boundary_loops else
                         f"Euler characteristic {topo.euler}")
            continue
        v = v * size + centre
        if len(f) <= FLIP_MAX_FACES:
            f = flip_slivers(v, f, FLIP_DEVIATION * target_edge_length(mesh, faces))
        out = mesh_from_arrays(v, f, name=mesh.name)
        topo = topology(out.faces, len(out.vertices))
        if not _acceptable(topo, want):          # vertices the decimator put on one point were merged
            tried.append("vertices merged")
            continue
        err = reference.error(out.vertices, out.faces, samples=_QUICK_SAMPLES, k=_QUICK_NEIGHBOURS)
        found.append(((err.max, err.mean), out, topo, agg))
    best = None
    found.sort(key=lambda c: c[0])
    for key, out, topo, agg in found:
        if best is not None and key[0] > RANK_SLACK * found[0][0][0]:
            break                           # a better rank may not cost much more shape than that
        level = rank(out) if rank is not None else None
        if best is None or (level is not None and level > best[1]):
            best = (out, level, agg, topo)
        if level is None or level >= best_rank:
            break
    if best is not None:
        out, level, agg, topo = best
        return Simplification(out, n, faces, topo, agg, level)
    if fewest is not None and fewest > hi:
        raise MeshError(f"{mesh.name}: cannot simplify to {faces} faces and keep the mesh {want.describe()}: "
                        f"the fewest reached was {fewest}; ask for at least {fewest}")
    seen = ", ".join(sorted(set(tried))[:4])
    raise MeshError(f"{mesh.name}: no way found to simplify its {n} faces to {faces} and keep it "
                    f"{want.describe()} (the attempts gave: {seen}); try a somewhat larger face count")


def _reduce(vertices, faces, target: int, lock_border: bool, want: Topology):
    """A first, plain reduction towards `target` faces (the input back if it breaks the topology)."""
    v, f = _compact(*_decimate(vertices, faces, target, 5.0, 1.0, lock_border, 0.0))
    return (v, f) if _acceptable(topology(f, len(v)), want) else (vertices, faces)


def _decimate(vertices, faces, target: int, agg: float, stretch: float, lock_border: bool, lo: float):
    """Passes of fast-simplification towards `target` faces, fins removed after each; a pass that
    stops short is followed by one at half the stretch, one that went below `lo` (fins taken
    out) by one aiming that much higher."""
    import fast_simplification

    v, f = np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    ask = target
    for _ in range(24):
        if len(f) <= max(ask, lo) or stretch < 1e-4:
            break
        v2, f2 = fast_simplification.simplify(v * stretch, f, target_count=int(ask), agg=agg,
                                              preserve_border=lock_border)
        f2 = _drop_fins(np.asarray(f2, dtype=np.int64))
        if len(f2) < lo and ask < len(f):
            # fins removed took the count below the range: aim higher from the same mesh
            ask = min(round(ask + (target - len(f2))), len(f))
            continue
        if len(f2) == len(f):
            stretch /= 2.0
            continue
        v, f = _compact(np.asarray(v2, dtype=np.float64) / stretch, f2)
        stretch /= 2.0
    return v, f


# --- relaxation -----------------------------------------------------------------

#: :func:`relax`: rounds of moves, and the share of the way to its ring's centre a vertex moves in one
RELAX_ROUNDS = 4
RELAX_STEP = 0.5
#: points of the original :func:`relax` measures each round with
_RELAX_SAMPLES = 4000


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit normals (v, 3) of `vertices` (v, 3) over `faces` (f, 3)."""
    tri = vertices[faces]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    vn = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(vn, faces[:, k], fn)
    ln = np.linalg.norm(vn, axis=1, keepdims=True)
    return np.divide(vn, ln, out=np.zeros_like(vn), where=ln > 0)


def _nearest_on(reference: Reference, points: np.ndarray, k: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Nearest points (p, 3) on the original surface to `points` (p, 3), and their distances (p,)
    (the exact nearest among the faces of the `k` nearest dense samples)."""
    from trimesh.triangles import closest_point

    tree: Any = reference.tree                     # a scipy cKDTree (imported where it is made)
    k = min(k, tree.n)
    _, idx = tree.query(points, k=k)
    cand = reference.dense_face[np.asarray(idx).reshape(len(points), k)]
    q = np.repeat(points, k, axis=0)
    cp = closest_point(reference.triangles[cand.reshape(-1)], q).reshape(len(points), k, 3)
    d = np.linalg.norm(cp - points[:, None], axis=2)
    j = d.argmin(axis=1)
    rows = np.arange(len(points))
    return cp[rows, j], d[rows, j]


#: barycentric points per face where :func:`_face_errors` measures (the centre, towards each
#: corner, and each side's middle): the same points on a face before and after a move,
#: so a move is judged by what it changed, not by which random points were drawn
_BARY = np.array([[1, 1, 1], [4, 1, 1], [1, 4, 1], [1, 1, 4], [1, 1, 0], [0, 1, 1], [1, 0, 1]],
                 dtype=np.float64)
_BARY /= _BARY.sum(axis=1, keepdims=True)


def _face_errors(reference: Reference, here: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Largest distance (f,) between each face of `faces` over `vertices` and the original: of its
    points :data:`_BARY` to the original, and of the original's points `here` (p, 3) that lie
    nearest to it (among the faces of their 4 nearest such points)."""
    from scipy.spatial import cKDTree
    from trimesh.triangles import closest_point

    tri = vertices[faces]
    pts = np.einsum("bk,fkd->fbd", _BARY, tri).reshape(-1, 3)
    pts_face = np.repeat(np.arange(len(faces)), len(_BARY))
    k = 4
    _, idx = cKDTree(pts).query(here, k=k)
    cand = pts_face[idx]                                             # (p, k)
    q = np.repeat(here, k, axis=0)
    d = np.linalg.norm(closest_point(tri[cand.reshape(-1)], q) - q, axis=1).reshape(-1, k)
    j = d.argmin(axis=1)
    out = np.zeros(len(faces))
    np.maximum.at(out, cand[np.arange(len(here)), j], d[np.arange(len(here)), j])
    _, dist = _nearest_on(reference, pts, k=4)
    np.maximum.at(out, pts_face, dist)
    return out


def relax(vertices: np.ndarray, faces: np.ndarray, reference: Reference, budget: float,
          rounds: int = RELAX_ROUNDS, step: float = RELAX_STEP) -> np.ndarray:
    """Vertices (v, 3) moved over the surface so the triangles grow rounder (labels need room),
    while the shape stays within `budget` (mesh units) of the original.

    Each round every vertex not on an open border moves `step` of the way towards the
    area-weighted centre of its faces, along its tangent plane; it is then put back at the
    same height over the original it had (the decimator's placement off the surface halves
    its error; dropping that would cost it). A move is undone where it turns a face over
    (normal more than 60 degrees from the one it started with) or takes a face further than
    `budget` from the original and further than it was: the faces at thin features, which
    the decimator made small to keep the shape, stay as they are. Faces and their order are
    not changed, so the topology is the input's.

    vertices : (v, 3) float64; faces : (f, 3) int64; reference : :meth:`Reference.of` the original
    """
    v = np.array(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    rng = np.random.default_rng(2)
    n = len(reference.points)
    here = reference.points[rng.choice(n, min(_RELAX_SAMPLES, n), replace=False)]
    start = _unit_normals(v[faces])
    border = np.zeros(len(v), bool)
    loops = border_loops(faces, len(v))
    for loop in loops or []:
        border[loop] = True
    if loops is None:
        return v                                          # a border that is not simple loops: leave it
    err = _face_errors(reference, here, v, faces)
    area = np.zeros(len(v))
    for _ in range(rounds):
        tri = v[faces]
        fa = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        centre = np.zeros_like(v)
        area[:] = 0.0
        for k in range(3):
            np.add.at(centre, faces[:, k], fa[:, None] * tri.mean(axis=1))
            np.add.at(area, faces[:, k], fa)
        normal = _vertex_normals(v, faces)
        move = np.divide(centre, area[:, None], out=v.copy(), where=area[:, None] > 0) - v
        move -= np.einsum("ij,ij->i", move, normal)[:, None] * normal
        move[border] = 0.0
        near, _ = _nearest_on(reference, v)
        height = np.einsum("ij,ij->i", v - near, normal)
        moved_near, _ = _nearest_on(reference, v + step * move)
        proposal = moved_near + height[:, None] * normal
        proposal[border] = v[border]
        keep = np.linalg.norm(move, axis=1) > 0
        while keep.any():
            # undoing a move changes the faces around that vertex too: until none is too far
            trial = np.where(keep[:, None], proposal, v)
            new_err = _face_errors(reference, here, trial, faces)
            turned = np.einsum("ij,ij->i", _unit_normals(trial[faces]), start) < 0.5
            bad = ((new_err > budget) & (new_err > err)) | turned
            # a face none of whose corners moved may still look further (a point of the original
            # now nearest it rather than a moved neighbour): only its moved corners can be undone
            undo = faces[bad].reshape(-1)
            undo = undo[keep[undo]]
            if not len(undo):
                break
            keep[undo] = False
        if not keep.any():
            break
        v, err = trial, new_err
    return v


# --- shape error --------------------------------------------------------------

def _sample(vertices: np.ndarray, faces: np.ndarray, count: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """Points (k, 3) on triangles `faces` over `vertices`: every vertex used, then `count`
    area-weighted random points; and the face each lies on (k,)."""
    tri = vertices[faces]                                          # (f, 3, 3)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    total = float(area.sum())
    if total > 0:
        face = rng.choice(len(area), size=count, p=area / total)
    else:
        face = rng.integers(0, len(area), size=count)
    r = rng.random((count, 2))
    flip = r.sum(axis=1) > 1
    r[flip] = 1 - r[flip]
    t = tri[face]
    pts = t[:, 0] + r[:, :1] * (t[:, 1] - t[:, 0]) + r[:, 1:] * (t[:, 2] - t[:, 0])
    corner_face = np.repeat(np.arange(len(faces)), 3)
    _, first = np.unique(faces.reshape(-1), return_index=True)
    vpts = vertices[faces.reshape(-1)[first]]
    return np.concatenate([vpts, pts]), np.concatenate([corner_face[first], face])


def _distances(points: np.ndarray, triangles: np.ndarray, tree, dense_face: np.ndarray,
               k: int = 8) -> np.ndarray:
    """Distance (p,) from each point to the surface of `triangles` (f, 3, 3): the exact distance to
    the faces of its `k` nearest dense samples (a KD-tree `tree` of points on those faces,
    `dense_face` the face of each), never less than the true distance."""
    from trimesh.triangles import closest_point

    k = min(k, tree.n)
    _, idx = tree.query(points, k=k)
    cand = dense_face[np.asarray(idx).reshape(len(points), k)]      # (p, k)
    out = np.empty(len(points))
    chunk = 50_000
    for s in range(0, len(points), chunk):
        c = cand[s:s + chunk]
        q = np.repeat(points[s:s + chunk], k, axis=0)
        cp = closest_point(triangles[c.reshape(-1)], q)
        out[s:s + chunk] = np.linalg.norm(cp - q, axis=1).reshape(-1, k).min(axis=1)
    return out


def shape_error(original: Mesh | Reference, simplified: Mesh, samples: int = 60_000, k: int = 8) -> ShapeError:
    """How far `simplified` lies from `original`, both ways (Hausdorff-style), in mesh units.

    Points are every vertex plus `samples` area-weighted random points on each surface;
    each is measured exactly against the candidate faces of the other surface found
    through a KD-tree of that surface's own denser samples, so no point's distance is
    under-reported (the largest distance may lie between the points measured); `k` candidate
    faces per point (fewer can only over-report)."""
    ref = original if isinstance(original, Reference) else Reference.of(original, samples=samples)
    return ref.error(simplified.vertices, simplified.faces, k=k)


# --- output -------------------------------------------------------------------

def obj_bytes(mesh: Mesh, comment: str = "") -> bytes:
    """The mesh as a Wavefront OBJ that :func:`papertemplates.mesh.load_mesh` reads back into the
    same vertices (bit for bit), faces and face order, so a net made from `mesh` checks against it."""
    lines = [f"# {line}" for line in comment.splitlines()] if comment else []
    lines += [f"v {x!r} {y!r} {z!r}" for x, y, z in mesh.vertices.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces.tolist()]
    return ("\n".join(lines) + "\n").encode("ascii")


# --- error-bounded collapse -------------------------------------------------------

#: :func:`bounded_collapse`: steps a side of the barycentric grid measured on each new face against
#: the original (6: 28 points a face)
_GRID = 6
#: and faces whose grid comes within FINE_SHARE of the bound again on a grid of this many steps (the
#: dinosaur's faces passed 0.9 % by 0.08 % between the points of the 6-step grid)
_FINE_GRID = 14
FINE_SHARE = 0.7
#: a collapse may leave no new face with a smallest angle under this (radians, about 11 degrees)
#: unless the faces it replaces already had one that small
NEEDLE_ANGLE = 0.2
#: a collapse or flip may turn no face's normal by more than this (cosine: 60 degrees)
TURN_COS = 0.5
#: a vertex move is tried in this many directions over its tangent plane, by these shares of the
#: longest side of its faces, and made when the smallest incircle of its faces grows by this factor
_MOVE_DIRECTIONS = 8
_MOVE_STEPS = np.array([0.08, 0.16, 0.3])
MOVE_GAIN = 1.02
#: shares of the way to the centre of its faces a smoothing step (:meth:`_Collapser.smooth`) tries
SMOOTH_STEPS = np.array([0.5, 0.25])


def _grid_bary(n: int) -> np.ndarray:
    """Barycentric points (k, 3) of a triangle: the grid of `n` steps a side, corners included
    (a moved vertex is where a face strays furthest as often as not)."""
    pts = [(i, j, n - i - j) for i in range(n + 1) for j in range(n + 1 - i)]
    return np.array(pts, dtype=np.float64) / n


def _closest_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance (...) from points `p` to triangles (`a`, `b`, `c`), all (..., 3) and broadcast
    together (Ericson's closest-point regions; coordinates taken apart, as sums over an axis of
    three cost more than the arithmetic)."""
    px, py, pz = p[..., 0], p[..., 1], p[..., 2]
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    abx, aby, abz = b[..., 0] - ax, b[..., 1] - ay, b[..., 2] - az
    acx, acy, acz = c[..., 0] - ax, c[..., 1] - ay, c[..., 2] - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = apx * abx + apy * aby + apz * abz
    d2 = apx * acx + apy * acy + apz * acz
    ab_ab = abx * abx + aby * aby + abz * abz
    ab_ac = abx * acx + aby * acy + abz * acz
    ac_ac = acx * acx + acy * acy + acz * acz
    d3, d4 = d1 - ab_ab, d2 - ab_ac                 # (p - b) . ab, (p - b) . ac
    d5, d6 = d1 - ab_ac, d2 - ac_ac                 # (p - c) . ab, (p - c) . ac
    vc, vb, va = d1 * d4 - d3 * d2, d5 * d2 - d1 * d6, d3 * d6 - d5 * d4
    with np.errstate(invalid="ignore", divide="ignore"):
        # a region's parameters are only taken where its test holds, where their divisor is not 0
        # (but on a degenerate triangle, where the last step makes them finite)
        denom = va + vb + vc
        s = vb / denom
        t = vc / denom
        e1, e2 = d4 - d3, d5 - d6
        w_bc = e1 / (e1 + e2)
        # the regions in reverse order of Ericson's tests, so that the first that holds wins
        bc = (va <= 0) & (e1 >= 0) & (e2 >= 0)
        s, t = np.where(bc, 1.0 - w_bc, s), np.where(bc, w_bc, t)
        ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        s, t = np.where(ac, 0.0, s), np.where(ac, d2 / (d2 - d6), t)
        cc = (d6 >= 0) & (d5 <= d6)
        s, t = np.where(cc, 0.0, s), np.where(cc, 1.0, t)
        ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        s, t = np.where(ab, d1 / (d1 - d3), s), np.where(ab, 0.0, t)
        bb = (d3 >= 0) & (d4 <= d3)
        s, t = np.where(bb, 1.0, s), np.where(bb, 0.0, t)
        aa = (d1 <= 0) & (d2 <= 0)
        s, t = np.where(aa, 0.0, s), np.where(aa, 0.0, t)
    finite = np.isfinite(s) & np.isfinite(t)
    s, t = np.where(finite, s, 0.0), np.where(finite, t, 0.0)
    dx, dy, dz = apx - s * abx - t * acx, apy - s * aby - t * acy, apz - s * abz - t * acz
    return np.sqrt(dx * dx + dy * dy + dz * dz)


def point_triangle_distance(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Distance (p, t) from each of `points` (p, 3) to each triangle of `tri` (t, 3, 3)."""
    return _closest_distance(points[:, None, :], tri[None, :, 0], tri[None, :, 1], tri[None, :, 2])


def _distance_to(reference: Reference, points: np.ndarray, k: int = 4) -> np.ndarray:
    """Distance (p,) from `points` (p, 3) to the original surface: to the nearest of the faces of
    their `k` nearest dense samples (never less than the true distance)."""
    tree: Any = reference.tree
    k = min(k, tree.n)
    _, idx = tree.query(points, k=k)
    tri = reference.triangles[reference.dense_face[np.asarray(idx).reshape(len(points), k)]]   # (p, k, 3, 3)
    return _closest_distance(points[:, None, :], tri[:, :, 0], tri[:, :, 1], tri[:, :, 2]).min(axis=1)


@dataclass(frozen=True, eq=False)
class BoundedCollapse:
    """What :func:`bounded_collapse` made.

    mesh : the result (the input's topology)
    start_faces : faces of the mesh it started from
    collapses, flips, moves : edges collapsed and flipped, vertices moved
    smooths : vertices moved by the smoothing passes (:meth:`_Collapser.smooth`)
    share : share of the corner labels `kept` says the result's faces place
    bound : the largest distance allowed (mesh units)
    tracked : the largest distance of the original's pieces from the result at the end (mesh
      units; an upper bound for every point of the original)
    cpu_seconds : processor time the collapse took (this process)
    gave_up : whether it stopped at `give_up` (see :func:`bounded_collapse`)
    """

    mesh: Mesh
    start_faces: int
    collapses: int
    flips: int
    moves: int
    share: float
    bound: float
    tracked: float
    cpu_seconds: float = 0.0
    gave_up: bool = False
    smooths: int = 0


class _Collapser:
    """A closed (or bordered, border locked) manifold mesh changed one edge at a time, with every
    point of the original kept assigned to a face whose distance bounds its distance to the surface."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, reference: Reference, bound: float):
        self.v = np.array(vertices, dtype=np.float64)
        self.f = np.array(faces, dtype=np.int64)
        self.alive = np.ones(len(self.f), bool)
        self.ref, self.bound = reference, bound
        self.faces_of: list[set[int]] = [set() for _ in range(len(self.v))]
        for fi, tri in enumerate(self.f.tolist()):
            for x in tri:
                self.faces_of[x].add(fi)
        loops = border_loops(self.f, len(self.v)) or []
        self.locked = np.zeros(len(self.v), bool)
        for loop in loops:
            self.locked[loop] = True
        self.quadric = self._quadrics()
        self.grid = _grid_bary(_GRID)
        self.fine = _grid_bary(_FINE_GRID)
        self.coarse = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [1 / 3, 1 / 3, 1 / 3]])
        self._assign()
        self.collapses = self.flips = self.moves = self.smooths = 0
        self.dirty = np.ones(len(self.f), bool)            # faces changed since their labels were judged
        self.refused = np.zeros(len(self.f), bool)         # faces all of whose changes were refused

    def _quadrics(self) -> np.ndarray:
        """(v, 4, 4) plane quadrics, area-weighted, of each vertex's faces."""
        tri = self.v[self.f]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        area = np.linalg.norm(n, axis=1)
        unit = np.divide(n, area[:, None], out=np.zeros_like(n), where=area[:, None] > 0)
        plane = np.c_[unit, -np.einsum("ij,ij->i", unit, tri[:, 0])]
        q = 0.5 * area[:, None, None] * plane[:, :, None] * plane[:, None, :]
        out = np.zeros((len(self.v), 4, 4))
        for k in range(3):
            np.add.at(out, self.f[:, k], q)
        return out

    def _assign(self) -> None:
        """Each piece of the original (:func:`_pieces`) to the face nearest its centre (among the
        faces of its 4 nearest face points), and its distance from that face."""
        from scipy.spatial import cKDTree

        self.pieces = _pieces(self.ref.triangles, 2.0 * self.bound)
        centre = self.pieces.mean(axis=1)
        tri = self.v[self.f]
        grid = np.einsum("bk,fkd->fbd", _BARY, tri).reshape(-1, 3)
        owner = np.repeat(np.arange(len(self.f)), len(_BARY))
        _, idx = cKDTree(grid).query(centre, k=4)
        cand = owner[idx]                                                    # (e, 4)
        d = np.stack([self._piece_distance(self.pieces, tri[cand[:, j]]) for j in range(4)], axis=1)
        j = d.argmin(axis=1)
        face = cand[np.arange(len(centre)), j]
        self.dist = d[np.arange(len(centre)), j]
        order = np.argsort(face, kind="stable")
        cuts = np.searchsorted(face[order], np.arange(len(self.f) + 1))
        self.members = [order[cuts[i]:cuts[i + 1]] for i in range(len(self.f))]

    @staticmethod
    def _piece_distance(pieces: np.ndarray, tri: np.ndarray) -> np.ndarray:
        """Largest distance (e,) of the corners of `pieces` (e, 3, 3) from triangles `tri` (e, 3, 3),
        pair by pair: the distance to one triangle is convex, so no point of a piece is further."""
        return _closest_distance(pieces, tri[:, None, 0], tri[:, None, 1], tri[:, None, 2]).max(axis=1)

    def neighbours(self, x: int) -> set[int]:
        return {int(y) for fi in self.faces_of[x] for y in self.f[fi]} - {x}

    def _admissible(self, tri: np.ndarray, old_n: np.ndarray, old_min: float) -> bool:
        """Whether new faces `tri` (k, 3, 3), replacing faces of unit normals `old_n` (k, 3) whose
        smallest angle was `old_min`, turn no face too far, make no new needle and stay within
        the bound of the original (the cheap tests first)."""
        if (np.einsum("ij,ij->i", _unit_normals(tri), old_n) < TURN_COS).any():
            return False
        if float(_min_angles(tri).min()) < min(old_min, NEEDLE_ANGLE):
            return False
        return self._surface_ok(tri)

    def _surface_ok(self, tri: np.ndarray) -> bool:
        """Whether the points of new faces `tri` (k, 3, 3) lie within the bound of the original."""
        # the corners and the middle first: most changes refused are refused on those alone
        pts = np.einsum("bk,fkd->fbd", self.coarse, tri).reshape(-1, 3)
        if _distance_to(self.ref, pts).max() > self.bound:
            return False
        pts = np.einsum("bk,fkd->fbd", self.grid, tri)
        d = _distance_to(self.ref, pts.reshape(-1, 3)).reshape(len(tri), -1).max(axis=1)
        if d.max() > self.bound:
            return False
        # a face near the bound on its grid may pass it between the grid's points: a finer grid there
        near = d > FINE_SHARE * self.bound
        if near.any():
            pts = np.einsum("bk,fkd->fbd", self.fine, tri[near]).reshape(-1, 3)
            return bool(_distance_to(self.ref, pts).max() <= self.bound)
        return True

    def _reassign(self, ring: list[int], new_faces: list[int], tri: np.ndarray):
        """The pieces of the original on faces `ring` measured against triangles `tri` (k, 3, 3) of
        `new_faces` (each piece's distance from a face: its corners' largest): (pieces, their new
        face, distance), or None when one lies further than the bound."""
        pts = np.concatenate([self.members[fi] for fi in ring]) if ring else np.zeros(0, np.int64)
        if not len(pts):
            return pts, pts, np.zeros(0)
        corners = self.pieces[pts]                                       # (e, 3, 3)
        d = point_triangle_distance(corners.reshape(-1, 3), tri).reshape(len(pts), 3, len(tri)).max(axis=1)
        j = d.argmin(axis=1)
        best = d[np.arange(len(pts)), j]
        # a piece the start already judged further (it straddles two faces) may not grow further
        if (best > np.maximum(self.bound, self.dist[pts])).any():
            return None
        return pts, np.asarray(new_faces)[j], best

    def _commit_members(self, ring: list[int], got) -> None:
        pts, face, dist = got
        for fi in ring:
            self.members[fi] = np.zeros(0, np.int64)
        if len(pts):
            self.dist[pts] = dist
            order = np.argsort(face, kind="stable")
            fs, starts = np.unique(face[order], return_index=True)
            for fi, part in zip(fs.tolist(), np.split(pts[order], starts[1:])):
                self.members[fi] = part

    def _positions(self, a: int, b: int) -> list[np.ndarray]:
        """Where the kept vertex may go, lowest quadric cost first: the quadric's optimum (when
        well posed), the ends, the midpoint."""
        q = self.quadric[a] + self.quadric[b]
        cands = [self.v[a], self.v[b], 0.5 * (self.v[a] + self.v[b])]
        m = q[:3, :3]
        if np.linalg.cond(m) < 1e8:
            opt = np.linalg.solve(m, -q[:3, 3])
            # the optimum of a nearly flat ring can lie far off the edge: only near it
            if np.linalg.norm(opt - cands[2]) <= np.linalg.norm(self.v[a] - self.v[b]):
                cands.append(opt)
        cost = [float(np.r_[p, 1.0] @ q @ np.r_[p, 1.0]) for p in cands]
        return [cands[i] for i in np.argsort(cost, kind="stable")]

    def collapse(self, a: int, b: int, tries: int = 2) -> bool:
        """Join b onto a (a moves to the best admissible position); False when none is admissible."""
        if self.locked[a] or self.locked[b]:
            return False
        gone = self.faces_of[a] & self.faces_of[b]
        if len(gone) != 2:
            return False
        apex = {int(x) for fi in gone for x in self.f[fi]} - {a, b}
        if self.neighbours(a) & self.neighbours(b) != apex or len(self.faces_of[a] | self.faces_of[b]) <= 4:
            return False                               # link condition: the collapse would pinch
        changed = sorted((self.faces_of[a] | self.faces_of[b]) - gone)
        ring = sorted(self.faces_of[a] | self.faces_of[b])
        new_f = self.f[changed].copy()
        new_f[new_f == b] = a
        old_tri = self.v[self.f[changed]]
        old_n = _unit_normals(old_tri)
        old_min = float(_min_angles(self.v[self.f[ring]]).min())
        for p in self._positions(a, b)[:tries]:
            tri = self.v[new_f]
            tri[new_f == a] = p
            if not self._admissible(tri, old_n, old_min):
                continue
            got = self._reassign(ring, changed, tri)
            if got is None:
                continue
            self.v[a] = p
            for fi, row in zip(changed, new_f):
                self.f[fi] = row
            for fi in gone:
                self.alive[fi] = False
                for x in self.f[fi]:
                    self.faces_of[int(x)].discard(fi)
            self.faces_of[a] = set(changed)
            self.faces_of[b] = set()
            self.quadric[a] += self.quadric[b]
            self._commit_members(ring, got)
            self.dirty[changed] = True
            self.collapses += 1
            return True
        return False

    def flip(self, a: int, b: int, better) -> bool:
        """Flip edge a-b when `better`(old (2, 3, 3), new (2, 3, 3)) says so and the bound holds."""
        if self.locked[a] and self.locked[b]:
            return False
        pair = sorted(self.faces_of[a] & self.faces_of[b])
        if len(pair) != 2:
            return False
        f1, f2 = pair
        r1 = self.f[f1].tolist()
        k = r1.index(a)
        if r1[(k + 1) % 3] != b:
            f1, f2 = f2, f1
            r1 = self.f[f1].tolist()
            k = r1.index(a)
        c = r1[(k + 2) % 3]
        d = [x for x in self.f[f2].tolist() if x not in (a, b)][0]
        if c == d or d in self.neighbours(c):
            return False
        new = np.array([[a, d, c], [d, b, c]])
        old_tri, tri = self.v[self.f[[f1, f2]]], self.v[new]
        if not better(old_tri, tri):
            return False
        on = _unit_normals(old_tri)
        nn = _unit_normals(tri)
        if np.minimum.reduce([float(x @ y) for x in on for y in nn]) < TURN_COS:
            return False
        if not self._surface_ok(tri):
            return False
        got = self._reassign([f1, f2], [f1, f2], tri)
        if got is None:
            return False
        self.f[f1], self.f[f2] = new[0], new[1]
        self.faces_of[a].discard(f2)
        self.faces_of[b].discard(f1)
        self.faces_of[c].add(f2)
        self.faces_of[d].add(f1)
        self._commit_members([f1, f2], got)
        self.dirty[[f1, f2]] = True
        self.flips += 1
        return True

    def move(self, x: int, tries: int = 3) -> bool:
        """Move vertex `x` over the surface where the smallest incircle of its faces grows most
        (by :data:`MOVE_GAIN` at least), its height over the original kept (as :func:`relax`
        keeps it); False when no such position keeps the bound."""
        if self.locked[x]:
            return False
        ring = sorted(self.faces_of[x])
        rows = self.f[ring]
        tri = self.v[rows]
        here = float(_inradius(tri).min())
        normal = _unit_normals(tri).sum(axis=0)
        ln = float(np.linalg.norm(normal))
        if ln == 0:
            return False
        normal /= ln
        u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        w = np.cross(normal, u)
        reach = float(np.linalg.norm(tri - self.v[x], axis=2).max())
        ang = np.linspace(0.0, 2.0 * np.pi, _MOVE_DIRECTIONS, endpoint=False)
        steps = np.outer(_MOVE_STEPS * reach, np.ones(len(ang))).reshape(-1)
        ang = np.tile(ang, len(_MOVE_STEPS))
        cand = self.v[x] + steps[:, None] * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * w)
        near, _ = _nearest_on(self.ref, np.r_[self.v[x:x + 1], cand], k=4)
        height = float((self.v[x] - near[0]) @ normal)
        cand = near[1:] + height * normal
        trial = np.broadcast_to(tri, (len(cand), *tri.shape)).copy()     # (c, r, 3, 3)
        at = rows == x
        trial[:, at] = cand[:, None, :]
        gain = _inradius(trial.reshape(-1, 3, 3)).reshape(len(cand), len(ring)).min(axis=1)
        best = np.argsort(-gain, kind="stable")[:tries].tolist()
        if not self._relocate(x, ring, tri, trial, cand, [i for i in best if gain[i] > MOVE_GAIN * here]):
            return False
        self.moves += 1
        return True

    def smooth(self, x: int) -> bool:
        """Move vertex `x` part of the way (:data:`SMOOTH_STEPS`) towards the area-weighted centre of
        its faces over the surface, its height over the original kept (a step of :func:`relax`), when
        the smallest incircle of its faces does not shrink and the bound holds (checked as every
        change is: the original's pieces and the new faces' grids); False when no step does."""
        if self.locked[x]:
            return False
        ring = sorted(self.faces_of[x])
        rows = self.f[ring]
        tri = self.v[rows]
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        if area.sum() <= 0:
            return False
        normal = _unit_normals(tri).sum(axis=0)
        ln = float(np.linalg.norm(normal))
        if ln == 0:
            return False
        normal /= ln
        go = (area[:, None] * tri.mean(axis=1)).sum(axis=0) / area.sum() - self.v[x]
        go -= (go @ normal) * normal
        if float(np.linalg.norm(go)) <= 1e-12:
            return False
        cand = self.v[x] + SMOOTH_STEPS[:, None] * go
        near, _ = _nearest_on(self.ref, np.r_[self.v[x:x + 1], cand], k=4)
        height = float((self.v[x] - near[0]) @ normal)
        cand = near[1:] + height * normal
        trial = np.broadcast_to(tri, (len(cand), *tri.shape)).copy()
        trial[:, rows == x] = cand[:, None, :]
        here = float(_inradius(tri).min())
        gain = _inradius(trial.reshape(-1, 3, 3)).reshape(len(cand), len(ring)).min(axis=1)
        if not self._relocate(x, ring, tri, trial, cand, [i for i in range(len(cand)) if gain[i] >= here]):
            return False
        self.smooths += 1
        return True

    def _relocate(self, x: int, ring: list, tri: np.ndarray, trial: np.ndarray, cand: np.ndarray,
                  order: list[int]) -> bool:
        """Put vertex `x` at the first of the candidate positions `cand` (c, 3) in `order` whose
        faces (`trial` (c, r, 3, 3), the `ring` of faces round `x` now at `tri` (r, 3, 3)) turn
        over nowhere, make no new needle and keep the bound; whether one did."""
        old_n = _unit_normals(tri)
        least = float(_min_angles(tri).min())
        for i in order:
            t = trial[i]
            if not self._admissible(t, old_n, least):
                continue
            got = self._reassign(ring, ring, t)
            if got is None:
                continue
            self.v[x] = cand[i]
            self._commit_members(ring, got)
            self.dirty[ring] = True
            return True
        return False

    def mesh(self, name: str) -> tuple[Mesh, np.ndarray]:
        """The current mesh (compacted) and the id (k,) of each of its faces here."""
        ids = np.nonzero(self.alive)[0]
        v, f = _compact(self.v, self.f[ids])
        return mesh_from_arrays(v, f, name=name), ids


def _pieces(tri: np.ndarray, length: float) -> np.ndarray:
    """Triangles `tri` (t, 3, 3) cut in four (at their sides' middles) until no side is longer than
    `length`: (e, 3, 3). A piece is judged against one face of the result, so a large piece (a
    closed hole's fill) straddling two would be judged too far."""
    out = []
    todo = tri
    for _ in range(8):
        side = np.linalg.norm(np.roll(todo, -1, axis=1) - todo, axis=2).max(axis=1)
        big = side > length
        out.append(todo[~big])
        todo = todo[big]
        if not len(todo):
            break
        a, b, c = todo[:, 0], todo[:, 1], todo[:, 2]
        ab, bc, ca = 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)
        todo = np.concatenate([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    out.append(todo)
    return np.concatenate(out)


def _inradius(tri: np.ndarray) -> np.ndarray:
    """Incircle radius (k,) of triangles (k, 3, 3)."""
    side = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    per = side.sum(axis=1)
    return np.divide(2.0 * area, per, out=np.zeros_like(per), where=per > 0)


def bounded_collapse(start: Mesh, reference: Reference, bound: float, kept, target: float,
                     rounds: int = 60, moves: bool = True, give_up: float | None = None,
                     smooth: int = 0, pinned: np.ndarray | None = None) -> BoundedCollapse:
    """`start` with edges collapsed and flipped where its faces lack room for their corner labels,
    each change accepted only while the shape stays within `bound` (mesh units) of the original.

    kept : callable(tri (k, 3, 3) mesh units, vertex ids (k, 3), edges of the mesh now) -> (k,) int,
      the corner labels (0-3) each triangle places
    target : the share of corner labels to reach; the changes stop there or when none is admissible
    give_up : stop too once the faces no change could help (all refused, nothing near them changed
      since) lack more than 1 - `give_up` of all corners: the share can no longer reach `give_up`
      unless a later change near them frees them (None: never)
    reference : :meth:`Reference.of` the original: each of its faces (cut into pieces of sides at most
      twice the bound) is tracked on a face of the result, and a change re-measures the pieces of
      the faces it replaces against the faces it makes (the distance of a piece's corners from one
      face bounds the distance of every point of the piece from the surface); the new faces' own
      grid points (corners included) are measured against the original

    Each round judges the faces changed since the last, then goes through the faces lacking a
    label, smallest incircle first: the shortest of its sides that can be collapsed is (the kept
    vertex at the quadric's optimum, an end or the middle, whichever of the two cheapest keeps the
    bound), else its longest side is flipped when that makes the pair rounder. A face next to one
    changed this round waits for the next (its labels are judged again first).

    smooth : when the changes stop short of `target` (and it did not give up), up to this many times
      every vertex is moved towards the centre of its faces where that keeps the bound and shrinks
      none of their incircles (:meth:`_Collapser.smooth`), then the changes are tried again
    pinned : (p,) int vertices of `start` that stay where they are (as an open rim's do)
    """
    import time

    t0 = time.process_time()
    col = _Collapser(start.vertices, start.faces, reference, bound)
    if pinned is not None:
        col.locked[np.asarray(pinned, np.int64)] = True
    k = np.zeros(len(col.f), np.int64)
    share, gave_up = 0.0, False
    for phase in range(1 + smooth):
        share, gave_up = _collapse_rounds(col, k, kept, target, rounds, moves, give_up)
        if share >= target or gave_up or phase == smooth:
            break
        # faces grown rounder elsewhere may let refused changes through: all are tried again
        if not _smooth_pass(col):
            break
        col.refused[:] = False
    mesh, _ = col.mesh(start.name)
    tracked = float(col.dist.max()) if len(col.dist) else 0.0
    return BoundedCollapse(mesh, start.n_faces, col.collapses, col.flips, col.moves, share, bound, tracked,
                           time.process_time() - t0, gave_up, col.smooths)


def _collapse_rounds(col: _Collapser, k: np.ndarray, kept, target: float, rounds: int, moves: bool,
                     give_up: float | None) -> tuple[float, bool]:
    """Rounds of changes (:func:`_round`) until `target`, `give_up` or no change is admissible:
    the share of corner labels placed then, and whether it gave up. `k` (faces,) the corners each
    face places, kept up to date."""
    share = 0.0
    for _ in range(rounds):
        judge = np.nonzero(col.dirty & col.alive)[0]
        if len(judge):
            k[judge] = kept(col.v[col.f[judge]], col.f[judge], 3 * int(col.alive.sum()) // 2)
        col.dirty[:] = False
        live = np.nonzero(col.alive)[0]
        share = float(k[live].sum()) / (3 * len(live))
        if share >= target:
            break
        stuck = float((3 - k[live][col.refused[live]]).sum()) / (3 * len(live))
        if give_up is not None and stuck > 1.0 - give_up:
            return share, True
        lacking = live[k[live] < 3]
        order = lacking[np.argsort(_inradius(col.v[col.f[lacking]]), kind="stable")]
        if not _round(col, order, moves):
            break
    return share, False


def _smooth_pass(col: _Collapser) -> int:
    """Every vertex of the mesh smoothed once (:meth:`_Collapser.smooth`): the moves made."""
    live = np.unique(col.f[col.alive])
    return sum(col.smooth(x) for x in live.tolist())


def _round(col: _Collapser, order: np.ndarray, moves: bool = True) -> int:
    """One round of :func:`bounded_collapse` over faces `order` (k,): the changes made. A face all
    of whose changes were refused is not tried again until something near it changes."""
    touched = np.zeros(len(col.alive), bool)
    changes = 0
    for fi in order.tolist():
        if not col.alive[fi] or touched[fi] or col.refused[fi]:
            continue
        row = col.f[fi].tolist()
        sides = sorted(((row[i], row[(i + 1) % 3]) for i in range(3)),
                       key=lambda e: float(np.linalg.norm(col.v[e[0]] - col.v[e[1]])))
        done = next((a for a, b in sides if col.collapse(a, b)), None)
        if done is None and col.flip(*sides[-1], _rounder):
            done = sides[-1][0]
        if done is None and moves:
            done = next((x for x in row if col.move(x)), None)
        if done is None:
            col.refused[fi] = True
            continue
        changes += 1
        near = [f for x in [done, *col.neighbours(done)] for f in col.faces_of[x]]
        touched[near] = True
        col.refused[near] = False
    return changes


def _rounder(old: np.ndarray, new: np.ndarray) -> bool:
    """Whether a flip raises the smaller incircle of its two faces (by 5 %)."""
    return float(_inradius(new).min()) > 1.05 * float(_inradius(old).min())
