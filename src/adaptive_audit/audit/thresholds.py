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
        Held-out RMS [x/s] of the residual the basis leaves, above which a residual
        is material and the hypotheses are compared (:mod:`adaptive_audit.monitors.
        hypotheses`).  Default: the calibration rule of
        :func:`adaptive_audit.monitors.calibrate_monitors` (1.5 x the largest of 20
        randomized matched variants, seed 0), rounded up to two significant digits;
        a test recomputes it.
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
    lag_bound : float
        ``tau_max`` [s], the largest input-channel lag the design assumes, declared
        before the run (default: the fast-actuator rule ``k tau <= 0.1`` at the
        lesson's ``k = 3``).
    command_rate_bound : float
        ``sup |u_c'|`` [1/s] the design assumes after settling, declared before the
        run.
    disturbance_bound : float
        ``sup |d|`` [x/s] the design assumes for exogenous inputs, declared before
        the run.  With the two above it gives Section 5's a-priori residual bound
        ``Delta_bar = tau_max sup|u_c'| + d_max``.
    """

    window: float | None = None
    settling_time: float = SETTLING_TIME
    unexplained_residual: float = 0.011
    drift: float = 0.018
    bandwidth_ratio: float = 0.1
    excitation: float = 0.01
    identity_defect: float = 0.01
    state_domain: float = 2.0
    actuator_limit: float = 5.0
    lag_bound: float = 0.033
    command_rate_bound: float = 3.0
    disturbance_bound: float = 0.1

    def __post_init__(self) -> None:
        for name in ("window", "settling_time", "unexplained_residual", "drift",
                     "bandwidth_ratio", "excitation", "identity_defect", "state_domain",
                     "actuator_limit", "lag_bound", "command_rate_bound",
                     "disturbance_bound"):
            value = getattr(self, name)
            if value is None and name == "window":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value) or value <= 0:
                raise ValueError(f"threshold `{name}` must be a positive number; got {value!r}.")
