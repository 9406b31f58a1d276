"""Screenshots of every workbench step and of chosen notebooks at 1280 x 800.

    python -m tests.browser.screenshots OUT_DIR [NOTEBOOK ...]

Runs notebook 00 in a JupyterLab started as the browser tests start it, opens
every unlocked step, scrolls the app's top to the top of the notebook and
saves what a 1280 x 800 screen shows with the side bar closed (``stepN.png``), then the app alone
(``app-stepN.png``); each further notebook is run and saved whole
(``NAME.png``). For looking at the pages, and for the README's pictures.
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


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0] if argv else "test-artifacts/screens").resolve()
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as base, start_lab(Path(base)) as server, launch_chromium() as browser:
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
        for notebook in argv[1:]:
            with recorded_page(browser, 1280, 800) as page:
                run = lab.run_notebook(page, server, notebook, out, timeout_s=300)
                page.screenshot(path=str(out / f"{Path(notebook).stem}.png"), full_page=True)
                print(notebook, "errors:", run.errors, "blank:", run.blank_views, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
