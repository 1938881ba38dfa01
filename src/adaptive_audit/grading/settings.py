"""The limits of one grading run."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

__all__ = ["GradeSettings"]


@dataclass(frozen=True)
class GradeSettings:
    """Limits of one grading run.

    Attributes
    ----------
    jobs : int
        Submissions graded at once.
    timeout : float
        Wall-clock limit of one submission, all its notebooks together [s] (kernel
        starts included).
    cell_timeout : float
        Per-cell time limit [s].
    memory_mb : int
        Memory of one submission's kernel, all its processes together (a cgroup), or
        of each process where no cgroup can be made [MiB].
    processes : int
        Processes and threads one submission's kernel may have at once.
    tmpfs_mb : int
        The kernel's writable space (a tmpfs, counted in its memory) [MiB].
    pdf : bool
        Also write each feedback as PDF.
    reveal : bool
        Show each failed check's expected value in the feedback (after the deadline;
        without it, feedback never contains one).
    """

    jobs: int = field(default_factory=lambda: os.cpu_count() or 1)
    timeout: float = 600.0
    cell_timeout: float = 120.0
    memory_mb: int = 4096
    processes: int = 128
    tmpfs_mb: int = 512
    pdf: bool = True
    reveal: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.jobs, int) or not 1 <= self.jobs <= 256:
            raise ValueError(f"--jobs {self.jobs!r}: must be a whole number from 1 to 256.")
        for name in ("timeout", "cell_timeout"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 < value < 1e6):
                raise ValueError(f"--{name.replace('_', '-')} {value!r}: must be a number of "
                                 "seconds above 0.")
        if not isinstance(self.memory_mb, int) or self.memory_mb < 256:
            raise ValueError(f"--memory {self.memory_mb!r}: must be at least 256 (MiB).")
        if not isinstance(self.processes, int) or self.processes < 16:
            raise ValueError(f"--processes {self.processes!r}: must be at least 16.")
        if not isinstance(self.tmpfs_mb, int) or not 16 <= self.tmpfs_mb <= self.memory_mb:
            raise ValueError(f"--tmpfs {self.tmpfs_mb!r}: must be from 16 MiB to the memory "
                             "limit.")

