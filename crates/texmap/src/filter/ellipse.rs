//! The footprint ellipse (Greene & Heckbert 1986; ALGORITHMS.md §2.2): shared by `ewa`,
//! `ewa-mip`, `feline` and `stochastic`.
//!
//! The pixel is a disc of radius 1 (pixels overlap, 2 pixels wide: footprint model (ii) of
//! ALGORITHMS.md §0); the Jacobian maps it to the ellipse `{t : tᵀ M⁻¹ t ≤ 1}` with
//! `M = J Jᵀ`, in level-0 texels, whose semi-axes are the singular values of `J`. All set-up
//! arithmetic is f64: `det M` grows like texels⁴ and cancels badly in f32 for thin ellipses.

use crate::mapping::Footprint;

/// The symmetric matrix `M` of the ellipse `{t : tᵀ M⁻¹ t ≤ 1}` (texels²): for a Gaussian
/// filter over the ellipse, `M` is proportional to its covariance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Ellipse {
    pub m00: f64,
    pub m01: f64,
    pub m11: f64,
}

/// Semi-axes and the unit direction of the major axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Axes {
    /// Major semi-axis `a ≥ b`.
    pub major: f64,
    /// Minor semi-axis `b ≥ 0`.
    pub minor: f64,
    /// Unit vector `(du, dv)` along the major axis.
    pub dir: (f64, f64),
}

impl Ellipse {
    /// The ellipse of the unit disc under the footprint's Jacobian: `M = J Jᵀ`.
    #[inline]
    pub fn from_footprint(fp: &Footprint) -> Self {
        let (ux, uy, vx, vy) =
            (f64::from(fp.du_dx), f64::from(fp.du_dy), f64::from(fp.dv_dx), f64::from(fp.dv_dy));
        Self { m00: ux * ux + uy * uy, m01: ux * vx + uy * vy, m11: vx * vx + vy * vy }
    }

    /// The ellipse with the given semi-axes along unit `dir` (major) and its normal (minor).
    #[cfg(test)]
    pub fn from_axes(axes: &Axes) -> Self {
        let (c, s) = axes.dir;
        let (a2, b2) = (axes.major * axes.major, axes.minor * axes.minor);
        Self { m00: a2 * c * c + b2 * s * s, m01: (a2 - b2) * c * s, m11: a2 * s * s + b2 * c * c }
    }

    /// `det M = (major·minor)²`, never negative.
    #[inline]
    pub fn det(&self) -> f64 {
        (self.m00 * self.m11 - self.m01 * self.m01).max(0.0)
    }

    /// Semi-axes and major direction from the eigen-decomposition of `M`.
    #[inline]
    pub fn axes(&self) -> Axes {
        let p = self.m00 + self.m11;
        let d = self.m00 - self.m11;
        let r = (d * d + 4.0 * self.m01 * self.m01).sqrt();
        let lmax = 0.5 * (p + r);
        // The small eigenvalue from the determinant, not p − r, which cancels.
        let lmin = if lmax > 0.0 { self.det() / lmax } else { 0.0 };
        // Eigenvector of lmax: (m01, lmax − m00) or (lmax − m11, m01), the longer of the two.
        let (e0, e1) = ((self.m01, lmax - self.m00), (lmax - self.m11, self.m01));
        let (x, y) = if e0.0 * e0.0 + e0.1 * e0.1 >= e1.0 * e1.0 + e1.1 * e1.1 { e0 } else { e1 };
        let n = (x * x + y * y).sqrt();
        let dir = if n > 0.0 { (x / n, y / n) } else { (1.0, 0.0) };
        Axes { major: lmax.max(0.0).sqrt(), minor: lmin.max(0.0).sqrt(), dir }
    }

    /// The ellipse in the texel units of a level that scales level-0 coordinates by
    /// `(su, sv)` (`S M S` with `S = diag(su, sv)`).
    #[inline]
    pub fn scaled(&self, su: f64, sv: f64) -> Self {
        Self { m00: self.m00 * su * su, m01: self.m01 * su * sv, m11: self.m11 * sv * sv }
    }

    /// The ellipse convolved with a reconstruction Gaussian of one texel (`M + I`, Heckbert's
    /// "+1"): semi-axes at least 1 texel, so magnified and edge-on footprints still cover
    /// texel centres.
    #[inline]
    pub fn plus_identity(&self) -> Self {
        Self { m00: self.m00 + 1.0, m01: self.m01, m11: self.m11 + 1.0 }
    }

    /// Half-widths `(hu, hv)` of the ellipse's axis-aligned bounding box: `(√m00, √m11)`.
    #[inline]
    pub fn half_widths(&self) -> (f64, f64) {
        (self.m00.max(0.0).sqrt(), self.m11.max(0.0).sqrt())
    }

    /// True when every entry is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.m00.is_finite() && self.m01.is_finite() && self.m11.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fp(ux: f32, uy: f32, vx: f32, vy: f32) -> Footprint {
        Footprint { u: 0.0, v: 0.0, du_dx: ux, du_dy: uy, dv_dx: vx, dv_dy: vy }
    }

    #[test]
    fn axes_are_the_singular_values_and_round_trip() {
        for f in
            [fp(1.0, 0.0, 0.0, 1.0), fp(3.0, 1.0, -0.5, 2.0), fp(0.1, 7.0, 0.2, -0.3), fp(2.0, 2.0, 2.0, 2.0)]
        {
            let e = Ellipse::from_footprint(&f);
            let axes = e.axes();
            let (major, minor) = f.singular_values();
            assert!((axes.major - f64::from(major)).abs() < 1e-5 * axes.major, "{f:?}");
            assert!((axes.minor - f64::from(minor)).abs() < 1e-5 * axes.major, "{f:?}");
            let back = Ellipse::from_axes(&axes);
            for (x, y) in [(e.m00, back.m00), (e.m01, back.m01), (e.m11, back.m11)] {
                assert!((x - y).abs() < 1e-9 * (1.0 + e.m00 + e.m11), "{e:?} vs {back:?}");
            }
            // The major direction is an eigenvector: M d = a² d.
            let (c, s) = axes.dir;
            let md = (e.m00 * c + e.m01 * s, e.m01 * c + e.m11 * s);
            let a2 = axes.major * axes.major;
            assert!((md.0 - a2 * c).abs() < 1e-9 * (1.0 + a2) && (md.1 - a2 * s).abs() < 1e-9 * (1.0 + a2));
        }
    }

    #[test]
    fn the_rim_is_the_image_of_the_unit_circle() {
        let f = fp(3.0, 1.0, -0.5, 2.0);
        let e = Ellipse::from_footprint(&f);
        // tᵀ M⁻¹ t = 1 for t = J·(cos, sin).
        let det = e.det();
        for k in 0..16 {
            let th = k as f64 * 0.4;
            let (x, y) = (th.cos(), th.sin());
            let du = f64::from(f.du_dx) * x + f64::from(f.du_dy) * y;
            let dv = f64::from(f.dv_dx) * x + f64::from(f.dv_dy) * y;
            let value = (e.m11 * du * du - 2.0 * e.m01 * du * dv + e.m00 * dv * dv) / det;
            assert!((value - 1.0).abs() < 1e-9, "{value}");
        }
        let (hu, hv) = e.half_widths();
        assert!((hu - 10f64.sqrt()).abs() < 1e-12 && (hv - 4.25f64.sqrt()).abs() < 1e-12);
        assert_eq!(Ellipse::from_footprint(&fp(1.0, 1.0, 1.0, 1.0)).det(), 0.0);
        assert!(Ellipse::from_footprint(&fp(1.0, 1.0, 1.0, 1.0)).plus_identity().det() >= 1.0);
    }
}
