//! Procedural test textures for the built-in scenes: a zone plate and a texture with natural
//! image statistics (fBm noise, hard edges, text-like strokes). Deterministic for a seed.

use glam::Vec4;
use rayon::prelude::*;

use crate::error::Result;
use crate::texture::{check_size, Image, Rgba};

/// A `size × size` zone plate `0.5 + 0.5 cos(π r²/size)` (grey, opaque), `r` the distance of a
/// texel centre from the texture's centre: the local frequency `r/size` cycles per texel grows
/// linearly from 0 at the centre to the texture's Nyquist limit, 0.5, at the middle of each
/// edge.
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `size` for 0 or a too large size.
pub fn zone_plate(size: u32) -> Result<Image> {
    check_size("size", size, size)?;
    let n = f64::from(size);
    let c = n / 2.0;
    let texels = (0..size)
        .into_par_iter()
        .flat_map_iter(|j| {
            (0..size).map(move |i| {
                let (x, y) = (f64::from(i) + 0.5 - c, f64::from(j) + 0.5 - c);
                let g = (0.5 + 0.5 * (std::f64::consts::PI * (x * x + y * y) / n).cos()) as f32;
                Vec4::new(g, g, g, 1.0)
            })
        })
        .collect();
    Image::from_texels(size, size, texels)
}

/// A `width × height` texture with natural image statistics: two octave sums of value noise
/// (fBm, 1/f amplitude, periods from a quarter of the width down to 2 texels) colouring the
/// ground, hard-edged discs and rotated rectangles over it, and lines of short dark strokes
/// like text. Feature sizes are relative to the width, so a small texture is a shrunk large
/// one, detailed down to the texel. Opaque, linear light.
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `size` for a zero or too large size.
pub fn natural(width: u32, height: u32, seed: u64) -> Result<Image> {
    check_size("size", width, height)?;
    let scale = f64::from(width);
    // The ground: fBm in two fields, one for the tone and one for the hue.
    let texels: Vec<Rgba> = (0..height)
        .into_par_iter()
        .flat_map_iter(|j| {
            (0..width).map(move |i| {
                let (x, y) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
                let tone = fbm(x, y, scale, seed) as f32;
                let hue = fbm(x + 977.0, y + 331.0, scale, seed ^ 0x5a5a) as f32;
                let earth = Vec4::new(0.32, 0.22, 0.12, 1.0);
                let moss = Vec4::new(0.10, 0.26, 0.08, 1.0);
                let base = earth.lerp(moss, hue.clamp(0.0, 1.0));
                (base * (0.25 + 1.5 * tone.clamp(0.0, 1.0))).with_w(1.0)
            })
        })
        .collect();
    let mut image = Image::from_texels(width, height, texels)?;
    let mut rng = Lcg(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    // Hard edges: discs and rotated rectangles of flat colours.
    for k in 0..48 {
        let (cx, cy) = (rng.next() * f64::from(width), rng.next() * f64::from(height));
        let size = (0.01 + 0.06 * rng.next()) * scale;
        let colour =
            (Vec4::new(rng.next() as f32, rng.next() as f32, rng.next() as f32, 0.0) * 0.9).with_w(1.0);
        if k % 2 == 0 {
            fill(&mut image, cx, cy, size, colour, |dx, dy| dx * dx + dy * dy <= size * size);
        } else {
            let (s, c) = (rng.next() * std::f64::consts::PI).sin_cos();
            let aspect = 0.2 + 0.8 * rng.next();
            fill(&mut image, cx, cy, size, colour, |dx, dy| {
                let (a, b) = (c * dx + s * dy, -s * dx + c * dy);
                a.abs() <= size && b.abs() <= size * aspect
            });
        }
    }
    // Text: lines of "words" of 2–6 glyphs, each glyph 2–4 strokes in a cell.
    let glyph = (0.006 * scale).max(3.0);
    let stroke = (glyph / 6.0).max(0.5);
    let ink = Vec4::new(0.02, 0.02, 0.03, 1.0);
    let lines = ((f64::from(height) * 0.3) / (2.0 * glyph)) as u32;
    let top = f64::from(height) * 0.6;
    for line in 0..lines {
        let y = top + f64::from(line) * 2.0 * glyph;
        let mut x = f64::from(width) * 0.05;
        while x < f64::from(width) * 0.95 {
            let glyphs = 2 + (rng.next() * 5.0) as u32;
            for _ in 0..glyphs {
                for _ in 0..2 + (rng.next() * 3.0) as u32 {
                    let p = |v: f64| (v * 2.0).round() / 2.0;
                    let (x0, y0) = (x + p(rng.next()) * glyph * 0.8, y + p(rng.next()) * glyph);
                    let (x1, y1) = (x + p(rng.next()) * glyph * 0.8, y + p(rng.next()) * glyph);
                    segment(&mut image, (x0, y0), (x1, y1), stroke, ink);
                }
                x += glyph;
            }
            x += glyph * 1.5;
        }
    }
    Ok(image)
}

/// Sum of value-noise octaves at texel point `(x, y)`, periods `scale/4, scale/8, …, 2`, each
/// octave's amplitude half the last (1/f), normalised to about `[0, 1]`.
fn fbm(x: f64, y: f64, scale: f64, seed: u64) -> f64 {
    let (mut sum, mut norm) = (0.0, 0.0);
    let (mut period, mut amplitude) = ((scale / 4.0).max(2.0), 1.0);
    let mut octave = 0u64;
    while period >= 2.0 {
        sum += amplitude * value_noise(x / period, y / period, seed.wrapping_add(octave));
        norm += amplitude;
        period /= 2.0;
        amplitude *= 0.5;
        octave += 1;
    }
    sum / norm
}

/// Value noise: lattice values in `[0, 1]` from a hash, blended with the quintic smoothstep.
fn value_noise(x: f64, y: f64, seed: u64) -> f64 {
    let (fx, fy) = (x.floor(), y.floor());
    let (ix, iy) = (fx as i64, fy as i64);
    let smooth = |t: f64| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let (a, b) = (smooth(x - fx), smooth(y - fy));
    let v = |i: i64, j: i64| lattice(i, j, seed);
    let top = v(ix, iy) * (1.0 - a) + v(ix + 1, iy) * a;
    let bottom = v(ix, iy + 1) * (1.0 - a) + v(ix + 1, iy + 1) * a;
    top * (1.0 - b) + bottom * b
}

/// A hash of a lattice point, uniform in `[0, 1)`.
fn lattice(i: i64, j: i64, seed: u64) -> f64 {
    let mut z = (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ (j as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f)
        ^ seed.wrapping_mul(0x1656_67b1_9e37_79f9);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// Paint `colour` on the texels (centres) within `reach` of `(cx, cy)` where `inside(dx, dy)`.
fn fill(image: &mut Image, cx: f64, cy: f64, reach: f64, colour: Rgba, inside: impl Fn(f64, f64) -> bool) {
    let (w, h) = (image.width(), image.height());
    let span = |c: f64, n: u32| {
        let lo = (c - reach - 1.0).floor().clamp(0.0, f64::from(n)) as u32;
        let hi = (c + reach + 1.0).ceil().clamp(0.0, f64::from(n)) as u32;
        lo..hi
    };
    for j in span(cy, h) {
        for i in span(cx, w) {
            if inside(f64::from(i) + 0.5 - cx, f64::from(j) + 0.5 - cy) {
                image.set(i, j, colour);
            }
        }
    }
}

/// Paint a stroke of half-width `radius` from `a` to `b` (a capsule).
fn segment(image: &mut Image, a: (f64, f64), b: (f64, f64), radius: f64, colour: Rgba) {
    let (cx, cy) = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = (dx * dx + dy * dy).max(1e-12);
    let reach = (len2.sqrt() / 2.0) + radius;
    fill(image, cx, cy, reach, colour, |px, py| {
        // Offset from a, projected onto the segment.
        let (qx, qy) = (px + cx - a.0, py + cy - a.1);
        let t = ((qx * dx + qy * dy) / len2).clamp(0.0, 1.0);
        let (ex, ey) = (qx - t * dx, qy - t * dy);
        ex * ex + ey * ey <= radius * radius
    });
}

/// A small deterministic generator for shape placement (64-bit LCG, top 53 bits).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zone_plate_is_one_at_the_centre_and_in_range() {
        let z = zone_plate(64).unwrap();
        // The texel nearest the centre: r² = 0.5, cos(π·0.5/64) ≈ 1.
        assert!(z.get(32, 32).x > 0.999);
        assert!(z.texels().iter().all(|t| (0.0..=1.0).contains(&t.x) && t.w == 1.0));
    }

    #[test]
    fn natural_texture_is_deterministic_opaque_and_detailed() {
        let a = natural(256, 128, 7).unwrap();
        let b = natural(256, 128, 7).unwrap();
        assert_eq!(a.texels(), b.texels());
        assert_ne!(natural(256, 128, 8).unwrap().texels(), a.texels());
        assert!(a.texels().iter().all(|t| t.is_finite() && t.w == 1.0 && t.min_element() >= 0.0));
        // Detail at the texel scale: neighbouring texels differ somewhere by a lot (edges) and
        // the mean absolute neighbour difference is well above zero (noise).
        let diffs: Vec<f32> = (0..128)
            .flat_map(|j| (0..255).map(move |i| (i, j)))
            .map(|(i, j)| (a.get(i + 1, j) - a.get(i, j)).abs().x)
            .collect();
        let max = diffs.iter().copied().fold(0.0, f32::max);
        let mean = diffs.iter().sum::<f32>() / diffs.len() as f32;
        assert!(max > 0.3 && mean > 0.005, "max {max}, mean {mean}");
    }
}
