"""The committed notebooks are built from their sources and stay in step with them.

nbval (run by the whole suite) checks that each notebook's stored outputs are what
its code computes now; this module checks that its code is what its source says,
so an edited source with an unbuilt notebook fails.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("build_notebooks",
                                               ROOT / "tools" / "build_notebooks.py")
build_notebooks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(build_notebooks)

PAIRS = build_notebooks.sources()


def test_every_lesson_notebook_has_a_source():
    built = {target for _, target in PAIRS}
    stray = sorted(p.name for p in (ROOT / "lessons").glob("*.ipynb") if p not in built)
    assert not stray, f"notebooks without a source in notebooks/lessons/: {stray}"
    stray = sorted(p.name for p in (ROOT / "solutions").glob("*.ipynb") if p not in built)
    assert not stray, f"notebooks without a source in notebooks/solutions/: {stray}"


@pytest.mark.parametrize(("source", "target"), PAIRS, ids=[t.name for _, t in PAIRS])
def test_notebook_matches_its_source(source, target):
    assert target.exists(), f"{target.name} is not built: run make notebooks"
    expected = build_notebooks.build(source, target)
    stored = nbformat.read(target, as_version=4)
    assert [(c.cell_type, c.source) for c in stored.cells] == [
        (c.cell_type, c.source) for c in expected.cells], (
        f"{target.name} is out of date with {source.name}: run make notebooks")
    code = [c for c in stored.cells if c.cell_type == "code"]
    assert all(c.execution_count is not None for c in code), f"{target.name} is not executed"
    assert [c.execution_count for c in code] == list(range(1, len(code) + 1)), (
        f"{target.name} was not executed top to bottom in one kernel")
