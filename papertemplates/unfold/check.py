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
    problems: list[str] = []
    n = mesh.n_faces
    w, h = net.sheet.width, net.sheet.height
    scale = max(w, h)

    if net.n_faces != n:
        problems.append(f"net is for a mesh of {net.n_faces} faces, this mesh has {n}")
        return problems
    all_faces = np.concatenate([t.faces for t in net.templates]) if net.templates else np.zeros(0, np.int64)
    bad = all_faces[(all_faces < 0) | (all_faces >= n)]
    if len(bad):
        problems.append(f"faces {bad[:limit].tolist()} do not exist in the mesh")
        return problems
    count = np.bincount(all_faces, minlength=n)
    if (count == 0).any():
        problems.append(f"{int((count == 0).sum())} faces are in no template, "
                        f"e.g. {np.nonzero(count == 0)[0][:limit].tolist()}")
    if (count > 1).any():
        problems.append(f"{int((count > 1).sum())} faces are in several templates, "
                        f"e.g. {np.nonzero(count > 1)[0][:limit].tolist()}")
    if problems:
        return problems

    pts = net.face_points()
    tmpl = net.face_template()
    sheet_of = net.face_sheet()

    # edge lengths
    flat = np.linalg.norm(np.roll(pts, -1, axis=1) - pts, axis=2)          # (n, 3)
    true = mesh.side_length
    floor = tol.length("coincident", scale)
    err = np.abs(flat - true) / np.maximum(true, floor)
    wrong = np.nonzero((err > tol.edge_length).any(axis=1))[0]
    if len(wrong):
        f = int(wrong[0])
        problems.append(f"{len(wrong)} faces have paper edges of the wrong length, e.g. face {f}: "
                        f"{np.round(flat[f], 9).tolist()} on paper vs {np.round(true[f], 9).tolist()} in 3-D")

    # orientation: one sign per template (degenerate faces have none)
    area = signed_area(pts)
    meaningful = np.abs(area) > tol.area * scale * scale
    for i, t in enumerate(net.templates):
        a = area[t.faces][meaningful[t.faces]]
        if len(a) and (a > 0).any() and (a < 0).any():
            minority = t.faces[meaningful[t.faces]][(a > 0) if (a > 0).sum() <= (a < 0).sum() else (a < 0)]
            problems.append(f"template {i} mixes orientations: faces {minority[:limit].tolist()} are mirrored")

    # inside the sheet
    slack = tol.length("inside", scale)
    outside = np.nonzero(((pts[..., 0] < -slack) | (pts[..., 0] > w + slack)
                          | (pts[..., 1] < -slack) | (pts[..., 1] > h + slack)).any(axis=1))[0]
    if len(outside):
        problems.append(f"{len(outside)} faces lie partly outside their {net.sheet} sheet, "
                        f"e.g. {outside[:limit].tolist()}")

    # connected through folds
    joined, (f, _, g, _) = fold_mask(mesh, tmpl, pts, scale, tol)
    comp = _components(n, f[joined], g[joined])
    for i, t in enumerate(net.templates):
        c = np.unique(comp[t.faces])
        if len(c) > 1:
            problems.append(f"template {i} falls apart into {len(c)} pieces (faces not joined by folds)")

    # overlaps on each sheet
    pairs = overlapping_pairs(pts, sheet_of, tol.length("overlap", scale))
    if len(pairs):
        a, b = pairs[0]
        problems.append(f"{len(pairs)} pairs of faces overlap on their sheet, e.g. faces {int(a)} and {int(b)} "
                        f"on sheet {int(sheet_of[a])}")

    # metrics
    m = compute_metrics(mesh, net.sheet, net.templates, tol)
    r = net.metrics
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
