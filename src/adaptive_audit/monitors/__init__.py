"""Online monitors of the model class: what a running loop can measure (Sections 10, 11).

The audit needs to tell apart three things that all make the tracking error
nonzero: the estimates' own error (the adaptive loop is still learning), an
unmodelled *dynamic* in the input channel (the hidden actuator of Section 11), and
an *exogenous* input outside the model (a disturbance, sensor noise, a term outside
the basis).  :mod:`.identification` fits the plant's own equation in the loop, from
measured signals only, and reads the lag, the exogenous residual, the drift and the
excitation from it; :mod:`.hypotheses` compares the lag, state-term and exogenous
explanations of what the basis leaves, by cross-validation over reference periods;
:mod:`.calibration` sets the thresholds on randomized matched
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
    comparison_window,
)
from adaptive_audit.monitors.identification import (
    FILTER_BANDWIDTH,
    SETTLING_TIME,
    PlantIdentification,
    audit_horizon,
    causal_filter,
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
    "comparison_window",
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
