"""Section 9: the Gaussian RBF adaptive controller on a compact set."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_audit.plants.approximation import GaussianNetwork, best_weights, simulate_rbf_control


def plant(x):
    return np.sin(2 * x) + 0.25 * x**3


@pytest.fixture(scope="module")
def network():
    return GaussianNetwork.on_domain((-2.0, 2.0), 15)


def test_features(network):
    sigma = network.features(np.array(network.centers[3]))
    assert sigma[3] == 1.0
    # one spacing away the Gaussian of width = spacing is exp(-1/2)
    assert sigma[4] == pytest.approx(np.exp(-0.5))
    assert network.features(np.zeros((4, 2))).shape == (4, 2, 15)


def test_best_weights_recover_a_function_in_the_span(network):
    truth = np.zeros(15)
    truth[[3, 7]] = [2.0, -1.0]
    weights, eps_bar = best_weights(network, lambda x: network.features(x) @ truth)
    np.testing.assert_allclose(weights, truth, atol=1e-8)
    assert eps_bar < 1e-9


def test_more_centres_approximate_better():
    errors = [best_weights(GaussianNetwork.on_domain((-2.0, 2.0), n), plant)[1]
              for n in (8, 15, 30)]
    assert errors[0] > errors[1] > errors[2]


def test_inside_the_domain_the_error_ends_within_the_residual_bound(network):
    _, eps_bar = best_weights(network, plant)
    run = simulate_rbf_control(plant, network, reference_amplitude=1.5)
    assert run.inside.all() and not run.diverged
    assert np.max(np.abs(run.error[run.time > 30])) < eps_bar / 3.0  # rho = eps_bar / k


def test_leaving_the_domain_loses_the_compensation(network):
    # Outside [-2, 2] the Gaussians are nearly zero, leaving x' ~ sin 2x + x^3/4 - 3e + r',
    # whose cubic term outgrows the feedback once x passes about 3.5.
    run = simulate_rbf_control(plant, network, reference_amplitude=3.0)
    assert run.diverged and run.divergence_time < 5.0
    assert not run.inside[np.isfinite(run.x)].all()


def test_reference_governor_keeps_the_state_inside(network):
    run = simulate_rbf_control(plant, network, reference_amplitude=3.0, governor_radius=1.8)
    assert not run.diverged and run.inside.all()
    assert np.max(np.abs(run.reference)) < 1.8


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"domain": (1.0, -1.0)}, "`domain` must be"), ({"count": 1}, "`count` must be"),
])
def test_network_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        GaussianNetwork.on_domain(**kwargs)
