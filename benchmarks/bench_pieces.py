"""Pieces in the hand (issue 9): `papertemplates fab` with default settings, as a user runs it.

    python benchmarks/bench_pieces.py [--height 200mm] [--profile a4-print] [--set KEY=VALUE ...] [--steps N] [MESH ...]

Runs the whole command in a subprocess (wall time includes start-up, the optimizer's budget,
rendering and writing), then reads its JSON: pieces (templates after fabrication), pages,
seams, tab-less seams, tabs overlapping a face or another tab on their sheet (separating-axis
test, 1e-3 mm tolerance), and tabs under their minimum sizes. Prints numbers, asserts nothing.
``--steps N`` runs the optimizer for exactly N steps on one worker (PAPERTEMPLATES_OPTIMIZE_STEPS):
the same nets under any load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from papertemplates.config import load_profile  # noqa: E402
from papertemplates.fabricate.tabs import tab_size  # noqa: E402
from papertemplates.geometry import polygons_apart  # noqa: E402

DATA = ROOT / "tests" / "data"
MESHES = ["sphere56.obj", "bunny-mc1908.obj", "dino-mc5492.obj"]
EPS = 1e-3


def tab_overlaps(data: dict) -> int:
    """Tabs whose interior meets a face or another tab on the same sheet."""
    bad = 0
    for si in range(len(data["sheets"])):
        polys, boxes, owner = [], [], []
        for t in data["templates"]:
            if t["sheet"] != si:
                continue
            for f, tri in zip(t["faces"], t["points"]):
                polys.append([tuple(p) for p in tri])
                owner.append(("face", f))
        tabs = [t for t in data["tabs"] if t["sheet"] == si]
        first_tab = len(polys)
        for t in tabs:
            polys.append([tuple(p) for p in t["polygon"]])
            owner.append(("tab", t["face"]))
        boxes = np.array([[min(x for x, _ in p), min(y for _, y in p), max(x for x, _ in p), max(y for _, y in p)]
                          for p in polys]).reshape(-1, 4)
        for k in range(first_tab, len(polys)):
            b = boxes[k]
            near = np.nonzero((boxes[:, 0] < b[2] - EPS) & (boxes[:, 2] > b[0] + EPS)
                              & (boxes[:, 1] < b[3] - EPS) & (boxes[:, 3] > b[1] + EPS))[0]
            tab_face = owner[k][1]
            for q in near.tolist():
                if q == k or (owner[q] == ("face", tab_face)):
                    continue
                if not polygons_apart(polys[k], polys[q], EPS):
                    bad += 1
                    break
    return bad


def undersized(data: dict, min_length: float, min_width: float) -> int:
    out = 0
    for t in data["tabs"]:
        length, width = tab_size(t["polygon"])
        out += length < min_length - 1e-3 or width < min_width - 1e-3
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("meshes", nargs="*")
    ap.add_argument("--profile", default="a4-print")
    ap.add_argument("--height", default="200mm")
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--steps", type=int, default=None, help="fixed optimizer steps on one worker")
    args = ap.parse_args()
    env = dict(os.environ)
    env.pop("PAPERTEMPLATES_OPTIMIZE_STEPS", None)
    if args.steps is not None:
        env["PAPERTEMPLATES_OPTIMIZE_STEPS"] = str(args.steps)
    sets = [f"model.height={args.height}", *args.sets]
    profile = load_profile(args.profile, sets)
    steps = f", {args.steps} fixed steps" if args.steps is not None else ""
    print(f"profile {args.profile}, {' '.join(sets)}{steps}; load average {os.getloadavg()[0]:.1f}")
    print(f"{'mesh':18} {'pieces':>6} {'pages':>5} {'seams':>6} {'tab-less':>12} {'overlaps':>8} "
          f"{'undersized':>10} {'unfolded':>8} {'split':>5} {'wall s':>7}")
    for name in args.meshes or MESHES:
        path = Path(name) if Path(name).exists() else DATA / name
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, "-m", "papertemplates", "fab", str(path), "--profile", args.profile, "-o", tmp]
            for s in sets:
                cmd += ["--set", s]
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False, env=env)
            wall = time.perf_counter() - t0
            if proc.returncode:
                print(f"{path.name}: fab failed: {proc.stderr.strip().splitlines()[-1:]}")
                continue
            data = json.loads(next(Path(tmp).glob("*.json")).read_text())
        n_seams = len(data["seams"])
        n_tabless = len(data["tabless"])
        pieces = len(data["templates"])
        print(f"{path.stem:18} {pieces:>6} {len(data['sheets']):>5} {n_seams:>6} "
              f"{n_tabless:>5} ({100 * n_tabless / max(n_seams, 1):4.1f}%) {tab_overlaps(data):>8} "
              f"{undersized(data, profile.tabs.min_length, profile.tabs.min_width):>10} "
              f"{data['unfolded_templates']:>8} {data['split_templates']:>5} {wall:>7.1f}"
              f"  (load {os.getloadavg()[0]:.1f})", flush=True)


if __name__ == "__main__":
    main()
