"""A submission's record and the gradebook's text (grading/records.py)."""

from __future__ import annotations

import csv
import json

import pytest

from adaptive_audit.grading.records import (
    RESULT_FORMAT,
    STATUS_TEXT,
    STATUSES,
    Figure,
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
    cell_errors=("a.ipynb, cell 3: ZeroDivisionError",), figures=(Figure(3, "iVBORw0KGgo="),),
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
    # figures are stored as the worker sends them, and read back as such (the resume
    # cache used to refuse every record with a figure, so it was graded again each run)
    assert data["figures"] == [{"cell": 3, "png": "iVBORw0KGgo="}]


@pytest.mark.parametrize("change", [
    {"format": RESULT_FORMAT + 1}, {"status": "passed-somehow"}, {"score": "7"},
    {"score": float("nan")}, {"problems": {"2": {"score": 1.0}}}, {"submission": None},
    {"checks": 3}, {"figures": ["iVBORw0KGgo="]}, {"figures": [{"cell": "3", "png": "x"}]},
    {"figures": [{"cell": True, "png": "x"}]}, {"figures": [{"cell": -1, "png": "x"}]},
    {"figures": [{"cell": 3, "png": None}]}])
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


def test_a_record_judged_by_warm_judges_is_the_one_judged_alone(tmp_path):
    """build_record with the run's warm judges gives, byte for byte (time aside), the
    record a judge process of its own gives, for two variants in turn."""
    from adaptive_audit.exercises import parameters, problem
    from adaptive_audit.exercises.spec import extract_answers
    from adaptive_audit.grading.judge import JudgePool
    from adaptive_audit.grading.records import build_record
    from adaptive_audit.grading.roster import variant_parameters
    from adaptive_audit.grading.submissions import discover
    from hostile_corpus import GOOD_P2, notebook

    for name in ("alice", "bob"):
        (tmp_path / f"{name}.ipynb").write_text(notebook(GOOD_P2), encoding="utf-8")
    p2 = parameters(2, variant_parameters("alice"))
    namespace = {"rho": p2["delta_bar"] / (2 * p2["epsilon"] * (p2["k"] - p2["epsilon"] / 2))
                 ** 0.5, "best_epsilon": lambda k: k}  # right for alice only; no radius

    def record(submission, judges=None):
        variant = variant_parameters(submission.student)
        answers = {"2": extract_answers(problem(2), namespace, parameters(2, variant))}
        part = {"notebook": submission.path.name, "status": "executed", "message": "",
                "cell_errors": ["cell 3: ZeroDivisionError"], "figures": [],
                "truncated": False, "answers": answers}
        made = build_record(submission, variant, [part], students={}, sandboxed=True,
                            reveal=False, run_seconds=1.0, judges=judges)
        return json.dumps(made.replace(seconds=0.0).as_dict())

    submissions = discover(tmp_path)
    with JudgePool(warm=1) as judges:
        warm = [record(s, judges) for s in submissions]
    assert warm == [record(s) for s in submissions]
    assert json.loads(warm[0])["score"] > json.loads(warm[1])["score"]
