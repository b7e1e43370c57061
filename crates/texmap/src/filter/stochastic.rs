//! Stochastic texture filtering (Pharr, Wronski, Salvi & Fajardo 2024, "Filtering After
//! Shading with Stochastic Texture Filtering"; ALGORITHMS.md §8), beyond the survey: filter
//! importance sampling of the `ewa-mip` footprint, one texel read per sample.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::filter::ellipse::Ellipse;
use crate::filter::ewa::{check_max_anisotropy, texel_at, texel_index, EwaLevels, LevelPair, Plan, Role};
use crate::filter::random::PixelRng;
use crate::filter::{Filter, Pixel};
use crate::kernel::Kernel;
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{no_progress, Progress, Pyramid, PyramidOptions};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// This filter's stream of [`PixelRng`] ("ST"), distinct from every other filter's.
const STREAM: u32 = 0x5354;

/// The largest accepted [`StochasticOptions::samples`].
const MAX_SAMPLES: u32 = 1024;

/// Draws per sample before giving up on landing inside EWA's support (each lands with
/// probability about `1 − e^−α`, 0.86 for `α = 2`: 16 misses in a row happen with probability
/// `e^−32`).
const MAX_TRIES: u32 = 16;

/// The box's variance, `1/12` texel², which rounding a continuous offset to the nearest texel
/// adds.
const BOX_VARIANCE: f64 = 1.0 / 12.0;

/// Options of [`Stochastic`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StochasticOptions {
    /// How the pyramid is built (box, Williams, by default).
    pub pyramid: PyramidOptions,
    /// The filter sampled: a Gaussian `exp(−α r²)` over the ellipse, as `ewa-mip`'s (`α = 2`
    /// by default). Other kernels are refused: they are not sampled here.
    pub kernel: Kernel,
    /// The anisotropy clamp, as `ewa-mip`'s (16), in `[1, 65536]`.
    pub max_anisotropy: f32,
    /// Texels drawn and averaged per lookup (1), in `1..=1024`.
    pub samples: u32,
    /// Seed of the per-pixel random numbers (0).
    pub seed: u64,
}

impl Default for StochasticOptions {
    fn default() -> Self {
        Self {
            pyramid: PyramidOptions::default(),
            kernel: Kernel::default(),
            max_anisotropy: 16.0,
            samples: 1,
            seed: 0,
        }
    }
}

impl StochasticOptions {
    /// Check every option.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `kernel`, `max_anisotropy` or `samples`.
    pub fn validate(&self) -> Result<()> {
        self.alpha()?;
        check_max_anisotropy(self.max_anisotropy)?;
        if !(1..=MAX_SAMPLES).contains(&self.samples) {
            return Err(Error::invalid("samples", format!("{} is outside 1..={MAX_SAMPLES}", self.samples)));
        }
        Ok(())
    }

    /// The Gaussian's `α`.
    fn alpha(&self) -> Result<f64> {
        match self.kernel.validate()? {
            Kernel::Gaussian { alpha } => Ok(f64::from(alpha)),
            other => Err(Error::invalid(
                "kernel",
                format!(
                    "stochastic filtering samples the Gaussian footprint only (gaussian[:ALPHA]), got {other}"
                ),
            )),
        }
    }
}

/// Stochastic texture filtering of the EWA footprint: `samples` texels drawn from the
/// footprint's Gaussian and averaged (Pharr et al. 2024, filter importance sampling).
///
/// Conventions as [`crate::filter::EwaMip`]: `(u, v)` in level-0 texels, texel centres at
/// `+½`, full pixel-to-pixel derivatives, the same anisotropy clamp and the same levels
/// `⌊λ⌋`, `⌊λ⌋ + 1` from the minor axis. Each sample
/// 1. picks level `⌊λ⌋ + 1` with probability `frac(λ)`, else `⌊λ⌋` (a level past the coarsest
///    reads the coarsest texel);
/// 2. draws an offset from the Gaussian `exp(−α Q)` of that level's ellipse `M'` (the `+1`
///    included): covariance `Σ = M'/(2α)` less `κ I` (below), Box–Muller shaped by the
///    Cholesky factor;
/// 3. takes the texel containing centre + offset if its centre is one of EWA's texels
///    (`Q < 1`), else draws again (at most 16 times, then the texel under the centre), and
///    reads it: 1 read.
///
/// Rounding a continuous offset to its texel adds the box's variance, so the offset is drawn
/// with `κ = min(1/12, 1/(4α))` (`1/12` for the default `α = 2`) less on each axis; keeping only
/// EWA's texels gives the draws EWA's support. Together they make the texel probabilities
/// match EWA's weights closely: the estimate converges to `ewa-mip` as `samples` grows, with a
/// remaining bias below the noise of 16 384 samples (their mean is 0.0017 RMS from `ewa-mip`
/// on a noise texture of standard deviation 0.29, about their noise alone; 0.0047 without
/// `κ`, 0.0062 without the support test, 0.0092 without either: `tests/stochastic.rs`).
/// Random numbers come from a counter-based generator seeded by the pixel,
/// [`StochasticOptions::seed`] and this filter's stream: the image is the same for any thread
/// count.
///
/// Cost: exactly `samples` texel reads per lookup with a finite centre (none for a non-finite
/// one, which gives the border colour), and `samples` multiplies (the average); per draw a
/// few transcendental functions (`ln`, `sin`, `cos`, `sqrt`), about 1.16 draws per sample.
#[derive(Clone, Debug)]
pub struct Stochastic {
    levels: EwaLevels,
    alpha: f64,
    kappa: f64,
    options: StochasticOptions,
}

/// One level's sampling set-up: the level, its centre and the Cholesky factor of the
/// sampling covariance.
#[derive(Clone, Copy, Debug)]
struct Sampler {
    level: usize,
    u: f64,
    v: f64,
    l00: f64,
    l10: f64,
    l11: f64,
    /// EWA's quadratic form `Q = qa du² + qb du dv + qc dv²` of the level's ellipse.
    qa: f64,
    qb: f64,
    qc: f64,
}

impl Stochastic {
    /// Build the pyramid of `texture` and the filter over it.
    ///
    /// # Errors
    /// Invalid options ([`StochasticOptions::validate`]); whatever [`Pyramid::build`] reports.
    pub fn new(texture: &Texture, options: &StochasticOptions) -> Result<Self> {
        Self::with_progress(texture, options, no_progress())
    }

    /// [`Stochastic::new`], reporting the pyramid build's progress.
    ///
    /// # Errors
    /// As [`Stochastic::new`].
    pub fn with_progress(texture: &Texture, options: &StochasticOptions, progress: Progress) -> Result<Self> {
        options.validate()?;
        let pyramid = Pyramid::build(texture, &options.pyramid, progress)?;
        Self::from_pyramid(Arc::new(pyramid), options)
    }

    /// The filter over an existing (possibly shared) pyramid; `options.pyramid` is not used.
    ///
    /// # Errors
    /// Invalid options ([`StochasticOptions::validate`]).
    pub fn from_pyramid(pyramid: Arc<Pyramid>, options: &StochasticOptions) -> Result<Self> {
        options.validate()?;
        let alpha = options.alpha()?;
        let n = check_max_anisotropy(options.max_anisotropy)?;
        Ok(Self {
            levels: EwaLevels::new(pyramid, n),
            alpha,
            kappa: BOX_VARIANCE.min(0.25 / alpha),
            options: *options,
        })
    }

    /// The options the filter was built with.
    pub fn options(&self) -> &StochasticOptions {
        &self.options
    }

    /// The pyramid read.
    pub fn pyramid(&self) -> &Arc<Pyramid> {
        self.levels.pyramid()
    }

    /// Bytes of the structure read: the whole pyramid (4/3 of the texture).
    pub fn structure_bytes(&self) -> usize {
        self.levels.pyramid().memory_bytes()
    }

    /// The sampler of level `l` (at most the coarsest level) of the pair `p`.
    #[inline]
    fn sampler(&self, p: &LevelPair, l: usize, role: Role) -> Sampler {
        let m: Ellipse = self.levels.ellipse(&p.ellipse, l, role);
        // Σ = M'/(2α) − κ I: positive definite, since M' ≥ I and κ ≤ 1/(4α).
        let s = 0.5 / self.alpha;
        let (s00, s01, s11) = (m.m00 * s - self.kappa, m.m01 * s, m.m11 * s - self.kappa);
        let l00 = s00.max(0.0).sqrt();
        let l10 = if l00 > 0.0 { s01 / l00 } else { 0.0 };
        let l11 = (s11 - l10 * l10).max(0.0).sqrt();
        let (u, v) = self.levels.to_level(l, p.u, p.v);
        // M' ≥ I, so det M' ≥ 1.
        let det = m.det();
        let (qa, qb, qc) = (m.m11 / det, -2.0 * m.m01 / det, m.m00 / det);
        Sampler { level: l, u, v, l00, l10, l11, qa, qb, qc }
    }

    /// One texel drawn from `s`'s Gaussian among EWA's texels (centres at `Q < 1`): 1 read.
    #[inline]
    fn draw<P: Probe>(&self, s: &Sampler, rng: &mut PixelRng, probe: &mut P) -> Rgba {
        for _ in 0..MAX_TRIES {
            // A standard 2-D normal: radius² by inversion of 1 − e^(−x/2), angle uniform.
            let r = (-2.0 * (-rng.next_f64()).ln_1p()).sqrt();
            let (sin, cos) = (std::f64::consts::TAU * rng.next_f64()).sin_cos();
            let (z0, z1) = (r * cos, r * sin);
            let (i, j) = (texel_index(s.u + s.l00 * z0), texel_index(s.v + s.l10 * z0 + s.l11 * z1));
            // Keep it if its centre is one of EWA's texels.
            let (du, dv) = (f64::from(i) + 0.5 - s.u, f64::from(j) + 0.5 - s.v);
            if s.qa * du * du + s.qb * du * dv + s.qc * dv * dv < 1.0 {
                return self.levels.level(s.level).fetch(i, j, probe);
            }
        }
        // The texel under the centre (Q ≤ ½ there, since M' ≥ I).
        texel_at(self.levels.level(s.level), s.u, s.v, probe)
    }
}

impl Filter for Stochastic {
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        fp: &Footprint,
        pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        let n = self.options.samples;
        let p = match self.levels.plan(fp) {
            Plan::Levels(p) => p,
            Plan::Coarsest { u, v } => {
                let mut sum = Rgba::ZERO;
                for _ in 0..n {
                    sum += self.levels.coarsest(u, v, probe);
                }
                probe.multiplies(1);
                return sum * (1.0 / n as f32);
            }
            Plan::Border => return self.levels.border(),
        };
        let mut rng = PixelRng::new(pixel.x, pixel.y, STREAM, self.options.seed);
        // Choose the level per sample (the stochastic trilinear of Pharr et al.), then the
        // texel within it.
        let fine = self.sampler(&p, p.level, Role::Fine);
        let coarse = (p.coarse > 0.0 && p.level < self.levels.top())
            .then(|| self.sampler(&p, p.level + 1, Role::Coarse));
        let mut sum = Rgba::ZERO;
        for _ in 0..n {
            let pick_coarse = rng.next_f64() < p.coarse;
            sum += match (pick_coarse, &coarse) {
                (false, _) => self.draw(&fine, &mut rng, probe),
                (true, Some(c)) => self.draw(c, &mut rng, probe),
                (true, None) => self.levels.coarsest(p.u, p.v, probe),
            };
        }
        probe.multiplies(n);
        sum * (1.0 / n as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_validated() {
        let tex = Texture::new(crate::Image::new(4, 4, Rgba::ONE).unwrap(), Default::default());
        for samples in [0, 1025] {
            let o = StochasticOptions { samples, ..Default::default() };
            assert!(Stochastic::new(&tex, &o).unwrap_err().to_string().contains("samples"));
        }
        let o = StochasticOptions { kernel: Kernel::LANCZOS3, ..Default::default() };
        let err = Stochastic::new(&tex, &o).unwrap_err().to_string();
        assert!(err.contains("kernel") && err.contains("gaussian"), "{err}");
        let o = StochasticOptions { max_anisotropy: 0.0, ..Default::default() };
        assert!(Stochastic::new(&tex, &o).unwrap_err().to_string().contains("max_anisotropy"));
        assert!(Stochastic::new(&tex, &StochasticOptions { samples: 1024, ..Default::default() }).is_ok());
    }
}
