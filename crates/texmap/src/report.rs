//! Drawing for reports: bitmap text labels and labelled contact sheets.
//!
//! Text uses the public-domain 8×8 `font8x8` glyphs (ASCII), scaled by whole pixels; other
//! characters draw as `?`.

use glam::Vec4;

use crate::error::Result;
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
    let background = Vec4::new(0.02, 0.02, 0.02, 1.0);
    let mut sheet = Image::new(GAP + columns * cell_w, GAP + rows * cell_h, background)?;
    for (n, (label, tile)) in tiles.iter().enumerate() {
        let (c, r) = (n as u32 % columns, n as u32 / columns);
        let (x, y) = (GAP + c * cell_w, GAP + r * cell_h);
        draw_text(&mut sheet, x, y + GAP / 2, label, SCALE, Vec4::ONE);
        blit(&mut sheet, tile, x, y + label_h - GAP);
    }
    Ok(sheet)
}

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
}
