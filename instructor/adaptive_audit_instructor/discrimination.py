"""What every check must tell apart: the correct answers and the plausible wrong ones.

For every check, public and hidden: wrong answers a student might give (``mutants``)
that it must reject, and correct answers written another way (``alternatives``) that
it must accept.  A public form check's mutants are answers of the wrong form (its
right-form wrong answers are the hidden value check's mutants).  ``REFERENCE`` gives each
problem's correct answers.  tests/test_discrimination.py runs them all.  Instructor
material: not part of the package students install.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from adaptive_audit.exercises.spec import Params
from adaptive_audit_instructor.references import (
    excitation_matrix,
    p2_radius,
    p3_escape,
    p4_xi,
    p6_escape,
    p9_audit,
)

__all__ = ["REFERENCE", "DISCRIMINATION"]


# -- what the checks must tell apart ---------------------------------------------------------
#
# For every check: plausible wrong answers (``mutants``) that it must reject and correct
# answers written another way (``alternatives``) that it must accept, as a student would
# define them.  ``REFERENCE`` gives each problem's correct answers; a mutant replaces the
# answer its check reads.  tests/exercises/test_discrimination.py runs them all.


def _students_symbols(names: str) -> Any:
    import sympy

    return sympy.symbols(names, real=True)


def _p1_reference(_: Params) -> dict[str, Any]:
    x, r, r_dot, k, g1, g2, t1h, t2h = _students_symbols(
        "x r r_dot k gamma1 gamma2 theta1_hat theta2_hat")
    e = x - r
    return {"u": r_dot - k * e - t1h * x - t2h * x**3, "theta1_hat_dot": g1 * x * e,
            "theta2_hat_dot": g2 * x**3 * e}


def _p1_variants() -> dict[str, dict[str, dict[str, Any]]]:
    import sympy

    x, r, r_dot, k, g1, g2, t1h, t2h = _students_symbols(
        "x r r_dot k gamma1 gamma2 theta1_hat theta2_hat")
    e = x - r
    return {
        "control": {
            "mutants": {"+k e": r_dot + k * e - t1h * x - t2h * x**3,
                        "no r_dot": -k * e - t1h * x - t2h * x**3,
                        "x^3 not cancelled": r_dot - k * e - t1h * x,
                        "+theta_hat phi": r_dot - k * e + t1h * x + t2h * x**3,
                        "k x instead of k e": r_dot - k * x - t1h * x - t2h * x**3},
            "alternatives": {"expanded": sympy.expand(r_dot - k * e - t1h * x - t2h * x**3),
                             "factored": r_dot - k * (x - r) - x * (t1h + t2h * x**2),
                             "plain symbols": sympy.Symbol("r_dot") - sympy.Symbol("k") * (
                                 sympy.Symbol("x") - sympy.Symbol("r")) - sympy.Symbol(
                                 "theta1_hat") * sympy.Symbol("x") - sympy.Symbol(
                                 "theta2_hat") * sympy.Symbol("x") ** 3}},
        "law1": {"mutants": {"wrong sign": -g1 * x * e, "x^3 instead of x": g1 * x**3 * e,
                             "no gamma": x * e, "r instead of e": g1 * x * r},
                 "alternatives": {"expanded": g1 * (x**2 - x * r), "e x gamma": e * x * g1}},
        "law2": {"mutants": {"wrong sign": -g2 * x**3 * e, "x instead of x^3": g2 * x * e,
                             "gamma1": g1 * x**3 * e, "x^2": g2 * x**2 * e},
                 "alternatives": {"expanded": sympy.expand(g2 * x**3 * e),
                                  "factored": g2 * x**3 * (x - r)}},
    }


def _wrong_only(mutants: dict[str, float], right: float) -> dict[str, float]:
    """The numeric mutants that are wrong for these parameters (at the lesson's numbers
    eps = k, so Delta_bar / k is right there)."""
    return {label: v for label, v in mutants.items() if abs(v - right) > 1e-6 * abs(right)}


def _library_radius(delta_bar: float, k: float, epsilon: float) -> float:
    """A student's ``radius`` that calls the library (a call the watch sees)."""
    from adaptive_audit.metrics import ultimate_bound_radius

    return ultimate_bound_radius(delta_bar, k, epsilon)


def _library_epsilon(k: float) -> float:
    from adaptive_audit.metrics import optimal_young_epsilon

    return optimal_young_epsilon(k)


def _p2_reference(values: Params) -> dict[str, Any]:
    return {"rho": p2_radius(values), "best_epsilon": lambda k: k,
            "radius": lambda d, k, e: d / math.sqrt(2 * e * (k - e / 2))}


def _p2_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    d, k, e = values["delta_bar"], values["k"], values["epsilon"]
    right = p2_radius(values)
    return {
        "rho": {"mutants": {"a string": "0.05", "negative": -right, "not a number": math.nan},
                "alternatives": {"numpy float": np.float64(right), "a list of one": [right]}},
        "rho_value": {"mutants": _wrong_only({"Delta_bar / k (eps* instead of eps)": d / k,
                                        "missing factor 2": d / math.sqrt(e * (k - e / 2)),
                                        "squared": d**2 / (2 * e * (k - e / 2)),
                                        "the lesson's 0.05": 0.05}, p2_radius(values)),
                "alternatives": {"numpy float": float(np.float64(right)),
                                 "0-d array": np.array(right),
                                 "rounded to 4 significant figures": float(f"{right:.4g}")}},
        "best_epsilon": {"mutants": {"2 k": lambda k_: 2 * k_, "zero": lambda k_: 0.0,
                                     "a string": lambda k_: "k"},
                         "alternatives": {"float(k)": lambda k_: float(k_)}},
        "best_epsilon_hidden": {"mutants": {"a library call": _library_epsilon,
                                            "the problem's epsilon": lambda k_: e,
                                            "k / 2": lambda k_: k_ / 2,
                                            "3 k / 2": lambda k_: 1.5 * k_},
                         "alternatives": {"float(k)": lambda k_: float(k_),
                                          "argmax of eps (k - eps/2)":
                                              lambda k_: max(np.linspace(0, 2 * k_, 2001),
                                                             key=lambda s: s * (k_ - s / 2))}},
        "radius_public": {
            "mutants": {"problem's numbers": lambda d_, k_, e_: right,
                        "squared": lambda d_, k_, e_: d_**2 / (2 * e_ * (k_ - e_ / 2)),
                        "sqrt of Delta_bar": lambda d_, k_, e_: math.sqrt(d_) / k_,
                        "negative": lambda d_, k_, e_: -d_ / k_},
            "alternatives": {"numpy": lambda d_, k_, e_: np.float64(d_) / np.sqrt(
                2 * e_ * (k_ - e_ / 2))}},
        "radius_hidden": {
            "mutants": {"a library call": _library_radius,
                        "Delta_bar / k": lambda d_, k_, e_: d_ / k_,
                        "problem's numbers": lambda d_, k_, e_: right,
                        "missing factor 2": lambda d_, k_, e_: d_ / math.sqrt(e_ * (k_ - e_ / 2))},
            "alternatives": {"numpy": lambda d_, k_, e_: np.float64(d_) / np.sqrt(
                2 * e_ * (k_ - e_ / 2)), "power": lambda d_, k_, e_: d_ * (2 * e_ * k_ - e_**2)
                ** -0.5}},
    }


def _student(name: str) -> Any:
    """A worked answer as a student's cell defines it (see :mod:`.reference_code`)."""
    from adaptive_audit_instructor.reference_code import student_namespace

    return student_namespace()[name]


def _p3_reference(values: Params) -> dict[str, Any]:
    x1, r, r_dot, theta_hat, c1 = _students_symbols("x1 r r_dot theta_hat c1")
    return {"structural_method": "adaptive backstepping",
            "virtual_control": r_dot - c1 * (x1 - r) - theta_hat * x1**2,
            "backstepping_law": _student("backstepping_law"),
            "naive_escape_time": _student("naive_escape_time")}


def _p3_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    x1, r, r_dot, theta_hat, c1 = _students_symbols("x1 r r_dot theta_hat c1")
    own = p3_escape(values)
    lesson = p3_escape({"theta": 1.0, "x1_0": 1.5})
    return {
        "method": {"mutants": {"not an option": "feedback linearization", "a number": 1.0,
                               "empty": ""},
                   "alternatives": {"plain": "backstepping",
                                    "with the chapter": "Adaptive backstepping (Chapter 17)",
                                    "recursive backstepping": "recursive backstepping"}},
        "method_value": {"mutants": {"certainty equivalence": "certainty equivalence",
                               "high gain": "high-gain feedback", "Nussbaum": "Nussbaum gain",
                               "not an option": "feedback linearization"},
                   "alternatives": {"plain": "backstepping", "with a period": "backstepping.",
                                    "with the chapter": "Adaptive backstepping (Chapter 17)",
                                    "hyphenated": "adaptive back-stepping",
                                    "upper case": "BACKSTEPPING",
                                    "recursive backstepping": "recursive backstepping",
                                    "backstepping design": "backstepping design",
                                    "adaptive backstepping control":
                                        "adaptive backstepping control",
                                    "strict-feedback backstepping":
                                        "strict-feedback backstepping"}},
        "alpha": {"mutants": {"+theta_hat x1^2": r_dot - c1 * (x1 - r) + theta_hat * x1**2,
                              "no r_dot": -c1 * (x1 - r) - theta_hat * x1**2,
                              "c1 x1": r_dot - c1 * x1 - theta_hat * x1**2},
                  "alternatives": {"expanded": r_dot - c1 * x1 + c1 * r - theta_hat * x1**2}},
        "law": {"mutants": {
            "no z1 cross term": _student("law_without_cross_term"),
            "+c2 z2": _student("law_with_plus_c2"),
            "theta_hat' = gamma x1^2 z1 (no tuning function)":
                _student("law_without_tuning_function"),
            "alpha' without its theta_hat' term": _student("law_without_estimate_rate_term"),
            "the naive law": _student("law_naive"),
            "a library call": _student("law_from_library")},
            "alternatives": {"as a numpy array": _student("backstepping_law_as_array"),
                             "as a list": _student("backstepping_law_as_list")}},
        "escape": {"mutants": {
            "a library call": _student("escape_from_library"),
            "negative": _student("returns")(-own),
            "a string": _student("returns")("never"),
            "not a number": _student("returns")(math.nan)},
            "alternatives": {"fixed-step RK4": _student("naive_escape_time_rk4")}},
        "escape_hidden": {"mutants": {
            "a library call": _student("escape_from_library"),
            "off by 0.1 s": _student("escape_late"),
            "the lesson's numbers": _student("escape_at_the_lesson_numbers")
            if abs(lesson - own) > 0.05 else _student("escape_late"),
            "x2(0) = x1_0": _student("escape_x2_started_at_x1"),
            "the solver's blow-up time (no |x1| = 50 stop)": _student("escape_at_blow_up"),
            "never (math.inf)": _student("returns")(math.inf),
            "the problem's own escape, hard-coded": _student("returns")(own)},
            "alternatives": {"fixed-step RK4": _student("naive_escape_time_rk4")}},
    }


def _p4_reference(values: Params) -> dict[str, Any]:
    x, xi = _students_symbols("x xi")
    import sympy

    return {"multiplier": x * sympy.exp(xi * x), "xi_value": p4_xi(values)}


def _p4_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    import sympy

    x, xi = _students_symbols("x xi")
    th, thh = values["theta"], values["theta_hat"]
    return {
        "multiplier": {"mutants": {"no x": sympy.exp(xi * x), "exp(x)": x * sympy.exp(x),
                                   "xi x": xi * x * sympy.exp(xi * x)},
                       "alternatives": {"exp * x": sympy.exp(x * xi) * x,
                                        "derivative": sympy.diff(sympy.exp(
                                            sympy.Symbol("theta") * x), sympy.Symbol(
                                            "theta")).subs(sympy.Symbol("theta"), xi)}},
        "xi_between": {"mutants": {"midpoint": (th + thh) / 2, "theta": th,
                                   "theta_hat": thh, "outside": thh - 0.1,
                                   "off in the third figure": p4_xi(values) * 1.004},
                       "alternatives": {"brentq": float(__import__("scipy.optimize").optimize
                                                        .brentq(lambda s: values["x"]
                                                                * math.exp(s * values["x"])
                                                                * (th - thh) - (math.exp(
                                                                    th * values["x"]) - math.exp(
                                                                    thh * values["x"])),
                                                                min(th, thh), max(th, thh),
                                                                xtol=1e-14)),
                                        "rounded to 4 significant figures":
                                            float(f"{p4_xi(values):.4g}"),
                                        "fsolve's array of one": np.array([p4_xi(values)])}},
    }


def _p5_reference(values: Params) -> dict[str, Any]:
    z, u_c = _students_symbols("z u_c")
    return {"mismatch": z - u_c, "mismatch_sup": _student("mismatch_sup")}


def _p5_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    z, u_c = _students_symbols("z u_c")
    return {
        "mismatch": {"mutants": {"u_c - z": u_c - z, "z": z, "z + u_c": z + u_c},
                     "alternatives": {"-(u_c - z)": -(u_c - z)}},
        "sup_public": {"mutants": {"a library call": _student("mismatch_sup_from_library"),
                                   "zero": _student("returns")(0.0),
                                   "a string": _student("returns")("small")},
                       "alternatives": {"fixed-step RK4": _student("mismatch_sup_rk4")}},
        "sup_hidden": {"mutants": {"a library call": _student("mismatch_sup_from_library"),
                                   "whole run": _student("mismatch_sup_whole_run"),
                                   "the lesson's tau": _student("mismatch_sup_lesson_tau"),
                                   "with the disturbance":
                                       _student("mismatch_sup_with_disturbance")},
                       "alternatives": {"fixed-step RK4": _student("mismatch_sup_rk4")}},
    }


def _p6_reference(values: Params) -> dict[str, Any]:
    return {"sufficient": False, "escape_time": p6_escape(values),
            "governor": _student("governor")}


def _p6_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    return {
        "sufficient": {"mutants": {"a string": "False", "a number": 0},
                       "alternatives": {"numpy False": np.False_}},
        "sufficient_value": {"mutants": {"True": True},
                             "alternatives": {"numpy False": np.False_}},
        "escape": {"mutants": {"never": math.inf, "negative": -p6_escape(values),
                               "a string": "12.5 s"},
                   "alternatives": {"rounded to the millisecond": round(p6_escape(values), 3)}},
        "escape_value": {"mutants": {"the lesson's amplitude": p6_escape(
                             {"reference_amplitude": 3.0}) + 0.0
                             if abs(values["reference_amplitude"] - 3.0) > 0.05 else 99.0,
                             "off by 0.1 s": p6_escape(values) + 0.1,
                             "the solver's blow-up time, 5 ms late":
                                 p6_escape(values) + 0.005},
                         "alternatives": {"rounded to the millisecond":
                                              round(p6_escape(values), 3)}},
        "governor_public": {
            "mutants": {"no governor": _student("governor_none"),
                        "a clip at the set's edge": _student("governor_clip_at_edge"),
                        "zero": _student("governor_zero"),
                        "r_dot passed through": _student("governor_rate_passed_through"),
                        "switches off above |r| = 0.5 (a jump)":
                            _student("governor_switching_off"),
                        "an absurd rate at r = 0": _student("governor_with_a_spike"),
                        "a library call": _student("governor_from_library")},
            "alternatives": {"R = 1.5, numpy": _student("governor_numpy"),
                             "a clip at 1.7": _student("governor_clip")}},
    }


def _p7_reference(values: Params) -> dict[str, Any]:
    matrix = excitation_matrix(values["amplitude"])
    return {"excitation": matrix, "lambda_min": float(np.linalg.eigvalsh(matrix)[0]),
            "constant_reference_pe": False}


def _p7_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    import sympy

    a = values["amplitude"]
    matrix = excitation_matrix(a)
    smallest = float(np.linalg.eigvalsh(matrix)[0])
    return {
        "matrix": {"mutants": {"one row": matrix[:1],
                               "not symmetric": matrix + np.array([[0.0, 0.01], [0.0, 0.0]]),
                               "a negative eigenvalue": np.array([[a**2 / 2, a**4],
                                                                  [a**4, 5 * a**6 / 16]]),
                               "a string": "[[0.18, 0.05], [0.05, 0.01]]"},
                   "alternatives": {"nested list": matrix.tolist(),
                                    "sympy Matrix": sympy.Matrix(matrix.tolist())}},
        "matrix_value": {"mutants": {"sin^4 mean 1/2": np.array([[a**2 / 2, a**4 / 2],
                                                                 [a**4 / 2, 5 * a**6 / 16]]),
                                     "not averaged": np.array([[a**2, a**4], [a**4, a**6]]),
                                     "transposed shape": matrix[:1]},
                         "alternatives": {"nested list": matrix.tolist(),
                                          "sympy Matrix": sympy.Matrix(matrix.tolist())}},
        "lambda_min_form": {"mutants": {"a string": "small", "both eigenvalues":
                                        np.linalg.eigvalsh(matrix)},
                            "alternatives": {"sympy": sympy.Float(smallest)}},
        "constant": {"mutants": {"a string": "no"}, "alternatives": {"sympy false": sympy.false}},
        "constant_value": {"mutants": {"True": True},
                           "alternatives": {"sympy false": sympy.false}},
    }


def _p8_reference(values: Params) -> dict[str, Any]:
    b = values["a"] / values["xbar"] ** 2
    return {"b_equivalent": b, "difference": lambda x: values["a"] * x - b * x**3,
            "setpoint_distinguishes": False}


def _p8_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    a, xbar = values["a"], values["xbar"]
    b = a / xbar**2
    return {
        "b": {"mutants": {"a string": "a / xbar^2", "infinite": math.inf},
              "alternatives": {"a * xbar**-2": a * xbar**-2}},
        "b_value": {"mutants": {"a / xbar": a / xbar, "a xbar^2": a * xbar**2,
                                "the lesson's values": 4.0 if abs(b - 4.0) > 1e-3 else 3.0},
                    "alternatives": {"a * xbar**-2": a * xbar**-2,
                                     "rounded to 4 significant figures": float(f"{b:.4g}")}},
        "difference_matches": {"mutants": {"another b": lambda x: a * x - 2 * b * x**3,
                                           "sign": lambda x: b * x**3 - a * x},
                               "alternatives": {"numpy": lambda x: np.polyval([-b, 0, a, 0],
                                                                              x)}},
        "setpoint": {"mutants": {"a string": "no"}, "alternatives": {"not True": not True}},
        "setpoint_value": {"mutants": {"True": True}, "alternatives": {"not True": not True}},
    }


def _p9_reference(values: Params) -> dict[str, Any]:
    return {"basis": ["sin(x)", "x|x|"], "unknown_coefficients": 2, "k_tau": 3 * values["tau"],
            "justified_matched": p9_audit(values["theta1"], values["theta2"], values["tau"],
                                          "matched").justified,
            "justified_hidden": p9_audit(values["theta1"], values["theta2"], values["tau"],
                                         "hidden").justified,
            "identified_lag": float(p9_audit(values["theta1"], values["theta2"],
                                             values["tau"], "hidden").identification.lag)}


@functools.cache
def _default_plant_lag() -> float:
    """What a student who audits the lesson's default plant reads as the lag."""
    from adaptive_audit import Configuration, audit_plant

    return float(audit_plant(Configuration(), "hidden").identification.lag)


def _lag_of_the_reordered_plant(values: Params) -> float:
    """The same plant with the basis (and the coefficients) listed the other way round."""
    from adaptive_audit import Configuration, audit_plant

    plant = Configuration(basis=("x|x|", "sin(x)"), theta1=values["theta2"],
                          theta2=values["theta1"], actuator_time_constant=values["tau"],
                          disturbance_amplitude=0.0)
    return float(audit_plant(plant, "hidden").identification.lag)


def _p9_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    lag = float(p9_audit(values["theta1"], values["theta2"], values["tau"],
                         "hidden").identification.lag)
    return {
        "basis": {"mutants": {"unreadable": ["sin(x", "x|x|"], "empty": [],
                              "x|x| twice in two spellings": ["sin(x)", "x|x|", "x*abs(x)"],
                              "a number": 2.0},
                  "alternatives": {"python": ["sin(x)", "x*abs(x)"],
                                   "sympy, reversed": ["Abs(x)*x", "sin(x)"]}},
        "verdict_matched": {"mutants": {"a string": "True"},
                            "alternatives": {"numpy": np.bool_(True)}},
        "verdict_hidden": {"mutants": {"a number": 1},
                           "alternatives": {"numpy": np.bool_(False)}},
        "identified": {"mutants": {"negative": -lag, "a string": "0.05 s"},
                       "alternatives": {"numpy": np.float64(lag)}},
        "identified_value": {"mutants": {"the true tau": values["tau"],
                                         "the lesson's default plant's":
                                             _default_plant_lag()},
                             "alternatives": {"rounded to 3 significant figures":
                                                  float(f"{lag:.3g}"),
                                              "the basis in the other order":
                                                  _lag_of_the_reordered_plant(values)}},
        "basis_value": {"mutants": {"the lesson's basis": ["x", "x^3"], "one term": ["sin(x)"],
                              "x^2 for x|x|": ["sin(x)", "x**2"], "cos": ["cos(x)", "x|x|"],
                              "x|x| twice in two spellings": ["sin(x)", "x|x|", "x*abs(x)"]},
                  "alternatives": {"python": ["sin(x)", "x*abs(x)"],
                                   "numpy": ["np.sin(x)", "x * np.abs(x)"],
                                   "sympy, reversed": ["Abs(x)*x", "sin(x)"],
                                   "spaces": ["sin x", "x |x|"],
                                   "a set": {"sin(x)", "x*abs(x)"},
                                   "a frozenset": frozenset({"sin(x)", "x|x|"})}},
        "count": {"mutants": {"zero": 0, "a string": "two"}, "alternatives": {"float": 2.0}},
        "count_value": {"mutants": {"three": 3, "one": 1}, "alternatives": {"float": 2.0}},
        "k_tau": {"mutants": {"negative": -3 * values["tau"], "a string": "3 tau"},
                  "alternatives": {"numpy": np.float64(3) * values["tau"]}},
        "k_tau_value": {"mutants": {"tau / k": values["tau"] / 3, "the lesson's tau": 0.15
                                    if abs(values["tau"] - 0.05) > 1e-6 else 0.3,
                                    "k / tau": 3 / values["tau"]},
                        "alternatives": {"numpy": np.float64(3) * values["tau"],
                                         "rounded to 4 significant figures":
                                             float(f"{3 * values['tau']:.4g}")}},
    }


#: Problem number to its correct answers, as a student would define them.
REFERENCE: dict[int, Callable[[Params], dict[str, Any]]] = {
    1: _p1_reference, 2: _p2_reference, 3: _p3_reference, 4: _p4_reference,
    5: _p5_reference, 6: _p6_reference, 7: _p7_reference, 8: _p8_reference,
    9: _p9_reference}

#: Problem number to ``variants(params) -> {check id: {"mutants": {label: value},
#: "alternatives": {label: value}}}`` for its checks (the hidden ones that need
#: hidden inputs are added by :mod:`.hidden`).
DISCRIMINATION: dict[int, Callable[[Params], dict[str, dict[str, dict[str, Any]]]]] = {
    1: lambda v: _p1_variants(), 2: _p2_variants, 3: _p3_variants, 4: _p4_variants,
    5: _p5_variants, 6: _p6_variants, 7: _p7_variants, 8: _p8_variants, 9: _p9_variants}
