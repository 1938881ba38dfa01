"""The plant family, the reference and the disturbance (Sections 4 and 11).

Every function here is a pure function of numpy arrays, so that the same code
evaluates one trajectory, a batch of configurations, or (for the basis) a sympy
symbol.  The plant is the lesson's scalar control-affine model

    x' = theta^T phi(x) + v + d(t),

where the applied input ``v`` is either the command itself (matched) or the state
``z`` of a hidden actuator ``tau z' = -z + u_c`` (Section 11).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "BASIS_FUNCTIONS",
    "regressor",
    "reference_signal",
    "disturbance_signal",
    "plant_rate",
    "actuator_rate",
    "noise_components",
    "measurement_noise",
    "NOISE_COMPONENTS",
    "BasisFit",
    "fit_in_basis",
]

#: Number of sinusoids in the band-limited measurement noise.
NOISE_COMPONENTS = 32

# Each basis function takes the math module to use (numpy or sympy) and the state,
# so that the simulation and the symbolic checks evaluate one definition.  ``x^3`` is
# two products, not ``x**3``: numpy's power goes through a SIMD ``pow`` whose last bit
# depends on the CPU (and costs some 30 products); sympy makes ``x*x*x`` its ``x**3``.
BASIS_FUNCTIONS: dict[str, Callable[[Any, Any], Any]] = {
    "1": lambda m, x: x * 0 + 1,
    "x": lambda m, x: x,
    "x^2": lambda m, x: x**2,
    "x^3": lambda m, x: x * x * x,
    "x|x|": lambda m, x: x * abs(x),
    "sin(x)": lambda m, x: m.sin(x),
    "cos(x)": lambda m, x: m.cos(x),
    "tanh(x)": lambda m, x: m.tanh(x),
}


def regressor(basis: tuple[str, ...], x: Any, module: Any = np) -> list[Any]:
    """Evaluate the regressor ``phi(x)`` (Section 4).

    Parameters
    ----------
    basis : tuple of str
        Names from :data:`BASIS_FUNCTIONS`.
    x : array_like or sympy expression
        Plant state.
    module : module, optional
        ``numpy`` (default) or ``sympy``.

    Returns
    -------
    list
        One entry per basis function, each shaped like ``x``.

    Examples
    --------
    >>> regressor(("x", "x^3"), 2.0)
    [2.0, 8.0]
    """
    return [BASIS_FUNCTIONS[name](module, x) for name in basis]


@dataclass(frozen=True)
class BasisFit:
    """The least-squares fit of a function by the regressor over a domain.

    Attributes
    ----------
    coefficients : tuple of float
        Best ``theta`` for the basis.
    sup_residual, rms_residual : float
        ``max |f - theta^T phi|`` and its RMS over the domain's sample points: what
        no choice of the parameters can represent.
    """

    coefficients: tuple[float, ...]
    sup_residual: float
    rms_residual: float


def fit_in_basis(function: Callable[[np.ndarray], np.ndarray], basis: tuple[str, ...],
                 domain: tuple[float, float], samples: int = 801) -> BasisFit:
    """Fit ``function`` by ``theta^T phi(x)`` on ``samples`` points of ``domain`` (Section 1).

    A plant inside the model class ``P`` leaves no residual; a term outside the
    span of the basis leaves one that no adaptation can remove.

    Examples
    --------
    >>> fit = fit_in_basis(lambda x: 0.8 * x - 0.4 * x**3, ("x", "x^3"), (-2.0, 2.0))
    >>> [round(c, 12) for c in fit.coefficients], fit.sup_residual < 1e-12
    ([0.8, -0.4], True)
    """
    low, high = domain
    if not (np.isfinite(low) and np.isfinite(high) and low < high):
        raise ValueError(f"`domain` must be (low, high) with low < high; got {domain!r}.")
    if samples < len(basis) + 1:
        raise ValueError(f"`samples` must exceed the basis size; got {samples!r}.")
    x = np.linspace(low, high, samples)
    design = np.column_stack(regressor(basis, x))
    target = np.asarray(function(x), dtype=float)
    coefficients, *_ = np.linalg.lstsq(design, target, rcond=None)
    residual = target - design @ coefficients
    return BasisFit(tuple(float(c) for c in coefficients), float(np.max(np.abs(residual))),
                    float(np.sqrt(np.mean(residual**2))))


def reference_signal(t: Any, amplitude: Any, frequency: Any) -> tuple[Any, Any]:
    """Return ``r(t) = A sin(omega t)`` and its exact derivative ``A omega cos(omega t)``.

    With the lesson's ``A = 0.6`` and ``omega = 0.5`` rad/s this is
    ``(0.6 sin 0.5t, 0.3 cos 0.5t)`` (Section 12).
    """
    phase = frequency * t
    return amplitude * np.sin(phase), amplitude * frequency * np.cos(phase)


def disturbance_signal(t: Any, amplitude: Any, frequency: Any) -> Any:
    """Return ``d(t) = A_d sin(omega_d t)`` (lesson: ``0.08 sin 4t``)."""
    return amplitude * np.sin(frequency * t)


def noise_components(bandwidth: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies [rad/s] and phases of the noise sinusoids, drawn from ``seed``.

    Frequencies are uniform on ``(0, bandwidth]``, phases uniform on ``[0, 2 pi)``.
    """
    rng = np.random.default_rng(seed)
    frequencies = bandwidth * (1.0 - rng.random(NOISE_COMPONENTS))
    phases = 2.0 * np.pi * rng.random(NOISE_COMPONENTS)
    return frequencies, phases


def measurement_noise(t: Any, amplitude: Any, frequencies: np.ndarray,
                      phases: np.ndarray) -> Any:
    """Band-limited sensor noise ``n(t) = A sqrt(2/M) sum_j sin(w_j t + p_j)``.

    A sum of ``M`` unit sinusoids with distinct frequencies has mean square ``M/2``
    over a long window, so ``A`` is the noise's RMS value.  As a smooth, fixed
    function of time it can be integrated by an adaptive ODE solver, and a seed
    reproduces it exactly.  ``t`` may be a scalar or an array of sample times.
    """
    t = np.asarray(t, dtype=float)
    waves = np.sin(np.multiply.outer(t, frequencies) + phases).sum(axis=-1)
    return amplitude * np.sqrt(2.0 / frequencies.size) * waves


def plant_rate(theta: tuple[Any, Any], phi: list[Any], applied_input: Any,
               disturbance: Any) -> Any:
    """Return ``x' = theta^T phi(x) + v + d`` for applied input ``v`` (Section 11)."""
    return theta[0] * phi[0] + theta[1] * phi[1] + applied_input + disturbance


def actuator_rate(z: Any, command: Any, time_constant: Any) -> Any:
    """Return ``z' = (-z + u_c) / tau``, the hidden first-order actuator (Section 11)."""
    return (command - z) / time_constant
