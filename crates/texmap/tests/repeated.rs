//! Repeated integration (`repeated-N`): exactness against a direct f64 B-spline convolution for
//! every wrap mode, constants, the box choice, cost per lookup, memory, rejected sizes, the mean
//! at extreme minification, progress and thread-count independence.

mod common;

use std::sync::Mutex;

use common::noise_image;
use glam::Vec4;
use texmap::filter::{Filter, Pixel, Repeated, RepeatedOptions, WidthRule};
use texmap::mapping::Homography;
use texmap::prefilter::{no_progress, RepeatedIntegral, SplineBox};
use texmap::probe::{CountingProbe, NoProbe};
use texmap::scan::{self, Target};
use texmap::{scene, Footprint, Image, Texture, Wrap, WrapMode};

/// Every uniform wrap mode and four mixed pairs.
fn wrap_modes() -> Vec<(Wrap, Wrap)> {
    let mut modes: Vec<_> = Wrap::ALL.iter().map(|&w| (w, w)).collect();
    modes.extend([
        (Wrap::Repeat, Wrap::Clamp),
        (Wrap::Mirror, Wrap::Border),
        (Wrap::Border, Wrap::Mirror),
        (Wrap::Clamp, Wrap::Repeat),
    ]);
    modes
}

fn texture(img: &Image, (s, t): (Wrap, Wrap)) -> Texture {
    Texture::new(img.clone(), WrapMode { s, t, border: Vec4::new(0.9, 0.1, 0.4, 1.0) })
}

/// A deterministic generator of f64 in [0, 1) (splitmix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Random footprints over a `w × h` texture: centres inside, straddling the edges and far
/// outside; Jacobians from magnifying to `max_scale` texels per pixel, with shear.
fn footprints(rng: &mut Rng, w: u32, h: u32, count: usize, max_scale: f64) -> Vec<Footprint> {
    let (w, h) = (f64::from(w), f64::from(h));
    (0..count)
        .map(|k| {
            let (u, v) = match k % 4 {
                0 => (rng.range(0.0, w), rng.range(0.0, h)),
                1 => (
                    rng.range(-3.0, 3.0) + if rng.next() < 0.5 { 0.0 } else { w },
                    rng.range(-0.5 * h, 1.5 * h),
                ),
                2 => (rng.range(-2.5 * w, 3.5 * w), rng.range(-2.5 * h, 3.5 * h)),
                _ => (rng.range(-1e5, 1e5), rng.range(-1e4, 1e4)),
            };
            let mut scale = || {
                let s = max_scale.powf(rng.next()) * 0.3;
                if rng.next() < 0.5 {
                    -s
                } else {
                    s
                }
            };
            let (a, b, c, d) = (scale(), 0.3 * scale(), 0.3 * scale(), scale());
            Footprint::from_f64(u, v, [[a, b], [c, d]])
        })
        .collect()
}

/// The discrete `n`-fold box of width `w` (a B-spline), by repeated convolution in f64.
fn bspline(n: u32, w: u32) -> Vec<f64> {
    let mut kernel = vec![1.0];
    for _ in 0..n {
        let mut next = vec![0.0; kernel.len() + w as usize - 1];
        for (i, k) in kernel.iter().enumerate() {
            for slot in &mut next[i..i + w as usize] {
                *slot += k;
            }
        }
        kernel = next;
    }
    kernel
}

/// Texel `(i, j)` of the wrap-extended texture, in f64, written from the definitions.
fn texel(tex: &Texture, i: i64, j: i64) -> [f64; 4] {
    let resolve = |k: i64, n: u32, wrap: Wrap| -> Option<i64> {
        let n = i64::from(n);
        match wrap {
            Wrap::Repeat => Some(k.rem_euclid(n)),
            Wrap::Clamp => Some(k.clamp(0, n - 1)),
            Wrap::Mirror => {
                let m = k.rem_euclid(2 * n);
                Some(if m < n { m } else { 2 * n - 1 - m })
            }
            Wrap::Border => (0..n).contains(&k).then_some(k),
        }
    };
    let wrap = tex.wrap();
    let value = match (resolve(i, tex.width(), wrap.s), resolve(j, tex.height(), wrap.t)) {
        (Some(i), Some(j)) => tex.image().get(i as u32, j as u32),
        _ => wrap.border,
    };
    value.to_array().map(f64::from)
}

/// The B-spline average over `b` by direct f64 convolution with the extended texture.
fn reference(tex: &Texture, n: u32, b: &SplineBox) -> [f64; 4] {
    let (ku, kv) = (bspline(n, b.w_u), bspline(n, b.w_v));
    let norm = ku.iter().sum::<f64>() * kv.iter().sum::<f64>();
    let mut acc = [0.0; 4];
    for (y, wv) in kv.iter().enumerate() {
        for (x, wu) in ku.iter().enumerate() {
            let t = texel(tex, i64::from(b.u0) + x as i64, i64::from(b.v0) + y as i64);
            for c in 0..4 {
                acc[c] += wu * wv * t[c];
            }
        }
    }
    acc.map(|a| a / norm)
}

fn pixel() -> Pixel<'static, Homography> {
    Pixel { x: 0, y: 0, mapping: &Homography::IDENTITY }
}

fn max_error(got: Vec4, want: [f64; 4]) -> f64 {
    (0..4).map(|c| (f64::from(got[c]) - want[c]).abs()).fold(0.0, f64::max)
}

/// Tolerance for texels in [0, 1]: quantization to at most 2^-24 of the half range (3e-8), the f32
/// output (6e-8) and the f64 reference's rounding are all far below it.
const TOLERANCE: f64 = 1e-5;

#[test]
fn equals_a_direct_f64_bspline_convolution_for_every_wrap_mode() {
    let mut rng = Rng(11);
    for (w, h) in [(13, 9), (8, 16)] {
        let img = noise_image(w, h, u64::from(w * h));
        for mode in wrap_modes() {
            let tex = texture(&img, mode);
            for order in 1..=3 {
                let filter = Repeated::new(&tex, order, &RepeatedOptions::default()).unwrap();
                for fp in footprints(&mut rng, w, h, 160, 40.0) {
                    let b = filter.spline_box(&fp);
                    let got = filter.sample(&fp, &pixel(), &mut NoProbe);
                    assert_eq!(got, filter.table().spline_mean(&b, &mut NoProbe));
                    let err = max_error(got, reference(&tex, order, &b));
                    assert!(err <= TOLERANCE, "{w}×{h} {mode:?} order {order} {fp:?} {b:?}: error {err}");
                }
            }
        }
    }
}

#[test]
fn wide_boxes_beyond_64_bits_are_exact() {
    // Boxes whose sums need the i128 path: 2^b·area^n ≥ 2^63 (b = 53 bits here but for clamp
    // or border on both axes at orders 3 and 4).
    let img = noise_image(40, 36, 5);
    for mode in wrap_modes() {
        let tex = texture(&img, mode);
        for (order, b) in [
            (3, SplineBox { u0: -7, v0: 3, w_u: 100, w_v: 90 }),
            (3, SplineBox { u0: 50, v0: -200, w_u: 80, w_v: 120 }),
            (4, SplineBox { u0: -3, v0: -5, w_u: 36, w_v: 30 }),
            (2, SplineBox { u0: -1000, v0: 30, w_u: 900, w_v: 1000 }),
        ] {
            let table = RepeatedIntegral::build(&tex, order, no_progress()).unwrap();
            let (lu, lv) = table.width_limits();
            let b = SplineBox { w_u: b.w_u.min(lu), w_v: b.w_v.min(lv), ..b };
            let err = max_error(table.spline_mean(&b, &mut NoProbe), reference(&tex, order, &b));
            assert!(err <= TOLERANCE, "{mode:?} order {order} {b:?}: error {err}");
        }
    }
}

#[test]
fn constant_textures_give_the_constant_exactly_for_every_wrap_and_order() {
    let c = Vec4::new(0.2, 0.4, 0.6, 0.8);
    let img = Image::new(11, 7, c).unwrap();
    let mut rng = Rng(3);
    for (s, t) in wrap_modes() {
        // The border colour is the constant too, so border texels cannot break constancy.
        let tex = Texture::new(img.clone(), WrapMode { s, t, border: c });
        for order in 1..=RepeatedIntegral::MAX_ORDER {
            let filter = Repeated::new(&tex, order, &RepeatedOptions::default()).unwrap();
            for fp in footprints(&mut rng, 11, 7, 100, 200.0) {
                // The offset is the constant and every quantized texel 0: bit-exact.
                assert_eq!(filter.sample(&fp, &pixel(), &mut NoProbe), c, "{s},{t} order {order} {fp:?}");
            }
        }
    }
}

#[test]
fn the_box_follows_the_width_rule_and_is_centred_on_the_footprint() {
    let img = noise_image(64, 64, 2);
    let tex = texture(&img, (Wrap::Clamp, Wrap::Clamp));
    let mut rng = Rng(8);
    for order in 1..=4 {
        for rule in WidthRule::ALL {
            let filter = Repeated::new(&tex, order, &RepeatedOptions { width: rule }).unwrap();
            for fp in footprints(&mut rng, 64, 64, 200, 100.0) {
                let b = filter.spline_box(&fp);
                let n = f64::from(order);
                for (h, w, lo, c) in
                    [(fp.box_half_widths().0, b.w_u, b.u0, fp.u), (fp.box_half_widths().1, b.w_v, b.v0, fp.v)]
                {
                    let h = f64::from(h);
                    let ideal = match rule {
                        WidthRule::Variance => ((4.0 * h * h - 1.0) / n + 1.0).sqrt(),
                        WidthRule::Support => (2.0 * h - 1.0) / n + 1.0,
                    };
                    assert!(
                        (f64::from(w) - ideal.max(1.0)).abs() <= 0.5 + 1e-4,
                        "{rule} {fp:?}: w {w}, ideal {ideal}"
                    );
                    let centre = f64::from(lo) + (n * f64::from(w - 1) + 1.0) / 2.0;
                    assert!((centre - f64::from(c)).abs() <= 0.5 + 1e-6, "{rule} {fp:?}: centre {centre}");
                }
            }
        }
    }
}

#[test]
fn a_one_to_one_footprint_reads_the_texel_under_it() {
    // w = 1 at 1:1 for every order: the B-spline is the single texel containing (u, v).
    let img = noise_image(9, 7, 4);
    for mode in wrap_modes() {
        let tex = texture(&img, mode);
        for order in 1..=4 {
            let filter = Repeated::new(&tex, order, &RepeatedOptions::default()).unwrap();
            for j in 0..7 {
                for i in 0..9 {
                    let fp = Footprint::identity(i as f32 + 0.3, j as f32 + 0.8);
                    let got = filter.sample(&fp, &pixel(), &mut NoProbe);
                    // Quantization only: at most 2^-25 of the unit range.
                    assert!(
                        (got - img.get(i, j)).abs().max_element() < 1e-7,
                        "{mode:?} order {order} ({i}, {j})"
                    );
                }
            }
        }
    }
}

#[test]
fn every_lookup_reads_exactly_n_plus_one_squared_entries() {
    let img = noise_image(16, 12, 6);
    let mut rng = Rng(9);
    for mode in wrap_modes() {
        let tex = texture(&img, mode);
        for order in 1..=RepeatedIntegral::MAX_ORDER {
            let filter = Repeated::new(&tex, order, &RepeatedOptions::default()).unwrap();
            let reads = u64::from((order + 1) * (order + 1));
            for fp in footprints(&mut rng, 16, 12, 100, 60.0) {
                let mut probe = CountingProbe::new();
                filter.sample(&fp, &pixel(), &mut probe);
                assert_eq!(probe.pending_texel_reads(), reads, "{mode:?} order {order} {fp:?}");
            }
            // Inside, away from edges and seams: the weights other than ±1, and the division.
            let mut probe = CountingProbe::new();
            filter.sample(&Footprint::identity(8.5, 6.5), &pixel(), &mut probe);
            assert_eq!(probe.pending_multiplies(), u64::from((order - 1) * (order + 2) + 1));
        }
    }
}

#[test]
fn figure5_costs_nine_reads_per_lookup_and_four_times_the_texture_memory() {
    let scene = scene::figure5(256, 192).unwrap();
    let filter = Repeated::new(&scene.texture, 2, &RepeatedOptions::default()).unwrap();
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let (_, probe) = scan::scan::<_, _, CountingProbe>(&filter, &scene.mapping, &target).unwrap();
    assert!(probe.lookups > 0);
    // The survey's TIME column for repeated integration of order 2: 9 accesses.
    assert_eq!((probe.max_texel_reads, probe.mean_texel_reads()), (9, 9.0));

    // The survey's MEMORY column: 2-6× for order 2. Ours is 64 bytes per entry against 16 per
    // texel, over (W + 1 + n + 2)(H + 1 + n + 2) entries: 4.016× for 2048², checked to 0.1%.
    let texture_bytes = scene.texture.image().memory_bytes() as f64;
    let ratio = filter.structure_bytes() as f64 / texture_bytes;
    let expected = 4.0 * (2048.0 + 5.0) * (2048.0 + 5.0) / (2048.0 * 2048.0);
    assert!((2.0..=6.0).contains(&ratio), "{ratio}");
    assert!((ratio / expected - 1.0).abs() < 1e-3, "{ratio} vs {expected}");
}

#[test]
fn memory_is_four_times_the_texture_for_every_order_and_wrap() {
    let img = noise_image(100, 60, 1);
    for mode in wrap_modes() {
        for order in 1..=4 {
            let filter = Repeated::new(&texture(&img, mode), order, &RepeatedOptions::default()).unwrap();
            let ratio = filter.structure_bytes() as f64 / img.memory_bytes() as f64;
            let n = f64::from(order);
            let expected = 4.0 * (101.0 + n + 2.0) * (61.0 + n + 2.0) / 6000.0;
            assert!((ratio - expected).abs() < 1e-9 && ratio < 4.8, "{mode:?} order {order}: {ratio}");
        }
    }
}

#[test]
fn unsupported_orders_and_sizes_are_rejected_with_the_argument_named() {
    let small = Texture::new(noise_image(4, 4, 1), WrapMode::default());
    for order in [0, 5, 9] {
        let err = Repeated::new(&small, order, &RepeatedOptions::default()).unwrap_err().to_string();
        assert!(err.starts_with("order:") && err.contains("1 to 4"), "{err}");
    }
    // Order 4 sums boxes up to 4096 texels exactly; a period longer than that is refused.
    let wide = noise_image(4097, 2, 1);
    let err = RepeatedIntegral::build(&Texture::new(wide.clone(), WrapMode::default()), 4, no_progress())
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("texture:") && err.contains("period 4097") && err.contains("4096"), "{err}");
    let mirror = Texture::new(noise_image(2, 2049, 1), WrapMode::uniform(Wrap::Mirror));
    let err = RepeatedIntegral::build(&mirror, 4, no_progress()).unwrap_err().to_string();
    assert!(err.starts_with("texture:") && err.contains("period 4098"), "{err}");
    // The same sizes are fine at order 3, and clamp needs no period at order 4.
    assert!(
        RepeatedIntegral::build(&Texture::new(wide.clone(), WrapMode::default()), 3, no_progress()).is_ok()
    );
    let clamp = Texture::new(wide, WrapMode::uniform(Wrap::Clamp));
    assert_eq!(RepeatedIntegral::build(&clamp, 4, no_progress()).unwrap().width_limits(), (4096, 4096));

    let mut bad = noise_image(3, 3, 1);
    bad.set(1, 2, Vec4::new(0.0, f32::NAN, 0.0, 1.0));
    let err = RepeatedIntegral::build(&Texture::new(bad, WrapMode::default()), 2, no_progress()).unwrap_err();
    assert!(err.to_string().starts_with("texture: texel (1, 2)"), "{err}");
    let nan_border =
        Texture::new(noise_image(3, 3, 1), WrapMode::uniform(Wrap::Border).with_border(Vec4::NAN));
    let err = RepeatedIntegral::build(&nan_border, 2, no_progress()).unwrap_err();
    assert!(err.to_string().starts_with("border:"), "{err}");
}

#[test]
fn extreme_minification_of_a_periodic_texture_returns_its_mean() {
    let img = noise_image(37, 23, 12);
    let mean = img.mean();
    for mode in [(Wrap::Repeat, Wrap::Repeat), (Wrap::Mirror, Wrap::Mirror), (Wrap::Repeat, Wrap::Mirror)] {
        let tex = texture(&img, mode);
        for order in 1..=RepeatedIntegral::MAX_ORDER {
            let filter = Repeated::new(&tex, order, &RepeatedOptions::default()).unwrap();
            for (u, v, scale) in [(3.0, 4.0, 1e4), (-1e6, 2.5e5, 1e6), (18.5, 11.5, 3e3)] {
                let fp = Footprint::from_f64(u, v, [[scale, 0.2 * scale], [-0.1 * scale, scale]]);
                let b = filter.spline_box(&fp);
                // The boxes are clamped to the period: a whole period per box is the mean.
                let period = |w: Wrap, n: u32| if w == Wrap::Mirror { 2 * n } else { n };
                assert_eq!((b.w_u, b.w_v), (period(mode.0, 37), period(mode.1, 23)));
                let got = filter.sample(&fp, &pixel(), &mut NoProbe);
                // The quantized mean: within at most 2^-25 of the unit range, plus f32 rounding.
                assert!(
                    (got - mean).abs().max_element() < 1e-7,
                    "{mode:?} order {order} ({u}, {v}): {got} vs {mean}"
                );
            }
        }
    }
}

#[test]
fn the_build_reports_progress_up_to_one() {
    let tex = Texture::new(noise_image(300, 200, 3), WrapMode::default());
    let reports = Mutex::new(Vec::new());
    let progress = |f: f32| reports.lock().unwrap().push(f);
    RepeatedIntegral::build(&tex, 2, &progress).unwrap();
    let reports = reports.into_inner().unwrap();
    assert!(reports.len() >= 10 && reports.len() <= 200, "{} reports", reports.len());
    assert_eq!(reports.last(), Some(&1.0));
    assert!(reports.iter().all(|f| (0.0..=1.0).contains(f)));
}

#[test]
fn tables_and_images_are_identical_for_one_and_two_threads() {
    let tex = Texture::new(
        noise_image(301, 157, 7),
        WrapMode { s: Wrap::Mirror, t: Wrap::Repeat, border: Vec4::ZERO },
    );
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let table = RepeatedIntegral::build(&tex, 3, no_progress()).unwrap();
            let mapping =
                Homography::from_rows([[0.9, 0.3, -40.0], [-0.2, 1.4, 25.0], [0.0008, 0.002, 1.0]]).unwrap();
            let filter =
                Repeated::from_table(std::sync::Arc::new(table.clone()), &RepeatedOptions::default());
            let image = scan::scan::<_, _, NoProbe>(&filter, &mapping, &Target::new(200, 150)).unwrap().0;
            (table, image)
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.0 == two.0, "tables differ");
    assert_eq!(one.1, two.1);
}

#[test]
fn non_finite_footprints_give_finite_colours() {
    let tex = texture(&noise_image(8, 8, 1), (Wrap::Border, Wrap::Clamp));
    for order in 1..=4 {
        let filter = Repeated::new(&tex, order, &RepeatedOptions::default()).unwrap();
        for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 3e38, -3e38] {
            let fp = Footprint { u: x, v: 2.0, du_dx: x, dv_dx: 1.0, du_dy: 0.0, dv_dy: x };
            assert!(filter.sample(&fp, &pixel(), &mut NoProbe).is_finite(), "order {order} {fp:?}");
        }
    }
}

/// An 8×4 texture whose columns alternate 1e6 and (0.001, 0.3, 0.7, 1), with the small columns
/// varying by row: far more dynamic range than 24 bits of fixed point.
fn hdr_image() -> Image {
    let small = |j: u32| Vec4::new(0.001, 0.3, 0.7, 1.0) * (1.0 + 0.25 * j as f32);
    Image::from_fn(8, 4, |i, j| if i % 2 == 0 { Vec4::splat(1e6) } else { small(j) }).unwrap()
}

fn max_relative_error(got: Vec4, want: [f64; 4]) -> f64 {
    (0..4).map(|c| ((f64::from(got[c]) - want[c]) / want[c]).abs()).fold(0.0, f64::max)
}

#[test]
fn the_fixed_point_takes_the_bits_the_i128_headroom_allows() {
    let bits = RepeatedIntegral::fixed_point_bits_for;
    let (clamp, period, mirror) = (RepeatedIntegral::max_box_width, 2048, 4096);
    // 2048² (the doc's figures): repeat and mirror at orders 2 and 3.
    for order in [2, 3] {
        assert_eq!(bits(order, (period, period)), 53);
        assert_eq!(bits(order, (mirror, mirror)), 53);
    }
    assert_eq!(bits(2, (clamp(2), period)), 53);
    assert_eq!(bits(3, (clamp(3), period)), 41);
    assert_eq!(bits(3, (clamp(3), mirror)), 38);
    assert_eq!(bits(2, (clamp(2), clamp(2))), 45);
    assert_eq!(bits(3, (clamp(3), clamp(3))), 24);
    assert_eq!(bits(1, (clamp(1), clamp(1))), 53);
    assert_eq!(bits(4, (clamp(4), clamp(4))), 29);
    // Every table's widest box sum fits an i128: 2^b·(L_u·L_v)^n < 2^127.
    for order in 1..=RepeatedIntegral::MAX_ORDER {
        let widest = clamp(order);
        for limits in [(widest, widest), (widest, 1), (1, 1), (37, widest), (widest.min(4096), 2048)] {
            let b = bits(order, limits);
            let power = (u128::from(limits.0) * u128::from(limits.1)).pow(order);
            assert!(power.checked_mul(1 << b).is_some_and(|p| p < 1 << 127), "order {order} {limits:?}");
            assert!((24..=53).contains(&b));
        }
    }
    // The table reports the bits of its limits.
    for mode in wrap_modes() {
        for order in 1..=RepeatedIntegral::MAX_ORDER {
            let table = RepeatedIntegral::build(&texture(&hdr_image(), mode), order, no_progress()).unwrap();
            assert_eq!(table.fixed_point_bits(), bits(order, table.width_limits()), "{mode:?} {order}");
        }
    }
}

#[test]
fn high_dynamic_range_texels_keep_their_relative_precision() {
    // Neighbours 1e6 and 1e-3: 24 bits of fixed point relative to the range gave 0.0005 for
    // 0.001 (50% off) and 0.30625 for 0.3. With the bits the i128 headroom allows (53 for a
    // texture this small, but for clamp or border on both axes: 45 at order 2, 24 at order 3,
    // where boxes up to 2^17 texels wide must fit) the error is 2^-b of the range.
    let img = hdr_image();
    for mode in wrap_modes() {
        let tex = texture(&img, mode);
        for order in 1..=3 {
            let filter = Repeated::new(&tex, order, &RepeatedOptions::default()).unwrap();
            let bits = filter.table().fixed_point_bits();
            // Quantization: half a step, 2^-(b+1) of the deviation from the offset (at most 2^21
            // here, the range rounded up to a power of two) and f64 rounding; then f32 output.
            let quantization = 2f64.powi(21 - bits as i32);
            let check = |got: Vec4, want: [f64; 4], what: &str| {
                let err = max_relative_error(got, want);
                let bound = if bits >= 48 {
                    1e-5
                } else {
                    (0..4).map(|c| quantization / want[c]).fold(0.0, f64::max) + 1e-6
                };
                assert!(err < bound, "{mode:?} order {order} ({bits} bits) {what}: {got} vs {want:?}, {err}");
            };
            // Identity (1:1) lookups: the texel itself.
            for j in 0..4 {
                for i in 0..8 {
                    let fp = Footprint::identity(i as f32 + 0.5, j as f32 + 0.5);
                    let want = img.get(i, j).to_array().map(f64::from);
                    check(filter.sample(&fp, &pixel(), &mut NoProbe), want, &format!("texel ({i}, {j})"));
                }
            }
            // Small boxes, inside and across the edges: along v within a small column (only
            // small values), and 2×2 boxes mixing both.
            for (u0, v0) in [(1, 0), (3, 1), (-1, -1), (7, 2), (5, 3), (-3, 2)] {
                for (w_u, w_v) in [(1, 2), (2, 2), (1, 3), (3, 2)] {
                    let b = SplineBox { u0, v0, w_u, w_v };
                    let got = filter.table().spline_mean(&b, &mut NoProbe);
                    check(got, reference(&tex, order, &b), &format!("{b:?}"));
                }
            }
            if bits >= 48 {
                // The review's texels: 0.001 and 0.3 to 1e-5.
                let got = filter.sample(&Footprint::identity(1.5, 0.5), &pixel(), &mut NoProbe);
                assert!(
                    (f64::from(got.x) / 0.001 - 1.0).abs() < 1e-5
                        && (f64::from(got.y) / 0.3 - 1.0).abs() < 1e-5
                );
            }
        }
    }
}
