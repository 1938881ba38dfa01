"""The closed loop's right-hand sides (Sections 11 and 12), written twice for speed.

:func:`_scalar_rate` runs over plain Python floats for one run (a call costs about
2 us, where numpy spends some 40 us on 4-element arrays); :func:`_loop_rates` over
numpy arrays for a batch, built from :mod:`adaptive_audit.models` and
:mod:`adaptive_audit.controllers`.  Both give the same rates, bit for bit, as the
single vectorised right-hand side they replace (tests/test_simulate.py loads it from
git).  :func:`~adaptive_audit.simulate.simulate` and ``simulate_batch`` integrate them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from adaptive_audit.configuration import Configuration
from adaptive_audit.controllers import adaptation_rate, commanded_input
from adaptive_audit.models import (
    actuator_rate,
    disturbance_signal,
    measurement_noise,
    noise_components,
    plant_rate,
    reference_signal,
    regressor,
)


# -- the closed loop ---------------------------------------------------------------
class _LoopParameters:
    """Configuration values for the vectorised right-hand side.

    A value every member shares is kept as a Python float, one that differs as an
    array with one entry per member; numpy broadcasts either against the states.
    """

    _NAMES = ("theta1", "theta2", "feedback_gain", "gamma1", "gamma2",
              "actuator_time_constant", "leakage", "e_modification", "dead_zone",
              "disturbance_amplitude", "disturbance_frequency", "reference_amplitude",
              "reference_frequency", "state_limit", "noise_amplitude",
              "unmodeled_coefficient")

    def __init__(self, configs: Sequence[Configuration]) -> None:
        self.basis = configs[0].basis
        self.unmodeled = configs[0].unmodeled_term
        self.noisy = any(c.noise_amplitude > 0 for c in configs)
        self.noise = noise_components(configs[0].noise_bandwidth, configs[0].noise_seed)
        for name in self._NAMES:
            setattr(self, name, _shared_or_array([getattr(c, name) for c in configs]))
        self.projection_bound = _shared_or_array(
            [math.inf if c.projection_bound is None else c.projection_bound for c in configs])
        self.has_unmodeled_term = any(c.unmodeled_coefficient != 0 for c in configs)
        self.leaky = any(c.leakage != 0 for c in configs)
        # e-modification, dead zone and projection need the full law of
        # controllers.adaptation_rate; the gradient law with leakage does not.
        self.modified = any(c.e_modification != 0 or c.dead_zone != 0
                            or c.projection_bound is not None for c in configs)


def _shared_or_array(values: list[float]) -> float | np.ndarray:
    first = values[0]
    if all(v == first for v in values):
        return float(first)
    return np.array(values, dtype=float)


def _loop_rates(t: Any, x: Any, z: Any, theta1_hat: Any, theta2_hat: Any,
                p: _LoopParameters, hidden: bool) -> tuple[Any, Any, Any, Any]:
    """``(x', z', theta1_hat', theta2_hat')`` of the closed loop (Sections 4 and 11).

    Every argument broadcasts: members along the last axis, and (for the dense
    output's extra stages) solver steps along the first, with ``t`` shaped to match.
    """
    r, r_rate = reference_signal(t, p.reference_amplitude, p.reference_frequency)
    phi = regressor(p.basis, x)
    # The controller acts on the measured state x + n(t); the plant on the true x.
    if p.noisy:
        measured = x + measurement_noise(t, p.noise_amplitude, *p.noise)
        phi_measured = regressor(p.basis, measured)
    else:
        measured, phi_measured = x, phi
    error = measured - r
    command = commanded_input((theta1_hat, theta2_hat), phi_measured, error, r_rate,
                              p.feedback_gain)
    if hidden:
        applied, z_rate = z, actuator_rate(z, command, p.actuator_time_constant)
    else:
        applied, z_rate = command, 0.0
    forcing = disturbance_signal(t, p.disturbance_amplitude, p.disturbance_frequency)
    if p.has_unmodeled_term:
        # The true plant may hold a term c psi(x) outside the controller's basis.
        forcing = forcing + p.unmodeled_coefficient * regressor((p.unmodeled,), x)[0]
    x_rate = plant_rate((p.theta1, p.theta2), phi, applied, forcing)
    if p.modified:
        rate1, rate2 = adaptation_rate((theta1_hat, theta2_hat), phi_measured, error,
                                       (p.gamma1, p.gamma2), p.leakage, p.e_modification,
                                       p.dead_zone, p.projection_bound)
    else:
        # adaptation_rate with D(e) = e and no projection: the gradient law and leakage.
        rate1 = p.gamma1 * phi_measured[0] * error
        rate2 = p.gamma2 * phi_measured[1] * error
        if p.leaky:
            rate1 = rate1 - p.leakage * theta1_hat
            rate2 = rate2 - p.leakage * theta2_hat
    return x_rate, z_rate, rate1, rate2


def _closed_loop_rate(t: float, y: np.ndarray, p: _LoopParameters, hidden: bool,
                      freeze: bool) -> np.ndarray:
    """Right-hand side for the stacked state ``[x..., z..., a..., b...]``.

    With ``freeze``, a member whose ``|x|`` has reached its ``state_limit`` stops
    (all its rates are zero), so that it cannot stall the batch's shared step.
    """
    states = y.reshape(4, -1)
    out = np.empty_like(states)
    out[0], out[1], out[2], out[3] = _loop_rates(t, *states, p, hidden)
    if freeze:
        out *= np.abs(states[0]) < p.state_limit
    return out.ravel()


def _stage_rate(p: _LoopParameters, hidden: bool, freeze: bool
                ) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """:func:`_closed_loop_rate` at many times at once: ``t`` (S,), ``y`` (S, 4N)."""
    def rate(t: np.ndarray, y: np.ndarray) -> np.ndarray:
        states = y.reshape(y.shape[0], 4, -1)
        out = np.empty_like(states)
        x = states[:, 0]
        rates = _loop_rates(t[:, None], x, states[:, 1], states[:, 2], states[:, 3], p, hidden)
        for index, value in enumerate(rates):
            out[:, index] = value
        if freeze:
            out *= (np.abs(x) < p.state_limit)[:, None, :]
        return out.reshape(y.shape)

    return rate


#: :data:`~adaptive_audit.models.BASIS_FUNCTIONS` on one float, bit for bit what numpy
#: gives on an array: ``x^3`` is two products in both (IEEE arithmetic, the same on
#: every CPU; numpy's ``x**3`` would go through a SIMD ``pow`` that differs from libm's
#: in the last bit for a few per cent of arguments, and by CPU), ``tanh`` goes through
#: numpy here too; ``math.sin`` and ``math.cos`` are checked against numpy's in the tests.
_SCALAR_BASIS: dict[str, Callable[[float], float]] = {
    "1": lambda x: 1.0,
    "x": lambda x: x,
    "x^2": lambda x: x * x,
    "x^3": lambda x: x * x * x,
    "x|x|": lambda x: x * abs(x),
    "sin(x)": math.sin,
    "cos(x)": math.cos,
    "tanh(x)": lambda x: float(np.tanh(x)),
}


def _scalar_rate(cfg: Configuration, hidden: bool) -> Callable[[float, np.ndarray], list[float]]:
    """The right-hand side of one closed loop over plain Python floats.

    The equations of :func:`_loop_rates`, term for term and in the same order of
    operations, so that the rates are the vectorised ones bit for bit: the reference
    and disturbance (Section 12), the regressor of the true and of the measured state
    (:data:`_SCALAR_BASIS`), the command ``u_c = -theta_hat^T phi + r' - k e``,
    the plant ``x' = theta^T phi + v + d + c psi(x)``, the hidden actuator
    ``tau z' = -z + u_c``, and the adaptive law with leakage, e-modification, dead
    zone and projection (Section 4, :mod:`adaptive_audit.controllers`).

    Parameters
    ----------
    cfg : Configuration
        A resolved configuration (the scenario's disturbance filled in).
    hidden : bool
        Whether the hidden actuator sits before the plant.

    Returns
    -------
    callable
        ``rate(t, y)`` for ``solve_ivp``: ``t`` [s], ``y = (x, z, theta1_hat,
        theta2_hat)``; returns the four rates as a list of floats.
    """
    phi1, phi2 = (_SCALAR_BASIS[name] for name in cfg.basis)
    psi = _SCALAR_BASIS[cfg.unmodeled_term]
    unmodeled = cfg.unmodeled_coefficient
    amplitude, frequency = cfg.reference_amplitude, cfg.reference_frequency
    amplitude_rate = amplitude * frequency
    disturbance, disturbance_frequency = cfg.disturbance_amplitude, cfg.disturbance_frequency
    theta1, theta2, gain = cfg.theta1, cfg.theta2, cfg.feedback_gain
    gamma1, gamma2, leakage, tau = cfg.gamma1, cfg.gamma2, cfg.leakage, cfg.actuator_time_constant
    nu, width, bound = cfg.e_modification, cfg.dead_zone, cfg.projection_bound
    noisy = cfg.noise_amplitude > 0
    frequencies, phases = noise_components(cfg.noise_bandwidth, cfg.noise_seed)
    # measurement_noise's A sqrt(2/M), multiplied in the same order
    noise_scale = cfg.noise_amplitude * math.sqrt(2.0 / frequencies.size)
    sin, cos = math.sin, math.cos

    def rate(t: float, y: np.ndarray) -> list[float]:
        x, z, theta1_hat, theta2_hat = y.tolist()
        phase = frequency * t
        r, r_rate = amplitude * sin(phase), amplitude_rate * cos(phase)
        p1, p2 = phi1(x), phi2(x)
        if noisy:
            measured = x + noise_scale * float(np.sin(frequencies * t + phases).sum())
            m1, m2 = phi1(measured), phi2(measured)
        else:
            measured, m1, m2 = x, p1, p2
        error = measured - r
        command = -theta1_hat * m1 - theta2_hat * m2 + r_rate - gain * error
        if hidden:
            applied, z_rate = z, (command - z) / tau
        else:
            applied, z_rate = command, 0.0
        forcing = disturbance * sin(disturbance_frequency * t)
        if unmodeled:
            forcing = forcing + unmodeled * psi(x)
        x_rate = theta1 * p1 + theta2 * p2 + applied + forcing
        effective = error
        if width:
            # D(e) = sign(e) max(|e| - delta, 0)
            magnitude = max(abs(error) - width, 0.0)
            effective = math.copysign(magnitude, error) if error else 0.0
        rate1 = gamma1 * m1 * effective - leakage * theta1_hat - nu * abs(effective) * theta1_hat
        rate2 = gamma2 * m2 * effective - leakage * theta2_hat - nu * abs(effective) * theta2_hat
        if bound is not None:
            # projection: no update that pushes an estimate on the box's face outward
            if abs(theta1_hat) >= bound and theta1_hat * rate1 > 0:
                rate1 = 0.0
            if abs(theta2_hat) >= bound and theta2_hat * rate2 > 0:
                rate2 = 0.0
        return [x_rate, z_rate, rate1, rate2]

    return rate


