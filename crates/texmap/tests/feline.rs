//! The `feline` filter: constants, the isotropic case against trilinear (the crate's and an
//! independent evaluation), the probe count and its cost bound (synthetic footprints and the
//! figure-5 scene with its horizon rows), totality, and less blur than trilinear on a rotated
//! anisotropic minification measured against a supersampled reference.

mod common;

use std::f32::consts::FRAC_PI_4;

use common::noise_image;
use glam::Vec4;
use texmap::filter::{
    Feline, FelineOptions, Filter, FilterKind, FilterOptions, Pixel, SupersampleOptions, Trilinear,
    TrilinearOptions,
};
use texmap::mapping::Affine;
use texmap::prefilter::{no_progress, Pyramid, PyramidOptions};
use texmap::scan::{self, Target};
use texmap::{scene, CountingProbe, Footprint, Image, NoProbe, Texture, Wrap, WrapMode};

/// splitmix64 in [0, 1).
fn rng(seed: u64) -> impl FnMut() -> f32 {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// A footprint at `(u, v)` with Jacobian `R(θ)·diag(major, minor)`: semi-axes `major`, `minor`.
fn ellipse_footprint(u: f32, v: f32, major: f32, minor: f32, theta: f32) -> Footprint {
    let (s, c) = theta.sin_cos();
    Footprint { u, v, du_dx: c * major, dv_dx: s * major, du_dy: -s * minor, dv_dy: c * minor }
}

/// Random footprints: positions anywhere (also far outside the texture), semi-axes from 1/8
/// to 4096 texels, anisotropy up to 100, any orientation; plus degenerate and extreme ones.
fn footprints(seed: u64, count: usize) -> Vec<Footprint> {
    let mut next = rng(seed);
    let mut out: Vec<Footprint> = (0..count)
        .map(|_| {
            let minor = 2f32.powf(next() * 15.0 - 3.0);
            let major = minor * (1.0 + 99.0 * next() * next());
            let (u, v) = ((next() - 0.5) * 4000.0, (next() - 0.5) * 4000.0);
            ellipse_footprint(u, v, major, minor, next() * 7.0)
        })
        .collect();
    let z = Footprint { u: 5.0, v: 5.0, du_dx: 0.0, dv_dx: 0.0, du_dy: 0.0, dv_dy: 0.0 };
    out.extend([
        z,
        Footprint { du_dx: 3.0, ..z },
        Footprint { du_dx: 1e30, dv_dy: 1e-30, ..z },
        Footprint { du_dx: f32::MAX, dv_dx: f32::MAX, du_dy: f32::MAX, dv_dy: f32::MAX, ..z },
        Footprint { du_dx: f32::INFINITY, dv_dy: 1.0, ..z },
        Footprint { du_dx: f32::NAN, dv_dy: 1.0, ..z },
        Footprint { u: f32::NAN, du_dx: 2.0, dv_dy: 1.0, ..z },
        Footprint { u: 1e12, v: -1e12, du_dx: 40.0, dv_dy: 1.0, ..z },
    ]);
    out
}

fn feline(texture: &Texture, options: &FelineOptions) -> Feline {
    Feline::new(texture, options).expect("valid options")
}

#[test]
fn constant_in_constant_out_for_every_wrap_and_footprint() {
    let c = Vec4::new(0.3, 0.55, 0.8, 0.9);
    let mapping = Affine::IDENTITY;
    let pixel = Pixel { x: 0, y: 0, mapping: &mapping };
    for wrap in Wrap::ALL {
        // The border equals the constant, so border texels keep it constant too.
        let tex = Texture::new(Image::new(37, 20, c).unwrap(), WrapMode::uniform(wrap).with_border(c));
        for max_probes in [1, 5, 16, 64] {
            let f = feline(&tex, &FelineOptions { max_probes, ..FelineOptions::default() });
            for fp in footprints(7, 400) {
                let got = f.sample(&fp, &pixel, &mut NoProbe);
                // Weights normalized in f32 (≤ 64 terms: ~64 ulp) and bilinear/trilinear lerps of
                // equal values (a few ulp): 1e-5 is ~100 ulp of the largest channel.
                assert!((got - c).abs().max_element() < 1e-5, "{wrap} {max_probes} {fp:?}: {got}");
            }
        }
    }
}

/// Bilinear interpolation of level `l` at level-0 point `(u, v)`, written plainly from the
/// level's texels (clamp wrap).
fn bilinear_reference(pyramid: &Pyramid, l: usize, u: f32, v: f32) -> Vec4 {
    let level = pyramid.level(l).image();
    let (su, sv) = pyramid.scale(l);
    let (x, y) = (f64::from(u * su) - 0.5, f64::from(v * sv) - 0.5);
    let (i, j) = (x.floor(), y.floor());
    let (a, b) = ((x - i) as f32, (y - j) as f32);
    let at = |i: f64, j: f64| {
        let i = (i as i64).clamp(0, i64::from(level.width()) - 1) as u32;
        let j = (j as i64).clamp(0, i64::from(level.height()) - 1) as u32;
        level.get(i, j)
    };
    let top = at(i, j) * (1.0 - a) + at(i + 1.0, j) * a;
    let bottom = at(i, j + 1.0) * (1.0 - a) + at(i + 1.0, j + 1.0) * a;
    top * (1.0 - b) + bottom * b
}

#[test]
fn isotropic_footprints_take_one_probe_equal_to_trilinear_of_their_radius() {
    let tex = Texture::new(noise_image(256, 192, 3), WrapMode::uniform(Wrap::Clamp));
    let f = feline(&tex, &FelineOptions::default());
    let tri = Trilinear::new(&tex, &TrilinearOptions::default()).unwrap();
    let pyramid = f.pyramid().clone();
    let top = pyramid.len() - 1;
    let mapping = Affine::IDENTITY;
    let pixel = Pixel { x: 0, y: 0, mapping: &mapping };
    let mut next = rng(11);
    for k in 0..500 {
        let radius = 2f32.powf(next() * 10.0 - 2.0); // 1/4 to 256 texels
        let (u, v) = (20.0 + next() * 216.0, 20.0 + next() * 152.0);
        let fp = ellipse_footprint(u, v, radius, radius, next() * 7.0);
        let layout = f.probe_layout(&fp);
        assert_eq!(layout.count, 1, "{fp:?}");
        assert!((layout.radius / radius - 1.0).abs() < 1e-5, "{layout:?}");

        let mut probe = CountingProbe::new();
        let got = f.sample(&fp, &pixel, &mut probe);
        // The crate's trilinear: its longest side is the radius for a rotated scale.
        let want = tri.sample(&fp, &pixel, &mut NoProbe);
        // The two compute d² in f32 from different formulas (an ulp apart): λ differs by
        // ~1e-7, the value by less than that times the largest texel step (1).
        assert!((got - want).abs().max_element() < 1e-5, "{k}: {got} vs {want}");

        // Independent: λ = log2 radius, lerp between bilinear lookups of ⌊λ⌋ and ⌊λ⌋ + 1.
        let lambda = radius.log2().clamp(0.0, top as f32);
        let l = (lambda.floor() as usize).min(top);
        let frac = lambda - l as f32;
        let fine = bilinear_reference(&pyramid, l, u, v);
        let reference = if frac > 0.0 {
            fine * (1.0 - frac) + bilinear_reference(&pyramid, l + 1, u, v) * frac
        } else {
            fine
        };
        // The filters' log2 is a polynomial within 2e-5, which moves the lerp weight by as much:
        // the value by at most 2e-5 × (coarse − fine) ≤ 2e-5 (texels in [0, 1]).
        assert!((got - reference).abs().max_element() < 5e-5, "{k}: {got} vs {reference}");
        // One probe: 8 reads between levels, 4 on a level (magnification).
        let reads = if radius <= 1.0 { 4 } else { 8 };
        assert!(probe.pending_texel_reads() == reads || (radius > 1.0 && frac == 0.0), "{radius}");
    }
}

#[test]
fn anisotropic_footprints_equal_weighted_trilinear_probes_along_the_major_axis() {
    // The definition written out: N probes at centre + t_i (a − b) dir, t_i evenly spaced in
    // [−1, 1], each trilinear of diameter b, weighted by exp(−α (|t_i|(a − b)/a)²), normalized.
    let tex = Texture::new(noise_image(512, 384, 9), WrapMode::uniform(Wrap::Clamp));
    let mut next = rng(21);
    for alpha in [2.0f32, 0.5, 9.0] {
        let f = feline(&tex, &FelineOptions { alpha, ..FelineOptions::default() });
        let pyramid = f.pyramid().clone();
        let top = pyramid.len() - 1;
        let mapping = Affine::IDENTITY;
        let pixel = Pixel { x: 0, y: 0, mapping: &mapping };
        for k in 0..300 {
            let minor = 2f32.powf(next() * 6.0 - 1.0); // 1/2 to 32 texels
            let major = minor * (1.0 + 11.0 * next()); // anisotropy 1 to 12 (clamped past 8.5)
            let theta = next() * 7.0;
            let (u, v) = (150.0 + next() * 212.0, 120.0 + next() * 144.0);
            let fp = ellipse_footprint(u, v, major, minor, theta);
            let layout = f.probe_layout(&fp);
            let (n, b) = (layout.count as usize, f64::from(layout.radius));
            let (a, (s, c)) = (f64::from(major), f64::from(theta).sin_cos());
            let lambda = b.log2().clamp(0.0, top as f64);
            let l = (lambda.floor() as usize).min(top);
            let frac = (lambda - l as f64) as f32;
            let trilinear = |pu: f64, pv: f64| {
                let fine = bilinear_reference(&pyramid, l, pu as f32, pv as f32);
                if frac > 0.0 {
                    fine * (1.0 - frac) + bilinear_reference(&pyramid, l + 1, pu as f32, pv as f32) * frac
                } else {
                    fine
                }
            };
            let (mut sum, mut total) = (Vec4::ZERO, 0.0f64);
            for i in 0..n {
                let t = if n == 1 { 0.0 } else { (2 * i) as f64 / (n - 1) as f64 - 1.0 };
                let w = (-f64::from(alpha) * (t.abs() * (a - b) / a).powi(2)).exp();
                let (pu, pv) = (f64::from(u) + t * (a - b) * c, f64::from(v) + t * (a - b) * s);
                sum += trilinear(pu, pv) * w as f32;
                total += w;
            }
            let want = sum / total as f32;
            let got = f.sample(&fp, &pixel, &mut NoProbe);
            // The filter's log2 polynomial (2e-5 on the level weight) and f32 positions (probe
            // offsets up to ~400 texels, 3e-5 texels of error, times a texel step ≤ 1).
            assert!(
                (got - want).abs().max_element() < 1e-4,
                "α {alpha} #{k} {fp:?} {layout:?}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn steep_weights_do_not_underflow() {
    // α = 1000 puts the end probes' weights at exp(−1000·0.18) = 0 in f32 for N = 2: the two
    // probes then carry equal weight and the result is their mean, not 0/0.
    let tex = Texture::new(noise_image(64, 64, 4), WrapMode::uniform(Wrap::Repeat));
    let f = feline(&tex, &FelineOptions { alpha: 1000.0, ..FelineOptions::default() });
    let g = feline(&tex, &FelineOptions { alpha: 1e-3, ..FelineOptions::default() });
    let mapping = Affine::IDENTITY;
    let pixel = Pixel { x: 0, y: 0, mapping: &mapping };
    for (major, count) in [(1.7f32, 2u32), (2.0, 3), (6.0, 11), (40.0, 16)] {
        let fp = ellipse_footprint(20.0, 30.0, major, 1.0, 0.4);
        assert_eq!(f.probe_layout(&fp).count, count);
        let got = f.sample(&fp, &pixel, &mut NoProbe);
        assert!(got.is_finite(), "{major}: {got}");
        if count == 2 {
            // Two probes are symmetric: equal weights whatever α, so α = 1000 equals α ≈ 0.
            let flat = g.sample(&fp, &pixel, &mut NoProbe);
            assert!((got - flat).abs().max_element() < 1e-5, "{got} vs {flat}");
        }
    }
}

#[test]
fn cost_is_eight_reads_per_probe_and_bounded() {
    let tex = Texture::new(noise_image(512, 512, 5), WrapMode::uniform(Wrap::Repeat));
    for max_probes in [1, 4, 16, 64] {
        let f = feline(&tex, &FelineOptions { max_probes, ..FelineOptions::default() });
        let mapping = Affine::IDENTITY;
        let pixel = Pixel { x: 0, y: 0, mapping: &mapping };
        let mut seen_max = false;
        for fp in footprints(13, 2000) {
            let layout = f.probe_layout(&fp);
            assert!((1..=max_probes).contains(&layout.count), "{fp:?}: {layout:?}");
            let mut probe = CountingProbe::new();
            f.sample(&fp, &pixel, &mut probe);
            let reads = probe.pending_texel_reads();
            // All probes share a level: 8 reads each between two levels, 4 each on one.
            let n = u64::from(layout.count);
            assert!(reads == 8 * n || reads == 4 * n, "{fp:?}: {reads} reads for {n} probes");
            // Multiplies: 7 or 3 per probe, plus one weight per symmetric pair and the
            // normalization (none for a single probe, which is plain trilinear).
            let (per_probe, weights) =
                (if reads == 8 * n { 7 } else { 3 }, if n == 1 { 0 } else { n / 2 + 1 });
            assert_eq!(probe.pending_multiplies(), per_probe * n + weights, "{fp:?}");
            assert!(reads <= 8 * u64::from(max_probes));
            seen_max |= layout.count == max_probes;
        }
        assert!(seen_max, "some footprint is elongated enough for the clamp");
    }
}

#[test]
fn clamped_footprints_widen_the_minor_axis() {
    let tex = Texture::new(noise_image(64, 64, 1), WrapMode::uniform(Wrap::Repeat));
    let f = feline(&tex, &FelineOptions { max_probes: 8, ..FelineOptions::default() });
    // Anisotropy 20 > (8 + 1)/2: b = 2a/9.
    let layout = f.probe_layout(&ellipse_footprint(0.0, 0.0, 20.0, 1.0, 0.3));
    assert_eq!(layout.count, 8);
    assert!((layout.radius - 40.0 / 9.0).abs() < 1e-5, "{layout:?}");
    assert!((layout.major - 20.0).abs() < 1e-5);
    // Just inside: anisotropy 4 → round(7) = 7 probes of radius b.
    let layout = f.probe_layout(&ellipse_footprint(0.0, 0.0, 4.0, 1.0, 0.3));
    assert_eq!(layout.count, 7);
    assert!((layout.radius - 1.0).abs() < 1e-6);
}

#[test]
fn figure5_reads_are_bounded_including_the_horizon_rows() {
    let scene = scene::figure5(1024, 768).unwrap();
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    for max_probes in [4u32, 16] {
        let options = FilterOptions {
            feline: FelineOptions { max_probes, ..FelineOptions::default() },
            ..FilterOptions::default()
        };
        let filter = FilterKind::Feline.build_with(&scene.texture, &options, no_progress()).unwrap();
        let (image, probe) = scan::warp_counted(&filter, &scene.mapping, &target).unwrap();
        println!(
            "feline max_probes {max_probes}: mean {:.2} reads ({:.2} multiplies), max {} reads",
            probe.mean_texel_reads(),
            probe.mean_multiplies(),
            probe.max_texel_reads
        );
        // Rows just below the horizon have footprints thousands of texels long: the clamp
        // must hold there, and must be reached.
        assert_eq!(probe.max_texel_reads, 8 * u64::from(max_probes));
        assert!(probe.mean_texel_reads() >= 4.0 && probe.mean_texel_reads() < 8.0 * f64::from(max_probes));
        assert!(image.texels().iter().all(|t| t.is_finite()));
        // The horizon rows average to the checkerboard's mean grey (0.5, opaque), not aliases:
        // the first ground row is one probe of level λ ≥ 10 on a 16-texel check (≈ 0.5).
        let horizon_row = (0.125 * 768.0) as u32 + 1;
        for x in (0..1024).step_by(97) {
            let t = image.get(x, horizon_row);
            assert!((t.x - 0.5).abs() < 0.05 && (t.w - 1.0).abs() < 1e-5, "({x}, {horizon_row}): {t}");
        }
    }
}

#[test]
fn rotated_anisotropic_minification_blurs_less_than_trilinear() {
    // A 4-texel checkerboard, minified 6× along 45° and 1× across it. Across, its diagonal
    // fundamental has a period of 5.7 pixels and must survive; along, it is far past Nyquist
    // and must vanish. Trilinear's square of diameter 6 wipes out both (6 texels is most of the
    // 8-texel period); Feline's 11 probes of radius 1 keep the first.
    let board = scene::checkerboard(64, 4, Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::ONE).unwrap();
    let tex = Texture::new(board, WrapMode::uniform(Wrap::Repeat));
    let (s, c) = FRAC_PI_4.sin_cos();
    let (major, minor) = (6.0f64, 1.0f64);
    let (s, c) = (f64::from(s), f64::from(c));
    let affine = Affine::from_rows([[c * major, -s * minor, 3.0], [s * major, c * minor, 7.0]]).unwrap();
    let target = Target::new(96, 96);
    let build =
        |kind: FilterKind, options: &FilterOptions| kind.build_with(&tex, options, no_progress()).unwrap();
    let defaults = FilterOptions::default();
    let reference_options = FilterOptions {
        supersample: SupersampleOptions {
            n: 16,
            pattern: "uniform".parse().unwrap(),
            ..SupersampleOptions::default()
        },
        ..FilterOptions::default()
    };
    let reference =
        scan::warp(&build(FilterKind::Supersample, &reference_options), &affine, &target).unwrap();
    let feline = scan::warp(&build(FilterKind::Feline, &defaults), &affine, &target).unwrap();
    let trilinear = scan::warp(&build(FilterKind::Trilinear, &defaults), &affine, &target).unwrap();
    let (e_feline, e_trilinear) = (common::rmse(&feline, &reference), common::rmse(&trilinear, &reference));
    println!("45° 6:1 checkerboard, RMSE against 16×16 supersampling: feline {e_feline:.4}, trilinear {e_trilinear:.4}");
    // Feline must remove most of trilinear's excess blur, not just a little: half its error.
    assert!(e_feline < 0.5 * e_trilinear, "feline {e_feline} vs trilinear {e_trilinear}");
    // And keep the contrast across the major axis: its standard deviation is at least half the
    // reference's (trilinear keeps almost none).
    let spread = |img: &Image| {
        let n = img.texels().len() as f64;
        let mean = img.texels().iter().map(|t| f64::from(t.x)).sum::<f64>() / n;
        (img.texels().iter().map(|t| (f64::from(t.x) - mean).powi(2)).sum::<f64>() / n).sqrt()
    };
    let (sd_ref, sd_feline, sd_tri) = (spread(&reference), spread(&feline), spread(&trilinear));
    println!("standard deviation: reference {sd_ref:.4}, feline {sd_feline:.4}, trilinear {sd_tri:.4}");
    assert!(sd_feline > 0.5 * sd_ref && sd_tri < 0.5 * sd_feline, "{sd_ref} {sd_feline} {sd_tri}");
}

#[test]
fn shares_a_pyramid_and_reports_its_memory() {
    let tex = Texture::new(noise_image(100, 60, 2), WrapMode::uniform(Wrap::Mirror));
    let pyramid =
        std::sync::Arc::new(Pyramid::build(&tex, &PyramidOptions::default(), no_progress()).unwrap());
    let f = Feline::from_pyramid(pyramid.clone(), &FelineOptions::default()).unwrap();
    assert_eq!(f.structure_bytes(), pyramid.memory_bytes());
    assert!(
        Feline::from_pyramid(pyramid, &FelineOptions { max_probes: 0, ..FelineOptions::default() }).is_err()
    );
    let err = Feline::new(&tex, &FelineOptions { alpha: -1.0, ..FelineOptions::default() }).unwrap_err();
    assert!(err.to_string().starts_with("alpha:"), "{err}");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let scene = scene::figure5(200, 150).unwrap();
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let filter = FilterKind::Feline.build(&scene.texture).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| scan::warp(&filter, &scene.mapping, &target).unwrap())
    };
    assert_eq!(run(1).texels(), run(3).texels());
}
