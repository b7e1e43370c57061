//! The EWA sum on one level (Greene & Heckbert 1986; ALGORITHMS.md §3): the texels under an
//! ellipse, line by line over each line's exact span, weighted by the kernel as a function of
//! the ellipse's quadratic form.

use glam::{DVec4, Vec4};

use crate::filter::ellipse::Ellipse;
use crate::filter::ewa::line::{Columns, Lines, Rows, Run, Span, WindowColumns, WindowRows};
use crate::filter::ewa::parallelogram::Parallelogram;
use crate::filter::ewa::weights::{Profile, Weights, WithProfile, SEGMENT};
use crate::filter::mip::{bilerp, bilinear_split};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture, WideRows};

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
pub(super) fn first_inside(lo: f64) -> i32 {
    round_i32(lo + 0.5)
}

/// `⌊hi⌋`, except that an integer `hi` may give `hi − 1`, as [`first_inside`].
#[inline(always)]
pub(super) fn last_inside(hi: f64) -> i32 {
    round_i32(hi - 0.5)
}

/// `⌊x⌋` for `|x| < 2^31`, exactly (a point's texel, where the tie matters).
#[inline(always)]
pub(super) fn floor_i32(x: f64) -> i32 {
    let r = round_i32(x);
    r - i32::from(f64::from(r) > x)
}

/// An upper bound on the texels one walk of [`filtered`] reads for the ellipse `m` (the
/// reconstruction term already added; a signed kernel's fallback walks twice), from its own
/// geometry: `π a b + 2 hu + 2 hv + 1`.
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

/// `reads ≤ texel_bound(m)`, out of line: only walks past their level's cap ask.
#[cold]
#[inline(never)]
fn within_bound(reads: f64, m: &Ellipse) -> bool {
    reads <= texel_bound(m)
}

/// The most texels the parallelogram walk reads (more go the line walk): its f32 sums stay
/// within about `2^-14` of the f64 ones.
const PARALLELOGRAM_READS: f64 = 1024.0;

/// Bounding-box half-widths at or past this (texels) are not evaluated (NaN included): the
/// callers' cost caps keep every ellipse below it, and `|centre ± half-width| < 2^31` keeps the
/// rounding helpers exact.
const MAX_HALF_WIDTH: f64 = (1u64 << 28) as f64;

/// One level's weighted sum `Σ w·T`, weight sum `Σ w` and, for kernels with negative lobes
/// ([`Profile::SIGNED`]; 0 otherwise), magnitude `Σ |w|`.
enum Sums {
    /// From the parallelogram walk: f32 (at most [`PARALLELOGRAM_READS`] terms).
    Box(Vec4, f32, f32),
    /// From the line path: f64 totals of f32 segment sums.
    Lines(DVec4, f64, f64),
}

/// The EWA value over `texture` for an ellipse `m` (level texels², the reconstruction term
/// `+s² I` already added, `s ≥ 1` [`Weights::support`], so `det m ≥ 1`) centred at `(uc, vc)`
/// in texel-centre coordinates (texel `i`'s centre is at `uc = i`), weighted by `weights`.
/// `cap` is the caller's read bound for this walk (0 for none but [`texel_bound`]'s).
///
/// Two walks, the same weights `W(Q)` of the same texels up to f32 rounding:
/// - **parallelogram**, for polynomial weights ([`Profile::BOX`]) when it reads at most `cap`
///   texels or as many as [`texel_bound`] allows (and at most [`PARALLELOGRAM_READS`]): lines
///   each over the fixed half-width `h = √(det/m11)` around its centre `U* = m01·V/m11` (the
///   ellipse's widest chord, so the lines tile a parallelogram holding the ellipse), weight 0
///   where `Q ≥ 1`: no square root per line, and about `4/π` of the ellipse's texels read.
///   For a short polynomial on a CPU with AVX2 and FMA the lines are rows of at most 32
///   texels ([`Parallelogram::rows`]): read straight from the level where the walk lies
///   inside it, from `wide` (a small level's widened rows, [`Texture::wide_rows`]) where it
///   lies within their apron, copied across the edge otherwise. Else they run along the longer
///   bounding-box side.
/// - **lines** otherwise (large round ellipses, tables), along the longer bounding-box side
///   (rows when wider than tall, columns otherwise), so few lines pay the per-line set-up:
///   row `j` (offset `V = j − vc`) meets the ellipse `Q < 1` in the exact interval
///   `U ∈ U* ± h` with `U* = m01·V/m11` and `h = √((1 − V²/m11)·det/m11)`, found in f64;
///   inside it `Q = a (U − U*)² + V²/m11` with `a = m11/det`, evaluated directly per texel in
///   f32 from `t = U − U*` (no running sums, so no drift along long rows: `Q` is within about
///   `2^-22` of exact everywhere). Columns are
///   the same with `u` and `v` exchanged. Segments of up to 64 texels are summed in f32, the
///   totals in f64 (a level-0 lookup may sum 65 536 texels).
///
/// Each line is read as slices of the level ([`Texture::row_piece`], [`Texture::column_piece`]:
/// one when it lies inside it, periodic axes moved by whole periods; two across a repeat
/// period's end), texel by texel through [`Texture::fetch`] past an edge, and its weights are made four at a time
/// ([`Profile::at`]) and used from registers. Wrap modes apply; one multiply is counted per
/// texel. An ellipse past [`MAX_HALF_WIDTH`] (or NaN) reads nothing and sums to 0.
///
/// Then `Σ w·T / Σ w` ([`normalize`]). For kernels with negative lobes
/// ([`Weights::lobes`]) the sums also track `Σ|w|`, and a sum with `Σw < τ Σ|w|` is replaced by
/// the same walk with the default Gaussian's weights ([`Weights::fallback`]): a convex
/// combination, at most as many reads again (the bound's derivation is on
/// [`crate::filter::ewa::weights::Lobes`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn filtered<P: Probe>(
    texture: &Texture,
    weights: &Weights,
    m: &Ellipse,
    uc: f64,
    vc: f64,
    cap: f64,
    wide: Option<&WideRows>,
    probe: &mut P,
) -> Rgba {
    struct Job<'a, 'p, P> {
        lookup: Lookup<'a>,
        weights: &'a Weights,
        probe: &'p mut P,
    }
    impl<P: Probe> WithProfile for Job<'_, '_, P> {
        type Output = Rgba;
        #[inline(always)]
        fn run<W: Profile>(self, profile: &W) -> Rgba {
            let sums = accumulate_with(&self.lookup, profile, self.probe);
            if W::SIGNED {
                normalize_signed(sums, &self.lookup, self.weights, self.probe)
            } else {
                normalize(sums, &self.lookup, self.probe)
            }
        }
    }
    let lookup = Lookup { texture, m, uc, vc, cap, wide };
    weights.with(Job { lookup, weights, probe })
}

/// The arguments of [`filtered`] but the weights and the probe.
struct Lookup<'a> {
    texture: &'a Texture,
    m: &'a Ellipse,
    uc: f64,
    vc: f64,
    cap: f64,
    wide: Option<&'a WideRows>,
}

/// [`filtered`] for one weight representation.
#[inline(always)]
fn accumulate_with<P: Probe, W: Profile>(lookup: &Lookup<'_>, weights: &W, probe: &mut P) -> Sums {
    let &Lookup { texture, m, uc, vc, cap, wide } = lookup;
    if !(m.m00 < MAX_HALF_WIDTH * MAX_HALF_WIDTH && m.m11 < MAX_HALF_WIDTH * MAX_HALF_WIDTH) {
        return Sums::Lines(DVec4::ZERO, 0.0, 0.0);
    }
    let (hu, hv) = (m.m00.sqrt(), m.m11.sqrt());
    let uc = uc.clamp(-CENTRE_LIMIT, CENTRE_LIMIT);
    let vc = vc.clamp(-CENTRE_LIMIT, CENTRE_LIMIT);
    if W::BOX {
        // The exact spans' bound only where the cap does not already allow the walk.
        let allowed = |reads: f64| reads <= PARALLELOGRAM_READS && (reads <= cap || within_bound(reads, m));
        let along_rows = || Parallelogram::new(m.m00, m.m01, m.m11, uc, vc, hv);
        // The walk along rows, kept for the lines below when the row walk does not take it.
        let mut rows = None;
        if let Some(poly) = weights.short() {
            let walk = along_rows();
            if allowed(walk.reads) {
                if let Some((sum, weight)) = walk.rows(texture, wide, poly, probe) {
                    return Sums::Box(sum, weight, 0.0);
                }
            }
            rows = Some(walk);
        }
        let walk = match m.m00 >= m.m11 {
            true => rows.unwrap_or_else(along_rows),
            false => Parallelogram::new(m.m11, m.m01, m.m00, vc, uc, hu),
        };
        if allowed(walk.reads) {
            let (sum, weight, magnitude) = walk.sums(texture, m.m00 >= m.m11, weights, probe);
            return Sums::Box(sum, weight, magnitude);
        }
    }
    let (x0, x1) = (first_inside(uc - hu), last_inside(uc + hu));
    let (y0, y1) = (first_inside(vc - hv), last_inside(vc + hv));
    // Inside the level (nearly always): lines are slices of one window, no wrap logic per line.
    // A line's span is inside the box up to f64 rounding of its ends (far below a texel), so
    // within one texel of it: the margin keeps every span whole.
    let window = texture.window(x0 - 1, x1 + 1, y0 - 1, y1 + 1);
    let (sum, weight, magnitude) = match (m.m00 >= m.m11, window) {
        (true, Some(w)) => lines(m.m00, m.m01, m.m11, uc, vc, weights, probe, WindowRows(w)),
        (false, Some(w)) => lines(m.m11, m.m01, m.m00, vc, uc, weights, probe, WindowColumns(w)),
        (true, None) => lines(m.m00, m.m01, m.m11, uc, vc, weights, probe, Rows(texture)),
        (false, None) => lines(m.m11, m.m01, m.m00, vc, uc, weights, probe, Columns(texture)),
    };
    Sums::Lines(sum, weight, magnitude)
}

/// The line walk of [`filtered`]: lines along the first coordinate `x` (centre `xc`)
/// stacked along the second, `y` (centre `yc`), for the ellipse `[[mxx, mxy], [mxy, myy]]` in
/// `(x, y)`. Returns `(Σ w·T, Σ w, Σ |w|)`, the last 0 unless [`Profile::SIGNED`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lines<P: Probe, W: Profile, L: Lines>(
    mxx: f64,
    mxy: f64,
    myy: f64,
    xc: f64,
    yc: f64,
    weights: &W,
    probe: &mut P,
    lines: L,
) -> (DVec4, f64, f64) {
    let det = (mxx * myy - mxy * mxy).max(0.0);
    let inv_myy = 1.0 / myy;
    let slope = mxy * inv_myy;
    let half_chord = (det * inv_myy).sqrt();
    // Q = a t² + k along each line; s = 2Q − 1.
    let a2 = Vec4::splat((2.0 * myy / det) as f32);
    let hy = myy.sqrt();
    let (y0, y1) = (first_inside(yc - hy), last_inside(yc + hy));
    let mut total = DVec4::ZERO;
    let (mut total_weight, mut total_magnitude) = (0f64, 0f64);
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
        let k2 = Vec4::splat((2.0 * k - 1.0) as f32);
        // Segments of at most SEGMENT texels (|x1| < 2^30, so no overflow).
        let mut start = x0;
        while start <= x1 {
            let end = x1.min(start + (SEGMENT as i32 - 1));
            let n = end - start + 1;
            probe.multiplies(n as u32);
            let run = Run { weights, a2, k2, t0: t0 + (start - x0) as f32 };
            let (s, w, a) = lines.sum(Span { x0: start, x1: end, y }, probe, run);
            total += s.as_dvec4();
            total_weight += f64::from(w.element_sum());
            if W::SIGNED {
                total_magnitude += f64::from(a.element_sum());
            }
            start = end + 1;
        }
    }
    (total, total_weight, total_magnitude)
}

/// `Σ w·T / Σ w` for a non-negative kernel's sums, or, when nothing was weighted (`Σ w ≤ 0`:
/// nothing read, a degenerate ellipse), the bilinear value at the centre: 4 more reads, a
/// convex combination.
#[inline(always)]
fn normalize<P: Probe>(sums: Sums, lookup: &Lookup<'_>, probe: &mut P) -> Rgba {
    match sums {
        Sums::Box(sum, weight, _) => normalized(sum, weight, lookup.texture, lookup.uc, lookup.vc, probe),
        Sums::Lines(sum, weight, _) if weight > 0.0 => {
            probe.multiplies(1);
            (sum * weight.recip()).as_vec4()
        }
        _ => bilinear_at(lookup.texture, lookup.uc, lookup.vc, probe),
    }
}

/// [`normalize`] for f32 sums `(Σ w·T, Σ w)` over `texture` around `(uc, vc)` (texel-centre
/// coordinates).
#[inline(always)]
pub(super) fn normalized<P: Probe>(
    sum: Vec4,
    weight: f32,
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

/// `Σ w·T / Σ w` for a signed kernel's sums when `Σ w ≥ τ Σ|w|` (so the overshoot is at most
/// `K`, [`crate::filter::ewa::weights::Lobes`]), else the default Gaussian's EWA over the same
/// ellipse (convex).
#[inline(always)]
fn normalize_signed<P: Probe>(sums: Sums, lookup: &Lookup<'_>, weights: &Weights, probe: &mut P) -> Rgba {
    let threshold = weights.lobes().map_or(0.0, |l| l.threshold);
    match sums {
        Sums::Box(sum, weight, magnitude) if weight > 0.0 && weight >= threshold as f32 * magnitude => {
            probe.multiplies(1);
            sum * weight.recip()
        }
        Sums::Lines(sum, weight, magnitude) if weight > 0.0 && weight >= threshold * magnitude => {
            probe.multiplies(1);
            (sum * weight.recip()).as_vec4()
        }
        _ => cancelled(lookup, weights, probe),
    }
}

/// The fallback of [`normalize_signed`]: the same walk with [`Weights::fallback`].
#[cold]
#[inline(never)]
fn cancelled<P: Probe>(lookup: &Lookup<'_>, weights: &Weights, probe: &mut P) -> Rgba {
    match weights.fallback() {
        Some(gaussian) => {
            let &Lookup { texture, m, uc, vc, cap, wide } = lookup;
            filtered(texture, gaussian, m, uc, vc, cap, wide, probe)
        }
        None => bilinear_at(lookup.texture, lookup.uc, lookup.vc, probe),
    }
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
    use crate::kernel::Kernel;
    use crate::texture::WrapMode;
    use crate::Image;

    /// The robust normalisation on its own, without the widened support: Catmull-Rom over the
    /// unit disc (the `+1` ellipse of a magnified footprint, where its core is half a texel
    /// wide) at a grid of centres on a noise texture. Where the directly computed f64 sums have
    /// `Σw ≥ τ Σ|w|` (with a margin of 0.01 for the f32 weights, within 4e-5 of the kernel) the
    /// output is `Σ w·T/Σw` within `1e-4·Σ|w|/Σw`; where `Σw < τ Σ|w|` (less the margin) it is the Gaussian's
    /// `Σ w·T/Σw` within 1e-5 (its polynomial's 2e-6 accuracy). Both cases occur, and every
    /// output is within the stated bound `K` of the texels' range `[0, 1)`.
    #[test]
    fn cancelled_sums_fall_back_to_the_gaussian_and_stay_bounded() {
        let mut uniform = crate::filter::ewa::uniform(7);
        let mut next = move || uniform() as f32;
        let image = Image::from_fn(16, 16, |_, _| Vec4::new(next(), next(), next(), 1.0)).unwrap();
        let texture = Texture::new(image.clone(), WrapMode::default());
        let kernel = Kernel::CatmullRom;
        let weights = Weights::new(kernel);
        let lobes = *weights.lobes().expect("catmull-rom has negative lobes");
        let disc = Ellipse { m00: 1.0, m01: 0.0, m11: 1.0 };
        // The f64 sums of `k` over the unit disc at (uc, vc).
        let direct = |uc: f64, vc: f64, k: &dyn Fn(f64) -> f64| {
            let (mut sum, mut weight, mut magnitude) = (DVec4::ZERO, 0.0, 0.0);
            for j in 4..12 {
                for i in 4..12 {
                    let q = (f64::from(i) - uc).powi(2) + (f64::from(j) - vc).powi(2);
                    if q < 1.0 {
                        let w = k(q);
                        sum += w * image.get(i as u32, j as u32).as_dvec4();
                        weight += w;
                        magnitude += w.abs();
                    }
                }
            }
            (sum, weight, magnitude)
        };
        let (mut divided, mut fell_back) = (0, 0);
        for a in 0..40 {
            for b in 0..40 {
                // Off the grid of rational offsets, so no texel lies on the rim (`Q = 1`), where
                // the Gaussian's weight jumps from e^−2 to 0.
                let (uc, vc) = (7.0 + (f64::from(a) + 0.371) / 40.0, 7.0 + (f64::from(b) + 0.613) / 40.0);
                let out = filtered(&texture, &weights, &disc, uc, vc, 0.0, None, &mut crate::probe::NoProbe);
                let k = lobes.overshoot as f32;
                assert!(
                    out.is_finite() && out.min_element() >= -k - 1e-4 && out.max_element() <= 1.0 + k + 1e-4
                );
                let (sum, weight, magnitude) = direct(uc, vc, &|q| kernel.eval(q.sqrt() * 2.0));
                if weight > (lobes.threshold + 0.01) * magnitude {
                    let err = (out.as_dvec4() - sum / weight).abs().max_element();
                    assert!(err <= 1e-4 * magnitude / weight, "({uc}, {vc}): {err}");
                    divided += 1;
                } else if weight < (lobes.threshold - 0.01) * magnitude {
                    let (sum, weight, _) = direct(uc, vc, &|q| (-2.0 * q).exp());
                    let err = (out.as_dvec4() - sum / weight).abs().max_element();
                    assert!(err <= 1e-5, "({uc}, {vc}): {err} from the gaussian");
                    fell_back += 1;
                }
            }
        }
        assert!(divided > 100 && fell_back > 100, "divided {divided}, fell back {fell_back}");
    }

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
