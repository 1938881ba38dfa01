"""One integration path for the small models: the output grid, an escape event, NaN fill.

The case-study loop has its own, vectorised path in :mod:`adaptive_audit.simulate`.
The models of Sections 6–9 (backstepping, Nussbaum, zero dynamics, Rohrs, RBF,
local gradient, the indistinguishable plant pair) share this one,
:func:`integrate_on_grid`, and what it returns, :class:`GridSolution`.

The contract, which every model relies on and none restates:

* **Time grid.** The output grid is ``linspace(0, final_time, round(final_time/dt) + 1)``,
  the lesson's; ``GridSolution.time`` is that grid whether or not the run finished,
  and ``values`` has one column per grid point.
* **Escape.** With ``limit = (index, bound)`` the integration stops, as *diverged*,
  at the first time ``|y[index]|`` reaches ``bound`` (a terminal ``solve_ivp``
  event); ``divergence_time`` is that event's time, ``None`` without an escape.
* **NaN after the stop.** Every sample after an escape, or after a step the solver
  could not take (``completed`` is then False, with the solver's ``message``), is
  NaN; the samples before are the solver's dense output on the grid.
* **Switches.** At each time of ``switches`` the integration restarts from the
  state reached there (the dense output at the switch) with the next segment's
  right-hand side, so that no step straddles a jump of the model; a model with
  no switch is one segment.
* **Solver.** ``solve_ivp``'s default RK45 at ``rtol`` and ``atol``, steps of at
  most ``max_step``; or, with ``solver="LSODA"``, ODEPACK's LSODA through
  ``scipy.integrate.odeint``, for a long, oscillatory run that must be fast (the
  Rohrs loop behind a slider).  ``odeint`` runs the whole segment in Fortran and
  only the right-hand side in Python, where ``solve_ivp`` pays some 60 us of
  Python a step; it has no events, so the escape is searched for between samples:
  every interval whose end samples come within 80 % of the bound (up to the first
  sample beyond it) is integrated again from its first sample by ``solve_ivp`` with
  the terminal event, at the same tolerances, which finds a crossing there and its
  time.  So that nothing overflows after an escape, the right-hand side is zero
  once ``|y[index]|`` exceeds ten times the bound (or its start, if larger): those
  samples are NaN anyway.  A state that goes non-finite ends the run as a failure.
  The search is sound when the grid has at least five samples per period of the
  fastest oscillation: a sampled sinusoid's peak is then within
  ``1 - cos(pi/5) < 20 %`` of a sample.  A peak that aliases between coarser samples
  can be missed; RK45, which checks every step, does not miss it.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any, Literal

import numpy as np
from scipy.integrate import ODEintWarning, odeint, solve_ivp

__all__ = ["GridSolution", "integrate_on_grid", "RTOL", "ATOL", "SOLVERS"]

#: What ``integrate_on_grid(solver=...)`` accepts.
SOLVERS = ("RK45", "LSODA")

#: The solver's tolerances for a model that names none of its own.
RTOL, ATOL = 1e-10, 1e-12

#: A model's right-hand side, ``rate(t, y) -> dy/dt``.
Rate = Callable[[float, np.ndarray], Sequence[float]]


@dataclass(frozen=True, eq=False)
class GridSolution:
    """What :func:`integrate_on_grid` returns (the module's contract).

    Attributes
    ----------
    time : ndarray
        The output grid [s], ``round(final_time/dt) + 1`` points from 0.
    values : ndarray
        One row per state, one column per grid point; NaN after an escape or a
        failed step.
    diverged : bool
        Whether the escape event stopped the run.
    divergence_time : float or None
        When it did [s].
    completed : bool
        False when the solver gave up before ``final_time`` without an escape
        (``solve_ivp``'s status -1: a step that went non-finite, say).
    message : str
        The solver's message when it gave up, else empty.
    """

    time: np.ndarray
    values: np.ndarray
    diverged: bool
    divergence_time: float | None
    completed: bool = True
    message: str = ""


def _segments(grid: np.ndarray, bounds: Sequence[float]
              ) -> list[tuple[float, float, np.ndarray]]:
    """``(start, end, its grid points)`` per segment: ``(start, end]``, the first from 0."""
    everywhere = np.ones(grid.size, dtype=bool)
    pieces = []
    for index, (low, high) in enumerate(pairwise(bounds)):
        after = grid > low if index > 0 else everywhere
        up_to = grid <= high if index < len(bounds) - 2 else everywhere
        pieces.append((low, high, grid[after & up_to]))
    return pieces


def integrate_on_grid(rate: Rate | Sequence[Rate], initial: Sequence[float],
                      final_time: float, dt: float, *,
                      limit: tuple[int, float] | None = None, rtol: float = RTOL,
                      atol: float = ATOL, max_step: float = math.inf,
                      switches: Sequence[float] = (),
                      solver: Literal["RK45", "LSODA"] = "RK45") -> GridSolution:
    """Integrate ``rate`` from ``initial`` and sample it on the output grid.

    Parameters
    ----------
    rate : callable or sequence of callables
        ``rate(t, y) -> dy/dt``; with ``switches``, one per segment, in order.
    initial : sequence of float
        The state at ``t = 0``.
    final_time, dt : float
        The grid's end and spacing [s].
    limit : (index, bound), optional
        Stop, as diverged, when ``|y[index]|`` reaches ``bound``.
    rtol, atol : float
        The solver's tolerances (:data:`RTOL`, :data:`ATOL` unless given).
    max_step : float
        The longest step the solver may take [s].
    switches : sequence of float
        Increasing times in ``(0, final_time)`` at which the model changes.
    solver : {"RK45", "LSODA"}
        ``solve_ivp``'s RK45, or ``odeint``'s LSODA (the module's contract).

    Returns
    -------
    GridSolution
        As the module's contract states.

    Raises
    ------
    ValueError
        If ``switches`` is not increasing inside ``(0, final_time)``, ``rate``
        is not one callable per segment, or ``solver`` is not one of :data:`SOLVERS`.

    Examples
    --------
    >>> # x' = x from 1 reaches 2 at ln 2 = 0.693 s: the samples at 0.75 and 1 s are NaN
    >>> run = integrate_on_grid(lambda t, y: [y[0]], [1.0], 1.0, 0.25, limit=(0, 2.0))
    >>> run.diverged, round(run.divergence_time, 6), int(np.isnan(run.values[0]).sum())
    (True, 0.693147, 2)
    """
    if solver not in SOLVERS:
        raise ValueError(f"`solver` must be one of {', '.join(SOLVERS)}; got {solver!r}.")
    bounds = [0.0, *switches, final_time]
    if any(not low < high for low, high in pairwise(bounds)):
        raise ValueError(f"`switches` must increase inside (0, final_time) = "
                         f"(0, {final_time!r}); got {tuple(switches)!r}.")
    rates = [rate] * (len(bounds) - 1) if callable(rate) else list(rate)
    if len(rates) != len(bounds) - 1:
        raise ValueError(f"`rate` needs one right-hand side per segment: "
                         f"{len(bounds) - 1} for {len(switches)} switches; got {len(rates)}.")
    grid = np.linspace(0.0, final_time, round(final_time / dt) + 1)
    events = None
    if limit is not None:
        index, bound = limit

        def escape(t: float, y: np.ndarray) -> float:
            return abs(y[index]) - bound

        escape.terminal = True  # type: ignore[attr-defined]
        events = escape
    values = np.full((len(initial), grid.size), math.nan)
    filled, start = 0, list(initial)
    diverged, divergence_time, completed, message = False, None, True, ""
    pieces = _segments(grid, bounds)
    for number, ((low, high, times), segment_rate) in enumerate(zip(pieces, rates)):
        last = number == len(pieces) - 1
        if solver == "LSODA":
            segment = _lsoda_segment(segment_rate, low, high, times, start, limit, events,
                                     rtol, atol, max_step)
        else:
            segment = _rk45_segment(segment_rate, low, high, times, start, events, rtol,
                                    atol, max_step, last)
        values[:, filled: filled + segment.values.shape[1]] = segment.values
        filled += segment.values.shape[1]
        if segment.escape_time is not None:
            diverged, divergence_time = True, segment.escape_time
            break
        if segment.message:
            completed, message = False, segment.message
            break
        start = segment.end_state
    return GridSolution(grid, values, diverged, divergence_time, completed=completed,
                        message=message)


@dataclass(frozen=True)
class _Segment:
    values: np.ndarray  # (states, samples reached)
    end_state: Any  # at the segment's end, when it got there
    escape_time: float | None = None
    message: str = ""  # why the solver stopped early, if it did


def _rk45_segment(rate: Rate, low: float, high: float, times: np.ndarray, start: Any,
                  events: Any, rtol: float, atol: float, max_step: float,
                  last: bool) -> _Segment:
    solution = solve_ivp(rate, (low, high), start, t_eval=times, events=events,
                         rtol=rtol, atol=atol, max_step=max_step, dense_output=not last)
    reached = np.asarray(solution.y).reshape(len(start), -1)  # empty if it failed at once
    if solution.status == 1:
        return _Segment(reached, None, escape_time=float(solution.t_events[0][0]))
    if solution.status < 0:
        return _Segment(reached, None, message=str(solution.message))
    return _Segment(reached, None if last else solution.sol(high))


def _lsoda_segment(rate: Rate, low: float, high: float, times: np.ndarray, start: Any,
                   limit: tuple[int, float] | None, events: Any, rtol: float, atol: float,
                   max_step: float) -> _Segment:
    """One segment by ``odeint``; the escape found on the samples, then located."""
    size = len(start)
    if limit is not None:
        index = limit[0]
        # frozen far past the bound (and past where it started): only samples after
        # an escape, which are NaN anyway, can see the freeze
        ceiling = 10.0 * max(limit[1], abs(float(start[index])))

        def frozen(t: float, y: np.ndarray) -> Any:
            return [0.0] * size if abs(y[index]) > ceiling else rate(t, y)
    else:
        frozen = rate
    # odeint reports at every time it is given, the start first; the segment's end is
    # needed for the next segment even when no grid point falls on it
    inside = times[times > low]
    ends_on_grid = inside.size > 0 and inside[-1] == high
    given = np.concatenate(([low], inside, [] if ends_on_grid else [high]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ODEintWarning)  # its message is kept below
        states, info = odeint(frozen, np.asarray(start, dtype=float), given, rtol=rtol,
                              atol=atol, hmax=0.0 if math.isinf(max_step) else max_step,
                              mxstep=1_000_000, full_output=True, tfirst=True)
    # output i + 1 holds when the solver reached its time (info["tcur"][i]) with a
    # finite state (LSODA can report success on a state that went NaN)
    good = np.append((info["tcur"] >= given[1:]) & np.isfinite(states[1:]).all(axis=1), False)
    reached = 1 + int(np.argmin(good))
    states = states[:reached]
    message = ""
    if reached < given.size:
        message = (f"odeint (LSODA): {info['message']}" if info["tcur"][reached - 1] <
                   given[reached] else f"odeint (LSODA): the state is not finite at "
                   f"t = {given[reached]:.6g}")
    if limit is not None:
        when, k = _locate_escape(rate, states, given, limit, events, rtol, atol, max_step)
        if when is not None:
            return _Segment(_on_grid(states[:k], given, times), None, escape_time=when)
    values = _on_grid(states, given, times)
    return _Segment(values, None if message else states[-1], message=message)


#: Between two samples within this fraction of the bound, an escape is searched for
#: by the event: a peak can pass the bound between samples and come back.
_NEAR = 0.8


def _locate_escape(rate: Rate, states: np.ndarray, given: np.ndarray,
                   limit: tuple[int, float], events: Any, rtol: float, atol: float,
                   max_step: float) -> tuple[float | None, int]:
    """The first escape from below in ``states``: its time and the sample after it.

    Each interval whose end samples come within :data:`_NEAR` of the bound, up to the
    first sample beyond it, is integrated again from its first sample by
    ``solve_ivp`` with the terminal event; a sample beyond the bound with no event
    found before it escapes at that sample's time.
    """
    index, bound = limit
    size = np.abs(states[:, index])
    below = size < bound
    candidates = np.flatnonzero(below[:-1] & (np.maximum(size[:-1], size[1:]) >= _NEAR * bound))
    for k in candidates + 1:
        located = solve_ivp(rate, (given[k - 1], given[k]), states[k - 1], events=events,
                            rtol=rtol, atol=atol, max_step=max_step)
        if located.status == 1 and located.t_events[0].size:
            return float(located.t_events[0][0]), int(k)
        if not below[k]:
            return float(given[k]), int(k)
    return None, 0


def _on_grid(states: np.ndarray, given: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The rows of ``states`` (at ``given[:len(states)]``) that are grid points, as columns."""
    on_grid = np.isin(given[: len(states)], times)
    return states[on_grid].T
