"""The exercise set: the lesson's Problems 1-6 (Section 18) and three more, as declared.

This module says what each problem asks (its parameters and their sound ranges, the
answers to define and the checks that judge them, with points and hints) and nothing
of the answers: the expected values are in :mod:`adaptive_audit.exercises.key` and
the hidden checks in :mod:`adaptive_audit.exercises.hidden`, which
:func:`adaptive_audit.exercises.problems` joins to these declarations.  It is the
part of the exercise set that the grader's sandbox shows a submission's kernel.
"""

from __future__ import annotations

import numpy as np

from adaptive_audit.exercises.spec import Answer, Check, Problem

__all__ = ["public_problems", "rbf_unknown_function", "P1_SYMBOLS"]

P1_SYMBOLS = ("x", "r", "r_dot", "k", "gamma1", "gamma2", "theta1_hat", "theta2_hat")


def rbf_unknown_function(x: np.ndarray) -> np.ndarray:
    """``f(x) = sin 2x + x^3 / 4``, the function notebook 07's network learns."""
    return np.sin(2 * x) + 0.25 * x**3


def public_problems() -> tuple[Problem, ...]:
    """The nine problems with their public checks (declarations: no answer key)."""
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
                  hint="u = r_dot - k e - theta_hat^T phi(x) with e = x - r"),
            Check("law1", "theta1_hat_dot", 1, "theta1_hat' = gamma1 x e",
                  hint="match the term e theta1_tilde x in V'"),
            Check("law2", "theta2_hat_dot", 1, "theta2_hat' = gamma2 x^3 e",
                  hint="match the term e theta2_tilde x^3 in V'"),
        )),
        Problem(2, "Ultimate bound", "Section 5",
                {"delta_bar": 0.2, "k": 4.0, "epsilon": 4.0},
                {"delta_bar": (0.05, 0.5), "k": (2.0, 8.0), "epsilon": (0.5, 3.5)}, (
            Answer("rho", "number", "the radius outside which the bound on V' is negative"),
            Answer("best_epsilon", "number", "the epsilon that makes the radius smallest"),
            Answer("radius", "function", "radius(delta_bar, k, epsilon) -> float"),
        ), (
            Check("rho", "rho", 2, "rho = Delta_bar / sqrt(2 eps (k - eps/2))",
                  hint="set V' <= -(k - eps/2) e^2 + Delta_bar^2/(2 eps) to zero and "
                       "solve for |e|"),
            Check("best_epsilon", "best_epsilon", 1, "eps* minimises the radius",
                  hint="maximise eps (k - eps/2) over eps"),
            Check("radius_public", "radius", 1, "radius() on the problem's own values"),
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
                  hint="x2 acts as a virtual input of the first equation"),
            Check("alpha", "virtual_control", 2,
                  "alpha makes z1' = -c1 z1 + theta_tilde x1^2 + z2",
                  hint="cancel theta_hat x1^2 and add -c1 z1"),
            Check("escape_range", "naive_escape_time", 0, "a time within the 20 s run"),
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
                  hint="differentiate in theta"),
            Check("xi_between", "xi_value", 1, "xi lies between theta_hat and theta"),
        )),
        Problem(5, "Hidden actuator", "Section 11", {"tau": 0.12}, {"tau": (0.03, 0.3)}, (
            Answer("mismatch", "expression", "Delta_a in terms of z and u_c", ("z", "u_c")),
            Answer("mismatch_sup", "function",
                   "mismatch_sup(tau) -> sup |z - u_c| over the last 5 s, no disturbance"),
        ), (
            Check("mismatch", "mismatch", 1, "Delta_a = z - u_c", hint="add and subtract u_c"),
            Check("sup_public", "mismatch_sup", 2, "mismatch_sup at the problem's tau",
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
                  hint="where is the approximation error certified?"),
            Check("escape", "escape_time", 1, "the escape time of the ungoverned loop",
                  rel=0.0, abs=0.02),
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
                  rel=1e-6, abs=1e-9, hint="use the period means of sin^2, sin^4 and sin^6"),
            Check("constant", "constant_reference_pe", 1, "a constant reference",
                  hint="what rank has phi phi^T at a fixed x?"),
        )),
        Problem(8, "Indistinguishability", "Section 8", {"a": 1.0, "xbar": 0.5},
                {"a": (0.5, 2.0), "xbar": (0.3, 1.0)}, (
            Answer("b_equivalent", "number",
                   "b for which x' = b x^3 + u matches x' = a x + u at x = xbar"),
            Answer("difference", "function", "difference(x) -> a x - b x^3 with that b"),
            Answer("setpoint_distinguishes", "boolean",
                   "does holding x at xbar tell the two plants apart?"),
        ), (
            Check("b", "b_equivalent", 2, "equal vector fields at x = xbar"),
            Check("setpoint", "setpoint_distinguishes", 1, "regulation at one point",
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
            Check("basis", "basis", 1, "the regressor",
                  hint="the library writes them sin(x) and x|x|"),
            Check("count", "unknown_coefficients", 1, "the number of unknown coefficients"),
            Check("k_tau", "k_tau", 1, "the bandwidth ratio"),
        )),
    )
