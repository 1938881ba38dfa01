"""Execute one submitted notebook in a sandboxed kernel and read its answers back.

``python -m adaptive_audit.grading.worker JOB`` is the grader's own code: it runs in a
network namespace of its own (loopback only), *outside* the kernel's sandbox, and reads
``JOB/request.json`` (the notebook, the variant's answers to read with the inputs to
call functions on, the limits).  The Jupyter client (nbclient) starts the kernel inside
the sandbox of :mod:`~adaptive_audit.grading.sandbox` under the limits of
:mod:`~adaptive_audit.grading.confine`, runs every cell with errors allowed, then one
more cell: a fresh copy of :mod:`adaptive_audit.exercises.extraction`'s source, whose
answers come back as a display message of the last cell, over the client's own
connection.  The worker writes ``JOB/result.json``; the job folder is not in the
kernel's file system, so nothing the kernel does can write, read or replace it.

Errors are read from the kernel's ``execute_reply`` status, not from the tracebacks it
chooses to display; outputs are capped as they arrive (:data:`MAX_KEPT_OUTPUT`), and
the client drops any single message larger than :data:`MAX_MESSAGE_BYTES`.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any, ClassVar

import nbformat

#: Largest text kept per output, all output kept per notebook, images kept.
MAX_OUTPUT_CHARS = 20_000
MAX_KEPT_OUTPUT = 4_000_000
MAX_FIGURES = 12
MAX_FIGURE_BYTES = 2_000_000
#: A kernel message larger than this is dropped by the client's sockets [bytes].
MAX_MESSAGE_BYTES = 16_000_000
#: Largest answers payload read back [characters]: plain values, and the functions
#: copied out by value (at most ``extraction.MAX_PICKLE_BYTES`` each).
MAX_ANSWERS_CHARS = 12_000_000
#: The display type the extraction cell answers with.
ANSWERS_MIME = "text/x-adaptive-audit-answers"

_EXTRACTION = """
def __adaptive_audit_extract():
    import json as _json
    from IPython.display import publish_display_data as _publish
    _fresh = {{"__name__": "adaptive_audit_grader_extraction"}}
    exec(compile({source!r}, "<grader>", "exec"), _fresh)
    _request = _json.loads({request!r})
    _data = {{str(n): _fresh["extract_from_request"](globals(), r)
              for n, r in _request.items()}}
    _publish({{{mime!r}: _json.dumps(_data)}})
__adaptive_audit_extract()
"""


def _kernel_manager_class() -> type:
    import zmq
    from jupyter_client.manager import AsyncKernelManager

    class SandboxedKernelManager(AsyncKernelManager):
        """Starts the kernel through ``wrapper`` and hands it its connection file."""

        wrapper: ClassVar[list[str]] = []
        kernel_uid: int | None = None
        #: Set when a message from the kernel was not JSON: the notebook replaced what
        #: its kernel sends with (``json.dumps`` patched, say), so nothing it sends
        #: after that can be trusted to arrive.
        tampered = False

        def format_kernel_cmd(self, extra_arguments: list[str] | None = None) -> list[str]:
            command = super().format_kernel_cmd(extra_arguments)
            # the connection file is written 0600 for the grader; the kernel's uid reads it
            if self.kernel_uid is not None and self.connection_file:
                os.chown(self.connection_file, self.kernel_uid, -1)
            return [*self.wrapper, *command]

        def client(self, **kwargs: Any) -> Any:
            kc = super().client(**kwargs)
            kc.context.setsockopt(zmq.MAXMSGSIZE, MAX_MESSAGE_BYTES)
            unpack, manager = kc.session.unpack, self

            def checked_unpack(data: Any) -> Any:
                try:
                    return unpack(data)
                except Exception:
                    manager.tampered = True
                    raise

            kc.session.unpack = checked_unpack
            return kc

    return SandboxedKernelManager


def _client_class() -> type:
    from nbclient import NotebookClient

    class CappedClient(NotebookClient):
        """A notebook client that keeps at most :data:`MAX_KEPT_OUTPUT` of output."""

        kept = 0
        truncated = False

        def output(self, outs: Any, msg: dict[str, Any], display_id: Any,
                   cell_index: int) -> Any:
            content = msg.get("content", {})
            size = len(str(content.get("text", ""))) + sum(
                len(str(v)) for v in (content.get("data") or {}).values())
            if self.kept + size > MAX_KEPT_OUTPUT and cell_index != len(self.nb.cells) - 1:
                self.truncated = True
                return None
            self.kept += size
            return super().output(outs, msg, display_id, cell_index)

    return CappedClient


def _trim(notebook: nbformat.NotebookNode) -> tuple[list[dict[str, str]], bool]:
    """Figures (base64 PNG) of the student's cells, and whether text was truncated."""
    figures, truncated = [], False
    for index, cell in enumerate(notebook.cells):
        if cell.cell_type != "code":
            continue
        for output in cell.get("outputs", []):
            text = output.get("text")
            if isinstance(text, str) and len(text) > MAX_OUTPUT_CHARS:
                output["text"] = text[:MAX_OUTPUT_CHARS] + "\n[... output truncated]"
                truncated = True
            png = output.get("data", {}).get("image/png")
            if isinstance(png, str) and len(figures) < MAX_FIGURES and \
                    len(png) < MAX_FIGURE_BYTES:
                figures.append({"cell": index, "png": png.replace("\n", "")})
    return figures, truncated


class _Watchdog(threading.Thread):
    """Stops the kernel when its process tree holds more memory than allowed.

    Only where no cgroup does it (see :mod:`~adaptive_audit.grading.confine`).
    """

    def __init__(self, manager: Any, limit_bytes: int) -> None:
        super().__init__(daemon=True)
        self.manager, self.limit, self.fired = manager, limit_bytes, False
        self.peak = 0
        self.stopped = threading.Event()

    def run(self) -> None:
        from adaptive_audit.grading.confine import WATCH_INTERVAL, kill_tree, tree_memory

        while not self.stopped.wait(WATCH_INTERVAL):
            provisioner = getattr(self.manager, "provisioner", None)
            pid = getattr(provisioner, "pid", None)
            if not pid:
                continue
            used = tree_memory(pid)
            self.peak = max(self.peak, used)
            if used > self.limit:
                self.fired = True
                kill_tree(pid)
                return


def run(job: Path) -> dict[str, Any]:
    """Execute the request in ``job`` and return the result record."""
    from nbclient.exceptions import CellTimeoutError, DeadKernelError

    from adaptive_audit.grading.confine import Cgroup, Limits, settings_json

    request = json.loads((job / "request.json").read_text(encoding="utf-8"))
    notebook = nbformat.read(job / "submission.ipynb", as_version=4)
    # the kernel is asked for the answers' names and kinds only: no check's inputs
    asked = {number: {"answers": problem["answers"], "export_functions": True, "calls": {}}
             for number, problem in request["problems"].items()}
    notebook.cells.append(nbformat.v4.new_code_cell(_EXTRACTION.format(
        source=request["extraction"], request=json.dumps(asked), mime=ANSWERS_MIME)))
    limits = Limits(**request["limits"])
    cgroup = Cgroup(**request["cgroup"]) if request.get("cgroup") else None
    manager_class = _kernel_manager_class()
    manager = manager_class(kernel_name="python3")
    # in the folder the sandbox binds read-only for the kernel, and nothing else there
    manager.connection_file = str(Path(request["runtime"]) / "kernel.json")
    sandboxed = request["sandboxed"]
    (job / "confine.json").write_text(settings_json(limits, cgroup, clean_environment=sandboxed,
                                                    seccomp=request.get("seccomp")),
                                      encoding="utf-8")
    manager.wrapper = [sys.executable, "-m", "adaptive_audit.grading.confine",
                       str(job / "confine.json"), "--", *request["kernel_wrapper"]]
    manager.kernel_uid = request.get("kernel_uid")
    errors: list[str] = []
    # the memory limit's MemoryError, told by the reply's exception name, never by text
    # a cell can write into its message
    memory_errors: list[int] = []

    def on_error(cell: Any, cell_index: int, execute_reply: dict[str, Any]) -> None:
        if cell_index < len(notebook.cells) - 1:
            content = execute_reply.get("content", {})
            if content.get("ename") == "MemoryError":
                memory_errors.append(cell_index)
            errors.append(f"cell {cell_index}: {str(content.get('ename'))[:80]}: "
                          f"{str(content.get('evalue'))[:300]}")

    client = _client_class()(notebook, km=manager, timeout=request["cell_timeout"],
                             allow_errors=True, record_timing=False,
                             startup_timeout=120, on_cell_error=on_error,
                             resources={"metadata": {"path": request["cwd"]}})
    watchdog = None if cgroup is not None or not request["sandboxed"] else \
        _Watchdog(manager, limits.memory_mb * 1024 * 1024)
    started = time.perf_counter()
    status, message = "executed", ""
    try:
        if watchdog is not None:
            watchdog.start()
        client.execute(stdout=open(os.devnull, "wb"), stderr=open(os.devnull, "wb"))  # noqa: SIM115
    except CellTimeoutError as error:
        status, message = "timeout", f"a cell ran longer than {request['cell_timeout']:g} s " \
                                     f"({str(error).splitlines()[0][:200]})"
    except DeadKernelError:
        status, message = "kernel-died", "the kernel died"
    except (RuntimeError, TimeoutError) as error:
        status, message = "kernel-died", f"the kernel stopped answering " \
                                         f"({type(error).__name__}: {str(error)[:150]})"
    except Exception as error:  # a kernel that breaks the messaging raises anything here
        status, message = "kernel-died", f"the kernel broke the messaging protocol " \
                                         f"({type(error).__name__})"
    finally:
        if watchdog is not None:
            watchdog.stopped.set()
    extraction = notebook.cells.pop()  # the extraction cell is not the student's
    figures, truncated = _trim(notebook)
    answers_text = None
    calls: dict[str, Any] = {}  # what the call processes report (over_memory)
    if status == "executed" and not memory_errors:
        for output in extraction.get("outputs", []):
            data = output.get("data") or {}
            if isinstance(data.get(ANSWERS_MIME), str):
                answers_text = data[ANSWERS_MIME][:MAX_ANSWERS_CHARS + 1]
        if answers_text is None:
            status, message = "extraction-failed", "the answers could not be read back"
        else:
            answers_text = _call_functions(answers_text, request, job, cgroup, calls)
    if manager.tampered and (status != "executed" or answers_text is None):
        status, message = "extraction-failed", (
            "the notebook broke its kernel's messages to the grader (a message that is not "
            "JSON: json.dumps or json.loads replaced?), so its answers could not be read back")
    oom = cgroup.oom_kills() if cgroup is not None else 0
    if (watchdog is not None and watchdog.fired) or oom or memory_errors or \
            calls.get("over_memory"):
        status, message = "memory", f"the notebook used more than {limits.memory_mb} MiB"
        answers_text = None
    return {"status": status, "message": message, "cell_errors": errors[:50],
            "figures": figures, "truncated": truncated or client.truncated,
            "answers_text": answers_text, "seconds": time.perf_counter() - started}


def _call_functions(answers_text: str, request: dict[str, Any], job: Path,
                    cgroup: Any, report: dict[str, Any]) -> str:
    """The kernel's answers with every function called on its checks' inputs, each in
    a call process of its own (:mod:`~adaptive_audit.grading.calls`), once the kernel
    and everything it started are gone.  Without a cgroup, each call process's tree
    is watched as the kernel's is (``report["over_memory"]``)."""
    from adaptive_audit.grading.calls import call_answers

    try:
        data = json.loads(answers_text)
    except (ValueError, RecursionError):
        return answers_text  # the schema refuses it
    if cgroup is not None:  # nothing of the kernel's may outlive it into the calls
        from adaptive_audit.grading.confine import kill_tree

        for pid in cgroup.pids():
            kill_tree(pid)
    wrappers = request.get("call_wrappers") or {}
    confining = [sys.executable, "-m", "adaptive_audit.grading.confine",
                 str(job / "confine.json"), "--"]

    def argv_for(implement: bool) -> list[str]:
        return [*confining, *wrappers.get("helpers" if implement else "library", [])]

    watched = cgroup is None and request["sandboxed"]
    data = call_answers(data, request["problems"], argv_for=argv_for,
                        extraction=request["extraction"], seconds=request["cell_timeout"],
                        memory_limit=request["limits"]["memory_mb"] * 1024 * 1024
                        if watched else None, report=report)
    return json.dumps(data)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    job = Path(args[0])
    try:
        result = run(job)
    except MemoryError:
        result = {"status": "output-limit", "message": "the kernel sent more output than "
                  "the grader keeps", "cell_errors": [], "figures": [], "truncated": True,
                  "answers_text": None}
    text = json.dumps(result)
    with contextlib.suppress(OSError):
        os.remove(job / "result.json")
    (job / "result.json.partial").write_text(text, encoding="utf-8")
    os.replace(job / "result.json.partial", job / "result.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
