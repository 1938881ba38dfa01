"""Identification in the loop: what a running loop can measure (Sections 10, 11).

The audit needs to tell apart three things that all make the tracking error
nonzero: the estimates' own error (the adaptive loop is still learning), an
unmodelled *dynamic* in the input channel (the hidden actuator of Section 11), and
an *exogenous* input outside the model (a disturbance, sensor noise, a term outside
the basis).  A prediction error ``x' - theta_hat^T phi - u_c`` mixes all three.

From measured signals only
--------------------------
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

The window is :data:`PERIODS` reference periods ending at the run's end (or at
``end``), after a settling time: a window shorter than a period would read the
reference's own periodic wobble as a trend, and one period lets an input at a nearby
frequency pass for a lag.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from adaptive_audit.configuration import Configuration
from adaptive_audit.models import regressor
from adaptive_audit.simulate import Trajectory

__all__ = ["FILTER_BANDWIDTH", "SETTLING_TIME", "PERIODS", "CONSTANT_REFERENCE_WINDOW",
           "default_window", "PlantIdentification", "causal_filter",
           "monitor_window", "audit_horizon", "window_samples", "identify_plant",
           "estimate_drift", "filtered_prediction_error"]

#: ``lambda`` of the monitor filter ``lambda^2/(s + lambda)^2`` [rad/s]: above the
#: reference band (``omega <= 1``), below the sensor noise (50 rad/s).
FILTER_BANDWIDTH = 10.0

#: Time the monitors wait before their window may start [s]: the error's and the
#: filter's start-up transients (``e^{-k t}``, ``e^{-lambda t}``) have decayed.
SETTLING_TIME = 7.0

#: Reference periods the monitors' window spans.  Over one period an input at a
#: nearby frequency is nearly a function of the reference and reads as a lag; over
#: several it decorrelates, and each period is one fold of the cross-validation in
#: :mod:`.hypotheses`.
PERIODS = 4

#: The window [s] under a constant reference (no period to count).
CONSTANT_REFERENCE_WINDOW = 40.0


def default_window(config: Configuration) -> float:
    """The monitors' window [s]: :data:`PERIODS` reference periods (or
    :data:`CONSTANT_REFERENCE_WINDOW` under a constant reference)."""
    omega = config.reference_frequency
    return PERIODS * 2 * math.pi / omega if omega > 0 else CONSTANT_REFERENCE_WINDOW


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

    The window is ``window`` seconds, :func:`default_window` when omitted, ending at
    ``end`` (the run's end when omitted).

    Raises
    ------
    ValueError
        If the window would start before ``settling``: the run is too short for
        this reference; the message says how long it must be.
    """
    stop = config.final_time if end is None else float(end)
    length = default_window(config) if window is None else float(window)
    if not (math.isfinite(length) and length > 0):
        raise ValueError(f"the monitor window must be a positive number of seconds; "
                         f"got {window!r}.")
    if stop - length < settling - 1e-9:
        raise ValueError(f"the monitors need {settling:g} s of settling and a window of "
                         f"{length:.3g} s: the run must last at least "
                         f"{settling + length:.3g} s; it ends at {stop:g} s.")
    return stop - length, stop


def audit_horizon(config: Configuration, settling: float = SETTLING_TIME,
                  window: float | None = None) -> float:
    """Return the shortest run [s] that holds the settling time and one window."""
    length = default_window(config) if window is None else window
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




def window_samples(run: Trajectory, start: float) -> np.ndarray:
    """Mask of the finite samples of ``run`` at or after ``start`` [s] (a monitor window)."""
    return run.finite & (run.time >= start - 1e-9)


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
        Window length [s]; :func:`default_window` when omitted.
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

    inside = window_samples(run, start)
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
    mask = window_samples(run, start)
    if mask.sum() < 2:
        return math.nan
    slopes = np.polyfit(run.time[mask], run.theta_hat[mask], 1)[0]
    total = 0.0
    for slope_value, gamma in zip(slopes, (run.config.gamma1, run.config.gamma2)):
        if gamma > 0:
            total += slope_value**2 / gamma
    return float(math.sqrt(total))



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
