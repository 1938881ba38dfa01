"""The report's equations as SVG."""

from __future__ import annotations

import base64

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
    source = EQUATIONS["lyapunov"]
    assert equation_svg.__wrapped__(source) == equation_svg.__wrapped__(source)


def test_bad_mathtext_is_a_value_error():
    with pytest.raises(ValueError):
        equation_svg(r"$\frac{1$")
