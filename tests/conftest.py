"""Shared test set-up: a headless plotting backend, deterministic hypothesis in CI."""

from __future__ import annotations

import os

import matplotlib
from hypothesis import settings

matplotlib.use("Agg")

settings.register_profile("ci", derandomize=True, deadline=None, max_examples=60)
settings.register_profile("dev", deadline=None, max_examples=40)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


def pytest_terminal_summary(terminalreporter) -> None:
    """Print the checks' discrimination table when its test ran."""
    import sys

    # found by its function: --import-mode=importlib names test modules its own way
    modules = [m for name, m in list(sys.modules.items()) if "test_discrimination" in name
               and hasattr(m, "discrimination_table")]
    table = modules[0].discrimination_table() if modules else ""
    if table:
        terminalreporter.write_sep("-", "checks: mutants killed, alternatives passed "
                                        "(3 variants each)")
        terminalreporter.write_line(table)
