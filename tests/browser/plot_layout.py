"""Whether the workbench's plots read from the back of a room, from the SVG
geometry of the page: no legend lies on a plotting area, no text is cut by its
figure's edge, axis and tick labels sit outside the plotting area, and the text is at
least 16 px (tick labels at least 14 px). Used by the class-views tour
(tests/browser/test_class_views.py); the checker's own test is in
test_plot_layout.py.
"""

from __future__ import annotations

# Runs in the page: the geometry of every visible bqplot figure and HTML legend.
_GEOMETRY = """() => {
  const box = (el) => { const r = el.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; };
  const visible = (el) => { const r = el.getBoundingClientRect(); return r.width > 0 && r.height > 0; };
  const figures = [];
  // A bqplot figure draws its axes (ticks, axis labels, the plotting area's background) in
  // one svg (svg-background) and its marks, title and legend in another (svg-figure).
  for (const figure of document.querySelectorAll('.jp-OutputArea-output .bqplot')) {
    const svg = figure.querySelector('svg.svg-figure');
    if (!svg || !visible(svg)) continue;
    const area = figure.querySelector('.plotarea_background') || figure.querySelector('.plotarea_events');
    const texts = [...figure.querySelectorAll('svg text')].filter(t => visible(t) && t.textContent.trim() &&
        getComputedStyle(t).display !== 'none' && getComputedStyle(t).visibility !== 'hidden' &&
        !t.closest('.mark'))
      // a colour axis puts its label's class and size on a tspan inside the text
      .map(t => ({text: t.textContent.trim(), box: box(t),
                  size: Math.max(...[t, ...t.querySelectorAll('tspan')].map(e => parseFloat(getComputedStyle(e).fontSize))),
                  axislabel: t.classList.contains('axislabel') || !!t.querySelector('.axislabel'),
                  tick: !!t.closest('.tick')}));
    const legends = [...figure.querySelectorAll('.legend')].filter(visible).map(box);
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
            if text["text"].lower() in ("nan", "undefined", "null", "inf", "-inf"):
                problems.append(f"{name}: a label reads {text['text']!r}")
            if text["tick"] and figure["area"] and _overlap(text["box"], figure["area"]):
                # on a heat map the cells hide it: a column label centred on its tick is cut in half
                problems.append(f"{name}: the tick label {text['text']!r} lies on the plotting area")
            smallest = 14 if text["tick"] else 16
            crowded = [other["text"] for other in figure["texts"] if other is not text and other["tick"]
                       and text["tick"] and _overlap(text["box"], other["box"], slack=2.0)]
            if crowded:
                problems.append(f"{name}: the tick label {text['text']!r} runs into {crowded[0]!r}")
            if text["size"] < smallest:
                problems.append(f"{name}: {text['text']!r} is {text['size']} px (< {smallest})")
    return problems


def page_geometry(page):
    """What ``check_geometry`` reads: every visible figure and HTML legend of the page."""
    return page.evaluate(_GEOMETRY)
