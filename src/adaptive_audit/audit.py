"""The structural audit of Section 10: seven questions answered with computed evidence.

:func:`audit_plant` simulates one plant under the controller (or takes a given
trajectory) and answers the lesson's seven questions for a defensible design
report.  Each answer carries the numbers behind it.  Three monitors are what a
designer could compute *online* from measured signals:

* **residual estimate**: RMS over a trailing window of the nominal model's
  prediction error ``x' - (theta_hat^T phi + u_c)``, which equals
  ``theta_tilde^T phi + Delta``.  In the matched loop it fades as ``e' -> 0``; a
  structural residual keeps it up.  ``x'`` is taken by central differences of the
  samples, as a derivative filter would online.
* **estimate drift**: the trend of the estimates over the window
  (:func:`~adaptive_audit.metrics.estimate_drift_rate`).
* **excitation**: :func:`~adaptive_audit.metrics.excitation_level` over the window.
  Low excitation flags that the parameters are not being identified. It does not
  flag a mismatch.

The verdict: the adaptive design is *justified* when neither mismatch monitor
flags, the Lyapunov identity of Section 4 holds along the run, and the state
stayed in the stated domain; otherwise the model class must be revised.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import simpson

from adaptive_audit.configuration import Configuration, Scenario
from adaptive_audit.metrics import (
    estimate_drift_rate,
    excitation_level,
    residual_bound,
    steady_state_error,
    ultimate_bound_radius,
)
from adaptive_audit.simulate import Trajectory, simulate

__all__ = ["AuditThresholds", "MonitorReading", "AuditAnswer", "StructuralAudit",
           "QUESTIONS", "audit_plant", "prediction_error"]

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


@dataclass(frozen=True)
class AuditThresholds:
    """The limits the audit judges against; every one is stated in the report.

    Attributes
    ----------
    window : float
        Trailing window of the monitors [s].
    residual_estimate : float
        RMS prediction error above which the residual monitor flags.
    drift_rate : float
        Estimate trend [1/s] above which the drift monitor flags.
    excitation : float
        Excitation level below which the parameters count as unidentified.
    identity_defect : float
        Largest allowed ``|V(0) - V(T) - int k e^2| / V(0)``.
    state_domain : float
        ``|x|`` the design's guarantees are stated for.
    actuator_limit : float
        ``|u_c|`` an actuator can deliver.
    bandwidth_ratio : float
        Largest ``k tau`` for which the actuator counts as fast (singular
        perturbation: ``k tau << 1``).
    """

    window: float = 5.0
    residual_estimate: float = 0.04
    drift_rate: float = 0.002
    excitation: float = 0.01
    identity_defect: float = 0.01
    state_domain: float = 2.0
    actuator_limit: float = 5.0
    bandwidth_ratio: float = 0.1

    def __post_init__(self) -> None:
        for name in ("window", "residual_estimate", "drift_rate", "excitation",
                     "identity_defect", "state_domain", "actuator_limit", "bandwidth_ratio"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value) or value <= 0:
                raise ValueError(f"threshold `{name}` must be a positive number; got {value!r}.")


@dataclass(frozen=True)
class MonitorReading:
    """One online monitor: its value, its threshold and whether it flagged."""

    name: str
    value: float
    threshold: float
    flagged: bool
    meaning: str


@dataclass(frozen=True)
class AuditAnswer:
    """The answer to one of the seven questions, with the figures behind it."""

    number: int
    question: str
    answer: str
    evidence: dict[str, float | bool | str] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class StructuralAudit:
    """The audit of one plant."""

    scenario: Scenario
    config: Configuration
    thresholds: AuditThresholds
    answers: tuple[AuditAnswer, ...]
    monitors: tuple[MonitorReading, ...]
    justified: bool
    reasons: tuple[str, ...]
    trajectory: Trajectory = field(repr=False)

    @property
    def verdict(self) -> str:
        """One sentence: justified, or revise the model class and why."""
        if self.justified:
            return "The adaptive design is justified for this plant."
        return "Revise the model class: " + "; ".join(self.reasons) + "."


def prediction_error(trajectory: Trajectory) -> np.ndarray:
    """``x' - (theta_hat^T phi(x) + u_c)``: what the nominal model fails to predict.

    Equals ``theta_tilde^T phi + Delta``; ``x'`` by central differences (NaN after
    a divergence).
    """
    rate = np.gradient(trajectory.x, trajectory.time)
    phi = trajectory.regressor
    predicted = (trajectory.theta_hat[:, 0] * phi[0] + trajectory.theta_hat[:, 1] * phi[1]
                 + trajectory.commanded_input)
    return rate - predicted


def _monitors(run: Trajectory, limits: AuditThresholds) -> tuple[MonitorReading, ...]:
    window = run.finite & (run.time >= run.time[-1] - limits.window)
    error = prediction_error(run)[window]
    estimate = float(np.sqrt(np.mean(error**2))) if error.size else math.nan
    drift = estimate_drift_rate(run, limits.window)
    excitation = excitation_level(run, limits.window)
    return (
        MonitorReading("residual estimate", estimate, limits.residual_estimate,
                       not estimate <= limits.residual_estimate,
                       "RMS of x' - (theta_hat^T phi + u_c): theta_tilde^T phi + Delta"),
        MonitorReading("estimate drift", drift, limits.drift_rate,
                       not drift <= limits.drift_rate,
                       "trend of theta_hat [1/s]: estimates pushed by unmodelled physics"),
        MonitorReading("excitation", excitation, limits.excitation,
                       not excitation >= limits.excitation,
                       "lambda_min of mean phi phi^T: below it theta is not identified"),
    )


def audit_plant(config: Configuration | None = None,
                scenario: Scenario | str = Scenario.MATCHED, *,
                thresholds: AuditThresholds | None = None,
                trajectory: Trajectory | None = None) -> StructuralAudit:
    """Answer Section 10's seven questions for one plant under the lesson's controller.

    Parameters
    ----------
    config : Configuration, optional
        The plant, controller and run (the lesson's defaults when omitted).
    scenario : Scenario or {"matched", "hidden"}
        Which plant the controller drives.
    thresholds : AuditThresholds, optional
        The limits judged against (defaults when omitted).
    trajectory : Trajectory, optional
        A run of exactly this configuration and scenario, to avoid simulating again.

    Returns
    -------
    StructuralAudit
    """
    scenario = Scenario.parse(scenario)
    limits = thresholds or AuditThresholds()
    run = trajectory if trajectory is not None else simulate(config or Configuration(), scenario)
    cfg = run.config
    if trajectory is not None and config is not None and cfg != config.resolved(scenario):
        raise ValueError("`trajectory` was not simulated with `config`; pass one or the other.")
    if run.scenario is not scenario:
        raise ValueError(f"`trajectory` is of the {run.scenario.value} plant, "
                         f"not {scenario.value}.")
    hidden = scenario is Scenario.HIDDEN
    basis = ", ".join(cfg.basis)
    monitors = _monitors(run, limits)
    finite = run.finite

    # 3. the identity, checked through the Lyapunov budget of Section 4
    v = run.lyapunov[finite]
    dissipated = simpson(cfg.feedback_gain * run.error[finite] ** 2, x=run.time[finite])
    defect = abs((v[0] - v[-1]) - dissipated) / v[0] if v[0] > 0 else 0.0
    residual_work = simpson(run.error[finite] * run.residual[finite], x=run.time[finite])

    # 4-5. the residual and its bound
    whole = residual_bound(run)
    steady = residual_bound(run, limits.window)
    radius = ultimate_bound_radius(steady, cfg.feedback_gain) if math.isfinite(steady) else math.inf
    peak_state = float(np.nanmax(np.abs(run.x)))
    in_domain = peak_state <= limits.state_domain and not run.diverged

    # 6. guards
    active = [name for name, on in (("leakage", cfg.leakage > 0),
                                    ("e-modification", cfg.e_modification > 0),
                                    ("dead zone", cfg.dead_zone > 0),
                                    ("projection", cfg.projection_bound is not None)) if on]
    peak_command = float(np.nanmax(np.abs(run.commanded_input)))
    ratio = cfg.feedback_gain * cfg.actuator_time_constant
    # every part of the plant the model leaves out, and its term in Delta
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

    answers = (
        AuditAnswer(1, QUESTIONS[0],
                    f"Known: the regressor phi(x) = [{basis}], the unit input gain, and r, r'. "
                    f"Unknown: theta1, theta2 (true {cfg.theta1:g}, {cfg.theta2:g})."
                    + (f" Outside the model: {'; '.join(outside)}." if outside else
                       " Nothing lies outside the model."),
                    {"theta1": cfg.theta1, "theta2": cfg.theta2, "basis": basis}),
        AuditAnswer(2, QUESTIONS[1],
                    "theta^T phi(x) enters x' through the input's own channel (matched)."
                    + (" The actuator lag z - u_c enters the same channel, but through a "
                       "state of its own, and d(t) enters x' additively." if hidden else
                       (" d(t) enters x' additively." if cfg.disturbance_amplitude else "")),
                    {"matched_channel": True, "dynamic_mismatch": hidden}),
        AuditAnswer(3, QUESTIONS[2],
                    "theta^T phi - theta_hat^T phi = theta_tilde^T phi, cancelled by "
                    "theta_hat' = Gamma phi e. Along this run V(0) - V(T) - int k e^2 dt "
                    f"= {(v[0] - v[-1]) - dissipated:.3g} ({100 * defect:.2g}% of V(0)); "
                    f"the residual's work int e Delta dt = {residual_work:.3g}.",
                    {"identity_defect": defect, "residual_work": residual_work}),
        AuditAnswer(4, QUESTIONS[3],
                    (f"Delta = {' + '.join(terms)}" if terms else
                     "None: the plant lies in the model class, Delta = 0")
                    + (f" (and sensor noise of RMS {cfg.noise_amplitude:g} on the measured x, "
                       "which the controller sees but Delta does not hold)"
                       if cfg.noise_amplitude else "")
                    + f": sup |Delta| = {whole:.3g} over the run, {steady:.3g} over the "
                    f"last {limits.window:g} s.",
                    {"residual_sup": whole, "residual_sup_window": steady}),
        AuditAnswer(5, QUESTIONS[4],
                    f"Taking Delta_bar = {steady:.3g} (the measured steady bound), Section 5 "
                    f"gives rho = Delta_bar / k = {radius:.3g}; the last {limits.window:g} s "
                    f"reach max |e| = {steady_state_error(run, limits.window):.3g}. The "
                    f"guarantee is stated for |x| <= {limits.state_domain:g}; the run "
                    f"reached {peak_state:.3g} ("
                    + ("inside" if in_domain else "outside") + ").",
                    {"ultimate_bound_radius": radius, "peak_state": peak_state,
                     "in_domain": in_domain,
                     "steady_state_error": steady_state_error(run, limits.window)}),
        AuditAnswer(6, QUESTIONS[5],
                    ("Active robust modifications: " + ", ".join(active) + "."
                     if active else "No robust modification is active.")
                    + f" Peak |u_c| = {peak_command:.3g} against an actuator limit of "
                    f"{limits.actuator_limit:g}."
                    + (f" k tau = {ratio:.2g} (fast-actuator assumption needs k tau <= "
                       f"{limits.bandwidth_ratio:g}: "
                       + ("holds" if ratio <= limits.bandwidth_ratio else "violated") + ")."
                       if hidden else " No unmodelled dynamics in this plant.")
                    + (f" Sensor noise RMS {cfg.noise_amplitude:g} reaches u_c multiplied by k."
                       if cfg.noise_amplitude else ""),
                    {"robust_modifications": ", ".join(active) or "none",
                     "peak_command": peak_command,
                     "within_actuator_limit": peak_command <= limits.actuator_limit,
                     "k_tau": ratio if hidden else 0.0}),
        AuditAnswer(7, QUESTIONS[6],
                    "; ".join(f"{m.name} {m.value:.3g} (threshold {m.threshold:g}: "
                              + ("flagged" if m.flagged else "quiet") + ")" for m in monitors)
                    + ".",
                    {m.name: m.value for m in monitors}),
    )
    reasons = []
    for m in monitors[:2]:
        if m.flagged:
            reasons.append(f"the {m.name} monitor flagged ({m.value:.3g} > {m.threshold:g})")
    if defect > limits.identity_defect:
        reasons.append(f"the Lyapunov identity fails by {100 * defect:.2g}% of V(0)")
    if not in_domain:
        reasons.append(f"the state left the stated domain (|x| reached {peak_state:.3g})")
    if hidden and ratio > limits.bandwidth_ratio:
        reasons.append(f"the actuator is not fast against the loop (k tau = {ratio:.2g} > "
                       f"{limits.bandwidth_ratio:g})")
    if peak_command > limits.actuator_limit:
        reasons.append(f"the command exceeds the actuator limit ({peak_command:.3g})")
    return StructuralAudit(scenario, cfg, limits, answers, monitors, not reasons,
                           tuple(reasons), run)
