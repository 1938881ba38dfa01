"""A submission's record and the gradebook's text (grading/records.py)."""

from __future__ import annotations

import csv
import json

import pytest

from adaptive_audit.grading.records import (
    RESULT_FORMAT,
    STATUS_TEXT,
    STATUSES,
    GradeRecord,
    GradeStatus,
    ProblemScore,
    gradebook_text,
)

RECORD = GradeRecord(
    submission="alice.ipynb", student="alice", name="=HYPERLINK(\"x\")",
    status=GradeStatus.GRADED_WITH_ERRORS, message="@SUM(A1)", score=5.25, points=44.0,
    problems={"2": ProblemScore(4.0, 7.0), "8": ProblemScore(1.25, 5.0)},
    checks=({"problem": 2, "check": "rho", "awarded": 2.0, "points": 2.0},),
    cell_errors=("a.ipynb, cell 3: ZeroDivisionError",), figures=("iVBOR",),
    variant={"2": {"k": 3.0}}, sandboxed=True, notebooks=("a.ipynb",), seconds=4.56,
    file="alice.ipynb", key="abc", feedback=("feedback/alice.ipynb.html",))


def test_gradebook_quotes_what_a_spreadsheet_would_run():
    header, written = list(csv.reader(gradebook_text([RECORD]).splitlines()))
    row = dict(zip(header, written))
    assert row["name"] == "'=HYPERLINK(\"x\")" and row["message"] == "'@SUM(A1)"
    assert row["submission"] == "alice.ipynb" and row["status"] == "graded-with-errors"
    # the numbers as the record holds them, per problem in its own column
    assert (row["score"], row["points"], row["problem_2"], row["problem_8"]) == \
        ("5.25", "44", "4", "1.25")
    assert row["problem_1"] == "" and row["sandboxed"] == "yes" and row["seconds"] == "4.6"


def test_a_record_survives_its_json_file():
    text = json.dumps(RECORD.as_dict())
    data = json.loads(text)
    assert data["format"] == RESULT_FORMAT and data["status"] == "graded-with-errors"
    assert data["problems"]["8"] == {"score": 1.25, "points": 5.0}
    assert GradeRecord.from_dict(data) == RECORD


@pytest.mark.parametrize("change", [
    {"format": RESULT_FORMAT + 1}, {"status": "passed-somehow"}, {"score": "7"},
    {"score": float("nan")}, {"problems": {"2": {"score": 1.0}}}, {"submission": None},
    {"checks": 3}])
def test_a_stored_record_that_is_not_whole_is_refused(change):
    data = {**RECORD.as_dict(), **change}
    with pytest.raises(ValueError):
        GradeRecord.from_dict(data)
    data = RECORD.as_dict()
    del data["sandboxed"]
    with pytest.raises(ValueError, match="not a whole grade record"):
        GradeRecord.from_dict(data)


def test_every_status_has_its_meaning():
    # the statuses the README's gradebook section documents, typed out
    documented = {"graded", "graded-with-errors", "missing-answers", "timeout", "memory",
                  "output-limit", "kernel-died", "extraction-failed", "invalid-notebook",
                  "invalid-submission", "duplicate", "empty", "grader-error", "worker-died",
                  "no-submission"}
    assert set(STATUSES) == documented and len(STATUSES) == len(documented)
    assert set(STATUS_TEXT) == set(GradeStatus) and all(STATUS_TEXT.values())
