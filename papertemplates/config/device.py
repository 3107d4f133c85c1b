"""Device files: what a plotter or cutter speaks, how it is wired, how it cuts and scores.

A device file is YAML (``devices/*.yaml``), read by :func:`.yaml_reader.load_yaml` (no aliases,
no duplicate keys) and validated by the one settings reader (:mod:`.schema`) into the frozen
:class:`Device`: unknown keys, wrong types and numbers out of bounds are a one-line
:class:`~papertemplates.errors.ConfigError` 'FILE: dotted.key: what to write'. Every field is
documented in ``docs/devices.md``. ``papertemplates.devices`` re-exports this module.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..errors import ConfigError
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
from .yaml_reader import load_yaml

PROTOCOLS = ("hpgl", "gpgl")
#: GPGL as Silhouette machines speak it (FX force, ESC ENQ status, TB registration) or as
#: Graphtec's own cutters do (``*a,f`` force, ``FC p,q``, no ESC instructions)
DIALECTS = ("silhouette", "graphtec")
HANDSHAKES = ("none", "timed", "hpgl-buffer", "gpgl-status")
PARITIES = {"none": "N", "even": "E", "odd": "O", "mark": "M", "space": "S"}
FOLD_ACTIONS = ("score", "perforate", "cut", "skip")
DEFAULT_FOLDS = {"mountain": "score", "valley": "score", "flat": "skip"}
#: page directions, in page coordinates (x right, y down)
DIRECTIONS = {"right": (1.0, 0.0), "left": (-1.0, 0.0), "down": (0.0, 1.0), "up": (0.0, -1.0)}
CORNERS = ("top-left", "top-right", "bottom-left", "bottom-right")
HANDEDNESS = ("right", "left")
#: device-control instructions (sent outside the command stream) a device may implement
#: (HP: ESC.B buffer space, ESC.O status, ESC.E error, ESC.K abort, ESC.R reset, and the
#: configuration instructions ESC.@ ESC.H ESC.I ESC.M ESC.N; Silhouette: ESC ENQ status, ESC EOT reset)
DEVICE_CONTROL = {"hpgl": ("ESC.B", "ESC.O", "ESC.E", "ESC.K", "ESC.R", "ESC.@", "ESC.H", "ESC.I", "ESC.M",
                           "ESC.N"),
                  "gpgl": ("ESC ENQ", "ESC EOT")}
_GPGL_ESC = {"\x05": "ESC ENQ", "\x04": "ESC EOT"}


def handedness_of(axes: tuple[str, str]) -> str:
    """'right' or 'left': the frame's handedness seen from above the printed side of the page.

    Right-handed means the second axis is the first turned 90 degrees counterclockwise (as
    HP-GL's X right, Y up). Page coordinates count y down, so a right-handed pair has a
    negative cross product in page coordinates.
    """
    (ax, ay), (bx, by) = DIRECTIONS[axes[0]], DIRECTIONS[axes[1]]
    return "right" if ax * by - ay * bx < 0 else "left"
#: GPGL tool argument forms: 'plain' (!5, FX10, FC18) or 'holder' (!5,1  FX10,1  FC18,1,1: Cameo 3, 4, 5)
TOOL_ARGUMENTS = ("plain", "holder")


@dataclass(frozen=True)
class DeviceFrame:
    """The device's coordinate frame on the loaded sheet, as its manual or open driver documents it.

    The sheet lies printed side up as ``load`` says. Device coordinates are
    ``((p - origin) . axis_k) / unit_mm`` for a page point p (mm, x right, y down): the
    transform is derived from these physical facts, never given as flips.

    corner : the paper corner the device counts from ('top-left', 'top-right', 'bottom-left',
      'bottom-right'); the origin mark points at it
    inset : (along the page's x, along its y) mm from that corner into the page to the device's 0,0
    axes : page directions ('right', 'left', 'down', 'up') of the device's first and second coordinate
    handedness : 'right' or 'left', the device's coordinate system as documented, seen from
      above the printed side; checked against ``axes`` (a mismatch would mirror every cut)
    load : how the sheet goes into the device, one sentence
    label : a few words printed beside the origin mark
    """

    corner: str = "top-left"
    inset: tuple[float, float] = (0.0, 0.0)
    axes: tuple[str, str] = ("right", "down")
    handedness: str = "left"
    load: str = ""
    label: str = ""

    def directions(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Unit page vectors of the first and second device axis."""
        return DIRECTIONS[self.axes[0]], DIRECTIONS[self.axes[1]]

    def corner_on(self, width: float, height: float) -> tuple[float, float]:
        """(x, y) mm of ``corner`` on a width x height mm sheet."""
        return (width if self.corner.endswith("right") else 0.0,
                height if self.corner.startswith("bottom") else 0.0)

    def origin_on(self, width: float, height: float) -> tuple[float, float]:
        """(x, y) mm of the device's 0,0 on a width x height mm sheet."""
        cx, cy = self.corner_on(width, height)
        ix, iy = self.inset
        return (cx - ix if cx > 0 else cx + ix, cy - iy if cy > 0 else cy + iy)


@dataclass(frozen=True)
class SerialSettings:
    """pyserial settings. write_timeout in seconds (never None: a write never hangs forever)."""

    baud: int = 9600
    bytesize: int = 8
    parity: str = "N"
    stopbits: float = 1
    xonxoff: bool = False
    rtscts: bool = False
    dsrdtr: bool = False
    write_timeout: float = 5.0


@dataclass(frozen=True)
class Handshake:
    """How the driver knows the device has room.

    mode : 'none' (write at line rate; only with hardware/XON flow control),
      'timed' (no answer: pace at ``rate`` bytes/s), 'hpgl-buffer' (ESC.B free-buffer
      query), 'gpgl-status' (ESC ENQ status: send a buffer-full after 'ready')
    buffer, reserve : device input buffer in bytes; bytes never used
    poll : seconds between queries while the device is full
    answer_timeout : seconds to wait for an answer to a query
    stall_timeout : seconds without buffer progress before the driver gives up
    rate : bytes per second for 'timed'
    speed : mm/s the device is assumed to cover at least ('timed': commands are
      paced by their estimated run time as well as by their bytes; 0 = bytes only)
    """

    mode: str = "none"
    buffer: int = 1024
    reserve: int = 64
    poll: float = 0.05
    answer_timeout: float = 2.0
    stall_timeout: float = 60.0
    rate: float = 0.0
    speed: float = 0.0


@dataclass(frozen=True)
class Perforation:
    """Scoring by cutting short dashes. lengths in mm."""

    cut: float = 1.0
    gap: float = 1.0


@dataclass(frozen=True)
class Tool:
    """One tool setting. pen/force/speed/acceleration are the device's own numbers; None leaves them unset.

    acceleration : Graphtec GP-GL only, the ``a`` of ``*a,f`` (force and acceleration go together)
    blade_offset : mm, drag-knife tip offset (GPGL: sent as FC; 0 for pens)
    perforation : score by dashes with this tool instead of a light continuous pass
    """

    pen: int | None = 1
    force: int | None = None
    speed: int | None = None
    acceleration: int | None = None
    blade_offset: float = 0.0
    perforation: Perforation | None = None


@dataclass(frozen=True)
class Device:
    """A plotter or cutter. All lengths in mm unless a field says otherwise."""

    name: str
    protocol: str
    #: millimetres per device unit
    unit_mm: float
    #: where the device counts from on the sheet and which way its axes point
    frame: DeviceFrame
    #: what the device reaches from its origin: (along its first axis, along its second) mm
    area: tuple[float, float]
    serial: SerialSettings
    handshake: Handshake
    cut: Tool
    score: Tool
    #: 'silhouette' or 'graphtec' for GPGL devices, '' for HPGL
    dialect: str = ""
    #: what to do with each fold type: 'score', 'perforate', 'cut' or 'skip'
    folds: dict = field(default_factory=lambda: dict(DEFAULT_FOLDS))
    #: mm cut past the start of closed paths, so the blade really separates the piece
    overcut: float = 0.0
    #: most coordinate pairs in one PD/D command (keeps commands small against the buffer)
    max_points: int = 16
    init: tuple[str, ...] = ()
    finish: tuple[str, ...] = ()
    #: bytes that stop the device at once (discarding its buffer); sent on a second Ctrl-C
    abort: str = ""
    #: the device reads Silhouette print-and-cut marks (GPGL TB registration commands)
    registration: bool = False
    #: device-control instructions the device implements and answers ('ESC.B', 'ESC ENQ', ...):
    #: the simulator answers these and nothing else
    device_control: frozenset = frozenset()
    port: str | None = None
    source: str = ""
    #: GPGL: 'holder' appends the tool holder to !, FX and FC (Silhouette Cameo 3, 4, 5)
    tool_arguments: str = "plain"

    @property
    def units_per_mm(self) -> float:
        return 1.0 / self.unit_mm

    def reach_on(self, width: float, height: float) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) mm of a width x height mm sheet the device reaches from its origin."""
        ox, oy = self.frame.origin_on(width, height)
        (ax, ay), (bx, by) = self.frame.directions()
        xs = [ox + s * ax * self.area[0] + t * bx * self.area[1] for s in (0, 1) for t in (0, 1)]
        ys = [oy + s * ay * self.area[0] + t * by * self.area[1] for s in (0, 1) for t in (0, 1)]
        return (max(min(xs), 0.0), max(min(ys), 0.0), min(max(xs), width), min(max(ys), height))


# ---------------------------------------------------------------- reading

def _command(text, key: Key) -> str:
    """A device command: ASCII only (what a plotter reads), control bytes spelled \\e, \\xHH."""
    if not isinstance(text, str):
        raise key.error(f"expected a command string such as \"IN;\", got {shown(text)}")
    out = _unescape(text, key)
    bad = next((ch for ch in out if ord(ch) > 0x7E), None)
    if bad is not None:
        raise key.error(f"{shown(text)} has {bad!r}, which is not ASCII; device commands are ASCII "
                        "(write control bytes as \\xHH)")
    if len(out) > 1000:
        raise key.error(f"a command of {len(out)} characters is too long (at most 1000)")
    return out


def _unescape(text: str, key: Key) -> str:
    r"""Command strings may spell control bytes as \e (ESC), \x03, \n, \r."""
    out, i = [], 0
    while i < len(text):
        ch = text[i]
        if ch != "\\":
            out.append(ch)
            i += 1
            continue
        nxt = text[i + 1:i + 2]
        if nxt == "e":
            out.append("\x1b")
            i += 2
        elif nxt == "x":
            try:
                out.append(chr(int(text[i + 2:i + 4], 16)))
            except ValueError:
                raise key.error(f"bad escape {text[i:i + 4]!r} in {shown(text)} (use \\xHH)") from None
            i += 4
        elif nxt in ("n", "r", "\\"):
            out.append({"n": "\n", "r": "\r", "\\": "\\"}[nxt])
            i += 2
        else:
            raise key.error(f"unknown escape {text[i:i + 2]!r} in {shown(text)} (use \\e, \\xHH, \\n, \\r)")
    return "".join(out)


_COMMANDS = ListOf(Custom(_command), "a list of command strings", max_len=100, single=True)


def _inset(v, key: Key) -> tuple[float, float]:
    mm = ListOf(Length(0.0, 1000.0), "[along x, along y], two lengths into the page from the corner",
                min_len=2, max_len=2).read(v, key)
    return (mm[0], mm[1])


def _axes(v, key: Key) -> tuple[str, str]:
    axes = ListOf(Choice(tuple(DIRECTIONS)), "the page directions of the first and second device axis",
                  min_len=2, max_len=2).read(v, key)
    (ax, ay), (bx, by) = DIRECTIONS[axes[0]], DIRECTIONS[axes[1]]
    if ax * bx + ay * by != 0:
        raise key.error(f"{axes[0]} and {axes[1]} are not at right angles; write two crossing directions "
                        "such as [right, down]")
    return (axes[0], axes[1])


def _frame(given: dict, key: Key) -> DeviceFrame:
    """The ``frame`` block: where the device counts from on the loaded sheet, and which way."""
    f = DeviceFrame(**given)
    if handedness_of(f.axes) != f.handedness:
        raise key.child("axes").error(
            f"[{f.axes[0]}, {f.axes[1]}] is a {handedness_of(f.axes)}-handed frame on the page but the device's "
            f"coordinates are {f.handedness}-handed (frame.handedness): every cut would come out mirrored; no "
            "placement of the sheet corrects a mirror image. Check the manual's axes and how the sheet is loaded "
            "(frame.load)")
    return f


def _area(v, key: Key) -> tuple[float, float]:
    if isinstance(v, dict) and ("width" in v or "height" in v):
        raise key.child("width" if "width" in v else "height").error(
            "the area is given along the device's axes now: area: {x: ..., y: ...} (first and second coordinate)")
    given = read_mapping({"x": _REACH, "y": _REACH}, v, key)
    for axis in ("x", "y"):
        if axis not in given:
            raise key.child(axis).error(f"missing: write what the device reaches along its "
                                        f"{'first' if axis == 'x' else 'second'} axis, e.g. {axis}: 300mm")
    return (given["x"], given["y"])


_REACH = Length(0.0, 1e6, above=True)


def _serial(given: dict, key: Key) -> SerialSettings:
    if "stopbits" in given:
        given = {**given, "stopbits": float(given["stopbits"])}
    return SerialSettings(**given)


FRAME_FIELDS = {
    "corner": Choice(CORNERS),
    "inset": Custom(_inset),
    "axes": Custom(_axes),
    "handedness": Choice(HANDEDNESS),
    "load": Text("one sentence: how the sheet goes in"),
    "label": Text("a few words printed beside the origin mark", max_len=200),
}
SERIAL_FIELDS = {
    "baud": Int(50, 10_000_000),
    "bytesize": Choice((5, 6, 7, 8)),
    "parity": Choice(tuple(PARITIES), mapping=PARITIES),
    "stopbits": Choice((1, 1.5, 2)),
    "xonxoff": Bool(),
    "rtscts": Bool(),
    "dsrdtr": Bool(),
    # never None: a write never hangs for ever
    "write_timeout": Number(0.0, 3600.0, above=True, unit=" s", seconds=True),
}
HANDSHAKE_FIELDS = {
    "mode": Choice(HANDSHAKES),
    "buffer": Int(16, 1 << 24, unit=" bytes"),
    "reserve": Int(0, 1 << 24, unit=" bytes"),
    "poll": Number(1e-4, 10.0, unit=" s", seconds=True),
    "answer_timeout": Number(1e-3, 600.0, unit=" s", seconds=True),
    "stall_timeout": Number(1e-3, 86400.0, unit=" s", seconds=True),
    "rate": Number(0.0, 1e8, unit=" bytes/s"),
    "speed": Number(0.0, 1e5, unit=" mm/s"),
}
# a dash shorter than 0.1 mm is no dash, and a fold would need millions of them
PERFORATION = Section({"cut": Length(0.1, 1000.0), "gap": Length(0.1, 1000.0)},
                      lambda given, key: Perforation(**given) if given else None)
TOOL_FIELDS = {
    "pen": Maybe(Int(0, 99)),
    "force": Maybe(Int(0, 100_000)),
    "speed": Maybe(Int(0, 100_000)),
    "acceleration": Maybe(Int(1, 3)),
    "blade_offset": Length(0.0, 10.0),
    "perforation": Maybe(PERFORATION),
}


def _tools(given: dict, key: Key) -> tuple[Tool, Tool]:
    """(cut, score): the score tool takes the cut tool's settings it does not give (not its perforation)."""
    cut = Tool(**given.get("cut", {}))
    return cut, replace(cut, **{"perforation": None, **given.get("score", {})})


def _replaced_axes(v, key: Key):
    raise key.error("replaced by frame (corner, inset, axes, handedness; see docs/devices.md)")


#: every key a device file may hold (``base:`` is merged before reading)
DEVICE_FIELDS = {
    "name": Text("a name", max_len=200),
    "protocol": Choice(PROTOCOLS),
    "dialect": Choice(DIALECTS),
    "unit_mm": Number(1e-5, 10.0, unit=" mm"),
    "units_per_mm": Number(0.1, 1e5),
    "units_per_inch": Number(2.54, 2.54e6),
    "axes": Custom(_replaced_axes),
    "frame": Section(FRAME_FIELDS, _frame),
    "area": Custom(_area),
    "serial": Section(SERIAL_FIELDS, _serial),
    "handshake": Section(HANDSHAKE_FIELDS, of(Handshake)),
    "tools": Section({"cut": Section(TOOL_FIELDS), "score": Section(TOOL_FIELDS)}, _tools),
    "folds": Section({k: Choice(FOLD_ACTIONS) for k in DEFAULT_FOLDS}, lambda given, key: {**DEFAULT_FOLDS, **given}),
    "overcut": Length(0.0, 100.0),
    "max_points": Int(1, 10_000),
    "init": _COMMANDS,
    "finish": _COMMANDS,
    "abort": Custom(_command),
    "registration": Bool(),
    "device_control": ListOf(Choice(tuple(dict.fromkeys(c for cs in DEVICE_CONTROL.values() for c in cs))),
                             "a list of device-control instructions such as [ESC.B, ESC.O]", max_len=20),
    "port": Maybe(Text("a port such as /dev/ttyUSB0 or usb://silhouette")),
    "tool_arguments": Choice(TOOL_ARGUMENTS),
}


def _esc_name(cmd: str, protocol: str) -> str | None:
    """'ESC.K', 'ESC EOT', ...: the device-control instruction a command string is, or None."""
    if not cmd.startswith("\x1b"):
        return None
    if protocol == "hpgl":
        return "ESC." + cmd[2:3] if cmd[1:2] == "." else None
    return _GPGL_ESC.get(cmd[1:2])


def device_from_dict(data, where: str = "device") -> Device:
    """Validate a device mapping (as read from YAML) into a :class:`Device`.

    where : the file, named in every error ('devices/hp-7475a.yaml')
    """
    key = Key(where)
    g = read_mapping(DEVICE_FIELDS, data, key)
    if "protocol" not in g:
        raise key.child("protocol").error("missing: write protocol: hpgl or protocol: gpgl")
    protocol = g["protocol"]
    dialect = _dialect(g, protocol, key)
    if "area" not in g:
        raise key.child("area").error("missing: write what the device reaches, area: {x: 300mm, y: 200mm}")
    cut, score = g.get("tools") or _tools({}, key.child("tools"))
    handshake = g.get("handshake", Handshake())
    _check_handshake(handshake, protocol, key.child("handshake"))
    _check_tools(cut, score, dialect, key.child("tools"))
    folds = g.get("folds", dict(DEFAULT_FOLDS))
    if any(v == "perforate" for v in folds.values()) and score.perforation is None:
        raise key.child("folds").error("'perforate' needs tools.score.perforation (cut, gap)")
    if g.get("registration", False) and dialect != "silhouette":
        raise key.child("registration").error("only Silhouette GPGL devices (protocol gpgl, dialect silhouette) "
                                              "read the print-and-cut marks printed here; write false")
    tool_arguments = g.get("tool_arguments", "plain")
    if tool_arguments != "plain" and protocol != "gpgl":
        raise key.child("tool_arguments").error(f"'{tool_arguments}' is a GPGL form; protocol is {protocol}")
    init, finish, abort = g.get("init", ()), g.get("finish", ()), g.get("abort", "")
    kw = {k: g[k] for k in ("overcut", "max_points", "registration", "port") if k in g}
    return Device(
        name=g.get("name", Path(where).stem), protocol=protocol, unit_mm=_unit_mm(g, key),
        frame=g.get("frame", DeviceFrame()), area=g["area"],
        serial=g.get("serial", SerialSettings()), handshake=handshake, cut=cut, score=score, dialect=dialect,
        folds=folds, init=init, finish=finish, abort=abort,
        device_control=_device_control(g.get("device_control"), protocol, handshake, abort, init,
                                       key.child("device_control")),
        source=where, tool_arguments=tool_arguments, **kw)


def _dialect(g: dict, protocol: str, key: Key) -> str:
    if protocol == "hpgl":
        if "dialect" in g:
            raise key.child("dialect").error("only GPGL devices have a dialect (silhouette or graphtec); "
                                             "remove it for protocol hpgl")
        return ""
    return g.get("dialect", "silhouette")


def _unit_mm(g: dict, key: Key) -> float:
    """Millimetres per device unit, from exactly one of unit_mm, units_per_mm, units_per_inch."""
    given = [k for k in ("unit_mm", "units_per_mm", "units_per_inch") if k in g]
    if len(given) != 1:
        raise key.error(f"give exactly one of unit_mm, units_per_mm, units_per_inch "
                        f"({', '.join(given) or 'none'} given)")
    v = g[given[0]]
    if given[0] == "unit_mm":
        return v
    return (1.0 if given[0] == "units_per_mm" else 25.4) / v


def _check_handshake(h: Handshake, protocol: str, key: Key) -> None:
    if h.reserve >= h.buffer:
        raise key.child("reserve").error(f"must be smaller than handshake.buffer ({h.buffer} bytes), "
                                         f"got {h.reserve}")
    if h.mode == "timed" and h.rate < 1:
        raise key.child("rate").error("a 'timed' handshake needs a rate of at least 1 byte per second, "
                                      f"got {h.rate:g}")
    need = {"hpgl-buffer": "hpgl", "gpgl-status": "gpgl"}.get(h.mode)
    if need is not None and protocol != need:
        raise key.child("mode").error(f"'{h.mode}' needs protocol {need}; protocol is {protocol}")


def _check_tools(cut: Tool, score: Tool, dialect: str, key: Key) -> None:
    for kind, tool in (("cut", cut), ("score", score)):
        if tool.acceleration is not None and dialect != "graphtec":
            raise key.child(kind).child("acceleration").error(
                "only Graphtec GP-GL (dialect: graphtec) sets an acceleration (with the force, as *a,f)")
        if dialect == "graphtec" and tool.force is not None and tool.acceleration is None:
            raise key.child(kind).child("acceleration").error(
                "Graphtec GP-GL sets force and acceleration together (*a,f): give an acceleration 1..3 "
                "with the force")


def _device_control(listed, protocol: str, handshake: Handshake, abort: str, init, key: Key) -> frozenset:
    """The device-control instructions the device implements: as listed, else what the file uses."""
    known = DEVICE_CONTROL[protocol]
    used = {n for n in [_esc_name(abort, protocol), *(_esc_name(c, protocol) for c in init)] if n}
    need = {"hpgl-buffer": {"ESC.B"}, "gpgl-status": {"ESC ENQ"}}.get(handshake.mode, set())
    if listed is None:
        return frozenset(used | need)
    for v in listed:
        if v not in known:
            raise key.error(f"{v!r} is not a {protocol.upper()} device-control instruction "
                            f"(write some of {', '.join(known)})")
    missing = sorted((used | need) - set(listed))
    if missing:
        what = ("handshake.mode " + handshake.mode) if (need - set(listed)) else "abort/init"
        raise key.error(f"{what} sends {', '.join(missing)} but the list says the device does not implement "
                        "it; add it to the list")
    return frozenset(listed)



def load_device(name_or_path: str | os.PathLike) -> Device:
    """A device by file path first, else a shipped device by name (``generic-hpgl``...)."""
    path = _device_path(name_or_path)
    return device_from_dict(_device_data(path, ()), where=str(path))


def _device_path(name_or_path, relative_to: Path | None = None) -> Path:
    """A device file by path (relative to `relative_to` first, for ``base:``), else a shipped one by name."""
    from ..resources import shipped

    path = Path(name_or_path)
    if relative_to is not None and not path.is_absolute() and (relative_to / path).is_file():
        return relative_to / path
    if path.is_file():
        return path
    ship = shipped("devices")
    key = str(name_or_path)
    if key.endswith((".yaml", ".yml")):
        key = Path(key).stem
    if key not in ship or os.sep in str(name_or_path):
        known = ", ".join(ship) or "none"
        raise ConfigError(f"{name_or_path}: no such device file or shipped device (shipped: {known})")
    return ship[key]


def _device_data(path: Path, seen: tuple[Path, ...]):
    """The YAML mapping of a device file, with its ``base:`` device's keys under it.

    ``base: NAME`` takes every key of that device file and overrides the ones given
    here (mappings key by key, anything else whole), so a model variant states only
    what differs from its base.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a text file in UTF-8 (byte {exc.start} is not); save it as UTF-8") from None
    data = load_yaml(text, str(path))
    if not isinstance(data, dict) or "base" not in data:
        return data
    data = dict(data)
    base = data.pop("base")
    if not isinstance(base, str):
        raise ConfigError(f"{path}: base: expected a device name or file, got {base!r}")
    base_path = _device_path(base, relative_to=path.parent).resolve()
    if base_path in seen or base_path == path.resolve():
        raise ConfigError(f"{path}: base: {base!r} leads back to this file")
    return _merged(_device_data(base_path, seen + (path.resolve(),)) or {}, data)


def _merged(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def shipped_devices() -> list[str]:
    from ..resources import shipped
    return list(shipped("devices"))
