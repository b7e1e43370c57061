//! Screen triangles with texture coordinates at their vertices: affine and perspective-correct
//! parameterizations (ALGORITHMS.md §1.8).

use glam::DVec2;

use crate::error::{Error, Result};
use crate::mapping::affine::check_triangle;
use crate::mapping::{Affine, Footprint, Homography, Mapping};

/// A screen triangle with texture coordinates (texels) at its vertices.
///
/// Inside the triangle, texture coordinates come from a homography over the triangle's plane
/// ([`Triangle::texture_from_screen`]): affine for [`Triangle::affine`], projective for
/// [`Triangle::perspective`] (survey §"Mapping"; ALGORITHMS.md §1.8). As a [`Mapping`] it gives
/// `None` outside the closed triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    screen: [DVec2; 3],
    texture_from_screen: Homography,
}

impl Triangle {
    /// A triangle whose texture coordinates are interpolated linearly in screen space (an
    /// orthographic view, or the classic affine approximation).
    ///
    /// # Errors
    /// [`Error::Degenerate`] naming `screen` or `texture` if a vertex is not finite or that
    /// triangle has (near) zero area (largest angle's sine below 1e-10).
    pub fn affine(screen: [DVec2; 3], texture: [DVec2; 3]) -> Result<Self> {
        check_triangle("screen", &screen)?;
        check_triangle("texture", &texture)?;
        let map = Affine::from_triangles(screen, texture).map_err(|_| {
            Error::degenerate("texture", "triangles too ill-conditioned for a non-singular map")
        })?;
        Ok(Self { screen, texture_from_screen: map.to_homography() })
    }

    /// A perspective-correct triangle: `u/w`, `v/w` and `1/w` are interpolated linearly in
    /// screen space and divided per point (ALGORITHMS.md §1.8), `w` being each vertex's
    /// clip-space `w` (its depth for a pinhole camera).
    ///
    /// The result is the homography of the triangle's plane; `w = [1, 1, 1]` gives the affine
    /// triangle. Clip at the near plane first, so that every `w > 0`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `w` if a `w` is not finite or not positive;
    /// [`Error::Degenerate`] naming `screen` or `texture` as for [`Triangle::affine`].
    pub fn perspective(screen: [DVec2; 3], w: [f64; 3], texture: [DVec2; 3]) -> Result<Self> {
        check_triangle("screen", &screen)?;
        check_triangle("texture", &texture)?;
        for (k, &wk) in w.iter().enumerate() {
            if !(wk > 0.0 && wk.is_finite()) {
                return Err(Error::invalid(
                    "w",
                    format!("w[{k}] = {wk} must be finite and > 0 (clip at the near plane first)"),
                ));
            }
        }
        // Planes through the attributes (u, v, 1) * w0 / w_k, so that the bottom row gives
        // w = 1 at vertex 0; screen coordinates taken relative to vertex 0 for conditioning.
        let s0 = screen[0];
        let (d1, d2) = (screen[1] - s0, screen[2] - s0);
        let det = d1.perp_dot(d2);
        let plane = |a: [f64; 3]| -> [f64; 3] {
            let (da1, da2) = (a[1] - a[0], a[2] - a[0]);
            let ax = (da1 * d2.y - d1.y * da2) / det;
            let ay = (d1.x * da2 - da1 * d2.x) / det;
            [ax, ay, a[0] - ax * s0.x - ay * s0.y]
        };
        let q = w.map(|wk| w[0] / wk);
        let rows = [
            plane([texture[0].x * q[0], texture[1].x * q[1], texture[2].x * q[2]]),
            plane([texture[0].y * q[0], texture[1].y * q[1], texture[2].y * q[2]]),
            plane(q),
        ];
        let map = Homography::from_rows(rows).map_err(|_| {
            Error::degenerate("texture", "triangles too ill-conditioned for a non-singular map")
        })?;
        Ok(Self { screen, texture_from_screen: map })
    }

    /// The screen vertices.
    #[inline]
    pub fn screen(&self) -> [DVec2; 3] {
        self.screen
    }

    /// True when `p` lies in the closed triangle (either orientation).
    ///
    /// Points exactly on a shared edge belong to both neighbours.
    #[inline]
    pub fn contains(&self, p: DVec2) -> bool {
        let [a, b, c] = self.screen;
        let e0 = (b - a).perp_dot(p - a);
        let e1 = (c - b).perp_dot(p - b);
        let e2 = (a - c).perp_dot(p - c);
        (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0) || (e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0)
    }

    /// The screen → texture map over the triangle's whole plane.
    #[inline]
    pub fn texture_from_screen(&self) -> Homography {
        self.texture_from_screen
    }
}

/// `None` outside the closed triangle; inside, the footprint of
/// [`Triangle::texture_from_screen`].
impl Mapping for Triangle {
    fn texture_point(&self, x: f64, y: f64) -> Option<DVec2> {
        if !self.contains(DVec2::new(x, y)) {
            return None;
        }
        self.texture_from_screen.texture_point(x, y)
    }

    fn footprint(&self, x: f64, y: f64) -> Option<Footprint> {
        if !self.contains(DVec2::new(x, y)) {
            return None;
        }
        self.texture_from_screen.footprint(x, y)
    }

    /// The homography's incremental row, masked to the triangle.
    fn row_footprints(&self, x0: u32, y: u32, out: &mut [Option<Footprint>]) {
        self.texture_from_screen.row_footprints(x0, y, out);
        let yc = f64::from(y) + 0.5;
        for (k, slot) in out.iter_mut().enumerate() {
            if slot.is_some() && !self.contains(DVec2::new(f64::from(x0) + k as f64 + 0.5, yc)) {
                *slot = None;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    const SCREEN: [DVec2; 3] = [DVec2::new(10.0, 10.0), DVec2::new(200.0, 30.0), DVec2::new(60.0, 150.0)];
    const TEXTURE: [DVec2; 3] = [DVec2::new(0.0, 0.0), DVec2::new(256.0, 0.0), DVec2::new(0.0, 256.0)];

    #[test]
    fn vertices_map_to_texture_coordinates() {
        let w = [1.0, 3.0, 7.0];
        for tri in
            [Triangle::affine(SCREEN, TEXTURE).unwrap(), Triangle::perspective(SCREEN, w, TEXTURE).unwrap()]
        {
            for (s, t) in SCREEN.iter().zip(TEXTURE) {
                let got = tri.texture_from_screen().apply(*s).unwrap();
                // Coordinates ~1e2: 1e-10 is ~1e4 ulps.
                assert!((got - t).length() < 1e-10, "{s} -> {got}, want {t}");
            }
        }
        assert!(Triangle::affine(SCREEN, TEXTURE).unwrap().texture_from_screen().is_affine());
    }

    #[test]
    fn perspective_matches_hyperbolic_interpolation() {
        // Barycentric (l0, l1, l2) in screen: attr = sum(l_k a_k / w_k) / sum(l_k / w_k).
        let w = [1.0, 3.0, 7.0];
        let tri = Triangle::perspective(SCREEN, w, TEXTURE).unwrap();
        let l = [0.2, 0.5, 0.3];
        let p = SCREEN[0] * l[0] + SCREEN[1] * l[1] + SCREEN[2] * l[2];
        let den: f64 = (0..3).map(|k| l[k] / w[k]).sum();
        let want = (0..3).map(|k| TEXTURE[k] * (l[k] / w[k])).sum::<DVec2>() / den;
        let got = tri.texture_point(p.x, p.y).unwrap();
        assert!((got - want).length() < 1e-10, "{got} vs {want}");
    }

    #[test]
    fn errors_name_the_argument() {
        let flat = [v(0.0, 0.0), v(1.0, 1.0), v(2.0, 2.0)];
        let e = Triangle::affine(flat, TEXTURE).unwrap_err();
        assert!(e.to_string().starts_with("screen: degenerate:"), "{e}");
        let e = Triangle::affine(SCREEN, flat).unwrap_err();
        assert!(e.to_string().starts_with("texture: degenerate:"), "{e}");
        let e = Triangle::perspective(SCREEN, [1.0, 0.0, 2.0], TEXTURE).unwrap_err();
        assert!(e.to_string().starts_with("w:") && e.to_string().contains("near plane"), "{e}");
        let e = Triangle::perspective(SCREEN, [1.0, -1.0, 2.0], TEXTURE).unwrap_err();
        assert!(matches!(e, Error::InvalidArgument { .. }));
    }

    #[test]
    fn contains_is_closed_and_orientation_free() {
        let tri = Triangle::affine(SCREEN, TEXTURE).unwrap();
        let mut rev = SCREEN;
        rev.swap(1, 2);
        let tri_rev = Triangle::affine(rev, TEXTURE).unwrap();
        for p in SCREEN.iter().copied().chain([(SCREEN[0] + SCREEN[1]) / 2.0, v(70.0, 60.0)]) {
            assert!(tri.contains(p) && tri_rev.contains(p), "{p}");
        }
        assert!(!tri.contains(v(0.0, 0.0)) && !tri_rev.contains(v(0.0, 0.0)));
        assert!(tri.footprint(1.0, 1.0).is_none());
        assert!(!tri.contains(v(f64::NAN, 20.0)));
    }
}
