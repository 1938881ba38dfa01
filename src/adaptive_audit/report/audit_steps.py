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

from adaptive_audit.audit import (
    ASSUMPTIONS,
    SCREENS,
    StructuralAudit,
    Verdict,
    audit_plant,
    screen_audit,
)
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
           "calibrate_and_screen", "screen_known_causes", "measure_remedies"]


def _reading_data(m: Any) -> dict[str, Any]:
    return {"name": m.name, "value": finite_or_none(m.value), "threshold": m.threshold,
            "flagged": m.flagged, "meaning": m.meaning, "units": m.units, "online": m.online}


def _audit_data(audit: StructuralAudit, case: Trajectory) -> dict[str, Any]:
    """The audit's findings, with the case study's own figures from ``case``.

    The audit may run longer than the case study (its monitors need several
    reference periods): the RMS, the final estimates and divergence are the case
    study's run, as the lesson prints them; the window's figures are the audit's.
    """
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
        "hypotheses": _hypotheses_data(audit),
        "exogenous": list(audit.exogenous),
        "limitations": list(audit.limitations),
        "remedies": list(audit.remedies),
        "audit_time": float(run.time[-1]),
        "case_time": float(case.time[-1]),
        "rms_error": rms_tracking_error(case),
        "theta_hat_final": [float(v) for v in case.theta_hat_final],
        "final_parameter_error": finite_or_none(final_parameter_error(case)),
        "residual_sup": finite_or_none(residual_bound(case)),
        "residual_sup_window": finite_or_none(residual_bound(run, window)),
        "steady_state_error": finite_or_none(steady_state_error(run, window)),
        "diverged": case.diverged or run.diverged,
        "divergence_time": case.divergence_time,
        "parameters": run.config.as_dict(),
    }


def _hypotheses_data(audit: StructuralAudit) -> dict[str, Any] | None:
    found = audit.hypotheses
    if found is None:
        return None
    return {"basis_held_out": finite_or_none(found.basis_held_out),
            "held_out": finite_or_none(found.held_out),
            "selected": [{"kind": c.kind, "label": c.label, "held_out": finite_or_none(c.held_out)}
                         for c in found.selected],
            "tried": [{"kind": c.kind, "label": c.label, "held_out": finite_or_none(c.held_out)}
                      for c in found.tried]}


#: How the audit tests each of Section 3's assumptions in this lesson's plants.
_TESTED_BY = {
    1: ("online", "the input-channel lag monitor (k tau_hat against 0.1)"),
    2: ("by construction", "unit input gain in both plants; notebooks 04 and 06 flip it"),
    3: ("by construction", "the input gain is 1 everywhere"),
    4: ("by construction", "theta^T phi enters the input's own channel (answer 2)"),
    5: ("online", "the hypothesis comparison: a function of x outside the basis that explains "
               "the residual out of sample (cross-validated over reference periods)"),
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
    runs = {Scenario.MATCHED.value: case.matched, Scenario.HIDDEN.value: case.hidden}
    return Section({"plants": {name: _audit_data(a, runs[name]) for name, a in audits.items()},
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
            "exogenous": _monitor(audit, "unexplained residual"),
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
                                 "window_start": window_start,
                                 "final_time": float(base_run.time[-1])}})


def _screen_rows(kinds: list[str], *, count: int, seed: int, config: Configuration,
                 thresholds: Any) -> list[list[Any]]:
    """Each screen of ``kinds`` (one chunk of :func:`calibrate_and_screen`'s work)."""
    return [screen_audit(kind, count, seed=seed, config=config, thresholds=thresholds)
            for kind in kinds]


def calibrate_and_screen(settings: ReportSettings, earlier: Mapping[str, Any],
                         progress: Progress | None = None) -> Section:
    """The thresholds' calibration on matched plants, and screens on unseen plants."""
    from adaptive_audit import plotting
    from adaptive_audit.monitors import PERIODS, calibrate_monitors
    from adaptive_audit.monitors.hypotheses import IMPROVEMENT

    calibration = calibrate_monitors(settings.configuration, count=settings.variants)
    th = settings.thresholds
    calibration_data = {
        "count": calibration.count, "seed": calibration.seed, "margin": calibration.margin,
        "periods": PERIODS, "improvement_percent": round(100 * IMPROVEMENT),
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
            ("unexplained residual", th.unexplained_residual, calibration.unexplained_threshold),
            ("estimate drift", th.drift, calibration.drift_threshold),
            ("input-channel lag", th.bandwidth_ratio, calibration.lag_spread)) if used < rule],
    }
    from adaptive_audit.parallel import available_cores, run_chunks

    kinds = list(SCREENS)

    def screened(done: int, total: int) -> None:
        if progress is not None:
            progress(f"  screens: {done}/{total} of {settings.variants} randomized plants each "
                     "audited")

    # one screen per chunk, on this machine's cores (each screen's draw is its own)
    audited = run_chunks(_screen_rows, [[kind] for kind in kinds], workers=available_cores(),
                         progress=screened, count=settings.variants,
                         seed=calibration.seed + 1, config=settings.configuration,
                         thresholds=th)
    screens = {}
    for kind, rows in zip(kinds, (chunk[0] for chunk in audited)):
        counts: dict[str, int] = {}
        for row in rows:
            counts[row.conclusion.value] = counts.get(row.conclusion.value, 0) + 1
        named = {str(a): sum(a in row.failed_assumptions for row in rows) for a in (1, 5, 8)}
        clean = sum(row.conclusion is Verdict.ROBUST and not row.failed_assumptions
                    for row in rows)
        screens[kind] = {
            "count": len(rows), "what_failed": SCREENS[kind][2], "conclusions": counts,
            "named": named, "robust_only": clean,
            "lag_range": [min(r.monitors["input-channel lag"] for r in rows),
                          max(r.monitors["input-channel lag"] for r in rows)],
            "exogenous_range": [min(r.monitors["unexplained residual"] for r in rows),
                                max(r.monitors["unexplained residual"] for r in rows)],
            "k_tau_range": [min(r.k_tau for r in rows), max(r.k_tau for r in rows)],
            "points": [[r.k_tau, r.monitors["input-channel lag"],
                        r.monitors["unexplained residual"]] for r in rows],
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
    axes[1].set(xlabel="online k tau_hat", ylabel="unexplained residual, held-out RMS [x/s]",
                title="Where each screen lands")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    return Section({"calibration": calibration_data, "screens": screens},
                   {"screens": plotting.png_base64(fig)})


def screen_known_causes(settings: ReportSettings, earlier: Mapping[str, Any],
                        progress: Progress | None = None) -> Section:
    """The truth screen: plants whose cause is known by construction, judged.

    The plants and what is right for each come from the package's truth file
    (:mod:`adaptive_audit.audit.truth`), from each plant's construction; the
    audit judges against the settings' thresholds.  The data: the confusion matrix
    (cause against verdict), the share of right verdicts per group of plants, and
    every wrong one.
    """
    from adaptive_audit.audit.truth import screen_truth

    if not settings.truth_screen:
        return Section({"truth": None})

    def report(done: int, total: int) -> None:
        if progress is not None:
            progress(f"  truth screen: {done}/{total} plants audited")

    from adaptive_audit.parallel import available_cores

    screen = screen_truth(settings.thresholds, progress=report, workers=available_cores())
    verdicts = [v.value for v in Verdict] + ["error"]
    confusion = screen.confusion()
    groups = []
    for group in dict.fromkeys(r.plant.group for r in screen.rows):
        rows = [r for r in screen.rows if r.plant.group == group]
        judged = screen.judged(group)
        groups.append({"group": group, "count": len(rows), "judged": len(judged),
                       "right": sum(bool(r.right) for r in judged),
                       "separable": all(r.plant.separable for r in rows)})
    return Section({"truth": {
        "seed": screen.truth.seed, "material": screen.truth.material,
        "immaterial": screen.truth.immaterial, "rules": screen.truth.rules,
        "count": len(screen.rows), "judged": len(screen.judged()),
        "right": sum(bool(r.right) for r in screen.judged()), "errors": len(screen.errors),
        "verdicts": verdicts,
        "confusion": [{"group": group, "cause": cause,
                       "separable": all(r.plant.separable for r in screen.rows
                                        if r.plant.group == group),
                       "counts": [cells.get(v, 0) for v in verdicts]}
                      for (group, cause), cells in confusion.items()],
        "groups": groups,
        "wrong": [{"id": r.plant.id, "cause": r.plant.cause, "note": r.plant.note,
                   "separable": r.plant.separable,
                   "verdict": r.conclusion.value if r.conclusion else "error",
                   "failed_assumptions": list(r.failed_assumptions),
                   "reason": r.error or r.verdict} for r in screen.wrong],
    }})
