//! Affine maps of the plane: the survey's special case of the perspective mapping with a
//! constant `w` (ALGORITHMS.md §1.1, §1.5 last item).

use glam::DVec2;

use crate::error::{Error, Result};
// The non-singularity bound is the homography's, applied to the 2×2 part.
use crate::mapping::homography::{collinear, MIN_HADAMARD_RATIO};
use crate::mapping::{Footprint, Homography, Mapping};

/// Affine map `x' = m00 x + m01 y + m02`, `y' = m10 x + m11 y + m12`, rows stored row-major
/// (OpenCV's `warpAffine` 2×3 layout).
///
/// As a [`Mapping`], read as screen → texture: its Jacobian is the constant 2×2 part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine {
    m: [[f64; 3]; 2],
}

impl Default for Affine {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Affine {
    /// The identity map.
    pub const IDENTITY: Self = Self { m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] };

    /// An affine map from its two rows.
    ///
    /// # Errors
    /// [`Error::Singular`] naming `affine` if an entry is not finite or the 2×2 part is
    /// singular (Hadamard ratio below 1e-12).
    pub fn from_rows(m: [[f64; 3]; 2]) -> Result<Self> {
        if m.iter().flatten().any(|c| !c.is_finite()) {
            return Err(Error::singular("affine", "an entry is not finite"));
        }
        let ratio = hadamard_ratio2(&m);
        if ratio.is_nan() || ratio < MIN_HADAMARD_RATIO {
            return Err(Error::singular(
                "affine",
                format!("2x2 part is singular (|det| / norms = {ratio:.3e}, need >= {MIN_HADAMARD_RATIO:e})"),
            ));
        }
        Ok(Self { m })
    }

    /// The two rows.
    #[inline]
    pub fn rows(&self) -> [[f64; 3]; 2] {
        self.m
    }

    /// The image of `p`.
    #[inline]
    pub fn apply(&self, p: DVec2) -> DVec2 {
        let m = &self.m;
        DVec2::new(m[0][0] * p.x + m[0][1] * p.y + m[0][2], m[1][0] * p.x + m[1][1] * p.y + m[1][2])
    }

    /// The constant Jacobian `[[m00, m01], [m10, m11]]`.
    #[inline]
    pub fn jacobian(&self) -> [[f64; 2]; 2] {
        [[self.m[0][0], self.m[0][1]], [self.m[1][0], self.m[1][1]]]
    }

    /// The inverse map.
    ///
    /// # Errors
    /// [`Error::Singular`] naming `affine` if the 2×2 part has a zero determinant or the
    /// inverse is not finite.
    pub fn inverse(&self) -> Result<Self> {
        let [[a, b, tx], [c, d, ty]] = self.m;
        let det = a * d - b * c;
        if !(det != 0.0 && det.is_finite()) {
            return Err(Error::singular("affine", "2x2 part is singular: the map has no inverse"));
        }
        let (ia, ib, ic, id) = (d / det, -b / det, -c / det, a / det);
        let m = [[ia, ib, -(ia * tx + ib * ty)], [ic, id, -(ic * tx + id * ty)]];
        if m.iter().flatten().any(|c| !c.is_finite()) {
            return Err(Error::singular("affine", "inverse is not finite"));
        }
        Ok(Self { m })
    }

    /// Apply `self` first, then `next`.
    pub fn then(&self, next: &Affine) -> Affine {
        let (a, b) = (&next.m, &self.m);
        let m = std::array::from_fn(|i| {
            [
                a[i][0] * b[0][0] + a[i][1] * b[1][0],
                a[i][0] * b[0][1] + a[i][1] * b[1][1],
                a[i][0] * b[0][2] + a[i][1] * b[1][2] + a[i][2],
            ]
        });
        Self { m }
    }

    /// The same map as a [`Homography`] with bottom row `(0, 0, 1)` (so it
    /// [`is_affine`](Homography::is_affine)).
    pub fn to_homography(&self) -> Homography {
        let [r0, r1] = self.m;
        // No re-validation: the 2x2 part is non-singular, and the map stays total either way.
        Homography::from_rows_unchecked([r0, r1, [0.0, 0.0, 1.0]])
    }

    /// The map taking triangle `src[k]` to `dst[k]` (ALGORITHMS.md §1.8).
    ///
    /// # Errors
    /// [`Error::Degenerate`] naming `src` or `dst` if a vertex is not finite or the triangle
    /// has (near) zero area: the sine of its largest angle is below 1e-10.
    pub fn from_triangles(src: [DVec2; 3], dst: [DVec2; 3]) -> Result<Self> {
        check_triangle("src", &src)?;
        check_triangle("dst", &dst)?;
        // A = D S^-1, with S, D the edge matrices (columns p1 - p0, p2 - p0).
        let (s1, s2) = (src[1] - src[0], src[2] - src[0]);
        let (d1, d2) = (dst[1] - dst[0], dst[2] - dst[0]);
        let det = s1.perp_dot(s2);
        let inv = [[s2.y / det, -s2.x / det], [-s1.y / det, s1.x / det]];
        let a = [
            [d1.x * inv[0][0] + d2.x * inv[1][0], d1.x * inv[0][1] + d2.x * inv[1][1]],
            [d1.y * inv[0][0] + d2.y * inv[1][0], d1.y * inv[0][1] + d2.y * inv[1][1]],
        ];
        let t = dst[0]
            - DVec2::new(a[0][0] * src[0].x + a[0][1] * src[0].y, a[1][0] * src[0].x + a[1][1] * src[0].y);
        Self::from_rows([[a[0][0], a[0][1], t.x], [a[1][0], a[1][1], t.y]])
            .map_err(|_| Error::degenerate("src", "triangles too ill-conditioned for a non-singular map"))
    }
}

/// Read as screen → texture, with the constant Jacobian [`Affine::jacobian`].
impl Mapping for Affine {
    #[inline]
    fn texture_point(&self, x: f64, y: f64) -> Option<DVec2> {
        let p = self.apply(DVec2::new(x, y));
        p.is_finite().then_some(p)
    }

    #[inline]
    fn footprint(&self, x: f64, y: f64) -> Option<Footprint> {
        let p = self.apply(DVec2::new(x, y));
        let f = Footprint::from_f64(p.x, p.y, self.jacobian());
        f.is_finite().then_some(f)
    }

    /// Incremental: 2 adds per pixel from the row's first pixel centre (ALGORITHMS.md §1.5).
    fn row_footprints(&self, x0: u32, y: u32, out: &mut [Option<Footprint>]) {
        let j = self.jacobian();
        let mut p = self.apply(DVec2::new(f64::from(x0) + 0.5, f64::from(y) + 0.5));
        for slot in out.iter_mut() {
            let f = Footprint::from_f64(p.x, p.y, j);
            *slot = f.is_finite().then_some(f);
            p.x += self.m[0][0];
            p.y += self.m[1][0];
        }
    }
}

/// Check a triangle: finite vertices and non-zero area (sine of its largest angle ≥ 1e-10).
pub(crate) fn check_triangle(name: &str, tri: &[DVec2; 3]) -> Result<()> {
    for (k, p) in tri.iter().enumerate() {
        if !p.is_finite() {
            return Err(Error::degenerate(name, format!("vertex {k} = {p} is not finite")));
        }
    }
    if collinear(tri[0], tri[1], tri[2]) {
        return Err(Error::degenerate(name, "triangle has zero area (vertices collinear or coincide)"));
    }
    Ok(())
}

fn hadamard_ratio2(m: &[[f64; 3]; 2]) -> f64 {
    let [[a, b, _], [c, d, _]] = *m;
    let max = a.abs().max(b.abs()).max(c.abs()).max(d.abs());
    if !(max > 0.0 && max.is_finite()) {
        return 0.0;
    }
    let (a, b, c, d) = (a / max, b / max, c / max, d / max);
    let det = (a * d - b * c).abs();
    let rows = a.hypot(b) * c.hypot(d);
    let cols = a.hypot(c) * b.hypot(d);
    let denom = rows.min(cols);
    if denom > 0.0 {
        det / denom
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn from_triangles_maps_vertices_and_inverts() {
        let src = [v(0.0, 0.0), v(10.0, 1.0), v(2.0, 8.0)];
        let dst = [v(5.0, 5.0), v(100.0, -20.0), v(30.0, 60.0)];
        let a = Affine::from_triangles(src, dst).unwrap();
        let inv = a.inverse().unwrap();
        for (s, d) in src.iter().zip(dst) {
            // Coordinates ~1e2: 1e-11 is ~1e3 ulps.
            assert!((a.apply(*s) - d).length() < 1e-11);
            assert!((inv.apply(d) - *s).length() < 1e-11);
        }
        let id = a.then(&inv);
        for (got, want) in id.rows().iter().flatten().zip(Affine::IDENTITY.rows().iter().flatten()) {
            assert!((got - want).abs() < 1e-12, "{:?}", id.rows());
        }
    }

    #[test]
    fn to_homography_is_the_same_map() {
        let a = Affine::from_rows([[1.5, -0.2, 7.0], [0.3, 0.9, -4.0]]).unwrap();
        let h = a.to_homography();
        assert!(h.is_affine());
        let p = v(12.0, -3.0);
        assert!((h.apply(p).unwrap() - a.apply(p)).length() < 1e-13);
        assert_eq!(h.jacobian(p).unwrap(), a.jacobian());
    }

    #[test]
    fn errors_name_the_argument() {
        let e = Affine::from_rows([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0]]).unwrap_err();
        assert!(matches!(e, Error::Singular { .. }) && e.to_string().starts_with("affine:"), "{e}");
        let e = Affine::from_rows([[1.0, 0.0, f64::INFINITY], [0.0, 1.0, 0.0]]).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
        let flat = [v(0.0, 0.0), v(1.0, 1.0), v(3.0, 3.0)];
        let ok = [v(0.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)];
        let e = Affine::from_triangles(flat, ok).unwrap_err();
        assert!(e.to_string().starts_with("src: degenerate:"), "{e}");
        let e = Affine::from_triangles(ok, flat).unwrap_err();
        assert!(e.to_string().starts_with("dst: degenerate:"), "{e}");
    }

    #[test]
    fn row_footprints_match_footprint() {
        let a = Affine::from_rows([[0.7, 0.1, 3.0], [-0.2, 1.3, 9.0]]).unwrap();
        let mut row = vec![None; 1000];
        a.row_footprints(17, 4, &mut row);
        for (k, got) in row.iter().enumerate() {
            let want = a.footprint(17.0 + k as f64 + 0.5, 4.5).unwrap();
            let got = got.unwrap();
            // f32 storage of values up to ~1e3: 1e-6 relative.
            assert!((got.u - want.u).abs() <= 1e-6 * want.u.abs().max(1.0));
            assert!((got.v - want.v).abs() <= 1e-6 * want.v.abs().max(1.0));
            assert_eq!((got.du_dx, got.dv_dy), (want.du_dx, want.dv_dy));
        }
    }
}
