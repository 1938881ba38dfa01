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
import matplotlib.pyplot as plt
import numpy as np

from adaptive_audit import AuditThresholds, Configuration, audit_plant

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

# %% [markdown]
# The matched plant passes. Its Lyapunov identity holds to rounding error, nothing
# is left of the residual, and the monitors are quiet, except excitation. The
# excitation monitor is not a mismatch monitor: it says that this reference will not
# identify $\theta$ (notebook 02), which a tracking design may accept.
#
# The hidden plant fails on four counts:
#
# * the nominal model's prediction error stays at the residual's size;
# * the estimates keep drifting;
# * the identity misses by 20% of $V(0)$, which is exactly the residual's work
#   $\int e\Delta\,dt$;
# * and $k\tau = 0.36$ is far from the $k\tau \ll 1$ that would let one ignore the
#   actuator.
#
# ## The monitors side by side

# %%
names = [m.name for m in audits["matched"].monitors]
fig, axes = plt.subplots(1, 3, figsize=(11, 3.2), layout="constrained")
for ax, index in zip(axes, range(3)):
    values = [audits[s].monitors[index].value for s in audits]
    ax.bar(list(audits), values, color=["tab:blue", "tab:orange"])
    ax.axhline(audits["matched"].monitors[index].threshold, color="k", ls="--", label="threshold")
    ax.set_title(names[index])
    ax.legend(fontsize="small")
fig.suptitle("Online monitors over the last 5 s (excitation flags when BELOW its threshold)")
plt.show()

# %% [markdown]
# ## When would a faster actuator be acceptable?
#
# The hidden plant carries two departures from the model: the actuator and the
# disturbance $d = 0.08\sin 4t$. Their RMS alone, $0.08/\sqrt2 \approx 0.057$, is above
# the residual monitor's threshold. To see the actuator on its own, audit the
# plant for a range of time constants, with the disturbance on and off:

# %%
taus = [0.005, 0.01, 0.02, 0.05, 0.12, 0.3]
print(f"{'tau':>6} {'k tau':>6} | {'residual est.':>13} {'drift':>8} {'verdict':>9} | "
      f"{'no d: residual est.':>19} {'drift':>8} {'verdict':>9}")
table = []
for tau in taus:
    with_d = audit_plant(Configuration(actuator_time_constant=tau), "hidden")
    without_d = audit_plant(Configuration(actuator_time_constant=tau, disturbance_amplitude=0.0),
                            "hidden")
    row = [tau, 3 * tau]
    for audit in (with_d, without_d):
        row += [audit.monitors[0].value, audit.monitors[1].value, audit.justified]
    table.append(row)
    print(f"{tau:>6} {3 * tau:>6.3f} | {row[2]:>13.4f} {row[3]:>8.5f} "
          f"{'ok' if row[4] else 'revise':>9} | {row[5]:>19.4f} {row[6]:>8.5f} "
          f"{'ok' if row[7] else 'revise':>9}")

# %%
values = np.array(table, dtype=float)
fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
ax.loglog(values[:, 0], values[:, 2], "o-", label="with d(t)")
ax.loglog(values[:, 0], values[:, 5], "s-", label="actuator only")
ax.axhline(thresholds.residual_estimate, color="k", ls="--", label="threshold")
ax.set(xlabel="actuator time constant tau [s]", ylabel="residual estimate",
       title="The residual monitor against the actuator's speed")
ax.legend()
plt.show()

# %% [markdown]
# Without the disturbance, the residual monitor falls with $\tau$, to the matched
# plant's level (about 0.0185) once $\tau$ is a few hundredths of a second. There the
# actuator is fast enough for the nominal model, and the verdict follows the
# $k\tau \le 0.1$ test. Note the lesson's own $\tau = 0.12$ without the disturbance:
# the residual monitor stays below its threshold, and it is the drift monitor that
# flags. No single monitor catches every departure, which is why the audit reads
# several. With the disturbance, no actuator
# speed helps: $d(t)$ is a second departure, and no modification of the adaptive law
# removes it from the model class. Section 17's fourth point says robust
# modifications bound symptoms, not causes. Notebook 09 tests it.
#
# ## Summary
#
# * The seven questions become computable once each is tied to a signal: the
#   regressor identity (the Lyapunov budget), the residual (its measured bound), the
#   domain (the peak state), the guards (modifications, command peak, $k\tau$), and
#   the monitors.
# * The residual estimate, the prediction error of the nominal model, is the
#   monitor that separates the two plants. The estimates' drift helps. Low
#   excitation warns about identifiability, not about structure.
# * A verdict is only as good as its thresholds, so the audit states them.
