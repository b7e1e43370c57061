//! The rip-map filter: bilinear lookups in the 4-D pyramid at a level pair chosen from the
//! footprint's extents in u and v (survey, "Prefiltering", 4-D pyramid; ALGORITHMS.md §2.3).

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use crate::error::{Error, Result};
use glam::Vec4;

use crate::filter::mip::{bilerp, bilinear_split, fractional_level, top_d2, Periods};
use crate::filter::{Filter, Pixel};
use crate::mapping::{Footprint, Mapping};
use crate::prefilter::{no_progress, Progress, PyramidOptions, RipMap, MAX_LEVELS};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// How the rip-map filter measures the footprint's extent along u and along v (level-0
/// texels, full pixel-to-pixel derivatives; 1 for a 1:1 map, so that level `(0, 0)` is
/// chosen, and `s` for a scale by `s` along that axis).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum RipExtent {
    /// `sqrt(Ux² + Uy²)` and `sqrt(Vx² + Vy²)`: the bounding box of the footprint ellipse
    /// (ALGORITHMS.md §2.3).
    #[default]
    EllipseBox,
    /// `max(|Ux|, |Uy|)` and `max(|Vx|, |Vy|)`: sharper, aliases a little on rotated
    /// footprints.
    MaxDerivative,
    /// `|Ux| + |Uy|` and `|Vx| + |Vy|`: the bounding box of the tangent parallelogram (the
    /// summed-area table's rectangle); blurrier.
    ParallelogramBox,
}

impl RipExtent {
    /// All extents, in the order they are documented.
    pub const ALL: [RipExtent; 3] =
        [RipExtent::EllipseBox, RipExtent::MaxDerivative, RipExtent::ParallelogramBox];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            RipExtent::EllipseBox => "ellipse-box",
            RipExtent::MaxDerivative => "max-derivative",
            RipExtent::ParallelogramBox => "parallelogram-box",
        }
    }

    /// The squared extents `(eu², ev²)` of `fp`.
    #[inline(always)]
    pub fn extents_squared(self, fp: &Footprint) -> (f32, f32) {
        let (ux, uy, vx, vy) = (fp.du_dx, fp.du_dy, fp.dv_dx, fp.dv_dy);
        match self {
            RipExtent::EllipseBox => (ux * ux + uy * uy, vx * vx + vy * vy),
            RipExtent::MaxDerivative => ((ux * ux).max(uy * uy), (vx * vx).max(vy * vy)),
            RipExtent::ParallelogramBox => {
                let (eu, ev) = (ux.abs() + uy.abs(), vx.abs() + vy.abs());
                (eu * eu, ev * ev)
            }
        }
    }
}

impl fmt::Display for RipExtent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RipExtent {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        RipExtent::ALL.into_iter().find(|e| e.name() == s).ok_or_else(|| {
            Error::invalid(
                "extent",
                format!("unknown rip-map extent {s:?}; valid extents: ellipse-box, max-derivative, parallelogram-box"),
            )
        })
    }
}

/// Options of [`RipMapFilter`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RipMapFilterOptions {
    /// How the rip-map is built (the pyramid's kernels).
    pub ripmap: PyramidOptions,
    /// The footprint extents that pick the level pair.
    pub extent: RipExtent,
}

/// The rip-map filter ("4-D pyramid"): axis-aligned rectangles instead of the pyramid's
/// squares, so elongated footprints along u or v blur less than with [`super::Trilinear`].
///
/// Levels `λu = log2 eu` and `λv = log2 ev` ([`RipExtent`]) are clamped to the rip-map;
/// bilinear lookups at the four level pairs `(⌊λu⌋ + {0,1}, ⌊λv⌋ + {0,1})` are blended
/// bilinearly by the fractions. Cost: 16 texel reads and 15 multiplies (4 × 3 for the lookups,
/// 2 + 1 lerps between them, as the survey counts) when both fractions are non-zero; an axis on
/// a level (magnified along it, past its coarsest level, or an exact integer) halves the
/// lookups: 8 reads and 7 multiplies, or 4 and 3 when both are. Footprints at an angle get a
/// near-square box (the rip-map is axis-aligned).
#[derive(Clone, Debug)]
pub struct RipMapFilter {
    ripmap: Arc<RipMap>,
    extent: RipExtent,
    periods: Periods,
    scale_u: [f32; MAX_LEVELS],
    scale_v: [f32; MAX_LEVELS],
    top_u: usize,
    top_v: usize,
    top_u_d2: f32,
    top_v_d2: f32,
}

impl RipMapFilter {
    /// Build the rip-map of `texture` with `options` and the filter over it.
    ///
    /// # Errors
    /// Whatever [`RipMap::build`] reports.
    pub fn new(texture: &Texture, options: &RipMapFilterOptions) -> Result<Self> {
        Self::with_progress(texture, options, no_progress())
    }

    /// [`Self::new`], reporting the rip-map build's progress.
    ///
    /// # Errors
    /// Whatever [`RipMap::build`] reports.
    pub fn with_progress(
        texture: &Texture,
        options: &RipMapFilterOptions,
        progress: Progress,
    ) -> Result<Self> {
        let ripmap = RipMap::build(texture, &options.ripmap, progress)?;
        Ok(Self::from_ripmap(Arc::new(ripmap), options.extent))
    }

    /// The filter over an existing (possibly shared) rip-map.
    pub fn from_ripmap(ripmap: Arc<RipMap>, extent: RipExtent) -> Self {
        let (levels_u, levels_v) = (ripmap.levels_u(), ripmap.levels_v());
        let mut scale_u = [0.0; MAX_LEVELS];
        let mut scale_v = [0.0; MAX_LEVELS];
        for (a, s) in scale_u.iter_mut().enumerate().take(levels_u) {
            *s = ripmap.scale(a, 0).0;
        }
        for (b, s) in scale_v.iter_mut().enumerate().take(levels_v) {
            *s = ripmap.scale(0, b).1;
        }
        let (top_u, top_v) = (levels_u - 1, levels_v - 1);
        let base = ripmap.level(0, 0);
        let periods = Periods::new(ripmap.wrap(), base.width(), base.height());
        Self {
            ripmap,
            extent,
            periods,
            scale_u,
            scale_v,
            top_u,
            top_v,
            top_u_d2: top_d2(top_u),
            top_v_d2: top_d2(top_v),
        }
    }

    /// The rip-map read.
    pub fn ripmap(&self) -> &Arc<RipMap> {
        &self.ripmap
    }

    /// The extents that pick the level pair.
    pub fn extent(&self) -> RipExtent {
        self.extent
    }

    /// Bytes of the structure read: the whole rip-map, level (0, 0) included (about 4× the
    /// texture).
    pub fn structure_bytes(&self) -> usize {
        self.ripmap.memory_bytes()
    }
}

impl Filter for RipMapFilter {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(&self, fp: &Footprint, _: &Pixel<'_, M>, probe: &mut P) -> Rgba {
        let (eu2, ev2) = self.extent.extents_squared(fp);
        let (a, fa) = fractional_level(eu2, self.top_u, self.top_u_d2);
        let (b, fb) = fractional_level(ev2, self.top_v, self.top_v_d2);
        // All four level pairs' coordinates at once: lanes (u_a, v_b, u_{a+1}, v_{b+1}).
        let (a1, b1) = ((a + 1).min(self.top_u), (b + 1).min(self.top_v));
        let scale = Vec4::new(self.scale_u[a], self.scale_v[b], self.scale_u[a1], self.scale_v[b1]);
        let (i, w) = bilinear_split(self.periods.reduce(fp.u, fp.v) * scale);
        let rip = &*self.ripmap;
        // Row b, lerped along u toward a + 1; then row b + 1 likewise, lerped along v.
        let row = |b: usize, j: i32, wv: f32, probe: &mut P| {
            let left = bilerp(rip.fetch_2x2(a, b, i[0], j, probe), w.x, wv, probe);
            if fa == 0.0 {
                return left;
            }
            let right = bilerp(rip.fetch_2x2(a1, b, i[2], j, probe), w.z, wv, probe);
            probe.multiplies(1);
            left + (right - left) * fa
        };
        let near = row(b, i[1], w.y, probe);
        if fb == 0.0 {
            return near;
        }
        let far = row(b1, i[3], w.w, probe);
        probe.multiplies(1);
        near + (far - near) * fb
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extents_are_one_at_identity_and_scale_per_axis() {
        let fp = Footprint { u: 0.0, v: 0.0, du_dx: 4.0, dv_dx: 0.0, du_dy: 0.0, dv_dy: 0.5 };
        for e in RipExtent::ALL {
            assert_eq!(e.extents_squared(&Footprint::identity(0.0, 0.0)), (1.0, 1.0), "{e}");
            assert_eq!(e.extents_squared(&fp), (16.0, 0.25), "{e}");
        }
        let rotated = Footprint { u: 0.0, v: 0.0, du_dx: 0.6, dv_dx: 0.8, du_dy: -0.8, dv_dy: 0.6 };
        let (eu2, _) = RipExtent::EllipseBox.extents_squared(&rotated);
        assert!((eu2 - 1.0).abs() < 1e-6);
        let (mu2, _) = RipExtent::MaxDerivative.extents_squared(&rotated);
        let (pu2, _) = RipExtent::ParallelogramBox.extents_squared(&rotated);
        assert!(mu2 < eu2 && eu2 < pu2, "{mu2} {eu2} {pu2}");
    }

    #[test]
    fn names_round_trip() {
        for e in RipExtent::ALL {
            assert_eq!(e.to_string().parse::<RipExtent>().unwrap(), e);
        }
        assert!("wide".parse::<RipExtent>().unwrap_err().to_string().starts_with("extent:"));
    }
}
