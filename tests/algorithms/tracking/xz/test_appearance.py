import numpy as np
import pytest

from algorithms.filters.likelihoods import bhattacharyya_distance
from algorithms.tracking.xz.appearance import PartModel, SizeByDepth, chroma_bins, depth_hist
from sensors.errors import InputError
from sim.synthetic.xz_scene import KINECT


def test_size_by_depth_interpolates_and_extrapolates():
    z = np.array([1.0, 1.0, 2.0, 2.0, 3.0])
    h = 400.0 / z                                     # a pinhole law: size ~ 1/z
    w = 120.0 / z
    m = SizeByDepth(bin_m=0.25).fit(z, h, w)
    assert m.depths_m_.tolist() == [1.0, 2.0, 3.0]   # averaged per depth bin
    hp, wp = m.predict([1.5, 2.0, 4.0, 0.5])
    assert hp[0] == pytest.approx(0.5 * (400 + 200))  # linear interpolation inside the table
    assert hp[1] == pytest.approx(200.0) and wp[1] == pytest.approx(60.0)
    assert hp[2] == pytest.approx(100.0, rel=1e-6)    # 1/z extrapolation beyond it
    assert hp[3] == pytest.approx(800.0, rel=1e-6)
    m2 = SizeByDepth.from_dict(m.to_dict())
    assert np.allclose(m2.predict(3.7)[0], m.predict(3.7)[0])
    with pytest.raises(InputError):
        SizeByDepth.from_dict({"bin_m": 0.25})


def test_size_by_depth_from_pinhole():
    m = SizeByDepth.from_pinhole(KINECT, 1.7, 0.5)
    h, w = m.predict(2.0)
    assert h == pytest.approx(KINECT.fy * 1.7 / 2.0, rel=1e-3) and w == pytest.approx(KINECT.fx * 0.5 / 2.0, rel=1e-3)


def test_size_by_depth_save_load(tmp_path):
    m = SizeByDepth.from_pinhole(KINECT)
    m.save(tmp_path / "size.json")
    back = SizeByDepth.load(tmp_path / "size.json")
    assert np.allclose(back.predict([1.0, 5.0])[1], m.predict([1.0, 5.0])[1])
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(InputError):
        SizeByDepth.load(tmp_path / "bad.json")


def test_histograms_and_parts():
    img = np.zeros((10, 10, 3), np.uint8)
    img[:, :5] = (200, 30, 30)
    img[:, 5:] = (30, 30, 200)
    b = chroma_bins(img, 8)
    dim = chroma_bins((img * 0.4).astype(np.uint8), 8)
    assert (b == dim).all()                           # rg chromaticity ignores a global dimming
    parts = PartModel(rows=1, cols=2, n_bins=64).fit(b, np.ones((10, 10), bool))
    rho, nvis = parts.match(b[:, :5], np.ones((10, 5), bool))
    assert nvis >= 1
    left_only = np.zeros((10, 10), bool)
    left_only[:, :5] = True
    rho, nvis = parts.match(b, left_only)
    assert nvis == 1 and rho == pytest.approx(1.0)
    h1 = depth_hist(np.full(100, 2.0), 2.0)
    assert h1.size == 50 and h1.sum() == pytest.approx(1.0)
    assert bhattacharyya_distance(h1, h1) == pytest.approx(0.0, abs=1e-6)
