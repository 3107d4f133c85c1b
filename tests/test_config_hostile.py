"""Hostile settings: profiles, --set overrides and device files, each answered with one line of the
form 'FILE: dotted.key: what to write' (the one settings reader, papertemplates/config/schema.py) or
with the correct result. A few go through the CLI as a user would: exit 1, one line, no traceback,
within seconds, under a memory limit."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from papertemplates.config import load_profile
from papertemplates.config.yaml_reader import load_yaml
from papertemplates.devices import device_from_dict, load_device, shipped_devices
from papertemplates.errors import ConfigError
from papertemplates.resources import shipped

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from test_hostile_inputs import cli, one_line_error


def one_line(exc: ConfigError, where: str, key: str, words: str) -> str:
    """The message is exactly 'WHERE: KEY: ...WORDS...' on one line."""
    msg = str(exc)
    assert "\n" not in msg, msg
    assert re.match(re.escape(f"{where}: {key}: ") + r"\S", msg), msg
    assert words in msg, msg
    return msg


# --------------------------------------------------------------- profiles, as files

PROFILE_CASES = [
    # unknown keys: a did-you-mean when one is close, else the known keys
    ("tabs: {widht: 4mm}\n", "tabs.widht", "unknown key (did you mean 'width'?)"),
    ("rendr: {font: Courier}\n", "rendr", "unknown key (did you mean 'render'?)"),
    ("colour: red\n", "colour", "unknown key; known keys: name, description, device"),
    ("render: {lines: {cut: {wdth: 1}}}\n", "render.lines.cut.wdth", "unknown key (did you mean 'width'?)"),
    ("serial: {baud: 9600}\n", "serial", "unknown key"),
    ("1: 2\n", "1", "unknown key"),
    # wrong types
    ("tabs: {zigzag: 3}\n", "tabs.zigzag", "expected true or false, got 3"),
    ("tabs: {width: true}\n", "tabs.width", "expected a length such as '5mm', got True"),
    ("tabs: {angle: steep}\n", "tabs.angle", "expected a number between 10 and 90 degrees, got 'steep'"),
    ("unfold: {n_angles: 2.5}\n", "unfold.n_angles", "expected a whole number between 1 and 3600, got 2.5"),
    ("unfold: {strategy: 3}\n", "unfold.strategy", "expected one of optimize, 1, 2, best, got 3"),
    ("model: {up: w}\n", "model.up", "expected one of x, y, z, got 'w'"),
    ("folds: {valley: wavy}\n", "folds.valley", "expected one of dashed, dash-dot, dotted, thin, hidden"),
    ("folds: {score: [mountain, crease]}\n", "folds.score[1]", "expected one of mountain, valley, flat, tab-hinge"),
    ("render: {font: Comic Sans}\n", "render.font", "expected one of Helvetica"),
    ("render: {text_color: teal-ish}\n", "render.text_color", "expected '#rrggbb'"),
    ("name: [a, b]\n", "name", "expected a short name"),
    # NaN, infinity, absurd sizes
    ("tabs: {width: .nan}\n", "tabs.width", "must be a finite number greater than 0 mm and at most 200 mm"),
    ("unfold: {time_budget: .inf}\n", "unfold.time_budget", "must be a finite number between 0 and 604800 s"),
    ("model: {height: 1e300mm}\n", "model.height", "too large: must be between 1 and 10000 mm"),
    ("labels: {margin: 1.0e+300}\n", "labels.margin", "too large: must be between 0 and 50 mm"),
    ("model: {scale: 1e300}\n", "model.scale", "too large: must be greater than 0 and at most 1e+15"),
    ("print: {dpi: .nan}\n", "print.dpi", "must be a finite number between 36 and 1200"),
    ("unfold: {seed: 99999999999999999999999}\n", "unfold.seed", "too large: must be a whole number between 0"),
    ("render: {lines: {cut: {width: .inf}}}\n", "render.lines.cut.width", "must be a finite number"),
    ("render: {lines: {cut: {color: [.nan, 0, 0]}}}\n", "render.lines.cut.color", "[r, g, b] in 0..1"),
    # negative, and zero where zero makes no sense
    ("layout: {gap: -1mm}\n", "layout.gap", "negative: must be between 0 and 200 mm, got -1 mm"),
    ("paper: {margins: {top: -1mm}}\n", "paper.margins.top", "negative: must be between 0 and"),
    ("paper: {margins: [1mm, 2mm, 3mm, -4mm]}\n", "paper.margins[3]", "negative"),
    ("paper: {margins: [1mm, 2mm]}\n", "paper.margins", "4 items"),
    ("tabs: {width: 0}\n", "tabs.width", "too small: must be greater than 0 mm and at most 200 mm, got 0 mm"),
    ("registration: {inset: 0}\n", "registration.inset", "too small: must be between 3 and 500 mm, got 0 mm"),
    ("render: {lines: {cut: {width: 0}}}\n", "render.lines.cut.width", "too small: must be greater than 0 mm"),
    ("render: {lines: {valley: {dash: []}}}\n", "render.lines.valley", "a fold line needs a dash pattern"),
    ("print: {jpeg_quality: 0}\n", "print.jpeg_quality", "too small: must be a whole number between 1 and 95"),
    ("model: {faces: 3}\n", "model.faces", "too small: must be at least 4 faces, got 3; e.g. model.faces: 600"),
    ("model: {faces: 100000000000}\n", "model.faces", "too large: must be at most 10000000 faces"),
    # cross-key rules name the key to change
    ("tabs: {width: 3mm, min_width: 4mm}\n", "tabs.min_width", "must not exceed tabs.width (3 mm)"),
    ("model: {height: 100mm, scale: 10}\n", "model.height", "set only one of"),
    ("paper: {margins: 120mm}\n", "paper.margins", "leave no printable area"),
    # structure: a list or a scalar where a section belongs
    ("tabs: [1, 2]\n", "tabs", "expected a mapping of keys (key: value), got list"),
    ("render: 3\n", "render", "expected a mapping of keys"),
    ("render: {lines: [cut]}\n", "render.lines", "expected a mapping of keys"),
    # duplicate keys, at any depth
    ("tabs:\n  width: 4mm\n  width: 5mm\n", "tabs.width", "given twice (lines 2 and 3); keep one"),
    ("name: a\nname: b\n", "name", "given twice (lines 1 and 2)"),
    ("render: {lines: {cut: {width: 1, width: 2}}}\n", "render.lines.cut.width", "given twice"),
]


@pytest.mark.parametrize("text, key, words", PROFILE_CASES)
def test_profile_file_errors(tmp_path, text, key, words):
    f = tmp_path / "hostile.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_profile(str(f))
    one_line(err.value, str(f), key, words)


@pytest.mark.parametrize("data, words", [
    (b"tabs: {width: 4mm}\nname: caf\xe9\n", "not a text file in UTF-8 (byte 28 is not); save it as UTF-8"),
    (b"- a\n- b\n", "expected a mapping of sections"),
    (b"a: &x 1\nname: *x\n", "aliases (*name) are not allowed"),
    (b"tabs: [1, 2\n", "not valid YAML at line 2"),
    (b"name: " + b"[" * 5000 + b"\n", "nested too deeply"),
    (b"x" * (2 << 20), "too large for a settings file"),
    (b"unfold: {seed: " + b"9" * 5000 + b"}\n", "a number with thousands of digits"),
    (b"x: !!python/object:os.system {}\n", "not valid YAML"),
    (b"? [a, b]\n: 1\n", "not valid YAML"),
])
def test_profile_files_that_are_not_profiles(tmp_path, data, words):
    f = tmp_path / "p.yaml"
    f.write_bytes(data)
    with pytest.raises(ConfigError) as err:
        load_profile(str(f))
    msg = str(err.value)
    assert msg.startswith(f"{f}: ") and words in msg and "\n" not in msg, msg


def test_an_empty_profile_is_the_defaults(tmp_path):
    f = tmp_path / "empty.yaml"
    f.write_text("")
    empty, defaults = load_profile(str(f)), load_profile(None)
    assert (empty.name, empty.source) == ("empty", str(f))
    for section in ("paper", "unfold", "tabs", "folds", "labels", "layout", "outputs", "registration", "printing",
                    "render"):
        assert getattr(empty, section) == getattr(defaults, section), section
    assert empty.model.height == 150.0 and empty.device is None
    f.write_text("# only a comment\ntabs:\nregistration:\n")
    p = load_profile(str(f))
    assert p.tabs.width == 5.0 and p.registration.inset == 10.0


def test_choices_are_case_insensitive_everywhere(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("unfold: {angles: EXACT, strategy: Best}\nmodel: {up: Z}\npaper: {size: a4, orientation: "
                 "Landscape}\nfolds: {valley: DOTTED, score: [Mountain]}\nprint: {tab_fill: Face}\n"
                 "render: {font: courier-bold}\n")
    p = load_profile(str(f))
    assert (p.unfold.angles, p.unfold.strategy, p.model.up) == ("exact", "best", "z")
    assert (p.paper.width, p.paper.height, p.paper.orientation) == (297.0, 210.0, "landscape")
    assert p.folds.valley == "dotted" and p.folds.score == ("mountain",) and p.printing.tab_fill == "face"
    assert p.render.font == "Courier-Bold"
    # the same rule in device files
    d = device_from_dict({"protocol": "HPGL", "units_per_mm": 40, "area": {"x": 100, "y": 100},
                          "serial": {"parity": "Even"}, "handshake": {"mode": "HPGL-Buffer"},
                          "device_control": ["esc.b"], "folds": {"flat": "Cut"}}, "devices/x.yaml")
    assert d.protocol == "hpgl" and d.serial.parity == "E" and d.handshake.mode == "hpgl-buffer"
    assert d.device_control == {"ESC.B"} and d.folds["flat"] == "cut"


def test_render_section_reaches_the_style(tmp_path):
    """The documented render: section is read, typed, with the folds: names and print: applied."""
    f = tmp_path / "p.yaml"
    f.write_text("render:\n  font: Times-Roman\n  header: false\n  seam_color: '#ff0000'\n"
                 "  lines: {cut: {width: 0.5mm}, valley: {dash: [2mm, 1mm]}}\n  fills: {tab: {visible: false}}\n"
                 "folds: {valley: dotted, mountain: dashed}\nprint: {dpi: 150}\n")
    s = load_profile(str(f)).render
    assert s.font == "Times-Roman" and s.header is False and s.seam_rgb == (1.0, 0.0, 0.0)
    assert s.line("cut").width == 0.5
    assert s.line("valley").dash == (2.0, 1.0)          # styled explicitly: wins over 'dotted'
    assert s.line("mountain").dash == (3.0, 1.5)        # the folds: name
    assert s.fill("tab").visible is False and s.printing.dpi == 150.0
    from papertemplates.render.style import style_from_profile
    assert style_from_profile(load_profile(str(f))) is not None


# --------------------------------------------------------------- --set

SET_CASES = [
    ("tabs.widht=3", "--set tabs.widht", "unknown key (did you mean 'width'?)"),
    ("registration.inset=0", "--set registration.inset", "too small: must be between 3 and 500 mm, got 0 mm"),
    ("registration.margin=5mm", "--set registration.margin", "unknown key; known keys: marks, size"),
    ("tabs.width=.inf", "--set tabs.width", "must be a finite number"),
    ("tabs.width=nan", "--set tabs.width", "cannot read 'nan' as a length"),
    ("tabs.width=1e300", "--set tabs.width", "too large"),
    ("tabs.width=-2mm", "--set tabs.width", "negative"),
    ("labels.size=0", "--set labels.size", "too small: must be between 0.1 and 100 mm"),
    ("model.up=q", "--set model.up", "expected one of x, y, z"),
    ("unfold.angles=exakt", "--set unfold.angles", "(did you mean 'exact'?)"),
    ("tabs=3", "--set tabs", "expected a mapping of keys"),
    ("paper.margins=[1, 2, 3, -4]", "--set paper.margins[3]", "negative"),
    ("tabs={width: 0}", "--set tabs.width", "too small"),
    ("render.font=Wingdings", "--set render.font", "expected one of Helvetica"),
    ("render={font: Courier, font: Times-Roman}", "--set render={font: Courier, font: Times-Roman}",
     "given twice"),
    ("outputs.dxf=maybe", "--set outputs.dxf", "expected true or false, got 'maybe'"),
    ("unfold.seed=" + "9" * 5000, "--set unfold.seed", "expected a whole number between 0 and"),
    ("tabs.width.x=3", "--set tabs.width.x", "tabs.width is not a section"),
]


@pytest.mark.parametrize("setting, where, words", SET_CASES)
def test_set_errors(setting, where, words):
    with pytest.raises(ConfigError) as err:
        load_profile("a4-print", [setting])
    msg = str(err.value)
    assert msg.startswith(f"{where}: ") and words in msg and "\n" not in msg, msg


def test_set_values_that_are_right():
    p = load_profile("a4-cutter", ["registration.inset=3mm", "model.up=Z", "render.font=courier",
                                   "unfold.time_budget=2s", "render.lines.cut.width=0.4mm", "folds.score=none"])
    assert p.registration.inset == 3.0 and p.model.up == "z" and p.render.font == "Courier"
    assert p.unfold.time_budget == 2.0 and p.render.line("cut").width == pytest.approx(0.4)
    assert p.folds.score == ()


# --------------------------------------------------------------- device files

def _device(**edits):
    data = {"protocol": "hpgl", "units_per_mm": 40, "area": {"x": "250mm", "y": "180mm"}}
    data.update(edits)
    return data


DEVICE_CASES = [
    (_device(serial={"buad": 9600}), "serial.buad", "unknown key (did you mean 'baud'?)"),
    (_device(protocl="hpgl"), "protocl", "unknown key (did you mean 'protocol'?)"),
    (_device(tools={"cut": {"forse": 3}}), "tools.cut.forse", "unknown key (did you mean 'force'?)"),
    (_device(serial={"baud": "fast"}), "serial.baud", "expected a whole number between 50 and 10000000"),
    (_device(handshake={"rate": float("nan")}), "handshake.rate", "must be a finite number"),
    (_device(handshake={"poll": float("inf")}), "handshake.poll", "must be a finite number"),
    (_device(handshake={"poll": "1e300s"}), "handshake.poll", "too large: must be between 0.0001 and 10 s"),
    (_device(area={"x": "1e300mm", "y": 1}), "area.x", "too large"),
    (_device(area={"x": 0, "y": 1}), "area.x", "too small: must be greater than 0 mm"),
    (_device(area={"x": 100}), "area.y", "missing"),
    (_device(overcut="-1mm"), "overcut", "negative: must be between 0 and 100 mm"),
    (_device(max_points=0), "max_points", "too small: must be a whole number between 1 and 10000"),
    (_device(serial={"write_timeout": 0}), "serial.write_timeout", "too small: must be greater than 0 s"),
    (_device(serial={"stopbits": 3}), "serial.stopbits", "expected one of 1, 1.5, 2, got 3"),
    (_device(tools={"cut": {"pen": -1}}), "tools.cut.pen", "negative"),
    (_device(tools={"score": {"perforation": {"gap": 0}}}), "tools.score.perforation.gap", "too small"),
    (_device(frame={"inset": [0, float("nan")]}), "frame.inset[1]", "must be a finite number"),
    (_device(frame={"axes": ["right", "sideways"]}), "frame.axes[1]", "expected one of right, left, down, up"),
    (_device(protocol="hgpl"), "protocol", "expected one of hpgl, gpgl, got 'hgpl' (did you mean 'hpgl'?)"),
    (_device(serial=[9600]), "serial", "expected a mapping of keys"),
    (_device(init="IN;\u20ac"), "init[0]", "not ASCII"),
    (_device(handshake={"buffer": 100, "reserve": 100}), "handshake.reserve", "must be smaller than"),
]


@pytest.mark.parametrize("data, key, words", DEVICE_CASES)
def test_device_errors(data, key, words):
    with pytest.raises(ConfigError) as err:
        device_from_dict(data, "devices/x.yaml")
    one_line(err.value, "devices/x.yaml", key, words)


@pytest.mark.parametrize("data, words", [
    (b"protocol: hpgl\nprotocol: gpgl\n", "protocol: given twice (lines 1 and 2)"),
    (b"name: G\xe9n\xe9rique\nprotocol: hpgl\n", "not a text file in UTF-8"),
    (b"a: &x hpgl\nprotocol: *x\n", "aliases"),
    (b"", "protocol: missing"),
    (b"- hpgl\n", "expected a mapping of keys"),
])
def test_device_files_that_are_not_device_files(tmp_path, data, words):
    f = tmp_path / "d.yaml"
    f.write_bytes(data)
    with pytest.raises(ConfigError) as err:
        load_device(f)
    msg = str(err.value)
    assert msg.startswith(f"{f}: ") and words in msg and "\n" not in msg, msg


def test_shipped_profiles_and_devices_all_load():
    for name in shipped("profiles"):
        p = load_profile(name)
        assert p.printable[2] > p.printable[0] and p.render.font in ("Helvetica",)
    for name in shipped_devices():
        d = load_device(name)
        assert d.unit_mm > 0 and min(d.area) > 0
    assert set(shipped("profiles")) >= {"a4-print", "a4-cutter"}
    assert len(shipped_devices()) >= 6


def test_load_yaml_keys_of_different_types_are_different():
    assert load_yaml('1: a\n"1": b\n', "x.yaml") == {1: "a", "1": "b"}


# --------------------------------------------------------------- through the CLI

def test_cli_answers_hostile_settings_in_one_line(tmp_path):
    dup = tmp_path / "dup.yaml"
    dup.write_text("tabs:\n  width: 4mm\n  width: 5mm\n")
    p, dt = cli("fab", "example:sphere56", "--profile", dup, "-o", tmp_path / "o", timeout=30)
    one_line_error(p, f"{dup}: tabs.width: given twice (lines 2 and 3)")
    assert dt < 20
    p, dt = cli("fab", "example:sphere56", "--profile", "a4-cutter", "--set", "registration.inset=0",
                "-o", tmp_path / "o", timeout=30)
    one_line_error(p, "--set registration.inset: too small: must be between 3 and 500 mm, got 0 mm")
    dev = tmp_path / "d.yaml"
    dev.write_text((ROOT / "devices" / "generic-hpgl.yaml").read_text() + "overcutt: 1mm\n")
    p, _ = cli("fab", "example:sphere56", "--profile", "a4-cutter", "--set", f"device={dev}",
               "-o", tmp_path / "o", timeout=30)
    one_line_error(p, f"{dev}: overcutt: unknown key (did you mean 'overcut'?)")
    job = tmp_path / "x.hpgl"
    job.write_text("IN;")
    p, _ = cli("send", job, "--device", dev, "--port", "sim://x", "--unchecked", timeout=30)
    one_line_error(p, f"{dev}: overcutt: unknown key")
    assert not (tmp_path / "o").exists()


def test_a_profiles_render_section_reaches_the_svg(tmp_path):
    """The documented render: section, end to end: the font and the cut width it asks for are
    what the sheet SVG carries."""
    from papertemplates.cli import main

    f = tmp_path / "styled.yaml"
    f.write_text("render:\n  font: courier-bold\n  lines: {cut: {width: 0.5mm, color: '#ff0000'}}\n"
                 "unfold: {strategy: 1}\noutputs: {pdf: false, json: false}\n")
    assert main(["fab", "example:sphere56", "--profile", str(f), "-o", str(tmp_path / "o")]) == 0
    svg = (tmp_path / "o" / "sphere56-sheet1.svg").read_text()
    assert "'Courier New', Courier, monospace" in svg and 'font-weight="bold"' in svg
    assert 'stroke="#ff0000" stroke-width="0.5"' in svg
