# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Why arbitrary unknown nonlinearities cannot be adapted to
#
# *Chapter 18, Lesson 5, Section 8.*
#
# A controller is *causal*: it chooses $u(t)$ from what it has measured so far.
# Suppose the admitted plant class contains two systems, $P_1$ and $P_2$. They
# produce the same measured history on $[0, T]$, and then need *opposite* control
# to stay stable. At time $T$ the controller knows the same thing about both, so it
# must act the same way on both, and that action cannot be right for both. What this
# proves is limited, and worth stating exactly (below): no causal controller can make
# $|x|$ decrease *right after* the change in both plants. It does not prove that no
# controller can eventually stabilise both: a Nussbaum gain survives a single sign
# flip (notebook 04), at the price of extra assumptions and large transients (Xie and
# Guo's work on the limits of adaptive feedback makes such impossibility statements
# rigorous for whole classes). Structural assumptions are what exclude such pairs.
#
# **You will** build such a pair, run three fixed-sign causal controllers on it, and
# check that each one fails at least one of the plants.
#
# **You will learn** which structural assumptions of Section 3 rule out
# indistinguishable pairs, and why learning-based controllers face the same limit.
#
# **You need** nothing beyond a scalar linear ODE.

# %%
import matplotlib.pyplot as plt
import numpy as np

from adaptive_audit.claims import claim, summary
from adaptive_audit.plants.indistinguishability import CONTROLLERS, PLANTS, simulate_plant_pair

# %% [markdown]
# ## The pair
#
# Both plants are $\dot x = a x + b(t)u$ with $a = 1$, so they are unstable in open
# loop. $P_1$ has $b = +1$ throughout. $P_2$ has $b = +1$ until $T = 5$ s and
# $b = -1$ after: a hidden mode change that reverses the input direction. On
# $[0, T]$ they are literally the same system.

# %%
for name, (before, after) in PLANTS.items():
    print(f"{name}: b = {before:+.0f} before T, {after:+.0f} after")

# %% [markdown]
# ## Three causal controllers
#
# Each applies $u = -c\,k\,x$ with $k = 3$, with its own sign schedule $c$:
#
# * *assume b = +1*: the textbook choice, given that $b = +1$ was observed on
#   $[0, T]$;
# * *assume b = -1*: the opposite bet;
# * *flip the sign at T*: a controller that somehow anticipates the change.

# %%
runs = {name: simulate_plant_pair(name) for name in CONTROLLERS}
print(f"{'controller':<20} {'max |x1 - x2| on [0, T]':>24} {'P1':>10} {'P2':>10}")
for name, run in runs.items():
    outcome = ["diverges" if d else "stable" for d in run.diverged]
    print(f"{name:<20} {run.history_gap:>24.1e} {outcome[0]:>10} {outcome[1]:>10}")
claim("every controller sees identical histories on [0, T]",
      all(run.history_gap == 0.0 for run in runs.values()))
claim("every one of the three fails at least one plant",
      all(any(run.diverged) for run in runs.values()))

# %%
fig, axes = plt.subplots(1, 3, figsize=(12, 3.5), sharey=True, layout="constrained")
for ax, (name, run) in zip(axes, runs.items()):
    ax.semilogy(run.time, np.abs(run.x1), label="P1")
    ax.semilogy(run.time, np.abs(run.x2), "--", label="P2")
    ax.axvline(run.switch_time, color="k", lw=0.8)
    ax.set(title=name, xlabel="time [s]")
axes[0].set_ylabel("|x(t)| (curves end where |x| leaves 10)")
axes[0].legend()
plt.show()

# %% [markdown]
# Until the vertical line, each panel's two curves are one curve. After it, the
# textbook controller keeps $P_1$ converging and drives $P_2$ away at the rate
# $a + k = 4$. The anticipating controller does the reverse. The opposite bet
# destabilizes both plants from the start.
#
# Could a cleverer controller probe the plant? Before $T$ there is nothing to find:
# the plants are identical, so any probing input gets identical responses. After
# $T$ the controller has to learn the new sign while an unstable plant grows. That
# can work (the Nussbaum gains of Chapter 16 do it), but only with extra assumptions:
# a known bound on how fast things change, and a plant that cannot escape while the
# controller searches. No finite horizon of data rules out a change that has not
# happened yet.
#
# **What holds for every causal controller.** At $T$ both plants have the same state
# $x(T) \ne 0$ and receive the same input $u(T)$ (it depends on the common history;
# assume $u$ right-continuous). Then $\tfrac{d}{dt}\tfrac12 x^2 = x(ax + u)$ in $P_1$ and
# $x(ax - u)$ in $P_2$, whose sum is $2ax^2 > 0$ for $a > 0$: in at least one plant
# $|x|$ grows right after $T$, whatever the controller. The three runs show it:

# %%
after = {}
for name, run in runs.items():
    just = np.searchsorted(run.time, run.switch_time + 1e-3)
    x1, x2 = run.x1[just], run.x2[just]
    if np.isnan(x1) or np.isnan(x2):
        print(f"{name:<20} both plants had already escaped before T")
        continue
    after[name] = (x1 * (1.0 * x1 + run.u1[just]), x2 * (1.0 * x2 - run.u2[just]))
    print(f"{name:<20} d(x^2/2)/dt just after T: P1 {after[name][0]:+.3g}, "
          f"P2 {after[name][1]:+.3g}")
claim("for each controller that reaches T, |x| grows right after T in at least one plant",
      len(after) == 2 and all(max(v) > 0 for v in after.values()),
      controllers_reaching_T=len(after))

# %% [markdown]
# ## What excludes such pairs
#
# The guarantee returns as soon as the admitted class excludes the pair:
#
# * a **known control direction** (assumption 2 of Section 3) forbids $P_2$;
# * **no hidden modes**, a known state dimension and time-invariant structure,
#   forbid the switch itself;
# * **identifiability and excitation** make histories distinguish plants that
#   differ;
# * a **bounded uncertainty class** or a known normal form restrict what can differ.
#
# The lesson's remark about learning-based controllers applies here too. Their
# guarantees rest on a hypothesis class, on data coverage and on exploration. The
# structural knowledge has moved, into the architecture or the prior, but it has
# not disappeared.
#
# ## Summary
#
# * Two plants that agree on $[0, T]$ give any causal controller the same
#   information at $T$. If they then need opposite actions, one of them fails.
# * All three controllers above fail at least one plant, with identical histories
#   up to $T$.
# * No causal controller makes $|x|$ decrease right after the change in both plants
#   ($x(ax+u) + x(ax-u) = 2ax^2 > 0$). Eventual stabilisation of both is not excluded
#   by this pair (a Nussbaum gain achieves it for one flip); guarantees for a class
#   come from structural assumptions that rule such pairs out.

# %%
summary()
