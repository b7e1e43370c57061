"""texmap: alias-free image warping and texture filtering on NumPy.

Anti-aliased drop-in replacements for OpenCV's ``warpPerspective``, ``warpAffine`` and
``remap`` (same arguments, conventions and constants), point-pair solvers, and
:class:`Texture` for direct filtered lookups with any filter of Heckbert's 1986 survey.

Arrays: ``uint8``, ``uint16``, ``float32`` or ``float64`` (computed in float32), shape H×W or
H×W×C with C = 1 (gray), 2 (gray + alpha), 3 (RGB) or 4 (RGBA, straight alpha as in OpenCV
and PNG), any strides. Output dtype and shape follow the input, as in OpenCV.
``colorspace="auto"`` treats 8/16-bit data as sRGB and floats as linear; ``"linear"`` and
``"srgb"`` force either. Filtering always happens in linear light with premultiplied alpha.
Channel order is whatever the array holds (BGR from OpenCV stays BGR).

Interpolation flags without ``filter=`` map to anti-aliased equivalents, so ported code stops
aliasing:

====================  =======================================================================
OpenCV flag           texmap filter
====================  =======================================================================
INTER_NEAREST         ``mip-point`` (point-sampled pyramid)
INTER_LINEAR          ``ewa-mip`` (Gaussian EWA on the pyramid; the default)
INTER_CUBIC           ``ewa-mip`` with ``kernel=bspline`` (cubic B-spline; sharper)
INTER_AREA            ``sat-bilinear`` (exact box over the footprint's bounding rectangle)
INTER_LANCZOS4        ``ewa-mip`` with ``kernel=lanczos:1`` (Lanczos main lobe)
====================  =======================================================================

``filter=`` names any texmap filter (:func:`filters` lists them; ``filter="bilinear"`` is
OpenCV's ``INTER_LINEAR``) and wins over the flags; ``options=`` sets filter options by name,
e.g. ``{"max-anisotropy": 8}`` (the CLI's ``texmap filters`` lists each filter's keys).
"""

from __future__ import annotations

from typing import Any, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _texmap
from ._texmap import (
    BORDER_CONSTANT,
    BORDER_REFLECT,
    BORDER_REFLECT_101,
    BORDER_REPLICATE,
    BORDER_TRANSPARENT,
    BORDER_WRAP,
    INTER_AREA,
    INTER_CUBIC,
    INTER_LANCZOS4,
    INTER_LINEAR,
    INTER_LINEAR_EXACT,
    INTER_NEAREST,
    INTER_NEAREST_EXACT,
    WARP_FILL_OUTLIERS,
    WARP_INVERSE_MAP,
    Texture,
    __version__,
    filters,
    get_affine_transform,
    get_perspective_transform,
)

__all__ = [
    "BORDER_CONSTANT",
    "BORDER_REFLECT",
    "BORDER_REFLECT_101",
    "BORDER_REPLICATE",
    "BORDER_TRANSPARENT",
    "BORDER_WRAP",
    "INTER_AREA",
    "INTER_CUBIC",
    "INTER_LANCZOS4",
    "INTER_LINEAR",
    "INTER_LINEAR_EXACT",
    "INTER_NEAREST",
    "INTER_NEAREST_EXACT",
    "WARP_FILL_OUTLIERS",
    "WARP_INVERSE_MAP",
    "Texture",
    "__version__",
    "filters",
    "get_affine_transform",
    "get_perspective_transform",
    "remap",
    "warp_affine",
    "warp_perspective",
]

BorderValue = Union[float, Sequence[float]]
FilterOptions = Optional[Mapping[str, Any]]


def _border(
    border_mode: int, border_value: BorderValue, borderMode: Optional[int], borderValue: Optional[BorderValue]
) -> Tuple[int, BorderValue]:
    """OpenCV's camelCase keywords, accepted so that ported code runs unchanged."""
    if borderMode is not None:
        if border_mode != BORDER_CONSTANT:
            raise TypeError("border_mode: given twice (as border_mode and borderMode)")
        border_mode = borderMode
    if borderValue is not None:
        if not (isinstance(border_value, (int, float)) and border_value == 0):
            raise TypeError("border_value: given twice (as border_value and borderValue)")
        border_value = borderValue
    return border_mode, border_value


def warp_perspective(
    src: np.ndarray,
    M: Any,
    dsize: Tuple[int, int],
    flags: int = INTER_LINEAR,
    border_mode: int = BORDER_CONSTANT,
    border_value: BorderValue = 0,
    *,
    filter: Optional[str] = None,
    colorspace: str = "auto",
    dst: Optional[np.ndarray] = None,
    options: FilterOptions = None,
    borderMode: Optional[int] = None,
    borderValue: Optional[BorderValue] = None,
) -> np.ndarray:
    """``cv2.warpPerspective``, anti-aliased.

    ``M`` (3×3) maps source to destination pixels unless ``flags`` has ``WARP_INVERSE_MAP``;
    pixel centres are at integer coordinates and ``dsize`` is ``(width, height)``, as in
    OpenCV. ``border_mode`` takes every ``BORDER_*`` mode with OpenCV's meaning;
    ``border_value`` is a number or up to 4 numbers in the input's units (OpenCV's
    ``Scalar``: a single number sets the first channel only). ``BORDER_TRANSPARENT`` leaves
    destination pixels whose source point (the pixel centre mapped back) lies outside the
    source as they are in ``dst`` (zeros when ``dst`` is None); OpenCV 5 blends the outside
    taps with ``dst`` instead, so results differ in the one-pixel band along the edge.
    Pixels whose pre-image lies behind the eye (``w <= 0``) get the border value, where OpenCV
    samples the mirrored point.

    ``filter`` (a texmap filter name) wins over the interpolation bits of ``flags``; see the
    package docs for the flag → filter table. ``dst``, when given, must have the output's
    dtype and shape; it is written in place and returned. ``borderMode`` and ``borderValue``
    are OpenCV's spellings of ``border_mode`` and ``border_value``.

    Raises TypeError or ValueError naming the argument at fault.
    """
    border_mode, border_value = _border(border_mode, border_value, borderMode, borderValue)
    return _texmap.warp_perspective(
        src, M, dsize, flags, border_mode, border_value, filter, colorspace, dst, options
    )


def warp_affine(
    src: np.ndarray,
    M: Any,
    dsize: Tuple[int, int],
    flags: int = INTER_LINEAR,
    border_mode: int = BORDER_CONSTANT,
    border_value: BorderValue = 0,
    *,
    filter: Optional[str] = None,
    colorspace: str = "auto",
    dst: Optional[np.ndarray] = None,
    options: FilterOptions = None,
    borderMode: Optional[int] = None,
    borderValue: Optional[BorderValue] = None,
) -> np.ndarray:
    """``cv2.warpAffine``, anti-aliased: :func:`warp_perspective` with a 2×3 ``M``."""
    border_mode, border_value = _border(border_mode, border_value, borderMode, borderValue)
    return _texmap.warp_affine(src, M, dsize, flags, border_mode, border_value, filter, colorspace, dst, options)


def remap(
    src: np.ndarray,
    map_x: np.ndarray,
    map_y: Optional[np.ndarray],
    interpolation: int = INTER_LINEAR,
    border_mode: int = BORDER_CONSTANT,
    border_value: BorderValue = 0,
    *,
    filter: Optional[str] = None,
    colorspace: str = "auto",
    dst: Optional[np.ndarray] = None,
    options: FilterOptions = None,
    borderMode: Optional[int] = None,
    borderValue: Optional[BorderValue] = None,
) -> np.ndarray:
    """``cv2.remap``, anti-aliased.

    ``map_x`` and ``map_y`` are float32 H×W maps of absolute source coordinates (pixel centres
    at integers), or ``map_x`` is OpenCV's combined H×W×2 map and ``map_y`` is None. The output
    has the maps' size. Each pixel's footprint comes from differencing the maps (central
    differences; one-sided at the edge, beside non-finite entries, and across discontinuities,
    where the shorter side is taken so that a seam does not blur). Non-finite map entries get
    the border value. Other arguments as :func:`warp_perspective`.
    """
    border_mode, border_value = _border(border_mode, border_value, borderMode, borderValue)
    return _texmap.remap(
        src, map_x, map_y, interpolation, border_mode, border_value, filter, colorspace, dst, options
    )
