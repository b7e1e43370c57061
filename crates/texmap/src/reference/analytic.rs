//! The exact box-filtered value of a procedural checkerboard under a homography (ALGORITHMS.md
//! §14, "exact ground truth for any homography"), which validates the sampled references.
//!
//! A homography maps lines to lines, so the pixel square `P` maps to a convex quadrilateral `Q`
//! in texture space (when the whole pixel is in front of the eye). Clip `Q` against each cell
//! it meets; the clipped polygon maps back, again exactly, to the part of `P` that sees that
//! cell, and its screen area (shoelace) is the cell's weight. The pixel's value is
//! `Σ area · colour / Σ area`. Exact up to f64 rounding; cost grows with the cells per pixel,
//! so pixels meeting more than `max_cells` cells, and pixels the horizon crosses, are left to
//! the sampler (marked not exact).

use glam::{DVec2, DVec4};
use rayon::prelude::*;

use crate::error::Result;
use crate::mapping::Homography;
use crate::reference::Checker;
use crate::texture::{check_size, Image, Rgba};

/// The result of [`checkerboard_box`]: values where they could be computed exactly.
#[derive(Clone, Debug)]
pub struct Analytic {
    /// The exact box values; pixels that are not exact hold NaN.
    pub image: Image,
    /// Per pixel (row-major), whether it was computed exactly.
    pub exact: Vec<bool>,
}

/// The box-filtered image of `checker` seen through `texture_from_screen` on a `width ×
/// height` screen; pixels entirely past the horizon get `border` (exactly), pixels crossing it
/// or meeting more than `max_cells` cells are not computed.
///
/// # Errors
/// [`crate::Error::InvalidArgument`] naming `size` for a zero or too large screen, or
/// `texture_from_screen` when it is singular.
pub fn checkerboard_box(
    checker: &Checker,
    texture_from_screen: &Homography,
    width: u32,
    height: u32,
    border: Rgba,
    max_cells: u64,
) -> Result<Analytic> {
    check_size("size", width, height)?;
    let screen_from_texture = texture_from_screen.inverse()?;
    let pixels: Vec<Option<Rgba>> = (0..height)
        .into_par_iter()
        .flat_map_iter(|y| {
            let (h, inv) = (texture_from_screen, &screen_from_texture);
            (0..width).map(move |x| pixel(checker, h, inv, x, y, border, max_cells))
        })
        .collect();
    let exact = pixels.iter().map(Option::is_some).collect();
    let texels = pixels.into_iter().map(|p| p.unwrap_or(Rgba::splat(f32::NAN))).collect();
    Ok(Analytic { image: Image::from_texels(width, height, texels)?, exact })
}

/// One pixel's exact value, or `None` when it is not computed.
fn pixel(
    checker: &Checker,
    texture_from_screen: &Homography,
    screen_from_texture: &Homography,
    x: u32,
    y: u32,
    border: Rgba,
    max_cells: u64,
) -> Option<Rgba> {
    let (x0, y0) = (f64::from(x), f64::from(y));
    let corners = [(x0, y0), (x0 + 1.0, y0), (x0 + 1.0, y0 + 1.0), (x0, y0 + 1.0)];
    let mut quad = [DVec2::ZERO; 4];
    let mut behind = 0;
    for (q, &(cx, cy)) in quad.iter_mut().zip(&corners) {
        let p = texture_from_screen.apply_homogeneous(DVec2::new(cx, cy));
        // Also true for NaN.
        if p.z.is_nan() || p.z <= 0.0 {
            behind += 1;
            continue;
        }
        *q = DVec2::new(p.x / p.z, p.y / p.z);
    }
    match behind {
        0 => {}
        4 => return Some(border),
        _ => return None,
    }
    if !quad.iter().all(|q| q.is_finite()) {
        return None;
    }
    // Cells in the quad's bounding box, in cell units.
    let c = checker.check;
    let (lo, hi) =
        quad.iter().fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), &q| (lo.min(q), hi.max(q)));
    let (i0, i1) = ((lo.x / c).floor(), (hi.x / c).floor());
    let (j0, j1) = ((lo.y / c).floor(), (hi.y / c).floor());
    let cells = (i1 - i0 + 1.0) * (j1 - j0 + 1.0);
    if cells.is_nan() || cells > max_cells as f64 {
        return None;
    }
    let (mut sum, mut area) = (DVec4::ZERO, 0f64);
    let mut j = j0;
    while j <= j1 {
        let mut i = i0;
        while i <= i1 {
            let clipped = clip_to_cell(&quad, i * c, (i + 1.0) * c, j * c, (j + 1.0) * c);
            let a = screen_area(&clipped, screen_from_texture);
            if a > 0.0 {
                sum += checker.cell(i, j).as_dvec4() * a;
                area += a;
            }
            i += 1.0;
        }
        j += 1.0;
    }
    (area > 0.0).then(|| (sum / area).as_vec4())
}

/// The convex polygon `quad` clipped to `[u0, u1] × [v0, v1]` (Sutherland–Hodgman).
fn clip_to_cell(quad: &[DVec2; 4], u0: f64, u1: f64, v0: f64, v1: f64) -> Vec<DVec2> {
    let mut poly: Vec<DVec2> = quad.to_vec();
    // Each edge as (axis, bound, keep-below).
    for (axis, bound, below) in [(0, u0, false), (0, u1, true), (1, v0, false), (1, v1, true)] {
        if poly.is_empty() {
            break;
        }
        let inside = |p: DVec2| {
            let t = if axis == 0 { p.x } else { p.y };
            if below {
                t <= bound
            } else {
                t >= bound
            }
        };
        let mut out = Vec::with_capacity(poly.len() + 2);
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let (ia, ib) = (inside(a), inside(b));
            if ia {
                out.push(a);
            }
            if ia != ib {
                let (ta, tb) = if axis == 0 { (a.x, b.x) } else { (a.y, b.y) };
                let s = (bound - ta) / (tb - ta);
                let mut p = a + (b - a) * s;
                // Land exactly on the bound.
                if axis == 0 {
                    p.x = bound;
                } else {
                    p.y = bound;
                }
                out.push(p);
            }
        }
        poly = out;
    }
    poly
}

/// The screen area of texture-space polygon `poly` (every vertex in front of the eye).
fn screen_area(poly: &[DVec2], screen_from_texture: &Homography) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    let screen: Vec<DVec2> = poly
        .iter()
        .map(|&p| {
            let q = screen_from_texture.apply_homogeneous(p);
            DVec2::new(q.x / q.z, q.y / q.z)
        })
        .collect();
    // Shoelace about the first vertex (smaller terms, less cancellation).
    let o = screen[0];
    let mut twice = 0.0;
    for k in 1..screen.len() - 1 {
        let (a, b) = (screen[k] - o, screen[k + 1] - o);
        twice += a.x * b.y - a.y * b.x;
    }
    (0.5 * twice).abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> Checker {
        Checker { check: 1.0, dark: Rgba::ZERO, light: Rgba::ONE }
    }

    #[test]
    fn a_pixel_on_four_cells_averages_them_by_area() {
        // Screen pixel (0, 0) sees texture [0.25, 1.25]²: cells (0,0) dark 0.5625, (1,0) and
        // (0,1) light 0.1875 each, (1,1) dark 0.0625 — light fraction 0.375.
        let h = Homography::translation(0.25, 0.25);
        let a = checkerboard_box(&checker(), &h, 1, 1, Rgba::ZERO, 100).unwrap();
        assert!(a.exact[0]);
        assert!((a.image.get(0, 0).x - 0.375).abs() < 1e-12, "{:?}", a.image.get(0, 0));
    }

    #[test]
    fn axis_aligned_affine_matches_the_separable_closed_form() {
        // ALGORITHMS.md §14: box average of the checker over [u0,u1]×[v0,v1] is
        // (1 + s̄(u) s̄(v))/2 with s̄ from the triangle wave S; here for the light colour (1 on
        // odd index sums), so the light fraction is (1 − s̄(u) s̄(v))/2.
        let tri = |x: f64| 1.0 - (1.0 - x.rem_euclid(2.0)).abs();
        let mean_s = |a: f64, b: f64| (tri(b) - tri(a)) / (b - a);
        let h = Homography::from_rows([[3.3, 0.0, 0.7], [0.0, 1.7, -2.1], [0.0, 0.0, 1.0]]).unwrap();
        let a = checkerboard_box(&checker(), &h, 8, 8, Rgba::ZERO, 1000).unwrap();
        for y in 0..8 {
            for x in 0..8 {
                let (u0, u1) = (3.3 * f64::from(x) + 0.7, 3.3 * f64::from(x + 1) + 0.7);
                let (v0, v1) = (1.7 * f64::from(y) - 2.1, 1.7 * f64::from(y + 1) - 2.1);
                let want = (1.0 - mean_s(u0, u1) * mean_s(v0, v1)) / 2.0;
                let got = f64::from(a.image.get(x, y).x);
                // f32 storage of the result.
                assert!((got - want).abs() < 1e-6, "({x}, {y}): {got} vs {want}");
            }
        }
    }

    #[test]
    fn horizon_pixels_and_dense_pixels_are_left_to_the_sampler() {
        // Row 0 is past the horizon (w < 0 everywhere), row 1 crosses it.
        let h = Homography::from_rows([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, -1.5]]).unwrap();
        let sky = Rgba::new(0.1, 0.2, 0.3, 1.0);
        let a = checkerboard_box(&checker(), &h, 2, 4, sky, 64).unwrap();
        assert!(a.exact[0] && a.image.get(0, 0) == sky);
        assert!(!a.exact[2] && a.image.get(0, 1).x.is_nan());
        let dense = Homography::scale(100.0, 100.0);
        let a = checkerboard_box(&checker(), &dense, 1, 1, sky, 64).unwrap();
        assert!(!a.exact[0]);
    }
}
