//! EWA's block walk for narrow ellipses (AVX2 and FMA): every texel inside an ellipse whose
//! bounding box is at most four (eight) texels wide lies within the four (eight) columns from
//! its box's first texel: magnified footprints, the coarse level of round ones, footprints
//! stretched along `v`, and short tilted ones. Its rows, at most [`MAX_ROWS`], share those
//! columns, so there are no lines to set up: each weight vector is one evaluation of `Q` at
//! eight texels (two rows of four, or one row of eight), read two texels per 256-bit load; with
//! AVX-512F at sixteen (four rows of four, or two of eight), four per 512-bit load
//! (`avx512.rs`).

use std::arch::x86_64::*;

use glam::Vec4;

use crate::filter::ellipse::Ellipse;
use crate::filter::ewa::avx512;
use crate::filter::ewa::parallelogram::avx2::{
    accumulate, align_frame, poly, totals, Accumulators, Coefficients,
};
use crate::filter::ewa::sum::{first_inside, last_inside};
use crate::filter::ewa::weights::Short;
use crate::texture::{RawWindow, Texture};

/// The most rows a block reads. Blocks beat the row walk on tall ellipses too (up to 64 rows
/// rather than 32 measured 3% faster on figure 5, at 77.6 reads a lookup against 77.1); a
/// level's read cap stops eight columns first (at 39 rows on the fine level, 14 on the coarse).
const MAX_ROWS: i32 = 64;

/// A narrow ellipse's columns of texels and its quadratic form at them.
pub(super) struct Block<'a> {
    /// The texels from the bounding box's first texel `(x0, y0)`: `columns` a row, the rows
    /// of four columns rounded up to even.
    window: RawWindow<'a>,
    /// 4 or 8.
    columns: i32,
    /// The rows with texels inside the ellipse.
    rows: i32,
    /// `x0 − uc` and `y0 − vc`.
    fx: f32,
    fy: f32,
    /// `s = 2Q − 1 = a·dx² + b·dx·dy + c·dy² − 1` (`2 M⁻¹` written out).
    a: f32,
    b: f32,
    c: f32,
}

impl<'a> Block<'a> {
    /// The columns of the block for the ellipse `m`: 4 when its bounding box is at most four
    /// texels wide, 8 when at most eight, `None` for wider ones (and NaN). (Three and seven, one
    /// column to spare, measured 3.5% slower on figure 5, at 77.6 reads a lookup against 72.4.)
    ///
    /// Eight columns serve ellipses whose row walk would read only four texels a line (tilted
    /// ones) too: the block reads up to `8/3` of the walk's texels (its lines are at least three
    /// long), but it sets up no lines: on figure 5 the lookups measured 8-9% faster with them
    /// than with the four-lane walk (one thread and two), at 77.1 reads a lookup against 61.0.
    #[inline(always)]
    pub(super) fn columns(m: &Ellipse) -> Option<i32> {
        let width2 = 4.0 * m.m00;
        if width2 <= 16.0 {
            Some(4)
        } else if width2 <= 64.0 {
            Some(8)
        } else {
            None
        }
    }

    /// The block of `columns` (4 or 8) texels a row for the ellipse `m` (level texels², the
    /// reconstruction term added, so `det m ≥ 1`) centred at `(uc, vc)` (texel-centre
    /// coordinates; `|uc|, |vc|` and `m11` below `2^28`), when its bounding box is at most
    /// `columns` texels wide and its rows at most [`MAX_ROWS`], and its texels lie inside
    /// `texture` as given; `None` otherwise (NaN included).
    ///
    /// Every texel with `Q < 1` has `|x − uc| < √m00`, so `x0 = ⌈uc − √m00⌉ ≤ x < x0 + 2√m00
    /// ≤ x0 + columns` (`first_inside` may skip an integer end, where `Q = 1`); its rows are
    /// those of `vc ± √m11` ([`first_inside`], [`last_inside`]). With four columns the row that rounds
    /// their number up to even lies outside the ellipse (`Q ≥ dy²/m11 ≥ 1`): read, weight 0.
    #[inline(always)]
    pub(super) fn new(texture: &'a Texture, m: &Ellipse, uc: f64, vc: f64, columns: i32) -> Option<Self> {
        let det = m.det();
        let reach = f64::from(columns);
        if !(4.0 * m.m00 <= reach * reach && det > 0.0) {
            return None;
        }
        let hv = m.m11.sqrt();
        let (x0, y0, y1) = (first_inside(uc - m.m00.sqrt()), first_inside(vc - hv), last_inside(vc + hv));
        let rows = y1 - y0 + 1;
        if !(1..=MAX_ROWS).contains(&rows) {
            return None;
        }
        let last = if columns == 4 { y0 + ((rows + 1) & !1) - 1 } else { y1 };
        let window = texture.raw_window(x0, x0 + columns - 1, y0, last)?;
        let k = 2.0 / det;
        Some(Self {
            window,
            columns,
            rows,
            fx: (f64::from(x0) - uc) as f32,
            fy: (f64::from(y0) - vc) as f32,
            a: (k * m.m11) as f32,
            b: (-2.0 * k * m.m01) as f32,
            c: (k * m.m00) as f32,
        })
    }

    /// The texels the block reads: `columns` a row (the row rounding four columns' rows up to
    /// even, outside the ellipse, not counted).
    #[inline(always)]
    pub(super) fn reads(&self) -> u32 {
        (self.columns * self.rows) as u32
    }

    /// `(Σ w·T, Σ w)` over the block's texels in f32, weighted by the short polynomial `short`
    /// of `s` (0 where `Q ≥ 1`); reports nothing (the caller reports [`Self::reads`]).
    ///
    /// A weight vector's lanes are ordered so that an in-lane broadcast of lanes `k` and
    /// `k + 4` weighs the `k`-th of its four loads, each two texels wide: as (column, row)
    /// `(0, 0) (0, 1) (2, 0) (2, 1) | (1, 0) (1, 1) (3, 0) (3, 1)` for two rows of four, the
    /// loads at `(0, 0)`, `(0, 1)`, `(2, 0)`, `(2, 1)`; as columns `0 2 4 6 | 1 3 5 7` for a
    /// row of eight, the loads at columns 0, 2, 4, 6. Where the CPU has AVX-512F the same sums
    /// in 512-bit lanes (`avx512.rs`), equal up to f32 rounding.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) unsafe fn sums(&self, short: &Short) -> (Vec4, f32) {
        if avx512::available() {
            // SAFETY: the CPU has AVX-512F.
            return unsafe { self.sums_avx512(short) };
        }
        // SAFETY: the CPU has AVX2 and FMA.
        unsafe { self.sums_avx2(short) }
    }

    /// [`Self::sums`] in 512-bit lanes (the tests call both widths).
    ///
    /// # Safety
    /// The CPU has AVX-512F.
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn sums_avx512(&self, short: &Short) -> (Vec4, f32) {
        // SAFETY (both): the CPU has AVX-512F.
        match short.degree7() {
            true => unsafe { self.sums_avx512_with::<true>(short) },
            false => unsafe { self.sums_avx512_with::<false>(short) },
        }
    }

    /// [`Self::sums`] in 256-bit lanes.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn sums_avx2(&self, short: &Short) -> (Vec4, f32) {
        // SAFETY (both): the CPU has AVX2 and FMA.
        match short.degree7() {
            true => unsafe { self.sums_with::<true>(short) },
            false => unsafe { self.sums_with::<false>(short) },
        }
    }

    /// [`Self::sums_avx512`] with [`avx512::Coefficients`]`<D7>`: four rows of four columns a
    /// weight vector (load `k` is row `k`), or two rows of eight (loads `2r` and `2r + 1` are
    /// columns 0..4 and 4..8 of row `r`).
    ///
    /// # Safety
    /// The CPU has AVX-512F.
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn sums_avx512_with<const D7: bool>(&self, short: &Short) -> (Vec4, f32) {
        align_frame();
        let coefficients = avx512::Coefficients::<D7>::new(short);
        let w = &self.window;
        // SAFETY: the window's first texel is `(x0, y0)`.
        let first = unsafe { w.texels.as_ptr().add(w.origin) }.cast::<f32>();
        let stride = 4 * w.stride;
        let (a, b, c) = (_mm512_set1_ps(self.a), _mm512_set1_ps(self.b), _mm512_set1_ps(self.c));
        let mut sums = avx512::Sums::new();
        let (dx, dy, step) = if self.columns == 4 {
            let rows = _mm512_setr_ps(0., 1., 2., 3., 0., 1., 2., 3., 0., 1., 2., 3., 0., 1., 2., 3.);
            (avx512::texel_in_load(), rows, 4.0)
        } else {
            let rows = _mm512_setr_ps(0., 0., 1., 1., 0., 0., 1., 1., 0., 0., 1., 1., 0., 0., 1., 1.);
            (avx512::texel_in_pair(), rows, 2.0)
        };
        // s = (a·dx² − 1) + dy·(b·dx + c·dy), the columns' terms set once.
        let dx = _mm512_add_ps(_mm512_set1_ps(self.fx), dx);
        let ax = _mm512_fmsub_ps(_mm512_mul_ps(a, dx), dx, _mm512_set1_ps(1.0));
        let bx = _mm512_mul_ps(b, dx);
        let mut dy = _mm512_add_ps(_mm512_set1_ps(self.fy), dy);
        let weights = |dy: __m512| coefficients.poly(_mm512_fmadd_ps(dy, _mm512_fmadd_ps(c, dy, bx), ax));
        let rows = self.rows as usize;
        if self.columns == 4 {
            // Four rows a vector (the last may be the window's row rounding them up to even,
            // outside the ellipse); then two where two are left.
            let quads = (rows + 1) / 4;
            for quad in 0..quads {
                let w = weights(dy);
                dy = _mm512_add_ps(dy, _mm512_set1_ps(step));
                // SAFETY: rows `4·quad..4·quad + 4` of the window, texels 0..4 of each.
                unsafe {
                    let p = first.add(4 * quad * stride);
                    sums.add::<4>(w, [p, p.add(stride), p.add(2 * stride), p.add(3 * stride)]);
                }
            }
            if 4 * quads < rows {
                let w = _mm512_maskz_mov_ps(avx512::FIRST_TWO, weights(dy));
                // SAFETY: the window's last two rows (its rows are even in number).
                unsafe {
                    let p = first.add(4 * quads * stride);
                    sums.add::<2>(w, [p, p.add(stride), p, p]);
                }
            }
        } else {
            for pair in 0..rows / 2 {
                let w = weights(dy);
                dy = _mm512_add_ps(dy, _mm512_set1_ps(step));
                // SAFETY: rows `2·pair` and `2·pair + 1` of the window, texels 0..8 of each.
                unsafe {
                    let p = first.add(2 * pair * stride);
                    let q = p.add(stride);
                    sums.add::<4>(w, [p, p.add(16), q, q.add(16)]);
                }
            }
            if rows % 2 == 1 {
                let w = _mm512_maskz_mov_ps(avx512::FIRST_TWO, weights(dy));
                // SAFETY: the window's last row, texels 0..8.
                unsafe {
                    let p = first.add((rows - 1) * stride);
                    sums.add::<2>(w, [p, p.add(16), p, p]);
                }
            }
        }
        sums.totals()
    }

    /// [`Self::sums`] with [`Coefficients`]`<D7>`.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn sums_with<const D7: bool>(&self, short: &Short) -> (Vec4, f32) {
        align_frame();
        let coefficients = Coefficients::<D7>::new(short);
        let w = &self.window;
        // SAFETY: the window's first texel is `(x0, y0)`.
        let first = unsafe { w.texels.as_ptr().add(w.origin) }.cast::<f32>();
        let stride = 4 * w.stride;
        let c = _mm256_set1_ps(self.c);
        let mut acc: Accumulators = [_mm256_setzero_ps(); 2];
        let mut weight = _mm256_setzero_ps();
        // s = (a·dx² − 1) + dy·(b·dx + c·dy): the columns' terms `ax` and `bx` are set once, so
        // the loops hold few vectors beside the coefficients (more made the register allocator
        // shuffle them every row).
        let columns = |dx: __m256| {
            let (a, b) = (_mm256_set1_ps(self.a), _mm256_set1_ps(self.b));
            (_mm256_fmsub_ps(_mm256_mul_ps(a, dx), dx, _mm256_set1_ps(1.0)), _mm256_mul_ps(b, dx))
        };
        let weights = |(ax, bx): (__m256, __m256), dy: __m256| {
            poly(&coefficients, _mm256_fmadd_ps(dy, _mm256_fmadd_ps(c, dy, bx), ax))
        };
        if self.columns == 4 {
            let dx = _mm256_add_ps(
                _mm256_set1_ps(self.fx),
                _mm256_setr_ps(0.0, 0.0, 2.0, 2.0, 1.0, 1.0, 3.0, 3.0),
            );
            let x = columns(dx);
            let mut dy = _mm256_add_ps(
                _mm256_set1_ps(self.fy),
                _mm256_setr_ps(0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0),
            );
            for pair in 0..((self.rows + 1) / 2) as usize {
                let w = weights(x, dy);
                weight = _mm256_add_ps(weight, w);
                dy = _mm256_add_ps(dy, _mm256_set1_ps(2.0));
                // SAFETY: rows `2·pair` and `2·pair + 1` of the window, texels 0..4 of each.
                unsafe {
                    let (pa, pb) = (first.add(2 * pair * stride), first.add((2 * pair + 1) * stride));
                    accumulate(&mut acc, w, [pa, pb, pa.add(8), pb.add(8)]);
                }
            }
        } else {
            let dx = _mm256_add_ps(
                _mm256_set1_ps(self.fx),
                _mm256_setr_ps(0.0, 2.0, 4.0, 6.0, 1.0, 3.0, 5.0, 7.0),
            );
            let x = columns(dx);
            let mut dy = _mm256_set1_ps(self.fy);
            // Two rows an iteration: their weight vectors are independent, and the loop's own
            // work is shared (measured about 1% faster on figure 5).
            for pair in 0..(self.rows / 2) as usize {
                let w = weights(x, dy);
                let w1 = weights(x, _mm256_add_ps(dy, _mm256_set1_ps(1.0)));
                weight = _mm256_add_ps(weight, _mm256_add_ps(w, w1));
                dy = _mm256_add_ps(dy, _mm256_set1_ps(2.0));
                // SAFETY: rows `2·pair` and `2·pair + 1` of the window, texels 0..8 of each.
                unsafe {
                    let (p, q) = (first.add(2 * pair * stride), first.add((2 * pair + 1) * stride));
                    accumulate(&mut acc, w, [p, p.add(8), p.add(16), p.add(24)]);
                    accumulate(&mut acc, w1, [q, q.add(8), q.add(16), q.add(24)]);
                }
            }
            if self.rows % 2 == 1 {
                let w = weights(x, dy);
                weight = _mm256_add_ps(weight, w);
                // SAFETY: the window's last row, texels 0..8.
                unsafe {
                    let p = first.add((self.rows as usize - 1) * stride);
                    accumulate(&mut acc, w, [p, p.add(8), p.add(16), p.add(24)]);
                }
            }
        }
        totals(&acc, weight)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::ellipse::Axes;
    use crate::filter::ewa::parallelogram::{avx2_available, Parallelogram};
    use crate::filter::ewa::weights::Weights;
    use crate::kernel::Kernel;
    use crate::Image;

    /// Blocks of four and eight columns give the four-lane walk's sums over the same ellipse
    /// within 1e-5 of the weight sum (so they hold every texel with `Q < 1`), for ellipses
    /// round, narrow, tall and tilted, at centres all over a level; they read `columns` texels
    /// a row, and decline ellipses too wide, too tall or not inside the level.
    #[test]
    fn blocks_equal_the_four_lane_walk() {
        if !avx2_available() {
            eprintln!("no AVX2 and FMA: blocks are not used");
            return;
        }
        let image = Image::from_fn(41, 37, |i, j| {
            glam::Vec4::new((i * 7 % 11) as f32 / 11.0, (j % 5) as f32 / 5.0, ((i + j) % 3) as f32 / 3.0, 1.0)
        })
        .unwrap();
        let texture = Texture::new(image, Default::default());
        let weights = Weights::new(Kernel::default());
        let short = weights.short_unsigned().expect("the default Gaussian is a short polynomial");
        let mut next = crate::filter::ewa::uniform(7);
        let (mut blocks, mut declined) = ([0; 2], 0);
        for _ in 0..4000 {
            // Semi-axes before the reconstruction term up to 3 × 12 texels, any angle.
            let (a, b, angle) = (3.0 * next(), 12.0 * next(), std::f64::consts::PI * next());
            let m = Ellipse::from_axes(&Axes { major: a, minor: b, dir: (angle.cos(), angle.sin()) })
                .plus_identity();
            let (uc, vc) = (-3.0 + 47.0 * next(), -3.0 + 43.0 * next());
            let walk = Parallelogram::new(m.m00, m.m01, m.m11, uc, vc, m.m11.sqrt());
            let (s4, w4, _) =
                walk.walk(crate::filter::ewa::line::Rows(&texture), short, &mut crate::probe::NoProbe);
            for (k, columns) in [4, 8].into_iter().enumerate() {
                let Some(block) = Block::new(&texture, &m, uc, vc, columns) else {
                    declined += 1;
                    continue;
                };
                blocks[k] += 1;
                let case = format!(
                    "{columns} columns, ({:.2}, {:.2}, {:.2}) at ({uc:.2}, {vc:.2})",
                    m.m00, m.m01, m.m11
                );
                assert!(4.0 * m.m00 <= f64::from(columns * columns), "{case}: too wide");
                assert_eq!(block.reads(), (columns * block.rows) as u32, "{case}");
                assert!(block.rows <= MAX_ROWS, "{case}");
                // SAFETY: the CPU has AVX2 and FMA.
                let mut sums = vec![("AVX2", unsafe { block.sums_avx2(short) })];
                if avx512::available() {
                    // SAFETY: the CPU has AVX-512F.
                    sums.push(("AVX-512", unsafe { block.sums_avx512(short) }));
                }
                for (isa, (s, w)) in sums {
                    assert!((w - w4).abs() <= 1e-5 * w4.max(1.0), "{case} {isa}: {w} vs {w4}");
                    assert!((s - s4).abs().max_element() <= 1e-5 * w4.max(1.0), "{case} {isa}: {s} vs {s4}");
                }
            }
        }
        assert!(
            blocks[0] > 200 && blocks[1] > 600 && declined > 2000,
            "{blocks:?} blocks, {declined} declined"
        );
    }
}
