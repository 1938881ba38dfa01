"""The system calls a submission's processes are refused: a seccomp filter for bubblewrap.

A notebook computes, plots and writes in its tmpfs; it never needs the kernel's key
store, another process's memory, mounts, new namespaces or kernel extensions.  The
filter (built with libseccomp, through :mod:`pyseccomp`) lets every other call through
and makes these fail with ``EPERM``:

* **keys**: ``add_key``, ``keyctl``, ``request_key``.  Keyrings are not namespaced: a
  kernel that reaches its session or user keyring reads what the grader or an earlier
  kernel of the same uid left there, and leaves what the next one reads.
* **other processes**: ``ptrace``, ``process_vm_readv``/``writev``, ``kcmp``,
  ``pidfd_getfd``.
* **mounts and namespaces**: ``mount``, ``umount2``, ``pivot_root``, ``chroot``,
  ``unshare``, ``setns``, the mount API (``fsopen``, ``fsmount``, ``move_mount``,
  ``open_tree``, ...), and ``clone`` with any ``CLONE_NEW*`` flag; ``clone3``, whose
  flags a filter cannot read, fails with ``ENOSYS`` so the C library falls back to
  ``clone``.
* **memory no limit sees**: ``memfd_create``, ``memfd_secret`` (anonymous files: not
  in a size-capped tmpfs, not in a process's resident set until mapped).
* **kernel interfaces a notebook has no use for**: ``bpf``, ``perf_event_open``,
  ``userfaultfd``, ``io_uring_*``, ``personality``, ``kexec_*``, module loading,
  ``reboot``, ``swapon``/``swapoff``, ``acct``, clock setting, ``quotactl``,
  ``open_by_handle_at``, ``syslog``, ``ioperm``/``iopl``.

Calls of another architecture (32-bit or x32 on x86-64) kill the process: libseccomp's
default for an architecture the filter was not built for.

The sandbox (:mod:`~adaptive_audit.grading.sandbox`) hands the compiled program to
bubblewrap's ``--seccomp``, which installs it just before it executes the kernel.
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

__all__ = ["REFUSED", "FILTER_FILE", "SECCOMP_FD", "write_filter", "filter_available",
           "join_new_session_keyring"]

#: Refused with EPERM, whatever their arguments.
REFUSED = (
    "add_key", "keyctl", "request_key",
    "ptrace", "process_vm_readv", "process_vm_writev", "kcmp", "pidfd_getfd",
    "mount", "umount2", "pivot_root", "chroot", "unshare", "setns", "mount_setattr",
    "fsopen", "fsconfig", "fsmount", "fspick", "move_mount", "open_tree",
    "bpf", "perf_event_open", "userfaultfd", "io_uring_setup", "io_uring_enter",
    "io_uring_register", "personality", "kexec_load", "kexec_file_load", "init_module",
    "finit_module", "delete_module", "reboot", "swapon", "swapoff", "acct",
    "settimeofday", "clock_settime", "clock_adjtime", "adjtimex", "quotactl",
    "open_by_handle_at", "name_to_handle_at", "syslog", "ioperm", "iopl", "lookup_dcookie",
    "uselib", "vhangup",
    # memory outside every file-size and tmpfs limit (a memfd is no file of a tmpfs)
    "memfd_create", "memfd_secret",
)

#: The ``CLONE_NEW*`` flags: a ``clone`` with any of them is refused.
#: (``CLONE_NEWTIME`` shares its bit with clone's exit signal and is clone3's only.)
_NAMESPACE_FLAGS = {"CLONE_NEWNS": 0x00020000, "CLONE_NEWCGROUP": 0x02000000,
                    "CLONE_NEWUTS": 0x04000000, "CLONE_NEWIPC": 0x08000000,
                    "CLONE_NEWUSER": 0x10000000, "CLONE_NEWPID": 0x20000000,
                    "CLONE_NEWNET": 0x40000000}

#: The compiled filter's name in a run's scratch folder.
FILTER_FILE = "seccomp.bpf"
#: The descriptor bubblewrap reads the filter from (``--seccomp``): the confining
#: launcher opens the file there just before it executes bubblewrap.
SECCOMP_FD = 9
_KEYCTL_JOIN_SESSION_KEYRING = 1


def join_new_session_keyring() -> None:
    """Make this process (and what it executes) subscribe to a new, empty, anonymous
    session keyring instead of the one it inherited (``keyctl(JOIN_SESSION_KEYRING,
    NULL)``), so a kernel holds nothing of the grader's keys even before the filter
    refuses it the key calls.

    Raises
    ------
    OSError
        If the call fails (a kernel without keys support, or a filter of its own).
    """
    import ctypes
    import platform

    import pyseccomp as seccomp

    number = seccomp.resolve_syscall(seccomp.system_arch(), "keyctl")
    if not isinstance(number, int) or number < 0:
        raise OSError(f"keyctl has no system call number on {platform.machine()}")
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    if libc.syscall(ctypes.c_long(number), ctypes.c_long(_KEYCTL_JOIN_SESSION_KEYRING),
                    None) < 0:
        code = ctypes.get_errno()
        raise OSError(code, f"a new session keyring: {os.strerror(code)}")


def filter_available() -> tuple[bool, str]:
    """``(True, "")`` where the filter can be built, else ``(False, why not)``."""
    try:
        import pyseccomp  # noqa: F401
    except (ImportError, OSError, RuntimeError) as error:
        return False, (f"the seccomp filter cannot be built ({type(error).__name__}: "
                       f"{str(error)[:120]}); install the grading extra and libseccomp2")
    return True, ""


def write_filter(path: Path) -> Path:
    """Compile the filter into ``path`` (a BPF program, as ``--seccomp`` reads it).

    Raises
    ------
    RuntimeError
        Where libseccomp or its Python binding is missing (:func:`filter_available`).
    """
    available, why = filter_available()
    if not available:
        raise RuntimeError(why)
    import pyseccomp as seccomp

    refused = seccomp.SyscallFilter(defaction=seccomp.ALLOW)
    for name in REFUSED:
        try:
            refused.add_rule(seccomp.ERRNO(errno.EPERM), name)
        except (RuntimeError, OSError, ValueError):  # a call this kernel's headers lack
            continue
    for flag in _NAMESPACE_FLAGS.values():
        refused.add_rule(seccomp.ERRNO(errno.EPERM), "clone",
                         seccomp.Arg(0, seccomp.MASKED_EQ, flag, flag))
    refused.add_rule(seccomp.ERRNO(errno.ENOSYS), "clone3")
    partial = path.with_name(path.name + ".partial")
    with open(partial, "wb") as stream:
        refused.export_bpf(stream)
    os.chmod(partial, 0o644)
    os.replace(partial, path)
    return path
