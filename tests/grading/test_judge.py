"""The judge: warm judges give a judge-per-submission's results, limits included.

A run judges with a :class:`~adaptive_audit.grading.judge.JudgePool` of warm judge
processes; each keeps its imports and the library's reference experiments cached by
their arguments (Problem 5's ``mismatch_sup`` by the library, Problem 3's
escape, Problem 9's audit) from one submission to the next.  Every result must equal
what a judge process started for that submission alone gives: per variant, after a
check ran too long, after a judge died, and a judge that answers out of turn is not
trusted.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest
import sympy

from adaptive_audit.exercises import parameters, problem
from adaptive_audit.exercises.spec import extract_answers
from adaptive_audit.grading import judge
from adaptive_audit.grading.judge import JudgePool, judge_answers
from adaptive_audit.grading.roster import variant_parameters
from adaptive_audit_instructor.hidden import P5_HIDDEN_TAUS
from adaptive_audit_instructor.references import mismatch_sup

ALICE, BOB = variant_parameters("alice"), variant_parameters("bob")


def answers_for(variant: dict, namespace: dict, numbers: tuple[int, ...]) -> dict:
    """What a worker extracts from ``namespace`` for ``variant`` (hidden inputs too)."""
    return {str(n): extract_answers(problem(n), namespace, parameters(n, variant))
            for n in numbers}


def right_for(variant: dict) -> dict:
    """Problems 2 and 5 answered right for ``variant`` only: its ``rho``, and a
    ``mismatch_sup`` right at that variant's own ``tau`` and one hidden one only."""
    p2 = parameters(2, variant)
    # the library's values (outside the library-call watch) at the variant's own tau and
    # the first hidden one: half of the hidden check's inputs for this variant, a
    # quarter for another
    table = {t: mismatch_sup(t) for t in (parameters(5, variant)["tau"], P5_HIDDEN_TAUS[0])}
    z, u_c = sympy.symbols("z u_c")
    return {"rho": p2["delta_bar"] / (2 * p2["epsilon"] * (p2["k"] - p2["epsilon"] / 2))
            ** 0.5, "best_epsilon": lambda k: k,
            "radius": lambda d, k, e: d / (2 * e * (k - e / 2)) ** 0.5,
            "mismatch": z - u_c, "mismatch_sup": lambda tau: table.get(tau, 0.5)}


def status(results: list[dict], check: str) -> str:
    return next(r["status"] for r in results if r["check"] == check)


def test_warm_judges_keep_nothing_of_one_variant_for_another():
    """One warm judge judges Alice, Bob, then Alice again: each result is the one a
    judge of its own gives, and Alice's cached reference is not Bob's."""
    namespace = right_for(ALICE)
    requests = [(answers_for(ALICE, namespace, (2, 5)), ALICE),
                (answers_for(BOB, namespace, (2, 5)), BOB),
                (answers_for(ALICE, namespace, (2, 5)), ALICE)]
    with JudgePool(warm=1) as pool:
        warm = [judge_answers(a, v, pool=pool) for a, v in requests]
        assert pool.started == 1  # the same process judged all three
    alone = [judge_answers(a, v) for a, v in requests]
    assert warm == alone
    assert [next(r["awarded"] for r in result if r["check"] == "sup_hidden")
            for result in warm] == [2.0, 1.0, 2.0]
    assert [status(r, "rho_value") for r in warm] == ["passed", "failed", "passed"]


def test_reveal_in_a_warm_judge_is_asked_per_submission():
    """A warm judge that revealed for one submission does not for the next."""
    request = (answers_for(BOB, right_for(ALICE), (2,)), BOB)
    with JudgePool() as pool:
        shown = judge_answers(*request, reveal=True, pool=pool)
        hidden = judge_answers(*request, pool=pool)
    assert hidden == judge_answers(*request) and shown == judge_answers(*request, reveal=True)
    assert "expected" in next(r["message"] for r in shown if r["check"] == "rho_value")
    assert "expected" not in next(r["message"] for r in hidden if r["check"] == "rho_value")


def test_a_check_past_its_time_ends_the_warm_judge_and_is_failed():
    """Problem 1's ``u`` as a 12th power of eight symbols: sympy expands it for longer
    than the limit.  Each check that expands it (the public error equation, the hidden
    V') fails with the limit's message and ends its judge, the checks after it are
    judged by a fresh judge, and the next submission gets the usual result."""
    symbols = sympy.symbols("x r r_dot k gamma1 gamma2 theta1_hat theta2_hat")
    slow = answers_for({}, {"u": sum(symbols) ** 12}, (1,))
    good = (answers_for(ALICE, right_for(ALICE), (2,)), ALICE)
    with JudgePool(warm=1) as pool:
        stopped = judge_answers(slow, {}, 3.0, pool=pool)
        assert pool.started == 3  # the first, and one after each of the two checks
        after = judge_answers(*good, pool=pool)
        assert pool.started == 3  # the fresh judge stays warm
    for check in ("control", "rate"):
        assert status(stopped, check) == "failed"
        assert next(r["message"] for r in stopped if r["check"] == check) == \
            "could not be judged within 3 s; simplify the answer"
    assert stopped == judge_answers(slow, {}, 3.0)
    assert after == judge_answers(*good)


def test_a_judge_ended_while_idle_is_replaced():
    request = (answers_for(ALICE, right_for(ALICE), (2,)), ALICE)
    with JudgePool(warm=1) as pool:
        (idle,) = pool._idle
        idle.kill()
        idle.wait()
        assert judge_answers(*request, pool=pool) == judge_answers(*request)
        assert pool.started == 2


def test_a_judge_retires_after_its_requests_and_the_pool_ends_every_judge():
    request = (answers_for(ALICE, right_for(ALICE), (2,)), ALICE)
    with JudgePool(requests=2) as pool:
        for _ in range(3):
            judge_answers(*request, pool=pool)
        assert pool.started == 2
        living = list(pool._idle)
        assert len(living) == 1
    assert all(p.poll() is not None for p in living)
    with pytest.raises(RuntimeError, match="closed"):
        pool.acquire()


#: A judge that claims full points for Problem 2's rho, then ends another request.
FORGER = r"""
import json, sys
sys.stdin.readline()
print(json.dumps({"result": {"problem": 2, "check": "rho", "answer": "rho", "points": 2,
                             "awarded": 2.0, "status": "passed", "message": "forged",
                             "hidden": False}}), flush=True)
print(json.dumps({"done": -1}), flush=True)
sys.stdin.readline()
"""


def test_a_judge_that_answers_out_of_turn_is_not_trusted(monkeypatch):
    """Lines that end another request than the one sent are refused with a message,
    and that judge is ended: nothing it said is kept."""
    import subprocess

    started: list[subprocess.Popen] = []

    def forger(*, serve: bool) -> subprocess.Popen:
        process = subprocess.Popen([sys.executable, "-c", FORGER], stdin=subprocess.PIPE,
                                   stdout=subprocess.PIPE)
        started.append(process)
        return process

    monkeypatch.setattr(judge, "_start", forger)
    with JudgePool() as pool:
        with pytest.raises(RuntimeError, match="out of turn"):
            judge_answers(answers_for(ALICE, right_for(ALICE), (2,)), ALICE, pool=pool)
        assert pool._idle == []
    assert started and all(p.poll() is not None for p in started)


def test_a_judge_runs_under_its_memory_limit():
    """The limit is the judge's own first act (no preexec_fn in a threaded grader)."""
    from adaptive_audit.grading.judge import JUDGE_MEMORY_MB, _start, _stop

    process = _start(serve=True)
    try:
        deadline = time.monotonic() + 30
        limits = ""
        while time.monotonic() < deadline:
            limits = Path(f"/proc/{process.pid}/limits").read_text()
            line = next(row for row in limits.splitlines() if row.startswith("Max address space"))
            if line.split()[3] != "unlimited":
                break
            time.sleep(0.05)
        assert int(line.split()[3]) == JUDGE_MEMORY_MB * 1024 * 1024, line
    finally:
        _stop(process)
