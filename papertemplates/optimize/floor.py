"""How few seams too short for a tab any net of a mesh can have (issue 9).

Round every inner vertex the faces form a cycle of the dual graph, so a net cuts at least one
of the vertex's edges, and two where the angles round it sum to more than a full turn (one
cut leaves one fan, and a fan of more than 360 degrees overlaps itself). Where every edge at a
vertex is shorter than a tab, that cut is a seam no tab fits. The optimizer refuses more: a
vertex with one cut has all of its faces in one template, so that cut is a slit, and a short
slit leaves no room for a tab (:meth:`~.pieces.Piece.slits_ok`); its nets cut two short edges
at each such vertex. The fewest short edges meeting those needs is an edge-cover problem,
solved exactly as a small integer program (:func:`scipy.optimize.milp`).

A stronger bound comes from cycles of short edges. A template is a disc, so its folds are the
dual edges of a disc's triangulation: a cycle of folds (faces joined round a loop) encloses
vertices inside the template, and a vertex inside a template has its whole fan folded, which
needs its angles to sum to a full turn (a flat vertex). Every edge such a cycle crosses has an
enclosed end. So the folded short edges with no flat end form a forest of the dual graph, and a
net cuts at least the dual graph's cycle rank of them: edges less faces plus components.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import UnfoldError
from ..mesh import JOINABLE, Mesh

@dataclass(frozen=True)
class ShortFloor:
    """Lower bounds on the short seams of any net of a mesh (edges shorter than `short_len`).

    short_edges : joinable edges shorter than `short_len`
    forced : inner vertices (a closed fan of joinable edges), not flat, whose every edge is short
    saddles : of those, the ones whose angles sum to more than a full turn
    any_net : fewest short edges a net cuts (one at each forced vertex, two at a saddle)
    no_short_slit : fewest a net without a short slit cuts (two at each forced vertex), the
      optimizer's rule
    cycles : fewest a net cuts to break every cycle of short edges in the dual graph (edges at a
      flat vertex left out: a flat fan may fold whole); at least `any_net` less the saddles'
      second cuts, usually far more
    """

    short_len: float
    short_edges: int
    forced: int
    saddles: int
    any_net: int
    no_short_slit: int
    cycles: int

    @property
    def floor(self) -> int:
        """The best of the bounds on any net's short seams."""
        return max(self.any_net, self.cycles)


def vertex_angle_sums(mesh: Mesh) -> np.ndarray:
    """Sum of the face corners at each vertex, radians: (v,) float64."""
    p = mesh.vertices[mesh.faces]                                   # (f, 3, 3)
    a = np.roll(p, -1, axis=1) - p                                  # corner k: to k+1 ...
    b = np.roll(p, 1, axis=1) - p                                   # ... and to k-1
    cos = (a * b).sum(axis=2) / np.maximum(np.linalg.norm(a, axis=2) * np.linalg.norm(b, axis=2), 1e-300)
    out = np.zeros(len(mesh.vertices))
    np.add.at(out, mesh.faces.ravel(), np.arccos(np.clip(cos, -1.0, 1.0)).ravel())
    return out


def short_seam_floor(mesh: Mesh, short_len: float, flat_gap: float) -> ShortFloor:
    """The lower bounds of :class:`ShortFloor` for seams shorter than `short_len` (mesh units).

    flat_gap : a vertex whose angle sum misses a full turn by at most this gap at the end of its
      longest edge counts as flat (take the fold test's coincidence tolerance or more: a larger
      gap only lowers :attr:`ShortFloor.cycles`, so the bound stays a bound)"""
    nv = len(mesh.vertices)
    edges = mesh.edges
    joinable = mesh.edge_kind == JOINABLE
    short = joinable & (mesh.edge_length < short_len)
    ends = edges.ravel()
    deg = np.bincount(ends, minlength=nv)
    deg_joinable = np.bincount(ends, weights=np.repeat(joinable, 2), minlength=nv)
    deg_short = np.bincount(ends, weights=np.repeat(short, 2), minlength=nv)
    n_faces_at = np.bincount(mesh.faces.ravel(), minlength=nv)
    # a closed fan: every edge joinable, as many faces as edges round the vertex
    closed = (deg > 0) & (deg_joinable == deg) & (n_faces_at == deg)
    turn = vertex_angle_sums(mesh)
    longest = np.zeros(nv)
    np.maximum.at(longest, ends, np.repeat(mesh.edge_length, 2))
    flat = np.abs(turn - 2.0 * math.pi) * longest <= flat_gap
    # a flat fan may fold whole: it forces no cut
    forced = closed & (deg_short == deg) & ~flat
    saddle = forced & (turn > 2.0 * math.pi)
    need_any = np.where(saddle, 2, 1)[forced]
    need_optimizer = np.full(int(forced.sum()), 2)
    return ShortFloor(short_len, int(short.sum()), int(forced.sum()), int(saddle.sum()),
                      _fewest_covering(edges[short], np.nonzero(forced)[0], need_any, deg_short),
                      _fewest_covering(edges[short], np.nonzero(forced)[0], need_optimizer, deg_short),
                      _cycle_rank(mesh, short & ~flat[edges].any(axis=1)))


def _cycle_rank(mesh: Mesh, chosen: np.ndarray) -> int:
    """Cycle rank of the dual graph on the `chosen` edges ((e,) bool, each joining two faces):
    how many of them any spanning forest leaves out."""
    side = np.nonzero(chosen[mesh.face_edges] & (mesh.neighbor >= 0))
    f, g = side[0], mesh.neighbor[side]
    once = f < g                                       # each edge from its lower face
    f, g = f[once], g[once]
    if len(f) == 0:
        return 0
    faces, idx = np.unique(np.concatenate([f, g]), return_inverse=True)
    k = len(f)
    graph = csr_matrix((np.ones(k), (idx[:k], idx[k:])), shape=(len(faces), len(faces)))
    n_comp, _ = connected_components(graph, directed=False)
    return k - len(faces) + n_comp


def _fewest_covering(short_edges: np.ndarray, vertices: np.ndarray, need: np.ndarray,
                     deg_short: np.ndarray) -> int:
    """Fewest of `short_edges` ((m, 2) vertex ids) such that each of `vertices` ((k,)) meets at
    least `need` ((k,)) of them (an integer program; every vertex has enough short edges)."""
    if len(vertices) == 0:
        return 0
    if np.any(deg_short[vertices] < need):
        raise UnfoldError("optimizer bug: a vertex needs more short cuts than it has short edges")
    row_of = np.full(len(deg_short), -1)
    row_of[vertices] = np.arange(len(vertices))
    # only edges at a forced vertex can help
    r0, r1 = row_of[short_edges[:, 0]], row_of[short_edges[:, 1]]
    useful = np.nonzero((r0 >= 0) | (r1 >= 0))[0]
    rows = np.concatenate([r0[useful], r1[useful]])
    cols = np.concatenate([np.arange(len(useful))] * 2)
    keep = rows >= 0
    a = csr_matrix((np.ones(int(keep.sum())), (rows[keep], cols[keep])), shape=(len(vertices), len(useful)))
    res = milp(np.ones(len(useful)), constraints=LinearConstraint(a, lb=need, ub=np.inf),
               integrality=np.ones(len(useful)), bounds=Bounds(0, 1))
    if res.x is None:
        raise UnfoldError(f"the short-seam floor's integer program failed: {res.message}")
    return int(round(res.fun))
