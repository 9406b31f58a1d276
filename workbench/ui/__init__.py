"""The JupyterLab workbench: widget panels in the paper's order. This is the only
subpackage that imports ipywidgets, pythreejs and bqplot.

``from workbench.ui import Workbench; Workbench()`` shows the app.
"""


def __getattr__(name):
    if name == "Workbench":
        from workbench.ui.app import Workbench

        return Workbench
    raise AttributeError(f"module 'workbench.ui' has no attribute {name!r}")


__all__ = ["Workbench"]
