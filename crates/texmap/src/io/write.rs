//! Writing PNG, JPEG, TIFF and HDR through the `image` crate, and the all-or-nothing file
//! write every format shares.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Cursor, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use glam::Vec3;
use image::codecs::{hdr::HdrEncoder, jpeg::JpegEncoder, png::PngEncoder, tiff::TiffEncoder};
use image::{ExtendedColorType, ImageEncoder};

use super::{Format, SampleDepth, WriteOptions};
use crate::color::{encode_u16_linear, encode_u8_linear};
use crate::error::{Error, Result};
use crate::texture::{Image, Rgba};

/// JPEG quality (1–100): 90, a common default. On a smooth RGB image it errs by 0.84 codes
/// on average, 8 at worst (tests/io.rs).
const JPEG_QUALITY: u8 = 90;

/// Rec. 709 luminance weights of linear RGB.
const LUMINANCE: Vec3 = Vec3::new(0.2126, 0.7152, 0.0722);

/// What one stored texel holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Layout {
    /// Colour is written as luminance (in every stored colour channel).
    pub gray: bool,
    /// Stored channels: 1 Y, 2 YA, 3 RGB, 4 RGBA (`gray` puts Y in R, G and B).
    pub stored: u8,
}

impl Layout {
    /// The layout `format` stores when `channels` (1–4) are asked for at `depth`.
    pub fn new(format: Format, channels: u8, depth: SampleDepth) -> Self {
        Self { gray: channels <= 2, stored: format.stored_channels(channels, depth) }
    }

    /// Whether alpha is stored.
    pub fn alpha(self) -> bool {
        self.stored.is_multiple_of(2)
    }
}

/// The straight (unpremultiplied) colour of `t`: colour / alpha, or 0 where alpha is not
/// positive.
#[inline]
pub(crate) fn straight(t: Rgba) -> Vec3 {
    if t.w > 0.0 {
        t.truncate() / t.w
    } else {
        Vec3::ZERO
    }
}

/// Rec. 709 luminance of linear `rgb`.
#[inline]
pub(super) fn luminance(rgb: Vec3) -> f32 {
    LUMINANCE.dot(rgb)
}

/// Encode `image` as `format` in memory.
///
/// # Errors
/// [`Error::Write`] naming `path` with the encoder's reason.
pub(super) fn encode(
    path: &Path,
    image: &Image,
    format: Format,
    layout: Layout,
    depth: SampleDepth,
    options: &WriteOptions,
) -> Result<Vec<u8>> {
    let (w, h) = (image.width(), image.height());
    let mut out = Vec::new();
    let color_type = color_type(layout.stored, depth);
    let bytes = || samples(image, layout, depth, options);
    let encoded = match format {
        Format::Exr => {
            return super::openexr::encode(image, layout, depth).map_err(|e| Error::write(path, e))
        }
        Format::Hdr => {
            let rgb: Vec<_> = image
                .texels()
                .iter()
                .map(|&t| image::Rgb(hdr_colour(colour(t, layout)).to_array()))
                .collect();
            HdrEncoder::new(&mut out).encode(&rgb, w as usize, h as usize)
        }
        Format::Png => PngEncoder::new(&mut out).write_image(&bytes(), w, h, color_type),
        Format::Jpeg => {
            JpegEncoder::new_with_quality(&mut out, JPEG_QUALITY).write_image(&bytes(), w, h, color_type)
        }
        Format::Tiff => TiffEncoder::new(Cursor::new(&mut out)).write_image(&bytes(), w, h, color_type),
    };
    encoded.map_err(|e| Error::write(path, e))?;
    Ok(out)
}

/// The interleaved native-endian sample bytes of `image` at an integer or f32 `depth`: colour
/// coded per the encoding (floats stay linear), alpha linearly.
fn samples(image: &Image, layout: Layout, depth: SampleDepth, options: &WriteOptions) -> Vec<u8> {
    let enc = options.encoding;
    match depth {
        SampleDepth::U8 => interleave(image, layout, |v| [enc.encode_u8(v)], |a| [encode_u8_linear(a)]),
        SampleDepth::U16 => interleave(
            image,
            layout,
            |v| enc.encode_u16(v).to_ne_bytes(),
            |a| encode_u16_linear(a).to_ne_bytes(),
        ),
        // No format here stores F16 (`WriteOptions::resolve` refuses it).
        SampleDepth::F16 | SampleDepth::F32 => interleave(image, layout, f32::to_ne_bytes, f32::to_ne_bytes),
    }
}

/// The straight colour of `t` as `layout` stores it: luminance in R, G and B when gray.
#[inline]
fn colour(t: Rgba, layout: Layout) -> Vec3 {
    let rgb = straight(t);
    if layout.gray {
        Vec3::splat(luminance(rgb))
    } else {
        rgb
    }
}

/// `rgb` made storable as RGBE: NaN, negatives and values below 1e-30 become 0 (RGBE's
/// smallest exponent is 2^-128), values above 1e38 are clamped (its largest is 2^127).
fn hdr_colour(rgb: Vec3) -> Vec3 {
    let f = |v: f32| if v.is_nan() || v < 1e-30 { 0.0 } else { v.min(1e38) };
    Vec3::new(f(rgb.x), f(rgb.y), f(rgb.z))
}

/// The interleaved sample bytes of `image` in `layout`, `color` coding colour samples and
/// `alpha` alpha samples.
fn interleave<const N: usize>(
    image: &Image,
    layout: Layout,
    color: impl Fn(f32) -> [u8; N],
    alpha: impl Fn(f32) -> [u8; N],
) -> Vec<u8> {
    let mut out = Vec::with_capacity(image.texels().len() * usize::from(layout.stored) * N);
    for &t in image.texels() {
        let rgb = colour(t, layout);
        match layout.stored {
            1 | 2 => out.extend_from_slice(&color(rgb.x)),
            _ => {
                for v in rgb.to_array() {
                    out.extend_from_slice(&color(v));
                }
            }
        }
        if layout.alpha() {
            out.extend_from_slice(&alpha(t.w));
        }
    }
    out
}

/// The `image` crate's name for `stored` channels at `depth` (never F16: no format here
/// stores it).
fn color_type(stored: u8, depth: SampleDepth) -> ExtendedColorType {
    use ExtendedColorType::*;
    match (stored, depth) {
        (1, SampleDepth::U8) => L8,
        (2, SampleDepth::U8) => La8,
        (3, SampleDepth::U8) => Rgb8,
        (_, SampleDepth::U8) => Rgba8,
        (1, SampleDepth::U16) => L16,
        (2, SampleDepth::U16) => La16,
        (3, SampleDepth::U16) => Rgb16,
        (_, SampleDepth::U16) => Rgba16,
        (3, _) => Rgb32F,
        (_, _) => Rgba32F,
    }
}

/// Write `bytes` to `path` all or nothing.
///
/// The bytes go to a new temporary file in the destination's directory, are synced, and the
/// file is renamed over `path`: a rename within one file system is atomic, so readers see the
/// old file or the new one, never half of one. On any error the temporary file is removed.
///
/// # Errors
/// [`Error::Write`] naming `path` and the reason.
pub(super) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path.file_name().ok_or_else(|| Error::write(path, "the path names no file"))?;
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    let (temp, file) = create_temp(dir, name).map_err(|e| {
        Error::write(path, format!("cannot create a temporary file in {}: {e}", dir.display()))
    })?;
    let result = fill_and_rename(file, bytes, &temp, path);
    if let Err(e) = result {
        // Best effort: the error to report is the first one.
        let _ = fs::remove_file(&temp);
        return Err(Error::write(path, e));
    }
    Ok(())
}

fn fill_and_rename(mut file: File, bytes: &[u8], temp: &Path, path: &Path) -> io::Result<()> {
    file.write_all(bytes)?;
    file.sync_all()?;
    drop(file);
    fs::rename(temp, path)
}

/// A new, empty file `.<name>.<pid>-<n>.tmp` in `dir`.
fn create_temp(dir: &Path, name: &std::ffi::OsStr) -> io::Result<(PathBuf, File)> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut attempts = 0;
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut temp_name = std::ffi::OsString::from(".");
        temp_name.push(name);
        temp_name.push(format!(".{}-{n}.tmp", std::process::id()));
        let temp = dir.join(temp_name);
        match OpenOptions::new().write(true).create_new(true).open(&temp) {
            Ok(file) => return Ok((temp, file)),
            // A leftover of a process with the same id: try the next name.
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists && attempts < 100 => attempts += 1,
            Err(e) => return Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_divides_alpha_out() {
        assert_eq!(straight(Rgba::new(0.25, 0.5, 0.0, 0.5)), Vec3::new(0.5, 1.0, 0.0));
        assert_eq!(straight(Rgba::new(0.3, 0.3, 0.3, 0.0)), Vec3::ZERO);
        assert_eq!(straight(Rgba::new(0.3, 0.3, 0.3, f32::NAN)), Vec3::ZERO);
    }

    #[test]
    fn luminance_weights_sum_to_one() {
        // The Rec. 709 weights are given to 4 places and sum to 1 exactly in decimal.
        assert!((luminance(Vec3::ONE) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn interleave_lays_out_channels() {
        let img = Image::from_texels(1, 1, vec![Rgba::new(0.5, 0.25, 0.0, 0.5)]).unwrap();
        let q = |v: f32| [(v * 100.0).round() as u8];
        let rgba = interleave(&img, Layout { gray: false, stored: 4 }, q, q);
        assert_eq!(rgba, [100, 50, 0, 50]);
        let ya = interleave(&img, Layout { gray: true, stored: 2 }, q, q);
        let y = ((0.2126 + 0.7152 * 0.5) * 100.0f32).round() as u8;
        assert_eq!(ya, [y, 50]);
        let yyy = interleave(&img, Layout { gray: true, stored: 3 }, q, q);
        assert_eq!(yyy, [y, y, y]);
    }

    #[test]
    fn hdr_colour_is_storable() {
        let v = hdr_colour(Vec3::new(f32::NAN, -1.0, f32::INFINITY));
        assert_eq!(v, Vec3::new(0.0, 0.0, 1e38));
        assert_eq!(hdr_colour(Vec3::new(1e-40, 0.5, 2.0)), Vec3::new(0.0, 0.5, 2.0));
    }
}
