"""Running a program with a deadline: in a session of its own, killed whole at the end.

The grader's job (its worker and the kernel below it) and the ports' builds and runs
start programs that may start more.  :func:`run_with_deadline` runs one in a new
session and, when the deadline passes, sends SIGKILL to its whole process group
before raising, so nothing it started outlives it (``subprocess.run``'s timeout kills
the child alone).
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

__all__ = ["run_with_deadline"]


def run_with_deadline(argv: Sequence[str], *, timeout: float, cwd: str | Path | None = None,
                      env: Mapping[str, str] | None = None,
                      stdout: int | IO[Any] = subprocess.PIPE,
                      stderr: int | IO[Any] = subprocess.PIPE, text: bool = False,
                      pass_fds: Sequence[int] = ()) -> subprocess.CompletedProcess:
    """Run ``argv`` with standard input closed; wait at most ``timeout`` seconds.

    ``pass_fds`` are the descriptors it keeps open beyond the standard three.

    Raises
    ------
    subprocess.TimeoutExpired
        After killing the program's process group, when ``timeout`` passed first.
    """
    process = subprocess.Popen(list(argv), cwd=cwd, env=None if env is None else dict(env),
                               stdin=subprocess.DEVNULL, stdout=stdout, stderr=stderr,
                               text=text, start_new_session=True,
                               pass_fds=tuple(pass_fds))
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(OSError):
            os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        raise
    return subprocess.CompletedProcess(list(argv), process.returncode, out, err)
