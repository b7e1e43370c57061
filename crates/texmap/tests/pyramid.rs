//! The image pyramid, the rip-map and the filters over them (`mip-point`, `mip-bilinear`,
//! `trilinear`, `ripmap`): memory, level sizes, alignment, constancy, cost, level choice,
//! extreme minification, thread-count independence.

mod common;

use common::noise_image;
use glam::Vec4;
use texmap::filter::{
    Filter, LevelMeasure, MipBilinear, MipPoint, NearestLevelOptions, RipExtent, RipMapFilter,
    RipMapFilterOptions, Trilinear, TrilinearOptions,
};
use texmap::mapping::{Affine, Homography, Mapping};
use texmap::prefilter::{no_progress, Pyramid, PyramidKernel, PyramidOptions, RipMap};
use texmap::probe::{CountingProbe, NoProbe};
use texmap::scan::{self, Target};
use texmap::{Image, Rgba, Texture, Wrap, WrapMode};

fn build(texture: &Texture, kernel: PyramidKernel) -> Pyramid {
    Pyramid::build(texture, &PyramidOptions { kernel }, no_progress()).unwrap()
}

/// Screen → texture scale by `(su, sv)`: every pixel's footprint is `diag(su, sv)`.
fn scale(su: f64, sv: f64) -> Affine {
    Affine::from_rows([[su, 0.0, 0.0], [0.0, sv, 0.0]]).unwrap()
}

fn render<F: Filter>(filter: &F, mapping: &impl Mapping, w: u32, h: u32) -> Image {
    scan::scan::<_, _, NoProbe>(filter, mapping, &Target::new(w, h)).unwrap().0
}

fn counted<F: Filter>(filter: &F, mapping: &impl Mapping, w: u32, h: u32) -> CountingProbe {
    scan::scan::<_, _, CountingProbe>(filter, mapping, &Target::new(w, h)).unwrap().1
}

/// The four filters with their default options over `texture`, as (name, render) pairs.
fn render_all(
    texture: &Texture,
    kernel: PyramidKernel,
    mapping: &impl Mapping,
    w: u32,
    h: u32,
) -> Vec<(String, Image)> {
    let pyramid = PyramidOptions { kernel };
    let nearest = NearestLevelOptions { pyramid, ..Default::default() };
    let trilinear = TrilinearOptions { pyramid, ..Default::default() };
    let rip = RipMapFilterOptions { ripmap: pyramid, ..Default::default() };
    vec![
        ("mip-point".into(), render(&MipPoint::new(texture, &nearest).unwrap(), mapping, w, h)),
        ("mip-bilinear".into(), render(&MipBilinear::new(texture, &nearest).unwrap(), mapping, w, h)),
        ("trilinear".into(), render(&Trilinear::new(texture, &trilinear).unwrap(), mapping, w, h)),
        ("ripmap".into(), render(&RipMapFilter::new(texture, &rip).unwrap(), mapping, w, h)),
    ]
}

// --- Structure ------------------------------------------------------------------------------

#[test]
fn pyramid_memory_is_four_thirds_and_ripmap_about_four() {
    let tex = Texture::new(noise_image(512, 512, 1), WrapMode::default());
    let base = tex.image().memory_bytes() as f64;
    let pyramid = build(&tex, PyramidKernel::Box);
    // 1 + 1/4 + … + 4^-9 = (4/3)(1 − 4^-10): within 2e-6 of 4/3.
    let ratio = pyramid.memory_bytes() as f64 / base;
    assert!((ratio - 4.0 / 3.0).abs() < 2e-6, "pyramid {ratio}");
    let trilinear = Trilinear::from_pyramid(pyramid.into(), LevelMeasure::LongestSide);
    assert_eq!(trilinear.structure_bytes() as f64 / base, ratio);
    // Σ_a Σ_b 2^-a 2^-b = (2 − 2^-9)² = 3.992: within 0.01 of 4.
    let rip = RipMap::build(&tex, &PyramidOptions::default(), no_progress()).unwrap();
    let ratio = rip.memory_bytes() as f64 / base;
    assert!((ratio - 4.0).abs() < 0.01, "rip-map {ratio}");
    // Odd sizes halve with floor, so they come in below the power-of-two ratios.
    let odd = Texture::new(noise_image(37, 23, 2), WrapMode::default());
    let base = odd.image().memory_bytes() as f64;
    let ratio = build(&odd, PyramidKernel::Box).memory_bytes() as f64 / base;
    assert!(ratio > 1.25 && ratio <= 4.0 / 3.0, "37×23 pyramid {ratio}");
    let ratio =
        RipMap::build(&odd, &PyramidOptions::default(), no_progress()).unwrap().memory_bytes() as f64 / base;
    assert!(ratio > 3.0 && ratio <= 4.0, "37×23 rip-map {ratio}");
}

#[test]
fn level_sizes_of_odd_and_non_power_of_two_bases() {
    let sizes = |w: u32, h: u32| -> Vec<(u32, u32)> {
        let tex = Texture::new(Image::new(w, h, Vec4::ONE).unwrap(), WrapMode::default());
        build(&tex, PyramidKernel::Box).levels().iter().map(|t| (t.width(), t.height())).collect()
    };
    assert_eq!(sizes(37, 23), [(37, 23), (18, 11), (9, 5), (4, 2), (2, 1), (1, 1)]);
    assert_eq!(sizes(1, 9), [(1, 9), (1, 4), (1, 2), (1, 1)]);
    let long = sizes(2048, 5);
    assert_eq!(long.len(), 12);
    assert_eq!(long[..4], [(2048, 5), (1024, 2), (512, 1), (256, 1)]);
    assert_eq!(long[11], (1, 1));
    assert_eq!(sizes(1, 1), [(1, 1)]);
    let tex = Texture::new(Image::new(37, 9, Vec4::ONE).unwrap(), WrapMode::default());
    let rip = RipMap::build(&tex, &PyramidOptions::default(), no_progress()).unwrap();
    assert_eq!((rip.levels_u(), rip.levels_v()), (6, 4));
    assert_eq!((rip.level(5, 0).width(), rip.level(5, 0).height()), (1, 9));
    assert_eq!((rip.level(2, 3).width(), rip.level(2, 3).height()), (9, 1));
}

/// A texture whose texel value is its own centre, `(i + ½, j + ½)`.
fn ramp(width: u32, height: u32) -> Texture {
    let img =
        Image::from_fn(width, height, |i, j| Vec4::new(i as f32 + 0.5, j as f32 + 0.5, 0.0, 1.0)).unwrap();
    Texture::new(img, WrapMode::uniform(Wrap::Clamp))
}

/// The largest distance, in level-0 texels, between a level texel's value and its centre in
/// level-0 units, over texels at least `margin` level texels from every edge.
fn worst_ramp_error(pyramid: &Pyramid, l: usize, margin: u32) -> f64 {
    let base = pyramid.level(0);
    let level = pyramid.level(l);
    let (rw, rh) = (
        f64::from(base.width()) / f64::from(level.width()),
        f64::from(base.height()) / f64::from(level.height()),
    );
    let mut worst = 0f64;
    for j in margin..level.height().saturating_sub(margin) {
        for i in margin..level.width().saturating_sub(margin) {
            let t = level.image().get(i, j);
            let (cu, cv) = ((f64::from(i) + 0.5) * rw, (f64::from(j) + 0.5) * rh);
            worst = worst.max((f64::from(t.x) - cu).abs()).max((f64::from(t.y) - cv).abs());
        }
    }
    worst
}

#[test]
fn no_half_texel_shift_on_any_size() {
    // Box on even sizes: exact (sums of halves of small integers; f32 holds them exactly).
    let even = build(&ramp(64, 32), PyramidKernel::Box);
    for l in 0..even.len() {
        assert_eq!(worst_ramp_error(&even, l, 0), 0.0, "64×32 box level {l}");
    }
    // Box on odd sizes: area weights treat each source texel as constant over its cell, so a
    // texel can sit off its centre by the cells cut at the two ends: at most 1/8 of a source
    // texel per halving, summed over the halvings (they do not compound into a drift). A
    // naive 2×2 box would drift by up to half a level-l texel across the image.
    let odd = build(&ramp(37, 23), PyramidKernel::Box);
    let mut bound = 0.0;
    for l in 1..odd.len() {
        let above = odd.level(l - 1);
        bound += (37.0 / f64::from(above.width())).max(23.0 / f64::from(above.height())) / 8.0;
        let worst = worst_ramp_error(&odd, l, 0);
        assert!(worst <= bound + 1e-4, "37×23 box level {l}: {worst} > {bound}");
    }
    // Lanczos-3 away from the borders (its support reaches 6 texels of the level above, so
    // ~6 level texels in all): exact on even sizes by symmetry, up to the f32 rounding of
    // 12-tap sums of values up to 256 (measured 6e-5); close on odd sizes, where the sampled
    // kernel is not symmetric about the centre (measured below 0.002 level texels; 0.01
    // allowed).
    let even = build(&ramp(256, 128), PyramidKernel::Lanczos3);
    for l in 1..5 {
        let worst = worst_ramp_error(&even, l, 7);
        assert!(worst < 5e-4, "256×128 lanczos level {l}: {worst}");
    }
    let odd = build(&ramp(301, 179), PyramidKernel::Lanczos3);
    for l in 1..4 {
        let texel = 301.0 / f64::from(odd.level(l).width());
        let worst = worst_ramp_error(&odd, l, 7);
        assert!(worst < 0.01 * texel, "301×179 lanczos level {l}: {worst} level-0 texels");
    }
}

#[test]
fn lanczos_clamps_negative_ringing() {
    // A hard edge (transparent | opaque white) rings with Lanczos; no level may go negative.
    let img = Image::from_fn(64, 64, |i, _| if i < 32 { Vec4::ZERO } else { Vec4::ONE }).unwrap();
    for wrap in Wrap::ALL {
        let pyramid = build(&Texture::new(img.clone(), WrapMode::uniform(wrap)), PyramidKernel::Lanczos3);
        for level in pyramid.levels() {
            assert!(
                level.image().texels().iter().all(|t| t.cmpge(Vec4::ZERO).all() && t.is_finite()),
                "{wrap}"
            );
            // Alpha is coverage: the opaque side's overshoot must not exceed 1.
            assert!(level.image().texels().iter().all(|t| t.w <= 1.0), "{wrap}: alpha above 1");
        }
    }
}

#[test]
fn build_reports_progress_up_to_one() {
    let tex = Texture::new(noise_image(64, 48, 3), WrapMode::default());
    for rip in [false, true] {
        let reports = std::sync::Mutex::new(Vec::new());
        let progress = |f: f32| reports.lock().unwrap().push(f);
        if rip {
            RipMap::build(&tex, &PyramidOptions::default(), &progress).unwrap();
        } else {
            Pyramid::build(&tex, &PyramidOptions::default(), &progress).unwrap();
        }
        let reports = reports.into_inner().unwrap();
        assert!(reports.windows(2).all(|w| w[0] <= w[1]) && reports.iter().all(|f| (0.0..=1.0).contains(f)));
        assert!((reports.last().unwrap() - 1.0).abs() < 1e-6, "rip {rip}: {reports:?}");
    }
}

// --- Filters --------------------------------------------------------------------------------

#[test]
fn constant_texture_gives_constant_output_for_every_filter_kernel_and_wrap() {
    let c = Vec4::new(0.2, 0.4, 0.6, 1.0);
    // Non-power-of-two, so odd halvings (3 → 1) round their weights too.
    let img = Image::new(64, 48, c).unwrap();
    // Shrinks, magnifies and leaves the texture: every wrap mode is exercised.
    let mapping = Homography::from_rows([[3.0, 0.4, -50.0], [0.2, 2.5, -30.0], [0.002, 0.003, 1.0]]).unwrap();
    for kernel in PyramidKernel::ALL {
        for wrap in Wrap::ALL {
            let tex = Texture::new(img.clone(), WrapMode::uniform(wrap).with_border(c));
            for (name, out) in render_all(&tex, kernel, &mapping, 80, 60) {
                // Each level is a normalised weighted sum (about one rounding per tap), and
                // the lerps are exact for constant blocks: 1e-6 for the box, 1e-5 for the
                // 12-tap Lanczos passes over six levels.
                let tolerance = if kernel == PyramidKernel::Box { 1e-6 } else { 1e-5 };
                for t in out.texels() {
                    assert!((*t - c).abs().max_element() <= tolerance, "{name} {kernel} {wrap}: {t}");
                }
            }
        }
    }
}

#[test]
fn cost_per_lookup_matches_the_survey() {
    let tex = Texture::new(noise_image(128, 96, 4), WrapMode::uniform(Wrap::Repeat));
    let pyramid = std::sync::Arc::new(build(&tex, PyramidKernel::Box));
    let ripmap = std::sync::Arc::new(RipMap::build(&tex, &PyramidOptions::default(), no_progress()).unwrap());
    let measure = LevelMeasure::LongestSide;
    let point = MipPoint::from_pyramid(pyramid.clone(), measure);
    let bilinear = MipBilinear::from_pyramid(pyramid.clone(), measure);
    let trilinear = Trilinear::from_pyramid(pyramid, measure);
    let rip = RipMapFilter::from_ripmap(ripmap, RipExtent::EllipseBox);
    // (mapping, mip-point, mip-bilinear, trilinear, ripmap) as (reads, multiplies) per lookup.
    type Cost = (u64, u64);
    let cases: [(Affine, Cost, Cost, Cost, Cost); 4] = [
        // λ = log2 3 and log2 5 (in u, v): strictly between levels everywhere.
        (scale(3.0, 5.0), (1, 0), (4, 3), (8, 7), (16, 15)),
        // Magnification: level 0, one bilinear lookup.
        (scale(0.5, 0.5), (1, 0), (4, 3), (4, 3), (4, 3)),
        // Magnified along v only: the rip-map blends along u alone.
        (scale(3.0, 0.5), (1, 0), (4, 3), (8, 7), (8, 7)),
        // Exactly on levels: one lookup each.
        (scale(4.0, 2.0), (1, 0), (4, 3), (4, 3), (4, 3)),
    ];
    for (mapping, p, b, t, r) in cases {
        for (name, probe, (reads, multiplies)) in [
            ("mip-point", counted(&point, &mapping, 40, 30), p),
            ("mip-bilinear", counted(&bilinear, &mapping, 40, 30), b),
            ("trilinear", counted(&trilinear, &mapping, 40, 30), t),
            ("ripmap", counted(&rip, &mapping, 40, 30), r),
        ] {
            assert_eq!(probe.lookups, 1200, "{name}");
            assert_eq!(probe.texel_reads, reads * probe.lookups, "{name} {mapping:?}");
            assert_eq!(probe.max_texel_reads, reads, "{name} {mapping:?}");
            assert_eq!(probe.multiplies, multiplies * probe.lookups, "{name} {mapping:?}");
        }
    }
}

/// Distinct, exactly representable colours for up to 16 levels.
fn level_colour(k: usize) -> Rgba {
    Vec4::new(k as f32 / 16.0, 1.0 - k as f32 / 32.0, (k % 3) as f32 / 2.0, 1.0)
}

/// A 256×256 pyramid whose level `l` is painted [`level_colour`]`(l)`, repeating.
fn painted_pyramid() -> Pyramid {
    let levels = (0..Pyramid::level_count(256, 256))
        .map(|l| {
            let (w, h) = Pyramid::level_size(256, 256, l);
            Image::new(w, h, level_colour(l)).unwrap()
        })
        .collect();
    Pyramid::from_levels(levels, WrapMode::uniform(Wrap::Repeat)).unwrap()
}

fn assert_uniform(out: &Image, want: Rgba, what: &str) {
    for (k, t) in out.texels().iter().enumerate() {
        assert_eq!(*t, want, "{what}: pixel {k}");
    }
}

#[test]
fn level_choice_paints_the_expected_level_everywhere() {
    let pyramid = std::sync::Arc::new(painted_pyramid());
    for measure in LevelMeasure::ALL {
        let point = MipPoint::from_pyramid(pyramid.clone(), measure);
        let bilinear = MipBilinear::from_pyramid(pyramid.clone(), measure);
        let trilinear = Trilinear::from_pyramid(pyramid.clone(), measure);
        for (k, s) in [1.0, 2.0, 4.0, 8.0, 16.0].into_iter().enumerate() {
            let affine = scale(s, s);
            // Also as a homography, offset so that lookups wrap around the texture.
            let homography =
                Homography::from_rows([[s, 0.0, 1000.3], [0.0, s, -77.7], [0.0, 0.0, 1.0]]).unwrap();
            for (what, out) in [
                ("mip-point", render(&point, &affine, 48, 40)),
                ("mip-bilinear", render(&bilinear, &affine, 48, 40)),
                ("trilinear", render(&trilinear, &affine, 48, 40)),
                ("mip-point h", render(&point, &homography, 48, 40)),
                ("mip-bilinear h", render(&bilinear, &homography, 48, 40)),
                ("trilinear h", render(&trilinear, &homography, 48, 40)),
            ] {
                assert_uniform(&out, level_colour(k), &format!("{what} {measure} at scale {s}"));
            }
        }
        // Past the coarsest level (1×1, level 8): that level.
        let out = render(&trilinear, &scale(5000.0, 5000.0), 8, 8);
        assert_uniform(&out, level_colour(8), &format!("trilinear {measure} past the top"));
    }
}

#[test]
fn level_choice_between_levels_and_on_anisotropic_footprints() {
    let pyramid = std::sync::Arc::new(painted_pyramid());
    // λ = 1.5: trilinear is the even blend of levels 1 and 2 (f from the polynomial log2,
    // within 2e-5), the nearest-level filters round half up to level 2.
    let s = 2f64.powf(1.5);
    let out =
        render(&Trilinear::from_pyramid(pyramid.clone(), LevelMeasure::LongestSide), &scale(s, s), 16, 16);
    let want = (level_colour(1) + level_colour(2)) * 0.5;
    for t in out.texels() {
        assert!((*t - want).abs().max_element() < 1e-5, "{t} vs {want}");
    }
    // s is irrational in f32, so λ is 1.5 only to within rounding: either neighbour is nearest.
    let out = render(
        &MipPoint::from_pyramid(pyramid.clone(), LevelMeasure::LongestSide),
        &scale(s * 1.001, s * 1.001),
        8,
        8,
    );
    assert_uniform(&out, level_colour(2), "mip-point at λ just above 1.5");
    // A 4:1 footprint: average diameter 2.5 (λ 1.32 → 1), area 2 (→ 1), longest side and
    // major axis 4 (→ 2).
    let aniso = scale(4.0, 1.0);
    for (measure, level) in [
        (LevelMeasure::AverageDiameter, 1),
        (LevelMeasure::Area, 1),
        (LevelMeasure::LongestSide, 2),
        (LevelMeasure::MajorAxis, 2),
        (LevelMeasure::PixelQuad, 2),
    ] {
        let out = render(&MipBilinear::from_pyramid(pyramid.clone(), measure), &aniso, 16, 16);
        assert_uniform(&out, level_colour(level), &format!("mip-bilinear {measure} on 4:1"));
    }
}

#[test]
fn ripmap_level_choice_follows_u_and_v_separately() {
    // Level (a, b) painted colour 16·b + a (exactly representable after /256).
    let (w, h) = (128u32, 64u32);
    let (lu, lv) = RipMap::level_counts(w, h);
    let colour = |a: usize, b: usize| Vec4::new(a as f32 / 8.0, b as f32 / 8.0, 0.25, 1.0);
    let levels = (0..lu * lv)
        .map(|k| {
            let (a, b) = (k % lu, k / lu);
            let (lw, lh) = RipMap::level_size(w, h, a, b);
            Image::new(lw, lh, colour(a, b)).unwrap()
        })
        .collect();
    let rip = std::sync::Arc::new(RipMap::from_levels(levels, WrapMode::uniform(Wrap::Repeat)).unwrap());
    for extent in RipExtent::ALL {
        let filter = RipMapFilter::from_ripmap(rip.clone(), extent);
        for (su, sv, a, b) in
            [(1.0, 1.0, 0, 0), (2.0, 8.0, 1, 3), (16.0, 1.0, 4, 0), (1.0, 32.0, 0, 5), (4.0, 2.0, 2, 1)]
        {
            let out = render(&filter, &scale(su, sv), 24, 20);
            assert_uniform(&out, colour(a, b), &format!("ripmap {extent} at ({su}, {sv})"));
        }
        // Past the coarsest levels along both axes: level (6, 5), 1×1.
        let out = render(&filter, &scale(1e4, 1e4), 4, 4);
        assert_uniform(&out, colour(lu - 1, lv - 1), &format!("ripmap {extent} past the top"));
    }
}

#[test]
fn extreme_minification_of_a_repeating_texture_gives_its_mean() {
    for (w, h) in [(64, 48), (37, 23)] {
        let img = noise_image(w, h, 5);
        let mean = img.mean();
        let tex = Texture::new(img, WrapMode::uniform(Wrap::Repeat));
        for (name, out) in render_all(&tex, PyramidKernel::Box, &scale(1e5, 1e5), 8, 8) {
            // The box preserves the mean exactly but for rounding (weights of 1/2, 1/3, …
            // over 6 levels; measured 6e-8): 1e-6.
            for t in out.texels() {
                assert!((*t - mean).abs().max_element() < 1e-6, "{name} {w}×{h}: {t} vs {mean}");
            }
        }
        // Lanczos only approximately: the sampled kernel on odd sizes and the clamping of
        // negative ringing each move the mean a little (measured below 1e-4 on noise).
        for (name, out) in render_all(&tex, PyramidKernel::Lanczos3, &scale(1e5, 1e5), 8, 8) {
            for t in out.texels() {
                assert!((*t - mean).abs().max_element() < 5e-4, "lanczos {name} {w}×{h}: {t} vs {mean}");
            }
        }
    }
}

#[test]
fn magnification_and_one_to_one_match_bilinear_on_level_0() {
    // Identity and 2× magnification: every pyramid filter but mip-point is bilinear on level 0,
    // to within one rounding of the lerps (texel-centre ties may pick the left neighbour at
    // weight 1); mip-point is the nearest texel. Repeat and mirror coordinates are first moved
    // by whole periods, which rounds u + W for −W < u < 0: half an ulp of 40 (2e-6 texels),
    // times texel differences below 1, on top of the lerps' rounding.
    let img = noise_image(40, 30, 6);
    for wrap in Wrap::ALL {
        let tex = Texture::new(img.clone(), WrapMode::uniform(wrap).with_border(Vec4::splat(0.25)));
        for mapping in [scale(1.0, 1.0), Affine::from_rows([[0.5, 0.0, -3.3], [0.0, 0.5, 2.1]]).unwrap()] {
            let want = render(&texmap::filter::Bilinear::new(&tex), &mapping, 50, 40);
            let nearest = render(&texmap::filter::Point::new(&tex), &mapping, 50, 40);
            for (name, out) in render_all(&tex, PyramidKernel::Box, &mapping, 50, 40) {
                let reference = if name == "mip-point" { &nearest } else { &want };
                let tolerance = match wrap {
                    Wrap::Repeat | Wrap::Mirror => 4e-6,
                    Wrap::Clamp | Wrap::Border => 2.0 * f32::EPSILON,
                };
                for (t, r) in out.texels().iter().zip(reference.texels()) {
                    assert!((*t - *r).abs().max_element() <= tolerance, "{name} {wrap}: {t} vs {r}");
                }
            }
        }
    }
}

#[test]
fn output_is_identical_for_one_and_two_threads() {
    let img = noise_image(96, 80, 7);
    let tex = Texture::new(img, WrapMode::uniform(Wrap::Mirror));
    let quad = [
        glam::DVec2::new(10.0, 5.0),
        glam::DVec2::new(85.0, 20.0),
        glam::DVec2::new(95.0, 70.0),
        glam::DVec2::new(5.0, 60.0),
    ];
    let mapping = Homography::rect_to_quad(glam::DVec2::ZERO, glam::DVec2::new(96.0, 80.0), quad)
        .unwrap()
        .inverse()
        .unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let pyramids = PyramidKernel::ALL.map(|k| build(&tex, k));
            let rip = RipMap::build(&tex, &PyramidOptions { kernel: PyramidKernel::Lanczos3 }, no_progress())
                .unwrap();
            let images: Vec<Image> = PyramidKernel::ALL
                .into_iter()
                .flat_map(|k| render_all(&tex, k, &mapping, 120, 100))
                .map(|(_, image)| image)
                .collect();
            (pyramids, rip, images)
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.0 == two.0, "pyramids differ");
    assert!(one.1 == two.1, "rip-maps differ");
    assert!(one.2 == two.2, "renders differ");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]

    /// With the box kernel every level is a convex combination of texels, and every lookup a
    /// convex combination of level texels (lerp weights in [0, 1]): for any image, wrap and
    /// well-conditioned homography, the output stays inside the texels' (and border's) range.
    #[test]
    fn box_pyramid_filters_stay_within_the_texture_range(
        img in common::image_strategy(),
        wrap in proptest::sample::select(Wrap::ALL.to_vec()),
        mapping in common::homography_strategy(),
    ) {
        let border = Vec4::splat(0.5);
        let lo = img.texels().iter().fold(border, |a, t| a.min(*t));
        let hi = img.texels().iter().fold(border, |a, t| a.max(*t));
        let tex = Texture::new(img, WrapMode::uniform(wrap).with_border(border));
        for (name, out) in render_all(&tex, PyramidKernel::Box, &mapping, 24, 24) {
            for t in out.texels() {
                // Rounding of the weighted sums: 1e-6 beyond the range.
                proptest::prop_assert!(
                    t.is_finite() && t.cmpge(lo - 1e-6).all() && t.cmple(hi + 1e-6).all(),
                    "{} {}: {} outside [{}, {}]", name, wrap, t, lo, hi
                );
            }
        }
    }
}
