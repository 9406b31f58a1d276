# Conda environment for the cartoon-motion workbench (conda-forge), with the test tools.
#   conda env create -f environment.yml && conda activate cartoon-motion-workbench
#   pip install --no-deps -e .
# The bounds are the same as in pyproject.toml (its dependencies and its test extra);
# tests/test_packaging.py checks it. The node tools (glTF validator, widget HTML manager)
# come from package.json: make node-tools, or workbench node-tools.
name: cartoon-motion-workbench
channels:
  - conda-forge
dependencies:
  - python>=3.11
  - pip
  - nodejs
  # the workbench
  - numpy>=1.26,<3
  - scipy>=1.11,<2
  - scikit-learn>=1.4,<2
  - jupyterlab>=4.1,<5
  - ipywidgets>=8.1,<9
  - pythreejs>=2.4.2,<3
  - bqplot>=0.13.1,<0.14
  - traitlets>=5.9,<6
  - ipycanvas>=0.14,<0.15
  - anywidget>=0.9,<1
  - matplotlib>=3.8,<4
  - ipython>=8.12
  - platformdirs>=4,<5
  - tornado>=6.2,<7
  - segno>=1.6,<2
  # the tests
  - pytest>=8,<10
  - pytest-timeout>=2.2
  - hypothesis>=6.100
  - nbval>=0.11
  - nbformat>=5.9
  - nbclient>=0.10
  - pillow>=10
  - hmmlearn>=0.3.2,<0.4
  - threadpoolctl>=3.1
  - pyyaml>=6
  - packaging>=23
  - setuptools>=77
  - distributed>=2024.1
  - pip:
      # The Cython binding of hidapi (modules `hid` and `hidraw`) is on PyPI only.
      - hidapi>=0.14,<0.16
      # PyPI's wheels (the browser tests drive Debian's chromium, not a downloaded one).
      - playwright>=1.45
      - dtaidistance>=2.3.10,<3
      - bvhio>=1.5
      - mutmut>=3.3
