"""The report's sweeps: tau, Gamma and k with both plants' verdicts, and the robust modifications.

Steps of the suite (:data:`adaptive_audit.report.evidence.STEPS`), as in
:mod:`~adaptive_audit.report.audit_steps`: the actuator time constant
(:func:`sweep_tau`), the adaptation gains (:func:`sweep_gamma`), the feedback gain
with Section 5's ultimate bound checked along each run (:func:`sweep_gain`), and
:data:`ROBUST_MODIFICATIONS` on both plants (:func:`compare_modifications`).  None
takes ``progress``: each is one batch of a few seconds, and the suite reports when
it starts and ends.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from adaptive_audit.audit import audit_plant
from adaptive_audit.configuration import Scenario
from adaptive_audit.metrics import (
    final_parameter_error,
    residual_bound,
    steady_state_error,
    trailing_window,
    ultimate_bound_radius,
)
from adaptive_audit.report.audit_steps import audited_batch, member_data
from adaptive_audit.report.sections import Section, finite_or_none
from adaptive_audit.report.settings import ReportSettings
from adaptive_audit.simulate import Trajectory, simulate

__all__ = ["ROBUST_MODIFICATIONS", "sweep_tau", "sweep_gamma", "sweep_gain",
           "compare_modifications"]

#: The robust modifications compared, name to configuration changes (Section 5).
ROBUST_MODIFICATIONS: tuple[tuple[str, dict[str, float]], ...] = (
    ("none", {}),
    ("leakage sigma = 0.2", {"leakage": 0.2}),
    ("leakage sigma = 1.0", {"leakage": 1.0}),
    ("e-modification 1.0", {"e_modification": 1.0}),
    ("projection |theta_hat_i| <= 0.5", {"projection_bound": 0.5}),
    ("dead zone 0.05", {"dead_zone": 0.05}),
)



def sweep_tau(settings: ReportSettings, earlier: Mapping[str, Any]) -> Section:
    from adaptive_audit import plotting

    cfg = settings.configuration
    taus = list(settings.tau_values)
    members = audited_batch([cfg.replace(actuator_time_constant=t) for t in taus],
                             Scenario.HIDDEN, settings)
    rows = [{"tau": t, "k_tau": cfg.feedback_gain * t, **member_data(run, audit)}
            for t, (run, audit) in zip(taus, members)]
    fig, ax = plotting.figure(size=(8.0, 3.4))
    ax.loglog(taus, [r["k_tau"] for r in rows], "k:", label="true k tau (simulation only)")
    ax.loglog(taus, [r["lag"]["value"] if (r["lag"]["value"] or 0) > 0 else np.nan
                     for r in rows], "o-", label="online k tau_hat (lag monitor)")
    ax.loglog(taus, [r["exogenous"]["value"] or np.nan for r in rows], "s-",
              label="exogenous residual RMS [x/s]")
    ax.axhline(settings.thresholds.bandwidth_ratio, color="gray", linestyle="--",
               label="fast-actuator rule k tau = 0.1")
    ax.set(xlabel="actuator time constant tau [s]", ylabel="value",
           title="Hidden actuator: the lag monitor follows k tau")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    return Section({"sweeps": {"tau": rows}}, {"tau_sweep": plotting.png_base64(fig)})


def sweep_gamma(settings: ReportSettings, earlier: Mapping[str, Any]) -> Section:
    from adaptive_audit import plotting

    cfg = settings.configuration
    scales = list(settings.gamma_scales)
    configs = [cfg.replace(gamma1=cfg.gamma1 * s, gamma2=cfg.gamma2 * s) for s in scales]
    table = {s.value: audited_batch(configs, s, settings) for s in Scenario}
    rows = []
    for index, scale in enumerate(scales):
        row: dict[str, Any] = {"scale": scale, "gamma1": configs[index].gamma1,
                               "gamma2": configs[index].gamma2}
        for name, members in table.items():
            run, audit = members[index]
            row[name] = {**member_data(run, audit),
                         "final_parameter_error": finite_or_none(final_parameter_error(run))}
        rows.append(row)
    fig, axes = plotting.figure(1, 2, size=(8.0, 3.4))
    for name in table:
        axes[0].loglog(scales, [r[name]["rms_error"] or np.nan for r in rows], "o-",
                       label=Scenario(name).label)
        axes[1].loglog(scales, [r[name]["final_parameter_error"] or np.nan for r in rows],
                       "o-", label=Scenario(name).label)
    axes[0].set(xlabel="Gamma scale", ylabel="RMS tracking error", title="Tracking")
    axes[1].set(xlabel="Gamma scale", ylabel="||theta - theta_hat(T)||",
                title="Parameter error at T")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small")
    return Section({"sweeps": {"gamma": rows}}, {"gamma_sweep": plotting.png_base64(fig)})


def _bound_check(run: Trajectory, window: float, declared: float) -> dict[str, Any]:
    """Section 5's radius for the measured steady residual, checked along ``run``.

    ``rho = Delta_bar / k`` (Young's inequality at eps* = k) is where the upper
    bound on V' turns negative; it is sufficient, not a prediction of the steady
    error (Problem 2).  Two values of ``Delta_bar`` are reported: the one
    ``declared`` before the run (the thresholds' ``tau_max sup|u_c'| + d_max``),
    and the measured ``sup |Delta|`` over the window, with whether the declaration
    held.  The check uses the measured one, which bounds ``|Delta|`` at every
    sample of the window by construction: the simulated V' (by central
    differences of V, independent of the identity) is negative wherever
    ``|e| > rho``.  Also reported: the peak ``|e|`` and the share of the window
    spent inside ``rho``.
    """
    k = run.config.feedback_gain
    measured = residual_bound(run, window)
    radius = ultimate_bound_radius(measured, k) if math.isfinite(measured) else math.inf
    tail = trailing_window(run, window)
    rate = np.gradient(run.lyapunov[run.finite], run.time[run.finite])
    outside = np.abs(run.error[run.finite]) > radius
    outside &= tail[run.finite]
    inside_share = float(np.mean(np.abs(run.error[tail]) <= radius)) if tail.any() else 0.0
    return {"residual_bound": finite_or_none(declared),
            "declared_radius": finite_or_none(ultimate_bound_radius(declared, k)),
            "declared_holds": bool(measured <= declared),
            "radius": finite_or_none(radius),
            "measured_residual": finite_or_none(measured),
            "steady_state_error": finite_or_none(steady_state_error(run, window)),
            "inside_share": inside_share,
            "max_rate_outside": finite_or_none(float(rate[outside].max())) if outside.any()
            else None,
            # with no sample outside rho the check is vacuous: None, shown as "n/a"
            "decreasing_outside": bool(np.all(rate[outside] <= 1e-6)) if outside.any()
            else None}


def sweep_gain(settings: ReportSettings, earlier: Mapping[str, Any]) -> Section:
    from adaptive_audit import plotting

    cfg = settings.configuration
    window = settings.thresholds.window or 2 * math.pi / cfg.reference_frequency
    gains = list(settings.feedback_gains)
    configs = [cfg.replace(feedback_gain=k) for k in gains]
    table = {s.value: audited_batch(configs, s, settings) for s in Scenario}
    rows, bound_rows = [], []
    for index, k in enumerate(gains):
        row: dict[str, Any] = {"k": k}
        for name, members in table.items():
            run, audit = members[index]
            row[name] = member_data(run, audit)
            bound_rows.append({"index": len(bound_rows), "plant": name,
                               "label": Scenario(name).label, "k": k,
                               **_bound_check(run, window,
                                              audit.answers[4].evidence["a_priori_bound"])})
        rows.append(row)
    fig, axes = plotting.figure(1, 2, size=(8.0, 3.4))
    for name in table:
        axes[0].loglog(gains, [r[name]["rms_error"] or np.nan for r in rows], "o-",
                       label=Scenario(name).label)
    hidden = [b for b in bound_rows if b["plant"] == "hidden"]
    axes[1].loglog(gains, [b["radius"] or np.nan for b in hidden], "o-",
                   label="rho = sup|Delta| / k, measured in the window")
    axes[1].loglog(gains, [b["steady_state_error"] or np.nan for b in hidden], "s-",
                   label="max |e|, simulated")
    axes[0].set(xlabel="feedback gain k", ylabel="RMS tracking error", title="Tracking")
    axes[1].set(xlabel="feedback gain k", ylabel=f"last {window:g} s",
                title="Hidden plant: ultimate bound")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small")
    return Section({"sweeps": {"gain": rows},
                    "ultimate_bound": {"window": window, "rows": bound_rows}},
                   {"gain_sweep": plotting.png_base64(fig)})


def compare_modifications(settings: ReportSettings, earlier: Mapping[str, Any]) -> Section:
    cfg = settings.configuration
    rows = []
    for name, changes in ROBUST_MODIFICATIONS:
        row: dict[str, Any] = {"name": name}
        for scenario in Scenario:
            variant = cfg.replace(**changes)
            run = simulate(variant, scenario)
            audit = audit_plant(variant, scenario, thresholds=settings.thresholds,
                                trajectory=run)
            row[scenario.value] = {
                **member_data(run, audit),
                "max_estimate": finite_or_none(float(np.nanmax(np.abs(run.theta_hat)))),
                "final_parameter_error": finite_or_none(final_parameter_error(run))}
        rows.append(row)
    return Section({"modifications": rows})
