//! The image pyramid (survey, "Prefiltering": Dungan et al. 1978, Williams 1983;
//! ALGORITHMS.md §4): the texture prefiltered at every power-of-two scale down to 1×1.

use std::fmt;

use crate::error::{Error, Result};
use crate::prefilter::resample::{copy, downsample, PyramidKernel};
use crate::prefilter::Progress;
use crate::probe::Probe;
use crate::texture::{Image, Rgba, Texture, WrapMode, MAX_SIDE};

/// The most levels any pyramid has: `1 + ⌊log2 MAX_SIDE⌋`.
pub const MAX_LEVELS: usize = (u32::BITS - MAX_SIDE.leading_zeros()) as usize;

/// How to build a [`Pyramid`] (or a [`crate::prefilter::RipMap`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PyramidOptions {
    /// The downsampling kernel; the box (Williams) by default.
    pub kernel: PyramidKernel,
}

/// A texture at every scale: level 0 is a copy of the base, level `l` has
/// `max(1, ⌊W/2^l⌋) × max(1, ⌊H/2^l⌋)` texels (OpenImageIO's and OpenGL's sizes), down to 1×1.
///
/// Each level covers the whole texture, so texel `i` of a level of width `W_l` covers
/// `[i·W/W_l, (i+1)·W/W_l)` in level-0 texels: a level-0 coordinate `u` is `u·W_l/W` on
/// level `l` ([`Pyramid::scale`]), exactly, also for odd sizes where `W_l/W ≠ 2^-l`. Every
/// level has the base's wrap mode. Memory is about 4/3 of the base.
#[derive(Clone, PartialEq)]
pub struct Pyramid {
    levels: Vec<Texture>,
    scales: Vec<(f32, f32)>,
}

impl Pyramid {
    /// Build the pyramid of `texture` with `options`, each level from the one above it, rows
    /// in parallel (rayon). `progress` hears the fraction of texels done after each level.
    ///
    /// The result does not depend on the thread count.
    ///
    /// # Errors
    /// None for a valid texture today; the `Result` leaves room for allocation limits.
    pub fn build(texture: &Texture, options: &PyramidOptions, progress: Progress) -> Result<Pyramid> {
        let (width, height) = (texture.width(), texture.height());
        let count = Self::level_count(width, height);
        let total: u64 = (0..count).map(|l| texels(Self::level_size(width, height, l))).sum();
        let wrap = *texture.wrap();
        let mut levels = Vec::with_capacity(count);
        levels.push(Texture::new(copy(texture.image())?, wrap));
        let mut done = texels((width, height));
        progress(done as f32 / total as f32);
        for l in 1..count {
            let (w, h) = Self::level_size(width, height, l);
            let image = downsample(&levels[l - 1], w, h, options.kernel)?;
            levels.push(Texture::new(image, wrap));
            done += texels((w, h));
            progress(done as f32 / total as f32);
        }
        Ok(Self::from_textures(levels))
    }

    /// A pyramid from explicit levels (for tests: levels painted distinct colours), all with
    /// `wrap`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `levels` when there are not exactly
    /// [`Pyramid::level_count`] levels or a level's size is not [`Pyramid::level_size`].
    pub fn from_levels(levels: Vec<Image>, wrap: WrapMode) -> Result<Pyramid> {
        let Some(base) = levels.first() else {
            return Err(Error::invalid("levels", "a pyramid needs at least level 0"));
        };
        let (width, height) = (base.width(), base.height());
        let count = Self::level_count(width, height);
        if levels.len() != count {
            return Err(Error::invalid(
                "levels",
                format!("a {width}×{height} base needs {count} levels down to 1×1, got {}", levels.len()),
            ));
        }
        for (l, level) in levels.iter().enumerate() {
            let (w, h) = Self::level_size(width, height, l);
            if (level.width(), level.height()) != (w, h) {
                return Err(Error::invalid(
                    "levels",
                    format!("level {l} is {}×{}, expected {w}×{h}", level.width(), level.height()),
                ));
            }
        }
        Ok(Self::from_textures(levels.into_iter().map(|image| Texture::new(image, wrap)).collect()))
    }

    fn from_textures(levels: Vec<Texture>) -> Self {
        let (width, height) = (levels[0].width(), levels[0].height());
        let scales = levels.iter().map(|t| level_scale((width, height), (t.width(), t.height()))).collect();
        Self { levels, scales }
    }

    /// Levels of a `width × height` base: `1 + ⌊log2 max(width, height)⌋` (1 for 1×1).
    pub fn level_count(width: u32, height: u32) -> usize {
        (u32::BITS - width.max(height).max(1).leading_zeros()) as usize
    }

    /// Size of level `l` of a `width × height` base: `max(1, ⌊side/2^l⌋)` per axis.
    pub fn level_size(width: u32, height: u32, l: usize) -> (u32, u32) {
        (halved(width, l), halved(height, l))
    }

    /// All levels, finest (the base) first.
    #[inline]
    pub fn levels(&self) -> &[Texture] {
        &self.levels
    }

    /// Number of levels.
    #[inline]
    pub fn len(&self) -> usize {
        self.levels.len()
    }

    /// Always false: a pyramid has at least its base level.
    #[inline]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Level `l` (0 is the base).
    ///
    /// Panics if `l >= self.len()` (a caller bug, not bad input).
    #[inline]
    pub fn level(&self, l: usize) -> &Texture {
        &self.levels[l]
    }

    /// `(W_l/W, H_l/H)`: what multiplies a level-0 texel coordinate to give level `l`'s.
    ///
    /// Panics if `l >= self.len()`.
    #[inline]
    pub fn scale(&self, l: usize) -> (f32, f32) {
        self.scales[l]
    }

    /// The wrap modes (the same on every level).
    pub fn wrap(&self) -> &WrapMode {
        self.levels[0].wrap()
    }

    /// Bytes of texel storage over all levels.
    pub fn memory_bytes(&self) -> usize {
        self.levels.iter().map(|t| t.image().memory_bytes()).sum()
    }

    /// Texel `(i, j)` of level `l`, wrap modes applied; reports one read
    /// (`self.level(l).fetch(i, j, probe)`).
    ///
    /// Panics if `l >= self.len()`.
    #[inline(always)]
    pub fn fetch<P: Probe>(&self, l: usize, i: i32, j: i32, probe: &mut P) -> Rgba {
        self.levels[l].fetch(i, j, probe)
    }

    /// The 2×2 block at `(i, j)` of level `l`, wrap modes applied; reports four reads
    /// (`self.level(l).fetch_2x2(i, j, probe)`).
    ///
    /// Panics if `l >= self.len()`.
    #[inline(always)]
    pub fn fetch_2x2<P: Probe>(&self, l: usize, i: i32, j: i32, probe: &mut P) -> [Rgba; 4] {
        self.levels[l].fetch_2x2(i, j, probe)
    }
}

impl fmt::Debug for Pyramid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sizes: Vec<String> =
            self.levels.iter().map(|t| format!("{}×{}", t.width(), t.height())).collect();
        f.debug_struct("Pyramid")
            .field("levels", &sizes)
            .field("wrap", self.wrap())
            .field("memory_bytes", &self.memory_bytes())
            .finish()
    }
}

/// `max(1, ⌊side/2^l⌋)`.
#[inline]
pub(crate) fn halved(side: u32, l: usize) -> u32 {
    side.checked_shr(l as u32).unwrap_or(0).max(1)
}

/// `(w/W, h/H)` in f32, computed in f64.
pub(crate) fn level_scale((width, height): (u32, u32), (w, h): (u32, u32)) -> (f32, f32) {
    ((f64::from(w) / f64::from(width)) as f32, (f64::from(h) / f64::from(height)) as f32)
}

fn texels((w, h): (u32, u32)) -> u64 {
    u64::from(w) * u64::from(h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefilter::no_progress;
    use glam::Vec4;

    #[test]
    fn level_counts_and_sizes() {
        assert_eq!(Pyramid::level_count(1, 1), 1);
        assert_eq!(Pyramid::level_count(2048, 2048), 12);
        assert_eq!(Pyramid::level_count(2048, 5), 12);
        assert_eq!(Pyramid::level_count(37, 23), 6);
        assert_eq!(Pyramid::level_count(MAX_SIDE, 1), MAX_LEVELS);
        assert_eq!(Pyramid::level_size(37, 23, 1), (18, 11));
        assert_eq!(Pyramid::level_size(37, 23, 5), (1, 1));
        assert_eq!(Pyramid::level_size(2048, 5, 3), (256, 1));
        assert_eq!(halved(5, 40), 1);
    }

    #[test]
    fn from_levels_checks_sizes() {
        let level = |w, h| Image::new(w, h, Vec4::ONE).unwrap();
        let wrap = WrapMode::default();
        assert!(Pyramid::from_levels(vec![level(4, 2), level(2, 1), level(1, 1)], wrap).is_ok());
        let err = Pyramid::from_levels(vec![level(4, 2), level(2, 1)], wrap).unwrap_err().to_string();
        assert!(err.starts_with("levels:") && err.contains("3 levels"), "{err}");
        let err =
            Pyramid::from_levels(vec![level(4, 2), level(2, 2), level(1, 1)], wrap).unwrap_err().to_string();
        assert!(err.contains("level 1 is 2×2, expected 2×1"), "{err}");
        assert!(Pyramid::from_levels(vec![], wrap).is_err());
    }

    #[test]
    fn scales_are_exact_size_ratios() {
        let tex = Texture::new(Image::new(37, 23, Vec4::ONE).unwrap(), WrapMode::default());
        let p = Pyramid::build(&tex, &PyramidOptions::default(), no_progress()).unwrap();
        assert_eq!(p.scale(0), (1.0, 1.0));
        assert_eq!(p.scale(1), (18.0 / 37.0, 11.0 / 23.0));
        assert_eq!(p.scale(5), (1.0 / 37.0, 1.0 / 23.0));
    }
}
