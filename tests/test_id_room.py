"""Seam ids on simplified models: seams whose faces have no room for the id fold first in the search
(:attr:`papertemplates.optimize.TabRoom.fold_first`, :func:`papertemplates.fabricate.fit.no_id_room_edges`),
tabs fitted to their partner face to hold the id (:func:`papertemplates.fabricate.tabs._id_shapes`), and
tabs moved across a seam where the face across cannot hold its ids
(:func:`papertemplates.fabricate.tabs.ids_off_crowded_faces`)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from papertemplates.config import load_profile
from papertemplates.fabricate.fit import id_room, no_id_room_edges
from papertemplates.fabricate.tabs import _box_fits, _id_shapes, _under_partner, candidate_shapes
from papertemplates.mesh import mesh_from_arrays
from papertemplates.optimize import TabRoom
from papertemplates.optimize.pieces import Context
from papertemplates.unfold.net import Sheet

DATA = Path(__file__).parent / "data"


def _strip() -> object:
    """Four faces in a row, mm: three roomy triangles and a thin one (incircle 0.5 mm)."""
    v = np.array([[0, 0, 0], [30, 0, 0], [15, 25, 0], [45, 25, 0], [45.5, 23.8, 0], [30, -25, 0]], float)
    f = np.array([[0, 1, 2], [1, 3, 2], [1, 4, 3], [0, 5, 1]])
    return mesh_from_arrays(v, f, "strip")


def test_faces_without_room_for_an_id_are_found_and_their_edges_fold_first():
    mesh = _strip()
    cfg = load_profile("a4-print").labels
    room = id_room(mesh, cfg)
    tri = mesh.vertices[mesh.faces]
    a = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    inr = a / np.linalg.norm(np.roll(tri, -1, axis=1) - tri, axis=2).sum(1)
    assert room[inr > 5].all()                           # roomy faces hold an id beside any side
    thin = int(np.argmin(inr))
    assert not room[thin].all()                          # the thin one not beside every side
    edges = no_id_room_edges(mesh, cfg)
    bad = {int(mesh.face_edges[thin, k]) for k in range(3) if not room[thin, k] and mesh.neighbor[thin, k] >= 0}
    assert bad and bad <= edges
    # the search treats them as edges too short for a tab: they fold first and count when cut
    tabs = TabRoom.of(3.0, 1.5, 75.0)
    plain = Context(mesh, Sheet(200.0, 200.0), tabs=tabs)
    ctx = Context(mesh, Sheet(200.0, 200.0), tabs=replace(tabs, fold_first=edges))
    assert ctx.n_short == plain.n_short + len(edges - {e for e in range(len(mesh.edges))
                                                           if mesh.edge_length[e] < tabs.min_length})
    for e in edges:
        f, k = np.argwhere(mesh.face_edges == e)[0]
        assert ctx.short[f][k] and not plain.short[f][k]
        g = int(mesh.neighbor[f, k])
        assert (min(f, g), max(f, g)) in ctx.short_pairs


def test_tabs_fitted_to_a_sharp_and_a_blunt_partner_corner_hold_an_id_no_listed_tab_holds():
    cfg = load_profile("a4-print")
    tabs, margin = cfg.tabs, cfg.labels.margin
    length, box = 8.9, (4.65, 2.0)
    # the partner's corners: 102 degrees at the start, 45 at the end
    under = tuple(x for d in (102.0, 45.0) for x in (math.sin(math.radians(d)), math.cos(math.radians(d))))
    listed = [s for _, s in candidate_shapes(length, tabs)]
    assert not any(_box_fits(s, length, box, margin) and _under_partner(s, under, length) for s in listed)
    fitted = _id_shapes(length, under, box, margin, tabs)
    assert fitted
    for w, s0, s1, r0, r1 in fitted:
        assert tabs.min_width <= w <= tabs.width + 1e-9
        assert length - s0 - s1 - r0 - r1 >= 0.2 * length - 1e-9       # no needle tab
    assert any(_box_fits(s, length, box, margin) and _under_partner(s, under, length) for s in fitted)
    # below the profile's minimum length no tab at all
    assert _id_shapes(tabs.min_length * 0.9, under, box, margin, tabs) == []
