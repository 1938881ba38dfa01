"""Every check tells right from wrong: its declared mutants fail, its alternatives pass.

For each problem and several variants (the lesson's numbers and two students'), the
problem's correct answers (``discrimination.REFERENCE``, in the instructor's package)
pass every check; then each check's plausible wrong answers
(``discrimination.DISCRIMINATION``, ``hidden.HIDDEN_DISCRIMINATION``) replace the
answer it reads, one at a time, and must fail it, and its correct alternatives must
pass it.  The messages of the failed public checks must not contain the expected value
in any printed form.  The table (problem, check, mutants killed, alternatives passed)
is printed at the end of the run and is in the README.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
import sympy

from adaptive_audit.exercises import extract_answers, grade_answers, parameters, problems
from adaptive_audit.grading.roster import variant_parameters
from adaptive_audit_instructor.discrimination import DISCRIMINATION, REFERENCE
from adaptive_audit_instructor.hidden import HIDDEN_DISCRIMINATION

VARIANTS = {"lesson": {}, "s001": variant_parameters("s001"),
            "s002": variant_parameters("s002")}

#: (problem, check) -> [mutants, mutants killed, alternatives, alternatives passed]
TABLE: dict[tuple[int, str], list[int]] = {}

#: The words :func:`~adaptive_audit.exercises.spec.miss_in_words` uses, taken out of a
#: message before it is searched for the expected value.
_FIXED = re.compile(r"by less than 10 %|by 10 to 50 %|by a factor of 1\.5 to 3|"
                    r"by more than a factor of 3|\d+ of \d+ input\(s\)")


def _judge(item, check, namespace, values):
    single = dataclasses.replace(item, checks=(check,))
    extracted = extract_answers(single, namespace, values)
    (result,) = grade_answers(single, extracted, values, hidden=True)
    return result


def _printed_forms(value) -> set[str]:
    """How an expected value could appear in a message."""
    forms: set[str] = set()
    if isinstance(value, (list, tuple, np.ndarray)) and not isinstance(value, str):
        for item in np.ravel(np.asarray(value, dtype=object)):
            forms |= _printed_forms(item)
        return forms
    if isinstance(value, (bool, np.bool_)):
        return set()  # True/False: the words are too common to search for
    if isinstance(value, (int, float, np.floating)):
        number = float(value)
        if not math.isfinite(number) or number in (0.0, 1.0, 2.0, 3.0):
            return set()  # too short to tell apart from other text
        return {f"{number:g}", f"{number:.3g}", f"{number:.4g}", f"{number:.6g}", repr(number),
                f"{number:.2f}", f"{number:.3f}"}
    if isinstance(value, sympy.Basic):
        return {str(value), sympy.srepr(value)}
    return {str(value)}


def _leaks(message: str, expected, own) -> list[str]:
    # what a message may show: the public inputs of a call, and a choice's option list
    text = _FIXED.sub("", message)
    text = re.sub(r"\w+\([^)]*\)", "", text)
    text = re.sub(r"is not one of the options: [^;]*", "", text)
    own_text = str(own)
    return [form for form in _printed_forms(expected)
            if len(form) >= 3 and re.search(r"(?<![\w.])" + re.escape(form) + r"(?![\w])", text)
            and form not in own_text]


@pytest.mark.parametrize("variant", sorted(VARIANTS))
@pytest.mark.parametrize("number", range(1, 10))
def test_mutants_fail_and_alternatives_pass(number, variant):
    overrides = VARIANTS[variant]
    item = next(p for p in problems() if p.number == number)
    values = parameters(number, overrides)
    reference = REFERENCE[number](values)
    declared = {**DISCRIMINATION[number](values), **HIDDEN_DISCRIMINATION[number](values)}
    for check in item.checks:
        assert check.id in declared, f"problem {number}: check {check.id} declares no mutants"
        assert _judge(item, check, reference, values).passed, (number, check.id, "reference")
        mutants, alternatives = declared[check.id]["mutants"], declared[check.id]["alternatives"]
        assert mutants and alternatives, (number, check.id)
        row = TABLE.setdefault((number, check.id), [0, 0, 0, 0])
        for label, value in mutants.items():
            result = _judge(item, check, {**reference, check.answer: value}, values)
            row[0] += 1
            assert not result.passed and result.awarded < max(result.points, 1e-9), (
                number, check.id, variant, label, result)
            # a wrong implementation fails on its merits, not as a library call
            assert ("calls the library" in result.message) == ("library" in label), (
                number, check.id, label, result.message)
            row[1] += 1
            if not check.hidden and check.expected is not None:
                want = check.expected(values)
                leaked = _leaks(result.message, want, value)
                assert not leaked, (number, check.id, label, result.message, leaked)
            if check.hidden:
                assert result.message.startswith("hidden check"), result.message
        for label, value in alternatives.items():
            result = _judge(item, check, {**reference, check.answer: value}, values)
            row[2] += 1
            assert result.passed, (number, check.id, variant, label, result)
            row[3] += 1


def discrimination_table() -> str:
    """The table as Markdown (printed after the run by tests/conftest.py)."""
    if not TABLE:
        return ""
    hidden = {(p.number, c.id) for p in problems() for c in p.checks if c.hidden}
    lines = ["| problem | check | mutants killed | alternatives passed |",
             "|---|---|---|---|"]
    for (number, check), (m, killed, a, passed) in sorted(TABLE.items()):
        name = f"{check} (hidden)" if (number, check) in hidden else check
        lines.append(f"| {number} | {name} | {killed}/{m} | {passed}/{a} |")
    return "\n".join(lines)
