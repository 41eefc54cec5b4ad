"""The batch-generation benchmark: a measured ratio, and the two runs' datasets compared file by file."""

from scenarios.bench import generate as bench


def test_generate_batch_speedup_reports_a_ratio_of_identical_batches(monkeypatch):
    monkeypatch.setattr(bench, "DATASETS", 2)
    monkeypatch.setattr(bench, "DURATION_S", 0.2)
    monkeypatch.setattr(bench, "ORDER", (2, 1))
    r = bench.generate_batch_speedup()
    assert r["unit"] == "x" and r["value"] == r["ratio"] > 0
    assert "datasets identical: yes" in r["note"]


def test_same_sees_a_changed_file(tmp_path):
    for d in ("a", "b"):
        (tmp_path / d / "rgbd").mkdir(parents=True)
        (tmp_path / d / "rgbd" / "f.png").write_bytes(b"x")
        (tmp_path / d / "manifest.json").write_text(d)          # differs, and is ignored
    assert bench._same(tmp_path / "a", tmp_path / "b")
    (tmp_path / "b" / "rgbd" / "f.png").write_bytes(b"y")
    assert not bench._same(tmp_path / "a", tmp_path / "b")
