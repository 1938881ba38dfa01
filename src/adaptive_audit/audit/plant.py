"""The audit of one plant: Section 10's seven questions answered, and the verdict.

:func:`audit_plant` reads the online monitors (the verdict rests on them), computes
the simulation-only evidence that explains them, and names the failed assumption;
see :mod:`adaptive_audit.audit` for what each kind of evidence means.
"""

from __future__ import annotations

import math
from dataclasses import replace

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
from adaptive_audit.monitors.hypotheses import IMPROVEMENT, compare_hypotheses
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
        the run is shorter than the settling time plus the monitors' window (four
        reference periods), the audit simulates the longer run it needs and says so
        in ``notes``.
    scenario : Scenario or {"matched", "hidden"}
        Which plant the controller drives.
    thresholds : AuditThresholds, optional
        The limits judged against (defaults when omitted).
    trajectory : Trajectory, optional
        A run of exactly this configuration and scenario, to avoid simulating again
        (a run too short for the window is simulated again, longer, with a note).

    Returns
    -------
    StructuralAudit

    Raises
    ------
    ValueError
        If ``trajectory`` does not match ``config`` or ``scenario``.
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
        horizon = audit_horizon(run.config, limits.settling_time, limits.window)
        if horizon > float(run.time[-1]) + 1e-9:
            notes.append(f"the audit ran {horizon:.3g} s instead of the given "
                         f"{float(run.time[-1]):.3g} s, to hold {limits.settling_time:g} s "
                         "of settling and the monitors' window")
            run = simulate(run.config.replace(final_time=horizon), scenario)
    else:
        base = config or Configuration()
        horizon = audit_horizon(base, limits.settling_time, limits.window)
        if horizon > base.final_time + 1e-9:
            notes.append(f"the audit ran {horizon:.3g} s instead of {base.final_time:g} s, to "
                         f"hold {limits.settling_time:g} s of settling and the monitors' "
                         "window")
            run = simulate(base.replace(final_time=horizon), scenario)
        else:
            run = simulate(base, scenario)
    cfg = run.config
    hidden = scenario is Scenario.HIDDEN
    basis = ", ".join(cfg.basis)

    # -- online evidence: the monitors and the hypotheses ------------------------------
    ident = identify_plant(run, window=limits.window, settling=limits.settling_time,
                           bandwidth=FILTER_BANDWIDTH)
    drift = estimate_drift(run, ident.start)
    length = ident.end - ident.start
    diverged = run.diverged or not np.all(np.isfinite(run.x))
    compared = None if diverged else compare_hypotheses(
        run, material=limits.unexplained_residual, settling=limits.settling_time,
        bandwidth=FILTER_BANDWIDTH, window=limits.window)
    nan = math.nan
    lag_found = compared.found("lag") if compared else None
    tau_hat = compared.tau_hat if compared else nan
    k_tau_hat = cfg.feedback_gain * tau_hat
    monitors = (
        _reading("input-channel lag", k_tau_hat, limits.bandwidth_ratio, True,
                 "k tau_hat: the input lag (tau >= 0) fitted between u_c and x', exactly "
                 "where it explains the residual out of sample, else to first order "
                 "(0 in the model class)", ""),
        _reading("unexplained residual", compared.basis_held_out if compared else nan,
                 limits.unexplained_residual, True,
                 "held-out RMS of the filtered x' that the basis and u_c leave", "x/s"),
        _reading("estimate drift", drift, limits.drift, True,
                 "trend of theta_hat in V's metric, sqrt(sum slope_i^2 / gamma_i)", "x/s"),
        _reading("excitation", compared.excitation if compared else nan, limits.excitation,
                 False, "smallest eigenvalue of the basis columns' correlation matrix "
                 "(below it the run cannot test the model)", ""),
        _reading("lag excitation", compared.lag_excitation if compared else nan,
                 limits.excitation, False, "the same with the lag column: whether a lag "
                 "can be told from the basis", ""),
    )
    lag, residual_reading, drifting, excitation, lag_excitation = monitors
    lag_real = lag_found is not None or (
        compared is not None and not lag_excitation.flagged and compared.lag_explains)
    if lag.flagged and not lag_real:
        # the reading alone does not name a lag: it must explain part of the residual
        # out of sample (noise alone biases tau_hat without doing so), and be told
        # from the basis (else the verdict is inconclusive, below)
        lag = replace(lag, flagged=False)
        monitors = (lag, *monitors[1:])

    # -- simulation-only evidence -----------------------------------------------------
    budget = lyapunov_budget(run)
    whole = residual_bound(run)
    steady = residual_bound(run, length)
    ratio = cfg.feedback_gain * cfg.actuator_time_constant if hidden else 0.0
    tail = window_samples(run, limits.settling_time)
    command = run.commanded_input
    command_rate = np.gradient(command[run.finite], run.time[run.finite])[
        tail[run.finite]] if tail.any() else np.array([math.nan])
    rate_peak = float(np.max(np.abs(command_rate)))
    a_priori = limits.lag_bound * limits.command_rate_bound + limits.disturbance_bound
    radius = ultimate_bound_radius(a_priori, cfg.feedback_gain)
    measured = run.measured_x[run.finite]
    peak_state = float(np.nanmax(np.abs(measured))) if measured.size else math.inf
    in_domain = peak_state <= limits.state_domain and not run.diverged
    peak_command = float(np.nanmax(np.abs(command)))
    simulation = (
        _reading("Lyapunov budget defect", budget.defect, limits.identity_defect, True,
                 "|V(T) - V(0) - (the integrated terms of V')| / V(0)", "", online=False),
        _reading("true k tau", ratio, limits.bandwidth_ratio, True,
                 "k times the actuator's time constant", "", online=False),
        _reading("sup |Delta| over the run", whole, a_priori, True,
                 "the measured residual against the declared bound "
                 "Delta_bar = tau_max sup|u_c'| + d_max", "x/s", online=False),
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
    explained = ", then ".join(
        f"{c.label} (held-out RMS {_rms(c.held_out)})" for c in compared.selected) \
        if compared else ""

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
                    + f". Online over {window_text}: the basis leaves a residual of held-out "
                    f"RMS {rounded(residual_reading.value, '.3g', floor=RESOLVED)}"
                    + (f", explained by {explained}" if explained else "")
                    + f". Simulation only: sup |Delta| = {whole:.3g} over the run, "
                    f"{steady:.3g} in the window.",
                    {"residual_sup": whole, "residual_sup_window": steady,
                     "lag_ratio": k_tau_hat, "unexplained": residual_reading.value}),
        AuditAnswer(5, QUESTIONS[4],
                    f"Declared before the run: tau_max = {limits.lag_bound:g} s, sup|u_c'| <= "
                    f"{limits.command_rate_bound:g} after settling, d_max = "
                    f"{limits.disturbance_bound:g}, so Delta_bar = tau_max sup|u_c'| + d_max "
                    f"= {a_priori:.3g} on |x| <= {limits.state_domain:g} (the instructor's "
                    f"domain), and Section 5 gives rho = {radius:.3g} for e "
                    "only: V' < 0 outside the slab |e| <= rho, which leaves theta_tilde free "
                    "to drift without a robust modification. "
                    f"Online: sup|u_c'| after settling = {rate_peak:.3g}"
                    + (" (within the declared rate)." if rate_peak <= limits.command_rate_bound
                       else " (ABOVE the declared rate).")
                    + f" In the window max |e| = {steady_state_error(run, length):.3g}. "
                    f"Simulation only: sup |Delta| over the run = {whole:.3g}"
                    + (" (within the declared bound)." if whole <= a_priori
                       else " (ABOVE the declared bound).")
                    + f" The measured state reached |x + n| = {peak_state:.3g} ("
                    + ("inside" if in_domain else "outside") + " the domain).",
                    {"a_priori_bound": a_priori, "ultimate_bound_radius": radius,
                     "command_rate_peak": rate_peak, "bound_violated": not whole <= a_priori,
                     "peak_state": peak_state, "in_domain": in_domain,
                     "steady_state_error": steady_state_error(run, length)}),
        AuditAnswer(6, QUESTIONS[5],
                    ("Active robust modifications: " + ", ".join(active) + "."
                     if active else "No robust modification is active.")
                    + f" Peak |u_c| = {peak_command:.3g} against an actuator limit of "
                    f"{limits.actuator_limit:g}."
                    + f" Online k tau_hat = {rounded(k_tau_hat, '.2g', floor=RESOLVED)} "
                    "against the fast-actuator "
                    f"rule k tau <= {limits.bandwidth_ratio:g}"
                    + (f" (true k tau = {ratio:.2g}, simulation only)." if hidden else ".")
                    + (f" Sensor noise RMS {cfg.noise_amplitude:g} reaches u_c multiplied by k."
                       if cfg.noise_amplitude else ""),
                    {"robust_modifications": ", ".join(active) or "none",
                     "peak_command": peak_command,
                     "within_actuator_limit": peak_command <= limits.actuator_limit,
                     "k_tau": ratio, "k_tau_identified": k_tau_hat,
                     "tau_identified": tau_hat}),
        AuditAnswer(7, QUESTIONS[6],
                    f"Online over {window_text}: "
                    + "; ".join(f"{m.name} {m.shown()} (threshold {m.threshold:.2g}: "
                                + ("flagged" if m.flagged else "quiet") + ")"
                                for m in monitors) + ".",
                    {m.name: m.value for m in monitors}),
    )

    revise, inconclusive, robust, failed, exogenous = [], [], [], [], []
    fix: dict[str, str] = {}  # each reason's remedy
    limitations = [
        "an input at the reference's frequency in phase with x is absorbed into theta and "
        "leaves no residual: online data cannot tell the identified theta from the true one "
        "(Section 8)",
        f"the fit holds on the range the run visited (|x + n| <= {peak_state:.3g}): a term "
        "the basis reproduces there is not seen; a wider reference tests beyond it",
    ]
    if compared is not None and compared.held_out > limits.unexplained_residual:
        limitations.append(
            f"the residual no hypothesis explains (held-out RMS {_rms(compared.held_out)}) can "
            "hide a lag or a term that would lower it by less than the selection's "
            f"{IMPROVEMENT:.0%}: the rule is relative, so under noise a material structure "
            "can go unnamed")
    if compared is not None and math.isfinite(compared.lag_blind):
        limitations.append(
            f"a lag shorter than k tau = {cfg.feedback_gain * compared.lag_blind:.2g} "
            "leaves no material residual once the basis absorbs what it can (to first "
            "order): only the k tau_hat reading sees it, and with theta near 0 the basis "
            "can absorb a slower one")
    if not in_domain:
        revise.append(f"the state left the stated domain (|x + n| reached {peak_state:.3g} > "
                      f"{limits.state_domain:g})")
        fix[revise[-1]] = (
            "keep the reference inside the domain, or derive and calibrate the design for "
            "the range the plant visits (assumption 8)")
        failed.append(8)
    if peak_command > limits.actuator_limit:
        revise.append(f"the command exceeds the actuator limit ({peak_command:.3g} > "
                      f"{limits.actuator_limit:g})")
        fix[revise[-1]] = (
            "lower k or the reference's amplitude and rate, or put the limit into the design "
            "(an anti-windup or a saturated adaptive law)")
        failed.append(8)
    if compared is not None and excitation.flagged:
        inconclusive.append(
            f"the reference does not excite the basis (excitation {excitation.value:.2g} < "
            f"{excitation.threshold:g}): the direction "
            f"{_direction(compared.weakest_direction, cfg.basis)} is not seen; "
            + _exciting_reference(cfg, limits))
        fix[inconclusive[-1]] = (
            "rerun with a richer reference (above) before judging the model class")
    if compared is not None:
        # a weakly excited basis leaves theta ill-determined, not the held-out test of
        # a lag or a term: what explains the residual out of sample is still named
        lag_term = compared.found("lag")
        term = compared.found("term")
        sinusoid = compared.found("sinusoid")
        periodic = compared.found("periodic")
        if lag.flagged and periodic:
            # a lag's -tau u_c' is periodic at the same harmonics: with the periodic
            # input also needed, the two share the residual and cannot be told apart
            inconclusive.append(
                f"a lag (k tau_hat = {lag.value:.2g}) and an input at the reference's "
                "harmonics explain the residual only together, and under a one-frequency "
                "reference a lag's effect is periodic at the same harmonics (Section 8)")
            fix[inconclusive[-1]] = (
                "rerun with a reference of two frequencies that are not harmonics of each "
                "other, then audit again")
        elif lag.flagged:
            revise.append(f"the input channel has a lag the model does not hold (online "
                          f"k tau_hat = {lag.value:.2g} > {lag.threshold:g}: an actuator "
                          "state raises the relative degree)")
            fix[revise[-1]] = (
                "put the actuator into the model class (backstepping through "
                "tau z' = -z + u_c, notebook 04), or use an actuator fast enough for "
                f"k tau <= {limits.bandwidth_ratio:g}: tau <= "
                f"{limits.bandwidth_ratio / cfg.feedback_gain:.3g} s at k = {cfg.feedback_gain:g}")
            failed.append(1)
        elif lag_term:
            robust.append(f"a fast input-channel lag (k tau_hat = {lag.value:.2g} <= "
                          f"{lag.threshold:g}) leaves a material residual")
            fix[robust[-1]] = (
                "bound its share of Delta, tau_max sup|u_c'|, and add a robust "
                "modification (notebook 03)")
            exogenous.append(f"the fast lag's -tau u_c' (tau_hat = {tau_hat:.2g} s)")
        terms = [c for c in compared.selected if c.kind == "term"]
        if len(terms) == 1:
            revise.append(
                f"a term outside the basis: the residual is a function of x, best matched "
                f"by {_term(term)} (held-out RMS "
                f"{_rms(compared.basis_held_out)} -> {_rms(term.held_out)})")
            fix[revise[-1]] = (
                f"add {term.label} to the basis (or a function that spans it on "
                "the domain) and derive the design again; then rerun the audit")
            failed.append(5)
        elif terms:
            joint = " + ".join(_term(c) for c in terms)
            revise.append(
                f"a term outside the basis: the residual is a function of x that no single "
                f"shape of the dictionary matches; jointly {joint} (held-out RMS "
                f"{_rms(compared.basis_held_out)} -> {_rms(terms[-1].held_out)}), terms nearly "
                "collinear on the range visited, so the shape is not determined")
            fix[revise[-1]] = (
                "find the missing function of x from the plant's physics (these terms "
                "only approximate it on the range visited), add it to the basis and derive "
                "the design again; then rerun the audit")
            failed.append(5)
        if sinusoid:
            amplitude = math.hypot(*sinusoid.coefficients)
            exogenous.append(f"an exogenous input at {sinusoid.frequency:.3g} rad/s of "
                             f"amplitude {amplitude:.2g}")
            robust.append(f"an exogenous input at {sinusoid.frequency:.3g} rad/s "
                          f"(amplitude {amplitude:.2g}) is present, Delta of Section 6")
            fix[robust[-1]] = (
                "declare its bound d_max, check rho = Delta_bar / k (Section 5), and "
                "add a robust modification: sigma, e-modification or a dead zone "
                "(Section 6, notebook 03)")
        if periodic and not lag.flagged:
            inconclusive.append(
                "the residual is periodic at the reference's harmonics, and a free periodic "
                "input explains it better than a lag or a single term in x: an input at a "
                "harmonic of the reference and a structure outside the candidates read the "
                "same under a one-frequency reference (Section 8); rerun at a reference "
                "frequency that is not a harmonic ratio of the residual's, e.g. "
                f"{_other_frequency(cfg):.3g} rad/s")
            fix[inconclusive[-1]] = (
                "rerun at the reference frequency suggested, then audit again")
        if compared.held_out > limits.unexplained_residual:
            exogenous.append(f"a residual no hypothesis explains (held-out RMS "
                             f"{_rms(compared.held_out)})")
            robust.append(f"an exogenous residual of no single frequency (held-out RMS "
                          f"{_rms(compared.held_out)} > {limits.unexplained_residual:.2g}: "
                          "sensor noise or a random disturbance, or structure outside the "
                          "candidates) is present, Delta of Section 6")
            fix[robust[-1]] = (
                "declare its bound, and add a robust modification (a dead zone "
                "above the noise level, or sigma; Section 6, notebook 03)")
        if not lag_term and lag_excitation.flagged and not (revise or inconclusive):
            inconclusive.append(
                f"a lag cannot be told from the basis (lag excitation "
                f"{lag_excitation.value:.2g} < {lag_excitation.threshold:g}): under a "
                "one-frequency reference the combination "
                f"{_direction(compared.lag_weakest_direction, cfg.basis)} is nearly zero; a "
                "reference with a second frequency separates them")
            fix[inconclusive[-1]] = (
                "rerun with a reference of two frequencies; the lag can then be "
                "told from the basis")
        if math.isfinite(compared.negative_lag):
            notes.append(f"a lag fits only with tau_hat = {compared.negative_lag:.2g} s < 0, "
                         "which no actuator gives: the candidate was rejected")
    if drifting.flagged:
        # A symptom with two causes -- slow learning in a matched plant, or estimates
        # pushed by a residual -- so it explains, and the verdict rests on the causes.
        notes.append(f"the estimates are still moving ({drifting.value:.3g} > "
                     f"{drifting.threshold:.2g} x/s): slow learning, or drift under a "
                     "residual")
    if rate_peak > limits.command_rate_bound:
        notes.append(f"the command's rate after settling ({rate_peak:.3g}) exceeds the "
                     f"declared {limits.command_rate_bound:g}: Delta_bar does not hold")
    if not whole <= a_priori:
        notes.append(f"simulation only: sup |Delta| over the run = {whole:.3g} exceeds the "
                     f"declared Delta_bar = {a_priori:.3g}")
    if revise:
        conclusion = Verdict.REVISE
    elif inconclusive:
        conclusion = Verdict.INCONCLUSIVE
    elif robust:
        conclusion = Verdict.ROBUST
        if active:
            notes.append("active robust modification: " + ", ".join(active))
    else:
        conclusion = Verdict.JUSTIFIED
    reasons = tuple(revise + inconclusive + robust)
    return StructuralAudit(scenario, cfg, limits, answers, monitors, conclusion,
                           reasons, tuple(sorted(set(failed))),
                           ident, budget, simulation, run, tuple(notes), compared,
                           tuple(exogenous), tuple(limitations),
                           tuple(fix[reason] for reason in reasons))


def _rms(value: float) -> str:
    """A held-out RMS [x/s] for the verdict's text, as zero below :data:`RESOLVED`."""
    return rounded(value, ".2g", floor=RESOLVED)


def _term(candidate) -> str:
    """``0.3 x^2``, or ``a constant 0.2``."""
    value = candidate.coefficients[0]
    return f"a constant {value:.2g}" if candidate.label == "1" else \
        f"{value:.2g} {candidate.label}"


def _direction(vector: tuple[float, ...], basis: tuple[str, ...]) -> str:
    """``0.71 x - 0.71 x^3``: a weakest direction over the basis (and the lag)."""
    names = [*basis, "(-u_c')"]
    parts = [f"{value:+.2g} {name}" for value, name in zip(vector, names)]
    return " ".join(parts).lstrip("+")


def _exciting_reference(cfg: Configuration, limits: AuditThresholds) -> str:
    """Name a reference amplitude inside the domain that excites the basis, if any.

    Evaluates the basis on the reference itself (the state follows it): the same
    excitation measure on ``phi(A sin omega t)`` and its rate, for amplitudes up to
    the domain.
    """
    omega = cfg.reference_frequency if cfg.reference_frequency > 0 else 0.5
    t = np.linspace(0.0, 2 * math.pi / omega, 2001)
    for amplitude in np.linspace(0.25, 1.0, 7) * limits.state_domain:
        r = amplitude * np.sin(omega * t)
        columns = np.stack(regressor(cfg.basis, r), axis=1)
        scale = np.sqrt(np.mean(columns**2, axis=0))
        if not np.all(scale > 0):
            continue
        normal = columns / scale
        if float(np.linalg.eigvalsh(normal.T @ normal / len(normal))[0]) >= \
                2 * limits.excitation:
            return (f"a reference of amplitude {amplitude:.2g} (at {omega:.2g} rad/s) would "
                    "excite it")
    return (f"no sinusoidal reference inside |x| <= {limits.state_domain:g} excites it: "
            "the basis functions are nearly collinear there")


def _other_frequency(cfg: Configuration) -> float:
    """A reference frequency whose harmonics avoid the current one's low harmonics."""
    omega = cfg.reference_frequency if cfg.reference_frequency > 0 else 0.5
    return omega * (1 + math.sqrt(5)) / 2 * 0.7


#: The plants :func:`screen_audit` can draw: name -> (scenario, changes, what failed).
