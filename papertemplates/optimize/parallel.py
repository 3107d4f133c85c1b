"""Independent searches on several cores; the best one wins.

Worker 0 runs exactly the single-process search for the seed; worker w > 0
runs the search for seed ``seed + 7919 * w`` with its own start plan. Each
worker's result depends only on its seed and the number of steps it ran, and
the winner is chosen by the objective (ties: lowest worker), so a run with
``iterations`` set is reproducible for a given number of workers.
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import queue
import signal
import threading
import time
from dataclasses import dataclass

from ..errors import UnfoldError
from .search import Score, Search, run_search
from .solution import CopiedPiece

SEED_STRIDE = 7919


def worker_seed(seed: int, w: int) -> int:
    return seed + SEED_STRIDE * w


@dataclass(frozen=True)
class Outcome:
    """What the searches found.

    candidates : (Score, :meth:`~.solution.Solution.copy_pieces`) of each net the workers kept
      (:meth:`~.search.Search.pool`), best first by the objective; ties go to the lower worker,
      then to that worker's better net, so ``candidates[0]`` is the winning worker's best
    iterations : steps each worker ran
    interrupted : whether Ctrl-C (or a worker's interruption) ended the run
    """

    candidates: tuple[tuple[Score, list[CopiedPiece]], ...]
    iterations: tuple[int, ...]
    interrupted: bool


def outcome_of(pools: list[list[tuple[Score, list[CopiedPiece]]]], objective: str, iterations: list[int],
               interrupted: bool) -> Outcome:
    """The workers' pools (one list per worker, best first) merged best first."""
    ranked = sorted(((c[0].key(objective), w, i), c) for w, pool in enumerate(pools) for i, c in enumerate(pool))
    return Outcome(tuple(c for _, c in ranked), tuple(iterations), interrupted)


def single_outcome(search: Search) -> Outcome:
    """The :class:`Outcome` of one search run in this process."""
    return outcome_of([search.pool()], search.objective, [search.iterations], search.interrupted)


#: Linux prctl option: a signal the kernel sends this process when its parent dies
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    """A worker must not outlive the command that started it (killed by a timeout, a closed
    terminal): the kernel kills it when its parent dies (Linux), and a watcher thread does the
    same everywhere else, within a second."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        pass

    def watch() -> None:
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(0.5)

    if os.getppid() != parent:          # it died before prctl took effect
        os._exit(1)
    threading.Thread(target=watch, daemon=True, name="parent watcher").start()


def _work(ctx, w, seed, objective, budget_s, iterations, stop, out, reserve_params, parent, patience=None):
    _die_with_parent(parent)

    def progress(search, elapsed):
        sc = search.best_so_far
        try:
            out.put_nowait(("progress", w, search.iterations, search.phase, sc.templates, sc.boundary, sc.cost))
        except queue.Full:
            pass

    def reserve(search):
        fixed, linear, quadratic = reserve_params
        t = search.best_so_far.templates
        return fixed + linear * t + quadratic * t ** 2

    search = run_search(ctx, worker_seed(seed, w), objective, budget_s, iterations, progress, stop,
                        reserve=reserve, worker=w, patience=patience)
    out.put(("done", w, search.pool(), search.iterations, search.interrupted))


def run_parallel(ctx, workers: int, seed: int, objective: str, budget_s: float, iterations, stop,
                 progress, reserve_params=(0.0, 0.0, 0.0), patience: int | None = None):
    """Run `workers` searches; returns their :class:`Outcome`.

    reserve_params : (fixed, per template, per template squared) seconds each worker leaves
      of the budget for the work after the search

    progress : callable(iterations, phase, templates, boundary) with the best over workers
    """
    context = mp.get_context("fork")
    shared_stop = context.Event()
    out = context.Queue(maxsize=1000)
    per_worker = iterations if isinstance(iterations, (list, tuple)) else [iterations] * workers
    parent = os.getpid()
    procs = [context.Process(target=_work, args=(ctx, w, seed, objective, budget_s, per_worker[w], shared_stop,
                                                 out, reserve_params, parent, patience), daemon=True)
             for w in range(workers)]
    interrupted = []
    old = None
    if threading.current_thread() is threading.main_thread():
        def on_sigint(signum, frame):
            interrupted.append(True)
            shared_stop.set()
        old = signal.signal(signal.SIGINT, on_sigint)
    results: dict[int, tuple] = {}
    latest: dict[int, tuple] = {}
    try:
        for p in procs:
            p.start()
        while len(results) < workers:
            if stop is not None and stop.is_set():
                shared_stop.set()
            try:
                msg = out.get(timeout=0.2)
            except queue.Empty:
                if any(not p.is_alive() and p.exitcode not in (0, None) for p in procs) and out.empty():
                    dead = [w for w, p in enumerate(procs) if p.exitcode not in (0, None)]
                    raise UnfoldError(f"search worker {dead[0]} died (exit code {procs[dead[0]].exitcode}); "
                                      "run again with --workers 1 to see why") from None
                continue
            if msg[0] == "progress":
                _, w, it, phase, templates, boundary, cost = msg
                latest[w] = (it, phase, templates, boundary, cost)
                if progress is not None:
                    best = min(latest.values(), key=lambda v: _key(objective, v[2], v[3], v[4]))
                    progress(sum(v[0] for v in latest.values()), best[1], best[2], best[3])
            else:
                _, w, pool, it, intr = msg
                results[w] = (pool, it, intr)
        for p in procs:
            p.join(timeout=5)
    finally:
        if old is not None:
            signal.signal(signal.SIGINT, old)
        for p in procs:
            if p.is_alive():
                p.terminate()
    return outcome_of([results[w][0] for w in range(workers)], objective, [results[w][1] for w in range(workers)],
                      bool(interrupted) or any(results[w][2] for w in range(workers)))


def _key(objective, templates, boundary, cost):
    if objective == "boundary":
        return (boundary, templates)
    if objective == "templates":
        return (templates, boundary)
    return (cost, templates)
