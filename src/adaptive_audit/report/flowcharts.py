"""The lesson's two flowcharts (Sections 3 and 10) as data, drawn with matplotlib.

The lesson gives them as Mermaid diagrams. Here they are drawn to ordinary figures
(PNG in a notebook, SVG or PDF in a report), which need no JavaScript and show
offline in Jupyter, in exported HTML and in print.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["Flowchart", "HIDDEN_ASSUMPTIONS", "AUDIT_SEQUENCE", "draw_flowchart"]


@dataclass(frozen=True)
class Flowchart:
    """Boxes on a vertical chain, plus side boxes, joined by arrows.

    Attributes
    ----------
    title : str
    chain : tuple of (key, label)
        The main sequence, top to bottom, each box pointing to the next.
    side : tuple of (key, label)
        Boxes drawn to the right of the chain.
    branches : tuple of (from_key, to_key)
        Extra arrows (from chain boxes to side boxes).
    """

    title: str
    chain: tuple[tuple[str, str], ...]
    side: tuple[tuple[str, str], ...] = ()
    branches: tuple[tuple[str, str], ...] = ()


#: Section 3: the structural assumptions hidden inside a nonlinear adaptive design.
HIDDEN_ASSUMPTIONS = Flowchart(
    "Section 3: structural assumptions behind a Lyapunov adaptive design",
    chain=(("P", "Nonlinear plant"), ("A", "Known state and input channels"),
           ("B", "Known relative degree"), ("C", "Known nonzero control direction"),
           ("D", "Uncertainty has matched\nor recursive structure"),
           ("E", "Unknown terms admit\na usable parameterization"),
           ("F", "Internal dynamics are\nstable or stabilizable"),
           ("G", "Signals remain in\nthe validity region"),
           ("H", "Lyapunov adaptive design is justified")),
    side=(("X", "If false: redesign\nmodel and sensing"),),
    branches=(("B", "X"), ("C", "X"), ("D", "X"), ("E", "X"), ("F", "X")),
)

#: Section 10: the audit to perform before designing an adaptive controller.
AUDIT_SEQUENCE = Flowchart(
    "Section 10: structural audit before designing an adaptive controller",
    chain=(("S", "Define measured output and control objective"),
           ("R", "Determine relative degree and hidden dynamics"),
           ("G", "Verify input gain is nonzero and its direction is known"),
           ("U", "Classify uncertainty: matched, recursive, unmatched, dynamic"),
           ("P", "Test parameterization: linear, monotone, bounded approximation"),
           ("Z", "Check zero dynamics and state availability"),
           ("V", "State the validity region and residual bounds"),
           ("C", "Choose adaptive and robust modifications"),
           ("T", "Stress test noise, delay, saturation, and unmodeled poles"),
           ("Q", "Accept proof domain or revise the model class")),
)


def draw_flowchart(chart: Flowchart, ax: Any, *, highlight: dict[str, str] | None = None) -> Any:
    """Draw ``chart`` on ``ax`` and return it.

    ``highlight`` maps box keys to face colours (for instance, audit results).
    """
    highlight = highlight or {}
    step, width = 1.0, 3.6
    positions = {key: (0.0, -i * step) for i, (key, _) in enumerate(chart.chain)}
    middle = -(len(chart.chain) - 1) * step / 2
    for j, (key, _) in enumerate(chart.side):
        positions[key] = (width + 0.8, middle - j * 1.5 * step)
    labels = dict(chart.chain) | dict(chart.side)
    ax.set_xlim(-width / 2 - 0.6, width + 2.6 if chart.side else width / 2 + 0.6)
    ax.set_ylim(-(len(chart.chain) - 1) * step - 0.7, 0.7)
    ax.set_title(chart.title, fontsize=10)
    ax.axis("off")
    boxes = {}
    for key, (x, y) in positions.items():
        boxes[key] = ax.text(x, y, labels[key], ha="center", va="center", fontsize=9,
                             bbox={"boxstyle": "round,pad=0.4",
                                   "facecolor": highlight.get(key, "#eef3fb"),
                                   "edgecolor": "#35598f"})
    arrow = {"arrowstyle": "-|>", "color": "#35598f", "shrinkA": 14, "shrinkB": 14}
    for (a, _), (b, _) in zip(chart.chain, chart.chain[1:]):
        ax.annotate("", xy=positions[b], xytext=positions[a], arrowprops=arrow)
    if chart.branches:
        # From the chain box's right edge to the side box's left edge, measured on the
        # drawn boxes, so that every exit visibly leaves its own box.
        renderer = ax.figure.canvas.get_renderer()
        to_data = ax.transData.inverted()

        def edges(key: str) -> tuple[float, float]:
            boxes[key].draw(renderer)
            extent = boxes[key].get_bbox_patch().get_window_extent(renderer)
            (left, _), (right, _) = to_data.transform([[extent.x0, extent.y0],
                                                       [extent.x1, extent.y1]])
            return float(left), float(right)

        for a, b in chart.branches:
            source = (edges(a)[1], positions[a][1])
            target = (edges(b)[0], positions[b][1])
            ax.annotate("", xy=target, xytext=source,
                        arrowprops=arrow | {"color": "#b5523b", "shrinkA": 1, "shrinkB": 1})
    return ax
