//! Supersampling (survey, "Aliasing"; ALGORITHMS.md §8): samples spread over each pixel, each
//! mapped exactly through the mapping, reconstructed bilinearly at level 0 and weighted by a
//! pixel filter. Uniform grids, jittered grids (Cook 1986) and adaptive batches of jittered
//! grids (Lee, Redner & Uselton 1985).

use std::fmt;
use std::str::FromStr;

use glam::{DVec2, DVec4, Vec4};

use crate::error::{Error, Result};
use crate::filter::direct::wrap_period;
use crate::filter::mip::{bilerp, bilinear_split};
use crate::filter::random::PixelRng;
use crate::filter::{Filter, Pixel};
use crate::kernel::{Kernel, KernelTable, TableIndex};
use crate::mapping::{Footprint, Mapping};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// The random stream of supersampling's jitter (distinct from other filters' streams).
const STREAM: u32 = 0x5353;

/// The largest [`SupersampleOptions::n`].
const MAX_N: u32 = 64;

/// The largest [`SupersampleOptions::max_samples`].
const MAX_SAMPLES: u32 = 1 << 16;

/// Fallback bound for kernels with negative lobes: when the signed weight sum is below this
/// fraction of the sum of `|w|` (so the signed normalization would amplify by more than 8),
/// the lookup returns `Σ|w|c / Σ|w|` instead: a different filter (the kernel's absolute value,
/// all positive, with no sharpening), so the result jumps as the fraction crosses ⅛.
const MIN_SIGNED_FRACTION: f64 = 0.125;

/// Where the samples of a pixel go.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SamplePattern {
    /// Cell centres of an `n × n` grid: deterministic, but texture detail beyond `n` times the
    /// pixel's Nyquist rate aliases into coherent moiré.
    Uniform,
    /// One uniformly random point per cell of the `n × n` grid (stratified; Cook 1986): the
    /// same cost as uniform, aliasing becomes noise.
    #[default]
    Jittered,
    /// Batches of `n × n` jittered samples until the estimated standard error of the mean falls
    /// under [`SupersampleOptions::threshold`] or [`SupersampleOptions::max_samples`] is
    /// reached (Lee, Redner & Uselton 1985).
    Adaptive,
}

impl SamplePattern {
    /// All patterns, in the documented order.
    pub const ALL: [SamplePattern; 3] =
        [SamplePattern::Uniform, SamplePattern::Jittered, SamplePattern::Adaptive];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            SamplePattern::Uniform => "uniform",
            SamplePattern::Jittered => "jittered",
            SamplePattern::Adaptive => "adaptive",
        }
    }
}

impl fmt::Display for SamplePattern {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SamplePattern {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        SamplePattern::ALL.into_iter().find(|p| p.name() == s).ok_or_else(|| {
            let names: Vec<&str> = SamplePattern::ALL.iter().map(|p| p.name()).collect();
            Error::invalid("pattern", format!("unknown pattern {s:?}; valid patterns: {}", names.join(", ")))
        })
    }
}

/// Options of [`Supersample`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupersampleOptions {
    /// Where the samples go (`SamplePattern` parses `uniform`, `jittered`, `adaptive`);
    /// `jittered` by default: it costs what the uniform grid costs and turns the coherent moiré
    /// that a grid leaves beyond `n` times the Nyquist rate into noise (Cook 1986), while the
    /// adaptive pattern's cost varies per pixel.
    pub pattern: SamplePattern,
    /// Samples per pixel side: `n × n` per batch, `1..=64` (4).
    pub n: u32,
    /// The pixel filter, in pixels around the pixel centre: samples cover `[−R, R]²` with `R`
    /// the kernel's radius, weights `k(dx)·k(dy)`; the box (the pixel's square) by default.
    pub kernel: Kernel,
    /// Adaptive only: stop when the estimated standard error of the mean, `s/√n`, is at most
    /// this in every channel (linear premultiplied units; 0.01).
    pub threshold: f32,
    /// Adaptive only: the most samples (bilinear lookups) one pixel takes, in whole batches of
    /// `n²`: at least `n²`, at most 65 536 (256 = 16 batches of the default 4×4).
    pub max_samples: u32,
    /// Seed of the jitter (0); the pattern of pixel `(x, y)` depends only on `(x, y)` and this.
    pub seed: u64,
}

impl Default for SupersampleOptions {
    fn default() -> Self {
        Self {
            pattern: SamplePattern::Jittered,
            n: 4,
            kernel: Kernel::Box,
            threshold: 0.01,
            max_samples: 256,
            seed: 0,
        }
    }
}

impl SupersampleOptions {
    /// Check every option's range.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming the first option out of range.
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_N).contains(&self.n) {
            return Err(Error::invalid("n", format!("{} is outside 1..={MAX_N}", self.n)));
        }
        self.kernel.validate()?;
        let t = self.threshold;
        if !(t >= 0.0 && t.is_finite()) {
            return Err(Error::invalid("threshold", format!("{t} must be a finite number ≥ 0")));
        }
        if !(1..=MAX_SAMPLES).contains(&self.max_samples) {
            return Err(Error::invalid(
                "max_samples",
                format!("{} is outside 1..={MAX_SAMPLES}", self.max_samples),
            ));
        }
        let batch = self.n * self.n;
        if self.pattern == SamplePattern::Adaptive && self.max_samples < batch {
            return Err(Error::invalid(
                "max_samples",
                format!("{} is less than one batch of n² = {batch} samples", self.max_samples),
            ));
        }
        Ok(())
    }
}

/// Supersampling: samples over the pixel, each mapped exactly and reconstructed bilinearly at
/// level 0, weighted by a pixel filter (survey, "Aliasing"; ALGORITHMS.md §8).
///
/// Sample `(i, j)` of an `n × n` batch lies at screen point `(x + ½ + dx, y + ½ + dy)` with
/// `dx = −R + (i + ξ)·2R/n` (and `dy` likewise), `R` the kernel's radius in pixels and
/// `ξ = ½` (uniform) or uniform random in `[0, 1)` (the crate's per-pixel generator seeded by
/// `(x, y)` and [`SupersampleOptions::seed`], so the image is the same for any thread count).
/// Each point is mapped through [`Mapping::texture_point`] (not the footprint's tangent
/// approximation), read bilinearly in the texture (level-0 texel coordinates, centres at
/// `+0.5`, the texture's wrap modes), and weighted by `k(dx)·k(dy)` (tabulated, within 2e-5 of
/// the kernel). The result is the weighted sum over the weight sum. Points with no pre-image
/// (past the horizon, behind the eye) or a non-finite one contribute the texture's border
/// colour with their weight. For kernels with negative lobes, when the signed weight sum falls
/// below ⅛ of the sum of `|w|` (a gain above 8) the result is `Σ|w|c / Σ|w|` instead: the
/// all-positive filter `|k(dx)·k(dy)|`, a different (blurrier, not sharpening) filter, so the
/// value jumps where a pixel's samples cross the threshold. If every weight is zero the plain
/// mean is returned.
///
/// Adaptive sampling takes batches of `n × n` jittered samples. After each batch it estimates
/// the variance of the weighted mean per channel,
/// `V = n/(n−1) · Σ w_i²(c_i − μ)² / (Σ w_i)²` (`s²/n` for equal weights), and stops when
/// `V ≤ T²` in every channel ([`SupersampleOptions::threshold`] `= T`), or when another batch
/// would exceed [`SupersampleOptions::max_samples`]. At least two samples are needed for an
/// estimate. The estimate ignores the stratification, so it is conservative (stratified
/// samples vary less than independent ones).
///
/// Cost per sample: one mapping evaluation, 4 texel reads and 4 multiplies (3 for the
/// bilinear lerps, 1 for the weight); +1 multiply for kernels with negative lobes (the `|w|`
/// sum) and +1 for adaptive (the variance sum). Points with no pre-image read nothing.
/// Uniform and jittered: `n²` samples; adaptive: `n²` to `⌊max_samples/n²⌋·n²`. Independent
/// of the footprint: texture detail beyond `n` times the pixel's Nyquist rate is not
/// filtered out (uniform aliases, jittered and adaptive turn it into noise).
#[derive(Debug)]
pub struct Supersample<'t> {
    texture: &'t Texture,
    options: SupersampleOptions,
    /// `k(|x|/R)`, indexed by distance.
    weights: KernelTable,
    /// The kernel's radius in pixels.
    radius: f64,
    /// True when the kernel has negative lobes.
    signed: bool,
    /// Bilinear reconstruction at level 0.
    level0: Level0<'t>,
    /// Batches per lookup: 1, or the most an adaptive lookup may take.
    max_batches: u32,
}

impl<'t> Supersample<'t> {
    /// The largest [`SupersampleOptions::n`] accepted.
    pub const MAX_N: u32 = MAX_N;
    /// The largest [`SupersampleOptions::max_samples`] accepted.
    pub const MAX_SAMPLES: u32 = MAX_SAMPLES;

    /// The filter over `texture`.
    ///
    /// # Errors
    /// As [`SupersampleOptions::validate`].
    pub fn new(texture: &'t Texture, options: &SupersampleOptions) -> Result<Self> {
        options.validate()?;
        let max_batches = match options.pattern {
            SamplePattern::Adaptive => options.max_samples / (options.n * options.n),
            SamplePattern::Uniform | SamplePattern::Jittered => 1,
        };
        Ok(Self {
            texture,
            options: *options,
            weights: KernelTable::new(options.kernel, TableIndex::Distance),
            radius: options.kernel.radius(),
            signed: !options.kernel.is_nonnegative(),
            level0: Level0::new(texture),
            max_batches,
        })
    }

    /// The options the filter was built with.
    pub fn options(&self) -> &SupersampleOptions {
        &self.options
    }

    /// The most samples one lookup takes: `n²`, or `⌊max_samples/n²⌋·n²` for adaptive.
    pub fn max_samples_per_lookup(&self) -> u32 {
        self.max_batches * self.options.n * self.options.n
    }

    /// Bytes of the data read: the texture.
    pub fn structure_bytes(&self) -> usize {
        self.texture.image().memory_bytes()
    }

    /// One batch of `n × n` samples of `pixel` into `acc`, cell offsets from `jitter`.
    #[inline]
    fn batch<M: Mapping + ?Sized, P: Probe>(
        &self,
        pixel: &Pixel<'_, M>,
        mut jitter: impl FnMut() -> f64,
        acc: &mut Accumulator,
        probe: &mut P,
    ) {
        let n = self.options.n;
        let (r, cell) = (self.radius, 2.0 * self.radius / f64::from(n));
        let inv_r = (1.0 / r) as f32;
        let (cx, cy) = (f64::from(pixel.x) + 0.5, f64::from(pixel.y) + 0.5);
        let border = self.texture.wrap().border;
        for j in 0..n {
            for i in 0..n {
                let dx = -r + (f64::from(i) + jitter()) * cell;
                let dy = -r + (f64::from(j) + jitter()) * cell;
                let w = self.weights.at(dx.abs() as f32 * inv_r) * self.weights.at(dy.abs() as f32 * inv_r);
                let colour = match pixel.mapping.texture_point(cx + dx, cy + dy) {
                    Some(p) if p.is_finite() => self.level0.bilinear(p, probe),
                    _ => border,
                };
                acc.add(f64::from(w), colour, probe);
            }
        }
    }
}

impl Filter for Supersample<'_> {
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        _fp: &Footprint,
        pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        let options = &self.options;
        let mut acc = Accumulator::new(self.signed, options.pattern == SamplePattern::Adaptive);
        match options.pattern {
            SamplePattern::Uniform => self.batch(pixel, || 0.5, &mut acc, probe),
            SamplePattern::Jittered => {
                let mut rng = PixelRng::new(pixel.x, pixel.y, STREAM, options.seed);
                self.batch(pixel, || rng.next_f64(), &mut acc, probe);
            }
            SamplePattern::Adaptive => {
                let mut rng = PixelRng::new(pixel.x, pixel.y, STREAM, options.seed);
                let t2 = f64::from(options.threshold) * f64::from(options.threshold);
                for _ in 0..self.max_batches {
                    self.batch(pixel, || rng.next_f64(), &mut acc, probe);
                    // Stop once the standard error is small in every channel (NaN continues).
                    if acc.variance_of_mean().max_element() <= t2 {
                        break;
                    }
                }
            }
        }
        acc.mean()
    }
}

/// Weighted sums of one lookup's samples, in f64 (a constant stays constant to rounding of
/// the final division, and the variance does not cancel).
struct Accumulator {
    signed: bool,
    track_variance: bool,
    count: u32,
    sum_w: f64,
    sum_wc: DVec4,
    sum_abs_w: f64,
    sum_abs_wc: DVec4,
    sum_c: DVec4,
    /// The first sample: the variance sums are of `d = c − shift`, which keeps them small.
    shift: DVec4,
    sum_w2: f64,
    sum_w2d: DVec4,
    sum_w2d2: DVec4,
}

impl Accumulator {
    fn new(signed: bool, track_variance: bool) -> Self {
        Self {
            signed,
            track_variance,
            count: 0,
            sum_w: 0.0,
            sum_wc: DVec4::ZERO,
            sum_abs_w: 0.0,
            sum_abs_wc: DVec4::ZERO,
            sum_c: DVec4::ZERO,
            shift: DVec4::ZERO,
            sum_w2: 0.0,
            sum_w2d: DVec4::ZERO,
            sum_w2d2: DVec4::ZERO,
        }
    }

    /// Add sample `c` with weight `w`, counting its weight multiplies.
    #[inline(always)]
    fn add<P: Probe>(&mut self, w: f64, c: Rgba, probe: &mut P) {
        let c = c.as_dvec4();
        probe.multiplies(1 + u32::from(self.signed) + u32::from(self.track_variance));
        self.count += 1;
        self.sum_w += w;
        self.sum_wc += c * w;
        self.sum_c += c;
        if self.signed {
            self.sum_abs_w += w.abs();
            self.sum_abs_wc += c * w.abs();
        }
        if self.track_variance {
            if self.count == 1 {
                self.shift = c;
            }
            let (d, w2) = (c - self.shift, w * w);
            self.sum_w2 += w2;
            self.sum_w2d += d * w2;
            self.sum_w2d2 += d * d * w2;
        }
    }

    /// The estimated variance of the weighted mean per channel,
    /// `n/(n−1)·Σ w²(c − μ)²/(Σ w)²`; infinite with fewer than two samples.
    fn variance_of_mean(&self) -> DVec4 {
        if self.count < 2 {
            return DVec4::INFINITY;
        }
        let n = f64::from(self.count);
        let mu = self.sum_wc / self.sum_w - self.shift;
        // Σ w²(d − μ)² = Σ w²d² − 2μ Σ w²d + μ² Σ w², never negative.
        let spread = (self.sum_w2d2 - 2.0 * mu * self.sum_w2d + mu * mu * self.sum_w2).max(DVec4::ZERO);
        spread / (self.sum_w * self.sum_w) * (n / (n - 1.0))
    }

    /// The normalized result: `Σwc/Σw`, or, for signed kernels with `|Σw| < ⅛ Σ|w|`, the
    /// different all-positive filter `Σ|w|c/Σ|w|` (discontinuous at the threshold), or the
    /// plain mean when the weights sum to zero (see [`Supersample`]).
    fn mean(&self) -> Rgba {
        let sum_abs_w = if self.signed { self.sum_abs_w } else { self.sum_w };
        let mean = if sum_abs_w <= 0.0 || sum_abs_w.is_nan() {
            self.sum_c / f64::from(self.count.max(1))
        } else if self.signed && self.sum_w.abs() < MIN_SIGNED_FRACTION * sum_abs_w {
            self.sum_abs_wc / sum_abs_w
        } else {
            self.sum_wc / self.sum_w
        };
        mean.as_vec4()
    }
}

/// A texture's bilinear reconstruction at level 0 for points mapped exactly (supersampling,
/// the ground-truth references), periodic axes reduced in f64 first so that far-away points
/// on a tiled plane keep their sub-texel position.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Level0<'t> {
    texture: &'t Texture,
    /// Periods of the two axes in texels (`W` for repeat, `2W` for mirror, 0 otherwise) and
    /// their inverses (0 where the period is 0).
    period: DVec2,
    inverse: DVec2,
}

impl<'t> Level0<'t> {
    pub(crate) fn new(texture: &'t Texture) -> Self {
        let wrap = texture.wrap();
        let period = DVec2::new(wrap_period(wrap.s, texture.width()), wrap_period(wrap.t, texture.height()));
        let inverse = DVec2::new(inverse_or_zero(period.x), inverse_or_zero(period.y));
        Self { texture, period, inverse }
    }

    /// Bilinear interpolation at level-0 point `p` (texel centres at +0.5): 4 reads, 3
    /// multiplies.
    #[inline(always)]
    pub(crate) fn bilinear<P: Probe>(&self, p: DVec2, probe: &mut P) -> Rgba {
        let u = reduce(p.x, self.period.x, self.inverse.x) as f32;
        let v = reduce(p.y, self.period.y, self.inverse.y) as f32;
        let (i, a) = bilinear_split(Vec4::new(u, v, u, v));
        bilerp(self.texture.fetch_2x2(i[0], i[1], probe), a.x, a.y, probe)
    }
}

/// `1/p`, or 0 for `p = 0`.
fn inverse_or_zero(p: f64) -> f64 {
    if p > 0.0 {
        1.0 / p
    } else {
        0.0
    }
}

/// `x` moved by whole periods into `[0, period]` (unchanged when `inverse` is 0, or beyond
/// `2^51` periods where f64 no longer holds the position within a period).
///
/// Rounds with the `1.5·2^52` trick instead of `f64::floor`, a libm call on baseline x86-64.
#[inline(always)]
fn reduce(x: f64, period: f64, inverse: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5·2^52
    let q = x * inverse - 0.5;
    if q.is_nan() || q.abs() >= 2_251_799_813_685_248.0 {
        return x; // 2^51 periods away, NaN, or not periodic (q = −½ is inside the range)
    }
    // k = round(x/P − ½) is ⌊x/P⌋ (or one less on a tie, giving x − kP = P).
    let k = (q + MAGIC) - MAGIC;
    x - k * period
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_round_trip_and_unknown_names_list_the_valid_ones() {
        for p in SamplePattern::ALL {
            assert_eq!(p.to_string().parse::<SamplePattern>().unwrap(), p);
        }
        let err = "poisson".parse::<SamplePattern>().unwrap_err().to_string();
        assert!(err.starts_with("pattern:") && err.contains("jittered"), "{err}");
    }

    #[test]
    fn reduce_moves_by_whole_periods_only() {
        for x in [-1000.25, -7.0, -0.5, 0.0, 3.75, 8.0, 1e9 + 0.5] {
            let r = reduce(x, 8.0, 0.125);
            assert!((0.0..=8.0).contains(&r), "{x} -> {r}");
            let k = (x - r) / 8.0;
            assert_eq!(k, k.round(), "{x} -> {r}");
        }
        assert_eq!(reduce(-5.5, 0.0, 0.0), -5.5);
        assert_eq!(reduce(1e300, 8.0, 0.125), 1e300);
        assert!(reduce(f64::NAN, 8.0, 0.125).is_nan());
    }

    #[test]
    fn options_are_validated() {
        let ok = SupersampleOptions::default();
        assert!(ok.validate().is_ok());
        let bad = |o: SupersampleOptions, name: &str| {
            let err = o.validate().unwrap_err().to_string();
            assert!(err.starts_with(name), "{err}");
        };
        bad(SupersampleOptions { n: 0, ..ok }, "n:");
        bad(SupersampleOptions { n: 65, ..ok }, "n:");
        bad(SupersampleOptions { threshold: -1.0, ..ok }, "threshold:");
        bad(SupersampleOptions { threshold: f32::NAN, ..ok }, "threshold:");
        bad(SupersampleOptions { max_samples: 0, ..ok }, "max_samples:");
        bad(
            SupersampleOptions { pattern: SamplePattern::Adaptive, n: 8, max_samples: 63, ..ok },
            "max_samples:",
        );
        bad(SupersampleOptions { kernel: Kernel::Lanczos { a: 0.5 }, ..ok }, "kernel:");
        // max_samples below a batch is fine when it is unused.
        assert!(SupersampleOptions { n: 8, max_samples: 63, ..ok }.validate().is_ok());
    }

    #[test]
    fn weighted_variance_is_s2_over_n_for_equal_weights() {
        let mut acc = Accumulator::new(false, true);
        let xs = [0.0f32, 1.0, 2.0, 5.0];
        for x in xs {
            acc.add(1.0, Vec4::splat(x), &mut crate::probe::NoProbe);
        }
        // mean 2, s² = (4 + 1 + 0 + 9)/3 = 14/3, s²/n = 14/12.
        let v = acc.variance_of_mean();
        assert!((v.x - 14.0 / 12.0).abs() < 1e-12, "{v}");
        assert_eq!(acc.mean(), Vec4::splat(2.0));
        // Scaling all weights changes nothing.
        let mut scaled = Accumulator::new(false, true);
        for x in xs {
            scaled.add(0.3, Vec4::splat(x), &mut crate::probe::NoProbe);
        }
        assert!((scaled.variance_of_mean().x - 14.0 / 12.0).abs() < 1e-12);
    }
}
