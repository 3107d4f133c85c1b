"""Slivers: faces thinner than a blade can cut, removed from a mesh at its printed size.

Marching-cubes and scanned meshes carry faces a fraction of a millimetre wide once
the model is scaled to paper. No cutter follows such a face, no label fits it, and
a seam along it puts a cut beside a fold closer than a blade can hold apart. Two
local moves remove them, each changing the surface by less than the sliver's width:

- a *needle* (its shortest side below the width) loses that side: the two ends are
  merged at its midpoint and the faces on it vanish;
- a *cap* (a corner close to the opposite, longest side) has that side flipped with
  the face across it, which splits the cap's corner off the long side; where the
  flip would only make another sliver, its shortest side is merged instead (when it
  is at most a few widths long).

A move is made only where it keeps the mesh manifold (the link condition for a
merge, a new edge for a flip) and turns no face over; slivers that no move can fix
are left and counted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mesh import Mesh, mesh_from_arrays

#: rounds of moves (each round re-reads the slivers left)
MAX_ROUNDS = 20
#: a cap that cannot be flipped has its shortest side merged when shorter than this many widths
FALLBACK_MERGE = 4.0


@dataclass(frozen=True)
class SliverReport:
    """What :func:`remove_slivers` did. width in mesh units."""

    width: float
    merged: int
    flipped: int
    left: int
    faces_before: int
    faces_after: int

    @property
    def changed(self) -> bool:
        return bool(self.merged or self.flipped)


def _heights(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m, 3) side lengths and (m,) smallest altitude of faces f : (m, 3) over vertices v : (n, 3)."""
    p = v[f]
    sides = np.linalg.norm(p[:, [1, 2, 0]] - p, axis=2)
    area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    return sides, area2 / np.maximum(sides.max(axis=1), 1e-300)


def _normal(v, tri) -> np.ndarray:
    return _unit_normal(v[tri[0]], v[tri[1]], v[tri[2]])


def _unit_normal(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """Unit normal (3,) of the triangle p0 p1 p2 (each (3,)), zero if it has no area.

    The cross product written out on floats: np.cross computes the same three differences of
    products, at ~25 us a call of overhead, and the merge tests call this ~7000 times."""
    e1, e2 = (p1 - p0).tolist(), (p2 - p0).tolist()
    n = np.array([e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]])
    ln = float(np.linalg.norm(n))
    return n / ln if ln > 0 else n


class _Topo:
    """Faces with their directed-edge map and the faces around each vertex."""

    def __init__(self, faces: np.ndarray, n_vertices: int):
        self.faces = [tuple(int(x) for x in f) for f in faces]
        self.alive = [True] * len(self.faces)
        self.edge: dict[tuple[int, int], int] = {}
        self.around: list[set[int]] = [set() for _ in range(n_vertices)]
        for i, f in enumerate(self.faces):
            self._link(i, f)

    def _link(self, i, f):
        for k in range(3):
            self.edge[(f[k], f[(k + 1) % 3])] = i
            self.around[f[k]].add(i)

    def _unlink(self, i):
        f = self.faces[i]
        for k in range(3):
            if self.edge.get((f[k], f[(k + 1) % 3])) == i:
                del self.edge[(f[k], f[(k + 1) % 3])]
            self.around[f[k]].discard(i)

    def put(self, i, f):
        self._unlink(i)
        self.faces[i] = f
        self._link(i, f)

    def kill(self, i):
        self._unlink(i)
        self.alive[i] = False

    def ring(self, a: int) -> set[int]:
        """Vertices joined to `a` by an edge."""
        out: set[int] = set()
        for i in self.around[a]:
            out.update(self.faces[i])
        out.discard(a)
        return out

    def manifold_edge(self, a, b) -> bool:
        return (a, b) in self.edge and (b, a) in self.edge


def _merge(t: _Topo, v: np.ndarray, a: int, b: int) -> bool:
    """Merge b into a at the edge's midpoint, if the mesh stays manifold and no face turns over."""
    if not t.manifold_edge(a, b):
        return False
    fa, fb = t.edge[(a, b)], t.edge[(b, a)]
    opp = {x for x in t.faces[fa] + t.faces[fb] if x not in (a, b)}
    # link condition: the two ends share no neighbour but the two corners across the edge
    if t.ring(a) & t.ring(b) != opp or len(opp) != 2:
        return False
    mid = 0.5 * (v[a] + v[b])
    keep = (t.around[a] | t.around[b]) - {fa, fb}
    for i in keep:
        f = t.faces[i]
        old_n = _normal(v, f)
        # f with b (or a) moved to the midpoint, without copying v
        new_n = _unit_normal(*(mid if x in (a, b) else v[x] for x in f))
        if np.dot(old_n, new_n) < 0.5:
            return False
    v[a] = mid
    t.kill(fa)
    t.kill(fb)
    for i in list(t.around[b]):
        t.put(i, tuple(a if x == b else x for x in t.faces[i]))
    return True


def _flip(t: _Topo, v: np.ndarray, i: int, k: int) -> bool:
    """Flip face i's side k (its longest) with the face across."""
    f = t.faces[i]
    a, b, c = f[k], f[(k + 1) % 3], f[(k + 2) % 3]
    j = t.edge.get((b, a))
    if j is None or not t.manifold_edge(a, b):
        return False
    d = next((x for x in t.faces[j] if x not in (a, b)), None)
    if d is None or d == c or (c, d) in t.edge or (d, c) in t.edge:
        return False
    n1, n2 = (a, d, c), (d, b, c)
    before = _normal(v, t.faces[j])
    for g in (n1, n2):
        if np.dot(_normal(v, g), before) < 0.0:
            return False
    # only a flip that leaves both faces wider than the two it replaces (no flipping back)
    _, h_old = _heights(v, np.array([f, t.faces[j]]))
    _, h_new = _heights(v, np.array([n1, n2]))
    if h_new.min() <= h_old.min():
        return False
    t.put(i, n1)
    t.put(j, n2)
    return True


def remove_slivers(mesh: Mesh, width: float) -> tuple[Mesh, SliverReport]:
    """The mesh without faces narrower than `width` (mesh units) where a local move removes them.

    Returns the mesh unchanged (the same object) when it has no slivers."""
    v = mesh.vertices.copy()
    faces = mesh.faces
    sides, h = _heights(v, faces)
    if width <= 0 or not (h < width).any():
        return mesh, SliverReport(width, 0, 0, 0, mesh.n_faces, mesh.n_faces)
    t = _Topo(faces, len(v))
    merged = flipped = 0
    for _ in range(MAX_ROUNDS):
        live = [i for i, ok in enumerate(t.alive) if ok]
        arr = np.array([t.faces[i] for i in live], dtype=np.int64)
        _, h = _heights(v, arr)
        thin = np.nonzero(h < width)[0]
        moved = 0
        for n in thin[np.argsort(h[thin])]:
            i = live[int(n)]
            if not t.alive[i]:
                continue
            f = t.faces[i]
            s, hh = _heights(v, np.array([f]))
            if hh[0] >= width:
                continue
            k_short = int(np.argmin(s[0]))
            if s[0, k_short] < width and _merge(t, v, f[k_short], f[(k_short + 1) % 3]):
                merged += 1
                moved += 1
            elif _flip(t, v, i, int(np.argmax(s[0]))):
                flipped += 1
                moved += 1
            elif s[0, k_short] < FALLBACK_MERGE * width and _merge(t, v, f[k_short], f[(k_short + 1) % 3]):
                # a cap whose flip would leave another sliver: merge its shortest side instead
                merged += 1
                moved += 1
        if not moved:
            break
    live = [i for i, ok in enumerate(t.alive) if ok]
    out_faces = np.array([t.faces[i] for i in live], dtype=np.int64)
    _, h = _heights(v, out_faces)
    out = mesh_from_arrays(v, out_faces, name=mesh.name)
    return out, SliverReport(width, merged, flipped, int((h < width).sum()), mesh.n_faces, out.n_faces)
