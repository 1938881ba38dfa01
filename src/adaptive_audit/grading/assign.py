"""Hand out the exercise notebooks: one set, or one variant per student of a roster."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import nbformat

from adaptive_audit.export import replace_files
from adaptive_audit.grading.roster import Student, variant_parameters

__all__ = ["EXERCISE_NOTEBOOKS", "assign", "handout_directory", "set_parameters"]

#: The student notebooks of the exercise set (``lessons/`` of the checkout, which the
#: package carries as data in ``exercises/handout/``).
EXERCISE_NOTEBOOKS = ("11_problems", "12_more_problems")


def handout_directory() -> Path:
    """The exercise notebooks as the package carries them (package data)."""
    from adaptive_audit.rendering import package_data

    return package_data("exercises/handout")


def set_parameters(notebook: nbformat.NotebookNode, variant: dict[int, dict[str, float]]
                   ) -> nbformat.NotebookNode:
    """Write ``variant`` into the cell tagged ``parameters``.

    Raises
    ------
    ValueError
        If the notebook has no such cell.
    """
    for cell in notebook.cells:
        if "parameters" in cell.get("metadata", {}).get("tags", []):
            cell.source = f"EXERCISE_PARAMETERS = {variant!r}"
            return notebook
    raise ValueError("the notebook has no cell tagged `parameters`.")


def _clean(notebook: nbformat.NotebookNode) -> nbformat.NotebookNode:
    from adaptive_audit.exercises.notebooks import clear_outputs

    for cell in notebook.cells:
        clear_outputs(cell)
    return notebook


def assign(out: str | Path, students: tuple[Student, ...] | None = None) -> list[Path]:
    """Write the exercise notebooks into ``out``.

    Without ``students``: ``out/NAME.ipynb`` with the lesson's parameters.  With
    them: ``out/<id>/NAME.ipynb`` with each student's variant, and
    ``out/variants.json`` (id, name, parameters) for the instructor.  All files are
    written together at the end, so a failure leaves ``out`` as it was.
    """
    folder = Path(out)
    sources = {name: nbformat.read(handout_directory() / f"{name}.ipynb", as_version=4)
               for name in EXERCISE_NOTEBOOKS}
    files: dict[Path, bytes] = {}
    record = []
    for student in students or (None,):
        variant = variant_parameters(student.id if student else None)
        for name, source in sources.items():
            notebook = _clean(set_parameters(copy.deepcopy(source), variant))
            notebook.metadata["adaptive_audit"] = {
                "generated_from_solutions": True,
                **({"student_id": student.id} if student else {})}
            target = folder / (student.id if student else "") / f"{name}.ipynb"
            files[target] = nbformat.writes(notebook).encode("utf-8")
        if student:
            record.append({"student_id": student.id, "name": student.name,
                           "parameters": {str(k): v for k, v in variant.items()}})
    if students:
        files[folder / "variants.json"] = (json.dumps(record, indent=2) + "\n").encode()
    replace_files(files)
    return sorted(files)
