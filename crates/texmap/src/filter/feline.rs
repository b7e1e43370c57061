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
/// several (a recurrence gives the rest).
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
#[inline(always)]
fn exp_neg(x: f32) -> f32 {
    const LN2: f32 = std::f32::consts::LN_2;
    if x.is_nan() || x < -87.0 {
        return 0.0;
    }
    let t = x.min(0.0) * std::f32::consts::LOG2_E;
    let r = t + MAGIC;
    let k = r.to_bits() as i32 - MAGIC.to_bits() as i32;
    let f = t - (r - MAGIC);
    let y = f * LN2;
    let p = 1.0
        + y * (1.0 + y * (0.5 + y * (1.0 / 6.0 + y * (1.0 / 24.0 + y * (1.0 / 120.0 + y * (1.0 / 720.0))))));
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
        let probes = &self.probes;
        let Layout { count, radius_squared, half_line: (du, dv), spread, .. } =
            layout(fp, self.options.max_probes);
        // One level for all probes: the one where b is a texel.
        let (l, f) = probes.probe_level(radius_squared);
        let centre = probes.probe_lanes(l, fp.u, fp.v);
        let pyramid = probes.pyramid();
        let levels = (pyramid.level(l), pyramid.level((l + 1).min(pyramid.len() - 1)));
        if count == 1 {
            return trilinear_between(levels, f, centre, probe);
        }
        // Probes at centre + t·(a − b)·dir with t = j/L, L = N − 1 and j = −L, −L + 2, …, L,
        // weighted by exp(−α (d/a)²) with d/a = |t|·(1 − b/a).
        let lanes = probes.probe_scale(l) * Vec4::new(du, dv, du, dv) * (1.0 / (count - 1) as f32);
        // The weights relative to the innermost probe's (so they cannot all underflow), from the
        // centre out: with β = α(1 − b/a)²/L², w(j) = exp(−β(j² − j0²)), each step j → j + 2
        // multiplies by ρ = exp(−4β(j + 1)), and ρ itself by exp(−8β): one exp per lookup.
        let beta = self.options.alpha * spread * spread / ((count - 1) * (count - 1)) as f32;
        let (j0, pairs) = (((count - 1) & 1) as f32, count / 2);
        let half_step = exp_neg(-4.0 * beta);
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
            let pair = trilinear_between(levels, f, centre + lanes * j, probe)
                + trilinear_between(levels, f, centre - lanes * j, probe);
            sum += pair * w;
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
        let mut worst = [0.0f64; 2];
        for k in 0..=200_000 {
            let x = -87.0 * k as f32 / 200_000.0;
            let want = f64::from(x).exp();
            let error = (f64::from(exp_neg(x)) - want).abs() / want;
            let near = usize::from(x >= -8.0);
            worst[near] = worst[near].max(error);
        }
        assert!(worst[1] < 1e-6 && worst[0] < 5e-6, "{worst:?}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(-88.0), 0.0);
        assert_eq!(exp_neg(f32::NEG_INFINITY), 0.0);
        assert_eq!(exp_neg(f32::NAN), 0.0);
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
