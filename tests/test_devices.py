"""Device files: each shipped device's frame, origin and units against its public source;
bad files fail naming file and key; registration marks and the origin of sheets without marks.

Sources are cited in docs/devices.md. The documented frames below are written in the machine's
own terms (seen from above the sheet), independent of the device files: a device file's frame
must reproduce them, or every cut would come out mirrored or displaced.
"""

import dataclasses
import math

import numpy as np
import pytest
from cut_fixtures import A4

from papertemplates.devices import device_from_dict, load_device, shipped_devices
from papertemplates.drawing import CUT
from papertemplates.errors import ConfigError
from papertemplates.fabricate.model import FabSheet, FabTemplate, Stroke
from papertemplates.fabricate.registration import RegistrationConfig, registration_marks, sheet_origin
from papertemplates.plot import write_sheet
from papertemplates.plot.parse import Interpreter, split_commands

TOY = "tests/devices/toy-hpgl.yaml"
SHIPPED = ("generic-hpgl", "hp-7475a", "graphtec-ce6000", "silhouette-cameo")

# Each device's axes as documented, as vectors seen from above the sheet (x to the right, y away
# from the person facing the machine):
#   HP-GL / HP 7475A: "facing the front of the plotter and looking down", origin lower left,
#     +X right, +Y up (away)                        (HP 7475A manual; HP-GL reference)
#   Graphtec CE6000: X along the media feed toward the back, Y along the carriage to the left,
#     origin at the front right ("lower left" with X read across)  (see docs/devices.md)
#   Silhouette Cameo: "origin in the top-left corner, x-axis running from top to bottom and
#     y-axis from left to right" of the mat          (inkscape-silhouette, Graphtec.py)
DOCUMENTED_AXES = {
    "generic-hpgl": ((1, 0), (0, 1)),
    "hp-7475a": ((1, 0), (0, 1)),
    "graphtec-ce6000": ((0, 1), (-1, 0)),
    "silhouette-cameo": ((0, -1), (1, 0)),
}


def _documented_handedness(name: str) -> int:
    """+1 right-handed (X turned counterclockwise is Y), -1 left-handed."""
    (ax, ay), (bx, by) = DOCUMENTED_AXES[name]
    return 1 if ax * by - ay * bx > 0 else -1


def _shoelace(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


# an "F": chiral, so a mirrored cut is a different shape, not the same one moved
F_SHAPE = np.array([[0, 0], [16, 0], [16, 4], [4, 4], [4, 10], [12, 10], [12, 14], [4, 14], [4, 24], [0, 24]],
                   dtype=float)


def _sheet_with(outline: np.ndarray, registered: bool = False) -> FabSheet:
    W, H = A4
    reg, marks, fills = None, (), ()
    if registered:
        marks, fills, reg = registration_marks(W, H)
    tri = np.array([outline[:3]])
    return FabSheet(0, W, H, (10.0, 10.0, W - 10, H - 10), (FabTemplate(0, np.arange(1), tri, outline),), (),
                    (Stroke(outline, True, CUT),) + tuple(marks), tuple(fills), (), registration=reg)


def _recorded(job: bytes, protocol: str) -> tuple[list, Interpreter]:
    it = Interpreter(protocol)
    for c in split_commands(job, protocol):
        it.execute(c)
    return it.finish(), it


# ---------------------------------------------------------------- shipped devices


def test_shipped_devices_load():
    names = shipped_devices()
    for n in SHIPPED:
        assert n in names
        d = load_device(n)
        assert d.protocol in ("hpgl", "gpgl")
        assert d.serial.write_timeout > 0
        assert d.frame.load, f"{n}: fab tells how to load the sheet from frame.load"


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("registered", [False, True])
def test_every_device_cuts_the_page_unmirrored(name, registered):
    """The F cut by each shipped device has the F's area and orientation, read back from the bytes."""
    dev = load_device(name)
    outline = F_SHAPE * 3 + (60.0, 100.0)          # 48 x 72 mm, inside every device's reach
    sheet = _sheet_with(outline, registered)
    strokes, it = _recorded(write_sheet(sheet, dev), dev.protocol)
    assert not it.unknown
    cut = max(strokes, key=lambda s: len(s.points))
    pts = cut.points[:-1] if np.allclose(cut.points[0], cut.points[-1]) else cut.points
    # the overcut closes the loop past its start: keep one lap
    lap = pts[:len(outline)] if len(pts) > len(outline) else pts
    area_device = _shoelace(lap) * dev.unit_mm ** 2
    # seen from above the printed side the page's y points the other way: its signed area flips
    area_paper = -_shoelace(outline)
    drawn = _documented_handedness(name) * area_device
    assert np.sign(drawn) == np.sign(area_paper), f"{name} mirrors the page"
    assert drawn == pytest.approx(area_paper, rel=2e-3)
    # the file's own statement agrees with the source
    assert dev.frame.handedness == ("right" if _documented_handedness(name) > 0 else "left")


def test_hp7475a_default_p1_p2_land_where_the_manual_says():
    """The manual: default P1 (603,521), P2 (10603,7721) on A4, a frame 'centered on' the paper.
    Cut a line from the centred frame's front-left corner to its back-right one: it must arrive as
    P1 -> P2 in plotter units."""
    dev = load_device("hp-7475a")
    u = 0.02488                                    # "A plotter unit is 0.02488 mm"
    W, H = A4
    # A4 landscape, page top edge on the left, page left edge at the front: the frame's long side
    # (10000 units) runs down the page, its short side (7200 units) across it
    top, side = (H - 10000 * u) / 2, (W - 7200 * u) / 2
    p1, p2 = (side, top), (W - side, H - top)
    line = np.array([p1, p2])
    sheet = dataclasses.replace(_sheet_with(F_SHAPE + 50), strokes=(Stroke(line, False, CUT),), templates=())
    strokes, it = _recorded(write_sheet(sheet, dev), "hpgl")
    assert not it.unknown and len(strokes) == 1
    assert np.abs(strokes[0].points - [[603, 521], [10603, 7721]]).max() <= 1
    # the hard-clip limits (X 0..11040, Y 0..7721) are the area it reaches
    assert np.allclose(np.array(dev.area) / u, [11040, 7721], atol=1)


def test_ce6000_counts_from_the_origin_cross_up_and_left_in_tenths():
    dev = load_device("graphtec-ce6000")
    assert dev.unit_mm == 0.1 and dev.dialect == "graphtec"
    W, H = A4
    cross = sheet_origin(W, H, dev).point
    assert cross == (W - 10, H - 10)
    # 0,0 on the cross, 30 mm up the page along X, then 20 mm left along Y
    line = np.array([cross, (cross[0], cross[1] - 30), (cross[0] - 20, cross[1] - 30)])
    sheet = dataclasses.replace(_sheet_with(F_SHAPE + 50), strokes=(Stroke(line, False, CUT),), templates=())
    strokes, it = _recorded(write_sheet(sheet, dev), "gpgl")
    assert not it.unknown
    assert strokes[0].points.tolist() == [[0, 0], [300, 0], [300, 200]]


def test_cameo_bytes_follow_inkscape_silhouette():
    """inkscape-silhouette: after registration 0,0 is the regmark origin, D<y>,<x> at 20 per mm,
    TB23,<reglength>,<regwidth> measured mark to mark ignoring the stroke."""
    dev = load_device("silhouette-cameo")
    outline = F_SHAPE * 2 + (40.0, 50.0)
    job = write_sheet(_sheet_with(outline, registered=True), dev)
    cmds = split_commands(job, "gpgl")
    regoriginx = regoriginy = 10.0                          # our marks' square corner
    regwidth, reglength = 190.0 - 0.25, 277.0 - 0.25        # to the L marks' stroke centre lines
    assert b"TB23,%d,%d\x03" % (round(reglength * 20), round(regwidth * 20)) in cmds
    assert b"TB23,5535,3795\x03" in cmds
    want = {b"D%d,%d\x03" % (round((y - regoriginy) * 20), round((x - regoriginx) * 20)) for x, y in outline}
    assert want <= set(cmds) | {c.replace(b"D", b"M", 1) for c in cmds}


def test_generic_hpgl_counts_up_from_the_bottom_left_corner():
    dev = load_device("generic-hpgl")
    line = np.array([[10.0, 287.0], [20.0, 287.0], [20.0, 277.0]])
    sheet = dataclasses.replace(_sheet_with(F_SHAPE + 50), strokes=(Stroke(line, False, CUT),), templates=())
    strokes, _ = _recorded(write_sheet(sheet, dev), "hpgl")
    assert strokes[0].points.tolist() == [[400, 400], [800, 400], [800, 800]]


def test_units():
    assert load_device("generic-hpgl").unit_mm == pytest.approx(0.025)
    assert load_device("hp-7475a").unit_mm == pytest.approx(0.02488)
    assert load_device("silhouette-cameo").unit_mm == pytest.approx(0.05)
    assert load_device("graphtec-ce6000").unit_mm == pytest.approx(0.1)


def test_handshakes_and_what_each_device_answers():
    cameo, hp, ce, gen = (load_device(n) for n in ("silhouette-cameo", "hp-7475a", "graphtec-ce6000",
                                                   "generic-hpgl"))
    assert cameo.handshake.mode == "gpgl-status" and cameo.init[0] == "\x1b\x04"
    assert cameo.device_control == {"ESC ENQ", "ESC EOT"} and cameo.registration
    assert hp.handshake.mode == "hpgl-buffer" and "ESC.B" in hp.device_control and hp.abort == "\x1b.K"
    # GP-GL has no ESC instructions: the CE6000 answers no query and is paced, held off by RTS/CTS
    assert ce.handshake.mode == "timed" and ce.serial.rtscts and not ce.device_control
    assert not any(c.startswith("\x1b") for c in ce.init + ce.finish) and not ce.abort
    assert gen.handshake.mode == "timed" and not gen.device_control
    assert [d.registration for d in (hp, ce, gen)] == [False, False, False]


def test_load_by_path_and_toy():
    d = load_device(TOY)
    assert d.unit_mm == 1.0 and d.name == "toy-hpgl"


# ---------------------------------------------------------------- bad files


def _base(**extra):
    data = {"protocol": "hpgl", "unit_mm": 1, "area": {"x": 100, "y": 100}}
    data.update(extra)
    return data


@pytest.mark.parametrize("data, key", [
    (_base(bogus=1), "bogus"),
    (_base(serial={"baud": "fast"}), "serial.baud"),
    (_base(serial={"buad": 9600}), "serial.buad"),
    (_base(handshake={"mode": "xon"}), "handshake.mode"),
    (_base(tools={"cut": {"pen": "one"}}), "tools.cut.pen"),
    (_base(tools={"score": {"perforation": {"cut": "-1mm"}}}), "tools.score.perforation.cut"),
    (_base(frame={"axes": ["right", "sideways"]}), "frame.axes"),
    (_base(frame={"axes": ["right", "left"]}), "frame.axes"),
    (_base(frame={"corner": "middle"}), "frame.corner"),
    (_base(frame={"inset": ["-2mm", 0]}), "frame.inset"),
    (_base(axes={"order": "yx"}), "axes"),
    (_base(init="IN;", finish=[1]), "finish"),
    (_base(folds={"mountain": "fold"}), "folds.mountain"),
    (_base(area={"x": "wide", "y": 1}), "area.x"),
    (_base(area={"width": 100, "height": 100}), "area.width"),
    (_base(device_control=["ESC ENQ"]), "device_control"),
])
def test_bad_keys_name_file_and_key(data, key):
    with pytest.raises(ConfigError) as e:
        device_from_dict(data, where="devices/x.yaml")
    assert "devices/x.yaml" in str(e.value) and key in str(e.value)


def test_a_mirrored_frame_is_refused():
    """The old CE6000 file: its first axis up the page, its second to the right, a right-handed device."""
    with pytest.raises(ConfigError, match="mirrored") as e:
        device_from_dict(_base(frame={"axes": ["up", "right"], "handedness": "right"}), "devices/ce.yaml")
    assert "frame.axes" in str(e.value) and "devices/ce.yaml" in str(e.value)
    # every shipped frame turned by a quarter or half turn stays unmirrored; a swap of its axes does not
    for name in SHIPPED:
        f = load_device(name).frame
        swapped = {"axes": [f.axes[1], f.axes[0]], "handedness": f.handedness}
        with pytest.raises(ConfigError, match="mirrored"):
            device_from_dict(_base(frame=swapped), f"{name}.yaml")


def test_bad_combinations():
    with pytest.raises(ConfigError, match="gpgl-status"):
        device_from_dict(_base(handshake={"mode": "gpgl-status"}), "x.yaml")
    with pytest.raises(ConfigError, match="reserve"):
        device_from_dict(_base(handshake={"buffer": 100, "reserve": 100}), "x.yaml")
    with pytest.raises(ConfigError, match="rate"):
        device_from_dict(_base(handshake={"mode": "timed"}), "x.yaml")
    with pytest.raises(ConfigError, match="exactly one"):
        device_from_dict({"protocol": "hpgl", "area": {"x": 1, "y": 1}}, "x.yaml")
    with pytest.raises(ConfigError, match="perforation"):
        device_from_dict(_base(folds={"valley": "perforate"}), "x.yaml")
    # a device that must answer ESC.B for its handshake but is said not to
    with pytest.raises(ConfigError, match="ESC.B"):
        device_from_dict(_base(handshake={"mode": "hpgl-buffer"}, device_control=["ESC.O"]), "x.yaml")
    gpgl = dict(_base(), protocol="gpgl")
    with pytest.raises(ConfigError, match="tools.cut.acceleration"):
        device_from_dict(dict(gpgl, dialect="graphtec", tools={"cut": {"force": 10}}), "x.yaml")
    with pytest.raises(ConfigError, match="tools.cut.acceleration"):
        device_from_dict(dict(gpgl, tools={"cut": {"force": 10, "acceleration": 2}}), "x.yaml")
    with pytest.raises(ConfigError, match="registration"):
        device_from_dict(dict(gpgl, dialect="graphtec", registration=True), "x.yaml")
    with pytest.raises(ConfigError, match="registration"):
        device_from_dict(_base(registration=True), "x.yaml")
    with pytest.raises(ConfigError, match="dialect"):
        device_from_dict(_base(dialect="graphtec"), "x.yaml")


def test_escapes_and_unknown_device(tmp_path):
    d = device_from_dict(_base(init=["\\e.@;0:", "\\x1b.R", "IN;"]), "x.yaml")
    assert d.init == ("\x1b.@;0:", "\x1b.R", "IN;")
    # what init and abort send is what the device is taken to implement, unless listed
    assert d.device_control == {"ESC.@", "ESC.R"}
    with pytest.raises(ConfigError, match="shipped"):
        load_device("no-such-cutter")
    bad = tmp_path / "bad.yaml"
    bad.write_text("protocol: [hpgl\n")
    with pytest.raises(ConfigError, match="bad.yaml"):
        load_device(bad)


# ---------------------------------------------------------------- marks and origins


def test_registration_marks_silhouette_defaults():
    strokes, fills, frame = registration_marks(210.0, 297.0)
    assert [s.role for s in strokes] == ["mark", "mark"] and fills[0].role == "mark-fill"
    sq = fills[0].points
    assert np.allclose(sq.min(0), [10, 10]) and np.allclose(sq.max(0), [15, 15])
    tr, bl = strokes[0].points, strokes[1].points
    # stroke centre lines inset by half the 0.5 mm width; arms 20 mm to the outer edge
    assert np.allclose(tr[1], [200 - 0.25, 10.25]) and np.isclose(tr[0, 0], 180.0)
    assert np.isclose(tr[2, 1], 30.0)
    assert np.allclose(bl[1], [10.25, 287 - 0.25]) and np.isclose(bl[2, 0], 30.0)
    assert frame.origin == (10.0, 10.0)
    assert frame.width == 190.0 and frame.height == 277.0
    # what TB23 gets: mark to mark, to the strokes' centre lines
    assert frame.mark_distance == (189.75, 276.75)
    assert np.isclose(tr[1, 0] - frame.origin[0], frame.mark_distance[0])
    assert np.isclose(bl[1, 1] - frame.origin[1], frame.mark_distance[1])
    assert frame.arm == 20.0 and frame.stroke == 0.5 and len(frame.keepout) == 3
    assert frame.to_json()["width"] == 190.0 and frame.to_json()["mark_distance"] == [189.75, 276.75]


def test_registration_configurable_and_checked():
    _, _, frame = registration_marks(216, 279, RegistrationConfig(margin=12, arm=15))
    assert math.isclose(frame.width, 216 - 24)
    with pytest.raises(ConfigError):
        registration_marks(40, 40)


def test_registration_accepts_profile_block():
    from papertemplates.config.profile import RegistrationProfile

    block = RegistrationProfile(marks=True, size=6.0, arm=25.0, stroke=0.6, inset=12.0, clearance=3.0)
    _, fills, frame = registration_marks(210, 297, block)
    assert frame.origin == (12.0, 12.0) and frame.square == 6.0 and frame.arm == 25.0
    assert np.allclose(fills[0].points.max(0), [18, 18])


@pytest.mark.parametrize("name, corner, point", [
    ("hp-7475a", (0.0, 0.0), (2.4692, 9.0974)),
    ("graphtec-ce6000", (210.0, 297.0), (200.0, 287.0)),
    ("generic-hpgl", (0.0, 297.0), (0.0, 297.0)),
    ("silhouette-cameo", (0.0, 0.0), (0.0, 0.0)),
])
def test_sheet_origin_is_the_devices_documented_zero(name, corner, point):
    dev = load_device(name)
    o = sheet_origin(*A4, dev)
    assert o.corner == corner and np.allclose(o.point, point)
    assert o.device == dev.name and o.load == dev.frame.load
    # the device's own 0,0 is where a written job starts counting: a cut from it to 10 mm along
    # its first axis reads back as (0, 0) -> (10 mm / unit, 0)
    end = np.asarray(o.point) + 10.0 * np.asarray(o.axes[0])
    line = np.array([o.point, end])
    sheet = dataclasses.replace(_sheet_with(F_SHAPE + 50), strokes=(Stroke(line, False, CUT),), templates=())
    strokes, _ = _recorded(write_sheet(sheet, dev), dev.protocol)
    assert np.allclose(strokes[0].points * dev.unit_mm, [[0, 0], [10, 0]], atol=dev.unit_mm)
