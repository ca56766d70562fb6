import itertools

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.features import attached_share, border_cut, frame_bounds, outline_shares


def _regions(labels):
    """``(pixels, starts)`` of labels ``1..R``, raster order within each region."""
    flat = labels.ravel()
    n = int(flat.max())
    pixels = [np.flatnonzero(flat == r) for r in range(1, n + 1)]
    return np.concatenate(pixels), np.cumsum([0] + [p.size for p in pixels])


def _reference_cut(labels, bounds, band):
    """The definition, one region at a time over the whole image."""
    top, bottom, left, right = bounds
    rows, cols = np.indices(labels.shape)
    out = []
    for r in range(1, int(labels.max()) + 1):
        mine = labels == r
        rr, cc = rows[mine], cols[mine]
        height, width = np.ptp(rr) + 1, np.ptp(cc) + 1
        sides = (
            np.unique(cc[(rr >= top) & (rr <= top + band)]).size / width,
            np.unique(cc[(rr <= bottom) & (rr >= bottom - band)]).size / width,
            np.unique(rr[(cc >= left) & (cc <= left + band)]).size / height,
            np.unique(rr[(cc <= right) & (cc >= right - band)]).size / height,
        )
        out.append(max(sides))
    return np.array(out)


def test_a_strip_along_the_border_is_cut_whole_and_a_blob_inside_not_at_all():
    labels = np.zeros((20, 30), np.int32)
    labels[0:3, 5:25] = 1  # a window strip along the top
    labels[8:12, 10:14] = 2  # an object in the middle
    labels[10:18, 26:30] = 3  # cut by the right border over its whole height
    pixels, starts = _regions(labels)
    assert border_cut(labels, pixels, starts, band=1).tolist() == [1.0, 0.0, 1.0]


def test_an_object_touching_the_border_keeps_a_short_stretch_there():
    labels = np.zeros((40, 40), np.int32)
    yy, xx = np.indices(labels.shape)
    labels[(yy - 20) ** 2 + (xx - 10) ** 2 <= 100] = 1  # a disc of radius 10 touching x = 0
    pixels, starts = _regions(labels)
    (cut,) = border_cut(labels, pixels, starts, band=0)
    assert cut == pytest.approx(1 / 21)  # one row of its 21 on the left border


def test_the_border_is_that_of_the_readings_within_the_margin():
    depth = np.full((20, 30), 1.0)
    depth[:, 26:] = np.nan  # a registered frame: the last columns hold no reading
    depth[0, :] = np.nan
    assert frame_bounds(depth, margin=4) == (1, 19, 0, 25)
    labels = np.zeros((20, 30), np.int32)
    labels[5:15, 22:26] = 1  # against the last column with readings
    pixels, starts = _regions(labels)
    assert border_cut(labels, pixels, starts, band=0).tolist() == [0.0]
    bounds = frame_bounds(depth, margin=4)
    assert border_cut(labels, pixels, starts, bounds, band=0).tolist() == [1.0]


def test_rows_without_readings_beyond_the_margin_are_no_border():
    depth = np.full((20, 30), 1.0)
    depth[:6, :] = np.nan  # a cloud cropped to a table: nothing beyond its far end
    labels = np.zeros((20, 30), np.int32)
    labels[6:10, 10:20] = 1  # an object standing at the far end of the table
    labels[10:20, 0:3] = 2  # cut by the left edge of the image
    pixels, starts = _regions(labels)
    for margin in (0, 5):
        bounds = frame_bounds(depth, margin=margin)
        assert bounds == (0, 19, 0, 29)
        assert border_cut(labels, pixels, starts, bounds, band=1).tolist() == [0.0, 1.0]
        xyz = np.zeros((20, 30, 3), np.float32)
        xyz[..., 2] = depth
        cut, _ = outline_shares(labels, xyz, 2, band=1, margin=margin)
        assert cut.tolist() == [0.0, 1.0]
    assert frame_bounds(depth, margin=6) == (6, 19, 0, 29)  # within the margin: the border
    cut, _ = outline_shares(labels, xyz, 2, band=1, margin=6)
    assert cut.tolist() == [1.0, 1.0]


def test_the_default_margin_is_the_sensors():
    from rgbd_rbf.features.outline import margin_pixels

    assert margin_pixels((480, 640)) == 35
    depth = np.full((480, 640), 1.0)
    depth[:, -24:] = np.nan  # a registered Kinect frame's unread columns (at most ~34)
    depth[:96] = np.nan  # an mOSD cloud: no reading beyond the table's far end
    assert frame_bounds(depth) == (0, 479, 0, 615)


def test_frame_bounds_scans_past_its_first_block_and_handles_an_empty_frame():
    depth = np.full((30, 40), np.nan)
    depth[12:20, 3:31] = 2.0
    assert frame_bounds(depth, margin=20) == (12, 19, 3, 30)
    assert frame_bounds(depth, margin=10) == (0, 19, 3, 30)  # 12 empty rows: beyond
    assert frame_bounds(depth) == (0, 29, 0, 39)  # default margin: 2 lines on 30 x 40
    assert frame_bounds(np.full((4, 5), np.nan)) == (0, 3, 0, 4)
    with pytest.raises(InputError, match=r"depth must be a non-empty \(H, W\) array"):
        frame_bounds(np.zeros(5))


@pytest.mark.parametrize("seed", range(5))
def test_border_cut_equals_the_plain_reference(seed):
    rng = np.random.default_rng(seed)
    labels = np.zeros((48, 64), np.int32)
    for r in range(1, 13):  # overlapping random rectangles, later ones on top
        top, left = rng.integers(-5, 44), rng.integers(-5, 60)
        h, w = rng.integers(2, 20, size=2)
        labels[max(top, 0) : top + h, max(left, 0) : left + w] = r
    present = np.unique(labels[labels > 0])
    labels = np.searchsorted(present, labels).astype(np.int32) + (labels > 0)  # 1..R again
    bounds = (
        int(rng.integers(0, 3)),
        47 - int(rng.integers(0, 3)),
        0,
        63 - int(rng.integers(0, 5)),
    )
    pixels, starts = _regions(labels)
    for band in (0, 2, 6):
        got = border_cut(labels, pixels, starts, bounds, band=band)
        assert got == pytest.approx(_reference_cut(labels, bounds, band))


def test_border_cut_errors():
    with pytest.raises(InputError, match=r"labels must be an \(H, W\) array"):
        border_cut(np.zeros(4, np.int32), [], [0])


def _reference_attached(labels, depth, gap):
    """The definition, pixel by pixel: every 4-neighbour pair across a region's outline."""
    h, w = labels.shape
    n = int(labels.max())
    total, attached = np.zeros(n + 1), np.zeros(n + 1)
    for y in range(h):
        for x in range(w):
            for qy, qx in ((y, x + 1), (y + 1, x)):
                if qy >= h or qx >= w or labels[y, x] == labels[qy, qx]:
                    continue
                a, b = labels[y, x], labels[qy, qx]
                near = abs(depth[y, x] - depth[qy, qx]) < gap  # False with NaN
                for r in (a, b):
                    total[r] += 1
                    attached[r] += bool(a and b and near)
    return attached[1:] / np.maximum(total[1:], 1)


def test_a_piece_cut_off_by_a_crease_is_attached_and_an_object_apart_is_not():
    depth = np.full((20, 30), 1.5)  # a wall
    labels = np.zeros((20, 30), np.int32)
    labels[2:18, 2:14], labels[2:18, 14:28] = 1, 2  # the wall in two pieces, side by side
    depth[6:12, 18:24], labels[6:12, 18:24] = 0.8, 3  # an object well in front of piece 2
    share = attached_share(labels, depth)
    assert share[2] == 0.0
    assert share[0] == pytest.approx(16 / (2 * 16 + 2 * 12))  # its right side of 16 rows
    assert 0 < share[1] < share[0]


def test_no_reading_across_the_outline_is_no_attachment():
    labels = np.array([[1, 2]])
    assert attached_share(labels, np.array([[1.0, np.nan]])).tolist() == [0.0, 0.0]
    assert attached_share(labels, np.array([[1.0, 1.01]])).tolist() == [1.0, 1.0]
    assert attached_share(labels, np.array([[1.0, 1.03]])).tolist() == [0.0, 0.0]
    assert attached_share(labels, np.array([[1.0, 1.03]]), gap=0.05).tolist() == [1.0, 1.0]


@pytest.mark.parametrize("seed", range(4))
def test_attached_share_equals_the_plain_reference(seed):
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 6, size=(12, 16)).astype(np.int32)
    labels[labels == 5] = 4  # larger patches of region 4
    depth = rng.choice([1.0, 1.005, 1.3, np.nan], size=labels.shape)
    scratch = (np.zeros((12, 15), bool), np.zeros((11, 16), bool))
    got = attached_share(labels, depth, 4, out=scratch)
    assert got == pytest.approx(_reference_attached(labels, depth, 0.02))
    assert attached_share(labels, depth, 6).tolist()[:4] == pytest.approx(got.tolist())


def test_attached_share_errors():
    with pytest.raises(InputError, match=r"labels and depth must be \(H, W\) arrays of one shape"):
        attached_share(np.zeros((3, 4), np.int32), np.zeros((4, 3)))


@pytest.mark.parametrize("seed", range(4))
def test_outline_shares_equal_the_numpy_functions(seed):
    rng = np.random.default_rng(seed)
    labels = np.zeros((40, 56), np.int32)
    for r in range(1, 10):
        top, left = rng.integers(-4, 36), rng.integers(-4, 52)
        h, w = rng.integers(2, 18, size=2)
        labels[max(top, 0) : top + h, max(left, 0) : left + w] = r
    present = np.unique(labels[labels > 0])
    labels = (np.searchsorted(present, labels) + (labels > 0)).astype(np.int32)
    xyz = np.zeros((40, 56, 3), np.float32)
    xyz[..., 2] = rng.choice([1.0, 1.01, 1.5], size=labels.shape)
    xyz[:, 50:, 2] = np.nan  # columns without a reading: the border moves in (margin 6)
    xyz[:9, :, 2] = np.nan  # rows without a reading: beyond the margin but for margin 9
    xyz[rng.random(labels.shape) < 0.05, 2] = np.nan
    n = int(labels.max())
    pixels, starts = _regions(labels)
    for band, margin in itertools.product((0, 3), (None, 5, 6, 9)):
        cut, attached = outline_shares(labels, xyz, n, band=band, margin=margin)
        bounds = frame_bounds(xyz[..., 2], margin=margin)
        assert cut == pytest.approx(border_cut(labels, pixels, starts, bounds, band=band))
        assert attached == pytest.approx(attached_share(labels, xyz[..., 2], n))


@pytest.mark.parametrize("rows", [(10, 14, 25, 31), (0, 3, 36, 40), (0, 1, 39, 40)])
def test_outline_shares_skip_empty_rows_exactly(rows):
    # rows without labels (above, between and below the regions) are skipped by the pass
    a0, a1, b0, b1 = rows
    labels = np.zeros((40, 30), np.int32)
    labels[a0:a1, 3:12], labels[a0:a1, 12:20] = 1, 2
    labels[b0:b1, 0:30] = 3
    xyz = np.zeros((40, 30, 3), np.float32)
    xyz[..., 2] = np.random.default_rng(a0).choice([1.0, 1.005, 1.5], size=labels.shape)
    xyz[a0:a1, :, 2] = 1.0  # regions 1 and 2 attached to each other
    pixels, starts = _regions(labels)
    cut, attached = outline_shares(labels, xyz, 3, band=2, margin=0)
    bounds = frame_bounds(xyz[..., 2], margin=0)
    assert cut == pytest.approx(border_cut(labels, pixels, starts, bounds, band=2))
    assert attached == pytest.approx(attached_share(labels, xyz[..., 2], 3))
    assert 0 < attached[0] < 1


@pytest.mark.parametrize("column", [0, 7, 8, 29])
def test_outline_shares_a_row_with_one_label_pixel_is_not_empty(column):
    # the empty-row test ORs the whole row: one labelled pixel anywhere in it counts
    labels = np.zeros((12, 30), np.int32)
    labels[5, column] = 1
    labels[9:11, 2:20] = 2
    xyz = np.zeros((12, 30, 3), np.float32)
    xyz[..., 2] = 1.0
    pixels, starts = _regions(labels)
    cut, attached = outline_shares(labels, xyz, 2, band=1, margin=0)
    bounds = frame_bounds(xyz[..., 2], margin=0)
    assert cut == pytest.approx(border_cut(labels, pixels, starts, bounds, band=1))
    assert attached == pytest.approx(attached_share(labels, xyz[..., 2], 2))


@pytest.mark.parametrize("seed", range(3))
def test_outline_shares_skip_uniform_runs_exactly(seed):
    # long runs of one label over the same label below are skipped eight pixels at a time:
    # changes across and down at every offset within those eight
    rng = np.random.default_rng(seed)
    labels = np.zeros((30, 67), np.int32)
    for r in range(30):
        edges = np.sort(rng.choice(np.arange(1, 67), size=5, replace=False))
        labels[r] = np.repeat(rng.integers(0, 4, 6), np.diff([0, *edges, 67]))
    labels[10:20] = labels[10]  # rows alike: runs over the same label below
    xyz = np.zeros((30, 67, 3), np.float32)
    xyz[..., 2] = rng.choice([1.0, 1.005, 1.5], size=labels.shape)
    present = np.unique(labels[labels > 0])
    labels = (np.searchsorted(present, labels) + (labels > 0)).astype(np.int32)
    n = int(labels.max())
    pixels, starts = _regions(labels)
    cut, attached = outline_shares(labels, xyz, n, band=2, margin=0)
    bounds = frame_bounds(xyz[..., 2], margin=0)
    assert cut == pytest.approx(border_cut(labels, pixels, starts, bounds, band=2))
    assert attached == pytest.approx(attached_share(labels, xyz[..., 2], n))


def test_outline_shares_errors():
    with pytest.raises(InputError, match=r"labels must be \(H, W\) and xyz \(H, W, 3\)"):
        outline_shares(np.zeros((3, 4), np.int32), np.zeros((4, 3, 3), np.float32), 0)


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_frame_bounds_equal_frame_bounds(seed):
    from rgbd_rbf.features._outline_kernels import frame_bounds_z

    rng = np.random.default_rng(seed)
    h, w = rng.integers(1, 40, size=2)
    z = np.where(rng.random((h, w)) < 0.3, 1.0, np.nan).astype(np.float32)
    z[: rng.integers(0, h + 1)] = np.nan  # rows and columns without a reading at the edges
    z[:, w - rng.integers(0, w + 1) :] = np.nan
    xyz = np.zeros((h, w, 3), np.float32)
    xyz[..., 2] = z
    for margin in (0, 1, 3, 10, 50):
        want = frame_bounds(z, margin=margin)
        assert frame_bounds_z(xyz[..., 2], margin) == want, margin
