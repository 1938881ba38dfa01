"""Tests of adaptive_audit.simulate against independent references.

Expected values come from the lesson's printed figures, an independent RK4
(tests/reference_rk4.py), closed-form solutions, and the Lyapunov algebra of
Sections 4 and 5 evaluated in the test itself.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from scipy.integrate import simpson

from adaptive_audit import (
    Configuration,
    Scenario,
    rms_tracking_error,
    simulate,
    simulate_batch,
    time_grid,
)
from reference_rk4 import lesson_rk4
from tolerance_units import ALLOWED_UNITS, error_in_tolerance_units


@pytest.fixture(scope="module")
def default_runs():
    return {s: simulate(Configuration(), s) for s in Scenario}


@pytest.fixture(scope="module")
def rk4_runs():
    return {Scenario.MATCHED: lesson_rk4(hidden=False), Scenario.HIDDEN: lesson_rk4(hidden=True)}


# -- the lesson's printed figures -------------------------------------------------------
@pytest.mark.parametrize(("scenario", "printed"), [(Scenario.MATCHED, "0.038922"),
                                                   (Scenario.HIDDEN, "0.045067")])
def test_rms_reproduces_lesson_figures(default_runs, scenario, printed):
    assert f"{rms_tracking_error(default_runs[scenario]):.6f}" == printed


# -- agreement with an independent fixed-step RK4 ---------------------------------------------
@pytest.mark.parametrize("scenario", list(Scenario))
def test_trajectory_matches_independent_rk4(default_runs, rk4_runs, scenario):
    ours, ref = default_runs[scenario], rk4_runs[scenario]
    np.testing.assert_allclose(ours.time, ref["time"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours.reference, ref["r"], rtol=0, atol=1e-12)
    # RK4 at dt = 1e-3 is accurate to ~1e-12 here, a tenth of a unit of solve_ivp's
    # tolerance (rtol 1e-10, atol 1e-12): the states must agree to a few units, the
    # command (computed from them) to a few units of its own size.
    cfg = ours.config
    states = np.stack([ours.x, ours.z, ours.theta_hat[:, 0], ours.theta_hat[:, 1]])
    truth = np.array([ref[key] for key in ("x", "z", "a", "b")])
    units = error_in_tolerance_units(states, truth, cfg.rtol, cfg.atol)
    assert units.max() < ALLOWED_UNITS, (units.max(), ours.time[units.argmax()])
    command = np.array(ref["u"])
    assert np.max(np.abs(ours.commanded_input - command)) < ALLOWED_UNITS * (
        cfg.atol + cfg.rtol * np.max(np.abs(command)))


def test_time_grid_follows_lesson_definition():
    grid = time_grid(Configuration(dt=0.003, final_time=1.0))
    assert grid.size == round(1.0 / 0.003) + 1 == 334
    assert grid[0] == 0.0 and grid[-1] == 1.0


def _measured_residual(run):
    """``Delta = x' - theta^T phi(x) - u_c`` read from the sampled state alone.

    ``x'`` by the five-point central difference (truncation ``dt^4 x^(5) / 30``) and
    ``u_c`` from the lesson's law typed out, so nothing of ``Trajectory.residual``
    (nor of the closed loop's right-hand side) enters.  Samples in error by
    ``rtol |x| + atol`` make a difference quotient wrong by that over ``dt``: the
    returned unit of tolerance.
    """
    cfg, t, x = run.config, run.time, run.x
    a, b = run.theta_hat[:, 0], run.theta_hat[:, 1]
    dt = t[1] - t[0]
    rate = (x[:-4] - 8 * x[1:-3] + 8 * x[3:-1] - x[4:]) / (12 * dt)
    u_c = -a * x - b * x**3 + 0.3 * np.cos(0.5 * t) - 3.0 * (x - 0.6 * np.sin(0.5 * t))
    inner = slice(2, -2)
    measured = rate - (0.8 * x[inner] - 0.4 * x[inner] ** 3) - u_c[inner]
    unit = (cfg.rtol * np.max(np.abs(x)) + cfg.atol) / dt
    return measured, run.residual[inner], unit


def test_matched_plant_has_no_residual(default_runs):
    # In the model class the state's own derivative leaves nothing after the nominal
    # model and the command: Delta = 0, measured from x, not by construction.
    measured, residual, unit = _measured_residual(default_runs[Scenario.MATCHED])
    assert np.max(np.abs(measured)) <= unit
    assert np.max(np.abs(residual)) <= unit


def test_measured_residual_finds_the_hidden_plants(default_runs):
    # The same measurement on the hidden plant sees its residual (0.45 at t = 0),
    # so the zero above is not the estimator's blindness.
    measured, residual, unit = _measured_residual(default_runs[Scenario.HIDDEN])
    assert np.max(np.abs(measured)) > 0.4
    assert np.max(np.abs(measured - residual)) <= unit


def test_hidden_residual_is_actuator_lag_plus_disturbance(default_runs):
    run = default_runs[Scenario.HIDDEN]
    t = run.time
    # Problem 5: Delta = z - u_c + d, with u_c written out from the lesson's law.
    u_c = (-run.theta_hat[:, 0] * run.x - run.theta_hat[:, 1] * run.x**3
           + 0.3 * np.cos(0.5 * t) - 3.0 * (run.x - 0.6 * np.sin(0.5 * t)))
    expected = run.z - u_c + 0.08 * np.sin(4.0 * t)
    np.testing.assert_allclose(run.residual, expected, atol=1e-12)
    # At t = 0 the actuator rests while u_c(0) = 0.3 - 3 * 0.25 = -0.45.
    assert run.residual[0] == pytest.approx(0.45, abs=1e-12)


# -- the Lyapunov identity of Section 4 and how it breaks ----------------------------------------
def _cross_check_v(run):
    """V written out from its definition, independently of Trajectory.lyapunov."""
    cfg = run.config
    e = run.x - cfg.reference_amplitude * np.sin(cfg.reference_frequency * run.time)
    tilde = np.array(run.config.theta) - run.theta_hat
    return 0.5 * e**2 + 0.5 * tilde[:, 0] ** 2 / run.config.gamma1 \
        + 0.5 * tilde[:, 1] ** 2 / run.config.gamma2


def test_lyapunov_identity_matched(default_runs):
    run = default_runs[Scenario.MATCHED]
    v = run.lyapunov
    np.testing.assert_allclose(v, _cross_check_v(run), rtol=1e-12)
    assert np.all(np.diff(v) <= 1e-10), "V must be non-increasing along the matched loop"
    dissipated = simpson(3.0 * run.error**2, x=run.time)
    assert v[0] - v[-1] == pytest.approx(dissipated, rel=1e-6)


def test_lyapunov_identity_hidden_fails_by_residual_work(default_runs):
    run = default_runs[Scenario.HIDDEN]
    v = run.lyapunov
    e = run.error
    dissipated = simpson(3.0 * e**2, x=run.time)
    residual_work = simpson(e * run.residual, x=run.time)
    # Section 5: V' = -k e^2 + e Delta, so V(T) - V(0) = -int k e^2 + int e Delta.
    assert v[-1] - v[0] == pytest.approx(-dissipated + residual_work, abs=1e-7)
    # and the mismatch is far from negligible: the nominal identity is broken.
    assert abs((v[0] - v[-1]) - dissipated) > 1e3 * 1e-7


def test_lyapunov_identity_with_leakage():
    sigma = 0.2
    run = simulate(Configuration(leakage=sigma), "matched")
    g = np.array([4.0, 1.5])
    tilde = np.array(run.config.theta) - run.theta_hat
    # V' = -k e^2 + sigma sum(theta_tilde_i theta_hat_i / gamma_i), derived by hand.
    leak_term = sigma * np.sum(tilde * run.theta_hat / g, axis=1)
    v = run.lyapunov
    expected = -simpson(3.0 * run.error**2, x=run.time) + simpson(leak_term, x=run.time)
    assert v[-1] - v[0] == pytest.approx(expected, abs=1e-7)
    assert abs(simpson(leak_term, x=run.time)) > 1e-3


# -- divergence ---------------------------------------------------------------------------------
def _escape_config(**changes):
    # No adaptation, r = 0, theta2 = +1: x' = x^3 - 2.2 x, which escapes from x0 = 2.
    base = dict(theta2=1.0, gamma1=0.0, gamma2=0.0, reference_amplitude=0.0, x0=2.0,
                final_time=1.0)
    base.update(changes)
    return Configuration(**base)


def _escape_time(x0, a, limit):
    # w = 1/x^2 obeys w' = 2 a w - 2, so w(t) = 1/a + (w0 - 1/a) exp(2 a t).
    return math.log((1 / limit**2 - 1 / a) / (1 / x0**2 - 1 / a)) / (2 * a)


def test_divergence_is_reported_with_exact_time():
    run = simulate(_escape_config(), "matched")
    assert run.diverged and run.status == 1
    assert run.divergence_time == pytest.approx(_escape_time(2.0, 2.2, 25.0), abs=1e-8)
    finite = run.time <= run.divergence_time
    assert np.all(np.isfinite(run.x[finite])) and np.all(np.isnan(run.x[~finite]))
    w = 1 / 2.2 + (0.25 - 1 / 2.2) * np.exp(4.4 * run.time[finite])
    np.testing.assert_allclose(run.x[finite], 1 / np.sqrt(w), rtol=1e-7)
    assert math.isfinite(rms_tracking_error(run))


def test_batch_locates_divergence_within_one_step():
    limits = [10.0, 25.0]
    runs = simulate_batch([_escape_config(state_limit=L) for L in limits] + [Configuration(
        final_time=1.0)], "matched")
    for run, limit in zip(runs, limits):
        assert run.diverged
        assert abs(run.divergence_time - _escape_time(2.0, 2.2, limit)) < run.config.dt
    assert not runs[2].diverged and runs[2].divergence_time is None


# -- the batch API ---------------------------------------------------------------------------
def test_batch_matches_single_runs():
    taus = [0.02, 0.12, 0.4]
    configs = [Configuration(actuator_time_constant=tau, final_time=5.0) for tau in taus]
    batch = simulate_batch(configs, "hidden", chunk_size=2)
    for cfg, run in zip(configs, batch):
        single = simulate(cfg, "hidden")
        np.testing.assert_allclose(run.x, single.x, atol=1e-8)
        np.testing.assert_allclose(run.theta_hat, single.theta_hat, atol=1e-8)


def test_batch_reports_progress():
    calls = []
    simulate_batch([Configuration(final_time=0.5)] * 5, "matched", chunk_size=2,
                   progress=lambda done, total: calls.append((done, total)))
    assert calls == [(2, 5), (4, 5), (5, 5)]


@pytest.mark.parametrize(("configs", "message"), [
    ([], "`configs` is empty"),
    ([Configuration(), Configuration(dt=0.002)], "`dt` must be the same"),
    ([Configuration(), Configuration(method="RK45")], "`method` must be the same"),
])
def test_batch_rejects_bad_input(configs, message):
    with pytest.raises(ValueError, match=message):
        simulate_batch(configs, "matched")


def test_batch_rejects_bad_chunk_size():
    with pytest.raises(ValueError, match="`chunk_size` must be a positive integer"):
        simulate_batch([Configuration()], "matched", chunk_size=0)


def test_unknown_scenario_is_rejected():
    with pytest.raises(ValueError, match="unknown scenario `linear`; allowed: matched, hidden"):
        simulate(Configuration(), "linear")


# -- robust modifications -----------------------------------------------------------------------
def test_projection_keeps_estimates_in_box():
    bound = 0.3
    free = simulate(Configuration(), "hidden")
    assert np.nanmax(np.abs(free.theta_hat)) > bound  # the bound is active
    boxed = simulate(Configuration(projection_bound=bound), "hidden")
    assert np.nanmax(np.abs(boxed.theta_hat)) <= bound + 1e-6


def test_dead_zone_wider_than_error_stops_adaptation():
    run = simulate(Configuration(dead_zone=10.0), "matched")
    assert np.all(run.theta_hat == 0.0)


def test_leakage_alone_decays_estimates_exponentially():
    # With gamma = 0 the law is theta_hat' = -sigma theta_hat: theta_hat(t) = theta_hat0 e^-st.
    run = simulate(Configuration(gamma1=0.0, gamma2=0.0, leakage=0.5, theta1_hat0=0.8,
                                 theta2_hat0=-0.4, final_time=4.0), "matched")
    np.testing.assert_allclose(run.theta_hat[:, 0], 0.8 * np.exp(-0.5 * run.time), atol=1e-9)


def test_e_modification_matches_its_law():
    nu = 0.7
    run = simulate(Configuration(e_modification=nu, final_time=5.0), "hidden")
    # theta_hat' = Gamma phi e - nu |e| theta_hat, checked by finite differences.
    rate = np.gradient(run.theta_hat[:, 0], run.time)
    e = run.error
    expected = 4.0 * run.x * e - nu * np.abs(e) * run.theta_hat[:, 0]
    np.testing.assert_allclose(rate[5:-5], expected[5:-5], atol=1e-4)


# -- measurement noise ---------------------------------------------------------------------------
def test_noise_rms_is_its_amplitude():
    run = simulate(Configuration(noise_amplitude=0.02, final_time=200.0, dt=0.002), "matched")
    assert np.sqrt(np.mean(run.measurement_noise**2)) == pytest.approx(0.02, rel=0.03)


def test_zero_noise_changes_nothing():
    quiet = simulate(Configuration(final_time=5.0), "hidden")
    explicit = simulate(Configuration(final_time=5.0, noise_amplitude=0.0, noise_seed=7),
                        "hidden")
    np.testing.assert_array_equal(quiet.x, explicit.x)


def test_controller_acts_on_measured_state():
    from adaptive_audit.models import noise_components

    cfg = Configuration(noise_amplitude=0.05, noise_seed=3, final_time=2.0)
    run = simulate(cfg, "matched")
    frequencies, phases = noise_components(cfg.noise_bandwidth, cfg.noise_seed)
    # n(t) = A sqrt(2/M) sum sin(w t + p), summed here term by term.
    noise = sum(np.sin(w * run.time + p) for w, p in zip(frequencies, phases))
    noise = 0.05 * np.sqrt(2 / frequencies.size) * noise
    np.testing.assert_allclose(run.measurement_noise, noise, atol=1e-12)
    xm = run.x + noise
    r, rd = 0.6 * np.sin(0.5 * run.time), 0.3 * np.cos(0.5 * run.time)
    u = -run.theta_hat[:, 0] * xm - run.theta_hat[:, 1] * xm**3 + rd - 3.0 * (xm - r)
    np.testing.assert_allclose(run.commanded_input, u, atol=1e-12)
    # and the plant obeys x' = theta^T phi(x) + u_c with the true x: check by differences
    rate = np.gradient(run.x, run.time)
    np.testing.assert_allclose(rate[5:-5], (0.8 * run.x - 0.4 * run.x**3 + u)[5:-5], atol=2e-3)


def test_noise_seed_selects_the_noise():
    a, b, c = (simulate(Configuration(noise_amplitude=0.05, noise_seed=s, final_time=1.0),
                        "matched").measurement_noise for s in (1, 1, 2))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


# -- a plant term outside the basis --------------------------------------------------------------
def test_unmodeled_term_enters_the_plant_and_the_residual():
    cfg = Configuration(unmodeled_coefficient=0.5, unmodeled_term="x^2", final_time=3.0)
    run = simulate(cfg, "matched")
    np.testing.assert_allclose(run.residual, 0.5 * run.x**2, atol=1e-15)
    # x' = theta^T phi + u_c + 0.5 x^2, checked by central differences
    u = run.commanded_input
    rate = np.gradient(run.x, run.time)
    expected = 0.8 * run.x - 0.4 * run.x**3 + u + 0.5 * run.x**2
    np.testing.assert_allclose(rate[5:-5], expected[5:-5], atol=2e-4)
    assert not np.allclose(run.x, simulate(Configuration(final_time=3.0), "matched").x)


def test_unmodeled_term_must_be_a_known_function():
    with pytest.raises(ValueError, match="`unmodeled_term` must be one of 1, x"):
        Configuration(unmodeled_term="x^7")


# -- the fast core against the first implementation (issue #14) ------------------------------
#: The commit before the fast core: its simulate.py (one vectorised numpy right-hand side,
#: solve_ivp's t_eval) is the reference the scalar right-hand side, the batch right-hand side
#: and the sampling of recorded steps must reproduce.
REFERENCE_COMMIT = "eccafd4090b87226fc372305601dba0d849936fc"


@pytest.fixture(scope="module")
def first_implementation():
    """simulate.py, models.py and controllers.py of REFERENCE_COMMIT, loaded from git."""
    import pathlib
    import subprocess
    import sys
    import types

    root = pathlib.Path(__file__).resolve().parents[1]
    modules = {}
    for name in ("models", "controllers", "simulate"):
        shown = subprocess.run(["git", "-C", str(root), "show",
                                f"{REFERENCE_COMMIT}:src/adaptive_audit/{name}.py"],
                               capture_output=True, text=True)
        if shown.returncode != 0:
            if os.environ.get("CI"):
                pytest.fail(f"the reference commit is not in this clone: {shown.stderr}")
            pytest.skip(f"the reference commit is not in this clone: {shown.stderr.strip()}")
        source = shown.stdout
        for dependency in ("models", "controllers"):
            source = source.replace(f"from adaptive_audit.{dependency} import",
                                    f"from _first_{dependency} import")
        module = types.ModuleType(f"_first_{name}")
        sys.modules[module.__name__] = module
        exec(compile(source, f"{REFERENCE_COMMIT[:7]}:{name}.py", "exec"), module.__dict__)
        modules[name] = module
    # The basis table is the model, not the machinery under test: x^3 became two products
    # (numpy's x**3 is a SIMD pow whose last bit depends on the CPU), and the
    # reference evaluates today's table, so that what is compared bit for bit is the
    # integration and sampling.
    from adaptive_audit.models import BASIS_FUNCTIONS

    assert set(modules["models"].BASIS_FUNCTIONS) == set(BASIS_FUNCTIONS)
    modules["models"].BASIS_FUNCTIONS.update(BASIS_FUNCTIONS)
    yield modules["simulate"]
    for name in modules:
        sys.modules.pop(f"_first_{name}", None)


def _max_difference(ours, reference):
    """Largest |ours - reference| over x, z and theta_hat; NaN where the other is NaN."""
    largest = 0.0
    for name in ("x", "z", "theta_hat"):
        a, b = np.asarray(getattr(ours, name)), np.asarray(getattr(reference, name))
        assert a.shape == b.shape, name
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=name)
        finite = np.isfinite(b)
        largest = max(largest, float(np.max(np.abs(a[finite] - b[finite]), initial=0.0)))
    return largest


#: Each option of the right-hand side, on one plant or both; short horizons where the
#: default one adds nothing.
SINGLE_CASES = {
    "defaults": {},
    "basis sin(x), x|x|": dict(basis=("sin(x)", "x|x|")),
    "basis 1, tanh(x)": dict(basis=("1", "tanh(x)"), final_time=6.0),
    "basis x^2, cos(x)": dict(basis=("x^2", "cos(x)"), final_time=6.0),
    "leakage": dict(leakage=0.2),
    "e-modification": dict(e_modification=0.7),
    "projection": dict(projection_bound=0.3),
    "dead zone": dict(dead_zone=0.02),
    "all modifications": dict(leakage=0.05, e_modification=0.3, projection_bound=0.5,
                              dead_zone=0.01, final_time=8.0),
    "noise": dict(noise_amplitude=0.02, noise_seed=3),
    "unmodeled x^2": dict(unmodeled_coefficient=0.5, final_time=8.0),
    "unmodeled sin(x), disturbance": dict(unmodeled_coefficient=-0.3, unmodeled_term="sin(x)",
                                          disturbance_amplitude=0.05, final_time=8.0),
    "gains, tau, reference": dict(gamma1=10.0, gamma2=0.5, feedback_gain=8.0,
                                  actuator_time_constant=0.3, reference_amplitude=1.1,
                                  reference_frequency=1.3, x0=-0.4, theta1_hat0=0.2,
                                  final_time=8.0),
    "diverging": dict(theta2=1.0, gamma1=0.0, gamma2=0.0, reference_amplitude=0.0, x0=2.0,
                      final_time=1.0),
    "diverging with adaptation": dict(theta2=1.5, x0=2.4, gamma1=0.5, gamma2=0.02,
                                      final_time=2.0, state_limit=10.0),
    "RK45 (t_eval path)": dict(method="RK45", final_time=4.0),
    "Radau (t_eval path)": dict(method="Radau", final_time=2.0, rtol=1e-8, atol=1e-10),
}


@pytest.mark.parametrize("scenario", list(Scenario))
@pytest.mark.parametrize("case", list(SINGLE_CASES))
def test_single_run_equals_first_implementation(first_implementation, case, scenario):
    cfg = Configuration(**SINGLE_CASES[case])
    ours, reference = simulate(cfg, scenario), first_implementation.simulate(cfg, scenario)
    assert _max_difference(ours, reference) <= 1e-8
    assert ours.status == reference.status and ours.diverged == reference.diverged
    if reference.diverged:
        assert ours.divergence_time == pytest.approx(reference.divergence_time, abs=1e-10)
    np.testing.assert_array_equal(ours.time, reference.time)


def test_diverging_cases_do_diverge(first_implementation):
    # the two "diverging" cases above must exercise the terminal event on both plants
    for case in ("diverging", "diverging with adaptation"):
        for scenario in Scenario:
            run = first_implementation.simulate(Configuration(**SINGLE_CASES[case]), scenario)
            assert run.diverged and run.status == 1, (case, scenario)


@pytest.mark.parametrize(("members", "scenario"), [
    ([dict(actuator_time_constant=t, final_time=5.0) for t in (0.02, 0.12, 0.4)], "hidden"),
    ([dict(theta2=1.0, gamma1=0.0, gamma2=0.0, reference_amplitude=0.0, x0=2.0,
           final_time=1.0, state_limit=limit) for limit in (10.0, 25.0)]
     + [dict(final_time=1.0)], "matched"),
    ([dict(noise_amplitude=a, dead_zone=d, final_time=4.0)
      for a, d in ((0.0, 0.0), (0.02, 0.01), (0.05, 0.0))], "hidden"),
    ([dict(leakage=s, e_modification=nu, projection_bound=m, final_time=4.0)
      for s, nu, m in ((0.1, 0.0, None), (0.0, 0.5, 0.4), (0.0, 0.0, None))], "hidden"),
    ([dict(gamma1=g, feedback_gain=k, basis=("x", "sin(x)"), unmodeled_coefficient=c,
           final_time=5.0) for g, k, c in ((1.0, 2.0, 0.0), (4.0, 8.0, 0.3))], "matched"),
], ids=["tau", "diverging", "noise and dead zone", "modifications", "basis and gains"])
def test_batch_equals_first_implementation(first_implementation, members, scenario):
    configs = [Configuration(**m) for m in members]
    ours = simulate_batch(configs, scenario, chunk_size=2)
    reference = first_implementation.simulate_batch(configs, scenario, chunk_size=2)
    for a, b in zip(ours, reference, strict=True):
        assert _max_difference(a, b) <= 1e-8
        assert a.diverged == b.diverged
        if b.diverged:
            assert a.divergence_time == pytest.approx(b.divergence_time, abs=1e-8)


@pytest.mark.parametrize("scenario", list(Scenario))
def test_sampled_steps_equal_scipys_dense_output(scenario):
    # _dense_samples re-evaluates DOP853's interpolant for all steps at once; scipy's own
    # OdeSolution over the same steps is the reference (a scipy change would show here).
    import sys

    from scipy.integrate import solve_ivp

    core = sys.modules["adaptive_audit.simulate"]
    cfg = Configuration(final_time=6.0).resolved(scenario)
    hidden = scenario is Scenario.HIDDEN
    steps = []
    rate = core._scalar_rate(cfg, hidden)
    recorded = solve_ivp(rate, (0.0, cfg.final_time), [cfg.x0, 0.0, 0.0, 0.0],
                         method=core._SampledDOP853, steps=steps, rtol=cfg.rtol, atol=cfg.atol)
    dense = solve_ivp(rate, (0.0, cfg.final_time), [cfg.x0, 0.0, 0.0, 0.0], method="DOP853",
                      dense_output=True, rtol=cfg.rtol, atol=cfg.atol)
    np.testing.assert_array_equal(recorded.t, dense.t)
    grid = time_grid(cfg)
    (ours,) = core._dense_samples(steps, grid, cfg.final_time,
                                  core._stage_rate(core._LoopParameters([cfg]), hidden, False))
    np.testing.assert_allclose(ours, dense.sol(grid), rtol=0, atol=1e-13)


def test_scalar_and_batch_rates_agree_with_first_implementation(first_implementation):
    # at random states and times, for every option at once (the rates, not the runs)
    import sys

    core = sys.modules["adaptive_audit.simulate"]
    rng = np.random.default_rng(7)
    configs = [Configuration(basis=("x|x|", "sin(x)"), leakage=0.1, e_modification=0.4,
                             dead_zone=0.05, projection_bound=0.6, noise_amplitude=0.03,
                             unmodeled_coefficient=0.2, gamma1=g).resolved("hidden")
               for g in (1.0, 3.0, 5.0)]
    y = rng.uniform(-0.8, 0.8, 12)
    y[6] = 0.6  # an estimate on the projection box's face
    for hidden in (False, True):
        t = float(rng.uniform(0.0, 20.0))
        expected = first_implementation._closed_loop_rate(
            t, y, first_implementation._LoopParameters(configs), hidden, False)
        stacked = core._closed_loop_rate(t, y, core._LoopParameters(configs), hidden, False)
        np.testing.assert_allclose(stacked, expected, rtol=1e-13, atol=1e-15)
        for member, cfg in enumerate(configs):
            single = core._scalar_rate(cfg, hidden)(t, y.reshape(4, 3)[:, member].copy())
            np.testing.assert_allclose(single, expected.reshape(4, 3)[:, member],
                                       rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("name", ["1", "x", "x^2", "x^3", "x|x|", "sin(x)", "cos(x)", "tanh(x)"])
def test_scalar_basis_is_numpys_bit_for_bit(name):
    # the scalar right-hand side must reproduce the array one exactly, or a run's last
    # digits (which the notebooks print) change; every name of the basis table is covered
    import sys

    from adaptive_audit.models import BASIS_FUNCTIONS, regressor

    core = sys.modules["adaptive_audit.simulate"]
    assert set(core._SCALAR_BASIS) == set(BASIS_FUNCTIONS)
    values = np.random.default_rng(3).uniform(-3.0, 3.0, 4000)
    expected = regressor((name,), values)[0] * np.ones_like(values)
    scalar = np.array([core._SCALAR_BASIS[name](float(v)) for v in values])
    np.testing.assert_array_equal(scalar, expected)


@pytest.mark.parametrize("scenario", list(Scenario))
def test_default_runs_equal_first_implementation_bit_for_bit(first_implementation, scenario):
    # the lesson notebooks print full-precision floats of these runs (nbval compares them)
    ours = simulate(Configuration(), scenario)
    reference = first_implementation.simulate(Configuration(), scenario)
    for name in ("x", "z", "theta_hat"):
        np.testing.assert_array_equal(getattr(ours, name), getattr(reference, name))


def test_wide_batch_equals_first_implementation_bit_for_bit(first_implementation):
    # more than _GATHER_LIMIT state components: the samples are evaluated step by step
    import sys

    core = sys.modules["adaptive_audit.simulate"]
    configs = [Configuration(actuator_time_constant=t, leakage=s, final_time=3.0)
               for t, s in ((0.02, 0.0), (0.05, 0.1), (0.1, 0.0), (0.2, 0.0), (0.3, 0.2),
                            (0.5, 0.0))]
    assert 4 * len(configs) > core._GATHER_LIMIT
    ours = simulate_batch(configs, "hidden")
    reference = first_implementation.simulate_batch(configs, "hidden")
    for a, b in zip(ours, reference, strict=True):
        for name in ("x", "z", "theta_hat"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize(("label", "config"), [
    ("noisy, modified law", Configuration(noise_amplitude=0.02, noise_seed=4, leakage=0.1,
                                          e_modification=0.3, projection_bound=2.0,
                                          final_time=4.0)),
    ("escapes at t = 0.197 s", Configuration(x0=3.0, theta2=1.0, state_limit=10.0,
                                             final_time=2.0)),
])
@pytest.mark.parametrize("scenario", ["matched", "hidden"])
def test_one_member_batch_equals_first_implementation_bit_for_bit(first_implementation,
                                                                   label, config, scenario):
    # a batch of one runs on the plain-float right-hand side (with the batch's freeze)
    (ours,) = simulate_batch([config], scenario)
    (reference,) = first_implementation.simulate_batch([config], scenario)
    assert ours.diverged == reference.diverged
    if scenario == "hidden":
        assert ours.diverged == label.startswith("escapes")
    assert ours.divergence_time == reference.divergence_time
    for name in ("x", "z", "theta_hat"):
        np.testing.assert_array_equal(getattr(ours, name), getattr(reference, name))
