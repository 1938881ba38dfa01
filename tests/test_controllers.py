"""The control law and the adaptive law with its modifications, by hand values."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from adaptive_audit.controllers import adaptation_rate, commanded_input, dead_zone_error
from adaptive_audit.models import BASIS_FUNCTIONS, regressor


def _rate(theta_hat, phi, e, gammas=(4.0, 1.5), leakage=0.0, nu=0.0, dz=0.0,
          bound=math.inf):
    return adaptation_rate(tuple(np.float64(v) for v in theta_hat),
                           [np.float64(v) for v in phi], np.float64(e), gammas,
                           leakage, nu, dz, bound)


def test_commanded_input_by_hand():
    # u = -a x - b x^3 + r' - k e with x = 0.5, a = 0.2, b = -1, r' = 0.1, e = 0.3, k = 3.
    u = commanded_input((0.2, -1.0), [0.5, 0.125], 0.3, 0.1, 3.0)
    assert u == pytest.approx(-0.1 + 0.125 + 0.1 - 0.9)


def test_gradient_law_by_hand():
    a, b = _rate((0.0, 0.0), (0.5, 0.125), 0.2)
    assert (a, b) == (pytest.approx(4.0 * 0.5 * 0.2), pytest.approx(1.5 * 0.125 * 0.2))


def test_leakage_and_e_modification_by_hand():
    a, _ = _rate((1.0, 0.0), (0.5, 0.125), -0.2, leakage=0.1, nu=0.5)
    assert a == pytest.approx(4.0 * 0.5 * -0.2 - 0.1 * 1.0 - 0.5 * 0.2 * 1.0)


def test_dead_zone():
    np.testing.assert_allclose(dead_zone_error(np.array([-0.3, -0.05, 0.0, 0.05, 0.3]), 0.1),
                               [-0.2, 0.0, 0.0, 0.0, 0.2])
    assert _rate((0.0, 0.0), (0.5, 0.125), 0.05, dz=0.1) == (0.0, 0.0)


def test_projection_stops_outward_motion_only():
    outward, _ = _rate((2.0, 0.0), (1.0, 0.0), 1.0, bound=2.0)
    inward, _ = _rate((2.0, 0.0), (1.0, 0.0), -1.0, bound=2.0)
    assert outward == 0.0 and inward == pytest.approx(-4.0)


#: Each basis name, as the lesson writes it, by hand (not from the library's table).
BY_HAND = {"1": lambda v: 1.0, "x": lambda v: v, "x^2": lambda v: v * v,
           "x^3": lambda v: v * v * v, "x|x|": lambda v: v * abs(v), "sin(x)": math.sin,
           "cos(x)": math.cos, "tanh(x)": math.tanh}


@pytest.mark.parametrize("name", list(BASIS_FUNCTIONS))
def test_basis_functions_agree_numerically_and_symbolically(name):
    x = sp.Symbol("x", real=True)
    expression = regressor((name,), x, module=sp)[0]
    values = np.array([-1.7, -0.2, 0.0, 0.9, 2.5])
    numeric = regressor((name,), values)[0]
    symbolic = [float(expression.subs(x, v)) for v in values]
    by_hand = [BY_HAND[name](float(v)) for v in values]
    np.testing.assert_allclose(numeric, by_hand, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(symbolic, by_hand, rtol=1e-14, atol=1e-15)


def test_fit_in_basis_by_hand():
    from adaptive_audit.models import fit_in_basis

    inside = fit_in_basis(lambda x: 0.8 * x - 0.4 * x**3, ("x", "x^3"), (-1.0, 1.0))
    np.testing.assert_allclose(inside.coefficients, [0.8, -0.4], atol=1e-12)
    assert inside.sup_residual < 1e-12
    # x^2 is even and the basis odd: on a symmetric grid the best fit is zero, so the
    # whole term, up to max x^2 = 1, is residual.
    outside = fit_in_basis(lambda x: x**2, ("x", "x^3"), (-1.0, 1.0))
    np.testing.assert_allclose(outside.coefficients, [0.0, 0.0], atol=1e-12)
    assert outside.sup_residual == pytest.approx(1.0)
    # mean of x^4 is 1/5, up to the grid end points weighing 1/(2N) each
    assert outside.rms_residual == pytest.approx(np.sqrt(1 / 5), rel=5e-3)
    with pytest.raises(ValueError, match="`domain` must be"):
        fit_in_basis(np.sin, ("x",), (1.0, -1.0))
