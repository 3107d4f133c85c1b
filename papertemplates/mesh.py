"""Mesh input: read a triangle mesh once and derive everything unfolding needs.

Faces keep the order (and so the indices) they have in the file; nothing is ever
dropped. Side ``k`` of a face runs from its vertex ``k`` to vertex ``(k+1) % 3``.
Two faces are *joinable* across a side only when that edge has exactly two faces
that traverse it in opposite directions (consistent winding) and a non-zero
length; every other edge (open boundary, non-manifold, inconsistent winding) is
a cut by construction.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace

import numpy as np

from .errors import MeshError
from .look import Look

SUPPORTED = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")

# edge kinds, per unique edge
OPEN, JOINABLE, CUT_ALWAYS = 1, 2, 3


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh with its adjacency, ready to unfold.

    Attributes
    ----------
    name : str
      File stem, used in titles.
    vertices : (v, 3) float64
    faces : (f, 3) int64
      Vertex indices, in file order.
    edges : (e, 2) int64
      Unique undirected edges, each row sorted.
    edge_length : (e,) float64
    edge_faces : (e,) int64
      How many face sides lie on each edge.
    edge_kind : (e,) int8
      OPEN (one face), JOINABLE (two consistently wound faces) or CUT_ALWAYS.
    face_edges : (f, 3) int64
      Unique edge index of side k of each face.
    side_length : (f, 3) float64
      Length of side k (vertex k to k+1).
    neighbor : (f, 3) int64
      Face across side k where joinable, else -1.
    neighbor_side : (f, 3) int64
      The side index of this edge inside the neighbour, else -1.
    fold_angle : (f, 3) float64
      Signed angle between the two face normals across side k, radians;
      positive where the surface is convex (a mountain fold seen from outside),
      negative where concave, 0 where flat or not joinable.
    area : (f,) float64
    look : the file's texture and colours (papertemplates.look), None when it has none;
      kept per file face, apart from the merged vertices, so UV seams survive
    file_faces : (f, 3) int64
      The file's vertex index at each corner of ``faces`` (0-based, the file's own vertex list,
      before duplicates were merged): ``file_faces[f, j]`` is where ``faces[f, j]`` came from,
      so a row is the file's face line, reversed where the face was ``flipped``.
    flipped : (f,) bool
      Faces whose winding was reversed to make the mesh consistent (and outward).
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    edges: np.ndarray
    edge_length: np.ndarray
    edge_faces: np.ndarray
    edge_kind: np.ndarray
    face_edges: np.ndarray
    side_length: np.ndarray
    neighbor: np.ndarray
    neighbor_side: np.ndarray
    fold_angle: np.ndarray
    area: np.ndarray
    look: Look | None = None
    file_faces: np.ndarray | None = None
    flipped: np.ndarray | None = None

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    @property
    def extent(self) -> float:
        """Diagonal of the axis-aligned bounding box (a length scale)."""
        return float(np.linalg.norm(np.ptp(self.vertices, axis=0)))


def load_mesh(path: str | os.PathLike) -> Mesh:
    """Read a mesh file (OBJ, STL, PLY, OFF, GLB/glTF) into a :class:`Mesh`.

    Duplicate vertices are merged; faces are never removed or reordered. The file's texture
    and colours, when it has any, are kept as ``Mesh.look`` (per file face).
    ``example:NAME`` names a mesh shipped with the package (``example:sphere56``).
    Raises :class:`MeshError` naming the file and the problem.
    """
    import trimesh  # imported here: loading trimesh costs time the CLI's --help need not pay

    path = os.fspath(path)
    if path.startswith("example:"):
        from .resources import shipped

        examples = shipped("examples", ".obj")
        name = path.split(":", 1)[1]
        if name not in examples:
            raise MeshError(f"{path}: no such example; the examples are {', '.join(sorted(examples))}")
        path = os.fspath(examples[name])
    if not os.path.exists(path):
        raise MeshError(f"{path}: no such file")
    if os.path.isdir(path):
        raise MeshError(f"{path}: is a directory, not a mesh file")
    ext = os.path.splitext(path)[1].lower()
    if ext not in SUPPORTED:
        raise MeshError(f"{path}: unsupported file type {ext or '(none)'!r}; use one of {', '.join(SUPPORTED)}")
    if not os.path.isfile(path):
        raise MeshError(f"{path}: not a regular file (a device, FIFO or socket): give a mesh file")
    if os.path.getsize(path) == 0:
        raise MeshError(f"{path}: file is empty")
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError as exc:
        raise MeshError(f"{path}: cannot read ({exc.strerror or exc}): check its permissions") from None
    if ext in (".obj", ".off"):
        if b"\x00" in head:
            raise MeshError(f"{path}: not a readable {ext[1:].upper()} mesh (binary data in a text format)")
    try:
        loaded = trimesh.load(path, force="mesh", process=False)
    except MeshError:
        raise
    except Exception as exc:  # trimesh raises many unrelated types on junk input
        detail = str(exc).strip().splitlines()[0][:120] if str(exc).strip() else type(exc).__name__
        raise MeshError(f"{path}: not a readable {ext[1:].upper()} mesh ({detail})") from exc
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError(f"{path}: contains no triangle mesh")
    vertices = np.asarray(loaded.vertices, dtype=np.float64)
    faces = np.asarray(loaded.faces, dtype=np.int64)
    if len(faces) == 0:
        raise MeshError(f"{path}: no faces found (a mesh with only points, or not a valid {ext[1:].upper()} file)")
    file_vertex = _obj_vertex_index(path, vertices) if ext == ".obj" else None
    mesh = mesh_from_arrays(vertices, faces, name=os.path.splitext(os.path.basename(path))[0], source=path,
                            file_vertex=file_vertex)
    from .look import look_from_trimesh

    look = look_from_trimesh(loaded, path)
    return mesh if look is None else replace(mesh, look=look)


def _obj_vertex_index(path: str, vertices: np.ndarray) -> np.ndarray | None:
    """(v,) int64: the index of each loaded vertex among the OBJ's ``v`` lines, or None.

    trimesh splits vertices at texture seams and drops unused ones, so its indices are not the
    file's; the file's are found by exact coordinates (the same decimal text parses to the same
    float). Coincident ``v`` lines are one point: the first is taken.
    """
    rows = []
    with open(path, "rb") as fh:
        for line in fh:
            if line.startswith(b"v ") or line.startswith(b"v\t"):
                parts = line.split()
                if len(parts) < 4:
                    return None
                try:
                    rows.append((float(parts[1]), float(parts[2]), float(parts[3])))
                except ValueError:
                    return None
    first: dict[tuple[float, float, float], int] = {}
    for i, row in enumerate(rows):
        first.setdefault(row, i)
    out = np.empty(len(vertices), dtype=np.int64)
    for i, row in enumerate(vertices.tolist()):
        k = first.get((row[0], row[1], row[2]))
        if k is None:
            return None        # not the file's coordinates (a reader that transforms): keep the reader's
        out[i] = k
    return out


def mesh_from_arrays(vertices, faces, name: str = "mesh", source: str | None = None,
                     file_vertex: np.ndarray | None = None) -> Mesh:
    """Build a :class:`Mesh` from arrays.

    Parameters
    ----------
    vertices : (v, 3) float
    faces : (f, 3) int
    file_vertex : (v,) int64, the file's index of each of `vertices` (None: their own positions);
      ``Mesh.file_faces`` is given in these
    """
    where = source or name
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    if faces.size == 0 or len(faces) == 0:
        raise MeshError(f"{where}: mesh has no faces")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise MeshError(f"{where}: faces must be triangles, got shape {faces.shape}")
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise MeshError(f"{where}: vertices must be 3-D points, got shape {vertices.shape}")
    faces = faces.astype(np.int64)
    if faces.min() < 0 or faces.max() >= len(vertices):
        bad = int(np.nonzero((faces < 0).any(1) | (faces >= len(vertices)).any(1))[0][0])
        raise MeshError(f"{where}: face {bad} refers to a vertex that does not exist")
    used = np.unique(faces)
    finite = np.isfinite(vertices[used]).all(axis=1)
    if not finite.all():
        bad_v = int(used[~finite][0])
        bad_f = int(np.nonzero((faces == bad_v).any(1))[0][0])
        raise MeshError(f"{where}: vertex {bad_v} (used by face {bad_f}) has a NaN or infinite coordinate")

    _check_magnitude(vertices, used, faces, where)
    given = faces if file_vertex is None else np.asarray(file_vertex, dtype=np.int64)[faces]
    vertices, faces = _merge_vertices(vertices, faces)
    faces, flipped = _orient(vertices, faces)
    # the file's corners in the order the faces now run: reversed rows where the winding was turned
    file_faces = np.where(flipped[:, None], given[:, ::-1], given)
    return replace(_derive(name, vertices, faces), file_faces=file_faces, flipped=flipped)


#: coordinates and lengths whose squares float64 holds (areas, normals, distances are squares)
MAX_COORD = 1e150
MIN_EXTENT = 1e-100


def _check_magnitude(vertices, used, faces, where: str) -> None:
    """Coordinates whose squares overflow (1e200) or a model whose faces' areas underflow (1e-300
    across) cannot be computed with: refuse them, naming a vertex, instead of looping for ever or
    producing faces of zero size."""
    pts = vertices[used]
    big = np.abs(pts).max(axis=1) > MAX_COORD
    if big.any():
        v = int(used[np.nonzero(big)[0][0]])
        f = int(np.nonzero((faces == v).any(1))[0][0])
        raise MeshError(f"{where}: vertex {v} (used by face {f}) has a coordinate of "
                        f"{np.abs(vertices[v]).max():.3g}, more than {MAX_COORD:.0e} can be computed with; "
                        "scale the mesh down in your modeller")
    extent = float(np.ptp(pts, axis=0).max()) if len(pts) else 0.0
    if 0.0 < extent < MIN_EXTENT:
        raise MeshError(f"{where}: the whole mesh is {extent:.3g} units across, too small to compute with "
                        f"(below {MIN_EXTENT:.0e}); scale it up in your modeller")


def _merge_vertices(vertices, faces):
    """Merge exactly coincident vertices and drop unreferenced ones; keeps face order."""
    used = np.unique(faces)
    uniq, inverse = np.unique(vertices[used], axis=0, return_inverse=True)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = inverse.reshape(-1)
    return uniq, remap[faces]


def _orient(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    """Make winding consistent per connected piece, normals outward where closed: the faces
    (f, 3) int64 so wound, and (f,) bool which of them were reversed.

    Whole faces are flipped (vertex order reversed), so face indices and order are
    unchanged. A breadth-first walk over edges with exactly two faces decides each
    face's flip from its parent's; a piece that cannot be wound consistently (a
    Moebius strip) keeps its inconsistent edges, which become cuts. A closed piece
    with negative signed volume is turned inside out.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    n = len(faces)
    sides = np.stack([faces, np.roll(faces, -1, axis=1)], axis=-1).reshape(-1, 2)
    key = np.sort(sides, axis=1)
    _, edge_of, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    edge_of = edge_of.reshape(-1)
    order = np.argsort(edge_of, kind="stable")
    pairs = order[counts[edge_of[order]] == 2].reshape(-1, 2)
    s0, s1 = pairs[:, 0], pairs[:, 1]
    f0, f1 = s0 // 3, s1 // 3
    keep = f0 != f1
    s0, s1, f0, f1 = s0[keep], s1[keep], f0[keep], f1[keep]
    # same direction along the shared edge means exactly one of the two must flip
    differ = (sides[s0, 0] == sides[s1, 0]).astype(np.int8)
    graph = coo_matrix((np.ones(len(f0)), (f0, f1)), shape=(n, n)).tocsr()
    graph = graph + graph.T
    n_comp, comp = connected_components(graph, directed=False)
    # parent of each face in a breadth-first tree of its piece (-1 at the roots)
    pred = np.full(n, -1, dtype=np.int64)
    roots = np.unique(comp, return_index=True)[1]
    for root in roots.tolist():
        nodes, p = breadth_first_order(graph, root, directed=False, return_predecessors=True)
        pred[nodes[1:]] = p[nodes[1:]]
    # flip parity relative to the parent, looked up by edge key, then summed to the root
    # by pointer jumping (log depth passes instead of a walk per face)
    key_ab = np.concatenate([f0 * n + f1, f1 * n + f0])
    val_ab = np.concatenate([differ, differ])
    order_k = np.argsort(key_ab)
    key_ab, val_ab = key_ab[order_k], val_ab[order_k]
    has = pred >= 0
    parity = np.zeros(n, dtype=np.int8)
    parity[has] = val_ab[np.searchsorted(key_ab, pred[has] * n + np.nonzero(has)[0])]
    anc = np.where(has, pred, np.arange(n))
    while True:
        up = anc[anc]
        if np.array_equal(up, anc):
            break
        parity ^= np.where(anc != np.arange(n), parity[anc], 0).astype(np.int8)
        anc = up
    flip = parity.astype(bool)
    out = faces.copy()
    out[flip] = out[flip][:, ::-1]
    # outward: closed pieces with negative volume are turned inside out
    tri = vertices[out]
    vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    open_side = np.zeros(n, dtype=bool)
    single = counts[edge_of] == 1
    np.logical_or.at(open_side, np.arange(3 * n)[single] // 3, True)
    comp_vol = np.bincount(comp, weights=vol, minlength=n_comp)
    comp_open = np.bincount(comp, weights=open_side, minlength=n_comp) > 0
    inward = (comp_vol < 0) & ~comp_open
    turn = inward[comp]
    out[turn] = out[turn][:, ::-1]
    return out, flip ^ turn


def _derive(name, vertices, faces) -> Mesh:
    n = len(faces)
    tri = vertices[faces]                                    # (f, 3, 3)
    a, b = faces, np.roll(faces, -1, axis=1)                  # side k: a[:, k] -> b[:, k]
    sides = np.stack([a, b], axis=-1).reshape(-1, 2)         # (3f, 2) directed
    sorted_sides = np.sort(sides, axis=1)
    edges, side_edge, counts = np.unique(sorted_sides, axis=0, return_inverse=True, return_counts=True)
    side_edge = side_edge.reshape(-1)
    face_edges = side_edge.reshape(n, 3)

    side_vec = np.roll(tri, -1, axis=1) - tri                # (f, 3, 3)
    side_length = np.linalg.norm(side_vec, axis=2)
    edge_length = np.linalg.norm(vertices[edges[:, 1]] - vertices[edges[:, 0]], axis=1)

    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    cross_norm = np.linalg.norm(cross, axis=1)
    area = 0.5 * cross_norm
    with np.errstate(invalid="ignore", divide="ignore"):
        normal = np.where(cross_norm[:, None] > 0, cross / cross_norm[:, None], 0.0)

    # pair up the two sides of every edge that has exactly two
    neighbor = np.full(3 * n, -1, dtype=np.int64)
    neighbor_side = np.full(3 * n, -1, dtype=np.int64)
    edge_kind = np.full(len(edges), CUT_ALWAYS, dtype=np.int8)
    edge_kind[counts == 1] = OPEN
    order = np.argsort(side_edge, kind="stable")
    two = counts[side_edge[order]] == 2
    pairs = order[two].reshape(-1, 2)                         # side ids sharing an edge
    s0, s1 = pairs[:, 0], pairs[:, 1]
    # consistent winding: the two sides run in opposite directions
    opposite = sides[s0, 0] == sides[s1, 1]
    nonzero = edge_length[side_edge[s0]] > 0
    ok = opposite & nonzero
    s0, s1 = s0[ok], s1[ok]
    neighbor[s0], neighbor[s1] = s1 // 3, s0 // 3
    neighbor_side[s0], neighbor_side[s1] = s1 % 3, s0 % 3
    edge_kind[side_edge[s0]] = JOINABLE

    # signed fold angle across each joinable side
    fold = np.zeros(3 * n)
    fa, fb = s0 // 3, s1 // 3
    na, nb = normal[fa], normal[fb]
    e_dir = side_vec.reshape(-1, 3)[s0]
    e_len = np.linalg.norm(e_dir, axis=1)
    e_dir = e_dir / e_len[:, None]
    # atan2 of (na x nb).e over na.nb: positive where the surface turns away from
    # the normal (convex) for an edge running counter-clockwise around face a
    ang = np.arctan2(np.einsum("ij,ij->i", np.cross(na, nb), e_dir), np.einsum("ij,ij->i", na, nb))
    fold[s0], fold[s1] = ang, ang

    return Mesh(
        name=name,
        vertices=vertices,
        faces=faces,
        edges=edges,
        edge_length=edge_length,
        edge_faces=counts.astype(np.int64),
        edge_kind=edge_kind,
        face_edges=face_edges,
        side_length=side_length,
        neighbor=neighbor.reshape(n, 3),
        neighbor_side=neighbor_side.reshape(n, 3),
        fold_angle=fold.reshape(n, 3),
        area=area,
    )
