"""``papertemplates optimize``: search for a net with fewer templates, shorter cuts, fewer pages."""

from __future__ import annotations

import argparse
import math
import sys
import time

from .common import sheet_arg


#: a week: the longest search anyone means
MAX_BUDGET = 7 * 86400.0


def register(sub) -> None:
    p = sub.add_parser("optimize", help="search for a better net within a time budget and pack it onto pages",
                       description="Search for a net of MESH with fewer templates and a shorter boundary than "
                                   "the paper's strategies, then pack several templates per WxH sheet. "
                                   "Ctrl-C stops the search and keeps the best net so far.")
    p.add_argument("mesh", metavar="MESH", help="triangle mesh: OBJ, STL, PLY, OFF or GLB")
    p.add_argument("--sheet", type=sheet_arg, required=True, metavar="WxH",
                   help="sheet size in mesh units, e.g. 3x2")
    p.add_argument("--budget", type=float, default=60.0, metavar="SECONDS",
                   help="time budget for search and packing (default 60)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--iterations", metavar="N[,N...]",
                   help="run exactly N search steps per worker instead of a time budget (reproduces a run)")
    p.add_argument("--workers", type=int, metavar="K",
                   help="independent searches on K processes (default: 2 on a machine with 2 or more cores)")
    p.add_argument("--objective", choices=("balanced", "pages", "templates", "boundary"), default="balanced",
                   help="balanced (default): boundary length plus 3 mean edge lengths per template; "
                        "pages: search as balanced, then keep whichever of that net and the paper's two "
                        "strategies packs onto the fewest pages; "
                        "templates: fewest templates first; boundary: shortest boundary first")
    p.add_argument("--one-per-sheet", action="store_true", help="one template per sheet, like the paper")
    p.add_argument("--json", metavar="NET", help="write the net as JSON to this file")
    p.add_argument("--quiet", action="store_true", help="print only the final metrics")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..atomic import write_atomic
    from ..errors import UnfoldError
    from ..mesh import load_mesh
    from ..optimize import optimize

    if not (math.isfinite(args.budget) and 0 < args.budget <= MAX_BUDGET):
        # nan compares false with everything: a budget of nan would never run out
        raise UnfoldError(f"--budget must be a number of seconds between 0 and {MAX_BUDGET:g}, got {args.budget:g}")
    iterations: int | list[int] | None = None
    if args.iterations is not None:
        try:
            counts = [int(x) for x in str(args.iterations).split(",") if x.strip()]
        except ValueError:
            raise UnfoldError(f"--iterations: expected N or N,N,... (steps per worker), "
                              f"got {args.iterations!r}") from None
        if not counts or min(counts) < 1 or max(counts) > 10**9 or len(counts) > 64:
            raise UnfoldError(f"--iterations: 1 to 64 step counts from 1 to 1e9, got {args.iterations}")
        iterations = counts[0] if len(counts) == 1 else counts
        if len(counts) > 1 and args.workers is None:
            args.workers = len(counts)
    if args.workers is not None and not 1 <= args.workers <= 64:
        raise UnfoldError(f"--workers must be between 1 and 64, got {args.workers}")
    from .progress import Stages

    with Stages()("load mesh"):
        mesh = load_mesh(args.mesh)
    print(f"{mesh.name}: {mesh.n_faces} faces, sheet {args.sheet}, objective {args.objective}, "
          f"seed {args.seed}, " + (f"iterations {args.iterations}" if args.iterations else f"budget {args.budget:g} s"))
    last = [None]
    tty = sys.stdout.isatty()

    def progress(p):
        if args.quiet:
            return
        key = (p.templates, round(p.boundary_length, 6))
        if key == last[0] and not tty:
            return
        last[0] = key
        line = (f"  {p.elapsed_s:6.1f} s  {p.phase:7}  step {p.iterations:6d}  best: {p.templates} templates, "
                f"boundary {p.boundary_length:.4f}")
        print(("\r" + line) if tty else line, end="" if tty else "\n", flush=True)

    t0 = time.perf_counter()
    net = optimize(mesh, args.sheet, budget_s=args.budget, seed=args.seed, objective=args.objective,
                   progress=progress, iterations=iterations, pack=not args.one_per_sheet,
                   workers=args.workers)
    dt = time.perf_counter() - t0
    if tty and not args.quiet:
        print()
    m = net.metrics
    s = net.settings
    if s.get("interrupted"):
        print("  interrupted: keeping the best net found so far")
    print(f"  templates        {m.templates}")
    print(f"  pages            {m.sheets}")
    print(f"  boundary length  {m.boundary_length:.4f}  ({m.seams} seams, {m.folds} folds)")
    if m.open_boundary_length > 0:
        print(f"  open boundary    {m.open_boundary_length:.4f}  (edges with one face, not cut)")
    steps = s["iterations"] if isinstance(s["iterations"], list) else [s["iterations"]]
    print(f"  search steps     {sum(steps)}  (--seed {args.seed} --workers {s['workers']} "
          f"--iterations {','.join(str(k) for k in steps)} reproduces it)")
    print(f"  time             {dt:.1f} s")
    if args.json:
        from ..unfold.net import FileFaces

        write_atomic(args.json, net.to_json(FileFaces.of(mesh)))
        print(f"  net written to {args.json}")
    return 0
