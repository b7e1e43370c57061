//! A mapping given pixel by pixel: per-pixel source coordinates, as OpenCV's `remap` takes them,
//! with the Jacobian "approximated by differencing the u and v of neighboring pixels" (survey,
//! "Summary"; ALGORITHMS.md §1.6 on differences: never across seams).

use glam::DVec2;

use crate::error::{Error, Result};
use crate::mapping::{Footprint, Mapping};
use crate::texture::check_size;

/// A screen → texture map given by two per-pixel tables, `u` and `v`, of size `width × height`.
///
/// Entry `(x, y)` is the texture point of pixel `(x, y)`'s centre, in the crate's texel
/// coordinates (centres at `+0.5`); [`Remap::from_cv`] takes OpenCV's maps (centres at integers)
/// and shifts them by `+0.5`. Non-finite entries have no pre-image (the border value).
///
/// The Jacobian of pixel `(x, y)` is a difference of its neighbours: central
/// (`(p[x+1] − p[x−1]) / 2`) where the map is smooth, one-sided at the table's edge or next to a
/// non-finite neighbour, and the *shorter* one-sided difference at a discontinuity — where the
/// two one-sided differences `d₊, d₋` disagree by more than the shorter one plus a texel,
/// `|d₊ − d₋| > min(|d₊|, |d₋|) + 1` — so a seam (a panorama's wrap, a mask value beside real
/// coordinates, a fold) does not blow the footprint up to the seam's width. Smooth maps change
/// their derivative little from one pixel to the next, far below that bound; the extra texel
/// keeps magnifying maps (differences below a texel) on the central difference.
/// [`Mapping::texture_point`] between pixel centres interpolates the tables bilinearly (clamped
/// at the outer centres), which the supersampling filters use.
#[derive(Clone, Copy, Debug)]
pub struct Remap<'a> {
    width: u32,
    height: u32,
    u: &'a [f32],
    v: &'a [f32],
    /// Added to every entry: 0.5 for OpenCV's maps, 0 for texel coordinates.
    offset: f64,
}

impl<'a> Remap<'a> {
    /// A mapping from row-major tables `u` and `v` of texel coordinates (centres at `+0.5`).
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `size` for an empty or too large size, or naming `u`
    /// or `v` when a table does not hold `width × height` entries.
    pub fn new(width: u32, height: u32, u: &'a [f32], v: &'a [f32]) -> Result<Self> {
        Self::with_offset(width, height, u, v, 0.0, ["size", "u", "v"])
    }

    /// A mapping from OpenCV's `map_x`, `map_y` (absolute source coordinates with pixel centres
    /// at integers): entry `+0.5` is the texel coordinate.
    ///
    /// # Errors
    /// As [`Remap::new`], naming `map_x`, `map_y` (and `map_x` for the size).
    pub fn from_cv(width: u32, height: u32, map_x: &'a [f32], map_y: &'a [f32]) -> Result<Self> {
        Self::with_offset(width, height, map_x, map_y, 0.5, ["map_x", "map_x", "map_y"])
    }

    fn with_offset(
        width: u32,
        height: u32,
        u: &'a [f32],
        v: &'a [f32],
        offset: f64,
        names: [&str; 3],
    ) -> Result<Self> {
        let n = check_size(names[0], width, height)?;
        for (name, table) in [(names[1], u), (names[2], v)] {
            if table.len() != n {
                return Err(Error::invalid(
                    name,
                    format!("holds {} entries, expected {width}×{height} = {n}", table.len()),
                ));
            }
        }
        Ok(Self { width, height, u, v, offset })
    }

    /// Width of the tables (and of the destination).
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height of the tables (and of the destination).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texture point of pixel `(i, j)`'s centre, `None` outside the tables or when not finite.
    #[inline]
    fn at(&self, i: i64, j: i64) -> Option<DVec2> {
        if i < 0 || j < 0 || i >= i64::from(self.width) || j >= i64::from(self.height) {
            return None;
        }
        let k = j as usize * self.width as usize + i as usize;
        let p = DVec2::new(f64::from(self.u[k]) + self.offset, f64::from(self.v[k]) + self.offset);
        p.is_finite().then_some(p)
    }

    /// The derivative along one axis at `p`, from its neighbours `before` and `after`.
    #[inline]
    fn derivative(p: DVec2, before: Option<DVec2>, after: Option<DVec2>) -> DVec2 {
        match (before, after) {
            (Some(b), Some(a)) => {
                let (back, ahead) = (p - b, a - p);
                let (lb, la) = (back.length(), ahead.length());
                if (ahead - back).length() > lb.min(la) + 1.0 {
                    // A discontinuity: the side that does not cross it.
                    if lb <= la {
                        back
                    } else {
                        ahead
                    }
                } else {
                    0.5 * (a - b)
                }
            }
            (Some(b), None) => p - b,
            (None, Some(a)) => a - p,
            (None, None) => DVec2::ZERO,
        }
    }

    /// The footprint of pixel `(i, j)`.
    #[inline]
    fn pixel_footprint(&self, i: i64, j: i64) -> Option<Footprint> {
        let p = self.at(i, j)?;
        let dx = Self::derivative(p, self.at(i - 1, j), self.at(i + 1, j));
        let dy = Self::derivative(p, self.at(i, j - 1), self.at(i, j + 1));
        let f = Footprint::from_f64(p.x, p.y, [[dx.x, dy.x], [dx.y, dy.y]]);
        f.is_finite().then_some(f)
    }
}

impl Mapping for Remap<'_> {
    /// The tables interpolated bilinearly between pixel centres, clamped to the outer centres;
    /// `None` where an entry used is not finite.
    fn texture_point(&self, x: f64, y: f64) -> Option<DVec2> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let fx = (x - 0.5).clamp(0.0, w - 1.0);
        let fy = (y - 0.5).clamp(0.0, h - 1.0);
        let (i, j) = (fx.floor() as i64, fy.floor() as i64);
        let (a, b) = (fx - i as f64, fy - j as f64);
        let i1 = (i + 1).min(i64::from(self.width) - 1);
        let j1 = (j + 1).min(i64::from(self.height) - 1);
        let (p00, p10) = (self.at(i, j)?, self.at(i1, j)?);
        let (p01, p11) = (self.at(i, j1)?, self.at(i1, j1)?);
        Some((p00 * (1.0 - a) + p10 * a) * (1.0 - b) + (p01 * (1.0 - a) + p11 * a) * b)
    }

    /// The footprint of the pixel whose square holds `(x, y)`.
    fn footprint(&self, x: f64, y: f64) -> Option<Footprint> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        self.pixel_footprint(x.floor() as i64, y.floor() as i64)
    }

    fn row_footprints(&self, x0: u32, y: u32, out: &mut [Option<Footprint>]) {
        for (k, slot) in out.iter_mut().enumerate() {
            *slot = self.pixel_footprint(i64::from(x0) + k as i64, i64::from(y));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tables of `f` at the pixel centres of a `w × h` grid.
    fn tables(w: u32, h: u32, f: impl Fn(f64, f64) -> (f64, f64)) -> (Vec<f32>, Vec<f32>) {
        let mut u = Vec::new();
        let mut v = Vec::new();
        for j in 0..h {
            for i in 0..w {
                let (a, b) = f(f64::from(i) + 0.5, f64::from(j) + 0.5);
                u.push(a as f32);
                v.push(b as f32);
            }
        }
        (u, v)
    }

    #[test]
    fn affine_tables_give_the_exact_jacobian_everywhere() {
        // An affine map: central and one-sided differences are both exact (up to f32 storage
        // of entries ~1e2: 1e-5 absolute, and their differences 2e-5).
        let (u, v) = tables(7, 5, |x, y| (3.0 * x - 0.5 * y + 10.0, 0.25 * x + 2.0 * y));
        let m = Remap::new(7, 5, &u, &v).unwrap();
        for j in 0..5 {
            let mut row = vec![None; 7];
            m.row_footprints(0, j, &mut row);
            for (i, f) in row.iter().enumerate() {
                let f = f.unwrap();
                let (x, y) = (i as f64 + 0.5, f64::from(j) + 0.5);
                assert!((f64::from(f.u) - (3.0 * x - 0.5 * y + 10.0)).abs() < 1e-5);
                for (got, want) in [(f.du_dx, 3.0), (f.du_dy, -0.5), (f.dv_dx, 0.25), (f.dv_dy, 2.0)] {
                    assert!((got - want).abs() < 2e-5, "({i},{j}): {f:?}");
                }
                assert_eq!(m.footprint(x + 0.3, y - 0.4), *row.get(i).unwrap());
            }
        }
        // Between centres the tables interpolate bilinearly: exact for an affine map.
        let p = m.texture_point(2.25, 3.75).unwrap();
        assert!((p - DVec2::new(3.0 * 2.25 - 0.5 * 3.75 + 10.0, 0.25 * 2.25 + 2.0 * 3.75)).length() < 1e-5);
    }

    #[test]
    fn cv_maps_shift_to_texel_centres() {
        let (u, v) = (vec![0.0f32, 1.0], vec![2.0f32, 2.0]);
        let m = Remap::from_cv(2, 1, &u, &v).unwrap();
        let f = m.footprint(0.5, 0.5).unwrap();
        assert_eq!((f.u, f.v, f.du_dx, f.dv_dx, f.du_dy, f.dv_dy), (0.5, 2.5, 1.0, 0.0, 0.0, 0.0));
    }

    #[test]
    fn a_seam_keeps_the_footprint_small() {
        // A panorama's wrap: u runs 0.5, 1.5, ... then jumps back by 100 texels.
        let (u, v) = tables(12, 1, |x, _| ((x * 10.0) % 100.0, 0.0));
        let m = Remap::new(12, 1, &u, &v).unwrap();
        let mut row = vec![None; 12];
        m.row_footprints(0, 0, &mut row);
        for f in row.iter().map(|f| f.unwrap()) {
            // Every pixel sees steps of 10 texels, on either side of the seam.
            assert!((f.du_dx - 10.0).abs() < 1e-4, "{f:?}");
        }
        // A fold at pixel 6's centre (u = |x − 6.5|·8): a one-sided difference, not the central 0.
        let (u, v) = tables(12, 1, |x, _| ((x - 6.5).abs() * 8.0, 0.0));
        let m = Remap::new(12, 1, &u, &v).unwrap();
        let f = m.footprint(6.5, 0.5).unwrap();
        assert!((f.du_dx.abs() - 8.0).abs() < 1e-4, "{f:?}");
    }

    #[test]
    fn non_finite_entries_have_no_pre_image_and_neighbours_go_one_sided() {
        let u = vec![0.5, 1.5, f32::NAN, 5.0, 9.0];
        let v = vec![0.0; 5];
        let m = Remap::new(5, 1, &u, &v).unwrap();
        assert!(m.footprint(2.5, 0.5).is_none());
        assert_eq!(m.footprint(1.5, 0.5).unwrap().du_dx, 1.0);
        assert_eq!(m.footprint(3.5, 0.5).unwrap().du_dx, 4.0);
        assert!(m.texture_point(2.0, 0.5).is_none());
        assert!(m.footprint(f64::NAN, 0.5).is_none() && m.footprint(-1.0, 0.5).is_none());
        // A single pixel: no neighbours, a zero Jacobian (the filter's reconstruction alone).
        let m = Remap::new(1, 1, &u[..1], &v[..1]).unwrap();
        assert_eq!(m.footprint(0.5, 0.5).unwrap().det(), 0.0);
    }

    #[test]
    fn wrong_table_sizes_are_refused() {
        let t = vec![0.0f32; 6];
        let e = Remap::from_cv(3, 2, &t, &t[..5]).unwrap_err().to_string();
        assert!(e.starts_with("map_y:"), "{e}");
        assert!(Remap::from_cv(0, 2, &t, &t).unwrap_err().to_string().starts_with("map_x:"));
        assert!(Remap::new(3, 2, &t, &t).is_ok());
    }
}
