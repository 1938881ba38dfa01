"""The class roster and each student's problem variant.

A student's parameters are drawn from the ranges each problem declares sound, by a
hash of the student id: the same id always gets the same numbers, different ids get
different ones, and no random state is shared between students.
"""

from __future__ import annotations

import csv
import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

from adaptive_audit.exercises import problems
from adaptive_audit.export import read_input_text

__all__ = ["Student", "read_roster", "roster_columns", "variant_parameters", "STUDENT_ID",
           "LMS_COLUMNS"]

#: What a student id may look like (it names files and folders).
STUDENT_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")

#: Longest student name a roster may give.
MAX_NAME = 200


#: Optional roster columns, read by their header, that carry a student's identifiers in
#: the course's LMS (see :mod:`~adaptive_audit.grading.lms`): the e-mail address, the
#: student-information-system id (Canvas's SIS User ID, Moodle's ID number), the section,
#: and Moodle's participant number of the assignment (its feedback-zip upload needs it).
LMS_COLUMNS = ("email", "sis_id", "section", "participant_id")

#: Longest value of an LMS column (an e-mail address is at most 254 characters).
MAX_FIELD = 254


@dataclass(frozen=True)
class Student:
    """One roster row; an LMS identifier the roster does not give is ``""``."""

    id: str
    name: str
    email: str = ""
    sis_id: str = ""
    section: str = ""
    participant_id: str = ""


def read_roster(path: str | Path) -> tuple[Student, ...]:
    """Read ``student_id,name`` rows (a header row is optional).

    The first column is the student id and the second the name, with or without a
    header. A header row (its first cell ``student_id``, ``id`` or ``student``) may also
    name any of :data:`LMS_COLUMNS` (``email``, ``sis_id``, ``section``,
    ``participant_id``), in any order after the first; other columns are ignored.

    Raises
    ------
    ValueError
        For a missing file, a bad id (naming the row), a duplicate id, an LMS value that
        is not printable text of at most 254 characters, or no rows.
    """
    source = Path(path)
    text = read_input_text(source, "roster file", encoding="utf-8-sig")
    students: list[Student] = []
    seen: set[str] = set()
    columns: dict[str, int] = {}
    rows = csv.reader(text.splitlines())
    number = 0
    while True:
        number += 1
        try:
            row = next(rows)
        except StopIteration:
            break
        except csv.Error as error:
            raise ValueError(f"{source}, row {number}: not a CSV row ({error}).") from None
        if not row or not any(cell.strip() for cell in row):
            continue
        if number == 1 and row[0].strip().lower() in ("student_id", "id", "student"):
            header = [cell.strip().lower() for cell in row]
            columns = {c: header.index(c) for c in LMS_COLUMNS if c in header}
            continue
        student_id = row[0].strip()
        name = row[1].strip() if len(row) > 1 else ""
        if len(name) > MAX_NAME or not name.isprintable():
            raise ValueError(f"{source}, row {number}: the name must be printable text of at "
                             f"most {MAX_NAME} characters.")
        if not STUDENT_ID.match(student_id):
            raise ValueError(f"{source}, row {number}: student id {student_id!r} is not "
                             "allowed; use letters, digits, '_', '.', '-' (at most 64).")
        if student_id in seen:
            raise ValueError(f"{source}, row {number}: student id {student_id!r} appears "
                             "twice.")
        seen.add(student_id)
        extra = {}
        for column, index in columns.items():
            value = row[index].strip() if len(row) > index else ""
            if len(value) > MAX_FIELD or not value.isprintable():
                raise ValueError(f"{source}, row {number}: `{column}` must be printable text "
                                 f"of at most {MAX_FIELD} characters.")
            extra[column] = value
        students.append(Student(student_id, name, **extra))
    if not students:
        raise ValueError(f"{source}: the roster has no students.")
    return tuple(students)


def roster_columns(path: str | Path) -> frozenset[str]:
    """The :data:`LMS_COLUMNS` the roster's header row names (none without a header).

    Raises
    ------
    ValueError
        For a file that cannot be read, as :func:`read_roster`.
    """
    source = Path(path)
    text = read_input_text(source, "roster file", encoding="utf-8-sig")
    try:
        first = next(csv.reader(text.splitlines()[:1]), [])
    except csv.Error as error:
        raise ValueError(f"{source}, row 1: not a CSV row ({error}).") from None
    if not first or first[0].strip().lower() not in ("student_id", "id", "student"):
        return frozenset()
    return frozenset(c.strip().lower() for c in first) & frozenset(LMS_COLUMNS)


def _unit(student_id: str, problem: int, name: str) -> float:
    digest = hashlib.sha256(f"adaptive-audit/{student_id}/{problem}/{name}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2**64


def variant_parameters(student_id: str | None) -> dict[int, dict[str, float]]:
    """Problem number to parameters for ``student_id`` (``None``: the lesson's values).

    Each value is drawn uniformly from its problem's declared range and rounded to
    three significant digits, so the numbers read well in the notebook.
    """
    variant: dict[int, dict[str, float]] = {}
    if student_id is None:
        return variant
    for item in problems(hidden=False):
        chosen = {}
        for name, (low, high) in item.ranges.items():
            value = low + (high - low) * _unit(student_id, item.number, name)
            chosen[name] = float(f"{value:.3g}")
        if chosen:
            variant[item.number] = chosen
    return variant
