"""Resource limits of one submission: a cgroup where one can be made, rlimits always.

Limits hold for the whole submission, not for each process:

* **Memory and processes**: a cgroup per submission (cgroup v2 with the ``memory`` and
  ``pids`` controllers, or the v1 ``memory`` and ``pids`` hierarchies) caps the total
  memory of every process of the kernel, tmpfs pages included, and their number.  Its
  out-of-memory kills are counted, so memory exhaustion however reached is recorded
  as ``memory``.
* Where no cgroup can be made (an unprivileged grader on most systems), each process
  has ``RLIMIT_AS`` = the memory limit and the kernel's uid ``RLIMIT_NPROC``; the
  worker also sums the resident memory of the kernel's process tree every
  :data:`WATCH_INTERVAL` seconds and stops it above the limit.  The documented bound
  is then: at most the limit per process, and the total above the limit for at most
  one interval.
* Always: ``RLIMIT_FSIZE`` (largest file), ``RLIMIT_CORE`` = 0, and the tmpfs size
  set in :mod:`~adaptive_audit.grading.sandbox`.
* In the sandbox: a new anonymous session keyring, and the seccomp filter of
  :mod:`~adaptive_audit.grading.syscalls` opened for bubblewrap's ``--seccomp``.

``python -m adaptive_audit.grading.confine LIMITS.json -- ARGV...`` applies the rlimits,
joins the cgroup, takes a new session keyring, opens the filter and executes ``ARGV``:
the worker starts the kernel's sandbox and each call process through it.
"""

from __future__ import annotations

import contextlib
import json
import os
import resource
import signal
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

__all__ = ["Limits", "Cgroup", "make_cgroup", "tree_memory", "kill_tree", "WATCH_INTERVAL"]

#: How often the worker's watchdog reads the kernel's memory [s].
WATCH_INTERVAL = 0.1


@dataclass(frozen=True)
class Limits:
    """The limits of one submission's kernel.

    Attributes
    ----------
    memory_mb : int
        Total memory of the kernel's processes [MiB].
    processes : int
        Processes (and threads) the kernel may have at once.
    file_mb : int
        Largest file the kernel may write [MiB].
    tmpfs_mb : int
        Size of the kernel's writable tmpfs [MiB] (counted in its memory too).
    uid : int or None
        The kernel's uid, for ``RLIMIT_NPROC`` (``None``: the grader's own).
    """

    memory_mb: int
    processes: int = 128
    file_mb: int = 256
    tmpfs_mb: int = 512
    uid: int | None = None


def _processes_of(uid: int) -> int:
    """The processes of ``uid``: those this process may inspect, with that owner.

    Inside a user namespace (the unprivileged sandbox), the processes of users it does
    not map show the overflow uid (65534, ``nobody``).  Counting them as ``nobody``'s
    would raise the fallback's ``RLIMIT_NPROC`` by every other process on the machine;
    reading a process's namespace link needs ptrace access, which another user's
    process refuses, so only this uid's own processes are counted.
    """
    count = 0
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            with contextlib.suppress(OSError):
                if entry.stat().st_uid == uid:
                    os.readlink(f"/proc/{entry.name}/ns/user")
                    count += 1
    return count


def apply_rlimits(limits: Limits, cgroup: bool) -> None:
    """Set this process's rlimits (inherited by the kernel and its children)."""
    memory = limits.memory_mb * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    size = limits.file_mb * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    uid = os.getuid() if limits.uid is None else limits.uid
    # RLIMIT_NPROC counts every process of the uid: a dedicated kernel uid has none
    # besides the kernel; the grader's own uid has its own processes, counted in
    allowed = limits.processes + (0 if limits.uid is not None else _processes_of(uid))
    if not cgroup or limits.uid is not None:
        resource.setrlimit(resource.RLIMIT_NPROC, (allowed, allowed))


# -- cgroups ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Cgroup:
    """One submission's cgroup: where to add a process, and how to read its state."""

    version: int
    folders: tuple[str, ...]

    def join(self, pid: int = 0) -> None:
        for folder in self.folders:
            Path(folder, "cgroup.procs").write_text(str(pid or os.getpid()))

    def oom_kills(self) -> int:
        """How many processes the kernel's OOM killer stopped in this cgroup."""
        name = "memory.events" if self.version == 2 else "memory.oom_control"
        for folder in self.folders:
            path = Path(folder, name)
            if path.exists():
                with contextlib.suppress(OSError):
                    for line in path.read_text().splitlines():
                        key, _, value = line.partition(" ")
                        if key == "oom_kill":
                            return int(value)
        return 0

    def pids(self) -> list[int]:
        found: set[int] = set()
        for folder in self.folders:
            with contextlib.suppress(OSError):
                found.update(int(p) for p in Path(folder, "cgroup.procs").read_text().split())
        return sorted(found)

    def remove(self, seconds: float = 10.0) -> bool:
        """Kill what is left in the cgroup and remove it; whether that succeeded.

        A cgroup cannot be removed while it holds a task, a zombie included, so this
        kills and retries for up to ``seconds``.
        """
        deadline = time.monotonic() + seconds
        left = list(self.folders)
        while left and time.monotonic() < deadline:
            for pid in self.pids():
                with contextlib.suppress(OSError):
                    os.kill(pid, signal.SIGKILL)
            for folder in list(left):
                try:
                    os.rmdir(folder)
                    left.remove(folder)
                except FileNotFoundError:
                    left.remove(folder)
                except OSError:
                    pass
            if left:
                time.sleep(0.05)
        return not left


def _own_cgroup_v2() -> Path | None:
    with contextlib.suppress(OSError):
        for line in Path("/proc/self/cgroup").read_text().splitlines():
            if line.startswith("0::"):
                return Path("/sys/fs/cgroup") / line[3:].lstrip("/")
    return None


def make_cgroup(name: str, limits: Limits) -> Cgroup | None:
    """A new cgroup ``name`` with the memory and process limits, or ``None``.

    Tries cgroup v2 (a child of this process's cgroup, or of ``/sys/fs/cgroup``),
    then the v1 ``memory`` and ``pids`` hierarchies.  ``None`` where the system has
    neither or this user may not create one.
    """
    memory = str(limits.memory_mb * 1024 * 1024)
    root = Path("/sys/fs/cgroup")
    controllers = root / "cgroup.controllers"
    if controllers.exists() and {"memory", "pids"} <= set(controllers.read_text().split()):
        for parent in filter(None, (_own_cgroup_v2(), root)):
            folder = parent / name
            try:
                folder.mkdir()
                (folder / "memory.max").write_text(memory)
                (folder / "memory.swap.max").write_text("0")
                (folder / "pids.max").write_text(str(limits.processes))
                return Cgroup(2, (str(folder),))
            except OSError:
                with contextlib.suppress(OSError):
                    folder.rmdir()
    memory_root, pids_root = root / "memory", root / "pids"
    if (memory_root / "cgroup.procs").exists() and (pids_root / "cgroup.procs").exists():
        made: list[Path] = []
        try:
            for base in (memory_root, pids_root):
                (base / name).mkdir()
                made.append(base / name)
            (memory_root / name / "memory.limit_in_bytes").write_text(memory)
            swap = memory_root / name / "memory.memsw.limit_in_bytes"
            if swap.exists():
                with contextlib.suppress(OSError):
                    swap.write_text(memory)
            (pids_root / name / "pids.max").write_text(str(limits.processes))
            return Cgroup(1, tuple(str(f) for f in made))
        except OSError:
            for folder in made:
                with contextlib.suppress(OSError):
                    folder.rmdir()
    return None


# -- the process tree, for the watchdog -----------------------------------------------------


def _children_map() -> dict[int, list[int]]:
    children: dict[int, list[int]] = {}
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            stat = Path(entry.path, "stat").read_text()
        except OSError:
            continue
        parent = int(stat.rsplit(")", 1)[1].split()[1])
        children.setdefault(parent, []).append(int(entry.name))
    return children


def _tree(pid: int) -> list[int]:
    children = _children_map()
    found, todo = [], [pid]
    while todo:
        current = todo.pop()
        found.append(current)
        todo += children.get(current, [])
    return found


def tree_memory(pid: int) -> int:
    """Resident memory of ``pid`` and all its descendants [bytes]."""
    page = os.sysconf("SC_PAGE_SIZE")
    total = 0
    for member in _tree(pid):
        with contextlib.suppress(OSError, ValueError, IndexError):
            total += int(Path(f"/proc/{member}/statm").read_text().split()[1]) * page
    return total


def kill_tree(pid: int) -> None:
    """SIGKILL ``pid`` and every descendant."""
    for member in reversed(_tree(pid)):
        with contextlib.suppress(OSError):
            os.kill(member, signal.SIGKILL)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 3 or args[1] != "--":
        print("usage: python -m adaptive_audit.grading.confine LIMITS.json -- ARGV...",
              file=sys.stderr)
        return 2
    settings = json.loads(Path(args[0]).read_text(encoding="utf-8"))
    limits = Limits(**settings["limits"])
    cgroup = Cgroup(settings["cgroup"]["version"], tuple(settings["cgroup"]["folders"])) \
        if settings.get("cgroup") else None
    if cgroup is not None:
        cgroup.join()
    apply_rlimits(limits, cgroup is not None)
    if settings.get("seccomp"):
        # no key of the grader's session, then the filter on the descriptor that the
        # sandbox's --seccomp names (see adaptive_audit.grading.syscalls)
        from adaptive_audit.grading.syscalls import SECCOMP_FD, join_new_session_keyring

        join_new_session_keyring()
        descriptor = os.open(settings["seccomp"], os.O_RDONLY)
        if descriptor != SECCOMP_FD:
            os.dup2(descriptor, SECCOMP_FD)
            os.close(descriptor)
        os.set_inheritable(SECCOMP_FD, True)
    if settings.get("clean_environment"):
        # the sandbox's first process (bubblewrap) is the kernel's pid 1, whose
        # /proc/1/environ the kernel may read: give it nothing of the grader's
        os.execve(args[2], args[2:], {"PATH": "/usr/bin:/bin"})
    os.execvp(args[2], args[2:])
    return 127  # pragma: no cover - execvp does not return


def settings_json(limits: Limits, cgroup: Cgroup | None, *, clean_environment: bool,
                  seccomp: str | None = None) -> str:
    """What :func:`main` reads: the limits, the cgroup to join, whether to clear the
    environment before executing (a sandbox sets the kernel's own), and the compiled
    seccomp filter to hand the sandbox (``None``: none; the session keyring is then
    the inherited one)."""
    return json.dumps({"limits": asdict(limits),
                       "cgroup": asdict(cgroup) if cgroup is not None else None,
                       "clean_environment": clean_environment, "seccomp": seccomp})


if __name__ == "__main__":
    sys.exit(main())
