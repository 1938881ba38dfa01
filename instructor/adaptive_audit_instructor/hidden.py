"""The hidden checks: graded, never shown in the student notebook or the feedback.

Feedback on a hidden check says only whether it passed, with its hint; the inputs
and expected values stay here, in the instructor's package, which students do not
install and the grader's sandbox never shows a kernel.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adaptive_audit.exercises import public as key
from adaptive_audit.exercises.spec import Check, Params
from adaptive_audit_instructor import discrimination

__all__ = ["HIDDEN_CHECKS"]


#: Problem 1's hidden closed loop: a plant, gains, a reference and a start the
#: problem never names.
P1_LOOP = {"theta": (-0.6, 1.5), "k": 2.0, "gammas": (3.0, 2.0), "x0": 0.9,
           "amplitude": 1.2, "frequency": 0.8, "final_time": 15.0}


def _p1_closed_loop(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    """Integrate the student's laws on a plant they have not seen: V never grows.

    With ``V' = -k e^2`` (Section 4), ``V(t)`` is non-increasing along every solution;
    the check integrates ``x' = theta1 x + theta2 x^3 + u`` and the two estimates with
    the student's ``u`` and laws (``solve_ivp``, rtol 1e-10) and asks that ``V`` never
    rise by more than 1e-7 and that it fall overall.
    """
    import sympy
    from scipy.integrate import solve_ivp

    names = ("x", "r", "r_dot", "k", "gamma1", "gamma2", "theta1_hat", "theta2_hat")
    symbols = sympy.symbols(names)
    laws = [sympy.lambdify(symbols, key.parse_expression(datas[name]), "math")
            for name in ("u", "theta1_hat_dot", "theta2_hat_dot")]
    (t1, t2), k, (g1, g2) = P1_LOOP["theta"], P1_LOOP["k"], P1_LOOP["gammas"]
    a, w = P1_LOOP["amplitude"], P1_LOOP["frequency"]

    def rate(t: float, s: np.ndarray) -> list[float]:
        x, h1, h2 = s
        point = (x, a * np.sin(w * t), a * w * np.cos(w * t), k, g1, g2, h1, h2)
        u, d1, d2 = (float(law(*point)) for law in laws)
        return [t1 * x + t2 * x**3 + u, d1, d2]

    def escape(t: float, s: np.ndarray) -> float:
        return abs(s[0]) - 50.0
    escape.terminal = True  # type: ignore[attr-defined]
    grid = np.linspace(0.0, P1_LOOP["final_time"], 1501)
    run = solve_ivp(rate, (0.0, grid[-1]), [P1_LOOP["x0"], 0.0, 0.0], method="DOP853",
                    rtol=1e-10, atol=1e-12, t_eval=grid, events=escape)
    if run.status != 0:
        return False, "the closed loop did not reach the end of the run"
    x, h1, h2 = run.y
    e = x - a * np.sin(w * run.t)
    lyapunov = e**2 / 2 + (t1 - h1) ** 2 / (2 * g1) + (t2 - h2) ** 2 / (2 * g2)
    ok = bool(np.max(np.diff(lyapunov)) <= 1e-7 and lyapunov[-1] < lyapunov[0])
    return ok, "V never grows along the closed loop"


#: Problem 3's hidden states (other gains), true thetas, and escapes to time.
P3_HIDDEN_STATES = ((0.9, 0.4, 0.8, -0.3, 0.2, 0.15, 3.0, 1.5, 0.7),
                    (-1.4, -0.6, -0.5, 0.1, -0.3, 0.05, 1.2, 2.5, 3.0),
                    (0.05, 2.0, 2.2, 0.5, 0.4, -0.2, 4.0, 0.8, 1.6),
                    (1.6, -1.2, 0.1, 1.0, 0.0, -0.1, 0.7, 3.5, 0.25),
                    (-0.3, 0.9, -1.7, -0.6, 0.35, 0.3, 2.2, 2.2, 5.0),
                    (0.0, -0.4, 0.6, 0.2, -0.1, 0.0, 1.0, 0.6, 1.0))
P3_HIDDEN_THETAS = (2.3, -1.1)
#: Outside the variants' ranges and off any round grid (the first one never escapes:
#: the answer is math.inf), so a table of the library's runs over the ranges misses.
P3_HIDDEN_ESCAPES = ((0.713, 1.337), (1.571, 2.193), (1.093, 1.618))

#: Problem 5's hidden time constants [s]: outside the variants' range (0.03, 0.3) too.
P5_HIDDEN_TAUS = (0.0173, 0.214, 0.437)

#: Problem 6's hidden references (amplitude, rad/s): larger and faster than the
#: problem's, where a governor with too little margin lets x out.
P6_HIDDEN_REFERENCES = ((4.37, 0.83), (5.21, 0.29), (6.0, 1.0))


def _p9_verdict(scenario: str) -> Any:
    def expected(values: Params) -> bool:
        return key.p9_audit(values["theta1"], values["theta2"], values["tau"],
                                scenario).justified
    return expected


#: Problem number to its hidden checks.
HIDDEN_CHECKS: dict[int, tuple[Check, ...]] = {
    1: (Check("closed_loop", "u", 2, "your laws on another plant: V never grows",
              hidden=True, accept=_p1_closed_loop,
              uses=("u", "theta1_hat_dot", "theta2_hat_dot"),
              hint="Section 4: V' = -k e^2 must hold for every theta, gain and reference, "
                   "not only the lesson's"),),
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
    3: (Check("law_hidden", "backstepping_law", 2, "your law at other states and gains",
              hidden=True, inputs=lambda v: list(P3_HIDDEN_STATES),
              accept=key.backstepping_law_accept("law_hidden", P3_HIDDEN_STATES,
                                                 P3_HIDDEN_THETAS),
              hint="use the function's arguments (c1, c2, gamma), not fixed numbers"),
        Check("escape_hidden", "naive_escape_time", 2, "your simulation at other theta, x1(0)",
              hidden=True, inputs=lambda v: list(P3_HIDDEN_ESCAPES),
              expected=lambda v: [key.p3_escape({"theta": t, "x1_0": x})
                                  for t, x in P3_HIDDEN_ESCAPES], rel=0.0, abs=0.02,
              hint="use the arguments theta and x1_0, and stop at |x1| = 50")),
    4: (Check("xi", "xi_value", 2, "the mean-value point", hidden=True,
              expected=key.p4_xi,
              hint="Section 7: with your multiplier m, solve f(x, theta) - f(x, theta_hat) "
                   "= m(x, xi) (theta - theta_hat) for xi at other numbers"),),
    5: (Check("sup_hidden", "mismatch_sup", 2, "mismatch_sup at other tau", hidden=True,
              inputs=lambda v: [(t,) for t in P5_HIDDEN_TAUS],
              expected=lambda v: [key.mismatch_sup(t) for t in P5_HIDDEN_TAUS],
              rel=1e-4, abs=1e-7, hint="use the argument tau and the last 5 s only"),),
    6: (Check("governor", "governor", 2, "your governor on references you have not seen",
              hidden=True, inputs=lambda v: key.governor_inputs(P6_HIDDEN_REFERENCES),
              accept=key.governor_accept("governor", lambda v: P6_HIDDEN_REFERENCES),
              hint="Section 9: larger and faster references push the state further past "
                   "the governed reference; leave a margin for the tracking error"),),
    7: (Check("lambda_min", "lambda_min", 1, "the smallest eigenvalue", hidden=True,
              expected=lambda v: float(np.linalg.eigvalsh(
                  key.excitation_matrix(v["amplitude"]))[0]),
              hint="numpy.linalg.eigvalsh of your matrix"),),
    8: (Check("difference", "difference", 1, "difference() at other x", hidden=True,
              inputs=lambda v: [(0.0,), (0.2,), (1.3,), (-2.0,)],
              expected=lambda v: [v["a"] * x - v["a"] / v["xbar"] ** 2 * x**3
                                  for x in (0.0, 0.2, 1.3, -2.0)],
              rel=1e-9, abs=1e-12,
              hint="Section 8: the difference as the statement defines it, with your b"),),
    9: (Check("matched", "justified_matched", 1, "the verdict without the actuator",
              hidden=True, expected=_p9_verdict("matched"),
              hint="audit_plant(Configuration(basis=..., ...), 'matched').justified"),
        Check("hidden", "justified_hidden", 1, "the verdict with the actuator", hidden=True,
              expected=_p9_verdict("hidden"), hint="the same audit for the 'hidden' plant")),
}


# -- what the hidden checks must tell apart (see discrimination.DISCRIMINATION) ----------


def _hidden_variants(number: int, values: Params) -> dict[str, dict[str, dict[str, Any]]]:

    import sympy

    public = discrimination.DISCRIMINATION[number](values)
    if number == 1:
        return {"closed_loop": {"mutants": public["control"]["mutants"],
                                "alternatives": public["control"]["alternatives"]}}
    if number == 2:
        return {"radius_hidden": {"mutants": public["radius_public"]["mutants"],
                                  "alternatives": public["radius_public"]["alternatives"]},
                "best_epsilon_hidden": public["best_epsilon"]}
    if number == 3:
        from adaptive_audit_instructor.reference_code import student_namespace

        student = student_namespace()
        return {"law_hidden": {"mutants": {**public["law"]["mutants"],
                                           "c1 where c2 belongs": student["law_c1_for_c2"],
                                           "gamma fixed at 2": student["law_gamma_fixed"]},
                               "alternatives": public["law"]["alternatives"]},
                "escape_hidden": {"mutants": {
                    **{label: f for label, f in public["escape"]["mutants"].items()
                       if label != "the lesson's numbers"},
                    "the problem's own escape, hard-coded":
                        student["returns"](key.p3_escape(values))},
                    "alternatives": public["escape"]["alternatives"]}}
    if number == 4:
        return {"xi": {"mutants": public["xi_between"]["mutants"],
                       "alternatives": public["xi_between"]["alternatives"]}}
    if number == 5:
        return {"sup_hidden": public["sup_public"]}
    if number == 6:
        from adaptive_audit_instructor.reference_code import student_namespace

        student = student_namespace()
        return {"governor": {"mutants": {"no governor": student["governor_none"],
                                         "R tanh(r/R), R = 2": student["governor_tanh_2"],
                                         "a clip at 1.9": student["governor_clip_19"],
                                         "scaled for the problem's amplitude":
                                             student["governor_scaled"],
                                         "a library call": student["governor_from_library"]},
                             "alternatives": public["governor_public"]["alternatives"]}}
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
        audits = discrimination._p9_reference(values)
        return {"matched": {"mutants": {"flipped": not audits["justified_matched"]},
                            "alternatives": {"numpy": np.bool_(audits["justified_matched"])}},
                "hidden": {"mutants": {"flipped": not audits["justified_hidden"]},
                           "alternatives": {"numpy": np.bool_(audits["justified_hidden"])}}}
    return {}


#: Problem number to ``variants(params)`` for its hidden checks, as discrimination.DISCRIMINATION.
HIDDEN_DISCRIMINATION = {n: (lambda v, n=n: _hidden_variants(n, v)) for n in range(1, 10)}
