"""The structural audit of Section 10, on the case study's two plants."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_audit import Configuration, simulate
from adaptive_audit.audit import QUESTIONS, AuditThresholds, audit_plant, prediction_error


@pytest.fixture(scope="module")
def audits():
    return {s: audit_plant(Configuration(), s) for s in ("matched", "hidden")}


def test_seven_questions_in_the_lessons_order(audits):
    for audit in audits.values():
        assert [a.number for a in audit.answers] == list(range(1, 8))
        assert [a.question for a in audit.answers] == list(QUESTIONS)
    assert QUESTIONS[3] == "What residual remains after the adaptive cancellation?"


def test_matched_plant_is_justified(audits):
    audit = audits["matched"]
    assert audit.justified and audit.reasons == ()
    assert audit.verdict == "The adaptive design is justified for this plant."
    assert audit.answers[3].evidence["residual_sup"] == 0.0
    assert audit.answers[2].evidence["identity_defect"] < 1e-6
    flagged = {m.name: m.flagged for m in audit.monitors}
    assert flagged == {"residual estimate": False, "estimate drift": False, "excitation": True}


def test_hidden_plant_must_be_revised(audits):
    audit = audits["hidden"]
    assert not audit.justified
    assert audit.verdict.startswith("Revise the model class: the residual estimate monitor")
    # At t = 0 the actuator rests while u_c(0) = r'(0) - k e(0) = 0.3 - 3 * 0.25 = -0.45.
    assert audit.answers[3].evidence["residual_sup"] == pytest.approx(0.45, abs=1e-9)
    assert audit.answers[5].evidence["k_tau"] == pytest.approx(3.0 * 0.12)
    assert any("k tau = 0.36" in r for r in audit.reasons)


def test_prediction_error_is_theta_tilde_phi_plus_residual():
    for scenario in ("matched", "hidden"):
        run = simulate(Configuration(final_time=5.0), scenario)
        x = run.x
        tilde = np.array([0.8, -0.4]) - run.theta_hat
        expected = tilde[:, 0] * x + tilde[:, 1] * x**3 + run.residual
        # central differences at dt = 1e-3 err by about dt^2/6 times the third derivative
        np.testing.assert_allclose(prediction_error(run)[1:-1], expected[1:-1], atol=2e-4)


def test_stated_domain_is_enforced():
    audit = audit_plant(Configuration(), "matched", thresholds=AuditThresholds(state_domain=0.5))
    assert not audit.justified
    assert audit.reasons == ("the state left the stated domain (|x| reached 0.648)",)


def test_given_trajectory_is_reused_and_checked():
    run = simulate(Configuration(final_time=5.0), "hidden")
    audit = audit_plant(Configuration(final_time=5.0), "hidden", trajectory=run)
    assert audit.trajectory is run
    with pytest.raises(ValueError, match="was not simulated with `config`"):
        audit_plant(Configuration(final_time=6.0), "hidden", trajectory=run)
    with pytest.raises(ValueError, match="is of the hidden plant, not matched"):
        audit_plant(scenario="matched", trajectory=run)


@pytest.mark.parametrize("name", ["window", "residual_estimate", "state_domain"])
def test_thresholds_must_be_positive(name):
    with pytest.raises(ValueError, match=f"threshold `{name}` must be a positive number"):
        AuditThresholds(**{name: 0.0})
