"""The numpy PNG reader agrees with Pillow on every row filter (no browser needed)."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from .pngdecode import decode_png, decode_png_numpy


@pytest.mark.parametrize("mode", ["RGB", "RGBA"])
def test_numpy_decoder_matches_pillow(mode):
    rng = np.random.default_rng(7)
    # Smooth gradients plus noise make the encoder pick all five filters.
    y, x = np.mgrid[0:37, 0:53]
    channels = 4 if mode == "RGBA" else 3
    pixels = np.stack([(x * 4 + y * c) % 256 for c in range(channels)], axis=-1)
    pixels[::5] = rng.integers(0, 256, size=pixels[::5].shape)
    pixels = pixels.astype(np.uint8)
    buffer = io.BytesIO()
    Image.fromarray(pixels).save(buffer, format="PNG", optimize=True)
    decoded = decode_png_numpy(buffer.getvalue())
    np.testing.assert_array_equal(decoded, pixels)
    rgba = decode_png(buffer.getvalue())
    np.testing.assert_array_equal(rgba[..., :channels], pixels)


def test_rejects_non_png():
    with pytest.raises(ValueError, match="not a PNG"):
        decode_png_numpy(b"GIF89a....")
