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

use glam::Vec4;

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
}

#[derive(Clone)]
enum Form {
    /// Coefficients in `s = 2Q − 1`: Chebyshev interpolation at `degree + 1` nodes, converted
    /// to powers of `s`, split into the even and the odd powers (constant first), evaluated as
    /// `E(s²) + s·O(s²)`: two Horner chains of half the length, so half the latency.
    Poly(Poly),
    /// [`Form::Poly`] of degree at most 7, padded with zeros to exactly 4 + 4 coefficients, so
    /// the evaluation unrolls with the coefficients in registers (the default Gaussian: 6).
    Short(Short),
    /// [`KernelTable`] in `Q` (indexed by `r²`), read with its linear interpolation.
    Table(KernelTable),
}

impl std::fmt::Debug for Weights {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let form = match &self.form {
            Form::Poly(p) => format!("polynomial of degree {}", p.even.len() + p.odd.len() - 1),
            Form::Short(_) => "polynomial of degree at most 7".to_string(),
            Form::Table(_) => format!("table of {} intervals", KernelTable::ENTRIES),
        };
        f.debug_struct("Weights").field("kernel", &self.kernel).field("form", &form).finish()
    }
}

impl Weights {
    /// The weights of `kernel` (its support `[0, radius)` mapped onto `Q ∈ [0, 1)`).
    pub(crate) fn new(kernel: Kernel) -> Self {
        let form = match fit(kernel) {
            Some(c) if c.len() <= 8 => {
                let mut padded = [0f32; 8];
                padded[..c.len()].copy_from_slice(&c);
                Form::Short(Short {
                    even: [padded[0], padded[2], padded[4], padded[6]].map(Vec4::splat),
                    odd: [padded[1], padded[3], padded[5], padded[7]].map(Vec4::splat),
                })
            }
            Some(c) => Form::Poly(Poly {
                even: c.iter().step_by(2).copied().collect(),
                odd: c.iter().skip(1).step_by(2).copied().collect(),
            }),
            None => Form::Table(KernelTable::new(kernel, TableIndex::RadiusSquared)),
        };
        Self { kernel, form }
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
    /// each one.
    #[inline(always)]
    pub(crate) fn with<J: WithProfile>(&self, job: J) -> J::Output {
        match &self.form {
            Form::Short(short) => job.run(short),
            Form::Poly(poly) => job.run(poly),
            Form::Table(table) => job.run(table),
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

    /// The weights at `s = 2Q − 1` (four lanes), zero where `s ≥ 1` (`Q ≥ 1`) or NaN.
    fn at(&self, s: Vec4) -> Vec4;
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

impl Profile for Short {
    const BOX: bool = true;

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
