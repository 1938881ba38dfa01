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
from adaptive_audit.claims import claim
from adaptive_audit.claims import summary as claims_summary
from adaptive_audit.formatting import rounded
from adaptive_audit.report.flowcharts import AUDIT_SEQUENCE, HIDDEN_ASSUMPTIONS, draw_flowchart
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
fits = {}
for name, function in candidates.items():
    fit = fits[name] = fit_in_basis(function, ("x", "x^3"), (-1.0, 1.0))
    theta = ", ".join(f"{c:+.3f}" for c in fit.coefficients)
    sup, rms = (rounded(r, ".2e", floor=1e-12) for r in (fit.sup_residual, fit.rms_residual))
    print(f"{name:<36} {theta:>18} {sup:>13} {rms:>13}")
lesson, even, odd_abs, odd_tanh = fits.values()
claim("the lesson's plant is represented exactly (residual below 1e-9)",
      lesson.sup_residual < 1e-9)
claim("the even term's best fit leaves the odd part's coefficients unchanged and all of "
      "0.3 x^2 as residual", np.allclose(even.coefficients, (0.8, -0.4), atol=1e-6)
      and abs(even.sup_residual - 0.3) < 1e-3)
claim("x|x| and tanh leave residuals that are small (below 0.1) but not zero (above 1e-3)",
      all(1e-3 < f.sup_residual < 0.1 for f in (odd_abs, odd_tanh)),
      x_abs_x=odd_abs.sup_residual, tanh=odd_tanh.sup_residual)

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
    # the audit runs the same plant longer: its window is four reference periods
    audit = audit_plant(run.config, "matched", trajectory=run)
    estimate = ", ".join(f"{v:.3f}" for v in run.theta_hat_final)
    print(f"{label:<20} RMS {rms_tracking_error(run):.5f}  theta_hat(20 s) = ({estimate})  "
          f"unexplained residual {audit.hypotheses.basis_held_out:.4f} (held-out RMS)")
    print(f"{'':<20} {audit.verdict}")
outside_audit = audit
found = outside_audit.hypotheses.found("term")
late = inside.time > 20.0 - 4 * np.pi
claim("outside P the RMS error is larger than inside",
      rms_tracking_error(outside) > rms_tracking_error(inside),
      inside=rms_tracking_error(inside), outside=rms_tracking_error(outside))
claim("and biased: over the last reference period its mean is more than five times the "
      "matched plant's", abs(np.mean(outside.error[late])) > 5 * abs(np.mean(inside.error[late])),
      inside=np.mean(inside.error[late]), outside=np.mean(outside.error[late]))
claim("the audit says revise and names assumption 5 (a usable parameterization) and "
      "nothing else", outside_audit.conclusion.value == "revise the model class"
      and outside_audit.failed_assumptions == (5,))
claim("the term it finds is x^2, with a coefficient within 2 % of the true 0.3",
      found is not None and found.label == "x^2" and abs(found.coefficients[0] - 0.3) < 0.006,
      coefficient=found.coefficients[0] if found else None)
claim("the residual does work in the Lyapunov budget (|int e Delta dt| above 1e-3)",
      abs(outside_audit.budget.residual_work) > 1e-3,
      residual_work=outside_audit.budget.residual_work)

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
# a part of $\dot x$ that no coefficient of $x$ and $x^3$ explains, and of the
# candidate explanations it compares (a lag in the input, an exogenous input, and
# each function of $x$ outside the basis) one function, $x^2$, explains it on
# reference periods the fit did not see. The verdict is "revise the model class": it
# names the term with its coefficient, and assumption 5 (a usable parameterization). The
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
# | # | assumption | what goes wrong without it | where these notebooks show it |
# |---|---|---|---|
# | 1 | known relative degree | the error equation is wrong; added lag becomes a residual | notebooks 04 (row 1), 08, 09: the hidden actuator |
# | 2 | known control direction | the "stabilizing" sign destabilizes | notebook 04 (row 2), notebook 06 |
# | 3 | nonvanishing input gain | the command needed becomes unbounded | not simulated here: stated by the lesson |
# | 4 | matched or strict-feedback uncertainty | cancellation at the input is impossible | notebook 04 (row 3), Problem 3 |
# | 5 | usable parameterization | no regressor multiplies the parameter error | this notebook (the $x^2$ term), notebook 05 |
# | 6 | stable internal dynamics | output tracking hides a diverging state | notebook 04 (row 4) |
# | 7 | required signals available | state-feedback proofs do not transfer | not simulated here: every design in these notebooks measures its state |
# | 8 | validity domain | residual bounds hold only on a compact set | notebook 07, notebook 04 (row 8) |
#
# Two rows have no experiment. A gain $b(x)$ that crosses zero (row 3) asks for an
# unbounded command near the crossing, and an output-feedback design (row 7) needs an
# observer whose error enters the proof; both are beyond this lesson's plants.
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

# %%
claims_summary()
