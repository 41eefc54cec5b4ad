"""A fast lossless PNG writer for the sensors' images: numpy does PNG's row filter, ISA-L deflates.

Generating an RGB-D dataset writes two PNGs a frame, and with zlib (OpenCV's encoder, even with Huffman
coding only) they cost about a third of the frame's CPU time. Intel's ISA-L deflate (the ``isal`` wheel,
0.3 MB) compresses the same filtered rows 3-5x faster at level 1, into files about as small on these
noisy images; without it the writer falls back to the standard library's zlib (Huffman coding only,
level 1), which is slower but writes the same image. Either way the file is a plain PNG -- any reader
decodes it, bit for bit equal to the array written.

Every row gets PNG's "up" filter (the byte-wise difference to the row above, modulo 256): on depth and
colour images it leaves small residuals, and numpy computes it for the whole image in one subtraction.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

try:
    from isal import isal_zlib as _deflate_lib

    def _deflate(data) -> bytes:
        return _deflate_lib.compress(data, 1)
except ImportError:  # pragma: no cover - the project depends on isal; a stripped install still writes PNGs
    def _deflate(data) -> bytes:
        c = zlib.compressobj(1, zlib.DEFLATED, 15, 9, zlib.Z_HUFFMAN_ONLY)
        return c.compress(data) + c.flush()

SIGNATURE = b"\x89PNG\r\n\x1a\n"
_FILTER_UP = 2
_COLOUR_TYPE = {1: 0, 3: 2, 4: 6}          # channels -> PNG colour type: grey, RGB, RGBA


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(data, zlib.crc32(kind)))


def encode_png(img: np.ndarray) -> bytes:
    """The PNG file of ``img``: ``(H, W)`` grey, ``(H, W, 3)`` RGB or ``(H, W, 4)`` RGBA, uint8 or uint16
    (channels in that order, as in memory: no BGR swap)."""
    a = np.asarray(img)
    if a.dtype not in (np.uint8, np.uint16) or a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[2] not in _COLOUR_TYPE):
        raise ValueError(f"PNG image must be (H, W[, 3|4]) uint8 or uint16, got {a.shape} {a.dtype}")
    h, w = a.shape[:2]
    if h < 1 or w < 1:
        raise ValueError(f"PNG image must have at least one pixel, got {a.shape}")
    channels = 1 if a.ndim == 2 else a.shape[2]
    # PNG stores 16-bit samples big-endian; the filter works on bytes either way
    rows = (a.astype(">u2") if a.dtype == np.uint16 else np.ascontiguousarray(a)).view(np.uint8).reshape(h, -1)
    filtered = np.empty((h, rows.shape[1] + 1), dtype=np.uint8)
    filtered[:, 0] = _FILTER_UP
    filtered[0, 1:] = rows[0]                        # "up" on the first row: the row above counts as zeros
    np.subtract(rows[1:], rows[:-1], out=filtered[1:, 1:])   # uint8 arithmetic wraps: modulo 256, as PNG's
    header = struct.pack(">IIBBBBB", w, h, 8 * a.itemsize, _COLOUR_TYPE[channels], 0, 0, 0)
    return SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", _deflate(filtered)) + _chunk(b"IEND", b"")
