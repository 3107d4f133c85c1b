"""The net: templates of faces placed on sheets, and its JSON form.

Sheet coordinates have their origin at the sheet's top-left corner, x to the
right and y down, in mesh units while unfolding. Every face is stored with its
three vertices in the mesh's vertex order; seen from the printed side each face
runs counter-clockwise, as it does seen from outside a consistently oriented
mesh (so its shoelace area is negative in these y-down coordinates).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import NetError, SheetError
from ..mesh import Mesh

NET_FORMAT = "papertemplates-net"
NET_VERSION = 1


@dataclass(frozen=True)
class Sheet:
    """A w x h sheet, in mesh units while unfolding."""

    width: float
    height: float

    def __post_init__(self):
        for name, v in (("width", self.width), ("height", self.height)):
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise SheetError(f"sheet {name} must be a positive number, got {v!r}")

    @classmethod
    def parse(cls, text: str) -> "Sheet":
        """Read 'WxH' (e.g. '3x2', '0.0681x0.0454', '3 X 2')."""
        m = re.fullmatch(r"\s*([0-9.eE+-]+)\s*[xX*×]\s*([0-9.eE+-]+)\s*", str(text))
        if not m:
            raise SheetError(f"cannot read sheet size {text!r}: write it as WIDTHxHEIGHT, e.g. 3x2")
        try:
            w, h = float(m.group(1)), float(m.group(2))
        except ValueError:
            raise SheetError(f"cannot read sheet size {text!r}: write it as WIDTHxHEIGHT, e.g. 3x2") from None
        if not (np.isfinite(w) and np.isfinite(h) and w > 0 and h > 0):
            raise SheetError(f"sheet size {text!r}: width and height must be positive numbers")
        return cls(w, h)

    def __str__(self) -> str:
        return f"{self.width:g}x{self.height:g}"


@dataclass(frozen=True, eq=False)
class Template:
    """One connected piece of paper.

    Attributes
    ----------
    faces : (k,) int64
      Mesh face indices, in the order they were added (the first is the seed).
    points : (k, 3, 2) float64
      Sheet coordinates of each face's vertices, in mesh vertex order.
    parent : (k,) int64
      Position (in `faces`) of the face each face was unfolded from; -1 for the seed.
    sheet : int
      Index of the sheet the template is printed on.
    rotation : float
      Angle (radians) the unfolding was turned by to fit the sheet.
    """

    faces: np.ndarray
    points: np.ndarray
    parent: np.ndarray
    sheet: int
    rotation: float = 0.0


@dataclass(frozen=True)
class Metrics:
    """The paper's measures of a net (lengths in mesh units)."""

    templates: int
    sheets: int
    #: total 3-D length of the cut edges that have two faces, each seam once
    boundary_length: float
    #: total 3-D length of edges with only one face (holes, open borders)
    open_boundary_length: float
    seams: int
    folds: int


@dataclass(frozen=True)
class SearchRecord:
    """What the optimizer's search says about a net it handed over.

    cost : the search objective's cost of this net (a lower bound of its cost once its tabs are
      placed); None when the net is not the search's own (a fallback to the paper's strategies)
    interrupted : the search was stopped (Ctrl-C) before its budget ran out
    """

    cost: float | None
    interrupted: bool = False


@dataclass(frozen=True, eq=False)
class Net:
    mesh_name: str
    n_faces: int
    sheet: Sheet
    templates: tuple[Template, ...]
    metrics: Metrics
    #: how the net was made, as the JSON and `optimize`'s report give it (fab reads `search`)
    settings: dict = field(default_factory=dict)
    #: faces the paper's queue never reached; they were seeded by the fix
    recovered_seeds: int = 0
    #: the optimizer's word on the net; None for the paper's strategies and nets read from JSON
    search: SearchRecord | None = None

    def face_points(self) -> np.ndarray:
        """(n_faces, 3, 2) float64 sheet points per mesh face (NaN where missing)."""
        out = np.full((self.n_faces, 3, 2), np.nan)
        for t in self.templates:
            out[t.faces] = t.points
        return out

    def face_template(self) -> np.ndarray:
        """(n_faces,) int64 template index per face (-1 where missing)."""
        out = np.full(self.n_faces, -1, dtype=np.int64)
        for i, t in enumerate(self.templates):
            out[t.faces] = i
        return out

    def face_sheet(self) -> np.ndarray:
        """(n_faces,) int64 sheet index per face (-1 where missing)."""
        out = np.full(self.n_faces, -1, dtype=np.int64)
        for t in self.templates:
            out[t.faces] = t.sheet
        return out

    def to_dict(self, file: FileFaces | None = None) -> dict:
        """The JSON form; with `file`, each template also gets ``file_vertices`` (the file's vertex
        index of each point) and ``mesh.flipped`` lists the faces whose winding was reversed."""
        data: dict[str, Any] = {
            "format": NET_FORMAT,
            "version": NET_VERSION,
            "mesh": {"name": self.mesh_name, "faces": self.n_faces},
            "sheet": {"width": self.sheet.width, "height": self.sheet.height},
            "settings": dict(self.settings),
            "templates": [
                {
                    "index": i,
                    "sheet": int(t.sheet),
                    "faces": t.faces.tolist(),
                    "parent": t.parent.tolist(),
                    "rotation": float(t.rotation),
                    "points": t.points.tolist(),
                }
                for i, t in enumerate(self.templates)
            ],
            "metrics": {
                "templates": self.metrics.templates,
                "sheets": self.metrics.sheets,
                "boundary_length": self.metrics.boundary_length,
                "open_boundary_length": self.metrics.open_boundary_length,
                "seams": self.metrics.seams,
                "folds": self.metrics.folds,
                "recovered_seeds": self.recovered_seeds,
            },
        }
        if file is not None:
            data["mesh"]["flipped"] = np.nonzero(file.flipped)[0].tolist()
            for d, t in zip(data["templates"], self.templates):
                d["file_vertices"] = file.faces[t.faces].tolist()
        return data

    def to_json(self, file: FileFaces | None = None) -> str:
        return json.dumps(self.to_dict(file), separators=(",", ":"))


@dataclass(frozen=True, eq=False)
class FileFaces:
    """Each face's vertices as numbered in the mesh file, in the order the net's points run.

    faces : (f, 3) int64, ``faces[f, j]`` the file's (0-based) vertex at point j of face f
    flipped : (f,) bool, faces whose points run against the file's face line (winding reversed)
    """

    faces: np.ndarray
    flipped: np.ndarray

    @classmethod
    def of(cls, mesh: Mesh) -> FileFaces:
        """The file's numbering as `mesh` keeps it (its own faces when it was built from arrays
        without one)."""
        faces = mesh.file_faces if mesh.file_faces is not None else mesh.faces
        flipped = mesh.flipped if mesh.flipped is not None else np.zeros(mesh.n_faces, dtype=bool)
        return cls(np.asarray(faces, dtype=np.int64), np.asarray(flipped, dtype=bool))

    @classmethod
    def own(cls, mesh: Mesh) -> FileFaces:
        """`mesh`'s own faces: for a mesh written to a file of its own (vertices and faces in
        order), whose winding is then the file's."""
        return cls(np.asarray(mesh.faces, dtype=np.int64), np.zeros(mesh.n_faces, dtype=bool))


def file_vertex_problems(mesh: Mesh, data: dict, where: str = "net", limit: int = 20) -> list[str]:
    """What is wrong with a net JSON's ``file_vertices`` and ``mesh.flipped`` against `mesh`
    (the file it checks against); [] when they match or the net has none."""
    file = FileFaces.of(mesh)
    problems: list[str] = []
    for i, t in enumerate(data.get("templates", [])):
        if not isinstance(t, dict) or "file_vertices" not in t:
            continue
        faces = _indices(t.get("faces"), f"{where}: templates[{i}].faces")
        given = t["file_vertices"]
        if not (isinstance(given, list) and len(given) == len(faces)
                and all(isinstance(r, list) and len(r) == 3 for r in given)):
            problems.append(f"{where}: templates[{i}].file_vertices: expected {len(faces)} rows of 3 vertex "
                            f"indices (one row per face), got {str(given)[:60]}")
            continue
        rows = _indices([v for r in given for v in r], f"{where}: templates[{i}].file_vertices").reshape(-1, 3)
        if len(faces) and (faces.min() < 0 or faces.max() >= mesh.n_faces):
            continue                                  # net_problems names the bad face
        bad = np.nonzero((rows != file.faces[faces]).any(axis=1))[0]
        for k in bad[: max(0, limit - len(problems))].tolist():
            f = int(faces[k])
            problems.append(f"{where}: templates[{i}].file_vertices: face {f} lists file vertices "
                            f"{rows[k].tolist()}, but its points run over file vertices "
                            f"{file.faces[f].tolist()}: the net was not made from this file")
    flipped = data.get("mesh", {}).get("flipped") if isinstance(data.get("mesh"), dict) else None
    if flipped is not None:
        got = set(_indices(flipped, f"{where}: mesh.flipped").tolist())
        want = set(np.nonzero(file.flipped)[0].tolist())
        if got != want:
            diff = sorted(got ^ want)
            problems.append(f"{where}: mesh.flipped: faces {diff[:12]} differ from the faces this file has "
                            f"wound against the rest ({len(want)} faces)")
    return problems[:limit]


def _indices(values, where: str) -> np.ndarray:
    """(k,) int64 from a JSON list of whole numbers; anything else (1e30, 2**70, 'x') is a NetError."""
    if not isinstance(values, list) or not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        raise NetError(f"{where}: expected a list of whole numbers (face positions), got "
                       f"{str(values)[:60]}")
    if values and max(abs(v) for v in values) >= 1 << 53:
        raise NetError(f"{where}: index {max(values, key=abs)} is out of range")
    return np.asarray(values, dtype=np.int64).reshape(-1)


def net_from_dict(data: dict, where: str = "net") -> Net:
    """Read a net written by :meth:`Net.to_dict` (extra keys are ignored)."""
    try:
        sheet = Sheet(float(data["sheet"]["width"]), float(data["sheet"]["height"]))
        templates = []
        for i, t in enumerate(data["templates"]):
            faces = _indices(t["faces"], f"{where}: templates[{i}].faces")
            points = np.asarray(t["points"], dtype=np.float64).reshape(len(faces), 3, 2)
            parent = _indices(t.get("parent", [-1] * len(faces)), f"{where}: templates[{i}].parent")
            templates.append(Template(faces, points, parent, int(t["sheet"]), float(t.get("rotation", 0.0))))
        m = data["metrics"]
        metrics = Metrics(
            templates=int(m["templates"]),
            sheets=int(m["sheets"]),
            boundary_length=float(m["boundary_length"]),
            open_boundary_length=float(m.get("open_boundary_length", 0.0)),
            seams=int(m.get("seams", -1)),
            folds=int(m.get("folds", -1)),
        )
        n_faces = int(data.get("mesh", {}).get("faces", sum(len(t.faces) for t in templates)))
        name = str(data.get("mesh", {}).get("name", "mesh"))
    except (KeyError, TypeError, ValueError, OverflowError) as exc:
        raise NetError(f"{where}: not a papertemplates net ({type(exc).__name__}: {exc})") from exc
    return Net(name, n_faces, sheet, tuple(templates), metrics, dict(data.get("settings", {})),
               int(data.get("metrics", {}).get("recovered_seeds", 0)))
