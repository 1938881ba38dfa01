"""Problem 3: adaptive backstepping works where one-step cancellation fails."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import simpson

from adaptive_audit.plants.backstepping import simulate_strict_feedback


def test_design_makes_v_dot_negative_definite():
    # The design equations of the module's docstring, derived again symbolically.
    t = sp.Symbol("t")
    theta, gamma, c1, c2 = sp.symbols("theta gamma c1 c2", positive=True)
    x1, x2, th = (sp.Function(n)(t) for n in ("x1", "x2", "thetahat"))
    r = sp.Function("r")(t)
    z1 = x1 - r
    alpha = -c1 * z1 - th * x1**2 + r.diff(t)
    z2 = x2 - alpha
    d_alpha_dx1 = sp.diff(alpha, x1)
    tau = z1 * x1**2 - z2 * d_alpha_dx1 * x1**2
    u = (-z1 - c2 * z2 + d_alpha_dx1 * (x2 + th * x1**2) + sp.diff(alpha, th) * gamma * tau
         + c1 * r.diff(t) + r.diff(t, 2))
    v = z1**2 / 2 + z2**2 / 2 + (theta - th) ** 2 / (2 * gamma)
    v_dot = v.diff(t).subs({x1.diff(t): x2 + theta * x1**2, x2.diff(t): u,
                            th.diff(t): gamma * tau})
    assert sp.simplify(v_dot + c1 * z1**2 + c2 * z2**2) == 0
    # ... and the library's run follows this law: x2' = u and theta_hat' = gamma tau
    # along its trajectory (finite differences of its samples against the law above)
    values = {theta: 1.0, gamma: 2.0, c1: 2.0, c2: 2.0}
    r_of_t = sp.Rational(1, 2) * sp.sin(t / 2)
    plain = sp.symbols("X1 X2 TH")
    law = [sp.lambdify((t, *plain), (e.subs(r, r_of_t).doit().subs(values)
                                     .subs(dict(zip((x1, x2, th), plain)))), "numpy")
           for e in (u, gamma * tau)]
    run = simulate_strict_feedback("backstepping")
    inner = (run.time > 0.5) & (run.time < run.time[-1] - 0.01)  # past the steep start
    for samples, rule in ((run.x2, law[0]), (run.theta_hat, law[1])):
        measured = np.gradient(samples, run.time)[inner]
        predicted = rule(run.time, run.x1, run.x2, run.theta_hat)[inner]
        np.testing.assert_allclose(measured, predicted, rtol=1e-3,
                                   atol=1e-3 * np.max(np.abs(predicted)))


@pytest.mark.parametrize("start", [(1.5, 0.0), (3.0, 0.0)])
def test_backstepping_tracks_with_its_lyapunov_budget(start):
    run = simulate_strict_feedback("backstepping", x0=start)
    assert not run.diverged
    assert np.all(np.diff(run.lyapunov) <= 1e-9)
    dissipated = simpson(run.c1 * run.z1**2 + run.c2 * run.z2**2, x=run.time)
    assert run.lyapunov[0] - run.lyapunov[-1] == pytest.approx(dissipated, rel=1e-3)
    assert np.max(np.abs(run.z1[run.time > 15])) < 0.05


@pytest.mark.parametrize("start", [(1.5, 0.0), (3.0, 0.0)])
def test_naive_cancellation_at_the_input_fails(start):
    run = simulate_strict_feedback("naive", x0=start)
    assert run.diverged and run.divergence_time < 5.0


def test_unknown_design():
    with pytest.raises(ValueError, match="unknown design `mrac`; allowed: backstepping, naive"):
        simulate_strict_feedback("mrac")


def test_actuator_aware_design_restores_the_lyapunov_identity():
    from adaptive_audit.plants.backstepping import simulate_actuator_aware

    run = simulate_actuator_aware()
    assert not run.diverged
    assert np.all(np.diff(run.lyapunov) <= 1e-9)
    dissipated = simpson(3.0 * run.z1**2 + 3.0 * run.z2**2, x=run.time)
    assert run.lyapunov[0] - run.lyapunov[-1] == pytest.approx(dissipated, rel=1e-6)
