"""Fabrication profiles: YAML in, frozen dataclasses out.

A profile is a YAML mapping of sections (``paper``, ``model``, ``unfold``,
``tabs``, ``folds``, ``labels``, ``layout``, ``outputs``, ``registration``, ``print``) and
the top-level keys ``device`` and ``port``. Every key is optional; missing keys
take the defaults below. Unknown keys, wrong types and impossible values are
:class:`~papertemplates.errors.ConfigError` naming the file and the dotted key
(or the ``--set`` option that introduced it). Lengths accept units ('5mm',
'0.2in'); plain numbers are millimetres. The schema is documented in
docs/fabrication.md.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..errors import ConfigError
from ..simplify import MIN_FACES
from ..units import parse_length
from .device import Device, load_device
from .schema import (
    Bool,
    Choice,
    Custom,
    Int,
    Key,
    Length,
    ListOf,
    Maybe,
    Number,
    Section,
    Text,
    of,
    read_mapping,
    shown,
)
from .style import (
    FOLD_STYLE_NAMES,
    PRINT_SECTION,
    PrintProfile,
    RenderStyle,
    profile_style,
    read_render,
)
from .yaml_reader import load_yaml

#: paper sizes in mm, portrait (width, height)
PAPER_SIZES = {
    "a5": (148.0, 210.0),
    "a4": (210.0, 297.0),
    "a3": (297.0, 420.0),
    "letter": (215.9, 279.4),
    "legal": (215.9, 355.6),
    "tabloid": (279.4, 431.8),
}
ORIENTATIONS = ("portrait", "landscape")
FOLD_STYLES = FOLD_STYLE_NAMES
FOLD_TYPES = ("mountain", "valley", "flat", "tab-hinge")
AXES = ("x", "y", "z")
ANGLE_MODES = ("exact", "full", "paper")
#: sampled angles per quarter turn at most (the paper samples 20)
MAX_N_ANGLES = 3600
#: the smallest paper side, mm
MIN_PAPER = 20.0
#: no length in a profile is longer than this (mm): 10 m of paper, a model 10 m tall
MAX_LENGTH = 10_000.0
#: a mesh simplified to more faces than this is not simplified (and no sheet holds it)
MAX_FACES = 10_000_000
#: mm: registration marks nearer the paper edge than this are not printed whole
MIN_INSET = 3.0


@dataclass(frozen=True)
class PaperProfile:
    """The paper, in mm after orientation; margins (top, right, bottom, left) in mm."""

    size: str = "A4"
    orientation: str = "portrait"
    width: float = 210.0
    height: float = 297.0
    margins: tuple[float, float, float, float] = (15.0, 10.0, 15.0, 10.0)

    @property
    def printable(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) mm of the area inside the margins."""
        top, right, bottom, left = self.margins
        return (left, top, self.width - right, self.height - bottom)


@dataclass(frozen=True)
class ModelProfile:
    """How big the model is built: a factor (mm per mesh unit) or a target size in mm.

    Exactly one of ``scale``, ``height`` (extent along ``up``) and ``size``
    (largest bounding-box extent) is set.
    """

    scale: float | None = None
    height: float | None = 150.0
    size: float | None = None
    up: str = "y"
    #: mm: faces narrower than this at the printed size are removed first (no blade cuts them,
    #: no label fits them); 0 keeps every face
    sliver_width: float = 0.5
    #: simplify the mesh to this many faces before unfolding, or 'auto' (the most at which
    #: every label fits); None: unfold the mesh as it is
    faces: int | str | None = None
    #: where `faces` was set ('profile.yaml: model.faces', '--faces'), for error messages
    faces_where: str = "model.faces"


@dataclass(frozen=True)
class UnfoldProfile:
    """strategy: 'optimize' (default: the optimizer for `time_budget` seconds, tabs in mind),
    1 or 2 (the paper's Algorithm 1 exactly, `time_budget` unused) or 'best' (both strategies
    from `starts` start triangles, fewest sheets wins)."""

    strategy: int | str = "optimize"
    start: int = 0
    starts: int = 6
    angles: str = "exact"
    n_angles: int = 20
    #: seconds the optimizer may spend with strategy 'optimize' (0: the paper's strategy 1); it
    #: stops sooner once it stops improving, and Ctrl-C keeps the best so far
    time_budget: float = 30.0
    seed: int = 0


@dataclass(frozen=True)
class TabsProfile:
    """Glue tabs: trapezoids of `width` (how far they reach out) with side `angle` (degrees)."""

    enabled: bool = True
    width: float = 5.0
    angle: float = 45.0
    #: a tab may be narrowed down to this width to avoid a collision
    min_width: float = 1.5
    #: a tab may be shortened along its seam down to this length
    min_length: float = 3.0
    #: alternate tabs between the two sides along a chain of seams
    zigzag: bool = False


@dataclass(frozen=True)
class FoldsProfile:
    """Line style per fold type; folds flatter than `flat_angle` degrees are type 'flat'."""

    mountain: str = "dash-dot"
    valley: str = "dashed"
    flat: str = "thin"
    flat_angle: float = 5.0
    #: fold types a cutter scores (e.g. ['mountain', 'valley']); empty: print only
    score: tuple[str, ...] = ()


@dataclass(frozen=True)
class LabelsProfile:
    """Label switches and sizes (cap heights, mm)."""

    vertex: bool = True
    edge: bool = True
    template: bool = True
    size: float = 2.5
    min_size: float = 2.0
    template_size: float = 5.0
    #: clearance between a label and any line, mm
    margin: float = 0.4


@dataclass(frozen=True)
class LayoutProfile:
    one_per_sheet: bool = False
    gap: float = 3.0
    rotate: bool = True
    #: templates the layout may cut in two along a fold, each only when it saves a sheet
    #: (:mod:`papertemplates.fabricate.pagesplit`); 0: never
    page_splits: int = 0


@dataclass(frozen=True)
class OutputsProfile:
    pdf: bool = True
    svg: bool = True
    json: bool = True
    #: one DXF per sheet for laser cutters (layers CUT, SCORE-MOUNTAIN, SCORE-VALLEY, TAB-HINGE, PRINT)
    dxf: bool = False


@dataclass(frozen=True)
class RegistrationProfile:
    """Print-and-cut marks (Silhouette style): square `size`, L arms `arm`, `stroke` width,
    `inset` from the paper edges; all mm."""

    marks: bool = False
    size: float = 5.0
    arm: float = 20.0
    stroke: float = 0.5
    inset: float = 10.0
    #: room kept free between the marks and the templates, mm
    clearance: float = 3.0


@dataclass(frozen=True)
class Profile:
    name: str = "default"
    source: str = "(defaults)"
    paper: PaperProfile = field(default_factory=PaperProfile)
    model: ModelProfile = field(default_factory=ModelProfile)
    unfold: UnfoldProfile = field(default_factory=UnfoldProfile)
    tabs: TabsProfile = field(default_factory=TabsProfile)
    folds: FoldsProfile = field(default_factory=FoldsProfile)
    labels: LabelsProfile = field(default_factory=LabelsProfile)
    layout: LayoutProfile = field(default_factory=LayoutProfile)
    outputs: OutputsProfile = field(default_factory=OutputsProfile)
    registration: RegistrationProfile = field(default_factory=RegistrationProfile)
    #: the ``print:`` section: how the model's texture and colours are printed
    printing: PrintProfile = field(default_factory=PrintProfile)
    #: the print's looks: the ``render:`` section with the ``folds:`` style names and the
    #: ``print:`` section applied (what ``render.style.style_from_profile`` returns)
    render: RenderStyle = field(default_factory=RenderStyle)
    #: a device name from devices/ or a path to a device file
    device: str | None = None
    port: str | None = None
    #: (x0, y0, x1, y1) mm of the sheet the device reaches from its origin (None: no device)
    reach: tuple[float, float, float, float] | None = None

    @property
    def printable(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) mm where templates may go: inside the margins, inside what the
        device reaches and, with registration marks, inside the marks' frame."""
        x0, y0, x1, y1 = self._printable()
        if self.reach is None:
            return (x0, y0, x1, y1)
        r0, r1, r2, r3 = self.reach
        return (max(x0, r0), max(y0, r1), min(x1, r2), min(y1, r3))

    def _printable(self) -> tuple[float, float, float, float]:
        x0, y0, x1, y1 = self.paper.printable
        r = self.registration
        if not r.marks:
            return (x0, y0, x1, y1)
        W, H = self.paper.width, self.paper.height
        m, c = r.inset, r.clearance
        # inside the frame of the marks, clear of the square at the top left
        keep = m + max(r.size, r.stroke) + c
        x0, y0 = max(x0, keep), max(y0, keep)
        x1, y1 = min(x1, W - keep), min(y1, H - keep)
        # the L marks' keep-out squares (fabricate.registration: side arm + clearance beyond the
        # marks' outer corners) reach into that rectangle at the top right and bottom left; give
        # up a band along one side of each corner, whichever pair leaves the largest area
        tr_x, tr_y = W - m - r.arm - c, m + r.arm + c          # top-right keep-out: x > tr_x, y < tr_y
        bl_x, bl_y = m + r.arm + c, H - m - r.arm - c          # bottom-left keep-out: x < bl_x, y > bl_y
        best: tuple[float, tuple[float, float, float, float]] | None = None
        for top_band in (True, False):
            for bottom_band in (True, False):
                a = [x0, y0, x1, y1]
                if a[2] > tr_x and a[1] < tr_y:
                    if top_band:
                        a[1] = tr_y
                    else:
                        a[2] = tr_x
                if a[0] < bl_x and a[3] > bl_y:
                    if bottom_band:
                        a[3] = bl_y
                    else:
                        a[0] = bl_x
                area = max(a[2] - a[0], 0.0) * max(a[3] - a[1], 0.0)
                if best is None or area > best[0] + 1e-9:
                    best = (area, (a[0], a[1], a[2], a[3]))
        return best[1] if best is not None else (x0, y0, x1, y1)

    def load_device(self) -> Device | None:
        """The profile's device, read from its device file (None without a device)."""
        if self.device is None:
            return None
        return load_device(self.device)


# --- reading ------------------------------------------------------------------

def find_profile(name_or_path: str | os.PathLike) -> Path:
    """A profile file: an existing path first, then a shipped profile by name."""
    from ..resources import shipped

    text = os.fspath(name_or_path)
    p = Path(text)
    if p.is_file():
        return p
    if p.is_dir():
        raise ConfigError(f"{text}: is a directory, not a profile file")
    found = shipped("profiles")
    stem = p.name[:-5] if p.name.endswith(".yaml") else p.name.removesuffix(".yml")
    if p.parent == Path(".") and stem in found:
        return found[stem]
    names = ", ".join(found) or "(none)"
    raise ConfigError(f"{text}: no such profile file, and no shipped profile of that name (shipped: {names})")


def load_profile(name_or_path: str | os.PathLike | None = None, overrides: list[str] | tuple[str, ...] = (),
                 flags: dict[str, str] | None = None) -> Profile:
    """Read and validate a profile, then apply ``--set key=value`` overrides.

    Parameters
    ----------
    name_or_path : a file path, or the name of a shipped profile ('a4-print'); None: defaults only
    overrides : strings 'dotted.key=value', the value read as a YAML scalar ('4mm', 'true', '3')
    flags : dotted key -> the command-line option that set it (``{'model.faces': '--faces'}``),
      named in errors about that key instead of ``--set key``
    """
    if name_or_path is None:
        data, source, name = {}, "(defaults)", "default"
    else:
        path = find_profile(name_or_path)
        source, name = str(path), path.stem
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"{source}: cannot read ({exc.strerror})") from None
        except UnicodeDecodeError as exc:
            raise ConfigError(f"{source}: not a text file in UTF-8 (byte {exc.start} is not); save it as UTF-8"
                              ) from None
        data = load_yaml(text, source)
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ConfigError(f"{source}: expected a mapping of sections (paper:, model:, tabs:, ...), "
                              f"got {type(data).__name__} {shown(data)}")
    origin: dict[str, str] = {}
    for item in overrides or ():
        key, value = _parse_override(item)
        _set_dotted(data, key, value, source)
        flag = (flags or {}).get(key)
        origin[key] = f"{flag} {item.split('=', 1)[1].strip()}" if flag else f"--set {key}"
    return profile_from_dict(data, source=source, name=name, origin=origin)


def _parse_override(item: str) -> tuple[str, object]:
    if "=" not in item:
        raise ConfigError(f"--set {item}: write it as key=value, e.g. --set tabs.width=4mm")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*(\.[A-Za-z_][A-Za-z0-9_-]*)*", key):
        raise ConfigError(f"--set {item}: {key!r} is not a dotted key such as tabs.width")
    try:
        value = load_yaml(raw, f"--set {item}") if raw.strip() else None
    except ConfigError as exc:
        if "alias" in str(exc) or "too large" in str(exc) or "given twice" in str(exc):
            raise
        value = raw
    if isinstance(value, str) and re.fullmatch(r"\s*[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+\s*", value):
        value = float(value)        # YAML 1.1 reads 1e8 (no dot) as text; on the command line it is a number
    return key, value


def _set_dotted(data: dict, key: str, value, source: str) -> None:
    parts = key.split(".")
    node = data
    for i, part in enumerate(parts[:-1]):
        nxt = node.get(part)
        if nxt is None:
            nxt = node[part] = {}
        if not isinstance(nxt, dict):
            raise ConfigError(f"--set {key}: {'.'.join(parts[:i + 1])} is not a section")
        node = nxt
    # a new model size replaces the file's: scale, height and size exclude each other
    if parts[0] == "model" and len(parts) == 2 and parts[1] in ("scale", "height", "size"):
        for other in ("scale", "height", "size"):
            node.pop(other, None)
    node[parts[-1]] = value


# --- the schema: one table per section; defaults live in the dataclasses above ---------------

def _paper_size(v, key: Key) -> tuple[str, float, float]:
    """paper.size: a name (A4, Letter, ...) or WIDTHxHEIGHT ('200x280mm', '8.5x11in') ->
    (label, width mm, height mm)."""
    if isinstance(v, str) and v.strip().lower() in PAPER_SIZES:
        w, h = PAPER_SIZES[v.strip().lower()]
        return v.strip(), w, h
    if isinstance(v, str) and re.fullmatch(r"\s*[^xX×*]+[xX×*][^xX×*]+\s*", v):
        a, b = re.split(r"[xX×*]", v.strip(), maxsplit=1)
        # '8.5x11in': a unit written once applies to both numbers
        unit = re.search(r"[a-z]+\s*$", b.strip().lower())
        if unit and not re.search(r"[a-z]", a.lower()):
            a = a.strip() + unit.group(0)
        w, h = parse_length(a.strip(), where=str(key)), parse_length(b.strip(), where=str(key))
        if not (MIN_PAPER <= w <= MAX_LENGTH and MIN_PAPER <= h <= MAX_LENGTH):
            raise key.error(f"width and height must be between {MIN_PAPER:g} mm and {MAX_LENGTH / 1000:g} m, "
                            f"got {shown(v)}")
        return v.strip(), w, h
    names = ", ".join(s.upper() if len(s) == 2 else s.title() for s in PAPER_SIZES)
    raise key.error(f"expected {names} or WIDTHxHEIGHT such as 200x280mm, got {shown(v)}")


_MARGIN = Length(0.0, MAX_LENGTH)
_SIDES = ("top", "right", "bottom", "left")


def _margins(v, key: Key) -> tuple[float, float, float, float]:
    """paper.margins: one length, four [top, right, bottom, left], or a mapping of the sides."""
    if isinstance(v, dict):
        d = dict(zip(_SIDES, PaperProfile().margins))
        d.update(read_mapping({s: _MARGIN for s in _SIDES}, v, key))
        return (d["top"], d["right"], d["bottom"], d["left"])
    if isinstance(v, list):
        m = ListOf(_MARGIN, "one length, four lengths (top, right, bottom, left) or a mapping",
                   min_len=4, max_len=4).read(v, key)
        return (m[0], m[1], m[2], m[3])
    one = _MARGIN.read(v, key)
    return (one, one, one, one)


def _paper(given: dict, key: Key) -> PaperProfile:
    if "margin" in given and "margins" in given:
        raise key.child("margin").error("set paper.margins or paper.margin, not both")
    d = PaperProfile()
    label, w, h = given.get("size", (d.size, d.width, d.height))
    orientation = given.get("orientation", d.orientation)
    if (orientation == "portrait") != (w <= h):
        w, h = h, w
    margins = given.get("margins", given.get("margin", d.margins))
    return PaperProfile(size=label, orientation=orientation, width=w, height=h, margins=margins)


def _faces(v, key: Key) -> int | str | None:
    """model.faces: a whole number of faces (at least MIN_FACES), 'auto', or unset."""
    if v is None:
        return None
    if isinstance(v, str) and v.strip().lower() == "auto":
        return "auto"
    if isinstance(v, bool) or not isinstance(v, int):
        raise key.error(f"expected a face count (a whole number, at least {MIN_FACES}) or auto, got {shown(v)}; "
                        f"e.g. {_faces_example(key)}")
    if v < MIN_FACES:
        raise key.error(f"too small: must be at least {MIN_FACES} faces, got {v}; e.g. {_faces_example(key)}")
    if v > MAX_FACES:
        raise key.error(f"too large: must be at most {MAX_FACES} faces, got {v}; e.g. {_faces_example(key)}")
    return v


def _faces_example(key: Key) -> str:
    where = str(key)
    if where.startswith("--faces"):
        return "--faces 600 or --faces auto"
    if where.startswith("--set"):
        return "--set model.faces=600 or --set model.faces=auto"
    return "model.faces: 600 or model.faces: auto"


_SIZES = ("scale", "height", "size")


def _model(given: dict, key: Key) -> ModelProfile:
    sizes = [k for k in _SIZES if given.get(k) is not None]
    if len(sizes) > 1:
        raise key.child(sizes[1]).error(f"set only one of model.scale, model.height and model.size "
                                        f"({' and '.join(sizes)} are both set)")
    if sizes and sizes[0] != "height":
        given = {**given, "height": None}       # a scale or a size replaces the default height
    elif not sizes:
        given = {k: v for k, v in given.items() if k not in _SIZES}
    return ModelProfile(**given, faces_where=str(key.child("faces")))


def _tabs(given: dict, key: Key) -> TabsProfile:
    tabs = TabsProfile(**given)
    if tabs.min_width > tabs.width:
        raise key.child("min_width").error(f"must not exceed tabs.width ({tabs.width:g} mm), "
                                           f"got {tabs.min_width:g} mm")
    return tabs


def _labels(given: dict, key: Key) -> LabelsProfile:
    labels = LabelsProfile(**given)
    if labels.min_size > labels.size:
        raise key.child("min_size").error(f"must not exceed labels.size ({labels.size:g} mm), "
                                          f"got {labels.min_size:g} mm")
    return labels


_SCORED = ListOf(Choice(FOLD_TYPES), "a list of fold types to score", max_len=len(FOLD_TYPES), single=True)


def _score(v, key: Key) -> tuple[str, ...]:
    """folds.score: fold types a cutter scores; a single name, a list, or none."""
    if v is None or (isinstance(v, str) and v.strip().lower() == "none"):
        return ()
    return _SCORED.read(v, key)


_LENGTH = Length(0.0, MAX_LENGTH)
#: each cut costs a packing of every template (about a second on the bunny): more than a few
#: would cost more than the fabrication
MAX_PAGE_SPLITS = 10
_STYLE = Choice(FOLD_STYLES)

PAPER_SECTION = Section({"size": Custom(_paper_size), "orientation": Choice(ORIENTATIONS),
                         "margins": Custom(_margins), "margin": Custom(_margins)}, _paper)
MODEL_SECTION = Section({
    "scale": Maybe(Number(0.0, 1e15, above=True)),
    "height": Maybe(Length(1.0, MAX_LENGTH)),
    "size": Maybe(Length(1.0, MAX_LENGTH)),
    "up": Choice(AXES),
    "sliver_width": Length(0.0, 10.0),
    "faces": Custom(_faces),
}, _model)
UNFOLD_SECTION = Section({
    "strategy": Choice(("optimize", 1, 2, "best")),
    "start": Int(0, 1 << 40),
    "starts": Int(1, 1000),
    "angles": Choice(ANGLE_MODES),
    # the paper samples 20; each angle costs memory per candidate face
    "n_angles": Int(1, MAX_N_ANGLES),
    "time_budget": Number(0.0, 7 * 86400.0, unit=" s", seconds=True),
    "seed": Int(0, (1 << 63) - 1),
}, of(UnfoldProfile))
TABS_SECTION = Section({
    "enabled": Bool(),
    "width": Length(0.0, 200.0, above=True),
    # below 10 degrees the sides run almost along the seam: the tab is a sliver
    "angle": Number(10.0, 90.0, unit=" degrees"),
    "min_width": Length(0.0, 200.0, above=True),
    "min_length": Length(0.0, 1000.0),
    "zigzag": Bool(),
}, _tabs)
FOLDS_SECTION = Section({"mountain": _STYLE, "valley": _STYLE, "flat": _STYLE,
                         "flat_angle": Number(0.0, 90.0, unit=" degrees"), "score": Custom(_score)},
                        of(FoldsProfile))
LABELS_SECTION = Section({
    "vertex": Bool(), "edge": Bool(), "template": Bool(),
    "size": Length(0.1, 100.0),
    "min_size": Length(0.1, 100.0),
    "template_size": Length(0.1, 200.0),
    "margin": Length(0.0, 50.0),
}, _labels)
LAYOUT_SECTION = Section({"one_per_sheet": Bool(), "gap": Length(0.0, 200.0), "rotate": Bool(),
                          "page_splits": Int(0, MAX_PAGE_SPLITS)},
                         of(LayoutProfile))
OUTPUTS_SECTION = Section({"pdf": Bool(), "svg": Bool(), "json": Bool(), "dxf": Bool()}, of(OutputsProfile))
REGISTRATION_SECTION = Section({
    "marks": Bool(),
    "size": Length(0.0, 200.0, above=True),
    "arm": Length(0.0, 500.0, above=True),
    "stroke": Length(0.0, 20.0, above=True),
    # a printer leaves the last few mm of the sheet blank and the cutter's eye must see the
    # whole mark: Silhouette Studio itself keeps marks 10 mm in; 3 mm is what is known to work
    "inset": Length(MIN_INSET, 500.0),
    "clearance": Length(0.0, 200.0),
}, of(RegistrationProfile))

#: every key a profile may hold
PROFILE_FIELDS = {
    "name": Text("a short name", max_len=200, scalars=True),
    "description": Maybe(Text("a description")),
    "device": Maybe(Text("a device name from devices/ or a device file path")),
    "port": Maybe(Text("a port such as /dev/ttyUSB0 or usb://silhouette")),
    "paper": PAPER_SECTION,
    "model": MODEL_SECTION,
    "unfold": UNFOLD_SECTION,
    "tabs": TABS_SECTION,
    "folds": FOLDS_SECTION,
    "labels": LABELS_SECTION,
    "layout": LAYOUT_SECTION,
    "outputs": OUTPUTS_SECTION,
    "registration": REGISTRATION_SECTION,
    "print": PRINT_SECTION,
    "render": Custom(read_render),
}


def profile_from_dict(data: dict, source: str = "(profile)", name: str = "profile",
                      origin: dict[str, str] | None = None) -> Profile:
    """Validate a loaded YAML mapping into a :class:`Profile`.

    source : the file, named in every error; origin : dotted key -> the option that set it
    """
    top = Key(source, (), origin or {})
    given = read_mapping(PROFILE_FIELDS, data, top)
    # a section left out is read as empty: its dataclass's defaults, through the same build
    sec = {k: given[k] if k in given else PROFILE_FIELDS[k].read(None, top.child(k))
           for k in PROFILE_FIELDS if isinstance(PROFILE_FIELDS[k], (Section, Custom))}
    paper, folds, printing = sec["paper"], sec["folds"], sec["print"]
    render, styled = sec["render"]
    style = profile_style(render, styled, {"mountain": folds.mountain, "valley": folds.valley, "flat": folds.flat},
                          printing, top.child("folds"))
    registration = sec["registration"]
    device = given.get("device")
    reach = None
    if device is not None:
        dev = load_device(device)
        if registration.marks and not dev.registration:
            # print-and-cut marks only for a device that finds them: another device counts from the
            # origin its device file documents, and the sheets show that instead (an origin mark)
            registration = replace(registration, marks=False)
        if not registration.marks:
            # templates stay where the device reaches from that origin (the 7475A: 2.5..194.6 mm across A4)
            reach = dev.reach_on(paper.width, paper.height)
    prof = Profile(name=str(given.get("name", name)), source=source, paper=paper, model=sec["model"],
                   unfold=sec["unfold"], tabs=sec["tabs"], folds=folds, labels=sec["labels"], layout=sec["layout"],
                   outputs=sec["outputs"], registration=registration, printing=printing, render=style,
                   device=device, port=given.get("port"), reach=reach)
    x0, y0, x1, y1 = prof.printable
    if x1 - x0 <= 0 or y1 - y0 <= 0:
        what = "margins" if not registration.marks else "margins and registration marks"
        raise top.child("paper").child("margins").error(
            f"the {what} leave no printable area on {paper.width:g} x {paper.height:g} mm paper; write smaller "
            "margins")
    return prof



def with_overrides(profile: Profile, **sections) -> Profile:
    """A copy of `profile` with whole sections replaced (for callers building profiles in code).

    ``render`` is not rebuilt: replacing ``folds`` or ``printing`` leaves the style as read (pass
    ``render=`` too, or read the changed profile with ``load_profile(..., overrides)``)."""
    return replace(profile, **sections)
