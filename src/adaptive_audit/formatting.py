"""Numbers as a reader should see them: rounded, and never below what was resolved.

A quantity that is zero up to rounding or integration error (a Lyapunov identity's
defect, a monitor's reading on a plant without the effect it looks for) has last
digits that depend on the CPU's SIMD and BLAS kernels and on the integrator's step
sequence.  Printing them would make a stored notebook output, or a sentence of the
report, say something about the machine rather than the plant.  :func:`rounded`
prints such a quantity as the bound it is known to satisfy.
"""

from __future__ import annotations

import math

__all__ = ["rounded"]


def rounded(value: float, spec: str = ".3g", *, floor: float = 0.0) -> str:
    """``value`` in the format ``spec``, or ``0 (to FLOOR)`` when smaller than ``floor``.

    Parameters
    ----------
    value : float
        The number to show.
    spec : str
        A format specification for a float (``".3g"``, ``".2e"``, ``".4f"``).
    floor : float
        The resolution below which ``value`` is indistinguishable from zero (for
        example the integration tolerance's footprint); ``0`` shows every value.

    Returns
    -------
    str
        ``format(value, spec)``, or ``"0 (to 1e-12)"`` when ``|value| < floor`` (the
        floor to one significant digit).

    Examples
    --------
    >>> rounded(0.0389221)
    '0.0389'
    >>> rounded(0.3, ".2e", floor=1e-12)
    '3.00e-01'
    >>> rounded(5.36e-20, floor=1e-12)
    '0 (to 1e-12)'
    >>> rounded(-2.5e-13, ".2g", floor=1e-12)
    '0 (to 1e-12)'
    >>> rounded(3e-9, floor=1e-6)
    '0 (to 1e-6)'
    """
    if not floor >= 0:
        raise ValueError(f"`floor` must be a non-negative number, not {floor!r}.")
    if math.isfinite(value) and abs(value) < floor:
        return f"0 (to {_power_text(floor)})"
    return format(value, spec)


def _power_text(number: float) -> str:
    """``1e-06`` as ``1e-6``, ``5e-07`` as ``5e-7``: the bound as one writes it."""
    mantissa, exponent = f"{number:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"
