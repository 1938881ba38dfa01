"""The design-audit report: built once, then read back as HTML, as PDF and in Chromium.

Expected values come from the library called directly here (a fresh run, not the
report's evidence), from hand derivations, and from the lesson's printed figures.
"""

from __future__ import annotations

import base64
import dataclasses
import io
import os
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from adaptive_audit import Configuration, run_case_study, simulate
from adaptive_audit.report import ReportError, build_report, lookup, render_pdf
from adaptive_audit.report.evidence import ExperimentError
from adaptive_audit.report.settings import ReportSettings
from reference_rk4 import lesson_rk4

IN_CI = bool(os.environ.get("CI"))

#: Small sweeps keep the build to seconds; the configuration is the lesson's.
SETTINGS = ReportSettings(tau_values=(0.02, 0.12, 0.3), gamma_scales=(0.5, 1.0, 4.0),
                          feedback_gains=(2.0, 3.0, 8.0), map_resolution=6, ports=("c++",))

SECTIONS = ("1. Summary and verdict", "2. Assumptions register",
            "3. Monitor calibration and screens", "4. Model class and controller",
            "5. The seven questions", "6. Case study", "7. Sweeps", "8. Analytic ultimate bound",
            "9. Robust modifications", "10. Failure modes", "11. Four-language comparison",
            "12. Limitations", "13. Reproducibility")


class _Page(HTMLParser):
    """Numbers (data-key, data-value, text), image sources, links and scripts of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.numbers: list[tuple[str, str, str]] = []
        self.images: dict[str, str] = {}
        self.sources: list[str] = []
        self.tags: set[str] = set()
        self.figure_id: str | None = None
        self._number: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        values = dict(attrs)
        self.tags.add(tag)
        if tag == "figure":
            self.figure_id = values.get("id")
        if tag == "span" and "data-key" in values:
            self._number = [values["data-key"] or "", values["data-value"] or "", ""]
        for name in ("src", "href"):
            if values.get(name):
                self.sources.append(values[name] or "")
        if tag == "img" and self.figure_id:
            self.images[self.figure_id] = values.get("src") or ""

    def handle_endtag(self, tag: str) -> None:
        if tag == "span" and self._number is not None:
            self.numbers.append(tuple(self._number))  # type: ignore[arg-type]
            self._number = None
        if tag == "figure":
            self.figure_id = None

    def handle_data(self, data: str) -> None:
        if self._number is not None:
            self._number[2] += data


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    lines: list[str] = []
    build = build_report(SETTINGS, out, progress=lines.append)
    page = _Page()
    page.feed(build.paths["html"].read_text(encoding="utf-8"))
    return build, page, lines


def _value(page: _Page, key: str) -> float:
    matches = [float(raw) for k, raw, _ in page.numbers if k == key]
    assert matches, f"{key} is not in the report"
    return matches[0]


def _text(page: _Page, key: str) -> str:
    return next(text for k, _, text in page.numbers if k == key)


def test_build_writes_every_file_and_reports_progress(built):
    build, _, lines = built
    assert set(build.paths) == {"html", "pdf", "json"}
    assert all(path.stat().st_size > 10_000 for path in build.paths.values())
    assert not build.cached
    started = [line for line in lines if line.endswith("...") and line.startswith("[")]
    assert len(started) == 11 and started[0].startswith("[1/11]")
    assert not list(build.paths["html"].parent.glob(".*.tmp"))


def test_long_steps_report_while_they_run(built):
    from adaptive_audit.report.evidence import STEPS

    _, _, lines = built
    for index, step in enumerate(STEPS, start=1):
        start = lines.index(f"[{index}/{len(STEPS)}] {step.name} ...")
        end = next(n for n, line in enumerate(lines)
                   if line.startswith(f"[{index}/{len(STEPS)}] {step.name}: done"))
        inner = lines[start + 1:end]
        assert bool(inner) is step.reports_progress, (step.name, inner)
        assert all(line.startswith("  ") for line in inner), step.name


def test_every_tagged_number_is_the_evidence_it_names(built):
    build, page, _ = built
    assert len(page.numbers) > 100
    for key, raw, text in page.numbers:
        stored = lookup(build.evidence.data, key) if not key.startswith("meta.") else \
            lookup(build.evidence.meta, key.removeprefix("meta."))
        if raw == "none":
            assert stored is None and text == "–", key
            continue
        assert float(raw) == pytest.approx(stored, rel=1e-12, abs=1e-15), key
        # The printed text is the value rounded to the digits it shows.
        mantissa = text.lower().split("e")[0]
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        scale = 10 ** int(text.lower().split("e")[1]) if "e" in text.lower() else 1
        assert abs(float(text) - float(raw)) <= 0.5 * 10**-decimals * scale + 1e-15, key


def test_case_study_figures_match_the_lesson_and_a_fresh_run(built):
    build, page, _ = built
    # The lesson's printed figures (Section 12's Python program).
    assert _text(page, "plants.matched.rms_error") == "0.038922"
    assert _text(page, "plants.hidden.rms_error") == "0.045067"
    case = run_case_study(Configuration())
    for name, run in (("matched", case.matched), ("hidden", case.hidden)):
        error = run.error
        assert _value(page, f"plants.{name}.rms_error") == pytest.approx(
            np.sqrt(np.mean(error**2)), rel=1e-12)
        assert _value(page, f"plants.{name}.residual_sup") == pytest.approx(
            np.max(np.abs(run.residual)), rel=1e-12, abs=1e-15)
        assert _value(page, f"plants.{name}.theta_hat_final.0") == pytest.approx(
            run.theta_hat[-1, 0], rel=1e-12)
    # The monitors against what the plants are (test_monitors derives each by hand):
    # in the model class nothing is left; the hidden plant's lag reads k tau = 0.36 to
    # 10 %, and its disturbance stays unexplained at no less than its filtered RMS,
    # 0.08 * 100/116 / sqrt(2) = 0.0488 (F(s) = 100/(s + 10)^2 at 4 rad/s).
    def monitor(plant: str, name: str) -> float:
        names = [m["name"] for m in build.evidence.data["plants"][plant]["monitors"]]
        return _value(page, f"plants.{plant}.monitors.{names.index(name)}.value")

    assert abs(monitor("matched", "input-channel lag")) < 1e-5
    assert monitor("matched", "unexplained residual") < 1e-5
    assert monitor("hidden", "input-channel lag") == pytest.approx(3.0 * 0.12, rel=0.1)
    assert monitor("hidden", "unexplained residual") >= 0.97 * 0.08 * 100 / 116 / np.sqrt(2)


def test_screens_and_calibration_are_in_the_report(built):
    """Issue 17: the verdict over randomized plants, read back from the PDF's text."""
    pypdf = pytest.importorskip("pypdf")
    build, _, _ = built
    screens = build.evidence.data["screens"]
    assert screens["matched"]["conclusions"] == {"justified": 20}
    assert screens["actuator"]["named"]["1"] == 20
    assert screens["disturbance"]["conclusions"] == {"robust modification needed": 20}
    assert screens["disturbance"]["named"]["5"] == 0
    assert screens["disturbance"]["robust_only"] == 20
    reader = pypdf.PdfReader(build.paths["pdf"])
    text = re.sub(r"\s+", " ", " ".join(page.extract_text() for page in reader.pages))
    for phrase in ("stated false-alarm bound", "Known relative degree", "Recommended changes",
                   "simulation-only evidence", "git commit", "command line", "platform",
                   "backstepping through the actuator"):
        assert phrase in text, phrase
    remedies = build.evidence.data["remedies"]["rows"]
    assert remedies[1]["tau"] == pytest.approx(0.1 / 3.0)
    # the faster actuator passes the lag rule: only the disturbance is left, as Delta
    assert remedies[1]["failed_assumptions"] == []
    assert remedies[1]["conclusion"] == "robust modification needed"


def test_verdicts_are_the_audits(built):
    build, _page, _ = built
    html = build.paths["html"].read_text(encoding="utf-8")
    assert "Matched-model plant:</strong> The adaptive design is justified" in html
    assert "Hidden-actuator plant:</strong> Revise the model class" in html
    # the lesson's causes: the actuator's lag fails assumption 1; the disturbance
    # d = 0.08 sin 4t is Section 6's Delta, named at its frequency, no assumption
    plants = build.evidence.data["plants"]
    assert plants["matched"]["failed_assumptions"] == []
    assert plants["hidden"]["failed_assumptions"] == [1]
    assert any("exogenous input at 4 rad/s" in reason for reason in plants["hidden"]["reasons"])
    assert len(plants["hidden"]["remedies"]) == len(plants["hidden"]["reasons"])
    assert 'id="recommendation-hidden"' in html and 'id="recommendation-matched"' not in html


def test_truth_screen_meets_its_bars_and_the_readme_shows_it(built):
    """The plants with known causes: the screen's bars, and the README's table and
    counts are this run's (a change of the audit that moves a cell shows here)."""
    build, _, _ = built
    truth = build.evidence.data["truth"]
    assert truth["errors"] == 0
    groups = {g["group"]: g for g in truth["groups"]}
    assert groups["matched"]["right"] >= 19 and groups["matched"]["judged"] == 20
    for name in ("lag", "term", "lag+term", "lag+disturbance", "term+disturbance",
                 "disturbance", "noise"):
        assert groups[name]["right"] >= 0.95 * groups[name]["judged"], name
    assert all(not groups[n]["separable"] for n in ("harmonic", "collinear",
                                                     "constant-reference"))
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    block = readme.split("<!-- truth-screen:")[1].split("<!-- /truth-screen -->")[0]
    rows = [line.strip().strip("|").split("|") for line in block.splitlines()
            if line.startswith("| ") and not line.startswith("| group")]
    shown = [[cell.strip() for cell in row] for row in rows]
    expected = [[row["group"] + ("" if row["separable"] else " (not separable)"), row["cause"],
                 *[str(n) if n else "" for n in row["counts"]]] for row in truth["confusion"]]
    assert shown == expected
    assert (f"on {truth['count']} plants" in readme and f"Of the {truth['judged']} plants"
            in readme and f"{truth['right']} get a right verdict" in readme)


def test_ultimate_bound_rows_are_delta_bar_over_k(built):
    build, page, _ = built
    rows = build.evidence.data["ultimate_bound"]["rows"]
    window = build.evidence.data["ultimate_bound"]["window"]
    assert len(rows) == 2 * len(SETTINGS.feedback_gains)
    checked = 0
    for index, row in enumerate(rows):
        if row["plant"] != "hidden":
            continue
        # Independent: one run at this k.  The declared bound is the thresholds'
        # tau_max sup|u_c'| + d_max = 0.033 * 3 + 0.1; the checked radius is the
        # measured sup|Delta| over the last reference period, Delta = z - u_c + d.
        run = simulate(Configuration(feedback_gain=row["k"]), "hidden")
        tail = run.time >= 20.0 - 4 * np.pi
        delta = run.z - run.commanded_input + 0.08 * np.sin(4.0 * run.time)
        bar = float(np.max(np.abs(delta[tail])))
        assert row["residual_bound"] == pytest.approx(0.033 * 3.0 + 0.1)
        assert row["declared_holds"] is (bar <= 0.033 * 3.0 + 0.1)
        assert _value(page, f"ultimate_bound.rows.{index}.radius") == pytest.approx(
            bar / row["k"], rel=1e-3)
        assert row["measured_residual"] == pytest.approx(bar, rel=1e-3)
        # V falls wherever |e| > rho in the window (V from its definition, central
        # differences); the check is None exactly where no sample lies outside rho.
        late = run.time >= run.time[-1] - window
        outside = late & (np.abs(run.error) > row["radius"])
        assert (row["decreasing_outside"] is None) is (not outside.any()), row["k"]
        if outside.any():
            a, b = run.theta_hat[:, 0], run.theta_hat[:, 1]
            v = 0.5 * run.error**2 + 0.5 * (0.8 - a) ** 2 / 4.0 + 0.5 * (-0.4 - b) ** 2 / 1.5
            assert np.all(np.gradient(v, run.time)[outside] <= 1e-6), row["k"]
            assert row["decreasing_outside"] is True
            checked += 1
    assert checked >= 1  # at least one gain at which the check is not vacuous
    # Problem 2's figure from the same formula: Delta_bar = 0.2, k = 4 gives 0.05.
    from adaptive_audit.metrics import ultimate_bound_radius
    assert ultimate_bound_radius(0.2, 4.0) == pytest.approx(0.05)


def test_sweep_members_agree_with_single_runs(built):
    _, page, _ = built
    for index, tau in enumerate(SETTINGS.tau_values):
        run = simulate(Configuration(actuator_time_constant=tau), "hidden")
        assert _value(page, f"sweeps.tau.{index}.rms_error") == pytest.approx(
            np.sqrt(np.mean(run.error**2)), rel=1e-6)
    for index, scale in enumerate(SETTINGS.gamma_scales):
        run = simulate(Configuration(gamma1=4.0 * scale, gamma2=1.5 * scale), "matched")
        assert _value(page, f"sweeps.gamma.{index}.matched.rms_error") == pytest.approx(
            np.sqrt(np.mean(run.error**2)), rel=1e-6)


def test_robustness_map_counts_its_cells_and_finds_its_worst_one(built):
    _, page, _ = built
    assert _value(page, "sweeps.map.cells") == 36 and _value(page, "sweeps.map.diverged") == 0
    taus, gains = np.geomspace(0.01, 1.0, 6), np.geomspace(0.3, 30.0, 6)
    products = taus[:, None] * gains[None, :]
    assert _value(page, "sweeps.map.fast_cells") == np.count_nonzero(products <= 0.1)
    # the worst cell, simulated alone at the case study's tolerances, over its baseline
    tau = _value(page, "sweeps.map.worst_time_constant")
    gain = _value(page, "sweeps.map.worst_gain")
    assert tau in taus and gain in gains
    hidden = simulate(Configuration(actuator_time_constant=tau, feedback_gain=gain), "hidden")
    free = simulate(Configuration(feedback_gain=gain, disturbance_amplitude=0.08), "matched")
    assert _value(page, "sweeps.map.worst_ratio") == pytest.approx(
        np.sqrt(np.mean(hidden.error**2)) / np.sqrt(np.mean(free.error**2)), rel=1e-6)
    assert "figure-robustness_map" in page.images
    # the audited point (0.12, 3): its RMS over the actuator-free loop's, run alone
    hidden = simulate(Configuration(), "hidden")
    free = simulate(Configuration(disturbance_amplitude=0.08), "matched")
    assert _value(page, "sweeps.map.point_ratio") == pytest.approx(
        np.sqrt(np.mean(hidden.error**2)) / np.sqrt(np.mean(free.error**2)), rel=1e-6)


def test_modifications_and_failure_modes_are_reported(built):
    build, page, _ = built
    mods = build.evidence.data["modifications"]
    names = [m["name"] for m in mods]
    assert names[0] == "none" and len(names) == 6
    leaky = simulate(Configuration(leakage=1.0), "hidden")
    index = names.index("leakage sigma = 1.0")
    assert _value(page, f"modifications.{index}.hidden.max_estimate") == pytest.approx(
        np.max(np.abs(leaky.theta_hat)), rel=1e-9)
    rows = build.evidence.data["failure_modes"]
    assert [r["number"] for r in rows] == list(range(1, 9))
    assert all(r["failed"] and r["remedied"] for r in rows)
    html = build.paths["html"].read_text(encoding="utf-8")
    # Row 2 by hand: x' = x + (-2)(-3x) = 7x from x = 1 reaches 50 at ln(50)/7.
    assert f"diverges at t = {np.log(50.0) / 7:.2f} s" in html


def test_cross_language_table(built):
    build, page, _ = built
    ports = build.evidence.data["ports"]
    assert ports["ran"] and next(p["language"] for p in ports["ports"]).startswith("C++")
    assert _text(page, "ports.library.rms_matched") == "0.038922"
    cpp = ports["ports"][0]
    if shutil.which("g++") is None:
        if os.environ.get("ADAPTIVE_AUDIT_REQUIRE_PORTS") == "1":
            pytest.fail("g++ is required in CI")
        pytest.skip("g++ is not installed")
    assert cpp["status"] == "ok"
    assert _text(page, "ports.ports.0.rms_matched") == "0.038922"
    assert _text(page, "ports.ports.0.rms_hidden") == "0.045067"
    assert _value(page, "ports.ports.0.max_abs_diff_x") < 1e-8


def _pixels(uri: str) -> np.ndarray:
    from PIL import Image

    png = base64.b64decode(uri.removeprefix("data:image/png;base64,"))
    return np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=int)


def test_tracking_figure_draws_an_independent_integration(built):
    """The report's tracking figure is the lesson's loop: the same drawing of the
    independent fixed-step RK4 (tests/reference_rk4.py, not the library's solver)
    gives the same pixels."""
    from adaptive_audit import Scenario, plotting

    _, page, _ = built
    runs = []
    for scenario in Scenario:
        ref = lesson_rk4(hidden=scenario is Scenario.HIDDEN)
        runs.append(SimpleNamespace(time=np.array(ref["time"]), reference=np.array(ref["r"]),
                                    x=np.array(ref["x"]), scenario=scenario))
    fig, ax = plotting.figure(size=(8.0, 3.6))
    plotting.plot_tracking(runs, ax)
    drawn, shown = _pixels(plotting.png_base64(fig)), _pixels(page.images["figure-tracking"])
    assert drawn.shape == shown.shape
    assert np.count_nonzero(drawn != shown) <= 1e-3 * drawn.size
    assert {"figure-tracking", "figure-estimates", "figure-residual", "figure-tau_sweep",
            "figure-gamma_sweep", "figure-gain_sweep"} <= set(page.images)


def test_html_references_nothing_outside_itself(built):
    build, page, _ = built
    html = build.paths["html"].read_text(encoding="utf-8")
    for source in page.sources:
        assert source.startswith(("data:image/png;base64,", "data:image/svg+xml;base64,",
                                  "#")), source[:60]
    assert not {"script", "link", "iframe", "object"} & page.tags
    without_data = re.sub(r"data:[^\"')\s]+", "", html)
    assert not re.search(r"https?:|//[a-z]|url\(", without_data)
    # The equations are SVG with glyphs as paths: no font to fetch, no text to lay out.
    for source in page.sources:
        if source.startswith("data:image/svg+xml"):
            svg = base64.b64decode(source.split(",", 1)[1]).decode()
            assert "<path" in svg and "<text" not in svg and "xlink:href=\"http" not in svg


def test_pdf_has_every_section_and_the_figures(built):
    pypdf = pytest.importorskip("pypdf")
    build, _, _ = built
    reader = pypdf.PdfReader(build.paths["pdf"])
    assert len(reader.pages) >= 5
    text = re.sub(r"\s+", " ", " ".join(page.extract_text() for page in reader.pages))
    for heading in SECTIONS:
        assert heading in text, heading
    assert "0.038922" in text and "0.045067" in text
    images = sum(len(page.images) for page in reader.pages)
    assert images >= 6


def test_pdf_pages_render(built, tmp_path):
    if shutil.which("pdftoppm") is None:
        if IN_CI:
            pytest.fail("pdftoppm (poppler-utils) is required in CI")
        pytest.skip("pdftoppm (poppler-utils) is not installed")
    from PIL import Image

    build, _, _ = built
    subprocess.run(["pdftoppm", "-r", "40", "-png", str(build.paths["pdf"]),
                    str(tmp_path / "page")], check=True, timeout=120)
    pages = sorted(tmp_path.glob("page-*.png"))
    import pypdf

    assert len(pages) == len(pypdf.PdfReader(build.paths["pdf"]).pages)
    for index, path in enumerate(pages):
        pixels = np.asarray(Image.open(path).convert("L"))
        assert pixels.min() < 128, f"{path.name} is blank"
        # No near-empty page before the last: a full page of this report inks 3-8 % of
        # its pixels at 40 dpi; a page holding one heading or a stray line inks < 1 %.
        if index < len(pages) - 1:
            assert (pixels < 200).mean() > 0.02, f"{path.name} is nearly empty"


def test_html_loads_in_headless_chromium(built, tmp_path):
    from chromium import find_chromium, load_page

    executable = find_chromium()
    if executable is None:
        if IN_CI:
            pytest.fail("chromium is required in CI")
        pytest.skip("chromium is not installed")
    from PIL import Image

    build, _, _ = built
    page = load_page(build.paths["html"], executable)
    assert page.title.startswith("Design audit")
    assert page.console_errors == [] and page.exceptions == [] and page.failed_requests == []
    assert page.requested_urls and all(url.startswith(("file://", "data:"))
                                       for url in page.requested_urls)
    shot = tmp_path / "design_audit.png"
    shot.write_bytes(page.screenshot)
    image = Image.open(shot)
    assert image.width == 1100 and image.height > 5000  # the whole page, not one screen
    assert np.asarray(image.convert("L")).std() > 10

    # The check can fail: a page with a missing image and a console error is caught.
    broken = tmp_path / "broken.html"
    broken.write_text("<html><body><img src='missing.png'><script>console.error('x')"
                      "</script></body></html>")
    bad = load_page(broken, executable)
    assert bad.failed_requests and bad.console_errors


def test_second_build_reuses_the_cache(built):
    build, _, _ = built
    out = build.paths["html"].parent
    again = build_report(SETTINGS, out, formats=("html",))
    assert again.cached and again.evidence.data == build.evidence.data


def test_cache_key_follows_settings_and_code(monkeypatch):
    from adaptive_audit.report import evidence

    base = evidence.cache_key(SETTINGS)
    assert evidence.cache_key(dataclasses.replace(SETTINGS)) == base
    other = dataclasses.replace(SETTINGS, configuration=Configuration(theta1=0.9))
    assert evidence.cache_key(other) != base
    monkeypatch.setattr(evidence, "code_fingerprint", lambda: "another version")
    assert evidence.cache_key(SETTINGS) != base


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def test_failing_experiment_leaves_the_previous_report(built, monkeypatch):
    from adaptive_audit.report import evidence

    build, _, _ = built
    out = build.paths["html"].parent
    before = _snapshot(out)
    cache_before = sorted(p.name for p in (out / ".cache").iterdir())

    def broken(settings, earlier):
        raise FloatingPointError("overflow in the tau sweep")

    steps = tuple(dataclasses.replace(step, run=broken) if step.name == "tau sweep" else step
                  for step in evidence.STEPS)
    monkeypatch.setattr(evidence, "STEPS", steps)
    # few variants: the steps before the broken one run again, and need not be long
    with pytest.raises(ExperimentError, match="`tau sweep` failed: FloatingPointError"):
        build_report(dataclasses.replace(SETTINGS, variants=2, truth_screen=False), out,
                     fresh=True)
    assert _snapshot(out) == before
    assert sorted(p.name for p in (out / ".cache").iterdir()) == cache_before


def test_broken_template_leaves_the_previous_report(built, tmp_path):
    build, _, _ = built
    out = build.paths["html"].parent
    before = _snapshot(out)
    from adaptive_audit.report import templates_directory

    templates = tmp_path / "templates"
    shutil.copytree(templates_directory(), templates)
    page = templates / "design_audit.html.j2"
    source = page.read_text(encoding="utf-8")
    page.write_text(source.replace("{% endfor %}", "{% endfo %}", 1), encoding="utf-8")
    with pytest.raises(ReportError, match=r"design_audit.html.j2, line \d+"):
        build_report(SETTINGS, out, templates=templates)
    page.write_text(source.replace("data.plants", "data.plantz", 1), encoding="utf-8")
    with pytest.raises(ReportError, match="plantz"):
        build_report(SETTINGS, out, templates=templates)
    with pytest.raises(ReportError, match="not found"):
        build_report(SETTINGS, out, templates=tmp_path / "nowhere")
    assert _snapshot(out) == before
    assert not list(out.glob(".*.tmp"))


def test_pdf_engine_missing_is_a_clear_error(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_weasyprint(name, *args, **kwargs):
        if name == "weasyprint":
            raise OSError("cannot load library 'libpango-1.0-0'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_weasyprint)
    with pytest.raises(ReportError, match="use --format html"):
        render_pdf("<html></html>")


def test_html_only_build_writes_no_pdf(built, tmp_path):
    shutil.copytree(built[0].paths["html"].parent / ".cache", tmp_path / ".cache")
    build = build_report(SETTINGS, tmp_path, formats=("html",))
    assert build.cached
    assert set(build.paths) == {"html", "json"} and not (tmp_path / "design_audit.pdf").exists()
    with pytest.raises(ValueError, match="allowed: html, pdf"):
        build_report(SETTINGS, tmp_path, formats=("docx",))


def test_symbols_are_typeset_only_as_whole_names():
    from adaptive_audit.report import typeset

    assert typeset("theta_hat' = Gamma phi e") == "θ̂′ = Γ φ e"
    assert typeset("k tau_hat <= 0.1, theta^T phi") == "k τ̂ ≤ 0.1, θᵀ φ"
    # words that merely contain a name are left alone
    assert typeset("integrate the tautology; alphabet") == "integrate the tautology; alphabet"


def test_every_figure_and_table_has_a_caption(built):
    build, _, _ = built
    html = build.paths["html"].read_text(encoding="utf-8")
    tables = re.findall(r"<table[^>]*>\s*(<caption>)?", html)
    figures = re.findall(r"<figure[^>]*>.*?</figure>", html, flags=re.S)
    assert tables and all(caption for caption in tables)
    assert figures and all("<figcaption>" in figure for figure in figures)
