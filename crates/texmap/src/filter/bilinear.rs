//! Bilinear interpolation of the four nearest texels (the reconstruction every other filter
//! builds on).

use crate::filter::{split_coordinate, Filter, Pixel};
use crate::mapping::{Footprint, Mapping};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// Bilinear interpolation between the four texel centres around `(u, v)`.
///
/// With texel centres at `+0.5`: `x = u − 0.5`, `i = ⌊x⌋`, `a = x − i`, and likewise in `v`;
/// the four texels are fetched through the wrap modes. At a texel centre the result is that
/// texel exactly. Costs 4 reads and 3 lerps (counted as 3 multiplies). It ignores the Jacobian,
/// so minification aliases.
#[derive(Clone, Copy, Debug)]
pub struct Bilinear<'t> {
    texture: &'t Texture,
}

impl<'t> Bilinear<'t> {
    /// Bilinear interpolation of `texture`.
    pub fn new(texture: &'t Texture) -> Self {
        Self { texture }
    }

    /// The texture sampled.
    pub fn texture(&self) -> &'t Texture {
        self.texture
    }

    /// Bytes of what the filter reads: the texture itself.
    pub fn structure_bytes(&self) -> usize {
        self.texture.image().memory_bytes()
    }

    /// The bilinear value at texel coordinate `(u, v)`.
    #[inline(always)]
    pub fn at<P: Probe>(&self, u: f32, v: f32, probe: &mut P) -> Rgba {
        let (i, a) = split_coordinate(u - 0.5);
        let (j, b) = split_coordinate(v - 0.5);
        let [t00, t10, t01, t11] = self.texture.fetch_2x2(i, j, probe);
        probe.multiplies(3);
        // Lerps, not four weights: exact at a = 0 or b = 0 (an identity warp is lossless).
        let top = t00 + (t10 - t00) * a;
        let bottom = t01 + (t11 - t01) * a;
        top + (bottom - top) * b
    }
}

impl Filter for Bilinear<'_> {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(&self, fp: &Footprint, _: &Pixel<'_, M>, probe: &mut P) -> Rgba {
        self.at(fp.u, fp.v, probe)
    }
}
