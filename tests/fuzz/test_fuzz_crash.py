"""Image and array decoding in a child process, so a crash signal, a runaway allocation (the child's address
space is capped) or a hang is caught: mutated PNGs and npy files, and PNG headers claiming huge images."""

from __future__ import annotations

import struct
import tempfile
import zlib
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.fuzz.conftest import EXAMPLES, mutated_copy
from tests.fuzz.harness import check, run_subprocess
from tests.fuzz.mutate import Mutation, npy_mutation, png_mutation


def _png_header(w: int, h: int, bit_depth: int = 16, colour_type: int = 0) -> bytes:
    """A PNG whose header claims ``w`` x ``h`` pixels, followed by a tiny (too short) image."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    ihdr = struct.pack(">IIBBBBB", w, h, bit_depth, colour_type, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b"")


@settings(max_examples=max(2, EXAMPLES // 10))
@given(which=st.sampled_from(["depth/d-0-1.png", "rgb/r-33333-2.png"]), data=st.data())
def test_track_images_in_a_child_process(ptb_seq, which, data):
    depth = which.startswith("depth")
    m = data.draw(png_mutation((424, 512) if depth else (424, 512, 3), "uint16" if depth else "uint8"))
    with mutated_copy(ptb_seq, which, m) as d:
        check(run_subprocess(["track", d, "--tracker", "xz", "--max-frames", "2", "--json"]), f"{which}: {m.label}")


@settings(max_examples=max(2, EXAMPLES // 10))
@given(data=st.data())
def test_radar_arrays_in_a_child_process(highway_dataset, data):
    m = data.draw(npy_mutation(np.load(highway_dataset / "radar/radar/profiles.npy")))
    with mutated_copy(highway_dataset, "radar/radar/profiles.npy", m) as d:
        check(run_subprocess(["associate", d, "--json"]), f"profiles.npy: {m.label}", m.invalid)


def test_huge_png_headers_are_refused_before_decoding(ptb_seq, rgbd_dataset):
    for w, h in ((30_000, 30_000), (100_000, 100_000)):
        m = Mutation(f"png header {w}x{h}", lambda b, w=w, h=h: _png_header(w, h), invalid=True)
        if w == 30_000:  # the PTB reader knows no size before the first frame: the header's bound refuses it
            with mutated_copy(ptb_seq, "depth/d-0-1.png", m) as d:
                out = check(run_subprocess(["track", d, "--tracker", "xz", "--max-frames", "2"]), m.label, True)
                assert "header says" in out.err
            continue
        with mutated_copy(rgbd_dataset, "rgbd/kinect/depth/000001.png", m) as d, tempfile.TemporaryDirectory() as o:
            out = check(run_subprocess(["export", "ptb", d, "--out", Path(o) / "s"]), m.label, True)
            assert f"{w}x{h}" in out.err
