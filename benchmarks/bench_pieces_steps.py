"""Pieces and tab-less seams at fixed optimizer steps, with optimizer constants overridden (issue 9).

    python benchmarks/bench_pieces_steps.py MESH HEIGHT STEPS [--seeds 0,1,2] [NAME=VALUE ...]

e.g. ``python benchmarks/bench_pieces_steps.py dino-mc5492.obj 200mm 1000 SHORT_WEIGHT=1 CANDIDATES=1``.
Runs ``fabricate()`` in this process (profile a4-print, the model HEIGHT tall) with the optimizer
on one worker for exactly STEPS steps (PAPERTEMPLATES_OPTIMIZE_STEPS), so the nets do not depend
on the machine's load. NAME is a module constant of papertemplates.optimize.pieces,
papertemplates.fabricate.build, papertemplates.optimize.search or papertemplates.optimize.repair
(in that order of lookup), e.g. SHORT_WEIGHT, POOL, CANDIDATES, REPAIR_SHORT_WEIGHT. Prints per
seed: pieces, templates unfolded / split / merged, seams, tab-less seams (shorter than
tabs.min_length, or with no room), pages, the process's CPU seconds, those of the candidates'
judge, and which candidate fab kept. Asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from papertemplates.config import load_profile  # noqa: E402
from papertemplates.fabricate import build  # noqa: E402
from papertemplates.mesh import load_mesh  # noqa: E402
from papertemplates.optimize import pieces, repair, search  # noqa: E402

DATA = ROOT / "tests" / "data"


def override(assignments: list[str]) -> None:
    for kv in assignments:
        name, value = kv.split("=", 1)
        mod = next((m for m in (pieces, build, search, repair) if hasattr(m, name)), None)
        if mod is None:
            raise SystemExit(f"{name}: no such constant in optimize.pieces, fabricate.build, optimize.search "
                             "or optimize.repair")
        kind = type(getattr(mod, name))
        # bool('False') is True: a switch is spelt 0/1 or false/true
        setattr(mod, name, value.lower() in ('1', 'true') if kind is bool else kind(value))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh")
    ap.add_argument("height")
    ap.add_argument("steps", type=int)
    ap.add_argument("--seeds", default="0")
    ap.add_argument("constants", nargs="*")
    args = ap.parse_intermixed_args()
    override(args.constants)
    os.environ["PAPERTEMPLATES_OPTIMIZE_STEPS"] = str(args.steps)
    judge_cpu = [0.0]
    judge = build._fewest_pieces

    def timed(*a, **k):
        t = time.process_time()
        try:
            return judge(*a, **k)
        finally:
            judge_cpu[0] += time.process_time() - t

    build._fewest_pieces = timed
    path = Path(args.mesh) if Path(args.mesh).exists() else DATA / args.mesh
    mesh = load_mesh(path)
    print(f"{path.stem} {args.height} {args.steps} steps {' '.join(args.constants)}; "
          f"load average {os.getloadavg()[0]:.1f}")
    for seed in args.seeds.split(","):
        profile = load_profile("a4-print", [f"model.height={args.height}", f"unfold.seed={seed}"])
        judge_cpu[0] = 0.0
        c0 = time.process_time()
        res = build.fabricate(mesh, profile)
        cpu = time.process_time() - c0
        fab, roles, mm = res.fabrication, res.roles, res.mesh
        ids = np.asarray(fab.tabless, dtype=np.int64)
        short = int((mm.edge_length[roles.seam_edge[ids - 1]] < profile.tabs.min_length).sum()) if len(ids) else 0
        n_seams = len(roles.seam_edge)
        st, s = res.stats, res.net.settings
        print(f"  seed {seed}: pieces {len(st.placements)} (unfolded {st.unfolded_templates}, split "
              f"{st.split_templates}, merged {st.merged_templates}), seams {n_seams}, tab-less {len(ids)} "
              f"({100 * len(ids) / max(n_seams, 1):.1f} %: {short} short, {len(ids) - short} no room), "
              f"pages {len(fab.sheets)}, CPU {cpu:.1f} s (judge {judge_cpu[0]:.1f} s), kept candidate "
              f"{s.get('candidate', 0)} of {s.get('candidates', 1)}", flush=True)


if __name__ == "__main__":
    main()
