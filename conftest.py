"""Root pytest configuration: every committed notebook must be in the run."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent
NOTEBOOK_FOLDERS = ("lessons", "solutions")


def committed_notebooks() -> set[Path]:
    return {p for folder in NOTEBOOK_FOLDERS for p in (ROOT / folder).glob("*.ipynb")}


def pytest_collection_finish(session: pytest.Session) -> None:
    # Only a whole-suite run (no paths given: pytest uses testpaths) must contain every
    # notebook; a run of chosen files need not.
    if session.config.args_source is not pytest.Config.ArgsSource.TESTPATHS:
        return
    if not session.config.getoption("--nbval", default=False):
        raise pytest.UsageError("the suite must run with --nbval (see pyproject.toml).")
    collected = {Path(str(item.fspath)).resolve() for item in session.items}
    missing = sorted(str(p.relative_to(ROOT)) for p in committed_notebooks() - collected)
    if missing:
        raise pytest.UsageError(f"notebooks missing from the test run: {', '.join(missing)}")
