"""What an exercise declares: its problems, the answers they ask for, their checks.

A :class:`Problem` names what the student must produce (:class:`Answer`: a name and
a kind) and how it is judged (:class:`Check`: points, a comparison, and whether it
is public).  Expected values are functions of the problem's parameters, never typed
in.  :class:`CheckResult` is the outcome of one check
(:func:`~adaptive_audit.exercises.judging.grade_answers`).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["KINDS", "NOT_ATTEMPTED", "Params", "Answer", "Check", "Problem", "CheckResult",
           "CheckStatus", "CHECK_STATUS_TEXT"]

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
    significant : int, optional
        For a number, an array's entries or a function's numbers: judged to this many
        significant
        figures (a value rounded to them passes; relative tolerance
        ``5 * 10**-significant``), stated to the student with the answer.
    within : float, optional
        For a number or a function's numbers: judged to within this absolute
        tolerance, in the answer's units (stated too).  At most one of the two; with
        neither, each check's own tolerance applies.
    unit : str
        The answer's unit, stated with ``within`` ("judged to within 0.02 s").
    """

    name: str
    kind: str
    description: str
    symbols: tuple[str, ...] = ()
    options: tuple[str, ...] = ()
    synonyms: Mapping[str, str] = field(default_factory=dict)
    implement: bool = False
    significant: int | None = None
    within: float | None = None
    unit: str = ""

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
        if (self.significant is not None or self.within is not None) and \
                self.kind not in ("number", "array", "function"):
            raise ValueError(f"answer `{self.name}`: only numbers have a precision")
        if self.significant is not None and self.within is not None:
            raise ValueError(f"answer `{self.name}`: give significant or within, not both")
        if self.significant is not None and not 1 <= self.significant <= 12:
            raise ValueError(f"answer `{self.name}`: significant = {self.significant}; "
                             "allowed: 1 to 12")
        if self.within is not None and not self.within > 0:
            raise ValueError(f"answer `{self.name}`: within = {self.within}; allowed: > 0")

    @property
    def tolerance(self) -> tuple[float, float] | None:
        """``(rel, abs)`` of the declared precision, or None when none is declared."""
        if self.significant is not None:
            return 5.0 * 10.0 ** -self.significant, 1e-12
        if self.within is not None:
            return 0.0, self.within
        return None

    @property
    def precision(self) -> str:
        """The declared precision in words ("" when none is declared)."""
        if self.significant is not None:
            return f"judged to {self.significant} significant figures"
        if self.within is not None:
            return f"judged to within {self.within:g}" + (f" {self.unit}" if self.unit else "")
        return ""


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
    trivial : callable, optional
        ``trivial(params) -> indices`` of a function check's inputs on which a trivial
        answer is right (``math.inf`` where the answer is "never", the problem's own
        numbers where a value can be hard-coded): they must be right for the check to
        pass, and earn their share of partial credit only with another input right.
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
    trivial: Callable[[Params], tuple[int, ...]] | None = field(default=None, repr=False)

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


class CheckStatus(enum.StrEnum):
    """The outcome of one check (see :data:`CHECK_STATUS_TEXT`)."""

    PASSED = "passed"
    PARTIAL = "partial"
    FAILED = "failed"
    NOT_ATTEMPTED = "not attempted"
    MISSING = "missing"


#: What each check status means, as the feedback says it.
CHECK_STATUS_TEXT: dict[CheckStatus, str] = {
    CheckStatus.PASSED: "right: every point",
    CheckStatus.PARTIAL: "a function right on some of the inputs: that share of the points",
    CheckStatus.FAILED: "wrong: no points",
    CheckStatus.NOT_ATTEMPTED: "the stub is still there",
    CheckStatus.MISSING: "the name is not defined",
}


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check: a :class:`CheckStatus`, the points awarded, the message."""

    problem: int
    check: str
    answer: str
    points: float
    awarded: float
    status: CheckStatus
    message: str
    hidden: bool

    @property
    def passed(self) -> bool:
        return self.status == "passed"

    def as_dict(self) -> dict[str, Any]:
        return {"problem": self.problem, "check": self.check, "answer": self.answer,
                "points": self.points, "awarded": self.awarded, "status": str(self.status),
                "message": self.message, "hidden": self.hidden}
