"""Reading the report's settings file: what is accepted and how a bad key is named."""

from __future__ import annotations

import pytest

from adaptive_audit import AuditThresholds, Configuration
from adaptive_audit.report.settings import (
    ReportSettings,
    load_report_settings,
    settings_from_mapping,
)


def write(tmp_path, text: str):
    path = tmp_path / "variant.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_no_file_gives_the_embedded_defaults():
    settings = load_report_settings(None)
    assert settings == ReportSettings()
    assert settings.configuration == Configuration()
    assert settings.thresholds == AuditThresholds()
    assert settings.ports == "auto"


def test_a_full_file_sets_every_section(tmp_path):
    path = write(tmp_path, """
[configuration]
theta1 = 1.2
actuator_time_constant = 0.05
basis = ["x", "sin(x)"]
projection_bound = 2.0

[thresholds]
unexplained_residual = 0.05
window = 4

[sweeps]
actuator_time_constant = [0.01, 0.1]
gamma_scale = [1, 2]
feedback_gain = [3]
map_resolution = 12

[report]
ports = ["c++", "java"]
variants = 7
""")
    settings = load_report_settings(path)
    assert settings.configuration == Configuration(theta1=1.2, actuator_time_constant=0.05,
                                                   basis=("x", "sin(x)"), projection_bound=2.0)
    assert settings.thresholds.unexplained_residual == 0.05 and settings.thresholds.window == 4
    assert settings.tau_values == (0.01, 0.1) and settings.feedback_gains == (3,)
    assert settings.map_resolution == 12
    assert settings.ports == ("c++", "java") and settings.variants == 7
    again = settings_from_mapping(settings.as_dict())
    assert again == settings


@pytest.mark.parametrize(("text", "message"), [
    ("[plant]\nx = 1", r"unknown section \[plant\]; allowed: \[configuration\]"),
    ("[configuration]\ntheta3 = 1", r"\[configuration\] unknown parameter `theta3`; allowed: dt"),
    ("[configuration]\nfeedback_gain = -1", r"\[configuration\] `feedback_gain`"),
    ("[configuration]\nfeedback_gain = \"fast\"", r"\[configuration\] `feedback_gain`"),
    ("[thresholds]\nresidual = 0.1", r"\[thresholds\] unknown key `residual`; allowed: window"),
    ("[thresholds]\ndrift = 0",
     r"\[thresholds\] threshold `drift` must be a positive number; got 0"),
    ("[sweeps]\ntau = [0.1]", r"\[sweeps\] unknown key `tau`; allowed: actuator_time_constant"),
    ("[sweeps]\nfeedback_gain = 3", r"\[sweeps\] feedback_gain = 3: give a list"),
    ("[sweeps]\nmap_resolution = 1", r"\[sweeps\] map_resolution = 1: allowed are 0 \(no map\)"),
    ("[sweeps]\nmap_resolution = 201", r"\[sweeps\] map_resolution = 201: allowed are 0"),
    ("[sweeps]\nmap_resolution = 2.5", r"\[sweeps\] map_resolution = 2.5: allowed are 0"),
    ("[sweeps]\nmap_resolution = true", r"\[sweeps\] map_resolution = True: allowed are 0"),
    ("[sweeps]\nfeedback_gain = []", r"\[sweeps\] feedback_gain: give a non-empty list"),
    ("[sweeps]\ngamma_scale = [1, -2]", r"\[sweeps\] gamma_scale: -2 is not allowed"),
    ("[sweeps]\ngamma_scale = [1, true]", r"\[sweeps\] gamma_scale: True is not allowed"),
    ("[report]\nports = \"all\"", r"\[report\] ports = 'all': allowed are \"auto\""),
    ("[report]\nports = [\"fortran\"]", r"\[report\] ports: no port is named `fortran`"),
    ("[report]\njobs = 2", r"\[report\] unknown key `jobs`; allowed: ports, variants"),
    ("[report]\nvariants = 1", r"\[report\] variants = 1: allowed is a whole number from 2 to"),
    ("[report]\nvariants = 1001", r"\[report\] variants = 1001: allowed is a whole number"),
    ("[report]\nvariants = 5.5", r"\[report\] variants = 5.5: allowed is a whole number"),
    ("[report]\nvariants = true", r"\[report\] variants = True: allowed is a whole number"),
    ("configuration = 3", r"`configuration` must be a table"),
    ("[configuration\ntheta1 = 1", r"not valid TOML"),
])
def test_bad_settings_name_the_key(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ValueError, match=message) as caught:
        load_report_settings(path)
    assert str(caught.value).startswith(str(path))
    assert "\n" not in str(caught.value)


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        load_report_settings(tmp_path / "absent.toml")
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValueError, match="cannot be read"):
        load_report_settings(binary)


def test_too_many_sweep_values_are_refused():
    with pytest.raises(ValueError, match="at most 50"):
        ReportSettings(feedback_gains=tuple(float(k) for k in range(1, 60)))
