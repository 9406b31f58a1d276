"""A standalone HTML page of a widget (its embedded state) that opens offline.

``ipywidgets.embed.embed_minimal_html`` writes the widget state, but its page
loads require.js, the widget manager and each widget library from CDNs, so it
stays blank without a network. Here the same state is written with every
script inlined from this installation:

- ``@jupyter-widgets/html-manager``'s ``embed-amd.js`` (an optional node tool:
  ``make node-tools`` in a checkout, ``workbench node-tools`` after a pip
  install), which defines its modules by name and asks ``window.requirejs``
  for the widget libraries;
- each library's AMD bundle from the venv's ``share/jupyter/nbextensions``
  (``jupyter-threejs/index.js`` with ``three.js``, ``jupyter-datawidgets``,
  ``bqplot``, ``bqscales``, ``ipycanvas``), given its module name;
- the manager's icon font (Font Awesome, woff2) as data URIs in place of the
  files its CSS points to, so icons show and nothing is fetched;
- a 40-line AMD loader (``_AMD_LOADER``) standing in for require.js, which is
  not installed locally: named ``define`` plus ``requirejs(deps, ok, fail)``
  over the modules already on the page is all the manager needs offline.
"""

from __future__ import annotations

import base64
import html
import json
import re
import sys
from pathlib import Path

from workbench.resources import checkout_root, node_package, node_tools_hint

__all__ = ["standalone_html", "widget_state", "asset_paths", "assets_missing", "MissingAssets"]
# module name -> (folder under nbextensions, file)
_LIBRARIES = {
    "three": ("jupyter-threejs", "three.js"),
    "jupyter-threejs": ("jupyter-threejs", "index.js"),
    "jupyter-datawidgets": ("jupyter-datawidgets", "index.js"),
    "bqscales": ("bqscales", "index.js"),
    "bqplot": ("bqplot", "index.js"),
    "ipycanvas": ("ipycanvas", "index.js"),
}

_AMD_LOADER = """
(function () {
  var factories = {}, modules = {};
  function resolve(name) {
    if (name in modules) return modules[name].exports;
    if (!(name in factories)) { var e = new Error('module ' + name + ' is not on this page');
      e.requireModules = [name]; throw e; }
    var entry = factories[name], module = {id: name, uri: name, exports: {}, config: function () { return {}; }};
    modules[name] = module;
    var args = entry.deps.map(function (dep) {
      if (dep === 'exports') return module.exports;
      if (dep === 'module') return module;
      if (dep === 'require') return window.requirejs;
      return resolve(dep);
    });
    var value = typeof entry.factory === 'function' ? entry.factory.apply(null, args) : entry.factory;
    if (value !== undefined) module.exports = value;
    return module.exports;
  }
  window.define = function (name, deps, factory) {
    if (typeof name !== 'string') throw new Error('offline page: anonymous define() is not supported');
    if (!Array.isArray(deps)) { factory = deps; deps = []; }
    factories[name] = {deps: deps, factory: factory};
  };
  window.define.amd = {};
  window.requirejs = window.require = function (deps, ok, fail) {
    if (typeof deps === 'string') return resolve(deps);
    setTimeout(function () {
      var values;
      try { values = deps.map(resolve); } catch (error) { if (fail) { fail(error); return; } throw error; }
      if (ok) ok.apply(null, values);
    }, 0);
  };
  window.requirejs.config = function () {};
  window.requirejs.undef = function (name) { delete modules[name]; };
})();
"""


class MissingAssets(FileNotFoundError):
    """A script the offline page needs is not installed."""


def _nbextensions() -> Path:
    root = checkout_root()
    for base in (Path(sys.prefix), *([root / ".venv"] if root else [])):
        folder = base / "share" / "jupyter" / "nbextensions"
        if (folder / "jupyter-threejs" / "index.js").exists():
            return folder
    raise MissingAssets(f"{Path(sys.prefix) / 'share/jupyter/nbextensions/jupyter-threejs/index.js'}: "
                        "pythreejs's browser bundle is not installed (pip install pythreejs)")


def asset_paths() -> dict:
    """Name -> path of every script inlined in a standalone page."""
    package = node_package("@jupyter-widgets/html-manager")
    manager = None if package is None else package / "dist" / "embed-amd.js"
    if manager is None or not manager.exists():
        raise MissingAssets("the offline HTML page needs the widget HTML manager, which is not "
                            f"installed: {node_tools_hint()}")
    folder = _nbextensions()
    paths = {name: folder / sub / file for name, (sub, file) in _LIBRARIES.items()}
    paths = {name: path for name, path in paths.items() if path.exists()}
    paths["@jupyter-widgets/html-manager"] = manager
    return paths


def assets_missing() -> str | None:
    """Why a standalone page cannot be written here, in plain words with what to run; None when it can."""
    try:
        asset_paths()
    except MissingAssets as error:
        return str(error)
    return None


def _named(source: str, name: str) -> str:
    """Give the bundle's anonymous AMD ``define([...`` the module name ``name``."""
    if name == "three":  # UMD: define.amd?define(["exports"],ia)
        pattern = r'define\.amd\s*\?\s*define\(\s*\['
        replacement = f'define.amd?define("{name}",['
    else:
        pattern = r'(?m)^define\(\s*\['
        replacement = f'define("{name}",['
    named, count = re.subn(pattern, replacement, source, count=1)
    if count != 1:
        raise MissingAssets(f"the bundle for {name!r} has no anonymous AMD define to name")
    return named


def _inline_fonts(source: str, folder: Path) -> str:
    """Replace the bundle's ``<publicPath> + "<hash>.woff2"`` font URLs by data URIs."""
    def data_uri(match):
        font = folder / match.group(2)
        if not font.exists():
            return match.group(0)
        return json.dumps("data:font/woff2;base64," + base64.b64encode(font.read_bytes()).decode("ascii"))

    return re.sub(r'\b([A-Za-z_$][\w$]*)\.p\+"([0-9a-f]{16,}\.woff2)"', data_uri, source)


def _script(source: str) -> str:
    return "<script>\n" + source.replace("</script", "<\\/script") + "\n</script>"


def _references(value):
    """Widgets anywhere inside a trait value (lists, tuples and dicts, nested)."""
    from ipywidgets import Widget

    if isinstance(value, Widget):
        yield value
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from _references(item)
    elif isinstance(value, dict):
        for item in value.values():
            yield from _references(item)


def widget_state(views, drop_defaults: bool = True) -> dict:
    """The embed state of ``views`` and of every widget they refer to.

    ``ipywidgets.embed.dependency_state`` looks only one level into lists and
    dicts, and so misses, for example, the morph-target attributes of a
    pythreejs geometry (``morphAttributes = {"position": [BufferAttribute]}``).
    """
    state, pending = {}, list(views)
    while pending:
        widget = pending.pop()
        if widget.model_id in state:
            continue
        state[widget.model_id] = widget._get_embed_state(drop_defaults=drop_defaults)
        for key in widget.keys:
            pending.extend(_references(getattr(widget, key)))
    return state


# Widgets that only run front-end code talking to the kernel (anywidget: the
# ctrl + wheel zoom, the page's playback clock); a page without a kernel has no
# use for them and no script for them, so they are left out with every reference.
_KERNEL_ONLY_MODULES = {"anywidget"}


def _without_references(value, references: set):
    """``value`` with every ``IPY_MODEL_<id>`` string in ``references`` taken out
    (from lists) or set to None (in dicts), at any depth."""
    if isinstance(value, list):
        return [_without_references(item, references) for item in value
                if not (isinstance(item, str) and item in references)]
    if isinstance(value, dict):
        return {key: (None if isinstance(item, str) and item in references
                      else _without_references(item, references)) for key, item in value.items()}
    return value


def _drop_kernel_only(manager_state: dict) -> None:
    """Remove the kernel-only widgets (``_KERNEL_ONLY_MODULES``) from an embed
    state, in place, with every reference to them."""
    models = manager_state["state"]
    dropped = {model_id for model_id, model in models.items()
               if model.get("model_module") in _KERNEL_ONLY_MODULES}
    for model_id in dropped:
        del models[model_id]
    references = {f"IPY_MODEL_{model_id}" for model_id in dropped}
    for model in models.values():
        model["state"] = _without_references(model["state"], references)


def standalone_html(views, path, title: str = "Cartoon-motion workbench") -> Path:
    """Write an HTML page of ``views`` (a widget or list) with its state and every
    script inlined; it opens in a browser without a kernel or a network."""
    from ipywidgets.embed import embed_data

    views = views if isinstance(views, (list, tuple)) else [views]
    data = embed_data(views=views, state=widget_state(views), drop_defaults=True)
    _drop_kernel_only(data["manager_state"])
    for model in data["manager_state"]["state"].values():
        # The notebook holds a paused view as a running action with a time scale of 0 (the
        # playhead's way of holding a frame); on the page the action's own Play must run it.
        if model.get("model_name") == "AnimationActionModel":
            model["state"]["timeScale"] = 1.0
            model["state"]["paused"] = False
        # Multisampled whatever the kernel's page drew with (workbench.ui.graphics):
        # the page is made to be opened anywhere.
        if model.get("model_name") == "RendererModel":
            model["state"]["_antialias"] = True
    assets = asset_paths()
    scripts = [_script(_AMD_LOADER)]
    for name, file in assets.items():
        source = file.read_text(encoding="utf-8")
        if name == "@jupyter-widgets/html-manager":
            scripts.append(_script(_inline_fonts(source, file.parent)))
        else:
            scripts.append(_script(_named(source, name)))
    state = json.dumps(data["manager_state"]).replace("</", "<\\/")
    view_tags = "\n".join(
        '<script type="application/vnd.jupyter.widget-view+json">\n'
        + json.dumps(spec).replace("</", "<\\/") + "\n</script>" for spec in data["view_specs"])
    page = (f"<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"UTF-8\">\n<title>{html.escape(title)}</title>\n"
            + "\n".join(scripts) + "\n</head>\n<body>\n"
            + f'<script type="application/vnd.jupyter.widget-state+json">\n{state}\n</script>\n'
            + view_tags + "\n</body>\n</html>\n")
    from workbench.storage import atomic_write

    return atomic_write(Path(path), page, what="HTML page")
