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
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from adaptive_audit.export import write_text_atomically
from adaptive_audit.grading.bundles import bundle_plan, write_bundles, write_plan
from adaptive_audit.grading.graded import (
    FORMATS,
    MOODLE_IDS,
    ExportRow,
    GradedResult,
    collect_rows,
    number_text,
    read_graded,
    require_identifier,
)
from adaptive_audit.grading.records import spreadsheet_text
from adaptive_audit.grading.roster import Student

__all__ = ["FORMATS", "MOODLE_IDS", "CANVAS_COLUMNS", "PLAIN_COLUMNS", "GradedResult",
           "ExportRow", "GradeExport", "read_graded", "collect_rows", "export_grades",
           "write_bundles", "canvas_table", "moodle_table", "plain_table"]

#: What ``export --format`` accepts.
#: Canvas's fixed leading columns (the assignment's column follows).
CANVAS_COLUMNS = ("Student", "ID", "SIS User ID", "SIS Login ID", "Section")

#: Columns of the plain CSV.
PLAIN_COLUMNS = ("student_id", "name", "score", "points", "status", "message")

#: The assignment's name in Canvas and Moodle, unless one is given.
DEFAULT_ASSIGNMENT = "Chapter 18 Lesson 5 exercises"

#: Moodle's name of the column holding each user field.
_MOODLE_HEADERS = {"email": "Email address", "idnumber": "ID number"}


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




def _table(rows: Sequence[Sequence[str]]) -> str:
    """RFC 4180 CSV (CRLF line ends), every text cell defused for spreadsheets."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    for row in rows:
        writer.writerow([spreadsheet_text(str(c)) for c in row])
    return buffer.getvalue()


def canvas_table(rows: Sequence[ExportRow], points: float, assignment: str,
                 assignment_id: str = "") -> list[list[str]]:
    """Canvas's gradebook-import rows: the header, ``Points Possible``, one per student.

    Raises
    ------
    ValueError
        If a student has no ``sis_id``.
    """
    require_identifier(rows, "sis_id", "canvas")
    column = f"{assignment} ({assignment_id})" if assignment_id else assignment
    table = [[*CANVAS_COLUMNS, column], ["Points Possible", "", "", "", "", number_text(points)]]
    table += [[r.student.name, "", r.student.sis_id, "", r.student.section, number_text(r.score)]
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
    require_identifier(rows, column, "moodle")
    table = [[_MOODLE_HEADERS[moodle_id], "Full name", assignment,
              f"{assignment} (feedback)"]]
    for r in rows:
        feedback = f"{number_text(r.score)}/{number_text(r.points)} points ({r.status})"
        table.append([getattr(r.student, column), r.student.name, number_text(r.score),
                      feedback + (f": {r.message}" if r.message else "")])
    return table


def plain_table(rows: Sequence[ExportRow]) -> list[list[str]]:
    """The plain CSV's rows: :data:`PLAIN_COLUMNS`, one per student."""
    return [list(PLAIN_COLUMNS)] + [[r.student.id, r.student.name, number_text(r.score),
                                     number_text(r.points), r.status, r.message] for r in rows]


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
            require_identifier(rows, needed, format, roster_columns)
    if format == "canvas":
        table = canvas_table(rows, points, name, assignment_id)
    elif format == "moodle":
        table = moodle_table(rows, name, moodle_id)
    else:
        table = plain_table(rows)
    plan = bundle_plan(rows, format, roster_columns) if bundles is not None else None
    write_text_atomically(target, _table(table))
    written: tuple[Path, ...] = ()
    if plan is not None and bundles is not None:
        written = write_plan(plan, Path(bundles), format)
    return GradeExport(target, format, rows, points, left_out, written)


