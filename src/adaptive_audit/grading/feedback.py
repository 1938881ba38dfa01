"""Feedback for each student and the class summary, rendered from the result records.

A student's feedback shows the score, every check (for a public one, what is wrong
and where to look, never the expected value; for a hidden one only pass or fail and
the hint, since their records hold no expected values or inputs), the notes (time
limits, errors in cells) and the student's own figures.  The summary shows the score
distribution and the pass rate of every problem and check, and says whether the run
was sandboxed.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from adaptive_audit.export import replace_files
from adaptive_audit.grading.records import GradeRecord, GradeStatus
from adaptive_audit.rendering import RenderError

__all__ = ["FeedbackFiles", "write_feedback", "write_summary", "PdfPrinter", "PDF_MEMORY_MB",
           "PDF_SECONDS"]


@dataclass(frozen=True)
class FeedbackFiles:
    """What :func:`write_feedback` wrote, and what it could not (``None`` if nothing)."""

    files: tuple[Path, ...]
    problem: str | None


#: The limits of the process that prints one feedback PDF: its address space [MiB]
#: and its time [s].  The figures a student drew are decoded there, not in the grader.
PDF_MEMORY_MB = 1536
PDF_SECONDS = 120.0

_PRINTER = r"""
import sys
from pathlib import Path
from adaptive_audit.rendering import RenderError, render_pdf
for line in sys.stdin:
    source, target = line.rstrip("\n").split("\t")
    try:
        Path(target).write_bytes(render_pdf(Path(source).read_text(encoding="utf-8")))
        print("ok", flush=True)
    except RenderError as error:
        print("error " + " ".join(str(error).split())[:300], flush=True)
"""


class PdfPrinter:
    """Prints feedback PDFs (:func:`~adaptive_audit.rendering.render_pdf`) in one
    process of its own, with ``memory_mb`` of address space and ``seconds`` per PDF.

    The process starts with the first PDF and serves the next ones (WeasyPrint and
    its fonts load once); one that runs out of memory or time is killed, that PDF
    fails with :class:`~adaptive_audit.rendering.RenderError`, and the next PDF
    starts a new process.  Use it as a context manager.
    """

    def __init__(self, memory_mb: int = PDF_MEMORY_MB, seconds: float = PDF_SECONDS) -> None:
        import tempfile

        self.memory_mb, self.seconds = memory_mb, seconds
        self.folder = Path(tempfile.mkdtemp(prefix="adaptive-audit-pdf-"))
        self.process: Any = None

    def __enter__(self) -> PdfPrinter:
        return self

    def __exit__(self, *_: Any) -> None:
        import shutil

        self._stop()
        shutil.rmtree(self.folder, ignore_errors=True)

    def _start(self) -> Any:
        import os
        import subprocess
        import sys

        from adaptive_audit.grading.jobs import launcher_command

        read_end, write_end = os.pipe()
        try:
            process = subprocess.Popen(
                launcher_command([sys.executable, "-c", _PRINTER], errors=write_end,
                                 memory_mb=self.memory_mb),
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                pass_fds=(write_end,), start_new_session=True, text=True)
        finally:
            os.close(write_end)
        with os.fdopen(read_end, "rb") as errors:
            report = errors.read(4096)
        if report:
            raise RenderError(f"the PDF printer could not start: {report.decode()[:200]}")
        return process

    def _stop(self) -> None:
        import contextlib
        import os
        import signal

        if self.process is not None:
            with contextlib.suppress(OSError):
                os.killpg(self.process.pid, signal.SIGKILL)
            with contextlib.suppress(Exception):
                self.process.communicate(timeout=10)
            self.process = None

    def print(self, html: str) -> bytes:
        """``html`` as PDF bytes.

        Raises
        ------
        RenderError
            If the PDF cannot be drawn, or its process ran out of memory or time.
        """
        import select
        import time

        source, target = self.folder / "feedback.html", self.folder / "feedback.pdf"
        source.write_text(html, encoding="utf-8")
        target.unlink(missing_ok=True)
        if self.process is None or self.process.poll() is not None:
            self.process = self._start()
        process = self.process
        try:
            process.stdin.write(f"{source}\t{target}\n")
            process.stdin.flush()
        except OSError:
            self._stop()
            raise RenderError("the PDF printer stopped before it could draw") from None
        deadline = time.monotonic() + self.seconds
        ready: list[Any] = []
        while not ready and time.monotonic() < deadline:
            ready = select.select([process.stdout], [], [],
                                  max(0.0, deadline - time.monotonic()))[0]
        line = process.stdout.readline() if ready else ""
        if line.startswith("ok") and target.is_file():
            return target.read_bytes()
        if line.startswith("error "):
            raise RenderError(line[6:].strip())
        self._stop()
        raise RenderError(f"the PDF took longer than {self.seconds:g} s to draw" if not ready
                          else f"the PDF could not be drawn within {self.memory_mb} MiB")


def write_feedback(record: GradeRecord, folder: Path, *, pdf: bool = True,
                   printer: PdfPrinter | None = None) -> FeedbackFiles:
    """Write ``folder/NAME.html`` (and ``.pdf``) for one result record.

    The PDF is printed by ``printer`` (a run's :class:`PdfPrinter`; by default one
    for this PDF), in a process of its own under :data:`PDF_MEMORY_MB` and
    :data:`PDF_SECONDS`.  A PDF that cannot be drawn (no Pango, or over those limits)
    is left out, and ``problem`` says so; the HTML is always written.
    """
    from adaptive_audit.rendering import render_template

    by_problem: dict[str, list[dict[str, Any]]] = {}
    for check in record.checks:
        by_problem.setdefault(str(check["problem"]), []).append(check)
    html = render_template("feedback.html.j2", record=record, by_problem=by_problem,
                           built_at=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"))
    name = record.file or record.submission
    files = {folder / f"{name}.html": html.encode("utf-8")}
    problem = None
    if pdf:
        try:
            if printer is None:
                with PdfPrinter() as own:
                    files[folder / f"{name}.pdf"] = own.print(html)
            else:
                files[folder / f"{name}.pdf"] = printer.print(html)
        except RenderError as error:
            problem = f"no PDF feedback: {error}"
    replace_files(files)
    return FeedbackFiles(tuple(sorted(files)), problem)


def _histogram(scores: Sequence[float], points: float) -> str:
    from adaptive_audit import plotting

    fig, ax = plotting.figure(size=(6.0, 2.8))
    bins = max(5, min(20, int(points) + 1)) if points else 5
    ax.hist(scores, bins=bins, range=(0, points or 1), color="tab:blue", edgecolor="white")
    ax.set(xlabel=f"score (of {points:g})", ylabel="submissions",
           title="Score distribution")
    ax.grid(True, alpha=0.3)
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    return plotting.png_base64(fig, dpi=100)


def write_summary(rows: Sequence[GradeRecord], path: Path, *, sandboxed: bool,
                  sandbox: str) -> Path:
    """Write the class summary: distribution, per-problem and per-check pass rates."""
    from adaptive_audit.rendering import render_template

    graded = [r for r in rows if r.checks]
    points = max((r.points for r in rows), default=0.0)
    problems: dict[str, dict[str, float]] = {}
    checks: dict[tuple[str, str], dict[str, Any]] = {}
    for r in graded:
        for number, entry in r.problems.items():
            slot = problems.setdefault(number, {"score": 0.0, "points": 0.0, "full": 0})
            slot["score"] += entry.score
            slot["points"] += entry.points
            slot["full"] += entry.score == entry.points
        for c in r.checks:
            slot = checks.setdefault((str(c["problem"]), c["check"]),
                                     {"passed": 0, "total": 0, "hidden": c["hidden"],
                                      "points": c["points"]})
            slot["total"] += 1
            slot["passed"] += c["status"] == "passed"
    statuses: dict[str, int] = {}
    for r in rows:
        statuses[r.status] = statuses.get(r.status, 0) + 1
    html = render_template(
        "summary.html.j2", rows=rows, graded=len(graded), statuses=statuses,
        problems=dict(sorted(problems.items(), key=lambda kv: int(kv[0]))),
        checks=dict(sorted(checks.items(), key=lambda kv: (int(kv[0][0]), kv[0][1]))),
        histogram=_histogram([r.score for r in rows
                              if r.status != GradeStatus.NO_SUBMISSION], points),
        sandboxed=sandboxed, sandbox=sandbox,
        built_at=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"))
    replace_files({path: html.encode("utf-8")})
    return path
