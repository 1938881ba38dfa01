"""The kernel's limits (grading/confine.py)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from grading_support import as_nobody, nobody_cannot_run

#: Run inside an unprivileged user namespace: count the processes that *show* uid
#: 65534 (every unmapped one does), and those confine counts as nobody's own.
COUNT = """
import json, os
from adaptive_audit.grading.confine import _processes_of
shown = sum(1 for e in os.scandir('/proc') if e.name.isdigit() and e.stat().st_uid == 65534)
print(json.dumps({"shown": shown, "own": _processes_of(65534)}))
"""


@pytest.mark.skipif(os.geteuid() != 0 or not shutil.which("bwrap"),
                    reason="needs root (to become nobody) and bubblewrap")
def test_other_users_processes_do_not_raise_the_fallback_process_limit():
    """In a user namespace every unmapped process shows uid 65534: the fallback's
    RLIMIT_NPROC allowance counts only the grader's own (a fork bomb got 159 processes
    of a limit of 64 on a busy machine before this)."""
    if why_not := nobody_cannot_run():
        pytest.skip(why_not)
    command = as_nobody(["bwrap", "--dev-bind", "/", "/", "--unshare-user", "--",
                         sys.executable, "-c", COUNT])
    # this test's own processes (pytest, its interpreter) are root's: at least one shows
    result = subprocess.run(command, capture_output=True, text=True, timeout=60,
                            env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert result.returncode == 0, result.stderr
    counts = json.loads(result.stdout)
    assert counts["shown"] > counts["own"] + 1  # root's processes show as nobody's
    assert 1 <= counts["own"] <= 3  # the counting interpreter (and bubblewrap)
