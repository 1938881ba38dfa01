"""The handed-out notebooks, one variant per student (grading/assign.py)."""

from __future__ import annotations

import json

import nbformat

from adaptive_audit.grading.assign import assign
from adaptive_audit.grading.roster import Student, variant_parameters


def test_assign_writes_variants(tmp_path):
    paths = assign(tmp_path, (Student("alice", "A"), Student("bob", "B")))
    assert tmp_path / "alice" / "11_problems.ipynb" in paths
    alice = nbformat.read(tmp_path / "alice" / "11_problems.ipynb", as_version=4)
    cell = next(c for c in alice.cells if "parameters" in c.metadata.get("tags", []))
    assert cell.source == f"EXERCISE_PARAMETERS = {variant_parameters('alice')!r}"
    assert alice.metadata["adaptive_audit"]["student_id"] == "alice"
    assert all(not c.get("outputs") for c in alice.cells if c.cell_type == "code")
    record = json.loads((tmp_path / "variants.json").read_text())
    assert [r["student_id"] for r in record] == ["alice", "bob"]
    plain = assign(tmp_path / "plain")
    assert sorted(p.name for p in plain) == ["11_problems.ipynb", "12_more_problems.ipynb"]

