"""Issue 9, session 11: the optimizer's bookkeeping (hull-waste cache, one unit of cost) and its
work on seams too short for a tab (the floor round every vertex, the short-seam move)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from papertemplates.mesh import load_mesh, mesh_from_arrays
from papertemplates.optimize import TabRoom
from papertemplates.optimize import search as search_mod
from papertemplates.optimize.pieces import Context, mean_edge_length
from papertemplates.optimize.floor import ShortFloor, short_seam_floor, vertex_angle_sums
from papertemplates.optimize.search import Search
from papertemplates.unfold import Sheet

DATA = Path(__file__).parent / "data"


def _square():
    """A unit square of two triangles: the one joinable edge is the diagonal."""
    verts = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    return mesh_from_arrays(verts, np.array([[0, 1, 2], [0, 2, 3]]))


def test_one_unit_of_cost_for_the_search_and_the_judge():
    mesh = _square()
    # the diagonal, seen from both of its faces; the outer sides join nothing
    assert mean_edge_length(mesh) == pytest.approx(math.sqrt(2.0), rel=1e-12)
    assert Context(mesh, Sheet(5.0, 5.0)).mean_len == mean_edge_length(mesh)
    lone = mesh_from_arrays(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
    assert mean_edge_length(lone) == 1.0                    # nothing joinable: a unit, not NaN
    sphere = load_mesh(DATA / "sphere56.obj")
    assert mean_edge_length(sphere) == pytest.approx(float(sphere.edge_length.mean()), rel=1e-12)


def _search(weight: float, monkeypatch, steps: int = 60) -> Search:
    monkeypatch.setattr(search_mod, "COMPACT_WEIGHT", weight)
    mesh = load_mesh(DATA / "sphere56.obj")
    s = Search(Context(mesh, Sheet(3.0, 2.0), tabs=TabRoom.of(0.05, 0.02, 75.0)), seed=3)
    for _ in range(steps):
        s.step()
    return s


def test_hull_waste_is_not_measured_while_its_weight_is_zero(monkeypatch):
    s = _search(0.0, monkeypatch)
    assert s.best._waste == {}                     # no convex hull was taken in 60 steps
    assert s.best.hull_waste > 0.0                 # measured when read


def test_hull_waste_cache_holds_only_live_pieces(monkeypatch):
    s = _search(1000.0, monkeypatch)
    sol = s.best
    assert set(sol._waste) <= set(sol.pieces)      # nothing kept of pieces long gone
    assert len(sol._waste) > 0
    from papertemplates.optimize.solution import hull_waste
    assert sol.hull_waste == pytest.approx(sum(hull_waste(p) for p in sol.pieces.values()), rel=1e-12)


# --- the floor of short seams (optimize/floor.py) -----------------------------------------------

def _fan(z_rim, z_centre: float = 0.0, n: int = 6):
    """A disc of n triangles round a centre vertex; rim vertex i at radius 1 and height z_rim(i)."""
    verts = [[0.0, 0.0, z_centre]] + [[math.cos(2 * math.pi * i / n), math.sin(2 * math.pi * i / n), z_rim(i)]
                                      for i in range(n)]
    faces = [[0, 1 + i, 1 + (i + 1) % n] for i in range(n)]
    return mesh_from_arrays(np.array(verts), np.array(faces))


GAP = 1e-7


def test_floor_of_a_tetrahedron_whose_edges_are_all_short():
    verts = np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])
    mesh = mesh_from_arrays(verts, np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]))
    f = short_seam_floor(mesh, 10.0, GAP)
    assert (f.short_edges, f.forced, f.saddles) == (6, 4, 0)
    assert f.any_net == 2            # a matching touches all four corners
    assert f.no_short_slit == 4      # two cuts at every corner: a 4-cycle of edges
    assert f.cycles == 3             # the dual graph is K4: cycle rank 6 - 4 + 1
    assert f.floor == 3              # and a tetrahedron's net cuts a spanning tree: 3 edges
    assert short_seam_floor(mesh, 1.0, GAP) == ShortFloor(1.0, 0, 0, 0, 0, 0, 0)   # nothing short


def test_floor_round_one_vertex_cone_flat_and_saddle():
    cone = short_seam_floor(_fan(lambda i: 0.0, z_centre=0.5), 10.0, GAP)
    assert (cone.forced, cone.saddles, cone.any_net, cone.no_short_slit, cone.cycles) == (1, 0, 1, 2, 1)
    flat = short_seam_floor(_fan(lambda i: 0.0), 10.0, GAP)
    assert (flat.forced, flat.any_net, flat.no_short_slit, flat.cycles) == (0, 0, 0, 0)   # folds whole
    saddle_mesh = _fan(lambda i: 0.8 if i % 2 else -0.8)
    centre = int(np.argmax(np.bincount(saddle_mesh.faces.ravel())))
    assert vertex_angle_sums(saddle_mesh)[centre] > 2 * math.pi
    saddle = short_seam_floor(saddle_mesh, 10.0, GAP)
    assert (saddle.forced, saddle.saddles, saddle.any_net, saddle.no_short_slit, saddle.cycles) == (1, 1, 2, 2, 1)
    # only the centre's own edges count: spokes 1.28 long, rim edges 1.89 (a tab fits them at 1.5)
    assert short_seam_floor(saddle_mesh, 1.2, GAP).forced == 0
    assert short_seam_floor(saddle_mesh, 1.5, GAP).any_net == 2


def test_the_optimizer_never_cuts_fewer_short_edges_than_its_floor():
    """The dinosaur as fab unfolds it at 150 mm (a fifth of its seams under 3 mm): the first
    constructions of the search keep at least the floor of a net without short slits."""
    from papertemplates.config import load_profile
    from papertemplates.fabricate.build import _clean_mesh, unfolding_sheet
    from papertemplates.fabricate.scale import model_scale, scaled_mesh
    from papertemplates.optimize.search import run_search

    profile = load_profile("a4-print", ["model.height=150mm"])
    mesh = load_mesh(DATA / "dino-mc5492.obj")
    mm, _ = _clean_mesh(scaled_mesh(mesh, model_scale(mesh, profile.model, profile.source)), profile, [])
    room = TabRoom.of(3.0, 1.5, 75.0)
    ctx = Context(mm, unfolding_sheet(profile), tabs=room)
    f = short_seam_floor(mm, room.min_length, ctx.coincident)
    assert f.no_short_slit >= f.any_net > 50
    s = run_search(ctx, seed=0, iterations=2)
    score, _ = s.best_record()
    assert f.no_short_slit <= score.short < ctx.n_short


# --- the short-seam move (search.SHORT_TRIES, Search._short_seam) ----------------------------------


@pytest.fixture(autouse=True)
def _short_seam_move_on(monkeypatch):
    """The move is off by default (search.SHORT_TRIES 0: it cost pieces in fab's default run);
    these tests are about what it does when it is on."""
    monkeypatch.setattr(search_mod, "SHORT_TRIES", 20)


def _strip():
    """Two unit squares side by side (four triangles), flat: the unit sides are shorter than a
    1.2-long tab, the diagonals are not."""
    verts = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]])
    faces = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    return mesh_from_arrays(verts, faces)


def _split_solution(ctx, mesh):
    """The strip cut into its two squares: the middle side, a short edge, is a seam."""
    from papertemplates.optimize.pieces import Piece
    from papertemplates.optimize.solution import Solution

    c = mesh.vertices[mesh.faces].mean(axis=1)
    pieces = []
    for left in (True, False):
        faces = [f for f in range(mesh.n_faces) if (c[f, 0] < 1.0) == left]
        pts = mesh.vertices[mesh.faces[faces]][:, :, :2]
        pieces.append(Piece.from_points(ctx, faces, pts, [-1, 0]))
    return Solution(ctx, pieces)


def test_the_short_seam_move_folds_the_short_seam_between_two_templates(monkeypatch):
    from papertemplates.optimize.search import score_of

    mesh = _strip()
    ctx = Context(mesh, Sheet(10.0, 10.0), tabs=TabRoom.of(1.2, 0.1, 89.9999))
    assert ctx.n_short == 1 and len(ctx.short_pairs) == 1        # the middle side; the diagonals are long
    sol = _split_solution(ctx, mesh)
    assert (sol.templates, sol.short_seams) == (2, 1)
    s = Search(ctx, seed=5)
    assert "short" in s.moves
    s.best, s.best_score, s.phase = sol, score_of(sol), "search"
    assert sorted(s._short_seam(sol)) == list(ctx.short_pairs[0])
    monkeypatch.setattr(Search, "_pick_move", lambda self: "short")
    assert s._lns()                                               # better: one template, no short seam
    assert (sol.templates, sol.short_seams) == (1, 0)
    assert s.moves["short"] == [1, 1] and s.last_step == ("short", 2)
    # nothing left to fold: the move finds no short seam and regrows as an ordinary move
    assert s._short_seam(sol) is None
    assert not s._lns()
    assert s.moves["grow"][0] == 1 and s.moves["short"] == [1, 1]


def test_the_tab_less_search_has_no_short_seam_move():
    mesh = _strip()
    assert Context(mesh, Sheet(10.0, 10.0)).short_pairs == []
    assert set(Search(Context(mesh, Sheet(10.0, 10.0)), seed=0).moves) == {"merge", "grow"}


def test_the_search_with_short_seams_is_reproducible_at_fixed_steps():
    from papertemplates.config import load_profile
    from papertemplates.fabricate.build import unfolding_sheet
    from papertemplates.fabricate.scale import model_scale, scaled_mesh
    from papertemplates.optimize.search import run_search

    profile = load_profile("a4-print", ["model.height=150mm"])
    mesh = load_mesh(DATA / "bunny-mc1908.obj")
    mm = scaled_mesh(mesh, model_scale(mesh, profile.model, profile.source))
    ctx = Context(mm, unfolding_sheet(profile), tabs=TabRoom.of(3.0, 1.5, 75.0))
    assert len(ctx.short_pairs) > 100
    a, b = (run_search(ctx, seed=4, iterations=120) for _ in range(2))
    assert a.best_record()[1] == b.best_record()[1]
    assert a.moves == b.moves and a.gains == b.gains
    assert a.moves["short"][0] > 0                     # the move ran


def test_the_short_guard_keeps_no_move_that_adds_a_short_seam_for_boundary_alone(monkeypatch):
    """The strip as {upper-left triangle} | {the rest}: the seam is the left square's diagonal
    (long). A regrowth into the two squares cuts the middle side instead: shorter (1 < 1.41) but
    too short for a tab. With the short seam costing nothing (SHORT_WEIGHT 0) that move lowers the
    cost; the guard refuses it all the same, as it refuses nothing that also saves a template."""
    from papertemplates.optimize.pieces import Piece
    from papertemplates.optimize.search import score_of
    from papertemplates.optimize.solution import Solution

    mesh = _strip()
    ctx = Context(mesh, Sheet(10.0, 10.0), tabs=TabRoom.of(1.2, 0.1, 89.9999))
    c = mesh.vertices[mesh.faces].mean(axis=1)

    def piece(faces):
        order = sorted(faces, key=lambda f: c[f, 0])
        pts = mesh.vertices[mesh.faces[order]][:, :, :2]
        return Piece.from_points(ctx, order, pts, [-1] + [0] * (len(order) - 1))

    upper_left = next(f for f in range(4) if c[f, 0] < 1.0 and c[f, 1] > c[f, 0])
    rest = [f for f in range(4) if f != upper_left]
    left = [f for f in range(4) if c[f, 0] < 1.0]
    right = [f for f in range(4) if c[f, 0] > 1.0]
    monkeypatch.setattr(search_mod, "SHORT_WEIGHT", 0.0)
    monkeypatch.setattr(Search, "_pick_move", lambda self: "grow")
    monkeypatch.setattr(search_mod, "grow_region", lambda *a, **k: [piece(left), piece(right)])
    monkeypatch.setattr(search_mod, "_absorb_small", lambda *a, **k: 0)     # keep the two squares

    def one_move(guard: bool):
        monkeypatch.setattr(search_mod, "SHORT_GUARD", guard)
        sol = Solution(ctx, [piece([upper_left]), piece(rest)])
        assert (sol.templates, sol.short_seams) == (2, 0)
        s = Search(ctx, seed=1)
        s.best, s.best_score, s.phase = sol, score_of(sol), "search"
        monkeypatch.setattr(Search, "_take_small", lambda self, sol: sorted(sol.pieces))
        s.moves.pop("short")
        before = score_of(sol).cost
        improved = s._lns()
        return improved, (sol.templates, sol.short_seams), before - score_of(sol).cost

    improved, shape, gain = one_move(False)
    assert improved and shape == (2, 1) and gain == pytest.approx(math.sqrt(2.0) - 1.0)
    improved, shape, gain = one_move(True)
    assert not improved and shape == (2, 0) and gain == 0.0
