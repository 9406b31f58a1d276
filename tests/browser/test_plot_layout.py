"""The workbench's plots read from the back of a room, checked on the SVG geometry at 1280 x 800.

For every plot shown in every step (after training, so the curves and the
table of answers exist): no legend lies on a plotting area, no text is cut
by its figure's edge, axis labels sit outside the plotting area, and the
text is at least 16 px (tick labels at least 14 px).
"""

from __future__ import annotations

import pytest

from . import lab, session
from .server import recorded_page

pytestmark = pytest.mark.browser

# Runs in the page: the geometry of every visible bqplot figure and HTML legend.
_GEOMETRY = """() => {
  const box = (el) => { const r = el.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; };
  const visible = (el) => { const r = el.getBoundingClientRect(); return r.width > 0 && r.height > 0; };
  const figures = [];
  for (const svg of document.querySelectorAll('.jp-OutputArea-output .bqplot svg.svg-figure')) {
    if (!visible(svg)) continue;
    const area = svg.querySelector('.plotarea_background') || svg.querySelector('.plotarea_events');
    const texts = [...svg.querySelectorAll('text')].filter(t => visible(t) && t.textContent.trim() &&
        getComputedStyle(t).display !== 'none' && getComputedStyle(t).visibility !== 'hidden' &&
        !t.closest('.mark'))
      .map(t => ({text: t.textContent.trim(), box: box(t), size: parseFloat(getComputedStyle(t).fontSize),
                  axislabel: t.classList.contains('axislabel'), tick: !!t.closest('.tick')}));
    const legends = [...svg.querySelectorAll('.legend')].filter(visible).map(box);
    figures.push({box: box(svg), area: area ? box(area) : null, texts, legends,
                  title: (svg.querySelector('.mainheading') || {}).textContent || ''});
  }
  const htmlLegends = [...document.querySelectorAll('.jp-OutputArea-output .widget-html')]
    .filter(el => visible(el) && el.querySelector('span[style*="height:5px"]')).map(box);
  return {figures, htmlLegends};
}"""


def _overlap(a, b, slack=1.0) -> bool:
    return a[0] < b[2] - slack and b[0] < a[2] - slack and a[1] < b[3] - slack and b[1] < a[3] - slack


def _inside(inner, outer, slack=1.0) -> bool:
    return (inner[0] >= outer[0] - slack and inner[1] >= outer[1] - slack and inner[2] <= outer[2] + slack
            and inner[3] <= outer[3] + slack)


def check_geometry(geometry) -> list[str]:
    """Every problem found in one page's geometry (empty when it reads well)."""
    problems = []
    areas = [f["area"] for f in geometry["figures"] if f["area"]]
    for legend in geometry["htmlLegends"]:
        problems += [f"an HTML legend {legend} lies on a plotting area {area}" for area in areas
                     if _overlap(legend, area)]
    for figure in geometry["figures"]:
        name = figure["title"] or str(figure["box"])
        problems += [f"{name}: a bqplot legend is drawn on the plot" for legend in figure["legends"]
                     if figure["area"] and _overlap(legend, figure["area"])]
        for text in figure["texts"]:
            if not _inside(text["box"], figure["box"]):
                problems.append(f"{name}: {text['text']!r} is cut by the figure's edge")
            if text["axislabel"] and figure["area"] and _overlap(text["box"], figure["area"]):
                problems.append(f"{name}: the axis label {text['text']!r} is inside the plotting area")
            smallest = 14 if text["tick"] else 16
            crowded = [other["text"] for other in figure["texts"] if other is not text and other["tick"]
                       and text["tick"] and _overlap(text["box"], other["box"], slack=2.0)]
            if crowded:
                problems.append(f"{name}: the tick label {text['text']!r} runs into {crowded[0]!r}")
            if text["size"] < smallest:
                problems.append(f"{name}: {text['text']!r} is {text['size']} px (< {smallest})")
    return problems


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
    for expected in ("HTML legend", "bqplot legend", "inside the plotting area", "12 px", "cut by", "runs into"):
        assert expected in found


@pytest.fixture(scope="module")
def trained_page(lab_server, browser, artifacts):
    with recorded_page(browser, 1280, 800) as page:
        run = lab.run_notebook(page, lab_server, session.NOTEBOOK, artifacts)
        assert run.errors == []
        page.evaluate("() => window.jupyterapp.shell.collapseLeft()")
        lab.kernel_eval(page, "app.panel('train').train(wait=True)", timeout_s=300)
        yield page


def test_no_legend_on_data_and_no_clipped_label_in_any_step(trained_page, artifacts):
    page = trained_page
    buttons = session.step_buttons(page)
    problems, figures = [], 0
    for number, title in enumerate(buttons.all_inner_texts(), start=1):
        if not buttons.nth(number - 1).is_enabled():
            continue
        session.open_step(page, title, settle_ms=1500)
        output = session.app_output(page)
        # every figure of the step on screen in turn (the page is 800 px tall)
        for figure in output.locator(".bqplot:visible").all():
            figure.scroll_into_view_if_needed()
        page.wait_for_timeout(300)
        geometry = page.evaluate(_GEOMETRY)
        figures += len(geometry["figures"])
        problems += [f"step {title!r}: {p}" for p in check_geometry(geometry)]
        session.save_app_screenshot(page, artifacts / f"plots-step{number}.png")
    assert figures >= 8, figures
    assert problems == []
