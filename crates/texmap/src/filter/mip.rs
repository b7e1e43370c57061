//! Filters over the image pyramid (survey, "Prefiltering"; ALGORITHMS.md §2.1, §4):
//! [`MipPoint`] (Dungan et al. 1978), [`MipBilinear`], and [`Trilinear`] (Williams 1983, level
//! from the footprint as in Heckbert 1983).
//!
//! Level convention (ALGORITHMS.md §0, model (i)): a filter measures a diameter `d` of the
//! footprint in level-0 texels with *full* pixel-to-pixel derivatives, and level
//! `λ = log2 d`: a 1:1 map gives `λ = 0`, a uniform 2:1 minification `λ = 1`. `λ ≤ 0` is
//! magnification and reads level 0. Level-0 coordinates reach level `l` through the exact
//! size ratio [`Pyramid::scale`], not `2^-l`, so odd sizes stay aligned.

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use glam::Vec4;

use crate::error::{Error, Result};
use crate::filter::{Filter, Pixel};
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{no_progress, Progress, Pyramid, PyramidOptions, MAX_LEVELS};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture, Wrap, WrapMode};

/// How a pyramid filter measures the footprint's diameter `d` (in level-0 texels), which
/// picks the level `λ = log2 d` (ALGORITHMS.md §2.1).
///
/// All measures agree (`d = s`) for a uniform scale by `s`; they differ on anisotropic and
/// sheared footprints, where a larger `d` blurs and a smaller one aliases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LevelMeasure {
    /// The longest side of the tangent parallelogram, `max(|cx|, |cy|)` with `cx`, `cy` the
    /// Jacobian's columns (Heckbert 1983 on the tangent parallelogram; OpenGL's ρ). Can
    /// underestimate the major axis by up to half a level on sheared footprints.
    LongestSide,
    /// The longest side of the exact quadrilateral pre-image of the pixel, its four corners
    /// mapped through [`Pixel::mapping`] (Heckbert 1983 literally). Costs four mapping
    /// evaluations per lookup; falls back to [`LevelMeasure::LongestSide`] when a corner has no
    /// pre-image (past the horizon). Equal to it for affine maps.
    PixelQuad,
    /// The major semi-axis of the footprint ellipse (largest singular value of the
    /// Jacobian): never under-filters, blurs the most.
    MajorAxis,
    /// The mean of the ellipse's two semi-axes, `(major + minor)/2` (the "average diameter" of
    /// Dungan et al. 1978), computed without square roots as `d² = (‖J‖²_F + 2|det J|)/4`.
    AverageDiameter,
    /// `sqrt|det J|`, the side of the square with the footprint's area: keeps the area,
    /// aliases along the major axis of elongated footprints.
    Area,
}

impl LevelMeasure {
    /// All measures, in the order they are documented.
    pub const ALL: [LevelMeasure; 5] = [
        LevelMeasure::LongestSide,
        LevelMeasure::PixelQuad,
        LevelMeasure::MajorAxis,
        LevelMeasure::AverageDiameter,
        LevelMeasure::Area,
    ];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            LevelMeasure::LongestSide => "longest-side",
            LevelMeasure::PixelQuad => "pixel-quad",
            LevelMeasure::MajorAxis => "major-axis",
            LevelMeasure::AverageDiameter => "average-diameter",
            LevelMeasure::Area => "area",
        }
    }

    /// The squared diameter `d²` in level-0 texels (squared so that no square root is
    /// needed: `λ = ½·log2 d²`).
    #[inline(always)]
    pub fn diameter_squared<M: Mapping + ?Sized>(self, fp: &Footprint, pixel: &Pixel<'_, M>) -> f32 {
        let sx = fp.du_dx * fp.du_dx + fp.dv_dx * fp.dv_dx;
        let sy = fp.du_dy * fp.du_dy + fp.dv_dy * fp.dv_dy;
        match self {
            LevelMeasure::LongestSide => sx.max(sy),
            LevelMeasure::PixelQuad => pixel_quad_longest_side_squared(pixel).unwrap_or(sx.max(sy)),
            LevelMeasure::MajorAxis => {
                // Largest eigenvalue of J Jᵀ: (p + sqrt(p² − 4 det²))/2 with p = ‖J‖²_F.
                let (p, det) = (sx + sy, fp.det());
                0.5 * (p + (p * p - 4.0 * det * det).max(0.0).sqrt())
            }
            // (a + b)² = a² + b² + 2ab with a² + b² = ‖J‖²_F and ab = |det J|.
            LevelMeasure::AverageDiameter => 0.25 * (sx + sy + 2.0 * fp.det().abs()),
            LevelMeasure::Area => fp.det().abs(),
        }
    }
}

/// The longest squared side of the pixel's corners mapped through its mapping, if all four
/// have a pre-image. Kept out of line: it is the slow measure, and inlined it would crowd the
/// other measures' hot loop.
#[inline(never)]
fn pixel_quad_longest_side_squared<M: Mapping + ?Sized>(pixel: &Pixel<'_, M>) -> Option<f32> {
    let (x, y) = (f64::from(pixel.x), f64::from(pixel.y));
    let p0 = pixel.mapping.texture_point(x, y)?;
    let p1 = pixel.mapping.texture_point(x + 1.0, y)?;
    let p2 = pixel.mapping.texture_point(x + 1.0, y + 1.0)?;
    let p3 = pixel.mapping.texture_point(x, y + 1.0)?;
    let longest = (p1 - p0)
        .length_squared()
        .max((p2 - p1).length_squared())
        .max((p3 - p2).length_squared())
        .max((p0 - p3).length_squared());
    Some(longest as f32)
}

impl fmt::Display for LevelMeasure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for LevelMeasure {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        LevelMeasure::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| {
            let names: Vec<&str> = LevelMeasure::ALL.iter().map(|m| m.name()).collect();
            Error::invalid(
                "level measure",
                format!("unknown measure {s:?}; valid measures: {}", names.join(", ")),
            )
        })
    }
}

/// Options of the nearest-level filters, [`MipPoint`] and [`MipBilinear`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NearestLevelOptions {
    /// How the pyramid is built.
    pub pyramid: PyramidOptions,
    /// The footprint diameter that picks the level; Dungan's average diameter by default.
    pub measure: LevelMeasure,
}

impl Default for NearestLevelOptions {
    fn default() -> Self {
        Self { pyramid: PyramidOptions::default(), measure: LevelMeasure::AverageDiameter }
    }
}

/// Options of [`Trilinear`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrilinearOptions {
    /// How the pyramid is built.
    pub pyramid: PyramidOptions,
    /// The footprint diameter that picks the level; Heckbert's longest side (of the tangent
    /// parallelogram) by default.
    pub measure: LevelMeasure,
}

impl Default for TrilinearOptions {
    fn default() -> Self {
        Self { pyramid: PyramidOptions::default(), measure: LevelMeasure::LongestSide }
    }
}

// --- Level arithmetic without libm ---------------------------------------------------------

/// `⌊log2 x⌋` for positive normal `x` from the exponent bits; −127 for zero and subnormals,
/// 128 for infinity and NaN.
#[inline(always)]
fn exponent(x: f32) -> i32 {
    ((x.to_bits() >> 23) & 0xff) as i32 - 127
}

/// `log2 m` for `m = 1 + t` in `[1, 2)`, within 2e-5: a degree-5 polynomial fitted here,
/// exact at `t = 0`, monotone, and `1 + 7e-8` as `t → 1`.
///
/// With `FMA` each step is a fused multiply-add (half the latency; for callers compiled with
/// FMA, where `mul_add` is one instruction rather than a libm call), equal up to rounding.
#[inline(always)]
fn log2_mantissa<const FMA: bool>(t: f32) -> f32 {
    const C: [f32; 5] = [1.441_917_1, -0.709_096_4, 0.415_605_93, -0.193_575_56, 0.045_149];
    if FMA {
        t * t.mul_add(t.mul_add(t.mul_add(t.mul_add(C[4], C[3]), C[2]), C[1]), C[0])
    } else {
        t * (C[0] + t * (C[1] + t * (C[2] + t * (C[3] + t * C[4]))))
    }
}

/// The mantissa of positive normal `x` minus one, in `[0, 1)`.
#[inline(always)]
fn mantissa_fraction(x: f32) -> f32 {
    f32::from_bits((x.to_bits() & 0x007f_ffff) | 0x3f80_0000) - 1.0
}

/// The level nearest to `λ = ½·log2 d²`, rounding halves up, within `0..=top`: exact, from the
/// exponent of `d²` alone (`round(½·log2 d²) = ⌊(⌊log2 d²⌋ + 1)/2⌋`). Magnification,
/// zero and subnormal `d²` give 0; infinity and NaN give `top`.
#[inline(always)]
pub(crate) fn nearest_level(d2: f32, top: usize) -> usize {
    (((exponent(d2) + 1) >> 1).max(0) as usize).min(top)
}

/// Level `l` and the weight `f ∈ [0, 1]` of level `l + 1` for `λ = ½·log2 d²` clamped to
/// `[0, top]`; `top_d2 = 4^top`. `f` is 0 when `λ ≤ 0` (magnification, and NaN), when
/// `λ ≥ top` (past the coarsest level, `l = top`) and when `λ` is an integer; otherwise
/// `l < top`.
///
/// `l = ⌊λ⌋ = ⌊⌊log2 d²⌋/2⌋` comes exactly from the exponent bits, so the lookups' addresses
/// do not wait for the polynomial that gives the fraction.
#[inline(always)]
pub(crate) fn fractional_level(d2: f32, top: usize, top_d2: f32) -> (usize, f32) {
    fractional_level_with::<false>(d2, top, top_d2)
}

/// [`fractional_level`], its polynomial in fused multiply-adds with `FMA` (see
/// [`log2_mantissa`]).
#[inline(always)]
pub(crate) fn fractional_level_with<const FMA: bool>(d2: f32, top: usize, top_d2: f32) -> (usize, f32) {
    if d2.is_nan() || d2 <= 1.0 {
        return (0, 0.0);
    }
    if d2 >= top_d2 {
        return (top, 0.0);
    }
    // 1 < d² < 4^top: e ∈ [0, 2·top − 1], so l < top.
    let e = exponent(d2);
    let l = ((e >> 1) as usize).min(top.saturating_sub(1));
    (l, 0.5 * ((e & 1) as f32 + log2_mantissa::<FMA>(mantissa_fraction(d2))))
}

/// `4^top` in f32 (`top < MAX_LEVELS`, so at most 2^30).
pub(crate) fn top_d2(top: usize) -> f32 {
    (1u64 << (2 * top)) as f32
}

// --- Texel coordinates without libm --------------------------------------------------------
//
// Lookups work on four lanes at once, `(u, v)` of two levels (or of two level pairs), with
// SSE2 arithmetic through glam: `x + 1.5·2^23 − 1.5·2^23` rounds `x` to an integer for
// `|x| < 2^22` (round-to-nearest-even, the default mode), which replaces `floor`, a libm call
// on baseline x86-64.

/// `1.5·2^23`: adding it rounds an `f32` below `2^22` in magnitude to an integer, which its
/// low mantissa bits then hold.
pub(crate) const MAGIC: f32 = 12_582_912.0;

/// Texel coordinates are clamped to `±2^22`, the range where [`MAGIC`] rounds exactly.
/// Periodic axes are reduced to one period first ([`Periods::reduce`]), so the clamp only
/// moves clamp and border axes, which read the same texels anywhere that far out (and
/// periodic coordinates beyond `2^22` periods, where f32 no longer holds the texel anyway).
pub(crate) const LIMIT: f32 = 4_194_304.0;

/// The integers held by lanes of `r = x + MAGIC`.
#[inline(always)]
fn magic_ints(r: Vec4) -> [i32; 4] {
    r.to_array().map(|r| r.to_bits() as i32 - MAGIC.to_bits() as i32)
}

/// Level-0 coordinates moved by whole periods of their wrap mode.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Periods {
    /// Lanes `(u, v, u, v)`: `W` for repeat, `2W` for mirror, 0 otherwise.
    period: Vec4,
    /// `1/period`, 0 where the period is 0.
    inverse: Vec4,
}

impl Periods {
    /// The periods of a `width × height` level 0 with `wrap`.
    pub(crate) fn new(wrap: &WrapMode, width: u32, height: u32) -> Self {
        let period = |w: Wrap, n: u32| match w {
            Wrap::Repeat => n as f32,
            Wrap::Mirror => 2.0 * n as f32,
            Wrap::Clamp | Wrap::Border => 0.0,
        };
        let (pu, pv) = (period(wrap.s, width), period(wrap.t, height));
        let inv = |p: f32| if p > 0.0 { 1.0 / p } else { 0.0 };
        Self { period: Vec4::new(pu, pv, pu, pv), inverse: Vec4::new(inv(pu), inv(pv), inv(pu), inv(pv)) }
    }

    /// `(u, v, u, v)` moved by whole periods into `[0, period]` on repeat and mirror axes
    /// (unchanged on the others), so nearly every index lands inside its level and the
    /// lookups skip the texture's integer wrap reduction; the texels read are the same.
    ///
    /// Exact (a multiple of the period is subtracted) except for `−period < u < 0`, where
    /// `u + period` rounds to f32 (`2^-13` texels for a 2048-texel period).
    #[inline(always)]
    pub(crate) fn reduce(&self, u: f32, v: f32) -> Vec4 {
        let uv = Vec4::new(u, v, u, v);
        // k = round(uv/P − ½) is ⌊uv/P⌋, or one less on a tie; 0 where 1/P is 0.
        let k = ((uv * self.inverse - 0.5) + MAGIC) - MAGIC;
        uv - self.period * k
    }
}

/// Bilinear split of texel coordinates `x` (four lanes): indices `i` of the texel centres at
/// or below `x − ½` and fractions `a = x − ½ − i` in `[0, 1]`.
///
/// `i` is `⌊x − ½⌋`, or one less with `a = 1` when `x − ½` is an integer (round-to-even of
/// the tie); [`bilerp`] weights its texels so both give that texel exactly. Fixing the tie here
/// instead would put two selects on the address path of every lookup (about 14% of trilinear's
/// time, measured).
#[inline(always)]
pub(crate) fn bilinear_split(x: Vec4) -> ([i32; 4], Vec4) {
    let x = x.clamp(Vec4::splat(-LIMIT), Vec4::splat(LIMIT));
    // round(x − 1) = round((x − ½) − ½).
    let r = (x - 1.0) + MAGIC;
    (magic_ints(r), (x - 0.5) - (r - MAGIC))
}

/// Indices of the texels containing `x` (four lanes): `⌊x⌋`, or `x − 1` when `x` is an
/// integer (on a texel edge, either neighbour is the nearest texel).
#[inline(always)]
pub(crate) fn point_split(x: Vec4) -> [i32; 4] {
    magic_ints((x.clamp(Vec4::splat(-LIMIT), Vec4::splat(LIMIT)) - 0.5) + MAGIC)
}

/// The bilinear value of a 2×2 block `[t00, t10, t01, t11]` at fractions `(a, b)`.
///
/// Weighted sums, not lerps: at `a, b ∈ {0, 1}` the result is a texel exactly (a lerp
/// `t0 + (t1 − t0)·1` cancels when `|t0| ≫ |t1|`), which a 1:1 lookup on a tie relies on (see
/// [`bilinear_split`]). Constant blocks come back within an ulp. Counts 3 multiplies (the
/// survey's unit: one per lerp).
#[inline(always)]
pub(crate) fn bilerp<P: Probe>([t00, t10, t01, t11]: [Rgba; 4], a: f32, b: f32, probe: &mut P) -> Rgba {
    probe.multiplies(3);
    let (a0, b0) = (1.0 - a, 1.0 - b);
    let top = t00 * a0 + t10 * a;
    let bottom = t01 * a0 + t11 * a;
    top * b0 + bottom * b
}

// --- The pyramid as the filters read it ----------------------------------------------------

/// A shared pyramid with what its lookups need at hand.
#[derive(Clone, Debug)]
struct Levels {
    pyramid: Arc<Pyramid>,
    measure: LevelMeasure,
    periods: Periods,
    /// `(su_l, sv_l, su_{l+1}, sv_{l+1})`: level-0 → level `l` and `l + 1` (`l + 1` clamped).
    pair_scale: [Vec4; MAX_LEVELS],
    top: usize,
    top_d2: f32,
}

impl Levels {
    fn new(pyramid: Arc<Pyramid>, measure: LevelMeasure) -> Self {
        let top = pyramid.len() - 1;
        let mut pair_scale = [Vec4::ZERO; MAX_LEVELS];
        for (l, s) in pair_scale.iter_mut().enumerate().take(pyramid.len()) {
            let ((su, sv), (su1, sv1)) = (pyramid.scale(l), pyramid.scale((l + 1).min(top)));
            *s = Vec4::new(su, sv, su1, sv1);
        }
        let base = pyramid.level(0);
        let periods = Periods::new(pyramid.wrap(), base.width(), base.height());
        Self { pyramid, measure, periods, pair_scale, top, top_d2: top_d2(top) }
    }

    /// The footprint centre in texel coordinates of levels `l` and `l + 1`: lanes
    /// `(u_l, v_l, u_{l+1}, v_{l+1})`, periodic axes reduced.
    #[inline(always)]
    fn coordinates(&self, l: usize, fp: &Footprint) -> Vec4 {
        self.periods.reduce(fp.u, fp.v) * self.pair_scale[l % MAX_LEVELS]
    }

    /// Bilinear interpolation in level `l` (at most `top`): 4 reads, 3 multiplies.
    #[inline(always)]
    fn bilinear<P: Probe>(&self, l: usize, fp: &Footprint, probe: &mut P) -> Rgba {
        let (i, a) = bilinear_split(self.coordinates(l, fp));
        bilerp(self.pyramid.fetch_2x2(l, i[0], i[1], probe), a.x, a.y, probe)
    }
}

/// The constructors and accessors every pyramid filter shares.
macro_rules! pyramid_filter {
    ($filter:ident, $options:ident) => {
        impl $filter {
            /// Build the pyramid of `texture` with `options` and the filter over it.
            ///
            /// # Errors
            /// Whatever [`Pyramid::build`] reports.
            pub fn new(texture: &Texture, options: &$options) -> Result<Self> {
                Self::with_progress(texture, options, no_progress())
            }

            /// [`Self::new`], reporting the pyramid build's progress.
            ///
            /// # Errors
            /// Whatever [`Pyramid::build`] reports.
            pub fn with_progress(texture: &Texture, options: &$options, progress: Progress) -> Result<Self> {
                let pyramid = Pyramid::build(texture, &options.pyramid, progress)?;
                Ok(Self::from_pyramid(Arc::new(pyramid), options.measure))
            }

            /// The filter over an existing (possibly shared) pyramid.
            pub fn from_pyramid(pyramid: Arc<Pyramid>, measure: LevelMeasure) -> Self {
                Self { levels: Levels::new(pyramid, measure) }
            }

            /// The pyramid read.
            pub fn pyramid(&self) -> &Arc<Pyramid> {
                &self.levels.pyramid
            }

            /// The measure that picks the level.
            pub fn measure(&self) -> LevelMeasure {
                self.levels.measure
            }

            /// Bytes of the structure read: the whole pyramid, level 0 included (4/3 of the
            /// texture).
            pub fn structure_bytes(&self) -> usize {
                self.levels.pyramid.memory_bytes()
            }
        }
    };
}

/// Point sampling in the nearest pyramid level (Dungan, Stenger & Sutty 1978).
///
/// The level is the diameter's `λ` rounded to the nearest integer (halves up), clamped to the
/// pyramid; the texel containing the footprint centre in that level is returned. Costs 1
/// texel read and no multiplies, also when magnifying (level 0, point sampled).
#[derive(Clone, Debug)]
pub struct MipPoint {
    levels: Levels,
}

pyramid_filter!(MipPoint, NearestLevelOptions);

impl Filter for MipPoint {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        fp: &Footprint,
        pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        let levels = &self.levels;
        let l = nearest_level(levels.measure.diameter_squared(fp, pixel), levels.top);
        let i = point_split(levels.coordinates(l, fp));
        levels.pyramid.fetch(l, i[0], i[1], probe)
    }
}

/// Bilinear interpolation in the nearest pyramid level (OpenGL's `LINEAR_MIPMAP_NEAREST`).
///
/// The level is chosen as by [`MipPoint`]. Costs 4 texel reads and 3 multiplies, also when
/// magnifying (bilinear on level 0). Level changes show as seams where `λ` crosses a half.
#[derive(Clone, Debug)]
pub struct MipBilinear {
    levels: Levels,
}

pyramid_filter!(MipBilinear, NearestLevelOptions);

impl Filter for MipBilinear {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        fp: &Footprint,
        pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        let levels = &self.levels;
        let l = nearest_level(levels.measure.diameter_squared(fp, pixel), levels.top);
        levels.bilinear(l, fp, probe)
    }
}

/// Williams' trilinear interpolation: bilinear in the two levels around `λ` and a lerp
/// between them by `frac(λ)` (Williams 1983; level as in Heckbert 1983 by default).
///
/// `λ = log2 d` is clamped to `[0, L−1]`; `d` is [`TrilinearOptions::measure`]. Cost: 8 texel
/// reads and 7 multiplies (two bilinear lookups of 3 lerps each, one lerp between them)
/// whenever `λ` is strictly between two levels; 4 reads and 3 multiplies when `λ` is on a
/// level: magnification (`λ ≤ 0`, bilinear on level 0), past the coarsest level, or an exact
/// integer. `frac(λ)` comes from a polynomial `log2` within 2e-5 (no libm call in the hot
/// path).
#[derive(Clone, Debug)]
pub struct Trilinear {
    levels: Levels,
}

pyramid_filter!(Trilinear, TrilinearOptions);

impl Filter for Trilinear {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        fp: &Footprint,
        pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        let levels = &self.levels;
        let d2 = levels.measure.diameter_squared(fp, pixel);
        let (l, f) = fractional_level(d2, levels.top, levels.top_d2);
        // Both levels' coordinates at once: lanes (u_l, v_l, u_{l+1}, v_{l+1}).
        let (i, a) = bilinear_split(levels.coordinates(l, fp));
        let fine = bilerp(levels.pyramid.fetch_2x2(l, i[0], i[1], probe), a.x, a.y, probe);
        if f == 0.0 {
            return fine;
        }
        let coarse = bilerp(levels.pyramid.fetch_2x2(l + 1, i[2], i[3], probe), a.z, a.w, probe);
        probe.multiplies(1);
        fine + (coarse - fine) * f
    }
}

/// Isotropic trilinear probes at arbitrary points, for filters that combine several of them
/// (`feline`). `sample` above is the same arithmetic for the footprint's centre.
impl Trilinear {
    /// Level `l` and weight `f ∈ [0, 1]` of level `l + 1` for a probe of squared diameter `d2`
    /// in level-0 texels (`λ = ½·log2 d2` clamped to the pyramid, as [`fractional_level`]).
    ///
    /// With `FMA`, the fraction's polynomial in fused multiply-adds ([`fractional_level_with`]).
    #[inline(always)]
    pub(crate) fn probe_level<const FMA: bool>(&self, d2: f32) -> (usize, f32) {
        fractional_level_with::<FMA>(d2, self.levels.top, self.levels.top_d2)
    }

    /// Level-0 point `(u, v)` in the texel coordinates of levels `l` and `l + 1`: lanes
    /// `(u_l, v_l, u_{l+1}, v_{l+1})`, periodic axes reduced by whole periods first. A filter
    /// may add offsets already scaled by [`Trilinear::probe_scale`] to these lanes.
    #[inline(always)]
    pub(crate) fn probe_lanes(&self, l: usize, u: f32, v: f32) -> Vec4 {
        self.levels.periods.reduce(u, v) * self.levels.pair_scale[l % MAX_LEVELS]
    }

    /// `(su_l, sv_l, su_{l+1}, sv_{l+1})`: what multiplies a level-0 offset for the lanes of
    /// [`Trilinear::probe_lanes`].
    #[inline(always)]
    pub(crate) fn probe_scale(&self, l: usize) -> Vec4 {
        self.levels.pair_scale[l % MAX_LEVELS]
    }
}

/// Trilinear interpolation between levels `fine` and `coarse` (weight `f` of `coarse`, as
/// [`fractional_level`] gives it) at lanes `(u_l, v_l, u_{l+1}, v_{l+1})` in their texel
/// coordinates ([`Trilinear::probe_lanes`]): 8 reads and 7 multiplies, 4 and 3 when `f` is 0.
/// The arithmetic of [`Trilinear`]'s lookup, for filters that resolve the two levels once and
/// probe them many times (`feline`).
#[inline(always)]
pub(crate) fn trilinear_between<P: Probe>(
    (fine, coarse): (&Texture, &Texture),
    f: f32,
    lanes: Vec4,
    probe: &mut P,
) -> Rgba {
    let (i, a) = bilinear_split(lanes);
    let c0 = bilerp(fine.fetch_2x2(i[0], i[1], probe), a.x, a.y, probe);
    if f == 0.0 {
        return c0;
    }
    let c1 = bilerp(coarse.fetch_2x2(i[2], i[3], probe), a.z, a.w, probe);
    probe.multiplies(1);
    c0 + (c1 - c0) * f
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `log2 x` for positive normal `x` as the filters compute it (with `FMA`, as the AVX2
    /// lookups do).
    fn log2_approx<const FMA: bool>(x: f32) -> f32 {
        exponent(x) as f32 + log2_mantissa::<FMA>(mantissa_fraction(x))
    }

    #[test]
    fn log2_approx_is_accurate_and_exact_at_powers_of_two() {
        log2_approx_check::<false>();
        log2_approx_check::<true>();
    }

    fn log2_approx_check<const FMA: bool>() {
        let log2_approx = log2_approx::<FMA>;
        for e in -20..40 {
            let x = 2f32.powi(e);
            assert_eq!(log2_approx(x), e as f32, "FMA {FMA}");
        }
        let mut worst = 0f64;
        let mut previous = f32::NEG_INFINITY;
        for k in 0..200_000 {
            let x = 1.0 + k as f32 * 1e-4;
            let approx = log2_approx(x);
            worst = worst.max((f64::from(approx) - f64::from(x).log2()).abs());
            // Monotone, up to the 1e-7 step where octaves meet.
            assert!(approx >= previous - 1e-6, "FMA {FMA}: monotone at {x}");
            previous = approx;
        }
        assert!(worst < 2e-5, "FMA {FMA}: worst error {worst}");
    }

    #[test]
    fn nearest_level_rounds_lambda_half_up() {
        // λ = ½·log2 d²: d = 1 → 0; d = √2 (λ = ½) → 1; d just below 2^1.5 → 1; 2^1.5 → 2.
        assert_eq!(nearest_level(1.0, 10), 0);
        assert_eq!(nearest_level(0.3, 10), 0);
        assert_eq!(nearest_level(1.999, 10), 0);
        assert_eq!(nearest_level(2.0, 10), 1);
        assert_eq!(nearest_level(4.0, 10), 1);
        assert_eq!(nearest_level(7.99, 10), 1);
        assert_eq!(nearest_level(8.0, 10), 2);
        assert_eq!(nearest_level(256.0, 10), 4);
        assert_eq!(nearest_level(1e30, 10), 10);
        for bad in [0.0, -0.0, f32::MIN_POSITIVE / 4.0] {
            assert_eq!(nearest_level(bad, 10), 0, "{bad}");
        }
        assert_eq!(nearest_level(f32::INFINITY, 10), 10);
        assert_eq!(nearest_level(f32::NAN, 10), 10);
    }

    #[test]
    fn fractional_level_is_clamped_and_continuous() {
        let top = 5;
        let t = top_d2(top);
        assert_eq!(fractional_level(1.0, top, t), (0, 0.0));
        assert_eq!(fractional_level(0.01, top, t), (0, 0.0));
        assert_eq!(fractional_level(f32::NAN, top, t), (0, 0.0));
        assert_eq!(fractional_level(4.0, top, t), (1, 0.0));
        assert_eq!(fractional_level(t, top, t), (top, 0.0));
        assert_eq!(fractional_level(f32::INFINITY, top, t), (top, 0.0));
        let (l, f) = fractional_level(9.0, top, t);
        assert!(l == 1 && (f - (1.5f32.log2())).abs() < 2e-5, "{l} {f}");
        // λ as l + f is continuous and monotone in d², also at the top.
        let mut previous = 0.0;
        for k in 0..10_000 {
            let d2 = 1.0 + k as f32 * 0.2;
            let (l, f) = fractional_level(d2, top, t);
            let lambda = l as f32 + f;
            assert!(lambda >= previous - 1e-6 && lambda <= top as f32, "{d2}: {lambda}");
            assert!(l < top || f == 0.0);
            previous = lambda;
        }
    }

    #[test]
    fn measures_agree_on_uniform_scales_and_order_on_anisotropic_ones() {
        let mapping = crate::mapping::Affine::IDENTITY;
        let pixel = Pixel { x: 3, y: 4, mapping: &mapping };
        let scaled = |s: f32| Footprint { u: 0.0, v: 0.0, du_dx: s, dv_dx: 0.0, du_dy: 0.0, dv_dy: s };
        for measure in LevelMeasure::ALL {
            if measure == LevelMeasure::PixelQuad {
                continue; // reads the mapping (identity here), not the footprint
            }
            for s in [1.0, 2.0, 4.0, 16.0] {
                let d2 = measure.diameter_squared(&scaled(s), &pixel);
                assert!((d2 - s * s).abs() <= 1e-6 * s * s, "{measure} at {s}: {d2}");
            }
        }
        assert_eq!(LevelMeasure::PixelQuad.diameter_squared(&scaled(9.0), &pixel), 1.0);
        // A 4:1 footprint: area 2, average 2.5, longest side = major = 4.
        let fp = Footprint { u: 0.0, v: 0.0, du_dx: 4.0, dv_dx: 0.0, du_dy: 0.0, dv_dy: 1.0 };
        let d = |m: LevelMeasure| m.diameter_squared(&fp, &pixel).sqrt();
        assert_eq!(d(LevelMeasure::Area), 2.0);
        assert_eq!(d(LevelMeasure::AverageDiameter), 2.5);
        assert_eq!(d(LevelMeasure::LongestSide), 4.0);
        assert_eq!(d(LevelMeasure::MajorAxis), 4.0);
        // Sheared: the major axis exceeds the longest side (ALGORITHMS.md §2.1 bounds).
        let shear = Footprint { u: 0.0, v: 0.0, du_dx: 1.0, dv_dx: 0.0, du_dy: 1.0, dv_dy: 1.0 };
        let major = LevelMeasure::MajorAxis.diameter_squared(&shear, &pixel).sqrt();
        let longest = LevelMeasure::LongestSide.diameter_squared(&shear, &pixel).sqrt();
        assert!(longest < major && major <= 2f32.sqrt() * longest, "{longest} {major}");
        assert!((major - shear.singular_values().0).abs() < 1e-5);
    }

    #[test]
    fn names_round_trip() {
        for m in LevelMeasure::ALL {
            assert_eq!(m.to_string().parse::<LevelMeasure>().unwrap(), m);
        }
        let err = "widest".parse::<LevelMeasure>().unwrap_err().to_string();
        assert!(err.starts_with("level measure:") && err.contains("longest-side"), "{err}");
    }
}
