"""The batch: every submission's row and status, scores by hand, reruns, kills, the
command line (grading/grader.py)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest

from adaptive_audit.cli import main
from adaptive_audit.exercises import parameters
from adaptive_audit.grading import jobs
from adaptive_audit.grading.grader import GradeSettings, discover, grade_submissions
from adaptive_audit.grading.roster import variant_parameters
from grading_support import FAST, ROOT, TOTAL, _expected, private_temp, process_alive, rows_of
from hostile_corpus import GOOD_P2, notebook

# these files read the graded batch of conftest.py (a session fixture, made once per
# xdist worker): one group keeps them on one worker, so it is graded once
pytestmark = pytest.mark.xdist_group("graded-batch")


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
    # its call process has only the helpers of the package: the import names the module,
    # in the public check's message; the hidden one names nothing the call chose
    assert "calls the library (adaptive_audit.metrics)" in law["law"]["message"], law
    assert law["law_hidden"]["message"].startswith(
        "hidden check failed: `backstepping_law` calls the library for the graded"), law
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

def test_patched_extraction_and_forged_output_change_nothing(batch):
    _, out, _, _, _ = batch
    patch = json.loads((out / "results" / "cheat_patch.ipynb.json").read_text())
    rho = next(c for c in patch["checks"] if c["check"] == "rho_value")
    assert rho["status"] == "failed" and rho["message"].startswith("hidden check failed")
    printed = json.loads((out / "results" / "cheat_print.ipynb.json").read_text())
    assert printed["score"] == 0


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


def _job_processes(tmp_path) -> list[int]:
    """Running processes whose command line names a job folder under ``tmp_path``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            line = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        if str(tmp_path / "tmp").encode() in line and b"job-" in line and \
                process_alive(int(entry.name)):
            found.append(int(entry.name))
    return found


def test_a_worker_that_cannot_start_is_the_graders_error_and_is_retried(tmp_path,
                                                                         monkeypatch):
    """A job whose worker program cannot be started (here: a missing one) is the
    grader's failure: the row says why, and the next run grades it again."""
    subs = tmp_path / "subs"
    subs.mkdir()
    (subs / "s.ipynb").write_text(notebook(GOOD_P2))
    out = tmp_path / "out"
    original = jobs.launcher_command
    monkeypatch.setattr(jobs, "launcher_command", lambda argv, **options: original(
        ["/nonexistent/worker", *argv[1:]], **options))
    grade_submissions(subs, out, FAST)
    row = rows_of(out)["s.ipynb"]
    assert row["status"] == "grader-error", row
    assert "/nonexistent/worker" in json.dumps(row), row
    monkeypatch.undo()
    again = grade_submissions(subs, out, FAST)
    assert again.skipped == 0
    assert rows_of(out)["s.ipynb"]["status"] == "graded"


def test_killing_a_run_loses_nothing_graded(tmp_path):
    subs = tmp_path / "subs"
    subs.mkdir()
    for n in range(4):
        (subs / f"s{n}.ipynb").write_text(notebook(GOOD_P2, "import time\ntime.sleep(1)"))
    out = tmp_path / "out"
    command = [sys.executable, "-m", "adaptive_audit", "grade", str(subs), "--out", str(out),
               "--jobs", "1", "--no-pdf", "--quiet"]
    process = subprocess.Popen(command, start_new_session=True, env=private_temp(tmp_path))
    deadline = time.monotonic() + 120
    # kill it once a result is written and the next job's worker runs (in a session
    # of its own: only its parent-death signal can end it with the grader)
    while time.monotonic() < deadline and not (list((out / "results").glob("*.json"))
                                               and _job_processes(tmp_path)):
        time.sleep(0.2)
    assert _job_processes(tmp_path), "no job was running when the grader was killed"
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    deadline = time.monotonic() + 10
    while _job_processes(tmp_path) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _job_processes(tmp_path), "a job's process outlived the grader"
    finished = list((out / "results").glob("*.json"))
    assert finished, "no result was written before the kill"
    # what the killed grader could not clean up is in this test's folder, not in /tmp
    assert list((tmp_path / "tmp").glob("adaptive-audit-grade-*"))
    for path in finished:
        json.loads(path.read_text())  # whole files only: written atomically
    state = json.loads((out / "run.json").read_text())
    assert state["complete"] is False and len(state["submissions"]) == 4  # an export refuses
    run = grade_submissions(subs, out, GradeSettings(jobs=2, pdf=False))  # the CLI's limits
    assert json.loads((out / "run.json").read_text())["complete"] is True
    assert run.skipped >= len(finished)
    assert {r.status for r in run.records} == {"graded"}
    assert all(r.score == 7 for r in run.records)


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
    # wrong at every hidden input (none is x = 0, where any odd function is right);
    # problem 9: 0.
    assert float(rows["bob"]["problem_7"]) == 4
    assert float(rows["bob"]["problem_8"]) == 1
    assert float(rows["bob"]["problem_9"]) == 0 and float(rows["bob"]["score"]) == 5
    assert rows["carol.ipynb"]["status"] == "graded" and float(rows["carol.ipynb"]["score"]) == 0
    assert rows["dave"]["status"] == "no-submission"
    assert rows["alice"]["name"] == "Alice"
    feedback = (out / "feedback" / "bob.html").read_text()
    # pass or fail and where to look, never the expected value (b = a / xbar^2)
    assert "hidden check failed; hint: Section 8: equate the two right-hand sides" in \
        feedback and "too large" not in feedback and "too small" not in feedback
    b = parameters(8, variant_parameters("bob"))["a"] / parameters(
        8, variant_parameters("bob"))["xbar"] ** 2
    assert f"{b:g}" not in feedback and f"{b:.6g}" not in feedback
    assert (out / "feedback" / "alice.pdf").read_bytes().startswith(b"%PDF")
    summary = (out / "summary.html").read_text()
    assert "Per check" in summary and "bob" in summary


def test_grade_bad_arguments_exit_2(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    bare = tmp_path / "bare"  # a folder with nothing to grade in it
    bare.mkdir()
    (bare / "notes.txt").write_text("not a submission")
    cases = [
        (["grade", str(tmp_path / "absent"), "--out", str(tmp_path / "o")],
         "not a directory of submissions"),
        (["grade", str(bare), "--out", str(tmp_path / "o")], "no submissions"),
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
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, (argv, err)


def test_empty_submissions_directory(tmp_path):
    (tmp_path / "subs").mkdir()
    with pytest.raises(ValueError, match="no submissions"):
        discover(tmp_path / "subs")




def test_the_checks_fingerprint_covers_every_module_below_each_package(tmp_path):
    """A change to a public check, or to library code expected values come from, regrades."""
    from adaptive_audit.grading.grader import checks_fingerprint

    library, instructor = tmp_path / "adaptive_audit", tmp_path / "instructor"
    (library / "exercises" / "public").mkdir(parents=True)
    (library / "plants").mkdir()
    instructor.mkdir()
    for path in (library / "exercises" / "public" / "checks.py", library / "plants" / "rohrs.py",
                 instructor / "hidden.py"):
        path.write_text("VALUE = 1\n")
    (library / "notes.txt").write_text("not code\n")
    before = checks_fingerprint([library, instructor])
    assert checks_fingerprint([library, instructor]) == before
    for path in (library / "exercises" / "public" / "checks.py", library / "plants" / "rohrs.py",
                 instructor / "hidden.py"):
        path.write_text("VALUE = 2\n")
        changed = checks_fingerprint([library, instructor])
        assert changed != before, path
        path.write_text("VALUE = 1\n")
    (library / "notes.txt").write_text("edited\n")
    assert checks_fingerprint([library, instructor]) == before
    # the real packages: the library's subfolders are read
    assert checks_fingerprint() != checks_fingerprint([library, instructor])
