//! The elliptical weighted average (Greene & Heckbert 1986; survey, "Direct Convolution" and
//! "EWA on pyramid"; ALGORITHMS.md §2.2, §3): [`Ewa`] on the base level, the survey's
//! unbounded reference, and [`EwaMip`] on the pyramid, texmap's default.
//!
//! Both map a circular pixel (radius 1, footprint model (ii) of ALGORITHMS.md §0) to the
//! ellipse `M = J Jᵀ`, add Heckbert's `+1` reconstruction term at the level they read, and sum
//! the texels under it line by line (rows, or columns for ellipses taller than wide; each line
//! over its exact span, or, for polynomial weights, over the widest chord's width), weighted by
//! the kernel's radial profile as a function of the quadratic form `Q` (no square root per
//! texel): a polynomial in `Q` where one fits (the Gaussians, the box,
//! Lanczos), otherwise [`crate::kernel::KernelTable`]'s table in `Q`. Kernels with negative
//! lobes get a wider ellipse and a guarded normalisation, which bound their overshoot
//! (`weights.rs`, `Lobes`).
//!
//! Files: `sum.rs` (one level's weighted sum), `parallelogram.rs` (its walk for polynomial
//! weights, with the AVX2 loop), `block.rs` (the AVX2 sum of a narrow ellipse over its bounding
//! box's columns, on [`EwaMip`]'s fast path), `avx512.rs` (both in 512-bit lanes where the CPU
//! has AVX-512F), `line.rs` (how a line is read and summed), `weights.rs` (the
//! weight function), `pyramid.rs` ([`EwaMip`] and the level choice shared with `stochastic`).

#[cfg(target_arch = "x86_64")]
mod avx512;
#[cfg(target_arch = "x86_64")]
mod block;
mod line;
mod parallelogram;
mod pyramid;
mod sum;
mod weights;

#[cfg(target_arch = "x86_64")]
pub(crate) use parallelogram::avx2_available;

pub(crate) use self::pyramid::{check_max_anisotropy, EwaLevels, LevelPair, Plan, Role};
pub use self::pyramid::{EwaMip, EwaMipOptions};
pub(crate) use self::sum::{texel_at, texel_index};

/// `f` once for each SIMD width the walks can take on this CPU, named: AVX-512 where it has
/// it, then AVX2 (AVX-512 turned off on this thread); elsewhere once.
#[cfg(test)]
pub(crate) fn each_isa(mut f: impl FnMut(&str)) {
    #[cfg(target_arch = "x86_64")]
    {
        if avx512::available() {
            f("AVX-512");
        }
        avx512::without(|| f("AVX2"));
    }
    #[cfg(not(target_arch = "x86_64"))]
    f("portable");
}

/// A seeded stream of numbers in `[0, 1)` for the tests of these files: a 64-bit LCG's high
/// 24 bits (exact in f32 too).
#[cfg(test)]
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (state >> 40) as f64 / (1u64 << 24) as f64
    }
}

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::filter::ellipse::Ellipse;
use crate::filter::{budget_level, Filter, Pixel, DEFAULT_MAX_TEXELS};
use crate::kernel::Kernel;
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{no_progress, Progress, Pyramid, PyramidOptions};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture, MAX_TEXELS};

use self::sum::{filtered, texel_bound};
use self::weights::Weights;

/// Options of [`Ewa`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EwaOptions {
    /// The radial weight over the ellipse, its support mapped onto the ellipse; the Gaussian
    /// `exp(−2 r²)` by default (rim weight `e^−2`).
    pub kernel: Kernel,
    /// The most texels one lookup may read ([`DEFAULT_MAX_TEXELS`] = 65 536 by default, at
    /// least [`Ewa::MIN_TEXELS`]). A footprint whose ellipse would read more at level 0 is
    /// evaluated, the same way, on the finest pyramid level where it fits. `None`: no budget
    /// (exact level-0 EWA at any cost) up to the safety limit [`Ewa::SAFETY_TEXELS`].
    pub max_texels: Option<u32>,
    /// How the pyramid of the budget is built.
    pub pyramid: PyramidOptions,
}

impl Default for EwaOptions {
    fn default() -> Self {
        Self {
            kernel: Kernel::default(),
            max_texels: Some(DEFAULT_MAX_TEXELS),
            pyramid: PyramidOptions::default(),
        }
    }
}

impl EwaOptions {
    /// Check every option.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `kernel` or `max_texels`.
    pub fn validate(&self) -> Result<()> {
        self.kernel.validate()?;
        if let Some(m) = self.max_texels {
            if m < Ewa::MIN_TEXELS {
                return Err(Error::invalid(
                    "max_texels",
                    format!(
                        "{m} is below {}, the smallest ellipse's cost; use None for no budget",
                        Ewa::MIN_TEXELS
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Greene & Heckbert's elliptical weighted average on the base texture: the survey's
/// high-quality direct convolution, whose cost grows with the ellipse's area.
///
/// Conventions: `(u, v)` in level-0 texels with texel centres at `+½`; full pixel-to-pixel
/// derivatives; the pixel is a disc of radius 1, its image the ellipse `M = J Jᵀ`. Each lookup
/// adds the identity to `M` (Heckbert's `+1`: a one-texel Gaussian reconstruction, so magnified
/// and edge-on footprints still cover texel centres), then sums the texels of each row's exact
/// span of the ellipse `Q(d) = dᵀ M⁻¹ d < 1` around the centre (texel-centre coordinates
/// `u − ½, v − ½`; rows, or columns when the ellipse is taller than wide), weighted by
/// [`EwaOptions::kernel`] at `Q` (its support mapped onto the ellipse; within 2e-6 of the
/// default Gaussian, 2e-5 for table kernels), and divides by the weight sum (f64 totals of
/// f32 segment sums). Every wrap mode; periodic axes are reduced by whole periods first.
///
/// Kernels with negative lobes (Catmull-Rom, Mitchell, Lanczos with `a > 1`) add `s² I`
/// instead of `I`, `s = R/r₀` the kernel's radius over its first zero (2 for Catmull-Rom, 3 for
/// Lanczos 3), so the positive core spans at least a texel and the weights cannot cancel
/// between texel centres; a sum whose weights still cancel below `τ = ρ/2` of their magnitude
/// (`ρ = ∬k/∬|k|`) is replaced by the default Gaussian's sum over the same ellipse. Outputs are
/// then within [`Ewa::overshoot_bound`] of the texels' range (derivation on the weights,
/// `filter/ewa/weights.rs`), at about `s²` times the reads, twice that at most with the
/// fallback, which the budget counts.
///
/// Cost: about `π a' b'` texel reads and as many multiplies (`a' = √(a²+1)`, `b' = √(b²+1)`
/// the semi-axes after the `+1`): unbounded as the footprint grows (toward a horizon), which is
/// why [`EwaOptions::max_texels`] exists. A lookup whose read bound `π a' b' + 2hu + 2hv + 1`
/// exceeds it is evaluated on the finest pyramid level `l` where the bound fits (the ellipse
/// scaled to the level by [`Pyramid::scale`] before the `+1`), so no lookup reads more than
/// `max_texels` (a signed kernel's bound counts both passes); when even the coarsest level does
/// not fit, the coarsest texel under the centre is returned. A non-finite centre gives the border colour, a non-finite Jacobian the coarsest
/// texel.
#[derive(Clone, Debug)]
pub struct Ewa {
    /// The pyramid and its level scales (the anisotropy clamp there is unused: `ewa` has none).
    levels: EwaLevels,
    weights: Weights,
    max_texels: f64,
    /// Walks a lookup may take: 1, or 2 for kernels with negative lobes (the fallback).
    passes: f64,
    options: EwaOptions,
}

impl Ewa {
    /// The most texels one lookup reads even with `max_texels: None`: 2^28, the largest
    /// texture texmap accepts, so a lookup always ends.
    pub const SAFETY_TEXELS: u32 = MAX_TEXELS as u32;

    /// The smallest accepted [`EwaOptions::max_texels`]: a zero footprint's ellipse (the `+1`
    /// alone, a unit disc) already has a read bound of 9 texels.
    pub const MIN_TEXELS: u32 = 16;

    /// Build the filter (and the pyramid of its budget) for `texture`.
    ///
    /// # Errors
    /// Invalid options ([`EwaOptions::validate`]; `max_texels` below the smallest ellipse's
    /// cost for a kernel with negative lobes, e.g. 44 for Catmull-Rom); whatever
    /// [`Pyramid::build`] reports.
    pub fn new(texture: &Texture, options: &EwaOptions) -> Result<Self> {
        Self::with_progress(texture, options, no_progress())
    }

    /// [`Ewa::new`], reporting the pyramid build's progress.
    ///
    /// # Errors
    /// As [`Ewa::new`].
    pub fn with_progress(texture: &Texture, options: &EwaOptions, progress: Progress) -> Result<Self> {
        options.validate()?;
        let pyramid = Pyramid::build(texture, &options.pyramid, progress)?;
        Self::from_pyramid(Arc::new(pyramid), options)
    }

    /// The filter over an existing (possibly shared) pyramid, whose level 0 is the texture;
    /// `options.pyramid` is not used.
    ///
    /// # Errors
    /// As [`Ewa::new`], but for the pyramid's.
    pub fn from_pyramid(pyramid: Arc<Pyramid>, options: &EwaOptions) -> Result<Self> {
        options.validate()?;
        let max_texels = f64::from(options.max_texels.unwrap_or(Ewa::SAFETY_TEXELS).min(Ewa::SAFETY_TEXELS));
        let weights = Weights::new(options.kernel);
        let passes = if weights.lobes().is_some() { 2.0 } else { 1.0 };
        // The smallest ellipse, a zero footprint's `s² I`, must fit the budget.
        let smallest =
            passes * texel_bound(&weights.reconstructed(&Ellipse { m00: 0.0, m01: 0.0, m11: 0.0 }));
        if smallest > max_texels {
            return Err(Error::invalid(
                "max_texels",
                format!(
                    "{max_texels} is below {}, the smallest ellipse's cost with kernel {} (its negative \
                     lobes widen the ellipse to {:.2} texels and may take a second pass)",
                    smallest.ceil(),
                    options.kernel,
                    weights.support()
                ),
            ));
        }
        Ok(Self {
            levels: EwaLevels::new(pyramid, 1.0).with_wide_rows(),
            weights,
            max_texels,
            passes,
            options: *options,
        })
    }

    /// The bound `K` on the overshoot: every output channel lies within `[lo − K(hi − lo),
    /// hi + K(hi − lo)]` for texels (and border colour) read in `[lo, hi]`, up to f32 rounding.
    ///
    /// 0 for non-negative kernels (a convex combination); `1/ρ − ½` for a kernel with negative
    /// lobes, `ρ = ∬k/∬|k|` (1.5 for Catmull-Rom, 0.83 for Mitchell's ⅓/⅓, 1.55 for Lanczos 2,
    /// 3.0 for Lanczos 3). The derivation and the widened support that keeps sums away from
    /// it are in the type's documentation.
    pub fn overshoot_bound(&self) -> f64 {
        self.weights.overshoot()
    }

    /// The options the filter was built with.
    pub fn options(&self) -> &EwaOptions {
        &self.options
    }

    /// The pyramid of the budget (level 0 is the texture).
    pub fn pyramid(&self) -> &Arc<Pyramid> {
        self.levels.pyramid()
    }

    /// Bytes of the structure read: the pyramid (4/3 of the texture), which the budget needs, and
    /// the small levels' widened rows.
    pub fn structure_bytes(&self) -> usize {
        self.levels.pyramid().memory_bytes() + self.levels.wide_bytes()
    }

    /// The ellipse of level-0 ellipse `e` on level `l`, with the reconstruction term.
    #[inline(always)]
    fn on_level(&self, e: &Ellipse, l: usize) -> Ellipse {
        let (su, sv) = self.levels.scale(l);
        self.weights.reconstructed(&e.scaled(su, sv))
    }

    /// The finest level whose read bound fits the budget, if any.
    #[cold]
    #[inline(never)]
    fn budget(&self, e: &Ellipse) -> Option<usize> {
        let top = self.levels.top();
        let fits = |l: usize| self.passes * texel_bound(&self.on_level(e, l)) <= self.max_texels;
        // A first guess from the area (which quarters per level), then the exact bounds.
        let area = std::f64::consts::PI * e.det().sqrt();
        let mut l = budget_level(area, Some(self.max_texels as u32), top);
        while l > 0 && fits(l - 1) {
            l -= 1;
        }
        while l <= top && !fits(l) {
            l += 1;
        }
        (l <= top).then_some(l)
    }
}

impl Filter for Ewa {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        fp: &Footprint,
        _pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        let Some((u, v)) = self.levels.centre(fp) else { return self.levels.border() };
        let e = Ellipse::from_footprint(fp);
        if !e.is_finite() {
            return self.levels.coarsest(u, v, probe);
        }
        // Level 0 unless the budget says otherwise.
        let mut m = self.weights.reconstructed(&e);
        let mut l = 0;
        let fits = self.passes * texel_bound(&m) <= self.max_texels;
        if !fits {
            let Some(level) = self.budget(&e) else { return self.levels.coarsest(u, v, probe) };
            l = level;
            m = self.on_level(&e, l);
        }
        let (u, v) = self.levels.to_level(l, u, v);
        let (uc, vc) = (u - 0.5, v - 0.5);
        let texture = self.levels.level(l);
        filtered(texture, &self.weights, &m, uc, vc, 0.0, self.levels.wide(l), probe)
    }
}
