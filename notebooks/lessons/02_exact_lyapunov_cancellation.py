# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Exact Lyapunov cancellation under correct structure
#
# *Chapter 18, Lesson 5, Section 4.*
#
# When the unknown part of the plant is a known regressor times unknown constants,
# one Lyapunov function proves that the tracking error is bounded and tends to zero.
# The cross term that the unknown parameters create is cancelled *exactly* by the
# adaptive law.
#
# **You will** derive that cancellation symbolically for a basis of any size, check
# it along a simulated trajectory, and test what it does *not* promise: that the
# parameter estimates find the true parameters.
#
# **You will learn** why the proof gives `e → 0` (Barbalat's lemma), and why
# parameter convergence needs something extra: persistent excitation.
#
# **You need** Lyapunov's direct method and the certainty-equivalence idea of MRAC.

# %%
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from scipy.integrate import cumulative_trapezoid, simpson

from adaptive_audit import (
    Configuration,
    excitation_level,
    parameter_error_norm,
    simulate,
    steady_state_error,
)
from adaptive_audit.claims import claim
from adaptive_audit.claims import summary as claims_summary
from adaptive_audit.explorers import lyapunov_explorer

# %% [markdown]
# ## The derivation
#
# The plant is $\dot x = \theta^T\phi(x) + u$, with $p$ known basis functions in
# $\phi$ and unknown constants $\theta$. For a differentiable reference $r$ define
# $e = x - r$ and apply the certainty-equivalence law
#
# $$u = -\hat\theta^T\phi(x) + \dot r - k e,\qquad k > 0.$$
#
# Substituting gives the error equation
# $\dot e = \theta^T\phi - \hat\theta^T\phi - k e = -k e + \tilde\theta^T\phi$ with
# $\tilde\theta = \theta - \hat\theta$. The identity
# $\theta^T\phi - \hat\theta^T\phi = \tilde\theta^T\phi$ is the whole point. The
# parameter error appears multiplied by a *known* signal.
#
# With $V = \tfrac12 e^2 + \tfrac12\tilde\theta^T\Gamma^{-1}\tilde\theta$, a symmetric
# $\Gamma > 0$ and constant $\theta$ (so $\dot{\tilde\theta} = -\dot{\hat\theta}$):
#
# $$\dot V = -k e^2 + e\,\tilde\theta^T\phi - \tilde\theta^T\Gamma^{-1}\dot{\hat\theta}.$$
#
# The law $\dot{\hat\theta} = \Gamma\phi e$ makes the last two terms cancel, leaving
# $\dot V = -k e^2$.
#
# ## Checking it with sympy, for every basis size up to four
#
# The check takes general basis functions $\phi_i(x)$ and a general symmetric
# $\Gamma$ with symbolic entries. It builds $\dot V$ by the chain rule from the
# closed-loop equations themselves, not from the formula above.

# %%
t = sp.Symbol("t")
k = sp.Symbol("k", positive=True)
for p in range(1, 5):
    x = sp.Function("x")(t)
    r = sp.Function("r")(t)
    theta = sp.Matrix(sp.symbols(f"theta1:{p + 1}"))
    theta_hat = sp.Matrix([sp.Function(f"thetahat{i}")(t) for i in range(1, p + 1)])
    phi = sp.Matrix([sp.Function(f"phi{i}")(x) for i in range(1, p + 1)])
    gamma = sp.Matrix(p, p, lambda i, j: sp.Symbol(f"g{min(i, j)}{max(i, j)}"))  # symmetric
    e = x - r
    u = -(theta_hat.T * phi)[0] + r.diff(t) - k * e
    x_dot = (theta.T * phi)[0] + u                      # the plant
    theta_hat_dot = gamma * phi * e                     # the adaptive law
    tilde = theta - theta_hat
    V = e**2 / 2 + (tilde.T * gamma.inv() * tilde)[0] / 2
    V_dot = V.diff(t).subs({x.diff(t): x_dot})
    V_dot = V_dot.subs({theta_hat[i].diff(t): theta_hat_dot[i] for i in range(p)})
    assert sp.simplify(V_dot + k * e**2) == 0
    print(f"p = {p}: dV/dt = -k e^2")

# %% [markdown]
# ## Checking it along a trajectory
#
# The lesson's matched plant ($\phi = [x, x^3]$, $\theta = [0.8, -0.4]$, $k = 3$,
# $\Gamma = \mathrm{diag}(4, 1.5)$) should satisfy
# $V(0) - V(t) = \int_0^t k e^2\,ds$ at every $t$, to integration accuracy. It does:

# %%
config = Configuration()
run = simulate(config, "matched")
dissipated = cumulative_trapezoid(config.feedback_gain * run.error**2, run.time, initial=0.0)
gap = np.max(np.abs((run.lyapunov[0] - run.lyapunov) - dissipated))
print(f"V(0) = {run.lyapunov[0]:.6f}, V(T) = {run.lyapunov[-1]:.6f}")
print(f"V(0) - V(T) = {run.lyapunov[0] - run.lyapunov[-1]:.8f}")
print(f"int_0^T k e^2 dt = {simpson(config.feedback_gain * run.error**2, x=run.time):.8f}")
print(f"largest gap over the run: {gap:.1e}   V non-increasing: "
      f"{bool(np.all(np.diff(run.lyapunov) <= 1e-12))}")
claim("the identity holds at every sample to 1e-6, and V never increases",
      gap < 1e-6 and np.all(np.diff(run.lyapunov) <= 1e-12), gap=gap)

# %%
fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
ax.plot(run.time, run.lyapunov, lw=3, alpha=0.5, label="V(t)")
ax.plot(run.time, run.lyapunov[0] - dissipated, "k--", lw=1,
        label="V(0) - int_0^t k e^2 ds")
ax.set(xlabel="time [s]", ylabel="V", title="The Lyapunov identity along the matched loop")
ax.legend()
plt.show()

# %% [markdown]
# ## Explore: the identity for any $\Gamma$ and $k$
#
# The derivation never used the values of $\Gamma$ and $k$, only their signs. Try it:
# the sliders re-run the loop when you release them (in a notebook opened without a
# kernel, this is the figure at the lesson's values).

# %%
explorer = lyapunov_explorer()
explorer.show()

# %% [markdown]
# ## What the proof concludes: $e \to 0$
#
# $\dot V \le 0$ keeps $e$ and $\tilde\theta$ bounded, and $\int_0^\infty k e^2\,dt
# \le V(0)$ is finite. In this loop $\dot e$ is bounded too, so $e^2$ is uniformly
# continuous, and Barbalat's lemma turns "finite integral" into $e(t) \to 0$. The
# lemma gives no rate, and here the rate is slow. Over 400 s the peak error in
# successive windows falls, and the parameter error falls with it:

# %%
long_run = simulate(config.replace(final_time=400.0), "matched")
theta_error = parameter_error_norm(long_run)
peaks, errors = [], []
for end in (20, 100, 200, 300, 400):
    window = (long_run.time > end - 20) & (long_run.time <= end)
    peaks.append(np.max(np.abs(long_run.error[window])))
    errors.append(theta_error[window][-1])
    print(f"({end - 20:>3}, {end:>3}] s: max |e| = {peaks[-1]:.2e}"
          f"   ||theta - theta_hat|| at {end} s = {errors[-1]:.3f}")
claim("window by window, the peak error and the parameter error both fall",
      np.all(np.diff(peaks) < 0) and np.all(np.diff(errors) < 0))

# %% [markdown]
# The two fall together for a reason. After the first transient, what drives $e$ is
# the term $\tilde\theta^T\phi$ in $\dot e = -ke + \tilde\theta^T\phi$. The error can
# shrink only as fast as the part of $\tilde\theta$ that this trajectory "sees"
# shrinks, and that depends on how much the regressor excites the parameters.

# %% [markdown]
# ## What the proof does not conclude: $\hat\theta \to \theta$
#
# Nothing in $\dot V = -k e^2$ involves $\tilde\theta$. Once $e$ is small, the
# estimates stop moving, wherever they are. They are driven to the true values only
# if the regressor keeps "looking" in every direction of parameter space: if
# $\int_t^{t+w}\phi\phi^T\,ds$ stays positive definite (persistent excitation). The
# library measures this as the smallest eigenvalue of the window average of
# $\phi\phi^T$ (`excitation_level`).
#
# Three references, each run for 60 s:
#
# * the lesson's $r = 0.6\sin 0.5t$;
# * a richer one, $r = 1.5\sin t$, which visits larger $|x|$ where $x$ and $x^3$
#   differ more;
# * none at all, $r = 0$: $x$ decays to zero and so does $\phi$.

# %%
references = {"lesson: 0.6 sin 0.5t": (0.6, 0.5), "richer: 1.5 sin t": (1.5, 1.0),
              "none: r = 0": (0.0, 0.5)}
runs = {name: simulate(config.replace(reference_amplitude=a, reference_frequency=w,
                                      final_time=60.0), "matched")
        for name, (a, w) in references.items()}
print(f"{'reference':<22} {'excitation':>10} {'|theta error| at 60 s':>22} "
      f"{'theta_hat(60 s)':>18} {'max |e|, last 5 s':>18}")
for name, r in runs.items():
    estimate = ", ".join(f"{v:.3f}" for v in r.theta_hat_final)
    print(f"{name:<22} {excitation_level(r, 20.0):>10.5f} {parameter_error_norm(r)[-1]:>22.4f} "
          f"{estimate:>18} {steady_state_error(r, 5.0):>18.2e}")
lesson_run, richer_run, still_run = runs.values()
ratio = excitation_level(richer_run, 20.0) / excitation_level(lesson_run, 20.0)
claim("all three loops track: max |e| over the last 5 s below 0.01",
      all(steady_state_error(r, 5.0) < 0.01 for r in runs.values()))
claim("only the richer reference comes close to theta within a minute: the other two end "
      "more than ten times as far", min(parameter_error_norm(r)[-1] for r in
                                        (lesson_run, still_run))
      > 10 * parameter_error_norm(richer_run)[-1],
      richer=parameter_error_norm(richer_run)[-1])
claim(f"the lesson's reference excites the parameters about {ratio:.0f} times less "
      "(between 50 and 100 times)", 50 < ratio < 100, ratio=ratio)
claim("its estimates sit within 0.02 of (0.67, 0.05)",
      np.allclose(lesson_run.theta_hat_final, (0.67, 0.05), atol=0.02),
      theta_hat=tuple(lesson_run.theta_hat_final))
claim("and creep toward theta: the 400 s run's parameter error at 400 s is below its 20 s "
      "value", errors[-1] < errors[0], at_20=errors[0], at_400=errors[-1])
still = still_run.time > 30.0
claim("with no reference the estimates stop: they move by less than 1e-6 over 30-60 s",
      np.max(np.ptp(still_run.theta_hat[still], axis=0)) < 1e-6)

# %%
fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
for name, r in runs.items():
    ax.plot(r.time, parameter_error_norm(r), label=name)
ax.set(xlabel="time [s]", ylabel="||theta - theta_hat||",
       title="Tracking converges in all three; the parameters only with excitation")
ax.legend()
plt.show()

# %% [markdown]
# All three loops track (last column). Only the richer reference comes close to
# $\theta = (0.8, -0.4)$ within a minute, ten times closer than the others. The lesson's reference excites the
# parameters far less (the claim gives the ratio). Its estimates sit near
# $(0.67, 0.05)$, a different
# parameter vector that produces almost the same motion along this trajectory, and
# creep toward $\theta$ over hundreds of seconds. With no reference they stop
# wherever the initial transient left them. This is Section 17's first point:
# tracking convergence is no proof of parameter correctness.
#
# ## Summary
#
# * The identity $\theta^T\phi - \hat\theta^T\phi = \tilde\theta^T\phi$ turns the
#   unknown parameters into a cross term that $\dot{\hat\theta} = \Gamma\phi e$
#   cancels exactly: $\dot V = -k e^2$ for a basis of any size, checked above for
#   $p \le 4$ and along a simulated trajectory.
# * Barbalat's lemma gives $e \to 0$, without a rate; here the rate is set by how
#   fast the parameter error the trajectory sees decays.
# * The estimates converge to $\theta$ only under persistent excitation; the
#   smallest eigenvalue of the averaged $\phi\phi^T$ measures how much there is.
#
# **References.** J.-J. E. Slotine and W. Li, *Applied Nonlinear Control*, Prentice
# Hall, 1991, Ch. 8 (Barbalat's lemma, adaptive control). P. A. Ioannou and J. Sun,
# *Robust Adaptive Control*, Prentice Hall, 1996, Ch. 4 (persistent excitation).

# %%
claims_summary()
