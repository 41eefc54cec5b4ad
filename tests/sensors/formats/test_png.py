"""The PNG writer: every file decodes, in two independent decoders and in our own reader, to exactly the
array written; the reader declines every PNG it does not handle, and every damaged one."""

import io

import cv2
import numpy as np
import pytest
from PIL import Image

from sensors.formats import png
from sensors.formats.png import decode_png, encode_png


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
    ours = decode_png(data)
    assert ours.dtype == img.dtype and ours.shape == img.shape and np.array_equal(ours, img)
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

    assert np.array_equal(decode_png(slow), img)


def _png(header: bytes, idat: bytes, extra: bytes = b"") -> bytes:
    return png.SIGNATURE + png._chunk(b"IHDR", header) + extra + png._chunk(b"IDAT", idat) + png._chunk(b"IEND", b"")


def test_reader_takes_none_and_up_filtered_rows_split_over_several_idat_chunks():
    import struct
    import zlib

    img = np.random.default_rng(2).integers(0, 256, (6, 5, 3), dtype=np.uint8)
    rows = img.reshape(6, -1)
    lines = [b"\x00" + rows[0].tobytes()]
    for i in range(1, 6):   # alternate "none" and "up"
        lines.append(b"\x00" + rows[i].tobytes() if i % 2 else b"\x02" + (rows[i] - rows[i - 1]).tobytes())
    z = zlib.compress(b"".join(lines))
    header = struct.pack(">IIBBBBB", 5, 6, 8, 2, 0, 0, 0)
    data = (png.SIGNATURE + png._chunk(b"IHDR", header) + png._chunk(b"tEXt", b"a\x00b") + png._chunk(b"IDAT", z[:7])
            + png._chunk(b"IDAT", z[7:]) + png._chunk(b"IEND", b""))
    assert np.array_equal(_cv2_decode(data), img)     # a valid PNG
    assert np.array_equal(decode_png(data), img)


def test_reader_declines_other_filters_palettes_and_damage():
    import struct
    import zlib

    img = np.random.default_rng(4).integers(0, 256, (8, 9, 3), dtype=np.uint8)
    ok, buf = cv2.imencode(".png", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))   # libpng's own filter choice
    got = decode_png(buf.tobytes())
    assert got is None or np.array_equal(got, img)  # never a wrong image
    sub = b"".join(b"\x01" + r.tobytes() for r in img.reshape(8, -1))       # "sub" rows: not ours
    assert decode_png(_png(struct.pack(">IIBBBBB", 9, 8, 8, 2, 0, 0, 0), zlib.compress(sub))) is None
    pal = io.BytesIO()
    Image.fromarray(img).convert("P").save(pal, format="PNG")
    assert decode_png(pal.getvalue()) is None
    data = bytearray(encode_png(img))
    assert decode_png(bytes(data[:-20])) is None                            # truncated
    data[45] ^= 0xFF                                                        # inside IDAT: its CRC fails
    assert decode_png(bytes(data)) is None
    assert decode_png(b"not a png at all") is None
    header = struct.pack(">IIBBBBB", 4, 4, 8, 0, 0, 0, 0)                  # 4x4 grey: 20 bytes of rows
    bomb = zlib.compress(b"\x00" * 10_000_000)
    assert decode_png(_png(header, bomb)) is None                           # inflates past the image: refused
    assert decode_png(_png(struct.pack(">IIBBBBB", 4, 4, 8, 0, 0, 0, 1), zlib.compress(b"\x00" * 20))) is None


def test_reading_a_dataset_image_goes_through_either_decoder_to_the_same_pixels(tmp_path):
    from sensors.errors import InputError
    from sensors.formats.rgbd import read_color_png, read_depth_raw, write_color_png

    rgb = np.random.default_rng(5).integers(0, 256, (12, 10, 3), dtype=np.uint8)
    write_color_png(tmp_path / "ours.png", rgb)
    cv2.imwrite(str(tmp_path / "opencv.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    Image.fromarray(rgb).convert("P").save(tmp_path / "palette.png")
    for name in ("ours.png", "opencv.png"):
        assert np.array_equal(read_color_png(tmp_path / name, size=(10, 12)), rgb)
    palette = np.asarray(Image.open(tmp_path / "palette.png").convert("RGB"))
    assert np.array_equal(read_color_png(tmp_path / "palette.png"), palette)
    depth = np.random.default_rng(6).integers(0, 65536, (5, 7), dtype=np.uint16)
    cv2.imwrite(str(tmp_path / "depth.png"), depth)
    assert np.array_equal(read_depth_raw(tmp_path / "depth.png"), depth)
    (tmp_path / "cut.png").write_bytes((tmp_path / "ours.png").read_bytes()[:60])
    with pytest.raises(InputError, match="cannot read the colour image"):
        read_color_png(tmp_path / "cut.png")
