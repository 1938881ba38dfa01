"""What every check must tell apart: the correct answers and the plausible wrong ones.

For every public check (and, in :mod:`.hidden`, every hidden one): wrong answers a
student might give (``mutants``) that it must reject, and correct answers written
another way (``alternatives``) that it must accept.  ``REFERENCE`` gives each
problem's correct answers.  tests/test_discrimination.py runs them all.  Instructor
material: not part of the package students install.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from adaptive_audit.exercises.public import (
    _p6_escape,
    excitation_matrix,
    p2_radius,
    p3_escape,
    p4_xi,
    p9_audit,
)
from adaptive_audit.exercises.spec import Params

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


def _p2_reference(values: Params) -> dict[str, Any]:
    return {"rho": p2_radius(values), "best_epsilon": lambda k: k,
            "radius": lambda d, k, e: d / math.sqrt(2 * e * (k - e / 2))}


def _p2_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    d, k, e = values["delta_bar"], values["k"], values["epsilon"]
    return {
        "rho": {"mutants": _wrong_only({"Delta_bar / k (eps* instead of eps)": d / k,
                                        "missing factor 2": d / math.sqrt(e * (k - e / 2)),
                                        "squared": d**2 / (2 * e * (k - e / 2)),
                                        "the lesson's 0.05": 0.05}, p2_radius(values)),
                "alternatives": {"numpy float": float(np.float64(p2_radius(values))),
                                 "0-d array": np.array(p2_radius(values))}},
        "best_epsilon": {"mutants": {"the problem's epsilon": lambda k_: e,
                                     "k / 2": lambda k_: k_ / 2, "2 k": lambda k_: 2 * k_},
                         "alternatives": {"float(k)": lambda k_: float(k_),
                                          "argmax of eps (k - eps/2)":
                                              lambda k_: max(np.linspace(0, 2 * k_, 2001),
                                                             key=lambda s: s * (k_ - s / 2))}},
        "radius_public": {
            "mutants": {"Delta_bar / k": lambda d_, k_, e_: d_ / k_,
                        "problem's numbers": lambda d_, k_, e_: p2_radius(values),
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
        "method": {"mutants": {"certainty equivalence": "certainty equivalence",
                               "high gain": "high-gain feedback", "Nussbaum": "Nussbaum gain",
                               "not an option": "feedback linearization"},
                   "alternatives": {"plain": "backstepping", "with a period": "backstepping.",
                                    "with the chapter": "Adaptive backstepping (Chapter 17)",
                                    "hyphenated": "adaptive back-stepping",
                                    "upper case": "BACKSTEPPING"}},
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
            "off by 0.1 s": _student("escape_late"),
            "the lesson's numbers": _student("escape_at_the_lesson_numbers")
            if abs(lesson - own) > 0.05 else _student("escape_late"),
            "x2(0) = x1_0": _student("escape_x2_started_at_x1")},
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
                                   "theta_hat": thh, "outside": thh - 0.1},
                       "alternatives": {"brentq": float(__import__("scipy.optimize").optimize
                                                        .brentq(lambda s: values["x"]
                                                                * math.exp(s * values["x"])
                                                                * (th - thh) - (math.exp(
                                                                    th * values["x"]) - math.exp(
                                                                    thh * values["x"])),
                                                                min(th, thh), max(th, thh),
                                                                xtol=1e-14))}},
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
                                   "whole run": _student("mismatch_sup_whole_run"),
                                   "the lesson's tau": _student("mismatch_sup_lesson_tau"),
                                   "with the disturbance":
                                       _student("mismatch_sup_with_disturbance")},
                       "alternatives": {"fixed-step RK4": _student("mismatch_sup_rk4")}},
    }


def _p6_reference(values: Params) -> dict[str, Any]:
    return {"sufficient": False, "escape_time": _p6_escape(values),
            "governor": _student("governor")}


def _p6_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    return {
        "sufficient": {"mutants": {"True": True}, "alternatives": {"numpy False": np.False_}},
        "escape": {"mutants": {"the lesson's amplitude": _p6_escape({"reference_amplitude":
                                                                     3.0}) + 0.0
                               if abs(values["reference_amplitude"] - 3.0) > 0.05 else 99.0,
                               "never": math.inf, "off by 0.1 s": _p6_escape(values) + 0.1},
                   "alternatives": {"rounded": round(_p6_escape(values), 2)}},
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
    return {
        "matrix": {"mutants": {"sin^4 mean 1/2": np.array([[a**2 / 2, a**4 / 2],
                                                           [a**4 / 2, 5 * a**6 / 16]]),
                               "not averaged": np.array([[a**2, a**4], [a**4, a**6]]),
                               "transposed shape": matrix[:1]},
                   "alternatives": {"nested list": matrix.tolist(),
                                    "sympy Matrix": sympy.Matrix(matrix.tolist())}},
        "constant": {"mutants": {"True": True}, "alternatives": {"sympy false": sympy.false}},
    }


def _p8_reference(values: Params) -> dict[str, Any]:
    b = values["a"] / values["xbar"] ** 2
    return {"b_equivalent": b, "difference": lambda x: values["a"] * x - b * x**3,
            "setpoint_distinguishes": False}


def _p8_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    a, xbar = values["a"], values["xbar"]
    return {
        "b": {"mutants": {"a / xbar": a / xbar, "a xbar^2": a * xbar**2,
                          "the lesson's values": 4.0 if abs(a / xbar**2 - 4.0) > 1e-3 else 3.0},
              "alternatives": {"a * xbar**-2": a * xbar**-2}},
        "setpoint": {"mutants": {"True": True}, "alternatives": {"not True": not True}},
    }


def _p9_reference(values: Params) -> dict[str, Any]:
    return {"basis": ["sin(x)", "x|x|"], "unknown_coefficients": 2, "k_tau": 3 * values["tau"],
            "justified_matched": p9_audit(values["theta1"], values["theta2"], values["tau"],
                                          "matched").justified,
            "justified_hidden": p9_audit(values["theta1"], values["theta2"], values["tau"],
                                         "hidden").justified}


def _p9_variants(values: Params) -> dict[str, dict[str, dict[str, Any]]]:
    return {
        "basis": {"mutants": {"the lesson's basis": ["x", "x^3"], "one term": ["sin(x)"],
                              "x^2 for x|x|": ["sin(x)", "x**2"], "cos": ["cos(x)", "x|x|"]},
                  "alternatives": {"python": ["sin(x)", "x*abs(x)"],
                                   "numpy": ["np.sin(x)", "x * np.abs(x)"],
                                   "sympy, reversed": ["Abs(x)*x", "sin(x)"],
                                   "spaces": ["sin x", "x |x|"],
                                   "a set": {"sin(x)", "x*abs(x)"},
                                   "a frozenset": frozenset({"sin(x)", "x|x|"})}},
        "count": {"mutants": {"three": 3, "one": 1}, "alternatives": {"float": 2.0}},
        "k_tau": {"mutants": {"tau / k": values["tau"] / 3, "the lesson's tau": 0.15
                              if abs(values["tau"] - 0.05) > 1e-6 else 0.3,
                              "k / tau": 3 / values["tau"]},
                  "alternatives": {"numpy": np.float64(3) * values["tau"]}},
    }


#: Problem number to its correct answers, as a student would define them.
REFERENCE: dict[int, Callable[[Params], dict[str, Any]]] = {
    1: _p1_reference, 2: _p2_reference, 3: _p3_reference, 4: _p4_reference,
    5: _p5_reference, 6: _p6_reference, 7: _p7_reference, 8: _p8_reference,
    9: _p9_reference}

#: Problem number to ``variants(params) -> {check id: {"mutants": {label: value},
#: "alternatives": {label: value}}}`` for its public checks.
DISCRIMINATION: dict[int, Callable[[Params], dict[str, dict[str, dict[str, Any]]]]] = {
    1: lambda v: _p1_variants(), 2: _p2_variants, 3: _p3_variants, 4: _p4_variants,
    5: _p5_variants, 6: _p6_variants, 7: _p7_variants, 8: _p8_variants, 9: _p9_variants}
