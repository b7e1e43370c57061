//! The ground-truth references (issue #5): exact on what can be computed by hand, equal to
//! the analytic checkerboard, converged in their budget, deterministic.

use glam::Vec4;

use texmap::filter::FilterKind;
use texmap::mapping::Homography;
use texmap::metrics::{self, Region};
use texmap::reference::{self, analytic, Bilinear, Checker, ReferenceOptions};
use texmap::scan::{self, Target};
use texmap::scene::{self, GroundPlane};
use texmap::{Image, Texture, Wrap, WrapMode};

fn no_progress(_: u32) {}

/// A constant texture gives that constant exactly in both references, under any mapping,
/// including pixels that straddle the horizon (border = the same constant).
#[test]
fn constant_in_constant_out() {
    let c = Vec4::new(0.2, 0.5, 0.7, 1.0);
    let texture =
        Texture::new(Image::new(64, 64, c).unwrap(), WrapMode::uniform(Wrap::Repeat).with_border(c));
    let plane = GroundPlane {
        width: 48,
        height: 32,
        horizon: 0.25,
        texels_per_pixel_at_bottom: 0.7,
        rotation_degrees: 20.0,
        look_at: [10.0, 10.0],
    };
    let h = plane.texture_from_screen().unwrap();
    let refs = reference::render(
        &Bilinear::new(&texture),
        &h,
        48,
        32,
        c,
        &ReferenceOptions::default(),
        &no_progress,
    )
    .unwrap();
    for image in [&refs.box_filter, &refs.gaussian] {
        // f32 sums of up to 4096 equal terms, normalised: a few ulps.
        let worst = image.texels().iter().map(|t| (*t - c).abs().max_element()).fold(0.0, f32::max);
        assert!(worst < 1e-5, "{worst}");
    }
}

/// On a 1:1 identity view of a linear ramp, both pixel filters are symmetric about the pixel
/// centre, so both give the ramp's value at the centre: a half-pixel shift or a lopsided
/// Gaussian would show here.
#[test]
fn identity_view_of_a_ramp_is_the_ramp_at_pixel_centres() {
    let ramp = Image::from_fn(40, 8, |i, _| Vec4::new(i as f32 / 40.0, 0.0, 0.0, 1.0)).unwrap();
    let texture = Texture::new(ramp, WrapMode::uniform(Wrap::Clamp));
    let identity = Homography::from_rows([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).unwrap();
    let refs = reference::render(
        &Bilinear::new(&texture),
        &identity,
        40,
        8,
        Vec4::ZERO,
        &ReferenceOptions::default(),
        &no_progress,
    )
    .unwrap();
    // Away from the clamped ends (2 pixels: the Gaussian reaches 1.5 px, bilinear 0.5 more).
    for x in 3..37 {
        let want = x as f32 / 40.0;
        for image in [&refs.box_filter, &refs.gaussian] {
            let got = image.get(x, 4).x;
            // Jittered sampling of a linear function over symmetric strata: the mean offset of
            // 64 jittered samples has a standard deviation of (1/8)/√12/8 ≈ 0.0045 px, 1.1e-4
            // in value at this slope; 6e-4 is over 5σ. A half-pixel shift would be 0.0125.
            assert!((got - want).abs() < 6e-4, "x {x}: {got} vs {want}");
        }
    }
}

/// The perspective checkerboard of figure 5 (procedural, so exactly computable): the sampled
/// box reference agrees with the exact cell-clipping value wherever the latter is computed,
/// to far better than any filter's error, so the PSNR of a filter against either differs by
/// less than 0.1 dB.
#[test]
fn sampled_and_analytic_checkerboards_agree() {
    let (w, h) = (160, 120);
    let scene = scene::figure5(w, h).unwrap();
    let checker = Checker { check: 16.0, dark: Vec4::new(0.0, 0.0, 0.0, 1.0), light: Vec4::ONE };
    let border = scene.texture.wrap().border;
    let exact = analytic::checkerboard_box(&checker, &scene.mapping, w, h, border, 20_000).unwrap();
    let sampled =
        reference::render(&checker, &scene.mapping, w, h, border, &ReferenceOptions::default(), &no_progress)
            .unwrap()
            .box_filter;
    let exact_pixels = exact.exact.iter().filter(|&&e| e).count();
    // All but the few rows at the horizon (where pixels meet more than 20 000 cells).
    assert!(exact_pixels as f64 > 0.85 * f64::from(w * h), "{exact_pixels}");
    // Compare only the exact pixels: copy the sampled value elsewhere.
    let masked = |img: &Image| {
        Image::from_fn(
            w,
            h,
            |x, y| {
                if exact.exact[(y * w + x) as usize] {
                    img.get(x, y)
                } else {
                    Vec4::ZERO
                }
            },
        )
        .unwrap()
    };
    let (exact_img, sampled_img) = (masked(&exact.image), masked(&sampled));
    let agreement = metrics::psnr(&sampled_img, &exact_img, Region::whole(&exact_img)).unwrap();
    // Hard cell edges converge slowest under jittered sampling; 40 dB is an RMS error of 0.01,
    // a tenth of the best filter's here.
    assert!(agreement > 40.0, "sampled vs analytic: {agreement} dB");
    let target = Target::new(w, h).with_border(border);
    for kind in [FilterKind::Trilinear, FilterKind::EwaMip, FilterKind::Bilinear] {
        let filter = kind.build(&scene.texture).unwrap();
        let image = masked(&scan::warp(&filter, &scene.mapping, &target).unwrap());
        let a = metrics::psnr(&image, &exact_img, Region::whole(&image)).unwrap();
        let b = metrics::psnr(&image, &sampled_img, Region::whole(&image)).unwrap();
        assert!((a - b).abs() < 0.1, "{kind}: {a} dB against the analytic, {b} dB against the sampled");
    }
}

/// Doubling the reference's budget changes a filter's PSNR against it by less than 0.1 dB on
/// every built-in scene (at the `--quick` size the tests run): the reference has converged.
/// Where a filter is within 50 dB of the reference (magnification, where the filter *is* the
/// reconstruction the reference integrates), a tenth of a dB is below the sampling noise of any
/// budget; there the two references must agree to 60 dB (RMS 1e-3) instead.
#[test]
fn doubling_the_budget_changes_psnr_by_less_than_a_tenth_of_a_db() {
    let base = ReferenceOptions::default();
    for name in scene::NAMES {
        let (w, h) = scene::default_size(name, true);
        let scene = scene::builtin(name, w, h).unwrap();
        let border = scene.texture.wrap().border;
        let source = Bilinear::new(&scene.texture);
        let render = |o: &ReferenceOptions| {
            reference::render(&source, &scene.mapping, w, h, border, o, &no_progress).unwrap()
        };
        let (one, two) = (render(&base), render(&base.scaled(2.0)));
        let target = Target::new(w, h).with_border(border);
        for kind in [FilterKind::EwaMip, FilterKind::Trilinear] {
            let filter = kind.build(&scene.texture).unwrap();
            let image = scan::warp(&filter, &scene.mapping, &target).unwrap();
            for (a, b) in [(&one.box_filter, &two.box_filter), (&one.gaussian, &two.gaussian)] {
                let (pa, pb) = (
                    metrics::psnr(&image, a, Region::whole(&image)).unwrap(),
                    metrics::psnr(&image, b, Region::whole(&image)).unwrap(),
                );
                if pa.min(pb) > 50.0 {
                    let agree = metrics::psnr(a, b, Region::whole(a)).unwrap();
                    assert!(agree > 60.0, "{name}: the references differ by {agree} dB");
                } else {
                    assert!((pa - pb).abs() < 0.1, "{name} {kind}: {pa} dB vs {pb} dB at twice the samples");
                }
            }
        }
    }
}

/// The same references for any thread count (samples are seeded per pixel).
#[test]
fn references_do_not_depend_on_the_thread_count() {
    let scene = scene::builtin("natural", 64, 48).unwrap();
    let border = scene.texture.wrap().border;
    let render = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            reference::render(
                &Bilinear::new(&scene.texture),
                &scene.mapping,
                64,
                48,
                border,
                &ReferenceOptions::default(),
                &no_progress,
            )
            .unwrap()
        })
    };
    let (a, b) = (render(1), render(3));
    assert_eq!(a.box_filter.texels(), b.box_filter.texels());
    assert_eq!(a.gaussian.texels(), b.gaussian.texels());
}

/// The Gaussian reference is the box reference blurred: on a figure-5 view it is smoother
/// (less gradient energy along rows) but has the same mean.
#[test]
fn the_gaussian_reference_is_smoother_than_the_box_one() {
    let scene = scene::figure5(128, 96).unwrap();
    let border = scene.texture.wrap().border;
    let refs = reference::render(
        &Bilinear::new(&scene.texture),
        &scene.mapping,
        128,
        96,
        border,
        &ReferenceOptions::default(),
        &no_progress,
    )
    .unwrap();
    let variation = |img: &Image| -> f64 {
        (0..96)
            .flat_map(|y| (1..128).map(move |x| (x, y)))
            .map(|(x, y)| f64::from(img.get(x, y).y - img.get(x - 1, y).y).powi(2))
            .sum()
    };
    let mean =
        |img: &Image| img.texels().iter().map(|t| f64::from(t.y)).sum::<f64>() / img.texels().len() as f64;
    assert!(variation(&refs.gaussian) < 0.8 * variation(&refs.box_filter));
    // Blurring moves value only between neighbours: the means agree up to the image edges.
    assert!((mean(&refs.gaussian) - mean(&refs.box_filter)).abs() < 0.01);
}
