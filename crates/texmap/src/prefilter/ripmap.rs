//! The rip-map, or 4-D image pyramid (survey, "Prefiltering": "four dimensional image pyramids
//! which prefilter differentially in u and v"; ALGORITHMS.md §2.3, §4).

use std::fmt;
use std::sync::Mutex;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::prefilter::pyramid::{halved, level_scale, PyramidOptions};
use crate::prefilter::resample::{copy, downsample};
use crate::prefilter::{Progress, Pyramid};
use crate::probe::Probe;
use crate::texture::{Image, Rgba, Texture, WrapMode};

/// The texture shrunk independently along u and v: level `(a, b)` has
/// `max(1, ⌊W/2^a⌋) × max(1, ⌊H/2^b⌋)` texels, for every `a` down to width 1 and every `b`
/// down to height 1.
///
/// Built separably with the pyramid's 1-D downsampler: `(a+1, 0)` from `(a, 0)` along u, then
/// `(a, b+1)` from `(a, b)` along v. As in [`Pyramid`], level `(a, b)` covers the whole
/// texture, a level-0 coordinate is scaled by `(W_a/W, H_b/H)` ([`RipMap::scale`]), and every
/// level has the base's wrap mode. Memory is about 4× the base.
#[derive(Clone, PartialEq)]
pub struct RipMap {
    /// Level `(a, b)` at `b · levels_u + a`.
    levels: Vec<Texture>,
    levels_u: usize,
    levels_v: usize,
    scale_u: Vec<f32>,
    scale_v: Vec<f32>,
}

impl RipMap {
    /// Build the rip-map of `texture` with `options`, in parallel (rayon): the columns of
    /// levels run as parallel tasks, and each level's rows in parallel. `progress` hears the
    /// fraction of texels done after each level.
    ///
    /// The result does not depend on the thread count.
    ///
    /// # Errors
    /// None for a valid texture today; the `Result` leaves room for allocation limits.
    pub fn build(texture: &Texture, options: &PyramidOptions, progress: Progress) -> Result<RipMap> {
        let (width, height) = (texture.width(), texture.height());
        let (levels_u, levels_v) = Self::level_counts(width, height);
        let total: u64 = (0..levels_u).map(|a| u64::from(halved(width, a))).sum::<u64>()
            * (0..levels_v).map(|b| u64::from(halved(height, b))).sum::<u64>();
        // Counted under a lock so that reports from parallel columns arrive in order.
        let done = Mutex::new(0u64);
        let report = |image: &Image| {
            let mut done = done.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
            *done += u64::from(image.width()) * u64::from(image.height());
            progress(*done as f32 / total as f32);
        };
        let wrap = *texture.wrap();
        // Row b = 0: shrink along u only.
        let mut first_row: Vec<Texture> = Vec::with_capacity(levels_u);
        first_row.push(Texture::new(copy(texture.image())?, wrap));
        report(first_row[0].image());
        for a in 1..levels_u {
            let image = downsample(&first_row[a - 1], halved(width, a), height, options.kernel)?;
            report(&image);
            first_row.push(Texture::new(image, wrap));
        }
        // Each column a: shrink along v, columns in parallel.
        let columns: Vec<Vec<Texture>> = first_row
            .into_par_iter()
            .map(|top| {
                let mut column = Vec::with_capacity(levels_v);
                column.push(top);
                for b in 1..levels_v {
                    let above = &column[b - 1];
                    let image = downsample(above, above.width(), halved(height, b), options.kernel)?;
                    report(&image);
                    column.push(Texture::new(image, wrap));
                }
                Ok(column)
            })
            .collect::<Result<_>>()?;
        // Store b-major.
        let mut columns: Vec<std::vec::IntoIter<Texture>> = columns.into_iter().map(Vec::into_iter).collect();
        let mut levels = Vec::with_capacity(levels_u * levels_v);
        for _ in 0..levels_v {
            levels.extend(columns.iter_mut().filter_map(Iterator::next));
        }
        Ok(Self::from_textures(levels, levels_u, levels_v))
    }

    /// A rip-map from explicit levels, `(a, b)` at index `b · levels_u + a` (for tests: levels
    /// painted distinct colours), all with `wrap`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `levels` when the count is not
    /// `levels_u · levels_v` of [`RipMap::level_counts`] or a level's size is wrong.
    pub fn from_levels(levels: Vec<Image>, wrap: WrapMode) -> Result<RipMap> {
        let Some(base) = levels.first() else {
            return Err(Error::invalid("levels", "a rip-map needs at least level (0, 0)"));
        };
        let (width, height) = (base.width(), base.height());
        let (levels_u, levels_v) = Self::level_counts(width, height);
        if levels.len() != levels_u * levels_v {
            return Err(Error::invalid(
                "levels",
                format!(
                    "a {width}×{height} base needs {levels_u}×{levels_v} = {} levels, got {}",
                    levels_u * levels_v,
                    levels.len()
                ),
            ));
        }
        for (k, level) in levels.iter().enumerate() {
            let (a, b) = (k % levels_u, k / levels_u);
            let (w, h) = Self::level_size(width, height, a, b);
            if (level.width(), level.height()) != (w, h) {
                return Err(Error::invalid(
                    "levels",
                    format!("level ({a}, {b}) is {}×{}, expected {w}×{h}", level.width(), level.height()),
                ));
            }
        }
        let textures = levels.into_iter().map(|image| Texture::new(image, wrap)).collect();
        Ok(Self::from_textures(textures, levels_u, levels_v))
    }

    fn from_textures(levels: Vec<Texture>, levels_u: usize, levels_v: usize) -> Self {
        let (width, height) = (levels[0].width(), levels[0].height());
        let scale_u = (0..levels_u).map(|a| level_scale((width, height), (halved(width, a), 1)).0).collect();
        let scale_v = (0..levels_v).map(|b| level_scale((width, height), (1, halved(height, b))).1).collect();
        Self { levels, levels_u, levels_v, scale_u, scale_v }
    }

    /// Levels along u and along v of a `width × height` base: `1 + ⌊log2 side⌋` each.
    pub fn level_counts(width: u32, height: u32) -> (usize, usize) {
        (Pyramid::level_count(width, 1), Pyramid::level_count(1, height))
    }

    /// Size of level `(a, b)` of a `width × height` base.
    pub fn level_size(width: u32, height: u32, a: usize, b: usize) -> (u32, u32) {
        (halved(width, a), halved(height, b))
    }

    /// Number of levels along u (widths `W, W/2, …, 1`).
    #[inline]
    pub fn levels_u(&self) -> usize {
        self.levels_u
    }

    /// Number of levels along v (heights `H, H/2, …, 1`).
    #[inline]
    pub fn levels_v(&self) -> usize {
        self.levels_v
    }

    /// All levels, `(a, b)` at `b · levels_u + a`.
    #[inline]
    pub fn levels(&self) -> &[Texture] {
        &self.levels
    }

    /// Level `(a, b)`: shrunk `a` times along u and `b` times along v.
    ///
    /// Panics if `a >= levels_u()` or `b >= levels_v()` (a caller bug, not bad input).
    #[inline]
    pub fn level(&self, a: usize, b: usize) -> &Texture {
        assert!(a < self.levels_u, "rip-map level a = {a} of {}", self.levels_u);
        &self.levels[b * self.levels_u + a]
    }

    /// `(W_a/W, H_b/H)`: what multiplies a level-0 texel coordinate to give level `(a, b)`'s.
    ///
    /// Panics if `a` or `b` is out of range.
    #[inline]
    pub fn scale(&self, a: usize, b: usize) -> (f32, f32) {
        (self.scale_u[a], self.scale_v[b])
    }

    /// The wrap modes (the same on every level).
    pub fn wrap(&self) -> &WrapMode {
        self.levels[0].wrap()
    }

    /// Bytes of texel storage over all levels.
    pub fn memory_bytes(&self) -> usize {
        self.levels.iter().map(|t| t.image().memory_bytes()).sum()
    }

    /// The 2×2 block at `(i, j)` of level `(a, b)`, wrap modes applied; reports four reads.
    /// Equal to `self.level(a, b).fetch_2x2(i, j, probe)`, with an in-range fast path first
    /// (as [`Pyramid::fetch_2x2`]).
    ///
    /// `a` and `b` must be in range: checked in debug builds; in release an `a` past the last
    /// level reads another level and a `b` past the last panics.
    #[inline(always)]
    pub fn fetch_2x2<P: Probe>(&self, a: usize, b: usize, i: i32, j: i32, probe: &mut P) -> [Rgba; 4] {
        debug_assert!(a < self.levels_u, "rip-map level a = {a} of {}", self.levels_u);
        self.levels[b * self.levels_u + a].fetch_2x2(i, j, probe)
    }
}

impl fmt::Debug for RipMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let base = &self.levels[0];
        f.debug_struct("RipMap")
            .field("base", &format_args!("{}×{}", base.width(), base.height()))
            .field("levels", &format_args!("{}×{}", self.levels_u, self.levels_v))
            .field("wrap", self.wrap())
            .field("memory_bytes", &self.memory_bytes())
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefilter::no_progress;
    use glam::Vec4;

    #[test]
    fn levels_are_laid_out_b_major_with_the_right_sizes() {
        let tex = Texture::new(Image::new(37, 9, Vec4::ONE).unwrap(), WrapMode::default());
        let r = RipMap::build(&tex, &PyramidOptions::default(), no_progress()).unwrap();
        assert_eq!((r.levels_u(), r.levels_v()), (6, 4));
        for b in 0..4 {
            for a in 0..6 {
                let t = r.level(a, b);
                assert_eq!((t.width(), t.height()), RipMap::level_size(37, 9, a, b), "({a}, {b})");
            }
        }
        assert_eq!(r.scale(1, 3), (18.0 / 37.0, 1.0 / 9.0));
    }

    #[test]
    fn from_levels_checks_sizes() {
        let wrap = WrapMode::default();
        let sizes = [(4, 2), (2, 2), (1, 2), (4, 1), (2, 1), (1, 1)];
        let levels =
            |sizes: &[(u32, u32)]| sizes.iter().map(|&(w, h)| Image::new(w, h, Vec4::ONE).unwrap()).collect();
        assert!(RipMap::from_levels(levels(&sizes), wrap).is_ok());
        let err = RipMap::from_levels(levels(&sizes[..5]), wrap).unwrap_err().to_string();
        assert!(err.starts_with("levels:") && err.contains("3×2 = 6"), "{err}");
        let mut bad = sizes;
        bad.swap(1, 2);
        let err = RipMap::from_levels(levels(&bad), wrap).unwrap_err().to_string();
        assert!(err.contains("level (1, 0) is 1×2, expected 2×2"), "{err}");
    }
}
