"""The ``adaptive-audit`` command line.

Bad input (an unknown parameter, a value out of range, an unwritable path) is
reported as one line on stderr with exit status 2 and no traceback; a diverged
simulation is a result, reported in the output with exit status 0.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from adaptive_audit import __version__
from adaptive_audit.configuration import Configuration, Scenario, parse_assignments
from adaptive_audit.report import FORMATS

__all__ = ["main", "UsageError"]

PLOT_SUFFIXES = (".png", ".pdf", ".svg")


class UsageError(ValueError):
    """A command-line value that is not allowed; printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="adaptive-audit",
                     description="Simulate and audit the Chapter 18, Lesson 5 adaptive "
                                 "control experiments.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                     parser_class=_Parser)

    def add_settings(sub: argparse.ArgumentParser) -> None:
        sub.add_argument("--set", dest="assignments", action="append", default=[],
                         metavar="NAME=VALUE",
                         help="change one configuration value (repeatable); names: "
                              + ", ".join(Configuration.names()))

    sim = commands.add_parser("simulate", help="simulate one scenario and print its RMS error")
    sim.add_argument("--scenario", required=True, choices=[s.value for s in Scenario])
    add_settings(sim)
    sim.add_argument("--json", action="store_true", help="print one JSON object instead")
    sim.add_argument("--csv", type=Path, metavar="PATH", help="write the trajectory as CSV")
    sim.add_argument("--plot", type=Path, metavar="PATH",
                     help="write tracking and estimates as a figure (.png, .pdf or .svg)")

    case = commands.add_parser("case-study",
                               help="run both scenarios and write CSV, JSON and figures")
    add_settings(case)
    case.add_argument("--out", type=Path, default=Path("report/build"), metavar="DIR",
                      help="output directory (default: report/build)")
    comp = commands.add_parser("compare",
                               help="run the C++, Java, MATLAB/Octave, Wolfram and Simulink-"
                                    "diagram ports and compare them with the library")
    add_settings(comp)
    comp.add_argument("--json", action="store_true", help="print one JSON object instead")
    comp.add_argument("--jobs", type=int, default=None, metavar="N",
                      help="ports run at once (default: number of cores)")
    comp.add_argument("--only", action="append", default=[], metavar="NAME",
                      help="run only the ports whose name starts with NAME (repeatable; "
                           "case-insensitive), e.g. --only c++ --only java")
    rep = commands.add_parser("report",
                              help="build the design-audit report (HTML and PDF) from the "
                                   "experiment suite")
    rep.add_argument("--config", type=Path, metavar="FILE.toml",
                     help="settings file: [configuration], [thresholds], [sweeps], [report] "
                          "(default: the embedded defaults)")
    add_settings(rep)
    rep.add_argument("--format", choices=sorted(FORMATS), default="both",
                     help="which files to write (default: both)")
    rep.add_argument("--out", type=Path, default=Path("report/build"), metavar="DIR",
                     help="output directory (default: report/build); the cache is DIR/.cache")
    rep.add_argument("--fresh", action="store_true",
                     help="rerun every experiment even when cached results match")
    rep.add_argument("--templates", type=Path, metavar="DIR",
                     help="template directory (default: the package's own templates)")
    rep.add_argument("--quiet", action="store_true", help="no progress lines on stderr")

    hand = commands.add_parser("assign", help="write the exercise notebooks, one variant per "
                                              "student of a roster")
    hand.add_argument("--roster", type=Path, metavar="roster.csv",
                      help="CSV of student_id,name; each student gets own parameters")
    hand.add_argument("--out", type=Path, required=True, metavar="DIR")

    grade = commands.add_parser("grade", help="grade a directory of submitted notebooks")
    grade.add_argument("submissions", type=Path, metavar="SUBMISSIONS",
                       help="directory with NAME.ipynb files or NAME/ folders (NAME = "
                            "student id)")
    grade.add_argument("--out", type=Path, required=True, metavar="DIR",
                       help="gradebook.csv, summary.html, feedback/, results/")
    grade.add_argument("--jobs", type=int, default=os.cpu_count() or 1, metavar="N",
                       help="submissions graded at once (default: all cores)")
    grade.add_argument("--timeout", type=float, default=600.0, metavar="S",
                       help="time limit per notebook in seconds (default: 600)")
    grade.add_argument("--cell-timeout", type=float, default=120.0, metavar="S",
                       help="time limit per cell in seconds (default: 120)")
    grade.add_argument("--memory", type=int, default=4096, metavar="MB",
                       help="memory of one submission's kernel, all its processes together "
                            "where a cgroup can be made, else per process, in MiB "
                            "(default: 4096)")
    grade.add_argument("--processes", type=int, default=128, metavar="N",
                       help="processes one submission's kernel may have (default: 128)")
    grade.add_argument("--tmpfs", type=int, default=512, metavar="MB",
                       help="the kernel's writable space in MiB (default: 512)")
    grade.add_argument("--roster", type=Path, metavar="roster.csv",
                       help="names for the gradebook, and a row for each student who "
                            "submitted nothing")
    grade.add_argument("--no-pdf", action="store_true", help="HTML feedback only")
    grade.add_argument("--reveal", action="store_true",
                       help="show each failed check's expected value in the feedback (after "
                            "the deadline; without it, feedback never contains one)")
    grade.add_argument("--instructor", type=Path, metavar="DIR",
                       help="the folder holding the instructor's package "
                            "adaptive_audit_instructor (the hidden checks), where it is not "
                            "installed (default: the installed one)")
    grade.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the notebooks on a Dask cluster: local:N starts N worker "
                            "processes here; an address (tcp://host:8786) uses a running "
                            "scheduler's workers; --jobs is then unused (needs the "
                            "cluster extra)")
    grade.add_argument("--quiet", action="store_true", help="no progress lines on stderr")

    lms = commands.add_parser("export", help="write a graded batch as an LMS import file "
                                             "(Canvas, Moodle or plain CSV), and feedback "
                                             "zips per student")
    lms.add_argument("graded", type=Path, metavar="GRADED_DIR",
                     help="the --out folder of `adaptive-audit grade` (only read)")
    lms.add_argument("--format", required=True, choices=["canvas", "moodle", "csv"],
                     help="canvas: Canvas's gradebook import; moodle: Moodle's grade import "
                          "from CSV; csv: student_id,name,score,points,status,message")
    lms.add_argument("--out", type=Path, required=True, metavar="FILE",
                     help="the CSV file to write")
    lms.add_argument("--roster", type=Path, metavar="roster.csv",
                     help="student_id,name[,email,sis_id,section,participant_id] with a "
                          "header; required for canvas (sis_id) and moodle (email or sis_id)")
    lms.add_argument("--assignment", default="Chapter 18 Lesson 5 exercises", metavar="NAME",
                     help="the assignment's name in the LMS (the grade column's header)")
    lms.add_argument("--assignment-id", default="", metavar="N",
                     help="Canvas's id of the assignment: the column becomes 'NAME (N)'")
    lms.add_argument("--moodle-id", choices=["email", "idnumber"], default="email",
                     help="the user field Moodle matches: email (roster column email) or "
                          "idnumber (roster column sis_id); default: email")
    lms.add_argument("--bundles", type=Path, metavar="DIR",
                     help="also write one feedback zip per student into DIR, named for the "
                          "LMS's upload")
    return parser


def _check_writable_file(path: Path, option: str, suffixes: Sequence[str] = ()) -> None:
    if suffixes and path.suffix.lower() not in suffixes:
        raise UsageError(f"{option} {path}: the file name must end in "
                         f"{', '.join(suffixes)}.")
    if path.is_dir():
        raise UsageError(f"{option} {path}: is a directory; give a file path.")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise UsageError(f"{option} {path}: directory {parent} does not exist.")
    if not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise UsageError(f"{option} {path}: not writable.")


def _check_writable_directory(path: Path, option: str) -> None:
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise UsageError(f"{option} {path}: {existing} is not a directory.")
    if not os.access(existing, os.W_OK):
        raise UsageError(f"{option} {path}: {existing} is not writable.")


def _simulate(args: argparse.Namespace) -> int:
    from adaptive_audit.experiments import summarize
    from adaptive_audit.export import trajectory_table, write_csv
    from adaptive_audit.simulate import simulate

    config = parse_assignments(args.assignments)
    for path, option, suffixes in ((args.csv, "--csv", ()),
                                   (args.plot, "--plot", PLOT_SUFFIXES)):
        if path is not None:
            _check_writable_file(path, option, suffixes)
    trajectory = simulate(config, args.scenario)
    summary = summarize(trajectory)
    if args.csv is not None:
        write_csv(args.csv, *trajectory_table(trajectory))
    if args.plot is not None:
        from adaptive_audit import plotting

        fig, axes = plotting.figure(2, 1, size=(8.0, 6.5))
        plotting.plot_trajectories([trajectory], axes)
        plotting.save_figure(fig, args.plot)
    if args.json:
        print(json.dumps(summary.as_dict(), indent=2, allow_nan=False))
    else:
        print(summary.describe())
    return 0


def _case_study(args: argparse.Namespace) -> int:
    from adaptive_audit.experiments import run_case_study, write_case_study

    config = parse_assignments(args.assignments)
    _check_writable_directory(args.out, "--out")
    case = run_case_study(config)
    paths = write_case_study(case, args.out)
    print(case.describe())
    for role, path in paths.items():
        print(f"wrote {role}: {path}")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from adaptive_audit.ports import PORTS, compare_ports, port_configuration, select_ports

    config = parse_assignments(args.assignments)
    port_configuration(config)  # reject what the ports cannot model before any output
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs {args.jobs}: must be at least 1.")
    ports = select_ports(args.only) if args.only else PORTS

    def report(result, done: int, total: int) -> None:
        detail = f" ({result.message.splitlines()[0]})" if result.message else ""
        print(f"[{done}/{total}] {result.language}: {result.status}{detail} "
              f"in {result.seconds:.1f} s", file=sys.stderr, flush=True)

    slow = any("Mathics" in p.language for p in ports)
    noun = "port" if len(ports) == 1 else "ports"
    print(f"running {len(ports)} {noun}{' (the Mathics3 port takes minutes)' if slow else ''} ...",
          file=sys.stderr, flush=True)
    comparison = compare_ports(config, ports, jobs=args.jobs, progress=report)
    if args.json:
        print(json.dumps(comparison.as_dict(), indent=2, allow_nan=False))
    else:
        print(comparison.table())
    return 0


def _report(args: argparse.Namespace) -> int:
    import dataclasses

    from adaptive_audit.report import ReportError, build_report
    from adaptive_audit.report.evidence import ExperimentError
    from adaptive_audit.report.settings import load_report_settings

    settings = load_report_settings(args.config)
    if args.assignments:
        try:
            config = parse_assignments(args.assignments, settings.configuration)
        except ValueError as error:
            raise UsageError(f"--set: {error}") from None
        settings = dataclasses.replace(settings, configuration=config)
    _check_writable_directory(args.out, "--out")
    started = time.perf_counter()

    def progress(line: str) -> None:
        if not args.quiet:
            print(f"{time.perf_counter() - started:6.1f} s  {line}", file=sys.stderr, flush=True)

    try:
        import shlex

        build = build_report(settings, args.out, formats=FORMATS[args.format], fresh=args.fresh,
                             templates=args.templates, progress=progress,
                             command="adaptive-audit " + shlex.join(args.argv))
    except (ExperimentError, ReportError) as error:
        print(f"adaptive-audit: report not built, the previous one is unchanged: {error}"
              .replace("\n", " "), file=sys.stderr)
        return 1
    for plant in ("matched", "hidden"):
        data = build.evidence.data["plants"][plant]
        print(f"{data['label']}: RMS error {data['rms_error']:.6f}; {data['verdict']}")
    for role, path in build.paths.items():
        print(f"wrote {role}: {path}")
    print(f"built in {build.seconds:.1f} s" + (" (experiments from the cache)"
                                                if build.cached else ""))
    return 0


def _assign(args: argparse.Namespace) -> int:
    from adaptive_audit.grading.assign import assign
    from adaptive_audit.grading.roster import read_roster

    students = read_roster(args.roster) if args.roster else None
    _check_writable_directory(args.out, "--out")
    written = assign(args.out, students)
    who = f"{len(students)} students" if students else "the lesson's parameters"
    print(f"wrote {len(written)} files for {who} into {args.out}")
    return 0


def _grade(args: argparse.Namespace) -> int:
    from adaptive_audit.exercises import (
        INSTRUCTOR_VARIABLE,
        InstructorMaterialMissingError,
        instructor_module,
    )

    if args.instructor is not None:
        os.environ[INSTRUCTOR_VARIABLE] = str(args.instructor)
    try:
        instructor_module("hidden")
    except InstructorMaterialMissingError as error:
        raise UsageError(f"grading needs the hidden checks: {error}") from None
    from adaptive_audit.grading.grader import GradeSettings, grade_submissions
    from adaptive_audit.grading.roster import read_roster

    settings = GradeSettings(jobs=args.jobs, timeout=args.timeout,
                             cell_timeout=args.cell_timeout, memory_mb=args.memory,
                             processes=args.processes, tmpfs_mb=args.tmpfs,
                             pdf=not args.no_pdf, reveal=args.reveal)
    roster = read_roster(args.roster) if args.roster else ()
    _check_writable_directory(args.out, "--out")

    def progress(line: str) -> None:
        if not args.quiet:
            print(line, file=sys.stderr, flush=True)

    run = grade_submissions(args.submissions, args.out, settings, roster=roster,
                            progress=progress, scheduler=args.scheduler)
    counts: dict[str, int] = {}
    for record in run.records:
        counts[record.status] = counts.get(record.status, 0) + 1
    print(f"{len(run.records)} rows ({run.skipped} unchanged since the last run): "
          + ", ".join(f"{n} {status}" for status, n in sorted(counts.items())))
    if not run.sandboxed:
        print(f"warning: not sandboxed ({run.sandbox})")
    print(f"wrote {run.paths['gradebook']} and {run.paths['summary']}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from adaptive_audit.grading.lms import export_grades
    from adaptive_audit.grading.roster import read_roster, roster_columns

    roster, columns = (), None
    if args.roster is not None:
        roster, columns = read_roster(args.roster), set(roster_columns(args.roster))
    _check_writable_file(args.out, "--out")
    if args.bundles is not None:
        _check_writable_directory(args.bundles, "--bundles")
    done = export_grades(args.graded, args.out, args.format, roster=roster,
                         roster_columns=columns, assignment=args.assignment,
                         assignment_id=args.assignment_id, moodle_id=args.moodle_id,
                         bundles=args.bundles)
    absent = sum(r.status == "no-submission" for r in done.rows)
    print(f"wrote {done.format}: {done.path} ({len(done.rows)} students, {absent} with no "
          f"submission; out of {done.points:g} points)")
    if done.left_out:
        print(f"warning: {len(done.left_out)} graded student(s) not on the roster, left out: "
              + ", ".join(done.left_out[:10]) + (" ..." if len(done.left_out) > 10 else ""))
    if args.bundles is not None:
        each = [p for p in done.bundles if p.name != "moodle_feedback.zip"]
        print(f"wrote {len(each)} feedback zip(s) into {args.bundles}"
              + (" and moodle_feedback.zip with all of them" if len(each) < len(done.bundles)
                 else "")
              + f"; {sum(not r.feedback for r in done.rows)} student(s) have no feedback")
    return 0


#: Third-party modules a command may need, and the extra that installs each.
_EXTRA_OF = {"nbformat": "grading", "nbclient": "grading", "ipykernel": "grading",
             "jupyter_client": "grading", "sympy": "grading", "control": "ports",
             "mathics": "ports", "dask": "cluster", "distributed": "cluster"}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)
        handler = {"simulate": _simulate, "case-study": _case_study,
                   "compare": _compare, "report": _report, "assign": _assign,
                   "grade": _grade, "export": _export}[args.command]
        return handler(args)
    except ValueError as error:
        message = str(error)
        prefix = "" if message.startswith("adaptive-audit") else "adaptive-audit: error: "
        print(prefix + message.replace("\n", " "), file=sys.stderr)
        return 2
    except OSError as error:
        where = f": {error.filename}" if error.filename else ""
        print(f"adaptive-audit: error: {error.strerror or error}{where}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as error:
        extra = _EXTRA_OF.get((error.name or "").split(".")[0])
        if extra is None:
            raise
        print(f"adaptive-audit: error: `{args.command}` needs {error.name}, which is not "
              f'installed: pip install "adaptive-audit[{extra}]"', file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
