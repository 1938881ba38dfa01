"""What the grader keeps of a worker's result (grading/schema.py): figures by their size."""

from __future__ import annotations

import base64
import io
import struct
import zlib

import matplotlib.pyplot as plt

from adaptive_audit.grading.schema import MAX_FIGURE_PIXELS, clean_result, png_size


def _png_header(width: int, height: int) -> str:
    """A PNG of one IHDR chunk declaring ``width`` x ``height`` pixels, built by hand
    from the PNG specification (signature, then length, type, data and CRC)."""
    data = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    chunk = struct.pack(">I", len(data)) + b"IHDR" + data
    crc = struct.pack(">I", zlib.crc32(b"IHDR" + data))
    return base64.b64encode(b"\x89PNG\r\n\x1a\n" + chunk + crc).decode()


def _drawn_png() -> str:
    figure, axes = plt.subplots(figsize=(2, 1), dpi=50)
    axes.plot([0, 1])
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    plt.close(figure)
    return base64.b64encode(buffer.getvalue()).decode()


def test_png_size_reads_the_header_only():
    assert png_size(_drawn_png()) == (100, 50)  # 2 x 1 inches at 50 dpi
    assert png_size(_png_header(13000, 13000)) == (13000, 13000)
    assert png_size(base64.b64encode(b"GIF89a" + bytes(30)).decode()) is None
    assert png_size("not base64 at all!") is None
    assert png_size("") is None


def test_a_figure_bomb_is_dropped_before_anything_decodes_it():
    drawn, bomb = _drawn_png(), _png_header(13000, 13000)
    side = int(MAX_FIGURE_PIXELS ** 0.5)
    at_limit, over = _png_header(side, side), _png_header(side + 1, side + 1)
    gif = base64.b64encode(b"GIF89a" + bytes(30)).decode()
    result = clean_result({"status": "executed", "figures": [
        {"cell": 1, "png": drawn}, {"cell": 2, "png": bomb}, {"cell": 3, "png": at_limit},
        {"cell": 4, "png": over}, {"cell": 5, "png": gif}, {"cell": 6, "png": drawn + "é"},
        {"cell": 7, "png": "A" * 101}, {"cell": True, "png": drawn},
        {"cell": -1, "png": drawn}, {"cell": "8", "png": drawn}]}, 12, 100 + len(drawn))
    assert [f["cell"] for f in result["figures"]] == [1, 3]
    assert result["notes"] == [
        "a figure of cell 2 has 13000 x 13000 pixels, over the limit of 4,000,000 pixels: "
        "not shown",
        f"a figure of cell 4 has {side + 1} x {side + 1} pixels, over the limit of 4,000,000 "
        "pixels: not shown",
        "a figure of cell 5 is not a PNG: not shown",
        "a figure of cell 6 is not a PNG: not shown",  # not base64 past the header
        "a figure of cell 7 is not a PNG: not shown"]  # nor is this, though short


def test_a_figure_over_the_size_cap_is_named():
    result = clean_result({"status": "executed", "figures": [
        {"cell": 2, "png": _drawn_png()}]}, 12, 100)
    assert result["figures"] == []
    assert result["notes"] == ["a figure of cell 2 is larger than 100 characters: not shown"]
