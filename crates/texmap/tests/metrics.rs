//! The quality metrics (issue #5): PSNR, SSIM and FLIP at their fixed points and under known
//! distortions, region selection and errors, and the spectral blur/aliasing split on
//! Gaussian blur, a foreign high-frequency pattern and a point-sampled zone plate.

mod common;

use common::noise_image;
use glam::Vec4;
use texmap::metrics::{self, Region};
use texmap::Image;

/// Grey `v` (opaque).
fn grey(v: f32) -> Vec4 {
    Vec4::new(v, v, v, 1.0)
}

/// `image` with `f` applied to each texel.
fn map(image: &Image, f: impl Fn(u32, u32, Vec4) -> Vec4) -> Image {
    Image::from_fn(image.width(), image.height(), |i, j| f(i, j, image.get(i, j))).unwrap()
}

/// The normalised taps of a sampled Gaussian of `sigma` pixels, radius ⌈4σ⌉.
fn gaussian_taps(sigma: f64) -> Vec<f64> {
    let radius = (4.0 * sigma).ceil() as i64;
    let weights: Vec<f64> =
        (-radius..=radius).map(|d| (-(d * d) as f64 / (2.0 * sigma * sigma)).exp()).collect();
    let total: f64 = weights.iter().sum();
    weights.iter().map(|w| w / total).collect()
}

/// `image` blurred by [`gaussian_taps`] in x and y (clamped at the border), RGB only.
fn gaussian_blur(image: &Image, sigma: f64) -> Image {
    let taps = gaussian_taps(sigma);
    let radius = (taps.len() / 2) as i64;
    let (w, h) = (i64::from(image.width()), i64::from(image.height()));
    let pass = |src: &Image, dx: i64, dy: i64| {
        map(src, |i, j, t| {
            let mut sum = [0f64; 3];
            for (k, weight) in taps.iter().enumerate() {
                let d = k as i64 - radius;
                let x = (i64::from(i) + d * dx).clamp(0, w - 1) as u32;
                let y = (i64::from(j) + d * dy).clamp(0, h - 1) as u32;
                let s = src.get(x, y);
                for (a, c) in sum.iter_mut().zip([s.x, s.y, s.z]) {
                    *a += weight * f64::from(c);
                }
            }
            Vec4::new(sum[0] as f32, sum[1] as f32, sum[2] as f32, t.w)
        })
    };
    pass(&pass(image, 1, 0), 0, 1)
}

/// The mean over radial band `b` of the 2-D response `H(fx)·H(fy)` of [`gaussian_blur`]
/// (what the band gain of a white-noise reference estimates).
fn band_response(sigma: f64, b: usize) -> f64 {
    let taps = gaussian_taps(sigma);
    let radius = (taps.len() / 2) as f64;
    let h = |f: f64| -> f64 {
        taps.iter()
            .enumerate()
            .map(|(k, w)| w * (2.0 * std::f64::consts::PI * f * (k as f64 - radius)).cos())
            .sum()
    };
    // Area-weighted samples of the annulus: 16 radii × 128 angles.
    let (mut sum, mut weight) = (0.0, 0.0);
    for a in 0..16 {
        let f = (b as f64 + (a as f64 + 0.5) / 16.0) * metrics::BAND_WIDTH;
        for t in 0..128 {
            let theta = std::f64::consts::TAU * (t as f64 + 0.5) / 128.0;
            sum += f * h(f * theta.cos()) * h(f * theta.sin());
            weight += f;
        }
    }
    sum / weight
}

/// A smooth opaque test picture in [0.2, 0.8]: a gradient plus blurred noise.
fn smooth_picture(width: u32, height: u32) -> Image {
    let noise = gaussian_blur(&noise_image(width, height, 7), 2.0);
    map(&noise, |i, j, t| {
        let ramp = 0.3 * (i + j) as f32 / (width + height) as f32;
        let c = |v: f32| 0.2 + ramp + 0.3 * v;
        Vec4::new(c(t.x), c(t.y), c(t.z), 1.0)
    })
}

// ---- PSNR -------------------------------------------------------------------------------

#[test]
fn psnr_of_an_image_against_itself_is_infinite() {
    let image = noise_image(33, 17, 1);
    assert_eq!(metrics::psnr(&image, &image, Region::whole(&image)).unwrap(), f64::INFINITY);
    // Alpha is ignored: a different alpha alone changes nothing.
    let other_alpha = map(&image, |_, _, t| Vec4::new(t.x, t.y, t.z, 0.25));
    assert_eq!(metrics::psnr(&other_alpha, &image, Region::whole(&image)).unwrap(), f64::INFINITY);
}

#[test]
fn psnr_of_a_constant_shift_is_minus_20_log10_of_it() {
    // Texels on a 1/256 grid and dyadic shifts: every sum and difference is exact in f32, so
    // the only error is f64 rounding in the MSE and log10 (far below the 1e-9 dB asked).
    let image = map(&noise_image(40, 30, 2), |_, _, t| (t * 256.0).floor() / 256.0);
    for d in [1.0 / 64.0, 1.0 / 8.0, 0.5, 2.0] {
        let shifted = map(&image, |_, _, t| t + Vec4::new(d, d, d, 0.0));
        let expected = -20.0 * f64::from(d).log10();
        let got = metrics::psnr(&shifted, &image, Region::whole(&image)).unwrap();
        assert!((got - expected).abs() < 1e-9, "shift {d}: {got} dB, expected {expected}");
        // Symmetric in test and reference.
        let back = metrics::psnr(&image, &shifted, Region::whole(&image)).unwrap();
        assert!((back - expected).abs() < 1e-9);
    }
}

// ---- SSIM -------------------------------------------------------------------------------

#[test]
fn ssim_of_an_image_against_itself_is_exactly_one() {
    // Out-of-range values too (they are clamped before encoding); a 3×2 image is all border.
    for image in [
        noise_image(64, 48, 3),
        map(&noise_image(20, 20, 4), |_, _, t| t * 3.0 - Vec4::splat(1.0)),
        noise_image(3, 2, 5),
    ] {
        assert_eq!(metrics::ssim(&image, &image, Region::whole(&image)).unwrap(), 1.0);
        assert_eq!(metrics::ssim(&image, &image, Region::top_half(&image)).unwrap(), 1.0);
    }
}

/// SSIM the slow way: per pixel and channel, the clipped 11×11 Gaussian window's moments in
/// f64 on exactly sRGB-encoded values.
fn ssim_direct(test: &Image, reference: &Image) -> f64 {
    let g: Vec<f64> = (-5..=5).map(|d: i32| (-f64::from(d * d) / 4.5).exp()).collect();
    let (w, h) = (test.width() as i64, test.height() as i64);
    let enc = |v: f32| f64::from(texmap::color::linear_to_srgb(v.clamp(0.0, 1.0)));
    let mut total = 0.0;
    for j in 0..h {
        for i in 0..w {
            for c in 0..3 {
                let (mut sw, mut mx, mut my, mut xx, mut yy, mut xy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
                for dy in -5..=5i64 {
                    for dx in -5..=5i64 {
                        let (x, y) = (i + dx, j + dy);
                        if x < 0 || y < 0 || x >= w || y >= h {
                            continue;
                        }
                        let weight = g[(dx + 5) as usize] * g[(dy + 5) as usize];
                        let a = enc(test.get(x as u32, y as u32)[c]);
                        let b = enc(reference.get(x as u32, y as u32)[c]);
                        sw += weight;
                        (mx, my) = (mx + weight * a, my + weight * b);
                        (xx, yy, xy) = (xx + weight * a * a, yy + weight * b * b, xy + weight * a * b);
                    }
                }
                let (mx, my, xx, yy, xy) = (mx / sw, my / sw, xx / sw, yy / sw, xy / sw);
                let (vx, vy, cxy) = (xx - mx * mx, yy - my * my, xy - mx * my);
                let (c1, c2) = (1e-4, 9e-4);
                total +=
                    (2.0 * mx * my + c1) * (2.0 * cxy + c2) / ((mx * mx + my * my + c1) * (vx + vy + c2));
            }
        }
    }
    total / (3 * w * h) as f64
}

#[test]
fn ssim_matches_the_direct_definition() {
    // Several 32-row strips, a width that is not a multiple of anything, and a distortion
    // that leaves SSIM mid-range. 1e-4: the f32 moments and the encoding table (2e-5).
    let reference = smooth_picture(57, 101);
    let noise = noise_image(57, 101, 3);
    let test = map(&reference, |i, j, t| t * 0.8 + (noise.get(i, j) - Vec4::splat(0.5)) * 0.2);
    let fast = metrics::ssim(&test, &reference, Region::whole(&reference)).unwrap();
    let slow = ssim_direct(&test, &reference);
    assert!((fast - slow).abs() < 1e-4, "{fast} vs {slow}");
    assert!(slow > 0.2 && slow < 0.9, "mid-range: {slow}");
}

#[test]
fn ssim_falls_monotonically_with_added_noise() {
    let picture = smooth_picture(96, 64);
    let noise = noise_image(96, 64, 11);
    let mut last = 1.0;
    for amplitude in [0.005, 0.01, 0.03, 0.1, 0.2] {
        // Zero-mean noise of the given amplitude; the picture's range keeps it inside [0, 1].
        let noisy = map(&picture, |i, j, t| {
            let n = noise.get(i, j) - Vec4::splat(0.5);
            Vec4::new(t.x + amplitude * n.x, t.y + amplitude * n.y, t.z + amplitude * n.z, 1.0)
        });
        let s = metrics::ssim(&noisy, &picture, Region::whole(&picture)).unwrap();
        assert!(s < last, "amplitude {amplitude}: SSIM {s} not below {last}");
        last = s;
    }
    assert!(last < 0.9, "strong noise should cost SSIM clearly: {last}");
}

// ---- FLIP -------------------------------------------------------------------------------

#[test]
fn flip_of_an_image_against_itself_is_zero() {
    let image = smooth_picture(80, 60);
    let flip = metrics::flip(&image, &image).unwrap();
    assert_eq!(flip.map().len(), 80 * 60);
    assert_eq!(flip.mean(Region::whole(&image)), 0.0);
    assert_eq!(flip.percentile(Region::whole(&image), 95.0), 0.0);
}

#[test]
fn flip_grows_with_a_shift() {
    let image = smooth_picture(80, 60);
    let mut last = 0.0;
    for d in [0.01, 0.03, 0.1, 0.2] {
        let shifted = map(&image, |_, _, t| t + Vec4::new(d, d, d, 0.0));
        let flip = metrics::flip(&shifted, &image).unwrap();
        let mean = flip.mean(Region::whole(&image));
        assert!(mean > last, "shift {d}: FLIP {mean} not above {last}");
        assert!(flip.map().iter().all(|v| (0.0..=1.0).contains(v)));
        last = mean;
    }
}

#[test]
fn flip_percentiles_interpolate_between_ranks() {
    // A map whose values are known: the error of a left-to-right ramp of shifts is monotone
    // in x, so percentiles order like the mean and stay within [min, max].
    let image = smooth_picture(64, 32);
    let shifted = map(&image, |i, _, t| t + Vec4::new(1.0, 1.0, 1.0, 0.0) * (i as f32 / 200.0));
    let flip = metrics::flip(&shifted, &image).unwrap();
    let whole = Region::whole(&image);
    let (lo, hi) = (flip.percentile(whole, 0.0), flip.percentile(whole, 100.0));
    let values = flip.map();
    assert_eq!(lo, f64::from(values.iter().copied().fold(f32::INFINITY, f32::min)));
    assert_eq!(hi, f64::from(values.iter().copied().fold(0.0, f32::max)));
    let (p50, p95) = (flip.percentile(whole, 50.0), flip.percentile(whole, 95.0));
    assert!(lo <= p50 && p50 <= p95 && p95 <= hi);
    // Out-of-range percentages clamp; an empty region gives NaN.
    assert_eq!(flip.percentile(whole, 250.0), hi);
    assert!(flip.mean(Region { x0: 5, y0: 5, x1: 5, y1: 9 }).is_nan());
    assert!(flip.percentile(whole, f64::NAN).is_nan());
}

// ---- Regions and errors -----------------------------------------------------------------

#[test]
fn regions_select_pixels() {
    let image = smooth_picture(50, 41);
    // Change only rows of the bottom half (rows 21.. of 41; the top half is rows 0..21).
    let changed = map(&image, |_, j, t| if j >= 21 { t * 0.5 } else { t });
    let top = Region::top_half(&image);
    assert_eq!(top, Region { x0: 0, y0: 0, x1: 50, y1: 21 });
    assert_eq!(metrics::psnr(&changed, &image, top).unwrap(), f64::INFINITY);
    assert!(metrics::psnr(&changed, &image, Region::whole(&image)).unwrap().is_finite());
    let q = metrics::quality_regions(&changed, &image, &[Region::whole(&image), top]).unwrap();
    assert_eq!(q[1].psnr_db, f64::INFINITY);
    assert!(q[0].psnr_db.is_finite() && q[0].ssim < 1.0 && q[0].flip_mean > 0.0);
    // quality() is quality_regions() of one region, and the shared SSIM map gives each
    // region's ssim() exactly (the same window sums, added in the same order).
    assert_eq!(metrics::quality(&changed, &image, top).unwrap(), q[1]);
    assert_eq!(q[0].ssim, metrics::ssim(&changed, &image, Region::whole(&image)).unwrap());
    // A region far from the change (SSIM's window reaches 5 rows) sees none of it.
    let far = Region { x0: 0, y0: 0, x1: 50, y1: 15 };
    assert_eq!(metrics::ssim(&changed, &image, far).unwrap(), 1.0);
    // Spectral: zero to the rounding of the combined FFT (as against itself, below).
    let spectral = metrics::spectral(&changed, &image, far).unwrap();
    assert!(spectral.aliasing < 1e-12 && spectral.blur < 1e-12, "{} {}", spectral.aliasing, spectral.blur);
}

#[test]
fn bad_inputs_are_errors_naming_the_argument() {
    let a = noise_image(20, 10, 1);
    let b = noise_image(20, 11, 1);
    let whole = Region::whole(&a);
    let name = |e: texmap::Error| e.to_string().split(':').next().unwrap().to_string();
    assert_eq!(name(metrics::psnr(&a, &b, whole).unwrap_err()), "reference");
    assert_eq!(name(metrics::ssim(&a, &b, whole).unwrap_err()), "reference");
    assert_eq!(name(metrics::flip(&a, &b).unwrap_err()), "reference");
    assert_eq!(name(metrics::spectral(&a, &b, whole).unwrap_err()), "reference");
    assert_eq!(name(metrics::error_map(&a, &b).unwrap_err()), "reference");
    assert_eq!(name(metrics::quality(&a, &b, whole).unwrap_err()), "reference");
    for bad in [
        Region { x0: 3, y0: 0, x1: 3, y1: 10 },
        Region { x0: 0, y0: 4, x1: 20, y1: 2 },
        Region { x0: 0, y0: 0, x1: 21, y1: 10 },
        Region { x0: 0, y0: 0, x1: 20, y1: 11 },
    ] {
        assert_eq!(name(metrics::psnr(&a, &a, bad).unwrap_err()), "region", "{bad}");
        assert_eq!(name(metrics::ssim(&a, &a, bad).unwrap_err()), "region", "{bad}");
        assert_eq!(name(metrics::spectral(&a, &a, bad).unwrap_err()), "region", "{bad}");
        assert_eq!(name(metrics::quality(&a, &a, bad).unwrap_err()), "region", "{bad}");
    }
}

#[test]
fn tiny_and_non_finite_images_give_values_not_panics() {
    let one = Image::new(1, 1, grey(0.5)).unwrap();
    let other = Image::new(1, 1, grey(0.25)).unwrap();
    let q = metrics::quality(&other, &one, Region::whole(&one)).unwrap();
    assert!(q.psnr_db.is_finite() && q.ssim.is_finite() && q.flip_mean.is_finite());
    let s = metrics::spectral(&other, &one, Region::whole(&one)).unwrap();
    assert!(s.aliasing.is_finite() && s.blur.is_finite());
    // NaN texels: FLIP and SSIM encode them as 0; PSNR says NaN rather than a number.
    let nan = Image::new(4, 4, Vec4::new(f32::NAN, 0.5, 0.5, 1.0)).unwrap();
    let fine = Image::new(4, 4, grey(0.5)).unwrap();
    assert!(metrics::psnr(&nan, &fine, Region::whole(&fine)).unwrap().is_nan());
    assert!(metrics::ssim(&nan, &fine, Region::whole(&fine)).unwrap().is_finite());
    assert!(metrics::flip(&nan, &fine).unwrap().mean(Region::whole(&fine)).is_finite());
}

#[test]
fn error_map_is_the_rgb_rms_difference() {
    let a = Image::new(3, 2, Vec4::new(0.5, 0.25, 1.0, 1.0)).unwrap();
    let b = map(&a, |i, _, t| if i == 1 { t + Vec4::new(0.5, -0.25, 0.0, 0.5) } else { t });
    let e = metrics::error_map(&b, &a).unwrap();
    // RMS of (0.5, −0.25, 0): √(0.3125 / 3); alpha ignored. f32 rounding: 1e-7.
    let expected = (0.3125f32 / 3.0).sqrt();
    assert_eq!(e.len(), 6);
    for (k, v) in e.iter().enumerate() {
        let want = if k % 3 == 1 { expected } else { 0.0 };
        assert!((v - want).abs() < 1e-7, "pixel {k}: {v}");
    }
}

// ---- Spectral blur and aliasing ---------------------------------------------------------

#[test]
fn spectral_of_an_image_against_itself_is_zero() {
    // T and R come out of one complex FFT and differ by rounding only; the residual
    // E_T − 2gC + g²E_R cancels to ~1e-16 of the energy, the blur (1 − g)² to ~1e-32.
    let image = noise_image(64, 40, 5);
    let s = metrics::spectral(&image, &image, Region::whole(&image)).unwrap();
    assert!(s.aliasing.abs() < 1e-12 && s.blur.abs() < 1e-12, "{} {}", s.aliasing, s.blur);
    assert!(s.gain.iter().zip(&s.reference_energy).all(|(g, e)| *e == 0.0 || (g - 1.0).abs() < 1e-9));
}

#[test]
fn gaussian_blur_is_blur_not_aliasing() {
    let reference = noise_image(128, 128, 9);
    let mut last = 0.0;
    for sigma in [0.5, 1.0, 2.0] {
        let blurred = gaussian_blur(&reference, sigma);
        let s = metrics::spectral(&blurred, &reference, Region::whole(&reference)).unwrap();
        assert!(s.blur > last, "σ {sigma}: blur {} not above {last}", s.blur);
        assert!(s.aliasing < 0.05 * s.blur, "σ {sigma}: aliasing {} vs blur {}", s.aliasing, s.blur);
        // Inside the inscribed circle the band gains follow the blur's mean response over the
        // band, to 0.03: the gain weighs the response by the noise's random per-frequency energy,
        // and the window smears the spectrum by about 2 bins.
        for (b, g) in s.gain.iter().enumerate().take(16) {
            let expected = band_response(sigma, b);
            assert!((g - expected).abs() < 0.03, "σ {sigma} band {b}: gain {g}, expected {expected}");
        }
        last = s.blur;
    }
}

#[test]
fn a_foreign_pattern_is_aliasing_not_blur() {
    // A reference with almost no energy near 0.5 cycles/pixel, and a pattern at (0.4, 0.3).
    let reference = gaussian_blur(&noise_image(128, 96, 21), 3.0);
    let mut aliasing = Vec::new();
    for amplitude in [0.01f32, 0.03, 0.1] {
        let test = map(&reference, |i, j, t| {
            let phase = 2.0 * std::f32::consts::PI * (0.4 * i as f32 + 0.3 * j as f32);
            t + Vec4::new(1.0, 1.0, 1.0, 0.0) * (amplitude * phase.cos())
        });
        let s = metrics::spectral(&test, &reference, Region::whole(&reference)).unwrap();
        assert!(
            s.blur < 1e-3 && s.blur < 0.01 * s.aliasing,
            "a {amplitude}: blur {} aliasing {}",
            s.blur,
            s.aliasing
        );
        aliasing.push(s.aliasing);
    }
    // Energy grows as the amplitude squared: ×9 and ×100 from the first (10%: the reference's
    // small content in the pattern's band adds cross terms).
    for (k, ratio) in [(1, 9.0), (2, 100.0)] {
        let got = aliasing[k] / aliasing[0];
        assert!((got / ratio - 1.0).abs() < 0.1, "ratio {got}, expected {ratio}");
    }
}

#[test]
fn a_flat_reference_is_normalised_by_the_floor() {
    let flat = Image::new(32, 32, grey(0.5)).unwrap();
    let s = metrics::spectral(&flat, &flat, Region::whole(&flat)).unwrap();
    assert_eq!((s.aliasing, s.blur), (0.0, 0.0));
    // A pattern of RMS 1e-3 (amplitude √2·1e-3, 4 whole periods, so its windowed energy is
    // exactly half the window's times the amplitude²) scores 1, the floor's own size; 1e-3 is
    // the f32 rounding of 0.5 ± 1.4e-3 (6e-8 in 1.4e-3, doubled in the energy, and margin).
    let amplitude = std::f32::consts::SQRT_2 * 1e-3;
    let test = map(&flat, |i, _, t| {
        t + Vec4::new(1.0, 1.0, 1.0, 0.0) * amplitude * (std::f32::consts::FRAC_PI_4 * i as f32).cos()
    });
    let s = metrics::spectral(&test, &flat, Region::whole(&flat)).unwrap();
    assert!((s.aliasing - 1.0).abs() < 1e-3 && s.blur < 1e-20, "{} {}", s.aliasing, s.blur);
}

/// A grey zone plate `½ + ½ cos(k r²)` about the image centre, box-filtered over each pixel by
/// `n × n` samples (n = 1: point sampled at the pixel centre).
fn zone_plate(size: u32, k: f64, n: u32) -> Image {
    let c = f64::from(size) / 2.0;
    Image::from_fn(size, size, |i, j| {
        let mut sum = 0.0;
        for a in 0..n {
            for b in 0..n {
                let x = f64::from(i) + (f64::from(a) + 0.5) / f64::from(n) - c;
                let y = f64::from(j) + (f64::from(b) + 0.5) / f64::from(n) - c;
                sum += 0.5 + 0.5 * (k * (x * x + y * y)).cos();
            }
        }
        grey((sum / f64::from(n * n)) as f32)
    })
    .unwrap()
}

#[test]
fn point_sampling_a_zone_plate_aliases_far_more_than_supersampling() {
    // Local frequency k·r/π cycles/pixel: past Nyquist (0.5) beyond r = 32, where the Hann
    // window still weighs the plate strongly.
    let (size, k) = (192, 0.5 * std::f64::consts::PI / 32.0);
    let reference = zone_plate(size, k, 16);
    let whole = Region::whole(&reference);
    let point = metrics::spectral(&zone_plate(size, k, 1), &reference, whole).unwrap();
    let super4 = metrics::spectral(&zone_plate(size, k, 4), &reference, whole).unwrap();
    assert!(point.aliasing > 10.0 * super4.aliasing, "point {} vs 4×4 {}", point.aliasing, super4.aliasing);
    assert!(point.aliasing > 0.1, "point sampling aliases visibly: {}", point.aliasing);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // Sums are per row (or per fixed strip) in order, and FLIP's strips are exact: 1 and 3
    // threads give the same bits. 200 rows make FLIP cut 3 strips on 3 threads.
    let (test, reference) = (noise_image(150, 200, 1), smooth_picture(150, 200));
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let regions = [Region::whole(&reference), Region::top_half(&reference)];
            let quality = metrics::quality_regions(&test, &reference, &regions).unwrap();
            let spectral = metrics::spectral(&test, &reference, regions[0]).unwrap();
            let flip = metrics::flip(&test, &reference).unwrap();
            (quality, spectral, flip, metrics::error_map(&test, &reference).unwrap())
        })
    };
    let (a, b) = (run(1), run(3));
    assert!(a.0 == b.0, "quality {:?} {:?}", a.0, b.0);
    assert!(a.1 == b.1, "spectral");
    assert!(a.2 == b.2, "flip");
    assert!(a.3 == b.3, "error map");
}
