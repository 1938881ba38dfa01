"""Shared test set-up: a headless plotting backend, deterministic hypothesis in CI, and
how the suite is shared between pytest-xdist's workers (``make test`` runs two)."""

from __future__ import annotations

import os

import matplotlib
import pytest
from hypothesis import settings

matplotlib.use("Agg")

settings.register_profile("ci", derandomize=True, deadline=None, max_examples=60)
settings.register_profile("dev", deadline=None, max_examples=40)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


def _discrimination_table() -> str:
    """The checks' discrimination table, if test_discrimination ran in this process."""
    import sys

    # found by its function: --import-mode=importlib names test modules its own way
    modules = [m for name, m in list(sys.modules.items()) if "test_discrimination" in name
               and hasattr(m, "discrimination_table")]
    return modules[0].discrimination_table() if modules else ""


_TABLES = pytest.StashKey[list]()


def pytest_configure(config) -> None:
    config.stash[_TABLES] = []


def pytest_sessionfinish(session) -> None:
    """In an xdist worker: send the table to the controller, which prints it."""
    output = getattr(session.config, "workeroutput", None)
    table = _discrimination_table()
    if output is not None and table:
        output["discrimination_table"] = table


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error) -> None:
    table = getattr(node, "workeroutput", {}).get("discrimination_table")
    if table:
        node.config.stash[_TABLES].append(table)


def pytest_terminal_summary(terminalreporter) -> None:
    """Print the checks' discrimination table when its test ran."""
    tables = terminalreporter.config.stash[_TABLES] or [_discrimination_table()]
    for table in filter(None, tables):
        terminalreporter.write_sep("-", "checks: mutants killed, alternatives passed "
                                        "(3 variants each)")
        terminalreporter.write_line(table)


@pytest.hookimpl(tryfirst=True)  # before xdist reads the groups (--dist loadgroup)
def pytest_collection_modifyitems(config, items) -> None:
    """Give every test without an ``xdist_group`` its file as group.

    Under ``--dist loadgroup`` a group runs on one worker, in order: a notebook's
    cells (nbval) share one kernel, and a module's fixtures are made once.  Files
    whose tests share a session fixture (the graded batch of tests/grading) name
    one group themselves.
    """
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(str(item.path)))
