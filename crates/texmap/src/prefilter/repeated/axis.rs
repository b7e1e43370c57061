//! One axis of a repeated-integration table: the `n`-fold integral of the wrap-extended texture
//! at *any* integer position, assembled from the stored table of one period (or of the texture)
//! and a few edge layers (derived here; checked against brute-force sums in the tests).
//!
//! Write `f` for the axis's `N` texels and `I_k(x)` for the `k`-fold exclusive prefix sum of the
//! wrap-extended sequence with origin 0: `I_0 = f`, `I_k(0) = 0`, `I_k(x+1) = I_k(x) + I_{k−1}(x)`
//! for every integer `x` (so negative `x` sum backwards). The table stores `T(x) = I_n(x)` of
//! `f` zero-extended, for `0 ≤ x ≤ N`, and the *layers*
//! `Λ_l = I_{n−l}(N)` (`l < n`), `Λ_n = f(N−1)`, `Λ_{n+1} = f(0)`.
//!
//! Every virtual entry is `I_n(x) = σ·T(π) + Σ_l p_l·Λ_l` with `σ ∈ {−1, 0, 1}` and integer
//! coefficients `p_l`, by Newton's forward-difference formula (`C(t, l)` is the binomial
//! coefficient, a polynomial in `t`):
//! - **border** (the texture minus the border colour, zero outside): `I_n(x) = 0` for `x < 0`,
//!   and past the end `I_n(N + t) = Σ_{l<n} C(t, l)·Λ_l`;
//! - **clamp**: the edge texel repeats, so `I_n(x) = C(x, n)·f(0)` for `x < 0` and
//!   `I_n(N + t) = Σ_{l<n} C(t, l)·Λ_l + C(t, n)·f(N−1)`;
//! - **repeat**: `D(x) = I_n(x + N) − I_n(x)` has a vanishing `n`-th difference, so it is the
//!   polynomial `Σ_{l<n} C(x, l)·Λ_l`, and `I_n(qN + r) = T(r) + Σ_{q'<q} D(r + q'N)`;
//! - **mirror** (period `2N`): on the reflected half, with `y = N − t + n − 1`,
//!   `I_n(N + t) = Σ_{l<n} C(t, l)·Λ_l + (−1)^n·[I_n(y) − Σ_{l<n} C(y − N, l)·Λ_l]`, where the
//!   bracket is the `n`-fold *suffix* sum of `f` (zero once `y ≥ N`); the period step
//!   `D₂(x) = I_n(x + 2N) − I_n(x)` is again a polynomial, `Σ_{m<n} C(x, m)·I^mirror_{n−m}(2N)`,
//!   with `I^mirror_k(2N) = Σ_{l<k} [C(N, l) − (−1)^k C(k−1−N, l)]·I_{k−l}(N)` (the reflection
//!   formula at order `k`).
//!
//! These are identities between exact integers, so they hold in wrapping (mod 2^128)
//! arithmetic too. The 2-D table is the tensor product of two axes (see the parent module).

use crate::texture::Wrap;

/// The highest order supported (see [`super::RepeatedIntegral::MAX_ORDER`]).
pub(crate) const MAX_ORDER: usize = 4;

/// Layers per axis: `I_n(N), …, I_1(N)`, then `f(N−1)` and `f(0)`.
pub(crate) const MAX_LAYERS: usize = MAX_ORDER + 2;

/// `(−1)^(n−k)·C(n, k)`: the weight of read `k` (position `u0 + k·w`) in the `n`-th difference.
const WEIGHTS: [[i64; MAX_ORDER + 1]; MAX_ORDER + 1] =
    [[1, 0, 0, 0, 0], [-1, 1, 0, 0, 0], [1, -2, 1, 0, 0], [-1, 3, -3, 1, 0], [1, -4, 6, -4, 1]];

/// `C(x, l)`, the binomial coefficient as a polynomial in `x` (so `C(−1, 2) = 1`), exactly.
///
/// Exact for `|x| ≤ 2^31 + 2^24` and `l ≤ 4`: the product of `l` factors stays below 2^125.
#[inline]
pub(crate) fn binomial(x: i64, l: usize) -> i128 {
    let x = i128::from(x);
    match l {
        0 => 1,
        1 => x,
        2 => x * (x - 1) / 2,
        3 => x * (x - 1) * (x - 2) / 6,
        _ => x * (x - 1) * (x - 2) * (x - 3) / 24,
    }
}

/// `Σ_{q'=0}^{q−1} C(r + q'·step, l)` for `q ≥ 0`, and `−Σ_{q'=q}^{−1} C(r + q'·step, l)` for
/// `q < 0`, in wrapping arithmetic: `Σ_d Δ^d g(0)·C(q, d+1)` (Newton's formula in `q` for
/// `g(q') = C(r + q'·step, l)`, a polynomial of degree `l`).
///
/// `0 ≤ r < step ≤ 2^17`, `l < MAX_ORDER`, `|q| ≤ 2^31`.
fn periodic_sum(r: i64, step: i64, q: i64, l: usize) -> i128 {
    let mut g = [0i128; MAX_ORDER];
    for (k, g) in g.iter_mut().enumerate().take(l + 1) {
        *g = binomial(r + k as i64 * step, l);
    }
    let mut total = 0i128;
    for d in 0..=l {
        // g[0] is now Δ^d g(0).
        total = total.wrapping_add(g[0].wrapping_mul(binomial(q, d + 1)));
        for k in 0..l - d {
            g[k] = g[k + 1] - g[k];
        }
    }
    total
}

/// One virtual entry: `I_n(x) = sign·T(index) + Σ_l layers[l]·Λ_l`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Read {
    pub sign: i8,
    pub index: u32,
    /// False when every layer coefficient is zero (the common case, skipped).
    pub has_layers: bool,
    pub layers: [i128; MAX_LAYERS],
}

impl Read {
    const ZERO: Read = Read { sign: 0, index: 0, has_layers: false, layers: [0; MAX_LAYERS] };

    #[inline]
    fn main(index: i64) -> Read {
        Read { sign: 1, index: index as u32, ..Read::ZERO }
    }
}

/// The `n + 1` reads of one axis's `n`-th difference: the main reads
/// `weight(k)·sign[k]·T(index[k])` (`sign = 0`: no stored entry) and the layer coefficients,
/// weighted and summed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Window<const R: usize> {
    pub sign: [i8; R],
    pub index: [u32; R],
    pub has_layers: bool,
    pub layers: [i128; MAX_LAYERS],
}

/// `(−1)^(n−k)·C(n, k)` for `n = R − 1`: the weight of read `k` (position `u0 + k·w`).
#[inline(always)]
pub(crate) const fn weight<const R: usize>(k: usize) -> i64 {
    WEIGHTS[R - 1][k]
}

/// An axis: its wrap mode, texel count `N` and the table's order `n`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Axis {
    wrap: Wrap,
    size: i64,
    order: usize,
    /// `N` for repeat, `2N` for mirror, 0 otherwise.
    period: i64,
    /// `⌈2^64 / period⌉`, the multiplier of Lemire's `fastmod` (periodic axes).
    magic: u64,
    /// A multiple of the period of at least 2^31, so `u0 + bias` is a non-negative u32 for
    /// `|u0| ≤ FAST` (periodic axes).
    bias: i64,
    /// Mirror only: `beta[m][l] = C(N, l) − (−1)^k·C(k−1−N, l)` with `k = n − m`, the
    /// coefficient of `I_{k−l}(N)` in `I^mirror_k(2N)`.
    beta: [[i128; MAX_ORDER]; MAX_ORDER],
}

impl Axis {
    /// An axis of `size ≥ 1` texels with `wrap`, for a table of order `1 ≤ order ≤ MAX_ORDER`.
    pub(crate) fn new(wrap: Wrap, size: u32, order: u32) -> Axis {
        let (size, order) = (i64::from(size), order as usize);
        let period = match wrap {
            Wrap::Repeat => size,
            Wrap::Mirror => 2 * size,
            Wrap::Clamp | Wrap::Border => 0,
        };
        let mut beta = [[0i128; MAX_ORDER]; MAX_ORDER];
        if wrap == Wrap::Mirror {
            for (m, row) in beta.iter_mut().enumerate().take(order) {
                let k = order - m;
                let sign = if k % 2 == 0 { 1 } else { -1 };
                for (l, b) in row.iter_mut().enumerate().take(k) {
                    *b = binomial(size, l) - sign * binomial(k as i64 - 1 - size, l);
                }
            }
        }
        let (magic, bias) = if period > 0 {
            (
                (u64::MAX / period as u64).wrapping_add(1),
                ((1u64 << 31).div_ceil(period as u64) * period as u64) as i64,
            )
        } else {
            (0, 0)
        };
        Axis { wrap, size, order, period, magic, bias, beta }
    }

    /// `u0 mod period` for a periodic axis: Lemire's multiply-shift `fastmod` in the range the
    /// filters use, a division beyond it.
    #[inline(always)]
    fn reduce(&self, u0: i64) -> i64 {
        /// `bias + u0` stays inside `0..2^32` for `|u0| ≤ FAST` (bias < 2^31 + 2^17).
        const FAST: i64 = (1 << 30) + (1 << 24);
        if (-FAST..=FAST).contains(&u0) {
            let a = (u0 + self.bias) as u64;
            let low = self.magic.wrapping_mul(a);
            ((u128::from(low) * self.period as u128) >> 64) as i64
        } else {
            u0.rem_euclid(self.period)
        }
    }

    /// The period of a repeat or mirror axis (`None` for clamp and border).
    pub(crate) fn period(&self) -> Option<u32> {
        (self.period > 0).then_some(self.period as u32)
    }

    /// `I_n(x)` of the zero-extended texture for `x ≥ 0`: stored up to `N`, a polynomial past it.
    #[inline]
    fn zero_extended(&self, x: i64) -> Read {
        if x <= self.size {
            return Read::main(x);
        }
        let mut read = Read { has_layers: true, ..Read::ZERO };
        for l in 0..self.order {
            read.layers[l] = binomial(x - self.size, l);
        }
        read
    }

    /// The virtual entry `I_n(x)`, for `|x| ≤ 2^31 + 2^24`.
    pub(crate) fn read(&self, x: i64) -> Read {
        match self.wrap {
            Wrap::Repeat | Wrap::Mirror => {
                let q = x.div_euclid(self.period);
                self.read_periodic(q, x - q * self.period)
            }
            _ => self.read_edges(x),
        }
    }

    /// Clamp and border: `I_n(x)` with the closed forms beyond the edges.
    #[inline]
    fn read_edges(&self, x: i64) -> Read {
        let n = self.order;
        if x < 0 {
            let mut read = Read::ZERO;
            if self.wrap == Wrap::Clamp {
                read.has_layers = true;
                read.layers[n + 1] = binomial(x, n);
            }
            return read;
        }
        let mut read = self.zero_extended(x);
        if self.wrap == Wrap::Clamp && x > self.size {
            read.layers[n] = binomial(x - self.size, n);
        }
        read
    }

    /// Repeat and mirror: `I_n(q·period + r)` with `0 ≤ r < period`.
    #[inline]
    fn read_periodic(&self, q: i64, r: i64) -> Read {
        let n = self.order;
        let mut read = if self.wrap == Wrap::Repeat || r <= self.size {
            Read::main(r)
        } else {
            // The reflected half: the forward part plus (−1)^n times the suffix sum at y.
            let t = r - self.size;
            let y = self.size - t + n as i64 - 1;
            let sign: i8 = if n.is_multiple_of(2) { 1 } else { -1 };
            let mut read = self.zero_extended(y);
            read.sign *= sign;
            for l in 0..n {
                let suffix = read.layers[l] - binomial(y - self.size, l);
                read.layers[l] = binomial(t, l) + i128::from(sign) * suffix;
            }
            read.has_layers = true;
            read
        };
        if q != 0 {
            read.has_layers = true;
            if self.wrap == Wrap::Repeat {
                for l in 0..n {
                    read.layers[l] = read.layers[l].wrapping_add(periodic_sum(r, self.period, q, l));
                }
            } else {
                for m in 0..n {
                    let s = periodic_sum(r, self.period, q, m);
                    for l in 0..n - m {
                        let c = s.wrapping_mul(self.beta[m][l]);
                        read.layers[m + l] = read.layers[m + l].wrapping_add(c);
                    }
                }
            }
        }
        read
    }

    /// The first stored index of the reads `u0 + k·w`, `k = 0..=n` (`R = n + 1`), when all of
    /// them are stored entries with sign +1 — no seam, no edge — else `None` (then use
    /// [`Axis::window`]). A periodic axis is moved by whole periods first, as there.
    #[inline(always)]
    pub(crate) fn stored_window(&self, u0: i64, w: i64, n: i64) -> Option<i64> {
        let (start, stored) = match self.wrap {
            Wrap::Repeat => (self.reduce(u0), self.size - 1),
            Wrap::Mirror => (self.reduce(u0), self.size),
            Wrap::Clamp | Wrap::Border => (u0, self.size),
        };
        (start >= 0 && start + n * w <= stored).then_some(start)
    }

    /// The reads `u0 + k·w`, `k = 0..=n` (`R = n + 1`), for the `n`-th difference.
    ///
    /// A periodic axis is first moved by whole periods so `u0` lies in the first one (the
    /// difference of a shift, a polynomial of degree `< n`, cancels); with `1 ≤ w ≤ period`
    /// every read is then within `n + 1` periods of the origin.
    pub(crate) fn window<const R: usize>(&self, u0: i64, w: i64) -> Window<R> {
        let mut window = Window { sign: [1; R], index: [0; R], has_layers: false, layers: [0; MAX_LAYERS] };
        let periodic = self.period > 0;
        let start = if periodic { self.reduce(u0) } else { u0 };
        // The fast case: a stored entry, no layers. Repeat stores [0, N), mirror [0, N] of its
        // period 2N, clamp and border [0, N].
        let stored = if self.wrap == Wrap::Repeat { self.size - 1 } else { self.size };
        for k in 0..R {
            let x = start + k as i64 * w;
            if (0..=stored).contains(&x) {
                window.index[k] = x as u32;
                continue;
            }
            let read = if periodic {
                // Reduce by subtraction: at most n + 1 periods, cheaper than a division.
                let (mut q, mut r) = (0, x);
                while r >= self.period {
                    r -= self.period;
                    q += 1;
                }
                self.read_periodic(q, r)
            } else {
                self.read_edges(x)
            };
            window.sign[k] = read.sign;
            window.index[k] = read.index;
            if read.has_layers {
                window.has_layers = true;
                let weight = i128::from(weight::<R>(k));
                for (sum, c) in window.layers.iter_mut().zip(read.layers) {
                    *sum = sum.wrapping_add(weight.wrapping_mul(c));
                }
            }
        }
        window
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `I_n(x)` of the wrap-extended `f` by direct summation, for `x` in `lo..=hi` (`lo ≤ 0`).
    fn brute(f: &[i128], wrap: Wrap, n: usize, lo: i64, hi: i64) -> Vec<i128> {
        let size = f.len() as u32;
        let at = |i: i64| match wrap.resolve(i as i32, size) {
            Some(k) => f[k as usize],
            None => 0,
        };
        let len = (hi - lo + 1) as usize;
        let mut level: Vec<i128> = (lo..=hi).map(at).collect();
        for _ in 0..n {
            let mut next = vec![0i128; len];
            let origin = (-lo) as usize;
            for x in origin..len - 1 {
                next[x + 1] = next[x] + level[x];
            }
            for x in (0..origin).rev() {
                next[x] = next[x + 1] - level[x];
            }
            level = next;
        }
        level
    }

    /// The stored table and layers of `f` (zero-extended) for order `n`.
    fn stored(f: &[i128], n: usize) -> (Vec<i128>, [i128; MAX_LAYERS]) {
        let size = f.len();
        let mut levels = vec![f.iter().copied().chain([0]).collect::<Vec<_>>()];
        for k in 1..=n {
            let mut next = vec![0i128; size + 1];
            for x in 0..size {
                next[x + 1] = next[x] + levels[k - 1][x];
            }
            levels.push(next);
        }
        let mut layers = [0i128; MAX_LAYERS];
        for l in 0..n {
            layers[l] = levels[n - l][size];
        }
        layers[n] = f[size - 1];
        layers[n + 1] = f[0];
        (levels[n].clone(), layers)
    }

    fn value(read: &Read, table: &[i128], layers: &[i128; MAX_LAYERS]) -> i128 {
        let main = if read.sign == 0 { 0 } else { i128::from(read.sign) * table[read.index as usize] };
        read.layers.iter().zip(layers).fold(main, |acc, (p, l)| acc.wrapping_add(p.wrapping_mul(*l)))
    }

    #[test]
    fn virtual_entries_equal_direct_sums_for_every_wrap_and_order() {
        let mut seed = 7u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 33) % 41) as i128 - 20
        };
        for wrap in Wrap::ALL {
            for n in 1..=MAX_ORDER {
                for size in [1usize, 2, 3, 4, 5, 8, 13] {
                    let f: Vec<i128> = (0..size).map(|_| next()).collect();
                    let (table, layers) = stored(&f, n);
                    let axis = Axis::new(wrap, size as u32, n as u32);
                    let (lo, hi) = (-5 * size as i64 - 12, 5 * size as i64 + 12);
                    let want = brute(&f, wrap, n, lo, hi);
                    for x in lo..=hi {
                        let got = value(&axis.read(x), &table, &layers);
                        assert_eq!(got, want[(x - lo) as usize], "{wrap} n={n} N={size} x={x}");
                    }
                }
            }
        }
    }

    #[test]
    fn windows_equal_the_difference_of_virtual_entries() {
        let f: Vec<i128> = vec![3, -1, 4, 1, -5, 9, 2];
        for wrap in Wrap::ALL {
            let axis3 = Axis::new(wrap, 7, 2);
            let (table, layers) = stored(&f, 2);
            for u0 in -30..30 {
                for w in 1..=14 {
                    let win = axis3.window::<3>(u0, w);
                    let mut got = win.layers.iter().zip(&layers).map(|(p, l)| p * l).sum::<i128>();
                    for k in 0..3 {
                        let c = weight::<3>(k) * i64::from(win.sign[k]);
                        got += i128::from(c) * table[win.index[k] as usize];
                    }
                    let direct: i128 = (0..3)
                        .map(|k| {
                            i128::from(WEIGHTS[2][k]) * value(&axis3.read(u0 + k as i64 * w), &table, &layers)
                        })
                        .sum();
                    assert_eq!(got, direct, "{wrap} u0={u0} w={w}");
                }
            }
        }
    }

    #[test]
    fn binomials_and_periodic_sums() {
        assert_eq!(binomial(-1, 2), 1);
        assert_eq!(binomial(5, 3), 10);
        assert_eq!(binomial(-3, 3), -10);
        let direct = |r: i64, step: i64, q: i64, l: usize| -> i128 {
            if q >= 0 {
                (0..q).map(|k| binomial(r + k * step, l)).sum()
            } else {
                -(q..0).map(|k| binomial(r + k * step, l)).sum::<i128>()
            }
        };
        for l in 0..MAX_ORDER {
            for q in -6..7 {
                assert_eq!(periodic_sum(3, 7, q, l), direct(3, 7, q, l), "l={l} q={q}");
            }
        }
    }
}
