"""Fresh virtual environments for the tests that install the wheel as a user would."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
from pathlib import Path

__all__ = ["install_wheel"]


def install_wheel(wheel: Path, venv: Path) -> Path:
    """Install ``wheel`` offline into a new environment at ``venv``; its python.

    The environment has no pip and borrows its third-party dependencies from the
    running environment through a ``.pth`` file, so nothing is downloaded and only
    the wheel itself is installed.
    """
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True,
                   timeout=120)
    python = venv / "bin" / "python"
    purelib = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig."
                                   "get_paths()['purelib'])"], capture_output=True,
                                  text=True, check=True).stdout.strip())
    (purelib / "_lent_dependencies.pth").write_text(f"{sysconfig.get_paths()['purelib']}\n")
    install = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install",
                              "--quiet", "--no-deps", "--no-index", str(wheel)],
                             capture_output=True, text=True, timeout=600)
    assert install.returncode == 0, install.stderr[-2000:]
    return python
