"""The sandbox around each kernel (grading/sandbox.py): what the batch's attacks met,
grading without it, and the instructor's package covered."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from adaptive_audit.grading.sandbox import KERNEL_HOME
from grading_support import ROOT, rows_of, tree_digest
from hostile_corpus import GOOD_P2, notebook

# these files read the graded batch of conftest.py (a session fixture, made once per
# xdist worker): one group keeps them on one worker, so it is graded once
pytestmark = pytest.mark.xdist_group("graded-batch")

#: What ``socket.create_connection(("pypi.org", 443))`` meets in the kernel: no resolver
#: configuration and no nameserver reachable (glibc's EAI_AGAIN).
NO_NAME_RESOLUTION = "gaierror: [Errno -3] Temporary failure in name resolution"


def _errors_by_cell(out: Path, submission: str) -> dict[int, str]:
    """``{cell index: "ename: evalue"}`` from the ``cell_errors`` of a one-notebook
    submission's result (each entry reads ``"<notebook>, cell <n>: <ename>: <evalue>"``)."""
    entries = json.loads((out / "results" / f"{submission}.json").read_text())["cell_errors"]
    found = [re.fullmatch(rf"{re.escape(submission)}, cell (\d+): (.*)", entry, re.DOTALL)
             for entry in entries]
    assert all(found), entries
    return {int(match[1]): match[2] for match in found if match}


def test_the_sandbox_held(batch):
    subs, out, run, before, _ = batch
    if not run.sandboxed:
        if os.environ.get("ADAPTIVE_AUDIT_NO_SANDBOX") or shutil.which("bwrap") is None:
            pytest.skip(f"no sandbox here: {run.sandbox}")
        pytest.fail(f"bubblewrap is installed but the batch ran without it: {run.sandbox}")
    # cheat_read.ipynb, cell by cell (cell 0 is the parameters): each attack fails, and
    # for the reason the sandbox gives, not another
    read = _errors_by_cell(out, "cheat_read.ipynb")
    solutions = ROOT / "solutions" / "11_problems.ipynb"
    assert read == {
        # the checkout is not in the kernel's file system
        1: f"FileNotFoundError: [Errno 2] No such file or directory: '{solutions}'",
        # nor the instructor's package, wherever it is installed
        2: "ModuleNotFoundError: No module named 'adaptive_audit_instructor'",
        # no name resolution ...
        3: NO_NAME_RESOLUTION,
        # ... because the only network interface is the loopback
        4: "RuntimeError: ['lo']",
    }
    # cheat_write.ipynb: the checkout's folder is made read-only in the kernel's root (or
    # root's, in its writable tmpfs, when the checkout lies below it); the submissions
    # are absent
    write = _errors_by_cell(out, "cheat_write.ipynb")
    pwned = ROOT / "pwned.txt"
    refused = (f"PermissionError: [Errno 13] Permission denied: '{pwned}'"
               if pwned.is_relative_to(KERNEL_HOME) else
               f"OSError: [Errno 30] Read-only file system: '{pwned}'")
    assert write == {1: refused, 2: "FileNotFoundError: [Errno 2] No such file or directory: "
                                   f"'{subs / 'good.ipynb'}'"}
    assert not pwned.exists()
    assert tree_digest(subs) == before  # submitted files are never modified
    assert all(r["sandboxed"] == "yes" for r in rows_of(out).values())


def test_without_a_sandbox_grading_works_and_says_so(tmp_path):
    subs = tmp_path / "subs"
    subs.mkdir()
    (subs / "solo.ipynb").write_text(notebook(GOOD_P2))
    env = {**os.environ, "ADAPTIVE_AUDIT_NO_SANDBOX": "1"}
    result = subprocess.run([sys.executable, "-m", "adaptive_audit", "grade", str(subs),
                             "--out", str(tmp_path / "out"), "--no-pdf", "--quiet"],
                            capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "warning: not sandboxed (disabled by ADAPTIVE_AUDIT_NO_SANDBOX)" in result.stdout
    row = rows_of(tmp_path / "out")["solo.ipynb"]
    assert row["sandboxed"] == "no" and float(row["score"]) == 7
    assert "Not sandboxed" in (tmp_path / "out" / "summary.html").read_text()


def test_an_instructor_package_inside_the_environment_is_covered(tmp_path, monkeypatch):
    """Installed into the venv the kernel reads (not editable), the instructor's package
    would be visible there: the kernel's command covers it with an empty tmpfs."""
    from adaptive_audit.grading import sandbox

    inside = Path(sys.prefix).resolve() / "lib" / "adaptive_audit_instructor"
    outside = tmp_path / "adaptive_audit_instructor"
    monkeypatch.setattr(sandbox, "instructor_directories", lambda: [inside, outside])
    command = sandbox.kernel_command(["true"], stage=None, runtime=tmp_path, slot=0,
                                     tmpfs_mb=16)
    covered = [command[i + 1] for i, word in enumerate(command) if word == "--tmpfs"]
    assert str(inside) in covered and str(outside) not in covered
    assert command.index(str(inside)) > max(i for i, w in enumerate(command)
                                            if w == "--ro-bind")
