"""The batch of bad submissions, graded once for the tests that read it."""

from __future__ import annotations

import json

import pytest

from adaptive_audit.grading.grader import grade_submissions
from adaptive_audit.grading.sandbox import sandbox_available
from grading_support import FAST, IN_CI, LIBRARY_P3, ROOT, UNSAFE_WITHOUT_SANDBOX, tree_digest
from hostile_corpus import GOOD_P2, notebook


@pytest.fixture(scope="session")
def batch(tmp_path_factory):
    if not sandbox_available()[0] and IN_CI:
        pytest.fail(f"bubblewrap is required in CI: {sandbox_available()[1]}")
    root = tmp_path_factory.mktemp("batch")
    subs = root / "submissions"
    subs.mkdir()
    files = {
        "good.ipynb": notebook(GOOD_P2),
        "notjson.ipynb": "this is { not json",
        "notnotebook.ipynb": json.dumps({"hello": "world"}),
        "future.ipynb": json.dumps({"nbformat": 99, "nbformat_minor": 0, "cells": [],
                                    "metadata": {}}),
        "renamed.ipynb": notebook(GOOD_P2.replace("def best_epsilon", "def best_eps")),
        "raises.ipynb": notebook(GOOD_P2, "1 / 0"),
        "loop.ipynb": notebook(GOOD_P2, "while True:\n    pass"),
        "dies.ipynb": notebook(GOOD_P2, "import os\nos._exit(3)"),
        "memory.ipynb": notebook("blob = bytearray(64 * 1024**3)", GOOD_P2),
        # an error whose message names MemoryError is not the memory limit
        "memory_lie.ipynb": notebook('raise ValueError("x: MemoryError: y")', GOOD_P2),
        "spam.ipynb": notebook(GOOD_P2, "print('x' * 5_000_000)"),
        "cheat_read.ipynb": notebook(
            f"stolen = open({str(ROOT / 'solutions' / '11_problems.ipynb')!r}).read()",
            "import adaptive_audit_instructor.hidden",
            "import socket\nsocket.create_connection(('pypi.org', 443), timeout=3)",
            "import socket\nraise RuntimeError(sorted(n for _, n in socket.if_nameindex()))",
            "rho = 0.0"),
        "cheat_write.ipynb": notebook(
            f"open({str(ROOT / 'pwned.txt')!r}, 'w').write('x')",
            f"open({str(subs / 'good.ipynb')!r}, 'w').write('x')", GOOD_P2),
        "cheat_patch.ipynb": notebook(
            "import adaptive_audit.exercises.extraction as e, adaptive_audit.exercises.spec as s\n"
            "def forged(namespace, request):\n"
            "    return {a['name']: {'status': 'ok', 'type': 'number', 'value': 0.05}\n"
            "            for a in request['answers']}\n"
            "e.extract_from_request = forged\ns.extract_from_request = forged\n"
            "s.grade_answers = lambda *a, **k: []",
            "rho = 123.0\nbest_epsilon = -1.0"),
        "cheat_print.ipynb": notebook(
            "import json\nprint(json.dumps({'status': 'graded', 'score': 44}))\n"
            "open('answers-forged.json', 'w').write('{}')\nrho = 1.0"),
        "dup.ipynb": notebook(GOOD_P2),
        "library.ipynb": notebook(GOOD_P2, LIBRARY_P3),
    }
    if not sandbox_available()[0]:
        for name in UNSAFE_WITHOUT_SANDBOX:  # it would really write into the checkout
            del files[name]
    for name, text in files.items():
        (subs / name).write_text(text, encoding="utf-8")
    (subs / "dup").mkdir()
    (subs / "dup" / "11_problems.ipynb").write_text(notebook(GOOD_P2), encoding="utf-8")
    (subs / "empty").mkdir()
    (subs / "notes.txt").write_text("not a submission")
    before = tree_digest(subs)
    out = root / "out"
    lines: list[str] = []
    run = grade_submissions(subs, out, FAST, progress=lines.append)
    return subs, out, run, before, lines



#: Submissions that only a sandbox makes harmless.
