"""Hostile inputs, run as a user would (a subprocess with a time and memory limit): each is answered
with a one-line error (exit 1, no traceback, within seconds, bounded memory) or a correct result.

Valid but odd meshes (flat ones whose plane holds the up axis) must produce sheets; huge, tiny or
unreadable meshes, out-of-range numbers in profiles, device files and options, YAML alias bombs,
broken nets and a simulator set to zero speed must not hang, crash or eat the machine.
"""

from __future__ import annotations

import json
import math
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MEMORY = 2 << 30            # 2 GB of address space: 23 GB allocations die, not the machine


def _limits():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def cli(*args, timeout=60, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    t = time.monotonic()
    p = subprocess.run([sys.executable, "-m", "papertemplates", *map(str, args)], capture_output=True, text=True,
                       timeout=timeout, env=env, preexec_fn=_limits, cwd=cwd)
    return p, time.monotonic() - t


def one_line_error(p, *words):
    assert p.returncode == 1, (p.returncode, p.stderr[-2000:])
    assert "Traceback" not in p.stderr, p.stderr[-2000:]
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("papertemplates: error: "), p.stderr
    for w in words:
        assert w in lines[0], lines[0]


def write_obj(path, vertices, faces):
    with open(path, "w") as fh:
        for v in vertices:
            fh.write("v " + " ".join(repr(float(c)) for c in v) + "\n")
        for f in faces:
            fh.write("f " + " ".join(str(i + 1) for i in f) + "\n")
    return path


def flat_meshes(tmp: Path) -> dict[str, Path]:
    n = 8
    octagon = [(0, 0, 0)] + [(math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n), 0) for k in range(n)]
    grid_v = [(i, j, 0) for j in range(11) for i in range(11)]
    grid_f = []
    for j in range(10):
        for i in range(10):
            a = j * 11 + i
            grid_f += [(a, a + 1, a + 12), (a, a + 12, a + 11)]
    return {
        "triangle": write_obj(tmp / "triangle.obj", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)]),
        "two-triangles": write_obj(tmp / "two.obj", [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)],
                                   [(0, 1, 2), (1, 3, 2)]),
        "octagon": write_obj(tmp / "octagon.obj", octagon, [(0, k + 1, (k + 1) % n + 1) for k in range(n)]),
        "vertical-grid": write_obj(tmp / "grid.obj", grid_v, grid_f),
        # a horizontal one, seen edge-on from the front views, built up to size
        "horizontal-grid": write_obj(tmp / "hgrid.obj", [(x, 0, z) for x, _, z in grid_v], grid_f),
    }


@pytest.mark.parametrize("name", ["triangle", "two-triangles", "octagon", "vertical-grid", "horizontal-grid"])
def test_flat_meshes_produce_sheets(tmp_path, name):
    mesh = flat_meshes(tmp_path)[name]
    out = tmp_path / "out"
    size = ["--set", "model.size=100mm"]
    p, dt = cli("fab", mesh, "--profile", "a4-cutter", "-o", out, *size)
    assert p.returncode == 0, p.stderr[-2000:]
    stem = mesh.stem
    assert (out / f"{stem}.pdf").stat().st_size > 1000
    assert (out / f"{stem}-sheet1.svg").exists() and (out / f"{stem}-sheet1.gpgl").exists()
    net = json.loads((out / f"{stem}.json").read_text())
    faces = sorted(f for t in net["templates"] for f in t["faces"])
    n_faces = sum(1 for line in mesh.read_text().splitlines() if line.startswith("f "))
    assert faces == list(range(n_faces))                     # every face printed, once
    # and the net is a valid net of the mesh
    c, _ = cli("check", mesh, out / f"{stem}.json")
    assert c.returncode == 0 and c.stdout.startswith("OK"), c.stdout + c.stderr


@pytest.mark.parametrize("scale, words", [(1e200, ["vertex 1", "1e+200"]), (1e308, ["vertex 1", "1e+308"]),
                                          (1e-300, ["too small"])])
def test_huge_and_tiny_coordinates_are_refused_quickly(tmp_path, scale, words):
    s = scale
    mesh = write_obj(tmp_path / "t.obj", [(0, 0, 0), (s, 0, 0), (0, s, 0), (0, 0, s)],
                     [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)])
    for args in (("fab", mesh, "-o", tmp_path / "o"), ("unfold", mesh, "--sheet", "3x2"),
                 ("check", mesh, tmp_path / "none.json")):
        p, dt = cli(*args, timeout=30)
        one_line_error(p, *words)
        assert dt < 20
    assert not (tmp_path / "o").exists()


PROFILE_SETS = [
    ("unfold.n_angles=100000000", "too large: must be a whole number between 1 and 3600"),
    ("unfold.n_angles=1e8", "whole number"),
    ("model.height=1e-300mm", "too small: must be between 1 and 10000 mm"),
    ("model.scale=1e-300", "the model would be"),
    ("paper.size=1e300x1e300mm", "between 20 mm and 10 m"),
    ("tabs.width=1e400mm", "finite"),
    ("unfold.time_budget=nan", "expected a duration such as 5s"),
    ("unfold.time_budget=1e30", "too large"),
    ("labels.size=0.0000001mm", "too small: must be between 0.1 and 100 mm"),
    ("unfold.seed=-1", "negative: must be a whole number between 0 and"),
]


@pytest.mark.parametrize("setting, words", PROFILE_SETS)
def test_out_of_range_profile_numbers(tmp_path, setting, words):
    p, dt = cli("fab", "example:sphere56", "-o", tmp_path / "o", "--set", setting, timeout=30)
    one_line_error(p, setting.split("=")[0], words)
    assert not (tmp_path / "o").exists()


def test_yaml_alias_bomb_is_refused(tmp_path):
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for k, name in enumerate("bcdefghi"):
        prev = "abcdefghi"[k]
        lines.append(f"{name}: &{name} [" + ",".join([f"*{prev}"] * 9) + "]")
    lines.append("name: *i")
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text("\n".join(lines) + "\n")
    p, dt = cli("fab", "example:sphere56", "--profile", bomb, "-o", tmp_path / "o", timeout=30)
    one_line_error(p, "aliases")
    selfref = tmp_path / "self.yaml"
    selfref.write_text("name: &x [*x]\n")
    p, _ = cli("fab", "example:sphere56", "--profile", selfref, "-o", tmp_path / "o", timeout=30)
    one_line_error(p, "aliases")
    p, _ = cli("fab", "example:sphere56", "-o", tmp_path / "o", "--set", "name=&x [*x]", timeout=30)
    one_line_error(p, "aliases")


def _device(tmp_path, name, replace_from, replace_to):
    text = (ROOT / "devices" / "generic-hpgl.yaml").read_text()
    assert replace_from in text
    path = tmp_path / f"{name}.yaml"
    path.write_text(text.replace(replace_from, replace_to))
    return path


DEVICE_EDITS = [
    ("rate: 600", "rate: .nan", "handshake.rate", "finite"),
    ("rate: 600", "rate: .inf", "handshake.rate", "finite"),
    ("rate: 600", "rate: 0.001", "handshake.rate", "at least"),
    ("reserve: 128", "reserve: 128\n  stall_timeout: .inf", "stall_timeout", "finite"),
    ("write_timeout: 5s", "write_timeout: 1e9s", "write_timeout", "at most"),
    ("perforation: {cut: 1.5mm, gap: 1mm}", "perforation: {cut: 0.000001mm, gap: 1mm}", "perforation.cut",
     "too small: must be between 0.1 and 1000 mm"),
    ('init: ["IN;"]', 'init: ["IN;€"]', "init", "not ASCII"),
    ("unit_mm: 0.025", "unit_mm: 1e-300", "unit_mm", "too small: must be between 1e-05 and 10 mm"),
    ("area: {x: 1000mm, y: 600mm}", "area: {x: 1e300mm, y: 600mm}", "area.x", "at most"),
]


@pytest.mark.parametrize("old, new, key, words", DEVICE_EDITS)
def test_out_of_range_device_numbers(tmp_path, old, new, key, words):
    dev = _device(tmp_path, "d", old, new)
    p, dt = cli("fab", "example:sphere56", "--profile", "a4-cutter", "--set", f"device={dev}",
                "-o", tmp_path / "o", timeout=30)
    one_line_error(p, key, words)
    f = tmp_path / "x.hpgl"
    f.write_text("IN;")
    p, _ = cli("send", f, "--device", dev, "--port", "sim://x", "--unchecked", timeout=30)
    one_line_error(p, key, words)


def test_device_file_not_utf8(tmp_path):
    dev = tmp_path / "latin1.yaml"
    dev.write_bytes((ROOT / "devices" / "generic-hpgl.yaml").read_bytes().replace(b"Generic", b"G\xe9n\xe9rique"))
    p, _ = cli("send", dev, "--device", dev, "--port", "sim://x", timeout=30)
    one_line_error(p, "UTF-8")


@pytest.mark.parametrize("option, words", [("scale=0", "scale must be a positive"), ("speed=0", "speed"),
                                           ("speed=nan", "finite"), ("scale=1e-300", None)])
def test_simulator_options(tmp_path, option, words):
    from papertemplates.devices import load_device
    from papertemplates.plot import cut_file, write_sheet
    sys.path.insert(0, str(ROOT / "tests"))
    from cut_fixtures import tiny_sheet

    toy = ROOT / "tests" / "devices" / "toy-hpgl.yaml"
    d = load_device(toy)
    f = tmp_path / "x.hpgl"
    f.write_bytes(cut_file(write_sheet(tiny_sheet(), d), d))
    p, dt = cli("send", f, "--device", toy, "--port", f"sim://z?device={toy}&clock=virtual&{option}", "--quiet",
                timeout=30)
    if words is None:
        # a valid but absurd clock: it must still end, with an error or the job sent
        assert p.returncode in (0, 1) and "Traceback" not in p.stderr
    else:
        one_line_error(p, words)


def test_unreadable_mesh(tmp_path, monkeypatch, capsys):
    mesh = tmp_path / "secret.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    mesh.chmod(0o000)
    if os.geteuid() != 0:
        p, _ = cli("unfold", mesh, "--sheet", "3x2")
        one_line_error(p, "cannot read", "permission")
        return
    # root reads anything: make the mesh reader meet the PermissionError a user would
    from papertemplates import mesh as mesh_module
    from papertemplates.cli import main

    def denied(path, *a, **k):
        raise PermissionError(13, "Permission denied", str(path))
    monkeypatch.setattr(mesh_module, "open", denied, raising=False)
    assert main(["unfold", str(mesh), "--sheet", "3x2"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot read (Permission denied)" in err and "permission" in err


@pytest.mark.parametrize("kind", ["fifo", "folder", "device"])
def test_mesh_that_is_not_a_file(tmp_path, kind):
    if kind == "fifo":
        path = tmp_path / "m.obj"
        os.mkfifo(path)           # reading it would block for ever
    elif kind == "folder":
        path = tmp_path / "m.obj"
        path.mkdir()
    else:
        path = Path("/dev/zero")
    p, dt = cli("unfold", path, "--sheet", "3x2", timeout=30)
    one_line_error(p)
    assert dt < 20


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["templates"][0]["faces"].__setitem__(0, 1e30), ["templates[0].faces", "whole numbers"]),
    (lambda d: d["templates"][0]["faces"].__setitem__(0, 10 ** 30), ["out of range"]),
    (lambda d: d["templates"][0]["parent"].__setitem__(1, "x"), ["templates[0].parent"]),
    (lambda d: d["sheet"].__setitem__("width", float("nan")), ["sheet"]),
    (lambda d: d["templates"][0].__setitem__("points", [[0, 0]]), ["not a papertemplates net"]),
])
def test_broken_nets(tmp_path, edit, words):
    net = tmp_path / "net.json"
    p, _ = cli("unfold", "example:sphere56", "--sheet", "3x2", "--json", net)
    assert p.returncode == 0
    data = json.loads(net.read_text())
    edit(data)
    net.write_text(json.dumps(data))
    p, dt = cli("check", "example:sphere56", net, timeout=30)
    one_line_error(p, *words)


@pytest.mark.parametrize("budget", ["nan", "inf", "-1", "1e30"])
def test_optimize_budget_must_be_a_real_time(budget):
    p, dt = cli("optimize", "example:sphere56", "--sheet", "3x2", "--budget", budget, timeout=30)
    one_line_error(p, "--budget")
    assert dt < 20


def test_n_angles_option_is_bounded():
    p, _ = cli("unfold", "example:sphere56", "--sheet", "3x2", "--n-angles", "100000000", timeout=30)
    one_line_error(p, "--n-angles")


def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find the worker processes")
def test_optimize_workers_die_with_their_parent():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    parent = subprocess.Popen([sys.executable, "-m", "papertemplates", "optimize",
                               str(ROOT / "tests" / "data" / "bunny-mc1908.obj"), "--sheet", "0.0681x0.0454",
                               "--budget", "120", "--workers", "2", "--quiet"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    try:
        workers: list[int] = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(workers) < 2:
            workers = _children(parent.pid)
            time.sleep(0.2)
        assert len(workers) >= 2, "the search workers did not start"
        parent.send_signal(signal.SIGKILL)          # a timeout or a closed terminal: no cleanup at all
        parent.wait(timeout=10)
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.1)
        alive = [w for w in workers if _alive(w)]
        for w in alive:
            os.kill(w, signal.SIGKILL)
        assert not alive, f"workers {alive} outlived their parent"
    finally:
        if parent.poll() is None:
            parent.kill()


def test_check_refuses_a_fab_net_scaled_to_nothing(tmp_path):
    out = tmp_path / "o"
    p, _ = cli("fab", "example:sphere56", "-o", out)
    assert p.returncode == 0
    data = json.loads((out / "sphere56.json").read_text())
    data["scale"] = 1e-300
    (out / "tiny.json").write_text(json.dumps(data))
    p, _ = cli("check", "example:sphere56", out / "tiny.json")
    one_line_error(p, "1e-300", "mm across")


def test_long_stages_are_never_silent():
    """Off a terminal a quick stage prints nothing; one that runs long says so every tick."""
    import io

    from papertemplates.cli.progress import Stages

    out = io.StringIO()
    stages = Stages(stream=out, tick=0.05)
    with stages("quick"):
        pass
    assert out.getvalue() == ""
    with stages("fabricate"):
        time.sleep(0.18)
    lines = out.getvalue().splitlines()
    assert len(lines) >= 3 and all("fabricate" in ln for ln in lines)
    assert "still working" in lines[0] and "done in" in lines[-1]
