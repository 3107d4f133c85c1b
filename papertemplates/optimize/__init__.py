"""Optimising mode: fewer templates, shorter cuts, fewer pages.

:func:`optimize` searches for a net (see :mod:`.search`: island merging in edge
priority order, growth with weighted priorities, dissolving small templates
into their neighbours, large-neighbourhood search), then packs its templates
several per sheet by their true shapes (:func:`papertemplates.layout.pack_net`).
Every result is checked with :func:`papertemplates.unfold.check.net_problems`.
On meshes up to 20000 faces the search's first construction is the paper's
strategy 1 from face 0 (the same net :func:`papertemplates.unfold.unfold`
gives), and the search only keeps improvements, so the result is never worse
than it by the objective.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, replace

from ..errors import UnfoldError
from ..layout import pack_net
from ..mesh import Mesh
from ..tolerance import TOL
from ..unfold.check import net_problems
from ..unfold.grow import LocalTemplate, UnfoldOptions, check_faces_fit, place_on_sheet, unfold
from ..unfold.metrics import compute_metrics
from ..unfold.net import Net, SearchRecord, Sheet
from .parallel import Outcome, run_parallel, single_outcome
from .pieces import Context, TabRoom
from .solution import arrays_of
from .search import OBJECTIVES, POOL, run_search

__all__ = ["optimize", "optimize_candidates", "Progress", "OBJECTIVES", "TabRoom"]


@dataclass(frozen=True)
class Progress:
    """What a progress callback receives."""

    elapsed_s: float
    iterations: int
    phase: str
    templates: int
    boundary_length: float


def optimize(mesh: Mesh, sheet: Sheet, budget_s: float = 60.0, seed: int = 0, objective: str = "balanced",
             progress=None, stop=None, iterations: int | list[int] | None = None, pack: bool = True,
             gap: float | None = None, workers: int | None = None, tabs: TabRoom | None = None,
             patience: int | None = None) -> Net:
    """Search for a better net of `mesh` on `sheet` within `budget_s` seconds.

    Parameters
    ----------
    budget_s : wall-clock budget for the whole call (search and packing)
    seed : random seed; with ``iterations`` set the result is the same on every run
    objective : 'balanced' (default: boundary length plus 3 mean edge lengths per
      template), 'pages' (search as 'balanced', then pack that net and the paper's two
      strategies from face 0 and keep the fewest pages, then the shortest boundary),
      'templates' (fewest templates, then boundary) or 'boundary'
    progress : callable(Progress), called when the best improves and about once a second
    stop : threading.Event (or anything with ``is_set()``) that ends the search early;
      Ctrl-C does the same and keeps the best
    iterations : run exactly this many search steps, at least 1 (ignores the budget); with
      several workers an int (each runs that many) or a list with one count per worker
    pack : pack several templates per sheet (else one template per sheet, like the paper)
    gap : distance kept between templates on a sheet (default: 1/200 of the shorter side)
    workers : independent searches on that many processes (default: 2 where the machine
      has 2 or more cores, else 1); the result is reproducible for a given seed,
      iteration count and number of workers
    tabs : the smallest glue tab (mesh units) when the net gets tabs: edges too short for
      one fold first and count against the objective, and no template closes a slit that
      leaves no room for one (see :class:`~.pieces.TabRoom`)
    patience : stop a search once this many steps in a row improved nothing (each worker
      on its own; reproducible, since it counts steps)

    Returns
    -------
    Net with ``templates[i].sheet`` set to the packed page and ``metrics.sheets`` the page count;
    ``settings`` records the seed, objective and iterations run.
    """
    return _optimize(mesh, sheet, budget_s, seed, objective, progress, stop, iterations, pack, gap, workers,
                     tabs, patience, keep=1)[0]


def optimize_candidates(mesh: Mesh, sheet: Sheet, budget_s: float = 60.0, seed: int = 0,
                        objective: str = "balanced", progress=None, stop=None,
                        iterations: int | list[int] | None = None, workers: int | None = None,
                        tabs: TabRoom | None = None, patience: int | None = None,
                        keep: int = 2 * POOL) -> tuple[Net, ...]:
    """The search of :func:`optimize`, returning up to `keep` nets instead of one, one template
    per sheet (for a caller that lays out the templates itself, as ``fab`` does after judging
    them by their tabs): each worker's best and the bests it replaced last
    (:meth:`~.search.Search.pool`), best first by the objective. The first is the net
    :func:`optimize` returns with ``pack=False``; the others are the ones that pass
    :func:`~papertemplates.unfold.check.net_problems`."""
    if keep < 1:
        raise UnfoldError(f"keep must be at least 1 net, got {keep}")
    return _optimize(mesh, sheet, budget_s, seed, objective, progress, stop, iterations, False, None, workers,
                     tabs, patience, keep=keep)


def _optimize(mesh: Mesh, sheet: Sheet, budget_s: float, seed: int, objective: str, progress, stop,
              iterations: int | list[int] | None, pack: bool, gap: float | None, workers: int | None,
              tabs: TabRoom | None, patience: int | None, keep: int) -> tuple[Net, ...]:
    """:func:`optimize` returning up to `keep` nets, best first (see :func:`optimize_candidates`)."""
    if objective not in OBJECTIVES:
        raise UnfoldError(f"unknown objective {objective!r}; use one of {', '.join(OBJECTIVES)}")
    t0 = time.perf_counter()
    check_faces_fit(mesh, sheet)
    ctx = Context(mesh, sheet, tabs=tabs)

    if workers is None:
        workers = min(2, os.cpu_count() or 1)
    if workers < 1:
        raise UnfoldError(f"the number of workers must be at least 1, got {workers}")
    if isinstance(iterations, (list, tuple)):
        if len(iterations) != workers:
            raise UnfoldError(f"{len(iterations)} iteration counts given for {workers} workers")
        counts = list(iterations)
    else:
        counts = [] if iterations is None else [iterations]
    if any(c < 1 for c in counts):
        # a search needs one step for its first net
        raise UnfoldError(f"iteration counts must be at least 1, got {iterations}")
    # packing and the final checks grow with the number of templates and faces
    # (packing tries each template against the pages before it: about quadratic)
    per_template = 1.5e-4 if pack else 0.0
    fixed = ((1.0 if pack else 0.0) + 4e-5 * mesh.n_faces + (0.5 if workers > 1 else 0.0)
             + 0.05 * budget_s)                                   # margin for a busy machine
    fixed_per_template = 0.04 if pack else 0.0

    def reserve(search):
        t = search.best_so_far.templates
        return fixed + fixed_per_template * t + per_template * t ** 2

    def report(search, elapsed):
        if progress is not None:
            sc = search.best_so_far
            progress(Progress(time.perf_counter() - t0, search.iterations, search.phase,
                              sc.templates, sc.boundary))

    search_objective = "balanced" if objective == "pages" else objective
    others = []
    if objective == "pages" and pack:
        # the paper's nets compete on pages at the end; their packing needs its share of the budget
        others = [unfold(mesh, sheet, UnfoldOptions(strategy=k, start=0)) for k in (1, 2)]
        fixed += sum(per_template * o.metrics.templates ** 2 + fixed_per_template * o.metrics.templates
                     for o in others)
    budget_left = max(0.0, budget_s - (time.perf_counter() - t0))
    if workers == 1:
        # one worker: one count (a list of one was checked above) or none
        single = counts[0] if counts else None
        outcome = single_outcome(run_search(ctx, seed, search_objective, budget_left, single, report, stop,
                                            reserve=reserve, patience=patience))
    else:
        def report_many(it, phase, templates, boundary):
            if progress is not None:
                progress(Progress(time.perf_counter() - t0, it, phase, templates, boundary))

        outcome = run_parallel(ctx, workers, seed, search_objective, budget_left, iterations, stop, report_many,
                               (fixed, fixed_per_template, per_template), patience=patience)
    steps, interrupted = list(outcome.iterations), outcome.interrupted
    net = _net_from_record(mesh, sheet, arrays_of(outcome.candidates[0][1]))
    chosen = "search"
    if pack:
        packed = pack_net(net, gap=gap)
        if not net_problems(mesh, packed):
            net, problems = packed, []
        else:
            problems = net_problems(mesh, net)
    else:
        problems = net_problems(mesh, net)
    if problems:
        # never hand out a broken net; the paper's strategy is always valid
        net = unfold(mesh, sheet, UnfoldOptions(strategy=1, start=0))
        net = pack_net(net, gap=gap) if pack else net
        chosen = "strategy-1 (search result failed checks: " + problems[0] + ")"
    for strategy, other in zip((1, 2), others):
        other = pack_net(other, gap=gap)
        om, nm = other.metrics, net.metrics
        if (om.sheets, om.boundary_length) < (nm.sheets, nm.boundary_length) and not net_problems(mesh, other):
            net, chosen = other, f"strategy-{strategy} (fewer pages)"
    settings = {
        "mode": "optimize",
        "seed": seed,
        "objective": objective,
        "iterations": steps[0] if workers == 1 else steps,
        "workers": workers,
        "budget_s": budget_s,
        "interrupted": interrupted,
        "chosen": chosen,
        "layout": "packed" if pack else "one-per-sheet",
    }
    cost = None
    if chosen == "search":
        cost = outcome.candidates[0][0].cost                     # the objective's cost of the search's best
        settings["cost"] = cost
    best = Net(net.mesh_name, net.n_faces, net.sheet, net.templates, net.metrics, settings, net.recovered_seeds,
               SearchRecord(cost, interrupted))
    return (best, *_alternatives(mesh, sheet, outcome, keep, settings, interrupted))


def _alternatives(mesh: Mesh, sheet: Sheet, outcome: Outcome, keep: int, settings: dict,
                  interrupted: bool) -> list[Net]:
    """The outcome's other candidates (after the best) as one-template-per-sheet nets, those that
    pass the checks, at most ``keep - 1``."""
    out: list[Net] = []
    for i, (score, pieces) in enumerate(outcome.candidates[1:], start=1):
        if len(out) >= keep - 1:
            break
        net = _net_from_record(mesh, sheet, arrays_of(pieces))
        if not net_problems(mesh, net):
            out.append(replace(net, settings={**settings, "chosen": f"search candidate {i}", "cost": score.cost},
                               search=SearchRecord(score.cost, interrupted)))
    return out


def _net_from_record(mesh: Mesh, sheet: Sheet, arrays) -> Net:
    """A one-template-per-sheet net from recorded pieces (faces, points y-up, parent, rotation)."""
    templates = tuple(
        place_on_sheet(LocalTemplate(faces, points, parent, rotation), sheet, i)
        for i, (faces, points, parent, rotation) in enumerate(arrays)
    )
    metrics = compute_metrics(mesh, sheet, templates, TOL)
    return Net(mesh.name, mesh.n_faces, sheet, templates, metrics, {}, 0)
