"""``papertemplates unfold``: the paper's algorithm, its metrics, the net as JSON."""

from __future__ import annotations

import argparse
import time
from typing import Any

from .common import add_unfold_options


def register(sub) -> None:
    p = sub.add_parser("unfold", help="unfold a mesh into templates and print the paper's metrics",
                       description="Unfold MESH into templates that each fit a WxH sheet (mesh units).")
    p.add_argument("mesh", metavar="MESH", help="triangle mesh: OBJ, STL, PLY, OFF or GLB")
    p.add_argument("--sheet", required=True, metavar="WxH",
                   help="sheet size in mesh units, e.g. 3x2")
    add_unfold_options(p)
    p.add_argument("--json", metavar="NET", help="write the net as JSON to this file")
    p.add_argument("--compare", action="store_true",
                   help="run both strategies from several start triangles and print a table like the paper's")
    p.add_argument("--starts", metavar="K,K,...",
                   help="start triangles for --compare (default: six spread over the mesh)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..atomic import write_atomic
    from ..errors import UnfoldError
    from ..mesh import load_mesh
    from ..unfold import UnfoldOptions, unfold

    from ..unfold.net import Sheet

    args.sheet = Sheet.parse(args.sheet)
    from ..config.profile import MAX_N_ANGLES

    if not 1 <= args.n_angles <= MAX_N_ANGLES:
        raise UnfoldError(f"--n-angles must be between 1 and {MAX_N_ANGLES}, got {args.n_angles}")
    from .progress import Stages

    stages = Stages()
    with stages("load mesh"):
        mesh = load_mesh(args.mesh)
    if args.compare:
        return _compare(mesh, args)
    options = UnfoldOptions(strategy=args.strategy, start=args.start, angles=args.angles, n_angles=args.n_angles)
    t0 = time.perf_counter()
    with stages("unfold"):
        net = unfold(mesh, args.sheet, options)
    dt = time.perf_counter() - t0
    m = net.metrics
    print(f"{mesh.name}: {mesh.n_faces} faces, sheet {args.sheet}, strategy {args.strategy}, "
          f"start {args.start}, angles {args.angles}")
    print(f"  templates        {m.templates}")
    print(f"  sheets           {m.sheets}")
    print(f"  boundary length  {m.boundary_length:.4f}  ({m.seams} seams, {m.folds} folds)")
    if m.open_boundary_length > 0:
        print(f"  open boundary    {m.open_boundary_length:.4f}  (edges with one face, not cut)")
    if net.recovered_seeds:
        print(f"  {net.recovered_seeds} templates seeded from faces the paper's queue would have lost")
    print(f"  time             {dt:.2f} s")
    if args.json:
        from ..unfold.net import FileFaces

        write_atomic(args.json, net.to_json(FileFaces.of(mesh)))
        print(f"  net written to {args.json}")
    return 0


def _compare(mesh, args) -> int:
    from ..errors import UnfoldError
    from ..unfold import UnfoldOptions, unfold

    n = mesh.n_faces
    if args.starts:
        try:
            starts = [int(s) for s in args.starts.split(",") if s.strip()]
        except ValueError:
            raise UnfoldError(f"--starts: expected comma-separated face indices, got {args.starts!r}") from None
    else:
        starts = sorted({(i * n) // 6 for i in range(6)})
    rows = []
    for s in starts:
        row: dict[str | int, Any] = {"start": s}
        for strategy in (1, 2):
            t0 = time.perf_counter()
            net = unfold(mesh, args.sheet, UnfoldOptions(strategy=strategy, start=s, angles=args.angles,
                                                         n_angles=args.n_angles))
            row[strategy] = (net.metrics, time.perf_counter() - t0)
        rows.append(row)
    print(f"{mesh.name}: {n} faces, sheet {args.sheet}, angles {args.angles}, one template per sheet")
    for block in range(0, len(rows), 3):
        part = rows[block:block + 3]
        head = "".join(f"  begin with T{r['start']:<7} " for r in part)
        print()
        print(f"{'':18}{head}")
        print(f"{'':18}" + "".join(f"  {'Str #1':>8} {'Str #2':>8} " for _ in part))
        print(f"{'number of sheets':18}" + "".join(f"  {r[1][0].sheets:>8} {r[2][0].sheets:>8} " for r in part))
        print(f"{'boundary length':18}" + "".join(
            f"  {r[1][0].boundary_length:>8.4g} {r[2][0].boundary_length:>8.4g} " for r in part))
    print()
    for strategy in (1, 2):
        sheets = [r[strategy][0].sheets for r in rows]
        length = [r[strategy][0].boundary_length for r in rows]
        secs = sum(r[strategy][1] for r in rows)
        print(f"strategy {strategy}: {min(sheets)}-{max(sheets)} sheets, boundary {min(length):.4g}-{max(length):.4g}, "
              f"{secs / len(rows):.2f} s per run")
    return 0
