"""The call processes (grading/calls.py): functions copied out of a notebook and called
in a process of their own, public inputs first, hidden ones after.

These run the call process without the sandbox (``argv`` empty), which tests the
protocol and what the process reports; the sandboxed path runs in the grading batches
(test_grader.py, test_security.py).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from adaptive_audit.exercises import extraction
from adaptive_audit.grading import sandbox
from adaptive_audit.grading.calls import call_function_answer

EXTRACTION = Path(extraction.__file__).read_text(encoding="utf-8")


def _exported(source: str, name: str) -> dict:
    """``name`` from ``source`` run as a notebook's cell, copied out as the kernel does."""
    namespace: dict = {"__name__": "__main__"}
    exec(compile(source, "<cell>", "exec"), namespace)
    return extraction._exported(namespace[name])


def _call(exported: dict, calls: dict, hidden: set[str], *, implement: bool = False,
          environment: dict | None = None, seconds: float = 60.0) -> dict:
    return call_function_answer(exported, calls, hidden, implement=implement,
                                root=str(sandbox.package_directory()), argv=[],
                                extraction=EXTRACTION, seconds=seconds,
                                environment=environment)


#: A function that reports whether the hidden input (a list [123.0, 456.0]) is
#: anywhere in its process's memory: 1.0 if it is, 0.0 if not.
SEES_HIDDEN = """
import gc
def probe(a, b):
    print("noise on stdout", a, b)   # the process's output goes nowhere
    return float(any(isinstance(o, list) and o == [123.0, 456.0] for o in gc.get_objects()))
"""


def test_the_hidden_inputs_arrive_only_after_the_public_results():
    calls = {"public": [[1.0, 2.0], [3.0, 4.0]], "secret": [[123.0, 456.0]]}
    outputs = _call(_exported(SEES_HIDDEN, "probe"), calls, {"secret"})
    assert [r["value"] for r in outputs["public"]] == [0.0, 0.0], outputs
    # the probe is not blind: in the hidden round it finds its own input
    assert [r["value"] for r in outputs["secret"]] == [1.0], outputs


def test_results_errors_and_not_attempted_come_back_as_data():
    source = """
import numpy as np
def f(x):
    if x < 0:
        raise ValueError("negative")
    return np.array([x, 2 * x])
def g(x):
    raise NotImplementedError
"""
    outputs = _call(_exported(source, "f"), {"c": [[1.0], [-1.0]]}, set())
    assert outputs["c"][0] == {"status": "ok", "type": "array", "shape": [2],
                               "value": [1.0, 2.0]}
    assert outputs["c"][1] == {"status": "error", "value": "ValueError: negative"}
    assert _call(_exported(source, "g"), {"c": [[1.0]]}, set()) == {"c": "not attempted"}


def test_a_call_that_takes_too_long_fails_its_checks_only():
    source = "import time\ndef slow(x):\n    time.sleep(30)\n    return x\n"
    outputs = _call(_exported(source, "slow"), {"a": [[1.0]], "b": [[2.0]]}, {"b"},
                    seconds=2.0)
    for check in ("a", "b"):
        assert outputs[check][0]["status"] == "error"
        assert "did not return within 2 s" in outputs[check][0]["value"], outputs


def test_a_function_that_cannot_be_copied_out_says_why():
    exported = _exported("import threading\nlock = threading.Lock()\n"
                         "def f(x):\n    return lock.locked()\n", "f")
    assert exported["pickle"] is None and "lock" in exported["why"]
    outputs = _call(exported, {"c": [[1.0], [2.0]]}, set())
    assert all(r["status"] == "error" and "could not be copied out of the notebook" in
               r["value"] for r in outputs["c"]), outputs


@pytest.mark.parametrize("source", [
    # a library function held by reference, imported in the body, or reached as an
    # attribute of the package
    "from adaptive_audit.metrics import optimal_young_epsilon\n"
    "def f(k):\n    return optimal_young_epsilon(k)\n",
    "def f(k):\n    from adaptive_audit.metrics import optimal_young_epsilon\n"
    "    return optimal_young_epsilon(k)\n",
    "import adaptive_audit\ndef f(k):\n    return adaptive_audit.optimal_young_epsilon(k)\n",
])
def test_a_library_call_is_named_where_only_the_helpers_exist(source, tmp_path):
    helpers = tmp_path / "helpers" / "adaptive_audit"
    sandbox._stage_helpers(sandbox.package_directory(), helpers)
    environment = {**os.environ, "PYTHONPATH": str(helpers.parent)}
    outputs = _call(_exported(source, "f"), {"c": [[2.0]], "h": [[3.0]]}, {"h"},
                    implement=True, environment=environment)
    for check in ("c", "h"):
        (result,) = outputs[check]
        assert result["status"] == "error" and result["library"][0].startswith(
            "adaptive_audit"), outputs


def test_the_helpers_a_student_may_call_still_work_there(tmp_path):
    helpers = tmp_path / "helpers" / "adaptive_audit"
    sandbox._stage_helpers(sandbox.package_directory(), helpers)
    environment = {**os.environ, "PYTHONPATH": str(helpers.parent)}
    source = ("from adaptive_audit.exercises.catalog import rbf_unknown_function\n"
              "def f(x):\n    return float(rbf_unknown_function(x))\n")
    outputs = _call(_exported(source, "f"), {"c": [[0.5]]}, set(), implement=True,
                    environment=environment)
    (result,) = outputs["c"]
    assert result["status"] == "ok" and "library" not in result, outputs


def test_a_call_over_the_memory_limit_is_stopped_and_reported():
    """Where no cgroup caps it, the worker watches each call process's tree as it
    watches a kernel's: a child holding 400 MB against a 200 MB limit is stopped."""
    source = """
import subprocess, sys
def hog(x):
    code = ("import time; b = bytearray(400 << 20); b[::4096] = b'x' * len(b[::4096]); "
            "time.sleep(30)")
    subprocess.run([sys.executable, "-c", code])
    return x
"""
    report: dict = {}
    outputs = call_function_answer(_exported(source, "hog"), {"c": [[1.0]]}, set(),
                                   implement=False, root="", argv=[], extraction=EXTRACTION,
                                   seconds=60.0, memory_limit=200 << 20, report=report)
    assert report.get("over_memory") is True
    assert outputs["c"][0]["status"] == "error", outputs


def test_a_call_that_closes_the_process_pipes_only_loses_its_own_results():
    """A function that closes every descriptor of its process (the request and reply
    pipes among them) ends that process's conversation: its checks fail in time."""
    source = "import os\ndef f(x):\n    os.closerange(3, 64)\n    return x\n"
    outputs = _call(_exported(source, "f"), {"a": [[1.0]], "b": [[2.0]]}, {"b"},
                    seconds=2.0)
    assert all(outputs[c][0]["status"] == "error" for c in ("a", "b")), outputs
