"""Small plants for Section 6's failure-mode table: input direction and zero dynamics.

**Unknown or changing input direction.** ``x' = a x + b(t) u`` with ``a > 0``. A
controller that assumes ``b > 0`` uses ``u = -k x``; if ``b < 0`` it destabilizes.
The Nussbaum-type design (Chapter 16) needs no sign: ``u = N(zeta) x`` with
``zeta' = x^2`` and ``N(zeta) = zeta^2 cos(zeta)``.  From ``V = x^2/2``,
``V' = (a + b N(zeta)) zeta'``, so ``x(t)^2/2 - x0^2/2 = a zeta + b int_0^zeta N``;
``N`` swings both ways with growing amplitude, so ``zeta`` cannot grow without bound
and ``x -> 0``, whatever the sign of ``b``.

**Unstable zero dynamics.** Output ``y``, internal state ``eta``:
``y' = a y + eta + u``, ``eta' = lambda eta + y``.  With ``y = 0`` the internal
dynamics are ``eta' = lambda eta``, unstable for ``lambda > 0`` (non-minimum phase).
The tracking law ``u = -a y - eta + r' - k (y - r)`` makes ``y`` follow ``r`` exactly
while ``eta`` grows like ``exp(lambda t)``.  Redesigning the regulated output as
``w = y + beta eta`` gives zero dynamics ``eta' = (lambda - beta) eta``, stable for
``beta > lambda``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptive_audit.plants.integration import integrate_on_grid

__all__ = ["DirectionRun", "simulate_input_direction", "nussbaum_gain",
           "ZeroDynamicsRun", "simulate_zero_dynamics"]


def nussbaum_gain(zeta: np.ndarray | float) -> np.ndarray | float:
    """``N(zeta) = zeta^2 cos(zeta)``: a Nussbaum function (its running mean swings
    to plus and minus infinity)."""
    return zeta**2 * np.cos(zeta)


@dataclass(frozen=True, eq=False)
class DirectionRun:
    """``time, x, u, zeta`` (``zeta`` is zero for the fixed-sign controller)."""

    controller: str
    time: np.ndarray
    x: np.ndarray
    u: np.ndarray
    zeta: np.ndarray
    diverged: bool
    divergence_time: float | None


def simulate_input_direction(controller: str = "nussbaum", *, a: float = 1.0,
                             b: float = -2.0, b_after: float | None = None,
                             switch_time: float = 10.0, gain: float = 3.0, x0: float = 1.0,
                             final_time: float = 20.0, dt: float = 0.001,
                             state_limit: float = 50.0) -> DirectionRun:
    """``x' = a x + b u`` (``b`` becomes ``b_after`` at ``switch_time`` if given).

    ``controller`` is "nussbaum" or "fixed sign" (``u = -gain x``, right for ``b > 0``).
    """
    if controller not in ("nussbaum", "fixed sign"):
        raise ValueError(f"unknown controller `{controller}`; allowed: nussbaum, fixed sign.")
    if b == 0 or b_after == 0:
        raise ValueError("the input gain `b` must not be zero (assumption 3 of Section 3).")

    def gain_at(t: float) -> float:
        return b if b_after is None or t < switch_time else b_after

    def rate(t: float, s: np.ndarray) -> list[float]:
        x, zeta = s.tolist()
        u = nussbaum_gain(zeta) * x if controller == "nussbaum" else -gain * x
        return [a * x + gain_at(t) * u, x * x if controller == "nussbaum" else 0.0]

    run = integrate_on_grid(rate, [x0, 0.0], final_time, dt, limit=(0, state_limit),
                            max_step=0.01)
    grid, diverged, when = run.time, run.diverged, run.divergence_time
    x, zeta = run.values
    u = nussbaum_gain(zeta) * x if controller == "nussbaum" else -gain * x
    return DirectionRun(controller, grid, x, u, zeta, diverged, when)


@dataclass(frozen=True, eq=False)
class ZeroDynamicsRun:
    """``time, y, eta, reference`` and the regulated output ``w = y + beta eta``."""

    time: np.ndarray
    y: np.ndarray
    eta: np.ndarray
    reference: np.ndarray
    regulated: np.ndarray
    beta: float
    diverged: bool
    divergence_time: float | None


def simulate_zero_dynamics(lam: float = 0.5, *, beta: float = 0.0, a: float = 1.0,
                           gain: float = 3.0, reference_amplitude: float = 0.5,
                           reference_frequency: float = 0.5, final_time: float = 20.0,
                           dt: float = 0.001, state_limit: float = 1e3) -> ZeroDynamicsRun:
    """Track ``r`` with the regulated output ``w = y + beta eta`` (``beta = 0``: ``w = y``).

    ``w' = a y + eta + u + beta (lam eta + y)``, so
    ``u = -a y - eta - beta (lam eta + y) + r' - gain (w - r)`` gives ``w' - r' = -gain (w - r)``.
    """
    amp, freq = reference_amplitude, reference_frequency

    def rate(t: float, s: np.ndarray) -> list[float]:
        y, eta = s.tolist()
        r, r_rate = amp * math.sin(freq * t), amp * freq * math.cos(freq * t)
        w = y + beta * eta
        u = -a * y - eta - beta * (lam * eta + y) + r_rate - gain * (w - r)
        return [a * y + eta + u, lam * eta + y]

    run = integrate_on_grid(rate, [0.0, 0.1], final_time, dt, limit=(1, state_limit),
                            max_step=0.01)
    grid, diverged, when = run.time, run.diverged, run.divergence_time
    y, eta = run.values
    return ZeroDynamicsRun(grid, y, eta, amp * np.sin(freq * grid), y + beta * eta, beta,
                           diverged, when)
