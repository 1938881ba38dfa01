"""The answers the hidden checks compare with, computed from a variant's parameters.

By the lesson's formulas (Problem 1's certainty-equivalence control and gradient laws,
Section 4; Problem 3's virtual control, Section 6; Problem 4's multiplier, Section 7;
Problem 5's mismatch, Section 11; Problem 7's excitation matrix) or by the library's
experiments (the naive design's escape, the hidden actuator's mismatch, the RBF loop,
the audit of Problem 9's plant), never typed in.  Instructor material: the students'
package holds none of it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from adaptive_audit.exercises.public.reading import symbols
from adaptive_audit.exercises.spec import Params

__all__ = ["p1_control", "p1_law", "p2_radius", "p3_alpha", "p3_escape", "p4_xi",
           "p4_multiplier", "p5_mismatch", "mismatch_sup", "p6_escape", "rbf_run",
           "excitation_matrix", "p9_audit"]


# -- Problem 1 (Section 4) ------------------------------------------------------------------


def p1_control(_: Params) -> Any:
    x, r, r_dot, k, t1h, t2h = symbols("x r r_dot k theta1_hat theta2_hat")
    return r_dot - k * (x - r) - t1h * x - t2h * x**3


def p1_law(index: int) -> Callable[[Params], Any]:
    def expected(_: Params) -> Any:
        x, r, gamma = symbols(f"x r gamma{index}")
        return gamma * x ** (1 if index == 1 else 3) * (x - r)
    return expected


# -- Problem 2 (Section 5) ------------------------------------------------------------------


def p2_radius(values: Params) -> float:
    from adaptive_audit.metrics import ultimate_bound_radius

    return ultimate_bound_radius(values["delta_bar"], values["k"], values["epsilon"])


# -- Problem 3 (Sections 6 and 18) ----------------------------------------------------------


def p3_alpha() -> Any:
    x1, r, r_dot, theta_hat, c1 = symbols("x1 r r_dot theta_hat c1")
    return r_dot - c1 * (x1 - r) - theta_hat * x1**2


def p3_escape(values: Params) -> float:
    """The naive design's escape time at ``values["theta"]`` and ``values["x1_0"]``."""
    return _escape(values["theta"], values["x1_0"])


@functools.lru_cache(maxsize=64, typed=True)
def _escape(theta: float, x1_0: float) -> float:
    from adaptive_audit.plants.backstepping import simulate_strict_feedback

    run = simulate_strict_feedback("naive", theta=theta, x0=(x1_0, 0.0))
    return math.inf if run.divergence_time is None else float(run.divergence_time)


# -- Problem 4 (Section 7) ------------------------------------------------------------------


def p4_xi(values: Params) -> float:
    from adaptive_audit.plants.nonlinear_parameterization import mean_value_point

    return mean_value_point("exp", values["x"], values["theta"], values["theta_hat"])


def p4_multiplier() -> Any:
    import sympy

    x, xi = symbols("x xi")
    return x * sympy.exp(xi * x)


# -- Problem 5 (Section 11) -----------------------------------------------------------------


def p5_mismatch() -> Any:
    z, u_c = symbols("z u_c")
    return z - u_c


@functools.lru_cache(maxsize=64, typed=True)
def mismatch_sup(tau: float) -> float:
    """``sup |z - u_c|`` over the last 5 s of the hidden plant without disturbance
    (cached by ``tau``: a warm judge runs each fixed hidden ``tau`` once per process)."""
    from adaptive_audit import Configuration, residual_bound, simulate

    run = simulate(Configuration(actuator_time_constant=float(tau), disturbance_amplitude=0.0),
                   "hidden")
    return residual_bound(run, 5.0)


# -- Problem 6 (Section 9) ------------------------------------------------------------------


@functools.lru_cache(maxsize=32)
def rbf_run(reference_amplitude: float, governor_radius: float | None) -> Any:
    """The RBF loop of notebook 07 (cached: the checks ask twice)."""
    from adaptive_audit.exercises.catalog import rbf_unknown_function
    from adaptive_audit.plants.approximation import GaussianNetwork, simulate_rbf_control

    network = GaussianNetwork.on_domain((-2.0, 2.0), 15)
    return simulate_rbf_control(rbf_unknown_function, network,
                                reference_amplitude=reference_amplitude,
                                governor_radius=governor_radius)


def p6_escape(values: Params) -> float:
    run = rbf_run(values["reference_amplitude"], None)
    return math.inf if run.divergence_time is None else float(run.divergence_time)


# -- Problem 7 (Section 4) ------------------------------------------------------------------


def excitation_matrix(amplitude: float) -> np.ndarray:
    """``mean over a period of phi phi^T`` for ``phi = [x, x^3]``, ``x = A sin t``.

    With ``mean sin^2 = 1/2``, ``mean sin^4 = 3/8`` and ``mean sin^6 = 5/16``.
    """
    a = float(amplitude)
    return np.array([[a**2 / 2, 3 * a**4 / 8], [3 * a**4 / 8, 5 * a**6 / 16]])


# -- Problem 9 (Section 10) -----------------------------------------------------------------


@functools.lru_cache(maxsize=32)
def p9_audit(theta1: float, theta2: float, tau: float, scenario: str) -> Any:
    """The library's audit of Problem 9's plant (cached: the checks ask several times)."""
    from adaptive_audit import Configuration, audit_plant

    config = Configuration(basis=("sin(x)", "x|x|"), theta1=theta1, theta2=theta2,
                           actuator_time_constant=tau, disturbance_amplitude=0.0)
    return audit_plant(config, scenario)
