"""The truth screen: its file is the generator's, a run leaves it unchanged, judging is exact."""

from __future__ import annotations

import hashlib
import importlib.util
import json
from importlib.resources import files
from pathlib import Path

import pytest

from adaptive_audit.audit import Verdict
from adaptive_audit.audit.truth import TRUTH_FILE, judge, load_truth, screen_truth

ROOT = Path(__file__).resolve().parent.parent


def packaged() -> bytes:
    return (files("adaptive_audit.audit") / TRUTH_FILE).read_bytes()


def test_the_file_is_what_its_generator_writes(tmp_path):
    """Every plant and rule comes from the stated construction: rerunning the
    generator (its own seed) writes the committed file byte for byte."""
    spec = importlib.util.spec_from_file_location(
        "write_screen_truth", ROOT / "tools" / "write_screen_truth.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    target = tmp_path / "truth.json"
    module.main(target=target)
    assert target.read_bytes() == packaged()


def test_a_run_leaves_the_truth_file_unchanged():
    before = hashlib.sha256(packaged()).hexdigest()
    truth = load_truth()
    screen = screen_truth(plants=truth.plants[:3] + truth.plants[-3:])
    assert len(screen.rows) == 6 and not screen.errors
    assert hashlib.sha256(packaged()).hexdigest() == before


def test_the_screen_spans_the_space():
    truth = load_truth()
    assert len(truth.plants) >= 100
    assert len({p.id for p in truth.plants}) == len(truth.plants)
    changes = [p.changes for p in truth.plants]
    frequencies = [c["disturbance_frequency"] for c in changes if c["disturbance_amplitude"]]
    assert min(frequencies) < 0.2 and max(frequencies) > 15
    k_tau = [c["feedback_gain"] * c["actuator_time_constant"] for c, p in
             zip(changes, truth.plants) if p.scenario == "hidden"
             and c.get("reference_frequency", 1) > 0]
    assert min(k_tau) < 0.03 and max(k_tau) > 1.0
    assert {c.get("unmodeled_term") for c in changes} >= {"x^2", "1", "cos(x)", "x|x|"}
    assert any(c["reference_frequency"] == 0.0 for c in changes)
    assert any(c["theta1"] == 0.0 and c["theta2"] == 0.0 for c in changes)
    # noise from the calibration's 0.002 up to 0.04 (0.08 is audited in test_audit)
    assert max(c["noise_amplitude"] for c in changes) > 0.04


def _plant(accept):
    truth = load_truth()
    return type(truth.plants[0])("p", "g", "matched", {}, {}, True, "", accept)


@pytest.mark.parametrize(("conclusion", "failed", "right"), [
    (Verdict.REVISE, (1,), True),          # the lag named
    (Verdict.REVISE, (1, 8), True),        # and the domain left, allowed
    (Verdict.REVISE, (5,), False),         # the wrong assumption
    (Verdict.REVISE, (1, 5), False),       # an extra one not allowed
    (Verdict.REVISE, (), False),           # revise naming nothing
    (Verdict.ROBUST, (), False),           # the lag missed
    (Verdict.INCONCLUSIVE, (), True),      # an honest refusal, declared right here
])
def test_judging_accepts_the_declared_and_rejects_the_rest(conclusion, failed, right):
    plant = _plant(({"verdict": "revise the model class", "must_fail": [1], "may_fail": [8]},
                    {"verdict": "inconclusive", "must_fail": [], "may_fail": []}))
    assert judge(plant, conclusion, failed) is right


def test_a_grey_plant_is_judged_against_nothing():
    assert judge(_plant("any"), Verdict.JUSTIFIED, ()) is None


def test_the_rules_in_the_file_are_consistent():
    """Grey plants accept anything; a plant with a material lag or term must name it;
    a plant with nothing wrong must be justified (or inconclusive where theta = 0)."""
    document = json.loads(packaged())
    for plant in document["plants"]:
        grades = set(plant["causes"].values())
        if "grey" in grades:
            assert plant["accept"] == "any", plant["id"]
            continue
        rules = plant["accept"]
        for cause, number in (("lag", 1), ("term", 5)):
            if plant["causes"].get(cause) == "material" and plant["separable"]:
                assert all(number in r["must_fail"] for r in rules), plant["id"]
        if not plant["causes"]:
            assert {r["verdict"] for r in rules} <= {"justified", "inconclusive"}, plant["id"]
