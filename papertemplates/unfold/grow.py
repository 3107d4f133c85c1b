"""Algorithm 1 of the paper: grow templates triangle by triangle.

Faithful to the paper where it is complete:

* the first template starts from the start triangle; unselected neighbours that
  pass both tests are queued to ``L_todo`` and later templates start from the
  earliest queued face not yet printed, so each template attaches to earlier ones;
* among the neighbours that pass the bounding test (2.1) and the overlap test
  (2.3), strategy 1 picks the one with the longest shared edge, strategy 2 the
  one with the largest area; ties go to the neighbour found first;
* each face is embedded across its shared edge by the formula of 2.2.

Evaluated lazily, with the same result: a neighbour that fails a test fails it
for the rest of its template (the template only grows), so candidates sit in a
heap ordered by the strategy, are tested when found (that decides ``L_todo``,
exactly as the paper's loop over all neighbours would) and tested again only
against what was added since, when they come to the top.

The paper's two gaps, fixed (see README, "Differences from the paper"):

1. ``L_todo`` can empty while faces were never queued (each time they were a
   neighbour they failed a test). Such faces are kept in a second queue, in the
   order they failed, and seed new templates when ``L_todo`` is empty; faces of
   components never reached are seeded last, lowest index first. Every face is
   printed.
2. Sampling theta only in [0, pi/4] with the w/h swap misses orientations; see
   :mod:`.orientations` for the modes (default ``exact``).

Two robustness choices: the side of the new vertex comes from the face's winding
(equivalent to the paper's sign rule, but defined when the neighbour is
degenerate), and the overlap test is the separating-axis form of 2.3 with one
tolerance (touching is not overlapping; it also catches coincident triangles,
which 2.3's strict inequalities miss).
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..errors import SheetError, UnfoldError
from ..geometry import find_fit_angle, smallest_scale
from ..mesh import Mesh
from ..tolerance import TOL, Tolerance
from .embedding import bbox_of, embed, grid_insert, grid_overlaps, seed_coords
from .metrics import compute_metrics
from .net import Net, Sheet, Template
from .orientations import OrientationTracker, sample_orientations

STRATEGIES = (1, 2)


@dataclass(frozen=True)
class UnfoldOptions:
    """How to unfold.

    strategy : 1 (longest shared edge) or 2 (largest area)
    start : index of the first triangle
    angles : orientation mode, 'exact' (default), 'full' or 'paper'
    n_angles : sampled angles per quarter turn (the paper uses 20)
    recover : seed templates from faces the paper's queue never reached
    """

    strategy: int = 1
    start: int = 0
    angles: str = "exact"
    n_angles: int = 20
    recover: bool = True


@dataclass(frozen=True, eq=False)
class LocalTemplate:
    """A template in its own unfolding frame, before placement on a sheet.

    faces : (k,) int64; points : (k, 3, 2) float64 (y up, faces counter-clockwise);
    parent : (k,) int64; rotation : orientation at which it fits the sheet.
    """

    faces: np.ndarray
    points: np.ndarray
    parent: np.ndarray
    rotation: float


def check_faces_fit(mesh: Mesh, sheet: Sheet) -> None:
    """Raise :class:`SheetError` naming the first face no orientation fits on `sheet`."""
    w, h = sheet.width, sheet.height
    tri = _flat_triangles(mesh)                                   # (f, 3, 2)
    # quick accept: a triangle fits if its sampled extents fit at some angle
    thetas = np.arange(40) * (math.pi / 40)
    c, s = np.cos(thetas), np.sin(thetas)
    pu = tri[..., 0:1] * c + tri[..., 1:2] * s                    # (f, 3, k)
    pv = tri[..., 1:2] * c - tri[..., 0:1] * s
    ok = ((np.ptp(pu, axis=1) <= w) & (np.ptp(pv, axis=1) <= h)).any(axis=1)
    for f in np.nonzero(~ok)[0]:
        if find_fit_angle(tri[f], w, h) is None:
            k = smallest_scale(tri[f], w, h)
            raise SheetError(
                f"face {int(f)} (edges {', '.join(f'{x:.4g}' for x in mesh.side_length[f])}) does not fit "
                f"a {sheet} sheet at any orientation; the smallest sheet of that shape that holds it is "
                f"{k * w:.4g}x{k * h:.4g}"
            )


def _flat_triangles(mesh: Mesh) -> np.ndarray:
    """Each face laid flat on its own: (f, 3, 2), side 0 on the x axis."""
    l0, l1, l2 = mesh.side_length[:, 0], mesh.side_length[:, 1], mesh.side_length[:, 2]
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.where(l0 > 0, (l0 ** 2 + l2 ** 2 - l1 ** 2) / (2 * l0), 0.0)
    hh = np.sqrt(np.maximum(l2 ** 2 - d ** 2, 0.0))
    out = np.zeros((mesh.n_faces, 3, 2))
    out[:, 1, 0] = l0
    out[:, 2, 0] = np.where(l0 > 0, d, 0.0)
    out[:, 2, 1] = np.where(l0 > 0, hh, l2)
    return out


def grow_templates(mesh: Mesh, sheet: Sheet, options: UnfoldOptions = UnfoldOptions(),
                   tol: Tolerance = TOL) -> tuple[list[LocalTemplate], int, list[int]]:
    """Run Algorithm 1.

    Returns
    -------
    templates : list of LocalTemplate, in build order
    recovered : number of templates seeded by the gap-1 fix
    lost : faces never printed (empty unless ``options.recover`` is False)
    """
    _check_options(mesh, options)
    check_faces_fit(mesh, sheet)
    run = _Run(mesh, sheet, options, tol)
    out: list[LocalTemplate] = []
    while (seed := run.next_seed()) >= 0:
        out.append(_Growing(run, seed).grow())
    lost = [f for f in range(mesh.n_faces) if not run.printed[f]]
    return out, run.recovered, lost


def _check_options(mesh: Mesh, options: UnfoldOptions) -> None:
    if options.strategy not in STRATEGIES:
        raise UnfoldError(f"unknown strategy {options.strategy!r}; use 1 (longest edge) or 2 (largest area)")
    if not (0 <= options.start < mesh.n_faces):
        raise UnfoldError(f"start triangle {options.start} does not exist: the mesh has faces "
                          f"0..{mesh.n_faces - 1}")


class _Run:
    """What every template of one unfolding shares: the mesh as plain lists, the tolerances, the
    faces printed so far and the queues that seed the next template (``L_todo``, then gap 1's)."""

    def __init__(self, mesh: Mesh, sheet: Sheet, options: UnfoldOptions, tol: Tolerance):
        n = mesh.n_faces
        self.w, self.h = sheet.width, sheet.height
        scale = max(self.w, self.h)
        self.eps = tol.length("overlap", scale)
        self.slack = tol.length("inside", scale)
        self.thetas = sample_orientations(options.angles, options.n_angles)
        self.exact = options.angles == "exact"
        self.recover = options.recover
        # plain lists: the growth loop reads single values, where numpy's per-call cost dominates
        self.nb = mesh.neighbor.tolist()
        self.nbs = mesh.neighbor_side.tolist()
        self.sl = mesh.side_length.tolist()
        self.area = mesh.area.tolist()
        self.by_area = options.strategy == 2
        med = float(np.median(mesh.side_length)) if n else 1.0
        self.inv = 1.0 / max(2.0 * med, scale / 256.0)       # spatial hash cells per unit
        self.printed = bytearray(n)
        self.todo: deque[int] = deque([options.start])
        self.failed: deque[int] = deque()                     # neighbours that failed a test, in order
        self.scan = 0                                         # faces below are printed
        self.recovered = 0
        self.counter = 0                                      # heap tie-break: the neighbour found first

    def next_seed(self) -> int:
        """The face that starts the next template, or -1 when every face is printed (or, without
        recovery, when ``L_todo`` is empty)."""
        seed = _first_unprinted(self.todo, self.printed)
        if seed >= 0 or not self.recover:
            return seed
        seed = _first_unprinted(self.failed, self.printed)
        if seed < 0:
            n = len(self.printed)
            while self.scan < n and self.printed[self.scan]:
                self.scan += 1
            seed = self.scan if self.scan < n else -1
        if seed >= 0:
            self.recovered += 1
        return seed


def _first_unprinted(queue: deque[int], printed: bytearray) -> int:
    while queue:
        f = queue.popleft()
        if not printed[f]:
            return f
    return -1


class _Growing:
    """One template while it grows from its seed: its triangles on a spatial hash, the orientations
    at which it still fits the sheet, and the heap of tested neighbours ordered by the strategy."""

    def __init__(self, run: _Run, seed: int):
        self.run = run
        self.tri: list[tuple] = []          # slot -> (x0, y0, x1, y1, x2, y2), mesh vertex order
        self.bbox: list[tuple] = []
        self.order: list[int] = []
        self.parent: list[int] = []
        self.slot_of: dict[int, int] = {}
        self.grid: dict[tuple[int, int], list[int]] = {}
        self.tracker = OrientationTracker(run.thetas, run.w, run.h, run.exact, run.slack)
        self.heap: list = []
        coords = seed_coords(run.sl[seed])      # longest side on the x axis, apex to the left
        for i in range(3):
            self.tracker.add(coords[2 * i], coords[2 * i + 1])
        if not self.tracker.feasible:
            theta = find_fit_angle(np.array(coords).reshape(3, 2), run.w, run.h)
            if theta is None:  # check_faces_fit guarantees this cannot happen
                raise UnfoldError(f"face {seed} does not fit the sheet")
            self.tracker.add_orientation(theta)
        self._insert(seed, coords, -1)
        self._discover(seed)

    def grow(self) -> LocalTemplate:
        """Add the best tested neighbour while one still passes both tests (2.1, 2.3)."""
        heap, tracker, tri = self.heap, self.tracker, self.tri
        printed = self.run.printed
        while heap:
            _, _, g, f_slot, coords, px, py, since = heapq.heappop(heap)
            if printed[g]:
                continue
            # tested when found: test again only against what was added since
            if since != len(tri):
                if not tracker.accepts(px, py) or self._overlaps(coords, f_slot, since):
                    continue
            tracker.add(px, py)
            self._insert(g, coords, f_slot)
            self._discover(g)
        return LocalTemplate(
            faces=np.array(self.order, dtype=np.int64),
            points=np.array(tri, dtype=np.float64).reshape(-1, 3, 2),
            parent=np.array(self.parent, dtype=np.int64),
            rotation=tracker.best_orientation(),
        )

    def _insert(self, face: int, coords: tuple, par: int) -> None:
        slot = len(self.tri)
        self.tri.append(coords)
        box = bbox_of(coords)
        self.bbox.append(box)
        grid_insert(self.grid, slot, box, self.run.inv)
        self.order.append(face)
        self.parent.append(par)
        self.slot_of[face] = slot
        self.run.printed[face] = 1

    def _overlaps(self, coords: tuple, skip: int, since: int) -> bool:
        return grid_overlaps(coords, self.grid, self.bbox, self.tri, self.run.inv, self.run.eps, skip, since)

    def _discover(self, f: int) -> None:
        """Test the new neighbours of face f; queue those that pass (``L_todo``), keep the others
        in the failed queue (gap 1)."""
        run = self.run
        f_slot = self.slot_of[f]
        row, rows = run.nb[f], run.nbs[f]
        for k in range(3):
            g = row[k]
            if g < 0 or run.printed[g]:
                continue
            j = rows[k]
            coords, px, py = embed(self.tri[f_slot], k, g, j, run.sl)
            if self.tracker.accepts(px, py) and not self._overlaps(coords, f_slot, 0):
                run.todo.append(g)
                key = -run.area[g] if run.by_area else -run.sl[g][j]
                heapq.heappush(self.heap, (key, run.counter, g, f_slot, coords, px, py, len(self.tri)))
                run.counter += 1
            else:
                run.failed.append(g)


def place_on_sheet(local: LocalTemplate, sheet: Sheet, index: int) -> Template:
    """Turn a template by its rotation, centre it on sheet `index`, flip to y-down.

    The y flip keeps the picture: a y-up drawing read in y-down coordinates is the
    same drawing, so faces still run counter-clockwise as printed.
    """
    w, h = sheet.width, sheet.height
    t = local.rotation
    c, s = math.cos(t), math.sin(t)
    x, y = local.points[..., 0], local.points[..., 1]
    u, v = x * c + y * s, y * c - x * s
    u = u - u.min() + (w - np.ptp(u)) / 2.0
    v = v - v.min() + (h - np.ptp(v)) / 2.0
    pts = np.stack([np.clip(u, 0.0, w), np.clip(h - v, 0.0, h)], axis=-1)
    return Template(local.faces, pts, local.parent, index, float(t))


def unfold(mesh: Mesh, sheet: Sheet, options: UnfoldOptions = UnfoldOptions(),
           tol: Tolerance = TOL) -> Net:
    """Unfold `mesh` into templates of at most `sheet` size, one template per sheet."""
    local, recovered, lost = grow_templates(mesh, sheet, options, tol)
    templates = tuple(place_on_sheet(t, sheet, i) for i, t in enumerate(local))
    metrics = compute_metrics(mesh, sheet, templates, tol)
    settings = {
        "strategy": options.strategy,
        "start": options.start,
        "angles": options.angles,
        "n_angles": options.n_angles,
        "recover": options.recover,
    }
    if lost:
        settings["lost_faces"] = lost
    return Net(mesh.name, mesh.n_faces, sheet, templates, metrics, settings, recovered)
