//! Ground truth: the ideal image of a scene, against which `texmap compare` measures every
//! filter (ALGORITHMS.md §14–15; the survey's closing call for "quantifying texture filter
//! quality").
//!
//! The ideal value of a destination pixel is the pixel filter's weighted average of the
//! continuous texture over the pixel's exact pre-image: `∫ k(x − c) T(H(x)) dx / ∫ k`, with `H`
//! the screen → texture mapping and `k` either
//! - the **box** over the pixel's own square, or
//! - a **Gaussian** of σ = 0.5 px centred on the pixel, truncated to the square `|dx|, |dy| ≤
//!   1.5 px` (3σ per axis, so it covers exactly the pixel and its 8 neighbours) and
//!   renormalised over that square.
//!
//! [`render`] estimates both at once by stratified supersampling through the exact mapping
//! (not its tangent approximation). Each pixel gets its own `nx × ny` grid of jittered strata,
//! sized from the Jacobian at its corners so that neighbouring samples are at most
//! `1 / samples_per_texel` texels apart along each screen axis: every texel a pixel crosses is
//! sampled about `samples_per_texel²` times. The grid is clamped to `[min_side, …]` per axis
//! and to `max_samples` in all (only pixels within a few rows of a horizon reach the cap; see
//! [`ReferenceOptions`]). A sample's value is the [`Source`] at its exact texture point: for a
//! texture array its bilinear reconstruction at level 0 ([`Bilinear`]), for the procedural
//! checkerboard the exact cell colour ([`Checker`]). Points with no pre-image (behind the eye,
//! past the horizon) take the border colour. Each pixel's samples give its box value directly
//! and, weighted by the Gaussian centred on each of the 3×3 pixels around it (taken at each
//! stratum's centre, so the weight is separable), its share of
//! those pixels' Gaussian values; a second pass gathers the shares. The Gaussian weights are
//! normalised by their own sampled sum, so a constant texture gives that constant exactly.
//!
//! [`analytic::checkerboard_box`] computes the box value of a procedural checkerboard exactly
//! (cells clipped against each pixel's pre-image), which validates the sampler;
//! [`cache`] keeps references on disk so a second `texmap compare` skips them.
//!
//! Everything is deterministic: samples are seeded per pixel, so the result does not depend on
//! the thread count.

pub mod analytic;
pub mod cache;

use glam::{DVec2, DVec4, Vec4};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::filter::random::PixelRng;
use crate::filter::Level0;
use crate::mapping::Mapping;
use crate::probe::NoProbe;
use crate::texture::{check_size, Image, Rgba, Texture};

/// The pixel filters a reference is computed for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PixelFilter {
    /// The pixel's own unit square.
    Box,
    /// σ = 0.5 px, truncated to `|dx|, |dy| ≤ 1.5 px` and renormalised.
    Gaussian,
}

impl PixelFilter {
    /// Both, in the order [`References`] holds them.
    pub const ALL: [PixelFilter; 2] = [PixelFilter::Box, PixelFilter::Gaussian];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            PixelFilter::Box => "box",
            PixelFilter::Gaussian => "gaussian",
        }
    }
}

/// The Gaussian pixel filter's standard deviation, in pixels.
pub const GAUSSIAN_SIGMA: f64 = 0.5;

/// Half-width of the Gaussian's (square) truncation, in pixels: 3σ.
pub const GAUSSIAN_RADIUS: f64 = 1.5;

/// How densely [`render`] samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceOptions {
    /// Samples per texel along each screen axis of a pixel's footprint (2, so about 4 samples
    /// fall in every texel a pixel crosses, more where the footprint is curved or skewed). In
    /// `[0.25, 64]`.
    pub samples_per_texel: f64,
    /// The fewest strata per axis of a pixel (8): magnified pixels, which cross less than a
    /// texel, still get 64 samples of the smooth reconstruction. In `[1, 256]`.
    pub min_side: u32,
    /// The most samples per pixel (4096); larger footprints, in practice only pixels within a
    /// few rows of a horizon, get fewer per texel. In `[1, 2^20]`.
    pub max_samples: u32,
    /// Seed of the per-pixel jitter.
    pub seed: u64,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        Self { samples_per_texel: 2.0, min_side: 8, max_samples: 4096, seed: 0x7e_f0_5e }
    }
}

impl ReferenceOptions {
    /// The same with `factor` times the samples (`samples_per_texel` and `max_samples` scaled
    /// so the sample count per pixel grows by `factor`, `min_side` by `√factor`): the budget
    /// doubling of the convergence test.
    pub fn scaled(&self, factor: f64) -> Self {
        let side = factor.sqrt();
        Self {
            samples_per_texel: self.samples_per_texel * side,
            min_side: ((f64::from(self.min_side) * side).round() as u32).max(1),
            max_samples: ((f64::from(self.max_samples) * factor).round() as u32).max(1),
            seed: self.seed,
        }
    }

    /// Check every option.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming the option out of range.
    pub fn validate(&self) -> Result<()> {
        if !(self.samples_per_texel.is_finite() && (0.25..=64.0).contains(&self.samples_per_texel)) {
            return Err(Error::invalid(
                "samples_per_texel",
                format!("{} must be in [0.25, 64]", self.samples_per_texel),
            ));
        }
        if !(1..=256).contains(&self.min_side) {
            return Err(Error::invalid("min_side", format!("{} must be in [1, 256]", self.min_side)));
        }
        if !(1..=1 << 20).contains(&self.max_samples) {
            return Err(Error::invalid("max_samples", format!("{} must be in [1, 2^20]", self.max_samples)));
        }
        Ok(())
    }

    /// Strata `(nx, ny)` for a pixel whose one-pixel steps in `x` and `y` span `len_x` and
    /// `len_y` texels (at most, over the pixel).
    fn strata(&self, len_x: f64, len_y: f64) -> (u32, u32) {
        let min = f64::from(self.min_side);
        let side = |len: f64| {
            let n = (len * self.samples_per_texel).ceil();
            if n.is_nan() {
                f64::from(self.max_samples)
            } else {
                n.clamp(min, f64::from(self.max_samples))
            }
        };
        let (mut nx, mut ny) = (side(len_x), side(len_y));
        let cap = f64::from(self.max_samples);
        if nx * ny > cap {
            // Keep the aspect ratio, shrink both (each at least 1).
            let s = (cap / (nx * ny)).sqrt();
            nx = (nx * s).floor().max(1.0);
            ny = (cap / nx).floor().max(1.0);
        }
        (nx as u32, ny as u32)
    }
}

/// A continuous texture function, what a reference integrates.
pub trait Source: Sync {
    /// The value at level-0 texture point `p` (texel edges at integers, texel centres at +0.5).
    fn value(&self, p: DVec2) -> Rgba;
}

/// A texture array's reconstruction: bilinear interpolation at level 0, wrap modes applied,
/// periodic axes reduced in f64 first so far-away points on a tiled plane keep their sub-texel
/// position (the same reconstruction `supersample` uses).
#[derive(Clone, Copy, Debug)]
pub struct Bilinear<'a> {
    level0: Level0<'a>,
}

impl<'a> Bilinear<'a> {
    /// The reconstruction of `texture`.
    pub fn new(texture: &'a Texture) -> Self {
        Self { level0: Level0::new(texture) }
    }
}

impl Source for Bilinear<'_> {
    #[inline]
    fn value(&self, p: DVec2) -> Rgba {
        self.level0.bilinear(p, &mut NoProbe)
    }
}

/// The procedural checkerboard: square cells `check` texels wide, `dark` in the cell at the
/// origin, infinite in every direction (what a repeating array checkerboard approximates,
/// without its bilinear edges).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checker {
    /// Cell width in texels.
    pub check: f64,
    /// The colour of cell (0, 0) and of every cell with an even index sum.
    pub dark: Rgba,
    /// The other cells' colour.
    pub light: Rgba,
}

impl Checker {
    /// The colour of the cell `(i, j)`.
    #[inline]
    pub fn cell(&self, i: f64, j: f64) -> Rgba {
        if (i + j).rem_euclid(2.0) == 0.0 {
            self.dark
        } else {
            self.light
        }
    }
}

impl Source for Checker {
    #[inline]
    fn value(&self, p: DVec2) -> Rgba {
        self.cell((p.x / self.check).floor(), (p.y / self.check).floor())
    }
}

/// A scene's two references, and what computing them cost.
#[derive(Clone, Debug)]
pub struct References {
    /// Box pixel filter.
    pub box_filter: Image,
    /// Gaussian pixel filter (σ = 0.5 px, see the module docs).
    pub gaussian: Image,
    /// Samples taken per pixel, mean.
    pub samples_mean: f64,
    /// Samples taken per pixel, most.
    pub samples_max: u32,
}

impl References {
    /// The reference for `filter`.
    pub fn get(&self, filter: PixelFilter) -> &Image {
        match filter {
            PixelFilter::Box => &self.box_filter,
            PixelFilter::Gaussian => &self.gaussian,
        }
    }
}

/// One pixel's samples: its box sum, and its Gaussian-weighted sums for the 3×3 pixels around
/// it (`[dy + 1][dx + 1]`), each normalised by the pixel's sample count.
#[derive(Clone, Copy)]
struct Shares {
    sums: [[Vec4; 3]; 3],
    weights: [[f32; 3]; 3],
}

/// The reference images of `source` seen through `mapping` on a `width × height` screen.
/// `progress` is called from worker threads with the number of rows just sampled.
///
/// Cost: `width · height` pixels times the strata each gets (reported in [`References`]).
///
/// # Errors
/// [`Error::InvalidArgument`] for a zero or too large size or bad options.
pub fn render<M: Mapping, S: Source>(
    source: &S,
    mapping: &M,
    width: u32,
    height: u32,
    border: Rgba,
    options: &ReferenceOptions,
    progress: &(dyn Fn(u32) + Sync),
) -> Result<References> {
    check_size("size", width, height)?;
    options.validate()?;
    let table = GaussianTable::new();
    let rows: Vec<(Vec<Rgba>, Vec<Shares>, u64, u32)> = (0..height)
        .into_par_iter()
        .map(|y| {
            let mut boxes = Vec::with_capacity(width as usize);
            let mut shares = Vec::with_capacity(width as usize);
            let (mut total, mut most) = (0u64, 0u32);
            for x in 0..width {
                let (b, s, n) = sample_pixel(source, mapping, x, y, border, options, &table);
                boxes.push(b);
                shares.push(s);
                total += u64::from(n);
                most = most.max(n);
            }
            progress(1);
            (boxes, shares, total, most)
        })
        .collect();

    let box_texels: Vec<Rgba> = rows.iter().flat_map(|r| r.0.iter().copied()).collect();
    let samples_total: u64 = rows.iter().map(|r| r.2).sum();
    let samples_max = rows.iter().map(|r| r.3).max().unwrap_or(0);
    // Gather each pixel's Gaussian from the shares its neighbours computed for it.
    let gaussian: Vec<Rgba> = (0..height)
        .into_par_iter()
        .flat_map_iter(|y| {
            let rows = &rows;
            (0..width).map(move |x| {
                let (mut sum, mut weight) = (DVec4::ZERO, 0f64);
                for dy in -1i32..=1 {
                    for dx in -1i32..=1 {
                        // Pixel p = q + d holds q's share at index −d.
                        let (px, py) = (x as i32 + dx, y as i32 + dy);
                        if px < 0 || py < 0 || px >= width as i32 || py >= height as i32 {
                            continue;
                        }
                        let s = &rows[py as usize].1[px as usize];
                        let (i, j) = ((1 - dx) as usize, (1 - dy) as usize);
                        sum += s.sums[j][i].as_dvec4();
                        weight += f64::from(s.weights[j][i]);
                    }
                }
                (sum / weight).as_vec4()
            })
        })
        .collect();
    Ok(References {
        box_filter: Image::from_texels(width, height, box_texels)?,
        gaussian: Image::from_texels(width, height, gaussian)?,
        samples_mean: samples_total as f64 / (f64::from(width) * f64::from(height)),
        samples_max,
    })
}

/// Sample pixel `(x, y)`: its box value, its Gaussian shares and its sample count.
#[inline]
fn sample_pixel<M: Mapping, S: Source>(
    source: &S,
    mapping: &M,
    x: u32,
    y: u32,
    border: Rgba,
    options: &ReferenceOptions,
    table: &GaussianTable,
) -> (Rgba, Shares, u32) {
    let (x0, y0) = (f64::from(x), f64::from(y));
    // The longest one-pixel steps over the pixel (its corners and centre).
    let (mut len_x, mut len_y) = (0f64, 0f64);
    let mut seen = 0;
    for (cx, cy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)] {
        if let Some(fp) = mapping.footprint(x0 + cx, y0 + cy) {
            let (lx, ly) = fp.side_lengths();
            len_x = len_x.max(f64::from(lx));
            len_y = len_y.max(f64::from(ly));
            seen += 1;
        } else {
            // A corner past the horizon: the footprint is unbounded there.
            len_x = f64::INFINITY;
            len_y = f64::INFINITY;
        }
    }
    if seen == 0 {
        // Nothing of the pixel maps (all sky, for a homography whose w is linear in screen
        // space): the fewest strata, which all read the border.
        (len_x, len_y) = (0.0, 0.0);
    }
    let (nx, ny) = options.strata(len_x, len_y);
    let mut rng = PixelRng::new(x, y, 0x7ef, options.seed);
    let (sx, sy) = (1.0 / f64::from(nx), 1.0 / f64::from(ny));
    // The Gaussian weight of a stratum is taken at its centre, which makes it separable:
    // gx(column)·gy(row). (A midpoint quadrature: its error is O(h²) in the stratum width h ≤
    // 1/8 px, and it largely cancels in the normalisation by the same weights.)
    let column_weights = |i: u32| table.weights((f64::from(i) + 0.5) * sx - 0.5);
    let mut gx_sum = [0f64; 3];
    for i in 0..nx {
        let g = column_weights(i);
        for a in 0..3 {
            gx_sum[a] += g[a];
        }
    }
    let mut box_sum = DVec4::ZERO;
    let mut sums = [[DVec4::ZERO; 3]; 3];
    let mut gy_sum = [0f64; 3];
    for j in 0..ny {
        let gy = table.weights((f64::from(j) + 0.5) * sy - 0.5);
        // Per row in f32 (at most a few thousand terms), the totals in f64.
        let mut row = [Vec4::ZERO; 3];
        let mut row_sum = Vec4::ZERO;
        for i in 0..nx {
            let ox = (f64::from(i) + rng.next_f64()) * sx;
            let oy = (f64::from(j) + rng.next_f64()) * sy;
            let value = match mapping.texture_point(x0 + ox, y0 + oy) {
                Some(p) if p.is_finite() => source.value(p),
                _ => border,
            };
            row_sum += value;
            let gx = column_weights(i);
            for a in 0..3 {
                row[a] += value * gx[a] as f32;
            }
        }
        box_sum += row_sum.as_dvec4();
        for b in 0..3 {
            gy_sum[b] += gy[b];
            for a in 0..3 {
                sums[b][a] += row[a].as_dvec4() * gy[b];
            }
        }
    }
    let n = nx * ny;
    let inv = 1.0 / f64::from(n);
    let shares = Shares {
        sums: sums.map(|r| r.map(|s| (s * inv).as_vec4())),
        weights: std::array::from_fn(|b| std::array::from_fn(|a| (gy_sum[b] * gx_sum[a] * inv) as f32)),
    };
    ((box_sum * inv).as_vec4(), shares, n)
}

/// `exp(−d²/2σ²)` for `|d| ≤ 1.5` px, tabulated with linear interpolation (4096 intervals:
/// error below `h²/8 · max|g''| ≈ 1e-7`, far below the sampling noise).
struct GaussianTable {
    values: Vec<f64>,
}

impl GaussianTable {
    const INTERVALS: usize = 4096;

    fn new() -> Self {
        let h = GAUSSIAN_RADIUS / Self::INTERVALS as f64;
        let values = (0..=Self::INTERVALS + 1)
            .map(|k| {
                let d = (k as f64 * h).min(GAUSSIAN_RADIUS);
                (-d * d / (2.0 * GAUSSIAN_SIGMA * GAUSSIAN_SIGMA)).exp()
            })
            .collect();
        Self { values }
    }

    #[inline]
    fn at(&self, d: f64) -> f64 {
        let t = d.abs() * (Self::INTERVALS as f64 / GAUSSIAN_RADIUS);
        if t.is_nan() || t > Self::INTERVALS as f64 {
            return 0.0;
        }
        let k = t as usize;
        let f = t - k as f64;
        self.values[k] * (1.0 - f) + self.values[k + 1] * f
    }

    /// The weights of a sample at offset `d ∈ [−0.5, 0.5)` from its pixel's centre, for the
    /// pixels at −1, 0 and +1 (their centres at `d + 1`, `d` and `d − 1` from it).
    #[inline]
    fn weights(&self, d: f64) -> [f64; 3] {
        [self.at(d + 1.0), self.at(d), self.at(d - 1.0)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strata_follow_the_footprint_and_respect_the_caps() {
        let o = ReferenceOptions::default();
        assert_eq!(o.strata(0.5, 0.5), (8, 8));
        assert_eq!(o.strata(10.0, 3.0), (20, 8));
        let (nx, ny) = o.strata(1000.0, 50.0);
        assert!(nx * ny <= o.max_samples && nx > ny, "{nx} {ny}");
        let (nx, ny) = o.strata(f64::INFINITY, f64::INFINITY);
        assert!(nx * ny <= o.max_samples && nx >= 1 && ny >= 1);
        let (nx, ny) = o.strata(f64::NAN, 1.0);
        assert!(nx * ny <= o.max_samples);
    }

    #[test]
    fn gaussian_table_matches_the_formula_and_is_truncated() {
        let t = GaussianTable::new();
        for k in 0..1000 {
            let d = f64::from(k) * 0.0017 - 0.85;
            let want = (-d * d / 0.5).exp();
            assert!((t.at(d) - want).abs() < 2e-7, "{d}");
        }
        assert_eq!(t.at(1.5001), 0.0);
        assert_eq!(t.at(f64::NAN), 0.0);
    }

    #[test]
    fn options_are_validated() {
        assert!(ReferenceOptions::default().validate().is_ok());
        let bad = ReferenceOptions { samples_per_texel: 0.0, ..Default::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("samples_per_texel"));
        let bad = ReferenceOptions { max_samples: 0, ..Default::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("max_samples"));
        let twice = ReferenceOptions::default().scaled(2.0);
        assert!((twice.samples_per_texel - 2.0 * 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(twice.max_samples, 8192);
    }
}
