"""Notebook 02's explorer: V(0) - V(t) = int k e^2 for any Gamma and k (Section 4).

The identity is exact in the model class, whatever the adaptation gains and the
feedback gain; the hidden-actuator plant adds the residual's work ``int e Delta`` and
the identity no longer holds.  The figure shows ``V(t)`` against ``V(0) - int_0^t k e^2``
and the gap between them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import cumulative_trapezoid

from adaptive_audit.configuration import Configuration
from adaptive_audit.explorers.base import Choice, Control, Explorer, fit_limits
from adaptive_audit.simulate import Trajectory, simulate

__all__ = ["LYAPUNOV_BASE", "LyapunovResult", "lyapunov_explorer", "lyapunov_identity"]

#: The run every setting starts from: the lesson's loop on a 2 ms grid (the trapezoid
#: sum of k e^2 is accurate there to a few millionths at the sliders' largest gains).
LYAPUNOV_BASE = Configuration(dt=0.002)

PROMPT = """**Predict, then check.** The identity $V(0) - V(t) = \\int_0^t k e^2\\,ds$ was
derived for *any* symmetric $\\Gamma > 0$ and any $k > 0$.

1. *Predict:* if you make $\\gamma_1$ ten times larger, or $k$ four times smaller, does the
   dashed curve leave $V(t)$? Does the gap on the right grow?
2. *Check:* move the sliders and read the largest gap in the right panel's title.
3. *Predict:* switch the plant to `hidden` (the actuator the controller does not know).
   Which side of the identity is missing a term, and which term (Section 5)?
"""


@dataclass(frozen=True, eq=False)
class LyapunovResult:
    """One run and both sides of the identity along it."""

    run: Trajectory
    dissipated: np.ndarray  # int_0^t k e^2 ds
    gap: np.ndarray  # (V(0) - V(t)) - int_0^t k e^2 ds

    @property
    def largest_gap(self) -> float:
        return float(np.nanmax(np.abs(self.gap)))


def lyapunov_identity(run: Trajectory) -> LyapunovResult:
    """Both sides of Section 4's identity along ``run``, by the trapezoid rule."""
    dissipated = cumulative_trapezoid(run.config.feedback_gain * run.error**2, run.time,
                                      initial=0.0)
    return LyapunovResult(run, dissipated, (run.lyapunov[0] - run.lyapunov) - dissipated)


def _compute(values: Mapping[str, Any]) -> LyapunovResult:
    config = LYAPUNOV_BASE.replace(gamma1=values["gamma1"], gamma2=values["gamma2"],
                                   feedback_gain=values["feedback_gain"])
    return lyapunov_identity(simulate(config, values["plant"]))


@dataclass
class _Artists:
    v: Any
    budget: Any
    gap: Any
    left: Any
    right: Any

    @property
    def dynamic(self) -> list[Any]:
        return [self.v, self.budget, self.gap, self.left.title, self.right.title]


def _draw(fig: Any, result: LyapunovResult) -> _Artists:
    left, right = fig.subplots(1, 2)
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.12, top=0.88, wspace=0.3)
    run = result.run
    (v,) = left.plot(run.time, run.lyapunov, lw=3, alpha=0.5, label="V(t)")
    (budget,) = left.plot(run.time, run.lyapunov[0] - result.dissipated, "k--", lw=1,
                          label="V(0) - int_0^t k e^2 ds")
    left.set(xlabel="time [s]", ylabel="V", xlim=(0, run.time[-1]))
    left.legend(loc="upper right")
    (gap,) = right.plot(run.time, result.gap, color="tab:red")
    right.set(xlabel="time [s]", ylabel="(V(0) - V(t)) - int_0^t k e^2 ds",
              xlim=(0, run.time[-1]))
    artists = _Artists(v, budget, gap, left, right)
    _redraw(artists, result)
    return artists


def _redraw(artists: _Artists, result: LyapunovResult) -> None:
    run = result.run
    artists.v.set_data(run.time, run.lyapunov)
    artists.budget.set_data(run.time, run.lyapunov[0] - result.dissipated)
    artists.gap.set_data(run.time, result.gap)
    cfg = run.config
    artists.left.set_title(f"{run.scenario.value} plant, k = {cfg.feedback_gain:g}, "
                           f"Gamma = diag({cfg.gamma1:g}, {cfg.gamma2:g})", fontsize="medium")
    artists.right.set_title(f"the gap: largest {result.largest_gap:.1e} (V(0) = "
                            f"{run.lyapunov[0]:.3g})", fontsize="medium")
    fit_limits(artists.left, run.lyapunov, run.lyapunov[0] - result.dissipated)
    fit_limits(artists.right, result.gap)


def lyapunov_explorer() -> Explorer:
    """Notebook 02's explorer: Gamma and k on the matched (or hidden) loop.

    Returns
    -------
    Explorer
        Controls ``gamma1``, ``gamma2``, ``feedback_gain`` and ``plant``.
    """
    controls = (
        Control("gamma1", "gamma1", 0.25, 40.0, 0.25, LYAPUNOV_BASE.gamma1),
        Control("gamma2", "gamma2", 0.1, 15.0, 0.1, LYAPUNOV_BASE.gamma2),
        Control("feedback_gain", "k", 0.5, 12.0, 0.25, LYAPUNOV_BASE.feedback_gain, "1/s"),
        Choice("plant", "plant", ("matched", "hidden"), "matched"),
    )
    return Explorer("The Lyapunov identity for any Gamma and k", PROMPT, controls, _compute,
                    _draw, _redraw, figsize=(10.0, 4.0))
