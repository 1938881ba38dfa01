"""The notebooks' stored outputs do not depend on which CPU kernels numpy, libm and
OpenBLAS run.

numpy picks its SIMD loops by CPU at import (``NPY_DISABLE_CPU_FEATURES`` narrows the
choice), glibc's libm its FMA or generic code (``GLIBC_TUNABLES``), and OpenBLAS its
kernels and threads (``OPENBLAS_CORETYPE``, ``OPENBLAS_NUM_THREADS``), so the last bits
of a float differ between machines.  A stored output may show only what survives that:
numbers rounded to what the text reads, and quantities that are zero up to rounding
shown as a bound.  This module executes every committed notebook with these choices
moved away from this machine's own and compares the outputs with the stored ones, as
nbval does in the normal run.  The normal run keeps the machine's settings.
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

#: OpenBLAS kernels to force, by machine, tried in turn until one differs from the
#: machine's own choice (the oldest kernels of each family: any CPU runs them).
OTHER_KERNELS = {"x86_64": ("Prescott", "Sandybridge"), "AMD64": ("Prescott", "Sandybridge"),
                 "aarch64": ("ARMV8", "CORTEXA53"), "arm64": ("ARMV8", "CORTEXA53")}

#: glibc's libm picks FMA and AVX2 variants of sin, cos, exp, pow... by CPU too, and
#: they round differently from the generic code: this tunable takes them away.
GLIBC_HWCAPS = "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX"

#: Printed by a child interpreter: the numpy SIMD targets it runs, the OpenBLAS kernels
#: its libraries (numpy's and scipy's) chose, whether the CPU has FMA, and a digest of
#: libm's sin and exp over a grid (which changes when libm runs other code).
_PROBE = """
import hashlib, json
import numpy, scipy.linalg, threadpoolctl
try:
    from numpy._core import _multiarray_umath as m
except ImportError:  # numpy 1
    from numpy.core import _multiarray_umath as m
grid = numpy.linspace(-30.0, 30.0, 200001)
print(json.dumps({
    "dispatched": [d for d in m.__cpu_dispatch__ if m.__cpu_features__.get(d)],
    "fma": bool(m.__cpu_features__.get("FMA3")),
    "blas": sorted({i["filepath"]: i.get("architecture") for i in
                    threadpoolctl.threadpool_info() if i["internal_api"] == "openblas"}.items()),
    "libm": hashlib.sha256(numpy.sin(grid).tobytes() + numpy.exp(grid).tobytes()).hexdigest(),
}))
"""


def _probe(environment: dict[str, str]) -> dict:
    result = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                            env=environment, timeout=120, check=True)
    return json.loads(result.stdout)


def narrowed_environment(own: dict, kernel: str) -> dict[str, str]:
    """This process's environment with numpy's dispatched SIMD targets disabled, glibc's
    libm on its generic code, one OpenBLAS thread, and OpenBLAS held to ``kernel``.

    ``own`` is what :func:`_probe` read in this process's environment."""
    environment = {**os.environ, "OPENBLAS_CORETYPE": kernel, "OPENBLAS_NUM_THREADS": "1",
                   "GLIBC_TUNABLES": GLIBC_HWCAPS}
    environment.pop("NPY_ENABLE_CPU_FEATURES", None)  # numpy refuses both at once
    if own["dispatched"]:
        environment["NPY_DISABLE_CPU_FEATURES"] = " ".join(own["dispatched"])
    return environment


def _moved(own: dict, moved: dict) -> bool:
    """Whether every OpenBLAS library runs another kernel than it chose by itself."""
    return [path for path, _ in own["blas"]] == [path for path, _ in moved["blas"]] and all(
        before != after for (_, before), (_, after) in zip(own["blas"], moved["blas"],
                                                           strict=True))


@pytest.fixture(scope="module")
def narrowed() -> dict[str, str]:
    own = _probe(dict(os.environ))
    if not own["blas"]:
        pytest.skip("numpy and scipy use no OpenBLAS here (Accelerate or MKL): its kernel "
                    "cannot be moved")
    kernels = OTHER_KERNELS.get(platform.machine())
    if kernels is None:
        pytest.skip(f"no other OpenBLAS kernel is known for {platform.machine()!r}")
    for kernel in kernels:
        environment = narrowed_environment(own, kernel)
        moved = _probe(environment)
        if _moved(own, moved):
            break
    else:
        pytest.fail(f"none of the kernels {kernels} moved OpenBLAS away from {own['blas']}")
    # the narrowing took effect: no dispatched target is left, and where glibc's libm
    # has FMA code to leave (a CPU with FMA) it runs other code
    assert moved["dispatched"] == [], moved
    if own["fma"] and platform.libc_ver()[0] == "glibc":
        assert moved["libm"] != own["libm"], "GLIBC_TUNABLES did not change libm's code"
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
    """The check can fail: a notebook that prints a BLAS product and libm's sines to their
    last bit, executed here, no longer matches under the narrowed kernels (with the
    lessons' own sanitizers); the same numbers rounded to what a sentence reads still do."""
    import nbformat
    from nbclient import NotebookClient

    setup = ("import numpy as np\n"
             "a = np.random.default_rng(0).standard_normal((2001, 6))\n"
             "product, sines = a.T @ a, np.sin(np.linspace(-30, 30, 2001))")
    shown = {"blas": "print(repr((product * 1e6).tolist()))",
             "libm": "print(repr((sines * 1e6).tolist()))",
             "rounded": "print(np.array2string(product, precision=6), f'{sines.sum():.6g}')"}
    for name, cell in shown.items():
        notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(setup),
                                                   nbformat.v4.new_code_cell(cell)])
        NotebookClient(notebook, timeout=120, kernel_name="python3").execute()
        nbformat.write(notebook, tmp_path / f"{name}.ipynb")
    assert run_nbval(["blas.ipynb"], narrowed, tmp_path).returncode == 1
    if "GLIBC_TUNABLES" in narrowed and platform.libc_ver()[0] == "glibc" and \
            _probe(dict(os.environ))["fma"]:
        assert run_nbval(["libm.ipynb"], narrowed, tmp_path).returncode == 1
    assert run_nbval(["rounded.ipynb"], narrowed, tmp_path).returncode == 0


@pytest.mark.slow
def test_stored_outputs_hold_under_other_cpu_kernels(narrowed):
    """Every lesson and solution notebook, executed with numpy's SIMD dispatch narrowed
    and another OpenBLAS kernel, prints exactly its stored outputs (nbval, strict)."""
    result = run_nbval(["lessons", "solutions"], narrowed, ROOT)
    tail = "\n".join(result.stdout.splitlines()[-60:])
    assert result.returncode == 0, (
        "stored outputs differ under other CPU kernels "
        f"(NPY_DISABLE_CPU_FEATURES={narrowed.get('NPY_DISABLE_CPU_FEATURES', '')!r}, "
        f"OPENBLAS_CORETYPE={narrowed['OPENBLAS_CORETYPE']!r}, "
        f"GLIBC_TUNABLES={narrowed['GLIBC_TUNABLES']!r}):\n{tail}\n{result.stderr[-2000:]}")
