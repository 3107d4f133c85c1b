"""DXF for laser cutters: one file per sheet, in millimetres, one layer per kind of line.

Makerspace laser cutters take DXF and map layers (or colours) to cut, score and
engrave settings. Each sheet becomes one DXF (R2010, ``$INSUNITS`` = 4, mm) with
the layers

* ``CUT`` (red, ACI 1): template outlines with their tabs (closed polylines),
  holes and slits, and folds the fold actions say to cut;
* ``SCORE-MOUNTAIN`` (blue, 5) and ``SCORE-VALLEY`` (green, 3): scored folds;
* ``TAB-HINGE`` (cyan, 4): the folds between faces and their glue tabs, when scored;
* ``PRINT`` (white/black, 7): the labels as TEXT (cap height = text height) and
  the underlines of 6/9 labels;
* ``SCORE-FLAT`` (magenta, 6) only when near-flat folds are scored.

The cut and score lines come from the same walk and the same fold actions as the
cut files (:func:`papertemplates.plot.paths.draw_sheet`, ``folds``: mountain /
valley / flat / tab-hinge -> score, perforate, cut or skip): a skipped fold is not
in the DXF, a perforated one is a whole line (the laser's power, not dashes,
makes a score). No overcut: a laser needs none.

The sheet has y down from its top-left corner; DXF has y up. The one flip is
``y_dxf = height - y``: the DXF's origin is the sheet's bottom-left corner and the
drawing looks exactly like the printed page. Text angles stay as they are (both
counter-clockwise as seen).

Pure: :func:`render_dxfs` returns bytes; equal input gives equal bytes.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

import numpy as np

from ..drawing import CUT, FLAT, LINE, MOUNTAIN, TAB_HINGE, VALLEY, Batches, FillStyle, LineStyle
from ..fabricate.model import Fabrication, FabSheet
from ..plot.paths import draw_sheet as draw_cut_sheet
from .frontend import draw_label
from .style import RenderStyle

PRINT = "PRINT"
#: layer of each stroke role when it is scored, and the layers' colours (AutoCAD colour index)
SCORE_LAYER = {MOUNTAIN: "SCORE-MOUNTAIN", VALLEY: "SCORE-VALLEY", TAB_HINGE: "TAB-HINGE", FLAT: "SCORE-FLAT"}
LAYERS = {"CUT": 1, "SCORE-MOUNTAIN": 5, "SCORE-VALLEY": 3, "TAB-HINGE": 4, PRINT: 7}
FLAT_COLOR = 6

if TYPE_CHECKING:
    from ezdxf.document import Drawing
#: the fold actions of a device file that says nothing (devices.Device's default)
DEFAULT_FOLDS = {MOUNTAIN: "score", VALLEY: "score", FLAT: "skip"}


class DxfBackend(Batches):
    """One sheet as one DXF document (a :class:`~papertemplates.drawing.Backend`).

    folds : fold role -> 'score' | 'perforate' | 'cut' | 'skip' (a role not given is skipped)
    """

    def __init__(self, folds: dict[str, str]):
        self.folds = dict(folds)
        # ezdxf is imported when a page begins: importing it reads its config files
        self._doc: Drawing | None = None
        self._height = 0.0

    def begin_page(self, width: float, height: float, title: str) -> None:
        import ezdxf
        from ezdxf import units

        if self._doc is not None:
            raise ValueError("a DXF holds one sheet; use one DxfBackend per sheet")
        with _fixed_metadata():
            doc = ezdxf.new("R2010", setup=False)
        doc.units = units.MM                       # $INSUNITS = 4
        doc.header["$MEASUREMENT"] = 1             # metric
        for name, color in LAYERS.items():
            doc.layers.add(name, color=color)
        msp = doc.modelspace()
        # drawing extents and limits: the sheet (ezdxf copies a zero extmin of the layout to the header
        # only when it is not zero, so the header gets it directly)
        msp.dxf.limmin, msp.dxf.limmax = (0.0, 0.0), (float(width), float(height))
        msp.dxf.extmin, msp.dxf.extmax = (0.0, 0.0, 0.0), (float(width), float(height), 0.0)
        doc.header["$EXTMIN"], doc.header["$EXTMAX"] = (0.0, 0.0, 0.0), (float(width), float(height), 0.0)
        self._doc, self._msp, self._height = doc, msp, float(height)
        self._title = title

    def _layer(self, role: str) -> str | None:
        if role == CUT:
            return "CUT"
        if role in SCORE_LAYER:
            action = self.folds.get(role, "skip")
            if action == "skip":
                return None
            return "CUT" if action == "cut" else SCORE_LAYER[role]
        if role == LINE:                           # label underlines (draw_label)
            return PRINT
        return None                                # registration marks, decoration: not for a laser

    def _flip(self, points: np.ndarray) -> list[tuple[float, float]]:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return [(float(x), self._height - float(y)) for x, y in p]

    def polyline(self, points: np.ndarray, closed: bool, role: str, style: LineStyle | None = None) -> None:
        """points : (n, 2) float64 sheet mm"""
        layer = self._layer(role)
        if layer is None or len(points) < 2:
            return
        doc = self._page()
        if layer == "SCORE-FLAT" and layer not in doc.layers:
            doc.layers.add(layer, color=FLAT_COLOR)
        self._msp.add_lwpolyline(self._flip(points), format="xy", close=bool(closed), dxfattribs={"layer": layer})

    def polygon(self, points: np.ndarray, role: str, fill: FillStyle | None = None,
                edge: LineStyle | None = None) -> None:
        return None                                # tab shading and mark squares are printed only

    def text(self, text: str, x: float, y: float, size: float, angle: float, role: str,
             anchor: str = "middle") -> None:
        from ezdxf.enums import TextEntityAlignment

        align = TextEntityAlignment.MIDDLE_CENTER if anchor == "middle" else TextEntityAlignment.MIDDLE_LEFT
        entity = self._msp.add_text(text, height=float(size), rotation=float(angle),
                                    dxfattribs={"layer": PRINT})
        entity.set_placement(self._flip(np.array([[x, y]]))[0], align=align)

    def _page(self) -> Drawing:
        if self._doc is None:
            raise ValueError("no page begun (begin_page first)")
        return self._doc

    def end_page(self) -> None:
        self._page()

    def finish(self) -> bytes:
        doc = self._page()
        _fixed_class_order(doc)
        stream = io.StringIO()
        with _fixed_metadata():
            doc.write(stream)
        return doc.encode(stream.getvalue())


def _fixed_class_order(doc: Drawing) -> None:
    """The CLASSES section in one order in every run.

    ezdxf adds a class per entity type in use by iterating a set of type names, so their order
    follows Python's string hashes, which change from process to process: the same sheet gave
    different bytes in different runs. The required classes keep ezdxf's order, the others
    follow by name; writing then adds nothing new (it adds only missing classes).
    """
    from ezdxf.sections.classes import REQUIRED_CLASSES, REQ_R2004

    classes = doc.classes
    classes.add_required_classes(doc.dxfversion)
    required = set(REQUIRED_CLASSES.get(doc.dxfversion, REQ_R2004))
    items = list(classes.classes.items())
    first = [kv for kv in items if kv[0][0] in required]
    rest = sorted((kv for kv in items if kv[0][0] not in required), key=lambda kv: kv[0])
    classes.classes = dict(first + rest)


@contextmanager
def _fixed_metadata() -> Iterator[None]:
    """No timestamps or random GUIDs in the file: equal sheets give equal bytes."""
    import ezdxf

    old = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        yield
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = old


class _Primitives(Batches):
    """Hands a walk's primitives to a backend and keeps its page calls out (the page is the caller's)."""

    def __init__(self, backend):
        self._backend = backend

    def begin_page(self, width, height, title) -> None:
        pass

    def end_page(self) -> None:
        pass

    def polyline(self, points, closed, role, style=None) -> None:
        self._backend.polyline(points, closed, role, style)

    def polygon(self, points, role, fill=None, edge=None) -> None:
        self._backend.polygon(points, role, fill, edge)

    def text(self, text, x, y, size, angle, role, anchor="middle") -> None:
        self._backend.text(text, x, y, size, angle, role, anchor)


def draw_dxf_sheet(sheet: FabSheet, backend, style: RenderStyle, title: str = "") -> None:
    """One sheet as one page: the cut files' walk of its strokes, then its labels."""
    backend.begin_page(sheet.width, sheet.height, title or f"sheet {sheet.index + 1}")
    draw_cut_sheet(sheet, _Primitives(backend))
    for label in sheet.labels:
        draw_label(backend, style, label)
    backend.end_page()


def render_dxfs(fab: Fabrication, folds: dict[str, str] | None = None,
                style: RenderStyle | None = None) -> list[bytes]:
    """One DXF document per sheet, in sheet order.

    folds : the fold actions of the cut files (role -> action); None: a laser's
      default, mountain and valley folds scored, near-flat ones skipped
    """
    style = style if style is not None else RenderStyle()
    out = []
    for sheet in fab.sheets:
        backend = DxfBackend(folds if folds is not None else DEFAULT_FOLDS)
        draw_dxf_sheet(sheet, backend, style, f"{fab.model_name} sheet {sheet.index + 1} of {len(fab.sheets)}")
        out.append(backend.finish())
    return out


__all__ = ["DxfBackend", "render_dxfs", "draw_dxf_sheet", "LAYERS", "SCORE_LAYER", "DEFAULT_FOLDS"]
