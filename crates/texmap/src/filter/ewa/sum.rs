//! The EWA sum on one level (Greene & Heckbert 1986; ALGORITHMS.md §3): the texels under an
//! ellipse, line by line over each line's exact span, weighted by the kernel as a function of
//! the ellipse's quadratic form.

use glam::{DVec4, Vec4};

use crate::filter::ellipse::Ellipse;
use crate::filter::ewa::weights::{Short, Weights, SEGMENT};
use crate::filter::mip::{bilerp, bilinear_split};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// Texel-centre coordinates are clamped to `±2^29` before indexing. Periodic axes are reduced
/// to one period first, so this only moves clamp and border axes; an ellipse evaluated here
/// has semi-axes below `2^28` texels (the cost caps guarantee it), so a centre that far out
/// keeps the whole ellipse past the edge, where clamp and border read the same values at any
/// distance: the clamp changes nothing.
const CENTRE_LIMIT: f64 = (1u64 << 29) as f64;

/// `1.5·2^52`: `x + MAGIC64` rounds an f64 below `2^51` to an integer held in the low
/// mantissa bits (no `cvttsd2si` and its saturation checks, no libm `floor`).
const MAGIC64: f64 = 6_755_399_441_055_744.0;

/// `x` rounded to the nearest integer (ties to even), for `|x| < 2^31`.
#[inline(always)]
fn round_i32(x: f64) -> i32 {
    (x + MAGIC64).to_bits().wrapping_sub(MAGIC64.to_bits()) as i32
}

/// The first integer strictly above `lo` or equal to it: `⌈lo⌉`, except that for an integer
/// `lo` it may give `lo + 1` (ties round to even). Used for span ends, where an integer end is
/// on the rim (`Q = 1`, weight 0): skipping it changes no value. `|lo| < 2^31`.
#[inline(always)]
fn first_inside(lo: f64) -> i32 {
    round_i32(lo + 0.5)
}

/// `⌊hi⌋`, except that an integer `hi` may give `hi − 1`, as [`first_inside`].
#[inline(always)]
fn last_inside(hi: f64) -> i32 {
    round_i32(hi - 0.5)
}

/// `⌊x⌋` for `|x| < 2^31`, exactly (a point's texel, where the tie matters).
#[inline(always)]
fn floor_i32(x: f64) -> i32 {
    let r = round_i32(x);
    r - i32::from(f64::from(r) > x)
}

/// An upper bound on the texels [`accumulate`] reads for the ellipse `m` (the `+1` already
/// added), from its own geometry: `π a b + 2 hu + 2 hv + 1`.
///
/// Why: row `j` reads the integers in its chord, at most `chord_j + 1`; there are at most
/// `2 hv + 1` rows (`hv = √m11`, the half-height); and for the unimodal chord length, the sum
/// of chords at unit spacing is at most the area `π a b = π √det M` plus the longest horizontal
/// chord, `2√(det M / m11) ≤ 2 hu` (`hu = √m00`). NaN for non-finite ellipses.
#[inline]
pub(crate) fn texel_bound(m: &Ellipse) -> f64 {
    let (hu, hv) = m.half_widths();
    std::f64::consts::PI * m.det().sqrt() + 2.0 * (hu + hv) + 1.0
}

/// The weighted sum `Σ w·T` and the weight sum `Σ w` of the EWA over `texture` for an ellipse
/// `m` (level texels², the `+1` already added, so `det m ≥ 1`) centred at `(uc, vc)` in
/// texel-centre coordinates (texel `i`'s centre is at `uc = i`). Segments of up to 64 texels
/// are summed in f32, the totals in f64 (a level-0 lookup may sum 65 536 texels).
///
/// The ellipse is walked along its longer bounding-box side, so each line holds many texels
/// and few lines pay the per-line set-up: rows (through [`Texture::fetch_row`]) when it is
/// wider than tall, columns (through [`Texture::fetch`]) otherwise. Each row `j` (offset
/// `V = j − vc`) meets the ellipse `Q < 1` in the exact interval `U ∈ U* ± h` with
/// `U* = m01·V/m11` and `h = √((1 − V²/m11)·det/m11)`, found in f64; inside it
/// `Q = a (U − U*)² + V²/m11` with `a = m11/det`, evaluated directly per texel in f32 from
/// `t = U − U*` (no running sums, so no drift along long rows: `Q` is within about `2^-22` of
/// exact everywhere). Columns are the same with `u` and `v` exchanged. Wrap modes apply; one
/// multiply is counted per texel.
#[inline(always)]
pub(crate) fn accumulate<P: Probe>(
    texture: &Texture,
    weights: &Weights,
    m: &Ellipse,
    uc: f64,
    vc: f64,
    probe: &mut P,
) -> (DVec4, f64) {
    let uc = uc.clamp(-CENTRE_LIMIT, CENTRE_LIMIT);
    let vc = vc.clamp(-CENTRE_LIMIT, CENTRE_LIMIT);
    if m.m00 >= m.m11 {
        lines(m.m00, m.m01, m.m11, uc, vc, weights, probe, Rows(texture))
    } else {
        lines(m.m11, m.m01, m.m00, vc, uc, weights, probe, Columns(texture))
    }
}

/// How [`lines`] reads the texels `x0..=x1` of line `y`, in order.
trait Lines {
    fn read<P: Probe, F: FnMut(Rgba)>(&self, x0: i32, x1: i32, y: i32, probe: &mut P, f: F);
}

/// Lines are rows: `x = i`, `y = j`.
struct Rows<'a>(&'a Texture);

impl Lines for Rows<'_> {
    #[inline(always)]
    fn read<P: Probe, F: FnMut(Rgba)>(&self, x0: i32, x1: i32, y: i32, probe: &mut P, f: F) {
        self.0.fetch_row(x0, x1, y, probe, f);
    }
}

/// Lines are columns: `x = j`, `y = i`.
struct Columns<'a>(&'a Texture);

impl Lines for Columns<'_> {
    #[inline(always)]
    fn read<P: Probe, F: FnMut(Rgba)>(&self, x0: i32, x1: i32, y: i32, probe: &mut P, mut f: F) {
        // An exclusive range (x1 < 2^30): `RangeInclusive` iterates with an extra check.
        for j in x0..x1 + 1 {
            f(self.0.fetch(y, j, probe));
        }
    }
}

/// [`accumulate`] over lines along the first coordinate `x` (centre `xc`) stacked along the
/// second, `y` (centre `yc`), for the ellipse `[[mxx, mxy], [mxy, myy]]` in `(x, y)`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lines<P: Probe, L: Lines>(
    mxx: f64,
    mxy: f64,
    myy: f64,
    xc: f64,
    yc: f64,
    weights: &Weights,
    probe: &mut P,
    lines: L,
) -> (DVec4, f64) {
    let det = (mxx * myy - mxy * mxy).max(0.0);
    let inv_myy = 1.0 / myy;
    let slope = mxy * inv_myy;
    let half_chord = (det * inv_myy).sqrt();
    // Q = a t² + k along each line.
    let a = (myy / det) as f32;
    let hy = myy.sqrt();
    let (y0, y1) = (first_inside(yc - hy), last_inside(yc + hy));
    // Totals in f64; each segment in f32 with two accumulators each, alternating, which halves
    // the add latency chains.
    let mut total = DVec4::ZERO;
    let mut total_weight = 0f64;
    let mut buffer = [0f32; SEGMENT];
    let mut dy = f64::from(y0) - yc;
    // Exclusive ranges (|y1| < 2^30): `RangeInclusive` iterates with an extra check.
    for y in y0..y1 + 1 {
        // This line's span of the ellipse.
        let k = dy * dy * inv_myy;
        let centre = xc + slope * dy;
        dy += 1.0;
        if k.is_nan() || k >= 1.0 {
            continue;
        }
        let h = half_chord * (1.0 - k).sqrt();
        let (x0, x1) = (first_inside(centre - h), last_inside(centre + h));
        let t0 = (f64::from(x0) - centre) as f32;
        // Segments of at most SEGMENT texels (|x1| < 2^30, so no overflow): the weights
        // first (independent of each other, so they pipeline), then the texels.
        let mut start = x0;
        while start <= x1 {
            let end = x1.min(start + (SEGMENT as i32 - 1));
            let n = (end - start + 1) as usize;
            weights.fill(&mut buffer, n, a, k as f32, t0 + (start - x0) as f32);
            let mut j = 0;
            let mut sums = (Vec4::ZERO, Vec4::ZERO);
            let mut weight = (0f32, 0f32);
            lines.read(start, end, y, probe, |texel| {
                let w = buffer[j % SEGMENT];
                sums = (sums.1, sums.0 + texel * w);
                weight = (weight.1, weight.0 + w);
                j += 1;
            });
            probe.multiplies(n as u32);
            total += (sums.0 + sums.1).as_dvec4();
            total_weight += f64::from(weight.0 + weight.1);
            start = end + 1;
        }
    }
    (total, total_weight)
}

/// The largest `m00` and `m11` (after the `+1`) [`accumulate_small`] takes: bounding-box
/// half-widths up to 7.5 texels, so at most 16 texels a side.
const SMALL_M: f64 = 7.5 * 7.5;

/// [`accumulate`] for small ellipses with polynomial weights ([`Weights::short`]), summing the
/// whole bounding box instead of each line's span; `None` (nothing read) when the ellipse is
/// not small (`m00` or `m11` above 7.5², or not finite) or its box holds more than `max_reads`
/// texels.
///
/// The box `[uc − √m00, uc + √m00] × [vc − √m11, vc + √m11]` holds the ellipse; its at most
/// 16 × 16 texels are read row by row through [`Texture::fetch_row`], each row's 8 or 16
/// weights evaluated as vectors of `Q = a t² + V²/m11` (`t = U − m01·V/m11`, `a = m11/det`,
/// the line form of [`accumulate`], in f32 from f64 offsets of at most 8.5 texels, so `t` is
/// within about 1e-6 texel and `Q` within about 2e-6 of exact) with weight 0 where `Q ≥ 1`. No per-row square root or
/// rounding, and the sums stay in f32 (at most 256 terms). Reads: the box's texels (one
/// multiply each), up to `4 √(m00 m11) + 2(√m00 + √m11) + 1`; the caller's `max_reads` keeps it
/// inside its bound.
#[inline(always)]
pub(crate) fn accumulate_small<P: Probe>(
    texture: &Texture,
    short: &Short,
    m: &Ellipse,
    uc: f64,
    vc: f64,
    max_reads: i32,
    probe: &mut P,
) -> Option<(Vec4, f32)> {
    if !((0.0..=SMALL_M).contains(&m.m00) && (0.0..=SMALL_M).contains(&m.m11)) {
        return None;
    }
    let uc = uc.clamp(-CENTRE_LIMIT, CENTRE_LIMIT);
    let vc = vc.clamp(-CENTRE_LIMIT, CENTRE_LIMIT);
    let (hu, hv) = (m.m00.sqrt(), m.m11.sqrt());
    let (x0, x1) = (first_inside(uc - hu), last_inside(uc + hu));
    let (y0, y1) = (first_inside(vc - hv), last_inside(vc + hv));
    let (nx, ny) = ((x1 - x0 + 1).max(0), (y1 - y0 + 1).max(0));
    if nx * ny > max_reads {
        return None;
    }
    let sums = if nx <= 8 {
        small_box::<P, 2>(texture, short, m, uc, vc, (x0, x1, y0, y1), probe)
    } else {
        small_box::<P, 4>(texture, short, m, uc, vc, (x0, x1, y0, y1), probe)
    };
    probe.multiplies((nx * ny) as u32);
    Some(sums)
}

/// [`accumulate_small`] over the box `x0..=x1 × y0..=y1` with rows of at most `4 C` texels.
#[inline(always)]
fn small_box<P: Probe, const C: usize>(
    texture: &Texture,
    short: &Short,
    m: &Ellipse,
    uc: f64,
    vc: f64,
    (x0, x1, y0, y1): (i32, i32, i32, i32),
    probe: &mut P,
) -> (Vec4, f32) {
    // One division: r = 1/(m11 det), so 1/m11 = det·r and a = m11/det = m11²·r. A degenerate
    // ellipse gives NaN weights, which are 0: the caller's fallback.
    let det = m.det();
    let r = 1.0 / (m.m11 * det);
    let inv_myy = det * r;
    let a2 = Vec4::splat((2.0 * m.m11 * m.m11 * r) as f32);
    let slope = (m.m01 * inv_myy) as f32;
    let inv_myy2 = (2.0 * inv_myy) as f32;
    let dx0 = (f64::from(x0) - uc) as f32;
    let n = Vec4::splat((x1 - x0 + 1) as f32);
    // Lane offsets, and which lanes are in the box (the others do not count toward Σ w).
    let mut du = [Vec4::ZERO; C];
    let mut live = [Vec4::ZERO; C];
    for (c, (du, live)) in du.iter_mut().zip(&mut live).enumerate() {
        let lanes = Vec4::new(0.0, 1.0, 2.0, 3.0) + (4 * c) as f32;
        *du = lanes + dx0;
        *live = Vec4::select(lanes.cmplt(n), Vec4::ONE, Vec4::ZERO);
    }
    let mut dy = (f64::from(y0) - vc) as f32;
    let mut sums = (Vec4::ZERO, Vec4::ZERO);
    let mut weight = Vec4::ZERO;
    let mut w = [Vec4::ZERO; C];
    // Exclusive range (|y1| < 2^30).
    for y in y0..y1 + 1 {
        // s = 2Q − 1 = 2a t² + (2V²/m11 − 1).
        let k2 = Vec4::splat(inv_myy2 * dy * dy - 1.0);
        let centre = Vec4::splat(slope * dy);
        dy += 1.0;
        for c in 0..C {
            let t = du[c] - centre;
            w[c] = short.at(a2 * (t * t) + k2);
            weight += w[c] * live[c];
        }
        // The `C` vectors as `4 C` weights.
        let lanes: [[f32; 4]; C] = w.map(|v| v.to_array());
        let flat = lanes.as_flattened();
        let mut j = 0;
        texture.fetch_row(x0, x1, y, probe, |texel| {
            sums = (sums.1, sums.0 + texel * flat[j & (4 * C - 1)]);
            j += 1;
        });
    }
    (sums.0 + sums.1, weight.element_sum())
}

/// [`normalize`] for [`accumulate_small`]'s f32 sums: one reciprocal, four multiplies.
#[inline(always)]
pub(crate) fn normalize_small<P: Probe>(
    (sum, weight): (Vec4, f32),
    texture: &Texture,
    uc: f64,
    vc: f64,
    probe: &mut P,
) -> Rgba {
    if weight > 0.0 {
        probe.multiplies(1);
        return sum * weight.recip();
    }
    bilinear_at(texture, uc, vc, probe)
}

/// `Σ w·T / Σ w`, or, when the weights cancel to `Σ w ≤ 0` (negative-lobed kernels on tiny
/// ellipses), the bilinear value at the centre: 4 more reads, always a convex combination.
#[inline(always)]
pub(crate) fn normalize<P: Probe>(
    (sum, weight): (DVec4, f64),
    texture: &Texture,
    uc: f64,
    vc: f64,
    probe: &mut P,
) -> Rgba {
    if weight > 0.0 {
        probe.multiplies(1);
        return (sum * weight.recip()).as_vec4();
    }
    bilinear_at(texture, uc, vc, probe)
}

/// Bilinear interpolation of `texture` at texel-centre coordinates `(uc, vc)`.
#[cold]
#[inline(never)]
fn bilinear_at<P: Probe>(texture: &Texture, uc: f64, vc: f64, probe: &mut P) -> Rgba {
    let (u, v) = ((uc + 0.5) as f32, (vc + 0.5) as f32);
    let (i, f) = bilinear_split(Vec4::new(u, v, u, v));
    bilerp(texture.fetch_2x2(i[0], i[1], probe), f.x, f.y, probe)
}

/// The texel containing the point `(u, v)` (texel-edge coordinates) of `texture`, wrap modes
/// applied: 1 read. The filters' answer past the coarsest level, where one texel is the
/// prefiltered average of everything.
#[inline]
pub(crate) fn texel_at<P: Probe>(texture: &Texture, u: f64, v: f64, probe: &mut P) -> Rgba {
    texture.fetch(texel_index(u), texel_index(v), probe)
}

/// The index of the texel containing texel-edge coordinate `x` (clamped to `±2^29`).
#[inline]
pub(crate) fn texel_index(x: f64) -> i32 {
    floor_i32(x.clamp(-CENTRE_LIMIT, CENTRE_LIMIT))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_helpers_bracket_the_span() {
        for k in -4000..4000 {
            let x = f64::from(k) * 0.37 - 0.5;
            assert_eq!(floor_i32(x), x.floor() as i32, "{x}");
            if x.fract() != 0.0 {
                assert_eq!(first_inside(x), x.ceil() as i32, "{x}");
                assert_eq!(last_inside(x), x.floor() as i32, "{x}");
            } else {
                assert!([x as i32, x as i32 + 1].contains(&first_inside(x)), "{x}");
                assert!([x as i32, x as i32 - 1].contains(&last_inside(x)), "{x}");
            }
        }
        for x in [-3.0, -0.0, 0.0, 2.0, -CENTRE_LIMIT, CENTRE_LIMIT, -CENTRE_LIMIT - 0.5] {
            assert_eq!(floor_i32(x), x.floor() as i32, "{x}");
        }
    }
}
