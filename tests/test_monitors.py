"""The online monitors: identification in the loop from measured signals (issue 17)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptive_audit import Configuration, simulate
from adaptive_audit.audit import AuditThresholds
from adaptive_audit.monitors import (
    FILTER_BANDWIDTH,
    VariantRanges,
    calibrate_monitors,
    causal_filter,
    identify_plant,
    monitor_window,
    truncate,
)
from tolerance_units import ALLOWED_UNITS, error_in_tolerance_units


def test_matched_plant_is_identified_exactly():
    """In the model class (M1) holds with tau = 0 and w = 0: the fit returns the
    configuration's theta (the expected values are the plant's, not the code's)."""
    for theta in ((0.8, -0.4), (1.1, -0.25)):
        run = simulate(Configuration(theta1=theta[0], theta2=theta[1], final_time=60.0),
                       "matched")
        found = identify_plant(run)
        assert found.theta == pytest.approx(theta, abs=1e-5)
        assert abs(found.lag) < 1e-5 and found.unexplained < 1e-5
        assert 0 < found.excitation <= 1


@pytest.mark.parametrize("tau", [0.05, 0.12, 0.2])
def test_actuator_lag_is_estimated(tau):
    """First order in tau: z - u_c ~ -tau u_c', so tau_hat is within 10 % of tau."""
    found = identify_plant(simulate(Configuration(actuator_time_constant=tau, final_time=60.0,
                                                  disturbance_amplitude=0.0), "hidden"))
    assert found.lag == pytest.approx(tau, rel=0.1)


def test_a_disturbance_is_left_unexplained():
    """Hand calculation: F(s) = 100/(s + 10)^2 has gain 100/116 at 4 rad/s, so the
    filtered d = 0.08 sin 4t has RMS 0.08 * 100/116 / sqrt(2) = 0.0488 over a
    window of whole periods."""
    found = identify_plant(simulate(Configuration(disturbance_amplitude=0.08, final_time=60.0),
                                    "matched"))
    gain = FILTER_BANDWIDTH**2 / (FILTER_BANDWIDTH**2 + 4.0**2)
    assert found.unexplained == pytest.approx(0.08 * gain / math.sqrt(2), rel=0.03)
    assert abs(found.lag_ratio) < 0.01          # the reference-made instruments ignore d


def test_the_filter_is_causal():
    rng = np.random.default_rng(3)
    values = rng.normal(size=2000)
    changed = values.copy()
    changed[1500:] += 10.0
    a = causal_filter(values, 1e-3, [100.0], [1.0, 20.0, 100.0])
    b = causal_filter(changed, 1e-3, [100.0], [1.0, 20.0, 100.0])
    np.testing.assert_array_equal(a[:1500], b[:1500])
    assert not np.allclose(a[1500:], b[1500:])


def test_window_is_four_reference_periods_after_settling():
    start, end = monitor_window(Configuration(final_time=60.0))
    assert (start, end) == pytest.approx((60.0 - 16 * math.pi, 60.0))
    # 7 s + 4 * 2 pi / 0.3 = 90.78 s
    with pytest.raises(ValueError, match=r"must last at least 90\.8 s"):
        monitor_window(Configuration(reference_frequency=0.3))
    # a constant reference has no period: a fixed window, no division by zero
    assert monitor_window(Configuration(reference_frequency=0.0, final_time=50.0)) == \
        pytest.approx((10.0, 50.0))


def test_truncation_matches_a_shorter_run():
    long = simulate(Configuration(final_time=25.0), "hidden")
    short = simulate(Configuration(final_time=20.0), "hidden")
    cut = truncate(long, 20.0)
    assert cut.time[-1] == pytest.approx(20.0)
    # the two runs differ only by the solver's steps near their ends: in units of the
    # configured tolerances (as scipy's compute_error), within scipy's bound
    cfg = Configuration()
    units = error_in_tolerance_units(np.vstack([cut.x, cut.theta_hat.T]),
                                     np.vstack([short.x, short.theta_hat.T]),
                                     rtol=cfg.rtol, atol=cfg.atol)
    assert units.max() < ALLOWED_UNITS


def test_default_thresholds_follow_the_calibration_rule():
    """AuditThresholds' defaults are 1.5 x the largest of 20 matched variants (seed 0),
    rounded up to two significant digits: recomputed here, so a change of the
    monitors that moves the calibration fails this test until the defaults follow."""
    calibration = calibrate_monitors()
    assert calibration.false_alarm_bound == pytest.approx(1 / 21)

    def round_up(value: float) -> float:
        digits = 1 - math.floor(math.log10(value))
        return math.ceil(value * 10**digits) / 10**digits

    defaults = AuditThresholds()
    assert defaults.unexplained_residual == pytest.approx(
        round_up(calibration.unexplained_threshold))
    assert defaults.drift == pytest.approx(round_up(calibration.drift_threshold))
    # the lag the monitor reads in plants without one is far below the 0.1 rule
    assert calibration.lag_spread < defaults.bandwidth_ratio / 2


def test_bad_ranges_are_refused():
    with pytest.raises(ValueError, match="range `theta1` must be two finite numbers"):
        VariantRanges(theta1=(1.0, 0.5))
    with pytest.raises(ValueError, match="`margin` must be a number >= 1"):
        calibrate_monitors(margin=0.5)


def test_a_variant_without_a_finite_reading_stops_the_calibration(monkeypatch):
    """The 1/(n+1) bound counts every variant: one whose monitor reads NaN (a diverged
    or unidentifiable run) cannot be dropped silently, as ``nanmax`` would."""
    from adaptive_audit.monitors import calibration as module

    real = module._read
    calls = []

    def second_reads_nan(run):
        reading = real(run)
        calls.append(run)
        return (math.nan, *reading[1:]) if len(calls) == 2 else reading

    monkeypatch.setattr(module, "_read", second_reads_nan)
    with pytest.raises(ValueError, match=r"calibration variant 1 \(.*\) gave no finite monitor "
                                         r"reading .*narrow `ranges`"):
        calibrate_monitors(count=3)


def test_variants_draw_their_noise_seeds_independently():
    """Every variant is one independent draw: the noise seed too (not a fixed cycle),
    from a stream of its own, so the other parameters do not depend on it."""
    from adaptive_audit.monitors.calibration import _NOISE_SEEDS, sample_variants

    variants = sample_variants(Configuration(), 400, seed=7)
    seeds = np.array([v.noise_seed for v in variants])
    counts = np.bincount(seeds, minlength=_NOISE_SEEDS)
    assert set(seeds) == set(range(_NOISE_SEEDS))
    # a fixed cycle would give 100 each and seed i at every index = i mod 4
    assert not np.array_equal(seeds, np.arange(400) % _NOISE_SEEDS)
    # uniform: each count within 4 standard deviations of 100 (sd = sqrt(400 p (1 - p)))
    assert np.all(np.abs(counts - 100) < 4 * math.sqrt(400 * 0.25 * 0.75))
    # the seeds come from a stream of their own: the other parameters are seven uniform
    # draws per variant from the seed's generator, in the ranges' order
    ranges = VariantRanges()
    rng = np.random.default_rng(7)
    names = ("x0", "reference_amplitude", "reference_frequency", "theta1", "theta2",
             "noise_amplitude", "feedback_gain")
    for variant in variants[:50]:
        expected = {name: rng.uniform(*getattr(ranges, name)) for name in names}
        assert {name: getattr(variant, name) for name in names} == expected


def test_a_variants_run_does_not_depend_on_the_others():
    """Each value of a calibration depends on its own draw only (independent draws):
    a variant run beside another with the same noise seed is the variant run alone."""
    from adaptive_audit.monitors.calibration import run_variants, sample_variants

    first, second = sample_variants(Configuration(final_time=8.0), 2, seed=3)
    second = second.replace(noise_seed=first.noise_seed)  # a batch-mate, if batched
    (alone,) = run_variants([first], "matched", final_time=8.0)
    together = run_variants([first, second], "matched", final_time=8.0)[0]
    for name in ("x", "z", "theta_hat"):
        np.testing.assert_array_equal(getattr(alone, name), getattr(together, name))


def test_a_calibration_value_is_what_the_audit_reads_for_that_plant():
    """The calibration reads each variant as ``audit_plant`` does (same horizon, grid
    and integrator), so its values are the ones a new plant is compared with."""
    from adaptive_audit import audit_plant
    from adaptive_audit.monitors.calibration import sample_variants

    calibration = calibrate_monitors(count=3)
    base = Configuration().replace(disturbance_amplitude=0.0)
    for index, variant in enumerate(sample_variants(base, 3, seed=0)):
        audit = audit_plant(variant.replace(final_time=base.final_time), "matched")
        read = {m.name: m.value for m in audit.monitors}
        assert read["unexplained residual"] == calibration.unexplained[index]
        assert read["estimate drift"] == calibration.drift[index]
        assert read["input-channel lag"] == calibration.lag_ratio[index]
