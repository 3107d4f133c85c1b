"""The bounding test of the paper's section 2.1, incremental.

A template fits the sheet at orientation theta when its extent along u(theta)
is at most w and along v(theta) at most h (see :mod:`papertemplates.geometry`).
Extents only grow as a template grows, so the set of orientations at which it
still fits only shrinks: the tracker keeps per-orientation min/max projections
and the list of orientations still feasible, and a candidate vertex is accepted
as soon as one feasible orientation still holds it. Nothing rescans the
template's vertices, except the exact mode's search, which runs only when every
sampled orientation has failed.

Modes
-----
``paper``  the paper's 2.1: `n` angles uniformly in [0, pi/4] (ends included),
           each with the w/h swap. Misses orientations in (pi/4, pi/2) + k pi/2.
``full``   `n` angles uniformly in [0, pi/2), each with the w/h swap: the same
           kind of sampling spread over every orientation.
``exact``  (default) ``full``, and when no sampled orientation holds a candidate
           an exact branch-and-bound search over all of [0, pi) decides; an
           orientation it finds joins the tracked set.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SheetError
from ..geometry import convex_hull, find_fit_angle

MODES = ("paper", "full", "exact")


def sample_orientations(mode: str, n: int) -> list[float]:
    """The sampled orientations (radians in [0, pi)) for `mode` with `n` angles."""
    if mode not in MODES:
        raise SheetError(f"unknown angle mode {mode!r}; use one of {', '.join(MODES)}")
    if n < 1:
        raise SheetError(f"the number of angles must be at least 1, got {n}")
    if mode == "paper":
        base = np.linspace(0.0, math.pi / 4, n) if n > 1 else np.zeros(1)
    else:
        base = np.arange(n, dtype=np.float64) * (math.pi / 2 / n)
    # the w/h swap at theta is the orientation theta + pi/2
    return [float(t) for t in np.concatenate([base, base + math.pi / 2])]


class OrientationTracker:
    """Feasible orientations of one growing template.

    All state is plain Python floats: the hot loop touches single values and
    numpy's per-call overhead would dominate.

    Lazy: while the template's axis-aligned box has a diagonal shorter than the sheet's short
    side (less a rounding margin), no orientation can fail, so new points are only appended
    (``_done`` counts the ones projected) and projected when the box outgrows that bound or an
    orientation is added. Projections are min/max of the same products, so the extents, the
    feasible list and every answer are the same as projecting each point at once.
    """

    __slots__ = ("w", "h", "exact", "cos", "sin", "umin", "umax", "vmin", "vmax",
                 "feasible", "points", "slack", "_hull", "_hull_n", "_done", "_box", "_reach")

    def __init__(self, thetas: list[float], w: float, h: float, exact: bool, slack: float):
        self.w, self.h, self.exact = w, h, exact
        self.cos = [math.cos(t) for t in thetas]
        self.sin = [math.sin(t) for t in thetas]
        n = len(thetas)
        inf = math.inf
        self.umin, self.umax = [inf] * n, [-inf] * n
        self.vmin, self.vmax = [inf] * n, [-inf] * n
        self.feasible = list(range(n))
        self.points: list[tuple[float, float]] = []
        self.slack = slack  # rounding allowance, in sheet units
        self._hull = np.zeros((0, 2))
        self._hull_n = 0
        #: points projected so far, and (x0, y0, x1, y1) of all points
        self._done = 0
        self._box = (inf, inf, -inf, -inf)
        #: no extent can pass the sheet's short side (with the slack) while the box's diagonal
        #: stays under this
        self._reach = min(w, h) + slack

    @property
    def thetas(self) -> list[float]:
        return [math.atan2(s, c) % math.pi for c, s in zip(self.cos, self.sin)]

    def _small(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """Whether no orientation can fail for points in the box (x0, y0, x1, y1): every extent
        is at most the box's diagonal, and a projection's rounding is far below 1e-9 of the
        largest coordinate."""
        big = -x0
        for v in (-y0, x1, y1, 1.0):
            if v > big:
                big = v
        return math.hypot(x1 - x0, y1 - y0) + 1e-9 * big < self._reach

    def _grown(self, x: float, y: float) -> tuple:
        """The points' box with (x, y) in it."""
        x0, y0, x1, y1 = self._box
        return (x if x < x0 else x0, y if y < y0 else y0, x if x > x1 else x1, y if y > y1 else y1)

    def accepts(self, x: float, y: float) -> bool:
        """Whether the template plus point (x, y) still fits at some orientation."""
        if self.feasible and self._small(*self._grown(x, y)):
            return True
        self._catch_up()
        # whether orientation i still holds the point, on local names: the optimizer's growth asks
        # this per candidate
        w, h = self.w + self.slack, self.h + self.slack
        cos, sin, umin, umax, vmin, vmax = self.cos, self.sin, self.umin, self.umax, self.vmin, self.vmax
        for i in self.feasible:
            c, s = cos[i], sin[i]
            pu, pv = x * c + y * s, y * c - x * s
            lo, hi = umin[i], umax[i]
            if (hi if hi > pu else pu) - (lo if lo < pu else pu) > w:
                continue
            lo, hi = vmin[i], vmax[i]
            if (hi if hi > pv else pv) - (lo if lo < pv else pv) <= h:
                return True
        if not self.exact:
            return False
        pts = np.vstack([self._hull_points(), [(x, y)]])
        theta = find_fit_angle(pts, self.w, self.h)
        if theta is None:
            return False
        self.add_orientation(theta)
        return True

    def _hull_points(self) -> np.ndarray:
        """Convex hull of the template's vertices (extents depend on nothing else), cached."""
        if self._hull_n != len(self.points):
            pts = np.array(self.points)
            self._hull = convex_hull(pts) if len(pts) > 8 else pts
            self._hull_n = len(self.points)
        return self._hull

    def add_orientation(self, theta: float) -> None:
        """Make `theta` (radians) one of the orientations tried first (one found by the exact search)."""
        self._catch_up()
        c, s = math.cos(theta), math.sin(theta)
        self.cos.append(c)
        self.sin.append(s)
        if self.points:
            p = np.array(self.points)
            pu = p[:, 0] * c + p[:, 1] * s
            pv = p[:, 1] * c - p[:, 0] * s
            self.umin.append(float(pu.min()))
            self.umax.append(float(pu.max()))
            self.vmin.append(float(pv.min()))
            self.vmax.append(float(pv.max()))
        else:
            self.umin.append(math.inf)
            self.umax.append(-math.inf)
            self.vmin.append(math.inf)
            self.vmax.append(-math.inf)
        # a freshly found orientation is the one most likely to hold the next vertex
        self.feasible.insert(0, len(self.cos) - 1)

    def add(self, x: float, y: float) -> None:
        """Add a template vertex; drop orientations that no longer fit."""
        self.points.append((x, y))
        self._box = box = self._grown(x, y)
        if not self._small(*box):
            self._catch_up()

    def _catch_up(self) -> None:
        """Project the points not projected yet, in order, dropping orientations they fail."""
        pts = self.points
        while self._done < len(pts):
            x, y = pts[self._done]
            self._done += 1
            self._project(x, y)

    def _project(self, x: float, y: float) -> None:
        """Widen each feasible orientation's extents to (x, y); drop the ones that no longer fit."""
        keep = []
        w, h = self.w + self.slack, self.h + self.slack
        # local names: this loop runs for every face the optimizer places
        cos, sin, umin, umax, vmin, vmax = self.cos, self.sin, self.umin, self.umax, self.vmin, self.vmax
        for i in self.feasible:
            c, s = cos[i], sin[i]
            pu, pv = x * c + y * s, y * c - x * s
            ulo, uhi, vlo, vhi = umin[i], umax[i], vmin[i], vmax[i]
            if pu < ulo:
                umin[i] = ulo = pu
            if pu > uhi:
                umax[i] = uhi = pu
            if pv < vlo:
                vmin[i] = vlo = pv
            if pv > vhi:
                vmax[i] = vhi = pv
            if uhi - ulo <= w and vhi - vlo <= h:
                keep.append(i)
        self.feasible = keep

    def state(self) -> tuple:
        """A copy of everything :meth:`add` and :meth:`accepts` change, for :meth:`restore`."""
        return (list(self.cos), list(self.sin), list(self.umin), list(self.umax), list(self.vmin),
                list(self.vmax), list(self.feasible), len(self.points), self._done, self._box,
                tuple(self.points[self._done:]))

    def restore(self, state: tuple) -> None:
        """Back to a :meth:`state` taken earlier (points added since are forgotten)."""
        cos, sin, umin, umax, vmin, vmax, feasible, npts, self._done, self._box, pending = state
        # copies: the same state may be restored again later
        self.cos, self.sin = list(cos), list(sin)
        self.umin, self.umax, self.vmin, self.vmax = list(umin), list(umax), list(vmin), list(vmax)
        self.feasible = list(feasible)
        del self.points[npts:]
        # the points not yet projected then, kept with the state: the extents above lack them
        self.points[self._done:] = pending
        # the cached hull is keyed by the point count alone: after a rollback the same count
        # can hold other points, and a stale hull would let the exact search accept a point
        # that does not fit (the "finished template no longer fits" error)
        self._hull_n = -1

    def best_orientation(self) -> float:
        """A feasible orientation for the finished template (radians)."""
        if self.feasible:
            i = self.feasible[0]
            return math.atan2(self.sin[i], self.cos[i]) % math.pi
        # only reachable if rounding removed the last one: search exactly
        theta = find_fit_angle(np.array(self.points), self.w + self.slack, self.h + self.slack)
        if theta is None:
            raise SheetError("internal: a finished template no longer fits its sheet")
        return theta
