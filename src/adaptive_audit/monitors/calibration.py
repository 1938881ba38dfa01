"""The monitors' thresholds, calibrated on randomized matched plants.

The exogenous-residual and drift thresholds are calibrated on randomized *matched*
plants (:func:`calibrate_monitors`): the largest value over ``n`` variants times a
margin.  The variants are independent draws, so a new matched plant drawn the same
way exceeds the largest of ``n`` values with probability at most ``1/(n + 1)``; the
margin only lowers it.  That is the stated false-alarm bound.  The same variants
(:func:`sample_variants`, :func:`run_variants`) feed the audit's screens of unseen plants.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from adaptive_audit.configuration import Configuration, Scenario
from adaptive_audit.monitors.hypotheses import compare_hypotheses
from adaptive_audit.monitors.identification import (
    audit_horizon,
    estimate_drift,
    identify_plant,
)
from adaptive_audit.simulate import Trajectory, simulate_batch

__all__ = ["VariantRanges", "MonitorCalibration", "sample_variants", "run_variants",
           "truncate", "calibrate_monitors", "calibrated"]


@dataclass(frozen=True)
class VariantRanges:
    """Ranges of the randomized plants a calibration or a screen draws from.

    Uniform draws; every variant stays inside the model class unless the screen
    adds an actuator or a disturbance.  ``noise`` is the sensor-noise RMS range.
    ``theta1`` stays away from 0, where a lag cannot be told from ``theta1 x``
    under a one-frequency reference (the audit says "inconclusive" there), and
    ``x0`` and ``feedback_gain`` keep the start-up command ``r'(0) - k e(0)`` inside
    the default actuator limit.
    """

    x0: tuple[float, float] = (-0.5, 0.5)
    reference_amplitude: tuple[float, float] = (0.3, 1.2)
    reference_frequency: tuple[float, float] = (0.3, 1.2)
    theta1: tuple[float, float] = (0.3, 1.5)
    theta2: tuple[float, float] = (-0.8, 0.4)
    noise_amplitude: tuple[float, float] = (0.0, 0.002)
    feedback_gain: tuple[float, float] = (1.5, 5.0)

    def __post_init__(self) -> None:
        for name in _DRAWN:
            low, high = getattr(self, name)
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ValueError(f"range `{name}` must be two finite numbers, low <= high; "
                                 f"got {(low, high)!r}.")
        if self.reference_frequency[0] <= 0 or self.reference_amplitude[0] <= 0 or \
                self.feedback_gain[0] <= 0:
            raise ValueError("the reference's amplitude and frequency ranges and the gain's "
                             "must be positive.")
        if self.noise_amplitude[0] < 0:
            raise ValueError("the noise range must be >= 0.")


#: The parameters a variant draws, in the order it draws them.
_DRAWN = ("x0", "reference_amplitude", "reference_frequency", "theta1", "theta2",
          "noise_amplitude", "feedback_gain")

#: Noise realizations a variant's seed is drawn from (uniformly, independently of the
#: other draws).
_NOISE_SEEDS = 4


def sample_variants(config: Configuration, count: int, seed: int,
                    ranges: VariantRanges | None = None,
                    **changes: float) -> list[Configuration]:
    """Draw ``count`` randomized variants of ``config`` (with ``changes`` applied).

    Each keeps ``config``'s ``final_time``; :func:`run_variants` runs it over its own
    audit horizon (:func:`audit_horizon`: longer where its reference period needs it).
    """
    if not (isinstance(count, int) and count >= 1):
        raise ValueError(f"`count` must be a positive integer; got {count!r}.")
    bounds = ranges or VariantRanges()
    rng = np.random.default_rng(seed)
    # the noise seeds from a stream of their own: every variant is an independent draw
    # of the same distribution (what the calibration's false-alarm bound needs), and
    # the other parameters are those the seed gave before the seeds were drawn
    noise_seeds = np.random.default_rng([seed, 1]).integers(0, _NOISE_SEEDS, count)
    variants = []
    for index in range(count):
        draw = {name: float(rng.uniform(*getattr(bounds, name))) for name in _DRAWN}
        variants.append(config.replace(noise_seed=int(noise_seeds[index]), **draw, **changes))
    return variants



def truncate(run: Trajectory, end: float) -> Trajectory:
    """Return ``run`` cut at the first sample at or after ``end`` [s].

    The loop is causal, so these are the states a run that stopped there would have
    reached, sampled on this run's grid (``linspace(0, final_time, N)``: a shorter
    run's samples lie at slightly different times).
    """
    if end >= run.time[-1] - 1e-12:
        return run
    count = min(int(np.searchsorted(run.time, end - 1e-9)) + 1, len(run.time))
    cfg = run.config.replace(final_time=float(run.time[count - 1]))
    diverged = run.diverged and run.divergence_time is not None and run.divergence_time <= end
    return Trajectory(run.scenario, cfg, run.time[:count], run.x[:count], run.z[:count],
                      run.theta_hat[:count], diverged,
                      run.divergence_time if diverged else None, run.status, run.message)



def run_variants(variants: Sequence[Configuration], scenario: Scenario | str,
                 final_time: float = 20.0) -> list[Trajectory]:
    """Simulate each variant on its own, over its own audit horizon.

    A variant's horizon is ``final_time``, or longer when its reference period
    needs it (:func:`audit_horizon`).  Each runs alone (a batch of one, the
    plain-float path, which is :func:`~adaptive_audit.simulate.simulate` to the
    last bit) over exactly that horizon, so a variant's monitor values are those
    :func:`~adaptive_audit.audit.audit_plant` reads for the same plant.  (A shared
    batch would make a variant's steps depend on its batch-mates, and a longer run
    cut back would sample another grid; the calibration's false-alarm bound needs
    every value to depend on its own draw only, read as the audit reads it.)
    """
    scenario = Scenario.parse(scenario)
    runs = []
    for variant in variants:
        own = variant.replace(final_time=audit_horizon(variant.replace(final_time=final_time)))
        (run,) = simulate_batch([own], scenario)
        runs.append(run)
    return runs


@dataclass(frozen=True)
class MonitorCalibration:
    """Thresholds calibrated on randomized matched plants, with the values behind them.

    Attributes
    ----------
    count, seed, margin
        How many variants, the random seed, and the factor on the largest value.
    ranges : VariantRanges
    unexplained, drift, lag_ratio : tuple of float
        Each variant's monitor values.
    unexplained_threshold, drift_threshold : float
        ``margin * max`` over the variants.
    lag_spread : float
        ``margin * max |k tau_hat|`` over the variants: the lag the monitor reads in
        plants that have none.  The actuator rule ``k tau_hat > 0.1`` is only
        resolvable when this is below 0.1.
    false_alarm_bound : float
        ``1 / (count + 1)``, the largest probability that a new matched variant
        flags a calibrated monitor.
    """

    count: int
    seed: int
    margin: float
    ranges: VariantRanges
    unexplained: tuple[float, ...]
    drift: tuple[float, ...]
    lag_ratio: tuple[float, ...]
    unexplained_threshold: float
    drift_threshold: float
    lag_spread: float
    false_alarm_bound: float
    variants: tuple[dict[str, float], ...] = field(default=(), repr=False)


def calibrate_monitors(config: Configuration | None = None, *, count: int = 20,
                       seed: int = 0, margin: float = 1.5,
                       ranges: VariantRanges | None = None) -> MonitorCalibration:
    """Calibrate the exogenous-residual and drift thresholds on matched plants.

    Draws ``count`` matched variants of ``config`` (:func:`sample_variants`), runs
    each, reads its monitors over its own window, and sets each threshold to
    ``margin`` times the largest value.

    Each variant is an independent draw of one distribution (the ranges, uniformly,
    and one of :data:`_NOISE_SEEDS` noise realizations), so a new matched plant drawn
    the same way exceeds the largest of the ``count`` values with probability at most
    ``1 / (count + 1)``: each of the ``count + 1`` is equally likely to be the strict
    largest.  That is a probability over the calibration's draw and the new plant's
    together; it bounds each monitor's false-alarm rate on average over calibrations.

    Raises
    ------
    ValueError
        If ``margin < 1`` or ``count < 1``, or if a variant gives no finite reading
        (leaving it out would break the bound).
    """
    if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 1):
        raise ValueError(f"`margin` must be a number >= 1; got {margin!r}.")
    base = (config or Configuration()).replace(disturbance_amplitude=0.0)
    variants = sample_variants(base, count, seed, ranges)
    runs = run_variants(variants, Scenario.MATCHED, base.final_time)
    readings = [_read(run) for run in runs]
    unexplained = tuple(r[0] for r in readings)
    drifts = [r[1] for r in readings]
    lag = tuple(r[2] for r in readings)
    rows = tuple({name: getattr(v, name) for name in _DRAWN} for v in variants)
    for index, values in enumerate(zip(unexplained, drifts, lag)):
        # a missing value cannot be left out: 1/(n+1) counts every variant, and the
        # audit flags a non-finite reading
        if not all(math.isfinite(v) for v in values):
            raise ValueError(
                f"calibration variant {index} ({rows[index]}) gave no finite monitor "
                f"reading (unexplained, drift, k tau_hat = {values}); narrow `ranges` to "
                f"plants the controller tracks.")
    return MonitorCalibration(
        count, seed, float(margin), ranges or VariantRanges(), unexplained, tuple(drifts),
        lag, margin * float(np.nanmax(unexplained)), margin * float(np.nanmax(drifts)),
        margin * float(np.nanmax(np.abs(lag))), 1.0 / (count + 1), rows)


def _read(run: Trajectory) -> tuple[float, float, float]:
    """The residual, drift and ``k tau_hat`` readings the audit takes of ``run``."""
    reading = identify_plant(run)
    drift = estimate_drift(run, reading.start)
    if run.diverged or not np.all(np.isfinite(run.x)):
        return math.nan, drift, math.nan
    # material=inf: the readings only, no selection
    compared = compare_hypotheses(run, material=math.inf)
    return compared.basis_held_out, drift, run.config.feedback_gain * compared.tau_hat


def calibrated(thresholds: object, calibration: MonitorCalibration) -> object:
    """Return ``thresholds`` (an ``AuditThresholds``) with the calibrated values."""
    return replace(thresholds, unexplained_residual=calibration.unexplained_threshold,
                   drift=calibration.drift_threshold)
