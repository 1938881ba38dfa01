"""The exercise set: the lesson's Problems 1-6 (Section 18) and three more.

Every expected value is computed here from the problem's parameters, with the
library's own functions where the answer is an experiment's outcome.  The hidden
checks live in :mod:`adaptive_audit.exercises.hidden` and are added to each
problem by :func:`problems`.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from adaptive_audit.exercises.spec import Answer, Check, Params, Problem, parse_srepr

__all__ = ["public_problems", "rbf_unknown_function", "excitation_matrix",
           "lyapunov_rate", "parse_expression"]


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

P1_SYMBOLS = ("x", "r", "r_dot", "k", "gamma1", "gamma2", "theta1_hat", "theta2_hat")


def _p1_control(_: Params) -> Any:
    x, r, r_dot, k, t1h, t2h = _symbols("x r r_dot k theta1_hat theta2_hat")
    return r_dot - k * (x - r) - t1h * x - t2h * x**3


def _p1_law(index: int) -> Any:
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


# -- Problem 6 and Section 9: the approximator's unknown function -----------------------------


def rbf_unknown_function(x: np.ndarray) -> np.ndarray:
    """``f(x) = sin 2x + x^3 / 4``, the function notebook 07's network learns."""
    return np.sin(2 * x) + 0.25 * x**3


@functools.lru_cache(maxsize=32)
def _rbf_run(reference_amplitude: float, governor_radius: float | None) -> Any:
    from adaptive_audit.approximation import GaussianNetwork, simulate_rbf_control

    network = GaussianNetwork.on_domain((-2.0, 2.0), 15)
    return simulate_rbf_control(rbf_unknown_function, network,
                                reference_amplitude=reference_amplitude,
                                governor_radius=governor_radius)


# -- Problem 7: persistent excitation ---------------------------------------------------------


def excitation_matrix(amplitude: float) -> np.ndarray:
    """``mean over a period of phi phi^T`` for ``phi = [x, x^3]``, ``x = A sin t``.

    With ``mean sin^2 = 1/2``, ``mean sin^4 = 3/8`` and ``mean sin^6 = 5/16``.
    """
    a = float(amplitude)
    return np.array([[a**2 / 2, 3 * a**4 / 8], [3 * a**4 / 8, 5 * a**6 / 16]])


# -- the catalog ------------------------------------------------------------------------------


def _p2_radius(values: Params) -> float:
    from adaptive_audit.metrics import ultimate_bound_radius

    return ultimate_bound_radius(values["delta_bar"], values["k"], values["epsilon"])


def _p3_escape(values: Params) -> float:
    from adaptive_audit.backstepping import simulate_strict_feedback

    run = simulate_strict_feedback("naive", theta=values["theta"], x0=(values["x1_0"], 0.0))
    return math.inf if run.divergence_time is None else float(run.divergence_time)


def _p4_xi(values: Params) -> float:
    from adaptive_audit.nonlinear_parameterization import mean_value_point

    return mean_value_point("exp", values["x"], values["theta"], values["theta_hat"])


def _p4_between(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    xi = datas["xi_value"].get("value")
    low, high = sorted((values["theta_hat"], values["theta"]))
    if datas["xi_value"].get("type") != "number" or isinstance(xi, str):
        return False, f"expected a finite number, got {datas['xi_value'].get('type')}"
    return low < xi < high, f"xi = {xi:.6g} must lie strictly between {low:g} and {high:g}"


def mismatch_sup(tau: float) -> float:
    """``sup |z - u_c|`` over the last 5 s of the hidden plant without disturbance."""
    from adaptive_audit import Configuration, residual_bound, simulate

    run = simulate(Configuration(actuator_time_constant=float(tau), disturbance_amplitude=0.0),
                   "hidden")
    return residual_bound(run, 5.0)


def _p6_escape(values: Params) -> float:
    run = _rbf_run(values["reference_amplitude"], None)
    return math.inf if run.divergence_time is None else float(run.divergence_time)


def _p9_config(values: Params) -> Any:
    from adaptive_audit import Configuration

    return Configuration(basis=("sin(x)", "x|x|"), theta1=values["theta1"],
                         theta2=values["theta2"],
                         actuator_time_constant=values["tau"],
                         disturbance_amplitude=0.0)


@functools.lru_cache(maxsize=32)
def p9_audit(theta1: float, theta2: float, tau: float, scenario: str) -> Any:
    """The library's audit of Problem 9's plant (cached: the checks ask twice)."""
    from adaptive_audit import audit_plant

    values = {"theta1": theta1, "theta2": theta2, "tau": tau}
    return audit_plant(_p9_config(values), scenario)


def public_problems() -> tuple[Problem, ...]:
    """The nine problems with their public checks."""
    return (
        Problem(1, "Exact cancellation", "Section 4", {}, {}, (
            Answer("u", "expression", "the control law u(x, r, r_dot) as a sympy expression",
                   P1_SYMBOLS),
            Answer("theta1_hat_dot", "expression", "the adaptation law for theta1_hat",
                   P1_SYMBOLS),
            Answer("theta2_hat_dot", "expression", "the adaptation law for theta2_hat",
                   P1_SYMBOLS),
        ), (
            Check("control", "u", 2, "u cancels theta_hat^T phi and adds -k e + r_dot",
                  expected=_p1_control,
                  hint="u = r_dot - k e - theta_hat^T phi(x) with e = x - r"),
            Check("law1", "theta1_hat_dot", 1, "theta1_hat' = gamma1 x e",
                  expected=_p1_law(1), hint="match the term e theta1_tilde x in V'"),
            Check("law2", "theta2_hat_dot", 1, "theta2_hat' = gamma2 x^3 e",
                  expected=_p1_law(2), hint="match the term e theta2_tilde x^3 in V'"),
        )),
        Problem(2, "Ultimate bound", "Section 5",
                {"delta_bar": 0.2, "k": 4.0, "epsilon": 4.0},
                {"delta_bar": (0.05, 0.5), "k": (2.0, 8.0), "epsilon": (0.5, 3.5)}, (
            Answer("rho", "number", "the radius outside which the bound on V' is negative"),
            Answer("best_epsilon", "number", "the epsilon that makes the radius smallest"),
            Answer("radius", "function", "radius(delta_bar, k, epsilon) -> float"),
        ), (
            Check("rho", "rho", 2, "rho = Delta_bar / sqrt(2 eps (k - eps/2))",
                  expected=_p2_radius, hint="set V' <= -(k - eps/2) e^2 + Delta_bar^2/(2 eps) "
                                            "to zero and solve for |e|"),
            Check("best_epsilon", "best_epsilon", 1, "eps* minimises the radius",
                  expected=lambda v: v["k"], hint="maximise eps (k - eps/2) over eps"),
            Check("radius_public", "radius", 1, "radius() on the problem's own values",
                  expected=lambda v: [_p2_radius(v)],
                  inputs=lambda v: [(v["delta_bar"], v["k"], v["epsilon"])]),
        )),
        Problem(3, "Unmatched uncertainty", "Sections 6 and 18",
                {"theta": 1.0, "x1_0": 1.5}, {"theta": (0.8, 1.4), "x1_0": (1.4, 2.0)}, (
            Answer("structural_method", "choice", "the course's method for this structure"),
            Answer("virtual_control", "expression",
                   "alpha(x1, r, r_dot, theta_hat, c1): the virtual control for x2",
                   ("x1", "r", "r_dot", "theta_hat", "c1")),
            Answer("naive_escape_time", "number",
                   "when one-step cancellation at the input lets x1 escape [s]"),
        ), (
            Check("method", "structural_method", 1, "the strict-feedback structure's method",
                  expected=lambda v: ("backstepping", "adaptive backstepping"),
                  hint="x2 acts as a virtual input of the first equation"),
            Check("alpha", "virtual_control", 2,
                  "alpha makes z1' = -c1 z1 + theta_tilde x1^2 + z2",
                  expected=lambda v: _alpha(), hint="cancel theta_hat x1^2 and add -c1 z1"),
            Check("escape_range", "naive_escape_time", 0,
                  "a time within the 20 s run", accept=_within_run),
        )),
        Problem(4, "Nonlinear parameterization", "Section 7",
                {"theta": 2.0, "theta_hat": 1.0, "x": 0.5},
                {"theta": (1.5, 3.0), "theta_hat": (0.2, 1.2), "x": (0.2, 1.0)}, (
            Answer("multiplier", "expression",
                   "d/dtheta exp(theta x) at theta = xi, as a sympy expression",
                   ("x", "xi")),
            Answer("xi_value", "number", "the mean-value point xi for the problem's values"),
        ), (
            Check("multiplier", "multiplier", 2, "the mean-value multiplier x exp(xi x)",
                  expected=lambda v: _xi_multiplier(), hint="differentiate in theta"),
            Check("xi_between", "xi_value", 1, "xi lies between theta_hat and theta",
                  accept=_p4_between),
        )),
        Problem(5, "Hidden actuator", "Section 11", {"tau": 0.12}, {"tau": (0.03, 0.3)}, (
            Answer("mismatch", "expression", "Delta_a in terms of z and u_c", ("z", "u_c")),
            Answer("mismatch_sup", "function",
                   "mismatch_sup(tau) -> sup |z - u_c| over the last 5 s, no disturbance"),
        ), (
            Check("mismatch", "mismatch", 1, "Delta_a = z - u_c",
                  expected=lambda v: _mismatch(),
                  hint="add and subtract u_c"),
            Check("sup_public", "mismatch_sup", 2, "mismatch_sup at the problem's tau",
                  expected=lambda v: [mismatch_sup(v["tau"])], inputs=lambda v: [(v["tau"],)],
                  rel=1e-4, abs=1e-7),
        )),
        Problem(6, "Approximation domain", "Section 9", {"reference_amplitude": 3.0},
                {"reference_amplitude": (2.6, 3.4)}, (
            Answer("sufficient", "boolean",
                   "is a small validation error on |x| <= 2 sufficient for stability?"),
            Answer("escape_time", "number", "when the RBF loop leaves |x| < 20 [s]"),
            Answer("governor_radius", "number",
                   "a reference-governor radius R that keeps x in |x| <= 2"),
        ), (
            Check("sufficient", "sufficient", 1, "universal approximation alone",
                  expected=lambda v: False, hint="where is the approximation error certified?"),
            Check("escape", "escape_time", 1, "the escape time of the ungoverned loop",
                  expected=_p6_escape, rel=0.0, abs=0.02),
        )),
        Problem(7, "Persistent excitation", "Section 4", {"amplitude": 0.6},
                {"amplitude": (0.3, 1.5)}, (
            Answer("excitation", "array",
                   "mean over one period of phi phi^T, phi = [x, x^3], x = A sin t (2x2)"),
            Answer("lambda_min", "number", "its smallest eigenvalue"),
            Answer("constant_reference_pe", "boolean",
                   "is phi persistently exciting when r is constant?"),
        ), (
            Check("matrix", "excitation", 2, "the averaged regressor outer product",
                  expected=lambda v: excitation_matrix(v["amplitude"]), rel=1e-6, abs=1e-9,
                  hint="use the period means of sin^2, sin^4 and sin^6"),
            Check("constant", "constant_reference_pe", 1, "a constant reference",
                  expected=lambda v: False, hint="what rank has phi phi^T at a fixed x?"),
        )),
        Problem(8, "Indistinguishability", "Section 8", {"a": 1.0, "xbar": 0.5},
                {"a": (0.5, 2.0), "xbar": (0.3, 1.0)}, (
            Answer("b_equivalent", "number",
                   "b for which x' = b x^3 + u matches x' = a x + u at x = xbar"),
            Answer("difference", "function", "difference(x) -> a x - b x^3 with that b"),
            Answer("setpoint_distinguishes", "boolean",
                   "does holding x at xbar tell the two plants apart?"),
        ), (
            Check("b", "b_equivalent", 2, "equal vector fields at x = xbar",
                  expected=lambda v: v["a"] / v["xbar"] ** 2),
            Check("setpoint", "setpoint_distinguishes", 1, "regulation at one point",
                  expected=lambda v: False,
                  hint="at x = xbar both plants need the same input"),
        )),
        Problem(9, "A structural audit of a new plant", "Section 10",
                {"theta1": 0.5, "theta2": -0.3, "tau": 0.05},
                {"theta1": (0.3, 0.9), "theta2": (-0.5, -0.1), "tau": (0.02, 0.1)}, (
            Answer("basis", "set", "the known functions, as the library's basis names"),
            Answer("unknown_coefficients", "number", "how many coefficients are unknown"),
            Answer("k_tau", "number", "k tau for the lesson's k = 3 and the actuator's tau"),
            Answer("justified_matched", "boolean",
                   "the library's verdict for the plant without the actuator"),
            Answer("justified_hidden", "boolean", "the verdict with the actuator"),
        ), (
            Check("basis", "basis", 1, "the regressor", expected=lambda v: ("sin(x)", "x|x|"),
                  hint="the library writes them sin(x) and x|x|"),
            Check("count", "unknown_coefficients", 1, "the number of unknown coefficients",
                  expected=lambda v: 2.0),
            Check("k_tau", "k_tau", 1, "the bandwidth ratio", expected=lambda v: 3.0 * v["tau"]),
        )),
    )


def _alpha() -> Any:
    x1, r, r_dot, theta_hat, c1 = _symbols("x1 r r_dot theta_hat c1")
    return r_dot - c1 * (x1 - r) - theta_hat * x1**2


def _xi_multiplier() -> Any:
    import sympy

    x, xi = _symbols("x xi")
    return x * sympy.exp(xi * x)


def _mismatch() -> Any:
    z, u_c = _symbols("z u_c")
    return z - u_c


def _within_run(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    value = datas["naive_escape_time"].get("value")
    if datas["naive_escape_time"].get("type") != "number" or isinstance(value, str):
        return False, "expected a finite number of seconds"
    return 0.0 < value <= 20.0, f"{value:.4g} s must lie in (0, 20] s"
