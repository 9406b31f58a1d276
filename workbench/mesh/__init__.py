"""The character (paper section 5.2): 16 limb meshes, their deformation, morph
targets for real-time playback and glTF export.

character.py   the 16 segment meshes built from a skeleton and its body map
deform.py      equations 8-9 over all frames, segment world frames, morph targets
animation.py   plain arrays for keyframe tracks (the UI makes pythreejs objects)
gltf.py        .glb export and the Khronos validator
"""

from workbench.mesh.animation import character_animation

__all__ = ["character_animation"]
