"""The report's evidence: what its cache key covers (report/evidence.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from adaptive_audit.report.evidence import code_fingerprint

PACKAGE = Path(__file__).resolve().parent.parent / "src" / "adaptive_audit"


@pytest.mark.parametrize("changed, matters", [
    ("simulate.py", True),                      # the core the experiments run on
    ("plants/rohrs.py", True),                  # a failure-table row's plant
    ("templates/design_audit.html.j2", True),   # the report's own template
    ("ports/cpp/adaptive_port.cpp", True),      # a port's source (package data)
    ("report/evidence.py", True),
    ("grading/grader.py", False),               # computes nothing the report shows
])
def test_the_cache_key_follows_what_the_report_computes_from(monkeypatch, changed, matters):
    target = (PACKAGE / changed).resolve()
    assert target.is_file()
    before = code_fingerprint()
    original = Path.read_bytes

    def read_bytes(self: Path) -> bytes:
        data = original(self)
        return data + b"\n# edited" if self.resolve() == target else data

    monkeypatch.setattr(Path, "read_bytes", read_bytes)
    assert (code_fingerprint() != before) is matters
