"""Feedback per student and the summary (grading/feedback.py)."""

from __future__ import annotations

from grading_support import ROOT


def test_feedback_never_shows_hidden_checks(batch):
    _, out, _, _, _ = batch
    html = (out / "feedback" / "good.ipynb.html").read_text()
    assert "Score: <span id=\"score-value\">7</span> / " in html
    assert "hidden check passed" in html
    hidden_source = (ROOT / "instructor" / "adaptive_audit_instructor" / "hidden.py").read_text()
    for literal in ("(0.3, 5.0, 2.0)", "(0.1, 2.0, 3.9)", "1.0, 10.0, 10.0"):
        assert literal in hidden_source and literal not in html
    summary = (out / "summary.html").read_text()
    assert "ran sandboxed" in summary or "Not sandboxed" in summary
    assert "data:image/png;base64," in summary


