"""A real JupyterLab server and headless Chromium for the browser tests and the
browser benchmark (plain functions; tests/browser/conftest.py wraps them as
fixtures).

The server runs on a copy of notebooks/ in a temporary folder (with ../shared
beside it linked, so real data is found the same way as in the project), so
running the notebooks here never rewrites the project's files; the notebooks
find the bundled sample data through the package (workbench.resources).
Every process of a lab (the server and its kernels) is stopped when it ends,
also after a failure or an interruption (see processes.py).
Jupyter's config, data and runtime folders are temporary too; the venv's
share/jupyter stays on JUPYTER_PATH so the widget extensions (ipywidgets,
pythreejs, bqplot, ipycanvas) load. The news/update toast is switched off in
the temporary user settings so it cannot cover the page.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from .processes import stop_marked

PROJECT_ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = PROJECT_ROOT / "notebooks"
SHARED = PROJECT_ROOT.parent / "shared"
CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = PROJECT_ROOT / "test-artifacts" / "browser"

# From ../shared/notes/3d-stack.md: SwiftShader gives WebGL without a GPU.
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]

# Browser console errors that are known and harmless, with the reason.
HARMLESS_CONSOLE_ERRORS = (
    # pythreejs 2.4 logs this once when a BufferAttribute's state is set before
    # its three.js object exists; the attribute is set again right after and the
    # scene renders (seen and documented in ../shared/notes/3d-stack.md).
    "Error setting state: t.on is not a function",
    # The browser asks for a favicon/static file the server does not have.
    "Failed to load resource: the server responded with a status of 404",
    # JupyterLab probes optional server extensions (lsp, terminals...) that are
    # not installed; these are the lab's, not our widgets'.
    "Failed to fetch",
    # A markdown cell's picture kept as an attachment (notebook 00's still image): the
    # browser tries the raw ``attachment:`` URL once before JupyterLab's resolver puts
    # the picture's data in its place; the picture then shows (seen on the screenshot).
    "Failed to load resource: net::ERR_UNKNOWN_URL_SCHEME",
    # anywidget 0.9 rejects a model's ``ready`` promise when its script has not
    # started within 2 s (``AbortSignal.timeout(2000)``) and logs this; the model
    # goes on starting. Seen on a busy page drawing in software WebGL, in some
    # whole-suite runs only. What the anywidget models do is asserted by their own
    # browser tests (the page clock in test_live.py, the wheel zoom in
    # test_class_views.py, the keyframes in place in the live press test).
    "[anywidget] Failed to initialize model.",
)

# Settings written to the temporary user-settings folder before the lab starts.
LAB_SETTINGS = {
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {
        "fetchNews": "false",
        "checkForUpdates": False,
    },
}


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


# Every process of one lab (the server, its kernels) carries WORKBENCH_LAB=<id>.
LAB_MARKER = "WORKBENCH_LAB"


def _stop(process: subprocess.Popen, lab_id: str) -> None:
    """Ask the server to shut down (it stops its kernels); kill it if it is still
    there after 20 s; then stop whatever of this lab is left (kernels run in
    sessions of their own, so they outlive a killed server)."""
    process.terminate()
    try:
        process.wait(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    stop_marked(lab_id, LAB_MARKER, grace_s=5)


@dataclass
class LabServer:
    """A running JupyterLab: where it listens and which folder it serves."""

    url: str
    root: Path  # the temporary project copy (notebooks/)
    notebooks: Path
    log: Path

    def stop_kernels(self) -> int:
        """End every notebook session of this lab and shut down every kernel
        (through its REST API); return how many kernels there were.

        A closed page leaves its session and kernel running, as JupyterLab does
        for people, and the next page that opens the same notebook joins that
        kernel, with every app the earlier pages made still alive in it and
        still sending to the page. A test module that is done with its
        notebooks ends them, so each module starts from a fresh kernel and the
        kernels of earlier modules do not share the two cores with later ones."""
        def delete(path: str) -> None:
            request = urllib.request.Request(f"{self.url}{path}", method="DELETE")
            with urllib.request.urlopen(request, timeout=30):
                pass

        def listed(path: str) -> list:
            with urllib.request.urlopen(f"{self.url}{path}", timeout=10) as response:
                return json.load(response)

        kernels = listed("/api/kernels")
        for session in listed("/api/sessions"):
            delete(f"/api/sessions/{session['id']}")
        for kernel in listed("/api/kernels"):
            delete(f"/api/kernels/{kernel['id']}")
        return len(kernels)

    def workspace_url(self, notebook: str) -> str:
        """A URL that opens ``notebook`` alone, in a workspace nobody used before."""
        return f"{self.url}/lab/workspaces/t{uuid.uuid4().hex[:10]}/tree/{notebook}?reset"


@contextmanager
def start_lab(base: Path, artifacts: Path = ARTIFACTS):
    """Run JupyterLab on a copy of notebooks/ made in ``base``; yield a LabServer.

    The token is off: the server listens on 127.0.0.1 only and lives as long as
    the tests (``workbench lab`` keeps JupyterLab's token for people).
    """
    root = base / "project"
    shutil.copytree(NOTEBOOKS, root / "notebooks", ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    if SHARED.exists():
        (base / "shared").symlink_to(SHARED, target_is_directory=True)
    home = base / "jupyter"
    settings = home / "user-settings"
    for name, values in LAB_SETTINGS.items():
        target = settings / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps(values))
    lab_id = uuid.uuid4().hex
    env = dict(os.environ)
    env.update(
        JUPYTER_CONFIG_DIR=str(home / "config"),
        JUPYTER_DATA_DIR=str(home / "data"),
        JUPYTER_RUNTIME_DIR=str(home / "runtime"),
        JUPYTER_PATH=str(Path(sys.prefix) / "share" / "jupyter"),
        IPYTHONDIR=str(home / "ipython"),
        WORKBENCH_RECORDINGS=str(root / "recordings"),
        # The phone source listens on this computer only, with its certificate kept here.
        WORKBENCH_PHONE_ADDRESS="127.0.0.1",
        XDG_DATA_HOME=str(home / "xdg-data"),
        JUPYTER_PLATFORM_DIRS="1",
        **{LAB_MARKER: lab_id},
        PYDEVD_DISABLE_FILE_VALIDATION="1",
    )
    port = _free_port()
    log = base / "jupyterlab.log"
    command = [
        sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={port}",
        "--ServerApp.port_retries=0",
        "--ServerApp.token=", "--ServerApp.password=", "--ServerApp.ip=127.0.0.1",
        "--ServerApp.disable_check_xsrf=True",
        "--LabApp.expose_app_in_browser=True", "--allow-root",
        f"--ServerApp.root_dir={root / 'notebooks'}",
        f"--LabApp.user_settings_dir={settings}",
        f"--LabApp.workspaces_dir={home / 'workspaces'}",
    ]
    with open(log, "w") as log_file:
        # A session of its own: Ctrl-C reaches the test process, which stops the server in order.
        process = subprocess.Popen(command, env=env, stdout=log_file, stderr=subprocess.STDOUT, cwd=root,
                                   start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 90
        while True:
            if process.poll() is not None:
                raise RuntimeError(f"JupyterLab exited with {process.returncode}:\n{log.read_text()[-3000:]}")
            try:
                with urllib.request.urlopen(f"{url}/api/status", timeout=2) as response:
                    if response.status == 200:
                        break
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                pass
            if time.monotonic() > deadline:
                raise RuntimeError(f"JupyterLab did not answer in 90 s:\n{log.read_text()[-3000:]}")
            time.sleep(0.3)
        yield LabServer(url=url, root=root, notebooks=root / "notebooks", log=log)
    finally:
        _stop(process, lab_id)
        artifacts.mkdir(parents=True, exist_ok=True)
        if log.exists():
            shutil.copy(log, artifacts / "jupyterlab.log")


@dataclass
class ConsoleLog:
    """Console messages and page errors seen by one page."""

    messages: list[tuple[str, str]] = field(default_factory=list)

    def errors(self) -> list[str]:
        """Errors that are not on the known-harmless list."""
        return [
            text for kind, text in self.messages
            if kind in ("error", "pageerror") and not any(h in text for h in HARMLESS_CONSOLE_ERRORS)
        ]



def chromium_missing() -> str | None:
    """Why the browser cannot run here (with how to fix it), or None when it can."""
    if not CHROMIUM.exists():
        return (f"{CHROMIUM} not found: the browser tests need Debian's chromium "
                "(sudo apt-get install chromium, or `make browser`)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the browser tests need the playwright package (pip install -e '.[test]')"
    return None


@contextmanager
def launch_chromium():
    """Headless Debian Chromium driven by Playwright (never Playwright's own download)."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        instance = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield instance
        finally:
            instance.close()


@contextmanager
def recorded_page(browser, width: int = 1280, height: int = 900):
    """A fresh page whose console is recorded in ``page.console_log``; closed afterwards."""
    context = browser.new_context(viewport={"width": width, "height": height})
    page = context.new_page()
    log = ConsoleLog()
    page.on("console", lambda message: log.messages.append((message.type, message.text)))
    page.on("pageerror", lambda error: log.messages.append(("pageerror", str(error))))
    page.console_log = log
    try:
        yield page
    finally:
        context.close()
