"""The report's equations, typeset as SVG by matplotlib's mathtext.

WeasyPrint runs no JavaScript and draws no MathML, and the HTML must work offline,
so each equation is drawn once into an SVG whose glyphs are paths (no font
needed) and embedded as a ``data:`` URI in both the HTML and the PDF.
"""

from __future__ import annotations

import base64
import functools
import io
import re

__all__ = ["EQUATIONS", "equation_svg", "equation_data_uri"]

#: Name to mathtext source, with the lesson's section.
EQUATIONS = {
    # Section 4: the model class, the certainty-equivalence law and the adaptation.
    "plant": r"$\dot{x} = \theta^{\top}\phi(x) + u,\qquad \phi(x) = [\,\phi_1(x),\ "
             r"\phi_2(x)\,]^{\top}$",
    "control": r"$u_c = \dot{r} - k\,e - \hat{\theta}^{\top}\phi(x),\qquad e = x - r$",
    "adaptation": r"$\dot{\hat{\theta}} = \Gamma\,\phi(x)\,e$",
    "error": r"$\dot{e} = -k\,e + \tilde{\theta}^{\top}\phi(x) + \Delta,\qquad "
             r"\tilde{\theta} = \theta - \hat{\theta}$",
    "lyapunov": r"$V = \frac{1}{2}e^{2} + \frac{1}{2}\tilde{\theta}^{\top}\Gamma^{-1}"
                r"\tilde{\theta},\qquad \dot{V} = -k\,e^{2} + e\,\Delta$",
    # Section 11: the hidden actuator and the residual it leaves.
    "actuator": r"$\tau\,\dot{z} = -z + u_c,\qquad \dot{x} = \theta^{\top}\phi(x) + z + d(t)$",
    "residual": r"$\Delta = (z - u_c) + d(t) + c\,\psi(x)$",
    # Section 5: Young's inequality, the radius, and its value at the best epsilon.
    "young": r"$\dot{V} \leq -\left(k - \frac{\varepsilon}{2}\right)e^{2} + "
             r"\frac{\bar{\Delta}^{2}}{2\varepsilon} < 0\quad \mathrm{for}\quad |e| > \rho = "
             r"\frac{\bar{\Delta}}{\sqrt{2\varepsilon\,(k - \varepsilon/2)}}$",
    "ultimate_bound": r"$\varepsilon^{*} = k:\qquad \rho = \bar{\Delta}/k$",
}


@functools.cache
def equation_svg(source: str, *, size: float = 13.0) -> str:
    """Return ``source`` (mathtext) drawn as an SVG document.

    Raises
    ------
    ValueError
        If mathtext cannot parse ``source``.
    """
    import matplotlib
    from matplotlib import mathtext
    from matplotlib.font_manager import FontProperties

    buffer = io.BytesIO()
    with matplotlib.rc_context({"mathtext.fontset": "cm", "svg.fonttype": "path"}):
        mathtext.math_to_image(source, buffer, prop=FontProperties(size=size), dpi=72,
                               format="svg")
    # The metadata block holds the drawing date; without it the output is byte-stable.
    return re.sub(r"\s*<metadata>.*?</metadata>", "", buffer.getvalue().decode("utf-8"),
                  flags=re.DOTALL)


def equation_data_uri(name: str) -> str:
    """The ``data:image/svg+xml;base64,...`` URI of :data:`EQUATIONS` entry ``name``."""
    svg = equation_svg(EQUATIONS[name])
    return "data:image/svg+xml;base64," + base64.b64encode(svg.encode()).decode("ascii")
