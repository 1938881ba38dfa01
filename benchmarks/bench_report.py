"""Build time of the design-audit report: a cold build against a cached rebuild.

The cold build runs the whole experiment suite (``--fresh``); the rebuild with
nothing changed reuses the cached evidence and only renders the HTML and PDF.
Both are timed in the same run, three times each, and the median is reported
with the ratio.  The ports are left out by default (their compile and run times
depend on the toolchains installed); ``--ports auto`` includes them.

Run ``python benchmarks/bench_report.py``; results go to stdout and to
``benchmarks/results/bench_report.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

from adaptive_audit.report import build_report
from adaptive_audit.report.settings import ReportSettings


def timed(**kwargs) -> tuple[float, bool]:
    started = time.perf_counter()
    build = build_report(**kwargs)
    return time.perf_counter() - started, build.cached


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ports", default="none", choices=("none", "auto"))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    settings = dataclasses.replace(ReportSettings(), ports=args.ports)
    cold, warm = [], []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(args.repeat):
            seconds, cached = timed(settings=settings, out=out, fresh=True)
            assert not cached
            cold.append(seconds)
            seconds, cached = timed(settings=settings, out=out)
            assert cached
            warm.append(seconds)
    result = {"cold_seconds": statistics.median(cold), "cached_seconds": statistics.median(warm),
              "cold_runs": cold, "cached_runs": warm, "ports": args.ports,
              "python": platform.python_version(), "machine": platform.machine()}
    result["speedup"] = result["cold_seconds"] / result["cached_seconds"]
    print(f"cold build (experiments + HTML + PDF): {result['cold_seconds']:.1f} s")
    print(f"cached rebuild (HTML + PDF only):      {result['cached_seconds']:.1f} s")
    print(f"ratio: {result['speedup']:.1f}x")
    folder = Path(__file__).parent / "results"
    folder.mkdir(exist_ok=True)
    (folder / "bench_report.json").write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
