"""Problems 1 and 2: the exact cancellation of Section 4 and the ultimate bound of Section 5.

Judged by properties, never by a reference answer: Problem 1's control must give the
error equation ``e' = -k e + theta_tilde^T phi`` and each adaptation law must remove its
``theta_tilde`` term from ``V'`` (sympy, for every ``theta``); Problem 2's ``radius`` must
scale as a radius does (with ``Delta_bar``, and inversely with the rates ``k`` and
``epsilon``).  The values are judged by the hidden checks.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from adaptive_audit.exercises.declarations import Params
from adaptive_audit.exercises.public.forms import read_number
from adaptive_audit.exercises.public.reading import function_outputs, parse_expression, symbols

__all__ = ["lyapunov_rate", "p1_error_equation", "p1_law_property", "p2_public_inputs",
           "p2_radius_scaling"]


# -- Problem 1: exact cancellation (Section 4) ----------------------------------------------


def lyapunov_rate(u: Any, law1: Any, law2: Any) -> Any:
    """``V'`` of Problem 1 for a control ``u`` and adaptation laws, simplified.

    ``V = e^2/2 + theta_tilde_1^2/(2 gamma1) + theta_tilde_2^2/(2 gamma2)`` along
    ``x' = theta1 x + theta2 x^3 + u`` with ``e = x - r``.
    """
    import sympy

    x, r, r_dot, t1, t2, t1h, t2h, g1, g2 = symbols(
        "x r r_dot theta1 theta2 theta1_hat theta2_hat gamma1 gamma2")
    e = x - r
    e_dot = t1 * x + t2 * x**3 + u - r_dot
    return sympy.simplify(sympy.expand(e * e_dot - (t1 - t1h) * law1 / g1
                                       - (t2 - t2h) * law2 / g2))


def _involved(expression: Any) -> str:
    names = sorted(s.name for s in expression.free_symbols)
    return f"the part in {', '.join(names)}" if names else "a constant part"


def p1_error_equation(datas: dict[str, Any], _: Params) -> tuple[bool, str]:
    """With the student's ``u``, ``e' - (-k e + theta_tilde^T phi)`` vanishes for every
    ``theta`` (``x' = theta1 x + theta2 x^3 + u``, ``e = x - r``, ``phi = [x, x^3]``)."""
    import sympy

    u = parse_expression(datas["u"])
    x, r, r_dot, k, t1, t2, t1h, t2h = symbols(
        "x r r_dot k theta1 theta2 theta1_hat theta2_hat")
    e = x - r
    rest = sympy.simplify(sympy.expand(
        (t1 * x + t2 * x**3 + u - r_dot) - (-k * e + (t1 - t1h) * x + (t2 - t2h) * x**3)))
    if rest == 0:
        return True, "e' = -k e + theta_tilde^T phi with your u"
    return False, f"with your u, e' - (-k e + theta_tilde^T phi) keeps {_involved(rest)}"


def p1_law_property(index: int) -> Callable[[dict[str, Any], Params], tuple[bool, str]]:
    """The ``theta_tilde_index`` terms of ``V'`` vanish with the student's law.

    Along ``e' = -k e + theta_tilde^T phi`` (what the control is asked to give),
    ``V' = -k e^2 + sum_i theta_tilde_i (phi_i e - theta_i_hat' / gamma_i)``; the check
    asks that the ``index`` coefficient vanish identically.
    """
    def accept(datas: dict[str, Any], _: Params) -> tuple[bool, str]:
        import sympy

        law = parse_expression(datas[f"theta{index}_hat_dot"])
        x, r, gamma = symbols(f"x r gamma{index}")
        regressor = x if index == 1 else x**3
        rest = sympy.simplify(sympy.expand(regressor * (x - r) - law / gamma))
        if rest == 0:
            return True, f"V' keeps no theta{index}_tilde term"
        return False, (f"with it, V' still holds a theta{index}_tilde term "
                       f"({_involved(rest)} of its coefficient does not cancel)")
    return accept


# -- Problem 2: the ultimate bound (Section 5) -----------------------------------------------


def p2_public_inputs(values: Params) -> list[tuple[float, float, float]]:
    """The problem's own values, then the same with ``Delta_bar`` doubled, and with
    ``k`` and ``epsilon`` doubled together."""
    d, k, e = values["delta_bar"], values["k"], values["epsilon"]
    return [(d, k, e), (2 * d, k, e), (d, 2 * k, 2 * e)]


def p2_radius_scaling(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    """``radius`` is positive, proportional to ``Delta_bar`` and halves when the rates
    ``k`` and ``epsilon`` double: ``Delta`` has the units of ``e`` per second, so a
    radius in ``e`` is ``Delta_bar`` over a rate.  A dimension check: it holds no value."""
    inputs = p2_public_inputs(values)
    outputs, verdict = function_outputs(datas, "radius", "radius_public", len(inputs))
    if outputs is None:
        return verdict  # type: ignore[return-value]
    got = []
    for arguments, out in zip(inputs, outputs):
        call = f"radius{tuple(round(a, 6) for a in arguments)}"
        if out.get("status") != "ok":
            return False, f"{call} raised {out.get('value')}"
        number = read_number(out)
        if number is None or not number > 0:
            return False, f"{call} did not return a positive finite number"
        got.append(number)
    base, doubled, faster = got
    if abs(doubled - 2 * base) > 1e-9 * base:
        return False, "`radius` is not proportional to delta_bar (double the bound, double " \
                      "the radius)"
    if abs(faster - base / 2) > 1e-9 * base:
        return False, "`radius` does not halve when k and epsilon double (Delta_bar is a " \
                      "rate of e, so the radius is Delta_bar over a rate)"
    return True, "`radius` scales as a radius should; its values are judged after submission"
