"""The ``adaptive-audit`` command line.

Bad input (an unknown parameter, a value out of range, an unwritable path) is
reported as one line on stderr with exit status 2 and no traceback; a diverged
simulation is a result, reported in the output with exit status 0.

The commands live in :mod:`.simulation` (``simulate``, ``case-study``, ``compare``,
``report``) and :mod:`.grading` (``assign``, ``grade``, ``export``); :mod:`.usage`
holds what they share.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from adaptive_audit import __version__
from adaptive_audit.cli import grading, simulation
from adaptive_audit.cli.usage import Parser, UsageError

__all__ = ["main", "UsageError"]

Handler = Callable[[argparse.Namespace], int]


def _parser() -> tuple[argparse.ArgumentParser, dict[str, Handler]]:
    parser = Parser(prog="adaptive-audit",
                    description="Simulate and audit the Chapter 18, Lesson 5 adaptive "
                                "control experiments.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                     parser_class=Parser)
    handlers = {**simulation.add_commands(commands), **grading.add_commands(commands)}
    return parser, handlers


#: Third-party modules a command may need, and the extra that installs each.
_EXTRA_OF = {"nbformat": "grading", "nbclient": "grading", "ipykernel": "grading",
             "jupyter_client": "grading", "sympy": "grading", "control": "ports",
             "mathics": "ports", "dask": "cluster", "distributed": "cluster"}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    parser, handlers = _parser()
    try:
        args = parser.parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)
        return handlers[args.command](args)
    except ValueError as error:
        message = str(error)
        prefix = "" if message.startswith("adaptive-audit") else "adaptive-audit: error: "
        print(prefix + message.replace("\n", " "), file=sys.stderr)
        return 2
    except OSError as error:
        where = f": {error.filename}" if error.filename else ""
        print(f"adaptive-audit: error: {error.strerror or error}{where}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as error:
        extra = _EXTRA_OF.get((error.name or "").split(".")[0])
        if extra is None:
            raise
        print(f"adaptive-audit: error: `{args.command}` needs {error.name}, which is not "
              f'installed: pip install "adaptive-audit[{extra}]"', file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
