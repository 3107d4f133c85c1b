"""Blender's Export Paper Model (EPM) re-measured through its own SVG export (issues 9 and 10).

    python benchmarks/bench_epm.py [--heights 150 200] [--repeats 3] [--out DIR] [--no-simplified] [--tools DIR]

Prints numbers, asserts nothing. Needs Blender (Debian's 3.4.1 bundles EPM 1.2 as the addon
``io_export_paper_model``) and two shared scripts in ``--tools`` (default
``/work/shared/tools`` or ``$PAPERTEMPLATES_EPM_TOOLS``): ``epm_export.py`` (the export, A4,
10 mm margin, tabs and edge numbers on, islands limited to a cage), ``epm_tab_overlaps.py``
(overlapping tab pairs in its SVG pages). Without Blender or the scripts it says so and exits 0.

For each mesh and model height H (mm):

1. the OBJ is rewritten with its vertices scaled so that its y extent is H units (faces
   untouched), as the reference did; EPM exports it with scale 1000, so one unit is 1 mm;
2. EPM exports it with islands limited to the full printable area (190 x 277 mm); if that
   fails ("island too big": tabs and numbers are added after the cut and can push an island
   past the page) the next smaller cage of ``CAGES`` is tried, as the reference did, and the
   cage that worked is reported;
3. from the SVG pages: pieces (one ``outer`` path per island), pages (files), tabs and
   overlapping tab pairs (``epm_tab_overlaps.py``: sticker polygons on the same page whose
   intersection exceeds 0.01 mm^2), and the wall seconds of the whole Blender process
   (its start-up included; ``blender_startup_s`` below gives that alone).

At 200 mm the reference cage (170 x 250 mm) is also run, to check the reference numbers.

Issue 10 (``--no-simplified`` skips it): ``papertemplates fab MESH --faces F --set
model.height=200mm`` (default profile a4-print, default optimizer) on the 69k bunny (auto and
600) and the dinosaur (auto) writes ``NAME-simplified.obj``; our pieces and pages come from
its JSON (with its tabs, tab-less seams and tabs overlapping a face or another tab, counted
by ``bench_pieces.tab_overlaps``), then EPM exports the same simplified mesh at 200 mm as
above. Our profile's margins are 15 mm top and bottom, 10 mm left and right; EPM's are 10 mm
all round (slightly more room).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

# our tabs meeting a face or another tab on their sheet, counted as bench_pieces.py does
from bench_pieces import tab_overlaps

DATA = ROOT / "tests" / "data"
MESHES = ["sphere56.obj", "bunny-mc1908.obj", "dino-mc5492.obj"]
#: (our mesh, --faces) whose simplified mesh EPM is given (issue 10)
SIMPLIFIED = [("bunny-zipper-69k.ply", "auto"), ("dino-mc5492.obj", "auto"), ("bunny-zipper-69k.ply", "600")]
#: island cages (mm) tried in order: A4 less 10 mm margins, then about 10 mm narrower each, same aspect
CAGES = [(190, 277), (180, 265), (170, 250), (160, 235), (150, 220), (140, 205), (130, 190)]
REFERENCE_CAGE = (170, 250)
TIMEOUT_S = 600


@dataclass(frozen=True)
class EpmRun:
    """One EPM export: what a person would print, or why it failed."""

    ok: bool
    cage: tuple[int, int]
    wall_s: float
    pieces: int = 0
    titles: int = 0
    pages: int = 0
    tabs: int = 0
    overlaps: int = 0
    worst_mm2: float = 0.0
    error: str = ""


@dataclass(frozen=True)
class OurRun:
    """Our `fab --faces F` run: the simplified mesh it wrote and what it printed."""

    ok: bool
    wall_s: float
    simplified: Path | None = None
    original_faces: int = 0
    faces: int = 0
    pieces: int = 0
    pages: int = 0
    tabs: int = 0
    tabless: int = 0
    overlaps: int = 0
    shape_max_percent: float = 0.0
    error: str = ""


def scale_obj(src: Path, dst: Path, height: float) -> int:
    """Write `src` (OBJ) to `dst` with every vertex scaled so the y extent is `height`; faces kept.

    Returns the face count. Only ``v`` lines change, so EPM sees the same faces and vertex order.
    """
    lines = src.read_text().splitlines()
    verts = np.array([[float(t) for t in ln.split()[1:4]] for ln in lines if ln.startswith("v ")])  # (n, 3)
    k = height / float(np.ptp(verts[:, 1]))
    out = []
    for ln in lines:
        if ln.startswith("v "):
            x, y, z = (float(t) * k for t in ln.split()[1:4])
            out.append(f"v {x:.9g} {y:.9g} {z:.9g}")
        else:
            out.append(ln)
    dst.write_text("\n".join(out) + "\n")
    return sum(ln.startswith("f ") for ln in lines)


def blender_startup_s() -> float:
    """Wall seconds of an empty headless Blender run (start-up and quit)."""
    t0 = time.perf_counter()
    subprocess.run(["blender", "-b", "--factory-startup", "--python-expr", "pass"],
                   check=False, capture_output=True, text=True, timeout=TIMEOUT_S)
    return time.perf_counter() - t0


def svg_pages(out_dir: Path, stem: str) -> list[Path]:
    """EPM names its pages STEM_page1.svg ...; a one-page document is STEM.svg."""
    pages = sorted(out_dir.glob(f"{stem}_page*.svg"))
    return pages or [p for p in [out_dir / f"{stem}.svg"] if p.exists()]


def count_overlaps(pages: list[Path], tools: Path) -> tuple[int, int, float]:
    """(tabs, overlapping tab pairs, worst overlap mm^2) from the shared overlap script."""
    pattern = str(pages[0].parent / "*.svg")
    r = subprocess.run([sys.executable, str(tools / "epm_tab_overlaps.py"), pattern],
                       check=False, capture_output=True, text=True, timeout=TIMEOUT_S)
    m = re.search(r"stickers (\d+) sticker-sticker overlaps (\d+) worst mm2 ([\d.]+)", r.stdout)
    if not m:
        raise RuntimeError(f"epm_tab_overlaps.py printed no result: {r.stdout[-300:]} {r.stderr[-300:]}")
    return int(m.group(1)), int(m.group(2)), float(m.group(3))


def export(obj: Path, out_dir: Path, cage: tuple[int, int], tools: Path) -> EpmRun:
    """One EPM SVG export of `obj` (mm units) into a fresh `out_dir`, islands limited to `cage` mm."""
    shutil.rmtree(out_dir, ignore_errors=True)
    out_dir.mkdir(parents=True)
    cmd = ["blender", "-b", "--factory-startup", "--python", str(tools / "epm_export.py"), "--",
           str(obj), str(out_dir / f"{obj.stem}.svg"), f"{cage[0] / 1000:.3f}", f"{cage[1] / 1000:.3f}"]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=TIMEOUT_S)
    wall = time.perf_counter() - t0
    pages = svg_pages(out_dir, obj.stem)
    if "EPMEXPORT {'FINISHED'}" not in r.stdout or not pages:
        text = r.stdout + r.stderr
        why = re.search(r"(An island is too big[^\n]*|EPMEXPORTFAIL[^\n]*|Error[^\n]*)", text)
        return EpmRun(False, cage, wall, error=(why.group(1) if why else text[-200:]).strip())
    svg = [p.read_text() for p in pages]
    tabs, overlaps, worst = count_overlaps(pages, tools)
    return EpmRun(True, cage, wall, pieces=sum(s.count("<path class='outer' ") for s in svg),
                  titles=sum(len(re.findall(r"<tspan>\[[^]]*\] Island", s)) for s in svg),
                  pages=len(pages), tabs=tabs, overlaps=overlaps, worst_mm2=worst)


def largest_working(obj: Path, out_dir: Path, tools: Path) -> tuple[EpmRun, list[EpmRun]]:
    """The export at the first cage of CAGES that works, and the failed ones before it."""
    failed: list[EpmRun] = []
    for cage in CAGES:
        run = export(obj, out_dir, cage, tools)
        if run.ok:
            return run, failed
        failed.append(run)
    return failed[-1], failed[:-1]


def repeated(obj: Path, out_dir: Path, tools: Path, repeats: int,
             cage: tuple[int, int] | None = None) -> tuple[list[EpmRun], list[EpmRun]]:
    """`repeats` exports at `cage` (None: the largest working one, searched on the first run).

    Repeats because EPM is not deterministic: the same file and cage gave 35 or 36 bunny pieces
    on consecutive runs (presumably its islands grow in set orders that change between runs).
    Returns (runs, failed cages of the search).
    """
    first, failed = largest_working(obj, out_dir, tools) if cage is None else (export(obj, out_dir, cage, tools), [])
    more = repeats - 1 if first.ok else 0          # no cage worked: nothing to repeat
    runs = [first] + [export(obj, out_dir, first.cage, tools) for _ in range(more)]
    return runs, failed


def span(values: list[float], fmt: str = "d") -> str:
    lo, hi = min(values), max(values)
    return f"{lo:{fmt}}" if lo == hi else f"{lo:{fmt}}–{hi:{fmt}}"


def cage_text(cage: tuple[int, int], failed: list[EpmRun]) -> str:
    note = f"{cage[0]} x {cage[1]}"
    if failed:
        why = {"island too big" if "too big" in f.error else f.error[:60] for f in failed}
        note += " (" + ", ".join(f"{f.cage[0]} x {f.cage[1]}" for f in failed) + " failed: " + "; ".join(sorted(why)) + ")"
    return note


def epm_cells(runs: list[EpmRun], note: str) -> str:
    """Table cells: cage | pieces | pages | tabs | overlapping pairs (worst) | wall s (median), over the runs."""
    ok = [r for r in runs if r.ok]
    walls = sorted(r.wall_s for r in runs)
    wall = f"{walls[len(walls) // 2]:.1f}"
    if not ok:
        return f"failed: {runs[0].error} | | | | | {wall}"
    if any(r.titles != r.pieces for r in ok):
        note += f" [island titles {span([r.titles for r in ok])}]"
    if len(ok) < len(runs):
        note += f" [{len(runs) - len(ok)} of {len(runs)} runs failed]"
    return (f"{note} | {span([r.pieces for r in ok])} | {span([r.pages for r in ok])} | "
            f"{span([r.tabs for r in ok])} | {span([r.overlaps for r in ok])} "
            f"({span([r.worst_mm2 for r in ok], '.1f')} mm²) | {wall}")


HEADER = ("| mesh | faces | cage mm | pieces | pages | tabs | overlapping tab pairs (worst mm²) | wall s |\n"
          "|---|---|---|---|---|---|---|---|")


def print_heights(heights: list[float], out: Path, tools: Path, repeats: int) -> None:
    for h in heights:
        print(f"\nEPM at {h:g} mm tall (y extent), A4, 10 mm margin, tabs and edge numbers on, {repeats} runs each")
        print(HEADER)
        cages = [None] + ([REFERENCE_CAGE] if h == 200 else [])
        for name in MESHES:
            src = DATA / name
            obj = out / f"h{h:g}" / f"{src.stem}.obj"
            obj.parent.mkdir(parents=True, exist_ok=True)
            faces = scale_obj(src, obj, h)
            for cage in cages:
                runs, failed = repeated(obj, out / f"h{h:g}" / src.stem, tools, repeats, cage)
                note = cage_text(runs[0].cage, failed) + ("" if cage is None else " (reference cage)")
                print(f"| {src.stem} | {faces} | {epm_cells(runs, note)} |", flush=True)


def print_simplified(out: Path, tools: Path, repeats: int) -> None:
    print("\nSimplified meshes (issue 10): ours = `papertemplates fab MESH --faces F --set model.height=200mm`; "
          f"EPM ({repeats} runs) on the NAME-simplified.obj it wrote, 200 mm tall")
    print("| mesh | --faces | faces (shape error max) | ours: pieces | ours: pages | ours: tabs (tab-less seams) "
          "| ours: tab overlaps | ours: fab wall s | EPM cage mm | EPM: pieces "
          "| EPM: pages | EPM: tabs | EPM: overlapping tab pairs (worst mm²) | EPM wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, faces in SIMPLIFIED:
        src = DATA / name
        tag = f"{src.stem}-{faces}"
        us = ours(src, faces, "200mm", out / "ours" / tag)
        if not us.ok or us.simplified is None:
            print(f"| {src.stem} | {faces} | our fab failed: {us.error} | | | | | {us.wall_s:.1f} | | | | | | |")
            continue
        obj = out / "simplified" / f"{tag}.obj"
        obj.parent.mkdir(parents=True, exist_ok=True)
        scale_obj(us.simplified, obj, 200)
        runs, failed = repeated(obj, out / "simplified" / tag, tools, repeats)
        print(f"| {src.stem} | {faces} | {us.original_faces} -> {us.faces} ({us.shape_max_percent:.1f} %) | "
              f"{us.pieces} | {us.pages} | {us.tabs} ({us.tabless}) | {us.overlaps} | {us.wall_s:.1f} | "
              f"{epm_cells(runs, cage_text(runs[0].cage, failed))} |", flush=True)


def ours(mesh: Path, faces: str, height: str, out_dir: Path) -> OurRun:
    """`papertemplates fab MESH --faces F --set model.height=H -o OUT` as a user runs it."""
    shutil.rmtree(out_dir, ignore_errors=True)
    cmd = [sys.executable, "-m", "papertemplates", "fab", str(mesh), "--faces", faces,
           "--set", f"model.height={height}", "-o", str(out_dir)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, check=False, capture_output=True, text=True, cwd=ROOT, timeout=TIMEOUT_S)
    wall = time.perf_counter() - t0
    net = out_dir / f"{mesh.stem}.json"
    if r.returncode != 0 or not net.exists():
        return OurRun(False, wall, error=f"exit {r.returncode}: {(r.stderr or r.stdout)[-300:]}")
    data = json.loads(net.read_text())
    s = data["simplified"]
    return OurRun(True, wall, out_dir / s["file"], s["original_faces"], s["faces"],
                  len(data["templates"]), len(data["sheets"]), len(data["tabs"]), len(data["tabless"]),
                  tab_overlaps(data), s["shape_error"]["max_percent"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--heights", type=float, nargs="*", default=[150.0, 200.0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/bench_epm"), help="work folder (SVG pages kept)")
    ap.add_argument("--tools", type=Path,
                    default=Path(os.environ.get("PAPERTEMPLATES_EPM_TOOLS", "/work/shared/tools")))
    ap.add_argument("--no-simplified", action="store_true", help="skip the issue-10 runs")
    ap.add_argument("--repeats", type=int, default=3, help="EPM exports per mesh and cage (it is not deterministic)")
    args = ap.parse_args()
    if shutil.which("blender") is None:
        print("skipped: blender is not on PATH (Debian: apt-get install blender; 3.4.1 bundles EPM 1.2)")
        return
    missing = [n for n in ("epm_export.py", "epm_tab_overlaps.py") if not (args.tools / n).exists()]
    if missing:
        print(f"skipped: {', '.join(missing)} not in {args.tools} (give --tools DIR)")
        return
    version = subprocess.run(["blender", "--version"], check=False, capture_output=True, text=True).stdout.splitlines()
    print(f"{version[0] if version else 'blender'}; empty Blender run {blender_startup_s():.1f} s wall; "
          f"work folder {args.out}")
    args.out.mkdir(parents=True, exist_ok=True)
    print_heights(args.heights, args.out, args.tools, args.repeats)
    if not args.no_simplified:
        print_simplified(args.out, args.tools, args.repeats)


if __name__ == "__main__":
    main()
