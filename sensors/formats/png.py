"""A fast lossless PNG writer and reader for the sensors' images: numpy does PNG's row filter, ISA-L deflates.

Generating an RGB-D dataset writes two PNGs a frame, and with zlib (OpenCV's encoder, even with Huffman
coding only) they cost about a third of the frame's CPU time. Intel's ISA-L deflate (the ``isal`` wheel,
0.3 MB) compresses the same filtered rows 3-5x faster at level 1, into files about as small on these
noisy images; without it the writer falls back to the standard library's zlib (Huffman coding only,
level 1), which is slower but writes the same image. Either way the file is a plain PNG -- any reader
decodes it, bit for bit equal to the array written.

Every row gets PNG's "up" filter (the byte-wise difference to the row above, modulo 256): on depth and
colour images it leaves small residuals, and numpy computes it for the whole image in one subtraction.

:func:`decode_png` reads back what this writer writes (and any PNG whose rows are all "up"- or
"none"-filtered) about twice as fast as OpenCV -- ISA-L inflates, numpy adds each row to the one above --
and returns ``None`` for every other PNG, which a general decoder (OpenCV) then reads.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

try:
    from isal import isal_zlib as _zlib_fast

    def _deflate(data) -> bytes:
        return _zlib_fast.compress(data, 1)
except ImportError:  # pragma: no cover - the project depends on isal; a stripped install still writes PNGs
    _zlib_fast = zlib

    def _deflate(data) -> bytes:
        c = zlib.compressobj(1, zlib.DEFLATED, 15, 9, zlib.Z_HUFFMAN_ONLY)
        return c.compress(data) + c.flush()

SIGNATURE = b"\x89PNG\r\n\x1a\n"
_FILTER_NONE, _FILTER_UP = 0, 2
_COLOUR_TYPE = {1: 0, 3: 2, 4: 6}          # channels -> PNG colour type: grey, RGB, RGBA
_CHANNELS = {v: k for k, v in _COLOUR_TYPE.items()}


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


def _chunks(data: bytes):
    """``(kind, body)`` of each chunk of a PNG file after its signature, CRCs checked; ``None`` ends it early
    (truncated, or a CRC that does not match)."""
    pos, end = len(SIGNATURE), len(data)
    while pos + 12 <= end:
        (n,) = struct.unpack_from(">I", data, pos)
        if pos + 12 + n > end:
            yield None
            return
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        (crc,) = struct.unpack_from(">I", data, pos + 8 + n)
        if _zlib_fast.crc32(body, _zlib_fast.crc32(kind)) != crc:
            yield None
            return
        yield kind, body
        if kind == b"IEND":
            return
        pos += 12 + n
    yield None


def decode_png(data: bytes) -> np.ndarray | None:
    """The image of PNG file ``data`` if it is one :func:`encode_png` could have written -- 8- or 16-bit grey,
    RGB or RGBA, not interlaced, every row filtered "up" or "none" -- as ``(H, W)`` or ``(H, W, C)`` uint8 or
    uint16 (channels in file order: RGB(A); native byte order). ``None`` for any other file, and for a damaged
    one (a CRC that does not match, truncated, inflating to the wrong size): a general decoder reads it, or
    says what is wrong with it."""
    if data[:8] != SIGNATURE:
        return None
    header, idat = None, []
    for chunk in _chunks(data):
        if chunk is None:
            return None
        kind, body = chunk
        if kind == b"IHDR":
            if len(body) != 13:
                return None
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
        elif kind[0] & 0x20 == 0:           # an unknown critical chunk (a palette, ...): not ours
            return None
    if header is None or not idat:
        return None
    w, h, bits, colour, compression, filtering, interlace = header
    if bits not in (8, 16) or colour not in _CHANNELS or compression or filtering or interlace or not (w and h):
        return None
    channels, itemsize = _CHANNELS[colour], bits // 8
    stride = w * channels * itemsize
    expected = h * (stride + 1)
    try:
        d = _zlib_fast.decompressobj()
        raw = d.decompress(b"".join(idat), expected + 1)    # never more than the image: no inflation bomb
    except Exception:   # isal's and zlib's error classes differ; either way it is not an image we can read
        return None
    if len(raw) != expected:
        return None
    rows = np.frombuffer(raw, dtype=np.uint8).reshape(h, stride + 1)
    filters = rows[:, 0]
    if not np.all((filters == _FILTER_UP) | (filters == _FILTER_NONE)):
        return None
    out = np.empty((h, stride), dtype=np.uint8)
    out[0] = rows[0, 1:]                    # the first row's "up" neighbour is zeros: both filters copy it
    up = (filters == _FILTER_UP).tolist()
    # one vectorised add per row: numpy's accumulate along the row axis runs about twice as slow
    for i in range(1, h):
        if up[i]:
            np.add(out[i - 1], rows[i, 1:], out=out[i])     # uint8 arithmetic wraps: modulo 256
        else:
            out[i] = rows[i, 1:]
    if itemsize == 2:
        out = out.view(">u2").astype(np.uint16)
    return out.reshape(h, w) if channels == 1 else out.reshape(h, w, channels)
