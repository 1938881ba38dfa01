"""How the public checks judge: their inputs, properties and computed references.

:mod:`~adaptive_audit.exercises.catalog` declares what each check judges; this package
says how, as functions of the problem's parameters: a property of the answer where
one exists (Problem 3's ``V'``, Problem 4's mean-value identity, Problem 6's governed
loop), else a reference computed from the variant's parameters by the lesson's
formula or the library's experiment, never a stored value.
:func:`adaptive_audit.exercises.problems` joins the two.  It is what a student's
``check()`` cells run; the hidden checks, their inputs and the declared mutants are
the instructor's (the separate ``adaptive_audit_instructor`` package, see
:func:`adaptive_audit.exercises.instructor_module`).  The grader's sandbox leaves this
package out of the package a submission's kernel sees, as it leaves out the grader.

One module per group of problems: :mod:`.lyapunov` (Problems 1 and 2),
:mod:`.backstepping` (3), :mod:`.references` (4, 5, 7 and 9: references by formula or
experiment), :mod:`.governor` (6), and :mod:`.reading` (reading extracted answers);
:data:`PUBLIC_KEY` joins them to the catalog's checks.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from adaptive_audit.exercises.public.backstepping import (
    P3_PUBLIC_STATES,
    backstepping_law_accept,
    backstepping_rate_gap,
    p3_alpha,
    p3_escape,
)
from adaptive_audit.exercises.public.governor import (
    governor_accept,
    governor_inputs,
    p6_escape,
    rbf_run,
)
from adaptive_audit.exercises.public.lyapunov import (
    lyapunov_rate,
    p1_control,
    p1_law,
    p1_law_diagnosis,
    p2_public_inputs,
    p2_radius,
)
from adaptive_audit.exercises.public.reading import parse_expression
from adaptive_audit.exercises.public.references import (
    excitation_matrix,
    mismatch_sup,
    p4_identity,
    p4_multiplier,
    p4_xi,
    p5_mismatch,
    p9_audit,
)

__all__ = ["PUBLIC_KEY", "excitation_matrix", "lyapunov_rate", "parse_expression",
           "mismatch_sup", "p9_audit", "p2_radius", "p3_escape", "p4_xi",
           "backstepping_rate_gap", "backstepping_law_accept", "governor_inputs",
           "governor_accept", "rbf_run"]

#: The instructor's package imports Problem 6's escape time under this name.
_p6_escape = p6_escape

#: ``inputs``, ``accept``, ``diagnose``), as :class:`~adaptive_audit.exercises.spec.Check`
#: takes them.
PUBLIC_KEY: dict[int, dict[str, dict[str, Callable[..., Any]]]] = {
    1: {"control": {"expected": p1_control},
        "law1": {"expected": p1_law(1), "diagnose": p1_law_diagnosis(1)},
        "law2": {"expected": p1_law(2), "diagnose": p1_law_diagnosis(2)}},
    2: {"rho": {"expected": p2_radius},
        "best_epsilon": {"expected": lambda v: [v["k"], 1.5 * v["k"]],
                         "inputs": lambda v: [(v["k"],), (1.5 * v["k"],)]},
        "radius_public": {
            "expected": lambda v: [p2_radius(dict(zip(("delta_bar", "k", "epsilon"), a)))
                                   for a in p2_public_inputs(v)],
            "inputs": p2_public_inputs}},
    3: {"method": {"expected": lambda v: "backstepping"},
        "alpha": {"expected": lambda v: p3_alpha()},
        "law": {"inputs": lambda v: list(P3_PUBLIC_STATES),
                "accept": backstepping_law_accept("law", P3_PUBLIC_STATES, (0.5, -0.7))},
        "escape": {"inputs": lambda v: [(v["theta"], v["x1_0"])],
                   "expected": lambda v: [p3_escape(v)]}},
    4: {"multiplier": {"expected": lambda v: p4_multiplier()},
        "xi_between": {"accept": p4_identity}},
    5: {"mismatch": {"expected": lambda v: p5_mismatch()},
        "sup_public": {"expected": lambda v: [mismatch_sup(v["tau"])],
                       "inputs": lambda v: [(v["tau"],)]}},
    6: {"sufficient": {"expected": lambda v: False},
        "escape": {"expected": p6_escape},
        "governor_public": {
            "inputs": lambda v: governor_inputs(((v["reference_amplitude"], 0.5),)),
            "accept": governor_accept("governor_public",
                                      lambda v: ((v["reference_amplitude"], 0.5),))}},
    7: {"matrix": {"expected": lambda v: excitation_matrix(v["amplitude"])},
        "constant": {"expected": lambda v: False}},
    8: {"b": {"expected": lambda v: v["a"] / v["xbar"] ** 2},
        "setpoint": {"expected": lambda v: False}},
    9: {"basis": {"expected": lambda v: ("sin(x)", "x|x|")},
        "count": {"expected": lambda v: 2.0},
        "k_tau": {"expected": lambda v: 3.0 * v["tau"]}},
}
