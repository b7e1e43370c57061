//! Filters: access functions that turn a [`Footprint`] into a filtered colour (survey,
//! "Filtering").
//!
//! A filter is built once for a texture ([`FilterKind::build`]), which is where any
//! prefiltered structure is made; [`Filter::sample`] is then the hot path: total, allocation
//! free, reading texels only through [`crate::Texture::fetch`] so that the [`Probe`] sees all
//! work. The choice of filter at run time is data: a [`FilterKind`] whose lowercase names
//! round-trip through [`FromStr`]/[`Display`](std::fmt::Display). New filters register
//! themselves in [`REGISTRY`] and in [`AnyFilter`]; the scanner and the CLI need no change.

mod bilinear;
mod blinn_newell;
mod catmull;
mod direct;
pub(crate) mod ellipse;
mod ewa;
mod feibush;
mod feline;
mod gangnet;
mod glassner;
mod mip;
mod options;
mod point;
pub(crate) mod random;
mod repeated;
mod ripmap;
mod sat;
mod stochastic;
mod supersample;

pub(crate) use self::supersample::Level0;

pub use self::bilinear::Bilinear;
pub use self::blinn_newell::{BlinnNewell, BlinnNewellOptions};
pub use self::catmull::{Catmull, CatmullOptions};
pub use self::ewa::{Ewa, EwaMip, EwaMipOptions, EwaOptions};
pub use self::feibush::{Feibush, FeibushOptions};
pub use self::feline::{Feline, FelineOptions, ProbeLayout};
pub use self::gangnet::{Gangnet, GangnetOptions};
pub use self::glassner::{Glassner, GlassnerOptions};
pub use self::mip::{LevelMeasure, MipBilinear, MipPoint, NearestLevelOptions, Trilinear, TrilinearOptions};
pub use self::point::Point;
pub use self::repeated::{Repeated, RepeatedOptions, WidthRule};
pub use self::ripmap::{RipExtent, RipMapFilter, RipMapFilterOptions};
pub use self::sat::{Sat, SatBilinear, SatBilinearOptions, SatOptions};
pub use self::stochastic::{Stochastic, StochasticOptions};
pub use self::supersample::{SamplePattern, Supersample, SupersampleOptions};

use std::fmt;
use std::str::FromStr;

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{no_progress, Progress, RepeatedIntegral, SummedAreaTable, SummedSquaresTable};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// The screen pixel a lookup is for, with the mapping that produced its footprint.
///
/// Filters that integrate the exact pre-image (supersampling, Catmull, Feibush) map points
/// through `mapping`; stochastic filters seed their generator from `(x, y)` so results are
/// the same for any thread count.
#[derive(Clone, Copy, Debug)]
pub struct Pixel<'a, M: ?Sized> {
    /// Column of the destination pixel (its centre is at `x + 0.5`).
    pub x: u32,
    /// Row of the destination pixel (its centre is at `y + 0.5`).
    pub y: u32,
    /// The screen → texture mapping.
    pub mapping: &'a M,
}

/// A texture filter: one filtered lookup per call.
pub trait Filter: Sync {
    /// The filtered, premultiplied linear colour over `footprint`, the pre-image of `pixel`.
    ///
    /// Total: any finite footprint gives a finite colour; never allocates or panics.
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        footprint: &Footprint,
        pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba;

    /// Two lookups, `a` then `b`, each followed by `probe.end_lookup()`: the values and
    /// counts of [`Filter::sample`] on each, which is what this does unless a filter overrides
    /// it. [`EwaMip`] interleaves the two (both set-ups, then both walks), so that the CPU
    /// overlaps their chains of dependent operations. The screen-order scan asks for pixels in
    /// pairs.
    #[inline]
    fn sample_pair<M: Mapping + ?Sized, P: Probe>(
        &self,
        a: (&Footprint, &Pixel<'_, M>),
        b: (&Footprint, &Pixel<'_, M>),
        probe: &mut P,
    ) -> (Rgba, Rgba) {
        sample_each(self, a, b, probe)
    }
}

/// [`Filter::sample_pair`] as two [`Filter::sample`]s, each followed by `probe.end_lookup()`.
#[inline(always)]
pub(crate) fn sample_each<F: Filter + ?Sized, M: Mapping + ?Sized, P: Probe>(
    filter: &F,
    a: (&Footprint, &Pixel<'_, M>),
    b: (&Footprint, &Pixel<'_, M>),
    probe: &mut P,
) -> (Rgba, Rgba) {
    let va = filter.sample(a.0, a.1, probe);
    probe.end_lookup();
    let vb = filter.sample(b.0, b.1, probe);
    probe.end_lookup();
    (va, vb)
}

/// Every filter texmap knows, chosen at run time by its lowercase name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum FilterKind {
    /// Nearest texel.
    Point,
    /// Bilinear interpolation of the four nearest texels.
    Bilinear,
    /// Point-sampled pyramid (Dungan et al.).
    MipPoint,
    /// Bilinear in the nearest pyramid level.
    MipBilinear,
    /// Williams' trilinear pyramid.
    Trilinear,
    /// The 4-D pyramid of `2^a × 2^b` levels.
    Ripmap,
    /// Crow's summed-area table, corners rounded to table entries.
    Sat,
    /// The summed-area table interpolated at real-valued corners.
    SatBilinear,
    /// Repeated integration of order `n` (`repeated-n`): an order-`n` B-spline over the
    /// footprint's rectangle. `n` is in `1..=`[`RepeatedIntegral::MAX_ORDER`].
    Repeated(u8),
    /// Glassner's variance-adaptive refinement of the summed-area rectangle.
    Glassner,
    /// N×N samples per pixel mapped exactly, bilinear at the base level (uniform, jittered or
    /// adaptive).
    Supersample,
    /// Catmull's unweighted average over the pixel's quadrilateral pre-image.
    Catmull,
    /// Blinn & Newell's 2-pixel pyramid filter on the tangent parallelogram.
    BlinnNewell,
    /// Feibush, Levoy & Cook: texels mapped back to screen, weighted by a screen-space kernel.
    Feibush,
    /// Gangnet, Perny & Coueignoux: screen-aligned supersampling with truncated-sinc weights.
    Gangnet,
    /// Greene & Heckbert's elliptical weighted average on the base level (unbounded cost
    /// unless budgeted).
    Ewa,
    /// EWA on the pyramid with an anisotropy clamp: texmap's default.
    EwaMip,
    /// Feline: trilinear probes along the ellipse's major axis (McCormack et al. 1999).
    Feline,
    /// Stochastic filtering: a few texels drawn from the EWA footprint's Gaussian.
    Stochastic,
}

impl Default for FilterKind {
    /// [`FilterKind::EwaMip`].
    fn default() -> Self {
        FilterKind::EwaMip
    }
}

/// The filters shown by default (`texmap filters`, `texmap compare`), in the survey's order.
/// Every [`FilterKind`] parses; `repeated-n` for any supported order, beyond the two listed.
pub const REGISTRY: &[FilterKind] = &[
    FilterKind::Point,
    FilterKind::Bilinear,
    FilterKind::MipPoint,
    FilterKind::MipBilinear,
    FilterKind::Trilinear,
    FilterKind::Ripmap,
    FilterKind::Sat,
    FilterKind::SatBilinear,
    FilterKind::Repeated(2),
    FilterKind::Repeated(3),
    FilterKind::Glassner,
    FilterKind::Supersample,
    FilterKind::Catmull,
    FilterKind::BlinnNewell,
    FilterKind::Feibush,
    FilterKind::Gangnet,
    FilterKind::Ewa,
    FilterKind::EwaMip,
    FilterKind::Feline,
    FilterKind::Stochastic,
];

/// The default texel budget of one lookup of a direct method (`catmull`, `blinn-newell`,
/// `feibush`, `ewa`): 65 536 texels (a 256² block); `gangnet` has its own,
/// [`GangnetOptions::DEFAULT_MAX_TEXELS`] (4096). A footprint that would touch more is
/// evaluated on the finest pyramid level where it fits: each level quarters the count.
pub const DEFAULT_MAX_TEXELS: u32 = 65_536;

/// The pyramid level a direct method works on to keep a lookup within `max_texels`: the
/// smallest `l` with `texels_at_level0 / 4^l ≤ max_texels`, at most `top`; 0 when
/// `max_texels` is `None` (unbounded, the caller asked for it) or the footprint fits.
///
/// `texels_at_level0` is the method's own count of what it would touch at level 0 (its
/// bounding box, or its sample grid); each level quarters it.
#[inline]
pub(crate) fn budget_level(texels_at_level0: f64, max_texels: Option<u32>, top: usize) -> usize {
    let Some(max) = max_texels else { return 0 };
    let max = f64::from(max.max(1));
    // NaN fits (it is no count at all).
    if texels_at_level0.is_nan() || texels_at_level0 <= max {
        return 0;
    }
    if !texels_at_level0.is_finite() {
        return top;
    }
    // ceil(log4(texels / max)), then one more if rounding left it over budget.
    let mut l = ((texels_at_level0 / max).log2() / 2.0).ceil().max(0.0) as usize;
    while l < top && texels_at_level0 / 4f64.powi(l as i32) > max {
        l += 1;
    }
    l.min(top)
}

/// `repeated-n` names for the supported orders (index `n - 1`).
const REPEATED_NAMES: [&str; RepeatedIntegral::MAX_ORDER as usize] =
    ["repeated-1", "repeated-2", "repeated-3", "repeated-4"];

/// Options of every filter family, each with the survey's defaults.
#[derive(Clone, Debug, Default)]
pub struct FilterOptions {
    /// `mip-point` and `mip-bilinear`: the pyramid and the level measure.
    pub nearest_level: NearestLevelOptions,
    /// `trilinear`: the pyramid and the level measure.
    pub trilinear: TrilinearOptions,
    /// `ripmap`: the rip-map and the extent measure.
    pub ripmap: RipMapFilterOptions,
    /// `sat`.
    pub sat: SatOptions,
    /// `sat-bilinear`.
    pub sat_bilinear: SatBilinearOptions,
    /// `repeated-n`: the width rule.
    pub repeated: RepeatedOptions,
    /// `glassner`: the variance threshold and the refinement bounds.
    pub glassner: GlassnerOptions,
    /// `supersample`: pattern, rate, pixel filter.
    pub supersample: SupersampleOptions,
    /// `catmull`.
    pub catmull: CatmullOptions,
    /// `blinn-newell`.
    pub blinn_newell: BlinnNewellOptions,
    /// `feibush`.
    pub feibush: FeibushOptions,
    /// `gangnet`.
    pub gangnet: GangnetOptions,
    /// `ewa`.
    pub ewa: EwaOptions,
    /// `ewa-mip`.
    pub ewa_mip: EwaMipOptions,
    /// `feline`.
    pub feline: FelineOptions,
    /// `stochastic`.
    pub stochastic: StochasticOptions,
}

impl FilterKind {
    /// The filters shown by default ([`REGISTRY`]).
    pub fn all() -> impl Iterator<Item = FilterKind> {
        REGISTRY.iter().copied()
    }

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            FilterKind::Point => "point",
            FilterKind::Bilinear => "bilinear",
            FilterKind::MipPoint => "mip-point",
            FilterKind::MipBilinear => "mip-bilinear",
            FilterKind::Trilinear => "trilinear",
            FilterKind::Ripmap => "ripmap",
            FilterKind::Sat => "sat",
            FilterKind::SatBilinear => "sat-bilinear",
            FilterKind::Repeated(n) => {
                REPEATED_NAMES.get(usize::from(n).wrapping_sub(1)).copied().unwrap_or("repeated-?")
            }
            FilterKind::Glassner => "glassner",
            FilterKind::Supersample => "supersample",
            FilterKind::Catmull => "catmull",
            FilterKind::BlinnNewell => "blinn-newell",
            FilterKind::Feibush => "feibush",
            FilterKind::Gangnet => "gangnet",
            FilterKind::Ewa => "ewa",
            FilterKind::EwaMip => "ewa-mip",
            FilterKind::Feline => "feline",
            FilterKind::Stochastic => "stochastic",
        }
    }

    /// One line on the method, its survey reference and its cost.
    pub fn summary(self) -> &'static str {
        match self {
            FilterKind::Point => "nearest texel; 1 read, no filtering (aliases when minifying, blocky when magnifying)",
            FilterKind::Bilinear => "bilinear interpolation of the 4 nearest texels; smooth magnification, aliases when minifying",
            FilterKind::MipPoint => "point-sampled pyramid, level from the average diameter (Dungan et al. 1978); 1 read",
            FilterKind::MipBilinear => "bilinear in the nearest pyramid level; 4 reads",
            FilterKind::Trilinear => "Williams' trilinear pyramid, level from the longest side (Heckbert 1983); 8 reads, square footprints",
            FilterKind::Ripmap => "4-D pyramid (rip-map), levels from the u and v extents; 16 reads, axis-aligned rectangles, 4x memory",
            FilterKind::Sat => "summed-area table box over the bounding rectangle (Crow 1984), corners rounded; 4 reads",
            FilterKind::SatBilinear => "summed-area table at real-valued corners (exact box); 16 reads",
            FilterKind::Repeated(2) => "repeated integration, order 2: triangle (B-spline) over the rectangle (Perlin; Heckbert 1986); 9 reads",
            FilterKind::Repeated(3) => "repeated integration, order 3: quadratic B-spline over the rectangle; 16 reads",
            FilterKind::Repeated(_) => "repeated integration of order n: order-n B-spline over the rectangle; (n+1)^2 reads",
            FilterKind::Glassner => "summed-area rectangle refined toward the exact quad where local variance is high (Glassner 1986)",
            FilterKind::Supersample => "NxN samples per pixel mapped exactly, bilinear at level 0; uniform, jittered or adaptive (Lee, Redner & Uselton 1985)",
            FilterKind::Catmull => "unweighted average of the texels inside the pixel's quadrilateral pre-image (Catmull 1974)",
            FilterKind::BlinnNewell => "2-pixel screen pyramid filter distorted onto the texture parallelogram (Blinn & Newell 1976)",
            FilterKind::Feibush => "texels of the bounding rectangle mapped to screen and weighted by a kernel table (Feibush, Levoy & Cook 1980)",
            FilterKind::Gangnet => "screen-aligned supersampling grid from the longest diagonal, truncated-sinc weights (Gangnet et al. 1982)",
            FilterKind::Ewa => "elliptical weighted average on level 0 (Greene & Heckbert 1986); cost grows with the ellipse area",
            FilterKind::EwaMip => "EWA on the pyramid, level from the minor axis, two levels blended, anisotropy clamp 16 (Greene)",
            FilterKind::Feline => "trilinear probes along the ellipse's major axis, Gaussian weights (McCormack et al. 1999)",
            FilterKind::Stochastic => "a few texels drawn from the EWA footprint's Gaussian (Pharr et al. 2024); noisy, unbiased",
        }
    }

    /// Build the filter for `texture` with default options, making any prefiltered structure
    /// it reads.
    ///
    /// # Errors
    /// Whatever building the filter's data structure reports.
    pub fn build(self, texture: &Texture) -> Result<AnyFilter<'_>> {
        self.build_with(texture, &FilterOptions::default(), no_progress())
    }

    /// [`FilterKind::build`] with options, reporting the structure's build to `progress`.
    ///
    /// # Errors
    /// Whatever building the filter's data structure reports (an unsupported `repeated`
    /// order, a texture too large for an exact table, invalid options).
    pub fn build_with<'t>(
        self,
        texture: &'t Texture,
        options: &FilterOptions,
        progress: Progress,
    ) -> Result<AnyFilter<'t>> {
        Ok(match self {
            FilterKind::Point => AnyFilter::Point(Point::new(texture)),
            FilterKind::Bilinear => AnyFilter::Bilinear(Bilinear::new(texture)),
            FilterKind::MipPoint => {
                AnyFilter::MipPoint(MipPoint::with_progress(texture, &options.nearest_level, progress)?)
            }
            FilterKind::MipBilinear => {
                AnyFilter::MipBilinear(MipBilinear::with_progress(texture, &options.nearest_level, progress)?)
            }
            FilterKind::Trilinear => {
                AnyFilter::Trilinear(Trilinear::with_progress(texture, &options.trilinear, progress)?)
            }
            FilterKind::Ripmap => {
                AnyFilter::Ripmap(RipMapFilter::with_progress(texture, &options.ripmap, progress)?)
            }
            FilterKind::Sat => {
                let table = Arc::new(SummedAreaTable::build(texture, progress)?);
                AnyFilter::Sat(Sat::from_table(table, &options.sat)?)
            }
            FilterKind::SatBilinear => {
                let table = Arc::new(SummedAreaTable::build(texture, progress)?);
                AnyFilter::SatBilinear(SatBilinear::from_table(table, &options.sat_bilinear)?)
            }
            FilterKind::Repeated(n) => {
                let table = Arc::new(RepeatedIntegral::build(texture, u32::from(n), progress)?);
                AnyFilter::Repeated(Repeated::from_table(table, &options.repeated))
            }
            FilterKind::Glassner => {
                let half = |f: f32| progress(0.5 * f);
                let sums = Arc::new(SummedAreaTable::build(texture, &half)?);
                let rest = |f: f32| progress(0.5 + 0.5 * f);
                let squares = Arc::new(SummedSquaresTable::build(texture, &rest)?);
                AnyFilter::Glassner(Glassner::from_tables(sums, squares, &options.glassner)?)
            }
            FilterKind::Supersample => {
                AnyFilter::Supersample(Supersample::new(texture, &options.supersample)?)
            }
            FilterKind::Catmull => {
                AnyFilter::Catmull(Catmull::with_progress(texture, &options.catmull, progress)?)
            }
            FilterKind::BlinnNewell => {
                AnyFilter::BlinnNewell(BlinnNewell::with_progress(texture, &options.blinn_newell, progress)?)
            }
            FilterKind::Feibush => {
                AnyFilter::Feibush(Feibush::with_progress(texture, &options.feibush, progress)?)
            }
            FilterKind::Gangnet => {
                AnyFilter::Gangnet(Gangnet::with_progress(texture, &options.gangnet, progress)?)
            }
            FilterKind::Ewa => AnyFilter::Ewa(Ewa::with_progress(texture, &options.ewa, progress)?),
            FilterKind::EwaMip => {
                AnyFilter::EwaMip(EwaMip::with_progress(texture, &options.ewa_mip, progress)?)
            }
            FilterKind::Feline => {
                AnyFilter::Feline(Feline::with_progress(texture, &options.feline, progress)?)
            }
            FilterKind::Stochastic => {
                AnyFilter::Stochastic(Stochastic::with_progress(texture, &options.stochastic, progress)?)
            }
        })
    }
}

impl fmt::Display for FilterKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for FilterKind {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        if let Some(kind) = REGISTRY.iter().copied().find(|k| k.name() == s) {
            return Ok(kind);
        }
        if let Some(n) = REPEATED_NAMES.iter().position(|&name| name == s) {
            return Ok(FilterKind::Repeated(n as u8 + 1));
        }
        let names: Vec<&str> = REGISTRY.iter().map(|k| k.name()).collect();
        Err(Error::invalid(
            "filter",
            format!(
                "unknown filter {s:?}; valid filters: {} (repeated-n for n in 1..={})",
                names.join(", "),
                RepeatedIntegral::MAX_ORDER
            ),
        ))
    }
}

/// A built filter of any kind; the direct filters borrow their texture, the prefiltered ones
/// own (an `Arc` of) their structure.
#[derive(Debug)]
#[non_exhaustive]
pub enum AnyFilter<'t> {
    /// See [`Point`].
    Point(Point<'t>),
    /// See [`Bilinear`].
    Bilinear(Bilinear<'t>),
    /// See [`MipPoint`].
    MipPoint(MipPoint),
    /// See [`MipBilinear`].
    MipBilinear(MipBilinear),
    /// See [`Trilinear`].
    Trilinear(Trilinear),
    /// See [`RipMapFilter`].
    Ripmap(RipMapFilter),
    /// See [`Sat`].
    Sat(Sat),
    /// See [`SatBilinear`].
    SatBilinear(SatBilinear),
    /// See [`Repeated`].
    Repeated(Repeated),
    /// See [`Glassner`].
    Glassner(Glassner),
    /// See [`Supersample`].
    Supersample(Supersample<'t>),
    /// See [`Catmull`].
    Catmull(Catmull),
    /// See [`BlinnNewell`].
    BlinnNewell(BlinnNewell),
    /// See [`Feibush`].
    Feibush(Feibush),
    /// See [`Gangnet`].
    Gangnet(Gangnet),
    /// See [`Ewa`].
    Ewa(Ewa),
    /// See [`EwaMip`].
    EwaMip(EwaMip),
    /// See [`Feline`].
    Feline(Feline),
    /// See [`Stochastic`].
    Stochastic(Stochastic),
}

/// `$body` with `$f` bound to the concrete filter inside `$any`.
macro_rules! with_filter {
    ($any:expr, $f:ident => $body:expr) => {
        match $any {
            AnyFilter::Point($f) => $body,
            AnyFilter::Bilinear($f) => $body,
            AnyFilter::MipPoint($f) => $body,
            AnyFilter::MipBilinear($f) => $body,
            AnyFilter::Trilinear($f) => $body,
            AnyFilter::Ripmap($f) => $body,
            AnyFilter::Sat($f) => $body,
            AnyFilter::SatBilinear($f) => $body,
            AnyFilter::Repeated($f) => $body,
            AnyFilter::Glassner($f) => $body,
            AnyFilter::Supersample($f) => $body,
            AnyFilter::Catmull($f) => $body,
            AnyFilter::BlinnNewell($f) => $body,
            AnyFilter::Feibush($f) => $body,
            AnyFilter::Gangnet($f) => $body,
            AnyFilter::Ewa($f) => $body,
            AnyFilter::EwaMip($f) => $body,
            AnyFilter::Feline($f) => $body,
            AnyFilter::Stochastic($f) => $body,
        }
    };
}

impl AnyFilter<'_> {
    /// Which filter this is.
    pub fn kind(&self) -> FilterKind {
        match self {
            AnyFilter::Point(_) => FilterKind::Point,
            AnyFilter::Bilinear(_) => FilterKind::Bilinear,
            AnyFilter::MipPoint(_) => FilterKind::MipPoint,
            AnyFilter::MipBilinear(_) => FilterKind::MipBilinear,
            AnyFilter::Trilinear(_) => FilterKind::Trilinear,
            AnyFilter::Ripmap(_) => FilterKind::Ripmap,
            AnyFilter::Sat(_) => FilterKind::Sat,
            AnyFilter::SatBilinear(_) => FilterKind::SatBilinear,
            AnyFilter::Repeated(f) => FilterKind::Repeated(f.order() as u8),
            AnyFilter::Glassner(_) => FilterKind::Glassner,
            AnyFilter::Supersample(_) => FilterKind::Supersample,
            AnyFilter::Catmull(_) => FilterKind::Catmull,
            AnyFilter::BlinnNewell(_) => FilterKind::BlinnNewell,
            AnyFilter::Feibush(_) => FilterKind::Feibush,
            AnyFilter::Gangnet(_) => FilterKind::Gangnet,
            AnyFilter::Ewa(_) => FilterKind::Ewa,
            AnyFilter::EwaMip(_) => FilterKind::EwaMip,
            AnyFilter::Feline(_) => FilterKind::Feline,
            AnyFilter::Stochastic(_) => FilterKind::Stochastic,
        }
    }

    /// Bytes of the data this filter reads: the texture itself for the direct filters, the
    /// whole prefiltered structure (which holds its own copy of level 0) for the others. Divided
    /// by the texture's bytes this is the survey's MEMORY column.
    pub fn structure_bytes(&self) -> usize {
        with_filter!(self, f => f.structure_bytes())
    }

    /// Run `visit` with the concrete filter, so generic code (the scanner) is compiled once per
    /// filter rather than matching on the kind at every pixel.
    pub fn visit<V: FilterVisitor>(&self, visit: V) -> V::Output {
        with_filter!(self, f => visit.visit(f))
    }
}

/// Generic code to run with a concrete filter; see [`AnyFilter::visit`].
pub trait FilterVisitor {
    /// What the visit returns.
    type Output;
    /// Run with filter `f`.
    fn visit<F: Filter>(self, f: &F) -> Self::Output;
}

/// Split a texel coordinate into the index of the texel at or below it and the fraction.
///
/// Coordinates are clamped to ±2^30 first so the index (and index + 1) never overflow; texels
/// that far out are wrap-mode values anyway. NaN gives index 0.
#[inline(always)]
pub(crate) fn split_coordinate(x: f32) -> (i32, f32) {
    const LIMIT: f32 = (1u32 << 30) as f32;
    let x = x.clamp(-LIMIT, LIMIT);
    // floor by truncation and a correction: `f32::floor` is a libm call on baseline x86-64
    // (no SSE4.1 `roundss`), and this is the hottest arithmetic of every lookup. Exact: below
    // 2^30 the cast truncates exactly, and integers below 2^24 are exact in f32 (larger floats
    // are already integers).
    let t = x as i32;
    let i = if (t as f32) > x { t - 1 } else { t };
    (i, x - i as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_valid_ones() {
        for kind in FilterKind::all() {
            assert_eq!(kind.to_string().parse::<FilterKind>().unwrap(), kind);
        }
        for n in 1..=RepeatedIntegral::MAX_ORDER as u8 {
            let kind = FilterKind::Repeated(n);
            assert_eq!(kind.to_string().parse::<FilterKind>().unwrap(), kind);
        }
        let err = "bicubic-magic".parse::<FilterKind>().unwrap_err().to_string();
        assert!(err.starts_with("filter:") && err.contains("point") && err.contains("trilinear"), "{err}");
        assert!("repeated-9".parse::<FilterKind>().is_err());
        assert!("repeated-0".parse::<FilterKind>().is_err());
    }

    #[test]
    fn budget_level_quarters_per_level() {
        assert_eq!(budget_level(1e12, None, 10), 0);
        assert_eq!(budget_level(100.0, Some(100), 10), 0);
        assert_eq!(budget_level(101.0, Some(100), 10), 1);
        assert_eq!(budget_level(400.0, Some(100), 10), 1);
        assert_eq!(budget_level(401.0, Some(100), 10), 2);
        assert_eq!(budget_level(1e30, Some(100), 10), 10);
        assert_eq!(budget_level(f64::INFINITY, Some(100), 10), 10);
        assert_eq!(budget_level(f64::NAN, Some(100), 10), 0);
    }

    #[test]
    fn split_coordinate_is_total() {
        assert_eq!(split_coordinate(2.25), (2, 0.25));
        assert_eq!(split_coordinate(-0.5), (-1, 0.5));
        assert_eq!(split_coordinate(-3.0), (-3, 0.0));
        assert_eq!(split_coordinate(-0.0), (0, 0.0));
        for k in 0..20_000 {
            let x = (k as f32 - 10_000.0) * 0.37;
            let (i, f) = split_coordinate(x);
            assert_eq!(i as f32, x.floor(), "{x}");
            assert!((0.0..1.0).contains(&f), "{x}: {f}");
        }
        assert_eq!(split_coordinate(f32::NAN).0, 0);
        let (i, _) = split_coordinate(1e30);
        assert!(i.checked_add(1).is_some());
        let (i, _) = split_coordinate(-1e30);
        assert!(i.checked_sub(1).is_some());
    }
}
