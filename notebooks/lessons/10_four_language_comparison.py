# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # The same experiment in five languages
#
# *Chapter 18, Lesson 5, Sections 12–16.*
#
# The lesson gives its case study (the matched plant against the plant with a hidden
# actuator) as programs in Python, C++, Java, MATLAB (with a Simulink diagram) and
# Mathematica. This project carries ports of all of them in
# `src/adaptive_audit/ports/`. Here you run them, compare each with the library's
# `solve_ivp` solution, and account for every difference you see.
#
# **You will** run the ports on this machine, overlay their trajectories, and measure
# how far each one is from the library.
#
# **You will learn** that three different things are easily mistaken for one another:
# the integration method (fixed-step RK4, adaptive `ode45`), the grid the RMS is
# averaged over, and how each program treats a run that diverges.
#
# **You need** the case study of Section 11 and the idea of a method's order of
# accuracy. The C++ and Java ports need `g++` and Java 17. The MATLAB port runs in GNU
# Octave. The Simulink diagram needs `python-control`. A port whose toolchain is
# missing is listed as such, not hidden.

# %%
import matplotlib.pyplot as plt
import numpy as np

from adaptive_audit import Configuration, rms_tracking_error, simulate
from adaptive_audit.claims import claim
from adaptive_audit.claims import summary as claims_summary
from adaptive_audit.ports import PORTS, compare_ports, select_ports

config = Configuration()  # the lesson's defaults
for port in PORTS:
    print(f"{port.language:<36} {port.method}")

# %% [markdown]
# ## Running the ports
#
# `compare_ports` builds each port in a scratch folder and runs it with the same
# configuration file. It reads the CSV the port writes (the lesson's column schema)
# and simulates the library on the port's own output grid. The Wolfram Language ports
# are left out here. The Mathics3 interpreter needs about a minute for the RK4 loop
# (with its step compiled through llvmlite; several minutes without), more than a
# notebook that runs in seconds should spend, and `wolframscript` is proprietary.
# The test suite runs the Mathics3 port
# (`tests/test_ports.py`), and so does `adaptive-audit compare --only wolfram`.
#
# Which toolchains exist differs between machines, so the table below is not part of
# the notebook's checked output. The assertions after it are.

# %%
# NBVAL_IGNORE_OUTPUT
fast = [p for p in PORTS if not p.language.startswith("Wolfram")]
comparison = compare_ports(config, fast, keep_data=True)
print(comparison.table())

# %%
ran = [r for r in comparison.ports if r.status == "ok"]
assert not [r for r in comparison.ports if r.status == "failed"], "a port failed"
for result in ran:
    # Every program on the lesson's 20001-point grid prints the lesson's figures ...
    assert (f"{result.rms_matched:.6f}", f"{result.rms_hidden:.6f}") == ("0.038922", "0.045067")
    # ... and follows the library's trajectory to far better than those six digits.
    assert result.max_abs_diff_x < 1e-6
print("every port that ran reproduces 0.038922 / 0.045067 and the library's x(t) to 1e-6")
by_name = {r.language: r for r in ran}


def when_ran(names, statement, holds):
    """A claim about ports, made only where their toolchains ran (else said so)."""
    if all(name in by_name for name in names):
        claim(statement, holds())
    else:
        print(f"not checked here (toolchain missing): {statement}")


when_ran(("C++17", "Java 17"), "C++ and Java agree with each other to 1e-13, and with the "
         "library to between 1e-12 and 1e-10",
         lambda: np.max(np.abs(by_name["C++17"].data[:, 3] - by_name["Java 17"].data[:, 3]))
         < 1e-13 and all(1e-12 < by_name[n].max_abs_diff_x < 1e-10 for n in ("C++17", "Java 17")))
when_ran(("MATLAB/Octave", "Block diagram (Simulink-equivalent)"),
         "the adaptive ports (ode45, RK45) differ from the library by between 1e-10 and 1e-8",
         lambda: all(1e-10 < by_name[n].max_abs_diff_x < 1e-8
                     for n in ("MATLAB/Octave", "Block diagram (Simulink-equivalent)")))

# %% [markdown]
# ## Trajectories and differences
#
# Drawn on top of each other, the trajectories are indistinguishable. The right panel
# shows how far each port is from the library: the peak distance in each 0.2 s
# window, on a logarithmic scale. C++ and Java compute the same floating-point
# operations in the same order, so their curves lie on top of each other.

# %%
library = {s: simulate(config.resolved(s), s) for s in ("matched", "hidden")}
fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
left.plot(library["hidden"].time, library["hidden"].reference, "k", lw=1, label="reference")
left.plot(library["hidden"].time, library["hidden"].x, lw=3, alpha=0.4, label="library, hidden")
for result in ran:
    left.plot(result.data[:, 0], result.data[:, 3], lw=1, label=result.language)
    gap = np.abs(result.data[:, 3] - library["hidden"].x)[:-1].reshape(-1, 200).max(axis=1)
    right.semilogy(result.data[:-1:200, 0], np.maximum(gap, 1e-16), drawstyle="steps-post",
                   label=result.language)
left.set(xlabel="time [s]", ylabel="x, hidden-actuator plant", title="All ports, one curve")
right.set(xlabel="time [s]", ylabel="max |x_port - x_library| per 0.2 s",
          title="Distance from the library")
left.legend(fontsize="small")
right.legend(fontsize="small")
plt.show()

# %% [markdown]
# ## Difference 1: the integration method
#
# The C++ and Java ports use the lesson's fixed-step RK4 at `dt = 0.001`. Its global
# error is of order `dt^4`: far below the library's own tolerance (`rtol = 1e-10`).
# What the table shows for them, about `1e-11`, is therefore the library's error, not
# theirs. Octave's `ode45` and the block diagram (RK45) are adaptive, with steps
# chosen to meet `RelTol = 1e-8`, so they differ by about `1e-9`.
#
# The Mathics3 port uses RK4 at the lesson notebook's largest step,
# `h = final_time / 2000 = 0.01`. How much does that cost? The C++ port is the same
# method, and it runs in seconds. If the method is of fourth order, each halving of
# the step divides the error by `2^4 = 16`:

# %%
# NBVAL_IGNORE_OUTPUT
cpp = select_ports(["c++"])
errors = {}
for dt in (0.04, 0.02, 0.01):
    result = compare_ports(config.replace(dt=dt), cpp).ports[0]
    if result.status != "ok":
        print("C++ toolchain not available here:", result.message)
        break
    errors[dt] = result.max_abs_diff_x
    print(f"dt = {dt:<6} max |x_port - x_library| = {result.max_abs_diff_x:.2e}")
steps = sorted(errors, reverse=True)
for coarser, finer in zip(steps, steps[1:]):
    ratio = errors[coarser] / errors[finer]
    print(f"error ratio for dt {coarser} -> {finer}: {ratio:.1f}")
    assert 12 < ratio < 20  # fourth order: 16
if 0.01 in errors:
    claim(f"at h = 0.01 the RK4 error is {errors[0.01]:.1e}, between 3e-9 and 1.2e-8",
          3e-9 < errors[0.01] < 1.2e-8)

# %% [markdown]
# The claim above gives the RK4 error at `h = 0.01`: the accuracy to expect of the
# Mathics3 port, which the test suite checks there.

# %% [markdown]
# ## Difference 2: the grid the RMS is averaged over
#
# The RMS error is a mean over samples, so it depends on which samples are taken. The
# lesson's Mathematica evaluates its solution at `Subdivide[0, 20, 4000]`, 4001
# points. The other programs use 20001 points, and the Mathics3 port uses its 2001
# step points. With the *same* trajectory (the library's), the three grids give:

# %%
grid_rms = {}
for points in (20001, 4001, 2001):
    grid_config = config.replace(dt=config.final_time / (points - 1))
    values = grid_rms[points] = [rms_tracking_error(simulate(grid_config, s))
                                 for s in ("matched", "hidden")]
    print(f"{points:>6} points: matched {values[0]:.6f}   hidden {values[1]:.6f}")
spread = max(abs(grid_rms[p][i] / grid_rms[20001][i] - 1) for p in (4001, 2001) for i in (0, 1))
claim(f"the coarser grids' RMS values differ from the finest's by up to {100 * spread:.2f} %, "
      "less than one percent but far above any integration error", 1e-3 < spread < 1e-2)

# %% [markdown]
# The differences reach a few tenths of a percent (the claim gives the largest). They
# are far larger than any integration error above, and they have nothing to do with
# the solver. The sample
# mean over a grid of `N` points that includes both ends is the trapezoid rule plus
# half of each end point's weight:
#
# $$\frac{1}{N}\sum_{i=0}^{N-1} e_i^2 \;=\; \frac{N-1}{N}\,\frac{1}{T}\int_0^T e^2\,dt
#   \;+\; \frac{e(0)^2 + e(T)^2}{2N} \;+\; O(h^2).$$
#
# The error starts at `e(0) = 0.25`, so a coarse grid counts that first sample more.
# Check the formula against the three grids, with the integral taken on the finest
# one. What the formula leaves unexplained is the trapezoid rule's `O(h^2)` error,
# which grows fourfold each time the step doubles:

# %%
from scipy.integrate import simpson

fine = simulate(config, "matched")
mean_square = simpson(fine.error**2, x=fine.time) / config.final_time
ends = fine.error[0] ** 2 + fine.error[-1] ** 2
for points in (20001, 4001, 2001):
    predicted = np.sqrt((points - 1) / points * mean_square + ends / (2 * points))
    sampled = rms_tracking_error(simulate(config.replace(dt=config.final_time / (points - 1)),
                                          "matched"))
    shift = sampled - np.sqrt(mean_square)  # what the grid adds to the continuous RMS
    print(f"{points:>6} points: sampled {sampled:.7f}   predicted {predicted:.7f}   "
          f"shift {shift:.2e}, unexplained {sampled - predicted:.1e}")
    assert abs(sampled - predicted) < 0.02 * shift  # the rest is the O(h^2) term

# %% [markdown]
# A fair comparison of RMS figures therefore samples both programs on the same grid.
# `compare_ports` does so, and reports it as `library_rms_*` in its results.
#
# ## Difference 3: what happens when a run diverges
#
# The lesson's RK4 programs check `|x| > state_limit` at each sample and fill the
# rest of the run with NaN. The MATLAB script and the library stop the integration
# at a terminal event instead, so they know the crossing time exactly. To see both,
# take a configuration that escapes: no adaptation, `r = 0` and `theta2 = +1`. The
# plant is then `x' = x^3 - 2.2 x`, which leaves any bound from `x0 = 2`.

# %%
escape = config.replace(theta2=1.0, gamma1=0.0, gamma2=0.0, reference_amplitude=0.0,
                        x0=2.0, final_time=1.0)
run = simulate(escape, "matched")
print(f"library: diverged = {run.diverged}, event at t = {run.divergence_time:.6f} s")
print(f"last finite sample at t = {run.time[run.finite][-1]:.3f} s")

# %%
# NBVAL_IGNORE_OUTPUT
result = compare_ports(escape, cpp, keep_data=True).ports[0]
if result.status == "ok":
    first_nan = result.data[np.isnan(result.data[:, 2]), 0][0]
    print(f"C++ port: first NaN sample at t = {first_nan:.3f} s "
          f"(the first sample past the limit)")
    claim("the C++ port's first NaN comes within two output steps after the library's event",
          0 < first_nan - run.divergence_time <= 2 * escape.dt)

# %% [markdown]
# The two agree to within one output step: the RK4 program notices the divergence at
# the first sample beyond the limit, while the event locates it between samples.
#
# ## Summary
#
# * Every port reproduces the figures the lesson's programs print when run, 0.038922
#   and 0.045067 (the lesson's text does not print them), and the library's
#   trajectory to about `1e-9` or better.
# * The remaining differences are explained. Fixed-step RK4 is accurate to the fourth
#   power of its step (halving the step divides the error by 16), and adaptive methods
#   to their tolerance.
# * An RMS figure belongs to its sampling grid: the end points weigh `1/(2N)` each,
#   and `e(0)` is large. Compare programs on the same grid.
# * A NaN fill and a terminal event report the same divergence, to within one step.

# %%
# NBVAL_IGNORE_OUTPUT
claims_summary()
