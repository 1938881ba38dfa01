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
from adaptive_audit.monitors import PERIODS, calibrate_monitors, sample_variants
from adaptive_audit.monitors.hypotheses import IMPROVEMENT, PARSIMONY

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
# plant in the loop* (`adaptive_audit.monitors`). Over a window of several reference
# periods $2\pi/\omega$ at the end of the run, after 7 s of settling, it fits the
# model class itself,
#
# $$\dot x = \theta^T\phi(x) + u_c + w(t),$$
#
# and then asks what explains the part $w$ that the basis leaves. Three design choices
# make this fit a monitor:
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
# ### Four hypotheses, compared on periods the fit did not see
#
# A residual $w \ne 0$ has four explanations the audit can test, and they call for
# different remedies:
#
# * **a lag in the input channel**, $z - u_c = -\tfrac{\tau s}{\tau s + 1}u_c$ with
#   $\tau \ge 0$ (assumption 1: an actuator state raises the relative degree). A
#   negative $\hat\tau$ describes no actuator and is refused;
# * **a function of $x$ outside the basis**, one of a dictionary of even, odd and
#   constant shapes ($1, x, x^2, x^3, x|x|, \sin x, \cos x, \tanh x$) not already in it
#   (assumption 5: the parameterization is not usable);
# * **an exogenous input**, a sinusoid at the residual's spectral peak away from the
#   reference's harmonics, or a broadband remainder such as sensor noise: $\Delta$ of
#   Section 6, no failed assumption, a case for a robust modification;
# * **a periodic input at the reference's harmonics**, which under a one-frequency
#   reference is what a state term or an input at those frequencies would both look
#   like (Section 8): the run cannot decide.
#
# Each hypothesis adds columns to the fit. With a dictionary of eight shapes and a
# free frequency, some column will always lower the in-window error a little, even on
# pure noise; that is the multiple-testing problem. The audit therefore scores every
# candidate by **cross-validation** (Stone 1974; Ljung 1999, Ch. 16; Söderström and
# Stoica 1989, Ch. 11): the window is split into its reference periods, each period is
# predicted by a fit on the others, and the score is the RMS of those held-out
# predictions. A column that fits noise, or an aperiodic input, in some periods does
# not predict another. What this cannot test: in periodic steady state the periods are
# near-replicas, so *which* periodic shape explains the residual is decided by the fit,
# not out of sample; nearly collinear terms can then share it, and the audit names them
# together. The held-out RMS of the model chosen is also the one that chose it, so it
# is optimistic (Stone 1974 keeps choice and assessment apart).
# Forward selection adds the best candidate only while it lowers the held-out RMS by
# at least the fraction printed below, stops once the residual is below the
# calibrated level, and among candidates within a factor of the best prefers the
# simplest (a lag or a single term, then a sinusoid, then the periodic input).
#
# Why several periods: an input at a frequency $\omega + \delta$ keeps its phase to the
# reference within $\delta \cdot 2\pi/\omega$ over one period, so there it is almost a
# function of the reference and can pass for a lag; over $n$ periods the phase drifts
# $n$ times as far, and the fit can tell the two apart.
#
# The monitors the audit reports are the fitted $k\hat\tau$ (the **lag** monitor,
# against the fast-actuator rule $k\tau \le 0.1$ of singular perturbation), the held-out
# RMS of what the basis leaves (the **unexplained residual**), the estimates' trend in
# $V$'s metric (**drift**), and two normalised **excitations**: of the basis, and of the
# basis with the lag's column (can a lag be told from the basis at all?). The
# unexplained-residual and drift thresholds are 1.5 times the largest value over 20
# randomized matched plants. Each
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
print(f"window: {PERIODS} reference periods, one cross-validation fold each; a candidate "
      f"must lower the held-out RMS by {IMPROVEMENT:.0%}; the simplest within a factor "
      f"{PARSIMONY:g} of the best is kept")
calibration = calibrate_monitors()
print(f"{calibration.count} matched variants (seed {calibration.seed}), margin "
      f"{calibration.margin:g}, false-alarm bound 1/(n+1) = {calibration.false_alarm_bound:.4f}")
for label, values, calibrated, in_use in (
        ("unexplained residual", calibration.unexplained, calibration.unexplained_threshold,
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
      (read["unexplained residual"], read["estimate drift"])
      == (calibration.unexplained[0], calibration.drift[0]))

# %%
names = [m.name for m in audits["matched"].monitors]
fig, axes = plt.subplots(1, len(names), figsize=(14, 3.2), layout="constrained")
for index, ax in enumerate(axes):
    values = [audits[s].monitors[index].value for s in audits]
    ax.bar(list(audits), values, color=["tab:blue", "tab:orange"])
    ax.axhline(audits["matched"].monitors[index].threshold, color="k", ls="--", label="threshold")
    ax.set_title(names[index], fontsize="medium")
    ax.legend(fontsize="small")
fig.suptitle("Online monitors over the window (the excitations flag when BELOW)")
plt.show()
matched, hidden = audits["matched"], audits["hidden"]
k_tau_hat = hidden.answers[5].evidence["k_tau_identified"]
sinusoid = hidden.hypotheses.found("sinusoid")
for name, audit in audits.items():
    chain = ", then ".join(f"{c.label} (held-out RMS {c.held_out:.2g})"
                           for c in audit.hypotheses.selected) or "nothing needed"
    print(f"{name}: the basis leaves {audit.hypotheses.basis_held_out:.3g}; explained by {chain}")
claim("the matched plant is justified: no online monitor flags",
      matched.conclusion is Verdict.JUSTIFIED and not any(m.flagged for m in matched.monitors))
claim("in the matched plant the fit recovers theta to five decimals",
      np.allclose(matched.identification.theta, (0.8, -0.4), atol=1e-5),
      theta=matched.identification.theta)
claim("the hidden plant's online k tau_hat is within 10 % of the true k tau = 0.36",
      abs(k_tau_hat / 0.36 - 1) < 0.1, k_tau_hat=k_tau_hat)
claim("the hidden plant's verdict is revise, naming assumption 1 (the actuator) only",
      hidden.conclusion is Verdict.REVISE and hidden.failed_assumptions == (1,))
claim("its disturbance is found as an exogenous input at 4 rad/s of amplitude 0.08 "
      "(both to 2 %)", sinusoid is not None and abs(sinusoid.frequency / 4 - 1) < 0.02
      and abs(math.hypot(*sinusoid.coefficients) / 0.08 - 1) < 0.02,
      frequency=sinusoid.frequency if sinusoid else None)
claim("the lag and the sinusoid together leave a held-out residual under the threshold",
      hidden.hypotheses.held_out < thresholds.unexplained_residual,
      held_out=hidden.hypotheses.held_out)

# %% [markdown]
# The matched plant passes, and the fit recovers $\theta$ although $\hat\theta$ has not
# converged to it (notebook 02): the monitors judge the *plant*, not the estimator. In
# the hidden plant two hypotheses are needed, and the verdict keeps them apart: an
# input-channel lag with $k\hat\tau$ close to the true $k\tau = 0.36$ fails assumption 1
# (the relative degree); the disturbance is found at its frequency and size, and is
# named as what it is, an exogenous input, part of Section 6's $\Delta$. It fails no
# assumption; it asks for a stated bound and a robust modification.
#
# The Lyapunov budget in answer 3 is *simulation-only* evidence: it needs the true
# $\theta$ and $z$. It now holds to rounding error in both plants because every term of
# $V'$ is integrated, the residual's work $\int e\Delta\,dt$ included. It explains the
# verdict; it does not make it.
#
# ## Each hypothesis on a plant whose answer is known
#
# The test of a detector is the cases it gets right *and* the ones it refuses to call.
# Each plant below is built so that its cause is known: a term outside the basis
# (even, and a constant), a disturbance off the reference's harmonics, broadband sensor
# noise, a disturbance at the reference's third harmonic, and a basis that the
# reference cannot excite.

# %%
cases = {
    "+0.3 x^2": Configuration(unmodeled_coefficient=0.3, disturbance_amplitude=0.0),
    "+0.2 (a constant)": Configuration(unmodeled_coefficient=0.2, unmodeled_term="1",
                                       disturbance_amplitude=0.0),
    "d = 0.2 sin 0.7t": Configuration(disturbance_amplitude=0.2, disturbance_frequency=0.7),
    "noise RMS 0.08": Configuration(noise_amplitude=0.08, disturbance_amplitude=0.0),
    "d = 0.2 sin 1.5t (3 omega)": Configuration(disturbance_amplitude=0.2,
                                                disturbance_frequency=1.5),
    "basis (x, sin x)": Configuration(basis=("x", "sin(x)"), reference_amplitude=1.0,
                                      disturbance_amplitude=0.0),
}
known = {name: audit_plant(config, "matched") for name, config in cases.items()}
for name, audit in known.items():
    kinds = ", ".join(c.label for c in audit.hypotheses.selected) or "-"
    print(f"{name:<28} selected: {kinds:<22} {audit.conclusion.value}")
    print(f"{'':<28} {audit.verdict}")


def selected(name: str, kind: str):
    return known[name].hypotheses.found(kind)


square, constant = selected("+0.3 x^2", "term"), selected("+0.2 (a constant)", "term")
slow_d = selected("d = 0.2 sin 0.7t", "sinusoid")
claim("+0.3 x^2 is a revise with assumption 5, the term x^2 and its coefficient to 2 %",
      known["+0.3 x^2"].failed_assumptions == (5,) and square.label == "x^2"
      and abs(square.coefficients[0] / 0.3 - 1) < 0.02)
claim("the constant 0.2 is a revise with assumption 5, matched by the constant to 2 %",
      known["+0.2 (a constant)"].failed_assumptions == (5,) and constant.label == "1"
      and abs(constant.coefficients[0] / 0.2 - 1) < 0.02)
claim("d at 0.7 rad/s is a robust modification, found at 0.7 rad/s (1 %) with no failed "
      "assumption", known["d = 0.2 sin 0.7t"].conclusion is Verdict.ROBUST
      and known["d = 0.2 sin 0.7t"].failed_assumptions == ()
      and abs(slow_d.frequency / 0.7 - 1) < 0.01)
claim("noise of RMS 0.08 is a robust modification with no failed assumption",
      known["noise RMS 0.08"].conclusion is Verdict.ROBUST
      and known["noise RMS 0.08"].failed_assumptions == ())
claim("d at the third harmonic is inconclusive and cites Section 8",
      known["d = 0.2 sin 1.5t (3 omega)"].conclusion is Verdict.INCONCLUSIVE
      and "Section 8" in known["d = 0.2 sin 1.5t (3 omega)"].verdict)
claim("the basis (x, sin x) is inconclusive and names a reference that would excite it",
      known["basis (x, sin x)"].conclusion is Verdict.INCONCLUSIVE
      and "would excite it" in known["basis (x, sin x)"].verdict)

# %% [markdown]
# Read the verdicts as a design report would. A term of $x$ that the basis lacks is a
# wrong model class, and the audit says which shape explains it. A disturbance or
# noise is $\Delta$: the structure holds and the proof needs a bound. The last two are
# honest refusals. A disturbance at $3\omega$ lands on the reference's own harmonics:
# with $x \approx r = A\sin\omega t$, $\sin 3\omega t = 3\sin\omega t - 4\sin^3\omega t$ is
# a combination of $r$ and $r^3$, so much of it is absorbed into $\hat\theta$ of the basis
# $(x, x^3)$, and what is left is periodic at the harmonics, as a structure outside the
# candidates would be: Section 8's indistinguishability. The audit says so instead of
# guessing, and suggests a reference frequency that would separate them. On
# $|x| \le 1$, $\sin x$ is almost $x$, so the reference cannot tell the two
# coefficients apart; the audit names the direction it does not see and a larger
# amplitude that would.
#
# What these tests cannot do is listed with every audit (`audit.limitations`): an input
# at the reference's own frequency and in phase with $x$ is absorbed into $\hat\theta$
# and leaves no residual at all, and a term the basis reproduces on the range the run
# visited is not seen there.

# %%
for item in audits["hidden"].limitations:
    print("-", item)

# %% [markdown]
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
        row += [audit.answers[5].evidence["k_tau_identified"],
                audit.hypotheses.basis_held_out, audit.conclusion]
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
right.set(xlabel="actuator time constant tau [s]", ylabel="unexplained residual [x/s]",
          title="What the basis leaves: d(t), and the lag once it is slow")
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
claim("the matched plant with d(t) alone gets 'robust modification needed' and names no "
      "failed assumption", disturbed.conclusion is Verdict.ROBUST
      and disturbed.failed_assumptions == ())
claim("the unexplained residual with d(t) is at least three times its threshold at every tau",
      min(r[3] for r in table) > 3 * thresholds.unexplained_residual,
      smallest=min(r[3] for r in table))

# %% [markdown]
# In this table (no sensor noise) the lag monitor follows $k\tau$ and flags exactly when
# the actuator is too slow for the rule $k\tau \le 0.1$ (with noise, a lag that lowers
# the held-out residual by less than the selection's 10 % is not named: a limitation of
# the relative rule); what the basis leaves holds the disturbance at every $\tau$
# and the lag's share once it grows, and the comparison assigns each part. So an actuator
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
#   filters and instruments from the reference, and never read the estimator's own
#   error. What the basis leaves is explained by competing hypotheses (a lag, a term in
#   $x$, an exogenous input), scored on reference periods the fit did not see; where
#   the run cannot decide, the verdict is "inconclusive" and says what would decide.
# * Evidence is labelled: the verdict rests on what a running loop can compute, and
#   what only a simulation knows explains it.
# * A verdict is only as good as its thresholds, so the audit states their rule and
#   its false-alarm rate, and the report shows the calibration.
#
# **References.** P. A. Ioannou and J. Sun, *Robust Adaptive Control*, Prentice Hall,
# 1996. T. Söderström and P. Stoica, *System Identification*, Prentice Hall, 1989.
# L. Ljung, *System Identification: Theory for the User*, 2nd ed., Prentice Hall, 1999.
# M. Stone, "Cross-validatory choice and assessment of statistical predictions",
# *J. R. Stat. Soc. B* 36 (1974) 111–147.
# P. Kokotović, H. K. Khalil and J. O'Reilly, *Singular Perturbation Methods in
# Control*, Academic Press, 1986.

# %%
claims_summary()
