//! Repeated integration (survey, "Prefiltering": Perlin 1985, Heckbert 1986): an order-`n`
//! B-spline over the footprint's bounding rectangle from `(n + 1)²` entries of an `n`-fold
//! integrated table (ALGORITHMS.md §6).

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::filter::{Filter, Pixel};
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{no_progress, RepeatedIntegral, SplineBox};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// How the `n` box widths follow from the footprint's bounding box of half-widths `h`
/// ([`Footprint::box_half_widths`], ALGORITHMS.md §2.4).
///
/// Both rules give the summed-area table's box `w = 2h` for `n = 1`; widths are rounded to
/// whole texels and clamped to `1..=` [`RepeatedIntegral::width_limits`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum WidthRule {
    /// Match the variance of the box of width `2h`: `w = √((4h² − 1)/n + 1)`, the width whose
    /// discrete `n`-fold box, seen as a filter on the piecewise-constant texture, has variance
    /// `(n(w² − 1) + 1)/12 = (2h)²/12`. Same blur for every order; the kernel reaches about
    /// `√n` times past the box.
    #[default]
    Variance,
    /// Match the support: the `n`-fold box spans `n(w − 1) + 1 = 2h` texels, `w = (2h − 1)/n + 1`.
    /// Never reads outside the box, but blurs `√n` times less than `variance` (aliases more).
    Support,
}

impl WidthRule {
    /// All rules, in the order they are documented.
    pub const ALL: [WidthRule; 2] = [WidthRule::Variance, WidthRule::Support];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            WidthRule::Variance => "variance",
            WidthRule::Support => "support",
        }
    }
}

impl fmt::Display for WidthRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for WidthRule {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        WidthRule::ALL.into_iter().find(|r| r.name() == s).ok_or_else(|| {
            Error::invalid("width", format!("unknown width rule {s:?}; valid rules: variance, support"))
        })
    }
}

/// Options of [`Repeated`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct RepeatedOptions {
    /// Box widths from the footprint; [`WidthRule::Variance`] by default.
    pub width: WidthRule,
}

/// Filtering by repeated integration: the footprint's axis-aligned bounding rectangle filtered
/// with a B-spline of order `n` (`n` boxes convolved: 1 box, 2 triangle, 3 quadratic), of any
/// size, for `(n + 1)²` table reads.
///
/// Per lookup:
/// 1. the half-widths `(h_u, h_v)` of the bounding box of the pixel's tangent parallelogram
///    ([`Footprint::box_half_widths`]) give integer box widths `w_u, w_v` by the
///    [`WidthRule`];
/// 2. the B-spline's first texel is chosen so its centre is the lattice point nearest to the
///    footprint's centre `(u, v)`: `u0 = ⌊u − n(w_u − 1)/2⌋`. The centre lies on texel centres
///    when `n(w − 1)` is even and on texel edges when it is odd (the parity issue of
///    ALGORITHMS.md §6, "Discrete indexing"); either way it is at most half a texel from `u`,
///    as with point sampling;
/// 3. [`RepeatedIntegral::spline_mean`] sums the `(n+1)²` entries with weights
///    `(−1)^(j+k) C(n, j) C(n, k)` and divides by `(w_u w_v)^n`.
///
/// The result is exactly the discrete B-spline average of the quantized texture, for every wrap
/// mode and any position. Only integer sizes and positions are supported: there is no
/// interpolated (36-read) variant, since bilinear interpolation of an `n ≥ 2` table is not exact
/// (ALGORITHMS.md §6) and the exact form needs all mixed-order tables. So a 1:1 or magnified
/// footprint gets `w = 1`, the nearest texel, and widths change in whole texels.
///
/// Cost: `(n + 1)²` reads (9 for `n = 2`), and `(n−1)(n+2) + 1` multiplies when the box crosses
/// no period seam or clamp/border edge (5 for `n = 2`: the `2`s of `[1, −2, 1]` and the final
/// division), a few more when it does (see [`RepeatedIntegral::spline_sum`]).
#[derive(Clone, Debug)]
pub struct Repeated {
    table: Arc<RepeatedIntegral>,
    options: RepeatedOptions,
}

impl Repeated {
    /// Build the order-`order` table of `texture` and filter with it.
    ///
    /// # Errors
    /// As [`RepeatedIntegral::build`]: `order` outside `1..=4`, a non-finite texel, a period
    /// beyond the exact width, or a table that cannot be allocated.
    pub fn new(texture: &Texture, order: u32, options: &RepeatedOptions) -> Result<Repeated> {
        let table = RepeatedIntegral::build(texture, order, no_progress())?;
        Ok(Repeated::from_table(Arc::new(table), options))
    }

    /// Filter with an already built (possibly shared) table.
    pub fn from_table(table: Arc<RepeatedIntegral>, options: &RepeatedOptions) -> Repeated {
        Repeated { table, options: *options }
    }

    /// The table read.
    pub fn table(&self) -> &Arc<RepeatedIntegral> {
        &self.table
    }

    /// The B-spline order `n`.
    pub fn order(&self) -> u32 {
        self.table.order()
    }

    /// The options.
    pub fn options(&self) -> RepeatedOptions {
        self.options
    }

    /// Bytes of what the filter reads: the table and its layers.
    pub fn structure_bytes(&self) -> usize {
        self.table.memory_bytes()
    }

    /// The B-spline a footprint is filtered with (steps 1 and 2 above).
    ///
    /// Total: a non-finite footprint gives some valid box (width 1 for NaN).
    #[inline]
    pub fn spline_box(&self, fp: &Footprint) -> SplineBox {
        let (h_u, h_v) = fp.box_half_widths();
        let (limit_u, limit_v) = self.table.width_limits();
        let w_u = self.box_width(h_u, limit_u);
        let w_v = self.box_width(h_v, limit_v);
        SplineBox { u0: self.first_texel(fp.u, w_u), v0: self.first_texel(fp.v, w_v), w_u, w_v }
    }

    /// The box width for half-width `h`, rounded and clamped to `1..=limit`.
    #[inline]
    fn box_width(&self, h: f32, limit: u32) -> u32 {
        // f32 is ample: widths are whole texels below 2^21.
        let inverse_order = 1.0 / self.table.order() as f32;
        let w = match self.options.width {
            // The radicand is at least 1 − 1/n ≥ 0 for any h.
            WidthRule::Variance => ((4.0 * h * h - 1.0) * inverse_order + 1.0).sqrt(),
            WidthRule::Support => (2.0 * h - 1.0) * inverse_order + 1.0,
        };
        // Round by truncation of a value clamped to [1, limit] (NaN goes to 1; limit ≤ 2^20
        // is exact in f32).
        (w + 0.5).max(1.0).min(limit as f32) as i32 as u32
    }

    /// `⌊c − n(w − 1)/2⌋`: the first texel of a B-spline of width `w` centred nearest to `c`.
    #[inline]
    #[allow(clippy::manual_clamp)] // `max` then `min` sends NaN to a limit, `clamp` keeps NaN
    fn first_texel(&self, c: f32, w: u32) -> i32 {
        // ±2^30 texels, as `split_coordinate`; NaN goes to the lower limit.
        const LIMIT: f64 = (1u32 << 30) as f64;
        let half_span = 0.5 * f64::from(self.table.order()) * f64::from(w - 1);
        let x = f64::from(c).max(-LIMIT).min(LIMIT) - half_span;
        // Floor by truncation and a correction (|x| < 2^31, so the i32 conversion is exact).
        let t = x as i32;
        if f64::from(t) > x {
            t - 1
        } else {
            t
        }
    }
}

impl Filter for Repeated {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(&self, fp: &Footprint, _: &Pixel<'_, M>, probe: &mut P) -> Rgba {
        let b = self.spline_box(fp);
        self.table.spline_mean(&b, probe)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    use crate::texture::{Image, WrapMode};

    #[test]
    fn widths_follow_the_rule_and_are_clamped() {
        let img = Image::new(64, 32, Vec4::ONE).unwrap();
        let tex = Texture::new(img, WrapMode::default());
        let f = Repeated::new(&tex, 2, &RepeatedOptions::default()).unwrap();
        // Variance: w = √((4h² − 1)/2 + 1); 1:1 gives 1, h = 2 gives √8.5 ≈ 2.9 → 3,
        // h = 4 gives √32.5 ≈ 5.7 → 6.
        assert_eq!(f.box_width(0.5, 64), 1);
        assert_eq!(f.box_width(2.0, 64), 3);
        assert_eq!(f.box_width(4.0, 64), 6);
        assert_eq!(f.box_width(1e9, 64), 64);
        assert_eq!(f.box_width(f32::NAN, 64), 1);
        assert_eq!(f.box_width(f32::INFINITY, 64), 64);
        let s = Repeated::new(&tex, 2, &RepeatedOptions { width: WidthRule::Support }).unwrap();
        assert_eq!(s.box_width(3.5, 64), 4); // (7 − 1)/2 + 1
        assert_eq!(s.box_width(0.5, 64), 1);
    }

    #[test]
    fn the_box_is_centred_within_half_a_texel() {
        let img = Image::new(64, 32, Vec4::ONE).unwrap();
        let tex = Texture::new(img, WrapMode::default());
        for order in 1..=3 {
            let f = Repeated::new(&tex, order, &RepeatedOptions::default()).unwrap();
            for w in 1..6u32 {
                for k in 0..40 {
                    let u = -3.0 + k as f32 * 0.37;
                    let u0 = f.first_texel(u, w);
                    let centre = f64::from(u0) + (f64::from(order) * f64::from(w - 1) + 1.0) / 2.0;
                    assert!((centre - f64::from(u)).abs() <= 0.5 + 1e-9, "n={order} w={w} u={u}");
                }
            }
        }
    }

    #[test]
    fn width_rules_round_trip() {
        for r in WidthRule::ALL {
            assert_eq!(r.to_string().parse::<WidthRule>().unwrap(), r);
        }
        assert!("gauss".parse::<WidthRule>().unwrap_err().to_string().starts_with("width:"));
    }
}
