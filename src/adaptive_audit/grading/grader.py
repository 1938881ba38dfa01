"""Grade a directory of submissions: sandboxed, parallel, resumable, one row each.

For each submission (``NAME.ipynb`` or a folder ``NAME/`` of notebooks; ``NAME`` is the
student id), the grader validates the notebooks, copies them to a scratch directory,
writes the student's variant into the ``parameters`` cell, and runs
:mod:`~adaptive_audit.grading.worker` on each inside the sandbox with a whole-notebook
time limit.  The extracted answers come back as data and are judged here with
:func:`~adaptive_audit.exercises.spec.grade_answers`.  Every result is written to
``OUT/results/NAME.json`` as soon as it is known, with a key made of the submission's
bytes, the checks' source, the variant and the limits; a rerun skips every
submission whose key is unchanged.  The gradebook is rewritten after each result, so
stopping the run at any point loses nothing already graded.  Submitted files are
only read, and never through a symbolic link: a submission that holds one is
``invalid-submission``.  Every submission gets a row, whatever it holds: a failure of
any kind in grading one is recorded with its status, and the batch goes on.  Limits
hold per submission: one wall-clock limit for all its notebooks, and the memory,
process and file limits of :mod:`~adaptive_audit.grading.confine`.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import hashlib
import io
import json
import os
import queue
import re
import resource
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import nbformat

from adaptive_audit.export import write_text_atomically
from adaptive_audit.grading import confine, sandbox, schema
from adaptive_audit.grading.roster import STUDENT_ID, Student, variant_parameters
from adaptive_audit.grading.sandbox import sandbox_available

__all__ = ["GradeSettings", "Submission", "GradeRun", "discover", "grade_submissions",
           "STATUSES", "checks_fingerprint"]

#: Every status a gradebook row can have.
STATUSES = ("graded", "graded-with-errors", "missing-answers", "timeout", "memory",
            "output-limit", "kernel-died", "extraction-failed", "invalid-notebook",
            "invalid-submission", "duplicate", "empty", "grader-error", "no-submission")

#: Version of the result files; bump when their layout changes.
RESULT_FORMAT = 2

#: Largest notebook file read [bytes], and most entries in a submission folder.
MAX_NOTEBOOK_BYTES = 50_000_000
MAX_FOLDER_ENTRIES = 200

#: Address-space limit of the worker (the Jupyter client, outside the sandbox) [MiB].
WORKER_MEMORY_MB = 3072
#: Largest worker log and result file the grader reads [bytes].
MAX_WORKER_FILE = 8_000_000


@dataclass(frozen=True)
class GradeSettings:
    """Limits of one grading run.

    Attributes
    ----------
    jobs : int
        Submissions graded at once.
    timeout : float
        Wall-clock limit of one submission, all its notebooks together [s] (kernel
        starts included).
    cell_timeout : float
        Per-cell time limit [s].
    memory_mb : int
        Memory of one submission's kernel, all its processes together (a cgroup), or
        of each process where no cgroup can be made [MiB].
    processes : int
        Processes and threads one submission's kernel may have at once.
    tmpfs_mb : int
        The kernel's writable space (a tmpfs, counted in its memory) [MiB].
    pdf : bool
        Also write each feedback as PDF.
    reveal : bool
        Show each failed check's expected value in the feedback (after the deadline;
        without it, feedback never contains one).
    """

    jobs: int = field(default_factory=lambda: os.cpu_count() or 1)
    timeout: float = 600.0
    cell_timeout: float = 120.0
    memory_mb: int = 4096
    processes: int = 128
    tmpfs_mb: int = 512
    pdf: bool = True
    reveal: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.jobs, int) or not 1 <= self.jobs <= 256:
            raise ValueError(f"--jobs {self.jobs!r}: must be a whole number from 1 to 256.")
        for name in ("timeout", "cell_timeout"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 < value < 1e6):
                raise ValueError(f"--{name.replace('_', '-')} {value!r}: must be a number of "
                                 "seconds above 0.")
        if not isinstance(self.memory_mb, int) or self.memory_mb < 256:
            raise ValueError(f"--memory {self.memory_mb!r}: must be at least 256 (MiB).")
        if not isinstance(self.processes, int) or self.processes < 16:
            raise ValueError(f"--processes {self.processes!r}: must be at least 16.")
        if not isinstance(self.tmpfs_mb, int) or not 16 <= self.tmpfs_mb <= self.memory_mb:
            raise ValueError(f"--tmpfs {self.tmpfs_mb!r}: must be from 16 MiB to the memory "
                             "limit.")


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


@dataclass(frozen=True)
class GradeRun:
    """What a run produced: one record per submission, and the output paths."""

    records: tuple[dict[str, Any], ...]
    skipped: int
    paths: dict[str, Path]
    sandboxed: bool
    sandbox: str


def checks_fingerprint() -> str:
    """SHA-256 of what judges a submission: the exercises package (declarations, public
    checks, extraction) and the instructor's package (hidden checks)."""
    from adaptive_audit.exercises import instructor_module

    digest = hashlib.sha256()
    folders = [sandbox.package_directory() / "exercises",
               Path(instructor_module("hidden").__file__).parent]
    for folder in folders:
        for path in sorted(folder.glob("*.py")):
            digest.update(f"{folder.name}/{path.name}".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def _printable(name: str) -> str:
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
            raise OSError(f"{_printable(path.name)} is not a regular file")
        if info.st_size > MAX_NOTEBOOK_BYTES:
            raise OSError(f"{_printable(path.name)}: {info.st_size / 1e6:.0f} MB, larger than "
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
            shown = _printable(str(path.relative_to(folder)))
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
        name, info = _printable(entry.name), entry.lstat()
        base = {"name": name, "path": entry, "file": _file_name(entry.name)}
        if stat.S_ISLNK(info.st_mode):
            if entry.suffix == ".ipynb" or entry.is_dir():
                entries.append(Submission(student=_printable(entry.stem), notebooks=(),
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
            entries.append(Submission(student=_printable(student), notebooks=(),
                                      problem="invalid-submission", message=why, **base))
            continue
        if not STUDENT_ID.match(student):
            entries.append(Submission(student=_printable(student), notebooks=tuple(notebooks),
                                      problem="invalid-notebook",
                                      message=f"{name!r} is not a student id", **base))
            continue
        if not notebooks:
            entries.append(Submission(student=student, notebooks=(), problem="empty",
                                      message=f"{name}/ holds no notebook", **base))
            continue
        digest, problems = hashlib.sha256(), []
        for notebook in notebooks:
            shown = _printable(str(notebook.relative_to(folder)))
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


def _key(submission: Submission, variant: dict[int, dict[str, float]], settings: GradeSettings,
         sandboxed: bool, checks: str) -> str:
    digest = hashlib.sha256()
    digest.update(json.dumps({"variant": variant, "checks": checks, "files": submission.digest,
                              "timeout": settings.timeout, "cell": settings.cell_timeout,
                              "memory": settings.memory_mb, "processes": settings.processes,
                              "tmpfs": settings.tmpfs_mb, "sandboxed": sandboxed,
                              "reveal": settings.reveal,
                              "format": RESULT_FORMAT, "problem": submission.problem,
                              "message": submission.message},
                             sort_keys=True).encode())
    return digest.hexdigest()


def _requests(variant: dict[int, dict[str, float]]) -> dict[str, Any]:
    from adaptive_audit.exercises import parameters, problems
    from adaptive_audit.exercises.spec import answer_request

    return {str(p.number): answer_request(p, parameters(p.number, variant), hidden=True)
            for p in problems()}


def _failure(status: str, message: str) -> dict[str, Any]:
    return {"status": status, "message": message, "cell_errors": [], "figures": [],
            "truncated": False, "answers": None}


def _tail(path: Path) -> str:
    """The last line of a file the grader wrote (at most its last 4 kB)."""
    with contextlib.suppress(OSError), open(path, "rb") as stream:
        stream.seek(max(0, os.fstat(stream.fileno()).st_size - 4096))
        lines = stream.read().decode("utf-8", "replace").strip().splitlines()
        return lines[-1][:200] if lines else "no output"
    return "no output"


def _limit_worker() -> None:
    # the soft limit only: the kernel's own limit (set by confine) may be higher
    limit = WORKER_MEMORY_MB * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1]))


@dataclass(frozen=True)
class _Context:
    """What every job of a run shares."""

    settings: GradeSettings
    sandboxed: bool
    stage: Path | None
    scratch: Path
    requests: Any


def _run_notebook(raw: bytes, variant: dict[int, dict[str, float]], context: _Context,
                  slot: int, seconds: float) -> dict[str, Any]:
    """Run one notebook's bytes as a job: worker outside, kernel inside the sandbox."""
    from adaptive_audit.exercises import extraction
    from adaptive_audit.grading.assign import set_parameters

    settings = context.settings
    source = nbformat.reads(raw.decode("utf-8"), as_version=4)
    with contextlib.suppress(ValueError):  # no parameters cell: the notebook's own values
        set_parameters(source, variant)
    job = Path(tempfile.mkdtemp(dir=context.scratch, prefix="job-"))
    runtime = job / "runtime"
    runtime.mkdir()
    runtime.chmod(0o755)  # the kernel's uid reads its connection file here
    cwd = job / "cwd"
    cwd.mkdir()
    nbformat.write(source, job / "submission.ipynb")
    uid = sandbox.KERNEL_UID_BASE + slot if os.geteuid() == 0 and context.sandboxed else None
    limits = confine.Limits(memory_mb=settings.memory_mb, processes=settings.processes,
                            tmpfs_mb=settings.tmpfs_mb, uid=uid)
    cgroup = confine.make_cgroup(f"adaptive-audit-{job.name}", limits)
    request = {"cell_timeout": settings.cell_timeout, "sandboxed": context.sandboxed,
               "extraction": Path(extraction.__file__).read_text("utf-8"),
               "problems": context.requests(variant), "cwd": str(cwd),
               "runtime": str(runtime),
               "limits": dataclasses.asdict(limits), "kernel_uid": uid,
               "cgroup": dataclasses.asdict(cgroup) if cgroup else None,
               "kernel_wrapper": sandbox.kernel_command(
                   [], stage=context.stage, runtime=runtime, slot=slot,
                   tmpfs_mb=settings.tmpfs_mb) if context.sandboxed else []}
    (job / "request.json").write_text(json.dumps(request), encoding="utf-8")
    argv = [sys.executable, "-m", "adaptive_audit.grading.worker", str(job)]
    if context.sandboxed:
        argv = sandbox.worker_command(argv)
    environment = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    environment.update({"JUPYTER_RUNTIME_DIR": str(runtime), "JUPYTER_PLATFORM_DIRS": "1",
                        "PYDEVD_DISABLE_FILE_VALIDATION": "1", "PYTHONDONTWRITEBYTECODE": "1"})
    if not context.sandboxed:  # the kernel inherits the worker's environment: keep it small
        environment = {k: v for k, v in environment.items()
                       if k in ("PATH", "LANG", "LC_ALL", "JUPYTER_RUNTIME_DIR",
                                "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE", "VIRTUAL_ENV",
                                "PYDEVD_DISABLE_FILE_VALIDATION", "PYTHONDONTWRITEBYTECODE",
                                "JUPYTER_PLATFORM_DIRS")}
        environment.update({"HOME": str(cwd), "MPLCONFIGDIR": str(cwd / ".matplotlib"),
                            "IPYTHONDIR": str(cwd / ".ipython")})
    try:
        with open(job / "worker.log", "wb") as log:
            process = subprocess.Popen(argv, cwd=job, env=environment,
                                       stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                                       start_new_session=True, preexec_fn=_limit_worker)
            try:
                process.wait(timeout=max(seconds, 1.0))
            except subprocess.TimeoutExpired:
                with contextlib.suppress(OSError):
                    os.killpg(process.pid, signal.SIGKILL)
                process.wait()
                return _failure("timeout", f"the submission ran longer than "
                                f"{settings.timeout:g} s in all")
        result_file = job / "result.json"
        if not result_file.is_file():
            oom = cgroup.oom_kills() if cgroup else 0
            return _failure("memory" if oom else "kernel-died",
                            f"the grading process ended without a result (exit "
                            f"{process.returncode}: {_tail(job / 'worker.log')})")
        if result_file.stat().st_size > MAX_WORKER_FILE:
            return _failure("output-limit", "the notebook's result was too large to read")
        try:
            data = json.loads(result_file.read_text(encoding="utf-8"))
        except (ValueError, RecursionError):
            data = {}
        from adaptive_audit.grading.worker import MAX_FIGURE_BYTES, MAX_FIGURES

        result = schema.clean_result(data, MAX_FIGURES, MAX_FIGURE_BYTES)
        result["answers"] = schema.parse_answers(result.pop("answers_text"),
                                                 context.requests(variant))
        if result["status"] == "executed" and result["answers"] is None:
            result.update(status="extraction-failed",
                          message="the answers could not be read back")
        return result
    finally:
        if cgroup is not None:
            cgroup.remove()
        shutil.rmtree(job, ignore_errors=True)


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


def _grade_one(submission: Submission, variant: dict[int, dict[str, float]],
               context: _Context, students: dict[str, Student], slots: queue.Queue[int]
               ) -> dict[str, Any]:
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
        "sandboxed": context.sandboxed,
        "notebooks": [_printable(str(p.relative_to(submission.path.parent)))
                      for p in submission.notebooks]}
    notes = []
    if students and submission.student not in students:
        notes.append(f"{submission.student} is not on the roster")
    if submission.problem is None:
        parts = []
        slot = slots.get()
        try:
            for notebook in submission.notebooks:
                left = context.settings.timeout - (time.perf_counter() - started)
                if left <= 0:
                    part = _failure("timeout", f"the submission ran longer than "
                                    f"{context.settings.timeout:g} s in all")
                else:
                    part = _run_notebook(read_notebook_bytes(notebook), variant, context,
                                         slot, left)
                part["notebook"] = _printable(notebook.name)
                parts.append(part)
                record["cell_errors"] += [f"{part['notebook']}, {e}"
                                          for e in part["cell_errors"]]
                record["figures"] += part.get("figures", [])
        finally:
            slots.put(slot)
        record["figures"] = record["figures"][:12]
        failed = [p for p in parts if p["status"] != "executed"]
        if failed:
            record["status"] = failed[0]["status"]
            notes.append(f"{failed[0]['notebook']}: {failed[0]['message']}")
        if any(p.get("truncated") for p in parts):
            notes.append("very long output was truncated")
        answers = _merge([p for p in parts if p.get("answers")])
        checks = judge_answers(answers, variant, reveal=context.settings.reveal)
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
    record["seconds"] = time.perf_counter() - started
    return record


def _grader_error(submission: Submission, error: BaseException, sandboxed: bool
                  ) -> dict[str, Any]:
    """The row of a submission whose grading failed in the grader itself."""
    return {"format": RESULT_FORMAT, "submission": submission.name, "file": submission.file,
            "student": submission.student, "name": "", "status": "grader-error",
            "message": f"the grader could not grade this submission ({type(error).__name__}: "
                       f"{str(error)[:200]}); nothing was awarded", "score": 0.0,
            "points": 0.0, "problems": {}, "checks": [], "cell_errors": [], "figures": [],
            "variant": {}, "sandboxed": sandboxed, "notebooks": [], "seconds": 0.0}


GRADEBOOK_COLUMNS = ("submission", "student", "name", "status", "score", "points",
                     *(f"problem_{n}" for n in range(1, 10)), "sandboxed", "seconds",
                     "message")


def spreadsheet_text(value: str) -> str:
    """``value`` as a spreadsheet reads it as text: a leading ``= + - @`` (a formula
    to Excel, LibreOffice and Google Sheets), tab or carriage return gets a ``'``."""
    return "'" + value if value[:1] in ("=", "+", "-", "@", "\t", "\r") else value


def _gradebook(records: Sequence[dict[str, Any]]) -> str:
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


def _stored(path: Path, key: str) -> dict[str, Any] | None:
    """The stored result at ``path`` if it is whole, of this layout, and has ``key``."""
    try:
        raw = read_notebook_bytes(path)
        previous = json.loads(raw)
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(previous, dict) or previous.get("key") != key or \
            previous.get("format") != RESULT_FORMAT:
        return None
    return previous


def grade_submissions(directory: str | Path, out: str | Path,
                      settings: GradeSettings | None = None, *,
                      roster: Sequence[Student] = (),
                      progress: Callable[[str], None] | None = None) -> GradeRun:
    """Grade every submission in ``directory`` into ``out``.

    Writes ``results/FILE.json`` per submission, ``feedback/FILE.html`` (and ``.pdf``),
    ``gradebook.csv`` and ``summary.html``.

    Raises
    ------
    ValueError
        If ``directory`` holds no submission or ``out`` lies inside it.
    """
    from adaptive_audit.grading import feedback

    chosen = settings or GradeSettings()
    source = Path(directory).resolve()
    target = Path(out).resolve()
    if target == source or target.is_relative_to(source):
        raise ValueError(f"--out {out}: must not lie inside the submissions directory.")
    submissions = discover(source)
    sandboxed, sandbox_text = sandbox_available()
    students = {s.id: s for s in roster}
    (target / "results").mkdir(parents=True, exist_ok=True)
    (target / "feedback").mkdir(parents=True, exist_ok=True)
    records: dict[str, dict[str, Any]] = {}
    todo = []
    checks = checks_fingerprint()
    for submission in submissions:
        variant = variant_parameters(submission.student) \
            if STUDENT_ID.match(submission.student) else {}
        key = _key(submission, variant, chosen, sandboxed, checks)
        previous = _stored(target / "results" / f"{submission.file}.json", key)
        if previous is not None and (target / "feedback" / f"{submission.file}.html").is_file():
            records[submission.name] = previous
            continue
        todo.append((submission, variant, key))
    skipped = len(records)
    lock = threading.Lock()
    paths = {"gradebook": target / "gradebook.csv", "summary": target / "summary.html",
             "results": target / "results", "feedback": target / "feedback"}

    def ordered() -> list[dict[str, Any]]:
        rows = [records[s.name] for s in submissions if s.name in records]
        present = {s.student for s in submissions}
        for student in roster:
            if student.id not in present:
                rows.append({"submission": "", "student": student.id, "name": student.name,
                             "status": "no-submission", "message": "nothing submitted",
                             "score": 0.0, "points": 0.0, "problems": {}, "checks": [],
                             "sandboxed": sandboxed, "seconds": 0.0})
        return rows

    def finish(record: dict[str, Any]) -> None:
        feedback_files = feedback.write_feedback(record, target / "feedback", pdf=chosen.pdf)
        record["feedback"] = [str(p.relative_to(target)) for p in feedback_files]
        write_text_atomically(target / "results" / f"{record['file']}.json",
                              json.dumps(record, indent=1))
        with lock:
            records[record["submission"]] = record
            write_text_atomically(paths["gradebook"], _gradebook(ordered()))

    if progress is not None:
        progress(f"{len(submissions)} submission(s): {len(todo)} to grade, {skipped} unchanged "
                 f"since the last run; sandbox: "
                 f"{sandbox_text if sandboxed else 'NONE - ' + sandbox_text}")
    done = 0
    slots: queue.Queue[int] = queue.Queue()
    for slot in range(chosen.jobs):
        slots.put(slot)
    # Every job's folder lies in one scratch root, mode 0700: no kernel has it in its
    # file system, and no other user can read it.
    with tempfile.TemporaryDirectory(prefix="adaptive-audit-grade-") as scratch_root, \
            ThreadPoolExecutor(max_workers=chosen.jobs) as pool:
        scratch = Path(scratch_root)
        stage = None
        if sandboxed:
            stage_root = scratch / "stage"
            stage_root.mkdir()
            stage = sandbox.stage_student_package(stage_root)
        context = _Context(chosen, sandboxed, stage, scratch, _cached_requests())
        futures = {pool.submit(_grade_one, s, variant, context, students, slots): (s, key)
                   for s, variant, key in todo}
        for future in as_completed(futures):
            submission, key = futures[future]
            try:
                record = future.result()
            except Exception as error:  # a bug or a resource failure: the row says so
                record = _grader_error(submission, error, sandboxed)
            record["key"] = key
            try:
                finish(record)
            except Exception as error:
                record = {**_grader_error(submission, error, sandboxed), "key": key}
                finish(record)
            done += 1
            if progress is not None:
                filled = round(20 * done / len(todo))
                progress(f"[{done}/{len(todo)}] {'#' * filled}{'.' * (20 - filled)} "
                         f"{submission.name}: {record['status']}, "
                         f"{record['score']:g}/{record['points']:g} points "
                         f"({record['seconds']:.1f} s)")
    rows = ordered()
    write_text_atomically(paths["gradebook"], _gradebook(rows))
    feedback.write_summary(rows, paths["summary"], sandboxed=sandboxed, sandbox=sandbox_text)
    return GradeRun(tuple(rows), skipped, paths, sandboxed, sandbox_text)


def _cached_requests() -> Callable[[dict[int, dict[str, float]]], dict[str, Any]]:
    """:func:`_requests`, computed once per variant."""
    cache: dict[str, dict[str, Any]] = {}
    lock = threading.Lock()

    def requests(variant: dict[int, dict[str, float]]) -> dict[str, Any]:
        text = json.dumps(variant, sort_keys=True)
        with lock:
            if text not in cache:
                cache[text] = _requests(variant)
            return cache[text]
    return requests
