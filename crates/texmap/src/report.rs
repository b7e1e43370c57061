//! Drawing for reports: bitmap text labels, labelled contact sheets, rectangles and lines,
//! error heat maps with their colour bar, and scatter plots.
//!
//! Everything draws into [`Image`]s in linear RGBA, clipped to the image. Text uses the
//! public-domain 8×8 `font8x8` glyphs (ASCII), scaled by whole pixels; other characters draw
//! as `?`.

mod plot;

pub use self::plot::{Axes, Plot, PlotPoint};

use std::sync::OnceLock;

use glam::Vec4;

use crate::error::{Error, Result};
use crate::texture::{Image, Rgba};

/// Pixel height of one line of text at `scale`.
pub fn text_height(scale: u32) -> u32 {
    8 * scale
}

/// Pixel width of `text` at `scale`.
pub fn text_width(text: &str, scale: u32) -> u32 {
    text.chars().count() as u32 * 8 * scale
}

/// Draw `text` with its top-left corner at `(x, y)`, clipped to the image.
pub fn draw_text(image: &mut Image, x: u32, y: u32, text: &str, scale: u32, colour: Rgba) {
    let scale = scale.max(1);
    for (n, c) in text.chars().enumerate() {
        let code = if c.is_ascii() { c as usize } else { b'?' as usize };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let gx = x + n as u32 * 8 * scale;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let (px, py) = (gx + col * scale + dx, y + row as u32 * scale + dy);
                        if px < image.width() && py < image.height() {
                            image.set(px, py, colour);
                        }
                    }
                }
            }
        }
    }
}

/// Copy `tile` into `image` with its top-left corner at `(x, y)`, clipped.
pub fn blit(image: &mut Image, tile: &Image, x: u32, y: u32) {
    for j in 0..tile.height() {
        let py = y + j;
        if py >= image.height() {
            break;
        }
        for i in 0..tile.width().min(image.width().saturating_sub(x)) {
            image.set(x + i, py, tile.get(i, j));
        }
    }
}

/// Tiles side by side in a grid of `columns`, each under a label bar, on a dark background.
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `size` when the sheet would be too large or
/// there are no tiles.
pub fn contact_sheet(tiles: &[(String, &Image)], columns: u32) -> Result<Image> {
    const GAP: u32 = 8;
    const SCALE: u32 = 2;
    let columns = columns.clamp(1, tiles.len().max(1) as u32);
    let rows = (tiles.len() as u32).div_ceil(columns);
    let tile_w = tiles.iter().map(|(_, t)| t.width()).max().unwrap_or(0);
    let tile_h = tiles.iter().map(|(_, t)| t.height()).max().unwrap_or(0);
    let label_h = text_height(SCALE) + 2 * GAP;
    let cell_w = tile_w + GAP;
    let cell_h = tile_h + label_h;
    let mut sheet = Image::new(GAP + columns * cell_w, GAP + rows * cell_h, SHEET_BACKGROUND)?;
    for (n, (label, tile)) in tiles.iter().enumerate() {
        let (c, r) = (n as u32 % columns, n as u32 / columns);
        let (x, y) = (GAP + c * cell_w, GAP + r * cell_h);
        draw_text(&mut sheet, x, y + GAP / 2, label, SCALE, Vec4::ONE);
        blit(&mut sheet, tile, x, y + label_h - GAP);
    }
    Ok(sheet)
}

/// Fill the rectangle `[x, x + width) × [y, y + height)` with `colour`, clipped.
pub fn fill_rect(image: &mut Image, x: u32, y: u32, width: u32, height: u32, colour: Rgba) {
    let (x1, y1) = (x.saturating_add(width).min(image.width()), y.saturating_add(height).min(image.height()));
    for j in y..y1 {
        for i in x..x1 {
            image.set(i, j, colour);
        }
    }
}

/// Draw a one-pixel line from pixel `from` to pixel `to` (both included; Bresenham), clipped.
///
/// Endpoints may lie far outside the image: the segment is clipped to it first
/// (Liang–Barsky), so the cost is bounded by the image's size.
pub fn draw_line(image: &mut Image, from: (i64, i64), to: (i64, i64), colour: Rgba) {
    let Some(((x0, y0), (x1, y1))) = clip_segment(image, from, to) else {
        return;
    };
    let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
    let (sx, sy) = ((x1 - x0).signum(), (y1 - y0).signum());
    let (mut x, mut y, mut err) = (x0, y0, dx + dy);
    loop {
        if (0..i64::from(image.width())).contains(&x) && (0..i64::from(image.height())).contains(&y) {
            image.set(x as u32, y as u32, colour);
        }
        if x == x1 && y == y1 {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

/// The part of the segment inside the image's pixel box, endpoints rounded to pixels.
fn clip_segment(image: &Image, from: (i64, i64), to: (i64, i64)) -> Option<((i64, i64), (i64, i64))> {
    let (x0, y0) = (from.0 as f64, from.1 as f64);
    let (dx, dy) = (to.0 as f64 - x0, to.1 as f64 - y0);
    let (xmax, ymax) = (f64::from(image.width()) - 1.0, f64::from(image.height()) - 1.0);
    let (mut t0, mut t1) = (0f64, 1f64);
    for (p, q) in [(-dx, x0), (dx, xmax - x0), (-dy, y0), (dy, ymax - y0)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| ((x0 + t * dx).round() as i64, (y0 + t * dy).round() as i64);
    Some((at(t0), at(t1)))
}

/// Colour of NaN in [`heat_map`] and [`colour_map`]: a neutral mid grey.
pub const NAN_COLOUR: Rgba = Vec4::new(0.2, 0.2, 0.2, 1.0);

/// The heat-map colour of `t ∈ [0, 1]` (clamped; NaN → [`NAN_COLOUR`]), opaque linear RGB.
///
/// texmap's own perceptual map, built in OKLab (Ottosson 2020, a perceptually uniform
/// space): lightness rises linearly from 0.2 to 0.94 while the hue turns from violet
/// through blue, teal and green to yellow (300° → 100°), at a chroma of 0.085 rising
/// smoothly to 0.16 in the yellow-greens (everywhere at least 0.005 inside the sRGB gamut).
/// So luminance rises strictly with `t` (dark is small error), like viridis, and the map
/// reads in grey print.
pub fn colour_map(t: f32) -> Rgba {
    const STEPS: usize = 256;
    static TABLE: OnceLock<Vec<Rgba>> = OnceLock::new();
    if t.is_nan() {
        return NAN_COLOUR;
    }
    let table = TABLE.get_or_init(|| (0..=STEPS).map(|i| oklab_ramp(i as f64 / STEPS as f64)).collect());
    let p = t.clamp(0.0, 1.0) * STEPS as f32;
    let i = (p as usize).min(STEPS - 1);
    table[i].lerp(table[i + 1], p - i as f32)
}

/// The colour map's exact value at `t`, clamped to the gamut (which the path never leaves).
fn oklab_ramp(t: f64) -> Rgba {
    let [r, g, b] = ramp_linear_srgb(t).map(|v| v.clamp(0.0, 1.0) as f32);
    Vec4::new(r, g, b, 1.0)
}

/// The colour map's path at `t` in linear sRGB: OKLab lightness, hue and chroma as
/// [`colour_map`] describes.
fn ramp_linear_srgb(t: f64) -> [f64; 3] {
    let lightness = 0.2 + 0.74 * t;
    let hue = (300.0 - 200.0 * t).to_radians();
    let chroma = 0.085 + 0.075 * (-((t - 0.82) / 0.1).powi(2)).exp();
    oklab_to_linear_srgb(lightness, chroma * hue.cos(), chroma * hue.sin())
}

/// OKLab → linear sRGB (Ottosson 2020, "A perceptual color space for image processing").
fn oklab_to_linear_srgb(l: f64, a: f64, b: f64) -> [f64; 3] {
    let l_ = (l + 0.396_337_777_4 * a + 0.215_803_757_3 * b).powi(3);
    let m_ = (l - 0.105_561_345_8 * a - 0.063_854_172_8 * b).powi(3);
    let s_ = (l - 0.089_484_177_5 * a - 1.291_485_548_0 * b).powi(3);
    [
        4.076_741_662_1 * l_ - 3.307_711_591_3 * m_ + 0.230_969_929_2 * s_,
        -1.268_438_004_6 * l_ + 2.609_757_401_1 * m_ - 0.341_319_396_5 * s_,
        -0.004_196_086_3 * l_ - 0.703_418_614_7 * m_ + 1.707_614_701_0 * s_,
    ]
}

/// A `width × height` heat map of row-major `values` through [`colour_map`]: `0` darkest,
/// `max` and above brightest, NaN grey ([`NAN_COLOUR`]).
///
/// A `max` that is not finite and positive maps every number to the darkest colour (e.g. an
/// error map of identical images, whose maximum is 0).
///
/// # Errors
/// [`Error::InvalidArgument`] naming `values` when there are not `width × height` of them,
/// or `size` when the size is not a valid image size.
pub fn heat_map(values: &[f32], width: u32, height: u32, max: f32) -> Result<Image> {
    let mut image = Image::new(width, height, Vec4::ZERO)?;
    if values.len() != image.texels().len() {
        return Err(Error::invalid(
            "values",
            format!("expected {width}×{height} = {} values, got {}", image.texels().len(), values.len()),
        ));
    }
    let scale = if max.is_finite() && max > 0.0 { 1.0 / max } else { 0.0 };
    for (texel, &v) in image.texels_mut().iter_mut().zip(values) {
        *texel = colour_map(if v.is_nan() { v } else { v * scale });
    }
    Ok(image)
}

/// A `width × height` legend for a heat map of range `[0, max]`: `label` and the colour ramp
/// with ticks at 0, max/2 and max, white text on the contact sheets' dark background.
///
/// Parts that do not fit are clipped; text is at `scale` (8·`scale` pixels high).
///
/// # Errors
/// [`Error::InvalidArgument`] naming `size` when the size is not a valid image size.
pub fn colour_bar(width: u32, height: u32, max: f32, label: &str, scale: u32) -> Result<Image> {
    const GAP: u32 = 4;
    let mut bar = Image::new(width, height, SHEET_BACKGROUND)?;
    let line = text_height(scale);
    draw_text(&mut bar, GAP, GAP, label, scale, Vec4::ONE);
    // The ramp between the label and the tick labels, inset so end labels fit.
    let inset = text_width("0", scale) / 2 + GAP;
    let (x0, x1) = (inset, width.saturating_sub(inset));
    let (y0, y1) = (2 * GAP + line, height.saturating_sub(2 * GAP + line));
    for x in x0..x1 {
        let t = (x - x0) as f32 / (x1 - x0).saturating_sub(1).max(1) as f32;
        fill_rect(&mut bar, x, y0, 1, y1.saturating_sub(y0), colour_map(t));
    }
    for k in 0..3u32 {
        let x = x0 + (x1.saturating_sub(x0 + 1)) * k / 2;
        fill_rect(&mut bar, x, y1, 1, GAP, Vec4::ONE);
        let text = format_short(f64::from(max) * f64::from(k) / 2.0);
        let tx = x
            .saturating_sub(text_width(&text, scale) / 2)
            .min(width.saturating_sub(text_width(&text, scale)));
        draw_text(&mut bar, tx, y1 + GAP, &text, scale, Vec4::ONE);
    }
    Ok(bar)
}

/// `v` to three significant digits, trailing zeros dropped (`0.125`, `0.25`, `1000`, `0`).
fn format_short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v.is_nan() {
            "NaN".into()
        } else if v == 0.0 {
            "0".into()
        } else {
            format!("{v}")
        };
    }
    let decimals = (2.0 - v.abs().log10().floor()).clamp(0.0, 12.0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// Images side by side, top-aligned, `gap` pixels apart and around, on `background`.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `size` when there are no images or the result would be
/// too large.
pub fn side_by_side(images: &[&Image], gap: u32, background: Rgba) -> Result<Image> {
    let width = images.iter().map(|i| u64::from(i.width()) + u64::from(gap)).sum::<u64>() + u64::from(gap);
    let height = images.iter().map(|i| i.height()).max().unwrap_or(0).saturating_add(2 * gap);
    let width = u32::try_from(width)
        .map_err(|_| Error::invalid("size", format!("{width} pixels wide is too wide")))?;
    let mut out = Image::new(if images.is_empty() { 0 } else { width }, height, background)?;
    let mut x = gap;
    for image in images {
        blit(&mut out, image, x, gap);
        x += image.width() + gap;
    }
    Ok(out)
}

/// The dark background of contact sheets and colour bars.
const SHEET_BACKGROUND: Rgba = Vec4::new(0.02, 0.02, 0.02, 1.0);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_draws_inside_its_box_only() {
        let mut img = Image::new(64, 16, Vec4::ZERO).unwrap();
        draw_text(&mut img, 2, 3, "Ab1", 1, Vec4::ONE);
        let lit: Vec<(u32, u32)> = (0..16)
            .flat_map(|y| (0..64).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get(x, y) == Vec4::ONE)
            .collect();
        assert!(!lit.is_empty());
        assert!(lit.iter().all(|&(x, y)| (2..2 + text_width("Ab1", 1)).contains(&x) && (3..11).contains(&y)));
    }

    #[test]
    fn sheet_holds_every_tile() {
        let a = Image::new(10, 6, Vec4::splat(0.5)).unwrap();
        let b = Image::new(10, 6, Vec4::ONE).unwrap();
        let sheet = contact_sheet(&[("a".into(), &a), ("b".into(), &b), ("c".into(), &a)], 2).unwrap();
        assert_eq!(sheet.width(), 8 + 2 * 18);
        let count = |v: Vec4| sheet.texels().iter().filter(|&&t| t == v).count();
        assert_eq!(count(Vec4::splat(0.5)), 2 * 60);
        assert!(count(Vec4::ONE) >= 60);
    }

    /// Rec. 709 luminance of a linear colour.
    fn luminance(c: Rgba) -> f32 {
        0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
    }

    #[test]
    fn heat_map_of_a_ramp_rises_in_luminance() {
        let ramp: Vec<f32> = (0..1024).map(|i| i as f32 / 1023.0 * 2.0).collect();
        let map = heat_map(&ramp, 1024, 1, 2.0).unwrap();
        let lum: Vec<f32> = map.texels().iter().map(|&c| luminance(c)).collect();
        assert!(lum.windows(2).all(|w| w[1] > w[0]), "strictly rising");
        assert!(lum[0] < 0.02 && lum[1023] > 0.75, "dark to bright: {} {}", lum[0], lum[1023]);
        assert!(map.texels().iter().all(|c| c.w == 1.0 && c.min_element() >= 0.0 && c.max_element() <= 1.0));
        // Clipping, NaN, and a maximum of 0.
        let map = heat_map(&[-1.0, 5.0, f32::NAN, 2.0], 2, 2, 2.0).unwrap();
        assert_eq!(map.get(0, 0), colour_map(0.0));
        assert_eq!(map.get(1, 0), colour_map(1.0));
        assert_eq!(map.get(0, 1), NAN_COLOUR);
        assert_eq!(map.get(1, 1), colour_map(1.0));
        let flat = heat_map(&[0.0; 6], 3, 2, 0.0).unwrap();
        assert!(flat.texels().iter().all(|&c| c == colour_map(0.0)));
        assert!(heat_map(&[0.0; 5], 3, 2, 1.0).is_err());
    }

    #[test]
    fn colour_map_is_its_exact_ramp_between_table_entries() {
        // The table (257 entries) against the smooth ramp: linear interpolation every 1/256
        // of a curve whose channels change by at most ~2 per unit t, so within 1e-3.
        for k in 0..=1000 {
            let t = k as f32 / 1000.0;
            let err = (colour_map(t) - oklab_ramp(f64::from(t))).abs().max_element();
            assert!(err < 1e-3, "t {t}: {err}");
        }
        // The path stays inside the gamut (the clamp in oklab_ramp never acts).
        for k in 0..=1000 {
            let t = f64::from(k) / 1000.0;
            let rgb = ramp_linear_srgb(t);
            assert!(rgb.iter().all(|v| (0.0..=1.0).contains(v)), "t {t}: {rgb:?}");
        }
    }

    #[test]
    fn colour_bar_and_panels_draw_at_any_size() {
        assert_eq!(
            [0.0, 0.125, 0.25, 1000.0, 2.5e-5, -3.0].map(format_short),
            ["0", "0.125", "0.25", "1000", "0.000025", "-3"]
        );
        let bar = colour_bar(300, 60, 0.25, "FLIP error", 1).unwrap();
        assert!(bar.texels().iter().any(|&c| c == colour_map(1.0)), "the ramp reaches max");
        for (w, h) in [(1, 1), (10, 10), (40, 5)] {
            assert!(colour_bar(w, h, 1.0, "label", 2).is_ok());
        }
        let a = Image::new(10, 4, Vec4::ONE).unwrap();
        let b = Image::new(6, 9, Vec4::ZERO).unwrap();
        let both = side_by_side(&[&a, &b], 2, Vec4::splat(0.5)).unwrap();
        assert_eq!((both.width(), both.height()), (2 + 10 + 2 + 6 + 2, 9 + 4));
        assert_eq!(both.get(2, 2), Vec4::ONE);
        assert_eq!(both.get(14, 10), Vec4::ZERO);
        assert!(side_by_side(&[], 2, Vec4::ZERO).is_err());
    }

    #[test]
    fn lines_include_endpoints_and_clip() {
        let mut img = Image::new(20, 10, Vec4::ZERO).unwrap();
        draw_line(&mut img, (2, 3), (9, 7), Vec4::ONE);
        assert_eq!(img.get(2, 3), Vec4::ONE);
        assert_eq!(img.get(9, 7), Vec4::ONE);
        // One pixel per column for a shallow line.
        assert_eq!(img.texels().iter().filter(|&&t| t == Vec4::ONE).count(), 8);
        // Far outside endpoints: the visible part only, at once.
        let mut img = Image::new(20, 10, Vec4::ZERO).unwrap();
        draw_line(&mut img, (-1_000_000_000_000, 5), (1_000_000_000_000, 5), Vec4::ONE);
        assert!((0..20).all(|x| img.get(x, 5) == Vec4::ONE));
        assert_eq!(img.texels().iter().filter(|&&t| t == Vec4::ONE).count(), 20);
        draw_line(&mut img, (-5, -5), (-1, -9), Vec4::splat(0.5));
        assert!(!img.texels().contains(&Vec4::splat(0.5)), "entirely outside");
        let mut img = Image::new(20, 10, Vec4::ZERO).unwrap();
        fill_rect(&mut img, 18, 8, 100, 100, Vec4::ONE);
        assert_eq!(img.texels().iter().filter(|&&t| t == Vec4::ONE).count(), 4);
    }
}
