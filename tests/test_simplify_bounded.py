"""The error-bounded, label-aware collapse behind ``model.faces: auto``'s third rule
(:func:`papertemplates.simplify.bounded_collapse`), checked independently: topology against the
input's, faces against the original surface's normals, the shape error by trimesh's exact
closest-point queries (not the module's own measure), and the label share by the label placer."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from papertemplates.config import load_profile
from papertemplates.fabricate.faces import BOUND_SHARE, BOUNDED_SMOOTH, _extent, _extremes, _kept_with_seam
from papertemplates.fabricate.fit import CORNERS, corners_kept, labels_kept
from papertemplates.fabricate.scale import model_scale, scaled_mesh
from papertemplates.mesh import load_mesh, mesh_from_arrays
from papertemplates.simplify import (
    ATTEMPTS,
    NEEDLE_ANGLE,
    Reference,
    _min_angles,
    _pieces,
    bounded_collapse,
    close_holes,
    point_triangle_distance,
    simplify,
    topology,
)

DATA = Path(__file__).parent / "data"


def _exact_distances(mesh_from, mesh_to, samples: int, seed: int) -> np.ndarray:
    """Distance (p,) of every vertex of `mesh_from` and `samples` random points on it from the
    surface of `mesh_to`, by trimesh's exact closest-point query (an R-tree over the triangles)."""
    trimesh = pytest.importorskip("trimesh")
    pytest.importorskip("rtree", reason="trimesh's proximity queries need rtree (the test extra)")
    a = trimesh.Trimesh(mesh_from.vertices, mesh_from.faces, process=False)
    b = trimesh.Trimesh(mesh_to.vertices, mesh_to.faces, process=False)
    pts = np.concatenate([mesh_from.vertices, trimesh.sample.sample_surface(a, samples, seed=seed)[0]])
    _, d, _ = trimesh.proximity.closest_point(b, pts)
    return d


def test_point_triangle_distance_is_exact():
    """Every region of the closest-point test (corners, sides, inside) against trimesh's."""
    from trimesh.triangles import closest_point

    rng = np.random.default_rng(5)
    tri = rng.normal(size=(40, 3, 3))
    tri[0] = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    pts = np.concatenate([rng.normal(size=(300, 3)) * 2.0,
                          [[0.2, 0.2, 1.0], [2.0, -1.0, 0.0], [-1.0, -1.0, 0.5], [0.5, 0.5, 0.0]]])
    d = point_triangle_distance(pts, tri)
    q = np.repeat(pts, len(tri), axis=0)
    want = np.linalg.norm(closest_point(np.tile(tri, (len(pts), 1, 1)), q) - q, axis=1).reshape(len(pts), -1)
    assert np.abs(d - want).max() < 1e-12
    # the unit triangle by hand: above the inside, beyond a corner, beyond the other, on it
    assert d[300:, 0] == pytest.approx([1.0, np.sqrt(2.0), 1.5, 0.0])


def test_pieces_cover_each_triangle_and_are_small():
    tri = np.array([[[0.0, 0, 0], [10, 0, 0], [0, 10, 0]], [[0, 0, 0], [1, 0, 0], [0, 1, 0]]])
    pieces = _pieces(tri, 2.0)
    side = np.linalg.norm(np.roll(pieces, -1, axis=1) - pieces, axis=2)
    assert side.max() <= 2.0
    area = 0.5 * np.linalg.norm(np.cross(pieces[:, 1] - pieces[:, 0], pieces[:, 2] - pieces[:, 0]), axis=1)
    assert area.sum() == pytest.approx(50.0 + 0.5)
    assert len(pieces) == 1 + 4 ** 3                      # the small one as it was, the large cut 3 times


def _label_counter(factor: float, cfg):
    return lambda tri, ids, edges: _kept_with_seam(tri * factor, ids, cfg, edges)


@pytest.fixture(scope="module")
def dino():
    """dino-mc5492 at 200 mm: holes closed (none), decimated to 1500 faces (0.6 % off), then
    collapsed within BOUND_SHARE (1 %) of its height where faces lack label room, smoothed once and its
    extremes pinned, as auto does."""
    original = close_holes(load_mesh(DATA / "dino-mc5492.obj")).mesh
    prof = load_profile("a4-print", ["model.height=200mm"])
    cfg = replace(prof.labels, size=prof.labels.min_size)
    ref = Reference.of(original, samples=2500)
    start = simplify(original, 1500, ref, attempts=ATTEMPTS[4:5]).mesh
    factor = model_scale(start, prof.model, prof.source)
    height, _ = _extent(scaled_mesh(start, factor), prof)
    bound = BOUND_SHARE / 100.0 * height / factor
    out = bounded_collapse(start, ref, bound, _label_counter(factor, cfg), 0.98, smooth=BOUNDED_SMOOTH,
                           pinned=_extremes(start))
    return original, start, out, factor, height, cfg


def test_bounded_collapse_keeps_the_topology_and_turns_no_face(dino):
    original, start, out, _, _, _ = dino
    m = out.mesh
    assert topology(m.faces, len(m.vertices)) == topology(original.faces, len(original.vertices))
    assert out.collapses > 0 and m.n_faces == start.n_faces - 2 * out.collapses
    # each face's normal against the original's nearest face (none turned over)
    trimesh = pytest.importorskip("trimesh")
    pytest.importorskip("rtree")
    o = trimesh.Trimesh(original.vertices, original.faces, process=False)
    centres = m.vertices[m.faces].mean(axis=1)
    _, _, near = trimesh.proximity.closest_point(o, centres)
    tri = m.vertices[m.faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    agree = np.einsum("ij,ij->i", n, o.face_normals[near])
    assert (agree > 0).mean() >= 0.99, (agree <= 0).sum()
    # no needle: the smallest angle over the mesh no smaller than the start's or 11 degrees
    assert _min_angles(tri).min() >= min(_min_angles(start.vertices[start.faces]).min(), NEEDLE_ANGLE) - 1e-9


def test_bounded_collapse_stays_within_its_bound_measured_independently(dino):
    """Both ways, by trimesh's exact distances on points the collapse never saw (original vertices
    and 60 000 samples; the result's vertices and 60 000 samples)."""
    original, _, out, factor, height, _ = dino
    there = _exact_distances(original, out.mesh, 60_000, seed=11)
    back = _exact_distances(out.mesh, original, 60_000, seed=12)
    worst = 100.0 * max(there.max(), back.max()) * factor / height
    assert worst <= BOUND_SHARE + 0.02, worst
    assert worst <= 1.0


def test_bounded_collapse_gives_faces_label_room(dino):
    """The share of corner labels the faces place beside a seam id rose from the start's few to
    what it reports, judged again by the label placer on the result as numbered."""
    _, start, out, factor, _, cfg = dino
    mm = scaled_mesh(out.mesh, factor)
    share = _kept_with_seam(mm.vertices[mm.faces], mm.faces, cfg, len(mm.edges)).sum() / (3 * mm.n_faces)
    before = scaled_mesh(start, factor)
    start_share = corners_kept(before.vertices[before.faces], before.faces, cfg).sum() / (3 * before.n_faces)
    # measured: 7 % at the start, 64 % after within 0.9 %, about 78 % within 1 % with smoothing (the
    # dinosaur's toes, tail and crest need small faces to stay within the bound)
    assert start_share < 0.2 and share > 0.6, (start_share, share)
    # the corner-only share agrees with labels_kept on the mesh (the same placer)
    corners, _ = labels_kept(mm, cfg, seams=CORNERS)
    assert np.array_equal(corners, corners_kept(mm.vertices[mm.faces], mm.faces, cfg))


def test_bounded_collapse_refuses_what_would_leave_the_bound():
    """A bound smaller than the start's own distance: no piece may grow further, so nothing
    collapses across the octahedron's ridges and the mesh comes back as it was."""
    v = np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
    f = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    octa = mesh_from_arrays(v, f, name="octahedron")
    ref = Reference.of(octa, samples=2000)
    out = bounded_collapse(octa, ref, 0.01, lambda tri, ids, edges: np.zeros(len(tri), np.int64), 0.98)
    assert out.collapses == 0 and out.mesh.n_faces == 8
    assert np.allclose(np.sort(out.mesh.vertices, axis=0), np.sort(v, axis=0), atol=0.01)


def test_bounded_collapse_leaves_an_open_rim_where_it_is():
    """An open bowl (an icosphere with its bottom cut off): the rim's vertices are locked, so the
    collapse works inside and the rim comes back vertex for vertex; still one hole, manifold."""
    trimesh = pytest.importorskip("trimesh")
    ball = trimesh.creation.icosphere(subdivisions=2)
    keep = ball.triangles_center[:, 2] > -0.4
    bowl = mesh_from_arrays(ball.vertices, ball.faces[keep], name="bowl")
    before = topology(bowl.faces, len(bowl.vertices))
    assert before.manifold and before.boundary_loops == 1
    ref = Reference.of(bowl, samples=5000)
    # every face "lacks room": the collapse goes as far as the bound lets it
    out = bounded_collapse(bowl, ref, 0.03, lambda tri, ids, edges: np.zeros(len(tri), np.int64), 0.98)
    after = topology(out.mesh.faces, len(out.mesh.vertices))
    assert after == before and out.collapses > 0 and out.mesh.n_faces < bowl.n_faces
    from papertemplates.simplify import border_loops

    rim = bowl.vertices[border_loops(bowl.faces, len(bowl.vertices))[0]]
    rim_after = out.mesh.vertices[border_loops(out.mesh.faces, len(out.mesh.vertices))[0]]
    assert len(rim_after) == len(rim)
    assert np.array_equal(np.unique(rim_after.round(12), axis=0), np.unique(rim.round(12), axis=0))
    # and within the bound, measured independently
    worst = max(_exact_distances(bowl, out.mesh, 20_000, 3).max(), _exact_distances(out.mesh, bowl, 20_000, 4).max())
    assert worst <= 0.03 + 1e-9, worst


def _flat_fan(centre_xy, lift: float = 0.0):
    """A hexagon of 6 faces around one free vertex at `centre_xy`, raised `lift` off the rim's plane;
    its rim an open border (locked)."""
    ang = np.linspace(0.0, 2.0 * np.pi, 6, endpoint=False)
    rim = np.stack([np.cos(ang), np.sin(ang), np.zeros(6)], axis=1)
    v = np.vstack([rim, [[centre_xy[0], centre_xy[1], lift]]])
    f = np.array([[i, (i + 1) % 6, 6] for i in range(6)])
    return mesh_from_arrays(v, f, name="fan")


def _free(mesh):
    """The vertices (k, 3) off the unit rim."""
    return mesh.vertices[np.abs(np.linalg.norm(mesh.vertices[:, :2], axis=1) - 1.0) > 1e-9]


def _no_labels(tri, ids, edges):
    """A label counter for which no face places a corner: every face lacks room."""
    return np.zeros(len(tri), np.int64)


def test_smoothing_rounds_faces_within_the_bound():
    """A free vertex pushed near the rim of a flat hexagon, no label counted, no collapse or move
    admissible but the smoothing: it moves the vertex towards the centre of its faces. The smallest
    incircle grows, the surface stays in its plane, the topology stays; without `smooth` nothing moves."""
    from papertemplates.simplify import _inradius

    fan = _flat_fan((0.6, 0.1))
    ref = Reference.of(fan, samples=3000)
    still = bounded_collapse(fan, ref, 0.05, _no_labels, 0.98, moves=False)
    assert still.smooths == 0 and np.allclose(still.mesh.vertices, fan.vertices)
    out = bounded_collapse(fan, ref, 0.05, _no_labels, 0.98, moves=False, smooth=3)
    assert out.smooths > 0 and out.collapses == 0 and out.mesh.n_faces == 6
    before = _inradius(fan.vertices[fan.faces]).min()
    after = _inradius(out.mesh.vertices[out.mesh.faces]).min()
    assert after > 1.5 * before, (before, after)
    free = _free(out.mesh)
    assert len(free) == 1 and np.linalg.norm(free[0, :2]) < 0.3 and abs(free[0, 2]) < 1e-9
    assert topology(out.mesh.faces, len(out.mesh.vertices)) == topology(fan.faces, len(fan.vertices))


def test_smoothing_keeps_the_bound_on_a_tent():
    """The free vertex raised into a tent: moved towards the centre over the tent (its height over
    it kept), the faces leave the tent's surface, so the bound decides how far; measured by trimesh
    both ways the result stays within it, at a bound far below the tent's relief and at a looser one."""
    tent = _flat_fan((0.6, 0.1), lift=0.2)
    ref = Reference.of(tent, samples=3000)
    for bound in (0.002, 0.1):
        out = bounded_collapse(tent, ref, bound, _no_labels, 0.98, moves=False, smooth=3)
        worst = max(_exact_distances(tent, out.mesh, 5000, 5).max(), _exact_distances(out.mesh, tent, 5000, 6).max())
        assert worst <= bound + 1e-9, (bound, worst)
        assert out.mesh.n_faces == 6
    assert np.linalg.norm(_free(out.mesh)[0, :2] - [0.6, 0.1]) > 0.01      # the looser bound let it move
