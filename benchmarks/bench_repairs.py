"""Fabrication's repairs on a fixed net (issue 9): pieces, tab-less seams and CPU per step.

    python benchmarks/bench_repairs.py MESH [--height 200mm] [--strategy 1]
    python benchmarks/bench_repairs.py MESH --height 200mm --capture net.pkl   # optimizer net, saved
    python benchmarks/bench_repairs.py MESH --height 200mm --net net.pkl       # that net replayed

Runs `fabricate()` (a4-print) with the unfolding fixed: the paper's strategy, or an optimizer net
captured once and replayed, so two versions of the fabrication see the same templates. Prints the
CPU seconds (time.process_time) of the tab steps, the pieces and the tab-less seams; asserts
nothing. The pickle holds a `Net` of this version of the code: capture and replay with the same
checkout of `papertemplates/unfold` and `optimize`.
"""

from __future__ import annotations

import argparse
import pickle
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import papertemplates.fabricate.build as build  # noqa: E402
from papertemplates.config import load_profile  # noqa: E402
from papertemplates.mesh import load_mesh  # noqa: E402

#: the steps timed, by name (a step a version lacks is skipped)
STEPS = ["_tab_net", "_retab", "_split_for_tabs", "_merge_small", "_move_for_tabs", "_placements", "_sheets"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh")
    ap.add_argument("--height", default="200mm")
    ap.add_argument("--strategy", default="1", help="1 or 2 (ignored with --net / --capture)")
    ap.add_argument("--capture", help="run the optimizer (30 s budget) and save its net here")
    ap.add_argument("--net", help="replay this captured net")
    args = ap.parse_args()
    sets = [f"model.height={args.height}"]
    if not (args.capture or args.net):
        sets.append(f"unfold.strategy={args.strategy}")
    profile = load_profile("a4-print", sets)
    captured = {}
    if args.net:
        with open(args.net, "rb") as fh:
            net = pickle.load(fh)
        build._unfold = lambda mm, sheet, profile, notes, progress=None: net
    elif args.capture:
        unfold = build._unfold

        def keep(*a, **k):
            captured["net"] = unfold(*a, **k)
            return captured["net"]
        build._unfold = keep
    spent: dict[str, list] = defaultdict(lambda: [0, 0.0])
    for name in STEPS:
        fn = getattr(build, name, None)
        if fn is None:
            continue

        def timed(*a, _fn=fn, _name=name, **k):
            t = time.process_time()
            try:
                return _fn(*a, **k)
            finally:
                spent[_name][0] += 1
                spent[_name][1] += time.process_time() - t
        setattr(build, name, timed)
    t0 = time.process_time()
    result = build.fabricate(load_mesh(args.mesh), profile)
    total = time.process_time() - t0
    if args.capture:
        with open(args.capture, "wb") as fh:
            pickle.dump(captured["net"], fh)
    for name, (calls, cpu) in spent.items():
        print(f"{name:16} {calls:3d} calls {cpu:6.2f} s CPU")
    print(f"{Path(args.mesh).stem} {args.height}: {len(result.net.templates)} pieces, "
          f"{len(result.fabrication.tabless)} tab-less seams, fabricate {total:.2f} s CPU")


if __name__ == "__main__":
    main()
