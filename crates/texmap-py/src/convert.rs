//! NumPy arrays to texmap's core types and back: dtype and shape checks, contiguous copies of
//! strided input, output arrays of the input's dtype.

use std::borrow::Cow;

use numpy::ndarray::IxDyn;
use numpy::prelude::*;
use numpy::{
    dtype, AllowTypeChange, Element, PyArrayDyn, PyArrayLikeDyn, PyReadonlyArrayDyn, PyUntypedArray,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use texmap::cv::{SampleType, Samples, SamplesMut, Shape};

/// An image array as handed in: its typed, read-only view and its shape.
pub enum ImageArray<'py> {
    U8(PyReadonlyArrayDyn<'py, u8>),
    U16(PyReadonlyArrayDyn<'py, u16>),
    F32(PyReadonlyArrayDyn<'py, f32>),
    F64(PyReadonlyArrayDyn<'py, f64>),
}

/// The samples of an image array, C-contiguous: borrowed when they already are, else copied.
pub enum Contiguous<'a> {
    U8(Cow<'a, [u8]>),
    U16(Cow<'a, [u16]>),
    F32(Cow<'a, [f32]>),
    F64(Cow<'a, [f64]>),
}

impl Contiguous<'_> {
    pub fn samples(&self) -> Samples<'_> {
        match self {
            Contiguous::U8(s) => Samples::U8(s),
            Contiguous::U16(s) => Samples::U16(s),
            Contiguous::F32(s) => Samples::F32(s),
            Contiguous::F64(s) => Samples::F64(s),
        }
    }
}

fn contiguous<'a, T: Element + Copy>(a: &'a PyReadonlyArrayDyn<'_, T>) -> Cow<'a, [T]> {
    // `as_slice` also accepts Fortran order: only C order is the core's layout.
    match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => Cow::Borrowed(s),
        _ => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// `name` must be a NumPy array of a supported dtype (uint8, uint16, float32, float64) and shape
/// `H×W` or `H×W×C`, C = 1..4.
pub fn image_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<(ImageArray<'py>, Shape, usize)> {
    let array = obj.cast::<PyUntypedArray>().map_err(|_| {
        PyTypeError::new_err(format!("{name}: expected a numpy.ndarray, got {}", type_name(obj)))
    })?;
    let py = obj.py();
    let dt = array.dtype();
    let typed = if dt.is_equiv_to(&dtype::<u8>(py)) {
        ImageArray::U8(obj.extract()?)
    } else if dt.is_equiv_to(&dtype::<u16>(py)) {
        ImageArray::U16(obj.extract()?)
    } else if dt.is_equiv_to(&dtype::<f32>(py)) {
        ImageArray::F32(obj.extract()?)
    } else if dt.is_equiv_to(&dtype::<f64>(py)) {
        ImageArray::F64(obj.extract()?)
    } else {
        return Err(PyTypeError::new_err(format!(
            "{name}: dtype {dt} is not supported; use uint8, uint16, float32 or float64"
        )));
    };
    let dims = array.shape();
    let (h, w, c) = match *dims {
        [h, w] => (h, w, 1),
        [h, w, c] => (h, w, c),
        _ => {
            return Err(PyTypeError::new_err(format!(
                "{name}: expected a 2-D (H×W) or 3-D (H×W×C) array, got {} dimensions",
                dims.len()
            )))
        }
    };
    if h == 0 || w == 0 {
        return Err(PyValueError::new_err(format!("{name}: the array is empty (shape {dims:?})")));
    }
    let shape = Shape::new(name, h, w, c).map_err(crate::error)?;
    Ok((typed, shape, dims.len()))
}

impl ImageArray<'_> {
    pub fn contiguous(&self) -> Contiguous<'_> {
        match self {
            ImageArray::U8(a) => Contiguous::U8(contiguous(a)),
            ImageArray::U16(a) => Contiguous::U16(contiguous(a)),
            ImageArray::F32(a) => Contiguous::F32(contiguous(a)),
            ImageArray::F64(a) => Contiguous::F64(contiguous(a)),
        }
    }

    pub fn sample_type(&self) -> SampleType {
        match self {
            ImageArray::U8(_) => SampleType::U8,
            ImageArray::U16(_) => SampleType::U16,
            ImageArray::F32(_) => SampleType::F32,
            ImageArray::F64(_) => SampleType::F64,
        }
    }
}

/// An output buffer of one sample type.
pub enum OutBuffer {
    U8(Vec<u8>),
    U16(Vec<u16>),
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl OutBuffer {
    /// `len` zeros of `ty`.
    pub fn zeros(ty: SampleType, len: usize) -> Self {
        match ty {
            SampleType::U8 => OutBuffer::U8(vec![0; len]),
            SampleType::U16 => OutBuffer::U16(vec![0; len]),
            SampleType::F32 => OutBuffer::F32(vec![0.0; len]),
            SampleType::F64 => OutBuffer::F64(vec![0.0; len]),
        }
    }

    /// A copy of `array`'s samples (C order).
    pub fn copy_of(array: &ImageArray<'_>) -> Self {
        match array {
            ImageArray::U8(a) => OutBuffer::U8(a.as_array().iter().copied().collect()),
            ImageArray::U16(a) => OutBuffer::U16(a.as_array().iter().copied().collect()),
            ImageArray::F32(a) => OutBuffer::F32(a.as_array().iter().copied().collect()),
            ImageArray::F64(a) => OutBuffer::F64(a.as_array().iter().copied().collect()),
        }
    }

    pub fn samples_mut(&mut self) -> SamplesMut<'_> {
        match self {
            OutBuffer::U8(v) => SamplesMut::U8(v),
            OutBuffer::U16(v) => SamplesMut::U16(v),
            OutBuffer::F32(v) => SamplesMut::F32(v),
            OutBuffer::F64(v) => SamplesMut::F64(v),
        }
    }

    /// The buffer as an array of `shape`.
    pub fn into_array<'py>(self, py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
        fn make<'py, T: Element>(py: Python<'py>, v: Vec<T>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
            let a = numpy::ndarray::ArrayD::from_shape_vec(IxDyn(shape), v).map_err(|e| {
                pyo3::exceptions::PyRuntimeError::new_err(format!("texmap: output shape: {e}"))
            })?;
            Ok(PyArrayDyn::from_owned_array(py, a).into_any())
        }
        match self {
            OutBuffer::U8(v) => make(py, v, shape),
            OutBuffer::U16(v) => make(py, v, shape),
            OutBuffer::F32(v) => make(py, v, shape),
            OutBuffer::F64(v) => make(py, v, shape),
        }
    }
}

/// The shape of an output image like `shape` but `height × width`, with `ndim` dimensions.
pub fn image_shape(height: u32, width: u32, channels: u8, ndim: usize) -> Vec<usize> {
    let mut s = vec![height as usize, width as usize];
    if ndim == 3 {
        s.push(usize::from(channels));
    }
    s
}

/// A float64 matrix of shape `rows × cols` from any array-like.
pub fn matrix<const R: usize, const C: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[[f64; C]; R]> {
    let a: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!("{name}: expected a {R}×{C} array of numbers, got {}", type_name(obj)))
    })?;
    let view = a.as_array();
    if view.shape() != [R, C] {
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape ({R}, {C}), got {:?}",
            view.shape()
        )));
    }
    let mut m = [[0.0; C]; R];
    for ((i, j), v) in (0..R).flat_map(|i| (0..C).map(move |j| (i, j))).zip(view.iter()) {
        m[i][j] = *v;
    }
    Ok(m)
}

/// An `N × K` (or `N × K × L`, flattened per row) float32 array from any array-like.
pub fn rows_f32(obj: &Bound<'_, PyAny>, name: &str, tail: &[usize]) -> PyResult<Vec<f32>> {
    let a: PyArrayLikeDyn<'_, f32, AllowTypeChange> = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!("{name}: expected an array of numbers, got {}", type_name(obj)))
    })?;
    let view = a.as_array();
    if view.ndim() != 1 + tail.len() || view.shape()[1..] != *tail {
        let want: Vec<String> = tail.iter().map(|k| k.to_string()).collect();
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape (N, {}), got {:?}",
            want.join(", "),
            view.shape()
        )));
    }
    Ok(view.iter().copied().collect())
}

/// A float32 map of `remap`: `H × W` (or `H × W × 2` when `pair`), C-contiguous or copied.
pub fn map_array<'py>(obj: &Bound<'py, PyAny>, name: &str, pair: bool) -> PyResult<(Vec<f32>, usize, usize)> {
    let array = obj.cast::<PyUntypedArray>().map_err(|_| {
        PyTypeError::new_err(format!("{name}: expected a float32 numpy.ndarray, got {}", type_name(obj)))
    })?;
    let dt = array.dtype();
    if !dt.is_equiv_to(&dtype::<f32>(obj.py())) {
        return Err(PyTypeError::new_err(format!("{name}: dtype {dt} is not supported; maps are float32")));
    }
    let dims = array.shape().to_vec();
    let ok = match (pair, dims.as_slice()) {
        (false, [h, w]) => *h > 0 && *w > 0,
        (true, [h, w, 2]) => *h > 0 && *w > 0,
        _ => false,
    };
    if !ok {
        let want = if pair { "(H, W, 2)" } else { "(H, W)" };
        return Err(PyValueError::new_err(format!(
            "{name}: expected a non-empty {want} map, got shape {dims:?}"
        )));
    }
    let a: PyReadonlyArrayDyn<'py, f32> = obj.extract()?;
    Ok((contiguous(&a).into_owned(), dims[0], dims[1]))
}

/// The border value: a number, or a sequence of at most 4 (OpenCV's `Scalar`: missing entries 0).
pub fn border_value(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 4]> {
    if let Ok(v) = obj.extract::<f64>() {
        return Ok([v, 0.0, 0.0, 0.0]);
    }
    let values: Vec<f64> = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name}: expected a number or a sequence of up to 4 numbers, got {}",
            type_name(obj)
        ))
    })?;
    if values.is_empty() || values.len() > 4 {
        return Err(PyValueError::new_err(format!("{name}: expected 1 to 4 numbers, got {}", values.len())));
    }
    let mut out = [0.0; 4];
    out[..values.len()].copy_from_slice(&values);
    Ok(out)
}

/// `(width, height)` as positive sizes.
pub fn dsize(obj: &Bound<'_, PyAny>) -> PyResult<(u32, u32)> {
    let (w, h): (i64, i64) = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!("dsize: expected (width, height), got {}", type_name(obj)))
    })?;
    let side = |v: i64| u32::try_from(v).ok().filter(|&v| v > 0);
    match (side(w), side(h)) {
        (Some(w), Some(h)) => {
            // The core's size limits, before any output is allocated.
            texmap::texture::check_size("dsize", w, h).map_err(crate::error)?;
            Ok((w, h))
        }
        _ => Err(PyValueError::new_err(format!("dsize: ({w}, {h}) must be positive (width, height)"))),
    }
}

pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "an object".to_string())
}
