"""Seam ids and vertex labels on auto's error-bounded collapse, fabricated at fixed optimizer steps
over several seeds, and why each seam id that is missing on a side is missing (prints numbers,
asserts nothing).

    python benchmarks/bench_seam_ids.py [--height 200mm] [--steps 200] [--seeds 0,1,2,3,4] [--save F.obj] [MESH]
    python benchmarks/bench_seam_ids.py --mesh F.obj [...]     # a mesh saved before (no auto search)

The mesh is ``model.faces: auto``'s collapse (:meth:`papertemplates.fabricate.faces._Candidates.get_bounded`,
whether auto takes it or not); it is fabricated with ``model.faces=auto`` in the profile, as ``fab``
fabricates a simplified model. Per seed: templates, vertex labels in their own corner, corners with a
label at their paper point (on tabs), seam-id copies, seams with their id on both sides, tabs, ids
on tabs, and the process's CPU seconds; then each missing side: the seam, its face, the seam's
length, how many seam sides the face has, its incircle radius (mm), and whether the side has the
tab (its hinge length), the tab is across, or the seam has none.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from papertemplates.config import load_profile  # noqa: E402
from papertemplates.fabricate.build import fabricate  # noqa: E402
from papertemplates.fabricate.faces import choose_faces  # noqa: E402
from papertemplates.fabricate.tabs import tab_size  # noqa: E402
from papertemplates.mesh import load_mesh  # noqa: E402
from papertemplates.simplify import close_holes  # noqa: E402


def collapse(path: Path, height: str):
    prof = load_profile("a4-print", [f"model.height={height}", "model.faces=auto"])
    t0 = time.process_time()
    choice, cand = choose_faces(close_holes(load_mesh(path)).mesh, prof)
    bounded = cand.get_bounded(choice.labels_count)
    if bounded is None:
        raise SystemExit(f"{path.name}: auto makes no error-bounded collapse here")
    print(f"{path.name}: auto chose {choice.faces} faces ({choice.rule}, {choice.measure}); the collapse "
          f"{bounded[0].mesh.n_faces} faces, {time.process_time() - t0:.1f} s CPU")
    return bounded[0].mesh


def inradius(mm) -> np.ndarray:
    tri = mm.vertices[mm.faces]
    side = np.linalg.norm(np.roll(tri, -1, axis=1) - tri, axis=2)
    s = side.sum(1) / 2
    area = np.sqrt(np.maximum(s * np.prod(s[:, None] - side, axis=1), 0))
    return area / s


def report(mesh, height: str, seed: int, steps: int) -> None:
    prof = load_profile("a4-print", [f"model.height={height}", f"unfold.seed={seed}", "model.faces=auto"])
    t0 = time.process_time()
    # the environment's fixed steps (not fabricate's own argument): the same script runs on older code
    os.environ["PAPERTEMPLATES_OPTIMIZE_STEPS"] = str(steps)
    with contextlib.redirect_stdout(io.StringIO()):
        res = fabricate(mesh, prof)
    cpu = time.process_time() - t0
    lab, roles, mm = res.stats.labels, res.roles, res.mesh
    tabs = [t for sh in res.fabrication.sheets for t in sh.tabs]
    tab_at = {(t.seam, t.face): t for t in tabs}
    on_tabs = sum(1 for sh in res.fabrication.sheets for x in sh.labels if x.role == "edge" and x.face < 0)
    both = lab.seams_on_both_sides
    print(f"seed {seed}: {sum(len(s.templates) for s in res.fabrication.sheets)} templates, own "
          f"{lab.vertex.kept_percent:.1f} %, at paper point {lab.vertex_points.kept_percent:.1f} % "
          f"({lab.vertex_on_tabs} on tabs), seam-id copies {lab.edge.kept_percent:.1f} %, both sides "
          f"{both.kept_percent:.1f} % ({both.dropped} of {both.total} on one side), {len(tabs)} tabs, "
          f"{on_tabs} ids on tabs, {cpu:.1f} s CPU", flush=True)
    sides = np.bincount(roles.side_face, minlength=mm.n_faces)
    r = inradius(mm)
    for seam, f in lab.dropped_edge:
        length = float(mm.edge_length[roles.seam_edge[seam - 1]])
        tab = tab_at.get((seam, f))
        across = [t for (s, g), t in tab_at.items() if s == seam and g != f]
        why = (f"tab here (hinge {tab_size(tab.polygon)[0]:.1f} mm)" if tab is not None
               else f"tab across (face {across[0].face})" if across else "tab-less")
        print(f"  seam {seam} face {f}: {length:.1f} mm, {sides[f]} seam sides, incircle {r[f]:.2f} mm, {why}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh", nargs="?", default="dino-mc5492.obj")
    ap.add_argument("--height", default="200mm")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--save", help="write the collapse as OBJ here")
    ap.add_argument("--mesh", dest="saved", help="a collapse saved before: fabricate it, no auto search")
    args = ap.parse_args()
    if args.saved:
        mesh = load_mesh(args.saved)
    else:
        path = Path(args.mesh) if Path(args.mesh).exists() else ROOT / "tests" / "data" / args.mesh
        mesh = collapse(path, args.height)
        if args.save:
            Path(args.save).write_text("".join(f"v {x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in mesh.vertices)
                                       + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in mesh.faces))
    for seed in (int(s) for s in args.seeds.split(",")):
        report(mesh, args.height, seed, args.steps)


if __name__ == "__main__":
    main()
