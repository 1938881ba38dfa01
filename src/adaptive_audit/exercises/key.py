"""The answer key of the public checks: expected values, inputs and property tests.

:mod:`~adaptive_audit.exercises.catalog` declares what each check judges; this module
says how, as functions of the problem's parameters (with the library's own functions
where the answer is an experiment's outcome).  :func:`adaptive_audit.exercises.problems`
joins the two.  The grader's sandbox leaves this module and
:mod:`~adaptive_audit.exercises.hidden` out of the package a submission's kernel sees,
so no expected value can be computed there; a student's own install has it, for the
``check()`` cells of the exercise notebooks.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from adaptive_audit.exercises.catalog import rbf_unknown_function
from adaptive_audit.exercises.spec import Params, parse_srepr

__all__ = ["PUBLIC_KEY", "excitation_matrix", "lyapunov_rate", "parse_expression",
           "mismatch_sup", "p9_audit"]


def parse_expression(data: dict[str, Any]) -> Any:
    """The sympy expression of an extracted answer (a number becomes a constant)."""
    import sympy

    if data.get("type") == "number":
        return sympy.Float(data["value"])
    if data.get("type") != "expression":
        raise ValueError(f"expected a sympy expression, got {data.get('type')}")
    expression = parse_srepr(data["value"])
    return expression.xreplace({s: sympy.Symbol(s.name) for s in expression.free_symbols})


def _symbols(names: str) -> Any:
    import sympy

    return sympy.symbols(names)


# -- Problem 1: exact cancellation (Section 4) ----------------------------------------------


def _p1_control(_: Params) -> Any:
    x, r, r_dot, k, t1h, t2h = _symbols("x r r_dot k theta1_hat theta2_hat")
    return r_dot - k * (x - r) - t1h * x - t2h * x**3


def _p1_law(index: int) -> Callable[[Params], Any]:
    def expected(_: Params) -> Any:
        x, r, gamma = _symbols(f"x r gamma{index}")
        return gamma * x ** (1 if index == 1 else 3) * (x - r)
    return expected


def lyapunov_rate(u: Any, law1: Any, law2: Any) -> Any:
    """``V'`` of Problem 1 for a control ``u`` and adaptation laws, simplified.

    ``V = e^2/2 + theta_tilde_1^2/(2 gamma1) + theta_tilde_2^2/(2 gamma2)`` along
    ``x' = theta1 x + theta2 x^3 + u`` with ``e = x - r``.
    """
    import sympy

    x, r, r_dot, t1, t2, t1h, t2h, g1, g2 = _symbols(
        "x r r_dot theta1 theta2 theta1_hat theta2_hat gamma1 gamma2")
    e = x - r
    e_dot = t1 * x + t2 * x**3 + u - r_dot
    return sympy.simplify(sympy.expand(e * e_dot - (t1 - t1h) * law1 / g1
                                       - (t2 - t2h) * law2 / g2))


# -- Problem 2: the ultimate bound (Section 5) -----------------------------------------------


def p2_radius(values: Params) -> float:
    from adaptive_audit.metrics import ultimate_bound_radius

    return ultimate_bound_radius(values["delta_bar"], values["k"], values["epsilon"])


# -- Problem 3: unmatched uncertainty -------------------------------------------------------


def p3_escape(values: Params) -> float:
    from adaptive_audit.backstepping import simulate_strict_feedback

    run = simulate_strict_feedback("naive", theta=values["theta"], x0=(values["x1_0"], 0.0))
    return math.inf if run.divergence_time is None else float(run.divergence_time)


def _alpha() -> Any:
    x1, r, r_dot, theta_hat, c1 = _symbols("x1 r r_dot theta_hat c1")
    return r_dot - c1 * (x1 - r) - theta_hat * x1**2


def _within_run(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    value = datas["naive_escape_time"].get("value")
    if datas["naive_escape_time"].get("type") != "number" or isinstance(value, str):
        return False, "expected a finite number of seconds"
    return 0.0 < value <= 20.0, f"{value:.4g} s must lie in (0, 20] s"


# -- Problem 4: nonlinear parameterization (Section 7) ---------------------------------------


def p4_xi(values: Params) -> float:
    from adaptive_audit.nonlinear_parameterization import mean_value_point

    return mean_value_point("exp", values["x"], values["theta"], values["theta_hat"])


def _xi_multiplier() -> Any:
    import sympy

    x, xi = _symbols("x xi")
    return x * sympy.exp(xi * x)


def _p4_between(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    xi = datas["xi_value"].get("value")
    low, high = sorted((values["theta_hat"], values["theta"]))
    if datas["xi_value"].get("type") != "number" or isinstance(xi, str):
        return False, f"expected a finite number, got {datas['xi_value'].get('type')}"
    return low < xi < high, f"xi = {xi:.6g} must lie strictly between {low:g} and {high:g}"


# -- Problem 5: the hidden actuator (Section 11) ---------------------------------------------


def _mismatch() -> Any:
    z, u_c = _symbols("z u_c")
    return z - u_c


def mismatch_sup(tau: float) -> float:
    """``sup |z - u_c|`` over the last 5 s of the hidden plant without disturbance."""
    from adaptive_audit import Configuration, residual_bound, simulate

    run = simulate(Configuration(actuator_time_constant=float(tau), disturbance_amplitude=0.0),
                   "hidden")
    return residual_bound(run, 5.0)


# -- Problem 6 and Section 9: the approximator ------------------------------------------------


@functools.lru_cache(maxsize=32)
def rbf_run(reference_amplitude: float, governor_radius: float | None) -> Any:
    """The RBF loop of notebook 07 (cached: the checks ask twice)."""
    from adaptive_audit.approximation import GaussianNetwork, simulate_rbf_control

    network = GaussianNetwork.on_domain((-2.0, 2.0), 15)
    return simulate_rbf_control(rbf_unknown_function, network,
                                reference_amplitude=reference_amplitude,
                                governor_radius=governor_radius)


def _p6_escape(values: Params) -> float:
    run = rbf_run(values["reference_amplitude"], None)
    return math.inf if run.divergence_time is None else float(run.divergence_time)


# -- Problem 7: persistent excitation ---------------------------------------------------------


def excitation_matrix(amplitude: float) -> np.ndarray:
    """``mean over a period of phi phi^T`` for ``phi = [x, x^3]``, ``x = A sin t``.

    With ``mean sin^2 = 1/2``, ``mean sin^4 = 3/8`` and ``mean sin^6 = 5/16``.
    """
    a = float(amplitude)
    return np.array([[a**2 / 2, 3 * a**4 / 8], [3 * a**4 / 8, 5 * a**6 / 16]])


# -- Problem 9: an audit of a new plant ------------------------------------------------------


@functools.lru_cache(maxsize=32)
def p9_audit(theta1: float, theta2: float, tau: float, scenario: str) -> Any:
    """The library's audit of Problem 9's plant (cached: the checks ask twice)."""
    from adaptive_audit import Configuration, audit_plant

    config = Configuration(basis=("sin(x)", "x|x|"), theta1=theta1, theta2=theta2,
                           actuator_time_constant=tau, disturbance_amplitude=0.0)
    return audit_plant(config, scenario)


#: Problem number to check id to the check's judging functions (``expected``,
#: ``inputs``, ``accept``), as :class:`~adaptive_audit.exercises.spec.Check` takes them.
PUBLIC_KEY: dict[int, dict[str, dict[str, Callable[..., Any]]]] = {
    1: {"control": {"expected": _p1_control},
        "law1": {"expected": _p1_law(1)},
        "law2": {"expected": _p1_law(2)}},
    2: {"rho": {"expected": p2_radius},
        "best_epsilon": {"expected": lambda v: v["k"]},
        "radius_public": {"expected": lambda v: [p2_radius(v)],
                          "inputs": lambda v: [(v["delta_bar"], v["k"], v["epsilon"])]}},
    3: {"method": {"expected": lambda v: ("backstepping", "adaptive backstepping")},
        "alpha": {"expected": lambda v: _alpha()},
        "escape_range": {"accept": _within_run}},
    4: {"multiplier": {"expected": lambda v: _xi_multiplier()},
        "xi_between": {"accept": _p4_between}},
    5: {"mismatch": {"expected": lambda v: _mismatch()},
        "sup_public": {"expected": lambda v: [mismatch_sup(v["tau"])],
                       "inputs": lambda v: [(v["tau"],)]}},
    6: {"sufficient": {"expected": lambda v: False},
        "escape": {"expected": _p6_escape}},
    7: {"matrix": {"expected": lambda v: excitation_matrix(v["amplitude"])},
        "constant": {"expected": lambda v: False}},
    8: {"b": {"expected": lambda v: v["a"] / v["xbar"] ** 2},
        "setpoint": {"expected": lambda v: False}},
    9: {"basis": {"expected": lambda v: ("sin(x)", "x|x|")},
        "count": {"expected": lambda v: 2.0},
        "k_tau": {"expected": lambda v: 3.0 * v["tau"]}},
}
