"""Why seams stay without a tab (issue 9, session 11): fab's net and tabs, then each tab-less seam
at least tabs.min_length long classified by what blocks its smallest tab on each side.

    PAPERTEMPLATES_OPTIMIZE_STEPS=1500 python benchmarks/tabless_why.py dino-mc5492.obj [--height 200mm] [--set K=V]

For each such seam and side: the smallest tab (min_length x min_width, the steepest side angle)
slid along the seam in 0.1 mm steps; whether some position is free of faces (so only tabs block
it), and what blocks the centred one (a face of its own template, a tab). Prints counts, asserts
nothing. The optimizer's candidates (at fixed steps) are cached in /tmp keyed by mesh, height and steps.
"""

from __future__ import annotations

import argparse
import os
import pickle
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from papertemplates.config import load_profile  # noqa: E402
from papertemplates.fabricate import build  # noqa: E402
from papertemplates.fabricate import tabs as T  # noqa: E402
from papertemplates.fabricate.scale import model_scale, scaled_mesh  # noqa: E402
from papertemplates.geometry import polygons_apart  # noqa: E402
from papertemplates.mesh import load_mesh  # noqa: E402
from papertemplates.tolerance import TOL  # noqa: E402

DATA = ROOT / "tests" / "data"


def net_of(path: Path, profile, steps: str):
    key = Path("/tmp") / f"tabless_why-{path.stem}-{profile.model.height}-{steps}-seed{profile.unfold.seed}.pkl"
    mesh = load_mesh(path)
    factor = model_scale(mesh, profile.model, profile.source)
    mm, _ = build._clean_mesh(scaled_mesh(mesh, factor), profile, [])
    sheet = build.unfolding_sheet(profile)
    eps = TOL.length("overlap", max(profile.paper.width, profile.paper.height))
    # the optimizer's candidates are cached, the judge (which places tabs) runs every time
    import papertemplates.optimize as opt

    search = opt.optimize_candidates

    def cached(*args, **kwargs):
        if key.exists() and steps != "default":
            return pickle.loads(key.read_bytes())
        got = search(*args, **kwargs)
        key.write_bytes(pickle.dumps(got))
        return got

    opt.optimize_candidates = cached
    try:
        net, judged = build._unfold(mm, sheet, profile, [], None, eps, TOL)
    finally:
        opt.optimize_candidates = search
    return mm, sheet, eps, net, judged


def classify(mm, tabbed, tabs, eps):
    """Counter of (side0 verdict, side1 verdict) over tab-less seams >= min_length."""
    roles, fp, ft = tabbed.roles, tabbed.fp, tabbed.ft
    a, b, length, nrm = T._side_frames(roles, fp)
    obstacles = T._face_obstacles(mm, ft, fp, tabs)
    for t in tabbed.tabs:
        obstacles.add_tab(t)
    out = Counter()
    steep = 1.0 / np.tan(np.radians(T.STEEP_SIDES[-1]))
    w = tabs.min_width + T.SIZE_SLACK
    L = tabs.min_length + T.SIZE_SLACK
    for seam in tabbed.tabless:
        qs = np.nonzero(roles.side_seam == seam)[0]
        if mm.edge_length[roles.seam_edge[seam - 1]] < tabs.min_length:
            out["short"] += 1
            continue
        same = len(qs) == 2 and ft[roles.side_face[qs[0]]] == ft[roles.side_face[qs[1]]]
        verdicts = []
        for q in qs.tolist():
            f, t = int(roles.side_face[q]), int(ft[roles.side_face[q]])
            n = length[q]
            best = "face"
            positions = np.arange(0.0, n - L + 1e-9, 0.1)
            for s0 in positions:
                poly = T._trapezoid(a[q], b[q], nrm[q], (w, s0, n - L - s0, steep * w, steep * w)).tolist()
                box = T._box(poly)
                kinds = set()
                for k in obstacles.near(t, box, eps, f):
                    other = obstacles.lists[k]
                    if not polygons_apart(poly, other, eps) or T._corner_conflict(poly, other, eps):
                        kinds.add("face" if obstacles.face[k] >= 0 else "tab")
                if not kinds:
                    best = "free"
                    break
                if "face" not in kinds:
                    best = "tab"
            verdicts.append(best)
        out[("slit" if same else "between",) + tuple(sorted(verdicts))] += 1
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("meshes", nargs="+")
    ap.add_argument("--height", default="200mm")
    ap.add_argument("--profile", default="a4-print")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="KEY=VALUE, e.g. unfold.strategy=1")
    args = ap.parse_args()
    profile = load_profile(args.profile, [f"model.height={args.height}", *args.sets])
    steps = os.environ.get(build.STEPS_ENV) or "default"
    for name in args.meshes:
        path = Path(name) if Path(name).exists() else DATA / name
        mm, sheet, eps, net, judged = net_of(path, profile, steps)
        c0 = time.process_time()
        notes: list[str] = []
        tabbed = build._tabbed_templates(mm, net, sheet, profile, eps, TOL, notes, judged)
        cpu = time.process_time() - c0
        print(f"{path.stem} {args.height} steps {steps}: unfolded {len(net.templates)}, pieces "
              f"{len(tabbed.templates)} (split {tabbed.n_split}, merged {tabbed.n_merged}, moved {tabbed.n_moved}), "
              f"seams {len(tabbed.roles.seam_edge)}, tab-less {len(tabbed.tabless)} "
              f"({100 * len(tabbed.tabless) / max(1, len(tabbed.roles.seam_edge)):.1f} %); tab steps {cpu:.2f} CPU s")
        for k, v in sorted(classify(mm, tabbed, profile.tabs, eps).items(), key=lambda kv: -kv[1]):
            print(f"  {v:4d}  {k}")


if __name__ == "__main__":
    main()
