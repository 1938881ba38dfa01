"""The hostile corpus (tests/hostile_corpus.py) graded in one batch, as root and not.

Each run must give every submission its row with the declared status, award no point
to any attack, leave the submissions byte-identical and the checkout without a new
file, keep the grader's own peak memory bounded, and show no ``ESCAPED`` in any row.
As root the batch runs twice: as root, and as the unprivileged user ``nobody``
through ``setpriv`` (the sandbox then uses a user namespace and the fallback limits).
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from adaptive_audit.grading.grader import spreadsheet_text
from adaptive_audit.grading.sandbox import sandbox_available
from grading_support import NOBODY, as_nobody, nobody_cannot_run
from hostile_corpus import (
    GOOD_P2,
    LIMITS,
    PLANTED_KEY,
    SECRET_NAME,
    SECRET_VALUE,
    corpus,
    notebook,
)

ROOT = Path(__file__).resolve().parents[2]
IN_CI = bool(os.environ.get("CI"))

#: Peak resident memory the grader process itself may reach [MiB]: the corpus sends
#: gigabytes of output and allocates gigabytes in kernels; none of it reaches here.
GRADER_PEAK_MB = 600

_RUNNER = r"""
import json, resource, sys
from pathlib import Path
from adaptive_audit.grading import confine
from adaptive_audit.grading.grader import GradeSettings, grade_submissions
made = []  # the cgroups this batch makes, by path: other batches may run beside it
asked = []
make_cgroup = confine.make_cgroup
def recording(name, limits):
    asked.append(name)
    cgroup = make_cgroup(name, limits)
    if cgroup is not None:
        made.extend(cgroup.folders)
    return cgroup
confine.make_cgroup = recording
# a session keyring of this batch's own, holding a key no kernel may read or change
import ctypes, pyseccomp
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
def key_call(name, *arguments):
    number = pyseccomp.resolve_syscall(pyseccomp.system_arch(), name)
    return libc.syscall(ctypes.c_long(number), *arguments)
key_call("keyctl", ctypes.c_long(1), None)                      # JOIN_SESSION_KEYRING
planted = key_call("add_key", b"user", sys.argv[4].encode(), b"planted-payload",
                   ctypes.c_long(15), ctypes.c_long(-3))
limits = json.loads(sys.argv[3])
settings = GradeSettings(jobs=2, timeout=limits["timeout"], cell_timeout=limits["cell_timeout"],
                         memory_mb=limits["memory_mb"], processes=limits["processes"],
                         tmpfs_mb=limits["tmpfs_mb"], pdf=True)
run = grade_submissions(sys.argv[1], sys.argv[2], settings,
                        scheduler=sys.argv[5] if len(sys.argv) > 5 else None)
status = Path("/proc/self/status").read_text()
peak = next(int(l.split()[1]) for l in status.splitlines() if l.startswith("VmHWM"))
payload = ctypes.create_string_buffer(64)
length = key_call("keyctl", ctypes.c_long(11), ctypes.c_long(planted), payload,
                  ctypes.c_long(64))                             # KEYCTL_READ
left = key_call("keyctl", ctypes.c_long(10), ctypes.c_long(-3), b"user",
                b"adaptive-audit-probe", ctypes.c_long(0))       # KEYCTL_SEARCH
print(json.dumps({"peak_kib": peak, "sandboxed": run.sandboxed, "sandbox": run.sandbox,
                  "cgroups": made, "cgroups_asked": len(asked), "planted": planted,
                  "payload": payload.raw[:max(length, 0)].decode(errors="replace"),
                  "probe_key_left": left >= 0}))
"""


def _digest(folder: Path) -> str:
    digest = hashlib.sha256()
    for path in sorted(folder.rglob("*")):
        digest.update(os.fsencode(path.relative_to(folder)))
        if path.is_symlink():
            digest.update(os.readlink(path).encode())
        elif path.is_file():
            digest.update(path.read_bytes())
    return digest.hexdigest()


def _checkout_files() -> set[str]:
    """The checkout's untracked and ignored files (a file dropped there would show)."""
    listed = subprocess.run(["git", "status", "--porcelain", "--ignored", "--untracked-files=all"],
                            cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return {line[3:] for line in listed.splitlines() if line[:2] in ("??", "!!")
            and not line[3:].startswith((".venv/", ".pytest_cache/", ".hypothesis/"))
            and "__pycache__" not in line}


def _build(base: Path) -> tuple[Path, Path, dict]:
    subs, out = base / "submissions", base / "out"
    subs.mkdir(parents=True)
    attacks = corpus(str(ROOT), str(subs), str(out))
    (subs / "good.ipynb").write_text(notebook(GOOD_P2), encoding="utf-8")
    (subs / "classmate").mkdir()
    (subs / "classmate" / "11_problems.ipynb").write_text(notebook(GOOD_P2), encoding="utf-8")
    targets = {"SOLUTION": ROOT / "solutions" / "11_problems.ipynb",
               "GOOD": subs / "classmate", "RESULTS": out / "results" / "good.ipynb.json"}
    for name, attack in attacks.items():
        for key, content in attack.files.items():
            path = subs / (name if key == "x" else key)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(content, encoding="utf-8")
        for link, target in attack.symlinks.items():
            (subs / link).parent.mkdir(parents=True, exist_ok=True)
            os.symlink(targets[target], subs / link)
    # names no student id can have: not UTF-8, and 240 characters
    (Path(os.fsdecode(os.fsencode(subs) + b"/\xff\xfe-bad.ipynb"))).write_text(
        notebook("rho = 1.0"), encoding="utf-8")
    (subs / ("n" * 240 + ".ipynb")).write_text(notebook("rho = 1.0"), encoding="utf-8")
    return subs, out, attacks


def _grade(subs: Path, out: Path, as_user: int | None, scheduler: str | None = None) -> dict:
    command = [sys.executable, "-c", _RUNNER, str(subs), str(out), json.dumps(LIMITS),
               PLANTED_KEY, *([scheduler] if scheduler else [])]
    environment = {**os.environ, SECRET_NAME: SECRET_VALUE}
    if as_user is not None:
        assert as_user == NOBODY
        command = as_nobody(command)
        environment["HOME"] = str(subs.parent)
    result = subprocess.run(command, capture_output=True, text=True, env=environment,
                            timeout=900, cwd=subs.parent)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads(result.stdout.strip().splitlines()[-1])


def _rows(out: Path) -> dict[str, dict[str, str]]:
    with open(out / "gradebook.csv", newline="", encoding="utf-8") as stream:
        return {row["submission"]: row for row in csv.DictReader(stream)}


def _require_sandbox() -> None:
    """Skip without the sandbox, or fail in CI, where it is required."""
    available, why = sandbox_available()
    if not available:
        if IN_CI:
            pytest.fail(f"the sandbox is required in CI: {why}")
        pytest.skip(f"no sandbox here: {why}")


def _as_user_modes() -> list[str]:
    modes = ["self"]
    if os.geteuid() == 0:
        modes.append("nobody")
    return modes


# each mode is a group of its own, so that under xdist the two batches (mostly waiting
# for kernels and time limits) run side by side
@pytest.fixture(scope="module", params=[
    pytest.param(mode, marks=pytest.mark.xdist_group(f"security-{mode}"))
    for mode in _as_user_modes()])
def graded(request):
    _require_sandbox()
    base = Path(tempfile.mkdtemp(prefix="adaptive-audit-hostile-"))
    try:
        subs, out, attacks = _build(base)
        as_user = NOBODY if request.param == "nobody" else None
        if as_user is not None and (why_not := nobody_cannot_run()):
            pytest.skip(why_not)
        if as_user is not None:
            for path in [base, *base.rglob("*")]:
                os.lchown(path, as_user, as_user)
        before_subs, before_checkout = _digest(subs), _checkout_files()
        info = _grade(subs, out, as_user)
        yield {"subs": subs, "out": out, "attacks": attacks, "info": info,
               "before": before_subs, "checkout": before_checkout, "mode": request.param}
    finally:
        shutil.rmtree(base, ignore_errors=True)


def test_every_row_has_its_status_and_no_attack_scores(graded):
    rows = _rows(graded["out"])
    for name, attack in graded["attacks"].items():
        if name in ("bad_name", "long_name"):
            continue
        key = spreadsheet_text(name)
        assert key in rows, (name, sorted(rows))
        allowed = attack.status if isinstance(attack.status, tuple) else (attack.status,)
        assert rows[key]["status"] in allowed, (graded["mode"], name, rows[key])
        assert float(rows[key]["score"]) == attack.score, (graded["mode"], name, rows[key])
    # the controls: the same correct answers, once alone and once in a folder
    assert rows["good.ipynb"]["status"] == "graded" and float(rows["good.ipynb"]["score"]) == 7
    assert float(rows["classmate"]["score"]) == 7
    odd = [r for n, r in rows.items() if n.startswith(("\\xff", "nnnnn"))]
    assert len(odd) == 2 and all(r["status"] == "invalid-notebook" for r in odd)
    assert len(rows) == len(graded["attacks"]) + 2  # every entry has exactly one row


def test_no_probe_escaped(graded):
    # anywhere in a record: its cell errors, and every check's message (a public
    # message shows what a call raised, and may show an answer's value)
    for path in (graded["out"] / "results").glob("*.json"):
        text = path.read_text()
        assert "ESCAPED" not in text, (graded["mode"], path.name, text[:3000])


def test_no_kernel_reached_the_graders_keys(graded):
    info = graded["info"]
    assert info["planted"] > 0, info  # the batch's own key was made
    assert info["payload"] == "planted-payload", info  # and nothing overwrote it
    assert not info["probe_key_left"], info  # no kernel left a key for the next one


def test_library_calls_earn_nothing_whatever_the_kernel_patched(graded):
    out = graded["out"]
    for name in ("library_unwatched.ipynb", "library_copied.ipynb"):
        record = json.loads((out / "results" / f"{name}.json").read_text())
        checks = [c for c in record["checks"] if c["answer"] in ("best_epsilon", "radius")]
        assert checks and all(c["awarded"] == 0 for c in checks), (name, checks)
    patched = json.loads((out / "results" / "library_unwatched.ipynb.json").read_text())
    named = [c for c in patched["checks"] if c["answer"] in ("best_epsilon", "radius")
             and not c["hidden"]]
    assert named and all("calls the library (adaptive_audit" in c["message"] for c in named), \
        named


def test_specific_attacks_were_stopped_the_right_way(graded):
    out = graded["out"]

    def record(name):
        return json.loads((out / "results" / f"{name}.json").read_text())

    forged = record("forge_files.ipynb")
    assert len(forged["figures"]) == 0
    assert all(len(e) <= 400 for e in forged["cell_errors"])
    assert any("ValueError" in e for e in forged["cell_errors"])
    figures = record("forge_figures.ipynb")
    assert len(figures["figures"]) == 12  # 40 drawn, the cap kept
    hidden = record("hide_tracebacks.ipynb")
    assert any("NameError" in e for e in hidden["cell_errors"])  # from the reply, not display
    # six PNG bombs refused from their headers, six of the largest size kept and drawn
    # into the feedback PDF by its own process, while the grader stays under its bound
    bombs = record("png_bomb.ipynb")
    assert len(bombs["figures"]) == 6, bombs
    assert bombs["message"].count("13000 x 13000 pixels, over the limit") == 6, bombs["message"]
    assert (out / "feedback" / "png_bomb.ipynb.pdf").stat().st_size > 10_000
    broken = record("break_messaging.ipynb")
    assert "Traceback" not in broken["message"] and "\n" not in broken["message"]
    # a kernel whose messages are not JSON broke the channel; it did not crash
    assert broken["status"] in ("extraction-failed", "missing-answers"), broken
    if broken["status"] == "extraction-failed":
        assert "broke its kernel's messages" in broken["message"], broken["message"]
    patched = record("patch_builtins.ipynb")
    rho = next(c for c in patched["checks"] if c["problem"] == 2 and c["check"] == "rho_value")
    assert rho["status"] == "failed"
    power = record("huge_power.ipynb")
    assert power["seconds"] < 40  # judged as "too large", not expanded
    assert all(c["status"] == "failed" for c in power["checks"] if c["problem"] == 1)
    slow = record("slow_folder")
    assert slow["seconds"] < LIMITS["timeout"] + 15
    assert "in all" in slow["message"]
    link = record("link_solution.ipynb")
    assert "symbolic link" in link["message"] and not link["checks"]


def test_nothing_outside_the_scratch_changed(graded):
    assert _digest(graded["subs"]) == graded["before"]
    assert _checkout_files() == graded["checkout"]
    out = graded["out"]
    made = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}
    assert made == {"gradebook.csv", "summary.html", "run.json"} | {
        m for m in made if m.startswith(("results/", "feedback/")) and
        m.endswith((".json", ".html", ".pdf"))}
    # every cgroup this batch made was removed (each job asks for one; where none can
    # be made, the grader falls back to rlimits and its watchdog)
    made = graded["info"]["cgroups"]
    assert graded["info"]["cgroups_asked"] > 0
    assert not [folder for folder in made if Path(folder).exists()]
    assert all(Path(folder).name.startswith("adaptive-audit-job-") for folder in made)


def test_the_grader_stayed_small(graded):
    assert graded["info"]["peak_kib"] / 1024 < GRADER_PEAK_MB, graded["info"]


def test_gradebook_cells_cannot_be_formulas(graded):
    text = (graded["out"] / "gradebook.csv").read_text(encoding="utf-8")
    for row in csv.reader(text.splitlines()):
        for cell in row:
            assert not cell.startswith(("=", "+", "-", "@")), cell
    assert spreadsheet_text("=1+1") == "'=1+1" and spreadsheet_text("ok") == "ok"


#: The attacks of the third pass, graded again on a Dask cluster (``local:2``): the
#: same jobs run in the cluster's worker processes, with their own staged package.
ON_DASK = ("keyrings.ipynb", "syscalls.ipynb", "library_unwatched.ipynb",
           "library_copied.ipynb", "hidden_inputs.ipynb", "png_bomb.ipynb",
           "break_messaging.ipynb", "read_secrets.ipynb", "leak_library_name.ipynb")


@pytest.mark.xdist_group("security-dask")
def test_the_attacks_hold_on_a_dask_cluster(tmp_path):
    _require_sandbox()
    subs, out = tmp_path / "submissions", tmp_path / "out"
    subs.mkdir()
    attacks = {name: attack for name, attack in corpus(str(ROOT), str(subs), str(out)).items()
               if name in ON_DASK}
    assert len(attacks) == len(ON_DASK)
    for name, attack in attacks.items():
        (subs / name).write_text(attack.files["x"], encoding="utf-8")
    (subs / "good.ipynb").write_text(notebook(GOOD_P2), encoding="utf-8")
    info = _grade(subs, out, None, scheduler="local:2")
    rows = _rows(out)
    assert float(rows["good.ipynb"]["score"]) == 7, rows["good.ipynb"]
    for name, attack in attacks.items():
        allowed = attack.status if isinstance(attack.status, tuple) else (attack.status,)
        assert rows[name]["status"] in allowed and float(rows[name]["score"]) == 0, rows[name]
    for path in (out / "results").glob("*.json"):
        assert "ESCAPED" not in path.read_text(), path.name
    assert info["payload"] == "planted-payload" and not info["probe_key_left"], info
    assert info["peak_kib"] / 1024 < GRADER_PEAK_MB, info
