"""The truth screen: the audit on plants whose cause is known by construction.

The plants and the verdicts that count as right are in the package's
``screen_truth.json``, written from each plant's construction alone
(``tools/write_screen_truth.py`` in the source tree states the rules: what makes a
lag, a term, a disturbance or noise material).  The screen served the audit's
development: the rules were written before its first run, and the file's history
(its commits) records every change of a rule since.  This module reads the
file and never writes it.  :func:`screen_truth` audits every plant and judges each
verdict against the plant's rules; :class:`TruthScreen` holds the rows and the
confusion matrix (cause against verdict).

A plant in a *grey* zone (a cause between immaterial and material) is audited and
reported, and judged against nothing.  A plant marked not *separable* is one of the
cases that online data cannot decide (Section 8: an input at a harmonic of a
one-frequency reference, a basis the reference does not excite, a lag with
``theta = 0``): "inconclusive" is right there, and the screen reports it apart.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import Any

from adaptive_audit.audit.findings import Verdict
from adaptive_audit.audit.plant import audit_plant
from adaptive_audit.audit.thresholds import AuditThresholds
from adaptive_audit.configuration import Configuration

__all__ = ["TRUTH_FILE", "TruthFile", "TruthPlant", "TruthRow", "TruthScreen", "load_truth",
           "judge", "screen_truth"]

#: The truth file, inside the package.
TRUTH_FILE = "screen_truth.json"

#: Plants audited together, one chunk of the work.
_CHUNK = 10


@dataclass(frozen=True)
class TruthPlant:
    """One plant of the truth screen, as the truth file declares it.

    ``accept`` is ``"any"`` (a grey plant) or the rules that make a verdict right:
    each a mapping with ``verdict``, ``must_fail`` and ``may_fail``.
    """

    id: str
    group: str
    scenario: str
    changes: dict[str, Any]
    causes: dict[str, str]
    separable: bool
    note: str
    accept: str | tuple[dict[str, Any], ...]

    def configuration(self) -> Configuration:
        changes = dict(self.changes)
        changes["basis"] = tuple(changes.get("basis", ("x", "x^3")))
        return Configuration(**changes)

    @property
    def cause(self) -> str:
        """The row of the confusion matrix: what is wrong, with how much of it."""
        if not self.causes:
            return "nothing"
        return " + ".join(f"{name} ({grade})" for name, grade in sorted(self.causes.items()))


@dataclass(frozen=True)
class TruthFile:
    """The truth file: its seed, its materiality levels [x/s] and rules, its plants."""

    seed: int
    material: float
    immaterial: float
    rules: dict[str, str]
    plants: tuple[TruthPlant, ...]


@dataclass(frozen=True)
class TruthRow:
    """What the audit concluded for one plant, and whether that is right."""

    plant: TruthPlant
    conclusion: Verdict | None
    failed_assumptions: tuple[int, ...]
    right: bool | None
    verdict: str
    error: str | None
    seconds: float


@dataclass(frozen=True)
class TruthScreen:
    """Every plant's row, with the confusion matrix and the shares of right verdicts."""

    truth: TruthFile
    rows: tuple[TruthRow, ...]

    def confusion(self) -> dict[tuple[str, str], dict[str, int]]:
        """(group, cause with its grade) -> verdict -> number of plants, in the file's
        order of groups."""
        matrix: dict[tuple[str, str], dict[str, int]] = {}
        for row in self.rows:
            name = row.conclusion.value if row.conclusion else "error"
            cell = matrix.setdefault((row.plant.group, row.plant.cause), {})
            cell[name] = cell.get(name, 0) + 1
        return matrix

    def judged(self, group: str | None = None) -> tuple[TruthRow, ...]:
        """The rows judged (not grey), of ``group`` or of every group."""
        return tuple(r for r in self.rows if r.right is not None
                     and (group is None or r.plant.group == group))

    def right_share(self, group: str | None = None) -> float:
        """The share of judged rows whose verdict is right (NaN when none is judged)."""
        rows = self.judged(group)
        return sum(bool(r.right) for r in rows) / len(rows) if rows else float("nan")

    @property
    def errors(self) -> tuple[TruthRow, ...]:
        """The rows where the audit raised."""
        return tuple(r for r in self.rows if r.error is not None)

    @property
    def wrong(self) -> tuple[TruthRow, ...]:
        return tuple(r for r in self.rows if r.right is False)


def load_truth(path: str | Path | None = None) -> TruthFile:
    """Read the truth file (its plants in the file's order): the package's, or ``path``
    (another screen written by the same generator, e.g. with another seed)."""
    source = (files("adaptive_audit.audit") / TRUTH_FILE) if path is None else Path(path)
    text = source.read_text(encoding="utf-8")
    document = json.loads(text)
    plants = tuple(TruthPlant(
        p["id"], p["group"], p["scenario"], p["changes"], p["causes"], p["separable"],
        p["note"], p["accept"] if p["accept"] == "any" else tuple(p["accept"]))
        for p in document["plants"])
    return TruthFile(int(document["seed"]), float(document["material"]),
                     float(document["immaterial"]), dict(document["rules"]), plants)


def judge(plant: TruthPlant, conclusion: Verdict, failed: tuple[int, ...]) -> bool | None:
    """Whether a verdict is right for ``plant`` by its rules (None for a grey plant).

    Right when one rule has the same verdict and ``must_fail <= failed <= must_fail |
    may_fail``.
    """
    if plant.accept == "any":
        return None
    named = set(failed)
    for rule in plant.accept:
        must = set(rule["must_fail"])
        if conclusion.value == rule["verdict"] and must <= named <= must | set(
                rule["may_fail"]):
            return True
    return False


def _audit_plants(plants: tuple[TruthPlant, ...],
                  thresholds: AuditThresholds | None) -> list[TruthRow]:
    """Audit and judge ``plants`` one after another (one chunk of :func:`screen_truth`)."""
    rows = []
    for plant in plants:
        began = time.perf_counter()
        try:
            audit = audit_plant(plant.configuration(), plant.scenario, thresholds=thresholds)
        except Exception as error:  # a crash is a result of the screen, reported per plant
            rows.append(TruthRow(plant, None, (), False, "",
                                 f"{type(error).__name__}: {error}",
                                 time.perf_counter() - began))
        else:
            rows.append(TruthRow(plant, audit.conclusion, audit.failed_assumptions,
                                 judge(plant, audit.conclusion, audit.failed_assumptions),
                                 audit.verdict, None, time.perf_counter() - began))
    return rows


def screen_truth(thresholds: AuditThresholds | None = None,
                 plants: tuple[TruthPlant, ...] | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 workers: int | None = None,
                 truth: TruthFile | None = None) -> TruthScreen:
    """Audit every plant of the truth file and judge each verdict.

    Parameters
    ----------
    thresholds : AuditThresholds, optional
        What the audit judges against (its defaults when omitted).
    plants : tuple of TruthPlant, optional
        A subset of the file's plants (all of them when omitted).
    progress : callable, optional
        Called as ``progress(done, total)`` as plants are audited.
    workers : int, optional
        Local processes to audit on (one, in this process, when omitted); each
        plant's verdict is the same either way.
    truth : TruthFile, optional
        Another truth file (:func:`load_truth` with a path); the package's when
        omitted.

    Returns
    -------
    TruthScreen
        A plant whose audit raises is a row with its error and no verdict, counted
        as wrong.
    """
    from adaptive_audit.parallel import run_chunks

    truth = load_truth() if truth is None else truth
    chosen = truth.plants if plants is None else plants
    size = max(1, min(_CHUNK, len(chosen)))
    chunks = [chosen[i:i + size] for i in range(0, len(chosen), size)]
    results = run_chunks(_audit_plants, chunks, workers=workers, progress=progress,
                         thresholds=thresholds)
    return TruthScreen(truth, tuple(row for rows in results for row in rows))
