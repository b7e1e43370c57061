"""Geometry agrees with OpenCV: with ``filter="bilinear"`` and ``colorspace="linear"`` texmap's
warps compute what cv2's ``INTER_LINEAR`` computes, for every border mode.

Tolerances. OpenCV's 8-bit path works in fixed point: source coordinates are rounded to 1/32
pixel (``INTER_BITS = 5``) and the bilinear weights to 15 bits (``INTER_REMAP_COEF_BITS``)
before one final rounding, so a result may differ from the exact bilinear value by the
coordinate error times the image's gradient (1/64 pixel per axis: at most ``grad / 32``) plus
one code of rounding. texmap computes the coordinates in f64 and the weights in f32. On the
smooth test image (largest step between neighbours ``GRAD`` codes) that bounds the difference
by ``1 + GRAD / 32`` codes; float images get ``GRAD / 32`` plus f32 rounding (OpenCV 5
computes float images with float coordinates and agrees to ~1e-5 relative; the bound also
covers OpenCV 4's 1/32-pixel coordinates).
"""

import cv2
import numpy as np
import pytest

import texmap

H, W = 60, 80

BORDERS = [
    texmap.BORDER_CONSTANT,
    texmap.BORDER_REPLICATE,
    texmap.BORDER_REFLECT,
    texmap.BORDER_WRAP,
    texmap.BORDER_REFLECT_101,
]


def smooth_image(channels, dtype):
    """A smooth colour image with distinct channels and edges (so each border mode shows)."""
    y, x = np.mgrid[0:H, 0:W].astype(np.float64)
    planes = [
        0.5 + 0.45 * np.sin(x / 7.0 + y / 11.0),
        0.5 + 0.45 * np.cos(x / 9.0 - y / 6.0),
        (x + 2 * y) / (W + 2 * H),
        0.3 + 0.6 * (x / W) * (y / H),
    ][:channels]
    img = np.stack(planes, axis=-1)
    if dtype == np.uint8:
        img = np.round(img * 255).astype(np.uint8)
    else:
        img = (img * 255).astype(dtype)
    return img[..., 0] if channels == 1 else img


def tolerance(img, border=None, value=0):
    """``1 + GRAD / 32`` codes for 8 bits, ``GRAD / 32`` (+ f32 rounding) for floats (module doc).

    Steps that taps straddle at the edge count as gradients too (OpenCV's 2-channel path
    rounds coordinates to 1/32 there): image to border value for a constant border, last row
    or column to the first for wrap.
    """
    f = img.astype(np.float64)
    grad = max(np.abs(np.diff(f, axis=0)).max(), np.abs(np.diff(f, axis=1)).max())
    if border == cv2.BORDER_WRAP:
        grad = max(grad, np.abs(f[0] - f[-1]).max(), np.abs(f[:, 0] - f[:, -1]).max())
    if border == cv2.BORDER_CONSTANT:
        channels = 1 if f.ndim == 2 else f.shape[2]
        v = np.zeros(4)
        v[: np.size(value)] = np.ravel(value)
        grad = max(grad, np.abs(f.reshape(-1, channels) - v[:channels]).max())
    return (1.0 if img.dtype == np.uint8 else 1e-3) + grad / 32.0


# A magnifying perspective map with the source inside a larger destination, so every border
# mode is read: about 1.6x, with a little rotation and perspective.
M_PERSPECTIVE = np.array([[1.55, 0.18, 14.0], [-0.12, 1.62, 18.0], [0.0006, 0.0004, 1.0]])
M_AFFINE = np.array([[1.5, 0.25, 12.0], [-0.2, 1.7, 15.0]])
DSIZE = (170, 140)


def assert_close(got, want, tol, where=None):
    assert got.dtype == want.dtype and got.shape == want.shape
    diff = np.abs(got.astype(np.float64) - want.astype(np.float64))
    if where is not None:
        diff = diff[where]
    assert diff.max() <= tol, f"max difference {diff.max()} > {tol}"


@pytest.mark.parametrize("border", BORDERS)
@pytest.mark.parametrize("dtype", [np.uint8, np.float32])
@pytest.mark.parametrize("inverse", [False, True])
def test_warp_perspective_matches_cv2(border, dtype, inverse):
    src = smooth_image(3, dtype)
    M = np.linalg.inv(M_PERSPECTIVE) if inverse else M_PERSPECTIVE
    flags = cv2.INTER_LINEAR | (cv2.WARP_INVERSE_MAP if inverse else 0)
    value = (200, 30, 90)
    want = cv2.warpPerspective(src, M, DSIZE, flags=flags, borderMode=border, borderValue=value)
    got = texmap.warp_perspective(
        src, M, DSIZE, flags, border, value, filter="bilinear", colorspace="linear"
    )
    assert_close(got, want, tolerance(src, border, value))


@pytest.mark.parametrize("border", BORDERS)
@pytest.mark.parametrize("channels", [1, 2, 4])
def test_warp_affine_matches_cv2(border, channels):
    src = smooth_image(channels, np.uint8)
    want = cv2.warpAffine(src, M_AFFINE, DSIZE, flags=cv2.INTER_LINEAR, borderMode=border, borderValue=77)
    # cv2's camelCase keywords work as they are.
    got = texmap.warp_affine(
        src, M_AFFINE, DSIZE, flags=cv2.INTER_LINEAR, borderMode=border, borderValue=77,
        filter="bilinear", colorspace="linear",
    )
    if channels % 2 == 0:
        # Straight alpha: texmap filters premultiplied colour, OpenCV the raw channels, so
        # colour agrees only where alpha is constant over the taps; alpha itself always does.
        assert_close(got[..., -1], want[..., -1], tolerance(src, border, 77))
        src_opaque = src.copy()
        src_opaque[..., -1] = 255
        want = cv2.warpAffine(src_opaque, M_AFFINE, DSIZE, flags=cv2.INTER_LINEAR, borderMode=border)
        got = texmap.warp_affine(src_opaque, M_AFFINE, DSIZE, cv2.INTER_LINEAR, border,
                                 filter="bilinear", colorspace="linear")
        inside = want[..., -1] == 255
        assert_close(got, want, tolerance(src_opaque, border), where=inside)
    else:
        assert_close(got, want, tolerance(src, border, 77))


def remap_maps(combined=False):
    """A smooth, magnifying, non-projective distortion reaching past the source's edges."""
    y, x = np.mgrid[0:130, 0:150].astype(np.float64)
    map_x = 0.6 * x - 8.0 + 4.0 * np.sin(y / 13.0)
    map_y = 0.55 * y - 6.0 + 3.0 * np.cos(x / 17.0)
    if combined:
        return np.dstack([map_x, map_y]).astype(np.float32), None
    return map_x.astype(np.float32), map_y.astype(np.float32)


@pytest.mark.parametrize("border", BORDERS)
@pytest.mark.parametrize("dtype", [np.uint8, np.float32])
def test_remap_matches_cv2(border, dtype):
    src = smooth_image(3, dtype)
    map_x, map_y = remap_maps()
    want = cv2.remap(src, map_x, map_y, cv2.INTER_LINEAR, borderMode=border, borderValue=(10, 20, 30))
    got = texmap.remap(src, map_x, map_y, cv2.INTER_LINEAR, border, (10, 20, 30),
                       filter="bilinear", colorspace="linear")
    assert_close(got, want, tolerance(src, border, (10, 20, 30)))
    # OpenCV's combined CV_32FC2 map gives the same result.
    xy, _ = remap_maps(combined=True)
    got2 = texmap.remap(src, xy, None, cv2.INTER_LINEAR, border, (10, 20, 30),
                        filter="bilinear", colorspace="linear")
    np.testing.assert_array_equal(got2, got)


def source_points(M, shape):
    """Where each destination pixel's centre comes from, in OpenCV coordinates."""
    h, w = shape
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    Mi = np.linalg.inv(np.vstack([M, [0, 0, 1]]) if M.shape[0] == 2 else M)
    q = Mi @ np.stack([x.ravel(), y.ravel(), np.ones(x.size)])
    return (q[0] / q[2]).reshape(h, w), (q[1] / q[2]).reshape(h, w)


@pytest.mark.parametrize("warp", ["perspective", "affine", "remap"])
def test_border_transparent_matches_cv2_off_the_edge_band(warp):
    """BORDER_TRANSPARENT: pixels mapped from well inside the source are filtered as cv2 does;
    pixels mapped from well outside keep ``dst``. In the one-pixel band along the edge OpenCV 5
    blends its outside taps with ``dst`` while texmap decides by the source point, so the band
    is left out."""
    src = smooth_image(3, np.uint8)
    rng = np.random.default_rng(1)
    if warp == "remap":
        map_x, map_y = remap_maps()
        sx, sy = map_x.astype(np.float64), map_y.astype(np.float64)
        base = rng.integers(0, 256, (*map_x.shape, 3), dtype=np.uint8)
        want = cv2.remap(src, map_x, map_y, cv2.INTER_LINEAR, dst=base.copy(), borderMode=cv2.BORDER_TRANSPARENT)
        got = texmap.remap(src, map_x, map_y, cv2.INTER_LINEAR, cv2.BORDER_TRANSPARENT, dst=base.copy(),
                           filter="bilinear", colorspace="linear")
    else:
        M = M_PERSPECTIVE if warp == "perspective" else M_AFFINE
        cv_warp = cv2.warpPerspective if warp == "perspective" else cv2.warpAffine
        tm_warp = texmap.warp_perspective if warp == "perspective" else texmap.warp_affine
        base = rng.integers(0, 256, (DSIZE[1], DSIZE[0], 3), dtype=np.uint8)
        sx, sy = source_points(M, base.shape[:2])
        want = cv_warp(src, M, DSIZE, dst=base.copy(), flags=cv2.INTER_LINEAR,
                       borderMode=cv2.BORDER_TRANSPARENT)
        got = tm_warp(src, M, DSIZE, cv2.INTER_LINEAR, cv2.BORDER_TRANSPARENT, dst=base.copy(),
                      filter="bilinear", colorspace="linear")
    inside = (sx >= 0) & (sx <= W - 1) & (sy >= 0) & (sy <= H - 1)
    outside = (sx < -1) | (sx > W) | (sy < -1) | (sy > H)
    assert inside.sum() > 1000 and outside.sum() > 1000
    assert_close(got, want, tolerance(src), where=inside)
    np.testing.assert_array_equal(got[outside], base[outside])
    np.testing.assert_array_equal(want[outside], base[outside])


def test_dst_is_written_in_place_and_returned():
    src = smooth_image(3, np.uint8)
    dst = np.zeros((DSIZE[1], DSIZE[0], 3), np.uint8)
    out = texmap.warp_affine(src, M_AFFINE, DSIZE, dst=dst, filter="bilinear")
    assert out is dst and dst.any()


def test_constants_are_cv2s():
    names = [
        "INTER_NEAREST", "INTER_LINEAR", "INTER_CUBIC", "INTER_AREA", "INTER_LANCZOS4",
        "INTER_LINEAR_EXACT", "INTER_NEAREST_EXACT", "WARP_FILL_OUTLIERS", "WARP_INVERSE_MAP",
        "BORDER_CONSTANT", "BORDER_REPLICATE", "BORDER_REFLECT", "BORDER_WRAP",
        "BORDER_REFLECT_101", "BORDER_TRANSPARENT",
    ]
    for name in names:
        assert getattr(texmap, name) == getattr(cv2, name), name


def test_point_pair_solvers_match_cv2():
    src = np.float32([[0, 0], [200, 10], [190, 150], [5, 140]])
    dst = np.float32([[20, 30], [180, 5], [210, 170], [-10, 120]])
    # cv2 solves in float64 by SVD/LU: agreement to 1e-9 relative on entries of size ~1.
    np.testing.assert_allclose(texmap.get_perspective_transform(src, dst),
                               cv2.getPerspectiveTransform(src, dst), rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(texmap.get_affine_transform(src[:3], dst[:3]),
                               cv2.getAffineTransform(src[:3], dst[:3]), rtol=1e-7, atol=1e-9)
