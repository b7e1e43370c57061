//! OpenEXR through the `exr` crate: half, float and uint channels, RGB(A) or luminance Y(A).
//!
//! EXR colour is premultiplied by its specification, so RGBA is read and written as it is.
//! The image is the data window of the first non-deep part at its largest resolution level;
//! the data window's origin is not kept.

use std::borrow::Cow;
use std::fs::File;
use std::io::{BufReader, Cursor, Seek, SeekFrom};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use exr::image::{AnyChannel, AnyChannels, FlatSamples, Layer};
use exr::meta::header::LayerAttributes;
use exr::meta::MetaData;
use exr::prelude::{f16, Encoding, ReadChannels, ReadLayers, SmallVec, WritableImage};

use super::write::{luminance, straight, Layout};
use super::{Format, ImageInfo, SampleDepth};
use crate::error::{Error, Result};
use crate::texture::{check_size, Image, Rgba, MAX_TEXELS};

/// Decoded samples one file may hold in all channels: as much as an f32 RGBA image of
/// [`MAX_TEXELS`].
const MAX_SAMPLE_BYTES: u64 = MAX_TEXELS * 16;

/// Read the EXR file behind `reader` into linear premultiplied RGBA.
///
/// R, G and B (any missing one 0) or, failing those, Y (as R = G = B); A, or alpha 1.
/// Channels match by name, exactly or by the last `.`-separated part ignoring case
/// (`diffuse.R`).
pub(super) fn read(path: &Path, mut reader: BufReader<File>) -> Result<(Image, ImageInfo)> {
    // The exr crate has panicked on malformed files (its issue #237, in PIZ decoding): catch
    // that, and decode on this thread (`non_parallel`) so that a panic can be caught at all.
    let decoded = catch_unwind(AssertUnwindSafe(|| {
        // Check the declared sizes before any pixels are allocated.
        let meta = MetaData::read_from_buffered(&mut reader, false).map_err(|e| Error::read(path, e))?;
        for header in meta.headers.iter().filter(|h| !h.deep) {
            check_exr_size(path, header.layer_size.width(), header.layer_size.height())?;
            let samples =
                (header.layer_size.area() as u64).saturating_mul(header.channels.bytes_per_pixel as u64);
            if samples > MAX_SAMPLE_BYTES {
                return Err(Error::read(
                    path,
                    format!(
                        "{} channels hold {samples} bytes of samples, over the limit of {MAX_SAMPLE_BYTES}",
                        header.channels.list.len()
                    ),
                ));
            }
        }
        reader.seek(SeekFrom::Start(0)).map_err(|e| Error::read(path, e))?;
        exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .non_parallel()
            .from_buffered(reader)
            .map_err(|e| Error::read(path, e))
    }));
    let layer = match decoded {
        Ok(image) => image?.layer_data,
        Err(_) => return Err(Error::read(path, "the OpenEXR decoder failed on malformed data")),
    };
    let (width, height) = check_exr_size(path, layer.size.width(), layer.size.height())?;
    let n = layer.size.area();

    // Pick the channels.
    let list = &layer.channel_data.list;
    let find = |want: &str| {
        list.iter().find(|c| c.name.to_string() == want).or_else(|| {
            list.iter()
                .find(|c| c.name.to_string().rsplit('.').next().is_some_and(|s| s.eq_ignore_ascii_case(want)))
        })
    };
    let rgb = [find("R"), find("G"), find("B")];
    let (gray, colour_channels) = if rgb.iter().any(Option::is_some) {
        (false, rgb.to_vec())
    } else if let Some(y) = find("Y") {
        (true, vec![Some(y)])
    } else {
        let names: Vec<_> = list.iter().map(|c| c.name.to_string()).collect();
        return Err(Error::unsupported(
            path,
            format!("no R, G, B or Y channel to read (channels: {})", names.join(", ")),
        ));
    };
    let alpha = find("A");

    // Half only when every channel read is half.
    let all_half = colour_channels
        .iter()
        .chain([&alpha])
        .flatten()
        .all(|c| matches!(c.sample_data, FlatSamples::F16(_)));
    let colour: Vec<_> = colour_channels.into_iter().map(|c| plane(path, c, n)).collect::<Result<_>>()?;
    let alpha_plane = plane(path, alpha, n)?;
    let sample = |p: &Option<Cow<'_, [f32]>>, i: usize, default: f32| p.as_ref().map_or(default, |p| p[i]);
    let texels: Vec<Rgba> = (0..n)
        .map(|i| {
            let a = sample(&alpha_plane, i, 1.0);
            if gray {
                let y = sample(&colour[0], i, 0.0);
                Rgba::new(y, y, y, a)
            } else {
                Rgba::new(
                    sample(&colour[0], i, 0.0),
                    sample(&colour[1], i, 0.0),
                    sample(&colour[2], i, 0.0),
                    a,
                )
            }
        })
        .collect();

    let depth = if all_half { SampleDepth::F16 } else { SampleDepth::F32 };
    let channels = match (gray, alpha.is_some()) {
        (true, false) => 1,
        (true, true) => 2,
        (false, false) => 3,
        (false, true) => 4,
    };
    let image = Image::from_texels(width, height, texels).map_err(|e| Error::read(path, e))?;
    Ok((image, ImageInfo { channels, depth, format: Format::Exr }))
}

/// Channel `c` as f32 samples, one per pixel of `n`.
fn plane<'a>(
    path: &Path,
    c: Option<&'a AnyChannel<FlatSamples>>,
    n: usize,
) -> Result<Option<Cow<'a, [f32]>>> {
    let Some(c) = c else { return Ok(None) };
    if c.sampling.width() != 1 || c.sampling.height() != 1 {
        return Err(Error::unsupported(path, format!("channel {} is subsampled", c.name)));
    }
    let values: Cow<'a, [f32]> = match &c.sample_data {
        FlatSamples::F16(v) => v.iter().map(|h| h.to_f32()).collect(),
        FlatSamples::F32(v) => Cow::Borrowed(v),
        FlatSamples::U32(v) => v.iter().map(|&u| u as f32).collect(),
    };
    if values.len() != n {
        return Err(Error::read(path, format!("channel {} has {} samples, not {n}", c.name, values.len())));
    }
    Ok(Some(values))
}

/// A declared EXR size as texmap's `(width, height)`, checked.
fn check_exr_size(path: &Path, width: usize, height: usize) -> Result<(u32, u32)> {
    let side = |s: usize| u32::try_from(s).unwrap_or(u32::MAX);
    let (w, h) = (side(width), side(height));
    check_size("size", w, h).map_err(|e| Error::read(path, e))?;
    Ok((w, h))
}

/// Encode `image` as OpenEXR (ZIP-compressed scan lines) with `layout`'s channels at F16 or
/// F32 `depth`.
///
/// With alpha, colour is stored premultiplied, as EXR specifies; without, straight.
pub(super) fn encode(image: &Image, layout: Layout, depth: SampleDepth) -> exr::error::Result<Vec<u8>> {
    let colour = |t: Rgba| if layout.alpha() { t.truncate() } else { straight(t) };
    let texels = image.texels();
    let channel = |name: &str, f: &dyn Fn(Rgba) -> f32| {
        let samples = match depth {
            SampleDepth::F16 => FlatSamples::F16(texels.iter().map(|&t| f16::from_f32(f(t))).collect()),
            _ => FlatSamples::F32(texels.iter().map(|&t| f(t)).collect()),
        };
        AnyChannel::new(name, samples)
    };
    let mut list = SmallVec::new();
    if layout.gray {
        list.push(channel("Y", &|t| luminance(colour(t))));
    } else {
        list.push(channel("R", &|t| colour(t).x));
        list.push(channel("G", &|t| colour(t).y));
        list.push(channel("B", &|t| colour(t).z));
    }
    if layout.alpha() {
        list.push(channel("A", &|t| t.w));
    }
    let size = (image.width() as usize, image.height() as usize);
    let layer =
        Layer::new(size, LayerAttributes::default(), Encoding::SMALL_LOSSLESS, AnyChannels::sort(list));
    let mut out = Vec::new();
    exr::image::Image::from_layer(layer).write().to_buffered(Cursor::new(&mut out))?;
    Ok(out)
}
