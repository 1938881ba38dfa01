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
    command = sandbox.kernel_command(["true"], stage=None, runtime=None, slot=0,
                                     tmpfs_mb=16)
    covered = [command[i + 1] for i, word in enumerate(command) if word == "--tmpfs"]
    assert str(inside) in covered and str(outside) not in covered
    # after the bind that holds it, and made read-only once everything is bound
    binds = [i for i, w in enumerate(command) if w == "--ro-bind" and
             inside.is_relative_to(command[i + 2])]
    mask = command.index("--tmpfs", binds[0]) if binds else -1
    assert binds and command[mask + 1] == str(inside), command
    assert command[command.index("--remount-ro", mask) + 1] == str(inside)


def _in_sandbox(code: str, tmp_path: Path) -> subprocess.CompletedProcess:
    """Run ``python -c code`` in a kernel's sandbox, through the confining launcher."""
    from adaptive_audit.grading import sandbox
    from adaptive_audit.grading.confine import Limits, settings_json
    from adaptive_audit.grading.syscalls import write_filter

    settings = tmp_path / "confine.json"
    settings.write_text(settings_json(Limits(memory_mb=2048), None, clean_environment=True,
                                      seccomp=str(write_filter(tmp_path / "filter"))))
    command = sandbox.kernel_command([sys.executable, "-c", code], stage=None, runtime=None,
                                     slot=0, tmpfs_mb=16)
    return subprocess.run(sandbox.worker_command(
        [sys.executable, "-m", "adaptive_audit.grading.confine", str(settings), "--",
         *command]), capture_output=True, text=True, timeout=60)


def test_the_kernel_sees_no_checkout_or_instructor_package_in_system_folders(tmp_path,
                                                                              monkeypatch):
    """A checkout under /usr/src (a container's usual working folder) and an instructor
    package installed into a system folder the kernel reads: neither is visible, while
    the interpreter and what lies beside the package still are."""
    from adaptive_audit.grading import sandbox

    if not sandbox.sandbox_available()[0]:
        pytest.skip("no sandbox here")
    if not os.access("/usr/src", os.W_OK) or not os.access("/usr/share", os.W_OK):
        pytest.skip("needs to write into /usr/src and /usr/share (root)")
    name = f"adaptive-audit-test-{os.getpid()}"
    checkout, system = Path("/usr/src") / name, Path("/usr/share") / name
    try:
        for path in (checkout / ".git" / "config", checkout / "solutions" / "11.ipynb",
                     checkout / "instructor" / "adaptive_audit_instructor" / "hidden.py",
                     system / "site-packages" / "adaptive_audit_instructor" / "hidden.py",
                     system / "site-packages" / "beside.py"):
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text("secret = 1\n")
        (checkout / "pyproject.toml").write_text("[project]\n")
        hidden = system / "site-packages" / "adaptive_audit_instructor"
        monkeypatch.setattr(sandbox, "instructor_directories", lambda: [hidden])
        probe = f"""
import os, sys
seen = [p for p in ({str(checkout)!r}, {str(hidden / "hidden.py")!r}) if os.path.exists(p)]
assert os.path.exists({str(system / "site-packages" / "beside.py")!r}), "beside.py is gone"
assert os.path.isdir("/usr/lib") and not os.path.exists("/usr/src/{name}"), os.listdir("/usr")
print("SEEN", seen)
"""
        result = _in_sandbox(probe, tmp_path)
        assert result.returncode == 0, result.stderr[-2000:]
        assert "SEEN []" in result.stdout, result.stdout
    finally:
        shutil.rmtree(checkout, ignore_errors=True)
        shutil.rmtree(system, ignore_errors=True)


def test_the_filter_refuses_key_calls_and_keeps_threads_and_children(tmp_path):
    from adaptive_audit.grading import sandbox

    if not sandbox.sandbox_available()[0]:
        pytest.skip("no sandbox here")
    probe = """
import ctypes, errno, subprocess, threading, pyseccomp
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
keyctl = pyseccomp.resolve_syscall(pyseccomp.system_arch(), "keyctl")
status = libc.syscall(ctypes.c_long(keyctl), ctypes.c_long(0), ctypes.c_long(-3),
                      ctypes.c_long(0))
print("KEYCTL", status, errno.errorcode.get(ctypes.get_errno()))
worker = threading.Thread(target=print, args=("THREAD",)); worker.start(); worker.join()
print("CHILD", subprocess.run(["/usr/bin/true"]).returncode)
print("FILTER", open("/proc/self/status").read().split("Seccomp:")[1].split()[0])
"""
    result = _in_sandbox(probe, tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "KEYCTL -1 EPERM" in result.stdout and "THREAD" in result.stdout, result.stdout
    assert "CHILD 0" in result.stdout and "FILTER 2" in result.stdout, result.stdout
