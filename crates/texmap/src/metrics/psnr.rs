//! Per-pixel differences: PSNR and the error map.

use rayon::prelude::*;

use super::{check_inputs, check_pair, sum_rows, Region};
use crate::error::Result;
use crate::texture::{Image, Rgba};

/// PSNR of `test` against `reference` over `region`, in dB: `10·log10(1 / MSE)`.
///
/// The MSE is over R, G and B in linear light (alpha ignored), with `MAX = 1`; HDR values
/// above 1 count as they are. Equal images give `f64::INFINITY`; a NaN in either image makes
/// the result NaN.
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `reference` when the sizes differ, or `region`
/// when it is empty or reaches outside the images.
pub fn psnr(test: &Image, reference: &Image, region: Region) -> Result<f64> {
    check_inputs(test, reference, region)?;
    let (x0, x1) = (region.x0 as usize, region.x1 as usize);
    let sum = sum_rows(region, |j| {
        let (t, r) = (&test.row(j)[x0..x1], &reference.row(j)[x0..x1]);
        t.iter().zip(r).map(|(&t, &r)| rgb_squared_difference(t, r)).sum()
    });
    let mse = sum / (3.0 * region.pixel_count() as f64);
    Ok(if mse == 0.0 { f64::INFINITY } else { -10.0 * mse.log10() })
}

/// Per-pixel RMS over R, G, B of `test − reference` (linear light), row-major, for heat maps.
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `reference` when the sizes differ.
pub fn error_map(test: &Image, reference: &Image) -> Result<Vec<f32>> {
    check_pair(test, reference)?;
    Ok(test
        .texels()
        .par_iter()
        .zip(reference.texels())
        .map(|(&t, &r)| (rgb_squared_difference(t, r) / 3.0).sqrt() as f32)
        .collect())
}

/// `Σ (t − r)²` over R, G, B, in f64 (so dyadic differences are exact).
#[inline]
fn rgb_squared_difference(t: Rgba, r: Rgba) -> f64 {
    let d = |a: f32, b: f32| f64::from(a) - f64::from(b);
    let (dr, dg, db) = (d(t.x, r.x), d(t.y, r.y), d(t.z, r.z));
    dr * dr + dg * dg + db * db
}
