"""One integration path for the small models: the output grid, an escape event, NaN fill.

The case-study loop has its own, vectorised path in :mod:`adaptive_audit.simulate`.
The models of Sections 6–9 (backstepping, Nussbaum, zero dynamics, Rohrs, RBF,
local gradient) share this one: integrate with ``solve_ivp`` on
``linspace(0, final_time, round(final_time/dt) + 1)``, stop when one state's
magnitude reaches a limit, and mark the samples after the stop as NaN.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["GridSolution", "integrate_on_grid"]


@dataclass(frozen=True, eq=False)
class GridSolution:
    """``values`` has one row per state; NaN after an escape or a failed step.

    ``completed`` is False when the solver gave up before ``final_time`` without an
    escape (``solve_ivp``'s status -1: a step that went non-finite, say); ``message``
    is then the solver's.
    """

    time: np.ndarray
    values: np.ndarray
    diverged: bool
    divergence_time: float | None
    completed: bool = True
    message: str = ""


def integrate_on_grid(rate: Callable[[float, np.ndarray], Sequence[float]],
                      initial: Sequence[float], final_time: float, dt: float, *,
                      limit: tuple[int, float] | None = None, rtol: float = 1e-10,
                      atol: float = 1e-12, max_step: float = math.inf) -> GridSolution:
    """Integrate ``rate`` from ``initial`` and sample it on the output grid.

    Parameters
    ----------
    limit : (index, bound), optional
        Stop, as diverged, when ``|y[index]|`` reaches ``bound``.
    """
    grid = np.linspace(0.0, final_time, round(final_time / dt) + 1)
    events = None
    if limit is not None:
        index, bound = limit

        def escape(t: float, y: np.ndarray) -> float:
            return abs(y[index]) - bound

        escape.terminal = True  # type: ignore[attr-defined]
        events = escape
    solution = solve_ivp(rate, (0.0, final_time), list(initial), t_eval=grid, events=events,
                         rtol=rtol, atol=atol, max_step=max_step)
    values = np.full((len(initial), grid.size), math.nan)
    reached = np.asarray(solution.y).reshape(len(initial), -1)  # empty if the first step failed
    values[:, : reached.shape[1]] = reached
    diverged = solution.status == 1
    return GridSolution(grid, values, diverged,
                        float(solution.t_events[0][0]) if diverged else None,
                        completed=solution.status >= 0,
                        message="" if solution.status >= 0 else str(solution.message))
