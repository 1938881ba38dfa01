"""Online monitors of the model class: what a running loop can measure (Sections 10, 11).

The audit needs to tell apart three things that all make the tracking error
nonzero: the estimates' own error (the adaptive loop is still learning), an
unmodelled *dynamic* in the input channel (the hidden actuator of Section 11), and
an *exogenous* input outside the model (a disturbance, sensor noise, a term outside
the basis).  A prediction error ``x' - theta_hat^T phi - u_c`` mixes all three.

Identification in the loop, from measured signals only
-------------------------------------------------------
The monitor does not use ``theta_hat`` at all.  Over a trailing window it fits the
plant's own equation, extended by a first-order actuator lag,

    x' = theta^T phi(x) + u_c - tau u_c' + w(t),                            (M1)

where ``z - u_c = -tau s/(tau s + 1) u_c ~ -tau u_c'`` for a fast actuator (the
singular-perturbation expansion; Kokotovic, Khalil and O'Reilly, 1986).  Every
signal passes through the same causal filter ``F(s) = lambda^2/(s + lambda)^2``, so
that no derivative is ever taken of a measured signal: ``F s x`` and ``F s u_c``
are proper, causal filters of ``x`` and ``u_c`` (the "filtered regressor" or
state-variable-filter form of identification; Ioannou and Sun, 1996, Ch. 4).
The fit is by instrumental variables, with the instruments ``F phi_i(r)`` and
``F s phi_i(r)`` made from the reference alone: the feedback makes ``u_c``
correlated with any disturbance, which biases least squares, and the reference is
not (Soderstrom and Stoica, 1989, Ch. 8).  The fit gives

* ``theta`` identified over the window -- what the estimates should be;
* ``tau_hat`` [s], the input channel's lag; ``k tau_hat`` against the fast-actuator
  rule ``k tau <= 0.1`` names the *actuator* assumption;
* the RMS of the unexplained part ``F w`` -- an input that neither the basis nor a
  lag explains names an *exogenous* residual (disturbance, noise, a term outside
  the basis);
* a normalised excitation measure: the smallest eigenvalue of the correlation
  matrix of the instrumented regressors (dimensionless, 0 to 1).

In the matched plant without noise (M1) holds exactly with ``tau = 0`` and
``w = 0``; everything the fit then reports is discretisation error.

The window is one reference period ``2 pi / omega`` ending at the run's end (or at
``end``), after a settling time: a shorter window would read the reference's own
periodic wobble as a trend.

Thresholds
----------
The exogenous-residual and drift thresholds are calibrated on randomized *matched*
plants (:func:`calibrate_monitors`): the largest value over ``n`` variants times a
margin.  For exchangeable variants, a new matched plant exceeds the largest of ``n``
values with probability at most ``1/(n + 1)``; the margin makes it smaller.  That
is the stated false-alarm rate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from adaptive_audit.configuration import Configuration, Scenario
from adaptive_audit.models import regressor
from adaptive_audit.simulate import Trajectory, simulate_batch

__all__ = [
    "FILTER_BANDWIDTH",
    "SETTLING_TIME",
    "PlantIdentification",
    "VariantRanges",
    "MonitorCalibration",
    "causal_filter",
    "monitor_window",
    "identify_plant",
    "estimate_drift",
    "sample_variants",
    "calibrate_monitors",
    "truncate",
    "audit_horizon",
    "run_variants",
    "filtered_prediction_error",
]

#: ``lambda`` of the monitor filter ``lambda^2/(s + lambda)^2`` [rad/s]: above the
#: reference band (``omega <= 1``), below the sensor noise (50 rad/s).
FILTER_BANDWIDTH = 10.0

#: Time the monitors wait before their window may start [s]: the error's and the
#: filter's start-up transients (``e^{-k t}``, ``e^{-lambda t}``) have decayed.
SETTLING_TIME = 7.0


def causal_filter(values: np.ndarray, dt: float, numerator: Sequence[float],
                  denominator: Sequence[float]) -> np.ndarray:
    """Filter sampled ``values`` by a proper transfer function, causally.

    The filter is discretised by the bilinear (Tustin) rule at the sampling rate
    ``1/dt``; output sample ``n`` uses input samples ``0..n`` only.  Zero initial
    state: pass a signal that starts at 0 (subtract its first sample) when its
    derivative is filtered.
    """
    from scipy import signal  # here, not at import: scipy.signal takes half a second to load

    b, a = signal.bilinear(list(numerator), list(denominator), fs=1.0 / dt)
    return signal.lfilter(b, a, values)


def monitor_window(config: Configuration, *, end: float | None = None,
                   window: float | None = None,
                   settling: float = SETTLING_TIME) -> tuple[float, float]:
    """Return the monitors' window ``(start, end)`` [s].

    The window is ``window`` seconds, one reference period ``2 pi / omega`` when
    omitted, ending at ``end`` (the run's end when omitted).

    Raises
    ------
    ValueError
        If the window would start before ``settling``: the run is too short for
        this reference; the message says how long it must be.
    """
    stop = config.final_time if end is None else float(end)
    length = 2 * math.pi / config.reference_frequency if window is None else float(window)
    if not (math.isfinite(length) and length > 0):
        raise ValueError(f"the monitor window must be a positive number of seconds; "
                         f"got {window!r}.")
    if stop - length < settling - 1e-9:
        raise ValueError(f"the monitors need {settling:g} s of settling and a window of "
                         f"{length:.3g} s (one reference period): the run must last at least "
                         f"{settling + length:.3g} s; it ends at {stop:g} s.")
    return stop - length, stop


def audit_horizon(config: Configuration, settling: float = SETTLING_TIME,
                  window: float | None = None) -> float:
    """Return the shortest run [s] that holds the settling time and one window."""
    length = 2 * math.pi / config.reference_frequency if window is None else window
    return max(config.final_time, settling + length)


@dataclass(frozen=True)
class PlantIdentification:
    """What the loop's measured signals say about the plant over one window (M1).

    Attributes
    ----------
    start, end : float
        The window [s].
    theta : tuple of float
        The basis coefficients identified over the window (units of ``theta``).
    lag : float
        ``tau_hat`` [s], the input channel's first-order lag; 0 in the model class.
    lag_ratio : float
        ``k tau_hat`` (dimensionless), against the fast-actuator rule ``k tau <= 0.1``.
    unexplained : float
        RMS of the filtered part of ``x'`` that neither the basis, the command nor
        the lag explains [units of x / s].
    prediction : float
        RMS of the filtered prediction error ``F (x' - theta_hat^T phi - u_c)``
        of the controller's own model [units of x / s], for comparison.
    excitation : float
        Smallest eigenvalue of the correlation matrix of the instrumented
        regressors (dimensionless; 1 = orthogonal, 0 = not identifiable).
    """

    start: float
    end: float
    theta: tuple[float, float]
    lag: float
    lag_ratio: float
    unexplained: float
    prediction: float
    excitation: float


def truncate(run: Trajectory, end: float) -> Trajectory:
    """Return ``run`` cut at the first sample at or after ``end`` [s].

    The result is what a run that stopped there would be: the loop is causal.
    """
    if end >= run.time[-1] - 1e-12:
        return run
    count = min(int(np.searchsorted(run.time, end - 1e-9)) + 1, len(run.time))
    cfg = run.config.replace(final_time=float(run.time[count - 1]))
    diverged = run.diverged and run.divergence_time is not None and run.divergence_time <= end
    return Trajectory(run.scenario, cfg, run.time[:count], run.x[:count], run.z[:count],
                      run.theta_hat[:count], diverged,
                      run.divergence_time if diverged else None, run.status, run.message)


def identify_plant(run: Trajectory, *, window: float | None = None,
                   settling: float = SETTLING_TIME,
                   bandwidth: float = FILTER_BANDWIDTH) -> PlantIdentification:
    """Fit (M1) over the trailing window of ``run`` by instrumental variables.

    Uses only what the controller has: the measured state ``x + n``, its own
    command ``u_c``, the reference ``r`` and the estimates ``theta_hat`` (the last
    for the prediction-error RMS only).

    Parameters
    ----------
    run : Trajectory
    window : float, optional
        Window length [s]; one reference period when omitted.
    settling : float
        Earliest start of the window [s].
    bandwidth : float
        ``lambda`` of the filter ``lambda^2 / (s + lambda)^2`` [rad/s].

    Returns
    -------
    PlantIdentification
        All fields ``NaN`` when the run diverged before the window ended.
    """
    cfg = run.config
    start, end = monitor_window(cfg, end=float(run.time[-1]), window=window, settling=settling)
    if run.diverged or not np.all(np.isfinite(run.x)):
        nan = math.nan
        return PlantIdentification(start, end, (nan, nan), nan, nan, nan, nan, nan)
    dt = float(run.time[1] - run.time[0])
    lam = float(bandwidth)
    low = ([lam**2], [1.0, 2 * lam, lam**2])            # F(s)
    slope = ([lam**2, 0.0], [1.0, 2 * lam, lam**2])     # F(s) s

    def smooth(values: np.ndarray) -> np.ndarray:
        return causal_filter(values, dt, *low)

    def rate(values: np.ndarray) -> np.ndarray:
        return causal_filter(values - values[0], dt, *slope)

    measured = run.measured_x
    phi = regressor(cfg.basis, measured)
    command = run.commanded_input
    target = rate(measured) - smooth(command)                        # F (x' - u_c)
    columns = np.stack([smooth(phi[0]), smooth(phi[1]), -rate(command)], axis=1)
    phi_r = regressor(cfg.basis, run.reference)
    instruments = np.stack([smooth(phi_r[0]), smooth(phi_r[1]), rate(phi_r[0]),
                            rate(phi_r[1])], axis=1)

    inside = run.time >= start - 1e-9
    y, g, z = target[inside], columns[inside], instruments[inside]
    projected = z @ np.linalg.lstsq(z, g, rcond=None)[0]            # two-stage LS
    beta = np.linalg.lstsq(projected, y, rcond=None)[0]
    unexplained = y - g @ beta
    scale = np.sqrt(np.mean(projected**2, axis=0))
    if np.all(scale > 0):
        normal = projected / scale
        correlation = normal.T @ normal / len(normal)
        excitation = float(np.linalg.eigvalsh(correlation)[0])
    else:
        excitation = 0.0
    lag = float(beta[2])
    return PlantIdentification(
        start, end, (float(beta[0]), float(beta[1])), lag, cfg.feedback_gain * lag,
        float(np.sqrt(np.mean(unexplained**2))),
        float(np.sqrt(np.mean(filtered_prediction_error(run, lam)[inside] ** 2))), excitation)


def estimate_drift(run: Trajectory, start: float) -> float:
    """Return how fast the estimates still move after ``start``, in ``V``'s metric.

    Each estimate is fitted by a least-squares line over ``[start, T]``; the result
    is ``sqrt(sum_i slope_i^2 / gamma_i)`` [units of x / s], the rate of change of
    ``sqrt(theta_hat^T Gamma^-1 theta_hat)`` a steady trend would give: the two
    estimates' slopes have different units, and ``Gamma^-1`` is the weight ``V``
    gives them (Section 4).  ``NaN`` if fewer than two finite samples lie there.
    """
    mask = run.finite & (run.time >= start - 1e-9)
    if mask.sum() < 2:
        return math.nan
    slopes = np.polyfit(run.time[mask], run.theta_hat[mask], 1)[0]
    total = 0.0
    for slope_value, gamma in zip(slopes, (run.config.gamma1, run.config.gamma2)):
        if gamma > 0:
            total += slope_value**2 / gamma
    return float(math.sqrt(total))


@dataclass(frozen=True)
class VariantRanges:
    """Ranges of the randomized plants a calibration or a screen draws from.

    Uniform draws; every variant stays inside the model class unless the screen
    adds an actuator or a disturbance.  ``noise`` is the sensor-noise RMS range.
    """

    x0: tuple[float, float] = (-0.5, 0.5)
    reference_amplitude: tuple[float, float] = (0.3, 1.0)
    reference_frequency: tuple[float, float] = (0.3, 1.0)
    theta1: tuple[float, float] = (0.5, 1.2)
    theta2: tuple[float, float] = (-0.6, -0.2)
    noise_amplitude: tuple[float, float] = (0.0, 0.002)

    def __post_init__(self) -> None:
        for name in ("x0", "reference_amplitude", "reference_frequency", "theta1", "theta2",
                     "noise_amplitude"):
            low, high = getattr(self, name)
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ValueError(f"range `{name}` must be two finite numbers, low <= high; "
                                 f"got {(low, high)!r}.")
        if self.reference_frequency[0] <= 0 or self.reference_amplitude[0] <= 0:
            raise ValueError("the reference's amplitude and frequency ranges must be positive.")
        if self.noise_amplitude[0] < 0:
            raise ValueError("the noise range must be >= 0.")


#: Noise seeds the variants cycle through (each batch shares one).
_NOISE_SEEDS = 4


def sample_variants(config: Configuration, count: int, seed: int,
                    ranges: VariantRanges | None = None,
                    **changes: float) -> list[Configuration]:
    """Draw ``count`` randomized variants of ``config`` (with ``changes`` applied).

    Each variant's horizon is long enough for its own monitor window; the
    variants share the longest, and :func:`truncate` cuts each back to its own.
    """
    if not (isinstance(count, int) and count >= 1):
        raise ValueError(f"`count` must be a positive integer; got {count!r}.")
    bounds = ranges or VariantRanges()
    rng = np.random.default_rng(seed)
    horizon = max(config.final_time, SETTLING_TIME + 2 * math.pi / bounds.reference_frequency[0])
    variants = []
    for index in range(count):
        draw = {name: float(rng.uniform(*getattr(bounds, name)))
                for name in ("x0", "reference_amplitude", "reference_frequency", "theta1",
                             "theta2", "noise_amplitude")}
        variants.append(config.replace(final_time=horizon, noise_seed=index % _NOISE_SEEDS,
                                       **draw, **changes))
    return variants


def run_variants(variants: Sequence[Configuration], scenario: Scenario | str,
                 final_time: float = 20.0) -> list[Trajectory]:
    """Simulate variants (batched by noise seed), each cut to its own audit horizon.

    A variant's horizon is ``final_time``, or longer when its reference period
    needs it (:func:`audit_horizon`).
    """
    scenario = Scenario.parse(scenario)
    runs: list[Trajectory | None] = [None] * len(variants)
    groups: dict[int, list[int]] = {}
    for index, variant in enumerate(variants):
        groups.setdefault(variant.noise_seed, []).append(index)
    for members in groups.values():
        for index, run in zip(members, simulate_batch([variants[i] for i in members],
                                                      scenario)):
            own = audit_horizon(variants[index].replace(final_time=final_time))
            runs[index] = truncate(run, own)
    return [run for run in runs if run is not None]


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

    Raises
    ------
    ValueError
        If ``margin < 1`` or ``count < 1``.
    """
    if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 1):
        raise ValueError(f"`margin` must be a number >= 1; got {margin!r}.")
    base = (config or Configuration()).replace(disturbance_amplitude=0.0)
    variants = sample_variants(base, count, seed, ranges)
    runs = run_variants(variants, Scenario.MATCHED, base.final_time)
    readings = [identify_plant(run) for run in runs]
    drifts = [estimate_drift(run, reading.start) for run, reading in zip(runs, readings)]
    unexplained = tuple(r.unexplained for r in readings)
    lag = tuple(r.lag_ratio for r in readings)
    rows = tuple({name: getattr(v, name) for name in
                  ("x0", "reference_amplitude", "reference_frequency", "theta1", "theta2",
                   "noise_amplitude")} for v in variants)
    return MonitorCalibration(
        count, seed, float(margin), ranges or VariantRanges(), unexplained, tuple(drifts),
        lag, margin * float(np.nanmax(unexplained)), margin * float(np.nanmax(drifts)),
        margin * float(np.nanmax(np.abs(lag))), 1.0 / (count + 1), rows)


def calibrated(thresholds: object, calibration: MonitorCalibration) -> object:
    """Return ``thresholds`` (an ``AuditThresholds``) with the calibrated values."""
    return replace(thresholds, unexplained_residual=calibration.unexplained_threshold,
                   drift=calibration.drift_threshold)


def filtered_prediction_error(run: Trajectory,
                              bandwidth: float = FILTER_BANDWIDTH) -> np.ndarray:
    """Return ``F (x' - theta_hat^T phi - u_c)`` at every sample, causally [x/s].

    The controller's own model's prediction error, through the monitor filter
    ``F(s) = lambda^2 / (s + lambda)^2``: equal to ``F (theta_tilde^T phi + Delta)``
    up to the filter's start-up.  No numerical derivative: ``F s`` acts on ``x``.
    A supervisor can watch it sample by sample.
    """
    cfg = run.config
    dt = float(run.time[1] - run.time[0])
    lam = float(bandwidth)
    den = [1.0, 2 * lam, lam**2]
    measured = run.measured_x
    phi = regressor(cfg.basis, measured)
    model = run.theta_hat[:, 0] * phi[0] + run.theta_hat[:, 1] * phi[1] + run.commanded_input
    return (causal_filter(measured - measured[0], dt, [lam**2, 0.0], den)
            - causal_filter(model, dt, [lam**2], den))
