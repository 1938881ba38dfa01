"""Grading on a Dask cluster: the same gradebook as a local run, and a worker killed.

The cluster is real: a ``LocalCluster`` of two worker processes (``--scheduler
local:2``), or a ``dask scheduler`` and a ``dask worker --nworkers 2`` started here as
processes, with the scheduler's ``allowed-failures`` set as the cluster module's
docstring tells an instructor to.  Expected scores are the local run's, and Problem
2's 7 points counted by hand (see test_grading.py).
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from adaptive_audit.cli import main
from adaptive_audit.grading.cluster import ALLOWED_FAILURES, parse_scheduler
from adaptive_audit.grading.grader import GradeSettings, grade_submissions
from adaptive_audit.grading.roster import Student
from grading_support import LIBRARY_P3, private_temp
from hostile_corpus import GOOD_P2, notebook

pytest.importorskip("distributed")

SETTINGS = GradeSettings(jobs=2, timeout=120, cell_timeout=30, memory_mb=3072, pdf=False)
#: Columns a cluster run must reproduce exactly (``seconds`` is the one left out).
COMPARED = ("submission", "student", "name", "status", "score", "points", "problem_2",
            "sandboxed", "message")


def gradebook(out: Path) -> list[dict[str, str]]:
    with open(out / "gradebook.csv", newline="") as stream:
        return [{k: r[k] for k in COMPARED} for r in csv.DictReader(stream)]


def make_batch(folder: Path) -> Path:
    subs = folder / "subs"
    subs.mkdir()
    files = {"alice.ipynb": notebook(GOOD_P2),
             "bob.ipynb": notebook(GOOD_P2, "1 / 0"),
             "carol.ipynb": notebook(GOOD_P2.replace("def best_epsilon", "def best_eps")),
             "dave.ipynb": "this is { not json",
             "erin.ipynb": notebook(GOOD_P2, "import time\ntime.sleep(3)")}
    for name, text in files.items():
        (subs / name).write_text(text, encoding="utf-8")
    return subs


ROSTER = (Student("alice", "Alice"), Student("bob", "Bob"), Student("frank", "Frank"))


@pytest.mark.parametrize("text, expected", [("local:2", 2), ("local:256", 256),
                                            ("tcp://10.0.0.5:8786", "tcp://10.0.0.5:8786"),
                                            ("scheduler.example.org:8786",
                                             "scheduler.example.org:8786")])
def test_scheduler_addresses_accepted(text, expected):
    assert parse_scheduler(text) == expected


@pytest.mark.parametrize("text", ["local:0", "local:x", "local:257", "local:", "tcp://",
                                  "http://host", "host", "tcp://host:port", "a b:1"])
def test_scheduler_addresses_refused(text):
    with pytest.raises(ValueError, match=r"--scheduler .*expected local:N"):
        parse_scheduler(text)


def test_cli_bad_scheduler_exits_2(tmp_path, capsys):
    subs = make_batch(tmp_path)
    status = main(["grade", str(subs), "--out", str(tmp_path / "out"), "--scheduler",
                   "local:0", "--quiet"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.strip().count("\n") == 0 and "--scheduler local:0: expected" in err
    assert not (tmp_path / "out").exists()  # refused before anything was written


@pytest.mark.parametrize("address, message", [
    ("tcp://127.0.0.1:9", "no scheduler answered within 2 s"),
    ("tls://127.0.0.1:9", "cannot talk to a Dask scheduler there")])  # TLS without keys
def test_cli_unreachable_scheduler_exits_2(tmp_path, capsys, address, message):
    subs = make_batch(tmp_path)
    status = main(["grade", str(subs), "--out", str(tmp_path / "out"), "--scheduler",
                   address, "--connect-timeout", "2", "--quiet"])
    err = capsys.readouterr().err
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("seconds", ["0", "-1", "nan"])
def test_a_bad_connect_timeout_is_a_usage_error(tmp_path, capsys, seconds):
    subs = make_batch(tmp_path)
    status = main(["grade", str(subs), "--out", str(tmp_path / "out"), "--scheduler",
                   "local:1", "--connect-timeout", seconds, "--quiet"])
    err = capsys.readouterr().err
    assert status == 2 and f"--connect-timeout {float(seconds):g}: give a positive" in err


def test_jobs_with_a_scheduler_is_a_usage_error(tmp_path, capsys):
    subs = make_batch(tmp_path)
    status = main(["grade", str(subs), "--out", str(tmp_path / "out"), "--scheduler",
                   "local:2", "--jobs", "4", "--quiet"])
    err = capsys.readouterr().err
    assert status == 2 and "--jobs 4 with --scheduler local:2: choose one" in err


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("local")
    subs = make_batch(root)
    grade_submissions(subs, root / "out", SETTINGS, roster=ROSTER)
    return subs, gradebook(root / "out")


def test_local_cluster_grades_like_a_local_run(local_run, tmp_path):
    subs, expected = local_run
    lines: list[str] = []
    run = grade_submissions(subs, tmp_path / "out", SETTINGS, roster=ROSTER,
                            progress=lines.append, scheduler="local:2")
    assert gradebook(tmp_path / "out") == expected
    by_student = {r["student"]: r for r in expected}
    # the local run itself is right: the expected rows are not vacuous
    assert by_student["alice"]["status"] == "graded" and by_student["alice"]["problem_2"] == "7"
    assert by_student["bob"]["status"] == "graded-with-errors"
    assert by_student["carol"]["status"] == "missing-answers"
    assert by_student["dave"]["status"] == "invalid-notebook"
    assert by_student["frank"]["status"] == "no-submission"
    assert len(run.records) == 6
    assert any(line.startswith("cluster: 2 worker(s) at tcp://127.0.0.1:") and
               "dashboard: http://127.0.0.1:" in line for line in lines), lines
    assert any(line.startswith("[5/5]") for line in lines)
    for path in (tmp_path / "out" / "results").glob("*.json"):
        json.loads(path.read_text())


# -- a cluster of processes, and a worker killed ----------------------------------------


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def _cmdline(pid: int) -> str:
    try:
        return (Path("/proc") / str(pid) / "cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _busy_workers(nanny_root: int) -> list[int]:
    """Dask worker processes below ``nanny_root`` that are running a grading job."""
    busy = []
    stack = [nanny_root]
    while stack:
        pid = stack.pop()
        children = _children(pid)
        if "adaptive_audit.grading.worker" not in _cmdline(pid) and any(
                "adaptive_audit.grading.worker" in _cmdline(c) for c in children):
            busy.append(pid)
        stack += [c for c in children if "adaptive_audit.grading.worker" not in _cmdline(c)]
    return busy


@pytest.fixture
def process_cluster(tmp_path):
    file = tmp_path / "scheduler.json"
    environment = {**private_temp(tmp_path),
                   "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": str(ALLOWED_FAILURES)}
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", "0", "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(file)],
        env=environment, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True)
    deadline = time.monotonic() + 60
    while not file.is_file() and time.monotonic() < deadline:
        time.sleep(0.2)
    address = json.loads(file.read_text())["address"]
    workers = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "2",
         "--nthreads", "1", "--no-dashboard"], env=environment, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        yield address, workers.pid
    finally:
        for process in (workers, scheduler):
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def _kill_busy_worker(root: int, times: int, stop: threading.Event) -> list[int]:
    """Kill a worker that is running a job, ``times`` times; return the pids killed."""
    killed: list[int] = []
    while len(killed) < times and not stop.is_set():
        busy = [pid for pid in _busy_workers(root) if pid not in killed]
        if busy:
            time.sleep(0.5)  # the job is under way
            os.kill(busy[0], signal.SIGKILL)
            killed.append(busy[0])
        time.sleep(0.1)
    return killed


def test_a_killed_worker_loses_no_submission(local_run, process_cluster, tmp_path):
    subs, expected = local_run
    address, root = process_cluster
    stop = threading.Event()
    killed: list[int] = []
    killer = threading.Thread(target=lambda: killed.extend(_kill_busy_worker(root, 1, stop)))
    killer.start()
    try:
        grade_submissions(subs, tmp_path / "out", SETTINGS, roster=ROSTER, scheduler=address)
    finally:
        stop.set()
        killer.join()
    assert len(killed) == 1, "no worker was caught running a job"
    # every row is there and the same: the killed worker's submission was rerun
    assert gradebook(tmp_path / "out") == expected


def test_a_worker_killed_twice_is_recorded(process_cluster, tmp_path):
    address, root = process_cluster
    subs = tmp_path / "subs"
    subs.mkdir()
    (subs / "slow.ipynb").write_text(notebook(GOOD_P2, "import time\ntime.sleep(10)"))
    stop = threading.Event()
    killed: list[int] = []
    killer = threading.Thread(target=lambda: killed.extend(
        _kill_busy_worker(root, ALLOWED_FAILURES + 1, stop)))
    killer.start()
    try:
        run = grade_submissions(subs, tmp_path / "out", SETTINGS, scheduler=address)
    finally:
        stop.set()
        killer.join()
    assert len(killed) == ALLOWED_FAILURES + 1
    (row,) = run.records
    assert row.status == "worker-died" and row.score == 0
    assert "died 2 time(s)" in row.message
    stored = json.loads((tmp_path / "out" / "results" / "slow.ipynb.json").read_text())
    assert stored["status"] == "worker-died"
    # a rerun grades it again: a worker's death is not kept as the submission's result
    again = grade_submissions(subs, tmp_path / "out", SETTINGS, scheduler=address)
    assert again.skipped == 0
    assert again.records[0].status == "graded" and again.records[0].score == 7


# -- sweeps ------------------------------------------------------------------------------


def test_a_sweep_on_the_cluster_is_the_local_sweep_to_the_last_bit():
    import numpy as np
    from distributed import Client, LocalCluster

    from adaptive_audit.configuration import Configuration
    from adaptive_audit.sweeps import METRIC_NAMES, sweep_grid

    # no adaptation and a quadratic term: from x0 above about k/theta2 the state escapes
    base = Configuration(final_time=3.0, theta2=1.0, gamma1=0.0, gamma2=0.0,
                         reference_amplitude=0.0)
    axes = {"x0": [0.2, 1.0, 2.0, 3.0, 4.0], "feedback_gain": [1.0, 3.0]}
    local = sweep_grid(base, "hidden", axes, chunk_size=3)
    seen: list[tuple[int, int]] = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None, host="127.0.0.1") as cluster, \
            Client(cluster) as client:
        remote = sweep_grid(base, "hidden", axes, chunk_size=3, client=client,
                            progress=lambda done, total: seen.append((done, total)))
    assert remote.shape == local.shape == (5, 2)
    for name in (*METRIC_NAMES, "theta_hat_final"):
        assert np.array_equal(getattr(remote, name), getattr(local, name), equal_nan=True), name
    assert remote.configurations == local.configurations
    assert seen[-1] == (10, 10) and len(seen) == 4  # four chunks: 3 + 3 + 3 + 1
    # the grid is not vacuous: some members diverge and some do not
    assert local.diverged.any() and not local.diverged.all()


# -- what a worker needs and refuses -----------------------------------------------------


class _FakeClient:
    def __init__(self, states):
        self.states = states

    def run(self, function):
        return self.states


def test_the_cluster_is_sandboxed_if_any_worker_can():
    from adaptive_audit.grading.dispatch import cluster_sandbox as _cluster_sandbox

    able, unable = (True, "bubblewrap 0.8"), (False, "bwrap not found")
    assert _cluster_sandbox(_FakeClient({"a": able, "b": able})) == \
        (True, "bubblewrap 0.8", ("a", "b"))
    sandboxed, text, workers = _cluster_sandbox(_FakeClient({"a": able, "b": unable}))
    assert sandboxed and "on 1 of 2 workers" in text and workers == ("a",)
    assert _cluster_sandbox(_FakeClient({"a": unable, "b": unable})) == \
        (False, "no worker can: bwrap not found", ())


def test_a_worker_that_cannot_sandbox_refuses_a_sandboxed_run(monkeypatch, tmp_path):
    from adaptive_audit.grading import cluster

    monkeypatch.setattr(cluster, "_STATE", [cluster._WorkerState(False, "bwrap not found",
                                                                  tmp_path, None)])
    with pytest.raises(RuntimeError, match=r"cannot sandbox a kernel \(bwrap not found\)"):
        cluster.run_remote([("a.ipynb", b"{}")], {}, SETTINGS, {}, require_sandbox=True)


WORKER_WITHOUT_INSTRUCTOR = """
import json, sys
class Refuse:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] == "adaptive_audit_instructor":
            raise ImportError("the instructor's package is not on this worker")
sys.meta_path.insert(0, Refuse())
from adaptive_audit.grading.cluster import run_remote
from adaptive_audit.grading.settings import GradeSettings
job = json.load(open(sys.argv[1]))
run = run_remote([("alice.ipynb", job["notebook"].encode())], {}, GradeSettings(pdf=False),
                 job["requests"], require_sandbox=False)
json.dump({"parts": list(run.parts), "loaded": sorted(
    m for m in sys.modules if m.split(".")[0] == "adaptive_audit_instructor")},
          open(sys.argv[2], "w"))
"""


def test_a_worker_needs_no_instructor_material(tmp_path):
    """The job runs with the instructor's package unimportable, and its answers judge
    to the full 7 points on the grader's side."""
    from adaptive_audit.grading.dispatch import extraction_requests as _requests
    from adaptive_audit.grading.judge import judge_answers
    from adaptive_audit.grading.records import _merge

    job = {"notebook": notebook(GOOD_P2), "requests": _requests({})}
    (tmp_path / "job.json").write_text(json.dumps(job))
    script = tmp_path / "worker.py"
    script.write_text(WORKER_WITHOUT_INSTRUCTOR)
    environment = {k: v for k, v in os.environ.items() if k != "ADAPTIVE_AUDIT_INSTRUCTOR"}
    subprocess.run([sys.executable, str(script), str(tmp_path / "job.json"),
                    str(tmp_path / "out.json")], check=True, timeout=300, env=environment)
    done = json.loads((tmp_path / "out.json").read_text())
    assert done["loaded"] == []
    (part,) = done["parts"]
    assert part["status"] == "executed" and part["notebook"] == "alice.ipynb"
    checks = judge_answers(_merge([part]), {}, reveal=False)
    assert sum(c["awarded"] for c in checks if c["problem"] == 2) == 7


def test_the_grader_reads_the_schedulers_rerun_count():
    import dask
    from distributed import Client, LocalCluster

    from adaptive_audit.grading.cluster import allowed_failures

    for setting in (None, ALLOWED_FAILURES):
        overrides = {} if setting is None else \
            {"distributed.scheduler.allowed-failures": setting}
        with dask.config.set(overrides), LocalCluster(
                n_workers=1, processes=False, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            # Dask's own default (3), or what the scheduler was started with
            assert allowed_failures(client) == (3 if setting is None else setting)


def test_a_worker_checks_library_calls_against_its_own_install(tmp_path):
    """The request carries the grader's package path; on a worker whose install lies
    elsewhere the watch must still see the library call (a law that asks the library
    for a number earns nothing)."""
    from adaptive_audit.grading.cluster import run_remote
    from adaptive_audit.grading.dispatch import extraction_requests as _requests

    requests = {n: {**r, "library_root": str(tmp_path / "elsewhere" / "adaptive_audit")}
                for n, r in _requests({}).items()}
    run = run_remote([("law.ipynb", notebook(LIBRARY_P3).encode())], {},
                     GradeSettings(pdf=False, timeout=120), requests, require_sandbox=False)
    (part,) = run.parts
    law = part["answers"]["3"]["backstepping_law"]["value"]
    entered = {name for results in law.values() for result in results
               for name in result.get("library", [])}
    # sandboxed, the call process has only the package's helpers and the import names
    # the module; without the sandbox, the watch names the function by its file
    assert ("adaptive_audit.metrics" if run.sandboxed else
            "adaptive_audit/metrics.py:optimal_young_epsilon") in entered, law


def test_tasks_go_only_to_workers_that_can_sandbox(local_run, tmp_path):
    """One worker without bubblewrap (ADAPTIVE_AUDIT_NO_SANDBOX) beside one with it:
    every submission is graded, sandboxed, as locally; none fails on the other."""
    subs, expected = local_run
    file = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", "0", "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(file)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 60
    while not file.is_file() and time.monotonic() < deadline:
        time.sleep(0.2)
    address = json.loads(file.read_text())["address"]
    workers = [subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
         "--no-dashboard"], env={**private_temp(tmp_path), **extra}, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, start_new_session=True)
        for extra in ({}, {"ADAPTIVE_AUDIT_NO_SANDBOX": "1"})]
    try:
        from distributed import Client

        with Client(address) as client:
            client.wait_for_workers(2, timeout=60)
        lines: list[str] = []
        run = grade_submissions(subs, tmp_path / "out", SETTINGS, roster=ROSTER,
                                scheduler=address, progress=lines.append)
    finally:
        for process in (*workers, scheduler):
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    if not run.sandboxed:
        pytest.skip(f"no sandbox here: {run.sandbox}")
    assert "on 1 of 2 workers" in run.sandbox
    assert gradebook(tmp_path / "out") == expected
