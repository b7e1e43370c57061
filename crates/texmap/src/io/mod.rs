//! Image files in and out: PNG, JPEG, TIFF, OpenEXR and Radiance HDR as texmap [`Image`]s.
//!
//! Conventions, for every format:
//! - An [`Image`] holds linear light with premultiplied alpha. Reading decodes 8- and 16-bit
//!   colour through the sRGB curve (or linearly, with [`ColorEncoding::Linear`]) and then
//!   multiplies colour by alpha; writing divides it out again (colour 0 where alpha is 0) and
//!   re-encodes. Float samples (EXR, HDR, float TIFF) are always linear.
//! - Alpha is coverage: always coded linearly, never through the curve. Missing alpha is 1.
//! - PNG, TIFF and JPEG store straight (unassociated) alpha. OpenEXR stores premultiplied
//!   colour by its specification, so EXR RGBA is read and written as it is, which keeps
//!   colour where alpha is 0 (emission). Wherever alpha is dropped on writing, the straight
//!   colour is written, not the colour composited over black.
//! - Gray reads as R = G = B. Gray written from colour is the Rec. 709 luminance of linear
//!   RGB, `0.2126 R + 0.7152 G + 0.0722 B`, encoded like any colour sample.
//! - Writing is all or nothing: the file is encoded in memory, written to a temporary file
//!   beside the destination and renamed into place, so a failed write leaves no file behind
//!   and an existing file untouched.

mod openexr;
mod read;
mod write;

use std::fmt;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::str::FromStr;

pub(crate) use self::read::texels_into as premultiplied_texels_into;
pub(crate) use self::write::straight;
pub use crate::color::ColorEncoding;
use crate::error::{Error, Result};
use crate::texture::Image;

/// How one stored sample is coded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SampleDepth {
    /// 8-bit unsigned integer.
    U8,
    /// 16-bit unsigned integer.
    U16,
    /// 16-bit float (OpenEXR half).
    F16,
    /// 32-bit float.
    F32,
}

impl SampleDepth {
    /// All depths, smallest first.
    pub const ALL: [SampleDepth; 4] = [SampleDepth::U8, SampleDepth::U16, SampleDepth::F16, SampleDepth::F32];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            SampleDepth::U8 => "u8",
            SampleDepth::U16 => "u16",
            SampleDepth::F16 => "f16",
            SampleDepth::F32 => "f32",
        }
    }

    /// Whether samples are floats (and so always linear).
    pub fn is_float(self) -> bool {
        matches!(self, SampleDepth::F16 | SampleDepth::F32)
    }
}

impl fmt::Display for SampleDepth {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SampleDepth {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        SampleDepth::ALL
            .into_iter()
            .find(|d| d.name() == s)
            .ok_or_else(|| Error::invalid("depth", format!("unknown depth {s:?}; valid: u8, u16, f16, f32")))
    }
}

/// An image file format texmap reads and writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// PNG: 1–4 channels, 8 or 16 bits.
    Png,
    /// JPEG (baseline, lossy, written at quality 90): gray or RGB, 8 bits, no alpha.
    Jpeg,
    /// TIFF (uncompressed on writing): 8 or 16 bits, or 32-bit float RGB(A).
    Tiff,
    /// OpenEXR: half or float channels, RGB(A) or luminance Y(A), premultiplied.
    Exr,
    /// Radiance RGBE: float RGB with a shared 8-bit exponent, no alpha.
    Hdr,
}

impl Format {
    /// All formats, in the order they are documented.
    pub const ALL: [Format; 5] = [Format::Png, Format::Jpeg, Format::Tiff, Format::Exr, Format::Hdr];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Jpeg => "jpeg",
            Format::Tiff => "tiff",
            Format::Exr => "exr",
            Format::Hdr => "hdr",
        }
    }

    /// The file extensions (lowercase, without the dot) that name this format.
    pub fn extensions(self) -> &'static [&'static str] {
        match self {
            Format::Png => &["png"],
            Format::Jpeg => &["jpg", "jpeg"],
            Format::Tiff => &["tif", "tiff"],
            Format::Exr => &["exr"],
            Format::Hdr => &["hdr"],
        }
    }

    /// The format an extension names, case-insensitively.
    pub fn from_extension(ext: &str) -> Option<Format> {
        let ext = ext.to_ascii_lowercase();
        Format::ALL.into_iter().find(|f| f.extensions().contains(&ext.as_str()))
    }

    /// The depths this format can store.
    pub fn depths(self) -> &'static [SampleDepth] {
        use SampleDepth::*;
        match self {
            Format::Png => &[U8, U16],
            Format::Jpeg => &[U8],
            Format::Tiff => &[U8, U16, F32],
            Format::Exr => &[F16, F32],
            Format::Hdr => &[F32],
        }
    }

    /// The depth written when none is asked for: U8 for PNG, JPEG and TIFF, F32 for EXR and
    /// HDR.
    pub fn natural_depth(self) -> SampleDepth {
        match self {
            Format::Png | Format::Jpeg | Format::Tiff => SampleDepth::U8,
            Format::Exr | Format::Hdr => SampleDepth::F32,
        }
    }

    /// The stored depth nearest `depth` that loses nothing where the format allows: `depth`
    /// itself if supported, floats → U16 in PNG, U8 → F16 and U16 → F32 in EXR (half holds
    /// every 8-bit code exactly, not every 16-bit one), F16 → F32 in TIFF; U8 in JPEG, F32 in
    /// HDR.
    pub fn closest_depth(self, depth: SampleDepth) -> SampleDepth {
        use SampleDepth::*;
        if self.depths().contains(&depth) {
            return depth;
        }
        match (self, depth) {
            (Format::Png, _) => U16,
            (Format::Exr, U8) => F16,
            (Format::Tiff | Format::Exr | Format::Hdr, _) => F32,
            (Format::Jpeg, _) => U8,
        }
    }

    /// Whether the format can store alpha.
    pub fn has_alpha(self) -> bool {
        !matches!(self, Format::Jpeg | Format::Hdr)
    }

    /// The channel count actually stored when `channels` (1 gray, 2 gray + alpha, 3 RGB,
    /// 4 RGBA) are asked for at `depth`.
    ///
    /// JPEG and HDR drop alpha; HDR stores gray as R = G = B; TIFF stores gray + alpha, and
    /// float gray, as R = G = B (its encoder has no such layouts).
    pub fn stored_channels(self, channels: u8, depth: SampleDepth) -> u8 {
        let gray = channels <= 2;
        let alpha = channels.is_multiple_of(2) && self.has_alpha();
        let rgb = match self {
            Format::Hdr => true,
            Format::Tiff => alpha || depth.is_float(),
            _ => false,
        };
        match (gray && !rgb, alpha) {
            (true, false) => 1,
            (true, true) => 2,
            (false, false) => 3,
            (false, true) => 4,
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Format {
    type Err = Error;

    /// A format by name or by any of its extensions (`jpg`, `tif`), case-insensitively.
    fn from_str(s: &str) -> Result<Self> {
        Format::from_extension(s)
            .ok_or_else(|| Error::invalid("format", format!("unknown format {s:?}; valid: {}", supported())))
    }
}

/// The supported extensions, for messages: `png, jpg, jpeg, ...`.
fn supported() -> String {
    Format::ALL.iter().flat_map(|f| f.extensions()).copied().collect::<Vec<_>>().join(", ")
}

/// What a file held, as [`read_image`] found it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageInfo {
    /// 1 gray, 2 gray + alpha, 3 RGB, 4 RGBA.
    pub channels: u8,
    /// How each sample was stored (HDR's RGBE reads as F32).
    pub depth: SampleDepth,
    /// The format decoded, which is the one the contents show when they disagree with the
    /// extension.
    pub format: Format,
}

impl ImageInfo {
    /// Whether the file had an alpha channel.
    pub fn has_alpha(&self) -> bool {
        self.channels.is_multiple_of(2)
    }
}

/// How [`write_image`] stores an image; the format comes from the path's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteOptions {
    /// 1 gray, 2 gray + alpha, 3 RGB, 4 RGBA. Formats without alpha drop it; see
    /// [`Format::stored_channels`].
    pub channels: u8,
    /// The sample depth, or `None` for the format's [`Format::natural_depth`].
    pub depth: Option<SampleDepth>,
    /// How 8- and 16-bit colour is coded; ignored for float depths, which are linear.
    pub encoding: ColorEncoding,
}

impl Default for WriteOptions {
    /// RGBA (alpha dropped where the format has none) at the natural depth, sRGB-coded.
    fn default() -> Self {
        Self { channels: 4, depth: None, encoding: ColorEncoding::Srgb }
    }
}

impl WriteOptions {
    /// Options that write to `format` what `info` describes, as closely as the format allows:
    /// the same channels (less alpha where it has none) and the
    /// [`Format::closest_depth`] (16-bit PNG in → 16-bit TIFF out; float in → 16-bit PNG).
    pub fn like(info: &ImageInfo, format: Format, encoding: ColorEncoding) -> Self {
        let depth = format.closest_depth(info.depth);
        Self { channels: info.channels, depth: Some(depth), encoding }
    }

    /// The depth to write to `format`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `channels` or `depth`.
    fn resolve(&self, format: Format) -> Result<SampleDepth> {
        if !(1..=4).contains(&self.channels) {
            return Err(Error::invalid(
                "channels",
                format!(
                    "{} is not a channel count; use 1 (gray), 2 (gray+alpha), 3 (RGB) or 4 (RGBA)",
                    self.channels
                ),
            ));
        }
        let depth = self.depth.unwrap_or(format.natural_depth());
        if !format.depths().contains(&depth) {
            let valid: Vec<_> = format.depths().iter().map(|d| d.name()).collect();
            return Err(Error::invalid(
                "depth",
                format!("{format} cannot store {depth} samples; it stores {}", valid.join(", ")),
            ));
        }
        Ok(depth)
    }
}

/// The format a path's extension names (case-insensitive).
///
/// # Errors
/// [`Error::UnsupportedFormat`] naming the path, listing the supported extensions.
pub fn format_from_path(path: &Path) -> Result<Format> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    Format::from_extension(ext).ok_or_else(|| {
        let what = if ext.is_empty() { "no extension".to_string() } else { format!("extension {ext:?}") };
        Error::unsupported(
            path,
            format!("{what} is not one texmap reads or writes; supported: {}", supported()),
        )
    })
}

/// Read an image file as linear-light, premultiplied RGBA.
///
/// The extension must name a supported format; when the contents show another supported
/// format (a JPEG saved as `.png`), the contents win. `encoding` says how 8- and 16-bit
/// colour is coded; see the [module conventions](self). Declared sizes are checked against
/// [`crate::texture::MAX_SIDE`] and [`crate::texture::MAX_TEXELS`] before pixels are
/// allocated.
///
/// # Errors
/// [`Error::UnsupportedFormat`] for an unknown extension or a layout texmap cannot use (EXR
/// without R, G, B or Y channels); [`Error::Read`] naming the path and the reason for a file
/// that cannot be opened, is corrupt or truncated, or is empty or too large.
pub fn read_image(path: &Path, encoding: ColorEncoding) -> Result<(Image, ImageInfo)> {
    let named = format_from_path(path)?;
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut reader = BufReader::new(file);
    let head = reader.fill_buf().map_err(|e| Error::read(path, e))?;
    match read::sniff(head).unwrap_or(named) {
        Format::Exr => openexr::read(path, reader),
        format => read::read(path, reader, format, encoding),
    }
}

/// Write `image` to `path` in the format its extension names, as `options` say.
///
/// Colour is unpremultiplied and encoded (see the [module conventions](self)); the file
/// appears whole or not at all.
///
/// # Errors
/// [`Error::UnsupportedFormat`] for an unknown extension; [`Error::InvalidArgument`] naming
/// `channels` or `depth` (a depth the format cannot store, such as F32 PNG);
/// [`Error::Write`] naming the path when encoding or writing fails (a missing directory, a
/// full disk). On any error no file is left behind and an existing file is untouched.
pub fn write_image(path: &Path, image: &Image, options: &WriteOptions) -> Result<()> {
    let format = format_from_path(path)?;
    let depth = options.resolve(format)?;
    let layout = write::Layout::new(format, options.channels, depth);
    let bytes = write::encode(path, image, format, layout, depth, options)?;
    write::write_atomically(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for f in Format::ALL {
            assert_eq!(f.to_string().parse::<Format>().unwrap(), f);
            for ext in f.extensions() {
                assert_eq!(ext.to_uppercase().parse::<Format>().unwrap(), f);
            }
        }
        for d in SampleDepth::ALL {
            assert_eq!(d.to_string().parse::<SampleDepth>().unwrap(), d);
        }
        assert!("bmp".parse::<Format>().unwrap_err().to_string().starts_with("format:"));
        assert!("u32".parse::<SampleDepth>().unwrap_err().to_string().starts_with("depth:"));
    }

    #[test]
    fn formats_from_paths() {
        assert_eq!(format_from_path(Path::new("a/b.PNG")).unwrap(), Format::Png);
        assert_eq!(format_from_path(Path::new("b.jpeg")).unwrap(), Format::Jpeg);
        assert_eq!(format_from_path(Path::new("b.Tif")).unwrap(), Format::Tiff);
        let err = format_from_path(Path::new("dir/b.bmp")).unwrap_err().to_string();
        assert!(err.contains("dir/b.bmp") && err.contains("\"bmp\"") && err.contains("exr"), "{err}");
        let err = format_from_path(Path::new("noext")).unwrap_err().to_string();
        assert!(err.contains("noext") && err.contains("no extension"), "{err}");
    }

    #[test]
    fn natural_and_closest_depths_are_supported() {
        for f in Format::ALL {
            assert!(f.depths().contains(&f.natural_depth()), "{f}");
            for d in SampleDepth::ALL {
                assert!(f.depths().contains(&f.closest_depth(d)), "{f} {d}");
            }
        }
        assert_eq!(Format::Png.closest_depth(SampleDepth::F32), SampleDepth::U16);
        assert_eq!(Format::Tiff.closest_depth(SampleDepth::U16), SampleDepth::U16);
        assert_eq!(Format::Exr.closest_depth(SampleDepth::U8), SampleDepth::F16);
    }

    #[test]
    fn stored_channels_follow_the_format() {
        use SampleDepth::*;
        assert_eq!(Format::Png.stored_channels(2, U8), 2);
        assert_eq!(Format::Jpeg.stored_channels(4, U8), 3);
        assert_eq!(Format::Jpeg.stored_channels(2, U8), 1);
        assert_eq!(Format::Hdr.stored_channels(1, F32), 3);
        assert_eq!(Format::Hdr.stored_channels(4, F32), 3);
        assert_eq!(Format::Tiff.stored_channels(2, U16), 4);
        assert_eq!(Format::Tiff.stored_channels(1, U16), 1);
        assert_eq!(Format::Tiff.stored_channels(1, F32), 3);
        assert_eq!(Format::Exr.stored_channels(2, F16), 2);
    }

    #[test]
    fn like_keeps_what_the_format_allows() {
        let info = ImageInfo { channels: 4, depth: SampleDepth::U16, format: Format::Png };
        let o = WriteOptions::like(&info, Format::Tiff, ColorEncoding::Srgb);
        assert_eq!((o.channels, o.depth), (4, Some(SampleDepth::U16)));
        let o = WriteOptions::like(&info, Format::Jpeg, ColorEncoding::Srgb);
        assert_eq!(o.depth, Some(SampleDepth::U8));
        assert_eq!(Format::Jpeg.stored_channels(o.channels, SampleDepth::U8), 3);
        let info = ImageInfo { channels: 3, depth: SampleDepth::F32, format: Format::Exr };
        let o = WriteOptions::like(&info, Format::Png, ColorEncoding::Linear);
        assert_eq!((o.channels, o.depth, o.encoding), (3, Some(SampleDepth::U16), ColorEncoding::Linear));
    }

    #[test]
    fn options_are_validated() {
        let bad = |o: WriteOptions, f: Format| o.resolve(f).unwrap_err().to_string();
        let d = WriteOptions::default();
        assert!(bad(WriteOptions { channels: 0, ..d }, Format::Png).starts_with("channels:"));
        assert!(bad(WriteOptions { channels: 5, ..d }, Format::Png).starts_with("channels:"));
        let err = bad(WriteOptions { depth: Some(SampleDepth::F32), ..d }, Format::Png);
        assert!(err.starts_with("depth:") && err.contains("png"), "{err}");
        assert!(bad(WriteOptions { depth: Some(SampleDepth::U8), ..d }, Format::Exr).starts_with("depth:"));
        assert!(bad(WriteOptions { depth: Some(SampleDepth::F16), ..d }, Format::Hdr).starts_with("depth:"));
        assert_eq!(d.resolve(Format::Exr).unwrap(), SampleDepth::F32);
    }
}
