"""Issue 9, session 12: the search made cheaper with its results unchanged (the separating-axis
kernel on comparisons, the lazy orientation tracker), and the repair that folds seams too
short for a tab by moving faces across them (`optimize/repair.py`, `Search.polish`)."""

from __future__ import annotations

import math
import random
from pathlib import Path

import numpy as np
import pytest

from papertemplates.geometry import convex_apart, tri_axes, triangles_meet, triangles_overlap
from papertemplates.mesh import load_mesh, mesh_from_arrays
from papertemplates.optimize import TabRoom
from papertemplates.optimize import search as search_mod
from papertemplates.optimize.pieces import Context, Piece
from papertemplates.optimize.repair import fold_short_seams, move_face
from papertemplates.optimize.search import TAB_TEMPLATE_WEIGHT, Search
from papertemplates.optimize.solution import Solution, arrays_of
from papertemplates.unfold import Sheet
from papertemplates.unfold.check import net_problems
from papertemplates.unfold.orientations import OrientationTracker, sample_orientations

DATA = Path(__file__).parent / "data"


# --- the kernel: the same answers as before, bit for bit -----------------------------------

def _axes_before(c):
    """tri_axes as it was before session 12 (builtin min/max), the reference."""
    out = []
    for i in (0, 2, 4):
        j = (i + 2) % 6
        nx, ny = c[j + 1] - c[i + 1], c[i] - c[j]
        ln = math.hypot(nx, ny)
        if ln == 0.0:
            continue
        nx /= ln
        ny /= ln
        p0, p1, p2 = c[0] * nx + c[1] * ny, c[2] * nx + c[3] * ny, c[4] * nx + c[5] * ny
        out.append((nx, ny, min(p0, p1, p2), max(p0, p1, p2)))
    return tuple(out)


def _meet_before(p, pa, q, qa, eps):
    """triangles_meet as it was before session 12, the reference."""
    for nx, ny, lo, hi in pa:
        a, b, c = q[0] * nx + q[1] * ny, q[2] * nx + q[3] * ny, q[4] * nx + q[5] * ny
        if min(hi, max(a, b, c)) - max(lo, min(a, b, c)) <= eps:
            return False
    for nx, ny, lo, hi in qa:
        a, b, c = p[0] * nx + p[1] * ny, p[2] * nx + p[3] * ny, p[4] * nx + p[5] * ny
        if min(max(a, b, c), hi) - max(min(a, b, c), lo) <= eps:
            return False
    return True


def _hand_made_pairs(eps: float) -> list[tuple[tuple, tuple]]:
    """Pairs a net meets: sharing an edge, a vertex, apart by just more and just less than
    eps, overlapping by a hair, identical, degenerate (a point, a segment) and large coordinates."""
    a = (0.0, 0.0, 4.0, 0.0, 0.0, 3.0)
    pairs = [
        (a, (4.0, 0.0, 0.0, 0.0, 2.0, -3.0)),              # across the edge 0-1: touching
        (a, (4.0, 0.0, 6.0, 1.0, 5.0, 3.0)),               # one vertex in common
        (a, (0.0, 3.0, 4.0, 0.0, 4.0, 3.0)),               # across the hypotenuse
        (a, (0.0, 3.0 - 2 * eps, 4.0, -2 * eps, 4.0, 3.0)),   # over the hypotenuse by 2 eps
        (a, (0.0, 3.0 - 0.5 * eps, 4.0, -0.5 * eps, 4.0, 3.0)),  # over by half eps: apart
        (a, (0.0, -2 * eps, 4.0, -2 * eps, 2.0, -3.0)),    # under the edge 0-1 by 2 eps: apart
        (a, (0.0, 2 * eps, 4.0, 2 * eps, 2.0, -3.0)),      # over it by 2 eps
        (a, a),                                            # the same triangle
        (a, (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)),               # a point inside
        (a, (0.5, 0.5, 1.0, 1.0, 1.5, 1.5)),               # a segment inside
        (a, (-1.0, 1.0, 5.0, 1.0, 2.0, 1.0)),              # a segment across
        (a, (0.5, 0.5, 1.0, 0.5, 0.5, 1.0)),               # inside
        ((1e6, 1e6, 1e6 + 4, 1e6, 1e6, 1e6 + 3), (1e6 + 4, 1e6, 1e6, 1e6, 1e6 + 2, 1e6 - 3)),
    ]
    return pairs


def _real_triangles(n: int = 600) -> list[tuple]:
    """Faces of a real net (the dinosaur's first merging construction, in mm), each in its
    template's frame: neighbours share edges exactly as the search sees them."""
    from papertemplates.optimize.merge import kruskal
    mesh = load_mesh(DATA / "dino-mc5492.obj")
    mesh = mesh_from_arrays(mesh.vertices * (200.0 / float(np.ptp(mesh.vertices, axis=0).max())), mesh.faces)
    ctx = Context(mesh, Sheet(180.0, 267.0), tabs=TabRoom.of(3.0, 5.0, 75.0))
    out: list[tuple] = []
    for piece in kruskal(ctx):
        out.extend(piece.tri)
        if len(out) >= n:
            break
    return out[:n]


def test_kernel_gives_the_answers_it_gave_before_on_hand_made_pairs():
    eps = 1e-9
    for p, q in _hand_made_pairs(eps):
        for x, y in ((p, q), (q, p)):
            xa, ya = tri_axes(x), tri_axes(y)
            assert xa == _axes_before(x) and ya == _axes_before(y)      # bit for bit
            want = triangles_overlap(x, y, eps)
            assert triangles_meet(x, xa, y, ya, eps) is want
            assert _meet_before(x, xa, y, ya, eps) is want
    got = [triangles_overlap(p, q, eps) for p, q in _hand_made_pairs(eps)]
    # touching, one vertex, across, over by 2 eps, by half, under, over, same, point, segment
    # inside, segment across, inside, far away touching
    assert got == [False, False, False, True, False, False, True, True, False, False, False, True, False]


def test_kernel_agrees_with_the_batched_test_and_the_old_code_on_a_real_net():
    tris = _real_triangles()
    rng = random.Random(5)
    pairs = [(tris[i], tris[j]) for i in range(len(tris)) for j in (i + 1, i + 2, rng.randrange(len(tris)))
             if j < len(tris)]
    # and each moved by a hair across and away, the cases a net's neighbours are
    pairs += [(p, tuple(v + 1e-7 * (k % 2) for k, v in enumerate(q))) for p, q in pairs[:600]]
    eps = 1e-6
    meet = [triangles_meet(p, tri_axes(p), q, tri_axes(q), eps) for p, q in pairs]
    assert meet == [_meet_before(p, _axes_before(p), q, _axes_before(q), eps) for p, q in pairs]
    assert meet == [triangles_overlap(p, q, eps) for p, q in pairs]
    batched = ~convex_apart(np.array([p for p, _ in pairs]).reshape(-1, 3, 2),
                            np.array([q for _, q in pairs]).reshape(-1, 3, 2), eps)
    assert meet == batched.tolist()
    assert 20 < sum(meet) < len(meet) - 100              # both answers were exercised


# --- the lazy orientation tracker ----------------------------------------------------------

def _eager(t: OrientationTracker) -> OrientationTracker:
    """The same tracker with the lazy shortcut off: every point projected at once."""
    t._reach = -math.inf
    return t


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lazy_tracker_answers_as_the_eager_one(seed):
    rng = random.Random(seed)
    thetas = sample_orientations("exact", 20)
    w, h = 20.0, 12.0
    lazy = OrientationTracker(thetas, w, h, True, 1e-9)
    eager = _eager(OrientationTracker(thetas, w, h, True, 1e-9))
    states = []
    fewest = len(thetas)
    x, y = 1e3, -2e3                                 # far from the origin: rounding is larger there
    for step in range(400):
        x += rng.uniform(-1.5, 1.7)
        y += rng.uniform(-1.2, 1.3)
        assert lazy.accepts(x, y) is eager.accepts(x, y), step
        if rng.random() < 0.7 and lazy.accepts(x, y):
            lazy.add(x, y)
            eager.add(x, y)
        assert lazy.feasible == eager.feasible, step
        fewest = min(fewest, len(eager.feasible))
        if rng.random() < 0.05:
            states.append((lazy.state(), eager.state()))
        if states and rng.random() < 0.03:
            # as a rollback does: the latest state, taken since the last restore
            a, b = states.pop()
            lazy.restore(a)
            eager.restore(b)
            states.clear()
    lazy._catch_up()
    assert (lazy.umin, lazy.umax, lazy.vmin, lazy.vmax) == (eager.umin, eager.umax, eager.vmin, eager.vmax)
    assert lazy.best_orientation() == eager.best_orientation()
    assert fewest < len(thetas)                      # some orientations were dropped


def test_lazy_tracker_defers_only_while_nothing_can_fail():
    t = OrientationTracker(sample_orientations("exact", 20), 10.0, 6.0, True, 0.0)
    for p in ((0.0, 0.0), (3.0, 0.0), (0.0, 3.0)):
        t.add(*p)
    assert t._done == 0                              # diagonal 4.2 < 6: nothing projected yet
    t.add(5.0, 0.0)                                  # diagonal 5.8 < 6 (with the margin)
    assert t._done == 0
    t.add(7.0, 0.0)                                  # 7.6 > 6: projected now, all of them
    assert t._done == 5 and len(t.feasible) < 40
    assert not t.accepts(0.0, 11.0)                  # 11 across both ways: no orientation holds it


# --- fixed steps stay reproducible ---------------------------------------------------------

def _sphere_search(seed: int, steps: int) -> Search:
    mesh = load_mesh(DATA / "sphere56.obj")
    s = Search(Context(mesh, Sheet(3.0, 2.0), tabs=TabRoom.of(0.3, 0.05, 75.0)), seed=seed)
    while s.iterations < steps:
        if s.step():
            s.keep_best()
    return s


def test_fixed_steps_give_the_same_pool_before_and_after_polish():
    a, b = _sphere_search(4, 40), _sphere_search(4, 40)
    assert a.pool() == b.pool() and a.gains == b.gains
    a.polish()
    b.polish()
    assert a.pool() == b.pool()


# --- the repair ----------------------------------------------------------------------------

def _fan_mesh():
    """A flat fan of six triangles round the origin, one spoke 0.2 long (shorter than a tab of
    1.0), the others 2.0; faces 0..5 counter-clockwise."""
    n = 6
    verts = [[0.0, 0.0, 0.0]]
    for i in range(n):
        r = 0.2 if i == 2 else 2.0
        verts.append([r * math.cos(2 * math.pi * i / n), r * math.sin(2 * math.pi * i / n), 0.0])
    faces = [[0, 1 + i, 1 + (i + 1) % n] for i in range(n)]
    return mesh_from_arrays(np.array(verts), np.array(faces))


def _pieces_of(ctx, groups):
    """Pieces grown face by face across the groups' folds (each group a path of faces)."""
    out = []
    for faces in groups:
        p = Piece.seeded(ctx, faces[0])
        for g in faces[1:]:
            f = next(f for f in p.order if g in ctx.nb[f])
            j = ctx.nb[g].index(f)
            got = p.try_join(g, j, f, ctx.nbs[g][j])
            assert got is not None
            p.add(g, got[0], got[1], got[2], got[3])
        out.append(p)
    return out


def test_repair_folds_a_short_seam_by_moving_the_face_across():
    mesh = _fan_mesh()
    ctx = Context(mesh, Sheet(10.0, 10.0), tabs=TabRoom.of(1.0, 0.3, 75.0))
    # the short spoke (vertex 3) is between faces 1 and 2; cut it, and the spoke between 4 and 5
    sol = Solution(ctx, _pieces_of(ctx, [[0, 1], [2, 3, 4], [5]]))
    assert sol.templates == 3 and sol.short_seams == 1
    moved = fold_short_seams(sol, TAB_TEMPLATE_WEIGHT)
    assert moved >= 1
    assert sol.short_seams == 0                        # the short spoke folds now
    assert sol.templates <= 3
    owner = sol.owner
    assert owner[1] == owner[2]
    net = Solution(ctx, [Piece.from_points(ctx, f, p, par) for f, p, par, _ in arrays_of(sol.copy_pieces())])
    assert net.short_seams == sol.short_seams and net.templates == sol.templates
    assert abs(net.boundary - sol.boundary) < 1e-9   # the bookkeeping is the rebuilt net's


def test_repair_move_keeps_the_largest_part_and_rolls_back_what_does_not_fit():
    mesh = _fan_mesh()
    ctx = Context(mesh, Sheet(10.0, 10.0), tabs=TabRoom.of(1.0, 0.3, 75.0))
    sol = Solution(ctx, _pieces_of(ctx, [[0, 1], [2, 3, 4, 5]]))
    before = (sol.templates, sol.short_seams, sol.boundary, list(sol.owner))
    # face 2 is the root of 2-3-4-5: it leaves, 3-4-5 (still joined by folds) stay together
    sol.begin()
    assert move_face(sol, 2, 1)
    assert sol.templates == 2 and sol.short_seams == 0
    assert sol.owner[2] == sol.owner[1] == sol.owner[0]
    assert sol.owner[3] == sol.owner[4] == sol.owner[5] != sol.owner[2]
    rest = sol.pieces[sol.owner[3]]
    assert sorted(rest.order) == [3, 4, 5] and rest.parent.count(-1) == 1
    sol.rollback()
    assert (sol.templates, sol.short_seams, sol.boundary, list(sol.owner)) == before


def test_polish_leaves_valid_nets_with_no_more_short_seams_or_templates():
    """On the dinosaur in mm (fab's set-up at 200 mm, sheet less tab room), after 30 steps."""
    from papertemplates.optimize import _net_from_record  # the net the optimizer returns
    mesh = load_mesh(DATA / "dino-mc5492.obj")
    mesh = mesh_from_arrays(mesh.vertices * (200.0 / float(np.ptp(mesh.vertices, axis=0).max())), mesh.faces)
    sheet = Sheet(180.0, 267.0)
    ctx = Context(mesh, sheet, tabs=TabRoom.of(3.0, 5.0, 75.0))
    s = Search(ctx, seed=1)
    while s.iterations < 30:
        if s.step():
            s.keep_best()
    before = [c[0] for c in s.pool()]
    moved = s.polish()
    after = [c[0] for c in s.pool()]
    assert moved > 0
    assert min(a.short for a in after) < min(b.short for b in before)
    assert sorted(a.templates for a in after) <= sorted(b.templates for b in before)
    for _, pieces in s.pool():
        assert net_problems(mesh, _net_from_record(mesh, sheet, arrays_of(pieces))) == []


def test_polish_is_off_without_tabs_and_with_the_switch(monkeypatch):
    mesh = load_mesh(DATA / "sphere56.obj")
    s = Search(Context(mesh, Sheet(3.0, 2.0)), seed=1)
    for _ in range(10):
        s.step()
    s.keep_best()
    assert s.polish() == 0
    s = _sphere_search(1, 10)
    monkeypatch.setattr(search_mod, "POLISH", False)
    pool = s.pool()
    assert s.polish() == 0 and s.pool() == pool
