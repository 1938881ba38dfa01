"""Reading sympy expressions and basis terms safely, and comparing them.

Extracted expressions arrive as ``srepr`` text and basis terms as strings a student
typed; both are rebuilt from sympy's own constructors only (:func:`parse_srepr`,
:func:`parse_term`), never evaluated as Python, and compared by
:func:`same_expression`.
"""

from __future__ import annotations

import re
from typing import Any

__all__ = ["parse_srepr", "parse_term", "same_expression", "MAX_EXPRESSION_OPS",
           "MAX_EXPONENT"]

_SREPR_NAMES = ("Symbol", "Integer", "Rational", "Float", "Add", "Mul", "Pow", "exp", "log",
                "sin", "cos", "tan", "tanh", "Abs", "sign", "sqrt", "Half", "One", "Zero",
                "NegativeOne", "pi", "E", "Exp1", "Pi", "Dummy", "Function",
                "AppliedUndef", "Derivative", "Tuple")
_SREPR_TOKEN = re.compile(r"\s*(?:[A-Za-z_][A-Za-z_0-9]*|'[^'\\]*'|\d+(?:\.\d*)?(?:e[-+]?\d+)?"
                          r"|[(),=+\-])")


def parse_srepr(text: str) -> Any:
    """Rebuild a sympy expression from ``srepr`` text, allowing only sympy constructors.

    Raises
    ------
    ValueError
        If the text holds anything but sympy's own constructors, strings and numbers.
    """
    import sympy

    if len(text) > 20_000:
        raise ValueError("expression too long")
    position = 0
    while position < len(text):
        match = _SREPR_TOKEN.match(text, position)
        if not match:
            raise ValueError(f"not an expression at {text[position:position + 20]!r}")
        token = match.group().strip()
        if token[:1].isalpha() or token[:1] == "_":
            allowed = set(_SREPR_NAMES) | {"real", "positive", "integer", "True", "False",
                                           "precision", "commutative", "nonzero",
                                           "negative", "nonnegative", "finite"}
            if token not in allowed:
                raise ValueError(f"`{token}` is not allowed in an expression")
        position = match.end()
    names = {name: getattr(sympy, name) for name in _SREPR_NAMES if hasattr(sympy, name)}
    names.update({"True": True, "False": False})
    # built without evaluation first, so that no arithmetic runs before the size guard
    # (``Pow(Integer(3), Integer(10**8))`` would compute for minutes)
    with sympy.evaluate(False):
        unevaluated = eval(text, {"__builtins__": {}}, names)
    if isinstance(unevaluated, sympy.Basic) and _too_large(unevaluated):
        raise ValueError("the expression is too large to judge; simplify it first")
    return eval(text, {"__builtins__": {}}, names)


#: Largest expression the comparison expands: operations, and powers' exponents.
MAX_EXPRESSION_OPS = 400
MAX_EXPONENT = 12


def _too_large(expression: Any) -> bool:
    """Whether expanding ``expression`` could take the judge minutes (``(x+r+1)**150``)."""
    import sympy

    if sympy.count_ops(expression) > MAX_EXPRESSION_OPS:
        return True
    if any(p.exp.is_Number and abs(p.exp) > MAX_EXPONENT
           for p in expression.atoms(sympy.Pow)):
        return True
    return _nested_power(expression) > MAX_EXPONENT**2


def _nested_power(expression: Any) -> float:
    """The largest product of numeric exponents along a chain of nested powers
    (``((3**12)**12)**12`` is 1728): what evaluating it would raise to."""
    if expression.is_Pow and expression.exp.is_Number:
        return float(abs(expression.exp)) * _nested_power(expression.base)
    return max((_nested_power(a) for a in expression.args), default=1.0)


_TERM_FUNCTIONS = ("sin", "cos", "tan", "tanh", "exp", "log", "sqrt", "abs", "sign")
_TERM_PREFIX = re.compile(r"\b(?:np|numpy|math|sympy|sp)\.")
_TERM_ALLOWED = re.compile(r"^(?:[x0-9+\-*/^().\s]|" + "|".join(_TERM_FUNCTIONS) + r")*$")


def parse_term(text: str) -> Any:
    """A function of ``x`` written as a student might, as a sympy expression.

    Accepts the library's names (``sin(x)``, ``x|x|``) and Python, numpy and sympy
    spellings (``np.sin(x)``, ``x*abs(x)``, ``Abs(x)*x``, ``sin x``, ``x^2``).  Only
    ``x``, numbers, operators and a few functions are allowed, so nothing else is
    ever evaluated.

    Raises
    ------
    ValueError
        For anything else.
    """
    import sympy
    from sympy.parsing.sympy_parser import (
        implicit_multiplication_application,
        parse_expr,
        standard_transformations,
    )

    if not isinstance(text, str) or len(text) > 80:
        raise ValueError("a term is a short string in x")
    term = _TERM_PREFIX.sub("", text.strip()).replace("Abs", "abs")
    term = re.sub(r"\|([^|]+)\|", r" abs(\1) ", term).replace("^", "**")
    term = re.sub(r"\b(" + "|".join(_TERM_FUNCTIONS) + r")\s+(x)\b", r"\1(\2)", term)
    if not term or not _TERM_ALLOWED.match(term):
        raise ValueError(f"{text!r} is not a function of x")
    x = sympy.Symbol("x")
    names = {"x": x, "abs": sympy.Abs, "sign": sympy.sign,
             **{f: getattr(sympy, f) for f in _TERM_FUNCTIONS if f not in ("abs", "sign")}}
    try:
        parsed = parse_expr(term, local_dict=names, global_dict={"__builtins__": {}, **{
            "Integer": sympy.Integer, "Float": sympy.Float, "Rational": sympy.Rational,
            "Symbol": sympy.Symbol}}, transformations=(*standard_transformations,
                                                       implicit_multiplication_application))
    except Exception as error:  # sympy's parser raises many kinds on malformed input
        raise ValueError(f"{text!r} is not a function of x") from error
    if not isinstance(parsed, sympy.Expr) or parsed.free_symbols - {x}:
        # "sinx" reads as the product s*i*n*x: a name it does not know, not sin(x)
        raise ValueError(f"{text!r} is not a function of x")
    return parsed


def same_expression(a: Any, b: Any) -> bool:
    """Whether two sympy expressions are equal: by simplification, else at points."""
    import random

    import sympy

    difference = sympy.simplify(sympy.expand(a - b))
    if difference == 0:
        return True
    symbols = sorted(difference.free_symbols, key=lambda s: s.name)
    generator = random.Random(7)
    for _ in range(6):
        # both signs: x |x| and x^2 agree for x > 0 only
        point = {s: sympy.Float(generator.choice((-1, 1)) * generator.uniform(0.3, 1.7))
                 for s in symbols}
        try:
            value = complex(difference.evalf(subs=point))
            scale = abs(complex(b.evalf(subs=point))) if b.free_symbols else abs(complex(b))
        except (TypeError, ValueError):
            return False
        if not abs(value) <= 1e-9 * (1 + scale):
            return False
    return True


def same_term(a: Any, b: Any) -> bool:
    """Whether two basis terms span the same regressor: equal up to a nonzero constant
    factor (``-sin(x)`` and ``sin(x)``; its coefficient absorbs the factor)."""
    import sympy

    if same_expression(a, b):
        return True
    if b == 0 or a == 0:
        return False
    ratio = sympy.simplify(a / b)
    return bool(ratio.is_number and ratio != 0 and ratio.is_finite)
