//! SSIM (Wang, Bovik, Sheikh & Simoncelli 2004) with a separable 11×11 Gaussian window.

use std::sync::OnceLock;

use rayon::prelude::*;

use super::{check_inputs, Region};
use crate::color;
use crate::error::Result;
use crate::texture::Image;

/// Window radius: the window is `2·RADIUS + 1 = 11` pixels wide (Wang et al. 2004).
const RADIUS: usize = 5;
/// Window standard deviation in pixels (Wang et al. 2004).
const SIGMA: f64 = 1.5;
/// `C1 = (K1·L)²` with `K1 = 0.01`, `L = 1`.
const C1: f32 = 1e-4;
/// `C2 = (K2·L)²` with `K2 = 0.03`, `L = 1`.
const C2: f32 = 9e-4;

/// Mean SSIM of `test` against `reference` over `region`, on sRGB-encoded R, G, B.
///
/// Values are clamped to `[0, 1]` and sRGB encoded (a 4096-interval table, within 2e-5 of
/// the exact curve) before the local moments are taken; the 11×11 Gaussian window (σ = 1.5)
/// reaches outside the region into the rest of the image and is clipped at the image border
/// with its weights renormalised. The per-pixel SSIM is averaged over the three channels and
/// the region's pixels. An image against itself gives exactly 1.
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `reference` when the sizes differ, or `region`
/// when it is empty or reaches outside the images.
pub fn ssim(test: &Image, reference: &Image, region: Region) -> Result<f64> {
    check_inputs(test, reference, region)?;
    Ok(SsimMap::new(test, reference, region).mean(region))
}

/// The per-pixel SSIM (averaged over R, G, B) over a region of an image pair, row-major.
pub(super) struct SsimMap {
    bounds: Region,
    map: Vec<f32>,
}

impl SsimMap {
    /// The map over `bounds`, which must be non-empty and inside both (equal-sized) images.
    pub(super) fn new(test: &Image, reference: &Image, bounds: Region) -> Self {
        // The crop: the bounds and the window's reach around them, inside the image. Windows
        // of pixels in the bounds clip only at image borders, which are crop borders too.
        let crop = Region {
            x0: bounds.x0.saturating_sub(RADIUS as u32),
            y0: bounds.y0.saturating_sub(RADIUS as u32),
            x1: (bounds.x1 + RADIUS as u32).min(test.width()),
            y1: (bounds.y1 + RADIUS as u32).min(test.height()),
        };
        let pair = Pair {
            test,
            reference,
            crop,
            cols: (bounds.x0 - crop.x0) as usize..(bounds.x1 - crop.x0) as usize,
            kernel: kernel(),
        };
        // Rows of the bounds inside the crop, in strips, each blurred from its own rows and
        // the window's reach around them (so nothing larger than a strip is stored).
        let rows = (bounds.y0 - crop.y0) as usize..(bounds.y1 - crop.y0) as usize;
        let w = bounds.width() as usize;
        let mut map = vec![0f32; w * rows.len()];
        map.par_chunks_mut(w * STRIP).enumerate().for_each_init(Strip::default, |strip, (s, dst)| {
            let out = rows.start + s * STRIP..(rows.start + (s + 1) * STRIP).min(rows.end);
            for channel in 0..3 {
                strip.accumulate(&pair, channel, out.clone(), dst);
            }
            dst.iter_mut().for_each(|v| *v /= 3.0);
        });
        Self { bounds, map }
    }

    /// The mean over `region`, which must lie inside the bounds; summed per row, in row order.
    pub(super) fn mean(&self, region: Region) -> f64 {
        let w = self.bounds.width() as usize;
        let cols = (region.x0 - self.bounds.x0) as usize..(region.x1 - self.bounds.x0) as usize;
        let rows: Vec<f64> = (region.y0..region.y1)
            .into_par_iter()
            .map(|j| {
                let row = &self.map[(j - self.bounds.y0) as usize * w..][..w];
                row[cols.clone()].iter().map(|&v| f64::from(v)).sum::<f64>()
            })
            .collect();
        rows.iter().sum::<f64>() / region.pixel_count() as f64
    }
}

/// Output rows per parallel task.
const STRIP: usize = 32;

/// The moments SSIM needs, in the order they are stored: `x`, `y`, `x²`, `y²`, `x·y`.
const MOMENTS: usize = 5;

/// The images, the crop they are read over, the region's columns in it, and the window.
struct Pair<'a> {
    test: &'a Image,
    reference: &'a Image,
    crop: Region,
    cols: std::ops::Range<usize>,
    kernel: [f32; 2 * RADIUS + 1],
}

/// Reusable buffers of one strip.
#[derive(Default)]
struct Strip {
    /// Per moment, the strip's input rows blurred across (row-major, crop width).
    across: [Vec<f32>; MOMENTS],
    /// Per moment, one input row before blurring.
    line: [Vec<f32>; MOMENTS],
    /// Per moment, one output row blurred both ways.
    down: [Vec<f32>; MOMENTS],
}

impl Strip {
    /// Add channel `channel`'s SSIM over crop rows `out` and the bounds' columns to `dst`
    /// (those rows of the map).
    fn accumulate(&mut self, pair: &Pair, channel: usize, out: std::ops::Range<usize>, dst: &mut [f32]) {
        let (crop, kernel) = (pair.crop, &pair.kernel);
        let (w, h) = (crop.width() as usize, crop.height() as usize);
        let input = out.start.saturating_sub(RADIUS)..(out.end + RADIUS).min(h);
        for m in 0..MOMENTS {
            self.across[m].resize(w * input.len(), 0.0);
            self.line[m].resize(w, 0.0);
            self.down[m].resize(w, 0.0);
        }
        // Blur across: encode both rows, form the moments, blur each.
        let table = srgb_table();
        let (x0, x1) = (crop.x0 as usize, crop.x1 as usize);
        for (r, j) in input.clone().enumerate() {
            let y = crop.y0 + j as u32;
            let (test, reference) = (&pair.test.row(y)[x0..x1], &pair.reference.row(y)[x0..x1]);
            let [lx, ly, lxx, lyy, lxy] = &mut self.line;
            for (i, (t, r)) in test.iter().zip(reference).enumerate() {
                let (x, y) = (srgb_encode(table, t[channel]), srgb_encode(table, r[channel]));
                (lx[i], ly[i], lxx[i], lyy[i], lxy[i]) = (x, y, x * x, y * y, x * y);
            }
            for m in 0..MOMENTS {
                blur_line(&self.line[m], &mut self.across[m][r * w..(r + 1) * w], kernel);
            }
        }
        // Blur down one output row at a time, then add its SSIM over the columns.
        let cols = pair.cols.clone();
        for (j, dst) in out.zip(dst.chunks_mut(cols.len())) {
            for m in 0..MOMENTS {
                blur_down(&self.across[m], w, input.clone(), j, h, kernel, &mut self.down[m]);
            }
            let [mx, my, mxx, myy, mxy] = &self.down;
            for (d, i) in dst.iter_mut().zip(cols.clone()) {
                let (ux, uy) = (mx[i], my[i]);
                let (vx, vy, cxy) = (mxx[i] - ux * ux, myy[i] - uy * uy, mxy[i] - ux * uy);
                let num = (2.0 * ux * uy + C1) * (2.0 * cxy + C2);
                let den = (ux * ux + uy * uy + C1) * (vx + vy + C2);
                *d += num / den;
            }
        }
    }
}

/// The normalised 11-tap Gaussian of σ = 1.5.
fn kernel() -> [f32; 2 * RADIUS + 1] {
    let raw: [f64; 2 * RADIUS + 1] = std::array::from_fn(|k| {
        let d = k as f64 - RADIUS as f64;
        (-d * d / (2.0 * SIGMA * SIGMA)).exp()
    });
    let sum: f64 = raw.iter().sum();
    raw.map(|v| (v / sum) as f32)
}

/// Intervals of the sRGB encoding table.
const TABLE_STEPS: usize = 4096;

/// The sRGB encoding of `i / TABLE_STEPS`, `i = 0..=TABLE_STEPS`.
fn srgb_table() -> &'static [f32; TABLE_STEPS + 1] {
    static TABLE: OnceLock<Box<[f32; TABLE_STEPS + 1]>> = OnceLock::new();
    TABLE.get_or_init(|| {
        Box::new(std::array::from_fn(|i| color::linear_to_srgb(i as f32 / TABLE_STEPS as f32)))
    })
}

/// Linear `v` clamped to `[0, 1]` (NaN → 0), sRGB encoded by linear interpolation in a table
/// of 4096 intervals; within 2e-5 of [`color::linear_to_srgb`] (the curve's curvature is
/// largest just above the knee: h²/8 · |f''| ≈ 1.8e-5 there).
#[inline]
fn srgb_encode(table: &[f32; TABLE_STEPS + 1], v: f32) -> f32 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    let p = v * TABLE_STEPS as f32;
    let i = (p as usize).min(TABLE_STEPS - 1);
    let f = p - i as f32;
    table[i] + f * (table[i + 1] - table[i])
}

/// Row `j` (of `h`) blurred down into `dst` from `across`, which holds rows `input`: the
/// window is clipped at rows 0 and `h − 1` and renormalised there.
fn blur_down(
    across: &[f32],
    w: usize,
    input: std::ops::Range<usize>,
    j: usize,
    h: usize,
    kernel: &[f32; 2 * RADIUS + 1],
    dst: &mut [f32],
) {
    let (lo, hi) = (j.saturating_sub(RADIUS), (j + RADIUS).min(h - 1));
    let norm: f32 = (lo..=hi).map(|jj| kernel[jj + RADIUS - j]).sum();
    dst.fill(0.0);
    for jj in lo..=hi {
        let weight = kernel[jj + RADIUS - j] / norm;
        let src = &across[(jj - input.start) * w..][..w];
        for (d, s) in dst.iter_mut().zip(src) {
            *d += weight * s;
        }
    }
}

/// One line of `src` blurred into `dst`: full windows in the interior (vectorisable), clipped
/// and renormalised ones within `RADIUS` of either end.
fn blur_line(src: &[f32], dst: &mut [f32], kernel: &[f32; 2 * RADIUS + 1]) {
    let n = src.len();
    if n > 2 * RADIUS {
        let inner = &mut dst[RADIUS..n - RADIUS];
        inner.fill(0.0);
        for (k, &weight) in kernel.iter().enumerate() {
            for (d, s) in inner.iter_mut().zip(&src[k..k + n - 2 * RADIUS]) {
                *d += weight * s;
            }
        }
    }
    let left = RADIUS.min(n);
    let right = left.max(n.saturating_sub(RADIUS));
    for i in (0..left).chain(right..n) {
        let (lo, hi) = (i.saturating_sub(RADIUS), (i + RADIUS).min(n - 1));
        let (mut sum, mut norm) = (0.0, 0.0);
        for (ii, &s) in src.iter().enumerate().take(hi + 1).skip(lo) {
            let weight = kernel[ii + RADIUS - i];
            sum += weight * s;
            norm += weight;
        }
        dst[i] = sum / norm;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `plane` blurred both ways, from the pieces `ssim` uses.
    fn blur(plane: &[f32], w: usize, h: usize) -> Vec<f32> {
        let mut across = vec![0f32; w * h];
        for (src, dst) in plane.chunks(w).zip(across.chunks_mut(w)) {
            blur_line(src, dst, &kernel());
        }
        let mut out = vec![0f32; w * h];
        for (j, dst) in out.chunks_mut(w).enumerate() {
            blur_down(&across, w, 0..h, j, h, &kernel(), dst);
        }
        out
    }

    #[test]
    fn encoding_table_is_within_its_bound() {
        // The bound stated on srgb_encode, checked on a sweep 16× finer than the table.
        let table = srgb_table();
        let worst = (0..=65_536)
            .map(|i| i as f32 / 65_536.0)
            .map(|v| (srgb_encode(table, v) - color::linear_to_srgb(v)).abs())
            .fold(0f32, f32::max);
        assert!(worst < 2e-5, "worst table error {worst}");
        assert_eq!(srgb_encode(table, f32::NAN), 0.0);
        assert_eq!(srgb_encode(table, 7.0), srgb_encode(table, 1.0));
    }

    #[test]
    fn blur_keeps_constants_and_clips_at_borders() {
        // Renormalised clipped windows keep a constant (to f32 rounding of 11 terms: 1e-6).
        for (w, h) in [(1, 1), (3, 20), (11, 11), (12, 7), (40, 3)] {
            let plane = vec![0.75f32; w * h];
            let out = blur(&plane, w, h);
            assert!(out.iter().all(|v| (v - 0.75).abs() < 1e-6), "{w}×{h}");
        }
        // A unit impulse in the corner spreads with the clipped window's weights.
        let mut plane = vec![0f32; 20 * 20];
        plane[0] = 1.0;
        let out = blur(&plane, 20, 20);
        let k = kernel();
        let clipped: f32 = k[RADIUS..].iter().sum();
        assert!((out[0] - (k[RADIUS] / clipped).powi(2)).abs() < 1e-6);
        assert_eq!(out[6], 0.0, "beyond the window's reach");
    }
}
