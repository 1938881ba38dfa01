"""The lesson's example nonlinearities, written once.

Section 9's function-approximation example learns ``f(x) = sin 2x + x^3 / 4`` on
``Omega = [-2, 2]``: notebooks 04 and 07, Problem 6 and the failure table's "outside
the approximation domain" row all use this one definition.  It computes no answer, so
a student's implementation may call it (see ``exercises/extraction.py``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["approximation_target"]


def approximation_target(x: np.ndarray) -> np.ndarray:
    """``f(x) = sin 2x + x^3 / 4``, the unknown function of Section 9's RBF example.

    Parameters
    ----------
    x : array_like
        The state.

    Returns
    -------
    ndarray
        ``f(x)``, elementwise.
    """
    x = np.asarray(x, dtype=float)
    return np.sin(2 * x) + 0.25 * x**3
