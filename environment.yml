# Conda environment for the cartoon-motion workbench (conda-forge).
#   conda env create -f environment.yml && conda activate cartoon-motion-workbench
#   pip install --no-deps -e .
# The bounds are the same as in pyproject.toml; tests/test_packaging.py checks it.
name: cartoon-motion-workbench
channels:
  - conda-forge
dependencies:
  - python>=3.11
  - pip
  - numpy>=1.26,<3
  - scipy>=1.11,<2
  - scikit-learn>=1.4,<2
  - jupyterlab>=4.1,<5
  - ipywidgets>=8.1,<9
  - pythreejs>=2.4,<3
  - bqplot>=0.12.40,<0.14
  - traitlets>=5.9,<6
  - ipycanvas>=0.14,<0.15
  - platformdirs>=4,<5
  - pip:
      # The Cython binding of hidapi (modules `hid` and `hidraw`) is on PyPI only.
      - hidapi>=0.14,<0.16
