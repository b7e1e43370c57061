//! The elliptical weighted average, `ewa` (base level) and `ewa-mip` (pyramid): constancy,
//! convex weights, agreement with direct f64 evaluations of the same Gaussian sums, cost
//! (area-proportional for `ewa`, the stated bound for `ewa-mip`), level choice, and quality
//! on the survey's figure 5.

mod common;

use std::f64::consts::PI;
use std::sync::Arc;

use common::noise_image;
use glam::{DVec4, Vec4};
use proptest::prelude::*;
use texmap::filter::{Ewa, EwaMip, EwaMipOptions, EwaOptions, Filter, FilterKind, Pixel};
use texmap::kernel::{Kernel, KernelTable, TableIndex};
use texmap::mapping::{Affine, Footprint, Homography, Mapping};
use texmap::prefilter::Pyramid;
use texmap::probe::{CountingProbe, NoProbe, Probe};
use texmap::scan::{self, Target};
use texmap::{scene, Image, Rgba, Texture, Wrap, WrapMode};

/// One lookup of `filter` at `fp` (the pixel and mapping are not used by these filters).
fn lookup<F: Filter, P: Probe>(filter: &F, fp: &Footprint, probe: &mut P) -> Rgba {
    let mapping = Affine::IDENTITY;
    filter.sample(fp, &Pixel { x: 0, y: 0, mapping: &mapping }, probe)
}

/// The number of texels one lookup reads.
fn reads<F: Filter>(filter: &F, fp: &Footprint) -> u64 {
    let mut probe = CountingProbe::new();
    lookup(filter, fp, &mut probe);
    probe.pending_texel_reads()
}

/// A footprint at `(u, v)` with Jacobian `[[du_dx, du_dy], [dv_dx, dv_dy]]`.
fn footprint(u: f64, v: f64, j: [[f64; 2]; 2]) -> Footprint {
    Footprint::from_f64(u, v, j)
}

/// `R(θ)·diag(major, minor)·[[1, shear], [0, 1]]`: any Jacobian up to a mirror.
fn jacobian(theta: f64, major: f64, minor: f64, shear: f64) -> [[f64; 2]; 2] {
    let (s, c) = theta.sin_cos();
    let a = [[major, major * shear], [0.0, minor]];
    [
        [c * a[0][0] - s * a[1][0], c * a[0][1] - s * a[1][1]],
        [s * a[0][0] + c * a[1][0], s * a[0][1] + c * a[1][1]],
    ]
}

/// Jacobians with singular values from 10^lo to 10^hi (log-uniform), any orientation, shear
/// up to 1, anisotropy up to 10^(hi − lo).
fn jacobian_strategy(lo: f64, hi: f64) -> impl Strategy<Value = [[f64; 2]; 2]> {
    (0.0..PI, lo..hi, lo..hi, -1.0f64..1.0)
        .prop_map(|(theta, a, b, shear)| jacobian(theta, 10f64.powf(a.max(b)), 10f64.powf(a.min(b)), shear))
}

/// The texel `(i, j)` of `image` under `wrap` (the definition, independent of the crate's fast
/// paths); `None` reads the border.
fn texel(image: &Image, wrap: Wrap, i: i64, j: i64) -> Option<Rgba> {
    let resolve = |k: i64, n: u32| -> Option<u32> { wrap.resolve(k.clamp(-(1 << 30), 1 << 30) as i32, n) };
    Some(image.get(resolve(i, image.width())?, resolve(j, image.height())?))
}

// --- Constancy and convexity ----------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// A constant texture (and border) stays constant through both filters, every wrap mode,
    /// any footprint from magnification to 10^5 texels per pixel: within 1e-5 relative (f32
    /// accumulation of up to a few hundred weights, then one division).
    #[test]
    fn constant_texture_gives_constant_output(
        wrap in prop::sample::select(Wrap::ALL.to_vec()),
        size in (1u32..40, 1u32..40),
        centre in (-300.0f64..300.0, -300.0f64..300.0),
        j in jacobian_strategy(-2.0, 5.0),
        kernel in prop::sample::select(vec![Kernel::default(), Kernel::Box, Kernel::LANCZOS3, Kernel::CatmullRom]),
    ) {
        let c = Vec4::new(0.2, 0.7, 0.35, 0.9);
        let tex = Texture::new(Image::new(size.0, size.1, c).unwrap(), WrapMode::uniform(wrap).with_border(c));
        let ewa = Ewa::new(&tex, &EwaOptions { kernel, max_texels: Some(4096), ..Default::default() }).unwrap();
        let mip = EwaMip::new(&tex, &EwaMipOptions { kernel, ..Default::default() }).unwrap();
        let fp = footprint(centre.0, centre.1, j);
        for (name, out) in [("ewa", lookup(&ewa, &fp, &mut NoProbe)), ("ewa-mip", lookup(&mip, &fp, &mut NoProbe))] {
            let err = ((out - c).abs() / c).max_element();
            prop_assert!(err <= 1e-5, "{} {} {}: {} vs {} ({:?})", name, wrap, kernel, out, c, fp);
        }
    }

    /// The weights are a convex combination: on images that are 1 at one texel and 0
    /// elsewhere (border 0), each output is in [0, 1], and over all such images they sum to
    /// 1 within 1e-5 (f32 sums of ≤ 200 weights).
    #[test]
    fn weights_are_non_negative_and_sum_to_one(
        centre in (10.0f64..22.0, 10.0f64..22.0),
        j in jacobian_strategy(-1.0, 0.6),
    ) {
        let fp = footprint(centre.0, centre.1, j);
        let mut total = 0.0f64;
        for k in 0..32 * 32 {
            let image = Image::from_fn(32, 32, |i, j| if i + 32 * j == k { Vec4::ONE } else { Vec4::ZERO }).unwrap();
            let tex = Texture::new(image, WrapMode::uniform(Wrap::Border));
            let w = lookup(&Ewa::new(&tex, &EwaOptions::default()).unwrap(), &fp, &mut NoProbe).x;
            prop_assert!((0.0..=1.0).contains(&w), "weight {} of texel {}", w, k);
            total += f64::from(w);
        }
        prop_assert!((total - 1.0).abs() < 1e-5, "weights sum to {}", total);
    }
}

// --- Agreement with direct evaluation -------------------------------------------------------

/// The least semi-axis the filters give a kernel's ellipse: 1 texel (Heckbert's `+1`) for a
/// non-negative kernel, else `R/r₀`, its radius over its first zero (found here by a scan in
/// steps of `R/10⁴` and bisection).
fn support(kernel: Kernel) -> f64 {
    if kernel.is_nonnegative() {
        return 1.0;
    }
    let r = kernel.radius();
    let mut hi = (1..=10_000).map(|k| r * f64::from(k) / 1e4).find(|&x| kernel.eval(x) <= 0.0).unwrap();
    let mut lo = hi - r / 1e4;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if kernel.eval(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    r / hi
}

/// EWA written plainly in f64: `M = J Jᵀ + s² I` (scaled to a level by `(su, sv)` first; `s`
/// from [`support`]), weight `k(√Q·R)` for `Q = dᵀ M⁻¹ d < 1` at every texel centre of a
/// generous box, normalized.
///
/// Returns the value and the sum's condition `Σ|w| / Σw` (1 for non-negative kernels), which
/// scales the rounding errors of negative lobes. `None` when the comparison is ill-posed: a
/// texel within 1e-5 of the rim (`|Q − 1| < 1e-5`), where the f32 filter may classify it either
/// way (the Gaussian's rim weight is e^−2, not 0), or weights that cancel to `Σw < Σ|w|/2`,
/// near where the filter may fall back to the Gaussian.
fn direct_ewa(
    image: &Image,
    wrap: Wrap,
    kernel: Kernel,
    fp: &Footprint,
    s: (f64, f64),
) -> Option<(Rgba, f64)> {
    let (ux, uy) = (f64::from(fp.du_dx) * s.0, f64::from(fp.du_dy) * s.0);
    let (vx, vy) = (f64::from(fp.dv_dx) * s.1, f64::from(fp.dv_dy) * s.1);
    let s2 = support(kernel).powi(2);
    let (m00, m01, m11) = (ux * ux + uy * uy + s2, ux * vx + uy * vy, vx * vx + vy * vy + s2);
    let det = m00 * m11 - m01 * m01;
    let (uc, vc) = (f64::from(fp.u) * s.0 - 0.5, f64::from(fp.v) * s.1 - 0.5);
    let (hu, hv) = (m00.sqrt() + 2.0, m11.sqrt() + 2.0);
    let at = |i: i64, j: i64| texel(image, wrap, i, j).unwrap_or(Vec4::ZERO).as_dvec4();
    let (mut sum, mut weight, mut magnitude) = (DVec4::ZERO, 0f64, 0f64);
    for j in (vc - hv).floor() as i64..=(vc + hv).ceil() as i64 {
        for i in (uc - hu).floor() as i64..=(uc + hu).ceil() as i64 {
            let (du, dv) = (i as f64 - uc, j as f64 - vc);
            let q = (m11 * du * du - 2.0 * m01 * du * dv + m00 * dv * dv) / det;
            if (q - 1.0).abs() < 1e-5 {
                return None;
            }
            if q < 1.0 {
                let w = kernel.eval(q.sqrt() * kernel.radius());
                sum += w * at(i, j);
                weight += w;
                magnitude += w.abs();
            }
        }
    }
    (weight >= magnitude / 2.0).then(|| ((sum / weight).as_vec4(), magnitude / weight))
}

/// `ewa` on a 1:1 identity warp is a Gaussian blur: with `J = I` the `+1` gives `M = 2I` and
/// the weights are `exp(−α |d|²/2)` for texel-centre offsets `|d|² < 2`, written out directly
/// here (no ellipse code) and compared at sub-texel positions over a noise image.
///
/// Tolerance from the weights' stated accuracy, per pixel: at most 8 texels have `|d|² < 2`,
/// so for weights accurate to `ε` (the polynomial's 2e-6 for `α = 2`, the table's measured
/// `KernelTable::error_bound` for `α = 20`) the normalized output of texels in `[0, 1]` errs
/// by at most `8ε/Σw` (`Σw` the reference's weight sum), plus 1e-6 of f32 rounding.
#[test]
fn ewa_on_an_identity_warp_is_a_gaussian_blur() {
    let image = noise_image(40, 40, 7);
    let tex = Texture::new(image.clone(), WrapMode::uniform(Wrap::Clamp));
    for (alpha, eps) in [
        (2.0f32, 2e-6),
        (20.0, KernelTable::new(Kernel::Gaussian { alpha: 20.0 }, TableIndex::RadiusSquared).error_bound()),
    ] {
        let kernel = Kernel::Gaussian { alpha };
        let filter = Ewa::new(&tex, &EwaOptions { kernel, ..Default::default() }).unwrap();
        let (mut worst, mut worst_ratio) = (0f64, 0f64);
        for y in 3..37u32 {
            for x in 3..37u32 {
                let (u, v) = (
                    f64::from(x) + 0.5 + 0.37 * (f64::from(x * y)).sin(),
                    f64::from(y) + 0.5 + 0.41 * f64::from(x + 2 * y).cos(),
                );
                let got = lookup(&filter, &footprint(u, v, [[1.0, 0.0], [0.0, 1.0]]), &mut NoProbe);
                let (mut sum, mut weight) = (DVec4::ZERO, 0f64);
                for j in y as i64 - 3..=y as i64 + 3 {
                    for i in x as i64 - 3..=x as i64 + 3 {
                        let d2 = (i as f64 + 0.5 - u).powi(2) + (j as f64 + 0.5 - v).powi(2);
                        if d2 < 2.0 {
                            let w = (-f64::from(alpha) * d2 / 2.0).exp();
                            sum += w * image.get(i as u32, j as u32).as_dvec4();
                            weight += w;
                        }
                    }
                }
                let want = sum / weight;
                let err = (got.as_dvec4() - want).abs().max_element();
                let tolerance = 8.0 * eps / weight + 1e-6;
                assert!(err <= tolerance, "α = {alpha} at ({u}, {v}): {err} > {tolerance}");
                worst = worst.max(err);
                worst_ratio = worst_ratio.max(err / tolerance);
            }
        }
        eprintln!(
            "identity blur α = {alpha}: worst error {worst:.2e}, at most {worst_ratio:.2} of its tolerance"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// `ewa` equals the plain f64 sum of [`direct_ewa`] for sheared, rotated and anisotropic
    /// footprints up to 40 texels, any wrap mode, the polynomial-weight Gaussian and the
    /// table-weight Mitchell kernel (negative lobes). Tolerance `5e-5 × Σ|w|/Σw`: weights
    /// within 2e-5 of the kernel (the table's stated accuracy; the polynomial's is 2e-6), `Q`
    /// within 1e-6 in f32, and a weight sum of at least 0.5 for the Gaussian (nearest centre
    /// at `Q ≤ ½`), so the normalized result errs by at most about `2·2e-5/0.5` per unit of
    /// texel range, times the condition `Σ|w|/Σw` where lobes cancel; f32 segment sums add a
    /// few 1e-7.
    #[test]
    fn ewa_equals_a_direct_elliptical_sum(
        wrap in prop::sample::select(Wrap::ALL.to_vec()),
        centre in (-20.0f64..90.0, -20.0f64..90.0),
        j in jacobian_strategy(-1.0, 1.6),
        kernel in prop::sample::select(vec![Kernel::default(), Kernel::MITCHELL]),
    ) {
        let image = noise_image(64, 48, 11);
        let tex = Texture::new(image.clone(), WrapMode::uniform(wrap));
        let filter = Ewa::new(&tex, &EwaOptions { kernel, ..Default::default() }).unwrap();
        let fp = footprint(centre.0, centre.1, j);
        if let Some((want, condition)) = direct_ewa(&image, wrap, kernel, &fp, (1.0, 1.0)) {
            let got = lookup(&filter, &fp, &mut NoProbe);
            let err = (got - want).abs().max_element();
            prop_assert!(f64::from(err) <= 5e-5 * condition, "{} {}: {} vs {} ({:?})", wrap, kernel, got, want, fp);
        }
    }

    /// `ewa-mip` on a level is the same direct sum on that level's texels: footprints with the
    /// minor axis exactly `2^k` read level `k` alone (`frac λ = 0`), scaled by the level's size.
    #[test]
    fn ewa_mip_on_an_exact_level_equals_the_direct_sum_there(
        k in 0u32..4,
        theta in 0.0..PI,
        ratio in 1.0f64..12.0,
        centre in (0.0f64..256.0, 0.0f64..256.0),
    ) {
        let image = noise_image(256, 256, 5);
        let tex = Texture::new(image.clone(), WrapMode::uniform(Wrap::Repeat));
        let mip = EwaMip::new(&tex, &EwaMipOptions::default()).unwrap();
        let pyramid = mip.pyramid().clone();
        let s = f64::from(1u32 << k);
        let fp = footprint(centre.0, centre.1, jacobian(theta, s * ratio, s, 0.0));
        let level = pyramid.level(k as usize).image();
        let scale = pyramid.scale(k as usize);
        if let Some((want, _)) = direct_ewa(level, Wrap::Repeat, Kernel::default(), &fp, (f64::from(scale.0), f64::from(scale.1))) {
            let got = lookup(&mip, &fp, &mut NoProbe);
            prop_assert!((got - want).abs().max_element() <= 5e-5, "level {}: {} vs {}", k, got, want);
        }
    }
}

// --- Cost -----------------------------------------------------------------------------------

/// `ewa`'s reads grow with the ellipse's area, as the survey says (cost ∝ area): for every
/// scale, `|reads − π a' b'| ≤ 2 hu + 2 hv + 1` (the bound of its row spans: each row reads its
/// chord ± 1 texel, the chords sum to the area ± the longest chord), and doubling the scale
/// quadruples the reads within 10% once the ellipse spans 16 texels or more.
#[test]
fn ewa_cost_grows_with_the_ellipse_area() {
    let tex = Texture::new(noise_image(64, 64, 3), WrapMode::uniform(Wrap::Repeat));
    let filter = Ewa::new(&tex, &EwaOptions { max_texels: None, ..Default::default() }).unwrap();
    for (theta, ratio) in [(0.0, 1.0f64), (0.3, 4.0), (1.1, 16.0)] {
        let mut previous = None;
        for e in 0..8 {
            let s = 2f64.powi(e);
            let j = jacobian(theta, s * ratio.sqrt(), s / ratio.sqrt(), 0.0);
            let fp = footprint(31.3, 17.8, j);
            let n = reads(&filter, &fp) as f64;
            // After the +1: semi-axes a' b', bounding half-widths hu hv.
            let (a, b) = (s * ratio.sqrt(), s / ratio.sqrt());
            let area = PI * ((a * a + 1.0) * (b * b + 1.0)).sqrt();
            let (m00, m11) =
                (j[0][0].powi(2) + j[0][1].powi(2) + 1.0, j[1][0].powi(2) + j[1][1].powi(2) + 1.0);
            let slack = 2.0 * (m00.sqrt() + m11.sqrt()) + 1.0;
            assert!(
                (n - area).abs() <= slack,
                "scale {s} ratio {ratio}: {n} reads vs area {area:.1} ± {slack:.1}"
            );
            if let Some(p) = previous {
                if b * 2.0 >= 16.0 {
                    let growth = n / p;
                    assert!(
                        (3.6..=4.4).contains(&growth),
                        "scale {s} ratio {ratio}: reads grew {growth:.2}×"
                    );
                }
            }
            previous = Some(n);
        }
    }
}

/// Level `k` of a 256² pyramid painted the value `k` (all four channels of level k are
/// `(k, k, k, 1)`), repeating.
fn painted_pyramid() -> Arc<Pyramid> {
    let levels = (0..Pyramid::level_count(256, 256))
        .map(|l| {
            let (w, h) = Pyramid::level_size(256, 256, l);
            Image::new(w, h, Vec4::new(l as f32, l as f32, l as f32, 1.0)).unwrap()
        })
        .collect();
    Arc::new(Pyramid::from_levels(levels, WrapMode::uniform(Wrap::Repeat)).unwrap())
}

/// `ewa` reads at most `max_texels`: a footprint whose bound `π a' b' + 2hu + 2hv + 1` fits
/// stays on level 0 (cost ∝ area), one that does not moves to the finest level where it fits.
#[test]
fn ewa_budget_moves_to_the_finest_level_that_fits() {
    let options = EwaOptions { max_texels: Some(1000), ..Default::default() };
    let filter = Ewa::from_pyramid(painted_pyramid(), &options).unwrap();
    let bound = |s: f64| PI * (s * s + 1.0) + 4.0 * (s * s + 1.0).sqrt() + 1.0;
    for s in [1.0, 8.0, 16.0, 17.0, 18.0, 20.0, 40.0, 80.0, 150.0, 1000.0, 1e5, 1e9] {
        let fp = footprint(100.3, 50.7, [[s, 0.0], [0.0, s]]);
        let mut probe = CountingProbe::new();
        let out = lookup(&filter, &fp, &mut probe);
        let n = probe.pending_texel_reads();
        // The finest level whose scaled ellipse fits (levels halve exactly on 256²).
        let want = (0..9).find(|&l| bound(s / f64::from(1u32 << l)) <= 1000.0);
        match want {
            Some(l) => {
                // A weighted mean of the constant l: within f32 rounding of it.
                assert!((out.x - l as f32).abs() < 1e-5, "scale {s}: level {} instead of {l}", out.x);
                assert!(n <= 1000, "scale {s}: {n} reads");
            }
            // Nothing fits: the coarsest texel, 1 read.
            None => assert_eq!((out.x, n), (8.0, 1), "scale {s}"),
        }
        if s <= 16.0 {
            assert!(out.x.abs() < 1e-5, "scale {s} fits at level 0");
        }
    }
}

/// `ewa-mip` never reads more than [`EwaMip::max_texel_reads`] on the figure-5 footprints,
/// including the rows right below the horizon (sampled down to 10^-4 pixels from it, where the
/// footprint is 10^5 texels long and clamped).
#[test]
fn ewa_mip_reads_stay_within_the_bound_on_figure5() {
    let scene = scene::figure5(1024, 768).unwrap();
    let bound = u64::from(EwaMip::max_texel_reads(16.0));
    let filter = FilterKind::EwaMip.build(&scene.texture).unwrap();
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let (_, probe) = scan::warp_counted(&filter, &scene.mapping, &target).unwrap();
    eprintln!(
        "figure 5: ewa-mip reads mean {:.1}, max {} (bound {bound})",
        probe.mean_texel_reads(),
        probe.max_texel_reads
    );
    assert!(probe.max_texel_reads <= bound, "{} > {bound}", probe.max_texel_reads);
    assert_eq!(probe.lookups, 1024 * 672);
    // Just below the horizon (row 96.0 on screen).
    let mip = EwaMip::new(&scene.texture, &EwaMipOptions::default()).unwrap();
    let mut worst = 0;
    for dy in [1e-4, 1e-3, 0.01, 0.1, 0.5, 1.0, 2.0] {
        for x in (0..1024).step_by(13) {
            let fp = scene.mapping.footprint(f64::from(x) + 0.5, 96.0 + dy).unwrap();
            let n = reads(&mip, &fp);
            worst = worst.max(n);
            assert!(n <= bound, "{n} reads at x {x}, {dy} below the horizon");
        }
    }
    eprintln!("horizon rows: max reads {worst}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The bound holds for any footprint: singular values from 10^-3 to 10^7 texels, any
    /// anisotropy and orientation, clamps from 1 to 64, on a square power-of-two texture, an odd
    /// one, and a 64×4 one whose short side stops halving after level 2.
    #[test]
    fn ewa_mip_reads_stay_within_the_bound_on_extreme_footprints(
        j in jacobian_strategy(-3.0, 7.0),
        centre in (-1e4f64..1e4, -1e4f64..1e4),
        n in prop::sample::select(vec![1.0f32, 4.0, 16.0, 64.0]),
        size in prop::sample::select(vec![(256u32, 256u32), (37, 91), (64, 4)]),
        wrap in prop::sample::select(Wrap::ALL.to_vec()),
    ) {
        let tex = Texture::new(noise_image(size.0, size.1, 2), WrapMode::uniform(wrap));
        let mip = EwaMip::new(&tex, &EwaMipOptions { max_anisotropy: n, ..Default::default() }).unwrap();
        let fp = footprint(centre.0, centre.1, j);
        let mut probe = CountingProbe::new();
        let out = lookup(&mip, &fp, &mut probe);
        let bound = u64::from(EwaMip::max_texel_reads(n));
        prop_assert!(probe.pending_texel_reads() <= bound, "{} > {} ({:?}, N {})", probe.pending_texel_reads(), bound, fp, n);
        prop_assert!(out.is_finite());
    }
}

/// Non-finite and enormous footprints give finite colours without reading unboundedly: within
/// the budget (65 536) or, without one, the safety limit of 2^28 reads.
#[test]
fn filters_are_total_on_degenerate_footprints() {
    let tex =
        Texture::new(noise_image(16, 16, 1), WrapMode::uniform(Wrap::Border).with_border(Vec4::splat(0.25)));
    let ewa = Ewa::new(&tex, &EwaOptions::default()).unwrap();
    let unbounded = Ewa::new(&tex, &EwaOptions { max_texels: None, ..Default::default() }).unwrap();
    let mip = EwaMip::new(&tex, &EwaMipOptions::default()).unwrap();
    let big = f32::MAX;
    let cases = [
        Footprint { u: f32::NAN, ..Footprint::identity(0.0, 0.0) },
        Footprint { u: 3.0, v: f32::INFINITY, ..Footprint::identity(0.0, 0.0) },
        Footprint { du_dx: f32::NAN, ..Footprint::identity(3.0, 4.0) },
        Footprint { du_dx: f32::INFINITY, dv_dy: 0.0, ..Footprint::identity(3.0, 4.0) },
        Footprint { u: 1e30, v: -1e30, du_dx: 1e30, dv_dx: 1e-30, du_dy: -1e30, dv_dy: 1e30 },
        Footprint { u: 5.0, v: 5.0, du_dx: big, dv_dx: big, du_dy: big, dv_dy: big },
        Footprint { u: 5.0, v: 5.0, du_dx: 0.0, dv_dx: 0.0, du_dy: 0.0, dv_dy: 0.0 },
        Footprint { u: 5.0, v: 5.0, du_dx: 1e6, dv_dx: 1e6, du_dy: 1e6, dv_dy: 1e6 },
        Footprint { u: 5.0, v: 5.0, du_dx: 1e-30, dv_dx: 0.0, du_dy: 0.0, dv_dy: 1e9 },
    ];
    for fp in cases {
        for (name, out, n, limit) in [
            ("ewa", lookup(&ewa, &fp, &mut NoProbe), reads(&ewa, &fp), 1 << 16),
            (
                "ewa none",
                lookup(&unbounded, &fp, &mut NoProbe),
                reads(&unbounded, &fp),
                u64::from(Ewa::SAFETY_TEXELS),
            ),
            (
                "ewa-mip",
                lookup(&mip, &fp, &mut NoProbe),
                reads(&mip, &fp),
                u64::from(EwaMip::max_texel_reads(16.0)),
            ),
        ] {
            assert!(out.is_finite(), "{name} {fp:?}: {out}");
            assert!(n <= limit, "{name} {fp:?}: {n} reads");
        }
    }
}

// --- Level choice ---------------------------------------------------------------------------

/// OpenImageIO's test, for `ewa-mip`: with level `k` painted the value `k`, an isotropic
/// `2^k` minification reads level `k` alone (the whole image is `k`), `2^(k+½)` blends levels
/// `k` and `k + 1` evenly, magnification reads level 0, and an anisotropic footprint takes its
/// level from the minor axis — widened by the clamp when the ratio exceeds it.
#[test]
fn ewa_mip_level_choice_paints_the_expected_level() {
    let mip = EwaMip::from_pyramid(painted_pyramid(), &EwaMipOptions::default()).unwrap();
    let render = |su: f64, sv: f64| {
        let mapping = Affine::from_rows([[su, 0.0, 3.3], [0.0, sv, -7.9]]).unwrap();
        scan::scan::<_, _, NoProbe>(&mip, &mapping, &Target::new(24, 20)).unwrap().0
    };
    let check = |su: f64, sv: f64, want: f32, what: &str| {
        for t in render(su, sv).texels() {
            assert!((t.x - want).abs() <= 1e-5, "{what}: {} instead of {want}", t.x);
        }
    };
    check(0.25, 0.25, 0.0, "magnification");
    for k in 0..8 {
        let s = f64::from(1u32 << k);
        check(s, s, k as f32, &format!("2^{k}"));
        check(s * 2f64.sqrt(), s * 2f64.sqrt(), k as f32 + 0.5, &format!("2^({k}+½)"));
        if k < 5 {
            // Minor axis 2^k, ratio 8 (under the clamp of 16): level k.
            check(8.0 * s, s, k as f32, &format!("8:1 at 2^{k}"));
            // Ratio 64: the minor axis is widened to major/16 = 4·2^k: level k + 2.
            check(s, 64.0 * s, k as f32 + 2.0, &format!("1:64 at 2^{k}"));
        }
    }
    // Past the coarsest level: its texel.
    check(1e6, 1e6, 8.0, "past the top");
}

// --- Quality on figure 5 --------------------------------------------------------------------

/// In the distance of figure 5 `ewa-mip` is closer to the supersampled reference than
/// `trilinear` (which blurs along the horizon: its square footprint follows the major axis)
/// and clearly closer than `point` and `bilinear` (which alias).
#[test]
fn ewa_mip_is_sharper_than_trilinear_and_does_not_alias_on_figure5() {
    let scene = scene::figure5(256, 192).unwrap();
    let reference = common::supersampled_reference(&scene);
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let error = |name: &str| {
        let filter = name.parse::<FilterKind>().unwrap().build(&scene.texture).unwrap();
        common::rms_rows(&scan::warp(&filter, &scene.mapping, &target).unwrap(), &reference, 25..96)
    };
    let (mip, ewa, tri) = (error("ewa-mip"), error("ewa"), error("trilinear"));
    let aliased = error("point").min(error("bilinear"));
    eprintln!(
        "distant band RMS: ewa-mip {mip:.4}, ewa {ewa:.4}, trilinear {tri:.4}, point/bilinear {aliased:.4}"
    );
    assert!(mip < 0.9 * tri, "ewa-mip {mip:.4} is not clearly below trilinear {tri:.4}");
    assert!(mip < 0.6 * aliased, "ewa-mip {mip:.4} is not clearly below the aliasing filters' {aliased:.4}");
    assert!(ewa < 0.6 * aliased, "ewa {ewa:.4} is not clearly below the aliasing filters' {aliased:.4}");
}

// --- Signed kernels ---------------------------------------------------------------------------

/// The minified scenes of the signed-kernel tests: figure 5 at 256×192 and a strongly minified
/// perspective checkerboard (2-texel checks, 12 texels per pixel at the bottom, the horizon a
/// tenth of the way down), with their textures' value range.
fn minified_scenes() -> Vec<(&'static str, Texture, Homography, u32, u32)> {
    let fig = scene::figure5(256, 192).unwrap();
    let plane = scene::GroundPlane {
        width: 160,
        height: 120,
        horizon: 0.1,
        texels_per_pixel_at_bottom: 12.0,
        rotation_degrees: 17.0,
        look_at: [64.0, 64.0],
    };
    let board = scene::checkerboard(256, 2, Vec4::ZERO, Vec4::ONE).unwrap();
    vec![
        ("figure5", fig.texture.clone(), fig.mapping, fig.width, fig.height),
        (
            "checker",
            Texture::new(board, WrapMode::uniform(Wrap::Repeat)),
            plane.texture_from_screen().unwrap(),
            160,
            120,
        ),
    ]
}

/// Every kernel: its name, and the kernels of `texmap filters` with Lanczos 2 added.
fn every_kernel() -> Vec<Kernel> {
    let mut all = Kernel::ALL.to_vec();
    all.push(Kernel::Lanczos { a: 2.0 });
    all
}

/// The smallest and largest channel value of `texels`.
fn value_range(texels: &[Rgba]) -> (f32, f32) {
    texels.iter().fold((f32::MAX, f32::MIN), |(lo, hi), t| (lo.min(t.min_element()), hi.max(t.max_element())))
}

/// Both filters with `kernel` on every minified scene (figure 5, the extreme checkerboard):
/// every output is finite and within the filter's stated overshoot bound `K` of the texels'
/// range (`[lo − K w, hi + K w]`, `w = hi − lo`; the range includes the border colour and the
/// target's, 0), and every lookup reads at most the filter's stated bound. Tolerance `1e-4 ·
/// (1 + K)`: f32 weights within 4e-5 of the kernel and f32 segment sums, relative to a weight
/// sum kept at least `τ Σ|w|`.
///
/// Before the fix (support mapped onto the `+1` ellipse, division by any positive `Σw`),
/// figure 5 gave −125…126 for Catmull-Rom, −37…39 for Mitchell, −23…24 for Lanczos 2 and
/// −254…255 for Lanczos 3.
#[test]
fn every_kernel_stays_within_its_stated_bound_on_minified_scenes() {
    for (name, tex, mapping, w, h) in minified_scenes() {
        let (lo, hi) = value_range(tex.image().texels());
        let (lo, hi) =
            (lo.min(0.0).min(tex.wrap().border.min_element()), hi.max(tex.wrap().border.max_element()));
        let target = Target::new(w, h);
        for kernel in every_kernel() {
            let mip = EwaMip::new(&tex, &EwaMipOptions { kernel, ..Default::default() }).unwrap();
            let ewa = Ewa::new(&tex, &EwaOptions { kernel, ..Default::default() }).unwrap();
            let (mip_image, mip_probe) = scan::scan::<_, _, CountingProbe>(&mip, &mapping, &target).unwrap();
            let (ewa_image, ewa_probe) = scan::scan::<_, _, CountingProbe>(&ewa, &mapping, &target).unwrap();
            for (filter, image, probe, k, bound) in [
                ("ewa-mip", mip_image, mip_probe, mip.overshoot_bound(), u64::from(mip.texel_read_bound())),
                ("ewa", ewa_image, ewa_probe, ewa.overshoot_bound(), 1 << 16),
            ] {
                assert_eq!(k == 0.0, kernel.is_nonnegative(), "{kernel}: K = {k}");
                let (got_lo, got_hi) = value_range(image.texels());
                let margin = (k * f64::from(hi - lo)) as f32 + 1e-4 * (1.0 + k as f32);
                let overshoot = (lo - got_lo).max(got_hi - hi).max(0.0) / (hi - lo);
                eprintln!(
                    "{name} {filter} {kernel}: [{got_lo:.4}, {got_hi:.4}], overshoot {overshoot:.4} of the \
                     range (bound {k:.3}); reads mean {:.1}, max {} (bound {bound})",
                    probe.mean_texel_reads(),
                    probe.max_texel_reads
                );
                assert!(image.texels().iter().all(|t| t.is_finite()), "{name} {filter} {kernel}");
                assert!(
                    got_lo >= lo - margin && got_hi <= hi + margin,
                    "{name} {filter} {kernel}: [{got_lo}, {got_hi}] outside [{lo}, {hi}] ± {margin}"
                );
                assert!(
                    probe.max_texel_reads <= bound,
                    "{name} {filter} {kernel}: {}",
                    probe.max_texel_reads
                );
            }
        }
    }
}

/// Constant in, constant out, for every kernel (the signed ones included, fallback or not):
/// footprints from magnification to 10^4 texels a pixel, every wrap mode, within 1e-5 relative
/// (f32 sums, one division) — and the same for the fallback, a convex sum.
#[test]
fn every_kernel_keeps_a_constant_texture_constant() {
    let c = Vec4::new(0.2, 0.7, 0.35, 0.9);
    for wrap in Wrap::ALL {
        let tex = Texture::new(Image::new(23, 17, c).unwrap(), WrapMode::uniform(wrap).with_border(c));
        for kernel in every_kernel() {
            let ewa =
                Ewa::new(&tex, &EwaOptions { kernel, max_texels: Some(8192), ..Default::default() }).unwrap();
            let mip = EwaMip::new(&tex, &EwaMipOptions { kernel, ..Default::default() }).unwrap();
            for k in 0..400 {
                let t = f64::from(k);
                let scale = 10f64.powf(-1.5 + 5.5 * (t * 0.618).fract());
                let j = jacobian(t * 0.37, scale, scale / (1.0 + 30.0 * (t * 0.41).fract()), (t * 0.7).sin());
                let fp = footprint(40.0 * (t * 0.13).sin(), 30.0 * (t * 0.29).cos(), j);
                for (name, out) in
                    [("ewa", lookup(&ewa, &fp, &mut NoProbe)), ("ewa-mip", lookup(&mip, &fp, &mut NoProbe))]
                {
                    let err = ((out - c).abs() / c).max_element();
                    assert!(err <= 1e-5, "{name} {wrap} {kernel}: {out} vs {c} ({fp:?})");
                }
            }
        }
    }
}

/// Signed kernels still sharpen: across a vertical step edge (0 | 1) minified 1.5× with a
/// slight rotation, Catmull-Rom overshoots a little — above 0.5% of the step, below 25% and
/// far below its bound of 1.5 (the continuous radial Catmull-Rom's step response overshoots
/// by 0.14, more than the 1-D kernel's 0.04, since the radial kernel's ring weighs in by its
/// circumference; sampled at texels, 0.175 measured) — and its 10–90% rise is at least 20%
/// shorter than the Gaussian's (measured 0.61 against 1.59 pixels on `ewa`).
#[test]
fn catmull_rom_sharpens_a_mildly_minified_edge() {
    let image = Image::from_fn(256, 64, |i, _| if i < 128 { Vec4::ZERO } else { Vec4::ONE }).unwrap();
    let tex = Texture::new(image, WrapMode::uniform(Wrap::Clamp));
    // Screen x ↦ texture u at 1.5 texels a pixel, the edge at screen x ≈ 42.7.
    let (c, s) = (0.02f64.cos(), 0.02f64.sin());
    let mapping = Affine::from_rows([[1.5 * c, -1.5 * s, 64.0], [1.5 * s, 1.5 * c, 8.0]]).unwrap();
    let profile = |kernel: Kernel, mip: bool| -> Vec<f32> {
        let target = Target::new(85, 24);
        let image = if mip {
            let f = EwaMip::new(&tex, &EwaMipOptions { kernel, ..Default::default() }).unwrap();
            scan::scan::<_, _, NoProbe>(&f, &mapping, &target).unwrap().0
        } else {
            let f = Ewa::new(&tex, &EwaOptions { kernel, ..Default::default() }).unwrap();
            scan::scan::<_, _, NoProbe>(&f, &mapping, &target).unwrap().0
        };
        (0..85).map(|x| image.get(x, 12).x).collect()
    };
    // The 10–90% rise in pixels, by linear interpolation of the first crossings.
    let rise = |p: &[f32]| {
        let cross = |level: f32| {
            let i = p.iter().position(|&v| v >= level).unwrap();
            i as f32 - (p[i] - level) / (p[i] - p[i - 1])
        };
        cross(0.9) - cross(0.1)
    };
    for mip in [false, true] {
        let gaussian = profile(Kernel::default(), mip);
        let catmull = profile(Kernel::CatmullRom, mip);
        let overshoot = value_range(&catmull.iter().map(|&v| Vec4::splat(v)).collect::<Vec<_>>());
        let overshoot = (-overshoot.0).max(overshoot.1 - 1.0);
        let (rg, rc) = (rise(&gaussian), rise(&catmull));
        eprintln!(
            "edge ({}): rise gaussian {rg:.3} px, catmull-rom {rc:.3} px, overshoot {overshoot:.4}",
            if mip { "ewa-mip" } else { "ewa" }
        );
        assert!((0.005..0.25).contains(&overshoot), "catmull-rom overshoot {overshoot}");
        assert!(rc < 0.8 * rg, "catmull-rom rise {rc} is not clearly below the gaussian's {rg}");
    }
}

/// Quality of every kernel on figure 5's distant band against the supersampled reference
/// (printed for the record; asserted: the signed kernels are bounded, so no worse than
/// bilinear's aliasing there).
#[test]
fn kernels_on_figure5_against_the_reference() {
    let scene = scene::figure5(256, 192).unwrap();
    let reference = common::supersampled_reference(&scene);
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let aliased = {
        let filter = FilterKind::Bilinear.build(&scene.texture).unwrap();
        common::rms_rows(&scan::warp(&filter, &scene.mapping, &target).unwrap(), &reference, 25..96)
    };
    for kernel in every_kernel() {
        let mip = EwaMip::new(&scene.texture, &EwaMipOptions { kernel, ..Default::default() }).unwrap();
        let ewa = Ewa::new(&scene.texture, &EwaOptions { kernel, ..Default::default() }).unwrap();
        let rms = |image: Image| common::rms_rows(&image, &reference, 25..96);
        let m = rms(scan::scan::<_, _, NoProbe>(&mip, &scene.mapping, &target).unwrap().0);
        let e = rms(scan::scan::<_, _, NoProbe>(&ewa, &scene.mapping, &target).unwrap().0);
        let all = |image: Image| common::rms_rows(&image, &reference, 0..192);
        let ma = all(scan::scan::<_, _, NoProbe>(&mip, &scene.mapping, &target).unwrap().0);
        eprintln!("figure 5 {kernel}: distant-band RMS ewa-mip {m:.4}, ewa {e:.4} (bilinear {aliased:.4}); whole image ewa-mip {ma:.4}");
        assert!(m < aliased && e < aliased, "{kernel}: {m} / {e} vs bilinear {aliased}");
    }
}
