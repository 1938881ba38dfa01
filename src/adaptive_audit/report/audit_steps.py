"""The report's experiments on the case study's plants: the audit, its calibration, the remedies.

Steps of the suite (:data:`adaptive_audit.report.evidence.STEPS`), each
``step(settings, earlier) -> Section`` (:mod:`~adaptive_audit.report.sections`), the
calibration's also taking ``progress`` (one line per screen):
JSON-ready data, PNG figures, and what later steps read.  Here: the case study
with Section 10's audit of both plants and the assumption register
(:func:`audit_case_study`), the monitors' calibration and the screens of unseen
plants (:func:`calibrate_and_screen`), and the recommended changes for the hidden
plant, each run and audited (:func:`measure_remedies`); with the helpers the sweeps
share (:func:`audited_batch`, :func:`member_data`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from adaptive_audit.audit import ASSUMPTIONS, SCREENS, StructuralAudit, audit_plant, screen_audit
from adaptive_audit.configuration import Configuration, Scenario
from adaptive_audit.experiments import run_case_study
from adaptive_audit.metrics import (
    final_parameter_error,
    residual_bound,
    rms_error,
    rms_tracking_error,
    steady_state_error,
)
from adaptive_audit.report.sections import Progress, Section, finite_or_none
from adaptive_audit.report.settings import ReportSettings
from adaptive_audit.simulate import Trajectory, simulate_batch

__all__ = ["audited_batch", "member_data", "audit_case_study",
           "calibrate_and_screen", "measure_remedies"]


def _reading_data(m: Any) -> dict[str, Any]:
    return {"name": m.name, "value": finite_or_none(m.value), "threshold": m.threshold,
            "flagged": m.flagged, "meaning": m.meaning, "units": m.units, "online": m.online}


def _audit_data(audit: StructuralAudit) -> dict[str, Any]:
    run = audit.trajectory
    ident = audit.identification
    window = ident.end - ident.start
    return {
        "scenario": audit.scenario.value,
        "label": audit.scenario.label,
        "justified": audit.justified,
        "conclusion": audit.conclusion.value,
        "verdict": audit.verdict,
        "reasons": list(audit.reasons),
        "failed_assumptions": list(audit.failed_assumptions),
        "notes": list(audit.notes),
        "answers": [{"number": a.number, "question": a.question, "answer": a.answer,
                     "evidence": {k: (finite_or_none(v) if isinstance(v, float) else v)
                                  for k, v in a.evidence.items()}}
                    for a in audit.answers],
        "monitors": [_reading_data(m) for m in audit.monitors],
        "simulation_evidence": [_reading_data(m) for m in audit.simulation_evidence],
        "window": {"start": ident.start, "end": ident.end},
        "identified_theta": [finite_or_none(v) for v in ident.theta],
        "rms_error": rms_tracking_error(run),
        "theta_hat_final": [float(v) for v in run.theta_hat_final],
        "final_parameter_error": finite_or_none(final_parameter_error(run)),
        "residual_sup": finite_or_none(residual_bound(run)),
        "residual_sup_window": finite_or_none(residual_bound(run, window)),
        "steady_state_error": finite_or_none(steady_state_error(run, window)),
        "diverged": run.diverged,
        "divergence_time": run.divergence_time,
        "parameters": run.config.as_dict(),
    }


#: How the audit tests each of Section 3's assumptions in this lesson's plants.
_TESTED_BY = {
    1: ("online", "the input-channel lag monitor (k tau_hat against 0.1)"),
    2: ("by construction", "unit input gain in both plants; notebooks 04 and 06 flip it"),
    3: ("by construction", "the input gain is 1 everywhere"),
    4: ("by construction", "theta^T phi enters the input's own channel (answer 2)"),
    5: ("online", "the exogenous-residual monitor: what neither the basis nor a lag explains"),
    6: ("by construction", "a first-order plant; the hidden actuator state is stable (tau > 0)"),
    7: ("by construction", "state feedback on the measured x; noise shows in the residual monitor"),
    8: ("online", "|x| and |u_c| against the stated domain and actuator limit"),
}


def _register(audits: dict[str, StructuralAudit]) -> list[dict[str, Any]]:
    rows = []
    for number, name in enumerate(ASSUMPTIONS, start=1):
        how, detail = _TESTED_BY[number]
        status = {}
        for plant, audit in audits.items():
            if number in audit.failed_assumptions:
                status[plant] = "fails"
            elif how == "online":
                status[plant] = "holds (monitored)"
            else:
                status[plant] = "holds by construction (not tested)"
        rows.append({"number": number, "name": name, "tested": how, "how": detail,
                     "status": status})
    return rows


def _monitor(audit: StructuralAudit, name: str) -> dict[str, Any]:
    reading = next(m for m in audit.monitors if m.name == name)
    return {"value": finite_or_none(reading.value), "flagged": reading.flagged}



def audit_case_study(settings: ReportSettings, earlier: Mapping[str, Any]) -> Section:
    """The case study, both plants audited, the assumption register and three figures."""
    from adaptive_audit import plotting

    case = run_case_study(settings.configuration)
    audits = {s.value: audit_plant(settings.configuration, s, thresholds=settings.thresholds,
                                   trajectory=run)
              for s, run in ((Scenario.MATCHED, case.matched), (Scenario.HIDDEN, case.hidden))}
    figures = {name: plotting.png_base64(fig) for name, fig in
               plotting.case_study_figures([case.matched, case.hidden], size=(8.0, 3.6)).items()}
    return Section({"plants": {name: _audit_data(a) for name, a in audits.items()},
                    "assumptions": _register(audits)}, figures,
                   {"audits": audits})  # the audits in memory, for the later steps


def audited_batch(configs: list[Configuration], scenario: Scenario,
                   settings: ReportSettings) -> list[tuple[Trajectory, StructuralAudit]]:
    runs = simulate_batch(configs, scenario)
    return [(run, audit_plant(scenario=scenario, thresholds=settings.thresholds,
                              trajectory=run)) for run in runs]


def member_data(run: Trajectory, audit: StructuralAudit) -> dict[str, Any]:
    return {"rms_error": finite_or_none(rms_tracking_error(run)),
            "lag": _monitor(audit, "input-channel lag"),
            "exogenous": _monitor(audit, "exogenous residual"),
            "drift": _monitor(audit, "estimate drift"),
            "conclusion": audit.conclusion.value,
            "failed_assumptions": list(audit.failed_assumptions),
            "justified": audit.justified, "diverged": run.diverged}


def measure_remedies(settings: ReportSettings, earlier: Mapping[str, Any]) -> Section:
    """The recommended changes for the hidden plant, each run and audited (summary).

    A faster actuator (``tau = 0.1 / k``, the fast-actuator rule's edge) under the
    unchanged controller, and adaptive backstepping through the actuator (``tau``
    known, ``z`` measured; :func:`~adaptive_audit.plants.backstepping.simulate_actuator_aware`,
    which is written for the lesson's reference and disturbance frequency).
    """
    from adaptive_audit.plants.backstepping import simulate_actuator_aware

    cfg = settings.configuration
    hidden = cfg.resolved(Scenario.HIDDEN)
    rows = []
    baseline = earlier["audits"][Scenario.HIDDEN.value]  # the case study's, not run again
    window_start = baseline.identification.start

    def tail_peak(time: np.ndarray, error: np.ndarray) -> float:
        return finite_or_none(float(np.nanmax(np.abs(error[time >= window_start - 1e-9]))))

    base_run = baseline.trajectory
    rows.append({"name": "as designed", "tau": hidden.actuator_time_constant,
                 "rms_error": finite_or_none(rms_tracking_error(base_run)),
                 "window_peak_error": tail_peak(base_run.time, base_run.error),
                 "conclusion": baseline.conclusion.value,
                 "failed_assumptions": list(baseline.failed_assumptions)})
    fast_tau = settings.thresholds.bandwidth_ratio / cfg.feedback_gain
    fast = audit_plant(cfg.replace(actuator_time_constant=fast_tau), Scenario.HIDDEN,
                       thresholds=settings.thresholds)
    rows.append({"name": "actuator with k tau = " f"{settings.thresholds.bandwidth_ratio:g}",
                 "tau": fast_tau, "rms_error": finite_or_none(rms_tracking_error(fast.trajectory)),
                 "window_peak_error": tail_peak(fast.trajectory.time, fast.trajectory.error),
                 "conclusion": fast.conclusion.value,
                 "failed_assumptions": list(fast.failed_assumptions)})
    lesson_signals = (cfg.reference_amplitude == 0.6 and cfg.reference_frequency == 0.5
                      and cfg.disturbance_frequency == 4.0)
    if lesson_signals:
        aware = simulate_actuator_aware(
            theta=cfg.theta, gammas=(cfg.gamma1, cfg.gamma2), c1=cfg.feedback_gain,
            c2=cfg.feedback_gain, tau=hidden.actuator_time_constant, x0=cfg.x0,
            disturbance_amplitude=hidden.disturbance_amplitude or 0.0,
            final_time=base_run.time[-1], dt=cfg.dt)
        error = aware.x - aware.reference
        rows.append({"name": "backstepping through the actuator (tau known, z measured)",
                     "tau": hidden.actuator_time_constant,
                     "rms_error": finite_or_none(rms_error(aware.x, aware.reference)),
                     "window_peak_error": tail_peak(aware.time, error),
                     "conclusion": "not audited (another controller)",
                     "failed_assumptions": []})
    return Section({"remedies": {"rows": rows, "backstepping_run": lesson_signals,
                                 "window_start": window_start}})


def calibrate_and_screen(settings: ReportSettings, earlier: Mapping[str, Any],
                         progress: Progress | None = None) -> Section:
    """The thresholds' calibration on matched plants, and screens on unseen plants."""
    from adaptive_audit import plotting
    from adaptive_audit.monitors import calibrate_monitors

    calibration = calibrate_monitors(settings.configuration, count=settings.variants)
    th = settings.thresholds
    calibration_data = {
        "count": calibration.count, "seed": calibration.seed, "margin": calibration.margin,
        "ranges": {k: list(v) for k, v in dataclasses.asdict(calibration.ranges).items()},
        "unexplained_max": max(calibration.unexplained),
        "drift_max": max(calibration.drift),
        "unexplained_threshold": calibration.unexplained_threshold,
        "drift_threshold": calibration.drift_threshold,
        "lag_spread": calibration.lag_spread,
        "false_alarm_bound": calibration.false_alarm_bound,
        "in_use": {"unexplained": th.unexplained_residual, "drift": th.drift,
                   "lag": th.bandwidth_ratio},
        "below_calibration": [name for name, used, rule in (
            ("exogenous residual", th.unexplained_residual, calibration.unexplained_threshold),
            ("estimate drift", th.drift, calibration.drift_threshold),
            ("input-channel lag", th.bandwidth_ratio, calibration.lag_spread)) if used < rule],
    }
    screens = {}
    for index, kind in enumerate(SCREENS, start=1):
        if progress is not None:
            progress(f"  screen {index}/{len(SCREENS)}: {settings.variants} randomized {kind} "
                     "plants")
        rows = screen_audit(kind, settings.variants, seed=calibration.seed + 1,
                            config=settings.configuration,
                            thresholds=th)
        counts: dict[str, int] = {}
        for row in rows:
            counts[row.conclusion.value] = counts.get(row.conclusion.value, 0) + 1
        named = {str(a): sum(a in row.failed_assumptions for row in rows) for a in (1, 5, 8)}
        screens[kind] = {
            "count": len(rows), "what_failed": SCREENS[kind][2], "conclusions": counts,
            "named": named,
            "lag_range": [min(r.monitors["input-channel lag"] for r in rows),
                          max(r.monitors["input-channel lag"] for r in rows)],
            "exogenous_range": [min(r.monitors["exogenous residual"] for r in rows),
                                max(r.monitors["exogenous residual"] for r in rows)],
            "k_tau_range": [min(r.k_tau for r in rows), max(r.k_tau for r in rows)],
            "points": [[r.k_tau, r.monitors["input-channel lag"],
                        r.monitors["exogenous residual"]] for r in rows],
        }
    fig, axes = plotting.figure(1, 2, size=(8.0, 3.4))
    for kind, screen in screens.items():
        points = np.array(screen["points"])
        axes[0].plot(points[:, 0], points[:, 1], "o", ms=4, label=kind)
        axes[1].plot(points[:, 1], points[:, 2], "o", ms=4, label=kind)
    top = max(max(s["k_tau_range"][1] for s in screens.values()), 0.2)
    axes[0].plot([0, top], [0, top], "k:", lw=1, label="k tau_hat = k tau")
    axes[0].axhline(th.bandwidth_ratio, color="gray", ls="--", lw=1)
    axes[0].set(xlabel="true k tau (simulation only)", ylabel="online k tau_hat",
                title="Lag monitor against the truth")
    axes[1].axvline(th.bandwidth_ratio, color="gray", ls="--", lw=1)
    axes[1].axhline(th.unexplained_residual, color="gray", ls="--", lw=1)
    axes[1].set(xlabel="online k tau_hat", ylabel="exogenous residual RMS [x/s]",
                title="Where each screen lands")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    return Section({"calibration": calibration_data, "screens": screens},
                   {"screens": plotting.png_base64(fig)})
