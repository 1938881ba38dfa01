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
from adaptive_audit_instructor import references as ref

__all__ = ["HIDDEN_CHECKS", "HIDDEN_DISCRIMINATION"]


def _p1_rate(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    """``V' = -k e^2`` exactly, for every theta, with the student's ``u`` and the
    gradient laws of Section 4 (so a wrong law never costs a right ``u`` its points)."""
    import sympy

    u = key.parse_expression(datas["u"])
    rate = key.lyapunov_rate(u, ref.p1_law(1)(values), ref.p1_law(2)(values))
    x, r, k = sympy.symbols("x r k")
    ok = sympy.simplify(sympy.expand(rate + k * (x - r) ** 2)) == 0
    return ok, "V' = -k e^2 with your u"


#: Problem 2's hidden inputs (delta_bar, k, epsilon) and gains.
P2_HIDDEN_RADII = ((0.3, 5.0, 2.0), (0.1, 2.0, 3.9), (1.0, 10.0, 7.0), (0.1, 3.0, 1.0),
                   (0.4, 6.0, 9.0))
P2_HIDDEN_GAINS = (2.5, 7.0, 11.0)


def _p2_radius_inputs(values: Params) -> list[tuple[float, float, float]]:
    return [(values["delta_bar"], values["k"], values["epsilon"]), *P2_HIDDEN_RADII]


def _p2_gain_inputs(values: Params) -> list[tuple[float]]:
    return [(values["k"],), (1.5 * values["k"],), *((g,) for g in P2_HIDDEN_GAINS)]


#: Problem 3's hidden states (other gains), true thetas, and escapes to time.
P3_HIDDEN_STATES = ((0.9, 0.4, 0.8, -0.3, 0.2, 0.15, 3.0, 1.5, 0.7),
                    (-1.4, -0.6, -0.5, 0.1, -0.3, 0.05, 1.2, 2.5, 3.0),
                    (0.05, 2.0, 2.2, 0.5, 0.4, -0.2, 4.0, 0.8, 1.6),
                    (1.6, -1.2, 0.1, 1.0, 0.0, -0.1, 0.7, 3.5, 0.25),
                    (-0.3, 0.9, -1.7, -0.6, 0.35, 0.3, 2.2, 2.2, 5.0),
                    (0.0, -0.4, 0.6, 0.2, -0.1, 0.0, 1.0, 0.6, 1.0))
P3_HIDDEN_THETAS = (2.3, -1.1)
#: Outside the variants' ranges and off any round grid (the first one never escapes:
#: the answer is math.inf, which earns nothing alone), so a table of the library's
#: runs over the ranges misses.
P3_HIDDEN_ESCAPES = ((0.713, 1.337), (1.571, 2.193), (1.093, 1.618))


def _p3_escape_inputs(values: Params) -> list[tuple[float, float]]:
    return [(values["theta"], values["x1_0"]), *P3_HIDDEN_ESCAPES]


def _own(*indices: int) -> Any:
    """The inputs that are the problem's own numbers: a hard-coded value (or one
    computed outside the function) is right there, so they earn no share alone."""
    return lambda values: indices


def _p3_never(values: Params) -> tuple[int, ...]:
    """The problem's own input, and those where the loop never escapes."""
    return (0, *(i for i, (t, x) in enumerate(_p3_escape_inputs(values))
                 if ref.p3_escape({"theta": t, "x1_0": x}) == float("inf")))


#: Problem 5's hidden time constants [s]: outside the variants' range (0.03, 0.3) too.
P5_HIDDEN_TAUS = (0.0173, 0.214, 0.437)

#: Problem 6's hidden references (amplitude, rad/s): larger and faster than the
#: problem's, where a governor with too little margin lets x out.
P6_HIDDEN_REFERENCES = ((4.37, 0.83), (5.21, 0.29), (6.0, 1.0))

#: Problem 8's hidden points: none where a wrong odd function is right too (x = 0).
P8_HIDDEN_POINTS = (0.2, 1.3, -2.0)


def _p8_points(values: Params) -> list[tuple[float]]:
    return [(x,) for x in (*P8_HIDDEN_POINTS, 1.7 * values["xbar"])]


def _p8_difference(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    """``difference(x) = a x - b x^3`` at the hidden points for one b that is the right
    one to ``b_equivalent``'s stated precision (so a b rounded to it passes)."""
    points = [x for (x,) in _p8_points(values)]
    outputs, verdict = key.function_outputs(datas, "difference", "difference", len(points))
    if outputs is None:
        return verdict  # type: ignore[return-value]
    a, b = values["a"], values["a"] / values["xbar"] ** 2
    implied = []
    for x, out in zip(points, outputs):
        got = key.read_number(out) if out.get("status") == "ok" else None
        if got is None:
            return False, "`difference` did not return a finite number"
        implied.append((a * x - got) / x**3)
    one_b = max(implied) - min(implied) <= 1e-9 * abs(b)
    return one_b and all(abs(i - b) <= 5e-4 * abs(b) + 1e-12 for i in implied), \
        "difference() at other x"


def _p9(values: Params, scenario: str) -> Any:
    return ref.p9_audit(values["theta1"], values["theta2"], values["tau"], scenario)


def _p9_verdict(scenario: str) -> Any:
    """The verdict of the audit of the variant's plant: the right boolean, and the lag
    that audit identified (so an audit of another plant, the default one, earns
    nothing)."""
    name = f"justified_{scenario}"

    def accept(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
        verdict = datas[name]
        lag = key.read_number(datas["identified_lag"])
        if verdict.get("type") != "boolean" or lag is None:
            return False, f"`{name}` must be a boolean and `identified_lag` a number"
        want = _p9(values, "hidden").identification.lag
        # to identified_lag's stated 3 figures: the basis's order moves it by 0.2 %
        same_plant = abs(lag - want) <= 5e-3 * abs(want)
        right = verdict["value"] is bool(_p9(values, scenario).justified)
        return right and same_plant, "the verdict of the audit of your plant"
    return accept


#: Problem number to its hidden checks.
HIDDEN_CHECKS: dict[int, tuple[Check, ...]] = {
    1: (Check("rate", "u", 2, "V' = -k e^2 exactly with your u", hidden=True,
              accept=_p1_rate,
              hint="Section 4: V' = -k e^2 must hold for every theta, gain and reference, "
                   "with nothing added to the cancellation"),),
    2: (Check("rho_value", "rho", 2, "the radius for the problem's numbers", hidden=True,
              expected=ref.p2_radius,
              hint="Section 5: set the Young bound on V' (Problem 1's V' plus e Delta) to "
                   "zero and solve for |e|"),
        Check("radius_hidden", "radius", 3, "radius() on the problem's values and others",
              hidden=True, inputs=_p2_radius_inputs, trivial=_own(0),
              expected=lambda v: [ref.p2_radius({"delta_bar": d, "k": k, "epsilon": e})
                                  for d, k, e in _p2_radius_inputs(v)],
              hint="use the function's arguments, not the problem's numbers"),
        Check("best_epsilon_hidden", "best_epsilon", 2, "best_epsilon() at the problem's "
              "gain and others", hidden=True, inputs=_p2_gain_inputs, trivial=_own(0, 1),
              expected=lambda v: [k for (k,) in _p2_gain_inputs(v)], rel=1e-9, abs=1e-12,
              hint="Section 5: the radius is smallest where its denominator is largest; "
                   "maximise it over epsilon")),
    3: (Check("method_value", "structural_method", 1, "the strict-feedback structure's "
              "method", hidden=True, expected=lambda v: "backstepping",
              hint="Sections 6 and 18: x2 acts as a virtual input of the first equation"),
        Check("law_hidden", "backstepping_law", 2, "your law at other states and gains",
              hidden=True, inputs=lambda v: list(P3_HIDDEN_STATES),
              uses=("backstepping_law", "virtual_control"),
              accept=key.backstepping_law_accept("law_hidden", P3_HIDDEN_STATES,
                                                 P3_HIDDEN_THETAS),
              hint="use the function's arguments (c1, c2, gamma), not fixed numbers"),
        Check("escape_hidden", "naive_escape_time", 3, "your simulation at the problem's "
              "theta, x1(0) and others", hidden=True, inputs=_p3_escape_inputs,
              expected=lambda v: [ref.p3_escape({"theta": t, "x1_0": x})
                                  for t, x in _p3_escape_inputs(v)], trivial=_p3_never,
              hint="Sections 6 and 18: use the arguments theta and x1_0, integrate the "
                   "three states (x1, x2, theta_hat) accurately (rtol 1e-8 or a step of "
                   "1e-3 s) and stop at |x1| = 50")),
    4: (Check("xi", "xi_value", 2, "the mean-value point", hidden=True,
              expected=ref.p4_xi,
              hint="Section 7: solve f(x, theta) - f(x, theta_hat) = m(x, xi) "
                   "(theta - theta_hat) for xi with the multiplier of Section 7"),),
    5: (Check("sup_hidden", "mismatch_sup", 4, "mismatch_sup at the problem's tau and "
              "others", hidden=True,
              inputs=lambda v: [(v["tau"],), *((t,) for t in P5_HIDDEN_TAUS)],
              trivial=_own(0),
              expected=lambda v: [ref.mismatch_sup(t) for t in (v["tau"], *P5_HIDDEN_TAUS)],
              hint="Section 11: use the argument tau; the four states x, theta1_hat, "
                   "theta2_hat, z; u_c from the certainty-equivalence law; the samples "
                   "with 15 <= t <= 20 only"),),
    6: (Check("sufficient_value", "sufficient", 1, "universal approximation alone",
              hidden=True, expected=lambda v: False,
              hint="Section 9: on which set is the approximation error certified?"),
        Check("escape_value", "escape_time", 1, "the escape time of the ungoverned loop",
              hidden=True, expected=ref.p6_escape,
              hint="Section 9: the first time |x| reaches 20 in the run the statement "
                   "names"),
        Check("governor", "governor", 2, "your governor on references you have not seen",
              hidden=True, inputs=lambda v: key.governor_inputs(P6_HIDDEN_REFERENCES),
              accept=key.governor_accept("governor", lambda v: P6_HIDDEN_REFERENCES),
              hint="Section 9: larger and faster references push the state further past "
                   "the governed reference; leave a margin for the tracking error")),
    7: (Check("matrix_value", "excitation", 2, "the averaged regressor outer product",
              hidden=True, expected=lambda v: ref.excitation_matrix(v["amplitude"]),
              hint="Section 4: the period means of sin^2, sin^4 and sin^6"),
        Check("lambda_min", "lambda_min", 1, "the smallest eigenvalue", hidden=True,
              expected=lambda v: float(np.linalg.eigvalsh(
                  ref.excitation_matrix(v["amplitude"]))[0]),
              hint="Section 4: the smallest eigenvalue of the averaged matrix for the "
                   "problem's amplitude (check the matrix's entries first)"),
        Check("constant_value", "constant_reference_pe", 1, "a constant reference",
              hidden=True, expected=lambda v: False,
              hint="Section 4: what rank has phi phi^T at a fixed x?")),
    8: (Check("b_value", "b_equivalent", 2, "equal vector fields at x = xbar", hidden=True,
              expected=lambda v: v["a"] / v["xbar"] ** 2,
              hint="Section 8: equate the two right-hand sides at x = xbar"),
        Check("difference", "difference", 1, "difference() at other x", hidden=True,
              inputs=_p8_points, accept=_p8_difference,
              hint="Section 8: the difference as the statement defines it, with the b "
                   "that equates the vector fields"),
        Check("setpoint_value", "setpoint_distinguishes", 1, "regulation at one point",
              hidden=True, expected=lambda v: False,
              hint="Section 8: which input holds each plant at xbar?")),
    9: (Check("basis_value", "basis", 1, "the regressor", hidden=True,
              expected=lambda v: ("sin(x)", "x|x|"),
              hint="Section 10, question 1: which functions of x multiply the unknown "
                   "coefficients?"),
        Check("count_value", "unknown_coefficients", 1, "the number of unknown "
              "coefficients", hidden=True, expected=lambda v: 2.0,
              hint="Section 10, question 1"),
        Check("k_tau_value", "k_tau", 1, "the bandwidth ratio", hidden=True,
              expected=lambda v: 3.0 * v["tau"],
              hint="Section 11: the lesson's rule of thumb compares k with 1/tau"),
        Check("identified_value", "identified_lag", 1, "the lag the audit identified",
              hidden=True, expected=lambda v: float(_p9(v, "hidden").identification.lag),
              hint="audit_plant(Configuration(basis=..., theta1=..., theta2=..., "
                   "actuator_time_constant=tau, ...), 'hidden').identification.lag for "
                   "your variant's numbers"),
        Check("matched", "justified_matched", 1, "the verdict without the actuator",
              hidden=True, accept=_p9_verdict("matched"),
              uses=("justified_matched", "identified_lag"),
              hint="audit_plant(Configuration(basis=..., ...), 'matched').justified for "
                   "your variant's plant; a verdict counts only with the lag the same "
                   "audit identified (identified_lag), so check that one too"),
        Check("hidden", "justified_hidden", 1, "the verdict with the actuator", hidden=True,
              accept=_p9_verdict("hidden"), uses=("justified_hidden", "identified_lag"),
              hint="the same audit for the 'hidden' plant, with your variant's tau; it "
                   "counts only with the lag that audit identified (identified_lag)")),
}


# -- what the hidden checks must tell apart (see discrimination.DISCRIMINATION) ----------


def _hidden_variants(number: int, values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    """The hidden checks' variants that :mod:`.discrimination` does not declare."""
    import sympy

    public = discrimination.DISCRIMINATION[number](values)
    if number == 1:
        x, r, k = sympy.symbols("x r k", real=True)
        right = public["control"]["alternatives"]["expanded"]
        return {"rate": {"mutants": {**public["control"]["mutants"],
                                     "2 k e": right - k * (x - r),
                                     "an extra -e^3": right - (x - r) ** 3},
                         "alternatives": public["control"]["alternatives"]}}
    if number == 3:
        from adaptive_audit_instructor.reference_code import student_namespace

        student = student_namespace()
        return {"law_hidden": {"mutants": {**public["law"]["mutants"],
                                           "c1 where c2 belongs": student["law_c1_for_c2"],
                                           "gamma fixed at 2": student["law_gamma_fixed"]},
                               "alternatives": public["law"]["alternatives"]}}
    if number == 4:
        return {"xi": {"mutants": {label: value for label, value in
                                   public["xi_between"]["mutants"].items()},
                       "alternatives": public["xi_between"]["alternatives"]}}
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
        matrix = ref.excitation_matrix(values["amplitude"])
        eigenvalues = np.linalg.eigvalsh(matrix)
        return {"lambda_min": {"mutants": {"largest": float(eigenvalues[1]),
                                           "determinant": float(np.linalg.det(matrix)),
                                           "trace": float(np.trace(matrix))},
                               "alternatives": {"eigvals": float(min(np.linalg.eigvals(
                                   matrix).real)), "sympy": sympy.Float(eigenvalues[0]),
                                   "rounded to 4 significant figures":
                                       float(f"{eigenvalues[0]:.4g}")}}}
    if number == 8:
        a, xbar = values["a"], values["xbar"]
        return {"difference": {"mutants": {"b = a / xbar": lambda x: a * x - a / xbar * x**3,
                                           "sign": lambda x: a / xbar**2 * x**3 - a * x,
                                           "zero": lambda x: 0.0 * x,
                                           "b off by 0.2 %":
                                               lambda x: a * x - 1.002 * a / xbar**2 * x**3,
                                           "the lesson's a = 1, b = 4":
                                               (lambda x: x - 4.0 * x**3)
                                               if abs(a - 1) + abs(a / xbar**2 - 4) > 1e-6
                                               else (lambda x: x - 2.0 * x**3)},
                               "alternatives": {"numpy": lambda x: np.polyval(
                                   [-a / xbar**2, 0, a, 0], x),
                                   "with b rounded to 4 significant figures":
                                       lambda x: a * x - float(f"{a / xbar**2:.4g}") * x**3}}}
    if number == 9:
        audits = discrimination._p9_reference(values)
        return {"matched": {"mutants": {"flipped": not audits["justified_matched"]},
                            "alternatives": {"numpy": np.bool_(audits["justified_matched"])}},
                "hidden": {"mutants": {"flipped": not audits["justified_hidden"]},
                           "alternatives": {"numpy": np.bool_(audits["justified_hidden"])}}}
    return {}


#: Problem number to ``variants(params)`` for its hidden checks, as discrimination.DISCRIMINATION.
HIDDEN_DISCRIMINATION = {n: (lambda v, n=n: _hidden_variants(n, v)) for n in range(1, 10)}
