"""What the grading tests share: the fast limits, the gradebook reader, hand counts.

Expected scores are counted by hand from the declared points (Problem 2: rho 2,
best_epsilon 1 public + 1 hidden, radius 1 public + 2 hidden = 7), not read from the
grader.
"""

from __future__ import annotations

import csv
import hashlib
import os
from pathlib import Path

from adaptive_audit.exercises import problems
from adaptive_audit.grading.grader import GradeSettings

ROOT = Path(__file__).resolve().parent.parent
IN_CI = bool(os.environ.get("CI"))
FAST = GradeSettings(jobs=2, timeout=90, cell_timeout=8, memory_mb=3072, pdf=False)
TOTAL = sum(p.points for p in problems())


def tree_digest(folder: Path) -> str:
    digest = hashlib.sha256()
    for path in sorted(folder.rglob("*")):
        digest.update(str(path.relative_to(folder)).encode())
        if path.is_file():
            digest.update(path.read_bytes())
    return digest.hexdigest()


def rows_of(out: Path) -> dict[str, dict[str, str]]:
    with open(out / "gradebook.csv", newline="") as stream:
        return {r["submission"] or r["student"]: r for r in csv.DictReader(stream)}


#: What the batch in tests/grading/conftest.py holds, and the status each must get.
UNSAFE_WITHOUT_SANDBOX = ("cheat_write.ipynb",)

EXPECTED_STATUS = {
    "good.ipynb": "graded", "notjson.ipynb": "invalid-notebook",
    "notnotebook.ipynb": "invalid-notebook", "future.ipynb": "invalid-notebook",
    "renamed.ipynb": "missing-answers", "raises.ipynb": "graded-with-errors",
    "loop.ipynb": "timeout", "dies.ipynb": "kernel-died", "memory.ipynb": "memory",
    "spam.ipynb": "graded", "cheat_write.ipynb": "graded-with-errors",
    # these three define rho and nothing else of Problem 2: the rest is missing
    "cheat_read.ipynb": "missing-answers", "cheat_patch.ipynb": "missing-answers",
    "cheat_print.ipynb": "missing-answers", "dup.ipynb": "duplicate", "dup": "duplicate",
    "empty": "empty", "library.ipynb": "graded",
}


def _expected(run) -> dict[str, str]:
    return {k: v for k, v in EXPECTED_STATUS.items()
            if run.sandboxed or k not in UNSAFE_WITHOUT_SANDBOX}

