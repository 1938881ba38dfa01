"""The design-audit report's evidence: every experiment it quotes, run once, cached.

:func:`collect_evidence` runs the experiment suite (:data:`STEPS`) through the
library -- the case study with Section 10's audit of both plants, the tau, Gamma and
k sweeps, the analytic ultimate-bound radius against the simulated error, the
robust modifications, Section 6's failure modes and, when the ports are there, the
four-language comparison -- and returns an :class:`Evidence`: plain JSON data and
the figures as PNG.  The report (:mod:`adaptive_audit.report`) only renders it.
The steps on the case study's plants live in :mod:`~.audit_steps`, the sweeps and
modifications in :mod:`~.sweep_steps`; this module holds the suite, the failure-mode
and port steps, and the cache.

Results are cached in ``cache_dir`` under a key made of the settings and the
code's fingerprint (the library's and the ports' sources and the numerical
libraries' versions), so a rebuild with nothing changed runs no experiment.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import platform
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from adaptive_audit.report.audit_steps import (
    audit_case_study,
    calibrate_and_screen,
    measure_remedies,
    screen_known_causes,
)
from adaptive_audit.report.map_steps import map_tau_and_gain
from adaptive_audit.report.sections import Progress, Section, merge_sections
from adaptive_audit.report.settings import ReportSettings
from adaptive_audit.report.sweep_steps import (
    ROBUST_MODIFICATIONS,
    compare_modifications,
    sweep_gain,
    sweep_gamma,
    sweep_tau,
)

__all__ = ["Evidence", "ExperimentError", "Step", "STEPS", "collect_evidence",
           "code_fingerprint", "cache_key", "Progress", "ROBUST_MODIFICATIONS"]

#: Cache format; bump when the layout of :class:`Evidence` changes.
CACHE_FORMAT = 2

#: Versions that can change a number, recorded and part of the cache key.
_PACKAGES = ("numpy", "scipy", "matplotlib")



class ExperimentError(RuntimeError):
    """An experiment of the suite raised; names the step and the cause."""

    def __init__(self, step: str, cause: BaseException) -> None:
        super().__init__(f"experiment `{step}` failed: {type(cause).__name__}: {cause}")
        self.step = step


@dataclass(frozen=True)
class Evidence:
    """What the report quotes: numbers, tables and figures of one build.

    Attributes
    ----------
    settings : dict
        :meth:`ReportSettings.as_dict` of the run.
    data : dict
        Per section (``plants``, ``sweeps``, ``ultimate_bound``,
        ``modifications``, ``failure_modes``, ``ports``), JSON-ready.
    figures : dict of str to str
        Figure name to base64-encoded PNG.
    meta : dict
        Versions, solver, fingerprint, when the experiments ran and how long.
    """

    settings: dict[str, Any]
    data: dict[str, Any]
    figures: dict[str, str]
    meta: dict[str, Any]

    def to_json(self) -> str:
        return json.dumps({"format": CACHE_FORMAT, **dataclasses.asdict(self)},
                          allow_nan=False, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Evidence:
        payload = json.loads(text)
        if payload.pop("format", None) != CACHE_FORMAT:
            raise ValueError("cache entry of another format")
        return cls(**payload)


def code_fingerprint() -> str:
    """SHA-256 over the package's files (the library, its templates and the ports'
    sources, which are package data) and the numerical libraries' versions."""
    digest = hashlib.sha256()
    root = Path(__file__).resolve().parent.parent  # the package, not only report/
    # the handed-out notebooks and the grader compute nothing the report shows
    skipped = (root / "exercises" / "handout", root / "grading")
    for path in sorted(p for p in root.rglob("*") if p.is_file()
                       and "__pycache__" not in p.parts
                       and not any(p.is_relative_to(s) for s in skipped)):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    for name in _PACKAGES:
        digest.update(f"{name}={metadata.version(name)}".encode())
    return digest.hexdigest()


# -- the steps of their own, and the suite -------------------------------------------------


def _failure_modes(settings: ReportSettings, earlier: Mapping[str, Any],
                   progress: Progress | None = None) -> Section:
    from adaptive_audit.report.failure_table import FAILURE_MODES, measure_failure_modes

    def report(done: int, total: int) -> None:
        if progress is not None:
            progress(f"  row {done}/{total}: {FAILURE_MODES[done - 1].structural_error}")

    return Section({"failure_modes": [row.as_dict()
                                      for row in measure_failure_modes(progress=report)]})


def _ports(settings: ReportSettings, earlier: Mapping[str, Any],
           progress: Progress | None = None) -> Section:
    from adaptive_audit.ports import PORTS, compare_ports, port_configuration, select_ports

    if settings.ports == "none":
        return Section({"ports": {"ran": False, "reason": "not asked for ([report] ports = "
                                                          "\"none\")"}})
    try:
        port_configuration(settings.configuration)
    except ValueError as error:
        return Section({"ports": {"ran": False, "reason": str(error)}})
    ports = PORTS if settings.ports == "auto" else select_ports(list(settings.ports))

    def report(result: Any, done: int, total: int) -> None:
        if progress is not None:
            progress(f"  port {done}/{total}: {result.language}: {result.status} "
                     f"in {result.seconds:.1f} s")

    comparison = compare_ports(settings.configuration, ports, progress=report)
    payload = comparison.as_dict()
    return Section({"ports": {"ran": True, "library": payload["library"],
                              "ports": payload["ports"]}})


@dataclass(frozen=True)
class Step:
    """One experiment of the suite (see :mod:`~adaptive_audit.report.sections`).

    Attributes
    ----------
    name : str
        What the progress lines and an :class:`ExperimentError` call it.
    run : callable
        ``run(settings, earlier) -> Section``; with ``reports_progress``,
        ``run(settings, earlier, progress) -> Section``.
    reports_progress : bool
        Whether ``run`` reports while it runs (a line per screen, row or port, say):
        only the steps that do are handed the callback.
    """

    name: str
    run: Callable[..., Section]
    reports_progress: bool = False

    def __call__(self, settings: ReportSettings, earlier: Mapping[str, Any],
                 progress: Progress | None = None) -> Section:
        """Run the step, handing it ``progress`` if it reports."""
        if self.reports_progress:
            return self.run(settings, earlier, progress)
        return self.run(settings, earlier)


#: The suite, in the report's order.
STEPS: tuple[Step, ...] = (
    Step("case study and audit", audit_case_study),
    Step("monitor calibration and screens", calibrate_and_screen, reports_progress=True),
    Step("plants with known causes", screen_known_causes, reports_progress=True),
    Step("recommended changes, measured", measure_remedies),
    Step("tau sweep", sweep_tau),
    Step("adaptation-gain sweep", sweep_gamma),
    Step("feedback-gain sweep and ultimate bound", sweep_gain),
    Step("robustness map over tau and k", map_tau_and_gain, reports_progress=True),
    Step("robust modifications", compare_modifications),
    Step("failure modes", _failure_modes, reports_progress=True),
    Step("four-language comparison", _ports, reports_progress=True),
)


def _versions() -> dict[str, str]:
    versions = {"adaptive-audit": metadata.version("adaptive-audit"),
                "python": platform.python_version()}
    for name in (*_PACKAGES, "jinja2", "weasyprint"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def _run_suite(settings: ReportSettings, progress: Progress | None, fingerprint: str
               ) -> Evidence:
    sections: list[Section] = []
    memory: dict[str, Any] = {}
    started = time.perf_counter()
    timings = {}
    for index, step in enumerate(STEPS, start=1):
        name = step.name
        if progress is not None:
            progress(f"[{index}/{len(STEPS)}] {name} ...")
        begun = time.perf_counter()
        try:
            section = step(settings, memory, progress)
        except Exception as error:  # any failure of an experiment stops the build
            raise ExperimentError(name, error) from error
        sections.append(section)
        memory.update(section.memory)
        timings[name] = time.perf_counter() - begun
        if progress is not None:
            progress(f"[{index}/{len(STEPS)}] {name}: done in {timings[name]:.1f} s")
    cfg = settings.configuration
    meta = {"versions": _versions(), "fingerprint": fingerprint,
            "solver": {"method": cfg.method, "rtol": cfg.rtol, "atol": cfg.atol,
                       "dt": cfg.dt, "final_time": cfg.final_time},
            "ran_at": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "seconds": time.perf_counter() - started, "timings": timings}
    data, figures = merge_sections(sections)
    return Evidence(settings.as_dict(), data, figures, meta)


def cache_key(settings: ReportSettings, fingerprint: str | None = None) -> str:
    """The cache entry's name: settings and code fingerprint, hashed."""
    text = json.dumps({"settings": settings.as_dict(),
                       "code": fingerprint or code_fingerprint(),
                       "format": CACHE_FORMAT}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def collect_evidence(settings: ReportSettings | None = None, *,
                     cache_dir: str | Path | None = None, fresh: bool = False,
                     progress: Progress | None = None) -> tuple[Evidence, bool]:
    """Run the experiment suite, or load it from the cache.

    Parameters
    ----------
    settings : ReportSettings, optional
        The embedded defaults when omitted.
    cache_dir : path, optional
        Where cached evidence lives; no caching when omitted.
    fresh : bool
        Rerun even when a cache entry matches.
    progress : callable, optional
        Called with one line of text per step started and finished.

    Returns
    -------
    (Evidence, bool)
        The evidence and whether it came from the cache.

    Raises
    ------
    ExperimentError
        If an experiment raises; nothing is cached then.
    """
    chosen = settings or ReportSettings()
    fingerprint = code_fingerprint()
    entry = (Path(cache_dir) / f"evidence-{cache_key(chosen, fingerprint)}.json"
             if cache_dir else None)
    if entry is not None and not fresh and entry.is_file():
        try:
            evidence = Evidence.from_json(entry.read_text(encoding="utf-8"))
        except (ValueError, TypeError, OSError):
            evidence = None  # a damaged or foreign entry: run again and overwrite it
        if evidence is not None:
            if progress is not None:
                progress(f"reusing cached results ({entry.name}); --fresh reruns them")
            return evidence, True
    evidence = _run_suite(chosen, progress, fingerprint)
    if entry is not None:
        from adaptive_audit.export import write_text_atomically

        entry.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomically(entry, evidence.to_json())
        _prune(entry.parent, keep=entry)
    return evidence, False


#: Cache entries kept in one directory (one per settings file and code version).
CACHE_ENTRIES = 8


def _prune(folder: Path, keep: Path) -> None:
    """Delete all but the newest :data:`CACHE_ENTRIES` entries (never ``keep``)."""
    entries = sorted(folder.glob("evidence-*.json"), key=lambda p: p.stat().st_mtime,
                     reverse=True)
    for stale in entries[CACHE_ENTRIES:]:
        if stale != keep:
            stale.unlink(missing_ok=True)
