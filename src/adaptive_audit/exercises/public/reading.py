"""Reading extracted answers for the public checks: expressions, symbols, value pairs."""

from __future__ import annotations

from typing import Any

from adaptive_audit.exercises.expressions import parse_srepr

__all__ = ["parse_expression", "symbols", "read_pairs", "function_outputs"]


def parse_expression(data: dict[str, Any]) -> Any:
    """The sympy expression of an extracted answer (a number becomes a constant)."""
    import sympy

    if data.get("type") == "number":
        return sympy.Float(data["value"])
    if data.get("type") != "expression":
        raise ValueError(f"expected a sympy expression, got {data.get('type')}")
    expression = parse_srepr(data["value"])
    return expression.xreplace({s: sympy.Symbol(s.name) for s in expression.free_symbols})


def function_outputs(datas: dict[str, Any], name: str, check_id: str, count: int
                     ) -> tuple[list[dict[str, Any]] | None, tuple[bool | None, str]]:
    """The outputs of the function answer ``name`` on ``check_id``'s ``count`` inputs.

    ``(outputs, (True, ""))``, or ``(None, verdict)`` with the verdict that ends the
    check: not a function, not attempted (``None``), or not evaluated on every input.
    """
    data = datas[name]
    if data.get("type") != "function":
        return None, (False, f"`{name}` is not a function")
    outputs = data["value"].get(check_id)
    if outputs == "not attempted":
        return None, (None, f"`{name}` is not attempted")
    if not isinstance(outputs, list) or len(outputs) != count:
        return None, (False, f"`{name}` was not evaluated on every input")
    return outputs, (True, "")


def symbols(names: str) -> Any:
    import sympy

    return sympy.symbols(names)



def read_pairs(outputs: Any, name: str, states: tuple[tuple[float, ...], ...]
           ) -> tuple[list[tuple[float, float]] | None, str]:
    """The student's (u, theta_hat_dot) at each state, or why they cannot be read."""
    if not isinstance(outputs, list) or len(outputs) != len(states):
        return None, f"`{name}` was not evaluated on every state"
    pairs = []
    for state, out in zip(states, outputs):
        call = f"{name}{tuple(state)}"
        if out.get("status") != "ok":
            return None, f"{call} raised {out.get('value')}"
        values = out.get("value")
        if out.get("type") != "array" or len(values) != 2 or \
                any(isinstance(v, str) for v in values):
            return None, f"{call} did not return two finite numbers (u, theta_hat_dot)"
        pairs.append((float(values[0]), float(values[1])))
    return pairs, ""
