"""Reading a notebook's answers as plain data: the part of grading that runs in the kernel.

Kept free of dataclasses and of the rest of the package, so the grader can execute
a fresh copy of this file's source inside a student's kernel (see
:mod:`adaptive_audit.grading.worker`): patching the imported module there changes
nothing.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping
from typing import Any

__all__ = ["extract_from_request", "call_function", "library_root", "LIBRARY",
           "STUDENT_HELPERS", "HOOK_REMOVED", "MAX_PICKLE_BYTES"]

#: Largest function copied out of a kernel, with the data it holds [bytes].
MAX_PICKLE_BYTES = 1_000_000

#: What a result's ``"library"`` list holds when the call removed the watch itself.
HOOK_REMOVED = "(the profile hook was removed)"

#: The package whose calls an answer the student must implement may not make.
LIBRARY = "adaptive_audit"

#: Files of the package a student's implementation may call, relative to its folder:
#: the notebook helpers and the problems' declared data (``rbf_unknown_function``, in
#: ``plants/nonlinearities.py``), which compute no answer, and the declaration,
#: extraction and comparison of answers (``exercises/spec.py`` and the modules it
#: gathers).
STUDENT_HELPERS = ("__init__.py", "exercises/__init__.py", "exercises/catalog.py",
                   "plants/nonlinearities.py",
                   "exercises/spec.py", "exercises/declarations.py",
                   "exercises/expressions.py", "exercises/comparison.py",
                   "exercises/judging.py", "exercises/extraction.py")


def library_root() -> str:
    """The folder of the installed ``adaptive_audit`` package (what the watch guards)."""
    import importlib.util
    import os

    spec = importlib.util.find_spec(LIBRARY)
    locations = list(spec.submodule_search_locations or []) if spec else []
    return os.path.realpath(locations[0]) if locations else ""


def _watched(function: Any, arguments: Any, root: str) -> tuple[Any, list[str]]:
    """Call ``function(*arguments)`` and name the library functions it entered.

    A profile hook (``sys.setprofile``, and ``threading.setprofile`` for threads the
    call starts) records each Python function whose code lives in a file under
    ``root`` (the package's folder) outside :data:`STUDENT_HELPERS`, where code from
    elsewhere calls it during the call: the entry points, named by their file and
    qualified name (``adaptive_audit/simulate.py:simulate``).  Code is told by its
    file, not by its module's ``__name__``, which a notebook can rename.  A call that
    removes or replaces the hook, or a ``sys.setprofile`` replaced beforehand, is
    reported as :data:`HOOK_REMOVED`: a canary call before and after must reach the
    hook.  It cannot be told apart from a call that hides a library call.
    """
    import os
    import sys
    import threading

    entered: dict[str, None] = {}  # in the order of the first call
    prefix = root.rstrip("/") + "/"
    allowed = {prefix + name for name in STUDENT_HELPERS}
    verdicts: dict[str, str | None] = {}  # file name -> its path under root, or None

    def library(frame: Any) -> str | None:
        if frame is None or not root:
            return None
        filename = frame.f_code.co_filename
        if filename not in verdicts:
            real = os.path.realpath(filename) if filename[:1] == "/" else ""
            verdicts[filename] = (real[len(prefix) - len(os.path.basename(root)) - 1:]
                                  if real.startswith(prefix) and real not in allowed
                                  else None)
        return verdicts[filename]

    def watch(frame: Any, event: str, _: Any) -> None:
        # record where the student's code enters the library, not the library's own calls
        if event == "call":
            where = library(frame)
            if where is not None and library(frame.f_back) is None:
                code = frame.f_code
                name = getattr(code, "co_qualname", code.co_name).replace(
                    "__create_fn__.<locals>.", "")
                entered.setdefault(f"{where}:{name}", None)

    seen: list[bool] = []

    def canary() -> None:  # a call the hook must see, or it is not the real one
        return None

    def watching(frame: Any, event: str, argument: Any) -> None:
        if frame.f_code is canary.__code__:
            seen.append(True)
        watch(frame, event, argument)

    previous = sys.getprofile()
    sys.setprofile(watching)
    threading.setprofile(watching)
    canary()
    try:
        result = function(*arguments)
    finally:
        seen_before = bool(seen)
        seen.clear()
        canary()
        intact = seen_before and bool(seen) and sys.getprofile() is watching
        sys.setprofile(previous)
        threading.setprofile(None)  # type: ignore[arg-type]
    if not intact:
        entered.setdefault(HOOK_REMOVED, None)
    return result, list(entered)


def _plain(value: Any) -> Any:
    """A JSON-ready copy of a number, array, bool, string or sympy expression."""
    import numpy as np

    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()  # a 0-d array is its one value
    if isinstance(value, (bool, np.bool_)):
        return {"type": "boolean", "value": bool(value)}
    if isinstance(value, (int, float, np.integer, np.floating)):
        number = float(value)
        return {"type": "number", "value": number if math.isfinite(number) else repr(number)}
    if isinstance(value, str):
        return {"type": "string", "value": value}
    if isinstance(value, (set, frozenset)):
        return {"type": "sequence", "value": sorted(str(v) for v in value)}
    try:
        import sympy

        if isinstance(value, sympy.logic.boolalg.BooleanAtom):
            return {"type": "boolean", "value": bool(value)}
        if isinstance(value, sympy.MatrixBase):
            try:
                value = np.array(value.tolist(), dtype=float)  # a numeric Matrix
            except (TypeError, ValueError):
                return {"type": "unsupported", "value": "symbolic sympy Matrix"}
    except ImportError:  # pragma: no cover - sympy is installed with the exercises
        pass
    if isinstance(value, (np.ndarray, list, tuple)):
        array = np.asarray(value, dtype=object if isinstance(value, (list, tuple)) and value
                           and isinstance(value[0], str) else None)
        if array.dtype == object and not (array.size and isinstance(array.flat[0], str)):
            # numbers of another kind (sympy Floats, Fractions) in a list or tuple
            with contextlib.suppress(TypeError, ValueError):
                array = np.asarray(array, dtype=float)
        if array.dtype.kind in "fiub":
            data = np.asarray(array, dtype=float)
            return {"type": "array", "shape": list(data.shape),
                    "value": [v if math.isfinite(v) else repr(v) for v in data.ravel()]}
        return {"type": "sequence", "value": [str(v) for v in value]}
    try:
        import sympy

        if isinstance(value, sympy.Basic):
            if value.is_number and not value.free_symbols:
                try:
                    return {"type": "number", "value": float(value)}
                except TypeError:
                    pass
            return {"type": "expression", "value": sympy.srepr(value)}
    except ImportError:  # pragma: no cover - sympy is installed with the exercises
        pass
    return {"type": "unsupported", "value": type(value).__name__}


def call_function(function: Any, calls: Mapping[str, Any], *, implement: bool, root: str
                  ) -> dict[str, Any]:
    """``function``'s results on each check's inputs: ``{check id: [result, ...]}``.

    A ``NotImplementedError`` marks a check's results ``"not attempted"``; any other
    exception is recorded with its message.  For an answer that must be implemented
    (``implement``), each result also names the library functions the call entered
    (``"library"``, from :func:`_watched` with the package folder ``root``).
    """
    outputs: dict[str, Any] = {}
    for check_id, inputs in calls.items():
        results: Any = []
        for arguments in inputs:
            try:
                if implement:
                    returned, entered = _watched(function, arguments, root)
                    results.append({"status": "ok", **_plain(returned),
                                    **({"library": entered[:5]} if entered else {})})
                else:
                    results.append({"status": "ok", **_plain(function(*arguments))})
            except RecursionError:
                results.append({"status": "error", "value": "RecursionError"})
            except NotImplementedError:
                results = "not attempted"
                break
            except Exception as error:  # the student's function may raise anything
                results.append({"status": "error",
                                "value": f"{type(error).__name__}: {error}"[:300]})
        outputs[check_id] = results
    return outputs


def _exported(function: Any) -> dict[str, Any]:
    """``function`` copied out by value (cloudpickle, base64), for a call process."""
    import base64

    try:
        import cloudpickle

        data = cloudpickle.dumps(function)
    except Exception as error:  # anything the function holds may refuse to be copied
        return {"status": "ok", "type": "function", "pickle": None,
                "why": f"{type(error).__name__}: {error}"[:200]}
    if len(data) > MAX_PICKLE_BYTES:
        return {"status": "ok", "type": "function", "pickle": None,
                "why": f"it holds {len(data):,} bytes with its data, over the limit of "
                       f"{MAX_PICKLE_BYTES:,}"}
    return {"status": "ok", "type": "function", "pickle": base64.b64encode(data).decode()}


def extract_from_request(namespace: Mapping[str, Any], request: Mapping[str, Any]
                         ) -> dict[str, Any]:
    """Read the answers ``request`` names from ``namespace`` as plain data.

    Functions are called on the request's inputs (:func:`call_function`), or, when
    the request says ``export_functions`` (the grader), copied out by value without
    being called: the grader calls them in processes of their own, where the
    notebook's other code never runs.
    Self-contained (numpy, sympy and cloudpickle aside), so the grader can run a
    fresh copy of this module's source in a student's kernel, out of reach of any
    monkeypatching.
    """
    extracted: dict[str, Any] = {}
    export = bool(request.get("export_functions"))
    for entry in request["answers"]:
        name, kind = entry["name"], entry["kind"]
        if name not in namespace:
            extracted[name] = {"status": "missing"}
            continue
        value = namespace[name]
        if type(value).__name__ == "_NotAttempted":
            extracted[name] = {"status": "not attempted"}
            continue
        if kind != "function":
            try:
                extracted[name] = {"status": "ok", **_plain(value)}
            except Exception as error:  # a value no kind can hold (nested too deep, ...)
                extracted[name] = {"status": "ok", "type": "unsupported",
                                   "value": type(error).__name__}
            continue
        if not callable(value):
            extracted[name] = {"status": "ok", "type": "not callable",
                               "value": type(value).__name__}
            continue
        if export:
            extracted[name] = _exported(value)
            continue
        implement = bool(entry.get("implement"))
        root = str(request.get("library_root") or "") or (library_root() if implement else "")
        extracted[name] = {"status": "ok", "type": "function", "value": call_function(
            value, request["calls"].get(name, {}), implement=implement, root=root)}
    return extracted
