"""The character (paper section 5.2): 16 limb meshes, their deformation, morph
targets for real-time playback and glTF export."""
