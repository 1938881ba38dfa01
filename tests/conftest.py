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


#: Test files that take longest (seconds on the 2-core machine), run first so
#: that the short ones fill in at the end: ``make test`` passes --no-loadscope-reorder,
#: and xdist then hands out groups in this order.  A stale list costs time, not results.
LONGEST_FIRST = (
    "tests/grading/test_security.py",  # two batches of the hostile corpus, 120-150 each
    "tests/grading/test_cluster.py",  # 160
    "tests/grading/test_feedback.py",  # with test_grader and test_sandbox: 110
    "tests/grading/test_grader.py",
    "tests/grading/test_sandbox.py",
    "tests/test_discrimination.py",  # 95
    "tests/test_ports.py",  # 80
    "tests/test_wheel.py",  # 80
    "tests/test_report.py",  # 70
    "tests/test_cli.py",  # 40
)


#: Test files run after all others: CPU-heavy ones that would slow the hostile corpus's
#: kernels past their time limits if they ran beside them (the notebooks executed again
#: under other CPU kernels, 250 s of one core).
LAST = ("tests/test_portable_outputs.py",)


@pytest.hookimpl(tryfirst=True)  # before xdist reads the groups (--dist loadgroup)
def pytest_collection_modifyitems(config, items) -> None:
    """Put the longest files first; give every test without an ``xdist_group`` its file.

    Under ``--dist loadgroup`` a group runs on one worker, in order: a notebook's
    cells (nbval) share one kernel, and a module's fixtures are made once.  Files
    whose tests share a session fixture (the graded batch of tests/grading) name
    one group themselves.
    """
    root = config.rootpath
    rank = {name: index for index, name in enumerate(LONGEST_FIRST)}
    rank.update({name: len(LONGEST_FIRST) + 1 for name in LAST})

    def order(item) -> int:
        try:
            return rank.get(item.path.relative_to(root).as_posix(), len(LONGEST_FIRST))
        except ValueError:
            return len(LONGEST_FIRST)

    items.sort(key=order)  # stable: each file's own order is kept
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(str(item.path)))
