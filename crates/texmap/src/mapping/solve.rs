//! Small dense linear algebra for the mappings: the 3×3 matrix helpers and the general
//! four-point homography solve (DLT with Hartley normalization, ALGORITHMS.md §1.4 route 2).

use glam::DVec2;

/// Hartley's normalization of a point set (zero mean, mean distance √2) and its inverse, as
/// affine 3×3 matrices.
pub(crate) fn hartley(pts: &[DVec2; 4]) -> ([[f64; 3]; 3], [[f64; 3]; 3]) {
    let c = pts.iter().copied().sum::<DVec2>() / 4.0;
    let mean_r = pts.iter().map(|&p| (p - c).length()).sum::<f64>() / 4.0;
    // mean_r > 0: the points are not all coincident (checked by the caller).
    let s = std::f64::consts::SQRT_2 / mean_r;
    let t = [[s, 0.0, -s * c.x], [0.0, s, -s * c.y], [0.0, 0.0, 1.0]];
    let t_inv = [[1.0 / s, 0.0, c.x], [0.0, 1.0 / s, c.y], [0.0, 0.0, 1.0]];
    (t, t_inv)
}

pub(crate) fn apply_affine3(m: &[[f64; 3]; 3], p: DVec2) -> DVec2 {
    DVec2::new(m[0][0] * p.x + m[0][1] * p.y + m[0][2], m[1][0] * p.x + m[1][1] * p.y + m[1][2])
}

/// The null vector of the 8×9 DLT system for `src[k] -> dst[k]`, as a matrix; `None` if the
/// system's rank is below 8.
///
/// Gauss-Jordan with full pivoting: the column left unpivoted is the free unknown, set to 1.
/// Full pivoting never leaves free an unknown whose true value is 0 (its column would then be
/// needed to reach rank 8), so `h22 = 0` is handled without special cases.
pub(crate) fn solve_dlt(src: &[DVec2; 4], dst: &[DVec2; 4]) -> Option<[[f64; 3]; 3]> {
    let mut a = [[0.0f64; 9]; 8];
    for k in 0..4 {
        let (x, y) = (src[k].x, src[k].y);
        let (u, v) = (dst[k].x, dst[k].y);
        a[2 * k] = [x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, -u];
        a[2 * k + 1] = [0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, -v];
    }
    let scale = a.iter().flatten().fold(0.0f64, |acc, c| acc.max(c.abs()));
    let mut cols: [usize; 9] = std::array::from_fn(|j| j);
    for r in 0..8 {
        // Choose the largest remaining entry as pivot.
        let (mut pi, mut pj, mut best) = (r, r, -1.0);
        for (i, row) in a.iter().enumerate().skip(r) {
            for (j, &col) in cols.iter().enumerate().skip(r) {
                if row[col].abs() > best {
                    (pi, pj, best) = (i, j, row[col].abs());
                }
            }
        }
        if best.is_nan() || best <= 1e-12 * scale {
            return None;
        }
        a.swap(r, pi);
        cols.swap(r, pj);
        let pc = cols[r];
        let pivot = a[r][pc];
        let prow = a[r];
        for (i, row) in a.iter_mut().enumerate() {
            if i != r && row[pc] != 0.0 {
                let f = row[pc] / pivot;
                for (c, &pv) in row.iter_mut().zip(prow.iter()) {
                    *c -= f * pv;
                }
            }
        }
    }
    let free = cols[8];
    let mut h = [0.0f64; 9];
    h[free] = 1.0;
    for r in 0..8 {
        h[cols[r]] = -a[r][free] / a[r][cols[r]];
    }
    Some([[h[0], h[1], h[2]], [h[3], h[4], h[5]], [h[6], h[7], h[8]]])
}

// --- 3×3 matrices ---------------------------------------------------------------------------

pub(crate) fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// Transposed cofactor matrix: `adj(m)·m = det(m)·I`.
pub(crate) fn adjoint3(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let [[a, b, c], [d, e, f], [g, h, i]] = *m;
    [
        [e * i - f * h, c * h - b * i, b * f - c * e],
        [f * g - d * i, a * i - c * g, c * d - a * f],
        [d * h - e * g, b * g - a * h, a * e - b * d],
    ]
}

pub(crate) fn mul3(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}
