# Stubs of texmap's native module (crates/texmap-py/src); tests/test_stubs.py checks them
# against the built module. The public API, with OpenCV's defaults, is texmap/__init__.py.
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

__version__: str

INTER_NEAREST: int
INTER_LINEAR: int
INTER_CUBIC: int
INTER_AREA: int
INTER_LANCZOS4: int
INTER_LINEAR_EXACT: int
INTER_NEAREST_EXACT: int
WARP_FILL_OUTLIERS: int
WARP_INVERSE_MAP: int
BORDER_CONSTANT: int
BORDER_REPLICATE: int
BORDER_REFLECT: int
BORDER_WRAP: int
BORDER_REFLECT_101: int
BORDER_TRANSPARENT: int

def warp_perspective(
    src: np.ndarray,
    M: Any,
    dsize: Sequence[int],
    flags: int,
    border_mode: int,
    border_value: Union[float, Sequence[float]],
    filter: Optional[str],
    colorspace: str,
    dst: Optional[np.ndarray],
    options: Optional[Mapping[str, Any]],
) -> np.ndarray: ...
def warp_affine(
    src: np.ndarray,
    M: Any,
    dsize: Sequence[int],
    flags: int,
    border_mode: int,
    border_value: Union[float, Sequence[float]],
    filter: Optional[str],
    colorspace: str,
    dst: Optional[np.ndarray],
    options: Optional[Mapping[str, Any]],
) -> np.ndarray: ...
def remap(
    src: np.ndarray,
    map_x: np.ndarray,
    map_y: Optional[np.ndarray],
    interpolation: int,
    border_mode: int,
    border_value: Union[float, Sequence[float]],
    filter: Optional[str],
    colorspace: str,
    dst: Optional[np.ndarray],
    options: Optional[Mapping[str, Any]],
) -> np.ndarray: ...
def get_perspective_transform(src_pts: Any, dst_pts: Any) -> np.ndarray: ...
def get_affine_transform(src_pts: Any, dst_pts: Any) -> np.ndarray: ...
def filters() -> List[str]: ...

class Texture:
    """A texture for direct filtered lookups.

    ``uv`` are level-0 texel coordinates with texel centres at +0.5 (texel (i, j) covers
    [i, i+1) × [j, j+1); not OpenCV's integer centres), Jacobians are full derivatives in
    texels per pixel, ``[[du_dx, du_dy], [dv_dx, dv_dy]]``.
    """

    def __init__(
        self, array: np.ndarray, *, wrap: str = "repeat", colorspace: str = "auto", filter: str = "ewa-mip"
    ) -> None: ...
    def sample(self, uv: Any, jacobian: Any, *, filter: Optional[str] = None) -> np.ndarray: ...
    def stats(self) -> Dict[str, int]: ...
    def reset_stats(self) -> None: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def channels(self) -> int: ...
    @property
    def built_filters(self) -> List[str]: ...
