"""A tiny PNG reader for the browser tests: screenshots -> numpy pixels.

Playwright returns screenshots as 8-bit RGB or RGBA, non-interlaced PNG. Pillow
decodes them when it is installed (it comes with ipycanvas); otherwise this
module decodes exactly that subset itself (zlib + the five PNG row filters), so
the pixel checks never need more than numpy and the standard library.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}  # PNG colour type -> samples per pixel


def decode_png(data: bytes) -> np.ndarray:
    """Decode a screenshot PNG to pixels (Pillow when present, else :func:`decode_png_numpy`).

    Returns
    -------
    pixels : ndarray, shape (height, width, channels), uint8
    """
    try:
        from PIL import Image
    except ImportError:
        return decode_png_numpy(data)
    import io

    with Image.open(io.BytesIO(data)) as image:
        return np.asarray(image.convert("RGBA"))


def decode_png_numpy(data: bytes) -> np.ndarray:
    """Decode an 8-bit, non-interlaced PNG with numpy and zlib only (slow on big images).

    Parameters
    ----------
    data : bytes
        The PNG file.

    Returns
    -------
    pixels : ndarray, shape (height, width, channels), uint8
    """
    if not data.startswith(_SIGNATURE):
        raise ValueError("not a PNG file (bad signature)")
    offset = len(_SIGNATURE)
    header = None
    compressed = bytearray()
    while offset < len(data):
        (length,) = struct.unpack(">I", data[offset:offset + 4])
        kind = data[offset + 4:offset + 8]
        body = data[offset + 8:offset + 8 + length]
        offset += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            compressed += body
        elif kind == b"IEND":
            break
    if header is None:
        raise ValueError("PNG without IHDR chunk")
    width, height, depth, colour, _, _, interlace = header
    if depth != 8 or interlace != 0 or colour not in _CHANNELS:
        raise ValueError(f"unsupported PNG: depth {depth}, colour type {colour}, interlace {interlace}")
    channels = _CHANNELS[colour]
    stride = width * channels
    raw = np.frombuffer(zlib.decompress(bytes(compressed)), dtype=np.uint8)
    rows = raw.reshape(height, stride + 1)
    filters, scanlines = rows[:, 0], rows[:, 1:].astype(np.int16)
    out = np.zeros((height, stride), dtype=np.int16)
    previous = np.zeros(stride, dtype=np.int16)
    # The filters depend on the row above, so rows go one at a time; within a
    # row, Sub/Average/Paeth depend on the pixel to the left as well.
    for y in range(height):
        line = scanlines[y]
        kind = filters[y]
        if kind == 0:
            current = line.copy()
        elif kind == 2:
            current = (line + previous) & 0xFF
        else:
            current = line.copy()
            for x in range(stride):
                left = current[x - channels] if x >= channels else 0
                up = previous[x]
                if kind == 1:
                    predictor = left
                elif kind == 3:
                    predictor = (left + up) >> 1
                elif kind == 4:
                    upper_left = previous[x - channels] if x >= channels else 0
                    p = left + up - upper_left
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - upper_left)
                    predictor = left if (pa <= pb and pa <= pc) else (up if pb <= pc else upper_left)
                else:
                    raise ValueError(f"bad PNG row filter {kind} in row {y}")
                current[x] = (current[x] + predictor) & 0xFF
        out[y] = current
        previous = current
    return out.astype(np.uint8).reshape(height, width, channels)
