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
