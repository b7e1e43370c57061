//! The `supersample` filter: constants for every pattern, kernel and wrap; exact
//! reproduction at one sample; the pixel filter's weights against a direct evaluation; the
//! border colour past the horizon; convergence with the sample rate; jitter turning coherent
//! aliasing into noise; adaptive sampling spending its samples where the variance is, within
//! its bound; costs; thread-count independence.

mod common;

use common::noise_image;
use glam::Vec4;
use texmap::filter::{AnyFilter, Filter, FilterKind, FilterOptions, Pixel, Supersample, SupersampleOptions};
use texmap::kernel::Kernel;
use texmap::mapping::{Affine, Homography, Mapping};
use texmap::prefilter::no_progress;
use texmap::scan::{self, Target};
use texmap::scene::{self, GroundPlane};
use texmap::{CountingProbe, Image, NoProbe, Texture, Wrap, WrapMode};

fn options(pattern: &str, n: u32) -> SupersampleOptions {
    SupersampleOptions { pattern: pattern.parse().unwrap(), n, ..SupersampleOptions::default() }
}

fn build<'t>(texture: &'t Texture, options: &SupersampleOptions) -> AnyFilter<'t> {
    let all = FilterOptions { supersample: *options, ..FilterOptions::default() };
    FilterKind::Supersample.build_with(texture, &all, no_progress()).unwrap()
}

fn render(texture: &Texture, options: &SupersampleOptions, mapping: &impl Mapping, w: u32, h: u32) -> Image {
    let target = Target::new(w, h).with_border(texture.wrap().border);
    scan::warp(&build(texture, options), mapping, &target).unwrap()
}

/// A ground plane in perspective seen on a `width × height` screen.
fn plane(width: u32, height: u32, horizon: f64, scale: f64, rotation_degrees: f64) -> Homography {
    GroundPlane {
        width,
        height,
        horizon,
        texels_per_pixel_at_bottom: scale,
        rotation_degrees,
        look_at: [100.0, 80.0],
    }
    .texture_from_screen()
    .unwrap()
}

#[test]
fn constant_in_constant_out_for_every_pattern_kernel_and_wrap() {
    let c = Vec4::new(0.2, 0.45, 0.7, 0.8);
    // The horizon is on screen: points past it take the border, equal to the constant here.
    let perspective = plane(24, 20, 0.3, 2.0, 20.0);
    for wrap in Wrap::ALL {
        let tex = Texture::new(Image::new(23, 17, c).unwrap(), WrapMode::uniform(wrap).with_border(c));
        for pattern in ["uniform", "jittered", "adaptive"] {
            for kernel in Kernel::ALL {
                for n in [1, 3] {
                    let o = SupersampleOptions { kernel, ..options(pattern, n) };
                    for image in
                        [render(&tex, &o, &perspective, 24, 20), render(&tex, &o, &Affine::IDENTITY, 9, 7)]
                    {
                        for t in image.texels() {
                            // Bilinear weighted sums of equal texels are within 3 ulp; the weighted
                            // mean is formed in f64 and keeps it (also for signed kernels).
                            assert!(
                                (*t - c).abs().max_element() < 1e-6,
                                "{wrap} {pattern} {kernel} n={n}: {t}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn identity_with_one_uniform_sample_reproduces_the_image() {
    let img = noise_image(37, 23, 8);
    for wrap in Wrap::ALL {
        let tex = Texture::new(img.clone(), WrapMode::uniform(wrap));
        for kernel in Kernel::ALL {
            let o = SupersampleOptions { kernel, ..options("uniform", 1) };
            let out = render(&tex, &o, &Affine::IDENTITY, 37, 23);
            assert_eq!(out.texels(), img.texels(), "{wrap} {kernel}");
        }
    }
}

/// Bilinear interpolation of `img` at `(u, v)` (texel centres at +0.5), clamped at the edges:
/// written plainly, in f64.
fn bilinear_clamped(img: &Image, u: f64, v: f64) -> Vec4 {
    let (x, y) = (u - 0.5, v - 0.5);
    let (i, j) = (x.floor(), y.floor());
    let (a, b) = ((x - i) as f32, (y - j) as f32);
    let at = |i: f64, j: f64| {
        img.get(
            (i as i64).clamp(0, i64::from(img.width()) - 1) as u32,
            (j as i64).clamp(0, i64::from(img.height()) - 1) as u32,
        )
    };
    (at(i, j) * (1.0 - a) + at(i + 1.0, j) * a) * (1.0 - b)
        + (at(i, j + 1.0) * (1.0 - a) + at(i + 1.0, j + 1.0) * a) * b
}

#[test]
fn uniform_samples_are_weighted_by_the_separable_pixel_filter() {
    let img = noise_image(40, 30, 4);
    let tex = Texture::new(img.clone(), WrapMode::uniform(Wrap::Clamp));
    // A rotated, scaled affine map, so samples land between texels.
    let affine = Affine::from_rows([[0.9, 0.35, 3.2], [-0.3, 1.1, 6.7]]).unwrap();
    for (kernel, n) in [
        (Kernel::Triangle, 4u32),
        (Kernel::BSpline, 5),
        (Kernel::Gaussian { alpha: 2.0 }, 3),
        (Kernel::MITCHELL, 6),
    ] {
        let f = Supersample::new(&tex, &SupersampleOptions { kernel, ..options("uniform", n) }).unwrap();
        let r = kernel.radius();
        for (x, y) in [(3u32, 4u32), (10, 12), (17, 9)] {
            let pixel = Pixel { x, y, mapping: &affine };
            let fp = affine.footprint(f64::from(x) + 0.5, f64::from(y) + 0.5).unwrap();
            let got = f.sample(&fp, &pixel, &mut NoProbe);
            // Cell centres of the n × n grid over [−R, R]², weights k(dx)·k(dy), normalized.
            let (mut sum, mut total) = (Vec4::ZERO, 0.0);
            for j in 0..n {
                for i in 0..n {
                    let dx = -r + (f64::from(i) + 0.5) * 2.0 * r / f64::from(n);
                    let dy = -r + (f64::from(j) + 0.5) * 2.0 * r / f64::from(n);
                    let w = kernel.eval(dx) * kernel.eval(dy);
                    let p = affine.texture_point(f64::from(x) + 0.5 + dx, f64::from(y) + 0.5 + dy).unwrap();
                    sum += bilinear_clamped(&img, p.x, p.y) * w as f32;
                    total += w;
                }
            }
            let want = sum / total as f32;
            // The filter's weights are tabulated within 2e-5 of the kernel (of a peak near 1),
            // which moves a mean of values in [0, 1] by at most a few times that.
            assert!((got - want).abs().max_element() < 1e-4, "{kernel} n={n} ({x},{y}): {got} vs {want}");
        }
    }
}

#[test]
fn points_past_the_horizon_take_the_border_colour() {
    // Horizon at y = 8.4: row 8's centre (8.5) sees the ground, the top two sample rows of a
    // 4 × 4 uniform grid (8.125, 8.375) are past the horizon and take the border.
    let (ground, sky) = (Vec4::new(0.8, 0.6, 0.4, 1.0), Vec4::new(0.0, 0.2, 1.0, 1.0));
    let tex =
        Texture::new(Image::new(16, 16, ground).unwrap(), WrapMode::uniform(Wrap::Repeat).with_border(sky));
    let mapping = plane(24, 20, 8.4 / 20.0, 1.0, 0.0);
    let out = render(&tex, &options("uniform", 4), &mapping, 24, 20);
    for x in 0..24 {
        let t = out.get(x, 8);
        assert!((t - (ground + sky) * 0.5).abs().max_element() < 1e-6, "({x}, 8): {t}");
        assert!((out.get(x, 9) - ground).abs().max_element() < 1e-6);
        assert_eq!(out.get(x, 7), sky, "rows above the horizon are the target's border");
    }
}

/// The minified perspective checkerboard of the convergence test.
fn checker_scene() -> (Texture, Homography) {
    let board = scene::checkerboard(256, 4, Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::ONE).unwrap();
    (Texture::new(board, WrapMode::uniform(Wrap::Repeat)), plane(64, 48, 0.1, 1.5, 30.0))
}

#[test]
fn error_falls_with_the_sample_rate() {
    let (tex, mapping) = checker_scene();
    // The reference: 64 × 64 jittered samples with another seed (independent noise).
    let reference =
        render(&tex, &SupersampleOptions { seed: 99, ..options("jittered", 64) }, &mapping, 64, 48);
    for pattern in ["jittered", "uniform"] {
        let errors: Vec<f64> = [1, 2, 4, 8, 16]
            .into_iter()
            .map(|n| common::rmse(&render(&tex, &options(pattern, n), &mapping, 64, 48), &reference))
            .collect();
        println!("{pattern}: RMSE against 64×64 jittered at n = 1, 2, 4, 8, 16: {errors:.4?}");
        // Each doubling of n must cut the error by at least a quarter (measured: by 2.3× to 2.5×,
        // about n^-1.2; the allowance covers the noise of 3072 pixels and of the reference,
        // whose own error is ~1/4 of n = 16's)...
        for k in 1..errors.len() {
            assert!(errors[k] < 0.75 * errors[k - 1], "{pattern}: {errors:?}");
        }
        // ...and 256 samples must beat 1 by a wide margin (measured: 29× to 34×).
        assert!(errors[4] < 0.1 * errors[0], "{pattern}: {errors:?}");
    }
}

/// Root mean square over `block × block` tiles of the mean difference: the low-frequency part
/// of the error.
fn block_mean_rmse(a: &Image, b: &Image, block: u32) -> f64 {
    let (mut sum, mut count) = (0.0, 0);
    for by in 0..a.height() / block {
        for bx in 0..a.width() / block {
            let mut d = 0.0;
            for y in by * block..(by + 1) * block {
                for x in bx * block..(bx + 1) * block {
                    d += f64::from(a.get(x, y).x - b.get(x, y).x);
                }
            }
            let mean = d / f64::from(block * block);
            sum += mean * mean;
            count += 1;
        }
    }
    (sum / f64::from(count)).sqrt()
}

#[test]
fn jitter_turns_coherent_aliasing_into_noise() {
    // A 2-texel checkerboard (period 4 texels) minified 8.2×: 2 × 2 samples per pixel are
    // 4.1 texels apart, a hair over the period, so a uniform grid sees nearly the same phase in
    // neighbouring pixels and draws slow moiré bands 40 pixels wide; far beyond 2 × Nyquist.
    let board = scene::checkerboard(64, 2, Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::ONE).unwrap();
    let tex = Texture::new(board, WrapMode::uniform(Wrap::Repeat));
    let affine = Affine::from_rows([[8.2, 0.0, 0.3], [0.0, 8.2, 0.7]]).unwrap();
    let reference = render(&tex, &options("jittered", 32), &affine, 80, 80);
    let uniform = render(&tex, &options("uniform", 2), &affine, 80, 80);
    let jittered = render(&tex, &options("jittered", 2), &affine, 80, 80);
    let (pu, pj) = (common::rmse(&uniform, &reference), common::rmse(&jittered, &reference));
    let (bu, bj) = (block_mean_rmse(&uniform, &reference, 8), block_mean_rmse(&jittered, &reference, 8));
    println!("per-pixel RMSE: uniform {pu:.4}, jittered {pj:.4}; 8×8 block means: uniform {bu:.4}, jittered {bj:.4}");
    // Uniform: the error is coherent, so averaging 8 × 8 pixels leaves much of it (measured
    // 57%; white noise would keep 1/8).
    assert!(bu > 0.4 * pu, "uniform {bu} of {pu}");
    // Jittered: the error is noise, so the block means shrink towards 1/8 of it (white noise;
    // measured 13%); allow twice that for the reference's own residue and correlation.
    assert!(bj < 0.25 * pj, "jittered {bj} of {pj}");
    // And the low-frequency error, what shows as moiré, is several times smaller with jitter
    // (measured 8.5×).
    assert!(bj < 0.25 * bu, "jittered {bj} vs uniform {bu}");
}

#[test]
fn adaptive_spends_samples_where_the_variance_is_and_never_more_than_allowed() {
    // Left half flat grey, right half a 1-texel checkerboard; minified 4×.
    let grey = Vec4::new(0.5, 0.5, 0.5, 1.0);
    let img = Image::from_fn(128, 64, |i, j| {
        if i < 64 {
            grey
        } else if (i + j) % 2 == 0 {
            Vec4::new(0.0, 0.0, 0.0, 1.0)
        } else {
            Vec4::ONE
        }
    })
    .unwrap();
    let tex = Texture::new(img, WrapMode::uniform(Wrap::Clamp));
    let affine = Affine::from_rows([[4.0, 0.0, 0.0], [0.0, 4.0, 0.0]]).unwrap();
    // 4 × 4 batches, at most 100 samples: 6 whole batches (96 samples, 384 reads).
    let o = SupersampleOptions { threshold: 0.01, max_samples: 100, ..options("adaptive", 4) };
    let f = Supersample::new(&tex, &o).unwrap();
    assert_eq!(f.max_samples_per_lookup(), 96);
    let (mut flat, mut busy) = (Vec::new(), Vec::new());
    for y in 0..16 {
        for x in 0..32 {
            let pixel = Pixel { x, y, mapping: &affine };
            let fp = affine.footprint(f64::from(x) + 0.5, f64::from(y) + 0.5).unwrap();
            let mut probe = CountingProbe::new();
            f.sample(&fp, &pixel, &mut probe);
            let reads = probe.pending_texel_reads();
            assert!(reads <= 4 * 96 && reads.is_multiple_of(64), "({x},{y}): {reads}");
            // Pixel 15 reaches u = 64, where bilinear reconstruction blends into the checks.
            if x <= 14 {
                flat.push(reads);
            } else if x >= 16 {
                busy.push(reads);
            }
        }
    }
    // Flat: the first batch has zero variance and is the only one. Busy: the checks' variance
    // (≈ 0.25 against T² = 1e-4) never allows stopping before the bound.
    assert!(flat.iter().all(|&r| r == 64), "{flat:?}");
    assert!(busy.iter().all(|&r| r == 384), "{busy:?}");
    // A loose threshold stops early on the checks too: 0.25/n ≤ 0.2² after one batch.
    let loose = Supersample::new(&tex, &SupersampleOptions { threshold: 0.2, ..o }).unwrap();
    let pixel = Pixel { x: 20, y: 5, mapping: &affine };
    let fp = affine.footprint(20.5, 5.5).unwrap();
    let mut probe = CountingProbe::new();
    loose.sample(&fp, &pixel, &mut probe);
    assert_eq!(probe.pending_texel_reads(), 64);
}

#[test]
fn texel_reads_are_four_per_sample() {
    let tex = Texture::new(noise_image(64, 64, 1), WrapMode::uniform(Wrap::Repeat));
    let affine = Affine::from_rows([[1.7, 0.4, 5.0], [-0.2, 2.1, 3.0]]).unwrap();
    let target = Target::new(16, 12);
    for (pattern, kernel, extra) in [
        ("uniform", Kernel::Box, 0),
        ("jittered", Kernel::Box, 0),
        ("jittered", Kernel::LANCZOS3, 1),
        ("adaptive", Kernel::Box, 1),
    ] {
        for n in [1u32, 3, 5] {
            let o =
                SupersampleOptions { kernel, threshold: 0.0, max_samples: 2 * n * n, ..options(pattern, n) };
            let (_, probe) = scan::warp_counted(&build(&tex, &o), &affine, &target).unwrap();
            // Adaptive with T = 0 on noise never stops early: its 2 batches, always.
            let samples = if pattern == "adaptive" { 2 * n * n } else { n * n };
            let samples = u64::from(samples);
            assert_eq!(probe.max_texel_reads, 4 * samples, "{pattern} {kernel} n={n}");
            assert_eq!(probe.texel_reads, 4 * samples * probe.lookups);
            // 3 lerps + 1 weight per sample; +1 for signed kernels (|w|) and for adaptive.
            assert_eq!(probe.max_multiplies, (4 + extra) * samples, "{pattern} {kernel} n={n}");
        }
    }
}

#[test]
fn figure5_reads_are_four_per_sample_including_the_horizon_rows() {
    let scene = scene::figure5(1024, 768).unwrap();
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let filter = FilterKind::Supersample.build(&scene.texture).unwrap();
    let (image, probe) = scan::warp_counted(&filter, &scene.mapping, &target).unwrap();
    println!(
        "supersample (jittered 4×4, box): mean {:.3} reads, max {} reads, mean {:.2} multiplies",
        probe.mean_texel_reads(),
        probe.max_texel_reads,
        probe.mean_multiplies()
    );
    // The horizon is the edge between rows 95 and 96, so every sample of a pixel below it has
    // a pre-image, also in the horizon rows where footprints are thousands of texels long.
    assert_eq!(probe.max_texel_reads, 64);
    assert_eq!(probe.texel_reads, 64 * probe.lookups);
    assert_eq!(probe.lookups, 1024 * (768 - 96));
    assert!(image.texels().iter().all(|t| t.is_finite()));
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let scene = scene::figure5(200, 150).unwrap();
    for pattern in ["jittered", "adaptive", "uniform"] {
        let o = SupersampleOptions { seed: 5, ..options(pattern, 3) };
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| render(&scene.texture, &o, &scene.mapping, 200, 150))
        };
        assert_eq!(run(1).texels(), run(3).texels(), "{pattern}");
    }
    // The seed changes the jitter (and only the jitter).
    let a = render(
        &scene.texture,
        &SupersampleOptions { seed: 1, ..options("jittered", 2) },
        &scene.mapping,
        64,
        48,
    );
    let b = render(
        &scene.texture,
        &SupersampleOptions { seed: 2, ..options("jittered", 2) },
        &scene.mapping,
        64,
        48,
    );
    assert_ne!(a.texels(), b.texels());
}

#[test]
fn invalid_options_are_refused_by_name() {
    let tex = Texture::new(noise_image(4, 4, 1), WrapMode::uniform(Wrap::Repeat));
    for (o, name) in [
        (options("uniform", 0), "n:"),
        (options("uniform", 65), "n:"),
        (SupersampleOptions { max_samples: 15, ..options("adaptive", 4) }, "max_samples:"),
        (SupersampleOptions { threshold: f32::INFINITY, ..options("adaptive", 4) }, "threshold:"),
        (
            SupersampleOptions { kernel: Kernel::Gaussian { alpha: -1.0 }, ..options("jittered", 4) },
            "kernel:",
        ),
    ] {
        let err = Supersample::new(&tex, &o).unwrap_err().to_string();
        assert!(err.starts_with(name), "{err}");
    }
    assert_eq!(
        Supersample::new(&tex, &SupersampleOptions::default()).unwrap().structure_bytes(),
        tex.image().memory_bytes()
    );
}
