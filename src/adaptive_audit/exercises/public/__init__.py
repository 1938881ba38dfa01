"""How the public checks judge: their inputs, and the properties and forms they check.

:mod:`~adaptive_audit.exercises.catalog` declares what each check judges; this package
says how, as functions of the problem's parameters: a property of the answer where
one can be checked without its value (Problem 1's error equation and ``V'``, Problem
3's ``z1'`` and ``V'``, Problem 4's derivative and mean-value identity, Problem 5's
plant, Problem 6's governed loop, Problem 2's scaling), else its form alone
(:mod:`.forms`).  No expected value and no reference formula is here: the values are
judged by the instructor's hidden checks.
:func:`adaptive_audit.exercises.problems` joins the two.  It is what a student's
``check()`` cells run; the hidden checks, their inputs and the declared mutants are
the instructor's (the separate ``adaptive_audit_instructor`` package, see
:func:`adaptive_audit.exercises.instructor_module`).  The grader's sandbox leaves this
package out of the package a submission's kernel sees, as it leaves out the grader.

One module per group of problems: :mod:`.lyapunov` (Problems 1 and 2),
:mod:`.backstepping` (3), :mod:`.properties` (4, 5 and 8), :mod:`.governor` (6),
:mod:`.forms` (the form checks) and :mod:`.reading` (reading extracted answers);
:data:`PUBLIC_KEY` joins them to the catalog's checks.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from adaptive_audit.exercises.declarations import Params
from adaptive_audit.exercises.public.backstepping import (
    P3_PUBLIC_STATES,
    alpha_functions,
    backstepping_law_accept,
    backstepping_rate_gap,
    p3_alpha_property,
)
from adaptive_audit.exercises.public.forms import (
    array_form,
    boolean_form,
    choice_form,
    function_form,
    number_form,
    read_number,
    set_form,
)
from adaptive_audit.exercises.public.governor import governor_accept, governor_inputs
from adaptive_audit.exercises.public.lyapunov import (
    lyapunov_rate,
    p1_error_equation,
    p1_law_property,
    p2_public_inputs,
    p2_radius_scaling,
)
from adaptive_audit.exercises.public.properties import (
    P8_POINTS,
    p4_derivative,
    p4_identity,
    p5_mismatch_property,
    p8_consistency,
)
from adaptive_audit.exercises.public.reading import function_outputs, parse_expression

__all__ = ["PUBLIC_KEY", "function_outputs", "lyapunov_rate", "parse_expression", "read_number",
           "backstepping_rate_gap", "backstepping_law_accept", "alpha_functions",
           "governor_inputs", "governor_accept", "function_form", "number_form"]


def _best_epsilon_form(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    """best_epsilon(k) is a finite weight inside Young's range (0, 2 k) at each input."""
    ok, message = function_form("best_epsilon", "best_epsilon", positive=True)(datas, values)
    if not ok:
        return ok, message
    gains = (values["k"], 1.5 * values["k"])
    for gain, out in zip(gains, datas["best_epsilon"]["value"]["best_epsilon"]):
        if not read_number(out) < 2 * gain:  # type: ignore[operator]
            return False, f"best_epsilon({gain:g}) is not inside (0, 2 k)"
    return True, "`best_epsilon` returns a weight inside (0, 2 k); its values are judged " \
                 "after submission"


#: Problem number to check id to the check's judging functions (``inputs``, ``accept``),
#: as :class:`~adaptive_audit.exercises.spec.Check` takes them.  Properties and forms
#: only: no ``expected`` value, so nothing here is an answer.
PUBLIC_KEY: dict[int, dict[str, dict[str, Callable[..., Any]]]] = {
    1: {"control": {"accept": p1_error_equation},
        "law1": {"accept": p1_law_property(1)},
        "law2": {"accept": p1_law_property(2)}},
    2: {"rho": {"accept": number_form("rho", positive=True)},
        "best_epsilon": {"inputs": lambda v: [(v["k"],), (1.5 * v["k"],)],
                         "accept": _best_epsilon_form},
        "radius_public": {"inputs": p2_public_inputs, "accept": p2_radius_scaling}},
    3: {"method": {"accept": choice_form(3, "structural_method")},
        "alpha": {"accept": p3_alpha_property},
        "law": {"inputs": lambda v: list(P3_PUBLIC_STATES),
                "accept": backstepping_law_accept("law", P3_PUBLIC_STATES, (0.5, -0.7))},
        "escape": {"inputs": lambda v: [(v["theta"], v["x1_0"])],
                   "accept": function_form("naive_escape_time", "escape", positive=True,
                                           never=True)}},
    4: {"multiplier": {"accept": p4_derivative},
        "xi_between": {"accept": p4_identity}},
    5: {"mismatch": {"accept": p5_mismatch_property},
        "sup_public": {"inputs": lambda v: [(v["tau"],)],
                       "accept": function_form("mismatch_sup", "sup_public", positive=True)}},
    6: {"sufficient": {"accept": boolean_form("sufficient")},
        "escape": {"accept": number_form("escape_time", positive=True)},
        "governor_public": {
            "inputs": lambda v: governor_inputs(((v["reference_amplitude"], 0.5),)),
            "accept": governor_accept("governor_public",
                                      lambda v: ((v["reference_amplitude"], 0.5),))}},
    7: {"matrix": {"accept": array_form("excitation", (2, 2), symmetric=True)},
        "lambda_min_form": {"accept": number_form("lambda_min")},
        "constant": {"accept": boolean_form("constant_reference_pe")}},
    8: {"b": {"accept": number_form("b_equivalent")},
        "difference_matches": {"inputs": lambda v: [(x,) for x in P8_POINTS],
                               "accept": p8_consistency},
        "setpoint": {"accept": boolean_form("setpoint_distinguishes")}},
    9: {"basis": {"accept": set_form("basis")},
        "count": {"accept": number_form("unknown_coefficients", positive=True)},
        "k_tau": {"accept": number_form("k_tau", positive=True)},
        "identified": {"accept": number_form("identified_lag", positive=True)},
        "verdict_matched": {"accept": boolean_form("justified_matched")},
        "verdict_hidden": {"accept": boolean_form("justified_hidden")}},
}
