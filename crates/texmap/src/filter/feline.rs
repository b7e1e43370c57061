//! Feline (McCormack, Perry, Farkas & Jouppi 1999, "Feline: Fast Elliptical Lines for
//! Anisotropic Texture Mapping"; ALGORITHMS.md §13.1): isotropic trilinear probes along the
//! footprint ellipse's true major axis, Gaussian weighted. Beyond the survey: EWA's quality at
//! a small, bounded number of trilinear lookups.

use std::sync::Arc;

use glam::Vec4;

use crate::error::{Error, Result};
use crate::filter::mip::{trilinear_between, MAGIC};
use crate::filter::{Filter, LevelMeasure, Pixel, Trilinear};
use crate::kernel::Kernel;
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{no_progress, Progress, Pyramid, PyramidOptions};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// The largest [`FelineOptions::max_probes`].
const MAX_PROBES: u32 = 64;

/// Options of [`Feline`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FelineOptions {
    /// How the pyramid is built.
    pub pyramid: PyramidOptions,
    /// The most probes per lookup, `1..=64` (16). Feline spaces probes one minor semi-axis
    /// apart, so `N` probes cover anisotropy `(N + 1)/2`: 16 probes reach 8.5:1 (ewa-mip clamps
    /// at 16:1, which would take 31 probes); more elongated footprints have their minor axis
    /// widened (blur rather than alias). On the figure-5 view (256×192, RMSE against 24×24
    /// jittered supersampling) 8 probes give 0.0427, 16 give 0.0408 and 32 give 0.0405: 16 is
    /// where more probes stop paying.
    pub max_probes: u32,
    /// Falloff of the probe weights `exp(−α (d/a)²)`, `d` the probe's distance from the centre
    /// and `a` the major semi-axis; in `(0, 1000]` (2, as EWA's Gaussian: the end probes'
    /// weight relative to the centre's falls towards `e^−2 ≈ 0.14` as footprints elongate).
    pub alpha: f32,
}

impl Default for FelineOptions {
    fn default() -> Self {
        Self { pyramid: PyramidOptions::default(), max_probes: 16, alpha: Kernel::DEFAULT_ALPHA }
    }
}

impl FelineOptions {
    /// Check every option's range.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming the first option out of range.
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_PROBES).contains(&self.max_probes) {
            return Err(Error::invalid(
                "max_probes",
                format!("{} is outside 1..={MAX_PROBES}", self.max_probes),
            ));
        }
        let alpha = self.alpha;
        if !(alpha.is_finite() && alpha > 0.0 && alpha <= 1000.0) {
            return Err(Error::invalid("alpha", format!("{alpha} is outside (0, 1000]")));
        }
        Ok(())
    }
}

/// Feline: `N` isotropic trilinear probes along the major axis of the footprint ellipse,
/// Gaussian weighted (McCormack et al. 1999; ALGORITHMS.md §13.1).
///
/// Each lookup:
/// 1. takes the ellipse of the unit pixel disc under the Jacobian (`M = J Jᵀ`, full
///    pixel-to-pixel derivatives, level-0 texels with centres at `+0.5`): semi-axes `a ≥ b`
///    (the Jacobian's singular values) and the major direction;
/// 2. sets the probe count `N = round(2a/b − 1)` (at least 1) while `2a/b < max_probes + 1`
///    ([`FelineOptions::max_probes`]); from `2a/b ≥ max_probes + 1` on it takes
///    `N = max_probes` and raises `b` to `2a/(max_probes + 1)` (blur rather than alias, as the
///    Feline patent widens the minor axis). The widening starts where it changes nothing
///    (`2a/(max_probes + 1) = b` there), so `b` is continuous in the footprint; just below
///    that, `round` already gives `N = max_probes` with `b` unchanged;
/// 3. reads each probe as Williams' trilinear lookup of diameter `b`: level `λ = log2 b`
///    clamped to the pyramid (`λ ≤ 0`, magnification, is bilinear on level 0), the same level
///    for all probes;
/// 4. places probe `i` at `centre + t_i·(a − b)·dir` with `t_i` evenly spaced in `[−1, 1]`
///    (`N = 1`: the centre, which is exactly [`Trilinear`] of diameter `b`), so probes are
///    about `b` apart and together cover the major axis;
/// 5. weights them by `exp(−α (d_i/a)²)`, normalized to sum 1.
///
/// Uses only the footprint (the tangent ellipse), never the mapping. Wrap modes are the
/// pyramid's. Set-up is f32 with one square root and one division for a single probe (see
/// `layout` for its precision and the huge-footprint rule) and one `exp` for the weights of
/// several (a recurrence gives the rest). Where the CPU has AVX2 and FMA, each symmetric pair
/// of probes is read in eight lanes (both probes' blocks on both levels at once) and the scan's
/// pixels are looked up two at a time, both set up before either reads, so the two chains of
/// square roots, divisions and polynomials overlap; the same reads, values up to f32 rounding.
///
/// Cost: `N` trilinear probes, 8 texel reads and 7 multiplies each, 4 reads and 3 multiplies
/// each when `λ` falls on a level (magnification, past the coarsest level, an integer), plus
/// `⌊N/2⌋ + 1` weight multiplies (symmetric probes share their weight, the centre's is 1,
/// one normalizes); a single probe is exactly trilinear. At most `8·max_probes` reads (128 by
/// default) for any footprint, huge, zero or non-finite. On the figure-5 view the default
/// takes 6.25 probes per pixel on average (43.4 reads).
#[derive(Clone, Debug)]
pub struct Feline {
    probes: Trilinear,
    options: FelineOptions,
}

impl Feline {
    /// The largest [`FelineOptions::max_probes`] accepted.
    pub const MAX_PROBES: u32 = MAX_PROBES;

    /// Build the pyramid of `texture` and the filter over it.
    ///
    /// # Errors
    /// As [`FelineOptions::validate`] and [`Pyramid::build`].
    pub fn new(texture: &Texture, options: &FelineOptions) -> Result<Self> {
        Self::with_progress(texture, options, no_progress())
    }

    /// [`Feline::new`], reporting the pyramid build's progress.
    ///
    /// # Errors
    /// As [`Feline::new`].
    pub fn with_progress(texture: &Texture, options: &FelineOptions, progress: Progress) -> Result<Self> {
        options.validate()?;
        let pyramid = Pyramid::build(texture, &options.pyramid, progress)?;
        Self::from_pyramid(Arc::new(pyramid), options)
    }

    /// The filter over an existing (possibly shared) pyramid; `options.pyramid` is not used.
    ///
    /// # Errors
    /// As [`FelineOptions::validate`].
    pub fn from_pyramid(pyramid: Arc<Pyramid>, options: &FelineOptions) -> Result<Self> {
        options.validate()?;
        Ok(Self {
            // The measure is unused: every probe's level comes from the ellipse.
            probes: Trilinear::from_pyramid(pyramid, LevelMeasure::LongestSide),
            options: *options,
        })
    }

    /// The pyramid read.
    pub fn pyramid(&self) -> &Arc<Pyramid> {
        self.probes.pyramid()
    }

    /// The options the filter was built with.
    pub fn options(&self) -> &FelineOptions {
        &self.options
    }

    /// The probe count, the probes' radius `b` and the major semi-axis `a`, in level-0 texels,
    /// for `footprint` (steps 1 and 2 above).
    pub fn probe_layout(&self, footprint: &Footprint) -> ProbeLayout {
        let l = layout(footprint, self.options.max_probes);
        ProbeLayout { count: l.count, major: l.major_squared.sqrt(), radius: l.radius_squared.sqrt() }
    }

    /// Bytes of the structure read: the whole pyramid, level 0 included (4/3 of the texture).
    pub fn structure_bytes(&self) -> usize {
        self.probes.structure_bytes()
    }
}

/// Where a Feline lookup puts its probes (see [`Feline::probe_layout`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProbeLayout {
    /// Number of probes, `1..=max_probes`.
    pub count: u32,
    /// The major semi-axis `a` in level-0 texels (infinite, as is `radius`, for non-finite
    /// footprints and for major axes beyond 1e9 texels).
    pub major: f32,
    /// The probes' radius `b` (the minor semi-axis, widened when the count was clamped).
    pub radius: f32,
}

/// Steps 1 and 2 of a lookup, with what step 4 needs.
#[derive(Clone, Copy, Debug)]
struct Layout {
    count: u32,
    /// `b²`, the probes' squared diameter in the level convention.
    radius_squared: f32,
    major_squared: f32,
    /// `(a − b)·dir`, the offset of the end probes (zero for one probe).
    half_line: (f32, f32),
    /// `1 − b/a`: the end probes' distance from the centre over `a`.
    spread: f32,
}

/// Steps 1 and 2 in f32, with no square root or division for a single probe.
///
/// `a² = λmax(J Jᵀ)` has no cancellation (both terms positive) and `a·b = |det J|` comes from
/// `J` itself (`det(J Jᵀ)` would cancel), so thin ellipses keep `b` to about
/// `1e-7 × anisotropy` relative. Major axes beyond 1e9 texels, and non-finite footprints, take
/// one probe of infinite radius: for any `max_probes ≤ 64` their probes' radius is beyond the
/// largest texture (`2a/65 > MAX_SIDE`), so all probes sit on the coarsest level anyway.
#[inline(always)]
fn layout(fp: &Footprint, max_probes: u32) -> Layout {
    const HUGE_AXIS_SQUARED: f32 = 1e18;
    let (ux, uy, vx, vy) = (fp.du_dx, fp.du_dy, fp.dv_dx, fp.dv_dy);
    let (m00, m01, m11) = (ux * ux + uy * uy, ux * vx + uy * vy, vx * vx + vy * vy);
    let d = m00 - m11;
    let r = (d * d + 4.0 * m01 * m01).sqrt();
    let a2 = 0.5 * (m00 + m11 + r);
    let det = (ux * vy - uy * vx).abs();
    let single = |radius_squared: f32, major_squared: f32| Layout {
        count: 1,
        radius_squared,
        major_squared,
        half_line: (0.0, 0.0),
        spread: 0.0,
    };
    if !(a2 < HUGE_AXIS_SQUARED && det.is_finite()) {
        // Huge or not finite (NaN included): both axes infinite, as documented on ProbeLayout.
        return single(f32::INFINITY, f32::INFINITY);
    }
    if a2 <= 0.0 {
        return single(0.0, a2); // a zero footprint: λ ≤ 0, bilinear at the centre
    }
    // One probe when round(2a/b − 1) = 1: 2a/b < 2.5, i.e. 16a⁴ < 25 det² (b = det/a).
    if 16.0 * a2 * a2 < 25.0 * det * det {
        return single(det * det / a2, a2);
    }
    let a = a2.sqrt();
    let max = max_probes as f32;
    let (count, b) = if det * (max + 1.0) <= 2.0 * a2 {
        // Too elongated (b(max + 1) ≤ 2a, or b = 0): widen the minor axis.
        (max_probes, 2.0 * a / (max + 1.0))
    } else {
        // 2.5 ≤ 2a/b = 2a²/det < max + 1; round half up.
        (((2.0 * a2 / det - 0.5) as u32).clamp(1, max_probes), det / a)
    };
    // The major direction: the eigenvector of a² with no cancellation, (a² − m11, m01) when
    // m00 ≥ m11, else (m01, a² − m00).
    let (x, y) = if d >= 0.0 { (0.5 * (r + d), m01) } else { (m01, 0.5 * (r - d)) };
    let n = (x * x + y * y).sqrt();
    let (cx, cy) = if n > 0.0 { (x / n, y / n) } else { (1.0, 0.0) };
    let half = a - b;
    Layout {
        count,
        radius_squared: b * b,
        major_squared: a2,
        half_line: (half * cx, half * cy),
        spread: half / a,
    }
}

/// `e^x` for `x ≤ 0` without libm (whose `expf` took about 7% of a lookup): `2^k · 2^f` with
/// `k` the integer nearest `x log2 e` (rounded by [`MAGIC`], put in the exponent bits) and `2^f`, `|f| ≤ ½`, from its
/// Taylor polynomial of degree 6; within 1e-6 relative for `x ≥ −8` and 5e-6 down to −87 (the
/// f32 rounding of `x log2 e`). 0 below −87 (near f32's least normal number), and for NaN.
///
/// With `FMA` the polynomial's steps are fused multiply-adds (for callers compiled with FMA;
/// half the latency), equal up to rounding.
#[inline(always)]
fn exp_neg<const FMA: bool>(x: f32) -> f32 {
    const LN2: f32 = std::f32::consts::LN_2;
    if x.is_nan() || x < -87.0 {
        return 0.0;
    }
    let t = x.min(0.0) * std::f32::consts::LOG2_E;
    let r = t + MAGIC;
    let k = r.to_bits() as i32 - MAGIC.to_bits() as i32;
    let f = t - (r - MAGIC);
    let y = f * LN2;
    const C: [f32; 7] = [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0, 1.0 / 720.0];
    let p = if FMA {
        C[..6].iter().rev().fold(C[6], |p, &c| p.mul_add(y, c))
    } else {
        C[0] + y * (C[1] + y * (C[2] + y * (C[3] + y * (C[4] + y * (C[5] + y * C[6])))))
    };
    p * f32::from_bits(((k + 127) as u32) << 23)
}

impl Filter for Feline {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        fp: &Footprint,
        _pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        #[cfg(target_arch = "x86_64")]
        if crate::filter::ewa::avx2_available() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.lookup_avx2(fp, probe) };
        }
        self.finish(&self.setup::<false>(fp), probe, pair)
    }

    #[inline]
    fn sample_pair<M: Mapping + ?Sized, P: Probe>(
        &self,
        a: (&Footprint, &Pixel<'_, M>),
        b: (&Footprint, &Pixel<'_, M>),
        probe: &mut P,
    ) -> (Rgba, Rgba) {
        #[cfg(target_arch = "x86_64")]
        if crate::filter::ewa::avx2_available() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.pair_avx2(a.0, b.0, probe) };
        }
        crate::filter::sample_each(self, a, b, probe)
    }
}

/// A lookup set up (steps 1 to 3 and its weights' ratio), before any texel is read.
#[derive(Clone, Copy)]
struct Setup<'a> {
    count: u32,
    /// The probes' levels `l` and `l + 1` (clamped to the pyramid) and the weight `f` of `l + 1`.
    levels: (&'a Texture, &'a Texture),
    f: f32,
    /// The centre in the levels' lanes `(u_l, v_l, u_{l+1}, v_{l+1})`.
    centre: Vec4,
    /// `(a − b)·dir/L` in the levels' lanes, `L = N − 1`: probe `j` (`j = −L, −L + 2, …, L`)
    /// is at `centre + j·lanes`.
    lanes: Vec4,
    /// `exp(−4β)`, `β = α(1 − b/a)²/L²` (see [`Feline::finish`]).
    half_step: f32,
}

impl Feline {
    /// Steps 1 to 3 of a lookup and its weights' ratio: the chain of square roots, divisions,
    /// logarithm and exponential that the probes wait for. With `FMA` its polynomials are in
    /// fused multiply-adds (for callers compiled with FMA).
    #[inline(always)]
    fn setup<const FMA: bool>(&self, fp: &Footprint) -> Setup<'_> {
        let probes = &self.probes;
        let Layout { count, radius_squared, half_line: (du, dv), spread, .. } =
            layout(fp, self.options.max_probes);
        // One level for all probes: the one where b is a texel.
        let (l, f) = probes.probe_level::<FMA>(radius_squared);
        let centre = probes.probe_lanes(l, fp.u, fp.v);
        let pyramid = probes.pyramid();
        let levels = (pyramid.level(l), pyramid.level((l + 1).min(pyramid.len() - 1)));
        let (lanes, half_step) = if count == 1 {
            (Vec4::ZERO, 1.0)
        } else {
            // Probes at centre + t·(a − b)·dir with t = j/L, weighted by exp(−α (d/a)²) with
            // d/a = |t|·(1 − b/a) = |j|·(1 − b/a)/L.
            let inverse = 1.0 / (count - 1) as f32;
            let beta = self.options.alpha * spread * spread * (inverse * inverse);
            (probes.probe_scale(l) * Vec4::new(du, dv, du, dv) * inverse, exp_neg::<FMA>(-4.0 * beta))
        };
        Setup { count, levels, f, centre, lanes, half_step }
    }

    /// Steps 4 and 5 of the lookup `s`, its symmetric probes read two at a time by `pair` (the
    /// sum of the two probes' trilinear values, as [`pair`] gives it, reporting their reads and
    /// multiplies).
    #[inline(always)]
    fn finish<P: Probe>(
        &self,
        s: &Setup<'_>,
        probe: &mut P,
        mut pair: impl FnMut((&Texture, &Texture), f32, Vec4, Vec4, &mut P) -> Rgba,
    ) -> Rgba {
        let Setup { count, levels, f, centre, lanes, half_step } = *s;
        if count == 1 {
            return trilinear_between(levels, f, centre, probe);
        }
        // The weights relative to the innermost probe's (so they cannot all underflow), from the
        // centre out: w(j) = exp(−β(j² − j0²)), each step j → j + 2 multiplies by
        // ρ = exp(−4β(j + 1)), and ρ itself by exp(−8β): one exp per lookup.
        let (j0, pairs) = (((count - 1) & 1) as f32, count / 2);
        let step = half_step * half_step;
        let mut ratio = if j0 == 0.0 { half_step } else { step };
        let (mut w, mut j) = (1.0, j0);
        let (mut sum, mut total) = (Rgba::ZERO, 0.0);
        if count & 1 == 1 {
            // The centre probe (j = 0), then pairs from j = 2.
            sum = trilinear_between(levels, f, centre, probe);
            total = 1.0;
            w *= ratio;
            ratio *= step;
            j = 2.0;
        }
        for _ in 0..pairs {
            let offset = lanes * j;
            sum += pair(levels, f, centre + offset, centre - offset, probe) * w;
            total += 2.0 * w;
            w *= ratio;
            ratio *= step;
            j += 2.0;
        }
        // One weight multiply per symmetric pair (the centre's weight is 1) and the
        // normalization.
        probe.multiplies(pairs + 1);
        sum * (1.0 / total)
    }

    /// One lookup compiled for AVX2 and FMA, its pairs of probes read by [`avx2::pair`].
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn lookup_avx2<P: Probe>(&self, fp: &Footprint, probe: &mut P) -> Rgba {
        // SAFETY: the CPU has AVX2 and FMA.
        self.finish(&self.setup::<true>(fp), probe, |levels, f, plus, minus, probe| unsafe {
            avx2::pair(levels, f, plus, minus, probe)
        })
    }

    /// [`Self::lookup_avx2`] on `a` then `b`, each followed by `probe.end_lookup()`, both set
    /// up before either reads: a set-up is a chain of dependent steps the probes wait for,
    /// and two chains side by side overlap (as `ewa-mip`'s pairs). The same values and counts
    /// as two calls.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn pair_avx2<P: Probe>(&self, a: &Footprint, b: &Footprint, probe: &mut P) -> (Rgba, Rgba) {
        let (sa, sb) = (self.setup::<true>(a), self.setup::<true>(b));
        let read = |s: &Setup<'_>, probe: &mut P| {
            // SAFETY: the CPU has AVX2 and FMA.
            let value = self.finish(s, probe, |levels, f, plus, minus, probe| unsafe {
                avx2::pair(levels, f, plus, minus, probe)
            });
            probe.end_lookup();
            value
        };
        let va = read(&sa, probe);
        (va, read(&sb, probe))
    }
}

/// The trilinear values of two probes at lanes `plus` and `minus` ([`trilinear_between`]'s),
/// summed: 16 reads and 14 multiplies, 8 and 6 when `f` is 0.
#[inline(always)]
fn pair<P: Probe>(levels: (&Texture, &Texture), f: f32, plus: Vec4, minus: Vec4, probe: &mut P) -> Rgba {
    trilinear_between(levels, f, plus, probe) + trilinear_between(levels, f, minus, probe)
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use glam::Vec4;

    use crate::filter::mip::{LIMIT, MAGIC};
    use crate::probe::Probe;
    use crate::texture::{Rgba, Texture};

    /// [`super::pair`] in eight lanes, both probes' both levels at once: the same split into
    /// texel indices and fractions ([`crate::filter::mip::bilinear_split`]), each block's four
    /// bilinear weights times its level's (`1 − f` and `f`), and the 16 texels summed two at a
    /// time (a probe's block in each half of a 256-bit register), so each corner costs a load,
    /// an insert and one FMA for both probes. Blocks not inside their level (near an edge, any
    /// wrap mode) go through [`super::pair`]. The same texels, reads and multiplies as it; the
    /// value up to f32 rounding (the level blend `c0(1 − f) + c1 f` instead of
    /// `c0 + (c1 − c0) f`).
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[inline(always)]
    pub(super) unsafe fn pair<P: Probe>(
        (fine, coarse): (&Texture, &Texture),
        f: f32,
        plus: Vec4,
        minus: Vec4,
        probe: &mut P,
    ) -> Rgba {
        let two = f != 0.0;
        let (fine_image, coarse_image) = (fine.image(), coarse.image());
        let (fw, fh) = (fine_image.width() as i32, fine_image.height() as i32);
        let (cw, ch) = (coarse_image.width() as i32, coarse_image.height() as i32);
        // Lanes (u_l, v_l, u_{l+1}, v_{l+1}) of `plus`, then of `minus`.
        let x = _mm256_set_m128(minus.into(), plus.into());
        let x = _mm256_min_ps(_mm256_max_ps(x, _mm256_set1_ps(-LIMIT)), _mm256_set1_ps(LIMIT));
        let magic = _mm256_set1_ps(MAGIC);
        let r = _mm256_add_ps(_mm256_sub_ps(x, _mm256_set1_ps(1.0)), magic);
        let ints = _mm256_sub_epi32(_mm256_castps_si256(r), _mm256_castps_si256(magic));
        let a = _mm256_sub_ps(_mm256_sub_ps(x, _mm256_set1_ps(0.5)), _mm256_sub_ps(r, magic));
        // A block at (i, j) is inside when i < W − 1 and j < H − 1 as unsigned numbers (none
        // is when a side is one texel): signed compares with the sign bits flipped.
        let sign = _mm256_set1_epi32(i32::MIN);
        let last = _mm256_setr_epi32(fw - 1, fh - 1, cw - 1, ch - 1, fw - 1, fh - 1, cw - 1, ch - 1);
        let inside = _mm256_cmpgt_epi32(_mm256_xor_si256(last, sign), _mm256_xor_si256(ints, sign));
        let needed = if two { 0xff } else { 0x33 };
        if _mm256_movemask_ps(_mm256_castsi256_ps(inside)) & needed != needed {
            return super::pair((fine, coarse), f, plus, minus, probe);
        }
        probe.texel_reads(if two { 16 } else { 8 });
        probe.multiplies(if two { 14 } else { 6 });
        let mut k = [0i32; 8];
        _mm256_storeu_si256(k.as_mut_ptr().cast::<__m256i>(), ints);
        // Per half: (1 − a, a, 1 − b, b) of the fine level, then of the coarse one; a block's
        // weights (t00, t10, t01, t11) are (1 − a, a, 1 − a, a)·(1 − b, 1 − b, b, b).
        let a0 = _mm256_sub_ps(_mm256_set1_ps(1.0), a);
        let (lo, hi) = (_mm256_unpacklo_ps(a0, a), _mm256_unpackhi_ps(a0, a));
        // SAFETY (all): the blocks are inside their levels (checked above).
        let fine_blocks =
            |weights| unsafe { blocks(fine_image.texels(), fw, (k[0], k[1], k[4], k[5]), weights) };
        let sum = if two {
            let wf = _mm256_mul_ps(bilinear(lo), _mm256_set1_ps(1.0 - f));
            let wc = _mm256_mul_ps(bilinear(hi), _mm256_set1_ps(f));
            let coarse_blocks = unsafe { blocks(coarse_image.texels(), cw, (k[2], k[3], k[6], k[7]), wc) };
            _mm256_add_ps(fine_blocks(wf), coarse_blocks)
        } else {
            fine_blocks(bilinear(lo))
        };
        let halves = _mm_add_ps(_mm256_castps256_ps128(sum), _mm256_extractf128_ps::<1>(sum));
        Vec4::from(halves)
    }

    /// Two blocks' bilinear weights from their lanes `(1 − a, a, 1 − b, b)`, one block a half:
    /// `(1 − a, a, 1 − a, a)·(1 − b, 1 − b, b, b)`, the weights of texels `t00, t10, t01, t11`.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn bilinear(ab: __m256) -> __m256 {
        _mm256_mul_ps(_mm256_permute_ps::<0b01_00_01_00>(ab), _mm256_permute_ps::<0b11_11_10_10>(ab))
    }

    /// Two blocks of a level `w` texels wide, at `(ip, jp)` (the low half) and `(im, jm)` (the
    /// high half), weighted by `weights` (as [`bilinear`] lays them out), summed per half.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA; both blocks are inside the level (`0 ≤ i < W − 1`,
    /// `0 ≤ j < H − 1`), so the texels `k`, `k + 1`, `k + W` and `k + W + 1` are in `texels`.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn blocks(
        texels: &[Rgba],
        w: i32,
        (ip, jp, im, jm): (i32, i32, i32, i32),
        weights: __m256,
    ) -> __m256 {
        let base = texels.as_ptr().cast::<f32>();
        // SAFETY (all): the blocks are inside the level.
        let (p, m) = unsafe { (base.add(4 * (jp * w + ip) as usize), base.add(4 * (jm * w + im) as usize)) };
        let row = 4 * w as usize;
        let corner = |offset: usize| unsafe { _mm256_loadu2_m128(m.add(offset), p.add(offset)) };
        let s = _mm256_mul_ps(_mm256_permute_ps::<0b00_00_00_00>(weights), corner(0));
        let s = _mm256_fmadd_ps(_mm256_permute_ps::<0b01_01_01_01>(weights), corner(4), s);
        let s = _mm256_fmadd_ps(_mm256_permute_ps::<0b10_10_10_10>(weights), corner(row), s);
        _mm256_fmadd_ps(_mm256_permute_ps::<0b11_11_11_11>(weights), corner(row + 4), s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fp(ux: f32, uy: f32, vx: f32, vy: f32) -> Footprint {
        Footprint { u: 10.0, v: 10.0, du_dx: ux, du_dy: uy, dv_dx: vx, dv_dy: vy }
    }

    #[test]
    fn probe_count_follows_the_anisotropy_and_is_clamped() {
        // a/b = 1 → 1 probe; a/b = 3 → round(5) = 5; a/b = 1.25 → round(1.5) = 2.
        for (a, want) in [(1.0, 1), (3.0, 5), (1.25, 2), (1.2, 1), (8.5, 16)] {
            let l = layout(&fp(a, 0.0, 0.0, 1.0), 16);
            assert_eq!(l.count, want, "a/b = {a}");
            assert!((l.radius_squared - 1.0).abs() < 1e-6 && (l.major_squared - a * a).abs() < 1e-5, "{l:?}");
            if want > 1 {
                assert!((l.half_line.0 - (a - 1.0)).abs() < 1e-6 && l.half_line.1 == 0.0, "{l:?}");
                assert!((l.spread - (1.0 - 1.0 / a)).abs() < 1e-6);
            }
        }
        // Past (max + 1)/2 the minor axis widens to 2a/(max + 1).
        let l = layout(&fp(40.0, 0.0, 0.0, 1.0), 16);
        assert_eq!(l.count, 16);
        assert!((l.radius_squared.sqrt() - 80.0 / 17.0).abs() < 1e-5, "{l:?}");
        // The direction is the major axis: a 45° ellipse of semi-axes 3 and 1.
        let (c, s) = (0.5f32.sqrt(), 0.5f32.sqrt());
        let l = layout(&fp(3.0 * c, -s, 3.0 * s, c), 16);
        assert_eq!(l.count, 5);
        assert!((l.half_line.0 - 2.0 * c).abs() < 1e-5 && (l.half_line.1 - 2.0 * s).abs() < 1e-5, "{l:?}");
        // Degenerate and non-finite footprints are total.
        assert_eq!(layout(&fp(0.0, 0.0, 0.0, 0.0), 16).count, 1);
        assert_eq!(layout(&fp(0.0, 0.0, 0.0, 0.0), 16).radius_squared, 0.0);
        assert_eq!(layout(&fp(3.0, 0.0, 0.0, 0.0), 16).count, 16);
        assert_eq!(layout(&fp(f32::NAN, 0.0, 0.0, 1.0), 16).radius_squared, f32::INFINITY);
        assert_eq!(layout(&fp(f32::INFINITY, 0.0, 0.0, 1.0), 16).radius_squared, f32::INFINITY);
        assert_eq!(layout(&fp(f32::MAX, f32::MAX, f32::MAX, f32::MAX), 16).count, 1);
        assert_eq!(layout(&fp(1e10, 0.0, 0.0, 1.0), 16).radius_squared, f32::INFINITY);
        // ... and report both axes infinite, as ProbeLayout documents (NaN and huge alike).
        for f in [
            fp(f32::NAN, 0.0, 0.0, 1.0),
            fp(1.0, f32::NAN, 0.0, 1.0),
            fp(f32::INFINITY, 0.0, 0.0, 1.0),
            fp(1e10, 0.0, 0.0, 1.0),
            fp(f32::MAX, f32::MAX, f32::MAX, f32::MAX),
        ] {
            let l = layout(&f, 16);
            assert!(l.major_squared == f32::INFINITY && l.radius_squared == f32::INFINITY, "{f:?}: {l:?}");
        }
    }

    /// The weights' exponential follows the exact one within its stated accuracy over its
    /// range and is 0 past it.
    #[test]
    fn exp_neg_follows_libm() {
        fn check<const FMA: bool>() {
            let mut worst = [0.0f64; 2];
            for k in 0..=200_000 {
                let x = -87.0 * k as f32 / 200_000.0;
                let want = f64::from(x).exp();
                let error = (f64::from(exp_neg::<FMA>(x)) - want).abs() / want;
                let near = usize::from(x >= -8.0);
                worst[near] = worst[near].max(error);
            }
            assert!(worst[1] < 1e-6 && worst[0] < 5e-6, "FMA {FMA}: {worst:?}");
            assert_eq!(exp_neg::<FMA>(0.0), 1.0);
            assert_eq!(exp_neg::<FMA>(-88.0), 0.0);
            assert_eq!(exp_neg::<FMA>(f32::NEG_INFINITY), 0.0);
            assert_eq!(exp_neg::<FMA>(f32::NAN), 0.0);
        }
        check::<false>();
        check::<true>();
    }

    /// The AVX2 lookups (one, and two interleaved) equal the portable one: the same reads and
    /// multiplies, the values up to f32 rounding, for every wrap mode, probes across the edges
    /// and levels down to 1×1.
    #[test]
    fn the_avx2_lookups_equal_the_portable_one() {
        #[cfg(target_arch = "x86_64")]
        {
            use crate::filter::ewa::uniform;
            use crate::probe::CountingProbe;
            use crate::texture::{Wrap, WrapMode};
            if !crate::filter::ewa::avx2_available() {
                eprintln!("no AVX2 and FMA: the portable lookup alone");
                return;
            }
            let image = crate::Image::from_fn(90, 70, |i, j| {
                Vec4::new(((i / 3 + j / 4) % 2) as f32, (i % 7) as f32 / 7.0, (j % 5) as f32 / 5.0, 1.0)
            })
            .unwrap();
            let mut next = uniform(5);
            let mut footprint = || {
                // Scales from 0.2 (magnified) to 200 texels a pixel (past the coarsest level),
                // stretched up to 40:1 (past the probes' clamp).
                let scale = 0.2 * 1000f64.powf(next());
                let stretch = 40f64.powf(next());
                let angle = std::f64::consts::PI * next();
                let (a, b) = (scale * stretch.sqrt(), scale / stretch.sqrt());
                let (u, v) = (-30.0 + 150.0 * next(), -30.0 + 130.0 * next());
                let (c, s) = (angle.cos(), angle.sin());
                Footprint::from_f64(u, v, [[a * c, -b * s], [a * s, b * c]])
            };
            for wrap in Wrap::ALL {
                let texture =
                    Texture::new(image.clone(), WrapMode::uniform(wrap).with_border(Rgba::splat(0.5)));
                let f = Feline::new(&texture, &FelineOptions::default()).unwrap();
                let (mut portable, mut one, mut two) =
                    (CountingProbe::new(), CountingProbe::new(), CountingProbe::new());
                for _ in 0..1500 {
                    let (a, b) = (footprint(), footprint());
                    let want = [a, b].map(|fp| {
                        let value = f.finish(&f.setup::<false>(&fp), &mut portable, pair);
                        portable.end_lookup();
                        value
                    });
                    // SAFETY (both): the CPU has AVX2 and FMA.
                    let singles = [a, b].map(|fp| {
                        let value = unsafe { f.lookup_avx2(&fp, &mut one) };
                        one.end_lookup();
                        value
                    });
                    let (va, vb) = unsafe { f.pair_avx2(&a, &b, &mut two) };
                    assert_eq!(singles, [va, vb], "{wrap}: {a:?} {b:?}");
                    for (got, want) in singles.iter().zip(want) {
                        assert!((*got - want).abs().max_element() <= 1e-5, "{wrap}: {got} vs {want}");
                    }
                }
                let counts = |p: &CountingProbe| (p.lookups, p.texel_reads, p.max_texel_reads, p.multiplies);
                assert_eq!(counts(&one), counts(&portable), "{wrap}");
                assert_eq!(counts(&two), counts(&portable), "{wrap}");
                assert_eq!(portable.lookups, 3000);
            }
        }
    }

    #[test]
    fn options_are_validated() {
        let ok = FelineOptions::default();
        assert!(ok.validate().is_ok());
        for (o, name) in [
            (FelineOptions { max_probes: 0, ..ok }, "max_probes:"),
            (FelineOptions { max_probes: 65, ..ok }, "max_probes:"),
            (FelineOptions { alpha: 0.0, ..ok }, "alpha:"),
            (FelineOptions { alpha: f32::NAN, ..ok }, "alpha:"),
        ] {
            let err = o.validate().unwrap_err().to_string();
            assert!(err.starts_with(name), "{err}");
        }
    }
}
