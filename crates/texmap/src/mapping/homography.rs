//! Projective maps of the plane: the survey's "perspective mapping" (ALGORITHMS.md §1.1-1.6).

use glam::{DVec2, DVec3};

use crate::error::{Error, Result};
use crate::mapping::solve::{adjoint3, apply_affine3, det3, hartley, mul3, solve_dlt};
use crate::mapping::{Footprint, Mapping};

/// Smallest Hadamard ratio `|det| / Π‖row‖` (or over columns, whichever is larger) that counts
/// as non-singular. Scale-free: `k·H` has the same ratio for every `k ≠ 0`; using the better of
/// rows and columns keeps large translations (or large perspective terms) from counting as
/// near-singular.
pub(crate) const MIN_HADAMARD_RATIO: f64 = 1e-12;

/// Below this sine of a triangle's largest angle, three points count as collinear.
const MIN_SINE: f64 = 1e-10;

/// A quad is treated as an exact parallelogram when `|P0 - P1 + P2 - P3|` is below this
/// fraction of its size (the survey's affine special case, ALGORITHMS.md §1.3).
const PARALLELOGRAM_TOL: f64 = 1e-13;

/// Projective map, column-vector convention: `[x' y' w']^T = H [x y 1]^T`, rows stored
/// row-major (same layout as OpenCV's 3×3 matrices).
///
/// `k·H` is the same map for any `k ≠ 0`, but the sign of `w` tells which side of the eye (or
/// of the horizon) a point lies on, so this type only ever rescales by positive factors.
/// As a [`Mapping`], the matrix is read as screen → texture (survey §"Mapping";
/// ALGORITHMS.md §1.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homography {
    m: [[f64; 3]; 3],
}

impl Default for Homography {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Homography {
    /// The identity map.
    pub const IDENTITY: Self = Self { m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] };

    /// A homography from its rows.
    ///
    /// # Errors
    /// [`Error::Singular`] naming `homography` if an entry is not finite, or if the matrix is
    /// singular: its Hadamard ratio `|det| / Π‖row‖` (or the same over columns, whichever is
    /// larger) is below 1e-12.
    pub fn from_rows(m: [[f64; 3]; 3]) -> Result<Self> {
        if m.iter().flatten().any(|c| !c.is_finite()) {
            return Err(Error::singular("homography", "an entry is not finite"));
        }
        let ratio = hadamard_ratio(&m);
        if ratio.is_nan() || ratio < MIN_HADAMARD_RATIO {
            return Err(Error::singular(
                "homography",
                format!("matrix is singular (|det| / norms = {ratio:.3e}, need >= {MIN_HADAMARD_RATIO:e})"),
            ));
        }
        Ok(Self { m })
    }

    /// A homography from rows the caller has already checked (or for which a singular matrix
    /// is harmless: every evaluation stays total).
    pub(crate) fn from_rows_unchecked(m: [[f64; 3]; 3]) -> Self {
        Self { m }
    }

    /// The rows of the matrix.
    #[inline]
    pub fn rows(&self) -> [[f64; 3]; 3] {
        self.m
    }

    /// Translation by `(dx, dy)`.
    pub fn translation(dx: f64, dy: f64) -> Self {
        Self { m: [[1.0, 0.0, dx], [0.0, 1.0, dy], [0.0, 0.0, 1.0]] }
    }

    /// Scaling by `sx` along x and `sy` along y.
    ///
    /// A zero factor gives a singular matrix: [`Homography::inverse`] then fails.
    pub fn scale(sx: f64, sy: f64) -> Self {
        Self { m: [[sx, 0.0, 0.0], [0.0, sy, 0.0], [0.0, 0.0, 1.0]] }
    }

    /// `H [p.x p.y 1]^T`, before the divide by `w`.
    #[inline]
    pub fn apply_homogeneous(&self, p: DVec2) -> DVec3 {
        let m = &self.m;
        DVec3::new(
            m[0][0] * p.x + m[0][1] * p.y + m[0][2],
            m[1][0] * p.x + m[1][1] * p.y + m[1][2],
            m[2][0] * p.x + m[2][1] * p.y + m[2][2],
        )
    }

    /// The image of `p`.
    ///
    /// `None` when `w <= 0` (behind the eye, or past the horizon) or the result is not finite.
    #[inline]
    pub fn apply(&self, p: DVec2) -> Option<DVec2> {
        let q = self.apply_homogeneous(p);
        if q.z.is_nan() || q.z <= 0.0 {
            return None;
        }
        let r = DVec2::new(q.x / q.z, q.y / q.z);
        r.is_finite().then_some(r)
    }

    /// The analytic Jacobian at `p`, `[[du_dx, du_dy], [dv_dx, dv_dy]]` (ALGORITHMS.md §1.6).
    ///
    /// `None` wherever [`Homography::apply`] is `None`, or the derivatives are not finite.
    pub fn jacobian(&self, p: DVec2) -> Option<[[f64; 2]; 2]> {
        let q = self.apply_homogeneous(p);
        if q.z.is_nan() || q.z <= 0.0 {
            return None;
        }
        let (u, v) = (q.x / q.z, q.y / q.z);
        let m = &self.m;
        let j = [
            [(m[0][0] - m[2][0] * u) / q.z, (m[0][1] - m[2][1] * u) / q.z],
            [(m[1][0] - m[2][0] * v) / q.z, (m[1][1] - m[2][1] * v) / q.z],
        ];
        (u.is_finite() && v.is_finite() && j.iter().flatten().all(|c| c.is_finite())).then_some(j)
    }

    /// The determinant of the matrix.
    #[inline]
    pub fn determinant(&self) -> f64 {
        det3(&self.m)
    }

    /// The adjoint (adjugate) matrix, `det(H)·H⁻¹`, computed without a division
    /// (ALGORITHMS.md §1.2).
    ///
    /// Column convention: the transposed cofactor matrix of `H`. Its `w` has the sign of
    /// `det(H)` times the original's; [`Homography::inverse`] corrects for that.
    pub fn adjoint(&self) -> [[f64; 3]; 3] {
        adjoint3(&self.m)
    }

    /// The inverse map, scaled so that `w` keeps its sign.
    ///
    /// Computed as `sign(det)·adj(H)` (ALGORITHMS.md §1.2): for `p` with `w(p) > 0`, the
    /// inverse maps `H(p)` back to `p` with positive `w`. The result is rescaled by a positive
    /// factor so that `h22 = 1` where that is well-conditioned (so affine maps stay exactly
    /// affine), else so the largest `|entry|` is 1.
    ///
    /// # Errors
    /// [`Error::Singular`] naming `homography` if the determinant is zero or not finite.
    pub fn inverse(&self) -> Result<Self> {
        let det = self.determinant();
        if !(det != 0.0 && det.is_finite()) {
            return Err(Error::singular("homography", "matrix is singular: it has no inverse"));
        }
        let s = det.signum();
        let adj = self.adjoint().map(|row| row.map(|c| c * s));
        let m = normalize_positive(adj);
        if m.iter().flatten().any(|c| !c.is_finite()) {
            return Err(Error::singular("homography", "inverse is not finite"));
        }
        Ok(Self { m })
    }

    /// Apply `self` first, then `next` (the matrix product `next · self`, not rescaled).
    ///
    /// `w` of the product at `p` is `w_self(p) · w_next(self(p))`, so the product is `None`
    /// exactly where the sequential application is.
    pub fn then(&self, next: &Homography) -> Homography {
        Self { m: mul3(&next.m, &self.m) }
    }

    /// The same projective map with its sign chosen so that `w(p) > 0`.
    ///
    /// # Errors
    /// [`Error::Degenerate`] naming `p` if `w(p)` is zero or not finite (`p` maps to infinity).
    pub fn with_positive_w_at(&self, p: DVec2) -> Result<Self> {
        let w = self.apply_homogeneous(p).z;
        if w > 0.0 {
            Ok(*self)
        } else if w < 0.0 {
            Ok(Self { m: self.m.map(|row| row.map(|c| -c)) })
        } else {
            Err(Error::degenerate("p", format!("w = {w} at ({}, {}): the point maps to infinity", p.x, p.y)))
        }
    }

    /// The map taking the unit square's corners `(0,0), (1,0), (1,1), (0,1)` to `quad[0..4]`.
    ///
    /// Heckbert's closed form (ALGORITHMS.md §1.3), with the affine special case when the quad
    /// is a parallelogram to within 1e-13 of its size. `w > 0` over the whole square.
    ///
    /// # Errors
    /// [`Error::Degenerate`] naming `quad` if [`validate_quad`] rejects it.
    pub fn square_to_quad(quad: [DVec2; 4]) -> Result<Self> {
        square_to_quad_named("quad", quad)
    }

    /// The map taking `quad[0..4]` to the unit square's corners `(0,0), (1,0), (1,1), (0,1)`.
    ///
    /// The inverse of [`Homography::square_to_quad`]; `w > 0` over the whole quad.
    ///
    /// # Errors
    /// [`Error::Degenerate`] naming `quad` if [`validate_quad`] rejects it.
    pub fn quad_to_square(quad: [DVec2; 4]) -> Result<Self> {
        quad_to_square_named("quad", quad)
    }

    /// The map taking the rectangle's corners `(min.x,min.y), (max.x,min.y), (max.x,max.y),
    /// (min.x,max.y)` to `quad[0..4]` (ALGORITHMS.md §1.3, last item).
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `min`/`max` if they are not finite or `max` does not
    /// exceed `min` in both coordinates; [`Error::Degenerate`] naming `quad` if
    /// [`validate_quad`] rejects it.
    pub fn rect_to_quad(min: DVec2, max: DVec2, quad: [DVec2; 4]) -> Result<Self> {
        if !min.is_finite() {
            return Err(Error::invalid("min", format!("{min} is not finite")));
        }
        if !max.is_finite() {
            return Err(Error::invalid("max", format!("{max} is not finite")));
        }
        let size = max - min;
        if !(size.x > 0.0 && size.y > 0.0) {
            return Err(Error::invalid("max", format!("{max} must exceed min {min} in x and y")));
        }
        let to_square = Self::translation(-min.x, -min.y).then(&Self::scale(1.0 / size.x, 1.0 / size.y));
        let h = to_square.then(&square_to_quad_named("quad", quad)?);
        if hadamard_ratio(&h.m) >= MIN_HADAMARD_RATIO && h.m.iter().flatten().all(|c| c.is_finite()) {
            Ok(h)
        } else {
            Err(Error::invalid("max", format!("rectangle {min}..{max} is too thin for a non-singular map")))
        }
    }

    /// The map taking `src[k]` to `dst[k]`, closed form through the unit square
    /// (ALGORITHMS.md §1.4, route 1).
    ///
    /// `w > 0` over the whole of `src`. Orientations may differ (the map then mirrors).
    ///
    /// # Errors
    /// [`Error::Degenerate`] naming `src` or `dst` if [`validate_quad`] rejects it.
    pub fn quad_to_quad(src: [DVec2; 4], dst: [DVec2; 4]) -> Result<Self> {
        let to_square = quad_to_square_named("src", src)?;
        let from_square = square_to_quad_named("dst", dst)?;
        let m = normalize_positive(mul3(&from_square.m, &to_square.m));
        if m.iter().flatten().all(|c| c.is_finite()) && hadamard_ratio(&m) >= MIN_HADAMARD_RATIO {
            Ok(Self { m })
        } else {
            Err(Error::degenerate("src", "quads too ill-conditioned for a non-singular map"))
        }
    }

    /// The map taking `src[k]` to `dst[k]`, by the general linear solve (ALGORITHMS.md §1.4,
    /// route 2).
    ///
    /// Both point sets are Hartley-normalized (zero mean, mean radius √2), the 8×9 DLT system
    /// is solved for its null vector in f64 by Gauss-Jordan elimination with full pivoting over
    /// all 9 unknowns (so a true `h22 = 0` is found, not forced to 1), then denormalized. The
    /// points need not form convex quads, but `w` must have one sign at all four `src` points;
    /// the result is signed so that it is positive there.
    ///
    /// # Errors
    /// [`Error::Degenerate`] naming `src` or `dst` if a point is not finite, three points are
    /// collinear (or two coincide), or the points admit no unique map; naming `src` if the map
    /// sends a point to infinity or `w` changes sign between the points ("maps across the
    /// horizon").
    pub fn from_point_pairs(src: [DVec2; 4], dst: [DVec2; 4]) -> Result<Self> {
        check_points("src", &src)?;
        check_points("dst", &dst)?;
        let (ts, _) = hartley(&src);
        let (td, td_inv) = hartley(&dst);
        let ns = src.map(|p| apply_affine3(&ts, p));
        let nd = dst.map(|p| apply_affine3(&td, p));
        let hn = solve_dlt(&ns, &nd)
            .ok_or_else(|| Error::degenerate("src", "points admit no unique homography"))?;
        let mut m = mul3(&td_inv, &mul3(&hn, &ts));

        // Fix the sign of w: one sign at every source point, then positive.
        let ws = src.map(|p| m[2][0] * p.x + m[2][1] * p.y + m[2][2]);
        for (k, (&w, p)) in ws.iter().zip(src).enumerate() {
            let scale = (m[2][0] * p.x).abs() + (m[2][1] * p.y).abs() + m[2][2].abs();
            if w.is_nan() || w.abs() <= 1e-12 * scale {
                return Err(Error::degenerate("src", format!("point {k} maps to infinity (w = 0)")));
            }
        }
        if ws.iter().any(|&w| w > 0.0) && ws.iter().any(|&w| w < 0.0) {
            return Err(Error::degenerate(
                "src",
                "maps across the horizon (w changes sign between the points; split the quad first)",
            ));
        }
        if ws[0] < 0.0 {
            m = m.map(|row| row.map(|c| -c));
        }
        let m = normalize_positive(m);
        if m.iter().flatten().all(|c| c.is_finite()) && hadamard_ratio(&m) >= MIN_HADAMARD_RATIO {
            Ok(Self { m })
        } else {
            Err(Error::degenerate("src", "points too ill-conditioned for a non-singular map"))
        }
    }

    /// True when the bottom row is exactly `(0, 0, c)`: `w` is constant, so the map is affine.
    ///
    /// Exact on purpose: the closed-form constructors, [`Homography::translation`],
    /// [`Homography::scale`], inverses and products of affine maps all keep exact zeros, while
    /// [`Homography::from_point_pairs`] may leave rounding noise there.
    #[inline]
    pub fn is_affine(&self) -> bool {
        self.m[2][0] == 0.0 && self.m[2][1] == 0.0
    }
}

/// Check that `quad` is a usable quadrilateral: finite, no three corners collinear, convex.
///
/// Corners must go around the quad (either orientation). Three corners count as collinear when
/// the sine of their triangle's largest angle is below 1e-10 (so coincident corners do too).
/// Convexity: the cross products of consecutive edges must all share one sign (ALGORITHMS.md
/// §1.4, pitfalls).
///
/// # Errors
/// [`Error::Degenerate`] naming `name`, with the reason: a corner not finite, three corners
/// collinear, edges crossing (a bow-tie), or a reflex corner.
pub fn validate_quad(name: &str, quad: &[DVec2; 4]) -> Result<()> {
    for (k, p) in quad.iter().enumerate() {
        if !p.is_finite() {
            return Err(Error::degenerate(name, format!("corner {k} = {p} is not finite")));
        }
    }
    for skip in 0..4 {
        let [i, j, k] = sorted3([(skip + 1) % 4, (skip + 2) % 4, (skip + 3) % 4]);
        if collinear(quad[i], quad[j], quad[k]) {
            return Err(Error::degenerate(name, format!("corners {i}, {j}, {k} are collinear or coincide")));
        }
    }
    let turns: [f64; 4] = std::array::from_fn(|k| {
        let prev = quad[(k + 3) % 4];
        let next = quad[(k + 1) % 4];
        (quad[k] - prev).perp_dot(next - quad[k])
    });
    let positive = turns.iter().filter(|&&c| c > 0.0).count();
    match positive {
        0 | 4 => Ok(()),
        2 => {
            Err(Error::degenerate(name, "edges cross (a bow-tie): give the corners in order around the quad"))
        }
        _ => {
            let minority = positive == 1;
            let k = turns.iter().position(|&c| (c > 0.0) == minority).unwrap_or(0);
            Err(Error::degenerate(name, format!("not convex (reflex corner at {k})")))
        }
    }
}

/// Read as screen → texture: `(u, v) = (U/W, V/W)` with `[U V W]^T = H [x y 1]^T`.
impl Mapping for Homography {
    #[inline]
    fn texture_point(&self, x: f64, y: f64) -> Option<DVec2> {
        self.apply(DVec2::new(x, y))
    }

    #[inline]
    fn footprint(&self, x: f64, y: f64) -> Option<Footprint> {
        let q = self.apply_homogeneous(DVec2::new(x, y));
        footprint_at(&self.m, q.x, q.y, q.z)
    }

    /// The survey's incremental form (ALGORITHMS.md §1.5): U, V, W seeded in f64 at the row's
    /// first pixel centre, then 3 adds and one reciprocal per pixel. f64 keeps the drift over
    /// a row below 1e-12 relative for any practical width.
    fn row_footprints(&self, x0: u32, y: u32, out: &mut [Option<Footprint>]) {
        let m = &self.m;
        let seed = self.apply_homogeneous(DVec2::new(f64::from(x0) + 0.5, f64::from(y) + 0.5));
        let (mut big_u, mut big_v, mut big_w) = (seed.x, seed.y, seed.z);
        for slot in out.iter_mut() {
            *slot = footprint_at(m, big_u, big_v, big_w);
            big_u += m[0][0];
            big_v += m[1][0];
            big_w += m[2][0];
        }
    }
}

/// The footprint from homogeneous texture coordinates `(U, V, W)` (ALGORITHMS.md §1.6).
///
/// `U, V, W` and the division stay in f64 (positions far from the origin keep their
/// precision); the Jacobian, which needs only relative accuracy, is formed in f32.
#[inline(always)]
fn footprint_at(m: &[[f64; 3]; 3], big_u: f64, big_v: f64, big_w: f64) -> Option<Footprint> {
    // Also false for NaN.
    if big_w.is_nan() || big_w <= 0.0 {
        return None;
    }
    let r = 1.0 / big_w;
    let (u, v) = ((big_u * r) as f32, (big_v * r) as f32);
    let r = r as f32;
    let f = Footprint {
        u,
        v,
        du_dx: (m[0][0] as f32 - m[2][0] as f32 * u) * r,
        du_dy: (m[0][1] as f32 - m[2][1] as f32 * u) * r,
        dv_dx: (m[1][0] as f32 - m[2][0] as f32 * v) * r,
        dv_dy: (m[1][1] as f32 - m[2][1] as f32 * v) * r,
    };
    f.is_finite().then_some(f)
}

// --- Closed-form constructors --------------------------------------------------------------

/// [`Homography::square_to_quad`], with errors naming `name`.
fn square_to_quad_named(name: &str, quad: [DVec2; 4]) -> Result<Homography> {
    validate_quad(name, &quad)?;
    let [p0, p1, p2, p3] = quad;
    let s = p0 - p1 + p2 - p3;
    let size = quad.iter().map(|&p| (p - p0).abs().max_element()).fold(0.0, f64::max);
    let m = if s.x.abs() <= PARALLELOGRAM_TOL * size && s.y.abs() <= PARALLELOGRAM_TOL * size {
        // Parallelogram: affine.
        [[p1.x - p0.x, p2.x - p1.x, p0.x], [p1.y - p0.y, p2.y - p1.y, p0.y], [0.0, 0.0, 1.0]]
    } else {
        let d1 = p1 - p2;
        let d2 = p3 - p2;
        let den = d1.perp_dot(d2);
        let g = s.perp_dot(d2) / den;
        let h = d1.perp_dot(s) / den;
        [
            [p1.x - p0.x + g * p1.x, p3.x - p0.x + h * p3.x, p0.x],
            [p1.y - p0.y + g * p1.y, p3.y - p0.y + h * p3.y, p0.y],
            [g, h, 1.0],
        ]
    };
    if m.iter().flatten().all(|c| c.is_finite()) && hadamard_ratio(&m) >= MIN_HADAMARD_RATIO {
        Ok(Homography { m })
    } else {
        Err(Error::degenerate(name, "quad too ill-conditioned for a non-singular map"))
    }
}

/// [`Homography::quad_to_square`], with errors naming `name`.
fn quad_to_square_named(name: &str, quad: [DVec2; 4]) -> Result<Homography> {
    square_to_quad_named(name, quad)?
        .inverse()
        .map_err(|_| Error::degenerate(name, "quad too ill-conditioned for a non-singular map"))
}

// --- General solve (DLT) --------------------------------------------------------------------

/// Finite points, no three collinear.
fn check_points(name: &str, pts: &[DVec2; 4]) -> Result<()> {
    for (k, p) in pts.iter().enumerate() {
        if !p.is_finite() {
            return Err(Error::degenerate(name, format!("point {k} = {p} is not finite")));
        }
    }
    for skip in 0..4 {
        let [i, j, k] = sorted3([(skip + 1) % 4, (skip + 2) % 4, (skip + 3) % 4]);
        if collinear(pts[i], pts[j], pts[k]) {
            return Err(Error::degenerate(name, format!("points {i}, {j}, {k} are collinear or coincide")));
        }
    }
    Ok(())
}

// --- Small helpers --------------------------------------------------------------------------

fn sorted3(mut v: [usize; 3]) -> [usize; 3] {
    v.sort_unstable();
    v
}

/// True when `a, b, c` are collinear: the sine of their triangle's largest angle is below
/// [`MIN_SINE`] (that angle sits between the two shorter edges).
pub(crate) fn collinear(a: DVec2, b: DVec2, c: DVec2) -> bool {
    let mut lens = [(b - a).length(), (c - b).length(), (a - c).length()];
    lens.sort_unstable_by(f64::total_cmp);
    let cross = (b - a).perp_dot(c - a).abs();
    cross.is_nan() || cross <= MIN_SINE * lens[0] * lens[1]
}

/// Rescale by a positive factor: to `h22 = 1` when `|h22|` is at least 1e-8 of the largest
/// entry (its sign kept), else to a largest `|entry|` of 1.
fn normalize_positive(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let max = m.iter().flatten().fold(0.0f64, |acc, c| acc.max(c.abs()));
    if !(max > 0.0 && max.is_finite()) {
        return m;
    }
    let k = if m[2][2].abs() >= 1e-8 * max { m[2][2].abs() } else { max };
    m.map(|row| row.map(|c| c / k))
}

/// `|det| / Π‖row‖` or `|det| / Π‖column‖`, whichever is larger; 0 for a zero row or column.
fn hadamard_ratio(m: &[[f64; 3]; 3]) -> f64 {
    // Scale first so the products cannot overflow; the ratio is scale-free.
    let max = m.iter().flatten().fold(0.0f64, |acc, c| acc.max(c.abs()));
    if !(max > 0.0 && max.is_finite()) {
        return 0.0;
    }
    let s = m.map(|row| row.map(|c| c / max));
    let det = det3(&s).abs();
    let rows: f64 = s.iter().map(|r| r.iter().map(|c| c * c).sum::<f64>().sqrt()).product();
    let cols: f64 = (0..3).map(|j| (0..3).map(|i| s[i][j] * s[i][j]).sum::<f64>().sqrt()).product();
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

    const PERSPECTIVE_QUAD: [DVec2; 4] =
        [DVec2::new(10.0, 20.0), DVec2::new(200.0, 5.0), DVec2::new(170.0, 140.0), DVec2::new(30.0, 90.0)];

    #[test]
    fn square_to_quad_hits_corners() {
        let h = Homography::square_to_quad(PERSPECTIVE_QUAD).unwrap();
        assert!(!h.is_affine());
        for (s, q) in [v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)].into_iter().zip(PERSPECTIVE_QUAD) {
            // Closed form, coordinates ~1e2: a few ulps times 1e2.
            assert!((h.apply(s).unwrap() - q).length() < 1e-10, "{s} -> {:?} != {q}", h.apply(s));
        }
    }

    #[test]
    fn parallelogram_is_exactly_affine() {
        let q = [v(1.0, 1.0), v(5.0, 2.0), v(7.0, 6.0), v(3.0, 5.0)];
        let h = Homography::square_to_quad(q).unwrap();
        assert!(h.is_affine());
        assert!(h.inverse().unwrap().is_affine());
        assert_eq!(h.inverse().unwrap().rows()[2], [0.0, 0.0, 1.0]);
    }

    #[test]
    fn adjoint_times_matrix_is_det_identity() {
        let h = Homography::from_rows([[2.0, 0.3, 5.0], [-0.4, 1.5, 7.0], [0.001, 0.002, 1.1]]).unwrap();
        let p = mul3(&h.adjoint(), &h.rows());
        let det = h.determinant();
        for (i, row) in p.iter().enumerate() {
            for (j, &c) in row.iter().enumerate() {
                let want = if i == j { det } else { 0.0 };
                // Entries ~10, products of three: 1e-12 absolute is ~1e4 ulps of headroom.
                assert!((c - want).abs() < 1e-12, "adj*H[{i}][{j}] = {c}, want {want}");
            }
        }
    }

    #[test]
    fn inverse_preserves_sign_of_w_for_negative_det() {
        // A mirror (det < 0) with perspective.
        let h = Homography::from_rows([[-1.0, 0.0, 100.0], [0.0, 1.0, 0.0], [0.001, 0.0, 1.0]]).unwrap();
        assert!(h.determinant() < 0.0);
        let inv = h.inverse().unwrap();
        let p = v(30.0, 40.0);
        let q = h.apply(p).unwrap();
        let back = inv.apply_homogeneous(q);
        assert!(back.z > 0.0);
        assert!((inv.apply(q).unwrap() - p).length() < 1e-10);
    }

    #[test]
    fn from_rows_rejects_singular_and_non_finite() {
        let e = Homography::from_rows([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]]).unwrap_err();
        assert!(matches!(e, Error::Singular { .. }) && e.to_string().starts_with("homography:"), "{e}");
        let e = Homography::from_rows([[f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
        // A large translation is not "singular".
        assert!(Homography::from_rows([[1.0, 0.0, 1e7], [0.0, 1.0, -1e7], [0.0, 0.0, 1.0]]).is_ok());
        assert!(Homography::scale(0.0, 1.0).inverse().is_err());
    }

    #[test]
    fn w_at_or_below_zero_gives_none() {
        let h = Homography::from_rows([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-0.01, 0.0, 1.0]]).unwrap();
        assert!(h.apply(v(99.0, 0.0)).is_some());
        assert!(h.apply(v(100.0, 0.0)).is_none()); // w = 0
        assert!(h.apply(v(150.0, 0.0)).is_none()); // w < 0
        assert!(h.jacobian(v(150.0, 0.0)).is_none());
        assert!(h.footprint(150.0, 3.0).is_none());
        assert!(h.apply(v(f64::NAN, 0.0)).is_none());
        let flipped = h.with_positive_w_at(v(150.0, 0.0)).unwrap();
        assert!(flipped.apply(v(150.0, 0.0)).is_some());
        let e = h.with_positive_w_at(v(100.0, 5.0)).unwrap_err();
        assert!(e.to_string().starts_with("p:"), "{e}");
    }

    #[test]
    fn dlt_finds_true_h22_zero_without_normalization() {
        // The source origin maps to infinity: h22 = 0 in the raw frame.
        let h = [[1.0, 0.0, 5.0], [0.0, 1.0, 3.0], [0.01, 0.002, 0.0]];
        let hh = Homography { m: h };
        let src = [v(10.0, 10.0), v(100.0, 10.0), v(100.0, 100.0), v(10.0, 100.0)];
        let dst = src.map(|p| hh.apply(p).unwrap());
        let m = solve_dlt(&src, &dst).unwrap();
        // Compare up to scale, after normalizing by the (1,1) entry (true value 1).
        let k = m[1][1];
        for i in 0..3 {
            for j in 0..3 {
                // Raw coordinates up to 1e2, unnormalized solve: 1e-9 allows cond ~1e7.
                assert!((m[i][j] / k - h[i][j]).abs() < 1e-9, "m[{i}][{j}] = {}", m[i][j] / k);
            }
        }
        let g = Homography::from_point_pairs(src, dst).unwrap();
        assert!(g.rows()[2][2].abs() < 1e-12);
        for (s, d) in src.iter().zip(dst) {
            assert!((g.apply(*s).unwrap() - d).length() < 1e-9 * d.length().max(1.0));
        }
    }

    #[test]
    fn validate_quad_names_argument_and_reason() {
        let bow = [v(0.0, 0.0), v(1.0, 1.0), v(1.0, 0.0), v(0.0, 1.0)];
        let e = validate_quad("quad", &bow).unwrap_err();
        assert!(e.to_string().starts_with("quad: degenerate:") && e.to_string().contains("cross"), "{e}");
        let dart = [v(0.0, 0.0), v(4.0, 0.0), v(1.0, 1.0), v(0.0, 4.0)];
        let e = validate_quad("dst", &dart).unwrap_err();
        assert!(e.to_string().starts_with("dst:") && e.to_string().contains("convex"), "{e}");
        let line = [v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0), v(0.0, 4.0)];
        let e = validate_quad("src", &line).unwrap_err();
        assert!(e.to_string().contains("collinear"), "{e}");
        let inf = [v(0.0, 0.0), v(1.0, 0.0), v(f64::INFINITY, 1.0), v(0.0, 4.0)];
        assert!(validate_quad("q", &inf).unwrap_err().to_string().contains("not finite"));
        assert!(validate_quad("q", &PERSPECTIVE_QUAD).is_ok());
        let mut cw = PERSPECTIVE_QUAD;
        cw.reverse();
        assert!(validate_quad("q", &cw).is_ok());
    }

    #[test]
    fn row_footprints_match_footprint() {
        let h = Homography::quad_to_square(PERSPECTIVE_QUAD).unwrap().then(&Homography::scale(512.0, 256.0));
        let mut row = vec![None; 300];
        h.row_footprints(3, 57, &mut row);
        for (k, got) in row.iter().enumerate() {
            let want = h.footprint(3.0 + k as f64 + 0.5, 57.5);
            assert_eq!(got.is_some(), want.is_some());
            if let (Some(g), Some(w)) = (got, want) {
                // f32 storage: 1e-6 relative.
                let tol = 1e-6 * (1.0 + w.u.abs().max(w.v.abs()));
                assert!((g.u - w.u).abs() <= tol && (g.v - w.v).abs() <= tol, "{g:?} vs {w:?}");
            }
        }
    }
}
