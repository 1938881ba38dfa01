"""Feedback bundles: one zip per student, named for the LMS's bulk upload.

See :mod:`~adaptive_audit.grading.lms` (its docstring's "Feedback bundles") for the
names and their sources.
"""

from __future__ import annotations

import re
import time
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from adaptive_audit.export import write_atomically
from adaptive_audit.grading.graded import FORMATS, ExportRow, require_identifier

__all__ = ["write_bundles", "bundle_plan", "write_plan"]

#: A bundle's file name (no path, no leading dot) and Moodle's participant number.
_SAFE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.@+-]{0,99}$")
_PARTICIPANT = re.compile(r"^[0-9]{1,18}$")
#: Characters Moodle's ``clean_filename`` and common file systems refuse.
_UNSAFE = re.compile(r'[\\/:*?"<>|\x00-\x1f]')


def _moodle_folder(row: ExportRow) -> str:
    name = " ".join(_UNSAFE.sub(" ", row.student.name.replace("_", " ")).split())
    # Moodle matches the participant number only: a long name is cut (file names are
    # at most 255 bytes), at a character boundary
    name = name.encode("utf-8")[:120].decode("utf-8", "ignore").strip()
    return f"{name or row.student.id}_{row.student.participant_id}_assignsubmission_file_"


def bundle_plan(rows: Sequence[ExportRow], format: str,
                 roster_columns: set[str] | None = None
                 ) -> list[tuple[str, str, ExportRow]]:
    """(zip name, folder inside it, row) for every student with feedback; checked."""
    with_feedback = [r for r in rows if r.feedback]
    if format == "moodle":
        require_identifier(with_feedback, "participant_id", "bundles", roster_columns)
        for r in with_feedback:
            if not _PARTICIPANT.match(r.student.participant_id):
                raise ValueError(f"student {r.student.id!r} ({r.student.name}): "
                                 f"`participant_id` {r.student.participant_id!r} is not "
                                 "Moodle's participant number (digits only).")
        plan = [(f"{_moodle_folder(r)}.zip", _moodle_folder(r), r) for r in with_feedback]
    elif format == "canvas":
        require_identifier(with_feedback, "sis_id", "bundles", roster_columns)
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


def write_plan(plan: Sequence[tuple[str, str, ExportRow]], folder: Path, format: str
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
    return write_plan(bundle_plan(rows, format), Path(folder), format)
