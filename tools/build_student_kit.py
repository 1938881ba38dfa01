"""Build the student kit: everything a class receives, and nothing that holds an answer.

    python tools/build_student_kit.py [--out build/student-kit.zip]

The zip holds one folder, ``adaptive-audit-student/``:

* ``wheels/adaptive_audit-<version>-py3-none-any.whl``: the package, built from this
  checkout (``pip wheel``), which has the lessons' library and the public checks and
  neither the instructor's package nor the worked solutions;
* ``lessons/``: the ten lesson notebooks, executed;
* ``exercises/``: the two exercise notebooks as students get them (stubs, public
  checks);
* ``STUDENT.md``: how to install it, work, check and submit.

Per-student variants of the exercise notebooks come from ``adaptive-audit assign
--roster``; they hold only parameters.  ``tests/test_student_kit.py`` unpacks the kit
into an empty folder, installs it offline and screens it for every expected value of
the hidden checks.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOP = "adaptive-audit-student"
EXERCISES = ("11_problems", "12_more_problems")
#: What a wheel must never hold: the instructor's package and the worked solutions.
FORBIDDEN = ("adaptive_audit_instructor", "solutions/", "reference_code", "hidden.py")

STUDENT_GUIDE = """\
# adaptive-audit: the student kit

Chapter 18, Lesson 5: *Limitations and Need for Structural Knowledge of
Nonlinearities*. This folder holds the course's Python package, the ten lesson
notebooks and the two exercise notebooks. You need Python 3.11 or newer.

## Install (once)

    python3 -m venv .venv
    . .venv/bin/activate            # Windows: .venv\\Scripts\\activate
    pip install "{wheel}[student]"

This installs the package with what the notebooks need (sympy for the exercises,
JupyterLab and ipywidgets for the sliders) from PyPI. Offline, give pip a folder of
wheels your instructor provides: `pip install --no-index --find-links WHEELS ...`.

## Work

    jupyter lab

Open `lessons/` first, in order: each notebook derives, simulates and checks one part
of the lesson, and you may change any parameter and run it again.

The exercises are in `exercises/` (or the notebooks your instructor sent you, with
your own numbers in their `EXERCISE_PARAMETERS` cell: use those, and do not change
that cell). In each problem:

1. `describe(n)` prints the problem with your numbers, what to define, of which kind,
   to what precision, and for how many points;
2. write your answer in the cell that says `# YOUR CODE HERE`, removing the `raise
   NotImplementedError`;
3. run `check(n, globals())`: the public checks. Where a property of an answer can be
   checked without knowing the answer (an identity, a Lyapunov derivative, a scaling)
   they check it and say what is wrong and where in the lesson to look; elsewhere they
   check only the form (a finite number, a boolean, one of the options), for no points.
   Every value is judged after you submit, by checks you do not see.

## Submit

Save each exercise notebook (with its outputs) and hand in the `.ipynb` files as your
instructor asks. The grader runs them from the top in a fresh kernel, so make sure
"Restart kernel and run all cells" works.
"""


def build_wheel(into: Path) -> Path:
    """``pip wheel`` of a copy of the checkout (setuptools writes into the tree it builds)."""
    source = into / "source"
    anywhere = shutil.ignore_patterns("*.egg-info", "__pycache__", ".*_cache", ".hypothesis")

    def ignore(folder: str, names: list[str]) -> set[str]:
        skipped = set(anywhere(folder, names))
        if Path(folder) == ROOT:  # the checkout's own outputs, not the package's folders
            skipped |= {".git", ".venv", "build", "dist", "report"} & set(names)
        return skipped
    shutil.copytree(ROOT, source, ignore=ignore)
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                            "-w", str(into / "dist"), str(source)], capture_output=True,
                           text=True, timeout=900)
    if built.returncode != 0:
        raise SystemExit(f"pip wheel failed: {built.stderr.strip()[-500:]}")
    (wheel,) = (into / "dist").glob("adaptive_audit-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        held = [n for n in archive.namelist() if any(f in n for f in FORBIDDEN)]
    if held:
        raise SystemExit(f"the wheel holds instructor material: {', '.join(held[:5])}")
    return wheel


def build_kit(out: Path) -> Path:
    """Write the kit's zip to ``out`` and return it."""
    lessons = sorted(p for p in (ROOT / "lessons").glob("*.ipynb")
                     if p.stem not in EXERCISES)
    missing = [n for n in EXERCISES if not (ROOT / "lessons" / f"{n}.ipynb").is_file()]
    if missing or not lessons:
        raise SystemExit(f"lessons/ lacks {', '.join(missing) or 'the lesson notebooks'}: "
                         "run make notebooks first")
    with tempfile.TemporaryDirectory(prefix="student-kit-") as scratch:
        wheel = build_wheel(Path(scratch))
        out.parent.mkdir(parents=True, exist_ok=True)
        partial = out.with_name(out.name + ".partial")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as kit:
            kit.write(wheel, f"{TOP}/wheels/{wheel.name}")
            for path in lessons:
                kit.write(path, f"{TOP}/lessons/{path.name}")
            for name in EXERCISES:
                kit.write(ROOT / "lessons" / f"{name}.ipynb", f"{TOP}/exercises/{name}.ipynb")
            kit.writestr(f"{TOP}/STUDENT.md",
                         STUDENT_GUIDE.format(wheel=f"wheels/{wheel.name}"))
        partial.replace(out)  # a whole kit or none
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "student-kit.zip",
                        help="the zip to write (default: build/student-kit.zip)")
    arguments = parser.parse_args(argv)
    if arguments.out.suffix != ".zip":
        parser.error(f"--out {arguments.out}: the kit is a .zip file")
    path = build_kit(arguments.out.resolve())
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
