"""The experiment's configuration: the lesson's ``Configuration`` and the two scenarios.

Names and defaults follow the lesson's Python implementation (Section 12); the
fields after ``state_limit`` extend it with the initial state, the disturbance and
reference signals, the robust modifications of the adaptive law, the regressor
basis and the solver settings.  A :class:`Configuration` is validated once, when it
is made, so every function that receives one can trust it.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from typing import Any

from adaptive_audit.models import BASIS_FUNCTIONS

__all__ = [
    "Configuration",
    "ParameterTypeError",
    "Scenario",
    "SOLVER_METHODS",
    "MAX_SAMPLES",
    "parse_assignments",
    "require_positive",
]

#: ``scipy.integrate.solve_ivp`` methods a configuration may name.
SOLVER_METHODS = ("RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA")

#: Upper limit on the output grid's length, ``round(final_time / dt) + 1``; a finer
#: grid would need gigabytes for one trajectory.
MAX_SAMPLES = 5_000_001

#: The lesson's disturbance amplitude in the hidden-actuator plant (Section 12).
HIDDEN_DISTURBANCE_AMPLITUDE = 0.08


class ParameterTypeError(TypeError, ValueError):
    """A configuration value of the wrong type.

    A ``TypeError`` by nature, and a ``ValueError`` too, so that every kind of bad
    configuration input can be caught as ``ValueError`` (as the CLI does).
    """


class Scenario(enum.StrEnum):
    """Which plant the unchanged controller is connected to (Section 11).

    ``MATCHED``: the plant lies in the controller's model class, the command
    ``u_c`` acts on ``x`` directly.  ``HIDDEN``: a first-order actuator
    ``tau z' = -z + u_c`` that the controller does not know sits before the plant,
    and by default a disturbance acts as well.
    """

    MATCHED = "matched"
    HIDDEN = "hidden"

    @classmethod
    def parse(cls, value: str | Scenario) -> Scenario:
        """Return the scenario named by ``value``; raise ``ValueError`` for others."""
        if isinstance(value, cls):
            return value
        try:
            return cls(value)
        except ValueError:
            allowed = ", ".join(s.value for s in cls)
            raise ValueError(f"unknown scenario `{value}`; allowed: {allowed}.") from None

    @property
    def label(self) -> str:
        """How the lesson names the scenario in its printed output."""
        return "Matched-model" if self is Scenario.MATCHED else "Hidden-actuator"


# Fields that may be ``None`` and what ``None`` means.
_OPTIONAL = {
    "disturbance_amplitude": "the scenario's default: 0 (matched) or 0.08 (hidden)",
    "projection_bound": "no projection",
}
_NON_NUMERIC = {"basis", "method", "noise_seed", "unmodeled_term"}


@dataclass(frozen=True)
class Configuration:
    """Parameters of one closed-loop experiment.

    Parameters
    ----------
    dt : float
        Output sampling step [s]; the grid is ``linspace(0, final_time, N)`` with
        ``N = round(final_time / dt) + 1``, as in the lesson.
    final_time : float
        Simulated horizon [s].
    theta1, theta2 : float
        True plant coefficients of the basis functions (lesson: 0.8, -0.4).
    feedback_gain : float
        Error feedback gain ``k > 0`` [1/s].
    gamma1, gamma2 : float
        Adaptation gains, the diagonal of ``Gamma`` (0 switches that estimate off).
    actuator_time_constant : float
        ``tau`` [s] of the hidden actuator ``tau z' = -z + u_c``.
    leakage : float
        sigma-modification ``-sigma theta_hat`` in the adaptive law [1/s].
    state_limit : float
        ``|x|`` beyond which the run counts as diverged and stops.
    x0 : float
        Initial plant state.
    theta1_hat0, theta2_hat0 : float
        Initial parameter estimates.
    disturbance_amplitude : float or None
        ``A_d`` of ``d(t) = A_d sin(omega_d t)``; ``None`` takes the scenario's
        default (0 matched, 0.08 hidden, as in the lesson).
    disturbance_frequency : float
        ``omega_d`` [rad/s].
    reference_amplitude, reference_frequency : float
        ``r(t) = A sin(omega t)`` with amplitude ``A`` and ``omega`` [rad/s].
    e_modification : float
        Gain ``nu`` of the e-modification ``-nu |e| theta_hat`` (Narendra and
        Annaswamy, 1987).
    projection_bound : float or None
        Each estimate is kept in ``[-M, M]`` by projection; ``None`` disables it.
    dead_zone : float
        Width ``delta`` of the dead zone on ``e`` in the adaptive law.
    noise_amplitude : float
        RMS value of the sensor noise ``n(t)``; the controller sees ``x + n`` while
        the plant evolves with the true ``x`` (see
        :func:`adaptive_audit.models.measurement_noise`).
    noise_bandwidth : float
        Highest frequency of the noise [rad/s].
    noise_seed : int
        Seed of the noise's frequencies and phases.
    basis : tuple of str
        The regressor ``phi(x)`` as two names from
        :data:`adaptive_audit.models.BASIS_FUNCTIONS` (lesson: ``("x", "x^3")``).
    unmodeled_coefficient, unmodeled_term
        A term ``c psi(x)`` of the true plant outside the controller's basis
        (``psi`` named from ``BASIS_FUNCTIONS``); 0 keeps the plant in the model
        class.  It is part of the residual ``Delta``.
    method, rtol, atol
        ``solve_ivp`` method and tolerances; the defaults reproduce the lesson's
        RK4 figures to all printed digits.

    Raises
    ------
    ValueError
        If any value is outside what its docstring allows; the message names it.
    ParameterTypeError
        If a numeric field holds a non-number (a ``TypeError`` and a ``ValueError``).

    Examples
    --------
    >>> Configuration(actuator_time_constant=0.3).feedback_gain
    3.0
    """

    dt: float = 0.001
    final_time: float = 20.0
    theta1: float = 0.8
    theta2: float = -0.4
    feedback_gain: float = 3.0
    gamma1: float = 4.0
    gamma2: float = 1.5
    actuator_time_constant: float = 0.12
    leakage: float = 0.0
    state_limit: float = 25.0
    x0: float = 0.25
    theta1_hat0: float = 0.0
    theta2_hat0: float = 0.0
    disturbance_amplitude: float | None = None
    disturbance_frequency: float = 4.0
    reference_amplitude: float = 0.6
    reference_frequency: float = 0.5
    e_modification: float = 0.0
    projection_bound: float | None = None
    dead_zone: float = 0.0
    noise_amplitude: float = 0.0
    noise_bandwidth: float = 50.0
    noise_seed: int = 0
    basis: tuple[str, str] = ("x", "x^3")
    unmodeled_coefficient: float = 0.0
    unmodeled_term: str = "x^2"
    method: str = "DOP853"
    rtol: float = 1e-10
    atol: float = 1e-12

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name in _NON_NUMERIC:
                continue
            value = getattr(self, f.name)
            if value is None and f.name in _OPTIONAL:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterTypeError(f"`{f.name}` must be a number; got {value!r}.")
            if not math.isfinite(value):
                raise ValueError(f"`{f.name}` must be finite; got {value!r}.")
            object.__setattr__(self, f.name, float(value))
        seed = self.noise_seed
        if isinstance(seed, float) and seed.is_integer():
            object.__setattr__(self, "noise_seed", int(seed))
        elif isinstance(seed, bool) or not isinstance(seed, int):
            raise ParameterTypeError(f"`noise_seed` must be an integer; got {seed!r}.")
        _require(self.noise_seed >= 0, "noise_seed", self.noise_seed, "must be >= 0")
        self._check_ranges()

    def _check_ranges(self) -> None:
        _require(self.dt > 0, "dt", self.dt, "must be positive (seconds)")
        _require(self.final_time > 0, "final_time", self.final_time, "must be positive (seconds)")
        _require(self.dt <= self.final_time, "dt", self.dt,
                 f"must not exceed `final_time` = {self.final_time!r}")
        samples = round(self.final_time / self.dt) + 1
        _require(samples <= MAX_SAMPLES, "dt", self.dt,
                 f"gives {samples} output samples; at most {MAX_SAMPLES} are allowed, "
                 "so use dt >= final_time / 5e6")
        _require(self.feedback_gain > 0, "feedback_gain", self.feedback_gain,
                 "must be positive (k > 0, Section 4)")
        for name in ("gamma1", "gamma2", "leakage", "e_modification", "dead_zone",
                     "disturbance_frequency", "reference_frequency", "noise_amplitude"):
            _require(getattr(self, name) >= 0, name, getattr(self, name), "must be >= 0")
        _require(self.actuator_time_constant > 0, "actuator_time_constant",
                 self.actuator_time_constant, "must be positive (seconds)")
        _require(self.state_limit > 0, "state_limit", self.state_limit, "must be positive")
        _require(self.noise_bandwidth > 0, "noise_bandwidth", self.noise_bandwidth,
                 "must be positive (rad/s)")
        _require(abs(self.x0) < self.state_limit, "x0", self.x0,
                 f"must lie inside the state limit, |x0| < {self.state_limit!r}")
        if self.disturbance_amplitude is not None:
            _require(self.disturbance_amplitude >= 0, "disturbance_amplitude",
                     self.disturbance_amplitude, "must be >= 0 (or none for the default)")
        if self.projection_bound is not None:
            _require(self.projection_bound > 0, "projection_bound", self.projection_bound,
                     "must be positive (or none for no projection)")
            for name in ("theta1_hat0", "theta2_hat0"):
                _require(abs(getattr(self, name)) <= self.projection_bound, name,
                         getattr(self, name),
                         f"must lie in the projection box |theta_hat| <= {self.projection_bound!r}")
        _require(1e-13 <= self.rtol < 1, "rtol", self.rtol, "must lie in [1e-13, 1)")
        _require(self.atol > 0, "atol", self.atol, "must be positive")
        if self.method not in SOLVER_METHODS:
            raise ValueError(f"`method` must be one of {', '.join(SOLVER_METHODS)}; "
                             f"got {self.method!r}.")
        basis = tuple(self.basis) if isinstance(self.basis, (list, tuple)) else None
        allowed = ", ".join(BASIS_FUNCTIONS)
        if basis is None or len(basis) != 2 or any(b not in BASIS_FUNCTIONS for b in basis):
            raise ValueError(f"`basis` must be two of {allowed}; got {self.basis!r}.")
        object.__setattr__(self, "basis", basis)
        if self.unmodeled_term not in BASIS_FUNCTIONS:
            raise ValueError(f"`unmodeled_term` must be one of {allowed}; "
                             f"got {self.unmodeled_term!r}.")

    @property
    def sample_count(self) -> int:
        """Length of the output grid, ``round(final_time / dt) + 1`` (lesson)."""
        return round(self.final_time / self.dt) + 1

    @property
    def theta(self) -> tuple[float, float]:
        """The true parameter vector ``(theta1, theta2)``."""
        return (self.theta1, self.theta2)

    def resolved(self, scenario: Scenario | str) -> Configuration:
        """Return a copy whose ``None`` defaults are replaced by the scenario's values."""
        scenario = Scenario.parse(scenario)
        if self.disturbance_amplitude is not None:
            return self
        amplitude = HIDDEN_DISTURBANCE_AMPLITUDE if scenario is Scenario.HIDDEN else 0.0
        return dataclasses.replace(self, disturbance_amplitude=amplitude)

    def replace(self, **changes: Any) -> Configuration:
        """Return a validated copy with ``changes``; unknown names raise ``ValueError``."""
        unknown = sorted(set(changes) - set(self.names()))
        if unknown:
            raise ValueError(_unknown_message(unknown[0]))
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """All fields as JSON-ready values (the basis as a list)."""
        data = dataclasses.asdict(self)
        data["basis"] = list(self.basis)
        return data

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The field names, in declaration order."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], base: Configuration | None = None
                     ) -> Configuration:
        """Build a configuration from typed values, e.g. a parsed TOML table."""
        return (base or cls()).replace(**dict(values))


def parse_assignments(assignments: Iterable[str], base: Configuration | None = None
                      ) -> Configuration:
    """Apply ``NAME=VALUE`` strings (the CLI's ``--set``) to ``base``.

    Numbers are parsed as floats; ``none`` sets an optional field to ``None``;
    ``basis`` takes two comma-separated names, ``method`` a solver name.

    Raises
    ------
    ValueError
        For a malformed assignment, an unknown name or a bad value.
    """
    changes: dict[str, Any] = {}
    for text in assignments:
        name, sep, raw = text.partition("=")
        name, raw = name.strip(), raw.strip()
        if not sep or not name:
            raise ValueError(f"`{text}` is not an assignment; write NAME=VALUE.")
        if name not in Configuration.names():
            raise ValueError(_unknown_message(name))
        changes[name] = _parse_value(name, raw)
    return (base or Configuration()).replace(**changes)


def _parse_value(name: str, raw: str) -> Any:
    if name == "basis":
        return tuple(part.strip() for part in raw.split(","))
    if name in ("method", "unmodeled_term"):
        return raw
    if name == "noise_seed":
        try:
            return int(raw)
        except ValueError:
            raise ValueError(f"`noise_seed` must be an integer; got {raw!r}.") from None
    if raw.lower() == "none":
        if name in _OPTIONAL:
            return None
        raise ValueError(f"`{name}` cannot be none; only {', '.join(_OPTIONAL)} can.")
    try:
        return float(raw)
    except ValueError:
        raise ValueError(f"`{name}` must be a number; got {raw!r}.") from None


def _unknown_message(name: str) -> str:
    return (f"unknown parameter `{name}`; allowed: {', '.join(Configuration.names())}.")


def require_positive(**values: float) -> None:
    """Raise ``ValueError`` naming the first value that is not a positive finite number.

    Used by the small models of Sections 6-9 to check their keyword arguments.
    """
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"`{name}` must be positive; got {value!r}.")


def _require(ok: bool, name: str, value: float, rule: str) -> None:
    if not ok:
        raise ValueError(f"`{name}` {rule}; got {value!r}.")
