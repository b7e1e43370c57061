//! Image quality against a reference: PSNR, SSIM, FLIP, and the spectral split of the error
//! into blur and aliasing (issue #5; ALGORITHMS.md §15).
//!
//! Every metric compares a *test* image with a *reference* image of the same size over a
//! [`Region`] (the whole image, or e.g. the distant [`Region::top_half`] of a plane to the
//! horizon). Images are texmap's linear-light premultiplied RGBA; comparing them composited
//! over black is comparing their RGB, so alpha is ignored everywhere.
//!
//! # Definitions
//!
//! - **PSNR** ([`psnr`]): `10·log10(MAX² / MSE)` with `MAX = 1`, the MSE taken over R, G and B
//!   of the region's pixels in linear light (alpha ignored). HDR values above 1 count as they
//!   are (no clamping), so an HDR error can make the PSNR negative. `MSE = 0` gives `+∞`.
//! - **SSIM** ([`ssim`]; Wang, Bovik, Sheikh & Simoncelli, *Image Quality Assessment: From
//!   Error Visibility to Structural Similarity*, IEEE TIP 2004): per pixel
//!   `((2 μx μy + C1)(2 σxy + C2)) / ((μx² + μy² + C1)(σx² + σy² + C2))` with local moments
//!   from an 11×11 Gaussian window of σ = 1.5, `C1 = (0.01 L)²`, `C2 = (0.03 L)²`, `L = 1`.
//!   Computed on each of R, G, B after clamping to `[0, 1]` and sRGB encoding (not quantised),
//!   because SSIM is a perceptual measure and is meant, as in common practice, for
//!   display-encoded values; averaged over the three channels and the region's pixels. Windows
//!   reach outside the region (into the rest of the image) but are clipped at the image
//!   border, where their weights are renormalised to sum to 1. SSIM of an image with itself
//!   is exactly 1.
//! - **FLIP** ([`flip`]; Andersson, Nilsson, Akenine-Möller, Oskarsson, Åström & Fairchild,
//!   *FLIP: A Difference Evaluator for Alternating Images*, HPG 2020): NVIDIA's LDR-FLIP, run
//!   through the `nv-flip` crate on 8-bit sRGB encodings of both images (RGB clamped to
//!   `[0, 1]`), at 67 pixels per degree. The per-pixel map (in `[0, 1]`) is kept, so one FLIP
//!   run serves every region: [`Flip::mean`], [`Flip::percentile`].
//! - **Blur and aliasing** ([`spectral`]): see [`spectral`](spectral()) for the definition: the
//!   least-squares gain of the reference's content per radial frequency band (blur = the
//!   fraction of the reference's AC energy lost) and the energy of what the test has and the
//!   reference has not (aliasing, noise), relative to the reference's AC energy.
//!
//! Metrics are deterministic: the same value for any number of threads (sums are formed per
//! row, then added in row order).

mod flip;
mod psnr;
mod spectral;
mod ssim;

pub use self::flip::{flip, Flip, PIXELS_PER_DEGREE};
pub use self::psnr::{error_map, psnr};
pub use self::spectral::{spectral, Spectral, BAND_WIDTH, FLAT_FLOOR_RMS, SECTORS};
pub use self::ssim::ssim;

use crate::error::{Error, Result};
use crate::texture::Image;

/// A rectangle of pixels `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Region {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl Region {
    /// Every pixel of `image`.
    pub fn whole(image: &Image) -> Self {
        Self { x0: 0, y0: 0, x1: image.width(), y1: image.height() }
    }

    /// Rows `[0, ⌈height / 2⌉)` of `image`: the distant half of a plane to the horizon.
    ///
    /// For an odd height the middle row counts as top, so a 1-row image is its own top half.
    pub fn top_half(image: &Image) -> Self {
        Self { x0: 0, y0: 0, x1: image.width(), y1: image.height().div_ceil(2) }
    }

    /// Columns in the region (0 when empty).
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows in the region (0 when empty).
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// Pixels in the region.
    pub fn pixel_count(&self) -> u64 {
        u64::from(self.width()) * u64::from(self.height())
    }

    /// The region clipped to a `width × height` image (possibly empty).
    pub fn clipped(&self, width: u32, height: u32) -> Self {
        let (x1, y1) = (self.x1.min(width), self.y1.min(height));
        Self { x0: self.x0.min(x1), y0: self.y0.min(y1), x1, y1 }
    }

    /// Check that the region is non-empty and inside a `width × height` image.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `region`.
    pub fn check(&self, width: u32, height: u32) -> Result<()> {
        if self.x0 >= self.x1 || self.y0 >= self.y1 {
            return Err(Error::invalid("region", format!("{self} is empty")));
        }
        if self.x1 > width || self.y1 > height {
            return Err(Error::invalid(
                "region",
                format!("{self} reaches outside the {width}×{height} image"),
            ));
        }
        Ok(())
    }
}

impl std::fmt::Display for Region {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}, {}) × [{}, {})", self.x0, self.x1, self.y0, self.y1)
    }
}

/// Everything the report shows for one image against its reference, over one region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// PSNR in dB ([`psnr`]); `+∞` when equal.
    pub psnr_db: f64,
    /// Mean SSIM ([`ssim`]); 1 when equal.
    pub ssim: f64,
    /// Mean FLIP error ([`Flip::mean`]); 0 when equal.
    pub flip_mean: f64,
    /// 95th percentile of the FLIP error ([`Flip::percentile`]).
    pub flip_p95: f64,
}

/// PSNR, SSIM and FLIP (mean and 95th percentile) of `test` against `reference` over `region`.
///
/// Runs FLIP on the whole image; for several regions of one image pair use
/// [`quality_regions`], which runs it once.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `reference` when the sizes differ, or `region` when it
/// is empty or reaches outside the images.
pub fn quality(test: &Image, reference: &Image, region: Region) -> Result<Quality> {
    Ok(quality_regions(test, reference, &[region])?.remove(0))
}

/// [`quality`] over each of `regions`, with one FLIP run and one SSIM map for all of them.
///
/// # Errors
/// As [`quality`], for any of the regions.
pub fn quality_regions(test: &Image, reference: &Image, regions: &[Region]) -> Result<Vec<Quality>> {
    check_pair(test, reference)?;
    for region in regions {
        region.check(test.width(), test.height())?;
    }
    let Some(bounds) = regions.iter().copied().reduce(|a, b| Region {
        x0: a.x0.min(b.x0),
        y0: a.y0.min(b.y0),
        x1: a.x1.max(b.x1),
        y1: a.y1.max(b.y1),
    }) else {
        return Ok(Vec::new());
    };
    // FLIP once for the image, SSIM once for all the regions' bounds.
    let map = flip(test, reference)?;
    let ssim_map = ssim::SsimMap::new(test, reference, bounds);
    regions
        .iter()
        .map(|&region| {
            Ok(Quality {
                psnr_db: psnr(test, reference, region)?,
                ssim: ssim_map.mean(region),
                flip_mean: map.mean(region),
                flip_p95: map.percentile(region, 95.0),
            })
        })
        .collect()
}

/// Check that `test` and `reference` have the same size.
fn check_pair(test: &Image, reference: &Image) -> Result<()> {
    if (test.width(), test.height()) != (reference.width(), reference.height()) {
        return Err(Error::invalid(
            "reference",
            format!(
                "size {}×{} differs from the test image's {}×{}",
                reference.width(),
                reference.height(),
                test.width(),
                test.height()
            ),
        ));
    }
    Ok(())
}

/// Check the pair and the region together (what every region metric does first).
fn check_inputs(test: &Image, reference: &Image, region: Region) -> Result<()> {
    check_pair(test, reference)?;
    region.check(test.width(), test.height())
}

/// Sum `f(row)` over the region's rows in row order, so the sum does not depend on threads.
fn sum_rows(region: Region, f: impl Fn(u32) -> f64 + Sync + Send) -> f64 {
    use rayon::prelude::*;
    let rows: Vec<f64> = (region.y0..region.y1).into_par_iter().map(f).collect();
    rows.iter().sum()
}
