"""The optimizer's search for a fixed amount of CPU time, as `fab` sets it up (issue 9).

    python benchmarks/bench_search_cpu.py [--cpu 20 | --steps N] [--seeds 1,2,3] [--height 200mm]
        [MESH ...] [NAME=VALUE ...]

One worker, the context `fab --profile a4-print --set model.height=H` gives the optimizer (mesh
in mm, sheet less the tab room, the smallest tab). The search runs until it has used `--cpu`
seconds of this process's CPU time (``time.process_time``: a fair measure on a loaded machine,
where the wall clock says more about the other processes), and prints the steps it ran, the
best templates/short seams/cost after 5, 10, 15, 20, ... CPU seconds, and per move (kind,
templates dissolved) the improvements it found, the cost they gained and the CPU the moves took.
``--steps N`` runs exactly N steps instead (the same nets under any load) and prints the best
after a quarter, half, ... of them; NAME=VALUE sets a constant of optimize.search or
optimize.pieces (e.g. SHORT_WEIGHT=3). ``--hash`` (with ``--steps``) also prints a SHA-256 of the
search's pool (faces, coordinates bit for bit, parents, orientation of every piece of every
candidate) and of its log of gains, before the pool is polished (`Search.polish`, whose result is
printed after): a change meant to leave the search's results alone must leave it alone.
Prints numbers, asserts nothing.
"""

from __future__ import annotations

import argparse
import collections
import hashlib
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from papertemplates.config import load_profile  # noqa: E402
from papertemplates.fabricate.build import unfolding_sheet  # noqa: E402
from papertemplates.fabricate.scale import model_scale, scaled_mesh  # noqa: E402
from papertemplates.fabricate.tabs import PULL_BACK, STEEP_SIDES  # noqa: E402
from papertemplates.mesh import load_mesh  # noqa: E402
from papertemplates.optimize import TabRoom  # noqa: E402
from papertemplates.optimize import pieces as pieces_mod  # noqa: E402
from papertemplates.optimize import search as search_mod  # noqa: E402
from papertemplates.optimize.pieces import Context  # noqa: E402
from papertemplates.slivers import remove_slivers  # noqa: E402

DATA = ROOT / "tests" / "data"
MESHES = ["bunny-mc1908.obj", "dino-mc5492.obj"]


def fab_context(path: Path, height: str) -> Context:
    profile = load_profile("a4-print", [f"model.height={height}"])
    mesh = load_mesh(path)
    mm, _ = remove_slivers(scaled_mesh(mesh, model_scale(mesh, profile.model, profile.source)),
                           profile.model.sliver_width)
    t = profile.tabs
    room = TabRoom.of(t.min_length, t.min_width, max(t.angle, STEEP_SIDES[-1]), PULL_BACK)
    return Context(mm, unfolding_sheet(profile), tabs=room)


def run(ctx: Context, seed: int, cpu: float, steps: int | None = None
        ) -> tuple[search_mod.Search, list[str], dict]:
    """The search for `cpu` seconds of CPU, or exactly `steps` steps; (search, best at each mark
    (templates/short seams/cost), CPU per move kind)."""
    search = search_mod.Search(ctx, seed)
    spent: dict = collections.defaultdict(float)
    if steps is None:
        marks = [m for m in (5, 10, 15, 20, 25, 30, 40, 60, 90, 120) if m <= cpu]
    else:
        marks = sorted({max(1, steps * k // 4) for k in (1, 2, 3, 4)})
    seen: list[str] = []
    c0 = time.process_time()
    while True:
        used = time.process_time() - c0
        at = used if steps is None else search.iterations
        while marks and at >= marks[0]:
            sc = search.best_so_far
            seen.append(f"{marks.pop(0)}{'s' if steps is None else ''} {sc.templates}/{sc.short}/{sc.cost:.0f}")
        if (used >= cpu) if steps is None else (search.iterations >= steps):
            break
        t = time.process_time()
        if search.step():
            search.keep_best()
        spent[search.last_step] += time.process_time() - t
    return search, seen, spent


def pool_hash(search: search_mod.Search) -> str:
    """SHA-256 (16 hex digits) of the search's pool and gains, floats by their bits."""
    h = hashlib.sha256()
    for score, pieces in search.pool():
        h.update(repr((score.templates, score.short, score.cost.hex(), score.boundary.hex())).encode())
        for order, tri, parent, rot in pieces:
            h.update(repr((order, parent, float(rot).hex())).encode())
            h.update(repr([tuple(float(v).hex() for v in t) for t in tri]).encode())
    h.update(repr([(i, w, n, float(g).hex()) for i, w, n, g in search.gains]).encode())
    return h.hexdigest()[:16]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("meshes", nargs="*")
    ap.add_argument("--cpu", type=float, default=20.0)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--height", default="200mm")
    ap.add_argument("--steps", type=int, default=None, help="exactly this many steps instead of --cpu")
    ap.add_argument("--hash", action="store_true", help="print a hash of the pool and the gains")
    args = ap.parse_args()
    # NAME=VALUE among the meshes: a constant of optimize.search or optimize.pieces
    constants = [a for a in args.meshes if "=" in a]
    args.meshes = [a for a in args.meshes if "=" not in a]
    for kv in constants:
        name, value = kv.split("=", 1)
        mod = next((m for m in (pieces_mod, search_mod) if hasattr(m, name)), None)
        if mod is None:
            raise SystemExit(f"{name}: no such constant in optimize.pieces or optimize.search")
        kind = type(getattr(mod, name))
        # bool('False') is True: a switch is spelt 0/1 or false/true
        setattr(mod, name, value.lower() in ('1', 'true') if kind is bool else kind(value))
    budget = f"{args.cpu:g} s CPU" if args.steps is None else f"{args.steps} steps"
    print(f"a4-print, model.height={args.height}, one worker, {budget} each {' '.join(constants)}; "
          f"load average {os.getloadavg()[0]:.1f}")
    for name in args.meshes or MESHES:
        path = Path(name) if Path(name).exists() else DATA / name
        ctx = fab_context(path, args.height)
        for seed in (int(s) for s in args.seeds.split(",")):
            c0 = time.process_time()
            search, seen, spent = run(ctx, seed, args.cpu, args.steps)
            at = "CPU " if args.steps is None else f"{time.process_time() - c0:.1f} s CPU; at step "
            print(f"{path.stem} seed {seed}: {search.iterations} steps; best templates/short/cost at {at}"
                  + ", ".join(seen), flush=True)
            if args.hash:
                print(f"    hash {pool_hash(search)}", flush=True)
            c1 = time.process_time()
            moved = search.polish()
            sc = search.best_record()[0]
            print(f"    polished (optimize.search.POLISH): {moved} faces moved in the pool, "
                  f"{time.process_time() - c1:.2f} s CPU; best {sc.templates}/{sc.short}/{sc.cost:.0f}", flush=True)
            found: dict = collections.defaultdict(lambda: [0, 0.0])
            for _, what, size, gain in search.gains:
                if what != "start":
                    found[(what, size)][0] += 1
                    found[(what, size)][1] += gain
            for key in sorted(set(found) | {k for k in spent if k[0] != "start"}):
                n, gain = found[key]
                print(f"    {key[0]:6} {key[1]} templates: {n:3d} improvements, cost {gain:8.0f}, "
                      f"{spent[key]:6.2f} s CPU")


if __name__ == "__main__":
    main()
