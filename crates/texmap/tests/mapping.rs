//! Mappings (ALGORITHMS.md §1): constructors against each other, inverses, composition,
//! analytic Jacobians against finite differences, incremental rows against per-pixel
//! evaluation, and the errors on degenerate input.

mod common;

use common::{convex_quad_strategy, homography_strategy, DOMAIN};
use glam::DVec2;
use proptest::prelude::*;
use texmap::mapping::{validate_quad, Affine, BilinearMapping, BilinearPatch, Homography, Triangle};
use texmap::{Error, Footprint, Mapping};

fn v(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

const UNIT_SQUARE: [DVec2; 4] =
    [DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0)];

/// Largest coordinate magnitude of a point set, at least 1: the scale tolerances are relative to.
fn scale_of(pts: &[DVec2]) -> f64 {
    pts.iter().map(|p| p.abs().max_element()).fold(1.0, f64::max)
}

/// `H` scaled to unit Frobenius norm (a positive factor: the sign of `w` is kept).
fn unit_rows(h: &Homography) -> [[f64; 3]; 3] {
    let m = h.rows();
    let n = m.iter().flatten().map(|c| c * c).sum::<f64>().sqrt();
    m.map(|r| r.map(|c| c / n))
}

/// Central finite-difference Jacobian of a mapping's texture point.
fn fd_jacobian(map: &impl Mapping, x: f64, y: f64, step: f64) -> Option<[[f64; 2]; 2]> {
    let dx = (map.texture_point(x + step, y)? - map.texture_point(x - step, y)?) / (2.0 * step);
    let dy = (map.texture_point(x, y + step)? - map.texture_point(x, y - step)?) / (2.0 * step);
    Some([[dx.x, dy.x], [dx.y, dy.y]])
}

/// Compare the footprint's Jacobian to finite differences. With step 1e-3 px, the truncation
/// error is ~step²·|J''| and rounding ~1e-16·|uv|/step ≈ 1e-10; f32 storage adds 6e-8 relative.
fn assert_jacobian_matches_fd(map: &impl Mapping, x: f64, y: f64) {
    let Some(fp) = map.footprint(x, y) else { return };
    let Some(fd) = fd_jacobian(map, x, y, 1e-3) else { return };
    let got = [[fp.du_dx, fp.du_dy], [fp.dv_dx, fp.dv_dy]].map(|r| r.map(f64::from));
    let norm = fd.iter().flatten().fold(0.0f64, |a, c| a.max(c.abs()));
    for i in 0..2 {
        for j in 0..2 {
            assert!(
                (got[i][j] - fd[i][j]).abs() <= 1e-5 * norm.max(1e-3),
                "J[{i}][{j}] at ({x}, {y}): analytic {} vs fd {}",
                got[i][j],
                fd[i][j]
            );
        }
    }
}

/// Rows and per-pixel footprints agree: same None pattern, values within 1e-6 relative (f32
/// storage rounds to 6e-8; f64 incremental drift is far below that).
fn assert_row_matches_pixels(map: &impl Mapping, x0: u32, y: u32, len: usize) {
    let mut row = vec![None; len];
    map.row_footprints(x0, y, &mut row);
    for (k, got) in row.iter().enumerate() {
        let want = map.footprint(f64::from(x0) + k as f64 + 0.5, f64::from(y) + 0.5);
        assert_eq!(got.is_some(), want.is_some(), "pixel ({}, {y})", x0 as usize + k);
        if let (Some(g), Some(w)) = (got, want) {
            let close = |a: f32, b: f32| (a - b).abs() <= 1e-6 * b.abs().max(1.0);
            assert!(
                close(g.u, w.u)
                    && close(g.v, w.v)
                    && close(g.du_dx, w.du_dx)
                    && close(g.du_dy, w.du_dy)
                    && close(g.dv_dx, w.dv_dx)
                    && close(g.dv_dy, w.dv_dy),
                "pixel ({}, {y}): row {g:?} vs footprint {w:?}",
                x0 as usize + k
            );
        }
    }
}

fn interior_points() -> impl Strategy<Value = Vec<DVec2>> {
    prop::collection::vec((0.0..DOMAIN, 0.0..DOMAIN).prop_map(|(x, y)| v(x, y)), 8)
}

// --- Homography -------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn both_routes_map_point_pairs_and_agree(src in convex_quad_strategy(), dst in convex_quad_strategy()) {
        let closed = Homography::quad_to_quad(src, dst).unwrap();
        let solved = Homography::from_point_pairs(src, dst).unwrap();
        // Quads with 200:1 edge ratios amplify rounding: the worst seen in 20,000 cases was
        // 3.5e-12 relative (6.8e-10 px), so 1e-10 relative has ~30x headroom.
        let tol = 1e-10 * scale_of(&dst);
        for (s, d) in src.iter().zip(dst) {
            let a = closed.apply(*s).unwrap();
            let b = solved.apply(*s).unwrap();
            prop_assert!((a - d).length() < tol, "closed form: {s} -> {a}, want {d}");
            prop_assert!((b - d).length() < tol, "solve: {s} -> {b}, want {d}");
        }
        // Same matrix up to a positive scale. Entries are unit-normalized; the worst difference
        // seen in 20,000 cases was 1.1e-13.
        let (a, b) = (unit_rows(&closed), unit_rows(&solved));
        for i in 0..3 {
            for j in 0..3 {
                prop_assert!((a[i][j] - b[i][j]).abs() < 1e-10, "{a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn from_point_pairs_recovers_a_homography(h in homography_strategy(), src in convex_quad_strategy()) {
        // Move the quad into the domain where h is well-conditioned.
        let (lo, hi) = src.iter().fold((DVec2::MAX, DVec2::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let src = src.map(|p| (p - lo) / (hi - lo).max_element() * DOMAIN);
        let dst = src.map(|p| h.apply(p).unwrap());
        let got = Homography::from_point_pairs(src, dst).unwrap();
        let (a, b) = (unit_rows(&h), unit_rows(&got));
        for i in 0..3 {
            for j in 0..3 {
                // Unit-normalized entries; f64 solve of a Hartley-normalized system.
                prop_assert!((a[i][j] - b[i][j]).abs() < 1e-10, "{a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn inverse_after_forward_is_identity(h in homography_strategy(), pts in interior_points()) {
        let inv = h.inverse().unwrap();
        for p in pts {
            let q = h.apply(p).unwrap();
            let back = inv.apply(q).unwrap();
            // Coordinates <= ~1e3, condition of A <= ~16: 1e-9 is ~1e4 ulps of headroom.
            prop_assert!((back - p).length() < 1e-9 * DOMAIN, "{p} -> {q} -> {back}");
            // w stays positive through the inverse.
            prop_assert!(inv.apply_homogeneous(q).z > 0.0);
        }
        let id = unit_rows(&h.then(&inv));
        let k = id[0][0];
        for (i, row) in id.iter().enumerate() {
            for (j, &c) in row.iter().enumerate() {
                let want = if i == j { k } else { 0.0 };
                prop_assert!((c - want).abs() < 1e-12 * DOMAIN, "{id:?}");
            }
        }
    }

    #[test]
    fn then_agrees_with_sequential_application(
        h1 in homography_strategy(), h2 in homography_strategy(), pts in interior_points()
    ) {
        let both = h1.then(&h2);
        for p in pts {
            let seq = h1.apply(p).and_then(|q| h2.apply(q));
            let once = both.apply(p);
            // w of the product is w1·w2, so both are None or both are Some.
            prop_assert_eq!(seq.is_some(), once.is_some());
            if let (Some(a), Some(b)) = (seq, once) {
                prop_assert!((a - b).length() <= 1e-9 * a.length().max(1.0), "{a} vs {b}");
            }
        }
    }

    #[test]
    fn homography_jacobian_matches_finite_differences(h in homography_strategy(), pts in interior_points()) {
        for p in pts {
            assert_jacobian_matches_fd(&h, p.x, p.y);
        }
        for p in [v(10.0, 20.0), v(200.0, 150.0)] {
            let j = h.jacobian(p).unwrap();
            let fp = h.footprint(p.x, p.y).unwrap();
            prop_assert!((j[0][1] as f32 - fp.du_dy).abs() <= 1e-6 * fp.du_dy.abs().max(1.0));
        }
    }

    #[test]
    fn homography_rows_match_pixels(h in homography_strategy(), y in 0u32..256, x0 in 0u32..64) {
        assert_row_matches_pixels(&h, x0, y, 192);
    }

    #[test]
    fn quad_constructors_hit_corners(quad in convex_quad_strategy()) {
        let tol = 1e-9 * scale_of(&quad);
        let sq = Homography::square_to_quad(quad).unwrap();
        let qs = Homography::quad_to_square(quad).unwrap();
        let rect = Homography::rect_to_quad(v(-3.0, 2.0), v(61.0, 34.0), quad).unwrap();
        let rect_corners = [v(-3.0, 2.0), v(61.0, 2.0), v(61.0, 34.0), v(-3.0, 34.0)];
        for k in 0..4 {
            prop_assert!((sq.apply(UNIT_SQUARE[k]).unwrap() - quad[k]).length() < tol);
            prop_assert!((qs.apply(quad[k]).unwrap() - UNIT_SQUARE[k]).length() < 1e-9);
            prop_assert!((rect.apply(rect_corners[k]).unwrap() - quad[k]).length() < tol);
        }
        // w > 0 over the whole square (the quad is this side of the horizon).
        for s in [v(0.5, 0.5), v(0.01, 0.99), v(0.99, 0.2)] {
            prop_assert!(sq.apply_homogeneous(s).z > 0.0);
        }
    }
}

#[test]
fn identity_homography_gives_identity_footprints() {
    for (x, y) in [(0.5, 0.5), (17.5, 3.5)] {
        let fp = Homography::IDENTITY.footprint(x, y).unwrap();
        assert_eq!(fp, Footprint::identity(x as f32, y as f32));
    }
    let s = Homography::translation(0.5, -2.0).then(&Homography::scale(2.0, 3.0));
    let fp = s.footprint(1.5, 2.5).unwrap();
    assert_eq!((fp.u, fp.v, fp.du_dx, fp.dv_dy, fp.det()), (4.0, 1.5, 2.0, 3.0, 6.0));
    assert!(s.is_affine());
}

#[test]
fn w_at_or_below_zero_gives_none_in_rows_too() {
    // Horizon at x = 100: w = 1 - x/100.
    let h = Homography::from_rows([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-0.01, 0.0, 1.0]]).unwrap();
    let mut row = vec![None; 200];
    h.row_footprints(0, 10, &mut row);
    assert!(row[..100].iter().all(Option::is_some));
    assert!(row[100..].iter().all(Option::is_none));
    assert_row_matches_pixels(&h, 0, 10, 99);
    assert!(h.texture_point(150.0, 0.0).is_none());
    // Nearly at the horizon the footprint is huge but finite, or None; never non-finite.
    for x in [99.999_999, 99.999_999_999_9, 100.0 - 1e-13] {
        if let Some(fp) = h.footprint(x, 0.0) {
            assert!(fp.is_finite());
        }
    }
}

#[test]
fn horizon_crossing_point_pairs_are_rejected() {
    // w = 1 - x/100 changes sign inside the source quad.
    let h = Homography::from_rows([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-0.01, 0.0, 1.0]]).unwrap();
    let src = [v(50.0, 0.0), v(150.0, 0.0), v(150.0, 50.0), v(50.0, 50.0)];
    let dst = src.map(|p| {
        let q = h.apply_homogeneous(p);
        v(q.x / q.z, q.y / q.z)
    });
    let e = Homography::from_point_pairs(src, dst).unwrap_err();
    assert!(matches!(e, Error::Degenerate { .. }) && e.to_string().contains("horizon"), "{e}");
    assert!(e.to_string().starts_with("src:"), "{e}");
}

#[test]
fn degenerate_quads_are_reported_by_name() {
    let ok = [v(0.0, 0.0), v(4.0, 0.0), v(4.0, 3.0), v(0.0, 3.0)];
    let collinear = [v(0.0, 0.0), v(2.0, 0.0), v(4.0, 0.0), v(0.0, 3.0)];
    let bow_tie = [v(0.0, 0.0), v(4.0, 3.0), v(4.0, 0.0), v(0.0, 3.0)];
    let dart = [v(0.0, 0.0), v(4.0, 0.0), v(1.0, 1.0), v(0.0, 4.0)];
    let non_finite = [v(0.0, 0.0), v(f64::NAN, 0.0), v(4.0, 3.0), v(0.0, 3.0)];
    let cases = [(collinear, "collinear"), (bow_tie, "cross"), (dart, "convex"), (non_finite, "not finite")];
    for (bad, why) in cases {
        let check = |e: Error, name: &str| {
            let msg = e.to_string();
            assert!(matches!(e, Error::Degenerate { .. }), "{msg}");
            assert!(msg.starts_with(&format!("{name}: degenerate:")) && msg.contains(why), "{msg}");
        };
        check(validate_quad("--quad", &bad).unwrap_err(), "--quad");
        check(Homography::square_to_quad(bad).unwrap_err(), "quad");
        check(Homography::quad_to_square(bad).unwrap_err(), "quad");
        check(Homography::rect_to_quad(v(0.0, 0.0), v(1.0, 1.0), bad).unwrap_err(), "quad");
        check(Homography::quad_to_quad(bad, ok).unwrap_err(), "src");
        check(Homography::quad_to_quad(ok, bad).unwrap_err(), "dst");
    }
    // The general solve accepts non-convex point sets but not collinear or non-finite ones.
    for (bad, why) in [(collinear, "collinear"), (non_finite, "not finite")] {
        let e = Homography::from_point_pairs(bad, ok).unwrap_err();
        assert!(e.to_string().starts_with("src: degenerate:") && e.to_string().contains(why), "{e}");
        let e = Homography::from_point_pairs(ok, bad).unwrap_err();
        assert!(e.to_string().starts_with("dst: degenerate:") && e.to_string().contains(why), "{e}");
    }
    let coincident = [v(0.0, 0.0), v(0.0, 0.0), v(4.0, 3.0), v(0.0, 3.0)];
    assert!(validate_quad("q", &coincident).is_err());
    let e = Homography::rect_to_quad(v(0.0, 0.0), v(0.0, 1.0), ok).unwrap_err();
    assert!(e.to_string().starts_with("max:"), "{e}");
}

#[test]
fn singular_matrices_are_reported_by_name() {
    let e = Homography::from_rows([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]).unwrap_err();
    assert!(matches!(e, Error::Singular { .. }) && e.to_string().starts_with("homography:"), "{e}");
    let e = Homography::from_rows([[1.0, 0.0, 0.0], [0.0, f64::INFINITY, 0.0], [0.0, 0.0, 1.0]]).unwrap_err();
    assert!(matches!(e, Error::Singular { .. }) && e.to_string().starts_with("homography:"), "{e}");
    let e = Affine::from_rows([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]).unwrap_err();
    assert!(matches!(e, Error::Singular { .. }) && e.to_string().starts_with("affine:"), "{e}");
    assert!(Homography::scale(1.0, 0.0).inverse().is_err());
}

// --- Affine -----------------------------------------------------------------------------------

fn affine_strategy() -> impl Strategy<Value = Affine> {
    homography_strategy().prop_map(|h| {
        let [r0, r1, _] = h.rows();
        Affine::from_rows([r0, r1]).unwrap()
    })
}

proptest! {
    #[test]
    fn affine_matches_its_homography(a in affine_strategy(), b in affine_strategy(), pts in interior_points()) {
        let (ha, hb) = (a.to_homography(), b.to_homography());
        let ab = a.then(&b);
        let inv = a.inverse().unwrap();
        for p in pts {
            let tol = 1e-10 * DOMAIN * 16.0;
            prop_assert!((ha.apply(p).unwrap() - a.apply(p)).length() < tol);
            prop_assert!((ab.apply(p) - hb.apply(ha.apply(p).unwrap()).unwrap()).length() < tol);
            prop_assert!((inv.apply(a.apply(p)) - p).length() < tol);
            assert_jacobian_matches_fd(&a, p.x, p.y);
        }
        prop_assert!(ha.then(&hb).is_affine());
        prop_assert!(ha.inverse().unwrap().is_affine());
    }

    #[test]
    fn affine_rows_match_pixels(a in affine_strategy(), y in 0u32..256, x0 in 0u32..64) {
        assert_row_matches_pixels(&a, x0, y, 192);
    }

    #[test]
    fn affine_from_triangles_maps_vertices(q in convex_quad_strategy(), r in convex_quad_strategy()) {
        let (src, dst) = ([q[0], q[1], q[2]], [r[0], r[1], r[2]]);
        let a = Affine::from_triangles(src, dst).unwrap();
        for (s, d) in src.iter().zip(dst) {
            prop_assert!((a.apply(*s) - d).length() < 1e-9 * scale_of(&dst));
        }
    }
}

// --- Bilinear patch ---------------------------------------------------------------------------

/// True when `p` is inside the convex quad by at least `margin` from every edge line.
fn inside_convex(q: &[DVec2; 4], p: DVec2, margin: f64) -> bool {
    let signed: Vec<f64> = (0..4)
        .map(|k| {
            let (a, b) = (q[k], q[(k + 1) % 4]);
            (b - a).perp_dot(p - a) / (b - a).length()
        })
        .collect();
    signed.iter().all(|&d| d > margin) || signed.iter().all(|&d| d < -margin)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn bilinear_inverse_round_trips(
        quad in convex_quad_strategy(),
        sts in prop::collection::vec((0.0f64..=1.0, 0.0f64..=1.0), 16),
    ) {
        let patch = BilinearPatch::new(quad).unwrap();
        // The patch's corner order is p00, p10, p11, p01: the quad's order.
        for (s, t) in sts.into_iter().chain([(0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0), (0.5, 0.5)]) {
            let st = v(s, t);
            let p = patch.forward(st);
            let back = patch.inverse(p);
            prop_assert!(back.is_some(), "{st} -> {p} has no inverse on {quad:?}");
            let back = back.unwrap();
            // Worst seen in 20,000 quads x 81 points: 1.7e-13 px and 1.7e-13 in (s, t), even on
            // receding trapezoids that squeeze s 100x near t = 1; 1e-11 relative / 1e-10 leave
            // ample headroom.
            prop_assert!((patch.forward(back) - p).length() < 1e-11 * scale_of(&quad), "{st} -> {back}");
            prop_assert!((back - st).length() < 1e-10, "{st} -> {p} -> {back} on {quad:?}");
        }
    }

    #[test]
    fn bilinear_inverse_is_none_outside_and_some_inside(
        quad in convex_quad_strategy(),
        pts in prop::collection::vec((-0.2f64..1.2, -0.2f64..1.2), 32),
    ) {
        let patch = BilinearPatch::new(quad).unwrap();
        let (lo, hi) = quad.iter().fold((DVec2::MAX, DVec2::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let margin = 1e-6 * (hi - lo).max_element();
        for (a, b) in pts {
            let p = lo + (hi - lo) * v(a, b);
            match patch.inverse(p) {
                Some(st) => prop_assert!((patch.forward(st) - p).length() < 1e-9 * scale_of(&quad)),
                None => prop_assert!(!inside_convex(&quad, p, margin), "{p} inside {quad:?} but no inverse"),
            }
            if !inside_convex(&quad, p, -margin) {
                prop_assert!(patch.inverse(p).is_none(), "{p} outside {quad:?} but inverted");
            }
        }
    }

    #[test]
    fn bilinear_mapping_jacobian_matches_finite_differences(
        quad in convex_quad_strategy(),
        sts in prop::collection::vec((0.05f64..0.95, 0.05f64..0.95), 8),
    ) {
        let patch = BilinearPatch::new(quad).unwrap();
        let map = BilinearMapping::new(patch, v(0.0, 0.0), v(512.0, 256.0)).unwrap();
        for (s, t) in sts {
            let p = patch.forward(v(s, t));
            // Stay clear of the boundary so the finite-difference stencil is inside.
            if inside_convex(&quad, p, 0.01) {
                assert_jacobian_matches_fd(&map, p.x, p.y);
            }
        }
    }
}

#[test]
fn bilinear_mapping_rows_match_pixels_and_stop_at_the_edge() {
    let patch = BilinearPatch::new([v(10.0, 5.0), v(230.0, 30.0), v(200.0, 240.0), v(40.0, 180.0)]).unwrap();
    let map = BilinearMapping::new(patch, v(0.0, 0.0), v(128.0, 128.0)).unwrap();
    for y in [5, 60, 120, 200] {
        assert_row_matches_pixels(&map, 0, y, 256);
    }
    assert!(map.footprint(5.0, 100.0).is_none());
    // Corner (0,0) of the texture at the first corner.
    let uv = map.texture_point(10.0, 5.0).unwrap();
    assert!(uv.length() < 1e-9);
}

// --- Triangle ---------------------------------------------------------------------------------

proptest! {
    #[test]
    fn triangle_jacobians_match_finite_differences_and_rows(
        quad in convex_quad_strategy(),
        w in prop::array::uniform3(0.2f64..20.0),
        sts in prop::collection::vec((0.05f64..0.9, 0.05f64..0.9), 8),
    ) {
        let screen = [quad[0], quad[1], quad[2]];
        let texture = [v(0.0, 0.0), v(256.0, 0.0), v(256.0, 256.0)];
        let step = 1e-5 * (0..3).map(|k| screen[k].distance(screen[(k + 1) % 3])).fold(f64::MAX, f64::min);
        for tri in [Triangle::affine(screen, texture).unwrap(), Triangle::perspective(screen, w, texture).unwrap()] {
            for (b, c) in sts.iter().copied().filter(|(b, c)| b + c < 0.95) {
                let p = screen[0] + (screen[1] - screen[0]) * b + (screen[2] - screen[0]) * c;
                prop_assert!(tri.contains(p));
                // Step relative to the triangle: tiny triangles with strong perspective have
                // large second derivatives.
                let fd = fd_jacobian(&tri.texture_from_screen(), p.x, p.y, step).unwrap();
                let fp = tri.footprint(p.x, p.y).unwrap();
                let norm = fd.iter().flatten().fold(0.0f64, |a, c| a.max(c.abs()));
                let got = [[fp.du_dx, fp.du_dy], [fp.dv_dx, fp.dv_dy]].map(|r| r.map(f64::from));
                for i in 0..2 {
                    for j in 0..2 {
                        prop_assert!(
                            (got[i][j] - fd[i][j]).abs() <= 1e-5 * norm.max(1e-3),
                            "J[{}][{}] at {}: analytic {:?} vs fd {:?}",
                            i,
                            j,
                            p,
                            got,
                            fd
                        );
                    }
                }
            }
            let (lo, hi) = screen.iter().fold((DVec2::MAX, DVec2::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
            let y = ((lo.y + hi.y) / 2.0).max(0.0) as u32;
            let x0 = lo.x.max(0.0) as u32;
            assert_row_matches_pixels(&tri, x0, y, (hi.x - lo.x).max(1.0) as usize + 2);
        }
    }
}

#[test]
fn triangle_is_none_outside() {
    let tri = Triangle::affine(
        [v(0.0, 0.0), v(100.0, 0.0), v(0.0, 100.0)],
        [v(0.0, 0.0), v(64.0, 0.0), v(0.0, 64.0)],
    )
    .unwrap();
    assert!(tri.footprint(60.0, 60.0).is_none());
    let fp = tri.footprint(25.0, 25.0).unwrap();
    // f32 storage: 1e-6.
    for (got, want) in [(fp.u, 16.0), (fp.v, 16.0), (fp.du_dx, 0.64), (fp.dv_dy, 0.64), (fp.du_dy, 0.0)] {
        assert!((got - want).abs() < 1e-6, "{fp:?}");
    }
    let mut row = vec![None; 120];
    tri.row_footprints(0, 50, &mut row);
    assert!(row[..50].iter().all(Option::is_some) && row[50..].iter().all(Option::is_none));
}
