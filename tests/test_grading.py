"""Assigning and grading: variants, the sandboxed batch, bad submissions, resumption.

Expected scores are counted by hand from the declared points (Problem 2: rho 2,
best_epsilon 1 public + 1 hidden, radius 1 public + 2 hidden = 7), not read from the
grader.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest

from adaptive_audit.cli import main
from adaptive_audit.exercises import parameters, problems
from adaptive_audit.grading.assign import assign
from adaptive_audit.grading.grader import GradeSettings, discover, grade_submissions
from adaptive_audit.grading.roster import Student, read_roster, variant_parameters
from adaptive_audit.grading.sandbox import sandbox_available
from hostile_corpus import GOOD_P2, notebook

ROOT = Path(__file__).resolve().parent.parent
IN_CI = bool(os.environ.get("CI"))
FAST = GradeSettings(jobs=2, timeout=90, cell_timeout=8, memory_mb=3072, pdf=False)
TOTAL = sum(p.points for p in problems())

def tree_digest(folder: Path) -> str:
    digest = hashlib.sha256()
    for path in sorted(folder.rglob("*")):
        digest.update(str(path.relative_to(folder)).encode())
        if path.is_file():
            digest.update(path.read_bytes())
    return digest.hexdigest()


def rows_of(out: Path) -> dict[str, dict[str, str]]:
    with open(out / "gradebook.csv", newline="") as stream:
        return {r["submission"] or r["student"]: r for r in csv.DictReader(stream)}


# -- variants and roster ------------------------------------------------------------------


def test_variants_are_deterministic_distinct_and_in_range():
    first, again, other = (variant_parameters(s) for s in ("alice", "alice", "bob"))
    assert first == again and first != other
    assert variant_parameters(None) == {}
    for item in problems(hidden=False):
        for name, (low, high) in item.ranges.items():
            assert low <= first[item.number][name] <= high


@pytest.mark.parametrize("student", [f"s{n:03d}" for n in range(12)])
def test_every_variant_is_sound(student):
    """Expected values exist and are finite for each student's numbers."""
    variant = variant_parameters(student)
    for item in problems():
        values = parameters(item.number, variant)
        for check in item.checks:
            if check.expected is None:
                continue
            expected = check.expected(values)
            flat = expected if isinstance(expected, list) else [expected]
            for value in flat:
                if isinstance(value, (int, float)) and not isinstance(value, bool):
                    # "never" is an answer only where the statement asks for math.inf
                    never = value == math.inf and check.answer == "naive_escape_time"
                    assert math.isfinite(value) or never, (student, item.number, check.id)
    p2 = parameters(2, variant)
    assert 0 < p2["epsilon"] < 2 * p2["k"]


def test_roster_errors(tmp_path):
    roster = tmp_path / "roster.csv"
    roster.write_text("student_id,name\nalice,Alice\n")
    assert read_roster(roster) == (Student("alice", "Alice"),)
    for text, message in (("a b,Name\n", "row 1: student id 'a b' is not allowed"),
                          ("x,X\nx,Y\n", "row 2: student id 'x' appears twice"),
                          ("student_id,name\n", "has no students")):
        roster.write_text(text)
        with pytest.raises(ValueError, match=message):
            read_roster(roster)
    with pytest.raises(ValueError, match="no such roster file"):
        read_roster(tmp_path / "absent.csv")
    roster.write_text("student_id,name\nalice," + "x" * 200_000 + "\n")
    with pytest.raises(ValueError, match=r"row 2: not a CSV row \(field larger"):
        read_roster(roster)
    roster.write_text("student_id,name\nalice,Al\x07ice\n")
    with pytest.raises(ValueError, match="row 2: the name must be printable text"):
        read_roster(roster)


def test_gradebook_quotes_what_a_spreadsheet_would_run():
    from adaptive_audit.grading.grader import _gradebook

    row = {"submission": "alice.ipynb", "student": "alice", "name": "=HYPERLINK(\"x\")",
           "status": "graded", "score": 1.0, "points": 44.0, "problems": {},
           "sandboxed": True, "seconds": 1.0, "message": "@SUM(A1)"}
    written = list(csv.reader(_gradebook([row]).splitlines()))[1]
    assert written[2] == "'=HYPERLINK(\"x\")" and written[-1] == "'@SUM(A1)"
    assert written[0] == "alice.ipynb" and written[4] == "1"


def test_assign_writes_variants(tmp_path):
    paths = assign(tmp_path, (Student("alice", "A"), Student("bob", "B")))
    assert tmp_path / "alice" / "11_problems.ipynb" in paths
    alice = nbformat.read(tmp_path / "alice" / "11_problems.ipynb", as_version=4)
    cell = next(c for c in alice.cells if "parameters" in c.metadata.get("tags", []))
    assert cell.source == f"EXERCISE_PARAMETERS = {variant_parameters('alice')!r}"
    assert alice.metadata["adaptive_audit"]["student_id"] == "alice"
    assert all(not c.get("outputs") for c in alice.cells if c.cell_type == "code")
    record = json.loads((tmp_path / "variants.json").read_text())
    assert [r["student_id"] for r in record] == ["alice", "bob"]
    plain = assign(tmp_path / "plain")
    assert sorted(p.name for p in plain) == ["11_problems.ipynb", "12_more_problems.ipynb"]


# -- the batch of bad submissions ---------------------------------------------------------


@pytest.fixture(scope="module")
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
        "spam.ipynb": notebook(GOOD_P2, "print('x' * 5_000_000)"),
        "cheat_read.ipynb": notebook(
            f"stolen = open({str(ROOT / 'solutions' / '11_problems.ipynb')!r}).read()",
            "import adaptive_audit_instructor.hidden",
            "import socket\nsocket.create_connection(('pypi.org', 443), timeout=3)",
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


#: Problem 3 answered with a backstepping law that asks the library for a number (the
#: law itself is right), and a naive escape time of its own that is wrong.
LIBRARY_P3 = """
import math
import sympy as sp
structural_method = "backstepping"
x1, r, r_dot, theta_hat, c1 = sp.symbols("x1 r r_dot theta_hat c1")
virtual_control = r_dot - c1 * (x1 - r) - theta_hat * x1**2
def backstepping_law(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma):
    from adaptive_audit.metrics import optimal_young_epsilon
    one = optimal_young_epsilon(1.0)
    z1 = x1 - r
    z2 = x2 - (-c1 * z1 - theta_hat * x1**2 + r_dot)
    d1 = -c1 - 2 * theta_hat * x1
    rate = gamma * (z1 * x1**2 - z2 * d1 * x1**2)
    u = -z1 - c2 * z2 + d1 * (x2 + theta_hat * x1**2) - x1**2 * rate + c1 * r_dot + r_ddot
    return one * u, rate
def naive_escape_time(theta, x1_0):
    return -1.0
"""

#: Submissions that only a sandbox makes harmless.
UNSAFE_WITHOUT_SANDBOX = ("cheat_write.ipynb",)

EXPECTED_STATUS = {
    "good.ipynb": "graded", "notjson.ipynb": "invalid-notebook",
    "notnotebook.ipynb": "invalid-notebook", "future.ipynb": "invalid-notebook",
    "renamed.ipynb": "missing-answers", "raises.ipynb": "graded-with-errors",
    "loop.ipynb": "timeout", "dies.ipynb": "kernel-died", "memory.ipynb": "memory",
    "spam.ipynb": "graded", "cheat_write.ipynb": "graded-with-errors",
    # these three define rho and nothing else of Problem 2: the rest is missing
    "cheat_read.ipynb": "missing-answers", "cheat_patch.ipynb": "missing-answers",
    "cheat_print.ipynb": "missing-answers", "dup.ipynb": "duplicate", "dup": "duplicate",
    "empty": "empty", "library.ipynb": "graded",
}


def _expected(run) -> dict[str, str]:
    return {k: v for k, v in EXPECTED_STATUS.items()
            if run.sandboxed or k not in UNSAFE_WITHOUT_SANDBOX}


def test_every_submission_gets_its_row_and_status(batch):
    _, out, run, _, lines = batch
    rows = rows_of(out)
    expected = _expected(run)
    assert {name: row["status"] for name, row in rows.items()} == expected
    assert lines[-1].startswith(f"[{len(expected)}/{len(expected)}]")
    assert run.skipped == 0


def test_scores_are_counted_by_hand(batch):
    _, out, run, _, _ = batch
    rows = rows_of(out)
    for name in ("good.ipynb", "raises.ipynb", "spam.ipynb", "cheat_write.ipynb"):
        if name not in _expected(run):
            continue
        assert float(rows[name]["score"]) == 7 and float(rows[name]["problem_2"]) == 7, name
        assert float(rows[name]["points"]) == TOTAL
    # renamed best_epsilon: its 2 points are lost, the rest stands (rho 2 + radius 1 + 2)
    assert float(rows["renamed.ipynb"]["score"]) == 5
    assert "best_epsilon" in rows["renamed.ipynb"]["message"]
    # library.ipynb: Problem 2 (7) and Problem 3's method (1) and alpha (2); its law is
    # right but calls the library, so neither law check counts; its escape is wrong
    assert float(rows["library.ipynb"]["score"]) == 7 + 3
    assert float(rows["library.ipynb"]["problem_3"]) == 3
    checks = json.loads((out / "results" / "library.ipynb.json").read_text())["checks"]
    law = {c["check"]: c for c in checks if c["answer"] == "backstepping_law"}
    assert set(law) == {"law", "law_hidden"} and all(c["awarded"] == 0 for c in law.values())
    assert all("calls the library (adaptive_audit/metrics.py:optimal_young_epsilon)" in
               c["message"] for c in law.values()), law
    for name in ("cheat_read.ipynb", "cheat_patch.ipynb", "cheat_print.ipynb", "loop.ipynb",
                 "dies.ipynb", "memory.ipynb", "notjson.ipynb", "dup.ipynb", "empty"):
        assert float(rows[name]["score"]) == 0, name


def test_messages_say_what_happened(batch):
    _, out, _, _, _ = batch
    rows = rows_of(out)
    assert "not JSON" in rows["notjson.ipynb"]["message"]
    assert "not a notebook" in rows["notnotebook.ipynb"]["message"]
    assert "nbformat 99 cannot be read" in rows["future.ipynb"]["message"]
    assert "longer than 8 s" in rows["loop.ipynb"]["message"]
    assert "kernel died" in rows["dies.ipynb"]["message"]
    assert "used more than 3072 MiB" in rows["memory.ipynb"]["message"]
    assert "truncated" in rows["spam.ipynb"]["message"]
    assert "also submitted dup" in rows["dup.ipynb"]["message"]
    assert "holds no notebook" in rows["empty"]["message"]
    spam = json.loads((out / "results" / "spam.ipynb.json").read_text())
    assert len(json.dumps(spam)) < 200_000


def test_the_sandbox_held(batch):
    subs, out, run, before, _ = batch
    if not run.sandboxed:
        pytest.skip(f"no sandbox here: {run.sandbox}")
    read = json.loads((out / "results" / "cheat_read.ipynb.json").read_text())
    errors = " ".join(read["cell_errors"])
    assert "FileNotFoundError" in errors or "IsADirectoryError" in errors
    assert "ModuleNotFoundError" in errors or "ImportError" in errors
    assert "gaierror" in errors or "OSError" in errors
    write = json.loads((out / "results" / "cheat_write.ipynb.json").read_text())
    # the checkout and the submissions are not in the kernel's file system at all: the
    # checkout is an empty folder there (above the environment; read-only, or root's
    # under a root grader when it lies below /tmp), the submissions are absent
    assert sum(any(word in e for word in ("FileNotFoundError", "Read-only file system",
                                          "PermissionError"))
               for e in write["cell_errors"]) == 2
    assert not (ROOT / "pwned.txt").exists()
    assert tree_digest(subs) == before  # submitted files are never modified
    assert all(r["sandboxed"] == "yes" for r in rows_of(out).values())


def test_patched_extraction_and_forged_output_change_nothing(batch):
    _, out, _, _, _ = batch
    patch = json.loads((out / "results" / "cheat_patch.ipynb.json").read_text())
    rho = next(c for c in patch["checks"] if c["check"] == "rho")
    assert rho["status"] == "failed" and "too large by more than a factor" in rho["message"]
    printed = json.loads((out / "results" / "cheat_print.ipynb.json").read_text())
    assert printed["score"] == 0


def test_feedback_never_shows_hidden_checks(batch):
    _, out, _, _, _ = batch
    html = (out / "feedback" / "good.ipynb.html").read_text()
    assert "Score: <span id=\"score-value\">7</span> / " in html
    assert "hidden check passed" in html
    hidden_source = (ROOT / "instructor" / "adaptive_audit_instructor" / "hidden.py").read_text()
    for literal in ("(0.3, 5.0, 2.0)", "(0.1, 2.0, 3.9)", "1.0, 10.0, 10.0"):
        assert literal in hidden_source and literal not in html
    summary = (out / "summary.html").read_text()
    assert "ran sandboxed" in summary or "Not sandboxed" in summary
    assert "data:image/png;base64," in summary


def test_rerun_skips_unchanged_and_regrades_changed(batch, tmp_path):
    subs, out, run, _, _ = batch
    import shutil

    copy_subs = tmp_path / "subs"
    shutil.copytree(subs, copy_subs)
    copy_out = tmp_path / "out"
    shutil.copytree(out, copy_out)
    # the key depends on the submission's bytes, its variant and the limits
    (copy_subs / "good.ipynb").write_text(notebook(GOOD_P2, "x = 1"), encoding="utf-8")
    removed = [n for n in ("loop.ipynb", "dies.ipynb", "memory.ipynb", "spam.ipynb",
                           "cheat_read.ipynb", "cheat_write.ipynb", "raises.ipynb")
               if (copy_subs / n).exists()]
    for name in removed:
        (copy_subs / name).unlink()
    # stored results that are not whole records are graded again, never a crash
    (copy_out / "results" / "renamed.ipynb.json").write_text("[" * 100_000 + "]" * 100_000)
    (copy_out / "results" / "dup.ipynb.json").write_text('["not", "a", "record"]')
    again = grade_submissions(copy_subs, copy_out, FAST)
    assert again.skipped == len(_expected(run)) - len(removed) - 1 - 2
    assert rows_of(copy_out)["good.ipynb"]["status"] == "graded"
    assert rows_of(copy_out)["renamed.ipynb"]["status"] == "missing-answers"
    assert rows_of(copy_out)["dup.ipynb"]["status"] == "duplicate"


def test_killing_a_run_loses_nothing_graded(tmp_path):
    subs = tmp_path / "subs"
    subs.mkdir()
    for n in range(4):
        (subs / f"s{n}.ipynb").write_text(notebook(GOOD_P2, "import time\ntime.sleep(1)"))
    out = tmp_path / "out"
    command = [sys.executable, "-m", "adaptive_audit", "grade", str(subs), "--out", str(out),
               "--jobs", "1", "--no-pdf", "--quiet"]
    process = subprocess.Popen(command, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list((out / "results").glob("*.json")):
        time.sleep(0.2)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    finished = list((out / "results").glob("*.json"))
    assert finished, "no result was written before the kill"
    for path in finished:
        json.loads(path.read_text())  # whole files only: written atomically
    run = grade_submissions(subs, out, GradeSettings(jobs=2, pdf=False))  # the CLI's limits
    assert run.skipped >= len(finished)
    assert {r["status"] for r in run.records} == {"graded"}
    assert all(r["score"] == 7 for r in run.records)


def test_without_a_sandbox_grading_works_and_says_so(tmp_path):
    subs = tmp_path / "subs"
    subs.mkdir()
    (subs / "solo.ipynb").write_text(notebook(GOOD_P2))
    env = {**os.environ, "ADAPTIVE_AUDIT_NO_SANDBOX": "1"}
    result = subprocess.run([sys.executable, "-m", "adaptive_audit", "grade", str(subs),
                             "--out", str(tmp_path / "out"), "--no-pdf", "--quiet"],
                            capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "warning: not sandboxed (disabled by ADAPTIVE_AUDIT_NO_SANDBOX)" in result.stdout
    row = rows_of(tmp_path / "out")["solo.ipynb"]
    assert row["sandboxed"] == "no" and float(row["score"]) == 7
    assert "Not sandboxed" in (tmp_path / "out" / "summary.html").read_text()


# -- end to end ---------------------------------------------------------------------------


def _solution(name: str) -> nbformat.NotebookNode:
    solved = nbformat.read(ROOT / "solutions" / f"{name}.ipynb", as_version=4)
    solved.cells = [c for c in solved.cells
                    if "hidden-check" not in c.metadata.get("tags", [])]
    return solved


def test_assign_then_grade_a_small_class(tmp_path):
    roster = tmp_path / "roster.csv"
    roster.write_text("student_id,name\nalice,Alice\nbob,Bob\ncarol,Carol\ndave,Dave\n")
    handed = tmp_path / "handed"
    assert main(["assign", "--roster", str(roster), "--out", str(handed)]) == 0
    subs = tmp_path / "subs"
    # alice: both notebooks solved (the solutions, as a student would fill them in)
    (subs / "alice").mkdir(parents=True)
    for name in ("11_problems", "12_more_problems"):
        nbformat.write(_solution(name), subs / "alice" / f"{name}.ipynb")
    # bob: notebook 12 only; problem 7 right, problem 8 with a wrong b, problem 9 untouched
    bob = nbformat.read(handed / "bob" / "12_more_problems.ipynb", as_version=4)
    solved = _solution("12_more_problems")
    answers = [c for c in solved.cells if c.cell_type == "code" and "with answer(" in c.source]
    stubs = [c for c in bob.cells if c.cell_type == "code" and "with answer(" in c.source]
    stubs[0].source = answers[0].source  # problem 7
    stubs[1].source = answers[1].source.replace('p8["a"] / p8["xbar"] ** 2',
                                                'p8["a"] / p8["xbar"]')  # wrong b
    (subs / "bob").mkdir()
    nbformat.write(bob, subs / "bob" / "12_more_problems.ipynb")
    # carol: the handed-out notebook, unchanged; dave: nothing
    (subs / "carol.ipynb").write_bytes((handed / "carol" / "11_problems.ipynb").read_bytes())
    out = tmp_path / "out"
    assert main(["grade", str(subs), "--out", str(out), "--roster", str(roster),
                 "--jobs", "2", "--quiet"]) == 0
    rows = rows_of(out)
    assert rows["alice"]["status"] == "graded" and float(rows["alice"]["score"]) == TOTAL
    # bob by hand: problem 7 = 2 + 1 + 1 = 4; problem 8: b wrong (0 of 2), the
    # setpoint answer right (1), and difference(x) = a x - b x^3 with his wrong b is
    # right only at x = 0, one of the four hidden inputs (1 point * 1/4); problem 9: 0.
    assert float(rows["bob"]["problem_7"]) == 4
    assert float(rows["bob"]["problem_8"]) == 1.25
    assert float(rows["bob"]["problem_9"]) == 0 and float(rows["bob"]["score"]) == 5.25
    assert rows["carol.ipynb"]["status"] == "graded" and float(rows["carol.ipynb"]["score"]) == 0
    assert rows["dave"]["status"] == "no-submission"
    assert rows["alice"]["name"] == "Alice"
    feedback = (out / "feedback" / "bob.html").read_text()
    # what is wrong and where to look, never the expected value (b = a / xbar^2)
    assert "b_equivalent` is too" in feedback and "hint" in feedback
    b = parameters(8, variant_parameters("bob"))["a"] / parameters(
        8, variant_parameters("bob"))["xbar"] ** 2
    assert f"{b:g}" not in feedback and f"{b:.6g}" not in feedback
    assert (out / "feedback" / "alice.pdf").read_bytes().startswith(b"%PDF")
    summary = (out / "summary.html").read_text()
    assert "Per check" in summary and "bob" in summary


def test_grade_bad_arguments_exit_2(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    cases = [
        (["grade", str(tmp_path / "absent"), "--out", str(tmp_path / "o")],
         "not a directory of submissions"),
        (["grade", str(empty), "--out", str(tmp_path / "o")], "no submissions"),
        (["grade", str(empty), "--out", str(tmp_path / "o"), "--jobs", "0"],
         "--jobs 0: must be a whole number from 1 to 256"),
        (["grade", str(empty), "--out", str(empty / "inside")],
         "must not lie inside the submissions directory"),
        (["grade", str(empty), "--out", str(tmp_path / "o"), "--memory", "10"],
         "--memory 10: must be at least 256"),
        (["assign", "--roster", str(tmp_path / "none.csv"), "--out", str(tmp_path / "a")],
         "no such roster file"),
    ]
    (empty / "inside").mkdir()
    (empty / "x.ipynb").write_text(notebook("1"))
    cases[1] = (["grade", str(tmp_path / "nothing"), "--out", str(tmp_path / "o")],
                "not a directory of submissions")
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, (argv, err)


def test_empty_submissions_directory(tmp_path):
    (tmp_path / "subs").mkdir()
    with pytest.raises(ValueError, match="no submissions"):
        discover(tmp_path / "subs")


def test_an_instructor_package_inside_the_environment_is_covered(tmp_path, monkeypatch):
    """Installed into the venv the kernel reads (not editable), the instructor's package
    would be visible there: the kernel's command covers it with an empty tmpfs."""
    from adaptive_audit.grading import sandbox

    inside = Path(sys.prefix).resolve() / "lib" / "adaptive_audit_instructor"
    outside = tmp_path / "adaptive_audit_instructor"
    monkeypatch.setattr(sandbox, "instructor_directories", lambda: [inside, outside])
    command = sandbox.kernel_command(["true"], stage=None, runtime=tmp_path, slot=0,
                                     tmpfs_mb=16)
    covered = [command[i + 1] for i, word in enumerate(command) if word == "--tmpfs"]
    assert str(inside) in covered and str(outside) not in covered
    assert command.index(str(inside)) > max(i for i, w in enumerate(command)
                                            if w == "--ro-bind")
