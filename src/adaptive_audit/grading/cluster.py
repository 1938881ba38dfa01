"""Grading on a Dask cluster: the same job on other machines' cores.

``adaptive-audit grade --scheduler ADDRESS`` (or ``local:N``) sends each submission's
notebooks to a Dask ``distributed`` cluster.  A worker runs exactly the job a local
batch runs (:func:`~adaptive_audit.grading.jobs.run_notebooks`: the sandbox, the
limits, the extraction) and sends back the parts; the grader, on the instructor's
machine, judges them with the hidden checks, writes each result as it arrives and the
gradebook after it.  So:

* workers need the student-facing package only (``pip install "adaptive-audit[grading,
  cluster]"``), never the instructor's: the hidden checks' expected values stay with
  the grader; the requests name the inputs the student's functions are called on
  (hidden ones included), as the kernel must see them anyway;
* the notebooks' bytes travel with the task: no shared file system;
* a worker that dies mid-job (killed, out of memory) loses nothing: the scheduler
  reruns the task on another worker (once: ``distributed.scheduler.allowed-failures``
  = 1 on a cluster started here; set it when starting your own scheduler, whose
  setting the grader reads and reports), and the death after the last rerun is the
  row's status, ``worker-died``;
* where the workers can sandbox, tasks go only to those that can.

References: Dask distributed's ``Client.submit``, ``as_completed`` and ``KilledWorker``
(https://distributed.dask.org/en/stable/client.html, .../killed.html).
"""

from __future__ import annotations

import atexit
import contextlib
import re
import shutil
import socket
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin

from adaptive_audit.grading import jobs, sandbox
from adaptive_audit.grading.settings import GradeSettings

__all__ = ["RemoteRun", "parse_scheduler", "open_client", "run_remote", "worker_sandbox",
           "allowed_failures", "ALLOWED_FAILURES", "SandboxResource", "SANDBOX_RESOURCE"]

#: Worker deaths a task survives: it is rerun once, then recorded as ``worker-died``.
ALLOWED_FAILURES = 1

_ADDRESS = re.compile(r"^(?:(?:tcp|tls|ucx|inproc|ws|wss)://)?[A-Za-z0-9_.:\[\]-]+:\d{1,5}$")


@dataclass(frozen=True)
class RemoteRun:
    """What a worker sends back for one submission.

    Attributes
    ----------
    parts : tuple of dict
        One per notebook, as :func:`~adaptive_audit.grading.jobs.run_notebooks`
        returns them.
    seconds : float
        Time the notebooks took on the worker [s].
    sandboxed : bool
        Whether they ran in the worker's sandbox.
    host : str
        The worker's host name.
    """

    parts: tuple[dict[str, Any], ...]
    seconds: float
    sandboxed: bool
    host: str


def parse_scheduler(text: str) -> int | str:
    """``local:N`` as the number of local workers N, or a scheduler address as given.

    Raises
    ------
    ValueError
        If ``text`` is neither ``local:N`` (N from 1 to 256) nor an address such as
        ``tcp://10.0.0.5:8786``.
    """
    allowed = "local:N (N workers on this machine, 1 to 256) or a scheduler address " \
              "such as tcp://10.0.0.5:8786"
    if text.startswith("local:"):
        count = text.removeprefix("local:")
        if not count.isdigit() or not 1 <= int(count) <= 256:
            raise ValueError(f"--scheduler {text}: expected {allowed}.")
        return int(count)
    if not _ADDRESS.match(text):
        raise ValueError(f"--scheduler {text!r}: expected {allowed}.")
    return text


@contextlib.contextmanager
def open_client(scheduler: str, *, timeout: float = 30.0,
                progress: Callable[[str], None] | None = None) -> Iterator[Any]:
    """A ``distributed.Client`` on ``scheduler``, closed (with its local cluster) after.

    ``local:N`` starts a ``LocalCluster`` of N single-threaded worker processes
    whose scheduler reruns a task at most :data:`ALLOWED_FAILURES` times after its
    worker died.  An address connects to a running scheduler and waits up to
    ``timeout`` seconds for a first worker.

    Raises
    ------
    ValueError
        If the scheduler is malformed, does not answer, or has no worker in time.
    """
    import dask
    from distributed import Client, LocalCluster

    target = parse_scheduler(scheduler)
    with contextlib.ExitStack() as stack:
        if isinstance(target, int):
            stack.enter_context(dask.config.set(
                {"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}))
            cluster = stack.enter_context(LocalCluster(
                n_workers=target, threads_per_worker=1, processes=True,
                dashboard_address="127.0.0.1:0", host="127.0.0.1"))
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(target, timeout=timeout))
            except OSError as error:
                raise ValueError(f"--scheduler {scheduler}: no scheduler answered within "
                                 f"{timeout:g} s ({str(error)[:120]}).") from None
            except Exception as error:  # not a Dask scheduler there, or TLS without keys
                raise ValueError(f"--scheduler {scheduler}: cannot talk to a Dask scheduler "
                                 f"there ({type(error).__name__}: "
                                 f"{str(error).splitlines()[0][:120] if str(error) else ''})."
                                 ) from None
        try:
            client.wait_for_workers(1, timeout=timeout)
        except TimeoutError:
            raise ValueError(f"--scheduler {scheduler}: the scheduler has no worker after "
                             f"{timeout:g} s; start one with `dask worker {scheduler}`.") \
                from None
        if progress is not None:
            workers = len(client.scheduler_info(n_workers=-1)["workers"])
            reruns = allowed_failures(client)
            progress(f"cluster: {workers} worker(s) at {client.scheduler.address}; a task "
                     f"whose worker dies is rerun {reruns} time(s)"
                     + ("" if reruns == ALLOWED_FAILURES else
                        f" (start the scheduler with DASK_DISTRIBUTED__SCHEDULER__ALLOWED_"
                        f"FAILURES={ALLOWED_FAILURES} for {ALLOWED_FAILURES})")
                     + f"; dashboard: {_dashboard(client)}")
        yield client


def allowed_failures(client: Any) -> int:
    """How many times the cluster's scheduler reruns a task whose worker died."""
    return int(client.run_on_scheduler(_scheduler_allowed_failures))


def _scheduler_allowed_failures(dask_scheduler: Any) -> int:
    return int(dask_scheduler.allowed_failures)


def _dashboard(client: Any) -> str:
    import importlib.util

    if importlib.util.find_spec("bokeh") is None:
        return 'none (pip install "adaptive-audit[cluster]" brings bokeh)'
    return str(client.dashboard_link)


# --- the worker's side ---------------------------------------------------------------

@dataclass(frozen=True)
class _WorkerState:
    sandboxed: bool
    sandbox: str
    scratch: Path
    stage: Path | None


_STATE: list[_WorkerState] = []
_STATE_LOCK = threading.Lock()


def _worker_state() -> _WorkerState:
    """This worker process's scratch folder and staged package, made on first use."""
    with _STATE_LOCK:
        if not _STATE:
            _STATE.append(_new_worker_state())
    return _STATE[0]


def _new_worker_state() -> _WorkerState:
    sandboxed, text = sandbox.sandbox_available()
    scratch = Path(tempfile.mkdtemp(prefix="adaptive-audit-worker-"))
    atexit.register(shutil.rmtree, scratch, True)
    stage = None
    if sandboxed:
        (scratch / "stage").mkdir()
        stage = sandbox.stage_student_package(scratch / "stage")
    return _WorkerState(sandboxed, text, scratch, stage)


#: The Dask resource a worker that can sandbox offers (one per thread), and a
#: sandboxed run's tasks ask for.
SANDBOX_RESOURCE = "adaptive-audit-sandbox"


class SandboxResource(WorkerPlugin):
    """Offer :data:`SANDBOX_RESOURCE` on every worker that can sandbox a kernel.

    A worker plugin runs on each worker now and on each that joins later, a worker
    restarted after a death included (it comes back with a new address, so a list
    of addresses would lose it). A worker that cannot sandbox offers nothing, and a
    sandboxed run's task never goes there.
    """

    name = "adaptive-audit-sandbox"

    async def setup(self, worker: Any) -> None:
        import asyncio

        # staging the package copies files: off the worker's event loop
        state = await asyncio.get_running_loop().run_in_executor(None, _worker_state)
        if state.sandboxed:
            await worker.set_resources(**{SANDBOX_RESOURCE: float(worker.state.nthreads)})


def worker_sandbox() -> tuple[bool, str]:
    """Whether this worker can sandbox a kernel, and how (``client.run`` asks each)."""
    state = _worker_state()
    return state.sandboxed, state.sandbox


def run_remote(notebooks: Sequence[tuple[str, bytes]], variant: dict[int, dict[str, float]],
               settings: GradeSettings, requests: dict[str, Any],
               require_sandbox: bool) -> RemoteRun:
    """One submission's job on a cluster worker (the task ``grade`` submits).

    Raises
    ------
    RuntimeError
        If the run must be sandboxed and this worker cannot sandbox a kernel.
    """
    from adaptive_audit.exercises.extraction import library_root

    state = _worker_state()
    if require_sandbox and not state.sandboxed:
        raise RuntimeError(f"worker {socket.gethostname()} cannot sandbox a kernel "
                           f"({state.sandbox}); the others can: fix or remove it")
    # the library watch tells the package's code by its files: here, the worker's own
    # install (where the kernel finds it), not the grader's path the request came with
    root = library_root()
    local = {number: {**request, "library_root": root} for number, request in requests.items()}
    context = jobs.JobContext(settings, state.sandboxed, state.stage, state.scratch,
                              lambda _variant: local)
    started = time.perf_counter()
    with jobs.kernel_slot() as slot:
        parts = jobs.run_notebooks(notebooks, variant, context, slot)
    return RemoteRun(tuple(parts), time.perf_counter() - started, state.sandboxed,
                     socket.gethostname())
