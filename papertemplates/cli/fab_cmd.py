"""``papertemplates fab``: from a mesh to printable (and cuttable) sheets in one go."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..atomic import SetWritten
    from ..config import Profile
    from ..devices import Device
    from ..fabricate.build import FabResult
    from ..fabricate.netjson import SimplifiedFile
    from ..mesh import Mesh


def register(sub) -> None:
    p = sub.add_parser(
        "fab", help="unfold, add tabs, folds and labels, lay out sheets; write PDF, SVG, JSON (and a cut job)",
        description="Make paper templates of MESH as the profile says: <name>.pdf to print, one SVG per "
                    "sheet, <name>.json with every tab, fold, seam and label, and with a cutter profile the "
                    "cut job (sent to the cutter when a port is given).")
    p.add_argument("mesh", metavar="MESH", help="triangle mesh: OBJ, STL, PLY, OFF or GLB")
    p.add_argument("--profile", default="a4-print", metavar="NAME",
                   help="profile file, or the name of a shipped one (default a4-print; also a4-cutter)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override one profile key, e.g. --set tabs.width=4mm --set model.height=200mm "
                        "--set device=hp-7475a (repeatable)")
    p.add_argument("-o", "--output", default=".", metavar="OUTDIR", help="output folder (default: here)")
    p.add_argument("--port", metavar="PORT",
                   help="send the cut job to the cutter on this port (usb://silhouette, a tty, rfc2217:// or "
                        "socket:// URL; 'papertemplates ports' lists them)")
    p.add_argument("--faces", metavar="N|auto",
                   help="simplify the mesh to N faces before unfolding, or auto: the most faces whose "
                        "corner labels have room at this size (98 %%), within 1 %% of the shape where the "
                        "labels allow it (sets model.faces; docs/fabrication.md); writes <name>-simplified.obj")
    p.set_defaults(run=run)


def job_folds(profile, device=None) -> dict[str, str]:
    """What the cut job does with each fold role (score, perforate, skip), as the writers get it."""
    from ..plot import fold_actions

    if device is None and profile.device is not None:
        device = profile.load_device()
    if device is None:
        from ..render.svg import SCORED

        return {r: "score" for r in (profile.folds.score or SCORED)}
    return fold_actions(device, profile.folds.score or None)


def _outputs(result, profile, stem: str, stages, simplified=None, unfolded=None) -> list[tuple[str, bytes]]:
    """Every file of this run as (file name, bytes), built in memory before anything is written."""
    from ..fabricate.netjson import fabrication_json

    fab, mm = result.fabrication, result.mesh
    files: list[tuple[str, bytes]] = []
    for mesh_file in (simplified, unfolded):
        if mesh_file is not None:
            files.append((mesh_file.name, mesh_file.data))
    want_pdf, want_svg = profile.outputs.pdf, profile.outputs.svg
    # what the cut job does with each fold: the SVG's score layer and the DXF follow it
    folds = job_folds(profile) if (want_svg or profile.outputs.dxf) else {}
    if want_pdf or want_svg:
        from ..render.frontend import sheet_paints
        from ..render.pdf import render_pdf
        from ..render.style import style_from_profile
        from ..render.svg import render_svgs

        style = style_from_profile(profile)
        paints = None
        if fab.paint is not None and style.printing.texture:
            with stages("paint the texture"):
                paints = sheet_paints(fab, style)        # once, for the PDF and the SVGs
        if want_pdf:
            with stages("render PDF"):
                files.append((f"{stem}.pdf", render_pdf(fab, mm, style, paints)))
        if want_svg:
            scored = [r for r, a in folds.items() if a in ("score", "perforate")]
            with stages("render SVG"):
                files.extend((f"{stem}-sheet{i + 1}.svg", data)
                             for i, data in enumerate(render_svgs(fab, mm, style, scored=scored, paints=paints)))
    if profile.outputs.json:
        files.append((f"{stem}.json", fabrication_json(result, simplified, unfolded).encode("utf-8")))
    if profile.outputs.dxf:
        from ..render.dxf import render_dxfs
        from ..render.style import style_from_profile

        # the cut files' fold actions, so the DXF holds the strokes they cut and score
        dxfs = render_dxfs(fab, folds, style_from_profile(profile))
        files.extend((f"{stem}-sheet{i + 1}.dxf", data) for i, data in enumerate(dxfs))
    return files


@dataclass(frozen=True)
class CutJobs:
    """The cut file of every sheet (header line, then the commands), the device and how to name it."""

    names: tuple[str, ...]
    jobs: tuple[bytes, ...]
    device: Device
    device_arg: str


def _cut_jobs(result, profile) -> CutJobs | None:
    """One cut file per sheet (`<stem>-sheetK.gpgl` / `.hpgl`), or None without a device.

    One file per sheet, not one joined job: each sheet is loaded into the cutter on
    its own (and with print-and-cut marks each is registered on its own).
    """
    if profile.device is None:
        return None
    device = profile.load_device()
    from ..plot import cut_files, file_suffix

    # the profile picks which fold types the cutter works; the device says how (score or perforate)
    folds = job_folds(profile, device)
    jobs = cut_files(result.fabrication, device, folds)
    suffix = file_suffix(device)
    stem = result.fabrication.model_name
    names = tuple(f"{stem}-sheet{k + 1}{suffix}" for k in range(len(jobs)))
    return CutJobs(names, tuple(jobs), device, str(profile.device))


def load_instructions(device, fab) -> str:
    """How a printed sheet goes into `device`: its file's frame.load, and how it lines up."""
    how = device.frame.load or f"as the {device.name} expects it"
    if fab.sheets and fab.sheets[0].registration is not None and device.registration:
        return f"{how}; the {device.name} finds the registration marks and cuts from them"
    if device.registration:
        return f"{how} (no registration marks printed: it counts from the corner the origin mark shows)"
    return (f"{how} (the origin mark on each sheet shows the corner the {device.name} counts from; "
            "it reads no registration marks)")


def _send_command(path: str, cut: CutJobs, port: str, resume_from: int = 0) -> str:
    cmd = f"papertemplates send {shlex.quote(path)} --device {shlex.quote(cut.device_arg)} --port {shlex.quote(port)}"
    return cmd + (f" --resume-from {resume_from}" if resume_from else "")


def _stderr_is_terminal() -> bool:
    try:
        return sys.stderr is not None and sys.stderr.isatty()
    except (ValueError, OSError):
        return False


def _interactive() -> bool:
    """True when a person can answer a prompt (stdin is a terminal)."""
    try:
        return sys.stdin is not None and sys.stdin.isatty()
    except (ValueError, OSError):            # closed or detached stdin
        return False


def _send(cut: CutJobs, outdir: str, port: str, pdf: str | None = None) -> None:
    """Send the sheets one after another over one connection, asking for each next sheet.

    On a terminal it also asks before the first sheet: the PDF was only just written,
    so the sheets cannot be printed and loaded yet.
    """
    from .. import drive
    from ..errors import DeviceError
    from .progress import progress_bar

    n = len(cut.jobs)
    paths = [os.path.join(outdir, name) for name in cut.names]
    ask = _interactive() and not port.startswith("sim://")
    if n > 1 and not ask:
        why = "the port is a simulator" if port.startswith("sim://") else "input is not a terminal"
        print(f"  sending all {n} sheets one after another without a pause ({why})")
    bar = progress_bar(label=f"sheet 1 of {n}")
    current = [0]
    t0 = [time.monotonic()]

    def done_line(k: int) -> None:
        bar.finish()
        print(f"  sent sheet {k + 1} of {n} ({cut.names[k]}) to {port} in {time.monotonic() - t0[0]:.1f} s")
        sys.stdout.flush()

    def between(k: int) -> None:
        done_line(k - 1)
        current[0] = k
        if ask:
            input(f"  load sheet {k + 1} of {n} into the {cut.device.name}, then press Enter (Ctrl-C to stop) ")
        bar.label = f"sheet {k + 1} of {n}"
        t0[0] = time.monotonic()

    def rest_hint(k: int) -> str:
        later = paths[k + 1:]
        if not later:
            return ""
        return (f"; then send the remaining sheets the same way without --resume-from: "
                f"{', '.join(later)}")

    try:
        if ask:
            printed = f"print {pdf} at 100 % (actual size), " if pdf else ""
            input(f"  {printed}load sheet 1 of {n} into the {cut.device.name}, then press Enter (Ctrl-C to stop) ")
            t0[0] = time.monotonic()
        drive.send_jobs(list(cut.jobs), cut.device, port, progress=bar, between=between)
    except KeyboardInterrupt:
        # Ctrl-C at the 'load sheet' prompt: nothing of sheet k was sent
        bar.finish()
        k = current[0]
        raise drive.Interrupted(
            f"stopped by Ctrl-C before sheet {k + 1} of {n}; continue with: "
            f"{_send_command(paths[k], cut, port)}{rest_hint(k)}", 0) from None
    except DeviceError as exc:
        bar.finish()
        k = current[0]
        if not isinstance(exc, drive.DriveError) or exc.next_command is None:
            if k == 0:
                raise
            # e.g. marks not found on sheet k: that sheet starts over
            new = type(exc)(f"sheet {k + 1} of {n}: {exc}; continue with: "
                            f"{_send_command(paths[k], cut, port)}{rest_hint(k)}")
            raise new from None
        # the driver's message ends in 'resume with --resume-from N': give the whole command
        nxt = exc.next_command
        msg = f"sheet {k + 1} of {n}: {exc}; continue with: {_send_command(paths[k], cut, port, nxt)}{rest_hint(k)}"
        raise type(exc)(msg, nxt, maybe_done=exc.maybe_done) from None
    done_line(n - 1)


def _unfolded_mesh_file(result, original, simplified, stem: str):
    """(simplified, unfolded): the OBJ of the mesh the net was made from, whenever it is not the file's.

    Fabrication removes slivers after scaling: then the mesh unfolded is written (back in the
    file's units) instead of the simplified one, or, with no simplification, as an OBJ of its own."""
    from dataclasses import replace

    from ..fabricate.netjson import UnfoldedMeshFile
    from ..mesh import mesh_from_arrays
    from ..simplify import obj_bytes

    rep = result.slivers
    if rep is None or not rep.changed:
        return simplified, None
    unscaled = mesh_from_arrays(result.mesh.vertices / result.fabrication.scale, result.mesh.faces, name=stem)
    comment = (f"{stem} as papertemplates unfolded it: {rep.faces_before} faces, {rep.faces_before - rep.faces_after} "
               f"narrower than {rep.width:g} mm merged away, {rep.flipped} re-split; a net made from it checks "
               "against this file")
    data = obj_bytes(unscaled, comment)
    if simplified is not None:
        return replace(simplified, data=data), None
    return None, UnfoldedMeshFile(f"{stem}-simplified.obj", data, unscaled.n_faces)


def _simplify(mesh, profile, stem: str):
    """The mesh to fabricate (simplified as model.faces says) and its OBJ, or (mesh, None)."""
    from ..fabricate.faces import prepare
    from ..fabricate.netjson import SimplifiedFile
    from ..simplify import obj_bytes
    from .progress import progress_bar

    if profile.model.faces is None:
        return mesh, None
    # the search takes seconds to a minute: a bar on a terminal (a log keeps its one-line errors)
    bar = progress_bar(label="model.faces auto:", unit="face counts tried", finished="done") \
        if profile.model.faces == "auto" and _stderr_is_terminal() else None
    try:
        simplified = prepare(mesh, profile, bar)
    finally:
        if bar is not None:
            bar.finish()
    if simplified is None:                   # model.faces is set, so prepare simplified
        return mesh, None
    s = simplified.simplification
    comment = (f"{stem} simplified by papertemplates from {s.original_faces} to {s.mesh.n_faces} faces "
               f"(model.faces: {simplified.requested}); a net made from it checks against this file")
    out = SimplifiedFile(simplified, f"{stem}-simplified.obj", obj_bytes(s.mesh, comment))
    return simplified.mesh, out


def _holes_text(s) -> str:
    """', 5 holes closed' (and those left open) for the summary's simplified line."""
    parts = [f"{s.holes_closed} hole{'s' * (s.holes_closed != 1)} closed"] if s.holes_closed else []
    if s.holes_open:
        parts.append(f"{s.holes_open} left open (too wide to close)")
    return "".join(f", {p}" for p in parts)


def _label_counts(result, labels) -> str:
    """Vertex labels and seam-id copies kept, of those the profile asks for."""
    d = result.stats.labels
    parts = []
    for on, what, total, lost in ((labels.vertex, "vertex", 3 * result.mesh.n_faces, d.dropped_vertex),
                                  (labels.edge, "seam ids", len(result.roles.side_face), d.dropped_edge)):
        if on and total:
            kept = total - len(lost)
            parts.append(f"{what} {kept}/{total} ({100.0 * kept / total:.1f} %)")
            if what == "vertex" and d.vertex_points is not None:
                # one label at a paper point names the vertex for every corner meeting there
                pts = d.vertex_points
                parts[-1] += (f", corners with a label at their paper point {pts.kept}/{pts.total} "
                              f"({pts.kept_percent:.1f} %, {d.vertex_on_tabs} labels on tabs)")
    return ", ".join(parts) or "none asked for"


def _optimizer_progress(stages, budget: float):
    """The optimizer's best so far, on stderr about every 5 s (the first line once it runs, so a
    profile or mesh error stays the only line)."""
    last = [-1e9]

    def show(p) -> None:
        if not stages.tty and p.elapsed_s < stages.tick:
            return                  # as the stage lines: off a terminal, quiet for quick runs
        if last[0] < 0:
            stages.line(f"  unfolding with the optimizer, at most {budget:g} s (Ctrl-C keeps the best so far; "
                        f"unfold.strategy=1 for the paper's algorithm)")
        if p.elapsed_s - last[0] >= 5.0:
            last[0] = p.elapsed_s
            stages.line(f"  optimizer {p.elapsed_s:4.0f} s: {p.templates} templates so far (before tabs)")
    return show


def _print_summary(result: FabResult, profile: Profile, mesh: Mesh, stem: str, simplified: SimplifiedFile | None,
                   dt: float, notes: list[str], done: SetWritten, cut: CutJobs | None) -> None:
    """What `fab` made: sizes, counts, labels kept, the notes and the files written."""
    fab = result.fabrication
    n_templates = sum(len(s.templates) for s in fab.sheets)
    n_seams = len(result.roles.seam_edge)
    print(f"{stem}: {mesh.n_faces} faces at {fab.scale:.4g} mm per unit, {profile.paper.size} "
          f"{profile.paper.orientation} (profile {profile.name})")
    if simplified is not None:
        s = simplified.simplified
        e = s.error
        how = f"auto: {s.choice.describe()}" if s.choice is not None else f"{s.requested}"
        print(f"  simplified       {s.simplification.original_faces} -> {mesh.n_faces} faces (model.faces {how}), "
              f"{s.simplification.topology.describe()}{_holes_text(s)}")
        print(f"  shape error      max {e.max:.2f} mm ({s.percent(e.max):.2f} % of the {s.extent_name}), "
              f"mean {e.mean:.2f} mm ({s.percent(e.mean):.2f} %)")
    print(f"  sheets           {len(fab.sheets)}")
    print(f"  templates        {n_templates}")
    print(f"  seams            {n_seams} ({n_seams - len(fab.tabless)} with tabs, {len(fab.tabless)} tab-less)")
    print(f"  cut length       {result.net.metrics.boundary_length:.0f} mm of seams")
    print(f"  labels kept      {_label_counts(result, profile.labels)}")
    print(f"  time             {dt:.2f} s")
    for note in notes:
        print(f"  note: {note}")
    for path in done.written:
        print(f"  wrote {path}")
    for path in done.removed:
        print(f"  removed {path} (left from an earlier run with more sheets or other outputs)")
    if cut is not None:
        print(f"  load each sheet: {load_instructions(cut.device, fab)}")


def run(args: argparse.Namespace) -> int:
    from ..atomic import check_output_folder, stale_pattern, write_set
    from ..config import load_profile
    from ..fabricate.build import fabricate
    from ..fabricate.faces import advice
    from ..mesh import load_mesh
    from .progress import Stages

    stages = Stages()
    overrides = list(args.overrides) + ([f"model.faces={args.faces}"] if args.faces is not None else [])
    profile = load_profile(args.profile, overrides, flags={"model.faces": "--faces"})
    # checked now, created only when there is something to write: a bad mesh leaves no folder
    outdir = check_output_folder(args.output)
    with stages("load mesh"):
        original = load_mesh(args.mesh)
    if original.look is not None:
        for warning in original.look.warnings:
            print(f"warning: {warning}", file=sys.stderr)
    stem = original.name
    t0 = time.perf_counter()
    mesh, simplified = _simplify(original, profile, stem)
    if mesh is not original and mesh.look is None and original.look is not None:
        # the look is the file's, found by nearest file face: it paints a simplified mesh as well
        from dataclasses import replace

        mesh = replace(mesh, look=original.look)
    # auto may have fabricated its mesh already to judge its labels: that result is kept
    kept = simplified.simplified.fabricated if simplified is not None else None
    if kept is not None and mesh is simplified.simplified.mesh:
        result = kept
    else:
        with stages("fabricate (scale, unfold, tabs, layout, folds, labels)"):
            result = fabricate(mesh, profile, progress=_optimizer_progress(stages, profile.unfold.time_budget))
    notes = list(result.notes)
    if profile.labels.vertex or profile.labels.edge:
        notes.extend(advice(result, profile, simplified.simplified if simplified else None))
    simplified, unfolded = _unfolded_mesh_file(result, original, simplified, stem)
    files = _outputs(result, profile, stem, stages, simplified, unfolded)
    with stages("cut files"):
        cut = _cut_jobs(result, profile)
    if cut is not None:
        files.extend(zip(cut.names, cut.jobs))
    dt = time.perf_counter() - t0

    # one set: staged beside the old files, swapped in only when all of it is on disk
    pattern = stale_pattern(stem)
    with stages("write"):
        done = write_set(outdir, files, stale=lambda name: pattern.fullmatch(name) is not None)

    _print_summary(result, profile, mesh, stem, simplified, dt, notes, done, cut)

    port = args.port or profile.port
    if cut is not None and port:
        pdf = next((os.path.join(outdir, name) for name, _ in files if name.endswith(".pdf")), None)
        _send(cut, outdir, port, pdf)
    elif cut is not None:
        print(f"  not sent (no --port): {_send_command(os.path.join(outdir, cut.names[0]), cut, 'PORT')}, "
              "one sheet after another")
    return 0
