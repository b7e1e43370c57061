//! `texmap._texmap`: the private extension module behind the `texmap` Python package.
//!
//! Thin wrappers only: convert NumPy arrays and Python values, call `texmap::cv` (which does
//! every computation, conventions included), map errors. The GIL is released around all work,
//! and a panic becomes `RuntimeError` instead of reaching Python.

mod convert;
mod texture;

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyEllipsis};
use texmap::cv::{self, Array, BorderMode, Colorspace, SamplesMut, WarpOptions};
use texmap::mapping::Remap;

use crate::convert::{image_array, image_shape, OutBuffer};

/// A core error as the Python exception for it; every message starts with the argument's name.
pub(crate) fn error(e: texmap::Error) -> PyErr {
    match e {
        texmap::Error::InvalidArgument { .. }
        | texmap::Error::Singular { .. }
        | texmap::Error::Degenerate { .. } => PyValueError::new_err(e.to_string()),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// `e` naming `name` where the core names the interpolation `flags` (remap calls it
/// `interpolation`).
fn rename_flags(e: texmap::Error, name: &str) -> texmap::Error {
    match e {
        texmap::Error::InvalidArgument { name: n, reason } if n == "flags" => {
            texmap::Error::invalid(name, reason)
        }
        other => other,
    }
}

/// Run `work` without the GIL, turning a panic into `RuntimeError`.
pub(crate) fn detached<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> texmap::Result<T> + Send,
) -> PyResult<T> {
    let result = py.detach(|| catch_unwind(AssertUnwindSafe(work)));
    match result {
        Ok(r) => r.map_err(error),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(PyRuntimeError::new_err(format!("texmap internal error (please report): {what}")))
        }
    }
}

/// `options` (a dict of filter option names to values) as text pairs.
pub(crate) fn option_pairs(options: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let mut pairs = Vec::new();
    if let Some(d) = options {
        for (k, v) in d.iter() {
            let key: String = k.str()?.extract()?;
            // Python's bools print as True/False; the core parses lowercase.
            let value = if v.is_instance_of::<pyo3::types::PyBool>() {
                if v.is_truthy()? { "true" } else { "false" }.to_string()
            } else {
                v.str()?.extract()?
            };
            pairs.push((key, value));
        }
    }
    Ok(pairs)
}

/// What every warp takes besides its geometry, converted.
struct Common {
    options: WarpOptions,
}

impl Common {
    #[allow(clippy::too_many_arguments)]
    fn new(
        flags_name: &str,
        interpolation: i32,
        border_mode: i32,
        border_value: &Bound<'_, PyAny>,
        filter: Option<&str>,
        colorspace: &str,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (filter, filter_options) = cv::filter_for(interpolation, filter, &option_pairs(options)?)
            .map_err(|e| error(rename_flags(e, flags_name)))?;
        let border = BorderMode::from_cv(border_mode).map_err(error)?;
        let border_value = convert::border_value(border_value, "border_value")?;
        let colorspace: Colorspace = colorspace.parse().map_err(error)?;
        Ok(Self { options: WarpOptions { filter, filter_options, border, border_value, colorspace } })
    }
}

/// The shared body of the warps: `src` and `dst` converted, `work` run detached into the
/// output buffer, the result returned (written into `dst` when given, as OpenCV does).
fn warp_into<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    (width, height): (u32, u32),
    dst: Option<&Bound<'py, PyAny>>,
    work: impl FnOnce(&Array<'_>, SamplesMut<'_>) -> texmap::Result<()> + Send,
) -> PyResult<Bound<'py, PyAny>> {
    let (image, shape, ndim) = image_array(src, "src")?;
    let out_shape = image_shape(height, width, shape.channels, ndim);
    let mut buffer = match dst {
        Some(d) => {
            let (dimage, dshape, dndim) = image_array(d, "dst")?;
            let same = dimage.sample_type() == image.sample_type()
                && image_shape(dshape.height, dshape.width, dshape.channels, dndim) == out_shape;
            if !same {
                return Err(PyValueError::new_err(format!(
                    "dst: must be a {} array of shape {out_shape:?} (the destination of src)",
                    image.sample_type().name()
                )));
            }
            OutBuffer::copy_of(&dimage)
        }
        None => OutBuffer::zeros(image.sample_type(), out_shape.iter().product()),
    };
    let samples = image.contiguous();
    let array = Array::new("src", samples.samples(), shape).map_err(error)?;
    let out = buffer.samples_mut();
    detached(py, || work(&array, out))?;
    let result = buffer.into_array(py, &out_shape)?;
    match dst {
        Some(d) => {
            d.set_item(PyEllipsis::get(py), result)?;
            Ok(d.clone())
        }
        None => Ok(result),
    }
}

/// Native `warp_perspective`; the `texmap` package wraps it with OpenCV's defaults.
#[pyfunction]
#[allow(non_snake_case, clippy::too_many_arguments)]
#[pyo3(signature = (src, M, dsize, flags, border_mode, border_value, filter, colorspace, dst, options))]
fn warp_perspective<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    M: &Bound<'py, PyAny>,
    dsize: &Bound<'py, PyAny>,
    flags: i32,
    border_mode: i32,
    border_value: &Bound<'py, PyAny>,
    filter: Option<&str>,
    colorspace: &str,
    dst: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let m = convert::matrix::<3, 3>(M, "M")?;
    let size = convert::dsize(dsize)?;
    let (interpolation, inverse) = cv::split_warp_flags(flags).map_err(error)?;
    let common = Common::new("flags", interpolation, border_mode, border_value, filter, colorspace, options)?;
    warp_into(py, src, size, dst, move |array, out| {
        cv::warp_perspective(array, m, inverse, size, &common.options, out)
    })
}

/// Native `warp_affine`; the `texmap` package wraps it with OpenCV's defaults.
#[pyfunction]
#[allow(non_snake_case, clippy::too_many_arguments)]
#[pyo3(signature = (src, M, dsize, flags, border_mode, border_value, filter, colorspace, dst, options))]
fn warp_affine<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    M: &Bound<'py, PyAny>,
    dsize: &Bound<'py, PyAny>,
    flags: i32,
    border_mode: i32,
    border_value: &Bound<'py, PyAny>,
    filter: Option<&str>,
    colorspace: &str,
    dst: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let m = convert::matrix::<2, 3>(M, "M")?;
    let size = convert::dsize(dsize)?;
    let (interpolation, inverse) = cv::split_warp_flags(flags).map_err(error)?;
    let common = Common::new("flags", interpolation, border_mode, border_value, filter, colorspace, options)?;
    warp_into(py, src, size, dst, move |array, out| {
        cv::warp_affine(array, m, inverse, size, &common.options, out)
    })
}

/// Native `remap`; the `texmap` package wraps it with OpenCV's defaults.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (src, map_x, map_y, interpolation, border_mode, border_value, filter, colorspace, dst, options))]
fn remap<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    map_x: &Bound<'py, PyAny>,
    map_y: Option<&Bound<'py, PyAny>>,
    interpolation: i32,
    border_mode: i32,
    border_value: &Bound<'py, PyAny>,
    filter: Option<&str>,
    colorspace: &str,
    dst: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (xs, ys, h, w) = match map_y {
        Some(map_y) => {
            let (xs, h, w) = convert::map_array(map_x, "map_x", false)?;
            let (ys, hy, wy) = convert::map_array(map_y, "map_y", false)?;
            if (hy, wy) != (h, w) {
                return Err(PyValueError::new_err(format!(
                    "map_y: shape ({hy}, {wy}) differs from map_x's ({h}, {w})"
                )));
            }
            (xs, ys, h, w)
        }
        None => {
            // OpenCV's CV_32FC2 map: (x, y) pairs.
            let (pairs, h, w) = convert::map_array(map_x, "map_x", true)?;
            let xs = pairs.iter().step_by(2).copied().collect();
            let ys = pairs.iter().skip(1).step_by(2).copied().collect();
            (xs, ys, h, w)
        }
    };
    let common =
        Common::new("interpolation", interpolation, border_mode, border_value, filter, colorspace, options)?;
    let side = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    let (w, h) = (side(w), side(h));
    warp_into(py, src, (w, h), dst, move |array, out| {
        let map = Remap::from_cv(w, h, &xs, &ys)?;
        cv::remap(array, &map, &common.options, out)
    })
}

/// `cv2.getPerspectiveTransform`: the 3×3 float64 matrix taking four `src_pts` to `dst_pts`.
#[pyfunction]
fn get_perspective_transform<'py>(
    py: Python<'py>,
    src_pts: &Bound<'py, PyAny>,
    dst_pts: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let src = convert::matrix::<4, 2>(src_pts, "src_pts")?;
    let dst = convert::matrix::<4, 2>(dst_pts, "dst_pts")?;
    let m = cv::get_perspective_transform(src, dst).map_err(error)?;
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    OutBuffer::F64(flat).into_array(py, &[3, 3])
}

/// `cv2.getAffineTransform`: the 2×3 float64 matrix taking three `src_pts` to `dst_pts`.
#[pyfunction]
fn get_affine_transform<'py>(
    py: Python<'py>,
    src_pts: &Bound<'py, PyAny>,
    dst_pts: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let src = convert::matrix::<3, 2>(src_pts, "src_pts")?;
    let dst = convert::matrix::<3, 2>(dst_pts, "dst_pts")?;
    let m = cv::get_affine_transform(src, dst).map_err(error)?;
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    OutBuffer::F64(flat).into_array(py, &[2, 3])
}

/// The names of texmap's filters, in the survey's order (`repeated-n` takes n = 1..4).
#[pyfunction]
fn filters() -> Vec<&'static str> {
    texmap::filter::FilterKind::all().map(|k| k.name()).collect()
}

#[pymodule]
fn _texmap(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(warp_perspective, m)?)?;
    m.add_function(wrap_pyfunction!(warp_affine, m)?)?;
    m.add_function(wrap_pyfunction!(remap, m)?)?;
    m.add_function(wrap_pyfunction!(get_perspective_transform, m)?)?;
    m.add_function(wrap_pyfunction!(get_affine_transform, m)?)?;
    m.add_function(wrap_pyfunction!(filters, m)?)?;
    m.add_class::<texture::Texture>()?;
    for (name, value) in [
        ("INTER_NEAREST", cv::INTER_NEAREST),
        ("INTER_LINEAR", cv::INTER_LINEAR),
        ("INTER_CUBIC", cv::INTER_CUBIC),
        ("INTER_AREA", cv::INTER_AREA),
        ("INTER_LANCZOS4", cv::INTER_LANCZOS4),
        ("INTER_LINEAR_EXACT", cv::INTER_LINEAR_EXACT),
        ("INTER_NEAREST_EXACT", cv::INTER_NEAREST_EXACT),
        ("WARP_FILL_OUTLIERS", cv::WARP_FILL_OUTLIERS),
        ("WARP_INVERSE_MAP", cv::WARP_INVERSE_MAP),
        ("BORDER_CONSTANT", cv::BORDER_CONSTANT),
        ("BORDER_REPLICATE", cv::BORDER_REPLICATE),
        ("BORDER_REFLECT", cv::BORDER_REFLECT),
        ("BORDER_WRAP", cv::BORDER_WRAP),
        ("BORDER_REFLECT_101", cv::BORDER_REFLECT_101),
        ("BORDER_TRANSPARENT", cv::BORDER_TRANSPARENT),
    ] {
        m.add(name, value)?;
    }
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
