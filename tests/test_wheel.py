"""The package works from its wheel, outside the checkout, and carries no instructor material.

The wheel is built from this checkout (``pip wheel``) and installed with ``--no-deps``
into a fresh virtual environment.  Its third-party dependencies are lent by the
project's environment through a ``.pth`` line (a plain path: the project's own
editable installs, which live behind ``.pth`` hooks there, are not activated), so the
test needs no network and takes seconds to install.  Every command then runs from an
empty directory, as an instructor would run it after ``pip install adaptive-audit``.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from venvs import install_wheel

ROOT = Path(__file__).resolve().parent.parent
IN_CI = bool(os.environ.get("CI"))


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(python of the fresh environment, an empty working directory, its environment)."""
    root = tmp_path_factory.mktemp("wheel")
    # built from a copy: setuptools writes build/ and egg-info into the tree it builds,
    # and the checkout must not change under tests that run at the same time
    source = root / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".git", ".venv", "build", "*.egg-info", "__pycache__", ".*_cache", ".hypothesis"))
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                            "-w", str(root / "dist"), str(source)], capture_output=True,
                           text=True, timeout=600)
    assert built.returncode == 0, built.stderr[-2000:]
    (wheel,) = (root / "dist").glob("adaptive_audit-*.whl")
    python = install_wheel(wheel, root / "venv")
    work = root / "empty"
    work.mkdir()
    environment = {k: v for k, v in os.environ.items()
                   if k not in ("PYTHONPATH", "ADAPTIVE_AUDIT_INSTRUCTOR")}
    return python, work, environment


def run(installed, *arguments, timeout=900):
    python, work, environment = installed
    return subprocess.run([str(python.parent / "adaptive-audit"), *arguments], cwd=work,
                          capture_output=True, text=True, env=environment, timeout=timeout)


def test_the_wheel_is_the_installed_package_and_holds_no_instructor_material(installed):
    python, work, environment = installed
    probe = subprocess.run([str(python), "-c", """
import importlib.util, json, pathlib
import adaptive_audit
from adaptive_audit.exercises import InstructorMaterialMissingError, problems
try:
    problems(hidden=True)
    hidden = "loaded"
except InstructorMaterialMissingError as error:
    hidden = str(error)
root = pathlib.Path(adaptive_audit.__file__).parent
print(json.dumps({"package": str(root),
                  "instructor": importlib.util.find_spec("adaptive_audit_instructor") is not None,
                  "hidden": hidden, "points": sum(p.points for p in problems(hidden=False)),
                  "files": sorted(str(p.relative_to(root)) for p in root.rglob("*")
                                  if p.is_file() and "__pycache__" not in p.parts)}))
"""], cwd=work, capture_output=True, text=True, env=environment, timeout=120)
    assert probe.returncode == 0, probe.stderr
    found = json.loads(probe.stdout)
    assert not found["package"].startswith(str(ROOT)), found["package"]
    assert found["instructor"] is False
    assert "the hidden checks are the instructor's" in found["hidden"]
    files = found["files"]
    assert "templates/design_audit.html.j2" in files and "ports/cpp/adaptive_port.cpp" in files
    assert "exercises/handout/11_problems.ipynb" in files
    assert not any(name in f for f in files for name in ("hidden", "discrimination",
                                                          "reference_code"))
    # no hidden input is written anywhere in the installed package
    from adaptive_audit_instructor.hidden import P3_HIDDEN_STATES, P6_HIDDEN_REFERENCES

    text = "\n".join((Path(found["package"]) / f).read_text(errors="replace") for f in files)
    for literal in (repr(P3_HIDDEN_STATES[0]), repr(P6_HIDDEN_REFERENCES), "(0.3, 5.0, 2.0)"):
        assert literal not in text, literal
    # the points students see are the instructor's total
    from adaptive_audit.exercises import problems

    assert found["points"] == sum(p.points for p in problems())


def test_report_from_an_empty_directory(installed):
    result = run(installed, "report", "--out", "built", "--quiet")
    assert result.returncode == 0, result.stderr[-3000:]
    built = installed[1] / "built"
    html = (built / "design_audit.html").read_text()
    assert "Summary and verdict" in html and (built / "design_audit.pdf").stat().st_size > 10_000
    assert "not built from a git checkout" in html


def test_compare_cpp_from_an_empty_directory(installed):
    import shutil

    if shutil.which("g++") is None:
        if IN_CI:
            pytest.fail("g++ is required in CI")
        pytest.skip("no C++ compiler")
    result = run(installed, "compare", "--only", "c++", "--json")
    assert result.returncode == 0, result.stderr[-3000:]
    (port,) = json.loads(result.stdout)["ports"]
    assert port["language"] == "C++17" and port["status"] == "ok", port
    assert port["max_abs_diff_x"] < 1e-6, port


def test_assign_then_grade_one_submission_from_an_empty_directory(installed):
    work = installed[1]
    (work / "roster.csv").write_text("student_id,name\nana,Ana\n")
    result = run(installed, "assign", "--roster", "roster.csv", "--out", "handout")
    assert result.returncode == 0, result.stderr
    notebook = work / "handout" / "ana" / "12_more_problems.ipynb"
    assert notebook.is_file()
    (work / "subs").mkdir()
    (work / "subs" / "ana.ipynb").write_bytes(notebook.read_bytes())
    # without the instructor's material, grading stops in one line
    refused = run(installed, "grade", "subs", "--out", "graded")
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1, refused.stderr
    assert "grading needs the hidden checks" in refused.stderr
    assert not (work / "graded").exists()
    # with it, from the instructor's path
    graded = run(installed, "grade", "subs", "--out", "graded", "--roster", "roster.csv",
                 "--instructor", str(ROOT / "instructor"), "--no-pdf", "--quiet", "--jobs", "1")
    assert graded.returncode == 0, graded.stderr[-3000:]
    with open(work / "graded" / "gradebook.csv", newline="") as handle:
        (row,) = list(csv.DictReader(handle))
    assert row["student"] == "ana" and row["status"] == "graded", row
    assert float(row["score"]) == 0  # the handed-out notebook, unanswered
