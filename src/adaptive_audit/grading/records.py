"""A submission's row: its notebooks' parts judged into one record, and the gradebook.

A *part* is what one notebook's job returned (:func:`~adaptive_audit.grading.jobs.
run_notebook`): a status, cell errors, figures and the extracted answers.  The record
(:class:`GradeRecord`) is what the grader keeps of a submission, in
``results/FILE.json``: the parts merged, the answers judged by every check (public and
hidden), the score per problem, and one status and message for the gradebook.
Judging happens here, on the grader's side, whether the notebooks ran on this machine
or on a cluster's worker.
"""

from __future__ import annotations

import csv
import dataclasses
import enum
import io
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from adaptive_audit.grading.roster import Student
from adaptive_audit.grading.submissions import Submission, printable_name

if TYPE_CHECKING:
    from adaptive_audit.grading.judge import JudgePool

__all__ = ["RESULT_FORMAT", "GradeStatus", "STATUSES", "STATUS_TEXT", "RETRIED",
           "ProblemScore", "Figure", "GradeRecord", "GRADEBOOK_COLUMNS", "build_record",
           "grader_error", "worker_died", "no_submission", "gradebook_text",
           "spreadsheet_text"]

#: Version of the result files; bump when their layout changes.
RESULT_FORMAT = 2


class GradeStatus(enum.StrEnum):
    """What happened to a submission: the gradebook's ``status`` column."""

    GRADED = "graded"
    GRADED_WITH_ERRORS = "graded-with-errors"
    MISSING_ANSWERS = "missing-answers"
    TIMEOUT = "timeout"
    MEMORY = "memory"
    OUTPUT_LIMIT = "output-limit"
    KERNEL_DIED = "kernel-died"
    EXTRACTION_FAILED = "extraction-failed"
    INVALID_NOTEBOOK = "invalid-notebook"
    INVALID_SUBMISSION = "invalid-submission"
    DUPLICATE = "duplicate"
    EMPTY = "empty"
    GRADER_ERROR = "grader-error"
    WORKER_DIED = "worker-died"
    NO_SUBMISSION = "no-submission"


#: What each status means, in the words the summary and the documentation use.
STATUS_TEXT: dict[GradeStatus, str] = {
    GradeStatus.GRADED: "every notebook ran and its answers were judged",
    GradeStatus.GRADED_WITH_ERRORS: "judged, but some cells raised an error",
    GradeStatus.MISSING_ANSWERS: "answer cells deleted or renamed",
    GradeStatus.TIMEOUT: "a time limit ended the run",
    GradeStatus.MEMORY: "the kernel used more memory than allowed",
    GradeStatus.OUTPUT_LIMIT: "the notebook's result was too large to read",
    GradeStatus.KERNEL_DIED: "the kernel ended without a result",
    GradeStatus.EXTRACTION_FAILED: "the answers could not be read back",
    GradeStatus.INVALID_NOTEBOOK: "not a notebook the grader can run",
    GradeStatus.INVALID_SUBMISSION: "a symbolic link or a special file",
    GradeStatus.DUPLICATE: "two submissions for one student: neither graded",
    GradeStatus.EMPTY: "a folder with no notebook",
    GradeStatus.GRADER_ERROR: "the grader itself failed; the next run retries",
    GradeStatus.WORKER_DIED: "a cluster worker died twice on it; the next run retries",
    GradeStatus.NO_SUBMISSION: "on the roster, nothing submitted",
}

#: Every status a gradebook row can have.
STATUSES = tuple(s.value for s in GradeStatus)

#: Statuses that say the grader, not the submission, failed: a rerun grades these again.
RETRIED = (GradeStatus.GRADER_ERROR, GradeStatus.WORKER_DIED)

GRADEBOOK_COLUMNS = ("submission", "student", "name", "status", "score", "points",
                     *(f"problem_{n}" for n in range(1, 10)), "sandboxed", "seconds",
                     "message")


@dataclass(frozen=True)
class ProblemScore:
    """Points awarded and possible for one problem."""

    score: float
    points: float


@dataclass(frozen=True)
class Figure:
    """A figure of the student's: the cell that drew it and the image (base64 PNG)."""

    cell: int
    png: str

    @classmethod
    def from_dict(cls, data: object) -> Figure:
        """Read a stored figure back (``{"cell": int, "png": str}``)."""
        if not isinstance(data, dict) or type(data.get("cell")) is not int or \
                data["cell"] < 0:
            raise TypeError(f"expected a figure, got {type(data).__name__}")
        return cls(data["cell"], _text(data.get("png")))


@dataclass(frozen=True)
class GradeRecord:
    """What the grader keeps of one submission (``results/FILE.json``, one gradebook row).

    Attributes
    ----------
    submission : str
        The entry's printable name (empty for a roster student with no submission).
    student, name : str
        The student id, and the roster's name for it (empty without a roster).
    status : GradeStatus
    message : str
        What happened, for the student and the instructor (at most 2000 characters).
    score, points : float
        Points awarded, and possible.
    problems : mapping of str to ProblemScore
        Per problem number.
    checks : tuple of dict
        Every check's result as :func:`~adaptive_audit.grading.judge.judge_answers`
        returns it.
    cell_errors, notebooks : tuple of str
        The cells that raised (``notebook, cell N: Error``), and the notebooks run.
    figures : tuple of Figure
        The student's own figures (at most 12).
    variant : mapping
        The student's parameters, by problem number.
    sandboxed : bool
    seconds : float
        Time the submission took, judging included [s].
    file : str
        The safe file name its result and feedback take.
    key : str
        What the result was computed from (a rerun skips an unchanged key).
    feedback : tuple of str
        The feedback files, relative to the output folder.
    """

    submission: str
    student: str
    name: str
    status: GradeStatus
    message: str
    score: float
    points: float
    problems: Mapping[str, ProblemScore] = field(default_factory=dict)
    checks: tuple[dict[str, Any], ...] = ()
    cell_errors: tuple[str, ...] = ()
    figures: tuple[Figure, ...] = ()
    variant: Mapping[str, Any] = field(default_factory=dict)
    sandboxed: bool = False
    notebooks: tuple[str, ...] = ()
    seconds: float = 0.0
    file: str = ""
    key: str = ""
    feedback: tuple[str, ...] = ()

    def replace(self, **changes: Any) -> GradeRecord:
        """A copy with ``changes``."""
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """The record as the JSON object ``results/FILE.json`` holds."""
        data = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        data.update(format=RESULT_FORMAT, status=str(self.status),
                    problems={n: {"score": p.score, "points": p.points}
                              for n, p in self.problems.items()},
                    checks=[dict(c) for c in self.checks], variant=dict(self.variant),
                    cell_errors=list(self.cell_errors),
                    figures=[dataclasses.asdict(f) for f in self.figures],
                    notebooks=list(self.notebooks), feedback=list(self.feedback))
        return data

    @classmethod
    def from_dict(cls, data: object) -> GradeRecord:
        """Read a stored record back.

        Raises
        ------
        ValueError
            If ``data`` is not a whole record of :data:`RESULT_FORMAT`.
        """
        if not isinstance(data, dict) or data.get("format") != RESULT_FORMAT:
            raise ValueError("not a grade record of this format")
        try:
            problems = {str(n): ProblemScore(float(p["score"]), float(p["points"]))
                        for n, p in data.get("problems", {}).items()}
            record = cls(
                submission=_text(data["submission"]), student=_text(data["student"]),
                name=_text(data["name"]), status=GradeStatus(data["status"]),
                message=_text(data["message"]), score=_number(data["score"]),
                points=_number(data["points"]), problems=problems,
                checks=tuple(dict(c) for c in data.get("checks", ())),
                cell_errors=tuple(_text(e) for e in data.get("cell_errors", ())),
                figures=tuple(Figure.from_dict(f) for f in data.get("figures", ())),
                variant=dict(data.get("variant", {})), sandboxed=bool(data["sandboxed"]),
                notebooks=tuple(_text(n) for n in data.get("notebooks", ())),
                seconds=_number(data.get("seconds", 0.0)), file=_text(data.get("file", "")),
                key=_text(data.get("key", "")),
                feedback=tuple(_text(f) for f in data.get("feedback", ())))
        except (KeyError, TypeError, AttributeError) as error:
            raise ValueError(f"not a whole grade record ({error})") from None
        return record


def _text(value: object) -> str:
    if not isinstance(value, str):
        raise TypeError(f"expected text, got {type(value).__name__}")
    return value


def _number(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value):
        raise TypeError(f"expected a finite number, got {value!r}")
    return float(value)


def _merge(parts: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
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
                 sandboxed: bool, reveal: bool, run_seconds: float,
                 judges: JudgePool | None = None) -> GradeRecord:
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
    judges : JudgePool, optional
        The run's warm judges; without, a judge process is started for this record
        (the same record either way).
    """
    from adaptive_audit.exercises import problems
    from adaptive_audit.grading.judge import judge_answers

    started = time.perf_counter()
    status = GradeStatus(submission.problem or GradeStatus.GRADED)
    notes, figure_notes = [], []
    if students and submission.student not in students:
        notes.append(f"{submission.student} is not on the roster")
    cell_errors: list[str] = []
    figures: list[Figure] = []
    checks: list[dict[str, Any]] = []
    if submission.problem is None:
        for part in parts:
            cell_errors += [f"{part['notebook']}, {e}" for e in part["cell_errors"]]
            figures += [Figure(f["cell"], f["png"]) for f in part.get("figures", [])]
            figure_notes += [f"{part['notebook']}: {n}" for n in part.get("notes", [])]
        failed = [p for p in parts if p["status"] != "executed"]
        if failed:
            status = GradeStatus(failed[0]["status"])
            notes.append(f"{failed[0]['notebook']}: {failed[0]['message']}")
        if any(p.get("truncated") for p in parts):
            notes.append("very long output was truncated")
        answers = _merge([p for p in parts if p.get("answers")])
        checks = judge_answers(answers, variant, reveal=reveal, pool=judges)
        if not failed:
            gone = [name for problem in answers.values() for name, data in problem.items()
                    if data.get("status") == "missing" and
                    any(d.get("status") != "missing" for d in problem.values())]
            if gone:
                # part of a problem is there, part is not: cells deleted or renamed
                status = GradeStatus.MISSING_ANSWERS
                notes.append("answers not defined (deleted or renamed cells?): "
                             + ", ".join(sorted(gone)))
            if status == GradeStatus.GRADED and cell_errors:
                status = GradeStatus.GRADED_WITH_ERRORS
                notes.append(f"{len(cell_errors)} cell(s) raised an error")
    scores: dict[str, list[float]] = {}
    for c in checks:
        entry = scores.setdefault(str(c["problem"]), [0.0, 0.0])
        entry[0] += c["awarded"]
        entry[1] += c["points"]
    return GradeRecord(
        submission=submission.name, student=submission.student,
        name=students[submission.student].name if submission.student in students else "",
        status=status,
        # the status's own notes first: the message is cut at 2000 characters
        message="; ".join([m for m in (submission.message, *notes, *figure_notes)
                           if m])[:2000],
        score=float(sum(c["awarded"] for c in checks)),
        points=float(sum(p.points for p in problems())),
        problems={n: ProblemScore(*v) for n, v in scores.items()}, checks=tuple(checks),
        cell_errors=tuple(cell_errors), figures=tuple(figures[:12]),
        variant={str(k): v for k, v in variant.items()}, sandboxed=sandboxed,
        notebooks=tuple(printable_name(str(p.relative_to(submission.path.parent)))
                        for p in submission.notebooks),
        seconds=run_seconds + time.perf_counter() - started, file=submission.file)


def _empty_record(submission: Submission, sandboxed: bool, status: GradeStatus,
                  message: str) -> GradeRecord:
    return GradeRecord(submission=submission.name, student=submission.student, name="",
                       status=status, message=message, score=0.0, points=0.0,
                       sandboxed=sandboxed, file=submission.file)


def grader_error(submission: Submission, error: BaseException, sandboxed: bool
                 ) -> GradeRecord:
    """The row of a submission whose grading failed in the grader itself."""
    return _empty_record(submission, sandboxed, GradeStatus.GRADER_ERROR,
                         f"the grader could not grade this submission "
                         f"({type(error).__name__}: {str(error)[:200]}); nothing was awarded")


def worker_died(submission: Submission, sandboxed: bool, attempts: int) -> GradeRecord:
    """The row of a submission whose cluster worker died on every attempt."""
    return _empty_record(submission, sandboxed, GradeStatus.WORKER_DIED,
                         f"the cluster worker grading this submission died {attempts} "
                         "time(s) (killed, or out of memory); nothing was awarded; "
                         "grade again to retry")


def no_submission(student: Student, sandboxed: bool) -> GradeRecord:
    """The row of a roster student who submitted nothing."""
    return GradeRecord(submission="", student=student.id, name=student.name,
                       status=GradeStatus.NO_SUBMISSION, message="nothing submitted",
                       score=0.0, points=0.0, sandboxed=sandboxed)


def spreadsheet_text(value: str) -> str:
    """``value`` as a spreadsheet reads it as text: a leading ``= + - @`` (a formula
    to Excel, LibreOffice and Google Sheets), tab or carriage return gets a ``'``."""
    return "'" + value if value[:1] in ("=", "+", "-", "@", "\t", "\r") else value


def gradebook_text(records: Sequence[GradeRecord]) -> str:
    """The gradebook CSV of ``records``: :data:`GRADEBOOK_COLUMNS`, one row each."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(GRADEBOOK_COLUMNS)
    for r in records:
        per = [f"{r.problems[str(n)].score:g}" if str(n) in r.problems else ""
               for n in range(1, 10)]
        text = [spreadsheet_text(str(v)) for v in (r.submission, r.student, r.name, r.status)]
        writer.writerow([*text, f"{r.score:g}", f"{r.points:g}", *per,
                         "yes" if r.sandboxed else "no", f"{r.seconds:.1f}",
                         spreadsheet_text(r.message)])
    return buffer.getvalue()
