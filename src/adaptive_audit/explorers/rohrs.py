"""Notebook 04's explorer: the Rohrs loop's reference and leakage (Section 6, fast dynamics).

The reference ``r = 0.3 + A sin(omega t)`` excites the loop; near the frequency where
the unmodelled poles ``229/(s^2 + 30 s + 229)`` add their phase lag, ``k_y`` drifts and
the loop goes unstable; leakage ``sigma`` pulls the gains back toward their initial
values.  The figure shows ``y`` against the model output, the two gains, and the true
plant's phase with the chosen frequency marked.

A Rohrs run is some two hundred periods of a fast reference (LSODA in Fortran, see
:func:`~adaptive_audit.plants.rohrs.simulate_rohrs`); the explorer also keeps the
runs it has made (keyed on the values), so a value visited before is redrawn at once.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from adaptive_audit.explorers.base import Control, Explorer, fit_limits
from adaptive_audit.plants.rohrs import RohrsRun, plant_frequency_response, simulate_rohrs

__all__ = ["ROHRS_FINAL_TIME", "ROHRS_DT", "RohrsResult", "rohrs_explorer"]

#: Horizon and output step of the explorer's runs [s] (the lesson's instability
#: at 16.1 rad/s shows well inside it).
ROHRS_FINAL_TIME = 40.0
ROHRS_DT = 0.02

PROMPT = """**Predict, then check.** The controller was designed for $2/(s+1)$; the true plant
has two more poles near $15$ rad/s. The reference is $r = 0.3 + A\\sin\\omega t$.

1. *Predict:* at which reference frequencies will the loop go unstable: slow ones, or
   those near the unmodelled poles? Look at the phase panel first.
2. *Check:* move $\\omega$ and watch the gain $k_y$ (middle) and the title: *diverged at
   t = ...* or *bounded*.
3. *Predict:* with $\\omega$ where the loop failed, does a smaller amplitude $A$ save it?
   Does leakage $\\sigma$? Then check both.
"""


@dataclass(frozen=True, eq=False)
class RohrsResult:
    run: RohrsRun
    frequency: float
    phase: float  # of G(j omega) [deg]


@functools.lru_cache(maxsize=128)
def _run(frequency: float, amplitude: float, leakage: float) -> RohrsRun:
    return simulate_rohrs(amplitude=amplitude, frequency=frequency, leakage=leakage,
                          final_time=ROHRS_FINAL_TIME, dt=ROHRS_DT)


def _phase(frequency: float | np.ndarray) -> np.ndarray:
    return np.degrees(np.unwrap(np.atleast_1d(np.angle(plant_frequency_response(frequency)))))


def _compute(values: Mapping[str, Any]) -> RohrsResult:
    frequency = values["frequency"]
    run = _run(frequency, values["amplitude"], values["leakage"])
    return RohrsResult(run, frequency, float(_phase(frequency)[0]))


@dataclass
class _Artists:
    y: Any
    model: Any
    k_r: Any
    k_y: Any
    marker: Any
    axes: tuple[Any, Any, Any]

    @property
    def dynamic(self) -> list[Any]:
        return [self.y, self.model, self.k_r, self.k_y, self.marker, self.axes[0].title,
                self.axes[2].title]


def _draw(fig: Any, result: RohrsResult) -> _Artists:
    left, middle, right = fig.subplots(1, 3)
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.13, top=0.87, wspace=0.3)
    run = result.run
    (y,) = left.plot(run.time, run.y, lw=0.8, label="y")
    (model,) = left.plot(run.time, run.model_output, lw=0.8, label="y_m (reference model)")
    left.set(xlabel="time [s]", ylabel="output", xlim=(0, ROHRS_FINAL_TIME))
    left.legend(fontsize="small", loc="upper left")
    (k_r,) = middle.plot(run.time, run.k_r, label="k_r")
    (k_y,) = middle.plot(run.time, run.k_y, label="k_y")
    middle.set(xlabel="time [s]", ylabel="gain", xlim=(0, ROHRS_FINAL_TIME),
               title="the adaptive gains")
    middle.legend(fontsize="small", loc="upper left")
    grid = np.logspace(-1, 2, 300)
    right.semilogx(grid, _phase(grid), color="k", lw=1)
    right.axhline(-180, color="0.5", ls="--", lw=0.8)
    (marker,) = right.plot([result.frequency], [result.phase], "o", color="tab:red")
    right.set(xlabel="omega [rad/s]", ylabel="phase of G(j omega) [deg]")
    artists = _Artists(y, model, k_r, k_y, marker, (left, middle, right))
    _redraw(artists, result)
    return artists


def _redraw(artists: _Artists, result: RohrsResult) -> None:
    run = result.run
    left, middle, right = artists.axes
    artists.y.set_data(run.time, run.y)
    artists.model.set_data(run.time, run.model_output)
    artists.k_r.set_data(run.time, run.k_r)
    artists.k_y.set_data(run.time, run.k_y)
    artists.marker.set_data([result.frequency], [result.phase])
    state = (f"diverged at t = {run.divergence_time:.1f} s" if run.diverged
             else f"bounded over {ROHRS_FINAL_TIME:g} s")
    left.set_title(state, fontsize="medium", color="tab:red" if run.diverged else "black")
    right.set_title(f"omega = {result.frequency:g} rad/s: phase {result.phase:.0f} deg",
                    fontsize="medium")
    fit_limits(left, run.y, run.model_output)
    fit_limits(middle, run.k_r, run.k_y)


def rohrs_explorer() -> Explorer:
    """Notebook 04's explorer: the Rohrs loop's reference frequency, amplitude, leakage.

    Returns
    -------
    Explorer
        Controls ``frequency`` [rad/s], ``amplitude`` and ``leakage`` [1/s].
    """
    controls = (
        Control("frequency", "omega", 0.5, 30.0, 0.1, 16.1, "rad/s"),
        Control("amplitude", "A", 0.0, 3.0, 0.05, 1.85),
        Control("leakage", "sigma (leakage)", 0.0, 1.0, 0.05, 0.0, "1/s"),
    )
    return Explorer("The Rohrs counterexample", PROMPT, controls, _compute, _draw, _redraw,
                    figsize=(12.0, 4.2))
