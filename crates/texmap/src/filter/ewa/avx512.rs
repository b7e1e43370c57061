//! EWA's AVX-512 walks: the row walk ([`rows`]) in 512-bit lanes, and what it shares with the
//! block sums' AVX-512 form (`block.rs`), where the CPU has AVX-512F (checked at run time), the same sums
//! as their AVX2 forms up to f32 rounding. One weight vector weighs sixteen texels, read four
//! per 512-bit load, so a walk issues about half the AVX2 walk's instructions for its weights
//! and loads; the lines' set-up is the AVX2 walk's
//! ([`LineSetup`](super::parallelogram::avx2::LineSetup)).
//!
//! Lane layout: lane `4j + k` of a weight vector (`j` its 128-bit lane) weighs texel `j` of the
//! `k`-th of its four loads, so that an in-lane broadcast of element `k` (`vshufps` with an
//! immediate) gives load `k` its four texels' weights.
//!
//! Measured on an AMD Zen 5: figure 5 renders 11–13% faster than with the AVX2 walks. CPUs that
//! lower their clock for 512-bit work (Intel's Skylake-SP generation) were not measured.

use std::arch::x86_64::*;

use glam::Vec4;

use crate::filter::ewa::parallelogram::avx2::{align_frame, LineSetup, Source};
use crate::filter::ewa::parallelogram::Parallelogram;
use crate::filter::ewa::weights::Short;

/// True when the CPU has AVX-512F (detected once; std caches the answer), unless a unit test
/// turned it off ([`without`]).
#[inline(always)]
pub(super) fn available() -> bool {
    #[cfg(test)]
    if OFF.with(std::cell::Cell::get) {
        return false;
    }
    is_x86_feature_detected!("avx512f")
}

#[cfg(test)]
thread_local! {
    static OFF: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// `f` with the AVX-512 walks turned off on this thread (the AVX2 ones run), for unit tests.
#[cfg(test)]
pub(super) fn without<R>(f: impl FnOnce() -> R) -> R {
    OFF.set(true);
    let r = f();
    OFF.set(false);
    r
}

/// A [`Short`] polynomial's coefficients splatted for sixteen lanes, highest degree first
/// (`c[k]` is the coefficient of `s^(7 − k)`; without `D7` the first is not read).
pub(super) struct Coefficients<const D7: bool> {
    c: [__m512; 8],
}

impl<const D7: bool> Coefficients<D7> {
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub(super) fn new(short: &Short) -> Self {
        let (even, odd) = short.coefficients();
        let c = [odd[3], even[3], odd[2], even[2], odd[1], even[1], odd[0], even[0]];
        Self { c: c.map(|c| _mm512_set1_ps(c)) }
    }

    /// The weights `W(s)` of sixteen texels at `s = 2Q − 1`: Horner's rule in `s`, 0 where
    /// `Q ≥ 1` (the last FMA masked), as the AVX2 walk's `poly`. (Estrin's scheme, a shorter
    /// chain, measured no faster.)
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub(super) fn poly(&self, s: __m512) -> __m512 {
        let c = &self.c;
        let mut p = if D7 { _mm512_fmadd_ps(c[0], s, c[1]) } else { c[1] };
        for &ck in &c[2..7] {
            p = _mm512_fmadd_ps(p, s, ck);
        }
        let inside = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(s, _mm512_set1_ps(1.0));
        _mm512_maskz_fmadd_ps(inside, p, s, c[7])
    }

    /// [`Self::poly`] in eight lanes (the coefficients' low halves).
    #[target_feature(enable = "avx512f,avx2,fma")]
    #[inline]
    fn poly8(&self, s: __m256) -> __m256 {
        let c = self.c.map(|c| _mm512_castps512_ps256(c));
        let mut p = if D7 { _mm256_fmadd_ps(c[0], s, c[1]) } else { c[1] };
        for &ck in &c[2..] {
            p = _mm256_fmadd_ps(p, s, ck);
        }
        _mm256_and_ps(p, _mm256_cmp_ps::<_CMP_LT_OQ>(s, _mm256_set1_ps(1.0)))
    }
}

/// Two 512-bit accumulators (four texels each) and, for lines of six, one 256-bit (two).
pub(super) struct Sums {
    acc: [__m512; 2],
    narrow: __m256,
    weight: __m512,
    narrow_weight: __m256,
}

impl Sums {
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub(super) fn new() -> Self {
        Self {
            acc: [_mm512_setzero_ps(); 2],
            narrow: _mm256_setzero_ps(),
            weight: _mm512_setzero_ps(),
            narrow_weight: _mm256_setzero_ps(),
        }
    }

    /// The loads `p[k]` (four texels each) for `k < N`, times lane `k` of each 128-bit lane of
    /// `w`; `w`'s lanes for `k ≥ N` are 0 or left out of the weight sum by the caller.
    ///
    /// # Safety
    /// The CPU has AVX-512F; each `p[k]`, `k < N`, is readable for sixteen f32s.
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub(super) unsafe fn add<const N: usize>(&mut self, w: __m512, p: [*const f32; 4]) {
        self.weight = _mm512_add_ps(self.weight, w);
        let acc = &mut self.acc;
        // SAFETY (each): the caller's promise.
        unsafe {
            acc[0] = _mm512_fmadd_ps(_mm512_loadu_ps(p[0]), _mm512_permute_ps::<0x00>(w), acc[0]);
            acc[1] = _mm512_fmadd_ps(_mm512_loadu_ps(p[1]), _mm512_permute_ps::<0x55>(w), acc[1]);
            if N > 2 {
                acc[0] = _mm512_fmadd_ps(_mm512_loadu_ps(p[2]), _mm512_permute_ps::<0xAA>(w), acc[0]);
                acc[1] = _mm512_fmadd_ps(_mm512_loadu_ps(p[3]), _mm512_permute_ps::<0xFF>(w), acc[1]);
            }
        }
    }

    /// Four loads of two texels at `p`, each pair times lanes `k` and `k + 4` of `w`.
    ///
    /// # Safety
    /// The CPU has AVX-512F; each `p[k]` is readable for eight f32s.
    #[target_feature(enable = "avx512f,avx2,fma")]
    #[inline]
    unsafe fn add_narrow(&mut self, w: __m256, p: [*const f32; 4]) {
        self.narrow_weight = _mm256_add_ps(self.narrow_weight, w);
        let mut acc = self.narrow;
        // SAFETY (each): the caller's promise.
        unsafe {
            acc = _mm256_fmadd_ps(_mm256_loadu_ps(p[0]), _mm256_permute_ps::<0x00>(w), acc);
            acc = _mm256_fmadd_ps(_mm256_loadu_ps(p[1]), _mm256_permute_ps::<0x55>(w), acc);
            acc = _mm256_fmadd_ps(_mm256_loadu_ps(p[2]), _mm256_permute_ps::<0xAA>(w), acc);
            acc = _mm256_fmadd_ps(_mm256_loadu_ps(p[3]), _mm256_permute_ps::<0xFF>(w), acc);
        }
        self.narrow = acc;
    }

    /// `(Σ w·T, Σ w)`.
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub(super) fn totals(&self) -> (Vec4, f32) {
        let sum = _mm512_add_ps(self.acc[0], self.acc[1]);
        let half = _mm256_add_ps(
            _mm256_add_ps(_mm512_castps512_ps256(sum), self.narrow),
            _mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(sum))),
        );
        let quarter = _mm_add_ps(_mm256_castps256_ps128(half), _mm256_extractf128_ps::<1>(half));
        let narrow = _mm_add_ps(
            _mm256_castps256_ps128(self.narrow_weight),
            _mm256_extractf128_ps::<1>(self.narrow_weight),
        );
        let weight = _mm512_reduce_add_ps(self.weight) + Vec4::from(narrow).element_sum();
        (Vec4::from(quarter), weight)
    }
}

/// Lanes `k < 2` of each 128-bit lane: the weights of the first two loads.
pub(super) const FIRST_TWO: __mmask16 = 0x3333;

/// Four loads of four texels: lane `4j + k` holds `j`, the texel it weighs in load `k`.
#[target_feature(enable = "avx512f")]
#[inline]
pub(super) fn texel_in_load() -> __m512 {
    _mm512_setr_ps(0., 0., 0., 0., 1., 1., 1., 1., 2., 2., 2., 2., 3., 3., 3., 3.)
}

/// Eight texels of each of two rows or lines (loads `k < 2` and `k ≥ 2`), two loads a row
/// (`k` even: texels 0..4, odd: 4..8): lane `4j + k` holds `j + 4(k mod 2)`.
#[target_feature(enable = "avx512f")]
#[inline]
pub(super) fn texel_in_pair() -> __m512 {
    _mm512_setr_ps(0., 4., 0., 4., 1., 5., 1., 5., 2., 6., 2., 6., 3., 7., 3., 7.)
}

/// The AVX2 row walk ([`super::parallelogram::avx2::rows`]) in 512-bit lanes: each step's four
/// lines set up as there; lines of four texels weighed by one vector (load `k` is line `k`),
/// lines of six by that and one 256-bit vector for their last two texels, longer lines by one
/// vector per two lines' eight texels.
///
/// # Safety
/// As the AVX2 walk's, and the CPU has AVX-512F.
#[target_feature(enable = "avx512f,avx2,fma")]
pub(super) unsafe fn rows<S: Source>(
    walk: &Parallelogram,
    source: &mut S,
    lanes: i32,
    poly: &Short,
) -> (Vec4, f32) {
    // SAFETY (all): the caller's promise.
    match (poly.degree7(), lanes) {
        (true, 4) => unsafe { rows_of::<S, true, 4>(walk, source, lanes, poly) },
        (true, 6) => unsafe { rows_of::<S, true, 6>(walk, source, lanes, poly) },
        (true, _) => unsafe { rows_of::<S, true, 8>(walk, source, lanes, poly) },
        (false, 4) => unsafe { rows_of::<S, false, 4>(walk, source, lanes, poly) },
        (false, 6) => unsafe { rows_of::<S, false, 6>(walk, source, lanes, poly) },
        (false, _) => unsafe { rows_of::<S, false, 8>(walk, source, lanes, poly) },
    }
}

/// [`rows`] for `LANES` of 4, 6 or 8 (any multiple of 8).
///
/// # Safety
/// As [`rows`], with `LANES` the walk's `lanes` (8 for any multiple of 8).
#[target_feature(enable = "avx512f,avx2,fma")]
#[inline]
unsafe fn rows_of<S: Source, const D7: bool, const LANES: i32>(
    walk: &Parallelogram,
    source: &mut S,
    lanes: i32,
    poly: &Short,
) -> (Vec4, f32) {
    align_frame();
    let c = Coefficients::<D7>::new(poly);
    let a2 = _mm512_set1_ps(walk.a2);
    let setup = LineSetup::new(walk, source.bounds());
    let mut dy = LineSetup::first_offsets(walk);
    let mut sums = Sums::new();
    let lines = walk.y1 - walk.y0 + 1;
    let mut y = walk.y0;
    // SAFETY (both): the lines are the walk's, in order.
    for _ in 0..lines / 4 {
        let (x0, t0, k2) = setup.at::<false>(dy, 4);
        unsafe { step::<S, D7, LANES, false>(&c, a2, source, (x0, t0, k2), y, 4, lanes, &mut sums) };
        dy = _mm256_add_pd(dy, _mm256_set1_pd(4.0));
        y += 4;
    }
    if lines % 4 != 0 {
        let (x0, t0, k2) = setup.at::<true>(dy, lines % 4);
        unsafe { step::<S, D7, LANES, true>(&c, a2, source, (x0, t0, k2), y, lines % 4, lanes, &mut sums) };
    }
    sums.totals()
}

/// One step of [`rows_of`]: lines `y..y + 4` (`rest` of them the walk's; those past it weigh
/// nothing, `k2 = ∞`) with first texels `x0`, offsets `t0` and constant terms `k2`.
///
/// # Safety
/// As [`rows_of`]; `y` is the walk's first line or four after the last step's.
#[target_feature(enable = "avx512f,avx2,fma")]
#[inline]
#[allow(clippy::too_many_arguments)]
unsafe fn step<S: Source, const D7: bool, const LANES: i32, const TAIL: bool>(
    c: &Coefficients<D7>,
    a2: __m512,
    source: &mut S,
    (x0, t0, k2): (__m128i, __m128, __m128),
    y: i32,
    rest: i32,
    lanes: i32,
    sums: &mut Sums,
) {
    // SAFETY: the lines are the walk's, `x0` clamped.
    let p = unsafe { source.lines(x0, y, rest) };
    let weights = |t: __m512, k2: __m512| c.poly(_mm512_fmadd_ps(a2, _mm512_mul_ps(t, t), k2));
    if LANES == 4 || LANES == 6 {
        // Texels 0..4 of the four lines: lane 4j + k is texel j of line k.
        let t = _mm512_add_ps(_mm512_broadcast_f32x4(t0), texel_in_load());
        let w = weights(t, _mm512_broadcast_f32x4(k2));
        // SAFETY: within the lines' texels.
        unsafe { sums.add::<4>(w, p) };
        if LANES == 6 {
            // Texels 4 and 5 of the four lines: lanes k and k + 4 weigh line k's pair.
            let t = _mm256_add_ps(
                _mm256_set_m128(t0, t0),
                _mm256_setr_ps(4.0, 4.0, 4.0, 4.0, 5.0, 5.0, 5.0, 5.0),
            );
            let s = _mm256_fmadd_ps(_mm512_castps512_ps256(a2), _mm256_mul_ps(t, t), _mm256_set_m128(k2, k2));
            let w = c.poly8(s);
            // SAFETY (each): within the lines' six texels.
            unsafe { sums.add_narrow(w, [p[0].add(16), p[1].add(16), p[2].add(16), p[3].add(16)]) };
        }
    } else {
        // Two lines' eight texels a vector: lane 4j + k is texel j + 4(k mod 2) of the pair's
        // line ⌊k/2⌋.
        let (t0, k2) = (_mm512_castps128_ps512(t0), _mm512_castps128_ps512(k2));
        let pairs = if TAIL && rest <= 2 { 1 } else { 2 };
        for pair in 0..pairs {
            let index = match pair {
                0 => _mm512_setr_epi32(0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1),
                _ => _mm512_setr_epi32(2, 2, 3, 3, 2, 2, 3, 3, 2, 2, 3, 3, 2, 2, 3, 3),
            };
            let k2 = _mm512_permutexvar_ps(index, k2);
            let mut t = _mm512_add_ps(_mm512_permutexvar_ps(index, t0), texel_in_pair());
            let (pa, pb) = (p[2 * pair], p[2 * pair + 1]);
            for chunk in 0..(lanes / 8) as usize {
                let w = weights(t, k2);
                // SAFETY: within the lines' texels.
                unsafe {
                    let (pa, pb) = (pa.add(32 * chunk), pb.add(32 * chunk));
                    sums.add::<4>(w, [pa, pa.add(16), pb, pb.add(16)]);
                }
                t = _mm512_add_ps(t, _mm512_set1_ps(8.0));
            }
        }
    }
}
