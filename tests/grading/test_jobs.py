"""The job's worker launcher: its limits, its death with the grader, its parent check.

The grader starts each job's worker from a pool thread, so the worker's limits are
set by a launcher program (``jobs.launcher_command``), not by ``preexec_fn``.  These
tests read what the launched program really has from the kernel (``getrlimit``,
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

from adaptive_audit.grading.jobs import WORKER_MEMORY_MB, launcher_command

#: What a launched Python reports of itself: its address-space limits and the
#: parent-death signal it was given (PR_GET_PDEATHSIG = 2).
_REPORT = """
import ctypes, json, resource
signal = ctypes.c_int(-1)
ctypes.CDLL(None, use_errno=True).prctl(2, ctypes.byref(signal))
print(json.dumps({"as": resource.getrlimit(resource.RLIMIT_AS), "pdeathsig": signal.value}))
"""


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped, counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def test_the_launched_program_has_the_soft_limit_and_dies_with_its_parent():
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    done = subprocess.run(launcher_command([sys.executable, "-c", _REPORT], memory_mb=512),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["as"] == [512 * 1024 * 1024, hard]  # the soft limit only
    assert report["pdeathsig"] == int(signal.SIGKILL)


def test_the_default_limit_is_the_workers():
    done = subprocess.run(launcher_command([sys.executable, "-c", _REPORT]),
                          capture_output=True, text=True, timeout=60)
    assert json.loads(done.stdout)["as"][0] == WORKER_MEMORY_MB * 1024 * 1024


def test_a_launch_whose_parent_is_gone_never_runs_the_program(tmp_path):
    marker = tmp_path / "ran"
    command = launcher_command([sys.executable, "-c", f"open({str(marker)!r}, 'w')"])
    parent = command.index(str(os.getpid()))
    command[parent] = str(os.getpid() + 1_000_000)  # not this process: "the parent died"
    done = subprocess.run(command, capture_output=True, timeout=60)
    assert done.returncode == 1
    assert not marker.exists()


def test_killing_the_grader_kills_the_launched_worker(tmp_path):
    """A stand-in grader starts ``sleep`` through the launcher from a thread, as the
    grader's pool does, and is killed: the sleep must end with it."""
    pid_file = tmp_path / "pid"
    grader = f"""
import subprocess, sys, threading, time
from adaptive_audit.grading.jobs import launcher_command
def start():
    child = subprocess.Popen(launcher_command(["/bin/sleep", "120"]))
    open({str(pid_file)!r}, "w").write(str(child.pid))
    child.wait()
threading.Thread(target=start).start()
time.sleep(120)
"""
    process = subprocess.Popen([sys.executable, "-c", grader], start_new_session=False)
    deadline = time.monotonic() + 60
    while not (pid_file.is_file() and pid_file.read_text()) and time.monotonic() < deadline:
        time.sleep(0.05)
    worker = int(pid_file.read_text())
    while time.monotonic() < deadline and \
            Path(f"/proc/{worker}/cmdline").read_bytes().split(b"\0")[0] != b"/bin/sleep":
        time.sleep(0.05)  # until the launcher has exec'd the program
    assert _alive(worker)
    process.kill()
    process.wait()
    deadline = time.monotonic() + 10
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(worker), "the worker outlived the grader that started it"


def test_a_program_is_found_on_path_and_its_exit_status_comes_back():
    done = subprocess.run(launcher_command(["sh", "-c", "exit 3"]), timeout=60)
    assert done.returncode == 3
