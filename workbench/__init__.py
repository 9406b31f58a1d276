"""The cartoon-motion workbench.

Record one gesture with a handheld accelerometer, turn it into a trained
recognizer, and let it exaggerate a motion-captured character: stretched limbs,
enlarged meshes, feet kept on the ground and a camera placed to show it best.

The subpackages follow the pipeline of the paper (Liang, "Interactive
cartoon-style motion generation of avatar"):

- ``workbench.capture``: the Wii Remote driver, recordings on disk, simulated
  and replayed sources, magnitude and duration of a gesture (section 4).
- ``workbench.recognition``: noise augmentation, spline resampling, PCA,
  Gaussian-mixture HMMs and the recognizer (section 4.1).
- ``workbench.motion``: skeletons, BVH files, forward kinematics, the body map.
- ``workbench.exaggeration``: velocity-curve exaggeration (section 5.1) and
  the Cartoon Animation Filter for comparison.
- ``workbench.mesh``: the 16-segment character and its deformation (5.2).
- ``workbench.adaptation``: the ground constraint and the camera (section 6).
- ``workbench.pipeline``: the stages chained (clip -> exaggeration -> ground ->
  camera -> mesh -> exports) for ``workbench exaggerate`` and the app.
- ``workbench.ui``: the JupyterLab panels; the only place that imports widgets.

The numpy stages never import widget libraries, so ``import workbench`` stays
light; the public classes below are loaded on first use.
"""

from importlib import import_module

__version__ = "0.1.0"

# Public name -> module that defines it. Loaded lazily so that importing the
# package does not pull in scipy, scikit-learn or the widget stack.
_PUBLIC = {
    "GaussianMixtureHMM": "workbench.recognition.hmm",
    "GestureRecognizer": "workbench.recognition.recognizer",
    "Recording": "workbench.capture.recording",
}

__all__ = ["__version__", *_PUBLIC]


def __getattr__(name):
    try:
        module_name = _PUBLIC[name]
    except KeyError:
        raise AttributeError(f"module 'workbench' has no attribute {name!r}") from None
    value = getattr(import_module(module_name), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))
