"""The PNG writer: every file decodes, in two independent decoders, to exactly the array written."""

import io

import cv2
import numpy as np
import pytest
from PIL import Image

from sensors.formats import png
from sensors.formats.png import encode_png


def _cv2_decode(data: bytes) -> np.ndarray:
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img.ndim == 3:   # OpenCV hands colour out as BGR(A)
        img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB if img.shape[2] == 3 else cv2.COLOR_BGRA2RGBA)
    return img


def _images():
    rng = np.random.default_rng(3)
    yield rng.integers(0, 256, (7, 5, 3), dtype=np.uint8)                    # odd sizes, full byte range
    yield rng.integers(0, 256, (1, 1), dtype=np.uint8)
    yield rng.integers(0, 256, (4, 9, 4), dtype=np.uint8)
    yield rng.integers(0, 65536, (6, 11), dtype=np.uint16)                   # both bytes of every sample
    yield rng.integers(0, 65536, (3, 2, 3), dtype=np.uint16)
    ramp = (np.linspace(400, 4500, 424)[:, None] + rng.normal(0, 6, (424, 512))).astype(np.uint16)
    yield ramp                                                               # a depth image's shape
    yield np.zeros((2, 3), dtype=np.uint16)


@pytest.mark.parametrize("img", list(_images()), ids=lambda a: f"{a.shape}-{a.dtype}")
def test_png_decodes_to_the_array_written(img):
    data = encode_png(img)
    assert data[:8] == png.SIGNATURE
    assert np.array_equal(_cv2_decode(data), img)
    if img.dtype == np.uint8 or img.ndim == 2:     # Pillow has no 16-bit colour mode
        pil = np.asarray(Image.open(io.BytesIO(data)))
        assert np.array_equal(pil.astype(img.dtype), img) and np.array_equal(pil, img.astype(pil.dtype))


def test_png_of_a_strided_view_is_that_of_its_copy():
    img = np.random.default_rng(0).integers(0, 256, (20, 30, 3), dtype=np.uint8)
    view = img[::2, 1::3]
    assert encode_png(view) == encode_png(view.copy())
    assert np.array_equal(_cv2_decode(encode_png(view)), view)


@pytest.mark.parametrize("bad", [np.zeros((4, 4), np.float32), np.zeros((4, 4, 2), np.uint8),
                                 np.zeros((4,), np.uint8), np.zeros((0, 4), np.uint8)])
def test_png_refuses_what_it_cannot_store(bad):
    with pytest.raises(ValueError):
        encode_png(bad)


def test_png_falls_back_to_zlib_with_the_same_pixels(monkeypatch):
    import zlib

    img = np.random.default_rng(1).integers(0, 4000, (30, 40), dtype=np.uint16)
    fast = encode_png(img)
    monkeypatch.setattr(png, "_deflate", lambda d: zlib.compress(bytes(d), 1))
    slow = encode_png(img)
    assert np.array_equal(_cv2_decode(slow), _cv2_decode(fast))
