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
    """

    __slots__ = ("w", "h", "exact", "cos", "sin", "umin", "umax", "vmin", "vmax",
                 "feasible", "points", "slack", "_hull", "_hull_n")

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

    @property
    def thetas(self) -> list[float]:
        return [math.atan2(s, c) % math.pi for c, s in zip(self.cos, self.sin)]

    def _holds(self, i: int, x: float, y: float) -> bool:
        c, s = self.cos[i], self.sin[i]
        pu, pv = x * c + y * s, y * c - x * s
        return (max(self.umax[i], pu) - min(self.umin[i], pu) <= self.w + self.slack
                and max(self.vmax[i], pv) - min(self.vmin[i], pv) <= self.h + self.slack)

    def accepts(self, x: float, y: float) -> bool:
        """Whether the template plus point (x, y) still fits at some orientation."""
        # :meth:`_holds` inlined on local names: the optimizer's growth asks this per candidate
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
        self._add_orientation(theta)
        return True

    def _hull_points(self) -> np.ndarray:
        """Convex hull of the template's vertices (extents depend on nothing else), cached."""
        if self._hull_n != len(self.points):
            pts = np.array(self.points)
            self._hull = convex_hull(pts) if len(pts) > 8 else pts
            self._hull_n = len(self.points)
        return self._hull

    def _add_orientation(self, theta: float) -> None:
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
                list(self.vmax), list(self.feasible), len(self.points))

    def restore(self, state: tuple) -> None:
        """Back to a :meth:`state` taken earlier (points added since are forgotten)."""
        cos, sin, umin, umax, vmin, vmax, feasible, npts = state
        # copies: the same state may be restored again later
        self.cos, self.sin = list(cos), list(sin)
        self.umin, self.umax, self.vmin, self.vmax = list(umin), list(umax), list(vmin), list(vmax)
        self.feasible = list(feasible)
        del self.points[npts:]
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
