//! EWA's weight function in the inner loop: the kernel's radial profile as a function of the
//! ellipse's quadratic form `Q = r²/R²` (no square root per texel), for a whole line segment at
//! a time.
//!
//! Two representations, chosen once per filter:
//! - a polynomial in `Q`, evaluated four texels at a time in SSE, when one of degree at most
//!   [`MAX_DEGREE`] is within [`POLY_TOLERANCE`] of the profile everywhere on `[0, 1)` (the
//!   Gaussians up to `α ≈ 10`, the box): no table reads, and 10× more accurate than the table;
//! - otherwise [`KernelTable`]'s 2048-interval table in `Q`, read with linear interpolation
//!   (its stated accuracy, 2e-5 for the smooth kernels).
//!
//! Kernels with negative lobes also carry [`Lobes`]: how far the ellipse is widened so the
//! kernel's positive core covers whole texels, and when a sum is too cancelled to divide by.

use glam::Vec4;

use crate::filter::ellipse::Ellipse;
use crate::kernel::{Kernel, KernelTable, TableIndex};

/// Texels per line segment: weights are computed for a segment, then its texels read.
pub(crate) const SEGMENT: usize = 64;

/// The highest polynomial degree tried.
const MAX_DEGREE: usize = 16;

/// The largest difference from the profile, over `Q ∈ [0, 1)`, accepted for the polynomial
/// (evaluated as the loop does, in f32): ten times below the table's.
const POLY_TOLERANCE: f64 = 2e-6;

/// The radial weight of a kernel, as a function of `Q = r²/R² ∈ [0, 1)`, zero for `Q ≥ 1`.
#[derive(Clone)]
pub(crate) struct Weights {
    kernel: Kernel,
    form: Form,
    /// `Some` for kernels with negative lobes.
    lobes: Option<Lobes>,
    /// The default Gaussian, evaluated where a signed kernel's weights cancel ([`Lobes`]).
    fallback: Option<Box<Weights>>,
    /// `s²`, the reconstruction term ([`Weights::support`]).
    support2: f64,
}

/// What keeps a kernel with negative lobes (Catmull-Rom, Mitchell, Lanczos with `a > 1`)
/// bounded in EWA.
///
/// 1. **Support.** The kernel's radius `R` is mapped onto the ellipse, so its positive core,
///    out to the first zero `r₀`, is the fraction `r₀/R` of it. On an ellipse only a texel or
///    two across that core falls between texel centres, and the weights sampled at the texels
///    can cancel to any small `Σw`. The filters therefore widen the ellipse at the level they
///    read to semi-axes of at least `s = R/r₀` texels (the reconstruction term becomes
///    `+s² I` instead of Heckbert's `+I`, and the level is chosen from `b/s`), so the core
///    spans at least one texel in every direction and the kernel is sampled no coarser than
///    its own unit: `s = 2` for Catmull-Rom and Lanczos 2, 3 for Lanczos 3, 1.75 for
///    Mitchell's ⅓/⅓. On a 1:1 warp Catmull-Rom then weights texels by `k(distance)`, the
///    radial Catmull-Rom interpolant.
/// 2. **Normalisation.** The sums track `Σ|w|` as well (one add per four texels). The
///    continuous kernel has `ρ = ∬k / ∬|k| = ∫k r dr / ∫|k| r dr` (0.50 for Catmull-Rom, 0.75
///    for Mitchell, 0.49 for Lanczos 2, 0.29 for Lanczos 3); a sum with `Σw < τ Σ|w|`, `τ = ρ/2`,
///    is not divided by but replaced by the default Gaussian's EWA over the same ellipse, a
///    convex combination. With the widened support the sampled ratio stays above about `0.85ρ`
///    (measured over random ellipses and centres), so the fallback is for the pathological.
///
/// **Bound.** Let `P` and `N` be the sums of the positive and of the negated negative weights,
/// so `Σw = P − N` and `Σ|w| = P + N`. For texels in `[lo, hi]` (per channel),
/// `out − hi = Σ w (T − hi)/Σw`: positive weights contribute at most 0 and negative ones at
/// most `|w| (hi − lo)/Σw`, so `out ≤ hi + (N/Σw)(hi − lo)`, and likewise `out ≥ lo −
/// (N/Σw)(hi − lo)`. `N/Σw = (Σ|w|/Σw − 1)/2 ≤ (1/τ − 1)/2`, hence every divided value — and
/// the convex fallback, and the convex blend of two levels — lies within the texels' range
/// widened on each side by `K = (1/τ − 1)/2 = 1/ρ − ½` times its width ([`Lobes::overshoot`]:
/// 1.5 for Catmull-Rom, 0.83 for Mitchell, 1.55 for Lanczos 2, 3.0 for Lanczos 3), up to f32
/// rounding.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lobes {
    /// `s = R/r₀`: the least semi-axis, in texels of the level read.
    pub support: f64,
    /// `τ = ρ/2`: a sum is divided only when `Σw ≥ τ Σ|w|`.
    pub threshold: f64,
    /// `K = (1/τ − 1)/2`: the bound on the overshoot, in units of the texels' range.
    pub overshoot: f64,
}

impl Lobes {
    /// The lobes of `kernel`, `None` when it is non-negative.
    fn new(kernel: Kernel) -> Option<Self> {
        if kernel.is_nonnegative() {
            return None;
        }
        let radius = kernel.radius();
        let threshold = 0.5 * lobe_ratio(kernel);
        Some(Self {
            support: radius / first_zero(kernel),
            threshold,
            overshoot: 0.5 * (1.0 / threshold - 1.0),
        })
    }
}

/// `ρ = ∫k r dr / ∫|k| r dr` over `[0, R)`: the radial kernel's `∬k / ∬|k|`, by a midpoint sum
/// of 2^14 pieces (about 1e-7 of error for the kernels' breakpoints; a threshold needs far
/// less).
fn lobe_ratio(kernel: Kernel) -> f64 {
    const PIECES: u32 = 1 << 14;
    let h = kernel.radius() / f64::from(PIECES);
    let (signed, magnitude) = (0..PIECES).fold((0.0, 0.0), |(s, m), i| {
        let r = (f64::from(i) + 0.5) * h;
        let w = kernel.eval(r) * r;
        (s + w, m + w.abs())
    });
    signed / magnitude
}

/// The kernel's first zero `r₀` (`k > 0` on `[0, r₀)`), for a kernel that goes negative: the
/// first point of a 4096-point grid of `[0, R]` where `k ≤ 0`, refined by bisection to f64
/// precision. `k(0) > 0` for every kernel.
fn first_zero(kernel: Kernel) -> f64 {
    let radius = kernel.radius();
    let grid = |k: u32| radius * f64::from(k) / 4096.0;
    let first = (1..=4096).find(|&k| kernel.eval(grid(k)) <= 0.0).unwrap_or(4096);
    let (mut lo, mut hi) = (grid(first - 1), grid(first));
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if kernel.eval(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

#[derive(Clone)]
enum Form {
    /// Coefficients in `s = 2Q − 1`: Chebyshev interpolation at `degree + 1` nodes, converted
    /// to powers of `s`, split into the even and the odd powers (constant first), evaluated as
    /// `E(s²) + s·O(s²)`: two Horner chains of half the length, so half the latency.
    Poly(Poly),
    /// [`Form::Poly`] of degree at most 7, padded with zeros to exactly 4 + 4 coefficients, so
    /// the evaluation unrolls with the coefficients in registers (the default Gaussian: 6, whose
    /// zero fourth odd coefficient the AVX2 walks skip, [`Short::degree7`]).
    Short(Short),
    /// [`KernelTable`] in `Q` (indexed by `r²`), read with its linear interpolation.
    Table(KernelTable),
}

impl Form {
    /// The cheapest representation of `kernel` within its stated accuracy.
    fn of(kernel: Kernel) -> Self {
        match fit(kernel) {
            Some(c) if c.len() <= 8 => {
                let mut padded = [0f32; 8];
                padded[..c.len()].copy_from_slice(&c);
                Form::Short(Short::new(
                    [padded[0], padded[2], padded[4], padded[6]],
                    [padded[1], padded[3], padded[5], padded[7]],
                ))
            }
            Some(c) => Form::Poly(Poly {
                even: c.iter().step_by(2).copied().collect(),
                odd: c.iter().skip(1).step_by(2).copied().collect(),
            }),
            None => Form::Table(KernelTable::new(kernel, TableIndex::RadiusSquared)),
        }
    }
}

impl std::fmt::Debug for Weights {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let form = match &self.form {
            Form::Poly(p) => format!("polynomial of degree {}", p.even.len() + p.odd.len() - 1),
            Form::Short(_) => "polynomial of degree at most 7".to_string(),
            Form::Table(_) => format!("table of {} intervals", KernelTable::ENTRIES),
        };
        f.debug_struct("Weights")
            .field("kernel", &self.kernel)
            .field("form", &form)
            .field("lobes", &self.lobes)
            .finish()
    }
}

impl Weights {
    /// The weights of `kernel` (its support `[0, radius)` mapped onto `Q ∈ [0, 1)`).
    pub(crate) fn new(kernel: Kernel) -> Self {
        let lobes = Lobes::new(kernel);
        let fallback = lobes.map(|_| Box::new(Weights::new(Kernel::default())));
        let support = lobes.map_or(1.0, |l| l.support);
        Self { kernel, form: Form::of(kernel), lobes, fallback, support2: support * support }
    }

    /// `e` (level texels²) plus the reconstruction term `s² I`: Heckbert's `+I` (a one-texel
    /// Gaussian, so magnified and edge-on footprints still cover texel centres) for
    /// non-negative kernels, `s = R/r₀` for signed ones ([`Lobes`]).
    #[inline(always)]
    pub(crate) fn reconstructed(&self, e: &Ellipse) -> Ellipse {
        Ellipse { m00: e.m00 + self.support2, m01: e.m01, m11: e.m11 + self.support2 }
    }

    /// The short polynomial of a non-negative kernel (the default Gaussian's form), for the
    /// walks specialised to it.
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(crate) fn short_unsigned(&self) -> Option<&Short> {
        match (&self.form, self.lobes.is_some()) {
            (Form::Short(short), false) => Some(short),
            _ => None,
        }
    }

    /// The weights a signed kernel falls back to where its sum cancels: the default
    /// Gaussian's (non-negative, so `None` from them).
    pub(crate) fn fallback(&self) -> Option<&Weights> {
        self.fallback.as_deref()
    }

    /// The negative lobes' handling, `None` for a non-negative kernel.
    pub(crate) fn lobes(&self) -> Option<&Lobes> {
        self.lobes.as_ref()
    }

    /// The least semi-axis of an ellipse at the level read, in texels: [`Lobes::support`], 1
    /// (Heckbert's `+1`) for non-negative kernels.
    pub(crate) fn support(&self) -> f64 {
        self.lobes.map_or(1.0, |l| l.support)
    }

    /// The bound on the overshoot past the texels' range, in units of its width:
    /// [`Lobes::overshoot`], 0 for non-negative kernels.
    pub(crate) fn overshoot(&self) -> f64 {
        self.lobes.map_or(0.0, |l| l.overshoot)
    }

    /// The profile at `Q = r²/R²`, `R` the kernel's radius (not normalized).
    fn profile(kernel: Kernel, q: f64) -> f64 {
        kernel.eval(q.max(0.0).sqrt() * kernel.radius())
    }

    /// True when the weights are a polynomial (no table reads).
    #[cfg(test)]
    pub(crate) fn is_polynomial(&self) -> bool {
        matches!(self.form, Form::Poly(_) | Form::Short(_))
    }

    /// Run `job` with the weights' representation, so the loops over texels are compiled for
    /// each one (and, for kernels with negative lobes, once more with [`Profile::SIGNED`]).
    #[inline(always)]
    pub(crate) fn with<J: WithProfile>(&self, job: J) -> J::Output {
        match (&self.form, self.lobes.is_some()) {
            (Form::Short(short), false) => job.run(short),
            (Form::Poly(poly), false) => job.run(poly),
            (Form::Table(table), false) => job.run(table),
            (Form::Short(short), true) => job.run(&Signed(short)),
            (Form::Poly(poly), true) => job.run(&Signed(poly)),
            (Form::Table(table), true) => job.run(&Signed(table)),
        }
    }

    /// The weight at one `Q` (for tests and one-off uses).
    #[cfg(test)]
    pub(crate) fn at(&self, q: f32) -> f32 {
        struct One(f32);
        impl WithProfile for One {
            type Output = f32;
            fn run<W: Profile>(self, w: &W) -> f32 {
                w.at(Vec4::splat(2.0 * self.0 - 1.0)).x
            }
        }
        self.with(One(q))
    }
}

/// The weights of four texels at once, from `s = 2Q − 1`.
pub(crate) trait Profile {
    /// True for the polynomials of degree at most 7, cheap enough that weighting a whole
    /// bounding box (zeros outside the ellipse included) beats finding each line's span.
    const BOX: bool;

    /// True for a kernel with negative lobes: the sums also track `Σ|w|` ([`Lobes`]).
    const SIGNED: bool = false;

    /// The weights at `s = 2Q − 1` (four lanes), zero where `s ≥ 1` (`Q ≥ 1`) or NaN.
    fn at(&self, s: Vec4) -> Vec4;

    /// The polynomial when the weights are a [`Short`] one and the kernel is non-negative,
    /// for loops that evaluate it their own way (eight lanes at a time).
    #[inline(always)]
    fn short(&self) -> Option<&Short> {
        None
    }
}

/// A representation of a kernel with negative lobes: the same weights, with
/// [`Profile::SIGNED`] set so that only these loops pay for the extra bookkeeping.
pub(crate) struct Signed<'a, W>(&'a W);

impl<W: Profile> Profile for Signed<'_, W> {
    const BOX: bool = W::BOX;
    const SIGNED: bool = true;

    #[inline(always)]
    fn at(&self, s: Vec4) -> Vec4 {
        self.0.at(s)
    }
}

/// A job run with one weight representation ([`Weights::with`]).
pub(crate) trait WithProfile {
    type Output;
    fn run<W: Profile>(self, weights: &W) -> Self::Output;
}

/// [`Form::Poly`]: the even and odd coefficients (constant first).
#[derive(Clone)]
pub(crate) struct Poly {
    even: Vec<f32>,
    odd: Vec<f32>,
}

impl Profile for Poly {
    const BOX: bool = false;

    #[inline(always)]
    fn at(&self, s: Vec4) -> Vec4 {
        // E(s²) + s·O(s²), zero outside.
        let s2 = s * s;
        let e = self.even.iter().rev().fold(Vec4::ZERO, |p, &c| p * s2 + c);
        let o = self.odd.iter().rev().fold(Vec4::ZERO, |p, &c| p * s2 + c);
        Vec4::select(s.cmplt(Vec4::ONE), e + s * o, Vec4::ZERO)
    }
}

impl Profile for KernelTable {
    const BOX: bool = false;

    #[inline(always)]
    fn at(&self, s: Vec4) -> Vec4 {
        // Q = (s + 1)/2 (within an ulp of the Q that made s), the table's linear interpolation
        // per lane; it is 0 for Q ≥ 1 or NaN.
        let q = (s + 1.0) * 0.5;
        Vec4::from_array(q.to_array().map(|q| KernelTable::at(self, q)))
    }
}

/// A polynomial of degree at most 7 in `s = 2Q − 1`, as `E(s²) + s·O(s²)` with the even and
/// odd coefficients (constant first, zero-padded) splatted for four lanes.
#[derive(Clone, Copy)]
pub(crate) struct Short {
    even: [Vec4; 4],
    odd: [Vec4; 4],
}

impl Short {
    /// The polynomial with even coefficients `even` and odd `odd`, constant first.
    fn new(even: [f32; 4], odd: [f32; 4]) -> Self {
        Self { even: even.map(Vec4::splat), odd: odd.map(Vec4::splat) }
    }

    /// The even and the odd coefficients, constant first: `E(s²) + s·O(s²)`.
    #[inline(always)]
    pub(crate) fn coefficients(&self) -> ([f32; 4], [f32; 4]) {
        (self.even.map(|c| c.x), self.odd.map(|c| c.x))
    }

    /// Whether the degree is 7 (the odd part's fourth coefficient is not 0).
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(crate) fn degree7(&self) -> bool {
        self.odd[3].x != 0.0
    }

    /// The polynomial `Σ c_k s^k` (constant first).
    #[cfg(test)]
    pub(crate) fn from_coefficients(c: [f32; 8]) -> Self {
        Self::new([c[0], c[2], c[4], c[6]], [c[1], c[3], c[5], c[7]])
    }
}

impl Profile for Short {
    const BOX: bool = true;

    #[inline(always)]
    fn short(&self) -> Option<&Short> {
        Some(self)
    }

    #[inline(always)]
    fn at(&self, s: Vec4) -> Vec4 {
        let (e, o) = (&self.even, &self.odd);
        let s2 = s * s;
        let even = ((e[3] * s2 + e[2]) * s2 + e[1]) * s2 + e[0];
        let odd = ((o[3] * s2 + o[2]) * s2 + o[1]) * s2 + o[0];
        Vec4::select(s.cmplt(Vec4::ONE), even + s * odd, Vec4::ZERO)
    }
}

/// The lowest-degree polynomial in `s = 2Q − 1` within [`POLY_TOLERANCE`] of the profile on
/// a fine grid of `[0, 1)`, evaluated in f32 as [`Profile::at`] does; `None` if none up to
/// [`MAX_DEGREE`] is.
fn fit(kernel: Kernel) -> Option<Vec<f32>> {
    let g = |s: f64| Weights::profile(kernel, 0.5 * (s + 1.0));
    (0..=MAX_DEGREE).map(|d| chebyshev_monomials(&g, d)).find(|c| {
        (0..=8192).all(|k| {
            let q = k as f64 / 8192.0 * (1.0 - 1e-9);
            let s = (2.0 * q - 1.0) as f32;
            let s2 = s * s;
            let e = c.iter().step_by(2).rev().fold(0f32, |p, &ci| p * s2 + ci);
            let o = c.iter().skip(1).step_by(2).rev().fold(0f32, |p, &ci| p * s2 + ci);
            let p = e + s * o;
            (f64::from(p) - Weights::profile(kernel, q)).abs() <= POLY_TOLERANCE
        })
    })
}

/// The degree-`d` Chebyshev interpolant of `g` on `[−1, 1]` as coefficients of `1, s, s², …`.
fn chebyshev_monomials(g: &impl Fn(f64) -> f64, d: usize) -> Vec<f32> {
    use std::f64::consts::PI;
    let n = d + 1;
    let theta = |j: usize| PI * (j as f64 + 0.5) / n as f64;
    // Chebyshev coefficients c_k = (2/n) Σ_j g(cos θ_j) cos(k θ_j), c_0 halved.
    let values: Vec<f64> = (0..n).map(|j| g(theta(j).cos())).collect();
    let cheb: Vec<f64> = (0..n)
        .map(|k| {
            let c: f64 = values.iter().enumerate().map(|(j, v)| v * (k as f64 * theta(j)).cos()).sum();
            c * 2.0 / n as f64 * if k == 0 { 0.5 } else { 1.0 }
        })
        .collect();
    // Σ c_k T_k(s) in powers of s, with T_{k+1} = 2 s T_k − T_{k−1}.
    let mut out = vec![0f64; n];
    let (mut previous, mut current) = (vec![0f64; n], vec![0f64; n]);
    current[0] = 1.0; // T_0
    for (k, ck) in cheb.iter().enumerate() {
        if k == 1 {
            previous = std::mem::replace(&mut current, vec![0f64; n]);
            current[1] = 1.0; // T_1
        } else if k > 1 {
            let mut next = vec![0f64; n];
            for i in 0..n {
                next[i] = -previous[i] + if i > 0 { 2.0 * current[i - 1] } else { 0.0 };
            }
            previous = std::mem::replace(&mut current, next);
        }
        for (o, t) in out.iter_mut().zip(&current) {
            *o += ck * t;
        }
    }
    out.into_iter().map(|c| c as f32).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_follow_the_kernel_within_the_stated_accuracy() {
        for kernel in
            Kernel::ALL.into_iter().chain([Kernel::Gaussian { alpha: 0.5 }, Kernel::Gaussian { alpha: 8.0 }])
        {
            let w = Weights::new(kernel);
            let reference = KernelTable::new(kernel, TableIndex::RadiusSquared);
            let tolerance = if w.is_polynomial() { POLY_TOLERANCE + 1e-7 } else { 1e-6 };
            for k in 0..20_000 {
                let q = k as f32 / 20_000.0;
                let want = if w.is_polynomial() {
                    Weights::profile(kernel, f64::from(q))
                } else {
                    f64::from(reference.at(q))
                };
                let got = f64::from(w.at(q));
                assert!((got - want).abs() <= tolerance, "{kernel} ({w:?}) at {q}: {got} vs {want}");
            }
            assert_eq!(w.at(1.0), 0.0, "{kernel}");
            assert_eq!(w.at(1.5), 0.0, "{kernel}");
        }
        // The default Gaussian and the box take the polynomial path; the tent (1 − √Q) cannot.
        assert!(Weights::new(Kernel::default()).is_polynomial());
        assert!(Weights::new(Kernel::Box).is_polynomial());
        assert!(!Weights::new(Kernel::Triangle).is_polynomial());
    }

    #[test]
    fn lobes_have_the_documented_support_threshold_and_bound() {
        // (kernel, s = R/r₀, ρ = ∬k/∬|k|, K = 1/ρ − ½), to the digits documented on `Lobes`.
        // Catmull-Rom's ρ is exactly ½ (∫₀¹ k r dr = 0.175, ∫₁² k r dr = −0.0583̅).
        for (kernel, s, rho, k) in [
            (Kernel::CatmullRom, 2.0, 0.5, 1.5),
            (Kernel::MITCHELL, 1.75, 0.75, 0.83),
            (Kernel::Lanczos { a: 2.0 }, 2.0, 0.49, 1.55),
            (Kernel::LANCZOS3, 3.0, 0.29, 3.0),
        ] {
            let lobes = Weights::new(kernel).lobes().copied().expect("signed");
            assert!((lobes.support - s).abs() < 0.01, "{kernel}: s = {}", lobes.support);
            assert!((2.0 * lobes.threshold - rho).abs() < 0.01, "{kernel}: ρ = {}", 2.0 * lobes.threshold);
            assert!((lobes.overshoot - k).abs() < 0.02, "{kernel}: K = {}", lobes.overshoot);
            assert!((lobes.overshoot - (1.0 / (2.0 * lobes.threshold) - 0.5)).abs() < 1e-12);
        }
        for kernel in
            [Kernel::default(), Kernel::Box, Kernel::Triangle, Kernel::BSpline, Kernel::Lanczos { a: 1.0 }]
        {
            let w = Weights::new(kernel);
            assert!(w.lobes().is_none() && w.fallback().is_none(), "{kernel}");
            assert_eq!((w.support(), w.overshoot()), (1.0, 0.0), "{kernel}");
        }
        // The fallback is the default Gaussian, itself without lobes.
        let w = Weights::new(Kernel::LANCZOS3);
        assert_eq!(w.fallback().map(|f| f.kernel), Some(Kernel::default()));
    }

    #[test]
    fn four_lanes_equal_four_single_lookups() {
        // One kernel per representation: the Gaussian (short polynomial), a sharp Gaussian
        // (longer polynomial), Catmull-Rom (table).
        for kernel in [Kernel::default(), Kernel::Gaussian { alpha: 8.0 }, Kernel::CatmullRom] {
            struct Lanes(Vec4);
            impl WithProfile for Lanes {
                type Output = (Vec4, [f32; 4]);
                fn run<W: Profile>(self, w: &W) -> Self::Output {
                    (w.at(self.0), self.0.to_array().map(|s| w.at(Vec4::splat(s)).x))
                }
            }
            let w = Weights::new(kernel);
            for s in [Vec4::new(-1.0, -0.3, 0.7, 0.999), Vec4::new(1.0, f32::NAN, 0.0, 2.0)] {
                let (four, single) = w.with(Lanes(s));
                // The same arithmetic per lane: equal bits.
                assert_eq!(four.to_array().map(f32::to_bits), single.map(f32::to_bits), "{kernel} at {s}");
            }
        }
    }
}
