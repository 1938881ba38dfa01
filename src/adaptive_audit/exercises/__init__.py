"""The exercise set of Section 18, its checks, and the student-side helpers.

In a notebook::

    from adaptive_audit.exercises import answer, check, describe, parameters

    print(describe(2))                            # the problem, with your variant's numbers
    values = parameters(2, EXERCISE_PARAMETERS)   # the problem's (or variant's) numbers
    with answer("rho"):
        ...                                       # the student's code; a stub raises
                                                  # NotImplementedError, caught here
    check(2, globals())                           # the public checks, with messages

:func:`problems` is the machine-readable declaration (answers, kinds, points,
tolerances), joined to the public checks' judging; :func:`manifest` writes the
declaration as JSON, without expected values.  :func:`check` runs only the public
checks.  The hidden checks are the instructor's, in a separate package
(``adaptive_audit_instructor``) that this one does not contain: the grader loads them
(:func:`instructor_module`) and runs them outside the student's kernel
(:mod:`adaptive_audit.grading`); :func:`grade` runs them too where the instructor's
material is installed, for tests and instructors.
"""

from __future__ import annotations

import functools
import os
import sys
import textwrap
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
           "problem", "problems", "answer_key_available", "instructor_available",
           "instructor_module", "InstructorMaterialMissingError", "INSTRUCTOR_VARIABLE",
           "extract_answers", "grade_answers"]


#: The environment variable that points at the instructor's material: a folder that
#: holds the ``adaptive_audit_instructor`` package (or is it).
INSTRUCTOR_VARIABLE = "ADAPTIVE_AUDIT_INSTRUCTOR"


class InstructorMaterialMissingError(ImportError):
    """The hidden checks were asked for where the instructor's material is absent."""


def instructor_module(name: str) -> Any:
    """``adaptive_audit_instructor.<name>`` (``hidden``, ``discrimination``, ...).

    Found where :data:`INSTRUCTOR_VARIABLE` points (``adaptive-audit grade
    --instructor PATH`` sets it), else wherever it is installed.

    Raises
    ------
    InstructorMaterialMissingError
        Where it is neither: a student's install, or the grader's sandbox.
    """
    import importlib
    from pathlib import Path

    where = os.environ.get(INSTRUCTOR_VARIABLE)
    if where:
        folder = Path(where).expanduser().resolve()
        parent = folder.parent if folder.name == "adaptive_audit_instructor" else folder
        if not (parent / "adaptive_audit_instructor" / "__init__.py").is_file():
            raise InstructorMaterialMissingError(
                f"{INSTRUCTOR_VARIABLE}={where}: no adaptive_audit_instructor package there; "
                "give the folder that holds it (the course repository's instructor/).")
        if str(parent) not in sys.path:
            sys.path.insert(0, str(parent))
    try:
        return importlib.import_module(f"adaptive_audit_instructor.{name}")
    except ModuleNotFoundError as error:
        if error.name not in ("adaptive_audit_instructor",
                              f"adaptive_audit_instructor.{name}"):
            raise
        raise InstructorMaterialMissingError(
            "the hidden checks are the instructor's and this install has none: install "
            "them (pip install ./instructor in the course repository) or point "
            f"{INSTRUCTOR_VARIABLE} (grade --instructor PATH) at them.") from None


@functools.cache
def problems(*, hidden: bool = True) -> tuple[Problem, ...]:
    """Every problem, its declared checks joined to their judging functions.

    With ``hidden``, the instructor's hidden checks are appended to each (see
    :func:`instructor_module`; :class:`InstructorMaterialMissingError` where they are
    absent).  Where the public judging is absent too (the package the grader's
    sandbox shows a submission's kernel), the checks come without it, and
    :func:`check` says it cannot judge.
    """
    import dataclasses

    from adaptive_audit.exercises.catalog import public_problems

    declared = public_problems()
    try:
        from adaptive_audit.exercises.public import PUBLIC_KEY
    except ImportError:  # the grader's sandbox: nothing to judge with, hidden or not
        return declared
    public = tuple(dataclasses.replace(p, checks=tuple(
        dataclasses.replace(c, **PUBLIC_KEY[p.number][c.id]) for c in p.checks))
        for p in declared)
    if not hidden:
        return public
    hidden_checks = instructor_module("hidden").HIDDEN_CHECKS
    return tuple(dataclasses.replace(p, checks=p.checks + hidden_checks.get(p.number, ()))
                 for p in public)


def answer_key_available() -> bool:
    """Whether this install can judge the public checks (not so in the grader's sandbox)."""
    import importlib.util

    return importlib.util.find_spec("adaptive_audit.exercises.public") is not None


def instructor_available() -> bool:
    """Whether the instructor's hidden checks can be loaded here."""
    try:
        instructor_module("hidden")
    except InstructorMaterialMissingError:
        return False
    return True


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

    Raises
    ------
    ValueError
        For a problem that does not exist, or an override outside the declared
        ranges (see :meth:`Problem.resolve`).
    """
    chosen = dict(overrides or {})
    for key in chosen:
        if str(key) not in {str(p.number) for p in problems(hidden=False)}:
            raise ValueError(f"EXERCISE_PARAMETERS names problem {key!r}; the problems are "
                             f"{', '.join(str(p.number) for p in problems(hidden=False))}.")
    values = chosen.get(number, chosen.get(str(number), {}))
    if not isinstance(values, Mapping):
        raise ValueError(f"EXERCISE_PARAMETERS[{number!r}] must map names to numbers; got "
                         f"{type(values).__name__}.")
    return problem(number, hidden=False).resolve(values)


def _as_seen_by_students(number: int) -> Problem:
    """Problem ``number`` with its hidden checks where they can be read, else without
    them (a student's install, the grader's sandbox): their points are declared."""
    try:
        return problem(number)
    except ImportError:
        return problem(number, hidden=False)


def describe(number: int, overrides: Mapping[Any, Mapping[str, float]] | None = None) -> str:
    """Problem ``number`` as the student reads it, with their own numbers.

    The statement with the variant's parameters filled in, then each answer: name,
    kind, what it is (the options of a choice, the symbols of an expression) and its
    points.  Without ``overrides``, the caller's ``EXERCISE_PARAMETERS`` is used, so
    ``describe(2)`` in an assigned notebook shows that student's variant.
    """
    if overrides is None:
        overrides = sys._getframe(1).f_globals.get("EXERCISE_PARAMETERS") or {}
    item = _as_seen_by_students(number)
    values = parameters(number, overrides)
    lines = [f"Problem {number}: {item.title} ({item.section}), {item.points:g} points"]
    if item.statement:
        lines.append(textwrap.fill(item.text(values), width=88, initial_indent="  ",
                                   subsequent_indent="  "))
    if values:
        lines.append("  your numbers: " + ", ".join(f"{k} = {v:g}" for k, v in values.items()))
    lines.append("  define:")
    for a in item.answers:
        public = sum(c.points for c in item.checks if a.name == c.answer and not c.hidden)
        hidden = item.hidden_points_of(a.name)
        extra = f" in {', '.join(a.symbols)}" if a.symbols else ""
        if a.options:
            extra = "; one of: " + ", ".join(a.options)
        if a.precision:
            extra += f"; {a.precision}"
        lines.append(f"    {a.name} ({a.kind}): {a.description}{extra}; {public:g} pt public"
                     + (f" + {hidden:g} pt hidden" if hidden else ""))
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
        defined = [n for n in self.names if n in self._namespace and
                   self._namespace[n] is not NOT_ATTEMPTED]
        missing = [n for n in self.names if n not in defined]
        for name in missing:
            self._namespace[name] = NOT_ATTEMPTED
        print(f"not attempted yet: {', '.join(missing)}"
              + (f"; defined, and checked as they are: {', '.join(defined)}" if defined else ""))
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
        heading = f"Problem {self.problem.number} ({self.problem.title}), public checks"
        lines = [f"{heading}: {self.score:g} / {self.points:g} points" if self.points else
                 f"{heading} of form and properties, for no points (the values are judged "
                 "after submission)"]
        for r in self.results:
            lines.append(f"  [{marks[r.status]}] {r.check} ({r.points:g} pt): {r.message}")
        hidden = self.problem.points_hidden
        if hidden:
            lines.append(f"  + {hidden:g} points of hidden checks, graded after submission")
        return "\n".join(lines)


def check(number: int, namespace: Mapping[str, Any]) -> ProblemReport:
    """Run problem ``number``'s public checks on the answers in ``namespace``.

    Hidden checks are not run here; the report says how many points they hold.
    """
    full = _as_seen_by_students(number)
    if not answer_key_available():
        return ProblemReport(full, (), "not checked here (this install cannot judge the "
                             "checks, as in the grader's sandbox); the grader judges your "
                             "answers")
    public = problem(number, hidden=False)
    params = namespace.get("EXERCISE_PARAMETERS") or {}
    values = parameters(number, params)
    extracted = extract_answers(public, namespace, values, hidden=False)
    results = grade_answers(public, extracted, values, hidden=False)
    return ProblemReport(full, tuple(results))


def grade(namespace: Mapping[str, Any], overrides: Mapping[Any, Mapping[str, float]] | None
          = None, *, hidden: bool = True, reveal: bool = False) -> list[CheckResult]:
    """Every check of every problem on ``namespace`` (for tests and instructors).

    With ``hidden``, needs the instructor's hidden checks (see
    :func:`instructor_module`); ``reveal`` adds the expected value to each failed
    check's message.
    """
    results = []
    for item in problems(hidden=hidden):
        values = parameters(item.number, overrides)
        extracted = extract_answers(item, namespace, values, hidden=hidden)
        results += grade_answers(item, extracted, values, hidden=hidden, reveal=reveal)
    return results


def manifest(overrides: Mapping[Any, Mapping[str, float]] | None = None, *,
             hidden: bool = False) -> dict[str, Any]:
    """The problems as JSON-ready data: statements, answers, kinds, options, points.

    No expected value and no check input is included, public or hidden: the
    manifest is safe to hand to students.  Hidden checks are listed (points,
    description) only when ``hidden``.
    """
    listing = []
    for item in problems(hidden=hidden):
        values = parameters(item.number, overrides)
        checks = [{"id": c.id, "answer": c.answer, "points": c.points,
                   "description": c.description, "hidden": c.hidden,
                   "comparison": "property" if c.accept else item.answer(c.answer).kind,
                   "rel": c.rel, "abs": c.abs, "hint": c.hint} for c in item.checks]
        listing.append({"number": item.number, "title": item.title, "section": item.section,
                        "statement": item.text(values), "parameters": values,
                        "ranges": {k: list(v) for k, v in item.ranges.items()},
                        "points": item.points,
                        "answers": [{"name": a.name, "kind": a.kind,
                                     "description": a.description, "precision": a.precision,
                                     "symbols": list(a.symbols), "options": list(a.options)}
                                    for a in item.answers],
                        "checks": checks})
    return {"problems": listing}
