//! Bilinear patches and their inverse: the survey's bilinear mapping (ALGORITHMS.md §1.7).

use glam::DVec2;

use crate::error::{Error, Result};
use crate::mapping::homography::collinear;
use crate::mapping::{Footprint, Mapping};

/// Slack on the unit square accepted by [`BilinearPatch::inverse`], in `(s, t)` units: points on
/// an edge must not fall out through rounding.
const PARAM_EPS: f64 = 1e-9;

/// Bilinear patch `p(s,t) = p00 + e s + f t + g s t` over the unit square, with
/// `e = p10 - p00`, `f = p01 - p00`, `g = p00 - p10 + p11 - p01` (ALGORITHMS.md §1.7).
///
/// Corners are given in the order `p00, p10, p11, p01`, i.e. `(s,t) = (0,0), (1,0), (1,1),
/// (0,1)`: top-left, top-right, bottom-right, bottom-left. Only iso-`s` and iso-`t` lines stay
/// straight; for a planar quad seen in perspective the survey prefers the homography. A convex
/// patch is one-to-one; a non-convex or bow-tie one folds over itself (its Jacobian changes
/// sign inside), and [`BilinearPatch::inverse`] then returns the root nearer the centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BilinearPatch {
    corners: [DVec2; 4],
}

impl BilinearPatch {
    /// A patch from its corners `p00, p10, p11, p01`.
    ///
    /// # Errors
    /// [`Error::Degenerate`] naming `patch` if a corner is not finite, or the patch has
    /// collapsed: all four corners collinear or coincident (every triple's largest angle has a
    /// sine below 1e-10).
    pub fn new(corners: [DVec2; 4]) -> Result<Self> {
        for (k, p) in corners.iter().enumerate() {
            if !p.is_finite() {
                return Err(Error::degenerate("patch", format!("corner {k} = {p} is not finite")));
            }
        }
        let all_collinear = (0..4).all(|skip| {
            let [a, b, c] = [(skip + 1) % 4, (skip + 2) % 4, (skip + 3) % 4].map(|k| corners[k]);
            collinear(a, b, c)
        });
        if all_collinear {
            return Err(Error::degenerate("patch", "all corners are collinear or coincide"));
        }
        Ok(Self { corners })
    }

    /// The corners `p00, p10, p11, p01`.
    #[inline]
    pub fn corners(&self) -> [DVec2; 4] {
        self.corners
    }

    /// `(p00, e, f, g)` of the patch equation.
    #[inline]
    fn coefficients(&self) -> (DVec2, DVec2, DVec2, DVec2) {
        let [p00, p10, p11, p01] = self.corners;
        (p00, p10 - p00, p01 - p00, p00 - p10 + p11 - p01)
    }

    /// The point at parameters `st = (s, t)`.
    #[inline]
    pub fn forward(&self, st: DVec2) -> DVec2 {
        let (p00, e, f, g) = self.coefficients();
        p00 + e * st.x + f * st.y + g * (st.x * st.y)
    }

    /// The Jacobian of [`BilinearPatch::forward`], `[[dx/ds, dx/dt], [dy/ds, dy/dt]]`.
    #[inline]
    pub fn forward_jacobian(&self, st: DVec2) -> [[f64; 2]; 2] {
        let (_, e, f, g) = self.coefficients();
        let ds = e + g * st.y;
        let dt = f + g * st.x;
        [[ds.x, dt.x], [ds.y, dt.y]]
    }

    /// The parameters `(s, t)` of point `p`, or `None` outside the patch.
    ///
    /// Solves `k2 t² + k1 t + k0 = 0` with the cancellation-free quadratic formula, gets `s` from
    /// the better-conditioned coordinate, keeps roots inside `[-1e-9, 1 + 1e-9]²` and, if two
    /// qualify (a folded patch), the one nearer `(1/2, 1/2)` (ALGORITHMS.md §1.7). One Newton
    /// step then polishes the root.
    pub fn inverse(&self, p: DVec2) -> Option<DVec2> {
        if !p.is_finite() {
            return None;
        }
        let (p00, e, f, g) = self.coefficients();
        let h = p - p00;
        let k2 = g.perp_dot(f);
        let k1 = e.perp_dot(f) + h.perp_dot(g);
        let k0 = h.perp_dot(e);

        // Roots in t: linear when k2 is negligible, else the stable quadratic pair.
        let mut roots = [f64::NAN; 2];
        if k2.abs() <= 1e-12 * k1.abs() {
            roots[0] = -k0 / k1;
        } else {
            let mut disc = k1 * k1 - 4.0 * k0 * k2;
            if disc < 0.0 {
                // Tiny negatives are rounding on a tangent point.
                if disc < -1e-12 * (k1 * k1 + (4.0 * k0 * k2).abs()) {
                    return None;
                }
                disc = 0.0;
            }
            let q = -0.5 * (k1 + disc.sqrt().copysign(k1));
            roots[0] = q / k2;
            roots[1] = if q != 0.0 { k0 / q } else { 0.0 };
        }

        let centre = DVec2::splat(0.5);
        let mut best: Option<DVec2> = None;
        for t in roots {
            if !t.is_finite() {
                continue;
            }
            // s from the coordinate where e + g t is larger (better conditioned).
            let den = e + g * t;
            let num = h - f * t;
            let s = if den.x.abs() >= den.y.abs() { num.x / den.x } else { num.y / den.y };
            let st = DVec2::new(s, t);
            let inside = st.is_finite()
                && st.cmpge(DVec2::splat(-PARAM_EPS)).all()
                && st.cmple(DVec2::splat(1.0 + PARAM_EPS)).all();
            if inside && best.is_none_or(|b| st.distance_squared(centre) < b.distance_squared(centre)) {
                best = Some(st);
            }
        }
        best.map(|st| self.polish(st, p))
    }

    /// One Newton step on `forward(st) = p`, kept only if it lowers the residual and stays in
    /// the slack square.
    fn polish(&self, st: DVec2, p: DVec2) -> DVec2 {
        let r = self.forward(st) - p;
        let [[a, b], [c, d]] = self.forward_jacobian(st);
        let det = a * d - b * c;
        if det == 0.0 {
            return st;
        }
        let step = DVec2::new(d * r.x - b * r.y, a * r.y - c * r.x) / det;
        let next = st - step;
        let ok = next.is_finite()
            && next.cmpge(DVec2::splat(-PARAM_EPS)).all()
            && next.cmple(DVec2::splat(1.0 + PARAM_EPS)).all()
            && (self.forward(next) - p).length_squared() < r.length_squared();
        if ok {
            next
        } else {
            st
        }
    }
}

/// A patch drawn on screen with the texture rectangle `[min, max]` (texels) spread over it:
/// screen → texture, `None` outside the patch.
///
/// Texture point `min + (max - min)·(s, t)`, where `(s, t)` = [`BilinearPatch::inverse`]; its
/// Jacobian is `diag(max - min)·J_forward⁻¹` (ALGORITHMS.md §1.7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BilinearMapping {
    patch: BilinearPatch,
    texture_min: DVec2,
    texture_max: DVec2,
}

impl BilinearMapping {
    /// The mapping spreading texels `[texture_min, texture_max]` over `patch`.
    ///
    /// `texture_max < texture_min` in a coordinate is allowed and mirrors the texture.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `texture_min` or `texture_max` if not finite, or
    /// `texture_max` if the rectangle has zero width or height.
    pub fn new(patch: BilinearPatch, texture_min: DVec2, texture_max: DVec2) -> Result<Self> {
        if !texture_min.is_finite() {
            return Err(Error::invalid("texture_min", format!("{texture_min} is not finite")));
        }
        if !texture_max.is_finite() {
            return Err(Error::invalid("texture_max", format!("{texture_max} is not finite")));
        }
        let size = texture_max - texture_min;
        if size.x == 0.0 || size.y == 0.0 {
            return Err(Error::invalid(
                "texture_max",
                format!("rectangle {texture_min}..{texture_max} has zero width or height"),
            ));
        }
        Ok(Self { patch, texture_min, texture_max })
    }

    /// The patch on screen.
    #[inline]
    pub fn patch(&self) -> &BilinearPatch {
        &self.patch
    }
}

impl Mapping for BilinearMapping {
    fn texture_point(&self, x: f64, y: f64) -> Option<DVec2> {
        let st = self.patch.inverse(DVec2::new(x, y))?;
        let uv = self.texture_min + (self.texture_max - self.texture_min) * st;
        uv.is_finite().then_some(uv)
    }

    fn footprint(&self, x: f64, y: f64) -> Option<Footprint> {
        let st = self.patch.inverse(DVec2::new(x, y))?;
        let size = self.texture_max - self.texture_min;
        let uv = self.texture_min + size * st;
        let [[a, b], [c, d]] = self.patch.forward_jacobian(st);
        let det = a * d - b * c;
        // Singular where the patch folds or a corner collapses: no finite footprint.
        if det.is_nan() || det.abs() <= 1e-14 * (a.abs() + b.abs()) * (c.abs() + d.abs()) {
            return None;
        }
        let j = [[size.x * d / det, -size.x * b / det], [-size.y * c / det, size.y * a / det]];
        let fp = Footprint::from_f64(uv.x, uv.y, j);
        fp.is_finite().then_some(fp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn corners_and_round_trip() {
        let patch =
            BilinearPatch::new([v(10.0, 10.0), v(110.0, 20.0), v(90.0, 80.0), v(5.0, 120.0)]).unwrap();
        for (st, p) in [v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)].into_iter().zip(patch.corners()) {
            assert!((patch.forward(st) - p).length() < 1e-12);
            // Corners sit on the slack boundary: 1e-9 in parameters.
            assert!((patch.inverse(p).unwrap() - st).length() < 1e-9, "{st}");
        }
        for i in 0..=10 {
            for j in 0..=10 {
                let st = v(i as f64 / 10.0, j as f64 / 10.0);
                let back = patch.inverse(patch.forward(st)).unwrap();
                // Coordinates ~1e2, well-shaped patch: 1e-12 leaves ~100 ulps.
                assert!((back - st).length() < 1e-12, "{st} -> {back}");
            }
        }
        assert!(patch.inverse(v(-5.0, 50.0)).is_none());
        assert!(patch.inverse(v(200.0, 50.0)).is_none());
        assert!(patch.inverse(v(f64::NAN, 50.0)).is_none());
    }

    #[test]
    fn parallelogram_uses_linear_branch() {
        let patch = BilinearPatch::new([v(0.0, 0.0), v(4.0, 1.0), v(5.0, 4.0), v(1.0, 3.0)]).unwrap();
        let st = v(0.3, 0.7);
        assert!((patch.inverse(patch.forward(st)).unwrap() - st).length() < 1e-14);
    }

    #[test]
    fn collapsed_patch_is_degenerate() {
        let e = BilinearPatch::new([v(0.0, 0.0), v(1.0, 1.0), v(2.0, 2.0), v(3.0, 3.0)]).unwrap_err();
        assert!(e.to_string().starts_with("patch: degenerate:"), "{e}");
        let e = BilinearPatch::new([v(0.0, 0.0), v(1.0, 0.0), v(1.0, f64::NAN), v(0.0, 1.0)]).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
        // A triangle-shaped patch (one collapsed edge) is still a patch.
        assert!(BilinearPatch::new([v(0.0, 0.0), v(1.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)]).is_ok());
    }

    #[test]
    fn mapping_rejects_empty_rectangle() {
        let patch = BilinearPatch::new([v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)]).unwrap();
        let e = BilinearMapping::new(patch, v(0.0, 0.0), v(0.0, 5.0)).unwrap_err();
        assert!(e.to_string().starts_with("texture_max:"), "{e}");
        let e = BilinearMapping::new(patch, v(f64::NAN, 0.0), v(1.0, 5.0)).unwrap_err();
        assert!(e.to_string().starts_with("texture_min:"), "{e}");
    }

    #[test]
    fn unit_square_patch_on_pixels_is_identity_like() {
        let patch = BilinearPatch::new([v(0.0, 0.0), v(64.0, 0.0), v(64.0, 64.0), v(0.0, 64.0)]).unwrap();
        let m = BilinearMapping::new(patch, v(0.0, 0.0), v(64.0, 64.0)).unwrap();
        let fp = m.footprint(10.5, 20.5).unwrap();
        assert_eq!((fp.u, fp.v), (10.5, 20.5));
        assert_eq!(fp, Footprint::identity(10.5, 20.5));
        assert!(m.footprint(64.5, 20.5).is_none());
    }
}
