# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Problems 1-6: structural knowledge, checked
#
# *Chapter 18, Lesson 5, Section 18.*
#
# Six problems from the lesson. Each one says exactly what to produce: a number, an
# array, a function with a given signature or a sympy expression, under a given name,
# for a given number of points; `describe(n)` prints the problem with your own numbers.
# Write your answer where the cell says `# YOUR CODE HERE` (remove the
# `raise NotImplementedError`), then run the `check` cell below it. It runs the public
# checks. Where a property of your answer can be checked without knowing the answer (an
# identity, a Lyapunov derivative, a scaling), they check it and tell you what is wrong
# and where in the lesson to look; elsewhere they check only the form (a finite number,
# a boolean, one of the options), for no points. Every value is judged by hidden checks
# after you submit, so derive your answers and test your functions on other inputs too.
#
# `EXERCISE_PARAMETERS` holds your variant's numbers when your instructor gave you
# one; leave it as it is otherwise.

# %% tags=["parameters"]
EXERCISE_PARAMETERS = {}

# %%
import numpy as np
import sympy as sp

from adaptive_audit.exercises import answer, check, describe, parameters

# %% [markdown]
# ## Problem 1: exact cancellation (Section 4)
#
# For $\dot x = \theta_1 x + \theta_2 x^3 + u$ with $e = x - r$, find a control law
# and adaptation laws that make the derivative of
# $V = \tfrac12 e^2 + \tfrac{1}{2\gamma_1}\tilde\theta_1^2 + \tfrac{1}{2\gamma_2}\tilde\theta_2^2$
# equal to $-ke^2$, with $\tilde\theta_i = \theta_i - \hat\theta_i$.
#
# Give `u`, `theta1_hat_dot` and `theta2_hat_dot` as sympy expressions in the
# symbols below.

# %%
print(describe(1))
x, r, r_dot, k, gamma1, gamma2, theta1_hat, theta2_hat = sp.symbols(
    "x r r_dot k gamma1 gamma2 theta1_hat theta2_hat", real=True)
theta1, theta2 = sp.symbols("theta1 theta2", real=True)

# %%
with answer("u", "theta1_hat_dot", "theta2_hat_dot"):
    ### BEGIN SOLUTION
    e = x - r
    u = r_dot - k * e - theta1_hat * x - theta2_hat * x**3
    theta1_hat_dot = gamma1 * x * e
    theta2_hat_dot = gamma2 * x**3 * e
    ### END SOLUTION

# %%
check(1, globals())

# %% [markdown] tags=["solution"]
# **Solution.** With $u = \dot r - ke - \hat\theta_1 x - \hat\theta_2 x^3$ the error
# obeys $\dot e = -ke + \tilde\theta_1 x + \tilde\theta_2 x^3$. Since $\theta$ is
# constant, $\dot{\tilde\theta}_i = -\dot{\hat\theta}_i$, so
# $\dot V = -ke^2 + \tilde\theta_1(xe - \dot{\hat\theta}_1/\gamma_1)
# + \tilde\theta_2(x^3 e - \dot{\hat\theta}_2/\gamma_2)$. The brackets vanish for
# $\dot{\hat\theta}_1 = \gamma_1 x e$ and $\dot{\hat\theta}_2 = \gamma_2 x^3 e$, and then
# $\dot V = -ke^2$. sympy checks each step:

# %% tags=["solution"]
e = x - r
e_dot = sp.expand(theta1 * x + theta2 * x**3 + u - r_dot)
assert sp.simplify(e_dot - (-k * e + (theta1 - theta1_hat) * x + (theta2 - theta2_hat) * x**3)) == 0
v_dot = e * e_dot - (theta1 - theta1_hat) * theta1_hat_dot / gamma1 \
    - (theta2 - theta2_hat) * theta2_hat_dot / gamma2
print("V' =", sp.factor(sp.simplify(v_dot)))
assert sp.simplify(v_dot + k * e**2) == 0

# %% [markdown] tags=["solution"]
# And the simulation: the library's controller is this law, and along its matched
# run $V(0) - V(T)$ equals $\int_0^T k e^2\,dt$ to the integrator's accuracy.

# %% tags=["solution"]
from scipy.integrate import simpson

from adaptive_audit import Configuration, simulate

run = simulate(Configuration(), "matched")
budget = simpson(run.config.feedback_gain * run.error**2, x=run.time)
print(f"V(0) - V(T) = {run.lyapunov[0] - run.lyapunov[-1]:.8f}, int k e^2 dt = {budget:.8f}")
assert abs(run.lyapunov[0] - run.lyapunov[-1] - budget) < 1e-6

# %% [markdown]
# ## Problem 2: ultimate bound (Section 5)
#
# The error equation of Problem 1 gains a residual, $\dot e = -ke + \tilde\theta^\top\phi
# + \Delta$ with $|\Delta| \le \bar\Delta$. Young's inequality with weight $\varepsilon$
# bounds $\dot V$. Compute the radius $\rho$ outside which that bound is negative
# (`rho`), write `best_epsilon(k)`, the $\varepsilon$ that makes it smallest for the
# gain $k$, and write `radius(delta_bar, k, epsilon)` for any values with
# $0 < \varepsilon < 2k$.

# %%
print(describe(2))
p2 = parameters(2, EXERCISE_PARAMETERS)

# %%
with answer("rho"):
    ### BEGIN SOLUTION
    rho = p2["delta_bar"] / np.sqrt(2 * p2["epsilon"] * (p2["k"] - p2["epsilon"] / 2))
    print(f"rho = {rho:.6g}")
    ### END SOLUTION


def best_epsilon(k):
    """The Young weight that makes the radius smallest for the gain k."""
    ### BEGIN SOLUTION
    return k
    ### END SOLUTION


def radius(delta_bar, k, epsilon):
    """The radius outside which the Young bound on V' is negative."""
    ### BEGIN SOLUTION
    return delta_bar / np.sqrt(2 * epsilon * (k - epsilon / 2))
    ### END SOLUTION


# %%
check(2, globals())

# %% [markdown] tags=["solution"]
# **Solution.** $\dot V = -ke^2 + e\Delta \le -(k - \varepsilon/2)e^2 +
# \bar\Delta^2/(2\varepsilon)$, negative when $|e| > \rho = \bar\Delta/\sqrt{2\varepsilon
# (k - \varepsilon/2)}$. With the lesson's numbers, $0.2/\sqrt{2\cdot4\cdot2} = 0.05$.
# The product $\varepsilon(k - \varepsilon/2)$ is largest at $\varepsilon^* = k$, where
# $\rho = \bar\Delta/k$. It is a sufficient bound, not a prediction of the steady error.

# %% tags=["solution"]
eps, kk, bar, ee = sp.symbols("epsilon k Delta_bar e", positive=True)
bound = -(kk - eps / 2) * ee**2 + bar**2 / (2 * eps)
# the bound's zeros are e = +-rho (sympy cannot know k > eps/2, so compare squares)
roots = sp.solve(sp.Eq(bound, 0), ee)
assert roots and all(sp.simplify(root**2 - bar**2 / (2 * eps * (kk - eps / 2))) == 0
                     for root in roots)
assert sp.solve(sp.diff(eps * (kk - eps / 2), eps), eps) == [kk]
rho_symbolic = bar / sp.sqrt(2 * eps * (kk - eps / 2))
print("rho =", rho_symbolic, "; at eps = k:", sp.simplify(rho_symbolic.subs(eps, kk)))
lesson_rho = rho_symbolic.subs({bar: sp.Rational(1, 5), kk: 4, eps: 4})  # exact
print(f"the lesson's numbers: rho = {lesson_rho} = {float(lesson_rho):g}")
from adaptive_audit.metrics import ultimate_bound_radius

assert abs(ultimate_bound_radius(0.2, 4.0, 4.0) - 0.05) < 1e-12

# %% [markdown]
# ## Problem 3: unmatched uncertainty (Section 6)
#
# For $\dot x_1 = x_2 + \theta x_1^2$, $\dot x_2 = u$: name the course's method that
# exploits this structure (`structural_method`, one of the listed options), give its
# first virtual control $\alpha(x_1, r, \dot r, \hat\theta, c_1)$ for $x_2$
# (`virtual_control`), write the full adaptive law (`backstepping_law`), and simulate,
# with your own code, when the naive one-step cancellation lets $x_1$ escape
# (`naive_escape_time`). `describe(3)` gives the signatures and the naive design's
# numbers. The two functions are yours to write with numpy and scipy: a result that
# calls `adaptive_audit` earns nothing, and the grader calls them on states and
# parameters you have not seen.

# %%
print(describe(3))
p3 = parameters(3, EXERCISE_PARAMETERS)
x1, r, r_dot, theta_hat, c1 = sp.symbols("x1 r r_dot theta_hat c1", real=True)

# %%
import math

from scipy.integrate import solve_ivp

with answer("structural_method", "virtual_control"):
    ### BEGIN SOLUTION
    structural_method = "adaptive backstepping"
    virtual_control = r_dot - c1 * (x1 - r) - theta_hat * x1**2
    ### END SOLUTION


def backstepping_law(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma):
    """(u, theta_hat') of adaptive backstepping: V' = -c1 z1^2 - c2 z2^2."""
    ### BEGIN SOLUTION
    z1 = x1 - r
    alpha = -c1 * z1 - theta_hat * x1**2 + r_dot
    z2 = x2 - alpha
    d_alpha_dx1 = -c1 - 2 * theta_hat * x1
    theta_hat_dot = gamma * (z1 * x1**2 - z2 * d_alpha_dx1 * x1**2)  # the tuning function
    u = (-z1 - c2 * z2 + d_alpha_dx1 * (x2 + theta_hat * x1**2)
         - x1**2 * theta_hat_dot + c1 * r_dot + r_ddot)
    return u, theta_hat_dot
    ### END SOLUTION


def naive_escape_time(theta, x1_0):
    """When |x1| first reaches 50 under the naive cancellation (math.inf if never)."""
    ### BEGIN SOLUTION
    def rate(t, s):
        x1, x2, estimate = s
        r, r_dot, r_ddot = (0.5 * np.sin(0.5 * t), 0.25 * np.cos(0.5 * t),
                            -0.125 * np.sin(0.5 * t))
        z1 = x1 - r
        u = -estimate * x1**2 - 2 * z1 - 2 * (x2 - r_dot) + r_ddot
        return [x2 + theta * x1**2, u, 2 * x1**2 * z1]

    def leaves(t, s):
        return abs(s[0]) - 50.0
    leaves.terminal = True
    run = solve_ivp(rate, (0.0, 20.0), [x1_0, 0.0, 0.0], method="DOP853", rtol=1e-10,
                    atol=1e-12, events=leaves)
    return float(run.t_events[0][0]) if run.t_events[0].size else math.inf
    ### END SOLUTION


# %%
check(3, globals())

# %% [markdown] tags=["solution"]
# **Solution.** $u$ acts on $x_2$, the unknown term on $x_1$: no choice of $u$ cancels
# $\theta x_1^2$ in one step. The chain is strict feedback, so $x_2$ is a virtual input
# for the first equation. With $z_1 = x_1 - r$ and $z_2 = x_2 - \alpha$, the virtual
# control $\alpha = \dot r - c_1 z_1 - \hat\theta x_1^2$ gives
# $\dot z_1 = -c_1 z_1 + \tilde\theta x_1^2 + z_2$. Differentiating $\alpha$ along the
# plant brings $\theta$ into $\dot z_2$ through $\partial\alpha/\partial x_1$; the tuning
# function $\tau = z_1 x_1^2 - z_2 (\partial\alpha/\partial x_1) x_1^2$ collects every
# $\tilde\theta$ term of $\dot V$, so $\dot{\hat\theta} = \gamma\tau$ removes them all
# (Krstić, Kanellakopoulos and Kokotović, *Nonlinear and Adaptive Control Design*,
# 1995, Chapter 4). The check below redoes this symbolically, and the closed loops
# under both designs run on the student's own functions:

# %% tags=["solution"]
z2, theta = sp.symbols("z2 theta", real=True)
z1_dot = (virtual_control + z2) + theta * x1**2 - r_dot  # x1' - r' with x2 = alpha + z2
assert sp.simplify(z1_dot - (-c1 * (x1 - r) + (theta - theta_hat) * x1**2 + z2)) == 0
x2_s, rdd, c2_s, g_s = sp.symbols("x2 r_ddot c2 gamma", real=True)
u_s, rate_s = backstepping_law(x1, x2_s, theta_hat, r, r_dot, rdd, c1, c2_s, g_s)
z1_s, z2_s = x1 - r, x2_s - virtual_control
alpha_dot = (sp.diff(virtual_control, x1) * (x2_s + theta * x1**2)
             + sp.diff(virtual_control, theta_hat) * rate_s
             + sp.diff(virtual_control, r) * r_dot + sp.diff(virtual_control, r_dot) * rdd)
v_dot = (z1_s * (x2_s + theta * x1**2 - r_dot) + z2_s * (u_s - alpha_dot)
         - (theta - theta_hat) * rate_s / g_s)
assert sp.expand(v_dot + c1 * z1_s**2 + c2_s * z2_s**2) == 0
print("V' = -c1 z1^2 - c2 z2^2 holds identically, for every theta")


def closed_loop(theta, x1_0, final_time=20.0):
    """Problem 3's plant under backstepping_law (c1 = c2 = gamma = 2)."""
    def rate(t, s):
        x1_, x2_, estimate = s
        r_, rd_, rdd_ = (0.5 * np.sin(0.5 * t), 0.25 * np.cos(0.5 * t),
                         -0.125 * np.sin(0.5 * t))
        u_, estimate_rate = backstepping_law(x1_, x2_, estimate, r_, rd_, rdd_, 2.0, 2.0, 2.0)
        return [x2_ + theta * x1_**2, u_, estimate_rate]
    grid = np.linspace(0.0, final_time, 2001)
    return solve_ivp(rate, (0.0, final_time), [x1_0, 0.0, 0.0], rtol=1e-10, atol=1e-12,
                     t_eval=grid)


stepped = closed_loop(p3["theta"], p3["x1_0"])
tail = stepped.t > 15
z1_tail = np.max(np.abs(stepped.y[0][tail] - 0.5 * np.sin(0.5 * stepped.t[tail])))
escape = naive_escape_time(p3["theta"], p3["x1_0"])
print(f"naive: escapes at t = {escape:.3f} s; backstepping: runs the whole 20 s, max |z1| "
      f"over the last 5 s = {z1_tail:.4f}")
from adaptive_audit.formatting import rounded
from adaptive_audit.plants.backstepping import simulate_strict_feedback

# the library's runs agree with these functions: the same escape, the same x1(t)
library_naive = simulate_strict_feedback("naive", theta=p3["theta"], x0=(p3["x1_0"], 0.0))
library_stepped = simulate_strict_feedback("backstepping", theta=p3["theta"],
                                           x0=(p3["x1_0"], 0.0))
gap = np.max(np.abs(np.interp(stepped.t, library_stepped.time, library_stepped.x1)
                    - stepped.y[0]))
print(f"the library: escape at {library_naive.divergence_time:.3f} s; largest gap in "
      f"x1(t) under backstepping {rounded(gap, '.1e', floor=1e-12)}")
assert math.isfinite(escape) and stepped.status == 0 and not library_stepped.diverged
assert abs(library_naive.divergence_time - escape) < 0.02 and gap < 1e-5

# %% [markdown]
# ## Problem 4: nonlinear parameterization (Section 7)
#
# For $f(x, \theta) = e^{\theta x}$ the mean-value theorem writes
# $f(x, \theta) - f(x, \hat\theta) = m(x, \xi)(\theta - \hat\theta)$ with $\xi$ between
# $\hat\theta$ and $\theta$. Give the multiplier $m(x, \xi)$ as a sympy expression in
# `x` and `xi` (`multiplier`), and the value of $\xi$ for the problem's numbers
# (`xi_value`).

# %%
print(describe(4))
p4 = parameters(4, EXERCISE_PARAMETERS)
xi = sp.Symbol("xi", real=True)

# %%
with answer("multiplier", "xi_value"):
    ### BEGIN SOLUTION
    multiplier = x * sp.exp(xi * x)
    gap = np.exp(p4["theta"] * p4["x"]) - np.exp(p4["theta_hat"] * p4["x"])
    xi_value = np.log(gap / (p4["x"] * (p4["theta"] - p4["theta_hat"]))) / p4["x"]
    ### END SOLUTION

# %%
check(4, globals())

# %% [markdown] tags=["solution"]
# **Solution.** $\partial f/\partial\theta = x e^{\theta x}$, so the difference is
# $x e^{\xi x}\tilde\theta$. The multiplier depends on $\xi$, which depends on the
# unknown $\theta$: it is not a known regressor, and the gradient law of Section 4
# has nothing to multiply $e$ by. A design needs more structure (monotonicity in
# $\theta$, a known interval, a transformation).

# %% tags=["solution"]
from adaptive_audit.plants.nonlinear_parameterization import mean_value_point

theta_s, theta_hat_s = sp.symbols("theta theta_hat", real=True)
assert sp.simplify(sp.diff(sp.exp(theta_s * x), theta_s) - multiplier.subs(xi, theta_s)) == 0
left = np.exp(p4["theta"] * p4["x"]) - np.exp(p4["theta_hat"] * p4["x"])
right = p4["x"] * np.exp(xi_value * p4["x"]) * (p4["theta"] - p4["theta_hat"])
print(f"xi = {xi_value:.8f}; f - f_hat = {left:.8f}, m(x, xi) theta_tilde = {right:.8f}")
low, high = sorted((p4["theta"], p4["theta_hat"]))
assert abs(left - right) < 1e-12 and low < xi_value < high
assert abs(xi_value - mean_value_point("exp", p4["x"], p4["theta"], p4["theta_hat"])) < 1e-9

# %% [markdown]
# ## Problem 5: hidden actuator (Section 11)
#
# The controller is derived for $\dot x = f(x) + u_c$; the actuator is
# $\tau\dot z = -z + u_c$ and the plant $\dot x = f(x) + z$. Give the mismatch term
# $\Delta_a$ of the nominal error equation in `z` and `u_c` (`mismatch`), and write
# `mismatch_sup(tau)`: your own simulation of the case study's hidden-actuator loop
# (the numbers are in `describe(5)`) and its $\sup|z - u_c|$ over the last 5 s. A
# result computed by calling `adaptive_audit` earns nothing.

# %%
print(describe(5))
p5 = parameters(5, EXERCISE_PARAMETERS)
z, u_c = sp.symbols("z u_c", real=True)

# %%
with answer("mismatch"):
    ### BEGIN SOLUTION
    mismatch = z - u_c
    ### END SOLUTION


def mismatch_sup(tau):
    """sup |z - u_c| over 15 <= t <= 20 of the hidden-actuator loop with lag tau, d = 0."""
    ### BEGIN SOLUTION
    theta1, theta2, gain, g1, g2 = 0.8, -0.4, 3.0, 4.0, 1.5

    def command(t, s):
        x_, a_, b_, _ = s
        return -a_ * x_ - b_ * x_**3 + 0.3 * np.cos(0.5 * t) - gain * (x_ - 0.6 * np.sin(0.5 * t))

    def rate(t, s):
        x_, a_, b_, z_ = s
        e_ = x_ - 0.6 * np.sin(0.5 * t)
        return [theta1 * x_ + theta2 * x_**3 + z_, g1 * x_ * e_, g2 * x_**3 * e_,
                (command(t, s) - z_) / tau]

    grid = np.linspace(15.0, 20.0, 5001)
    run = solve_ivp(rate, (0.0, 20.0), [0.25, 0.0, 0.0, 0.0], rtol=1e-10, atol=1e-12,
                    t_eval=grid)
    return float(np.max(np.abs(run.y[3] - command(grid, run.y))))
    ### END SOLUTION


# %%
check(5, globals())

# %% [markdown] tags=["solution"]
# **Solution.** Adding and subtracting $u_c$ gives $\dot x = f(x) + u_c + (z - u_c)$, so
# $\Delta_a = z - u_c$. It is a state of its own, driven by the command, not a
# constant parameter error. For small $\tau$, $z \approx u_c - \tau\dot u_c$, so
# $\Delta_a \approx -\tau\dot u_c$: it is small only when the command is smooth. The
# sweep shows $\sup|\Delta_a|$ growing linearly in $\tau$ at first, and the ratio to
# $\tau\sup|\dot u_c|$ approaching 1:

# %% tags=["solution"]
import matplotlib.pyplot as plt

from adaptive_audit import Configuration, residual_bound, simulate

assert abs(mismatch_sup(p5["tau"]) - residual_bound(simulate(Configuration(
    actuator_time_constant=p5["tau"], disturbance_amplitude=0.0), "hidden"), 5.0)) < 1e-8
taus = np.array([0.01, 0.02, 0.05, 0.1, 0.2, 0.3])
sups, ratios = [], []
for tau in taus:
    run = simulate(Configuration(actuator_time_constant=tau, disturbance_amplitude=0.0),
                   "hidden")
    tail = run.time >= run.time[-1] - 5.0
    rate = np.gradient(run.commanded_input, run.time)
    sups.append(residual_bound(run, 5.0))
    ratios.append(sups[-1] / (tau * np.max(np.abs(rate[tail]))))
for tau, s, q in zip(taus, sups, ratios):
    print(f"tau = {tau:5.2f}: sup|Delta_a| = {s:.5f}, / (tau sup|u_c'|) = {q:.3f}")
assert abs(ratios[0] - 1) < 0.02 and all(np.diff(sups) > 0)
fig, ax = plt.subplots(figsize=(6, 3.2), layout="constrained")
ax.loglog(taus, sups, "o-", label="sup |z - u_c|, last 5 s")
ax.loglog(taus, taus * sups[0] / taus[0], ":", label="linear in tau")
ax.set(xlabel="tau [s]", ylabel="mismatch", title="Problem 5: the actuator's mismatch")
ax.legend()
plt.show()

# %% [markdown]
# ## Problem 6: approximation domain (Section 9)
#
# A Gaussian network trained on $|x| \le 2$ learns $f(x) = \sin 2x + x^3/4$
# (`adaptive_audit.exercises.catalog.rbf_unknown_function`). Is a small validation
# error on that set sufficient for stability (`sufficient`, a bool)? With the
# reference amplitude of the problem, when does the loop escape (`escape_time`, s, from
# `simulate_rbf_control(f, GaussianNetwork.on_domain((-2, 2), 15),
# reference_amplitude=...)`)? Then write a reference governor (`governor(r, r_dot)`,
# your own code) that keeps the state in $|x| \le 2$ for references of any amplitude:
# the grader runs the loop with it on references you have not seen.

# %%
print(describe(6))
p6 = parameters(6, EXERCISE_PARAMETERS)

# %%
from adaptive_audit.plants.approximation import GaussianNetwork, simulate_rbf_control
from adaptive_audit.exercises.catalog import rbf_unknown_function

network = GaussianNetwork.on_domain((-2.0, 2.0), 15)
with answer("sufficient", "escape_time"):
    ### BEGIN SOLUTION
    sufficient = False
    leaving = simulate_rbf_control(rbf_unknown_function, network,
                                   reference_amplitude=p6["reference_amplitude"])
    escape_time = leaving.divergence_time
    ### END SOLUTION


def governor(r, r_dot):
    """The governed reference and its rate, ``(r_g, r_g_dot)``, from ``r`` and ``r_dot``
    (Problem 6: keep the network's loop inside the set where its error is certified)."""
    ### BEGIN SOLUTION
    radius = 1.8
    return radius * math.tanh(r / radius), r_dot / math.cosh(r / radius) ** 2
    ### END SOLUTION


# %%
check(6, globals())

# %% [markdown] tags=["solution"]
# **Solution.** No. The approximation error is certified on $|x| \le 2$ only; the
# Lyapunov inequality uses that bound, so it holds only while the state stays there,
# and nothing in the adaptive law keeps it there. A reference of amplitude 3 drives the
# state out, the network's features vanish, the cubic term wins and the loop escapes.
# A governor that squashes the reference to $R\tanh(r/R)$ keeps the governed reference
# below $R$; the state follows it with a tracking error, largest while the network is
# still learning, so $R$ needs a margin below 2. The runs below (amplitudes up to 6,
# frequencies up to 1 rad/s) show the margin at $R = 1.8$, and that $R = 2$ leaves too
# little. This is evidence on these references, not a guarantee: an invariance
# argument would bound the tracking error first (notebook 07).

# %% tags=["solution"]
def governed_run(gov, amplitude, frequency):
    def reference(t):
        raw, raw_rate = amplitude * np.sin(frequency * t), amplitude * frequency * np.cos(
            frequency * t)
        return np.vectorize(gov)(raw, raw_rate)
    return simulate_rbf_control(rbf_unknown_function, network, reference=reference)


def tanh_governor(radius):
    return lambda r_, rd_: (radius * math.tanh(r_ / radius), rd_ / math.cosh(r_ / radius) ** 2)


rows = []
for amplitude, frequency in ((p6["reference_amplitude"], 0.5), (5.0, 0.3), (6.0, 1.0)):
    peaks = [np.nanmax(np.abs(governed_run(g, amplitude, frequency).x))
             for g in (governor, tanh_governor(2.0))]
    rows.append((amplitude, frequency, *peaks))
    print(f"A = {amplitude:g}, w = {frequency:g} rad/s: max |x| = {peaks[0]:.3f} with "
          f"R = 1.8, {peaks[1]:.3f} with R = 2")
assert all(row[2] <= 2.0 for row in rows) and any(row[3] > 2.0 for row in rows)
print(f"ungoverned: escapes at t = {escape_time:.3f} s")
from adaptive_audit.plants.approximation import best_weights

weights, fit_error = best_weights(network, rbf_unknown_function)
outside = np.linspace(2.5, 3.0, 51)
outside_error = np.max(np.abs(network.features(outside) @ weights - rbf_unknown_function(outside)))
print(f"best fit on |x| <= 2: max error {fit_error:.2e}; on 2.5 <= x <= 3: {outside_error:.2f}")
assert fit_error < 0.1 and outside_error > 50 * fit_error
assert leaving.diverged

# %% tags=["hidden-check"]
from adaptive_audit.exercises import grade

results = [r for r in grade(globals(), EXERCISE_PARAMETERS) if r.problem <= 6]
failed = [r for r in results if not r.passed]
assert not failed, failed
print(f"solutions: all {len(results)} checks of problems 1-6 pass, "
      f"{sum(r.awarded for r in results):g} points")
