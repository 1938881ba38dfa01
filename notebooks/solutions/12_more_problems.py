# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Problems 7-9: excitation, indistinguishability, and an audit of your own
#
# *Chapter 18, Lesson 5: practice the lesson does not give.*
#
# Three more problems in the format of notebook 11: each names what to produce and its
# points; `check(n, globals())` runs the public checks (here of form and consistency
# only, for no points), and the hidden checks judge every value after you submit.

# %% tags=["parameters"]
EXERCISE_PARAMETERS = {}

# %%
import numpy as np

from adaptive_audit.exercises import answer, check, describe, parameters

# %% [markdown]
# ## Problem 7: persistent excitation (Section 4)
#
# The estimates of Section 4 converge to $\theta$ only if the regressor
# $\phi = [x,\ x^3]^\top$ is persistently exciting. Suppose the loop tracks perfectly,
# so $x(t) = r(t) = A\sin t$. Compute the average of $\phi\phi^\top$ over one period
# (`excitation`, a 2x2 array) and its smallest eigenvalue (`lambda_min`). Is $\phi$
# persistently exciting when the reference is a constant instead
# (`constant_reference_pe`, a bool)?

# %%
print(describe(7))
p7 = parameters(7, EXERCISE_PARAMETERS)

# %%
with answer("excitation", "lambda_min", "constant_reference_pe"):
    ### BEGIN SOLUTION
    a = p7["amplitude"]
    # period means: sin^2 -> 1/2, sin^4 -> 3/8, sin^6 -> 5/16
    excitation = np.array([[a**2 / 2, 3 * a**4 / 8], [3 * a**4 / 8, 5 * a**6 / 16]])
    lambda_min = float(np.linalg.eigvalsh(excitation)[0])
    constant_reference_pe = False
    print(np.round(excitation, 6), f"lambda_min = {lambda_min:.6g}")
    ### END SOLUTION

# %%
check(7, globals())

# %% [markdown] tags=["solution"]
# **Solution.** $\phi\phi^\top = \begin{bmatrix} x^2 & x^4 \\ x^4 & x^6\end{bmatrix}$, and
# over a period of $A\sin t$ the means are $A^2/2$, $3A^4/8$ and $5A^6/16$. The
# determinant is $A^8(5/32 - 9/64) = A^8/64 > 0$: the sinusoid excites both
# directions, weakly (the eigenvalue scales like $A^6$ for small $A$). At a constant
# $x = c$, $\phi\phi^\top$ is the outer product of one vector, rank one: the direction
# $[c^2, -1]$ is never excited, and only $\theta_1 c + \theta_2 c^3$ is identified.
# sympy checks the means, quadrature checks the matrix, and the library's
# `excitation_level` on a simulated run agrees with the formula up to the tracking
# error.

# %% tags=["solution"]
import sympy as sp
from scipy.integrate import quad

from adaptive_audit.formatting import rounded

t, amp = sp.symbols("t A", positive=True)
for power, mean in ((2, sp.Rational(1, 2)), (4, sp.Rational(3, 8)), (6, sp.Rational(5, 16))):
    assert sp.integrate(sp.sin(t) ** power, (t, 0, 2 * sp.pi)) / (2 * sp.pi) == mean
matrix = sp.Matrix([[amp**2 / 2, 3 * amp**4 / 8], [3 * amp**4 / 8, 5 * amp**6 / 16]])
assert sp.simplify(matrix.det() - amp**8 / 64) == 0
powers = (1, 3)  # phi = [x, x^3]
numeric = np.array([[quad(lambda s, p=p, q=q: (a * np.sin(s)) ** (p + q), 0, 2 * np.pi)[0]
                     / (2 * np.pi) for q in powers] for p in powers])
assert np.allclose(numeric, excitation, rtol=1e-10, atol=1e-14)
constant = np.outer([0.5, 0.5**3], [0.5, 0.5**3])
smallest, largest = np.linalg.eigvalsh(constant)
print(f"constant reference: eigenvalues {rounded(smallest, '.3g', floor=1e-15)} and "
      f"{largest:.6g}")
assert abs(smallest) < 1e-15

from adaptive_audit import Configuration, excitation_level, simulate

run = simulate(Configuration(reference_amplitude=a, reference_frequency=1.0,
                             final_time=40.0), "matched")
measured = excitation_level(run, 2 * np.pi * 3)  # three periods at the end
print(f"formula {lambda_min:.6g}, simulated loop {measured:.6g} "
      f"({100 * (measured / lambda_min - 1):+.1f}%: x is r only up to the tracking error)")
assert abs(measured - lambda_min) < 0.25 * lambda_min

# %% [markdown]
# ## Problem 8: indistinguishability (Section 8)
#
# Plant A is $\dot x = a x + u$; plant B is $\dot x = b x^3 + u$. A controller regulates
# the state at $x = \bar x$. Find the $b$ for which the two plants have the same vector
# field at $\bar x$ (`b_equivalent`), write `difference(x)` $= a x - b x^3$ with that $b$,
# and say whether holding $x$ at $\bar x$ can tell the plants apart
# (`setpoint_distinguishes`, a bool).

# %%
print(describe(8))
p8 = parameters(8, EXERCISE_PARAMETERS)

# %%
with answer("b_equivalent", "setpoint_distinguishes"):
    ### BEGIN SOLUTION
    b_equivalent = p8["a"] / p8["xbar"] ** 2
    setpoint_distinguishes = False
    ### END SOLUTION


def difference(x):
    """The difference the statement of Problem 8 defines, with your ``b_equivalent``."""
    ### BEGIN SOLUTION
    return p8["a"] * x - b_equivalent * x**3
    ### END SOLUTION


# %%
check(8, globals())

# %% [markdown] tags=["solution"]
# **Solution.** $a\bar x = b\bar x^3$ gives $b = a/\bar x^2$. At $x = \bar x$ both plants
# need the same input $u = -a\bar x$ to stay put, and produce the same data: the
# record of a run held at $\bar x$ does not distinguish them (a transient toward
# $\bar x$ does; only the regulated steady state is uninformative). They differ away from $\bar x$
# (`difference` vanishes only at $0$ and $\pm\bar x$), so an experiment must move the
# state. Simulated: the same input holds both at $\bar x$; a step of the input separates
# them.

# %% tags=["solution"]
from scipy.integrate import solve_ivp

xbar, u_hold = p8["xbar"], -p8["a"] * p8["xbar"]
for name, field in (("A", lambda x: p8["a"] * x), ("B", lambda x: b_equivalent * x**3)):
    held = solve_ivp(lambda t, s: [field(s[0]) + u_hold], (0, 5), [xbar], rtol=1e-10)
    moved = solve_ivp(lambda t, s: [field(s[0]) + u_hold - 0.2], (0, 1), [xbar], rtol=1e-10)
    print(f"plant {name}: held x(5) = {held.y[0, -1]:.10f}; after a step, x(1) = "
          f"{moved.y[0, -1]:.6f}")
    assert abs(held.y[0, -1] - xbar) < 1e-8
roots = np.roots([-b_equivalent, 0, p8["a"], 0])
assert np.allclose(sorted(roots.real), sorted([-xbar, 0.0, xbar]))

# %% [markdown]
# ## Problem 9: a structural audit of a plant you have not seen (Section 10)
#
# A new plant: $\dot x = \theta_1\sin x + \theta_2\,x|x| + u$ with unknown
# $\theta_1, \theta_2$, and a second version whose input passes through an actuator
# $\tau\dot z = -z + u_c$. Write the audit's first answers as data: the known functions
# in the library's basis names (`basis`), the number of unknown coefficients
# (`unknown_coefficients`), and $k\tau$ for the lesson's $k = 3$ (`k_tau`). Then run the
# library's audit (`audit_plant`) on both versions, without disturbance, and report
# its verdicts (`justified_matched`, `justified_hidden`) and the actuator time constant
# the audit identified online for the version with the actuator (`identified_lag`).

# %%
print(describe(9))
p9 = parameters(9, EXERCISE_PARAMETERS)

# %%
from adaptive_audit import Configuration, audit_plant

with answer("basis", "unknown_coefficients", "k_tau", "justified_matched",
            "justified_hidden", "identified_lag"):
    ### BEGIN SOLUTION
    basis = ["sin(x)", "x|x|"]
    unknown_coefficients = 2
    plant = Configuration(basis=tuple(basis), theta1=p9["theta1"], theta2=p9["theta2"],
                          actuator_time_constant=p9["tau"], disturbance_amplitude=0.0)
    k_tau = plant.feedback_gain * p9["tau"]
    audits = {s: audit_plant(plant, s) for s in ("matched", "hidden")}
    justified_matched = audits["matched"].justified
    justified_hidden = audits["hidden"].justified
    identified_lag = audits["hidden"].identification.lag
    ### END SOLUTION

# %%
check(9, globals())

# %% [markdown] tags=["solution"]
# **Solution.** Both functions are known and smooth, both coefficients enter linearly,
# and the input enters through its own channel: the matched version lies in the model
# class, and the audit finds it justified. The actuator version is another matter; the
# audit's seven answers and monitors say why:

# %% tags=["solution"]
for name, audit in audits.items():
    print(f"--- {name}: {audit.verdict}")
    for m in audit.monitors:
        print(f"    {m.name}: {m.shown('.4g')} (threshold {m.threshold:g}, "
              f"{'flagged' if m.flagged else 'quiet'})")
print(f"k tau = {k_tau:.3g}")
assert justified_matched

# %% [markdown] tags=["solution"]
# The audit never reads the simulated actuator's $\tau$: it fits the lag from the
# measured input and state alone, and its estimate lands within 10 % of the true value.

# %% tags=["solution"]
print(f"identified lag {identified_lag:.4g} s, true tau {p9['tau']:g} s")
assert abs(identified_lag / p9["tau"] - 1) < 0.10

# %% tags=["hidden-check"]
from adaptive_audit.exercises import grade

results = [r for r in grade(globals(), EXERCISE_PARAMETERS) if r.problem >= 7]
failed = [r for r in results if not r.passed]
assert not failed, failed
print(f"solutions: all {len(results)} checks of problems 7-9 pass, "
      f"{sum(r.awarded for r in results):g} points")
