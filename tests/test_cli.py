"""End-to-end tests of the ``adaptive-audit`` command line."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import pytest

from adaptive_audit import Configuration
from adaptive_audit.cli import main

COMMAND = [sys.executable, "-m", "adaptive_audit"]


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*COMMAND, *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(("scenario", "line"), [
    ("matched", "Matched-model RMS error: 0.038922"),
    ("hidden", "Hidden-actuator RMS error: 0.045067"),
])
def test_plain_output_prints_like_the_lesson(scenario, line):
    result = run("simulate", "--scenario", scenario)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == line


def test_json_contract():
    result = run("simulate", "--scenario", "hidden", "--json", "--set", "gamma1=6")
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert payload["scenario"] == "hidden"
    assert set(payload["parameters"]) == set(Configuration.names())
    assert payload["parameters"]["gamma1"] == 6.0
    assert payload["parameters"]["disturbance_amplitude"] == 0.08
    assert isinstance(payload["rms_error"], float) and payload["rms_error"] > 0
    assert len(payload["theta_hat_final"]) == 2
    assert payload["diverged"] is False and payload["divergence_time"] is None


def test_json_reports_divergence_as_a_result():
    result = run("simulate", "--scenario", "matched", "--json", "--set", "theta2=1",
                 "--set", "gamma1=0", "--set", "gamma2=0", "--set", "reference_amplitude=0",
                 "--set", "x0=2", "--set", "final_time=1")
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert payload["diverged"] is True
    # x' = x^3 - 2.2x from x0 = 2 reaches 25 at ln(...)/(2 a) (closed form, test_simulate).
    a = 2.2
    expected = math.log((1 / 625 - 1 / a) / (0.25 - 1 / a)) / (2 * a)
    assert payload["divergence_time"] == pytest.approx(expected, abs=1e-8)
    assert all(math.isfinite(v) for v in payload["theta_hat_final"])


def test_csv_and_plot_outputs(tmp_path):
    csv_path, plot_path = tmp_path / "run.csv", tmp_path / "run.png"
    result = run("simulate", "--scenario", "matched", "--set", "final_time=2",
                 "--csv", str(csv_path), "--plot", str(plot_path))
    assert result.returncode == 0, result.stderr
    rows = list(csv.DictReader(csv_path.open()))
    assert len(rows) == 2001
    assert float(rows[0]["x"]) == 0.25 and float(rows[-1]["time"]) == 2.0
    assert plot_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*.tmp"))


def test_case_study_writes_its_files(tmp_path):
    out = tmp_path / "build"
    result = run("case-study", "--out", str(out), "--set", "final_time=3")
    assert result.returncode == 0, result.stderr
    names = {p.name for p in out.iterdir()}
    assert names == {"case_study.csv", "case_study.json", "tracking.png", "estimates.png",
                     "residual.png"}
    summary = json.loads((out / "case_study.json").read_text())
    assert summary["hidden"]["parameters"]["final_time"] == 3.0


BAD_INPUTS = [
    (["--set", "tau=0.1"], "unknown parameter `tau`"),
    (["--set", "gamma1=fast"], "`gamma1` must be a number; got 'fast'"),
    (["--set", "gamma1=nan"], "`gamma1` must be finite"),
    (["--set", "theta1=inf"], "`theta1` must be finite"),
    (["--set", "actuator_time_constant=0"], "`actuator_time_constant` must be positive"),
    (["--set", "actuator_time_constant=-0.2"], "`actuator_time_constant` must be positive"),
    (["--set", "feedback_gain=-3"], "`feedback_gain` must be positive"),
    (["--set", "gamma2=-1"], "`gamma2` must be >= 0"),
    (["--set", "final_time=0"], "`final_time` must be positive"),
    (["--set", "dt=0"], "`dt` must be positive"),
    (["--set", "dt=-0.01"], "`dt` must be positive"),
    (["--set", "dt=50"], "`dt` must not exceed `final_time`"),
    (["--set", "gamma1"], "`gamma1` is not an assignment"),
    (["--csv", "/nonexistent-dir/run.csv"], "directory /nonexistent-dir does not exist"),
    (["--plot", "/nonexistent-dir/run.png"], "directory /nonexistent-dir does not exist"),
    (["--plot", "run.gif"], "the file name must end in .png, .pdf, .svg"),
    (["--csv", "."], "is a directory"),
]


@pytest.mark.parametrize(("extra", "message"), BAD_INPUTS)
def test_bad_input_is_one_line_exit_2(capsys, extra, message):
    status = main(["simulate", "--scenario", "matched", *extra])
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], captured.err


@pytest.mark.parametrize(("args", "message"), [
    (["simulate", "--scenario", "linear"], "invalid choice: 'linear'"),
    (["simulate"], "the following arguments are required: --scenario"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
])
def test_argument_errors_are_one_line_exit_2(capsys, args, message):
    assert main(args) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]


def test_console_script_bad_input_has_no_traceback():
    result = run("simulate", "--scenario", "hidden", "--set", "actuator_time_constant=-1")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert result.stderr.strip() == (
        "adaptive-audit: error: `actuator_time_constant` must be positive (seconds); got -1.0.")


def test_failed_write_keeps_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "run.csv"
    path.write_text("previous good content\n")

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("numpy.savetxt", broken)
    status = main(["simulate", "--scenario", "matched", "--set", "final_time=0.5",
                   "--csv", str(path)])
    assert status == 2
    assert path.read_text() == "previous good content\n"
    assert not list(tmp_path.glob(".*.tmp"))


# -- report --------------------------------------------------------------------------------

SMALL_REPORT = """
[sweeps]
actuator_time_constant = [0.12]
gamma_scale = [1.0]
feedback_gain = [3.0]
map_resolution = 3

[report]
ports = "none"
variants = 4
truth_screen = false
"""


def test_report_builds_then_reuses_its_cache(tmp_path):
    config = tmp_path / "small.toml"
    config.write_text(SMALL_REPORT, encoding="utf-8")
    out = tmp_path / "build"
    first = run("report", "--config", str(config), "--out", str(out), "--format", "html")
    assert first.returncode == 0, first.stderr
    assert "Matched-model: RMS error 0.038922; The adaptive design is justified" in first.stdout
    assert "Hidden-actuator: RMS error 0.045067; Revise the model class" in first.stdout
    assert "[11/11] four-language comparison" in first.stderr  # progress
    assert (out / "design_audit.html").is_file() and not (out / "design_audit.pdf").exists()
    second = run("report", "--config", str(config), "--out", str(out), "--format", "html",
                 "--quiet")
    assert second.returncode == 0 and "(experiments from the cache)" in second.stdout
    assert second.stderr == ""
    changed = run("report", "--config", str(config), "--out", str(out), "--format", "html",
                  "--quiet", "--set", "theta1=0.9")
    assert changed.returncode == 0 and "from the cache" not in changed.stdout


@pytest.mark.parametrize(("text", "message"), [
    ("[plant]\n", "unknown section [plant]; allowed: [configuration], [thresholds]"),
    ("[configuration]\ngain = 3\n", "[configuration] unknown parameter `gain`; allowed:"),
    ("[thresholds]\nwindow = -1\n", "[thresholds] threshold `window` must be a positive"),
    ("[sweeps]\nfeedback_gain = [0]\n", "[sweeps] feedback_gain: 0 is not allowed"),
    ("not toml at all", "not valid TOML"),
])
def test_report_bad_config_is_one_line_exit_2(tmp_path, text, message):
    config = tmp_path / "bad.toml"
    config.write_text(text, encoding="utf-8")
    result = run("report", "--config", str(config), "--out", str(tmp_path / "out"))
    assert result.returncode == 2
    assert message in result.stderr and str(config) in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("args", "message"), [
    (["--format", "docx"], "invalid choice: 'docx'"),
    (["--set", "theta9=1"], "--set: unknown parameter `theta9`"),
    (["--config", "/no/such/file.toml"], "/no/such/file.toml: no such file."),
])
def test_report_bad_arguments_exit_2(capsys, args, message):
    assert main(["report", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_report_out_must_be_a_directory(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("keep me")
    assert main(["report", "--out", str(blocker / "sub")]) == 2
    assert "is not a directory" in capsys.readouterr().err
    assert blocker.read_text() == "keep me"


def test_report_broken_template_exit_1_keeps_previous(tmp_path, capsys):
    templates = tmp_path / "templates"
    templates.mkdir()
    (templates / "design_audit.html.j2").write_text("{% if %}", encoding="utf-8")
    config = tmp_path / "small.toml"
    config.write_text(SMALL_REPORT, encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    (out / "design_audit.html").write_text("the last good report")
    status = main(["report", "--config", str(config), "--out", str(out),
                   "--templates", str(templates)])
    err = capsys.readouterr().err
    assert status == 1
    assert "report not built, the previous one is unchanged" in err and "line 1" in err
    # one line and no progress: the template is checked before any experiment runs
    assert len(err.strip().splitlines()) == 1, err
    assert (out / "design_audit.html").read_text() == "the last good report"


def test_grade_without_the_hidden_checks_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    from adaptive_audit.exercises import INSTRUCTOR_VARIABLE

    (tmp_path / "subs").mkdir()
    monkeypatch.setenv(INSTRUCTOR_VARIABLE, "")  # restored (unset) afterwards
    status = main(["grade", str(tmp_path / "subs"), "--out", str(tmp_path / "out"),
                   "--instructor", str(tmp_path)])
    error = capsys.readouterr().err
    assert status == 2 and error.count("\n") == 1, error
    assert "grading needs the hidden checks" in error and "instructor" in error
    assert not (tmp_path / "out").exists()


def test_a_missing_extra_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    """`assign` without the grading extra: which extra to install, exit 2, no traceback."""
    for name in [m for m in sys.modules if m == "nbformat" or m.startswith("nbformat.")
                 or m == "adaptive_audit.grading.assign"]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "nbformat", None)  # import nbformat now fails
    status = main(["assign", "--out", str(tmp_path / "handout")])
    error = capsys.readouterr().err
    assert status == 2 and error.count("\n") == 1, error
    assert 'pip install "adaptive-audit[grading]"' in error and "nbformat" in error
    assert not (tmp_path / "handout").exists()


def test_map_writes_its_cells_and_summarises_them(tmp_path):
    table, figure = tmp_path / "map.csv", tmp_path / "map.png"
    result = run("map", "--size", "3", "--tau", "0.02", "0.5", "--gain", "1", "9",
                 "--workers", "1", "--csv", str(table), "--plot", str(figure))
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("9 closed loops in ") and "0 diverged" in result.stdout
    rows = list(csv.DictReader(table.open()))
    assert [float(r["actuator_time_constant"]) for r in rows[::3]] == pytest.approx(
        [0.02, 0.1, 0.5])  # geometric: sqrt(0.02 * 0.5) = 0.1
    assert [float(r["feedback_gain"]) for r in rows[:3]] == pytest.approx([1.0, 3.0, 9.0])
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "9/9 closed loops" in result.stderr


def test_map_json_names_the_worst_cell():
    result = run("map", "--size", "2", "--tau", "0.05", "0.5", "--gain", "1", "10",
                 "--json", "--quiet")
    assert result.returncode == 0 and result.stderr == ""
    data = json.loads(result.stdout)
    assert data["cells"] == 4 and data["diverged"] == 0
    assert data["worst_time_constant"] in (0.05, 0.5) and data["worst_gain"] in (1.0, 10.0)
    assert data["worst_ratio"] > 1


@pytest.mark.parametrize(("args", "message"), [
    (["--size", "1"], "--size 1: allowed are 2 to 400 cells per axis"),
    (["--tau", "1", "0.1"], "--tau 1 0.1: give MIN < MAX, both positive"),
    (["--gain", "0", "3"], "--gain 0 3: give MIN < MAX, both positive"),
    (["--workers", "0"], "--workers 0: must be at least 1"),
    (["--workers", "2", "--scheduler", "local:2"], "not allowed with argument --workers"),
    (["--scheduler", "nowhere:"], "--scheduler"),
    (["--plot", "map.gif"], "the file name must end in .png, .pdf, .svg"),
])
def test_map_bad_arguments_are_one_line_exit_2(capsys, args, message):
    assert main(["map", "--size", "2", *args]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], lines
