"""Fuzzing ``track`` on a Princeton RGB-D sequence: mutated init.txt, ground truth, frames.json and images."""

from __future__ import annotations

import json

from hypothesis import given
from hypothesis import strategies as st

from tests.fuzz.conftest import mutated_copy
from tests.fuzz.harness import check, run_bounded
from tests.fuzz.mutate import BAD_NUMBERS, encoding_mutation, json_mutation, png_mutation, Mutation

INIT = "124,80,66,244\n"


@st.composite
def box_file_mutation(draw, n_lines: int) -> Mutation:
    """A PTB box file (x,y,w,h per line) with one value replaced, a line dropped or added, or re-encoded."""
    kind = draw(st.sampled_from(["value", "value", "drop", "add", "encoding", "negative_box", "outside"]))
    line = draw(st.integers(0, n_lines - 1))
    if kind == "encoding":
        return draw(encoding_mutation(20 * n_lines))
    if kind == "drop":
        return Mutation(f"drop line {line}", lambda b: b"".join(x for i, x in enumerate(b.splitlines(True)) if i != line))
    if kind == "add":
        return Mutation("extra line", lambda b: b + b"1,2,3\n")
    if kind == "negative_box":
        return Mutation(f"line {line} = -5,-5,-10,-10", lambda b: _line(b, line, "-5,-5,-10,-10"))
    if kind == "outside":
        return Mutation(f"line {line} outside the image", lambda b: _line(b, line, "5000,5000,20,20"))
    col = draw(st.integers(0, 3))
    v = draw(st.sampled_from(BAD_NUMBERS))

    def value(b):
        lines = b.decode().splitlines()
        parts = lines[line].split(",")
        parts[col] = v
        lines[line] = ",".join(parts)
        return ("\n".join(lines) + "\n").encode()
    return Mutation(f"line {line} value {col} = {v[:12]!r}", value)


def _line(b: bytes, i: int, text: str) -> bytes:
    lines = b.decode().splitlines()
    lines[i] = text
    return ("\n".join(lines) + "\n").encode()


def _track(capsys, d, m, what):
    out = run_bounded(["track", d, "--tracker", "xz", "--json"], capsys)
    check(out, f"{what}: {m.label}", m.invalid)


@given(m=box_file_mutation(1))
def test_track_mutated_init(ptb_seq, capsys, m):
    with mutated_copy(ptb_seq, "init.txt", m) as d:
        _track(capsys, d, m, "init.txt")


@given(m=box_file_mutation(4))
def test_track_mutated_ground_truth(ptb_seq, capsys, m):
    with mutated_copy(ptb_seq, "seq.txt", m) as d:
        _track(capsys, d, m, "seq.txt")


@given(data=st.data())
def test_track_mutated_frames_json(ptb_seq, capsys, data):
    m = data.draw(json_mutation(json.loads((ptb_seq / "frames.json").read_text())))
    with mutated_copy(ptb_seq, "frames.json", m) as d:
        _track(capsys, d, m, "frames.json")


@given(which=st.sampled_from(["rgb/r-0-1.png", "depth/d-0-1.png", "depth/d-66667-3.png"]), data=st.data())
def test_track_mutated_images(ptb_seq, capsys, which, data):
    depth = which.startswith("depth")
    m = data.draw(png_mutation((424, 512) if depth else (424, 512, 3), "uint16" if depth else "uint8"))
    with mutated_copy(ptb_seq, which, m) as d:
        _track(capsys, d, m, which)
