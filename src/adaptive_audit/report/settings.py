"""What the design-audit report runs: the configuration, thresholds, sweeps and ports.

:class:`ReportSettings` holds everything that changes the report's numbers, so
its :meth:`~ReportSettings.as_dict` (with the code's fingerprint) keys the cache.
An instructor's variant is a TOML file read by :func:`load_report_settings`::

    [configuration]            # any Configuration field
    theta1 = 1.2
    actuator_time_constant = 0.08

    [thresholds]               # any AuditThresholds field
    unexplained_residual = 0.05

    [sweeps]                   # the swept values
    actuator_time_constant = [0.01, 0.05, 0.1]
    gamma_scale = [0.5, 1, 2]
    feedback_gain = [1, 3, 9]

    [report]
    ports = "auto"             # "auto", "none", or a list such as ["c++", "java"]
    variants = 20              # randomized plants in the calibration and in each screen

Every error names the key and what is allowed, in one line.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from adaptive_audit.audit import AuditThresholds
from adaptive_audit.configuration import Configuration

__all__ = ["ReportSettings", "load_report_settings", "settings_from_mapping",
           "SECTIONS", "SWEEP_KEYS"]

#: The tables a settings file may have.
SECTIONS = ("configuration", "thresholds", "sweeps", "report")

#: ``[sweeps]`` key to the :class:`ReportSettings` field it sets.
SWEEP_KEYS = {"actuator_time_constant": "tau_values", "gamma_scale": "gamma_scales",
              "feedback_gain": "feedback_gains"}

#: The largest number of values one sweep may have (each is a 20 s simulation).
MAX_SWEEP_VALUES = 50

#: Cells per axis of the report's robustness map: 0 (no map) or 2 to this many.
MAX_MAP_RESOLUTION = 200

#: Randomized plants in the monitors' calibration and in each screen: at most.
MAX_VARIANTS = 1000


@dataclass(frozen=True)
class ReportSettings:
    """Everything that changes the report's numbers.

    Attributes
    ----------
    configuration : Configuration
        The plant, controller and run audited (both scenarios).
    thresholds : AuditThresholds
        The limits the audit judges against.
    tau_values : tuple of float
        Actuator time constants [s] of the tau sweep (hidden plant).
    gamma_scales : tuple of float
        Factors on ``(gamma1, gamma2)`` of the adaptation-gain sweep.
    feedback_gains : tuple of float
        Values of ``k`` of the feedback-gain sweep and the ultimate-bound table.
    map_resolution : int
        Cells per axis of the (tau, k) robustness map (``[sweeps] map_resolution``):
        100 gives 10^4 closed loops; 0 leaves the map out.
    ports : str or tuple of str
        ``"auto"`` runs every port whose toolchain is installed, ``"none"`` none,
        a tuple of name prefixes only those.
    variants : int
        Randomized matched plants the monitors' thresholds are calibrated on, and
        randomized plants in each of the four screens (``[report] variants``).  A new
        matched plant drawn the same way exceeds a calibrated threshold with
        probability at most ``1 / (variants + 1)`` (averaged over calibrations).
    truth_screen : bool
        Whether to audit the plants with known causes of the package's truth file
        (``[report] truth_screen``; about a minute).  Their verdicts depend on the
        thresholds only, not on the configuration.
    """

    configuration: Configuration = field(default_factory=Configuration)
    thresholds: AuditThresholds = field(default_factory=AuditThresholds)
    tau_values: tuple[float, ...] = (0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3)
    gamma_scales: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
    feedback_gains: tuple[float, ...] = (1.0, 2.0, 3.0, 5.0, 8.0, 12.0)
    map_resolution: int = 100
    ports: str | tuple[str, ...] = "auto"
    variants: int = 20
    truth_screen: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.truth_screen, bool):
            raise ValueError(f"[report] truth_screen = {self.truth_screen!r}: allowed are true "
                             "and false.")
        count = self.variants
        if isinstance(count, bool) or not isinstance(count, int) or \
                not 2 <= count <= MAX_VARIANTS:
            raise ValueError(f"[report] variants = {count!r}: allowed is a whole number from 2 "
                             f"to {MAX_VARIANTS}.")
        for key, name in SWEEP_KEYS.items():
            values = getattr(self, name)
            _check_sweep(key, values)
        size = self.map_resolution
        if isinstance(size, bool) or not isinstance(size, int) or size == 1 or \
                not 0 <= size <= MAX_MAP_RESOLUTION:
            raise ValueError(f"[sweeps] map_resolution = {size!r}: allowed are 0 (no map) or a "
                             f"whole number from 2 to {MAX_MAP_RESOLUTION}.")
        if isinstance(self.ports, str):
            if self.ports not in ("auto", "none"):
                raise ValueError(f"[report] ports = {self.ports!r}: allowed are \"auto\", "
                                 "\"none\" or a list of port names.")
        elif not self.ports or not all(isinstance(p, str) and p for p in self.ports):
            raise ValueError(f"[report] ports = {list(self.ports)!r}: give a non-empty list of "
                             "port names, \"auto\" or \"none\".")
        if self.ports not in ("auto", "none"):
            from adaptive_audit.ports import select_ports

            try:
                select_ports(list(self.ports))
            except ValueError as error:
                raise ValueError(f"[report] ports: {error}") from None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form, in the layout of the TOML file."""
        return {"configuration": self.configuration.as_dict(),
                "thresholds": dataclasses.asdict(self.thresholds),
                "sweeps": {**{key: list(getattr(self, name))
                              for key, name in SWEEP_KEYS.items()},
                           "map_resolution": self.map_resolution},
                "report": {"ports": self.ports if isinstance(self.ports, str)
                           else list(self.ports), "variants": self.variants,
                           "truth_screen": self.truth_screen}}


def _check_sweep(key: str, values: Any) -> None:
    where = f"[sweeps] {key}"
    if not isinstance(values, tuple) or not values:
        raise ValueError(f"{where}: give a non-empty list of positive numbers.")
    if len(values) > MAX_SWEEP_VALUES:
        raise ValueError(f"{where}: {len(values)} values; at most {MAX_SWEEP_VALUES} allowed.")
    for value in values:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value) or value <= 0:
            raise ValueError(f"{where}: {value!r} is not allowed; every value must be a "
                             "positive number.")


def _table(document: Mapping[str, Any], name: str) -> dict[str, Any]:
    table = document.get(name, {})
    if not isinstance(table, dict):
        raise ValueError(f"`{name}` must be a table ([{name}]); got {type(table).__name__}.")
    return table


def settings_from_mapping(document: Mapping[str, Any]) -> ReportSettings:
    """Build :class:`ReportSettings` from a parsed TOML document.

    Raises
    ------
    ValueError
        Naming the first unknown section or key, or the bad value.
    """
    unknown = sorted(set(document) - set(SECTIONS))
    if unknown:
        raise ValueError(f"unknown section [{unknown[0]}]; allowed: "
                         + ", ".join(f"[{s}]" for s in SECTIONS) + ".")
    config_table = _table(document, "configuration")
    values = dict(config_table)
    if isinstance(values.get("basis"), list):
        values["basis"] = tuple(values["basis"])
    try:
        configuration = Configuration.from_mapping(values)
    except (TypeError, ValueError) as error:
        raise ValueError(f"[configuration] {error}") from None

    threshold_table = _table(document, "thresholds")
    allowed = [f.name for f in fields(AuditThresholds)]
    for key in threshold_table:
        if key not in allowed:
            raise ValueError(f"[thresholds] unknown key `{key}`; allowed: {', '.join(allowed)}.")
    try:
        thresholds = AuditThresholds(**threshold_table)
    except ValueError as error:
        raise ValueError(f"[thresholds] {error}") from None

    sweeps: dict[str, Any] = {}
    for key, value in _table(document, "sweeps").items():
        if key == "map_resolution":
            sweeps[key] = value
            continue
        if key not in SWEEP_KEYS:
            raise ValueError(f"[sweeps] unknown key `{key}`; allowed: "
                             f"{', '.join(SWEEP_KEYS)}, map_resolution.")
        if not isinstance(value, list):
            raise ValueError(f"[sweeps] {key} = {value!r}: give a list of positive numbers.")
        sweeps[SWEEP_KEYS[key]] = tuple(value)

    report_table = _table(document, "report")
    for key in report_table:
        if key not in ("ports", "variants", "truth_screen"):
            raise ValueError(f"[report] unknown key `{key}`; allowed: ports, variants, "
                             "truth_screen.")
    ports = report_table.get("ports", "auto")
    if isinstance(ports, list):
        ports = tuple(ports)
    elif not isinstance(ports, str):
        raise ValueError(f"[report] ports = {ports!r}: allowed are \"auto\", \"none\" or a "
                         "list of port names.")
    variants = report_table.get("variants", ReportSettings.variants)
    truth = report_table.get("truth_screen", ReportSettings.truth_screen)
    return ReportSettings(configuration=configuration, thresholds=thresholds, ports=ports,
                          variants=variants, truth_screen=truth, **sweeps)


def load_report_settings(path: str | Path | None) -> ReportSettings:
    """Read a TOML settings file; ``None`` gives the embedded defaults.

    Raises
    ------
    ValueError
        For a missing or unreadable file, invalid TOML, or a bad key or value; the
        message starts with the file name.
    """
    if path is None:
        return ReportSettings()
    from adaptive_audit.export import read_input_text

    source = Path(path)
    text = read_input_text(source)
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{source}: not valid TOML ({error}).") from None
    try:
        return settings_from_mapping(document)
    except ValueError as error:
        raise ValueError(f"{source}: {error}") from None
