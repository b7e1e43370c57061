//! EWA's parallelogram walk ([`super::sum`]): lines of the fixed width of the ellipse's widest
//! chord, so no line needs a square root, read four texels at a time (eight in AVX2).

use glam::Vec4;

use crate::filter::ewa::line::{Columns, Lines, Pieces, Rows, Run, Span, WindowColumns, WindowRows};
use crate::filter::ewa::sum::{first_inside, floor_i32, last_inside};
use crate::filter::ewa::weights::Profile;
use crate::probe::Probe;
use crate::texture::Texture;

/// The parallelogram walk of [`filtered`](super::sum::filtered): lines along `x` (centre `xc`)
/// stacked along `y` (centre `yc`) for the ellipse `[[mxx, mxy], [mxy, myy]]` in `(x, y)`, each
/// line `y` over `U* ± h` with `U* = xc + mxy·V/myy` and the widest chord's half-width
/// `h = √(det/myy)`.
pub(super) struct Parallelogram {
    pub xc: f64,
    pub yc: f64,
    pub y0: i32,
    pub y1: i32,
    pub slope: f64,
    pub half_chord: f64,
    /// `1/myy` and `2 myy/det` (`s = 2Q − 1 = a2 t² + 2V²/myy − 1`).
    pub inv_myy: f64,
    pub a2: f32,
    /// At most this many texels: the lines times `⌊2h⌋ + 1` (the integers in a closed interval
    /// of length `2h`, with a margin for the ends' rounding). NaN for a NaN ellipse.
    pub reads: f64,
}

impl Parallelogram {
    /// The walk over lines `y` within `yc ± hy` (`hy = √myy`).
    #[inline(always)]
    pub(super) fn new(mxx: f64, mxy: f64, myy: f64, xc: f64, yc: f64, hy: f64) -> Self {
        let det = (mxx * myy - mxy * mxy).max(0.0);
        let inv_myy = 1.0 / myy;
        let half_chord = (det * inv_myy).sqrt();
        let (y0, y1) = (first_inside(yc - hy), last_inside(yc + hy));
        let lines = f64::from((y1 - y0).max(-1) + 1);
        Self {
            xc,
            yc,
            y0,
            y1,
            slope: mxy * inv_myy,
            half_chord,
            inv_myy,
            a2: (2.0 * myy / det) as f32,
            reads: lines * (f64::from(floor_i32(2.0 * half_chord + 1e-6)) + 1.0),
        }
    }

    /// Line `y`'s span `x0..=x1`, `t0 = x0 − U*` and `s`'s constant term `2V²/myy − 1`, for the
    /// offset `dy = V = y − yc`; reports the span's multiplies.
    #[inline(always)]
    fn line<P: Probe>(&self, dy: f64, probe: &mut P) -> (i32, i32, f32, f32) {
        let centre = self.xc + self.slope * dy;
        let (x0, x1) = (first_inside(centre - self.half_chord), last_inside(centre + self.half_chord));
        probe.multiplies((x1 - x0 + 1).max(0) as u32);
        (x0, x1, (f64::from(x0) - centre) as f32, (2.0 * dy * dy * self.inv_myy - 1.0) as f32)
    }

    /// `(Σ w·T, Σ w, Σ |w|)` in f32 (the last 0 unless [`Profile::SIGNED`]); lines are rows of
    /// `texture` when `rows`, columns otherwise.
    #[inline(always)]
    pub(super) fn sums<P: Probe, W: Profile>(
        &self,
        texture: &Texture,
        rows: bool,
        weights: &W,
        probe: &mut P,
    ) -> (Vec4, f32, f32) {
        // The lines reach `|slope|·hy + h` from the centre along `x` (past the bounding box at
        // the ends); a texel of margin covers the f64 rounding of the spans' ends.
        let reach = self.slope.abs()
            * (f64::from(self.y1) - self.yc).abs().max((f64::from(self.y0) - self.yc).abs())
            + self.half_chord;
        let (x0, x1) = (first_inside(self.xc - reach) - 1, last_inside(self.xc + reach) + 1);
        let (y0, y1) = (self.y0 - 1, self.y1 + 1);
        match rows {
            true => match texture.window(x0, x1, y0, y1) {
                Some(w) => self.fast(WindowRows(w), weights, probe),
                None => self.fast(Rows(texture), weights, probe),
            },
            false => match texture.window(y0, y1, x0, x1) {
                Some(w) => self.fast(WindowColumns(w), weights, probe),
                None => self.fast(Columns(texture), weights, probe),
            },
        }
    }

    /// The walk in AVX2 and FMA where the CPU has them and the weights are a short polynomial,
    /// [`Self::walk`] otherwise.
    #[inline(always)]
    fn fast<P: Probe, W: Profile, L: Pieces>(
        &self,
        lines: L,
        weights: &W,
        probe: &mut P,
    ) -> (Vec4, f32, f32) {
        #[cfg(target_arch = "x86_64")]
        if let Some(poly) = weights.short() {
            if avx2::available() {
                // SAFETY: the CPU has AVX2 and FMA.
                let (sum, weight) = unsafe { avx2::walk(self, &lines, poly, probe) };
                return (sum, weight, 0.0);
            }
        }
        self.walk(lines, weights, probe)
    }

    #[inline(always)]
    fn walk<P: Probe, W: Profile, L: Lines>(&self, lines: L, weights: &W, probe: &mut P) -> (Vec4, f32, f32) {
        let a2 = Vec4::splat(self.a2);
        let mut sum = Vec4::ZERO;
        let (mut weight, mut magnitude) = (Vec4::ZERO, Vec4::ZERO);
        let mut dy = f64::from(self.y0) - self.yc;
        // Exclusive range (|y1| < 2^30).
        for y in self.y0..self.y1 + 1 {
            let (x0, x1, t0, k2) = self.line(dy, probe);
            dy += 1.0;
            let (s, w, a) =
                lines.sum(Span { x0, x1, y }, probe, Run { weights, a2, k2: Vec4::splat(k2), t0 });
            sum += s;
            weight += w;
            if W::SIGNED {
                magnitude += a;
            }
        }
        (sum, weight.element_sum(), magnitude.element_sum())
    }
}

/// The walk in AVX2 and FMA (x86-64 CPUs since 2013), chosen at run time.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use glam::Vec4;

    use super::Parallelogram;
    use crate::filter::ewa::line::{Line, Pieces, Run, Span};
    use crate::filter::ewa::weights::Short;
    use crate::probe::Probe;

    /// True when the CPU has AVX2 and FMA (detected once; std caches the answer).
    #[inline(always)]
    pub(super) fn available() -> bool {
        is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
    }

    /// [`Parallelogram::walk`] for a non-negative short polynomial: `(Σ w·T, Σ w)` in f32.
    ///
    /// Per line, in pieces that are slices of the level ([`Pieces`]: the whole line inside it,
    /// two pieces across a repeat period's end, texel by texel past an edge), eight texels at a
    /// time: their weights from one Horner evaluation of `E(s²) + s·O(s²)` in 256-bit lanes
    /// (FMA), zero where `Q ≥ 1` or past the piece's end; then each texel times its broadcast
    /// weight into one of four 128-bit accumulators (lanes past the end read the piece's last
    /// texel again, with weight 0, and report no read). The same weights as [`Short`]'s
    /// four-lane evaluation up to FMA's rounding (an ulp or two).
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA ([`available`]).
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn walk<P: Probe, L: Pieces>(
        walk: &Parallelogram,
        lines: &L,
        poly: &Short,
        probe: &mut P,
    ) -> (Vec4, f32) {
        let (even, odd) = poly.coefficients();
        let e = even.map(|c| _mm256_set1_ps(c));
        let o = odd.map(|c| _mm256_set1_ps(c));
        let a2 = _mm256_set1_ps(walk.a2);
        let one = _mm256_set1_ps(1.0);
        let eight = _mm256_set1_ps(8.0);
        let lanes = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
        let mut acc = [_mm_setzero_ps(); 4];
        let mut weight = _mm256_setzero_ps();
        // Sums of spans read texel by texel (past an edge).
        let (mut fetched_sum, mut fetched_weight) = (Vec4::ZERO, Vec4::ZERO);
        let mut dy = f64::from(walk.y0) - walk.yc;
        // Exclusive range (|y1| < 2^30).
        for y in walk.y0..walk.y1 + 1 {
            let (x0, x1, t0, k2s) = walk.line(dy, probe);
            let k2 = _mm256_set1_ps(k2s);
            dy += 1.0;
            // The span in pieces that are slices of the level (one inside it, two across a
            // repeat period's end); the rest, past an edge, texel by texel.
            let mut start = x0;
            while start <= x1 {
                let Some((line, last)) = lines.piece(start, x1, y, probe) else {
                    let run = Run {
                        weights: poly,
                        a2: Vec4::splat(walk.a2),
                        k2: Vec4::splat(k2s),
                        t0: t0 + (start - x0) as f32,
                    };
                    let (s, w, _) = run.over(&lines.fetched(Span { x0: start, x1, y }), probe);
                    fetched_sum += s;
                    fetched_weight += w;
                    break;
                };
                let n = line.len();
                let mut t = _mm256_add_ps(_mm256_set1_ps(t0 + (start - x0) as f32), lanes);
                let mut k = 0;
                while k < n {
                    // s = 2Q − 1 and the weights, 0 outside the ellipse and past the piece.
                    let s = _mm256_fmadd_ps(a2, _mm256_mul_ps(t, t), k2);
                    let s2 = _mm256_mul_ps(s, s);
                    let ev =
                        _mm256_fmadd_ps(_mm256_fmadd_ps(_mm256_fmadd_ps(e[3], s2, e[2]), s2, e[1]), s2, e[0]);
                    let od =
                        _mm256_fmadd_ps(_mm256_fmadd_ps(_mm256_fmadd_ps(o[3], s2, o[2]), s2, o[1]), s2, o[0]);
                    let valid = _mm256_cmp_ps::<_CMP_LT_OQ>(lanes, _mm256_set1_ps((n - k) as u32 as f32));
                    let inside = _mm256_and_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(s, one), valid);
                    let w = _mm256_and_ps(_mm256_fmadd_ps(s, od, ev), inside);
                    weight = _mm256_add_ps(weight, w);
                    let mut ws = [0f32; 8];
                    // SAFETY: `ws` holds eight floats.
                    unsafe { _mm256_storeu_ps(ws.as_mut_ptr(), w) };
                    for (lane, &wl) in ws.iter().enumerate() {
                        // SAFETY: the piece is not empty (`start ≤ last`); lanes past it read its
                        // last texel again, with weight 0.
                        let texel: __m128 = unsafe { line.at_or_last(k + lane, probe) }.into();
                        acc[lane % 4] = _mm_fmadd_ps(_mm_set1_ps(wl), texel, acc[lane % 4]);
                    }
                    k += 8;
                    t = _mm256_add_ps(t, eight);
                }
                start = last + 1;
            }
        }
        let sum = _mm_add_ps(_mm_add_ps(acc[0], acc[1]), _mm_add_ps(acc[2], acc[3]));
        let w4 = _mm_add_ps(_mm256_castps256_ps128(weight), _mm256_extractf128_ps::<1>(weight));
        (Vec4::from(sum) + fetched_sum, (Vec4::from(w4) + fetched_weight).element_sum())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::ewa::weights::{Weights, WithProfile};
    use crate::kernel::Kernel;
    use crate::probe::CountingProbe;
    use crate::texture::{Wrap, WrapMode};
    use crate::Image;

    /// The eight-lane walk (AVX2 and FMA where the CPU has them; this machine's answer is
    /// printed), over the texture's pieces and over a window where the walk lies inside the
    /// level, gives the four-lane walk's sums within 1e-5 of the weight sum (FMA rounding in
    /// f32; texels in [0, 1)) and reads the same texels, for rows and columns, every wrap mode,
    /// and ellipses inside the level, across a repeat period's end and past its edges.
    #[test]
    fn eight_lane_walk_equals_the_four_lane_walk() {
        #[cfg(target_arch = "x86_64")]
        eprintln!("AVX2 and FMA: {}", avx2::available());
        let mut state = 11u64;
        let mut next = move || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (state >> 40) as f64 / (1u64 << 24) as f64
        };
        let image = Image::from_fn(37, 23, |i, j| {
            glam::Vec4::new((i * 7 % 11) as f32 / 11.0, (j % 5) as f32 / 5.0, 0.3, 1.0)
        })
        .unwrap();
        struct Both<'a> {
            walk: &'a Parallelogram,
            texture: &'a Texture,
            rows: bool,
        }
        impl WithProfile for Both<'_> {
            type Output = [(Vec4, f32, u64); 3];
            fn run<W: Profile>(self, weights: &W) -> Self::Output {
                // Through a window where the walk lies inside the level (`sums`' choice).
                let mut chosen = CountingProbe::new();
                let c = self.walk.sums(self.texture, self.rows, weights, &mut chosen);
                let (mut fast, mut plain) = (CountingProbe::new(), CountingProbe::new());
                let (a, b) = match self.rows {
                    true => (
                        self.walk.fast(Rows(self.texture), weights, &mut fast),
                        self.walk.walk(Rows(self.texture), weights, &mut plain),
                    ),
                    false => (
                        self.walk.fast(Columns(self.texture), weights, &mut fast),
                        self.walk.walk(Columns(self.texture), weights, &mut plain),
                    ),
                };
                [
                    (c.0, c.1, chosen.pending_texel_reads()),
                    (a.0, a.1, fast.pending_texel_reads()),
                    (b.0, b.1, plain.pending_texel_reads()),
                ]
            }
        }
        let weights = Weights::new(Kernel::default());
        let mut cases = 0;
        for wrap in Wrap::ALL {
            let texture = Texture::new(image.clone(), WrapMode::uniform(wrap).with_border(Vec4::splat(0.5)));
            for _ in 0..400 {
                let (a, b, angle) = (1.0 + 12.0 * next(), 1.0 + 3.0 * next(), std::f64::consts::PI * next());
                let (c, s) = (angle.cos(), angle.sin());
                let (m00, m01, m11) =
                    (a * a * c * c + b * b * s * s, (a * a - b * b) * c * s, a * a * s * s + b * b * c * c);
                let (uc, vc) = (-20.0 + 77.0 * next(), -15.0 + 53.0 * next());
                for rows in [true, false] {
                    let walk = match rows {
                        true => Parallelogram::new(m00, m01, m11, uc, vc, m11.sqrt()),
                        false => Parallelogram::new(m11, m01, m00, vc, uc, m00.sqrt()),
                    };
                    let [chosen, eight, (s4, w4, r4)] =
                        weights.with(Both { walk: &walk, texture: &texture, rows });
                    let case =
                        format!("{wrap} rows {rows} ({m00:.2}, {m01:.2}, {m11:.2}) at ({uc:.2}, {vc:.2})");
                    for (s, w, r) in [chosen, eight] {
                        assert_eq!(r, r4, "{case}: reads");
                        assert!(r as f64 <= walk.reads, "{case}: {r} reads, bound {}", walk.reads);
                        assert!((w - w4).abs() <= 1e-5 * w4.max(1.0), "{case}: {w} vs {w4}");
                        assert!((s - s4).abs().max_element() <= 1e-5 * w4.max(1.0), "{case}: {s} vs {s4}");
                    }
                    cases += 1;
                }
            }
        }
        assert_eq!(cases, 3200);
    }
}
