"""Problem 3: unmatched uncertainty, and the backstepping law judged by a property.

A student's virtual control passes when it gives ``z1' = -c1 z1 + theta_tilde x1^2 + z2``
for every ``theta`` (:func:`p3_alpha_property`), and ``backstepping_law`` when
``V' + c1 z1^2 + c2 z2^2 = 0`` at every state for two true values of ``theta``
(:func:`backstepping_law_accept`).  The naive design's escape time is judged hidden.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from adaptive_audit.exercises.declarations import Params
from adaptive_audit.exercises.public.reading import parse_expression, read_pairs, symbols

__all__ = ["p3_alpha_property", "P3_PUBLIC_STATES", "backstepping_rate_gap",
           "backstepping_law_accept", "alpha_functions"]


def p3_alpha_property(datas: dict[str, Any], _: Params) -> tuple[bool, str]:
    """With ``x2 = alpha + z2``, ``z1' = -c1 z1 + theta_tilde x1^2 + z2`` for every ``theta``
    (``z1 = x1 - r``, ``x1' = x2 + theta x1^2``): the property Section 6 asks of alpha."""
    import sympy

    alpha = parse_expression(datas["virtual_control"])
    x1, r, r_dot, theta, theta_hat, c1, z2 = symbols("x1 r r_dot theta theta_hat c1 z2")
    z1 = x1 - r
    rest = sympy.simplify(sympy.expand(
        (alpha + z2 + theta * x1**2 - r_dot) - (-c1 * z1 + (theta - theta_hat) * x1**2 + z2)))
    if rest == 0:
        return True, "z1' = -c1 z1 + theta_tilde x1^2 + z2 with your alpha"
    names = sorted(s.name for s in rest.free_symbols)
    where = f"the part in {', '.join(names)}" if names else "a constant part"
    return False, f"with your alpha, z1' - (-c1 z1 + theta_tilde x1^2 + z2) keeps {where}"


#: Problem 3's public states: (x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma).
P3_PUBLIC_STATES = ((0.7, -0.3, 0.4, 0.2, 0.1, -0.05, 2.0, 2.0, 2.0),
                    (1.2, 0.5, -0.3, -0.1, 0.25, 0.1, 1.5, 3.0, 1.0),
                    (-0.8, 1.1, 1.3, 0.4, -0.2, 0.0, 2.5, 1.0, 4.0),
                    (0.3, 0.0, 0.0, 0.3, 0.0, 0.0, 1.0, 1.0, 0.5))


def alpha_functions(data: dict[str, Any]) -> Callable[..., tuple[float, ...]]:
    """The student's alpha and its partial derivatives in ``x1, theta_hat, r, r_dot``,
    as one numeric function of ``(x1, r, r_dot, theta_hat, c1)``."""
    import sympy

    alpha = parse_expression(data)
    names = symbols("x1 r r_dot theta_hat c1")
    x1, r, r_dot, theta_hat, _ = names
    parts = [alpha] + [sympy.diff(alpha, s) for s in (x1, theta_hat, r, r_dot)]
    return sympy.lambdify(names, parts, "math")  # type: ignore[no-any-return]


def backstepping_rate_gap(state: tuple[float, ...], u: float, theta_hat_dot: float,
                          theta: float, alpha: Callable[..., tuple[float, ...]]
                          ) -> tuple[float, float]:
    """``V' + c1 z1^2 + c2 z2^2`` of Problem 3 at ``state`` for a true ``theta``, and
    the size of the terms it sums (for a relative tolerance).

    ``V = z1^2/2 + z2^2/2 + (theta - theta_hat)^2/(2 gamma)``, ``z1 = x1 - r``,
    ``z2 = x2 - alpha`` with the student's ``alpha`` (:func:`alpha_functions`), along
    ``x1' = x2 + theta x1^2``, ``x2' = u``, ``theta_hat' = theta_hat_dot``; ``alpha'`` by
    the chain rule (Section 6).
    """
    x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma = state
    value, d_x1, d_theta_hat, d_r, d_r_dot = alpha(x1, r, r_dot, theta_hat, c1)
    z1 = x1 - r
    z2 = x2 - value
    alpha_dot = (d_x1 * (x2 + theta * x1**2) + d_theta_hat * theta_hat_dot + d_r * r_dot
                 + d_r_dot * r_ddot)
    terms = (z1 * (x2 + theta * x1**2 - r_dot), z2 * u, -z2 * alpha_dot,
             -(theta - theta_hat) * theta_hat_dot / gamma, c1 * z1**2, c2 * z2**2)
    return sum(terms), sum(abs(t) for t in terms)


def backstepping_law_accept(check_id: str, states: tuple[tuple[float, ...], ...],
                            thetas: tuple[float, float]
                            ) -> Callable[[dict[str, Any], Params], tuple[bool, str]]:
    """A property check of Problem 3's law with the student's own alpha:
    ``V' = -c1 z1^2 - c2 z2^2`` at ``states`` for both true ``thetas``; a failure
    names the kind of term that remains."""
    def accept(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
        data = datas["backstepping_law"]
        if data.get("type") != "function":
            return False, "`backstepping_law` is not a function"
        outputs = data["value"].get(check_id)
        if outputs == "not attempted":
            return None, "`backstepping_law` is not attempted"  # type: ignore[return-value]
        if datas["virtual_control"].get("type") != "expression":
            return False, "`virtual_control` is not a sympy expression, and z2 = x2 - alpha " \
                          "needs it"
        alpha = alpha_functions(datas["virtual_control"])
        pairs, why = read_pairs(outputs, "backstepping_law", states)
        if pairs is None:
            return False, why
        wrong = []
        for state, (u, rate) in zip(states, pairs):
            gaps = [backstepping_rate_gap(state, u, rate, theta, alpha) for theta in thetas]
            if all(abs(g) <= 1e-8 * (1 + size) for g, size in gaps):
                continue
            depends = abs(gaps[0][0] - gaps[1][0]) > 1e-8 * (1 + gaps[0][1] + gaps[1][1])
            wrong.append((state, "a theta_tilde term remains (look at theta_hat_dot and the "
                                 "theta_hat_dot part of alpha')" if depends else
                          "a term without theta remains (look at your alpha first, then at "
                          "u: the z1 z2 cross term, -c2 z2, the r_dot and r_ddot parts of "
                          "alpha')"))
        if not wrong:
            return True, f"V' = -c1 z1^2 - c2 z2^2 at all {len(states)} states"
        state, what = wrong[0]
        return False, (f"V' + c1 z1^2 + c2 z2^2 is not zero at {len(wrong)} of {len(states)} "
                       f"states, e.g. backstepping_law{tuple(state)}: {what}")
    return accept
