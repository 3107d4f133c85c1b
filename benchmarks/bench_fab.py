"""Time `papertemplates fab` on the shared meshes (prints numbers, asserts nothing).

    python benchmarks/bench_fab.py [--height 200mm] [--profile a4-print] [MESH ...]
    python benchmarks/bench_fab.py --stages [--set unfold.strategy=1] [--height 150mm] MESH ...
    python benchmarks/bench_fab.py --runs 3 [--code DIR] [--set unfold.strategy=1] [--height 150mm] MESH ...

For each mesh: the fabrication stage alone (tabs, labels, layout, ...) and then the
whole command as a user runs it, writing the PDF, the SVGs and the JSON into a
temporary folder, with the sizes of what it wrote.

``--stages`` runs only the whole command and prints, per stage, CPU seconds
(time.process_time) and wall seconds: the stages are found by wrapping the functions
fabricate() and the command call (by name, so a renamed step shows up as "other").
CPU time is the number to compare on a loaded machine.

``--runs N`` runs ``python -m papertemplates fab MESH ... -o TMP`` N times as a new process
each (imports included, as a user's command), from the checkout `--code DIR` (default this
one), and prints each run's wall seconds, CPU seconds (user + sys of the process) and the load
average beside them; then the files' digest, so two checkouts' outputs can be compared.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from papertemplates.cli import main as cli_main  # noqa: E402
from papertemplates.config import load_profile  # noqa: E402
from papertemplates.fabricate.build import fabricate  # noqa: E402
from papertemplates.mesh import load_mesh  # noqa: E402

DATA = ROOT / "tests" / "data"
MESHES = ["sphere56.obj", "bunny-mc1908.obj", "dino-mc5492.obj", "bunny-zipper-69k.ply"]


#: (module, function, stage name): the steps timed by --stages, inner steps of fabricate() first
STAGES = [
    ("papertemplates.fabricate.build", "_unfold", "unfold"),
    ("papertemplates.fabricate.build", "remove_slivers", "slivers"),
    ("papertemplates.fabricate.build", "split_templates", "split"),
    ("papertemplates.fabricate.build", "merge_small", "merge small"),
    ("papertemplates.fabricate.build", "place_all_tabs", "tabs"),
    ("papertemplates.fabricate.build", "_outlines", "outlines"),
    ("papertemplates.fabricate.build", "pack", "packing"),
    ("papertemplates.fabricate.build", "_sheet_labels", "labels"),
    ("papertemplates.fabricate.build", "fabricate", "fabricate (all)"),
    ("papertemplates.fabricate.faces", "advice", "label advice (faces.advice)"),
    ("papertemplates.cli.fab_cmd", "_outputs", "render PDF/SVG/JSON"),
    ("papertemplates.cli.fab_cmd", "_cut_jobs", "cut files"),
]


def _timed(stage: str, fn, totals: dict):
    def wrapper(*a, **k):
        c, w = time.process_time(), time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            tc, tw = totals.get(stage, (0.0, 0.0))
            totals[stage] = (tc + time.process_time() - c, tw + time.perf_counter() - w)
    return wrapper


def stage_table(path: Path, profile: str, sets: list[str]) -> dict:
    """{stage: (cpu s, wall s)} of one whole `fab` command, plus "whole command" and "other"."""
    import importlib

    totals: dict = {}
    saved = []
    for mod_name, fn_name, stage in STAGES:
        mod = importlib.import_module(mod_name)
        fn = getattr(mod, fn_name, None)
        if fn is None:
            continue
        saved.append((mod, fn_name, fn))
        setattr(mod, fn_name, _timed(stage, fn, totals))
    try:
        with tempfile.TemporaryDirectory() as out:
            c, w = time.process_time(), time.perf_counter()
            with contextlib.redirect_stdout(io.StringIO()):
                cli_main(["fab", str(path), "--profile", profile, "-o", out, *sum((["--set", s] for s in sets), [])])
            totals["whole command"] = (time.process_time() - c, time.perf_counter() - w)
    finally:
        for mod, fn_name, fn in saved:
            setattr(mod, fn_name, fn)
    inner = [s for _, _, s in STAGES[:8] if s in totals]
    fab = totals.get("fabricate (all)", (0.0, 0.0))
    totals["other (in fabricate)"] = tuple(fab[i] - sum(totals[s][i] for s in inner) for i in range(2))
    return totals


def whole_runs(path: Path, profile: str, sets: list[str], runs: int, code: Path) -> None:
    """Wall and CPU seconds of `runs` fresh `fab` processes from checkout `code` (see --runs)."""
    prof = ROOT / "profiles" / f"{profile}.yaml"
    cmd = [sys.executable, "-m", "papertemplates", "fab", str(path), "--profile",
           str(prof) if prof.exists() else profile, *sum((["--set", s] for s in sets), [])]
    print(f"{path.name} ({', '.join(sets) or 'profile defaults'}), code {code}: run | wall s | CPU s | load")
    for k in range(runs):
        with tempfile.TemporaryDirectory() as out:
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            w = time.perf_counter()
            subprocess.run([*cmd, "-o", out], cwd=code, check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            wall = time.perf_counter() - w
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            digest = hashlib.sha1()
            for f in sorted(Path(out).iterdir()):
                digest.update(f.name.encode() + f.read_bytes())
        load = " ".join(f"{x:.2f}" for x in os.getloadavg())
        print(f"| {k + 1} | {wall:.2f} | {cpu:.2f} | {load} |   files {digest.hexdigest()[:12]}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("meshes", nargs="*")
    ap.add_argument("--profile", default="a4-print")
    ap.add_argument("--height", default=None, help="model.height, e.g. 200mm (default: the profile's)")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="profile override, e.g. unfold.strategy=1")
    ap.add_argument("--stages", action="store_true", help="CPU and wall seconds per stage of the whole command")
    ap.add_argument("--runs", type=int, default=0, help="time N fresh fab processes (imports included)")
    ap.add_argument("--code", type=Path, default=ROOT, help="with --runs: the checkout to run (default this one)")
    args = ap.parse_args()
    sets = ([f"model.height={args.height}"] if args.height else []) + args.sets
    if args.runs:
        for name in args.meshes or MESHES:
            path = Path(name) if Path(name).exists() else DATA / name
            whole_runs(path.resolve(), args.profile, sets, args.runs, args.code.resolve())
        return
    if args.stages:
        for name in args.meshes or MESHES:
            path = Path(name) if Path(name).exists() else DATA / name
            totals = stage_table(path, args.profile, sets)
            print(f"{path.name} ({', '.join(sets) or 'profile defaults'}): stage | CPU s | wall s")
            order = [s for _, _, s in STAGES[:8]] + ["other (in fabricate)"] + [s for _, _, s in STAGES[8:]]
            for stage in order + ["whole command"]:
                if stage in totals:
                    print(f"| {stage} | {totals[stage][0]:.2f} | {totals[stage][1]:.2f} |", flush=True)
        return
    print(f"profile {args.profile}" + (f", model.height={args.height}" if args.height else ""))
    for name in args.meshes or MESHES:
        path = Path(name) if Path(name).exists() else DATA / name
        mesh = load_mesh(path)
        t0 = time.perf_counter()
        result = fabricate(mesh, load_profile(args.profile, sets))
        t_fab = time.perf_counter() - t0
        fab = result.fabrication
        seams = len(result.roles.seam_edge)
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            log = io.StringIO()
            with contextlib.redirect_stdout(log):
                rc = cli_main(["fab", str(path), "--profile", args.profile, "-o", out,
                               *sum((["--set", s] for s in sets), [])])
            t_cli = time.perf_counter() - t0
            files = sorted(Path(out).iterdir())
            kinds = {}
            for f in files:
                n, size = kinds.get(f.suffix, (0, 0))
                kinds[f.suffix] = (n + 1, size + f.stat().st_size)
        wrote = ", ".join(f"{n} {k[1:]} ({size / 1e6:.1f} MB)" for k, (n, size) in sorted(kinds.items()))
        print(f"{mesh.name}: {mesh.n_faces} faces, {len(fab.sheets)} sheets, "
              f"{sum(len(s.templates) for s in fab.sheets)} templates, {seams} seams, "
              f"{len(fab.tabless)} tab-less ({100 * len(fab.tabless) / max(seams, 1):.2f} %); "
              f"fabricate {t_fab:.1f} s, whole fab command {t_cli:.1f} s (exit {rc}); wrote {wrote}",
              flush=True)


if __name__ == "__main__":
    main()
