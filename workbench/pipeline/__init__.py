"""The exaggeration pipeline: clip -> body map -> exaggerate -> ground -> camera -> mesh.

core.py       the chain of numpy stages, one place for the CLI and the app
commands.py   ``workbench exaggerate`` on top of it

The stages themselves (``workbench.motion``, ``workbench.exaggeration``,
``workbench.adaptation``, ``workbench.mesh``) know nothing of each other's
results beyond their arrays; this package is where they meet, so that every
step downstream of the exaggeration (the mesh, the camera, the exports) reads
the same final, ground-corrected result.
"""
