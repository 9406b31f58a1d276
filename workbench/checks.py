"""Input checks shared by the stages, so that one rule gives one error message.

check_positions   joint positions, array (F, P, 3): every stage that takes positions
check_up_axis     the vertical axis, 0, 1 or 2
NotFittedError    a model or pipeline used before ``fit``

Only numpy is imported here: every stage can use it without pulling in more.
"""

from __future__ import annotations

import numpy as np

__all__ = ["NotFittedError", "check_positions", "check_up_axis"]


class NotFittedError(ValueError, AttributeError):
    """Raised when a model is used before it was fitted (or loaded).

    A ValueError (bad use of an object, shown as one line by the command line)
    and an AttributeError (the fitted attributes are missing), as scikit-learn's
    exception of the same name.
    """


def check_positions(positions, name: str = "positions", *, shape: tuple | None = None, min_frames: int = 1,
                    min_points: int = 1) -> np.ndarray:
    """``positions`` as a float64 array of shape (F, P, 3), checked.

    Parameters
    ----------
    positions : array-like (F, P, 3)
    name : what the error messages call it
    shape : the exact shape expected (for a second array that must match a first)
    min_frames, min_points : the smallest F and P accepted

    Raises ValueError naming the array and, for a NaN or an infinity, the first frame holding one.
    """
    array = np.asarray(positions, dtype=np.float64)
    if array.ndim != 3 or array.shape[2] != 3:
        raise ValueError(f"{name} must have shape (F, P, 3), got {array.shape}")
    if array.shape[0] < min_frames or array.shape[1] < min_points:
        raise ValueError(f"{name} must have shape (F, P, 3) with F >= {min_frames} and P >= {min_points}, "
                         f"got {array.shape}")
    if shape is not None and array.shape != tuple(shape):
        raise ValueError(f"{name} has shape {array.shape}, expected {tuple(shape)}")
    finite = np.isfinite(array).all(axis=(1, 2))
    if not finite.all():
        raise ValueError(f"{name} has a non-finite value at frame {int(np.flatnonzero(~finite)[0])}")
    return array


def check_up_axis(up_axis) -> int:
    """The up axis as an int, 0 (x), 1 (y) or 2 (z)."""
    if isinstance(up_axis, bool) or up_axis not in (0, 1, 2):
        raise ValueError(f"up_axis must be 0, 1 or 2, got {up_axis!r}")
    return int(up_axis)
