"""Repairs after the tabs are placed: branches split off to open a slit, small templates glued
back onto a neighbour, faces moved across a tab-less seam so it folds, and the tabs placed again
around the templates that changed (fabricate/refine.py, fabricate/build.py)."""

import numpy as np

from papertemplates.config import load_profile
from papertemplates.fabricate import build
from papertemplates.fabricate.refine import Join, leaf_moves, merge_small
from papertemplates.geometry import polygons_apart
from papertemplates.tolerance import TOL
from papertemplates.unfold.net import Sheet, Template


def _flat_grid(nx: int, ny: int):
    """A flat nx x ny grid of unit squares, two triangles each, and each face's corners in the plane."""
    from papertemplates.mesh import mesh_from_arrays
    vs = np.array([(i, j, 0.0) for j in range(ny + 1) for i in range(nx + 1)], float)
    tri = []
    for j in range(ny):
        for i in range(nx):
            a, b, c, d = j * (nx + 1) + i, j * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i
            tri += [(a, b, c), (a, c, d)]
    mesh = mesh_from_arrays(vs, np.array(tri))
    return mesh, mesh.vertices[mesh.faces][:, :, :2].astype(float)


def _template(mesh, pts, faces):
    """A template of `faces` (connected) laid flat as in the plane, its growth tree breadth-first."""

    inside = set(faces)
    order, parent, seen = [faces[0]], [-1], {faces[0]: 0}
    head = 0
    while head < len(order):
        f = order[head]
        for g in mesh.neighbor[f].tolist():
            if g in inside and g not in seen:
                seen[g] = len(order)
                order.append(g)
                parent.append(head)
        head += 1
    assert len(order) == len(faces)
    return Template(np.array(order), pts[order], np.array(parent), 0)


def test_small_templates_join_the_neighbour_they_share_fewest_seams_with():


    mesh, pts = _flat_grid(4, 3)
    # a face whose three sides all have neighbours; two of them go to template A, one to B
    f = next(f for f in range(mesh.n_faces) if (mesh.neighbor[f] >= 0).all()
             and all((mesh.neighbor[g] >= 0).sum() >= 2 for g in mesh.neighbor[f]))
    n0, n1, n2 = mesh.neighbor[f].tolist()
    k_b = 2
    b_faces = [n2] + [g for g in mesh.neighbor[n2].tolist() if g >= 0 and g not in (f, n0, n1)][:1]
    a_faces = [g for g in range(mesh.n_faces) if g != f and g not in b_faces]
    a, b, small = (_template(mesh, pts, x) for x in (a_faces, b_faces, [f]))
    sheet = Sheet(100.0, 100.0)

    out, joins = merge_small(mesh, [a, b, small], sheet, 1, 1e-9)
    # joined to B: on A it would leave the seam between them as a slit inside one template
    assert joins == [Join(f, f, k_b)]
    assert len(out) == 2 and sorted(out[1].faces.tolist()) == sorted(b_faces + [f])

    # that seam refused (it closed a slit or lost a tab): the next seam, onto A
    out, joins = merge_small(mesh, [a, b, small], sheet, 1, 1e-9, refused=frozenset({Join(f, f, k_b)}))
    assert len(joins) == 1 and joins[0].side in (0, 1)
    assert len(out) == 2 and f in out[0].faces.tolist()

    # a template larger than max_faces is tried only when named in `also` (a branch just split off)
    _, joins = merge_small(mesh, [a, small, b], sheet, 0, 1e-9)
    assert joins == []
    _, joins = merge_small(mesh, [a, small, b], sheet, 0, 1e-9, also=frozenset({f}))
    assert [j.seed for j in joins] == [f]


def _leaf_seam(mesh, a: Template, b: Template):
    """(face, side, face, side) of a seam between templates a and b whose face in a is a leaf of
    a's growth tree."""
    in_b = set(b.faces.tolist())
    for p, f in enumerate(a.faces.tolist()):
        if (a.parent == p).any():
            continue
        for k in range(3):
            g = int(mesh.neighbor[f, k])
            if g in in_b:
                return f, k, g, int(mesh.neighbor_side[f, k])
    raise AssertionError("no leaf on the seam")


def test_a_leaf_face_moves_across_its_seam_and_the_seam_folds():
    mesh, pts = _flat_grid(4, 2)
    cols = (mesh.vertices[mesh.faces][:, :, 0].mean(axis=1) // 1).astype(int)
    a = _template(mesh, pts, np.nonzero(cols < 2)[0].tolist())
    b = _template(mesh, pts, np.nonzero(cols >= 2)[0].tolist())
    f, k, g, j = _leaf_seam(mesh, a, b)
    out, moves = leaf_moves(mesh, [a, b], [(f, k, g, j)], Sheet(100.0, 100.0), 1e-9)
    assert [(m.face, m.side, m.onto) for m in moves] == [(f, k, g)]
    assert f not in out[0].faces.tolist() and out[1].faces[-1] == f
    # hung from g across the seam: on a flat grid it lands where it lies in the plane
    assert out[1].faces[out[1].parent[-1]] == g
    assert np.allclose(out[1].points[-1], pts[f])
    # what it left stays one tree: every face reaches the root
    par = out[0].parent.tolist()
    for i in range(len(par)):
        seen = 0
        while par[i] >= 0:
            i, seen = par[i], seen + 1
            assert seen <= len(par)
    assert moves[0].donor in out[0].faces.tolist()
    # refused, or its sides towards the template it leaves too short for a tab: it stays
    _, none = leaf_moves(mesh, [a, b], [(f, k, g, j)], Sheet(100.0, 100.0), 1e-9, refused=frozenset({(f, g)}))
    assert [m.face for m in none] != [f]
    _, none = leaf_moves(mesh, [a, b], [(f, k, g, j)], Sheet(100.0, 100.0), 1e-9, min_seam=5.0)
    assert none == []
    # a move that would not fit the sheet is not made
    _, none = leaf_moves(mesh, [a, b], [(f, k, g, j)], Sheet(2.05, 2.05), 1e-9)
    assert f not in [m.face for m in none]


def _tabs_clear(mm, tabbed, eps) -> None:
    """Every tab clear of the other faces and tabs of its template, and every seam either has one
    tab or is listed tab-less."""
    by_template: dict[int, list] = {}
    for t in tabbed.tabs:
        by_template.setdefault(t.template, []).append(t)
    for ti, tabs in by_template.items():
        faces = tabbed.templates[ti].faces.tolist()
        for n, t in enumerate(tabs):
            poly = t.polygon.tolist()
            for f in faces:
                if f != t.face:
                    assert polygons_apart(poly, tabbed.fp[f].tolist(), eps), (t.seam, f)
            for u in tabs[n + 1:]:
                assert polygons_apart(poly, u.polygon.tolist(), eps), (t.seam, u.seam)
    seams = [t.seam for t in tabbed.tabs]
    assert len(seams) == len(set(seams))
    assert sorted(seams + list(tabbed.tabless)) == list(range(1, len(tabbed.roles.seam_edge) + 1))


def test_tabs_placed_again_only_where_templates_changed():
    from papertemplates.mesh import mesh_from_arrays
    mesh, _ = _flat_grid(6, 2)
    mm = mesh_from_arrays(mesh.vertices * 10.0, mesh.faces)           # 10 mm squares
    pts = mm.vertices[mm.faces][:, :, :2].astype(float)
    cols = (mm.vertices[mm.faces][:, :, 0].mean(axis=1) // 10).astype(int)
    parts = [_template(mm, pts, np.nonzero((cols // 2) == c)[0].tolist()) for c in range(3)]
    profile = load_profile("a4-print")
    sheet, eps = Sheet(180.0, 250.0), 1e-6
    base = build._tab_net(mm, parts, sheet, profile, eps, TOL)
    _tabs_clear(mm, base, eps)
    # nothing changed: every tab kept as it was
    same = build._retab(mm, base, list(parts), sheet, profile, eps, TOL)
    assert [(t.seam, t.face, t.side) for t in same.tabs] == [(t.seam, t.face, t.side) for t in base.tabs]
    # a face moved from the first template to the second: the third keeps its tabs
    f, k, g, j = _leaf_seam(mm, parts[0], parts[1])
    moved, moves = leaf_moves(mm, parts, [(f, k, g, j)], sheet, eps)
    assert moves
    trial = build._retab(mm, base, moved, sheet, profile, eps, TOL)
    _tabs_clear(mm, trial, eps)
    kept = {(t.edge, t.face, t.polygon.tobytes()) for t in base.tabs if t.template == 2}
    assert kept and kept <= {(t.edge, t.face, t.polygon.tobytes()) for t in trial.tabs if t.template == 2}
    assert int(trial.roles.seam_id[mm.face_edges[f, k]]) == 0          # the seam moved across now folds


def test_a_small_branch_moves_with_the_face_on_the_seam():
    from papertemplates.fabricate.refine import MAX_BRANCH, _branch
    mesh, pts = _flat_grid(4, 2)
    cols = (mesh.vertices[mesh.faces][:, :, 0].mean(axis=1) // 1).astype(int)
    a = _template(mesh, pts, np.nonzero(cols < 2)[0].tolist())
    b = _template(mesh, pts, np.nonzero(cols >= 2)[0].tolist())
    in_b = set(b.faces.tolist())
    # a face of a on the seam with faces hanging from it, few enough to move together
    pick = None
    for p, f in enumerate(a.faces.tolist()):
        br = _branch(a.parent, p)
        for k in range(3):
            g = int(mesh.neighbor[f, k])
            if 2 <= len(br) <= MAX_BRANCH and g in in_b:
                pick = (f, k, g, int(mesh.neighbor_side[f, k]), a.faces[br].tolist())
    assert pick is not None
    f, k, g, j, branch = pick
    out, moves = leaf_moves(mesh, [a, b], [(f, k, g, j)], Sheet(100.0, 100.0), 1e-9)
    assert [(m.face, m.onto) for m in moves] == [(f, g)]
    assert not set(branch) & set(out[0].faces.tolist())
    assert out[1].faces[-len(branch):].tolist() == branch
    # flat: the branch lands where it lies in the plane, hung from g, its own links kept
    assert np.allclose(out[1].points[-len(branch):], pts[branch])
    assert out[1].faces[out[1].parent[len(b.faces)]] == g
    assert all(out[1].parent[len(b.faces) + 1:] >= len(b.faces))
