"""The vectorised patch features equal a straightforward per-patch computation."""

import math

import cv2
import numpy as np
import pytest

from algorithms.tracking.ir_camera.features import (
    HOG_QUANTUM,
    PatchLayout,
    Reference,
    color_bins,
    color_feature,
    hog_feature,
    match_distance,
    orientation_channels,
    patch_features,
    shared_frames,
)
from algorithms.tracking.ir_camera.params import IRCameraParams
from tests.algorithms.tracking.ir_camera.scene import Walker, make_rig, render


@pytest.fixture(scope="module")
def frame():
    rig = make_rig()
    frames, boxes, _ = render(rig, [Walker("target", ((0, 0.1, 2.5),))], [0.0], np.random.default_rng(0))
    return frames[0].image, boxes[0]


def _slow_features(image, centre, layout):
    """One patch, loops over cells, from full-frame bins and gradients."""
    p = layout.params
    h_img, w_img = image.shape[:2]
    bins = color_bins(image, p).astype(int)
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    chans = orientation_channels(grey, (0, 0, w_img, h_img), p.hog_bins).astype(float)
    x0 = int(math.floor(centre[0] - layout.width_px / 2 + 0.5))
    y0 = int(math.floor(centre[1] - layout.height_px / 2 + 0.5))

    def cells(n, make):
        nx, ny = n
        out = []
        for j in range(ny):
            row = []
            for i in range(nx):
                a, b = x0 + i * layout.width_px // nx, x0 + (i + 1) * layout.width_px // nx
                c, d = y0 + j * layout.height_px // ny, y0 + (j + 1) * layout.height_px // ny
                a, b, c, d = max(a, 0), min(b, w_img), max(c, 0), min(d, h_img)
                row.append(make(c, d, a, b) if b > a and d > c else make(0, 0, 0, 0))
            out.append(row)
        return np.array(out)[None]

    colour = cells(p.color_cells, lambda c, d, a, b: np.bincount(bins[c:d, a:b].ravel(), minlength=p.n_color_bins))
    hog = cells(p.hog_cells, lambda c, d, a, b: chans[c:d, a:b].reshape(-1, p.hog_bins).sum(axis=0))
    return color_feature(colour)[0], hog_feature(hog, p.hog_block_cells, p.hog_clip)[0]


@pytest.mark.parametrize("params", [IRCameraParams(), IRCameraParams(color_cells=(1, 1), hog_cells=(4, 8)),
                                    IRCameraParams(color_cells=(2, 3), hog_cells=(2, 2), hog_bins=6),
                                    IRCameraParams(hue_bins=5, sat_bins=3, val_bins=2)])   # 17 bins: a padded group
def test_vectorised_features_equal_per_patch_loops(frame, params):
    image, box = frame
    layout = PatchLayout.of_box(box, params)
    centres = np.array([[0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])],
                        [200.3, 250.7], [20.0, 300.0], [630.0, 470.0], [321.5, 10.2]])   # some cut by the border
    colour, hog = patch_features(image, centres, layout)
    for k, c in enumerate(centres):
        slow_c, slow_h = _slow_features(image, c, layout)
        np.testing.assert_allclose(colour[k], slow_c, atol=1e-12)
        np.testing.assert_allclose(hog[k], slow_h, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(colour.sum(axis=1), 1.0)
    np.testing.assert_allclose(hog.sum(axis=1), 1.0)


def _plain_orientation_channels(grey, n_bins):
    """The orientation channels written plainly: np.mod for the unsigned angle, a loop over bins."""
    g = grey.astype(np.float32)
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=1, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=1, borderType=cv2.BORDER_REPLICATE)
    mag, ang = cv2.cartToPolar(gx, gy, angleInDegrees=True)
    pos = np.mod(ang, 180.0) * (n_bins / 180.0) - 0.5
    lo = np.floor(pos)
    q = HOG_QUANTUM
    mag = np.rint(mag / q) * q
    upper = np.rint(mag * (pos - lo) / q) * q
    out = np.zeros((*grey.shape, n_bins), np.float32)
    for k in range(n_bins):
        out[..., k] = np.where(lo.astype(int) % n_bins == k, mag - upper, 0) + np.where((lo.astype(int) + 1) % n_bins == k,
                                                                                     upper, 0)
    return out


@pytest.mark.parametrize("n_bins", [6, 9])
def test_orientation_channels_equal_the_plain_formula_bit_for_bit(n_bins):
    rng = np.random.default_rng(n_bins)
    grey = cv2.GaussianBlur(rng.integers(0, 256, (61, 87), dtype=np.uint8), (3, 3), 0)
    grey[20:30, 40] = 255                                                  # exact 0 / 90 / 180 deg gradients
    grey[40, 10:60] = 0
    assert np.array_equal(orientation_channels(grey, (0, 0, 87, 61), n_bins), _plain_orientation_channels(grey, n_bins))


@pytest.mark.parametrize("n_bins", [1, 4, 17, 36])
def test_grouped_colour_integral_counts_every_bin_as_a_one_hot_integral_would(n_bins):
    """The colour integral packs four one-hot bins per 32-bit pixel; its counts are the plain integral's."""
    from algorithms.tracking.ir_camera.features import COLOR_GROUP, _color_integral

    bins = np.random.default_rng(n_bins).integers(0, n_bins, (37, 53)).astype(np.uint8)
    bins[0, :n_bins] = np.arange(n_bins)                                  # every bin present, the last included
    onehot = (bins[..., None] == np.arange(n_bins)).astype(np.uint8)
    expected = cv2.integral(onehot, sdepth=cv2.CV_32S).reshape(38, 54, n_bins)
    got = _color_integral(bins, n_bins)
    assert got.shape == (-(-n_bins // COLOR_GROUP), 38, 54, COLOR_GROUP) and got.dtype == np.int32
    flat = got.transpose(1, 2, 0, 3).reshape(38, 54, -1)
    np.testing.assert_array_equal(flat[..., :n_bins], expected)
    assert not flat[..., n_bins:].any()                                   # the padding bins stay empty


def test_features_do_not_depend_on_the_other_patches(frame):
    image, box = frame
    layout = PatchLayout.of_box(box, IRCameraParams())
    centre = [[300.0, 260.0]]
    alone = patch_features(image, centre, layout)
    crowd = patch_features(image, np.vstack([centre, [[60.0, 100.0], [600.0, 400.0]]]), layout)
    np.testing.assert_allclose(crowd[0][0], alone[0][0])
    np.testing.assert_allclose(crowd[1][0], alone[1][0], rtol=1e-9)


def test_hog_blocks_are_l2_hys_normalised():
    cells = np.random.default_rng(0).random((1, 3, 2, 4))
    cells[0, 0, 0, 0] = 50.0                                             # one dominant bin gets clipped
    f = hog_feature(cells, 2, 0.2).reshape(2, 16)                        # two 2x2 blocks of 4 bins
    blocks = [np.concatenate([cells[0, i + a, b] for a in range(2) for b in range(2)]) for i in range(2)]
    expected = []
    for v in blocks:
        v = v / np.sqrt(np.sum(v * v) + 1e-6)
        v = np.minimum(v, 0.2)
        expected.append(v / np.sqrt(np.sum(v * v) + 1e-6))
    expected = np.array(expected)
    np.testing.assert_allclose(f, expected / expected.sum(), rtol=1e-12)


def test_reference_distance_is_zero_on_the_box_and_grows_off_it(frame):
    image, box = frame
    layout = PatchLayout.of_box(box, IRCameraParams())
    ref = Reference.of_box(image, box, layout)
    cx, cy = 0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])
    dc, dh = ref.distances(image, [[cx, cy], [cx + 10, cy], [cx + 40, cy], [cx + 120, cy]], layout)
    d = match_distance(dc, dh)
    assert d[0] == pytest.approx(0.0, abs=1e-6)
    assert d[0] < d[1] < d[2] and d[3] > 0.3


def test_patch_layout_origins_contains_and_box():
    layout = PatchLayout(10, 20, IRCameraParams())
    o = layout.origins([[15.0, 30.0], [14.4, 29.6]])
    np.testing.assert_array_equal(o, [[10, 20], [9, 20]])
    np.testing.assert_allclose(layout.centres(o[:1]), [[14.5, 29.5]])
    assert layout.contains([[15.0, 30.0]], (10.0, 20.0))[0] and not layout.contains([[15.0, 30.0]], (20.0, 20.0))[0]
    assert layout.box((15.0, 30.0)) == (10.0, 20.0, 20.0, 40.0)


@pytest.mark.parametrize("margin", [0, 8, 200])
def test_features_do_not_depend_on_the_region_their_integrals_cover(frame, margin):
    """Shared frames reuse one frame's stacks over a region other patches asked for: exactly the same numbers
    (orientation channels are quantised, so integral sums are exact), narrow regions included."""
    _, box = frame
    layout = PatchLayout.of_box(box, IRCameraParams())
    rng = np.random.default_rng(1)
    image = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)       # gradients of every size everywhere
    sets = [np.column_stack([rng.uniform(0, 640, n), rng.uniform(0, 480, n)]) for n in (1, 5, 40)]
    sets.append(np.array([[3.0, 240.0], [636.0, 10.0]]))                 # at the borders
    # what makes it exact: every channel value a multiple of the quantum, so float64 sums never round
    chans = orientation_channels(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY), (0, 0, 640, 480), 9) / HOG_QUANTUM
    assert np.array_equal(chans, np.rint(chans)) and chans.max() * 640 * 480 < 2.0 ** 53
    alone = [patch_features(image, c, layout) for c in sets]
    with shared_frames(margin):
        for c, (colour, hog) in zip(sets[::-1], alone[::-1]):            # each after a different region
            again = patch_features(image, c, layout)
            assert np.array_equal(again[0], colour) and np.array_equal(again[1], hog)
        first = patch_features(image, sets[0], layout)
    assert np.array_equal(first[1], alone[0][1])
    narrow = PatchLayout(3, 40, IRCameraParams())                          # a region narrower than SIMD rows
    one = patch_features(image, [[320.0, 240.0]], narrow)
    with shared_frames(margin):
        patch_features(image, [[100.0, 100.0], [500.0, 400.0]], narrow)
        assert np.array_equal(patch_features(image, [[320.0, 240.0]], narrow)[1], one[1])


def test_shared_frames_keep_far_apart_requests_in_stacks_of_their_own(frame, monkeypatch):
    """Two trackers at opposite corners get a small stack each, not one spanning the image; a third request
    next to the first reuses its stack, and the next frame plans from this frame's requests."""
    from algorithms.tracking.ir_camera import features

    image, _ = frame
    layout = PatchLayout(40, 80, IRCameraParams())
    areas = []
    real = features.frame_stacks

    def spy(img, region, params):
        areas.append((region[2] - region[0]) * (region[3] - region[1]))
        return real(img, region, params)

    monkeypatch.setattr(features, "frame_stacks", spy)
    with shared_frames(4):
        patch_features(image, [[60.0, 60.0], [70.0, 65.0]], layout)
        patch_features(image, [[590.0, 420.0]], layout)
        patch_features(image, [[64.0, 62.0]], layout)
        assert len(areas) == 2 and max(areas) < 0.1 * 640 * 480
        nxt = image.copy()                                                # the next frame: another image
        patch_features(nxt, [[61.0, 60.0]], layout)                       # planned from the first group's requests
        patch_features(nxt, [[69.0, 66.0]], layout)
        assert len(areas) == 3
