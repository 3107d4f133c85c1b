"""How a printed sheet lines up with the device: print-and-cut marks, or an origin mark.

For a device that reads marks (a Silhouette), three marks on every sheet: a filled
square at the top-left, L-shaped corner marks at the top-right and bottom-left. The
cutter's optical eye finds them and measures everything from the *frame*: origin at
the outer corner of the top-left square (:class:`~.model.RegistrationFrame`). The
same frame goes into ``FabSheet.registration`` and the net JSON, and plot/ writes
cut coordinates relative to it.

A device that reads no marks counts from a point its device file documents on the
loaded sheet: :func:`sheet_origin` gives it (``FabSheet.origin``) and the renderers
print an origin mark there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config.profile import RegistrationProfile
from ..drawing import MARK, MARK_FILL
from ..errors import ConfigError
from .model import Fill, RegistrationFrame, SheetOrigin, Stroke


@dataclass(frozen=True)
class RegistrationConfig:
    """Mark geometry in mm (defaults: Silhouette Studio's marks on A4)."""

    #: distance of the marks' outer edges from the paper edges
    margin: float = 10.0
    #: side of the filled square at the top-left
    square: float = 5.0
    #: arm length of the L-shaped corner marks
    arm: float = 20.0
    #: stroke width of the L marks
    stroke: float = 0.5
    #: templates keep at least this far from any mark
    clearance: float = 3.0


def _config(cfg: RegistrationConfig | RegistrationProfile | None) -> RegistrationConfig:
    """A RegistrationConfig, or one from a profile's registration block (its inset/size naming)."""
    if cfg is None:
        return RegistrationConfig()
    if isinstance(cfg, RegistrationConfig):
        return cfg
    return RegistrationConfig(margin=float(cfg.inset), square=float(cfg.size), arm=float(cfg.arm),
                              stroke=float(cfg.stroke), clearance=float(cfg.clearance))


def registration_marks(width: float, height: float, cfg: RegistrationConfig | RegistrationProfile | None = None
                       ) -> tuple[tuple[Stroke, ...], tuple[Fill, ...], RegistrationFrame]:
    """Marks for a `width` x `height` mm sheet.

    cfg : RegistrationConfig, or a profile's registration block; None = defaults

    Returns
    -------
    strokes : the two L marks, role MARK, each an open (3, 2) polyline along the
      stroke's centre line (draw them `cfg.stroke` wide, butt caps, mitre joins)
    fills : the top-left square, role MARK_FILL, (4, 2)
    frame : for FabSheet.registration and the JSON: origin, width and height (to the far
      marks' outer edges), the mark sizes and the keep-out rectangles templates must avoid
    """
    cfg = _config(cfg)
    m, sq, arm, w = cfg.margin, cfg.square, cfg.arm, cfg.stroke
    for name, value in (("margin", m), ("square", sq), ("arm", arm), ("stroke", w)):
        if not value > 0:
            raise ConfigError(f"registration.{name}: must be greater than 0, got {value}")
    if 2 * m + 2 * arm > min(width, height) or w >= arm or sq > arm:
        raise ConfigError(
            f"registration: marks (margin {m} mm, arm {arm} mm) do not fit a {width:g} x {height:g} mm sheet")
    x0, y0, x1, y1 = m, m, width - m, height - m
    h = w / 2.0
    # centre lines inset by half the stroke, so the marks' outer edges sit at the margin
    top_right = np.array([[x1 - arm, y0 + h], [x1 - h, y0 + h], [x1 - h, y0 + arm]], dtype=np.float64)
    bottom_left = np.array([[x0 + h, y1 - arm], [x0 + h, y1 - h], [x0 + arm, y1 - h]], dtype=np.float64)
    square = np.array([[x0, y0], [x0 + sq, y0], [x0 + sq, y0 + sq], [x0, y0 + sq]], dtype=np.float64)
    strokes = (Stroke(top_right, False, MARK), Stroke(bottom_left, False, MARK))
    fills = (Fill(square, MARK_FILL),)
    c = cfg.clearance
    keepout = (
        (x0 - c, y0 - c, x0 + sq + c, y0 + sq + c),
        (x1 - arm - c, y0 - c, x1 + c, y0 + arm + c),
        (x0 - c, y1 - arm - c, x0 + arm + c, y1 + c),
    )
    frame = RegistrationFrame(origin=(x0, y0), width=x1 - x0, height=y1 - y0, margin=m, square=sq, arm=arm,
                              stroke=w, keepout=keepout)
    return strokes, fills, frame


def sheet_origin(width: float, height: float, device) -> SheetOrigin:
    """Where `device` (one that reads no marks) counts from on a `width` x `height` mm sheet.

    device : a papertemplates.devices.Device; its ``frame`` documents the corner, the
      inset of its 0,0 from that corner and the page directions of its axes
    """
    f = device.frame
    return SheetOrigin(device=device.name, corner=f.corner_on(width, height), point=f.origin_on(width, height),
                       axes=f.directions(), label=f.label or device.name, load=f.load)
