//! Unit tests of the table: entries against direct sums, spline sums against entries.

use super::*;
use crate::prefilter::no_progress;
use crate::probe::{CountingProbe, NoProbe};
use crate::texture::{Image, Wrap};

/// A small texture with integer-valued texels (so the fixed point is easy to invert).
fn texture(w: u32, h: u32, wrap: WrapMode) -> Texture {
    let img = Image::from_fn(w, h, |i, j| {
        let v = ((i * 7 + j * 13 + i * j) % 11) as f32;
        Vec4::new(v, 10.0 - v, (i % 3) as f32, 1.0)
    })
    .unwrap();
    Texture::new(img, wrap)
}

/// `I_{n,n}(x, y)` of the quantized, wrap-extended texture by direct summation (i128).
fn direct(table: &RepeatedIntegral, tex: &Texture, x: i64, y: i64) -> [i128; 4] {
    let n = table.order() as usize;
    let (offset, step) = table.fixed_point();
    let sum_axis = |x: i64| -> Vec<(i64, i128)> {
        // Σ_{i<x} C(x−1−i, n−1) for x ≥ 0; backwards with the polynomial weights for x < 0.
        if x >= 0 {
            (0..x).map(|i| (i, axis::binomial(x - 1 - i, n - 1))).collect()
        } else {
            (x..0).map(|i| (i, -axis::binomial(x - 1 - i, n - 1))).collect()
        }
    };
    let mut acc = [0i128; 4];
    for (j, wj) in sum_axis(y) {
        for (i, wi) in sum_axis(x) {
            let s = tex.wrap().s.resolve(i as i32, tex.width());
            let t = tex.wrap().t.resolve(j as i32, tex.height());
            let value = match (s, t) {
                (Some(s), Some(t)) => tex.image().get(s, t),
                _ => tex.wrap().border,
            };
            for c in 0..4 {
                let q = ((f64::from(value[c]) - offset[c]) / step[c]).round() as i128;
                acc[c] += wi * wj * q;
            }
        }
    }
    acc
}

#[test]
fn entries_are_the_integrals_of_the_extended_texture_for_every_wrap() {
    let modes = [
        (Wrap::Repeat, Wrap::Repeat),
        (Wrap::Mirror, Wrap::Clamp),
        (Wrap::Border, Wrap::Repeat),
        (Wrap::Clamp, Wrap::Mirror),
        (Wrap::Border, Wrap::Border),
    ];
    for (s, t) in modes {
        let wrap = WrapMode { s, t, border: Vec4::new(2.0, -1.0, 0.5, 1.0) };
        let tex = texture(5, 3, wrap);
        for order in 1..=RepeatedIntegral::MAX_ORDER {
            let table = RepeatedIntegral::build(&tex, order, no_progress()).unwrap();
            for y in -8..12 {
                for x in -11..16 {
                    let got = table.entry(x, y, &mut NoProbe);
                    let want = direct(&table, &tex, i64::from(x), i64::from(y));
                    assert_eq!(got, want, "{s},{t} order {order} at ({x}, {y})");
                }
            }
        }
    }
}

#[test]
fn spline_sums_equal_weighted_entries() {
    let wrap = WrapMode { s: Wrap::Mirror, t: Wrap::Clamp, border: Vec4::ZERO };
    let tex = texture(6, 4, wrap);
    let table = RepeatedIntegral::build(&tex, 2, no_progress()).unwrap();
    let c = [1i128, -2, 1];
    for (u0, v0, w_u, w_v) in [(0, 0, 1, 1), (-7, 2, 3, 2), (4, -9, 5, 4), (11, 3, 12, 1), (-2, -2, 2, 6)] {
        let b = SplineBox { u0, v0, w_u, w_v };
        let mut probe = CountingProbe::new();
        let got = table.spline_sum(&b, &mut probe);
        assert_eq!(probe.pending_texel_reads(), 9);
        let mut want = [0i128; 4];
        for k in 0..3 {
            for j in 0..3 {
                let e = table.entry(u0 + j as i32 * w_u as i32, v0 + k as i32 * w_v as i32, &mut NoProbe);
                mac(&mut want, &e, c[j] * c[k]);
            }
        }
        assert_eq!(got, want, "{b:?}");
    }
}

#[test]
fn constant_textures_are_stored_exactly() {
    let img = Image::new(4, 4, Vec4::new(0.3, 0.1, 0.7, 1.0)).unwrap();
    let table = RepeatedIntegral::build(&Texture::new(img, WrapMode::default()), 3, no_progress()).unwrap();
    assert!(table.entries.iter().all(|e| e.value() == [0; 4]));
}
