"""Metrics and the ultimate bound of Section 5, checked by hand and by sympy."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from scipy.optimize import minimize_scalar

from adaptive_audit import (
    Configuration,
    Scenario,
    Trajectory,
    estimate_drift_rate,
    excitation_level,
    final_parameter_error,
    optimal_young_epsilon,
    parameter_error_norm,
    residual_bound,
    rms_tracking_error,
    simulate,
    steady_state_error,
    ultimate_bound_radius,
)


def _hand_trajectory(x, theta_hat=None, time=None):
    """A Trajectory with r = 0 (reference_amplitude 0), so e = x."""
    x = np.asarray(x, dtype=float)
    time = np.linspace(0.0, 1.0, x.size) if time is None else np.asarray(time)
    theta_hat = np.zeros((x.size, 2)) if theta_hat is None else np.asarray(theta_hat)
    cfg = Configuration(reference_amplitude=0.0, dt=1.0 / (x.size - 1), final_time=1.0)
    return Trajectory(Scenario.MATCHED, cfg.resolved("matched"), time, x,
                      np.zeros_like(x), theta_hat)


def test_rms_uses_finite_samples_only():
    run = _hand_trajectory([3.0, -4.0, np.nan, np.nan, np.nan])
    assert rms_tracking_error(run) == pytest.approx(math.sqrt((9 + 16) / 2))


def test_steady_state_error_is_peak_over_window():
    run = _hand_trajectory([9.0, 1.0, -2.0, 0.5, 0.25])  # t = 0, .25, .5, .75, 1
    assert steady_state_error(run, window=0.5) == 2.0
    assert steady_state_error(run, window=0.3) == 0.5
    with pytest.raises(ValueError, match="`window` must be a positive number"):
        steady_state_error(run, window=0.0)


def test_steady_state_error_of_early_divergence_is_infinite():
    run = _hand_trajectory([1.0, 5.0, np.nan, np.nan, np.nan])
    assert steady_state_error(run, window=0.25) == math.inf


def test_parameter_error_and_drift_rate():
    time = np.linspace(0, 1, 11)
    estimates = np.column_stack([0.8 + 0.3 * time, -0.4 - 0.4 * time])  # slopes 0.3, -0.4
    run = _hand_trajectory(np.zeros(11), estimates, time)
    assert estimate_drift_rate(run, window=1.0) == pytest.approx(0.5)
    np.testing.assert_allclose(parameter_error_norm(run), 0.5 * time, atol=1e-15)
    assert final_parameter_error(run) == pytest.approx(0.5)


def test_excitation_level_by_hand():
    # x = sin(2 pi t) on [0, 1]: mean(x^2) = 1/2, mean(x^4) = 3/8, mean(x * x^3) = 3/8, so
    # the average of phi phi^T = [[1/2, 3/8], [3/8, 5/16]] (mean x^6 = 5/16).
    time = np.linspace(0.0, 1.0, 20001)
    run = _hand_trajectory(np.sin(2 * np.pi * time), time=time)
    matrix = np.array([[1 / 2, 3 / 8], [3 / 8, 5 / 16]])
    assert excitation_level(run) == pytest.approx(np.linalg.eigvalsh(matrix)[0], rel=1e-6)
    # a state at rest excites nothing
    assert excitation_level(_hand_trajectory(np.zeros(11))) == 0.0


def test_residual_bound_is_sup_of_disturbance():
    run = simulate(Configuration(disturbance_amplitude=0.2, final_time=5.0), "matched")
    assert residual_bound(run) == pytest.approx(0.2, abs=1e-6)


def test_residual_bound_over_a_window_leaves_out_the_start():
    run = simulate(Configuration(final_time=10.0), "hidden")
    assert residual_bound(run) == pytest.approx(0.45, abs=1e-9)  # Delta(0) = 0 - u_c(0)
    assert residual_bound(run, window=5.0) < 0.2


# -- Section 5 ---------------------------------------------------------------------------------
def test_problem_2_radius():
    assert ultimate_bound_radius(0.2, 4.0, 4.0) == pytest.approx(0.05, rel=1e-15)


def test_optimal_epsilon_by_sympy_and_by_numerical_minimisation():
    eps, k, bound = sp.symbols("epsilon k Delta_bar", positive=True)
    rho = bound / sp.sqrt(2 * eps * (k - eps / 2))
    (critical,) = sp.solve(sp.diff(rho, eps), eps)
    assert sp.simplify(critical - k) == 0
    assert sp.simplify(rho.subs(eps, k) - bound / k) == 0
    for gain in (0.5, 3.0, 7.0):
        best = minimize_scalar(lambda e, g=gain: 0.3 / math.sqrt(2 * e * (g - e / 2)),
                               bounds=(1e-6, 2 * gain - 1e-6), method="bounded",
                               options={"xatol": 1e-10})
        assert optimal_young_epsilon(gain) == pytest.approx(best.x, rel=1e-6)
        assert ultimate_bound_radius(0.3, gain) == pytest.approx(best.fun, rel=1e-9)


@pytest.mark.parametrize(("args", "message"), [
    ((0.2, 4.0, 8.0), r"`epsilon` must lie in \(0, 2k\)"),
    ((0.2, 4.0, 0.0), r"`epsilon` must lie in"),
    ((-0.1, 4.0), r"`residual_bound` must be a finite number >= 0"),
    ((0.2, 0.0), r"`feedback_gain` must be a positive finite number"),
])
def test_ultimate_bound_rejects_bad_arguments(args, message):
    with pytest.raises(ValueError, match=message):
        ultimate_bound_radius(*args)


def test_simulation_with_bounded_residual_ends_inside_bound():
    # Problem 2's numbers: |Delta| <= 0.2 from a disturbance, k = 4, so rho = 0.05.
    run = simulate(Configuration(disturbance_amplitude=0.2, feedback_gain=4.0), "matched")
    rho = ultimate_bound_radius(residual_bound(run), 4.0)
    assert rho == pytest.approx(0.05, rel=1e-6)
    assert steady_state_error(run, window=5.0) < rho


def test_bound_is_tight_without_adaptation():
    # theta_hat = theta and no adaptation: e' = -k e + A sin(w t) exactly, whose steady
    # amplitude A / sqrt(k^2 + w^2) lies below rho = A / k and tends to it as w -> 0.
    cfg = Configuration(gamma1=0.0, gamma2=0.0, theta1_hat0=0.8, theta2_hat0=-0.4,
                        disturbance_amplitude=0.2, disturbance_frequency=0.5,
                        feedback_gain=4.0, reference_amplitude=0.0, x0=0.0)
    run = simulate(cfg, "matched")
    amplitude = 0.2 / math.sqrt(4.0**2 + 0.5**2)
    assert steady_state_error(run, window=12.6) == pytest.approx(amplitude, rel=1e-4)
    assert amplitude < ultimate_bound_radius(0.2, 4.0)
