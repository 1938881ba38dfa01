"""Section 7 and Problem 4: the mean-value multiplier and the local-gradient law."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_audit.plants.nonlinear_parameterization import (
    FUNCTIONS,
    mean_value_point,
    simulate_local_gradient,
)


@pytest.mark.parametrize("name", list(FUNCTIONS))
@pytest.mark.parametrize("x", [-1.3, 0.2, 0.9, 1.7])
def test_mean_value_identity(name, x):
    f, df = FUNCTIONS[name]
    theta, estimate = 2.0, 0.5
    xi = mean_value_point(name, x, theta, estimate)
    assert min(theta, estimate) <= xi <= max(theta, estimate)
    assert f(x, theta) - f(x, estimate) == pytest.approx(df(x, xi) * (theta - estimate),
                                                         abs=1e-10)


def test_problem_4_multiplier_is_not_the_known_regressor():
    # exp(theta x) - exp(theta_hat x) = x exp(xi x) theta_tilde, and xi != theta_hat.
    x, theta, estimate = 1.0, 2.0, 0.5
    xi = mean_value_point("exp", x, theta, estimate)
    assert xi != pytest.approx(estimate, abs=0.1)
    assert x * np.exp(xi * x) != pytest.approx(x * np.exp(estimate * x), rel=0.1)


def test_mean_value_point_rejects_equal_parameters():
    with pytest.raises(ValueError, match="are equal"):
        mean_value_point("sin", 1.0, 2.0, 2.0)
    with pytest.raises(ValueError, match="unknown function `cosh`"):
        mean_value_point("cosh", 1.0, 2.0, 1.0)


def test_exact_estimate_means_exact_cancellation():
    # theta_hat(0) = theta and e(0) = 0: e' = -k e keeps e = 0, so theta_hat never moves.
    run = simulate_local_gradient(theta=2.0, theta_hat0=2.0, final_time=10.0)
    # to the solver's tolerance: rtol 1e-9 on |x| <= 1.2
    np.testing.assert_allclose(run.error, 0.0, atol=1e-8)
    np.testing.assert_allclose(run.theta_hat, 2.0, atol=1e-8)


def test_remainder_obeys_taylors_bound():
    # |R_2| <= theta_tilde^2 / 2 * max |d2f/dtheta2| = theta_tilde^2 x^2 / 2 for sin.
    run = simulate_local_gradient(theta_hat0=0.0, final_time=20.0)
    tilde = run.theta - run.theta_hat
    assert np.all(np.abs(run.remainder) <= tilde**2 * run.x**2 / 2 + 1e-12)
    assert np.max(np.abs(run.remainder)) > 0.1  # and it is not small here


def test_projection_keeps_the_estimate_in_its_interval():
    from adaptive_audit.plants.nonlinear_parameterization import simulate_local_gradient

    run = simulate_local_gradient(theta_hat0=4.0, final_time=100.0, projection=(1.5, 2.5))
    assert run.theta_hat[0] == 2.5  # clipped into the interval
    assert run.theta_hat.min() >= 1.5 - 1e-9 and run.theta_hat.max() <= 2.5 + 1e-9
    with pytest.raises(ValueError, match="`projection` must be"):
        simulate_local_gradient(projection=(2.5, 1.5))
