//! Glassner's adaptive precision (Glassner 1986, "Adaptive Precision in Texture Mapping";
//! survey, "Prefiltering"; ALGORITHMS.md §5): a summed-area box refined toward the pixel's true
//! quadrilateral pre-image where the texture's local variance says the difference matters.

use std::sync::Arc;

use glam::{DVec2, DVec4};

use crate::error::{Error, Result};
use crate::filter::sat::{check_min_half_width, footprint_box};
use crate::filter::{Filter, Pixel};
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{no_progress, SummedAreaTable, SummedSquaresTable};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// The hard limit on [`GlassnerOptions::max_rectangles`] (the refinement's work lists live on
/// the stack).
const MAX_RECTANGLES: u32 = 256;

/// The hard limit on [`GlassnerOptions::max_depth`] (cell indices are 16-bit).
const MAX_DEPTH: u32 = 16;

/// Options of [`Glassner`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlassnerOptions {
    /// Refine where the variance over a rectangle exceeds this: the trace of the colour
    /// covariance, `Σ_c var(x_c)` over the premultiplied linear RGBA channels (1e-3, about a 3%
    /// standard deviation in each colour channel; a black-and-white checkerboard has 0.75).
    pub variance_threshold: f64,
    /// Refine only where the box and the pre-image differ by at least this fraction of the box's
    /// area (`area(box △ quad) / area(box)`; 0.1). Below it the box is already a close fit and
    /// the lookup costs exactly what `sat-bilinear` costs.
    pub min_excess: f64,
    /// The most times a rectangle is split in four (6, at most [`Glassner::MAX_DEPTH`]).
    pub max_depth: u32,
    /// The most sub-rectangles whose sums one lookup reads (32, at most
    /// [`Glassner::MAX_RECTANGLES`]).
    pub max_rectangles: u32,
    /// The smallest half-width of the starting box, in texels (0.5, as `sat-bilinear`).
    pub min_half_width_texels: f32,
}

impl Default for GlassnerOptions {
    fn default() -> Self {
        Self {
            variance_threshold: 1e-3,
            min_excess: 0.1,
            max_depth: 6,
            max_rectangles: 32,
            min_half_width_texels: 0.5,
        }
    }
}

impl GlassnerOptions {
    /// Check every option's range.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming the first option out of range.
    pub fn validate(&self) -> Result<()> {
        check_min_half_width(self.min_half_width_texels)?;
        let t = self.variance_threshold;
        if !(t >= 0.0 && t.is_finite()) {
            return Err(Error::invalid("variance_threshold", format!("{t} must be a finite number ≥ 0")));
        }
        let e = self.min_excess;
        if !(e >= 0.0 && e.is_finite()) {
            return Err(Error::invalid("min_excess", format!("{e} must be a finite number ≥ 0")));
        }
        if self.max_depth > MAX_DEPTH {
            return Err(Error::invalid(
                "max_depth",
                format!("{} exceeds the limit of {MAX_DEPTH}", self.max_depth),
            ));
        }
        if !(1..=MAX_RECTANGLES).contains(&self.max_rectangles) {
            return Err(Error::invalid(
                "max_rectangles",
                format!("{} is outside 1..={MAX_RECTANGLES}", self.max_rectangles),
            ));
        }
        Ok(())
    }
}

/// Glassner's adaptive refinement of a summed-area box toward the pixel's quadrilateral
/// pre-image.
///
/// Each lookup:
/// 1. takes `sat-bilinear`'s box (the bounding box of the footprint's tangent parallelogram)
///    and its exact mean (16 reads);
/// 2. maps the pixel's four corners exactly through the mapping ([`Mapping::texture_point`]) to
///    get the pre-image quadrilateral, or uses the tangent parallelogram when a corner has no
///    pre-image or the quad is not convex;
/// 3. returns the box mean unchanged when the quad is narrower than a texel along an axis
///    (there the 1-texel box is the right reconstruction), when box and quad differ by less than
///    [`GlassnerOptions::min_excess`], or when the variance over the box (16 reads of the
///    squares table) is at most [`GlassnerOptions::variance_threshold`];
/// 4. otherwise integrates the texture over the quad: the quad's bounding box, snapped out to
///    texel corners, is split as a quadtree on texel boundaries; sub-rectangles inside the quad
///    add their exact sums (4 reads each), ones outside are dropped, and straddling ones are split
///    further while their own variance is high, the depth is below
///    [`GlassnerOptions::max_depth`] and the budget of [`GlassnerOptions::max_rectangles`] allows;
///    a straddling rectangle that is not split adds its sum weighted by the exact fraction of it
///    the quad covers. The result is the weighted sum divided by the total weight (the quad's
///    area), so a constant texture stays constant. One-texel straddlers are exact, so with
///    enough budget the result is the exact box-filtered integral over the quad. (Quads beyond
///    2^40 texels from the origin keep the box mean.)
///
/// Cost: 16 reads when the box fits (as `sat-bilinear`); 32 when it does not but the variance is
/// low; at most `32 + 8 × max_rectangles` reads when refining interior sub-rectangles
/// (sub-rectangles that straddle a texture edge read up to 25 entries per table instead of 4).
/// Glassner's own refinement rules are not published in detail (ALGORITHMS.md marks them
/// unverified); this is the survey's description with tables of x and x².
#[derive(Clone, Debug)]
pub struct Glassner {
    sums: Arc<SummedAreaTable>,
    squares: Arc<SummedSquaresTable>,
    options: GlassnerOptions,
}

impl Glassner {
    /// The largest [`GlassnerOptions::max_rectangles`] accepted.
    pub const MAX_RECTANGLES: u32 = MAX_RECTANGLES;
    /// The largest [`GlassnerOptions::max_depth`] accepted.
    pub const MAX_DEPTH: u32 = MAX_DEPTH;

    /// Build both tables of `texture` and the filter over them.
    ///
    /// # Errors
    /// As [`GlassnerOptions::validate`] and [`SummedAreaTable::build`].
    pub fn new(texture: &Texture, options: &GlassnerOptions) -> Result<Self> {
        options.validate()?;
        let sums = Arc::new(SummedAreaTable::build(texture, no_progress())?);
        let squares = Arc::new(SummedSquaresTable::build(texture, no_progress())?);
        Self::from_tables(sums, squares, options)
    }

    /// The filter over already built (possibly shared) tables of the same texture.
    ///
    /// # Errors
    /// As [`GlassnerOptions::validate`]; [`Error::InvalidArgument`] naming `squares` when the
    /// two tables are of different sizes.
    pub fn from_tables(
        sums: Arc<SummedAreaTable>,
        squares: Arc<SummedSquaresTable>,
        options: &GlassnerOptions,
    ) -> Result<Self> {
        options.validate()?;
        if squares.size() != (sums.width(), sums.height()) || squares.wrap() != sums.wrap() {
            return Err(Error::invalid(
                "squares",
                "the squares table is of another texture than the sums table",
            ));
        }
        Ok(Self { sums, squares, options: *options })
    }

    /// The colour table read.
    pub fn sums(&self) -> &Arc<SummedAreaTable> {
        &self.sums
    }

    /// The squared-magnitude table read.
    pub fn squares(&self) -> &Arc<SummedSquaresTable> {
        &self.squares
    }

    /// The options.
    pub fn options(&self) -> &GlassnerOptions {
        &self.options
    }

    /// Bytes of the structures the filter reads (both tables).
    pub fn structure_bytes(&self) -> usize {
        self.sums.memory_bytes() + self.squares.memory_bytes()
    }

    /// The pixel's pre-image: its corners mapped exactly, or the tangent parallelogram.
    #[inline]
    fn preimage<M: Mapping + ?Sized>(fp: &Footprint, pixel: &Pixel<'_, M>) -> [DVec2; 4] {
        let (x, y) = (f64::from(pixel.x), f64::from(pixel.y));
        let corners = [(x, y), (x + 1.0, y), (x + 1.0, y + 1.0), (x, y + 1.0)]
            .map(|(a, b)| pixel.mapping.texture_point(a, b).filter(|p| p.is_finite()));
        if let [Some(a), Some(b), Some(c), Some(d)] = corners {
            let quad = [a, b, c, d];
            if is_convex(&quad) {
                return quad;
            }
        }
        let c = DVec2::new(f64::from(fp.u), f64::from(fp.v));
        let ex = 0.5 * DVec2::new(f64::from(fp.du_dx), f64::from(fp.dv_dx));
        let ey = 0.5 * DVec2::new(f64::from(fp.du_dy), f64::from(fp.dv_dy));
        [c - ex - ey, c + ex - ey, c + ex + ey, c - ex + ey]
    }

    /// The weighted integral over `quad` by quadtree refinement (step 4 of the type's doc), or
    /// `None` when the quad has no area.
    fn refine<P: Probe>(&self, quad: &[DVec2; 4], probe: &mut P) -> Option<DVec4> {
        let opts = &self.options;
        // Local coordinates from an integer origin at the quad: exact cell corners and
        // well-conditioned clipping however far from the texture the quad lies.
        let (lo, hi) = bounds(quad);
        // Past 2^40 texels from the origin, or across (far beyond any texture's period),
        // refinement has nothing to add; the bounds keep the cell arithmetic exact in i64.
        const FAR: f64 = (1u64 << 40) as f64;
        if !(lo.abs().max_element() < FAR && hi.abs().max_element() < FAR) {
            return None;
        }
        let origin = lo.floor();
        let local = quad.map(|p| p - origin);
        let shape = Convex::new(&local)?;
        let top = (hi - origin).ceil().max(DVec2::ONE);
        let root = Grid { w: top.x as i64, h: top.y as i64 };

        let mut sum = DVec4::ZERO;
        let mut weight = 0.0;
        let mut used = 0u32;
        let mut current = [(0u16, 0u16); MAX_RECTANGLES as usize];
        let mut next = [(0u16, 0u16); MAX_RECTANGLES as usize];
        let (mut n_current, mut n_next) = (1usize, 0usize);
        for depth in 0..=opts.max_depth {
            for (k, &(i, j)) in current[..n_current].iter().enumerate() {
                let cell = root.cell(depth, i, j);
                let class = shape.classify(&cell);
                if class == Class::Outside {
                    continue;
                }
                // The cell in absolute texel indices: integers, so 4-read sums inside the texture.
                let (i0, j0) = ((cell.x0 + origin.x) as i64, (cell.y0 + origin.y) as i64);
                let (i1, j1) = ((cell.x1 + origin.x) as i64, (cell.y1 + origin.y) as i64);
                let area = (cell.x1 - cell.x0) * (cell.y1 - cell.y0);
                if class == Class::Inside {
                    used += 1;
                    sum += self.sums.integer_box_sum(i0, j0, i1, j1, probe);
                    weight += area;
                    continue;
                }
                // Straddling: split while the depth, the budget and the variance call for it.
                let pending = (n_current - k - 1 + n_next) as u32;
                let splittable = depth < opts.max_depth
                    && (cell.x1 - cell.x0 > 1.0 || cell.y1 - cell.y0 > 1.0)
                    && used + pending + 4 + u32::from(depth > 0) <= opts.max_rectangles;
                let mut cell_sum = None;
                if splittable && depth > 0 {
                    used += 1;
                    let s = self.sums.integer_box_sum(i0, j0, i1, j1, probe);
                    let q = self.squares.integer_box_sum(i0, j0, i1, j1, probe);
                    if SummedSquaresTable::variance(s, q, area) <= opts.variance_threshold {
                        cell_sum = Some(s);
                    }
                }
                if splittable && cell_sum.is_none() {
                    for (ci, cj) in
                        [(2 * i, 2 * j), (2 * i + 1, 2 * j), (2 * i, 2 * j + 1), (2 * i + 1, 2 * j + 1)]
                    {
                        if !root.cell(depth + 1, ci, cj).is_empty() {
                            next[n_next] = (ci, cj);
                            n_next += 1;
                        }
                    }
                    continue;
                }
                // A leaf: its sum weighted by the fraction of it inside the quad.
                let coverage = (shape.clipped_area(&cell) / area).clamp(0.0, 1.0);
                let s = cell_sum.unwrap_or_else(|| {
                    used += 1;
                    self.sums.integer_box_sum(i0, j0, i1, j1, probe)
                });
                probe.multiplies(1);
                sum += s * coverage;
                weight += coverage * area;
            }
            std::mem::swap(&mut current, &mut next);
            n_current = n_next;
            n_next = 0;
            if n_current == 0 {
                break;
            }
        }
        (weight > 0.0).then(|| {
            probe.multiplies(1);
            sum / weight
        })
    }
}

impl Filter for Glassner {
    fn sample<M: Mapping + ?Sized, P: Probe>(
        &self,
        fp: &Footprint,
        pixel: &Pixel<'_, M>,
        probe: &mut P,
    ) -> Rgba {
        // Step 1: sat-bilinear's box and mean, bit for bit.
        let rect = footprint_box(fp, self.options.min_half_width_texels);
        let mean = self.sums.box_mean(&rect, probe);

        // Steps 2–3: does the box misrepresent the pre-image enough to matter?
        let quad = Self::preimage(fp, pixel);
        let (lo, hi) = bounds(&quad);
        if hi.x - lo.x < 1.0 || hi.y - lo.y < 1.0 {
            return mean.as_vec4();
        }
        let origin = DVec2::new(rect.u0, rect.v0).floor();
        let Some(shape) = Convex::new(&quad.map(|p| p - origin)) else { return mean.as_vec4() };
        let area = rect.area();
        let cell = Cell {
            x0: rect.u0 - origin.x,
            y0: rect.v0 - origin.y,
            x1: rect.u1 - origin.x,
            y1: rect.v1 - origin.y,
        };
        let overlap = shape.clipped_area(&cell);
        if (area + shape.area - 2.0 * overlap) < self.options.min_excess * area {
            return mean.as_vec4();
        }
        let squares = self.squares.box_sum(&rect, probe) / area;
        if (squares - mean.length_squared()).max(0.0) <= self.options.variance_threshold {
            return mean.as_vec4();
        }
        // Step 4.
        self.refine(&quad, probe).unwrap_or(mean).as_vec4()
    }
}

/// The quadtree over a `w × h` texel box at the local origin: cell `(i, j)` at `depth` spans
/// `[⌊i·w/2^d⌋, ⌊(i+1)·w/2^d⌋) × [⌊j·h/2^d⌋, ⌊(j+1)·h/2^d⌋)`, always on texel corners; cells of
/// one texel split into one empty and one whole child.
#[derive(Clone, Copy, Debug)]
struct Grid {
    w: i64,
    h: i64,
}

impl Grid {
    #[inline]
    fn cell(&self, depth: u32, i: u16, j: u16) -> Cell {
        // Exact: (k + 1) ≤ 2^16 and n ≤ 2^40, so the product fits an i64.
        let at = |k: u16, end: i64, n: i64| (((i64::from(k) + end) * n) >> depth) as f64;
        Cell { x0: at(i, 0, self.w), y0: at(j, 0, self.h), x1: at(i, 1, self.w), y1: at(j, 1, self.h) }
    }
}

/// An axis-aligned rectangle in local texel coordinates.
#[derive(Clone, Copy, Debug)]
struct Cell {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

impl Cell {
    fn is_empty(&self) -> bool {
        self.x1 <= self.x0 || self.y1 <= self.y0
    }
}

/// The bounding box of a quad.
fn bounds(quad: &[DVec2; 4]) -> (DVec2, DVec2) {
    let lo = quad.iter().fold(DVec2::splat(f64::INFINITY), |a, &p| a.min(p));
    let hi = quad.iter().fold(DVec2::splat(f64::NEG_INFINITY), |a, &p| a.max(p));
    (lo, hi)
}

/// Whether `quad` is strictly convex (all turns the same way, none straight).
fn is_convex(quad: &[DVec2; 4]) -> bool {
    let turn = |k: usize| (quad[(k + 1) % 4] - quad[k]).perp_dot(quad[(k + 2) % 4] - quad[(k + 1) % 4]);
    let t = [turn(0), turn(1), turn(2), turn(3)];
    t.iter().all(|&x| x > 0.0) || t.iter().all(|&x| x < 0.0)
}

/// How a cell lies against the quad.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Class {
    Outside,
    Inside,
    Straddling,
}

/// A convex quad, counter-clockwise, with its area, bounding box and edge lines.
struct Convex {
    p: [DVec2; 4],
    area: f64,
    lo: DVec2,
    hi: DVec2,
    /// Edge `k` as `(a, b, c)`: `a·x + b·y + c ≥ 0` on the quad's side.
    edges: [(f64, f64, f64); 4],
}

impl Convex {
    /// `None` for a quad without area (a degenerate footprint).
    fn new(quad: &[DVec2; 4]) -> Option<Self> {
        let signed = 0.5 * (0..4).map(|k| quad[k].perp_dot(quad[(k + 1) % 4])).sum::<f64>();
        let p = if signed < 0.0 { [quad[0], quad[3], quad[2], quad[1]] } else { *quad };
        let area = signed.abs();
        if !(area > 0.0 && area.is_finite()) {
            return None;
        }
        let (lo, hi) = bounds(&p);
        let edges = std::array::from_fn(|k| {
            let (a, b) = (p[k], p[(k + 1) % 4]);
            let d = b - a;
            (-d.y, d.x, d.y * a.x - d.x * a.y)
        });
        Some(Self { p, area, lo, hi, edges })
    }

    /// Outside (no area in common), inside (the cell is covered) or straddling, from the
    /// bounding boxes and each edge line's extremes over the cell (a complete separating-axis
    /// test for two convex shapes, no clipping).
    fn classify(&self, cell: &Cell) -> Class {
        if self.hi.x <= cell.x0 || self.lo.x >= cell.x1 || self.hi.y <= cell.y0 || self.lo.y >= cell.y1 {
            return Class::Outside;
        }
        let mut inside = true;
        for &(a, b, c) in &self.edges {
            let (x_lo, x_hi) = if a >= 0.0 { (cell.x0, cell.x1) } else { (cell.x1, cell.x0) };
            let (y_lo, y_hi) = if b >= 0.0 { (cell.y0, cell.y1) } else { (cell.y1, cell.y0) };
            if a * x_hi + b * y_hi + c <= 0.0 {
                return Class::Outside;
            }
            inside &= a * x_lo + b * y_lo + c >= 0.0;
        }
        if inside {
            Class::Inside
        } else {
            Class::Straddling
        }
    }

    /// The area of the quad inside `cell` (Sutherland–Hodgman clipping against the cell's four
    /// sides, then the shoelace formula).
    fn clipped_area(&self, cell: &Cell) -> f64 {
        let mut a = [DVec2::ZERO; 8];
        let mut b = [DVec2::ZERO; 8];
        a[..4].copy_from_slice(&self.p);
        let mut n = 4;
        n = clip(&a[..n], &mut b, |p| p.x - cell.x0);
        n = clip(&b[..n], &mut a, |p| cell.x1 - p.x);
        n = clip(&a[..n], &mut b, |p| p.y - cell.y0);
        n = clip(&b[..n], &mut a, |p| cell.y1 - p.y);
        (0.5 * (0..n).map(|k| a[k].perp_dot(a[(k + 1) % n])).sum::<f64>()).abs()
    }
}

/// One Sutherland–Hodgman step: the part of convex polygon `src` where `side(p) ≥ 0`, into
/// `dst`; returns its vertex count (a quad clipped by four half-planes has at most 8).
#[inline]
fn clip(src: &[DVec2], dst: &mut [DVec2; 8], side: impl Fn(DVec2) -> f64) -> usize {
    let mut m = 0;
    for (k, &p) in src.iter().enumerate() {
        let q = src[(k + 1) % src.len()];
        let (sp, sq) = (side(p), side(q));
        if sp >= 0.0 && m < 8 {
            dst[m] = p;
            m += 1;
        }
        if (sp >= 0.0) != (sq >= 0.0) && m < 8 {
            dst[m] = p + (q - p) * (sp / (sp - sq));
            m += 1;
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_measures_areas() {
        // A diamond of area 2 centred at (2, 2).
        let quad = [DVec2::new(2.0, 1.0), DVec2::new(3.0, 2.0), DVec2::new(2.0, 3.0), DVec2::new(1.0, 2.0)];
        let shape = Convex::new(&quad).unwrap();
        assert!((shape.area - 2.0).abs() < 1e-12);
        let all = Cell { x0: 0.0, y0: 0.0, x1: 4.0, y1: 4.0 };
        assert!((shape.clipped_area(&all) - 2.0).abs() < 1e-12);
        let quarter = Cell { x0: 2.0, y0: 2.0, x1: 4.0, y1: 4.0 };
        assert!((shape.clipped_area(&quarter) - 0.5).abs() < 1e-12);
        assert_eq!(shape.classify(&Cell { x0: 1.9, y0: 1.9, x1: 2.1, y1: 2.1 }), Class::Inside);
        assert_eq!(shape.classify(&Cell { x0: 3.0, y0: 3.0, x1: 4.0, y1: 4.0 }), Class::Outside);
        assert!((shape.clipped_area(&Cell { x0: 2.0, y0: 1.0, x1: 3.0, y1: 2.0 }) - 0.5).abs() < 1e-12);
        // Clockwise input is reoriented.
        let cw = [quad[0], quad[3], quad[2], quad[1]];
        assert!((Convex::new(&cw).unwrap().clipped_area(&quarter) - 0.5).abs() < 1e-12);
        assert!(!is_convex(&[quad[0], quad[2], quad[1], quad[3]]));
        assert!(is_convex(&quad));
    }

    #[test]
    fn classification_agrees_with_clipping() {
        let quad = [DVec2::new(1.3, 0.2), DVec2::new(7.9, 2.1), DVec2::new(6.2, 8.4), DVec2::new(0.4, 5.5)];
        let shape = Convex::new(&quad).unwrap();
        let mut seen = [0; 3];
        for y in 0..20 {
            for x in 0..20 {
                for size in [0.5, 1.0, 3.0] {
                    let (x0, y0) = (x as f64 * 0.5 - 1.0, y as f64 * 0.5 - 1.0);
                    let cell = Cell { x0, y0, x1: x0 + size, y1: y0 + size };
                    let clipped = shape.clipped_area(&cell);
                    match shape.classify(&cell) {
                        Class::Outside => {
                            assert!(clipped < 1e-12, "{cell:?} {clipped}");
                            seen[0] += 1;
                        }
                        Class::Inside => {
                            assert!((clipped - size * size).abs() < 1e-12, "{cell:?} {clipped}");
                            seen[1] += 1;
                        }
                        Class::Straddling => {
                            assert!(clipped > 0.0 && clipped < size * size, "{cell:?} {clipped}");
                            seen[2] += 1;
                        }
                    }
                }
            }
        }
        assert!(seen.iter().all(|&n| n > 50), "{seen:?}");
    }

    #[test]
    fn grid_cells_tile_the_box() {
        let grid = Grid { w: 5, h: 3 };
        for depth in 0..4u32 {
            let n = 1u16 << depth;
            let mut area = 0.0;
            for i in 0..n {
                for j in 0..n {
                    let c = grid.cell(depth, i, j);
                    assert!(c.x0.fract() == 0.0 && c.y1.fract() == 0.0);
                    if !c.is_empty() {
                        area += (c.x1 - c.x0) * (c.y1 - c.y0);
                    }
                }
            }
            assert_eq!(area, 15.0, "depth {depth}");
        }
    }
}
