"""Function approximation on a compact set: a Gaussian RBF adaptive controller (Section 9).

On ``Omega = [low, high]`` an unknown continuous ``f`` is written
``f(x) = W*^T sigma(x) + eps(x)`` with Gaussian features ``sigma`` (Sanner and
Slotine, 1992) and ``sup_Omega |eps| <= eps_bar``.  The controller for
``x' = f(x) + u`` is ``u = -W_hat^T sigma(x) + r' - k e`` with
``W_hat' = Gamma sigma(x) e``.  Inside ``Omega`` this is the residual case of
Section 5 with ``Delta = eps``: practical stability.  Outside, the Gaussians fade,
the network stops compensating, and ``eps`` is as large as ``f`` itself.

A *reference governor* is one mechanism that keeps the state in ``Omega``: it feeds
the controller ``r_s = R tanh(r / R)`` (with its exact derivative) instead of
``r``, with ``R`` inside ``Omega``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from adaptive_audit.configuration import require_positive
from adaptive_audit.plants.integration import integrate_on_grid

__all__ = ["GaussianNetwork", "ApproximationRun", "best_weights", "simulate_rbf_control"]


@dataclass(frozen=True)
class GaussianNetwork:
    """Gaussian features ``sigma_i(x) = exp(-(x - c_i)^2 / (2 w^2))`` on a domain.

    Build with :meth:`on_domain`: ``count`` centres spread evenly over ``domain``,
    the width equal to their spacing.
    """

    centers: tuple[float, ...]
    width: float
    domain: tuple[float, float]

    @classmethod
    def on_domain(cls, domain: tuple[float, float] = (-2.0, 2.0),
                  count: int = 15) -> GaussianNetwork:
        low, high = domain
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ValueError(f"`domain` must be (low, high) with low < high; got {domain!r}.")
        if isinstance(count, bool) or not isinstance(count, int) or count < 2:
            raise ValueError(f"`count` must be an integer >= 2; got {count!r}.")
        centers = np.linspace(low, high, count)
        return cls(tuple(float(c) for c in centers), float(centers[1] - centers[0]),
                   (float(low), float(high)))

    def features(self, x: np.ndarray | float) -> np.ndarray:
        """``sigma(x)``: shape ``(len(centers),)`` for a scalar, else ``x.shape + (N,)``."""
        x = np.asarray(x, dtype=float)
        return np.exp(-((x[..., None] - np.asarray(self.centers)) ** 2) / (2 * self.width**2))


def best_weights(network: GaussianNetwork, function: Callable[[np.ndarray], np.ndarray],
                 samples: int = 2001) -> tuple[np.ndarray, float]:
    """Least-squares ``W*`` on the network's domain and ``eps_bar = sup_Omega |f - W*^T sigma|``."""
    x = np.linspace(*network.domain, samples)
    design = network.features(x)
    target = np.asarray(function(x), dtype=float)
    weights, *_ = np.linalg.lstsq(design, target, rcond=None)
    return weights, float(np.max(np.abs(target - design @ weights)))


@dataclass(frozen=True, eq=False)
class ApproximationRun:
    """One run of the RBF adaptive loop.

    Attributes
    ----------
    time, x, reference : ndarray
        ``reference`` is what the plant should follow (the governed one if the
        governor is on).
    weights : ndarray, shape (n, N)
        ``W_hat(t)``.
    approximation_error : ndarray
        ``f(x) - W_hat^T sigma(x)`` along the run: what the network leaves.
    inside : ndarray of bool
        Whether ``x`` lies in the domain.
    diverged : bool
    divergence_time : float or None
    completed : bool
        False when the solver gave up before the end without an escape (a reference
        that went non-finite, say).
    """

    time: np.ndarray
    x: np.ndarray
    reference: np.ndarray
    weights: np.ndarray
    approximation_error: np.ndarray
    inside: np.ndarray
    diverged: bool
    divergence_time: float | None
    completed: bool = True

    @property
    def error(self) -> np.ndarray:
        return self.x - self.reference


def simulate_rbf_control(function: Callable[[np.ndarray], np.ndarray],
                         network: GaussianNetwork, *, reference_amplitude: float = 1.5,
                         reference_frequency: float = 0.5, feedback_gain: float = 3.0,
                         gamma: float = 20.0, governor_radius: float | None = None,
                         x0: float = 0.0, final_time: float = 40.0, dt: float = 0.01,
                         state_limit: float = 20.0,
                         reference: Callable[[Any], tuple[Any, Any]] | None = None
                         ) -> ApproximationRun:
    """Simulate ``x' = f(x) + u`` under the RBF adaptive controller from ``W_hat = 0``.

    ``governor_radius`` ``R`` switches the reference governor on.  ``reference``,
    ``t -> (r, r_dot)`` (scalar or array ``t``), replaces the sinusoid and the
    governor: the grader runs a student's governor this way (Problem 6).
    """
    require_positive(feedback_gain=feedback_gain, gamma=gamma, final_time=final_time, dt=dt,
                     state_limit=state_limit)
    if governor_radius is not None and not governor_radius > 0:
        raise ValueError(f"`governor_radius` must be positive; got {governor_radius!r}.")
    if reference is not None and governor_radius is not None:
        raise ValueError("give `reference` or `governor_radius`, not both.")
    a, w = reference_amplitude, reference_frequency
    given = reference

    def reference(t: np.ndarray | float) -> tuple:
        if given is not None:
            return given(t)
        r, r_rate = a * np.sin(w * t), a * w * np.cos(w * t)
        if governor_radius is None:
            return r, r_rate
        scale = governor_radius
        return scale * np.tanh(r / scale), r_rate / np.cosh(r / scale) ** 2

    def rate(t: float, y: np.ndarray) -> np.ndarray:
        x, weights = y[0], y[1:]
        r, r_rate = reference(t)
        e = x - r
        sigma = network.features(x)
        u = -weights @ sigma + r_rate - feedback_gain * e
        return np.concatenate([[float(function(np.array(x))) + u], gamma * sigma * e])

    start = np.zeros(1 + len(network.centers))
    start[0] = x0
    run = integrate_on_grid(rate, start, final_time, dt, limit=(0, state_limit), rtol=1e-8,
                            atol=1e-10)
    x, weights = run.values[0], run.values[1:].T
    approximation = np.asarray(function(x)) - np.einsum("ij,ij->i", weights, network.features(x))
    low, high = network.domain
    return ApproximationRun(run.time, x, reference(run.time)[0], weights, approximation,
                            (x >= low) & (x <= high), run.diverged, run.divergence_time,
                            run.completed)
