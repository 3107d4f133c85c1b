"""How few sheets could the outlines go on? Two long searches against `layout.pack` (issue 9).

    python benchmarks/bench_nest_bound.py fill OUTLINES.npz [--seconds 150] [--turns 36]
    python benchmarks/bench_nest_bound.py overlap OUTLINES.npz SHEETS [--seconds 150] [--pixel 0.9] [--turns 24]
        [--seed 0]

Outlines as `bench_pack.py capture` saves them. Both forms look for what the packer cannot
say by itself: whether the packer or the net keeps the bunny off 5 pages.

`fill` packs sheet by sheet, each sheet the best (most area) of 8 first-fit fillings of one
empty sheet in jittered decreasing-area orders, the spot scores of the packer in turn
(contact, top-left, box), large templates turned every 360/TURNS degrees, spots checked on
the true outlines as in `fab`; repeated until the CPU seconds are spent, and prints every
packing with fewer sheets (or a lighter last sheet) than the best before.

`overlap` asks whether SHEETS sheets can hold the outlines: every template is put on one of
SHEETS sheets where it overlaps the others least, then the overlapping ones are moved, one at
a time, to the spot (any sheet, any of TURNS rotations, any pixel) of least weighted overlap
(an FFT correlation of its raster with the sheets' occupancy); pixels that stay covered twice
weigh more each sweep in which the overlap does not fall (a guided local search, as
overlap-minimising nesters do). The rasters are grown by half the gap and a tenth of a pixel
(as `fab`'s packer's, not conservative), so a packing without overlap is checked on the true
outlines with shapely and the spots closer than the gap are printed. It prints the overlap
(pixels covered twice) as it falls and "FEASIBLE" when it reaches none. No overlap found is
no proof that none exists.

CPU seconds (time.process_time) bound both: the machine is shared. Prints numbers, asserts
nothing.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_pack import load_outlines, placement_problems  # noqa: E402

import papertemplates.layout as layout  # noqa: E402
from papertemplates.geometry import find_fit_angle  # noqa: E402
from papertemplates.layout import Placement  # noqa: E402
from papertemplates.layout import search  # noqa: E402
from papertemplates.layout.raster import TOP_LEFT, candidate_angles, grown, rasterise  # noqa: E402


def fill(path: str, seconds: float, turns: int) -> None:
    """Sheet by sheet, the fullest of 8 jittered one-sheet first fits, until `seconds` CPU."""
    import shapely

    shapes, w, h, gap, _ = load_outlines(path)
    geoms = [layout._as_geometry(s) for s in shapes]
    pts = [np.asarray(s, dtype=np.float64).reshape(-1, 2) for s in shapes]
    pixel = max(w, h) * layout.PIXEL_FRACTION
    areas = [g.area for g in geoms]
    rasters = []
    for i, g in enumerate(geoms):
        box = float(shapely.minimum_rotated_rectangle(g).area)
        angles = candidate_angles(g, find_fit_angle(pts[i], w, h),
                                  extra=turns if box >= layout.LARGE_SHARE * w * h else 4)
        rasters.append(layout._shape_rasters(g, pts[i], None, angles, pixel, gap / 2 + layout.EXACT_REACH * pixel,
                                             box >= layout.MIDDLE_SHARE * w * h, True))
    grid = search.Grid(rasters, w, h, pixel, gap)
    cells = w * h
    print(f"{Path(path).name}: {len(shapes)} outlines, area {sum(areas) / cells:.2f} sheets", flush=True)
    rng = np.random.default_rng(0)
    start = time.process_time()
    best: list[float] | None = None
    rounds = 0
    while time.process_time() - start < seconds:
        score = ("contact", TOP_LEFT, "box")[rounds % 3]
        left = sorted(range(len(shapes)), key=lambda i: -areas[i])
        fills = []
        while left:
            top: tuple[float, dict] = (-1.0, {})
            for t in range(8):
                weight = np.asarray([areas[i] for i in left]) * (1.0 if t == 0 else rng.uniform(0.5, 1.5, len(left)))
                got = search._one_sheet(grid, [left[j] for j in np.argsort(-weight, kind="stable")], score)
                a = sum(areas[i] for i in got)
                if a > top[0]:
                    top = (a, got)
            fills.append(top[0] / cells)
            left = [i for i in left if i not in top[1]]
        rounds += 1
        if best is None or (len(fills), fills[-1]) < (len(best), best[-1]):
            best = fills
            print(f"{time.process_time() - start:6.0f} s CPU, round {rounds} ({score}): {len(fills)} sheets, fill "
                  f"{' '.join(f'{100 * f:.0f}%' for f in fills)}", flush=True)
    print(f"{rounds} rounds in {time.process_time() - start:.0f} s CPU; fewest sheets {len(best or [])}")


class _Overlap:
    """The sheets' occupancy and pixel weights of the overlap search."""

    def __init__(self, shapes, w, h, gap, sheets, pixel, turns, reach, rng):
        from scipy import fft as sfft

        self.fft = sfft
        self.k, self.pixel, self.rng = sheets, pixel, rng
        self.nh, self.nw = int(h // pixel), int(w // pixel)
        self.size = (sfft.next_fast_len(self.nh, real=True), sfft.next_fast_len(self.nw, real=True))
        self.angles = [2 * math.pi * r / turns for r in range(turns)]
        self.masks = []
        for s in shapes:
            g = grown(layout._as_geometry(s), gap / 2 + reach * pixel)
            row = []
            for a in self.angles:
                m, x0, y0 = rasterise(g, a, pixel)
                fits = m.shape[0] <= self.nh and m.shape[1] <= self.nw
                row.append((m, x0, y0, sfft.rfft2(m[::-1, ::-1].astype(np.float32), s=self.size)) if fits else None)
            self.masks.append(row)
        self.occ = np.zeros((sheets, self.nh, self.nw), np.float32)
        self.weight = np.ones_like(self.occ)
        self.spot: list[tuple[int, int, int, int] | None] = [None] * len(shapes)

    def stamp(self, i: int, sign: int) -> None:
        s, r, dj, di = self.spot[i]
        m = self.masks[i][r][0]
        self.occ[s, dj:dj + m.shape[0], di:di + m.shape[1]] += sign * m

    def move(self, i: int) -> None:
        """Shape i to its spot of least weighted overlap with the others (it must be off the sheets)."""
        f = self.fft
        cost = [f.rfft2(self.occ[s] * self.weight[s], s=self.size) for s in range(self.k)]
        best = (math.inf, None)
        for r, got in enumerate(self.masks[i]):
            if got is None:
                continue
            mh, mw = got[0].shape
            for s in range(self.k):
                conv = f.irfft2(cost[s] * got[3], s=self.size)[mh - 1:self.nh, mw - 1:self.nw]
                j = int(np.argmin(conv))
                v = float(conv.flat[j]) + 1e-4 * self.rng.random()
                if v < best[0]:
                    best = (v, (s, r, *divmod(j, conv.shape[1])))
        self.spot[i] = best[1]
        self.stamp(i, 1)

    def overlap_of(self, i: int) -> float:
        s, r, dj, di = self.spot[i]
        m = self.masks[i][r][0]
        return float((self.occ[s, dj:dj + m.shape[0], di:di + m.shape[1]][m] - 1).sum())

    def total(self) -> float:
        return float(np.maximum(self.occ - 1, 0).sum())


def overlap(path: str, sheets: int, seconds: float, pixel: float, turns: int, seed: int) -> None:
    """The guided overlap search for a packing on `sheets` sheets (see the module's docstring)."""
    shapes, w, h, gap, origin = load_outlines(path)
    start = time.process_time()
    rng = np.random.default_rng(seed)
    o = _Overlap(shapes, w, h, gap, sheets, pixel, turns, layout.EXACT_REACH, rng)
    areas = [layout._as_geometry(s).area for s in shapes]
    print(f"{Path(path).name}: {len(shapes)} outlines, area {sum(areas) / (w * h):.2f} sheets, on {sheets} sheets, "
          f"pixel {pixel} mm, {turns} turns", flush=True)
    for i in np.argsort(areas)[::-1].tolist():
        o.move(i)
    best, sweeps = o.total(), 0
    while time.process_time() - start < seconds:
        bad = [i for i in range(len(shapes)) if o.overlap_of(i) > 0.5]
        if not bad:
            break
        before = o.total()
        for i in rng.permutation(bad).tolist():
            o.stamp(i, -1)
            o.move(i)
        sweeps += 1
        now = o.total()
        if now >= before - 0.5:
            o.weight += 0.3 * (o.occ > 1.5)
            o.weight = 1 + (o.weight - 1) * 0.98
        best = min(best, now)
        if sweeps % 10 == 0:
            print(f"{time.process_time() - start:6.0f} s CPU, sweep {sweeps}: overlap {now:.0f} px "
                  f"(least {best:.0f}), {len(bad)} outlines overlapping", flush=True)
    if o.total() >= 0.5:
        print(f"not found on {sheets} sheets: least overlap {best:.0f} px ({best * pixel ** 2:.0f} mm2) after "
              f"{sweeps} sweeps, {time.process_time() - start:.0f} s CPU")
        return
    placed = []
    for i, (s, r, dj, di) in enumerate(o.spot):
        _, x0, y0, _ = o.masks[i][r]
        placed.append(Placement(s, o.angles[r], (origin[0] + di * pixel - x0, origin[1] + dj * pixel - y0)))
    problems, _ = placement_problems(shapes, placed, w, h, gap, origin)
    print(f"FEASIBLE on {sheets} sheets after {sweeps} sweeps, {time.process_time() - start:.0f} s CPU; on the true "
          f"outlines {len(problems)} pairs closer than the gap{': ' + '; '.join(problems[:4]) if problems else ''}")


def main() -> None:
    ap = argparse.ArgumentParser(prog="bench_nest_bound.py")
    sub = ap.add_subparsers(dest="mode", required=True)
    f = sub.add_parser("fill")
    f.add_argument("outlines")
    f.add_argument("--seconds", type=float, default=150.0)
    f.add_argument("--turns", type=int, default=36)
    v = sub.add_parser("overlap")
    v.add_argument("outlines")
    v.add_argument("sheets", type=int)
    v.add_argument("--seconds", type=float, default=150.0)
    v.add_argument("--pixel", type=float, default=0.9)
    v.add_argument("--turns", type=int, default=24)
    v.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    if a.mode == "fill":
        fill(a.outlines, a.seconds, a.turns)
    else:
        overlap(a.outlines, a.sheets, a.seconds, a.pixel, a.turns, a.seed)


if __name__ == "__main__":
    main()
