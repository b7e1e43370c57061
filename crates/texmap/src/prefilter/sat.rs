//! Summed-area tables (Crow 1984; Ferrari & Sklansky 1984; survey, "Prefiltering";
//! ALGORITHMS.md §5): the integral of the texture at every texel corner, so that the integral
//! over any axis-aligned rectangle costs four table reads (sixteen at real-valued corners).
//!
//! [`SummedAreaTable`] holds the RGBA integral; [`SummedSquaresTable`] the integral of
//! `|x|² = Σ_c x_c²`, which with it gives a rectangle's variance (what Glassner's adaptive
//! refinement tests). Both integrate the *wrap-extended* texture exactly, whatever the wrap
//! mode and however far outside the texture the rectangle lies (see `sat_wrap.rs` for the
//! per-axis operators).

use std::fmt;

use glam::DVec4;

use crate::error::Result;
use crate::prefilter::sat_table::Table;
use crate::prefilter::sat_wrap::{floor, sanitize, AxisSpan, WrapAxis};
use crate::prefilter::Progress;
use crate::probe::Probe;
use crate::texture::{Texture, Wrap, WrapMode};

/// An axis-aligned rectangle `[u0, u1] × [v0, v1]` in level-0 texel coordinates (texel `(i, j)`
/// covers `[i, i+1) × [j, j+1)`). Corners in either order; the rectangle is what they span.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TexelRect {
    /// One edge along u.
    pub u0: f64,
    /// One edge along v.
    pub v0: f64,
    /// The other edge along u.
    pub u1: f64,
    /// The other edge along v.
    pub v1: f64,
}

impl TexelRect {
    /// The rectangle with corners `(u0, v0)` and `(u1, v1)`.
    pub fn new(u0: f64, v0: f64, u1: f64, v1: f64) -> Self {
        Self { u0, v0, u1, v1 }
    }

    /// The rectangle centred on `(u, v)` with half-widths `half_u`, `half_v`.
    #[inline]
    pub fn centered(u: f64, v: f64, half_u: f64, half_v: f64) -> Self {
        Self { u0: u - half_u, v0: v - half_v, u1: u + half_u, v1: v + half_v }
    }

    /// Width along u (non-negative).
    #[inline]
    pub fn width(&self) -> f64 {
        (self.u1 - self.u0).abs()
    }

    /// Height along v (non-negative).
    #[inline]
    pub fn height(&self) -> f64 {
        (self.v1 - self.v0).abs()
    }

    /// Area in texels².
    #[inline]
    pub fn area(&self) -> f64 {
        self.width() * self.height()
    }

    /// This rectangle with its corners moved to the nearest texel corners (integers, halves
    /// rounded up) along u when `snap_u` and along v when `snap_v`. Corners beyond ±2^50 texels
    /// are clamped there first.
    #[inline]
    pub fn snapped(&self, snap_u: bool, snap_v: bool) -> Self {
        let round = |x: f64| floor(sanitize(x) + 0.5);
        let mut r = *self;
        if snap_u {
            r.u0 = round(r.u0);
            r.u1 = round(r.u1);
        }
        if snap_v {
            r.v0 = round(r.v0);
            r.v1 = round(r.v1);
        }
        r
    }

    /// Corners ordered and clamped to ±2^50 texels (NaN passes through; no later step panics
    /// on it).
    #[inline]
    pub(super) fn sanitized(&self) -> (f64, f64, f64, f64) {
        let ordered = |a: f64, b: f64| if b < a { (b, a) } else { (a, b) };
        let (u0, u1) = ordered(sanitize(self.u0), sanitize(self.u1));
        let (v0, v1) = ordered(sanitize(self.v0), sanitize(self.v1));
        (u0, u1, v0, v1)
    }
}

/// A rectangle prepared for one table size and wrap mode: how each axis reads the table
/// (ALGORITHMS.md §5, "Wrap modes"). Made by [`SummedAreaTable::operator`]; the same operator
/// reads a [`SummedSquaresTable`] of the same texture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectOperator {
    pub(super) s: AxisSpan,
    pub(super) t: AxisSpan,
    pub(super) size: (u32, u32),
    area: f64,
    /// The part of the area that reads the border colour (non-zero only for border axes).
    pub(super) outside: f64,
}

impl RectOperator {
    #[inline(always)]
    pub(super) fn new(s: &WrapAxis, t: &WrapAxis, rect: &TexelRect) -> Self {
        let (u0, u1, v0, v1) = rect.sanitized();
        let area = (u1 - u0) * (v1 - v0);
        let outside = if s.wrap == Wrap::Border || t.wrap == Wrap::Border {
            (area - s.inside(u0, u1) * t.inside(v0, v1)).max(0.0)
        } else {
            0.0
        };
        Self { s: s.span(u0, u1), t: t.span(v0, v1), size: (s.size, t.size), area, outside }
    }

    /// The rectangle's area in texels².
    #[inline]
    pub fn area(&self) -> f64 {
        self.area
    }

    /// True when both axes are inside the texture (after removing whole periods): the plain
    /// 4-read (integer corners) or 16-read (real corners) case.
    #[inline]
    pub fn is_interior(&self) -> bool {
        matches!((self.s, self.t), (AxisSpan::Interior(..), AxisSpan::Interior(..)))
    }
}

/// The summed-area table of a texture (Crow 1984): `(W+1) × (H+1)` entries with a zero first
/// row and column, `S(i, j) = Σ_{i' < i, j' < j} T(i', j')` per RGBA channel of the
/// premultiplied linear texels, so the integral over any rectangle costs four reads.
///
/// # Precision: fixed point in `i64`, exact sums
/// Each channel is quantized to integers in units of `2^-k`, with `k` the largest exponent for
/// which no partial sum can exceed 2^63 (`W·H·(max|x|·2^k + 1) ≤ 2^63`), and the table holds
/// those integer sums as `i64`, exactly. Quantizing a texel is the only rounding of the build:
/// at most half a unit, and one unit `2^-k < 2·max|x|·W·H·2^-63`. Every lookup first combines
/// entries in exact integer arithmetic — each combination is again a sum of quantized texels,
/// below 2^63, so `i64` (wrapping, in any order) gets it exactly — and converts to f64 only the
/// resulting integer box sums (rounded at `2^-53` relative beyond 2^53 units), before any real
/// weight or the scale is applied. So:
/// - a box sum over integer corners is the exact sum of the quantized texels wherever the box
///   lies: the error of a box *mean* is at most half a unit, `≈ 7.3e-12 · max|x|` for an
///   8192² texture (`2.9e-11 · max|x|` at the 2^28-texel limit), plus the conversion and final
///   scaling (`2^-52` relative). A 1-texel box anywhere in an 8192² texture is exact to 1e-6
///   relative for any texel above `7.3e-6 · max|x|`: the darkest non-zero 8-bit sRGB value
///   (1/255, linear `3.035e-4`) beside 1.0 comes back within `2.4e-8` relative (in fact
///   exactly: with 36 fractional bits, an f32 texel of at least `2^-13` is quantized exactly).
/// - real-valued corners and wrapped rectangles (whole periods, mirrored tiles, clamp edge
///   extension, border) weight exact integer box sums by real weights (see `sat_wrap.rs`),
///   adding only a few `2^-53` roundings relative to the rectangle's own sum.
/// - the table is bit-identical for any thread count.
///
/// Why this scheme: an f32 table has 24 bits, so at the far corner of an 8192² texture
/// (`S ≈ 6.7e7·mean`) its spacing (≈ 4 texel values) exceeds a texel; f64 with the mean
/// subtracted is accurate only statistically, since the build rounds the running sum at every
/// addition (`(W+H)·2^-53·max|S|` in the worst case, ≈ 3e-5 of a texel for a structured 8192²
/// texture) and depends on the summation order; the same fixed point held in f64 (integers
/// below 2^53) has 10 fewer bits, so a dark texel beside bright ones loses its precision
/// (`1.7e-5` relative for 1/255 sRGB beside 1.0 at 8192²). `i64` costs an integer-to-float
/// conversion per channel of each integer box sum, not per entry read (a bit-pattern one:
/// baseline x86-64 has no packed instruction); `i128` would double the memory for bits no
/// 8-bit or f32 texture needs at these sizes.
///
/// Memory: 32 bytes per entry, `≈ 2×` the f32 RGBA texture (survey: 2–4×).
///
/// # Wrap modes
/// Every lookup integrates the wrap-extended texture exactly: repeat and mirror by whole
/// periods plus partial tiles, clamp by extending the edge column linearly, border by
/// integrating `texture − border` zero-extended and adding `border × area`; the per-axis
/// operators compose as a tensor product. Interior rectangles cost exactly 4 reads (integer
/// corners), 16 (real corners) or 8 (integer along one axis only); ones straddling an edge
/// read each distinct entry once (at most 25).
pub struct SummedAreaTable {
    table: Table<4>,
    wrap: WrapMode,
}

impl SummedAreaTable {
    /// Build the table of `texture` in parallel (row prefix sums over rows, then column prefix
    /// sums over bands of columns), reporting progress.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] naming `texture` when a texel is not finite.
    pub fn build(texture: &Texture, progress: Progress<'_>) -> Result<Self> {
        let table =
            Table::build(texture.image(), texture.wrap(), |t| t.as_dvec4().to_array(), progress, (0.0, 1.0))?;
        Ok(Self { table, wrap: *texture.wrap() })
    }

    /// Texture width in texels (the table has one more column).
    pub fn width(&self) -> u32 {
        self.table.width
    }

    /// Texture height in texels (the table has one more row).
    pub fn height(&self) -> u32 {
        self.table.height
    }

    /// The wrap modes the lookups apply.
    pub fn wrap(&self) -> &WrapMode {
        &self.wrap
    }

    /// Bytes of the table.
    pub fn memory_bytes(&self) -> usize {
        self.table.memory_bytes()
    }

    /// Table entry `S(i, j)`: the sum of texels `i' < i, j' < j`, in texture units; reports one
    /// read. Indices beyond the table are clamped to it.
    #[inline]
    pub fn entry<P: Probe>(&self, i: u32, j: u32, probe: &mut P) -> DVec4 {
        let e = self.table.read(i.min(self.width()), j.min(self.height()), probe);
        DVec4::from_array(std::array::from_fn(|c| e[c] as f64 * self.table.inv_scale[c]))
    }

    /// `rect` prepared for this table's size and wrap modes.
    #[inline]
    pub fn operator(&self, rect: &TexelRect) -> RectOperator {
        RectOperator::new(&self.table.s, &self.table.t, rect)
    }

    /// `weight ×` the integral of the wrap-extended texture over `op` (premultiplied RGBA).
    ///
    /// # Panics
    /// In debug builds, if `op` was made for a table of another size.
    #[inline]
    pub fn weighted_sum<P: Probe>(&self, op: &RectOperator, weight: f64, probe: &mut P) -> DVec4 {
        let sum = DVec4::from_array(self.table.sum(op, weight, probe));
        if op.outside > 0.0 {
            probe.multiplies(1);
            sum + self.wrap.border.as_dvec4() * (op.outside * weight)
        } else {
            sum
        }
    }

    /// The integral of the wrap-extended texture over `rect`: exact for the piecewise-constant
    /// texture (bilinear interpolation of the table at real corners).
    #[inline]
    pub fn box_sum<P: Probe>(&self, rect: &TexelRect, probe: &mut P) -> DVec4 {
        self.rect_sum(rect, (false, false), false, probe)
    }

    /// The mean of the wrap-extended texture over `rect`; zero for an empty rectangle.
    #[inline(always)]
    pub fn box_mean<P: Probe>(&self, rect: &TexelRect, probe: &mut P) -> DVec4 {
        self.rect_sum(rect, (false, false), true, probe)
    }

    /// The mean over `rect` with its corners rounded to the nearest texel corners (halves up)
    /// along u when `round_u` and along v when `round_v`: [`SummedAreaTable::box_mean`] of
    /// [`TexelRect::snapped`], 4 reads when both axes are rounded (Crow's cheap form).
    #[inline(always)]
    pub fn rounded_box_mean<P: Probe>(
        &self,
        rect: &TexelRect,
        round_u: bool,
        round_v: bool,
        probe: &mut P,
    ) -> DVec4 {
        self.rect_sum(&rect.snapped(round_u, round_v), (round_u, round_v), true, probe)
    }

    /// The exact sum of texels `[i0, i1) × [j0, j1)` of the wrap-extended texture (indices in
    /// either order, wrap modes applied; at most ±2^50).
    #[inline]
    pub fn integer_box_sum<P: Probe>(&self, i0: i64, j0: i64, i1: i64, j1: i64, probe: &mut P) -> DVec4 {
        let rect = TexelRect::new(i0 as f64, j0 as f64, i1 as f64, j1 as f64);
        self.rect_sum(&rect, (true, true), false, probe)
    }

    #[inline(always)]
    fn rect_sum<P: Probe>(&self, rect: &TexelRect, whole: (bool, bool), mean: bool, probe: &mut P) -> DVec4 {
        let border = self.wrap.border.as_dvec4().to_array();
        DVec4::from_array(self.table.rect_sum(rect, whole, mean, &border, probe))
    }

    /// `I(x, y) = ∫_0^x ∫_0^y` of the wrap-extended texture (signed: negative `x` or `y`
    /// integrate backwards). Inside the texture this is the bilinear interpolation of the
    /// table, exact for the piecewise-constant texture.
    pub fn integral<P: Probe>(&self, x: f64, y: f64, probe: &mut P) -> DVec4 {
        let sign = if (x < 0.0) != (y < 0.0) { -1.0 } else { 1.0 };
        self.box_sum(&TexelRect::new(0.0, 0.0, x, y), probe) * sign
    }

    /// The mean texel, from the table's last entry.
    pub fn mean(&self) -> DVec4 {
        let n = f64::from(self.width()) * f64::from(self.height());
        self.entry(self.width(), self.height(), &mut crate::probe::NoProbe) / n
    }
}

impl fmt::Debug for SummedAreaTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SummedAreaTable")
            .field("width", &self.width())
            .field("height", &self.height())
            .field("wrap", &self.wrap)
            .field("inv_scale", &self.table.inv_scale)
            .finish_non_exhaustive()
    }
}

/// The summed-area table of `|x|² = Σ_c x_c²` over the four premultiplied channels: with a
/// [`SummedAreaTable`] it gives a rectangle's variance `Σ|x|²/n − |Σx/n|²`, the trace of the
/// colour covariance (survey, "Prefiltering": tables of x and x²). One channel, so `≈ 0.5×`
/// the texture's memory (8-byte `i64` entries). Same fixed-point scheme, precision and wrap
/// handling as [`SummedAreaTable`] (its border value is `|border|²`).
pub struct SummedSquaresTable {
    table: Table<1>,
    wrap: WrapMode,
    border: f64,
}

impl SummedSquaresTable {
    /// Build the table of `texture`'s squared magnitudes, in parallel, reporting progress.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] naming `texture` when a texel is not finite (or its square
    /// overflows).
    pub fn build(texture: &Texture, progress: Progress<'_>) -> Result<Self> {
        let table = Table::build(
            texture.image(),
            texture.wrap(),
            |t| [t.as_dvec4().length_squared()],
            progress,
            (0.0, 1.0),
        )?;
        Ok(Self { table, wrap: *texture.wrap(), border: texture.wrap().border.as_dvec4().length_squared() })
    }

    /// Texture width and height in texels.
    pub fn size(&self) -> (u32, u32) {
        (self.table.width, self.table.height)
    }

    /// The wrap modes the lookups apply.
    pub fn wrap(&self) -> &WrapMode {
        &self.wrap
    }

    /// Bytes of the table.
    pub fn memory_bytes(&self) -> usize {
        self.table.memory_bytes()
    }

    /// `rect` prepared for this table (the same as [`SummedAreaTable::operator`] for the same
    /// texture).
    #[inline]
    pub fn operator(&self, rect: &TexelRect) -> RectOperator {
        RectOperator::new(&self.table.s, &self.table.t, rect)
    }

    /// `weight × ∫|x|²` of the wrap-extended texture over `op`.
    ///
    /// # Panics
    /// In debug builds, if `op` was made for a table of another size.
    #[inline]
    pub fn weighted_sum<P: Probe>(&self, op: &RectOperator, weight: f64, probe: &mut P) -> f64 {
        let [sum] = self.table.sum(op, weight, probe);
        if op.outside > 0.0 {
            sum + self.border * op.outside * weight
        } else {
            sum
        }
    }

    /// `∫|x|²` of the wrap-extended texture over `rect`.
    #[inline]
    pub fn box_sum<P: Probe>(&self, rect: &TexelRect, probe: &mut P) -> f64 {
        self.table.rect_sum(rect, (false, false), false, &[self.border], probe)[0]
    }

    /// `Σ|x|²` over texels `[i0, i1) × [j0, j1)` of the wrap-extended texture (as
    /// [`SummedAreaTable::integer_box_sum`]).
    #[inline]
    pub fn integer_box_sum<P: Probe>(&self, i0: i64, j0: i64, i1: i64, j1: i64, probe: &mut P) -> f64 {
        let rect = TexelRect::new(i0 as f64, j0 as f64, i1 as f64, j1 as f64);
        self.table.rect_sum(&rect, (true, true), false, &[self.border], probe)[0]
    }

    /// The variance (trace of the colour covariance) of a region of area `area` whose colour
    /// integral is `sum` and squared-magnitude integral `squares`: `squares/area − |sum/area|²`,
    /// clamped at 0 (the difference cancels when the variance is small); 0 for no area.
    #[inline]
    pub fn variance(sum: DVec4, squares: f64, area: f64) -> f64 {
        if area > 0.0 {
            let mean = sum / area;
            (squares / area - mean.length_squared()).max(0.0)
        } else {
            0.0
        }
    }
}

impl fmt::Debug for SummedSquaresTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SummedSquaresTable")
            .field("width", &self.table.width)
            .field("height", &self.table.height)
            .field("inv_scale", &self.table.inv_scale)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::{CountingProbe, NoProbe};
    use crate::texture::Image;
    use glam::Vec4;

    fn texture(w: u32, h: u32, wrap: WrapMode) -> Texture {
        let img = Image::from_fn(w, h, |i, j| {
            Vec4::new((i * 7 + j * 3) as f32 * 0.01, (i * j) as f32 * 0.02, 0.5, 1.0 - 0.01 * i as f32)
        })
        .unwrap();
        Texture::new(img, wrap)
    }

    #[test]
    fn entries_are_prefix_sums() {
        let tex = texture(5, 4, WrapMode::default());
        let sat = SummedAreaTable::build(&tex, crate::prefilter::no_progress()).unwrap();
        for j in 0..=4 {
            for i in 0..=5 {
                let mut want = DVec4::ZERO;
                for jj in 0..j {
                    for ii in 0..i {
                        want += tex.image().get(ii, jj).as_dvec4();
                    }
                }
                let got = sat.entry(i, j, &mut NoProbe);
                assert!((got - want).abs().max_element() < 1e-12, "({i},{j}) {got} {want}");
            }
        }
        assert!((sat.mean() - tex.image().mean().as_dvec4()).abs().max_element() < 1e-7);
        assert_eq!(sat.memory_bytes(), 6 * 5 * 32);
    }

    #[test]
    fn interior_costs_4_and_16_reads() {
        let tex = texture(16, 16, WrapMode::uniform(Wrap::Clamp));
        let sat = SummedAreaTable::build(&tex, crate::prefilter::no_progress()).unwrap();
        let mut p = CountingProbe::new();
        sat.box_sum(&TexelRect::new(2.0, 3.0, 9.0, 11.0), &mut p);
        assert_eq!((p.pending_texel_reads(), p.pending_multiplies()), (4, 2));
        let mut p = CountingProbe::new();
        sat.box_sum(&TexelRect::new(2.5, 3.25, 9.75, 11.5), &mut p);
        assert_eq!((p.pending_texel_reads(), p.pending_multiplies()), (16, 10));
    }

    #[test]
    fn non_finite_texels_are_refused() {
        let mut img = Image::new(4, 4, Vec4::ONE).unwrap();
        img.set(2, 1, Vec4::new(f32::NAN, 0.0, 0.0, 1.0));
        let err =
            SummedAreaTable::build(&Texture::new(img, WrapMode::default()), crate::prefilter::no_progress())
                .unwrap_err()
                .to_string();
        assert!(err.starts_with("texture:") && err.contains("(2, 1)"), "{err}");
    }
}
