"""Judging extracted answers against a problem's checks (the grader's side).

:func:`grade_answers` compares the plain data that
:func:`~adaptive_audit.exercises.spec.extract_answers` produced with the expected
values and returns a :class:`~adaptive_audit.exercises.declarations.CheckResult` per
check.  It never runs the student's code.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping
from typing import Any

from adaptive_audit.exercises.comparison import (
    compare_answer,
    described_kind,
    miss_in_words,
    number_close,
)
from adaptive_audit.exercises.declarations import (
    Answer,
    Check,
    CheckResult,
    CheckStatus,
    Params,
    Problem,
)
from adaptive_audit.exercises.extraction import HOOK_REMOVED

__all__ = ["grade_answers"]

def _shown(value: Any) -> str:
    """``value`` as the revealed feedback (``grade --reveal``) prints it."""
    import numpy as np

    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=6)
    if isinstance(value, (list, tuple)) and value and isinstance(value[0], float):
        return "[" + ", ".join(f"{v:.6g}" for v in value) + "]"
    return str(value)


def grade_answers(problem: Problem, extracted: Mapping[str, Any], params: Params | None = None,
                  *, hidden: bool = True, reveal: bool = False) -> list[CheckResult]:
    """Judge ``extracted`` (from :func:`extract_answers`) against ``problem``'s checks.

    ``hidden=False`` runs only the public checks (what a student sees in the notebook).
    Messages say what is wrong and where to look, never the expected value; with
    ``reveal`` (``grade --reveal``, after the deadline) a failed check's message ends
    with it.
    """
    values = problem.resolve(params)
    results = []
    for check in problem.checks:
        if check.hidden and not hidden:
            continue

        def result(status: str, message: str, awarded: float = 0.0,
                   check: Check = check) -> CheckResult:
            return CheckResult(problem.number, check.id, check.answer, check.points, awarded,
                               CheckStatus(status), message, check.hidden)

        datas = {name: extracted.get(name, {"status": "missing"}) for name in check.reads}
        blocked = [(name, d["status"]) for name, d in datas.items() if d["status"] != "ok"]
        if blocked:
            name, status = blocked[0]
            results.append(result(status, f"`{name}` is {status}" if status != "missing"
                                  else f"`{name}` is not defined"))
            continue
        answer = problem.answer(check.answer)
        called = _library_calls(problem, check, datas)
        if called:
            name, entered = called
            # the names come from the call (its code's file and name, or the module an
            # error names), which the student's code chooses: a hidden check's message
            # shows none of them, or a call on a hidden input could spell that input out
            what = (f"`{name}` switched off the watch for library calls (sys.setprofile) "
                    "while it ran, which cannot be told apart from a library call"
                    if HOOK_REMOVED in entered else f"`{name}` calls the library "
                    + ("" if check.hidden else f"({', '.join(entered[:3])}) ")
                    + "for the graded quantity")
            results.append(result("failed", ("hidden check failed: " if check.hidden else "")
                                  + what + "; this part is yours to write (numpy, scipy, "
                                  "sympy), so it earns nothing as it is"))
            continue
        share = 0.0  # for a function: the share of inputs it is right on
        try:
            if check.accept is not None:
                ok, message = check.accept({n: d for n, d in datas.items()}, values)
            elif answer.kind == "function":
                ok, message, share = _compare_function(check, answer, datas[check.answer],
                                                       values)
            else:
                ok, message = compare_answer(check, answer, datas[check.answer],
                                       check.expected(values) if check.expected else None)
        except NotImplementedError:
            results.append(result("not attempted", f"`{check.answer}` is not attempted"))
            continue
        except Exception as error:  # an answer of a shape the comparison cannot take
            results.append(result("failed", f"`{check.answer}` could not be judged "
                                  f"({type(error).__name__}); check its kind and form"))
            continue
        if ok is None:
            results.append(result("not attempted", message))
            continue
        if not ok and check.diagnose is not None:
            try:
                extra = check.diagnose({n: d for n, d in datas.items()}, values)
            except Exception:  # a diagnosis is a courtesy: never a reason to fail
                extra = None
            if extra:
                message += f"; {extra}"
        if check.hidden:
            outcome = "passed" if ok else "partly passed" if share > 0 else "failed"
            message = f"hidden check {outcome}" + (
                f"; hint: {check.hint}" if check.hint and not ok else "")
        elif not ok and check.hint:
            message += f"; hint: {check.hint}"
        if not ok and reveal and check.expected is not None:
            with contextlib.suppress(Exception):
                message += f"; expected {_shown(check.expected(values))}"
        if not ok and share > 0:
            # partial credit: the share of the inputs on which the function is right
            results.append(result("partial", message, round(check.points * share, 6)))
            continue
        results.append(result("passed" if ok else "failed", message,
                              check.points if ok else 0.0))
    return results


def _library_calls(problem: Problem, check: Check, datas: Mapping[str, Any]
                   ) -> tuple[str, list[str]] | None:
    """The first answer ``check`` reads that must be implemented but called the
    library on this check's inputs, with the library functions it entered."""
    for name, data in datas.items():
        if not problem.answer(name).implement or data.get("type") != "function":
            continue
        outputs = data.get("value", {}).get(check.id)
        if not isinstance(outputs, list):
            continue
        entered = list(dict.fromkeys(f for out in outputs if isinstance(out, dict)
                                     for f in out.get("library", ())))
        if entered:
            return name, entered
    return None


def _compare_function(check: Check, answer: Answer, data: dict[str, Any], values: Params
                      ) -> tuple[bool | None, str, float]:
    if data.get("type") != "function":
        return False, f"`{answer.name}` is {described_kind(data)}; accepted: a function", 0.0
    outputs = data["value"].get(check.id)
    if outputs == "not attempted":
        return None, f"`{answer.name}` is not attempted", 0.0
    inputs = check.inputs(values) if check.inputs else []
    wants = check.expected(values) if check.expected else []
    if not isinstance(outputs, list) or len(outputs) != len(inputs):
        return False, f"`{answer.name}` was not evaluated on every input", 0.0
    failures, right_indices = [], []
    for index, (arguments, want, out) in enumerate(zip(inputs, wants, outputs)):
        call = f"{answer.name}({', '.join(repr(a) for a in arguments)})"
        got = out.get("value")
        if out.get("type") == "array" and isinstance(got, list) and len(got) == 1:
            out = {**out, "type": "number"}  # an array of one element, as minimize's .x
            got = got[0]
        if out.get("status") != "ok":
            failures.append(f"{call} raised {out.get('value')}")
        elif out.get("type") == "number" and isinstance(got, str) and \
                math.isinf(float(want)) and float(got) == float(want):
            right_indices.append(index)  # math.inf where the answer is "never"
            continue
        elif out.get("type") != "number" or isinstance(got, str):
            failures.append(f"{call} returned {described_kind(out)}, not a finite number")
        elif not number_close(got, float(want), check, answer):
            # an implemented answer gets no direction: a student could bisect on it
            failures.append(f"{call} is not within the tolerance" if answer.implement
                            else f"{call} {miss_in_words(got, float(want))}")
        else:
            right_indices.append(index)
    if failures:
        right = len(inputs) - len(failures)
        # inputs where a trivial answer is right earn no share on their own: with none
        # of the others right, nothing
        trivial = set(check.trivial(values)) if check.trivial else set()
        share = right / len(inputs) if any(i not in trivial for i in right_indices) else 0.0
        return False, f"{right} of {len(inputs)} input(s) right; " + "; ".join(failures[:3]), \
            share
    return True, f"{len(inputs)} input(s) right", 1.0
