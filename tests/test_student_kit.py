"""The student kit holds no answer, and its STUDENT.md path works from an empty folder.

The kit is built as an instructor builds it (``tools/build_student_kit.py``), unpacked
into an empty folder and its wheel installed offline into a fresh virtual environment
(third-party dependencies lent by the project's environment, as in test_wheel.py).
Every file of the kit, and every file inside its wheel, is then screened for every
expected value of the hidden checks on five students' variants (to 4 and 6
significant figures) and for the reference formulas the hidden checks compare with,
as sympy prints them.  The lesson's own numbers are not screened: the lesson prints
its problems' solutions, which is why a class gets variants.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from adaptive_audit.exercises import instructor_available, parameters, problems
from adaptive_audit.grading.roster import variant_parameters
from venvs import install_wheel

ROOT = Path(__file__).resolve().parent.parent
VARIANTS = ("s001", "s002", "s003", "s004", "s005")

pytestmark = [pytest.mark.skipif(not instructor_available(),
                                 reason="the screen needs the hidden checks"),
              pytest.mark.xdist_group("student-kit")]


@pytest.fixture(scope="module")
def kit(tmp_path_factory):
    """(the unpacked kit's folder, the python of a fresh environment with its wheel)."""
    root = tmp_path_factory.mktemp("kit")
    built = subprocess.run([sys.executable, str(ROOT / "tools" / "build_student_kit.py"),
                            "--out", str(root / "student-kit.zip")], capture_output=True,
                           text=True, timeout=900)
    assert built.returncode == 0, built.stderr[-2000:]
    empty = root / "empty"
    empty.mkdir()
    with zipfile.ZipFile(root / "student-kit.zip") as archive:
        archive.extractall(empty)
    folder = empty / "adaptive-audit-student"
    (wheel,) = (folder / "wheels").glob("adaptive_audit-*.whl")
    python = install_wheel(wheel, root / "venv")
    return folder, python


def _texts(folder: Path) -> dict[str, str]:
    """Every text in the kit and in its wheel, by where it is."""
    texts = {}
    for path in folder.rglob("*"):
        if path.suffix == ".whl":
            with zipfile.ZipFile(path) as wheel:
                for name in wheel.namelist():
                    data = wheel.read(name)
                    if b"\0" not in data[:4096]:
                        texts[f"{path.name}:{name}"] = data.decode("utf-8", "replace")
        elif path.is_file():
            texts[str(path.relative_to(folder))] = path.read_text(encoding="utf-8",
                                                                  errors="replace")
    return texts


#: Package data of random numbers (the truth screen's plants), screened only for values
#: to 6 significant figures: at 4, some of its thousands of numbers match by chance.
DATA = re.compile(r"\.json$")


def _digits(text: str) -> int:
    return len(re.sub(r"\D", "", text.lstrip("-0.").split("e")[0]))


def _numbers(value) -> set[str]:
    """A value to 4 and to 6 significant figures (the renderings that name it)."""
    if isinstance(value, (bool, np.bool_, str)) or value is None:
        return set()
    if isinstance(value, (list, tuple, np.ndarray)):
        return set().union(*(_numbers(v) for v in np.ravel(np.asarray(value, dtype=object))))
    number = float(value)
    if not math.isfinite(number) or number.is_integer():
        return set()
    return {text for text in (f"{number:.4g}", f"{number:.6g}") if _digits(text) >= 4}


def _screened() -> list[tuple[str, str]]:
    """(what, text) for every hidden expected value on the variants, and every formula.

    A value that is one of the check's own inputs or the variant's parameters (the
    best weight is the gain it is asked at) is given to the student, not screened."""
    from adaptive_audit_instructor import references

    found = []
    for variant in VARIANTS:
        for item in problems():
            values = parameters(item.number, variant_parameters(variant))
            for check in item.checks:
                if not check.hidden or check.expected is None:
                    continue
                given = set(values.values()) | {float(a) for arguments in (
                    check.inputs(values) if check.inputs else ()) for a in arguments}
                wants = check.expected(values)
                for want in (wants if isinstance(wants, list) else [wants]):
                    if isinstance(want, float) and want in given:
                        continue
                    for text in _numbers(want):
                        found.append((f"Problem {item.number} {check.id} ({variant})", text))
    formulas = [references.p1_control({}), references.p1_law(1)({}),
                references.p1_law(2)({}), references.p3_alpha(),
                references.p4_multiplier(), references.p5_mismatch()]
    for formula in formulas:
        for text in {str(formula), str(sp.expand(formula)), sp.srepr(formula)}:
            found.append((f"the formula {formula}", text))
    return found


def test_the_kit_holds_no_solution_and_no_instructor_material(kit):
    folder, _ = kit
    names = {str(p.relative_to(folder)) for p in folder.rglob("*")}
    assert "STUDENT.md" in names and "exercises/11_problems.ipynb" in names
    assert len([n for n in names if n.startswith("lessons/") and n.endswith(".ipynb")]) == 10
    wheel = next(folder.glob("wheels/*.whl"))
    with zipfile.ZipFile(wheel) as archive:
        members = archive.namelist()
    assert not [n for n in names | set(members)
                if re.search(r"solutions|adaptive_audit_instructor|reference_code", n)]
    for name in ("11_problems", "12_more_problems"):
        text = (folder / "exercises" / f"{name}.ipynb").read_text(encoding="utf-8")
        assert "BEGIN SOLUTION" not in text and "raise NotImplementedError" in text


def test_no_expected_value_or_reference_formula_is_in_the_kit(kit):
    folder, _ = kit
    texts = _texts(folder)
    leaks = sorted({f"{what}: {value!r} in {where}" for what, value in _screened()
                    for where, text in texts.items()
                    if (not DATA.search(where) or _digits(value) >= 6)
                    and re.search(r"(?<![\w.])" + re.escape(value) + r"(?![\w])", text)})
    assert not leaks, "\n".join(leaks[:30])


def test_the_screen_finds_a_planted_value():
    """The screen is not vacuous: a variant's rho and a formula are found when planted."""
    from adaptive_audit_instructor.references import p2_radius, p4_multiplier

    rho = p2_radius(parameters(2, variant_parameters("s001")))
    planted = {"note.md": f"the radius is {rho:.4g}", "code.py": f"m = {p4_multiplier()}"}
    hits = {where for what, value in _screened() for where, text in planted.items()
            if re.search(r"(?<![\w.])" + re.escape(value) + r"(?![\w])", text)}
    assert hits == {"note.md", "code.py"}


def test_the_student_path_works_from_an_empty_folder(kit):
    """What STUDENT.md says, from the unpacked kit: import, describe, check; no hidden
    checks can be loaded, and a check's feedback holds no value."""
    folder, python = kit
    assert "pip install" in (folder / "STUDENT.md").read_text(encoding="utf-8")
    environment = {k: v for k, v in os.environ.items()
                   if k not in ("PYTHONPATH", "ADAPTIVE_AUDIT_INSTRUCTOR")}
    probe = subprocess.run([str(python), "-c", """
import math
from adaptive_audit.exercises import check, describe, instructor_available
assert not instructor_available()
params = {2: {"delta_bar": 0.3, "k": 5.0, "epsilon": 2.0}}
print(describe(2, params))
namespace = {"EXERCISE_PARAMETERS": params, "rho": 0.2,
             "best_epsilon": lambda k: k, "radius": lambda d, k, e: d / k}
print(check(2, namespace))
"""], cwd=folder, capture_output=True, text=True, env=environment, timeout=300)
    assert probe.returncode == 0, probe.stderr[-2000:]
    out = probe.stdout
    assert "Problem 2: Ultimate bound" in out and "public checks" in out
    assert "[PASS] rho" in out and "points of hidden checks, graded after submission" in out
    # the right radius for these numbers, 0.3 / sqrt(2 * 2 * (5 - 1)) = 0.075, is nowhere
    assert "0.075" not in out
