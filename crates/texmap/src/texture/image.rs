//! [`Image`]: a 2-D array of linear-light, premultiplied-alpha RGBA texels.

use glam::Vec4;

use crate::error::{Error, Result};

/// Premultiplied, linear-light RGBA: `(r·a, g·a, b·a, a)`.
pub type Rgba = Vec4;

/// The longest side texmap accepts for any image, texture or output.
pub const MAX_SIDE: u32 = 65_535;

/// The most texels one image may hold (2^28, 4 GiB of f32 RGBA): past this an allocation
/// would fail or exhaust memory, so sizes are refused up front with a clear error.
pub const MAX_TEXELS: u64 = 1 << 28;

/// A row-major array of premultiplied linear RGBA texels.
///
/// Texel `(i, j)` covers `[i, i+1) × [j, j+1)` in texel coordinates; its centre is at
/// `(i + 0.5, j + 0.5)`. Sizes are at least 1×1 and at most [`MAX_SIDE`] per side and
/// [`MAX_TEXELS`] in all, checked when the image is made, so indexing needs no further checks.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: u32,
    height: u32,
    texels: Vec<Rgba>,
}

impl Image {
    /// An image of `width × height` texels, all `fill`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `size` when a side is 0, above [`MAX_SIDE`], or the
    /// image would hold more than [`MAX_TEXELS`].
    pub fn new(width: u32, height: u32, fill: Rgba) -> Result<Self> {
        let n = check_size("size", width, height)?;
        Ok(Self { width, height, texels: vec![fill; n] })
    }

    /// An image from row-major texels.
    ///
    /// # Errors
    /// As [`Image::new`], and [`Error::InvalidArgument`] naming `texels` when their count is
    /// not `width × height`.
    pub fn from_texels(width: u32, height: u32, texels: Vec<Rgba>) -> Result<Self> {
        let n = check_size("size", width, height)?;
        if texels.len() != n {
            return Err(Error::invalid(
                "texels",
                format!("expected {width}×{height} = {n} texels, got {}", texels.len()),
            ));
        }
        Ok(Self { width, height, texels })
    }

    /// An image whose texel `(i, j)` is `f(i, j)`.
    ///
    /// # Errors
    /// As [`Image::new`].
    pub fn from_fn(width: u32, height: u32, mut f: impl FnMut(u32, u32) -> Rgba) -> Result<Self> {
        check_size("size", width, height)?;
        let texels = (0..height).flat_map(|j| (0..width).map(move |i| (i, j))).map(|(i, j)| f(i, j));
        Ok(Self { width, height, texels: texels.collect() })
    }

    /// Width in texels.
    #[inline]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    #[inline]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// All texels, row-major.
    #[inline]
    pub fn texels(&self) -> &[Rgba] {
        &self.texels
    }

    /// All texels, row-major, mutable.
    #[inline]
    pub fn texels_mut(&mut self) -> &mut [Rgba] {
        &mut self.texels
    }

    /// The texels of row `j`.
    ///
    /// Panics if `j >= height` (a caller bug, not bad input).
    #[inline]
    pub fn row(&self, j: u32) -> &[Rgba] {
        let w = self.width as usize;
        &self.texels[j as usize * w..(j as usize + 1) * w]
    }

    /// Texel `(i, j)`, which must be in range.
    ///
    /// Panics if out of range (a caller bug, not bad input).
    #[inline]
    pub fn get(&self, i: u32, j: u32) -> Rgba {
        self.texels[j as usize * self.width as usize + i as usize]
    }

    /// Set texel `(i, j)`, which must be in range.
    #[inline]
    pub fn set(&mut self, i: u32, j: u32, value: Rgba) {
        let w = self.width as usize;
        self.texels[j as usize * w + i as usize] = value;
    }

    /// The mean texel (premultiplied), computed in f64.
    pub fn mean(&self) -> Rgba {
        let sum = self.texels.iter().fold([0f64; 4], |mut acc, t| {
            for (a, c) in acc.iter_mut().zip(t.to_array()) {
                *a += f64::from(c);
            }
            acc
        });
        let n = self.texels.len() as f64;
        Vec4::new((sum[0] / n) as f32, (sum[1] / n) as f32, (sum[2] / n) as f32, (sum[3] / n) as f32)
    }

    /// Bytes of texel storage.
    pub fn memory_bytes(&self) -> usize {
        self.texels.len() * std::mem::size_of::<Rgba>()
    }
}

/// Check a `width × height` size against texmap's limits; returns the texel count.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `name`.
pub fn check_size(name: &str, width: u32, height: u32) -> Result<usize> {
    if width == 0 || height == 0 {
        return Err(Error::invalid(name, format!("{width}×{height} is empty; each side must be at least 1")));
    }
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(Error::invalid(
            name,
            format!("{width}×{height} exceeds the limit of {MAX_SIDE} per side"),
        ));
    }
    let n = u64::from(width) * u64::from(height);
    if n > MAX_TEXELS {
        return Err(Error::invalid(
            name,
            format!("{width}×{height} = {n} pixels exceeds the limit of {MAX_TEXELS} pixels"),
        ));
    }
    Ok(n as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_checked() {
        assert!(Image::new(0, 5, Vec4::ZERO).is_err());
        assert!(Image::new(5, MAX_SIDE + 1, Vec4::ZERO).is_err());
        let err = Image::new(MAX_SIDE, MAX_SIDE, Vec4::ZERO).unwrap_err().to_string();
        assert!(err.starts_with("size:"), "{err}");
        assert!(Image::from_texels(2, 2, vec![Vec4::ONE; 3]).is_err());
        let img = Image::from_fn(3, 2, |i, j| Vec4::splat((i + 10 * j) as f32)).unwrap();
        assert_eq!(img.get(2, 1), Vec4::splat(12.0));
        assert_eq!(img.row(1)[0], Vec4::splat(10.0));
    }

    #[test]
    fn mean_is_the_average() {
        let img = Image::from_fn(4, 4, |i, _| Vec4::splat(i as f32)).unwrap();
        assert_eq!(img.mean(), Vec4::splat(1.5));
    }
}
