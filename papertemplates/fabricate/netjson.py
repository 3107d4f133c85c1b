"""The net JSON of a fabricated model: the unfolder's net (placed on the paper, in mm) plus
tabs, folds, seams, labels, sheet placement, tab-less seams and the scale.

Keys of the unfolder's net keep their meaning (``papertemplates check`` reads
them; its mesh must be scaled by ``scale``); everything else is added. Each template's
``file_vertices`` give the file's vertex index of each of its points (see docs/fabrication.md). When the mesh
was simplified first (``model.faces``), ``simplified`` names the OBJ the net was made
from: that is the mesh to check it against.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from ..unfold.net import FileFaces
from .build import FabResult
from .faces import Simplified


def _r(a, nd: int = 4):
    return np.round(np.asarray(a, dtype=np.float64), nd).tolist()


@dataclass(frozen=True, eq=False)
class SimplifiedFile:
    """The simplified mesh as written beside the net: its file name and bytes (an OBJ)."""

    simplified: Simplified
    name: str
    data: bytes


@dataclass(frozen=True)
class UnfoldedMeshFile:
    """The mesh a net was made from when fabrication changed the file's mesh (slivers removed):
    an OBJ in the file's units, written beside the net so ``check`` verifies against it."""

    name: str
    data: bytes
    faces: int


def simplified_to_dict(out: SimplifiedFile) -> dict:
    """The ``simplified`` entry: the OBJ written (name, SHA-256 of its bytes), the face counts,
    what was asked, the topology kept and the shape error (mm at the model's size)."""
    simplified = out.simplified
    s, e, topo = simplified.simplification, simplified.error, simplified.simplification.topology
    return {
        "file": out.name,
        "sha256": hashlib.sha256(out.data).hexdigest(),
        "faces": s.mesh.n_faces,
        "requested": simplified.requested,
        "original_faces": s.original_faces,
        "holes_closed": simplified.holes_closed,
        "holes_open": simplified.holes_open,
        "topology": {"components": topo.components, "boundary_loops": topo.boundary_loops,
                     "euler": topo.euler, "manifold": topo.manifold, "closed": topo.closed},
        "shape_error": {"max_mm": round(e.max, 4), "mean_mm": round(e.mean, 4),
                        "max_percent": round(simplified.percent(e.max), 4),
                        "mean_percent": round(simplified.percent(e.mean), 4),
                        "of": simplified.extent_name, "extent_mm": round(simplified.extent, 4),
                        "samples": e.samples},
        **({"auto": _auto_to_dict(simplified.choice)} if simplified.choice is not None else {}),
    }


def _auto_to_dict(choice) -> dict:
    """How ``model.faces: auto`` chose (:class:`~papertemplates.fabricate.faces.FaceChoice`): the rule,
    and for the error-bounded collapse both label shares it reached, faces laid flat (corners with room
    beside a seam id; corners at a vertex one of whose corners has), and which of them it was taken by."""
    out = {"rule": choice.rule}
    if choice.bounded_faces is not None:
        out["bounded"] = {"faces": choice.bounded_faces,
                          "corners_with_room": round(choice.bounded_share or 0.0, 4),
                          "corners_at_vertex_with_room": round(choice.bounded_points or 0.0, 4),
                          "taken_by": choice.measure}
        if choice.trial_points is not None:
            # what a trial fabrication of it printed (auto takes it by this when the estimates fall short)
            out["bounded"]["fabrication"] = {"corners_at_their_paper_point": round(choice.trial_points, 4),
                                             "seams_on_both_sides": round(choice.trial_both or 0.0, 4)}
    return out


def fabrication_to_dict(result: FabResult, simplified: SimplifiedFile | None = None,
                        unfolded: UnfoldedMeshFile | None = None) -> dict:
    """The net JSON as a dict; `simplified`: the OBJ the net was made from, when it was simplified."""
    fab, mm, net, roles = result.fabrication, result.mesh, result.net, result.roles
    # the file the net checks against: the mesh's own file, or the OBJ written beside the net
    # (simplified or slivers removed), whose vertices and faces are the fabricated mesh's
    written = simplified is not None or unfolded is not None
    data = net.to_dict(FileFaces.own(mm) if written else FileFaces.of(mm))
    data["units"] = "mm"
    data["scale"] = fab.scale
    stats = result.stats
    data.update(stats.to_json())
    placements = {p.template: p for p in stats.placements}
    template_sheet = {}
    for s in fab.sheets:
        for t in s.templates:
            template_sheet[t.index] = s.index
            d = data["templates"][t.index]
            d["outline"] = _r(t.outline)
            d["attaches_to"] = [{"template": a, "seams": list(seams)} for a, seams in t.attaches_to]
            p = placements.get(t.index)
            if p is not None:
                d["placement"] = p.to_json()
    tabs = []
    for s in fab.sheets:
        for tab in s.tabs:
            tabs.append({"seam": tab.seam, "edge": tab.edge, "face": tab.face, "sheet": s.index,
                         "polygon": _r(tab.polygon)})
    data["tabs"] = tabs
    fold_deg = np.degrees(mm.fold_angle[roles.fold_face, roles.fold_side])
    kinds = {}
    for s in fab.sheets:
        for st in s.strokes:
            if st.role in ("mountain", "valley", "flat") and st.edge >= 0:
                kinds[st.edge] = st.role
    data["folds"] = [{"edge": int(e), "faces": [int(f), int(g)], "type": kinds.get(int(e), "flat"),
                      "angle": round(float(a), 4)}
                     for e, f, g, a in zip(roles.fold_edge, roles.fold_face, roles.fold_other, fold_deg)]
    sides: dict[int, list[int]] = {}
    for f, sid in zip(roles.side_face.tolist(), roles.side_seam.tolist()):
        sides.setdefault(sid, []).append(f)
    tab_of = {t["seam"]: t["face"] for t in tabs}
    data["seams"] = [{"id": i + 1, "edge": int(e), "faces": sides.get(i + 1, []),
                      "tab_face": tab_of.get(i + 1, -1)} for i, e in enumerate(roles.seam_edge)]
    data["tabless"] = list(fab.tabless)
    data["sheets"] = [{
        "index": s.index,
        "width": s.width,
        "height": s.height,
        "printable": list(s.printable),
        "templates": [t.index for t in s.templates],
        "registration": s.registration.to_json() if s.registration is not None else None,
        "origin": s.origin.to_json() if s.origin is not None else None,
        "labels": [{"text": lab.text, "x": round(lab.x, 4), "y": round(lab.y, 4), "size": round(lab.size, 4),
                    "angle": round(lab.angle, 3), "role": lab.role, "ambiguous": lab.ambiguous,
                    "face": lab.face, "ref": lab.ref} for lab in s.labels],
        "cuts": [{"points": _r(st.points), "closed": st.closed, "edge": st.edge}
                 for st in s.strokes if st.role == "cut"],
    } for s in fab.sheets]
    data["notes"] = list(result.notes)
    if simplified is not None:
        data["simplified"] = simplified_to_dict(simplified)
    if unfolded is not None:
        data["unfolded_mesh"] = {"file": unfolded.name, "sha256": hashlib.sha256(unfolded.data).hexdigest(),
                                 "faces": unfolded.faces}
    return data


def fabrication_json(result: FabResult, simplified: SimplifiedFile | None = None,
                     unfolded: UnfoldedMeshFile | None = None) -> str:
    return json.dumps(fabrication_to_dict(result, simplified, unfolded), separators=(",", ":"))
