# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Failure modes caused by wrong structural knowledge
#
# *Chapter 18, Lesson 5, Section 6.*
#
# Section 6 lists eight structural errors, why each breaks the standard proof, and
# the typical response. This notebook runs one experiment for **every row**: first
# the failure, then the response working, or, where the lesson says so, only
# bounding the damage.
#
# **You will** see each failure happen in a small plant built to isolate it, and see
# the remedy change the outcome.
#
# **You will learn** that none of the eight failures is cured by a larger adaptation
# gain. Each needs a change of structure: of the model, of the controller's order,
# of the regulated output, or of the operating set.
#
# **You need** notebooks 02, 03, 05, 06 and 07; this one draws on all of them.

# %%
import matplotlib.pyplot as plt
import numpy as np

from adaptive_audit.formatting import rounded
from adaptive_audit.plants.approximation import GaussianNetwork, simulate_rbf_control
from adaptive_audit.plants.backstepping import compare_relative_degree, simulate_strict_feedback
from adaptive_audit.plants.failure_models import simulate_input_direction, simulate_zero_dynamics
from adaptive_audit.plants.indistinguishability import simulate_plant_pair
from adaptive_audit.plants.nonlinearities import approximation_target
from adaptive_audit.plants.nonlinear_parameterization import simulate_local_gradient
from adaptive_audit.claims import claim
from adaptive_audit.claims import summary as claims_summary
from adaptive_audit.plants.rohrs import plant_frequency_response, simulate_rohrs
from adaptive_audit.explorers import rohrs_explorer


# %% [markdown]
# ## 1. Wrong relative degree
#
# The case study's hidden actuator makes the plant relative degree two, while the
# controller was derived for degree one. *Response: identify the actuator and change
# the controller's order.* With $\tau$ known and $z$ measured, adaptive backstepping
# through the actuator restores an exact Lyapunov identity.

# %%
# the case study's hidden plant without its disturbance (the actuator alone), under the
# degree-one design and under backstepping through the actuator; each identity's
# defect is V(0) - V(T) - int_0^T (dissipation) dt
row = compare_relative_degree()
nominal, aware = row.nominal, row.aware
defect, aware_defect = row.identity_defect, row.aware_identity_defect
print(f"degree-one design: RMS {row.nominal_rms:.4f}, Lyapunov identity off by "
      f"{defect:+.4f}")
print(f"actuator-aware backstepping: RMS {row.aware_rms:.4f}, identity off by "
      f"{rounded(aware_defect, '+.1e', floor=1e-10)}")
assert abs(aware_defect) < 1e-8 < abs(defect)


def budget_defect(time, lyapunov, dissipation_rate):
    """V(0) - V(t) - int_0^t (dissipation) dt at every sample (trapezoid rule)."""
    steps = 0.5 * (dissipation_rate[1:] + dissipation_rate[:-1]) * np.diff(time)
    return lyapunov[0] - lyapunov - np.concatenate([[0.0], np.cumsum(steps)])


nominal_budget = budget_defect(nominal.time, nominal.lyapunov, 3.0 * nominal.error**2)
aware_budget = budget_defect(aware.time, aware.lyapunov, 3.0 * aware.z1**2 + 3.0 * aware.z2**2)

# %% [markdown]
# ## 2. Unknown or changing input direction
#
# For $\dot x = x + b u$, a controller that assumes $b > 0$ uses $u = -3x$. *Response:
# a Nussbaum-type design (Chapter 16)*, $u = N(\zeta)x$ with $\zeta' = x^2$ and
# $N(\zeta) = \zeta^2\cos\zeta$, works whatever the sign, and even when the sign
# changes at $t = 10$ s.

# %%
for b, after in ((-2.0, None), (2.0, -2.0)):
    fixed = simulate_input_direction("fixed sign", b=b, b_after=after)
    nuss = simulate_input_direction("nussbaum", b=b, b_after=after)
    case = f"b = {b:+g}" + (f", then {after:+g} at 10 s" if after is not None else "")
    print(f"{case:<24} fixed sign: diverges at t = {fixed.divergence_time:.2f} s;  Nussbaum: "
          f"|x(20)| < 1e-12: {abs(nuss.x[-1]) < 1e-12}, peak |x| {np.nanmax(np.abs(nuss.x)):.1f}")
    assert fixed.diverged and not nuss.diverged and abs(nuss.x[-1]) < 1e-6

# %% [markdown]
# ## 3. Unmatched uncertainty
#
# Problem 3's plant $\dot x_1 = x_2 + \theta x_1^2$, $\dot x_2 = u$ has $\theta$ in the
# first equation and $u$ in the second. *Response: exploit the strict-feedback
# structure* with adaptive backstepping (Chapter 17).

# %%
naive = simulate_strict_feedback("naive", x0=(1.5, 0.0))
stepped = simulate_strict_feedback("backstepping", x0=(1.5, 0.0))
print(f"cancellation at the input: escapes at t = {naive.divergence_time:.2f} s")
print(f"adaptive backstepping: max |x1 - r| over 15-20 s = "
      f"{np.max(np.abs(stepped.z1[stepped.time > 15])):.3f}, V non-increasing: "
      f"{bool(np.all(np.diff(stepped.lyapunov) <= 1e-9))}")
assert naive.diverged and not stepped.diverged

# %% [markdown]
# ## 4. Unstable zero dynamics
#
# For $\dot y = y + \eta + u$, $\dot\eta = 0.5\eta + y$, exact output tracking leaves
# the internal dynamics $\dot\eta = 0.5\eta$. *Response: redesign the regulated
# output*: $w = y + 1.5\eta$ has stable zero dynamics $\dot\eta = -\eta$.

# %%
hidden_state = simulate_zero_dynamics(0.5)
redesigned = simulate_zero_dynamics(0.5, beta=1.5)
finite = np.isfinite(hidden_state.y)
tracking_gap = np.max(np.abs((hidden_state.y - hidden_state.reference)[finite]))
print(f"track y: max |y - r| = {rounded(tracking_gap, '.1e', floor=1e-10)}"
      f", while |eta| reaches {np.nanmax(np.abs(hidden_state.eta)):.0f} by "
      f"t = {hidden_state.divergence_time:.1f} s")
print(f"track w = y + 1.5 eta: max |eta| = {np.max(np.abs(redesigned.eta)):.2f}, "
      f"max |y| = {np.max(np.abs(redesigned.y)):.2f}, "
      f"max |y - r| = {np.max(np.abs(redesigned.y - redesigned.reference)):.2f}")
assert hidden_state.diverged and not redesigned.diverged
claim("after the redesign y itself no longer tracks r (max |y - r| above 0.1)",
      np.max(np.abs(redesigned.y - redesigned.reference)) > 0.1,
      max_y_error=np.max(np.abs(redesigned.y - redesigned.reference)))

# %% [markdown]
# The redesign is not free: the regulated output is now $w$, and $y$ itself no longer
# tracks $r$ (the claim gives the miss). Choosing another output is a change of the
# control objective, which the specification has to accept.

# %% [markdown]
# ## 5. Unmodelled fast dynamics: the Rohrs counterexample
#
# The plant $2/(s+1)\cdot 229/(s^2+30s+229)$ under an MRAC designed for a first-order
# plant with reference model $3/(s+3)$ (Rohrs, Valavani, Athans and Stein, "Robustness
# of continuous-time adaptive control algorithms in the presence of unmodeled
# dynamics", *IEEE Trans. Automatic Control* 30(9):881-889, 1985). The reference
# $r = 0.3 + 1.85\sin 16.1t$ excites it at 16.1 rad/s, where the *whole* plant's phase
# reaches $-180°$: the modelled pole $2/(s+1)$ gives about $-86°$ of it and the
# omitted pair the rest (the cell below computes both). *Response: reduce the
# adaptation bandwidth, add a robust modification.* These bound the symptom, they do
# not restore tracking.

# %%
constant = simulate_rohrs(amplitude=0.0)
sinusoid = simulate_rohrs()
leaky = simulate_rohrs(leakage=0.5)
slow = simulate_rohrs(gamma=0.1, leakage=0.1)
print(f"r = 0.3: stable, k_r + k_y -> {constant.k_r[-1] + constant.k_y[-1]:.4f}")
print(f"r = 0.3 + 1.85 sin 16.1t: unstable at t = {sinusoid.divergence_time:.1f} s "
      f"(k_y drifted to {sinusoid.k_y[np.isfinite(sinusoid.k_y)][-1]:.1f})")
for name, run in (("leakage sigma = 0.5", leaky), ("gamma = 0.1 with sigma = 0.1", slow)):
    print(f"{name:<29} bounded over 100 s: {not run.diverged}, max |e| over 80-100 s "
          f"{np.max(np.abs(run.error[run.time > 80])):.2f}")
assert sinusoid.diverged and not constant.diverged and not leaky.diverged and not slow.diverged
claim("the leaky and the slow loops keep an error above 0.3 over 80-100 s",
      min(np.max(np.abs(run.error[run.time > 80])) for run in (leaky, slow)) > 0.3)

# %% [markdown]
# The leakage here is $-\sigma(k - k(0))$: it pulls the gains back to their initial
# values, not to zero. That works only because $k(0)$ is already a good controller,
# which is prior knowledge the design assumes without saying so.
#
# Where does 16.1 rad/s come from? The Bode diagram of the true plant:

# %%
omega = np.logspace(-1, 2, 400)
response = plant_frequency_response(omega)
phase = np.degrees(np.unwrap(np.angle(response)))
modelled = np.degrees(np.angle(2 / (1j * 16.1 + 1)))
omitted = np.degrees(np.angle(229 / ((1j * 16.1) ** 2 + 30j * 16.1 + 229)))
fig, (mag_ax, phase_ax) = plt.subplots(2, 1, figsize=(7, 5), sharex=True, layout="constrained")
mag_ax.loglog(omega, np.abs(response))
mag_ax.set(ylabel="|G(jw)|", title="True plant 2/(s+1) * 229/(s^2+30s+229)")
phase_ax.semilogx(omega, phase)
phase_ax.axhline(-180, color="k", ls=":")
for ax in (mag_ax, phase_ax):
    ax.axvline(16.1, color="tab:red", ls="--", label="16.1 rad/s")
    ax.grid(True, which="both", alpha=0.3)
phase_ax.set(xlabel="frequency [rad/s]", ylabel="phase [deg]")
phase_ax.legend()
plt.show()
print(f"at 16.1 rad/s: modelled pole {modelled:.1f} deg, omitted pair {omitted:.1f} deg, "
      f"sum {modelled + omitted:.1f} deg, |G| = {abs(plant_frequency_response(16.1)):.3f}")
claim("at 16.1 rad/s the two parts' phases sum to -180 degrees within 0.1",
      abs(modelled + omitted + 180) < 0.1, modelled=modelled, omitted=omitted)

# %% [markdown]
# Rohrs et al. show two more ways to the same instability, neither needing a
# sinusoidal reference. An output disturbance $n(t) = 0.5\sin 16.1t$ with a constant
# $r = 2$ makes $k_y$ drift slowly, until the loop bursts. A large constant
# reference alone moves the adaptive loop's operating point until it is unstable:

# %%
noisy = simulate_rohrs(offset=2.0, amplitude=0.0, noise_amplitude=0.5, final_time=200.0)
quiet = simulate_rohrs(offset=2.0, amplitude=0.0, final_time=200.0)
large = simulate_rohrs(offset=5.0, amplitude=0.0)
moderate = simulate_rohrs(offset=4.0, amplitude=0.0)
finite_ky = np.isfinite(noisy.k_y)
fig, ax = plt.subplots(figsize=(7, 3.2), layout="constrained")
ax.plot(noisy.time[finite_ky], noisy.k_y[finite_ky], label="r = 2, n = 0.5 sin 16.1t")
ax.plot(quiet.time, quiet.k_y, label="r = 2, no noise")
ax.set(xlabel="time [s]", ylabel="k_y", title="Output noise at 16.1 rad/s: drift, then burst")
ax.legend()
plt.show()
print(f"r = 2 with noise: diverges at t = {noisy.divergence_time:.1f} s;  without: "
      f"{'diverges' if quiet.diverged else 'bounded'} over 200 s")
print(f"constant r = 5: diverges at t = {large.divergence_time:.1f} s;  r = 4: "
      f"{'diverges' if moderate.diverged else 'bounded'} over 100 s")
claim("the noise alone turns the stable r = 2 loop unstable",
      noisy.diverged and not quiet.diverged)
claim("a constant r = 5 is unstable where r = 4 is not", large.diverged and not moderate.diverged)

# %% [markdown]
# **Explore the Rohrs loop.** The same loop over a shorter horizon, with the
# reference's frequency and amplitude and the leakage on sliders. A Rohrs run
# integrates the fast poles finely and takes a moment; a value visited before
# redraws at once (without a kernel, this is the figure at the lesson's reference).

# %%
explorer = rohrs_explorer()
explorer.show()

# %% [markdown]
# ## 6. Nonlinear parameterization
#
# For $\dot x = \sin(2x) + u$, the gradient law on the local linearization diverges
# from a far estimate (notebook 05). *Response: problem-specific structure.* Here that
# means knowing an interval for $\theta$, say $[1.5, 2.5]$, and keeping the estimate
# in it by projection: the update is stopped where it would leave.

# %%
far = simulate_local_gradient(theta_hat0=4.0, final_time=100.0)
near = simulate_local_gradient(theta_hat0=4.0, final_time=100.0, projection=(1.5, 2.5))
print(f"from theta_hat = 4.0: theta_hat(100 s) = {far.theta_hat[-1]:.1f} (runs away)")
print(f"from 4.0, projected onto [1.5, 2.5]: theta_hat(100 s) = {near.theta_hat[-1]:.4f}, "
      f"max |e| over 90-100 s = {np.max(np.abs(near.error[near.time > 90])):.1e}")
assert far.theta_hat[-1] > 10 and abs(near.theta_hat[-1] - 2.0) < 1e-6
sign_change = np.pi / (2 * 2.5)
claim("the projected estimate stays in [1.5, 2.5] and ends at theta = 2",
      near.theta_hat.min() >= 1.5 - 1e-9 and near.theta_hat.max() <= 2.5 + 1e-9
      and abs(near.theta_hat[-1] - 2.0) < 1e-6)
claim(f"the state reaches |x| = {np.max(np.abs(near.x)):.2f}, beyond pi/(2 * 2.5) = "
      f"{sign_change:.2f}, where x cos(theta_hat x) changes sign inside the interval",
      np.max(np.abs(near.x)) > sign_change)

# %% [markdown]
# Projection works in this run, but no proof covers it. The law's regressor is
# $\partial f/\partial\theta = x\cos(\hat\theta x)$, and on this trajectory $|\hat\theta x|$
# passes $\pi/2$ for every $\hat\theta$ in the interval (the claim above): the regressor
# changes sign, so the linear-case Lyapunov argument does not carry over, and a
# known interval alone is not enough for a guarantee. A guarantee needs more
# structure: a reparameterization that makes the uncertainty monotone or linear, or a
# min-max design with a bound over the interval (notebook 05; Annaswamy, Skantze and
# Loh, *Automatica* 34(1), 1998).

# %% [markdown]
# ## 7. Unknown state dimension or hidden mode
#
# The pair of notebook 06: $P_2$ reverses its input direction at $T = 5$ s. The
# textbook controller stabilizes $P_1$ and loses $P_2$. *Response: model validation
# before tuning.* The nominal model $\dot x = x + u$ predicts $P_2$ perfectly until
# $T$, and then fails by a margin no noise could explain.

# %%
pair = simulate_plant_pair("assume b = +1")
finite = np.isfinite(pair.x2)
# relative misfit |x' - (x + u)| / |x|, with x' by central differences
misfit = np.abs(np.gradient(pair.x2[finite], pair.time[finite])
                - (pair.x2 + pair.u2)[finite]) / np.abs(pair.x2[finite])
times = pair.time[finite]
before = misfit[(times > 0.01) & (times < 4.99)].max()  # skip the one-sided end point
after = misfit[times > 5.01].min()
print(f"P2 diverges: {pair.diverged[1]};  relative misfit of the nominal model: at most "
      f"{before:.1e} before T, at least {after:.2f} after T (predicted -2x, true 4x)")
assert pair.diverged[1] and after > 1e4 * before

# %% [markdown]
# ## 8. Approximation outside the training domain
#
# The RBF controller of notebook 07 is accurate on $\Omega = [-2, 2]$. *Response:
# constrain the operating set*, here with a reference governor.

# %%
network = GaussianNetwork.on_domain((-2.0, 2.0), 15)
unknown = approximation_target  # f(x) = sin 2x + x^3/4, as in notebook 07

leaving = simulate_rbf_control(unknown, network, reference_amplitude=3.0)
governed = simulate_rbf_control(unknown, network, reference_amplitude=3.0, governor_radius=1.8)
print(f"r = 3 sin 0.5t: escapes at t = {leaving.divergence_time:.2f} s;  with governor: "
      f"stays in Omega {bool(governed.inside.all())}")
assert leaving.diverged and not governed.diverged and governed.inside.all()

# %% [markdown]
# ## The table, measured
#
# The library runs the same eight experiments in
# `adaptive_audit.report.failure_table.measure_failure_modes`, and the design-audit report
# prints Section 6's table from it: the lesson's row, what the failure measured, and
# what the response measured (`tests/test_failure_table.py` checks that every row
# reproduces). The figure below puts the eight side by side.

# %%
fixed_wrong = simulate_input_direction("fixed sign", b=-2.0)
nussbaum_wrong = simulate_input_direction("nussbaum", b=-2.0)
fig, axes = plt.subplots(2, 4, figsize=(14, 6), layout="constrained")
panels = [
    ("1. relative degree", nominal.time, np.abs(nominal_budget), aware.time,
     np.abs(aware_budget), "|V(0) - V(t) - int dissipation|"),
    ("2. input direction", fixed_wrong.time, np.abs(fixed_wrong.x), nussbaum_wrong.time,
     np.abs(nussbaum_wrong.x), "|x|"),
    ("3. unmatched", naive.time, np.abs(naive.z1), stepped.time, np.abs(stepped.z1), "|x1 - r|"),
    ("4. zero dynamics", hidden_state.time, np.abs(hidden_state.eta), redesigned.time,
     np.abs(redesigned.eta), "|eta|"),
    ("5. Rohrs", sinusoid.time, np.abs(sinusoid.error), leaky.time, np.abs(leaky.error), "|e|"),
    ("6. nonlinear param.", far.time, np.abs(far.theta_hat - 2), near.time,
     np.abs(near.theta_hat - 2), "|theta_hat - theta|"),
    ("7. hidden mode", pair.time, np.abs(pair.x2), times, misfit,
     "|x2| (red), validation misfit (green)"),
    ("8. outside Omega", leaving.time, np.abs(leaving.x), governed.time, np.abs(governed.x), "|x|"),
]
for ax, (title, t1, y1, t2, y2, label) in zip(axes.flat, panels):
    ax.semilogy(t1, np.maximum(y1, 1e-12), color="tab:red", label="failure")
    ax.semilogy(t2, np.maximum(y2, 1e-12), color="tab:green", label="response")
    ax.set(title=title, xlabel="time [s]", ylabel=label)
axes[0, 0].legend(fontsize="small")
fig.suptitle("Section 6, row by row: the failure (red) and the typical response (green)")
plt.show()

# %% [markdown]
# Panel 1 plots the Lyapunov budget's defect: the degree-one design's identity fails
# by the residual's work, backstepping's holds to rounding. Panel 7 plots, in green,
# the validation misfit: the response there is to *detect* the change, from the first
# samples after $T$ and not before, not to survive it.
#
# ## Summary
#
# * Every row of Section 6 fails for a structural reason, and none of the remedies
#   is "more adaptation gain".
# * Wrong relative degree and unmatched uncertainty need a controller derived
#   through the recursion (backstepping). An unknown direction needs a Nussbaum
#   gain. Unstable zero dynamics need another regulated output.
# * Fast unmodelled dynamics can only be bounded by bandwidth and robust
#   modifications, not cured: the Rohrs loop keeps an error above 0.3. Noise at the
#   critical frequency or a large constant reference destabilises it as well.
# * Nonlinear parameterization, hidden modes and approximation domains need prior
#   knowledge (an interval, a validated model, a domain) and a mechanism that keeps
#   the loop where that knowledge holds. Projection keeps the nonlinear
#   estimate in its interval, which worked here but is not, on its own, a proof.
#
# **References.** C. E. Rohrs, L. Valavani, M. Athans and G. Stein, *IEEE Trans.
# Automatic Control* 30(9):881-889, 1985. P. A. Ioannou and J. Sun, *Robust Adaptive
# Control*, Prentice Hall, 1996. M. Krstić, I. Kanellakopoulos and P. Kokotović,
# *Nonlinear and Adaptive Control Design*, Wiley, 1995. A. M. Annaswamy, F. P. Skantze
# and A.-P. Loh, "Adaptive control of continuous time systems with convex/concave
# parametrization", *Automatica* 34(1):33-49, 1998.

# %%
claims_summary()
