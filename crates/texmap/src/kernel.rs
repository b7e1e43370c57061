//! Filter kernels: one family of separable and radial profiles with exact formulas and
//! lookup tables (survey, "Direct Convolution"; ALGORITHMS.md §3, §7, §8).
//!
//! A [`Kernel`] is a 1-D profile `k(x)`, even, zero for `|x| ≥ radius`. It is used two ways:
//! - *separably*, `k(x)·k(y)`, normalized by [`Kernel::integral_1d`] so that `∫k = 1`;
//! - *radially*, `k(|p|)` over the plane, normalized by [`Kernel::integral_radial`] so that
//!   `∬k(|p|) dp = 1` (EWA, Feibush–Levoy–Cook).
//!
//! Supersampling's pixel filter uses the separable form.
//!
//! Units are the caller's: a pixel filter reads `x` in pixels, EWA reads the ellipse's
//! normalized radius scaled to the kernel's radius. [`KernelTable`] tabulates a profile for the
//! hot loops, indexed by `r²` (radial use, no square root per texel) or by `|x|` (separable).

use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};

/// A filter kernel's profile.
///
/// Parameterized kernels print and parse with their parameters (`gaussian:2`,
/// `mitchell:0.2,0.4`, `lanczos:3`); the bare name gives the defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kernel {
    /// `1` on `|x| < ½` (radius ½): the pixel as a square.
    Box,
    /// `1 − |x|` (radius 1), the tent; Blinn & Newell's pyramid filter in 2-D.
    Triangle,
    /// The cubic B-spline (radius 2): smooth, positive, blurry.
    BSpline,
    /// `exp(−α x²)` truncated at radius 1 (not shifted to zero there). `α = 2` (the EWA
    /// default) puts σ at ½ and the rim weight at `e^−2 ≈ 0.135`.
    Gaussian {
        /// Falloff `α > 0`.
        alpha: f32,
    },
    /// Mitchell & Netravali's cubic family (radius 2); `B = C = ⅓` is their recommendation.
    Mitchell {
        /// Blur parameter `B`.
        b: f32,
        /// Ringing parameter `C`.
        c: f32,
    },
    /// Catmull–Rom, the Mitchell cubic with `B = 0, C = ½` (radius 2, interpolating).
    CatmullRom,
    /// `sinc(x)·sinc(x/a)` on `|x| < a` (radius `a`), the Lanczos-windowed sinc.
    Lanczos {
        /// Window half-width `a`, in `[1, 8]`; 3 by default.
        a: f32,
    },
}

impl Default for Kernel {
    /// The Gaussian with `α = 2`, EWA's weight function.
    fn default() -> Self {
        Kernel::Gaussian { alpha: Kernel::DEFAULT_ALPHA }
    }
}

impl Kernel {
    /// The default Gaussian falloff.
    pub const DEFAULT_ALPHA: f32 = 2.0;
    /// Mitchell & Netravali's recommended `B = C = ⅓`.
    pub const MITCHELL: Kernel = Kernel::Mitchell { b: 1.0 / 3.0, c: 1.0 / 3.0 };
    /// The default Lanczos window.
    pub const LANCZOS3: Kernel = Kernel::Lanczos { a: 3.0 };
    /// One of each kernel with default parameters, in the documented order.
    pub const ALL: [Kernel; 7] = [
        Kernel::Box,
        Kernel::Triangle,
        Kernel::BSpline,
        Kernel::Gaussian { alpha: Kernel::DEFAULT_ALPHA },
        Kernel::MITCHELL,
        Kernel::CatmullRom,
        Kernel::LANCZOS3,
    ];

    /// The kernel's family name, without parameters.
    pub fn family(self) -> &'static str {
        match self {
            Kernel::Box => "box",
            Kernel::Triangle => "triangle",
            Kernel::BSpline => "bspline",
            Kernel::Gaussian { .. } => "gaussian",
            Kernel::Mitchell { .. } => "mitchell",
            Kernel::CatmullRom => "catmull-rom",
            Kernel::Lanczos { .. } => "lanczos",
        }
    }

    /// Support radius: `k(x) = 0` for `|x| ≥ radius`.
    pub fn radius(self) -> f64 {
        match self {
            Kernel::Box => 0.5,
            Kernel::Triangle | Kernel::Gaussian { .. } => 1.0,
            Kernel::BSpline | Kernel::Mitchell { .. } | Kernel::CatmullRom => 2.0,
            Kernel::Lanczos { a } => f64::from(a),
        }
    }

    /// True when the kernel is never negative (box, triangle, B-spline, Gaussian; checked on a
    /// grid of 4097 points). Filters that draw samples from the kernel as a distribution use
    /// `|k|` and a sign otherwise.
    pub fn is_nonnegative(self) -> bool {
        let r = self.radius();
        (0..=4096).all(|k| self.eval(r * f64::from(k) / 4096.0) >= -1e-12)
    }

    /// Check the parameters.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `kernel` for a non-finite or out-of-range parameter.
    pub fn validate(self) -> Result<Self> {
        let bad = |what: &str| Err(Error::invalid("kernel", format!("{}: {what}", self.family())));
        match self {
            Kernel::Gaussian { alpha } if !(alpha.is_finite() && alpha > 0.0 && alpha <= 1000.0) => {
                bad(&format!("alpha must be in (0, 1000], got {alpha}"))
            }
            Kernel::Mitchell { b, c }
                if !(b.is_finite()
                    && c.is_finite()
                    && (-1.0..=2.0).contains(&b)
                    && (-1.0..=2.0).contains(&c)) =>
            {
                bad(&format!("B and C must be finite and in [-1, 2], got B = {b}, C = {c}"))
            }
            Kernel::Lanczos { a } if !(a.is_finite() && (1.0..=8.0).contains(&a)) => {
                bad(&format!("a must be in [1, 8], got {a}"))
            }
            _ => Ok(self),
        }
    }

    /// The profile's formula at `x` (not normalized): `k(0) = 1` for every kernel but the
    /// B-spline (`⅔`) and Mitchell (`1 − B/3`); exactly 0 for `|x| ≥ radius`.
    pub fn eval(self, x: f64) -> f64 {
        let x = x.abs();
        if x >= self.radius() || x.is_nan() {
            return 0.0;
        }
        match self {
            Kernel::Box => 1.0,
            Kernel::Triangle => 1.0 - x,
            Kernel::BSpline => mitchell(x, 1.0, 0.0),
            Kernel::Gaussian { alpha } => (-f64::from(alpha) * x * x).exp(),
            Kernel::Mitchell { b, c } => mitchell(x, f64::from(b), f64::from(c)),
            Kernel::CatmullRom => mitchell(x, 0.0, 0.5),
            Kernel::Lanczos { a } => sinc(x) * sinc(x / f64::from(a)),
        }
    }

    /// `∫ k(x) dx` over the line (1 for box, triangle, B-spline and the Mitchell family;
    /// computed by quadrature for the others). Divide [`Kernel::eval`] by it for a kernel that
    /// integrates to one.
    pub fn integral_1d(self) -> f64 {
        2.0 * quadrature(self.radius(), |x| self.eval(x))
    }

    /// `∬ k(|p|) dp = 2π ∫ k(r) r dr` over the plane. Divide [`Kernel::eval`] of the distance
    /// by it for a radial kernel that integrates to one.
    pub fn integral_radial(self) -> f64 {
        2.0 * std::f64::consts::PI * quadrature(self.radius(), |r| self.eval(r) * r)
    }
}

/// Mitchell & Netravali's cubic at `x ≥ 0` (B = 1, C = 0 is the cubic B-spline).
fn mitchell(x: f64, b: f64, c: f64) -> f64 {
    let (x2, x3) = (x * x, x * x * x);
    let k = if x < 1.0 {
        (12.0 - 9.0 * b - 6.0 * c) * x3 + (-18.0 + 12.0 * b + 6.0 * c) * x2 + (6.0 - 2.0 * b)
    } else if x < 2.0 {
        (-b - 6.0 * c) * x3 + (6.0 * b + 30.0 * c) * x2 + (-12.0 * b - 48.0 * c) * x + (8.0 * b + 24.0 * c)
    } else {
        0.0
    };
    k / 6.0
}

/// `sin(πx)/(πx)`, 1 at 0.
pub(crate) fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-8 {
        return 1.0;
    }
    let px = std::f64::consts::PI * x;
    px.sin() / px
}

/// `∫₀^radius f` by 5-point Gauss–Legendre on 1024 equal pieces. The pieces' ends include every
/// breakpoint of the piecewise kernels (½, 1, 2 are multiples of radius/1024 for their radii),
/// so the polynomial kernels integrate exactly to rounding and the smooth ones to ~1e-14.
fn quadrature(radius: f64, f: impl Fn(f64) -> f64) -> f64 {
    const NODES: [f64; 5] =
        [0.0, 0.538_469_310_105_683, -0.538_469_310_105_683, 0.906_179_845_938_664, -0.906_179_845_938_664];
    const WEIGHTS: [f64; 5] = [
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
        0.236_926_885_056_189,
    ];
    const PIECES: usize = 1024;
    let h = radius / PIECES as f64;
    let mut sum = 0.0;
    for p in 0..PIECES {
        let mid = (p as f64 + 0.5) * h;
        for (x, w) in NODES.iter().zip(WEIGHTS) {
            sum += w * f(mid + 0.5 * h * x);
        }
    }
    sum * 0.5 * h
}

impl fmt::Display for Kernel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Kernel::Gaussian { alpha } => write!(f, "gaussian:{alpha}"),
            Kernel::Mitchell { b, c } => write!(f, "mitchell:{b},{c}"),
            Kernel::Lanczos { a } => write!(f, "lanczos:{a}"),
            k => f.write_str(k.family()),
        }
    }
}

impl FromStr for Kernel {
    type Err = Error;

    /// `box`, `triangle`, `bspline`, `gaussian[:ALPHA]`, `mitchell[:B,C]`, `catmull-rom`,
    /// `lanczos[:A]`.
    fn from_str(s: &str) -> Result<Self> {
        let (name, params) = match s.split_once(':') {
            Some((n, p)) => (n, Some(p)),
            None => (s, None),
        };
        let number = |p: &str| {
            p.trim()
                .parse::<f32>()
                .map_err(|_| Error::invalid("kernel", format!("{s:?}: {p:?} is not a number")))
        };
        let kernel = match (name, params) {
            ("box", None) => Kernel::Box,
            ("triangle", None) => Kernel::Triangle,
            ("bspline", None) => Kernel::BSpline,
            ("catmull-rom", None) => Kernel::CatmullRom,
            ("gaussian", None) => Kernel::default(),
            ("gaussian", Some(p)) => Kernel::Gaussian { alpha: number(p)? },
            ("mitchell", None) => Kernel::MITCHELL,
            ("mitchell", Some(p)) => {
                let (b, c) = p.split_once(',').ok_or_else(|| {
                    Error::invalid("kernel", format!("{s:?}: mitchell takes two parameters, mitchell:B,C"))
                })?;
                Kernel::Mitchell { b: number(b)?, c: number(c)? }
            }
            ("lanczos", None) => Kernel::LANCZOS3,
            ("lanczos", Some(p)) => Kernel::Lanczos { a: number(p)? },
            _ => {
                return Err(Error::invalid(
                    "kernel",
                    format!(
                        "unknown kernel {s:?}; valid kernels: box, triangle, bspline, gaussian[:ALPHA], \
                         mitchell[:B,C], catmull-rom, lanczos[:A]"
                    ),
                ))
            }
        };
        kernel.validate()
    }
}

/// How a [`KernelTable`] is indexed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableIndex {
    /// By `q = r²/radius²` in `[0, 1)`: radial use without a square root per lookup.
    RadiusSquared,
    /// By `t = |x|/radius` in `[0, 1)`: separable use.
    Distance,
}

/// A kernel tabulated for hot loops: `entries + 1` samples of the profile, read with linear
/// interpolation, zero at and past the radius.
///
/// Values are the kernel's [`Kernel::eval`] (not normalized): filters divide by the sum of the
/// weights they used, which makes the scale irrelevant. Accuracy: linear interpolation errs by
/// at most `h²/8·max|w''|` with `h = 1/entries` in the table's variable where the profile is
/// smooth in it; indexed by `r²`, the cubics' `|x|³` term becomes `q^{3/2}` (error ∝ `h^{1.5}`
/// in the first interval) and the tent's `|x|` becomes `√q` (∝ `√h`).
/// [`KernelTable::error_bound`] measures the maximum against the formula.
#[derive(Clone, Debug, PartialEq)]
pub struct KernelTable {
    kernel: Kernel,
    index: TableIndex,
    /// `values[k]` = profile at `k/entries` of the table variable, then one 0 past the end so
    /// the interpolation at the last interval needs no branch.
    values: Box<[f32]>,
    entries: f32,
}

impl KernelTable {
    /// The default size: 2048 intervals (8 KiB, L1-resident): within 2e-5 of every default
    /// kernel indexed by distance and of the smooth ones indexed by `r²`; within 4e-5 of the
    /// cubics indexed by `r²` (their `q^{3/2}` term), and within `√h/4 = 0.0055` of the tent
    /// indexed by `r²` (`1 − √q` has a kink at 0). All tested.
    pub const ENTRIES: usize = 2048;

    /// `kernel` tabulated over `[0, radius)` by `index`, with [`KernelTable::ENTRIES`] intervals.
    pub fn new(kernel: Kernel, index: TableIndex) -> Self {
        Self::with_entries(kernel, index, Self::ENTRIES)
    }

    /// As [`KernelTable::new`] with `entries` intervals (at least 1).
    pub fn with_entries(kernel: Kernel, index: TableIndex, entries: usize) -> Self {
        let entries = entries.max(1);
        let radius = kernel.radius();
        let mut values: Vec<f32> = (0..=entries)
            .map(|k| {
                let t = k as f64 / entries as f64;
                let x = match index {
                    TableIndex::RadiusSquared => t.sqrt() * radius,
                    TableIndex::Distance => t * radius,
                };
                // The last sample is the limit from inside (the Gaussian's truncation value), so
                // interpolation just inside the rim is right; lookups at t >= 1 return 0.
                let x = if k == entries { radius * (1.0 - 1e-12) } else { x };
                kernel.eval(x) as f32
            })
            .collect();
        values.push(0.0);
        Self { kernel, index, values: values.into_boxed_slice(), entries: entries as f32 }
    }

    /// The kernel tabulated.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// How the table is indexed.
    pub fn index(&self) -> TableIndex {
        self.index
    }

    /// The profile at table variable `t` (`q = r²/radius²` or `|x|/radius`), linearly
    /// interpolated; 0 for `t ≥ 1`, `t < 0` or NaN.
    #[inline(always)]
    pub fn at(&self, t: f32) -> f32 {
        // NaN and t ≥ 1 read nothing; negative t (rounding below 0) reads entry 0.
        if t.is_nan() || t >= 1.0 {
            return 0.0;
        }
        let x = t.max(0.0) * self.entries;
        // Through i32: the unsigned saturating cast costs extra instructions, and 0 ≤ x <
        // entries here.
        let i = x as i32 as usize;
        let f = x - i as f32;
        // i <= entries - 1 since t < 1 (x < entries; x rounds to entries only when t is within
        // an ulp of 1, where values[entries + 1] = 0 keeps the index in range).
        let i = i.min(self.values.len() - 2);
        let (a, b) = (self.values[i], self.values[i + 1]);
        a + (b - a) * f
    }

    /// The largest difference between [`KernelTable::at`] and [`Kernel::eval`] over a fine
    /// grid of the table variable (for tests and documentation).
    pub fn error_bound(&self) -> f64 {
        let radius = self.kernel.radius();
        (0..100_000)
            .map(|k| {
                let t = (k as f64 + 0.5) / 100_000.0;
                let x = match self.index {
                    TableIndex::RadiusSquared => t.sqrt() * radius,
                    TableIndex::Distance => t * radius,
                };
                (f64::from(self.at(t as f32)) - self.kernel.eval(x)).abs()
            })
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent check of the integrals: a plain midpoint sum, 2e6 steps (error ~1e-10 for
    /// the smooth kernels, ~1/step for the box's jump).
    fn midpoint(radius: f64, f: impl Fn(f64) -> f64) -> f64 {
        let n = 2_000_000;
        let h = radius / n as f64;
        (0..n).map(|k| f((k as f64 + 0.5) * h)).sum::<f64>() * h
    }

    #[test]
    fn each_kernel_integrates_to_its_stated_constant() {
        for k in Kernel::ALL {
            let one_d = k.integral_1d();
            let plain = 2.0 * midpoint(k.radius(), |x| k.eval(x));
            assert!((one_d - plain).abs() < 1e-6, "{k}: {one_d} vs {plain}");
            // The piecewise-cubic family integrates to exactly 1.
            if matches!(
                k,
                Kernel::Box
                    | Kernel::Triangle
                    | Kernel::BSpline
                    | Kernel::Mitchell { .. }
                    | Kernel::CatmullRom
            ) {
                assert!((one_d - 1.0).abs() < 1e-12, "{k}: {one_d}");
            }
            let radial = k.integral_radial();
            let plain = 2.0 * std::f64::consts::PI * midpoint(k.radius(), |r| k.eval(r) * r);
            assert!((radial - plain).abs() < 1e-6 * plain.abs().max(1.0), "{k}: {radial} vs {plain}");
        }
        // Closed forms: ∫ exp(-αx²) over [-1, 1] for α = 2 is sqrt(π/2)·erf(√2) = 1.196288...;
        // the radial one is π(1 − e^−α)/α.
        let g = Kernel::default();
        assert!((g.integral_1d() - 1.196_288_013_322_4).abs() < 1e-9, "{}", g.integral_1d());
        let want = std::f64::consts::PI * (1.0 - (-2.0f64).exp()) / 2.0;
        assert!((g.integral_radial() - want).abs() < 1e-12);
        // Box: the unit square has area 1, its inscribed radial disc π/4.
        assert!((Kernel::Box.integral_radial() - std::f64::consts::PI / 4.0).abs() < 1e-12);
    }

    #[test]
    fn kernels_vanish_at_and_past_their_radius_and_are_even() {
        for k in Kernel::ALL {
            let r = k.radius();
            for x in [r, r + 1e-9, r + 0.5, 10.0 * r, f64::INFINITY] {
                assert_eq!(k.eval(x), 0.0, "{k} at {x}");
                assert_eq!(k.eval(-x), 0.0, "{k} at -{x}");
            }
            assert_eq!(k.eval(f64::NAN), 0.0);
            for i in 0..100 {
                let x = r * i as f64 / 100.0;
                assert_eq!(k.eval(x), k.eval(-x), "{k}");
            }
            assert!(k.eval(0.0) > 0.0);
        }
        // Continuity at the breakpoints of the cubics (C0 for all; the B-spline is C2).
        for k in [Kernel::BSpline, Kernel::MITCHELL, Kernel::CatmullRom] {
            let (a, b) = (k.eval(1.0 - 1e-9), k.eval(1.0 + 1e-9));
            assert!((a - b).abs() < 1e-7, "{k}: {a} vs {b}");
            assert!(k.eval(2.0 - 1e-9).abs() < 1e-7);
        }
        // Catmull-Rom and Lanczos interpolate: 1 at 0, 0 at the other integers.
        for k in [Kernel::CatmullRom, Kernel::LANCZOS3] {
            assert!((k.eval(0.0) - 1.0).abs() < 1e-12);
            assert!(k.eval(1.0).abs() < 1e-12 && k.eval(2.0).abs() < 1e-12, "{k}");
        }
    }

    #[test]
    fn tables_reproduce_the_formula() {
        for k in Kernel::ALL {
            for index in [TableIndex::RadiusSquared, TableIndex::Distance] {
                let t = KernelTable::new(k, index);
                let err = t.error_bound();
                // h²/8·max|w''| < 2e-5 with h = 1/2048 for every profile smooth in the table's
                // variable. Under r² indexing the cubics' |x|³ term is q^{3/2}, erring about
                // 0.15·|c|·h^{1.5} in the first interval (1.9e-5 measured for Catmull-Rom), and
                // the tent is 1 − √q, whose kink at 0 gives √h/4.
                let h = 1.0 / KernelTable::ENTRIES as f64;
                let tolerance = match (k, index) {
                    (Kernel::Triangle, TableIndex::RadiusSquared) => 0.25 * h.sqrt(),
                    (
                        Kernel::BSpline | Kernel::Mitchell { .. } | Kernel::CatmullRom,
                        TableIndex::RadiusSquared,
                    ) => 4e-5,
                    _ => 2e-5,
                };
                assert!(err < tolerance, "{k} {index:?}: {err}");
                assert_eq!(t.at(1.0), 0.0);
                assert_eq!(t.at(1.5), 0.0);
                assert_eq!(t.at(f32::NAN), 0.0);
                assert!((f64::from(t.at(0.0)) - k.eval(0.0)).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn negative_lobes_are_detected() {
        assert!(Kernel::default().is_nonnegative());
        assert!(Kernel::BSpline.is_nonnegative());
        assert!(Kernel::Box.is_nonnegative() && Kernel::Triangle.is_nonnegative());
        assert!(!Kernel::CatmullRom.is_nonnegative());
        assert!(!Kernel::LANCZOS3.is_nonnegative());
        assert!(!Kernel::MITCHELL.is_nonnegative());
    }

    #[test]
    fn names_round_trip_and_bad_parameters_are_named() {
        for k in Kernel::ALL {
            assert_eq!(k.to_string().parse::<Kernel>().unwrap(), k, "{k}");
            assert_eq!(k.family().parse::<Kernel>().unwrap().family(), k.family());
        }
        assert_eq!("gaussian:3.5".parse::<Kernel>().unwrap(), Kernel::Gaussian { alpha: 3.5 });
        assert_eq!("mitchell:0,0.5".parse::<Kernel>().unwrap(), Kernel::Mitchell { b: 0.0, c: 0.5 });
        for bad in ["gaussian:-1", "gaussian:nan", "lanczos:0.5", "lanczos:x", "mitchell:1", "sinc", "box:2"]
        {
            let err = bad.parse::<Kernel>().unwrap_err().to_string();
            assert!(err.starts_with("kernel:"), "{bad}: {err}");
        }
    }
}
