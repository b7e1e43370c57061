"""Anti-aliasing is real: on a strongly minifying perspective view of a checkerboard, texmap's
default filter is far closer to a supersampled reference than OpenCV's INTER_LINEAR."""

import cv2
import numpy as np

import texmap

N, SQUARE = 512, 8  # texture side and checker square, texels
W, H = 256, 192  # destination
SUPERSAMPLES = 16  # per axis: 256 point samples per pixel


def checker(x, y):
    """The continuous checkerboard at OpenCV coordinates (texel i covers [i - 0.5, i + 0.5)),
    0 outside the texture (the constant border)."""
    inside = (x >= -0.5) & (x < N - 0.5) & (y >= -0.5) & (y < N - 0.5)
    c = (np.floor((x + 0.5) / SQUARE) + np.floor((y + 0.5) / SQUARE)) % 2
    return np.where(inside, c, 0.0)


def view():
    """The texture and a ground-plane view: the far edge 32 pixels wide, the near one 256, so
    the far rows shrink the texture 16 times (and more along the view)."""
    i = np.arange(N, dtype=np.float64)
    texture = checker(i[None, :], i[:, None]).astype(np.float32)
    src = np.float32([[-0.5, -0.5], [N - 0.5, -0.5], [N - 0.5, N - 0.5], [-0.5, N - 0.5]])
    dst = np.float32([[112, 8], [144, 8], [W - 0.5, H - 0.5], [-0.5, H - 0.5]])
    return texture, texmap.get_perspective_transform(src, dst)


def reference(M):
    """Each pixel's box average of the exact checkerboard: 16×16 point samples per pixel mapped
    through the exact inverse homography (float64)."""
    inv = np.linalg.inv(M)
    ys, xs = np.mgrid[0:H, 0:W].astype(np.float64)
    acc = np.zeros((H, W))
    for a in range(SUPERSAMPLES):
        for b in range(SUPERSAMPLES):
            x = xs - 0.5 + (a + 0.5) / SUPERSAMPLES
            y = ys - 0.5 + (b + 0.5) / SUPERSAMPLES
            w = inv[2, 0] * x + inv[2, 1] * y + inv[2, 2]
            u = (inv[0, 0] * x + inv[0, 1] * y + inv[0, 2]) / w
            v = (inv[1, 0] * x + inv[1, 1] * y + inv[1, 2]) / w
            acc += checker(u, v)
    return acc / SUPERSAMPLES**2


def psnr(img, ref, rows=slice(None)):
    return 10 * np.log10(1.0 / np.mean((img[rows].astype(np.float64) - ref[rows]) ** 2))


def test_default_filter_is_far_closer_to_the_supersampled_reference_than_cv2():
    """Measured (OpenCV 5.1): texmap's default (INTER_LINEAR → ewa-mip) 22.8 dB, cv2
    INTER_LINEAR 18.9 dB over the whole view (gap 3.9 dB); over the far half, where the
    minification is strongest, 23.2 dB against 17.6 dB (gap 5.5 dB). ``filter="bilinear"``
    reproduces cv2's figure (18.9 dB), so the gap is the filter, not the geometry. Asserted:
    at least 2 dB overall and 3 dB on the far half (about half the measured gaps; the
    reference is a box filter, which favours neither side's kernel)."""
    texture, M = view()
    ref = reference(M)
    ours = texmap.warp_perspective(texture, M, (W, H))  # cv2's default flags: INTER_LINEAR
    theirs = cv2.warpPerspective(texture, M, (W, H), flags=cv2.INTER_LINEAR)
    bilinear = texmap.warp_perspective(texture, M, (W, H), filter="bilinear")
    far = slice(0, H // 2)
    assert psnr(ours, ref) - psnr(theirs, ref) >= 2.0, (psnr(ours, ref), psnr(theirs, ref))
    assert psnr(ours, ref, far) - psnr(theirs, ref, far) >= 3.0
    # Same geometry: texmap's bilinear is cv2's INTER_LINEAR to within 0.1 dB.
    assert abs(psnr(bilinear, ref) - psnr(theirs, ref)) < 0.1


def test_every_interpolation_flag_beats_cv2s_same_flag():
    """Ported code stops aliasing whatever flag it uses. Measured (dB, whole view, texmap vs
    cv2): NEAREST 16.2 vs 15.9 (point sampling of a pyramid: no blur, little gain), LINEAR 22.8
    vs 18.9, CUBIC 35.0 vs 17.1, AREA 27.6 vs 18.9 (cv2 treats it as LINEAR), LANCZOS4 32.1 vs
    16.9. Asserted: never worse, and at least 2 dB better for every flag but NEAREST."""
    texture, M = view()
    ref = reference(M)
    for flag in [cv2.INTER_NEAREST, cv2.INTER_LINEAR, cv2.INTER_CUBIC, cv2.INTER_AREA, cv2.INTER_LANCZOS4]:
        ours = psnr(texmap.warp_perspective(texture, M, (W, H), flag), ref)
        theirs = psnr(cv2.warpPerspective(texture, M, (W, H), flags=flag), ref)
        margin = 0.0 if flag == cv2.INTER_NEAREST else 2.0
        assert ours - theirs >= margin, (flag, ours, theirs)
