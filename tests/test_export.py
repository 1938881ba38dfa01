"""CSV/JSON writers and atomic replacement."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from adaptive_audit import run_case_study, simulate, write_case_study
from adaptive_audit.configuration import Configuration
from adaptive_audit.export import (
    CASE_STUDY_COLUMNS,
    case_study_table,
    trajectory_table,
    write_csv,
    write_json,
    write_text_atomically,
)


def test_trajectory_csv_round_trips(tmp_path):
    run = simulate(Configuration(final_time=1.0), "hidden")
    path = write_csv(tmp_path / "t.csv", *trajectory_table(run))
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 1001
    np.testing.assert_array_equal([float(r["x"]) for r in rows], run.x)  # 17 digits: exact
    np.testing.assert_array_equal([float(r["residual"]) for r in rows], run.residual)


def test_case_study_table_has_the_lesson_schema():
    case = run_case_study(Configuration(final_time=0.5))
    columns, data = case_study_table(case.matched, case.hidden)
    assert columns == CASE_STUDY_COLUMNS
    assert columns[:4] == ("time", "reference", "x_matched", "x_hidden")
    np.testing.assert_array_equal(data[:, 3], case.hidden.x)


def test_case_study_table_rejects_different_grids():
    a = simulate(Configuration(final_time=0.5), "matched")
    b = simulate(Configuration(final_time=0.6), "hidden")
    with pytest.raises(ValueError, match="share one time grid"):
        case_study_table(a, b)


def test_write_json_refuses_nan(tmp_path):
    with pytest.raises(ValueError):
        write_json(tmp_path / "x.json", {"value": math.nan})
    assert not (tmp_path / "x.json").exists()
    write_json(tmp_path / "x.json", {"value": 1.5})
    assert json.loads((tmp_path / "x.json").read_text()) == {"value": 1.5}


def test_interrupted_write_leaves_target_untouched(tmp_path):
    target = tmp_path / "keep.txt"
    write_text_atomically(target, "good\n")

    class SimulatedCrashError(Exception):
        pass

    from adaptive_audit.export import write_atomically

    def emit(stream):
        stream.write("half")
        raise SimulatedCrashError

    with pytest.raises(SimulatedCrashError):
        write_atomically(target, emit)
    assert target.read_text() == "good\n"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


def test_case_study_files(tmp_path):
    paths = write_case_study(run_case_study(Configuration(final_time=1.0)), tmp_path / "out")
    summary = json.loads(paths["json"].read_text())
    assert summary["matched"]["scenario"] == "matched"
    assert summary["hidden"]["parameters"]["disturbance_amplitude"] == 0.08
    for role in ("tracking", "estimates", "residual"):
        assert paths[role].read_bytes()[:4] == b"\x89PNG"
