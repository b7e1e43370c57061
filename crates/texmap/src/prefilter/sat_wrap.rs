//! The integral of a wrap-extended texture along one axis, as a linear operator on the columns
//! (or rows) of a summed-area table (ALGORITHMS.md §5, "Wrap modes"; derived here).
//!
//! Write `S[k]` for table column `k` (`0 ≤ k ≤ N`, `S[0] = 0`): the integral of the texture from
//! 0 to the texel corner `k`. The integral of the wrap-extended texture over `[x0, x1]` is a
//! short sum `Σ w_m · (S[hi_m] − S[lo_m])` of *differences* of table columns, each the exact
//! integral over a run of whole texels `[lo_m, hi_m)`, with real weights:
//!
//! - **repeat**: tiles of length `N`; the first partial tile `[t0, N)`, `m − 1` full tiles
//!   `[0, N)` with weight `m − 1`, and the last partial tile `[0, t1)`;
//! - **mirror**: the same tiles with every odd tile reversed (tile-local `t` reads texture
//!   coordinate `N − t`), so a partial odd tile is `[0, N − t0)` or `[N − t1, N)`;
//! - **clamp**: the edge texel repeats, so beyond an edge the integral grows linearly by the edge
//!   column: `x0 < 0` adds `(−x0)·[0, 1)`, `x1 > N` adds `(x1 − N)·[N − 1, N)`;
//! - **border**: the texture minus the border colour `b`, zero-extended (coordinates clamped to
//!   `[0, N]`); the caller adds `b` times the area outside, from [`AxisOperator::inside`].
//!
//! A partial texel at a real coordinate contributes its fraction of a one-texel difference
//! (bilinear interpolation of the table is exact for a piecewise-constant texture). The 2-D
//! integral is the tensor product of the two axes' operators. Differences, not raw columns, are
//! what keep the result exact: every term is an exact integer box sum of the fixed-point table,
//! however far the rectangle lies from the origin.

use crate::texture::Wrap;

/// The most distinct table indices one axis operator reads (a straddling repeat or mirror
/// span: `{k0, k0+1, N, k1, k1+1}` and the structural zero `0`).
pub(crate) const MAX_ENDS: usize = 6;
/// The most difference terms one axis operator holds (clamp beyond both edges: left edge,
/// three pieces inside, right edge).
pub(crate) const MAX_TERMS: usize = 5;

/// Coordinates are clamped to `±2^50` texels: beyond that an f32 footprint has no fractional
/// precision left, and `floor` by integer conversion stays exact.
const LIMIT: f64 = (1u64 << 50) as f64;

/// `⌊x⌋` for `|x| < 2^51` (NaN stays NaN), without the libm call `f64::floor` is on baseline
/// x86-64 or the range checks of a saturating `as i64`: adding and removing `1.5·2^52` rounds
/// to the nearest integer (the sum's unit is 1), then one step down where that rounded up.
#[inline(always)]
pub(crate) fn floor(x: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    let r = (x + MAGIC) - MAGIC;
    // Branch-free: whether rounding went up is a coin toss for real-valued corners.
    r - f64::from(u8::from(r > x))
}

/// `x` clamped to `±LIMIT` (NaN stays NaN, which every later step turns into some index
/// without panicking).
#[inline(always)]
pub(crate) fn sanitize(x: f64) -> f64 {
    x.clamp(-LIMIT, LIMIT)
}

/// One axis of a rectangle: the integral of the wrap-extended texture over `[x0, x1]` as
/// `Σ w_m · (S[ends[hi_m]] − S[ends[lo_m]])`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct AxisOperator {
    /// Distinct table indices the terms use (index 0 included when used; it is never read,
    /// its column being zero).
    pub ends: [u32; MAX_ENDS],
    pub n_ends: usize,
    /// Each term's lower and upper index, as positions in `ends`.
    pub lo: [u8; MAX_TERMS],
    pub hi: [u8; MAX_TERMS],
    /// Each term's weight.
    pub w: [f64; MAX_TERMS],
    pub n_terms: usize,
    /// Length of the part of `[x0, x1]` that reads the texture rather than the border colour:
    /// `x1 − x0` unless the axis wraps with [`Wrap::Border`].
    pub inside: f64,
}

impl AxisOperator {
    const EMPTY: Self = Self {
        ends: [0; MAX_ENDS],
        n_ends: 0,
        lo: [0; MAX_TERMS],
        hi: [0; MAX_TERMS],
        w: [0.0; MAX_TERMS],
        n_terms: 0,
        inside: 0.0,
    };

    /// The position of index `k` in `ends`, added if new.
    #[inline]
    fn slot(&mut self, k: u32) -> u8 {
        for (p, &e) in self.ends[..self.n_ends].iter().enumerate() {
            if e == k {
                return p as u8;
            }
        }
        // Capacity: every constructor below adds at most MAX_ENDS distinct indices.
        let p = self.n_ends.min(MAX_ENDS - 1);
        self.ends[p] = k;
        self.n_ends = p + 1;
        p as u8
    }

    /// Add `w · (S[hi] − S[lo])`; empty runs and zero weights add nothing.
    #[inline]
    fn push(&mut self, lo: u32, hi: u32, w: f64) {
        if lo == hi || w == 0.0 || self.n_terms == MAX_TERMS {
            return;
        }
        let (a, b) = (self.slot(lo), self.slot(hi));
        let m = self.n_terms;
        self.lo[m] = a;
        self.hi[m] = b;
        self.w[m] = w;
        self.n_terms = m + 1;
    }

    /// Add the integral of the texture itself over `[a, b] ⊂ [0, n]` (real), `a ≤ b`: the whole
    /// texels as one difference, the partial texels at either end by their fractions.
    #[inline]
    fn push_texture(&mut self, a: f64, b: f64, n: u32) {
        let (ka, fa) = split_run(a, n);
        let (kb, fb) = split_run(b, n);
        if ka == kb {
            self.push(ka, ka + 1, fb - fa);
            return;
        }
        let mut start = ka;
        if fa > 0.0 {
            self.push(ka, ka + 1, 1.0 - fa);
            start = ka + 1;
        }
        self.push(start, kb, 1.0);
        if fb > 0.0 {
            self.push(kb, kb + 1, fb);
        }
    }

    /// The operator of the texture itself over `[a, b] ⊂ [0, n]`.
    pub fn texture(a: f64, b: f64, n: u32) -> Self {
        let mut op = Self::EMPTY;
        op.push_texture(a, b, n);
        op.inside = b - a;
        op
    }
}

/// `x ∈ [0, n]` as a texel index `k ≤ n − 1` and a fraction `x − k ∈ [0, 1]` (the far edge
/// `x = n` is texel `n − 1` at fraction 1, so `k + 1` is always a table index).
#[inline(always)]
pub(crate) fn split(x: f64, n: u32) -> (u32, f64) {
    let k = floor(x).clamp(0.0, f64::from(n - 1));
    (index(k), x - k)
}

/// An integer-valued `x ∈ [0, 2^32)` as `u32`, exactly: `x + 2^52` holds `x` in the low bits of
/// its mantissa (two instructions, where a saturating `as u32` takes about seven). Other inputs
/// give some index, never a panic.
#[inline(always)]
pub(crate) fn index(x: f64) -> u32 {
    (x + 4_503_599_627_370_496.0).to_bits() as u32
}

/// `x ∈ [0, n]` as a table index `k ≤ n` and a fraction `x − k ∈ [0, 1)`, zero when `k = n`
/// (so a run ending on a texel corner needs no partial term).
#[inline(always)]
fn split_run(x: f64, n: u32) -> (u32, f64) {
    let k = (floor(x).max(0.0) as u32).min(n);
    (k, (x - f64::from(k)).max(0.0))
}

/// How one axis of a rectangle reads the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum AxisSpan {
    /// `[x0, x1] ⊂ [0, N]` once whole periods are removed (and an odd mirror tile flipped): the
    /// plain four-corner case.
    Interior(f64, f64),
    /// `[x0, x1]` (sanitized) straddles an edge or a period boundary: read through the general
    /// operator, [`WrapAxis::operator`].
    General(f64, f64),
}

/// One axis's wrap mode and size, with what the operators need precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WrapAxis {
    pub wrap: Wrap,
    pub size: u32,
    size_f: f64,
    inv_size: f64,
}

impl WrapAxis {
    pub fn new(wrap: Wrap, size: u32) -> Self {
        let size_f = f64::from(size);
        Self { wrap, size, size_f, inv_size: 1.0 / size_f }
    }

    /// `x = m·N + t` with a whole number of tiles `m` and `t ∈ [0, N)`.
    #[inline(always)]
    fn tile(&self, x: f64) -> (f64, f64) {
        let n = self.size_f;
        let mut m = floor(x * self.inv_size);
        let mut t = x - m * n;
        // The product rounds; move by one tile when the remainder left [0, N).
        if t < 0.0 {
            t += n;
            m -= 1.0;
        }
        if t >= n {
            t -= n;
            m += 1.0;
        }
        (m, t.max(0.0))
    }

    /// Whether tile `m` reads the texture forwards (always for repeat; even tiles for mirror).
    #[inline(always)]
    fn forward(&self, m: f64) -> bool {
        self.wrap != Wrap::Mirror || (m as i64) & 1 == 0
    }

    /// `[x0, x1]` (sanitized, `x0 ≤ x1`) as an interval of `[0, N]` when it lies inside the
    /// texture once whole periods are removed (and an odd mirror tile flipped).
    #[inline(always)]
    pub fn interior(&self, x0: f64, x1: f64) -> Option<(f64, f64)> {
        let n = self.size_f;
        match self.wrap {
            Wrap::Repeat | Wrap::Mirror => {
                let (m0, t0) = self.tile(x0);
                let t1 = x1 - m0 * n;
                if t1 > n {
                    return None;
                }
                // Rounding cannot make t1 < t0 (both are x − m0·n, rounded monotonically).
                Some(if self.forward(m0) { (t0, t1) } else { (n - t1, n - t0) })
            }
            Wrap::Clamp | Wrap::Border => (x0 >= 0.0 && x1 <= n).then_some((x0, x1)),
        }
    }

    /// Classify `[x0, x1]` (sanitized, `x0 ≤ x1`).
    #[inline(always)]
    pub fn span(&self, x0: f64, x1: f64) -> AxisSpan {
        match self.interior(x0, x1) {
            Some((a, b)) => AxisSpan::Interior(a, b),
            None => AxisSpan::General(x0, x1),
        }
    }

    /// The general operator of a span.
    #[inline]
    pub fn span_operator(&self, span: &AxisSpan) -> AxisOperator {
        match *span {
            AxisSpan::Interior(a, b) => AxisOperator::texture(a, b, self.size),
            AxisSpan::General(a, b) => self.operator(a, b),
        }
    }

    /// The length of `[x0, x1]` (sanitized, `x0 ≤ x1`) that reads the texture rather than the
    /// border colour.
    #[inline]
    pub fn inside(&self, x0: f64, x1: f64) -> f64 {
        match self.wrap {
            Wrap::Border => (x1.min(self.size_f) - x0.max(0.0)).max(0.0),
            _ => x1 - x0,
        }
    }

    /// The general operator of `[x0, x1]` (sanitized, `x0 ≤ x1`), whatever the case.
    pub fn operator(&self, x0: f64, x1: f64) -> AxisOperator {
        let (n, nf) = (self.size, self.size_f);
        let mut op = AxisOperator::EMPTY;
        op.inside = x1 - x0;
        match self.wrap {
            Wrap::Repeat | Wrap::Mirror => {
                let (m0, t0) = self.tile(x0);
                let t1 = x1 - m0 * nf;
                if t1 <= nf {
                    if self.forward(m0) {
                        op.push_texture(t0, t1, n);
                    } else {
                        op.push_texture(nf - t1, nf - t0, n);
                    }
                    return op;
                }
                let (m1, t1) = self.tile(t1);
                // The rest of the first tile, the whole tiles, the start of the last tile.
                if self.forward(m0) {
                    op.push_texture(t0, nf, n);
                } else {
                    op.push_texture(0.0, nf - t0, n);
                }
                op.push(0, n, m1 - 1.0);
                if t1 > 0.0 {
                    if self.forward(m0 + m1) {
                        op.push_texture(0.0, t1, n);
                    } else {
                        op.push_texture(nf - t1, nf, n);
                    }
                }
            }
            Wrap::Clamp => {
                // Left of 0 the edge column repeats, as does the last one right of N.
                op.push(0, 1, (x1.min(0.0) - x0).max(0.0));
                let (a, b) = (x0.clamp(0.0, nf), x1.clamp(0.0, nf));
                if b > a {
                    op.push_texture(a, b, n);
                }
                op.push(n - 1, n, (x1 - x0.max(nf)).max(0.0));
            }
            Wrap::Border => {
                let (a, b) = (x0.clamp(0.0, nf), x1.clamp(0.0, nf));
                if b > a {
                    op.push_texture(a, b, n);
                }
                op.inside = b - a;
            }
        }
        op
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The operator applied to a 1-D table of `values`, against a direct sum over texels with
    /// the wrap applied to each.
    fn check(wrap: Wrap, values: &[f64], x0: f64, x1: f64) {
        let n = values.len() as u32;
        let table: Vec<f64> = std::iter::once(0.0)
            .chain(values.iter().scan(0.0, |s, v| {
                *s += v;
                Some(*s)
            }))
            .collect();
        let axis = WrapAxis::new(wrap, n);
        for op in [axis.operator(x0, x1), axis.span_operator(&axis.span(x0, x1))] {
            assert!(op.n_ends <= MAX_ENDS && op.n_terms <= MAX_TERMS);
            let got: f64 = (0..op.n_terms)
                .map(|m| {
                    op.w[m]
                        * (table[op.ends[op.hi[m] as usize] as usize]
                            - table[op.ends[op.lo[m] as usize] as usize])
                })
                .sum();
            // Border: the texture part only (the border colour is added by the caller).
            let mut want = 0.0;
            let mut inside = 0.0;
            let mut i = x0.floor() as i64;
            while (i as f64) < x1 {
                let overlap = (x1.min(i as f64 + 1.0) - x0.max(i as f64)).max(0.0);
                if let Some(k) = wrap.resolve(i as i32, n) {
                    want += overlap * values[k as usize];
                    inside += overlap;
                }
                i += 1;
            }
            assert!((got - want).abs() < 1e-9, "{wrap} n={n} [{x0}, {x1}]: {got} vs {want}");
            assert!((op.inside - inside).abs() < 1e-9, "{wrap} inside {} vs {inside}", op.inside);
            assert!((axis.inside(x0, x1) - inside).abs() < 1e-9, "{wrap} inside {} vs {inside}", op.inside);
        }
    }

    #[test]
    fn operators_equal_direct_sums_for_every_mode() {
        for n in [1usize, 2, 3, 5] {
            let values: Vec<f64> = (0..n).map(|k| 1.0 + (k * k) as f64 * 0.37).collect();
            for wrap in Wrap::ALL {
                for a in -40..40 {
                    for len in [0.0, 0.25, 1.0, 1.5, 2.0, 3.75, 7.0, 12.5] {
                        let x0 = a as f64 * 0.375;
                        check(wrap, &values, x0, x0 + len);
                    }
                }
                // Integer ends and exact tile boundaries.
                for (x0, x1) in [(0.0, n as f64), (-(n as f64), 0.0), (n as f64, 3.0 * n as f64), (-1.0, 1.0)]
                {
                    check(wrap, &values, x0, x1);
                }
            }
        }
    }

    #[test]
    fn interior_spans_are_found_after_whole_periods() {
        let axis = WrapAxis::new(Wrap::Repeat, 10);
        assert_eq!(axis.span(1002.5, 1004.0), AxisSpan::Interior(2.5, 4.0));
        let mirror = WrapAxis::new(Wrap::Mirror, 10);
        // Tile 1 (x in [10, 20)) is reversed: [12, 14] reads texture [6, 8].
        assert_eq!(mirror.span(12.0, 14.0), AxisSpan::Interior(6.0, 8.0));
        assert!(matches!(axis.span(9.5, 10.5), AxisSpan::General(..)));
        let clamp = WrapAxis::new(Wrap::Clamp, 10);
        assert!(matches!(clamp.span(-0.5, 0.5), AxisSpan::General(..)));
    }

    #[test]
    fn floor_and_split_are_exact() {
        for k in -3000..3000 {
            let x = k as f64 * 0.173;
            assert_eq!(floor(x), x.floor());
        }
        for x in
            [0.5, -0.5, 1.5, 2.5, -2.5, 1e15 + 0.5, -1e15 - 0.5, LIMIT, -LIMIT, 0.49999999999999994, -0.0]
        {
            assert_eq!(floor(x), x.floor(), "{x}");
        }
        assert_eq!(split(10.0, 10), (9, 1.0));
        assert_eq!(split(3.25, 10), (3, 0.25));
        for k in [0u32, 1, 7, 65_535, 1 << 20, u32::MAX] {
            assert_eq!(index(f64::from(k)), k);
        }
        assert_eq!(split(0.0, 10), (0, 0.0));
        assert_eq!(sanitize(-1e300), -LIMIT);
    }
}
