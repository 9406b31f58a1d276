"""Adaptation to the environment (paper section 6): the ground constraint and the
automatic camera."""
