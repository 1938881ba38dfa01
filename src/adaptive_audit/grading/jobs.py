"""One submission's job: run its notebooks, each in a fresh sandboxed kernel.

A job is what a grading slot does for one submission, on this machine or on a
cluster's worker (:mod:`~adaptive_audit.grading.cluster`): for each notebook, write the
variant into its ``parameters`` cell, start :mod:`~adaptive_audit.grading.worker`
(outside the sandbox; it starts the kernel inside), wait at most what is left of the
submission's time limit, and read back the extracted answers as data.  Nothing here
judges: the answers go back to the grader, which holds the hidden checks.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import nbformat

from adaptive_audit.grading import confine, sandbox, schema, syscalls
from adaptive_audit.grading.settings import GradeSettings
from adaptive_audit.processes import run_with_deadline

__all__ = ["JobContext", "run_notebook", "run_notebooks", "failure", "kernel_slot",
           "WORKER_MEMORY_MB", "MAX_WORKER_FILE", "MAX_SLOTS"]

#: Address-space limit of the worker (the Jupyter client, outside the sandbox) [MiB].
WORKER_MEMORY_MB = 3072
#: Largest worker log and result file the grader reads [bytes].
MAX_WORKER_FILE = 8_000_000
#: Kernel slots one machine has: each running kernel holds one, and under root its
#: uid is ``sandbox.KERNEL_UID_BASE + slot``.
MAX_SLOTS = 256


def failure(status: str, message: str) -> dict[str, Any]:
    return {"status": status, "message": message, "cell_errors": [], "figures": [],
            "truncated": False, "answers": None}


def _tail(path: Path) -> str:
    """The last line of a file the grader wrote (at most its last 4 kB)."""
    with contextlib.suppress(OSError), open(path, "rb") as stream:
        stream.seek(max(0, os.fstat(stream.fileno()).st_size - 4096))
        lines = stream.read().decode("utf-8", "replace").strip().splitlines()
        return lines[-1][:200] if lines else "no output"
    return "no output"


#: The worker's launcher, run as ``python -I -S -c _LAUNCHER parent limit errors argv...``.
#: It caps its own address space (the soft limit only, at most the hard one: the
#: kernel's limit, set by confine, may be higher), asks for SIGKILL when the thread
#: that started it ends (a cluster worker killed mid-job leaves no orphan;
#: bubblewrap's --die-with-parent takes the kernel with it), ends at once if that
#: parent is already gone, puts back the signals Python ignores (as Popen's
#: ``restore_signals`` does), and execs ``argv``, which inherits the limit and the
#: death signal.  If the exec fails, it writes why to the pipe ``errors`` (closed by a
#: successful exec) and exits 127, so the grader raises as Popen would have.
#:
#: A program of its own, because ``Popen(preexec_fn=...)`` is unsafe in a process with
#: threads, and the grader starts its jobs from a pool's threads.  Standard library
#: only, without ``site``: it starts in about 25 ms.  (Under a C or POSIX locale,
#: Python's locale coercion adds ``LC_CTYPE=C.UTF-8`` to what ``argv`` inherits.)
_LAUNCHER = """
import os, resource, signal, sys
parent, limit, errors, argv = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4:]
os.set_inheritable(errors, False)
hard = resource.getrlimit(resource.RLIMIT_AS)[1]
if hard != resource.RLIM_INFINITY:
    limit = min(limit, hard)
resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
try:
    import ctypes
    ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
except (ImportError, OSError, AttributeError):
    pass
if os.getppid() != parent:
    os._exit(1)
for name in ("SIGPIPE", "SIGXFZ", "SIGXFSZ"):
    if hasattr(signal, name):
        signal.signal(getattr(signal, name), signal.SIG_DFL)
try:
    os.execvp(argv[0], argv)  # found on PATH, as Popen would
except OSError as error:
    os.write(errors, f"{argv[0]}: {error.strerror or error}".encode("utf-8", "replace"))
    os._exit(127)
"""


def launcher_command(argv: Sequence[str], *, errors: int,
                     memory_mb: int = WORKER_MEMORY_MB) -> list[str]:
    """``argv`` behind :data:`_LAUNCHER`, which reports a failed exec on the fd ``errors``.

    The program gets a ``memory_mb`` soft address-space limit [MiB], is killed with
    the thread that starts it, and never runs if this process is gone.
    """
    return [sys.executable, "-I", "-S", "-c", _LAUNCHER, str(os.getpid()),
            str(memory_mb * 1024 * 1024), str(errors), *argv]


def run_launched(argv: Sequence[str], *, timeout: float, memory_mb: int = WORKER_MEMORY_MB,
                 **options: Any) -> subprocess.CompletedProcess:
    """Run ``argv`` behind the launcher, with :func:`run_with_deadline`'s deadline.

    ``options`` go to :func:`~adaptive_audit.processes.run_with_deadline`.

    Raises
    ------
    OSError
        If ``argv`` could not be started (a missing program, say): the grader's
        failure, not the submission's, as when ``Popen`` raises.
    subprocess.TimeoutExpired
        When ``timeout`` passed first (the program's process group is killed).
    """
    read_end, write_end = os.pipe()
    try:
        try:
            process = run_with_deadline(
                launcher_command(argv, errors=write_end, memory_mb=memory_mb),
                timeout=timeout, pass_fds=(write_end,), **options)
        finally:
            os.close(write_end)
        report = os.read(read_end, 4096)
    finally:
        os.close(read_end)
    if report:
        raise OSError(f"could not start the grading worker: {report.decode('utf-8', 'replace')}")
    return process


@dataclass(frozen=True)
class JobContext:
    """What every job of a run shares."""

    settings: GradeSettings
    sandboxed: bool
    stage: Path | None
    scratch: Path
    requests: Any


def run_notebook(raw: bytes, variant: dict[int, dict[str, float]], context: JobContext,
                  slot: int, seconds: float) -> dict[str, Any]:
    """Run one notebook's bytes as a job: worker outside, kernel inside the sandbox."""
    from adaptive_audit.exercises import extraction
    from adaptive_audit.grading.assign import set_parameters

    settings = context.settings
    source = nbformat.reads(raw.decode("utf-8"), as_version=4)
    with contextlib.suppress(ValueError):  # no parameters cell: the notebook's own values
        set_parameters(source, variant)
    job = Path(tempfile.mkdtemp(dir=context.scratch, prefix="job-"))
    runtime = job / "runtime"
    runtime.mkdir()
    runtime.chmod(0o755)  # the kernel's uid reads its connection file here
    cwd = job / "cwd"
    cwd.mkdir()
    nbformat.write(source, job / "submission.ipynb")
    uid = sandbox.KERNEL_UID_BASE + slot if os.geteuid() == 0 and context.sandboxed else None
    limits = confine.Limits(memory_mb=settings.memory_mb, processes=settings.processes,
                            tmpfs_mb=settings.tmpfs_mb, uid=uid)
    cgroup = confine.make_cgroup(f"adaptive-audit-{job.name}", limits)
    seccomp = str(syscalls.write_filter(job / syscalls.FILTER_FILE)) if context.sandboxed \
        else None
    request = {"seccomp": seccomp, "cell_timeout": settings.cell_timeout,
               "sandboxed": context.sandboxed,
               "extraction": Path(extraction.__file__).read_text("utf-8"),
               "problems": context.requests(variant), "cwd": str(cwd),
               "runtime": str(runtime),
               "limits": dataclasses.asdict(limits), "kernel_uid": uid,
               "cgroup": dataclasses.asdict(cgroup) if cgroup else None,
               "kernel_wrapper": sandbox.kernel_command(
                   [], stage=context.stage, runtime=runtime, slot=slot,
                   tmpfs_mb=settings.tmpfs_mb) if context.sandboxed else [],
               # the call processes (adaptive_audit.grading.calls): no connection file,
               # and for an answer to implement, only the helpers of the package
               "call_wrappers": {
                   "library": sandbox.kernel_command(
                       [], stage=context.stage, runtime=None, slot=slot,
                       tmpfs_mb=settings.tmpfs_mb) if context.sandboxed else [],
                   "helpers": sandbox.kernel_command(
                       [], stage=sandbox.helper_stage(context.stage), runtime=None,
                       slot=slot, tmpfs_mb=settings.tmpfs_mb)
                   if context.sandboxed and context.stage is not None else []}}
    (job / "request.json").write_text(json.dumps(request), encoding="utf-8")
    argv = [sys.executable, "-m", "adaptive_audit.grading.worker", str(job)]
    if context.sandboxed:
        argv = sandbox.worker_command(argv)
    environment = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    environment.update({"JUPYTER_RUNTIME_DIR": str(runtime), "JUPYTER_PLATFORM_DIRS": "1",
                        "PYDEVD_DISABLE_FILE_VALIDATION": "1", "PYTHONDONTWRITEBYTECODE": "1"})
    if not context.sandboxed:  # the kernel inherits the worker's environment: keep it small
        environment = {k: v for k, v in environment.items()
                       if k in ("PATH", "LANG", "LC_ALL", "JUPYTER_RUNTIME_DIR",
                                "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE", "VIRTUAL_ENV",
                                "PYDEVD_DISABLE_FILE_VALIDATION", "PYTHONDONTWRITEBYTECODE",
                                "JUPYTER_PLATFORM_DIRS")}
        environment.update({"HOME": str(cwd), "MPLCONFIGDIR": str(cwd / ".matplotlib"),
                            "IPYTHONDIR": str(cwd / ".ipython")})
    try:
        with open(job / "worker.log", "wb") as log:
            try:
                process = run_launched(argv, timeout=max(seconds, 1.0), cwd=job,
                                       env=environment, stdout=log, stderr=log)
            except subprocess.TimeoutExpired:
                return failure("timeout", f"the submission ran longer than "
                                f"{settings.timeout:g} s in all")
        result_file = job / "result.json"
        if not result_file.is_file():
            oom = cgroup.oom_kills() if cgroup else 0
            return failure("memory" if oom else "kernel-died",
                            f"the grading process ended without a result (exit "
                            f"{process.returncode}: {_tail(job / 'worker.log')})")
        if result_file.stat().st_size > MAX_WORKER_FILE:
            return failure("output-limit", "the notebook's result was too large to read")
        try:
            data = json.loads(result_file.read_text(encoding="utf-8"))
        except (ValueError, RecursionError):
            data = {}
        from adaptive_audit.grading.worker import MAX_FIGURE_BYTES, MAX_FIGURES

        result = schema.clean_result(data, MAX_FIGURES, MAX_FIGURE_BYTES)
        result["answers"] = schema.parse_answers(result.pop("answers_text"),
                                                 context.requests(variant))
        if result["status"] == "executed" and result["answers"] is None:
            result.update(status="extraction-failed",
                          message="the answers could not be read back")
        return result
    finally:
        if cgroup is not None:
            cgroup.remove()
        shutil.rmtree(job, ignore_errors=True)


def run_notebooks(notebooks: Sequence[tuple[str, bytes]],
                  variant: dict[int, dict[str, float]], context: JobContext,
                  slot: int) -> list[dict[str, Any]]:
    """Run a submission's notebooks in turn, within its one time limit.

    Parameters
    ----------
    notebooks : sequence of (str, bytes)
        Each notebook's printable name and its bytes, as read by the grader.
    variant : dict
        The student's parameters, written into each ``parameters`` cell.
    context : JobContext
        The run's settings, sandbox state, staged package, scratch folder and requests.
    slot : int
        The kernel slot this job holds (:func:`kernel_slot`).

    Returns
    -------
    list of dict
        One part per notebook: its status, message, cell errors, figures and the
        extracted answers (``None`` where none came back), with ``notebook`` its name.
    """
    started = time.perf_counter()
    parts = []
    for name, raw in notebooks:
        left = context.settings.timeout - (time.perf_counter() - started)
        if left <= 0:
            part = failure("timeout", f"the submission ran longer than "
                           f"{context.settings.timeout:g} s in all")
        else:
            part = run_notebook(raw, variant, context, slot, left)
        part["notebook"] = name
        parts.append(part)
    return parts


#: Where root keeps the slot locks: one folder for the whole machine, whatever TMPDIR
#: each grader has, in a place no other user can create it first.
ROOT_SLOT_FOLDER = Path("/run/adaptive-audit-slots")


def _slot_folder() -> Path:
    """The folder of the slot locks: this user's own, mode 0700 (refused otherwise).

    Under root a slot is a kernel uid, so the folder is the machine's
    :data:`ROOT_SLOT_FOLDER`; another user's graders share no uid (their kernels run
    as themselves) and keep theirs in the temporary folder.
    """
    if os.geteuid() == 0 and ROOT_SLOT_FOLDER.parent.is_dir():
        folder = ROOT_SLOT_FOLDER
    else:
        folder = Path(tempfile.gettempdir()) / f"adaptive-audit-slots-{os.geteuid()}"
    with contextlib.suppress(FileExistsError):
        folder.mkdir(mode=0o700)
    info = folder.lstat()
    if not folder.is_dir() or folder.is_symlink() or info.st_uid != os.geteuid() or \
            info.st_mode & 0o077:
        raise RuntimeError(f"{folder}: the kernel slots' lock folder must be a folder of "
                           f"uid {os.geteuid()} with mode 0700")
    return folder


@contextlib.contextmanager
def kernel_slot(wait: float = 3600.0) -> Iterator[int]:
    """Hold one of this machine's kernel slots while the job runs.

    Slots are ``flock`` locks on files in one folder, so every grading process on the
    machine (a local batch's threads, several Dask workers, two batches at once)
    gets a different slot, and no two running kernels share a uid.  A lock is
    released when its holder ends, however it ends.

    Raises
    ------
    RuntimeError
        If no slot comes free within ``wait`` seconds.
    """
    folder = _slot_folder()
    deadline = time.monotonic() + wait
    while True:
        for slot in range(MAX_SLOTS):
            descriptor = os.open(folder / f"slot-{slot}", os.O_RDWR | os.O_CREAT |
                                 os.O_NOFOLLOW, 0o600)
            try:
                fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(descriptor)
                continue
            try:
                yield slot
            finally:
                os.close(descriptor)
            return
        if time.monotonic() > deadline:
            raise RuntimeError(f"all {MAX_SLOTS} kernel slots of this machine stayed taken "
                               f"for {wait:g} s")
        time.sleep(0.2)
