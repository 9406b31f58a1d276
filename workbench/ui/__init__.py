"""The JupyterLab workbench: widget panels in the paper's order. This is the only
subpackage that imports ipywidgets, pythreejs and bqplot."""
