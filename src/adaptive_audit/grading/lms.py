"""Grades into the course's LMS: Canvas and Moodle import files, and feedback bundles.

:func:`export_grades` reads what ``adaptive-audit grade SUBS --out GRADED_DIR`` wrote
(``gradebook.csv`` says which submissions the last run had; ``results/FILE.json`` holds
each one's record; ``feedback/FILE.html`` and ``.pdf`` its feedback) and writes one
import file, without grading anything again and without touching ``GRADED_DIR``.
Every roster student gets a row; one with no submission gets 0 and the status
``no-submission``, as in the gradebook.

The layouts, and where they are documented
------------------------------------------
Canvas, gradebook import (Instructure, "How do I import grades in the Gradebook?",
https://community.canvaslms.com/t5/Instructor-Guide/How-do-I-import-grades-in-the-Gradebook/ta-p/807;
and Canvas's importer ``gradebook_importer.rb`` in instructure/canvas-lms, whose header
checks this layout passes; its test fixtures, e.g. ``basic_course_with_sis_login_id.csv``
(``Student, ID, SIS Login ID, Section``), show the columns it tolerates leaving out):
the header ``Student, ID, SIS User ID, SIS Login ID, Section``
and then one column per assignment, named ``Assignment Name (ID)`` where the assignment
exists (without the ``(ID)``, Canvas matches the name or creates an assignment), then a
second row ``Points Possible`` with the points under each assignment. Canvas finds the
student by ``ID`` (its internal user id, which the roster does not know, so it stays
empty), then by ``SIS User ID``: so **every student needs** ``sis_id``. The ``Section``
column must be present, but Canvas does not identify students by it and accepts it
empty (reported from tests of the import in PrairieLearn/PrairieLearn#4547); it holds
the roster's ``section`` where there is one, and is not required.

Moodle, grade import from a CSV file (``grade/import/csv``, ``gradeimport_csv_load_data``
in moodle/moodle): at import the teacher maps one column ("Map from") to a user field
("Map to": ``useremail`` or ``useridnumber``), the grade column to the assignment's
grade item and the feedback column to "Feedback for" that item. A row whose user field
is empty or unknown aborts the whole import, so **every student needs** the chosen
identifier: ``email`` (``moodle_id="email"``) or ``sis_id`` (``moodle_id="idnumber"``,
Moodle's ID number). Columns: the identifier (``Email address`` or ``ID number``, as
Moodle's own export names them), ``Full name`` (for the reader; map it to "Ignore"),
the grade, and the feedback text.

Plain CSV: ``student_id, name, score, points, status, message``.

Feedback bundles
----------------
:func:`write_bundles` writes one zip per student who has feedback, holding their
``feedback_<id>.html`` and ``.pdf``:

* Moodle's "Upload multiple feedback files in a zip" (``assignfeedback_file``,
  ``importziplib.php``) splits each folder name at ``_`` into *full name*, *participant
  id*, *plugin type* and *plugin name*, and attaches the files inside to the participant
  with that number: the folder is ``Full Name_<participant_id>_assignsubmission_file_``,
  as Moodle's "Download all submissions" names it. The participant id is Moodle's number
  for the student *in this assignment* (shown in that download and in the grading
  worksheet as "Participant N"), not the user id or ID number, so the roster carries it
  as ``participant_id``. ``_`` in a name becomes a space (it would shift the fields, and
  Moodle's download does the same). Besides ``<folder>.zip`` per student,
  ``moodle_feedback.zip`` holds every folder, for one upload.
* Canvas's bulk "Re-upload submissions" (``Assignment#generate_comments_from_files``
  in instructure/canvas-lms) only takes files whose names carry the Canvas user id *and*
  the id of an attachment of that student's own submission; it ignores any other file,
  so new feedback cannot go through it. Each bundle is named ``<sis_id>.zip``, the key
  the Submissions API takes (``.../submissions/sis_user_id:<sis_id>/comments/files``)
  and the id a teacher finds in SpeedGrader.
* Plain CSV: ``<student_id>.zip``.

Example
-------
>>> export = export_grades("graded", "canvas.csv", "canvas",
...                        roster=read_roster("roster.csv"))  # doctest: +SKIP
>>> export.points, len(export.rows)  # doctest: +SKIP
(44.0, 31)
"""

from __future__ import annotations

import csv
import io
import json
import re
import time
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from adaptive_audit.export import write_atomically, write_text_atomically
from adaptive_audit.grading.records import RESULT_FORMAT, GradeRecord, spreadsheet_text
from adaptive_audit.grading.roster import Student

__all__ = ["FORMATS", "MOODLE_IDS", "CANVAS_COLUMNS", "PLAIN_COLUMNS", "GradedResult",
           "ExportRow", "GradeExport", "read_graded", "collect_rows", "export_grades",
           "write_bundles", "canvas_table", "moodle_table", "plain_table"]

#: What ``export --format`` accepts.
FORMATS = ("canvas", "moodle", "csv")

#: Moodle's user field to match on, and the roster column that holds it.
MOODLE_IDS = {"email": "email", "idnumber": "sis_id"}

#: Canvas's fixed leading columns (the assignment's column follows).
CANVAS_COLUMNS = ("Student", "ID", "SIS User ID", "SIS Login ID", "Section")

#: Columns of the plain CSV.
PLAIN_COLUMNS = ("student_id", "name", "score", "points", "status", "message")

#: The assignment's name in Canvas and Moodle, unless one is given.
DEFAULT_ASSIGNMENT = "Chapter 18 Lesson 5 exercises"

#: Moodle's name of the column holding each user field.
_MOODLE_HEADERS = {"email": "Email address", "idnumber": "ID number"}

#: What the LMSs need each column for, for the error messages.
_NEEDS = {("canvas", "sis_id"): "Canvas finds students by SIS User ID",
          ("moodle", "email"): "Moodle matches --moodle-id email on the e-mail address",
          ("moodle", "sis_id"): "Moodle matches --moodle-id idnumber on the ID number",
          ("bundles", "participant_id"): "Moodle's feedback zip names each folder by the "
                                         "assignment's participant number",
          ("bundles", "sis_id"): "each Canvas bundle is named by the SIS User ID"}

#: A bundle's file name (no path, no leading dot) and Moodle's participant number.
_SAFE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.@+-]{0,99}$")
_PARTICIPANT = re.compile(r"^[0-9]{1,18}$")
#: Characters Moodle's ``clean_filename`` and common file systems refuse.
_UNSAFE = re.compile(r'[\\/:*?"<>|\x00-\x1f]')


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


@dataclass(frozen=True)
class GradeExport:
    """What :func:`export_grades` wrote.

    Attributes
    ----------
    path : Path
        The import file.
    format : str
        One of :data:`FORMATS`.
    rows : tuple of ExportRow
        One per student, in roster order (gradebook order without a roster).
    points : float
        Points possible, as the grader counted them.
    left_out : tuple of str
        Students with a result who are not on the roster (an LMS file cannot name them).
    bundles : tuple of Path
        Feedback zips written (empty without ``bundles``).
    """

    path: Path
    format: str
    rows: tuple[ExportRow, ...]
    points: float
    left_out: tuple[str, ...] = ()
    bundles: tuple[Path, ...] = ()


def _number(value: float) -> str:
    return f"{value:.10g}"


def _cell(value: str) -> str:
    return spreadsheet_text(value)


def _table(rows: Sequence[Sequence[str]]) -> str:
    """RFC 4180 CSV (CRLF line ends), every text cell defused for spreadsheets."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    for row in rows:
        writer.writerow([_cell(str(c)) for c in row])
    return buffer.getvalue()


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
                         + ", ".join(_number(t) for t in totals) + "): they were graded "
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


def _require(rows: Sequence[ExportRow], column: str, purpose: str,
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


def canvas_table(rows: Sequence[ExportRow], points: float, assignment: str,
                 assignment_id: str = "") -> list[list[str]]:
    """Canvas's gradebook-import rows: the header, ``Points Possible``, one per student.

    Raises
    ------
    ValueError
        If a student has no ``sis_id``.
    """
    _require(rows, "sis_id", "canvas")
    column = f"{assignment} ({assignment_id})" if assignment_id else assignment
    table = [[*CANVAS_COLUMNS, column], ["Points Possible", "", "", "", "", _number(points)]]
    table += [[r.student.name, "", r.student.sis_id, "", r.student.section, _number(r.score)]
              for r in rows]
    return table


def moodle_table(rows: Sequence[ExportRow], assignment: str, moodle_id: str = "email"
                 ) -> list[list[str]]:
    """Moodle's grade-import rows: identifier, full name, grade, feedback.

    Raises
    ------
    ValueError
        If ``moodle_id`` is not ``email`` or ``idnumber``, or a student lacks it.
    """
    if moodle_id not in MOODLE_IDS:
        raise ValueError(f"--moodle-id {moodle_id!r}: must be one of "
                         f"{', '.join(MOODLE_IDS)}.")
    column = MOODLE_IDS[moodle_id]
    _require(rows, column, "moodle")
    table = [[_MOODLE_HEADERS[moodle_id], "Full name", assignment,
              f"{assignment} (feedback)"]]
    for r in rows:
        feedback = f"{_number(r.score)}/{_number(r.points)} points ({r.status})"
        table.append([getattr(r.student, column), r.student.name, _number(r.score),
                      feedback + (f": {r.message}" if r.message else "")])
    return table


def plain_table(rows: Sequence[ExportRow]) -> list[list[str]]:
    """The plain CSV's rows: :data:`PLAIN_COLUMNS`, one per student."""
    return [list(PLAIN_COLUMNS)] + [[r.student.id, r.student.name, _number(r.score),
                                     _number(r.points), r.status, r.message] for r in rows]


def _inside(path: Path, folder: Path) -> bool:
    target, root = path.resolve(), folder.resolve()
    return target == root or target.is_relative_to(root)


def export_grades(graded_dir: str | Path, out: str | Path, format: str, *,
                  roster: Sequence[Student] = (), roster_columns: set[str] | None = None,
                  assignment: str = DEFAULT_ASSIGNMENT, assignment_id: str = "",
                  moodle_id: str = "email", bundles: str | Path | None = None
                  ) -> GradeExport:
    """Write the LMS import file ``out`` (and the feedback bundles) from ``graded_dir``.

    Parameters
    ----------
    graded_dir : str or Path
        The ``--out`` folder of ``adaptive-audit grade``; only read.
    out : str or Path
        The file to write (replaced in one rename); not inside ``graded_dir``.
    format : str
        ``canvas``, ``moodle`` or ``csv`` (:data:`FORMATS`).
    roster : sequence of Student
        The class; required for ``canvas`` and ``moodle`` (it holds the identifiers).
    roster_columns : set of str, optional
        The LMS columns the roster file has, so an error can say a column is absent.
    assignment, assignment_id : str
        The assignment's name (its column's header) and, for Canvas, its id.
    moodle_id : str
        ``email`` or ``idnumber`` (:data:`MOODLE_IDS`): Moodle's user field to match.
    bundles : str or Path, optional
        Folder for the per-student feedback zips (:func:`write_bundles`).

    Returns
    -------
    GradeExport

    Raises
    ------
    ValueError
        For a bad argument, a ``graded_dir`` that is not a grader's output, or a student
        without an identifier the format needs (naming the student and the column).
        Nothing is written then.
    """
    if format not in FORMATS:
        raise ValueError(f"--format {format!r}: must be one of {', '.join(FORMATS)}.")
    if format != "csv" and not roster:
        column = "sis_id" if format == "canvas" else "email or sis_id"
        raise ValueError(f"--format {format} needs --roster: the roster holds each student's "
                         f"{column}.")
    name = assignment.strip()
    if not name or len(name) > 200 or not name.isprintable():
        raise ValueError(f"--assignment {assignment!r}: must be printable text of 1 to 200 "
                         "characters.")
    if assignment_id and (format != "canvas" or not assignment_id.isdigit()):
        raise ValueError(f"--assignment-id {assignment_id!r}: must be Canvas's number of the "
                         "assignment (digits), with --format canvas.")
    target = Path(out)
    for path, option in ((target, "--out"), (None if bundles is None else Path(bundles),
                                             "--bundles")):
        if path is not None and Path(graded_dir).is_dir() and _inside(path, Path(graded_dir)):
            raise ValueError(f"{option} {path}: must not lie inside GRADED_DIR "
                             f"{graded_dir} (its files are the grader's).")
    graded = read_graded(graded_dir)
    rows, left_out, points = collect_rows(graded, roster)
    if roster_columns is not None:
        needed = {"canvas": "sis_id", "moodle": MOODLE_IDS.get(moodle_id, "")}.get(format)
        if needed:
            _require(rows, needed, format, roster_columns)
    if format == "canvas":
        table = canvas_table(rows, points, name, assignment_id)
    elif format == "moodle":
        table = moodle_table(rows, name, moodle_id)
    else:
        table = plain_table(rows)
    plan = _bundle_plan(rows, format, roster_columns) if bundles is not None else None
    write_text_atomically(target, _table(table))
    written: tuple[Path, ...] = ()
    if plan is not None and bundles is not None:
        written = _write_plan(plan, Path(bundles), format)
    return GradeExport(target, format, rows, points, left_out, written)


def _moodle_folder(row: ExportRow) -> str:
    name = " ".join(_UNSAFE.sub(" ", row.student.name.replace("_", " ")).split())
    # Moodle matches the participant number only: a long name is cut (file names are
    # at most 255 bytes), at a character boundary
    name = name.encode("utf-8")[:120].decode("utf-8", "ignore").strip()
    return f"{name or row.student.id}_{row.student.participant_id}_assignsubmission_file_"


def _bundle_plan(rows: Sequence[ExportRow], format: str,
                 roster_columns: set[str] | None = None
                 ) -> list[tuple[str, str, ExportRow]]:
    """(zip name, folder inside it, row) for every student with feedback; checked."""
    with_feedback = [r for r in rows if r.feedback]
    if format == "moodle":
        _require(with_feedback, "participant_id", "bundles", roster_columns)
        for r in with_feedback:
            if not _PARTICIPANT.match(r.student.participant_id):
                raise ValueError(f"student {r.student.id!r} ({r.student.name}): "
                                 f"`participant_id` {r.student.participant_id!r} is not "
                                 "Moodle's participant number (digits only).")
        plan = [(f"{_moodle_folder(r)}.zip", _moodle_folder(r), r) for r in with_feedback]
    elif format == "canvas":
        _require(with_feedback, "sis_id", "bundles", roster_columns)
        for r in with_feedback:
            if not _SAFE_NAME.match(r.student.sis_id):
                raise ValueError(f"student {r.student.id!r} ({r.student.name}): `sis_id` "
                                 f"{r.student.sis_id!r} cannot name a bundle; use letters, "
                                 "digits, '_', '.', '@', '+', '-' (at most 100).")
        plan = [(f"{r.student.sis_id}.zip", "", r) for r in with_feedback]
    else:
        for r in with_feedback:
            if not _SAFE_NAME.match(r.student.id):
                raise ValueError(f"student id {r.student.id!r} cannot name a bundle; use "
                                 "letters, digits, '_', '.', '-' (at most 100).")
        plan = [(f"{r.student.id}.zip", "", r) for r in with_feedback]
    seen: dict[str, str] = {}
    for zip_name, _, r in plan:
        if zip_name.lower() in seen:
            raise ValueError(f"students {seen[zip_name.lower()]!r} and {r.student.id!r} "
                             f"would share the bundle {zip_name!r}; their identifiers on "
                             "the roster must differ.")
        seen[zip_name.lower()] = r.student.id
    return plan


def _entries(folder: str, row: ExportRow) -> list[tuple[str, Path]]:
    prefix = f"{folder}/" if folder else ""
    return [(f"{prefix}feedback_{row.student.id}{path.suffix}", path) for path in row.feedback]


def _zip(entries: Sequence[tuple[str, Path]]) -> Any:
    def emit(stream: Any) -> None:
        with zipfile.ZipFile(stream, "w", zipfile.ZIP_DEFLATED) as archive:
            for name, path in entries:
                stamp = time.localtime(max(path.stat().st_mtime, 315532800))[:6]
                info = zipfile.ZipInfo(name, date_time=stamp)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                archive.writestr(info, path.read_bytes())
    return emit


def _write_plan(plan: Sequence[tuple[str, str, ExportRow]], folder: Path, format: str
                ) -> tuple[Path, ...]:
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for zip_name, inner, row in plan:
        written.append(write_atomically(folder / zip_name, _zip(_entries(inner, row)),
                                        binary=True))
    if format == "moodle" and plan:
        every = [e for _, inner, row in plan for e in _entries(inner, row)]
        written.append(write_atomically(folder / "moodle_feedback.zip", _zip(every),
                                        binary=True))
    return tuple(written)


def write_bundles(rows: Sequence[ExportRow], folder: str | Path, format: str
                  ) -> tuple[Path, ...]:
    """Write one feedback zip per student with feedback into ``folder``.

    Each zip holds ``feedback_<student id>.html`` and ``.pdf`` (those that exist), in
    the folder Moodle's zip upload reads for ``moodle``; see the module's docstring for
    the names and their sources. For ``moodle`` also ``moodle_feedback.zip`` with every
    student's folder. Each zip is written to a temporary file beside it and renamed.

    Raises
    ------
    ValueError
        If a student lacks the identifier the bundle is named by (``participant_id``
        for Moodle, ``sis_id`` for Canvas), or two bundles would share a name.
    """
    if format not in FORMATS:
        raise ValueError(f"--format {format!r}: must be one of {', '.join(FORMATS)}.")
    return _write_plan(_bundle_plan(rows, format), Path(folder), format)
