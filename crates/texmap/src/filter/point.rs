//! Point sampling: the texel under the footprint's centre (survey, "Filtering").

use crate::filter::{split_coordinate, Filter, Pixel};
use crate::mapping::{Footprint, Mapping};
use crate::probe::Probe;
use crate::texture::{Rgba, Texture};

/// The nearest texel: the one whose cell `[i, i+1) × [j, j+1)` contains `(u, v)`.
///
/// The cheapest filter (1 texel read, no multiplies). It ignores the Jacobian, so minified
/// textures alias (moiré) and magnified ones show blocks.
#[derive(Clone, Copy, Debug)]
pub struct Point<'t> {
    texture: &'t Texture,
}

impl<'t> Point<'t> {
    /// Point sampling of `texture`.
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
}

impl Filter for Point<'_> {
    #[inline]
    fn sample<M: Mapping + ?Sized, P: Probe>(&self, fp: &Footprint, _: &Pixel<'_, M>, probe: &mut P) -> Rgba {
        let (i, _) = split_coordinate(fp.u);
        let (j, _) = split_coordinate(fp.v);
        self.texture.fetch(i, j, probe)
    }
}
