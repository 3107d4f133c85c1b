"""The search: multi-start growth, then dissolving and re-growing neighbourhoods.

1. *Starts*: grow whole nets with the paper's two strategies and with random
   priority weights (:class:`~.pieces.Priority`) from several start triangles;
   keep the best by the objective.
2. *Absorb*: dissolve each small template into its neighbours, face by face,
   when all of its faces fit there.
3. *Large-neighbourhood search*: pick a template and a few of its neighbours,
   dissolve them and grow their faces again with random weights and seeds;
   keep the change when the objective does not get worse (simulated-annealing
   style acceptance of slightly longer boundaries at equal template count), and
   try to absorb the new small templates. With tabs a third move regrows the two
   templates on a seam too short for a tab from that seam (:data:`SHORT_TRIES`, off by
   default); with
   :data:`SHORT_GUARD` (off by default) no move is kept that adds short seams without
   saving a template.

Deterministic for a given seed and number of iterations: the time budget only
decides how many iterations run (recorded in the result), so ``iterations=N``
reproduces a run exactly.
"""

from __future__ import annotations

import math
import random
import signal
import threading
import time
from dataclasses import dataclass

from ..errors import UnfoldError
from .merge import kruskal
from .pieces import Context, Piece, Priority, grow_region
from .repair import fold_short_seams
from .solution import CopiedPiece, Solution, arrays_of

#: 'pages' searches like 'balanced'; :func:`papertemplates.optimize.optimize` then packs
#: the candidates and keeps the one with the fewest pages
OBJECTIVES = ("balanced", "pages", "templates", "boundary")

#: templates of at most this many faces are tried for dissolving after a construction
ABSORB_LIMIT = 30

#: in the neighbourhood search only the regrown templates of at most this many faces are tried
#: for dissolving: larger ones almost never dissolve and a failed try of one costs as much as a
#: whole regrowth (bunny-mc1908 at 200 mm, 300 steps: 201 tries of 100 or more faces, 1
#: dissolved, 20 % of the run's time; dino-mc5492, 150 steps: 71 tries, none)
LNS_ABSORB_LIMIT = 100

#: the work of one move of the neighbourhood search relative to a regrowth: merging rebuilds
#: every face as an island and dissolves more small templates after (bunny-mc1908 at 200 mm,
#: 600 steps: 28 ms of CPU a merging move, 10 ms a growth move); the moves are chosen by
#: improvements per unit of work, not per try (per try, merging held some runs to merging alone
#: and did worse for the same CPU time: see benchmarks/RESULTS.md, "Pieces in the hand")
MOVE_COST = {"merge": 3.0, "grow": 1.0, "short": 1.0}

#: the short-seam move (with tabs) looks at up to this many random short edges for one that is
#: a seam between two templates: it dissolves those two and regrows them from a face of that
#: seam, so the short edge is the first the growth folds (:data:`~.pieces.SHORT_BONUS`); 0: no
#: such move. Off by default: it holds short seams down at fixed steps, but in fab's default run
#: (30 s, two workers, quiet machine, session 11) it cost pieces: dino-mc5492 at 150 mm 124 / 124
#: with it (20) against 110 without, bunny-mc1908 at 200 mm 31 against 28, at 150 mm 36 against 34;
#: only the dinosaur at 200 mm did better with it (119-122 against 124; tab-less 8.5 % against 9 %)
SHORT_TRIES = 0

#: whole-net constructions (random merge weights) of a worker other than worker 0: of six, the
#: fourth to sixth lowered that worker's best in 1 of 6 runs (fab's set-up at 200 mm, bunny-mc1908
#: and dino-mc5492, seeds 1-3), while the same CPU time in the neighbourhood search (0.4 s a
#: construction on the bunny, 0.85 s on the dinosaur) gains several templates
START_OTHERS = 3

#: how many neighbours a move dissolves with its template, drawn uniformly from this tuple:
#: moves of two templates find the most per CPU second, moves of four the least (fab's set-up at
#: 200 mm, 20 s of CPU, per-move log of benchmarks/bench_search_cpu.py: cost gained per CPU second
#: about 400-600 for growth moves of 2, 100-190 of 3, 40-130 of 4 on bunny-mc1908 and
#: dino-mc5492). (1, 1, 1, 2) instead of (1, 1, 2, 2, 3): bunny 27/23/34 templates instead of
#: 32/31/34 for seeds 1-3, dinosaur 147/137/140 instead of 130/163/155
NEIGHBOURS = (1, 1, 1, 2)

#: in the balanced objective one template costs this many mean edge lengths of boundary
TEMPLATE_WEIGHT = 3.0

#: with tabs (inside ``fab``) one template costs this many instead: a template is a piece a
#: person cuts out and glues on, and the tab-aware growth leaves more of them than the
#: tab-blind one (at a fixed number of steps on bunny-mc1908 at 200 mm: 69 templates with 3,
#: 51 with 10, 51 with 25)
TAB_TEMPLATE_WEIGHT = 10.0

#: with tabs, one seam too short for a tab costs this many mean edge lengths (a seam
#: without glue; short seams are also the hardest to glue by hand). The boundary term alone
#: favours cutting short edges, so at 1 a short seam costs about what a long one does. 3 at 1500
#: fixed steps (fab, seeds 1-3; benchmarks/RESULTS.md, "Pieces in the hand", the short-seam
#: weight): at 200 mm the bunny's tab-less seams 23/17/18 -> 13/6/11 for 26/23/34 -> 24/28/35
#: pieces, the dinosaur's 230/216/204 -> 184/197/195 for 137/137/134 -> 146/139/137; but at 150 mm
#: the bunny 30/50/31 -> 36/51/39 pieces, +5 on average: from the 33 of a quiet default run
#: that reaches EPM's 35-36 there. Pieces come first, so it stays 1
SHORT_WEIGHT = 1.0

#: with tabs, the neighbourhood search keeps no move that leaves more seams too short for a tab
#: unless it also leaves fewer templates: the constructions fold nearly every short edge the slit
#: rule lets them, and moves at an equal template count let them drift back as seams. With the
#: short-seam move, at 1500 fixed steps (fab's set-up at 200 mm, benchmarks/RESULTS.md session 11):
#: bunny-mc1908 seeds 1-4 25/26/29/31 templates and 15/9/17/11 short seams, against 26/23/34/36
#: and 27/18/18/16 for the session-10 search; dino-mc5492 seeds 1-2 136/134 and 188/203 against
#: 136/136 and 228/212. Off by default: in fab's default run (30 s, two workers, quiet machine)
#: it changed nothing at 200 mm (bunny 31 / 31 pieces either way, dinosaur 121-122 on, 119 off)
#: but cost the bunny at 150 mm 1-3 pieces (37 and 39 on, 36 and 36 off; EPM makes 35-36)
SHORT_GUARD = False

#: what a seam left without a tab (short or not) costs in :func:`tabbed_cost`, the judge of the
#: finished candidates: as a short seam costs in the search (at least SHORT_WEIGHT, so a net's
#: search cost stays a lower bound of its judged cost). At 3 with the search at 1 the judge traded
#: pieces for tab-less seams the search had not: the dinosaur at 150 mm 126-128 pieces / 27 %
#: tab-less instead of 107 / 30 %, and pieces are the first target
TABLESS_WEIGHT = 1.0

#: with tabs, when a search ends, move single faces across the seams too short for a tab in
#: each net of its pool where that folds them (:func:`~.repair.fold_short_seams`)
POLISH = True

#: with tabs, also polish the net under search every this many steps (0: only when it ends)
POLISH_EVERY = 0

#: nets a search keeps for a later judge (``fab`` places their tabs and keeps the one with the
#: fewest pieces and tab-less seams after fabrication): its best and the two bests it replaced
#: last. Of one worker's last four bests, fab kept another than the best in 2 of 6 runs (bunny and
#: dinosaur at 200 mm, 1000 steps, seeds 0-2), the third both times; eight candidates took 5.6 s
#: wall to judge (bunny, two workers, load 5)
POOL = 3

#: with tabs, one sheet of hull waste (:func:`~.solution.hull_waste`: what templates' convex
#: hulls hold beyond their paper) costs this many mean edge lengths: sprawling templates
#: print on more pages (issue 9). Off by default: at 1000 the bunny at 200 mm went on 6 pages
#: in every run (7/7/7/6 without) for 32-37 pieces (26-37 without), but the sphere at 150 mm
#: on the cutter's sheet (10 steps) took 4 pieces on 4 pages instead of 3 on 3: a template
#: alone on its sheet gains nothing by being compact (benchmarks/RESULTS.md, session 10)
COMPACT_WEIGHT = 0.0


@dataclass(frozen=True)
class Score:
    templates: int
    boundary: float
    #: balanced cost: boundary + mean edge length * (TEMPLATE_WEIGHT * templates + SHORT_WEIGHT * short),
    #: TAB_TEMPLATE_WEIGHT instead of TEMPLATE_WEIGHT with tabs
    cost: float
    #: seams too short to carry a tab (0 without tabs)
    short: int = 0
    #: sheets of hull waste, in the cost with tabs only (0 without tabs or with COMPACT_WEIGHT 0)
    waste: float = 0.0

    def key(self, objective: str):
        if objective == "boundary":
            return (round(self.boundary, 12), self.templates)
        if objective == "templates":
            return (self.templates, round(self.boundary, 12))
        return (round(self.cost, 12), self.templates)


def score_of(sol: Solution) -> Score:
    short = sol.short_seams
    if sol.ctx.tabs is None:
        per_template, waste = TEMPLATE_WEIGHT, 0.0
    else:
        # measured only when it counts: each changed template's hull costs a convex hull
        per_template, waste = TAB_TEMPLATE_WEIGHT, sol.hull_waste if COMPACT_WEIGHT > 0 else 0.0
    return Score(sol.templates, sol.boundary,
                 sol.boundary + sol.ctx.mean_len * (per_template * sol.templates + SHORT_WEIGHT * short
                                                    + COMPACT_WEIGHT * waste), short, waste)


def tabbed_cost(boundary: float, mean_len: float, pieces: int, tabless: int) -> float:
    """The balanced cost with tabs of a net as fabricated: `pieces` templates as cut (after any
    splits) costing as :func:`score_of` counts a template, and `tabless` seams left without a
    tab, :data:`TABLESS_WEIGHT` mean edge lengths each."""
    return boundary + mean_len * (TAB_TEMPLATE_WEIGHT * pieces + TABLESS_WEIGHT * tabless)


def _greedy(ctx: Context, prio: Priority, start: int, rng: random.Random) -> Solution:
    free = bytearray([1]) * ctx.n
    pieces = grow_region(ctx, free, prio, rng, first=start)
    return Solution(ctx, pieces)


def _absorb_small(sol: Solution, objective: str, limit: int | None = None, order=None) -> int:
    """Try to dissolve pieces, smallest first; returns how many were dissolved."""
    pids = order if order is not None else sorted(sol.pieces, key=lambda p: (len(sol.pieces[p]), p))
    if limit is not None:
        pids = [p for p in pids if p in sol.pieces and len(sol.pieces[p]) <= limit]
    gone = 0
    for pid in pids:
        if pid not in sol.pieces:
            continue
        before = score_of(sol)
        sol.begin()
        ok = sol.absorb(pid)
        if ok and (objective == "templates" or (sol.boundary <= before.boundary if objective == "boundary"
                                                 else score_of(sol).cost <= before.cost + 1e-12)):
            sol.commit()
            gone += 1
        else:
            sol.rollback()
    return gone


#: (convex, concave, length, noise): the edge weights of :func:`~.merge.kruskal`, in its order
MergeWeights = tuple[float, float, float, float]


def _random_merge_weights(rng: random.Random) -> MergeWeights:
    """Random (convex, concave, length, noise) for :func:`~.merge.kruskal`."""
    return (rng.uniform(0.2, 1.5), rng.uniform(0.5, 1.5),
            rng.choice((0.0, rng.uniform(0.0, 0.1), rng.uniform(0.0, 0.4))),
            rng.choice((0.0, rng.uniform(0.0, 0.1))))


@dataclass(frozen=True)
class _GrowStart:
    """A whole net grown template by template with `prio` from face `start`."""

    prio: Priority
    start: int


@dataclass(frozen=True)
class _MergeStart:
    """A whole net merged island by island (:func:`~.merge.kruskal`) with these weights."""

    weights: MergeWeights


class Search:
    """State of one optimisation run (see module docstring)."""

    def __init__(self, ctx: Context, seed: int = 0, objective: str = "balanced",
                 starts: list[int] | None = None, worker: int = 0):
        if objective not in OBJECTIVES:
            raise UnfoldError(f"unknown objective {objective!r}; use one of {', '.join(OBJECTIVES)}")
        self.ctx = ctx
        self.objective = objective
        self.rng = random.Random(seed)
        n = ctx.n
        self.starts = starts if starts is not None else sorted({0, *(self.rng.randrange(n) for _ in range(7))})
        self.worker = worker
        self.best: Solution | None = None
        self.best_score: Score | None = None
        self.iterations = 0
        self.phase = "starts"
        self._start_plan = self._plan_starts()
        self.temperature = 0.0
        #: moves of the neighbourhood search: name -> [tries, improvements]; with seams too short
        #: for a tab, also the short-seam move (:data:`SHORT_TRIES`)
        self.moves = {"merge": [0, 0], "grow": [0, 0]}
        if ctx.short_pairs and SHORT_TRIES > 0:
            self.moves["short"] = [0, 0]
        #: each step that lowered the cost of the net under search: (step, what did it, templates
        #: dissolved and regrown, cost gained); what: 'start', 'sweep' (the absorb sweep) or a
        #: move of :attr:`moves`. Which moves pay (see :data:`MOVE_COST`)
        self.gains: list[tuple[int, str, int, float]] = []
        #: best seen: (Score, piece arrays), see :meth:`keep_best`
        self.record: tuple[Score, list[CopiedPiece]] | None = None
        #: the records it replaced, latest (best) first, at most POOL - 1
        self.runners_up: list[tuple[Score, list[CopiedPiece]]] = []
        self.interrupted = False
        self.elapsed = 0.0
        #: what the latest step did, for :attr:`gains`: ('start' | 'sweep' | a move, templates
        #: dissolved and regrown)
        self.last_step: tuple[str, int] = ("start", 0)

    def keep_best(self) -> None:
        """Record the current net when it beats the recorded one."""
        if self.best is None:
            return
        sc = score_of(self.best)
        if self.record is None or sc.key(self.objective) < self.record[0].key(self.objective):
            old = self.record
            # a record beaten by rounding noise only is the same net in all but the float sums
            if old is not None and POOL > 1 and old[0].cost - sc.cost > 1e-9 * abs(sc.cost):
                self.runners_up = [old, *self.runners_up[:POOL - 2]]
            self.record = (sc, self.best.copy_pieces())

    def polish(self) -> int:
        """With tabs, fold seams too short for a tab by moving single faces across them
        (:func:`~.repair.fold_short_seams`) in every net of the pool; the pool is then ordered
        best first again. Returns the faces moved. Deterministic, so a run at fixed steps stays
        reproducible."""
        if self.ctx.tabs is None or self.record is None or self.objective == "boundary" or not POLISH:
            return 0
        moved = 0
        polished = []
        for _, pieces in self.pool():
            sol = Solution(self.ctx, [Piece.from_points(self.ctx, f, p, par) for f, p, par, _ in arrays_of(pieces)])
            moved += fold_short_seams(sol, TAB_TEMPLATE_WEIGHT)
            polished.append((score_of(sol), sol.copy_pieces()))
        # stable: of equal keys the earlier (the better before) stays first
        polished.sort(key=lambda c: c[0].key(self.objective))
        self.record, self.runners_up = polished[0], polished[1:]
        return moved

    def pool(self) -> list[tuple[Score, list[CopiedPiece]]]:
        """The recorded best net and the ones it replaced, best first (at most :data:`POOL`)."""
        return [self.best_record(), *self.runners_up]

    def best_record(self) -> tuple[Score, list[CopiedPiece]]:
        """The recorded best net, (Score, :meth:`Solution.copy_pieces`); set by the first step."""
        if self.record is None:
            raise UnfoldError("the search ended before its first construction: run at least 1 iteration")
        return self.record

    def _current(self) -> Solution:
        """The net the search works on; the first construction sets it, so every later step has one."""
        if self.best is None:
            raise UnfoldError("optimizer bug: a search step ran before the first construction")
        return self.best

    @property
    def best_so_far(self) -> Score | None:
        """The better of the recorded and the current score."""
        cur = score_of(self.best) if self.best is not None else None
        if self.record is None:
            return cur
        if cur is not None and cur.key(self.objective) < self.record[0].key(self.objective):
            return cur
        return self.record[0]

    # --- phase 1 ----------------------------------------------------------------
    def _plan_starts(self) -> list[_GrowStart | _MergeStart]:
        """Whole-net constructions to try first, in order."""
        rng = self.rng
        if self.ctx.n > 20000:
            # one construction already takes seconds on big meshes: start from the best-known weights
            return [_MergeStart((0.5, 1.0, 0.2, 0.0) if self.worker == 0 else (0.5, 1.0, 0.1, 0.02))]
        if self.worker > 0:
            # other workers explore other weights instead of repeating worker 0's constructions
            return [_MergeStart(_random_merge_weights(rng)) for _ in range(START_OTHERS)]
        plan: list[_GrowStart | _MergeStart] = [
            _GrowStart(Priority(1.0, 0.0, 0.0, 0.0, 0.0, "queue"), 0),        # the paper's strategy 1
            _MergeStart((0.5, 1.0, 0.05, 0.0)),                                 # EPM's weights
            _MergeStart((1.0, 1.0, 0.05, 0.05)),
            _MergeStart((0.5, 1.0, 0.2, 0.0))]
        for _ in range(4):
            plan.append(_MergeStart(_random_merge_weights(rng)))
        return plan

    def _consider(self, sol: Solution) -> bool:
        sc = score_of(sol)
        if self.best_score is None or sc.key(self.objective) < self.best_score.key(self.objective):
            self.best, self.best_score = sol, sc
            return True
        return False

    def step(self) -> bool:
        """One unit of work; returns whether the best improved (logged in :attr:`gains`)."""
        before = self.best_score.cost if self.best_score is not None else math.inf
        self.last_step = ("start", 0)
        improved = self._step()
        if improved and self.best_score is not None:
            self.gains.append((self.iterations, *self.last_step, before - self.best_score.cost))
        return improved

    def _step(self) -> bool:
        self.iterations += 1
        if self._start_plan:
            plan = self._start_plan.pop(0)
            sub = random.Random(self.rng.random())
            if isinstance(plan, _GrowStart):
                sol = _greedy(self.ctx, plan.prio, plan.start, sub)
            else:
                sol = Solution(self.ctx, kruskal(self.ctx, *plan.weights, rng=sub))
            # big templates hardly ever dissolve; trying costs time
            _absorb_small(sol, self.objective, limit=ABSORB_LIMIT)
            improved = self._consider(sol)
            if not self._start_plan:
                self.phase = "search"
                best = self._current()
                self.temperature = 0.02 * best.boundary / max(best.templates, 1)
            return improved
        if self.iterations % 50 == 0:
            # neighbours changed since the last sweep: small templates may dissolve now
            self.last_step = ("sweep", 0)
            best = self._current()
            before = score_of(best).key(self.objective)
            _absorb_small(best, self.objective, limit=ABSORB_LIMIT)
            if POLISH_EVERY and self.iterations % POLISH_EVERY == 0 and self.ctx.tabs is not None:
                fold_short_seams(best, TAB_TEMPLATE_WEIGHT)
            self.best_score = score_of(best)
            return self.best_score.key(self.objective) < before
        return self._lns()

    def _pick_move(self) -> str:
        """Adaptive choice: each move in proportion to its (smoothed) rate of improvements per
        unit of work (:data:`MOVE_COST`; a constant, so a run stays reproducible at fixed steps)."""
        rates = {m: (ok + 1.0) / ((tries + 2.0) * MOVE_COST[m]) for m, (tries, ok) in self.moves.items()}
        x = self.rng.random() * sum(rates.values())
        for m, r in rates.items():
            x -= r
            if x <= 0:
                return m
        return m

    # --- phase 3 ----------------------------------------------------------------
    def _take_small(self, sol: Solution) -> list[int]:
        """A small template (the smaller of two random ones: templates are won there) and
        :data:`NEIGHBOURS` of its neighbours."""
        rng = self.rng
        pids = list(sol.pieces)
        pid = pids[rng.randrange(len(pids))]
        other = pids[rng.randrange(len(pids))]
        if len(sol.pieces[other]) < len(sol.pieces[pid]):
            pid = other
        near = sorted(sol.neighbours(pid))
        rng.shuffle(near)
        return [pid] + near[:rng.choice(NEIGHBOURS)]

    def _short_seam(self, sol: Solution) -> tuple[int, int] | None:
        """A random seam too short for a tab between two templates, (face, face across), or None
        when :data:`SHORT_TRIES` random short edges are all folds."""
        pairs, owner, rng = self.ctx.short_pairs, sol.owner, self.rng
        for _ in range(SHORT_TRIES):
            f, g = pairs[rng.randrange(len(pairs))]
            if owner[f] != owner[g]:
                return (f, g) if rng.random() < 0.5 else (g, f)
        return None

    def _lns(self) -> bool:
        sol, rng, ctx = self._current(), self.rng, self.ctx
        # with the short-seam move the move is drawn first: it picks its own templates
        move = self._pick_move() if "short" in self.moves else None
        seam = self._short_seam(sol) if move == "short" else None
        if seam is not None:
            take = [sol.owner[seam[0]], sol.owner[seam[1]]]
        else:
            take = self._take_small(sol)
            if move == "short":
                move = "grow"                 # every short edge drawn folds: an ordinary regrowth
        old = score_of(sol)
        sol.begin()
        region: list[int] = []
        free = bytearray(ctx.n)
        for q in take:
            piece = sol.remove(q)
            region.extend(piece.order)
        for f in region:
            free[f] = 1
        region.sort()
        if move is None:
            move = self._pick_move()
        self.moves[move][0] += 1
        self.last_step = (move, len(take))
        if move == "merge":
            new = kruskal(ctx, *_random_merge_weights(rng), rng=rng, region=region)
        elif move == "short" and seam is not None:
            # grown from one face of the seam, which folds first across its short edge
            new = grow_region(ctx, free, Priority.random(rng), rng, region=region, first=seam[0])
        else:
            prio = Priority.random(rng)
            first = region[rng.randrange(len(region))] if rng.random() < 0.5 else None
            new = grow_region(ctx, free, prio, rng, region=region, first=first)
        added = [sol.add(p) for p in new]
        if len(added) > 1:
            _absorb_small(sol, self.objective, limit=LNS_ABSORB_LIMIT,
                          order=sorted(added, key=lambda p: len(sol.pieces[p])))
        # a neighbour might now take a small piece that the regrowth left
        sc = score_of(sol)
        ko, kn = old.key(self.objective), sc.key(self.objective)
        accept = kn <= ko
        if not accept and self.temperature > 0:
            if self.objective == "balanced":
                accept = rng.random() < math.exp(-(sc.cost - old.cost) / self.temperature)
            elif sc.templates == old.templates and self.objective == "templates":
                accept = rng.random() < math.exp(-(sc.boundary - old.boundary) / self.temperature)
        if accept and SHORT_GUARD and sc.short > old.short and sc.templates >= old.templates:
            accept = False                    # short seams only where they buy a template
        if accept:
            sol.commit()
            self.best_score = sc
            if kn < ko:
                self.moves[move][1] += 1
            return kn < ko
        sol.rollback()
        return False


def run_search(ctx: Context, seed: int = 0, objective: str = "balanced", budget_s: float = 60.0,
               iterations: int | None = None, progress=None, stop=None, starts=None,
               reserve=None, worker: int = 0, patience: int | None = None) -> Search:
    """Run a :class:`Search` until the budget, the iteration count or `stop` ends it.

    progress : callable(search, elapsed_s) called when the best improves and about once a second
    reserve : optional callable(search) -> seconds of the budget to leave for later work
    patience : end the run once this many search steps in a row (after the starts) lowered the
      cost by less than half a mean edge length; counted in steps, so a run stays reproducible
      for its seed
    stop : object with ``is_set()`` (e.g. threading.Event). Ctrl-C (SIGINT) also ends the run,
      after the move in progress, keeping the best; a second Ctrl-C interrupts at once.

    The best net found is in ``search.record``: (Score, :meth:`Solution.copy_pieces`).
    """
    search = Search(ctx, seed, objective, starts, worker)
    last_gain = 0
    gain_cost = math.inf
    t0 = time.perf_counter()
    last = t0
    interrupted: list[bool] = []
    old_handler = None
    if threading.current_thread() is threading.main_thread():
        def on_sigint(signum, frame):
            if interrupted:
                raise KeyboardInterrupt
            interrupted.append(True)
        old_handler = signal.signal(signal.SIGINT, on_sigint)
    try:
        while True:
            if interrupted and search.best is not None:
                break
            if iterations is not None and search.iterations >= iterations:
                break
            now = time.perf_counter()
            if (iterations is None and search.best is not None
                    and now - t0 >= budget_s - (reserve(search) if reserve is not None else 0.0)):
                break
            if stop is not None and stop.is_set() and search.best is not None:
                break
            if (patience is not None and search.phase == "search"
                    and search.iterations - last_gain >= patience):
                break
            improved = search.step()
            now = time.perf_counter()
            if improved:
                search.keep_best()
                cost = search.best_record()[0].cost
                if cost < gain_cost - 0.5 * ctx.mean_len:
                    last_gain, gain_cost = search.iterations, cost
            if progress is not None and (improved or now - last >= 1.0):
                last = now
                progress(search, now - t0)
    finally:
        if old_handler is not None:
            signal.signal(signal.SIGINT, old_handler)
    search.keep_best()
    search.polish()
    search.interrupted = bool(interrupted)
    search.elapsed = time.perf_counter() - t0
    return search
