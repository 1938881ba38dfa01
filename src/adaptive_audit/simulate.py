"""Closed-loop simulation with ``scipy.integrate.solve_ivp`` (Sections 11 and 12).

The state is ``(x, z, theta1_hat, theta2_hat)`` as in the lesson.  Two entry points:

* :func:`simulate` integrates one configuration and stops at a terminal event
  when ``|x|`` reaches ``state_limit``, recording the divergence time exactly;
* :func:`simulate_batch` stacks many configurations into one state vector and
  integrates them with a shared step, which is far cheaper than a loop of single
  runs.  A member whose ``|x|`` reaches its limit is frozen, and its divergence
  time is located between the output samples.  The tolerances are divided by
  ``sqrt(N)``: ``solve_ivp`` accepts a step on the RMS of the scaled error over
  all ``4N`` components, and this scaling keeps each member's own error estimate
  within the tolerance a single run would meet.

The equations are written twice, for speed (issue #14): :func:`_scalar_rate` over
plain Python floats for one run (a call costs about 2 us, where numpy spends some
40 us on 4-element arrays), and :func:`_loop_rates` over numpy arrays for a batch,
built from the model and controller functions of :mod:`adaptive_audit.models` and
:mod:`adaptive_audit.controllers`.  Both give the same rates, bit for bit, as the
single vectorised right-hand side they replace (the tests load it from git).

The output grid is sampled from DOP853's own interpolant, as
``solve_ivp(t_eval=...)`` does, and to the last bit the same samples, but not step
by step: :class:`_SampledDOP853` (scipy's solver, unchanged) keeps each accepted
step's stages, and :func:`_dense_samples` evaluates the interpolant's three extra
stages and the samples of many steps at once.  Other methods use ``t_eval``.

Samples after a divergence are ``NaN``, as in the lesson's implementations.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import DOP853, solve_ivp

from adaptive_audit.configuration import Configuration, Scenario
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

__all__ = ["Trajectory", "simulate", "simulate_batch", "time_grid"]

#: Settings every member of one batch must share (they fix the grid and solver).
SHARED_SETTINGS = ("dt", "final_time", "method", "rtol", "atol", "basis", "noise_bandwidth",
                   "noise_seed", "unmodeled_term")

_MIN_RTOL = 2.5e-14  # just above solve_ivp's floor of 100 machine epsilons


def time_grid(config: Configuration) -> np.ndarray:
    """Return the output grid ``linspace(0, final_time, round(final_time/dt) + 1)``."""
    return np.linspace(0.0, config.final_time, config.sample_count)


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


_power = np.power

#: :data:`~adaptive_audit.models.BASIS_FUNCTIONS` on one float, bit for bit what numpy
#: gives on an array: ``x**3`` goes through numpy's power (its SIMD pow differs from
#: libm's in the last bit for a few per cent of arguments), and so does ``tanh``;
#: ``math.sin`` and ``math.cos`` are checked against numpy's in the tests.
_SCALAR_BASIS: dict[str, Callable[[float], float]] = {
    "1": lambda x: 1.0,
    "x": lambda x: x,
    "x^2": lambda x: x * x,
    "x^3": lambda x: float(_power(x, 3.0)),  # 3.0: the int 3 costs a type resolution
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


# -- sampling the output grid ------------------------------------------------------
#: One accepted step: ``(t_old, t, y_old, y, K)``, ``K`` the 13 stages of DOP853.
_Step = tuple[float, float, np.ndarray, np.ndarray, np.ndarray]


class _SampledDOP853(DOP853):
    """scipy's DOP853, unchanged, that keeps the stages of every accepted step.

    ``solve_ivp(t_eval=...)`` builds the dense output after each step: three more
    calls of the right-hand side and a dozen small numpy operations per step, about
    as much as the step itself costs.  This solver records ``(t_old, t, y_old, y,
    K)`` instead, and :func:`_dense_samples` evaluates the same interpolant for all
    steps at once.  ``steps`` is the list to append to (a ``solve_ivp`` option).
    """

    def __init__(self, fun: Callable[..., Any], t0: float, y0: np.ndarray, t_bound: float,
                 *, steps: list[_Step], **options: Any) -> None:
        super().__init__(fun, t0, y0, t_bound, **options)
        self._steps = steps

    def _step_impl(self) -> tuple[bool, str | None]:
        t, y = self.t, self.y
        success, message = super()._step_impl()
        if success:
            self._steps.append((t, self.t, y, self.y, self.K.copy()))
        return success, message


#: State components times steps whose dense output is evaluated together: all steps
#: of a single run at once, 32 steps of a 256-member batch (bounds the memory).
_DENSE_BLOCK = 32 * 1024

#: Up to this many state components, a block's samples are evaluated in one pass.
_GATHER_LIMIT = 16

def _dense_samples(steps: list[_Step], grid: np.ndarray, t_end: float,
                   rate: Callable[[np.ndarray, np.ndarray], np.ndarray],
                   members: int = 1) -> list[np.ndarray]:
    """Sample recorded DOP853 steps on ``grid`` up to ``t_end``; ``NaN`` after it.

    The samples are those of ``solve_ivp(t_eval=grid)``, bit for bit: each step's
    interpolant is built as scipy's ``DOP853._dense_output_impl`` builds it (three
    extra stages, ``F = [dy, h f_old - dy, 2 dy - h (f + f_old), h D K]``, with the
    same ``np.dot`` calls) and evaluated with ``Dop853DenseOutput``'s alternating
    Horner scheme, element by element in the same order.  What is new is that the
    extra stages' right-hand side and the Horner scheme run on many steps and
    points at once.  A grid point belongs to the first step that reaches it, as with
    ``t_eval``.

    Parameters
    ----------
    steps : list
        ``(t_old, t, y_old, y, K)`` of each accepted step (:class:`_SampledDOP853`).
    grid : ndarray
        Output times [s], increasing.
    t_end : float
        Where the integration stopped [s]: the end, a terminal event or a failure.
    rate : callable
        The right-hand side at many times at once, ``rate(t (S,), y (S, n))``.
    members : int
        Configurations stacked in the state as ``[x..., z..., a..., b...]``.

    Returns
    -------
    list of ndarray, shape (4, len(grid))
        Each member's ``x, z, theta1_hat, theta2_hat``, in an array of its own.
    """
    outputs = [np.empty((4, grid.size)) for _ in range(members)]
    last = int(np.searchsorted(grid, t_end, side="right")) if steps else 0
    stops = np.searchsorted(grid[:last], [step[1] for step in steps], side="right")
    starts = np.concatenate(([0], stops[:-1])).astype(int)
    first_stages = DOP853.n_stages + 1
    size = 4 * members
    length = max(1, _DENSE_BLOCK // size)
    for begin in range(0, len(steps), length):
        block = steps[begin:begin + length]
        count = len(block)
        t_old = np.array([step[0] for step in block])
        h = np.array([step[1] for step in block]) - t_old
        y_old = np.array([step[2] for step in block])
        stages = np.empty((count, first_stages + len(DOP853.A_EXTRA), size))
        stages[:, :first_stages] = [step[4] for step in block]
        for s, (a, c) in enumerate(zip(DOP853.A_EXTRA, DOP853.C_EXTRA), start=first_stages):
            # scipy's np.dot(K[:s].T, a[:s]) * h; the stacked matmul calls the same BLAS
            dy = np.matmul(stages[:, :s].transpose(0, 2, 1), a[:s]) * h[:, None]
            stages[:, s] = rate(t_old + c * h, y_old + dy)
        delta = np.array([step[3] for step in block]) - y_old
        f_old, f_new, hh = stages[:, 0], stages[:, first_stages - 1], h[:, None]
        coefficients = np.empty((count, 3 + len(DOP853.D), size))
        coefficients[:, 0] = delta
        coefficients[:, 1] = hh * f_old - delta
        coefficients[:, 2] = 2 * delta - hh * (f_new + f_old)
        coefficients[:, 3:] = h[:, None, None] * np.matmul(DOP853.D, stages)
        first, stop = starts[begin], stops[begin + count - 1]
        counts = stops[begin:begin + count] - starts[begin:begin + count]
        if size <= _GATHER_LIMIT:
            owner = np.repeat(np.arange(count), counts)
            x = (grid[first:stop] - t_old[owner]) / h[owner]
            # np.take keeps the result C-ordered (fancy indexing would stride it)
            by_point = np.take(np.ascontiguousarray(coefficients.transpose(1, 2, 0)), owner, axis=2)
            samples = _horner(by_point, x) + np.take(y_old.T, owner, axis=1)
        else:
            # step by step in scipy's own layout (points, components), written in place
            by_point = np.empty((stop - first, size))
            for k in np.flatnonzero(counts):
                lo, hi = starts[begin + k] - first, stops[begin + k] - first
                x = ((grid[first + lo:first + hi] - t_old[k]) / h[k])[:, None]
                rest = 1 - x
                y = by_point[lo:hi]
                y[...] = 0.0
                for i, f in enumerate(reversed(coefficients[k])):
                    y += f
                    y *= x if i % 2 == 0 else rest
                y += y_old[k]
            samples = np.ascontiguousarray(by_point.T)
        stacked = samples.reshape(4, members, -1)
        for member, output in enumerate(outputs):
            output[:, first:stop] = stacked[:, member]
    for output in outputs:
        output[:, last:] = np.nan
    return outputs


def _horner(coefficients: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``Dop853DenseOutput``'s sum without ``y_old``: ``coefficients`` (7, n, P or 1)."""
    y = np.zeros((coefficients.shape[1], x.size))
    rest = 1 - x
    for i, f in enumerate(reversed(coefficients)):
        y += f
        y *= x if i % 2 == 0 else rest
    return y


def _initial_state(configs: Sequence[Configuration]) -> np.ndarray:
    rows = [[c.x0 for c in configs], [0.0] * len(configs),
            [c.theta1_hat0 for c in configs], [c.theta2_hat0 for c in configs]]
    return np.array(rows, dtype=float).ravel()


def simulate(config: Configuration | None = None,
             scenario: Scenario | str = Scenario.MATCHED) -> Trajectory:
    """Simulate one closed loop.

    Parameters
    ----------
    config : Configuration, optional
        The experiment; the lesson's defaults when omitted.
    scenario : Scenario or {"matched", "hidden"}
        The plant: the controller's own model class, or the one with a hidden
        actuator and disturbance (Section 11).

    Returns
    -------
    Trajectory
        Sampled on :func:`time_grid`; ``diverged`` and ``divergence_time`` are set
        when ``|x|`` reached ``state_limit`` (a result, not an error).

    Examples
    --------
    >>> from adaptive_audit import rms_tracking_error
    >>> round(rms_tracking_error(simulate(scenario="matched")), 6)
    0.038922
    """
    scenario = Scenario.parse(scenario)
    cfg = (config or Configuration()).resolved(scenario)
    hidden = scenario is Scenario.HIDDEN
    grid = time_grid(cfg)

    def limit_reached(t: float, y: np.ndarray, *_: Any) -> float:
        return abs(y[0]) - cfg.state_limit

    limit_reached.terminal = True  # type: ignore[attr-defined]
    limit_reached.direction = 1  # type: ignore[attr-defined]
    solution, (states,) = _integrate(_scalar_rate(cfg, hidden), _initial_state([cfg]), cfg,
                                     grid, _LoopParameters([cfg]), hidden, freeze=False,
                                     rtol=cfg.rtol, atol=cfg.atol, events=limit_reached)
    diverged = solution.status == 1
    return _trajectory(scenario, cfg, grid, states, diverged,
                       float(solution.t_events[0][0]) if diverged else None,
                       solution.status, solution.message)


def _integrate(rate: Callable[[float, np.ndarray], Any], y0: np.ndarray, cfg: Configuration,
               grid: np.ndarray, params: _LoopParameters, hidden: bool, freeze: bool,
               **options: Any) -> tuple[Any, list[np.ndarray]]:
    """Run ``solve_ivp``; return its result and each member's states on ``grid``.

    The states of a member are an array ``(4, len(grid))`` of its own, ``NaN`` where
    the integration did not reach.
    ``cfg`` gives the method and the horizon, ``options`` the tolerances and events;
    ``params``, ``hidden`` and ``freeze``
    the vectorised right-hand side that evaluates DOP853's extra dense-output stages.
    """
    members = y0.size // 4
    span = (0.0, cfg.final_time)
    if cfg.method == "DOP853":
        steps: list[_Step] = []
        solution = solve_ivp(rate, span, y0, method=_SampledDOP853, steps=steps, **options)
        return solution, _dense_samples(steps, grid, float(solution.t[-1]),
                                        _stage_rate(params, hidden, freeze), members)
    solution = solve_ivp(rate, span, y0, t_eval=grid, method=cfg.method, **options)
    states = np.full((y0.size, grid.size), np.nan)
    states[:, : solution.y.shape[1]] = solution.y
    stacked = states.reshape(4, members, grid.size)
    return solution, [stacked[:, member].copy() for member in range(members)]


def simulate_batch(configs: Sequence[Configuration],
                   scenario: Scenario | str = Scenario.MATCHED,
                   *, chunk_size: int = 256,
                   progress: Callable[[int, int], None] | None = None) -> list[Trajectory]:
    """Simulate many configurations with shared solver steps.

    Parameters
    ----------
    configs : sequence of Configuration
        Members of the batch; they must agree on ``dt``, ``final_time``,
        ``method``, ``rtol``, ``atol`` and ``basis``.
    scenario : Scenario or {"matched", "hidden"}
        The plant, shared by all members.
    chunk_size : int
        How many members one ``solve_ivp`` call integrates; bounds memory and the
        tolerance scaling.
    progress : callable, optional
        Called as ``progress(done, total)`` after each chunk.

    Returns
    -------
    list of Trajectory
        In the order of ``configs``; a diverged member's ``divergence_time`` is
        located to within one output step by linear interpolation.

    Raises
    ------
    ValueError
        If ``configs`` is empty, a shared setting differs, or ``chunk_size < 1``.
    """
    scenario = Scenario.parse(scenario)
    if not configs:
        raise ValueError("`configs` is empty; give at least one Configuration.")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"`chunk_size` must be a positive integer; got {chunk_size!r}.")
    resolved = [c.resolved(scenario) for c in configs]
    first = resolved[0]
    for index, cfg in enumerate(resolved):
        for name in SHARED_SETTINGS:
            if getattr(cfg, name) != getattr(first, name):
                raise ValueError(
                    f"`{name}` must be the same for every member of a batch; member 0 has "
                    f"{getattr(first, name)!r}, member {index} has {getattr(cfg, name)!r}.")
    grid = time_grid(first)
    trajectories: list[Trajectory] = []
    for start in range(0, len(resolved), chunk_size):
        chunk = resolved[start:start + chunk_size]
        trajectories.extend(_simulate_chunk(chunk, scenario, grid))
        if progress is not None:
            progress(len(trajectories), len(resolved))
    return trajectories


def _simulate_chunk(chunk: list[Configuration], scenario: Scenario,
                    grid: np.ndarray) -> list[Trajectory]:
    size = len(chunk)
    scale = math.sqrt(size)
    first = chunk[0]
    params = _LoopParameters(chunk)
    hidden = scenario is Scenario.HIDDEN
    solution, states = _integrate(
        functools.partial(_closed_loop_rate, p=params, hidden=hidden, freeze=True),
        _initial_state(chunk), first, grid, params, hidden, freeze=True,
        rtol=max(first.rtol / scale, _MIN_RTOL), atol=first.atol / scale)
    result = []
    for cfg, member_states in zip(chunk, states):
        divergence_time = _locate_divergence(grid, member_states[0], cfg.state_limit)
        if divergence_time is not None:
            member_states[:, grid >= divergence_time] = np.nan
        result.append(_trajectory(scenario, cfg, grid, member_states,
                                  divergence_time is not None, divergence_time,
                                  solution.status, solution.message))
    _share_signals(result)
    return result


def _share_signals(trajectories: list[Trajectory]) -> None:
    """Give members with the same reference or disturbance one (read-only) copy of it.

    Both are functions of the shared grid and two configuration values; a sweep
    over ``tau`` would otherwise evaluate the same sines once per member.
    """
    shared: dict[tuple[str, float, float], Any] = {}
    for trajectory in trajectories:
        cfg = trajectory.config
        for name, key in (("_reference", (cfg.reference_amplitude, cfg.reference_frequency)),
                          ("disturbance", (cfg.disturbance_amplitude, cfg.disturbance_frequency))):
            value = shared.get((name, *key))
            if value is None:
                value = getattr(trajectory, name)
                for array in value if isinstance(value, tuple) else (value,):
                    array.flags.writeable = False
                shared[(name, *key)] = value
            # a cached_property lives in the instance's __dict__, frozen or not
            trajectory.__dict__[name] = value


def _locate_divergence(grid: np.ndarray, x: np.ndarray, limit: float) -> float | None:
    """First time ``|x|`` reaches ``limit``, by linear interpolation between samples."""
    beyond = np.flatnonzero(~(np.abs(x) < limit) & np.isfinite(x))
    if beyond.size == 0:
        return None
    index = int(beyond[0])
    before, after = abs(x[index - 1]), abs(x[index])
    fraction = (limit - before) / (after - before) if after > before else 1.0
    return float(grid[index - 1] + fraction * (grid[index] - grid[index - 1]))


def _trajectory(scenario: Scenario, cfg: Configuration, grid: np.ndarray, states: np.ndarray,
                diverged: bool, divergence_time: float | None, status: int,
                message: str) -> Trajectory:
    """Wrap one member's own ``(4, n)`` state array; its rows are the signals (no copy)."""
    return Trajectory(scenario=scenario, config=cfg, time=grid, x=states[0], z=states[1],
                      theta_hat=states[2:4].T, diverged=diverged,
                      divergence_time=divergence_time, status=int(status), message=message)
