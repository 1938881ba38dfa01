"""The report's equations as SVG."""

from __future__ import annotations

import base64
import subprocess
import sys

import pytest

from adaptive_audit.report.equations import EQUATIONS, equation_data_uri, equation_svg


@pytest.mark.parametrize("name", sorted(EQUATIONS))
def test_every_equation_is_an_offline_svg(name):
    svg = equation_svg(EQUATIONS[name])
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    assert "<path" in svg and "<text" not in svg  # glyphs drawn as paths: no font needed
    assert "<metadata>" not in svg and "<image" not in svg
    uri = equation_data_uri(name)
    assert base64.b64decode(uri.split(",", 1)[1]).decode() == svg


def test_svg_is_byte_stable():
    """A rebuilt report changes nothing: the same SVG bytes in another process (which
    matplotlib's default random clip-path ids and date metadata would break)."""
    source = EQUATIONS["lyapunov"]
    here = equation_svg.__wrapped__(source)
    code = ("import sys; from adaptive_audit.report.equations import equation_svg; "
            "sys.stdout.write(equation_svg.__wrapped__(sys.argv[1]))")
    there = subprocess.run([sys.executable, "-c", code, source], capture_output=True,
                           text=True, check=True, timeout=120).stdout
    assert there == here and "<dc:date>" not in here


def test_bad_mathtext_is_a_value_error():
    with pytest.raises(ValueError):
        equation_svg(r"$\frac{1$")
