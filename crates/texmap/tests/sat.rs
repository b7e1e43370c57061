//! Summed-area tables and the `sat`, `sat-bilinear` and `glassner` filters: exactness against a
//! direct f64 box convolution for every wrap mode (inside, straddling edges, many periods
//! out), precision far from the origin of an 8192² texture, constants, costs, Glassner's
//! refinement against a supersampled pre-image, extreme minification, thread-count
//! independence, memory.

mod common;

use common::{image_strategy, noise_image};
use glam::{DVec4, Vec4};
use proptest::prelude::*;
use texmap::filter::{
    Filter, Glassner, GlassnerOptions, Pixel, Sat, SatBilinear, SatBilinearOptions, SatOptions,
};
use texmap::mapping::{Affine, Homography, Mapping};
use texmap::prefilter::{no_progress, SummedAreaTable, SummedSquaresTable, TexelRect};
use texmap::scan::{self, Target};
use texmap::{CountingProbe, Footprint, Image, NoProbe, Probe, Texture, Wrap, WrapMode};

/// splitmix64 in [0, 1).
fn rng(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A random premultiplied texture (alpha in [0.2, 1]) so all four channels differ.
fn random_texture(w: u32, h: u32, seed: u64, wrap: WrapMode) -> Texture {
    let mut next = rng(seed);
    let img = Image::from_fn(w, h, |_, _| {
        let a = 0.2 + 0.8 * next() as f32;
        Vec4::new(next() as f32 * a, next() as f32 * a, next() as f32 * a, a)
    })
    .unwrap();
    Texture::new(img, wrap)
}

/// The reference: the integral of the wrap-extended texture over `[x0, x1] × [y0, y1]`, written
/// plainly: every texel the rectangle touches, its value (wrap applied to its index) times the
/// area of its overlap with the rectangle, summed in f64.
fn reference_sum(tex: &Texture, x0: f64, y0: f64, x1: f64, y1: f64) -> DVec4 {
    let wrap = tex.wrap();
    let mut sum = DVec4::ZERO;
    for j in y0.floor() as i64..y1.ceil() as i64 {
        let oy = y1.min(j as f64 + 1.0) - y0.max(j as f64);
        for i in x0.floor() as i64..x1.ceil() as i64 {
            let ox = x1.min(i as f64 + 1.0) - x0.max(i as f64);
            let texel = match (wrap.s.resolve(i as i32, tex.width()), wrap.t.resolve(j as i32, tex.height()))
            {
                (Some(a), Some(b)) => tex.image().get(a, b),
                _ => wrap.border,
            };
            sum += texel.as_dvec4() * (ox * oy);
        }
    }
    sum
}

fn reference_mean(tex: &Texture, x0: f64, y0: f64, x1: f64, y1: f64) -> DVec4 {
    reference_sum(tex, x0, y0, x1, y1) / ((x1 - x0) * (y1 - y0))
}

/// A footprint whose box half-widths are exactly `(hu, hv)`.
fn box_footprint(u: f32, v: f32, hu: f32, hv: f32) -> Footprint {
    Footprint { u, v, du_dx: 2.0 * hu, dv_dx: 0.0, du_dy: 0.0, dv_dy: 2.0 * hv }
}

fn sample<F: Filter, P: Probe>(filter: &F, fp: &Footprint, probe: &mut P) -> Vec4 {
    filter.sample(fp, &Pixel { x: 0, y: 0, mapping: &Affine::IDENTITY }, probe)
}

/// Every pair of wrap modes, with a border colour unlike the texture.
fn all_wrap_modes() -> impl Iterator<Item = WrapMode> {
    let border = Vec4::new(0.3, 0.6, 0.1, 0.8);
    Wrap::ALL.into_iter().flat_map(move |s| Wrap::ALL.into_iter().map(move |t| WrapMode { s, t, border }))
}

/// Random rectangles: inside, straddling an edge, and far outside (up to 1000 periods).
fn rectangles(w: u32, h: u32, seed: u64, n: usize) -> Vec<[f64; 4]> {
    let mut next = rng(seed);
    let (w, h) = (f64::from(w), f64::from(h));
    (0..n)
        .map(|k| {
            let (cu, cv) = match k % 4 {
                0 => (next() * w, next() * h),
                1 => ((next() - 0.5) * 4.0, h + (next() - 0.5) * 4.0),
                2 => (w + (next() - 0.5) * 6.0, (next() - 0.5) * 6.0),
                _ => ((next() - 0.5) * 2000.0 * w, (next() - 0.5) * 2000.0 * h),
            };
            let (hu, hv) = (0.1 + next() * 2.5 * w, 0.1 + next() * 2.5 * h);
            [cu - hu, cv - hv, cu + hu, cv + hv]
        })
        .collect()
}

#[test]
fn box_sums_equal_a_direct_convolution_for_every_wrap_mode() {
    for wrap in all_wrap_modes() {
        let tex = random_texture(13, 7, 1, wrap);
        let sat = SummedAreaTable::build(&tex, no_progress()).unwrap();
        for [x0, y0, x1, y1] in rectangles(13, 7, 2, 200) {
            let got = sat.box_mean(&TexelRect::new(x0, y0, x1, y1), &mut NoProbe);
            let want = reference_mean(&tex, x0, y0, x1, y1);
            // Both are f64 sums of the same texels; 1e-5 is the bound, the fixed-point
            // table is good to ~1e-12 here.
            assert!(
                (got - want).abs().max_element() < 1e-5,
                "{wrap} [{x0}, {x1}]×[{y0}, {y1}]: {got} vs {want}"
            );
            // Integer corners: the exact box sum.
            let (i0, j0, i1, j1) = (x0.floor() as i64, y0.floor() as i64, x1.ceil() as i64, y1.ceil() as i64);
            let got = sat.integer_box_sum(i0, j0, i1, j1, &mut NoProbe);
            let want = reference_sum(&tex, i0 as f64, j0 as f64, i1 as f64, j1 as f64);
            let area = ((i1 - i0) * (j1 - j0)) as f64;
            assert!((got - want).abs().max_element() < 1e-9 * area, "{wrap} integer box: {got} vs {want}");
        }
        // The integral from the origin, signed, at points inside and out.
        for (x, y) in [(5.5, 3.25), (-7.5, 2.0), (30.25, -11.0), (-100.0, -3.5)] {
            let got = sat.integral(x, y, &mut NoProbe);
            let sign = if (x < 0.0) != (y < 0.0) { -1.0 } else { 1.0 };
            let want = reference_sum(&tex, x.min(0.0), y.min(0.0), x.max(0.0), y.max(0.0)) * sign;
            assert!((got - want).abs().max_element() < 1e-9, "{wrap} I({x}, {y}): {got} vs {want}");
        }
    }
}

#[test]
fn sat_filters_equal_a_direct_convolution_for_every_wrap_mode() {
    for wrap in all_wrap_modes() {
        let tex = random_texture(11, 9, 3, wrap);
        let sat = Sat::new(&tex, &SatOptions::default()).unwrap();
        let bil = SatBilinear::new(&tex, &SatBilinearOptions::default()).unwrap();
        for [x0, y0, x1, y1] in rectangles(11, 9, 4, 200) {
            let (u, v) = (((x0 + x1) / 2.0) as f32, ((y0 + y1) / 2.0) as f32);
            let (hu, hv) = (((x1 - x0) / 2.0).max(0.5) as f32, ((y1 - y0) / 2.0).max(0.5) as f32);
            let fp = box_footprint(u, v, hu, hv);
            // The filters' boxes, from the same f32 footprint.
            let (u, v, hu, hv) = (f64::from(u), f64::from(v), f64::from(hu), f64::from(hv));
            let want = reference_mean(&tex, u - hu, v - hv, u + hu, v + hv);
            let got = sample(&bil, &fp, &mut NoProbe).as_dvec4();
            // f32 output: 1e-5 covers its rounding (≤ 6e-8 relative) with room to spare.
            assert!((got - want).abs().max_element() < 1e-5, "sat-bilinear {wrap} {fp:?}: {got} vs {want}");
            let r = |x: f64| (x + 0.5).floor();
            let want = reference_mean(&tex, r(u - hu), r(v - hv), r(u + hu), r(v + hv));
            let got = sample(&sat, &fp, &mut NoProbe).as_dvec4();
            assert!((got - want).abs().max_element() < 1e-5, "sat {wrap} {fp:?}: {got} vs {want}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn box_means_equal_the_reference_on_random_images(
        img in image_strategy(),
        s in 0usize..4, t in 0usize..4,
        rect in (-80.0f64..80.0, -80.0f64..80.0, 0.0f64..40.0, 0.0f64..40.0),
    ) {
        let wrap = WrapMode { s: Wrap::ALL[s], t: Wrap::ALL[t], border: Vec4::new(0.5, 0.25, 0.0, 0.75) };
        let tex = Texture::new(img, wrap);
        let sat = SummedAreaTable::build(&tex, no_progress()).unwrap();
        let (x0, y0, x1, y1) = (rect.0, rect.1, rect.0 + rect.2, rect.1 + rect.3);
        let got = sat.box_sum(&TexelRect::new(x0, y0, x1, y1), &mut NoProbe);
        let want = reference_sum(&tex, x0, y0, x1, y1);
        prop_assert!((got - want).abs().max_element() < 1e-9 * (1.0 + rect.2 * rect.3), "{got} vs {want}");
    }
}

#[test]
fn one_texel_boxes_far_from_the_origin_of_an_8192_texture_are_exact() {
    // An 8192² texture (1 GiB of f32 RGBA, 2 GiB of table), repeat-wrapped. Red: gray values in
    // [0.25, 1]. Green: a checkerboard of 1.0 and the darkest non-zero 8-bit sRGB value
    // (1/255, linear 3.035e-4), the case the fixed point must resolve: its unit is set by the
    // channel maximum 1.0, so a dark texel's relative error is `unit / 2 / 3.035e-4` (below
    // 5e-8 with the 2^63-headroom i64 table; 1.7e-5 with the former 2^53 one).
    const N: u32 = 8192;
    let dark = f64::from(texmap::color::srgb_to_linear(1.0 / 255.0));
    assert!((dark - 3.035e-4).abs() < 1e-7);
    let hash = |i: u32, j: u32| {
        let z = (u64::from(j) << 32 | u64::from(i)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        0.25 + 0.75 * ((z >> 40) as f32 / (1u64 << 24) as f32)
    };
    // Indices taken modulo N, so the checkerboard runs on across the repeat seam.
    let check = |i: i64, j: i64| if (i + j).rem_euclid(2) == 0 { 1.0 } else { dark };
    let img = Image::from_fn(N, N, |i, j| {
        Vec4::new(hash(i, j), check(i64::from(i), i64::from(j)) as f32, 0.5, 1.0)
    })
    .unwrap();
    let tex = Texture::new(img, WrapMode::uniform(Wrap::Repeat));
    let sat = SummedAreaTable::build(&tex, no_progress()).unwrap();
    let rel = |got: f64, want: f64| ((got - want) / want).abs();
    let mut worst = 0f64;
    let mut worst_green = 0f64;
    for (i, j) in [
        (N - 1, N - 1),
        (N - 2, N - 1),
        (N - 1, N - 2),
        (N - 1, 17),
        (5000, 8000),
        (8100, 8191),
        (4096, 4096),
    ] {
        let texel = f64::from(hash(i, j));
        let (i, j) = (i64::from(i), i64::from(j));
        let got = sat.integer_box_sum(i, j, i + 1, j + 1, &mut NoProbe);
        worst = worst.max(rel(got.x, texel)).max(rel(got.w, 1.0));
        worst_green = worst_green.max(rel(got.y, check(i, j)));
        let mean =
            sat.box_mean(&TexelRect::new(i as f64, j as f64, i as f64 + 1.0, j as f64 + 1.0), &mut NoProbe);
        worst_green = worst_green.max(rel(mean.y, check(i, j)));
        // A real-valued one-texel box: a quarter of each of four texels.
        let (x, y) = (i as f64 - 0.5, j as f64 - 0.5);
        let got = sat.box_sum(&TexelRect::new(x, y, x + 1.0, y + 1.0), &mut NoProbe).x;
        let (i, j) = (i as u32, j as u32);
        let want = 0.25
            * (texel + f64::from(hash(i - 1, j)) + f64::from(hash(i, j - 1)) + f64::from(hash(i - 1, j - 1)));
        worst = worst.max(rel(got, want));
    }
    // Straddling the repeat seam, many periods out (the general, wrapped operator): a 2 × 1
    // box holding texel N − 1 (dark in row 0) and texel 0 of the next period (bright); each
    // texel is recovered exactly by removing the other's 1-texel box (a difference of values
    // near 1, so exact in f64 to ~1e-16, far below the dark texel's 1e-6 · 3e-4).
    let n = i64::from(N);
    for (p, j) in [(0i64, 0i64), (3, 1), (-5, 8191), (1000, 4096)] {
        let (a, row) = (p * n + n - 1, j + p * n);
        let pair = sat.integer_box_sum(a, row, a + 2, row + 1, &mut NoProbe).y;
        let left = sat.integer_box_sum(a, row, a + 1, row + 1, &mut NoProbe).y;
        let right = sat.integer_box_sum(a + 1, row, a + 2, row + 1, &mut NoProbe).y;
        let (cl, cr) = (check(n - 1, j), check(0, j));
        worst_green =
            worst_green.max(rel(pair, cl + cr)).max(rel(pair - right, cl)).max(rel(pair - left, cr));
        // Real corners across the seam: half of each texel, and the two-row mean.
        let x = a as f64 + 0.5;
        let got = sat.box_sum(&TexelRect::new(x, row as f64, x + 1.0, row as f64 + 1.0), &mut NoProbe).y;
        worst_green = worst_green.max(rel(got, 0.5 * (cl + cr)));
        let got = sat.box_mean(&TexelRect::new(x, row as f64, x + 1.0, row as f64 + 2.0), &mut NoProbe).y;
        worst_green = worst_green.max(rel(got, 0.5 * (cl + cr)));
    }
    println!(
        "8192² one-texel boxes: worst relative error {worst:e}, dark/bright checkerboard {worst_green:e}"
    );
    assert!(worst < 1e-6, "worst relative error {worst:e}");
    assert!(worst_green < 1e-6, "dark/bright checkerboard: worst relative error {worst_green:e}");
}

/// Every filter of this family, built for `tex`.
fn filters(tex: &Texture) -> (Sat, SatBilinear, Glassner) {
    (
        Sat::new(tex, &SatOptions::default()).unwrap(),
        SatBilinear::new(tex, &SatBilinearOptions::default()).unwrap(),
        Glassner::new(tex, &GlassnerOptions::default()).unwrap(),
    )
}

fn render<F: Filter>(filter: &F, mapping: &impl Mapping, w: u32, h: u32, border: Vec4) -> Image {
    scan::scan::<_, _, NoProbe>(filter, mapping, &Target::new(w, h).with_border(border)).unwrap().0
}

#[test]
fn constant_texture_gives_constant_output_for_every_filter_and_wrap_mode() {
    let c = Vec4::new(0.2, 0.4, 0.6, 0.8);
    // Shrinks, magnifies, rotates and leaves the texture, so every wrap path is used.
    let mapping =
        Homography::from_rows([[3.0, 0.9, -50.0], [-0.6, 2.5, -30.0], [0.002, 0.003, 1.0]]).unwrap();
    let forced = GlassnerOptions { variance_threshold: 0.0, min_excess: 0.0, ..GlassnerOptions::default() };
    for wrap in all_wrap_modes() {
        let wrap = wrap.with_border(c);
        let tex = Texture::new(Image::new(37, 23, c).unwrap(), wrap);
        let (sat, bil, gla) = filters(&tex);
        // A texture constant to within 1e-7 makes Glassner refine everywhere (variance > 0).
        let mut next = rng(9);
        let nearly = Image::from_fn(37, 23, |_, _| c + Vec4::splat((next() as f32 - 0.5) * 2e-7)).unwrap();
        let refined = Glassner::new(&Texture::new(nearly, wrap), &forced).unwrap();
        let (_, p) = scan::scan::<_, _, CountingProbe>(&refined, &mapping, &Target::new(60, 50)).unwrap();
        assert!(p.max_texel_reads > 32, "{wrap}: the refinement runs ({} reads at most)", p.max_texel_reads);
        let outputs = [
            ("sat", render(&sat, &mapping, 60, 50, c), 1e-6),
            ("sat-bilinear", render(&bil, &mapping, 60, 50, c), 1e-6),
            ("glassner", render(&gla, &mapping, 60, 50, c), 1e-6),
            ("glassner (refining)", render(&refined, &mapping, 60, 50, c), 1e-6),
        ];
        for (name, img, tol) in outputs {
            let worst = img.texels().iter().map(|t| (*t - c).abs().max_element()).fold(0.0, f32::max);
            assert!(worst < tol, "{name} {wrap}: worst deviation {worst:e}");
        }
    }
}

fn reads_of<F: Filter>(filter: &F, fp: &Footprint) -> u64 {
    let mut p = CountingProbe::new();
    sample(filter, fp, &mut p);
    p.pending_texel_reads()
}

#[test]
fn interior_lookups_cost_what_the_survey_says() {
    let tex = random_texture(64, 64, 5, WrapMode::uniform(Wrap::Repeat));
    let (sat, bil, gla) = filters(&tex);
    let mut next = rng(6);
    for _ in 0..500 {
        // Boxes inside the texture, away from the zero row and column.
        let (hu, hv) = (0.6 + 8.0 * next() as f32, 0.6 + 8.0 * next() as f32);
        let u = 10.0 + hu + (44.0 - 2.0 * hu) * next() as f32;
        let v = 10.0 + hv + (44.0 - 2.0 * hv) * next() as f32;
        let fp = box_footprint(u, v, hu, hv);
        let mut p = CountingProbe::new();
        sample(&sat, &fp, &mut p);
        assert_eq!((p.pending_texel_reads(), p.pending_multiplies()), (4, 2), "sat {fp:?}");
        let mut p = CountingProbe::new();
        sample(&bil, &fp, &mut p);
        assert_eq!((p.pending_texel_reads(), p.pending_multiplies()), (16, 10), "sat-bilinear {fp:?}");
    }
    // Straddling the repeat seam costs more, counted entry by entry (at most 5 × 5).
    for (u, v) in [(0.3, 30.0), (30.0, 63.8), (0.3, 0.4)] {
        let fp = box_footprint(u, v, 2.6, 2.2);
        for (name, reads) in [("sat", reads_of(&sat, &fp)), ("sat-bilinear", reads_of(&bil, &fp))] {
            assert!(reads > 4 && reads <= 25, "{name} at ({u}, {v}): {reads} reads");
        }
    }
    // Glassner where the box is the pre-image (an axis-aligned 3× minification): sat-bilinear's
    // cost exactly.
    let mapping = Affine::from_rows([[3.0, 0.0, 0.3], [0.0, 3.0, 0.7]]).unwrap();
    let (_, p) = scan::scan::<_, _, CountingProbe>(&gla, &mapping, &Target::new(20, 20)).unwrap();
    assert_eq!((p.texel_reads, p.max_texel_reads), (16 * p.lookups, 16));
    let (_, p) = scan::scan::<_, _, CountingProbe>(&bil, &mapping, &Target::new(20, 20)).unwrap();
    assert_eq!((p.texel_reads, p.max_texel_reads), (16 * p.lookups, 16));
}

#[test]
fn glassner_equals_sat_bilinear_where_the_texture_has_no_variance() {
    // Left half constant, right half noise; a rotated 4× minification, so the box is far from
    // the pre-image everywhere and only the variance decides.
    let c = Vec4::new(0.7, 0.2, 0.4, 1.0);
    let noise = noise_image(128, 128, 8);
    let img = Image::from_fn(128, 128, |i, j| if i < 64 { c } else { noise.get(i, j) }).unwrap();
    let tex = Texture::new(img, WrapMode::uniform(Wrap::Clamp));
    let (_, bil, gla) = filters(&tex);
    let (s, k) = (30f64.to_radians().sin() * 4.0, 30f64.to_radians().cos() * 4.0);
    let mapping = Affine::from_rows([[k, -s, 40.0], [s, k, 2.0]]).unwrap();
    let a = render(&bil, &mapping, 24, 24, Vec4::ZERO);
    let b = render(&gla, &mapping, 24, 24, Vec4::ZERO);
    let (mut same, mut differ) = (0, 0);
    for y in 0..24 {
        for x in 0..24 {
            let fp = mapping.footprint(f64::from(x) + 0.5, f64::from(y) + 0.5).unwrap();
            let (hu, _) = fp.box_half_widths();
            if fp.u + hu < 63.0 {
                assert_eq!(a.get(x, y), b.get(x, y), "pixel ({x}, {y}) over the constant half");
                same += 1;
            } else if fp.u - hu > 66.0 && a.get(x, y) != b.get(x, y) {
                differ += 1;
            }
        }
    }
    assert!(same > 50 && differ > 50, "{same} pixels over the constant half, {differ} refined");
}

/// The exact pre-image, supersampled: each pixel's mean of the piecewise-constant texture at
/// `n × n` stratified points mapped exactly through `mapping`.
fn supersampled(tex: &Texture, mapping: &impl Mapping, w: u32, h: u32, n: u32) -> Vec<DVec4> {
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut sum = DVec4::ZERO;
            for sy in 0..n {
                for sx in 0..n {
                    let px = f64::from(x) + (f64::from(sx) + 0.5) / f64::from(n);
                    let py = f64::from(y) + (f64::from(sy) + 0.5) / f64::from(n);
                    let p = mapping.texture_point(px, py).unwrap();
                    sum += tex.fetch(p.x.floor() as i32, p.y.floor() as i32, &mut NoProbe).as_dvec4();
                }
            }
            out.push(sum / f64::from(n * n));
        }
    }
    out
}

fn rms(img: &Image, reference: &[DVec4]) -> f64 {
    let se: f64 = img.texels().iter().zip(reference).map(|(t, r)| (t.as_dvec4() - *r).length_squared()).sum();
    (se / reference.len() as f64).sqrt()
}

#[test]
fn glassner_is_closer_than_sat_bilinear_to_the_exact_preimage() {
    // A 4-texel checkerboard (variance 0.75 wherever a box meets an edge), seen rotated 40° at
    // about 3× minification with mild perspective: the boxes of rotated pixels are twice their
    // area.
    let board = texmap::scene::checkerboard(256, 4, Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::ONE).unwrap();
    let tex = Texture::new(board, WrapMode::uniform(Wrap::Repeat));
    let (sin, cos) = 40f64.to_radians().sin_cos();
    let mapping = Homography::from_rows([
        [3.0 * cos, -3.0 * sin, 100.0],
        [3.0 * sin, 3.0 * cos, 50.0],
        [0.002, 0.001, 1.0],
    ])
    .unwrap();
    let reference = supersampled(&tex, &mapping, 64, 64, 16);
    let (sat, bil, gla) = filters(&tex);
    let e_sat = rms(&render(&sat, &mapping, 64, 64, Vec4::ZERO), &reference);
    let e_bil = rms(&render(&bil, &mapping, 64, 64, Vec4::ZERO), &reference);
    let e_gla = rms(&render(&gla, &mapping, 64, 64, Vec4::ZERO), &reference);
    println!("RMS error against the supersampled pre-image: sat {e_sat:.4}, sat-bilinear {e_bil:.4}, glassner {e_gla:.4}");
    assert!(e_gla < 0.5 * e_bil, "glassner {e_gla} vs sat-bilinear {e_bil}");
}

#[test]
fn extreme_minification_of_a_repeating_texture_gives_its_mean() {
    let tex = random_texture(13, 7, 11, WrapMode::uniform(Wrap::Repeat));
    let mean = tex.image().mean();
    let (sat, bil, gla) = filters(&tex);
    // 1e5 texels per pixel, rotated: each pixel covers ~10^8 copies of the texture.
    let (s, k) = (0.6 * 1e5, 0.8 * 1e5);
    let mapping = Affine::from_rows([[k, -s, 3.0], [s, k, -5.0]]).unwrap();
    for (name, img) in [
        ("sat", render(&sat, &mapping, 8, 8, Vec4::ZERO)),
        ("sat-bilinear", render(&bil, &mapping, 8, 8, Vec4::ZERO)),
        ("glassner", render(&gla, &mapping, 8, 8, Vec4::ZERO)),
    ] {
        // Partial periods at the box's edges weigh ~13/1e5 of the box.
        let worst = img.texels().iter().map(|t| (*t - mean).abs().max_element()).fold(0.0, f32::max);
        assert!(worst < 1e-3, "{name}: worst deviation from the mean {worst:e}");
    }
}

#[test]
fn output_is_identical_for_one_and_two_threads() {
    let tex = random_texture(200, 150, 12, WrapMode::uniform(Wrap::Mirror));
    let (sin, cos) = 25f64.to_radians().sin_cos();
    let mapping = Homography::from_rows([
        [2.0 * cos, -2.0 * sin, 10.0],
        [2.0 * sin, 2.0 * cos, -20.0],
        [0.003, 0.002, 1.0],
    ])
    .unwrap();
    let runs: Vec<[Image; 3]> = [1, 2]
        .iter()
        .map(|&n| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
            pool.install(|| {
                let (sat, bil, gla) = filters(&tex);
                [
                    render(&sat, &mapping, 90, 70, Vec4::ZERO),
                    render(&bil, &mapping, 90, 70, Vec4::ZERO),
                    render(&gla, &mapping, 90, 70, Vec4::ZERO),
                ]
            })
        })
        .collect();
    assert!(runs[0] == runs[1]);
}

#[test]
fn memory_ratios_are_the_surveys() {
    let tex = random_texture(512, 384, 13, WrapMode::default());
    let texture_bytes = tex.image().memory_bytes() as f64;
    let (sat, bil, gla) = filters(&tex);
    let ratios = [sat.structure_bytes(), bil.structure_bytes(), gla.structure_bytes()]
        .map(|b| b as f64 / texture_bytes);
    println!("memory ratio: sat {:.3}, sat-bilinear {:.3}, glassner {:.3}", ratios[0], ratios[1], ratios[2]);
    // 32-byte entries for 16-byte texels, one extra row and column; plus 8 bytes for x².
    let table = 513.0 * 385.0 / (512.0 * 384.0);
    assert!((ratios[0] - 2.0 * table).abs() < 1e-9 && (ratios[1] - ratios[0]).abs() < 1e-12);
    assert!((ratios[2] - 2.5 * table).abs() < 1e-9);
    // The survey's MEMORY column: 2–4×.
    assert!(ratios.iter().all(|r| (2.0..=4.0).contains(r)), "{ratios:?}");
}

#[test]
fn builds_report_progress_and_variance_is_exact() {
    let tex = random_texture(300, 200, 14, WrapMode::uniform(Wrap::Clamp));
    let reports = std::sync::Mutex::new(Vec::new());
    let progress = |f: f32| reports.lock().unwrap().push(f);
    let sat = SummedAreaTable::build(&tex, &progress).unwrap();
    let squares = SummedSquaresTable::build(&tex, &progress).unwrap();
    let reports = reports.into_inner().unwrap();
    assert!(reports.iter().all(|f| (0.0..=1.0).contains(f)) && reports.len() < 200, "{reports:?}");
    assert_eq!(reports.iter().filter(|&&f| f == 1.0).count(), 2, "each build ends at 1");
    // Variance over a rectangle, against the direct two-pass formula.
    let (x0, y0, x1, y1) = (17.0, 30.0, 95.0, 61.0);
    let rect = TexelRect::new(x0, y0, x1, y1);
    let op = sat.operator(&rect);
    let var = SummedSquaresTable::variance(
        sat.weighted_sum(&op, 1.0, &mut NoProbe),
        squares.weighted_sum(&op, 1.0, &mut NoProbe),
        op.area(),
    );
    let mean = reference_mean(&tex, x0, y0, x1, y1);
    let mut want = 0.0;
    for j in 30..61 {
        for i in 17..95 {
            want += (tex.image().get(i, j).as_dvec4() - mean).length_squared();
        }
    }
    want /= op.area();
    assert!((var - want).abs() < 1e-9 * want, "{var} vs {want}");
}

#[test]
fn bad_options_are_refused_with_their_names() {
    let tex = random_texture(8, 8, 15, WrapMode::default());
    let err = |e: texmap::Error| e.to_string();
    let e =
        err(Sat::new(&tex, &SatOptions { min_half_width_texels: 0.0, ..SatOptions::default() }).unwrap_err());
    assert!(e.starts_with("min_half_width_texels:"), "{e}");
    let e = err(Sat::new(&tex, &SatOptions { round_min_width_texels: f32::NAN, ..SatOptions::default() })
        .unwrap_err());
    assert!(e.starts_with("round_min_width_texels:"), "{e}");
    let e = err(SatBilinear::new(&tex, &SatBilinearOptions { min_half_width_texels: -1.0 }).unwrap_err());
    assert!(e.starts_with("min_half_width_texels:"), "{e}");
    for (options, name) in [
        (GlassnerOptions { variance_threshold: -1.0, ..GlassnerOptions::default() }, "variance_threshold"),
        (GlassnerOptions { min_excess: f64::INFINITY, ..GlassnerOptions::default() }, "min_excess"),
        (GlassnerOptions { max_depth: Glassner::MAX_DEPTH + 1, ..GlassnerOptions::default() }, "max_depth"),
        (GlassnerOptions { max_rectangles: 0, ..GlassnerOptions::default() }, "max_rectangles"),
        (
            GlassnerOptions { max_rectangles: Glassner::MAX_RECTANGLES + 1, ..GlassnerOptions::default() },
            "max_rectangles",
        ),
    ] {
        let e = err(Glassner::new(&tex, &options).unwrap_err());
        assert!(e.starts_with(&format!("{name}:")), "{e}");
    }
    // Tables of different textures do not pair up.
    let other = random_texture(9, 8, 16, WrapMode::default());
    let sums = std::sync::Arc::new(SummedAreaTable::build(&tex, no_progress()).unwrap());
    let squares = std::sync::Arc::new(SummedSquaresTable::build(&other, no_progress()).unwrap());
    let e = err(Glassner::from_tables(sums, squares, &GlassnerOptions::default()).unwrap_err());
    assert!(e.starts_with("squares:"), "{e}");
}
