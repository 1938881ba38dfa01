"""Feedback per student and the summary (grading/feedback.py)."""

from __future__ import annotations

import pytest
from markupsafe import escape

from grading_support import ROOT

# these files read the graded batch of conftest.py (a session fixture, made once per
# xdist worker): one group keeps them on one worker, so it is graded once
pytestmark = pytest.mark.xdist_group("graded-batch")


def test_feedback_never_shows_hidden_checks(batch):
    _, out, _, _, _ = batch
    html = (out / "feedback" / "good.ipynb.html").read_text()
    assert "Score: <span id=\"score-value\">7</span> / " in html
    assert "hidden check passed" in html
    hidden_source = (ROOT / "instructor" / "adaptive_audit_instructor" / "hidden.py").read_text()
    for literal in ("(0.3, 5.0, 2.0)", "(0.1, 2.0, 3.9)", "1.0, 10.0, 7.0"):
        assert literal in hidden_source and literal not in html
    summary = (out / "summary.html").read_text()
    assert "data:image/png;base64," in summary


def test_the_summary_says_whether_the_batch_ran_sandboxed(batch):
    _, out, run, _, _ = batch
    summary = (out / "summary.html").read_text()
    sandbox = str(escape(run.sandbox))  # as the autoescaping template writes it
    if run.sandboxed:
        assert '<div class="verdict justified" id="sandbox">' in summary
        assert (f"Every submission ran sandboxed ({sandbox}): no network, only its scratch "
                "copy writable, solutions and checks hidden.") in summary
        assert "Not sandboxed" not in summary
    else:
        assert '<div class="verdict revise" id="sandbox">' in summary
        assert (f"<strong>Not sandboxed:</strong> {sandbox}. Submissions ran with the "
                "grader's own permissions.") in summary
        assert "ran sandboxed" not in summary
