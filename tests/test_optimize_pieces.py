"""Issue 9: the optimizer hands fab several nets and fab keeps the one with the fewest pieces
and tab-less seams once its tabs are placed (search.POOL, optimize_candidates, build._fewest_pieces)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from papertemplates.config import load_profile
from papertemplates.errors import UnfoldError
from papertemplates.fabricate import build
from papertemplates.fabricate.build import fabricate, unfolding_sheet
from papertemplates.fabricate.scale import model_scale, scaled_mesh
from papertemplates.mesh import load_mesh
from papertemplates.optimize import TabRoom, optimize, optimize_candidates
from papertemplates.optimize.parallel import outcome_of
from papertemplates.optimize.pieces import Context, mean_edge_length
from papertemplates.optimize.search import (POOL, SHORT_WEIGHT, TABLESS_WEIGHT, TAB_TEMPLATE_WEIGHT, Score,
                                            run_search, tabbed_cost)
from papertemplates.tolerance import TOL
from papertemplates.unfold import UnfoldOptions, unfold
from papertemplates.unfold.check import net_problems

DATA = Path(__file__).parent / "data"
ROOM = TabRoom.of(3.0, 1.5, 75.0)


def _fab_setup(name: str, height: str = "200mm"):
    profile = load_profile("a4-print", [f"model.height={height}"])
    mesh = load_mesh(DATA / name)
    mm = scaled_mesh(mesh, model_scale(mesh, profile.model, profile.source))
    return profile, mesh, mm, unfolding_sheet(profile)


def _faces(net) -> list[list[int]]:
    return [t.faces.tolist() for t in net.templates]


def test_pool_holds_the_best_and_the_bests_it_replaced_in_order():
    _, _, mm, sheet = _fab_setup("bunny-mc1908.obj")
    search = run_search(Context(mm, sheet, tabs=ROOM), seed=3, iterations=30)
    pool = search.pool()
    assert 2 <= len(pool) <= POOL
    assert pool[0] == search.best_record()
    costs = [score.cost for score, _ in pool]
    assert costs == sorted(costs)
    assert all(b - a > 1e-9 * a for a, b in zip(costs, costs[1:]))      # distinct nets, best first
    for _, pieces in pool:                                              # each a whole net: every face once
        faces = sorted(f for order, _, _, _ in pieces for f in order)
        assert faces == list(range(mm.n_faces))
    again = run_search(Context(mm, sheet, tabs=ROOM), seed=3, iterations=30).pool()
    assert again == pool                                                # reproducible at fixed steps


def test_outcome_merges_the_workers_pools_best_first_ties_to_the_lower_worker():
    def sc(cost):
        return Score(templates=1, boundary=cost, cost=cost)

    pools = [[(sc(5.0), "w0 best"), (sc(7.0), "w0 older")],
             [(sc(4.0), "w1 best"), (sc(5.0), "w1 older"), (sc(9.0), "w1 oldest")]]
    out = outcome_of(pools, "balanced", [10, 12], False)
    assert [p for _, p in out.candidates] == ["w1 best", "w0 best", "w1 older", "w0 older", "w1 oldest"]
    assert out.iterations == (10, 12) and not out.interrupted


def test_candidates_start_with_the_net_optimize_returns_and_all_pass_the_checks():
    _, _, mm, sheet = _fab_setup("bunny-mc1908.obj")
    nets = optimize_candidates(mm, sheet, iterations=30, workers=1, tabs=ROOM, seed=3)
    one = optimize(mm, sheet, iterations=30, workers=1, tabs=ROOM, seed=3, pack=False)
    assert 2 <= len(nets) <= POOL
    assert _faces(nets[0]) == _faces(one)
    for net in nets:
        assert not net_problems(mm, net)
    assert len({tuple(map(tuple, _faces(n))) for n in nets}) == len(nets)   # distinct nets
    with pytest.raises(UnfoldError, match="keep"):
        optimize_candidates(mm, sheet, iterations=1, workers=1, keep=0)


def test_tabbed_cost_counts_pieces_as_the_search_counts_templates_and_every_tabless_seam():
    base = tabbed_cost(100.0, 2.0, 10, 4)
    assert tabbed_cost(100.0, 2.0, 11, 4) - base == pytest.approx(2.0 * TAB_TEMPLATE_WEIGHT)
    assert tabbed_cost(100.0, 2.0, 10, 5) - base == pytest.approx(2.0 * TABLESS_WEIGHT)
    assert TABLESS_WEIGHT >= SHORT_WEIGHT          # the search cost bounds the judged cost from below


def _judged(name: str, steps: int):
    """The candidates fab judges at `steps` fixed steps and the one it keeps."""
    profile, _, mm0, sheet = _fab_setup(name)
    mm, _ = build._clean_mesh(mm0, profile, [])
    t = profile.tabs
    room = TabRoom.of(t.min_length, t.min_width, max(t.angle, build.STEEP_SIDES[-1]), build.PULL_BACK)
    nets = optimize_candidates(mm, sheet, seed=profile.unfold.seed, tabs=room, iterations=steps, workers=1,
                               patience=build.PATIENCE, keep=build.CANDIDATES)
    eps = TOL.length("overlap", max(profile.paper.width, profile.paper.height))
    return nets, build._fewest_pieces(mm, nets, sheet, profile, eps, TOL)


def test_fab_keeps_the_cheapest_judged_candidate_and_skips_only_hopeless_ones():
    """bunny-mc1908 at 200 mm, 60 fixed steps: every judged candidate costs at least its search
    cost (the bound that lets the judge skip the others), the kept one is the cheapest judged."""
    nets, (chosen, tabbed) = _judged("bunny-mc1908.obj", 60)
    judged = chosen.settings["candidate_costs"]
    assert chosen.settings["candidates"] == len(nets) >= 2 and len(judged) == len(nets)
    i = chosen.settings["candidate"]
    assert _faces(chosen) == _faces(nets[i])
    lowest = min(c for c in judged if c is not None)
    assert judged[i] == lowest and judged[0] is not None
    for net, cost in zip(nets, judged):
        # the search's cost travels as a typed record; the JSON's settings say the same
        assert net.search is not None and net.search.cost == net.settings["cost"]
        assert net.search.interrupted is False
        if cost is None:
            assert net.search.cost >= lowest
        else:
            assert cost >= net.search.cost - 5e-4      # candidate_costs are rounded to 3 decimals
    # the winner's tabs come along, so fab does not place them again
    assert [t.faces.tolist() for t in tabbed.templates] == _faces(chosen)


def test_fab_keeps_the_judged_tabs_of_the_winner():
    """The tabs the judge placed on the winning net are the ones fab starts from: re-ordered into
    the build order, every tab is kept as it was (same seam edge, same polygon) and none is added."""
    from papertemplates.fabricate.refine import build_order

    profile, _, mm0, sheet = _fab_setup("bunny-mc1908.obj")
    mm, _ = build._clean_mesh(mm0, profile, [])
    _, (chosen, tabbed) = _judged("bunny-mc1908.obj", 60)
    eps = TOL.length("overlap", max(profile.paper.width, profile.paper.height))
    ordered = build_order(mm, list(chosen.templates))
    assert [t.faces.tolist() for t in ordered] != _faces(chosen)          # the order did change
    kept = build._retab(mm, tabbed, ordered, sheet, profile, eps, TOL)
    assert len(tabbed.tabs) > 0
    assert sorted((t.edge, t.polygon.tobytes()) for t in kept.tabs) == \
        sorted((t.edge, t.polygon.tobytes()) for t in tabbed.tabs)
    def tabless_edges(tt):                 # seam ids follow the template order, edges do not
        return sorted(tt.roles.seam_edge[np.asarray(tt.tabless, np.int64) - 1].tolist())
    assert tabless_edges(kept) == tabless_edges(tabbed)


def test_judge_counts_a_blocked_slit_as_the_piece_its_split_makes():
    """The almost flat cone wrapped whole by the paper's strategy 1: one template whose last
    radial edge is a slit with no room for a tab. The judge counts it as the two pieces the
    fabrication cuts it into."""
    from test_tab_aware import _cone

    profile = load_profile("a4-print", ["model.size=40mm", "labels.vertex=false", "unfold.strategy=1"])
    mesh = _cone()
    mm = scaled_mesh(mesh, model_scale(mesh, profile.model, profile.source))
    sheet = unfolding_sheet(profile)
    net = unfold(mm, sheet, UnfoldOptions(strategy=1))
    assert len(net.templates) == 1
    eps = TOL.length("overlap", max(profile.paper.width, profile.paper.height))
    mean_len = mean_edge_length(mm)
    tabbed, cost = build._judge(mm, list(net.templates), [], sheet, profile, eps, TOL, mean_len)
    cut = float(mm.edge_length[tabbed.roles.seam_edge].sum())
    assert len(tabbed.tabless) == 1                                   # the slit, before any split
    assert cost == pytest.approx(tabbed_cost(cut, mean_len, 2, 0))
    assert len(fabricate(mesh, profile).stats.placements) == 2        # what fabrication makes of it


def test_fab_at_fixed_steps_is_reproducible_and_uses_the_judged_net(monkeypatch):
    monkeypatch.setenv("PAPERTEMPLATES_OPTIMIZE_STEPS", "60")
    profile = load_profile("a4-print", ["model.height=200mm"])
    mesh = load_mesh(DATA / "bunny-mc1908.obj")
    a = fabricate(mesh, profile)
    b = fabricate(mesh, profile)
    fa = [t.faces.tolist() for s in a.fabrication.sheets for t in s.templates]
    fb = [t.faces.tolist() for s in b.fabrication.sheets for t in s.templates]
    assert fa == fb
    assert a.net.settings["candidate"] == b.net.settings["candidate"]
    assert a.net.settings["candidates"] >= 2


def test_strategy_1_and_2_are_not_judged():
    mesh = load_mesh(DATA / "sphere56.obj")
    for k in (1, 2):
        result = fabricate(mesh, load_profile("a4-print", [f"unfold.strategy={k}"]))
        assert "candidate" not in result.net.settings
        assert "mode" not in result.net.settings


def test_fab_says_when_the_search_was_interrupted(monkeypatch):
    """The search's record travels with its net: an interrupted search (Ctrl-C) gives its best
    net to fab, which says so; an uninterrupted one gives no such note."""
    import dataclasses

    import papertemplates.optimize as optimize_mod
    from papertemplates.unfold.net import SearchRecord

    profile, _, mm0, sheet = _fab_setup("sphere56.obj")
    mm, _ = build._clean_mesh(mm0, profile, [])
    real = optimize_mod.optimize_candidates
    for interrupted in (True, False):
        def stopped(*args, **kwargs):
            nets = real(*args, **{**kwargs, "iterations": 5, "workers": 1})
            return tuple(dataclasses.replace(n, search=SearchRecord(n.search.cost, interrupted)) for n in nets)

        monkeypatch.setattr(optimize_mod, "optimize_candidates", stopped)
        notes: list[str] = []
        net, _ = build._unfold(mm, sheet, profile, notes)
        assert net.search is not None and net.search.interrupted is interrupted
        assert any("interrupted (Ctrl-C)" in n for n in notes) is interrupted
