"""How an exercise's answers are declared, extracted and compared.

A :class:`Problem` names what the student must produce (:class:`Answer`: a name and
a kind) and how it is judged (:class:`Check`: points, a comparison, and whether
it is public).  Expected values are functions of the problem's parameters, never
typed in.  Grading happens in two steps that may run in different processes:

1. :func:`extract_answers` reads the declared names from a namespace (a notebook's
   globals) and turns each into plain JSON data: numbers, nested lists, strings,
   booleans, sympy expressions as ``srepr`` text, and functions as their values on
   the check's inputs.
2. :func:`grade_answers` compares that data with the expected values and returns a
   :class:`CheckResult` per check.  It never runs the student's code.

This module is the front: the declarations live in
:mod:`~adaptive_audit.exercises.declarations`, the safe reading of expressions in
:mod:`~adaptive_audit.exercises.expressions`, the comparison of one answer in
:mod:`~adaptive_audit.exercises.comparison` and the judging of a problem's checks in
:mod:`~adaptive_audit.exercises.judging`; every name is importable from here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from adaptive_audit.exercises.comparison import ACCEPTED, miss_in_words, normalize_choice
from adaptive_audit.exercises.declarations import (
    CHECK_STATUS_TEXT,
    KINDS,
    NOT_ATTEMPTED,
    Answer,
    Check,
    CheckResult,
    CheckStatus,
    Params,
    Problem,
)
from adaptive_audit.exercises.expressions import parse_srepr, parse_term
from adaptive_audit.exercises.extraction import extract_from_request, library_root
from adaptive_audit.exercises.judging import grade_answers

__all__ = ["KINDS", "ACCEPTED", "Answer", "Check", "Problem", "CheckResult", "CheckStatus",
           "CHECK_STATUS_TEXT", "NOT_ATTEMPTED",
           "Params", "answer_request", "extract_from_request", "extract_answers",
           "grade_answers", "parse_srepr", "parse_term", "normalize_choice", "miss_in_words"]


def answer_request(problem: Problem, params: Params | None = None, *, hidden: bool = True
                   ) -> dict[str, Any]:
    """What to read from a namespace for ``problem``, as plain data.

    ``{"answers": [{"name", "kind"}], "calls": {answer: {check id: [arguments]}}}``:
    the inputs of hidden checks are included (as data only) when ``hidden``.
    """
    values = problem.resolve(params)
    calls: dict[str, dict[str, list[list[Any]]]] = {}
    for check in problem.checks:
        if check.inputs is None or (check.hidden and not hidden):
            continue
        calls.setdefault(check.answer, {})[check.id] = [list(a) for a in check.inputs(values)]
    return {"answers": [{"name": a.name, "kind": a.kind, "implement": a.implement}
                        for a in problem.answers], "calls": calls,
            # which calls a grader makes only after the public ones are in
            "hidden": sorted(c.id for c in problem.checks if c.hidden and c.id in
                             {i for named in calls.values() for i in named}),
            # where the library lives, from this side: a notebook cannot move it
            "library_root": library_root()}


def extract_answers(problem: Problem, namespace: Mapping[str, Any],
                    params: Params | None = None, *, hidden: bool = True
                    ) -> dict[str, Any]:
    """Read ``problem``'s answers from ``namespace`` as plain data (in this process)."""
    return extract_from_request(namespace, answer_request(problem, params, hidden=hidden))
