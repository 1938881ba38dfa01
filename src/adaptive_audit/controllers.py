"""The certainty-equivalence controller and its adaptive law (Sections 4 and 11).

The command is ``u_c = -theta_hat^T phi(x) + r' - k e`` with ``e = x - r``, and the
gradient law is ``theta_hat' = Gamma phi(x) e``.  The robust modifications a
designer adds when the residual of Section 5 is not zero are available, each off
by default:

* sigma-modification (the lesson's ``leakage``): ``- sigma theta_hat``;
* e-modification: ``- nu |e| theta_hat`` (Narendra and Annaswamy, 1987);
* a continuous dead zone: ``e`` is replaced by ``D(e) = sign(e) max(|e| - delta, 0)``
  in the gradient and e-modification terms, so small errors do not adapt;
* projection onto the box ``|theta_hat_i| <= M``: an update that would push an
  estimate on the boundary further out is set to zero.

All functions broadcast over numpy arrays (one entry per configuration).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["commanded_input", "dead_zone_error", "adaptation_rate"]


def commanded_input(theta_hat: tuple[Any, Any], phi: list[Any], error: Any,
                    reference_rate: Any, feedback_gain: Any) -> Any:
    """Return ``u_c = -theta_hat^T phi + r' - k e`` (Section 4, lesson's ``u``)."""
    return (-theta_hat[0] * phi[0] - theta_hat[1] * phi[1]
            + reference_rate - feedback_gain * error)


def dead_zone_error(error: Any, width: Any) -> Any:
    """Return ``D(e) = sign(e) max(|e| - delta, 0)``; ``D(e) = e`` when ``delta = 0``."""
    return np.sign(error) * np.maximum(np.abs(error) - width, 0.0)


def adaptation_rate(theta_hat: tuple[Any, Any], phi: list[Any], error: Any,
                    gammas: tuple[Any, Any], leakage: Any, e_modification: Any,
                    dead_zone: Any, projection_bound: Any) -> tuple[Any, Any]:
    """Return ``theta_hat'`` for both estimates.

    Parameters
    ----------
    theta_hat : pair of arrays
        Current estimates.
    phi : pair of arrays
        Regressor values ``phi(x)``.
    error : array
        Tracking error ``e = x - r``.
    gammas : pair of arrays
        Adaptation gains ``gamma1, gamma2`` (diagonal ``Gamma``).
    leakage, e_modification, dead_zone : arrays
        ``sigma`` [1/s], ``nu`` and ``delta``; zero switches each off.
    projection_bound : array
        ``M`` of the box; ``inf`` switches projection off.

    Returns
    -------
    tuple of arrays
        ``(theta1_hat', theta2_hat')``.  With all modifications off this is the
        gradient law ``Gamma phi e`` whose cross term cancels in ``V'`` (Section 4).
    """
    effective = dead_zone_error(error, dead_zone)
    rates = []
    for estimate, regressor_value, gamma in zip(theta_hat, phi, gammas):
        rate = (gamma * regressor_value * effective
                - leakage * estimate
                - e_modification * np.abs(effective) * estimate)
        outward = (np.abs(estimate) >= projection_bound) & (estimate * rate > 0)
        rates.append(np.where(outward, 0.0, rate))
    return rates[0], rates[1]
