"""Speed of the simulation library, as ratios against baselines timed in the same run.

1. The case study (both scenarios, T = 20 s) through :func:`run_case_study`, against
   a plain Python fixed-step RK4 loop written like the lesson's script (Section 12).
2. A sweep over N values of the actuator time constant through the batch API
   (:func:`sweep`), against a loop of N single :func:`simulate` runs that computes
   the same metrics.

Run ``python benchmarks/bench_simulate.py`` (``--configs 100`` for a quicker run).
Results go to stdout and to ``benchmarks/results/bench_simulate.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from pathlib import Path

import numpy as np
import scipy

from adaptive_audit import (
    Configuration,
    rms_tracking_error,
    run_case_study,
    simulate,
    sweep,
)


def lesson_style_rk4(hidden: bool, cfg: Configuration) -> float:
    """The lesson's loop: numpy state, a Python RK4 step per dt; returns the RMS error."""
    def dynamics(t: float, state: np.ndarray) -> np.ndarray:
        x, z, a, b = state
        r, r_dot = 0.6 * math.sin(0.5 * t), 0.3 * math.cos(0.5 * t)
        e = x - r
        u = -a * x - b * x**3 + r_dot - cfg.feedback_gain * e
        da, db = cfg.gamma1 * x * e, cfg.gamma2 * x**3 * e
        if hidden:
            return np.array([cfg.theta1 * x + cfg.theta2 * x**3 + z + 0.08 * math.sin(4 * t),
                             (u - z) / cfg.actuator_time_constant, da, db])
        return np.array([cfg.theta1 * x + cfg.theta2 * x**3 + u, 0.0, da, db])

    dt, count = cfg.dt, cfg.sample_count
    state = np.array([cfg.x0, 0.0, 0.0, 0.0])
    errors = np.empty(count)
    for i in range(count):
        t = i * dt
        errors[i] = state[0] - 0.6 * math.sin(0.5 * t)
        k1 = dynamics(t, state)
        k2 = dynamics(t + dt / 2, state + dt / 2 * k1)
        k3 = dynamics(t + dt / 2, state + dt / 2 * k2)
        k4 = dynamics(t + dt, state + dt * k3)
        state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return float(np.sqrt(np.mean(errors**2)))


def best_of(repeats: int, work) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = work()
        times.append(time.perf_counter() - start)
    return min(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", type=int, default=1000, help="sweep size (default 1000)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats of the case study")
    args = parser.parse_args()
    cfg = Configuration()

    print("case study, both scenarios, T = 20 s, dt = 1e-3 ...", flush=True)
    library_s, case = best_of(args.repeats, lambda: run_case_study(cfg))
    baseline_s, baseline_rms = best_of(
        args.repeats, lambda: (lesson_style_rk4(False, cfg), lesson_style_rk4(True, cfg)))
    library_rms = tuple(rms_tracking_error(t) for t in (case.matched, case.hidden))
    print(f"  library (solve_ivp DOP853):   {library_s:8.3f} s   RMS {library_rms[0]:.6f} "
          f"{library_rms[1]:.6f}")
    print(f"  lesson-style Python RK4 loop: {baseline_s:8.3f} s   RMS {baseline_rms[0]:.6f} "
          f"{baseline_rms[1]:.6f}")
    print(f"  speed-up: {baseline_s / library_s:.1f}x")

    taus = np.linspace(0.02, 0.5, args.configs)
    configs = [cfg.replace(actuator_time_constant=float(tau)) for tau in taus]
    print(f"sweep of {args.configs} actuator time constants, hidden plant ...", flush=True)
    start = time.perf_counter()
    batch = sweep(configs, "hidden")
    batch_s = time.perf_counter() - start
    print(f"  batch API:             {batch_s:8.2f} s", flush=True)
    start = time.perf_counter()
    loop_rms = []
    for index, member in enumerate(configs):
        loop_rms.append(rms_tracking_error(simulate(member, "hidden")))
        if (index + 1) % max(1, args.configs // 10) == 0:
            print(f"    loop: {index + 1}/{args.configs}", flush=True)
    loop_s = time.perf_counter() - start
    agreement = float(np.max(np.abs(np.asarray(loop_rms) - batch.rms_error)))
    print(f"  loop of single runs:   {loop_s:8.2f} s")
    print(f"  speed-up: {loop_s / batch_s:.1f}x   max |RMS difference| {agreement:.1e}")

    out = Path(__file__).with_name("results")
    out.mkdir(exist_ok=True)
    record = {
        "machine": {"python": platform.python_version(), "numpy": np.__version__,
                    "scipy": scipy.__version__, "processor": platform.processor(),
                    "cores": __import__("os").cpu_count()},
        "case_study": {"library_s": library_s, "lesson_rk4_s": baseline_s,
                       "speedup": baseline_s / library_s},
        "sweep": {"configs": args.configs, "batch_s": batch_s, "loop_s": loop_s,
                  "speedup": loop_s / batch_s, "max_rms_difference": agreement},
    }
    (out / "bench_simulate.json").write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
