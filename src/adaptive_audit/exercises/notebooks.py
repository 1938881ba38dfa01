"""Student notebooks generated from the instructor's solution notebooks.

The conventions are nbgrader's and otter-grader's:

* in a code cell, the lines from ``### BEGIN SOLUTION`` to ``### END SOLUTION``
  become a stub, ``# YOUR CODE HERE`` and ``raise NotImplementedError``, indented
  like the marker;
* a cell tagged ``solution`` (a worked derivation, a verification) is dropped; a
  markdown one leaves a prompt for the student's own answer;
* a cell tagged ``hidden-check`` is dropped.

Outputs and execution counts are cleared; the caller executes the result.
"""

from __future__ import annotations

import copy
from typing import Any

__all__ = ["BEGIN", "END", "SOLUTION_TAG", "HIDDEN_TAG", "strip_solutions", "clear_outputs",
           "student_notebook"]

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
SOLUTION_TAG = "solution"
HIDDEN_TAG = "hidden-check"
PROMPT = "**Your answer.** *Write your reasoning here.*"


def strip_solutions(source: str, where: str = "cell") -> str:
    """Replace every solution region of ``source`` by a stub.

    Raises
    ------
    ValueError
        For a region that is not closed, an ``END`` without ``BEGIN``, or nesting;
        the message names ``where``.
    """
    lines = source.split("\n")
    kept: list[str] = []
    inside = False
    for number, line in enumerate(lines, start=1):
        marker = line.strip()
        if marker == BEGIN:
            if inside:
                raise ValueError(f"{where}, line {number}: {BEGIN} inside another region")
            inside = True
            indent = line[: len(line) - len(line.lstrip())]
            kept += [f"{indent}# YOUR CODE HERE", f"{indent}raise NotImplementedError"]
        elif marker == END:
            if not inside:
                raise ValueError(f"{where}, line {number}: {END} without {BEGIN}")
            inside = False
        elif not inside:
            kept.append(line)
    if inside:
        raise ValueError(f"{where}: {BEGIN} is never closed by {END}")
    return "\n".join(kept)


def clear_outputs(cell: Any) -> Any:
    """``cell`` as never run: a code cell loses its outputs, count and timings."""
    if cell.cell_type == "code":
        cell.outputs = []
        cell.execution_count = None
    cell.metadata.pop("execution", None)
    return cell


def student_notebook(solution: Any) -> Any:
    """The student version of ``solution`` (an nbformat notebook), unexecuted."""
    student = copy.deepcopy(solution)
    cells = []
    for index, cell in enumerate(solution.cells):
        tags = set(cell.get("metadata", {}).get("tags", []))
        if HIDDEN_TAG in tags:
            continue
        new = copy.deepcopy(cell)
        if SOLUTION_TAG in tags:
            if cell.cell_type != "markdown" or (cells and cells[-1].source == PROMPT):
                continue  # one prompt stands for a run of solution cells
            new.source = PROMPT
            new.metadata["tags"] = [*sorted(tags - {SOLUTION_TAG}), "answer"]
        elif cell.cell_type == "code":
            new.source = strip_solutions(cell.source, f"cell {index}")
        clear_outputs(new)
        cells.append(new)
    student.cells = cells
    student.metadata["adaptive_audit"] = {"generated_from_solutions": True}
    return student
