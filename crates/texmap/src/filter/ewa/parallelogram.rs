//! EWA's parallelogram walk ([`super::sum`]): lines of the fixed width of the ellipse's widest
//! chord, so no line needs a square root, read four texels at a time (eight in AVX2); and the
//! row walk in AVX2 (sixteen texels a weight vector with AVX-512F, `avx512.rs`), lines set up
//! four at a time and read straight from memory.

use glam::Vec4;

use crate::filter::ewa::line::{Columns, Lines, Pieces, Rows, Run, Span, WindowColumns, WindowRows};
use crate::filter::ewa::sum::{first_inside, floor_i32, last_inside};
use crate::filter::ewa::weights::{Profile, Short};
use crate::probe::Probe;
use crate::texture::{RawWindow, Texture, WideRows};

/// The longest line (texels, SIMD lanes included) [`Parallelogram::rows`] reads.
const RUN_TEXELS: usize = 32;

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
    /// At most this many texels: the lines times `width` (the integers in a closed interval
    /// of length `2h`, with a margin for the ends' rounding). NaN for a NaN ellipse.
    pub reads: f64,
    /// `⌊2h⌋ + 1`, the most texels of one line (meaningless where `reads` is NaN).
    pub width: i32,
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
        let width = floor_i32(2.0 * half_chord + 1e-6) + 1;
        Self {
            xc,
            yc,
            y0,
            y1,
            slope: mxy * inv_myy,
            half_chord,
            inv_myy,
            a2: (2.0 * myy / det) as f32,
            reads: lines * f64::from(width),
            width,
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

    /// The walk along rows (`self` built with `x = u`) in AVX2 and FMA ([`avx2::rows`]), where
    /// the CPU has them and a line, widened to whole SIMD lanes, is at most [`RUN_TEXELS`] texels
    /// long: `(Σ w·T, Σ w)` in f32, reporting [`Self::reads`] texels (lanes past a line's `width`
    /// are read with weight 0 and not counted); `None` otherwise, having read nothing.
    ///
    /// Lines are read straight from the level when the walk lies inside it (a window), from
    /// `wide` (a small level's widened rows, [`Texture::wide_rows`]) when it lies within their
    /// apron, and otherwise as runs of the level with the wrap modes applied
    /// ([`Texture::row_run`]).
    #[inline(always)]
    pub(super) fn rows<P: Probe>(
        &self,
        texture: &Texture,
        wide: Option<&WideRows>,
        poly: &Short,
        probe: &mut P,
    ) -> Option<(Vec4, f32)> {
        #[cfg(target_arch = "x86_64")]
        {
            if !avx2::available() {
                return None;
            }
            let lanes = self.lanes()?;
            let reads = self.reads as u32;
            probe.texel_reads(reads);
            probe.multiplies(reads);
            let (x0, x1) = self.reach(lanes);
            // SAFETY (all three): the CPU has AVX2 and FMA; `lanes` is 4, 6 or a multiple of 8,
            // at most `RUN_TEXELS`; the window is `lanes + 2` texels wide at least.
            if let Some(window) = texture.window(x0, x1, self.y0, self.y1) {
                return Some(unsafe {
                    avx2::rows(self, &mut avx2::InWindow::new(window.raw(), lanes, self), lanes, poly)
                });
            }
            if let Some(wide) = wide.filter(|w| x0 >= -w.apron && x1 < w.span + w.apron) {
                return Some(unsafe {
                    avx2::rows(self, &mut avx2::Wide::new(texture, wide, lanes), lanes, poly)
                });
            }
            Some(unsafe { avx2::rows(self, &mut avx2::Runs::new(texture, lanes), lanes, poly) })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (texture, wide, poly, probe);
            None
        }
    }

    /// The lanes [`Self::rows`] reads a line with: two lines of four lanes per 256-bit weight
    /// vector, four lines of six in three, or whole eight-lane chunks; `None` when there are no
    /// lines or a line is longer than [`RUN_TEXELS`].
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(super) fn lanes(&self) -> Option<i32> {
        if self.y1 < self.y0 || self.width > RUN_TEXELS as i32 {
            return None;
        }
        Some(match self.width {
            ..=4 => 4,
            5 | 6 => 6,
            w => (w + 7) & !7,
        })
    }

    /// The texels `x0..=x1` the row walk's lines of `lanes` texels reach: a line's first texel
    /// moves monotonically with `y`, so those of the first and the last lines, with a texel of
    /// margin on either side.
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(super) fn reach(&self, lanes: i32) -> (i32, i32) {
        let (a, b) = (self.first(self.y0), self.first(self.y1));
        (a.min(b) - 1, a.max(b) + lanes)
    }

    /// [`Self::rows`] for a walk inside `window` ([`Self::reach`] by the walk's lines):
    /// `(Σ w·T, Σ w)`, reporting nothing.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA; `lanes` is [`Self::lanes`]; `window` spans [`Self::reach`]
    /// of it and the walk's lines.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) unsafe fn rows_inside(&self, window: &RawWindow<'_>, lanes: i32, poly: &Short) -> (Vec4, f32) {
        // SAFETY: the caller's promise.
        unsafe { avx2::rows(self, &mut avx2::InWindow::new(*window, lanes, self), lanes, poly) }
    }

    /// [`Self::rows`] for a walk whose lines `source` gives ([`avx2::Started::new`] for the
    /// walk's reach): `(Σ w·T, Σ w)`, reporting nothing.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA; `lanes` is [`Self::lanes`] and `source` was made for it.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) unsafe fn rows_started(
        &self,
        source: &avx2::Started<'_>,
        lanes: i32,
        poly: &Short,
    ) -> (Vec4, f32) {
        // SAFETY: the caller's promise.
        unsafe { avx2::rows(self, &mut { *source }, lanes, poly) }
    }

    /// Line `y`'s first texel, `⌈U* − h⌉` (as [`first_inside`]).
    #[inline(always)]
    fn first(&self, y: i32) -> i32 {
        first_inside(self.xc + self.slope * (f64::from(y) - self.yc) - self.half_chord)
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
    pub(super) fn walk<P: Probe, W: Profile, L: Lines>(
        &self,
        lines: L,
        weights: &W,
        probe: &mut P,
    ) -> (Vec4, f32, f32) {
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

/// True when the CPU has AVX2 and FMA, for which the row walk and the lookups that inline it
/// are compiled (detected once; std caches the answer).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn avx2_available() -> bool {
    avx2::available()
}

/// The walk in AVX2 and FMA (x86-64 CPUs since 2013), chosen at run time.
#[cfg(target_arch = "x86_64")]
pub(super) mod avx2 {
    use std::arch::x86_64::*;
    use std::mem::MaybeUninit;

    use glam::Vec4;

    use super::{Parallelogram, RUN_TEXELS};
    use crate::filter::ewa::line::{Line, Pieces, Run, Span};
    use crate::filter::ewa::weights::Short;
    use crate::probe::Probe;
    use crate::texture::{RawWindow, Rgba, RowStarts, Texture, WideRows};

    /// True when the CPU has AVX2 and FMA (detected once; std caches the answer).
    #[inline(always)]
    pub(super) fn available() -> bool {
        is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
    }

    /// A [`Short`] polynomial's coefficients splatted for eight lanes, highest degree first for
    /// Horner's rule: with `D7` all eight (degree 7); without it seven, the eighth being 0
    /// (degree at most 6, the default Gaussian's), one FMA fewer a weight vector.
    pub(in crate::filter::ewa) struct Coefficients<const D7: bool> {
        /// `c[k]` is the coefficient of `s^(7 − k)`.
        c: [__m256; 8],
    }

    impl<const D7: bool> Coefficients<D7> {
        /// `short`'s coefficients; without `D7` its degree-7 one is not read.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub(in crate::filter::ewa) fn new(short: &Short) -> Self {
            let (even, odd) = short.coefficients();
            let c = [odd[3], even[3], odd[2], even[2], odd[1], even[1], odd[0], even[0]];
            Self { c: c.map(|c| _mm256_set1_ps(c)) }
        }
    }

    /// The weights `W(s)` of eight texels at offsets `t` from their lines' centres, `s = a2·t² + k2`
    /// (`2Q − 1`): [`poly`].
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn weights<const D7: bool>(c: &Coefficients<D7>, a2: __m256, t: __m256, k2: __m256) -> __m256 {
        poly(c, _mm256_fmadd_ps(a2, _mm256_mul_ps(t, t), k2))
    }

    /// The weights `W(s)` of eight texels at `s = 2Q − 1`: Horner's rule in `s`, one FMA a
    /// degree, 0 where `Q ≥ 1`. The same polynomial as [`Short`]'s `E(s²) + s·O(s²)` with a
    /// multiply fewer (the walks issue more than they wait: two chains of half the length
    /// measured no faster), up to f32 rounding.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(in crate::filter::ewa) fn poly<const D7: bool>(c: &Coefficients<D7>, s: __m256) -> __m256 {
        let c = &c.c;
        let mut p = if D7 { _mm256_fmadd_ps(c[0], s, c[1]) } else { c[1] };
        for &ck in &c[2..] {
            p = _mm256_fmadd_ps(p, s, ck);
        }
        let inside = _mm256_cmp_ps::<_CMP_LT_OQ>(s, _mm256_set1_ps(1.0));
        _mm256_and_ps(p, inside)
    }

    /// A stack slot of one cache line, aligned to it.
    #[repr(C, align(64))]
    struct LineAligned([u8; 64]);

    /// Makes the function it is inlined into align its stack frame to a cache line, so that the
    /// 32-byte vectors the walks spill and reload there never straddle two lines. Without it
    /// the frame is aligned to 16 bytes only, and where it lands depends on the call path: the
    /// same machine code measured about 10% slower on two threads in one binary than in another.
    #[inline(always)]
    pub(in crate::filter::ewa) fn align_frame() {
        let mut slot = LineAligned([0; 64]);
        std::hint::black_box(&mut slot);
    }

    /// Where [`rows`] reads its lines: `lanes` texels from `(x0, y)`, as f32s.
    pub(in crate::filter::ewa) trait Source {
        /// The range `x0` is clamped to before [`Source::line`].
        fn bounds(&self) -> (i32, i32);

        /// Line `y`'s texels from `x0`. `slot` (0 to 3) tells the lines in use at once apart.
        ///
        /// # Safety
        /// `y` is one of the walk's lines and `x0` within [`Source::bounds`]; the pointer is
        /// read for `lanes` texels at most, before the next call with the same `slot`.
        unsafe fn line(&mut self, x0: i32, y: i32, slot: usize) -> *const f32;

        /// Lines `y..y + 4` from their first texels `x0` (in slots 0 to 3); those past the
        /// walk's last line (`rest` lines are left, `rest ≥ 1`) read the last one again.
        ///
        /// # Safety
        /// As [`Source::line`] for each line read; asked for the walk's lines in order, `y`
        /// from its first line up by four ([`InWindow`] keeps its rows from one call to the
        /// next).
        #[inline(always)]
        unsafe fn lines(&mut self, x0: __m128i, y: i32, rest: i32) -> [*const f32; 4] {
            let mut first = [0i32; 4];
            // SAFETY: `first` holds four i32s.
            unsafe { _mm_storeu_si128(first.as_mut_ptr().cast(), x0) };
            // SAFETY (each): the caller's promise.
            let p0 = unsafe { self.line(first[0], y, 0) };
            let p1 = if rest > 1 { unsafe { self.line(first[1], y + 1, 1) } } else { p0 };
            let p2 = if rest > 2 { unsafe { self.line(first[2], y + 2, 2) } } else { p1 };
            let p3 = if rest > 3 { unsafe { self.line(first[3], y + 3, 3) } } else { p2 };
            [p0, p1, p2, p3]
        }
    }

    /// Lines inside a window of the level: pointers into it.
    pub(super) struct InWindow<'a> {
        window: RawWindow<'a>,
        lanes: i32,
        /// The texel offsets (from the window's first texel, `i0` subtracted) of the next four
        /// lines' rows: [`Source::lines`] is asked for the walk's lines in order.
        rows: __m128i,
        /// The offset of the walk's last line's row, where the lines past it are held.
        last: __m128i,
        /// `4 · stride`.
        step: __m128i,
    }

    impl<'a> InWindow<'a> {
        /// # Safety
        /// `window` is at least `lanes + 1` texels wide and spans the walk's lines `y0..=y1`;
        /// the CPU has AVX2.
        #[inline(always)]
        pub(super) unsafe fn new(window: RawWindow<'a>, lanes: i32, walk: &Parallelogram) -> Self {
            let stride = window.stride as i32;
            // Offsets of (0, y): an image holds at most 2^28 texels, so i32 lanes hold them.
            let row = |y: i32| (window.origin as i32) + (y - window.j0) * stride - window.i0;
            let first = row(walk.y0);
            Self {
                window,
                lanes,
                rows: _mm_add_epi32(_mm_set1_epi32(first), _mm_setr_epi32(0, stride, 2 * stride, 3 * stride)),
                last: _mm_set1_epi32(row(walk.y1)),
                step: _mm_set1_epi32(4 * stride),
            }
        }
    }

    impl Source for InWindow<'_> {
        /// First texels that keep a line's lanes inside the window. The window has a texel of
        /// margin on either side, so the clamp never moves a line; it keeps every load in bounds
        /// whatever the rounding.
        #[inline(always)]
        fn bounds(&self) -> (i32, i32) {
            (self.window.i0, self.window.i1 - self.lanes + 1)
        }

        #[inline(always)]
        unsafe fn line(&mut self, x0: i32, y: i32, _slot: usize) -> *const f32 {
            let w = &self.window;
            let offset = w.origin + (y - w.j0) as usize * w.stride + (x0 - w.i0) as usize;
            // SAFETY: `(x0, y)` and the `lanes − 1` texels after it are inside the window.
            unsafe { w.texels.as_ptr().add(offset) }.cast::<f32>()
        }

        /// The four lines' offsets in i32 lanes (the next four rows, held at the last one),
        /// then bytes.
        #[target_feature(enable = "avx2")]
        #[inline]
        unsafe fn lines(&mut self, x0: __m128i, _y: i32, _rest: i32) -> [*const f32; 4] {
            let offsets = _mm_add_epi32(_mm_min_epi32(self.rows, self.last), x0);
            self.rows = _mm_add_epi32(self.rows, self.step);
            let bytes = _mm256_slli_epi64::<4>(_mm256_cvtepu32_epi64(offsets));
            let pointers = _mm256_add_epi64(bytes, _mm256_set1_epi64x(self.window.texels.as_ptr() as i64));
            let mut p = [std::ptr::null::<f32>(); 4];
            // SAFETY: four pointers' room; each is `(x0, y + k)`'s texel (`k` capped at the last
            // line), inside the window with the `lanes − 1` after it.
            unsafe { _mm256_storeu_si256(p.as_mut_ptr().cast(), pointers) };
            p
        }
    }

    /// Lines of a small level's widened rows ([`Texture::wide_rows`]): pointers into them.
    pub(super) struct Wide<'a> {
        texture: &'a Texture,
        wide: &'a WideRows,
        lanes: i32,
    }

    impl<'a> Wide<'a> {
        pub(super) fn new(texture: &'a Texture, wide: &'a WideRows, lanes: i32) -> Self {
            Self { texture, wide, lanes }
        }
    }

    impl Source for Wide<'_> {
        /// First texels that keep a line's lanes inside the widened rows (the caller checked
        /// the walk lies within them, with a margin, so the clamp moves no line).
        #[inline(always)]
        fn bounds(&self) -> (i32, i32) {
            (-self.wide.apron, self.wide.span + self.wide.apron - self.lanes)
        }

        #[inline(always)]
        unsafe fn line(&mut self, x0: i32, y: i32, _slot: usize) -> *const f32 {
            let row = self.texture.wide_row(self.wide, y) as usize;
            let offset = row * self.wide.stride + (x0 + self.wide.apron) as usize;
            // SAFETY: `x0` within the bounds, so the `lanes` texels from it lie in the row.
            unsafe { self.wide.texels.as_ptr().add(offset) }.cast::<f32>()
        }
    }

    /// Lines through the wrap modes without copying: pointers from the rows' first texels
    /// ([`RowStarts`]), for walks whose lines leave the level along `t` only (or within its
    /// widened rows' apron).
    #[derive(Clone, Copy)]
    pub(in crate::filter::ewa) struct Started<'a> {
        texels: &'a [Rgba],
        /// From the walk's first line's entry on.
        starts: &'a [i32],
        y0: i32,
        bounds: (i32, i32),
    }

    impl<'a> Started<'a> {
        /// The source for a walk over lines `y0..=y1` reaching columns `x0..=x1`
        /// ([`Parallelogram::reach`] for `lanes`) in `texels`, the texels `starts` was made
        /// for; `None` unless `starts` covers them all.
        #[inline(always)]
        pub(in crate::filter::ewa) fn new(
            texels: &'a [Rgba],
            starts: &'a RowStarts,
            (x0, x1): (i32, i32),
            (y0, y1): (i32, i32),
            lanes: i32,
        ) -> Option<Self> {
            let (lo, hi) = starts.columns;
            if !(lo <= x0 && x1 <= hi && starts.first <= y0 && y0 <= y1 && y1 <= starts.last) {
                return None;
            }
            Some(Self {
                texels,
                starts: &starts.starts[(y0 - starts.first) as usize..],
                y0,
                bounds: (lo, hi - lanes + 1),
            })
        }
    }

    impl Source for Started<'_> {
        /// First texels that keep a line's lanes inside the covered columns (the walk's reach
        /// lies inside them with a texel of margin, so the clamp moves no line).
        #[inline(always)]
        fn bounds(&self) -> (i32, i32) {
            self.bounds
        }

        #[inline(always)]
        unsafe fn line(&mut self, x0: i32, y: i32, _slot: usize) -> *const f32 {
            // SAFETY: `y` is one of the walk's lines and `x0` within the bounds, so the
            // `lanes` texels from it lie in one of the texels' rows.
            unsafe {
                let start = *self.starts.get_unchecked((y - self.y0) as usize);
                self.texels.as_ptr().add((start + x0) as usize).cast::<f32>()
            }
        }

        /// The four lines' starts in one load (the entries past the last row repeat it), then
        /// their texels' offsets in bytes.
        #[target_feature(enable = "avx2")]
        #[inline]
        unsafe fn lines(&mut self, x0: __m128i, y: i32, _rest: i32) -> [*const f32; 4] {
            // SAFETY: `y` is one of the walk's lines, and `starts` holds three entries past
            // the last one.
            let starts = unsafe {
                _mm_loadu_si128(self.starts.as_ptr().add((y - self.y0) as usize).cast::<__m128i>())
            };
            let offsets = _mm_add_epi32(starts, x0);
            let bytes = _mm256_slli_epi64::<4>(_mm256_cvtepu32_epi64(offsets));
            let pointers = _mm256_add_epi64(bytes, _mm256_set1_epi64x(self.texels.as_ptr() as i64));
            let mut p = [std::ptr::null::<f32>(); 4];
            // SAFETY: four pointers' room; each is a line's first texel (or the last line's),
            // with the `lanes − 1` after it in the same row.
            unsafe { _mm256_storeu_si256(p.as_mut_ptr().cast(), pointers) };
            p
        }
    }

    /// Lines anywhere: runs of the level with the wrap modes applied ([`Texture::row_run`]),
    /// copied into a buffer where they leave it.
    pub(super) struct Runs<'a> {
        texture: &'a Texture,
        lanes: usize,
        buffers: [[MaybeUninit<Rgba>; RUN_TEXELS]; 4],
    }

    impl<'a> Runs<'a> {
        /// # Safety
        /// `lanes ≤ RUN_TEXELS`.
        pub(super) unsafe fn new(texture: &'a Texture, lanes: i32) -> Self {
            Self { texture, lanes: lanes as usize, buffers: [[MaybeUninit::uninit(); RUN_TEXELS]; 4] }
        }
    }

    impl Source for Runs<'_> {
        /// Far enough that `x0 + lanes` does not overflow.
        #[inline(always)]
        fn bounds(&self) -> (i32, i32) {
            (-(1 << 30), 1 << 30)
        }

        #[inline(always)]
        unsafe fn line(&mut self, x0: i32, y: i32, slot: usize) -> *const f32 {
            // SAFETY: `slot < 4` and `lanes ≤ RUN_TEXELS` (the constructor's promise).
            let buffer = unsafe { self.buffers.get_unchecked_mut(slot).get_unchecked_mut(..self.lanes) };
            self.texture.row_run(x0, y, buffer).as_ptr().cast::<f32>()
        }
    }

    /// [`Parallelogram::walk`] along rows, for a non-negative short polynomial: `(Σ w·T, Σ w)`
    /// in f32, reporting nothing (the caller reports the reads).
    ///
    /// Lines are set up four at a time in f64 lanes: their first texel `x0 = ⌈U* − h⌉` (ties
    /// up, as [`Parallelogram::line`]), `t0 = x0 − U*` and `k2 = 2V²/myy − 1`. Each line is
    /// read from `x0` as `lanes` texels ([`Source`]), two texels per 256-bit load. A weight
    /// vector's lanes are ordered so that an in-lane broadcast (`vpermilps` with an immediate,
    /// no index register) gives each load its two texels' weights: lanes `k` and `k + 4` weigh
    /// the `k`-th load. Each pair of texels times its weights goes into one of four
    /// accumulators. Lanes past the line's span are outside the ellipse (`t > h`, so `Q > 1`)
    /// and weigh 0. With `lanes = 4` two lines share one weight evaluation (lines past the last
    /// one read it again at `k2 = ∞`, weight 0); with `lanes = 6` four lines' three loads each
    /// share three (lines five and six texels wide: eight lanes would waste a quarter of the
    /// weights and loads); otherwise each line is `lanes / 8` chunks of eight. Where the CPU
    /// has AVX-512F the same walk in 512-bit lanes (`avx512.rs`: four lines of four texels, or
    /// two lines' eight, a weight vector), equal up to f32 rounding.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA; `lanes` is 4, 6 or a multiple of 8, and `source` gives that
    /// many texels a line.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) unsafe fn rows<S: Source>(
        walk: &Parallelogram,
        source: &mut S,
        lanes: i32,
        poly: &Short,
    ) -> (Vec4, f32) {
        if crate::filter::ewa::avx512::available() {
            // SAFETY: the caller's promise, and the CPU has AVX-512F.
            return unsafe { crate::filter::ewa::avx512::rows(walk, source, lanes, poly) };
        }
        // SAFETY (both): the caller's promise.
        match poly.degree7() {
            true => unsafe { rows_with::<S, true>(walk, source, lanes, poly) },
            false => unsafe { rows_with::<S, false>(walk, source, lanes, poly) },
        }
    }

    /// [`rows`] with [`Coefficients`]`<D7>`, for `lanes` of 4, 6 or a multiple of 8 each
    /// compiled apart ([`Steps`]).
    ///
    /// # Safety
    /// As [`rows`].
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn rows_with<S: Source, const D7: bool>(
        walk: &Parallelogram,
        source: &mut S,
        lanes: i32,
        poly: &Short,
    ) -> (Vec4, f32) {
        // SAFETY (all): the caller's promise.
        match lanes {
            4 => unsafe { rows_of::<S, D7, 4>(walk, source, lanes, poly) },
            6 => unsafe { rows_of::<S, D7, 6>(walk, source, lanes, poly) },
            _ => unsafe { rows_of::<S, D7, 8>(walk, source, lanes, poly) },
        }
    }

    /// The lines' set-up in lanes, four lines at a time: line `y`'s first texel is `⌊start +
    /// slope·V⌉`, `t0 = x0 − start − slope·V + shift`, `k2 = scale·V² − 1`, its first texel
    /// clamped to `lo..=hi` (shared with the AVX-512 walk).
    #[derive(Clone, Copy)]
    pub(in crate::filter::ewa) struct LineSetup {
        start: __m256d,
        shift: __m256d,
        slope: __m256d,
        scale: __m256d,
        lo: __m128i,
        hi: __m128i,
    }

    impl LineSetup {
        /// For `walk`'s lines, first texels clamped to `lo..=hi` ([`Source::bounds`]).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub(in crate::filter::ewa) fn new(walk: &Parallelogram, (lo, hi): (i32, i32)) -> Self {
            Self {
                start: _mm256_set1_pd(walk.xc - walk.half_chord + 0.5),
                shift: _mm256_set1_pd(0.5 - walk.half_chord),
                slope: _mm256_set1_pd(walk.slope),
                scale: _mm256_set1_pd(2.0 * walk.inv_myy),
                lo: _mm_set1_epi32(lo),
                hi: _mm_set1_epi32(hi),
            }
        }

        /// The offsets `V` of `walk`'s first four lines from its centre.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub(in crate::filter::ewa) fn first_offsets(walk: &Parallelogram) -> __m256d {
            _mm256_add_pd(_mm256_set1_pd(f64::from(walk.y0) - walk.yc), _mm256_setr_pd(0.0, 1.0, 2.0, 3.0))
        }

        /// Lines at offsets `dy`: `x0` (clamped), `t0` and `k2`; with `TAIL` those past the
        /// `rest` that are the walk's get `k2 = ∞` (weight nothing).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub(in crate::filter::ewa) fn at<const TAIL: bool>(
            &self,
            dy: __m256d,
            rest: i32,
        ) -> (__m128i, __m128, __m128) {
            let first = _mm256_fmadd_pd(self.slope, dy, self.start);
            let x0 = _mm_min_epi32(_mm_max_epi32(_mm256_cvtpd_epi32(first), self.lo), self.hi);
            let t0 = _mm256_cvtpd_ps(_mm256_add_pd(_mm256_sub_pd(_mm256_cvtepi32_pd(x0), first), self.shift));
            let mut k2 =
                _mm256_cvtpd_ps(_mm256_fmsub_pd(_mm256_mul_pd(dy, dy), self.scale, _mm256_set1_pd(1.0)));
            if TAIL {
                let past =
                    _mm_castsi128_ps(_mm_cmpgt_epi32(_mm_setr_epi32(0, 1, 2, 3), _mm_set1_epi32(rest - 1)));
                k2 = _mm_blendv_ps(k2, _mm_set1_ps(f32::INFINITY), past);
            }
            (x0, t0, k2)
        }
    }

    /// What every four-line step of a row walk shares: the weights' coefficients and the lines'
    /// set-up.
    struct Steps<const D7: bool> {
        c: Coefficients<D7>,
        a2: __m256,
        lines: LineSetup,
        /// `lanes` (a multiple of 8 where the walk reads eight-lane chunks).
        lanes: i32,
    }

    /// [`rows_with`] for `LANES` of 4, 6 or 8 (any multiple of 8): the steps of four lines,
    /// then the one with the last lines, where fewer are left.
    ///
    /// # Safety
    /// As [`rows`], with `LANES` the walk's `lanes` (8 for any multiple of 8).
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn rows_of<S: Source, const D7: bool, const LANES: i32>(
        walk: &Parallelogram,
        source: &mut S,
        lanes: i32,
        poly: &Short,
    ) -> (Vec4, f32) {
        align_frame();
        let k = Steps::<D7> {
            c: Coefficients::<D7>::new(poly),
            a2: _mm256_set1_ps(walk.a2),
            lines: LineSetup::new(walk, source.bounds()),
            lanes,
        };
        let mut dy = LineSetup::first_offsets(walk);
        let mut acc: Accumulators = [_mm256_setzero_ps(); 2];
        let mut weight = _mm256_setzero_ps();
        let lines = walk.y1 - walk.y0 + 1;
        let mut y = walk.y0;
        // SAFETY (both): the lines are the walk's, in order.
        for _ in 0..lines / 4 {
            unsafe { step::<S, D7, LANES, false>(&k, source, y, 4, dy, &mut acc, &mut weight) };
            dy = _mm256_add_pd(dy, _mm256_set1_pd(4.0));
            y += 4;
        }
        if lines % 4 != 0 {
            unsafe { step::<S, D7, LANES, true>(&k, source, y, lines % 4, dy, &mut acc, &mut weight) };
        }
        totals(&acc, weight)
    }

    /// One step of [`rows_of`]: lines `y..y + 4` at offsets `dy` from the centre, `rest` of
    /// them the walk's (4 unless `TAIL`), weighed into `acc` and `weight`.
    ///
    /// # Safety
    /// As [`rows_of`]; `y` is the walk's first line or four after the last step's.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn step<S: Source, const D7: bool, const LANES: i32, const TAIL: bool>(
        k: &Steps<D7>,
        source: &mut S,
        y: i32,
        rest: i32,
        dy: __m256d,
        acc: &mut Accumulators,
        weight: &mut __m256,
    ) {
        let (c, a2) = (&k.c, k.a2);
        // Lines y to y + 3: x0 (clamped), t0 and k2 (∞ past y1: they weigh nothing).
        let (x0, t0, k2) = k.lines.at::<TAIL>(dy, rest);
        // SAFETY: the lines are the walk's, `x0` clamped.
        let p = unsafe { source.lines(x0, y, rest) };
        if LANES == 4 {
            // Lanes 0..4 hold texels 0, 0, 2, 2 of the first and the second line in turn,
            // lanes 4..8 texels 1, 1, 3, 3: loads (pa, pb, pa + 2, pb + 2) get lanes
            // (0|4, 1|5, 2|6, 3|7), and a line pair's t0 and k2 are one in-lane shuffle.
            let offsets = _mm256_setr_ps(0.0, 0.0, 2.0, 2.0, 1.0, 1.0, 3.0, 3.0);
            let (t0, k2) = (_mm256_set_m128(t0, t0), _mm256_set_m128(k2, k2));
            let t = _mm256_add_ps(_mm256_castpd_ps(_mm256_movedup_pd(_mm256_castps_pd(t0))), offsets);
            let w = weights(c, a2, t, _mm256_castpd_ps(_mm256_movedup_pd(_mm256_castps_pd(k2))));
            *weight = _mm256_add_ps(*weight, w);
            // SAFETY (both): within the lines' four texels.
            unsafe { accumulate(acc, w, [p[0], p[1], p[0].add(8), p[1].add(8)]) };
            if !TAIL || rest > 2 {
                let t = _mm256_add_ps(_mm256_permute_ps::<0xEE>(t0), offsets);
                let w = weights(c, a2, t, _mm256_permute_ps::<0xEE>(k2));
                *weight = _mm256_add_ps(*weight, w);
                unsafe { accumulate(acc, w, [p[2], p[3], p[2].add(8), p[3].add(8)]) };
            }
        } else if LANES == 6 {
            // Four lines of three loads (two texels each) in three weight vectors: vector
            // `v`'s loads are the step's loads 4v..4v + 4, load `j` texels 2(j mod 3) and
            // 2(j mod 3) + 1 of line ⌊j/3⌋, in lanes `k` and `k + 4` for `j = 4v + k`.
            let (t0, k2) = (_mm256_castps128_ps256(t0), _mm256_castps128_ps256(k2));
            let lines = [
                _mm256_setr_epi32(0, 0, 0, 1, 0, 0, 0, 1),
                _mm256_setr_epi32(1, 1, 2, 2, 1, 1, 2, 2),
                _mm256_setr_epi32(2, 3, 3, 3, 2, 3, 3, 3),
            ];
            let offsets = [
                _mm256_setr_ps(0.0, 2.0, 4.0, 0.0, 1.0, 3.0, 5.0, 1.0),
                _mm256_setr_ps(2.0, 4.0, 0.0, 2.0, 3.0, 5.0, 1.0, 3.0),
                _mm256_setr_ps(4.0, 0.0, 2.0, 4.0, 5.0, 1.0, 3.0, 5.0),
            ];
            // SAFETY (all): within the lines' six texels.
            let loads = unsafe {
                [
                    [p[0], p[0].add(8), p[0].add(16), p[1]],
                    [p[1].add(8), p[1].add(16), p[2], p[2].add(8)],
                    [p[2].add(16), p[3], p[3].add(8), p[3].add(16)],
                ]
            };
            // Lines past y1 weigh nothing (k2 = ∞): a vector of them alone is skipped.
            let vectors = if TAIL { (3 * rest as usize).div_ceil(4) } else { 3 };
            for v in 0..vectors {
                let t = _mm256_add_ps(_mm256_permutevar8x32_ps(t0, lines[v]), offsets[v]);
                let w = weights(c, a2, t, _mm256_permutevar8x32_ps(k2, lines[v]));
                *weight = _mm256_add_ps(*weight, w);
                unsafe { accumulate(acc, w, loads[v]) };
            }
        } else {
            // Texels 0, 2, 4, 6 in lanes 0..4, 1, 3, 5, 7 in lanes 4..8.
            let offsets = _mm256_setr_ps(0.0, 2.0, 4.0, 6.0, 1.0, 3.0, 5.0, 7.0);
            let (mut starts, mut constants) = ([0f32; 4], [0f32; 4]);
            // SAFETY: four f32s each.
            unsafe {
                _mm_storeu_ps(starts.as_mut_ptr(), t0);
                _mm_storeu_ps(constants.as_mut_ptr(), k2);
            }
            for (line, &p) in p.iter().enumerate().take(rest.min(4) as usize) {
                let k2 = _mm256_set1_ps(constants[line]);
                let mut t = _mm256_add_ps(_mm256_set1_ps(starts[line]), offsets);
                for chunk in 0..(k.lanes / 8) as usize {
                    let w = weights(c, a2, t, k2);
                    *weight = _mm256_add_ps(*weight, w);
                    // SAFETY: within the line's texels.
                    unsafe {
                        let p = p.add(32 * chunk);
                        accumulate(acc, w, [p, p.add(8), p.add(16), p.add(24)]);
                    }
                    t = _mm256_add_ps(t, _mm256_set1_ps(8.0));
                }
            }
        }
    }

    /// The accumulators [`accumulate`] sums into: two, so that a loop holding the eight
    /// coefficients, the accumulators and its own vectors fits the sixteen registers (with four
    /// the register allocator spilled coefficients and shuffled the rest every iteration); the
    /// dependency of one FMA on the one two loads before it is shorter than a loop's iteration.
    pub(in crate::filter::ewa) type Accumulators = [__m256; 2];

    /// Four loads of two texels at `p`, each pair times its weights, lanes `k` and `k + 4` of
    /// `w` (broadcast in-lane), into `acc[k mod 2]`.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA; each `p[k]` is readable for eight f32s.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(in crate::filter::ewa) unsafe fn accumulate(acc: &mut Accumulators, w: __m256, p: [*const f32; 4]) {
        // SAFETY (each): the caller's promise.
        unsafe {
            acc[0] = _mm256_fmadd_ps(_mm256_loadu_ps(p[0]), _mm256_permute_ps::<0x00>(w), acc[0]);
            acc[1] = _mm256_fmadd_ps(_mm256_loadu_ps(p[1]), _mm256_permute_ps::<0x55>(w), acc[1]);
            acc[0] = _mm256_fmadd_ps(_mm256_loadu_ps(p[2]), _mm256_permute_ps::<0xAA>(w), acc[0]);
            acc[1] = _mm256_fmadd_ps(_mm256_loadu_ps(p[3]), _mm256_permute_ps::<0xFF>(w), acc[1]);
        }
    }

    /// `(Σ w·T, Σ w)` from [`accumulate`]'s accumulators (two texels each) and the weights'
    /// lanes.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(in crate::filter::ewa) fn totals(acc: &Accumulators, weight: __m256) -> (Vec4, f32) {
        let sum = _mm256_add_ps(acc[0], acc[1]);
        let sum = _mm_add_ps(_mm256_castps256_ps128(sum), _mm256_extractf128_ps::<1>(sum));
        let w4 = _mm_add_ps(_mm256_castps256_ps128(weight), _mm256_extractf128_ps::<1>(weight));
        (Vec4::from(sum), Vec4::from(w4).element_sum())
    }

    /// [`Parallelogram::walk`] for a non-negative short polynomial: `(Σ w·T, Σ w)` in f32.
    ///
    /// Per line, in pieces that are slices of the level ([`Pieces`]: the whole line inside it,
    /// two pieces across a repeat period's end, texel by texel past an edge), eight texels at a
    /// time: their weights from Horner's rule in `s` ([`poly`]) in 256-bit lanes (FMA), zero
    /// where `Q ≥ 1` or past the piece's end; then each texel times its broadcast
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
    use crate::filter::ellipse::{Axes, Ellipse};
    use crate::filter::ewa::uniform;
    use crate::filter::ewa::weights::{Weights, WithProfile};
    use crate::kernel::Kernel;
    use crate::probe::CountingProbe;
    use crate::texture::{Wrap, WrapMode};
    use crate::Image;

    /// The AVX2 weights of both instances, the odd chain of three coefficients (degree at
    /// most 6, the default Gaussian's) and of four (degree 7), equal the four-lane evaluation
    /// of the same polynomial within a few f32 ulps, 0 at and past `s = 1` and for NaN.
    #[test]
    fn eight_lane_weights_of_either_degree_equal_the_four_lane_ones() {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::*;
            if !avx2::available() {
                eprintln!("no AVX2 and FMA: the four-lane weights alone");
                return;
            }
            let default = Weights::new(Kernel::default());
            let gaussian = *default.short_unsigned().expect("the default Gaussian is short");
            assert!(!gaussian.degree7(), "the default Gaussian has degree 6");
            let seventh = Short::from_coefficients([0.4, -0.3, 0.2, 0.15, -0.1, 0.05, 0.02, -0.03]);
            assert!(seventh.degree7());
            let mut next = uniform(5);
            #[target_feature(enable = "avx2,fma")]
            unsafe fn eight<const D7: bool>(short: &Short, s: [f32; 8]) -> [f32; 8] {
                let c = avx2::Coefficients::<D7>::new(short);
                // SAFETY: eight f32s each way.
                unsafe {
                    let w = avx2::poly(&c, _mm256_loadu_ps(s.as_ptr()));
                    let mut out = [0f32; 8];
                    _mm256_storeu_ps(out.as_mut_ptr(), w);
                    out
                }
            }
            for short in [gaussian, seventh] {
                for k in 0..500 {
                    let mut s = [0f32; 8].map(|_| (2.4 * next() - 1.2) as f32);
                    if k == 0 {
                        s[..4].copy_from_slice(&[1.0, -1.0, f32::NAN, 0.0]);
                    }
                    // SAFETY (both): the CPU has AVX2 and FMA.
                    let got = match short.degree7() {
                        true => unsafe { eight::<true>(&short, s) },
                        false => unsafe { eight::<false>(&short, s) },
                    };
                    for (lane, (&s, &w)) in s.iter().zip(&got).enumerate() {
                        let want = short.at(Vec4::splat(s)).x;
                        assert!((w - want).abs() <= 4e-7, "lane {lane}, s = {s}: {w} vs {want}");
                        if s >= 1.0 || s.is_nan() {
                            assert_eq!(w, 0.0, "s = {s}");
                        }
                    }
                }
            }
        }
    }

    /// The eight-lane walk (AVX2 and FMA where the CPU has them; this machine's answer is
    /// printed), over the texture's pieces and over a window where the walk lies inside the
    /// level, gives the four-lane walk's sums within 1e-5 of the weight sum (FMA rounding in
    /// f32; texels in [0, 1)) and reads the same texels, for rows and columns, every wrap mode,
    /// and ellipses inside the level, across a repeat period's end and past its edges.
    #[test]
    fn eight_lane_walk_equals_the_four_lane_walk() {
        #[cfg(target_arch = "x86_64")]
        eprintln!("AVX2 and FMA: {}", avx2::available());
        let mut next = uniform(11);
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
                let Ellipse { m00, m01, m11 } =
                    Ellipse::from_axes(&Axes { major: a, minor: b, dir: (angle.cos(), angle.sin()) });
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

    /// The row walk ([`Parallelogram::rows`]: AVX2 and FMA where the CPU has them) gives the
    /// four-lane walk's sums within 1e-5 of the weight sum and reports exactly `reads` texels,
    /// for every wrap mode and ellipses inside the level, across its edges and repeat periods
    /// and far outside it, through each of its sources: a window of the level, the widened
    /// rows of a small level, and runs copied across the edge.
    #[test]
    fn row_walk_equals_the_four_lane_walk() {
        crate::filter::ewa::each_isa(|isa| {
            let mut next = uniform(5);
            let image = Image::from_fn(37, 23, |i, j| {
                glam::Vec4::new(
                    (i * 7 % 11) as f32 / 11.0,
                    (j % 5) as f32 / 5.0,
                    ((i + j) % 3) as f32 / 3.0,
                    1.0,
                )
            })
            .unwrap();
            struct Rowwise<'a> {
                walk: &'a Parallelogram,
                texture: &'a Texture,
                wide: Option<&'a crate::texture::WideRows>,
            }
            impl WithProfile for Rowwise<'_> {
                type Output = (Option<(Vec4, f32, u64)>, (Vec4, f32));
                fn run<W: Profile>(self, weights: &W) -> Self::Output {
                    let mut probe = CountingProbe::new();
                    let rows = weights
                        .short()
                        .and_then(|poly| self.walk.rows(self.texture, self.wide, poly, &mut probe))
                        .map(|(s, w)| (s, w, probe.pending_texel_reads()));
                    let (s, w, _) = self.walk.walk(Rows(self.texture), weights, &mut CountingProbe::new());
                    (rows, (s, w))
                }
            }
            let weights = Weights::new(Kernel::default());
            let (mut walked, mut cases) = (0, 0);
            // Walks with lines of four lanes, six, and whole eight-lane chunks.
            let mut by_lanes = [0; 3];
            for wrap in Wrap::ALL {
                let texture =
                    Texture::new(image.clone(), WrapMode::uniform(wrap).with_border(Vec4::splat(0.5)));
                let wide = texture.wide_rows(64);
                for k in 0..600 {
                    let (a, b, angle) =
                        (1.0 + 12.0 * next(), 1.0 + 3.0 * next(), std::f64::consts::PI * next());
                    let Ellipse { m00, m01, m11 } =
                        Ellipse::from_axes(&Axes { major: a, minor: b, dir: (angle.cos(), angle.sin()) });
                    // Mostly near the level, some far outside it.
                    let far = if k % 10 == 0 { 300.0 } else { 1.0 };
                    let (uc, vc) = ((-20.0 + 77.0 * next()) * far, (-15.0 + 53.0 * next()) * far);
                    let walk = Parallelogram::new(m00, m01, m11, uc, vc, m11.sqrt());
                    for with_wide in [Some(&wide), None] {
                        let (rows, (s4, w4)) =
                            weights.with(Rowwise { walk: &walk, texture: &texture, wide: with_wide });
                        cases += 1;
                        let Some((s, w, reads)) = rows else { continue };
                        walked += 1;
                        by_lanes[match walk.lanes() {
                            Some(4) => 0,
                            Some(6) => 1,
                            _ => 2,
                        }] += 1;
                        let case =
                            format!("{isa} {wrap} ({m00:.2}, {m01:.2}, {m11:.2}) at ({uc:.2}, {vc:.2})");
                        assert_eq!(reads as f64, walk.reads, "{case}: reads");
                        assert!((w - w4).abs() <= 1e-5 * w4.max(1.0), "{case}: {w} vs {w4}");
                        assert!((s - s4).abs().max_element() <= 1e-5 * w4.max(1.0), "{case}: {s} vs {s4}");
                    }
                }
            }
            assert_eq!(cases, 4800);
            #[cfg(target_arch = "x86_64")]
            if avx2::available() {
                // Every line fits the walk's 32 lanes here but the longest ones.
                assert!(walked > 4000, "{walked} walks");
                assert!(by_lanes.iter().all(|&n| n > 400), "walks by lanes (4, 6, 8k): {by_lanes:?}");
            }
        });
    }

    /// Lines through the rows' starts ([`avx2::Started`]) give exactly the sums of the same
    /// walk's lines copied through the wrap modes ([`avx2::Runs`]), for every wrap mode, from
    /// the level's own rows (walks across its edges along `t`; under a border along `t` only
    /// those inside its rows are taken) and from its widened rows (walks across any edge
    /// within their apron).
    #[test]
    fn started_lines_equal_the_copied_runs() {
        #[cfg(target_arch = "x86_64")]
        {
            if !avx2::available() {
                eprintln!("no AVX2 and FMA: no started lines");
                return;
            }
            crate::filter::ewa::each_isa(|isa| {
                let mut next = uniform(17);
                let image = Image::from_fn(37, 23, |i, j| {
                    glam::Vec4::new(
                        (i * 5 % 13) as f32 / 13.0,
                        (j % 7) as f32 / 7.0,
                        ((i + 2 * j) % 3) as f32,
                        1.0,
                    )
                })
                .unwrap();
                let weights = Weights::new(Kernel::default());
                let poly = weights.short_unsigned().expect("the default Gaussian is a short polynomial");
                for wrap in Wrap::ALL {
                    let texture =
                        Texture::new(image.clone(), WrapMode::uniform(wrap).with_border(Vec4::splat(0.5)));
                    let wide = texture.wide_rows(64);
                    let own = (texture.image().texels(), texture.row_starts(64));
                    let widened = (&wide.texels[..], texture.wide_row_starts(&wide, 64));
                    let (mut across_t, mut across_s) = (0, 0);
                    for _ in 0..800 {
                        let (a, b, angle) =
                            (1.0 + 14.0 * next(), 1.0 + 3.0 * next(), std::f64::consts::PI * next());
                        let Ellipse { m00, m01, m11 } =
                            Ellipse::from_axes(&Axes { major: a, minor: b, dir: (angle.cos(), angle.sin()) });
                        let (uc, vc) = (-10.0 + 57.0 * next(), -10.0 + 43.0 * next());
                        let walk = Parallelogram::new(m00, m01, m11, uc, vc, m11.sqrt());
                        let Some(lanes) = walk.lanes() else { continue };
                        let reach = walk.reach(lanes);
                        let outside_t = walk.y0 < 0 || walk.y1 >= 23;
                        let outside_s = reach.0 < 0 || reach.1 >= 37;
                        for (k, (texels, starts)) in
                            [(own.0, &own.1), (widened.0, &widened.1)].into_iter().enumerate()
                        {
                            let Some(source) =
                                avx2::Started::new(texels, starts, reach, (walk.y0, walk.y1), lanes)
                            else {
                                continue;
                            };
                            let case = format!(
                                "{isa} {wrap} {k} ({m00:.2}, {m01:.2}, {m11:.2}) at ({uc:.2}, {vc:.2})"
                            );
                            // SAFETY (both): the CPU has AVX2 and FMA; `lanes` is the walk's.
                            let got = unsafe { walk.rows_started(&source, lanes, poly) };
                            let want = unsafe {
                                avx2::rows(&walk, &mut avx2::Runs::new(&texture, lanes), lanes, poly)
                            };
                            assert_eq!(got, want, "{case}");
                            if k == 0 {
                                assert!(!outside_s, "{case}: own rows across the edge along s");
                                assert!(!(outside_t && wrap == Wrap::Border), "{case}: border rows");
                            }
                            across_t += usize::from(outside_t);
                            across_s += usize::from(outside_s);
                        }
                    }
                    assert!(
                        across_t > 200 && across_s > 200,
                        "{wrap}: {across_t} across t, {across_s} across s"
                    );
                }
            });
        }
    }
}
