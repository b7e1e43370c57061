//! The survey's direct convolution filters, `catmull`, `blinn-newell`, `feibush` and `gangnet`:
//! constants for every wrap mode and random homographies, each method against a plain f64
//! evaluation of its own definition, the magnification fallbacks, agreement on a smooth
//! texture and the order of their kernel widths on noise, cost growing with the footprint's
//! area, the texel budget on the survey's figure 5, and total lookups on wild footprints.

mod common;

use common::{homography_strategy, noise_image, DOMAIN};
use glam::{DVec2, DVec4, Vec4};
use proptest::prelude::*;
use texmap::filter::{
    AnyFilter, Bilinear, BlinnNewell, BlinnNewellOptions, Catmull, CatmullOptions, Feibush, FeibushOptions,
    Filter, FilterKind, FilterOptions, FilterVisitor, Gangnet, GangnetOptions, Pixel,
};
use texmap::kernel::Kernel;
use texmap::mapping::{Affine, BilinearMapping, BilinearPatch, Homography, Mapping};
use texmap::prefilter::no_progress;
use texmap::scan::{self, Target};
use texmap::{CountingProbe, Footprint, Image, NoProbe, Texture, Wrap, WrapMode};

const METHODS: [FilterKind; 4] =
    [FilterKind::Catmull, FilterKind::BlinnNewell, FilterKind::Feibush, FilterKind::Gangnet];

/// Options with `max_texels` set for all four methods.
fn options(max_texels: Option<u32>) -> FilterOptions {
    FilterOptions {
        catmull: CatmullOptions { max_texels, ..Default::default() },
        blinn_newell: BlinnNewellOptions { max_texels },
        feibush: FeibushOptions { max_texels, ..Default::default() },
        gangnet: GangnetOptions { max_texels },
        ..Default::default()
    }
}

fn build(kind: FilterKind, tex: &Texture, max_texels: Option<u32>) -> AnyFilter<'_> {
    kind.build_with(tex, &options(max_texels), no_progress()).unwrap()
}

/// One lookup per listed pixel through any filter: the value (None without a footprint) and
/// the texel reads it cost.
struct Lookups<'a, M> {
    mapping: &'a M,
    pixels: &'a [(u32, u32)],
}

impl<M: Mapping> FilterVisitor for Lookups<'_, M> {
    type Output = Vec<Option<(Vec4, u64)>>;
    fn visit<F: Filter>(self, f: &F) -> Self::Output {
        self.pixels.iter().map(|&(x, y)| sample(f, self.mapping, x, y)).collect()
    }
}

fn sample<F: Filter, M: Mapping>(f: &F, mapping: &M, x: u32, y: u32) -> Option<(Vec4, u64)> {
    let fp = mapping.footprint(f64::from(x) + 0.5, f64::from(y) + 0.5)?;
    let mut probe = CountingProbe::new();
    let value = f.sample(&fp, &Pixel { x, y, mapping }, &mut probe);
    Some((value, probe.pending_texel_reads()))
}

fn lookups<M: Mapping>(f: &AnyFilter<'_>, mapping: &M, pixels: &[(u32, u32)]) -> Vec<Option<(Vec4, u64)>> {
    f.visit(Lookups { mapping, pixels })
}

/// The wrap-extended texel `(i, j)`, written plainly from [`Wrap::resolve`].
fn texel(tex: &Texture, i: i64, j: i64) -> DVec4 {
    let wrap = tex.wrap();
    match (wrap.s.resolve(i as i32, tex.width()), wrap.t.resolve(j as i32, tex.height())) {
        (Some(a), Some(b)) => tex.image().get(a, b).as_dvec4(),
        _ => wrap.border.as_dvec4(),
    }
}

/// `Σ w(t)·texel / Σ w(t)` over the texel centres `t` of `[lo, hi]`, in f64.
fn weighted_mean(tex: &Texture, lo: DVec2, hi: DVec2, weight: impl Fn(DVec2) -> f64) -> DVec4 {
    let (mut sum, mut total) = (DVec4::ZERO, 0.0);
    for j in lo.y.floor() as i64 - 1..=hi.y.ceil() as i64 {
        for i in lo.x.floor() as i64 - 1..=hi.x.ceil() as i64 {
            let w = weight(DVec2::new(i as f64 + 0.5, j as f64 + 0.5));
            sum += texel(tex, i, j) * w;
            total += w;
        }
    }
    sum / total
}

fn max_diff(a: Vec4, b: DVec4) -> f64 {
    (a.as_dvec4() - b).abs().max_element()
}

fn tent(x: f64) -> f64 {
    (1.0 - x.abs()).max(0.0)
}

// --- Constants -------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// A constant texture (border the same colour) filters to itself for every method and
    /// wrap mode under random homographies (0.25..4 texels per pixel, perspective). The
    /// tolerance, 2e-5, is f32 rounding of weighted sums of up to a few hundred texels (f64
    /// across rows) and of the pyramid's box averages.
    #[test]
    fn constant_in_constant_out(h in homography_strategy(), seed in 0u64..1000) {
        let colour = Vec4::new(0.21, 0.5, 0.73, 0.9);
        for wrap in Wrap::ALL {
            let tex = Texture::new(
                Image::new(37, 23, colour).unwrap(),
                WrapMode::uniform(wrap).with_border(colour),
            );
            let pixels: Vec<(u32, u32)> = (0..12u64)
                .map(|k| {
                    let r = (seed * 7919 + k * 104_729) % 65_536;
                    ((r % 256) as u32 * DOMAIN as u32 / 256, (r / 256) as u32 * DOMAIN as u32 / 256)
                })
                .collect();
            for kind in METHODS {
                let f = build(kind, &tex, Some(4096));
                for (value, _) in lookups(&f, &h, &pixels).into_iter().flatten() {
                    prop_assert!(
                        (value - colour).abs().max_element() < 2e-5,
                        "{kind} {wrap}: {value} vs {colour}"
                    );
                }
            }
            let options = CatmullOptions { coverage: true, max_texels: Some(4096) };
            let coverage = Catmull::with_progress(&tex, &options, no_progress()).unwrap();
            for &(x, y) in &pixels {
                let (value, _) = sample(&coverage, &h, x, y).unwrap();
                prop_assert!((value - colour).abs().max_element() < 2e-5, "coverage {wrap}: {value}");
            }
        }
    }
}

/// `u = su·x + ou`, `v = sv·y + ov`.
fn scale_map(su: f64, ou: f64, sv: f64, ov: f64) -> Affine {
    Affine::from_rows([[su, 0.0, ou], [0.0, sv, ov]]).unwrap()
}

/// One lookup of pixel (0, 0) through a mapping: value and texel reads.
type Lookup<'a> = dyn Fn(&Affine) -> (Vec4, u64) + 'a;

/// Long rows keep their precision: a constant texture seen through slivers 20 000 to 30 000
/// texels long and one or two wide, within the default budget (so on level 0, read as such),
/// filters to the constant within 2e-6 relative. Row sums are f32 over pieces of at most 64
/// texels and f64 beyond: a piece's plain sum of a constant errs by at most
/// `(64 + 1)/2·2^-24 ≈ 1.9e-6` (measured here: at most 6.6e-7, and 0 for the weighted sums);
/// summed in f32 along the whole row they erred by about 1e-4 here (0.1 added 65 535 times in
/// f32 errs by 6.2e-4).
#[test]
fn long_thin_footprints_filter_a_constant_to_itself() {
    let colour = Vec4::new(0.1, 0.21, 0.73, 0.9);
    let tex = Texture::new(Image::new(64, 64, colour).unwrap(), WrapMode::uniform(Wrap::Repeat));
    let relative = |v: Vec4| ((v / colour) - Vec4::ONE).abs().max_element();
    let catmull = Catmull::with_progress(&tex, &CatmullOptions::default(), no_progress()).unwrap();
    let coverage = CatmullOptions { coverage: true, ..Default::default() };
    let coverage = Catmull::with_progress(&tex, &coverage, no_progress()).unwrap();
    let blinn = BlinnNewell::with_progress(&tex, &BlinnNewellOptions::default(), no_progress()).unwrap();
    let feibush = Feibush::with_progress(&tex, &FeibushOptions::default(), no_progress()).unwrap();
    // Catmull's pixel quad is J·[−½, ½]², the others' parallelograms J·[−1, 1]²; each bounding
    // box is under 65 536 texels.
    let cases: [(&str, &Lookup, f64); 4] = [
        ("catmull", &|m| sample(&catmull, m, 0, 0).unwrap(), 30_000.0),
        ("coverage", &|m| sample(&coverage, m, 0, 0).unwrap(), 20_000.0),
        ("blinn-newell", &|m| sample(&blinn, m, 0, 0).unwrap(), 10_000.0),
        ("feibush", &|m| sample(&feibush, m, 0, 0).unwrap(), 10_000.0),
    ];
    for (name, lookup, su) in cases {
        let (value, reads) = lookup(&scale_map(su, 0.37, 1.0, 0.37));
        assert!(reads >= 20_000, "{name}: {reads} reads, not on level 0");
        assert!(relative(value) < 2e-6, "{name}: {value} vs {colour}");
    }
    // Without a budget, a 3·10^7-texel row: in f32 its sum stopped growing past 2^24 texels.
    let unbounded = CatmullOptions { max_texels: None, ..Default::default() };
    let unbounded = Catmull::with_progress(&tex, &unbounded, no_progress()).unwrap();
    let (value, reads) = sample(&unbounded, &scale_map(3.0e7, 0.37, 1.0, 0.37), 0, 0).unwrap();
    assert!(reads >= 29_000_000 && relative(value) < 2e-6, "{value} after {reads} reads");
}

/// Blinn–Newell's tent offsets along a run of 6.8·10^7 texels (no budget): each step, 1/(3.4·10^7)
/// pixels, is below half an f32 ulp at ±1, so offsets added in f32 along the whole run stayed at
/// −1, every weight was 0 and the lookup fell back to bilinear (here texel 0, value 0). With each
/// piece's offset recomputed in f64, the tent over columns alternating 0, 1 averages 0.5: the
/// weights within a 64-texel piece differ by at most 64 steps (2e-6), so 1e-4 is ample.
#[test]
fn blinn_newell_weights_survive_runs_of_tens_of_millions_of_texels() {
    let image = Image::from_fn(2, 2, |i, _| Vec4::splat(i as f32)).unwrap();
    let tex = Texture::new(image, WrapMode::uniform(Wrap::Repeat));
    let options = BlinnNewellOptions { max_texels: None };
    let blinn = BlinnNewell::with_progress(&tex, &options, no_progress()).unwrap();
    let su = 3.4e7;
    // The centre (½, ½): texel 0's centre.
    let (value, reads) = sample(&blinn, &scale_map(su, 0.5 - 0.5 * su, 1.0, 0.0), 0, 0).unwrap();
    assert!(reads > 100_000_000, "{reads}");
    assert!((value - Vec4::splat(0.5)).abs().max_element() < 1e-4, "{value}");
}

// --- Each method against its definition ------------------------------------------------------

#[test]
fn catmull_on_an_exact_4_to_1_scale_is_the_block_average() {
    let tex = Texture::new(noise_image(64, 48, 3), WrapMode::uniform(Wrap::Clamp));
    let map = Affine::from_rows([[4.0, 0.0, 0.0], [0.0, 4.0, 0.0]]).unwrap();
    for coverage in [false, true] {
        let f =
            Catmull::with_progress(&tex, &CatmullOptions { coverage, ..Default::default() }, no_progress())
                .unwrap();
        for (x, y) in [(0, 0), (3, 5), (15, 11), (7, 0)] {
            let (got, reads) = sample(&f, &map, x, y).unwrap();
            let mut want = DVec4::ZERO;
            for j in 4 * y..4 * y + 4 {
                for i in 4 * x..4 * x + 4 {
                    want += tex.image().get(i, j).as_dvec4();
                }
            }
            want /= 16.0;
            // f32 sum of 16 texels in [0, 1): well below 1e-6.
            assert!(max_diff(got, want) < 1e-6, "coverage {coverage} ({x}, {y}): {got} vs {want}");
            // Exactly the 16 texels of the block (coverage: the same, edges exact).
            assert_eq!(reads, 16, "coverage {coverage}");
        }
    }
}

#[test]
fn catmull_coverage_is_the_exact_box_integral_over_the_pre_image() {
    // Axis-aligned scales make the pre-image a rectangle whose integral is plain to write: every
    // texel it touches times the area of their overlap. Minified (2.5 × 1.7) and magnified (¼).
    let tex = Texture::new(noise_image(64, 64, 15), WrapMode::uniform(Wrap::Mirror));
    let options = CatmullOptions { coverage: true, ..Default::default() };
    let f = Catmull::with_progress(&tex, &options, no_progress()).unwrap();
    for (su, sv, tu, tv) in [(2.5, 1.7, 0.3, 5.55), (0.25, 0.25, 3.1, 7.3), (-1.3, 3.1, 60.0, -2.0)] {
        let map = Affine::from_rows([[su, 0.0, tu], [0.0, sv, tv]]).unwrap();
        for (x, y) in [(0, 0), (5, 3), (11, 17), (20, 9)] {
            let (got, _) = sample(&f, &map, x, y).unwrap();
            let a = map.apply(DVec2::new(f64::from(x), f64::from(y)));
            let b = map.apply(DVec2::new(f64::from(x + 1), f64::from(y + 1)));
            let (lo, hi) = (a.min(b), a.max(b));
            let mut sum = DVec4::ZERO;
            for j in lo.y.floor() as i64..hi.y.ceil() as i64 {
                for i in lo.x.floor() as i64..hi.x.ceil() as i64 {
                    let ox = hi.x.min(i as f64 + 1.0) - lo.x.max(i as f64);
                    let oy = hi.y.min(j as f64 + 1.0) - lo.y.max(j as f64);
                    sum += texel(&tex, i, j) * (ox * oy);
                }
            }
            let want = sum / ((hi.x - lo.x) * (hi.y - lo.y));
            // f32 weights (areas) and sums of at most ~12 texels.
            assert!(max_diff(got, want) < 1e-6, "{su}×{sv} ({x}, {y}): {got} vs {want}");
        }
    }
}

#[test]
fn catmull_averages_the_centres_inside_the_exact_quad() {
    // Under a homography the pre-image quad has straight edges: the reference tests every
    // centre of its bounding box against the four mapped corners (even-odd, half-open as the
    // scan) and averages those inside.
    let tex = Texture::new(noise_image(128, 128, 4), WrapMode::uniform(Wrap::Repeat));
    let h = Homography::from_rows([[2.7, 0.8, 3.0], [-0.6, 2.2, 9.0], [1.5e-3, 8e-4, 1.0]]).unwrap();
    let f = Catmull::with_progress(&tex, &CatmullOptions::default(), no_progress()).unwrap();
    for (x, y) in [(4, 7), (20, 3), (33, 31), (10, 40)] {
        let (got, _) = sample(&f, &h, x, y).unwrap();
        let q = [(0, 0), (1, 0), (1, 1), (0, 1)]
            .map(|(dx, dy)| h.texture_point(f64::from(x + dx), f64::from(y + dy)).unwrap());
        let inside = |t: DVec2| {
            let mut crossings = 0;
            for k in 0..4 {
                let (a, b) = (q[k], q[(k + 1) % 4]);
                let (a, b) = if a.y <= b.y { (a, b) } else { (b, a) };
                if a.y <= t.y && t.y < b.y && a.x + (t.y - a.y) * (b.x - a.x) / (b.y - a.y) <= t.x {
                    crossings += 1;
                }
            }
            crossings % 2 == 1
        };
        let lo = q.iter().fold(q[0], |m, p| m.min(*p));
        let hi = q.iter().fold(q[0], |m, p| m.max(*p));
        let want = weighted_mean(&tex, lo, hi, |t| if inside(t) { 1.0 } else { 0.0 });
        assert!(max_diff(got, want) < 1e-6, "({x}, {y}): {got} vs {want}");
    }
}

#[test]
fn blinn_newell_is_the_tent_on_the_tangent_parallelogram() {
    let tex = Texture::new(noise_image(40, 40, 5), WrapMode::uniform(Wrap::Repeat));
    // Mild, sheared and rotated minification; both singular values above 1 (no floor).
    let j = [[1.6, 0.5], [-0.3, 1.3]];
    let map = Affine::from_rows([[j[0][0], j[0][1], 5.3], [j[1][0], j[1][1], 7.1]]).unwrap();
    let f = BlinnNewell::with_progress(&tex, &BlinnNewellOptions::default(), no_progress()).unwrap();
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let inv = [[j[1][1] / det, -j[0][1] / det], [-j[1][0] / det, j[0][0] / det]];
    for (x, y) in [(0, 0), (3, 9), (17, 2), (30, 30)] {
        let (got, _) = sample(&f, &map, x, y).unwrap();
        let c = map.apply(DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5));
        let want = weighted_mean(&tex, c - 3.0, c + 3.0, |t| {
            let d = t - c;
            let s = DVec2::new(inv[0][0] * d.x + inv[0][1] * d.y, inv[1][0] * d.x + inv[1][1] * d.y);
            tent(s.x) * tent(s.y)
        });
        // f32 weights and sums of ~9 texels.
        assert!(max_diff(got, want) < 1e-5, "({x}, {y}): {got} vs {want}");
    }
}

/// Feibush's weighted mean: every texel centre taken back to screen by `screen_of`, weighted
/// by the kernel's formula at its distance from the pixel centre.
fn feibush_reference(
    tex: &Texture,
    kernel: Kernel,
    lo: DVec2,
    hi: DVec2,
    p: DVec2,
    screen_of: impl Fn(DVec2) -> DVec2,
) -> DVec4 {
    weighted_mean(tex, lo, hi, |t| kernel.eval((screen_of(t) - p).length()))
}

#[test]
fn feibush_weighs_texels_by_their_exact_screen_position() {
    let tex = Texture::new(noise_image(96, 96, 6), WrapMode::uniform(Wrap::Mirror));
    let kernels = [Kernel::default(), Kernel::Box, Kernel::Triangle, Kernel::MITCHELL];
    // The table (2048 intervals in r²) is within 2e-5 of the formula for these kernels but
    // the cone, whose kink at 0 costs up to 0.0055 of one texel's weight: 1e-4 and 3e-3.
    let tolerance = |k: Kernel| if k == Kernel::Triangle { 3e-3 } else { 1e-4 };
    for kernel in kernels {
        // Texel scales `k` of at least 1/R, so the kernel spans over a texel each way in
        // texture space (no reconstruction floor: that is the magnification test's).
        let k = (1.0 / kernel.radius()).max(1.0);
        // Affine: the inverse is the inverse matrix.
        let a = Affine::from_rows([[1.7 * k, -0.4 * k, 11.0], [0.6 * k, 1.5 * k, 4.0]]).unwrap();
        let a_inv = a.inverse().unwrap();
        // Perspective: the inverse homography.
        let h = Homography::from_rows([[2.1 * k, 0.3 * k, 5.0], [-0.4 * k, 1.8 * k, 2.0], [2e-3, 1e-3, 1.0]])
            .unwrap();
        let h_inv = h.inverse().unwrap();
        let f = Feibush::with_progress(&tex, &FeibushOptions { kernel, ..Default::default() }, no_progress())
            .unwrap();
        for (x, y) in [(2, 3), (20, 11), (31, 40)] {
            let p = DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
            let r = kernel.radius();
            let (got, _) = sample(&f, &a, x, y).unwrap();
            let (lo, hi) = (a.apply(p) - 3.0 * r * 2.0, a.apply(p) + 3.0 * r * 2.0);
            let want = feibush_reference(&tex, kernel, lo, hi, p, |t| a_inv.apply(t));
            assert!(max_diff(got, want) < tolerance(kernel), "affine {kernel} ({x}, {y}): {got} vs {want}");

            let (got, _) = sample(&f, &h, x, y).unwrap();
            let c = h.texture_point(p.x, p.y).unwrap();
            let want = feibush_reference(&tex, kernel, c - 8.0 * r, c + 8.0 * r, p, |t| {
                let s = h_inv.apply_homogeneous(t);
                DVec2::new(s.x / s.z, s.y / s.z)
            });
            assert!(
                max_diff(got, want) < tolerance(kernel),
                "homography {kernel} ({x}, {y}): {got} vs {want}"
            );
        }
    }
}

#[test]
fn feibush_refines_texels_of_a_bilinear_patch_onto_the_exact_inverse() {
    // A bilinear patch is not projective: texture → screen is the patch's forward map. A strongly
    // non-parallel patch makes the projective fit over the 2-pixel square miss by more than the
    // 1e-4 pixel tolerance, so the quasi-Newton refinement runs.
    let tex = Texture::new(noise_image(64, 64, 7), WrapMode::uniform(Wrap::Repeat));
    let corners =
        [DVec2::new(0.0, 0.0), DVec2::new(40.0, 4.0), DVec2::new(30.0, 24.0), DVec2::new(-6.0, 36.0)];
    let patch = BilinearPatch::new(corners).unwrap();
    let (tmin, tmax) = (DVec2::new(0.0, 0.0), DVec2::new(64.0, 64.0));
    let map = BilinearMapping::new(patch, tmin, tmax).unwrap();
    let f = Feibush::with_progress(&tex, &FeibushOptions::default(), no_progress()).unwrap();
    for (x, y) in [(10, 10), (20, 14), (8, 25)] {
        let p = DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
        let (got, _) = sample(&f, &map, x, y).unwrap();
        let c = map.texture_point(p.x, p.y).unwrap();
        let want = feibush_reference(&tex, Kernel::default(), c - 8.0, c + 8.0, p, |t| {
            patch.forward((t - tmin) / (tmax - tmin))
        });
        // Measured: 3e-7 (f32 sums; the straight edges of the scanned quad cut off slivers of
        // the curved pre-image too thin to hold a centre here). Without the refinement the
        // projective fit alone errs by 9e-4, so 1e-5 tells the two apart.
        assert!(max_diff(got, want) < 1e-5, "({x}, {y}): {got} vs {want}");
    }
}

#[test]
fn gangnet_is_the_sinc_weighted_grid_of_bilinear_samples() {
    let tex = Texture::new(noise_image(48, 48, 8), WrapMode::uniform(Wrap::Repeat));
    let h = Homography::from_rows([[2.2, 0.4, 1.0], [-0.5, 1.9, 3.0], [1e-3, 2e-3, 1.0]]).unwrap();
    let f = Gangnet::with_progress(&tex, &GangnetOptions::default(), no_progress()).unwrap();
    let bilinear = Bilinear::new(&tex);
    for (x, y) in [(3, 4), (12, 9), (20, 20)] {
        let (got, reads) = sample(&f, &h, x, y).unwrap();
        let fp = h.footprint(f64::from(x) + 0.5, f64::from(y) + 0.5).unwrap();
        let (cx, cy) =
            (DVec2::new(fp.du_dx.into(), fp.dv_dx.into()), DVec2::new(fp.du_dy.into(), fp.dv_dy.into()));
        let n = (2.0 * (cx + cy).length().max((cx - cy).length())).ceil().max(1.0) as u32;
        let (mut sum, mut total, mut samples) = (DVec4::ZERO, 0.0, 0);
        for b in 0..n {
            for a in 0..n {
                let s = DVec2::new(
                    -1.0 + (f64::from(a) + 0.5) * 2.0 / f64::from(n),
                    -1.0 + (f64::from(b) + 0.5) * 2.0 / f64::from(n),
                );
                let r = s.length();
                if r >= 1.0 {
                    continue;
                }
                let w = (std::f64::consts::PI * r).sin() / (std::f64::consts::PI * r).max(1e-300);
                let w = if r == 0.0 { 1.0 } else { w };
                let t = h.texture_point(f64::from(x) + 0.5 + s.x, f64::from(y) + 0.5 + s.y).unwrap();
                sum += bilinear.at(t.x as f32, t.y as f32, &mut NoProbe).as_dvec4() * w;
                total += w;
                samples += 1;
            }
        }
        let want = sum / total;
        // The sinc table (1024 intervals in r²) is within 1e-7; f32 bilinear and sums.
        assert!(max_diff(got, want) < 1e-5, "({x}, {y}): {got} vs {want}");
        assert_eq!(reads, 4 * samples, "4 reads per sample inside the disc");
    }
}

// --- Magnification -------------------------------------------------------------------------

#[test]
fn magnified_lookups_reconstruct_bilinearly() {
    // 4× magnification: Catmull's quads mostly contain no centre (then: bilinear), Blinn–Newell's
    // floored tent is one texel wide on the texel grid (exactly bilinear), Gangnet's grid is a
    // single sample at the centre (bilinear); Feibush's floored Gaussian is a σ = ½ texel
    // reconstruction: constant-preserving, between the neighbours.
    let tex = Texture::new(noise_image(16, 16, 9), WrapMode::uniform(Wrap::Clamp));
    let map = Affine::from_rows([[0.25, 0.0, 0.3], [0.0, 0.25, 0.7]]).unwrap();
    let bilinear = Bilinear::new(&tex);
    let catmull = Catmull::with_progress(&tex, &CatmullOptions::default(), no_progress()).unwrap();
    let blinn = BlinnNewell::with_progress(&tex, &BlinnNewellOptions::default(), no_progress()).unwrap();
    let gangnet = Gangnet::with_progress(&tex, &GangnetOptions::default(), no_progress()).unwrap();
    let feibush = Feibush::with_progress(&tex, &FeibushOptions::default(), no_progress()).unwrap();
    let mut catmull_fallbacks = 0;
    for y in 0..40 {
        for x in 0..40 {
            let c = map.apply(DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5));
            let want = bilinear.at(c.x as f32, c.y as f32, &mut NoProbe).as_dvec4();
            // f32 tent weights against bilinear lerps: 1e-6.
            let (b, _) = sample(&blinn, &map, x, y).unwrap();
            assert!(max_diff(b, want) < 1e-6, "blinn-newell ({x}, {y}): {b} vs {want}");
            let (g, reads) = sample(&gangnet, &map, x, y).unwrap();
            assert!(max_diff(g, want) < 1e-6 && reads == 4, "gangnet ({x}, {y}): {g} vs {want}");
            let (k, reads) = sample(&catmull, &map, x, y).unwrap();
            if reads == 4 {
                // Bilinear (4 reads) unless a centre fell inside (then that texel alone: 1 read).
                catmull_fallbacks += 1;
                assert!(max_diff(k, want) < 1e-6, "catmull ({x}, {y}): {k} vs {want}");
            } else {
                assert_eq!(reads, 1);
            }
            // Feibush: within the range of the 3×3 texels around the centre.
            let (fb, _) = sample(&feibush, &map, x, y).unwrap();
            let (i, j) = (c.x.floor() as i64, c.y.floor() as i64);
            let (mut lo, mut hi) = (DVec4::splat(f64::INFINITY), DVec4::splat(f64::NEG_INFINITY));
            for dj in -1..=1 {
                for di in -1..=1 {
                    let t = texel(&tex, i + di, j + dj);
                    (lo, hi) = (lo.min(t), hi.max(t));
                }
            }
            let fb = fb.as_dvec4();
            assert!(fb.cmpge(lo - 1e-6).all() && fb.cmple(hi + 1e-6).all(), "feibush ({x}, {y})");
        }
    }
    // 1600 quads of 1/16 texel: about 15/16 contain no centre.
    assert!(catmull_fallbacks > 1300, "{catmull_fallbacks}");
}

#[test]
fn feibush_and_blinn_newell_return_the_texel_at_a_one_to_one_map() {
    let tex = Texture::new(noise_image(20, 20, 10), WrapMode::uniform(Wrap::Repeat));
    let map = Affine::IDENTITY;
    let feibush = Feibush::with_progress(&tex, &FeibushOptions::default(), no_progress()).unwrap();
    let blinn = BlinnNewell::with_progress(&tex, &BlinnNewellOptions::default(), no_progress()).unwrap();
    for (x, y) in [(0, 0), (5, 7), (19, 19)] {
        let want = tex.image().get(x, y);
        // Neighbours sit on the kernels' rims (distance 1 pixel), where both weigh exactly 0.
        assert_eq!(sample(&feibush, &map, x, y).unwrap().0, want);
        assert_eq!(sample(&blinn, &map, x, y).unwrap().0, want);
    }
}

// --- Agreement and kernel width ------------------------------------------------------------

/// A smooth texture: `0.5 + A·sin(2πu/L + φ)·cos(2πv/L)` per channel, `A = 0.25`, `L = 64`.
fn smooth_image(size: u32) -> Image {
    let l = 64.0;
    Image::from_fn(size, size, |i, j| {
        let (u, v) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
        let w = std::f64::consts::TAU / l;
        let c = |phase: f64| (0.5 + 0.25 * (w * u + phase).sin() * (w * v).cos()) as f32;
        Vec4::new(c(0.0), c(1.0), c(2.0), 1.0)
    })
    .unwrap()
}

#[test]
fn direct_methods_agree_on_a_smooth_texture_under_mild_perspective() {
    // About 2:1 (1.6..2.6 texels per pixel) with perspective. A normalized filter with
    // centroid μ and second moment m = E|t − μ|² (texel²) gives f(μ) within ½·max|f''|·m on a
    // smooth f, so two of them differ by at most ½·max|f''|·(m1 + m2) + |∇f|·|μ1 − μ2|. Here
    // |f''| ≤ 2A(2π/L)² = 0.0048 per texel² and |∇f| ≤ √2·A·2π/L = 0.035 per texel. At 2.6
    // texels per pixel: the 2-pixel tent has m = 2·(1/6)·2.6² = 2.3, the Gaussian (α = 2,
    // radius 1; E r² = 0.34 px²) 2.3, the sinc lobe (0.30 px²) plus its bilinear 2.4, Catmull's
    // pixel box 1.1, trilinear between levels 1 and 2 (box ⊛ tent of the level) about 4.5;
    // perspective moves centroids by well under 0.1 texel. Bound: ½·0.0048·(4.5 + 2.5) +
    // 0.035·0.1 = 0.02 (measured: 0.012).
    let tex = Texture::new(smooth_image(512), WrapMode::uniform(Wrap::Repeat));
    let h = Homography::from_rows([[1.6, 0.3, 20.0], [-0.2, 1.7, 30.0], [0.0, -1.5e-3, 1.0]]).unwrap();
    let pixels: Vec<(u32, u32)> =
        (0..12).flat_map(|y| (0..12).map(move |x| (x * 16 + 3, y * 16 + 5))).collect();
    let mut results: Vec<(String, Vec<Vec4>)> = METHODS
        .iter()
        .map(|&kind| {
            let f = build(kind, &tex, Some(65_536));
            (kind.to_string(), lookups(&f, &h, &pixels).into_iter().map(|r| r.unwrap().0).collect())
        })
        .collect();
    let tri = FilterKind::Trilinear.build(&tex).unwrap();
    results
        .push(("trilinear".into(), lookups(&tri, &h, &pixels).into_iter().map(|r| r.unwrap().0).collect()));
    let mut worst = 0f32;
    for (a, va) in &results {
        for (b, vb) in &results {
            for (p, q) in va.iter().zip(vb) {
                let d = (*p - *q).abs().max_element();
                worst = worst.max(d);
                assert!(d < 0.02, "{a} vs {b}: {p} vs {q}");
            }
        }
    }
    // The texture is not constant: the agreement is not trivial.
    let spread = results[0].1.iter().map(|v| v.x).fold(0f32, f32::max)
        - results[0].1.iter().map(|v| v.x).fold(1f32, f32::min);
    assert!(spread > 0.3 && worst > 0.0, "spread {spread}, worst {worst}");
}

#[test]
fn on_noise_the_output_variance_follows_the_kernel_width() {
    // White noise (i.i.d. texels, variance σ²) through normalized weights w_i has variance
    // σ²·Σw_i². Under a uniform 4:1 scale (16 texels per pixel) the continuous prediction of
    // Σw² is 1/16 for Catmull's one-pixel box, (2/3)²/16 for Blinn–Newell's 2-pixel tent,
    // π(1−e⁻⁴)/4 / (π(1−e⁻²)/2)² / 16 = 0.418/16 for Feibush's Gaussian (α = 2, radius 1), and
    // 2π∫sinc²(r)r dr / (2π∫sinc(r)r dr)² = 0.479/16 for Gangnet's sinc lobe before its
    // bilinear reconstruction (which only lowers it). So Catmull's output varies the most,
    // by more than 2× each other's; the others match their prediction within 15% (discrete
    // sums at 4 texels per pixel; 4096 pixels give a few % of sampling error).
    let tex = Texture::new(noise_image(1024, 1024, 11), WrapMode::uniform(Wrap::Repeat));
    let map = Affine::from_rows([[4.0, 0.0, 0.0], [0.0, 4.0, 0.0]]).unwrap();
    let pixels: Vec<(u32, u32)> = (0..64).flat_map(|y| (0..64).map(move |x| (x * 4, y * 4))).collect();
    let sigma2 = 1.0 / 12.0; // uniform [0, 1)
    let variance = |kind: FilterKind| {
        let f = build(kind, &tex, None);
        let v: Vec<f64> = lookups(&f, &map, &pixels).into_iter().map(|r| f64::from(r.unwrap().0.x)).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64 / sigma2 * 16.0
    };
    let catmull = variance(FilterKind::Catmull);
    assert!((catmull - 1.0).abs() < 0.1, "catmull: 16·Σw² = {catmull}");
    let blinn = variance(FilterKind::BlinnNewell);
    assert!((blinn / (4.0 / 9.0) - 1.0).abs() < 0.15, "blinn-newell: {blinn}");
    let feibush = variance(FilterKind::Feibush);
    assert!((feibush / 0.418 - 1.0).abs() < 0.15, "feibush: {feibush}");
    let gangnet = variance(FilterKind::Gangnet);
    assert!(gangnet < 0.479 * 1.1 && gangnet > 0.3, "gangnet: {gangnet}");
    for (name, v) in [("blinn-newell", blinn), ("feibush", feibush), ("gangnet", gangnet)] {
        assert!(catmull > 2.0 * v, "catmull {catmull} vs {name} {v}");
    }
}

// --- Cost ----------------------------------------------------------------------------------

#[test]
fn texel_reads_grow_with_the_footprint_area() {
    // Uniform scales k: Catmull reads the k² centres of its pixel, Blinn–Newell and Feibush the
    // 4k² of their 2-pixel parallelogram/square, Gangnet 4 per grid sample in the disc
    // (those of the ⌈2√2k⌉² grid with r < 1). Mean over many pixel phases, within 10%.
    let tex = Texture::new(noise_image(512, 512, 12), WrapMode::uniform(Wrap::Repeat));
    let pixels: Vec<(u32, u32)> =
        (0..10).flat_map(|y| (0..10).map(move |x| (x * 3 + 1, y * 5 + 2))).collect();
    for kind in METHODS {
        let f = build(kind, &tex, None);
        let mut previous = 0.0;
        for k in [2.0, 4.0, 8.0, 16.0] {
            let map = Affine::from_rows([[k, 0.0, 0.37], [0.0, k, 0.61]]).unwrap();
            let reads: Vec<u64> = lookups(&f, &map, &pixels).into_iter().map(|r| r.unwrap().1).collect();
            let mean = reads.iter().sum::<u64>() as f64 / reads.len() as f64;
            let predicted = match kind {
                FilterKind::Catmull => k * k,
                FilterKind::Gangnet => 4.0 * disc_samples((2.0 * std::f64::consts::SQRT_2 * k).ceil() as u32),
                _ => 4.0 * k * k,
            };
            assert!(
                (mean / predicted - 1.0).abs() < 0.1,
                "{kind} at {k}: {mean} reads, predicted {predicted}"
            );
            assert!(mean > 3.0 * previous, "{kind} at {k}: {mean} after {previous}");
            previous = mean;
        }
    }
}

#[test]
fn over_budget_lookups_are_the_same_method_on_a_pyramid_level() {
    // A budgeted lookup that does not fit at level 0 runs the method on the finest level l
    // where it does: exactly the method on that level's texels as a texture of its own, seen
    // through the mapping scaled by the level's size ratio (here 2^-l). Rotated 6:1.
    let wrap = WrapMode::uniform(Wrap::Clamp);
    let tex = Texture::new(noise_image(256, 256, 16), wrap);
    let pyramid = texmap::prefilter::Pyramid::build(&tex, &Default::default(), no_progress()).unwrap();
    let (sin, cos) = 0.3f64.sin_cos();
    let affine = |k: f64| {
        Affine::from_rows([
            [6.0 * k * cos, -6.0 * k * sin, 100.0 * k],
            [6.0 * k * sin, 6.0 * k * cos, 40.0 * k],
        ])
        .unwrap()
    };
    let pixels = [(3, 4), (10, 7), (17, 12)];
    let budget = 16;
    let count = |kind: FilterKind, l: i32| {
        let s = 0.5f64.powi(l);
        // Half-widths of the level's tangent parallelogram of a 1-pixel step: 6s(cos + sin).
        let half = |sigma: f64| sigma * (cos + sin);
        match kind {
            FilterKind::Catmull => (half(6.0 * s) + 1.0).powi(2),
            FilterKind::Gangnet => 4.0 * (2.0 * std::f64::consts::SQRT_2 * 6.0 * s).ceil().max(1.0).powi(2),
            _ => (2.0 * half((6.0 * s).max(1.0)) + 1.0).powi(2),
        }
    };
    for kind in METHODS {
        let budgeted = lookups(&build(kind, &tex, Some(budget)), &affine(1.0), &pixels);
        // The method on each level alone, without a budget.
        let per_level: Vec<_> = (0..5)
            .map(|l: i32| {
                let level = Texture::new(pyramid.level(l as usize).image().clone(), wrap);
                lookups(&build(kind, &level, None), &affine(0.5f64.powi(l)), &pixels)
            })
            .collect();
        for (k, got) in budgeted.iter().enumerate() {
            let (value, reads) = got.unwrap();
            assert!(reads <= u64::from(budget), "{kind}: {reads} reads");
            // The level the documented rule picks: the first whose count (the bounding box of the
            // pixel quad, of the tent's or kernel square's parallelogram J·[−1, 1]² with J floored
            // at one texel per pixel, or Gangnet's 4n² reads) is within the budget.
            let l = (0..5).find(|&l| count(kind, l) <= f64::from(budget)).unwrap();
            assert!(l >= 1, "{kind}: the budget should bind");
            let (v, r) = per_level[l as usize][k].unwrap();
            assert!((v - value).abs().max_element() < 1e-6 && r == reads, "{kind} level {l}: {value} vs {v}");
        }
    }
}

/// Cell-centred samples of an `n × n` grid over `[−1, 1]²` strictly inside the unit disc.
fn disc_samples(n: u32) -> f64 {
    let h = 2.0 / f64::from(n);
    let c = |a: u32| -1.0 + (f64::from(a) + 0.5) * h;
    (0..n).flat_map(|b| (0..n).map(move |a| (c(a), c(b)))).filter(|(x, y)| x * x + y * y < 1.0).count() as f64
}

#[test]
fn figure_5_stays_within_the_texel_budget_and_finite() {
    let scene = texmap::scene::figure5(256, 192).unwrap();
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    for kind in METHODS {
        let mut max_reads = Vec::new();
        // 1024 and the default. (Without a budget, pixels by the horizon of this 2048² tiled
        // plane cover ~10^7 texels each: the hard limit of 2^30 would hold, but slowly.)
        for budget in [Some(1024), Some(65_536)] {
            let f = build(kind, &scene.texture, budget);
            let (image, probe) = scan::warp_counted(&f, &scene.mapping, &target).unwrap();
            assert!(image.texels().iter().all(|t| t.is_finite()), "{kind} {budget:?}");
            max_reads.push(probe.max_texel_reads);
        }
        // Each budget holds, and the smaller one binds (the larger lets pixels by the horizon
        // read far more).
        assert!(max_reads[0] <= 1024, "{kind}: {} reads with a budget of 1024", max_reads[0]);
        assert!(max_reads[1] <= 65_536, "{kind}: {} reads with the default budget", max_reads[1]);
        assert!(max_reads[1] > 4096, "{kind}: only {} reads with the default budget", max_reads[1]);
    }
    // Gangnet's own default is 4096 reads, a grid of at most 32 × 32 (π/4 of whose samples,
    // 4 reads each, fall in the disc): it binds by the horizon, and holds.
    assert_eq!(GangnetOptions::default().max_texels, Some(GangnetOptions::DEFAULT_MAX_TEXELS));
    assert_eq!(GangnetOptions::DEFAULT_MAX_TEXELS, 4096);
    let f = FilterKind::Gangnet.build(&scene.texture).unwrap();
    let (_, probe) = scan::warp_counted(&f, &scene.mapping, &target).unwrap();
    assert!((3000..=4096).contains(&probe.max_texel_reads), "{}", probe.max_texel_reads);
}

// --- Totality and options ------------------------------------------------------------------

#[test]
fn wild_footprints_give_finite_colours() {
    let tex =
        Texture::new(noise_image(33, 17, 13), WrapMode::uniform(Wrap::Border).with_border(Vec4::splat(0.5)));
    let big = 3.0e38f32;
    let footprints = [
        Footprint { u: f32::NAN, v: 1.0, du_dx: 1.0, dv_dx: 0.0, du_dy: 0.0, dv_dy: 1.0 },
        Footprint { u: 3.0, v: 4.0, du_dx: f32::INFINITY, dv_dx: 0.0, du_dy: 0.0, dv_dy: 1.0 },
        Footprint { u: 3.0, v: 4.0, du_dx: big, dv_dx: big, du_dy: -big, dv_dy: big },
        Footprint { u: 3.0, v: 4.0, du_dx: 0.0, dv_dx: 0.0, du_dy: 0.0, dv_dy: 0.0 },
        Footprint { u: 3.0, v: 4.0, du_dx: 1e6, dv_dx: 1e6, du_dy: 1e6, dv_dy: 1e6 },
        Footprint { u: 1e9, v: -1e9, du_dx: 2.0, dv_dx: 0.0, du_dy: 0.0, dv_dy: 2.0 },
        Footprint { u: 3.0, v: 4.0, du_dx: 1e-30, dv_dx: 0.0, du_dy: 0.0, dv_dy: 1e5 },
    ];
    // A mapping with no pre-image anywhere (every corner and sample falls back) and a plain one.
    let nowhere = Homography::from_rows([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]).unwrap();
    for kind in METHODS {
        let f = build(kind, &tex, Some(4096));
        struct Wild<'a>(&'a [Footprint], &'a Homography);
        impl FilterVisitor for Wild<'_> {
            type Output = Vec<(Vec4, u64)>;
            fn visit<F: Filter>(self, f: &F) -> Self::Output {
                let mut out = Vec::new();
                for fp in self.0 {
                    for mapping in [self.1, &Homography::IDENTITY] {
                        let mut probe = CountingProbe::new();
                        let v = f.sample(fp, &Pixel { x: 3, y: 4, mapping }, &mut probe);
                        out.push((v, probe.pending_texel_reads()));
                    }
                }
                out
            }
        }
        for (v, reads) in f.visit(Wild(&footprints, &nowhere)) {
            assert!(v.is_finite(), "{kind}: {v}");
            assert!(reads <= 4096, "{kind}: {reads}");
        }
    }
}

#[test]
fn bad_options_are_refused_by_name() {
    let tex = Texture::new(noise_image(8, 8, 14), WrapMode::default());
    let err = build_err(FilterKind::Catmull, &tex, options(Some(0)));
    assert!(err.starts_with("max_texels:"), "{err}");
    // Budgets under 16 texels would send every lookup to the coarsest level (each method's
    // count has a floor of 4 to 14.7 texels): refused by name; 16 and None are accepted.
    for kind in METHODS {
        for n in [0, 1, 8, 15] {
            let err = build_err(kind, &tex, options(Some(n)));
            assert!(err.starts_with("max_texels:") && err.contains("at least 16"), "{kind} {n}: {err}");
        }
        assert!(kind.build_with(&tex, &options(Some(16)), no_progress()).is_ok(), "{kind}");
        assert!(kind.build_with(&tex, &options(None), no_progress()).is_ok(), "{kind}");
    }
    let bad = FilterOptions {
        feibush: FeibushOptions { kernel: Kernel::Gaussian { alpha: -1.0 }, ..Default::default() },
        ..Default::default()
    };
    assert!(build_err(FilterKind::Feibush, &tex, bad).starts_with("kernel:"));
    // Every method reports the pyramid as its structure.
    for kind in METHODS {
        let f = kind.build(&tex).unwrap();
        assert!(f.structure_bytes() > tex.image().memory_bytes(), "{kind}");
    }
}

fn build_err(kind: FilterKind, tex: &Texture, options: FilterOptions) -> String {
    kind.build_with(tex, &options, no_progress()).unwrap_err().to_string()
}
