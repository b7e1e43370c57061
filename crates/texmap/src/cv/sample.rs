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
/// results do not depend on threading. A non-finite footprint gives the texture's border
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
            out.par_chunks_mut(CHUNK)
                .enumerate()
                .map(|(chunk, out)| {
                    let mut probe = CountingProbe::new();
                    for (k, slot) in out.iter_mut().enumerate() {
                        let n = chunk * CHUNK + k;
                        let ([u, v], [[du_dx, du_dy], [dv_dx, dv_dy]]) = (uv[n], jacobians[n]);
                        let footprint = Footprint { u, v, du_dx, dv_dx, du_dy, dv_dy };
                        *slot = if footprint.is_finite() {
                            let x = n as u32;
                            let mapping =
                                LocalAffine { footprint, centre: DVec2::new(f64::from(x) + 0.5, 0.5) };
                            let value =
                                f.sample(&footprint, &Pixel { x, y: 0, mapping: &mapping }, &mut probe);
                            probe.end_lookup();
                            value
                        } else {
                            border
                        };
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
    use crate::texture::{Image, Texture, WrapMode};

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
