"""Running a program with a deadline (processes.py)."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from adaptive_audit.processes import run_with_deadline

#: Starts a grandchild that would sleep a minute, writes its pid, then waits itself.
PARENT = """
import subprocess, sys, time
child = subprocess.Popen(["sleep", "60"])
open(sys.argv[1], "w").write(str(child.pid))
time.sleep(60)
"""


def test_the_whole_group_is_killed_at_the_deadline(tmp_path):
    pid_file = tmp_path / "grandchild.pid"
    started = time.monotonic()
    with pytest.raises(subprocess.TimeoutExpired):
        run_with_deadline([sys.executable, "-c", PARENT, str(pid_file)], timeout=2.0)
    assert time.monotonic() - started < 20
    grandchild = int(pid_file.read_text())
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        try:
            os.kill(grandchild, 0)
        except ProcessLookupError:
            break  # gone (and reaped by init)
        with open(f"/proc/{grandchild}/stat") as stat:
            if stat.read().rsplit(")", 1)[1].split()[0] == "Z":
                break  # killed, waiting for init to reap it
        time.sleep(0.1)
    else:
        pytest.fail(f"the grandchild {grandchild} outlived the deadline")


def test_a_program_that_finishes_gives_its_output():
    done = run_with_deadline([sys.executable, "-c", "print('hi'); raise SystemExit(3)"],
                             timeout=60, text=True)
    assert done.returncode == 3 and done.stdout == "hi\n" and done.stderr == ""
