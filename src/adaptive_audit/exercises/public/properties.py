"""Problems 4, 5 and 8: checks by property and consistency, with no reference value.

Problem 4's multiplier is judged as the derivative it is (central differences of
``f(x, theta) = exp(theta x)`` in ``theta``) and its point ``xi`` by the mean-value
identity with that multiplier; Problem 5's mismatch by the plant it must rebuild;
Problem 8's ``difference`` by its agreement with the student's own ``b_equivalent``.
Every value is judged by the hidden checks.
"""

from __future__ import annotations

import math
from typing import Any

from adaptive_audit.exercises.declarations import Params
from adaptive_audit.exercises.public.forms import read_number
from adaptive_audit.exercises.public.reading import function_outputs, parse_expression, symbols

__all__ = ["p4_identity", "p4_derivative", "P4_POINTS", "p5_mismatch_property",
           "P8_POINTS", "p8_consistency"]


# -- Problem 4: nonlinear parameterization (Section 7) ---------------------------------------

#: Where Problem 4's multiplier is compared with the derivative: (x, xi).
P4_POINTS = ((0.5, 1.3), (-0.7, 2.1), (1.2, -0.4), (0.25, 0.0))


def p4_derivative(datas: dict[str, Any], _: Params) -> tuple[bool, str]:
    """``m(x, xi)`` equals ``d/dtheta exp(theta x)`` at ``theta = xi``, by central
    differences (step 1e-5, relative error below 1e-7) at :data:`P4_POINTS`."""
    import sympy

    expression = parse_expression(datas["multiplier"])
    x, xi = symbols("x xi")
    extra = sorted(s.name for s in expression.free_symbols - {x, xi})
    if extra:
        return False, f"`multiplier` uses {', '.join(extra)}; allowed: x, xi"
    m = sympy.lambdify((x, xi), expression, "math")
    step = 1e-5
    wrong = []
    for point, at in P4_POINTS:
        slope = (math.exp((at + step) * point) - math.exp((at - step) * point)) / (2 * step)
        got = complex(m(point, at))
        if abs(got.imag) > 0 or not abs(got.real - slope) <= 1e-7 * (1 + abs(slope)):
            wrong.append(f"x = {point:g}, xi = {at:g}")
    if wrong:
        return False, (f"`multiplier` is not the theta-derivative of exp(theta x) at "
                       f"{len(wrong)} of {len(P4_POINTS)} points (e.g. {wrong[0]})")
    return True, "`multiplier` is d/dtheta exp(theta x) at theta = xi"


def p4_identity(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    """The mean-value identity with the student's own multiplier holds at a point within
    their ``xi`` rounded to its declared precision, and ``xi`` lies between the values.

    ``f(x, theta) - f(x, theta_hat) = m(x, xi) (theta - theta_hat)`` with ``f = exp``
    from the statement and ``m`` the student's: consistency between two answers, with
    no multiplier of its own.  The identity holds somewhere in ``xi (1 -+ rel)`` where
    the two sides' difference changes sign over it.  A pass or a fail, no direction.
    """
    import sympy

    from adaptive_audit.exercises.catalog import public_problems

    xi = read_number(datas["xi_value"])
    if xi is None:
        return False, "`xi_value` must be a finite number"
    x, theta, theta_hat = values["x"], values["theta"], values["theta_hat"]
    low, high = sorted((theta_hat, theta))
    if not low < xi < high:
        return False, "`xi_value` must lie strictly between theta_hat and theta"
    if datas["multiplier"].get("type") != "expression":
        return False, "`multiplier` must be a sympy expression for the identity"
    m = sympy.lambdify(symbols("x xi"), parse_expression(datas["multiplier"]), "math")
    answer = next(p for p in public_problems() if p.number == 4).answer("xi_value")
    rel, tolerance = answer.tolerance or (1e-9, 0.0)
    left = math.exp(theta * x) - math.exp(theta_hat * x)

    def gap(s: float) -> float:
        return float(m(x, s)) * (theta - theta_hat) - left
    width = tolerance + rel * abs(xi)
    if gap(xi - width) * gap(xi + width) <= 0:
        return True, "the identity holds at your xi with your multiplier"
    return False, ("the mean-value identity with your multiplier does not hold at your xi "
                   "(to its stated precision)")


# -- Problem 5: the hidden actuator (Section 11) ---------------------------------------------


def p5_mismatch_property(datas: dict[str, Any], _: Params) -> tuple[bool, str]:
    """The nominal model with the student's mismatch rebuilds the plant:
    ``f(x) + u_c + Delta_a = f(x) + z``."""
    import sympy

    mismatch = parse_expression(datas["mismatch"])
    z, u_c = symbols("z u_c")
    extra = sorted(s.name for s in mismatch.free_symbols - {z, u_c})
    if extra:
        return False, f"`mismatch` uses {', '.join(extra)}; allowed: z, u_c"
    if sympy.simplify(u_c + mismatch - z) == 0:
        return True, "x' = f(x) + u_c + Delta_a is the plant with your Delta_a"
    return False, "with your Delta_a, f(x) + u_c + Delta_a is not the plant's f(x) + z"


# -- Problem 8: indistinguishability (Section 8) ---------------------------------------------

#: Where Problem 8's public check compares ``difference`` with ``a x - b x^3``.
P8_POINTS = (0.3, -1.1, 2.0)


def p8_consistency(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    """``difference(x) = a x - b x^3`` with the student's own ``b_equivalent`` (the
    statement's definition), at :data:`P8_POINTS`: consistency, not the value of b."""
    b = read_number(datas["b_equivalent"])
    if b is None:
        return False, "`b_equivalent` must be a finite number for this comparison"
    outputs, verdict = function_outputs(datas, "difference", "difference_matches",
                                        len(P8_POINTS))
    if outputs is None:
        return verdict  # type: ignore[return-value]
    for point, out in zip(P8_POINTS, outputs):
        got = read_number(out) if out.get("status") == "ok" else None
        if got is None:
            return False, f"difference({point!r}) did not return a finite number"
        want = values["a"] * point - b * point**3
        if abs(got - want) > 1e-9 * (1 + abs(want)):
            return False, f"difference({point!r}) is not a x - b x^3 with your b_equivalent"
    return True, "difference(x) = a x - b x^3 with your b_equivalent"
