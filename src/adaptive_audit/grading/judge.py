"""Judge a submission's extracted answers, one check at a time, in a process of its own.

``python -m adaptive_audit.grading.judge`` reads ``{"answers", "variant", "skip"}`` as
JSON on standard input and writes one JSON line as each check starts and one with its
result, so the grader (:func:`judge_answers`) can stop a check that runs too long
(sympy on a huge expression), record it as failed, and go on with the rest in a new
process.  The judge never runs the student's code: it compares data.
"""

from __future__ import annotations

import json
import os
import resource
import select
import subprocess
import sys
import time
from collections.abc import Sequence
from typing import Any

__all__ = ["judge_answers", "CHECK_TIMEOUT"]

#: Longest time one check may take [s]; the library's hidden experiments take ~2 s.
CHECK_TIMEOUT = 60.0
#: Address-space limit of the judge process [MiB].
JUDGE_MEMORY_MB = 3072


def _run(payload: dict[str, Any]) -> None:
    import dataclasses

    from adaptive_audit.exercises import parameters, problems
    from adaptive_audit.exercises.spec import grade_answers

    variant = {int(k): v for k, v in payload["variant"].items()}
    skip = {(int(p), c) for p, c in payload["skip"]}
    for item in problems():
        values = parameters(item.number, variant)
        answers = payload["answers"].get(str(item.number), {})
        for check in item.checks:
            if (item.number, check.id) in skip:
                continue
            print(json.dumps({"start": [item.number, check.id]}), flush=True)
            single = dataclasses.replace(item, checks=(check,))
            for result in grade_answers(single, answers, values, hidden=True,
                                        reveal=payload.get("reveal", False)):
                print(json.dumps({"result": result.as_dict()}), flush=True)


def _failed(problem: int, check: Any, why: str) -> dict[str, Any]:
    return {"problem": problem, "check": check.id, "answer": check.answer,
            "points": check.points, "awarded": 0.0, "status": "failed", "message": why,
            "hidden": check.hidden}


def _limit() -> None:
    limit = JUDGE_MEMORY_MB * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def judge_answers(answers: dict[str, Any], variant: dict[int, dict[str, float]],
                  check_timeout: float = CHECK_TIMEOUT, *, reveal: bool = False
                  ) -> list[dict[str, Any]]:
    """Every check's result (as dicts) for ``answers``, each check under a time limit.

    ``reveal`` adds each failed check's expected value to its message (``grade
    --reveal``, after the deadline).

    A check that runs past ``check_timeout`` or crashes the judge is recorded as
    failed with a message saying so; the other checks are judged as usual.
    """
    from adaptive_audit.exercises import problems

    declared = {(p.number, c.id): c for p in problems() for c in p.checks}
    order = list(declared)
    done: dict[tuple[int, str], dict[str, Any]] = {}
    while len(done) < len(order):
        payload = json.dumps({"answers": answers,
                              "variant": {str(k): v for k, v in variant.items()},
                              "skip": [list(k) for k in done], "reveal": reveal})
        process = subprocess.Popen([sys.executable, "-m", "adaptive_audit.grading.judge"],
                                   stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                   stderr=subprocess.DEVNULL, preexec_fn=_limit,
                                   env={**os.environ, "MPLBACKEND": "Agg"})
        assert process.stdin is not None and process.stdout is not None
        process.stdin.write(payload.encode())
        process.stdin.close()
        current: tuple[int, str] | None = None
        deadline = time.monotonic() + check_timeout * 2  # the first check pays the imports
        buffer = b""
        while True:
            remaining = deadline - time.monotonic()
            ready = select.select([process.stdout], [], [], max(remaining, 0))[0]
            if not ready:
                why = f"could not be judged within {check_timeout:g} s; simplify the answer"
                break
            chunk = os.read(process.stdout.fileno(), 65536)
            if not chunk:
                why = "the judge stopped on this answer; check its kind and form"
                break
            buffer += chunk
            *lines, buffer = buffer.split(b"\n")
            for line in lines:
                message = json.loads(line)
                if "start" in message:
                    current = (message["start"][0], message["start"][1])
                    deadline = time.monotonic() + check_timeout
                else:
                    result = message["result"]
                    done[(result["problem"], result["check"])] = result
                    current = None
        process.kill()
        process.wait()
        if len(done) == len(order):
            break
        if current is None:  # died before starting a check: every remaining one fails
            current = next(k for k in order if k not in done)
        done[current] = _failed(current[0], declared[current], why)
    return [done[k] for k in order]


def main(argv: Sequence[str] | None = None) -> int:
    _run(json.loads(sys.stdin.read()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
