"""Shared fixtures: the test meshes and their nets, computed once per session."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"

#: the shared meshes at the paper's sheet sizes
MESHES = {
    "sphere56": ("sphere56.obj", "3x2"),
    "bunny-mc1908": ("bunny-mc1908.obj", "0.0681x0.0454"),
    "dino-mc5492": ("dino-mc5492.obj", "0.0349x0.0233"),
    "bunny-zipper-69k": ("bunny-zipper-69k.ply", "0.0681x0.0454"),
}


@functools.lru_cache(maxsize=None)
def mesh(name: str):
    from papertemplates.mesh import load_mesh

    return load_mesh(DATA / MESHES[name][0])


@functools.lru_cache(maxsize=None)
def net(name: str, strategy: int = 1, start: int = 0, angles: str = "exact"):
    from papertemplates.unfold import Sheet, UnfoldOptions, unfold

    return unfold(mesh(name), Sheet.parse(MESHES[name][1]),
                  UnfoldOptions(strategy=strategy, start=start, angles=angles))


@functools.lru_cache(maxsize=None)
def auto_prepared(name: str, height: str = "200mm"):
    """``fab --faces auto``'s simplification of shared mesh `name` at `height` on the a4-print
    profile (:func:`papertemplates.fabricate.faces.prepare`), made once per session: its bounded
    collapse takes 15-25 s of CPU on the dinosaur and the 69k bunny, and several test files check
    the same mesh. Treat the result as read-only."""
    from papertemplates.config import load_profile
    from papertemplates.fabricate.faces import prepare

    return prepare(mesh(name), load_profile("a4-print", [f"model.height={height}", "model.faces=auto"]))


def run_cli(*args: str, cwd=None, check_rc=None) -> subprocess.CompletedProcess:
    """Run ``python -m papertemplates ARGS`` as a user would."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(Path(__file__).resolve().parent.parent) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run([sys.executable, "-m", "papertemplates", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=600)
    if check_rc is not None:
        assert proc.returncode == check_rc, proc.stderr
    return proc


@pytest.fixture
def cli():
    return run_cli



#: The shipped profiles give the optimizer 30 s, what a person waits for and what the benchmarks
#: measure (benchmarks/bench_pieces.py). The tests check what holds for any net it returns (the
#: virtual cut and fold, tab sizes, labels), so here it runs a fixed, small number of search steps
#: on one worker: the same net on every machine and under any load, in seconds; this reaches the
#: CLI's subprocesses too. Tests of the optimizer's own budget and reproducibility clear it.
os.environ.setdefault("PAPERTEMPLATES_OPTIMIZE_STEPS", "10")
