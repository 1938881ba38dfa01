"""Figures of merit for a trajectory and the ultimate bound of Section 5.

Each metric uses only the finite samples of a trajectory (those before any
divergence), as the lesson's ``np.nanmean`` does.

The ultimate bound.  With a residual ``|Delta| <= Delta_bar`` the error equation
gives ``V' = -k e^2 + e Delta``, and Young's inequality with ``0 < eps < 2k``
gives ``V' <= -(k - eps/2) e^2 + Delta_bar^2 / (2 eps)``, negative outside

    rho(eps) = Delta_bar / sqrt(2 eps (k - eps/2)).

``rho`` is smallest where ``2 eps (k - eps/2) = 2 k eps - eps^2`` is largest:
``d/d eps (2 k eps - eps^2) = 2k - 2 eps = 0`` gives ``eps* = k`` (a maximum, the
second derivative being -2), and then ``2 eps (k - eps/2) = k^2``, so
``rho(eps*) = Delta_bar / k``.  Problem 2 (``Delta_bar = 0.2``, ``k = eps = 4``)
is this optimum: ``rho = 0.05``.
"""

from __future__ import annotations

import math

import numpy as np

from adaptive_audit.simulate import Trajectory

__all__ = [
    "rms_error",
    "rms_tracking_error",
    "trailing_window",
    "steady_state_error",
    "parameter_error_norm",
    "final_parameter_error",
    "estimate_drift_rate",
    "excitation_level",
    "residual_bound",
    "optimal_young_epsilon",
    "ultimate_bound_radius",
]


def rms_error(x: np.ndarray, reference: np.ndarray) -> float:
    """Return ``sqrt(mean((x_i - r_i)^2))`` over the samples where ``x`` is finite.

    The lesson's RMS, for any sampled state and reference (a port's CSV columns, a
    plant of :mod:`adaptive_audit.plants`).
    """
    finite = np.isfinite(x)
    return float(np.sqrt(np.mean((x[finite] - reference[finite]) ** 2)))


def rms_tracking_error(trajectory: Trajectory) -> float:
    """Return ``sqrt(mean(e_i^2))`` over the finite output samples (the lesson's RMS)."""
    return rms_error(trajectory.x, trajectory.reference)


def trailing_window(trajectory: Trajectory, window: float) -> np.ndarray:
    """Mask of the finite samples in the last ``window`` seconds of ``trajectory``.

    Raises
    ------
    ValueError
        If ``window`` is not a positive number of seconds.
    """
    if not (isinstance(window, (int, float)) and math.isfinite(window) and window > 0):
        raise ValueError(f"`window` must be a positive number of seconds; got {window!r}.")
    return trajectory.finite & (trajectory.time >= trajectory.time[-1] - window)


def steady_state_error(trajectory: Trajectory, window: float = 5.0) -> float:
    """Return ``max |e|`` over the last ``window`` seconds [same unit as ``x``].

    This peak is what compares with an ultimate-bound radius.  A run that diverged
    before the window has no finite sample there, and its error is ``inf``.
    """
    mask = trailing_window(trajectory, window)
    if not mask.any():
        return math.inf
    return float(np.max(np.abs(trajectory.error[mask])))


def parameter_error_norm(trajectory: Trajectory) -> np.ndarray:
    """Return ``||theta - theta_hat(t)||`` at every sample (NaN after divergence)."""
    return np.linalg.norm(trajectory.parameter_error, axis=1)


def final_parameter_error(trajectory: Trajectory) -> float:
    """Return ``||theta - theta_hat||`` at the last finite sample."""
    return float(np.linalg.norm(np.asarray(trajectory.config.theta) - trajectory.theta_hat_final))


def estimate_drift_rate(trajectory: Trajectory, window: float = 5.0) -> float:
    """Return the norm of the estimates' trend over the last ``window`` seconds [1/s].

    Each estimate is fitted by a least-squares line over the window; the result is
    the norm of the two slopes.  A trend, unlike an oscillation about a fixed value,
    means the estimates are still being pushed somewhere (Section 17, point 2).
    ``NaN`` if fewer than two finite samples lie in the window.
    """
    mask = trailing_window(trajectory, window)
    if mask.sum() < 2:
        return math.nan
    slopes = np.polyfit(trajectory.time[mask], trajectory.theta_hat[mask], 1)[0]
    return float(np.linalg.norm(slopes))


def excitation_level(trajectory: Trajectory, window: float | None = None) -> float:
    """Return the smallest eigenvalue of the window average of ``phi phi^T`` (Section 4).

    ``lambda_min( (1/w) int_{T-w}^{T} phi(x(t)) phi(x(t))^T dt )``, by the trapezoid
    rule over the finite samples of the trailing ``window`` (the whole run when
    omitted).  The regressor is persistently exciting over windows of that length
    when this stays bounded away from zero; only then do the estimates converge
    to the true parameters.  Units: those of ``phi`` squared.
    """
    mask = trajectory.finite if window is None else trailing_window(trajectory, window)
    if mask.sum() < 2:
        return math.nan
    time = trajectory.time[mask]
    phi = np.stack([np.asarray(p)[mask] for p in trajectory.regressor], axis=1)
    outer = phi[:, :, None] * phi[:, None, :]
    average = np.trapezoid(outer, time, axis=0) / (time[-1] - time[0])
    return float(np.linalg.eigvalsh(average)[0])


def residual_bound(trajectory: Trajectory, window: float | None = None) -> float:
    """Return the measured ``sup |Delta(t)|`` (Section 11).

    Over all finite samples, or over the trailing ``window`` seconds: the residual's
    steady-state size, without the start-up transient (the hidden actuator starts at
    rest while ``u_c(0) = r'(0) - k e(0)``, so ``|Delta(0)|`` grows with ``k``).
    ``NaN`` if the window holds no finite sample.
    """
    mask = trajectory.finite if window is None else trailing_window(trajectory, window)
    if not mask.any():
        return math.nan
    return float(np.max(np.abs(trajectory.residual[mask])))


def optimal_young_epsilon(feedback_gain: float) -> float:
    """Return the ``eps`` that minimises the Section 5 radius: ``eps* = k``."""
    _check_positive("feedback_gain", feedback_gain)
    return float(feedback_gain)


def ultimate_bound_radius(residual_bound: float, feedback_gain: float,
                          epsilon: float | None = None) -> float:
    """Return ``rho = Delta_bar / sqrt(2 eps (k - eps/2))`` (Section 5, Problem 2).

    Parameters
    ----------
    residual_bound : float
        ``Delta_bar >= 0``, the bound on ``|Delta|``.
    feedback_gain : float
        ``k > 0`` [1/s].
    epsilon : float, optional
        Young's-inequality weight, ``0 < eps < 2k``; the minimising ``eps* = k``
        when omitted, which gives ``rho = Delta_bar / k``.

    Returns
    -------
    float
        The radius outside which the Lyapunov upper bound is negative; a
        sufficient bound, not a prediction of the steady-state error.

    Examples
    --------
    >>> ultimate_bound_radius(0.2, 4.0, 4.0)
    0.05
    """
    if not (isinstance(residual_bound, (int, float)) and math.isfinite(residual_bound)
            and residual_bound >= 0):
        raise ValueError(f"`residual_bound` must be a finite number >= 0; got {residual_bound!r}.")
    _check_positive("feedback_gain", feedback_gain)
    eps = optimal_young_epsilon(feedback_gain) if epsilon is None else epsilon
    if not (isinstance(eps, (int, float)) and 0 < eps < 2 * feedback_gain):
        raise ValueError(f"`epsilon` must lie in (0, 2k) = (0, {2 * feedback_gain!r}); "
                         f"got {eps!r}.")
    return float(residual_bound / math.sqrt(2 * eps * (feedback_gain - eps / 2)))


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"`{name}` must be a positive finite number; got {value!r}.")
