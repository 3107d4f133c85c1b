"""Simplification before unfolding: the decimation itself, its checks and repairs, the shape error,
the OBJ it writes, the label fit test behind ``model.faces: auto``, and ``fab --faces``."""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import auto_prepared
from conftest import mesh as shared

from papertemplates.cli import main
from papertemplates.config import load_profile
from papertemplates.errors import ConfigError, MeshError
from papertemplates.fabricate.build import fabricate
from papertemplates.fabricate.faces import (
    BOUNDED,
    BOUNDED_SHARE,
    KEPT_SHARE,
    NEAREST,
    SHAPE,
    _largest,
    _nearer,
    _search,
    advice,
    dropped_count,
    prepare,
    shape_note,
)
from papertemplates.fabricate.fit import (
    ALL_SEAMS,
    CORNERS,
    ONE_SEAM,
    faces_fit,
    fitting_scale,
    labels_kept,
    rim_faces,
)
from papertemplates.fabricate.scale import model_scale, scaled_mesh
from papertemplates.mesh import OPEN, load_mesh, mesh_from_arrays
from papertemplates.simplify import (
    FACE_TOLERANCE,
    Reference,
    _distances,
    _drop_fins,
    border_loops,
    close_holes,
    coarsen_boundary,
    flip_slivers,
    obj_bytes,
    relax,
    shape_error,
    simplify,
    topology,
)

DATA = Path(__file__).parent / "data"


def _height(mesh) -> float:
    return float(np.ptp(mesh.vertices[:, 1]))


def _within(got: int, want: int) -> bool:
    return abs(got - want) <= max(FACE_TOLERANCE * want, 2)


def _tetrahedron(offset=(0.0, 0.0, 0.0)):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float) + offset
    f = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    return v, f


# --- topology -----------------------------------------------------------------

def test_topology_of_the_shared_meshes():
    for name in ("sphere56", "bunny-mc1908", "dino-mc5492"):
        t = topology(shared(name).faces)
        assert t.closed and t.manifold and (t.components, t.euler) == (1, 2), (name, t)
    t = topology(shared("bunny-zipper-69k").faces)
    assert t.manifold and not t.closed
    assert (t.components, t.boundary_loops, t.euler) == (1, 5, -3)      # a sphere with five holes


def test_topology_sees_each_defect():
    _v, f = _tetrahedron()
    assert topology(f).closed
    # a fin: the same three vertices twice, back to back, on top of a face
    fin = np.vstack([f, f[:1], f[:1, ::-1]])
    assert topology(fin).bad_edges > 0
    # two tetrahedra sharing only vertex 0: two fans of faces meet there
    _v2, f2 = _tetrahedron((1.0, 1.0, 1.0))
    pinch = np.vstack([f, np.where(f2 == 0, 0, f2 + 3)])
    t = topology(pinch)
    assert t.bad_vertices == 1 and t.bad_edges == 0 and t.components == 1
    # one face turned over: its three edges disagree with their neighbours
    flipped = f.copy()
    flipped[0] = flipped[0, ::-1]
    assert topology(flipped).bad_edges == 3
    # a hole: one face removed leaves one boundary loop
    open_t = topology(f[1:])
    assert open_t.manifold and open_t.boundary_loops == 1 and open_t.euler == 1


def test_fins_are_removed_and_leave_the_surface_as_it_was():
    _, f = _tetrahedron()
    with_fin = np.vstack([f, [[0, 1, 2]], [[2, 1, 0]], [[1, 1, 2]]])       # a fin and a repeated vertex
    assert topology(with_fin).bad_edges > 0
    cleaned = _drop_fins(with_fin)
    # the fin's two faces go, and so does the face they doubled: what is left is the open surface
    assert topology(cleaned).manifold
    assert not any(len(set(face)) < 3 for face in cleaned.tolist())


# --- simplify -----------------------------------------------------------------

@pytest.mark.parametrize("name, faces, max_err, mean_err", [
    ("sphere56", 40, 0.03, 0.01),
    ("bunny-mc1908", 600, 0.03, 0.005),
    ("bunny-mc1908", 200, 0.06, 0.01),
    ("dino-mc5492", 1000, 0.015, 0.003),
    ("dino-mc5492", 400, 0.04, 0.005),
])
def test_simplify_keeps_count_topology_and_shape(name, faces, max_err, mean_err):
    """Measured (shape error as a fraction of the height): bunny 600: 1.0 % / 0.14 %, dino 1000:
    0.6 % / 0.1 %, dino 400: 1.5 % / 0.25 %; the bounds leave room for other decimator versions."""
    original = shared(name)
    s = simplify(original, faces)
    m = s.mesh
    assert _within(m.n_faces, faces), m.n_faces
    assert s.topology == topology(original.faces) and s.topology.closed
    assert m.name == original.name and s.original_faces == original.n_faces
    err = shape_error(original, m, samples=20_000)
    h = _height(original)
    assert err.max <= max_err * h and err.mean <= mean_err * h, (err.max / h, err.mean / h)
    # the same input gives the same mesh (the PDF and the OBJ are reproducible)
    again = simplify(original, faces)
    assert np.array_equal(again.mesh.faces, m.faces) and np.array_equal(again.mesh.vertices, m.vertices)


def test_more_faces_stay_closer_to_the_original():
    original = shared("dino-mc5492")
    errors = [shape_error(original, simplify(original, n).mesh, samples=20_000).mean for n in (200, 600, 2000)]
    assert errors[0] > errors[1] > errors[2]


def test_the_69k_bunny_to_600_faces_keeps_its_holes_and_its_rims():
    """The Stanford bunny is open (five holes underneath): the result has the same five
    boundary loops, every rim vertex is a rim vertex of the original (rims are thinned, not
    moved), and no face is missing or doubled anywhere else (manifold, Euler -3)."""
    original = shared("bunny-zipper-69k")
    s = simplify(original, 600)
    m = s.mesh
    assert _within(m.n_faces, 600), m.n_faces
    t = topology(m.faces)
    assert t.manifold and (t.components, t.boundary_loops, t.euler) == (1, 5, -3)
    rim = np.unique(m.edges[m.edge_kind == OPEN])
    rim0 = np.unique(original.edges[original.edge_kind == OPEN])
    from scipy.spatial import cKDTree

    d, _ = cKDTree(original.vertices[rim0]).query(m.vertices[rim])
    assert d.max() <= 1e-12 * _height(original)
    # thinned: far fewer rim edges than the original's 223, none of them the original's 1 mm ones
    assert len(rim) < 60
    err = shape_error(original, m, samples=20_000)
    assert err.max <= 0.03 * _height(original) and err.mean <= 0.005 * _height(original)


def test_coarsen_boundary_thins_a_rim_without_moving_it():
    # a flat disc of rings, open at its rim; the rim has 64 short edges
    rings, per = 6, 64
    pts = [[0.0, 0.0, 0.0]]
    for r in range(1, rings + 1):
        for k in range(per):
            a = 2 * np.pi * k / per
            pts.append([r * np.cos(a), r * np.sin(a), 0.0])
    pts = np.array(pts)
    faces = []
    for k in range(per):
        faces.append([0, 1 + k, 1 + (k + 1) % per])
    for r in range(1, rings):
        a0, b0 = 1 + (r - 1) * per, 1 + r * per
        for k in range(per):
            k1 = (k + 1) % per
            faces.append([a0 + k, b0 + k, b0 + k1])
            faces.append([a0 + k, b0 + k1, a0 + k1])
    faces = np.array(faces)
    assert topology(faces).boundary_loops == 1
    out = coarsen_boundary(pts, faces, length=2.5, deviation=0.5)
    t = topology(out)
    assert t.manifold and t.boundary_loops == 1 and t.euler == 1
    a, b = out.reshape(-1), np.roll(out, -1, axis=1).reshape(-1)
    key = np.minimum(a, b) * len(pts) + np.maximum(a, b)
    u, c = np.unique(key, return_counts=True)
    rim = u[c == 1]
    lengths = np.linalg.norm(pts[rim // len(pts)] - pts[rim % len(pts)], axis=1)
    assert 8 <= len(rim) < 64 and lengths.max() <= 2.5 + 1e-9
    # every rim vertex left is one of the original rim's, at radius 6
    ends = np.unique(np.r_[rim // len(pts), rim % len(pts)])
    assert np.allclose(np.linalg.norm(pts[ends], axis=1), rings)


def test_flip_slivers_widens_flat_slivers_and_leaves_folds_alone():
    # a flat, flat-topped quad split along its long diagonal 0-2 into two slivers
    v = np.array([[0, 0, 0], [5, -0.5, 0], [10, 0, 0], [5, 0.5, 0]], float)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    flat = flip_slivers(v, f, deviation=1e-9)
    assert {tuple(sorted(x)) for x in flat.tolist()} == {(0, 1, 3), (1, 2, 3)}
    assert topology(flat).manifold and topology(flat).boundary_loops == 1
    # winding kept: both new faces face the same way as the old ones (+z)
    n = np.cross(v[flat[:, 1]] - v[flat[:, 0]], v[flat[:, 2]] - v[flat[:, 0]])
    assert (n[:, 2] > 0).all()
    # the same quad folded along that diagonal: flipping would move the surface by 0.2
    folded = v.copy()
    folded[[1, 3], 2] = 0.2
    assert np.array_equal(flip_slivers(folded, f, deviation=0.01), f)
    assert not np.array_equal(flip_slivers(folded, f, deviation=1.0), f)


def _normals(v, f):
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _corner_share(mesh, prof) -> float:
    mm = scaled_mesh(mesh, model_scale(mesh, prof.model))
    corners, _ = labels_kept(mm, replace(prof.labels, size=prof.labels.min_size), seams=CORNERS)
    return corners.sum() / (3 * mesh.n_faces)


def test_relax_rounds_the_faces_and_keeps_the_shape():
    """The dinosaur decimated to 300 faces, relaxed within 0.9 of its largest distance (what auto's
    second rule does): same faces, still closed and manifold, no face turned (each normal within 60
    degrees of its own before), the largest distance at most 5 % larger (measured: 4 %), the thin
    corners wider, and more corner labels fit at 200 mm (measured 90.1 % -> 93.1 %)."""
    dino = shared("dino-mc5492")
    prof = load_profile("a4-print", ["model.height=200mm"])
    s = simplify(dino, 300)
    measure = Reference.of(dino, samples=20_000)
    before = measure.error(s.mesh.vertices, s.mesh.faces, k=4)
    v = relax(s.mesh.vertices, s.mesh.faces, measure, 0.9 * before.max)
    out = mesh_from_arrays(v, s.mesh.faces, name="dino")
    assert np.array_equal(out.vertices[out.faces], v[s.mesh.faces])          # the same faces, moved
    assert topology(out.faces, len(out.vertices)) == s.topology and s.topology.closed
    assert (np.einsum("ij,ij->i", _normals(v, s.mesh.faces), _normals(s.mesh.vertices, s.mesh.faces)) >= 0.5).all()
    after = measure.error(out.vertices, out.faces, k=4)
    # moves are judged on 4000 points of the original and 7 per face: the largest may grow a little
    assert after.max <= 1.05 * before.max and after.mean <= 1.5 * before.mean
    assert np.abs(v - s.mesh.vertices).max() > 0.01 * _height(dino)      # it did move
    from papertemplates.simplify import _min_angles
    assert np.percentile(_min_angles(v[s.mesh.faces]), 5) > np.percentile(_min_angles(s.mesh.vertices[s.mesh.faces]), 5)
    assert _corner_share(out, prof) >= _corner_share(s.mesh, prof) + 0.02


def test_relax_leaves_a_rim_where_it_is_and_a_tight_budget_moves_little():
    """An open mesh (the dinosaur at 300 faces with a hole cut): the rim's vertices do not move.
    With a budget of 0 no face may go further from the original than it was."""
    s = simplify(shared("dino-mc5492"), 300)
    faces = s.mesh.faces[1:]                                        # a hole where the first face was
    loops = border_loops(faces, len(s.mesh.vertices))
    assert loops is not None and len(loops) == 1
    measure = Reference.of(shared("dino-mc5492"), samples=20_000)
    v = relax(s.mesh.vertices, faces, measure, 0.05 * _height(s.mesh))
    rim = np.unique(np.concatenate(loops))
    assert np.array_equal(v[rim], s.mesh.vertices[rim])
    assert not np.array_equal(v, s.mesh.vertices)
    before = measure.error(s.mesh.vertices, faces, k=4)
    tight = relax(s.mesh.vertices, faces, measure, 0.0)
    assert measure.error(tight, faces, k=4).max <= 1.05 * before.max


def test_asking_for_too_few_or_too_many_faces_is_an_error():
    sphere = shared("sphere56")
    with pytest.raises(MeshError, match="at least 4"):
        simplify(sphere, 3)
    with pytest.raises(MeshError, match="only 56"):
        simplify(sphere, 57)
    assert simplify(sphere, 56).mesh is sphere
    with pytest.raises(MeshError, match="try a somewhat larger face count|ask for at least"):
        simplify(shared("dino-mc5492"), 40)          # the legs and tail pinch off below ~64 faces


# --- shape error ----------------------------------------------------------------

def test_shape_error_of_a_known_offset():
    square = mesh_from_arrays([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]])
    lifted = mesh_from_arrays([[0, 0, 0.3], [1, 0, 0.3], [1, 1, 0.3], [0, 1, 0.3]], [[0, 1, 2], [0, 2, 3]])
    e = shape_error(square, lifted, samples=2000)
    assert e.max == pytest.approx(0.3, abs=1e-12) and e.mean == pytest.approx(0.3, abs=1e-12)
    assert shape_error(square, square, samples=2000).max == pytest.approx(0.0, abs=1e-12)


def test_shape_error_matches_a_brute_force_distance():
    """The KD-tree picks candidate faces; on a small mesh every face can be tried: the distances
    agree, and where they differ the reported one is the larger (never under-reported)."""
    from scipy.spatial import cKDTree
    from trimesh.triangles import closest_point

    original = shared("bunny-mc1908")
    m = simplify(original, 100).mesh
    ref = Reference.of(original, samples=3000)
    pts = ref.points[:3000]
    rng = np.random.default_rng(5)
    from papertemplates.simplify import _sample

    dense, dense_face = _sample(m.vertices, m.faces, 20 * m.n_faces, rng)
    fast = _distances(pts, m.vertices[m.faces], cKDTree(dense), dense_face)
    tri = m.vertices[m.faces]
    exact = np.array([np.linalg.norm(closest_point(tri, np.repeat(p[None], len(tri), 0)) - p, axis=1).min()
                      for p in pts])
    assert (fast >= exact - 1e-12).all()
    assert np.mean(np.isclose(fast, exact, rtol=1e-9, atol=1e-12)) > 0.99
    assert fast.max() == pytest.approx(exact.max(), rel=0.02)


# --- OBJ ------------------------------------------------------------------------

def test_the_obj_reads_back_as_the_same_mesh(tmp_path):
    m = simplify(shared("dino-mc5492"), 500).mesh
    path = tmp_path / "dino-simplified.obj"
    path.write_bytes(obj_bytes(m, "a comment\nover two lines"))
    back = load_mesh(path)
    assert np.array_equal(back.vertices, m.vertices)            # bit for bit
    assert np.array_equal(back.faces, m.faces)                  # same faces, order and winding
    assert np.array_equal(back.side_length, m.side_length)
    assert path.read_text().startswith("# a comment\n# over two lines\nv ")


# --- the label fit test -----------------------------------------------------------

def _mm(mesh, height):
    prof = load_profile("a4-print", [f"model.height={height}"])
    return scaled_mesh(mesh, model_scale(mesh, prof.model)), prof


def test_fit_levels_nest_and_follow_the_face_size():
    m = simplify(shared("bunny-mc1908"), 400).mesh
    small, prof = _mm(m, "150mm")
    large, _ = _mm(m, "600mm")
    cfg = prof.labels
    c, o, a = (faces_fit(small, cfg, seams=k) for k in (CORNERS, ONE_SEAM, ALL_SEAMS))
    assert (a <= o).all() and (o <= c).all()                     # more labels, fewer faces that hold them
    assert c.sum() > a.sum() and not c.all()
    assert faces_fit(large, cfg, seams=CORNERS).sum() > c.sum()   # a larger model has more room
    assert faces_fit(small, replace(cfg, vertex=False, edge=False)).all()


def test_fit_test_agrees_with_the_label_placer_of_a_real_fabrication():
    """Corner labels only (no seam ids, no template numbers, so both place the same labels):
    the faces the test says hold their three corners are the faces where the fabrication
    placed all three (the page rotation changes a few choices)."""
    m = simplify(shared("bunny-mc1908"), 500).mesh
    prof = load_profile("a4-print", ["model.height=150mm", "labels.edge=false", "labels.template=false"])
    result = fabricate(m, prof)
    ok = faces_fit(result.mesh, prof.labels, seams=CORNERS)
    lost = np.zeros(m.n_faces, bool)
    lost[[f for f, _ in result.stats.labels.dropped_vertex]] = True
    assert 0.05 < lost.mean() < 0.5                              # a size where the test has work to do
    assert np.mean(ok == ~lost) >= 0.98


def test_fitting_scale_is_the_smallest_that_fits():
    m = simplify(shared("dino-mc5492"), 300).mesh
    mm, prof = _mm(m, "200mm")
    cfg = prof.labels
    k = fitting_scale(mm, cfg)
    assert 1.0 < k < 16.0
    grown = replace(mm, vertices=mm.vertices * k, side_length=mm.side_length * k, area=mm.area * k * k)
    assert faces_fit(grown, cfg, seams=ONE_SEAM).all()
    shrunk = replace(mm, vertices=mm.vertices * k * 0.95, side_length=mm.side_length * k * 0.95,
                     area=mm.area * (k * 0.95) ** 2)
    assert not faces_fit(shrunk, cfg, seams=ONE_SEAM).all()


def test_rim_faces_are_the_faces_touching_a_hole():
    m = simplify(shared("bunny-zipper-69k"), 300).mesh
    rim = rim_faces(m)
    border = np.unique(m.edges[m.edge_kind == OPEN])
    assert rim.any() and not rim.all()
    assert np.array_equal(rim, np.isin(m.faces, border).any(axis=1))
    assert not rim_faces(shared("sphere56")).any()


def _signed_volume(m) -> float:
    t = m.vertices[m.faces]
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)


def test_close_holes_closes_the_bunny_without_moving_it():
    """The 69k bunny's five holes (the scanner saw nothing under it) closed: a closed manifold
    sphere, winding consistent (so no face turned over: the volume is the outside's), the
    input's vertices and faces untouched, each hole's faces spanning its rim only, and the new
    faces as large as the openings (their total area close to the rims' vector areas)."""
    m = shared("bunny-zipper-69k")
    loops = border_loops(m.faces, len(m.vertices))
    assert loops is not None and len(loops) == 5
    c = close_holes(m)
    assert (c.closed, c.left_open) == (5, 0)
    t = topology(c.mesh.faces, len(c.mesh.vertices))
    assert t.closed and (t.components, t.euler) == (1, 2)
    assert np.array_equal(c.mesh.vertices, m.vertices)
    assert np.array_equal(c.mesh.faces[:m.n_faces], m.faces)
    new = c.mesh.faces[m.n_faces:]
    assert len(new) == sum(len(lp) - 2 for lp in loops)            # a triangulated polygon
    rim = np.unique(np.concatenate(loops))
    assert np.isin(new, rim).all()
    assert _signed_volume(c.mesh) > 0
    opening = sum(np.linalg.norm(0.5 * np.cross(m.vertices[lp], m.vertices[np.roll(lp, -1)]).sum(0))
                  for lp in loops)
    area = float(c.mesh.area[m.n_faces:].sum())
    assert opening <= area <= 1.2 * opening                         # near flat over each rim


def test_close_holes_leaves_a_wide_opening_and_closed_meshes_alone():
    """A bowl (a sphere cut in half) is open by design: its rim is a third of its surface, more
    than HOLE_SHARE, and stays open; a closed mesh is returned as it is."""
    sphere = shared("sphere56")
    assert close_holes(sphere).mesh is sphere and close_holes(sphere).closed == 0
    up = sphere.vertices[sphere.faces].mean(axis=1)[:, 1] > 0
    bowl = mesh_from_arrays(sphere.vertices, sphere.faces[up], name="bowl")
    assert topology(bowl.faces, len(bowl.vertices)).boundary_loops == 1
    c = close_holes(bowl)
    assert (c.closed, c.left_open) == (0, 1) and c.mesh is bowl
    # the same bowl closed when the share allows it: one cap, closed and consistently wound
    capped = close_holes(bowl, share=1.0)
    assert capped.closed == 1 and topology(capped.mesh.faces, len(capped.mesh.vertices)).closed


def test_auto_on_the_closed_bunny_keeps_it_closed_unturned_and_near():
    """fab's path (holes closed, then auto at 200 mm): the mesh unfolded is closed and manifold,
    no face turned over against the original surface (each face's normal within 90 degrees of the
    original's nearest face, but for a few at thin features), and the shape within bounds."""
    original = shared("bunny-zipper-69k")
    s = auto_prepared("bunny-zipper-69k")
    m = s.mesh
    t = topology(m.faces, len(m.vertices))
    assert t.closed and t.euler == 2 and s.holes_closed == 5
    assert 300 <= m.n_faces <= 700 and _signed_volume(m) > 0
    closed = close_holes(original).mesh
    ref = Reference.of(closed, samples=20_000)
    centres = m.vertices[m.faces].mean(axis=1)
    _, idx = ref.tree.query(centres, k=1)
    near = ref.dense_face[idx]

    def unit(tri):
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        return n / np.linalg.norm(n, axis=1, keepdims=True)
    agree = np.einsum("ij,ij->i", unit(m.vertices[m.faces]), unit(closed.vertices[closed.faces[near]]))
    assert (agree > 0).mean() >= 0.97, (agree <= 0).sum()
    # the first rule gave 450 faces, 1.97 % off (the second, relaxed, 506-535 faces, 1.58-1.65 %); the
    # third, collapsing a 2250-face decimation where faces lack label room within 0.9 % of the height,
    # gave 662 faces, 0.90 % off, 96.8 % of their corners with room beside a seam id
    assert s.choice is not None and s.choice.rule == BOUNDED and not s.choice.relaxed
    assert s.choice.bounded_faces == m.n_faces > s.choice.labels_count
    assert s.choice.bounded_share is not None and s.choice.bounded_share >= 0.95
    assert s.percent(s.error.mean) < 0.5 and s.percent(s.error.max) <= 1.0
    assert "within 1 %" in s.choice.describe()


def test_search_finds_the_largest_passing_count():
    calls = []

    def threshold(k):
        calls.append(k)
        return k <= 737

    assert _search(threshold, 20, 5000) in range(723, 738)
    assert len(calls) < 20
    # one unlucky count among passing ones does not stop the doubling; two in a row do
    assert _search(lambda k: k <= 737 and k != 80, 20, 5000) in range(723, 738)
    assert _search(lambda k: k <= 60, 20, 5000) in range(59, 61)
    assert _search(lambda k: True, 20, 300) == 300
    assert _search(lambda k: False, 20, 300) is None
    assert _largest(lambda k: k <= 100, 50, 200) in range(98, 101)
    # from an estimate: the same answer; and below it when nothing above passes
    assert _search(threshold, 20, 5000, start=300) in range(723, 738)
    assert _search(lambda k: k <= 60, 20, 5000, start=300) in range(59, 61)
    assert _search(lambda k: False, 20, 300, start=100) is None


class _FakeCandidates:
    """What _nearer asks of the search's candidates. decimated: counts made by the first rule ->
    (fits, % off); relaxed(n) -> (fits, % off) of count n relaxed."""

    def __init__(self, decimated, relaxed):
        self.simplified, self.relaxed_of = decimated, relaxed
        self.relaxed = {}
        self.steps = 0

    def fits(self, n):
        return n in self.simplified and self.simplified[n][0]

    def fits_relaxed(self, n):
        self.relaxed[n] = self.relaxed_of(n)
        return self.relaxed[n][0]

    def error_percent(self, n, relaxed=False):
        return (self.relaxed_of(n) if relaxed else self.simplified[n])[1]

    def near(self, n):
        return self.fits_relaxed(n) and self.error_percent(n, True) <= 1.0


def test_auto_second_rule_takes_the_fewest_within_the_aim_else_the_nearest():
    decimated = {50: (True, 9.0), 100: (True, 5.0), 200: (False, 0.9)}
    # relaxed, up to 150 faces hold the labels, the shape within 1 % from 130: the fewest within it
    c = _nearer(_FakeCandidates(decimated, lambda n: (n <= 150, 130.0 / n)), 100, 1000)
    assert c.rule == SHAPE and c.relaxed and c.labels_count == 100 and 130 <= c.faces <= 150, c
    # none within the aim: the nearest of those that hold the labels, here the largest
    c = _nearer(_FakeCandidates(decimated, lambda n: (n <= 150, 500.0 / n)), 100, 1000)
    assert c.rule == NEAREST and c.relaxed and 140 <= c.faces <= 150, c
    # ... not the largest when a count below it came nearer (a feature kept at one count only)
    c = _nearer(_FakeCandidates(decimated, lambda n: (n <= 150, 2.0 if n == 126 else 4.0)), 100, 1000)
    assert (c.faces, c.rule) == (126, NEAREST), c
    # relaxing made nothing nearer: the first rule's count as decimated
    c = _nearer(_FakeCandidates(decimated, lambda n: (n <= 150, 6.0)), 100, 1000)
    assert (c.faces, c.rule, c.relaxed) == (100, "labels", False)
    assert "98 %" in c.describe()
    # the first count already within the aim: kept, nothing relaxed; fewer faces are not taken
    fake = _FakeCandidates({50: (True, 0.95), 100: (True, 0.9)}, lambda n: (True, 0.5))
    c = _nearer(fake, 100, 1000)
    assert (c.faces, c.rule, c.relaxed) == (100, "labels", False) and not fake.relaxed
    # the search reaches no further than RELAX_REACH times the first count
    fake = _FakeCandidates(decimated, lambda n: (True, 500.0 / n))
    _nearer(fake, 100, 1000)
    assert max(fake.relaxed) <= 160


def test_auto_takes_the_dinosaurs_collapse_by_its_fabrication():
    """dino-mc5492 at 200 mm: the first rule alone (98 % of the corner labels as decimated) gave 102
    faces and the foot cut short (11.5 % of the height off); the second rule's relaxed count (156-160
    faces) is 4.6 % off. The third rule's collapse within 1 % (smoothed, its extremes pinned) has too
    few corners with room by the faces-flat estimates (measured 75.5 % of their own, BOUNDED_SHARE
    asks 90 %; 92.7 % at a vertex with one, BOUNDED_POINT_SHARE asks 95 %), but fabricated (the
    optimizer TRIAL_STEPS steps, the seams where a face has no room for the id folded first) it
    labels 95 % of the corners at their paper point: auto takes it by that, keeps the fabrication for
    fab, and the summary says so. Closed, no face turned, within 1 % of the height."""
    from papertemplates.fabricate.faces import BOUNDED_POINT_SHARE, TRIAL_MEASURE

    s = auto_prepared("dino-mc5492")
    m = s.mesh
    c = s.choice
    assert c is not None and c.rule == BOUNDED and c.measure == TRIAL_MEASURE
    assert topology(m.faces, len(m.vertices)).closed and _signed_volume(m) > 0
    assert s.percent(s.error.max) <= 1.0 + 0.01 and s.percent(s.error.mean) <= 0.4
    assert c.bounded_share is not None and c.bounded_share < BOUNDED_SHARE
    assert c.bounded_points is not None and c.bounded_points < BOUNDED_POINT_SHARE
    assert c.trial_points is not None and c.trial_points >= BOUNDED_POINT_SHARE
    # the fabrication kept is of this mesh, and its counts are the choice's
    assert s.fabricated is not None and s.fabricated.mesh.n_faces == m.n_faces
    pts = s.fabricated.stats.labels.vertex_points
    assert pts is not None and pts.kept / pts.total == pytest.approx(c.trial_points)
    assert "its fabrication labelling" in c.describe() and "at their paper point" in c.describe()


def test_point_share_counts_a_vertex_once_for_all_its_corners():
    """Two faces sharing an edge: a label in one corner of a vertex shows it for both faces' corners."""
    from papertemplates.fabricate.fit import point_share

    faces = np.array([[0, 1, 2], [2, 1, 3]])
    room = np.array([[True, False, False], [False, False, False]])
    assert point_share(faces, room) == pytest.approx(1 / 6)          # vertex 0: one corner of six
    room[0, 1] = True                                                # vertex 1: both its corners
    assert point_share(faces, room) == pytest.approx(3 / 6)
    assert point_share(faces, np.zeros((2, 3), bool)) == 0.0


# --- model.faces ------------------------------------------------------------------

def test_profile_key_model_faces(tmp_path):
    assert load_profile("a4-print").model.faces is None
    assert load_profile("a4-print", ["model.faces=600"]).model.faces == 600
    assert load_profile("a4-print", ["model.faces=Auto"]).model.faces == "auto"
    f = tmp_path / "p.yaml"
    f.write_text("model:\n  faces: lots\n")
    with pytest.raises(ConfigError) as exc:
        load_profile(str(f))
    assert "p.yaml: model.faces" in str(exc.value) and "model.faces: 600" in str(exc.value)
    for bad in ("3", "-1", "2.5", "true", "many"):
        with pytest.raises(ConfigError) as exc:
            load_profile("a4-print", [f"model.faces={bad}"], flags={"model.faces": "--faces"})
        assert str(exc.value).startswith(f"--faces {bad}:") and "--faces 600 or --faces auto" in str(exc.value)
        assert "\n" not in str(exc.value)


def test_auto_picks_a_count_whose_faces_hold_their_labels():
    """bunny-mc1908 at 200 mm: the faces of the chosen mesh hold KEPT_SHARE of their corner labels,
    the shape stays close, and a whole fabrication keeps at least 95 % of the vertex labels
    (measured with fab's optimizer: 518 faces, 95.9 %, 99.3 % of seam-id copies)."""
    original = shared("bunny-mc1908")
    prof = load_profile("a4-print", ["model.height=200mm", "model.faces=auto"])
    seen = []
    s = prepare(original, prof, progress=seen.append)
    m = s.mesh
    assert 100 < m.n_faces < 1000 and s.choice is not None and s.choice.faces >= m.n_faces - 10
    assert seen and seen[-1].done == seen[-1].total
    mm = scaled_mesh(m, model_scale(m, prof.model))
    # the faces, each on its own, place at least KEPT_SHARE of the corner labels (each nearest its
    # own corner) at the smallest size, and most faces hold all three at the label sizes
    corners, _ = labels_kept(mm, replace(prof.labels, size=prof.labels.min_size), seams=CORNERS)
    assert corners.sum() >= KEPT_SHARE * 3 * m.n_faces
    assert faces_fit(mm, prof.labels, seams=CORNERS).mean() >= 0.9
    assert s.extent_name == "height" and s.extent == pytest.approx(200.0)
    assert s.percent(s.error.mean) < 1.0 and s.percent(s.error.max) < 5.0
    result = fabricate(m, prof)
    d = result.stats.labels.dropped_json()
    assert 1 - len(d["vertex"]) / (3 * m.n_faces) >= 0.95
    assert len(d["edge"]) <= 0.02 * len(result.roles.side_face)


def test_advice_names_a_size_that_makes_room():
    original = shared("bunny-mc1908")
    prof = load_profile("a4-print", ["model.height=150mm", "model.faces=300"])
    s = prepare(original, prof)
    result = fabricate(s.mesh, prof)
    assert dropped_count(result) > 0
    tips = advice(result, prof, s)
    size = [t for t in tips if t.startswith("model.height=")]
    assert size and any(t.startswith("model.faces=auto") for t in tips)
    height = size[0].split()[0].split("=")[1]
    bigger = load_profile("a4-print", [f"model.height={height}"])
    mm = scaled_mesh(s.mesh, model_scale(s.mesh, bigger.model))
    assert faces_fit(mm, bigger.labels, seams=ONE_SEAM).all()
    assert dropped_count(fabricate(s.mesh, bigger)) < dropped_count(result) / 4


# --- fab --faces ------------------------------------------------------------------

def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("value, words", [
    ("3", ["--faces 3", "at least 4", "--faces 600 or --faces auto"]),
    ("-1", ["--faces -1", "at least 4"]),
    ("many", ["--faces many", "a face count", "or auto"]),
    ("57", ["--faces 57", "more than the 56", "at most 56"]),
])
def test_bad_face_counts_are_one_line_errors(tmp_path, capsys, value, words):
    out_dir = tmp_path / "out"
    code, _out, err = _run(capsys, "fab", str(DATA / "sphere56.obj"), "--faces", value, "-o", str(out_dir))
    assert code == 1
    assert err.startswith("papertemplates: error: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, err
    assert not out_dir.exists() or not os.listdir(out_dir)


def test_a_count_the_mesh_cannot_keep_is_a_one_line_error(tmp_path, capsys):
    code, _, err = _run(capsys, "fab", str(DATA / "dino-mc5492.obj"), "--faces", "40", "-o", str(tmp_path))
    assert code == 1 and err.count("\n") == 1
    assert "--faces 40" in err and "larger face count" in err


def test_fab_faces_writes_the_obj_names_it_and_check_verifies_against_it(tmp_path, capsys):
    code, out, err = _run(capsys, "fab", str(DATA / "bunny-mc1908.obj"), "--faces", "300", "-o", str(tmp_path),
                          "--set", "outputs.pdf=false", "--set", "outputs.svg=false")
    assert code == 0, err
    obj = tmp_path / "bunny-mc1908-simplified.obj"
    net = tmp_path / "bunny-mc1908.json"
    data = json.loads(net.read_text())
    s = data["simplified"]
    assert s["file"] == obj.name and s["sha256"] == hashlib.sha256(obj.read_bytes()).hexdigest()
    assert _within(s["faces"], 300) and s["original_faces"] == 1908 and s["requested"] == 300
    assert data["mesh"]["faces"] == s["faces"] == load_mesh(obj).n_faces
    assert s["topology"]["closed"] and s["shape_error"]["of"] == "height"
    assert 0 < s["shape_error"]["mean_mm"] <= s["shape_error"]["max_mm"]
    assert "simplified       1908 -> " in out and "shape error      max" in out and "labels kept" in out
    # check passes against the OBJ the net names ...
    code, out, err = _run(capsys, "check", str(obj), str(net))
    assert code == 0 and out.startswith("OK ") and "is the simplified mesh the net names" in out, out + err
    # ... and against the original says which file to use
    code, out, _ = _run(capsys, "check", str(DATA / "bunny-mc1908.obj"), str(net))
    assert code == 1 and "made from the simplified mesh bunny-mc1908-simplified.obj" in out
    assert f"papertemplates check {obj}" in out


def test_fab_faces_600_on_the_69k_bunny_checks(tmp_path, capsys):
    code, _, err = _run(capsys, "fab", str(DATA / "bunny-zipper-69k.ply"), "--faces", "600", "-o", str(tmp_path),
                        "--set", "outputs.pdf=false", "--set", "outputs.svg=false")
    assert code == 0, err
    obj = tmp_path / "bunny-zipper-69k-simplified.obj"
    m = load_mesh(obj)
    t = topology(m.faces)
    # the five holes are closed first (a paper model is glued shut): closed, manifold, a sphere
    assert _within(m.n_faces, 600) and t.closed and (t.components, t.euler) == (1, 2)
    s = json.loads((tmp_path / "bunny-zipper-69k.json").read_text())["simplified"]
    assert s["holes_closed"] == 5 and s["holes_open"] == 0 and s["topology"]["closed"]
    assert s["shape_error"]["max_percent"] < 2.0 and s["shape_error"]["mean_percent"] < 0.3
    code, out, err = _run(capsys, "check", str(obj), str(tmp_path / "bunny-zipper-69k.json"))
    assert code == 0 and "every invariant holds" in out, out + err


def test_auto_refuses_a_count_that_is_no_longer_the_shape(tmp_path, capsys):
    """A 5492-face dinosaur 30 mm tall has room for its labels only at about 18 faces, which
    leave it 16 % of its height off on average: an error saying what to change, no files."""
    out_dir = tmp_path / "out"
    code, _, err = _run(capsys, "fab", str(DATA / "dino-mc5492.obj"), "--faces", "auto",
                        "--set", "model.height=30mm", "-o", str(out_dir))
    assert code == 1 and err.count("\n") == 1, err
    assert err.startswith("papertemplates: error: --faces auto: ") and "off on average" in err
    assert "model.height" in err
    assert not out_dir.exists() or not os.listdir(out_dir)


@pytest.mark.slow
@pytest.mark.parametrize("name, faces", [("bunny-zipper-69k", "600"), ("dino-mc5492", "auto"),
                                         ("bunny-zipper-69k", "auto")])
def test_simplified_models_cut_out_and_fold_back(name, faces):
    """The issue's meshes as `fab --faces` makes them (holes closed, simplified), on the Cameo
    profile: the virtual cut runs every sheet's cut file over it and one piece per template falls
    out, equal to its faces and tabs; the virtual fold lands every vertex on the simplified mesh."""
    from papertemplates.devices import load_device
    from papertemplates.plot import fold_actions, write_sheet
    from papertemplates.verify import job_strokes, virtual_cut
    from papertemplates.verify.fold import LAND_TOL, fold_sheet

    prof = load_profile("a4-cutter.yaml", ["model.height=200mm", f"model.faces={faces}"])
    if faces == "auto":
        # auto reads the model's size and the labels' sizes, which the two A4 profiles share: the
        # session's a4-print simplification is the one fab makes here
        printed = load_profile("a4-print", ["model.height=200mm", "model.faces=auto"])
        assert (prof.model, prof.labels, prof.paper.size) == (printed.model, printed.labels, printed.paper.size)
        s = auto_prepared(name)
    else:
        s = prepare(shared(name), prof)
    assert topology(s.mesh.faces, len(s.mesh.vertices)).closed
    if faces != "auto":
        assert _within(s.mesh.n_faces, int(faces))
    result = fabricate(s.mesh, prof)
    device = load_device(prof.device)
    folds = fold_actions(device, prof.folds.score)
    for sheet in result.fabrication.sheets:
        cut = virtual_cut(sheet, job_strokes(write_sheet(sheet, device, folds), sheet, device), device, folds)
        assert cut.ok and cut.pieces_out == len(sheet.templates), "; ".join(cut.problems[:8])
        assert all(t.pieces == 1 and t.loose_tabs == 0 and t.cut_faces == 0 for t in cut.templates)
        fold = fold_sheet(sheet, result.mesh)
        assert fold.ok and fold.unreached == 0 and fold.max_deviation <= LAND_TOL, "; ".join(fold.problems[:8])


def test_the_json_says_how_auto_chose_and_both_label_shares():
    """The net JSON's ``simplified.auto``: the rule, and the collapse's two shares (corners with room of
    their own; corners at a vertex with one) with the one auto took it by (null: not taken), as the
    choice recorded them; a count instead of auto has no entry."""
    from papertemplates.fabricate.netjson import SimplifiedFile, simplified_to_dict

    s = auto_prepared("dino-mc5492")
    got = simplified_to_dict(SimplifiedFile(s, "dino-mc5492-simplified.obj", b""))["auto"]
    c = s.choice
    assert got["rule"] == c.rule == BOUNDED
    assert got["bounded"] == {"faces": c.bounded_faces, "corners_with_room": round(c.bounded_share, 4),
                              "corners_at_vertex_with_room": round(c.bounded_points, 4), "taken_by": "fabrication",
                              "fabrication": {"corners_at_their_paper_point": round(c.trial_points, 4),
                                              "seams_on_both_sides": round(c.trial_both, 4)}}
    json.dumps(got)                                                   # plain JSON types
    counted = replace(s, choice=None, requested=s.mesh.n_faces)
    assert "auto" not in simplified_to_dict(SimplifiedFile(counted, "x.obj", b""))
