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
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from adaptive_audit.exercises.extraction import extract_from_request

__all__ = ["KINDS", "Answer", "Check", "Problem", "CheckResult", "NOT_ATTEMPTED",
           "answer_request", "extract_from_request", "extract_answers", "grade_answers",
           "parse_srepr"]

#: The kinds of answer a problem can ask for.
KINDS = ("number", "array", "expression", "function", "boolean", "choice", "set")


class _NotAttempted:
    """The value an answer has while its stub still raises ``NotImplementedError``."""

    def __repr__(self) -> str:
        return "NOT_ATTEMPTED"

    def __reduce__(self) -> str:
        return "NOT_ATTEMPTED"


NOT_ATTEMPTED = _NotAttempted()

Params = Mapping[str, float]


@dataclass(frozen=True)
class Answer:
    """One value the student must define.

    Attributes
    ----------
    name : str
        The variable (or function) name in the notebook.
    kind : str
        One of :data:`KINDS`.
    description : str
        What it is, with units and, for a function, its signature.
    symbols : tuple of str
        For an expression: the symbols it may contain.
    """

    name: str
    kind: str
    description: str
    symbols: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"answer `{self.name}`: kind {self.kind!r} is not one of "
                             f"{', '.join(KINDS)}.")


@dataclass(frozen=True)
class Check:
    """One graded comparison.

    Attributes
    ----------
    id : str
        Unique within its problem, e.g. ``"rho"``.
    answer : str
        The :class:`Answer` it judges (``uses`` lists more for a property check).
    points : float
    description : str
        Shown to the student with the result.
    hidden : bool
        Hidden checks are not run in the student notebook, and feedback shows only
        pass/fail and the hint, never the expected value or the inputs.
    expected : callable, optional
        ``expected(params) -> value`` (for a function: a list, one per input).
    inputs : callable, optional
        ``inputs(params) -> list of argument tuples`` for function answers.
    rel, abs : float
        Tolerances for numbers (``|got - want| <= abs + rel |want|``).
    accept : callable, optional
        A property check instead of a comparison: ``accept(values, params) ->
        (passed, message)`` on the extracted values of ``uses``.
    uses : tuple of str
        Answers a property check reads (default: ``(answer,)``).
    hint : str
        What to look at when the check fails.
    """

    id: str
    answer: str
    points: float
    description: str
    hidden: bool = False
    expected: Callable[[Params], Any] | None = field(default=None, repr=False)
    inputs: Callable[[Params], list[tuple[Any, ...]]] | None = field(default=None, repr=False)
    rel: float = 1e-6
    abs: float = 1e-9
    accept: Callable[[dict[str, Any], Params], tuple[bool, str]] | None = field(
        default=None, repr=False)
    uses: tuple[str, ...] = ()
    hint: str = ""

    @property
    def reads(self) -> tuple[str, ...]:
        return self.uses or (self.answer,)


@dataclass(frozen=True)
class Problem:
    """One exercise: its statement, parameters, answers and checks.

    Attributes
    ----------
    number : int
    title : str
    section : str
        Where in the lesson it belongs.
    parameters : dict of str to float
        The defaults (the lesson's values).
    ranges : dict of str to (float, float)
        Where each parameter may be drawn for a student's variant, chosen so the
        problem stays sound (e.g. ``0 < eps < 2k``).
    answers : tuple of Answer
    checks : tuple of Check
    """

    number: int
    title: str
    section: str
    parameters: dict[str, float]
    ranges: dict[str, tuple[float, float]]
    answers: tuple[Answer, ...]
    checks: tuple[Check, ...]

    def __post_init__(self) -> None:
        names = {a.name for a in self.answers}
        ids = [c.id for c in self.checks]
        if len(set(ids)) != len(ids):
            raise ValueError(f"problem {self.number}: check ids repeat: {ids}")
        for check in self.checks:
            for name in check.reads:
                if name not in names:
                    raise ValueError(f"problem {self.number}, check {check.id}: no answer "
                                     f"`{name}`")
        if set(self.ranges) - set(self.parameters):
            raise ValueError(f"problem {self.number}: ranges for unknown parameters")

    @property
    def points(self) -> float:
        return sum(c.points for c in self.checks)

    def answer(self, name: str) -> Answer:
        return next(a for a in self.answers if a.name == name)

    def resolve(self, params: Params | None) -> dict[str, float]:
        """The defaults updated with ``params``; unknown names raise ``ValueError``."""
        values = dict(self.parameters)
        for name, value in (params or {}).items():
            if name not in values:
                raise ValueError(f"problem {self.number} has no parameter `{name}`; "
                                 f"allowed: {', '.join(values) or 'none'}.")
            values[name] = float(value)
        return values


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check.

    ``status`` is ``passed``, ``partial`` (a function right on some of the inputs:
    that share of the points), ``failed``, ``not attempted`` or ``missing`` (the name
    is not defined).
    """

    problem: int
    check: str
    answer: str
    points: float
    awarded: float
    status: str
    message: str
    hidden: bool

    @property
    def passed(self) -> bool:
        return self.status == "passed"

    def as_dict(self) -> dict[str, Any]:
        return {"problem": self.problem, "check": self.check, "answer": self.answer,
                "points": self.points, "awarded": self.awarded, "status": self.status,
                "message": self.message, "hidden": self.hidden}


# -- extraction (runs where the student's code runs) ---------------------------------------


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
    return {"answers": [{"name": a.name, "kind": a.kind} for a in problem.answers],
            "calls": calls}


def extract_answers(problem: Problem, namespace: Mapping[str, Any],
                    params: Params | None = None, *, hidden: bool = True
                    ) -> dict[str, Any]:
    """Read ``problem``'s answers from ``namespace`` as plain data (in this process)."""
    return extract_from_request(namespace, answer_request(problem, params, hidden=hidden))


# -- comparison (runs in the grader's own process) ----------------------------------------

_SREPR_NAMES = ("Symbol", "Integer", "Rational", "Float", "Add", "Mul", "Pow", "exp", "log",
                "sin", "cos", "tan", "tanh", "Abs", "sign", "sqrt", "Half", "One", "Zero",
                "NegativeOne", "pi", "E", "Exp1", "Pi", "Dummy", "Function",
                "AppliedUndef", "Derivative", "Tuple")
_SREPR_TOKEN = re.compile(r"\s*(?:[A-Za-z_][A-Za-z_0-9]*|'[^'\\]*'|\d+(?:\.\d*)?(?:e[-+]?\d+)?"
                          r"|[(),=+\-])")


def parse_srepr(text: str) -> Any:
    """Rebuild a sympy expression from ``srepr`` text, allowing only sympy constructors.

    Raises
    ------
    ValueError
        If the text holds anything but sympy's own constructors, strings and numbers.
    """
    import sympy

    if len(text) > 20_000:
        raise ValueError("expression too long")
    position = 0
    while position < len(text):
        match = _SREPR_TOKEN.match(text, position)
        if not match:
            raise ValueError(f"not an expression at {text[position:position + 20]!r}")
        token = match.group().strip()
        if token[:1].isalpha() or token[:1] == "_":
            allowed = set(_SREPR_NAMES) | {"real", "positive", "integer", "True", "False",
                                           "precision", "commutative", "nonzero",
                                           "negative", "nonnegative", "finite"}
            if token not in allowed:
                raise ValueError(f"`{token}` is not allowed in an expression")
        position = match.end()
    names = {name: getattr(sympy, name) for name in _SREPR_NAMES if hasattr(sympy, name)}
    names.update({"True": True, "False": False})
    expression = eval(text, {"__builtins__": {}}, names)
    if isinstance(expression, sympy.Basic) and _too_large(expression):
        raise ValueError("the expression is too large to judge; simplify it first")
    return expression


def _number_close(got: Any, want: float, check: Check) -> bool:
    return isinstance(got, float) and math.isfinite(got) and \
        abs(got - want) <= check.abs + check.rel * abs(want)


def _describe(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


#: Largest expression the comparison expands: operations, and powers' exponents.
MAX_EXPRESSION_OPS = 400
MAX_EXPONENT = 12


def _too_large(expression: Any) -> bool:
    """Whether expanding ``expression`` could take the judge minutes (``(x+r+1)**150``)."""
    import sympy

    if sympy.count_ops(expression) > MAX_EXPRESSION_OPS:
        return True
    return any(p.exp.is_Number and abs(p.exp) > MAX_EXPONENT
               for p in expression.atoms(sympy.Pow))


def _compare(check: Check, answer: Answer, data: dict[str, Any], want: Any
             ) -> tuple[bool, str]:
    import numpy as np

    kind, got = data.get("type"), data.get("value")
    if answer.kind == "number":
        if kind != "number" or isinstance(got, str):
            return False, f"expected a finite number, got {kind} {got!r}"
        ok = _number_close(got, float(want), check)
        return ok, f"expected {_describe(float(want))}, got {_describe(got)}"
    if answer.kind == "boolean":
        if kind != "boolean":
            return False, f"expected True or False, got {kind}"
        return got is bool(want), f"expected {bool(want)}, got {got}"
    if answer.kind == "choice":
        if kind != "string":
            return False, f"expected a string, got {kind}"
        accepted = [want] if isinstance(want, str) else list(want)
        normal = got.strip().lower()
        ok = normal in [a.lower() for a in accepted]
        return ok, f"expected {accepted[0]!r}, got {got!r}"
    if answer.kind == "set":
        if kind not in ("sequence", "string"):
            return False, f"expected a list of strings, got {kind}"
        items = [got] if kind == "string" else got
        normal = {re.sub(r"\s+", "", str(v)).lower() for v in items}
        wanted = {re.sub(r"\s+", "", str(v)).lower() for v in want}
        return normal == wanted, f"expected {sorted(want)}, got {sorted(items)}"
    if answer.kind == "array":
        target = np.asarray(want, dtype=float)
        if kind != "array" or any(isinstance(v, str) for v in got):
            return False, f"expected a finite array of shape {target.shape}, got {kind}"
        values = np.asarray(got, dtype=float).reshape(data["shape"])
        if values.shape != target.shape:
            return False, f"expected shape {target.shape}, got {values.shape}"
        ok = bool(np.all(np.abs(values - target) <= check.abs + check.rel * np.abs(target)))
        return ok, f"expected {np.array2string(target, precision=6)}, got " \
                   f"{np.array2string(values, precision=6)}"
    if answer.kind == "expression":
        import sympy

        if kind == "number":
            expression = sympy.Float(got) if not isinstance(got, str) else None
        elif kind == "expression":
            try:
                expression = parse_srepr(got)
            except (ValueError, SyntaxError, TypeError) as error:
                return False, f"could not read the expression ({error})"
        else:
            return False, f"expected a sympy expression, got {kind}"
        if expression is None:
            return False, "expected a finite expression"
        if not isinstance(expression, sympy.Expr):
            return False, f"expected a sympy expression, got {type(expression).__name__}"
        allowed = set(answer.symbols)
        extra = sorted(s.name for s in expression.free_symbols if s.name not in allowed)
        if extra:
            return False, f"uses symbols {', '.join(extra)}; allowed: {', '.join(sorted(allowed))}"
        target = sympy.sympify(want)
        # Compare by name: the student's symbols may carry other assumptions.
        plain = {s: sympy.Symbol(s.name) for s in expression.free_symbols | target.free_symbols}
        expression, target = expression.xreplace(plain), target.xreplace(plain)
        difference = sympy.simplify(sympy.expand(expression - target))
        return difference == 0, f"expected {target}, got {expression}"
    raise ValueError(f"cannot compare kind {answer.kind}")


def grade_answers(problem: Problem, extracted: Mapping[str, Any], params: Params | None = None,
                  *, hidden: bool = True) -> list[CheckResult]:
    """Judge ``extracted`` (from :func:`extract_answers`) against ``problem``'s checks.

    ``hidden=False`` runs only the public checks (what a student sees in the notebook).
    """
    values = problem.resolve(params)
    results = []
    for check in problem.checks:
        if check.hidden and not hidden:
            continue

        def result(status: str, message: str, awarded: float = 0.0,
                   check: Check = check) -> CheckResult:
            return CheckResult(problem.number, check.id, check.answer, check.points, awarded,
                               status, message, check.hidden)

        datas = {name: extracted.get(name, {"status": "missing"}) for name in check.reads}
        blocked = [(name, d["status"]) for name, d in datas.items() if d["status"] != "ok"]
        if blocked:
            name, status = blocked[0]
            results.append(result(status, f"`{name}` is {status}" if status != "missing"
                                  else f"`{name}` is not defined"))
            continue
        answer = problem.answer(check.answer)
        share = 0.0  # for a function: the share of inputs it is right on
        try:
            if check.accept is not None:
                ok, message = check.accept({n: d for n, d in datas.items()}, values)
            elif answer.kind == "function":
                ok, message, share = _compare_function(check, answer, datas[check.answer],
                                                       values)
            else:
                ok, message = _compare(check, answer, datas[check.answer],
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
        if check.hidden:
            outcome = "passed" if ok else "partly passed" if share > 0 else "failed"
            message = f"hidden check {outcome}" + (
                f"; hint: {check.hint}" if check.hint and not ok else "")
        elif not ok and check.hint:
            message += f"; hint: {check.hint}"
        if not ok and share > 0:
            # partial credit: the share of the inputs on which the function is right
            results.append(result("partial", message, round(check.points * share, 6)))
            continue
        results.append(result("passed" if ok else "failed", message,
                              check.points if ok else 0.0))
    return results


def _compare_function(check: Check, answer: Answer, data: dict[str, Any], values: Params
                      ) -> tuple[bool | None, str, float]:
    if data.get("type") != "function":
        return False, f"`{answer.name}` must be a function, got {data.get('value')}", 0.0
    outputs = data["value"].get(check.id)
    if outputs == "not attempted":
        return None, f"`{answer.name}` is not attempted", 0.0
    inputs = check.inputs(values) if check.inputs else []
    wants = check.expected(values) if check.expected else []
    if not isinstance(outputs, list) or len(outputs) != len(inputs):
        return False, f"`{answer.name}` was not evaluated on every input", 0.0
    failures = []
    for arguments, want, out in zip(inputs, wants, outputs):
        call = f"{answer.name}{tuple(arguments)}"
        if out.get("status") != "ok":
            failures.append(f"{call} raised {out.get('value')}")
        elif out.get("type") != "number" or not _number_close(out["value"], float(want),
                                                                check):
            failures.append(f"{call}: expected {_describe(float(want))}, got "
                            f"{_describe(out.get('value'))}")
    if failures:
        right = len(inputs) - len(failures)
        return False, f"{right} of {len(inputs)} input(s) agree; " + "; ".join(failures[:3]), \
            right / len(inputs)
    return True, f"{len(inputs)} input(s) agree", 1.0
