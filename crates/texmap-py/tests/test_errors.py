"""Bad input raises TypeError or ValueError whose message names the argument, never a crash."""

import numpy as np
import pytest

import texmap

IMG = np.zeros((20, 30, 3), np.uint8)
M3 = np.array([[1.0, 0.0, 2.0], [0.0, 1.0, 3.0], [0.0, 0.0, 1.0]])
M2 = M3[:2]
MAP = np.zeros((10, 12), np.float32)


def raises(exc, name, fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` raises ``exc`` with a message starting with ``name:``."""
    with pytest.raises(exc) as info:
        fn(*args, **kwargs)
    assert str(info.value).startswith(name + ":"), str(info.value)
    return str(info.value)


@pytest.mark.parametrize("warp,m", [(texmap.warp_perspective, M3), (texmap.warp_affine, M2)])
def test_bad_sources(warp, m):
    raises(TypeError, "src", warp, IMG.astype(np.int32), m, (8, 8))
    raises(TypeError, "src", warp, IMG.astype(bool), m, (8, 8))
    raises(TypeError, "src", warp, IMG.astype(np.complex64), m, (8, 8))
    raises(TypeError, "src", warp, [[1, 2], [3, 4]], m, (8, 8))
    raises(TypeError, "src", warp, np.zeros(5, np.uint8), m, (8, 8))
    raises(TypeError, "src", warp, np.zeros((2, 2, 2, 2), np.uint8), m, (8, 8))
    raises(ValueError, "src", warp, np.zeros((0, 5), np.uint8), m, (8, 8))
    raises(ValueError, "src", warp, np.zeros((5, 5, 0), np.uint8), m, (8, 8))
    raises(ValueError, "src", warp, np.zeros((5, 5, 5), np.uint8), m, (8, 8))


def test_bad_matrices():
    raises(ValueError, "M", texmap.warp_perspective, IMG, M2, (8, 8))
    raises(ValueError, "M", texmap.warp_affine, IMG, M3, (8, 8))
    raises(ValueError, "M", texmap.warp_affine, IMG, np.zeros(6), (8, 8))
    raises(TypeError, "M", texmap.warp_perspective, IMG, "identity", (8, 8))
    for bad in [np.nan, np.inf]:
        m = M3.copy()
        m[0, 1] = bad
        raises(ValueError, "M", texmap.warp_perspective, IMG, m, (8, 8))
        raises(ValueError, "M", texmap.warp_affine, IMG, m[:2], (8, 8))
    singular = np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0]])
    raises(ValueError, "M", texmap.warp_perspective, IMG, singular, (8, 8))
    raises(ValueError, "M", texmap.warp_affine, IMG, singular[:2], (8, 8))
    raises(ValueError, "M", texmap.warp_perspective, IMG, np.zeros((3, 3)), (8, 8))


@pytest.mark.parametrize("dsize", [(0, 8), (8, 0), (-4, 8), (8, -1), (70000, 8), (60000, 60000)])
def test_bad_dsize(dsize):
    raises(ValueError, "dsize", texmap.warp_perspective, IMG, M3, dsize)
    raises(ValueError, "dsize", texmap.warp_affine, IMG, M2, dsize)


def test_dsize_must_be_a_pair():
    raises(TypeError, "dsize", texmap.warp_perspective, IMG, M3, 8)
    raises(TypeError, "dsize", texmap.warp_perspective, IMG, M3, (8, 8, 8))


def test_bad_names_and_codes():
    msg = raises(ValueError, "filter", texmap.warp_perspective, IMG, M3, (8, 8), filter="bicubic")
    for name in texmap.filters():
        assert name in msg  # the valid names are listed
    raises(ValueError, "colorspace", texmap.warp_perspective, IMG, M3, (8, 8), colorspace="gamma")
    raises(ValueError, "border_mode", texmap.warp_perspective, IMG, M3, (8, 8), border_mode=9)
    raises(ValueError, "flags", texmap.warp_perspective, IMG, M3, (8, 8), flags=7)
    raises(ValueError, "flags", texmap.warp_perspective, IMG, M3, (8, 8), flags=64)
    raises(ValueError, "border_value", texmap.warp_perspective, IMG, M3, (8, 8), border_value=(1, 2, 3, 4, 5))
    raises(TypeError, "border_value", texmap.warp_perspective, IMG, M3, (8, 8), border_value="red")
    raises(ValueError, "option", texmap.warp_perspective, IMG, M3, (8, 8), options={"no-such": 1})
    raises(TypeError, "border_mode", texmap.warp_affine, IMG, M2, (8, 8), 0, 1, borderMode=2)


def test_bad_dst():
    raises(ValueError, "dst", texmap.warp_perspective, IMG, M3, (8, 8), dst=np.zeros((8, 8, 3), np.float32))
    raises(ValueError, "dst", texmap.warp_perspective, IMG, M3, (8, 8), dst=np.zeros((9, 8, 3), np.uint8))
    raises(ValueError, "dst", texmap.warp_perspective, IMG, M3, (8, 8), dst=np.zeros((8, 8), np.uint8))


def test_bad_maps():
    raises(TypeError, "map_x", texmap.remap, IMG, MAP.astype(np.float64), MAP)
    raises(TypeError, "map_y", texmap.remap, IMG, MAP, MAP.astype(np.int16))
    raises(TypeError, "map_x", texmap.remap, IMG, MAP.tolist(), MAP)
    raises(ValueError, "map_y", texmap.remap, IMG, MAP, MAP[:, :5])
    raises(ValueError, "map_x", texmap.remap, IMG, MAP[None], MAP)
    raises(ValueError, "map_x", texmap.remap, IMG, np.zeros((0, 4), np.float32), np.zeros((0, 4), np.float32))
    raises(ValueError, "map_x", texmap.remap, IMG, np.zeros((4, 4, 3), np.float32), None)
    raises(ValueError, "map_x", texmap.remap, IMG, MAP, None)
    raises(ValueError, "interpolation", texmap.remap, IMG, MAP, MAP, 9)
    raises(ValueError, "interpolation", texmap.remap, IMG, MAP, MAP, 32)  # WARP_RELATIVE_MAP: not supported


def test_bad_point_sets():
    square = np.float32([[0, 0], [1, 0], [1, 1], [0, 1]])
    line = np.float32([[0, 0], [1, 1], [2, 2], [3, 3]])
    raises(ValueError, "src_pts", texmap.get_perspective_transform, line, square)
    raises(ValueError, "dst_pts", texmap.get_perspective_transform, square, line)
    raises(ValueError, "src_pts", texmap.get_perspective_transform, square[:3], square)
    raises(ValueError, "src_pts", texmap.get_affine_transform, line[:3], square[:3])
    raises(ValueError, "dst_pts", texmap.get_affine_transform, square[:3], square)
    nan = square.copy()
    nan[2, 0] = np.nan
    raises(ValueError, "dst_pts", texmap.get_perspective_transform, square, nan)


def test_bad_textures_and_lookups():
    raises(TypeError, "array", texmap.Texture, IMG.astype(np.int8))
    raises(ValueError, "wrap", texmap.Texture, IMG, wrap="tile")
    raises(ValueError, "filter", texmap.Texture, IMG, filter="magic")
    raises(ValueError, "colorspace", texmap.Texture, IMG, colorspace="rec709")
    t = texmap.Texture(IMG)
    eye = np.eye(2)[None]
    raises(ValueError, "uv", t.sample, np.zeros((1, 3)), eye)
    raises(ValueError, "jacobian", t.sample, np.zeros((1, 2)), np.eye(2))
    raises(ValueError, "jacobian", t.sample, np.zeros((2, 2)), eye)
    raises(TypeError, "uv", t.sample, "here", eye)
    raises(ValueError, "filter", t.sample, np.zeros((1, 2)), eye, filter="nope")
    # Huge and non-finite footprints are total: a finite value or the border.
    out = t.sample([[1e30, -1e30], [np.inf, 0.0], [5.0, 5.0]], [[[1e30, 0], [0, 1e30]], [[1, 0], [0, 1]],
                                                               [[np.nan, 0], [0, 1]]])
    assert out.shape == (3, 3)
