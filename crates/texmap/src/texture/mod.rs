//! Texture storage: [`Image`] (linear premultiplied RGBA texels), [`Wrap`] modes, and
//! [`Texture`], whose [`Texture::fetch`] is the one accessor every filter reads texels through.

mod image;
mod wrap;

pub use self::image::{check_size, Image, Rgba, MAX_SIDE, MAX_TEXELS};
pub use self::wrap::{Wrap, WrapMode};

use crate::probe::Probe;

/// An [`Image`] with its wrap modes: what the filters sample.
///
/// Texel coordinates: texel `(i, j)` covers `[i, i+1) × [j, j+1)`, centre `(i + 0.5, j + 0.5)`.
/// Values are linear light with premultiplied alpha.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    image: Image,
    wrap: WrapMode,
}

impl Texture {
    /// A texture over `image` with `wrap`.
    pub fn new(image: Image, wrap: WrapMode) -> Self {
        Self { image, wrap }
    }

    /// The texels.
    #[inline]
    pub fn image(&self) -> &Image {
        &self.image
    }

    /// The wrap modes and border colour.
    #[inline]
    pub fn wrap(&self) -> &WrapMode {
        &self.wrap
    }

    /// Width in texels.
    #[inline]
    pub fn width(&self) -> u32 {
        self.image.width()
    }

    /// Height in texels.
    #[inline]
    pub fn height(&self) -> u32 {
        self.image.height()
    }

    /// Texel `(i, j)` with the wrap modes applied; reports one read to `probe`.
    #[inline(always)]
    pub fn fetch<P: Probe>(&self, i: i32, j: i32, probe: &mut P) -> Rgba {
        probe.texel_reads(1);
        match (self.wrap.s.resolve(i, self.image.width()), self.wrap.t.resolve(j, self.image.height())) {
            (Some(i), Some(j)) => self.image.get(i, j),
            _ => self.wrap.border,
        }
    }

    /// The 2×2 block of texels `(i, j), (i+1, j), (i, j+1), (i+1, j+1)` with wrap modes
    /// applied; reports four reads. Equal to four [`Texture::fetch`] calls, with a fast path
    /// for blocks inside the texture.
    #[inline(always)]
    pub fn fetch_2x2<P: Probe>(&self, i: i32, j: i32, probe: &mut P) -> [Rgba; 4] {
        let (w, h) = (self.image.width(), self.image.height());
        if i >= 0 && j >= 0 && (i as u32) < w - 1 && (j as u32) < h - 1 {
            probe.texel_reads(4);
            let w = w as usize;
            let k = j as usize * w + i as usize;
            let t = self.image.texels();
            return [t[k], t[k + 1], t[k + w], t[k + w + 1]];
        }
        [self.fetch(i, j, probe), self.fetch(i + 1, j, probe), self.fetch(i, j + 1, probe), self.fetch(i + 1, j + 1, probe)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::CountingProbe;
    use glam::Vec4;

    #[test]
    fn fetch_applies_wrap_and_counts() {
        let img = Image::from_fn(3, 2, |i, j| Vec4::new(i as f32, j as f32, 0.0, 1.0)).unwrap();
        let red = Vec4::new(1.0, 0.0, 0.0, 1.0);
        let tex = Texture::new(img, WrapMode { s: Wrap::Repeat, t: Wrap::Border, border: red });
        let mut p = CountingProbe::new();
        assert_eq!(tex.fetch(-1, 1, &mut p), Vec4::new(2.0, 1.0, 0.0, 1.0));
        assert_eq!(tex.fetch(0, 2, &mut p), red);
        assert_eq!(p.pending_texel_reads(), 2);
    }

    #[test]
    fn fetch_2x2_equals_four_fetches_everywhere() {
        let img = Image::from_fn(4, 3, |i, j| Vec4::new(i as f32, j as f32, (i * j) as f32, 1.0)).unwrap();
        for wrap in Wrap::ALL {
            let tex = Texture::new(img.clone(), WrapMode::uniform(wrap).with_border(Vec4::splat(0.5)));
            for j in -4..6 {
                for i in -5..7 {
                    let mut p = CountingProbe::new();
                    let q = tex.fetch_2x2(i, j, &mut p);
                    let mut n = crate::probe::NoProbe;
                    let r = [tex.fetch(i, j, &mut n), tex.fetch(i + 1, j, &mut n), tex.fetch(i, j + 1, &mut n), tex.fetch(i + 1, j + 1, &mut n)];
                    assert_eq!(q, r, "wrap {wrap} at ({i},{j})");
                    assert_eq!(p.pending_texel_reads(), 4);
                }
            }
        }
    }
}
