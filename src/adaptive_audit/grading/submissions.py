"""The submissions directory: what each entry holds, read once and safely.

An entry is ``NAME.ipynb`` or a folder ``NAME/`` of notebooks, ``NAME`` being the
student id.  Files are opened without following symbolic links, checked for size and
for being notebooks nbformat can read, and hashed, so that the batch
(:mod:`~adaptive_audit.grading.grader`) knows before running anything which entries
can be graded, and why the others cannot.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path

import nbformat

from adaptive_audit.grading.roster import STUDENT_ID

__all__ = ["Submission", "discover", "read_notebook_bytes", "printable_name",
           "MAX_NOTEBOOK_BYTES", "MAX_FOLDER_ENTRIES"]

#: Largest notebook file read [bytes], and most entries in a submission folder.
MAX_NOTEBOOK_BYTES = 50_000_000
MAX_FOLDER_ENTRIES = 200


@dataclass(frozen=True)
class Submission:
    """One entry of the submissions directory.

    ``name`` is the entry's name as printable text (undecodable bytes escaped),
    ``file`` the safe name its result and feedback files take, ``digest`` the
    SHA-256 of its notebooks as read.  ``problem`` is set when the entry cannot be
    graded as it is (``duplicate``, ``empty``, ``invalid-notebook``,
    ``invalid-submission``), with ``message`` saying why.
    """

    name: str
    student: str
    path: Path
    notebooks: tuple[Path, ...]
    problem: str | None = None
    message: str = ""
    file: str = ""
    digest: str = ""




def printable_name(name: str) -> str:
    """``name`` with undecodable bytes and control characters escaped, at most 120."""
    text = name.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")
    text = "".join(c if c.isprintable() else f"\\x{ord(c):02x}" for c in text)
    return text if len(text) <= 120 else text[:100] + "..." + text[-17:]


_SAFE_FILE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,99}$")


def _file_name(name: str) -> str:
    """A file name for an entry's outputs: its own where that is safe, else a hash."""
    if _SAFE_FILE.match(name):
        return name
    raw = name.encode("utf-8", "surrogateescape")
    return "entry-" + hashlib.sha256(raw).hexdigest()[:16]


def read_notebook_bytes(path: Path) -> bytes:
    """The bytes of a regular file, opened without following a symbolic link.

    Raises
    ------
    OSError
        If ``path`` is a link, not a regular file, or larger than
        :data:`MAX_NOTEBOOK_BYTES`.
    """
    descriptor = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    with os.fdopen(descriptor, "rb") as stream:
        info = os.fstat(stream.fileno())
        if not stat.S_ISREG(info.st_mode):
            raise OSError(f"{printable_name(path.name)} is not a regular file")
        if info.st_size > MAX_NOTEBOOK_BYTES:
            raise OSError(f"{printable_name(path.name)}: {info.st_size / 1e6:.0f} MB, larger than "
                          f"the {MAX_NOTEBOOK_BYTES / 1e6:.0f} MB allowed")
        return stream.read(MAX_NOTEBOOK_BYTES + 1)


def _validate(raw: bytes, name: str) -> str | None:
    """Why ``raw`` is not a notebook the grader can run, or ``None``."""
    try:
        data = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as error:
        return f"{name}: not JSON ({str(error)[:120]})"
    if not isinstance(data, dict) or ("cells" not in data and "worksheets" not in data):
        return f"{name}: JSON, but not a notebook (no cells)"
    version = data.get("nbformat")
    if version not in (3, 4):
        return f"{name}: nbformat {repr(version)[:20]} cannot be read; allowed: 3 or 4"
    try:
        notebook = nbformat.reads(raw.decode("utf-8"), as_version=4)
        nbformat.validate(notebook)
    except RecursionError:
        return f"{name}: not a valid notebook (nested too deeply)"
    except Exception as error:  # nbformat raises several kinds
        return f"{name}: not a valid notebook ({str(error).splitlines()[0][:200]})"
    return None


def _links_in(folder: Path) -> tuple[list[Path], str | None]:
    """The notebooks below ``folder``, or why the folder cannot be graded.

    Nothing is followed: a symbolic link anywhere, or anything but folders and
    regular files, makes the folder invalid.
    """
    notebooks: list[Path] = []
    count = 0
    for top, folders, files in os.walk(folder, followlinks=False):
        for name in sorted(folders + files):
            count += 1
            path = Path(top, name)
            info = path.lstat()
            shown = printable_name(str(path.relative_to(folder)))
            if stat.S_ISLNK(info.st_mode):
                return [], f"{shown} is a symbolic link; submit the file itself"
            if not (stat.S_ISDIR(info.st_mode) or stat.S_ISREG(info.st_mode)):
                return [], f"{shown} is not a regular file"
            if stat.S_ISREG(info.st_mode) and name.endswith(".ipynb") and \
                    ".ipynb_checkpoints" not in path.relative_to(folder).parts:
                notebooks.append(path)
        if count > MAX_FOLDER_ENTRIES:
            return [], f"more than {MAX_FOLDER_ENTRIES} files and folders"
    return sorted(notebooks), None


def discover(directory: str | Path) -> list[Submission]:
    """The submissions in ``directory``, sorted by name; each entry read once, safely.

    Raises
    ------
    ValueError
        If ``directory`` does not exist, is not a directory, or holds no submission.
    """
    folder = Path(directory)
    if not folder.is_dir():
        raise ValueError(f"{folder}: not a directory of submissions.")
    entries: list[Submission] = []
    for entry in sorted(folder.iterdir()):
        if entry.name.startswith("."):
            continue
        name, info = printable_name(entry.name), entry.lstat()
        base = {"name": name, "path": entry, "file": _file_name(entry.name)}
        if stat.S_ISLNK(info.st_mode):
            if entry.suffix == ".ipynb" or entry.is_dir():
                entries.append(Submission(student=printable_name(entry.stem), notebooks=(),
                                          problem="invalid-submission",
                                          message=f"{name} is a symbolic link; submit the "
                                          "file itself", **base))
            continue
        if stat.S_ISREG(info.st_mode) and entry.suffix == ".ipynb":
            student, notebooks, why = entry.stem, [entry], None
        elif stat.S_ISDIR(info.st_mode):
            student = entry.name
            notebooks, why = _links_in(entry)
        else:
            continue
        if why is not None:
            entries.append(Submission(student=printable_name(student), notebooks=(),
                                      problem="invalid-submission", message=why, **base))
            continue
        if not STUDENT_ID.match(student):
            entries.append(Submission(student=printable_name(student), notebooks=tuple(notebooks),
                                      problem="invalid-notebook",
                                      message=f"{name!r} is not a student id", **base))
            continue
        if not notebooks:
            entries.append(Submission(student=student, notebooks=(), problem="empty",
                                      message=f"{name}/ holds no notebook", **base))
            continue
        digest, problems = hashlib.sha256(), []
        for notebook in notebooks:
            shown = printable_name(str(notebook.relative_to(folder)))
            try:
                raw = read_notebook_bytes(notebook)
            except OSError as error:
                problems.append(f"{shown}: cannot be read ({error.strerror or error})")
                continue
            digest.update(shown.encode() + b"\0" + hashlib.sha256(raw).digest())
            problem = _validate(raw, shown)
            if problem:
                problems.append(problem)
        entries.append(Submission(student=student, notebooks=tuple(notebooks),
                                  problem="invalid-notebook" if problems else None,
                                  message="; ".join(problems)[:1000],
                                  digest=digest.hexdigest(), **base))
    if not entries:
        raise ValueError(f"{folder}: no submissions (expected NAME.ipynb files or NAME/ "
                         "folders of notebooks).")
    counts: dict[str, int] = {}
    for entry in entries:
        counts[entry.student] = counts.get(entry.student, 0) + 1
    files: dict[str, int] = {}
    result = []
    for entry in entries:
        if counts[entry.student] > 1 and entry.problem is None:
            others = [e.name for e in entries if e.student == entry.student and e is not entry]
            entry = dataclasses.replace(entry, problem="duplicate", message=(
                f"student {entry.student} also submitted {', '.join(others)}; not graded "
                "until one is removed"))
        files[entry.file] = files.get(entry.file, 0) + 1
        if files[entry.file] > 1:  # two names mapping to one file name: keep both
            entry = dataclasses.replace(entry, file=f"{entry.file}-{files[entry.file]}")
        result.append(entry)
    return result

