"""Run the C++, Java, MATLAB/Octave and Wolfram Language ports and compare them (Sections 12-16).

Each port is a program in this package's folders (``cpp/``, ``java/``,
``matlab/``, ``wolfram/``) that integrates the lesson's two plants
and writes the case-study CSV (:data:`adaptive_audit.export.CASE_STUDY_COLUMNS`).
:func:`compare_ports` finds each toolchain, builds and runs each port in a scratch
directory under a time limit, checks its CSV, and compares it with the library
(``solve_ivp``) on the port's own output grid:

* the RMS tracking errors per scenario, from the port's CSV over its finite samples;
* ``max |x_port - x_lib|`` over both scenarios and the samples finite in both;
* the final estimates.

A port whose toolchain is missing is reported as ``missing-toolchain`` (naming the
program); one that fails to build, exits non-zero, times out or writes a bad CSV is
``failed`` with the reason.  Neither is an exception.

The ports model what the lesson's programs model: the ``phi = [x, x^3]`` basis, the
leakage modification, and a disturbance on the hidden plant only.  The library runs
the same experiment for the comparison: the matched plant without a disturbance.
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from adaptive_audit.configuration import Configuration
from adaptive_audit.export import CASE_STUDY_COLUMNS
from adaptive_audit.metrics import rms_tracking_error
from adaptive_audit.simulate import simulate, time_grid

__all__ = ["Port", "PortResult", "Comparison", "PORTS", "PORT_PARAMETERS", "compare_ports",
           "port_configuration", "read_port_csv", "ports_directory", "select_ports"]

#: Configuration names the ports understand, written to their configuration file.
PORT_PARAMETERS = ("dt", "final_time", "theta1", "theta2", "feedback_gain", "gamma1",
                   "gamma2", "actuator_time_constant", "leakage", "state_limit", "x0",
                   "theta1_hat0", "theta2_hat0", "disturbance_amplitude",
                   "disturbance_frequency", "reference_amplitude", "reference_frequency")

# Settings of the library's own model that the ports do not have; they must keep
# their defaults in a comparison.
_LIBRARY_ONLY = ("e_modification", "dead_zone", "projection_bound", "basis",
                 "noise_amplitude", "unmodeled_coefficient")

_STDERR_TAIL = 2000


def ports_directory() -> Path:
    """The ports' sources: package data (``adaptive_audit/ports/<language>/``)."""
    from adaptive_audit.rendering import package_data

    return package_data("ports")


@dataclass(frozen=True)
class Port:
    """How to build and run one port.

    Attributes
    ----------
    language : str
        Name shown in tables.
    programs : tuple of tuple of str
        Required programs; each inner tuple lists alternatives (the first found is used).
    build : callable
        ``build(programs, source_dir, scratch) -> list of argv`` run in ``scratch``.
    run : callable
        ``run(programs, source_dir, scratch, config_file, csv_file) -> argv``.
    timeout : float
        Seconds allowed for build and run together.
    method : str
        The numerical method, for the table.
    step : callable, optional
        ``step(config) -> dt`` when the port integrates with a step of its own (the
        Mathics3 port uses the lesson notebook's ``final_time / 2000``) instead of the
        configuration's ``dt``.
    in_process : callable, optional
        ``in_process(config, csv_file) -> stdout`` for a port run inside Python.
    """

    language: str
    programs: tuple[tuple[str, ...], ...]
    build: Callable[..., list[list[str]]]
    run: Callable[..., list[str]] | None
    timeout: float = 120.0
    method: str = ""
    step: Callable[[Configuration], float] | None = field(default=None, repr=False)
    in_process: Callable[[Configuration, Path], str] | None = field(default=None, repr=False)


@dataclass(frozen=True)
class PortResult:
    """The outcome of one port: status ``ok``, ``missing-toolchain`` or ``failed``.

    ``rms_*`` come from the port's CSV; ``library_rms_*`` are the library's RMS
    errors on the same output grid (the RMS depends on the grid it is sampled on:
    the lesson's Mathematica averages over 4001 points, the other programs over
    20001).  ``data`` holds the port's CSV (columns :data:`CASE_STUDY_COLUMNS`)
    when the comparison was asked to keep it.
    """

    language: str
    status: str
    method: str
    seconds: float
    message: str = ""
    rms_matched: float | None = None
    rms_hidden: float | None = None
    max_abs_diff_x: float | None = None
    theta_hat_final_matched: tuple[float, float] | None = None
    theta_hat_final_hidden: tuple[float, float] | None = None
    samples: int | None = None
    library_rms_matched: float | None = None
    library_rms_hidden: float | None = None
    data: np.ndarray | None = field(default=None, repr=False, compare=False)

    def as_dict(self) -> dict[str, Any]:
        return {"language": self.language, "status": self.status, "method": self.method,
                "rms_matched": self.rms_matched, "rms_hidden": self.rms_hidden,
                "max_abs_diff_x": self.max_abs_diff_x, "seconds": self.seconds,
                "samples": self.samples, "message": self.message,
                "library_rms_matched": self.library_rms_matched,
                "library_rms_hidden": self.library_rms_hidden,
                "theta_hat_final_matched": _listed(self.theta_hat_final_matched),
                "theta_hat_final_hidden": _listed(self.theta_hat_final_hidden)}


def _listed(pair: tuple[float, float] | None) -> list[float] | None:
    return None if pair is None else list(pair)


@dataclass(frozen=True)
class Comparison:
    """All ports against the library under one configuration."""

    config: Configuration
    library_rms_matched: float
    library_rms_hidden: float
    ports: tuple[PortResult, ...]

    def as_dict(self) -> dict[str, Any]:
        return {"parameters": self.config.as_dict(),
                "library": {"method": self.config.method, "rtol": self.config.rtol,
                            "atol": self.config.atol, "rms_matched": self.library_rms_matched,
                            "rms_hidden": self.library_rms_hidden},
                "ports": [p.as_dict() for p in self.ports]}

    def table(self) -> str:
        """A plain-text table of the results."""
        lines = [f"{'port':<36} {'status':<18} {'RMS matched':>12} {'RMS hidden':>12} "
                 f"{'max|dx|':>9} {'seconds':>8}  samples",
                 f"{'library (solve_ivp ' + self.config.method + ')':<36} {'reference':<18} "
                 f"{self.library_rms_matched:>12.6f} {self.library_rms_hidden:>12.6f} "
                 f"{'':>9} {'':>8}"]
        for p in self.ports:
            numbers = (f"{p.rms_matched:>12.6f} {p.rms_hidden:>12.6f} {p.max_abs_diff_x:>9.1e}"
                       if p.status == "ok" else f"{'':>12} {'':>12} {'':>9}")
            samples = f"  {p.samples}" if p.samples else ""
            lines.append(f"{p.language:<36} {p.status:<18} {numbers} {p.seconds:>8.1f}{samples}")
            if p.status != "ok":
                lines.append(f"    {p.message.splitlines()[0] if p.message else ''}")
        return "\n".join(lines)


# -- the ports -----------------------------------------------------------------------------------
def _octave_eval(programs: dict[str, str], source: Path, config: Path, out: Path) -> list[str]:
    call = (f"addpath('{source}'); adaptive_port('--config', '{config}', '--out', '{out}');")
    if Path(programs["octave"]).name == "matlab":
        return [programs["octave"], "-batch", call]
    return [programs["octave"], "--quiet", "--no-history", "--norc", "--eval", call]


def _mathics_eval(programs: dict[str, str], source: Path, config: Path, out: Path) -> list[str]:
    # Mathics3 evaluates -f before -c, so the arguments are set first and the script
    # is loaded with Get.
    script = source / "adaptive_port_rk4.wl"
    code = (f'portArguments = {{"--config", "{config}", "--out", "{out}"}}; '
            f'Get["{script}"]')
    return [programs["mathics"], "-q", "-c", code]


def _block_diagram(config: Configuration, out: Path) -> str:
    from adaptive_audit.export import write_csv
    from adaptive_audit.ports.blockdiagram import simulate_block_diagram

    matched = simulate_block_diagram(config.replace(disturbance_amplitude=0.0), "matched")
    hidden = simulate_block_diagram(config.resolved("hidden"), "hidden")
    data = np.column_stack([matched["time"], matched["r"], matched["x"], hidden["x"],
                            matched["theta1_hat"], matched["theta2_hat"],
                            hidden["theta1_hat"], hidden["theta2_hat"],
                            matched["u_c"], hidden["u_c"]])
    write_csv(out, CASE_STUDY_COLUMNS, data)
    return "\n".join(f"{label} RMS error: {_rms(x, data[:, 1]):.6f}"
                     for label, x in (("Matched-model", data[:, 2]),
                                      ("Hidden-actuator", data[:, 3])))


PORTS: tuple[Port, ...] = (
    Port("C++17", (("g++",),),
         lambda p, src, tmp: [[p["g++"], "-std=c++17", "-O2", "-o", str(tmp / "adaptive_port"),
                               str(src / "cpp" / "adaptive_port.cpp")]],
         lambda p, src, tmp, cfg, out: [str(tmp / "adaptive_port"), "--config", str(cfg),
                                        "--out", str(out)],
         timeout=120.0, method="fixed-step RK4, dt"),
    Port("Java 17", (("javac",), ("java",)),
         lambda p, src, tmp: [[p["javac"], "-d", str(tmp),
                               str(src / "java" / "AdaptivePort.java")]],
         lambda p, src, tmp, cfg, out: [p["java"], "-cp", str(tmp), "AdaptivePort",
                                        "--config", str(cfg), "--out", str(out)],
         timeout=120.0, method="fixed-step RK4, dt"),
    Port("MATLAB/Octave", (("octave-cli", "octave", "matlab"),),
         lambda p, src, tmp: [],
         lambda p, src, tmp, cfg, out: _octave_eval({"octave": p["octave-cli"]},
                                                    src / "matlab", cfg, out),
         timeout=300.0, method="ode45, RelTol 1e-8, AbsTol 1e-10, event"),
    Port("Wolfram Language (Mathics3)", (("mathics",),),
         lambda p, src, tmp: [],
         lambda p, src, tmp, cfg, out: _mathics_eval(p, src / "wolfram", cfg, out),
         timeout=1500.0, method="fixed-step RK4, h = final_time/2000",
         step=lambda cfg: cfg.final_time / 2000),
    Port("Wolfram Language (NDSolve)", (("wolframscript",),),
         lambda p, src, tmp: [],
         lambda p, src, tmp, cfg, out: [p["wolframscript"], "-file",
                                        str(src / "wolfram" / "adaptive_port_ndsolve.wls"),
                                        "--config", str(cfg), "--out", str(out)],
         timeout=600.0, method="NDSolve RK4, MaxStepFraction 1/2000, 4001 points"),
    Port("Block diagram (Simulink-equivalent)", (("python-control",),),
         lambda p, src, tmp: [], None, timeout=600.0,
         method="python-control blocks, RK45, rtol 1e-8", in_process=_block_diagram),
)


def select_ports(prefixes: Sequence[str]) -> tuple[Port, ...]:
    """The ports whose language starts with one of ``prefixes`` (case-insensitive).

    Raises
    ------
    ValueError
        If a prefix matches no port; the message lists the ports.
    """
    chosen = []
    for prefix in prefixes:
        matches = [p for p in PORTS if p.language.lower().startswith(prefix.lower())]
        if not matches:
            names = ", ".join(p.language for p in PORTS)
            raise ValueError(f"no port is named `{prefix}`; the ports are: {names}.")
        chosen += [p for p in matches if p not in chosen]
    return tuple(chosen)


def _find_program(name: str) -> str | None:
    if name == "python-control":
        try:
            import control  # noqa: F401
        except ImportError:
            return None
        return "python-control"
    found = shutil.which(name)
    if found is None:
        # Console scripts of this environment (mathics) when .venv/bin is not on PATH.
        candidate = Path(sys.executable).parent / name
        found = str(candidate) if candidate.is_file() and os.access(candidate, os.X_OK) else None
    return found


# -- configuration and CSV ------------------------------------------------------------------
def port_configuration(config: Configuration) -> str:
    """The ports' configuration file for ``config``: ``name = value`` lines.

    Raises
    ------
    ValueError
        If ``config`` changes a setting the ports do not model.
    """
    default = Configuration()
    for name in _LIBRARY_ONLY:
        if getattr(config, name) != getattr(default, name):
            raise ValueError(f"the ports do not model `{name}`; compare with its default "
                             f"({getattr(default, name)!r}). Settable for ports: "
                             f"{', '.join(PORT_PARAMETERS)}.")
    hidden = config.resolved("hidden")
    lines = ["# written by adaptive-audit compare"]
    lines += [f"{name} = {getattr(hidden, name)!r}" for name in PORT_PARAMETERS]
    return "\n".join(lines) + "\n"


def read_port_csv(path: Path) -> np.ndarray:
    """Read a port's CSV; raise ``ValueError`` naming the first problem."""
    with path.open(newline="", encoding="utf-8") as stream:
        rows = list(csv.reader(stream))
    if not rows:
        raise ValueError(f"{path.name} is empty")
    header = tuple(cell.strip() for cell in rows[0])
    if header != CASE_STUDY_COLUMNS:
        raise ValueError(f"{path.name} has columns {', '.join(header)}; expected "
                         f"{', '.join(CASE_STUDY_COLUMNS)}")
    data = np.empty((len(rows) - 1, len(header)))
    for index, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ValueError(f"{path.name} line {index} has {len(row)} fields; expected "
                             f"{len(header)}")
        for column, cell in enumerate(row):
            try:
                data[index - 2, column] = float(cell)
            except ValueError:
                raise ValueError(f"{path.name} line {index}, column {header[column]}: "
                                 f"{cell.strip()!r} is not a number") from None
    if data.shape[0] < 2:
        raise ValueError(f"{path.name} has fewer than two samples")
    return data


def _rms(x: np.ndarray, reference: np.ndarray) -> float:
    finite = np.isfinite(x)
    return float(np.sqrt(np.mean((x[finite] - reference[finite]) ** 2)))


def _last_finite(values: np.ndarray) -> tuple[float, float]:
    finite = np.flatnonzero(np.all(np.isfinite(values), axis=1))
    row = values[finite[-1]] if finite.size else np.full(2, math.nan)
    return float(row[0]), float(row[1])


# -- running ---------------------------------------------------------------------------------
def _run(argv: list[str], cwd: Path, deadline: float) -> subprocess.CompletedProcess:
    remaining = max(deadline - time.monotonic(), 0.1)
    process = subprocess.Popen(argv, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               stdin=subprocess.DEVNULL, text=True, start_new_session=True)
    try:
        out, err = process.communicate(timeout=remaining)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        raise
    return subprocess.CompletedProcess(argv, process.returncode, out, err)


def _evaluate(port: Port, config: Configuration, library: dict[str, Any]) -> PortResult:
    start = time.monotonic()

    def result(status: str, message: str = "", **values: Any) -> PortResult:
        return PortResult(port.language, status, port.method, time.monotonic() - start,
                          message, **values)

    programs: dict[str, str] = {}
    for alternatives in port.programs:
        found = next(((name, path) for name in alternatives
                      if (path := _find_program(name)) is not None), None)
        if found is None:
            return result("missing-toolchain", f"program not found: {' or '.join(alternatives)}")
        programs[alternatives[0]] = found[1]
    with tempfile.TemporaryDirectory(prefix="adaptive-port-") as scratch_name:
        scratch = Path(scratch_name)
        config_file, csv_file = scratch / "port.cfg", scratch / "port.csv"
        port_config = config if port.step is None else config.replace(dt=port.step(config))
        config_file.write_text(port_configuration(port_config), encoding="utf-8")
        deadline = start + port.timeout
        try:
            if port.in_process is not None:
                stdout = port.in_process(config, csv_file)
            else:
                for argv in port.build(programs, ports_directory(), scratch):
                    done = _run(argv, scratch, deadline)
                    if done.returncode != 0:
                        return result("failed", f"build failed (exit {done.returncode}): "
                                                f"{done.stderr[-_STDERR_TAIL:].strip()}")
                done = _run(port.run(programs, ports_directory(), scratch, config_file,
                                     csv_file), scratch, deadline)
                if done.returncode != 0:
                    return result("failed", f"exited with status {done.returncode}: "
                                            f"{done.stderr[-_STDERR_TAIL:].strip()}")
                stdout = done.stdout
        except subprocess.TimeoutExpired:
            return result("failed", f"timed out after {port.timeout:g} s")
        except Exception as error:  # an in-process port's failure is a result too
            return result("failed", f"{type(error).__name__}: {error}")
        if not csv_file.exists():
            return result("failed", "wrote no CSV")
        try:
            data = read_port_csv(csv_file)
        except ValueError as error:
            return result("failed", str(error))
        return _judge(result, data, stdout, config, library)


def _judge(result: Callable[..., PortResult], data: np.ndarray, stdout: str,
           config: Configuration, library: dict[str, Any]) -> PortResult:
    count = data.shape[0]
    port_grid = np.linspace(0.0, config.final_time, count)
    if not np.allclose(data[:, 0], port_grid, rtol=0, atol=1e-9 * max(config.final_time, 1)):
        return result("failed", "the time column is not linspace(0, final_time, N)")
    lib = library["on_grid"](count)
    rms = {"matched": _rms(data[:, 2], data[:, 1]), "hidden": _rms(data[:, 3], data[:, 1])}
    printed = _printed_rms(stdout)
    for scenario, value in rms.items():
        shown = printed.get(scenario)
        if shown is None:
            return result("failed", f"did not print the {scenario} RMS error line")
        if abs(shown - value) > 6e-7:
            return result("failed", f"printed {scenario} RMS {shown} but its CSV gives "
                                    f"{value:.9f}")
    differences = []
    for column, scenario in ((2, "matched"), (3, "hidden")):
        both = np.isfinite(data[:, column]) & np.isfinite(lib[scenario].x)
        differences.append(float(np.max(np.abs(data[both, column] - lib[scenario].x[both]))))
    return result("ok", "", rms_matched=rms["matched"], rms_hidden=rms["hidden"],
                  max_abs_diff_x=max(differences),
                  theta_hat_final_matched=_last_finite(data[:, 4:6]),
                  theta_hat_final_hidden=_last_finite(data[:, 6:8]), samples=count,
                  library_rms_matched=rms_tracking_error(lib["matched"]),
                  library_rms_hidden=rms_tracking_error(lib["hidden"]),
                  data=data if library["keep_data"] else None)


def _printed_rms(stdout: str) -> dict[str, float]:
    found = {}
    for line in stdout.splitlines():
        for label, scenario in (("Matched-model RMS error:", "matched"),
                                ("Hidden-actuator RMS error:", "hidden")):
            if line.strip().startswith(label):
                # An unreadable number is reported as a missing line by the caller.
                with contextlib.suppress(ValueError):
                    found[scenario] = float(line.split(":", 1)[1])
    return found


def _library_runs(config: Configuration, keep_data: bool) -> dict[str, Any]:
    """The library's runs of the ports' experiment, on any port's grid (cached)."""
    cache: dict[int, dict[str, Any]] = {}
    lock = threading.Lock()
    configs = {"matched": config.replace(disturbance_amplitude=0.0),
               "hidden": config.resolved("hidden")}

    def on_grid(count: int) -> dict[str, Any]:
        with lock:  # ports on the same grid share one library run
            if count not in cache:
                dt = config.final_time / (count - 1)
                cache[count] = {s: simulate(c.replace(dt=dt), s) for s, c in configs.items()}
            return cache[count]

    default = on_grid(time_grid(config).size)
    return {"on_grid": on_grid, "keep_data": keep_data,
            "rms": {s: rms_tracking_error(default[s]) for s in configs}}


def compare_ports(config: Configuration | None = None, ports: Sequence[Port] = PORTS, *,
                  jobs: int | None = None, keep_data: bool = False,
                  progress: Callable[[PortResult, int, int], None] | None = None) -> Comparison:
    """Run every port on ``config`` and compare it with the library.

    Parameters
    ----------
    config : Configuration, optional
        The lesson's defaults when omitted; see :func:`port_configuration` for what
        the ports accept.
    ports : sequence of Port
        Which ports (default: all of :data:`PORTS`).
    jobs : int, optional
        Ports run at once (default: the number of cores).
    keep_data : bool
        Keep each port's CSV table in ``PortResult.data`` (for plots).
    progress : callable, optional
        Called as ``progress(result, done, total)`` as each port finishes.
    """
    cfg = config or Configuration()
    port_configuration(cfg)  # reject unsupported settings before any work
    library = _library_runs(cfg, keep_data)
    results: list[PortResult | None] = [None] * len(ports)
    done = 0
    with ThreadPoolExecutor(max_workers=jobs or os.cpu_count() or 1) as pool:
        futures = {pool.submit(_evaluate, port, cfg, library): i for i, port in enumerate(ports)}
        for future in as_completed(futures):
            index = futures[future]
            results[index] = future.result()
            done += 1
            if progress is not None:
                progress(results[index], done, len(ports))
    return Comparison(cfg, library["rms"]["matched"], library["rms"]["hidden"],
                      tuple(r for r in results if r is not None))
