"""Gesture capture (paper section 4): the Wii Remote over hidapi, recordings on
disk, replayed and simulated sources, and the magnitude and duration of a gesture."""
