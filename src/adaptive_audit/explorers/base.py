"""The explorer: controls, a computation, and one figure whose artists are updated in place.

An :class:`Explorer` is what a lesson's "change a parameter and watch" cell shows.
It holds

* its controls (:class:`Control` sliders and :class:`Choice` menus), each with the
  range it accepts;
* ``compute(values) -> result``: the experiment at those values, from the library's
  public functions;
* ``draw(figure, result) -> artists``: the figure's axes and artists, created once;
* ``redraw(artists, result)``: new data set into the same artists;
* the prompt that opens it ("Predict ..., then check ...").

The figure is a plain :class:`matplotlib.figure.Figure` on the Agg canvas, not a
pyplot figure, so a notebook's inline backend does not show it a second time.
:meth:`Explorer.show` displays it as a PNG with a display id and replaces that PNG
on every change, so the same code runs in JupyterLab, classic Notebook, VS Code and
nbclient, and an executed notebook keeps the initial figure as an ordinary image (an
exported HTML page shows it without a kernel).  The sliders use
``continuous_update=False``: a change is sent when the handle is released or a key is
pressed, which is the debounce (one update per move, not one per pixel dragged).
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

__all__ = ["Control", "Choice", "Explorer", "EXTRA_NOTE", "fit_limits"]

#: What :meth:`Explorer.show` prints when ipywidgets is missing.
EXTRA_NOTE = ("The sliders need ipywidgets (pip install 'ipywidgets>=8,<9', or the "
              "package's `explore` or `student` extra); this is the figure at the initial "
              "values.")


@dataclass(frozen=True)
class Control:
    """A numeric control: a slider over ``[low, high]`` in steps of ``step``.

    Parameters
    ----------
    name : str
        The keyword :meth:`Explorer.update` takes (a Python identifier).
    label : str
        What the slider shows beside it.
    low, high, step : float
        The range and the slider's step.
    value : float
        The initial value.
    unit : str
        Shown after the label, e.g. ``"s"``.
    """

    name: str
    label: str
    low: float
    high: float
    step: float
    value: float
    unit: str = ""

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"control name `{self.name}` must be a Python identifier.")
        numbers = (self.low, self.high, self.step, self.value)
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in numbers):
            raise ValueError(f"control `{self.name}`: low, high, step and value must be finite "
                             "numbers.")
        if not (self.low < self.high and self.step > 0):
            raise ValueError(f"control `{self.name}` needs low < high and step > 0.")
        self.check(self.value)

    @property
    def allowed(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        return f"a number from {self.low:g} to {self.high:g}{unit}"

    def check(self, value: Any) -> float:
        """Return ``value`` as a float, or raise a one-line ``ValueError`` naming the control."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value) or not self.low <= value <= self.high:
            raise ValueError(f"`{self.name}` ({self.label}) must be {self.allowed}; "
                             f"got {value!r}.")
        return float(value)


@dataclass(frozen=True)
class Choice:
    """A control with named options (a menu), e.g. which plant the controller drives."""

    name: str
    label: str
    options: tuple[str, ...]
    value: str

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"control name `{self.name}` must be a Python identifier.")
        if len(self.options) < 2:
            raise ValueError(f"choice `{self.name}` needs at least two options.")
        self.check(self.value)

    @property
    def allowed(self) -> str:
        return "one of " + ", ".join(repr(o) for o in self.options)

    def check(self, value: Any) -> str:
        """Return ``value``, or raise a one-line ``ValueError`` naming the control."""
        if value not in self.options:
            raise ValueError(f"`{self.name}` ({self.label}) must be {self.allowed}; "
                             f"got {value!r}.")
        return str(value)


class Explorer:
    """One lesson's interactive experiment: controls, one figure, in-place updates.

    Parameters
    ----------
    title : str
        What the explorer shows, one line.
    prompt : str
        The "predict, then check" text (Markdown) that opens it.
    controls : sequence of Control or Choice
        In display order.
    compute : callable
        ``compute(values) -> result`` for a mapping of every control's value.
    draw : callable
        ``draw(figure, result) -> artists``: creates the axes and artists once.
    redraw : callable
        ``redraw(artists, result)``: sets the new result's data into them.
    figsize : (float, float)
        Figure size [inches]; ``dpi`` its resolution.

    Examples
    --------
    >>> from adaptive_audit.explorers import lyapunov_explorer
    >>> explorer = lyapunov_explorer()
    >>> explorer.update(feedback_gain=6.0)["feedback_gain"]
    6.0
    """

    def __init__(self, title: str, prompt: str, controls: tuple[Control | Choice, ...],
                 compute: Callable[[Mapping[str, Any]], Any],
                 draw: Callable[[Figure, Any], Any], redraw: Callable[[Any, Any], None], *,
                 figsize: tuple[float, float] = (9.0, 5.0), dpi: int = 80) -> None:
        names = [c.name for c in controls]
        if len(set(names)) != len(names):
            raise ValueError(f"control names must be distinct; got {names}.")
        self.title = title
        self.prompt = prompt
        self.controls = tuple(controls)
        self._compute, self._draw, self._redraw = compute, draw, redraw
        self._figsize, self._dpi = figsize, dpi
        self._values: dict[str, Any] = {c.name: c.value for c in controls}
        self._figure: Figure | None = None
        self._artists: Any = None
        self._result: Any = None
        self._handle: Any = None
        self._widgets: dict[str, Any] = {}
        self._background: Any = None
        self._background_key: Any = None

    # -- state ---------------------------------------------------------------------
    @property
    def values(self) -> dict[str, Any]:
        """The controls' current values."""
        return dict(self._values)

    def control(self, name: str) -> Control | Choice:
        for c in self.controls:
            if c.name == name:
                return c
        raise ValueError(f"unknown control `{name}`; this explorer has: "
                         f"{', '.join(c.name for c in self.controls)}.")

    def checked(self, **values: Any) -> dict[str, Any]:
        """The current values with ``values`` applied, each checked against its range."""
        merged = dict(self._values)
        for name, value in values.items():
            merged[name] = self.control(name).check(value)
        return merged

    # -- the figure ----------------------------------------------------------------
    def figure(self) -> Figure:
        """The figure at the current values (created, and computed, on first use)."""
        if self._figure is None:
            fig = Figure(figsize=self._figsize, dpi=self._dpi)
            FigureCanvasAgg(fig)
            self._result = self._compute(self.values)
            self._artists = self._draw(fig, self._result)
            self._figure = fig
        return self._figure

    @property
    def artists(self) -> Any:
        """What ``draw`` returned: the figure's artists (``.dynamic`` are those that change)."""
        self.figure()
        return self._artists

    @property
    def result(self) -> Any:
        """What ``compute`` returned for the current values."""
        self.figure()
        return self._result

    def update(self, **values: Any) -> dict[str, Any]:
        """Set some controls, recompute, and update the figure's artists in place.

        Returns the values used.  When the explorer is shown, the displayed image
        is replaced too.

        Raises
        ------
        ValueError
            If a name is not a control, or a value is outside its control's range
            (one line naming the control and what it allows).
        """
        merged = self.checked(**values)
        self.figure()
        result = self._compute(merged)
        self._redraw(self._artists, result)
        self._values, self._result = merged, result
        if self._handle is not None:
            self._handle.update(self.image())
        return self.values

    def png(self) -> bytes:
        """The figure rendered as PNG, what the notebook shows.

        The static part (axes, ticks, labels, legends, fixed lines) is drawn once and
        kept; while the axes' limits stay the same, a render restores it and draws
        only the artists that change (``artists.dynamic``).  Text is most of a full
        draw's cost, so this is what keeps a slider move short.
        """
        from PIL import Image as PILImage

        fig = self.figure()
        canvas = fig.canvas
        dynamic = list(getattr(self.artists, "dynamic", ()))
        key = _layout_key(fig)
        if self._background is None or key != self._background_key or not dynamic:
            for artist in dynamic:
                artist.set_animated(True)
            canvas.draw()  # everything but the animated artists
            self._background = canvas.copy_from_bbox(fig.bbox)
            self._background_key = key
        else:
            canvas.restore_region(self._background)
        for artist in dynamic:
            if artist.get_visible():
                fig.draw_artist(artist)
        buffer = io.BytesIO()
        PILImage.fromarray(np.asarray(canvas.buffer_rgba())).save(
            buffer, format="png", compress_level=3)
        return buffer.getvalue()

    def image(self) -> Any:
        """The figure as an ``IPython.display.Image`` (PNG)."""
        from IPython.display import Image

        return Image(data=self.png(), format="png")

    # -- the notebook view -----------------------------------------------------------
    def widgets(self) -> Any:
        """The controls as an ipywidgets box (raises ``ImportError`` without ipywidgets)."""
        import ipywidgets

        style = {"description_width": "initial"}
        layout = ipywidgets.Layout(width="420px")
        made = {}
        for c in self.controls:
            description = c.label + (f" [{c.unit}]" if getattr(c, "unit", "") else "")
            if isinstance(c, Choice):
                made[c.name] = ipywidgets.ToggleButtons(
                    options=list(c.options), value=self._values[c.name],
                    description=description, style=style)
            else:
                made[c.name] = ipywidgets.FloatSlider(
                    value=self._values[c.name], min=c.low, max=c.high, step=c.step,
                    description=description, continuous_update=False, readout_format=".3g",
                    style=style, layout=layout)
        for name, widget in made.items():
            widget.observe(self._on_change(name), names="value")
        self._widgets = made
        return ipywidgets.VBox(list(made.values()))

    def _on_change(self, name: str) -> Callable[[dict[str, Any]], None]:
        def changed(change: dict[str, Any]) -> None:
            self.update(**{name: change["new"]})

        return changed

    def show(self) -> None:
        """Display the prompt, the controls and the figure; a change redraws it.

        Without ipywidgets, the figure at the initial values is shown with one line
        saying which extra to install.
        """
        from IPython.display import Markdown, display

        display(Markdown(self.prompt))
        try:
            box = self.widgets()
        except ImportError:
            print(EXTRA_NOTE)
            box = None
        if box is not None:
            display(box)
        self._handle = display(self.image(), display_id=True)


def _layout_key(fig: Figure) -> tuple[Any, ...]:
    """What the static background depends on: every axes' limits and scales."""
    return tuple((tuple(ax.get_xlim()), tuple(ax.get_ylim()), ax.get_xscale(),
                  ax.get_yscale()) for ax in fig.axes)


def fit_limits(axes: Any, *values: Any, axis: str = "y", fill: float = 0.4) -> None:
    """Make ``axes``' ``axis`` hold ``values``, keeping the current limits while they do.

    The limits change only when the data leaves them or fills less than ``fill`` of
    them; new limits are round tick values around the data.  Steady limits let
    :meth:`Explorer.png` reuse the drawn axes, and let a student compare two settings
    on the same scale.  Non-finite values are ignored.
    """
    data = np.concatenate([np.ravel(np.asarray(v, dtype=float)) for v in values])
    data = data[np.isfinite(data)]
    if not data.size:
        return
    low, high = float(data.min()), float(data.max())
    get, set_ = (axes.get_ylim, axes.set_ylim) if axis == "y" else (axes.get_xlim,
                                                                    axes.set_xlim)
    current = get()
    span = current[1] - current[0]
    if current[0] <= low and high <= current[1] and high - low >= fill * span:
        return
    if high - low <= 1e-12 * max(1.0, abs(high)):
        pad = max(abs(high) * 0.1, 1e-12)
        low, high = low - pad, high + pad
    ticks = MaxNLocator(nbins=5).tick_values(low, high)
    inside = ticks[(ticks <= low)]
    outside = ticks[(ticks >= high)]
    set_(float(inside.max()) if inside.size else low, float(outside.min()) if outside.size
         else high)
