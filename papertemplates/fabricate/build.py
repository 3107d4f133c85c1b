"""From a mesh and a profile to fabricated sheets: scale, unfold, tabs, outlines, layout, folds, labels."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace

import numpy as np

from .. import drawing
from ..config.profile import Profile
from ..errors import ConfigError, SheetError
from ..geometry import boxes_apart
from ..layout import pack
from ..look import paint_faces
from ..mesh import Mesh
from ..slivers import SliverReport, remove_slivers
from ..tolerance import TOL, Tolerance
from ..unfold import UnfoldOptions, unfold
from ..unfold.grow import check_faces_fit
from ..unfold.metrics import compute_metrics
from ..unfold.net import Net, Sheet, Template
from .fit import no_id_room_edges
from .labels import (Options, box_corners, box_offsets, choose_picks, edge_options, label_box, labels_of, paper_points,
                     place_on_tabs, place_template_numbers, reads_upside_down, share_points, tab_corner_options,
                     tab_number_options, tab_options, template_options, text_width, vertex_options)
from .model import (FabSheet, FabStats, FabTemplate, Fabrication, Fill, Label, LabelReport, LabelShare, Paper,
                    Stroke, Tab, TemplatePlacement)
from .outline import template_outline
from .refine import Join, build_order, leaf_moves, merge_small, slit_moves, split_templates
from .registration import registration_marks, sheet_origin
from .scale import model_scale, scaled_mesh
from .seams import EdgeRoles, edge_roles
from .tabs import PULL_BACK, STEEP_SIDES, place_all_tabs, room_for_ids, tab_size


@dataclass(frozen=True, eq=False)
class FabResult:
    """What :func:`fabricate` returns.

    fabrication : the sheets for the writers
    mesh : the mesh scaled into mm (the one the sheets were made from)
    net : the net as placed on the paper (mm, paper coordinates, several templates per sheet)
    roles : folds and seams of the net
    notes : sentences for the user (dropped labels, ignored settings)
    stats : counts, labels kept and dropped, placements (also ``fabrication.stats``)
    """

    fabrication: Fabrication
    mesh: Mesh
    net: Net
    roles: EdgeRoles
    stats: FabStats
    notes: tuple[str, ...] = ()
    #: what the sliver removal did to the mesh before unfolding
    slivers: SliverReport | None = None


def unfolding_sheet(profile: Profile) -> Sheet:
    """The sheet the unfolder gets: the printable area less the tab width on every side."""
    x0, y0, x1, y1 = profile.printable
    room = profile.tabs.width if profile.tabs.enabled else 0.0
    w, h = (x1 - x0) - 2 * room, (y1 - y0) - 2 * room
    if w <= 0 or h <= 0:
        raise ConfigError(f"{profile.source}: tabs.width: {room:g} mm tabs leave no room on the "
                          f"{x1 - x0:.0f} x {y1 - y0:.0f} mm printable area")
    return Sheet(w, h)


#: the optimizer inside ``fab`` ends once this many search steps in a row found nothing better
#: (about 10 s of its steps on bunny-mc1908 at 200 mm; at 300 it stopped that search after 20 s
#: of its 30 with 35 templates, 32 with the whole budget)
PATIENCE = 800


#: environment variable: run the optimizer for exactly this many search steps on one worker
#: instead of for its time budget, so a run gives the same net on any machine and under any load
#: (scripted runs, the test suite)
STEPS_ENV = "PAPERTEMPLATES_OPTIMIZE_STEPS"


#: nets the optimizer hands over (each worker's pool, :data:`papertemplates.optimize.search.POOL`):
#: the one with the fewest pieces and tab-less seams once its tabs are placed is used
CANDIDATES = 6
#: seconds of the optimizer's budget left for judging its candidates, per face (two full tab
#: placements and four partial ones: bunny-mc1908 1.1 s of CPU, dino-mc5492 1.8 s at 200 mm).
#: 0: the judge runs after the budget. At 8e-4 the dinosaur's search lost 4.4 s of its 30 and
#: came out at 126-128 pieces at 150 mm instead of 107 (quiet machine, bench_pieces.py)
JUDGE_S_PER_FACE = 0.0


def _fewest_pieces(mm: Mesh, nets: tuple[Net, ...], sheet: Sheet, profile: Profile, eps: float,
                   tol: Tolerance) -> tuple[Net, TabbedTemplates | None]:
    """The net of `nets` with the lowest cost once its tabs are placed
    (:func:`papertemplates.optimize.search.tabbed_cost` of :func:`_judge`), and those tabs (None
    when there was one net, so nothing was judged); the first of the lowest on a tie. The search
    scores its nets without the fabrication's tabs, so a net it ranks lower may need fewer splits
    or leave fewer seams without a tab. A candidate whose search
    cost (``net.search.cost``) is already above the lowest judged cost is not judged."""
    from ..optimize.pieces import mean_edge_length

    if len(nets) == 1:
        return nets[0], None
    mean_len = mean_edge_length(mm)                   # the optimizer's unit of cost
    judged: list[TabbedTemplates] = []
    costs: list[float | None] = []
    for net in nets:
        lowest = min((c for c in costs if c is not None), default=math.inf)
        search_cost = net.search.cost if net.search is not None else None
        if search_cost is not None and search_cost >= lowest:
            # its search cost is about a lower bound of its cost with tabs (templates, seams too
            # short for a tab): it cannot win, so its tabs are not placed
            costs.append(None)
            continue
        tabbed, cost = _judge(mm, list(net.templates), judged, sheet, profile, eps, tol, mean_len)
        judged.append(tabbed)
        costs.append(cost)
    best = min((i for i, c in enumerate(costs) if c is not None), key=lambda i: (costs[i], i))
    winner = replace(nets[best], settings={**nets[best].settings, "candidates": len(nets), "candidate": best,
                                           "candidate_costs": [None if c is None else round(c, 3) for c in costs]})
    return winner, judged[sum(c is not None for c in costs[:best])]


def _judge(mm: Mesh, local: list, judged: list[TabbedTemplates], sheet: Sheet, profile: Profile, eps: float,
           tol: Tolerance, mean_len: float) -> tuple[TabbedTemplates, float]:
    """Tabs of one candidate and its cost as fabricated, estimated: every blocked slit (a tab-less
    seam inside a template) becomes one more piece and a seam with a tab, as the split that opens
    it would make it. The tabs of templates an earlier candidate of `judged` already had are
    kept (:func:`_retab` on the one sharing the most), so a pool of nets that differ by a few
    templates costs little more than one placement."""
    from ..optimize.search import tabbed_cost

    base = max(judged, key=lambda b: len(_same_templates(b.templates, local)), default=None)
    if base is None or not _same_templates(base.templates, local):
        tabbed = _tab_net(mm, local, sheet, profile, eps, tol)
    else:
        tabbed = _retab(mm, base, local, sheet, profile, eps, tol)
    blocked = len(_blocked_slits(tabbed.roles, tabbed.ft, list(tabbed.tabless)))
    cut = float(mm.edge_length[tabbed.roles.seam_edge].sum())
    return tabbed, tabbed_cost(cut, mean_len, len(local) + blocked, len(tabbed.tabless) - blocked)


def _fixed_steps() -> int | None:
    v = os.environ.get(STEPS_ENV)
    if v is None or v == "":
        return None
    try:
        n = int(v)
    except ValueError:
        raise ConfigError(f"{STEPS_ENV}={v!r}: expected a whole number of search steps (0 or more)") from None
    if not 0 <= n <= 1_000_000:
        raise ConfigError(f"{STEPS_ENV}={v!r}: expected a whole number of search steps from 0 to 1000000")
    return n


def _unfold(mesh: Mesh, sheet: Sheet, profile: Profile, notes: list[str], progress=None,
            eps: float = 0.0, tol: Tolerance = TOL, steps: int | None = None) -> tuple[Net, TabbedTemplates | None]:
    """The net as the profile's ``unfold`` says, and the tabs the optimizer's judge placed on it
    (None when none were: the paper's strategies, one candidate)."""
    u = profile.unfold
    if u.strategy == "optimize" and u.time_budget > 0:
        from ..optimize import TabRoom, optimize_candidates

        t = profile.tabs
        # the smallest tab: min_width at the steepest sides tabs.py falls back to
        room = TabRoom.of(t.min_length, t.min_width, max(t.angle, STEEP_SIDES[-1]), PULL_BACK) if t.enabled else None
        if room is not None and profile.model.faces is not None and profile.labels.edge:
            # a simplified model is meant to carry every label: a seam where a face has no room
            # for its id is avoided as a seam too short for a tab is
            room = replace(room, fold_first=no_id_room_edges(mesh, profile.labels))
        # one template per sheet: the fabrication lays out templates with their tabs itself
        steps = _fixed_steps() if steps is None else steps
        try:
            # fixed steps run on one worker (a fixed net); else the optimizer's own choice of workers
            # the judge of the candidates runs within the budget too
            budget = u.time_budget
            if t.enabled:
                budget = max(0.5 * budget, budget - JUDGE_S_PER_FACE * mesh.n_faces)
            candidates = optimize_candidates(mesh, sheet, budget_s=budget, seed=u.seed, tabs=room,
                                             progress=progress, patience=PATIENCE, iterations=steps,
                                             workers=1 if steps is not None else None,
                                             keep=CANDIDATES if t.enabled else 1)
        except SheetError as exc:
            if not str(exc).startswith("internal:"):
                raise
            # a known optimizer defect (a template grown past its sheet): the paper's algorithm
            # still gives a valid net, and the person is told
            notes.append(f"the optimizer failed ({exc}); the paper's strategy 1 was used instead "
                         "(please report this mesh)")
            return unfold(mesh, sheet, UnfoldOptions(strategy=1, start=u.start, angles=u.angles,
                                                     n_angles=u.n_angles)), None
        net, judged = _fewest_pieces(mesh, candidates, sheet, profile, eps, tol)
        if net.search is not None and net.search.interrupted:
            notes.append("the optimizer was interrupted (Ctrl-C): the best net found so far is used")
        # the search keeps no build order: number the templates so each glues onto an earlier one
        return replace(net, templates=tuple(build_order(mesh, list(net.templates)))), judged
    if u.strategy in (1, 2, "optimize"):
        # strategy: optimize with no time: the paper's strategy 1
        strategy = u.strategy if isinstance(u.strategy, int) else 1
        return unfold(mesh, sheet, UnfoldOptions(strategy=strategy, start=u.start, angles=u.angles,
                                                 n_angles=u.n_angles)), None
    n = mesh.n_faces
    starts = sorted({(i * n) // u.starts for i in range(u.starts)} | {u.start % n})
    nets = [unfold(mesh, sheet, UnfoldOptions(strategy=strategy, start=s, angles=u.angles, n_angles=u.n_angles))
            for s in starts for strategy in (1, 2)]
    # fewest sheets, then the shortest cut; the first such on a tie
    return min(nets, key=lambda net: (net.metrics.sheets, net.metrics.boundary_length)), None


#: how often templates are split to open slits for tabs (each round re-places the tabs of the
#: templates it split)
MAX_SPLIT_ROUNDS = 3
#: templates of at most this many faces are glued back onto a neighbour where they fit
MERGE_MAX_FACES = 4
#: trials of gluing small templates back (each re-places the tabs of the templates it changed)
MERGE_ROUNDS = 3
#: trials of moving faces across tab-less seams (each re-places the tabs of the templates it changed)
MOVE_ROUNDS = 2


def _seam_sides(roles: EdgeRoles, seams) -> list[tuple[int, list[tuple[int, int]]]]:
    """(seam id, [(face, side), ...]) of each of `seams` (ids) that has a side, by id."""
    if len(seams) == 0:
        return []
    want = np.zeros(len(roles.seam_edge) + 1, bool)
    want[np.asarray(seams, dtype=np.int64)] = True
    sel = np.nonzero(want[roles.side_seam])[0]
    sel = sel[np.argsort(roles.side_seam[sel], kind="stable")]
    sides: dict[int, list[tuple[int, int]]] = {}
    for q in sel.tolist():
        sides.setdefault(int(roles.side_seam[q]), []).append((int(roles.side_face[q]), int(roles.side_k[q])))
    return list(sides.items())


def _blocked_slits(roles: EdgeRoles, ft: np.ndarray, tabless: list[int]) -> list[tuple[int, int]]:
    """(face, face) of each tab-less seam whose two sides lie on one template."""
    out = []
    for _, sides in _seam_sides(roles, tabless):
        if len(sides) == 2 and ft[sides[0][0]] == ft[sides[1][0]]:
            out.append((sides[0][0], sides[1][0]))
    return out


def _face_template(n: int, templates) -> np.ndarray:
    out = np.full(n, -1, dtype=np.int64)
    for i, t in enumerate(templates):
        out[t.faces] = i
    return out


def _face_points(n: int, templates) -> np.ndarray:
    out = np.full((n, 3, 2), np.nan)
    for t in templates:
        out[t.faces] = t.points
    return out


def _transform(points: np.ndarray, rot: float, off) -> np.ndarray:
    c, s = math.cos(rot), math.sin(rot)
    x, y = points[..., 0], points[..., 1]
    return np.stack([c * x - s * y + off[0], s * x + c * y + off[1]], axis=-1)


def fabricate(mesh: Mesh, profile: Profile, tol: Tolerance = TOL, progress=None, steps: int | None = None
              ) -> FabResult:
    """Turn `mesh` (in its own units) into sheets of paper as `profile` says.

    progress : callable(:class:`papertemplates.optimize.Progress`) while the optimizer runs
    steps : run the optimizer exactly this many steps on one worker (as PAPERTEMPLATES_OPTIMIZE_STEPS)
    """
    notes: list[str] = []
    factor = model_scale(mesh, profile.model, profile.source)
    mm, slivers = _clean_mesh(scaled_mesh(mesh, factor), profile, notes)
    sheet = unfolding_sheet(profile)
    _check_faces_fit(mm, sheet, profile, factor)
    eps = tol.length("overlap", max(profile.paper.width, profile.paper.height))
    net, judged = _unfold(mm, sheet, profile, notes, progress, eps, tol, steps)
    tabbed = _tabbed_templates(mm, net, sheet, profile, eps, tol, notes, judged)
    tabbed = _tabs_for_ids(mm, tabbed, profile, eps)
    outlines = _outlines(tabbed.templates, tabbed.tabs_of(), tabbed.roles, tabbed.ft, tabbed.fp, mm)
    notes.extend(_too_small_notes(outlines))
    placements = _placements(outlines, profile)
    tabbed, outlines, placements = _split_for_pages(mm, sheet, profile, eps, tol, tabbed, outlines, placements, notes)
    placed_net, placed_pts = _placed_net(net, mm, tabbed.templates, placements, profile, tol)
    # besides the labels left out: corners no label identifies at their paper point, labels on tabs
    dropped: dict[str, list] = {"vertex": [], "edge": [], "template": [], "unshown": [], "on_tabs": []}
    sheets = _sheets(mm, profile, tabbed, outlines, placements, placed_pts, dropped)
    labels = label_report(profile, mm, tabbed.roles, len(tabbed.templates), sheets, dropped)
    notes.extend(_label_notes(profile, labels))
    notes.extend(_tabless_notes(mm, profile, tabbed))
    stats = _stats(profile, sheet, len(net.templates), tabbed, labels, placements)
    # the file's look, mapped onto the faces as printed (after scaling and sliver removal)
    paint = paint_faces(mesh.look, mm.vertices, mm.faces, factor) if mesh.look is not None else None
    size = np.ptp(np.asarray(mm.vertices, dtype=np.float64), axis=0)
    fab = Fabrication(model_name=mesh.name, scale=factor, sheets=tuple(sheets), tabless=tuple(tabbed.tabless),
                      up=profile.model.up, size_mm=(float(size[0]), float(size[1]), float(size[2])), stats=stats,
                      paint=paint)
    return FabResult(fab, mm, placed_net, tabbed.roles, stats, tuple(notes), slivers)


def _stats(profile: Profile, sheet: Sheet, n_unfolded: int, tabbed: TabbedTemplates, labels: LabelReport,
           placements) -> FabStats:
    """What the summary and the net JSON report besides the sheets."""
    x0, y0, x1, y1 = profile.printable
    paper = Paper(profile.paper.size, profile.paper.width, profile.paper.height, (x0, y0, x1, y1))
    placed = tuple(TemplatePlacement(i, p.sheet, p.rotation, (p.offset[0], p.offset[1]))
                   for i, p in enumerate(placements))
    return FabStats(profile=profile.name, paper=paper, unfold_sheet=(sheet.width, sheet.height),
                    unfolded_templates=n_unfolded, split_templates=tabbed.n_split, merged_templates=tabbed.n_merged,
                    labels=labels, placements=placed, page_split_templates=tabbed.n_page_split)


def _clean_mesh(mm: Mesh, profile: Profile, notes: list[str]) -> tuple[Mesh, SliverReport]:
    """`mm` without faces narrower than ``model.sliver_width`` (a blade cannot cut them)."""
    mm, slivers = remove_slivers(mm, profile.model.sliver_width)
    if slivers.changed:
        notes.append(f"{slivers.faces_before - slivers.faces_after} faces narrower than "
                     f"{slivers.width:g} mm merged away and {slivers.flipped} re-split "
                     f"(model.sliver_width; the net and the labels follow the cleaned mesh)"
                     + (f"; {slivers.left} remain" if slivers.left else ""))
    return mm, slivers


def _check_faces_fit(mm: Mesh, sheet: Sheet, profile: Profile, factor: float) -> None:
    """SheetError naming paper, model size and tabs when some face is larger than the sheet."""
    try:
        check_faces_fit(mm, sheet)
    except SheetError as exc:
        x0, y0, x1, y1 = profile.printable
        room = profile.tabs.width if profile.tabs.enabled else 0.0
        raise SheetError(
            f"{profile.source}: paper.size: {profile.paper.size} paper ({x1 - x0:.0f} x {y1 - y0:.0f} mm "
            f"printable, {room:g} mm kept for tabs on each side) is too small for the model at {factor:.4g} mm "
            f"per unit: {str(exc).split(';')[0]} (mm); use larger paper, a smaller model size or narrower tabs"
        ) from None


@dataclass(frozen=True, eq=False)
class TabbedTemplates:
    """The templates once their tabs are placed (each template in its own frame, mm).

    templates : the templates, after splits and merges
    ft : (f,) int64 template of each face
    fp : (f, 3, 2) float64 each face's corners in its template's frame
    roles : folds and seams of these templates
    tabs : the placed tabs
    tabless : ids of seams without a tab
    n_split, n_merged : templates split off to open a slit, small templates glued back
    n_moved : faces moved across a tab-less seam so it folds
    n_unslit : faces moved to a neighbouring template so a blocked slit opened without a split
    n_page_split : templates cut along a fold so they pack onto fewer sheets
    """

    templates: tuple[Template, ...]
    ft: np.ndarray
    fp: np.ndarray
    roles: EdgeRoles
    tabs: tuple
    tabless: tuple[int, ...]
    n_split: int = 0
    n_merged: int = 0
    n_moved: int = 0
    #: faces moved to a neighbouring template to open a blocked slit instead of a split
    n_unslit: int = 0
    #: templates cut in two along a fold to save a sheet (:mod:`.pagesplit`)
    n_page_split: int = 0

    def tabs_of(self) -> list[list]:
        """The tabs of each template."""
        out: list[list] = [[] for _ in self.templates]
        for t in self.tabs:
            out[t.template].append(t)
        return out


def _tabs_for_ids(mm: Mesh, tabbed: TabbedTemplates, profile: Profile, eps: float) -> TabbedTemplates:
    """Tabs too small for their seam id reshaped where a tab that holds it fits
    (:func:`~papertemplates.fabricate.tabs.room_for_ids`), when seam ids are printed."""
    cfg = profile.labels
    if not (cfg.edge and profile.tabs.enabled and tabbed.tabs):
        return tabbed

    def holds(seams: np.ndarray, polys: np.ndarray) -> np.ndarray:
        return tab_options([str(s) for s in seams], polys.reshape(-1, 4, 2), seams, -1 - np.arange(len(seams)),
                           cfg).fits()

    def id_box(seam: int) -> tuple[float, float]:
        text = str(seam)
        off = box_offsets(text_width(text, cfg.min_size), cfg.min_size, 0.0, reads_upside_down(text))
        return float(np.ptp(off[:, 0])), float(np.ptp(off[:, 1]))

    # a simplified model is meant to carry every label: tabs fitted to their partner face too
    tabs = room_for_ids(mm, tabbed.roles, tabbed.ft, tabbed.fp, profile.tabs, eps, list(tabbed.tabs), id_box,
                        cfg.margin, holds, fitted=profile.model.faces is not None)
    return replace(tabbed, tabs=tuple(tabs))


def _tab_net(mm: Mesh, local: list, sheet: Sheet, profile: Profile, eps: float, tol: Tolerance
             ) -> TabbedTemplates:
    """Roles and tabs of `local` as they stand."""
    ft, fp, roles = _frames(mm, local, sheet, tol)
    # the greedy leaves short seams where a neighbour's big tab took the room: those reshaped
    tabs, tabless = place_all_tabs(mm, roles, ft, fp, profile.tabs, eps)
    return TabbedTemplates(tuple(local), ft, fp, roles, tuple(tabs), tuple(tabless))


def _retab(mm: Mesh, base: TabbedTemplates, local: list, sheet: Sheet, profile: Profile, eps: float,
           tol: Tolerance) -> TabbedTemplates:
    """Roles and tabs of `local`, a few templates changed from `base`'s: the tabs of templates
    that stayed as they were are kept, only the seams touching a changed template get theirs
    anew (around the kept ones). A valid placement, like :func:`_tab_net`'s, for a fraction of
    its time; it need not be the one :func:`_tab_net` would give."""
    ft, fp, roles = _frames(mm, local, sheet, tol)
    new_index = _same_templates(base.templates, local)                    # old index -> new index
    kept = [replace(t, seam=int(roles.seam_id[t.edge]), template=new_index[t.template])
            for t in base.tabs if t.template in new_index]
    changed = np.ones(len(local), bool)
    changed[list(new_index.values())] = False
    touching = np.unique(roles.side_seam[changed[ft[roles.side_face]]])
    has_tab = np.zeros(len(roles.seam_edge) + 1, bool)
    has_tab[[t.seam for t in kept]] = True
    todo = touching[~has_tab[touching]]
    tabs, _ = place_all_tabs(mm, roles, ft, fp, profile.tabs, eps, only=todo, placed=kept)
    return _with_tabs(local, ft, fp, roles, tabs)


def _frames(mm: Mesh, local: list, sheet: Sheet, tol: Tolerance) -> tuple[np.ndarray, np.ndarray, EdgeRoles]:
    """Each face's template (f,) int64, its corners (f, 3, 2) mm in its template's frame, and the
    folds and seams of the templates `local`."""
    ft = _face_template(mm.n_faces, local)
    fp = _face_points(mm.n_faces, local)
    return ft, fp, edge_roles(mm, ft, fp, max(sheet.width, sheet.height), tol)


def _with_tabs(local: list, ft: np.ndarray, fp: np.ndarray, roles: EdgeRoles, tabs: list) -> TabbedTemplates:
    """The templates with `tabs`; the seams none of them is on are the tab-less ones."""
    has_tab = np.zeros(len(roles.seam_edge) + 1, bool)
    has_tab[[t.seam for t in tabs]] = True
    return TabbedTemplates(tuple(local), ft, fp, roles, tuple(tabs), tuple((np.nonzero(~has_tab[1:])[0] + 1).tolist()))


def _same_templates(old: tuple[Template, ...], new: list) -> dict[int, int]:
    """Old template index -> new index, for the templates of `new` that are one of `old` unchanged
    (same faces at the same points)."""
    by_first = {int(t.faces[0]): i for i, t in enumerate(old)}
    out = {}
    for j, t in enumerate(new):
        i = by_first.get(int(t.faces[0]))
        if i is not None and np.array_equal(old[i].faces, t.faces) and np.array_equal(old[i].points, t.points):
            out[i] = j
    return out


def _tabbed_templates(mm: Mesh, net: Net, sheet: Sheet, profile: Profile, eps: float, tol: Tolerance,
                      notes: list[str], judged: TabbedTemplates | None = None) -> TabbedTemplates:
    """Tabs on every seam that has room: templates split where a slit leaves none, then small
    templates glued back onto a neighbour where that loses no tab. `judged`: tabs already placed
    on `net`'s templates (in any order), kept instead of placed again."""
    tabbed, split_off = _split_for_tabs(mm, list(net.templates), sheet, profile, eps, tol, judged)
    if profile.tabs.enabled:
        tabbed = _merge_small(mm, tabbed, sheet, profile, eps, tol, split_off)
        tabbed = _move_for_tabs(mm, tabbed, sheet, profile, eps, tol)
        if tabbed.n_moved:
            notes.append(f"{tabbed.n_moved} faces moved onto the template across a seam without a tab, "
                         "so the seam folds instead")
    if tabbed.n_unslit:
        notes.append(f"{tabbed.n_unslit} faces moved to a neighbouring template where a slit left no room "
                     "for a tab, instead of splitting their template")
    if tabbed.n_split:
        notes.append(f"{tabbed.n_split} templates split off where a slit left no room for a tab"
                     + (f"; {tabbed.n_merged} small templates glued back onto a neighbour" if tabbed.n_merged
                        else ""))
    elif tabbed.n_merged:
        notes.append(f"{tabbed.n_merged} small templates glued back onto a neighbour")
    return tabbed


def _split_for_tabs(mm: Mesh, local: list, sheet: Sheet, profile: Profile, eps: float, tol: Tolerance,
                    judged: TabbedTemplates | None = None) -> tuple[TabbedTemplates, frozenset[int]]:
    """Place tabs (or keep `judged`'s); where a tab-less seam's two sides lie on one template,
    split it and try again.

    Returns the tabbed templates and the first faces of the branches split off."""
    n_split = 0
    seeds = {int(t.faces[0]) for t in local}
    if judged is None:
        tabbed = _tab_net(mm, local, sheet, profile, eps, tol)
    else:
        # the judge's templates in the build order: every tab is kept, none placed anew
        tabbed = _retab(mm, judged, local, sheet, profile, eps, tol)
    unslit = 0
    for rounds in range(MAX_SPLIT_ROUNDS + 1):
        if rounds:
            tabbed = _retab(mm, tabbed, local, sheet, profile, eps, tol)
        if not profile.tabs.enabled or rounds == MAX_SPLIT_ROUNDS:
            break
        blocked = _blocked_slits(tabbed.roles, tabbed.ft, list(tabbed.tabless))
        if blocked:
            # the smaller repair first: a face or two moved to a neighbouring template
            tabbed, moved = _move_for_slits(mm, tabbed, sheet, profile, eps, tol, blocked)
            unslit += moved
            local = list(tabbed.templates)
            if moved:
                blocked = _blocked_slits(tabbed.roles, tabbed.ft, list(tabbed.tabless))
        new = split_templates(local, tabbed.ft, blocked) if blocked else None
        if new is None:
            break
        n_split += len(new) - len(local)
        local = new
    split_off = frozenset(int(t.faces[0]) for t in local) - seeds
    return replace(tabbed, n_split=n_split, n_unslit=unslit), split_off


#: trials of opening blocked slits by moving faces (each re-places the tabs of the templates it changed)
SLIT_MOVE_ROUNDS = 1
#: a net with more blocked slits than this is split without trying moves first: a trial re-places
#: the tabs of every template it changes, and on strategy 1's hundreds of slits the moves opened
#: few (dinosaur 150 mm: 2 of 250, for 1 s of CPU, a fifth of fab's time); the optimizer's nets
#: have a handful
SLIT_MOVES_MAX = 24


def _move_for_slits(mm: Mesh, tabbed: TabbedTemplates, sheet: Sheet, profile: Profile, eps: float,
                    tol: Tolerance, blocked: list[tuple[int, int]]) -> tuple[TabbedTemplates, int]:
    """Open blocked slits (tab-less seams with both sides on one template) by moving a face or two
    to a neighbouring template (:func:`slit_moves`) instead of splitting the template.

    A trial makes the moves, places the tabs and is kept when fewer slits are blocked and no more
    seams are tab-less in all; a move whose templates lost a tab is not tried again (nor, when the
    trial is not kept, any of its moves). At most `SLIT_MOVE_ROUNDS` trials (each re-places the
    tabs of the templates it changed), none on a net of more than `SLIT_MOVES_MAX` slits.
    Returns the templates and the faces moved (those of costly moves not counted)."""
    base, moved = tabbed, 0
    if len(blocked) > SLIT_MOVES_MAX:
        return base, moved                    # a net of many slits: they are split
    refused: set[tuple[int, int]] = set()
    for _ in range(SLIT_MOVE_ROUNDS):
        if not blocked:
            break
        cand, moves = slit_moves(mm, list(base.templates), blocked, sheet, eps, profile.tabs.min_length,
                                 frozenset(refused))
        if not moves:
            break
        trial = _retab(mm, base, cand, sheet, profile, eps, tol)
        bad = _templates_worse(trial, base)
        failed = {m for m in moves if int(trial.ft[m.onto]) in bad or int(trial.ft[m.donor]) in bad}
        left = _blocked_slits(trial.roles, trial.ft, list(trial.tabless))
        refused |= {m.key for m in failed}
        if len(left) < len(blocked) and len(trial.tabless) <= len(base.tabless):
            # fewer blocked slits and no more tab-less seams in all: kept, a costly move with it
            base, moved, blocked = trial, moved + len(moves) - len(failed), left
            continue
        refused |= {m.key for m in moves}
    return base, moved


def _merge_small(mm: Mesh, tabbed: TabbedTemplates, sheet: Sheet, profile: Profile, eps: float,
                 tol: Tolerance, split_off: frozenset[int] = frozenset()) -> TabbedTemplates:
    """Glue small templates, and the branches just split off, onto a neighbour where they fit.

    Each trial glues every candidate onto its best seam that fits (see :func:`merge_small`) and
    places the tabs; a join that closes a slit or loses a tab is refused and its template sits
    out until the others are accepted, then tries its next seam. At most `MERGE_ROUNDS` trials
    (each re-places the tabs of the templates it changed, :func:`_retab`)."""
    base, merged = tabbed, 0
    refused: set[Join] = set()
    waiting: set[int] = set()
    for _ in range(MERGE_ROUNDS):
        cand, joins = merge_small(mm, list(base.templates), sheet, MERGE_MAX_FACES, eps, frozenset(waiting),
                                  refused=frozenset(refused), also=split_off)
        if not joins:
            if not waiting:
                break
            waiting.clear()                   # the rest have had their go: the waiting ones' turn
            continue
        trial = _retab(mm, base, cand, sheet, profile, eps, tol)
        bad = _templates_worse(trial, base)
        failed = {j for j in joins if int(trial.ft[j.seed]) in bad}
        if not failed and len(trial.tabless) <= len(base.tabless):
            base, merged = trial, merged + len(joins)
            waiting.clear()
            continue
        failed = failed or set(joins)
        refused |= failed
        waiting |= {j.seed for j in failed}
    if base is tabbed:
        return tabbed
    return replace(base, n_split=tabbed.n_split, n_unslit=tabbed.n_unslit, n_merged=merged)


def _move_for_tabs(mm: Mesh, tabbed: TabbedTemplates, sheet: Sheet, profile: Profile, eps: float,
                   tol: Tolerance) -> TabbedTemplates:
    """Fold seams that got no tab by moving one face across each (see :func:`leaf_moves`).

    A trial moves a face on every tab-less seam where one can go, then places the tabs, and is
    kept when fewer seams are left without a tab in all; a move on a template that lost a tab is
    not tried again. At most `MOVE_ROUNDS` trials. Then the slits left without room, often made
    by these moves, get :func:`_move_for_slits`."""
    base, moved = tabbed, 0
    refused: set[tuple[int, int]] = set()
    for _ in range(MOVE_ROUNDS):
        seams = _tabless_sides(mm, base)
        if not seams:
            break
        cand, moves = leaf_moves(mm, list(base.templates), seams, sheet, eps, profile.tabs.min_length,
                                 frozenset(refused))
        if not moves:
            break
        trial = _retab(mm, base, cand, sheet, profile, eps, tol)
        bad = _templates_worse(trial, base)
        failed = {m for m in moves if int(trial.ft[m.face]) in bad or int(trial.ft[m.donor]) in bad}
        refused |= {m.key for m in failed}
        if len(trial.tabless) < len(base.tabless):
            # fewer seams without a tab in all: kept, even if a move cost some seam its tab
            base, moved = trial, moved + len(moves) - len(failed)
        elif not failed:
            break
    # a face moved within its template leaves a slit where it hung (the V moved): where that one
    # has no room for a tab either, a face or two moved on (:func:`_move_for_slits`) may find some
    blocked = _blocked_slits(base.roles, base.ft, list(base.tabless))
    if blocked:
        base, more = _move_for_slits(mm, base, sheet, profile, eps, tol, blocked)
        moved += more
    if base is tabbed:
        return tabbed
    return replace(base, n_split=tabbed.n_split, n_unslit=tabbed.n_unslit, n_merged=tabbed.n_merged, n_moved=moved)


def _tabless_sides(mm: Mesh, tabbed: TabbedTemplates) -> list[tuple[int, int, int, int]]:
    """(face, side, face, side) of each tab-less seam with two faces, longest seam first."""
    pairs = [(sid, s) for sid, s in _seam_sides(tabbed.roles, tabbed.tabless) if len(s) == 2]
    length = mm.edge_length[tabbed.roles.seam_edge]
    pairs.sort(key=lambda x: -float(length[x[0] - 1]))
    return [(a, ka, b, kb) for _, ((a, ka), (b, kb)) in pairs]


def _templates_worse(trial: TabbedTemplates, before: TabbedTemplates) -> set[int]:
    """Templates of `trial` on a seam without a tab that was not a tab-less seam `before` (it had
    a tab, or was a fold and is now a slit no tab fits)."""
    bad: set[int] = set()
    # seam ids are renumbered with the templates: compare mesh edges
    had = np.zeros(len(trial.roles.seam_id), bool)
    had[before.roles.seam_edge[np.asarray(before.tabless, dtype=np.int64) - 1]] = True
    lost_edge = trial.roles.seam_edge[np.asarray(trial.tabless, dtype=np.int64) - 1]
    lost_ids = trial.roles.seam_id[lost_edge[~had[lost_edge]]]
    lost = np.isin(trial.roles.side_seam, lost_ids)
    bad |= set(trial.ft[trial.roles.side_face[lost]].tolist())
    return bad


def _too_small_notes(outlines) -> list[str]:
    tiny = _too_small_to_cut(outlines)
    if not tiny:
        return []
    return [f"{len(tiny)} templates have no part {MIN_CUT_WIDTH:g} mm wide, too small for a blade to "
            f"cut cleanly or a hand to glue (templates {', '.join(str(i + 1) for i in tiny[:10])}"
            f"{' ...' if len(tiny) > 10 else ''}); a larger model.height makes them bigger, a larger "
            "model.sliver_width merges their faces away"]


def _tabless_notes(mm: Mesh, profile: Profile, tabbed: TabbedTemplates) -> list[str]:
    tabless, roles = list(tabbed.tabless), tabbed.roles
    if not tabless:
        return []
    short = int(np.count_nonzero(mm.edge_length[roles.seam_edge[np.asarray(tabless) - 1]] < profile.tabs.min_length))
    return [f"{len(tabless)} of {len(roles.seam_edge)} seams have no tab ({short} shorter than "
            f"tabs.min_length {profile.tabs.min_length:g} mm, the rest with no room on either side): "
            f"{', '.join(map(str, tabless[:12]))}{' ...' if len(tabless) > 12 else ''}"]


def _placements(outlines, profile: Profile) -> list:
    """Where each template goes: sheet, rotation, offset (paper mm); sheets numbered in build order."""
    x0, y0, x1, y1 = profile.printable
    placements = pack([o.footprint for o in outlines], x1 - x0, y1 - y0, gap=profile.layout.gap,
                      rotate=profile.layout.rotate, one_per_sheet=profile.layout.one_per_sheet,
                      origin=(x0, y0))
    # the packer fills sheets largest template first: the sheet holding template 1 comes first,
    # then the one with the lowest template left, ...
    first: dict[int, int] = {}
    for i, p in enumerate(placements):
        first.setdefault(p.sheet, i)
    renum = {old: new for new, old in enumerate(sorted(first, key=lambda s: first[s]))}
    return [replace(p, sheet=renum[p.sheet]) for p in placements]


def _split_for_pages(mm: Mesh, sheet: Sheet, profile: Profile, eps: float, tol: Tolerance, tabbed: TabbedTemplates,
                     outlines: list, placements: list, notes: list[str]) -> tuple[TabbedTemplates, list, list]:
    """Templates cut along folds where that saves sheets (:mod:`.pagesplit`, ``layout.page_splits``);
    off for the paper's strategies, one template per sheet and no tabs (the new seam needs one)."""
    from .pagesplit import Area, Steps, split_for_pages

    lay = profile.layout
    if (lay.page_splits == 0 or lay.one_per_sheet or not profile.tabs.enabled
            or profile.unfold.strategy != "optimize" or profile.unfold.time_budget <= 0):
        return tabbed, outlines, placements
    x0, y0, x1, y1 = profile.printable

    steps = Steps(retab=lambda base, local: _tab_new_seams(mm, base, local, sheet, profile, eps, tol),
                  outline=lambda t: _outlines(t.templates, t.tabs_of(), t.roles, t.ft, t.fp, mm))
    got = split_for_pages(mm, tabbed, outlines, placements, lay.page_splits, Area(x1 - x0, y1 - y0, (x0, y0), lay.gap),
                          profile.tabs.min_length, steps)
    if got.tabbed.n_page_split:
        notes.append(f"{got.tabbed.n_page_split} templates cut in two along a fold (a seam with a tab) so they "
                     f"go on {got.sheets} sheets instead of {got.sheets_before} (layout.page_splits)")
    return got.tabbed, got.outlines, got.placements


def _tab_new_seams(mm: Mesh, base: TabbedTemplates, local: list, sheet: Sheet, profile: Profile, eps: float,
                   tol: Tolerance) -> TabbedTemplates:
    """Roles and tabs of `local`, `base`'s templates with some cut along folds: every tab of
    `base` kept as it is (so no outline but the cut templates' changes), tabs placed only on the
    new seams (folds of `base`)."""
    ft, fp, roles = _frames(mm, local, sheet, tol)
    kept = [replace(t, seam=int(roles.seam_id[t.edge]), template=int(ft[t.face])) for t in base.tabs]
    new = roles.seam_id[np.setdiff1d(roles.seam_edge, base.roles.seam_edge)]
    tabs, _ = place_all_tabs(mm, roles, ft, fp, profile.tabs, eps, only=new, placed=kept)
    return _with_tabs(local, ft, fp, roles, tabs)


def _placed_net(net: Net, mm: Mesh, local, placements, profile: Profile, tol: Tolerance
                ) -> tuple[Net, np.ndarray]:
    """The net as laid out on the paper, and each face's corners there: (f, 3, 2) float64 mm."""
    W, H = profile.paper.width, profile.paper.height
    placed_pts = np.full((mm.n_faces, 3, 2), np.nan)
    placed_templates = []
    for tpl, pl in zip(local, placements):
        pts = _transform(tpl.points, pl.rotation, pl.offset)
        placed_pts[tpl.faces] = pts
        placed_templates.append(Template(tpl.faces, pts, tpl.parent, pl.sheet, float(tpl.rotation + pl.rotation)))
    placed = Net(net.mesh_name, net.n_faces, Sheet(W, H), tuple(placed_templates),
                 compute_metrics(mm, Sheet(W, H), placed_templates, tol), dict(net.settings), net.recovered_seeds)
    return placed, placed_pts


def _attachments(roles: EdgeRoles, ft: np.ndarray, n_t: int) -> list[dict[int, set[int]]]:
    """For each template, the earlier templates it is glued onto and by which seams."""
    side_t = ft[roles.side_face]
    attaches: list[dict[int, set[int]]] = [{} for _ in range(n_t)]
    order = np.argsort(roles.side_seam, kind="stable")
    ss = roles.side_seam[order]
    st = side_t[order]
    starts = np.searchsorted(ss, np.arange(1, len(roles.seam_edge) + 2))
    for s in range(len(roles.seam_edge)):
        ts = sorted(set(st[starts[s]:starts[s + 1]].tolist()))
        for a in ts:
            for b in ts:
                if b < a:
                    attaches[a].setdefault(b, set()).add(s + 1)
    return attaches


@dataclass(frozen=True, eq=False)
class _Folds:
    """The printed folds. seg : (k, 2, 2) float64 paper mm; role, deg, sheet, edge : (k,)"""

    seg: np.ndarray
    role: np.ndarray
    deg: np.ndarray
    sheet: np.ndarray
    edge: np.ndarray


def _folds(mm: Mesh, profile: Profile, roles: EdgeRoles, ft: np.ndarray, placed_pts: np.ndarray,
           placements) -> _Folds:
    """Mountain, valley or flat, by the mesh's dihedral angle, for every fold of the net."""
    deg = np.degrees(mm.fold_angle[roles.fold_face, roles.fold_side])
    flat = np.abs(deg) < profile.folds.flat_angle
    role = np.where(flat, drawing.FLAT, np.where(deg > 0, drawing.MOUNTAIN, drawing.VALLEY))
    seg = np.stack([placed_pts[roles.fold_face, roles.fold_side],
                    placed_pts[roles.fold_face, (roles.fold_side + 1) % 3]], axis=1)
    sheet_of = np.array([p.sheet for p in placements], dtype=np.int64)
    sheet = sheet_of[ft[roles.fold_face]] if len(roles.fold_face) else np.zeros(0, np.int64)
    return _Folds(seg, role, deg, sheet, np.asarray(roles.fold_edge))


def _sheets(mm: Mesh, profile: Profile, tabbed: TabbedTemplates, outlines, placements, placed_pts: np.ndarray,
            dropped: dict[str, list]) -> list[FabSheet]:
    """Every sheet: cuts, folds, tabs and tab hinges, labels, marks."""
    local, tabs, roles = tabbed.templates, tabbed.tabs, tabbed.roles
    attaches = _attachments(roles, tabbed.ft, len(local))
    folds = _folds(mm, profile, roles, tabbed.ft, placed_pts, placements)
    tab_placed = [Tab(t.seam, t.edge, t.face, _transform(t.polygon, placements[t.template].rotation,
                                                         placements[t.template].offset)) for t in tabs]
    tab_on_side = {(t.face, t.side): k for k, t in enumerate(tabs)}
    W, H = profile.paper.width, profile.paper.height
    device = profile.load_device()
    n_sheets = max(p.sheet for p in placements) + 1 if placements else 0
    sheets = []
    for si in range(n_sheets):
        members = [i for i, p in enumerate(placements) if p.sheet == si]
        strokes: list[Stroke] = []
        fills: list[Fill] = []
        fab_templates = []
        cuts_of: dict[int, list[np.ndarray]] = {}               # each template's cut paths, closed ones closed
        for i in members:
            pl, o = placements[i], outlines[i]
            for path, closed in o.cuts:
                placed_path = _transform(path, pl.rotation, pl.offset)
                strokes.append(Stroke(placed_path, closed, drawing.CUT))
                cuts_of.setdefault(i, []).append(np.vstack([placed_path, placed_path[:1]]) if closed else placed_path)
            att = tuple((b, tuple(sorted(seams))) for b, seams in sorted(attaches[i].items()))
            fab_templates.append(FabTemplate(i, local[i].faces.copy(), placed_pts[local[i].faces],
                                             _transform(o.outer, pl.rotation, pl.offset), att))
        for j in np.nonzero(folds.sheet == si)[0].tolist():
            strokes.append(Stroke(folds.seg[j], False, str(folds.role[j]), edge=int(folds.edge[j]),
                                  angle=float(folds.deg[j])))
        on_sheet = [k for k, t in enumerate(tabs) if placements[t.template].sheet == si]
        for k in on_sheet:
            t = tabs[k]
            fills.append(Fill(tab_placed[k].polygon, drawing.TAB))
            # the tab folds under its partner face by the seam's dihedral angle
            strokes.append(Stroke(tab_placed[k].polygon[:2].copy(), False, drawing.TAB_HINGE, edge=t.edge,
                                  angle=float(np.degrees(mm.fold_angle[t.face, t.side]))))
        labels = _sheet_labels(mm, profile, roles, members, local, placed_pts, tabs, tab_placed, tab_on_side,
                               dropped)
        if profile.labels.template:
            pieces = {t.index: (t.outline, cuts_of.get(t.index, []), t.points) for t in fab_templates}
            labels.extend(_numbers_off_faces(members, tabs, tab_placed, pieces, labels, profile.labels, dropped))
        reg = origin = None
        if profile.registration.marks:
            m_strokes, m_fills, reg = registration_marks(W, H, profile.registration)
            strokes.extend(m_strokes)
            fills.extend(m_fills)
        elif device is not None:
            # a device that reads no marks: the sheet shows where it counts from
            origin = sheet_origin(W, H, device)
        sheets.append(FabSheet(si, W, H, profile.printable, tuple(fab_templates),
                               tuple(tab_placed[k] for k in on_sheet), tuple(strokes), tuple(fills),
                               tuple(labels), reg, origin))
    return sheets


#: mm: a template with no part this wide is too small to cut cleanly or to glue
MIN_CUT_WIDTH = 1.0


def _too_small_to_cut(outlines) -> list[int]:
    """Indices of templates whose outline has no part MIN_CUT_WIDTH wide."""
    from shapely.geometry import Polygon

    return [i for i, o in enumerate(outlines)
            if Polygon(o.outer).buffer(-MIN_CUT_WIDTH / 2).is_empty]


def _outlines(local, tabs_of, roles: EdgeRoles, ft: np.ndarray, fp: np.ndarray, mm: Mesh) -> list:
    """The cut paths of every template, in its own frame.

    Cut: every seam side without a tab and every open border; a side with a tab is cut
    around the tab, never along its hinge."""
    n_t = len(local)
    with_tab = np.zeros((mm.n_faces, 3), bool)
    for ts in tabs_of:
        for t in ts:
            with_tab[t.face, t.side] = True
    side_face = np.concatenate([roles.side_face, roles.open_face]).astype(np.int64)
    side_k = np.concatenate([roles.side_k, roles.open_k]).astype(np.int64)
    keep = ~with_tab[side_face, side_k]
    side_face, side_k = side_face[keep], side_k[keep]
    seg = np.stack([fp[side_face, side_k], fp[side_face, (side_k + 1) % 3]], axis=1)      # (c, 2, 2)
    owner = ft[side_face]
    by_t = np.argsort(owner, kind="stable")
    bounds = np.searchsorted(owner[by_t], np.arange(n_t + 1))
    out = []
    for i, tpl in enumerate(local):
        sel = by_t[bounds[i]:bounds[i + 1]]
        polys = [t.polygon for t in tabs_of[i]]
        hinge_sides = np.array([[fp[t.face, t.side], fp[t.face, (t.side + 1) % 3]] for t in tabs_of[i]]
                               ).reshape(-1, 2, 2)
        out.append(template_outline(tpl.points, polys, hinge_sides, seg[sel]))
    return out


def _sheet_labels(mm, profile, roles, members, local, placed_pts, tabs, tab_placed, tab_on_side, dropped):
    cfg = profile.labels
    parts = []
    faces = np.concatenate([local[i].faces for i in members]) if members else np.zeros(0, np.int64)
    on_sheet = np.zeros(mm.n_faces, bool)
    on_sheet[faces] = True
    tri = placed_pts
    if cfg.edge:
        sel = np.nonzero(on_sheet[roles.side_face])[0]
        side_f = roles.side_face[sel].astype(np.int64)
        side_k = roles.side_k[sel].astype(np.int64)
        seam = roles.side_seam[sel].astype(np.int64)
        tab_k = np.array([tab_on_side.get((int(f), int(k)), -1) for f, k in zip(side_f, side_k)], np.int64)
        # the id of a side with a tab goes on the tab; beside the seam inside the face when it has no room
        on_tab = np.nonzero(tab_k >= 0)[0]
        t_opts = tab_options([str(s) for s in seam[on_tab]],
                             np.array([tab_placed[t].polygon for t in tab_k[on_tab]]).reshape(-1, 4, 2),
                             seam[on_tab], -1 - tab_k[on_tab], cfg)
        fit = t_opts.fits()
        parts.append(t_opts.take(np.nonzero(fit)[0]))
        inside = np.r_[np.nonzero(tab_k < 0)[0], on_tab[~fit]].astype(np.int64)
        parts.append(edge_options([str(s) for s in seam[inside]], side_f[inside], tri[side_f[inside]],
                                  side_k[inside], seam[inside], cfg))
    if cfg.vertex and len(faces):
        parts.append(vertex_options(tri[faces], faces, mm.faces[faces], cfg))
    opts = Options.concat(parts)
    gap = 0.5 * cfg.margin
    pick = choose_picks(opts, gap, cfg.min_size)
    point = np.full(len(opts), -1, np.int64)
    on_tabs: list[Label] = []
    tab_points = np.zeros(0, np.int64)
    if cfg.vertex and len(faces):
        vrows = np.nonzero(np.array(opts.role) == "vertex")[0]
        point[vrows] = paper_points(opts.ref[vrows], tri[opts.face[vrows], opts.corner[vrows]])
        # one label identifies a vertex for every corner meeting at its paper point: faces short of
        # room give up the corners another face's label shows, then tabs take points still unshown
        pick = share_points(opts, pick, point, gap, cfg.min_size)
        on_tabs, tab_points = _tab_corner_labels(opts, pick, point, tri, tab_on_side, tab_placed, cfg, gap)
    labels, lost = labels_of(opts, pick) + on_tabs, np.nonzero(pick < 0)[0]
    if cfg.template:
        # template numbers last, into whichever of the roomiest faces the others leave room in
        numbers, no_face = [], []
        for i in members:
            o = template_options(str(i + 1), local[i].faces, tri[local[i].faces], cfg, i, candidates=6)
            if len(o):
                numbers.append(o)
            else:
                no_face.append(i)
        labels, lost, no_room = place_template_numbers(opts, labels, lost, numbers, gap, cfg.min_size)
        dropped["template"].extend(sorted(no_face + no_room))
    for i in lost:
        if opts.role[i] == "vertex":
            dropped["vertex"].append([int(opts.face[i]), int(opts.corner[i])])
        elif opts.role[i] == "edge":
            f = int(opts.face[i])
            dropped["edge"].append([int(opts.ref[i]), f])
    if cfg.vertex and len(faces):
        shown = np.zeros(int(point.max()) + 1, bool)
        kept = np.ones(len(opts), bool)
        kept[lost] = False
        shown[point[(point >= 0) & kept]] = True
        shown[tab_points] = True
        dropped["unshown"].extend([int(opts.face[i]), int(opts.corner[i])]
                                  for i in np.nonzero((point >= 0) & ~shown[np.maximum(point, 0)])[0])
        dropped["on_tabs"].extend(lab.ref for lab in on_tabs)
    return labels


def _numbers_off_faces(members: list[int], tabs, tab_placed, pieces: dict, labels: list[Label], cfg,
                       dropped: dict[str, list]) -> list[Label]:
    """Template numbers of this sheet's templates that no face holds (in ``dropped["template"]``),
    placed where else the piece has room: on one of its tabs, else anywhere on the piece across its
    folds (never across a cut). A person needs the number to find the piece the build order names,
    before gluing, so the tabs and the folds are fair places for it. Removes the templates it
    numbers from ``dropped["template"]``; returns the labels.

    tabs, tab_placed : every tab of the net, in its template's frame and on the sheet
    pieces : template -> (outline (k, 2) mm on the sheet, its cut paths (m, 2) (the outer one,
      slits, holes), its faces' corners (f, 3, 2) mm on the sheet)"""
    missing = sorted(set(members) & set(dropped["template"]))
    if not missing:
        return []
    gap = 0.5 * cfg.margin
    taken = _Boxes(np.array([label_box(lab) for lab in labels]).reshape(-1, 4, 2))
    out = _tab_template_numbers(missing, tabs, tab_placed, taken, cfg, gap)
    for i in sorted(set(missing) - {lab.ref for lab in out}):
        outline, cuts, corners = pieces[i]
        lab = _piece_number(i, outline, cuts, corners, taken, cfg, gap)
        if lab is not None:
            out.append(lab)
            taken.add(label_box(lab))
    numbered = {lab.ref for lab in out}
    dropped["template"][:] = [t for t in dropped["template"] if t not in numbered]
    return out


class _Boxes:
    """Label boxes placed on a sheet, (n, 4, 2) mm, with their extents for a quick look-up."""

    def __init__(self, boxes: np.ndarray):
        self.boxes, self.lo, self.hi = boxes, boxes.min(axis=1), boxes.max(axis=1)

    def clear(self, box: np.ndarray, gap: float) -> bool:
        """Whether `box` (4, 2) keeps `gap` from every box here."""
        near = np.all((self.lo <= box.max(0) + gap) & (self.hi >= box.min(0) - gap), axis=1)
        return not near.any() or bool(boxes_apart(box[None], self.boxes[near], gap).all())

    def add(self, box: np.ndarray) -> None:
        self.boxes = np.concatenate([self.boxes, box[None]])
        self.lo, self.hi = np.concatenate([self.lo, box.min(0)[None]]), np.concatenate([self.hi, box.max(0)[None]])


def _piece_number(i: int, outline: np.ndarray, cuts: list[np.ndarray], corners: np.ndarray, taken: _Boxes, cfg,
                  gap: float) -> Label | None:
    """Template `i`'s number anywhere on its piece (outline (k, 2) mm on the sheet; `cuts` its cut
    paths; `corners` (f, 3, 2) its faces' corners), the margin clear of every cut and
    `gap` clear of the `taken` labels: upright, as large as ``labels.template_size`` allows down to
    ``labels.min_size``, centred where the piece is roomiest first. The spots tried are its faces'
    corners (where faces fan around a vertex the piece is widest), their centres, the middles of
    their sides, half way from each corner to the centre, and a coarse grid over the piece (its
    tabs are part of it). None when the piece has no such room."""
    import shapely

    piece = shapely.Polygon(outline)
    lines = shapely.MultiLineString([np.vstack([outline, outline[:1]])] + [c for c in cuts if len(c) > 1])
    shapely.prepare(piece)
    centre = corners.mean(axis=1, keepdims=True)                                 # (f, 1, 2)
    cand = np.concatenate([corners.reshape(-1, 2), centre[:, 0],
                           0.5 * (corners + np.roll(corners, -1, axis=1)).reshape(-1, 2),
                           0.5 * (corners + centre).reshape(-1, 2), _grid_over(outline, _NUMBER_GRID)])
    # a corner is shared by the faces around it, a side's middle by two faces: each spot once
    key = np.round(cand[:, 0], 6) + 1j * np.round(cand[:, 1], 6)
    cand = cand[np.sort(np.unique(key, return_index=True)[1])]
    grid = shapely.points(cand)
    shapely.prepare(lines)
    # on the piece and half the smallest number's height and the margin from every cut
    keep = shapely.contains(piece, grid)
    keep[keep] = ~shapely.dwithin(lines, grid[keep], cfg.margin + 0.5 * cfg.min_size)
    if not keep.any():
        return None
    depth = shapely.distance(lines, grid[keep])
    order = np.argsort(-depth, kind="stable")
    spots, depth = cand[keep][order], depth[order]                                 # (m, 2) deepest first
    text, amb = str(i + 1), reads_upside_down(str(i + 1))
    top = max(cfg.template_size, cfg.size)
    for size in np.unique(np.round(np.linspace(top, min(cfg.min_size, top), 7), 6))[::-1]:
        deep = int(np.searchsorted(-depth, -(cfg.margin + 0.5 * size), side="right"))   # deep enough spots
        if not deep:
            continue
        boxes = box_corners(spots[:deep, 0], spots[:deep, 1], text_width(text, size), size, 0.0, amb)  # (m, 4, 2)
        polys = shapely.polygons(boxes)
        ok = shapely.contains(piece, polys) & ~shapely.dwithin(lines, polys, cfg.margin - 1e-9)
        for j in np.nonzero(ok)[0]:
            if taken.clear(boxes[j], gap):
                return Label(text=text, x=float(spots[j, 0]), y=float(spots[j, 1]), size=float(size), angle=0.0,
                             role="template", anchor="middle", ambiguous=amb, face=-1, ref=i)
    return None


#: spots of a coarse grid over a piece also tried for its number (its tabs' room is part of the piece)
_NUMBER_GRID = 100


def _grid_over(points: np.ndarray, n: int) -> np.ndarray:
    """About `n` points (m, 2) of a square grid over the box of `points` (k, 2), cell centres."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    step = max(float(np.sqrt(np.prod(hi - lo) / n)), 1e-3)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0], step) + step / 2, np.arange(lo[1], hi[1], step) + step / 2)
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def _tab_template_numbers(missing: list[int], tabs, tab_placed, taken: _Boxes, cfg, gap: float) -> list[Label]:
    """Template numbers that no face of their template holds, on one of the template's tabs
    instead (text along the seam, the longest tab first, clear by `gap` of the `taken` labels,
    which it extends). The tab is part of the piece until it is glued, which is when the number
    is read. Returns the labels placed."""
    wanted = set(missing)
    tabs_of: dict[int, list[int]] = {}
    for k, t in enumerate(tabs):
        if t.template in wanted:
            tabs_of.setdefault(t.template, []).append(k)
    rows = [(i, t) for i in missing
            for t in sorted(tabs_of.get(i, []), key=lambda t: -tab_size(tab_placed[t].polygon)[0])]
    if not rows:
        return []
    ts = np.array([t for _, t in rows])
    cands = tab_number_options([str(i + 1) for i, _ in rows],
                               np.array([tab_placed[t].polygon for t in ts]).reshape(-1, 4, 2),
                               np.array([i for i, _ in rows]), -1 - ts, cfg)
    out: list[Label] = []
    done: set[int] = set()
    for r, (i, _) in enumerate(rows):
        if i in done:
            continue
        for j in np.nonzero(cands.ok[r])[0]:
            if taken.clear(cands.boxes[r, j], gap):
                out.append(labels_of(cands.take([r]), np.array([j]))[0])
                taken.add(cands.boxes[r, j])
                done.add(i)
                break
    return out


def _tab_corner_labels(opts: Options, pick: np.ndarray, point: np.ndarray, tri: np.ndarray, tab_on_side,
                       tab_placed, cfg, gap: float) -> tuple[list[Label], np.ndarray]:
    """Vertex labels on the tabs beside paper points no label shows yet: a tab on either side of a
    corner at that point, near the tab's end at the vertex (the tab is part of the piece, and the
    label reads there while it is glued). Returns the labels and the points (k,) they show.

    opts, pick, point : the sheet's label options, their picks and paper points
    (:func:`~papertemplates.fabricate.labels.paper_points`, -1 for other labels); tri : (faces, 3, 2)
    mm placed points."""
    shown = np.zeros(int(point.max()) + 1, bool)
    shown[point[(point >= 0) & (pick >= 0)]] = True
    texts, polys, sides, refs, keys, pts = [], [], [], [], [], []
    for r in np.nonzero((point >= 0) & ~shown[np.maximum(point, 0)])[0].tolist():
        f, c = int(opts.face[r]), int(opts.corner[r])
        for side, far in ((c, (c + 1) % 3), ((c + 2) % 3, (c + 2) % 3)):
            t = tab_on_side.get((f, side))
            if t is None:
                continue
            texts.append(opts.text[r])
            polys.append(tab_placed[t].polygon)
            sides.append([tri[f, c], tri[f, far]])
            refs.append(int(opts.ref[r]))
            keys.append(-1 - t)
            pts.append(int(point[r]))
    if not texts:
        return [], np.zeros(0, np.int64)
    cands = tab_corner_options(texts, np.array(polys).reshape(-1, 4, 2), np.array(sides).reshape(-1, 2, 2),
                               np.array(refs), np.array(keys), cfg)
    taken: dict[int, list[np.ndarray]] = {}
    for r in np.nonzero((opts.key < 0) & (pick >= 0))[0].tolist():     # the seam ids already on tabs
        taken.setdefault(int(opts.key[r]), []).append(opts.boxes[r, pick[r]])
    got = place_on_tabs(cands, np.array(pts), shown, taken, gap)
    return labels_of(cands, got), np.array(pts)[got >= 0]


def label_report(profile, mm, roles, n_templates: int, sheets, dropped) -> LabelReport:
    """Labels kept and dropped, of those the profile asks for: vertex labels (three per face),
    seam-id copies (one per seam side), template numbers, and seams whose id is printed on every
    side (``seams_on_both_sides``). `dropped` : the lists :func:`_sheet_labels` filled."""
    cfg = profile.labels
    vertex = edge = both = template = None
    points = None
    if cfg.vertex:
        vertex = LabelShare(3 * mm.n_faces - len(dropped["vertex"]), 3 * mm.n_faces)
        points = LabelShare(3 * mm.n_faces - len(dropped["unshown"]), 3 * mm.n_faces)
    if cfg.edge:
        n_sides = len(roles.side_face)
        edge = LabelShare(n_sides - len(dropped["edge"]), n_sides)
        sides = np.bincount(roles.side_seam, minlength=len(roles.seam_edge) + 1)[1:]
        printed = np.zeros(len(roles.seam_edge) + 1, np.int64)
        for s in sheets:
            for lab in s.labels:
                if lab.role == "edge":
                    printed[lab.ref] += 1
        both = LabelShare(int(np.sum(printed[1:] >= sides)), len(roles.seam_edge))
    if cfg.template:
        template = LabelShare(n_templates - len(dropped["template"]), n_templates)
    return LabelReport(dropped_vertex=tuple((int(f), int(c)) for f, c in dropped["vertex"]),
                       dropped_edge=tuple((int(s), int(f)) for s, f in dropped["edge"]),
                       dropped_template=tuple(int(t) for t in dropped["template"]),
                       vertex=vertex, edge=edge, seams_on_both_sides=both, template=template,
                       vertex_points=points, vertex_on_tabs=len(dropped["on_tabs"]),
                       unshown_vertex=tuple((int(f), int(c)) for f, c in dropped["unshown"]))


def _label_notes(profile, labels: LabelReport) -> list[str]:
    """What the summary says about labels that did not fit, with their share."""
    notes = []
    size = f"{profile.labels.min_size:g} mm"
    v = labels.vertex
    if v and v.dropped:
        faces = len({f for f, _ in labels.dropped_vertex})
        notes.append(f"{v.dropped} of {v.total} vertex labels ({v.dropped_percent:.1f} %) on {faces} faces "
                     f"dropped: those corners have no room for {size} labels ({v.kept_percent:.1f} % kept)")
    pts = labels.vertex_points
    if v and v.dropped and pts is not None:
        notes.append(f"{pts.kept} of {pts.total} corners ({pts.kept_percent:.1f} %) have a vertex label at their "
                     f"point on the paper (in their corner, in another corner meeting there, or on a tab beside "
                     f"it: {labels.vertex_on_tabs} labels on tabs); {pts.dropped} corners have none")
    e, both = labels.edge, labels.seams_on_both_sides
    if e and e.dropped and both is not None:
        notes.append(f"{e.dropped} of {e.total} seam-id copies ({e.dropped_percent:.1f} %) dropped where a "
                     f"face or tab had no room for a {size} id; {both.dropped} of {both.total} seams show "
                     f"their id on one side only ({both.kept_percent:.1f} % on both)")
    t = labels.template
    if t and t.dropped:
        notes.append(f"{t.dropped} of {t.total} template numbers dropped: no face of those templates holds "
                     f"a {size} number")
    return notes
