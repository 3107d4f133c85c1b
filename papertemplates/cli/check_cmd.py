"""``papertemplates check``: verify a net JSON against its mesh."""

from __future__ import annotations

import argparse
import json
import os
import shlex


def register(sub) -> None:
    p = sub.add_parser("check", help="check a net JSON against its mesh (every invariant)",
                       description="Check that NET is a valid net of MESH: every face once, true edge "
                                   "lengths, no mirrored face, no overlap, inside the sheet, metrics right.")
    p.add_argument("mesh", metavar="MESH")
    p.add_argument("net", metavar="NET", help="net JSON written by unfold or fab (a net of a simplified mesh "
                                              "checks against the NAME-simplified.obj written beside it)")
    p.set_defaults(run=run)


def _sha256(path: str) -> str | None:
    import hashlib

    try:
        with open(path, "rb") as fh:
            return hashlib.sha256(fh.read()).hexdigest()
    except OSError:
        return None


def run(args: argparse.Namespace) -> int:
    from ..errors import NetError
    from ..mesh import load_mesh
    from ..unfold.check import net_problems
    from ..unfold.net import file_vertex_problems, net_from_dict

    mesh = load_mesh(args.mesh)
    try:
        with open(args.net, "rb") as fh:
            data = json.load(fh)
    except FileNotFoundError:
        raise NetError(f"{args.net}: no such file") from None
    except (OSError, ValueError) as exc:
        raise NetError(f"{args.net}: not a JSON file ({exc})") from None
    net = net_from_dict(data, where=args.net)
    simplified = data.get("simplified") if isinstance(data, dict) else None
    if not isinstance(simplified, dict) and isinstance(data, dict):
        simplified = data.get("unfolded_mesh")      # slivers removed: the mesh unfolded has its own OBJ
    if isinstance(simplified, dict) and net.n_faces != mesh.n_faces:
        # the net of a simplified mesh: say which file it was made from
        obj = os.path.join(os.path.dirname(args.net) or ".", str(simplified.get("file", "")))
        print(f"FAIL {args.net} was made from the simplified mesh {simplified.get('file')} ({net.n_faces} faces), "
              f"not from {args.mesh} ({mesh.n_faces} faces); check it with: "
              f"papertemplates check {shlex.quote(obj)} {shlex.quote(args.net)}")
        return 1
    scale = data.get("scale") if isinstance(data, dict) else None
    if scale is not None:
        # a fab net is in mm: its `scale` is mm per mesh unit
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not scale > 0:
            raise NetError(f"{args.net}: scale: expected a positive number (mm per mesh unit), got {scale!r}")
        import numpy as np

        from ..fabricate.scale import MODEL_MM, scaled_mesh

        across = float(np.ptp(mesh.vertices, axis=0).max()) * float(scale)
        if not MODEL_MM[0] <= across <= MODEL_MM[1]:
            # fab builds models of this size only; at 1e-300 mm every face collapses and checks 'fine'
            raise NetError(f"{args.net}: scale {float(scale):.3g} makes the model {across:.3g} mm across, not "
                           f"between {MODEL_MM[0]:g} and {MODEL_MM[1]:g} mm: not a net papertemplates fab writes")
        mesh = scaled_mesh(mesh, float(scale))
    problems = net_problems(mesh, net) + file_vertex_problems(mesh, data, where=args.net)
    if problems:
        for p in problems:
            print(f"FAIL {p}")
        return 1
    unit = f" mm (scale {float(scale):.4g} mm per unit)" if scale is not None else ""
    indexed = any(isinstance(t, dict) and "file_vertices" in t for t in data.get("templates", []))
    print(f"OK {args.net}: {len(net.templates)} templates, {net.metrics.sheets} sheets, "
          f"boundary {net.metrics.boundary_length:.4f}{unit}; every invariant holds"
          + ("; its file vertex indices match the file" if indexed else ""))
    if isinstance(simplified, dict) and simplified.get("sha256"):
        same = _sha256(args.mesh) == simplified["sha256"]
        print(f"   {args.mesh} is {'the' if same else 'not byte for byte the'} simplified mesh the net names "
              f"({simplified.get('file')})")
    return 0
