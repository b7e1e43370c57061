//! Catmull's unweighted average over the pixel's quadrilateral pre-image (Catmull 1974; survey,
//! "Direct Convolution"; ALGORITHMS.md §7).
//!
//! The shared machinery of the four direct methods (budget, level switch, quad scan
//! conversion) lives in `direct.rs`.

use std::sync::Arc;

use glam::{DVec2, Vec4};

use super::direct::{bounds, Accumulator, Levels};
use super::direct::{check_max_texels, is_convex, mapped_square, quad_count, scan_quad, tangent_square};
use crate::error::Result;
use crate::filter::{Filter, Pixel, DEFAULT_MAX_TEXELS};
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{Progress, Pyramid, PyramidOptions};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// Options of [`Catmull`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CatmullOptions {
    /// Weight every texel by the exact area of it that the quad covers (polygon clipping: a
    /// box filter over the quad, exact also when magnifying) instead of Catmull's test of texel
    /// centres. `false` (the survey's method) by default.
    pub coverage: bool,
    /// The most texels one lookup touches (its quad's bounding box at level 0) before it
    /// moves to the finest pyramid level where it fits; [`DEFAULT_MAX_TEXELS`] by default,
    /// at least 16 (smaller budgets would send every lookup to the coarsest level). `None`: no
    /// budget, up to a hard limit of 2^30 texels.
    pub max_texels: Option<u32>,
}

impl Default for CatmullOptions {
    fn default() -> Self {
        Self { coverage: false, max_texels: Some(DEFAULT_MAX_TEXELS) }
    }
}

/// Catmull's filter: the unweighted (box) average of the texels whose centres lie inside the
/// pixel's quadrilateral pre-image (Catmull 1974, as the survey reads him: "a quadrilateral with
/// a box cross section").
///
/// Per lookup:
/// 1. the pixel's four corners `(x, y), (x+1, y), (x+1, y+1), (x, y+1)` are mapped exactly
///    ([`Mapping::texture_point`]); when one has no pre-image (past the horizon, outside a
///    patch or triangle) the footprint's tangent parallelogram stands in;
/// 2. the quad, with straight edges between the mapped corners, is scan-converted in texel
///    space: per texel row the runs of centres inside it (even-odd rule, half-open edges, so
///    neighbouring pixels share no texel). Straight edges are exact for homographies, affine
///    maps and triangles, an approximation (to second order in the pixel size) for bilinear
///    patches;
/// 3. the texels of those runs are summed and divided by their number.
///
/// Row sums are f32 over pieces of at most 64 texels and f64 beyond (`Accumulator`), so long
/// rows (slivers, no budget) keep the mean to about 1e-6 relative.
///
/// Catmull's method is for minification: a quad that contains no texel centre (magnification,
/// or a thin sliver) falls back to bilinear interpolation at the footprint centre. Near 1:1 it
/// behaves like point sampling (each pixel averages the one or two centres it happens to
/// contain). With [`CatmullOptions::coverage`] each texel is weighted instead by the area of it
/// inside the quad: the exact box filter over the pre-image, which needs no fallback (a quad
/// inside one texel returns that texel); a non-convex quad is replaced by the tangent
/// parallelogram there.
///
/// Conventions: level-0 texel coordinates with centres at `+0.5`, every wrap mode through
/// [`Texture::fetch_row`]. Cost: one read per texel centre inside the quad (about `|det J|`
/// reads) and 1 multiply; with coverage, the texels the quad touches and one multiply each
/// (plus one polygon clip per texel). The cost is bounded by [`CatmullOptions::max_texels`]:
/// when the quad's bounding box holds more texels, the method runs on the finest pyramid level
/// where it does not (box-prefiltered texels, slightly more blur); a footprint too large even
/// for the coarsest level (or not finite) gets a bilinear lookup on the coarsest level.
#[derive(Clone, Debug)]
pub struct Catmull {
    levels: Levels,
    options: CatmullOptions,
}

impl Catmull {
    /// Build the pyramid of `texture` and the filter over it.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] naming `max_texels` for a budget below 16 texels;
    /// whatever [`Pyramid::build`] reports.
    pub fn with_progress(texture: &Texture, options: &CatmullOptions, progress: Progress) -> Result<Self> {
        check_max_texels(options.max_texels)?;
        let pyramid = Pyramid::build(texture, &PyramidOptions::default(), progress)?;
        Self::from_pyramid(Arc::new(pyramid), options)
    }

    /// The filter over an existing (possibly shared) pyramid.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] naming `max_texels` for a budget below 16 texels.
    pub fn from_pyramid(pyramid: Arc<Pyramid>, options: &CatmullOptions) -> Result<Self> {
        check_max_texels(options.max_texels)?;
        Ok(Self { levels: Levels::new(pyramid, options.max_texels), options: *options })
    }

    /// The options.
    pub fn options(&self) -> &CatmullOptions {
        &self.options
    }

    /// The pyramid read.
    pub fn pyramid(&self) -> &Arc<Pyramid> {
        self.levels.pyramid()
    }

    /// Bytes of the data read: the whole pyramid (level 0 included).
    pub fn structure_bytes(&self) -> usize {
        self.levels.pyramid().memory_bytes()
    }

    /// The mean of the texels whose centres are inside `quad` (level `l` texels), or `None`
    /// when there are none.
    #[inline]
    fn centre_mean<P: Probe>(&self, l: usize, quad: &[DVec2; 4], probe: &mut P) -> Option<Rgba> {
        let level = self.levels.level(l);
        let mut acc = Accumulator::default();
        scan_quad(quad, |j, i0, i1| {
            acc.add_run(i0, i1, |a, b| {
                let mut sum = Vec4::ZERO;
                level.fetch_row(a, b, j, probe, |t| sum += t);
                // At most RUN_PIECE texels: the count is exact in f32.
                let n = (b - a + 1) as f32;
                (sum, n, n)
            });
        });
        if acc.count() == 0 {
            return None;
        }
        probe.multiplies(1);
        acc.mean()
    }

    /// The area-weighted mean over `quad` (level `l` texels, convex), or `None` when it has no
    /// area.
    fn coverage_mean<P: Probe>(&self, l: usize, quad: &[DVec2; 4], probe: &mut P) -> Option<Rgba> {
        let level = self.levels.level(l);
        // Work relative to a texel corner near the quad, so areas do not cancel far out.
        let (lo, hi) = bounds(quad);
        let origin = lo.floor();
        let rel = Polygon::from_quad(&quad.map(|p| p - origin));
        let sign = if rel.area() < 0.0 { -1.0 } else { 1.0 };
        let rows = (hi.y - origin.y).ceil() as i32;
        let (ox, oy) = (origin.x as i32, origin.y as i32);
        let mut acc = Accumulator::default();
        for j in 0..rows {
            let strip = rel.clip(1, f64::from(j), false).clip(1, f64::from(j + 1), true);
            if strip.len < 3 {
                continue;
            }
            let (x0, x1) = strip.x_range();
            let (i0, i1) = (x0.floor() as i32, (x1.ceil() as i32 - 1).max(x0.floor() as i32));
            let total = sign * strip.area();
            // The area left of each texel's right edge, carried across the run's pieces.
            let (mut i, mut left) = (i0, 0.0);
            acc.add_run(i0, i1, |a, b| {
                let (mut sum, mut weight) = (Vec4::ZERO, 0.0f32);
                level.fetch_row(a + ox, b + ox, j + oy, probe, |t| {
                    let area =
                        if i == i1 { total } else { sign * strip.clip(0, f64::from(i + 1), true).area() };
                    let w = (area - left).max(0.0) as f32;
                    left = area;
                    i += 1;
                    sum += t * w;
                    weight += w;
                });
                (sum, weight, weight)
            });
            probe.multiplies((i1 - i0 + 1) as u32);
        }
        acc.mean()
    }
}

impl Filter for Catmull {
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        fp: &Footprint,
        pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        let levels = &self.levels;
        let c = DVec2::new(f64::from(fp.u), f64::from(fp.v));
        if !fp.is_finite() {
            return levels.coarsest(c, probe);
        }
        // The pre-image quad, moved by whole periods of repeating axes near the origin.
        let mut quad = mapped_square(pixel, 0.5).unwrap_or_else(|| tangent_square(fp, 0.5));
        if self.options.coverage && !is_convex(&quad) {
            quad = tangent_square(fp, 0.5);
        }
        let shift = levels.period_shift(c);
        let quad = quad.map(|p| p - shift);
        let pad = if self.options.coverage { 2.0 } else { 1.0 };
        let at_level = |l: usize| quad.map(|p| p * levels.scale(l));
        let Some(l) = levels.choose_level(|l| quad_count(&at_level(l), pad)) else {
            return levels.coarsest(c - shift, probe);
        };
        let q = at_level(l);
        let mean = if self.options.coverage {
            self.coverage_mean(l, &q, probe)
        } else {
            self.centre_mean(l, &q, probe)
        };
        // No centre inside (magnification) or no area: bilinear at the centre.
        mean.unwrap_or_else(|| levels.bilinear(l, c - shift, probe))
    }
}

/// Most vertices a clipped polygon can have here: a quad (4) cut by a horizontal strip (at
/// most +4) and then by a vertical line (at most +4), with room to spare.
const POLYGON_CAPACITY: usize = 16;

/// A small polygon on the stack for Sutherland–Hodgman clipping against axis-aligned lines.
#[derive(Clone, Copy, Debug)]
struct Polygon {
    vertices: [DVec2; POLYGON_CAPACITY],
    len: usize,
}

impl Polygon {
    fn from_quad(q: &[DVec2; 4]) -> Self {
        let mut p = Self { vertices: [DVec2::ZERO; POLYGON_CAPACITY], len: 4 };
        p.vertices[..4].copy_from_slice(q);
        p
    }

    #[inline(always)]
    fn push(&mut self, v: DVec2) {
        // Never full for the inputs above; dropping a vertex would only lose area.
        if self.len < POLYGON_CAPACITY {
            self.vertices[self.len] = v;
            self.len += 1;
        }
    }

    /// The part with coordinate `axis` at most (`below`) or at least `value`.
    #[inline]
    fn clip(&self, axis: usize, value: f64, below: bool) -> Self {
        let mut out = Self { vertices: [DVec2::ZERO; POLYGON_CAPACITY], len: 0 };
        let inside = |p: DVec2| if below { p[axis] <= value } else { p[axis] >= value };
        for k in 0..self.len {
            let (a, b) = (self.vertices[k], self.vertices[(k + 1) % self.len]);
            let (ia, ib) = (inside(a), inside(b));
            if ia {
                out.push(a);
            }
            if ia != ib {
                let t = (value - a[axis]) / (b[axis] - a[axis]);
                let mut p = a + (b - a) * t;
                p[axis] = value;
                out.push(p);
            }
        }
        out
    }

    /// Signed area (shoelace), positive when counter-clockwise in (u, v).
    #[inline]
    fn area(&self) -> f64 {
        let mut twice = 0.0;
        for k in 0..self.len {
            let (a, b) = (self.vertices[k], self.vertices[(k + 1) % self.len]);
            twice += a.perp_dot(b);
        }
        0.5 * twice
    }

    fn x_range(&self) -> (f64, f64) {
        let xs = self.vertices[..self.len].iter().map(|p| p.x);
        (xs.clone().fold(f64::INFINITY, f64::min), xs.fold(f64::NEG_INFINITY, f64::max))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipped_areas_add_up() {
        let q = [DVec2::new(0.3, 0.2), DVec2::new(3.9, 0.7), DVec2::new(3.1, 2.8), DVec2::new(0.1, 2.2)];
        let p = Polygon::from_quad(&q);
        let total = p.area();
        let mut sum = 0.0;
        for j in 0..3 {
            let strip = p.clip(1, f64::from(j), false).clip(1, f64::from(j + 1), true);
            let mut left = 0.0;
            for i in 0..4 {
                let a = strip.clip(0, f64::from(i + 1), true).area();
                sum += a - left;
                left = a;
            }
        }
        assert!((sum - total).abs() < 1e-12, "{sum} vs {total}");
        // The quad's area by the cross product of its diagonals.
        let d = (q[2] - q[0]).perp_dot(q[3] - q[1]);
        assert!((total - 0.5 * d).abs() < 1e-12);
    }
}
