"""The limits the structural audit judges against, each with its stated rule."""

from __future__ import annotations

import math
from dataclasses import dataclass

from adaptive_audit.monitors import SETTLING_TIME

__all__ = ["AuditThresholds"]


@dataclass(frozen=True)
class AuditThresholds:
    """The limits the audit judges against; every one has a stated rule.

    Attributes
    ----------
    window : float or None
        Monitor window [s]; one reference period ``2 pi / omega`` when ``None``
        (shorter windows read the reference's periodic wobble as drift).
    settling_time : float
        Earliest start of the window [s].
    unexplained_residual : float
        RMS of the exogenous residual [x/s] above which it flags.  Default: the
        calibration rule of :func:`adaptive_audit.monitors.calibrate_monitors` at
        the lesson's configuration (1.5 x the largest of 20 matched variants, seed
        0), rounded up to two significant digits; a test recomputes it.
    drift : float
        Estimates' trend in ``V``'s metric [x/s] above which it flags; the same
        calibration rule.
    bandwidth_ratio : float
        Largest ``k tau_hat`` for a fast actuator (singular perturbation:
        ``k tau << 1``; the conventional factor of ten).
    excitation : float
        Smallest normalised excitation (0 to 1) at which the identification is
        trusted: a condition number of at most ``1 / excitation``.
    identity_defect : float
        Largest relative numerical defect of the Lyapunov budget (simulation only).
    state_domain : float
        ``|x|`` the design's guarantees are stated for: the instructor's choice
        for this lesson (about three times the reference amplitude), configurable.
    actuator_limit : float
        ``|u_c|`` the actuator can deliver: the instructor's choice, configurable.
    """

    window: float | None = None
    settling_time: float = SETTLING_TIME
    unexplained_residual: float = 0.011
    drift: float = 0.012
    bandwidth_ratio: float = 0.1
    excitation: float = 0.01
    identity_defect: float = 0.01
    state_domain: float = 2.0
    actuator_limit: float = 5.0

    def __post_init__(self) -> None:
        for name in ("window", "settling_time", "unexplained_residual", "drift",
                     "bandwidth_ratio", "excitation", "identity_defect", "state_domain",
                     "actuator_limit"):
            value = getattr(self, name)
            if value is None and name == "window":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value) or value <= 0:
                raise ValueError(f"threshold `{name}` must be a positive number; got {value!r}.")
