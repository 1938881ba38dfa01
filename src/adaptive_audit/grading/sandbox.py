"""The sandbox around a submission's kernel: bubblewrap (Debian's ``bubblewrap``), twice.

Two layers, so that the process that judges never shares the kernel's sandbox:

* The **worker** (:mod:`~adaptive_audit.grading.worker`, the grader's own code) runs in
  a new network namespace that has only a loopback interface (:func:`worker_command`).
  It sees the host's files as the grader does, and keeps its request and result in a
  job folder the kernel cannot see.
* The **kernel** (the student's code) runs inside a second bubblewrap within that
  namespace (:func:`kernel_command`), sharing only its loopback, over which the
  worker's Jupyter client talks to it.  Its file system is a *whitelist*: the program,
  library and shared-data folders of ``/usr`` (:data:`_SYSTEM`), the virtual
  environment and the ``bin``, ``lib`` and ``share`` of the Python installation,
  read-only, with the
  instructor's package and the checkout covered wherever these hold them, the student-facing
  copy of this package (:func:`stage_student_package`: no public checks, no hidden
  checks, no grader) in place of the installed one, the job's connection file
  read-only, and a size-capped tmpfs as its home, working folder and ``/tmp``.
  Nothing else of the host exists in it: not the checkout, the instructor's material,
  the submissions or the output, whether anyone remembered to hide them or not.
  It has its own PID, IPC, UTS and cgroup namespaces (it cannot see or signal the
  worker), a new session keyring (so no key of the grader's), the seccomp filter of
  :mod:`~adaptive_audit.grading.syscalls` (no key calls, no ptrace, no mounts or new
  namespaces), no capabilities, ``no_new_privs``, a cleared environment, and a user that
  is not root: when the grader runs as root, the kernel runs as a dedicated
  unprivileged uid per job slot (:data:`KERNEL_UID_BASE` + slot) through ``setpriv``;
  otherwise as the grader's own uid in a new user namespace.

The call processes (:mod:`~adaptive_audit.grading.calls`) run in the same sandbox,
without a connection file, and for an answer to implement with the helpers-only
package (:func:`helper_stage`).  Resource limits are in
:mod:`~adaptive_audit.grading.confine`.  Where bubblewrap cannot
run, :func:`sandbox_available` says why and the grader runs without it (and says so).
"""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from adaptive_audit.grading.syscalls import SECCOMP_FD, filter_available, write_filter

__all__ = ["sandbox_available", "worker_command", "kernel_command", "stage_student_package",
           "helper_stage",
           "package_directory", "instructor_directories", "KERNEL_UID_BASE",
           "STAGE_EXCLUDES", "KERNEL_HOME"]

#: First uid of the unprivileged kernels when the grader runs as root (one per job slot).
KERNEL_UID_BASE = 61000

#: What the student-facing package leaves out, relative to the package folder: the
#: public checks' judging, the handed-out exercise notebooks and the grader itself.
#: The hidden checks are not in this package at all (``adaptive_audit_instructor``;
#: see :func:`instructor_directories`).
STAGE_EXCLUDES = ("exercises/public", "exercises/handout", "grading")

#: The kernel's home, working folder and temporary folder (a tmpfs).
KERNEL_HOME = "/tmp"
#: Size of the kernel's ``/dev/shm`` [MiB] (a tmpfs of its own, beside the home's).
SHM_MB = 64

#: Environment variables passed through to the kernel, where set: the OpenBLAS
#: settings some processors here need (see the machine notes), and the locale.
_PASSED_THROUGH = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE", "LANG", "LC_ALL")

#: The host's system folders the kernel may read: programs, libraries and shared data,
#: not the rest of ``/usr`` (a checkout in ``/usr/src``, ``/usr/local``'s own folders).
_SYSTEM = ("/usr/bin", "/usr/sbin", "/usr/lib", "/usr/lib32", "/usr/lib64", "/usr/libx32",
           "/usr/libexec", "/usr/share", "/etc/alternatives", "/etc/ld.so.cache",
           "/etc/ld.so.conf", "/etc/ld.so.conf.d", "/etc/localtime", "/etc/ssl/certs")

#: What the kernel reads of a Python prefix (an installation or a virtual environment).
_PREFIX_PARTS = ("bin", "lib", "lib64", "lib32", "share", "pyvenv.cfg")


def package_directory() -> Path:
    """The folder of the installed ``adaptive_audit`` package."""
    import adaptive_audit

    return Path(adaptive_audit.__file__).resolve().parent


def instructor_directories() -> list[Path]:
    """Where the instructor's package (``adaptive_audit_instructor``) lies, if anywhere.

    The kernel's whitelist binds the Python environment, and an instructor who
    installed the package into it (``pip install ./instructor``, not editable) would
    put it there: :func:`kernel_command` covers each of these folders with an empty
    tmpfs.
    """
    import importlib.util

    found: list[Path] = []
    try:
        spec = importlib.util.find_spec("adaptive_audit_instructor")
    except (ImportError, ValueError):
        spec = None
    for location in (spec.submodule_search_locations or []) if spec else []:
        found.append(Path(location).resolve())
    return found


def _bwrap() -> str | None:
    return shutil.which("bwrap")


def _is_root() -> bool:
    return os.geteuid() == 0


@functools.cache
def sandbox_available() -> tuple[bool, str]:
    """``(True, "bubblewrap <version>")`` or ``(False, why not)``.

    The probe runs the real two layers (worker namespace, then a kernel sandbox
    with its user switch) around ``true``.
    """
    if os.environ.get("ADAPTIVE_AUDIT_NO_SANDBOX"):
        return False, "disabled by ADAPTIVE_AUDIT_NO_SANDBOX"
    program = _bwrap()
    if program is None:
        return False, "bubblewrap (bwrap) is not installed"
    if _is_root() and shutil.which("setpriv") is None:
        return False, "setpriv (util-linux) is not installed; it drops root in the sandbox"
    filtering, why = filter_available()
    if not filtering:
        return False, why
    import tempfile

    from adaptive_audit.grading.confine import Limits, settings_json

    with tempfile.TemporaryDirectory() as folder:
        settings = Path(folder, "confine.json")
        settings.write_text(settings_json(Limits(memory_mb=2048), None, clean_environment=True,
                                          seccomp=str(write_filter(Path(folder, "filter")))))
        probe = worker_command([sys.executable, "-m", "adaptive_audit.grading.confine",
                                str(settings), "--", *kernel_command(
                                    [sys.executable, "-I", "-S", "-c", _PROBE], stage=None,
                                    runtime=Path(folder), slot=0, tmpfs_mb=16)])
        try:
            result = subprocess.run(probe, capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired) as error:
            return False, f"bubblewrap cannot run here: {error}"
    if result.returncode == 3:
        return False, "the sandbox's seccomp filter did not refuse keyctl"
    if result.returncode != 0:
        return False, f"bubblewrap cannot run here: {result.stderr.strip()[:200]}"
    version = subprocess.run([program, "--version"], capture_output=True, text=True,
                             timeout=30).stdout.strip()
    return True, version or "bubblewrap"


#: What the probe runs in the sandbox: exit 3 if the key store answers (no filter).
_PROBE = """
import ctypes, sys
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
number = {"x86_64": 250, "aarch64": 219}.get(__import__("platform").machine(), -1)
if number >= 0 and libc.syscall(ctypes.c_long(number), ctypes.c_long(0),
                                ctypes.c_long(-3), ctypes.c_long(0)) >= 0:
    sys.exit(3)
"""


def worker_command(argv: Sequence[str]) -> list[str]:
    """``argv`` in a new network namespace with loopback only (the worker's layer)."""
    command = [_bwrap() or "bwrap", "--dev-bind", "/", "/", "--unshare-net",
               "--die-with-parent"]
    if not _is_root():
        uid, gid = os.getuid(), os.getgid()
        command += ["--unshare-user", "--uid", str(uid), "--gid", str(gid)]
    return [*command, "--", *argv]


def _ancestors(paths: Sequence[Path]) -> list[Path]:
    """Every folder above ``paths`` (below ``/``), parents first, once each."""
    seen: dict[Path, None] = {}
    for path in paths:
        for parent in reversed(path.parents):
            if parent != Path("/"):
                seen.setdefault(parent, None)
    return [p for p in seen if p not in paths]


def _python_roots() -> list[Path]:
    """The Python installation and environment the kernel runs from, and nothing more.

    ``sys.prefix`` when it is a virtual environment, whole; of ``sys.base_prefix``
    (the interpreter's installation) and its exec prefix only :data:`_PREFIX_PARTS` (a
    prefix such as ``/usr/local`` holds much else); and every ``site-packages`` folder
    on ``sys.path`` outside them.  Folders the system binds already, and folders inside
    another root, are left out.  The package's own source folder is not among them:
    the staged copy replaces it.
    """
    # a virtual environment whole (read-only: the folders made above a part would be
    # writable where they lie in the kernel's tmpfs); an installation only in parts
    environments = {Path(p).resolve() for p in (sys.prefix, sys.exec_prefix)} - \
        {Path(p).resolve() for p in (sys.base_prefix, sys.base_exec_prefix)}
    roots: set[Path] = set(environments)
    for prefix in {Path(p) for p in (sys.base_prefix, sys.base_exec_prefix)}:
        roots.update((prefix / part).resolve() for part in _PREFIX_PARTS
                     if (prefix / part).exists())
    for entry in sys.path:
        path = Path(entry).resolve() if entry else None
        if path is not None and path.is_dir() and path.name in ("site-packages",
                                                               "dist-packages"):
            roots.add(path)
    system = [Path(name).resolve() for name in _SYSTEM if Path(name).exists()]
    return sorted(r for r in roots if not any(r.is_relative_to(o) for o in system) and
                  not any(r != o and r.is_relative_to(o) for o in roots))


def _prefix_links() -> list[tuple[Path, str]]:
    """The installation's prefix parts that are symbolic links (``lib64 -> lib``), to
    remake (a virtual environment is bound whole, its links with it)."""
    links = {}
    for prefix in {Path(sys.base_prefix)} - {Path(sys.prefix)}:
        for part in _PREFIX_PARTS:
            if (prefix / part).is_symlink():
                links[prefix / part] = os.readlink(prefix / part)
    return sorted(links.items())


def _private_folders() -> list[Path]:
    """What the kernel must never see, wherever it lies: the instructor's package
    (:func:`instructor_directories`) and the checkout the package runs from, if it
    runs from one (``<checkout>/src/adaptive_audit``, editable)."""
    private = list(instructor_directories())
    checkout = package_directory().parent.parent
    if package_directory().parent.name == "src" and (checkout / "pyproject.toml").is_file():
        private.append(checkout)
    return private


def kernel_command(argv: Sequence[str], *, stage: Path | None, runtime: Path | None,
                   slot: int, tmpfs_mb: int) -> list[str]:
    """``argv`` (the kernel) in the whitelist sandbox described in the module docstring.

    Parameters
    ----------
    argv : sequence of str
        The kernel's command line.
    stage : Path or None
        The student-facing package (from :func:`stage_student_package`), bound over
        the installed package's folder; ``None`` binds no package (the probe).
    runtime : Path or None
        The folder of the job's connection file, bound read-only (``None``: none).
    slot : int
        The job slot: the kernel's uid is ``KERNEL_UID_BASE + slot`` under root.
    tmpfs_mb : int
        Size of the kernel's writable tmpfs [MiB].

    The command reads the seccomp filter of :mod:`~adaptive_audit.grading.syscalls`
    from descriptor :data:`~adaptive_audit.grading.syscalls.SECCOMP_FD`, which the
    confining launcher (:mod:`~adaptive_audit.grading.confine`) opens.
    """
    binds: list[tuple[str, Path, Path]] = []
    for name in _SYSTEM:
        path = Path(name)
        if path.exists():
            binds.append(("--ro-bind", path.resolve(), path))
    for root in _python_roots():
        binds.append(("--ro-bind", root, root))
    if runtime is not None:
        binds.append(("--ro-bind", runtime.resolve(), runtime.resolve()))
    if stage is not None:
        binds.append(("--ro-bind", stage.resolve(), package_directory()))
    # an empty root, and the writable tmpfs first: what is bound below it stays visible
    command = [_bwrap() or "bwrap", "--size", str(1024 * 1024), "--tmpfs", "/",
               "--size", str(tmpfs_mb * 1024 * 1024), "--perms", "1777", "--tmpfs", KERNEL_HOME]
    # the merged-/usr links of Debian (/bin -> usr/bin, ...), where the host has them
    for name in ("bin", "sbin", "lib", "lib64", "lib32"):
        link = Path("/") / name
        if link.is_symlink():
            command += ["--symlink", os.readlink(link), str(link)]
        elif link.is_dir():
            binds.append(("--ro-bind", link, link))
    # the private folders, where a bound folder holds them: an empty read-only tmpfs,
    # over which what is bound deeper (an environment or the stage in a checkout) is
    # bound again
    targets = [target for _, _, target in binds]
    masks = [folder for folder in _private_folders()
             if any(folder.is_relative_to(t) for t in targets)]
    # parents before children: a mask before what is bound inside it; bubblewrap makes
    # missing parents mode 0700 as root, so make them readable first
    steps: list[tuple[int, int, list[str]]] = []
    for folder in _ancestors(targets):
        if folder != Path(KERNEL_HOME):
            steps.append((len(folder.parts), 1, ["--perms", "0755", "--dir", str(folder)]))
    for folder in masks:
        steps.append((len(folder.parts), 0, ["--size", str(1024 * 1024), "--perms", "0755",
                                             "--tmpfs", str(folder)]))
    for option, source, target in binds:
        steps.append((len(target.parts), 2, [option, str(source), str(target)]))
    for _, _, words in sorted(steps, key=lambda step: step[:2]):
        command += words
    for link, target in _prefix_links():
        if link not in targets:
            command += ["--symlink", target, str(link)]
    for folder in masks:
        command += ["--remount-ro", str(folder)]
    # the root's folders belong to the kernel's uid in a user namespace: make it read-only
    # /dev with its own small /dev/shm (POSIX semaphores and shared memory), and no
    # other writable place: bubblewrap's /dev is a tmpfs of half the machine's memory
    command += ["--dev", "/dev", "--size", str(SHM_MB * 1024 * 1024), "--perms", "1777",
                "--tmpfs", "/dev/shm", "--remount-ro", "/dev",
                # /proc/keys lists the descriptions of every key of the uid's
                "--proc", "/proc", "--ro-bind", "/dev/null", "/proc/keys",
                "--ro-bind", "/dev/null", "/proc/key-users", "--remount-ro", "/",
                "--unshare-pid", "--unshare-ipc", "--unshare-uts", "--unshare-cgroup-try",
                "--die-with-parent", "--new-session", "--clearenv", "--chdir", KERNEL_HOME,
                "--seccomp", str(SECCOMP_FD)]
    # no MPLBACKEND: the kernel's inline backend makes the figures the feedback shows
    environment = {"PATH": "/usr/bin:/bin", "HOME": KERNEL_HOME, "TMPDIR": KERNEL_HOME,
                   "MPLCONFIGDIR": f"{KERNEL_HOME}/.matplotlib",
                   "IPYTHONDIR": f"{KERNEL_HOME}/.ipython", "OPENBLAS_NUM_THREADS": "1",
                   "OMP_NUM_THREADS": "1", "PYTHONDONTWRITEBYTECODE": "1",
                   "PYDEVD_DISABLE_FILE_VALIDATION": "1",
                   # the staged package is found first, however the grader's was installed
                   "PYTHONPATH": str(package_directory().parent),
                   **{k: os.environ[k] for k in _PASSED_THROUGH if k in os.environ}}
    for name, value in environment.items():
        command += ["--setenv", name, value]
    if _is_root():
        uid = str(KERNEL_UID_BASE + slot)
        command += ["--", "setpriv", f"--reuid={uid}", f"--regid={uid}", "--clear-groups",
                    "--inh-caps=-all", "--bounding-set=-all", "--no-new-privs", "--"]
    else:
        command += ["--unshare-user", "--cap-drop", "ALL", "--"]
    return command + list(argv)


def helper_stage(stage: Path) -> Path:
    """The helpers-only package staged beside the student package ``stage``
    (:func:`stage_student_package` makes both): what a call process of an answer to
    implement finds as ``adaptive_audit`` (see :mod:`~adaptive_audit.grading.calls`)."""
    return stage.parent / "helpers" / "adaptive_audit"


def _stage_helpers(source: Path, target: Path) -> None:
    """Copy only :data:`~adaptive_audit.exercises.extraction.STUDENT_HELPERS` (and the
    packages that hold them) from ``source`` to ``target``; the root ``__init__.py``
    becomes an empty one, since the real one imports the whole library."""
    from adaptive_audit.exercises.extraction import STUDENT_HELPERS

    for name in STUDENT_HELPERS:
        destination = target / name
        destination.parent.mkdir(parents=True, exist_ok=True)
        if name == "__init__.py":
            destination.write_text('"""adaptive_audit: only the helpers a student\'s code may '
                                   'call."""\n', encoding="utf-8")
        else:
            shutil.copyfile(source / name, destination)
        for folder in destination.relative_to(target).parents:
            package = target / folder / "__init__.py"
            if not package.exists():
                shutil.copyfile(source / folder / "__init__.py", package)


def stage_student_package(destination: Path) -> Path:
    """Copy the installed package without :data:`STAGE_EXCLUDES` into ``destination``.

    Returns the staged package folder, world-readable (the kernel's uid is not the
    grader's).  Compiled files are left out too.  The helpers-only package of the
    call processes is staged beside it (:func:`helper_stage`).
    """
    source = package_directory()
    target = destination / "adaptive_audit"
    excluded = {source / name for name in STAGE_EXCLUDES}

    def ignore(folder: str, names: list[str]) -> list[str]:
        return [n for n in names if n == "__pycache__" or n.endswith(".pyc")
                or Path(folder, n) in excluded]

    shutil.copytree(source, target, ignore=ignore, symlinks=False)
    helpers = helper_stage(target)
    _stage_helpers(source, helpers)
    for path in [target, *target.rglob("*"), helpers.parent, *helpers.parent.rglob("*")]:
        path.chmod(0o755 if path.is_dir() else 0o644)
    destination.chmod(0o755)
    return target
