"""The small models' integration helper (plants/integration.py) against closed forms.

Each expected value is a hand solution of a linear ODE; errors are in units of the
configured tolerances (tests/tolerance_units.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptive_audit.plants.integration import ATOL, RTOL, SOLVERS, integrate_on_grid
from tolerance_units import ALLOWED_UNITS, error_in_tolerance_units

# every contract test runs with both solvers: solve_ivp's RK45 and odeint's LSODA
solvers = pytest.mark.parametrize("solver", SOLVERS)

#: Global error allowed, in tolerance units.  LSODA controls each step's local error
#: as RK45 does, but on the growing e^t of the switch test its global error reaches
#: 6.9 units over 3 s (more, smaller contributions of a multistep method add up).
UNITS = {"RK45": ALLOWED_UNITS, "LSODA": 2 * ALLOWED_UNITS}


@solvers
def test_grid_and_solution_of_a_decay(solver):
    # x' = -x from 1: x = exp(-t) on linspace(0, 2, round(2/0.01) + 1)
    run = integrate_on_grid(lambda t, y: [-y[0]], [1.0], 2.0, 0.01, solver=solver)
    assert run.time.size == 201 and run.time[0] == 0.0 and run.time[-1] == 2.0
    assert not run.diverged and run.divergence_time is None and run.completed
    units = error_in_tolerance_units(run.values[0], np.exp(-run.time), RTOL, ATOL)
    assert units.max() < UNITS[solver]


@solvers
def test_escape_stops_the_run_and_fills_nan(solver):
    # x' = x from 1 reaches 10 at ln 10 = 2.3026 s; every later sample is NaN
    run = integrate_on_grid(lambda t, y: [y[0], 0.0], [1.0, 3.0], 4.0, 0.001,
                            limit=(0, 10.0), solver=solver)
    assert run.diverged and run.divergence_time == pytest.approx(math.log(10.0), rel=1e-9)
    after = run.time > math.log(10.0)
    assert np.isnan(run.values[:, after]).all() and np.isfinite(run.values[:, ~after]).all()
    assert (run.values[1, ~after] == 3.0).all()


@solvers
def test_a_switch_restarts_from_the_state_reached(solver):
    # x' = x on [0, 1.0005] (the switch between two grid points), then x' = -2x:
    # x = e^t before, e^s exp(-2 (t - s)) after
    switch = 1.0005
    rates = [lambda t, y: [y[0]], lambda t, y: [-2.0 * y[0]]]
    run = integrate_on_grid(rates, [1.0], 3.0, 0.001, switches=(switch,), solver=solver)
    t = run.time
    exact = np.where(t <= switch, np.exp(t), math.exp(switch) * np.exp(-2.0 * (t - switch)))
    units = error_in_tolerance_units(run.values[0], exact, RTOL, ATOL)
    assert units.max() < UNITS[solver]
    # a single right-hand side with the same switch gives the unswitched solution
    plain = integrate_on_grid(lambda t, y: [y[0]], [1.0], 3.0, 0.001, switches=(switch,),
                              solver=solver)
    units = error_in_tolerance_units(plain.values[0], np.exp(t), RTOL, ATOL)
    assert units.max() < UNITS[solver]


@solvers
def test_an_escape_before_the_switch_ends_the_run(solver):
    rates = [lambda t, y: [y[0]], lambda t, y: [-y[0]]]
    run = integrate_on_grid(rates, [1.0], 3.0, 0.001, limit=(0, 2.0), switches=(1.0,),
                            solver=solver)
    assert run.diverged and run.divergence_time == pytest.approx(math.log(2.0), rel=1e-9)
    assert np.isnan(run.values[0, run.time > math.log(2.0)]).all()


@pytest.mark.parametrize(("switches", "rates", "message"), [
    ((2.0,), 2, r"`switches` must increase inside \(0, final_time\)"),
    ((0.5, 0.5), 3, r"`switches` must increase"),
    ((0.5,), 3, r"`rate` needs one right-hand side per segment: 2 for 1 switches; got 3"),
])
def test_bad_switches_are_value_errors(switches, rates, message):
    with pytest.raises(ValueError, match=message):
        integrate_on_grid([lambda t, y: [0.0]] * rates, [1.0], 1.0, 0.1, switches=switches)


def test_an_unknown_solver_is_a_value_error():
    with pytest.raises(ValueError, match=r"`solver` must be one of RK45, LSODA; got 'rk4'"):
        integrate_on_grid(lambda t, y: [0.0], [1.0], 1.0, 0.1, solver="rk4")


@solvers
def test_a_solution_that_blows_up_stops_with_the_solvers_message(solver):
    # x' = x^2 from 1 is 1/(1 - t): no solver passes t = 1, so the samples from 1 on
    # are NaN, those before are 1/(1 - t), and the run says it did not complete
    with np.errstate(over="ignore"):
        run = integrate_on_grid(lambda t, y: [y[0] ** 2], [1.0], 2.0, 0.25, solver=solver)
    assert not run.completed and not run.diverged and run.message
    before = run.time < 1.0
    assert np.isnan(run.values[0, ~before]).all()
    units = error_in_tolerance_units(run.values[0, before], 1.0 / (1.0 - run.time[before]),
                                     RTOL, ATOL)
    assert units.max() < 1e3  # near a pole the global error grows: a loose, finite bound


def test_lsoda_finds_a_peak_that_passes_the_bound_between_samples():
    # x = 1.5 sin(2 pi t) with samples every 0.06 s (16 a period) and bound 1.498: the
    # peak at t = 0.25 passes the bound between the samples at 0.24 and 0.30 (both below
    # it); the exact crossing is where sin(2 pi t) = 1.498/1.5
    def rate(t, y):
        return [1.5 * 2 * math.pi * math.cos(2 * math.pi * t)]

    grid_step = 0.06
    samples = 1.5 * np.sin(2 * math.pi * np.arange(0.0, 1.0, grid_step))
    assert np.abs(samples).max() < 1.498  # no sample is beyond it (the nearest: 1.4970)
    run = integrate_on_grid(rate, [0.0], 1.02, grid_step, limit=(0, 1.498), solver="LSODA")
    exact = math.asin(1.498 / 1.5) / (2 * math.pi)
    assert run.diverged and run.divergence_time == pytest.approx(exact, abs=1e-8)
    assert np.isnan(run.values[0, run.time > exact]).all()


def test_lsoda_ends_a_run_whose_state_goes_nan():
    run = integrate_on_grid(lambda t, y: [math.nan if t > 0.5 else -y[0]], [1.0], 1.0, 0.1,
                            solver="LSODA")
    assert not run.completed and "not finite" in run.message
    assert np.isnan(run.values[0, run.time >= 0.5 + 1e-9]).all()
    units = error_in_tolerance_units(run.values[0, :5], np.exp(-run.time[:5]), RTOL, ATOL)
    assert units.max() < UNITS["LSODA"]


def test_lsoda_integrates_a_start_beyond_the_bound():
    # from 30 with bound 2: x' = -x decays (no crossing from below, nothing frozen)
    run = integrate_on_grid(lambda t, y: [-y[0]], [30.0], 1.0, 0.25, limit=(0, 2.0),
                            solver="LSODA")
    assert not run.diverged
    units = error_in_tolerance_units(run.values[0], 30.0 * np.exp(-run.time), RTOL, ATOL)
    assert units.max() < UNITS["LSODA"]
