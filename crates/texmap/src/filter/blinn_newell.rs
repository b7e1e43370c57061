//! Blinn & Newell's pyramid filter on the tangent parallelogram (Blinn & Newell 1976; survey,
//! "Direct Convolution"; ALGORITHMS.md §7).

use std::sync::Arc;

use glam::{DVec2, Vec4};

use super::direct::{check_max_texels, jacobian, mul, parallelogram, quad_count, scan_quad};
use super::direct::{scale_rows, widen, Accumulator, Levels};
use crate::error::Result;
use crate::filter::{Filter, Pixel, DEFAULT_MAX_TEXELS};
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{Progress, Pyramid, PyramidOptions};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// Options of [`BlinnNewell`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlinnNewellOptions {
    /// The most texels one lookup touches (the bounding box of its parallelogram at level 0)
    /// before it moves to the finest pyramid level where it fits; [`DEFAULT_MAX_TEXELS`] by
    /// default, at least 16 (the parallelogram of a magnified lookup has a bounding box of 9 to
    /// 14.7 texels, so a smaller budget would send every lookup to the coarsest level). `None`:
    /// no budget, up to a hard limit of 2^30 texels.
    pub max_texels: Option<u32>,
}

impl Default for BlinnNewellOptions {
    fn default() -> Self {
        Self { max_texels: Some(DEFAULT_MAX_TEXELS) }
    }
}

/// Blinn & Newell's filter: the square pyramid 2 pixels wide in screen space (the separable
/// tent `(1 − |sx|)(1 − |sy|)` for `|sx|, |sy| < 1` pixel, [`crate::kernel::Kernel::Triangle`]
/// in each axis), distorted onto the texture parallelogram of the tangent map (Blinn & Newell
/// 1976: "overlapping square pyramids", survey).
///
/// Per lookup: the parallelogram `c + J·[−1, 1]²` (the footprint's Jacobian `J`, full
/// pixel-to-pixel derivatives) is scan-converted; each texel centre inside it is taken back to
/// screen through `J⁻¹` (the tangent map's affine inverse), weighted by the tent there, and the
/// weighted sum is divided by the sum of the weights. Neighbouring pixels' pyramids overlap so
/// that their weights add to one over the screen.
///
/// Reconstruction: where the parallelogram is narrower than a texel along an axis
/// (magnification, or an edge-on footprint with `det J ≈ 0`) its texel centres would sample
/// the tent too sparsely or miss it, so `J` is replaced by `U max(Σ, 1) Vᵀ` (its singular values
/// floored at one texel per pixel, orientation kept). For a magnification without rotation this
/// is exactly bilinear interpolation (the tent one texel wide on the texel grid); at a 1:1 map
/// it returns the texel itself at texel centres. The floor is continuous in `J` and changes
/// nothing once both singular values are at least 1.
///
/// Conventions: level-0 texel coordinates with centres at `+0.5`, every wrap mode through
/// [`Texture::fetch_row`]; sums in f32 over pieces of at most 64 texels of a row, f64 beyond.
/// Cost: one read and one multiply per texel centre inside the parallelogram, about `4|det J|`
/// (4 at 1:1 and when magnifying). Bounded by [`BlinnNewellOptions::max_texels`]: over it, the
/// method runs on the finest pyramid level where the parallelogram's bounding box fits
/// (box-prefiltered texels); a footprint too large even for the coarsest level (or not finite)
/// gets a bilinear lookup on the coarsest level.
#[derive(Clone, Debug)]
pub struct BlinnNewell {
    levels: Levels,
    options: BlinnNewellOptions,
}

impl BlinnNewell {
    /// Build the pyramid of `texture` and the filter over it.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] naming `max_texels` for a budget below 16 texels;
    /// whatever [`Pyramid::build`] reports.
    pub fn with_progress(
        texture: &Texture,
        options: &BlinnNewellOptions,
        progress: Progress,
    ) -> Result<Self> {
        check_max_texels(options.max_texels)?;
        let pyramid = Pyramid::build(texture, &PyramidOptions::default(), progress)?;
        Self::from_pyramid(Arc::new(pyramid), options)
    }

    /// The filter over an existing (possibly shared) pyramid.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] naming `max_texels` for a budget below 16 texels.
    pub fn from_pyramid(pyramid: Arc<Pyramid>, options: &BlinnNewellOptions) -> Result<Self> {
        check_max_texels(options.max_texels)?;
        Ok(Self { levels: Levels::new(pyramid, options.max_texels), options: *options })
    }

    /// The options.
    pub fn options(&self) -> &BlinnNewellOptions {
        &self.options
    }

    /// The pyramid read.
    pub fn pyramid(&self) -> &Arc<Pyramid> {
        self.levels.pyramid()
    }

    /// Bytes of the data read: the whole pyramid (level 0 included).
    pub fn structure_bytes(&self) -> usize {
        self.levels.pyramid().memory_bytes()
    }
}

impl Filter for BlinnNewell {
    fn sample<M: Mapping + ?Sized, P: Probe>(&self, fp: &Footprint, _: &Pixel<'_, M>, probe: &mut P) -> Rgba {
        let levels = &self.levels;
        let c = DVec2::new(f64::from(fp.u), f64::from(fp.v));
        if !fp.is_finite() {
            return levels.coarsest(c, probe);
        }
        let c = c - levels.period_shift(c);
        let j0 = jacobian(fp);
        // The (floored) tangent map, its inverse and the parallelogram at level l.
        let frame = |l: usize| {
            let s = levels.scale(l);
            let (j, inverse, _) = widen(&scale_rows(&j0, s), 1.0);
            let centre = c * s;
            (centre, parallelogram(centre, &j, 1.0), inverse)
        };
        let Some(l) = levels.choose_level(|l| quad_count(&frame(l).1, 1.0)) else {
            return levels.coarsest(c, probe);
        };
        let (centre, quad, a) = frame(l);
        let level = levels.level(l);
        // Screen offset per texel step along a row, added in f32 within a piece of at most
        // RUN_PIECE texels; each piece's first offset is computed afresh in f64, so the f32
        // steps drift by at most RUN_PIECE roundings (a run of 10^8 texels, whose steps are
        // below f32's resolution at ±1, still gets its weights).
        let step = (a[0][0] as f32, a[1][0] as f32);
        let mut acc = Accumulator::default();
        scan_quad(&quad, |j, i0, i1| {
            acc.add_run(i0, i1, |first, last| {
                let s0 = mul(&a, DVec2::new(f64::from(first) + 0.5, f64::from(j) + 0.5) - centre);
                let (mut sx, mut sy) = (s0.x as f32, s0.y as f32);
                let (mut sum, mut weight) = (Vec4::ZERO, 0.0f32);
                level.fetch_row(first, last, j, probe, |t| {
                    let w = (1.0 - sx.abs()).max(0.0) * (1.0 - sy.abs()).max(0.0);
                    sum += t * w;
                    weight += w;
                    sx += step.0;
                    sy += step.1;
                });
                (sum, weight, weight)
            });
            probe.multiplies((i1 - i0 + 1) as u32);
        });
        acc.mean().unwrap_or_else(|| levels.bilinear(l, c, probe))
    }
}
