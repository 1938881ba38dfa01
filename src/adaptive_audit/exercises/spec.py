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

import contextlib
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from adaptive_audit.exercises.extraction import (
    HOOK_REMOVED,
    extract_from_request,
    library_root,
)

__all__ = ["KINDS", "ACCEPTED", "Answer", "Check", "Problem", "CheckResult", "NOT_ATTEMPTED",
           "answer_request", "extract_from_request", "extract_answers", "grade_answers",
           "parse_srepr", "parse_term", "normalize_choice", "miss_in_words"]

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
    options : tuple of str
        For a choice: the options, shown in the problem text; the student picks one.
    synonyms : dict of str to str
        For a choice: other spellings of an option (compared after
        :func:`normalize_choice`, so case, punctuation and hyphens never matter).
    implement : bool
        For a function: the student writes the computation (numpy, scipy, sympy); a
        result that calls into ``adaptive_audit`` (beyond the notebook helpers) earns
        nothing, whatever it returns (see
        :func:`~adaptive_audit.exercises.extraction.extract_from_request`).
    """

    name: str
    kind: str
    description: str
    symbols: tuple[str, ...] = ()
    options: tuple[str, ...] = ()
    synonyms: Mapping[str, str] = field(default_factory=dict)
    implement: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"answer `{self.name}`: kind {self.kind!r} is not one of "
                             f"{', '.join(KINDS)}.")
        if (self.kind == "choice") != bool(self.options):
            raise ValueError(f"answer `{self.name}`: a choice, and only a choice, lists "
                             "its options.")
        unknown = set(self.synonyms.values()) - set(self.options)
        if unknown:
            raise ValueError(f"answer `{self.name}`: synonyms of unknown options {unknown}")
        if self.implement and self.kind != "function":
            raise ValueError(f"answer `{self.name}`: only a function is implemented")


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
        Where to look when the check fails: the lesson's section and equation, never
        the result.
    diagnose : callable, optional
        ``diagnose(values, params) -> str or None``: for a failed check, what property
        the answer violates (e.g. "V' still holds a theta1_tilde term"), computed from
        the student's answer; never the expected value.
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
    diagnose: Callable[[dict[str, Any], Params], str | None] | None = field(
        default=None, repr=False)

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
    statement : str
        The problem as the student reads it, self-contained: a template whose
        ``{name}`` fields are the parameters (formatted with ``:g``).
    constraint : callable, optional
        ``constraint(values) -> str or None``: why a set of parameter values is not
        sound (e.g. Problem 2's ``0 < epsilon < 2 k``), beyond the ranges.
    hidden_points : dict of str to float
        The points of the hidden checks, by the answer each judges: public, so a
        student's install (which has no hidden checks) shows what they are worth.
        A test holds them equal to the instructor's checks.
    """

    number: int
    title: str
    section: str
    parameters: dict[str, float]
    ranges: dict[str, tuple[float, float]]
    answers: tuple[Answer, ...]
    checks: tuple[Check, ...]
    statement: str = ""
    constraint: Callable[[Params], str | None] | None = field(default=None, repr=False)
    hidden_points: Mapping[str, float] = field(default_factory=dict)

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
        if set(self.hidden_points) - names:
            raise ValueError(f"problem {self.number}: hidden points for unknown answers")

    @property
    def points(self) -> float:
        """Every check's points, the hidden ones as declared where they are not joined."""
        return sum(c.points for c in self.checks if not c.hidden) + self.points_hidden

    @property
    def points_hidden(self) -> float:
        if any(c.hidden for c in self.checks):
            return sum(c.points for c in self.checks if c.hidden)
        return sum(self.hidden_points.values())

    def hidden_points_of(self, answer: str) -> float:
        """The hidden checks' points on ``answer`` (joined, else as declared)."""
        if any(c.hidden for c in self.checks):
            return sum(c.points for c in self.checks if c.hidden and c.answer == answer)
        return self.hidden_points.get(answer, 0.0)

    def answer(self, name: str) -> Answer:
        return next(a for a in self.answers if a.name == name)

    def resolve(self, params: Params | None) -> dict[str, float]:
        """The defaults updated with ``params``, each checked.

        Raises
        ------
        ValueError
            For an unknown name, a value that is not a finite real number, a value
            outside the declared range (the lesson's default is always allowed), or
            values that break the problem's constraint; the message names the value
            and what is allowed.
        """
        values = dict(self.parameters)
        for name, value in (params or {}).items():
            if name not in values:
                raise ValueError(f"problem {self.number} has no parameter `{name}`; "
                                 f"allowed: {', '.join(values) or 'none'}.")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value):
                raise ValueError(f"problem {self.number}, {name} = {value!r}: must be a "
                                 "finite number.")
            low, high = self.ranges.get(name, (value, value))
            if not (low <= value <= high or value == self.parameters[name]):
                raise ValueError(f"problem {self.number}, {name} = {value!r}: must lie in "
                                 f"[{low:g}, {high:g}] (or be the lesson's "
                                 f"{self.parameters[name]:g}).")
            values[name] = float(value)
        why = self.constraint(values) if self.constraint is not None else None
        if why:
            raise ValueError(f"problem {self.number}: {why}")
        return values

    def text(self, values: Params) -> str:
        """The statement with ``values`` filled in."""
        return self.statement.format(**{k: f"{v:g}" for k, v in values.items()})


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
    return {"answers": [{"name": a.name, "kind": a.kind, "implement": a.implement}
                        for a in problem.answers], "calls": calls,
            # where the library lives, from this side: a notebook cannot move it
            "library_root": library_root()}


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


def _number_close(got: Any, want: float, check: Check) -> bool:
    return isinstance(got, float) and math.isfinite(got) and \
        abs(got - want) <= check.abs + check.rel * abs(want)


#: What each extracted type is, in a sentence.
_GIVEN = {"number": "a number", "string": "a string", "boolean": "a boolean",
          "sequence": "a list or set", "array": "an array", "expression": "a sympy expression",
          "function": "a function", "not callable": "a value that is not a function"}

#: What each kind of answer accepts, in a sentence.
ACCEPTED = {
    "number": "a finite number: int, float, a numpy scalar or 0-d array, or a sympy number",
    "boolean": "True or False (also numpy and sympy booleans)",
    "choice": "one of the listed options, as a string",
    "set": "a list, tuple, set or frozenset of strings",
    "array": "a numpy array, a nested list or a numeric sympy Matrix",
    "expression": "a sympy expression",
    "function": "a function",
}


def _given(data: Mapping[str, Any]) -> str:
    kind = data.get("type")
    if kind == "unsupported":
        return f"a {data.get('value')}"
    if kind == "number" and isinstance(data.get("value"), str):
        return f"the non-finite number {data['value']}"
    return _GIVEN.get(str(kind), f"a {kind}")


def _wrong_kind(answer: Answer, data: Mapping[str, Any]) -> tuple[bool, str]:
    return False, f"`{answer.name}` is {_given(data)}; accepted: {ACCEPTED[answer.kind]}"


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


_TERM_FUNCTIONS = ("sin", "cos", "tan", "tanh", "exp", "log", "sqrt", "abs", "sign")
_TERM_PREFIX = re.compile(r"\b(?:np|numpy|math|sympy|sp)\.")
_TERM_ALLOWED = re.compile(r"^(?:[x0-9+\-*/^().\s]|" + "|".join(_TERM_FUNCTIONS) + r")*$")


def parse_term(text: str) -> Any:
    """A function of ``x`` written as a student might, as a sympy expression.

    Accepts the library's names (``sin(x)``, ``x|x|``) and Python, numpy and sympy
    spellings (``np.sin(x)``, ``x*abs(x)``, ``Abs(x)*x``, ``sin x``, ``x^2``).  Only
    ``x``, numbers, operators and a few functions are allowed, so nothing else is
    ever evaluated.

    Raises
    ------
    ValueError
        For anything else.
    """
    import sympy
    from sympy.parsing.sympy_parser import (
        implicit_multiplication_application,
        parse_expr,
        standard_transformations,
    )

    if not isinstance(text, str) or len(text) > 80:
        raise ValueError("a term is a short string in x")
    term = _TERM_PREFIX.sub("", text.strip()).replace("Abs", "abs")
    term = re.sub(r"\|([^|]+)\|", r" abs(\1) ", term).replace("^", "**")
    term = re.sub(r"\b(" + "|".join(_TERM_FUNCTIONS) + r")\s+(x)\b", r"\1(\2)", term)
    if not term or not _TERM_ALLOWED.match(term):
        raise ValueError(f"{text!r} is not a function of x")
    x = sympy.Symbol("x")
    names = {"x": x, "abs": sympy.Abs, "sign": sympy.sign,
             **{f: getattr(sympy, f) for f in _TERM_FUNCTIONS if f not in ("abs", "sign")}}
    try:
        return parse_expr(term, local_dict=names, global_dict={"__builtins__": {}, **{
            "Integer": sympy.Integer, "Float": sympy.Float, "Rational": sympy.Rational,
            "Symbol": sympy.Symbol}}, transformations=(*standard_transformations,
                                                       implicit_multiplication_application))
    except Exception as error:  # sympy's parser raises many kinds on malformed input
        raise ValueError(f"{text!r} is not a function of x") from error


def _same_expression(a: Any, b: Any) -> bool:
    """Whether two sympy expressions are equal: by simplification, else at points."""
    import random

    import sympy

    difference = sympy.simplify(sympy.expand(a - b))
    if difference == 0:
        return True
    symbols = sorted(difference.free_symbols, key=lambda s: s.name)
    generator = random.Random(7)
    for _ in range(6):
        # both signs: x |x| and x^2 agree for x > 0 only
        point = {s: sympy.Float(generator.choice((-1, 1)) * generator.uniform(0.3, 1.7))
                 for s in symbols}
        try:
            value = complex(difference.evalf(subs=point))
            scale = abs(complex(b.evalf(subs=point))) if b.free_symbols else abs(complex(b))
        except (TypeError, ValueError):
            return False
        if not abs(value) <= 1e-9 * (1 + scale):
            return False
    return True


def _set(answer: Answer, items: list[str], want: Any) -> tuple[bool, str]:
    wanted = [parse_term(w) for w in want]
    unknown, matched, wrong = [], set(), []
    for item in items:
        try:
            term = parse_term(item)
        except ValueError:
            unknown.append(item)
            continue
        hit = next((i for i, w in enumerate(wanted) if _same_expression(term, w)), None)
        if hit is None:
            wrong.append(item)
        else:
            matched.add(hit)
    if unknown:
        return False, f"cannot read {', '.join(repr(u[:30]) for u in unknown)} as a function " \
                      "of x (write it as in Python or sympy, e.g. sin(x) or x*abs(x))"
    notes = [f"{w!r} is not one of them" for w in wrong]
    if len(matched) < len(wanted):
        missing = len(wanted) - len(matched)
        notes.append(f"{missing} {'is' if missing == 1 else 'are'} missing")
    if len(items) != len(set(items)):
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
    if _same_expression(expression, target):
        return True, f"`{answer.name}` is right"
    if target != 0 and _same_expression(expression, -target):
        return False, f"`{answer.name}` has the wrong sign overall"
    ratio = sympy.simplify(expression / target) if target != 0 else None
    if ratio is not None and ratio.is_number:
        return False, f"`{answer.name}` is off by a constant factor"
    difference = sympy.simplify(sympy.expand(expression - target))
    involved = sorted(s.name for s in difference.free_symbols)
    where = f"the part that involves {', '.join(involved)}" if involved else "a constant term"
    return False, f"`{answer.name}` is not right: {where} differs"


def _compare(check: Check, answer: Answer, data: dict[str, Any], want: Any
             ) -> tuple[bool, str]:
    """Whether the extracted ``data`` is ``want``, and a message that never shows ``want``."""
    import numpy as np

    kind, got = data.get("type"), data.get("value")
    if answer.kind == "number":
        if kind != "number" or isinstance(got, str):
            return _wrong_kind(answer, data)
        ok = _number_close(got, float(want), check)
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
        close = np.abs(values - target) <= check.abs + check.rel * np.abs(target)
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
                               status, message, check.hidden)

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
            what = (f"`{name}` switched off the watch for library calls (sys.setprofile) "
                    "while it ran, which cannot be told apart from a library call"
                    if HOOK_REMOVED in entered else f"`{name}` calls the library "
                    f"({', '.join(entered[:3])}) for the graded quantity")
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
        return False, f"`{answer.name}` is {_given(data)}; accepted: a function", 0.0
    outputs = data["value"].get(check.id)
    if outputs == "not attempted":
        return None, f"`{answer.name}` is not attempted", 0.0
    inputs = check.inputs(values) if check.inputs else []
    wants = check.expected(values) if check.expected else []
    if not isinstance(outputs, list) or len(outputs) != len(inputs):
        return False, f"`{answer.name}` was not evaluated on every input", 0.0
    failures = []
    for arguments, want, out in zip(inputs, wants, outputs):
        call = f"{answer.name}({', '.join(repr(a) for a in arguments)})"
        got = out.get("value")
        if out.get("status") != "ok":
            failures.append(f"{call} raised {out.get('value')}")
        elif out.get("type") == "number" and isinstance(got, str) and \
                math.isinf(float(want)) and float(got) == float(want):
            continue  # math.inf where the answer is "never"
        elif out.get("type") != "number" or isinstance(got, str):
            failures.append(f"{call} returned {_given(out)}, not a finite number")
        elif not _number_close(got, float(want), check):
            # an implemented answer gets no direction: a student could bisect on it
            failures.append(f"{call} is not within the tolerance" if answer.implement
                            else f"{call} {miss_in_words(got, float(want))}")
    if failures:
        right = len(inputs) - len(failures)
        return False, f"{right} of {len(inputs)} input(s) right; " + "; ".join(failures[:3]), \
            right / len(inputs)
    return True, f"{len(inputs)} input(s) right", 1.0
