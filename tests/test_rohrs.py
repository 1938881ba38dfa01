"""The Rohrs counterexample, against hand-derived facts about the loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptive_audit.rohrs import plant_frequency_response, simulate_rohrs


def test_16_1_rad_s_is_the_phase_crossover():
    # Im[(1 + jw)(229 - w^2 + 30 j w)] = w (229 - w^2) + 30 w = 0  =>  w = sqrt(259).
    crossover = math.sqrt(259.0)
    assert crossover == pytest.approx(16.1, abs=0.01)
    assert abs(np.angle(plant_frequency_response(crossover))) == pytest.approx(math.pi, abs=1e-9)


def test_constant_reference_adapts():
    # y -> y_m = r needs 2 (k_r r + k_y r) = r at DC (G(0) = 2): k_r + k_y = 1/2.
    run = simulate_rohrs(amplitude=0.0)
    assert not run.diverged
    assert run.k_r[-1] + run.k_y[-1] == pytest.approx(0.5, abs=1e-4)
    assert np.max(np.abs(run.error[run.time > 80])) < 1e-4


def test_sinusoid_at_the_crossover_destabilizes():
    run = simulate_rohrs(amplitude=1.85, frequency=16.1)
    assert run.diverged and 5.0 < run.divergence_time < 60.0
    finite = np.isfinite(run.k_y)
    assert run.k_y[finite][-1] < -5.0  # k_y has drifted far from -0.65


def test_bad_arguments():
    with pytest.raises(ValueError, match="`gamma` must be positive"):
        simulate_rohrs(gamma=0.0)
