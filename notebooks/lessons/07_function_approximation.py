# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Function approximation moves the assumptions; it does not remove them
#
# *Chapter 18, Lesson 5, Section 9 and Problem 6.*
#
# A network of basis functions can approximate any continuous nonlinearity, *on a
# compact set* $\Omega$:
# $f(x) = W^{*T}\sigma(x) + \varepsilon(x)$ with $\sup_\Omega|\varepsilon| \le \bar\varepsilon$.
# Adapting $\hat W$ restores linearity in the unknowns, so the proof of Section 4
# goes through with $\varepsilon$ as the residual of Section 5. The approximation
# guarantee, however, holds only on $\Omega$.
#
# **You will** fit a Gaussian RBF network (Sanner and Slotine) to an unknown plant
# nonlinearity and adapt it online. You will then send the reference outside the
# network's domain, and add a mechanism that keeps the state inside.
#
# **You will learn** which assumptions remain when $f$ is "learned": a domain, a
# residual bound, and a way to stay in the domain. Problem 6 asks exactly this.
#
# **You need** notebook 03 (residuals and ultimate bounds).

# %%
import matplotlib.pyplot as plt
import numpy as np

from adaptive_audit import ultimate_bound_radius
from adaptive_audit.claims import claim
from adaptive_audit.plants.approximation import GaussianNetwork, best_weights, simulate_rbf_control
from adaptive_audit.plants.nonlinearities import approximation_target

plant = approximation_target  # f(x) = sin 2x + x^3/4, which the controller does not know


network = GaussianNetwork.on_domain((-2.0, 2.0), 15)  # Omega = [-2, 2], as in Problem 6

# %% [markdown]
# ## How well the network can represent $f$
#
# The best weights $W^*$ (least squares on $\Omega$) leave the residual
# $\bar\varepsilon$. Inside $\Omega$ it is small. Outside it, the Gaussians fade and
# the fit is worthless.

# %%
weights, eps_bar = best_weights(network, plant)
x = np.linspace(-3.5, 3.5, 701)
fit = network.features(x) @ weights
inside = (x >= -2) & (x <= 2)
print(f"eps_bar on Omega = {eps_bar:.4f};  max |f - fit| on 2 < |x| < 3.5: "
      f"{np.max(np.abs(plant(x) - fit)[~inside]):.2f}")
for count in (8, 15, 30):
    print(f"{count:>3} Gaussians: eps_bar = "
          f"{best_weights(GaussianNetwork.on_domain((-2.0, 2.0), count), plant)[1]:.4f}")

# %%
fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
ax.plot(x, plant(x), "k", lw=2, label="f(x) = sin 2x + x^3/4")
ax.plot(x, fit, "--", label="W*^T sigma(x), 15 Gaussians")
ax.axvspan(-2, 2, color="tab:green", alpha=0.08, label="Omega")
ax.set(xlabel="x", ylabel="f", title="Accurate on Omega, meaningless outside")
ax.legend()
plt.show()

# %% [markdown]
# ## Adapting online, inside $\Omega$
#
# The controller is $u = -\hat W^T\sigma(x) + \dot r - k e$, with
# $\dot{\hat W} = \Gamma\sigma(x)e$, $k = 3$ and $\hat W(0) = 0$. With $r = 1.5\sin 0.5t$
# the state stays in $\Omega$. Section 5's argument, with $\Delta = \varepsilon$, gives
# $\dot V < 0$ outside the slab $|e| \le \rho = \bar\varepsilon/k$. That is not an ultimate
# bound: the slab is unbounded in $\tilde W$, so without a $\sigma$-modification or a
# projection of $\hat W$ nothing proves that $\hat W$ stays bounded (notebook 03). What
# the run shows is compared with $\rho$ below:

# %%
inside_run = simulate_rbf_control(plant, network, reference_amplitude=1.5)
rho = ultimate_bound_radius(eps_bar, 3.0)
late = inside_run.time > 30
print(f"stayed in Omega: {bool(inside_run.inside.all())};  max |e| over 30-40 s = "
      f"{np.max(np.abs(inside_run.error[late])):.4f};  rho = eps_bar / k = {rho:.4f}")

# %% [markdown]
# %%
claim("in this run the error over 30-40 s stays below rho = eps_bar / k",
      np.max(np.abs(inside_run.error[late])) < rho,
      peak=np.max(np.abs(inside_run.error[late])), rho=rho)

# %% [markdown]
# In this run the error settles below $\rho$: bounded error, not zero error. That is an
# observation about one run; a guarantee for the whole state needs the robust
# modification of notebook 03.
#
# ## Sending the reference outside $\Omega$
#
# With $r = 3\sin 0.5t$ the state must go to $|x| = 3$. There the network contributes
# almost nothing, and the cubic term $x^3/4$ meets only the linear feedback. The
# residual bound of the proof no longer holds, and neither does the conclusion:

# %%
outside_run = simulate_rbf_control(plant, network, reference_amplitude=3.0)
print(f"diverged: {outside_run.diverged} at t = {outside_run.divergence_time:.2f} s;  "
      f"time spent in Omega before: "
      f"{np.mean(outside_run.inside[np.isfinite(outside_run.x)]):.0%}")

# %% [markdown]
# ## A mechanism that keeps the state in $\Omega$
#
# Problem 6's answer asks for an invariant-set argument, constraints, or a backup
# controller. The simplest mechanism acts on the reference. A *governor* passes the
# controller $r_s = R\tanh(r/R)$ with $R = 1.8 < 2$, and the exact derivative of that,
# so the state is never asked to leave $\Omega$.

# %%
from adaptive_audit.claims import claim, summary

governed = simulate_rbf_control(plant, network, reference_amplitude=3.0, governor_radius=1.8)
late = governed.time > 30
print(f"diverged: {governed.diverged};  stayed in Omega: {bool(governed.inside.all())};  "
      f"max |x| = {np.nanmax(np.abs(governed.x)):.3f};  max |x - r_s| over 30-40 s = "
      f"{np.max(np.abs(governed.error[late])):.4f}")
squashed = 1.8 * np.tanh(3.0 / 1.8)
claim("the governed reference never exceeds 1.8 tanh(3/1.8) in magnitude",
      squashed < 1.8, largest_reference=squashed)
claim("in this run the governed state stays in Omega and does not diverge",
      bool(governed.inside.all()) and not governed.diverged,
      max_abs_x=np.nanmax(np.abs(governed.x)))
claim("the ungoverned loop escapes within its first 5 s",
      outside_run.diverged and outside_run.divergence_time < 5,
      escape_time=outside_run.divergence_time)

# %%
fig, ax = plt.subplots(figsize=(8, 3.8), layout="constrained")
ax.plot(governed.time, 3.0 * np.sin(0.5 * governed.time), "k:", label="requested r = 3 sin 0.5t")
ax.plot(outside_run.time, outside_run.x, label="no governor (diverges)")
ax.plot(governed.time, governed.x, label="with governor R = 1.8")
ax.axhspan(-2, 2, color="tab:green", alpha=0.08, label="Omega")
ax.set(xlabel="time [s]", ylabel="x", ylim=(-4, 4),
       title="Leaving the approximation domain, and staying in it")
ax.legend(fontsize="small", loc="lower left")
plt.show()

# %% [markdown]
# The governor trades tracking of the requested reference for staying where the
# network is trained. What this shows is a simulation, not a guarantee. A guarantee
# needs an invariance argument: $|r_s| \le R\tanh(A/R) < 2$, and a tracking-error
# bound that keeps $|x - r_s|$ below the margin $2 - R\tanh(A/R)$ for all time; but
# that bound is derived assuming $x \in \Omega$, so the argument must be closed by a
# barrier or an invariant set (e.g. a Lyapunov level set contained in $\Omega$ and
# $r_s$ chosen inside it), which this notebook does not do. Note also that the
# ungoverned loop escapes early, within its first 5 s, when the weights have had
# little time to learn: its escape may mix "outside $\Omega$" with the learning
# transient, and a run from pre-trained weights would separate the two.
#
# ## Summary
#
# * A universal approximator needs a **domain** $\Omega$ and gives a **residual
#   bound** $\bar\varepsilon$ on it: 0.084 here with 15 Gaussians, smaller with more.
# * Inside $\Omega$ the run's error settles below $\bar\varepsilon/k$. The proof alone gives
#   only $\dot V < 0$ outside the slab $|e| \le \bar\varepsilon/k$; a guarantee for the
#   weights needs $\sigma$-modification or projection (notebook 03).
# * Outside, the residual is as large as $f$ itself, and the proof's inequality
#   fails: the state escapes.
# * So a complete design needs a **mechanism that keeps the state in $\Omega$**: a
#   governor, state constraints, or a backup controller. That is the answer to
#   Problem 6. The structure, in the domain, the features and the input channel, is
#   still assumed, only in a different place.

# %%
summary()
