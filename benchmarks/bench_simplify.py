"""The whole ``fab --faces`` command on the shared meshes (prints numbers, asserts nothing).

    python benchmarks/bench_simplify.py [--height 200mm] [--faces auto] [--profile a4-print] [MESH ...]
    python benchmarks/bench_simplify.py --sweep 150,200,300,450,600,900 [MESH ...]
    python benchmarks/bench_simplify.py --collapse [--height 200mm] [MESH ...]
    python benchmarks/bench_simplify.py --bounds 0.9,0.98,1.2,1.6 [--height 200mm] [MESH ...]

For each mesh: the whole command as a user runs it (load, simplify, unfold, tabs, labels,
layout, writing the PDF, the SVGs, the JSON and NAME-simplified.obj into a temporary
folder), then ``papertemplates check`` of the net against the OBJ it names. Reported: the
face count, the shape error (largest and mean distance to the original, as % of the model
height), vertex labels and seam-id copies kept, templates, sheets, and the seconds taken;
then, where Blender and /work/shared/tools/epm_run.py are there, how many islands Blender's
Export Paper Model makes of the same NAME-simplified.obj on the same printable area (EPM's
islands have no tabs; ours fit the area with theirs).

With ``--collapse``: ``model.faces: auto``'s choice (holes closed, the search, then the third
rule, :func:`papertemplates.simplify.bounded_collapse`, when the first rule's count is more than
1 % off): the first rule's count and its largest distance, the collapse's start (faces, largest
distance), what it made (faces, collapses / flips / vertex moves, share of corner labels placed
beside a seam id with the faces laid flat), its processor time and auto's whole choice's, the rule
taken, and the result's shape error twice: the reported measure (60 000 points a surface) and
trimesh's exact closest points (every vertex and 60 000 samples of each surface, both ways).

With ``--bounds``: auto's third rule run to the end (it does not give up) within each bound (% of
the height) instead of 0.9 %, then a fabrication of what it made (fab's optimizer; set
PAPERTEMPLATES_OPTIMIZE_STEPS to fix its steps): faces, shape error (60 000 points a surface),
the collapse's own share of corners with room beside a seam id and of corners at a vertex with one
(:func:`papertemplates.fabricate.fit.point_share`, what auto's rule also accepts), then from the fabrication the
vertex labels printed in their own corner, the corners with a label at their paper point (in any
corner meeting there or on a tab beside it), the labels on tabs, seam-id copies, seams with their
id on both sides, templates, and the collapse's processor seconds.

With ``--sweep``: for each face count, the library's steps instead of the command (holes
closed, :func:`papertemplates.simplify.simplify`, then the same mesh relaxed by
:func:`papertemplates.simplify.relax` within 1 % of the height or 0.9 of its own largest
distance, as auto's second rule does): the shape error (60 000 points a surface), the share of
corner labels the faces place laid flat on their own (what auto counts), and a fabrication with
``unfold.strategy=1`` (the paper's algorithm, seconds instead of the optimizer's 30 s; it makes
more templates, so more seam ids in faces and fewer vertex labels than fab's optimizer): vertex
labels and seam-id copies kept.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from papertemplates.cli import main as cli_main

DATA = ROOT / "tests" / "data"
MESHES = ["bunny-zipper-69k.ply", "dino-mc5492.obj", "bunny-mc1908.obj"]
EPM = "/work/shared/tools/epm_run.py"


def epm_islands(obj: Path, width: float, height: float) -> str:
    """Islands Export Paper Model makes of `obj` on pages of `width` x `height` mesh units ('-' when
    Blender or the script is not there, or it fails)."""
    if not (shutil.which("blender") and os.path.exists(EPM)):
        return "-"
    r = subprocess.run(["blender", "-b", "--factory-startup", "--python", EPM, "--", str(obj), str(width), str(height)],
                       check=False, capture_output=True, text=True, timeout=600)
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("EPMRESULT")]
    return str(json.loads(line[-1].split(" ", 1)[1])["islands"]) if line else "failed"


def sweep(paths: list[Path], counts: list[int], profile_name: str, height: str) -> None:
    """The --sweep table (see the module)."""
    from dataclasses import replace

    from papertemplates.config import load_profile
    from papertemplates.fabricate.build import fabricate
    from papertemplates.fabricate.faces import RELAX_SHARE, SHAPE_AIM, _extent, relaxed
    from papertemplates.fabricate.fit import CORNERS, labels_kept
    from papertemplates.fabricate.scale import model_scale, scaled_mesh
    from papertemplates.mesh import load_mesh
    from papertemplates.simplify import Reference, close_holes, simplify

    prof = load_profile(profile_name, [f"model.height={height}", "unfold.strategy=1"])
    cfg = replace(prof.labels, size=prof.labels.min_size)
    print(f"profile {profile_name}, model.height={height}; fabrication with unfold.strategy=1")
    print("| mesh | faces | mesh | shape error max / mean (% of height) | corner labels placed, faces flat "
          "| vertex labels kept (strategy 1) | seam ids kept | s |")
    print("|---|---|---|---|---|---|---|---|")
    for path in paths:
        closed = close_holes(load_mesh(path)).mesh
        measure = Reference.of(closed, samples=60_000)
        for n in counts:
            t0 = time.perf_counter()
            s = simplify(closed, n, Reference.of(closed, samples=2500))
            factor = model_scale(s.mesh, prof.model, prof.source)
            extent, _ = _extent(scaled_mesh(s.mesh, factor), prof)
            own = 100.0 * measure.error(s.mesh.vertices, s.mesh.faces, k=4).max * factor / extent
            budget = max(SHAPE_AIM, RELAX_SHARE * own) / 100.0 * extent / factor
            for tag, m in (("decimated", s.mesh), ("relaxed", relaxed(s, measure, budget).mesh)):
                e = measure.error(m.vertices, m.faces, k=4).scaled(factor)
                mm = scaled_mesh(m, factor)
                corners, _ = labels_kept(mm, cfg, seams=CORNERS)
                with contextlib.redirect_stdout(io.StringIO()):
                    labels = fabricate(m, prof).stats.labels
                print(f"| {path.stem} | {m.n_faces} | {tag} | {100 * e.max / extent:.2f} / {100 * e.mean / extent:.2f} "
                      f"| {100 * corners.sum() / (3 * m.n_faces):.1f} % | {labels.vertex.kept_percent:.1f} % "
                      f"| {labels.edge.kept_percent:.1f} % | {time.perf_counter() - t0:.1f} |", flush=True)


def collapse_table(paths: list[Path], profile_name: str, height: str) -> None:
    """The --collapse table (see the module)."""
    import numpy as np
    import trimesh

    from papertemplates.config import load_profile
    from papertemplates.fabricate.faces import _extent, choose_faces
    from papertemplates.fabricate.scale import model_scale, scaled_mesh
    from papertemplates.mesh import load_mesh
    from papertemplates.simplify import close_holes, shape_error

    prof = load_profile(profile_name, [f"model.height={height}", "model.faces=auto"])
    print(f"profile {profile_name}, model.height={height}, model.faces=auto")
    print("| mesh | first rule: faces, max % | collapse start: faces, max % | collapsed to | collapses / flips / moves "
          "| corners with room beside a seam id | collapse CPU s | auto CPU s | rule | max / mean % (reported) "
          "| max % (trimesh, both ways) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for path in paths:
        closed = close_holes(load_mesh(path)).mesh
        t0 = time.process_time()
        choice, cand = choose_faces(closed, prof)
        auto_cpu = time.process_time() - t0
        first = f"{choice.labels_count}, {cand.error_percent(choice.labels_count):.2f}"
        if cand.bounded is None:
            print(f"| {path.stem} | {first} | not tried | | | | | {auto_cpu:.1f} | {choice.rule} | | |", flush=True)
            continue
        simp, b = cand.bounded
        m = simp.mesh
        factor = model_scale(m, prof.model, prof.source)
        extent, _ = _extent(scaled_mesh(m, factor), prof)
        e = shape_error(closed, m, 60_000, k=4).scaled(factor)
        worst = 0.0
        a = trimesh.Trimesh(closed.vertices, closed.faces, process=False)
        r = trimesh.Trimesh(m.vertices, m.faces, process=False)
        for x, y in ((a, r), (r, a)):
            pts = np.concatenate([x.vertices, trimesh.sample.sample_surface(x, 60_000, seed=7)[0]])
            worst = max(worst, float(trimesh.proximity.closest_point(y, pts)[1].max()))
        start_pct = cand._percent(_start_mesh(cand, choice.labels_count, b.start_faces))
        print(f"| {path.stem} | {first} | {b.start_faces}, {start_pct:.2f} | {m.n_faces} "
              f"| {b.collapses} / {b.flips} / {b.moves} | {100 * b.share:.1f} % | {b.cpu_seconds:.1f} | {auto_cpu:.1f} "
              f"| {choice.rule} | {100 * e.max / extent:.2f} / {100 * e.mean / extent:.2f} "
              f"| {100 * worst * factor / extent:.2f} |", flush=True)


def bounds_table(paths: list[Path], bounds: list[float], profile_name: str, height: str) -> None:
    """The --bounds table (see the module)."""
    import papertemplates.fabricate.faces as faces_mod
    from papertemplates.config import load_profile
    from papertemplates.fabricate.build import fabricate
    from papertemplates.fabricate.faces import _extent, choose_faces
    from papertemplates.fabricate.scale import model_scale, scaled_mesh
    from papertemplates.mesh import load_mesh
    from papertemplates.simplify import close_holes, shape_error

    prof = load_profile(profile_name, [f"model.height={height}", "model.faces=auto"])
    fab_prof = load_profile(profile_name, [f"model.height={height}"])
    print(f"profile {profile_name}, model.height={height}; the collapse within each bound, never giving up")
    print("| mesh | bound | faces | shape error max / mean % | corners with room beside a seam id (collapse) "
          "| corners at a vertex with room (collapse) | vertex labels in their corner "
          "| corners with a label at their paper point | labels on tabs "
          "| seam-id copies | seams with id on both sides | templates | collapse CPU s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    saved = (faces_mod.BOUND_SHARE, faces_mod.BOUNDED_SHARE, faces_mod.BOUNDED_GIVE_UP)
    try:
        faces_mod.BOUNDED_SHARE = faces_mod.BOUNDED_GIVE_UP = 0.0       # run to the end: what each bound allows
        for path in paths:
            closed = close_holes(load_mesh(path)).mesh
            for b in bounds:
                faces_mod.BOUND_SHARE = b / faces_mod.SHAPE_AIM
                _, cand = choose_faces(closed, prof)
                if cand.bounded is None:
                    print(f"| {path.stem} | {b:g} % | not tried | | | | | | | | | | |", flush=True)
                    continue
                simp, col = cand.bounded
                m = simp.mesh
                factor = model_scale(m, prof.model, prof.source)
                extent, _ = _extent(scaled_mesh(m, factor), prof)
                e = shape_error(closed, m, 60_000, k=4).scaled(factor)
                with contextlib.redirect_stdout(io.StringIO()):
                    res = fabricate(m, fab_prof)
                lab = res.stats.labels
                n_t = sum(len(sh.templates) for sh in res.fabrication.sheets)
                err = f"{100 * e.max / extent:.2f} / {100 * e.mean / extent:.2f}"
                print(f"| {path.stem} | {b:g} % | {m.n_faces} | {err} | {100 * col.share:.1f} % "
                      f"| {100 * cand.bounded_points:.1f} % | {lab.vertex.kept_percent:.1f} % "
                      f"| {lab.vertex_points.kept_percent:.1f} % "
                      f"| {lab.vertex_on_tabs} | {lab.edge.kept_percent:.1f} % "
                      f"| {lab.seams_on_both_sides.kept_percent:.1f} % | {n_t} | {col.cpu_seconds:.1f} |", flush=True)
    finally:
        faces_mod.BOUND_SHARE, faces_mod.BOUNDED_SHARE, faces_mod.BOUNDED_GIVE_UP = saved


def _start_mesh(cand, chosen: int, faces: int):
    """The decimation the collapse started from (made again as get_bounded makes it)."""
    from papertemplates.simplify import ATTEMPTS, simplify

    source = cand.mesh if faces >= cand.base.n_faces else cand.base
    return simplify(source, faces, cand.reference, attempts=ATTEMPTS[4:5]).mesh


def _rule(summary: str) -> str:
    """Which rule of auto chose, from fab's summary line ('-' for a count)."""
    line = next((ln for ln in summary.splitlines() if "model.faces auto:" in ln), "")
    return ("bounded collapse" if "collapsed where" in line else "relaxed/nearest" if "nearest" in line
            else "shape" if "fewest faces keeping" in line else "labels" if line else "-")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("meshes", nargs="*")
    ap.add_argument("--profile", default="a4-print")
    ap.add_argument("--height", default="200mm", help="model.height (default 200mm)")
    ap.add_argument("--faces", default="auto", help="--faces value (default auto)")
    ap.add_argument("--sweep", help="face counts, comma-separated: the library table instead of fab")
    ap.add_argument("--collapse", action="store_true", help="auto's third rule step by step instead of fab")
    ap.add_argument("--bounds", help="bounds in % of the height, comma-separated: the collapse run to the end "
                                     "within each, then fabricated")
    args = ap.parse_args()
    if args.bounds:
        bounds_table([Path(n) if Path(n).exists() else DATA / n for n in (args.meshes or MESHES[1:2])],
                     [float(b) for b in args.bounds.split(",")], args.profile, args.height)
        return
    if args.collapse:
        collapse_table([Path(n) if Path(n).exists() else DATA / n for n in (args.meshes or MESHES[:2])],
                       args.profile, args.height)
        return
    if args.sweep:
        paths = [Path(n) if Path(n).exists() else DATA / n for n in (args.meshes or MESHES[:2])]
        sweep(paths, [int(c) for c in args.sweep.split(",")], args.profile, args.height)
        return
    print(f"profile {args.profile}, model.height={args.height}, --faces {args.faces}")
    print("| mesh | faces | shape error max / mean (% of height) | vertex labels kept | corners with a label at "
          "their paper point | seam ids kept | seams with id on both sides | templates | EPM islands | sheets "
          "| whole fab s (CPU s, load) | auto rule | check |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in args.meshes or MESHES:
        path = Path(name) if Path(name).exists() else DATA / name
        with tempfile.TemporaryDirectory() as out:
            log = io.StringIO()
            t0, c0 = time.perf_counter(), time.process_time()
            with contextlib.redirect_stdout(log):
                rc = cli_main(["fab", str(path), "--profile", args.profile, "-o", out, "--faces", args.faces,
                               "--set", f"model.height={args.height}"])
            seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
            load = os.getloadavg()[0]
            if rc != 0:
                print(f"| {path.stem} | fab failed (exit {rc}) | | | | | | | {seconds:.1f} | |")
                continue
            data = json.loads((Path(out) / f"{path.stem}.json").read_text())
            s = data["simplified"]
            with contextlib.redirect_stdout(io.StringIO()):
                check = cli_main(["check", str(Path(out) / s["file"]), str(Path(out) / f"{path.stem}.json")])
            x0, y0, x1, y1 = data["sheets"][0]["printable"]
            epm = epm_islands(Path(out) / s["file"], (x1 - x0) / data["scale"], (y1 - y0) / data["scale"])
        e = s["shape_error"]
        faces = s["faces"]
        dropped = data["dropped_labels"]
        copies = sum(len(seam["faces"]) for seam in data["seams"])
        v_kept = 1 - len(dropped["vertex"]) / (3 * faces)
        points = data["labels_kept"]["vertex_points"]
        both = data["labels_kept"]["seams_on_both_sides"]
        s_kept = 1 - len(dropped["edge"]) / copies if copies else 1.0
        print(f"| {path.stem} | {s['original_faces']} -> {faces} | {e['max_percent']:.2f} / {e['mean_percent']:.2f} "
              f"({e['max_mm']:.1f} / {e['mean_mm']:.2f} mm) | {100 * v_kept:.1f} % "
              f"| {points['kept_percent']:.1f} % ({points['on_tabs']} on tabs) | {100 * s_kept:.1f} % "
              f"| {both['kept_percent']:.1f} % "
              f"| {len(data['templates'])} | {epm} | {len(data['sheets'])} | {seconds:.1f} ({cpu:.1f}, {load:.1f}) "
              f"| {_rule(log.getvalue())} | {'OK' if check == 0 else 'FAIL'} |", flush=True)


if __name__ == "__main__":
    main()
