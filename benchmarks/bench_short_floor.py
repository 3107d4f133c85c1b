"""The floor of seams too short for a tab (issue 9): `papertemplates.optimize.floor` on the mesh
`fab` unfolds (scaled to --height, narrow faces removed as ``model.sliver_width`` says).

    python benchmarks/bench_short_floor.py [--height 200mm] [--profile a4-print] [MESH ...]

Prints the short edges, the vertices whose every edge is short, and the fewest short seams any
net / a net without short slits (the optimizer's rule) / to break the cycles of short edges
cuts, and the best bound as a share of a net's seams (at least edges less faces). Asserts nothing.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from papertemplates.config import load_profile  # noqa: E402
from papertemplates.fabricate.build import _clean_mesh  # noqa: E402
from papertemplates.fabricate.scale import model_scale, scaled_mesh  # noqa: E402
from papertemplates.fabricate.tabs import PULL_BACK, STEEP_SIDES  # noqa: E402
from papertemplates.mesh import load_mesh  # noqa: E402
from papertemplates.optimize import TabRoom  # noqa: E402
from papertemplates.optimize.floor import short_seam_floor  # noqa: E402
from papertemplates.tolerance import TOL  # noqa: E402

DATA = ROOT / "tests" / "data"
MESHES = ["sphere56.obj", "bunny-mc1908.obj", "dino-mc5492.obj"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("meshes", nargs="*")
    ap.add_argument("--profile", default="a4-print")
    ap.add_argument("--height", default="200mm")
    args = ap.parse_args()
    profile = load_profile(args.profile, [f"model.height={args.height}"])
    t = profile.tabs
    room = TabRoom.of(t.min_length, t.min_width, max(t.angle, STEEP_SIDES[-1]), PULL_BACK)
    print(f"profile {args.profile}, model.height={args.height}; short: under {room.min_length:g} mm")
    print(f"{'mesh':18} {'faces':>6} {'edges':>6} {'short':>6} {'forced v':>8} {'saddles':>7} "
          f"{'any net':>7} {'no slit':>7} {'cycles':>7} {'seams ~':>7} {'floor %':>7}")
    for name in args.meshes or MESHES:
        path = Path(name) if Path(name).exists() else DATA / name
        mesh = load_mesh(path)
        mm, _ = _clean_mesh(scaled_mesh(mesh, model_scale(mesh, profile.model, profile.source)), profile, [])
        # the fold test's coincidence at the sheet's scale (the search's ctx.coincident)
        gap = TOL.length("coincident", max(profile.paper.width, profile.paper.height))
        f = short_seam_floor(mm, room.min_length, gap)
        n_edges = int((mm.edge_faces >= 2).sum())
        # a net's seams: every edge less the folds of a spanning forest (faces less templates)
        seams = n_edges - mm.n_faces
        print(f"{path.stem:18} {mm.n_faces:>6} {n_edges:>6} {f.short_edges:>6} {f.forced:>8} {f.saddles:>7} "
              f"{f.any_net:>7} {f.no_short_slit:>7} {f.cycles:>7} {seams:>7}+T "
              f"{100 * f.floor / max(seams, 1):>6.1f}%")


if __name__ == "__main__":
    main()
