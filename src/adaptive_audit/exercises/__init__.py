"""The exercise set of Section 18, its checks, and the student-side helpers.

In a notebook::

    from adaptive_audit.exercises import answer, check, parameters

    values = parameters(2, EXERCISE_PARAMETERS)   # the problem's (or variant's) numbers
    with answer("rho", "best_epsilon"):
        ...                                       # the student's code; a stub raises
                                                  # NotImplementedError, caught here
    check(2, globals())                           # the public checks, with messages

:func:`problems` is the machine-readable declaration (answers, kinds, points,
tolerances, expected values computed from the parameters); :func:`manifest`
writes it as JSON.  :func:`grade` runs every check, hidden ones included, in the
calling process, on answers extracted as data.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from adaptive_audit.exercises.spec import (
    KINDS,
    NOT_ATTEMPTED,
    Answer,
    Check,
    CheckResult,
    Problem,
    extract_answers,
    grade_answers,
)

__all__ = ["KINDS", "NOT_ATTEMPTED", "Answer", "Check", "CheckResult", "Problem",
           "ProblemReport", "answer", "check", "describe", "grade", "manifest", "parameters",
           "problem", "problems", "answer_key_available", "extract_answers", "grade_answers"]


@functools.cache
def problems(*, hidden: bool = True) -> tuple[Problem, ...]:
    """Every problem, its declared checks joined to the answer key.

    With ``hidden``, the hidden checks are appended to each.  Where the answer key
    is absent (the package the grader's sandbox shows a submission's kernel), the
    checks come without expected values, and :func:`check` says it cannot judge.
    """
    import dataclasses

    from adaptive_audit.exercises.catalog import public_problems

    declared = public_problems()
    try:
        from adaptive_audit.exercises.key import PUBLIC_KEY
    except ImportError:
        return declared
    public = tuple(dataclasses.replace(p, checks=tuple(
        dataclasses.replace(c, **PUBLIC_KEY[p.number][c.id]) for c in p.checks))
        for p in declared)
    if not hidden:
        return public
    from adaptive_audit.exercises.hidden import HIDDEN_CHECKS

    return tuple(dataclasses.replace(p, checks=p.checks + HIDDEN_CHECKS.get(p.number, ()))
                 for p in public)


def answer_key_available() -> bool:
    """Whether this install carries the answer key (not so in the grader's sandbox)."""
    import importlib.util

    return importlib.util.find_spec("adaptive_audit.exercises.key") is not None


def problem(number: int, *, hidden: bool = True) -> Problem:
    """Problem ``number`` (1 to 9).

    Raises
    ------
    ValueError
        For a number that is not a problem.
    """
    for item in problems(hidden=hidden):
        if item.number == number:
            return item
    allowed = ", ".join(str(p.number) for p in problems(hidden=False))
    raise ValueError(f"there is no problem {number!r}; the problems are {allowed}.")


def parameters(number: int, overrides: Mapping[Any, Mapping[str, float]] | None = None
               ) -> dict[str, float]:
    """Problem ``number``'s parameters: the defaults, or a variant's from ``overrides``.

    ``overrides`` maps problem numbers (int or str) to parameter values, as the
    ``EXERCISE_PARAMETERS`` cell of a student's variant does.
    """
    chosen = dict(overrides or {})
    values = chosen.get(number, chosen.get(str(number), {}))
    return problem(number, hidden=False).resolve(values)


def _as_seen_by_students(number: int) -> Problem:
    """Problem ``number`` with its hidden checks where they can be read (their points
    are shown), without them where the grader's sandbox hides them."""
    try:
        return problem(number)
    except ImportError:
        return problem(number, hidden=False)


def describe(number: int) -> str:
    """What problem ``number`` asks for: each answer's name, kind and points."""
    item = _as_seen_by_students(number)
    lines = [f"Problem {number}: {item.title} ({item.section}), {item.points:g} points"]
    values = parameters(number)
    if values:
        lines.append("  parameters: " + ", ".join(f"{k} = {v:g}" for k, v in values.items()))
    for a in item.answers:
        public = sum(c.points for c in item.checks if a.name in c.reads and not c.hidden)
        hidden = sum(c.points for c in item.checks if a.name in c.reads and c.hidden)
        symbols = f" in {', '.join(a.symbols)}" if a.symbols else ""
        lines.append(f"  {a.name} ({a.kind}{symbols}): {a.description}; "
                     f"{public:g} pt public" + (f" + {hidden:g} pt hidden" if hidden else ""))
    return "\n".join(lines)


class answer:  # noqa: N801 - used as `with answer(...)`, like a function
    """Run a student's answer cell; a stub's ``NotImplementedError`` is caught.

    On that exception every name in ``names`` not yet defined is set to
    :data:`NOT_ATTEMPTED` in the cell's namespace and a line says so; any other
    exception propagates as usual.
    """

    def __init__(self, *names: str) -> None:
        if not names:
            raise ValueError("answer() needs the names the cell defines.")
        self.names = names
        self._namespace: dict[str, Any] = sys._getframe(1).f_globals

    def __enter__(self) -> answer:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: Any) -> bool:
        if kind is None or not issubclass(kind, NotImplementedError):
            return False
        for name in self.names:
            self._namespace.setdefault(name, NOT_ATTEMPTED)
        print(f"not attempted yet: {', '.join(self.names)}")
        return True


@dataclass(frozen=True)
class ProblemReport:
    """What :func:`check` found, shown as text in a notebook."""

    problem: Problem
    results: tuple[CheckResult, ...]
    note: str = ""

    @property
    def score(self) -> float:
        return sum(r.awarded for r in self.results)

    @property
    def points(self) -> float:
        return sum(r.points for r in self.results)

    def __repr__(self) -> str:
        marks = {"passed": "PASS", "partial": "PART", "failed": "FAIL",
                 "not attempted": "TODO", "missing": "MISSING", "error": "ERROR"}
        if self.note:
            return f"Problem {self.problem.number} ({self.problem.title}): {self.note}"
        lines = [f"Problem {self.problem.number} ({self.problem.title}), public checks: "
                 f"{self.score:g} / {self.points:g} points"]
        for r in self.results:
            lines.append(f"  [{marks[r.status]}] {r.check} ({r.points:g} pt): {r.message}")
        hidden = sum(c.points for c in self.problem.checks if c.hidden)
        if hidden:
            lines.append(f"  + {hidden:g} points of hidden checks, graded after submission")
        return "\n".join(lines)


def check(number: int, namespace: Mapping[str, Any]) -> ProblemReport:
    """Run problem ``number``'s public checks on the answers in ``namespace``.

    Hidden checks are not run here; the report says how many points they hold.
    """
    full = _as_seen_by_students(number)
    if not answer_key_available():
        return ProblemReport(full, (), "not checked here (this install has no answer key, "
                             "as in the grader's sandbox); the grader judges your answers")
    public = problem(number, hidden=False)
    params = namespace.get("EXERCISE_PARAMETERS") or {}
    values = parameters(number, params)
    extracted = extract_answers(public, namespace, values, hidden=False)
    results = grade_answers(public, extracted, values, hidden=False)
    return ProblemReport(full, tuple(results))


def grade(namespace: Mapping[str, Any], overrides: Mapping[Any, Mapping[str, float]] | None
          = None, *, hidden: bool = True) -> list[CheckResult]:
    """Every check of every problem on ``namespace`` (for tests and instructors)."""
    results = []
    for item in problems(hidden=hidden):
        values = parameters(item.number, overrides)
        extracted = extract_answers(item, namespace, values, hidden=hidden)
        results += grade_answers(item, extracted, values, hidden=hidden)
    return results


def manifest(overrides: Mapping[Any, Mapping[str, float]] | None = None, *,
             hidden: bool = False) -> dict[str, Any]:
    """The checks as JSON-ready data: answers, kinds, points, tolerances, expected values.

    Hidden checks are listed (points, description) only when ``hidden``; their
    expected values are never included.
    """
    import numpy as np
    import sympy

    def plain(value: Any) -> Any:
        if isinstance(value, sympy.Basic):
            return {"srepr": sympy.srepr(value), "text": str(value)}
        if isinstance(value, np.ndarray):
            return value.tolist()
        if isinstance(value, tuple):
            return list(value)
        return value

    listing = []
    for item in problems(hidden=hidden):
        values = parameters(item.number, overrides)
        checks = []
        for c in item.checks:
            entry: dict[str, Any] = {"id": c.id, "answer": c.answer, "points": c.points,
                                     "description": c.description, "hidden": c.hidden,
                                     "comparison": "property" if c.accept else
                                     item.answer(c.answer).kind,
                                     "rel": c.rel, "abs": c.abs}
            if not c.hidden and c.expected is not None:
                entry["expected"] = plain(c.expected(values))
            if not c.hidden and c.inputs is not None:
                entry["inputs"] = [list(a) for a in c.inputs(values)]
            checks.append(entry)
        listing.append({"number": item.number, "title": item.title, "section": item.section,
                        "parameters": values, "ranges": {k: list(v) for k, v in
                                                         item.ranges.items()},
                        "points": item.points,
                        "answers": [{"name": a.name, "kind": a.kind,
                                     "description": a.description,
                                     "symbols": list(a.symbols)} for a in item.answers],
                        "checks": checks})
    return {"problems": listing}
