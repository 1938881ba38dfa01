"""The Rohrs et al. (1985) counterexample: unmodelled fast dynamics (Section 6).

The adaptive controller is designed for a first-order plant and the reference
model ``y_m = 3/(s+3) r``. The true plant has two fast, well-damped poles that the
design omits:

    G(s) = 2/(s+1) * 229/(s^2 + 30 s + 229).

The control is ``u = k_r r + k_y y``, with the gradient updates of unit gain
``k_r' = -gamma e r`` and ``k_y' = -gamma e y`` (``e = y - y_m``) from
``k_r(0) = 1.14``, ``k_y(0) = -0.65``. A constant reference ``r = 0.3`` adapts
well. ``r = 0.3 + 1.85 sin 16.1 t`` excites the loop near the frequency where the
unmodelled poles add their phase lag, ``k_y`` drifts, and the loop goes unstable.

The plant is realised in controllable canonical form: ``(s+1)(s^2+30s+229) =
s^3 + 31 s^2 + 259 s + 229`` and ``y = 458 x_1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptive_audit.configuration import require_positive
from adaptive_audit.plants.integration import integrate_on_grid

__all__ = ["RohrsRun", "simulate_rohrs", "plant_frequency_response", "ROHRS_RTOL",
           "ROHRS_ATOL"]

_DENOMINATOR = (31.0, 259.0, 229.0)  # s^3 + 31 s^2 + 259 s + 229
_NUMERATOR = 458.0  # 2 * 229

#: The solver's tolerances for a Rohrs run (LSODA; see :func:`simulate_rohrs`).
ROHRS_RTOL, ROHRS_ATOL = 1e-10, 1e-12


@dataclass(frozen=True, eq=False)
class RohrsRun:
    """One run: time, output ``y``, model output ``y_m``, gains ``k_r, k_y``."""

    time: np.ndarray
    y: np.ndarray
    model_output: np.ndarray
    k_r: np.ndarray
    k_y: np.ndarray
    diverged: bool
    divergence_time: float | None

    @property
    def error(self) -> np.ndarray:
        return self.y - self.model_output


def plant_frequency_response(frequency: float | np.ndarray) -> np.ndarray:
    """``G(j w)`` of the true plant, for the phase-lag argument."""
    s = 1j * np.asarray(frequency, dtype=float)
    return 2.0 / (s + 1.0) * 229.0 / (s**2 + 30.0 * s + 229.0)


def simulate_rohrs(offset: float = 0.3, amplitude: float = 1.85, frequency: float = 16.1, *,
                   gamma: float = 1.0, k_r0: float = 1.14, k_y0: float = -0.65,
                   leakage: float = 0.0, noise_amplitude: float = 0.0,
                   noise_frequency: float = 16.1,
                   final_time: float = 100.0, dt: float = 0.01,
                   output_limit: float = 20.0) -> RohrsRun:
    """Simulate the Rohrs loop with ``r = offset + amplitude sin(frequency t)``.

    The run stops when ``|y|`` reaches ``output_limit`` (diverged).  ``leakage``
    ``sigma`` adds the sigma-modification ``-sigma (k - k(0))`` to both updates, which
    pulls the gains back toward their initial values instead of toward zero: it
    needs ``k(0)`` to be a good prior, and that is knowledge the design assumes.
    ``noise_amplitude`` adds the output disturbance ``n(t) = noise_amplitude
    sin(noise_frequency t)`` to the measured output the controller and the
    adaptive law use (Rohrs et al.'s second mechanism).

    The loop is integrated by LSODA (``scipy.integrate.odeint``) at
    :data:`ROHRS_RTOL` and :data:`ROHRS_ATOL`, steps of at most 0.02 s, on the grid
    of :func:`~adaptive_audit.plants.integration.integrate_on_grid`.
    """
    require_positive(gamma=gamma, final_time=final_time, dt=dt, output_limit=output_limit)
    if not (math.isfinite(leakage) and leakage >= 0):
        raise ValueError(f"`leakage` must be >= 0; got {leakage!r}.")
    if not math.isfinite(noise_amplitude):
        raise ValueError(f"`noise_amplitude` must be finite; got {noise_amplitude!r}.")
    a2, a1, a0 = _DENOMINATOR

    def rate(t: float, s: np.ndarray) -> list[float]:
        x1, x2, x3, ym, kr, ky = s.tolist()  # plain floats: numpy scalars are slower
        r = offset + amplitude * math.sin(frequency * t)
        y = _NUMERATOR * x1 + noise_amplitude * math.sin(noise_frequency * t)
        u = kr * r + ky * y
        e = y - ym
        return [x2, x3, -a0 * x1 - a1 * x2 - a2 * x3 + u, -3.0 * ym + 3.0 * r,
                -gamma * e * r - leakage * (kr - k_r0), -gamma * e * y - leakage * (ky - k_y0)]

    # |y| = 458 |x1| reaches output_limit when |x1| reaches output_limit / 458.
    # LSODA in Fortran (odeint): a run is hundreds of periods of a fast reference,
    # tens of thousands of right-hand sides, and the explorer of notebook 04 needs it
    # within a slider's 100 ms; rtol 1e-10 keeps it as accurate as RK45 was at 1e-8
    # (tests/test_rohrs.py, against DOP853 at 1e-13)
    run = integrate_on_grid(rate, [0, 0, 0, 0, k_r0, k_y0], final_time, dt,
                            limit=(0, output_limit / _NUMERATOR), rtol=ROHRS_RTOL,
                            atol=ROHRS_ATOL, max_step=0.02, solver="LSODA")
    values = run.values
    return RohrsRun(run.time, _NUMERATOR * values[0], values[3], values[4], values[5],
                    run.diverged, run.divergence_time)
