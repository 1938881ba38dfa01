"""One structural audit: its wall time against the simulation it needs, in the same run.

Audits the lesson's two plants and every tenth plant of the truth screen
(``adaptive_audit.audit.truth``), each from its configuration (simulation included),
best of ``--repeat`` runs.  The baseline is the simulation alone of the same plant over
the same horizon, timed the same way: the ratio says what the audit's analysis adds to
the run it needs.  The budget of one audit is 2 s on the machine the suite is developed
on; the figure in seconds is printed beside the ratio.  Writes
``benchmarks/results/bench_audit.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

from adaptive_audit import Configuration, audit_plant, simulate
from adaptive_audit.audit.truth import load_truth
from adaptive_audit.monitors import audit_horizon

ROOT = Path(__file__).resolve().parent.parent
BUDGET = 2.0


def best_of(repeat: int, work) -> float:
    times = []
    for _ in range(repeat):
        began = time.perf_counter()
        work()
        times.append(time.perf_counter() - began)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    plants = [("lesson matched", Configuration(), "matched"),
              ("lesson hidden", Configuration(), "hidden")]
    plants += [(p.id, p.configuration(), p.scenario) for p in load_truth().plants[::10]]
    audit_plant(Configuration(), "hidden")  # imports and first-call costs, untimed
    rows = []
    for name, config, scenario in plants:
        long = config.replace(final_time=audit_horizon(config))
        audit = best_of(args.repeat, lambda c=config, s=scenario: audit_plant(c, s))
        run = best_of(args.repeat, lambda c=long, s=scenario: simulate(c, s))
        rows.append({"plant": name, "audit_s": audit, "simulate_s": run,
                     "ratio": audit / run, "horizon_s": long.final_time})
        print(f"{name:<22} audit {audit:6.2f} s = {audit / run:5.2f} x its simulation "
              f"({run:.2f} s over {long.final_time:.3g} s)")
    slowest = max(rows, key=lambda r: r["audit_s"])
    print(f"slowest audit {slowest['audit_s']:.2f} s ({slowest['plant']}); budget {BUDGET:g} s: "
          + ("within" if slowest["audit_s"] <= BUDGET else "OVER"))
    result = {"rows": rows, "budget_s": BUDGET, "slowest_s": slowest["audit_s"],
              "median_ratio": sorted(r["ratio"] for r in rows)[len(rows) // 2],
              "python": platform.python_version(), "cores": os.cpu_count(),
              "machine": platform.machine(), "date": time.strftime("%Y-%m-%d")}
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_audit.json").write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
