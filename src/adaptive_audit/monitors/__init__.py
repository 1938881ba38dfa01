"""Online monitors of the model class: what a running loop can measure (Sections 10, 11).

The audit needs to tell apart four things that all make the tracking error
nonzero: the estimates' own error (the adaptive loop is still learning), an
unmodelled *dynamic* in the input channel (the hidden actuator of Section 11),
a *term outside the basis* (a function of the state the model lacks), and an
*exogenous* input (a disturbance, sensor noise).  :mod:`.identification` fits the
plant's own equation in the loop, from measured signals only; :mod:`.hypotheses`
compares the lag, state-term and exogenous explanations of what it leaves by
cross-validation; :mod:`.calibration` sets the thresholds on randomized matched
plants, with a stated false-alarm rate.
"""

from adaptive_audit.monitors.calibration import (
    MonitorCalibration,
    VariantRanges,
    calibrate_monitors,
    calibrated,
    run_variants,
    sample_variants,
    truncate,
)
from adaptive_audit.monitors.hypotheses import (
    Candidate,
    HypothesisComparison,
    compare_hypotheses,
)
from adaptive_audit.monitors.identification import (
    CONSTANT_REFERENCE_WINDOW,
    FILTER_BANDWIDTH,
    PERIODS,
    SETTLING_TIME,
    PlantIdentification,
    audit_horizon,
    causal_filter,
    default_window,
    estimate_drift,
    filtered_prediction_error,
    identify_plant,
    monitor_window,
    window_samples,
)

__all__ = [
    "Candidate",
    "HypothesisComparison",
    "compare_hypotheses",
    "CONSTANT_REFERENCE_WINDOW",
    "PERIODS",
    "default_window",
    "FILTER_BANDWIDTH",
    "SETTLING_TIME",
    "PlantIdentification",
    "VariantRanges",
    "MonitorCalibration",
    "causal_filter",
    "monitor_window",
    "window_samples",
    "identify_plant",
    "estimate_drift",
    "sample_variants",
    "calibrate_monitors",
    "calibrated",
    "truncate",
    "audit_horizon",
    "run_variants",
    "filtered_prediction_error",
]
