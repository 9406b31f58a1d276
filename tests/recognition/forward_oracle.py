"""A second Forward pass for the recogniser's tests: plain log-space
recursion over one diagonal Gaussian per state, no scaling, no batching."""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp


def forward_log(startprob, transmat, means, variances, x, end_in_last_state=False) -> float:
    """log P(x | model) for x (T, d), means and variances (S, d); with
    ``end_in_last_state`` only the paths that end in the last state count."""
    log_b = -0.5 * (np.log(2 * np.pi * variances)[None]
                    + (x[:, None, :] - means[None]) ** 2 / variances[None]).sum(axis=-1)
    with np.errstate(divide="ignore"):
        log_a, log_pi = np.log(transmat), np.log(startprob)
    alpha = log_pi + log_b[0]
    for t in range(1, len(x)):
        alpha = logsumexp(alpha[:, None] + log_a, axis=0) + log_b[t]
    return float(alpha[-1]) if end_in_last_state else float(logsumexp(alpha))
