"""Closed-loop simulation with ``scipy.integrate.solve_ivp`` (Sections 11 and 12).

The state is ``(x, z, theta1_hat, theta2_hat)`` as in the lesson.  One vectorised
right-hand side serves both entry points:

* :func:`simulate` integrates one configuration and stops at a terminal event
  when ``|x|`` reaches ``state_limit``, recording the divergence time exactly;
* :func:`simulate_batch` stacks many configurations into one state vector and
  integrates them with a shared step, which is far cheaper than a loop of single
  runs.  A member whose ``|x|`` reaches its limit is frozen, and its divergence
  time is located between the output samples.  The tolerances are divided by
  ``sqrt(N)``: ``solve_ivp`` accepts a step on the RMS of the scaled error over
  all ``4N`` components, and this scaling keeps each member's own error estimate
  within the tolerance a single run would meet.

Samples after a divergence are ``NaN``, as in the lesson's implementations.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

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
        return commanded_input((self.theta_hat[:, 0], self.theta_hat[:, 1]),
                               regressor(cfg.basis, measured), measured - self.reference,
                               self.reference_rate, cfg.feedback_gain)

    @property
    def applied_input(self) -> np.ndarray:
        """What acts on the plant: ``u_c`` (matched) or the actuator state ``z``."""
        return self.z if self.scenario is Scenario.HIDDEN else self.commanded_input

    @property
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
    """Configuration values as arrays, one entry per batch member."""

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
            setattr(self, name, np.array([getattr(c, name) for c in configs], dtype=float))
        self.projection_bound = np.array(
            [math.inf if c.projection_bound is None else c.projection_bound for c in configs])


def _closed_loop_rate(t: float, y: np.ndarray, p: _LoopParameters, hidden: bool,
                      freeze: bool) -> np.ndarray:
    """Right-hand side for the stacked state ``[x..., z..., a..., b...]``."""
    x, z, theta1_hat, theta2_hat = y.reshape(4, -1)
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
        applied, z_rate = command, np.zeros_like(z)
    # The true plant may hold a term c psi(x) outside the controller's basis.
    outside = p.unmodeled_coefficient * regressor((p.unmodeled,), x)[0]
    x_rate = plant_rate((p.theta1, p.theta2), phi, applied,
                        disturbance_signal(t, p.disturbance_amplitude, p.disturbance_frequency)
                        + outside)
    rates = adaptation_rate((theta1_hat, theta2_hat), phi_measured, error, (p.gamma1, p.gamma2),
                            p.leakage, p.e_modification, p.dead_zone, p.projection_bound)
    out = np.stack([x_rate, z_rate, rates[0], rates[1]])
    if freeze:
        out = out * (np.abs(x) < p.state_limit)
    return out.ravel()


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
    params = _LoopParameters([cfg])
    grid = time_grid(cfg)

    def limit_reached(t: float, y: np.ndarray, *_: Any) -> float:
        return abs(y[0]) - cfg.state_limit

    limit_reached.terminal = True  # type: ignore[attr-defined]
    limit_reached.direction = 1  # type: ignore[attr-defined]
    solution = solve_ivp(_closed_loop_rate, (0.0, cfg.final_time), _initial_state([cfg]),
                         method=cfg.method, t_eval=grid, rtol=cfg.rtol, atol=cfg.atol,
                         events=limit_reached, args=(params, scenario is Scenario.HIDDEN, False))
    states = np.full((4, grid.size), np.nan)
    states[:, : solution.y.shape[1]] = solution.y
    diverged = solution.status == 1
    return _trajectory(scenario, cfg, grid, states, diverged,
                       float(solution.t_events[0][0]) if diverged else None,
                       solution.status, solution.message)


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
    solution = solve_ivp(_closed_loop_rate, (0.0, first.final_time), _initial_state(chunk),
                         method=first.method, t_eval=grid,
                         rtol=max(first.rtol / scale, _MIN_RTOL), atol=first.atol / scale,
                         args=(params, scenario is Scenario.HIDDEN, True))
    states = np.full((4, size, grid.size), np.nan)
    states[:, :, : solution.y.shape[1]] = solution.y.reshape(4, size, -1)
    result = []
    for member, cfg in enumerate(chunk):
        member_states = states[:, member, :]
        divergence_time = _locate_divergence(grid, member_states[0], cfg.state_limit)
        if divergence_time is not None:
            member_states[:, grid >= divergence_time] = np.nan
        result.append(_trajectory(scenario, cfg, grid, member_states,
                                  divergence_time is not None, divergence_time,
                                  solution.status, solution.message))
    return result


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
    return Trajectory(scenario=scenario, config=cfg, time=grid, x=states[0].copy(),
                      z=states[1].copy(), theta_hat=states[2:4].T.copy(), diverged=diverged,
                      divergence_time=divergence_time, status=int(status), message=message)
