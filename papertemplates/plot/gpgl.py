"""GPGL writer, in the two dialects device files name; every command ends in ETX (0x03).

- ``graphtec``: Graphtec's own GP-GL, as in its command list (CraftRobo Pro S, CE5000): ``J n``
  pen, ``! l`` speed, ``* a,f`` acceleration and force, ``FC p,q`` cutter offset, ``M``/``D``
  moves, ``H`` home. No ESC instructions and no registration.
- ``silhouette``: what Silhouette machines are sent by Silhouette Studio and inkscape-silhouette:
  ``J``, ``!``, ``FX f`` force, ``FC p`` blade offset, and the registration sequence ``TB99``,
  ``TB52,2`` (mark type), ``TB51`` (arm length), ``TB53`` (stroke width), ``TB55,1``,
  ``TB23,<first>,<second>``: the distances from the square's corner to the far L marks' stroke
  centre lines, along the device's axes (down the page, then across, on a Silhouette)
  ("distances between marks, ignoring strokes", inkscape-silhouette Commands.md).
  After it all coordinates count from the square's corner.
"""

from __future__ import annotations

import numpy as np

from ..devices import Device, Tool
from ..fabricate.model import RegistrationFrame
from .hpgl import device_paths
from .paths import Frame

ETX = "\x03"


def _cmd(text: str) -> str:
    # ESC-prefixed instructions (ESC EOT initialise, ESC ENQ status) are immediate and carry no ETX
    return text if text.startswith("\x1b") or text.endswith(ETX) else text + ETX


def tool_commands(tool: Tool, device: Device) -> list[str]:
    """Pen, speed, force and blade offset of one tool, in the device's dialect. With
    ``tool_arguments: holder`` (Cameo 3, 4, 5) speed, force and blade offset name the tool holder
    too: ``!5,1``, ``FX10,1``, ``FC18,1,1`` (the forms inkscape-silhouette sends those models)."""
    holder = "" if device.tool_arguments == "plain" else f",{tool.pen if tool.pen is not None else 1}"
    cmds = []
    if tool.pen is not None:
        cmds.append(f"J{tool.pen}")
    if tool.speed is not None:
        cmds.append(f"!{tool.speed}{holder}")
    offset = round(tool.blade_offset / device.unit_mm)
    if device.dialect == "graphtec":
        if tool.force is not None:
            # devices.py requires the acceleration with the force for this dialect
            cmds.append(f"*{tool.acceleration},{tool.force}")
        if offset > 0:
            # Graphtec's list gives FC p,q[,n] without saying how p and q differ: both get the offset
            cmds.append(f"FC{offset},{offset}")
    else:
        if tool.force is not None:
            cmds.append(f"FX{tool.force}{holder}")
        if offset > 0:
            cmds.append(f"FC{offset},1{holder}" if holder else f"FC{offset}")
    return [_cmd(c) for c in cmds]


def registration_commands(reg: RegistrationFrame, device: Device) -> list[str]:
    """The Silhouette registration sequence for `reg`, lengths in device units."""
    u = device.unit_mm
    # the far marks as a device point, like M and D: on a Silhouette (axes down, right) the
    # distance down the page comes first
    far = np.asarray(device.frame.directions()) @ np.asarray(reg.mark_distance)
    cmds = ["TB99", "TB52,2", f"TB51,{round(reg.arm / u)}", f"TB53,{round(reg.stroke / u)}",
            "TB55,1", f"TB23,{round(far[0] / u)},{round(far[1] / u)}"]
    return [_cmd(c) for c in cmds]


def sheet_commands(paths: list[tuple[str, np.ndarray]], frame: Frame, device: Device,
                   registration: RegistrationFrame | None) -> list[str]:
    """GPGL commands (each ending in ETX, ESC instructions bare) for ordered tool paths in sheet mm."""
    cmds = [_cmd(c) for c in device.init]
    if registration is not None and device.registration:
        cmds.extend(registration_commands(registration, device))
    for tool, q, changed, joined in device_paths(paths, frame, device):
        if changed:
            cmds.extend(tool_commands(device.cut if tool == "cut" else device.score, device))
        if not joined:
            cmds.append(_cmd(f"M{q[0, 0]},{q[0, 1]}"))
        rest = q[1:]
        for k in range(0, len(rest), device.max_points):
            chunk = rest[k:k + device.max_points]
            cmds.append(_cmd("D" + ",".join(f"{a},{b}" for a, b in chunk)))
    cmds.extend(_cmd(c) for c in device.finish)
    return cmds
