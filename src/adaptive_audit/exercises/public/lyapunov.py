"""Problems 1 and 2: the exact cancellation of Section 4 and the ultimate bound of Section 5.

The references are the lesson's formulas: the certainty-equivalence control and the
gradient laws (Problem 1, with ``V'`` computed by sympy to diagnose a wrong law) and
Young's-inequality radius ``rho`` (Problem 2).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from adaptive_audit.exercises.declarations import Params
from adaptive_audit.exercises.public.reading import parse_expression, symbols

__all__ = ["p1_control", "p1_law", "p1_law_diagnosis", "lyapunov_rate", "p2_radius",
           "p2_public_inputs"]


# -- Problem 1: exact cancellation (Section 4) ----------------------------------------------


def p1_control(_: Params) -> Any:
    x, r, r_dot, k, t1h, t2h = symbols("x r r_dot k theta1_hat theta2_hat")
    return r_dot - k * (x - r) - t1h * x - t2h * x**3


def p1_law(index: int) -> Callable[[Params], Any]:
    def expected(_: Params) -> Any:
        x, r, gamma = symbols(f"x r gamma{index}")
        return gamma * x ** (1 if index == 1 else 3) * (x - r)
    return expected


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



def p1_law_diagnosis(index: int) -> Callable[[dict[str, Any], Params], str | None]:
    """What a wrong adaptation law leaves in V': a theta_tilde term, named."""
    def diagnose(datas: dict[str, Any], _: Params) -> str | None:
        import sympy

        law = parse_expression(datas[f"theta{index}_hat_dot"])
        laws = [p1_law(1)({}), p1_law(2)({})]
        laws[index - 1] = law
        x, r, k = symbols("x r k")
        rest = sympy.expand(lyapunov_rate(p1_control({}), *laws) + k * (x - r) ** 2)
        if rest.has(sympy.Symbol(f"theta{index}")):
            return f"with it, V' still holds a theta{index}_tilde term"
        return None
    return diagnose



# -- Problem 2: the ultimate bound (Section 5) -----------------------------------------------


def p2_radius(values: Params) -> float:
    from adaptive_audit.metrics import ultimate_bound_radius

    return ultimate_bound_radius(values["delta_bar"], values["k"], values["epsilon"])


def p2_public_inputs(values: Params) -> list[tuple[float, float, float]]:
    """The problem's own values, and two with epsilon away from k."""
    return [(values["delta_bar"], values["k"], values["epsilon"]), (0.1, 3.0, 1.0),
            (0.4, 6.0, 9.0)]
