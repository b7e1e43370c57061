//! Repeated-integration tables (survey, "Prefiltering": Perlin 1985, Heckbert 1986, Ferrari et
//! al. 1986; ALGORITHMS.md §6): the texture summed `n` times along u and `n` times along v, so
//! that an `n`-fold box filter — a B-spline of order `n` — of any integer size over any
//! rectangle costs `(n + 1)²` table entries.

mod axis;
mod build;

use std::fmt;

use glam::Vec4;

use self::axis::{weight, Axis, Window, MAX_LAYERS};
use self::build::Quantizer;
use crate::error::{Error, Result};
use crate::prefilter::Progress;
use crate::probe::Probe;
use crate::texture::{Rgba, Texture, WrapMode};

/// An `n`-fold box in texel indices: the discrete B-spline that is the convolution of `n` boxes
/// of `w_u` ones (along u) and of `n` boxes of `w_v` ones (along v), starting at texel
/// `(u0, v0)`.
///
/// Along u it covers texels `u0 ..= u0 + n·(w_u − 1)` with integer weights that sum to `w_u^n`
/// (`n = 2`: the triangle `1, 2, …, w_u, …, 2, 1`); its centre, in texel coordinates (centres at
/// `+0.5`), is `u0 + (n·(w_u − 1) + 1)/2`. The same along v.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct SplineBox {
    /// First texel column.
    pub u0: i32,
    /// First texel row.
    pub v0: i32,
    /// Width of each of the `n` boxes along u, texels (at least 1).
    pub w_u: u32,
    /// Width of each of the `n` boxes along v, texels (at least 1).
    pub w_v: u32,
}

/// One table entry: the four channels of one integrated value, stored as low and high 64-bit
/// halves (a cache line). Narrow sums read only the low halves, contiguous for SIMD.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C, align(64))]
struct Entry {
    lo: [u64; 4],
    hi: [u64; 4],
}

impl Entry {
    #[inline(always)]
    fn new(value: [i128; 4]) -> Entry {
        Entry { lo: value.map(|x| x as u64), hi: value.map(|x| (x >> 64) as u64) }
    }

    #[inline(always)]
    fn value(&self) -> [i128; 4] {
        std::array::from_fn(|c| (i128::from(self.hi[c] as i64) << 64) | i128::from(self.lo[c]))
    }
}

/// The texture integrated `n` times along u and `n` times along v, exactly, for every wrap mode
/// (ALGORITHMS.md §6).
///
/// # What is stored
/// Texels are quantized per channel to integers `q = round((f − o)/s)`, with the offset `o` the
/// channel's mid-range (the border colour when an axis has [`Wrap::Border`], so that the
/// texture minus it is zero outside) and `s` a power of two chosen from `max |f − o|` so that
/// `|q| ≤ 2^b`, with `b` bits of fixed point ([`RepeatedIntegral::fixed_point_bits`]) as many as
/// the table's i128 headroom allows (see "Precision"): the quantization error is at most
/// `s/2 ≤ 2^-b·max |f − o|` — `2^-b` of the channel's range relative to its offset — plus the
/// f64 rounding of `f − o` (`2^-53·|f − o|`, which is why `b ≤ 53`). A constant texture is
/// stored exactly.
///
/// The table holds `T(x, y) = I_{n,n}(x, y)` for `0 ≤ x ≤ W`, `0 ≤ y ≤ H`: the `n`-fold
/// exclusive prefix sums of `q` along both axes (`I(0, ·) = I(·, 0) = 0`). Beside it, `n + 2`
/// *layers* per axis — the lower-order integrals at the far edge, `I_{n−l}(W)` for `l < n`, and
/// the edge texels `q(W−1)` and `q(0)` — as extra columns and rows, integrated along the other
/// axis like any column. With them the table gives the `n`-fold integral of the
/// *wrap-extended* texture at every integer position ([`RepeatedIntegral::entry`]), exactly:
/// - repeat: a shift by whole periods adds a polynomial in the position whose coefficients are
///   the layers (the periodic formula of ALGORITHMS.md §5, generalized to order `n`), so one
///   period of table answers every position, with no padding and no mean subtraction (which
///   would make rows periodic but leave the row means, a function of v, with a trend);
/// - mirror: the reflected half is the `n`-fold *suffix* sum, which the same table and layers
///   give by a reflection identity, so mirror costs no more memory than repeat;
/// - clamp and border: closed forms past the edges (a constant edge texel, or zero), again
///   polynomials in the layers, so no padding by the filter radius either.
///
/// The formulas are derived in the `axis` submodule and checked there against direct sums. The
/// layers add `(n + 2)·(W + H + n + 4)` entries, so memory is 64 bytes per texel (four i128
/// channels), 4× a float RGBA texture: inside the survey's 2–6× for order 2.
///
/// # Precision
/// Every operation (building, the wrap formulas, the weighted sums) is a ring operation on
/// integers, done in wrapping (mod 2^128) i128 arithmetic. The `n`-th difference of the table
/// with steps `w_u, w_v` is the `n`-fold box sum `S = Σ K_u(i)·K_v(j)·q(i, j)` of the extended
/// texture (ALGORITHMS.md §6, principle), an integer with `|S| ≤ 2^b·(w_u·w_v)^n` because the
/// weights are non-negative and sum to `w_u^n·w_v^n`. So the wrapped result is `S` exactly
/// whenever `2^b·(w_u·w_v)^n < 2^127`, whatever the texture's size and however large the
/// intermediate entries grow (they may wrap: the survey's "more than 32 bits" becomes "the
/// true final sum fits").
///
/// Box widths are clamped to `1..=` the limits `L_u, L_v` ([`RepeatedIntegral::width_limits`]):
/// the period on repeat and mirror axes (a box as wide as the period gives the exact mean, and a
/// texture whose period exceeds [`RepeatedIntegral::max_box_width`] is rejected) and
/// [`RepeatedIntegral::max_box_width`] on clamp and border axes. The table then takes the
/// largest `b` with `2^b·(L_u·L_v)^n < 2^126` (a bit of margin), capped at 53 (the f64
/// quantization gains nothing beyond) and at least 24, for which the old bound
/// `2^24·(L_u·L_v)^n ≤ 2^126 < 2^127` holds for every order since
/// [`RepeatedIntegral::max_box_width`] was chosen for it. So every box is summed exactly and
/// the quantization error is `2^-b` of the channel's range. For a 2048² texture: `b = 53` at
/// orders 2 and 3 with repeat or mirror on both axes (mirror, order 3: `2^53·(4096²)^3 =
/// 2^125`), and at order 2 with one of them clamp or border; at order 3 with one axis clamp or
/// border, 41 (the other repeat) or 38 (mirror); with clamp or border on both axes, `b = 45` at
/// order 2 (`2^45·(2^20·2^20)^2 = 2^125`) and 24 at order 3 (`w ≤ 2^17`: `2^24·2^102 = 2^126`,
/// the price of boxes that wide; a period bounds the widths, so repeat and mirror get more).
/// Order 1 always takes 53 bits, order 4 at least 29.
///
/// Boxes small enough that `2^b·(w_u·w_v)^n < 2^63` are summed on the low 64 bits of the
/// entries alone, exact by the same argument (reduction mod 2^64 is a ring homomorphism).
///
/// [`Wrap::Border`]: crate::texture::Wrap::Border
#[derive(Clone, PartialEq)]
pub struct RepeatedIntegral {
    order: u32,
    width: u32,
    height: u32,
    wrap: WrapMode,
    axes: [Axis; 2],
    /// The widest box per axis (see "Precision").
    limits: [u32; 2],
    /// Bits of fixed point `b`: `|q| ≤ 2^b` (see "Precision").
    bits: u32,
    /// The largest box area `w_u·w_v` whose sum fits an i64 (`2^b·area^n < 2^63`): such
    /// boxes are summed in 64-bit arithmetic on the entries' low halves, which is exact for
    /// the same reason (reduction mod 2^64 is a ring homomorphism).
    narrow_area: u64,
    /// Entries per stored row: `W + 1` table columns, then `n + 2` layer columns.
    stride: usize,
    /// `H + 1` table rows, then `n + 2` layer rows.
    entries: Vec<Entry>,
    offset: [f64; 4],
    step: [f64; 4],
}

impl RepeatedIntegral {
    /// The highest order taken (1: box, 2: triangle, 3: quadratic, 4: cubic B-spline). Higher
    /// orders would need wider integers for useful box sizes.
    pub const MAX_ORDER: u32 = axis::MAX_ORDER as u32;

    /// The fewest bits of fixed point a table takes (clamp or border on both axes at order 3).
    pub const MIN_FIXED_POINT_BITS: u32 = 24;

    /// The most bits of fixed point a table takes: the quantization is done in f64, whose
    /// rounding of `f − o` (2^-53) more bits would not improve on.
    pub const MAX_FIXED_POINT_BITS: u32 = 53;

    /// The widest box (texels per axis) an order-`order` table sums exactly: 2^20 for orders 1
    /// and 2, 2^17 for order 3, 2^12 for order 4.
    ///
    /// The bound is `2^24·(w_u·w_v)^n < 2^127` with the fewest fixed-point bits (see
    /// "Precision" on the type); tables with narrower limits take more bits. Orders 1–3 cover
    /// the period of every texture texmap accepts (a mirrored 65 535-texel axis has period
    /// 131 070 < 2^17); order 4 rejects repeat axes longer than 4096 texels and mirror axes
    /// longer than 2048.
    pub const fn max_box_width(order: u32) -> u32 {
        match order {
            0..=2 => 1 << 20,
            3 => 1 << 17,
            _ => 1 << 12,
        }
    }

    /// The bits of fixed point `b` of an order-`order` table whose boxes are at most
    /// `limits = (L_u, L_v)` texels wide: the largest `b` with `2^b·(L_u·L_v)^n < 2^126`, within
    /// [`RepeatedIntegral::MIN_FIXED_POINT_BITS`]`..=`[`RepeatedIntegral::MAX_FIXED_POINT_BITS`].
    /// With limits up to [`RepeatedIntegral::max_box_width`], every box sum then fits an i128.
    pub fn fixed_point_bits_for(order: u32, limits: (u32, u32)) -> u32 {
        let area = u128::from(limits.0.max(1)) * u128::from(limits.1.max(1));
        // (L_u·L_v)^n, saturating (only for limits past max_box_width).
        let power = area.checked_pow(order.max(1)).unwrap_or(u128::MAX);
        // 2^b·p < 2^126 ⟺ b ≤ 125 − ⌊log2 p⌋ = leading_zeros(p) − 2.
        let bits = power.leading_zeros().saturating_sub(2);
        bits.clamp(Self::MIN_FIXED_POINT_BITS, Self::MAX_FIXED_POINT_BITS)
    }

    /// Integrate `texture` `order` times along each axis, rows then column bands in parallel
    /// (rayon); `progress` hears the fraction done about once per 1/64 of the work.
    ///
    /// The result does not depend on the thread count (integer arithmetic).
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming
    /// - `order` when it is 0 or above [`RepeatedIntegral::MAX_ORDER`];
    /// - `texture` when a texel is not finite, when a repeat or mirror axis's period exceeds
    ///   [`RepeatedIntegral::max_box_width`] for `order`, or when the table cannot be allocated;
    /// - `border` when an axis has [`Wrap::Border`](crate::texture::Wrap::Border) and the
    ///   border colour is not finite.
    pub fn build(texture: &Texture, order: u32, progress: Progress<'_>) -> Result<RepeatedIntegral> {
        if !(1..=Self::MAX_ORDER).contains(&order) {
            return Err(Error::invalid(
                "order",
                format!(
                    "{order} is not supported: repeated integration takes orders 1 to {} \
                     (1 is the summed-area table; 0 would be point sampling)",
                    Self::MAX_ORDER
                ),
            ));
        }
        let (width, height) = (texture.width(), texture.height());
        let wrap = *texture.wrap();
        let axes = [Axis::new(wrap.s, width, order), Axis::new(wrap.t, height, order)];
        let widest = Self::max_box_width(order);
        for (axis, mode, size, side) in
            [(&axes[0], wrap.s, width, "width"), (&axes[1], wrap.t, height, "height")]
        {
            if let Some(period) = axis.period().filter(|&p| p > widest) {
                return Err(Error::invalid(
                    "texture",
                    format!(
                        "{side} {size} with {mode} wrap has period {period}, but an order-{order} \
                         table sums boxes of at most {widest} texels exactly, and a box as wide as \
                         the period is needed for the mean; use order 3 or less, or a smaller texture"
                    ),
                ));
            }
        }
        let limits = [axes[0].period().unwrap_or(widest), axes[1].period().unwrap_or(widest)];
        let bits = Self::fixed_point_bits_for(order, (limits[0], limits[1]));
        let quant = Quantizer::for_texture(texture, bits)?;

        // W + 1 table columns and n + 2 layer columns per row (H + 1 + n + 2 rows).
        let n = order as usize;
        let stride = width as usize + 1 + n + 2;
        let entries = build::integrate(texture.image(), &quant, n, stride, progress)?;

        // The largest area with 2^b·area^n < 2^63, i.e. area^n < 2^(63 − b), by bisection (0 when
        // even area 1 does not qualify, which b ≤ 53 rules out).
        let narrow_bound = 1u128 << (63 - bits);
        let (mut narrow_area, mut above) = (1u64, 1u64 << 40);
        while above - narrow_area > 1 {
            let mid = (narrow_area + above) / 2;
            if u128::from(mid).checked_pow(order).is_some_and(|p| p < narrow_bound) {
                narrow_area = mid;
            } else {
                above = mid;
            }
        }
        Ok(RepeatedIntegral {
            order,
            width,
            height,
            wrap,
            axes,
            limits,
            bits,
            narrow_area,
            stride,
            entries,
            offset: quant.offset,
            step: quant.step,
        })
    }

    /// The order `n`: the number of integrations per axis.
    #[inline]
    pub fn order(&self) -> u32 {
        self.order
    }

    /// Width of the texture, texels.
    #[inline]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height of the texture, texels.
    #[inline]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texture's wrap modes (and border colour).
    #[inline]
    pub fn wrap(&self) -> &WrapMode {
        &self.wrap
    }

    /// The widest box `(w_u, w_v)` summed exactly: the period on repeat and mirror axes,
    /// [`RepeatedIntegral::max_box_width`] on clamp and border axes. Wider boxes are clamped.
    #[inline]
    pub fn width_limits(&self) -> (u32, u32) {
        (self.limits[0], self.limits[1])
    }

    /// The bits of fixed point `b` ([`RepeatedIntegral::fixed_point_bits_for`] of the order and
    /// [`RepeatedIntegral::width_limits`]): quantized texels are integers `|q| ≤ 2^b`, within
    /// `2^-b` of each channel's range.
    #[inline]
    pub fn fixed_point_bits(&self) -> u32 {
        self.bits
    }

    /// The fixed point of the entries: texel value `= offset + q·step` per channel (RGBA).
    pub fn fixed_point(&self) -> ([f64; 4], [f64; 4]) {
        (self.offset, self.step)
    }

    /// Bytes of the table and its layers.
    pub fn memory_bytes(&self) -> usize {
        self.entries.len() * std::mem::size_of::<Entry>()
    }

    /// The `n`-fold integral of the wrap-extended, quantized texture at integer position
    /// `(x, y)`: `I(x, y) = Σ_{i<x} Σ_{j<y} C(x−1−i, n−1)·C(y−1−j, n−1)·q(i, j)` (sums running
    /// backwards for negative positions), mod 2^128. Reports one read to `probe`.
    ///
    /// Inside `0..=W × 0..=H` it is one stored entry; elsewhere the wrap formulas add layer
    /// terms (counted as multiplies).
    pub fn entry<P: Probe>(&self, x: i32, y: i32, probe: &mut P) -> [i128; 4] {
        probe.texel_reads(1);
        let (ru, rv) = (self.axes[0].read(i64::from(x)), self.axes[1].read(i64::from(y)));
        let (cols, rows) = (self.width as usize + 1, self.height as usize + 1);
        let mut acc = [0i128; 4];
        let mut multiplies = 0;
        let sign = i128::from(ru.sign) * i128::from(rv.sign);
        if sign != 0 {
            mac(&mut acc, &self.at(rv.index as usize, ru.index as usize), sign);
        }
        for m in 0..MAX_LAYERS {
            let p = rv.layers[m].wrapping_mul(i128::from(ru.sign));
            if p != 0 {
                mac(&mut acc, &self.at(rows + m, ru.index as usize), p);
                multiplies += 1;
            }
        }
        for l in 0..MAX_LAYERS {
            let p = ru.layers[l].wrapping_mul(i128::from(rv.sign));
            if p != 0 {
                mac(&mut acc, &self.at(rv.index as usize, cols + l), p);
                multiplies += 1;
            }
            for m in 0..MAX_LAYERS {
                let p = ru.layers[l].wrapping_mul(rv.layers[m]);
                if p != 0 {
                    mac(&mut acc, &self.at(rows + m, cols + l), p);
                    multiplies += 1;
                }
            }
        }
        probe.multiplies(multiplies);
        acc
    }

    /// The `n`-fold box sum `Σ K_u(i)·K_v(j)·q(i, j)` over `b` in the fixed point, from the
    /// `(n+1)²` entries `I(u0 + j·w_u, v0 + k·w_v)` weighted `(−1)^(j+k) C(n, j) C(n, k)`.
    ///
    /// Widths are clamped to `1..=` [`RepeatedIntegral::width_limits`]. Reports `(n+1)²` reads:
    /// entries of `I`, each one stored entry unless the box crosses a period seam or a
    /// clamp/border edge, where it is assembled from the layers (as [`Texture::fetch`] counts a
    /// border texel as a read). Reports one multiply per weight other than ±1, and one per layer
    /// value scaled by its coefficient, so the extra work at seams shows there.
    #[inline]
    pub fn spline_sum<P: Probe>(&self, b: &SplineBox, probe: &mut P) -> [i128; 4] {
        match self.sum_any(b, probe) {
            Sum::Narrow(s) => s.map(i128::from),
            Sum::Wide(s) => s,
        }
    }

    /// The weighted mean of the texture under the B-spline `b`: [`RepeatedIntegral::spline_sum`]
    /// divided by `(w_u·w_v)^n`, back in premultiplied linear RGBA (one more multiply).
    #[inline]
    pub fn spline_mean<P: Probe>(&self, b: &SplineBox, probe: &mut P) -> Rgba {
        let sum = self.sum_any(b, probe);
        probe.multiplies(1);
        let (w_u, w_v) = self.clamp_widths(b);
        let area = f64::from(w_u) * f64::from(w_v);
        let mut norm = area;
        for _ in 1..self.order {
            norm *= area;
        }
        let inverse = 1.0 / norm;
        let sum: [f64; 4] = match sum {
            Sum::Narrow(s) => s.map(|x| x as f64),
            // Correctly rounded (a library call, on the rare wide path).
            Sum::Wide(s) => s.map(|x| x as f64),
        };
        let channel = |c: usize| (self.offset[c] + sum[c] * (self.step[c] * inverse)) as f32;
        Vec4::new(channel(0), channel(1), channel(2), channel(3))
    }

    /// Entry `(row, column)` of the stored array (table rows and columns first, then layers).
    #[inline(always)]
    fn at(&self, row: usize, column: usize) -> [i128; 4] {
        self.entries[row * self.stride + column].value()
    }

    /// The box widths, clamped to `1..=` the limits.
    #[inline(always)]
    fn clamp_widths(&self, b: &SplineBox) -> (u32, u32) {
        (b.w_u.max(1).min(self.limits[0]), b.w_v.max(1).min(self.limits[1]))
    }

    /// [`RepeatedIntegral::spline_sum`], dispatched on the order.
    #[inline(always)]
    fn sum_any<P: Probe>(&self, b: &SplineBox, probe: &mut P) -> Sum {
        match self.order {
            1 => self.sum::<2, P>(b, probe),
            2 => self.sum::<3, P>(b, probe),
            3 => self.sum::<4, P>(b, probe),
            _ => self.sum::<5, P>(b, probe),
        }
    }

    /// [`RepeatedIntegral::spline_sum`] for order `R − 1`.
    #[inline(always)]
    fn sum<const R: usize, P: Probe>(&self, b: &SplineBox, probe: &mut P) -> Sum {
        let (w_u, w_v) = self.clamp_widths(b);
        let (w_u, w_v) = (i64::from(w_u), i64::from(w_v));
        let (u0, v0) = (i64::from(b.u0), i64::from(b.v0));
        probe.texel_reads((R * R) as u32);
        let n = R as i64 - 1;
        let narrow = (w_u * w_v) as u64 <= self.narrow_area;
        let (Some(iu), Some(iv)) =
            (self.axes[0].stored_window(u0, w_u, n), self.axes[1].stored_window(v0, w_v, n))
        else {
            return self.sum_general::<R, P>(u0, w_u, v0, w_v, narrow, probe);
        };
        // The common case: stored entries only, in 64 bits when the sum fits, else in 128.
        // Weights other than ±1: n − 1 per row and n − 1 along v.
        probe.multiplies(((R - 2) * (R + 1)) as u32);
        let (iu, iv) = (iu as usize, iv as usize);
        let (w_u, w_v) = (w_u as usize, w_v as usize);
        if narrow {
            Sum::Narrow(self.sum_stored::<R, u64>(iu, w_u, iv, w_v).map(|a| a as i64))
        } else {
            Sum::Wide(self.sum_stored::<R, i128>(iu, w_u, iv, w_v))
        }
    }

    /// `Σ_k Σ_j weight(j)·weight(k)·entry(iv + k·w_v, iu + j·w_u)` over stored entries, in the
    /// ring `L`. The weights are constants here (R is), so their multiplies become shifts and
    /// adds.
    #[inline(always)]
    fn sum_stored<const R: usize, L: Lane>(&self, iu: usize, w_u: usize, iv: usize, w_v: usize) -> [L; 4] {
        let mut acc = [L::ZERO; 4];
        for k in 0..R {
            let base = (iv + k * w_v) * self.stride + iu;
            let row = &self.entries[base..base + (R - 1) * w_u + 1];
            let mut along_u = [L::ZERO; 4];
            for j in 0..R {
                L::mac(&mut along_u, &L::load(&row[j * w_u]), L::from_i128(i128::from(weight::<R>(j))));
            }
            L::mac(&mut acc, &along_u, L::from_i128(i128::from(weight::<R>(k))));
        }
        acc
    }

    /// The general sum, with the layer terms of reads across a seam or past an edge: in 64 bits
    /// when `narrow`, else in 128.
    #[inline(never)]
    #[cold]
    fn sum_general<const R: usize, P: Probe>(
        &self,
        u0: i64,
        w_u: i64,
        v0: i64,
        w_v: i64,
        narrow: bool,
        probe: &mut P,
    ) -> Sum {
        let wu: Window<R> = self.axes[0].window(u0, w_u);
        let wv: Window<R> = self.axes[1].window(v0, w_v);
        if narrow {
            Sum::Narrow(self.sum_layers::<R, P, u64>(&wu, &wv, probe).map(|a| a as i64))
        } else {
            Sum::Wide(self.sum_layers::<R, P, i128>(&wu, &wv, probe))
        }
    }

    /// `Σ coefficient·entry` over the windows' stored reads and layer terms, in the ring `L`.
    #[inline(always)]
    fn sum_layers<const R: usize, P: Probe, L: Lane>(
        &self,
        wu: &Window<R>,
        wv: &Window<R>,
        probe: &mut P,
    ) -> [L; 4] {
        let (cols, rows) = (self.width as usize + 1, self.height as usize + 1);
        let coef = |w: &Window<R>, k: usize| weight::<R>(k) * i64::from(w.sign[k]);
        let mut multiplies = 0u32;
        let mut acc = [L::ZERO; 4];

        // Table × table: the n-th difference along u in each of the n + 1 rows, then along v.
        for k in 0..R {
            let c = coef(wv, k);
            if c != 0 {
                let along_u = self.difference_u::<R, L>(wu, wv.index[k] as usize, &mut multiplies);
                L::mac(&mut acc, &along_u, L::from_i128(i128::from(c)));
                multiplies += u32::from(c.abs() != 1);
            }
        }
        // Layers: reads across a seam or past an edge, as polynomial terms in the layers.
        if wv.has_layers {
            for (m, &p) in wv.layers.iter().enumerate() {
                if p != 0 {
                    let along_u = self.difference_u::<R, L>(wu, rows + m, &mut multiplies);
                    L::mac(&mut acc, &along_u, L::from_i128(p));
                    multiplies += 1;
                }
            }
        }
        if wu.has_layers {
            for (l, &p) in wu.layers.iter().enumerate() {
                if p == 0 {
                    continue;
                }
                let mut along_v = [L::ZERO; 4];
                for k in 0..R {
                    let c = coef(wv, k);
                    if c != 0 {
                        let e = L::load(&self.entries[wv.index[k] as usize * self.stride + cols + l]);
                        L::mac(&mut along_v, &e, L::from_i128(i128::from(c)));
                        multiplies += u32::from(c.abs() != 1);
                    }
                }
                L::mac(&mut acc, &along_v, L::from_i128(p));
                multiplies += 1;
                if wv.has_layers {
                    for (m, &pv) in wv.layers.iter().enumerate() {
                        let p = p.wrapping_mul(pv);
                        if p != 0 {
                            let e = L::load(&self.entries[(rows + m) * self.stride + cols + l]);
                            L::mac(&mut acc, &e, L::from_i128(p));
                            multiplies += 1;
                        }
                    }
                }
            }
        }
        probe.multiplies(multiplies);
        acc
    }

    /// `Σ_j weight(j)·sign[j]·entry(row, index[j])`: one row's `n`-th difference along u.
    #[inline(always)]
    fn difference_u<const R: usize, L: Lane>(
        &self,
        wu: &Window<R>,
        row: usize,
        multiplies: &mut u32,
    ) -> [L; 4] {
        let base = row * self.stride;
        let row = &self.entries[base..base + self.stride];
        let mut sum = [L::ZERO; 4];
        for j in 0..R {
            let c = weight::<R>(j) * i64::from(wu.sign[j]);
            if c != 0 {
                L::mac(&mut sum, &L::load(&row[wu.index[j] as usize]), L::from_i128(i128::from(c)));
                *multiplies += u32::from(c.abs() != 1);
            }
        }
        sum
    }
}

/// An `n`-fold box sum: in 64 bits when it fits, else 128.
enum Sum {
    Narrow([i64; 4]),
    Wide([i128; 4]),
}

impl fmt::Debug for RepeatedIntegral {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("RepeatedIntegral")
            .field("order", &self.order)
            .field("size", &format_args!("{}×{}", self.width, self.height))
            .field("wrap", &self.wrap)
            .field("memory_bytes", &self.memory_bytes())
            .finish()
    }
}

/// The ring a sum is computed in: the integers mod 2^64 (narrow sums) or mod 2^128.
trait Lane: Copy {
    const ZERO: Self;
    /// The entry's four channels, reduced into the ring.
    fn load(e: &Entry) -> [Self; 4];
    /// `x` reduced into the ring.
    fn from_i128(x: i128) -> Self;
    /// `acc += k·e`, per channel.
    fn mac(acc: &mut [Self; 4], e: &[Self; 4], k: Self);
}

impl Lane for u64 {
    const ZERO: u64 = 0;

    #[inline(always)]
    fn load(e: &Entry) -> [u64; 4] {
        e.lo
    }

    #[inline(always)]
    fn from_i128(x: i128) -> u64 {
        x as u64
    }

    #[inline(always)]
    fn mac(acc: &mut [u64; 4], e: &[u64; 4], k: u64) {
        for (a, e) in acc.iter_mut().zip(e) {
            *a = a.wrapping_add(e.wrapping_mul(k));
        }
    }
}

impl Lane for i128 {
    const ZERO: i128 = 0;

    #[inline(always)]
    fn load(e: &Entry) -> [i128; 4] {
        e.value()
    }

    #[inline(always)]
    fn from_i128(x: i128) -> i128 {
        x
    }

    #[inline(always)]
    fn mac(acc: &mut [i128; 4], e: &[i128; 4], k: i128) {
        mac(acc, e, k);
    }
}

/// `acc += k·e`, per channel, wrapping.
#[inline(always)]
fn mac(acc: &mut [i128; 4], e: &[i128; 4], k: i128) {
    for (a, e) in acc.iter_mut().zip(e) {
        *a = a.wrapping_add(e.wrapping_mul(k));
    }
}

#[cfg(test)]
mod tests;
