"""Execute one submitted notebook and extract its answers (runs inside the sandbox).

``python -m adaptive_audit.grading.worker REQUEST.json`` reads the request (notebook
path, per-cell time limit, the variant's parameters, the answers to read and the
inputs to call functions on), executes the notebook in a fresh kernel (nbclient)
with errors allowed so that every answer cell gets its chance, and writes
``result.json`` beside the request.

The extraction cell runs a fresh copy of :mod:`adaptive_audit.exercises.extraction`'s
source, not the imported module, so a submission that patches the extraction in
its kernel changes nothing; its output goes to a file named by a nonce the
submission cannot know.  No score is computed here: the grader judges the
extracted data in its own process.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import nbformat

#: Largest text kept per output, and images kept for the feedback.
MAX_OUTPUT_CHARS = 20_000
MAX_FIGURES = 12
MAX_FIGURE_BYTES = 2_000_000

_EXTRACTION = """
def __adaptive_audit_extract():
    import json as _json
    _fresh = {{"__name__": "adaptive_audit_grader_spec"}}
    exec(compile({source!r}, "<grader>", "exec"), _fresh)
    _request = _json.loads({request!r})
    _data = {{str(n): _fresh["extract_from_request"](globals(), r)
              for n, r in _request.items()}}
    with open({path!r}, "w", encoding="utf-8") as _stream:
        _stream.write(_json.dumps({{"nonce": {nonce!r}, "answers": _data}}))
__adaptive_audit_extract()
del __adaptive_audit_extract
"""


def _trim(notebook: nbformat.NotebookNode) -> tuple[list[str], list[dict[str, str]], bool]:
    """Cell errors, figures (base64 PNG) and whether outputs were truncated."""
    errors, figures, truncated = [], [], False
    for index, cell in enumerate(notebook.cells):
        if cell.cell_type != "code":
            continue
        for output in cell.get("outputs", []):
            if output.get("output_type") == "error":
                errors.append(f"cell {index}: {output.get('ename')}: "
                              f"{str(output.get('evalue'))[:300]}")
            text = output.get("text")
            if isinstance(text, str) and len(text) > MAX_OUTPUT_CHARS:
                output["text"] = text[:MAX_OUTPUT_CHARS] + "\n[... output truncated]"
                truncated = True
            png = output.get("data", {}).get("image/png")
            if png and len(figures) < MAX_FIGURES and len(png) < MAX_FIGURE_BYTES:
                figures.append({"cell": index, "png": png.replace("\n", "")})
    return errors, figures, truncated


def run(request_path: Path) -> dict[str, Any]:
    from nbclient import NotebookClient
    from nbclient.exceptions import CellTimeoutError, DeadKernelError

    request = json.loads(request_path.read_text(encoding="utf-8"))
    notebook = nbformat.read(request["notebook"], as_version=4)
    spec_source = Path(request["extraction"]).read_text(encoding="utf-8")
    answers_file = request_path.parent / f"answers-{request['nonce']}.json"
    notebook.cells.append(nbformat.v4.new_code_cell(_EXTRACTION.format(
        source=spec_source, request=json.dumps(request["problems"]), path=str(answers_file),
        nonce=request["nonce"])))
    client = NotebookClient(notebook, timeout=request["cell_timeout"], allow_errors=True,
                            kernel_name="python3", record_timing=False,
                            resources={"metadata": {"path": str(request_path.parent)}})
    started = time.perf_counter()
    status, message = "executed", ""
    try:
        client.execute()
    except CellTimeoutError as error:
        status, message = "timeout", f"a cell ran longer than {request['cell_timeout']:g} s " \
                                     f"({str(error).splitlines()[0][:200]})"
    except DeadKernelError as error:
        status, message = "kernel-died", f"the kernel died ({str(error)[:200]})"
    notebook.cells.pop()  # the extraction cell is not the student's
    errors, figures, truncated = _trim(notebook)
    if any(e.split(": ", 2)[1] == "MemoryError" for e in errors) and status == "executed":
        status, message = "memory", "a cell ran out of memory (MemoryError)"
    answers = None
    if status == "executed" and answers_file.is_file():
        payload = json.loads(answers_file.read_text(encoding="utf-8"))
        if payload.get("nonce") == request["nonce"]:
            answers = payload["answers"]
    if status == "executed" and answers is None:
        status, message = "extraction-failed", "the answers could not be read back"
    return {"status": status, "message": message, "cell_errors": errors,
            "figures": figures, "truncated": truncated, "answers": answers,
            "seconds": time.perf_counter() - started}


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    request_path = Path(args[0])
    result = run(request_path)
    (request_path.parent / "result.json").write_text(json.dumps(result), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
