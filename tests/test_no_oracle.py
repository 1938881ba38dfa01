"""The public checks are no oracle: their feedback does not lead a student to a value.

A student who only reads the public feedback tries to find each numeric answer by
bisection, following whatever the messages say about direction (too large or too
small, the wrong sign), on three variants.  The search must not reach a value that
passes a public check carrying points within its budget, and a number judged by form
alone (a check with no points) must get the same feedback for any two values of the
right form.  A yes/no or a choice answer must get the same public feedback whichever
value is given.
"""

from __future__ import annotations

import math
import re

import pytest

from adaptive_audit.exercises import answer_key_available, check, problems
from adaptive_audit.grading.roster import variant_parameters

BUDGET = 1000
VARIANTS = ("s001", "s002", "s003")
_LARGE = re.compile(r"too large|too big|too high|larger than it should")
_SMALL = re.compile(r"too small|too low|smaller than it should")
_SIGN = re.compile(r"wrong sign")

pytestmark = pytest.mark.skipif(not answer_key_available(),
                                reason="this install has no public checks")


def _answers(kind: str) -> list[tuple[int, str]]:
    return [(item.number, a.name) for item in problems(hidden=False) for a in item.answers
            if a.kind == kind]


def _feedback(number: int, name: str, value, variant: str) -> list[tuple[str, str, float]]:
    namespace = {name: value, "EXERCISE_PARAMETERS": variant_parameters(variant)}
    report = check(number, namespace)
    return [(r.status, r.message, r.points) for r in report.results
            if r.check in {c.id for c in report.problem.checks if c.answer == name}]


def _bisect(number: int, name: str, variant: str) -> int | None:
    """Calls until a passing value is found by following the feedback, or None."""
    value, low, high, calls = 1.0, None, None, 0
    while calls < BUDGET:
        feedback = _feedback(number, name, value, variant)
        calls += 1
        if any(points > 0 for *_, points in feedback) and \
                all(status == "passed" for status, *_ in feedback):
            return calls
        text = " ".join(message for _, message, _ in feedback)
        if _SIGN.search(text):
            value = -value
        elif _LARGE.search(text):
            high = value
            value = (low + value) / 2 if low is not None else value / 2
        elif _SMALL.search(text):
            low = value
            value = (high + value) / 2 if high is not None else value * 2
        else:
            return None  # the feedback gives no direction to follow
        if not math.isfinite(value) or value == 0:
            return None
    return None


@pytest.mark.parametrize(("number", "name"), _answers("number"))
@pytest.mark.parametrize("variant", VARIANTS)
def test_a_number_cannot_be_found_from_the_public_feedback(number, name, variant):
    calls = _bisect(number, name, variant)
    assert calls is None, (f"Problem {number}'s {name} found in {calls} calls from the "
                           f"public feedback alone ({variant})")


@pytest.mark.parametrize(("number", "name"), _answers("number"))
@pytest.mark.parametrize("variant", VARIANTS)
def test_a_number_judged_by_form_gets_the_same_feedback_for_any_value(number, name, variant):
    item = next(p for p in problems(hidden=False) if p.number == number)
    public = [c for c in item.checks if name in c.reads]
    if any(c.points > 0 for c in public):
        pytest.skip("judged by a property, which the bisection above tries")
    assert _feedback(number, name, 0.37, variant) == _feedback(number, name, 2.9, variant)


def test_every_answer_has_a_public_check():
    """So a student learns, before submitting, that each answer can be read."""
    for item in problems(hidden=False):
        for answer in item.answers:
            assert any(answer.name in c.reads for c in item.checks), (item.number, answer.name)


@pytest.mark.parametrize(("number", "name"), _answers("boolean"))
@pytest.mark.parametrize("variant", VARIANTS)
def test_a_yes_or_no_answer_is_not_confirmed(number, name, variant):
    assert _feedback(number, name, True, variant) == _feedback(number, name, False, variant)


@pytest.mark.parametrize(("number", "name"), _answers("choice"))
@pytest.mark.parametrize("variant", VARIANTS)
def test_a_choice_is_not_confirmed(number, name, variant):
    item = next(p for p in problems(hidden=False) if p.number == number)
    options = item.answer(name).options
    first = _feedback(number, name, options[0], variant)
    assert all(_feedback(number, name, o, variant) == first for o in options[1:])
