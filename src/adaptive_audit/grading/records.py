"""A submission's row: its notebooks' parts judged into one record, and the gradebook.

A *part* is what one notebook's job returned (:func:`~adaptive_audit.grading.jobs.
run_notebook`): a status, cell errors, figures and the extracted answers.  The record
is what the grader keeps of a submission, in ``results/FILE.json``: the parts merged,
the answers judged by every check (public and hidden), the score per problem, and one
status and message for the gradebook.  Judging happens here, on the grader's side,
whether the notebooks ran on this machine or on a cluster's worker.
"""

from __future__ import annotations

import csv
import io
import time
from collections.abc import Sequence
from typing import Any

from adaptive_audit.grading.roster import Student
from adaptive_audit.grading.submissions import Submission, printable_name

__all__ = ["RESULT_FORMAT", "STATUSES", "RETRIED", "GRADEBOOK_COLUMNS", "build_record",
           "grader_error", "worker_died", "no_submission", "gradebook_text",
           "spreadsheet_text"]

#: Version of the result files; bump when their layout changes.
RESULT_FORMAT = 2

#: Every status a gradebook row can have.
STATUSES = ("graded", "graded-with-errors", "missing-answers", "timeout", "memory",
            "output-limit", "kernel-died", "extraction-failed", "invalid-notebook",
            "invalid-submission", "duplicate", "empty", "grader-error", "worker-died",
            "no-submission")

#: Statuses that say the grader, not the submission, failed: a rerun grades these again.
RETRIED = ("grader-error", "worker-died")

GRADEBOOK_COLUMNS = ("submission", "student", "name", "status", "score", "points",
                     *(f"problem_{n}" for n in range(1, 10)), "sandboxed", "seconds",
                     "message")


def _merge(parts: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Answers from several notebooks: per answer, ``ok`` wins, then not attempted."""
    rank = {"ok": 0, "not attempted": 1, "missing": 2}
    merged: dict[str, dict[str, Any]] = {}
    for part in parts:
        for number, answers in (part.get("answers") or {}).items():
            slot = merged.setdefault(number, {})
            for name, data in answers.items():
                if name not in slot or rank.get(data.get("status"), 3) < rank.get(
                        slot[name].get("status"), 3):
                    slot[name] = data
    return merged


def build_record(submission: Submission, variant: dict[int, dict[str, float]],
                 parts: Sequence[dict[str, Any]], *, students: dict[str, Student],
                 sandboxed: bool, reveal: bool, run_seconds: float) -> dict[str, Any]:
    """Judge a submission's parts into its record.

    Parameters
    ----------
    submission : Submission
        The entry as discovered; with ``problem`` set, ``parts`` is empty and the
        record says why nothing ran.
    variant : dict
        The student's parameters (empty for an entry whose name is not a student id).
    parts : sequence of dict
        One per notebook, in order, from :func:`~adaptive_audit.grading.jobs.
        run_notebooks`.
    students : dict
        The roster by id (empty without a roster).
    sandboxed : bool
        Whether the notebooks ran in the sandbox.
    reveal : bool
        Whether failed checks show their expected values.
    run_seconds : float
        Time the notebooks took [s]; the record's ``seconds`` adds the judging.
    """
    from adaptive_audit.exercises import problems
    from adaptive_audit.grading.judge import judge_answers

    started = time.perf_counter()
    total = sum(p.points for p in problems())
    record: dict[str, Any] = {
        "format": RESULT_FORMAT, "submission": submission.name, "file": submission.file,
        "student": submission.student,
        "name": students[submission.student].name if submission.student in students else "",
        "status": submission.problem or "graded", "message": submission.message,
        "score": 0.0, "points": total, "problems": {}, "checks": [], "cell_errors": [],
        "figures": [], "variant": {str(k): v for k, v in variant.items()},
        "sandboxed": sandboxed,
        "notebooks": [printable_name(str(p.relative_to(submission.path.parent)))
                      for p in submission.notebooks]}
    notes = []
    if students and submission.student not in students:
        notes.append(f"{submission.student} is not on the roster")
    if submission.problem is None:
        for part in parts:
            record["cell_errors"] += [f"{part['notebook']}, {e}" for e in part["cell_errors"]]
            record["figures"] += part.get("figures", [])
        record["figures"] = record["figures"][:12]
        failed = [p for p in parts if p["status"] != "executed"]
        if failed:
            record["status"] = failed[0]["status"]
            notes.append(f"{failed[0]['notebook']}: {failed[0]['message']}")
        if any(p.get("truncated") for p in parts):
            notes.append("very long output was truncated")
        answers = _merge([p for p in parts if p.get("answers")])
        checks = judge_answers(answers, variant, reveal=reveal)
        record["checks"] = checks
        record["score"] = sum(c["awarded"] for c in checks)
        for c in checks:
            entry = record["problems"].setdefault(str(c["problem"]), {"score": 0.0, "points": 0.0})
            entry["score"] += c["awarded"]
            entry["points"] += c["points"]
        if not failed:
            gone = [name for problem in answers.values() for name, data in problem.items()
                    if data.get("status") == "missing" and
                    any(d.get("status") != "missing" for d in problem.values())]
            if gone:
                # part of a problem is there, part is not: cells deleted or renamed
                record["status"] = "missing-answers"
                notes.append("answers not defined (deleted or renamed cells?): "
                             + ", ".join(sorted(gone)))
            if record["status"] == "graded" and record["cell_errors"]:
                record["status"] = "graded-with-errors"
                notes.append(f"{len(record['cell_errors'])} cell(s) raised an error")
    record["message"] = "; ".join([m for m in (submission.message, *notes) if m])[:2000]
    record["seconds"] = run_seconds + time.perf_counter() - started
    return record


def _empty_record(submission: Submission, sandboxed: bool, status: str,
                  message: str) -> dict[str, Any]:
    return {"format": RESULT_FORMAT, "submission": submission.name, "file": submission.file,
            "student": submission.student, "name": "", "status": status,
            "message": message, "score": 0.0, "points": 0.0, "problems": {}, "checks": [],
            "cell_errors": [], "figures": [], "variant": {}, "sandboxed": sandboxed,
            "notebooks": [], "seconds": 0.0}


def grader_error(submission: Submission, error: BaseException, sandboxed: bool
                 ) -> dict[str, Any]:
    """The row of a submission whose grading failed in the grader itself."""
    return _empty_record(submission, sandboxed, "grader-error",
                         f"the grader could not grade this submission "
                         f"({type(error).__name__}: {str(error)[:200]}); nothing was awarded")


def worker_died(submission: Submission, sandboxed: bool, attempts: int) -> dict[str, Any]:
    """The row of a submission whose cluster worker died on every attempt."""
    return _empty_record(submission, sandboxed, "worker-died",
                         f"the cluster worker grading this submission died {attempts} "
                         "time(s) (killed, or out of memory); nothing was awarded; "
                         "grade again to retry")


def no_submission(student: Student, sandboxed: bool) -> dict[str, Any]:
    """The row of a roster student who submitted nothing."""
    return {"submission": "", "student": student.id, "name": student.name,
            "status": "no-submission", "message": "nothing submitted",
            "score": 0.0, "points": 0.0, "problems": {}, "checks": [],
            "sandboxed": sandboxed, "seconds": 0.0}


def spreadsheet_text(value: str) -> str:
    """``value`` as a spreadsheet reads it as text: a leading ``= + - @`` (a formula
    to Excel, LibreOffice and Google Sheets), tab or carriage return gets a ``'``."""
    return "'" + value if value[:1] in ("=", "+", "-", "@", "\t", "\r") else value


def gradebook_text(records: Sequence[dict[str, Any]]) -> str:
    """The gradebook CSV of ``records``: :data:`GRADEBOOK_COLUMNS`, one row each."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(GRADEBOOK_COLUMNS)
    for r in records:
        per = [f"{r['problems'][str(n)]['score']:g}" if str(n) in r["problems"] else ""
               for n in range(1, 10)]
        text = [spreadsheet_text(str(r[k])) for k in ("submission", "student", "name",
                                                      "status")]
        writer.writerow([*text, f"{r['score']:g}", f"{r['points']:g}", *per,
                         "yes" if r["sandboxed"] else "no", f"{r.get('seconds', 0.0):.1f}",
                         spreadsheet_text(str(r["message"]))])
    return buffer.getvalue()
