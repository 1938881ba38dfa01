"""Notebook 09's explorer: tau, Gamma, k and the disturbance, with the online monitors lit.

One controller drives the plant chosen (matched, or with the hidden actuator
``tau z' = -z + u_c``) under the disturbance ``d = A_d sin 4t``.  The audit
(:func:`adaptive_audit.audit_plant`, over its window of four reference periods,
against :class:`adaptive_audit.AuditThresholds`) is run on each setting; its online
monitors are drawn as bars of ``value / threshold`` (``threshold / value`` for the
excitations, which flag when low), red when they flag, and its verdict is the
title: the lag names the actuator, the disturbance is an exogenous input.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from adaptive_audit.audit import AuditThresholds, StructuralAudit, audit_plant
from adaptive_audit.configuration import Configuration
from adaptive_audit.explorers.base import Choice, Control, Explorer, fit_limits
from adaptive_audit.monitors import audit_horizon
from adaptive_audit.simulate import Trajectory, simulate

__all__ = ["CASE_STUDY_BASE", "MONITORS", "CaseStudyResult", "MonitorLamp",
           "case_study_explorer", "monitor_lamps"]

#: The run every setting starts from: the lesson's case study on a 5 ms grid, as long
#: as the audit's window needs (settling and four periods of the 0.5 rad/s reference).
CASE_STUDY_BASE = Configuration(dt=0.005)
CASE_STUDY_BASE = CASE_STUDY_BASE.replace(final_time=audit_horizon(CASE_STUDY_BASE))

#: The monitors in the order drawn (top to bottom), as the audit names them.
MONITORS = ("input-channel lag", "unexplained residual", "estimate drift", "excitation",
            "lag excitation")

PROMPT = """**Predict, then check.** The audit's online monitors see only $x$, $u_c$ and $r$.
Each bar is a monitor's reading over its threshold; a bar past 1 is red: it flags.

1. *Predict:* on the `matched` plant with $A_d = 0$, which monitors flag? Now raise
   the disturbance $A_d$: which one lights up, the lag or the unexplained residual,
   and what does the verdict (the title) call it?
2. *Predict:* switch to the `hidden` plant and set $A_d = 0$. Which monitor names the
   actuator? Move $\\tau$ and $k$: the lag monitor reads $k\\hat\\tau$; where does it
   cross the fast-actuator rule $k\\tau \\le 0.1$?
3. *Predict:* does a larger adaptation gain (the $\\Gamma$ scale) clear a flag, or only
   change the estimates? *Check* each prediction on the bars and in the panels.
"""


@dataclass(frozen=True)
class MonitorLamp:
    """One monitor's reading: ``ratio`` > 1 means it flags (NaN when it cannot judge)."""

    name: str
    value: float
    threshold: float
    ratio: float
    flagged: bool


def monitor_lamps(audit: StructuralAudit) -> tuple[MonitorLamp, ...]:
    """The audit's online monitors as lamps, in the order of :data:`MONITORS`.

    The flag is the audit's own; the ratio puts every reading on one axis: ``value /
    threshold`` for the monitors that flag when high, ``threshold / value`` for the
    excitations, which flag when low (a NaN reading stays NaN).
    """
    readings = {m.name: m for m in audit.monitors}
    lamps = []
    for name in MONITORS:
        m = readings[name]
        high = name not in ("excitation", "lag excitation")
        ratio = abs(m.value) / m.threshold if high else (
            m.threshold / m.value if m.value > 0 else math.inf)
        lamps.append(MonitorLamp(name, float(m.value), float(m.threshold), float(ratio),
                                 bool(m.flagged)))
    return tuple(lamps)


@dataclass(frozen=True, eq=False)
class CaseStudyResult:
    run: Trajectory
    audit: StructuralAudit
    lamps: tuple[MonitorLamp, ...]


def configuration(values: Mapping[str, Any]) -> Configuration:
    """The run the explorer makes for ``values``."""
    scale = values["gamma_scale"]
    return CASE_STUDY_BASE.replace(
        actuator_time_constant=values["actuator_time_constant"],
        gamma1=CASE_STUDY_BASE.gamma1 * scale, gamma2=CASE_STUDY_BASE.gamma2 * scale,
        feedback_gain=values["feedback_gain"],
        disturbance_amplitude=values["disturbance_amplitude"])


def _compute(values: Mapping[str, Any]) -> CaseStudyResult:
    cfg = configuration(values)
    run = simulate(cfg, values["plant"])
    audit = audit_plant(cfg, values["plant"], thresholds=AuditThresholds(), trajectory=run)
    return CaseStudyResult(run, audit, monitor_lamps(audit))


_RANGE = (1e-2, 1e2)  # the bars' axis: readings from a hundredth to a hundred thresholds


@dataclass
class _Artists:
    reference: Any
    x: Any
    estimates: tuple[Any, Any]
    bars: Any
    labels: list[Any]
    axes: tuple[Any, Any, Any]

    @property
    def dynamic(self) -> list[Any]:
        top, bottom, _ = self.axes
        return [self.reference, self.x, *self.estimates, *self.bars, *self.labels, top.title,
                bottom.title]


def _draw(fig: Any, result: CaseStudyResult) -> _Artists:
    grid = fig.add_gridspec(2, 2, width_ratios=(1.6, 1.0), left=0.06, right=0.98, bottom=0.1,
                            top=0.92, hspace=0.45, wspace=0.28)
    top = fig.add_subplot(grid[0, 0])
    bottom = fig.add_subplot(grid[1, 0], sharex=top)
    lamps = fig.add_subplot(grid[:, 1])
    run = result.run
    (reference,) = top.plot(run.time, run.reference, color="k", lw=1, label="r(t)")
    (x,) = top.plot(run.time, run.x, lw=1, label="x(t)")
    top.set(ylabel="state / reference", xlim=(0, run.time[-1]))
    top.legend(fontsize="small", loc="upper right")
    estimates = tuple(bottom.plot(run.time, run.theta_hat[:, i], label=f"theta{i + 1}_hat")[0]
                      for i in range(2))
    for value in (run.config.theta1, run.config.theta2):
        bottom.axhline(value, color="0.5", ls="--", lw=0.8)
    bottom.set(xlabel="time [s]", ylabel="theta_hat (true: dashed)")
    bottom.legend(fontsize="small", loc="lower right")
    positions = np.arange(len(MONITORS))[::-1]
    bars = lamps.barh(positions, [1.0] * len(MONITORS), left=_RANGE[0], height=0.6)
    lamps.axvline(1.0, color="k", lw=1)
    lamps.set(xscale="log", xlim=_RANGE, yticks=positions, yticklabels=MONITORS,
              xlabel="reading / threshold (flags past 1)", title="online monitors")
    lamps.tick_params(axis="y", labelsize="small")
    labels = [lamps.text(_RANGE[0] * 1.3, p + 0.38, "", fontsize="small", va="center")
              for p in positions]
    artists = _Artists(reference, x, estimates, bars, labels, (top, bottom, lamps))
    _redraw(artists, result)
    return artists


def _redraw(artists: _Artists, result: CaseStudyResult) -> None:
    run, cfg = result.run, result.run.config
    top, bottom, _ = artists.axes
    artists.reference.set_data(run.time, run.reference)
    artists.x.set_data(run.time, run.x)
    for i, line in enumerate(artists.estimates):
        line.set_data(run.time, run.theta_hat[:, i])
    for bar, label, lamp in zip(artists.bars, artists.labels, result.lamps):
        ratio = lamp.ratio if math.isfinite(lamp.ratio) else _RANGE[1]
        bar.set_width(min(max(ratio, _RANGE[0]), _RANGE[1]) - _RANGE[0])
        bar.set_color("tab:red" if lamp.flagged else "tab:green")
        label.set_text(f"{lamp.value:.3g} (threshold {lamp.threshold:g})"
                       + (": FLAGS" if lamp.flagged else ""))
    plant = (f"hidden actuator, tau = {cfg.actuator_time_constant:g} s"
             if run.scenario.value == "hidden" else "matched plant")
    state = f", diverged at {run.divergence_time:.1f} s" if run.diverged else ""
    top.set_title(f"{plant}, A_d = {cfg.disturbance_amplitude:g}, k = {cfg.feedback_gain:g}"
                  f"{state}", fontsize="medium")
    bottom.set_title(f"Gamma = diag({cfg.gamma1:g}, {cfg.gamma2:g}); audit: "
                     f"{result.audit.conclusion.value}", fontsize="medium")
    fit_limits(top, run.reference, run.x)
    fit_limits(bottom, run.theta_hat, cfg.theta1, cfg.theta2)


def case_study_explorer() -> Explorer:
    """Notebook 09's explorer: the plant, tau, the Gamma scale, k and A_d, monitors lit.

    Returns
    -------
    Explorer
        Controls ``plant``, ``actuator_time_constant`` [s], ``gamma_scale`` (times the
        lesson's ``Gamma = diag(4, 1.5)``), ``feedback_gain`` [1/s] and
        ``disturbance_amplitude``.
    """
    base = CASE_STUDY_BASE
    controls = (
        Choice("plant", "plant", ("matched", "hidden"), "hidden"),
        Control("actuator_time_constant", "tau (hidden plant)", 0.005, 0.4, 0.005,
                base.actuator_time_constant, "s"),
        Control("gamma_scale", "Gamma scale", 0.25, 16.0, 0.25, 1.0),
        Control("feedback_gain", "k", 1.0, 12.0, 0.5, base.feedback_gain, "1/s"),
        Control("disturbance_amplitude", "A_d (d = A_d sin 4t)", 0.0, 0.3, 0.01, 0.08),
    )
    return Explorer("The case study with the audit's monitors", PROMPT, controls, _compute,
                    _draw, _redraw, figsize=(12.0, 5.0))
