# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # The structural audit, applied to the case study
#
# *Chapter 18, Lesson 5, Section 10.*
#
# Before tuning an adaptive law, a defensible design report answers seven questions
# about structure. This notebook answers them for the lesson's two plants: the one
# the controller was designed for, and the one with a hidden actuator and a
# disturbance. Every answer is computed from a simulation, not asserted.
#
# **You will** run the audit on both plants, read its answers and monitors, and find
# out when a faster actuator would make the hidden plant acceptable.
#
# **You will learn** which signals a designer can watch *online* to notice that the
# plant has left the model class, and how an audit turns the lesson's checklist into
# numbers with thresholds.
#
# **You need** Sections 4 and 5 (notebooks 02 and 03).

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

from adaptive_audit import AuditThresholds, Configuration, audit_plant, simulate_batch
from adaptive_audit.audit import ASSUMPTIONS, Verdict
from adaptive_audit.claims import claim
from adaptive_audit.claims import summary as claims_summary
from adaptive_audit.monitors import calibrate_monitors, sample_variants

thresholds = AuditThresholds()
audits = {s: audit_plant(Configuration(), s, thresholds=thresholds) for s in ("matched", "hidden")}

# %% [markdown]
# ## The seven answers
#
# `audit_plant` simulates the plant under the unchanged controller and answers each
# question with the figures behind it. The thresholds it judges against are part of
# the result, so that a reader can disagree with them:

# %%
print(thresholds)
for scenario, audit in audits.items():
    print(f"\n=== {scenario} plant ===")
    for answer in audit.answers:
        print(f"{answer.number}. {answer.question}\n   {answer.answer}")
    print(f"VERDICT: {audit.verdict}")
    print("failed assumptions:", [f"{n}. {ASSUMPTIONS[n - 1]}" for n in audit.failed_assumptions])

# %% [markdown]
# ## How the monitors work, and why they do not use $\hat\theta$
#
# A first monitor one might build is the nominal model's prediction error
# $\dot x - \hat\theta^T\phi - u_c = \tilde\theta^T\phi + \Delta$. It mixes the estimates'
# own error with the structural residual, so in the matched plant it reads "mismatch"
# for as long as $\hat\theta$ is still learning. The audit instead *identifies the
# plant in the loop* (`adaptive_audit.monitors`). Over one reference period
# $2\pi/\omega$ at the end of the run, after 7 s of settling, it fits
#
# $$\dot x = \theta^T\phi(x) + u_c - \tau\,\dot u_c + w(t)$$
#
# where $-\tau\dot u_c$ is the first-order expansion of an actuator lag
# ($z - u_c = -\tfrac{\tau s}{\tau s + 1}u_c$). Three design choices make this fit a
# monitor:
#
# * every signal is filtered by $F(s) = \lambda^2/(s+\lambda)^2$, $\lambda = 10$ rad/s, so
#   that $F s\,x$ replaces $\dot x$: no numerical derivative, and only past samples
#   (the state-variable-filter form of identification, Ioannou and Sun 1996, Ch. 4);
# * the fit uses *instrumental variables* made from the reference alone. Feedback makes
#   $u_c$ correlated with any disturbance, which would bias least squares, and the
#   reference is not (Söderström and Stoica 1989, Ch. 8);
# * the constant unknown is $\theta$, not $\tilde\theta(t)$, so a learning estimator
#   does not look like a residual.
#
# It returns $k\hat\tau$ (the **lag** monitor, against the fast-actuator rule
# $k\tau \le 0.1$ of singular perturbation), the RMS of what neither the basis nor a lag
# explains (the **exogenous-residual** monitor), the estimates' trend in $V$'s metric
# (**drift**), and a normalised **excitation**. The exogenous-residual and drift
# thresholds are 1.5 times the largest value over 20 randomized matched plants. Each
# of the 20 is an independent draw (the ranges uniformly, and one of four noise
# realizations at random). A new matched plant drawn the same way and the 20 are then
# 21 independent draws of one distribution: each is equally likely to be the strict
# largest, and at most one can be, so the new plant exceeds the largest of the 20 with
# probability at most $1/21$. Three things limit what this says:
#
# * it is a probability over the calibration's draw and the new plant's together. For
#   the one calibration used here the false-alarm rate is a fixed, unknown number; it
#   varies from calibration to calibration, and $1/21$ bounds its average, not each
#   value;
# * it is for each calibrated monitor on its own (either of the two: at most $2/21$),
#   and not the audit's rate of wrong verdicts: the lag monitor, the domain and the
#   actuator limit have rules, not calibrations;
# * it is a bound, and the margin 1.5 only lowers the rate further.
#
# Each calibration value is what `audit_plant` reads for that plant (the same horizon,
# grid and integrator; the last claim below checks it for the first plant), so a new
# plant is compared with values computed the way its own is.
#
# The calibration is one call, and the defaults in `AuditThresholds` are its
# thresholds rounded up to two significant digits:

# %%
calibration = calibrate_monitors()
print(f"{calibration.count} matched variants (seed {calibration.seed}), margin "
      f"{calibration.margin:g}, false-alarm bound 1/(n+1) = {calibration.false_alarm_bound:.4f}")
for label, values, calibrated, in_use in (
        ("exogenous residual", calibration.unexplained, calibration.unexplained_threshold,
         thresholds.unexplained_residual),
        ("drift", calibration.drift, calibration.drift_threshold, thresholds.drift)):
    print(f"{label:<19} largest {max(values):.6g} x/s -> {calibration.margin:g} x largest "
          f"{calibrated:.6g}, "
          f"in use {in_use:g}")
print(f"lag monitor in plants without a lag: {calibration.margin:g} x max |k tau_hat| = "
      f"{calibration.lag_spread:.4f} (the fast-actuator rule is k tau <= "
      f"{thresholds.bandwidth_ratio:g})")


def rounded_up(value: float, digits: int = 2) -> float:
    unit = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return math.ceil(value / unit) * unit


claim("the two calibrated defaults are the calibrated thresholds rounded up to two "
      "significant digits",
      all(math.isclose(in_use, rounded_up(calibrated))
          for calibrated, in_use in ((calibration.unexplained_threshold,
                                      thresholds.unexplained_residual),
                                     (calibration.drift_threshold, thresholds.drift))),
      unexplained=calibration.unexplained_threshold, drift=calibration.drift_threshold)
claim("in the 20 plants without a lag, 1.5 x the largest |k tau_hat| is under half the "
      "fast-actuator rule",
      calibration.lag_spread < thresholds.bandwidth_ratio / 2,
      lag=calibration.lag_spread)
# the first calibration plant, audited as any plant is
first = sample_variants(Configuration().replace(disturbance_amplitude=0.0),
                        calibration.count, calibration.seed)[0]
read = {m.name: m.value for m in audit_plant(first, "matched").monitors}
claim("a calibration value is what audit_plant reads for that plant, to the last bit",
      (read["exogenous residual"], read["estimate drift"])
      == (calibration.unexplained[0], calibration.drift[0]))

# %%
names = [m.name for m in audits["matched"].monitors]
fig, axes = plt.subplots(1, 4, figsize=(12, 3.2), layout="constrained")
for ax, index in zip(axes, range(4)):
    values = [audits[s].monitors[index].value for s in audits]
    ax.bar(list(audits), values, color=["tab:blue", "tab:orange"])
    ax.axhline(audits["matched"].monitors[index].threshold, color="k", ls="--", label="threshold")
    ax.set_title(names[index])
    ax.legend(fontsize="small")
fig.suptitle("Online monitors over the last reference period (excitation flags when BELOW)")
plt.show()
matched, hidden = audits["matched"], audits["hidden"]
claim("the matched plant is justified: no online monitor flags",
      matched.conclusion is Verdict.JUSTIFIED and not any(m.flagged for m in matched.monitors))
claim("in the matched plant the fit recovers theta to five decimals",
      np.allclose(matched.identification.theta, (0.8, -0.4), atol=1e-5),
      theta=matched.identification.theta)
claim("the hidden plant's online k tau_hat is within 10 % of the true k tau = 0.36",
      abs(hidden.identification.lag_ratio / 0.36 - 1) < 0.1,
      k_tau_hat=hidden.identification.lag_ratio)
claim("the hidden plant's verdict names assumption 1 (the actuator) and 5 (the disturbance)",
      hidden.conclusion is Verdict.REVISE and hidden.failed_assumptions == (1, 5))

# %% [markdown]
# The matched plant passes, and the fit recovers $\theta$ although $\hat\theta$ has not
# converged to it (notebook 02): the monitors judge the *plant*, not the estimator. The
# hidden plant fails on two counts, and the verdict names both: an input-channel lag
# with $k\hat\tau$ close to the true $k\tau = 0.36$ (assumption 1, the relative degree),
# and an exogenous input, the disturbance (assumption 5: a term no parameter of the
# basis explains).
#
# The Lyapunov budget in answer 3 is *simulation-only* evidence: it needs the true
# $\theta$ and $z$. It now holds to rounding error in both plants because every term of
# $V'$ is integrated, the residual's work $\int e\Delta\,dt$ included. It explains the
# verdict; it does not make it.
#
# ## Telling the causes apart, and when a faster actuator is acceptable
#
# Audit the plant for a range of actuator time constants, with the disturbance on and
# off, and the matched plant with the disturbance alone:

# %%
taus = [0.005, 0.01, 0.02, 0.05, 0.12, 0.3]
print(f"{'tau':>6} {'k tau':>6} | {'with d: k tau_hat':>17} {'residual':>9} {'verdict':>27} | "
      f"{'no d: k tau_hat':>15} {'residual':>9} {'verdict':>27}")
with_runs = simulate_batch([Configuration(actuator_time_constant=t) for t in taus], "hidden")
without_runs = simulate_batch([Configuration(actuator_time_constant=t, disturbance_amplitude=0.0)
                               for t in taus], "hidden")
table = []
for tau, with_run, without_run in zip(taus, with_runs, without_runs):
    with_d = audit_plant(scenario="hidden", trajectory=with_run)
    without_d = audit_plant(scenario="hidden", trajectory=without_run)
    row = [tau, 3 * tau]
    for audit in (with_d, without_d):
        row += [audit.identification.lag_ratio, audit.identification.unexplained,
                audit.conclusion]
    table.append(row)
    print(f"{tau:>6} {3 * tau:>6.3f} | {row[2]:>17.4f} {row[3]:>9.4f} {row[4].value:>27} | "
          f"{row[5]:>15.4f} {row[6]:>9.4f} {row[7].value:>27}")
disturbed = audit_plant(Configuration(disturbance_amplitude=0.08), "matched")
print(f"matched plant with d(t) alone: {disturbed.verdict}")

# %%
values = np.array([r[:2] + [r[2], r[3], r[5], r[6]] for r in table], dtype=float)
fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
left.loglog(values[:, 0], values[:, 1], "k:", label="true k tau")
left.loglog(values[:, 0], values[:, 4], "s-", label="online k tau_hat, actuator only")
left.axhline(thresholds.bandwidth_ratio, color="gray", ls="--", label="rule k tau = 0.1")
left.set(xlabel="actuator time constant tau [s]", ylabel="k tau",
         title="The lag monitor follows the truth")
right.semilogx(values[:, 0], values[:, 3], "o-", label="with d(t)")
right.semilogx(values[:, 0], values[:, 5], "s-", label="actuator only")
right.axhline(thresholds.unexplained_residual, color="gray", ls="--", label="threshold")
right.set(xlabel="actuator time constant tau [s]", ylabel="exogenous residual RMS [x/s]",
          title="The residual monitor sees d(t), not the lag")
for ax in (left, right):
    ax.legend(fontsize="small")
plt.show()
fast = [r for r in table if 3 * r[0] <= 0.1]
slow = [r for r in table if 3 * r[0] > 0.1]
claim("without d(t), every actuator with k tau <= 0.1 is judged justified and every slower "
      "one is told to revise", all(r[7] is Verdict.JUSTIFIED for r in fast)
      and all(r[7] is Verdict.REVISE for r in slow))
claim("with d(t), the fast actuators get 'robust modification needed', not 'revise'",
      all(r[4] is Verdict.ROBUST for r in fast))
claim("the matched plant with d(t) alone gets 'robust modification needed' and names "
      "assumption 5 only", disturbed.conclusion is Verdict.ROBUST
      and disturbed.failed_assumptions == (5,))
claim("the exogenous residual with d(t) is at least three times its threshold at every tau",
      min(r[3] for r in table) > 3 * thresholds.unexplained_residual,
      smallest=min(r[3] for r in table))

# %% [markdown]
# The two monitors answer different questions. The lag monitor follows $k\tau$ and
# flags exactly when the actuator is too slow for the rule $k\tau \le 0.1$; the
# residual monitor stays at the disturbance's size whatever $\tau$ is. So an actuator
# fast enough for the nominal model leaves a plant whose *structure* is right, and the
# verdict says what remains: a bounded exogenous input, which needs a stated residual
# bound and a robust modification (Section 5), not a new model class. A slow actuator
# is a structural error, and the verdict says *revise*.
#
# ## Summary
#
# * The seven questions become computable once each is tied to a signal: the
#   regressor identity (the Lyapunov budget), the residual (its bound assumed before
#   the run, against the measured one), the domain (the peak state), the guards
#   (modifications, command peak, $k\hat\tau$), and the monitors.
# * The monitors identify the plant in the loop from measured signals, with causal
#   filters and instruments from the reference; they separate a lag in the input
#   channel from an exogenous input, and neither reads the estimator's own error.
# * Evidence is labelled: the verdict rests on what a running loop can compute, and
#   what only a simulation knows explains it.
# * A verdict is only as good as its thresholds, so the audit states their rule and
#   its false-alarm rate, and the report shows the calibration.
#
# **References.** P. A. Ioannou and J. Sun, *Robust Adaptive Control*, Prentice Hall,
# 1996. T. Söderström and P. Stoica, *System Identification*, Prentice Hall, 1989.
# P. Kokotović, H. K. Khalil and J. O'Reilly, *Singular Perturbation Methods in
# Control*, Academic Press, 1986.

# %%
claims_summary()
