"""Round trips with scikit-image's test images: dtype and shape are preserved for every
supported dtype and channel count, strided input equals its contiguous copy, and an identity
warp gives the image back."""

import numpy as np
import pytest
from skimage import data

import texmap

IDENTITY = np.eye(3)


def images():
    """skimage's bundled images (no download): gray, gray+alpha, RGB, RGBA, at each dtype."""
    rgb = data.astronaut()[::4, ::4]  # 128×128×3 uint8
    gray = data.camera()[::4, ::4]  # 128×128 uint8
    alpha = data.coins()[:128, :128]  # a varying alpha channel
    out = {
        "gray": gray,
        "gray1": gray[..., None],
        "gray+alpha": np.dstack([gray, alpha]),
        "rgb": rgb,
        "rgba": np.dstack([rgb, alpha]),
    }
    return out


@pytest.mark.parametrize("name", list(images()))
@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32, np.float64])
def test_identity_warp_gives_the_image_back(name, dtype):
    """Bilinear at texel centres reads single texels; decode → premultiply → unpremultiply →
    encode is exact for every 8-bit code (core test), and within a 16-bit code's 1/2 for 16
    bits. Floats: f32 arithmetic on values up to 1, 1e-6. Colour where alpha is 0 is lost to
    premultiplication (it reads 0), as in any premultiplied pipeline: compared where alpha > 0."""
    img = images()[name]
    if dtype == np.uint16:
        img = img.astype(np.uint16) * 257
    elif dtype in (np.float32, np.float64):
        img = (img / 255.0).astype(dtype)
    h, w = img.shape[:2]
    for colorspace in ["auto", "linear", "srgb"]:
        out = texmap.warp_perspective(img, IDENTITY, (w, h), filter="bilinear", colorspace=colorspace)
        assert out.dtype == img.dtype and out.shape == img.shape
        has_alpha = img.ndim == 3 and img.shape[2] in (2, 4)
        keep = img[..., -1] > 0 if has_alpha else np.ones((h, w), bool)
        tol = 1e-6 if img.dtype.kind == "f" else 0
        diff = np.abs(out.astype(np.float64) - img.astype(np.float64))
        assert diff[keep].max() <= tol, (colorspace, diff[keep].max())


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32, np.float64])
@pytest.mark.parametrize("channels", [1, 2, 3, 4])
def test_default_filter_preserves_dtype_and_shape(dtype, channels):
    img = images()["rgba"][..., :channels].astype(dtype)
    if channels == 1:
        img = img[..., 0]
    M = np.array([[0.5, 0.1, 3.0], [-0.1, 0.45, 5.0], [0.0003, 0.0001, 1.0]])
    for warp, m in [(texmap.warp_perspective, M), (texmap.warp_affine, M[:2])]:
        out = warp(img, m, (50, 40))
        expect = (40, 50) if channels == 1 else (40, 50, channels)
        assert out.dtype == img.dtype and out.shape == expect
        assert np.isfinite(out.astype(np.float64)).all()
    mx, my = np.meshgrid(np.linspace(0, 127, 30, dtype=np.float32), np.linspace(0, 127, 20, dtype=np.float32))
    out = texmap.remap(img, mx, my)
    assert out.dtype == img.dtype and out.shape[:2] == (20, 30) and out.ndim == img.ndim


def test_strided_input_equals_its_contiguous_copy():
    rgb = data.astronaut()
    M = np.array([[0.3, 0.05, 2.0], [-0.04, 0.3, 4.0], [0.0002, 0.0001, 1.0]])
    views = {
        "every other pixel": rgb[::2, ::2],
        "reversed channels": rgb[:256, :256, ::-1],
        "transposed": rgb[:256, :300].transpose(1, 0, 2),
        "fortran order": np.asfortranarray(rgb[:200, :200]),
        "one channel of three": rgb[:200, :200, 1],
    }
    for name, v in views.items():
        assert not v.flags.c_contiguous, name
        got = texmap.warp_perspective(v, M, (64, 48))
        want = texmap.warp_perspective(np.ascontiguousarray(v), M, (64, 48))
        np.testing.assert_array_equal(got, want, err_msg=name)
    mx = np.asfortranarray(np.tile(np.arange(40, dtype=np.float32), (30, 1)) * 3)
    my = np.asfortranarray(np.tile(np.arange(30, dtype=np.float32)[:, None], (1, 40)) * 3)
    np.testing.assert_array_equal(
        texmap.remap(rgb, mx, my), texmap.remap(rgb, np.ascontiguousarray(mx), np.ascontiguousarray(my))
    )


def test_texture_samples_follow_the_core_conventions():
    """Texel (i, j)'s centre is (i + 0.5, j + 0.5); bilinear there reads the texel exactly."""
    rgb = data.astronaut()[:64, :64]
    t = texmap.Texture(rgb, filter="bilinear")
    assert (t.width, t.height, t.channels) == (64, 64, 3)
    ij = np.array([[0, 0], [10, 3], [63, 63], [5, 40]])
    uv = ij + 0.5
    jac = np.tile(np.eye(2), (len(uv), 1, 1))
    out = t.sample(uv, jac)
    assert out.dtype == np.uint8 and out.shape == (4, 3)
    np.testing.assert_array_equal(out, rgb[ij[:, 1], ij[:, 0]])
    s = t.stats()
    assert s["lookups"] == 4 and s["texel_reads"] == 16  # bilinear: 4 reads per lookup
    t.reset_stats()
    assert t.stats()["lookups"] == 0
    # A prefiltered filter is built once and reused: a minifying footprint averages.
    flat = np.full((64, 64), 0.25, np.float32)
    t = texmap.Texture(flat)
    big = np.tile(8 * np.eye(2), (3, 1, 1))
    out = t.sample([[10, 10], [30.2, 7.7], [50, 60]], big)
    # A constant texture filters to itself: f32 weights normalized, 1e-6.
    np.testing.assert_allclose(out, 0.25, atol=1e-6)
    t.sample([[1, 1]], big[:1], filter="trilinear")
    t.sample([[1, 1]], big[:1], filter="trilinear")
    assert t.built_filters == ["ewa-mip", "trilinear"]
    # Non-finite lookups give the border value (transparent black for wrap="border").
    t = texmap.Texture(flat, wrap="border")
    assert t.sample([[np.nan, 1.0]], big[:1])[0] == 0.0
