//! Reading PNG, JPEG, TIFF and HDR through the `image` crate.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use glam::Vec3;
use image::{DynamicImage, ImageDecoder, ImageReader, Limits};

use super::{Format, ImageInfo, SampleDepth};
use crate::color::{decode_u16_linear, decode_u8_linear, ColorEncoding};
use crate::error::{Error, Result};
use crate::texture::{check_size, Image, Rgba, MAX_SIDE, MAX_TEXELS};

/// The format a file's first bytes show, if it is one texmap reads.
pub(super) fn sniff(head: &[u8]) -> Option<Format> {
    const SIGNATURES: [(&[u8], Format); 8] = [
        (b"\x89PNG\r\n\x1a\n", Format::Png),
        (b"\xff\xd8\xff", Format::Jpeg),
        (b"II*\0", Format::Tiff),
        (b"MM\0*", Format::Tiff),
        (b"II+\0", Format::Tiff), // BigTIFF
        (b"MM\0+", Format::Tiff),
        (b"\x76\x2f\x31\x01", Format::Exr),
        (b"#?", Format::Hdr), // "#?RADIANCE" or "#?RGBE"
    ];
    SIGNATURES.iter().find(|(sig, _)| head.starts_with(sig)).map(|&(_, f)| f)
}

/// Decode `reader` as `format` (not EXR) into linear premultiplied RGBA.
pub(super) fn read(
    path: &Path,
    reader: BufReader<File>,
    format: Format,
    encoding: ColorEncoding,
) -> Result<(Image, ImageInfo)> {
    let image_format = match format {
        Format::Png => image::ImageFormat::Png,
        Format::Jpeg => image::ImageFormat::Jpeg,
        Format::Tiff => image::ImageFormat::Tiff,
        Format::Hdr => image::ImageFormat::Hdr,
        Format::Exr => image::ImageFormat::OpenExr,
    };
    let mut reader = ImageReader::with_format(reader, image_format);
    reader.limits(limits());
    let decoder = reader.into_decoder().map_err(|e| Error::read(path, e))?;

    // Refuse sizes past texmap's limits before the decoder allocates the pixels.
    let (width, height) = decoder.dimensions();
    check_size("size", width, height).map_err(|e| Error::read(path, e))?;
    let decoded = DynamicImage::from_decoder(decoder).map_err(|e| Error::read(path, e))?;

    // Decode colour per the encoding, alpha linearly; floats are linear already.
    let color8 = |c| encoding.decode_u8(c);
    let color16 = |c| encoding.decode_u16(c);
    let float = |v: f32| v;
    use SampleDepth::*;
    let (channels, depth, texels) = match &decoded {
        DynamicImage::ImageLuma8(b) => (1, U8, texels(b, 1, color8, decode_u8_linear)),
        DynamicImage::ImageLumaA8(b) => (2, U8, texels(b, 2, color8, decode_u8_linear)),
        DynamicImage::ImageRgb8(b) => (3, U8, texels(b, 3, color8, decode_u8_linear)),
        DynamicImage::ImageRgba8(b) => (4, U8, texels(b, 4, color8, decode_u8_linear)),
        DynamicImage::ImageLuma16(b) => (1, U16, texels(b, 1, color16, decode_u16_linear)),
        DynamicImage::ImageLumaA16(b) => (2, U16, texels(b, 2, color16, decode_u16_linear)),
        DynamicImage::ImageRgb16(b) => (3, U16, texels(b, 3, color16, decode_u16_linear)),
        DynamicImage::ImageRgba16(b) => (4, U16, texels(b, 4, color16, decode_u16_linear)),
        DynamicImage::ImageRgb32F(b) => (3, F32, texels(b, 3, float, float)),
        DynamicImage::ImageRgba32F(b) => (4, F32, texels(b, 4, float, float)),
        other => {
            return Err(Error::unsupported(
                path,
                format!("colour type {:?} is not one texmap reads", other.color()),
            ))
        }
    };
    let image = Image::from_texels(width, height, texels).map_err(|e| Error::read(path, e))?;
    Ok((image, ImageInfo { channels, depth, format }))
}

/// Decoder limits matching texmap's: no side past [`MAX_SIDE`], and no more memory than an
/// f32 RGBA image of [`MAX_TEXELS`] takes.
fn limits() -> Limits {
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    limits.max_alloc = Some(MAX_TEXELS * 16);
    limits
}

/// Premultiplied texels from interleaved samples, `channels` (1–4) per texel; gray becomes
/// R = G = B. Also what [`crate::cv`] decodes arrays with (through [`texels_into`]).
pub(crate) fn texels<T: Copy>(
    samples: &[T],
    channels: usize,
    color: impl Fn(T) -> f32,
    alpha: impl Fn(T) -> f32,
) -> Vec<Rgba> {
    let mut out = vec![Rgba::ZERO; samples.len() / channels.max(1)];
    texels_into(&mut out, samples, channels, color, alpha);
    out
}

/// [`texels`] written into `out` (one texel per `channels` samples, as many as both hold).
pub(crate) fn texels_into<T: Copy>(
    out: &mut [Rgba],
    samples: &[T],
    channels: usize,
    color: impl Fn(T) -> f32,
    alpha: impl Fn(T) -> f32,
) {
    for (o, p) in out.iter_mut().zip(samples.chunks_exact(channels.max(1))) {
        let (rgb, a) = match *p {
            [y] => (Vec3::splat(color(y)), 1.0),
            [y, a] => (Vec3::splat(color(y)), alpha(a)),
            [r, g, b] => (Vec3::new(color(r), color(g), color(b)), 1.0),
            [r, g, b, a, ..] => (Vec3::new(color(r), color(g), color(b)), alpha(a)),
            [] => (Vec3::ZERO, 0.0), // chunks_exact never yields an empty chunk
        };
        *o = (rgb * a).extend(a);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signatures_are_recognised() {
        assert_eq!(sniff(b"\x89PNG\r\n\x1a\n...."), Some(Format::Png));
        assert_eq!(sniff(b"\xff\xd8\xff\xe0"), Some(Format::Jpeg));
        assert_eq!(sniff(b"MM\0*\0\0"), Some(Format::Tiff));
        assert_eq!(sniff(b"\x76\x2f\x31\x01\x02"), Some(Format::Exr));
        assert_eq!(sniff(b"#?RADIANCE\n"), Some(Format::Hdr));
        assert_eq!(sniff(b"GIF89a"), None);
        assert_eq!(sniff(b""), None);
    }

    #[test]
    fn texels_premultiply_and_spread_gray() {
        let lin = |c: u8| f32::from(c) / 255.0;
        let t = texels(&[51u8, 102], 2, lin, lin);
        let a = 102.0 / 255.0;
        assert_eq!(t, vec![Rgba::new(0.2 * a, 0.2 * a, 0.2 * a, a)]);
        let t = texels(&[255u8, 0, 51], 3, lin, lin);
        assert_eq!(t, vec![Rgba::new(1.0, 0.0, 0.2, 1.0)]);
    }
}
