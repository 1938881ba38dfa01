"""Competing explanations of the residual (monitors/hypotheses.py).

Every plant here has its answer by construction: the term, lag or input the
configuration adds, with the coefficient it adds.
"""

from __future__ import annotations

import math

import pytest

from adaptive_audit import Configuration, simulate
from adaptive_audit.monitors import compare_hypotheses

LONG = 60.0
MATERIAL = 0.011


def compare(scenario: str = "matched", **changes):
    run = simulate(Configuration(final_time=LONG, **changes), scenario)
    return compare_hypotheses(run, material=MATERIAL)


def test_matched_plant_selects_nothing():
    found = compare()
    assert found.selected == () and found.basis_held_out < 1e-6
    assert found.theta == pytest.approx((0.8, -0.4), abs=1e-6)


@pytest.mark.parametrize(("term", "coefficient"),
                         [("x^2", 0.3), ("cos(x)", 0.3), ("1", 0.2), ("x^2", -0.5)])
def test_a_term_outside_the_basis_is_found_with_its_coefficient(term, coefficient):
    found = compare(unmodeled_coefficient=coefficient, unmodeled_term=term)
    assert [c.kind for c in found.selected] == ["term"]
    assert found.selected[0].label == term
    assert found.selected[0].coefficients[0] == pytest.approx(coefficient, rel=1e-3)
    # the basis's own coefficients come back once the term is in the model
    assert found.theta == pytest.approx((0.8, -0.4), abs=1e-3)


@pytest.mark.parametrize("frequency", [0.7, 1.3, 4.0, 9.0])
def test_an_input_off_the_reference_harmonics_is_a_sinusoid_at_its_frequency(frequency):
    """d = 0.2 sin(nu t) enters x' unfiltered; the fitted pair's amplitude is 0.2."""
    found = compare(disturbance_amplitude=0.2, disturbance_frequency=frequency)
    kinds = [c.kind for c in found.selected]
    assert kinds == ["sinusoid"], found.selected
    pick = found.selected[0]
    assert pick.frequency == pytest.approx(frequency, rel=0.01)
    assert math.hypot(*pick.coefficients) == pytest.approx(0.2, rel=0.05)


@pytest.mark.parametrize("tau", [0.08, 0.12, 0.2])
def test_a_lag_is_selected_with_tau_to_first_order(tau):
    found = compare("hidden", actuator_time_constant=tau, disturbance_amplitude=0.0)
    assert found.selected[0].kind == "lag"
    assert found.selected[0].coefficients[0] == pytest.approx(tau, rel=0.1)


@pytest.mark.parametrize("k_tau", [0.2, 0.5, 1.0])
def test_a_lag_under_sensor_noise_is_selected_with_its_tau(k_tau):
    """Noise of RMS 0.04 reaches u_c, and so the lag's column, through the feedback of
    the measured state.  Over four noise seeds the lag is selected each time, and
    tau_hat is within 10 % of the configuration's tau on average over the seeds and
    within 25 % for each (the seeds whose tones fall near the reference's harmonics
    are the worst)."""
    tau = k_tau / 3.0
    errors = []
    for seed in range(4):
        found = compare("hidden", actuator_time_constant=tau, noise_amplitude=0.04,
                        noise_seed=seed, disturbance_amplitude=0.0)
        assert found.found("lag") is not None, seed
        errors.append(abs(found.tau_hat / tau - 1))
    assert max(errors) < 0.25 and sum(errors) / len(errors) < 0.1, errors


def test_a_long_lag_is_found_among_several_fixed_points():
    """k tau = 1.37 at omega = 1.08 rad/s: the fit's coefficient equals the tau its
    column is built with at more than one tau; the one that fits is the plant's."""
    tau = 0.636713
    run = simulate(Configuration(
        theta1=1.394, theta2=-0.7051, feedback_gain=2.1495, gamma1=5.5553, gamma2=2.0832,
        reference_amplitude=0.8623, reference_frequency=1.0829, x0=-0.0607,
        noise_amplitude=0.00123, noise_seed=1, disturbance_amplitude=0.0,
        actuator_time_constant=tau, final_time=LONG), "hidden")
    found = compare_hypotheses(run, material=MATERIAL)
    assert [c.kind for c in found.selected] == ["lag"]
    assert found.tau_hat == pytest.approx(tau, rel=0.02)


def test_a_negative_lag_is_refused():
    """An input at a nearby frequency in quadrature fits a lag only with tau < 0."""
    found = compare(disturbance_amplitude=0.2, disturbance_frequency=0.7)
    assert found.found("lag") is None
    assert found.negative_lag < 0


def test_an_input_at_the_reference_frequency_leaves_no_residual():
    """Section 8: d = 0.2 sin(omega t) with omega the reference's is absorbed into
    theta; the comparison sees nothing, and theta is off the plant's."""
    found = compare(disturbance_amplitude=0.2, disturbance_frequency=0.5)
    assert found.selected == ()
    assert abs(found.theta[0] - 0.8) > 0.1


def test_an_input_at_the_third_harmonic_is_periodic_and_not_separated():
    found = compare(disturbance_amplitude=0.2, disturbance_frequency=1.5)
    assert [c.kind for c in found.selected] == ["periodic"]
