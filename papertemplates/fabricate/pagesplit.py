"""Split for pages: empty a thin sheet into the others' room, cutting templates along folds.

What Pepakura users do by hand. The optimizer grows templates up to a sheet each, and a few
big sprawling ones fill a page each with nothing else fitting beside them. After the tabs
are final and the templates are packed, while the sheets are more than the templates' area
needs, each round takes the thinnest sheet and moves its templates into the room the other
sheets leave, without moving theirs (:mod:`papertemplates.layout.holes`): whole where one
fits, else cut in two along a fold (a link of its growth tree, so both parts stay connected
and unfold as before) at the fold that most shrinks the larger part's smallest enclosing
rectangle, and the parts tried in turn (a part with no room cut again). Each new seam gets
its tab from the ordinary tab placement (the tabs of the templates not cut are kept). A
round is kept only when the sheet is emptied: a cut costs the person one more piece and one
more seam to glue, so a page must pay for it. At most `limit` cuts in all
(``layout.page_splits``).

The fabrication's own steps (tabs, outlines) come in as callables (:class:`Steps`) so this
module needs nothing of :mod:`.build`; the result is the tabbed templates, outlines and
placements of the last round kept (the inputs themselves when none was).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ..mesh import Mesh
from ..unfold.net import Template
from .refine import growth_order, take_faces

if TYPE_CHECKING:
    from .build import TabbedTemplates

#: a part of fewer faces than this is not cut off: a sliver of a piece saves no room and the
#: tab repairs glue such templates back (``build.MERGE_MAX_FACES`` = 4)
MIN_PART_FACES = 6
#: sheets a round tries to empty, thinnest first (2 emptied none more on three bunny nets at 200 mm,
#: for 25-150 % more time)
SHEETS_TRIED = 1
#: folds a template is tried at, best first, when a cut cannot be made (no tab for its seam)
FOLDS_TRIED = 3


@dataclass(frozen=True)
class Cut:
    """One fold of a template to cut along.

    template : index of the template; child : position (in the template's growth order) of the
    face whose link to its parent is cut; edge : the mesh edge of that fold; larger : mm², the
    smallest enclosing rectangle of the larger part (what the cut is chosen by)
    """

    template: int
    child: int
    edge: int
    larger: float


@dataclass(frozen=True, eq=False)
class PageSplits:
    """What :func:`split_for_pages` gives: the tabbed templates (``n_page_split`` set), their
    outlines and placements, the sheets before, and the sheets searched for room in all."""

    tabbed: TabbedTemplates
    outlines: list
    placements: list
    sheets_before: int
    tried: int

    @property
    def sheets(self) -> int:
        return _sheets(self.placements)


@dataclass(frozen=True)
class Steps:
    """The fabrication's steps the split needs (:mod:`.build`'s, so this module imports none of it).

    retab : (tabbed, templates) -> the tabs of `templates`, `tabbed`'s templates with some cut
      along folds: every tab of `tabbed` kept as it is, tabs placed only on the new seams;
    outline : tabbed -> the outlines of its templates (``.outer``, ``.footprint`` (n, 2) float64
      mm, each in its template's frame)
    """

    retab: Callable[[TabbedTemplates, list[Template]], TabbedTemplates]
    outline: Callable[[TabbedTemplates], list]


@dataclass(frozen=True)
class Area:
    """The printable area: width x height mm from `origin` (paper mm), and the gap kept between templates."""

    width: float
    height: float
    origin: tuple[float, float]
    gap: float

    @property
    def mm2(self) -> float:
        return self.width * self.height


def split_for_pages(mm: Mesh, tabbed: TabbedTemplates, outlines: list, placements: list, limit: int,
                    area: Area, min_seam: float, steps: Steps) -> PageSplits:
    """Empty thin sheets into the room the other sheets leave, cutting templates along folds
    where a whole one finds no room; at most `limit` cuts in all.

    Each round takes the thinnest sheet (least template area) and moves its templates, largest
    first, each whole or else cut at its best fold (:func:`best_fold`, the parts tried in turn,
    a part that finds no room cut again while cuts are left), into the room of the other sheets
    without moving their templates (:func:`papertemplates.layout.holes.place_in_holes`, fullest
    sheet first). The round is kept only when the sheet is emptied: a cut must pay for itself
    with a page. The rounds end at the first sheet not emptied, or once the sheets are as few as
    the templates' area needs.

    placements : the templates' placements as packed (``.sheet``, ``.rotation``, ``.offset``,
    ``.apply``); min_seam : mm, the shortest seam that takes a tab (``tabs.min_length``)
    """
    before = _sheets(placements)
    best = PageSplits(tabbed, outlines, placements, before, 0)
    tried = 0
    while True:
        floor = math.ceil(sum(_area(_shape(o)) for o in best.outlines) / area.mm2 - 1e-9)
        if best.sheets <= max(1, floor):
            break                       # the area needs these sheets: nothing to save
        won = None
        fill = _fills(best.outlines, best.placements, area.mm2)
        for thin in sorted(fill, key=lambda s: (fill[s], s))[:SHEETS_TRIED]:
            won, n = _empty_sheet(mm, best, thin, area, min_seam, steps, limit - best.tabbed.n_page_split)
            tried += n
            if won is not None:
                break
        if won is None:
            break
        best = won
    return replace(best, tried=tried)


def _empty_sheet(mm: Mesh, state: PageSplits, thin: int, area: Area, min_seam: float, steps: Steps,
                 cuts_left: int) -> tuple[PageSplits | None, int]:
    """`state` with sheet `thin` emptied into the others' room (see :func:`split_for_pages`), or
    None; and the sheets searched for room."""
    from ..layout.holes import SheetRoom

    fill = _fills(state.outlines, state.placements, area.mm2)
    tabbed, outlines = state.tabbed, list(state.outlines)
    placements = list(state.placements)
    todo = sorted((i for i, p in enumerate(placements) if p.sheet == thin),
                  key=lambda i: (-_area(_shape(outlines[i])), i))
    targets = sorted((s for s in fill if s != thin), key=lambda s: (-fill[s], s))
    if not targets:
        return None, 0                  # one sheet: nowhere to go
    rooms = {s: SheetRoom([p.apply(_shape(outlines[j])) for j, p in enumerate(placements) if p.sheet == s],
                          area.width, area.height, area.gap, area.origin) for s in targets}
    searched = 0
    while todo:
        i = todo.pop(0)
        spot = None
        piece = rooms[targets[0]].turned(_shape(outlines[i]))
        for s in targets:
            searched += 1
            got = rooms[s].fit(piece)
            if got is not None:
                spot = replace(placements[i], sheet=s, rotation=got[0], offset=got[1])
                rooms[s].add(spot.apply(_shape(outlines[i])))
                break
        if spot is not None:
            placements[i] = spot
            continue
        if cuts_left <= 0:
            return None, searched
        made = None
        for cut in best_folds(mm, tabbed.templates[i], i, min_seam, FOLDS_TRIED):
            made = _made_cut(tabbed, outlines, cut, steps)
            if made is not None:
                break
        if made is None:
            return None, searched
        trial, outs = made
        placements = _renumbered(placements, i)
        tabbed = replace(trial, n_split=tabbed.n_split, n_merged=tabbed.n_merged, n_moved=tabbed.n_moved,
                         n_unslit=tabbed.n_unslit, n_page_split=tabbed.n_page_split + 1)
        outlines = outs
        cuts_left -= 1
        todo = sorted([_after_cut(j, i) for j in todo] + [i, i + 1], key=lambda j: (-_area(_shape(outlines[j])), j))
    return PageSplits(tabbed, outlines, _numbered(placements), state.sheets_before, 0), searched


def _made_cut(tabbed: TabbedTemplates, outlines: list, cut: Cut, steps: Steps
              ) -> tuple[TabbedTemplates, list] | None:
    """The templates with `cut` made and their tabs placed, and their outlines; None when the new
    seam gets no tab, another seam loses its own, or a template already placed changes outline."""
    trial = steps.retab(tabbed, cut_template(list(tabbed.templates), cut))
    if not _seam_has_tab(trial, cut.edge) or len(trial.tabless) > len(tabbed.tabless):
        return None
    outs = steps.outline(trial)
    i = cut.template
    moved = [_after_cut(j, i) for j in range(len(outlines))]
    if any(not np.array_equal(_shape(outs[moved[j]]), _shape(outlines[j])) for j in range(len(outlines)) if j != i):
        return None
    return trial, outs


def _fills(outlines: list, placements: list, area: float) -> dict[int, float]:
    """Share of the area each sheet's templates cover."""
    fill: dict[int, float] = {}
    for o, p in zip(outlines, placements):
        fill[p.sheet] = fill.get(p.sheet, 0.0) + _area(_shape(o)) / area
    return fill


def _after_cut(i: int, cut: int) -> int:
    """Index of template i once template `cut` is cut (its branch goes right after it)."""
    return i if i <= cut else i + 1


def _renumbered(placements: list, cut: int) -> list:
    """The placements once template `cut` is cut: its branch, right after it, where it was."""
    return placements[:cut + 1] + [placements[cut]] + placements[cut + 1:]


def _numbered(placements: list) -> list:
    """The placements with the sheets numbered in build order (the sheet of template 1 first, ...),
    emptied sheets gone."""
    first: dict[int, int] = {}
    for i, p in enumerate(placements):
        first.setdefault(p.sheet, i)
    renum = {s: k for k, s in enumerate(sorted(first, key=first.__getitem__))}
    return [replace(p, sheet=renum[p.sheet]) for p in placements]


def best_fold(mm: Mesh, tpl: Template, index: int, min_seam: float) -> Cut | None:
    """The fold of `tpl` whose cut leaves the smallest larger part (by smallest enclosing
    rectangle of its faces), both parts at least :data:`MIN_PART_FACES` faces and the fold at
    least `min_seam` long; None when no fold qualifies. On a tie the fold nearer the root."""
    got = best_folds(mm, tpl, index, min_seam, 1)
    return got[0] if got else None


def best_folds(mm: Mesh, tpl: Template, index: int, min_seam: float, n: int) -> list[Cut]:
    """The `n` best folds of `tpl` in :func:`best_fold`'s order (a cut whose seam gets no tab
    or whose tabs change another template is not made: the next is tried)."""
    import shapely

    tpl = growth_order(tpl)
    k = len(tpl.faces)
    inside = _subtrees(tpl.parent)                          # (k, k) bool: j below or at i
    sizes = inside.sum(axis=1)
    child = np.nonzero((tpl.parent >= 0) & (sizes >= MIN_PART_FACES) & (k - sizes >= MIN_PART_FACES))[0]
    if len(child) == 0:
        return []
    edges = _link_edges(mm, tpl, child)
    long_enough = mm.edge_length[edges] >= min_seam
    child, edges = child[long_enough], edges[long_enough]
    if len(child) == 0:
        return []
    corners = tpl.points.reshape(k, 6)
    parts = np.array([shapely.multipoints(corners[m].reshape(-1, 2)) for c in child
                      for m in (inside[c], ~inside[c])], dtype=object)
    boxes = shapely.area(shapely.minimum_rotated_rectangle(parts)).reshape(-1, 2)
    larger = boxes.max(axis=1)
    order = np.argsort(larger, kind="stable")[:n]           # the first lowest: nearer the root
    return [Cut(index, int(child[b]), int(edges[b]), float(larger[b])) for b in order.tolist()]


def cut_template(templates: list[Template], cut: Cut) -> list[Template]:
    """`templates` with ``cut.template`` cut at its fold: the part holding the seed in its
    place, the branch right after it (it glues onto the part before it); every template's
    ``sheet`` renumbered to its position, as the tab repairs number them."""
    tpl = growth_order(templates[cut.template])
    branch = _subtrees(tpl.parent)[cut.child]
    halves = [take_faces(tpl, ~branch), take_faces(tpl, branch)]
    pieces = templates[:cut.template] + halves + templates[cut.template + 1:]
    return [Template(t.faces, t.points, t.parent, i, t.rotation) for i, t in enumerate(pieces)]


def _subtrees(parent: np.ndarray) -> np.ndarray:
    """(k, k) bool: [i, j] when face j is i or below i in the growth tree (parents come first)."""
    k = len(parent)
    above = np.eye(k, dtype=bool)           # [j, i]: i is j or an ancestor of j
    for j in range(k):
        p = int(parent[j])
        if p >= 0:
            above[j] |= above[p]
    return above.T


def _link_edges(mm: Mesh, tpl: Template, child: np.ndarray) -> np.ndarray:
    """(c,) int64 mesh edge between each face ``tpl.faces[child]`` and its parent's face."""
    f = tpl.faces[child]
    pf = tpl.faces[tpl.parent[child]]
    side = np.argmax(mm.neighbor[f] == pf[:, None], axis=1)
    return mm.face_edges[f, side].astype(np.int64)


def _seam_has_tab(tabbed: TabbedTemplates, edge: int) -> bool:
    sid = int(tabbed.roles.seam_id[edge])
    return sid > 0 and sid not in set(tabbed.tabless)


def _shape(outline) -> np.ndarray:
    """(n, 2) float64 what the layout keeps clear of one template's outline."""
    return outline.outer if outline.footprint is None else outline.footprint


def _sheets(placements: Sequence) -> int:
    return max((p.sheet for p in placements), default=-1) + 1


def _area(points: np.ndarray) -> float:
    """Shoelace area of a polygon, points : (n, 2) float64."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
