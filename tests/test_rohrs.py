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


def _cascade_reference(frequency: float, amplitude: float, leakage: float,
                       final_time: float, dt: float):
    """The loop in another realisation, by DOP853 at rtol 1e-13: the first-order part
    ``w' = -w + 2u`` feeding the pair ``y'' + 30 y' + 229 y = 229 w`` (the two factors
    of G commute), with the lesson's updates written out again here.  Returns the
    grid, ``y`` on it (up to the escape) and the escape time of ``|y| = 20``."""
    from scipy.integrate import solve_ivp

    def rate(t, s):
        w, y, v, ym, kr, ky = s
        r = 0.3 + amplitude * math.sin(frequency * t)
        u = kr * r + ky * y
        e = y - ym
        return [-w + 2.0 * u, v, 229.0 * w - 30.0 * v - 229.0 * y, 3.0 * (r - ym),
                -e * r - leakage * (kr - 1.14), -e * y - leakage * (ky + 0.65)]

    def escape(t, s):
        return abs(s[1]) - 20.0

    escape.terminal = True
    grid = np.linspace(0.0, final_time, round(final_time / dt) + 1)
    solution = solve_ivp(rate, (0.0, final_time), [0, 0, 0, 0, 1.14, -0.65], method="DOP853",
                         rtol=1e-13, atol=1e-15, events=escape, dense_output=True)
    reached = grid[grid <= solution.t[-1]]
    escaped = solution.t_events[0][0] if solution.status == 1 else None
    return reached, solution.sol(reached)[1], escaped


@pytest.mark.parametrize(("frequency", "amplitude", "leakage"), [
    (16.1, 1.85, 0.0),  # the lesson's instability, near t = 21 s
    (16.1, 1.85, 0.5),  # leakage holds it
    (30.0, 1.0, 0.0),  # past the crossover, bounded
])
def test_the_run_matches_an_independent_realisation(frequency, amplitude, leakage):
    # LSODA at rtol 1e-10 (the explorer's 40 s horizon): every sample within 1e-6 of
    # the output's range of the reference, and the same escape time to 1e-6 s
    run = simulate_rohrs(amplitude=amplitude, frequency=frequency, leakage=leakage,
                         final_time=40.0, dt=0.02)
    grid, y, escaped = _cascade_reference(frequency, amplitude, leakage, 40.0, 0.02)
    assert run.diverged == (escaped is not None)
    finite = np.isfinite(run.y)
    if escaped is not None:
        assert run.divergence_time == pytest.approx(escaped, abs=1e-6)
        assert not finite[run.time >= escaped].any()
    before = grid[grid < (escaped if escaped is not None else np.inf)]
    assert finite[: before.size].all()
    span = np.max(np.abs(y[: before.size]))
    assert np.max(np.abs(run.y[: before.size] - y[: before.size])) < 1e-6 * span
