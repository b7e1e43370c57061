//! Batches of lookups from given footprints: the Python module's `Texture.sample`.

use glam::DVec2;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::filter::{AnyFilter, Filter, FilterVisitor, Pixel};
use crate::mapping::{Footprint, Mapping};
use crate::probe::{CountingProbe, Probe};
use crate::texture::Rgba;

/// Lookups per parallel task.
const CHUNK: usize = 1024;

/// The mapping a lone footprint stands for: affine about pixel `(x, 0)`'s centre, so that the
/// filters which map sub-pixel points (supersampling, Catmull, Feibush) see the footprint's
/// own parallelogram.
struct LocalAffine {
    footprint: Footprint,
    centre: DVec2,
}

impl Mapping for LocalAffine {
    fn texture_point(&self, x: f64, y: f64) -> Option<DVec2> {
        let f = &self.footprint;
        let (dx, dy) = (x - self.centre.x, y - self.centre.y);
        let p = DVec2::new(
            f64::from(f.u) + f64::from(f.du_dx) * dx + f64::from(f.du_dy) * dy,
            f64::from(f.v) + f64::from(f.dv_dx) * dx + f64::from(f.dv_dy) * dy,
        );
        p.is_finite().then_some(p)
    }

    fn footprint(&self, x: f64, y: f64) -> Option<Footprint> {
        let p = self.texture_point(x, y)?;
        Some(Footprint { u: p.x as f32, v: p.y as f32, ..self.footprint })
    }
}

/// Filter one lookup per footprint: `uv[k]` in level-0 texel coordinates (centres at `+0.5`)
/// and `jacobians[k] = [[du_dx, du_dy], [dv_dx, dv_dy]]` (full derivatives, texels per pixel),
/// into `out[k]` (premultiplied linear RGBA); returns the filter's counted work.
///
/// Lookup `k` is pixel `(k mod 2³², 0)` to filters that seed a generator from the pixel, so
/// results do not depend on threading. Entries are looked up two at a time
/// ([`Filter::sample_pair`], which `ewa-mip` interleaves), with the values and counts of one at
/// a time. A non-finite footprint gives the texture's border
/// colour (and counts no lookup), as a pixel with no pre-image does in a warp.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `jacobian` or `out` when the lengths differ from `uv`'s.
pub fn sample_batch(
    filter: &AnyFilter<'_>,
    border: Rgba,
    uv: &[[f32; 2]],
    jacobians: &[[[f32; 2]; 2]],
    out: &mut [Rgba],
) -> Result<CountingProbe> {
    for (name, len) in [("jacobian", jacobians.len()), ("out", out.len())] {
        if len != uv.len() {
            return Err(Error::invalid(name, format!("holds {len} entries, uv holds {}", uv.len())));
        }
    }
    struct Job<'a> {
        border: Rgba,
        uv: &'a [[f32; 2]],
        jacobians: &'a [[[f32; 2]; 2]],
        out: &'a mut [Rgba],
    }
    impl FilterVisitor for Job<'_> {
        type Output = CountingProbe;
        fn visit<F: Filter>(self, f: &F) -> CountingProbe {
            let Job { border, uv, jacobians, out } = self;
            // Lookup `n`'s footprint as the mapping it stands for; `None` where not finite.
            let local = |n: usize| {
                let ([u, v], [[du_dx, du_dy], [dv_dx, dv_dy]]) = (uv[n], jacobians[n]);
                let footprint = Footprint { u, v, du_dx, dv_dx, du_dy, dv_dy };
                let centre = DVec2::new(f64::from(n as u32) + 0.5, 0.5);
                footprint.is_finite().then_some(LocalAffine { footprint, centre })
            };
            let one = |n: usize, m: Option<LocalAffine>, probe: &mut CountingProbe| match m {
                Some(m) => {
                    let value = f.sample(&m.footprint, &Pixel { x: n as u32, y: 0, mapping: &m }, probe);
                    probe.end_lookup();
                    value
                }
                None => border,
            };
            out.par_chunks_mut(CHUNK)
                .enumerate()
                .map(|(chunk, out)| {
                    let mut probe = CountingProbe::new();
                    let (first, len) = (chunk * CHUNK, out.len());
                    // Two at a time, as the screen-order scan asks ([`Filter::sample_pair`]).
                    let mut pairs = out.chunks_exact_mut(2);
                    for (i, pair) in pairs.by_ref().enumerate() {
                        let n = first + 2 * i;
                        match (local(n), local(n + 1)) {
                            (Some(a), Some(b)) => {
                                let pa = Pixel { x: n as u32, y: 0, mapping: &a };
                                let pb = Pixel { x: (n + 1) as u32, y: 0, mapping: &b };
                                let (va, vb) =
                                    f.sample_pair((&a.footprint, &pa), (&b.footprint, &pb), &mut probe);
                                (pair[0], pair[1]) = (va, vb);
                            }
                            (a, b) => {
                                pair[0] = one(n, a, &mut probe);
                                pair[1] = one(n + 1, b, &mut probe);
                            }
                        }
                    }
                    if let [last] = pairs.into_remainder() {
                        let n = first + len - 1;
                        *last = one(n, local(n), &mut probe);
                    }
                    probe
                })
                .reduce(CountingProbe::new, |mut a, b| {
                    a.merge(&b);
                    a
                })
        }
    }
    Ok(filter.visit(Job { border, uv, jacobians, out }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::FilterKind;
    use crate::probe::Probe;
    use crate::texture::{Image, Texture, Wrap, WrapMode};

    #[test]
    fn paired_lookups_equal_lone_ones() {
        // ewa-mip interleaves two lookups (`Filter::sample_pair`): a batch, read two at a time,
        // gives the values and counts of each entry looked up alone (a batch of one), exactly,
        // over varied minifications, rotations and anisotropies, with non-finite entries
        // between them and an odd length.
        let image = Image::from_fn(96, 80, |i, j| {
            Rgba::new((i as f32 * 0.37).sin(), (j as f32 * 0.21).cos(), ((i * j) % 7) as f32 / 7.0, 1.0)
        })
        .unwrap();
        let texture = Texture::new(image, WrapMode::uniform(Wrap::Repeat));
        let filter = FilterKind::EwaMip.build(&texture).unwrap();
        let mut rng = crate::filter::random::PixelRng::new(0, 0, 0, 7);
        let mut next = || rng.next_f64();
        let n = 2 * CHUNK + 77;
        let (mut uv, mut jacobians) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for k in 0..n {
            let (scale, stretch, angle) =
                (0.5 + 12.0 * next(), 1.0 + 20.0 * next(), std::f64::consts::TAU * next());
            let (c, s) = (angle.cos(), angle.sin());
            let (a, b) = (scale * stretch, scale);
            let u = if k % 97 == 5 { f32::NAN } else { (200.0 * next() - 50.0) as f32 };
            uv.push([u, (200.0 * next() - 50.0) as f32]);
            jacobians.push([[(a * c) as f32, (-b * s) as f32], [(a * s) as f32, (b * c) as f32]]);
        }
        let mut batch = vec![Rgba::ZERO; n];
        let probe = sample_batch(&filter, Rgba::splat(-1.0), &uv, &jacobians, &mut batch).unwrap();
        let mut alone = CountingProbe::new();
        for k in 0..n {
            let mut one = [Rgba::ZERO];
            let p = sample_batch(&filter, Rgba::splat(-1.0), &uv[k..k + 1], &jacobians[k..k + 1], &mut one)
                .unwrap();
            alone.merge(&p);
            assert_eq!(batch[k], one[0], "entry {k}");
        }
        assert_eq!(
            (probe.lookups, probe.texel_reads, probe.multiplies, probe.max_texel_reads),
            (alone.lookups, alone.texel_reads, alone.multiplies, alone.max_texel_reads)
        );
        assert!(probe.lookups < n as u64 && probe.texel_reads > 10 * probe.lookups);
    }

    #[test]
    fn batches_equal_single_lookups_and_count_them() {
        let image = Image::from_fn(16, 16, |i, j| Rgba::new(i as f32, j as f32, 0.0, 1.0)).unwrap();
        let texture = Texture::new(image, WrapMode::default());
        let filter = FilterKind::Bilinear.build(&texture).unwrap();
        let uv = [[3.5, 4.5], [7.25, 2.5], [f32::NAN, 0.0]];
        let j = [[[1.0, 0.0], [0.0, 1.0]]; 3];
        let mut out = [Rgba::ZERO; 3];
        let probe = sample_batch(&filter, Rgba::splat(-1.0), &uv, &j, &mut out).unwrap();
        // Bilinear at texel centres and between them: exact in f32 for these values.
        assert_eq!(out[0], Rgba::new(3.0, 4.0, 0.0, 1.0));
        assert_eq!(out[1], Rgba::new(6.75, 2.0, 0.0, 1.0));
        assert_eq!(out[2], Rgba::splat(-1.0));
        assert_eq!((probe.lookups, probe.texel_reads), (2, 8));
        let e = sample_batch(&filter, Rgba::ZERO, &uv, &j[..2], &mut out).unwrap_err();
        assert!(e.to_string().starts_with("jacobian:"), "{e}");
        // Supersampling maps sub-pixel points through the footprint's parallelogram: a
        // constant gradient averages to its centre value (jittered samples, mean of a linear
        // function over a symmetric grid of strata: within 0.05 of 16 samples' jitter).
        let ss = FilterKind::Supersample.build(&texture).unwrap();
        let j2 = [[[2.0, 0.0], [0.0, 2.0]]; 1];
        let mut one = [Rgba::ZERO];
        sample_batch(&ss, Rgba::ZERO, &uv[..1], &j2, &mut one).unwrap();
        assert!((one[0].x - 3.0).abs() < 0.05 && (one[0].y - 4.0).abs() < 0.05, "{}", one[0]);
    }
}
