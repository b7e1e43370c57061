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
/// reference C++ code, at [`PIXELS_PER_DEGREE`]. That code is single-threaded here, so the
/// image is cut into one strip of rows per thread, each run with 12 rows of context on
/// either side: FLIP is per-pixel work and separable convolutions of radius at most 10 at 67
/// pixels per degree, clamped at the image border only, so the strips' maps are the whole
/// image's map bit for bit, for any thread count.
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `reference` when the sizes differ.
pub fn flip(test: &Image, reference: &Image) -> Result<Flip> {
    check_pair(test, reference)?;
    let (width, height) = (test.width(), test.height());
    let strips = (rayon::current_num_threads() as u32).min(height / MIN_STRIP_ROWS).max(1);
    Ok(Flip { map: flip_in_strips(test, reference, strips, HALO), width, height })
}

/// Rows of context each strip reads beyond its own: FLIP's widest filter reach at
/// [`PIXELS_PER_DEGREE`], with a margin. The colour filter's radius is
/// `⌈3 √(b_max / 2π²) · ppd⌉ = 10` (`b_max = 0.04`), the feature filter's
/// `⌈3 · ½ · 0.082 · ppd⌉ = 9` (FLIP's `sharedflip.h`); both read the inputs, not each
/// other's output, so the larger is enough.
const HALO: u32 = 12;
/// Strips are at least this many rows, so the halos stay a small part of the work.
const MIN_STRIP_ROWS: u32 = 64;

/// The FLIP map of the whole image, computed in `strips` strips of rows with `halo` rows of
/// context each.
fn flip_in_strips(test: &Image, reference: &Image, strips: u32, halo: u32) -> Vec<f32> {
    let (width, height) = (test.width(), test.height());
    let (test, reference) = (srgb8(test), srgb8(reference));
    let rows = height.div_ceil(strips);
    let parts: Vec<Vec<f32>> = (0..strips)
        .into_par_iter()
        .map(|s| {
            let (y0, y1) = ((s * rows).min(height), ((s + 1) * rows).min(height));
            if y0 == y1 {
                return Vec::new();
            }
            let (a0, a1) = (y0.saturating_sub(halo), (y1 + halo).min(height));
            let bytes = |b: &[u8]| b[(a0 * width * 3) as usize..(a1 * width * 3) as usize].to_vec();
            let image = |b: &[u8]| nv_flip::FlipImageRgb8::with_data(width, a1 - a0, &bytes(b));
            let map = nv_flip::flip(image(&reference), image(&test), PIXELS_PER_DEGREE).to_vec();
            map[((y0 - a0) * width) as usize..((y1 - a0) * width) as usize].to_vec()
        })
        .collect();
    parts.concat()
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
    use glam::Vec4;

    /// A busy opaque picture (colour edges, ramps and fine detail everywhere).
    fn picture(width: u32, height: u32, phase: f32) -> Image {
        Image::from_fn(width, height, |i, j| {
            let (x, y) = (i as f32, j as f32);
            let v = |k: f32| 0.5 + 0.5 * (k * x + 0.7 * y + phase * k + 0.002 * x * y).sin();
            Vec4::new(v(0.3), v(0.11), if (i / 7 + j / 5) % 2 == 0 { 0.9 } else { 0.1 }, 1.0)
        })
        .unwrap()
    }

    #[test]
    fn strips_give_the_whole_image_map_bit_for_bit() {
        let (test, reference) = (picture(90, 150, 0.4), picture(90, 150, 0.0));
        let whole = flip_in_strips(&test, &reference, 1, HALO);
        assert!(whole.iter().any(|&v| v > 0.05), "the pictures differ visibly");
        for strips in [2, 3, 5, 7] {
            assert!(flip_in_strips(&test, &reference, strips, HALO) == whole, "{strips} strips");
        }
        // Without enough context the seams differ: the halo is what makes strips exact.
        assert!(flip_in_strips(&test, &reference, 3, 4) != whole);
    }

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
