"""The job's worker launcher: its limits, its death with the grader, its failures.

The grader starts each job's worker from a pool thread, so the worker's limits are
set by a launcher program (``jobs.run_launched``), not by ``preexec_fn``.  These tests
read what the launched program really has from the kernel (``getrlimit``,
``prctl(PR_GET_PDEATHSIG)``, ``/proc``), not from the launcher's code.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from adaptive_audit.grading.jobs import WORKER_MEMORY_MB, launcher_command, run_launched
from grading_support import process_alive

#: What a launched Python reports of itself: its address-space limits and the
#: parent-death signal it was given (PR_GET_PDEATHSIG = 2).
_REPORT = """
import ctypes, json, resource
signal = ctypes.c_int(-1)
ctypes.CDLL(None, use_errno=True).prctl(2, ctypes.byref(signal))
print(json.dumps({"as": resource.getrlimit(resource.RLIMIT_AS), "pdeathsig": signal.value}))
"""

MIB = 1024 * 1024


def _report(memory_mb: int = WORKER_MEMORY_MB) -> dict:
    done = run_launched([sys.executable, "-c", _REPORT], timeout=60, memory_mb=memory_mb,
                        text=True)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_launched_program_has_the_soft_limit_and_dies_with_its_parent():
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    report = _report(memory_mb=512)
    assert report["as"] == [min(512 * MIB, hard) if hard >= 0 else 512 * MIB, hard]
    assert report["pdeathsig"] == int(signal.SIGKILL)


def test_the_default_limit_is_the_workers():
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    expected = WORKER_MEMORY_MB * MIB
    assert _report()["as"][0] == (expected if hard < 0 else min(expected, hard))


def test_a_lower_hard_limit_caps_the_soft_one():
    """Under a hard limit below the worker's, the worker runs at the hard limit
    (``preexec_fn`` used to fail the job instead)."""
    hard = 2048 * MIB
    # lower the hard limit, then become the test's child that starts the launcher
    lowered = f"""
import os, resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({hard}, {hard}))
from adaptive_audit.grading.jobs import run_launched
done = run_launched([sys.executable, "-c", {_REPORT!r}], timeout=60, text=True)
sys.stdout.write(done.stdout)
"""
    done = subprocess.run([sys.executable, "-c", lowered], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["as"] == [hard, hard]


def test_a_launch_whose_parent_is_gone_never_runs_the_program(tmp_path):
    marker = tmp_path / "ran"
    read_end, write_end = os.pipe()
    command = launcher_command([sys.executable, "-c", f"open({str(marker)!r}, 'w')"],
                               errors=write_end)
    parent = command.index(str(os.getpid()))
    command[parent] = str(os.getpid() + 1_000_000)  # not this process: "the parent died"
    done = subprocess.run(command, capture_output=True, timeout=60, pass_fds=(write_end,))
    os.close(write_end)
    os.close(read_end)
    assert (done.returncode, done.stderr) == (1, b"")  # its own exit, not a traceback
    assert not marker.exists()


def test_a_program_is_found_on_path_and_its_exit_status_comes_back():
    assert run_launched(["sh", "-c", "exit 3"], timeout=60).returncode == 3


def test_a_program_that_cannot_start_raises_with_its_name():
    """As ``Popen`` would: the grader's error (retried on the next run), not a
    submission's ``kernel-died``."""
    with pytest.raises(OSError, match="/nonexistent/worker: No such file"):
        run_launched(["/nonexistent/worker", "--flag"], timeout=60)


def test_the_program_gets_the_signals_python_ignores_back():
    """Popen's ``restore_signals``: the launcher, itself Python, ignores SIGPIPE and
    SIGXFSZ, and an exec keeps ignored signals ignored unless it puts them back."""
    command = ["sh", "-c", "grep SigIgn /proc/self/status"]
    direct = subprocess.run(command, capture_output=True, text=True, timeout=60).stdout
    launched = run_launched(command, timeout=60, text=True).stdout
    assert launched == direct and direct.startswith("SigIgn")


def test_killing_the_grader_kills_the_launched_worker(tmp_path):
    """A stand-in grader starts ``sleep`` through the launcher from a thread, as the
    grader's pool does, and is killed: the sleep must end with it."""
    pid_file = tmp_path / "pid"
    grader = f"""
import subprocess, sys, threading, time
from adaptive_audit.grading import jobs
original = subprocess.Popen
def recording(*args, **kwargs):  # the launched process's pid, once it exists
    child = original(*args, **kwargs)
    open({str(pid_file)!r}, "w").write(str(child.pid))
    return child
subprocess.Popen = recording  # the module run_with_deadline calls
threading.Thread(target=lambda: jobs.run_launched(["/bin/sleep", "120"], timeout=300)).start()
time.sleep(120)
"""
    process = subprocess.Popen([sys.executable, "-c", grader])
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not (pid_file.is_file() and pid_file.read_text()) and time.monotonic() < deadline:
            time.sleep(0.05)
        worker = int(pid_file.read_text())
        while time.monotonic() < deadline and \
                Path(f"/proc/{worker}/cmdline").read_bytes().split(b"\0")[0] != b"/bin/sleep":
            time.sleep(0.05)  # until the launcher has exec'd the program
        assert process_alive(worker)
        process.kill()
        process.wait()
        deadline = time.monotonic() + 10
        while process_alive(worker) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not process_alive(worker), "the worker outlived the grader that started it"
    finally:
        process.kill()
        process.wait()
        if worker is not None and process_alive(worker):
            os.kill(worker, signal.SIGKILL)
