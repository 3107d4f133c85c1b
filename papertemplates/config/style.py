"""How printed sheets look, read by the one settings reader (:mod:`.schema`).

:class:`RenderStyle` is a frozen dataclass: a line style per stroke role, a fill per fill
role, the font. It is read from the ``render:`` section of a profile (or any mapping, with
:meth:`RenderStyle.from_mapping`)::

    render:
      font: Helvetica            # Helvetica, Helvetica-Bold, Times-Roman, Courier, ...
      header: true               # model name, scale, "sheet k of n"
      legend: true               # cut / mountain / valley / tab samples
      text_color: "#000000"
      seam_color: "#0040b3"      # seam ids, apart from the black hex vertex labels
      number_color: "#007a33"    # template numbers, apart from both where they shrink to label size
      lines:                     # per stroke role: cut mountain valley flat tab-hinge mark line
        cut:    {width: 0.3mm, color: black}
        valley: {width: 0.25mm, dash: [3mm, 1.5mm], color: "#0059cc"}
        flat:   {visible: false}
      fills:                     # per fill role: tab face mark-fill
        tab: {color: "#e0e0e0"}

Lengths accept units ('0.3mm', '0.01in'; bare numbers are mm); colours are '#rrggbb',
'#rgb', a few names, or [r, g, b] in 0..1. Keys left out keep their defaults; an unknown
or mistyped key is a one-line :class:`ConfigError` 'FILE: render.lines.cut.width: ...'.

The profile's ``print:`` section (:class:`PrintProfile`) lives here too: it says how the
model's own look is printed, and the style carries it to the writers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from functools import lru_cache

from ..drawing import (
    CUT,
    FACE,
    FILL_ROLES,
    FLAT,
    FOLD_ROLES,
    LINE,
    MARK,
    MARK_FILL,
    MOUNTAIN,
    STROKE_ROLES,
    TAB,
    TAB_HINGE,
    VALLEY,
    FillStyle,
    LineStyle,
)
from ..errors import ConfigError
from .schema import (
    Bool,
    Choice,
    Custom,
    Int,
    Key,
    Length,
    ListOf,
    Number,
    Section,
    of,
    read_mapping,
    shown,
)

#: fonts every PDF viewer has (reportlab's standard fonts, never embedded) with
#: their cap height as a fraction of the font size, and the SVG family to ask for
FONTS = {
    "Helvetica": (0.718, "Helvetica, Arial, 'Liberation Sans', 'Nimbus Sans', Arimo, sans-serif", "normal"),
    "Helvetica-Bold": (0.718, "Helvetica, Arial, 'Liberation Sans', 'Nimbus Sans', Arimo, sans-serif", "bold"),
    "Times-Roman": (0.662, "'Times New Roman', Times, serif", "normal"),
    "Times-Bold": (0.676, "'Times New Roman', Times, serif", "bold"),
    "Courier": (0.571, "'Courier New', Courier, monospace", "normal"),
    "Courier-Bold": (0.571, "'Courier New', Courier, monospace", "bold"),
}

COLOR_NAMES = {
    "black": (0.0, 0.0, 0.0), "white": (1.0, 1.0, 1.0), "grey": (0.5, 0.5, 0.5),
    "gray": (0.5, 0.5, 0.5), "lightgrey": (0.83, 0.83, 0.83), "lightgray": (0.83, 0.83, 0.83),
    "red": (0.8, 0.0, 0.0), "blue": (0.0, 0.0, 0.8), "green": (0.0, 0.5, 0.0),
}

#: fold line styles a profile names (profile keys folds.mountain / valley / flat)
FOLD_STYLE_NAMES = ("dashed", "dash-dot", "dotted", "thin", "hidden")
TAB_FILLS = ("neutral", "face")

_HEX = re.compile(r"^#([0-9a-fA-F]{3}|[0-9a-fA-F]{6})$")


def parse_color(v, where) -> tuple[float, float, float]:
    """'#rrggbb', '#rgb', a colour name or [r, g, b] in 0..1 -> (r, g, b) floats in 0..1.

    where : a :class:`Key`, or its text ('profiles/x.yaml: render.text_color')
    """
    if isinstance(v, str):
        s = v.strip()
        if s.lower() in COLOR_NAMES:
            return COLOR_NAMES[s.lower()]
        m = _HEX.match(s)
        if m:
            h = m.group(1)
            if len(h) == 3:
                h = "".join(c * 2 for c in h)
            return (int(h[0:2], 16) / 255.0, int(h[2:4], 16) / 255.0, int(h[4:6], 16) / 255.0)
    elif isinstance(v, (list, tuple)) and len(v) == 3 and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and 0 <= x <= 1 for x in v):
        return (float(v[0]), float(v[1]), float(v[2]))
    raise ConfigError(f"{where}: expected '#rrggbb', one of {', '.join(COLOR_NAMES)}, or [r, g, b] in 0..1, "
                      f"got {shown(v)}")


_LINE_COLORS = {"black": (0.0, 0.0, 0.0), "white": (1.0, 1.0, 1.0)}


def _line_color(v, key: Key) -> tuple[float, float, float] | None:
    """print.line_color: 'auto' (None: the usual colours), black, white or '#rrggbb'."""
    if isinstance(v, str):
        s = v.strip().lower()
        if s == "auto":
            return None
        if s in _LINE_COLORS:
            return _LINE_COLORS[s]
        if _HEX.match(s):
            return parse_color(s, key)
    raise key.error(f"expected auto, black, white or '#rrggbb', got {shown(v)}")


@dataclass(frozen=True)
class PrintProfile:
    """How the model's look (texture, colours) is printed: the ``print:`` section.

    texture : print the faces' texture and colours (false: lines only, to save ink)
    dpi : resolution of the one raster image per sheet
    tab_fill : 'neutral' (the light grey tab shading) or 'face' (the colour of the tab's face)
    bleed : mm the print runs past every cut line, so a slightly off cut shows no white edge
    halo : labels on a painted sheet get a thin outline in the contrasting colour
    line_color : (r, g, b) in [0, 1] for every cut and fold line on a painted sheet, or None to
      keep the usual colours
    jpeg_quality : JPEG quality of the sheet images (1..95)
    """

    texture: bool = True
    dpi: float = 300.0
    tab_fill: str = "neutral"
    bleed: float = 0.5
    halo: bool = True
    line_color: tuple[float, float, float] | None = None
    jpeg_quality: int = 90


PRINT_SECTION = Section({
    "texture": Bool(),
    "dpi": Number(36.0, 1200.0),
    "tab_fill": Choice(TAB_FILLS),
    "bleed": Length(0.0, 5.0),
    "halo": Bool(),
    "line_color": Custom(_line_color),
    # above 95 JPEG files grow with no visible gain
    "jpeg_quality": Int(1, 95),
}, of(PrintProfile))


def _default_lines() -> dict[str, LineStyle]:
    return {
        CUT: LineStyle(width=0.3, rgb=(0.0, 0.0, 0.0)),
        # valley dashed, mountain dash-dot: told apart in black and white too;
        # the colours help on a colour printer
        VALLEY: LineStyle(width=0.25, dash=(3.0, 1.5), rgb=(0.0, 0.35, 0.8)),
        MOUNTAIN: LineStyle(width=0.25, dash=(3.0, 1.0, 0.6, 1.0), rgb=(0.8, 0.15, 0.1)),
        FLAT: LineStyle(width=0.1, dash=(0.4, 0.8), rgb=(0.7, 0.7, 0.7)),
        # the tab's fold: a fine dotted grey line, never solid (solid means cut)
        TAB_HINGE: LineStyle(width=0.2, dash=(0.5, 0.8), rgb=(0.4, 0.4, 0.4), cap="butt"),
        # the cutter's eye looks for crisp corners: butt ends, mitred corner
        MARK: LineStyle(width=0.5, rgb=(0.0, 0.0, 0.0), cap="butt", join="miter"),
        LINE: LineStyle(width=0.2, rgb=(0.0, 0.0, 0.0)),
    }


def _default_fills() -> dict[str, FillStyle]:
    return {
        TAB: FillStyle(rgb=(0.88, 0.88, 0.88)),
        FACE: FillStyle(rgb=(0.85, 0.85, 0.85)),
        MARK_FILL: FillStyle(rgb=(0.0, 0.0, 0.0)),
    }


def luminance(rgb) -> float:
    """Relative luminance (WCAG, sRGB) of rgb in [0, 1]."""
    c = [v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4 for v in rgb]
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


@lru_cache(maxsize=65536)
def _text_width(text: str, font: str, cap: float) -> float:
    # labels repeat (hex ids, seam ids): worth a cache; reportlab only when text is measured
    from reportlab.pdfbase.pdfmetrics import stringWidth

    return stringWidth(text, font, cap / FONTS[font][0])


@dataclass(frozen=True)
class RenderStyle:
    """Everything a print writer needs to know about looks.

    lines : LineStyle per stroke role (papertemplates.drawing.STROKE_ROLES)
    fills : FillStyle per fill role (papertemplates.drawing.FILL_ROLES)
    font : a key of :data:`FONTS`
    header, legend : draw the header line / the legend on every sheet
    text_rgb : colour of all text, in [0, 1]
    seam_rgb : colour of seam ids (role 'edge'), so they never pass for hex vertex labels
    number_rgb : colour of template numbers (role 'template'): where one shrinks to the labels'
      size (a small piece, on a tab) it must not pass for a hex vertex label or a seam id
    printing : how the model's texture and colours are printed (the profile's ``print:`` section)
    """

    lines: dict = field(default_factory=_default_lines)
    fills: dict = field(default_factory=_default_fills)
    font: str = "Helvetica"
    header: bool = True
    legend: bool = True
    text_rgb: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seam_rgb: tuple[float, float, float] = (0.0, 0.25, 0.7)
    number_rgb: tuple[float, float, float] = (0.0, 0.48, 0.2)
    printing: PrintProfile = field(default_factory=PrintProfile)

    def halo_color(self, role: str) -> tuple[float, float, float]:
        """The outline behind a label of `role` on a painted sheet: white behind dark text, black
        behind light text (the contrast rule: relative luminance below or above one half)."""
        return (1.0, 1.0, 1.0) if luminance(self.text_color(role)) < 0.5 else (0.0, 0.0, 0.0)

    def text_color(self, role: str) -> tuple[float, float, float]:
        """Colour of a label of `role`."""
        if role == "edge":
            return self.seam_rgb
        return self.number_rgb if role == "template" else self.text_rgb

    def __post_init__(self):
        # every role present, whatever the caller passed; code building a style gets the same
        # refusals as a file (a solid fold line would read as a cut)
        object.__setattr__(self, "lines", {**_default_lines(), **dict(self.lines)})
        object.__setattr__(self, "fills", {**_default_fills(), **dict(self.fills)})
        for role in FOLD_ROLES:
            _fold_needs_dash(self.lines[role], Key("", ("render", "lines", role)))
        if self.font not in FONTS:
            raise ConfigError(f"render.font: expected one of {', '.join(FONTS)}, got {self.font!r}")

    def line(self, role: str) -> LineStyle:
        """The style of stroke role `role` (LINE's style for an unknown role)."""
        return self.lines.get(role, self.lines[LINE])

    def fill(self, role: str) -> FillStyle:
        return self.fills.get(role, self.fills[FACE])

    @property
    def cap_ratio(self) -> float:
        """Cap height / font size of the font."""
        return FONTS[self.font][0]

    def text_width(self, text: str, cap: float) -> float:
        """Width in mm of `text` set in this style's font at cap height `cap` mm."""
        return _text_width(text, self.font, float(cap))

    @classmethod
    def from_mapping(cls, d: dict | None, where: str | Key = "render") -> RenderStyle:
        """Build a style from plain values (see the module docstring for the keys).

        d : mapping from YAML, or None for all defaults
        where : named in error messages, e.g. 'profiles/a4-print.yaml: render' (or a Key)

        Raises a one-line ConfigError 'FILE: render.key: ...'.
        """
        kw, _ = read_render(d, where if isinstance(where, Key) else Key.parse(where))
        return cls(**kw)


def _fold_needs_dash(ls: LineStyle, key: Key) -> None:
    if ls.visible and not ls.dash:
        raise key.error("a fold line needs a dash pattern, e.g. dash: [3mm, 1.5mm] (on the print solid "
                        "means cut)")


def _dash(v, key: Key) -> tuple[float, ...]:
    values = ListOf(Length(0.0, 100.0), "a list of lengths such as [3mm, 1.5mm]", max_len=8).read(
        [] if v is None else v, key)
    if values and sum(values) <= 0:
        raise key.error(f"the dash lengths must not all be 0, got {shown(v)}")
    return values


_LINE_FIELDS = {
    "width": Length(0.0, 5.0, above=True),
    "dash": Custom(_dash),
    "color": Custom(parse_color),
    "visible": Bool(),
}
_FILL_FIELDS = {"color": Custom(parse_color), "visible": Bool()}
_RENAMED = {"color": "rgb"}


def _restyled(base, given: dict):
    """`base` (a LineStyle or FillStyle) with the given keys replaced ('color' sets rgb)."""
    return replace(base, **{_RENAMED.get(k, k): v for k, v in given.items()})


def _lines(value, key: Key) -> dict[str, LineStyle]:
    given = read_mapping({role: Section(_LINE_FIELDS) for role in STROKE_ROLES}, value, key)
    lines = _default_lines()
    for role, spec in given.items():
        lines[role] = _restyled(lines[role], spec)
        if role in FOLD_ROLES:
            _fold_needs_dash(lines[role], key.child(role))
    return lines


def _fills(value, key: Key) -> dict[str, FillStyle]:
    given = read_mapping({role: Section(_FILL_FIELDS) for role in FILL_ROLES}, value, key)
    fills = _default_fills()
    for role, spec in given.items():
        fills[role] = _restyled(fills[role], spec)
    return fills


#: the ``render:`` keys
RENDER_FIELDS = {
    "font": Choice(tuple(FONTS)),
    "header": Bool(),
    "legend": Bool(),
    "text_color": Custom(parse_color),
    "seam_color": Custom(parse_color),
    "number_color": Custom(parse_color),
    "lines": Custom(_lines),
    "fills": Custom(_fills),
}
#: file key -> RenderStyle field, where they differ
_FIELD_OF = {"text_color": "text_rgb", "seam_color": "seam_rgb", "number_color": "number_rgb"}


def read_render(value, key: Key) -> tuple[dict, frozenset[str]]:
    """A ``render:`` mapping read: (RenderStyle keyword arguments for the keys present, the
    stroke roles its ``lines`` styles explicitly)."""
    given = read_mapping(RENDER_FIELDS, value, key)
    styled = frozenset(value["lines"]) if "lines" in given else frozenset()
    return {_FIELD_OF.get(k, k): v for k, v in given.items()}, styled


def fold_line(base: LineStyle, name: str, where="folds") -> LineStyle:
    """The line style for a named fold style ('dashed', 'dash-dot', 'dotted', 'thin', 'hidden'),
    keeping `base`'s colour and width where the name does not set them."""
    if name == "dashed":
        return replace(base, dash=(3.0, 1.5), visible=True)
    if name == "dash-dot":
        return replace(base, dash=(3.0, 1.0, 0.6, 1.0), visible=True)
    if name == "dotted":
        return replace(base, dash=(0.6, 1.0), visible=True)
    if name == "thin":
        return LineStyle(width=0.1, dash=(0.4, 0.8), rgb=(0.7, 0.7, 0.7))
    if name == "hidden":
        return replace(base, visible=False)
    raise ConfigError(f"{where}: expected one of {', '.join(FOLD_STYLE_NAMES)} (solid is kept for cut lines: "
                      f"on the print solid means cut), got {shown(name)}")


def profile_style(render: dict, styled: frozenset[str], fold_names: dict[str, str], printing: PrintProfile,
                  key: Key) -> RenderStyle:
    """The style a profile asks for.

    render, styled : the ``render:`` section as :func:`read_render` gives it
    fold_names : role -> fold style name, the profile's ``folds.mountain / valley / flat``;
      a line the render section styles explicitly wins over its fold style name
    printing : the profile's ``print:`` section
    key : the ``folds`` section's key, for errors
    """
    kw = dict(render)
    lines = dict(kw.pop("lines", _default_lines()))
    defaults = _default_lines()
    for role, name in fold_names.items():
        if role in styled:
            continue
        base = defaults[role] if role != FLAT else LineStyle(width=0.15, rgb=(0.55, 0.55, 0.55))
        lines[role] = fold_line(base, name, key.child(role))
    return RenderStyle(lines=lines, printing=printing, **kw)
