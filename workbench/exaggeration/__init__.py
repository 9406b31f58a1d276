"""Motion exaggeration (paper section 5.1): the velocity-curve method and the
Cartoon Animation Filter of Wang et al. (2006) beside it."""
