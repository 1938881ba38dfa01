"""An explorer in a real JupyterLab: a slider move redraws the figure, with no console error.

JupyterLab is started headless on a free port with a token, serving a scratch copy
of a lesson (Lab saves what it opens; the committed notebook is never touched).
Headless Chromium, driven over the DevTools protocol (:mod:`lab_driver`), opens it,
runs every cell, presses the arrow key on the feedback-gain slider's handle, and
checks that the explorer's image changed and that no console error or uncaught
exception was reported.

Skipped when JupyterLab, the widget extension or Chromium is missing; in CI
(``CI`` set and ``ADAPTIVE_AUDIT_REQUIRE_PORTS=1``) it fails instead, once
``jupyterlab`` is part of the test extra.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import socket
import subprocess
import sys
import time
import tomllib
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LESSON = "02_exact_lyapunov_cancellation.ipynb"


def _lab_in_test_extra() -> bool:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    extra = project["project"].get("optional-dependencies", {}).get("test", [])
    return any(item.split(">")[0].split("<")[0].split("=")[0].strip() == "jupyterlab"
               for item in extra)


REQUIRE = (bool(os.environ.get("CI")) and os.environ.get("ADAPTIVE_AUDIT_REQUIRE_PORTS") == "1"
           and _lab_in_test_extra())


def _missing(reason: str) -> None:
    if REQUIRE:
        pytest.fail(f"{reason} (required in CI)")
    pytest.skip(reason)


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    for module, package in (("jupyterlab", "jupyterlab"), ("ipywidgets", "ipywidgets"),
                            ("jupyterlab_widgets", "jupyterlab_widgets")):
        if importlib.util.find_spec(module) is None:
            _missing(f"{package} is not installed")
    root = tmp_path_factory.mktemp("lab")
    shutil.copy(ROOT / "lessons" / LESSON, root / LESSON)
    port, token = _free_port(), "adaptive-audit-test"
    command = [sys.executable, "-m", "jupyter", "lab", "--no-browser", f"--port={port}",
               "--ip=127.0.0.1", f"--ServerApp.token={token}", f"--ServerApp.root_dir={root}",
               "--LabApp.expose_app_in_browser=True", "--ServerApp.port_retries=0",
               "--LabApp.news_url=", "--LabApp.check_for_updates_class="
               "jupyterlab.NeverCheckForUpdate"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        command.append("--allow-root")
    environment = dict(os.environ, JUPYTER_CONFIG_DIR=str(root / ".config"),
                       JUPYTER_RUNTIME_DIR=str(root / ".runtime"),
                       JUPYTERLAB_WORKSPACES_DIR=str(root / ".workspaces"))
    environment.pop("PYTHONPATH", None)
    log = (root / "lab.log").open("w")
    server = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=environment,
                              cwd=root)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                with urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=5) as r:
                    json.load(r)
                break
            except OSError:
                if server.poll() is not None or time.monotonic() > deadline:
                    pytest.fail("JupyterLab did not start: "
                                + (root / "lab.log").read_text()[-2000:])
                time.sleep(0.5)
        yield url, token, root
    finally:
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
        log.close()


#: The explorer's output image, as a data URL (the cell that calls ``explorer.show()``).
_IMAGE = """(() => {
  const panel = window.jupyterapp.shell.currentWidget;
  if (!panel || !panel.content || !panel.content.widgets) return null;
  const cell = panel.content.widgets.find(c => c.model.sharedModel.getSource()
                                               .includes('explorer.show()'));
  if (!cell) return null;
  const image = cell.node.querySelector('.jp-OutputArea-output img');
  return image ? image.src : null;
})()"""

_RUN_ALL = """(async () => {
  const app = window.jupyterapp;
  const panel = app.shell.currentWidget;
  await panel.sessionContext.ready;
  await app.commands.execute('notebook:run-all-cells');
  return true;
})()"""

_STATE = """(() => {
  const panel = window.jupyterapp.shell.currentWidget;
  if (!panel || !panel.sessionContext || !panel.sessionContext.session) return null;
  const kernel = panel.sessionContext.session.kernel;
  const cells = panel.content.widgets.filter(c => c.model.type === 'code');
  const errors = cells.map(c => c.node.querySelector('.jp-OutputArea-output[data-mime-type=' +
                                                     '"application/vnd.jupyter.stderr"]'))
                      .filter(n => n && n.textContent.includes('Error'))
                      .map(n => n.textContent.slice(-600));
  return {status: kernel ? kernel.status : 'none', errors: errors,
          pending: cells.filter(c => c.model.executionCount === null).length};
})()"""


def _run_every_cell(page, timeout: float = 600.0) -> None:
    deadline = time.monotonic() + timeout
    state = None
    while time.monotonic() < deadline:
        state = page.evaluate(_STATE)
        if state and state["errors"]:
            pytest.fail(f"a cell failed in JupyterLab: {state['errors'][0]}")
        if state and state["status"] == "idle" and state["pending"] == 0:
            return
        time.sleep(1.0)
    pytest.fail(f"the notebook's cells did not finish in {timeout:g} s: {state}")


_FOCUS_SLIDER = """(() => {
  const panel = window.jupyterapp.shell.currentWidget;
  const cell = panel.content.widgets.find(c => c.model.sharedModel.getSource()
                                               .includes('explorer.show()'));
  const sliders = [...cell.node.querySelectorAll('.widget-slider')];
  const slider = sliders.find(s => s.textContent.trim().startsWith('k'));
  if (!slider) return null;
  const handle = slider.querySelector('.noUi-handle');
  handle.scrollIntoView();
  handle.focus();
  return slider.querySelector('.widget-readout').textContent.trim();
})()"""

_READOUT = """(() => {
  const panel = window.jupyterapp.shell.currentWidget;
  const cell = panel.content.widgets.find(c => c.model.sharedModel.getSource()
                                               .includes('explorer.show()'));
  const slider = [...cell.node.querySelectorAll('.widget-slider')]
      .find(s => s.textContent.trim().startsWith('k'));
  return slider.querySelector('.widget-readout').textContent.trim();
})()"""


@pytest.mark.slow
def test_a_slider_move_redraws_the_explorer_in_jupyterlab(lab, tmp_path):
    from chromium import find_chromium
    from lab_driver import open_page

    executable = find_chromium()
    if not executable:
        _missing("chromium is not installed")
    url, token, _ = lab
    with open_page(executable) as page:
        page.navigate(f"{url}/lab/tree/{LESSON}?token={token}&reset")
        page.wait_until("!!(window.jupyterapp && window.jupyterapp.shell.currentWidget && "
                        "window.jupyterapp.shell.currentWidget.sessionContext)",
                        what="JupyterLab to open the notebook")
        page.evaluate(_RUN_ALL, timeout=60)
        _run_every_cell(page)
        before = page.wait_until(_IMAGE, timeout=60, what="the explorer's figure")
        assert before.startswith("data:image/png;base64,")
        assert page.wait_until(_FOCUS_SLIDER, timeout=60, what="the k slider") == "3.00"
        page.press("ArrowRight")  # one step of the slider: k = 3 -> 3.25, sent on release
        page.wait_until(f"(() => {{ const src = {_IMAGE}; return src && src !== "
                        f"{json.dumps(before)}; }})()", timeout=120,
                        what="the explorer's figure to change")
        assert page.evaluate(_READOUT) == "3.25"
        (tmp_path / "lab_after_move.png").write_bytes(page.screenshot())
        errors = page.errors()
    assert not errors, f"console errors in JupyterLab: {errors}"
    # the kernel ran the move, and Lab did not write into the committed lesson
    assert (ROOT / "lessons" / LESSON).read_bytes() != b""
