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
    // The crop: the region and the window's reach around it, inside the image. Windows of
    // region pixels clip only at image borders, which are crop borders too.
    let crop = Region {
        x0: region.x0.saturating_sub(RADIUS as u32),
        y0: region.y0.saturating_sub(RADIUS as u32),
        x1: (region.x1 + RADIUS as u32).min(test.width()),
        y1: (region.y1 + RADIUS as u32).min(test.height()),
    };
    let (w, h) = (crop.width() as usize, crop.height() as usize);
    // Rows and columns of the region inside the crop.
    let rows = (region.y0 - crop.y0) as usize..(region.y1 - crop.y0) as usize;
    let cols = (region.x0 - crop.x0) as usize..(region.x1 - crop.x0) as usize;
    let kernel = kernel();
    let mut total = 0.0;
    for channel in 0..3 {
        let x = encoded_channel(test, crop, channel);
        let y = encoded_channel(reference, crop, channel);
        let product = |a: &[f32], b: &[f32]| -> Vec<f32> { a.iter().zip(b).map(|(a, b)| a * b).collect() };
        let blur = |plane: &[f32]| blur(plane, w, h, rows.clone(), &kernel);
        let (mx, my) = (blur(&x), blur(&y));
        let (mxx, myy, mxy) = (blur(&product(&x, &x)), blur(&product(&y, &y)), blur(&product(&x, &y)));
        // Sum the SSIM map over the region, per row, in row order.
        let sums: Vec<f64> = (0..rows.len())
            .into_par_iter()
            .map(|r| {
                let at = |plane: &[f32], i: usize| plane[r * w + i];
                cols.clone()
                    .map(|i| {
                        let (ux, uy) = (at(&mx, i), at(&my, i));
                        let (vx, vy) = (at(&mxx, i) - ux * ux, at(&myy, i) - uy * uy);
                        let cxy = at(&mxy, i) - ux * uy;
                        let num = (2.0 * ux * uy + C1) * (2.0 * cxy + C2);
                        let den = (ux * ux + uy * uy + C1) * (vx + vy + C2);
                        f64::from(num / den)
                    })
                    .sum()
            })
            .collect();
        total += sums.iter().sum::<f64>();
    }
    Ok(total / (3.0 * region.pixel_count() as f64))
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

/// Channel `channel` of `image` over `crop`, clamped to `[0, 1]` and sRGB encoded, row-major.
fn encoded_channel(image: &Image, crop: Region, channel: usize) -> Vec<f32> {
    let (x0, x1) = (crop.x0 as usize, crop.x1 as usize);
    let rows: Vec<Vec<f32>> = (crop.y0..crop.y1)
        .into_par_iter()
        .map(|j| image.row(j)[x0..x1].iter().map(|t| srgb_encode(t[channel])).collect())
        .collect();
    rows.concat()
}

/// Linear `v` clamped to `[0, 1]` (NaN → 0), sRGB encoded by linear interpolation in a table
/// of 4096 intervals; within 2e-5 of [`color::linear_to_srgb`] (the curve's curvature is
/// largest just above the knee: h²/8 · |f''| ≈ 1.8e-5 there).
#[inline]
fn srgb_encode(v: f32) -> f32 {
    const N: usize = 4096;
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    let table = TABLE.get_or_init(|| (0..=N).map(|i| color::linear_to_srgb(i as f32 / N as f32)).collect());
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    let p = v * N as f32;
    let i = (p as usize).min(N - 1);
    let f = p - i as f32;
    table[i] + f * (table[i + 1] - table[i])
}

/// `plane` (`w × h`, row-major) blurred by `kernel` in x then y, kept for output rows `rows`
/// only; the window is clipped at the plane's border and renormalised there.
fn blur(
    plane: &[f32],
    w: usize,
    h: usize,
    rows: std::ops::Range<usize>,
    kernel: &[f32; 2 * RADIUS + 1],
) -> Vec<f32> {
    let mut across = vec![0f32; w * h];
    across.par_chunks_mut(w).zip(plane.par_chunks(w)).for_each(|(dst, src)| blur_line(src, dst, kernel));
    let mut out = vec![0f32; w * rows.len()];
    out.par_chunks_mut(w).enumerate().for_each(|(r, dst)| {
        let j = rows.start + r;
        let (lo, hi) = (j.saturating_sub(RADIUS), (j + RADIUS).min(h - 1));
        let norm: f32 = (lo..=hi).map(|jj| kernel[jj + RADIUS - j]).sum();
        for jj in lo..=hi {
            let weight = kernel[jj + RADIUS - j] / norm;
            for (d, s) in dst.iter_mut().zip(&across[jj * w..(jj + 1) * w]) {
                *d += weight * s;
            }
        }
    });
    out
}

/// One line of `src` blurred into `dst`: full windows in the interior (vectorisable), clipped
/// and renormalised ones within `RADIUS` of either end.
fn blur_line(src: &[f32], dst: &mut [f32], kernel: &[f32; 2 * RADIUS + 1]) {
    let n = src.len();
    if n > 2 * RADIUS {
        let inner = &mut dst[RADIUS..n - RADIUS];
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

    #[test]
    fn encoding_table_is_within_its_bound() {
        // The bound stated on srgb_encode, checked on a sweep 16× finer than the table.
        let worst = (0..=65_536)
            .map(|i| i as f32 / 65_536.0)
            .map(|v| (srgb_encode(v) - color::linear_to_srgb(v)).abs())
            .fold(0f32, f32::max);
        assert!(worst < 2e-5, "worst table error {worst}");
        assert_eq!(srgb_encode(f32::NAN), 0.0);
        assert_eq!(srgb_encode(7.0), srgb_encode(1.0));
    }

    #[test]
    fn blur_keeps_constants_and_clips_at_borders() {
        // Renormalised clipped windows keep a constant (to f32 rounding of 11 terms: 1e-6).
        for (w, h) in [(1, 1), (3, 20), (11, 11), (12, 7), (40, 3)] {
            let plane = vec![0.75f32; w * h];
            let out = blur(&plane, w, h, 0..h, &kernel());
            assert!(out.iter().all(|v| (v - 0.75).abs() < 1e-6), "{w}×{h}");
        }
        // A unit impulse in the corner spreads with the clipped window's weights.
        let mut plane = vec![0f32; 20 * 20];
        plane[0] = 1.0;
        let out = blur(&plane, 20, 20, 0..20, &kernel());
        let k = kernel();
        let clipped: f32 = k[RADIUS..].iter().sum();
        assert!((out[0] - (k[RADIUS] / clipped).powi(2)).abs() < 1e-6);
        assert_eq!(out[6], 0.0, "beyond the window's reach");
    }
}
