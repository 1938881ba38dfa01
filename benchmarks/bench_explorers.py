"""Speed of the lessons' explorers: one slider move, headless, against the 100 ms goal.

For each explorer (notebooks 02, 03, 04, 09) and a few slider values, time

* ``update``: what a slider move costs in the notebook: :meth:`Explorer.update`
  (re-simulate, set the new data into the figure's artists) plus the PNG render that
  the display handle sends;
* its parts: the computation alone (the simulation and its metrics) and the render
  alone;
* the baseline, measured in the same run: the same move done by re-creating the
  explorer's figure from scratch (a new figure, new axes and artists) and rendering it.

Each figure is the median over the values (three repeats each), as wall-clock and as
process CPU time: on a machine shared with other work the wall time includes waiting
for a core, and the CPU time is what the move itself costs.  The Rohrs explorer keeps
its runs; its moves are timed on values not visited before (a revisit is a render only).

Run ``python benchmarks/bench_explorers.py``; results go to stdout and to
``benchmarks/results/bench_explorers.json``.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from adaptive_audit.explorers import (
    case_study_explorer,
    lyapunov_explorer,
    residuals_explorer,
    rohrs_explorer,
)
from adaptive_audit.explorers import rohrs as rohrs_module

GOAL = 0.100  # s per slider move

#: Slider moves per explorer (each a fresh value).
MOVES = {
    "02 lyapunov": (lyapunov_explorer, [{"feedback_gain": 6.0}, {"gamma1": 20.0},
                                        {"gamma2": 5.0}, {"feedback_gain": 1.5}]),
    "03 residuals": (residuals_explorer, [{"leakage": 0.5}, {"feedback_gain": 5.0},
                                          {"projection_bound": 1.5},
                                          {"disturbance_amplitude": 0.2}]),
    "04 rohrs": (rohrs_explorer, [{"frequency": 5.0}, {"frequency": 10.0}, {"leakage": 0.5},
                                  {"amplitude": 1.0}]),
    "09 case study": (case_study_explorer, [{"plant": "matched"}, {"feedback_gain": 8.0},
                                            {"disturbance_amplitude": 0.0},
                                            {"actuator_time_constant": 0.05}]),
}


def timed(action) -> tuple[float, float]:
    wall, cpu = time.perf_counter(), time.process_time()
    action()
    return time.perf_counter() - wall, time.process_time() - cpu


def measure(factory, moves, repeats: int = 3) -> dict[str, dict[str, float]]:
    explorer = factory()
    explorer.png()  # the first figure, and the imports, before timing
    samples: dict[str, list[tuple[float, float]]] = {"update": [], "compute": [], "render": [],
                                                      "baseline": []}
    for move in moves:
        for _ in range(repeats):
            rohrs_module._run.cache_clear()  # a fresh value each time
            samples["update"].append(timed(lambda m=move: (explorer.update(**m),
                                                           explorer.png())))
            rohrs_module._run.cache_clear()
            values = explorer.checked(**move)
            samples["compute"].append(timed(lambda v=values: explorer._compute(v)))
            samples["render"].append(timed(explorer.png))

            def rebuild(m=move) -> None:
                fresh = factory()
                fresh._values = fresh.checked(**m)
                fresh.png()

            rohrs_module._run.cache_clear()
            samples["baseline"].append(timed(rebuild))
            explorer.update(**{name: explorer.control(name).value for name in move})
    return {part: {"wall": statistics.median(w for w, _ in pairs),
                   "cpu": statistics.median(c for _, c in pairs)}
            for part, pairs in samples.items()}


def main() -> int:
    results = {}
    print(f"goal: a slider move (simulate + update the artists + render the PNG) "
          f"<= {GOAL * 1000:.0f} ms")
    print(f"{'explorer':<14} {'move wall':>10} {'move cpu':>9} {'compute':>8} {'render':>7} "
          f"{'rebuild':>8} {'vs rebuild':>10}  goal")
    for name, (factory, moves) in MOVES.items():
        parts = measure(factory, moves)
        results[name] = parts
        move, rebuild = parts["update"], parts["baseline"]
        print(f"{name:<14} {move['wall'] * 1e3:>8.0f}ms {move['cpu'] * 1e3:>7.0f}ms "
              f"{parts['compute']['cpu'] * 1e3:>6.0f}ms {parts['render']['cpu'] * 1e3:>5.0f}ms "
              f"{rebuild['cpu'] * 1e3:>6.0f}ms {rebuild['cpu'] / move['cpu']:>9.1f}x  "
              f"{'met' if move['cpu'] <= GOAL else 'missed'} (cpu)")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"(compute, render, rebuild: CPU medians; load average {load:.1f} on "
          f"{os.cpu_count()} cores)")
    out = Path(__file__).resolve().parent / "results" / "bench_explorers.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"goal_s": GOAL, "load_average": load,
                               "python": platform.python_version(),
                               "matplotlib": matplotlib.__version__,
                               "explorers": results}, indent=2) + "\n")
    print(f"wrote {out.relative_to(Path.cwd()) if out.is_relative_to(Path.cwd()) else out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
