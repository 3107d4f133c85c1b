"""Command line. The only layer that prints or exits.

Each command lives in its own module with ``register(subparsers)`` and
``run(args) -> int``; errors of the project become one line on stderr and exit
code 1, never a traceback.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import sys
from collections.abc import Iterator
from contextlib import contextmanager

from ..errors import PapertemplatesError

#: command modules, in the order ``--help`` lists them
COMMANDS = ("fab", "unfold", "optimize", "check", "send", "ports")


class _Parser(argparse.ArgumentParser):
    """Usage errors in one line too, pointing at --help."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = _Parser(
        prog="papertemplates",
        description="Unfold a triangle mesh into paper templates to print, cut, fold and glue.",
    )
    parser.add_argument("--version", action="version", version=f"papertemplates {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        module = importlib.import_module(f".{name}_cmd", __name__)
        module.register(sub)
    return parser


#: allocations between two young-generation collections while a command runs (Python's default: 700)
GC_YOUNG = 50_000


@contextmanager
def _fewer_collections() -> Iterator[None]:
    """Python's cyclic garbage collector run less often for one command, then as it was.

    fab makes millions of small lists and tuples (tab candidates, grid cells, label boxes) and
    keeps most of them to the end; at the default threshold the collector ran ~1500 times on the
    dinosaur, 12 of them full passes over everything alive, ~0.8 s CPU of a 6 s run. Almost
    none of it is cyclic garbage (numpy arrays hold no cycles), so memory stays the same."""
    old = gc.get_threshold()
    gc.set_threshold(GC_YOUNG, *old[1:])
    try:
        yield
    finally:
        gc.set_threshold(*old)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with _fewer_collections():
            return int(args.run(args) or 0)
    except PapertemplatesError as exc:
        print(f"papertemplates: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("papertemplates: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
