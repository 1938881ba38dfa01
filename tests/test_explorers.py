"""The lessons' explorers: they build, a move redraws what the library computes, bad values fail.

Each move is checked against an independent recomputation: the library's own
``simulate`` (or ``simulate_rohrs``) of the new values, compared with the data in the
figure's artists after :meth:`Explorer.update`.
"""

from __future__ import annotations

import builtins
import io

import numpy as np
import pytest
from PIL import Image

from adaptive_audit import (
    Configuration,
    audit_plant,
    simulate,
    ultimate_bound_radius,
)
from adaptive_audit.explorers import (
    EXTRA_NOTE,
    Choice,
    Control,
    case_study_explorer,
    lyapunov_explorer,
    residuals_explorer,
    rohrs_explorer,
)
from adaptive_audit.explorers.case_study import MONITORS, monitor_lamps
from adaptive_audit.explorers.residuals import sigma_bound
from adaptive_audit.plants.rohrs import simulate_rohrs

FACTORIES = {"lyapunov": lyapunov_explorer, "residuals": residuals_explorer,
             "rohrs": rohrs_explorer, "case_study": case_study_explorer}


def _pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


@pytest.mark.parametrize("name", FACTORIES)
def test_each_explorer_builds_with_its_prompt(name):
    explorer = FACTORIES[name]()
    fig = explorer.figure()
    assert fig.axes and explorer.artists.dynamic
    assert explorer.prompt.startswith("**Predict, then check.**") and "*Check" in explorer.prompt
    assert explorer.values == {c.name: c.value for c in explorer.controls}
    png = explorer.png()
    assert png.startswith(b"\x89PNG") and _pixels(png).shape[:2] == (
        round(fig.get_figheight() * fig.dpi), round(fig.get_figwidth() * fig.dpi))


def test_lyapunov_move_shows_the_new_run():
    explorer = lyapunov_explorer()
    before = explorer.artists.v.get_ydata().copy()
    explorer.update(feedback_gain=6.0, gamma1=10.0)
    run = simulate(Configuration(dt=0.002, feedback_gain=6.0, gamma1=10.0), "matched")
    after = explorer.artists.v.get_ydata()
    assert not np.allclose(before, after)
    np.testing.assert_allclose(after, run.lyapunov, rtol=1e-12, atol=1e-15)
    dissipated = np.concatenate([[0.0], np.cumsum(
        6.0 * (run.error[1:] ** 2 + run.error[:-1] ** 2) / 2 * np.diff(run.time))])
    np.testing.assert_allclose(explorer.artists.budget.get_ydata(),
                               run.lyapunov[0] - dissipated, atol=1e-12)
    v0 = run.lyapunov[0]
    assert np.max(np.abs(explorer.artists.gap.get_ydata())) < 1e-4 * v0  # the identity holds
    explorer.update(plant="hidden")  # ... and fails on the hidden plant
    assert np.max(np.abs(explorer.artists.gap.get_ydata())) > 1e-2 * v0
    assert "hidden plant" in explorer.artists.left.get_title()


def test_residuals_move_shows_the_new_run_and_bounds():
    explorer = residuals_explorer()
    explorer.update(leakage=0.5, feedback_gain=3.0, projection_bound=1.5)
    config = Configuration(dt=0.005, final_time=40.0, disturbance_frequency=1.0,
                           disturbance_amplitude=0.5, feedback_gain=3.0, leakage=0.5,
                           projection_bound=1.5)
    run = simulate(config, "matched")
    artists = explorer.artists
    np.testing.assert_allclose(artists.error.get_ydata(), np.abs(run.error), atol=1e-12)
    np.testing.assert_allclose(artists.estimates[0].get_ydata(), run.theta_hat[:, 0],
                               atol=1e-12)
    assert np.all(np.abs(run.theta_hat) <= 1.5 + 1e-9)
    assert artists.radius.get_ydata()[0] == pytest.approx(ultimate_bound_radius(0.5, 3.0))
    assert artists.slab.get_width() == pytest.approx(2 * 0.5 / 3.0)
    offset = 0.5**2 / 6.0 + 0.25 * (0.8**2 / 4.0 + 0.4**2 / 1.5)
    assert artists.bound.get_ydata()[0] == pytest.approx(np.sqrt(2 * offset / 0.5))
    assert sigma_bound(config) == pytest.approx(np.sqrt(2 * offset / 0.5))
    assert artists.bound.get_visible() and all(line.get_visible() for line in artists.box)
    explorer.update(leakage=0.0, projection_bound=0.0)  # both off again
    assert not artists.bound.get_visible() and not any(line.get_visible() for line in artists.box)


def test_rohrs_move_shows_the_new_run():
    explorer = rohrs_explorer()
    assert explorer.result.run.diverged  # the lesson's reference, 16.1 rad/s
    explorer.update(leakage=0.5)
    run = simulate_rohrs(amplitude=1.85, frequency=16.1, leakage=0.5, final_time=40.0, dt=0.02)
    np.testing.assert_allclose(explorer.artists.k_y.get_ydata(), run.k_y, equal_nan=True)
    np.testing.assert_allclose(explorer.artists.y.get_ydata(), run.y, equal_nan=True)
    assert ("diverged" in explorer.artists.axes[0].get_title()) is run.diverged


#: The explorer's run: settling 7 s and four periods of the 0.5 rad/s reference.
AUDIT_RUN = 7.0 + 16 * np.pi


def test_case_study_move_shows_the_new_run_and_monitors():
    explorer = case_study_explorer()
    explorer.update(plant="matched", disturbance_amplitude=0.0, gamma_scale=2.0)
    run = simulate(Configuration(dt=0.005, disturbance_amplitude=0.0, gamma1=8.0, gamma2=3.0,
                                 final_time=AUDIT_RUN), "matched")
    np.testing.assert_allclose(explorer.artists.x.get_ydata(), run.x, atol=1e-12)
    np.testing.assert_allclose(explorer.artists.estimates[1].get_ydata(), run.theta_hat[:, 1],
                               atol=1e-12)
    assert not any(lamp.flagged for lamp in explorer.result.lamps)  # the model class
    assert "justified" in explorer.artists.axes[1].get_title()
    explorer.update(disturbance_amplitude=0.1)  # an exogenous input: the residual flags
    flagged = {lamp.name for lamp in explorer.result.lamps if lamp.flagged}
    assert flagged == {"unexplained residual"}
    assert "robust modification needed" in explorer.artists.axes[1].get_title()
    colours = [tuple(bar.get_facecolor()) for bar in explorer.artists.bars]
    assert colours[MONITORS.index("unexplained residual")] != colours[0]
    explorer.update(plant="hidden", disturbance_amplitude=0.0)  # the actuator: the lag flags
    assert "input-channel lag" in {lamp.name for lamp in explorer.result.lamps if lamp.flagged}
    assert "revise the model class" in explorer.artists.axes[1].get_title()


def test_monitor_lamps_read_as_the_audit_does():
    """The lag lamp reads k tau_hat near the true k tau = 3 * 0.12 = 0.36, its ratio
    over the rule 0.1 about 3.6; the excitation's ratio is threshold over value."""
    config = Configuration(dt=0.005, final_time=AUDIT_RUN)
    audit = audit_plant(config, "hidden", trajectory=simulate(config, "hidden"))
    lamps = {lamp.name: lamp for lamp in monitor_lamps(audit)}
    assert list(lamps) == list(MONITORS)
    assert lamps["input-channel lag"].value == pytest.approx(0.36, rel=0.1)
    assert lamps["input-channel lag"].ratio == pytest.approx(3.6, rel=0.1)
    assert lamps["input-channel lag"].flagged
    excitation = lamps["excitation"]
    assert excitation.ratio == pytest.approx(excitation.threshold / excitation.value)
    assert excitation.flagged is (excitation.value < excitation.threshold)


def test_a_move_redraws_the_image():
    explorer = case_study_explorer()
    first = _pixels(explorer.png())
    explorer.update(feedback_gain=8.0)
    assert np.any(first != _pixels(explorer.png()))


def test_the_quick_render_equals_a_full_one():
    """The kept background plus the changed artists draw what a full draw draws."""
    explorer = lyapunov_explorer()
    explorer.png()
    explorer.update(gamma2=1.6)  # a small move: the limits stay, the background is reused
    quick = _pixels(explorer.png())
    explorer._background = None
    full = _pixels(explorer.png())
    assert np.mean(np.abs(quick - full)) < 0.5


@pytest.mark.parametrize(("name", "values", "match"), [
    ("lyapunov", {"feedback_gain": 40.0},
     r"^`feedback_gain` \(k\) must be a number from 0\.5 to 12 1/s; got 40\.0\.$"),
    ("lyapunov", {"plant": "other"},
     r"^`plant` \(plant\) must be one of 'matched', 'hidden'; got 'other'\.$"),
    ("residuals", {"leakage": -0.1}, r"^`leakage` .* from 0 to 2 1/s; got -0\.1\.$"),
    ("rohrs", {"frequency": float("nan")}, r"^`frequency` .* from 0\.5 to 30 rad/s; got nan\.$"),
    ("case_study", {"gamma_scale": "big"}, r"^`gamma_scale` .* from 0\.25 to 16; got 'big'\.$"),
    ("case_study", {"tau": 0.1}, r"^unknown control `tau`; this explorer has: plant, "),
])
def test_bad_values_raise_one_line_naming_the_control(name, values, match):
    explorer = FACTORIES[name]()
    before = explorer.values
    with pytest.raises(ValueError, match=match) as raised:
        explorer.update(**values)
    assert "\n" not in str(raised.value)
    assert explorer.values == before


def test_controls_check_their_own_definition():
    with pytest.raises(ValueError, match="needs low < high"):
        Control("k", "k", 2.0, 1.0, 0.1, 1.5)
    with pytest.raises(ValueError, match=r"`k` \(k\) must be a number from 1 to 2"):
        Control("k", "k", 1.0, 2.0, 0.1, 3.0)
    with pytest.raises(ValueError, match="at least two options"):
        Choice("plant", "plant", ("matched",), "matched")


def test_show_without_ipywidgets_shows_the_figure_and_one_line(monkeypatch, capsys):
    shown = []
    monkeypatch.setattr("IPython.display.display",
                        lambda obj, **kw: shown.append(obj) or _Handle())
    real_import = builtins.__import__

    def no_widgets(name, *args, **kwargs):
        if name == "ipywidgets" or name.startswith("ipywidgets."):
            raise ImportError("No module named 'ipywidgets'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_widgets)
    explorer = lyapunov_explorer()
    explorer.show()
    assert capsys.readouterr().out == EXTRA_NOTE + "\n"
    kinds = [type(obj).__name__ for obj in shown]
    assert kinds == ["Markdown", "Image"]
    assert shown[1].data.startswith(b"\x89PNG")


def test_show_with_ipywidgets_wires_the_sliders(monkeypatch):
    pytest.importorskip("ipywidgets")
    shown, handle = [], _Handle()
    monkeypatch.setattr("IPython.display.display",
                        lambda obj, **kw: shown.append(obj) or handle)
    explorer = lyapunov_explorer()
    explorer.show()
    assert [type(obj).__name__ for obj in shown] == ["Markdown", "VBox", "Image"]
    box = shown[1]
    slider = box.children[2]
    assert slider.description.startswith("k") and slider.continuous_update is False
    slider.value = 5.0  # what a release of the handle sends
    assert explorer.values["feedback_gain"] == 5.0
    assert len(handle.updates) == 1 and handle.updates[0].data.startswith(b"\x89PNG")


class _Handle:
    def __init__(self) -> None:
        self.updates: list = []

    def update(self, obj) -> None:
        self.updates.append(obj)
