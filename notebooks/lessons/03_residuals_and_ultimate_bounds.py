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
# longer gives $e \to 0$. It gives a radius $\rho$ such that $\dot V < 0$ wherever
# $|e| > \rho$, and that is *less* than it looks: the set where $\dot V$ may be
# positive is the slab $|e| \le \rho$, which is unbounded in the parameter error.
# Neither bounded estimates nor uniform ultimate boundedness of the whole state
# follows. The estimates can drift (Ioannou and Sun 1996, Ch. 8). A robust
# modification of the adaptive law repairs this.
#
# **You will** derive the radius with Young's inequality and check each step with
# sympy, find the weight $\varepsilon$ that makes it smallest, compare it with
# simulated errors, see $V$ grow inside the slab, watch an estimate drift to infinity
# while the error vanishes, prove a real ultimate bound for the $\sigma$-modification
# and check it against a run, and see what a larger feedback gain buys and costs.
#
# **You will learn** what the radius does and does not promise, why parameter drift
# is the price of a residual, and why "increase $k$" stops working once the
# actuator's bandwidth and sensor noise are part of the loop.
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
from adaptive_audit.claims import claim
from adaptive_audit.claims import summary as claims_summary
from adaptive_audit.explorers import residuals_explorer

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
# Some cases end inside their radius and some do not (the claims below count them),
# and that is not a contradiction. The proof says that $\dot V < 0$ while $|e| > \rho$,
# and $V$ also contains the parameter error $\tilde\theta$. What can be checked is
# exactly that claim: along the runs that leave the radius, $\dot V < 0$ at every
# sample where $|e| > \rho$.

# %%
claim(f"{len(cases) - len(outside_cases)} of the {len(cases)} runs end inside their radius, "
      f"{len(outside_cases)} do not", 0 < len(outside_cases) < len(cases))
for run, radius in outside_cases:
    v_rate = np.gradient(run.lyapunov, run.time)
    outside = np.abs(run.error) > radius * 1.01  # a 1% margin for the finite difference
    print(f"A_d = {run.config.disturbance_amplitude}, k = {run.config.feedback_gain:g}: "
          f"{outside.sum()} samples with |e| > rho, {int(np.sum(v_rate[outside] >= 0))} of "
          f"them with dV/dt >= 0")
    assert outside.any() and np.all(v_rate[outside] < 0)
run, radius = outside_cases[-1]

# %% [markdown]
# Inside the slab the proof says nothing, and $V$ is free to grow there. The run with
# $A_d = 0.5$, $k = 2$ shows it:

# %%
v_rate = np.gradient(run.lyapunov, run.time)
inside = np.abs(run.error) <= radius
growing = inside & (v_rate > 0)
low = int(np.argmin(np.where(run.time > 5.0, run.lyapunov, np.inf)))
high = low + int(np.argmax(run.lyapunov[low:]))
fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, layout="constrained")
top.plot(run.time, np.abs(run.error), label="|e(t)|")
top.axhline(radius, color="k", ls="--", label="rho = Delta_bar / k")
top.set(ylabel="|e|", title="A_d = 0.5, k = 2: the error passes rho now and then ...")
top.legend()
bottom.plot(run.time, run.lyapunov)
bottom.plot(run.time[growing], run.lyapunov[growing], ".", ms=1, color="tab:red",
            label="V' > 0 (only where |e| <= rho)")
bottom.set(xlabel="time [s]", ylabel="V", title="... and V grows while |e| stays inside it")
bottom.legend()
plt.show()
claim(f"V rises from {run.lyapunov[low]:.3f} at t = {run.time[low]:.1f} s to "
      f"{run.lyapunov[high]:.3f} at t = {run.time[high]:.1f} s",
      run.lyapunov[high] > 1.5 * run.lyapunov[low] and run.time[high] > run.time[low])
claim("V grows at some samples, and every one of them has |e| <= rho",
      growing.any() and not np.any((v_rate > 1e-9) & ~inside))

# %% [markdown]
# ## The slab is unbounded in $\tilde\theta$
#
# Draw the run in coordinates where $V$ is simple: $e$ across, and
# $s = \sqrt{\tilde\theta^T\Gamma^{-1}\tilde\theta}$ up. Then $V = (e^2 + s^2)/2$, so the
# level sets of $V$ are circles about the origin, and the set where $\dot V$ may be
# positive is the vertical strip $|e| \le \rho$. A circle is left only inwards while
# the trajectory is outside the strip. Inside the strip, nothing in the bound keeps it
# from climbing to larger circles: the estimates may wander off with the error small.

# %%
gammas = np.array([run.config.gamma1, run.config.gamma2])
s_coord = np.sqrt(np.sum(run.parameter_error**2 / gammas, axis=1))
fig, ax = plt.subplots(figsize=(6.5, 5), layout="constrained")
ax.axvspan(-radius, radius, color="tab:red", alpha=0.12, label="|e| <= rho: V' may be > 0")
for level in (0.1, 0.2, 0.3, 0.4):
    angle = np.linspace(0, np.pi, 200)
    ax.plot(np.sqrt(2 * level) * np.cos(angle), np.sqrt(2 * level) * np.sin(angle), "k:",
            lw=0.8)
ax.plot(run.error, s_coord, lw=0.8, label="run, A_d = 0.5, k = 2")
ax.plot(run.error[0], s_coord[0], "o", color="tab:green", label="start")
ax.set(xlabel="e", ylabel="s = ||theta_tilde|| in Gamma^-1", xlim=(-0.9, 0.9), ylim=(0, 0.95),
       title="Level sets of V (dotted) against the slab", aspect="equal")
ax.legend(fontsize="small", loc="upper right")
plt.show()

# %% [markdown]
# ## Parameter drift
#
# The slab's danger is real. Take the simplest estimator with a bounded residual, a
# static model $y = \theta^* u + \eta$ with the gradient law
# $\dot{\hat\theta} = \gamma u \varepsilon$, $\varepsilon = y - \hat\theta u$, and choose
# (after the drift examples of Ioannou and Sun 1996, Ch. 8) the bounded input
# $u = (1+t)^{-1/2}$ and the bounded, vanishing residual $\eta = \tfrac54(1+t)^{-1/4}$.
# Then $\hat\theta = \theta^* + (1+t)^{1/4}$ solves the law: check it with sympy.

# %%
t_sym, theta_star, gamma_sym = sp.symbols("t theta_star gamma", positive=True)
u_sym = (1 + t_sym) ** sp.Rational(-1, 2)
eta_sym = sp.Rational(5, 4) * (1 + t_sym) ** sp.Rational(-1, 4)
theta_hat_sym = theta_star + (1 + t_sym) ** sp.Rational(1, 4)
error_sym = theta_star * u_sym + eta_sym - theta_hat_sym * u_sym
residual_ode = sp.simplify(sp.diff(theta_hat_sym, t_sym) - 1 * u_sym * error_sym)
assert residual_ode == 0
print("d theta_hat/dt - gamma u eps =", residual_ode, " (gamma = 1)")
print("eps(t) =", sp.simplify(error_sym), "-> 0,   theta_hat - theta* =",
      sp.simplify(theta_hat_sym - theta_star), "-> infinity")

# %% [markdown]
# The right side is Lipschitz in $\hat\theta$, so this is *the* solution from
# $\hat\theta(0) = \theta^* + 1$. A numerical integration agrees:

# %%
from scipy.integrate import solve_ivp

star = 2.0


def drift_law(t, theta_hat):
    u = (1 + t) ** -0.5
    return u * (star * u + 1.25 * (1 + t) ** -0.25 - theta_hat * u)


horizon = np.logspace(0, 4, 60) - 1
solution = solve_ivp(drift_law, (0, horizon[-1]), [star + 1.0], t_eval=horizon, rtol=1e-10,
                     atol=1e-12)
exact = star + (1 + horizon) ** 0.25
prediction_error = 0.25 * (1 + horizon) ** -0.25
fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
ax.loglog(1 + horizon, solution.y[0] - star, label="theta_hat - theta* (numerical)")
ax.loglog(1 + horizon, prediction_error, label="|eps| = (1+t)^(-1/4) / 4")
ax.loglog(1 + horizon, 1.25 * (1 + horizon) ** -0.25, "--", label="residual eta")
ax.set(xlabel="1 + t [s]", title="The error and the residual vanish; the estimate drifts away")
ax.legend(fontsize="small")
plt.show()
claim("the numerical estimate matches theta* + (1+t)^(1/4) to 1e-6",
      np.allclose(solution.y[0], exact, rtol=1e-6))
claim(f"by t = 10^4 s the estimate is {solution.y[0][-1] - star:.2f} from theta*, growing, "
      f"while |eps| is down to {prediction_error[-1]:.3f}",
      np.all(np.diff(solution.y[0]) > 0) and prediction_error[-1] < 0.03)

# %% [markdown]
# Nothing here is unstable in the error: $\varepsilon$ and $\eta$ go to zero. Yet the
# estimate grows without bound. In a closed loop, an estimate that has drifted far
# can later destabilise the loop when the signals change (bursting). This is why a
# residual calls for a robust modification, not only for a radius.
#
# ## A real ultimate bound: the $\sigma$-modification
#
# Add leakage to the law, $\dot{\hat\theta}_i = \gamma_i\phi_i e - \sigma\hat\theta_i$ (the
# library's `leakage`). The cross term still cancels, and the leakage adds
# $\sigma\tilde\theta^T\Gamma^{-1}\hat\theta$ to $\dot V$. With $\hat\theta = \theta -
# \tilde\theta$ and two completed squares:
#
# $$\dot V \le -\tfrac{k}{2}e^2 - \tfrac{\sigma}{2}\tilde\theta^T\Gamma^{-1}\tilde\theta
#   + \frac{\bar\Delta^2}{2k} + \frac{\sigma}{2}\theta^T\Gamma^{-1}\theta
#   \le -cV + d,\qquad c = \min(k, \sigma),\quad
#   d = \frac{\bar\Delta^2}{2k} + \frac{\sigma}{2}\theta^T\Gamma^{-1}\theta.$$
#
# The bound needs one more piece of prior knowledge than the radius: a bound on
# $\theta^T\Gamma^{-1}\theta$ (here the true value is used). Check the two squares:

# %%
et, tt, th, g, sig, D, Db = sp.symbols("e theta_tilde theta gamma sigma Delta Delta_bar",
                                       real=True)
kk = sp.symbols("k", positive=True)
leak = sig * tt * (th - tt) / g            # one component of sigma theta_tilde^T Gamma^-1 theta_hat
leak_bound = -sig / 2 * tt**2 / g + sig / 2 * th**2 / g
assert sp.expand(leak_bound - leak - sig / 2 * (tt - th) ** 2 / g) == 0   # gap is a square
cross_bound = kk / 2 * et**2 + Db**2 / (2 * kk)
assert sp.expand(cross_bound - et * D - (sp.sqrt(kk) * et - D / sp.sqrt(kk)) ** 2 / 2
                 - (Db**2 - D**2) / (2 * kk)) == 0                        # Young at eps = k
print("both gaps are sums of squares (with |Delta| <= Delta_bar and sigma, gamma > 0)")

# %% [markdown]
# By the comparison lemma, $V(t) \le e^{-ct}V(0) + \frac{d}{c}(1 - e^{-ct})$: the whole
# state, estimates included, ends in the ball $V \le d/c$, so
# $\limsup|e| \le \sqrt{2d/c}$ and $\hat\theta$ stays bounded. Check it along a run
# of the same disturbed plant with $\sigma = 0.5$, over 60 s:

# %%
leaky = simulate(Configuration(disturbance_amplitude=0.5, feedback_gain=2.0,
                               disturbance_frequency=1.0, leakage=0.5, final_time=60.0),
                 "matched")
cfg = leaky.config
rate_c = min(cfg.feedback_gain, cfg.leakage)
offset = (cfg.disturbance_amplitude**2 / (2 * cfg.feedback_gain)
          + cfg.leakage / 2 * (cfg.theta1**2 / cfg.gamma1 + cfg.theta2**2 / cfg.gamma2))
envelope = (np.exp(-rate_c * leaky.time) * leaky.lyapunov[0]
            + offset / rate_c * (1 - np.exp(-rate_c * leaky.time)))
fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
ax.plot(leaky.time, leaky.lyapunov, label="V along the run")
ax.plot(leaky.time, envelope, "--", label="e^(-ct) V(0) + (d/c)(1 - e^(-ct))")
ax.axhline(offset / rate_c, color="k", ls=":", label="ultimate bound d/c")
ax.set(xlabel="time [s]", ylabel="V", title="sigma = 0.5: V stays under its proven envelope")
ax.legend(fontsize="small")
plt.show()
print(f"c = {rate_c:g}, d = {offset:.4f}, d/c = {offset / rate_c:.4f}, "
      f"limsup |e| <= {np.sqrt(2 * offset / rate_c):.3f}")
claim("V stays below its envelope at every sample", np.all(leaky.lyapunov <= envelope + 1e-12),
      largest_ratio_after_1s=float(np.max((leaky.lyapunov / envelope)[leaky.time > 1.0])))
claim(f"the bound is conservative: the run's last-20-s max |e| = "
      f"{steady_state_error(leaky, 20.0):.3f} against sqrt(2d/c) = "
      f"{np.sqrt(2 * offset / rate_c):.3f}",
      steady_state_error(leaky, 20.0) < np.sqrt(2 * offset / rate_c))

# %% [markdown]
# The price is a bias: leakage pulls $\hat\theta$ toward zero, so even without a
# residual the estimates no longer converge to $\theta$. Projection onto a known box
# (Ioannou and Sun 1996, Ch. 8) avoids the bias at the cost of knowing the box.
# Notebook 09 compares the modifications on the hidden-actuator plant.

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
# Up to $k \approx 20$ a larger gain helps the steady peak error, and beyond that it
# grows again (the claims below give the figures). Meanwhile the command's peak grows
# in proportion to $k$ (at $k = 80$ far beyond what a real actuator delivers), and its
# noise content grows too. The radius built from the *measured* residual stops
# shrinking, because the residual grows with $k$. This is the lesson's warning: a
# mathematical residual bound must come with a physically credible bandwidth model.

# %%
best = int(np.argmin(table[:, 2]))
claim(f"the steady peak error falls from {table[0, 2]:.3f} at k = 1 to {table[best, 2]:.3f} at "
      f"k = {table[best, 0]:g}, then grows to {table[-1, 2]:.3f} at k = 80",
      table[best, 2] < table[0, 2] and table[-1, 2] > table[best, 2] and 10 <= table[best, 0] <= 40)
claim(f"the command's peak at k = 80 is {table[-1, 6]:.1f}, above 15",
      table[-1, 6] > 15)
claim("the command's noise (std over 10-20 s) grows with k from k = 5 on",
      np.all(np.diff(table[3:, 5]) > 0))

# %% [markdown]
# ## Explore: the slab, drift and the ultimate bound
#
# One run of the disturbed matched plant, drawn three ways: $|e|$ against the radius,
# the $(e, s)$ plane with the slab, and the estimates. The sliders re-run it when you
# release them (without a kernel, this is the figure at $A_d = 0.5$, $k = 2$,
# $\sigma = 0$, over 40 s).

# %%
explorer = residuals_explorer()
explorer.show()

# %% [markdown]
# ## Summary
#
# * With $|\Delta| \le \bar\Delta$, Young's inequality turns $\dot V = -ke^2 + e\Delta$
#   into $\dot V < 0$ outside the slab $|e| \le \rho(\varepsilon)$. The best weight is
#   $\varepsilon = k$, which gives $\rho = \bar\Delta/k$: 0.05 in Problem 2.
# * The slab is unbounded in $\tilde\theta$: the radius proves neither bounded
#   estimates nor uniform ultimate boundedness. $V$ can grow while $|e| \le \rho$, and
#   an estimate can drift to infinity while the error vanishes.
# * A robust modification closes the gap: with $\sigma$-modification
#   $\dot V \le -cV + d$, so the whole state ends in $V \le d/c$, at the price of a
#   bias and of a prior bound on $\theta$.
# * Raising $k$ shrinks $\rho$ only while $\bar\Delta$ stays put. With actuator lag
#   and sensor noise, $\bar\Delta$ grows with $k$, and so do the command and its noise.
#
# **References.** P. A. Ioannou and J. Sun, *Robust Adaptive Control*, Prentice Hall,
# 1996, Ch. 8 (parameter drift, leakage, projection). P. A. Ioannou and
# P. V. Kokotović, *Adaptive Systems with Reduced Models*, Springer, 1983.
# H. K. Khalil, *Nonlinear Systems*, 3rd ed., Prentice Hall, 2002, Ch. 4 (ultimate
# boundedness) and Ch. 3 (the comparison lemma).

# %%
claims_summary()
