"""Grade a directory of submissions: sandboxed, parallel, resumable, one row each.

For each submission (``NAME.ipynb`` or a folder ``NAME/`` of notebooks; ``NAME`` is the
student id), the grader validates the notebooks, copies them to a scratch directory,
writes the student's variant into the ``parameters`` cell, and runs
:mod:`~adaptive_audit.grading.worker` on each inside the sandbox with a whole-notebook
time limit.  The extracted answers come back as data and are judged here, by the
run's warm judges (:class:`~adaptive_audit.grading.judge.JudgePool`).  Every result is written to
``OUT/results/NAME.json`` as soon as it is known, with a key made of the submission's
bytes, the source of everything that judges it, the variant and the limits; a rerun skips every
submission whose key is unchanged.  The gradebook is rewritten after each result, so
stopping the run at any point loses nothing already graded.  Submitted files are
only read, and never through a symbolic link: a submission that holds one is
``invalid-submission``.  Every submission gets a row, whatever it holds: a failure of
any kind in grading one is recorded with its status, and the batch goes on.  Limits
hold per submission: one wall-clock limit for all its notebooks, and the memory,
process and file limits of :mod:`~adaptive_audit.grading.confine`.  With a Dask
scheduler, the jobs run on the cluster's workers (:mod:`~adaptive_audit.grading.
cluster`); the book is kept here all the same.

The parts: :mod:`~adaptive_audit.grading.submissions` (what each entry holds),
:mod:`~adaptive_audit.grading.dispatch` (where the submissions run: this machine's
threads or a cluster's workers), :mod:`~adaptive_audit.grading.jobs` (one
submission's notebooks run), :mod:`~adaptive_audit.grading.records` (the judged row
and the gradebook).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from adaptive_audit.export import write_text_atomically
from adaptive_audit.grading import dispatch, records, sandbox
from adaptive_audit.grading.judge import JudgePool
from adaptive_audit.grading.records import (
    RESULT_FORMAT,
    STATUSES,
    GradeRecord,
    GradeStatus,
    gradebook_text,
    spreadsheet_text,
)
from adaptive_audit.grading.roster import STUDENT_ID, Student, variant_parameters
from adaptive_audit.grading.sandbox import sandbox_available
from adaptive_audit.grading.settings import GradeSettings
from adaptive_audit.grading.submissions import (
    Submission,
    discover,
    read_notebook_bytes,
)

__all__ = ["GradeSettings", "Submission", "GradeRun", "discover", "grade_submissions",
           "STATUSES", "GradeStatus", "GradeRecord", "RESULT_FORMAT", "checks_fingerprint",
           "spreadsheet_text"]

#: The file that says what a run grades and whether it finished (``OUT/run.json``).
RUN_FILE = "run.json"

@dataclass(frozen=True)
class GradeRun:
    """What a run produced: one record per submission, and the output paths."""

    records: tuple[GradeRecord, ...]
    skipped: int
    paths: dict[str, Path]
    sandboxed: bool
    sandbox: str


def checks_fingerprint(folders: Sequence[Path] | None = None) -> str:
    """SHA-256 of everything that judges a submission, so a change to any of it regrades.

    The whole library (the exercises' declarations, public checks and extraction, and
    the simulations, audits and plants the expected values are computed with), the
    instructor's package (hidden checks), every ``.py`` file in each, and the versions
    of numpy, scipy and sympy (sympy reads and compares the symbolic answers).
    ``folders`` replaces the two packages' folders (for tests).
    """
    from importlib import metadata

    if folders is None:
        from adaptive_audit.exercises import instructor_module

        folders = [sandbox.package_directory(),
                   Path(instructor_module("hidden").__file__).resolve().parent]
    digest = hashlib.sha256()
    for folder in folders:
        for path in sorted(folder.rglob("*.py")):
            digest.update(path.relative_to(folder.parent).as_posix().encode())
            digest.update(path.read_bytes())
    for name in ("numpy", "scipy", "sympy"):
        try:
            digest.update(f"{name}=={metadata.version(name)}".encode())
        except metadata.PackageNotFoundError:
            digest.update(f"{name} missing".encode())
    return digest.hexdigest()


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


def _stored(path: Path, key: str) -> GradeRecord | None:
    """The stored result at ``path`` if it is whole, of this layout, and has ``key``."""
    try:
        record = GradeRecord.from_dict(json.loads(read_notebook_bytes(path)))
    except (OSError, ValueError, RecursionError):
        return None
    return record if record.key == key else None


def grade_submissions(directory: str | Path, out: str | Path,
                      settings: GradeSettings | None = None, *,
                      roster: Sequence[Student] = (),
                      progress: Callable[[str], None] | None = None,
                      scheduler: str | None = None,
                      connect_timeout: float = 30.0) -> GradeRun:
    """Grade every submission in ``directory`` into ``out``.

    Writes ``results/FILE.json`` per submission, ``feedback/FILE.html`` (and ``.pdf``),
    ``gradebook.csv`` and ``summary.html``.

    Parameters
    ----------
    directory, out : str or Path
        The submissions (only read), and the folder the results go to.
    settings : GradeSettings, optional
        The run's limits (default: :class:`GradeSettings()`).
    roster : sequence of Student
        Names for the rows, and a ``no-submission`` row for each student missing.
    progress : callable, optional
        Called with one line of text per event.
    scheduler : str, optional
        ``local:N`` or a Dask scheduler's address: the notebooks run on that cluster's
        workers (:mod:`~adaptive_audit.grading.cluster`; ``settings.jobs`` is then
        unused).  Without it, ``settings.jobs`` threads on this machine run them.
    connect_timeout : float
        Seconds to wait for the scheduler and its first worker.

    Raises
    ------
    ValueError
        If ``directory`` holds no submission, ``out`` lies inside it, or the
        scheduler is malformed or unreachable.
    """
    from adaptive_audit.grading import feedback

    chosen = settings or GradeSettings()
    source = Path(directory).resolve()
    target = Path(out).resolve()
    if target == source or target.is_relative_to(source):
        raise ValueError(f"--out {out}: must not lie inside the submissions directory.")
    if scheduler is not None:
        from adaptive_audit.grading.cluster import parse_scheduler

        parse_scheduler(scheduler)  # a malformed address fails before anything is done
    submissions = discover(source)
    students = {s.id: s for s in roster}
    with contextlib.ExitStack() as stack:
        client = None
        if scheduler is None:
            sandboxed, sandbox_text = sandbox_available()
        else:
            from adaptive_audit.grading.cluster import open_client

            client = stack.enter_context(open_client(scheduler, timeout=connect_timeout,
                                                     progress=progress))
            sandboxed, sandbox_text, able = dispatch.cluster_sandbox(client)
        (target / "results").mkdir(parents=True, exist_ok=True)
        (target / "feedback").mkdir(parents=True, exist_ok=True)
        printer = stack.enter_context(feedback.PdfPrinter())
        done_records: dict[str, GradeRecord] = {}
        todo = []
        checks = checks_fingerprint()
        for submission in submissions:
            variant = variant_parameters(submission.student) \
                if STUDENT_ID.match(submission.student) else {}
            key = _key(submission, variant, chosen, sandboxed, checks)
            previous = _stored(target / "results" / f"{submission.file}.json", key)
            if previous is not None and previous.status not in records.RETRIED and \
                    (target / "feedback" / f"{submission.file}.html").is_file():
                done_records[submission.name] = previous
                continue
            todo.append((submission, variant, key))
        skipped = len(done_records)
        paths = {"gradebook": target / "gradebook.csv", "summary": target / "summary.html",
                 "results": target / "results", "feedback": target / "feedback",
                 "run": target / RUN_FILE}
        # what this run grades, and (at the end) that it finished: an export of a run
        # still going, or stopped, would give its ungraded students nothing
        run_state = {"format": RESULT_FORMAT, "complete": False,
                     "submissions": [s.name for s in submissions]}
        write_text_atomically(paths["run"], json.dumps(run_state, indent=1))

        def ordered() -> list[GradeRecord]:
            rows = [done_records[s.name] for s in submissions if s.name in done_records]
            present = {s.student for s in submissions}
            rows += [records.no_submission(student, sandboxed) for student in roster
                     if student.id not in present]
            return rows

        def finish(record: GradeRecord) -> GradeRecord:
            written = feedback.write_feedback(record, target / "feedback", pdf=chosen.pdf,
                                              printer=printer)
            record = record.replace(
                feedback=tuple(str(p.relative_to(target)) for p in written.files),
                message="; ".join(filter(None, [record.message, written.problem])))
            write_text_atomically(target / "results" / f"{record.file}.json",
                                  json.dumps(record.as_dict(), indent=1))
            done_records[record.submission] = record
            write_text_atomically(paths["gradebook"], gradebook_text(ordered()))
            return record

        if progress is not None:
            progress(f"{len(submissions)} submission(s): {len(todo)} to grade, {skipped} "
                     f"unchanged since the last run; sandbox: "
                     f"{sandbox_text if sandboxed else 'NONE - ' + sandbox_text}")
        # warm judges for the run: one starts now, its imports beside the first notebooks
        judges = stack.enter_context(JudgePool(
            warm=int(any(s.problem is None for s, _, _ in todo))))
        results = (dispatch.run_locally(todo, chosen, sandboxed, students, judges)
                   if client is None else
                   dispatch.run_on_cluster(client, todo, chosen, sandboxed, students, able, judges))
        for done, (submission, key, record) in enumerate(results, start=1):
            try:
                record = finish(record.replace(key=key))
            except Exception as error:
                record = finish(records.grader_error(submission, error, sandboxed)
                                .replace(key=key))
            if progress is not None:
                filled = round(20 * done / len(todo))
                progress(f"[{done}/{len(todo)}] {'#' * filled}{'.' * (20 - filled)} "
                         f"{submission.name}: {record.status}, "
                         f"{record.score:g}/{record.points:g} points "
                         f"({record.seconds:.1f} s)")
    rows = ordered()
    write_text_atomically(paths["gradebook"], gradebook_text(rows))
    feedback.write_summary(rows, paths["summary"], sandboxed=sandboxed, sandbox=sandbox_text)
    write_text_atomically(paths["run"], json.dumps({**run_state, "complete": True}, indent=1))
    return GradeRun(tuple(rows), skipped, paths, sandboxed, sandbox_text)
