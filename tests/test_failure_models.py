"""Section 6: unknown input direction (Nussbaum) and unstable zero dynamics."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from adaptive_audit.plants.failure_models import (
    nussbaum_gain,
    simulate_input_direction,
    simulate_zero_dynamics,
)
from adaptive_audit.plants.rohrs import simulate_rohrs


def test_nussbaum_function_swings_both_ways():
    # int_0^z N = z^2 sin z + 2 z cos z - 2 sin z, so the running mean is about +z at
    # z = (2m + 1/2) pi and -z at (2m + 3/2) pi: unbounded both ways (Nussbaum's property).
    for m in (1, 3, 10):
        up, down = (2 * m + 0.5) * np.pi, (2 * m + 1.5) * np.pi
        assert quad(nussbaum_gain, 0, up, limit=200)[0] / up == pytest.approx(up - 2 / up)
        assert quad(nussbaum_gain, 0, down, limit=200)[0] / down == pytest.approx(
            -down + 2 / down)


@pytest.mark.parametrize(("b", "b_after"), [(2.0, None), (-2.0, None), (2.0, -2.0)])
def test_nussbaum_stabilizes_either_sign(b, b_after):
    run = simulate_input_direction("nussbaum", b=b, b_after=b_after)
    assert not run.diverged and abs(run.x[-1]) < 1e-6
    # V identity: x^2/2 - x0^2/2 = a zeta + b int_0^zeta N, for a constant b.
    if b_after is None:
        lhs = run.x[-1] ** 2 / 2 - 0.5
        rhs = 1.0 * run.zeta[-1] + b * quad(nussbaum_gain, 0, run.zeta[-1])[0]
        assert lhs == pytest.approx(rhs, abs=1e-6)


def test_fixed_sign_fails_when_the_sign_is_wrong():
    # x' = (a - b k) x = (1 + 6) x from x0 = 1 reaches 50 at ln(50) / 7.
    run = simulate_input_direction("fixed sign", b=-2.0)
    assert run.diverged and run.divergence_time == pytest.approx(np.log(50) / 7, abs=1e-6)
    assert not simulate_input_direction("fixed sign", b=2.0).diverged


def test_zero_input_gain_is_refused():
    with pytest.raises(ValueError, match="must not be zero"):
        simulate_input_direction(b=0.0)


def test_output_tracks_while_the_internal_state_diverges():
    run = simulate_zero_dynamics(0.5)
    finite = np.isfinite(run.y)
    assert np.max(np.abs((run.y - run.reference)[finite])) < 1e-9  # y(0) = r(0) = 0
    assert run.diverged  # eta reached 1000


@pytest.mark.parametrize(("lam", "beta"), [(-0.5, 0.0), (0.5, 1.5)])
def test_stable_zero_dynamics_keep_eta_bounded(lam, beta):
    run = simulate_zero_dynamics(lam, beta=beta)
    assert not run.diverged and np.max(np.abs(run.eta)) < 1.0
    # w - r = (w(0) - r(0)) exp(-k t), w(0) = beta eta(0)
    late = run.time > 10
    assert np.max(np.abs((run.regulated - run.reference)[late])) < 1e-9


def test_rohrs_leakage_removes_the_instability():
    assert simulate_rohrs(leakage=0.0).diverged
    assert not simulate_rohrs(leakage=0.5).diverged
