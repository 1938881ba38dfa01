"""Public checks of an answer's form: what can be checked without knowing the answer.

Where no property of the answer can be checked without its value (a number, a
yes/no, a choice, a set of terms), the public check says only whether the answer
has the declared form: its kind, that it is finite, a sign or a range the statement
itself gives, a shape.  Its value is judged by a hidden check after submission, so the
public feedback is the same for every answer of the right form and cannot be
followed to the value.  These checks carry no points.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from adaptive_audit.exercises.comparison import ACCEPTED, described_kind, normalize_choice
from adaptive_audit.exercises.declarations import Params
from adaptive_audit.exercises.expressions import parse_term, same_term

__all__ = ["JUDGED_LATER", "number_form", "boolean_form", "choice_form", "set_form",
           "array_form", "function_form", "read_number"]

#: How a form check that passed ends its message.
JUDGED_LATER = "its value is judged after submission"

Accept = Callable[[dict[str, Any], Params], tuple[bool, str]]


def read_number(data: dict[str, Any]) -> float | None:
    """The finite number in extracted ``data`` (an array of one element counts), or None."""
    kind, value = data.get("type"), data.get("value")
    if kind == "array" and isinstance(value, list) and len(value) == 1:
        kind, value = "number", value[0]
    if kind != "number" or isinstance(value, str) or not math.isfinite(value):
        return None
    return float(value)


def number_form(name: str, *, positive: bool = False,
                limits: Callable[[Params], tuple[float, float]] | None = None,
                what: str = "") -> Accept:
    """A finite number; with ``positive``, above zero; with ``limits(params)``, inside
    the open interval the statement gives (``what`` names it in the message)."""
    def accept(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
        number = read_number(datas[name])
        if number is None:
            return False, f"`{name}` is {described_kind(datas[name])}; accepted: " \
                          f"{ACCEPTED['number']}"
        if positive and not number > 0:
            return False, f"`{name}` must be positive"
        if limits is not None:
            low, high = limits(values)
            if not low < number < high:
                return False, f"`{name}` must lie inside {what}"
        return True, f"`{name}` has the right form; {JUDGED_LATER}"
    return accept


def boolean_form(name: str) -> Accept:
    """True or False: the same message for both."""
    def accept(datas: dict[str, Any], _: Params) -> tuple[bool, str]:
        if datas[name].get("type") != "boolean":
            return False, f"`{name}` is {described_kind(datas[name])}; accepted: " \
                          f"{ACCEPTED['boolean']}"
        return True, f"`{name}` is a boolean; {JUDGED_LATER}"
    return accept


def choice_form(number: int, name: str) -> Accept:
    """One of the answer's options (or a declared synonym): the same message for all."""
    def accept(datas: dict[str, Any], _: Params) -> tuple[bool, str]:
        from adaptive_audit.exercises.catalog import public_problems

        answer = next(p for p in public_problems() if p.number == number).answer(name)
        data = datas[name]
        if data.get("type") != "string":
            return False, f"`{name}` is {described_kind(data)}; accepted: {ACCEPTED['choice']}"
        known = {normalize_choice(o) for o in answer.options} | {
            normalize_choice(s) for s in answer.synonyms}
        if normalize_choice(data["value"]) not in known:
            return False, (f"{data['value'][:60]!r} is not one of the options: "
                           f"{', '.join(answer.options)}")
        return True, f"`{name}` is one of the options; which one is judged after submission"
    return accept


def set_form(name: str) -> Accept:
    """Strings that each read as a function of ``x``, no term listed twice (compared as
    expressions up to a constant factor, so ``x|x|``, ``x*abs(x)`` and ``2 x|x|`` are
    the same term)."""
    def accept(datas: dict[str, Any], _: Params) -> tuple[bool, str]:
        data = datas[name]
        if data.get("type") not in ("sequence", "string"):
            return False, f"`{name}` is {described_kind(data)}; accepted: {ACCEPTED['set']}"
        items = [data["value"]] if data["type"] == "string" else list(data["value"])
        if not items:
            return False, f"`{name}` is empty"
        terms, unknown = [], []
        for item in items:
            try:
                terms.append(parse_term(item))
            except ValueError:
                unknown.append(item)
        if unknown:
            return False, (f"cannot read {', '.join(repr(u[:30]) for u in unknown)} as a "
                           "function of x (write it as in Python or sympy, e.g. sin(x) or "
                           "x*abs(x))")
        for i, first in enumerate(terms):
            for later in terms[i + 1:]:
                if same_term(first, later):
                    return False, f"`{name}` lists a term twice (in two spellings or one)"
        return True, f"`{name}` reads as {len(terms)} distinct function(s) of x; " \
                     f"{JUDGED_LATER}"
    return accept


def array_form(name: str, shape: tuple[int, ...], *, symmetric: bool = False) -> Accept:
    """A finite array of ``shape``; with ``symmetric``, a symmetric positive
    semi-definite matrix (an average of outer products is one)."""
    def accept(datas: dict[str, Any], _: Params) -> tuple[bool, str]:
        import numpy as np

        data = datas[name]
        if data.get("type") != "array" or any(isinstance(v, str) for v in data["value"]):
            return False, f"`{name}` is {described_kind(data)}; accepted: {ACCEPTED['array']}" \
                + ", of finite numbers"
        values = np.asarray(data["value"], dtype=float).reshape(data["shape"])
        if values.shape != shape:
            return False, f"`{name}` has shape {values.shape}; it should have shape {shape}"
        if symmetric:
            scale = 1e-12 + float(np.max(np.abs(values)))
            if np.max(np.abs(values - values.T)) > 1e-9 * scale:
                return False, f"`{name}` is not symmetric, and an average of phi phi^T is"
            if np.linalg.eigvalsh((values + values.T) / 2)[0] < -1e-9 * scale:
                return False, (f"`{name}` has a negative eigenvalue, and an average of "
                               "phi phi^T is positive semi-definite")
        return True, f"`{name}` has the right form; {JUDGED_LATER}"
    return accept


def function_form(name: str, check_id: str, *, positive: bool = False,
                  never: bool = False) -> Accept:
    """A function that returns a finite number on every input (with ``positive``,
    above zero; with ``never``, ``math.inf`` is allowed as "never")."""
    def accept(datas: dict[str, Any], _: Params) -> tuple[bool, str]:
        data = datas[name]
        if data.get("type") != "function":
            return False, f"`{name}` is {described_kind(data)}; accepted: a function"
        outputs = data["value"].get(check_id)
        if outputs == "not attempted":
            return None, f"`{name}` is not attempted"  # type: ignore[return-value]
        if not isinstance(outputs, list) or not outputs:
            return False, f"`{name}` was not evaluated on every input"
        for out in outputs:
            if out.get("status") != "ok":
                return False, f"`{name}` raised {out.get('value')}"
            value = out.get("value")
            if never and out.get("type") == "number" and value == "inf":
                continue
            number = read_number(out)
            if number is None:
                return False, f"`{name}` returned {described_kind(out)}, not a finite number"
            if positive and not number > 0:
                return False, f"`{name}` returned a number that is not positive"
        return True, f"`{name}` returns {'a positive' if positive else 'a finite'} number; " \
                     f"{JUDGED_LATER}"
    return accept
