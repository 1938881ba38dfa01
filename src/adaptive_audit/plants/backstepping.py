"""Unmatched uncertainty: Problem 3's plant and adaptive backstepping (Section 6).

The plant ``x1' = x2 + theta x1^2``, ``x2' = u`` has its unknown term in the first
equation and the input in the second: a one-step cancellation at the input cannot
remove ``theta x1^2``.  It is in strict-feedback form, though, so ``x2`` can serve as
a virtual control.  With ``z1 = x1 - r`` and the tuning-function design (Krstic,
Kanellakopoulos and Kokotovic, 1992):

    alpha = -c1 z1 - theta_hat x1^2 + r'            (virtual control)
    z2 = x2 - alpha
    tau = z1 x1^2 - z2 (d alpha / d x1) x1^2        (tuning function)
    theta_hat' = gamma tau
    u = -z1 - c2 z2 + (d alpha/d x1)(x2 + theta_hat x1^2) + (d alpha/d theta_hat) gamma tau
        + c1 r' + r''

with ``d alpha/d x1 = -c1 - 2 theta_hat x1`` and ``d alpha/d theta_hat = -x1^2``.  Then
``V = z1^2/2 + z2^2/2 + theta_tilde^2/(2 gamma)`` has ``V' = -c1 z1^2 - c2 z2^2``.

The *naive* design treats the plant as if the unknown term sat in the input's
equation: ``u = -theta_hat x1^2 - k1 z1 - k2 (x2 - r') + r''``, with ``theta_hat' =
gamma x1^2 z1``.  The term it cancels is not where ``theta`` acts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from adaptive_audit.configuration import require_positive
from adaptive_audit.plants.integration import integrate_on_grid

if TYPE_CHECKING:
    from adaptive_audit.simulate import Trajectory

__all__ = ["BacksteppingRun", "simulate_strict_feedback", "ActuatorAwareRun",
           "RelativeDegreeComparison", "compare_relative_degree",
           "simulate_actuator_aware"]

DESIGNS = ("backstepping", "naive")


@dataclass(frozen=True, eq=False)
class BacksteppingRun:
    """One run on Problem 3's plant.

    ``lyapunov`` is ``z1^2/2 + z2^2/2 + theta_tilde^2/(2 gamma)`` for the backstepping
    design (NaN for the naive one, which has no such function).
    """

    design: str
    time: np.ndarray
    x1: np.ndarray
    x2: np.ndarray
    theta_hat: np.ndarray
    reference: np.ndarray
    z1: np.ndarray
    z2: np.ndarray
    lyapunov: np.ndarray
    diverged: bool
    divergence_time: float | None
    c1: float
    c2: float


def simulate_strict_feedback(design: str = "backstepping", *, theta: float = 1.0,
                             gamma: float = 2.0, c1: float = 2.0, c2: float = 2.0,
                             x0: tuple[float, float] = (1.5, 0.0), theta_hat0: float = 0.0,
                             reference_amplitude: float = 0.5,
                             reference_frequency: float = 0.5, final_time: float = 20.0,
                             dt: float = 0.001, state_limit: float = 50.0) -> BacksteppingRun:
    """Simulate ``design`` ("backstepping" or "naive") on ``x1' = x2 + theta x1^2, x2' = u``.

    For "naive", ``c1`` and ``c2`` are the gains ``k1``, ``k2``.
    """
    if design not in DESIGNS:
        raise ValueError(f"unknown design `{design}`; allowed: {', '.join(DESIGNS)}.")
    require_positive(gamma=gamma, c1=c1, c2=c2, final_time=final_time, dt=dt,
                     state_limit=state_limit)
    a, w = reference_amplitude, reference_frequency

    def reference(t):
        return (a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t))

    def signals(t, x1, x2, estimate):
        r, r1, r2 = reference(t)
        z1 = x1 - r
        alpha = -c1 * z1 - estimate * x1**2 + r1
        z2 = x2 - alpha
        d_alpha_dx1 = -c1 - 2 * estimate * x1
        tau = z1 * x1**2 - z2 * d_alpha_dx1 * x1**2
        return r, r1, r2, z1, z2, d_alpha_dx1, tau

    def rate(t: float, s: np.ndarray) -> list[float]:
        x1, x2, estimate = s  # numpy scalars: x**2 of a wild stage is inf
        _, r1, r2, z1, z2, d_alpha_dx1, tau = signals(t, x1, x2, estimate)
        if design == "backstepping":
            u = (-z1 - c2 * z2 + d_alpha_dx1 * (x2 + estimate * x1**2)
                 - x1**2 * gamma * tau + c1 * r1 + r2)
            estimate_rate = gamma * tau
        else:
            u = -estimate * x1**2 - c1 * z1 - c2 * (x2 - r1) + r2
            estimate_rate = gamma * x1**2 * z1
        return [x2 + theta * x1**2, u, estimate_rate]

    # x1 carries theta x1^2 and can escape in finite time; x2 is driven hard by design
    # at first, so the limit watches x1.
    run = integrate_on_grid(rate, [x0[0], x0[1], theta_hat0], final_time, dt,
                            limit=(0, state_limit))
    grid = run.time
    x1, x2, estimate = run.values
    r, _, _, z1, z2, _, _ = signals(grid, x1, x2, estimate)
    lyapunov = (0.5 * z1**2 + 0.5 * z2**2 + 0.5 * (theta - estimate) ** 2 / gamma
                if design == "backstepping" else np.full(grid.size, math.nan))
    return BacksteppingRun(design, grid, x1, x2, estimate, r, z1, z2, lyapunov, run.diverged,
                           run.divergence_time, c1, c2)


@dataclass(frozen=True, eq=False)
class ActuatorAwareRun:
    """The case study's hidden-actuator plant under a controller that models the actuator."""

    time: np.ndarray
    x: np.ndarray
    z: np.ndarray
    theta_hat: np.ndarray
    reference: np.ndarray
    z1: np.ndarray
    z2: np.ndarray
    lyapunov: np.ndarray
    diverged: bool


def simulate_actuator_aware(*, theta: tuple[float, float] = (0.8, -0.4),
                            gammas: tuple[float, float] = (4.0, 1.5), c1: float = 3.0,
                            c2: float = 3.0, tau: float = 0.12, x0: float = 0.25,
                            disturbance_amplitude: float = 0.0, final_time: float = 20.0,
                            dt: float = 0.001) -> ActuatorAwareRun:
    """Adaptive backstepping through the actuator (the "change the controller order" remedy).

    Plant ``x' = theta1 x + theta2 x^3 + z + d``, ``tau z' = -z + u``, with ``tau`` known
    and ``z`` measured.  With ``phi = [x, x^3]``, ``z1 = x - r``,
    ``alpha = -theta_hat^T phi + r' - c1 z1`` and ``z2 = z - alpha``:

        theta_hat' = Gamma phi (z1 - z2 d alpha/dx)
        u = z + tau (-z1 - c2 z2 + d alpha/dx (theta_hat^T phi + z)
                     + d alpha/d theta_hat . theta_hat' + c1 r' + r'')

    gives ``V' = -c1 z1^2 - c2 z2^2`` for ``V = z1^2/2 + z2^2/2 + theta_tilde^T
    Gamma^-1 theta_tilde / 2`` when ``d = 0``.  The lesson's reference ``0.6 sin 0.5t``.
    """
    g = np.asarray(gammas, dtype=float)
    th = np.asarray(theta, dtype=float)

    def reference(t):
        return 0.6 * np.sin(0.5 * t), 0.3 * np.cos(0.5 * t), -0.15 * np.sin(0.5 * t)

    def pieces(t, x, z, a, b):
        r, r1, r2 = reference(t)
        z1 = x - r
        alpha = -a * x - b * x**3 + r1 - c1 * z1
        z2 = z - alpha
        d_alpha_dx = -a - 3 * b * x**2 - c1
        weight = z1 - z2 * d_alpha_dx
        return r, r1, r2, z1, z2, d_alpha_dx, weight

    def rate(t: float, s: np.ndarray) -> list[float]:
        x, z, a, b = s  # numpy scalars: x**2 of a wild stage is inf
        _, r1, r2, z1, z2, d_alpha_dx, weight = pieces(t, x, z, a, b)
        a_rate, b_rate = g[0] * x * weight, g[1] * x**3 * weight
        # d alpha / d theta_hat = -phi
        u = z + tau * (-z1 - c2 * z2 + d_alpha_dx * (a * x + b * x**3 + z)
                       - x * a_rate - x**3 * b_rate + c1 * r1 + r2)
        d = disturbance_amplitude * np.sin(4.0 * t)
        return [th[0] * x + th[1] * x**3 + z + d, (u - z) / tau, a_rate, b_rate]

    run = integrate_on_grid(rate, [x0, 0.0, 0.0, 0.0], final_time, dt, limit=(0, 25.0))
    grid = run.time
    x, z, a, b = run.values
    r, _, _, z1, z2, _, _ = pieces(grid, x, z, a, b)
    tilde = th[:, None] - np.vstack([a, b])
    lyapunov = 0.5 * z1**2 + 0.5 * z2**2 + 0.5 * np.sum(tilde**2 / g[:, None], axis=0)
    return ActuatorAwareRun(grid, x, z, np.vstack([a, b]).T, r, z1, z2, lyapunov,
                            run.diverged)


@dataclass(frozen=True)
class RelativeDegreeComparison:
    """The failure table's first row: a degree-one design on a degree-two plant.

    Attributes
    ----------
    nominal : Trajectory
        The case study's controller on its hidden-actuator plant without the
        disturbance (``tau = 0.12`` s): the actuator alone breaks the design.
    aware : ActuatorAwareRun
        Adaptive backstepping through the actuator (``tau`` known, ``z`` measured).
    identity_defect, aware_identity_defect : float
        ``V(0) - V(T) - int_0^T (dissipation) dt`` of each (Simpson's rule): the
        work of the residual the degree-one design leaves, and ~0 for backstepping.
    nominal_rms, aware_rms : float
        Their RMS tracking errors.
    """

    nominal: Trajectory
    aware: ActuatorAwareRun
    identity_defect: float
    aware_identity_defect: float
    nominal_rms: float
    aware_rms: float


def compare_relative_degree() -> RelativeDegreeComparison:
    """Run both designs of :class:`RelativeDegreeComparison` (Sections 6 and 17)."""
    from scipy.integrate import simpson

    from adaptive_audit.configuration import Configuration, Scenario
    from adaptive_audit.metrics import rms_error, rms_tracking_error
    from adaptive_audit.simulate import simulate

    nominal = simulate(Configuration(disturbance_amplitude=0.0), Scenario.HIDDEN)
    gain = nominal.config.feedback_gain
    defect = float((nominal.lyapunov[0] - nominal.lyapunov[-1])
                   - simpson(gain * nominal.error**2, x=nominal.time))
    aware = simulate_actuator_aware()
    aware_defect = float((aware.lyapunov[0] - aware.lyapunov[-1])
                         - simpson(3.0 * aware.z1**2 + 3.0 * aware.z2**2, x=aware.time))
    return RelativeDegreeComparison(nominal, aware, defect, aware_defect,
                                    rms_tracking_error(nominal),
                                    rms_error(aware.x, aware.reference))
