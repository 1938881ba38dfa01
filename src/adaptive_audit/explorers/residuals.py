"""Notebook 03's explorer: the residual, the slab, drift and the ultimate bound (Section 5).

The matched plant with the disturbance ``d = A_d sin t`` has the residual
``Delta = d`` with ``Delta_bar = A_d``.  The figure shows

* ``|e(t)|`` against the radius ``rho = Delta_bar / k`` (``eps = k``, the best Young
  weight) and, with leakage, the ultimate bound ``sqrt(2 d / c)`` of
  ``V' <= -c V + d`` (``c = min(k, sigma)``, ``d = Delta_bar^2/(2k) +
  sigma/2 theta^T Gamma^-1 theta``);
* the run in the ``(e, s)`` plane, ``s = sqrt(theta_tilde^T Gamma^-1 theta_tilde)``,
  where ``V = (e^2 + s^2)/2`` and the slab ``|e| <= rho`` (where ``V'`` may be
  positive) is a vertical strip;
* the estimates, with the projection box ``[-M, M]`` when projection is on.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.patches import Rectangle

from adaptive_audit.configuration import Configuration
from adaptive_audit.explorers.base import Control, Explorer, fit_limits
from adaptive_audit.metrics import ultimate_bound_radius
from adaptive_audit.simulate import Trajectory, simulate

__all__ = ["RESIDUALS_BASE", "ResidualsResult", "residuals_explorer", "sigma_bound"]

#: The run every setting starts from: the matched plant, a disturbance at 1 rad/s,
#: 40 s on a 5 ms grid.
RESIDUALS_BASE = Configuration(dt=0.005, final_time=40.0, disturbance_frequency=1.0,
                               disturbance_amplitude=0.5, feedback_gain=2.0)

PROMPT = """**Predict, then check.** The matched plant now carries the disturbance
$d = A_d \\sin t$, a residual with $\\bar\\Delta = A_d$.

1. *Predict:* with $\\sigma = 0$ and no projection, does $|e|$ end inside the radius
   $\\rho = \\bar\\Delta/k$ (left)? Do the estimates (right) settle, or wander?
2. *Check:* in the middle panel the red strip is the slab $|e| \\le \\rho$, where
   $\\dot V$ may be positive. Watch where the trajectory climbs to larger circles.
3. *Predict:* raise the leakage $\\sigma$. What happens to the estimates, and does the
   ultimate bound $\\sqrt{2d/c}$ (dotted, left) hold the error? Then set $\\sigma$ back
   to 0 and turn on projection (M > 0): which of the two biases the estimates?
"""


def sigma_bound(config: Configuration) -> float:
    """``sqrt(2 d / c)``: the sigma-modification's ultimate bound on ``|e|``, or NaN.

    From ``V' <= -c V + d`` with ``c = min(k, sigma)`` and ``d = A_d^2 / (2k) +
    (sigma / 2) theta^T Gamma^-1 theta`` (Section 5 with leakage, notebook 03);
    NaN without leakage, where there is no such bound.
    """
    if config.leakage <= 0:
        return math.nan
    gain, sigma = config.feedback_gain, config.leakage
    amplitude = abs(config.disturbance_amplitude or 0.0)
    offset = (amplitude**2 / (2 * gain)
              + sigma / 2 * (config.theta1**2 / config.gamma1 + config.theta2**2 / config.gamma2))
    return math.sqrt(2 * offset / min(gain, sigma))


@dataclass(frozen=True, eq=False)
class ResidualsResult:
    run: Trajectory
    radius: float  # rho = Delta_bar / k
    bound: float  # sqrt(2 d / c), NaN without leakage
    s: np.ndarray  # sqrt(theta_tilde^T Gamma^-1 theta_tilde)


def _compute(values: Mapping[str, Any]) -> ResidualsResult:
    config = RESIDUALS_BASE.replace(
        disturbance_amplitude=values["disturbance_amplitude"],
        feedback_gain=values["feedback_gain"], leakage=values["leakage"],
        projection_bound=values["projection_bound"] or None)
    run = simulate(config, "matched")
    gammas = np.array([config.gamma1, config.gamma2])
    s = np.sqrt(np.sum(run.parameter_error**2 / gammas, axis=1))
    return ResidualsResult(run, ultimate_bound_radius(values["disturbance_amplitude"],
                                                      values["feedback_gain"]),
                           sigma_bound(config), s)


@dataclass
class _Artists:
    error: Any
    radius: Any
    bound: Any
    slab: Any
    path: Any
    start: Any
    estimates: tuple[Any, Any]
    box: tuple[Any, Any]
    axes: tuple[Any, Any, Any]

    @property
    def dynamic(self) -> list[Any]:
        return [self.error, self.radius, self.bound, self.slab, self.path, self.start,
                *self.estimates, *self.box, self.axes[0].title, self.axes[2].title]


def _draw(fig: Any, result: ResidualsResult) -> _Artists:
    left, middle, right = fig.subplots(1, 3)
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.13, top=0.87, wspace=0.32)
    run = result.run
    (error,) = left.plot(run.time, np.abs(run.error), lw=0.8, label="|e(t)|")
    radius = left.axhline(result.radius, color="k", ls="--", label="rho = Delta_bar / k")
    bound = left.axhline(0.0, color="tab:purple", ls=":", lw=1.5, label="sqrt(2d/c), sigma > 0")
    left.set(xlabel="time [s]", ylabel="|e|")
    left.legend(fontsize="small", loc="upper right")
    slab = Rectangle((-result.radius, 0.0), 2 * result.radius, 1.0, color="tab:red",
                     alpha=0.12, transform=middle.get_xaxis_transform(), label="|e| <= rho")
    middle.add_patch(slab)
    for level in (0.1, 0.2, 0.3, 0.4):
        angle = np.linspace(0, np.pi, 100)
        middle.plot(np.sqrt(2 * level) * np.cos(angle), np.sqrt(2 * level) * np.sin(angle),
                    "k:", lw=0.6)
    (path,) = middle.plot(run.error, result.s, lw=0.7)
    (start,) = middle.plot(run.error[:1], result.s[:1], "o", color="tab:green", label="start")
    middle.set(xlabel="e", ylabel="s = ||theta_tilde|| in Gamma^-1", xlim=(-0.9, 0.9),
               ylim=(0, 1.2), title="level sets of V (dotted), the slab")
    middle.legend(fontsize="small", loc="upper right")
    estimates = tuple(right.plot(run.time, run.theta_hat[:, i], label=f"theta{i + 1}_hat")[0]
                      for i in range(2))
    for value in (run.config.theta1, run.config.theta2):
        right.axhline(value, color="0.5", lw=0.8, ls="--")
    box = (right.axhline(0.0, color="tab:red", lw=1), right.axhline(0.0, color="tab:red", lw=1))
    right.set(xlabel="time [s]", ylabel="theta_hat (true: dashed)", xlim=(0, run.time[-1]))
    right.legend(fontsize="small", loc="lower left")
    artists = _Artists(error, radius, bound, slab, path, start, estimates, box,
                       (left, middle, right))
    _redraw(artists, result)
    return artists


def _redraw(artists: _Artists, result: ResidualsResult) -> None:
    run, cfg = result.run, result.run.config
    left, _, right = artists.axes
    magnitude = np.abs(run.error)
    artists.error.set_data(run.time, magnitude)
    artists.radius.set_ydata([result.radius] * 2)
    artists.radius.set_visible(result.radius > 0)
    artists.bound.set_ydata([result.bound] * 2)
    artists.bound.set_visible(math.isfinite(result.bound))
    artists.slab.set_x(-result.radius)
    artists.slab.set_width(2 * result.radius)
    artists.path.set_data(run.error, result.s)
    artists.start.set_data(run.error[:1], result.s[:1])
    for i, line in enumerate(artists.estimates):
        line.set_data(run.time, run.theta_hat[:, i])
    bound = cfg.projection_bound
    for sign, line in zip((1, -1), artists.box):
        line.set_ydata([sign * (bound or 0.0)] * 2)
        line.set_visible(bound is not None)
    fit_limits(left, 0.0, magnitude, result.radius, result.bound)
    left.set_xlim(0, cfg.final_time)
    left.set_title(f"A_d = {cfg.disturbance_amplitude:g}, k = {cfg.feedback_gain:g}, "
                   f"sigma = {cfg.leakage:g}", fontsize="medium")
    right.set_title("projection onto [-M, M] (red)" if bound is not None
                    else "the estimates, no projection", fontsize="medium")
    fit_limits(right, run.theta_hat, cfg.theta1, cfg.theta2,
               [] if bound is None else [-bound, bound])


def residuals_explorer() -> Explorer:
    """Notebook 03's explorer: ``Delta_bar``, ``k``, ``sigma`` and projection.

    Returns
    -------
    Explorer
        Controls ``disturbance_amplitude`` (``A_d = Delta_bar``), ``feedback_gain``,
        ``leakage`` and ``projection_bound`` (0 = off).
    """
    base = RESIDUALS_BASE
    controls = (
        Control("disturbance_amplitude", "Delta_bar = A_d", 0.0, 1.0, 0.05,
                base.disturbance_amplitude),
        Control("feedback_gain", "k", 0.5, 10.0, 0.25, base.feedback_gain, "1/s"),
        Control("leakage", "sigma (leakage)", 0.0, 2.0, 0.05, base.leakage, "1/s"),
        Control("projection_bound", "projection M (0 = off)", 0.0, 3.0, 0.1, 0.0),
    )
    return Explorer("Residuals: the slab, drift and the ultimate bound", PROMPT, controls,
                    _compute, _draw, _redraw, figsize=(12.0, 4.2))
