//! Mappings from screen space to texture space, each with its exact Jacobian (survey,
//! "Mapping"; ALGORITHMS.md §1).
//!
//! Conventions, fixed here for the whole crate:
//! - Screen coordinates are pixels with pixel `(x, y)` covering `[x, x+1) × [y, y+1)`, so its
//!   centre is `(x + 0.5, y + 0.5)`.
//! - Texture coordinates are level-0 texels with the same convention (centre at `+0.5`).
//! - Derivatives are *full* pixel-to-pixel derivatives: `du_dx` is the change of `u` for a
//!   step of one whole pixel in `x` (not a half pixel as some systems use).

mod affine;
mod bilinear_patch;
mod homography;
mod remap;
mod solve;
mod triangle;

pub use self::affine::Affine;
pub use self::bilinear_patch::{BilinearMapping, BilinearPatch};
pub use self::homography::{validate_quad, Homography};
pub use self::remap::Remap;
pub use self::triangle::Triangle;

use glam::DVec2;

/// Where a screen pixel's centre lands in the texture, and how the texture stretches there.
///
/// `(u, v)` are level-0 texel coordinates (texel centres at `+0.5`). The Jacobian
/// `J = [[du_dx, du_dy], [dv_dx, dv_dy]]` holds *full* pixel-to-pixel derivatives in texels per
/// pixel: the columns `(du_dx, dv_dx)` and `(du_dy, dv_dy)` are the texture-space images of a
/// one-pixel step in `x` and in `y`. A 1:1 identity warp has `J = I`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Footprint {
    /// Texel coordinate along the texture's width.
    pub u: f32,
    /// Texel coordinate along the texture's height.
    pub v: f32,
    /// ∂u/∂x, texels per pixel.
    pub du_dx: f32,
    /// ∂v/∂x, texels per pixel.
    pub dv_dx: f32,
    /// ∂u/∂y, texels per pixel.
    pub du_dy: f32,
    /// ∂v/∂y, texels per pixel.
    pub dv_dy: f32,
}

impl Footprint {
    /// A footprint from a position and the Jacobian `[[du_dx, du_dy], [dv_dx, dv_dy]]`, given
    /// in f64 (as mappings compute it) and stored in f32.
    #[inline]
    pub fn from_f64(u: f64, v: f64, jacobian: [[f64; 2]; 2]) -> Self {
        Self {
            u: u as f32,
            v: v as f32,
            du_dx: jacobian[0][0] as f32,
            du_dy: jacobian[0][1] as f32,
            dv_dx: jacobian[1][0] as f32,
            dv_dy: jacobian[1][1] as f32,
        }
    }

    /// The footprint of an identity (1:1) mapping at `(u, v)`.
    pub fn identity(u: f32, v: f32) -> Self {
        Self { u, v, du_dx: 1.0, dv_dx: 0.0, du_dy: 0.0, dv_dy: 1.0 }
    }

    /// The Jacobian determinant: texels of texture area per pixel of screen area (signed).
    #[inline]
    pub fn det(&self) -> f32 {
        self.du_dx * self.dv_dy - self.du_dy * self.dv_dx
    }

    /// Lengths of the Jacobian's columns `|(du_dx, dv_dx)|` and `|(du_dy, dv_dy)|`: the texel
    /// lengths of one-pixel steps in `x` and `y` (the sides of the tangent parallelogram).
    #[inline]
    pub fn side_lengths(&self) -> (f32, f32) {
        (self.du_dx.hypot(self.dv_dx), self.du_dy.hypot(self.dv_dy))
    }

    /// Half-widths `(hu, hv)` of the axis-aligned box around the tangent parallelogram of a
    /// unit-square pixel: `hu = (|du_dx| + |du_dy|)/2`, `hv = (|dv_dx| + |dv_dy|)/2`
    /// (ALGORITHMS.md §2.4). Not clamped; callers clamp to their minimum.
    #[inline]
    pub fn box_half_widths(&self) -> (f32, f32) {
        (0.5 * (self.du_dx.abs() + self.du_dy.abs()), 0.5 * (self.dv_dx.abs() + self.dv_dy.abs()))
    }

    /// Singular values `(major, minor)` of the Jacobian: the semi-axes of the texture ellipse
    /// that the unit circle in screen space maps to (ALGORITHMS.md §2.2), computed in f64.
    pub fn singular_values(&self) -> (f32, f32) {
        let (a, b, c, d) =
            (f64::from(self.du_dx), f64::from(self.du_dy), f64::from(self.dv_dx), f64::from(self.dv_dy));
        // Eigenvalues of J Jᵀ = [[a²+b², ac+bd], [ac+bd, c²+d²]].
        let p = a * a + b * b + c * c + d * d;
        let det = (a * d - b * c).powi(2);
        let r = (p * p - 4.0 * det).max(0.0).sqrt();
        let major = ((p + r) / 2.0).sqrt();
        let minor = if major > 0.0 { (det.sqrt() / major).max(0.0) } else { 0.0 };
        (major as f32, minor as f32)
    }

    /// True when every field is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        [self.u, self.v, self.du_dx, self.dv_dx, self.du_dy, self.dv_dy].iter().all(|c| c.is_finite())
    }
}

/// A map from screen space to texture space (the direction screen-order scanning needs).
///
/// Implementations are total: points with no pre-image (behind the eye, past the horizon,
/// outside a patch or triangle) give `None`, never a panic or a non-finite footprint.
pub trait Mapping: Sync {
    /// The texture point under screen point `(x, y)` (see the module's conventions).
    fn texture_point(&self, x: f64, y: f64) -> Option<DVec2>;

    /// The footprint at screen point `(x, y)`: [`Mapping::texture_point`] plus the exact
    /// analytic Jacobian there.
    fn footprint(&self, x: f64, y: f64) -> Option<Footprint>;

    /// Footprints of the centres of pixels `(x0 + k, y)` for `k in 0..out.len()`.
    ///
    /// The default calls [`Mapping::footprint`] per pixel; mappings with a cheaper incremental
    /// form (the survey's 3 adds + 2 divides for a homography) override it, re-seeding at the
    /// start of every row so rows are independent and results do not depend on threading.
    fn row_footprints(&self, x0: u32, y: u32, out: &mut [Option<Footprint>]) {
        let yc = f64::from(y) + 0.5;
        for (k, slot) in out.iter_mut().enumerate() {
            *slot = self.footprint(f64::from(x0) + k as f64 + 0.5, yc);
        }
    }
}

impl<M: Mapping + ?Sized> Mapping for &M {
    fn texture_point(&self, x: f64, y: f64) -> Option<DVec2> {
        (**self).texture_point(x, y)
    }
    fn footprint(&self, x: f64, y: f64) -> Option<Footprint> {
        (**self).footprint(x, y)
    }
    fn row_footprints(&self, x0: u32, y: u32, out: &mut [Option<Footprint>]) {
        (**self).row_footprints(x0, y, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn footprint_measures() {
        let fp = Footprint { u: 0.0, v: 0.0, du_dx: 3.0, dv_dx: 4.0, du_dy: -1.0, dv_dy: 0.5 };
        let (sx, sy) = fp.side_lengths();
        assert!((sx - 5.0).abs() < 1e-6 && (sy - 1.25f32.sqrt()).abs() < 1e-6, "{sx} {sy}");
        assert_eq!(fp.box_half_widths(), (2.0, 2.25));
        let (major, minor) = fp.singular_values();
        // Product = |det J| = |3·0.5 − (−1)·4| = 5.5; sum of squares = ‖J‖_F² = 26.25.
        assert!((major * minor - 5.5).abs() < 1e-5, "{major} {minor}");
        assert!((major * major + minor * minor - 26.25).abs() < 1e-4);
        let rot = Footprint { u: 0.0, v: 0.0, du_dx: 0.6, dv_dx: 0.8, du_dy: -1.6, dv_dy: 1.2 };
        let (major, minor) = rot.singular_values();
        assert!((major - 2.0).abs() < 1e-6 && (minor - 1.0).abs() < 1e-6, "{major} {minor}");
    }
}
