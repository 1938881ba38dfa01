"""Validation of Configuration and parsing of NAME=VALUE assignments."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from adaptive_audit import Configuration, Scenario, parse_assignments, simulate
from adaptive_audit.configuration import SOLVER_METHODS


def test_defaults_are_the_lessons():
    cfg = Configuration()
    lesson = dict(dt=0.001, final_time=20.0, theta1=0.8, theta2=-0.4, feedback_gain=3.0,
                  gamma1=4.0, gamma2=1.5, actuator_time_constant=0.12, leakage=0.0,
                  state_limit=25.0, x0=0.25, disturbance_frequency=4.0,
                  reference_amplitude=0.6, reference_frequency=0.5)
    for name, value in lesson.items():
        assert getattr(cfg, name) == value, name
    assert cfg.basis == ("x", "x^3")


@pytest.mark.parametrize(("scenario", "amplitude"), [("matched", 0.0), ("hidden", 0.08)])
def test_disturbance_default_depends_on_scenario(scenario, amplitude):
    assert Configuration().resolved(scenario).disturbance_amplitude == amplitude
    assert Configuration(disturbance_amplitude=0.3).resolved(scenario).disturbance_amplitude == 0.3


@pytest.mark.parametrize(("changes", "message"), [
    ({"actuator_time_constant": 0.0}, r"`actuator_time_constant` must be positive"),
    ({"actuator_time_constant": -0.1}, r"`actuator_time_constant` must be positive"),
    ({"feedback_gain": -3.0}, r"`feedback_gain` must be positive"),
    ({"feedback_gain": 0.0}, r"`feedback_gain` must be positive"),
    ({"gamma1": -1.0}, r"`gamma1` must be >= 0"),
    ({"gamma2": -0.5}, r"`gamma2` must be >= 0"),
    ({"leakage": -0.1}, r"`leakage` must be >= 0"),
    ({"final_time": 0.0}, r"`final_time` must be positive"),
    ({"final_time": -2.0}, r"`final_time` must be positive"),
    ({"dt": 0.0}, r"`dt` must be positive"),
    ({"dt": -0.001}, r"`dt` must be positive"),
    ({"dt": 30.0}, r"`dt` must not exceed `final_time` = 20.0"),
    ({"dt": 1e-9}, r"`dt` gives 20000000001 output samples"),
    ({"x0": 30.0}, r"`x0` must lie inside the state limit"),
    ({"state_limit": 0.0}, r"`state_limit` must be positive"),
    ({"theta1": math.nan}, r"`theta1` must be finite; got nan"),
    ({"gamma1": math.inf}, r"`gamma1` must be finite; got inf"),
    ({"projection_bound": 0.0}, r"`projection_bound` must be positive"),
    ({"projection_bound": 0.1, "theta1_hat0": 0.5}, r"`theta1_hat0` must lie in the projection"),
    ({"rtol": 1e-16}, r"`rtol` must lie in \[1e-13, 1\)"),
    ({"method": "Euler"}, r"`method` must be one of RK23, RK45, DOP853"),
    ({"basis": ("x", "x^5")}, r"`basis` must be two of 1, x, x\^2"),
    ({"basis": ("x",)}, r"`basis` must be two of"),
    ({"noise_amplitude": -0.1}, r"`noise_amplitude` must be >= 0"),
    ({"noise_bandwidth": 0.0}, r"`noise_bandwidth` must be positive"),
    ({"noise_seed": -1}, r"`noise_seed` must be >= 0"),
    ({"noise_seed": 1.5}, r"`noise_seed` must be an integer; got 1.5"),
])
def test_invalid_values_are_rejected(changes, message):
    with pytest.raises(ValueError, match=message):
        Configuration(**changes)


def test_non_number_is_a_type_error_and_a_value_error():
    for kind in (TypeError, ValueError):
        with pytest.raises(kind, match=r"`gamma1` must be a number; got 'fast'"):
            Configuration(gamma1="fast")
    with pytest.raises(TypeError, match=r"`leakage` must be a number; got True"):
        Configuration(leakage=True)


def test_replace_rejects_unknown_names():
    with pytest.raises(ValueError, match=r"unknown parameter `gama1`; allowed: dt, final_time"):
        Configuration().replace(gama1=2.0)


def test_parse_assignments():
    cfg = parse_assignments(["gamma1=8", "basis=x, sin(x)", "projection_bound=2",
                             "method=RK45", " leakage = 0.1 "])
    assert (cfg.gamma1, cfg.basis, cfg.projection_bound, cfg.method, cfg.leakage) == (
        8.0, ("x", "sin(x)"), 2.0, "RK45", 0.1)
    assert parse_assignments(["projection_bound=none"], cfg).projection_bound is None


@pytest.mark.parametrize(("text", "message"), [
    ("gamma1", r"`gamma1` is not an assignment; write NAME=VALUE"),
    ("=3", r"`=3` is not an assignment"),
    ("tau=0.1", r"unknown parameter `tau`"),
    ("gamma1=abc", r"`gamma1` must be a number; got 'abc'"),
    ("gamma1=nan", r"`gamma1` must be finite; got nan"),
    ("gamma1=none", r"`gamma1` cannot be none"),
    ("actuator_time_constant=-1", r"`actuator_time_constant` must be positive"),
])
def test_parse_assignments_rejects(text, message):
    with pytest.raises(ValueError, match=message):
        parse_assignments([text])


def test_configuration_is_frozen():
    with pytest.raises(AttributeError):
        Configuration().gamma1 = 2.0  # type: ignore[misc]


def test_as_dict_round_trips():
    cfg = Configuration(gamma1=2.0, basis=("x", "tanh(x)"), projection_bound=1.5)
    assert Configuration.from_mapping(cfg.as_dict()) == cfg


# -- properties -------------------------------------------------------------------------------
NONNEGATIVE = ["gamma1", "gamma2", "leakage", "e_modification", "dead_zone",
               "disturbance_frequency", "reference_frequency"]
POSITIVE = ["feedback_gain", "actuator_time_constant", "final_time", "dt", "state_limit"]


@given(name=st.sampled_from(NONNEGATIVE + POSITIVE),
       value=st.floats(max_value=0.0, allow_nan=False, allow_infinity=False))
def test_out_of_range_values_name_the_field(name, value):
    if name in NONNEGATIVE:
        value = value - 1e-3  # zero is allowed for these; strictly negative is not
    with pytest.raises(ValueError, match=rf"`{name}` must be"):
        Configuration(**{name: value})


TEXT_FIELDS = ("basis", "method", "unmodeled_term")
FLOAT_FIELDS = [n for n in Configuration.names() if n not in (*TEXT_FIELDS, "noise_seed")]


@given(name=st.sampled_from(FLOAT_FIELDS), value=st.sampled_from([math.nan, math.inf, -math.inf]))
def test_non_finite_values_are_rejected(name, value):
    with pytest.raises(ValueError, match=rf"`{name}` must be finite"):
        Configuration(**{name: value})


@given(name=st.sampled_from([n for n in Configuration.names()
                            if n not in ("basis", "method", "unmodeled_term")]),
       text=st.text(alphabet="abcxyz!?", min_size=1, max_size=6))
def test_non_numeric_text_is_rejected(name, text):
    # The alphabet cannot spell a float ("nan", "inf") nor "none".
    kind = "an integer" if name == "noise_seed" else "a number"
    with pytest.raises(ValueError, match=re.escape(f"`{name}` must be {kind}; got '{text}'")):
        parse_assignments([f"{name}={text}"])


valid_configurations = st.builds(
    Configuration,
    dt=st.just(0.01),
    final_time=st.floats(0.05, 1.0),
    theta1=st.floats(-2, 2), theta2=st.floats(-1, 1),
    feedback_gain=st.floats(0.1, 10),
    # A subnormal gain (5e-324) makes theta_tilde^2 / gamma in V overflow; gains are
    # either off or of a physical size.
    gamma1=st.just(0.0) | st.floats(1e-6, 10), gamma2=st.just(0.0) | st.floats(1e-6, 10),
    actuator_time_constant=st.floats(0.02, 1.0), leakage=st.floats(0, 1),
    x0=st.floats(-1, 1), disturbance_amplitude=st.none() | st.floats(0, 0.5),
    reference_amplitude=st.floats(-1, 1), reference_frequency=st.floats(0, 5),
    e_modification=st.floats(0, 1), dead_zone=st.floats(0, 0.1),
    projection_bound=st.none() | st.floats(1.0, 5.0),
    method=st.sampled_from(SOLVER_METHODS[:3]), rtol=st.just(1e-6), atol=st.just(1e-9),
)


@given(cfg=valid_configurations, scenario=st.sampled_from(list(Scenario)))
def test_valid_configurations_give_finite_results(cfg, scenario):
    run = simulate(cfg, scenario)
    finite = run.finite
    assert finite[0]
    assert np.all(np.isfinite(run.theta_hat[finite]))
    assert np.all(np.isfinite(run.lyapunov[finite]))
    if not run.diverged:
        assert finite.all() and run.status == 0
