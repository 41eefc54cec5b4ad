"""Every shipped scenario previews, and only the known, true warnings appear."""

from __future__ import annotations

import pytest

from scenarios.authoring.preview import preview
from tests.conftest import REPO

SHIPPED = sorted((REPO / "scenarios").glob("*/*.toml"))
SHIPPED = [p for p in SHIPPED if p.parent.name not in ("rigs", "sweeps", "batches")]
KNOWN = {
    # the people walk on past the room's side walls at the end of the walk (the IR array does not mind)
    "two_people_crossing": ("leaves the room", "leaves the room"),
    # the target starts half hidden by design ("keeps part of it hidden"): 94 % visible, the render says 95 %
    "fig22_long_partial": ("first frame",),
}


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_scenario_previews(path, tmp_path):
    res = preview(path, tmp_path / "p.png")
    assert res.out.stat().st_size > 10_000
    expected = KNOWN.get(path.stem, ())
    assert len(res.warnings) == len(expected) and all(e in w for e, w in zip(expected, res.warnings)), res.warnings
