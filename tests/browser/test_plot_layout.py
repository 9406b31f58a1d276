"""The plot-layout checker itself (tests/browser/plot_layout.py), on made-up
geometry: a legend on the data, a clipped label, small text and crowded ticks
are found; a plot that reads well passes. The app's plots are checked with it
in every step by the class-views tour (tests/browser/test_class_views.py)."""

from __future__ import annotations

from .plot_layout import check_geometry


def test_the_geometry_check_finds_overlaps_and_clipping():
    """The checker itself: a legend on the data, a clipped label, small text."""
    area = [100, 100, 400, 300]
    good = {"figures": [{"box": [50, 50, 450, 380], "area": area, "legends": [], "title": "t", "texts": [
        {"text": "time (s)", "box": [200, 330, 260, 350], "size": 16, "axislabel": True, "tick": False}]}],
        "htmlLegends": [[460, 100, 600, 200]]}
    assert check_geometry(good) == []
    bad = {"figures": [{"box": [50, 50, 450, 380], "area": area, "legends": [[300, 110, 390, 160]],
                        "title": "t", "texts": [
        {"text": "m/s", "box": [120, 150, 140, 170], "size": 12, "axislabel": True, "tick": False},
        {"text": "3.5", "box": [440, 310, 470, 325], "size": 16, "axislabel": False, "tick": True}]}],
        "htmlLegends": [[380, 120, 500, 200]]}
    found = "\n".join(check_geometry(bad))
    bad["figures"][0]["texts"].append(
        {"text": "3.7", "box": [441, 312, 471, 327], "size": 16, "axislabel": False, "tick": True})
    found = "\n".join(check_geometry(bad))
    bad["figures"][0]["texts"].append(  # a column label hanging up into the grid
        {"text": "swipe_left", "box": [200, 280, 218, 380], "size": 16, "axislabel": False, "tick": True})
    found = "\n".join(check_geometry(bad))
    assert "'swipe_left' lies on the plotting area" in found
    bad["figures"][0]["texts"].append(  # a category printed through a number format
        {"text": "NaN", "box": [150, 310, 180, 325], "size": 16, "axislabel": False, "tick": True})
    assert "a label reads 'NaN'" in "\n".join(check_geometry(bad))
    assert "'3.5' lies on the plotting area" not in found  # below the area: fine
    for expected in ("HTML legend", "bqplot legend", "inside the plotting area", "12 px", "cut by", "runs into"):
        assert expected in found
