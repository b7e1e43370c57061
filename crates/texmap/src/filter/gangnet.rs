//! Gangnet, Perny & Coueignoux's filter: a screen-aligned supersampling grid over the circular
//! pixel, truncated-sinc weights (Gangnet, Perny & Coueignoux 1982; survey, "Direct
//! Convolution"; ALGORITHMS.md §7).

use std::sync::Arc;

use glam::{DVec2, Vec4};

use super::direct::{check_max_texels, jacobian, scale_rows, Accumulator, Levels, Mat2};
use crate::error::Result;
use crate::filter::{Filter, Pixel};
use crate::kernel::sinc;
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{Progress, Pyramid, PyramidOptions};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// Intervals of the weight table (in `r²`): linear interpolation of `f(q) = sinc(√q)` errs by
/// at most `h²/8·max|f''| = 1.9e-7` with `h = 1/1024` and `max|f''| = π⁴/60 ≈ 1.62` (at
/// `q = 0`; `f(q) = 1 − π²q/6 + π⁴q²/120 − …`), plus the f32 rounding of the entries and of
/// the interpolation: 2.2e-7 measured (the unit test bounds it by 3e-7).
const SINC_ENTRIES: usize = 1024;

/// Options of [`Gangnet`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GangnetOptions {
    /// The most texel reads one lookup may do (4 per grid sample, over the whole `n × n`
    /// grid, at level 0) before it moves to the finest pyramid level where the grid fits;
    /// Gangnet's own default [`GangnetOptions::DEFAULT_MAX_TEXELS`] (4096 reads: a grid of at
    /// most 32 × 32), not the other direct filters' [`crate::filter::DEFAULT_MAX_TEXELS`];
    /// at least 16 (a grid of 2 × 2; smaller budgets would send every lookup to the coarsest
    /// level). `None`: no budget, up to a hard limit of 2^30 reads.
    pub max_texels: Option<u32>,
}

impl GangnetOptions {
    /// Gangnet's default budget: 4096 texel reads, a grid of at most 32 × 32 samples.
    ///
    /// Each sample is an exact mapping evaluation and a bilinear lookup, several times the
    /// cost of a texel the other direct methods read, and the grid oversamples along the
    /// footprint's minor axis; with the shared 65 536 (grids up to 128 × 128) a 1024×768
    /// figure-5 frame took 8–16 s (4189 reads per pixel on average). A 32 × 32 grid resolves
    /// 32 texels per pixel diagonal before the grid moves to a coarser level.
    pub const DEFAULT_MAX_TEXELS: u32 = 4096;
}

impl Default for GangnetOptions {
    fn default() -> Self {
        Self { max_texels: Some(Self::DEFAULT_MAX_TEXELS) }
    }
}

/// Gangnet, Perny & Coueignoux's filter: pixels are discs of radius 1 pixel (2 pixels wide,
/// overlapping), supersampled on a screen-aligned square grid whose rate follows the longest
/// diagonal of the texture parallelogram; samples are mapped exactly, reconstructed
/// bilinearly and weighted by a truncated sinc.
///
/// Per lookup:
/// 1. the rate: the grid covers the disc's bounding square `[−1, 1]²` (pixels) with `n × n`
///    cell-centred samples. A cell is `2/n` pixels wide and its diagonals map to
///    `(2/n)·|J(1, ±1)|` texels, so with `D = 2·max(|cx + cy|, |cx − cy|)` (`cx`, `cy` the
///    Jacobian's columns), the longest diagonal of the tangent parallelogram `J·[−1, 1]²`,
///    `n = max(1, ⌈D⌉)` keeps every cell's sides and diagonals within one texel: the grid
///    samples the texture at least at its own rate in every direction. (It oversamples along
///    the footprint's minor axis, as the survey notes.) At 1:1, `n = 3`;
/// 2. each sample inside the disc (`r < 1`) is mapped exactly through the mapping
///    ([`Mapping::texture_point`]) and the texture is reconstructed there by bilinear
///    interpolation; a sample with no pre-image (past the horizon, outside a patch or
///    triangle) takes the border colour, so a pixel straddling an edge blends with it as
///    the scanner's uncovered pixels do;
/// 3. the samples are weighted by `sinc(r) = sin(πr)/(πr)` for `r < 1` pixel, the main lobe
///    of the sinc (the survey's "truncated sinc 2 pixels wide"; zero at the rim, positive
///    inside), read from a table in `r²`; the weighted sum is divided by the sum of the
///    weights.
///
/// When both half-diagonals of the tangent parallelogram, `|J(1, ±1)|`, are at most ½ texel
/// (`D ≤ 1`: for a uniform scale, a magnification by `2√2` or more), `n = 1`: one sample at the
/// centre, i.e. bilinear interpolation. Between that and 1:1, `n` is 2 or 3.
///
/// Conventions: level-0 texel coordinates with centres at `+0.5`, every wrap mode through
/// [`Texture::fetch_2x2`]. Cost per sample inside the disc (about `π/4·n²` samples): one
/// `texture_point`, 4 reads and 4 multiplies (3 for the bilinear, 1 for the weight).
/// Bounded by [`GangnetOptions::max_texels`]: when `4n²` would exceed it, the grid is laid on
/// the finest pyramid level where it fits (the rate from that level's texels, so `n` about
/// halves per level, with bilinear reconstruction on box-prefiltered texels); a footprint too
/// large even for the coarsest level (or not finite) gets a bilinear lookup there.
#[derive(Clone, Debug)]
pub struct Gangnet {
    levels: Levels,
    options: GangnetOptions,
    /// `sinc(√q)` at `q = k/SINC_ENTRIES`, then a 0 past the end.
    sinc: Box<[f32]>,
}

impl Gangnet {
    /// Build the pyramid of `texture` and the filter over it.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] naming `max_texels` for a budget below 16 reads;
    /// whatever [`Pyramid::build`] reports.
    pub fn with_progress(texture: &Texture, options: &GangnetOptions, progress: Progress) -> Result<Self> {
        check_max_texels(options.max_texels)?;
        let pyramid = Pyramid::build(texture, &PyramidOptions::default(), progress)?;
        Self::from_pyramid(Arc::new(pyramid), options)
    }

    /// The filter over an existing (possibly shared) pyramid.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] naming `max_texels` for a budget below 16 reads.
    pub fn from_pyramid(pyramid: Arc<Pyramid>, options: &GangnetOptions) -> Result<Self> {
        check_max_texels(options.max_texels)?;
        let sinc =
            (0..=SINC_ENTRIES + 1)
                .map(|k| {
                    if k >= SINC_ENTRIES {
                        0.0
                    } else {
                        sinc((k as f64 / SINC_ENTRIES as f64).sqrt()) as f32
                    }
                })
                .collect();
        Ok(Self { levels: Levels::new(pyramid, options.max_texels), options: *options, sinc })
    }

    /// The options.
    pub fn options(&self) -> &GangnetOptions {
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

    /// Samples per side of the grid for the Jacobian `j` (in the texels of the level read):
    /// `max(1, ⌈D⌉)` with `D` the longest diagonal of `j·[−1, 1]²`; infinite or NaN for a
    /// non-finite `j`.
    pub fn grid_side(j: &[[f64; 2]; 2]) -> f64 {
        let diagonal = |sign: f64| (j[0][0] + sign * j[0][1]).hypot(j[1][0] + sign * j[1][1]);
        (2.0 * diagonal(1.0).max(diagonal(-1.0))).ceil().max(1.0)
    }

    /// The truncated sinc at `q = r²` (pixels²), 0 for `q ≥ 1`.
    #[inline(always)]
    fn weight(&self, q: f64) -> f32 {
        if q >= 1.0 || q.is_nan() {
            return 0.0;
        }
        let x = q.max(0.0) * SINC_ENTRIES as f64;
        let i = (x as usize).min(SINC_ENTRIES - 1);
        let f = (x - i as f64) as f32;
        let (a, b) = (self.sinc[i], self.sinc[i + 1]);
        a + (b - a) * f
    }
}

impl Filter for Gangnet {
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        fp: &Footprint,
        pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        let levels = &self.levels;
        let c = DVec2::new(f64::from(fp.u), f64::from(fp.v));
        if !fp.is_finite() {
            return levels.coarsest(c, probe);
        }
        let shift = levels.period_shift(c);
        let j0: Mat2 = jacobian(fp);
        let side = |l: usize| Gangnet::grid_side(&scale_rows(&j0, levels.scale(l)));
        let Some(l) = levels.choose_level(|l| 4.0 * side(l).powi(2)) else {
            return levels.coarsest(c - shift, probe);
        };
        let n = side(l) as u32;
        let border = levels.level(l).wrap().border;
        let p = DVec2::new(f64::from(pixel.x) + 0.5, f64::from(pixel.y) + 0.5);
        let h = 2.0 / f64::from(n);
        let mut acc = Accumulator::default();
        let mut count = 0u32;
        for b in 0..n {
            let sy = -1.0 + (f64::from(b) + 0.5) * h;
            // f32 sums over pieces of at most RUN_PIECE samples of a grid row, f64 beyond.
            acc.add_run(0, n as i32 - 1, |first, last| {
                let (mut sum, mut weight) = (Vec4::ZERO, 0.0f32);
                for a in first..=last {
                    let sx = -1.0 + (f64::from(a) + 0.5) * h;
                    let w = self.weight(sx * sx + sy * sy);
                    if w <= 0.0 {
                        continue;
                    }
                    let value = match pixel.mapping.texture_point(p.x + sx, p.y + sy) {
                        Some(t) if t.is_finite() => levels.bilinear(l, t - shift, probe),
                        _ => border,
                    };
                    sum += value * w;
                    weight += w;
                    count += 1;
                }
                (sum, weight, weight)
            });
        }
        probe.multiplies(count);
        acc.mean().unwrap_or_else(|| levels.bilinear(l, c - shift, probe))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_side_follows_the_longest_diagonal() {
        // 1:1: D = 2√2 → 3. Magnified: 1. Uniform 4:1: D = 8√2 = 11.3 → 12.
        assert_eq!(Gangnet::grid_side(&[[1.0, 0.0], [0.0, 1.0]]), 3.0);
        assert_eq!(Gangnet::grid_side(&[[0.2, 0.0], [0.0, 0.3]]), 1.0);
        assert_eq!(Gangnet::grid_side(&[[4.0, 0.0], [0.0, 4.0]]), 12.0);
        // Sheared: the diagonal (3, 1)·2 is longer than either side.
        assert_eq!(Gangnet::grid_side(&[[2.0, 1.0], [0.0, 1.0]]), (2.0 * 10f64.sqrt()).ceil());
        assert!(Gangnet::grid_side(&[[f64::INFINITY, 0.0], [0.0, 1.0]]).is_infinite());
        // n = 1 exactly when both diagonals are at most ½: a uniform magnification by 2√2.
        let s = 0.5 / std::f64::consts::SQRT_2;
        assert_eq!(Gangnet::grid_side(&[[s, 0.0], [0.0, s]]), 1.0);
        assert_eq!(Gangnet::grid_side(&[[s * 1.01, 0.0], [0.0, s * 1.01]]), 2.0);
    }

    #[test]
    fn sinc_table_is_within_its_documented_error() {
        // The documented bound: 1.9e-7 for the interpolation, plus f32 rounding (entries and
        // the lerp, a few 6e-8 ulps near 1): 3e-7.
        let pyramid = Pyramid::build(
            &Texture::new(
                crate::texture::Image::new(4, 4, Vec4::ONE).unwrap(),
                crate::texture::WrapMode::default(),
            ),
            &PyramidOptions::default(),
            crate::prefilter::no_progress(),
        )
        .unwrap();
        let g = Gangnet::from_pyramid(Arc::new(pyramid), &GangnetOptions::default()).unwrap();
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let q = f64::from(k) / 200_000.0;
            worst = worst.max((f64::from(g.weight(q)) - sinc(q.sqrt())).abs());
        }
        assert!(worst < 3e-7, "{worst}");
        // The interpolation alone is at least half the documented 1.9e-7 (midway between the
        // first two entries, where |f''| is largest): the bound is not loose by much.
        assert!(worst > 0.9e-7, "{worst}");
        assert_eq!(g.weight(1.0), 0.0);
        assert_eq!(g.weight(f64::NAN), 0.0);
    }
}
