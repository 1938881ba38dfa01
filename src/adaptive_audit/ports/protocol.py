"""What a port reads and writes: its configuration file, its CSV and its printed RMS lines.

A port takes ``name = value`` lines (:func:`port_configuration`, the names in
:data:`PORT_PARAMETERS`), writes the case-study CSV with the lesson's columns
(:data:`adaptive_audit.export.CASE_STUDY_COLUMNS`, read back by
:func:`read_port_csv`) and prints the RMS errors as the lesson does
(:func:`printed_rms`).
"""

from __future__ import annotations

import contextlib
import csv
from pathlib import Path

import numpy as np

from adaptive_audit.configuration import Configuration
from adaptive_audit.export import CASE_STUDY_COLUMNS

__all__ = ["PORT_PARAMETERS", "ports_directory", "port_configuration", "read_port_csv",
           "printed_rms"]

#: Configuration names the ports understand, written to their configuration file.
PORT_PARAMETERS = ("dt", "final_time", "theta1", "theta2", "feedback_gain", "gamma1",
                   "gamma2", "actuator_time_constant", "leakage", "state_limit", "x0",
                   "theta1_hat0", "theta2_hat0", "disturbance_amplitude",
                   "disturbance_frequency", "reference_amplitude", "reference_frequency")

# Settings of the library's own model that the ports do not have; they must keep
# their defaults in a comparison.
_LIBRARY_ONLY = ("e_modification", "dead_zone", "projection_bound", "basis",
                 "noise_amplitude", "unmodeled_coefficient")


def ports_directory() -> Path:
    """The ports' sources: package data (``adaptive_audit/ports/<language>/``)."""
    from adaptive_audit.rendering import package_data

    return package_data("ports")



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



def printed_rms(stdout: str) -> dict[str, float]:
    found = {}
    for line in stdout.splitlines():
        for label, scenario in (("Matched-model RMS error:", "matched"),
                                ("Hidden-actuator RMS error:", "hidden")):
            if line.strip().startswith(label):
                # An unreadable number is reported as a missing line by the caller.
                with contextlib.suppress(ValueError):
                    found[scenario] = float(line.split(":", 1)[1])
    return found
