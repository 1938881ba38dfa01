# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Parametric against structural uncertainty
#
# *Chapter 18, Lesson 5, Sections 1–3.*
#
# An adaptive controller does not learn "the plant". It adjusts a few coefficients
# inside a model class fixed in advance: here
# $\mathcal P = \{\dot x = \theta_1 x + \theta_2 x^3 + u : \theta \in \mathbb R^2\}$. If
# the true plant lies in $\mathcal P$, the uncertainty is *parametric*, and
# adaptation can compensate it. If it does not, the uncertainty is *structural*,
# and the estimator is asked to explain dynamics its regressor cannot represent.
#
# **You will** measure what the regressor $\phi = [x, x^3]$ can and cannot represent,
# run the same controller on a plant inside $\mathcal P$ and on one just outside it,
# and draw the lesson's two flowcharts of structural assumptions.
#
# **You will learn** to tell the two kinds of uncertainty apart, and the eight
# assumptions a nonlinear adaptive design quietly makes.
#
# **You need** the idea of certainty-equivalence adaptive control.

# %%
import matplotlib.pyplot as plt
import numpy as np

from adaptive_audit import Configuration, audit_plant, rms_tracking_error, simulate
from adaptive_audit.flowcharts import AUDIT_SEQUENCE, HIDDEN_ASSUMPTIONS, draw_flowchart
from adaptive_audit.models import fit_in_basis

# %% [markdown]
# ## What the regressor can represent
#
# Fit candidate plant nonlinearities $f(x)$ by $\theta^T\phi(x)$, by least squares over
# the operating range $|x| \le 1$. What is left over is what *no* parameter value can
# represent.

# %%
candidates = {
    "0.8x - 0.4x^3 (the lesson's plant)": lambda x: 0.8 * x - 0.4 * x**3,
    "0.8x - 0.4x^3 + 0.3x^2": lambda x: 0.8 * x - 0.4 * x**3 + 0.3 * x**2,
    "0.8x - 0.4x^3 + 0.3x|x|": lambda x: 0.8 * x - 0.4 * x**3 + 0.3 * x * np.abs(x),
    "0.8 tanh(x)": lambda x: 0.8 * np.tanh(x),
}
print(f"{'f(x)':<36} {'best theta':>18} {'max residual':>13} {'RMS residual':>13}")
for name, function in candidates.items():
    fit = fit_in_basis(function, ("x", "x^3"), (-1.0, 1.0))
    theta = ", ".join(f"{c:+.3f}" for c in fit.coefficients)
    print(f"{name:<36} {theta:>18} {fit.sup_residual:>13.2e} {fit.rms_residual:>13.2e}")

# %% [markdown]
# The lesson's plant is represented exactly. The even term $0.3x^2$ is invisible to
# an odd basis: its best fit is zero, and all of it remains. The odd terms $x|x|$
# and $\tanh$ are *approximately* representable, and their residuals are small but
# not zero, which makes them structural uncertainty that can pass for parametric.
#
# ## The same controller on a plant just outside $\mathcal P$
#
# Add $0.3x^2$ to the true plant (the library's `unmodeled_coefficient`) and run the
# unchanged controller.

# %%
inside = simulate(Configuration(), "matched")
outside = simulate(Configuration(unmodeled_coefficient=0.3, unmodeled_term="x^2"), "matched")
for label, run in (("inside P", inside), ("outside P (+0.3x^2)", outside)):
    audit = audit_plant(run.config, "matched", trajectory=run)
    estimate = ", ".join(f"{v:.3f}" for v in run.theta_hat_final)
    print(f"{label:<20} RMS {rms_tracking_error(run):.5f}  theta_hat(20 s) = ({estimate})  "
          f"exogenous-residual monitor {audit.identification.unexplained:.4f}")
    print(f"{'':<20} {audit.verdict}")

# %%
fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, layout="constrained")
top.plot(inside.time, inside.error, label="inside P")
top.plot(outside.time, outside.error, label="outside P (+0.3x^2)")
top.set(ylabel="e = x - r", title="Tracking error")
top.legend()
bottom.plot(outside.time, outside.residual, color="tab:orange")
bottom.set(xlabel="time [s]", ylabel="Delta = 0.3 x^2",
           title="The residual no estimate can absorb: even, so never zero on average")
plt.show()

# %% [markdown]
# Outside $\mathcal P$, the controller still tracks: the feedback $-ke$ does much of
# the work. The error is larger and biased, though, and the estimates settle where
# they trade the $x^2$ term off against $x$ and $x^3$ along this trajectory. The
# audit of notebook 08 gives the plant away: identifying the plant in the loop leaves
# a part of $\dot x$ that no coefficient of $x$ and $x^3$ explains, and the verdict
# names a term outside the model (assumption 5, a usable parameterization). The
# Lyapunov budget of Section 4 shows why: $V(0) - V(T)$ no longer equals
# $\int k e^2\,dt$, because the residual does work. Nothing in the tracking plot alone
# would have told you.
#
# ## Section 2: adaptation needs a known uncertainty channel
#
# The general plant is
# $\dot{\mathbf x} = \mathbf f_0(\mathbf x) + \mathbf Y(\mathbf x)\theta + \mathbf g(\mathbf x)u
# + \Delta(\mathbf x, t)$. The functions $\mathbf f_0$, $\mathbf Y$, $\mathbf g$ and $h$
# *are* the structure. The identity
# $\mathbf Y\theta - \mathbf Y\hat\theta = \mathbf Y\tilde\theta$ is what lets a Lyapunov
# proof cancel the parameter error (notebook 02). Everything outside, like the $x^2$
# term above, the hidden actuator or a disturbance, lands in $\Delta$ (notebook 03).
#
# ## Section 3: eight assumptions a nonlinear adaptive design makes
#
# | # | assumption | what goes wrong without it | seen in |
# |---|---|---|---|
# | 1 | known relative degree | the error equation is wrong; added lag becomes a residual | notebook 09 (hidden actuator) |
# | 2 | known control direction | the "stabilizing" sign destabilizes | Section 6 |
# | 3 | nonvanishing input gain | the command needed becomes unbounded | Section 6 |
# | 4 | matched or strict-feedback uncertainty | cancellation at the input is impossible | Section 6, Problem 3 |
# | 5 | usable parameterization | no regressor multiplies the parameter error | this notebook, Section 7 |
# | 6 | stable internal dynamics | output tracking hides a diverging state | Section 6 |
# | 7 | required signals available | state-feedback proofs do not transfer | Section 3 |
# | 8 | validity domain | residual bounds hold only on a compact set | Section 9 |
#
# The lesson draws the first six as a chain of conditions, any one of which sends
# the designer back to the model:

# %%
fig, ax = plt.subplots(figsize=(7.5, 7), layout="constrained")
draw_flowchart(HIDDEN_ASSUMPTIONS, ax)
plt.show()

# %% [markdown]
# Section 10 turns them into an audit to run before designing anything. Notebook 08
# computes its answers for the case study.

# %%
fig, ax = plt.subplots(figsize=(6.5, 7), layout="constrained")
draw_flowchart(AUDIT_SEQUENCE, ax)
plt.show()

# %% [markdown]
# ## Summary
#
# * Parametric uncertainty is a wrong value inside a known model class; structural
#   uncertainty is a plant outside it. The fit residual measures what the regressor
#   cannot represent: zero for the lesson's plant, all of it for an even term.
# * A controller can keep tracking outside its model class, so tracking alone does
#   not show which case you are in. The audit's Lyapunov budget and monitors do.
# * Relative degree, control direction, input gain, uncertainty structure,
#   parameterization, internal dynamics, signal availability and validity domain
#   are assumptions, not facts. Audit them first.
