"""Screenshots of every workbench step and of chosen notebooks at 1280 x 800.

    python -m tests.browser.screenshots OUT_DIR [NOTEBOOK ...]

Runs notebook 00 in a JupyterLab started as the browser tests start it, opens
every unlocked step, scrolls the app's top to the top of the notebook and
saves what a 1280 x 800 screen shows with the side bar closed (``stepN.png``), then the app alone
(``app-stepN.png``); each further notebook is run, then saved a screen at a time
from its top to its end (``NAME-1.png``, ...). For looking at the pages, and for the README's pictures.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from . import lab, session
from .server import launch_chromium, recorded_page, start_lab


def _scroll_app_to_top(page) -> None:
    page.evaluate("""() => {
        const out = [...document.querySelectorAll('.jp-OutputArea-output')]
            .find(o => o.querySelector('.widget-button') && o.innerText.includes('Record'));
        if (out) out.scrollIntoView({block: 'start'});
    }""")
    page.wait_for_timeout(500)


def _screens_down(page, stem: Path, step_px: int = 640) -> int:
    """Scroll the open notebook from the top to its end, a screen at a time, saving
    what a 1280 x 800 screen shows at each stop (``STEM-1.png``, ...); returns how many."""
    scroller = ("() => document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) "
                ".jp-WindowedPanel-outer')")
    count, top, last = 0, 0, -1.0
    while True:
        # JupyterLab draws cells as they scroll into view and only then knows their
        # height: the end is where scrolling no longer moves.
        reached = page.evaluate(f"(top) => {{ const s = ({scroller})(); s.scrollTop = top; "
                                "return s.scrollTop; }", top)
        page.wait_for_timeout(700)
        if reached <= last or count >= 40:
            return count
        count, last = count + 1, reached
        page.screenshot(path=f"{stem}-{count}.png")
        top += step_px


def _app_steps(browser, server, out: Path) -> None:
    """Notebook 00 run, then every unlocked step: ``stepN.png`` and ``app-stepN.png``."""
    with recorded_page(browser, 1280, 800) as page:
        lab.run_notebook(page, server, session.NOTEBOOK, out)
        page.evaluate("() => window.jupyterapp.shell.collapseLeft()")  # a presenter's screen
        page.wait_for_timeout(500)
        buttons = session.step_buttons(page)
        for number, title in enumerate(buttons.all_inner_texts(), start=1):
            if not buttons.nth(number - 1).is_enabled():
                continue
            try:
                session.open_step(page, title, settle_ms=2000)
            except Exception as error:  # a slow kernel: wait, then take the picture anyway
                print(f"step {number}: {type(error).__name__}; waiting", flush=True)
                lab.wait_kernel_idle(page, 120)
                page.wait_for_timeout(3000)
            _scroll_app_to_top(page)
            page.screenshot(path=str(out / f"step{number}.png"))
            session.save_app_screenshot(page, out / f"app-step{number}.png")
            print(out / f"step{number}.png", flush=True)
        print("console errors:", page.console_log.errors())


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    app_steps = "--no-app" not in argv  # --no-app: the named notebooks only
    argv = [arg for arg in argv if arg != "--no-app"]
    out = Path(argv[0] if argv else "test-artifacts/screens").resolve()
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as base, start_lab(Path(base)) as server, launch_chromium() as browser:
        if app_steps:
            _app_steps(browser, server, out)
        for notebook in argv[1:]:
            with recorded_page(browser, 1280, 800) as page:
                run = lab.run_notebook(page, server, notebook, out, timeout_s=300)
                page.evaluate("() => window.jupyterapp.shell.collapseLeft()")
                pages = _screens_down(page, out / Path(notebook).stem)
                print(notebook, "errors:", run.errors, "blank:", run.blank_views, "screens:", pages, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
