"""The hidden checks: graded, never shown in the student notebook or the feedback.

Feedback on a hidden check says only whether it passed, with its hint; the inputs
and expected values stay here.  The grader's sandbox keeps this file out of the
student's kernel.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adaptive_audit.exercises import key
from adaptive_audit.exercises.spec import Check, Params

__all__ = ["HIDDEN_CHECKS"]


def _p1_identity(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    import sympy

    u, law1, law2 = (key.parse_expression(datas[name])
                     for name in ("u", "theta1_hat_dot", "theta2_hat_dot"))
    x, r, k = sympy.symbols("x r k")
    rate = key.lyapunov_rate(u, law1, law2)
    return sympy.simplify(rate + k * (x - r) ** 2) == 0, "V' = -k e^2"


def _p6_governor(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    radius = datas["governor_radius"].get("value")
    if datas["governor_radius"].get("type") != "number" or isinstance(radius, str) or \
            not 0 < radius <= 2.0:
        return False, "R must be a number in (0, 2]"
    run = key.rbf_run(values["reference_amplitude"], float(radius))
    return (not run.diverged) and bool(run.inside.all()), "x stays in |x| <= 2"


def _p9_verdict(scenario: str) -> Any:
    def expected(values: Params) -> bool:
        return key.p9_audit(values["theta1"], values["theta2"], values["tau"],
                                scenario).justified
    return expected


#: Problem number to its hidden checks.
HIDDEN_CHECKS: dict[int, tuple[Check, ...]] = {
    1: (Check("identity", "u", 2, "your u and laws give V' = -k e^2", hidden=True,
              accept=_p1_identity, uses=("u", "theta1_hat_dot", "theta2_hat_dot"),
              hint="substitute your laws into V' and collect the theta_tilde terms"),),
    2: (Check("radius_hidden", "radius", 2, "radius() on other values", hidden=True,
              inputs=lambda v: [(0.3, 5.0, 2.0), (0.1, 2.0, 3.9), (1.0, 10.0, 10.0)],
              expected=lambda v: [key.p2_radius({"delta_bar": d, "k": k, "epsilon": e})
                                  for d, k, e in ((0.3, 5.0, 2.0), (0.1, 2.0, 3.9),
                                                  (1.0, 10.0, 10.0))],
              hint="use the function's arguments, not the problem's numbers"),
        Check("best_epsilon_hidden", "best_epsilon", 1, "best_epsilon() at other gains",
              hidden=True, inputs=lambda v: [(2.5,), (7.0,), (11.0,)],
              expected=lambda v: [2.5, 7.0, 11.0], rel=1e-9, abs=1e-12,
              hint="Section 5: the optimum depends on k alone")),
    3: (Check("escape", "naive_escape_time", 2, "the escape time", hidden=True,
              expected=key.p3_escape, rel=0.0, abs=0.02,
              hint="simulate_strict_feedback('naive', ...) with the problem's theta and x1(0)"),),
    4: (Check("xi", "xi_value", 2, "the mean-value point", hidden=True,
              expected=key.p4_xi, rel=1e-8, abs=1e-10,
              hint="solve exp(theta x) - exp(theta_hat x) = x exp(xi x)(theta - theta_hat)"),),
    5: (Check("sup_hidden", "mismatch_sup", 2, "mismatch_sup at other tau", hidden=True,
              inputs=lambda v: [(0.03,), (0.08,), (0.25,)],
              expected=lambda v: [key.mismatch_sup(t) for t in (0.03, 0.08, 0.25)],
              rel=1e-4, abs=1e-7, hint="use the argument tau and the last 5 s only"),),
    6: (Check("governor", "governor_radius", 2, "the governed loop stays in |x| <= 2",
              hidden=True, accept=_p6_governor,
              hint="the reference must stay inside the set the network was trained on"),),
    7: (Check("lambda_min", "lambda_min", 1, "the smallest eigenvalue", hidden=True,
              expected=lambda v: float(np.linalg.eigvalsh(
                  key.excitation_matrix(v["amplitude"]))[0]), rel=1e-6, abs=1e-12,
              hint="numpy.linalg.eigvalsh of your matrix"),),
    8: (Check("difference", "difference", 1, "difference() at other x", hidden=True,
              inputs=lambda v: [(0.0,), (0.2,), (1.3,), (-2.0,)],
              expected=lambda v: [v["a"] * x - v["a"] / v["xbar"] ** 2 * x**3
                                  for x in (0.0, 0.2, 1.3, -2.0)],
              rel=1e-9, abs=1e-12, hint="a x - b x^3 with your b"),),
    9: (Check("matched", "justified_matched", 1, "the verdict without the actuator",
              hidden=True, expected=_p9_verdict("matched"),
              hint="audit_plant(Configuration(basis=..., ...), 'matched').justified"),
        Check("hidden", "justified_hidden", 1, "the verdict with the actuator", hidden=True,
              expected=_p9_verdict("hidden"), hint="the same audit for the 'hidden' plant")),
}


# -- what the hidden checks must tell apart (see key.DISCRIMINATION) --------------------------


def _hidden_variants(number: int, values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    import math

    import sympy

    public = key.DISCRIMINATION[number](values)
    if number == 1:
        return {"identity": {"mutants": public["control"]["mutants"],
                             "alternatives": public["control"]["alternatives"]}}
    if number == 2:
        return {"radius_hidden": {"mutants": public["radius_public"]["mutants"],
                                  "alternatives": public["radius_public"]["alternatives"]},
                "best_epsilon_hidden": public["best_epsilon"]}
    if number == 3:
        lesson = key.p3_escape({"theta": 1.0, "x1_0": 1.5})
        own = key.p3_escape(values)
        return {"escape": {"mutants": {"off by 0.1 s": own + 0.1,
                                       "the lesson's numbers": lesson if abs(lesson - own) >
                                       0.05 else own + 1.0, "never": math.inf},
                           "alternatives": {"rounded": round(own, 2)}}}
    if number == 4:
        return {"xi": {"mutants": public["xi_between"]["mutants"],
                       "alternatives": public["xi_between"]["alternatives"]}}
    if number == 5:
        return {"sup_hidden": public["sup_public"]}
    if number == 6:
        return {"governor": {"mutants": {"no governor (R = 3)": 3.0, "R = 2.5": 2.5,
                                         "zero": 0.0},
                             "alternatives": {"R = 1.5": 1.5, "numpy R": np.float64(1.8)}}}
    if number == 7:
        matrix = key.excitation_matrix(values["amplitude"])
        eigenvalues = np.linalg.eigvalsh(matrix)
        return {"lambda_min": {"mutants": {"largest": float(eigenvalues[1]),
                                           "determinant": float(np.linalg.det(matrix)),
                                           "trace": float(np.trace(matrix))},
                               "alternatives": {"eigvals": float(min(np.linalg.eigvals(
                                   matrix).real)), "sympy": sympy.Float(eigenvalues[0])}}}
    if number == 8:
        a, xbar = values["a"], values["xbar"]
        return {"difference": {"mutants": {"b = a / xbar": lambda x: a * x - a / xbar * x**3,
                                           "sign": lambda x: a / xbar**2 * x**3 - a * x},
                               "alternatives": {"numpy": lambda x: np.polyval(
                                   [-a / xbar**2, 0, a, 0], x)}}}
    if number == 9:
        audits = key._p9_reference(values)
        return {"matched": {"mutants": {"flipped": not audits["justified_matched"]},
                            "alternatives": {"numpy": np.bool_(audits["justified_matched"])}},
                "hidden": {"mutants": {"flipped": not audits["justified_hidden"]},
                           "alternatives": {"numpy": np.bool_(audits["justified_hidden"])}}}
    return {}


#: Problem number to ``variants(params)`` for its hidden checks, as key.DISCRIMINATION.
HIDDEN_DISCRIMINATION = {n: (lambda v, n=n: _hidden_variants(n, v)) for n in range(1, 10)}
