"""The optimizing mode: valid nets, reproducible, never worse than the paper's strategy 1."""

import os
import subprocess
import sys
import threading

import pytest

from papertemplates.mesh import load_mesh
from papertemplates.optimize import optimize
from papertemplates.optimize.search import TEMPLATE_WEIGHT
from papertemplates.unfold import Sheet, UnfoldOptions, unfold
from papertemplates.unfold.check import net_problems

DATA = os.path.join(os.path.dirname(__file__), "data")
CASES = {
    "sphere56": ("sphere56.obj", Sheet(3, 2)),
    "bunny": ("bunny-mc1908.obj", Sheet(0.0681, 0.0454)),
    "dino": ("dino-mc5492.obj", Sheet(0.0349, 0.0233)),
}
_meshes = {}


def mesh_of(name):
    if name not in _meshes:
        _meshes[name] = load_mesh(os.path.join(DATA, CASES[name][0]))
    return _meshes[name], CASES[name][1]


@pytest.mark.parametrize("name", ["sphere56", "bunny"])
def test_result_is_valid_packed_and_not_worse_than_strategy_1(name):
    mesh, sheet = mesh_of(name)
    net = optimize(mesh, sheet, iterations=10, seed=1, workers=1)
    assert net_problems(mesh, net) == []
    base = unfold(mesh, sheet, UnfoldOptions(strategy=1, start=0))
    assert net.metrics.templates <= base.metrics.templates
    mean_len = mesh.side_length[mesh.neighbor >= 0].mean()
    cost = lambda m: m.boundary_length + TEMPLATE_WEIGHT * mean_len * m.templates  # noqa: E731
    assert cost(net.metrics) <= cost(base.metrics) + 1e-12
    # pages: the packed sheets, each template on one of them
    assert net.metrics.sheets == len({t.sheet for t in net.templates})
    assert sorted({t.sheet for t in net.templates}) == list(range(net.metrics.sheets))
    assert net.metrics.sheets <= net.metrics.templates


def test_sphere_reaches_three_templates_and_beats_epm_boundary():
    mesh, sheet = mesh_of("sphere56")
    net = optimize(mesh, sheet, iterations=40, workers=1)
    assert net.metrics.templates == 3
    assert net.metrics.boundary_length <= 14.90


def test_dino_far_below_strategy_1():
    mesh, sheet = mesh_of("dino")
    net = optimize(mesh, sheet, iterations=3, workers=1)
    assert net_problems(mesh, net) == []
    base = unfold(mesh, sheet, UnfoldOptions(strategy=1, start=0))
    assert net.metrics.templates < 0.7 * base.metrics.templates
    assert net.metrics.sheets < 0.25 * net.metrics.templates + 10


def test_same_seed_same_net():
    mesh, sheet = mesh_of("bunny")
    a = optimize(mesh, sheet, iterations=4, seed=3, workers=1)
    b = optimize(mesh, sheet, iterations=4, seed=3, workers=1)
    assert a.to_json() == b.to_json()
    mesh, sheet = mesh_of("sphere56")
    a = optimize(mesh, sheet, iterations=60, seed=3, workers=1)
    b = optimize(mesh, sheet, iterations=60, seed=3, workers=1)
    assert a.to_json() == b.to_json()


def test_same_seed_same_net_on_two_workers():
    mesh, sheet = mesh_of("sphere56")
    a = optimize(mesh, sheet, iterations=[30, 20], seed=5, workers=2)
    b = optimize(mesh, sheet, iterations=[30, 20], seed=5, workers=2)
    assert a.to_json() == b.to_json()
    assert a.settings["iterations"] == [30, 20]


def test_stop_event_keeps_a_valid_best():
    mesh, sheet = mesh_of("bunny")
    stop = threading.Event()
    seen = []

    def progress(p):
        seen.append(p)
        if p.iterations >= 5:
            stop.set()

    net = optimize(mesh, sheet, budget_s=600, stop=stop, progress=progress, workers=1)
    assert seen and net.settings["iterations"] < 50
    assert net_problems(mesh, net) == []


def test_one_per_sheet_mode():
    mesh, sheet = mesh_of("sphere56")
    net = optimize(mesh, sheet, iterations=5, pack=False, workers=1)
    assert net.metrics.sheets == net.metrics.templates
    assert net_problems(mesh, net) == []


def test_cli_optimize_writes_a_checkable_net(tmp_path):
    out = tmp_path / "net.json"
    env = dict(os.environ, PYTHONPATH=os.path.dirname(DATA.rstrip("/")).rsplit("/", 1)[0])
    r = subprocess.run([sys.executable, "-m", "papertemplates", "optimize", os.path.join(DATA, "sphere56.obj"),
                        "--sheet", "3x2", "--iterations", "20", "--json", str(out)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "templates" in r.stdout and "pages" in r.stdout
    r = subprocess.run([sys.executable, "-m", "papertemplates", "check", os.path.join(DATA, "sphere56.obj"), str(out)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout + r.stderr


def test_cli_rejects_bad_budget():
    env = dict(os.environ, PYTHONPATH=os.path.dirname(DATA.rstrip("/")).rsplit("/", 1)[0])
    r = subprocess.run([sys.executable, "-m", "papertemplates", "optimize", os.path.join(DATA, "sphere56.obj"),
                        "--sheet", "3x2", "--budget", "-1"], capture_output=True, text=True, env=env)
    assert r.returncode == 1 and "budget" in r.stderr and "Traceback" not in r.stderr


def test_parents_form_a_fold_tree_per_template():
    mesh, sheet = mesh_of("bunny")
    net = optimize(mesh, sheet, iterations=5, seed=2, workers=1, pack=False)
    for t in net.templates:
        assert (t.parent < 0).sum() == 1
        for f, p in zip(t.faces, t.parent):
            if p >= 0:
                assert t.faces[p] in mesh.neighbor[f]
        for i in range(len(t.faces)):           # every chain of parents reaches the root
            seen, j = set(), i
            while j >= 0:
                assert j not in seen
                seen.add(j)
                j = t.parent[j]


def test_zero_iterations_rejected_with_a_message():
    # a search needs one step for its first net; before, 0 crashed with a TypeError (one worker)
    # or a dead worker (two)
    from papertemplates.errors import UnfoldError
    mesh, sheet = mesh_of("sphere56")
    with pytest.raises(UnfoldError, match="at least 1, got 0"):
        optimize(mesh, sheet, iterations=0, workers=1)
    with pytest.raises(UnfoldError, match=r"at least 1, got \[3, 0\]"):
        optimize(mesh, sheet, iterations=[3, 0], workers=2)


def test_search_without_a_step_has_no_record():
    from papertemplates.errors import UnfoldError
    from papertemplates.optimize.pieces import Context
    from papertemplates.optimize.search import run_search
    mesh, sheet = mesh_of("sphere56")
    search = run_search(Context(mesh, sheet), iterations=0)
    with pytest.raises(UnfoldError, match="before its first construction"):
        search.best_record()
    search = run_search(Context(mesh, sheet), iterations=1)
    score, pieces = search.best_record()
    assert score.templates == len(pieces)
    assert sorted(f for p in pieces for f in p[0]) == list(range(mesh.n_faces))


def test_nested_transactions_roll_back_an_absorb():
    # the journal: an inner commit folds into the outer transaction, whose rollback undoes both
    from papertemplates.errors import UnfoldError
    from papertemplates.optimize.merge import kruskal
    from papertemplates.optimize.pieces import Context
    from papertemplates.optimize.solution import Solution
    mesh, sheet = mesh_of("bunny")
    ctx = Context(mesh, sheet)
    sol = Solution(ctx, kruskal(ctx))
    before = (sol.copy_pieces(), list(sol.owner), sol.boundary, sol.templates)
    absorbed = False
    for pid in sorted(sol.pieces, key=lambda p: len(sol.pieces[p])):
        sol.begin()
        sol.begin()
        if sol.absorb(pid):
            sol.commit()
            assert sol.in_transaction and sol.templates == before[3] - 1
            assert pid not in sol.pieces and pid not in sol.owner
            absorbed = True
        else:
            sol.rollback()
        sol.rollback()
        assert not sol.in_transaction
        assert (sol.copy_pieces(), sol.owner, sol.boundary, sol.templates) == before
        if absorbed:
            break
    assert absorbed, "no piece of the bunny net dissolved into its neighbours"
    with pytest.raises(UnfoldError, match="without an open transaction"):
        sol.commit()
