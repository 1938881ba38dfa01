"""The roster and each student's variant (grading/roster.py)."""

from __future__ import annotations

import math

import pytest

from adaptive_audit.exercises import parameters, problems
from adaptive_audit.grading.roster import Student, read_roster, variant_parameters


def test_variants_are_deterministic_distinct_and_in_range():
    first, again, other = (variant_parameters(s) for s in ("alice", "alice", "bob"))
    assert first == again and first != other
    assert variant_parameters(None) == {}
    for item in problems(hidden=False):
        for name, (low, high) in item.ranges.items():
            assert low <= first[item.number][name] <= high


@pytest.mark.parametrize("student", [f"s{n:03d}" for n in range(12)])
def test_every_variant_is_sound(student):
    """Expected values exist and are finite for each student's numbers."""
    variant = variant_parameters(student)
    for item in problems():
        values = parameters(item.number, variant)
        for check in item.checks:
            if check.expected is None:
                continue
            expected = check.expected(values)
            flat = expected if isinstance(expected, list) else [expected]
            for value in flat:
                if isinstance(value, (int, float)) and not isinstance(value, bool):
                    # "never" is an answer only where the statement asks for math.inf
                    never = value == math.inf and check.answer == "naive_escape_time"
                    assert math.isfinite(value) or never, (student, item.number, check.id)
    p2 = parameters(2, variant)
    assert 0 < p2["epsilon"] < 2 * p2["k"]


def test_roster_errors(tmp_path):
    roster = tmp_path / "roster.csv"
    roster.write_text("student_id,name\nalice,Alice\n")
    assert read_roster(roster) == (Student("alice", "Alice"),)
    for text, message in (("a b,Name\n", "row 1: student id 'a b' is not allowed"),
                          ("x,X\nx,Y\n", "row 2: student id 'x' appears twice"),
                          ("student_id,name\n", "has no students")):
        roster.write_text(text)
        with pytest.raises(ValueError, match=message):
            read_roster(roster)
    with pytest.raises(ValueError, match="no such roster file"):
        read_roster(tmp_path / "absent.csv")
    roster.write_text("student_id,name\nalice," + "x" * 200_000 + "\n")
    with pytest.raises(ValueError, match=r"row 2: not a CSV row \(field larger"):
        read_roster(roster)
    roster.write_text("student_id,name\nalice,Al\x07ice\n")
    with pytest.raises(ValueError, match="row 2: the name must be printable text"):
        read_roster(roster)

