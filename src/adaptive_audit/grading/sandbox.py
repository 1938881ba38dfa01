"""The sandbox around a submission's kernel: bubblewrap (Debian's ``bubblewrap``).

Inside: the whole file system read-only, a private ``/tmp``, the scratch copy the
only writable place, no network (a new network namespace with loopback only, which
the kernel's ZeroMQ sockets use), new PID/IPC/UTS namespaces, and the instructor's
material hidden: the solution notebooks and their sources, the hidden checks, the
repository's history, the grader's output and the other submissions.  A memory
limit (``RLIMIT_AS``) applies to every process inside.  Where bubblewrap cannot run,
:func:`sandbox_available` says why and the grader runs without it (and says so).
"""

from __future__ import annotations

import functools
import os
import resource
import shutil
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = ["sandbox_available", "sandboxed_command", "hidden_paths", "limit_memory"]


def _package() -> Path:
    return Path(__file__).resolve().parents[1]


def hidden_paths(extra: Sequence[Path] = ()) -> list[Path]:
    """What a student's kernel must not see (those that exist)."""
    root = _package().parents[1]
    exercises = _package() / "exercises"
    candidates = [root / "solutions", root / "notebooks" / "solutions", root / ".git",
                  exercises / "hidden.py", exercises / "__pycache__", root / "tests",
                  *extra]
    return [p.resolve() for p in candidates if p.exists()]


@functools.cache
def sandbox_available() -> tuple[bool, str]:
    """``(True, "bubblewrap <version>")`` or ``(False, why not)``."""
    if os.environ.get("ADAPTIVE_AUDIT_NO_SANDBOX"):
        return False, "disabled by ADAPTIVE_AUDIT_NO_SANDBOX"
    program = shutil.which("bwrap")
    if program is None:
        return False, "bubblewrap (bwrap) is not installed"
    probe = subprocess.run([program, "--ro-bind", "/", "/", "--dev", "/dev", "--proc", "/proc",
                            "--unshare-all", "--die-with-parent", "true"],
                           capture_output=True, text=True, timeout=30)
    if probe.returncode != 0:
        return False, f"bubblewrap cannot run here: {probe.stderr.strip()[:200]}"
    version = subprocess.run([program, "--version"], capture_output=True, text=True,
                             timeout=30).stdout.strip()
    return True, version or "bubblewrap"


def _needed_under(folder: Path) -> list[Path]:
    """What the kernel needs that lies below ``folder``: Python, the venv, the checkout."""
    needed = {Path(sys.prefix).resolve(), Path(sys.base_prefix).resolve(),
              _package().parents[1].resolve()}
    return sorted(p for p in needed if p.is_relative_to(folder))


def sandboxed_command(argv: Sequence[str], scratch: Path, hide: Sequence[Path] = ()
                      ) -> list[str]:
    """``argv`` wrapped in bubblewrap, with ``scratch`` the only writable directory.

    ``/tmp`` is a private tmpfs; whatever the kernel needs below it (a checkout or a
    virtual environment there) is bound back read-only.  The hidden directories are
    empty read-only tmpfs mounts; hidden files read as empty.
    """
    temporary = Path("/tmp").resolve()
    command = ["bwrap", "--ro-bind", "/", "/", "--dev", "/dev", "--proc", "/proc",
               "--tmpfs", str(temporary)]
    for path in _needed_under(temporary):
        command += ["--ro-bind", str(path), str(path)]
    hidden_dirs = []
    for path in hidden_paths(hide):
        if path.is_dir():
            command += ["--tmpfs", str(path)]
            hidden_dirs.append(path)
        else:
            command += ["--ro-bind", "/dev/null", str(path)]
    command += ["--bind", str(scratch), str(scratch)]
    for path in hidden_dirs:
        command += ["--remount-ro", str(path)]
    command += ["--chdir", str(scratch), "--unshare-all", "--die-with-parent",
                "--new-session", "--setenv", "HOME", str(scratch),
                "--setenv", "TMPDIR", str(scratch / "tmp")]
    return command + list(argv)


def limit_memory(megabytes: int) -> None:
    """``preexec_fn``: cap the address space of the process and its children."""
    limit = megabytes * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
