"""What fabrication hands to the writers: sheets of paper in millimetres.

Everything is float64 mm on the paper, origin at the paper's top-left corner,
x right, y down. Frozen dataclasses; the writers (render/, plot/) read these and
nothing else of the earlier stages.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..look import FacePaint


@dataclass(frozen=True, eq=False)
class Stroke:
    """A line on the sheet.

    points : (n, 2) float64 mm
    role : one of papertemplates.drawing.STROKE_ROLES
    edge : mesh edge index this stroke draws (-1 for outlines, marks, decoration)
    angle : fold angle in degrees for fold strokes (0 otherwise)
    """

    points: np.ndarray
    closed: bool
    role: str
    edge: int = -1
    angle: float = 0.0


@dataclass(frozen=True, eq=False)
class Fill:
    """A filled polygon: a glue tab, a registration square. points : (n, 2) float64 mm"""

    points: np.ndarray
    role: str


@dataclass(frozen=True)
class Label:
    """Text on the sheet (see papertemplates.drawing.Backend.text for the anchor)."""

    text: str
    x: float
    y: float
    size: float
    angle: float
    role: str              # 'vertex', 'edge', 'template', 'header', 'legend', 'note'
    anchor: str = "middle"
    #: marked ids that read the same upside down (6/9) carry a dot or underline
    ambiguous: bool = False
    #: mesh face the label sits in (-1: on a tab, or not in a face)
    face: int = -1
    #: what the label names: the vertex index ('vertex'), the seam id ('edge'),
    #: the template index ('template'); -1 otherwise
    ref: int = -1


@dataclass(frozen=True, eq=False)
class Tab:
    """A glue tab on one side of a seam.

    seam : edge-match id printed on both sides of the seam
    edge : mesh edge index
    face : the face the tab is attached to
    polygon : (4, 2) float64 mm, trapezoid, first two points on the seam edge
    """

    seam: int
    edge: int
    face: int
    polygon: np.ndarray


@dataclass(frozen=True, eq=False)
class FabTemplate:
    """One template as printed.

    index : build-order number (templates are glued in this order)
    faces : (k,) int64 mesh faces
    points : (k, 3, 2) float64 mm, each face's vertices in mesh vertex order
    outline : (n, 2) float64 mm, the closed outer cut path with the tabs joined in
    attaches_to : earlier templates this one is glued onto, with the seam ids
    """

    index: int
    faces: np.ndarray
    points: np.ndarray
    outline: np.ndarray
    attaches_to: tuple[tuple[int, tuple[int, ...]], ...] = ()


@dataclass(frozen=True)
class RegistrationFrame:
    """Print-and-cut marks (Silhouette style) on one sheet and the frame the cutter then counts in.

    All lengths mm on the paper (origin top-left, y down).

    origin : (x, y) the outer corner of the filled square at the top left: the cutter's 0,0
      once it has found the marks
    width, height : from ``origin`` to the outer edges of the top-right and bottom-left marks
    margin : the marks' outer edges from the paper edges
    square, arm, stroke : side of the square, arm length and line width of the L marks
    keepout : rectangles (x0, y0, x1, y1) that nothing else is printed in
    """

    origin: tuple[float, float]
    width: float
    height: float
    margin: float
    square: float
    arm: float
    stroke: float
    keepout: tuple[tuple[float, float, float, float], ...]
    style: str = "silhouette"

    @property
    def mark_distance(self) -> tuple[float, float]:
        """(across, down) mm from ``origin`` to the far L marks' stroke centre lines.

        What a Silhouette is told in ``TB23``: inkscape-silhouette measures mark to mark
        ignoring the stroke (its L marks are centred on the corner), and ours have their
        outer edges there, so half a stroke less.
        """
        return (self.width - self.stroke / 2.0, self.height - self.stroke / 2.0)

    def to_json(self) -> dict:
        """The JSON form (``sheets[k].registration``); ``inset``/``size`` repeat the profile's names."""
        return {"style": self.style, "origin": [self.origin[0], self.origin[1]], "width": self.width,
                "height": self.height, "mark_distance": list(self.mark_distance), "margin": self.margin,
                "inset": self.margin, "square": self.square, "size": self.square, "arm": self.arm,
                "stroke": self.stroke, "keepout": [list(k) for k in self.keepout]}


@dataclass(frozen=True)
class SheetOrigin:
    """Where a device that reads no marks counts from on this sheet: printed as the origin mark.

    All positions mm on the paper (origin top-left, y down).

    device : the device's name
    corner : (x, y) the paper corner the device counts from (the one the origin mark points at)
    point : (x, y) the device's 0,0 on the paper (may lie outside what a printer reaches)
    axes : page directions (unit vectors) of the device's first and second coordinate
    label : a few words printed beside the mark
    load : how the sheet goes into the device, one sentence (``fab`` says it too)
    """

    device: str
    corner: tuple[float, float]
    point: tuple[float, float]
    axes: tuple[tuple[float, float], tuple[float, float]]
    label: str
    load: str

    def to_json(self) -> dict:
        return {"device": self.device, "corner": list(self.corner), "point": list(self.point),
                "axes": [list(a) for a in self.axes], "label": self.label, "load": self.load}


@dataclass(frozen=True, eq=False)
class FabSheet:
    """One printed (and possibly machine-cut) sheet of paper.

    width, height : paper size in mm
    printable : (x0, y0, x1, y1) mm, the area inside the margins
    strokes : cut outlines and inner cuts, scored folds, registration marks
    fills : tab shading, registration squares
    labels : vertex, edge-match and template labels, header, legend
    """

    index: int
    width: float
    height: float
    printable: tuple[float, float, float, float]
    templates: tuple[FabTemplate, ...]
    tabs: tuple[Tab, ...]
    strokes: tuple[Stroke, ...]
    fills: tuple[Fill, ...]
    labels: tuple[Label, ...]
    #: print-and-cut marks and their frame, for a device that reads them (else None)
    registration: RegistrationFrame | None = None
    #: where the device (one that reads no marks) counts from, for the origin mark (else None)
    origin: SheetOrigin | None = None


@dataclass(frozen=True)
class Paper:
    """The paper the sheets were laid out on: ``size`` as the profile names it ('A4', '300x200mm'),
    width and height mm, printable (x0, y0, x1, y1) mm inside the margins."""

    size: str
    width: float
    height: float
    printable: tuple[float, float, float, float]

    def to_json(self) -> dict:
        return {"size": self.size, "width": self.width, "height": self.height, "printable": list(self.printable)}


@dataclass(frozen=True)
class TemplatePlacement:
    """Where template ``template`` went: its sheet (0-based), its turn (radians) and its offset
    (x, y) mm on the paper."""

    template: int
    sheet: int
    rotation: float
    offset: tuple[float, float]

    def to_json(self) -> dict:
        """The ``templates[k].placement`` entry (the template is the list position)."""
        return {"sheet": self.sheet, "rotation": self.rotation, "offset": list(self.offset)}


@dataclass(frozen=True)
class LabelShare:
    """Of ``total`` labels of one kind the profile asks for, ``kept`` were printed."""

    kept: int
    total: int

    @property
    def dropped(self) -> int:
        return self.total - self.kept

    @property
    def kept_percent(self) -> float:
        return round(100.0 * self.kept / self.total, 2) if self.total else 100.0

    @property
    def dropped_percent(self) -> float:
        return round(100.0 * self.dropped / self.total, 2) if self.total else 0.0

    def to_json(self) -> dict:
        return {"kept": self.kept, "total": self.total, "dropped": self.dropped,
                "kept_percent": self.kept_percent, "dropped_percent": self.dropped_percent}


@dataclass(frozen=True)
class LabelReport:
    """The labels that did not fit, and the shares kept of each kind the profile asks for.

    dropped_vertex : (face, corner) of each vertex label left out
    dropped_edge : (seam id, face) of each seam-id copy left out
    dropped_template : templates whose number found no room
    vertex, edge, template : kept / total of each kind; None when the profile does not print it
    seams_on_both_sides : seams whose id is printed on every side (None without seam ids)
    vertex_points : face corners with a vertex label at their paper point: in their own corner, in
      another face's corner at the same point of the template (the faces fold around it there), or
      on a tab beside it; of the same total as `vertex` (None without vertex labels)
    vertex_on_tabs : vertex labels printed on tabs (not counted in `vertex`, which counts corners)
    unshown_vertex : (face, corner) of each corner no label identifies at its paper point
    """

    dropped_vertex: tuple[tuple[int, int], ...] = ()
    dropped_edge: tuple[tuple[int, int], ...] = ()
    dropped_template: tuple[int, ...] = ()
    vertex: LabelShare | None = None
    edge: LabelShare | None = None
    seams_on_both_sides: LabelShare | None = None
    template: LabelShare | None = None
    vertex_points: LabelShare | None = None
    vertex_on_tabs: int = 0
    unshown_vertex: tuple[tuple[int, int], ...] = ()

    @property
    def n_dropped(self) -> int:
        """Labels left out, all kinds together."""
        return len(self.dropped_vertex) + len(self.dropped_edge) + len(self.dropped_template)

    def dropped_json(self) -> dict:
        """The net JSON's ``dropped_labels``."""
        return {"vertex": [list(v) for v in self.dropped_vertex], "edge": [list(e) for e in self.dropped_edge],
                "template": list(self.dropped_template)}

    def kept_json(self) -> dict:
        """The net JSON's ``labels_kept``: one entry per kind the profile prints."""
        kinds = (("vertex", self.vertex), ("edge", self.edge), ("seams_on_both_sides", self.seams_on_both_sides),
                 ("template", self.template))
        out = {name: share.to_json() for name, share in kinds if share is not None}
        if self.vertex_points is not None:
            out["vertex_points"] = {**self.vertex_points.to_json(), "on_tabs": self.vertex_on_tabs}
        return out


@dataclass(frozen=True)
class FabStats:
    """How the fabrication went, for the summary and the net JSON.

    profile : the profile's name
    paper : the paper laid out on
    unfold_sheet : (width, height) mm the unfolder fitted templates into (printable area less tabs)
    unfolded_templates : templates the unfolder made
    split_templates, merged_templates : templates split to make room for tabs, and small ones merged
    page_split_templates : templates cut in two along a fold to save a sheet (``layout.page_splits``)
    labels : labels kept and dropped
    placements : one per template, in build order
    """

    profile: str
    paper: Paper
    unfold_sheet: tuple[float, float]
    unfolded_templates: int
    split_templates: int
    merged_templates: int
    labels: LabelReport
    placements: tuple[TemplatePlacement, ...]
    page_split_templates: int = 0

    def to_json(self) -> dict:
        """The net JSON's top-level keys from these (placements go into each template)."""
        return {"profile": self.profile, "paper": self.paper.to_json(),
                "unfold_sheet": {"width": self.unfold_sheet[0], "height": self.unfold_sheet[1]},
                "split_templates": self.split_templates, "merged_templates": self.merged_templates,
                "page_split_templates": self.page_split_templates, "unfolded_templates": self.unfolded_templates,
                "dropped_labels": self.labels.dropped_json(),
                "labels_kept": self.labels.kept_json()}


#: the model axes the profile's ``model.up`` may name
UP_AXES = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class Fabrication:
    """The fabricated model: all sheets plus what the assembly pages need."""

    model_name: str
    #: millimetres per mesh unit
    scale: float
    sheets: tuple[FabSheet, ...]
    #: seams without a tab (no room on either side)
    tabless: tuple[int, ...] = ()
    #: the model axis that points up on the finished model (profile ``model.up``): the assembly
    #: views stand the model on it
    up: str = "y"
    #: (x, y, z) extents of the finished model in mm, for the sheet headers (None: not said)
    size_mm: tuple[float, float, float] | None = None
    #: how the fabrication went (None for sheets not made by :func:`fabricate`)
    stats: FabStats | None = None
    #: what each face of the printed mesh shows (texture, colours), None to print lines only
    paint: FacePaint | None = None

    def __post_init__(self) -> None:
        if self.up not in UP_AXES:
            raise ConfigError(f"model.up: {self.up!r} is not one of {', '.join(UP_AXES)}")
