"""``model.faces``: simplify the mesh before fabrication, to a count or to as many faces as can
carry their labels, and say what would give every label room when a run drops some.

Holes small enough to be a scanner's gaps are closed first
(:func:`papertemplates.simplify.close_holes`): a paper model is glued shut.

``model.faces: auto`` is the most faces at which the faces of the simplified mesh, each laid
flat at the model's size, place :data:`KEPT_SHARE` of their corner labels
(:func:`.fit.labels_kept` at ``labels.min_size``; faces touching a hole left open are not
counted: a hole small for the model's triangles makes them thin at any count). The count is
searched by doubling from an estimate (:func:`estimate_faces`) until counts fail, then halving
the interval above the largest that passed (on a log scale, to :data:`PRECISION`). At each count
the decimations of :data:`SEARCH_ATTEMPTS` are tried nearest the original first, and the first
whose labels pass is taken. A count that leaves the shape more than :data:`AUTO_MEAN_ERROR` %
off on average is refused.

When that count leaves the shape more than :data:`SHAPE_AIM` % off at its largest, a second rule
(:func:`_nearer`) relaxes the counts above it (:func:`papertemplates.simplify.relax`: rounder
faces, the surface kept within a budget) and ranks them again by the same share: of the counts
that hold it, relaxed or not, the fewest within the aim are taken, else the nearest the original.

Before that, when the first rule's count is more than :data:`SHAPE_AIM` % off, a third rule
(:func:`_bounded`) collapses a faithful decimation only where its faces lack label room, within
:data:`BOUND_SHARE` of the aim (:func:`papertemplates.simplify.bounded_collapse`), and takes the
result when :data:`BOUNDED_SHARE` of its corners have room beside a seam id; otherwise the note
(:func:`shape_note`) says what it reached.

Whether every label then fits depends on the unfolding (a face may print a seam id or
two besides its corners, a tab may be too short for its id): ``fab`` counts what it
dropped, and :func:`advice` says which model size would give every face room.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ..config.profile import Profile
from ..errors import ConfigError, MeshError
from ..mesh import Mesh, mesh_from_arrays
from ..simplify import (
    ATTEMPTS,
    PRE_REDUCE,
    BoundedCollapse,
    Reference,
    ShapeError,
    Simplification,
    _acceptable,
    bounded_collapse,
    close_holes,
    relax,
    shape_error,
    simplify,
    topology,
)
from .build import FabResult, fabricate
from .fit import (
    CORNERS,
    FIT_LIMIT,
    corner_options,
    corner_room,
    corners_kept,
    fitting_scale,
    labels_kept,
    point_share,
    rim_faces,
)
from .scale import model_scale, scaled_mesh

#: the fewest faces `auto` goes down to: fewer is no longer the model
MIN_AUTO = 20
#: `auto` stops when the largest count that fits and the smallest that does not are this close
PRECISION = 0.04
#: auto refuses a count whose mean distance from the original exceeds this % of the model's
#: height (or size): the shape is no longer the model's (a 5492-face dinosaur 30 mm tall has room
#: for its labels at 18 faces, 16 % off on average)
AUTO_MEAN_ERROR = 2.0
#: the decimation settings tried at each count of the search (half of
#: :data:`~papertemplates.simplify.ATTEMPTS`, one per aggressiveness: the search must stay well
#: inside fab's minute on a 69 000-face mesh)
SEARCH_ATTEMPTS = ATTEMPTS[::2]
#: % of the model's height (or size) the issue asks the shape to stay within at its largest
SHAPE_AIM = 1.0
#: points per surface for the shape error reported, and candidate faces per point (the faces of
#: its nearest dense samples; 4 instead of 8 halves the time on the 69k bunny, the same largest
#: distance, the mean 0.3 % higher: fewer candidates can only over-report)
ERROR_SAMPLES = 60_000
ERROR_NEIGHBOURS = 4
#: the error auto's second rule compares with :data:`SHAPE_AIM`: points sampled on the original
#: (besides its vertices), and of those and the vertices, points measured per surface (a fifth of
#: the reported error's: within 0.1 point of it on the shared meshes, in 0.2 s on the 69k bunny)
MEASURE_SAMPLES = ERROR_SAMPLES // 3
MEASURE_POINTS = 12_000
#: auto's second rule relaxes a count's faces within the larger of :data:`SHAPE_AIM` % and this share
#: of the count's own largest distance: faces far from the largest may move nearer to it, the
#: largest does not grow (a budget of the whole largest distance let it grow by the measure's noise)
RELAX_SHARE = 0.9
#: counts whose decimated faces place fewer than KEPT_SHARE less this of their corner labels are not
#: relaxed (relaxing raised the share by 0.5-4 points on the 69k bunny and the dinosaur at 150-650 faces)
RELAX_GAIN = 0.05
#: the second rule searches counts up to this many times the first rule's, to this precision
RELAX_REACH = 1.6
RELAX_PRECISION = 0.06


@dataclass(frozen=True)
class Progress:
    """What a progress callback receives: `done` of about `total` steps (face counts tried)."""

    done: int
    total: int
    eta: float | None = None


#: which rule of ``model.faces: auto`` gave the count (:class:`FaceChoice`.rule)
LABELS, SHAPE, NEAREST, BOUNDED = "labels", "shape", "nearest", "bounded"

#: auto's third rule (:func:`_bounded`): the error-bounded collapse keeps the original within this
#: share of :data:`SHAPE_AIM` (its pieces tracked with an upper bound; the other way, the new faces'
#: grids: trimesh measured 0.999 % and 0.975 % the two ways on the dinosaur). At 0.9 the dinosaur's
#: corners reached 92.5 % at their paper points in fab, here (smoothed, pinned) 94.6-95.3 %
BOUND_SHARE = 1.0
#: it starts from the decimation of the fewest faces, from :data:`BOUNDED_START` times the first
#: rule's count up (doubling), whose largest distance is within this share of :data:`SHAPE_AIM`
BOUNDED_START = 5
BOUNDED_START_ERROR = 0.75
#: ... and at most this many times :func:`estimate_faces` (at 200 mm: the 69k bunny starts at 2250
#: faces, 0.8 of it; the dinosaur at 1560, 2.0)
BOUNDED_START_CAP = 3.0
#: and it is taken when its faces, laid flat, place at least this share of their corner labels beside a
#: seam id (what fab keeps of them: the 69k bunny's 646 faces at 93.0 % kept 93.4 %)
BOUNDED_SHARE = 0.90
#: ... or when, counted at their vertices (:func:`.fit.point_share`: a corner counts where some corner
#: of its vertex has room beside a seam id), this share of the corners have a label: one label names
#: the vertex for every corner meeting at its point on the paper (measured on the dinosaur's 1 %
#: collapses: 95.2 % here and 95.7-96.3 % at the paper points in fab, unpinned; 92.7 % and 94.6-95.3 %
#: pinned, what auto makes: this count is the stricter, as a tab can carry a label too)
BOUNDED_POINT_SHARE = 0.95
#: the collapse stops early once faces no change can help lack more than 1 - this of the corners
#: (what auto could not take by either share; the dinosaur's ends near 0.78)
BOUNDED_GIVE_UP = 0.7
#: smoothing passes the collapse may make when its changes stop short (see simplify.bounded_collapse);
#: the dinosaur within 1 %: none 356 faces, 92.0 % at the vertices, 16 s of collapse CPU; one pass 352,
#: 92.7 %, 20 s; three 350, 93.2 %, 30 s (load 5-7): one, for the time fab may take
BOUNDED_SMOOTH = 1
#: ... or when neither estimate reaches its share, when its fabrication (the optimizer run this many
#: steps on one worker: reproducible, and fab, which keeps the result, stays within its minute) prints a
#: vertex label at the paper point of :data:`BOUNDED_POINT_SHARE` of the corners: the faces-flat
#: estimates judge each face alone and each corner beside an id on any side, where fab cuts the seams
#: that leave room for ids. The dinosaur's 1 % collapse: 92.7 % estimated; fabricated, 95.4-97.2 % at
#: 200 steps (seeds 0-4), 94.7-96.0 % at 400 (seeds 0, 4), 94.6-95.7 % with fab's 30 s budget at load 5-7
TRIAL_STEPS = 200
#: which share auto took the collapse by (:class:`FaceChoice`.measure)
CORNERS_MEASURE, POINTS_MEASURE, TRIAL_MEASURE = "corners", "points", "fabrication"


@dataclass(frozen=True)
class FaceChoice:
    """How ``model.faces: auto`` chose.

    faces : the count chosen
    tried : face counts simplified and tested
    rule : LABELS: the most faces holding :data:`KEPT_SHARE` of their corner labels, as decimated;
      SHAPE: the fewest faces keeping the shape within :data:`SHAPE_AIM` % whose faces, relaxed
      (:func:`~papertemplates.simplify.relax`), hold that share; NEAREST: of the counts whose relaxed
      faces hold it, the nearest the original (none keeps the shape within the aim)
      BOUNDED: the first rule's count was more than :data:`SHAPE_AIM` % off, and a finer decimation
      collapsed where its faces lack label room while the shape stays within the aim
      (:func:`~papertemplates.simplify.bounded_collapse`) holds :data:`BOUNDED_SHARE` of them
    labels_count : the count the LABELS rule gave
    relaxed : whether the mesh chosen is that count's decimation relaxed
    bounded_faces, bounded_share : what the error-bounded collapse reached (faces, share of corner
      labels placed beside a seam id, faces flat), when it was tried; None when not
    bounded_points : the share of its corners with a label at their vertex (:func:`.fit.point_share`)
    bounded_gave_up : whether it stopped early, unable to reach either share (:data:`BOUNDED_GIVE_UP`)
    measure : for BOUNDED, which share it was taken by: CORNERS_MEASURE (:data:`BOUNDED_SHARE` of the
      corners with room of their own), POINTS_MEASURE (:data:`BOUNDED_POINT_SHARE` at their vertices)
      or TRIAL_MEASURE (that share at their paper points in a trial fabrication)
    trial_points, trial_both : when the collapse was fabricated to judge it: the share of its corners with a
      vertex label at their paper point, and of its seams with their id on both sides
    """

    faces: int
    tried: int
    rule: str = LABELS
    labels_count: int = 0
    relaxed: bool = False
    bounded_faces: int | None = None
    bounded_share: float | None = None
    bounded_gave_up: bool = False
    bounded_points: float | None = None
    measure: str | None = None
    trial_points: float | None = None
    trial_both: float | None = None

    def describe(self) -> str:
        """What the count is, for fab's summary."""
        room = f"room for {100 * KEPT_SHARE:g} % of their corner labels"
        if self.rule == BOUNDED:
            by = (f"taken by the corners: {100 * BOUNDED_SHARE:g} % asked" if self.measure == CORNERS_MEASURE
                  else f"taken by the vertices: {100 * BOUNDED_POINT_SHARE:g} % asked" if self.measure == POINTS_MEASURE
                  else f"taken by {self.trial_text()}: {100 * BOUNDED_POINT_SHARE:g} % asked")
            return (f"collapsed where faces lacked label room while the shape stayed within {SHAPE_AIM:g} %; "
                    f"{100 * (self.bounded_share or 0.0):.1f} % of their corner labels have room beside a seam id, "
                    f"{100 * (self.bounded_points or 0.0):.1f} % of the corners at a vertex with one ({by})")
        if self.rule == SHAPE:
            return f"the fewest faces keeping the shape within {SHAPE_AIM:g} % with {room}"
        if self.rule == NEAREST:
            return f"of the counts whose faces have {room}, the nearest the original"
        return f"the most faces with {room}"

    def trial_text(self) -> str:
        """What the trial fabrication of the collapse showed ('' when there was none)."""
        if self.trial_points is None:
            return ""
        return (f"its fabrication labelling {100 * self.trial_points:.1f} % of the corners at their paper point, "
                f"{100 * (self.trial_both or 0.0):.1f} % of the seams with their id on both sides")


@dataclass(frozen=True, eq=False)
class Simplified:
    """The mesh ``fab`` unfolds when ``model.faces`` is set, and what to report about it.

    simplification : the simplified mesh (unit as the input) and its topology
    requested : model.faces as set (a count or 'auto')
    error : shape error in mm at the model's size
    extent : mm, the model dimension the percentages refer to (`extent_name`)
    extent_name : 'height' (along model.up) or 'size' (largest extent), as the profile sets the size
    choice : how auto chose (None for a count)
    holes_closed : holes of the input closed before simplifying (:func:`~papertemplates.simplify.close_holes`);
      the shape error is measured against the input with them closed
    holes_open : holes left open (too wide to be a scanner's gap, or a rim that cannot be clipped)
    finer : for auto, when the shape is more than :data:`SHAPE_AIM` % off at its largest: about how
      many faces keep it within that (see :func:`_finer`)
    fabricated : when auto judged the mesh by fabricating it (TRIAL_MEASURE), that fabrication, for
      ``fab`` to keep instead of making it again
    """

    simplification: Simplification
    requested: int | str
    error: ShapeError
    extent: float
    extent_name: str
    choice: FaceChoice | None = None
    holes_closed: int = 0
    holes_open: int = 0
    finer: int | None = None
    fabricated: FabResult | None = None

    @property
    def mesh(self) -> Mesh:
        return self.simplification.mesh

    def percent(self, mm: float) -> float:
        return 100.0 * mm / self.extent if self.extent > 0 else 0.0


def dropped_count(result: FabResult) -> int:
    """Labels the fabrication could not place (vertex labels, seam ids, template numbers)."""
    return result.stats.labels.n_dropped


def _mm(mesh: Mesh, profile: Profile) -> Mesh:
    return scaled_mesh(mesh, model_scale(mesh, profile.model, profile.source))


#: share of the corner labels (and, at the seam levels, of the seam ids) that the faces, each laid
#: flat on its own, must place for a count to pass. The issue asks for 95 % of the vertex labels
#: kept in the whole model; the rest of the margin is for the seam ids a fabricated face prints
#: beside its corners. (Asking every face to hold all three, or 99 % of them, lets a few small
#: faces at a feature stop the search: the dinosaur stopped at 87 faces, 37 % of its height off.)
KEPT_SHARE = 0.98
#: label ranks of a simplification: whether its faces hold their corner labels (see .fit)
_NONE, _CORNERS = 0, 1


class _Candidates:
    """Simplifications of one mesh by face count, made once each and ranked by their labels.

    At each count the decimation attempts are ranked by how well their faces hold labels
    (:func:`papertemplates.simplify.simplify`'s `rank`), so the search sees the best
    labelled of several decimations, not one that happens to leave a sliver. A mesh of
    more than :data:`~papertemplates.simplify.PRE_REDUCE` faces is reduced to that many
    once, and the counts below it are made from that; every attempt is still measured
    against the original.
    """

    def __init__(self, mesh: Mesh, profile: Profile, progress=None, total: int = 1):
        self.mesh, self.profile, self.progress = mesh, profile, progress
        self.reference = Reference.of(mesh, samples=2500)
        # the largest distance decides auto's second rule: measured on more points than the attempts
        self.measure = Reference.of(mesh, samples=MEASURE_SAMPLES, seed=3)
        self.base = mesh
        if mesh.n_faces > PRE_REDUCE:
            # one plain reduction: at this many faces the settings barely differ
            self.base = simplify(mesh, PRE_REDUCE, self.reference, attempts=ATTEMPTS[4:5]).mesh
        # by count: as decimated (auto's first rule), and relaxed (its second)
        self.simplified: dict[int, Simplification | None] = {}
        self.relaxed: dict[int, Simplification | None] = {}
        self.errors: dict[tuple[bool, int], float] = {}
        self.bounded: tuple[Simplification, BoundedCollapse] | None = None
        self.bounded_points = 0.0
        #: the collapse as fabricated to judge it (:meth:`trial`)
        self.fabricated: FabResult | None = None
        self.steps, self.total, self.t0 = 0, total, time.monotonic()

    def _step(self) -> None:
        self.steps += 1
        self.total = max(self.total, self.steps + 1)
        if self.progress is not None:
            elapsed = time.monotonic() - self.t0
            self.progress(Progress(self.steps, self.total, elapsed / self.steps * (self.total - self.steps)))

    def rank(self, mesh: Mesh) -> int:
        """_CORNERS when the faces of `mesh` place :data:`KEPT_SHARE` of their corner labels, else _NONE."""
        return _CORNERS if self.share(mesh) >= KEPT_SHARE else _NONE

    def share(self, mesh: Mesh) -> float:
        """Share of their corner labels the faces of `mesh` place, each laid flat on its own at the
        model's size (faces touching a hole's rim not counted)."""
        mm = _mm(mesh, self.profile)
        judged = np.nonzero(~rim_faces(mm))[0]
        # at the smallest size only: where the placer drops labels it tries that size again, so what
        # fits at it is what a face keeps, and one size is a fifth of the options
        cfg = replace(self.profile.labels, size=self.profile.labels.min_size)
        if not len(judged) or not cfg.vertex:
            return 1.0
        corners, _ = labels_kept(mm, cfg, judged, seams=CORNERS, corners=corner_options(mm, cfg, judged))
        return float(corners.sum()) / (3 * len(judged))

    def error_percent(self, n: int, relaxed: bool = False) -> float:
        """Largest distance of count `n`'s simplification (relaxed or not) from the original (the
        quick measure of :func:`_finer`), in % of the model's height (or size); inf when `n` did
        not simplify."""
        if (relaxed, n) not in self.errors:
            s = self.get_relaxed(n) if relaxed else self.get(n)
            self.errors[relaxed, n] = math.inf if s is None else self._percent(s.mesh)
        return self.errors[relaxed, n]

    def _percent(self, mesh: Mesh) -> float:
        """Largest distance of `mesh` from the original (the quick measure), in % of the model's
        height (or size)."""
        factor, extent = self._scale(mesh)
        e = self.measure.error(mesh.vertices, mesh.faces, samples=MEASURE_POINTS, k=ERROR_NEIGHBOURS)
        return 100.0 * e.max * factor / extent if extent > 0 else 0.0

    def _scale(self, mesh: Mesh) -> tuple[float, float]:
        """mm per mesh unit at the model's size, and the extent (mm) the percentages refer to."""
        factor = model_scale(mesh, self.profile.model, self.profile.source)
        return factor, _extent(scaled_mesh(mesh, factor), self.profile)[0]

    def get(self, n: int) -> Simplification | None:
        if n not in self.simplified:
            self._step()
            source = self.mesh if n >= self.base.n_faces else self.base
            try:
                # the nearest decimation that holds the corner labels: the search only asks that
                s = simplify(source, n, self.reference, rank=self.rank, best_rank=_CORNERS,
                             attempts=SEARCH_ATTEMPTS)
                self.simplified[n] = replace(s, original_faces=self.mesh.n_faces)
            except MeshError:
                self.simplified[n] = None            # this count cannot keep the topology: not a candidate
        return self.simplified[n]

    def get_relaxed(self, n: int) -> Simplification | None:
        """Count `n`'s simplification relaxed (:func:`~papertemplates.simplify.relax`) within the
        larger of :data:`SHAPE_AIM` % and :data:`RELAX_SHARE` of its own largest distance, and ranked
        again; None when it did not simplify or its share is too low for relaxing to lift it."""
        if n not in self.relaxed:
            s = self.get(n)
            if s is not None and s.rank != _CORNERS and self.share(s.mesh) < KEPT_SHARE - RELAX_GAIN:
                s = None                             # too far below for relaxing to lift it: not made
            if s is not None:
                s = relaxed(s, self.measure, self.budget(s.mesh, RELAX_SHARE * self.error_percent(n)), self.rank)
            self.relaxed[n] = s
        return self.relaxed[n]

    def budget(self, mesh: Mesh, percent: float) -> float:
        """Mesh units of the larger of :data:`SHAPE_AIM` % and `percent` % of the model's extent."""
        factor, extent = self._scale(mesh)
        return max(SHAPE_AIM, percent) / 100.0 * extent / factor

    def get_bounded(self, chosen: int) -> tuple[Simplification, BoundedCollapse] | None:
        """The error-bounded collapse (:func:`~papertemplates.simplify.bounded_collapse`) of the
        decimation of the fewest faces from :data:`BOUNDED_START` times `chosen` up (doubling) whose
        largest distance is within :data:`BOUNDED_START_ERROR` %; None when no count of the mesh is."""
        if self.bounded is None:
            start = None
            n = min(BOUNDED_START * chosen, self.mesh.n_faces)
            # a start far finer than equilateral faces holding their labels could be (a small model)
            # would take many collapses to leave few faces lacking room: not tried
            most = BOUNDED_START_CAP * estimate_faces(self.mesh, self.profile)
            while start is None:
                if n > most:
                    return None
                source = self.mesh if n >= self.base.n_faces else self.base
                try:
                    # one plain decimation: the collapse that follows decides the faces
                    s = simplify(source, n, self.reference, attempts=ATTEMPTS[4:5]).mesh
                except MeshError:
                    s = None
                if s is not None and self._percent(s) <= BOUNDED_START_ERROR:
                    start = s
                elif n >= self.mesh.n_faces:
                    return None
                n = min(2 * n, self.mesh.n_faces)
            factor, extent = self._scale(start)
            cfg = replace(self.profile.labels, size=self.profile.labels.min_size)
            self._step()
            # a fabricated face prints a seam id or two besides its corners: faces collapsed only
            # until they hold their corners alone came out of fab with 91 % of their vertex labels
            b = bounded_collapse(start, self.reference, BOUND_SHARE * SHAPE_AIM / 100.0 * extent / factor,
                                 lambda tri, ids, edges: _kept_with_seam(tri * factor, ids, cfg, edges), KEPT_SHARE,
                                 give_up=BOUNDED_GIVE_UP, smooth=BOUNDED_SMOOTH, pinned=_extremes(start))
            got = topology(b.mesh.faces, len(b.mesh.vertices))
            if not _acceptable(got, topology(self.mesh.faces, len(self.mesh.vertices))):
                return None                            # the link condition holds on a manifold input only
            mm = _mm(b.mesh, self.profile)
            # judged again as numbered in the result
            share = float(_kept_with_seam(mm.vertices[mm.faces], mm.faces, cfg, len(mm.edges)).sum()) / (3 * mm.n_faces)
            room = corner_room(mm.vertices[mm.faces], mm.faces, cfg, "5" * len(str(max(len(mm.edges), 1))))
            self.bounded_points = point_share(mm.faces, room)
            simp = Simplification(b.mesh, self.mesh.n_faces, b.mesh.n_faces, got, ATTEMPTS[4][0],
                                  self.rank(b.mesh))
            self.bounded = (simp, replace(b, share=share))
        return self.bounded

    def trial(self, mesh: Mesh) -> tuple[float, float]:
        """`mesh` fabricated as ``fab`` fabricates it, the optimizer run :data:`TRIAL_STEPS` steps (kept as
        `fabricated`): the shares of its corners with a vertex label at their paper point and of its
        seams with their id on both sides (1.0 for a kind of label the profile does not print)."""
        self._step()
        self.fabricated = fabricate(mesh, self.profile, steps=TRIAL_STEPS)
        labels = self.fabricated.stats.labels
        points = labels.vertex_points
        both = labels.seams_on_both_sides
        return (points.kept / points.total if points is not None and points.total else 1.0,
                both.kept / both.total if both is not None and both.total else 1.0)

    def fits(self, n: int) -> bool:
        s = self.get(n)
        return s is not None and s.rank is not None and s.rank >= _CORNERS

    def fits_relaxed(self, n: int) -> bool:
        s = self.get_relaxed(n)
        return s is not None and s.rank is not None and s.rank >= _CORNERS

    def near(self, n: int) -> bool:
        return self.fits_relaxed(n) and self.error_percent(n, True) <= SHAPE_AIM


def _extremes(mesh: Mesh) -> np.ndarray:
    """The vertices (k,) int at the ends of `mesh` along each axis: pinned, the collapse cannot make the
    model shorter, so a bound that is a share of the start's height (or size) is one of the result's
    (unpinned, the dinosaur came out 0.14 % shorter and 1.0004 % of its own height off)."""
    v = mesh.vertices
    return np.unique(np.r_[v.argmin(axis=0), v.argmax(axis=0)])


def _kept_with_seam(tri: np.ndarray, ids: np.ndarray, cfg, edges: int) -> np.ndarray:
    """Corner labels (k,) each triangle `tri` (k, 3, 3) mm keeps beside the id of whichever one side
    is cut (:func:`.fit.corners_kept`), the id as wide as a mesh of `edges` edges numbers them; the
    faces that lack room for their corners alone are not tried with an id (a third of the cost)."""
    k = corners_kept(tri, ids, cfg)
    full = k == 3
    if full.any():
        k[full] = corners_kept(tri[full], ids[full], cfg, "5" * len(str(max(edges, 1))))
    return k


def relaxed(s: Simplification, reference: Reference, budget: float, rank=None) -> Simplification:
    """`s` with its vertices relaxed (:func:`~papertemplates.simplify.relax`, within `budget` mesh
    units of `reference`), ranked by `rank`; `s` itself when relaxing changed its topology (two
    vertices moved onto one point would be merged)."""
    v = relax(s.mesh.vertices, s.mesh.faces, reference, budget)
    mesh = mesh_from_arrays(v, s.mesh.faces, name=s.mesh.name)
    if mesh.n_faces != s.mesh.n_faces or topology(mesh.faces, len(mesh.vertices)) != s.topology:
        return s
    return replace(s, mesh=mesh, rank=rank(mesh) if rank is not None else s.rank)


def _largest(test, lo: int, hi: int, precision: float = PRECISION) -> int:
    """The largest count found between `lo` (passes) and `hi` (fails), halving on a log scale."""
    while hi - lo > max(2, precision * lo):
        mid = round(math.sqrt(lo * hi))
        mid = min(max(mid, lo + 1), hi - 1)
        if test(mid):
            lo = mid
        else:
            hi = mid
    return lo


def _search(test, floor: int, top: int, start: int | None = None, precision: float = PRECISION) -> int | None:
    """The most faces in [floor, top] passing `test`, None when none does.

    Counts double from `start` (default `floor`; an estimate saves the counts far below the
    answer) until two in a row fail after one passed (a single failure among passes is a
    decimation's bad luck, two mean the faces got too small; one, from twice an estimated
    `start` up), then the interval above the largest passing count is halved (:func:`_largest`).
    When nothing from `start` up passes, the counts from `floor` to `start` are tried the same way."""
    estimated = start is not None
    start = floor if start is None else min(max(start, floor), top)
    grid = [start]
    while grid[-1] < top:
        grid.append(min(2 * grid[-1], top))
    last_ok, failed = None, 0
    for i, k in enumerate(grid):
        if test(k):
            last_ok, failed = i, 0
        else:
            failed += 1
            # past twice an estimate, one failure is enough: the next count (twice as many faces,
            # the dearest to make) would fail all the more
            if last_ok is not None and (failed >= 2 or (estimated and k >= 2 * start)):
                break
    if last_ok is None:
        return _search(test, floor, start - 1, precision=precision) if start > floor else None
    if last_ok == len(grid) - 1:
        return grid[last_ok]
    return _largest(test, grid[last_ok], grid[last_ok + 1], precision)


def choose_faces(mesh: Mesh, profile: Profile, progress=None) -> tuple[FaceChoice, _Candidates]:
    """The face count ``model.faces: auto`` picks for `mesh` under `profile` (see the module).

    Raises :class:`ConfigError` when no count from :data:`MIN_AUTO` up lets every face hold
    its labels at this model size (the message gives the size that would)."""
    n = mesh.n_faces
    floor = min(MIN_AUTO, n)
    start = min(max(floor, round(estimate_faces(mesh, profile) / START_DIVISOR)), n)
    steps = max(1, math.ceil(math.log2(max(n / start, 2)))) + 6
    cand = _Candidates(mesh, profile, progress, total=steps)
    chosen = _search(cand.fits, floor, n, start)
    if chosen is None:
        raise ConfigError(_too_small(mesh, profile, cand, floor))
    choice = _bounded(cand, chosen)
    if choice is None or choice.rule != BOUNDED:
        plain = _nearer(cand, chosen, n)
        choice = plain if choice is None else replace(plain, bounded_faces=choice.bounded_faces,
                                                      bounded_share=choice.bounded_share,
                                                      bounded_gave_up=choice.bounded_gave_up,
                                                      bounded_points=choice.bounded_points, tried=cand.steps,
                                                      trial_points=choice.trial_points, trial_both=choice.trial_both)
    if progress is not None:
        progress(Progress(cand.steps, cand.steps, 0.0))
    return choice, cand


def _bounded(cand: _Candidates, chosen: int) -> FaceChoice | None:
    """Auto's third rule, tried first when `chosen` (the first rule's count) leaves the shape more
    than :data:`SHAPE_AIM` % off: the error-bounded collapse (:meth:`_Candidates.get_bounded`).
    A BOUNDED choice when its faces hold :data:`BOUNDED_SHARE` of their corner labels or
    :data:`BOUNDED_POINT_SHARE` counted at their vertices; else a
    choice of `chosen` that only records what it reached (None when it was not tried or could
    not start)."""
    if cand.error_percent(chosen) <= SHAPE_AIM:
        return None
    got = cand.get_bounded(chosen)
    if got is None:
        return None
    simp, b = got
    points = cand.bounded_points
    measure = (CORNERS_MEASURE if b.share >= BOUNDED_SHARE else POINTS_MEASURE if points >= BOUNDED_POINT_SHARE
               else None)
    trial: tuple[float | None, float | None] = (None, None)
    if measure is None and not b.gave_up:
        trial = cand.trial(simp.mesh)
        if trial[0] is not None and trial[0] >= BOUNDED_POINT_SHARE:
            measure = TRIAL_MEASURE
    rule = BOUNDED if measure is not None else LABELS
    return FaceChoice(simp.mesh.n_faces if rule == BOUNDED else chosen, cand.steps, rule, chosen,
                      bounded_faces=simp.mesh.n_faces, bounded_share=b.share, bounded_gave_up=b.gave_up,
                      bounded_points=points, measure=measure, trial_points=trial[0], trial_both=trial[1])


def _nearer(cand: _Candidates, chosen: int, top: int) -> FaceChoice:
    """Auto's second rule: relaxed (:func:`~papertemplates.simplify.relax`), faces hold more labels,
    so more of them may be taken where `chosen` (the most faces holding :data:`KEPT_SHARE` of their
    corner labels as decimated) leaves the shape more than :data:`SHAPE_AIM` % off.

    The counts from `chosen` up whose relaxed faces hold :data:`KEPT_SHARE` are searched; of every
    count made that holds it (relaxed or as decimated), the fewest faces keeping the shape within
    the aim are taken, else the nearest the original. The largest distance falls about as 1/faces
    but not strictly (a decimation may cut a thin feature at one count and keep it at the next),
    hence the nearest, not the largest."""
    if cand.error_percent(chosen) > SHAPE_AIM:
        # relaxing lifts the share a few points: far above `chosen` no count holds the labels
        _search(cand.fits_relaxed, chosen, min(top, round(RELAX_REACH * chosen)), start=chosen,
                precision=RELAX_PRECISION)
    # (largest distance, faces, relaxed) of every count made from `chosen` up whose faces hold the labels
    made = [(cand.error_percent(k), k, False) for k in cand.simplified if k >= chosen and cand.fits(k)]
    made += [(cand.error_percent(k, True), k, True) for k in cand.relaxed if k >= chosen and cand.fits_relaxed(k)]
    within = sorted((k, r, e) for e, k, r in made if e <= SHAPE_AIM)
    _, k, r = min(made)
    rule = NEAREST
    if within:
        k, r, _ = within[0]
        rule = SHAPE
    return FaceChoice(k, cand.steps, LABELS if (k, r) == (chosen, False) else rule, chosen, r)


#: the search starts at the count of equilateral faces that hold their labels
#: (:func:`estimate_faces`) divided by this: decimated faces vary in size, so the answer
#: lies below that count (at 200 mm: the 69k bunny 2780 -> about 500, the dinosaur 786 -> about 150)
START_DIVISOR = 8


def estimate_faces(mesh: Mesh, profile: Profile) -> float:
    """How many equilateral faces covering the surface at the model's size would just hold their
    three corner labels and a seam id (the label placer's own test, :func:`.fit.fitting_scale`)."""
    from ..mesh import mesh_from_arrays

    mm = _mm(mesh, profile)
    probe = mesh_from_arrays(np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 2.0 * math.sqrt(3.0), 0.0]]),
                             np.array([[0, 1, 2]]), name="probe")
    grow = fitting_scale(probe, profile.labels, limit=64.0)
    if not math.isfinite(grow):
        return float(MIN_AUTO)
    edge = 4.0 * grow
    return float(mm.area.sum()) / (math.sqrt(3.0) / 4.0 * edge * edge)


def _too_small(mesh: Mesh, profile: Profile, cand: _Candidates, floor: int) -> str:
    where = profile.model.faces_where
    s = cand.get(floor)
    hint = "set a larger model.height (or model.size)"
    grow = fitting_scale(_mm(s.mesh if s is not None else mesh, profile), profile.labels)
    if math.isfinite(grow):
        hint = f"at {floor} faces every face has room for its labels from {_size_text(profile, grow)}"
    return (f"{where}: no face count from {floor} up gives every face room for its corner labels at this "
            f"model size ({profile.labels.min_size:g} mm labels); {hint}, or give model.faces a number")


def _size_text(profile: Profile, grow: float) -> str:
    """The profile's size setting made `grow` times larger, as a --set value: 'model.height=412mm'."""
    m = profile.model
    if m.scale is not None:
        return f"model.scale={m.scale * grow:.4g}"
    if m.size is not None:
        return f"model.size={math.ceil(m.size * grow)}mm"
    return f"model.height={math.ceil((m.height or 0.0) * grow)}mm"


def _extent(mm: Mesh, profile: Profile) -> tuple[float, str]:
    ext = np.ptp(mm.vertices[np.unique(mm.faces)], axis=0)
    if profile.model.size is not None:
        return float(ext.max()), "size"
    return float(ext["xyz".index(profile.model.up)]), "height"


def prepare(mesh: Mesh, profile: Profile, progress=None) -> Simplified | None:
    """The mesh to fabricate as ``model.faces`` says (None when it is not set).

    A count above the mesh's faces is a :class:`ConfigError` naming model.faces (or --faces)."""
    want = profile.model.faces
    if want is None:
        return None
    where = profile.model.faces_where
    choice = None
    if want != "auto" and int(want) > mesh.n_faces:
        raise ConfigError(f"{where}: {want} faces is more than the {mesh.n_faces} of {mesh.name}; "
                          f"give at most {mesh.n_faces}, or auto")
    # a paper model is glued shut: a scanner's holes are closed first, so their rims make no slivers
    holes = close_holes(mesh)
    closed = holes.mesh
    simp: Simplification | None
    if want == "auto":
        choice, cand = choose_faces(closed, profile, progress)
        if choice.rule == BOUNDED and cand.bounded is not None:
            simp = cand.bounded[0]
        else:
            simp = cand.get_relaxed(choice.faces) if choice.relaxed else cand.get(choice.faces)
    else:
        want = int(want)                    # the profile reader allows a count or 'auto' only
        try:
            simp = simplify(closed, min(want, closed.n_faces))
        except MeshError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    if simp is None:                                   # auto's choice is always one that simplified
        simp = Simplification(closed, closed.n_faces, closed.n_faces, topology(closed.faces), 0.0)
    simp = replace(simp, original_faces=mesh.n_faces)
    factor = model_scale(simp.mesh, profile.model, profile.source)
    err = (shape_error(closed, simp.mesh, ERROR_SAMPLES, k=ERROR_NEIGHBOURS).scaled(factor) if simp.mesh is not closed
           else ShapeError(0.0, 0.0, 0))
    extent, name = _extent(scaled_mesh(simp.mesh, factor), profile)
    kept = cand.fabricated if choice is not None and choice.measure == TRIAL_MEASURE else None
    out = Simplified(simp, want, err, extent, name, choice, holes.closed, holes.left_open, fabricated=kept)
    if want == "auto" and out.percent(err.max) > SHAPE_AIM:
        out = replace(out, finer=_finer(cand, simp.mesh.n_faces, factor, out))
    if want == "auto" and out.percent(err.mean) > AUTO_MEAN_ERROR:
        raise ConfigError(f"{where}: at this model size only {simp.mesh.n_faces} faces have room for their labels, "
                          f"and {simp.mesh.n_faces} faces leave the shape {out.percent(err.mean):.0f} % of its "
                          f"{name} off on average; make the model larger (model.height or model.size), use "
                          f"smaller labels (labels.min_size) or give model.faces a count")
    return out


def _finer(cand: _Candidates, chosen: int, factor: float, out: Simplified) -> int | None:
    """The fewest faces above `chosen` among the counts `cand` made whose largest distance from
    the original (the quick measure, at the model's size) is within :data:`SHAPE_AIM` %; when
    none is, the largest count made scaled by its error over the aim (quadric decimation's error
    falls about as the inverse of the face count). None when no count above `chosen` was made."""
    last = None
    made = sorted((k, s) for k, s in {**cand.simplified, **cand.relaxed}.items() if s is not None and k > chosen)
    for n, s in made:
        e = cand.reference.error(s.mesh.vertices, s.mesh.faces, samples=ERROR_SAMPLES // 10).scaled(factor)
        if out.percent(e.max) <= SHAPE_AIM:
            return n
        last = (n, out.percent(e.max))
    return None if last is None else math.ceil(last[0] * last[1] / SHAPE_AIM)


def shape_note(profile: Profile, simplified: Simplified | None) -> list[str]:
    """For auto, when the shape is further off than :data:`SHAPE_AIM` %: which model size would let
    the faces that keep it carry their labels (faces of the size chosen, at `finer` faces: the
    model grows by the square root of the ratio)."""
    if simplified is None or simplified.finer is None or simplified.choice is None:
        return []
    n = simplified.mesh.n_faces
    grow = math.sqrt(simplified.finer / n)
    off = simplified.percent(simplified.error.max)
    out = [(f"the shape is {off:.1f} % of its {simplified.extent_name} off at its largest; about "
            f"{simplified.finer} faces keep it within {SHAPE_AIM:g} %, and they have room for their labels "
            f"from about {_size_text(profile, grow)}")]
    c = simplified.choice
    if c.bounded_faces is not None and c.bounded_share is not None:
        # the trade-off the third rule found, so the choice between shape and labels is the reader's
        when = (f"it stopped at {c.bounded_faces} faces, where faces no change could help already lacked "
                f"more than {100 * (1 - BOUNDED_GIVE_UP):g} % of the corners" if c.bounded_gave_up else
                f"with {c.bounded_faces} faces")
        out.append(f"collapsing only where faces lack label room keeps the shape within {SHAPE_AIM:g} % ({when}), "
                   f"but only {100 * c.bounded_share:.0f} % of their corner labels have room beside a seam id "
                   f"and {100 * (c.bounded_points or 0.0):.0f} % of the corners are at a vertex with one "
                   f"(auto takes that from {100 * BOUNDED_SHARE:g} % or {100 * BOUNDED_POINT_SHARE:g} %)"
                   + (f"; {c.trial_text()} ({100 * BOUNDED_POINT_SHARE:g} % asked)" if c.trial_points is not None
                      else ""))
    return out


def advice(result: FabResult, profile: Profile, simplified: Simplified | None) -> list[str]:
    """What would fit every label when `result` dropped some: the model size at which every face
    of the mesh fabricated has room for its corner labels and a seam id (:func:`.fit.fitting_scale`),
    and, unless the run already used it, ``model.faces=auto``; then :func:`shape_note`. (No face
    count is offered: below some count a mesh cannot keep its topology, the dinosaur's under
    about 64, which a count scaled from the size would not know.)"""
    if dropped_count(result) == 0:
        return shape_note(profile, simplified)
    out = []
    n = result.mesh.n_faces
    labels = result.stats.labels
    # the faces that lost a label decide the size far more often than the rest: bisect them first
    lacking = np.array(sorted({f for f, _ in labels.dropped_vertex} | {f for _, f in labels.dropped_edge
                                                                       if f >= 0}), dtype=np.int64)
    grow = fitting_scale(result.mesh, profile.labels, first=lacking)
    if math.isfinite(grow) and grow > 1.0:
        out.append(f"{_size_text(profile, grow)} would give every one of these {n} faces room for its labels")
    elif not math.isfinite(grow):
        out.append(f"no model size up to {FIT_LIMIT:g} times this one gives every one of these {n} faces "
                   "room for its labels")
    if simplified is None or simplified.requested != "auto":
        out.append("model.faces=auto (--faces auto) would simplify to the most faces that each have room "
                   "for their corner labels at this size")
    return out + shape_note(profile, simplified)
