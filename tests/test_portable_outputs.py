"""The notebooks' stored outputs do not depend on which CPU kernels numpy and OpenBLAS run.

numpy picks its SIMD loops by CPU at import (``NPY_DISABLE_CPU_FEATURES`` narrows the
choice) and OpenBLAS its kernels (``OPENBLAS_CORETYPE`` overrides them), so the last
bits of a float differ between machines.  A stored output may show only what survives
that: numbers rounded to what the text reads, and quantities that are zero up to
rounding shown as a bound.  This module executes every committed notebook with both
choices moved away from this machine's own and compares the outputs with the stored
ones, as nbval does in the normal run.  The normal run keeps the machine's settings.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: An OpenBLAS kernel to force, by machine, and a second one where the first is the
#: machine's own setting already (the oldest kernels of each family: any CPU runs them).
OTHER_KERNELS = {"x86_64": ("Prescott", "Sandybridge"), "AMD64": ("Prescott", "Sandybridge"),
                 "aarch64": ("ARMV8", "CORTEXA53"), "arm64": ("ARMV8", "CORTEXA53")}

#: Printed by a child interpreter: the numpy SIMD targets it runs and the OpenBLAS
#: kernels its libraries (numpy's and scipy's) chose.
_PROBE = """
import json
import numpy, scipy.linalg, threadpoolctl
from numpy._core import _multiarray_umath as m
print(json.dumps({
    "dispatched": [d for d in m.__cpu_dispatch__ if m.__cpu_features__.get(d)],
    "blas": sorted({i["filepath"]: i.get("architecture") for i in
                    threadpoolctl.threadpool_info() if i["internal_api"] == "openblas"}.items()),
}))
"""


def _probe(environment: dict[str, str]) -> dict:
    result = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                            env=environment, timeout=120, check=True)
    return json.loads(result.stdout)


def narrowed_environment(own: dict) -> dict[str, str]:
    """This process's environment with numpy's dispatched SIMD targets disabled and
    OpenBLAS held to another kernel than ``own`` (what :func:`_probe` read by default)."""
    kernels = OTHER_KERNELS.get(platform.machine())
    if kernels is None:
        pytest.skip(f"no other OpenBLAS kernel is known for {platform.machine()!r}")
    if not own["blas"]:
        pytest.fail("neither numpy nor scipy reports an OpenBLAS library to move")
    kernel = next(k for k in kernels if k.upper() != os.environ.get("OPENBLAS_CORETYPE",
                                                                       "").upper())
    environment = {**os.environ, "OPENBLAS_CORETYPE": kernel}
    if own["dispatched"]:
        environment["NPY_DISABLE_CPU_FEATURES"] = " ".join(own["dispatched"])
    return environment


@pytest.fixture(scope="module")
def narrowed() -> dict[str, str]:
    own = _probe(dict(os.environ))
    environment = narrowed_environment(own)
    moved = _probe(environment)
    # the narrowing took effect: no dispatched target is left, and every OpenBLAS
    # library runs a kernel other than the one it chose by itself
    assert moved["dispatched"] == [], moved
    for (path, before), (same_path, after) in zip(own["blas"], moved["blas"], strict=True):
        assert path == same_path and before != after, (own, moved)
    return environment


def run_nbval(paths: list[str], environment: dict[str, str], cwd: Path,
              sanitizers: Path | None = ROOT / "lessons" / "sanitize.cfg"
              ) -> subprocess.CompletedProcess:
    """nbval over ``paths`` (strict: every output compared) in ``environment``."""
    command = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-p", "no:xdist",
               "-o", "addopts=", "-q", "--nbval", "--nbval-current-env",
               *([f"--nbval-sanitize-with={sanitizers}"] if sanitizers else []), *paths]
    return subprocess.run(command, capture_output=True, text=True, env=environment,
                          cwd=cwd, timeout=1800)


def test_a_cpu_dependent_output_is_caught(narrowed, tmp_path):
    """The check can fail: a notebook that prints a BLAS product to its last bit,
    executed here, no longer matches when OpenBLAS runs another kernel; the same
    product rounded to what a sentence reads still does."""
    import nbformat
    from nbclient import NotebookClient

    setup = ("import numpy as np\n"
             "a = np.random.default_rng(0).standard_normal((2001, 6))\n"
             "product = (a.T @ a)[1, 2]")
    for name, shown in (("bits", "print(repr(float(product)))"),
                        ("rounded", "print(f'{product:.6g}')")):
        notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(setup),
                                                   nbformat.v4.new_code_cell(shown)])
        NotebookClient(notebook, timeout=120, kernel_name="python3").execute()
        nbformat.write(notebook, tmp_path / f"{name}.ipynb")
    assert run_nbval(["bits.ipynb"], narrowed, tmp_path, None).returncode == 1
    assert run_nbval(["rounded.ipynb"], narrowed, tmp_path, None).returncode == 0


@pytest.mark.slow
def test_stored_outputs_hold_under_other_cpu_kernels(narrowed):
    """Every lesson and solution notebook, executed with numpy's SIMD dispatch narrowed
    and another OpenBLAS kernel, prints exactly its stored outputs (nbval, strict)."""
    result = run_nbval(["lessons", "solutions"], narrowed, ROOT)
    tail = "\n".join(result.stdout.splitlines()[-60:])
    assert result.returncode == 0, (
        "stored outputs differ under other CPU kernels "
        f"(NPY_DISABLE_CPU_FEATURES={narrowed.get('NPY_DISABLE_CPU_FEATURES', '')!r}, "
        f"OPENBLAS_CORETYPE={narrowed['OPENBLAS_CORETYPE']!r}):\n{tail}\n{result.stderr[-2000:]}")
