"""Screens: the audit of randomized plants of one kind, to test the thresholds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptive_audit.audit.findings import Verdict
from adaptive_audit.audit.plant import audit_plant
from adaptive_audit.audit.thresholds import AuditThresholds
from adaptive_audit.configuration import Configuration, Scenario

__all__ = ["SCREENS", "ScreenRow", "screen_audit"]


#: The plants :func:`screen_audit` can draw: name -> (scenario, changes, what failed).
SCREENS: dict[str, tuple[Scenario, dict[str, float], str]] = {
    "matched": (Scenario.MATCHED, {"disturbance_amplitude": 0.0}, "nothing"),
    "disturbance": (Scenario.MATCHED, {"disturbance_amplitude": 0.08}, "an exogenous input"),
    "actuator": (Scenario.HIDDEN, {"disturbance_amplitude": 0.0}, "the actuator"),
    "both": (Scenario.HIDDEN, {"disturbance_amplitude": 0.08}, "the actuator and an input"),
}


@dataclass(frozen=True)
class ScreenRow:
    """One randomized plant of a screen and what the audit concluded."""

    parameters: dict[str, float]
    conclusion: Verdict
    failed_assumptions: tuple[int, ...]
    monitors: dict[str, float]
    k_tau: float


def screen_audit(kind: str, count: int = 20, seed: int = 1,
                 config: Configuration | None = None,
                 thresholds: AuditThresholds | None = None,
                 ranges: object = None) -> list[ScreenRow]:
    """Audit ``count`` randomized plants of one kind (:data:`SCREENS`).

    The variants are drawn as for the calibration
    (:func:`adaptive_audit.monitors.sample_variants`) but with another ``seed``, so
    that the screen tests the thresholds on plants they were not fitted to.  In
    the ``actuator`` and ``both`` screens ``k tau`` is drawn from ``[0.15, 0.9]``
    (``tau = (k tau) / k`` at the variant's own gain), above the fast-actuator rule.

    Raises
    ------
    ValueError
        If ``kind`` is not one of :data:`SCREENS`.
    """
    from adaptive_audit.monitors import run_variants, sample_variants

    if kind not in SCREENS:
        raise ValueError(f"unknown screen `{kind}`; allowed: {', '.join(SCREENS)}.")
    scenario, changes, _ = SCREENS[kind]
    base = (config or Configuration()).replace(**changes)
    variants = sample_variants(base, count, seed, ranges)  # type: ignore[arg-type]
    if scenario is Scenario.HIDDEN:
        rng = np.random.default_rng(seed + 1000)
        variants = [v.replace(actuator_time_constant=float(rng.uniform(0.15, 0.9))
                              / v.feedback_gain) for v in variants]
    rows = []
    for variant, run in zip(variants, run_variants(variants, scenario, base.final_time)):
        audit = audit_plant(scenario=scenario, thresholds=thresholds, trajectory=run)
        rows.append(ScreenRow(
            {name: getattr(variant, name) for name in
             ("x0", "reference_amplitude", "reference_frequency", "theta1", "theta2",
              "noise_amplitude", "feedback_gain", "actuator_time_constant")},
            audit.conclusion, audit.failed_assumptions,
            {m.name: m.value for m in audit.monitors},
            variant.feedback_gain * variant.actuator_time_constant
            if scenario is Scenario.HIDDEN else 0.0))
    return rows
