"""The structural audit of Section 10: seven questions answered with computed evidence.

:func:`audit_plant` simulates one plant under the controller (or takes a given
trajectory) and answers the lesson's seven questions for a defensible design
report.  Each answer carries the numbers behind it, and every piece of evidence
says where it comes from:

* **online** -- computable by a running loop from what the controller has (the
  measured state, its own command, the reference, the estimates).  These are the
  monitors of :mod:`adaptive_audit.monitors`: the input channel's lag ``k tau_hat``,
  the exogenous residual that neither the basis nor a lag explains, the
  estimates' drift, and the excitation.  **The verdict rests on these.**
* **simulation only** -- needs what only a simulation knows (the true ``theta``,
  the actuator state ``z``, ``tau``, ``d``): the Lyapunov budget of Section 4,
  ``sup |Delta|``, the true ``k tau``.  They explain the verdict; they do not
  make it.

The verdict (:class:`Verdict`) names the assumption that failed:

* *revise the model class* -- the input channel has a lag (Section 3, assumption 1:
  an actuator state raises the relative degree), the state left the stated domain
  or the command the actuator's range (assumption 8), or the loop was not exciting
  enough to test the model at all;
* *robust modification needed* -- the structure holds, but an exogenous input
  (a disturbance, sensor noise, a term outside the basis) is present: the exact
  cancellation of Section 4 no longer proves convergence, and the design is
  defensible only with a stated residual bound and a robust modification
  (Section 5; Ioannou and Sun, 1996, Ch. 8);
* *justified* -- no online monitor flags.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import simpson

from adaptive_audit.configuration import Configuration, Scenario
from adaptive_audit.controllers import adaptation_rate
from adaptive_audit.metrics import residual_bound, steady_state_error, ultimate_bound_radius
from adaptive_audit.models import regressor
from adaptive_audit.monitors import (
    FILTER_BANDWIDTH,
    SETTLING_TIME,
    PlantIdentification,
    audit_horizon,
    estimate_drift,
    identify_plant,
)
from adaptive_audit.simulate import Trajectory, simulate

__all__ = ["AuditThresholds", "MonitorReading", "AuditAnswer", "StructuralAudit", "Verdict",
           "QUESTIONS", "ASSUMPTIONS", "SCREENS", "ScreenRow", "audit_plant", "lyapunov_budget",
           "screen_audit"]

#: The seven questions of Section 10, in the lesson's order.
QUESTIONS = (
    "Which plant functions are known exactly, and which coefficients are unknown?",
    "Where does every uncertain term enter the state equations?",
    "Which identity produces the parameter-error regressor in the Lyapunov derivative?",
    "What residual remains after the adaptive cancellation?",
    "What bound is assumed for that residual, and over what state domain?",
    "What prevents actuator saturation, hidden dynamics, or noise from invalidating "
    "the proof?",
    "What is monitored online to detect departure from the assumed model class?",
)

#: Section 3's eight structural assumptions, numbered as in the lesson.
ASSUMPTIONS = (
    "Known relative degree",
    "Known control direction",
    "Nonvanishing input effectiveness",
    "Matched uncertainty or recursive strict-feedback structure",
    "Usable parameterization",
    "Minimum-phase or stable internal dynamics",
    "Availability of required signals",
    "Validity domain",
)


class Verdict(enum.StrEnum):
    """The audit's conclusion for one plant."""

    JUSTIFIED = "justified"
    ROBUST = "robust modification needed"
    REVISE = "revise the model class"


@dataclass(frozen=True)
class AuditThresholds:
    """The limits the audit judges against; every one has a stated rule.

    Attributes
    ----------
    window : float or None
        Monitor window [s]; one reference period ``2 pi / omega`` when ``None``
        (shorter windows read the reference's periodic wobble as drift).
    settling_time : float
        Earliest start of the window [s].
    unexplained_residual : float
        RMS of the exogenous residual [x/s] above which it flags.  Default: the
        calibration rule of :func:`adaptive_audit.monitors.calibrate_monitors` at
        the lesson's configuration (1.5 x the largest of 20 matched variants, seed
        0), rounded up to two significant digits; a test recomputes it.
    drift : float
        Estimates' trend in ``V``'s metric [x/s] above which it flags; the same
        calibration rule.
    bandwidth_ratio : float
        Largest ``k tau_hat`` for a fast actuator (singular perturbation:
        ``k tau << 1``; the conventional factor of ten).
    excitation : float
        Smallest normalised excitation (0 to 1) at which the identification is
        trusted: a condition number of at most ``1 / excitation``.
    identity_defect : float
        Largest relative numerical defect of the Lyapunov budget (simulation only).
    state_domain : float
        ``|x|`` the design's guarantees are stated for: the instructor's choice
        for this lesson (about three times the reference amplitude), configurable.
    actuator_limit : float
        ``|u_c|`` the actuator can deliver: the instructor's choice, configurable.
    """

    window: float | None = None
    settling_time: float = SETTLING_TIME
    unexplained_residual: float = 0.012
    drift: float = 0.012
    bandwidth_ratio: float = 0.1
    excitation: float = 0.01
    identity_defect: float = 0.01
    state_domain: float = 2.0
    actuator_limit: float = 5.0

    def __post_init__(self) -> None:
        for name in ("window", "settling_time", "unexplained_residual", "drift",
                     "bandwidth_ratio", "excitation", "identity_defect", "state_domain",
                     "actuator_limit"):
            value = getattr(self, name)
            if value is None and name == "window":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value) or value <= 0:
                raise ValueError(f"threshold `{name}` must be a positive number; got {value!r}.")


@dataclass(frozen=True)
class MonitorReading:
    """One piece of evidence: its value, threshold, whether it flagged, and its source.

    ``online`` is True when a running loop can compute it from its own signals;
    False when it needs what only a simulation knows.
    """

    name: str
    value: float
    threshold: float
    flagged: bool
    meaning: str
    units: str = ""
    online: bool = True


@dataclass(frozen=True)
class AuditAnswer:
    """The answer to one of the seven questions, with the figures behind it."""

    number: int
    question: str
    answer: str
    evidence: dict[str, float | bool | str] = field(default_factory=dict)


@dataclass(frozen=True)
class LyapunovBudget:
    """Section 4's identity along a run, term by term (simulation only).

    ``V(T) - V(0) = -int k e^2 + int e Delta + int e eta + int m``, where ``eta`` is
    what sensor noise adds to the error equation and ``m`` what the adaptive law
    does beyond the cancelling gradient law ``Gamma phi e`` (a robust
    modification, or an estimate that is not adapted).  ``defect`` is the
    relative numerical mismatch of the two sides.
    """

    change: float
    dissipation: float
    residual_work: float
    noise_work: float
    modification_work: float
    defect: float


@dataclass(frozen=True, eq=False)
class StructuralAudit:
    """The audit of one plant."""

    scenario: Scenario
    config: Configuration
    thresholds: AuditThresholds
    answers: tuple[AuditAnswer, ...]
    monitors: tuple[MonitorReading, ...]
    conclusion: Verdict
    reasons: tuple[str, ...]
    failed_assumptions: tuple[int, ...]
    identification: PlantIdentification
    budget: LyapunovBudget
    simulation_evidence: tuple[MonitorReading, ...]
    trajectory: Trajectory = field(repr=False)
    notes: tuple[str, ...] = ()

    @property
    def justified(self) -> bool:
        """Whether no online monitor flagged."""
        return self.conclusion is Verdict.JUSTIFIED

    @property
    def verdict(self) -> str:
        """One sentence: the conclusion and why."""
        if self.conclusion is Verdict.JUSTIFIED:
            return "The adaptive design is justified for this plant: no online monitor flags."
        if self.conclusion is Verdict.ROBUST:
            return ("The model class holds, but " + "; ".join(self.reasons)
                    + ": the design needs a stated residual bound and a robust modification "
                    "(Section 5).")
        return "Revise the model class: " + "; ".join(self.reasons) + "."


def lyapunov_budget(run: Trajectory) -> LyapunovBudget:
    """Integrate the terms of ``V'`` along ``run`` (Section 4; simulation only).

    With ``e' = -k e + theta_tilde^T phi(x) + Delta + eta`` and the law's
    ``theta_hat'``, ``V' = -k e^2 + e Delta + e eta + sum_i m_i`` where
    ``m_i = theta_tilde_i (phi_i e - theta_hat_i' / gamma_i)`` (``gamma_i > 0``) or
    ``theta_tilde_i phi_i e`` (an estimate not adapted).  The gradient law makes
    every ``m_i`` zero: that is the cancellation.
    """
    cfg = run.config
    mask = run.finite
    t, e = run.time[mask], run.error[mask]
    phi = [p[mask] for p in run.regressor]
    measured = run.measured_x[mask]
    phi_m = regressor(cfg.basis, measured)
    e_m = measured - run.reference[mask]
    theta_hat = run.theta_hat[mask]
    tilde = run.parameter_error[mask]
    eta = (theta_hat[:, 0] * (phi[0] - phi_m[0]) + theta_hat[:, 1] * (phi[1] - phi_m[1])
           - cfg.feedback_gain * (e_m - e))
    bound = math.inf if cfg.projection_bound is None else cfg.projection_bound
    rates = adaptation_rate((theta_hat[:, 0], theta_hat[:, 1]), phi_m, e_m,
                            (cfg.gamma1, cfg.gamma2), cfg.leakage, cfg.e_modification,
                            cfg.dead_zone, bound)
    modification = np.zeros_like(t)
    for index, gamma in enumerate((cfg.gamma1, cfg.gamma2)):
        cross = phi[index] * e
        if gamma > 0:
            cross = cross - rates[index] / gamma
        modification = modification + tilde[:, index] * cross
    v = run.lyapunov[mask]
    change = float(v[-1] - v[0])
    dissipation = float(simpson(cfg.feedback_gain * e**2, x=t))
    residual_work = float(simpson(e * run.residual[mask], x=t))
    noise_work = float(simpson(e * eta, x=t))
    modification_work = float(simpson(modification, x=t))
    mismatch = change - (-dissipation + residual_work + noise_work + modification_work)
    defect = abs(mismatch) / v[0] if v[0] > 0 else abs(mismatch)
    return LyapunovBudget(change, dissipation, residual_work, noise_work, modification_work,
                          float(defect))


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
    tail = run.finite & (run.time >= ident.start - 1e-9)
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
                    f"{budget.modification_work:.3g}; the two sides agree to "
                    f"{100 * budget.defect:.2g}% of V(0).",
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
                    f"{ident.lag_ratio:.2g} and an exogenous residual of RMS "
                    f"{ident.unexplained:.3g}. Simulation only: sup |Delta| = {whole:.3g} over "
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
                    + f" Online k tau_hat = {ident.lag_ratio:.2g} against the fast-actuator "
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
                    + "; ".join(f"{m.name} {m.value:.3g} (threshold {m.threshold:.2g}: "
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
SCREENS: dict[str, tuple[Scenario, dict[str, float], str]] = {
    "matched": (Scenario.MATCHED, {"disturbance_amplitude": 0.0}, "nothing"),
    "disturbance": (Scenario.MATCHED, {"disturbance_amplitude": 0.08}, "an exogenous input"),
    "actuator": (Scenario.HIDDEN, {"disturbance_amplitude": 0.0}, "the actuator"),
    "both": (Scenario.HIDDEN, {"disturbance_amplitude": 0.08}, "the actuator and an input"),
}


@dataclass(frozen=True)
class ScreenRow:
    """One randomized plant of a screen and what the audit concluded."""

    parameters: dict[str, float]
    conclusion: Verdict
    failed_assumptions: tuple[int, ...]
    monitors: dict[str, float]
    k_tau: float


def screen_audit(kind: str, count: int = 20, seed: int = 1,
                 config: Configuration | None = None,
                 thresholds: AuditThresholds | None = None,
                 ranges: object = None) -> list[ScreenRow]:
    """Audit ``count`` randomized plants of one kind (:data:`SCREENS`).

    The variants are drawn as for the calibration
    (:func:`adaptive_audit.monitors.sample_variants`) but with another ``seed``, so
    that the screen tests the thresholds on plants they were not fitted to.  In
    the ``actuator`` and ``both`` screens ``tau`` is drawn from ``[0.05, 0.3]`` s,
    so that ``k tau > 0.1`` at the lesson's ``k = 3``.

    Raises
    ------
    ValueError
        If ``kind`` is not one of :data:`SCREENS`.
    """
    from adaptive_audit.monitors import run_variants, sample_variants

    if kind not in SCREENS:
        raise ValueError(f"unknown screen `{kind}`; allowed: {', '.join(SCREENS)}.")
    scenario, changes, _ = SCREENS[kind]
    base = (config or Configuration()).replace(**changes)
    variants = sample_variants(base, count, seed, ranges)  # type: ignore[arg-type]
    if scenario is Scenario.HIDDEN:
        rng = np.random.default_rng(seed + 1000)
        variants = [v.replace(actuator_time_constant=float(rng.uniform(0.05, 0.3)))
                    for v in variants]
    rows = []
    for variant, run in zip(variants, run_variants(variants, scenario, base.final_time)):
        audit = audit_plant(scenario=scenario, thresholds=thresholds, trajectory=run)
        rows.append(ScreenRow(
            {name: getattr(variant, name) for name in
             ("x0", "reference_amplitude", "reference_frequency", "theta1", "theta2",
              "noise_amplitude", "actuator_time_constant")},
            audit.conclusion, audit.failed_assumptions,
            {m.name: m.value for m in audit.monitors},
            variant.feedback_gain * variant.actuator_time_constant
            if scenario is Scenario.HIDDEN else 0.0))
    return rows
