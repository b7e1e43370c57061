//! The fixed-point summed-area table behind [`super::SummedAreaTable`] and
//! [`super::SummedSquaresTable`]: its parallel build and the evaluation of a rectangle's
//! integral from table entries (ALGORITHMS.md §5): `i64` fixed-point entries, combined in
//! exact integer arithmetic before any conversion to f64. The precision argument is on
//! [`super::SummedAreaTable`].

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::prefilter::sat::{RectOperator, TexelRect};
use crate::prefilter::sat_wrap::{index, split, AxisOperator, AxisSpan, WrapAxis, MAX_ENDS};
use crate::prefilter::Progress;
use crate::probe::Probe;
use crate::texture::{Image, Rgba, WrapMode};

/// A fixed-point summed-area table of `C` channels (the shared machinery of both tables).
pub(super) struct Table<const C: usize> {
    pub(super) width: u32,
    pub(super) height: u32,
    /// Entries per table row: `width + 1`.
    pub(super) stride: usize,
    /// `(width + 1) × (height + 1)` entries, row-major; row 0 and column 0 are zero. Each is a
    /// sum of quantized texels, below 2^63 in magnitude: exact in i64.
    pub(super) entries: Vec<[i64; C]>,
    /// Texture units per fixed-point unit, per channel: `2^-k_c`.
    pub(super) inv_scale: [f64; C],
    pub(super) s: WrapAxis,
    pub(super) t: WrapAxis,
}

/// The fewest texture rows per rayon task in the first two passes; tasks grow so that a build
/// makes about 64 of them (and as many progress reports).
const MIN_ROWS_PER_TASK: usize = 16;

impl<const C: usize> Table<C> {
    /// Build the table of `value(texel)` (ALGORITHMS.md §5): row prefix sums in parallel over
    /// rows, then column prefix sums in parallel over bands of columns, in exact `i64`
    /// arithmetic, reporting progress from `lo` to `hi`.
    pub(super) fn build(
        image: &Image,
        wrap: &WrapMode,
        value: impl Fn(Rgba) -> [f64; C] + Sync,
        progress: Progress<'_>,
        (lo, hi): (f32, f32),
    ) -> Result<Self> {
        let (w, h) = (image.width() as usize, image.height() as usize);
        let report = |fraction: f32| progress(lo + (hi - lo) * fraction.clamp(0.0, 1.0));
        let rows_per_task = (h / 64).max(MIN_ROWS_PER_TASK);

        // Scale: the largest power of two for which no partial sum can exceed 2^63 (see
        // `SummedAreaTable`'s precision note).
        let (max, finite) = image
            .texels()
            .par_chunks(w * rows_per_task)
            .map(|chunk| {
                chunk.iter().fold(([0f64; C], true), |(mut m, mut ok), &t| {
                    let v = value(t);
                    for c in 0..C {
                        // Branch-free; NaN and ±∞ fail `a <= MAX` and are caught by `ok`.
                        let a = v[c].abs();
                        ok &= a <= f64::MAX;
                        m[c] = if a > m[c] { a } else { m[c] };
                    }
                    (m, ok)
                })
            })
            .reduce(|| ([0f64; C], true), |(a, x), (b, y)| (std::array::from_fn(|c| a[c].max(b[c])), x && y));
        if !finite {
            let k = image.texels().iter().position(|&t| !value(t).iter().all(|v| v.is_finite())).unwrap_or(0);
            return Err(Error::invalid(
                "texture",
                format!(
                    "texel ({}, {}) is {:?}: a summed-area table needs finite texels",
                    k % w,
                    k / w,
                    image.texels()[k]
                ),
            ));
        }
        let exponents: [i32; C] = std::array::from_fn(|c| scale_exponent(max[c], w * h));
        let scale: [f64; C] = std::array::from_fn(|c| 2f64.powi(exponents[c]));
        let inv_scale: [f64; C] = std::array::from_fn(|c| 2f64.powi(-exponents[c]));
        report(0.2);

        // Row pass: table row j + 1 holds the prefix sums of texture row j.
        let stride = w + 1;
        let mut entries = vec![[0i64; C]; stride * (h + 1)];
        let done = AtomicUsize::new(0);
        entries[stride..].par_chunks_mut(stride * rows_per_task).enumerate().for_each(|(task, rows)| {
            for (r, row) in rows.chunks_mut(stride).enumerate() {
                let j = (task * rows_per_task + r) as u32;
                let mut acc = [0i64; C];
                for (out, &t) in row[1..].iter_mut().zip(image.row(j)) {
                    let v = value(t);
                    for c in 0..C {
                        // Below 2^63 by the choice of scale: exact (wrapping only to skip
                        // the overflow checks of debug builds).
                        acc[c] = acc[c].wrapping_add(quantize(v[c], scale[c]));
                    }
                    *out = acc;
                }
            }
            let n = done.fetch_add(rows.len() / stride, Ordering::Relaxed) + rows.len() / stride;
            report(0.2 + 0.4 * n as f32 / h as f32);
        });

        // Column pass: bands of columns, each running down all rows.
        let threads = rayon::current_num_threads().max(1);
        let band = stride.div_ceil(4 * threads).max(64);
        let n_bands = stride.div_ceil(band);
        let mut bands: Vec<Vec<&mut [[i64; C]]>> = (0..n_bands).map(|_| Vec::with_capacity(h + 1)).collect();
        for row in entries.chunks_mut(stride) {
            for (b, piece) in row.chunks_mut(band).enumerate() {
                bands[b].push(piece);
            }
        }
        let done = AtomicUsize::new(0);
        bands.into_par_iter().for_each(|mut rows| {
            for j in 1..rows.len() {
                let (above, below) = rows.split_at_mut(j);
                for (out, up) in below[0].iter_mut().zip(above[j - 1].iter()) {
                    for c in 0..C {
                        out[c] = out[c].wrapping_add(up[c]);
                    }
                }
            }
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            report(0.6 + 0.4 * n as f32 / n_bands as f32);
        });

        Ok(Self {
            width: w as u32,
            height: h as u32,
            stride,
            entries,
            inv_scale,
            s: WrapAxis::new(wrap.s, w as u32),
            t: WrapAxis::new(wrap.t, h as u32),
        })
    }

    /// The one table accessor: entry `(k, l)` (`k ≤ width`, `l ≤ height`) in fixed point;
    /// reports one read to `probe`.
    #[inline(always)]
    pub(super) fn read<P: Probe>(&self, k: u32, l: u32, probe: &mut P) -> [i64; C] {
        probe.texel_reads(1);
        self.entries[l as usize * self.stride + k as usize]
    }

    pub(super) fn memory_bytes(&self) -> usize {
        self.entries.len() * std::mem::size_of::<[i64; C]>()
    }

    /// `weight ×` the integral of the wrap-extended texture over `op`, without the border
    /// term, in texture units.
    #[inline(always)]
    pub(super) fn sum<P: Probe>(&self, op: &RectOperator, weight: f64, probe: &mut P) -> [f64; C] {
        debug_assert_eq!(op.size, (self.width, self.height), "operator from a table of another size");
        match (op.s, op.t) {
            (AxisSpan::Interior(a0, a1), AxisSpan::Interior(b0, b1)) => {
                self.interior((a0, a1), (b0, b1), (false, false), weight, probe)
            }
            (s, t) => {
                let acc = self.general(&self.s.span_operator(&s), &self.t.span_operator(&t), probe);
                probe.multiplies(1);
                std::array::from_fn(|c| acc[c] * (self.inv_scale[c] * weight))
            }
        }
    }

    /// `weight ×` the integral over `rect` (`1/area` instead when `mean`; zero for an empty
    /// rectangle), `border` where a border axis leaves the texture; `whole` flags axes whose
    /// corners are known to be integers. The interior case first, inline; the rest out of line.
    #[inline(always)]
    pub(super) fn rect_sum<P: Probe>(
        &self,
        rect: &TexelRect,
        whole: (bool, bool),
        mean: bool,
        border: &[f64; C],
        probe: &mut P,
    ) -> [f64; C] {
        let (u0, u1, v0, v1) = rect.sanitized();
        let area = (u1 - u0) * (v1 - v0);
        let weight = if mean {
            // Also catches NaN.
            if area.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return [0.0; C];
            }
            1.0 / area
        } else {
            1.0
        };
        if let (Some(a), Some(b)) = (self.s.interior(u0, u1), self.t.interior(v0, v1)) {
            return self.interior(a, b, whole, weight, probe);
        }
        self.general_rect(rect, weight, border, probe)
    }

    #[inline(never)]
    fn general_rect<P: Probe>(
        &self,
        rect: &TexelRect,
        weight: f64,
        border: &[f64; C],
        probe: &mut P,
    ) -> [f64; C] {
        let op = RectOperator::new(&self.s, &self.t, rect);
        let mut sum = self.sum(&op, weight, probe);
        if op.outside > 0.0 {
            probe.multiplies(1);
            for (s, b) in sum.iter_mut().zip(border) {
                *s += b * (op.outside * weight);
            }
        }
        sum
    }

    /// `weight ×` the integral over `[a0, a1] × [b0, b1]`, inside the table on both axes;
    /// `whole` flags axes whose corners are known to be integers.
    #[inline(always)]
    fn interior<P: Probe>(
        &self,
        (a0, a1): (f64, f64),
        (b0, b1): (f64, f64),
        whole: (bool, bool),
        weight: f64,
        probe: &mut P,
    ) -> [f64; C] {
        let s = Corners::new(a0, a1, self.width, whole.0);
        let t = Corners::new(b0, b1, self.height, whole.1);
        let acc = match (s, t) {
            (Corners::Two(ks, ws), Corners::Two(kt, wt)) => self.corners(ks, ws, kt, wt, probe),
            (Corners::Two(ks, ws), Corners::Four(kt, wt)) => self.corners(ks, ws, kt, wt, probe),
            (Corners::Four(ks, ws), Corners::Two(kt, wt)) => self.corners(ks, ws, kt, wt, probe),
            (Corners::Four(ks, ws), Corners::Four(kt, wt)) => self.corners(ks, ws, kt, wt, probe),
        };
        // One multiply: the fixed-point scale and the caller's weight (1/area for a mean).
        probe.multiplies(1);
        std::array::from_fn(|c| acc[c] * (self.inv_scale[c] * weight))
    }

    /// An interior rectangle: `Σ α_a β_b E(k_a, l_b)` with `Σα = Σβ = 0`, evaluated as
    /// `Σ α_a β_b G(a, b)` where `G(a, b) = (E(a, b) − E(0, b)) − (E(a, 0) − E(0, 0))` is the
    /// integer box sum from the first corner, computed exactly in `i64` (every intermediate is
    /// itself a sum of quantized texels, below 2^63) and only then converted to f64: small and
    /// exact however far the box lies from the origin. Reads `NS × NT` entries, one conversion
    /// per channel and one multiply per `G` term.
    #[inline(always)]
    fn corners<const NS: usize, const NT: usize, P: Probe>(
        &self,
        ks: [u32; NS],
        ws: [f64; NS],
        kt: [u32; NT],
        wt: [f64; NT],
        probe: &mut P,
    ) -> [f64; C] {
        // Row by row: the strips `E(a, b) − E(0, b)` of the first row, then each later row's
        // strips minus those.
        let row = |l: u32, probe: &mut P| -> [[i64; C]; NS] {
            let e: [[i64; C]; NS] = std::array::from_fn(|a| self.read(ks[a], l, probe));
            std::array::from_fn(|a| std::array::from_fn(|c| e[a][c].wrapping_sub(e[0][c])))
        };
        let top = row(kt[0], probe);
        let mut acc = [0f64; C];
        for b in 1..NT {
            let strips = row(kt[b], probe);
            for a in 1..NS {
                let w = ws[a] * wt[b];
                for c in 0..C {
                    // The exact integer box sum, then its (correctly rounded) conversion.
                    acc[c] += w * to_f64(strips[a][c].wrapping_sub(top[a][c]));
                }
            }
        }
        probe.multiplies(((NS - 1) * (NT - 1)) as u32);
        acc
    }

    /// Any rectangle: `Σ_m Σ_n w_m v_n · Box(m, n)`, each box an exact `i64` difference of four
    /// entries (whole periods, mirrored tiles, clamp edge columns and border-mode runs alike),
    /// converted to f64 only then. Reads each distinct entry once (entries on row or column 0
    /// are zero and not read), one conversion per channel and one multiply per term pair.
    #[inline(never)]
    fn general<P: Probe>(&self, s: &AxisOperator, t: &AxisOperator, probe: &mut P) -> [f64; C] {
        let mut e = [[[0i64; C]; MAX_ENDS]; MAX_ENDS];
        for (row, &l) in e.iter_mut().zip(&t.ends[..t.n_ends]) {
            if l == 0 {
                continue;
            }
            for (cell, &k) in row.iter_mut().zip(&s.ends[..s.n_ends]) {
                if k != 0 {
                    *cell = self.read(k, l, probe);
                }
            }
        }
        let mut acc = [0f64; C];
        for n in 0..t.n_terms {
            let (tl, th) = (t.lo[n] as usize, t.hi[n] as usize);
            for m in 0..s.n_terms {
                let (sl, sh) = (s.lo[m] as usize, s.hi[m] as usize);
                let w = s.w[m] * t.w[n];
                for c in 0..C {
                    // Two exact strips, then their exact difference, then the conversion.
                    let strip = |l: usize| e[l][sh][c].wrapping_sub(e[l][sl][c]);
                    acc[c] += w * to_f64(strip(th).wrapping_sub(strip(tl)));
                }
            }
        }
        probe.multiplies((s.n_terms * t.n_terms) as u32);
        acc
    }
}

/// The table indices and weights of one interior axis: two integer corners (`[−1, 1]`) or
/// four for real corners `x0 = ka + fa`, `x1 = kb + fb` (`[−(1−fa), −fa, 1−fb, fb]`, the
/// bilinear interpolation of the table at each corner).
enum Corners {
    Two([u32; 2], [f64; 2]),
    Four([u32; 4], [f64; 4]),
}

impl Corners {
    /// The corners of `[x0, x1] ⊂ [0, n]`; `whole` when both are known to be integers.
    #[inline(always)]
    fn new(x0: f64, x1: f64, n: u32, whole: bool) -> Self {
        if whole {
            return Corners::Two([index(x0), index(x1)], [-1.0, 1.0]);
        }
        let (ka, fa) = split(x0, n);
        let (kb, fb) = split(x1, n);
        // Integer corners (fraction 0, or 1 at the far edge) need one entry each.
        let whole = |k: u32, f: f64| {
            if f == 0.0 {
                Some(k)
            } else if f == 1.0 {
                Some(k + 1)
            } else {
                None
            }
        };
        match (whole(ka, fa), whole(kb, fb)) {
            (Some(a), Some(b)) => Corners::Two([a, b], [-1.0, 1.0]),
            _ => Corners::Four([ka, ka + 1, kb, kb + 1], [fa - 1.0, -fa, 1.0 - fb, fb]),
        }
    }
}

/// The exponent `k` of the fixed-point scale `2^k` for a channel whose largest magnitude is
/// `max` over `texels` texels: the largest `k` with `texels · (max · 2^k + 1) ≤ 2^63` (and
/// `max · 2^k ≤ 2^50`, which [`quantize`] needs; it binds only below 2^13 texels).
fn scale_exponent(max: f64, texels: usize) -> i32 {
    let limit = ((1u64 << 63) as f64 / texels as f64 - 1.0).min((1u64 << 50) as f64);
    if max <= 0.0 {
        return 0;
    }
    let mut k = (limit / max).log2().floor().clamp(-1000.0, 1000.0) as i32;
    while k > -1000 && max * 2f64.powi(k) > limit {
        k -= 1;
    }
    while k < 1000 && max * 2f64.powi(k + 1) <= limit {
        k += 1;
    }
    k
}

/// `x as f64`, correctly rounded, in packed-friendly operations: baseline x86-64 has no packed
/// `i64 → f64` conversion, so `as f64` on the lanes of a box sum goes through scalar
/// registers one lane at a time. Instead, `x + 2^63 = h·2^32 + l` (flipping the sign bit) with
/// `h`, `l < 2^32` placed in the mantissas of `2^84 + h·2^32` and `2^52 + l` by bit patterns;
/// removing `2^84 + 2^63 + 2^52` from the first is exact (multiples of 2^32 below 2^65), and
/// the final addition is the one rounding.
#[inline(always)]
fn to_f64(x: i64) -> f64 {
    const HI: f64 = 19_342_822_341_709_703_277_445_120.0; // 2^84 + 2^63 + 2^52
    let u = (x as u64) ^ (1 << 63);
    let hi = f64::from_bits((u >> 32) | 0x4530_0000_0000_0000);
    let lo = f64::from_bits((u & 0xFFFF_FFFF) | 0x4330_0000_0000_0000);
    (hi - HI) + lo
}

/// `v · scale` rounded to the nearest integer, ties to even (error at most ½), as `i64`:
/// adding `1.5·2^52` leaves no fractional bits and puts the integer in the low bits of the
/// sum's mantissa, read off by subtracting the constant's bit pattern — with none of the libm
/// call of `f64::round` or the range checks of `as i64`. Exact for `|v · scale| < 2^51`,
/// which the choice of scale guarantees; the product itself is exact (a power-of-two scale).
#[inline(always)]
fn quantize(v: f64, scale: f64) -> i64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    ((v * scale + MAGIC).to_bits() as i64).wrapping_sub(MAGIC.to_bits() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_leaves_headroom() {
        for (max, n) in [(1.0, 1usize), (1.0, 1 << 28), (3.4e38, 100), (1e-40, 7), (0.7, 12345)] {
            let k = scale_exponent(max, n);
            assert!(n as f64 * (max * 2f64.powi(k) + 1.0) <= (1u64 << 63) as f64, "{max} {n} {k}");
            assert!(max * 2f64.powi(k) <= (1u64 << 50) as f64, "{max} {n} {k}");
            let next = max * 2f64.powi(k + 1);
            assert!(n as f64 * (next + 1.0) > (1u64 << 63) as f64 * 0.99 || next > (1u64 << 50) as f64);
        }
        // 2^63 headroom: an 8192² texture of values up to 1 gets 36 fractional bits (2^53: 26).
        assert_eq!(scale_exponent(1.0, 1 << 26), 36);
        for x in [
            0i64,
            1,
            -1,
            7,
            -(1 << 40) - 3,
            (1 << 53) + 1,
            (1 << 62) + 12345,
            i64::MAX,
            i64::MIN,
            -(1 << 53) - 3,
        ] {
            assert_eq!(to_f64(x), x as f64, "{x}");
        }
        assert_eq!(quantize(2.5, 1.0), 2);
        assert_eq!(quantize(3.5, 1.0), 4);
        assert_eq!(quantize(-2.4, 1.0), -2);
        assert_eq!(quantize(-2.6, 1.0), -3);
        assert_eq!(quantize(0.49999999999999994, 1.0), 0);
        assert_eq!(quantize(-0.0, 1.0), 0);
        assert_eq!(quantize((1u64 << 50) as f64 + 1.5, 1.0), (1i64 << 50) + 2);
        assert_eq!(quantize(-((1u64 << 50) as f64) - 1.5, 1.0), -(1i64 << 50) - 2);
    }
}
