"""Issue 9: the optimizer's compactness term (hull waste) is measured right, follows every change
of a net (growth, removal, rollback), and leaves the tab-less optimizer alone."""

from __future__ import annotations

import numpy as np
import pytest

from papertemplates.geometry import convex_hull
from papertemplates.mesh import mesh_from_arrays
from papertemplates.optimize import TabRoom, optimize
from papertemplates.optimize import search as search_mod
from papertemplates.optimize import solution as solution_mod
from papertemplates.optimize.pieces import Context, Piece
from papertemplates.optimize.search import score_of
from papertemplates.optimize.solution import Solution, hull_waste
from papertemplates.unfold import Sheet

ROOM = TabRoom.of(3.0, 1.5, 75.0)


def _flat_mesh(squares):
    """A flat mesh of unit squares (two triangles each) at the given (i, j) cells, z = 0."""
    index: dict[tuple[int, int], int] = {}
    faces = []

    def v(x, y):
        return index.setdefault((x, y), len(index))

    for i, j in squares:
        a, b, c, d = v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)
        faces += [(a, b, c), (a, c, d)]
    verts = np.zeros((len(index), 3))
    for (x, y), k in index.items():
        verts[k, :2] = (x, y)
    return mesh_from_arrays(verts, np.asarray(faces))


def _faces(mesh, cells, upper=None):
    """The mesh's faces inside these unit cells; with `upper` True/False only the triangle above
    (below) each cell's diagonal (0,0)-(1,1)."""
    c = mesh.vertices[mesh.faces].mean(axis=1)[:, :2]
    cell = np.floor(c).astype(int)
    above = (c[:, 1] - cell[:, 1]) > (c[:, 0] - cell[:, 0])
    return [f for f in range(mesh.n_faces) if tuple(cell[f]) in set(cells)
            and (upper is None or bool(above[f]) == upper)]


def _piece(ctx, mesh, faces):
    """A piece of these faces laid flat as they are (the mesh is flat: its unfolding is itself)."""
    pts = mesh.vertices[mesh.faces[faces]][:, :, :2]
    return Piece.from_points(ctx, faces, pts, [-1] + [0] * (len(faces) - 1))


# an L of four unit squares: three in a row, one on top of the first
ROW = [(0, 0), (1, 0), (2, 0)]
L_CELLS = ROW + [(0, 1)]


def _l_context():
    mesh = _flat_mesh(L_CELLS)
    return mesh, Context(mesh, Sheet(10.0, 10.0), tabs=ROOM)


@pytest.fixture
def no_free_hull(monkeypatch):
    monkeypatch.setattr(solution_mod, "HULL_FREE", 0.0)


def test_hull_waste_of_hand_made_pieces(no_free_hull):
    mesh, ctx = _l_context()
    # the L's hull (0,0) (3,0) (3,1) (1,2) (0,2) has area 5, its paper 4: one unit of the 100 of a sheet
    assert hull_waste(_piece(ctx, mesh, _faces(mesh, L_CELLS))) == pytest.approx(0.01, abs=1e-12)
    # the row of three squares and the square alone are convex: no waste
    assert hull_waste(_piece(ctx, mesh, _faces(mesh, ROW))) == pytest.approx(0.0, abs=1e-12)
    assert hull_waste(_piece(ctx, mesh, _faces(mesh, [(0, 1)]))) == pytest.approx(0.0, abs=1e-12)
    # the row with the corner square's lower triangle (0,1) (1,1) (1,2)... its hull (0,0) (3,0)
    # (3,1) (1,2) (0,1) has area 4.5 and its paper 3.5
    faces = _faces(mesh, ROW) + _faces(mesh, [(0, 1)], upper=False)
    pts = mesh.vertices[mesh.faces[faces]][:, :, :2].reshape(-1, 2)
    hull = convex_hull(pts)
    x, y = hull[:, 0], hull[:, 1]
    assert 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) == pytest.approx(4.5)
    assert hull_waste(_piece(ctx, mesh, faces)) == pytest.approx(0.01, abs=1e-12)


def test_a_hull_under_the_free_share_of_a_sheet_costs_nothing():
    # the L's hull is 5, its paper 4; HULL_FREE = 0.25 of a sheet is free beyond the paper
    mesh = _flat_mesh(L_CELLS)
    faces = _faces(mesh, L_CELLS)
    assert solution_mod.HULL_FREE == 0.25
    for side, want in ((10.0, 0.0),                        # free 25 > hull 5: nothing
                       (4.2, (5.0 - 0.25 * 4.2 ** 2) / 4.2 ** 2),   # free 4.41 between paper and hull
                       (3.2, (5.0 - 4.0) / 3.2 ** 2)):       # free 2.56 < paper 4: the hull less the paper
        ctx = Context(mesh, Sheet(side, side), tabs=ROOM)
        assert hull_waste(_piece(ctx, mesh, faces)) == pytest.approx(want, abs=1e-12), side


def test_solution_waste_follows_changes_and_rollback(no_free_hull, monkeypatch):
    monkeypatch.setattr(search_mod, "COMPACT_WEIGHT", 1000.0)     # the score measures it when it counts
    mesh, ctx = _l_context()
    sol = Solution(ctx, [_piece(ctx, mesh, _faces(mesh, L_CELLS))])
    assert sol.hull_waste == pytest.approx(0.01, abs=1e-12)
    assert score_of(sol).waste == pytest.approx(0.01, abs=1e-12)
    base = score_of(sol).cost
    monkeypatch.setattr(search_mod, "COMPACT_WEIGHT", 0.0)
    assert score_of(sol).waste == 0.0
    assert base - score_of(sol).cost == pytest.approx(1000.0 * ctx.mean_len * 0.01, rel=1e-9)
    sol.begin()
    (pid,) = list(sol.pieces)
    sol.remove(pid)
    sol.add(_piece(ctx, mesh, _faces(mesh, ROW)))
    sol.add(_piece(ctx, mesh, _faces(mesh, [(0, 1)])))
    assert sol.hull_waste == pytest.approx(0.0, abs=1e-12)
    sol.rollback()
    assert sol.hull_waste == pytest.approx(0.01, abs=1e-12)
    # growth: the row takes the corner square's lower triangle (the tracker sees its apex (1, 2))
    sol = Solution(ctx, [_piece(ctx, mesh, _faces(mesh, ROW))])
    (pid,) = list(sol.pieces)
    assert sol.hull_waste == pytest.approx(0.0, abs=1e-12)
    sol.begin()
    (g,) = _faces(mesh, [(0, 1)], upper=False)
    j = next(m for m in range(3) if ctx.nb[g][m] in sol.pieces[pid].slot_of)
    joined = sol.pieces[pid].try_join(g, j, ctx.nb[g][j], ctx.nbs[g][j])
    assert joined is not None
    sol.extend(pid, g, joined)
    assert sol.hull_waste == pytest.approx(0.01, abs=1e-12)
    sol.rollback()
    assert sol.hull_waste == pytest.approx(0.0, abs=1e-12)


def test_solution_waste_equals_a_fresh_measure_after_a_search(no_free_hull):
    # after a run of the neighbourhood search (regrowths, absorbs, rollbacks) on a real mesh the
    # incrementally kept sum is the sum measured afresh over the pieces
    from papertemplates.mesh import load_mesh
    from papertemplates.optimize.search import Search
    from pathlib import Path

    mesh = load_mesh(Path(__file__).parent / "data" / "sphere56.obj")
    ctx = Context(mesh, Sheet(3.0, 2.0), tabs=TabRoom.of(0.05, 0.02, 75.0))
    s = Search(ctx, seed=3)
    for _ in range(40):
        s.step()
    sol = s.best
    fresh = sum(hull_waste(p) for p in sol.pieces.values())
    assert sol.hull_waste == pytest.approx(fresh, rel=1e-12, abs=1e-15)
    assert fresh > 0.0


def test_tabless_optimizer_is_untouched_by_the_weight(monkeypatch):
    # the term is in fab's (tab-aware) cost only: `unfold --optimize` nets are the same at any weight
    from papertemplates.mesh import load_mesh
    from pathlib import Path

    mesh = load_mesh(Path(__file__).parent / "data" / "bunny-mc1908.obj")
    sheet = Sheet(0.0681, 0.0454)
    monkeypatch.setattr(search_mod, "COMPACT_WEIGHT", 0.0)
    a = optimize(mesh, sheet, iterations=30, workers=1, pack=False)
    monkeypatch.setattr(search_mod, "COMPACT_WEIGHT", 1000.0)
    b = optimize(mesh, sheet, iterations=30, workers=1, pack=False)
    assert [t.faces.tolist() for t in a.templates] == [t.faces.tolist() for t in b.templates]
