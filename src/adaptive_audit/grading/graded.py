"""A graded folder read for an export: each roster student's row, checked.

:func:`read_graded` reads what ``adaptive-audit grade SUBS --out GRADED_DIR`` wrote
(refusing a run that has not finished), :func:`collect_rows` gives every roster
student one :class:`ExportRow`, and :func:`require_identifier` checks the LMS
identifier a format or a bundle needs: present, unique, and not a spreadsheet formula.
See :mod:`~adaptive_audit.grading.lms` for the formats.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from adaptive_audit.grading.records import RESULT_FORMAT, GradeRecord, spreadsheet_text
from adaptive_audit.grading.roster import Student

__all__ = ["FORMATS", "MOODLE_IDS", "GradedResult", "ExportRow", "read_graded",
           "collect_rows", "require_identifier", "number_text"]

#: The import files an export writes.
FORMATS = ("canvas", "moodle", "csv")

#: ``--moodle-id``: the roster column each Moodle user field is read from.
MOODLE_IDS = {"email": "email", "idnumber": "sis_id"}

#: What the LMSs need each column for, for the error messages.
_NEEDS = {("canvas", "sis_id"): "Canvas finds students by SIS User ID",
          ("moodle", "email"): "Moodle matches --moodle-id email on the e-mail address",
          ("moodle", "sis_id"): "Moodle matches --moodle-id idnumber on the ID number",
          ("bundles", "participant_id"): "Moodle's feedback zip names each folder by the "
                                         "assignment's participant number",
          ("bundles", "sis_id"): "each Canvas bundle is named by the SIS User ID"}


@dataclass(frozen=True)
class GradedResult:
    """One row of the last grading run, as ``GRADED_DIR`` holds it.

    ``submission`` is ``""`` for a roster student who submitted nothing (a row of
    ``gradebook.csv`` only); ``feedback`` lists the student's feedback files that exist.
    """

    submission: str
    student: str
    name: str
    status: str
    score: float
    points: float
    message: str
    feedback: tuple[Path, ...] = ()


@dataclass(frozen=True)
class ExportRow:
    """One student's line of an export: the score out of the points possible."""

    student: Student
    score: float
    points: float
    status: str
    message: str
    feedback: tuple[Path, ...] = ()



def _cell(value: str) -> str:
    return spreadsheet_text(value)


def number_text(value: float) -> str:
    """A number as the import files write it (10 significant digits)."""
    return f"{value:.10g}"



def read_graded(graded_dir: str | Path) -> tuple[GradedResult, ...]:
    """Read the last run's rows from ``graded_dir`` (the ``--out`` of ``grade``).

    ``gradebook.csv`` says which submissions the last run had (``results/`` may still
    hold results of submissions since removed); each one's record is read from its
    ``results/FILE.json``. Nothing is graded and nothing is written.

    Raises
    ------
    ValueError
        If ``graded_dir`` is not a directory with ``gradebook.csv`` and ``results/``, or
        a submission of the gradebook has no whole result of this grader's format.
    """
    folder = Path(graded_dir)
    if not folder.is_dir():
        raise ValueError(f"GRADED_DIR {graded_dir}: not a directory; give the --out folder "
                         "of `adaptive-audit grade`.")
    gradebook, results = folder / "gradebook.csv", folder / "results"
    if not gradebook.is_file() or not results.is_dir():
        raise ValueError(f"GRADED_DIR {graded_dir}: has no gradebook.csv and results/; give "
                         "the --out folder of `adaptive-audit grade`.")
    _require_finished(folder)
    try:
        lines = gradebook.read_text(encoding="utf-8").splitlines()
        table = list(csv.DictReader(lines))
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise ValueError(f"{gradebook}: cannot be read ({error}).") from None
    if table and not {"submission", "student", "name", "status"} <= set(table[0]):
        raise ValueError(f"{gradebook}: not a gradebook of `adaptive-audit grade` (no "
                         "submission, student, name and status columns).")
    records: dict[str, list[tuple[Path, dict[str, Any]]]] = {}
    for path in sorted(results.glob("*.json")):
        if path.name.startswith("."):
            continue  # a temporary file of a write in progress
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError, RecursionError):
            continue  # not whole: the grader grades it again; a gradebook row says so below
        if isinstance(record, dict) and isinstance(record.get("submission"), str):
            records.setdefault(_cell(record["submission"]), []).append((path, record))
    rows: list[GradedResult] = []
    for line in table:
        cell = line.get("submission") or ""
        if not cell:
            if line.get("status") == "no-submission":
                rows.append(GradedResult("", line.get("student") or "",
                                         _uncell(line.get("name") or ""), "no-submission",
                                         0.0, 0.0, "nothing submitted"))
            continue
        found = records.get(cell, [])
        if not found:
            raise ValueError(f"{gradebook}: submission {cell!r} has no result in {results}; "
                             "run `adaptive-audit grade` again.")
        path, record = found[0]
        rows.append(_graded(folder, path, record))
    return tuple(rows)


def _require_finished(folder: Path) -> None:
    """Refuse a folder whose grading run is still going or was stopped."""
    from adaptive_audit.grading.grader import RUN_FILE

    try:
        state = json.loads((folder / RUN_FILE).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"GRADED_DIR {folder}: no {RUN_FILE}: not the --out folder of "
                         "`adaptive-audit grade` (or graded by an older version); grade "
                         "again.") from None
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as error:
        raise ValueError(f"GRADED_DIR {folder}: {RUN_FILE} cannot be read ({error}); grade "
                         "again.") from None
    if not isinstance(state, dict) or state.get("complete") is not True:
        listed = state.get("submissions", []) if isinstance(state, dict) else []
        done = len(list((folder / "results").glob("*.json")))
        raise ValueError(f"GRADED_DIR {folder}: its grading run has not finished (still "
                         f"running, or stopped: {done} result(s) for {len(listed)} "
                         "submission(s)); run `adaptive-audit grade` again to finish it, "
                         "then export.")


def _uncell(text: str) -> str:
    """Undo :func:`spreadsheet_text` on a gradebook cell."""
    return text[1:] if text[:1] == "'" and text[1:2] in ("=", "+", "-", "@", "\t", "\r") \
        else text


def _graded(folder: Path, path: Path, record: dict[str, Any]) -> GradedResult:
    if record.get("format") != RESULT_FORMAT:
        raise ValueError(f"{path}: a result of format {record.get('format')!r}, this grader "
                         f"reads format {RESULT_FORMAT}; run `adaptive-audit grade` again.")
    try:
        result = GradeRecord.from_dict(record)
    except ValueError as error:
        raise ValueError(f"{path}: not a whole result ({error}); run `adaptive-audit "
                         "grade` again.") from None
    stem = result.file
    feedback: tuple[Path, ...] = ()
    if stem and Path(stem).name == stem and not stem.startswith("."):
        feedback = tuple(p for p in (folder / "feedback" / f"{stem}.html",
                                     folder / "feedback" / f"{stem}.pdf") if p.is_file())
    return GradedResult(result.submission, result.student, result.name, str(result.status),
                        result.score, result.points, result.message, feedback)


def _points(graded: Sequence[GradedResult]) -> float:
    """Points possible: what the results say (a failed row says 0), else the catalog's."""
    totals = sorted({r.points for r in graded if r.points > 0})
    if len(totals) > 1:
        raise ValueError("the results disagree on the points possible ("
                         + ", ".join(number_text(t) for t in totals) + "): they were graded "
                         "with different exercises; run `adaptive-audit grade` again.")
    if totals:
        return totals[0]
    from adaptive_audit.exercises import problems

    return float(sum(p.points for p in problems()))


def collect_rows(graded: Sequence[GradedResult], roster: Sequence[Student] = ()
                 ) -> tuple[tuple[ExportRow, ...], tuple[str, ...], float]:
    """One row per student: the roster's (in its order), or the gradebook's.

    With a roster, a student with no result gets 0 and ``no-submission``, and results of
    students not on it are returned apart (``left_out``). A student with two
    submissions has the gradebook's ``duplicate`` rows, which score nothing.

    Returns
    -------
    rows, left_out, points : tuple of ExportRow, tuple of str, float
    """
    points = _points(graded)
    by_student: dict[str, list[GradedResult]] = {}
    for result in graded:
        by_student.setdefault(result.student, []).append(result)

    def row(student: Student, results: Sequence[GradedResult]) -> ExportRow:
        submitted = [r for r in results if r.submission]
        if not submitted:
            return ExportRow(student, 0.0, points, "no-submission", "nothing submitted")
        if len(submitted) == 1:
            r = submitted[0]
            return ExportRow(student, r.score, points, r.status, r.message, r.feedback)
        names = ", ".join(r.submission for r in submitted)
        return ExportRow(student, 0.0, points, "duplicate",
                         f"{len(submitted)} submissions for one student ({names}); none "
                         "is graded until one is removed")

    if roster:
        known = {s.id for s in roster}
        rows = tuple(row(s, by_student.get(s.id, [])) for s in roster)
        left_out = tuple(s for s in by_student
                         if s not in known and any(r.submission for r in by_student[s]))
        return rows, left_out, points
    rows = tuple(row(Student(sid, results[0].name), results)
                 for sid, results in by_student.items())
    return rows, (), points


def require_identifier(rows: Sequence[ExportRow], column: str, purpose: str,
             roster_columns: set[str] | None = None) -> None:
    """Stop at the first student without ``column``, naming them and the column; and at
    an identifier two students share (one would get the other's grade or feedback) or
    one a spreadsheet would run as a formula (written as it is, since the LMS matches
    it exactly: a defusing ``'`` would make it no one's)."""
    missing = [r.student for r in rows if not getattr(r.student, column)]
    if not missing:
        seen: dict[str, Student] = {}
        for r in rows:
            value = getattr(r.student, column)
            who = f"student {r.student.id!r}" + (f" ({r.student.name})" if r.student.name
                                                 else "")
            if value[:1] in ("=", "+", "-", "@"):
                raise ValueError(f"{who}: `{column}` {value!r} starts with {value[0]!r}, "
                                 "which a spreadsheet runs as a formula; an LMS identifier "
                                 "may not: fix it on the roster.")
            key = value.casefold() if column == "email" else value
            if key in seen:
                raise ValueError(f"students {seen[key].id!r} and {r.student.id!r} have the "
                                 f"same `{column}` {value!r} on the roster: each needs its "
                                 "own, or one gets the other's grade or feedback.")
            seen[key] = r.student
        return
    first = missing[0]
    who = f"student {first.id!r}" + (f" ({first.name})" if first.name else "")
    if roster_columns is not None and column not in roster_columns:
        raise ValueError(f"{who} has no `{column}`: the roster has no `{column}` column; "
                         f"{_NEEDS[purpose, column]}: add the column to the roster's header "
                         "row.")
    others = f" (nor do {len(missing) - 1} other students)" if len(missing) > 1 else ""
    raise ValueError(f"{who} has no `{column}` on the roster{others}; "
                     f"{_NEEDS[purpose, column]}: fill it in.")


