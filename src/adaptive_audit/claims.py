"""Claims: the notebooks' sentences about computed results, checked where they are made.

A lesson's prose says things about its outputs ("the error falls", "three times the
threshold", "stays inside rho").  Each such statement is backed by a claim cell beside
it::

    from adaptive_audit.claims import claim, summary

    claim("the hidden plant's steady-state peak is larger than the matched one's",
          hidden_peak > matched_peak, hidden_peak=hidden_peak, matched_peak=matched_peak)

:func:`claim` prints the statement with the values it rests on when it holds and raises
:class:`ClaimError` when it does not, so re-executing the notebook (``make notebooks``)
or nbval fails the moment the statement stops being true.  :func:`summary` (the last
cell of every lesson) prints how many claims the notebook made and that all held.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Claim", "ClaimError", "claim", "summary", "ledger", "reset"]


class ClaimError(AssertionError):
    """A statement of the prose no longer holds for the computed values."""


@dataclass(frozen=True)
class Claim:
    """One checked statement and the values it rests on."""

    statement: str
    values: Mapping[str, Any] = field(default_factory=dict)

    def __str__(self) -> str:
        shown = ", ".join(f"{k} = {_format(v)}" for k, v in self.values.items())
        return f"{self.statement}" + (f"  [{shown}]" if shown else "")


_LEDGER: list[Claim] = []


def _format(value: Any) -> str:
    """Four significant digits, element by element: a float's last bits depend on the
    CPU's SIMD and BLAS kernels, so a printed claim never shows them."""
    if isinstance(value, (bool, int, str)):
        return str(value)
    kind = getattr(getattr(value, "dtype", None), "kind", "")
    if getattr(value, "ndim", 0) == 0 and kind in ("b", "i", "u"):  # numpy bool, integer
        return str(value.item())
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {_format(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (tuple, list)) or getattr(value, "ndim", 0) > 0:
        return "(" + ", ".join(_format(v) for v in value) + ")"
    try:
        return f"{float(value):.4g}"
    except (TypeError, ValueError):
        return str(value)


def claim(statement: str, holds: Any, **values: Any) -> None:
    """Check ``statement``: print it with ``values`` if ``holds`` is true, else raise.

    Nothing is returned, so that a claim ending a notebook cell adds no result to the
    cell's outputs beside the printed line (:func:`ledger` keeps what was claimed).

    Parameters
    ----------
    statement : str
        The sentence as the prose makes it.
    holds : bool-like
        Whether it is true for the computed values (a numpy bool is fine).
    **values
        The numbers it rests on, printed beside it.

    Raises
    ------
    ClaimError
        If ``holds`` is false: the message repeats the statement and the values.
    """
    made = Claim(statement, dict(values))
    if not bool(holds):
        raise ClaimError(f"claim does not hold: {made}")
    _LEDGER.append(made)
    print(f"claim holds: {made}")


def ledger() -> tuple[Claim, ...]:
    """The claims made (and held) in this process so far."""
    return tuple(_LEDGER)


def reset() -> None:
    """Forget the claims made so far (for tests)."""
    _LEDGER.clear()


def summary() -> str:
    """How many claims this notebook made, all of which held (else it would have
    stopped at the first that did not)."""
    text = f"{len(_LEDGER)} claim(s) in this notebook, all holding"
    print(text)
    return text
