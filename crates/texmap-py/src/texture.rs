//! `Texture`: a texture with its filters built once per name and kept, sampled in batches.

use std::collections::hash_map::Entry;
use std::collections::HashMap;
use std::sync::Mutex;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use texmap::cv::{self, Array, Colorspace, SampleType};
use texmap::filter::{AnyFilter, FilterKind};
use texmap::{CountingProbe, Probe, Rgba, WrapMode};

use crate::convert::{self, image_array, OutBuffer};
use crate::{detached, error};

/// Filters built for one texture, by name.
type Filters<'t> = HashMap<FilterKind, AnyFilter<'t>>;

self_cell::self_cell!(
    /// A core texture and the filters built on it (which may borrow it).
    struct Built {
        owner: texmap::Texture,
        #[covariant]
        dependent: Filters,
    }
);

/// What the lock guards: the filters and the work counted since creation or the last reset.
struct State {
    built: Built,
    stats: CountingProbe,
}

/// Texture(array, *, wrap="repeat", colorspace="auto", filter="ewa-mip")
/// --
///
/// A texture for direct filtered lookups with any texmap filter.
///
/// `array` as for the warps (uint8/uint16/float32/float64, H×W or H×W×C, C = 1..4);
/// `wrap` is `repeat`, `clamp`, `mirror` or `border` (transparent black), or `S,T` per axis;
/// `filter` is the default of `sample`. Each filter's prefiltered structure (pyramid, table)
/// is built on its first use and kept.
///
/// `sample(uv, jacobian, *, filter=None)` takes `uv` (N×2) in level-0 texel coordinates with
/// texel centres at +0.5 (texel (i, j) covers [i, i+1) × [j, j+1); not OpenCV's integer
/// centres) and `jacobian` (N×2×2), `[[du_dx, du_dy], [dv_dx, dv_dy]]`: full derivatives of the
/// texture coordinates per screen pixel (the identity for a 1:1 view). It returns the filtered
/// values in the array's dtype and coding, shape (N, C) (or (N,) for a 2-D array); non-finite
/// lookups return the border value. `stats()` gives the texel reads, multiplies and lookups
/// counted since creation or `reset_stats()`.
#[pyclass(frozen, module = "texmap._texmap")]
pub struct Texture {
    state: Mutex<State>,
    sample_type: SampleType,
    colorspace: Colorspace,
    channels: u8,
    ndim: usize,
    filter: FilterKind,
    width: u32,
    height: u32,
}

impl Texture {
    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        // A panic while locked was turned into RuntimeError; the data stays usable.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl Texture {
    #[new]
    #[pyo3(signature = (array, *, wrap="repeat", colorspace="auto", filter="ewa-mip"))]
    fn new(
        py: Python<'_>,
        array: &Bound<'_, PyAny>,
        wrap: &str,
        colorspace: &str,
        filter: &str,
    ) -> PyResult<Self> {
        let (image, shape, ndim) = image_array(array, "array")?;
        let colorspace: Colorspace = colorspace.parse().map_err(error)?;
        let wrap: WrapMode = wrap.parse().map_err(error)?;
        let filter: FilterKind = filter.trim().parse().map_err(error)?;
        let samples = image.contiguous();
        let array = Array::new("array", samples.samples(), shape).map_err(error)?;
        let texture = detached(py, || Ok(texmap::Texture::new(array.decode(colorspace)?, wrap)))?;
        Ok(Self {
            state: Mutex::new(State {
                built: Built::new(texture, |_| HashMap::new()),
                stats: CountingProbe::new(),
            }),
            sample_type: image.sample_type(),
            colorspace,
            channels: shape.channels,
            ndim,
            filter,
            width: shape.width,
            height: shape.height,
        })
    }

    /// Filtered lookups at `uv` (N×2, texel coordinates, centres at +0.5) with Jacobians
    /// `jacobian` (N×2×2, `[[du_dx, du_dy], [dv_dx, dv_dy]]`, texels per pixel).
    #[pyo3(signature = (uv, jacobian, *, filter=None))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        uv: &Bound<'py, PyAny>,
        jacobian: &Bound<'py, PyAny>,
        filter: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let uv = convert::rows_f32(uv, "uv", &[2])?;
        let jac = convert::rows_f32(jacobian, "jacobian", &[2, 2])?;
        let kind = match filter {
            Some(name) => name.trim().parse().map_err(error)?,
            None => self.filter,
        };
        let n = uv.len() / 2;
        let uv: Vec<[f32; 2]> = uv.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        let jac: Vec<[[f32; 2]; 2]> = jac.chunks_exact(4).map(|c| [[c[0], c[1]], [c[2], c[3]]]).collect();
        let mut out = OutBuffer::zeros(self.sample_type, n * usize::from(self.channels));
        let samples = out.samples_mut();
        detached(py, || {
            let mut state = self.lock();
            let State { built, stats } = &mut *state;
            let mut texels = vec![Rgba::ZERO; n];
            let probe = built.with_dependent_mut(|texture, filters| {
                let f = match filters.entry(kind) {
                    Entry::Occupied(e) => e.into_mut(),
                    Entry::Vacant(e) => e.insert(kind.build(texture)?),
                };
                cv::sample_batch(f, texture.wrap().border, &uv, &jac, &mut texels)
            })?;
            stats.merge(&probe);
            cv::encode(&texels, self.channels, self.colorspace, None, samples)
        })?;
        let shape = if self.ndim == 3 { vec![n, usize::from(self.channels)] } else { vec![n] };
        out.into_array(py, &shape)
    }

    /// Texel reads, multiplies and lookups counted since creation or the last reset.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.lock().stats;
        let d = PyDict::new(py);
        d.set_item("texel_reads", s.texel_reads)?;
        d.set_item("multiplies", s.multiplies)?;
        d.set_item("lookups", s.lookups)?;
        d.set_item("max_texel_reads", s.max_texel_reads)?;
        d.set_item("max_multiplies", s.max_multiplies)?;
        Ok(d)
    }

    /// Set the counts of `stats()` to zero.
    fn reset_stats(&self) {
        self.lock().stats = CountingProbe::new();
    }

    /// Width in texels.
    #[getter]
    fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    #[getter]
    fn height(&self) -> u32 {
        self.height
    }

    /// Channels per texel (1 for a 2-D array).
    #[getter]
    fn channels(&self) -> u8 {
        self.channels
    }

    /// The filters built so far (each once, then reused).
    #[getter]
    fn built_filters(&self) -> Vec<&'static str> {
        let state = self.lock();
        let mut names: Vec<&'static str> = state.built.borrow_dependent().keys().map(|k| k.name()).collect();
        names.sort_unstable();
        names
    }

    fn __repr__(&self) -> String {
        format!(
            "Texture({}x{}, {} channel(s), {}, filter={:?})",
            self.width,
            self.height,
            self.channels,
            self.sample_type.name(),
            self.filter.name()
        )
    }
}
