//! Blur and aliasing from the 2-D spectrum: per radial band, the part of the test image that
//! is the reference scaled, and the part that is not.

use rayon::prelude::*;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

use super::{check_inputs, Region};
use crate::error::Result;
use crate::texture::{Image, Rgba};

/// Width of one radial frequency band, in cycles per pixel.
pub const BAND_WIDTH: f64 = 1.0 / 32.0;
/// Bands from 0 up to the corner of the frequency plane, `√½ ≈ 0.707` cycles per pixel.
const BANDS: usize = 23;
/// Cells of the frequency plane: bands × orientation sectors.
const CELLS: usize = BANDS * SECTORS;
/// RMS luminance contrast of the floor that normalises a flat reference: the measures are
/// divided by at least the windowed energy of a pattern of this RMS.
pub const FLAT_FLOOR_RMS: f64 = 1e-3;
/// Orientation sectors per band: the gain is fitted per band and orientation (over `[0, π)`,
/// the spectrum of a real image being symmetric), so anisotropic blur — a square footprint
/// on an elongated ellipse — is not averaged away by the other directions.
pub const SECTORS: usize = 8;
/// A band whose reference energy is below this fraction of the normaliser has no gain (0).
const NEGLIGIBLE: f64 = 1e-12;

/// The spectral comparison of a test image with its reference over one region.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectral {
    /// Energy of the test's content that is not the reference's, relative to the reference's
    /// AC energy: aliasing, plus noise and any other foreign content. 0 when equal.
    pub aliasing: f64,
    /// Fraction of the reference's AC energy the test lost. 0 when equal.
    pub blur: f64,
    /// Per band `b` (frequencies `[b, b + 1) · BAND_WIDTH` cycles per pixel): the
    /// least-squares gain `g_b` of the reference's content in the test (0 where the
    /// reference has none).
    pub gain: Vec<f64>,
    /// Per band: the reference's energy `E_R(b)`.
    pub reference_energy: Vec<f64>,
    /// Per band: the test's energy.
    pub test_energy: Vec<f64>,
    /// Per band: the residual energy `Σ |T − g_c R|²` of its cells.
    pub residual_energy: Vec<f64>,
    /// What blur and aliasing are divided by: `max(Σ_b E_R(b), floor)`.
    pub normaliser: f64,
}

impl Spectral {
    /// The centre frequency of band `b`, in cycles per pixel.
    pub fn band_centre(b: usize) -> f64 {
        (b as f64 + 0.5) * BAND_WIDTH
    }
}

/// Blur and aliasing of `test` against `reference` over `region`, from their 2-D spectra.
///
/// The definition (issue #5; ALGORITHMS.md §15, "compare DFTs"): take the luminance (Rec. 709
/// weights `0.2126 R + 0.7152 G + 0.0722 B`, linear light) of both images over the region,
/// subtract each one's mean, multiply both by the same separable Hann window
/// `sin²(π (x + ½) / n)`, and take the 2-D DFT, `T` and `R`, scaled so that energies are
/// those of the windowed images (Parseval). Split the frequency plane into cells: radial
/// bands of width [`BAND_WIDTH`] = 1/32 cycle per pixel up to the corner (23 bands), each cut
/// into [`SECTORS`] = 8 orientation sectors of 22.5° over `[0°, 180°)`. In cell `c`,
/// `g_c = Re Σ T·conj(R) / Σ |R|²` is the least-squares gain of the reference's content (0
/// when `Σ |R|²` is below 1e-12 of the normaliser). Then
///
/// - `blur = Σ_c max(0, 1 − g_c)² E_R(c) / E`: the fraction of the reference's AC energy lost;
/// - `aliasing = Σ_c Σ |T − g_c R|² / E`: the energy of content the reference does not have,
///   relative to its AC energy (aliasing, noise, anything foreign);
///
/// with `E = max(Σ_c E_R(c), floor)` and the floor the windowed energy of a luminance pattern
/// of RMS [`FLAT_FLOOR_RMS`] = 1e-3, so a flat reference region gives finite values (its
/// aliasing is then the test's AC energy in units of that pattern's).
///
/// The gain is fitted per cell, not per frequency: a test whose response varies inside a
/// cell (a Gaussian blur does, a little) shows that variation as a small residual. Fitting
/// per orientation matters for anisotropic footprints: trilinear's square footprint on a
/// 45° ellipse loses the reference's content in some directions while it keeps (or aliases)
/// others, which a radial band alone would average away. The per-band vectors in
/// [`Spectral`] sum the sectors of each band.
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `reference` when the sizes differ, or `region`
/// when it is empty or reaches outside the images.
pub fn spectral(test: &Image, reference: &Image, region: Region) -> Result<Spectral> {
    check_inputs(test, reference, region)?;
    let (w, h) = (region.width() as usize, region.height() as usize);
    let (window_x, window_y) = (hann(w), hann(h));

    // Both real signals in one complex FFT: z = t + i·r.
    let (t, mean_t) = luminance(test, region);
    let (r, mean_r) = luminance(reference, region);
    let mut z: Vec<Complex<f64>> = vec![Complex::default(); w * h];
    z.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
        for (i, z) in row.iter_mut().enumerate() {
            let weight = window_x[i] * window_y[j];
            *z = Complex::new((t[j * w + i] - mean_t) * weight, (r[j * w + i] - mean_r) * weight);
        }
    });
    let mut planner = FftPlanner::new();
    fft_rows(&mut z, w, &*planner.plan_fft_forward(w));
    let mut z = transpose(&z, w, h);
    fft_rows(&mut z, h, &*planner.plan_fft_forward(h));
    // Now z[kx·h + ky] = Z(kx, ky).

    // Per band sums |T|², |R|², Re T·conj(R), per kx, added in kx order.
    let frequency = |k: usize, n: usize| (if 2 * k > n { k as f64 - n as f64 } else { k as f64 }) / n as f64;
    let fy: Vec<f64> = (0..h).map(|ky| frequency(ky, h)).collect();
    let fy2: Vec<f64> = fy.iter().map(|f| f * f).collect();
    let columns: Vec<[[f64; 3]; CELLS]> = (0..w)
        .into_par_iter()
        .map(|kx| {
            let mut sums = [[0.0; 3]; CELLS];
            let fx = frequency(kx, w);
            let fx2 = fx * fx;
            let mirror = &z[((w - kx) % w) * h..][..h];
            for (ky, &z1) in z[kx * h..][..h].iter().enumerate() {
                let z2 = mirror[(h - ky) % h].conj();
                let tk = (z1 + z2) * 0.5;
                let d = z1 - z2;
                let rk = Complex::new(d.im * 0.5, -d.re * 0.5);
                let band = (((fx2 + fy2[ky]).sqrt() / BAND_WIDTH) as usize).min(BANDS - 1);
                let angle = fy[ky].atan2(fx).rem_euclid(std::f64::consts::PI);
                let sector = ((angle / std::f64::consts::PI * SECTORS as f64) as usize).min(SECTORS - 1);
                let s = &mut sums[band * SECTORS + sector];
                s[0] += tk.norm_sqr();
                s[1] += rk.norm_sqr();
                s[2] += tk.re * rk.re + tk.im * rk.im;
            }
            sums
        })
        .collect();
    let mut sums = [[0.0; 3]; CELLS];
    for column in &columns {
        for (total, part) in sums.iter_mut().zip(column) {
            for (a, b) in total.iter_mut().zip(part) {
                *a += b;
            }
        }
    }

    // Energies of the windowed images (Parseval: Σ |X_k|² = N Σ |x|²), per cell.
    let n = (w * h) as f64;
    let window_energy =
        window_x.iter().map(|v| v * v).sum::<f64>() * window_y.iter().map(|v| v * v).sum::<f64>();
    let floor = FLAT_FLOOR_RMS * FLAT_FLOOR_RMS * window_energy;
    let normaliser = (sums.iter().map(|s| s[1]).sum::<f64>() / n).max(floor);
    // Per cell: the gain, the residual Σ |T − g R|² = E_T − 2 g C + g² E_R, the energy lost.
    let (mut residual_energy, mut lost) = (vec![0.0; BANDS], 0.0);
    for (c, s) in sums.iter().enumerate() {
        let (et, er, cross) = (s[0] / n, s[1] / n, s[2] / n);
        // A cell the reference leaves (all but) empty has nothing to lose: its test content is
        // all residual, unless that too is below the rounding floor (at most 184 such cells of
        // 1e-12 each, so the measures lose under 2e-10 by this).
        if er > NEGLIGIBLE * normaliser {
            let g = cross / er;
            residual_energy[c / SECTORS] += (et - 2.0 * g * cross + g * g * er).max(0.0);
            lost += (1.0 - g).max(0.0).powi(2) * er;
        } else if et > NEGLIGIBLE * normaliser {
            residual_energy[c / SECTORS] += et;
        }
    }
    // Per band (all orientations together), for the report.
    let band = |k: usize| -> Vec<f64> {
        (0..BANDS)
            .map(|b| sums[b * SECTORS..(b + 1) * SECTORS].iter().map(|s| s[k]).sum::<f64>() / n)
            .collect()
    };
    let (test_energy, reference_energy, cross) = (band(0), band(1), band(2));
    let gain: Vec<f64> =
        (0..BANDS)
            .map(|b| {
                if reference_energy[b] > NEGLIGIBLE * normaliser {
                    cross[b] / reference_energy[b]
                } else {
                    0.0
                }
            })
            .collect();
    Ok(Spectral {
        aliasing: residual_energy.iter().sum::<f64>() / normaliser,
        blur: lost / normaliser,
        gain,
        reference_energy,
        test_energy,
        residual_energy,
        normaliser,
    })
}

/// The Hann window of `n` samples at pixel centres, `sin²(π (x + ½) / n)` (never 0; 1 for
/// `n = 1`).
fn hann(n: usize) -> Vec<f64> {
    (0..n).map(|x| (std::f64::consts::PI * (x as f64 + 0.5) / n as f64).sin().powi(2)).collect()
}

/// Rec. 709 luminance of `image` over `region`, row-major, and its mean (summed in row order).
fn luminance(image: &Image, region: Region) -> (Vec<f64>, f64) {
    let (x0, x1) = (region.x0 as usize, region.x1 as usize);
    let y = |t: &Rgba| 0.2126 * f64::from(t.x) + 0.7152 * f64::from(t.y) + 0.0722 * f64::from(t.z);
    let rows: Vec<Vec<f64>> = (region.y0..region.y1)
        .into_par_iter()
        .map(|j| image.row(j)[x0..x1].iter().map(y).collect())
        .collect();
    let sum: f64 = rows.iter().map(|row| row.iter().sum::<f64>()).sum();
    (rows.concat(), sum / region.pixel_count() as f64)
}

/// The in-place DFT of each row of length `len`.
fn fft_rows(data: &mut [Complex<f64>], len: usize, fft: &dyn Fft<f64>) {
    const ROWS_PER_TASK: usize = 16;
    data.par_chunks_mut(len * ROWS_PER_TASK).for_each_init(
        || vec![Complex::default(); fft.get_inplace_scratch_len()],
        |scratch, rows| fft.process_with_scratch(rows, scratch),
    );
}

/// The transpose of a `w × h` row-major array (`h × w` stored as `w` rows of `h`).
fn transpose(src: &[Complex<f64>], w: usize, h: usize) -> Vec<Complex<f64>> {
    // Blocks of 16 destination rows read 16 adjacent source values per source row.
    const BLOCK: usize = 16;
    let mut dst = vec![Complex::default(); w * h];
    dst.par_chunks_mut(h * BLOCK).enumerate().for_each(|(block, chunk)| {
        let (i0, rows) = (block * BLOCK, chunk.len() / h);
        for j in 0..h {
            for (di, &v) in src[j * w + i0..][..rows].iter().enumerate() {
                chunk[di * h + j] = v;
            }
        }
    });
    dst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_reach_the_corner() {
        assert_eq!(BANDS, (0.5f64.sqrt() / BAND_WIDTH) as usize + 1);
    }

    #[test]
    fn transpose_moves_every_element() {
        let (w, h) = (37, 19);
        let src: Vec<Complex<f64>> = (0..w * h).map(|k| Complex::new(k as f64, 0.0)).collect();
        let dst = transpose(&src, w, h);
        for j in 0..h {
            for i in 0..w {
                assert_eq!(dst[i * h + j], src[j * w + i]);
            }
        }
    }
}
