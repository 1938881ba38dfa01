"""The design-audit report's evidence: every experiment it quotes, run once, cached.

:func:`collect_evidence` runs the experiment suite through the library -- the case
study with Section 10's audit of both plants, the tau, Gamma and k sweeps, the
analytic ultimate-bound radius against the simulated error, the robust
modifications, Section 6's failure modes and, when the ports are there, the
four-language comparison -- and returns an :class:`Evidence`: plain JSON data and
the figures as PNG.  The report (:mod:`adaptive_audit.report`) only renders it.

Results are cached in ``cache_dir`` under a key made of the settings and the
code's fingerprint (the library's and the ports' sources and the numerical
libraries' versions), so a rebuild with nothing changed runs no experiment.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import math
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from adaptive_audit.audit import ASSUMPTIONS, SCREENS, StructuralAudit, audit_plant, screen_audit
from adaptive_audit.configuration import Configuration, Scenario
from adaptive_audit.experiments import run_case_study
from adaptive_audit.metrics import (
    final_parameter_error,
    residual_bound,
    rms_tracking_error,
    steady_state_error,
    ultimate_bound_radius,
)
from adaptive_audit.report.settings import ReportSettings
from adaptive_audit.simulate import Trajectory, simulate_batch

__all__ = ["Evidence", "ExperimentError", "STEPS", "collect_evidence", "code_fingerprint",
           "ROBUST_MODIFICATIONS"]

#: Cache format; bump when the layout of :class:`Evidence` changes.
CACHE_FORMAT = 2

#: The robust modifications compared, name to configuration changes (Section 5).
ROBUST_MODIFICATIONS: tuple[tuple[str, dict[str, float]], ...] = (
    ("none", {}),
    ("leakage sigma = 0.2", {"leakage": 0.2}),
    ("leakage sigma = 1.0", {"leakage": 1.0}),
    ("e-modification 1.0", {"e_modification": 1.0}),
    ("projection |theta_hat_i| <= 0.5", {"projection_bound": 0.5}),
    ("dead zone 0.05", {"dead_zone": 0.05}),
)

#: Versions that can change a number, recorded and part of the cache key.
_PACKAGES = ("numpy", "scipy", "matplotlib")

Progress = Callable[[str], None]


class ExperimentError(RuntimeError):
    """An experiment of the suite raised; names the step and the cause."""

    def __init__(self, step: str, cause: BaseException) -> None:
        super().__init__(f"experiment `{step}` failed: {type(cause).__name__}: {cause}")
        self.step = step


@dataclass(frozen=True)
class Evidence:
    """What the report quotes: numbers, tables and figures of one build.

    Attributes
    ----------
    settings : dict
        :meth:`ReportSettings.as_dict` of the run.
    data : dict
        Per section (``plants``, ``sweeps``, ``ultimate_bound``,
        ``modifications``, ``failure_modes``, ``ports``), JSON-ready.
    figures : dict of str to str
        Figure name to base64-encoded PNG.
    meta : dict
        Versions, solver, fingerprint, when the experiments ran and how long.
    """

    settings: dict[str, Any]
    data: dict[str, Any]
    figures: dict[str, str]
    meta: dict[str, Any]

    def to_json(self) -> str:
        return json.dumps({"format": CACHE_FORMAT, **dataclasses.asdict(self)},
                          allow_nan=False, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Evidence:
        payload = json.loads(text)
        if payload.pop("format", None) != CACHE_FORMAT:
            raise ValueError("cache entry of another format")
        return cls(**payload)


# -- helpers ---------------------------------------------------------------------------------


def _finite(value: float | None) -> float | None:
    """JSON has no inf or NaN; they become ``None`` (rendered as a dash)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def code_fingerprint() -> str:
    """SHA-256 over the package's files (the library, its templates and the ports'
    sources, which are package data) and the numerical libraries' versions."""
    digest = hashlib.sha256()
    root = Path(__file__).resolve().parent
    for path in sorted(p for p in root.rglob("*") if p.is_file()
                       and "__pycache__" not in p.parts):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    for name in _PACKAGES:
        digest.update(f"{name}={metadata.version(name)}".encode())
    return digest.hexdigest()


def _reading_data(m: Any) -> dict[str, Any]:
    return {"name": m.name, "value": _finite(m.value), "threshold": m.threshold,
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
                     "evidence": {k: (_finite(v) if isinstance(v, float) else v)
                                  for k, v in a.evidence.items()}}
                    for a in audit.answers],
        "monitors": [_reading_data(m) for m in audit.monitors],
        "simulation_evidence": [_reading_data(m) for m in audit.simulation_evidence],
        "window": {"start": ident.start, "end": ident.end},
        "identified_theta": [_finite(v) for v in ident.theta],
        "rms_error": rms_tracking_error(run),
        "theta_hat_final": [float(v) for v in run.theta_hat_final],
        "final_parameter_error": _finite(final_parameter_error(run)),
        "residual_sup": _finite(residual_bound(run)),
        "residual_sup_window": _finite(residual_bound(run, window)),
        "steady_state_error": _finite(steady_state_error(run, window)),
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
    return {"value": _finite(reading.value), "flagged": reading.flagged}


# -- the steps -------------------------------------------------------------------------------


def _case_study(settings: ReportSettings, state: dict[str, Any],
                progress: Progress | None = None) -> None:
    from adaptive_audit import plotting

    case = run_case_study(settings.configuration)
    audits = {s.value: audit_plant(settings.configuration, s, thresholds=settings.thresholds,
                                   trajectory=run)
              for s, run in ((Scenario.MATCHED, case.matched), (Scenario.HIDDEN, case.hidden))}
    state["audits"] = audits  # in memory only, for the later steps
    state["data"]["plants"] = {name: _audit_data(a) for name, a in audits.items()}
    state["data"]["assumptions"] = _register(audits)
    pair = [case.matched, case.hidden]
    for name, draw in (("tracking", plotting.plot_tracking),
                       ("estimates", plotting.plot_estimates),
                       ("residual", plotting.plot_residual)):
        fig, ax = plotting.figure(size=(8.0, 3.6))
        draw(pair, ax)
        state["figures"][name] = plotting.png_base64(fig)


def _audited_batch(configs: list[Configuration], scenario: Scenario,
                   settings: ReportSettings) -> list[tuple[Trajectory, StructuralAudit]]:
    runs = simulate_batch(configs, scenario)
    return [(run, audit_plant(scenario=scenario, thresholds=settings.thresholds,
                              trajectory=run)) for run in runs]


def _member(run: Trajectory, audit: StructuralAudit) -> dict[str, Any]:
    return {"rms_error": _finite(rms_tracking_error(run)),
            "lag": _monitor(audit, "input-channel lag"),
            "exogenous": _monitor(audit, "exogenous residual"),
            "drift": _monitor(audit, "estimate drift"),
            "conclusion": audit.conclusion.value,
            "failed_assumptions": list(audit.failed_assumptions),
            "justified": audit.justified, "diverged": run.diverged}


def _remedies(settings: ReportSettings, state: dict[str, Any],
              progress: Progress | None = None) -> None:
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
    baseline = state["audits"][Scenario.HIDDEN.value]  # the case study's, not run again
    window_start = baseline.identification.start

    def tail_peak(time: np.ndarray, error: np.ndarray) -> float:
        return _finite(float(np.nanmax(np.abs(error[time >= window_start - 1e-9]))))

    base_run = baseline.trajectory
    rows.append({"name": "as designed", "tau": hidden.actuator_time_constant,
                 "rms_error": _finite(rms_tracking_error(base_run)),
                 "window_peak_error": tail_peak(base_run.time, base_run.error),
                 "conclusion": baseline.conclusion.value,
                 "failed_assumptions": list(baseline.failed_assumptions)})
    fast_tau = settings.thresholds.bandwidth_ratio / cfg.feedback_gain
    fast = audit_plant(cfg.replace(actuator_time_constant=fast_tau), Scenario.HIDDEN,
                       thresholds=settings.thresholds)
    rows.append({"name": "actuator with k tau = " f"{settings.thresholds.bandwidth_ratio:g}",
                 "tau": fast_tau, "rms_error": _finite(rms_tracking_error(fast.trajectory)),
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
                     "rms_error": _finite(float(np.sqrt(np.nanmean(error**2)))),
                     "window_peak_error": tail_peak(aware.time, error),
                     "conclusion": "not audited (another controller)",
                     "failed_assumptions": []})
    state["data"]["remedies"] = {"rows": rows, "backstepping_run": lesson_signals,
                                 "window_start": window_start}


def _calibration(settings: ReportSettings, state: dict[str, Any],
                 progress: Progress | None = None) -> None:
    """The thresholds' calibration on matched plants, and screens on unseen plants."""
    from adaptive_audit import plotting
    from adaptive_audit.monitors import calibrate_monitors

    calibration = calibrate_monitors(settings.configuration)
    th = settings.thresholds
    state["data"]["calibration"] = {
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
            progress(f"  screen {index}/{len(SCREENS)}: 20 randomized {kind} plants")
        rows = screen_audit(kind, 20, seed=calibration.seed + 1, config=settings.configuration,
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
    state["data"]["screens"] = screens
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
    state["figures"]["screens"] = plotting.png_base64(fig)


def _tau_sweep(settings: ReportSettings, state: dict[str, Any],
               progress: Progress | None = None) -> None:
    from adaptive_audit import plotting

    cfg = settings.configuration
    taus = list(settings.tau_values)
    members = _audited_batch([cfg.replace(actuator_time_constant=t) for t in taus],
                             Scenario.HIDDEN, settings)
    rows = [{"tau": t, "k_tau": cfg.feedback_gain * t, **_member(run, audit)}
            for t, (run, audit) in zip(taus, members)]
    state["data"].setdefault("sweeps", {})["tau"] = rows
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
    state["figures"]["tau_sweep"] = plotting.png_base64(fig)


def _gamma_sweep(settings: ReportSettings, state: dict[str, Any],
                 progress: Progress | None = None) -> None:
    from adaptive_audit import plotting

    cfg = settings.configuration
    scales = list(settings.gamma_scales)
    configs = [cfg.replace(gamma1=cfg.gamma1 * s, gamma2=cfg.gamma2 * s) for s in scales]
    table = {s.value: _audited_batch(configs, s, settings) for s in Scenario}
    rows = []
    for index, scale in enumerate(scales):
        row: dict[str, Any] = {"scale": scale, "gamma1": configs[index].gamma1,
                               "gamma2": configs[index].gamma2}
        for name, members in table.items():
            run, audit = members[index]
            row[name] = {**_member(run, audit),
                         "final_parameter_error": _finite(
                             float(np.linalg.norm(run.parameter_error[run.finite][-1])))}
        rows.append(row)
    state["data"].setdefault("sweeps", {})["gamma"] = rows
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
    state["figures"]["gamma_sweep"] = plotting.png_base64(fig)


def _bound_check(run: Trajectory, window: float, a_priori: float) -> dict[str, Any]:
    """Section 5's radius for the measured steady residual, checked along ``run``.

    ``rho = Delta_bar / k`` (Young's inequality at eps* = k) is where the upper
    bound on V' turns negative; it is sufficient, not a prediction of the steady
    error (Problem 2).  The check is that the simulated V' (by central
    differences of V, independent of the identity) is negative wherever
    ``|e| > rho``; also reported: the peak ``|e|`` and the share of the window
    spent inside ``rho``.
    """
    k = run.config.feedback_gain
    steady_bound = a_priori
    measured = residual_bound(run, window)
    radius = ultimate_bound_radius(steady_bound, k) if math.isfinite(steady_bound) else math.inf
    tail = run.finite & (run.time >= run.time[-1] - window)
    rate = np.gradient(run.lyapunov[run.finite], run.time[run.finite])
    outside = np.abs(run.error[run.finite]) > radius
    outside &= tail[run.finite]
    inside_share = float(np.mean(np.abs(run.error[tail]) <= radius)) if tail.any() else 0.0
    return {"residual_bound": _finite(steady_bound), "radius": _finite(radius),
            "measured_residual": _finite(measured),
            "steady_state_error": _finite(steady_state_error(run, window)),
            "inside_share": inside_share,
            "max_rate_outside": _finite(float(rate[outside].max())) if outside.any() else None,
            # with no sample outside rho the check is vacuous: None, shown as "n/a"
            "decreasing_outside": bool(np.all(rate[outside] <= 1e-6)) if outside.any()
            else None}


def _gain_sweep(settings: ReportSettings, state: dict[str, Any],
                progress: Progress | None = None) -> None:
    from adaptive_audit import plotting

    cfg = settings.configuration
    window = settings.thresholds.window or 2 * math.pi / cfg.reference_frequency
    gains = list(settings.feedback_gains)
    configs = [cfg.replace(feedback_gain=k) for k in gains]
    table = {s.value: _audited_batch(configs, s, settings) for s in Scenario}
    rows, bound_rows = [], []
    for index, k in enumerate(gains):
        row: dict[str, Any] = {"k": k}
        for name, members in table.items():
            run, audit = members[index]
            row[name] = _member(run, audit)
            bound_rows.append({"index": len(bound_rows), "plant": name,
                               "label": Scenario(name).label, "k": k,
                               **_bound_check(run, window,
                                              audit.answers[4].evidence["a_priori_bound"])})
        rows.append(row)
    state["data"].setdefault("sweeps", {})["gain"] = rows
    state["data"]["ultimate_bound"] = {"window": window, "rows": bound_rows}
    fig, axes = plotting.figure(1, 2, size=(8.0, 3.4))
    for name in table:
        axes[0].loglog(gains, [r[name]["rms_error"] or np.nan for r in rows], "o-",
                       label=Scenario(name).label)
    hidden = [b for b in bound_rows if b["plant"] == "hidden"]
    axes[1].loglog(gains, [b["radius"] or np.nan for b in hidden], "o-",
                   label="rho = Delta_bar / k, a-priori Delta_bar")
    axes[1].loglog(gains, [b["steady_state_error"] or np.nan for b in hidden], "s-",
                   label="max |e|, simulated")
    axes[0].set(xlabel="feedback gain k", ylabel="RMS tracking error", title="Tracking")
    axes[1].set(xlabel="feedback gain k", ylabel=f"last {window:g} s",
                title="Hidden plant: ultimate bound")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small")
    state["figures"]["gain_sweep"] = plotting.png_base64(fig)


def _modifications(settings: ReportSettings, state: dict[str, Any],
                   progress: Progress | None = None) -> None:
    cfg = settings.configuration
    rows = []
    for name, changes in ROBUST_MODIFICATIONS:
        row: dict[str, Any] = {"name": name}
        for scenario in Scenario:
            variant = cfg.replace(**changes)
            audit = audit_plant(variant, scenario, thresholds=settings.thresholds)
            run = audit.trajectory
            row[scenario.value] = {
                **_member(run, audit),
                "max_estimate": _finite(float(np.nanmax(np.abs(run.theta_hat)))),
                "final_parameter_error": _finite(
                    float(np.linalg.norm(run.parameter_error[run.finite][-1])))}
        rows.append(row)
    state["data"]["modifications"] = rows


def _failure_modes(settings: ReportSettings, state: dict[str, Any],
                   progress: Progress | None = None) -> None:
    from adaptive_audit.report.failure_table import measure_failure_modes

    state["data"]["failure_modes"] = [
        {**dataclasses.asdict(row), "figures": {k: _finite(v) for k, v in row.figures.items()}}
        for row in measure_failure_modes()]


def _ports(settings: ReportSettings, state: dict[str, Any],
           progress: Progress | None = None) -> None:
    from adaptive_audit.ports import PORTS, compare_ports, port_configuration, select_ports

    if settings.ports == "none":
        state["data"]["ports"] = {"ran": False, "reason": "not asked for ([report] ports = "
                                                          "\"none\")"}
        return
    try:
        port_configuration(settings.configuration)
    except ValueError as error:
        state["data"]["ports"] = {"ran": False, "reason": str(error)}
        return
    ports = PORTS if settings.ports == "auto" else select_ports(list(settings.ports))

    def report(result: Any, done: int, total: int) -> None:
        if progress is not None:
            progress(f"  port {done}/{total}: {result.language}: {result.status} "
                     f"in {result.seconds:.1f} s")

    comparison = compare_ports(settings.configuration, ports, progress=report)
    payload = comparison.as_dict()
    state["data"]["ports"] = {"ran": True, "library": payload["library"],
                              "ports": payload["ports"]}


#: The suite, in the report's order: ``(name, function)``.
STEPS: tuple[tuple[str, Callable[..., None]], ...] = (
    ("case study and audit", _case_study),
    ("monitor calibration and screens", _calibration),
    ("recommended changes, measured", _remedies),
    ("tau sweep", _tau_sweep),
    ("adaptation-gain sweep", _gamma_sweep),
    ("feedback-gain sweep and ultimate bound", _gain_sweep),
    ("robust modifications", _modifications),
    ("failure modes", _failure_modes),
    ("four-language comparison", _ports),
)


def _versions() -> dict[str, str]:
    versions = {"adaptive-audit": metadata.version("adaptive-audit"),
                "python": platform.python_version()}
    for name in (*_PACKAGES, "jinja2", "weasyprint"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def _run_suite(settings: ReportSettings, progress: Progress | None, fingerprint: str
               ) -> Evidence:
    state: dict[str, Any] = {"data": {}, "figures": {}}
    started = time.perf_counter()
    timings = {}
    for index, (name, step) in enumerate(STEPS, start=1):
        if progress is not None:
            progress(f"[{index}/{len(STEPS)}] {name} ...")
        begun = time.perf_counter()
        try:
            step(settings, state, progress)
        except Exception as error:  # any failure of an experiment stops the build
            raise ExperimentError(name, error) from error
        timings[name] = time.perf_counter() - begun
        if progress is not None:
            progress(f"[{index}/{len(STEPS)}] {name}: done in {timings[name]:.1f} s")
    cfg = settings.configuration
    meta = {"versions": _versions(), "fingerprint": fingerprint,
            "solver": {"method": cfg.method, "rtol": cfg.rtol, "atol": cfg.atol,
                       "dt": cfg.dt, "final_time": cfg.final_time},
            "ran_at": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "seconds": time.perf_counter() - started, "timings": timings}
    return Evidence(settings.as_dict(), state["data"], state["figures"], meta)


def cache_key(settings: ReportSettings, fingerprint: str | None = None) -> str:
    """The cache entry's name: settings and code fingerprint, hashed."""
    text = json.dumps({"settings": settings.as_dict(),
                       "code": fingerprint or code_fingerprint(),
                       "format": CACHE_FORMAT}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def collect_evidence(settings: ReportSettings | None = None, *,
                     cache_dir: str | Path | None = None, fresh: bool = False,
                     progress: Progress | None = None) -> tuple[Evidence, bool]:
    """Run the experiment suite, or load it from the cache.

    Parameters
    ----------
    settings : ReportSettings, optional
        The embedded defaults when omitted.
    cache_dir : path, optional
        Where cached evidence lives; no caching when omitted.
    fresh : bool
        Rerun even when a cache entry matches.
    progress : callable, optional
        Called with one line of text per step started and finished.

    Returns
    -------
    (Evidence, bool)
        The evidence and whether it came from the cache.

    Raises
    ------
    ExperimentError
        If an experiment raises; nothing is cached then.
    """
    chosen = settings or ReportSettings()
    fingerprint = code_fingerprint()
    entry = (Path(cache_dir) / f"evidence-{cache_key(chosen, fingerprint)}.json"
             if cache_dir else None)
    if entry is not None and not fresh and entry.is_file():
        try:
            evidence = Evidence.from_json(entry.read_text(encoding="utf-8"))
        except (ValueError, TypeError, OSError):
            evidence = None  # a damaged or foreign entry: run again and overwrite it
        if evidence is not None:
            if progress is not None:
                progress(f"reusing cached results ({entry.name}); --fresh reruns them")
            return evidence, True
    evidence = _run_suite(chosen, progress, fingerprint)
    if entry is not None:
        from adaptive_audit.export import write_text_atomically

        entry.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomically(entry, evidence.to_json())
        _prune(entry.parent, keep=entry)
    return evidence, False


#: Cache entries kept in one directory (one per settings file and code version).
CACHE_ENTRIES = 8


def _prune(folder: Path, keep: Path) -> None:
    """Delete all but the newest :data:`CACHE_ENTRIES` entries (never ``keep``)."""
    entries = sorted(folder.glob("evidence-*.json"), key=lambda p: p.stat().st_mtime,
                     reverse=True)
    for stale in entries[CACHE_ENTRIES:]:
        if stale != keep:
            stale.unlink(missing_ok=True)

