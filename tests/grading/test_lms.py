"""Grades into the LMS: Canvas, Moodle and plain CSV exports, and the feedback bundles.

GRADED_DIR fixtures are written by hand in the layout ``grade_submissions`` writes
(``results/FILE.json`` records of ``RESULT_FORMAT``, ``feedback/FILE.html`` and
``.pdf``, ``gradebook.csv``); one test grades a real batch and exports it. Expected
values are the fixtures' own numbers, not the exporter's.
"""

from __future__ import annotations

import csv
import json
import zipfile
from pathlib import Path

import pytest

from adaptive_audit.cli import main
from adaptive_audit.grading.lms import export_grades, read_graded
from adaptive_audit.grading.roster import Student, read_roster, roster_columns
from grading_support import tree_digest

POINTS = 51.0
GRADEBOOK_COLUMNS = ("submission", "student", "name", "status", "score", "points",
                     *(f"problem_{n}" for n in range(1, 10)), "sandboxed", "seconds",
                     "message")

# the class: alice and bob graded, carol submitted nothing, dave's name is a formula
ROSTER = ("student_id,name,email,sis_id,section,participant_id\n"
          "alice,Alice Smith,alice@example.edu,S001,Sec A,101\n"
          "bob,Bob_de Vries,bob@example.edu,S002,,102\n"
          "carol,Carol,carol@example.edu,S003,Sec B,103\n"
          "dave,=Dave,dave@example.edu,S004,Sec A,104\n")
# submission -> (student, name, status, score, message, feedback suffixes)
RESULTS = {
    "alice.ipynb": ("alice", "Alice Smith", "graded", 40.5, "", (".html", ".pdf")),
    "bob": ("bob", "Bob_de Vries", "graded-with-errors", 12.25, "1 cell(s) raised an error",
            (".html",)),
    "dave.ipynb": ("dave", "=Dave", "graded", 3.0, "-1 looks like a formula",
                   (".html", ".pdf")),
    "eve.ipynb": ("eve", "", "graded", 20.0, "eve is not on the roster", (".html",)),
}


def feedback_bytes(file: str, suffix: str) -> bytes:
    return f"<feedback of {file}{suffix}>".encode()


def write_record(out: Path, submission: str, student: str, name: str, status: str,
                 score: float, message: str, suffixes: tuple[str, ...],
                 points: float = POINTS, fmt: int = 2) -> None:
    """One result as ``grade_submissions`` writes it (RESULT_FORMAT 2)."""
    (out / "results").mkdir(parents=True, exist_ok=True)
    (out / "feedback").mkdir(parents=True, exist_ok=True)
    record = {"format": fmt, "submission": submission, "file": submission,
              "student": student, "name": name, "status": status, "message": message,
              "score": score, "points": points, "problems": {}, "checks": [],
              "cell_errors": [], "figures": [], "variant": {}, "sandboxed": True,
              "notebooks": [], "seconds": 1.0, "key": "k",
              "feedback": [f"feedback/{submission}{s}" for s in suffixes]}
    (out / "results" / f"{submission}.json").write_text(json.dumps(record, indent=1))
    for suffix in suffixes:
        (out / "feedback" / f"{submission}{suffix}").write_bytes(
            feedback_bytes(submission, suffix))


def write_gradebook(out: Path, rows: list[tuple[str, str, str, str, float, float, str]]
                    ) -> None:
    def text(value: str) -> str:  # the gradebook's own quoting of formula-like cells
        return "'" + value if value[:1] in "=+-@" and value else value

    with open(out / "gradebook.csv", "w", newline="") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(GRADEBOOK_COLUMNS)
        for submission, student, name, status, score, points, message in rows:
            writer.writerow([text(submission), student, text(name), status, f"{score:g}",
                             f"{points:g}", *[""] * 9, "yes", "1.0", text(message)])
    # the run finished (``grade_submissions`` writes this last)
    (out / "run.json").write_text(json.dumps({"format": 2, "complete": True, "submissions": [
        r[0] for r in rows if r[0]]}))


@pytest.fixture()
def graded(tmp_path: Path) -> Path:
    out = tmp_path / "graded"
    rows = []
    for submission, (student, name, status, score, message, suffixes) in RESULTS.items():
        write_record(out, submission, student, name, status, score, message, suffixes)
        rows.append((submission, student, name, status, score, POINTS, message))
    rows.append(("", "carol", "Carol", "no-submission", 0.0, 0.0, "nothing submitted"))
    write_gradebook(out, rows)
    # a result of a submission since removed: in results/, not in the gradebook
    write_record(out, "gone.ipynb", "alice", "Alice Smith", "graded", 51.0, "", (".html",))
    return out


@pytest.fixture()
def roster(tmp_path: Path) -> Path:
    path = tmp_path / "roster.csv"
    path.write_text(ROSTER)
    return path


def read_rows(path: Path) -> list[list[str]]:
    with open(path, newline="", encoding="utf-8") as stream:
        return list(csv.reader(stream))


# -- the roster ---------------------------------------------------------------------------


def test_existing_rosters_read_as_before(tmp_path):
    path = tmp_path / "r.csv"
    for text in ("alice,Alice\nbob,Bob\n", "student_id,name\nalice,Alice\nbob,Bob\n",
                 "id,full name,notes\nalice,Alice,x\nbob,Bob,y\n", "alice,Alice,extra\nbob,Bob\n"):
        path.write_text(text)
        assert read_roster(path) == (Student("alice", "Alice"), Student("bob", "Bob")), text
        assert read_roster(path)[0].sis_id == "" and read_roster(path)[0].email == ""


def test_roster_reads_the_lms_columns_by_header(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("student_id,name,section,notes,sis_id,email,participant_id\n"
                    "alice, Alice ,A1,x, S-9 ,a@x.org,7\nbob,Bob\n")
    alice, bob = read_roster(path)
    assert alice == Student("alice", "Alice", email="a@x.org", sis_id="S-9", section="A1",
                            participant_id="7")
    assert bob == Student("bob", "Bob")  # a short row: the LMS fields are empty
    assert roster_columns(path) == {"section", "sis_id", "email", "participant_id"}
    path.write_text("alice,Alice,a@x.org\n")
    assert roster_columns(path) == set() and read_roster(path)[0].email == ""


def test_roster_rejects_a_bad_lms_value(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("student_id,name,email\nalice,Alice,a@x.org\nbob,Bob,b\x07@x.org\n")
    with pytest.raises(ValueError, match=r"row 3: `email` must be printable text"):
        read_roster(path)
    path.write_text("student_id,name,sis_id\nalice,Alice," + "9" * 255 + "\n")
    with pytest.raises(ValueError, match=r"row 2: `sis_id` must be printable text of at "
                                         "most 254"):
        read_roster(path)


# -- the three formats, read back ---------------------------------------------------------


def test_canvas_file_in_its_documented_layout(graded, roster, tmp_path):
    out = tmp_path / "canvas.csv"
    done = export_grades(graded, out, "canvas", roster=read_roster(roster),
                         assignment="Lesson 5", assignment_id="1234")
    rows = read_rows(out)
    assert rows[0] == ["Student", "ID", "SIS User ID", "SIS Login ID", "Section",
                       "Lesson 5 (1234)"]
    assert rows[1] == ["Points Possible", "", "", "", "", "51"]
    assert rows[2:] == [["Alice Smith", "", "S001", "", "Sec A", "40.5"],
                        ["Bob_de Vries", "", "S002", "", "", "12.25"],
                        ["Carol", "", "S003", "", "Sec B", "0"],
                        ["'=Dave", "", "S004", "", "Sec A", "3"]]
    assert done.left_out == ("eve",) and done.points == POINTS
    assert [r.status for r in done.rows] == ["graded", "graded-with-errors",
                                             "no-submission", "graded"]
    assert out.read_bytes().count(b"\r\n") == 6  # RFC 4180 line ends


def test_canvas_without_an_assignment_id_names_the_column_only(graded, roster, tmp_path):
    out = tmp_path / "canvas.csv"
    export_grades(graded, out, "canvas", roster=read_roster(roster), assignment="Lesson 5")
    assert read_rows(out)[0][-1] == "Lesson 5"


@pytest.mark.parametrize(("moodle_id", "header", "ids"), [
    ("email", "Email address", ["alice@example.edu", "bob@example.edu", "carol@example.edu",
                                "dave@example.edu"]),
    ("idnumber", "ID number", ["S001", "S002", "S003", "S004"]),
])
def test_moodle_file_in_its_documented_layout(graded, roster, tmp_path, moodle_id, header,
                                              ids):
    out = tmp_path / "moodle.csv"
    export_grades(graded, out, "moodle", roster=read_roster(roster), assignment="Lesson 5",
                  moodle_id=moodle_id)
    rows = read_rows(out)
    assert rows[0] == [header, "Full name", "Lesson 5", "Lesson 5 (feedback)"]
    assert [r[0] for r in rows[1:]] == ids
    assert [r[1] for r in rows[1:]] == ["Alice Smith", "Bob_de Vries", "Carol", "'=Dave"]
    assert [r[2] for r in rows[1:]] == ["40.5", "12.25", "0", "3"]
    assert rows[1][3] == "40.5/51 points (graded)"
    assert rows[2][3] == "12.25/51 points (graded-with-errors): 1 cell(s) raised an error"
    assert rows[3][3] == "0/51 points (no-submission): nothing submitted"
    assert rows[4][3] == "3/51 points (graded): -1 looks like a formula"


def test_plain_csv_without_a_roster_has_the_gradebook_s_students(graded, tmp_path):
    out = tmp_path / "plain.csv"
    export_grades(graded, out, "csv")
    rows = read_rows(out)
    assert rows[0] == ["student_id", "name", "score", "points", "status", "message"]
    assert rows[1:] == [["alice", "Alice Smith", "40.5", "51", "graded", ""],
                        ["bob", "Bob_de Vries", "12.25", "51", "graded-with-errors",
                         "1 cell(s) raised an error"],
                        ["dave", "'=Dave", "3", "51", "graded", "'-1 looks like a formula"],
                        ["eve", "", "20", "51", "graded", "eve is not on the roster"],
                        ["carol", "Carol", "0", "51", "no-submission", "nothing submitted"]]


def test_a_roster_student_missing_from_the_gradebook_gets_zero(graded, tmp_path):
    out = tmp_path / "plain.csv"
    students = (Student("alice", "Alice Smith"), Student("zoe", "Zoe"))
    done = export_grades(graded, out, "csv", roster=students)
    assert read_rows(out)[1:] == [["alice", "Alice Smith", "40.5", "51", "graded", ""],
                                  ["zoe", "Zoe", "0", "51", "no-submission",
                                   "nothing submitted"]]
    assert set(done.left_out) == {"bob", "dave", "eve"}


def test_two_submissions_of_one_student_are_one_duplicate_row(tmp_path):
    out = tmp_path / "graded"
    write_record(out, "ann.ipynb", "ann", "Ann", "duplicate", 0.0, "two submissions", ())
    write_record(out, "ann", "ann", "Ann", "duplicate", 0.0, "two submissions", ())
    write_gradebook(out, [("ann.ipynb", "ann", "Ann", "duplicate", 0, POINTS, ""),
                          ("ann", "ann", "Ann", "duplicate", 0, POINTS, "")])
    done = export_grades(out, tmp_path / "x.csv", "csv", roster=(Student("ann", "Ann"),))
    (row,) = read_rows(tmp_path / "x.csv")[1:]
    assert row[:5] == ["ann", "Ann", "0", "51", "duplicate"]
    assert "ann.ipynb" in row[5] and "ann" in row[5] and len(done.rows) == 1


def test_a_failed_row_with_zero_points_does_not_change_the_points_possible(tmp_path):
    out = tmp_path / "graded"
    write_record(out, "a.ipynb", "a", "A", "graded", 7.0, "", ())
    write_record(out, "b.ipynb", "b", "B", "grader-error", 0.0, "the grader failed", (),
                 points=0.0)
    write_gradebook(out, [("a.ipynb", "a", "A", "graded", 7, POINTS, ""),
                          ("b.ipynb", "b", "B", "grader-error", 0, 0, "")])
    export_grades(out, tmp_path / "x.csv", "csv")
    assert [r[3] for r in read_rows(tmp_path / "x.csv")[1:]] == ["51", "51"]


# -- what is refused ----------------------------------------------------------------------


def roster_with(tmp_path: Path, header: str, *rows: str) -> tuple[Student, ...]:
    path = tmp_path / "partial.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    return read_roster(path)


@pytest.mark.parametrize(("fmt", "options", "column", "student"), [
    ("canvas", {}, "sis_id", "bob"),
    ("moodle", {"moodle_id": "email"}, "email", "carol"),
    ("moodle", {"moodle_id": "idnumber"}, "sis_id", "bob"),
])
def test_every_missing_identifier_names_the_student_and_column(graded, tmp_path, fmt, options,
                                                               column, student):
    students = roster_with(tmp_path, "student_id,name,email,sis_id",
                           "alice,Alice,a@x.org,S1", "bob,Bob,b@x.org,", "carol,Carol,,S3")
    out = tmp_path / "x.csv"
    with pytest.raises(ValueError, match=rf"^student '{student}' \({student.title()}\) has no "
                                         rf"`{column}` on the roster; "):
        export_grades(graded, out, fmt, roster=students, **options)
    assert not out.exists()


@pytest.mark.parametrize(("fmt", "column", "student"), [
    ("moodle", "participant_id", "bob"),  # Moodle's zip names folders by it
    ("canvas", "sis_id", "bob"),          # Canvas bundles are named by it
])
def test_bundles_need_their_identifier_and_nothing_is_written_without(graded, tmp_path, fmt,
                                                                        column, student):
    # sis_id is there for the Canvas file itself, and the participant number is not
    students = roster_with(tmp_path, "student_id,name,email,sis_id,participant_id",
                           "alice,Alice,a@x.org,S1,11", "bob,Bob,b@x.org,S/2,",
                           "carol,Carol,c@x.org,S3,13")
    out, bundles = tmp_path / "x.csv", tmp_path / "bundles"
    message = (rf"student '{student}' \(Bob\) has no `{column}`" if column == "participant_id"
               else rf"student '{student}' \(Bob\): `sis_id` 'S/2' cannot name a bundle")
    with pytest.raises(ValueError, match=message):
        export_grades(graded, out, fmt, roster=students, bundles=bundles)
    assert not out.exists() and not bundles.exists()


def test_a_roster_without_the_column_says_so(graded, tmp_path):
    students = roster_with(tmp_path, "student_id,name,email", "alice,Alice,a@x.org")
    with pytest.raises(ValueError, match=r"student 'alice' \(Alice\) has no `sis_id`: the "
                                         r"roster has no `sis_id` column"):
        export_grades(graded, tmp_path / "x.csv", "canvas", roster=students,
                      roster_columns={"email"})


def test_results_of_another_format_are_refused(tmp_path):
    out = tmp_path / "graded"
    write_record(out, "a.ipynb", "a", "A", "graded", 7.0, "", (), fmt=1)
    write_gradebook(out, [("a.ipynb", "a", "A", "graded", 7, POINTS, "")])
    with pytest.raises(ValueError, match=r"a.ipynb.json: a result of format 1, this grader "
                                         r"reads format 2"):
        read_graded(out)


@pytest.mark.parametrize("fmt, options, column, value", [
    ("canvas", [], "sis_id", "S001"), ("moodle", [], "email", "ALICE@example.edu"),
    ("moodle", ["--moodle-id", "idnumber"], "sis_id", "S001")])
def test_two_students_with_one_identifier_are_refused(graded, tmp_path, capsys, fmt,
                                                      options, column, value):
    """Otherwise one gets the other's grade (an email matches whatever its case)."""
    text = ROSTER.replace("bob@example.edu,S002", "bob@example.edu,S002".replace(
        "bob@example.edu" if column == "email" else "S002", value))
    roster = tmp_path / "roster.csv"
    roster.write_text(text)
    out = tmp_path / "x.csv"
    assert main(["export", str(graded), "--format", fmt, "--out", str(out), "--roster",
                 str(roster), *options]) == 2
    err = capsys.readouterr().err
    assert f"students 'alice' and 'bob' have the same `{column}` {value!r}" in err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


@pytest.mark.parametrize("value", ["=1+1", "+S002", "-17", "@S002"])
def test_an_identifier_a_spreadsheet_would_run_is_refused(graded, tmp_path, capsys, value):
    """Written with a defusing quote the LMS would match no one; written as it is, a
    spreadsheet would run it: refused, naming the student."""
    roster = tmp_path / "roster.csv"
    roster.write_text(ROSTER.replace(",S002,", f",{value},"))
    out = tmp_path / "x.csv"
    assert main(["export", str(graded), "--format", "canvas", "--out", str(out), "--roster",
                 str(roster)]) == 2
    err = capsys.readouterr().err
    assert f"student 'bob' (Bob_de Vries): `sis_id` {value!r} starts with" in err
    assert not out.exists()


def test_a_long_name_still_names_a_moodle_folder(graded, tmp_path):
    roster = tmp_path / "roster.csv"
    roster.write_text(ROSTER.replace("Alice Smith", "\u8a2a" * 150))
    done = export_grades(graded, tmp_path / "m.csv", "moodle", roster=read_roster(roster),
                         bundles=tmp_path / "zips")
    alice = next(p for p in done.bundles if p.name.endswith("_101_assignsubmission_file_.zip"))
    assert len(alice.name.encode()) < 255 and alice.name.startswith("\u8a2a")


def test_a_run_that_has_not_finished_is_refused(graded):
    """A run still going (or stopped) lists only some students: exporting it would give
    the others no-submission and 0."""
    state = json.loads((graded / "run.json").read_text())
    (graded / "run.json").write_text(json.dumps({**state, "complete": False}))
    with pytest.raises(ValueError, match="its grading run has not finished"):
        read_graded(graded)
    (graded / "run.json").unlink()
    with pytest.raises(ValueError, match=r"no run\.json"):
        read_graded(graded)


def test_a_gradebook_row_without_its_result_is_refused(graded):
    (graded / "results" / "bob.json").unlink()
    with pytest.raises(ValueError, match=r"submission 'bob' has no result"):
        read_graded(graded)


# -- the feedback bundles -----------------------------------------------------------------


def zip_contents(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as archive:
        assert archive.testzip() is None
        return {name: archive.read(name) for name in archive.namelist()}


def test_moodle_bundles_are_named_for_its_zip_upload(graded, roster, tmp_path):
    bundles = tmp_path / "bundles"
    done = export_grades(graded, tmp_path / "m.csv", "moodle", roster=read_roster(roster),
                         bundles=bundles)
    alice = "Alice Smith_101_assignsubmission_file_"
    bob = "Bob de Vries_102_assignsubmission_file_"  # '_' would shift Moodle's fields
    dave = "=Dave_104_assignsubmission_file_"
    assert sorted(p.name for p in bundles.iterdir()) == sorted(
        [f"{alice}.zip", f"{bob}.zip", f"{dave}.zip", "moodle_feedback.zip"])
    assert set(done.bundles) == set(bundles.iterdir())  # carol has no feedback: no zip
    assert zip_contents(bundles / f"{alice}.zip") == {
        f"{alice}/feedback_alice.html": feedback_bytes("alice.ipynb", ".html"),
        f"{alice}/feedback_alice.pdf": feedback_bytes("alice.ipynb", ".pdf")}
    assert zip_contents(bundles / f"{bob}.zip") == {
        f"{bob}/feedback_bob.html": feedback_bytes("bob", ".html")}
    every = zip_contents(bundles / "moodle_feedback.zip")
    assert sorted({name.split("/")[0] for name in every}) == sorted([alice, bob, dave])
    assert len(every) == 5
    # Moodle's importer: fullname_participantid_plugintype_pluginname, split at '_'
    for folder in (alice, bob, dave):
        parts = folder.split("_", 4)
        assert parts[1].isdigit() and parts[2:4] == ["assignsubmission", "file"]


@pytest.mark.parametrize(("fmt", "names"), [
    ("canvas", {"alice": "S001.zip", "bob": "S002.zip", "dave": "S004.zip"}),
    ("csv", {"alice": "alice.zip", "bob": "bob.zip", "dave": "dave.zip"}),
])
def test_canvas_and_plain_bundles(graded, roster, tmp_path, fmt, names):
    bundles = tmp_path / "bundles"
    export_grades(graded, tmp_path / "x.csv", fmt, roster=read_roster(roster),
                  bundles=bundles)
    assert sorted(p.name for p in bundles.iterdir()) == sorted(names.values())
    assert zip_contents(bundles / names["alice"]) == {
        "feedback_alice.html": feedback_bytes("alice.ipynb", ".html"),
        "feedback_alice.pdf": feedback_bytes("alice.ipynb", ".pdf")}
    assert not list(bundles.glob(".*"))  # no temporary file left beside the zips


def test_graded_dir_is_only_read(graded, roster, tmp_path):
    before = tree_digest(graded)
    for fmt in ("canvas", "moodle", "csv"):
        export_grades(graded, tmp_path / f"{fmt}.csv", fmt, roster=read_roster(roster),
                      bundles=tmp_path / f"b-{fmt}")
    assert tree_digest(graded) == before
    with pytest.raises(ValueError, match="must not lie inside GRADED_DIR"):
        export_grades(graded, graded / "gradebook.csv", "csv")
    with pytest.raises(ValueError, match="must not lie inside GRADED_DIR"):
        export_grades(graded, tmp_path / "y.csv", "csv", bundles=graded / "feedback")
    assert tree_digest(graded) == before


# -- the command line ---------------------------------------------------------------------


def test_cli_exports_and_reports(graded, roster, tmp_path, capsys):
    out = tmp_path / "canvas.csv"
    assert main(["export", str(graded), "--format", "canvas", "--out", str(out),
                 "--roster", str(roster), "--assignment-id", "77",
                 "--bundles", str(tmp_path / "b")]) == 0
    printed = capsys.readouterr().out
    assert f"wrote canvas: {out} (4 students, 1 with no submission; out of 51 points)" \
        in printed
    assert "1 graded student(s) not on the roster, left out: eve" in printed
    assert read_rows(out)[0][-1] == "Chapter 18 Lesson 5 exercises (77)"


def test_cli_bad_input_exit_2_with_one_line(graded, roster, tmp_path, capsys):
    no_sis = tmp_path / "no_sis.csv"
    no_sis.write_text("student_id,name,email\nalice,Alice Smith,a@x.org\n")
    empty = tmp_path / "empty"
    empty.mkdir()
    out = str(tmp_path / "x.csv")
    cases = [
        (["export", str(graded), "--format", "blackboard", "--out", out],
         "argument --format: invalid choice: 'blackboard'"),
        (["export", str(tmp_path / "absent"), "--format", "csv", "--out", out],
         "GRADED_DIR " + str(tmp_path / "absent") + ": not a directory"),
        (["export", str(empty), "--format", "csv", "--out", out],
         "has no gradebook.csv and results/"),
        (["export", str(graded), "--format", "canvas", "--out", out, "--roster", str(no_sis)],
         "student 'alice' (Alice Smith) has no `sis_id`: the roster has no `sis_id` column"),
        (["export", str(graded), "--format", "moodle", "--out", out],
         "--format moodle needs --roster"),
        (["export", str(graded), "--format", "csv", "--out", out, "--roster",
          str(tmp_path / "none.csv")], "no such roster file"),
        (["export", str(graded), "--format", "moodle", "--out", out, "--roster", str(roster),
          "--moodle-id", "username"], "argument --moodle-id: invalid choice: 'username'"),
        (["export", str(graded), "--format", "csv", "--out", str(graded / "gradebook.csv")],
         "must not lie inside GRADED_DIR"),
        (["export", str(graded), "--format", "canvas", "--out", out, "--roster", str(roster),
          "--assignment-id", "x1"], "--assignment-id 'x1': must be Canvas's number"),
    ]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, (argv, err)
        assert "Traceback" not in err
    assert not Path(out).exists()


# -- end to end: a real grading run, exported ---------------------------------------------


@pytest.mark.slow
def test_a_real_grading_run_exports(tmp_path, monkeypatch):
    from adaptive_audit.grading.sandbox import sandbox_available

    # the sandbox has its own tests; its probe is cached per process, so the answer
    # given here must not outlive this test (a later batch in this process would
    # otherwise run unsandboxed)
    monkeypatch.setenv("ADAPTIVE_AUDIT_NO_SANDBOX", "1")
    sandbox_available.cache_clear()
    try:
        _grade_and_export(tmp_path)
    finally:
        monkeypatch.delenv("ADAPTIVE_AUDIT_NO_SANDBOX")
        sandbox_available.cache_clear()


def _grade_and_export(tmp_path):
    from adaptive_audit.exercises import problems
    from adaptive_audit.grading.grader import GradeSettings, grade_submissions
    from hostile_corpus import GOOD_P2, notebook

    subs = tmp_path / "subs"
    subs.mkdir()
    (subs / "alice.ipynb").write_text(notebook(GOOD_P2))
    roster = tmp_path / "roster.csv"
    roster.write_text("student_id,name,sis_id,participant_id\nalice,Alice,S1,31\n"
                      "bob,Bob,S2,32\n")
    graded = tmp_path / "graded"
    grade_submissions(subs, graded, GradeSettings(jobs=1, timeout=120, cell_timeout=30),
                      roster=read_roster(roster))
    assert main(["export", str(graded), "--format", "canvas", "--out",
                 str(tmp_path / "c.csv"), "--roster", str(roster)]) == 0
    total = sum(p.points for p in problems())
    rows = read_rows(tmp_path / "c.csv")
    assert rows[1][-1] == f"{total:g}"
    # Problem 2 by hand: rho 2, best_epsilon 1 + 1 hidden, radius 1 + 2 hidden = 7
    assert rows[2:] == [["Alice", "", "S1", "", "", "7"], ["Bob", "", "S2", "", "", "0"]]
    assert main(["export", str(graded), "--format", "moodle", "--moodle-id", "idnumber",
                 "--out", str(tmp_path / "m.csv"), "--roster", str(roster),
                 "--bundles", str(tmp_path / "b")]) == 0
    contents = zip_contents(tmp_path / "b" / "Alice_31_assignsubmission_file_.zip")
    html = contents["Alice_31_assignsubmission_file_/feedback_alice.html"]
    assert html == (graded / "feedback" / "alice.ipynb.html").read_bytes()
    assert contents["Alice_31_assignsubmission_file_/feedback_alice.pdf"].startswith(b"%PDF")
