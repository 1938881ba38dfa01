# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # What remains when the model class is incomplete
#
# *Chapter 18, Lesson 5, Section 5.*
#
# If the plant is not exactly in the model class, a residual $\Delta$ is left in the
# error equation after the adaptive cancellation. The Lyapunov argument then no
# longer gives $e \to 0$. It gives a radius outside which $V$ decreases: uniform
# ultimate boundedness.
#
# **You will** derive that radius with Young's inequality and check each step with
# sympy. You will find the weight $\varepsilon$ that makes the radius smallest,
# compare the radius with simulated errors, and see what a larger feedback gain buys
# and what it costs.
#
# **You will learn** what the radius does and does not promise, and why "increase
# $k$" stops working once the actuator's bandwidth and sensor noise are part of the
# loop.
#
# **You need** the exact cancellation of Section 4 (notebook 02).

# %%
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp

from adaptive_audit import (
    Configuration,
    optimal_young_epsilon,
    residual_bound,
    rms_tracking_error,
    simulate,
    simulate_batch,
    steady_state_error,
    ultimate_bound_radius,
)

# %% [markdown]
# ## The derivation, step by step
#
# With a residual, the error equation is
# $\dot e = -ke + \tilde\theta^T\phi + \Delta$ with $|\Delta| \le \bar\Delta$. The same
# adaptive law cancels the same cross term, so
#
# $$\dot V = -k e^2 + e\Delta.$$
#
# **Young's inequality.** For any $\varepsilon > 0$,
# $e\Delta \le \frac{\varepsilon}{2}e^2 + \frac{1}{2\varepsilon}\bar\Delta^2$. The
# reason is an exact identity: the gap between the two sides is a sum of two
# non-negative terms.

# %%
e, Delta, Delta_bar = sp.symbols("e Delta Delta_bar", real=True)
eps, k = sp.symbols("epsilon k", positive=True)
gap = eps / 2 * e**2 + Delta_bar**2 / (2 * eps) - e * Delta
squares = (sp.sqrt(eps) * e - Delta / sp.sqrt(eps)) ** 2 / 2 + (Delta_bar**2 - Delta**2) / (2 * eps)
assert sp.expand(gap - squares) == 0
print("eps/2 e^2 + Delta_bar^2/(2 eps) - e Delta =", squares)
print("both terms are >= 0 when |Delta| <= Delta_bar, so Young's inequality holds")

# %% [markdown]
# **The bound on $\dot V$.** Substituting gives
# $\dot V \le -(k - \tfrac{\varepsilon}{2})e^2 + \frac{\bar\Delta^2}{2\varepsilon}$. For
# $0 < \varepsilon < 2k$ the right side is negative once $|e|$ exceeds its positive
# root:

# %%
V_dot = -k * e**2 + e * Delta
bound = -(k - eps / 2) * e**2 + Delta_bar**2 / (2 * eps)
assert sp.expand(V_dot - bound + gap) == 0  # V_dot = bound - gap <= bound
rho = Delta_bar / sp.sqrt(2 * eps * (k - eps / 2))
assert sp.simplify(bound.subs(e, rho)) == 0   # the bound vanishes at |e| = rho ...
assert sp.diff(bound, e, 2) == -2 * (k - eps / 2)  # ... and opens downward when eps < 2k
print("rho(eps) =", rho)

# %% [markdown]
# **The best $\varepsilon$.** The radius is smallest where
# $2\varepsilon(k - \varepsilon/2)$ is largest. Set the derivative to zero:

# %%
critical = sp.solve(sp.diff(2 * eps * (k - eps / 2), eps), eps)
assert critical == [k] and sp.diff(2 * eps * (k - eps / 2), eps, 2) < 0
print("eps* =", critical[0], "   rho(eps*) =", sp.simplify(rho.subs(eps, k)))
print("library:", optimal_young_epsilon(4.0), "for k = 4")

# %% [markdown]
# So $\varepsilon^* = k$ and $\rho^* = \bar\Delta/k$. Problem 2 of the lesson takes
# $\bar\Delta = 0.2$ and $k = \varepsilon = 4$, which is this optimum:

# %%
print(f"Problem 2: rho = {ultimate_bound_radius(0.2, 4.0, 4.0):.4f}")
print(f"other eps: rho(eps=1) = {ultimate_bound_radius(0.2, 4.0, 1.0):.4f}, "
      f"rho(eps=7) = {ultimate_bound_radius(0.2, 4.0, 7.0):.4f}")

# %% [markdown]
# ## The radius against simulations
#
# Give the matched plant a disturbance $d = A_d\sin\omega_d t$, so that
# $\Delta = d$ and $\bar\Delta = A_d$, and compare the peak error over the last 5 s
# with $\rho = A_d/k$.

# %%
cases = [(0.2, 4.0, 4.0), (0.2, 4.0, 0.5), (0.1, 2.0, 4.0), (0.2, 8.0, 2.0), (0.5, 2.0, 1.0)]
print(f"{'A_d':>5} {'k':>4} {'w_d':>5} {'rho = A_d/k':>12} {'max |e|, last 5 s':>18}  inside?")
outside_cases = []
for amplitude, gain, frequency in cases:
    run = simulate(Configuration(disturbance_amplitude=amplitude, feedback_gain=gain,
                                 disturbance_frequency=frequency), "matched")
    radius = ultimate_bound_radius(residual_bound(run), gain)
    peak = steady_state_error(run, 5.0)
    print(f"{amplitude:>5} {gain:>4} {frequency:>5} {radius:>12.4f} {peak:>18.4f}  "
          f"{'yes' if peak <= radius else 'NO'}")
    if peak > radius:
        outside_cases.append((run, radius))

# %% [markdown]
# The Problem 2 case ends well inside its radius, and so do two others. Two cases do
# not, and that is not a contradiction. The proof says that $V$ decreases while
# $|e| > \rho$, and
# $V$ also contains the parameter error $\tilde\theta$. The set $|e| \le \rho$ is not a
# level set of $V$: energy stored in $\tilde\theta$ can push $e$ past $\rho$ for a
# while, as long as $V$ as a whole goes down. What can be checked is exactly the
# claim: along both runs, $\dot V < 0$ at every sample where $|e| > \rho$.

# %%
for run, radius in outside_cases:
    v_rate = np.gradient(run.lyapunov, run.time)
    outside = np.abs(run.error) > radius * 1.01  # a 1% margin for the finite difference
    print(f"A_d = {run.config.disturbance_amplitude}, k = {run.config.feedback_gain:g}: "
          f"{outside.sum()} samples with |e| > rho, {int(np.sum(v_rate[outside] >= 0))} of "
          f"them with dV/dt >= 0")
    assert outside.any() and np.all(v_rate[outside] < 0)
run, radius = outside_cases[-1]

# %%
fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, layout="constrained")
top.plot(run.time, np.abs(run.error), label="|e(t)|")
top.axhline(radius, color="k", ls="--", label="rho = Delta_bar / k")
top.set(ylabel="|e|", title="A_d = 0.5, k = 2: the error may pass rho ...")
top.legend()
bottom.plot(run.time, run.lyapunov)
bottom.set(xlabel="time [s]", ylabel="V", title="... while V keeps falling whenever it does")
plt.show()

# %% [markdown]
# ## What raising $k$ buys, and what it costs
#
# $\rho^* = \bar\Delta/k$ suggests a cure: raise $k$. That holds only if $\bar\Delta$
# does not grow with $k$. Now take the hidden-actuator plant ($\tau = 0.12$ s) with
# sensor noise of RMS 0.01, and raise $k$ from 1 to 80. Three things happen:
#
# * the actuator loop $\tau s^2 + s + k$ loses damping, with
#   $\zeta = 1/(2\sqrt{k\tau})$;
# * the noise reaches the command multiplied by $k$;
# * the residual $\Delta = z - u_c + d$ contains the actuator's lag behind a command
#   that is now faster and noisier, so $\bar\Delta$ grows with $k$.

# %%
gains = [1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 40.0, 80.0]
configs = [Configuration(noise_amplitude=0.01, feedback_gain=g) for g in gains]
runs = simulate_batch(configs, "hidden")
rows = []
for gain, r in zip(gains, runs):
    tail = r.time > 10.0
    steady = residual_bound(r, window=10.0)
    rows.append((gain, rms_tracking_error(r), steady_state_error(r, 10.0), steady,
                 ultimate_bound_radius(steady, gain), np.std(r.commanded_input[tail]),
                 np.max(np.abs(r.commanded_input)), 1 / (2 * np.sqrt(gain * 0.12))))
print(f"{'k':>5} {'RMS e':>8} {'max|e| 10-20 s':>15} {'Delta_bar 10-20 s':>18} "
      f"{'rho':>7} {'std u_c':>8} {'max|u_c|':>9} {'zeta':>6}")
for row in rows:
    print(f"{row[0]:>5.0f} {row[1]:>8.4f} {row[2]:>15.4f} {row[3]:>18.4f} {row[4]:>7.4f} "
          f"{row[5]:>8.3f} {row[6]:>9.2f} {row[7]:>6.3f}")

# %%
table = np.array(rows)
fig, (left, right) = plt.subplots(1, 2, figsize=(11, 3.8), layout="constrained")
left.loglog(table[:, 0], table[:, 2], "o-", label="max |e|, 10-20 s")
left.loglog(table[:, 0], table[:, 4], "s--", label="rho from the measured Delta_bar")
left.set(xlabel="feedback gain k", ylabel="error", title="Past k ~ 20 the error grows again")
left.legend()
right.loglog(table[:, 0], table[:, 6], "o-", label="max |u_c|")
right.loglog(table[:, 0], table[:, 5], "s--", label="std u_c, 10-20 s")
right.set(xlabel="feedback gain k", ylabel="command", title="... and the command grows with k")
right.legend()
plt.show()

# %% [markdown]
# Up to $k \approx 20$ a larger gain helps: the steady peak error falls from 0.054 to
# 0.031. Beyond that it grows again. Meanwhile the command's peak grows in
# proportion to $k$ (about 20 at $k = 80$, where a real actuator would saturate),
# and its noise content grows too. The radius built from the *measured* residual
# stops shrinking, because the residual grows with $k$. This is the lesson's
# warning: a mathematical residual bound must come with a physically credible
# bandwidth model.
#
# ## Summary
#
# * With $|\Delta| \le \bar\Delta$, Young's inequality turns $\dot V = -ke^2 + e\Delta$
#   into $\dot V < 0$ outside $|e| = \rho(\varepsilon)$. The best weight is
#   $\varepsilon = k$, which gives $\rho = \bar\Delta/k$: 0.05 in Problem 2.
# * The radius is a statement about where $V$ decreases, not a promise that $|e|$
#   stays below it. Both behaviours appear above.
# * Raising $k$ shrinks $\rho$ only while $\bar\Delta$ stays put. With actuator lag
#   and sensor noise, $\bar\Delta$ grows with $k$, and so do the command and its noise.
