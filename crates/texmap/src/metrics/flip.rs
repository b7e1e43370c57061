//! FLIP (Andersson et al. 2020) through NVIDIA's C++ implementation, the `nv-flip` crate.

use std::sync::OnceLock;

use rayon::prelude::*;

use super::{check_pair, Region};
use crate::color;
use crate::error::Result;
use crate::texture::Image;

/// Pixels per degree of visual angle FLIP assumes: 67, FLIP's default (a 0.7 m viewing
/// distance from a 0.7 m wide 3840-pixel monitor).
pub const PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// A per-pixel FLIP error map of a test image against a reference, values in `[0, 1]`.
///
/// Made once per image pair by [`flip`]; [`Flip::mean`] and [`Flip::percentile`] then pool
/// it over any region.
#[derive(Clone, Debug, PartialEq)]
pub struct Flip {
    map: Vec<f32>,
    width: u32,
    height: u32,
}

/// The LDR-FLIP map of `test` against `reference`, on 8-bit sRGB encodings of their RGB.
///
/// RGB (premultiplied, i.e. composited over black) is clamped to `[0, 1]` (NaN → 0), sRGB
/// encoded and rounded to 8 bits exactly as [`color::encode_u8`]; FLIP itself is NVIDIA's
/// reference C++ code (single-threaded), at [`PIXELS_PER_DEGREE`].
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `reference` when the sizes differ.
pub fn flip(test: &Image, reference: &Image) -> Result<Flip> {
    check_pair(test, reference)?;
    let (width, height) = (test.width(), test.height());
    let image = |image: &Image| nv_flip::FlipImageRgb8::with_data(width, height, &srgb8(image));
    let map = nv_flip::flip(image(reference), image(test), PIXELS_PER_DEGREE).to_vec();
    Ok(Flip { map, width, height })
}

impl Flip {
    /// The per-pixel error of the whole image, row-major, `width × height` values in `[0, 1]`.
    pub fn map(&self) -> &[f32] {
        &self.map
    }

    /// Width of the map in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height of the map in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Mean error over `region`, clipped to the map; NaN when the clipped region is empty.
    pub fn mean(&self, region: Region) -> f64 {
        let region = region.clipped(self.width, self.height);
        let sum: f64 = self.rows(region).flatten().map(|&v| f64::from(v)).sum();
        sum / region.pixel_count() as f64
    }

    /// The `p`-th percentile (`p` in percent, clamped to `[0, 100]`) of the error over
    /// `region`, clipped to the map, interpolated linearly between the nearest ranks (so
    /// `p = 0` is the minimum and `p = 100` the maximum).
    ///
    /// NaN when the clipped region is empty or `p` is NaN.
    pub fn percentile(&self, region: Region, p: f64) -> f64 {
        let region = region.clipped(self.width, self.height);
        let mut values: Vec<f32> = self.rows(region).flatten().copied().collect();
        if values.is_empty() || p.is_nan() {
            return f64::NAN;
        }
        let position = p.clamp(0.0, 100.0) / 100.0 * (values.len() - 1) as f64;
        let below = position.floor() as usize;
        let (_, &mut low, above) = values.select_nth_unstable_by(below, f32::total_cmp);
        let high = above.iter().copied().min_by(f32::total_cmp).unwrap_or(low);
        let fraction = position - below as f64;
        f64::from(low) + fraction * (f64::from(high) - f64::from(low))
    }

    /// The map's rows over a region already clipped to it.
    fn rows(&self, region: Region) -> impl Iterator<Item = &[f32]> {
        let w = self.width as usize;
        (region.y0..region.y1)
            .map(move |j| &self.map[j as usize * w..][region.x0 as usize..region.x1 as usize])
    }
}

/// Tightly packed 8-bit sRGB RGB of `image`.
fn srgb8(image: &Image) -> Vec<u8> {
    image.texels().par_iter().flat_map_iter(|t| [encode(t.x), encode(t.y), encode(t.z)]).collect()
}

/// [`color::encode_u8`] by table: a first guess from 4096 equal steps of linear light, then at
/// most a few steps up the code thresholds.
#[inline]
fn encode(v: f32) -> u8 {
    const N: usize = 4096;
    struct Tables {
        /// `thresholds[c]`: the least f32 that [`color::encode_u8`] codes above `c`.
        thresholds: [f32; 255],
        /// The code of linear value `i / N`.
        guess: Vec<u8>,
    }
    static TABLES: OnceLock<Tables> = OnceLock::new();
    let tables = TABLES.get_or_init(|| Tables {
        thresholds: std::array::from_fn(|c| least_coded_above(c as u8)),
        guess: (0..=N).map(|i| color::encode_u8(i as f32 / N as f32)).collect(),
    });
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    let mut code = tables.guess[(v * N as f32) as usize];
    while code < 255 && v >= tables.thresholds[usize::from(code)] {
        code += 1;
    }
    code
}

/// The least f32 in `[0, 1]` that [`color::encode_u8`] codes above `c`, by bisection on the
/// bit patterns (which order non-negative floats), so the table agrees with it exactly.
fn least_coded_above(c: u8) -> f32 {
    let (mut lo, mut hi) = (0u32, 1f32.to_bits());
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if color::encode_u8(f32::from_bits(mid)) > c {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    f32::from_bits(lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_encoding_matches_the_exact_one() {
        // Every value on a sweep much finer than one code (2^-20 steps) and the ends.
        let disagree = (0..=1 << 20)
            .map(|i| i as f32 / (1 << 20) as f32)
            .chain([-1.0, 2.0, f32::NAN, f32::INFINITY])
            .filter(|&v| encode(v) != color::encode_u8(v))
            .count();
        assert_eq!(disagree, 0);
    }
}
