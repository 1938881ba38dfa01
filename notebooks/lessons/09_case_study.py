# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Case study: correct parameterization against a hidden actuator
#
# *Chapter 18, Lesson 5, Sections 11 and 17.*
#
# One adaptive controller, designed for $\dot x = \theta_1 x + \theta_2 x^3 + u$, drives
# two plants. One is that model. The other has a first-order actuator
# $\tau\dot z = -z + u_c$ between the command and the plant, and a disturbance
# $d = 0.08\sin 4t$. The controller does not know about either.
#
# **You will** reproduce the figures the lesson's programs print when run (the lesson's
# text does not print them) and watch the estimates move to absorb
# the missing physics. You will sweep the actuator's time constant, the adaptation
# gain and the feedback gain, and try the robust modifications.
#
# **You will learn** the five engineering consequences of Section 17, each backed
# by a number computed here.
#
# **You need** notebooks 02, 03 and 08.

# %%
import matplotlib.pyplot as plt
import numpy as np

from adaptive_audit import (
    Configuration,
    audit_plant,
    parameter_error_norm,
    rms_tracking_error,
    robustness_map,
    run_case_study,
    simulate_batch,
    sweep,
    sweep_grid,
)
from adaptive_audit.robustness import (
    actuator_free_rms,
    actuator_ratio,
    compare_with_actuator_free,
    plot_against_actuator_free,
)
from adaptive_audit.metrics import estimate_drift_rate
from adaptive_audit.monitors import estimate_drift, filtered_prediction_error
from adaptive_audit.claims import claim
from adaptive_audit.claims import summary as claims_summary
from adaptive_audit.plotting import plot_estimates, plot_tracking
from adaptive_audit.explorers import case_study_explorer

# %% [markdown]
# ## The lesson's experiment

# %%
case = run_case_study(Configuration())
print(case.describe())
for summary in case.summaries:
    estimate = ", ".join(f"{v:.4f}" for v in summary.theta_hat_final)
    print(f"{summary.scenario.value:>8}: theta_hat(20 s) = ({estimate}), "
          f"drift {summary.drift_rate:.5f} 1/s, sup|Delta| over the run "
          f"{summary.residual_bound:.3f}")

# %%
fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, layout="constrained")
plot_tracking([case.matched, case.hidden], top)
plot_estimates([case.matched, case.hidden], bottom)
plt.show()

# %% [markdown]
# As the lesson predicts, the matched plant tracks better, though the 20 s RMS says it
# weakly: both RMS values are dominated by the start-up transient from $e(0) = 0.25$.
# The steady state tells the story. The hidden plant's estimates wobble at the
# disturbance's frequency, which a trend fitted over a few seconds mistakes for drift
# (section 2). They do *not* end further from
# $\theta$ than the matched loop's, so the final parameter error does not separate the
# plants either. The estimator is doing its job on a model that is wrong: a model
# set-membership failure, not an estimator bug.

# %%
matched_summary, hidden_summary = case.summaries
errors = {run.scenario.value: parameter_error_norm(run)[-1] for run in (case.matched, case.hidden)}
claim("the matched plant's 20 s RMS error is smaller",
      matched_summary.rms_error < hidden_summary.rms_error,
      matched=matched_summary.rms_error, hidden=hidden_summary.rms_error)
claim("over the last 5 s the hidden plant's peak error is more than three times the "
      "matched one's", hidden_summary.steady_state_error > 3 * matched_summary.steady_state_error,
      matched=matched_summary.steady_state_error, hidden=hidden_summary.steady_state_error)
period_start = 20.0 - 4 * np.pi  # one reference period before the end
claim("fitted over the last 5 s, the hidden plant's estimates seem to drift more than twice "
      "as fast; over one reference period, in V's metric, they move no faster",
      hidden_summary.drift_rate > 2 * matched_summary.drift_rate
      and estimate_drift(case.hidden, period_start) <= estimate_drift(case.matched, period_start),
      five_s_matched=matched_summary.drift_rate, five_s_hidden=hidden_summary.drift_rate,
      period_matched=estimate_drift(case.matched, period_start),
      period_hidden=estimate_drift(case.hidden, period_start))
claim("both loops end about as far from theta (within 0.01), the hidden one no further",
      abs(errors["hidden"] - errors["matched"]) < 0.01 and errors["hidden"] <= errors["matched"],
      matched=errors["matched"], hidden=errors["hidden"])

# %% [markdown]
# ## 1. Tracking convergence is no proof of parameter correctness
#
# Even the *matched* loop ends with $\hat\theta$ far from $\theta = (0.8, -0.4)$, while
# its steady-state error is below a hundredth. Notebook 02 showed why: this reference
# barely excites the parameters.

# %%
matched = case.matched
estimate = matched_summary.theta_hat_final
claim("the matched loop tracks within a hundredth over the last 5 s, with theta_hat "
      "far from theta", matched_summary.steady_state_error < 0.01 and errors["matched"] > 0.4,
      max_e=matched_summary.steady_state_error, theta1_hat=estimate[0],
      theta2_hat=estimate[1], error_norm=errors["matched"])

# %% [markdown]
# ## 2. Is parameter drift a structural diagnostic?
#
# Sweep the actuator's time constant with the disturbance off, so that the actuator
# is the only departure. Without it, $\tau \to 0$ recovers the matched plant. Measure
# the estimates' trend two ways: a straight line fitted over the last 5 s (the
# library's `drift_rate`, in 1/s per estimate), and the audit's drift monitor, fitted
# over one reference period $4\pi$ s and weighted as $V$ weighs the two estimates.

# %%
taus = np.geomspace(0.005, 0.4, 12)
tau_runs = simulate_batch([Configuration(disturbance_amplitude=0.0, actuator_time_constant=t)
                           for t in taus], "hidden")
short = np.array([estimate_drift_rate(run, 5.0) for run in tau_runs])
period = np.array([estimate_drift(run, period_start) for run in tau_runs])
short_base = case.summaries[0].drift_rate
period_base = estimate_drift(case.matched, period_start)
print(f"matched plant: 5 s trend {short_base:.5f} 1/s, one-period drift {period_base:.5f}")
print(f"{'tau':>7} {'5 s trend':>10} {'one-period drift':>17}")
for tau, a, b in zip(taus, short, period):
    print(f"{tau:>7.3f} {a:>10.5f} {b:>17.5f}")
fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
ax.loglog(taus, short / short_base, "o-", label="5 s trend / matched")
ax.loglog(taus, period / period_base, "s-", label="one-period drift / matched")
ax.axhline(1.0, color="k", ls="--", lw=1)
ax.set(xlabel="actuator time constant tau [s]", ylabel="relative to the matched plant",
       title="A short window reads the wobble as drift")
ax.legend()
plt.show()

# %%
small = taus < 0.05
claim("the 5 s trend grows with tau from 0.05 s on, to more than nine times the matched "
      "plant's at 0.4 s", np.all(np.diff(short[~small]) > 0) and short[-1] > 9 * short_base,
      ratio=short[-1] / short_base)
claim("over one reference period the drift never exceeds the matched plant's, and falls as "
      "tau grows", np.all(period <= period_base * 1.001) and np.all(np.diff(period) < 0),
      largest_ratio=np.max(period / period_base))

# %% [markdown]
# The two measures disagree, and the short one is wrong. Over 5 s, less than half
# of the reference's period, the estimates' periodic wobble with the reference looks
# like a trend, and the actuator's lag enlarges the wobble. Over a whole period, in
# $V$'s metric, the estimates move no faster than in the matched plant. Drift,
# measured properly, does not reveal the actuator here. What does is identifying the
# input channel's lag (notebook 08). A drift monitor is still worth having, for the
# drift of notebook 03, but its window must cover the reference's period.
#
# ## 3. High adaptation gain is not a substitute for model validation
#
# Scale the whole adaptation gain $\Gamma = \mathrm{diag}(4, 1.5)$ from a quarter to 64
# times, in both plants.

# %%
scales = [0.25, 1.0, 4.0, 16.0, 64.0]
results = {s: sweep([Configuration(gamma1=4 * g, gamma2=1.5 * g) for g in scales], s)
           for s in ("matched", "hidden")}
print(f"{'Gamma x':>8} | {'matched: max|e| 15-20 s':>24} | {'hidden: max|e| 15-20 s':>23} "
      f"{'theta_hat(20 s)':>18}")
for i, g in enumerate(scales):
    estimate = ", ".join(f"{v:.2f}" for v in results["hidden"].theta_hat_final[i])
    print(f"{g:>8} | {results['matched'].steady_state_error[i]:>24.4f} | "
          f"{results['hidden'].steady_state_error[i]:>23.4f} {estimate:>18}")
fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
for scenario, result in results.items():
    ax.loglog(scales, result.steady_state_error, "o-", label=scenario)
ax.set(xlabel="adaptation gain scale", ylabel="max |e| over 15-20 s",
       title="More adaptation helps the right model, and hurts the wrong one")
ax.legend()
plt.show()

# %% [markdown]
# The feedback gain $k$ tells the same story from the other side:

# %%
gains = [1.0, 3.0, 10.0, 30.0, 100.0]
k_results = {s: sweep_grid(Configuration(), s, {"feedback_gain": gains})
             for s in ("matched", "hidden")}
print(f"{'k':>6} | {'matched: max|e| 15-20 s':>24} | {'hidden: max|e| 15-20 s':>23}")
for i, k in enumerate(gains):
    print(f"{k:>6.0f} | {k_results['matched'].steady_state_error[i]:>24.4f} | "
          f"{k_results['hidden'].steady_state_error[i]:>23.4f}")

k_audits = {3.0: audit_plant(scenario="hidden", trajectory=case.hidden),
            100.0: audit_plant(Configuration(feedback_gain=100.0), "hidden")}
for k, audit in k_audits.items():
    k_tau_hat = audit.answers[5].evidence["k_tau_identified"]
    print(f"hidden plant, k = {k:>3.0f}: online k tau_hat {k_tau_hat:.3g}, "
          f"peak |u_c| {audit.answers[5].evidence['peak_command']:.1f}, residual's work "
          f"int e Delta dt = {audit.budget.residual_work:.3g}, verdict: {audit.conclusion.value}")
low_k, high_k = k_audits[3.0], k_audits[100.0]
claim("at k = 100 the hidden plant's steady-state peak error is within 0.001 of the "
      "matched one's", abs(k_results["hidden"].steady_state_error[-1]
                           - k_results["matched"].steady_state_error[-1]) < 1e-3,
      hidden=k_results["hidden"].steady_state_error[-1],
      matched=k_results["matched"].steady_state_error[-1])
claim("its online k tau_hat grows with k as k tau does (within 10 % of 100 x 0.12 = 12)",
      abs(high_k.answers[5].evidence["k_tau_identified"] / 12 - 1) < 0.1,
      k_tau_hat=high_k.answers[5].evidence["k_tau_identified"])
claim("the command peaks above 20", high_k.answers[5].evidence["peak_command"] > 20,
      peak=high_k.answers[5].evidence["peak_command"])
claim("the verdict at k = 100 is still 'revise the model class'",
      high_k.conclusion.value == "revise the model class")
matched_gamma = results["matched"].steady_state_error
hidden_gamma = results["hidden"].steady_state_error
best = scales[int(np.argmin(hidden_gamma))]
claim("in the matched plant every increase of Gamma lowers the steady-state error",
      np.all(np.diff(matched_gamma) < 0))
claim(f"in the hidden plant the error is smallest at Gamma x {best:g}, and grows past it",
      np.all(np.diff(hidden_gamma[scales.index(best):]) > 0), smallest=min(hidden_gamma))
claim("at 64 times the gain theta2_hat ends beyond 2 in magnitude",
      abs(results["hidden"].theta_hat_final[-1][1]) > 2,
      theta2_hat=results["hidden"].theta_hat_final[-1][1])

# %% [markdown]
# Without sensor noise, a large $k$ *hides* the hidden actuator in the tracking error.
# At $k = 100$ the hidden plant tracks almost as well as the matched one. The
# structural error has not gone away, though, and it has grown: the online lag
# monitor reads $k\hat\tau$ near $k\tau = 12$, a hundred times the fast-actuator rule,
# and the verdict is still *revise*. The command peaks above 20, far beyond any real
# actuator.
# With sensor noise the tracking benefit stops near $k \approx 20$ (notebook 03).
# Feedback gain masks a wrong structure; it does not repair it.
#
# In the matched plant, every increase of $\Gamma$ lowers the error. In the hidden
# plant it is smallest at the lesson's own gain (the table's minimum, at $1\times$) and
# grows beyond it, and at 64 times $\hat\theta_2$ runs off to several units. A faster estimator
# follows the actuator lag and the disturbance more eagerly, and these are exactly
# the dynamics the model leaves out.
#
# ### The whole plane: a robustness map over $\tau$ and $k$
#
# The case study fixes one actuator ($\tau = 0.12$ s) and one feedback gain ($k = 3$).
# The map below runs the hidden-actuator loop at 30 × 30 pairs ($\tau$ from 0.01 to
# 1 s, $k$ from 0.3 to 30, logarithmic), every other value the lesson's. The left
# panel colours each cell by its 20 s RMS tracking error (start-up transient included).
# The right panel divides it by the RMS of the same loop without the actuator, with the
# same disturbance, gains, initial state and initial estimates. The estimates evolve
# differently in the two loops, so the ratio includes what the actuator does to the
# adaptation.
#
# The dashed line $k\tau = 0.1$ is a common rule of thumb: put the parasitic pole
# $-1/\tau$ a decade beyond the loop's gain. The theory behind it promises less. The
# reduced, actuator-free model is $O(\tau)$-accurate for $\tau$ small enough, with a
# constant that depends on the reduced loop (Kokotović, Khalil & O'Reilly, *Singular
# Perturbation Methods in Control*, Ch. 1; Ioannou & Sun, *Robust Adaptive Control*,
# Sec. 8.2.2 and 8.3.2).
#
# **Predict first:** below the dashed line, does the hidden plant track as well as the
# actuator-free one everywhere?

# %%
taus = np.geomspace(0.01, 1.0, 30)
map_gains = np.geomspace(0.3, 30.0, 30)
hidden_map = robustness_map(time_constants=taus, gains=map_gains)
baseline = actuator_free_rms(gains=map_gains)  # no actuator, same disturbance
comparison = compare_with_actuator_free(hidden_map, baseline)

fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), layout="constrained")
plot_against_actuator_free(hidden_map, baseline, mark=Configuration(), axes=axes)
plt.show()
c = comparison
print(f"cells that diverged within 20 s: {hidden_map.diverged.sum()} of "
      f"{hidden_map.diverged.size}")
print(f"20 s RMS / actuator-free RMS where k tau <= 0.1: median {c.fast_median:.3f}, "
      f"largest {c.fast_largest:.2f}")
print(f"  largest anywhere: {c.worst_ratio:.2f} at tau = {c.worst_time_constant:.2f} s, "
      f"k = {c.worst_gain:.1f} (k tau = {c.worst_time_constant * c.worst_gain:.1f})")
# in each tau row where a cell below the line is more than 2 % worse, which k is worst?
worst_k = [map_gains[row][np.argmax(ratios[row])]
           for row, ratios in zip(c.fast, c.ratio) if row.any() and ratios[row].max() > 1.02]
claim("no cell of the map diverged within 20 s", not hidden_map.diverged.any())
claim("every tau of the map is below 1/theta1 = 1.25 s",
      taus.max() < 1 / Configuration().theta1)
claim("below the line k tau = 0.1 the typical cell tracks within 5 % of the actuator-free "
      "loop, but some cells there are more than 50 % worse",
      c.fast_median < 1.05 and c.fast_largest > 1.5,
      median=c.fast_median, largest=c.fast_largest)
claim("below the line, in every tau row with a cell more than 2 % worse, the worst cell "
      "is the one with the smallest k", worst_k and all(k == map_gains[0] for k in worst_k),
      rows=len(worst_k))
claim("the worst cell of the map is more than five times worse, and lies where k tau > 1",
      c.worst_ratio > 5 and c.worst_time_constant * c.worst_gain > 1, ratio=c.worst_ratio)

# %% [markdown]
# Below the line the rule of thumb mostly holds, but not at small $k$. Why? Freeze the
# estimates at their true values ($\hat\theta = \theta$) and linearise at $x = 0$. The
# loop is then $\dot x = \theta_1 x + z$, $\tau\dot z = -z + u_c$ with
# $u_c = -\theta_1 x - k e + \dot r$, and eliminating $z$ gives
#
# $$ e = -\frac{\tau s\,(s - \theta_1)}{\tau s^2 + (1 - \theta_1\tau)s + k}\, r . $$
#
# Without the actuator ($\tau = 0$) this error is zero. With it, the command must carry
# the cancellation of the unstable $\theta_1 x$ ($\theta_1 = 0.8$, larger than the
# smallest gains) and the feedforward $\dot r$ through the lag. For small $\tau$, at the
# reference's $\omega_r = 0.5$ rad/s, the error's amplitude is about
# $\tau\,\omega_r\sqrt{\omega_r^2 + \theta_1^2}\,/\sqrt{k^2 + \omega_r^2}$ times the
# reference's: proportional to $\tau$, and larger the smaller $k$ is, down to
# $k \approx \omega_r$. It depends on $\tau$ and $k$ separately, not on $k\tau$ alone. That is why, in each row, the worst cell below the line is at the smallest $k$
# (in the rows where any cell there is more than 2 % worse).
# The disturbance is not the cause: removing it from both loops barely changes the
# ratios, while removing $\theta_1$ does (the cells below).
#
# The same frozen, linearised loop has the characteristic polynomial
# $\tau s^2 + (1 - \theta_1\tau)s + (k + \hat\theta_1 - \theta_1)$. It is Hurwitz when
# $\tau < 1/\theta_1$ and $k + \hat\theta_1 > \theta_1$. Every $\tau$ of the map meets
# the first condition. This is a local, frozen-parameter condition, not a stability
# proof for the adaptive loop. Over 20 s no cell diverged, but that is an observation,
# not a guarantee.

# %%
quiet = Configuration(disturbance_amplitude=0.0)
quiet_map = robustness_map(quiet, time_constants=taus, gains=map_gains)
quiet_comparison = compare_with_actuator_free(quiet_map, actuator_free_rms(quiet, map_gains))
# a slow actuator and a small gain, below the line: (tau, k) = (0.33, 0.3)
with_theta1 = actuator_ratio(Configuration(), 0.33, 0.3)
without_theta1 = actuator_ratio(Configuration(theta1=0.0), 0.33, 0.3)
point_ratio = actuator_ratio(Configuration())  # the case study's own (0.12, 3)
print(f"largest ratio below the line: with the disturbance {c.fast_largest:.3f}, "
      f"without it {quiet_comparison.fast_largest:.3f}")
print(f"at (tau, k) = (0.33, 0.3): ratio {with_theta1:.2f} with theta1 = 0.8, "
      f"{without_theta1:.2f} with theta1 = 0")
print(f"the case study's point (0.12, 3): ratio {point_ratio:.3f}")
claim("without the disturbance the largest ratio below the line moves by less than 5 %",
      abs(quiet_comparison.fast_largest / c.fast_largest - 1) < 0.05,
      with_d=c.fast_largest, without_d=quiet_comparison.fast_largest)
claim("at (0.33, 0.3) the ratio is above 1.5 with theta1 = 0.8 and below 1.1 with theta1 = 0",
      with_theta1 > 1.5 and without_theta1 < 1.1, with_theta1=with_theta1,
      without_theta1=without_theta1)
claim("the case study's point tracks within 20 % of the actuator-free loop",
      point_ratio < 1.2, ratio=point_ratio)

# %% [markdown]
# The case study's point (the red cross, $k\tau = 0.36$) lies beyond the rule of
# thumb, yet its 20 s RMS is only a little above the actuator-free loop's (the claim
# gives the figure). Tracking does not reveal the actuator. The lag identification of
# section 2 and notebook 08 does.
#
# The report draws the same map at 100 × 100 cells (`robustness_map()` with its
# defaults: $10^4$ closed loops; the README's benchmarks give its time), and
# `adaptive-audit map` prints and plots it from the command line.
#
# ## 4. Robust modifications bound symptoms, not every cause
#
# Leakage and projection keep the estimates in check. Do they make the hidden plant
# acceptable? Audit each variant with the monitors of notebook 08.

# %%
variants = {"none": {}, "leakage 0.2": {"leakage": 0.2}, "leakage 1.0": {"leakage": 1.0},
            "projection |theta_hat| <= 0.5": {"projection_bound": 0.5},
            "e-modification 1.0": {"e_modification": 1.0}}
print(f"{'modification':<30} {'max|theta_hat|':>14} {'RMS e':>8} {'k tau_hat':>10} "
      f"{'verdict':>24}")
modified = {}
for name, changes in variants.items():
    audit = audit_plant(Configuration(gamma1=64.0, gamma2=24.0, **changes), "hidden")
    run = audit.trajectory
    k_tau_hat = audit.answers[5].evidence["k_tau_identified"]
    modified[name] = (np.nanmax(np.abs(run.theta_hat)), rms_tracking_error(run),
                      k_tau_hat / audit.thresholds.bandwidth_ratio, audit.conclusion.value)
    print(f"{name:<30} {modified[name][0]:>14.3f} {modified[name][1]:>8.4f} "
          f"{k_tau_hat:>10.3f} {audit.conclusion.value:>24}")
cut = 1 - modified["leakage 1.0"][0] / modified["none"][0]
ratios = [v[2] for v in modified.values()]
claim(f"strong leakage cuts the largest estimate by {100 * cut:.0f} %", 0.2 < cut < 0.35,
      unmodified=modified["none"][0], leakage=modified["leakage 1.0"][0])
claim("projection keeps every estimate within its bound (to the integrator's 1e-6)",
      modified["projection |theta_hat| <= 0.5"][0] <= 0.5 + 1e-6)
spread = (f"{min(ratios):.1f}" if f"{min(ratios):.1f}" == f"{max(ratios):.1f}"
          else f"{min(ratios):.1f} to {max(ratios):.1f}")
claim(f"in every variant the online k tau_hat is {spread} "
      "times the fast-actuator rule, and the verdict is revise",
      min(ratios) > 2 and all(v[3] == "revise the model class" for v in modified.values()))

# %% [markdown]
# This is the high-gain hidden plant of point 3 ($\Gamma$ 16 times the lesson's).
# Leakage and projection hold the estimates down: projection by construction, a
# strong leakage by about a quarter (the claim above gives the figure). The
# e-modification at this setting changes little. In every variant the lag monitor
# still reads the actuator (the claim gives the range against the rule) and the
# verdict stays *revise*. The actuator is still outside the model class (and the
# disturbance still in $\Delta$), and no change to the adaptive law puts it in.
#
# ## 5. Hybrid architectures allocate uncertainty to mechanisms
#
# A supervisory monitor is one of those mechanisms. It does not try to adapt the
# mismatch away. It detects it. Below, the prediction error of the nominal model,
# causally filtered by the monitors' $F(s) = \lambda^2/(s+\lambda)^2$ (no numerical
# derivative) and RMS over a sliding 2 s window, is what such a supervisor would watch.
# It mixes $\tilde\theta^T\phi$ with $\Delta$, so it is a detector, not a diagnosis: the
# audit's identification (notebook 08) says which cause.

# %%
window = 2000  # samples: 2 s at dt = 1e-3
fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
late_range = {}
for run in (case.matched, case.hidden):
    error = filtered_prediction_error(run)
    running = np.sqrt(np.convolve(error**2, np.ones(window) / window, mode="valid"))
    times = run.time[window - 1:]
    ax.semilogy(times, running, label=run.scenario.value)
    late = times > 8.0  # after the start-up transient
    late_range[run.scenario.value] = (running[late].min(), running[late].max())
    print(f"{run.scenario.value:>8}: after 8 s the running value ranges "
          f"{running[late].min():.3f} to {running[late].max():.3f}")
ax.set(xlabel="time [s]", ylabel="RMS prediction error, 2 s window",
       title="A supervisor watching the nominal model's prediction error")
ax.legend()
plt.show()
claim("after the start-up transient (8 s) the hidden plant's running prediction error "
      "stays above the matched plant's everywhere",
      late_range["hidden"][0] > late_range["matched"][1],
      hidden_lowest=late_range["hidden"][0], matched_highest=late_range["matched"][1])

# %% [markdown]
# In a hybrid design, this flag would hand control to a mechanism built for the
# uncertainty it reveals: an actuator model in the nominal controller, a disturbance
# observer, saturation logic, or a safe backup controller. It would not be left to
# an estimator that can only move two coefficients of $x$ and $x^3$.
#
# ## Explore: the case study with the monitors lit
#
# Choose the plant, its actuator, the adaptation and feedback gains and the
# disturbance, and watch which of the audit's online monitors flag. The sliders re-run
# the loop when you release them (without a kernel, this is the figure at the
# lesson's values).

# %%
explorer = case_study_explorer()
explorer.show()

# %% [markdown]
# ## Summary
#
# 1. The matched loop tracks while its estimates stay far from $\theta$: tracking is
#    no proof of parameter correctness.
# 2. A trend fitted over less than a reference period reads the estimates' wobble as
#    drift; over a full period the hidden plant's estimates drift no faster. The
#    lag in the input channel, identified online, is what reveals the actuator.
# 3. Raising $\Gamma$ helps the right model and, past a point, hurts the wrong one.
#    Over the $(\tau, k)$ plane the rule of thumb $k\tau \le 0.1$ fails at small $k$,
#    where the lag must carry the cancellation of $\theta_1 x$; and where the actuator
#    costs little tracking, it is still there.
# 4. Leakage, projection and e-modification bound the estimates, but the audit still
#    says *revise*.
# 5. A supervisor watching the nominal model's filtered prediction error separates the
#    two plants once the start-up transient has passed; the audit's identification
#    names the cause. Detection belongs to the
#    architecture, not to the adaptive law.

# %%
claims_summary()
