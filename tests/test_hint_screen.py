"""Nothing a student reads states an answer: hints, descriptions, statements, stubs.

Every check's expected value (public and hidden, on the lesson's numbers and on two
variants) is rendered the ways a student might read it (to 3, 4 and 6 significant
figures; an expression as sympy prints it, and expanded) and looked for in every text
a student sees: each check's hint and description, public or hidden (a hidden hint
is shown when the check fails), each problem's statement and answers, and the
handout notebooks' cells.  Values a text cannot avoid naming are not screened: yes
and no, the options of a choice, and small whole numbers.
"""

from __future__ import annotations

import math
from importlib.resources import files

import nbformat
import pytest
import sympy as sp

from adaptive_audit.exercises import instructor_available, parameters, problems
from adaptive_audit.exercises.expressions import parse_srepr
from adaptive_audit.grading.roster import variant_parameters

pytestmark = pytest.mark.skipif(not instructor_available(),
                                reason="the hidden checks are the instructor's")

VARIANTS = (None, "s001", "s002")


def _renderings(value) -> set[str]:
    """The texts a value could be read as, or none if it is not worth screening."""
    if isinstance(value, bool) or value is None:
        return set()
    if isinstance(value, (int, float)):
        if not math.isfinite(value) or (float(value).is_integer() and abs(value) < 20):
            return set()
        return {f"{value:.3g}", f"{value:.4g}", f"{value:.6g}"}
    if isinstance(value, str):
        try:
            value = parse_srepr(value)
        except (ValueError, SyntaxError, TypeError):
            return set()  # a choice: its options are listed on purpose
    if isinstance(value, sp.Basic):
        if value.is_number:
            return _renderings(float(value))
        if value.is_Symbol:
            return set()
        forms = {str(value), str(sp.expand(value)), sp.sstr(value).replace(" ", "")}
        return {f for f in forms if len(f) > 3}
    if isinstance(value, (list, tuple)):
        found = set()
        for item in value:
            found |= _renderings(item)
        return found
    return set()


def _expected() -> list[tuple[int, str, str]]:
    """(problem, check, text) for every rendering of every expected value."""
    pairs = []
    for variant in VARIANTS:
        overrides = variant_parameters(variant)
        for item in problems(hidden=True):
            values = parameters(item.number, overrides)
            for check in item.checks:
                if check.expected is None:
                    continue
                try:
                    want = check.expected(values)
                except Exception:  # an expected value that needs the answer itself
                    continue
                for text in _renderings(want):
                    pairs.append((item.number, f"{check.id} ({variant})", text))
    return pairs


def _student_texts() -> list[tuple[int | None, str, str]]:
    """(problem or None for a handout cell, where, text) for every text a student sees."""
    texts = []
    for item in problems(hidden=True):
        values = parameters(item.number)
        n = item.number
        texts.append((n, "statement", item.text(values)))
        for a in item.answers:
            texts.append((n, f"answer {a.name}", a.description))
        for c in item.checks:
            texts.append((n, f"check {c.id}", c.description))
            texts.append((n, f"hint {c.id}{' (hidden)' if c.hidden else ''}", c.hint))
    handout = files("adaptive_audit.exercises") / "handout"
    for entry in handout.iterdir():
        if entry.name.endswith(".ipynb"):
            notebook = nbformat.reads(entry.read_text(encoding="utf-8"), as_version=4)
            for index, cell in enumerate(notebook.cells):
                texts.append((None, f"{entry.name} cell {index}", cell.source))
    return texts


def _significant(text: str) -> int:
    return len(text.lstrip("-0.").replace(".", "").split("e")[0])


def _leaks(texts: list[tuple[int | None, str, str]]) -> list[str]:
    return sorted({f"Problem {n} {check}: {value!r} in {where}"
                    for n, check, value in _expected()
                    for owner, where, text in texts
                    if (owner == n or (owner is None and _significant(value) >= 3))
                    and (value in text or value in text.replace(" ", ""))})


def test_no_student_text_states_an_expected_value():
    """A problem's own texts are screened for its values; a handout cell, which may
    belong to any problem, for values of three significant figures or more."""
    leaks = _leaks(_student_texts())
    assert not leaks, "\n".join(leaks[:40])


@pytest.mark.parametrize("planted", [
    (2, "hint rho", "the radius is 0.05 here"),            # the lesson's rho
    (None, "a stub", "return 2.033 (the escape time)"),     # Problem 6's, 4 figures
    (9, "hint k_tau", "k tau = 0.15"),                        # 3 x the problem's tau
])
def test_the_screen_finds_a_planted_value(planted):
    assert _leaks([planted]), planted
