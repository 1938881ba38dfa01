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
only read.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import os
import secrets
import signal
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
from adaptive_audit.grading.roster import STUDENT_ID, Student, variant_parameters
from adaptive_audit.grading.sandbox import limit_memory, sandbox_available, sandboxed_command

__all__ = ["GradeSettings", "Submission", "GradeRun", "discover", "grade_submissions",
           "STATUSES", "checks_fingerprint"]

#: Every status a gradebook row can have.
STATUSES = ("graded", "graded-with-errors", "missing-answers", "timeout", "memory",
            "kernel-died", "extraction-failed", "invalid-notebook", "duplicate", "empty",
            "no-submission")

#: Version of the result files; bump when their layout changes.
RESULT_FORMAT = 1


@dataclass(frozen=True)
class GradeSettings:
    """Limits of one grading run.

    Attributes
    ----------
    jobs : int
        Submissions graded at once.
    timeout : float
        Whole-notebook time limit [s] (kernel start included).
    cell_timeout : float
        Per-cell time limit [s].
    memory_mb : int
        Address-space limit of each process in the sandbox [MiB].
    pdf : bool
        Also write each feedback as PDF.
    """

    jobs: int = field(default_factory=lambda: os.cpu_count() or 1)
    timeout: float = 600.0
    cell_timeout: float = 120.0
    memory_mb: int = 4096
    pdf: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.jobs, int) or self.jobs < 1:
            raise ValueError(f"--jobs {self.jobs!r}: must be a whole number of at least 1.")
        for name in ("timeout", "cell_timeout"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 < value < 1e6):
                raise ValueError(f"--{name.replace('_', '-')} {value!r}: must be a number of "
                                 "seconds above 0.")
        if not isinstance(self.memory_mb, int) or self.memory_mb < 256:
            raise ValueError(f"--memory {self.memory_mb!r}: must be at least 256 (MiB).")


@dataclass(frozen=True)
class Submission:
    """One entry of the submissions directory.

    ``problem`` is set when the entry cannot be graded as it is (``duplicate``,
    ``empty``, ``invalid-notebook``), with ``message`` saying why.
    """

    name: str
    student: str
    path: Path
    notebooks: tuple[Path, ...]
    problem: str | None = None
    message: str = ""


@dataclass(frozen=True)
class GradeRun:
    """What a run produced: one record per submission, and the output paths."""

    records: tuple[dict[str, Any], ...]
    skipped: int
    paths: dict[str, Path]
    sandboxed: bool
    sandbox: str


def checks_fingerprint() -> str:
    """SHA-256 of the exercises package (checks, hidden checks, extraction)."""
    digest = hashlib.sha256()
    folder = Path(__file__).resolve().parents[1] / "exercises"
    for path in sorted(folder.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _validate(path: Path) -> str | None:
    """Why ``path`` is not a notebook the grader can run, or ``None``."""
    try:
        raw = path.read_bytes()
    except OSError as error:
        return f"{path.name}: cannot be read ({error.strerror})"
    if len(raw) > 50_000_000:
        return f"{path.name}: {len(raw) / 1e6:.0f} MB, larger than the 50 MB allowed"
    try:
        data = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        return f"{path.name}: not JSON ({error})"
    if not isinstance(data, dict) or ("cells" not in data and "worksheets" not in data):
        return f"{path.name}: JSON, but not a notebook (no cells)"
    version = data.get("nbformat")
    if version not in (3, 4):
        return f"{path.name}: nbformat {version!r} cannot be read; allowed: 3 or 4"
    try:
        notebook = nbformat.reads(raw.decode("utf-8"), as_version=4)
        nbformat.validate(notebook)
    except Exception as error:  # nbformat raises several kinds
        return f"{path.name}: not a valid notebook ({str(error).splitlines()[0][:200]})"
    return None


def discover(directory: str | Path) -> list[Submission]:
    """The submissions in ``directory``, sorted by name.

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
        if entry.is_file() and entry.suffix == ".ipynb":
            student = entry.stem
            notebooks: tuple[Path, ...] = (entry,)
        elif entry.is_dir():
            student = entry.name
            notebooks = tuple(sorted(p for p in entry.rglob("*.ipynb")
                                     if ".ipynb_checkpoints" not in p.parts))
        else:
            continue
        if not STUDENT_ID.match(student):
            entries.append(Submission(entry.name, student, entry, notebooks, "invalid-notebook",
                                      f"{entry.name!r} is not a student id"))
            continue
        if not notebooks:
            entries.append(Submission(entry.name, student, entry, (), "empty",
                                      f"{entry.name}/ holds no notebook"))
            continue
        problems = [p for p in (_validate(n) for n in notebooks) if p]
        if problems:
            entries.append(Submission(entry.name, student, entry, notebooks,
                                      "invalid-notebook", "; ".join(problems)))
            continue
        entries.append(Submission(entry.name, student, entry, notebooks))
    if not entries:
        raise ValueError(f"{folder}: no submissions (expected NAME.ipynb files or NAME/ "
                         "folders of notebooks).")
    counts: dict[str, int] = {}
    for entry in entries:
        counts[entry.student] = counts.get(entry.student, 0) + 1
    result = []
    for entry in entries:
        if counts[entry.student] > 1 and entry.problem is None:
            others = [e.name for e in entries if e.student == entry.student and e is not entry]
            entry = Submission(entry.name, entry.student, entry.path, entry.notebooks,
                               "duplicate", f"student {entry.student} also submitted "
                               f"{', '.join(others)}; not graded until one is removed")
        result.append(entry)
    return result


def _key(submission: Submission, variant: dict[int, dict[str, float]], settings: GradeSettings,
         sandboxed: bool, checks: str) -> str:
    digest = hashlib.sha256()
    for path in submission.notebooks:
        digest.update(str(path.relative_to(submission.path.parent)).encode())
        digest.update(path.read_bytes())
    digest.update(json.dumps({"variant": variant, "checks": checks,
                              "timeout": settings.timeout, "cell": settings.cell_timeout,
                              "memory": settings.memory_mb, "sandboxed": sandboxed,
                              "format": RESULT_FORMAT, "problem": submission.problem},
                             sort_keys=True).encode())
    return digest.hexdigest()


def _requests(variant: dict[int, dict[str, float]]) -> dict[str, Any]:
    from adaptive_audit.exercises import parameters, problems
    from adaptive_audit.exercises.spec import answer_request

    return {str(p.number): answer_request(p, parameters(p.number, variant), hidden=True)
            for p in problems()}


def _run_notebook(notebook: Path, scratch: Path, variant: dict[int, dict[str, float]],
                  settings: GradeSettings, sandboxed: bool, hide: Sequence[Path]
                  ) -> dict[str, Any]:
    from adaptive_audit.exercises import extraction
    from adaptive_audit.grading.assign import set_parameters

    source = nbformat.read(notebook, as_version=4)
    with contextlib.suppress(ValueError):  # no parameters cell: the notebook's own values
        set_parameters(source, variant)
    target = scratch / "submission.ipynb"
    nbformat.write(source, target)
    # The extraction's source is copied in: the package's files may be hidden.
    (scratch / "extraction.py").write_text(Path(extraction.__file__).read_text("utf-8"),
                                           encoding="utf-8")
    nonce = secrets.token_hex(16)
    request = {"notebook": str(target), "extraction": str(scratch / "extraction.py"),
               "cell_timeout": settings.cell_timeout, "nonce": nonce,
               "problems": _requests(variant)}
    (scratch / "request.json").write_text(json.dumps(request), encoding="utf-8")
    argv = [sys.executable, "-m", "adaptive_audit.grading.worker", str(scratch / "request.json")]
    if sandboxed:
        argv = sandboxed_command(argv, scratch, hide)
    env = {**os.environ, "MPLBACKEND": "Agg", "MPLCONFIGDIR": str(scratch / ".mpl"),
           "JUPYTER_RUNTIME_DIR": str(scratch / ".jupyter"), "OPENBLAS_NUM_THREADS": "1",
           "OMP_NUM_THREADS": "1", "PYDEVD_DISABLE_FILE_VALIDATION": "1",
           "PYTHONDONTWRITEBYTECODE": "1", "HOME": str(scratch)}
    process = subprocess.Popen(argv, cwd=scratch, env=env, stdin=subprocess.DEVNULL,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               start_new_session=True,
                               preexec_fn=lambda: limit_memory(settings.memory_mb))
    try:
        output, _ = process.communicate(timeout=settings.timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        return {"status": "timeout", "message": f"the notebook ran longer than "
                f"{settings.timeout:g} s in all", "cell_errors": [], "figures": [],
                "answers": None}
    result_file = scratch / "result.json"
    if not result_file.is_file():
        tail = output.decode("utf-8", "replace").strip().splitlines()[-1:] or ["no output"]
        status = "memory" if "MemoryError" in output.decode("utf-8", "replace") else \
            "kernel-died"
        return {"status": status, "message": f"the grading process ended without a result "
                f"(exit {process.returncode}: {tail[0][:200]})", "cell_errors": [],
                "figures": [], "answers": None}
    return json.loads(result_file.read_text(encoding="utf-8"))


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


def _judge(answers: dict[str, dict[str, Any]], variant: dict[int, dict[str, float]]
           ) -> list[dict[str, Any]]:
    from adaptive_audit.exercises import parameters, problems
    from adaptive_audit.exercises.spec import grade_answers

    results = []
    for item in problems():
        values = parameters(item.number, variant)
        results += [r.as_dict() for r in grade_answers(item, answers.get(str(item.number), {}),
                                                      values, hidden=True)]
    return results


def _grade_one(submission: Submission, variant: dict[int, dict[str, float]],
               settings: GradeSettings, sandboxed: bool, hide: Sequence[Path],
               students: dict[str, Student], scratch_root: Path) -> dict[str, Any]:
    from adaptive_audit.exercises import problems

    started = time.perf_counter()
    total = sum(p.points for p in problems())
    record: dict[str, Any] = {
        "format": RESULT_FORMAT, "submission": submission.name, "student": submission.student,
        "name": students[submission.student].name if submission.student in students else "",
        "status": submission.problem or "graded", "message": submission.message,
        "score": 0.0, "points": total, "problems": {}, "checks": [], "cell_errors": [],
        "figures": [], "variant": {str(k): v for k, v in variant.items()},
        "sandboxed": sandboxed, "notebooks": [str(p.relative_to(submission.path.parent))
                                              for p in submission.notebooks]}
    notes = []
    if students and submission.student not in students:
        notes.append(f"{submission.student} is not on the roster")
    if submission.problem is None:
        parts = []
        for notebook in submission.notebooks:
            with tempfile.TemporaryDirectory(dir=scratch_root) as scratch:
                (Path(scratch) / "tmp").mkdir()
                part = _run_notebook(notebook, Path(scratch), variant, settings, sandboxed,
                                     [*hide, scratch_root])
            part["notebook"] = notebook.name
            parts.append(part)
            record["cell_errors"] += [f"{notebook.name}, {e}" for e in part["cell_errors"]]
            record["figures"] += part.get("figures", [])
        failed = [p for p in parts if p["status"] != "executed"]
        if failed:
            record["status"] = failed[0]["status"]
            notes.append(f"{failed[0]['notebook']}: {failed[0]['message']}")
        if any(p.get("truncated") for p in parts):
            notes.append("very long output was truncated")
        answers = _merge([p for p in parts if p.get("answers")])
        checks = _judge(answers, variant)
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
    record["message"] = "; ".join([m for m in (submission.message, *notes) if m])
    record["seconds"] = time.perf_counter() - started
    return record


GRADEBOOK_COLUMNS = ("submission", "student", "name", "status", "score", "points",
                     *(f"problem_{n}" for n in range(1, 10)), "sandboxed", "seconds",
                     "message")


def _gradebook(records: Sequence[dict[str, Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(GRADEBOOK_COLUMNS)
    for r in records:
        per = [f"{r['problems'][str(n)]['score']:g}" if str(n) in r["problems"] else ""
               for n in range(1, 10)]
        writer.writerow([r["submission"], r["student"], r["name"], r["status"],
                         f"{r['score']:g}", f"{r['points']:g}", *per,
                         "yes" if r["sandboxed"] else "no", f"{r.get('seconds', 0.0):.1f}",
                         r["message"]])
    return buffer.getvalue()


def grade_submissions(directory: str | Path, out: str | Path,
                      settings: GradeSettings | None = None, *,
                      roster: Sequence[Student] = (),
                      progress: Callable[[str], None] | None = None) -> GradeRun:
    """Grade every submission in ``directory`` into ``out``.

    Writes ``results/NAME.json`` per submission, ``feedback/NAME.html`` (and ``.pdf``),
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
    sandboxed, sandbox = sandbox_available()
    students = {s.id: s for s in roster}
    (target / "results").mkdir(parents=True, exist_ok=True)
    (target / "feedback").mkdir(parents=True, exist_ok=True)
    hide = [source, target]
    records: dict[str, dict[str, Any]] = {}
    todo = []
    checks = checks_fingerprint()
    for submission in submissions:
        variant = variant_parameters(submission.student)
        key = _key(submission, variant, chosen, sandboxed, checks)
        stored = target / "results" / f"{submission.name}.json"
        if stored.is_file():
            try:
                previous = json.loads(stored.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError):
                previous = {}
            if previous.get("key") == key and (target / "feedback" /
                                               f"{submission.name}.html").is_file():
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
        write_text_atomically(target / "results" / f"{record['submission']}.json",
                              json.dumps(record, indent=1))
        with lock:
            records[record["submission"]] = record
            write_text_atomically(paths["gradebook"], _gradebook(ordered()))

    if progress is not None:
        progress(f"{len(submissions)} submission(s): {len(todo)} to grade, {skipped} unchanged "
                 f"since the last run; sandbox: {sandbox if sandboxed else 'NONE - ' + sandbox}")
    done = 0
    # Every submission's scratch directory lies in one root the sandbox hides, so no
    # kernel sees another's files; its own is bound back in.
    with tempfile.TemporaryDirectory(prefix="adaptive-audit-grade-") as scratch_root, \
            ThreadPoolExecutor(max_workers=chosen.jobs) as pool:
        futures = {pool.submit(_grade_one, s, variant, chosen, sandboxed, hide, students,
                               Path(scratch_root)): (s, key) for s, variant, key in todo}
        for future in as_completed(futures):
            submission, key = futures[future]
            record = future.result()
            record["key"] = key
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
    feedback.write_summary(rows, paths["summary"], sandboxed=sandboxed, sandbox=sandbox)
    return GradeRun(tuple(rows), skipped, paths, sandboxed, sandbox)

