"""The Rohrs counterexample, against hand-derived facts about the loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptive_audit.plants.rohrs import plant_frequency_response, simulate_rohrs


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


def test_output_noise_at_the_critical_frequency_destabilises():
    """Rohrs et al. (1985), second mechanism: r = 2 is stable, r = 2 with
    n = 0.5 sin 16.1t is not (drift of k_y, then a burst)."""
    from adaptive_audit.plants.rohrs import simulate_rohrs

    assert not simulate_rohrs(offset=2.0, amplitude=0.0, final_time=200.0).diverged
    noisy = simulate_rohrs(offset=2.0, amplitude=0.0, noise_amplitude=0.5, final_time=200.0)
    assert noisy.diverged and noisy.divergence_time > 20.0


def test_the_critical_frequency_is_the_whole_plants_phase_crossover():
    """Hand calculation: atan(16.1) = 86.45 deg for 2/(s+1); the pair
    229/(s^2 + 30 s + 229) at s = 16.1j has phase -atan2(483, 229 - 259.21) = -93.58."""
    import math

    import numpy as np

    from adaptive_audit.plants.rohrs import plant_frequency_response

    pole = math.degrees(math.atan(16.1))
    pair = math.degrees(math.atan2(30 * 16.1, 229 - 16.1**2))
    assert pole + pair == pytest.approx(180.0, abs=0.1)
    measured = np.degrees(np.angle(plant_frequency_response(16.1))) % 360.0
    assert measured == pytest.approx(-(pole + pair) % 360.0, abs=1e-6)
