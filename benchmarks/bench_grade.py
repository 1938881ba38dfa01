"""Grading throughput: 50 submissions at ``--jobs 1`` against ``--jobs 2``, same run.

Each submission is the solved ``12_more_problems`` notebook (problems 7-9, with a
simulation and two audits), graded in its own sandboxed kernel.  Both runs use a
fresh output directory, so nothing is skipped.  Results go to stdout and
``benchmarks/results/bench_grade.json``.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import nbformat

from adaptive_audit.grading.grader import GradeSettings, grade_submissions

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--submissions", type=int, default=50)
    args = parser.parse_args()
    solved = nbformat.read(ROOT / "solutions" / "12_more_problems.ipynb", as_version=4)
    solved.cells = [c for c in solved.cells if "hidden-check" not in c.metadata.get("tags", [])]
    result = {"submissions": args.submissions, "python": platform.python_version()}
    with tempfile.TemporaryDirectory() as work:
        subs = Path(work) / "subs"
        subs.mkdir()
        for n in range(args.submissions):
            nbformat.write(solved, subs / f"student{n:03d}.ipynb")
        for jobs in (1, 2):
            started = time.perf_counter()
            run = grade_submissions(subs, Path(work) / f"out{jobs}",
                                    GradeSettings(jobs=jobs, pdf=False))
            seconds = time.perf_counter() - started
            assert run.skipped == 0 and all(r.status == "graded" for r in run.records)
            result[f"jobs{jobs}_seconds"] = seconds
            result[f"jobs{jobs}_per_minute"] = 60 * args.submissions / seconds
            result["sandboxed"] = run.sandboxed
            print(f"--jobs {jobs}: {seconds:.1f} s, {result[f'jobs{jobs}_per_minute']:.1f} "
                  "submissions per minute")
    result["speedup"] = result["jobs1_seconds"] / result["jobs2_seconds"]
    print(f"speedup: {result['speedup']:.2f}x")
    folder = ROOT / "benchmarks" / "results"
    folder.mkdir(exist_ok=True)
    (folder / "bench_grade.json").write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
