"""Comparing one extracted answer with its expected value, kind by kind.

Every message says what is wrong and where to look, never the expected value: for a
number the sign, the direction and a coarse size of the miss
(:func:`miss_in_words`); for a choice, whether it is one of the options (after
:func:`normalize_choice`); for a set of basis terms, which do not belong and how
many are missing; for an expression, its sign, a constant factor, or which symbols
the wrong part involves.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from adaptive_audit.exercises.expressions import (
    parse_srepr,
    parse_term,
    same_expression,
    same_term,
)

if TYPE_CHECKING:
    from adaptive_audit.exercises.declarations import Answer, Check

__all__ = ["ACCEPTED", "compare_answer", "described_kind", "miss_in_words",
           "normalize_choice", "number_close"]

def number_close(got: Any, want: float, check: Check, answer: Answer | None = None) -> bool:
    """Whether ``got`` is ``want`` to the answer's declared precision, else the check's."""
    rel, tolerance = (answer.tolerance if answer is not None and answer.tolerance
                      else (check.rel, check.abs))
    return isinstance(got, float) and math.isfinite(got) and \
        abs(got - want) <= tolerance + rel * abs(want)


#: What each extracted type is, in a sentence.
_GIVEN = {"number": "a number", "string": "a string", "boolean": "a boolean",
          "sequence": "a list or set", "array": "an array", "expression": "a sympy expression",
          "function": "a function", "not callable": "a value that is not a function"}

#: What each kind of answer accepts, in a sentence.
ACCEPTED = {
    "number": "a finite number: int, float, a numpy scalar, an array of one element, or a "
              "sympy number",
    "boolean": "True or False (also numpy and sympy booleans)",
    "choice": "one of the listed options, as a string",
    "set": "a list, tuple, set or frozenset of strings",
    "array": "a numpy array, a nested list or a numeric sympy Matrix",
    "expression": "a sympy expression",
    "function": "a function",
}


def described_kind(data: Mapping[str, Any]) -> str:
    kind = data.get("type")
    if kind == "unsupported":
        return f"a {data.get('value')}"
    if kind == "number" and isinstance(data.get("value"), str):
        return f"the non-finite number {data['value']}"
    return _GIVEN.get(str(kind), f"a {kind}")


def _wrong_kind(answer: Answer, data: Mapping[str, Any]) -> tuple[bool, str]:
    return False, f"`{answer.name}` is {described_kind(data)}; accepted: {ACCEPTED[answer.kind]}"


def miss_in_words(got: float, want: float) -> str:
    """How far ``got`` is from ``want``, in words that do not give ``want`` away.

    The sign, the direction and a coarse size: within 10 %, 10 to 50 %, a factor of
    1.5 to 3, or more than 3.
    """
    if want == 0:
        return "is not right (it should vanish)" if got != 0 else "is right"
    if got == 0:
        return "is zero, and it should not be"
    if (got > 0) != (want > 0):
        return "has the wrong sign"
    factor = max(got / want, want / got)
    direction = "too large" if abs(got) > abs(want) else "too small"
    if factor < 1.1:
        size = "slightly (by less than 10 %)"
    elif factor < 1.5:
        size = "by 10 to 50 %"
    elif factor < 3:
        size = "by a factor of 1.5 to 3"
    else:
        size = "by more than a factor of 3"
    return f"is {direction} {size}"


def normalize_choice(text: str) -> str:
    """A choice as compared: lower case, without parentheses' contents, letters and
    digits only (``"Adaptive back-stepping (Ch. 17)."`` -> ``"adaptivebackstepping"``)."""
    text = re.sub(r"\([^)]*\)", "", text.lower())
    return re.sub(r"[^a-z0-9]", "", text)


def _choice(answer: Answer, got: str, want: Any) -> tuple[bool, str]:
    normal = normalize_choice(got)
    known = {normalize_choice(o): o for o in answer.options}
    known.update({normalize_choice(a): o for a, o in answer.synonyms.items()})
    if normal not in known:
        return False, f"{got[:60]!r} is not one of the options: {', '.join(answer.options)}"
    if known[normal] == want:
        return True, f"`{answer.name}` is right"
    return False, f"{known[normal]!r} is not the right option"


def _set(answer: Answer, items: list[str], want: Any) -> tuple[bool, str]:
    wanted = [parse_term(w) for w in want]
    unknown, matched, wrong, twice = [], set(), [], False
    for item in items:
        try:
            term = parse_term(item)
        except ValueError:
            unknown.append(item)
            continue
        hit = next((i for i, w in enumerate(wanted) if same_term(term, w)), None)
        if hit is None:
            wrong.append(item)
        elif hit in matched:
            twice = True
        else:
            matched.add(hit)
    if unknown:
        return False, f"cannot read {', '.join(repr(u[:30]) for u in unknown)} as a function " \
                      "of x (write it as in Python or sympy, e.g. sin(x) or x*abs(x))"
    notes = [f"{w!r} is not one of them" for w in wrong]
    if len(matched) < len(wanted):
        missing = len(wanted) - len(matched)
        notes.append(f"{missing} {'is' if missing == 1 else 'are'} missing")
    if twice or len(items) != len(set(items)):
        notes.append("a term is listed twice")
    return not notes, "; ".join(notes) or "the right terms"


def _expression(check: Check, answer: Answer, data: Mapping[str, Any], want: Any
                ) -> tuple[bool, str]:
    import sympy

    kind, got = data.get("type"), data.get("value")
    if kind == "number" and not isinstance(got, str):
        expression = sympy.Float(got)
    elif kind == "expression":
        try:
            expression = parse_srepr(got)
        except (ValueError, SyntaxError, TypeError) as error:
            return False, f"could not read `{answer.name}` ({error})"
    else:
        return _wrong_kind(answer, data)
    if not isinstance(expression, sympy.Expr):
        return False, f"`{answer.name}` is a sympy {type(expression).__name__}; accepted: " \
                      f"{ACCEPTED['expression']}"
    allowed = set(answer.symbols)
    extra = sorted(s.name for s in expression.free_symbols if s.name not in allowed)
    if extra:
        return False, f"uses symbols {', '.join(extra)}; allowed: {', '.join(sorted(allowed))}"
    target = sympy.sympify(want)
    # Compare by name: the student's symbols may carry other assumptions.
    plain = {s: sympy.Symbol(s.name) for s in expression.free_symbols | target.free_symbols}
    expression, target = expression.xreplace(plain), target.xreplace(plain)
    if same_expression(expression, target):
        return True, f"`{answer.name}` is right"
    if target != 0 and same_expression(expression, -target):
        return False, f"`{answer.name}` has the wrong sign overall"
    ratio = sympy.simplify(expression / target) if target != 0 else None
    if ratio is not None and ratio.is_number:
        return False, f"`{answer.name}` is off by a constant factor"
    difference = sympy.simplify(sympy.expand(expression - target))
    involved = sorted(s.name for s in difference.free_symbols)
    where = f"the part that involves {', '.join(involved)}" if involved else "a constant term"
    return False, f"`{answer.name}` is not right: {where} differs"


def compare_answer(check: Check, answer: Answer, data: dict[str, Any], want: Any
             ) -> tuple[bool, str]:
    """Whether the extracted ``data`` is ``want``, and a message that never shows ``want``."""
    import numpy as np

    kind, got = data.get("type"), data.get("value")
    if answer.kind == "number" and kind == "array" and len(got) == 1:
        kind, got = "number", got[0]  # an array of one element, as fsolve returns
    if answer.kind == "number":
        if kind != "number" or isinstance(got, str):
            return _wrong_kind(answer, data)
        ok = number_close(got, float(want), check, answer)
        return ok, f"`{answer.name}` is right" if ok else \
            f"`{answer.name}` {miss_in_words(got, float(want))}"
    if answer.kind == "boolean":
        if kind != "boolean":
            return _wrong_kind(answer, data)
        ok = got is bool(want)
        return ok, f"`{answer.name}` is {'right' if ok else 'not right'}"
    if answer.kind == "choice":
        if kind != "string":
            return _wrong_kind(answer, data)
        return _choice(answer, got, want)
    if answer.kind == "set":
        if kind not in ("sequence", "string"):
            return _wrong_kind(answer, data)
        return _set(answer, [got] if kind == "string" else list(got), want)
    if answer.kind == "array":
        target = np.asarray(want, dtype=float)
        if kind != "array" or any(isinstance(v, str) for v in got):
            return _wrong_kind(answer, data)
        values = np.asarray(got, dtype=float).reshape(data["shape"])
        if values.shape != target.shape:
            return False, f"`{answer.name}` has shape {values.shape}; it should have shape " \
                          f"{target.shape}"
        rel, tolerance = answer.tolerance or (check.rel, check.abs)
        close = np.abs(values - target) <= tolerance + rel * np.abs(target)
        if close.all():
            return True, f"`{answer.name}` is right"
        wrong = []
        for index in zip(*np.nonzero(~close)):
            where = tuple(int(i) for i in index)
            wrong.append(f"entry {where} {miss_in_words(values[index], target[index])}")
        return False, "; ".join(wrong[:4])
    if answer.kind == "expression":
        return _expression(check, answer, data, want)
    raise ValueError(f"cannot compare kind {answer.kind}")
