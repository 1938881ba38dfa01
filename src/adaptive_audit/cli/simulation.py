"""The commands that simulate and report: ``simulate``, ``case-study``, ``compare``,
``report``."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from adaptive_audit.cli.usage import (
    UsageError,
    add_settings,
    check_writable_directory,
    check_writable_file,
)
from adaptive_audit.configuration import Scenario, parse_assignments
from adaptive_audit.report import FORMATS

__all__ = ["add_commands"]

PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def add_commands(commands: Any) -> dict[str, Callable[[argparse.Namespace], int]]:
    """Add the four commands' parsers to ``commands``; return their handlers by name."""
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
    return {"simulate": _simulate, "case-study": _case_study, "compare": _compare,
            "report": _report}


def _simulate(args: argparse.Namespace) -> int:
    from adaptive_audit.experiments import summarize
    from adaptive_audit.export import trajectory_table, write_csv
    from adaptive_audit.simulate import simulate

    config = parse_assignments(args.assignments)
    for path, option, suffixes in ((args.csv, "--csv", ()),
                                   (args.plot, "--plot", PLOT_SUFFIXES)):
        if path is not None:
            check_writable_file(path, option, suffixes)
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
    check_writable_directory(args.out, "--out")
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
    note = " (the Mathics3 port takes about a minute)" if slow else ""
    print(f"running {len(ports)} {noun}{note} ...", file=sys.stderr, flush=True)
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
    check_writable_directory(args.out, "--out")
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

