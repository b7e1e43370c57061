//! What the survey's direct convolution filters share (survey, "Direct Convolution";
//! ALGORITHMS.md §7): the texel budget and its switch to a pyramid level, the pixel's square
//! mapped to texture space, the scan conversion of a quadrilateral into runs of texel centres,
//! and the tangent map with its singular values floored (the reconstruction fallback).
//!
//! Used by `catmull`, `blinn-newell`, `feibush` and `gangnet`. Coordinates are level-0 texels
//! (centres at `+0.5`) unless a name says otherwise; a level's texel coordinates are level-0
//! ones times [`Levels::scale`].

use std::sync::Arc;

use glam::{DVec2, Vec4};

use crate::error::{Error, Result};
use crate::filter::ellipse::Ellipse;
use crate::filter::{budget_level, Bilinear, Pixel};
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::Pyramid;
use crate::probe::Probe;
use crate::texture::{Rgba, Texture, Wrap};

/// The most texels (or, for `gangnet`, texel reads) one lookup may cost, also when the
/// caller asked for no budget (`max_texels: None`): 2^30, about a second of work, so that a
/// footprint reaching to the horizon of a tiled plane (or an infinite one) still ends.
pub(crate) const HARD_MAX_TEXELS: u32 = 1 << 30;

/// Level texel coordinates beyond this magnitude are not scanned: indices and their spans
/// must fit an `i32` with room to spare.
const COORDINATE_LIMIT: f64 = (1u64 << 30) as f64;

/// The smallest `max_texels` a direct filter accepts: 16 texels.
///
/// Every method's count has a floor that no level goes below (Blinn–Newell's and Feibush's
/// parallelogram widened to one texel per pixel has a bounding box of at least 9 texels,
/// `(2√2 + 1)² ≈ 14.7` when rotated by 45°; Gangnet reads at least `4·1²`; Catmull's box at
/// least a texel), so a smaller budget would send every lookup to the coarsest level's 1×1
/// mean. With 16 every finite lookup fits on some level, and a magnified Catmull,
/// Blinn–Newell or Feibush lookup (any orientation) on level 0.
pub(crate) const MIN_MAX_TEXELS: u32 = 16;

/// Check a direct filter's `max_texels`.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `max_texels` for `Some(n)` with `n` below
/// [`MIN_MAX_TEXELS`] (16).
pub(crate) fn check_max_texels(max_texels: Option<u32>) -> Result<()> {
    match max_texels {
        Some(n) if n < MIN_MAX_TEXELS => Err(Error::invalid(
            "max_texels",
            format!("{n} is too small: must be at least {MIN_MAX_TEXELS} texels, or None for no budget"),
        )),
        _ => Ok(()),
    }
}

/// The period in texels of an axis of `n` texels with `wrap`: `n` for repeat, `2n` for
/// mirror, 0 for clamp and border (no period). Shared with `supersample`.
#[inline]
pub(crate) fn wrap_period(wrap: Wrap, n: u32) -> f64 {
    match wrap {
        Wrap::Repeat => f64::from(n),
        Wrap::Mirror => 2.0 * f64::from(n),
        Wrap::Clamp | Wrap::Border => 0.0,
    }
}

/// A 2×2 matrix by rows: `[[a, b], [c, d]]`.
pub(crate) type Mat2 = [[f64; 2]; 2];

/// `m · p`.
#[inline(always)]
pub(crate) fn mul(m: &Mat2, p: DVec2) -> DVec2 {
    DVec2::new(m[0][0] * p.x + m[0][1] * p.y, m[1][0] * p.x + m[1][1] * p.y)
}

/// The footprint's Jacobian `[[du_dx, du_dy], [dv_dx, dv_dy]]` in f64.
#[inline]
pub(crate) fn jacobian(fp: &Footprint) -> Mat2 {
    [[f64::from(fp.du_dx), f64::from(fp.du_dy)], [f64::from(fp.dv_dx), f64::from(fp.dv_dy)]]
}

/// `diag(s) · m`: a level-0 Jacobian in the texels of a level with scale `s`.
#[inline]
pub(crate) fn scale_rows(m: &Mat2, s: DVec2) -> Mat2 {
    [[m[0][0] * s.x, m[0][1] * s.x], [m[1][0] * s.y, m[1][1] * s.y]]
}

/// The inverse of `m` (non-finite when `m` is singular).
#[inline]
pub(crate) fn inverse(m: &Mat2) -> Mat2 {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let r = 1.0 / det;
    [[m[1][1] * r, -m[0][1] * r], [-m[1][0] * r, m[0][0] * r]]
}

/// The tangent map `j` with its singular values raised to at least `floor`, and its inverse;
/// `j` itself (and `j⁻¹`) when both already are, with `false`.
///
/// With `j = U Σ Vᵀ` this is `U max(Σ, floor) Vᵀ`: the same orientation and the same map along
/// any direction stretched by at least `floor`, widened along the others. It is what the direct
/// filters use when their support in texture space is narrower than `floor` texels along an
/// axis (magnification, or an edge-on footprint): there the texel centres would sample the
/// kernel too sparsely, or miss it. Continuous in `j`; total for singular `j` (the null
/// direction gets `floor`).
///
/// The minor singular value is `|det J| / σ_major` from `J`'s own entries: the Gram matrix's
/// determinant `det(JᵀJ)` would square the cancellation of thin maps (a singular value of
/// 1e-4 next to one of 1e4 is lost there, kept here to about 1e-16 relative of `|ad − bc|`).
pub(crate) fn widen(j: &Mat2, floor: f64) -> (Mat2, Mat2, bool) {
    let [[a, b], [c, d]] = *j;
    // JᵀJ: its eigenvectors are V, its eigenvalues Σ² (the major one has no cancellation).
    let gram = Ellipse { m00: a * a + c * c, m01: a * b + c * d, m11: b * b + d * d };
    let mut axes = gram.axes();
    let det = a * d - b * c;
    axes.minor = if axes.major > 0.0 { (det.abs() / axes.major).min(axes.major) } else { 0.0 };
    if axes.minor >= floor {
        return (*j, inverse(j), false);
    }
    let v1 = DVec2::new(axes.dir.0, axes.dir.1);
    let v2 = v1.perp();
    let jv1 = mul(j, v1);
    let len = jv1.length();
    let u1 = if len > 0.0 && len.is_finite() { jv1 / len } else { DVec2::X };
    // det U = sign(det J) (det V = 1 by construction).
    let u2 = if det < 0.0 { -u1.perp() } else { u1.perp() };
    let (s1, s2) = (axes.major.max(floor), axes.minor.max(floor));
    let outer = |x: DVec2, y: DVec2, s: f64| [[s * x.x * y.x, s * x.x * y.y], [s * x.y * y.x, s * x.y * y.y]];
    let add =
        |p: Mat2, q: Mat2| [[p[0][0] + q[0][0], p[0][1] + q[0][1]], [p[1][0] + q[1][0], p[1][1] + q[1][1]]];
    let widened = add(outer(u1, v1, s1), outer(u2, v2, s2));
    let inverse = add(outer(v1, u1, 1.0 / s1), outer(v2, u2, 1.0 / s2));
    (widened, inverse, true)
}

/// The pixel's screen square of half-side `half` pixels around its centre, its corners
/// `(−,−), (+,−), (+,+), (−,+)` mapped exactly ([`Mapping::texture_point`]); `None` when a
/// corner has no (finite) pre-image.
///
/// With `half = ½` the corners are the pixel's own, `(x, y), (x+1, y), (x+1, y+1), (x, y+1)`,
/// exactly (so neighbouring pixels share their corners bit for bit).
#[inline]
pub(crate) fn mapped_square<M: Mapping + ?Sized>(pixel: &Pixel<'_, M>, half: f64) -> Option<[DVec2; 4]> {
    let (cx, cy) = (f64::from(pixel.x) + 0.5, f64::from(pixel.y) + 0.5);
    let corner = |dx: f64, dy: f64| pixel.mapping.texture_point(cx + dx, cy + dy).filter(|p| p.is_finite());
    Some([corner(-half, -half)?, corner(half, -half)?, corner(half, half)?, corner(-half, half)?])
}

/// [`mapped_square`] through the footprint's tangent map: `c + J·(±half, ±half)`.
#[inline]
pub(crate) fn tangent_square(fp: &Footprint, half: f64) -> [DVec2; 4] {
    let c = DVec2::new(f64::from(fp.u), f64::from(fp.v));
    let j = jacobian(fp);
    parallelogram(c, &j, half)
}

/// `c + m·(±half, ±half)` in the corner order of [`mapped_square`].
#[inline]
pub(crate) fn parallelogram(c: DVec2, m: &Mat2, half: f64) -> [DVec2; 4] {
    [(-half, -half), (half, -half), (half, half), (-half, half)].map(|(x, y)| c + mul(m, DVec2::new(x, y)))
}

/// True when the quad is strictly convex (either orientation).
#[inline]
pub(crate) fn is_convex(q: &[DVec2; 4]) -> bool {
    let cross = |k: usize| {
        let (a, b, c) = (q[k], q[(k + 1) % 4], q[(k + 2) % 4]);
        (b - a).perp_dot(c - b)
    };
    let c = [cross(0), cross(1), cross(2), cross(3)];
    c.iter().all(|&x| x > 0.0) || c.iter().all(|&x| x < 0.0)
}

/// An upper bound on the texel centres inside `quad` (level texels): those of its bounding
/// box, `(Lx + pad)(Ly + pad)`. `pad = 1` bounds centres, `pad = 2` bounds the texels an
/// area-weighted scan touches. Infinite when a coordinate is not finite or beyond the range
/// indices can be scanned in.
#[inline]
pub(crate) fn quad_count(quad: &[DVec2; 4], pad: f64) -> f64 {
    let (lo, hi) = bounds(quad);
    if !(lo.abs().max_element() <= COORDINATE_LIMIT && hi.abs().max_element() <= COORDINATE_LIMIT) {
        return f64::INFINITY;
    }
    (hi.x - lo.x + pad) * (hi.y - lo.y + pad)
}

/// The bounding box `(min, max)` of the quad's corners.
#[inline]
pub(crate) fn bounds(quad: &[DVec2; 4]) -> (DVec2, DVec2) {
    let lo = quad[0].min(quad[1]).min(quad[2]).min(quad[3]);
    let hi = quad[0].max(quad[1]).max(quad[2]).max(quad[3]);
    (lo, hi)
}

/// Call `span(j, i0, i1)` for every run of texel centres `(i + ½, j + ½)`, `i0 ≤ i ≤ i1`, inside
/// the quadrilateral `quad` (level texels; straight edges between its corners; even-odd rule,
/// so a non-convex or self-crossing quad is handled too).
///
/// Half-open, so that quads sharing an edge (neighbouring pixels, whose corners are mapped bit
/// for bit the same) count every centre exactly once: an edge crosses the row `y` when
/// `y_low ≤ y < y_high`, a run takes the centres with `x_left ≤ x < x_right`, and each edge's
/// crossing is computed from its endpoints in one fixed order. The caller bounds the work with
/// [`quad_count`] first.
pub(crate) fn scan_quad(quad: &[DVec2; 4], mut span: impl FnMut(i32, i32, i32)) {
    let (lo, hi) = bounds(quad);
    // Centres y = j + ½ with lo.y ≤ y < hi.y.
    let j0 = ceil(lo.y - 0.5);
    let j1 = ceil(hi.y - 0.5) - 1;
    // Each edge with its lower endpoint first (ties by x), so the crossing is the same number for
    // both quads sharing the edge.
    let edges = [0, 1, 2, 3].map(|k| {
        let (a, b) = (quad[k], quad[(k + 1) % 4]);
        if (a.y, a.x) <= (b.y, b.x) {
            (a, b)
        } else {
            (b, a)
        }
    });
    for j in j0..=j1 {
        let y = f64::from(j) + 0.5;
        let mut xs = [0.0f64; 4];
        let mut n = 0;
        for &(a, b) in &edges {
            if a.y <= y && y < b.y {
                xs[n] = a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y);
                n += 1;
            }
        }
        // Insertion sort of at most four crossings.
        for k in 1..n {
            let mut m = k;
            while m > 0 && xs[m - 1] > xs[m] {
                xs.swap(m - 1, m);
                m -= 1;
            }
        }
        for pair in xs[..n].chunks_exact(2) {
            let i0 = ceil(pair[0] - 0.5);
            let i1 = ceil(pair[1] - 0.5) - 1;
            if i1 >= i0 {
                span(j, i0, i1);
            }
        }
    }
}

/// `⌈x⌉` for `|x| < 2^31` (the scan's coordinates are within 2^30), without the libm call
/// `f64::ceil` is on baseline x86-64: truncation, then one up if that was below `x`.
#[inline(always)]
fn ceil(x: f64) -> i32 {
    let t = x as i32;
    if f64::from(t) < x {
        t + 1
    } else {
        t
    }
}

/// The pyramid a direct filter falls back on, with its texel budget.
///
/// A lookup estimates what it would touch on level 0; when that is over the budget it runs the
/// same method on the finest level where it fits ([`Levels::choose_level`]): each level's
/// texels are box-prefiltered averages (Williams), so the result blurs a little more than the
/// level-0 method would but its cost stays below the budget.
#[derive(Clone, Debug)]
pub(crate) struct Levels {
    pyramid: Arc<Pyramid>,
    budget: u32,
    /// Level-0 periods of repeating (`W`) and mirrored (`2W`) axes; 0 on the others.
    period: DVec2,
    /// `(W_l/W, H_l/H)` in f64 (exact ratios).
    scales: Vec<DVec2>,
}

impl Levels {
    /// The levels of `pyramid` with budget `max_texels` (`None`: [`HARD_MAX_TEXELS`]).
    pub fn new(pyramid: Arc<Pyramid>, max_texels: Option<u32>) -> Self {
        let base = pyramid.level(0);
        let (w, h) = (f64::from(base.width()), f64::from(base.height()));
        let wrap = pyramid.wrap();
        let period = DVec2::new(wrap_period(wrap.s, base.width()), wrap_period(wrap.t, base.height()));
        let scales = pyramid
            .levels()
            .iter()
            .map(|t| DVec2::new(f64::from(t.width()) / w, f64::from(t.height()) / h))
            .collect();
        let budget = max_texels.unwrap_or(HARD_MAX_TEXELS).clamp(MIN_MAX_TEXELS, HARD_MAX_TEXELS);
        Self { pyramid, budget, period, scales }
    }

    /// The pyramid.
    pub fn pyramid(&self) -> &Arc<Pyramid> {
        &self.pyramid
    }

    /// Level `l`.
    #[inline(always)]
    pub fn level(&self, l: usize) -> &Texture {
        self.pyramid.level(l)
    }

    /// `(W_l/W, H_l/H)`: level-0 texel coordinates times this are level `l`'s.
    #[inline(always)]
    pub fn scale(&self, l: usize) -> DVec2 {
        self.scales[l]
    }

    /// The effective budget (texels per lookup).
    #[inline(always)]
    pub fn budget(&self) -> f64 {
        f64::from(self.budget)
    }

    /// A whole number of periods of the repeating and mirrored axes near `c` (0 on the other
    /// axes): subtracting it from every coordinate of a lookup changes no texel read and keeps
    /// coordinates small (f32 inner loops, i32 indices) on a tiled plane far from the origin.
    #[inline]
    pub fn period_shift(&self, c: DVec2) -> DVec2 {
        let f = |c: f64, p: f64| if p > 0.0 && c.is_finite() { (c / p).floor() * p } else { 0.0 };
        DVec2::new(f(c.x, self.period.x), f(c.y, self.period.y))
    }

    /// The finest level at which the lookup's own count `count(l)` of what it would touch is
    /// within the budget, starting from [`budget_level`]'s estimate from `count(0)`; `None`
    /// when not even the coarsest level fits (or the count is not a number).
    #[inline]
    pub fn choose_level(&self, count: impl Fn(usize) -> f64) -> Option<usize> {
        let budget = self.budget();
        let c0 = count(0);
        if c0 <= budget {
            return Some(0);
        }
        let top = self.scales.len() - 1;
        let mut l = budget_level(c0, Some(self.budget), top).max(1).min(top);
        loop {
            if count(l) <= budget {
                return Some(l);
            }
            if l >= top {
                return None;
            }
            l += 1;
        }
    }

    /// Bilinear interpolation on level `l` at level-0 coordinates `uv` (4 reads, 3
    /// multiplies); a NaN coordinate reads as 0, and infinite ones (and any beyond 2^30
    /// level texels) are clamped to ±2^30.
    #[inline]
    pub fn bilinear<P: Probe>(&self, l: usize, uv: DVec2, probe: &mut P) -> Rgba {
        let p = uv * self.scales[l];
        let finite =
            |x: f64| if x.is_nan() { 0.0 } else { x.clamp(-COORDINATE_LIMIT, COORDINATE_LIMIT) as f32 };
        Bilinear::new(self.pyramid.level(l)).at(finite(p.x), finite(p.y), probe)
    }

    /// The answer when not even the coarsest level fits the budget (or the footprint is not
    /// finite): bilinear on the coarsest level, at `uv` (4 reads). On a tiled plane, the only
    /// place such footprints occur, that level is the texture's mean.
    #[inline(never)]
    pub fn coarsest<P: Probe>(&self, uv: DVec2, probe: &mut P) -> Rgba {
        self.bilinear(self.scales.len() - 1, uv, probe)
    }
}

/// The most texels of a run summed in f32 before the sum moves to f64 ([`Accumulator::add_run`]).
///
/// A sequential f32 sum of `n` positive terms errs by up to about `(n − 1)·2^-24` relative (a
/// constant's `n` copies by up to `(n + 1)/2·2^-24`): with 64, 3.8e-6 (a constant's 1.9e-6;
/// about `√64·2^-24 ≈ 5e-7` typically), while a 65 536-texel row of 0.1 in f32 errs by 6e-4
/// and one past 2^24 texels stops growing. One f64 add per 64 texels costs nothing measurable
/// on figure 5 (1024 would not keep a constant of 0.1 within 1e-5).
pub(crate) const RUN_PIECE: i32 = 64;

/// Accumulates a weighted sum of texels: per piece of at most [`RUN_PIECE`] texels of a row
/// in f32 (short sums, the fast inner loop), across pieces and rows in f64.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Accumulator {
    sum: glam::DVec4,
    weight: f64,
    abs_weight: f64,
    count: u32,
}

impl Accumulator {
    /// Add one row's weighted sum `sum`, its weight, its absolute weight and texel count.
    #[inline(always)]
    pub fn add_row(&mut self, sum: Vec4, weight: f32, abs_weight: f32, count: u32) {
        self.sum += sum.as_dvec4();
        self.weight += f64::from(weight);
        self.abs_weight += f64::from(abs_weight);
        self.count = self.count.saturating_add(count);
    }

    /// Add the run of texels `i0..=i1` of one row (`i0 ≤ i1`) in consecutive pieces of at
    /// most [`RUN_PIECE`] texels: `piece(a, b)` reads texels `a..=b` (one
    /// [`Texture::fetch_row`]) and returns their weighted sum, weight and absolute weight in
    /// f32, which go to the f64 totals with the piece's `b − a + 1` texels. The pieces'
    /// texels are the run's, in order, so what is read and counted is unchanged; `piece` may
    /// restart its per-texel state (such as incremental offsets) exactly at `a`.
    #[inline(always)]
    pub fn add_run(&mut self, i0: i32, i1: i32, mut piece: impl FnMut(i32, i32) -> (Vec4, f32, f32)) {
        let mut a = i0;
        while a <= i1 {
            let b =
                if i64::from(i1) - i64::from(a) >= i64::from(RUN_PIECE) { a + (RUN_PIECE - 1) } else { i1 };
            let (sum, weight, abs_weight) = piece(a, b);
            self.add_row(sum, weight, abs_weight, (b - a + 1) as u32);
            if b == i1 {
                break;
            }
            a = b + 1;
        }
    }

    /// Texels added.
    #[inline(always)]
    pub fn count(&self) -> u32 {
        self.count
    }

    /// The normalized sum, or `None` when the weights sum to (almost) nothing: no weight, or
    /// less than 1e-3 of the absolute weights (kernels with negative lobes).
    #[inline]
    pub fn mean(&self) -> Option<Rgba> {
        if !(self.weight > 1e-3 * self.abs_weight && self.weight > 0.0) {
            return None;
        }
        let m = (self.sum / self.weight).as_vec4();
        m.is_finite().then_some(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    /// The centres inside a quad, by brute force over its bounding box with the same half-open
    /// rule (a centre is in when the row's crossings put it in a run).
    fn scanned(quad: &[DVec2; 4]) -> Vec<(i32, i32)> {
        let mut out = Vec::new();
        scan_quad(quad, |j, i0, i1| out.extend((i0..=i1).map(|i| (i, j))));
        out
    }

    #[test]
    fn scan_finds_the_centres_of_an_axis_aligned_square() {
        // [1, 5) × [2, 4): centres 1.5..4.5 × 2.5..3.5.
        let q = [v(1.0, 2.0), v(5.0, 2.0), v(5.0, 4.0), v(1.0, 4.0)];
        let got = scanned(&q);
        let want: Vec<(i32, i32)> = (2..4).flat_map(|j| (1..5).map(move |i| (i, j))).collect();
        assert_eq!(got, want);
        // A centre exactly on the left and bottom edges is in, on the right and top edges out.
        let q = [v(0.5, 0.5), v(2.5, 0.5), v(2.5, 2.5), v(0.5, 2.5)];
        assert_eq!(scanned(&q), vec![(0, 0), (1, 0), (0, 1), (1, 1)]);
        // Either orientation.
        let mut r = q;
        r.reverse();
        assert_eq!(scanned(&r), scanned(&q));
    }

    #[test]
    fn neighbouring_quads_partition_the_centres() {
        // A 5×5 grid of quads with shared, irregular corners: every centre inside the outer
        // hull is counted exactly once.
        let corner = |a: i32, b: i32| {
            let (x, y) = (f64::from(a), f64::from(b));
            v(3.7 * x + 0.9 * y + 0.31 * (x * y).sin(), -0.8 * x + 2.9 * y + 0.27 * (x + 2.0 * y).cos())
        };
        let mut counts = std::collections::HashMap::new();
        for b in 0..5 {
            for a in 0..5 {
                let q = [corner(a, b), corner(a + 1, b), corner(a + 1, b + 1), corner(a, b + 1)];
                for c in scanned(&q) {
                    *counts.entry(c).or_insert(0) += 1;
                }
            }
        }
        assert!(counts.values().all(|&n| n == 1), "some centre counted twice");
        // Area 5·5·|det| = 25·(3.7·2.9 + 0.9·0.8) ≈ 286 texels, give or take the wavy edges.
        assert!((200..380).contains(&counts.len()), "{}", counts.len());
    }

    #[test]
    fn fast_ceil_is_ceil() {
        for k in -20_000..20_000 {
            let x = f64::from(k) * 0.173;
            assert_eq!(f64::from(ceil(x)), x.ceil(), "{x}");
        }
        for x in [-0.0, 0.5, -0.5, 1e9 + 0.5, -1e9 - 0.5, 1073741824.0] {
            assert_eq!(f64::from(ceil(x)), x.ceil(), "{x}");
        }
    }

    #[test]
    fn widen_floors_singular_values_and_keeps_the_rest() {
        let j = [[3.0, 1.0], [-0.5, 2.0]];
        let (w, inv, widened) = widen(&j, 1.0);
        assert!(!widened && w == j);
        let id = [
            [inv[0][0] * j[0][0] + inv[0][1] * j[1][0], 0.0],
            [0.0, inv[1][0] * j[0][1] + inv[1][1] * j[1][1]],
        ];
        assert!((id[0][0] - 1.0).abs() < 1e-12 && (id[1][1] - 1.0).abs() < 1e-12);
        // diag(4, 0.25) rotated: the small axis becomes 1, the large one stays.
        let (s, c) = 0.3f64.sin_cos();
        let j = [[4.0 * c, -0.25 * s], [4.0 * s, 0.25 * c]];
        let (w, inv, widened) = widen(&j, 1.0);
        assert!(widened);
        let want = [[4.0 * c, -s], [4.0 * s, c]];
        for r in 0..2 {
            for k in 0..2 {
                assert!((w[r][k] - want[r][k]).abs() < 1e-12, "{w:?}");
            }
        }
        let p = mul(&inv, mul(&w, v(0.7, -1.3)));
        assert!((p - v(0.7, -1.3)).length() < 1e-12);
        // Singular and zero maps become invertible, orientation kept.
        for j in [[[0.0, 0.0], [0.0, 0.0]], [[2.0, 4.0], [1.0, 2.0]], [[-0.1, 0.0], [0.0, 0.2]]] {
            let (w, inv, widened) = widen(&j, 1.0);
            assert!(widened);
            let det = w[0][0] * w[1][1] - w[0][1] * w[1][0];
            assert!(det.abs() >= 1.0 - 1e-12 && inv.iter().flatten().all(|x| x.is_finite()), "{w:?}");
            let det_j = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            assert!(det_j * det >= 0.0);
        }
    }

    #[test]
    fn widen_takes_the_minor_singular_value_from_the_determinant_of_j() {
        // Nearly singular maps whose Gram matrix JᵀJ (entries ~1e8) cancels: det(JᵀJ) computes
        // as 0 for the first (true minor 5e-5) and 1.6e-4 for the second (true 1.2e-4), while
        // |ad − bc| / σ_major has one rounding of the (exact) products' difference.
        let j = [[1e4, 1e4], [1e4, 1e4 + 1e-4]];
        let det = |m: &Mat2| m[0][0] * m[1][1] - m[0][1] * m[1][0];
        // σ_minor ≈ 5e-5 is above a floor of 2.5e-5: unchanged.
        let (w, _, widened) = widen(&j, 2.5e-5);
        assert!(!widened && w == j);
        // Below a floor of 1e-4: widened to it, so |det| = σ_major · 1e-4 ≈ 2e4 · 1e-4.
        let (w, _, widened) = widen(&j, 1e-4);
        let major = 2e4 + 5e-5;
        assert!(widened && (det(&w) / (major * 1e-4) - 1.0).abs() < 1e-6, "{}", det(&w));
        let j = [[1e4, 2e4], [0.5e4, 1e4 + 3e-4]];
        let (w, _, widened) = widen(&j, 1.4e-4);
        assert!(widened, "σ_minor ≈ 1.2e-4 is below the floor");
        let major = (j[0][0] * j[0][0] + j[0][1] * j[0][1] + j[1][0] * j[1][0] + j[1][1] * j[1][1]).sqrt();
        assert!((det(&w) / (major * 1.4e-4) - 1.0).abs() < 1e-6, "{}", det(&w));
    }

    #[test]
    fn runs_are_summed_in_pieces_that_cover_them_once() {
        let mut acc = Accumulator::default();
        let mut pieces = Vec::new();
        acc.add_run(-5, 200, |a, b| {
            pieces.push((a, b));
            let n = (b - a + 1) as f32;
            (Vec4::splat(n), n, n)
        });
        assert_eq!(pieces, vec![(-5, 58), (59, 122), (123, 186), (187, 200)]);
        assert_eq!(acc.count(), 206);
        assert_eq!(acc.mean(), Some(Vec4::ONE));
        // One texel; and a run reaching i32::MAX ends.
        let mut n = 0;
        acc.add_run(7, 7, |a, b| {
            n += 1;
            assert_eq!((a, b), (7, 7));
            (Vec4::ZERO, 0.0, 0.0)
        });
        assert_eq!(n, 1);
        let mut last = 0;
        acc.add_run(i32::MAX - 100, i32::MAX, |_, b| {
            last = b;
            (Vec4::ZERO, 0.0, 0.0)
        });
        assert_eq!(last, i32::MAX);
    }

    #[test]
    fn budgets_below_sixteen_texels_are_refused() {
        for n in [0, 1, 8, 15] {
            let err = check_max_texels(Some(n)).unwrap_err().to_string();
            assert!(err.starts_with("max_texels:") && err.contains("at least 16"), "{err}");
        }
        assert!(check_max_texels(Some(16)).is_ok() && check_max_texels(None).is_ok());
    }

    #[test]
    fn budget_chooses_the_finest_level_that_fits() {
        let image = crate::texture::Image::new(64, 32, Vec4::ONE).unwrap();
        let tex = Texture::new(image, crate::texture::WrapMode::uniform(Wrap::Repeat));
        let pyramid = Pyramid::build(&tex, &Default::default(), crate::prefilter::no_progress()).unwrap();
        let levels = Levels::new(Arc::new(pyramid), Some(100));
        // Quartering per level: 1000 texels fit at level 2 (62.5), not at 1 (250).
        assert_eq!(levels.choose_level(|l| 1000.0 / 4f64.powi(l as i32)), Some(2));
        assert_eq!(levels.choose_level(|_| 100.0), Some(0));
        assert_eq!(levels.choose_level(|_| f64::INFINITY), None);
        assert_eq!(levels.choose_level(|_| f64::NAN), None);
        assert_eq!(levels.scale(1), v(0.5, 0.5));
        assert_eq!(levels.period_shift(v(130.0, -1.0)), v(128.0, -32.0));
    }
}
