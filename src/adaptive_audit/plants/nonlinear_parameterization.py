"""Uncertainty nonlinear in the parameter: sin(theta x) and exp(theta x) (Section 7).

For ``f(x, theta)`` nonlinear in ``theta``, the estimation mismatch is, by the
mean-value theorem, ``f(x, theta) - f(x, theta_hat) = df/dtheta(x, xi) (theta -
theta_hat)`` for some ``xi`` between ``theta_hat`` and ``theta``.  The multiplier
depends on the unknown ``xi``; :func:`mean_value_point` finds it numerically to show
how it moves with ``x``.

:func:`simulate_local_gradient` runs the tempting fix: the scalar plant
``x' = f(x, theta) + u`` under ``u = -f(x, theta_hat) + r' - k e`` and a gradient law
on the local linearization, ``theta_hat' = gamma e df/dtheta(x, theta_hat)``.  Its
Lyapunov derivative is ``V' = -k e^2 + e R_2`` with the Taylor remainder
``R_2 = f(x, theta) - f(x, theta_hat) - df/dtheta(x, theta_hat) theta_tilde``, which
is small only while ``theta_hat`` stays near ``theta``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from adaptive_audit.configuration import require_positive
from adaptive_audit.plants.integration import integrate_on_grid

__all__ = ["FUNCTIONS", "mean_value_point", "LocalGradientRun", "simulate_local_gradient"]

#: ``name -> (f(x, theta), df/dtheta(x, theta))``.
FUNCTIONS: dict[str, tuple[Callable, Callable]] = {
    "sin": (lambda x, th: np.sin(th * x), lambda x, th: x * np.cos(th * x)),
    "exp": (lambda x, th: np.exp(th * x), lambda x, th: x * np.exp(th * x)),
}


def _function(name: str) -> tuple[Callable, Callable]:
    if name not in FUNCTIONS:
        raise ValueError(f"unknown function `{name}`; allowed: {', '.join(FUNCTIONS)}.")
    return FUNCTIONS[name]


def mean_value_point(name: str, x: float, theta: float, theta_hat: float) -> float:
    """Return a ``xi`` between ``theta_hat`` and ``theta`` with the mean-value property.

    ``f(x, theta) - f(x, theta_hat) = df/dtheta(x, xi) (theta - theta_hat)``.  Where
    several exist (``sin``), the one closest to ``theta_hat`` is returned.

    Raises
    ------
    ValueError
        If ``theta == theta_hat`` (every point qualifies) or the name is unknown.
    """
    f, df = _function(name)
    if theta == theta_hat:
        raise ValueError("`theta` and `theta_hat` are equal; the mean-value point is "
                         "not defined.")
    slope = (f(x, theta) - f(x, theta_hat)) / (theta - theta_hat)
    grid = np.linspace(theta_hat, theta, 2001)
    gap = df(x, grid) - slope
    if np.any(gap == 0):
        return float(grid[np.flatnonzero(gap == 0)[0]])
    change = np.flatnonzero(np.sign(gap[:-1]) != np.sign(gap[1:]))
    if change.size == 0:  # the derivative touches the slope without crossing
        return float(grid[np.argmin(np.abs(gap))])
    i = int(change[0])
    return float(brentq(lambda th: df(x, th) - slope, grid[i], grid[i + 1], xtol=1e-14))


@dataclass(frozen=True, eq=False)
class LocalGradientRun:
    """One run of the local-linearization adaptive law.

    Attributes
    ----------
    time, x, reference, theta_hat : ndarray
    remainder : ndarray
        The Taylor remainder ``R_2`` along the run.
    theta : float
    """

    function: str
    theta: float
    time: np.ndarray
    x: np.ndarray
    reference: np.ndarray
    theta_hat: np.ndarray
    remainder: np.ndarray

    @property
    def error(self) -> np.ndarray:
        return self.x - self.reference


def simulate_local_gradient(name: str = "sin", *, theta: float = 2.0, theta_hat0: float = 1.5,
                            gamma: float = 5.0, feedback_gain: float = 2.0,
                            reference_amplitude: float = 1.2, reference_frequency: float = 0.8,
                            x0: float = 0.0, final_time: float = 40.0,
                            dt: float = 0.01,
                            projection: tuple[float, float] | None = None) -> LocalGradientRun:
    """Simulate ``x' = f(x, theta) + u`` under the local-linearization law.

    ``projection = (low, high)`` keeps the estimate in a known interval: the
    initial estimate is clipped into it, and the update is set to zero where it
    would leave (the standard projection, Ioannou and Sun 1996, Ch. 8).
    """
    f, df = _function(name)
    require_positive(gamma=gamma, feedback_gain=feedback_gain, final_time=final_time, dt=dt)
    if projection is not None and not (math.isfinite(projection[0])
                                       and math.isfinite(projection[1])
                                       and projection[0] < projection[1]):
        raise ValueError(f"`projection` must be (low, high) with low < high; got {projection!r}.")
    a, w = reference_amplitude, reference_frequency

    def rate(t: float, y: np.ndarray) -> list[float]:
        x, estimate = y.tolist()
        r, r_rate = a * math.sin(w * t), a * w * math.cos(w * t)
        e = x - r
        u = -f(x, estimate) + r_rate - feedback_gain * e
        update = gamma * e * df(x, estimate)
        if projection is not None and ((estimate <= projection[0] and update < 0)
                                       or (estimate >= projection[1] and update > 0)):
            update = 0.0
        return [f(x, theta) + u, update]

    start = theta_hat0 if projection is None else min(max(theta_hat0, projection[0]),
                                                      projection[1])
    run = integrate_on_grid(rate, [x0, start], final_time, dt, rtol=1e-9, atol=1e-11)
    x, estimate = run.values
    time = run.time
    remainder = f(x, theta) - f(x, estimate) - df(x, estimate) * (theta - estimate)
    return LocalGradientRun(name, theta, time, x, a * np.sin(w * time), estimate, remainder)
