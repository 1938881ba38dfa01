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

The right-hand sides are in :mod:`adaptive_audit.closed_loop` (over plain floats for
one run, over arrays for a batch), the sampling of the output grid from DOP853's own
interpolant in :mod:`adaptive_audit.sampling`, and the result,
:class:`~adaptive_audit.trajectory.Trajectory`, in :mod:`adaptive_audit.trajectory`.

Samples after a divergence are ``NaN``, as in the lesson's implementations.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from adaptive_audit.closed_loop import (  # noqa: F401 - the tests read these here
    _SCALAR_BASIS,
    _closed_loop_rate,
    _LoopParameters,
    _scalar_rate,
    _stage_rate,
)
from adaptive_audit.configuration import Configuration, Scenario
from adaptive_audit.sampling import (  # noqa: F401 - the tests read these here
    _GATHER_LIMIT,
    _dense_samples,
    _SampledDOP853,
    _Step,
)
from adaptive_audit.trajectory import Trajectory

__all__ = ["Trajectory", "simulate", "simulate_batch", "simulate_tracking", "time_grid"]

#: Settings every member of one batch must share (they fix the grid and solver).
SHARED_SETTINGS = ("dt", "final_time", "method", "rtol", "atol", "basis", "noise_bandwidth",
                   "noise_seed", "unmodeled_term")

_MIN_RTOL = 2.5e-14  # just above solve_ivp's floor of 100 machine epsilons


def time_grid(config: Configuration) -> np.ndarray:
    """Return the output grid ``linspace(0, final_time, round(final_time/dt) + 1)``."""
    return np.linspace(0.0, config.final_time, config.sample_count)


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
               rows: int = 4, **options: Any) -> tuple[Any, list[np.ndarray]]:
    """Run ``solve_ivp``; return its result and each member's states on ``grid``.

    The states of a member are an array ``(rows, len(grid))`` of its own (the first
    ``rows`` of ``x, z, theta1_hat, theta2_hat``), ``NaN`` where the integration did
    not reach.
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
                                        _stage_rate(params, hidden, freeze), members, rows)
    solution = solve_ivp(rate, span, y0, t_eval=grid, method=cfg.method, **options)
    states = np.full((y0.size, grid.size), np.nan)
    states[:, : solution.y.shape[1]] = solution.y
    stacked = states.reshape(4, members, grid.size)[:rows]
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
    scenario, resolved = _resolve_batch(configs, scenario, chunk_size)
    grid = time_grid(resolved[0])
    trajectories: list[Trajectory] = []
    for start in range(0, len(resolved), chunk_size):
        chunk = resolved[start:start + chunk_size]
        trajectories.extend(_simulate_chunk(chunk, scenario, grid))
        if progress is not None:
            progress(len(trajectories), len(resolved))
    return trajectories


def simulate_tracking(configs: Sequence[Configuration],
                      scenario: Scenario | str = Scenario.MATCHED,
                      *, chunk_size: int = 256) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The state ``x`` alone of many configurations, as :func:`simulate_batch` gives it.

    The same integration, chunk by chunk, with only ``x`` sampled on the grid: a
    robustness map needs the tracking error and the divergence, and sampling one
    state row instead of four is most of a batch's cost at ``dt = 1e-3``.  Each
    member's samples are those of ``simulate_batch(...)[i].x``, bit for bit.

    Returns
    -------
    time : ndarray, shape (n,)
        The output grid [s] (:func:`time_grid`).
    x : ndarray, shape (len(configs), n)
        ``NaN`` from a member's divergence on.
    divergence_time : ndarray, shape (len(configs),)
        When ``|x|`` reached ``state_limit`` [s]; ``NaN`` where it did not.

    Raises
    ------
    ValueError
        As :func:`simulate_batch`.
    """
    scenario, resolved = _resolve_batch(configs, scenario, chunk_size)
    grid = time_grid(resolved[0])
    x = np.empty((len(resolved), grid.size))
    divergence_times = np.full(len(resolved), np.nan)
    for start in range(0, len(resolved), chunk_size):
        chunk = resolved[start:start + chunk_size]
        _, states = _integrate_chunk(chunk, scenario, grid, rows=1)
        for index, (cfg, member_states) in enumerate(zip(chunk, states), start=start):
            x[index] = member_states[0]
            divergence_time = _locate_divergence(grid, x[index], cfg.state_limit)
            if divergence_time is not None:
                x[index, grid >= divergence_time] = np.nan
                divergence_times[index] = divergence_time
    return grid, x, divergence_times


def _resolve_batch(configs: Sequence[Configuration], scenario: Scenario | str,
                   chunk_size: int) -> tuple[Scenario, list[Configuration]]:
    """Check a batch's arguments; return the scenario and the resolved members."""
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
    return scenario, resolved


def _integrate_chunk(chunk: list[Configuration], scenario: Scenario, grid: np.ndarray,
                     rows: int = 4) -> tuple[Any, list[np.ndarray]]:
    """Integrate one chunk with shared steps and tolerances divided by ``sqrt(N)``."""
    scale = math.sqrt(len(chunk))
    first = chunk[0]
    params = _LoopParameters(chunk)
    hidden = scenario is Scenario.HIDDEN
    if len(chunk) == 1:
        # one member: the same rates over plain floats, some six times cheaper than
        # numpy's on 1-element arrays (a screen's variants each have their own noise)
        rate = _frozen(_scalar_rate(first, hidden), first.state_limit)
    else:
        rate = functools.partial(_closed_loop_rate, p=params, hidden=hidden, freeze=True)
    return _integrate(
        rate, _initial_state(chunk), first, grid, params, hidden, freeze=True, rows=rows,
        rtol=max(first.rtol / scale, _MIN_RTOL), atol=first.atol / scale)


def _frozen(rate: Callable[[float, np.ndarray], list[float]], limit: float
            ) -> Callable[[float, np.ndarray], list[float]]:
    """``rate`` with :func:`_closed_loop_rate`'s freeze: times 0.0 once ``|x| >= limit``."""
    def frozen(t: float, y: np.ndarray) -> list[float]:
        rates = rate(t, y)
        if abs(y[0]) < limit:
            return rates
        return [value * 0.0 for value in rates]

    return frozen


def _simulate_chunk(chunk: list[Configuration], scenario: Scenario,
                    grid: np.ndarray) -> list[Trajectory]:
    solution, states = _integrate_chunk(chunk, scenario, grid)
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
