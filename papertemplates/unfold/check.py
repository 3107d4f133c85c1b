"""Invariants every net must satisfy, checked from the net alone plus the mesh.

Used by the tests, by ``papertemplates check`` and by anyone holding a net JSON:

* every face is in exactly one template;
* each face's paper edge lengths equal its 3-D ones (relative error <= 1e-6);
* all faces of a template keep one orientation (no mirrored face);
* each template is connected through folds (the paper's Definition 1);
* no two faces on a sheet overlap in their interiors;
* every point lies inside its sheet;
* the reported metrics equal the ones recomputed from the geometry.
"""

from __future__ import annotations

import numpy as np

from ..errors import NetError
from ..geometry import box_pairs, convex_apart, signed_area
from ..mesh import Mesh
from ..tolerance import TOL, Tolerance
from .metrics import compute_metrics, fold_mask
from .net import Net


def net_problems(mesh: Mesh, net: Net, tol: Tolerance = TOL, limit: int = 20) -> list[str]:
    """Every invariant the net breaks, as sentences naming faces (empty when valid)."""
    if net.n_faces != mesh.n_faces:
        return [f"net is for a mesh of {net.n_faces} faces, this mesh has {mesh.n_faces}"]
    problems = _cover_problems(mesh.n_faces, net, limit)
    if problems:                      # the checks below need every face in exactly one template
        return problems
    scale = max(net.sheet.width, net.sheet.height)
    pts = net.face_points()
    return (_length_problems(mesh, pts, scale, tol)
            + _orientation_problems(net, pts, scale, tol, limit)
            + _inside_problems(net, pts, scale, tol, limit)
            + _connection_problems(mesh, net, pts, scale, tol)
            + _overlap_problems(net, pts, scale, tol)
            + _metric_problems(mesh, net, tol))


def _cover_problems(n: int, net: Net, limit: int) -> list[str]:
    """Faces that do not exist, are in no template, or in several."""
    all_faces = np.concatenate([t.faces for t in net.templates]) if net.templates else np.zeros(0, np.int64)
    bad = all_faces[(all_faces < 0) | (all_faces >= n)]
    if len(bad):
        return [f"faces {bad[:limit].tolist()} do not exist in the mesh"]
    problems = []
    count = np.bincount(all_faces, minlength=n)
    if (count == 0).any():
        problems.append(f"{int((count == 0).sum())} faces are in no template, "
                        f"e.g. {np.nonzero(count == 0)[0][:limit].tolist()}")
    if (count > 1).any():
        problems.append(f"{int((count > 1).sum())} faces are in several templates, "
                        f"e.g. {np.nonzero(count > 1)[0][:limit].tolist()}")
    return problems


def _length_problems(mesh: Mesh, pts: np.ndarray, scale: float, tol: Tolerance) -> list[str]:
    """Paper edges whose length is not the 3-D one (`pts` : (n, 3, 2) float64)."""
    flat = np.linalg.norm(np.roll(pts, -1, axis=1) - pts, axis=2)          # (n, 3)
    true = mesh.side_length
    err = np.abs(flat - true) / np.maximum(true, tol.length("coincident", scale))
    wrong = np.nonzero((err > tol.edge_length).any(axis=1))[0]
    if not len(wrong):
        return []
    f = int(wrong[0])
    return [f"{len(wrong)} faces have paper edges of the wrong length, e.g. face {f}: "
            f"{np.round(flat[f], 9).tolist()} on paper vs {np.round(true[f], 9).tolist()} in 3-D"]


def _orientation_problems(net: Net, pts: np.ndarray, scale: float, tol: Tolerance, limit: int) -> list[str]:
    """Templates mixing orientations: one sign per template (degenerate faces have none)."""
    area = signed_area(pts)
    meaningful = np.abs(area) > tol.area * scale * scale
    problems = []
    for i, t in enumerate(net.templates):
        a = area[t.faces][meaningful[t.faces]]
        if len(a) and (a > 0).any() and (a < 0).any():
            minority = t.faces[meaningful[t.faces]][(a > 0) if (a > 0).sum() <= (a < 0).sum() else (a < 0)]
            problems.append(f"template {i} mixes orientations: faces {minority[:limit].tolist()} are mirrored")
    return problems


def _inside_problems(net: Net, pts: np.ndarray, scale: float, tol: Tolerance, limit: int) -> list[str]:
    """Faces reaching outside the sheet."""
    w, h = net.sheet.width, net.sheet.height
    slack = tol.length("inside", scale)
    outside = np.nonzero(((pts[..., 0] < -slack) | (pts[..., 0] > w + slack)
                          | (pts[..., 1] < -slack) | (pts[..., 1] > h + slack)).any(axis=1))[0]
    if not len(outside):
        return []
    return [f"{len(outside)} faces lie partly outside their {net.sheet} sheet, e.g. {outside[:limit].tolist()}"]


def _connection_problems(mesh: Mesh, net: Net, pts: np.ndarray, scale: float, tol: Tolerance) -> list[str]:
    """Templates whose faces are not all joined through folds."""
    joined, (f, _, g, _) = fold_mask(mesh, net.face_template(), pts, scale, tol)
    comp = _components(mesh.n_faces, f[joined], g[joined])
    problems = []
    for i, t in enumerate(net.templates):
        c = np.unique(comp[t.faces])
        if len(c) > 1:
            problems.append(f"template {i} falls apart into {len(c)} pieces (faces not joined by folds)")
    return problems


def _overlap_problems(net: Net, pts: np.ndarray, scale: float, tol: Tolerance) -> list[str]:
    """Faces overlapping on their sheet."""
    sheet_of = net.face_sheet()
    pairs = overlapping_pairs(pts, sheet_of, tol.length("overlap", scale))
    if not len(pairs):
        return []
    a, b = pairs[0]
    return [f"{len(pairs)} pairs of faces overlap on their sheet, e.g. faces {int(a)} and {int(b)} "
            f"on sheet {int(sheet_of[a])}"]


def _metric_problems(mesh: Mesh, net: Net, tol: Tolerance) -> list[str]:
    """The net's recorded metrics against what its templates measure."""
    m = compute_metrics(mesh, net.sheet, net.templates, tol)
    r = net.metrics
    problems = []
    if r.templates != m.templates:
        problems.append(f"metrics say {r.templates} templates, the net has {m.templates}")
    if r.sheets != m.sheets:
        problems.append(f"metrics say {r.sheets} sheets, the net uses {m.sheets}")
    if not np.isclose(r.boundary_length, m.boundary_length, rtol=1e-9, atol=1e-12):
        problems.append(f"metrics say boundary length {r.boundary_length:.6g}, "
                        f"the cut edges sum to {m.boundary_length:.6g}")
    return problems


def check_net(mesh: Mesh, net: Net, tol: Tolerance = TOL) -> None:
    """Raise :class:`NetError` listing what is wrong with `net`, if anything."""
    problems = net_problems(mesh, net, tol)
    if problems:
        raise NetError("invalid net: " + "; ".join(problems))


def overlapping_pairs(tri: np.ndarray, group: np.ndarray, eps: float) -> np.ndarray:
    """Pairs of triangles in the same group whose interiors overlap.

    Broad phase on the spatial hash (:func:`papertemplates.geometry.box_pairs`), then the
    separating-axis test on the candidate pairs; linear in the number of triangles for even meshes.

    Parameters
    ----------
    tri : (n, 3, 2) float64
    group : (n,) int64, e.g. the sheet of each triangle

    Returns
    -------
    (p, 2) int64 pairs (i < j)
    """
    lo, hi = tri.min(axis=1), tri.max(axis=1)                             # (n, 2)
    pairs = box_pairs(lo, hi, group)
    a, b = pairs[:, 0], pairs[:, 1]
    boxes = (lo[a] < hi[b] - eps).all(1) & (lo[b] < hi[a] - eps).all(1)
    pairs = pairs[boxes]
    hit = ~convex_apart(tri[pairs[:, 0]], tri[pairs[:, 1]], eps)
    return pairs[hit]


def _components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Connected component label of each of n nodes joined by edges (a, b)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    return connected_components(graph, directed=False)[1]
