"""The structural audit of Section 10: verdicts that name the cause."""

from __future__ import annotations

import math

import pytest

from adaptive_audit import Configuration, simulate
from adaptive_audit.audit import (
    ASSUMPTIONS,
    QUESTIONS,
    AuditThresholds,
    Verdict,
    audit_plant,
    lyapunov_budget,
    screen_audit,
)


@pytest.fixture(scope="module")
def audits():
    return {s: audit_plant(Configuration(), s) for s in ("matched", "hidden")}


#: Section 10's seven questions as the lesson prints them (typed here, not read from
#: the library's table, so that an edit of either shows).
LESSON_QUESTIONS = (
    "Which plant functions are known exactly, and which coefficients are unknown?",
    "Where does every uncertain term enter the state equations?",
    "Which identity produces the parameter-error regressor in the Lyapunov derivative?",
    "What residual remains after the adaptive cancellation?",
    "What bound is assumed for that residual, and over what state domain?",
    "What prevents actuator saturation, hidden dynamics, or noise from invalidating the "
    "proof?",
    "What is monitored online to detect departure from the assumed model class?",
)


def test_seven_questions_in_the_lessons_order(audits):
    for audit in audits.values():
        assert [a.number for a in audit.answers] == list(range(1, 8))
        assert [a.question for a in audit.answers] == list(LESSON_QUESTIONS)
    assert QUESTIONS == LESSON_QUESTIONS
    assert len(ASSUMPTIONS) == 8 and ASSUMPTIONS[0] == "Known relative degree"


def test_matched_plant_is_justified(audits):
    audit = audits["matched"]
    assert audit.justified and audit.reasons == () and audit.failed_assumptions == ()
    assert audit.verdict.startswith("The adaptive design is justified for this plant")
    assert audit.answers[3].evidence["residual_sup"] == 0.0
    assert not any(m.flagged for m in audit.monitors)
    assert all(m.online for m in audit.monitors)
    assert not any(m.online for m in audit.simulation_evidence)


def test_hidden_plant_names_the_actuator_and_the_disturbance(audits):
    """The lag is a failed assumption (1); the disturbance is Section 6's Delta,
    named as an exogenous input at its frequency, not as a failed assumption."""
    audit = audits["hidden"]
    assert audit.conclusion is Verdict.REVISE
    assert audit.failed_assumptions == (1,)
    assert "lag" in audit.reasons[0] and "exogenous input at 4 rad/s" in audit.reasons[1]
    assert any("4 rad/s" in item for item in audit.exogenous)
    # its amplitude in the joint fit with the lag: the disturbance's 0.08 to 2 %
    sinusoid = audit.hypotheses.found("sinusoid")
    assert math.hypot(*sinusoid.coefficients) == pytest.approx(0.08, rel=0.02)
    assert sinusoid.frequency == pytest.approx(4.0, rel=1e-3)
    assert len(audit.remedies) == len(audit.reasons)
    # At t = 0 the actuator rests while u_c(0) = r'(0) - k e(0) = 0.3 - 3 * 0.25 = -0.45.
    assert audit.answers[3].evidence["residual_sup"] == pytest.approx(0.45, abs=1e-9)
    assert audit.answers[5].evidence["k_tau"] == pytest.approx(3.0 * 0.12)
    # the online estimate of k tau is within 10 % of the true 0.36
    assert audit.answers[5].evidence["k_tau_identified"] == pytest.approx(0.36, rel=0.1)


def test_causes_are_told_apart():
    actuator = audit_plant(Configuration(disturbance_amplitude=0.0), "hidden")
    disturbance = audit_plant(Configuration(disturbance_amplitude=0.08), "matched")
    assert actuator.conclusion is Verdict.REVISE and actuator.failed_assumptions == (1,)
    assert disturbance.conclusion is Verdict.ROBUST and disturbance.failed_assumptions == ()
    assert not disturbance.justified
    term = audit_plant(Configuration(unmodeled_coefficient=0.3), "matched")
    assert term.conclusion is Verdict.REVISE and term.failed_assumptions == (5,)
    assert "0.3 x^2" in term.reasons[0]


def test_the_budget_accounts_for_every_term():
    """V(T) - V(0) equals its integrated terms, with a modification or noise in use.

    The e-modification's own term used to count as a 5 % defect of the identity.
    """
    for changes, scenario in (({"e_modification": 1.0}, "matched"),
                              ({"leakage": 0.2}, "hidden"),
                              ({"dead_zone": 0.05}, "matched"),
                              ({"noise_amplitude": 0.002}, "matched")):
        budget = lyapunov_budget(simulate(Configuration(**changes), scenario))
        assert budget.defect < 1e-3, changes
    plain = lyapunov_budget(simulate(Configuration(), "matched"))
    assert plain.modification_work == pytest.approx(0.0, abs=1e-12)
    modified = lyapunov_budget(simulate(Configuration(e_modification=1.0), "matched"))
    assert abs(modified.modification_work) > 1e-3


def test_declared_bound_is_compared_with_the_whole_run(audits):
    """Delta_bar is declared (tau_max sup|u_c'| + d_max), not computed from the run;
    the hidden plant's start-up residual 0.45 exceeds the default 0.033 * 3 + 0.1."""
    evidence = audits["hidden"].answers[4].evidence
    assert evidence["a_priori_bound"] == pytest.approx(0.033 * 3.0 + 0.1)
    assert evidence["ultimate_bound_radius"] == pytest.approx(evidence["a_priori_bound"] / 3.0)
    assert evidence["bound_violated"] is True
    assert any("exceeds the declared Delta_bar" in note for note in audits["hidden"].notes)
    assert audits["matched"].answers[4].evidence["bound_violated"] is False
    wide = AuditThresholds(lag_bound=0.2, disturbance_bound=0.2)
    relaxed = audit_plant(Configuration(), "hidden", thresholds=wide)
    assert relaxed.answers[4].evidence["bound_violated"] is False


def test_stated_domain_is_enforced():
    audit = audit_plant(Configuration(), "matched", thresholds=AuditThresholds(state_domain=0.5))
    assert not audit.justified and audit.failed_assumptions == (8,)
    assert audit.reasons[0].startswith("the state left the stated domain (|x + n| reached 0.6")


def test_a_short_run_or_trajectory_is_extended():
    audit = audit_plant(Configuration(final_time=5.0), "matched")
    # settling 7 s and four periods of the 0.5 rad/s reference, 4 * 4 pi s
    assert audit.trajectory.time[-1] == pytest.approx(7.0 + 16 * math.pi, abs=2e-3)
    assert "instead of 5 s" in audit.notes[0]
    run = simulate(Configuration(final_time=5.0), "hidden")
    again = audit_plant(Configuration(final_time=5.0), "hidden", trajectory=run)
    assert again.trajectory.time[-1] == pytest.approx(7.0 + 16 * math.pi, abs=2e-3)
    assert "instead of the given 5 s" in again.notes[0]


def test_given_trajectory_is_reused_and_checked():
    run = simulate(Configuration(final_time=60.0), "hidden")
    audit = audit_plant(Configuration(final_time=60.0), "hidden", trajectory=run)
    assert audit.trajectory is run
    with pytest.raises(ValueError, match="was not simulated with `config`"):
        audit_plant(Configuration(final_time=61.0), "hidden", trajectory=run)
    with pytest.raises(ValueError, match="is of the hidden plant, not matched"):
        audit_plant(scenario="matched", trajectory=run)


@pytest.mark.parametrize("name", ["window", "unexplained_residual", "state_domain"])
def test_thresholds_must_be_positive(name):
    with pytest.raises(ValueError, match=f"threshold `{name}` must be a positive number"):
        AuditThresholds(**{name: 0.0})


def test_screens_on_unseen_variants():
    """20 randomized plants of each kind, another seed than the calibration's: every
    matched plant justified, every actuator plant (k tau > 0.1) names assumption 1,
    every disturbance-only plant needs a robust modification with no failed assumption."""
    matched = screen_audit("matched", 20, seed=1)
    assert [r.conclusion for r in matched] == [Verdict.JUSTIFIED] * 20
    actuator = screen_audit("actuator", 20, seed=1)
    assert all(r.k_tau > 0.1 for r in actuator)
    assert all(r.conclusion is Verdict.REVISE and 1 in r.failed_assumptions for r in actuator)
    disturbance = screen_audit("disturbance", 20, seed=1)
    assert all(r.conclusion is Verdict.ROBUST and r.failed_assumptions == ()
               for r in disturbance)
    with pytest.raises(ValueError, match="unknown screen `noise`; allowed: matched"):
        screen_audit("noise")



@pytest.mark.parametrize(("changes", "scenario", "verdict", "failed", "phrase"), [
    ({}, "matched", Verdict.JUSTIFIED, (), "justified"),
    ({"unmodeled_coefficient": 0.3}, "matched", Verdict.REVISE, (5,), "0.3 x^2"),
    ({"unmodeled_coefficient": 0.2, "unmodeled_term": "1"}, "matched", Verdict.REVISE,
     (5,), "a constant 0.2"),
    ({"disturbance_amplitude": 0.2, "disturbance_frequency": 0.7}, "matched",
     Verdict.ROBUST, (), "0.7 rad/s"),
    ({"noise_amplitude": 0.08}, "matched", Verdict.ROBUST, (), "no single frequency"),
    ({"disturbance_amplitude": 0.0}, "hidden", Verdict.REVISE, (1,), "lag"),
    ({"disturbance_amplitude": 0.2, "disturbance_frequency": 1.5}, "matched",
     Verdict.INCONCLUSIVE, (), "Section 8"),
    ({"basis": ("x", "sin(x)"), "reference_amplitude": 1.0}, "matched",
     Verdict.INCONCLUSIVE, (), "would excite it"),
    ({"theta1": 0.0, "theta2": 0.0, "disturbance_amplitude": 0.0}, "hidden",
     Verdict.INCONCLUSIVE, (), "second frequency"),
    ({"reference_frequency": 0.0}, "matched", Verdict.INCONCLUSIVE, (), "not excite"),
])
def test_verdicts_name_the_cause(changes, scenario, verdict, failed, phrase):
    audit = audit_plant(Configuration(**changes), scenario)
    assert audit.conclusion is verdict, audit.verdict
    assert audit.failed_assumptions == failed
    assert phrase in audit.verdict
    # never "revise" without a named assumption
    if verdict is Verdict.REVISE:
        assert audit.failed_assumptions


def test_the_domain_is_judged_on_the_measured_state():
    """Noise of RMS 0.08 takes |x + n| above a domain the true x stays in."""

    audit = audit_plant(Configuration(noise_amplitude=0.08), "matched",
                        thresholds=AuditThresholds(state_domain=0.75))
    assert 8 in audit.failed_assumptions
    assert float(abs(audit.trajectory.x).max()) < 0.75
