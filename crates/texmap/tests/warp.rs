//! Screen-order warping with the `point` and `bilinear` filters: identity, constants,
//! an independent f64 reference, thread-count independence, horizon handling, costs.

mod common;

use common::{homography_strategy, image_strategy, noise_image};
use glam::{DVec2, Vec4};
use proptest::prelude::*;
use texmap::filter::FilterKind;
use texmap::mapping::{Affine, Homography, Mapping};
use texmap::scan::{self, Target};
use texmap::{Image, Texture, Wrap, WrapMode};

/// A mild perspective view of a texture of size `w × h` onto a `w × h` screen.
fn perspective(w: f64, h: f64) -> Homography {
    let quad = [
        DVec2::new(0.1 * w, 0.05 * h),
        DVec2::new(0.85 * w, 0.2 * h),
        DVec2::new(0.95 * w, 0.9 * h),
        DVec2::new(0.05 * w, 0.8 * h),
    ];
    Homography::rect_to_quad(DVec2::ZERO, DVec2::new(w, h), quad).unwrap().inverse().unwrap()
}

fn render(texture: &Texture, kind: FilterKind, mapping: &impl Mapping, w: u32, h: u32) -> Image {
    let filter = kind.build(texture).unwrap();
    scan::warp(&filter, mapping, &Target::new(w, h).with_border(texture.wrap().border)).unwrap()
}

/// Filters that must reproduce the texture bit for bit under a 1:1 map (they read level 0 at
/// texel centres with zero fractions).
const EXACT_AT_ONE_TO_ONE: [FilterKind; 6] = [
    FilterKind::Point,
    FilterKind::Bilinear,
    FilterKind::MipPoint,
    FilterKind::MipBilinear,
    FilterKind::Trilinear,
    FilterKind::Ripmap,
];

#[test]
fn identity_warp_reproduces_the_image_exactly() {
    // High dynamic range: bright texels beside dim ones expose any weight of 1 on a neighbour
    // (t0 + (t1 − t0)·1 cancels), which [0, 1] noise would hide.
    let noise = noise_image(37, 23, 1);
    let img = Image::from_fn(37, 23, |i, j| {
        let t = noise.get(i, j);
        if (i + j) % 2 == 0 {
            Vec4::new(1e6, 2e5, 3e4, 1.0)
        } else {
            t * Vec4::new(1e-3, 0.3, 0.7, 1.0)
        }
    })
    .unwrap();
    for wrap in Wrap::ALL {
        let tex = Texture::new(img.clone(), WrapMode::uniform(wrap));
        for kind in EXACT_AT_ONE_TO_ONE {
            for (how, out) in [
                ("homography", render(&tex, kind, &Homography::IDENTITY, 37, 23)),
                ("affine", render(&tex, kind, &Affine::IDENTITY, 37, 23)),
            ] {
                let first_difference = out.texels().iter().zip(img.texels()).position(|(a, b)| a != b);
                assert_eq!(first_difference, None, "{kind} {wrap} {how}: first differing texel (row-major)");
            }
        }
    }
}

#[test]
fn constant_texture_gives_constant_output_for_every_filter_and_wrap() {
    let c = Vec4::new(0.2, 0.4, 0.6, 1.0);
    let img = Image::new(64, 48, c).unwrap();
    // Shrinks, magnifies and leaves the texture: every wrap mode is exercised.
    let mapping = Homography::from_rows([[3.0, 0.4, -50.0], [0.2, 2.5, -30.0], [0.002, 0.003, 1.0]]).unwrap();
    for wrap in Wrap::ALL {
        // The border colour is the constant too, so border texels cannot break constancy.
        let tex = Texture::new(img.clone(), WrapMode::uniform(wrap).with_border(c));
        for kind in FilterKind::all() {
            let out = render(&tex, kind, &mapping, 80, 60);
            for t in out.texels() {
                // Lerps of equal values are exact up to one rounding per lerp: 3 ulps.
                assert!((*t - c).abs().max_element() <= 3.0 * f32::EPSILON, "{kind} {wrap}: {t}");
            }
        }
    }
}

/// Bilinear interpolation written plainly in f64, independent of the crate's filter code.
fn bilinear_f64(img: &Image, wrap: Wrap, u: f64, v: f64) -> [f64; 4] {
    let x = u - 0.5;
    let y = v - 0.5;
    let (i0, j0) = (x.floor(), y.floor());
    let (a, b) = (x - i0, y - j0);
    let fetch = |i: f64, j: f64| -> [f64; 4] {
        let wrap_index = |k: f64, n: u32| -> Option<u32> {
            let n = f64::from(n);
            match wrap {
                Wrap::Repeat => Some(k.rem_euclid(n) as u32),
                Wrap::Clamp => Some(k.clamp(0.0, n - 1.0) as u32),
                Wrap::Mirror => {
                    let m = k.rem_euclid(2.0 * n);
                    Some(if m < n { m } else { 2.0 * n - 1.0 - m } as u32)
                }
                Wrap::Border => (0.0..n).contains(&k).then_some(k as u32),
            }
        };
        match (wrap_index(i, img.width()), wrap_index(j, img.height())) {
            (Some(i), Some(j)) => img.get(i, j).to_array().map(f64::from),
            _ => [0.0; 4],
        }
    };
    let (t00, t10, t01, t11) =
        (fetch(i0, j0), fetch(i0 + 1.0, j0), fetch(i0, j0 + 1.0), fetch(i0 + 1.0, j0 + 1.0));
    std::array::from_fn(|c| {
        (1.0 - b) * ((1.0 - a) * t00[c] + a * t10[c]) + b * ((1.0 - a) * t01[c] + a * t11[c])
    })
}

#[test]
fn perspective_warp_matches_an_independent_f64_reference() {
    let img = noise_image(96, 64, 7);
    let m = perspective(96.0, 64.0).rows();
    for wrap in Wrap::ALL {
        let tex = Texture::new(img.clone(), WrapMode::uniform(wrap));
        let out = render(&tex, FilterKind::Bilinear, &Homography::from_rows(m).unwrap(), 120, 90);
        let mut worst = 0.0f64;
        for y in 0..90 {
            for x in 0..120 {
                let (xc, yc) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
                let w = m[2][0] * xc + m[2][1] * yc + m[2][2];
                let u = (m[0][0] * xc + m[0][1] * yc + m[0][2]) / w;
                let v = (m[1][0] * xc + m[1][1] * yc + m[1][2]) / w;
                let want = bilinear_f64(&img, wrap, u, v);
                let got = out.get(x, y).to_array();
                for c in 0..4 {
                    worst = worst.max((f64::from(got[c]) - want[c]).abs());
                }
            }
        }
        // u, v pass through f32 (about 1e-5 texels at these sizes) and texels differ by at most
        // 1 between neighbours, so 1e-4 bounds the f32 path's error with room to spare.
        assert!(worst < 1e-4, "{wrap}: worst error {worst}");
    }
}

#[test]
fn output_is_identical_for_any_thread_count() {
    let img = noise_image(128, 128, 3);
    let tex = Texture::new(img, WrapMode::uniform(Wrap::Repeat));
    let mapping = perspective(128.0, 128.0);
    for kind in FilterKind::all() {
        let runs: Vec<Image> = [1, 2, 3]
            .iter()
            .map(|&n| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
                pool.install(|| render(&tex, kind, &mapping, 150, 110))
            })
            .collect();
        assert_eq!(runs[0], runs[1], "{kind}");
        assert_eq!(runs[0], runs[2], "{kind}");
    }
}

#[test]
fn pixels_past_the_horizon_get_the_border_value() {
    let scene = texmap::scene::figure5(64, 48).unwrap();
    let border = scene.texture.wrap().border;
    for kind in FilterKind::all() {
        let out = render(&scene.texture, kind, &scene.mapping, 64, 48);
        // Horizon at 1/8 of the height: rows 0..6 have w <= 0.
        for y in 0..6 {
            for x in 0..64 {
                assert_eq!(out.get(x, y), border, "{kind} at ({x},{y})");
            }
        }
        assert!((10..48).all(|y| out.get(32, y) != border), "{kind}: the plane is drawn");
    }
}

#[test]
fn half_transparent_edges_do_not_darken() {
    // Opaque white on the left, fully transparent (premultiplied zero) on the right.
    let img = Image::from_fn(8, 4, |i, _| if i < 4 { Vec4::ONE } else { Vec4::ZERO }).unwrap();
    let tex = Texture::new(img, WrapMode::uniform(Wrap::Clamp));
    // Shift by half a texel: the column at the edge averages the two sides.
    let out = render(
        &tex,
        FilterKind::Bilinear,
        &Affine::from_rows([[1.0, 0.0, 0.5], [0.0, 1.0, 0.0]]).unwrap(),
        8,
        4,
    );
    let edge = out.get(3, 1);
    assert!((edge.w - 0.5).abs() < 1e-6, "{edge}");
    // Un-premultiplied, the colour is still white: premultiplication kept it from darkening.
    let straight = edge.truncate() / edge.w;
    assert!((straight - glam::Vec3::ONE).abs().max_element() < 1e-6, "{straight}");
}

#[test]
fn cost_per_lookup_matches_the_survey() {
    let tex = Texture::new(noise_image(64, 64, 5), WrapMode::uniform(Wrap::Repeat));
    let mapping = perspective(64.0, 64.0);
    for (kind, reads, multiplies) in [(FilterKind::Point, 1, 0), (FilterKind::Bilinear, 4, 3)] {
        let filter = kind.build(&tex).unwrap();
        let (_, probe) = scan::warp_counted(&filter, &mapping, &Target::new(64, 64)).unwrap();
        assert!(probe.lookups > 2000, "{kind}: most pixels see the texture");
        assert_eq!(probe.texel_reads, reads * probe.lookups, "{kind}");
        assert_eq!(probe.max_texel_reads, reads, "{kind}");
        assert_eq!(probe.multiplies, multiplies * probe.lookups, "{kind}");
    }
}

#[test]
fn zero_and_huge_targets_are_refused() {
    let tex = Texture::new(noise_image(4, 4, 1), WrapMode::default());
    let filter = FilterKind::Point.build(&tex).unwrap();
    for (w, h) in [(0, 10), (10, 0), (70_000, 10), (60_000, 60_000)] {
        let err = scan::warp(&filter, &Homography::IDENTITY, &Target::new(w, h)).unwrap_err().to_string();
        assert!(err.starts_with("size:"), "{err}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// For any image, wrap and well-conditioned homography, bilinear output is a convex
    /// combination of texels (and the border): finite and inside their per-channel range.
    #[test]
    fn bilinear_output_stays_within_the_texture_range(
        img in image_strategy(),
        wrap in prop::sample::select(Wrap::ALL.to_vec()),
        mapping in homography_strategy(),
    ) {
        let border = Vec4::splat(0.5);
        let tex = Texture::new(img.clone(), WrapMode::uniform(wrap).with_border(border));
        let lo = img.texels().iter().fold(border, |a, t| a.min(*t));
        let hi = img.texels().iter().fold(border, |a, t| a.max(*t));
        let out = render(&tex, FilterKind::Bilinear, &mapping, 24, 24);
        for t in out.texels() {
            prop_assert!(t.is_finite());
            prop_assert!(t.cmpge(lo - 1e-6).all() && t.cmple(hi + 1e-6).all(), "{t} outside [{lo}, {hi}]");
        }
    }
}

/// The scan asks for lookups two at a time (`Filter::sample_pair`, which `ewa-mip`
/// interleaves): the image and the counts equal one `Filter::sample` per pixel, on an odd
/// width (a pixel left over each row) with pixels past the horizon (no footprint) among them.
#[test]
fn lookups_in_pairs_equal_one_lookup_per_pixel() {
    use texmap::filter::{Filter, FilterVisitor, Pixel};
    use texmap::mapping::Footprint;
    use texmap::probe::{CountingProbe, Probe};
    struct PixelByPixel<'a, M> {
        mapping: &'a M,
        size: (u32, u32),
        border: Vec4,
    }
    impl<M: Mapping> FilterVisitor for PixelByPixel<'_, M> {
        type Output = (Vec<Vec4>, CountingProbe);
        fn visit<F: Filter>(self, f: &F) -> Self::Output {
            let (w, h) = self.size;
            let mut probe = CountingProbe::new();
            let mut footprints = vec![None::<Footprint>; w as usize];
            let mut out = Vec::new();
            for y in 0..h {
                self.mapping.row_footprints(0, y, &mut footprints);
                for (x, fp) in footprints.iter().enumerate() {
                    out.push(match fp {
                        Some(fp) => {
                            let pixel = Pixel { x: x as u32, y, mapping: self.mapping };
                            let value = f.sample(fp, &pixel, &mut probe);
                            probe.end_lookup();
                            value
                        }
                        None => self.border,
                    });
                }
            }
            (out, probe)
        }
    }
    let (w, h) = (63, 47);
    let scene = texmap::scene::figure5(w, h).unwrap();
    let border = scene.texture.wrap().border;
    for kind in [FilterKind::EwaMip, FilterKind::Bilinear, FilterKind::Trilinear] {
        let filter = kind.build(&scene.texture).unwrap();
        let target = Target::new(w, h).with_border(border);
        let (image, counts) = scan::warp_counted(&filter, &scene.mapping, &target).unwrap();
        let (want, probe) = filter.visit(PixelByPixel { mapping: &scene.mapping, size: (w, h), border });
        assert_eq!(image.texels(), &want[..], "{kind}");
        assert_eq!(
            (counts.lookups, counts.texel_reads, counts.max_texel_reads, counts.multiplies),
            (probe.lookups, probe.texel_reads, probe.max_texel_reads, probe.multiplies),
            "{kind}"
        );
        assert!(
            probe.lookups > 0 && probe.lookups < u64::from(w * h),
            "{kind}: some pixels past the horizon"
        );
    }
}
