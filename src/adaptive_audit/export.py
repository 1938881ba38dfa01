"""Writing results to files: CSV tables, JSON summaries, and atomic replacement.

Every writer here builds the whole file in memory (or in a temporary file beside
the target) and then renames it into place, so an interrupted or failed write
never leaves a half-written file where a good one was.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from adaptive_audit.simulate import Trajectory


__all__ = [
    "TRAJECTORY_COLUMNS",
    "CASE_STUDY_COLUMNS",
    "trajectory_table",
    "case_study_table",
    "case_study_data",
    "write_csv",
    "write_json",
    "write_text_atomically",
    "write_atomically",
]

#: Columns of one trajectory's CSV.
TRAJECTORY_COLUMNS = ("time", "reference", "x", "z", "theta1_hat", "theta2_hat",
                      "commanded_input", "error", "residual", "lyapunov")

#: Columns of the case-study CSV: the lesson's schema (Section 12), shared by the ports.
CASE_STUDY_COLUMNS = ("time", "reference", "x_matched", "x_hidden",
                      "theta1_hat_matched", "theta2_hat_matched",
                      "theta1_hat_hidden", "theta2_hat_hidden",
                      "commanded_input_matched", "commanded_input_hidden")


def trajectory_table(trajectory: Trajectory) -> tuple[tuple[str, ...], np.ndarray]:
    """Return the column names and a ``(n, 10)`` array of one trajectory."""
    t = trajectory
    data = np.column_stack([t.time, t.reference, t.x, t.z, t.theta_hat[:, 0],
                            t.theta_hat[:, 1], t.commanded_input, t.error, t.residual,
                            t.lyapunov])
    return TRAJECTORY_COLUMNS, data


def case_study_table(matched: Trajectory, hidden: Trajectory
                     ) -> tuple[tuple[str, ...], np.ndarray]:
    """Return the lesson's combined table of both scenarios on their common grid."""
    if matched.time.shape != hidden.time.shape or not np.array_equal(matched.time, hidden.time):
        raise ValueError("the matched and hidden trajectories must share one time grid.")
    data = case_study_data(matched.time, matched.reference,
                           *((run.x, run.theta_hat[:, 0], run.theta_hat[:, 1],
                              run.commanded_input) for run in (matched, hidden)))
    return CASE_STUDY_COLUMNS, data


def case_study_data(time: np.ndarray, reference: np.ndarray,
                    matched: Sequence[np.ndarray], hidden: Sequence[np.ndarray]
                    ) -> np.ndarray:
    """The lesson's combined table in the order of :data:`CASE_STUDY_COLUMNS`.

    ``matched`` and ``hidden`` are each ``(x, theta1_hat, theta2_hat, u_c)`` sampled
    on ``time``; the library's case study and the block-diagram port both write it.
    """
    (x_m, t1_m, t2_m, u_m), (x_h, t1_h, t2_h, u_h) = matched, hidden
    return np.column_stack([time, reference, x_m, x_h, t1_m, t2_m, t1_h, t2_h, u_m, u_h])


def write_csv(path: str | Path, columns: Sequence[str], data: np.ndarray) -> Path:
    """Write ``data`` under a header of ``columns``; floats with 17 significant digits."""
    def emit(stream: Any) -> None:
        stream.write(",".join(columns) + "\n")
        np.savetxt(stream, data, delimiter=",", fmt="%.17g")

    return write_atomically(path, emit)


def write_json(path: str | Path, payload: Any) -> Path:
    """Write ``payload`` as indented JSON (no NaN: use ``None`` for missing values)."""
    return write_text_atomically(path, json.dumps(payload, indent=2, allow_nan=False) + "\n")


def write_text_atomically(path: str | Path, text: str) -> Path:
    """Replace ``path`` with ``text`` in one rename."""
    return write_atomically(path, lambda stream: stream.write(text))


def write_atomically(path: str | Path, emit: Callable[[Any], Any], *, binary: bool = False
                     ) -> Path:
    """Call ``emit(stream)`` on a temporary file beside ``path``, then rename it into place.

    If ``emit`` raises, the temporary file is removed and ``path`` is untouched.
    """
    target = Path(path)
    handle, temporary = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.",
                                         suffix=".tmp")
    try:
        mode = "wb" if binary else "w"
        with os.fdopen(handle, mode, **({} if binary else {"encoding": "utf-8",
                                                           "newline": ""})) as stream:
            emit(stream)
        os.chmod(temporary, _file_mode())
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return target


def _file_mode() -> int:
    """The mode ``open()`` would give a new file (mkstemp's own is 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def replace_files(files: Mapping[Path, bytes]) -> None:
    """Write every file to a temporary sibling, then rename them all into place.

    Nothing is replaced unless every file was written; if a write fails, the
    temporary files are removed and every target is as it was.
    """
    staged: list[tuple[str, Path]] = []
    try:
        for target, content in files.items():
            target.parent.mkdir(parents=True, exist_ok=True)
            handle, temporary = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.",
                                                 suffix=".tmp")
            staged.append((temporary, target))
            with os.fdopen(handle, "wb") as stream:
                stream.write(content)
            os.chmod(temporary, _file_mode())
        for temporary, target in staged:
            os.replace(temporary, target)
    finally:
        for temporary, _ in staged:
            if os.path.exists(temporary):
                os.unlink(temporary)


def read_input_text(path: Path, what: str = "file", encoding: str = "utf-8") -> str:
    """Read a user's input file; ``ValueError`` naming the file says what went wrong."""
    try:
        return path.read_text(encoding=encoding)
    except FileNotFoundError:
        raise ValueError(f"{path}: no such {what}.") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"{path}: cannot be read ({error}).") from None
