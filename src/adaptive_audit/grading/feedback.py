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

__all__ = ["FeedbackFiles", "write_feedback", "write_summary"]


@dataclass(frozen=True)
class FeedbackFiles:
    """What :func:`write_feedback` wrote, and what it could not (``None`` if nothing)."""

    files: tuple[Path, ...]
    problem: str | None


def write_feedback(record: GradeRecord, folder: Path, *, pdf: bool = True) -> FeedbackFiles:
    """Write ``folder/NAME.html`` (and ``.pdf``) for one result record.

    A PDF that cannot be drawn (no Pango) is left out, and ``problem`` says so; the
    HTML is always written.
    """
    from adaptive_audit.rendering import RenderError, render_pdf, render_template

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
            files[folder / f"{name}.pdf"] = render_pdf(html)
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
