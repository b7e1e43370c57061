//! Shared proptest strategies for the integration tests (`mod common;` in a test file).
#![allow(dead_code)]

use std::f64::consts::{PI, TAU};

use glam::{DVec2, Vec4};
use proptest::prelude::*;
use texmap::mapping::{validate_quad, Homography};
use texmap::Image;

/// A deterministic pseudo-random opaque image (splitmix64): straight colours in [0, 1).
pub fn noise_image(width: u32, height: u32, seed: u64) -> Image {
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    Image::from_fn(width, height, |_, _| Vec4::new(next(), next(), next(), 1.0)).expect("valid size")
}

/// Random images of 1..=32 texels per side, premultiplied RGBA with alpha in [0, 1] (so
/// transparent and partly transparent texels occur).
pub fn image_strategy() -> impl Strategy<Value = Image> {
    (1u32..=32, 1u32..=32).prop_flat_map(|(w, h)| {
        prop::collection::vec((0.0f32..=1.0, 0.0f32..=1.0, 0.0f32..=1.0, 0.0f32..=1.0), (w * h) as usize)
            .prop_map(move |texels| {
                let texels =
                    texels.into_iter().map(|(r, g, b, a)| Vec4::new(r * a, g * a, b * a, a)).collect();
                Image::from_texels(w, h, texels).expect("sizes match")
            })
    })
}

/// Side of the square `[0, DOMAIN]²` over which [`homography_strategy`] is well-conditioned.
pub const DOMAIN: f64 = 256.0;

/// Random well-conditioned homographies: `w ∈ [0.48, 1.52]` over `[0, DOMAIN]²`.
///
/// `H = [[A, t], [g, h, 1]]` with `A = R(θ)·[[sx, k], [0, sy]]`, optionally mirrored, scales in
/// `[0.25, 4]`, shear `|k| ≤ 0.5`, `|t| ≤ 100`, `|g|, |h| ≤ 1e-3`.
pub fn homography_strategy() -> impl Strategy<Value = Homography> {
    (
        (0.0..TAU, 0.25f64..4.0, 0.25f64..4.0, -0.5f64..0.5, any::<bool>()),
        (-100.0f64..100.0, -100.0f64..100.0, -1e-3f64..1e-3, -1e-3f64..1e-3),
    )
        .prop_map(|((theta, sx, sy, shear, mirror), (tx, ty, g, h))| {
            let (sin, cos) = theta.sin_cos();
            let m = if mirror { -1.0 } else { 1.0 };
            // R(θ) · [[sx, shear], [0, sy]] · diag(m, 1).
            let a = [[cos * sx * m, cos * shear - sin * sy], [sin * sx * m, sin * shear + cos * sy]];
            Homography::from_rows([[a[0][0], a[0][1], tx], [a[1][0], a[1][1], ty], [g, h, 1.0]])
                .expect("well-conditioned by construction")
        })
}

/// Random convex quads (either orientation), in three flavours:
/// - points on a random ellipse at well-separated angles (kites, trapezoids, irregular quads);
/// - parallelograms, exact or with one corner moved by 1e-12..1e-3 of their size;
/// - strongly non-parallelogram trapezoids whose short side is 1%..30% of the long one (a floor
///   receding to the horizon).
///
/// Coordinates lie within about ±400; every quad passes [`validate_quad`].
pub fn convex_quad_strategy() -> impl Strategy<Value = [DVec2; 4]> {
    prop_oneof![ellipse_quad(), near_parallelogram(), receding_trapezoid()]
        .prop_filter("quad must be valid", |q| validate_quad("quad", q).is_ok())
}

fn maybe_reverse(mut q: [DVec2; 4], reverse: bool) -> [DVec2; 4] {
    if reverse {
        q.reverse();
    }
    q
}

fn ellipse_quad() -> impl Strategy<Value = [DVec2; 4]> {
    (
        prop::array::uniform4(0.15f64..1.0),
        0.0..TAU,
        (20.0f64..200.0, 20.0f64..200.0, 0.0..PI),
        (-100.0f64..100.0, -100.0f64..100.0),
        any::<bool>(),
    )
        .prop_map(|(gaps, start, (rx, ry, phi), (cx, cy), reverse)| {
            let total: f64 = gaps.iter().sum();
            let (sin_phi, cos_phi) = phi.sin_cos();
            let mut angle = start;
            let q = gaps.map(|gap| {
                let (s, c) = angle.sin_cos();
                angle += gap / total * TAU;
                let (x, y) = (rx * c, ry * s);
                DVec2::new(cx + cos_phi * x - sin_phi * y, cy + sin_phi * x + cos_phi * y)
            });
            maybe_reverse(q, reverse)
        })
}

fn near_parallelogram() -> impl Strategy<Value = [DVec2; 4]> {
    (
        (-100.0f64..100.0, -100.0f64..100.0),
        (20.0f64..200.0, 0.0..TAU),
        (20.0f64..200.0, 0.3f64..(PI - 0.3)),
        prop_oneof![Just(0.0), (3.0f64..12.0).prop_map(|k| 10f64.powf(-k))],
        0.0..TAU,
        any::<bool>(),
    )
        .prop_map(|((x0, y0), (la, aa), (lb, between), bump, bump_dir, reverse)| {
            let p0 = DVec2::new(x0, y0);
            let a = DVec2::from_angle(aa) * la;
            let b = DVec2::from_angle(aa + between) * lb;
            let d = DVec2::from_angle(bump_dir) * (bump * la.max(lb));
            maybe_reverse([p0, p0 + a, p0 + a + b + d, p0 + b], reverse)
        })
}

fn receding_trapezoid() -> impl Strategy<Value = [DVec2; 4]> {
    (
        (40.0f64..300.0, 10.0f64..300.0),
        (0.01f64..0.3, -0.3f64..0.3),
        0.0..TAU,
        (-100.0f64..100.0, -100.0f64..100.0),
        any::<bool>(),
    )
        .prop_map(|((width, height), (ratio, offset), rot, (cx, cy), reverse)| {
            let top = width * ratio;
            let mid = width * (0.5 + offset);
            let local = [
                DVec2::new(0.0, 0.0),
                DVec2::new(width, 0.0),
                DVec2::new(mid + top / 2.0, height),
                DVec2::new(mid - top / 2.0, height),
            ];
            let r = DVec2::from_angle(rot);
            maybe_reverse(local.map(|p| DVec2::new(cx, cy) + r.rotate(p)), reverse)
        })
}

/// The figure-5 reference: 16×16 stratified samples per pixel mapped exactly through the
/// scene's homography, bilinear reconstruction of the base texture, box pixel filter (the ideal
/// image up to the reconstruction filter).
pub fn supersampled_reference(scene: &texmap::scene::Scene) -> Image {
    use texmap::Mapping;
    const N: u32 = 16;
    let bilinear = texmap::filter::FilterKind::Bilinear.build(&scene.texture).unwrap();
    let texmap::filter::AnyFilter::Bilinear(bilinear) = bilinear else { unreachable!() };
    let mut probe = texmap::NoProbe;
    Image::from_fn(scene.width, scene.height, |x, y| {
        let mut sum = Vec4::ZERO;
        for j in 0..N {
            for i in 0..N {
                let p = DVec2::new(
                    f64::from(x) + (f64::from(i) + 0.5) / f64::from(N),
                    f64::from(y) + (f64::from(j) + 0.5) / f64::from(N),
                );
                sum += match scene.mapping.texture_point(p.x, p.y) {
                    Some(t) => bilinear.at(t.x as f32, t.y as f32, &mut probe),
                    None => scene.texture.wrap().border,
                };
            }
        }
        sum / (N * N) as f32
    })
    .unwrap()
}

/// RMS difference of the green channel over rows `rows` (the checkerboard scenes are gray, so
/// one channel is the whole signal; choosing rows below the horizon excludes the sky).
pub fn rms_rows(a: &Image, b: &Image, rows: std::ops::Range<u32>) -> f64 {
    let (mut sum, mut n) = (0.0, 0.0);
    for y in rows {
        for x in 0..a.width() {
            sum += f64::from(a.get(x, y).y - b.get(x, y).y).powi(2);
            n += 1.0;
        }
    }
    (sum / n).sqrt()
}

/// Root-mean-square difference of the colour channels over the whole image.
pub fn rmse(a: &Image, b: &Image) -> f64 {
    let sum: f64 = a
        .texels()
        .iter()
        .zip(b.texels())
        .map(|(x, y)| {
            let d = (*x - *y).truncate().as_dvec3();
            d.dot(d)
        })
        .sum();
    (sum / (3 * a.texels().len()) as f64).sqrt()
}
