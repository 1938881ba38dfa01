"""Section 4's Lyapunov identity along a run, term by term (simulation-only evidence)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import simpson

from adaptive_audit.controllers import adaptation_rate
from adaptive_audit.models import regressor
from adaptive_audit.simulate import Trajectory

__all__ = ["LyapunovBudget", "lyapunov_budget"]


@dataclass(frozen=True)
class LyapunovBudget:
    """Section 4's identity along a run, term by term (simulation only).

    ``V(T) - V(0) = -int k e^2 + int e Delta + int e eta + int m``, where ``eta`` is
    what sensor noise adds to the error equation and ``m`` what the adaptive law
    does beyond the cancelling gradient law ``Gamma phi e`` (a robust
    modification, or an estimate that is not adapted).  ``defect`` is the
    relative numerical mismatch of the two sides.
    """

    change: float
    dissipation: float
    residual_work: float
    noise_work: float
    modification_work: float
    defect: float



def lyapunov_budget(run: Trajectory) -> LyapunovBudget:
    """Integrate the terms of ``V'`` along ``run`` (Section 4; simulation only).

    With ``e' = -k e + theta_tilde^T phi(x) + Delta + eta`` and the law's
    ``theta_hat'``, ``V' = -k e^2 + e Delta + e eta + sum_i m_i`` where
    ``m_i = theta_tilde_i (phi_i e - theta_hat_i' / gamma_i)`` (``gamma_i > 0``) or
    ``theta_tilde_i phi_i e`` (an estimate not adapted).  The gradient law makes
    every ``m_i`` zero: that is the cancellation.
    """
    cfg = run.config
    mask = run.finite
    t, e = run.time[mask], run.error[mask]
    phi = [p[mask] for p in run.regressor]
    measured = run.measured_x[mask]
    phi_m = regressor(cfg.basis, measured)
    e_m = measured - run.reference[mask]
    theta_hat = run.theta_hat[mask]
    tilde = run.parameter_error[mask]
    eta = (theta_hat[:, 0] * (phi[0] - phi_m[0]) + theta_hat[:, 1] * (phi[1] - phi_m[1])
           - cfg.feedback_gain * (e_m - e))
    bound = math.inf if cfg.projection_bound is None else cfg.projection_bound
    rates = adaptation_rate((theta_hat[:, 0], theta_hat[:, 1]), phi_m, e_m,
                            (cfg.gamma1, cfg.gamma2), cfg.leakage, cfg.e_modification,
                            cfg.dead_zone, bound)
    modification = np.zeros_like(t)
    for index, gamma in enumerate((cfg.gamma1, cfg.gamma2)):
        cross = phi[index] * e
        if gamma > 0:
            cross = cross - rates[index] / gamma
        modification = modification + tilde[:, index] * cross
    v = run.lyapunov[mask]
    change = float(v[-1] - v[0])
    dissipation = float(simpson(cfg.feedback_gain * e**2, x=t))
    residual_work = float(simpson(e * run.residual[mask], x=t))
    noise_work = float(simpson(e * eta, x=t))
    modification_work = float(simpson(modification, x=t))
    mismatch = change - (-dissipation + residual_work + noise_work + modification_work)
    defect = abs(mismatch) / v[0] if v[0] > 0 else abs(mismatch)
    return LyapunovBudget(change, dissipation, residual_work, noise_work, modification_work,
                          float(defect))
