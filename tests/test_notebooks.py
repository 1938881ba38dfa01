"""The committed notebooks are built from their sources and stay in step with them.

nbval (run by the whole suite) checks that each notebook's stored outputs are what
its code computes now; this module checks that its code is what its source says,
so an edited source with an unbuilt notebook fails.
"""

from __future__ import annotations

import importlib.util
import re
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


#: Comment lines in a row, in one code cell, from which on they read as prose that was
#: meant to render (a ``# %% [markdown]`` marker left out turns text into comments).
PROSE_RUN = 5
_HEADING = re.compile(r"#\s*#{1,6} (?!(BEGIN|END) SOLUTION)")


def prose_in_code(source: str) -> str | None:
    """Why a code cell's comments look like a markdown cell, or None."""
    run = 0
    for line in (raw.strip() for raw in source.splitlines()):
        if not line:
            continue
        if _HEADING.match(line):
            return f"a markdown heading as a comment: {line!r}"
        run = run + 1 if line.startswith("#") else 0
        if run >= PROSE_RUN:
            return f"{PROSE_RUN} comment lines in a row, ending {line!r}"
    return None


@pytest.mark.parametrize(("source", "target"), PAIRS, ids=[t.name for _, t in PAIRS])
def test_no_code_cell_holds_prose_meant_to_render(source, target):
    stored = nbformat.read(target, as_version=4)
    found = [(index, why) for index, cell in enumerate(stored.cells)
             if cell.cell_type == "code" and (why := prose_in_code(cell.source))]
    assert not found, f"{source.name}: code cells that read as markdown: {found}"


@pytest.mark.parametrize(("source", "flagged"), [
    ("x = 1\n#\n# ## What excludes such pairs\n#\n# The guarantee returns", True),
    ("\n".join(["y = 2"] + [f"# line {i} of a paragraph" for i in range(PROSE_RUN)]), True),
    ("# %%\n### BEGIN SOLUTION\nu = -k * e\n### END SOLUTION", False),
    ("# the case study's plant, without its disturbance\n# under backstepping\nrun()", False),
])
def test_prose_in_code_finds_what_was_meant_to_render(source, flagged):
    assert (prose_in_code(source) is not None) is flagged
