"""The drawing protocol shared by every writer: PDF, SVG and the cutter languages.

A front end walks a fabricated sheet and calls a :class:`Backend`; each writer is
a backend. Coordinates are float64 millimetres on the sheet, origin top-left,
x right, y down. Every primitive carries its *role*, so a print writer can style
it and a cut writer can pick its tool (or skip it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

#: stroke roles
CUT = "cut"                 # cut through: template outlines (tabs included), inner slits
MOUNTAIN = "mountain"       # fold, paper bends away from the viewer (printed side outside)
VALLEY = "valley"           # fold, paper bends towards the viewer
FLAT = "flat"               # fold below the profile's near-flat angle: drawn thin or hidden
TAB_HINGE = "tab-hinge"     # fold between a face and its glue tab: never cut, scored if asked
MARK = "mark"               # registration marks for print-and-cut (print only)
LINE = "line"               # any other printed line (legend, frames, overview)
STROKE_ROLES = (CUT, MOUNTAIN, VALLEY, FLAT, TAB_HINGE, MARK, LINE)
#: strokes along which the paper is folded (the cut files score, perforate or skip them, never cut)
FOLD_ROLES = (MOUNTAIN, VALLEY, FLAT, TAB_HINGE)

#: fill roles
TAB = "tab"                 # glue tab, lightly shaded
FACE = "face"               # a face tint (overview drawings)
MARK_FILL = "mark-fill"     # filled registration square
FILL_ROLES = (TAB, FACE, MARK_FILL)


@dataclass(frozen=True)
class LineStyle:
    """How a printed line looks. width and dash lengths in mm; rgb in [0, 1]."""

    width: float = 0.25
    dash: tuple[float, ...] = ()
    rgb: tuple[float, float, float] = (0.0, 0.0, 0.0)
    visible: bool = True
    #: line ends: 'butt', 'round', 'square', or 'auto' (butt when dashed, else round)
    cap: str = "auto"
    #: corners: 'round', 'miter' or 'bevel'
    join: str = "round"

    @property
    def line_cap(self) -> str:
        """The cap to draw: 'auto' resolved."""
        if self.cap == "auto":
            return "butt" if self.dash else "round"
        return self.cap


@dataclass(frozen=True)
class FillStyle:
    rgb: tuple[float, float, float] = (0.9, 0.9, 0.9)
    visible: bool = True


class Backend(Protocol):
    """What a writer implements. Calls arrive as begin_page, primitives..., end_page, repeated, then finish."""

    def begin_page(self, width: float, height: float, title: str) -> None: ...

    def polyline(self, points: np.ndarray, closed: bool, role: str, style: LineStyle) -> None:
        """points : (n, 2) float64 mm"""

    def polygon(self, points: np.ndarray, role: str, fill: FillStyle, edge: LineStyle | None) -> None:
        """A filled polygon. points : (n, 2) float64 mm"""

    def text(self, text: str, x: float, y: float, size: float, angle: float, role: str,
             anchor: str = "middle") -> None:
        """Text whose cap-height box is centred on (x, y) mm (anchor 'middle'), or whose left end
        is at (x, y) with the box centred vertically (anchor 'start'). size is the cap height
        in mm; angle in degrees, counter-clockwise as seen on the page."""

    def triangles(self, tri: np.ndarray, rgb: np.ndarray, role: str) -> None:
        """Many filled triangles, drawn in the order given, each filled and edged in its own colour.
        tri : (m, 3, 2) float64 mm; rgb : (m, 3) float64 in [0, 1]"""

    def segments(self, seg: np.ndarray, role: str, style: LineStyle) -> None:
        """Many straight segments in one style. seg : (m, 2, 2) float64 mm"""

    def end_page(self) -> None: ...

    def finish(self) -> bytes:
        """The whole document."""


class Batches:
    """:meth:`Backend.triangles` and :meth:`Backend.segments` through ``polygon`` and ``polyline``,
    one call per primitive: for writers with no faster way to draw many at once."""

    def polyline(self, points: np.ndarray, closed: bool, role: str, style: LineStyle) -> None:
        raise NotImplementedError

    def polygon(self, points: np.ndarray, role: str, fill: FillStyle, edge: LineStyle | None) -> None:
        raise NotImplementedError

    def triangles(self, tri: np.ndarray, rgb: np.ndarray, role: str) -> None:
        for t, c in zip(np.asarray(tri, dtype=np.float64), np.asarray(rgb, dtype=np.float64)):
            col = (float(c[0]), float(c[1]), float(c[2]))
            # edged in the fill colour, as PdfBackend.triangles: no hairline cracks between faces
            self.polygon(t, role, FillStyle(rgb=col), LineStyle(width=0.05, rgb=col))

    def segments(self, seg: np.ndarray, role: str, style: LineStyle) -> None:
        for s in np.asarray(seg, dtype=np.float64):
            self.polyline(s, False, role, style)
