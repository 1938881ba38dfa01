"""One simulated closed loop, sampled on its output grid (the result of
:func:`~adaptive_audit.simulate.simulate`)."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from adaptive_audit.configuration import Configuration, Scenario
from adaptive_audit.controllers import commanded_input
from adaptive_audit.models import (
    disturbance_signal,
    measurement_noise,
    noise_components,
    reference_signal,
    regressor,
)

__all__ = ["Trajectory"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One simulated closed loop, sampled on the output grid.

    Attributes
    ----------
    scenario : Scenario
        The plant the controller drove.
    config : Configuration
        The configuration used, with scenario defaults resolved.
    time : ndarray, shape (n,)
        Output grid [s].
    x, z : ndarray, shape (n,)
        Plant state and actuator state (``z`` stays 0 in the matched plant).
    theta_hat : ndarray, shape (n, 2)
        Parameter estimates.
    diverged : bool
        Whether ``|x|`` reached ``state_limit``.
    divergence_time : float or None
        When it did [s]; exact for :func:`simulate`, within one output step for
        :func:`simulate_batch`.
    status : int
        ``solve_ivp``'s status: 0 finished, 1 stopped by the divergence event,
        -1 the solver failed (``message`` says why).
    message : str
        The solver's message.

    Notes
    -----
    Samples after a divergence or a solver failure are ``NaN``.  The derived
    signals (``error``, ``commanded_input``, ``residual``, ``lyapunov``, ...)
    are computed from the samples with the same model functions the solver used.
    """

    scenario: Scenario
    config: Configuration
    time: np.ndarray
    x: np.ndarray
    z: np.ndarray
    theta_hat: np.ndarray
    diverged: bool = False
    divergence_time: float | None = None
    status: int = 0
    message: str = ""

    # -- derived signals ---------------------------------------------------------
    @functools.cached_property
    def _reference(self) -> tuple[np.ndarray, np.ndarray]:
        cfg = self.config
        return reference_signal(self.time, cfg.reference_amplitude, cfg.reference_frequency)

    @property
    def reference(self) -> np.ndarray:
        """``r(t)``."""
        return self._reference[0]

    @property
    def reference_rate(self) -> np.ndarray:
        """``r'(t)``, the exact derivative fed forward by the controller."""
        return self._reference[1]

    @property
    def error(self) -> np.ndarray:
        """Tracking error ``e = x - r`` of the true state."""
        return self.x - self.reference

    @functools.cached_property
    def regressor(self) -> list[np.ndarray]:
        """``phi(x)`` of the true state along the trajectory."""
        return regressor(self.config.basis, self.x)

    @functools.cached_property
    def measurement_noise(self) -> np.ndarray:
        """The sensor noise ``n(t)`` (zeros when ``noise_amplitude`` is 0)."""
        cfg = self.config
        if cfg.noise_amplitude == 0:
            return np.zeros_like(self.time)
        return measurement_noise(self.time, cfg.noise_amplitude,
                                 *noise_components(cfg.noise_bandwidth, cfg.noise_seed))

    @property
    def measured_x(self) -> np.ndarray:
        """What the controller sees: ``x + n(t)``."""
        return self.x + self.measurement_noise

    @functools.cached_property
    def commanded_input(self) -> np.ndarray:
        """The controller's command ``u_c``, computed from the measured state."""
        cfg = self.config
        measured = self.measured_x
        # without noise the measured state is x itself, and so is its regressor
        phi = self.regressor if cfg.noise_amplitude == 0 else regressor(cfg.basis, measured)
        return commanded_input((self.theta_hat[:, 0], self.theta_hat[:, 1]), phi,
                               measured - self.reference, self.reference_rate,
                               cfg.feedback_gain)

    @property
    def applied_input(self) -> np.ndarray:
        """What acts on the plant: ``u_c`` (matched) or the actuator state ``z``."""
        return self.z if self.scenario is Scenario.HIDDEN else self.commanded_input

    @functools.cached_property
    def disturbance(self) -> np.ndarray:
        """``d(t)``."""
        cfg = self.config
        return disturbance_signal(self.time, cfg.disturbance_amplitude, cfg.disturbance_frequency)

    @property
    def unmodeled_term(self) -> np.ndarray:
        """``c psi(x)``, the true plant's term outside the basis (zeros when ``c = 0``)."""
        cfg = self.config
        return cfg.unmodeled_coefficient * regressor((cfg.unmodeled_term,), self.x)[0]

    @property
    def residual(self) -> np.ndarray:
        """``Delta = (v - u_c) + d + c psi(x)``: what the nominal proof ignores.

        The actuator's lag, the disturbance, and any plant term outside the basis
        (Section 11, Problem 5).
        """
        return self.applied_input - self.commanded_input + self.disturbance + self.unmodeled_term

    @property
    def parameter_error(self) -> np.ndarray:
        """``theta_tilde = theta - theta_hat``, shape (n, 2)."""
        return np.asarray(self.config.theta) - self.theta_hat

    @property
    def lyapunov(self) -> np.ndarray:
        """``V = e^2/2 + theta_tilde^T Gamma^-1 theta_tilde / 2`` (Section 4).

        An estimate with ``gamma = 0`` is not adapted; its constant error has no
        finite weight and is left out of ``V``.
        """
        value = 0.5 * self.error**2
        for index, gamma in enumerate((self.config.gamma1, self.config.gamma2)):
            if gamma > 0:
                value = value + 0.5 * self.parameter_error[:, index] ** 2 / gamma
        return value

    @property
    def finite(self) -> np.ndarray:
        """Mask of the samples before any divergence or failure."""
        return np.isfinite(self.x)

    @property
    def theta_hat_final(self) -> np.ndarray:
        """The estimates at the last finite sample."""
        return self.theta_hat[np.flatnonzero(self.finite)[-1]]

    def plot(self, axes: Any = None, **kwargs: Any) -> Any:
        """Draw tracking and estimates; see :func:`adaptive_audit.plotting.plot_trajectories`."""
        from adaptive_audit.plotting import plot_trajectories

        return plot_trajectories([self], axes=axes, **kwargs)


