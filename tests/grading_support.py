"""What the grading tests share: the fast limits, the gradebook reader, hand counts.

Expected scores are counted by hand from the declared points (Problem 2: rho 2,
best_epsilon 1 public + 1 hidden, radius 1 public + 2 hidden = 7), not read from the
grader.
"""

from __future__ import annotations

import csv
import hashlib
import os
import sys
from pathlib import Path

from adaptive_audit.exercises import problems
from adaptive_audit.grading.grader import GradeSettings

ROOT = Path(__file__).resolve().parent.parent
IN_CI = bool(os.environ.get("CI"))
FAST = GradeSettings(jobs=2, timeout=90, cell_timeout=8, memory_mb=3072, pdf=False)
TOTAL = sum(p.points for p in problems())


def private_temp(tmp_path: Path) -> dict[str, str]:
    """An environment whose temporary folder lies in ``tmp_path``.

    For programs a test kills with SIGKILL (a grader or a cluster worker, to play a
    crash): nothing can clean up after that signal, so their scratch folders (a staged
    copy of the package each) go where pytest's own tmp folders are pruned, not into
    the machine's ``/tmp``.
    """
    folder = tmp_path / "tmp"
    folder.mkdir(exist_ok=True)
    return {**os.environ, "TMPDIR": str(folder)}


def process_alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped, counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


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
    "memory_lie.ipynb": "graded-with-errors",
    "spam.ipynb": "graded", "cheat_write.ipynb": "graded-with-errors",
    # these three define rho and nothing else of Problem 2: the rest is missing
    "cheat_read.ipynb": "missing-answers", "cheat_patch.ipynb": "missing-answers",
    "cheat_print.ipynb": "missing-answers", "dup.ipynb": "duplicate", "dup": "duplicate",
    "empty": "empty", "library.ipynb": "graded",
}


def _expected(run) -> dict[str, str]:
    return {k: v for k, v in EXPECTED_STATUS.items()
            if run.sandboxed or k not in UNSAFE_WITHOUT_SANDBOX}



#: The unprivileged user the security tests grade as (and whose limits they check).
NOBODY = 65534


def closed_ancestor(path: Path) -> Path | None:
    """The highest folder above ``path`` that other users may not enter, if any."""
    for parent in reversed(path.parents):
        if parent != Path("/") and not parent.stat().st_mode & 0o001:
            return parent
    return None


def _nobody_reads() -> list[Path]:
    """What ``nobody`` must read to run this suite's Python: the interpreter's install,
    the environment, the checkout (as an unprivileged grader would see it), and the
    folders the project's installs point into."""
    import importlib.util

    paths = {Path(sys.base_prefix).resolve(), Path(sys.prefix).resolve(), ROOT.resolve()}
    for package in ("adaptive_audit", "adaptive_audit_instructor"):
        spec = importlib.util.find_spec(package)
        if spec is not None and spec.origin:
            paths.add(Path(spec.origin).resolve().parent.parent)
    # a folder inside another one is shown with it
    return sorted(p for p in paths if not any(p != q and p.is_relative_to(q) for q in paths))


def as_nobody(command: list[str]) -> list[str]:
    """``command`` run as ``nobody`` (by root), with this interpreter reachable.

    Where the interpreter, the environment or the project lie below a folder that only
    root may enter (``/root/.pyenv``, a checkout in a private home), ``nobody`` is shown,
    in a mount namespace of its own, an empty folder there with just those paths bound
    read-only into it, so the tests do not depend on where the checkout lies."""
    command = ["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups",
               "--inh-caps=-all", "--bounding-set=-all", "--", *command]
    closed: dict[Path, list[Path]] = {}
    for path in _nobody_reads():
        top = closed_ancestor(path)
        if top is not None:
            closed.setdefault(top, []).append(path)
    if not closed:
        return command
    mounts: list[str] = []
    for top, paths in closed.items():
        mounts += ["--tmpfs", str(top)]
        folders = sorted({f for p in paths for f in p.parents
                          if f.is_relative_to(top) and f != top})
        for folder in folders:
            mounts += ["--perms", "0755", "--dir", str(folder)]
        for path in paths:
            mounts += ["--ro-bind", str(path), str(path)]
    return ["bwrap", "--dev-bind", "/", "/", *mounts, "--", *command]


def nobody_cannot_run() -> str | None:
    """Why ``nobody`` cannot run this suite's Python here, or None if it can: a test
    that needs that user skips with this reason (an environment made with umask 077,
    say) instead of failing on where the checkout lies."""
    import subprocess

    probe = "import adaptive_audit, adaptive_audit_instructor, nbclient"
    try:
        result = subprocess.run(as_nobody([sys.executable, "-c", probe]), capture_output=True,
                                text=True, timeout=120)
    except OSError as error:
        return f"nobody cannot start this interpreter ({error})"
    if result.returncode != 0:
        lines = (result.stderr.strip() or "no message").splitlines()
        return f"nobody cannot run this interpreter here: {lines[-1][:200]}"
    return None


#: Problem 3 answered with a backstepping law that asks the library for a number (the
#: law itself is right), and a naive escape time of its own that is wrong.
LIBRARY_P3 = """
import math
import sympy as sp
structural_method = "backstepping"
x1, r, r_dot, theta_hat, c1 = sp.symbols("x1 r r_dot theta_hat c1")
virtual_control = r_dot - c1 * (x1 - r) - theta_hat * x1**2
def backstepping_law(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma):
    from adaptive_audit.metrics import optimal_young_epsilon
    one = optimal_young_epsilon(1.0)
    z1 = x1 - r
    z2 = x2 - (-c1 * z1 - theta_hat * x1**2 + r_dot)
    d1 = -c1 - 2 * theta_hat * x1
    rate = gamma * (z1 * x1**2 - z2 * d1 * x1**2)
    u = -z1 - c2 * z2 + d1 * (x2 + theta_hat * x1**2) - x1**2 * rate + c1 * r_dot + r_ddot
    return one * u, rate
def naive_escape_time(theta, x1_0):
    return -1.0
"""
