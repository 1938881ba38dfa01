"""The audit of one plant: Section 10's seven questions answered, and the verdict.

:func:`audit_plant` reads the online monitors (the verdict rests on them), computes
the simulation-only evidence that explains them, and names the failed assumption;
see :mod:`adaptive_audit.audit` for what each kind of evidence means.
"""

from __future__ import annotations

import math

import numpy as np

from adaptive_audit.audit.budget import lyapunov_budget
from adaptive_audit.audit.findings import (
    QUESTIONS,
    RESOLVED,
    ROUNDING,
    AuditAnswer,
    MonitorReading,
    StructuralAudit,
    Verdict,
)
from adaptive_audit.audit.thresholds import AuditThresholds
from adaptive_audit.configuration import Configuration, Scenario
from adaptive_audit.formatting import rounded
from adaptive_audit.metrics import residual_bound, steady_state_error, ultimate_bound_radius
from adaptive_audit.models import regressor
from adaptive_audit.monitors import (
    FILTER_BANDWIDTH,
    audit_horizon,
    estimate_drift,
    identify_plant,
    window_samples,
)
from adaptive_audit.simulate import Trajectory, simulate

__all__ = ["audit_plant"]


def _reading(name: str, value: float, threshold: float, above: bool, meaning: str,
             units: str, online: bool = True) -> MonitorReading:
    flagged = (not value <= threshold) if above else (not value >= threshold)
    return MonitorReading(name, float(value), float(threshold), bool(flagged), meaning, units,
                          online)


def audit_plant(config: Configuration | None = None,
                scenario: Scenario | str = Scenario.MATCHED, *,
                thresholds: AuditThresholds | None = None,
                trajectory: Trajectory | None = None) -> StructuralAudit:
    """Answer Section 10's seven questions for one plant under the lesson's controller.

    Parameters
    ----------
    config : Configuration, optional
        The plant, controller and run (the lesson's defaults when omitted).  When
        the run is shorter than the settling time plus one reference period, the
        audit simulates the longer run it needs and says so in ``notes``.
    scenario : Scenario or {"matched", "hidden"}
        Which plant the controller drives.
    thresholds : AuditThresholds, optional
        The limits judged against (defaults when omitted).
    trajectory : Trajectory, optional
        A run of exactly this configuration and scenario, to avoid simulating again.

    Returns
    -------
    StructuralAudit

    Raises
    ------
    ValueError
        If ``trajectory`` does not match ``config`` or ``scenario``, or is too short
        for the monitors' window (the message says how long it must be).
    """
    scenario = Scenario.parse(scenario)
    limits = thresholds or AuditThresholds()
    notes: list[str] = []
    if trajectory is not None:
        run = trajectory
        if config is not None and run.config != config.resolved(scenario):
            raise ValueError("`trajectory` was not simulated with `config`; "
                             "pass one or the other.")
        if run.scenario is not scenario:
            raise ValueError(f"`trajectory` is of the {run.scenario.value} plant, "
                             f"not {scenario.value}.")
    else:
        base = config or Configuration()
        horizon = audit_horizon(base, limits.settling_time, limits.window)
        if horizon > base.final_time + 1e-9:
            notes.append(f"the audit ran {horizon:.3g} s instead of {base.final_time:g} s, to "
                         f"hold {limits.settling_time:g} s of settling and one reference "
                         "period")
            run = simulate(base.replace(final_time=horizon), scenario)
        else:
            run = simulate(base, scenario)
    cfg = run.config
    hidden = scenario is Scenario.HIDDEN
    basis = ", ".join(cfg.basis)

    # -- online evidence: the monitors ------------------------------------------------
    ident = identify_plant(run, window=limits.window, settling=limits.settling_time,
                           bandwidth=FILTER_BANDWIDTH)
    drift = estimate_drift(run, ident.start)
    length = ident.end - ident.start
    monitors = (
        _reading("input-channel lag", ident.lag_ratio, limits.bandwidth_ratio, True,
                 "k tau_hat: the first-order lag identified between u_c and x' "
                 "(0 in the model class)", ""),
        _reading("exogenous residual", ident.unexplained, limits.unexplained_residual, True,
                 "RMS of the filtered x' that neither the basis, u_c nor a lag explains",
                 "x/s"),
        _reading("estimate drift", drift, limits.drift, True,
                 "trend of theta_hat in V's metric, sqrt(sum slope_i^2 / gamma_i)", "x/s"),
        _reading("excitation", ident.excitation, limits.excitation, False,
                 "smallest eigenvalue of the identification's correlation matrix "
                 "(below it the monitors cannot judge)", ""),
    )
    lag, exogenous, drifting, excitation = monitors

    # -- simulation-only evidence -----------------------------------------------------
    budget = lyapunov_budget(run)
    whole = residual_bound(run)
    steady = residual_bound(run, length)
    ratio = cfg.feedback_gain * cfg.actuator_time_constant if hidden else 0.0
    tail = window_samples(run, ident.start)
    command = run.commanded_input
    command_rate = np.gradient(command[run.finite], run.time[run.finite])[
        tail[run.finite]] if tail.any() else np.array([math.nan])
    psi_peak = float(np.max(np.abs(regressor(
        (cfg.unmodeled_term,), np.linspace(-limits.state_domain, limits.state_domain, 401))[0])))
    a_priori = ((cfg.actuator_time_constant * float(np.max(np.abs(command_rate)))
                 if hidden else 0.0)
                + abs(cfg.disturbance_amplitude or 0.0)
                + abs(cfg.unmodeled_coefficient) * psi_peak)
    radius = ultimate_bound_radius(a_priori, cfg.feedback_gain) if math.isfinite(a_priori) \
        else math.inf
    peak_state = float(np.nanmax(np.abs(run.x)))
    in_domain = peak_state <= limits.state_domain and not run.diverged
    peak_command = float(np.nanmax(np.abs(command)))
    simulation = (
        _reading("Lyapunov budget defect", budget.defect, limits.identity_defect, True,
                 "|V(T) - V(0) - (the integrated terms of V')| / V(0)", "", online=False),
        _reading("true k tau", ratio, limits.bandwidth_ratio, True,
                 "k times the actuator's time constant", "", online=False),
        _reading("sup |Delta| in the window", steady, a_priori if a_priori > 0 else 0.0,
                 True, "the measured residual against the a-priori bound "
                 "tau sup|u_c'| + |A_d| + |c| sup|psi|", "x/s", online=False),
    )

    # -- every part of the plant the model leaves out ---------------------------------
    active = [name for name, on in (("leakage", cfg.leakage > 0),
                                    ("e-modification", cfg.e_modification > 0),
                                    ("dead zone", cfg.dead_zone > 0),
                                    ("projection", cfg.projection_bound is not None)) if on]
    outside, terms = [], []
    if hidden:
        outside.append(f"the actuator tau z' = -z + u_c (tau = {cfg.actuator_time_constant:g} s)")
        terms.append("(z - u_c)")
    if cfg.disturbance_amplitude:
        outside.append(f"d(t) = {cfg.disturbance_amplitude:g} "
                       f"sin({cfg.disturbance_frequency:g} t)")
        terms.append("d(t)")
    if cfg.unmodeled_coefficient:
        outside.append(f"the term {cfg.unmodeled_coefficient:g} {cfg.unmodeled_term} outside "
                       "the basis")
        terms.append(f"{cfg.unmodeled_coefficient:g} {cfg.unmodeled_term}")
    if cfg.noise_amplitude:
        outside.append(f"sensor noise of RMS {cfg.noise_amplitude:g}")
    window_text = f"[{ident.start:.3g}, {ident.end:.3g}] s"

    answers = (
        AuditAnswer(1, QUESTIONS[0],
                    f"Known: the regressor phi(x) = [{basis}], the unit input gain, and r, r'. "
                    f"Unknown: theta1, theta2 (true {cfg.theta1:g}, {cfg.theta2:g}; identified "
                    f"online over {window_text} as {ident.theta[0]:.3g}, {ident.theta[1]:.3g})."
                    + (f" Outside the model (simulation only): {'; '.join(outside)}."
                       if outside else " Nothing lies outside the model."),
                    {"theta1": cfg.theta1, "theta2": cfg.theta2, "basis": basis,
                     "theta1_identified": ident.theta[0], "theta2_identified": ident.theta[1]}),
        AuditAnswer(2, QUESTIONS[1],
                    "theta^T phi(x) enters x' through the input's own channel (matched)."
                    + (" The actuator lag z - u_c enters the same channel, but through a "
                       "state of its own, which raises the relative degree to two."
                       if hidden else "")
                    + (" d(t) enters x' additively." if cfg.disturbance_amplitude else ""),
                    {"matched_channel": True, "dynamic_mismatch": hidden}),
        AuditAnswer(3, QUESTIONS[2],
                    "theta^T phi - theta_hat^T phi = theta_tilde^T phi, cancelled by "
                    "theta_hat' = Gamma phi e. Along this run (simulation only) "
                    f"V(T) - V(0) = {budget.change:.3g}: dissipation -{budget.dissipation:.3g}, "
                    f"the residual's work int e Delta = {budget.residual_work:.3g}, the noise's "
                    f"{budget.noise_work:.3g}, what the law adds beyond the cancellation "
                    f"{rounded(budget.modification_work, '.3g', floor=ROUNDING)}; the two "
                    "sides' difference relative to V(0) is "
                    f"{rounded(budget.defect, '.2g', floor=RESOLVED)}.",
                    {"identity_defect": budget.defect, "residual_work": budget.residual_work,
                     "modification_work": budget.modification_work,
                     "noise_work": budget.noise_work}),
        AuditAnswer(4, QUESTIONS[3],
                    (f"Delta = {' + '.join(terms)}" if terms else
                     "None in the plant: Delta = 0")
                    + (f" (and sensor noise of RMS {cfg.noise_amplitude:g} on the measured x, "
                       "which the controller sees but Delta does not hold)"
                       if cfg.noise_amplitude else "")
                    + f". Online over {window_text}: an input-channel lag k tau_hat = "
                    f"{rounded(ident.lag_ratio, '.2g', floor=RESOLVED)} and an exogenous residual "
                    f"of RMS {rounded(ident.unexplained, '.3g', floor=RESOLVED)}. Simulation "
                    f"only: sup |Delta| = {whole:.3g} over "
                    f"the run, {steady:.3g} in the window.",
                    {"residual_sup": whole, "residual_sup_window": steady,
                     "lag_ratio": ident.lag_ratio, "unexplained": ident.unexplained}),
        AuditAnswer(5, QUESTIONS[4],
                    f"Assumed before the run: Delta_bar = tau sup|u_c'| + |A_d| + |c| sup|psi| "
                    f"= {a_priori:.3g} on |x| <= {limits.state_domain:g} (the instructor's "
                    f"domain), so Section 5 gives rho = Delta_bar / k = {radius:.3g} for e "
                    "only: V' < 0 outside the slab |e| <= rho, which leaves theta_tilde free "
                    "to drift without a robust modification. "
                    f"In the window max |e| = {steady_state_error(run, length):.3g} and "
                    f"sup |Delta| = {steady:.3g}"
                    + (" (within the assumed bound)." if steady <= a_priori + 1e-12
                       else " (ABOVE the assumed bound).")
                    + f" The run reached |x| = {peak_state:.3g} ("
                    + ("inside" if in_domain else "outside") + " the domain).",
                    {"a_priori_bound": a_priori, "ultimate_bound_radius": radius,
                     "peak_state": peak_state, "in_domain": in_domain,
                     "steady_state_error": steady_state_error(run, length)}),
        AuditAnswer(6, QUESTIONS[5],
                    ("Active robust modifications: " + ", ".join(active) + "."
                     if active else "No robust modification is active.")
                    + f" Peak |u_c| = {peak_command:.3g} against an actuator limit of "
                    f"{limits.actuator_limit:g}."
                    + f" Online k tau_hat = {rounded(ident.lag_ratio, '.2g', floor=RESOLVED)} "
                    "against the fast-actuator "
                    f"rule k tau <= {limits.bandwidth_ratio:g}"
                    + (f" (true k tau = {ratio:.2g}, simulation only)." if hidden else ".")
                    + (f" Sensor noise RMS {cfg.noise_amplitude:g} reaches u_c multiplied by k."
                       if cfg.noise_amplitude else ""),
                    {"robust_modifications": ", ".join(active) or "none",
                     "peak_command": peak_command,
                     "within_actuator_limit": peak_command <= limits.actuator_limit,
                     "k_tau": ratio, "k_tau_identified": ident.lag_ratio,
                     "tau_identified": ident.lag}),
        AuditAnswer(7, QUESTIONS[6],
                    f"Online over {window_text}: "
                    + "; ".join(f"{m.name} {m.shown()} (threshold {m.threshold:.2g}: "
                                + ("flagged" if m.flagged else "quiet") + ")"
                                for m in monitors) + ".",
                    {m.name: m.value for m in monitors}),
    )

    revise, robust, failed = [], [], []
    if excitation.flagged:
        revise.append(f"the loop is not exciting enough to test the model class "
                      f"(excitation {excitation.value:.2g} < {excitation.threshold:g})")
    if lag.flagged:
        revise.append(f"the input channel has a lag the model does not hold (online k tau_hat "
                      f"= {lag.value:.2g} > {lag.threshold:g}: an actuator state raises the "
                      "relative degree)")
        failed.append(1)
    if not in_domain:
        revise.append(f"the state left the stated domain (|x| reached {peak_state:.3g})")
        failed.append(8)
    if peak_command > limits.actuator_limit:
        revise.append(f"the command exceeds the actuator limit ({peak_command:.3g} > "
                      f"{limits.actuator_limit:g})")
        failed.append(8)
    if exogenous.flagged:
        robust.append(f"an exogenous input the model does not hold is present (a disturbance, "
                      f"noise or a term outside the basis: residual RMS {exogenous.value:.3g} > "
                      f"{exogenous.threshold:.2g})")
        failed.append(5)
    if drifting.flagged:
        # A symptom with two causes -- slow learning in a matched plant, or estimates
        # pushed by a residual -- so it explains, and the verdict rests on the causes.
        notes.append(f"the estimates are still moving ({drifting.value:.3g} > "
                     f"{drifting.threshold:.2g} x/s): slow learning, or drift under a "
                     "residual")
    if revise:
        conclusion = Verdict.REVISE
    elif robust:
        conclusion = Verdict.ROBUST
        if active:
            notes.append("active robust modification: " + ", ".join(active))
    else:
        conclusion = Verdict.JUSTIFIED
    return StructuralAudit(scenario, cfg, limits, answers, monitors, conclusion,
                           tuple(revise + robust), tuple(sorted(set(failed))), ident, budget,
                           simulation, run, tuple(notes))


#: The plants :func:`screen_audit` can draw: name -> (scenario, changes, what failed).
