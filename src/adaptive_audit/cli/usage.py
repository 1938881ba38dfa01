"""What every command shares: the one-line usage error and the path checks."""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

__all__ = ["UsageError", "Parser", "check_writable_file", "check_writable_directory",
           "add_settings"]


class UsageError(ValueError):
    """A command-line value that is not allowed; printed as one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are :class:`UsageError` (one line, exit 2)."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


def add_settings(sub: argparse.ArgumentParser) -> None:
    """The repeatable ``--set NAME=VALUE`` option of the commands that simulate."""
    from adaptive_audit.configuration import Configuration

    sub.add_argument("--set", dest="assignments", action="append", default=[],
                     metavar="NAME=VALUE",
                     help="change one configuration value (repeatable); names: "
                          + ", ".join(Configuration.names()))


def check_writable_file(path: Path, option: str, suffixes: Sequence[str] = ()) -> None:
    if suffixes and path.suffix.lower() not in suffixes:
        raise UsageError(f"{option} {path}: the file name must end in "
                         f"{', '.join(suffixes)}.")
    if path.is_dir():
        raise UsageError(f"{option} {path}: is a directory; give a file path.")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise UsageError(f"{option} {path}: directory {parent} does not exist.")
    if not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise UsageError(f"{option} {path}: not writable.")


def check_writable_directory(path: Path, option: str) -> None:
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise UsageError(f"{option} {path}: {existing} is not a directory.")
    if not os.access(existing, os.W_OK):
        raise UsageError(f"{option} {path}: {existing} is not writable.")

