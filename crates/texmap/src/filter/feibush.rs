//! Feibush, Levoy & Cook's filter: texels mapped back to screen and weighted by a screen-space
//! kernel table (Feibush, Levoy & Cook 1980; survey, "Direct Convolution"; ALGORITHMS.md §7).

use std::sync::Arc;

use glam::{DVec2, Vec4};

use super::direct::{check_max_texels, inverse, is_convex, jacobian, mapped_square, mul, parallelogram};
use super::direct::{quad_count, scale_rows, scan_quad, widen, Accumulator, Levels, Mat2};
use crate::error::Result;
use crate::filter::{Filter, Pixel, DEFAULT_MAX_TEXELS};
use crate::kernel::{Kernel, KernelTable, TableIndex};
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{Progress, Pyramid, PyramidOptions};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// Above this distance (pixels) between the pixel centre and where the local projective
/// inverse puts it, the mapping is taken as not projective and every texel's screen position
/// is refined by quasi-Newton steps on the exact mapping.
const PROJECTIVE_TOLERANCE_PIXELS: f64 = 1e-4;

/// Quasi-Newton steps per texel for mappings that are not projective (bilinear patches).
const REFINE_STEPS: usize = 2;

/// Options of [`Feibush`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeibushOptions {
    /// The screen-space filter, radial, evaluated at the distance in pixels from the pixel
    /// centre (its radius is [`Kernel::radius`] pixels): the Gaussian with `α = 2` and radius 1
    /// (2 pixels wide, as EWA's) by default. Feibush et al. offer box (here a cylinder of
    /// radius ½), cone ([`Kernel::Triangle`], radius 1) and Gaussian; any kernel works.
    pub kernel: Kernel,
    /// The most texels one lookup touches (the bounding box of its quad at level 0) before it
    /// moves to the finest pyramid level where it fits; [`DEFAULT_MAX_TEXELS`] by default,
    /// at least 16 (smaller budgets would send every lookup to the coarsest level). `None`: no
    /// budget, up to a hard limit of 2^30 texels.
    pub max_texels: Option<u32>,
}

impl Default for FeibushOptions {
    fn default() -> Self {
        Self { kernel: Kernel::default(), max_texels: Some(DEFAULT_MAX_TEXELS) }
    }
}

/// Feibush, Levoy & Cook's filter: every texel near the pixel's pre-image mapped back to screen
/// space and weighted by a table of a radial screen-space kernel.
///
/// Per lookup (the paper's four steps, as in the survey):
/// 1. the kernel ([`FeibushOptions::kernel`], radius `R` pixels) is centred on the pixel; its
///    bounding square has half-side `R`;
/// 2. the square's corners are mapped exactly ([`Mapping::texture_point`]) to a straight-sided
///    quad in texture space;
/// 3. the texel centres inside that quad are mapped back to screen space exactly: through the
///    projective map that takes the square's corners to the quad's, which is the mapping's own
///    inverse for homographies, affine maps and triangles (the map itself to about 1e-12
///    pixels; evaluated per texel in f32 steps from an f64 start every 64 texels, each
///    texel's screen position to about 1e-5 pixels, which moves its weight by no more than the
///    table's own 2e-5).
///    When that local inverse misses the pixel centre's true pre-image by more than 1e-4 pixels
///    the mapping is not projective (bilinear patches): each texel's screen position is then
///    refined by two quasi-Newton steps on the exact mapping (`s ← s + J⁻¹(t − T(s))`, `J` the
///    footprint's Jacobian at the pixel centre, held fixed). That converges linearly, not
///    quadratically: each step shrinks the error by a factor of about `‖J⁻¹(J(s) − J)‖`,
///    the relative change of the Jacobian between the pixel centre and the texel's screen
///    point (small over a kernel a pixel or two wide unless the patch is strongly curved);
/// 4. each texel is weighted by the kernel table ([`KernelTable`], indexed by `r²/R²`) at its
///    screen distance `r` from the pixel centre; the weighted sum is divided by the sum of
///    the weights.
///
/// Only the texels inside the quad are visited (the paper's bounding rectangle adds texels that
/// map outside the square, whose weight is 0). This realizes the screen-space filter exactly,
/// perspective within the pixel included, at the price of a map per texel (survey).
///
/// Fallbacks: when a corner of the square has no pre-image (past the horizon, outside a patch
/// or triangle) or the quad is not convex, the footprint's tangent map stands in for the
/// mapping (quad and inverse). Reconstruction: where the kernel's support in texture space is
/// narrower than a texel along an axis (`R·σ < 1` for a singular value `σ` of `J`:
/// magnification, edge-on), texel centres would sample the kernel too sparsely or miss it;
/// there the tangent map with its singular values floored at `1/R` (see `widen`) maps texels
/// to screen, so the kernel spans at least one texel each way (continuous in `J`; for the
/// default Gaussian this is a Gaussian reconstruction of σ = ½ texel). Weights summing to
/// (almost) nothing (a kernel with negative lobes) give bilinear at the centre.
///
/// Conventions: level-0 texel coordinates with centres at `+0.5`, every wrap mode through
/// [`Texture::fetch_row`]; sums in f32 over pieces of at most 64 texels of a row, f64 beyond.
/// Cost per texel of the quad (about `4R²|det J|` texels): one read, one multiply, one
/// projective map (3 adds and a divide in f32, incrementally along the row) and a table lookup; for
/// mappings that are not projective, two more [`Mapping::texture_point`] calls.
/// Per lookup, five `texture_point` calls. Bounded by [`FeibushOptions::max_texels`]: over it,
/// the method runs on the finest pyramid level where the quad's bounding box fits; a footprint
/// too large even for the coarsest level (or not finite) gets a bilinear lookup there.
#[derive(Clone, Debug)]
pub struct Feibush {
    levels: Levels,
    options: FeibushOptions,
    table: KernelTable,
}

impl Feibush {
    /// Build the pyramid of `texture` and the filter over it.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] naming `kernel` for a bad kernel parameter, or
    /// `max_texels` for a budget below 16 texels; whatever [`Pyramid::build`] reports.
    pub fn with_progress(texture: &Texture, options: &FeibushOptions, progress: Progress) -> Result<Self> {
        Self::validate(options)?;
        let pyramid = Pyramid::build(texture, &PyramidOptions::default(), progress)?;
        Self::from_pyramid(Arc::new(pyramid), options)
    }

    /// The filter over an existing (possibly shared) pyramid.
    ///
    /// # Errors
    /// As [`Feibush::with_progress`], for the options.
    pub fn from_pyramid(pyramid: Arc<Pyramid>, options: &FeibushOptions) -> Result<Self> {
        Self::validate(options)?;
        Ok(Self {
            levels: Levels::new(pyramid, options.max_texels),
            options: *options,
            table: KernelTable::new(options.kernel, TableIndex::RadiusSquared),
        })
    }

    fn validate(options: &FeibushOptions) -> Result<()> {
        options.kernel.validate()?;
        check_max_texels(options.max_texels)
    }

    /// The options.
    pub fn options(&self) -> &FeibushOptions {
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
}

/// A 3×3 matrix by rows, applied to `(x, y, 1)`.
type Mat3 = [[f64; 3]; 3];

/// What a lookup scans and how texels go back to screen, at one level.
struct Frame {
    /// The quad to scan, in level texels (period shift applied).
    quad: [DVec2; 4],
    /// Level texel coordinates → homogeneous coordinates in the unit square of the kernel's
    /// bounding square (centre at `(½, ½)`, kernel radius ½).
    to_square: Mat3,
    /// Refine each texel's screen position on the exact mapping.
    refine: bool,
}

/// The exact local inverse: the quad of the mapped square and the projective map back.
struct Exact {
    /// Mapped corners, period shift applied (level-0 texels).
    quad: [DVec2; 4],
    /// Level-0 texel coordinates (shifted) → homogeneous unit-square coordinates.
    to_square: Mat3,
    refine: bool,
}

/// The projective map from the quad `q` (corners of the unit square's `(0,0), (1,0), (1,1),
/// (0,1)`) back to the unit square, as a homogeneous matrix (any scale); `None` when the quad
/// is degenerate. Heckbert's closed form for square → quad, relative to `q[0]` so coordinates
/// far from the origin do not cancel, inverted by its adjugate.
fn square_from_quad(q: &[DVec2; 4]) -> Option<Mat3> {
    let r = q.map(|p| p - q[0]);
    let (sx, sy) = (-r[1].x + r[2].x - r[3].x, -r[1].y + r[2].y - r[3].y);
    let (dx1, dx2, dy1, dy2) = (r[1].x - r[2].x, r[3].x - r[2].x, r[1].y - r[2].y, r[3].y - r[2].y);
    let den = dx1 * dy2 - dx2 * dy1;
    let g = (sx * dy2 - dx2 * sy) / den;
    let h = (dx1 * sy - sx * dy1) / den;
    // H = [[a, b, 0], [d, e, 0], [g, h, 1]].
    let (a, b) = (r[1].x + g * r[1].x, r[3].x + h * r[3].x);
    let (d, e) = (r[1].y + g * r[1].y, r[3].y + h * r[3].y);
    // adj(H), then the translation by −q[0].
    let adj = [[e, -b, 0.0], [-d, a, 0.0], [d * h - e * g, b * g - a * h, a * e - b * d]];
    let t = q[0];
    let m = adj.map(|row| [row[0], row[1], row[2] - row[0] * t.x - row[1] * t.y]);
    m.iter().flatten().all(|x| x.is_finite()).then_some(m)
}

/// `m · (x, y, 1)`.
#[inline(always)]
fn apply(m: &Mat3, x: f64, y: f64) -> [f64; 3] {
    [0, 1, 2].map(|r| m[r][0] * x + m[r][1] * y + m[r][2])
}

impl Feibush {
    /// Step 2 and the local inverse for step 3 at level 0, when the square maps exactly.
    fn exact<M: Mapping + ?Sized>(&self, pixel: &Pixel<'_, M>, shift: DVec2, radius: f64) -> Option<Exact> {
        let quad = mapped_square(pixel, radius)?.map(|p| p - shift);
        if !is_convex(&quad) {
            return None;
        }
        let to_square = square_from_quad(&quad)?;
        // Where the local inverse puts the pixel centre's pre-image: (½, ½) if projective.
        let p = DVec2::new(f64::from(pixel.x) + 0.5, f64::from(pixel.y) + 0.5);
        let centre = pixel.mapping.texture_point(p.x, p.y)? - shift;
        let [x, y, w] = apply(&to_square, centre.x, centre.y);
        let error = 2.0 * radius * DVec2::new(x / w - 0.5, y / w - 0.5).length();
        if !error.is_finite() {
            return None;
        }
        Some(Exact { quad, to_square, refine: error > PROJECTIVE_TOLERANCE_PIXELS })
    }

    /// The frame at level `l`: the exact one unless the kernel is narrower than a texel there
    /// (or there is no exact one), then the floored tangent map.
    fn frame(&self, l: usize, exact: Option<&Exact>, c: DVec2, j0: &Mat2, radius: f64) -> Frame {
        let s = self.levels.scale(l);
        let (j, inv, widened) = widen(&scale_rows(j0, s), 1.0 / radius);
        match exact {
            Some(e) if !widened => {
                let m = &e.to_square;
                let to_square = m.map(|row| [row[0] / s.x, row[1] / s.y, row[2]]);
                Frame { quad: e.quad.map(|p| p * s), to_square, refine: e.refine }
            }
            _ => {
                // unit = ½ + J'⁻¹ (t − c) / 2R.
                let centre = c * s;
                let k = 0.5 / radius;
                let b = [[inv[0][0] * k, inv[0][1] * k], [inv[1][0] * k, inv[1][1] * k]];
                let offset = |r: usize| 0.5 - b[r][0] * centre.x - b[r][1] * centre.y;
                let to_square =
                    [[b[0][0], b[0][1], offset(0)], [b[1][0], b[1][1], offset(1)], [0.0, 0.0, 1.0]];
                Frame { quad: parallelogram(centre, &j, radius), to_square, refine: false }
            }
        }
    }
}

impl Filter for Feibush {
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
        let radius = self.options.kernel.radius();
        let shift = levels.period_shift(c);
        let c = c - shift;
        let j0 = jacobian(fp);
        let exact = self.exact(pixel, shift, radius);
        let Some(l) =
            levels.choose_level(|l| quad_count(&self.frame(l, exact.as_ref(), c, &j0, radius).quad, 1.0))
        else {
            return levels.coarsest(c, probe);
        };
        let frame = self.frame(l, exact.as_ref(), c, &j0, radius);
        let j_inv = inverse(&j0);
        let acc = if frame.refine && j_inv.iter().flatten().all(|x| x.is_finite()) {
            let to_level0 = (levels.scale(l), shift);
            self.refined_sum(l, &frame, pixel, to_level0, &j_inv, probe)
        } else {
            self.projective_sum(l, &frame, probe)
        };
        acc.mean().unwrap_or_else(|| levels.bilinear(l, c, probe))
    }
}

impl Feibush {
    /// Step 3 and 4 with the frame's projective map back to screen: per texel 3 adds, a
    /// divide and a table lookup, in f32 (the f32 divide and f32 table index are about 7% of
    /// a figure-5 frame faster than f64), restarted from the f64 map at every piece.
    #[inline(always)]
    fn projective_sum<P: Probe>(&self, l: usize, frame: &Frame, probe: &mut P) -> Accumulator {
        let (m, level, table) = (&frame.to_square, self.levels.level(l), &self.table);
        let mut acc = Accumulator::default();
        let (dx, dy, dw) = (m[0][0] as f32, m[1][0] as f32, m[2][0] as f32);
        scan_quad(&frame.quad, |j, i0, i1| {
            acc.add_run(i0, i1, |first, last| {
                // Each piece starts from the map itself in f64, the steps are added in f32 within
                // it (64 roundings: the position errs by about 4e-6 of the unit square).
                let h = apply(m, f64::from(first) + 0.5, f64::from(j) + 0.5);
                let (mut hx, mut hy, mut hw) = (h[0] as f32, h[1] as f32, h[2] as f32);
                let (mut sum, mut weight, mut abs_weight) = (Vec4::ZERO, 0.0f32, 0.0f32);
                level.fetch_row(first, last, j, probe, |t| {
                    let r = 1.0 / hw;
                    let (a, b) = (hx * r - 0.5, hy * r - 0.5);
                    let w = table.at(4.0 * (a * a + b * b));
                    sum += t * w;
                    weight += w;
                    abs_weight += w.abs();
                    (hx, hy, hw) = (hx + dx, hy + dy, hw + dw);
                });
                (sum, weight, abs_weight)
            });
            probe.multiplies((i1 - i0 + 1) as u32);
        });
        acc
    }

    /// Step 3 and 4 for mappings that are not projective: each texel's screen position from
    /// the frame's map, refined by quasi-Newton steps `s ← s + J⁻¹(t − T(s))` on the exact
    /// mapping. `to_level0` is the level's scale and the period shift.
    #[inline(never)]
    fn refined_sum<M: Mapping + ?Sized, P: Probe>(
        &self,
        l: usize,
        frame: &Frame,
        pixel: &Pixel<'_, M>,
        (scale, shift): (DVec2, DVec2),
        j_inv: &Mat2,
        probe: &mut P,
    ) -> Accumulator {
        let (m, level, table) = (&frame.to_square, self.levels.level(l), &self.table);
        let radius = self.options.kernel.radius();
        let p = DVec2::new(f64::from(pixel.x) + 0.5, f64::from(pixel.y) + 0.5);
        let mut acc = Accumulator::default();
        scan_quad(&frame.quad, |j, i0, i1| {
            let y = f64::from(j) + 0.5;
            acc.add_run(i0, i1, |first, last| {
                let mut x = f64::from(first) + 0.5;
                let (mut sum, mut weight, mut abs_weight) = (Vec4::ZERO, 0.0f32, 0.0f32);
                level.fetch_row(first, last, j, probe, |t| {
                    let [hx, hy, hw] = apply(m, x, y);
                    let target = DVec2::new(x / scale.x, y / scale.y) + shift;
                    let mut screen = p + 2.0 * radius * DVec2::new(hx / hw - 0.5, hy / hw - 0.5);
                    for _ in 0..REFINE_STEPS {
                        let Some(at) = pixel.mapping.texture_point(screen.x, screen.y) else { break };
                        screen += mul(j_inv, target - at);
                    }
                    let w = table.at(((screen - p).length_squared() / (radius * radius)) as f32);
                    sum += t * w;
                    weight += w;
                    abs_weight += w.abs();
                    x += 1.0;
                });
                (sum, weight, abs_weight)
            });
            probe.multiplies((i1 - i0 + 1) as u32);
        });
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mapping::Homography;

    #[test]
    fn local_inverse_of_a_homography_is_exact() {
        let h = Homography::from_rows([[1.3, 0.4, 20.0], [-0.2, 0.9, 35.0], [4e-4, -2e-4, 1.0]]).unwrap();
        let (px, py, r) = (40.5, 60.5, 1.0);
        let corners =
            [(-r, -r), (r, -r), (r, r), (-r, r)].map(|(dx, dy)| h.texture_point(px + dx, py + dy).unwrap());
        let m = square_from_quad(&corners).unwrap();
        for (sx, sy) in [(0.3, 0.7), (0.5, 0.5), (0.9, 0.1), (0.0, 1.0)] {
            let t = h.texture_point(px - r + 2.0 * r * sx, py - r + 2.0 * r * sy).unwrap();
            let [x, y, w] = apply(&m, t.x, t.y);
            assert!(
                (x / w - sx).abs() < 1e-10 && (y / w - sy).abs() < 1e-10,
                "{sx} {sy}: {} {}",
                x / w,
                y / w
            );
        }
    }
}
