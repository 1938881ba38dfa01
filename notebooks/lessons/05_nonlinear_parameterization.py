# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Why nonlinear parameterization is fundamentally different
#
# *Chapter 18, Lesson 5, Section 7 and Problem 4.*
#
# The cancellation of Section 4 needs the mismatch to be *a known signal times the
# parameter error*. For $f(x, \theta) = \sin(\theta x)$ or $\exp(\theta x)$ it is not. The
# mean-value theorem still writes the mismatch as a multiplier times $\tilde\theta$,
# but the multiplier depends on an unknown point between $\hat\theta$ and $\theta$.
#
# **You will** compute that point and its multiplier, derive the Lyapunov derivative
# of the tempting "linearize and adapt" law with sympy, and simulate that law from
# near and far initial estimates.
#
# **You will learn** why a local gradient law works only while the estimate stays
# where the Taylor remainder is small, and what extra structure a valid design needs.
#
# **You need** notebook 02 (the exact cancellation).

# %%
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp

from adaptive_audit.claims import claim, summary
from adaptive_audit.plants.nonlinear_parameterization import (
    FUNCTIONS,
    mean_value_point,
    simulate_local_gradient,
)

# %% [markdown]
# ## The mean-value multiplier
#
# For some $\xi$ between $\hat\theta$ and $\theta$,
# $\sin(\theta x) - \sin(\hat\theta x) = x\cos(\xi x)(\theta - \hat\theta)$. A gradient
# law would want the multiplier $x\cos(\xi x)$ as its regressor. It can only compute
# $x\cos(\hat\theta x)$. Take $\theta = 2$ and $\hat\theta = 0.5$, and find $\xi$ for
# several states:

# %%
theta, estimate = 2.0, 0.5
states = (0.2, 0.5, 1.0, 1.5, 2.0)
ratio = {}  # true multiplier / the one the controller can compute
for name in ("sin", "exp"):
    f, df = FUNCTIONS[name]
    print(f"f = {name}(theta x):  {'x':>5} {'xi':>8} {'true multiplier':>16} "
          f"{'known df/dtheta(x, theta_hat)':>30}")
    for x in states:
        xi = mean_value_point(name, x, theta, estimate)
        assert abs(f(x, theta) - f(x, estimate) - df(x, xi) * (theta - estimate)) < 1e-10
        ratio[name, x] = df(x, xi) / df(x, estimate)
        print(f"{'':<20} {x:>5} {xi:>8.4f} {df(x, xi):>16.4f} {df(x, estimate):>30.4f}")
claim("for sin, the true multiplier has the opposite sign at x = 1.5 and x = 2",
      ratio["sin", 1.5] < 0 and ratio["sin", 2.0] < 0)
largest = max(ratio["exp", x] for x in states)
claim("for exp the sign is right, and on these states the size is off by up to a factor "
      "of about six", all(ratio["exp", x] > 0 for x in states) and 5.5 < largest < 7,
      largest_ratio=largest)

# %% [markdown]
# The point $\xi$ moves with $x$, so no fixed estimate reproduces it. For $\sin$ the
# true multiplier at $x = 1.5$ and $x = 2$ even has the opposite sign to the one the
# controller can compute. A gradient step would then push $\hat\theta$ the wrong way.
# For $\exp$ (Problem 4) the sign is right, but on $|x| \le 2$ the size is off by up
# to a factor of six. The multiplier is not a known regressor. A valid design needs extra
# structure: monotonicity, convexity, a compact parameter set with bounds, or a
# transformed parameterization.
#
# ## The tempting fix: adapt on the local linearization
#
# Use $u = -f(x, \hat\theta) + \dot r - k e$ and the gradient law on the Taylor
# linearization, $\dot{\hat\theta} = \gamma\, e\,\partial_\theta f(x, \hat\theta)$.
# With $V = \tfrac12 e^2 + \tilde\theta^2/(2\gamma)$, sympy finds what is left:

# %%
t = sp.Symbol("t")
x_s, th, k, gamma = sp.symbols("x theta k gamma", positive=True)
e = sp.Function("e")(t)
th_hat = sp.Function("thetahat")(t)
f = sp.sin(th * x_s)
f_hat = f.subs(th, th_hat)
df_hat = sp.diff(f, th).subs(th, th_hat)
e_dot = -k * e + (f - f_hat)                  # plant + control law
th_hat_dot = gamma * e * df_hat               # local-gradient law
V = e**2 / 2 + (th - th_hat) ** 2 / (2 * gamma)
V_dot = (sp.diff(V, e) * e_dot + sp.diff(V, th_hat) * th_hat_dot)
remainder = f - f_hat - df_hat * (th - th_hat)
assert sp.simplify(V_dot - (-k * e**2 + e * remainder)) == 0
print("dV/dt = -k e^2 + e R_2,  R_2 =", remainder)
leading = sp.series(f.subs(th, th_hat + sp.Symbol("d")), sp.Symbol("d"), 0, 3).removeO()
second = sp.simplify(leading - f_hat - df_hat * sp.Symbol("d"))
print("R_2 to leading order:", second)

# %% [markdown]
# The cross term no longer cancels exactly: what is left is $e R_2$. The remainder is
# of second order in $\tilde\theta$, about $-\tfrac12 x^2\sin(\hat\theta x)\tilde\theta^2$.
# Near $\theta$ it is negligible. Far from it, it can dominate $-ke^2$.
#
# ## Near and far initial estimates
#
# The plant is $\dot x = \sin(2x) + u$, and the reference $r = 1.2\sin 0.8t$ keeps the
# state moving. Start from $\hat\theta(0) = 1.8$ (near), $0$ (far) and $4$ (far, on
# the other side):

# %%
starts = [1.8, 0.0, 4.0]
runs = {start: simulate_local_gradient(theta_hat0=start, final_time=100.0) for start in starts}
print(f"{'theta_hat(0)':>12} {'theta_hat(20 s)':>15} {'theta_hat(100 s)':>16} "
      f"{'max|e|, 90-100 s':>17} {'max |R_2|':>10}")
for start, run in runs.items():
    late = run.time > 90
    at20 = run.theta_hat[np.searchsorted(run.time, 20.0)]
    print(f"{start:>12} {at20:>15.4f} {run.theta_hat[-1]:>16.4f} "
          f"{np.max(np.abs(run.error[late])):>17.2e} {np.max(np.abs(run.remainder)):>10.3f}")
near, far, other = runs[1.8], runs[0.0], runs[4.0]
claim("from 1.8 the estimate is within 1e-4 of theta by 20 s, with |R_2| below 0.02 "
      "throughout", abs(near.theta_hat[np.searchsorted(near.time, 20.0)] - 2) < 1e-4
      and np.max(np.abs(near.remainder)) < 0.02, max_R2=np.max(np.abs(near.remainder)))
claim("from 0 the remainder reaches order one and is still above 0.05 after 30 s, and the "
      "estimate ends at theta", np.max(np.abs(far.remainder)) > 0.9
      and np.max(np.abs(far.remainder[far.time > 30])) > 0.05
      and abs(far.theta_hat[-1] - 2) < 1e-3, max_R2=np.max(np.abs(far.remainder)),
      after_30_s=np.max(np.abs(far.remainder[far.time > 30])))
claim("from 4 the estimate moves away from theta and ends beyond 10",
      other.theta_hat[-1] > 10, theta_hat_100s=other.theta_hat[-1])

# %%
fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True, layout="constrained")
for start, run in runs.items():
    top.plot(run.time, run.theta_hat, label=f"theta_hat(0) = {start}")
    bottom.semilogy(run.time, np.maximum(np.abs(run.remainder), 1e-12), label=f"{start}")
top.axhline(2.0, color="k", ls=":", label="theta = 2")
top.set(ylabel="theta_hat", title="The local-gradient law from three starting estimates")
top.set_ylim(-1, 8)
top.legend(fontsize="small")
bottom.set(xlabel="time [s]", ylabel="|R_2|", title="The Taylor remainder the proof ignores")
plt.show()

# %% [markdown]
# From 1.8 the law converges within seconds, and the remainder stays below 0.02, far
# below the signals (of order one). From 0 the remainder reaches order one and is
# still about a tenth after 30 s; the error stays large and $\hat\theta$ wanders before it
# finds the basin of $\theta = 2$. From 4 the estimate never comes back, and moves
# further away: wherever $\cos(\hat\theta x)$ changes sign along the
# trajectory, the gradient can point away from $\theta$, and here it does. The law
# converges *locally*, so a design built on it must keep $\hat\theta$ inside a region
# where $|R_2|$ is bounded: projection onto a known interval around $\theta$, for
# instance.
#
# ## Summary
#
# * For $f(x, \theta)$ nonlinear in $\theta$, the mismatch is
#   $\partial_\theta f(x, \xi)\,\tilde\theta$ with an unknown $\xi$. The multiplier is
#   not a known regressor, and for $\sin$ it can even have the wrong sign.
# * Adapting on the local linearization leaves $\dot V = -ke^2 + eR_2$, with a
#   second-order remainder $R_2$.
# * The local law works near $\theta$, is slow and erratic farther away, and can
#   run away from $\theta$. Its guarantee is local and needs the estimate kept in a
#   region where the remainder is bounded.

# %%
summary()
