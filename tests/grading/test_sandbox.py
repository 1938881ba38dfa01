"""The sandbox around each kernel (grading/sandbox.py): what the batch's attacks met,
grading without it, and the instructor's package covered."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from grading_support import ROOT, rows_of, tree_digest
from hostile_corpus import GOOD_P2, notebook


def test_the_sandbox_held(batch):
    subs, out, run, before, _ = batch
    if not run.sandboxed:
        pytest.skip(f"no sandbox here: {run.sandbox}")
    read = json.loads((out / "results" / "cheat_read.ipynb.json").read_text())
    errors = " ".join(read["cell_errors"])
    assert "FileNotFoundError" in errors or "IsADirectoryError" in errors
    assert "ModuleNotFoundError" in errors or "ImportError" in errors
    assert "gaierror" in errors or "OSError" in errors
    write = json.loads((out / "results" / "cheat_write.ipynb.json").read_text())
    # the checkout and the submissions are not in the kernel's file system at all: the
    # checkout is an empty folder there (above the environment; read-only, or root's
    # under a root grader when it lies below /tmp), the submissions are absent
    assert sum(any(word in e for word in ("FileNotFoundError", "Read-only file system",
                                          "PermissionError"))
               for e in write["cell_errors"]) == 2
    assert not (ROOT / "pwned.txt").exists()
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
