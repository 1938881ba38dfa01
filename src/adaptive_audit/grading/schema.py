"""What the grader accepts from a worker and a kernel: shapes, types and sizes, checked.

The answers come from the student's kernel, which may send anything; the result record
comes from the worker.  Both are validated here before any of it is used: a value of
the wrong shape becomes an answer the checks reject (``unsupported``), never an
exception in the grader, and nothing larger than the caps below is kept.
"""

from __future__ import annotations

import base64
import binascii
import json
import math
import re
import struct
from typing import Any

__all__ = ["parse_answers", "clean_result", "png_size", "MAX_TEXT", "MAX_ITEMS",
           "MAX_FIGURE_PIXELS"]

#: Largest string kept from an answer, and most items in a sequence or array.
MAX_TEXT = 20_000
MAX_ITEMS = 10_000
#: Largest figure kept [pixels]: a PNG of a few kilobytes can declare 13000 x 13000
#: pixels, which decoding for the feedback would turn into gigabytes.
MAX_FIGURE_PIXELS = 4_000_000
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_BASE64 = re.compile(r"[A-Za-z0-9+/]*={0,2}")
_STATUSES = ("ok", "missing", "not attempted")
_RESULT_STATUSES = ("executed", "timeout", "kernel-died", "memory", "extraction-failed",
                    "output-limit")


def _unsupported(why: str) -> dict[str, Any]:
    return {"status": "ok", "type": "unsupported", "value": why[:100]}


def _number(value: Any) -> Any:
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value) if math.isfinite(float(value)) else repr(float(value))
    if value in ("nan", "inf", "-inf"):
        return value
    return None


def _value(entry: Any) -> dict[str, Any]:
    """One extracted value (not a function), validated."""
    if not isinstance(entry, dict) or entry.get("status") not in _STATUSES:
        return _unsupported("malformed")
    if entry["status"] != "ok":
        return {"status": entry["status"]}
    kind, value = entry.get("type"), entry.get("value")
    if kind == "number":
        number = _number(value)
        return {"status": "ok", "type": "number", "value": number} if number is not None \
            else _unsupported("malformed number")
    if kind == "boolean" and isinstance(value, bool):
        return {"status": "ok", "type": "boolean", "value": value}
    if kind in ("string", "expression") and isinstance(value, str) and len(value) <= MAX_TEXT:
        return {"status": "ok", "type": kind, "value": value}
    if kind == "sequence" and isinstance(value, list) and len(value) <= MAX_ITEMS and \
            all(isinstance(v, str) and len(v) <= 1000 for v in value):
        return {"status": "ok", "type": "sequence", "value": value}
    if kind == "array" and isinstance(value, list) and len(value) <= MAX_ITEMS:
        shape = entry.get("shape")
        numbers = [_number(v) for v in value]
        if isinstance(shape, list) and len(shape) <= 4 and \
                all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape) \
                and math.prod(shape) == len(value) and None not in numbers:
            return {"status": "ok", "type": "array", "shape": shape, "value": numbers}
        return _unsupported("malformed array")
    if kind in ("unsupported", "not callable") and isinstance(value, str):
        return {"status": "ok", "type": kind, "value": value[:100]}
    return _unsupported(f"{str(kind)[:40]}")


def _library(entry: Any) -> dict[str, Any]:
    """The library functions an implemented answer's call entered, if it says so."""
    called = entry.get("library") if isinstance(entry, dict) else None
    if called is None:
        return {}
    if not isinstance(called, list) or not called or len(called) > 5 or \
            not all(isinstance(c, str) for c in called):
        return {"library": ["(a malformed record of library calls)"]}
    return {"library": [c[:200] for c in called]}


def _function(entry: dict[str, Any], calls: dict[str, list[Any]]) -> dict[str, Any]:
    outputs = entry.get("value")
    if not isinstance(outputs, dict):
        return _unsupported("malformed function")
    kept: dict[str, Any] = {}
    for check_id, inputs in calls.items():
        got = outputs.get(check_id)
        if got == "not attempted":
            kept[check_id] = got
        elif isinstance(got, list) and len(got) == len(inputs):
            kept[check_id] = [
                {"status": "error", "value": str(g.get("value"))[:300], **_library(g)}
                if isinstance(g, dict) and g.get("status") == "error" else
                {**_value(g), **_library(g)} for g in got]
        else:
            kept[check_id] = []  # judged as "not evaluated on every input"
    return {"status": "ok", "type": "function", "value": kept}


def parse_answers(text: Any, requests: dict[str, dict[str, Any]]
                  ) -> dict[str, dict[str, Any]] | None:
    """The answers in ``text`` (JSON from the kernel) for ``requests``, or ``None``.

    Only the problems and names the requests ask for are kept, each validated; an
    answer that is absent is ``missing``.  ``None`` when ``text`` is not a JSON
    object of problems at all (too long, too deep, not JSON).
    """
    if not isinstance(text, str) or len(text) > 2_000_000:
        return None
    try:
        data = json.loads(text)
    except (ValueError, RecursionError):
        return None
    if not isinstance(data, dict):
        return None
    answers: dict[str, dict[str, Any]] = {}
    for number, request in requests.items():
        got = data.get(number)
        got = got if isinstance(got, dict) else {}
        slot: dict[str, Any] = {}
        for declared in request["answers"]:
            name, entry = declared["name"], got.get(declared["name"])
            if entry is None:
                slot[name] = {"status": "missing"}
            elif declared["kind"] == "function" and isinstance(entry, dict) and \
                    entry.get("status") == "ok" and entry.get("type") == "function":
                slot[name] = _function(entry, request["calls"].get(name, {}))
            else:
                slot[name] = _value(entry)
        answers[number] = slot
    return answers


def png_size(text: str) -> tuple[int, int] | None:
    """The width and height a base64 PNG declares in its header, read without decoding
    the image; None if ``text`` does not start as a PNG does."""
    try:
        head = base64.b64decode(text[:32], validate=True)
    except (binascii.Error, ValueError):
        return None
    if len(head) < 24 or not head.startswith(_PNG_SIGNATURE) or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])


def clean_result(data: Any, max_figures: int, max_figure_chars: int) -> dict[str, Any]:
    """A worker's result record with every field of the right type and size.

    Figures are kept only if they are PNGs of at most :data:`MAX_FIGURE_PIXELS`, judged
    from their header; the others are named in ``notes``."""
    if not isinstance(data, dict):
        data = {}
    status = data.get("status") if data.get("status") in _RESULT_STATUSES else \
        "extraction-failed"
    figures, notes = [], []
    for figure in data.get("figures") or []:
        if len(figures) >= max_figures:
            break
        if not (isinstance(figure, dict) and isinstance(figure.get("png"), str) and
                type(figure.get("cell")) is int and figure["cell"] >= 0):
            continue  # not the worker's shape: nothing a student drew
        cell, png = figure["cell"], figure["png"]
        if len(png) > max_figure_chars:
            notes.append(f"a figure of cell {cell} is larger than {max_figure_chars} "
                         "characters: not shown")
            continue
        size = png_size(png) if _BASE64.fullmatch(png) else None
        if size is None:
            notes.append(f"a figure of cell {cell} is not a PNG: not shown")
        elif size[0] * size[1] > MAX_FIGURE_PIXELS:
            notes.append(f"a figure of cell {cell} has {size[0]} x {size[1]} pixels, over "
                         f"the limit of {MAX_FIGURE_PIXELS:,} pixels: not shown")
        else:
            figures.append({"cell": cell, "png": png})
    errors = [str(e)[:400] for e in (data.get("cell_errors") or [])
              if isinstance(e, str)][:50]
    answers = data.get("answers_text")
    return {"status": status, "message": str(data.get("message") or "")[:300],
            "cell_errors": errors, "figures": figures, "notes": notes[:max_figures],
            "truncated": bool(data.get("truncated")),
            "answers_text": answers if isinstance(answers, str) else None}
