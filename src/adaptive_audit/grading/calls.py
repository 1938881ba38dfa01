"""Calling a submission's functions where nothing else of the notebook runs.

The kernel that ran the notebook never sees a check's inputs: its extraction copies
each function answer out by value (cloudpickle) and reads the plain values, and the
kernel is shut down.  Then, for each function, the worker (:mod:`.worker`) starts a
*call process* of its own, in a sandbox of its own (a fresh tmpfs, PID and IPC
namespaces, the same limits, keyring and seccomp filter as a kernel), which:

1. loads the function and calls it on the **public** checks' inputs, and answers;
2. only then receives the **hidden** checks' inputs, calls it on them, answers and
   ends.

Only the returned values are kept, as plain data; no output, display or file of the
process is.  So a hidden input is never in a process where other code of the student
ran before it arrived and whose results are shown afterwards in a message: the public
results are read before the hidden inputs are sent, and a hidden check's message
names no value.

**The library, decided here.**  For an answer the student must implement, the call
process's package holds only the files a student may call
(:data:`~adaptive_audit.exercises.extraction.STUDENT_HELPERS`): a function that imports
or refers to any other part of ``adaptive_audit`` cannot be loaded or fails when it
reaches for it, and each result then names the module (``"library"``), so it earns
nothing.  Whatever the notebook patched in its kernel (the profile hook,
``posixpath.realpath``, ``json.dumps``, code objects' file names) stayed there.  The
profile watch still runs in the call process and catches library code carried in by
value under its own file names, in the calling thread and ``threading``'s threads (a
thread started with ``_thread`` escapes it).  The library's source carried in by value,
re-typed or pasted under any file names is copying, and is not detected.  The names a
library call entered come from the call itself, so a hidden check's message shows
none of them (:func:`~adaptive_audit.exercises.judging.grade_answers`).

Without the sandbox (a grader that cannot run bubblewrap), the call process is a plain
subprocess under the same limits, with the library importable: only the watch decides.
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from typing import Any

from adaptive_audit.grading.confine import WATCH_INTERVAL, tree_memory

__all__ = ["call_answers", "RUNNER", "MAX_REPLY_BYTES"]

#: Largest reply a call process may send for one round [bytes].
MAX_REPLY_BYTES = 4_000_000

#: The call process's program (run as ``python -c RUNNER``).  It keeps private copies
#: of its standard input and output for the two rounds and points descriptors 0-2 at
#: /dev/null, so what the function prints goes nowhere.
RUNNER = r"""
import base64, json, os, pickle, re, sys
replies = os.fdopen(os.dup(1), "w", encoding="utf-8")
requests = os.fdopen(os.dup(0), "r", encoding="utf-8")
null = os.open(os.devnull, os.O_RDWR)
for descriptor in (0, 1, 2):
    os.dup2(null, descriptor)
sys.stdout = sys.stderr = open(os.devnull, "w")
first = json.loads(requests.readline())
grader = {"__name__": "adaptive_audit_grader_calls"}
exec(compile(first["extraction"], "<grader>", "exec"), grader)
call = grader["call_function"]


def failed(calls, why, library=None):
    record = {"status": "error", "value": why[:300]}
    if library:
        record["library"] = [library[:200]]
    return {check: [dict(record) for _ in inputs] for check, inputs in calls.items()}


def library_named(text):
    # the part of the package a failure names: not in this process's package
    found = re.search(r"'(adaptive_audit(?:\.\w+)*)'", text)
    return found.group(1) if found else None


try:
    function = pickle.loads(base64.b64decode(first["pickle"]))
    why = library = None
except BaseException as error:
    function, why = None, f"{type(error).__name__}: {error}"
    library = library_named(why) if first["implement"] else None


def answer(calls):
    if function is None:
        reply = failed(calls, why, library)
    else:
        reply = {}
        for check, inputs in calls.items():
            try:
                reply.update(call(function, {check: inputs}, implement=first["implement"],
                                  root=first["root"]))
            except BaseException as error:  # a SystemExit, a KeyboardInterrupt
                reply.update(failed({check: inputs}, f"{type(error).__name__}: {error}"))
            for result in reply[check] if isinstance(reply[check], list) else ():
                named = library_named(str(result.get("value", ""))) \
                    if result.get("status") == "error" and first["implement"] else None
                if named:
                    result.setdefault("library", [named[:200]])
    replies.write(json.dumps(reply) + "\n")
    replies.flush()


answer(first["calls"])
answer(json.loads(requests.readline())["calls"])
"""


def _failed(calls: Mapping[str, Sequence[Any]], why: str) -> dict[str, Any]:
    return {check: [{"status": "error", "value": why} for _ in inputs]
            for check, inputs in calls.items()}


class _CallProcess:
    """One call process and its two rounds, each within ``seconds``."""

    def __init__(self, argv: Sequence[str], environment: Mapping[str, str] | None,
                 seconds: float, memory_limit: int | None = None) -> None:
        self.seconds, self.memory_limit, self.over_memory = seconds, memory_limit, False
        self.process = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        stderr=subprocess.DEVNULL, start_new_session=True,
                                        env=dict(environment) if environment else None)
        self.pending = b""

    def exchange(self, message: dict[str, Any]) -> dict[str, Any] | None:
        """Send ``message`` (a line of JSON), read one line back; ``None`` if the
        process ended, took longer than ``seconds`` or answered no JSON object."""
        assert self.process.stdin is not None and self.process.stdout is not None
        data = (json.dumps(message) + "\n").encode()
        deadline = time.monotonic() + self.seconds
        reading, writing = self.process.stdout.fileno(), self.process.stdin.fileno()
        os.set_blocking(writing, False)
        received = self.pending
        while b"\n" not in received:
            left = deadline - time.monotonic()
            if left <= 0 or len(received) > MAX_REPLY_BYTES:
                return None
            # where no cgroup counts the process tree's memory, the worker does
            if self.memory_limit is not None and \
                    tree_memory(self.process.pid) > self.memory_limit:
                self.over_memory = True
                return None
            ready, writable, _ = select.select([reading], [writing] if data else [], [],
                                               min(left, WATCH_INTERVAL))
            if writable:
                try:
                    data = data[os.write(writing, data[:65536]):]
                except BlockingIOError:
                    pass
                except BrokenPipeError:  # it closed its input: read what it still sends
                    data = b""
            if ready:
                chunk = os.read(reading, 65536)
                if not chunk:
                    return None
                received += chunk
        line, _, self.pending = received.partition(b"\n")
        try:
            reply = json.loads(line)
        except (ValueError, RecursionError):
            return None
        return reply if isinstance(reply, dict) else None

    def stop(self) -> None:
        with contextlib.suppress(OSError):
            os.killpg(self.process.pid, signal.SIGKILL)
        with contextlib.suppress(OSError, subprocess.TimeoutExpired):
            self.process.kill()
            self.process.wait(timeout=10)
        for stream in (self.process.stdin, self.process.stdout):
            with contextlib.suppress(OSError):
                if stream is not None:
                    stream.close()


def _outputs(reply: dict[str, Any] | None, calls: Mapping[str, Sequence[Any]], seconds: float
             ) -> dict[str, Any]:
    """The reply's results for ``calls``, each check either its list or a failure."""
    if reply is None:
        return _failed(calls, f"the call did not return within {seconds:g} s, or its "
                              "process ended")
    return {check: reply.get(check) if isinstance(reply.get(check), list) or
            reply.get(check) == "not attempted" else
            [{"status": "error", "value": "no result"} for _ in inputs]
            for check, inputs in calls.items()}


def call_function_answer(exported: dict[str, Any], calls: Mapping[str, Sequence[Any]],
                         hidden: set[str], *, implement: bool, root: str,
                         argv: Sequence[str], extraction: str, seconds: float,
                         environment: Mapping[str, str] | None = None,
                         memory_limit: int | None = None, report: dict[str, Any] | None = None
                         ) -> dict[str, Any]:
    """One exported function's results on ``calls`` (``{check id: [arguments, ...]}``),
    public checks first, then the ``hidden`` ones, in a call process ``argv``.

    With ``memory_limit`` [bytes], the process tree is stopped above it and
    ``report["over_memory"]`` set (where no cgroup caps it)."""
    public = {c: i for c, i in calls.items() if c not in hidden}
    secret = {c: i for c, i in calls.items() if c in hidden}
    if not isinstance(exported.get("pickle"), str):
        why = f"the function could not be copied out of the notebook ({exported.get('why')})"
        return _failed(calls, str(why)[:300])
    process = _CallProcess([*argv, sys.executable, "-c", RUNNER], environment, seconds,
                           memory_limit)
    try:
        outputs = _outputs(process.exchange({
            "extraction": extraction, "pickle": exported["pickle"], "implement": implement,
            "root": root, "calls": public}), public, seconds)
        # the hidden inputs only now, after the public results are in
        outputs.update(_outputs(process.exchange({"calls": secret}), secret, seconds)
                       if secret else {})
    finally:
        process.stop()
        if report is not None and process.over_memory:
            report["over_memory"] = True
    return outputs


def call_answers(data: Any, requests: Mapping[str, Mapping[str, Any]], *,
                 argv_for: Any, extraction: str, seconds: float,
                 environment: Mapping[str, str] | None = None,
                 memory_limit: int | None = None, report: dict[str, Any] | None = None
                 ) -> Any:
    """``data`` (the kernel's answers) with each exported function replaced by its
    results (``{"type": "function", "value": {check id: results}}``).

    ``argv_for(implement)`` is the command prefix of a call process: the sandbox with
    the helpers-only package for an answer to implement, the student's package
    otherwise.  Entries that are not exported functions are left for the schema.
    ``memory_limit`` and ``report`` are :func:`call_function_answer`'s.
    """
    if not isinstance(data, dict):
        return data
    for number, request in requests.items():
        slot = data.get(number)
        if not isinstance(slot, dict):
            continue
        hidden = set(request.get("hidden", ()))
        for declared in request["answers"]:
            name = declared["name"]
            entry = slot.get(name)
            if declared["kind"] != "function" or not isinstance(entry, dict) or \
                    entry.get("type") != "function" or entry.get("status") != "ok" or \
                    "pickle" not in entry:
                continue
            calls = request["calls"].get(name, {})
            implement = bool(declared.get("implement"))
            slot[name] = {"status": "ok", "type": "function", "value": call_function_answer(
                entry, calls, hidden, implement=implement,
                root=str(request.get("library_root") or ""), argv=argv_for(implement),
                extraction=extraction, seconds=seconds, environment=environment,
                memory_limit=memory_limit, report=report)}
    return data
