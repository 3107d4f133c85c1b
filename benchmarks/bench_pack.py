"""Packing alone (issue 9): pages and seconds of `layout.pack` on outlines captured from `fab`.

    python benchmarks/bench_pack.py capture [--profile a4-print] MESH HEIGHT OUT.npz [KEY=VALUE ...]
    python benchmarks/bench_pack.py [--code DIR] OUTLINES.npz ...
    python benchmarks/bench_pack.py weight W[:FREE] [--profile a4-print] MESH HEIGHT OUT.npz [KEY=VALUE ...]
    python benchmarks/bench_pack.py split [--profile a4-print] MESH HEIGHT [KEY=VALUE ...]

`capture` runs the fabrication (profile a4-print or --profile, model.height=HEIGHT, more profile keys as
KEY=VALUE; PAPERTEMPLATES_OPTIMIZE_STEPS=N for a fixed optimizer run) and saves what the
layout step gets: each template's footprint (faces and tabs, paper mm), the printable area,
the gap and the origin. The second form packs saved outlines and prints the pages, the
seconds `pack` took, the share of a sheet the outlines' area makes and each sheet's fill
(true areas); it checks every placement with shapely on the real outlines (inside the area,
no two closer than the gap) and fails loudly if one is wrong. ``--code DIR`` imports
`papertemplates` from DIR instead (e.g. an older commit: ``git archive COMMIT papertemplates
| tar -x -C DIR``), for before/after numbers. `weight W` is `capture` with the optimizer's
compactness weight (``optimize.search.COMPACT_WEIGHT``) set to W (and
``optimize.solution.HULL_FREE`` to FREE when given), and prints the optimizer's
templates, the pieces, fab's pages, the outlines' area and convex hulls in sheets and the
seconds packing took. `split` runs the fabrication once with the split for pages off
(``layout.page_splits=0``) and once as the profile says, on the same unfolded net (the
optimizer runs once: PAPERTEMPLATES_OPTIMIZE_STEPS=N for a fixed one), and prints pieces,
sheets and the CPU seconds of the packing and of the split step for both, and the templates'
area in sheets. Prints numbers, asserts nothing else.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def load_outlines(path) -> tuple[list[np.ndarray], float, float, float, tuple[float, float]]:
    """(footprints [(n_i, 2) float64], width, height, gap, origin) saved by `capture`."""
    with np.load(path) as d:
        shapes = [np.asarray(d[f"s{i}"], dtype=np.float64) for i in range(int(d["n"]))]
        return shapes, float(d["width"]), float(d["height"]), float(d["gap"]), (float(d["origin"][0]),
                                                                                float(d["origin"][1]))


def save_outlines(path, shapes, width, height, gap, origin) -> None:
    np.savez_compressed(path, n=len(shapes), width=width, height=height, gap=gap, origin=np.asarray(origin),
                        **{f"s{i}": np.asarray(s, dtype=np.float64) for i, s in enumerate(shapes)})


def placement_problems(shapes, placed, width, height, gap, origin) -> tuple[list[str], dict]:
    """What is wrong with a packing, checked on the true outlines; and the polygons per sheet."""
    import shapely

    problems, by_sheet = [], {}
    for i, (p, s) in enumerate(zip(placed, shapes)):
        q = p.apply(s)
        if (q[:, 0].min() < origin[0] - 1e-9 or q[:, 0].max() > origin[0] + width + 1e-9
                or q[:, 1].min() < origin[1] - 1e-9 or q[:, 1].max() > origin[1] + height + 1e-9):
            problems.append(f"shape {i} leaves the area")
        by_sheet.setdefault(p.sheet, []).append((i, shapely.make_valid(shapely.Polygon(q))))
    for group in by_sheet.values():
        for a in range(len(group)):
            for b in range(a + 1, len(group)):
                d = group[a][1].distance(group[b][1])
                if d < gap * (1 - 1e-6):
                    problems.append(f"shapes {group[a][0]} and {group[b][0]} are {d:.3f} apart (gap {gap})")
    return problems, by_sheet


def capture(mesh_path: str, height: str, out: str, keys: list[str], profile_name: str = "a4-print",
            weight: str | None = None) -> None:
    sys.path.insert(0, str(ROOT))
    import shapely

    from papertemplates.config import load_profile
    from papertemplates.fabricate import build
    from papertemplates.mesh import load_mesh
    from papertemplates.optimize import search, solution

    if weight is not None:
        w, _, free = weight.partition(":")
        search.COMPACT_WEIGHT = float(w)
        if free:
            solution.HULL_FREE = float(free)
    profile = load_profile(profile_name, [f"model.height={height}", *keys])
    seen = {}
    real = build.pack

    def spy(shapes, width, height, **kw):
        seen.update(shapes=[np.asarray(s, dtype=np.float64) for s in shapes], width=width, height=height, kw=kw)
        c = time.process_time()
        got = real(shapes, width, height, **kw)
        seen["cpu"] = time.process_time() - c
        return got

    build.pack = spy
    try:
        result = build.fabricate(load_mesh(mesh_path), profile)
    finally:
        build.pack = real
    kw = seen["kw"]
    save_outlines(out, seen["shapes"], seen["width"], seen["height"], kw["gap"], kw["origin"])
    sheet = seen["width"] * seen["height"]
    polys = [shapely.make_valid(shapely.Polygon(s)) for s in seen["shapes"]]
    stats = result.fabrication.stats
    print(f"{out}: compactness weight {search.COMPACT_WEIGHT:g} (hull free {solution.HULL_FREE:g}), "
          f"{stats.unfolded_templates} templates unfolded, "
          f"{len(seen['shapes'])} pieces, {len(result.fabrication.sheets)} sheets in fab; area "
          f"{sum(p.area for p in polys) / sheet:.2f}, hulls {sum(p.convex_hull.area for p in polys) / sheet:.2f} "
          f"sheets; packing {seen['cpu']:.2f} s CPU")


def measure(paths: list[str], code: str | None) -> None:
    sys.path.insert(0, str(Path(code).resolve()) if code else str(ROOT))
    import shapely

    from papertemplates.layout import pack

    print(f"papertemplates from {Path(sys.modules['papertemplates.layout'].__file__).parent.parent}")
    for path in paths:
        shapes, w, h, gap, origin = load_outlines(path)
        t, c = time.perf_counter(), time.process_time()
        placed = pack(shapes, w, h, gap=gap, origin=origin)
        dt, dc = time.perf_counter() - t, time.process_time() - c
        problems, by_sheet = placement_problems(shapes, placed, w, h, gap, origin)
        if problems:
            raise SystemExit(f"{path}: {len(problems)} bad placements, e.g. {problems[0]}")
        area = sum(shapely.make_valid(shapely.Polygon(s)).area for s in shapes) / (w * h)
        fills = [sum(g.area for _, g in by_sheet[k]) / (w * h) for k in sorted(by_sheet)]
        print(f"{os.path.basename(path)}: {len(shapes)} outlines, {len(by_sheet)} pages, {dt:.2f} s ({dc:.2f} s CPU), "
              f"area {area:.2f} sheets, fill per sheet {' '.join(f'{100 * f:.0f}%' for f in fills)}")


def _capture_args(prog: str, argv: list[str]) -> argparse.Namespace:
    """The arguments of the capture commands: mesh, height, output file, profile keys."""
    ap = argparse.ArgumentParser(prog=prog)
    ap.add_argument("mesh")
    ap.add_argument("height")
    ap.add_argument("out")
    ap.add_argument("keys", nargs="*")
    ap.add_argument("--profile", default="a4-print")
    return ap.parse_args(argv)


def split(mesh_path: str, height: str, keys: list[str], profile_name: str = "a4-print") -> None:
    """Pieces and sheets without and with the split for pages, on one unfolded net."""
    sys.path.insert(0, str(ROOT))
    from dataclasses import replace

    from papertemplates.config import load_profile
    from papertemplates.fabricate import build
    from papertemplates.fabricate.pagesplit import _area, _shape
    from papertemplates.mesh import load_mesh

    profile = load_profile(profile_name, [f"model.height={height}", *keys])
    mesh = load_mesh(mesh_path)
    real_unfold, real_split, real_pack = build._unfold, build._split_for_pages, build.pack
    net: list = []
    cpu: dict[str, float] = {}

    def unfold_once(*a, **k):
        if not net:
            c = time.process_time()
            net.append(real_unfold(*a, **k))
            cpu["unfold"] = time.process_time() - c
        return net[0]

    def timed(name, fn):
        def run(*a, **k):
            c = time.process_time()
            got = fn(*a, **k)
            cpu[name] = time.process_time() - c
            if name == "split":
                x0, y0, x1, y1 = a[2].printable
                cpu["area"] = sum(_area(_shape(o)) for o in got[1]) / ((x1 - x0) * (y1 - y0))
            return got
        return run

    build._unfold, build._split_for_pages = unfold_once, timed("split", real_split)
    build.pack = timed("pack", real_pack)
    try:
        for label, p in (("off", replace(profile, layout=replace(profile.layout, page_splits=0))), ("on", profile)):
            c = time.process_time()
            result = build.fabricate(mesh, p)
            total = time.process_time() - c
            print(f"{Path(mesh_path).stem} {height} page_splits={p.layout.page_splits} ({label}): "
                  f"{len(result.net.templates)} pieces, {len(result.fabrication.sheets)} sheets, "
                  f"{result.stats.page_split_templates} split for pages, area {cpu['area']:.2f} sheets, "
                  f"{len(result.fabrication.tabless)} tab-less; CPU s: pack {cpu['pack']:.2f}, split "
                  f"{cpu['split']:.2f}, fab {total:.1f} (unfold {cpu['unfold']:.1f} once)", flush=True)
    finally:
        build._unfold, build._split_for_pages, build.pack = real_unfold, real_split, real_pack


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "split":
        ap = argparse.ArgumentParser(prog="bench_pack.py split")
        ap.add_argument("mesh")
        ap.add_argument("height")
        ap.add_argument("keys", nargs="*")
        ap.add_argument("--profile", default="a4-print")
        a = ap.parse_args(sys.argv[2:])
        split(a.mesh, a.height, a.keys, a.profile)
        return
    if len(sys.argv) > 1 and sys.argv[1] == "capture":
        a = _capture_args("bench_pack.py capture", sys.argv[2:])
        capture(a.mesh, a.height, a.out, a.keys, a.profile)
        return
    if len(sys.argv) > 2 and sys.argv[1] == "weight":
        a = _capture_args("bench_pack.py weight W", sys.argv[3:])
        capture(a.mesh, a.height, a.out, a.keys, a.profile, weight=sys.argv[2])
        return
    ap = argparse.ArgumentParser(prog="bench_pack.py")
    ap.add_argument("--code", help="import papertemplates from this folder instead")
    ap.add_argument("outlines", nargs="+")
    a = ap.parse_args()
    measure(a.outlines, a.code)


if __name__ == "__main__":
    main()
