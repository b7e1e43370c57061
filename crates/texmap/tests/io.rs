//! Reading and writing image files: round trips per format, the colour and alpha conventions,
//! and failures that must name the file and leave nothing half-written.

use std::fs;
use std::path::{Path, PathBuf};

use exr::prelude::f16;
use glam::Vec4;
use image::{DynamicImage, ExtendedColorType, ImageFormat};
use texmap::color::{decode_u16, decode_u16_linear, decode_u8, decode_u8_linear, encode_u16, encode_u8};
use texmap::io::{self, ColorEncoding, Format, ImageInfo, SampleDepth, WriteOptions};
use texmap::{Error, Image};

const W: u32 = 16;
const H: u32 = 16;

// ---------------------------------------------------------------------------------------
// Helpers

/// 8-bit codes for `W × H` texels of `channels`: each colour channel runs through all 256
/// codes; alpha stays in 1..=255 so that colour survives premultiplication.
fn codes8(channels: usize) -> Vec<u8> {
    (0..(W * H) as usize)
        .flat_map(|p| {
            (0..channels).map(move |ch| {
                let c = ((p * (2 * ch + 1) + 37 * ch) % 256) as u8;
                if channels.is_multiple_of(2) && ch == channels - 1 {
                    c.max(1)
                } else {
                    c
                }
            })
        })
        .collect()
}

/// 16-bit codes, spread over the range by a multiplicative hash; alpha ≥ 1.
fn codes16(channels: usize) -> Vec<u16> {
    (0..(W * H) as usize)
        .flat_map(|p| {
            (0..channels).map(move |ch| {
                let c = ((p as u32 * 40_503 + ch as u32 * 12_345 + 7) % 65_536) as u16;
                if channels.is_multiple_of(2) && ch == channels - 1 {
                    c.max(1)
                } else {
                    c
                }
            })
        })
        .collect()
}

fn ne_bytes(codes: &[u16]) -> Vec<u8> {
    codes.iter().flat_map(|c| c.to_ne_bytes()).collect()
}

fn color_type(channels: usize, sixteen: bool) -> ExtendedColorType {
    use ExtendedColorType::*;
    match (channels, sixteen) {
        (1, false) => L8,
        (2, false) => La8,
        (3, false) => Rgb8,
        (4, false) => Rgba8,
        (1, true) => L16,
        (2, true) => La16,
        (3, true) => Rgb16,
        _ => Rgba16,
    }
}

/// The texels texmap must read from interleaved codes: colour decoded by `dec`, alpha
/// linear, colour × alpha, gray spread to R = G = B.
fn expected<T: Copy>(
    codes: &[T],
    channels: usize,
    dec: impl Fn(T) -> f32,
    alpha: impl Fn(T) -> f32,
) -> Vec<Vec4> {
    codes
        .chunks_exact(channels)
        .map(|p| {
            let a = if channels.is_multiple_of(2) { alpha(p[channels - 1]) } else { 1.0 };
            let (r, g, b) = if channels <= 2 { (p[0], p[0], p[0]) } else { (p[0], p[1], p[2]) };
            Vec4::new(dec(r) * a, dec(g) * a, dec(b) * a, a)
        })
        .collect()
}

/// The raw samples the `image` crate decodes from `path`: (channels, 16-bit?, samples).
fn raw(path: &Path) -> (usize, bool, Vec<u16>) {
    let img = image::ImageReader::open(path).unwrap().decode().unwrap();
    let widen = |v: &[u8]| v.iter().map(|&c| u16::from(c)).collect::<Vec<_>>();
    match img {
        DynamicImage::ImageLuma8(b) => (1, false, widen(&b)),
        DynamicImage::ImageLumaA8(b) => (2, false, widen(&b)),
        DynamicImage::ImageRgb8(b) => (3, false, widen(&b)),
        DynamicImage::ImageRgba8(b) => (4, false, widen(&b)),
        DynamicImage::ImageLuma16(b) => (1, true, b.into_raw()),
        DynamicImage::ImageLumaA16(b) => (2, true, b.into_raw()),
        DynamicImage::ImageRgb16(b) => (3, true, b.into_raw()),
        DynamicImage::ImageRgba16(b) => (4, true, b.into_raw()),
        other => panic!("unexpected {:?}", other.color()),
    }
}

fn dir_entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<_> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    names
}

/// A smooth test image: premultiplied, values in [0, 1], alpha in [0.25, 1].
fn smooth(alpha: bool) -> Image {
    Image::from_fn(W, H, |i, j| {
        let (u, v) = (i as f32 / (W - 1) as f32, j as f32 / (H - 1) as f32);
        let a = if alpha { 0.25 + 0.75 * u * v } else { 1.0 };
        Vec4::new(u * a, v * a, (1.0 - u) * a, a)
    })
    .unwrap()
}

fn assert_read_error(result: texmap::Result<(Image, ImageInfo)>, path: &Path) {
    match result {
        Err(e @ Error::Read { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains(&path.display().to_string()) && msg.contains("cannot read"), "{msg}");
        }
        Err(e) => panic!("{}: expected a read error, got {e:?}", path.display()),
        Ok(_) => panic!("{}: read succeeded", path.display()),
    }
}

// ---------------------------------------------------------------------------------------
// Round trips

/// Codes written by the `image` crate read as the expected texels, and texmap writes the same
/// codes back (checked by decoding with the `image` crate).
#[test]
fn png_8_bit_round_trips_exactly_for_1_to_4_channels() {
    let dir = tempfile::tempdir().unwrap();
    for channels in 1..=4 {
        let codes = codes8(channels);
        let src = dir.path().join(format!("src{channels}.png"));
        image::save_buffer_with_format(&src, &codes, W, H, color_type(channels, false), ImageFormat::Png)
            .unwrap();

        let (img, info) = io::read_image(&src, ColorEncoding::Srgb).unwrap();
        assert_eq!(info, ImageInfo { channels: channels as u8, depth: SampleDepth::U8, format: Format::Png });
        assert_eq!(
            img.texels(),
            expected(&codes, channels, decode_u8, decode_u8_linear),
            "{channels} channels"
        );

        let out = dir.path().join(format!("out{channels}.png"));
        io::write_image(&out, &img, &WriteOptions::like(&info, Format::Png, ColorEncoding::Srgb)).unwrap();
        let back = raw(&out);
        assert_eq!((back.0, back.1), (channels, false));
        assert!(back.2.iter().zip(&codes).all(|(&a, &b)| a == u16::from(b)), "{channels} channels");
    }
}

#[test]
fn png_16_bit_round_trips_exactly_for_1_to_4_channels() {
    let dir = tempfile::tempdir().unwrap();
    for channels in 1..=4 {
        let codes = codes16(channels);
        let src = dir.path().join(format!("src{channels}.png"));
        let bytes = ne_bytes(&codes);
        image::save_buffer_with_format(&src, &bytes, W, H, color_type(channels, true), ImageFormat::Png)
            .unwrap();

        let (img, info) = io::read_image(&src, ColorEncoding::Srgb).unwrap();
        assert_eq!((info.channels, info.depth), (channels as u8, SampleDepth::U16));
        assert_eq!(
            img.texels(),
            expected(&codes, channels, decode_u16, decode_u16_linear),
            "{channels} channels"
        );

        let out = dir.path().join(format!("out{channels}.png"));
        io::write_image(&out, &img, &WriteOptions::like(&info, Format::Png, ColorEncoding::Srgb)).unwrap();
        assert_eq!(raw(&out), (channels, true, codes), "{channels} channels");
    }
}

#[test]
fn tiff_8_and_16_bit_round_trip_exactly() {
    let dir = tempfile::tempdir().unwrap();
    // The `image` crate's TIFF encoder has no gray + alpha layout.
    for channels in [1, 3, 4] {
        let codes = codes16(channels);
        let src = dir.path().join(format!("src{channels}.tif"));
        let bytes = ne_bytes(&codes);
        image::save_buffer_with_format(&src, &bytes, W, H, color_type(channels, true), ImageFormat::Tiff)
            .unwrap();
        let (img, info) = io::read_image(&src, ColorEncoding::Srgb).unwrap();
        assert_eq!(
            info,
            ImageInfo { channels: channels as u8, depth: SampleDepth::U16, format: Format::Tiff }
        );
        assert_eq!(img.texels(), expected(&codes, channels, decode_u16, decode_u16_linear));

        // 16-bit TIFF in → 16-bit TIFF out, and 16-bit PNG out.
        for ext in ["tiff", "png"] {
            let out = dir.path().join(format!("out{channels}.{ext}"));
            let format = io::format_from_path(&out).unwrap();
            io::write_image(&out, &img, &WriteOptions::like(&info, format, ColorEncoding::Srgb)).unwrap();
            assert_eq!(raw(&out), (channels, true, codes.clone()), "{channels} channels to {ext}");
        }

        let codes = codes8(channels);
        let src = dir.path().join(format!("src{channels}_8.tiff"));
        image::save_buffer_with_format(&src, &codes, W, H, color_type(channels, false), ImageFormat::Tiff)
            .unwrap();
        let (img, info) = io::read_image(&src, ColorEncoding::Srgb).unwrap();
        assert_eq!(info.depth, SampleDepth::U8);
        let out = dir.path().join(format!("out{channels}_8.tif"));
        io::write_image(&out, &img, &WriteOptions::like(&info, Format::Tiff, ColorEncoding::Srgb)).unwrap();
        let back = raw(&out);
        assert!(back.2.iter().zip(&codes).all(|(&a, &b)| a == u16::from(b)));
    }
}

#[test]
fn tiff_stores_gray_alpha_and_floats_as_rgb() {
    let dir = tempfile::tempdir().unwrap();
    let img = smooth(true);
    let gray = Image::from_fn(W, H, |i, _| Vec4::new(0.3, 0.3, 0.3, 1.0) * (i as f32 / W as f32)).unwrap();
    let ya = dir.path().join("ya.tif");
    let o = WriteOptions { channels: 2, depth: Some(SampleDepth::U16), encoding: ColorEncoding::Srgb };
    io::write_image(&ya, &img, &o).unwrap();
    let (_, info) = io::read_image(&ya, ColorEncoding::Srgb).unwrap();
    assert_eq!(info.channels, 4);

    // Float TIFF is linear and exact.
    let f = dir.path().join("f.tif");
    let o = WriteOptions { channels: 4, depth: Some(SampleDepth::F32), encoding: ColorEncoding::Srgb };
    io::write_image(&f, &gray, &o).unwrap();
    let (back, info) = io::read_image(&f, ColorEncoding::Srgb).unwrap();
    assert_eq!((info.channels, info.depth), (4, SampleDepth::F32));
    // Unpremultiply then premultiply again: within 2 f32 ulps of the value.
    for (a, b) in back.texels().iter().zip(gray.texels()) {
        assert!((*a - *b).abs().max_element() <= 2.0 * f32::EPSILON * b.max_element(), "{a} vs {b}");
    }
}

#[test]
fn exr_float_round_trips_exactly() {
    let dir = tempfile::tempdir().unwrap();
    // Values past [0, 1], negative, and colour where alpha is 0 (emission): EXR keeps them all,
    // premultiplied as stored.
    let img = Image::from_fn(W, H, |i, j| {
        let a = if i == 0 { 0.0 } else { j as f32 / (H - 1) as f32 };
        Vec4::new(i as f32 * 3.7, -(j as f32) * 0.01, 1e-3 * (i * j) as f32, a)
    })
    .unwrap();
    let path = dir.path().join("f.exr");
    io::write_image(&path, &img, &WriteOptions::default()).unwrap();
    let (back, info) = io::read_image(&path, ColorEncoding::Srgb).unwrap();
    assert_eq!(info, ImageInfo { channels: 4, depth: SampleDepth::F32, format: Format::Exr });
    assert_eq!(back, img);

    // RGB: opaque colour exact.
    let opaque = Image::from_fn(W, H, |i, j| Vec4::new(i as f32 * 0.37, j as f32, 2.5, 1.0)).unwrap();
    let o = WriteOptions { channels: 3, ..WriteOptions::default() };
    io::write_image(&path, &opaque, &o).unwrap();
    let (back, info) = io::read_image(&path, ColorEncoding::Srgb).unwrap();
    assert_eq!((info.channels, info.depth), (3, SampleDepth::F32));
    assert_eq!(back, opaque);

    // Y: gray in, gray out; the Rec. 709 weights sum to 1 within an f32 ulp or two.
    let gray = Image::from_fn(W, H, |i, _| Vec4::new(i as f32, i as f32, i as f32, 1.0)).unwrap();
    let o = WriteOptions { channels: 1, ..WriteOptions::default() };
    io::write_image(&path, &gray, &o).unwrap();
    let (back, info) = io::read_image(&path, ColorEncoding::Srgb).unwrap();
    assert_eq!(info.channels, 1);
    for (a, b) in back.texels().iter().zip(gray.texels()) {
        assert!((*a - *b).abs().max_element() <= 4.0 * f32::EPSILON * b.x, "{a} vs {b}");
    }
}

#[test]
fn exr_half_round_trips_to_half_precision() {
    let dir = tempfile::tempdir().unwrap();
    let img = Image::from_fn(W, H, |i, j| Vec4::new(i as f32 / 7.0, j as f32 * 100.3, 0.001 * i as f32, 0.5))
        .unwrap();
    let half = |v: f32| f16::from_f32(v).to_f32();
    let path = dir.path().join("h.exr");
    for channels in 1..=4u8 {
        let o = WriteOptions { channels, depth: Some(SampleDepth::F16), ..WriteOptions::default() };
        io::write_image(&path, &img, &o).unwrap();
        let (back, info) = io::read_image(&path, ColorEncoding::Srgb).unwrap();
        assert_eq!((info.channels, info.depth), (channels, SampleDepth::F16));
        for (a, t) in back.texels().iter().zip(img.texels()) {
            match channels {
                // Each stored value is the nearest half: premultiplied with alpha, straight
                // (÷ 0.5, exact) without.
                4 => assert_eq!(*a, Vec4::new(half(t.x), half(t.y), half(t.z), half(t.w))),
                3 => assert_eq!(*a, Vec4::new(half(t.x / 0.5), half(t.y / 0.5), half(t.z / 0.5), 1.0)),
                // Y: the luminance, within half's relative rounding error of 2^-11.
                _ => {
                    let rgb = if channels == 2 { t.truncate() } else { t.truncate() / 0.5 };
                    let y = 0.2126 * rgb.x + 0.7152 * rgb.y + 0.0722 * rgb.z;
                    assert!((a.x - y).abs() <= y.abs() / 2048.0 + 1e-7, "{channels}: {a} vs {y}");
                    assert_eq!((a.x, a.x), (a.y, a.z));
                    assert_eq!(a.w, if channels == 2 { 0.5 } else { 1.0 });
                }
            }
        }
    }
}

#[test]
fn exr_from_other_writers_reads_y_and_layer_prefixed_channels() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let n = (W * H) as usize;
    let y: Vec<f16> = (0..n).map(|k| f16::from_f32(k as f32 / 8.0)).collect();
    let path = dir.path().join("y.exr");
    let channels =
        AnyChannels::sort(SmallVec::from_vec(vec![AnyChannel::new("Y", FlatSamples::F16(y.clone()))]));
    let layer =
        Layer::new((W as usize, H as usize), LayerAttributes::default(), Encoding::FAST_LOSSLESS, channels);
    exr::image::Image::from_layer(layer).write().to_file(&path).unwrap();
    let (img, info) = texmap::io::read_image(&path, ColorEncoding::Srgb).unwrap();
    assert_eq!(info, ImageInfo { channels: 1, depth: SampleDepth::F16, format: Format::Exr });
    assert_eq!(img.get(3, 1), Vec4::new(19.0 / 8.0, 19.0 / 8.0, 19.0 / 8.0, 1.0));

    // "diffuse.R" etc. match by their last part; a missing B reads as 0; PIZ compression.
    let plane = |v: f32| FlatSamples::F32(vec![v; n]);
    let list = vec![AnyChannel::new("diffuse.R", plane(0.25)), AnyChannel::new("diffuse.G", plane(0.5))];
    let layer = Layer::new(
        (W as usize, H as usize),
        LayerAttributes::default(),
        Encoding::SMALL_FAST_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(list)),
    );
    let path = dir.path().join("rg.exr");
    exr::image::Image::from_layer(layer).write().to_file(&path).unwrap();
    let (img, info) = texmap::io::read_image(&path, ColorEncoding::Srgb).unwrap();
    assert_eq!((info.channels, info.depth), (3, SampleDepth::F32));
    assert!(img.texels().iter().all(|&t| t == Vec4::new(0.25, 0.5, 0.0, 1.0)));

    // No colour channel at all: unsupported, naming the channels.
    let layer = Layer::new(
        (W as usize, H as usize),
        LayerAttributes::default(),
        Encoding::UNCOMPRESSED,
        AnyChannels::sort(SmallVec::from_vec(vec![AnyChannel::new("Z", plane(1.0))])),
    );
    let path = dir.path().join("z.exr");
    exr::image::Image::from_layer(layer).write().to_file(&path).unwrap();
    let err = texmap::io::read_image(&path, ColorEncoding::Srgb).unwrap_err();
    assert!(matches!(err, texmap::Error::UnsupportedFormat { .. }) && err.to_string().contains("Z"), "{err}");
}

#[test]
fn hdr_round_trips_to_rgbe_precision() {
    let dir = tempfile::tempdir().unwrap();
    let img =
        Image::from_fn(W, H, |i, j| Vec4::new(i as f32 * 13.1, 0.01 * j as f32, 1.0 / (1 + i) as f32, 1.0))
            .unwrap();
    let path = dir.path().join("x.hdr");
    io::write_image(&path, &img, &WriteOptions::default()).unwrap();
    let (back, info) = io::read_image(&path, ColorEncoding::Srgb).unwrap();
    assert_eq!(info, ImageInfo { channels: 3, depth: SampleDepth::F32, format: Format::Hdr });
    // RGBE: an 8-bit mantissa per channel under the exponent of the largest, truncated on
    // encoding; so each channel is within max(r, g, b) / 128 below its value.
    for (a, b) in back.texels().iter().zip(img.texels()) {
        let tol = b.truncate().max_element() / 128.0;
        assert!((*a - *b).abs().max_element() <= tol, "{a} vs {b}");
        assert_eq!(a.w, 1.0);
    }
    // Alpha is dropped and the straight colour kept.
    let half = Image::new(2, 2, Vec4::new(1.0, 0.5, 0.25, 0.5)).unwrap();
    io::write_image(&path, &half, &WriteOptions::default()).unwrap();
    let (back, _) = io::read_image(&path, ColorEncoding::Srgb).unwrap();
    assert_eq!(back.get(1, 1), Vec4::new(2.0, 1.0, 0.5, 1.0));
}

#[test]
fn jpeg_round_trips_within_a_stated_error() {
    let dir = tempfile::tempdir().unwrap();
    let img = Image::from_fn(64, 64, |i, j| {
        let (u, v) = (i as f32 / 63.0, j as f32 / 63.0);
        Vec4::new(u * u, v, 0.5 * (u + v), 1.0)
    })
    .unwrap();
    for channels in 1..=4u8 {
        let path = dir.path().join(format!("x{channels}.jpg"));
        let o = WriteOptions { channels, ..WriteOptions::default() };
        io::write_image(&path, &img, &o).unwrap();
        let (back, info) = io::read_image(&path, ColorEncoding::Srgb).unwrap();
        let stored = if channels <= 2 { 1 } else { 3 };
        assert_eq!(info, ImageInfo { channels: stored, depth: SampleDepth::U8, format: Format::Jpeg });
        // Compare in 8-bit sRGB codes, against the gray (Rec. 709 luminance) the file holds
        // for 1 and 2 channels. Measured at quality 90 on this smooth image: mean 0.26 codes,
        // worst 2 for gray; mean 0.84, worst 8 for RGB (4:2:0 chroma subsampling). Bound with
        // headroom: mean under 1.5, none over 12.
        let (mut sum, mut worst, mut count) = (0.0, 0.0f64, 0);
        for (a, b) in back.texels().iter().zip(img.texels()) {
            let want = if stored == 1 { Vec4::splat(0.2126 * b.x + 0.7152 * b.y + 0.0722 * b.z) } else { *b };
            for k in 0..3 {
                let d = (f64::from(encode_u8(a[k])) - f64::from(encode_u8(want[k]))).abs();
                sum += d;
                worst = worst.max(d);
                count += 1;
            }
            assert_eq!(a.w, 1.0);
        }
        let mean = sum / count as f64;
        assert!(mean < 1.5 && worst <= 12.0, "{channels} channels: mean {mean}, worst {worst}");
    }
}

// ---------------------------------------------------------------------------------------
// Colour encoding and alpha

#[test]
fn linear_encoding_round_trips_and_differs_from_srgb() {
    let dir = tempfile::tempdir().unwrap();
    for channels in 1..=4 {
        let codes = codes8(channels);
        let src = dir.path().join(format!("src{channels}.png"));
        image::save_buffer_with_format(&src, &codes, W, H, color_type(channels, false), ImageFormat::Png)
            .unwrap();
        let (img, info) = io::read_image(&src, ColorEncoding::Linear).unwrap();
        assert_eq!(img.texels(), expected(&codes, channels, decode_u8_linear, decode_u8_linear));
        let out = dir.path().join(format!("out{channels}.png"));
        io::write_image(&out, &img, &WriteOptions::like(&info, Format::Png, ColorEncoding::Linear)).unwrap();
        assert!(raw(&out).2.iter().zip(&codes).all(|(&a, &b)| a == u16::from(b)));
    }
    let codes16 = codes16(3);
    let src = dir.path().join("src16.png");
    image::save_buffer_with_format(
        &src,
        &ne_bytes(&codes16),
        W,
        H,
        ExtendedColorType::Rgb16,
        ImageFormat::Png,
    )
    .unwrap();
    let (img, info) = io::read_image(&src, ColorEncoding::Linear).unwrap();
    assert_eq!(img.texels(), expected(&codes16, 3, decode_u16_linear, decode_u16_linear));
    let out = dir.path().join("out16.png");
    io::write_image(&out, &img, &WriteOptions::like(&info, Format::Png, ColorEncoding::Linear)).unwrap();
    assert_eq!(raw(&out).2, codes16);

    // The same code reads differently under the two encodings.
    let gray = dir.path().join("g.png");
    image::save_buffer_with_format(&gray, &[128], 1, 1, ExtendedColorType::L8, ImageFormat::Png).unwrap();
    let (s, _) = io::read_image(&gray, ColorEncoding::Srgb).unwrap();
    let (l, _) = io::read_image(&gray, ColorEncoding::Linear).unwrap();
    assert_eq!(s.get(0, 0).x, decode_u8(128));
    assert_eq!(l.get(0, 0).x, 128.0 / 255.0);
    assert!((s.get(0, 0).x - 0.2158605).abs() < 1e-6, "sRGB 128 is 0.2158605 linear");
}

#[test]
fn alpha_is_premultiplied_in_linear_light_and_divided_out_on_writing() {
    let dir = tempfile::tempdir().unwrap();
    // Read: straight sRGB (200, 100, 50) at alpha code 128 → (lin(c) · a, a), a = 128/255.
    let src = dir.path().join("a.png");
    image::save_buffer_with_format(
        &src,
        &[200, 100, 50, 128],
        1,
        1,
        ExtendedColorType::Rgba8,
        ImageFormat::Png,
    )
    .unwrap();
    let (img, _) = io::read_image(&src, ColorEncoding::Srgb).unwrap();
    let a = 128.0 / 255.0;
    assert_eq!(img.get(0, 0), Vec4::new(decode_u8(200) * a, decode_u8(100) * a, decode_u8(50) * a, a));

    // Write: (lin(c) · 0.5, 0.5) → colour c, alpha 0.5 (32768 of 65535, rounded to nearest).
    let c = [51_000u16, 20_000, 300];
    let lin = c.map(decode_u16);
    let texels = vec![
        Vec4::new(lin[0] * 0.5, lin[1] * 0.5, lin[2] * 0.5, 0.5),
        Vec4::new(0.3, 0.2, 0.1, 0.0), // alpha 0: colour written as 0
    ];
    let img = Image::from_texels(2, 1, texels).unwrap();
    let out = dir.path().join("b.png");
    let o = WriteOptions { channels: 4, depth: Some(SampleDepth::U16), encoding: ColorEncoding::Srgb };
    io::write_image(&out, &img, &o).unwrap();
    assert_eq!(raw(&out).2, vec![c[0], c[1], c[2], 32768, 0, 0, 0, 0]);
    // Dropping alpha keeps the straight colour.
    let rgb = dir.path().join("c.png");
    io::write_image(&rgb, &img, &WriteOptions { channels: 3, ..o }).unwrap();
    assert_eq!(raw(&rgb).2, vec![c[0], c[1], c[2], 0, 0, 0]);
}

#[test]
fn gray_output_is_rec709_luminance() {
    let dir = tempfile::tempdir().unwrap();
    let img = Image::from_texels(
        3,
        1,
        vec![Vec4::new(1.0, 0.0, 0.0, 1.0), Vec4::Y.with_w(1.0), Vec4::Z.with_w(1.0)],
    )
    .unwrap();
    let path = dir.path().join("g.png");
    let o = WriteOptions { channels: 1, depth: Some(SampleDepth::U16), encoding: ColorEncoding::Srgb };
    io::write_image(&path, &img, &o).unwrap();
    assert_eq!(raw(&path).2, vec![encode_u16(0.2126), encode_u16(0.7152), encode_u16(0.0722)]);
}

#[test]
fn contents_win_over_a_wrong_extension() {
    let dir = tempfile::tempdir().unwrap();
    let jpg = dir.path().join("x.jpg");
    io::write_image(&jpg, &smooth(false), &WriteOptions::default()).unwrap();
    let png = dir.path().join("really_a_jpeg.png");
    fs::copy(&jpg, &png).unwrap();
    let (_, info) = io::read_image(&png, ColorEncoding::Srgb).unwrap();
    assert_eq!(info.format, Format::Jpeg);
}

// ---------------------------------------------------------------------------------------
// Failures

#[test]
fn corrupt_and_truncated_files_are_read_errors_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let img = smooth(true);
    for ext in ["png", "jpg", "tif", "exr", "hdr"] {
        // Garbage with the extension.
        let garbage = dir.path().join(format!("garbage.{ext}"));
        fs::write(&garbage, b"this is not an image file at all, just bytes\x00\x01\x02").unwrap();
        assert_read_error(io::read_image(&garbage, ColorEncoding::Srgb), &garbage);

        // A valid file cut short: the signature and header survive, the pixels do not.
        let whole = dir.path().join(format!("whole.{ext}"));
        io::write_image(&whole, &img, &WriteOptions::default()).unwrap();
        let bytes = fs::read(&whole).unwrap();
        for keep in [bytes.len() / 2, 40, 9] {
            let cut = dir.path().join(format!("cut{keep}.{ext}"));
            fs::write(&cut, &bytes[..keep.min(bytes.len() - 1)]).unwrap();
            assert_read_error(io::read_image(&cut, ColorEncoding::Srgb), &cut);
        }
    }
    let empty = dir.path().join("empty.png");
    fs::write(&empty, b"").unwrap();
    assert_read_error(io::read_image(&empty, ColorEncoding::Srgb), &empty);
    let missing = dir.path().join("missing.png");
    assert_read_error(io::read_image(&missing, ColorEncoding::Srgb), &missing);
}

/// A PNG that declares `width × height` and holds no pixels (an empty IDAT), so only a
/// decoder that allocates from the header first would fail late.
fn png_header(width: u32, height: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in bytes {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
            }
        }
        !crc
    }
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8], data: &[u8]| {
        let body = [kind, data].concat();
        png.extend((data.len() as u32).to_be_bytes());
        png.extend(&body);
        png.extend(crc32(&body).to_be_bytes());
    };
    let mut ihdr = [width.to_be_bytes(), height.to_be_bytes()].concat();
    ihdr.extend([8, 6, 0, 0, 0]); // 8-bit RGBA
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &[]);
    chunk(b"IEND", &[]);
    png
}

#[test]
fn huge_declared_sizes_are_refused_before_allocation() {
    let dir = tempfile::tempdir().unwrap();
    for (w, h) in [(70_000, 1), (1, 1_000_000), (60_000, 60_000), (0, 5)] {
        let path = dir.path().join(format!("huge_{w}x{h}.png"));
        fs::write(&path, png_header(w, h)).unwrap();
        assert_read_error(io::read_image(&path, ColorEncoding::Srgb), &path);
    }
    // Within texmap's per-side limit but over its texel limit: texmap's own message.
    let path = dir.path().join("many.png");
    fs::write(&path, png_header(20_000, 20_000)).unwrap();
    let err = io::read_image(&path, ColorEncoding::Srgb).unwrap_err().to_string();
    assert!(err.contains("many.png") && (err.contains("limit") || err.contains("Limit")), "{err}");

    // EXR: patch a small file's data window to 100 000 pixels wide.
    let exr = dir.path().join("small.exr");
    io::write_image(&exr, &smooth(false), &WriteOptions::default()).unwrap();
    let mut bytes = fs::read(&exr).unwrap();
    let at = bytes.windows(10).position(|w| w == b"dataWindow").unwrap() + b"dataWindow\0box2i\0".len() + 4;
    bytes[at + 8..at + 12].copy_from_slice(&99_999i32.to_le_bytes()); // xMax
    let huge = dir.path().join("huge.exr");
    fs::write(&huge, &bytes).unwrap();
    let err = io::read_image(&huge, ColorEncoding::Srgb).unwrap_err().to_string();
    assert!(err.contains("huge.exr") && err.contains("100000×16 exceeds the limit of 65535"), "{err}");
}

#[test]
fn unknown_extensions_are_unsupported() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.bmp");
    fs::write(&path, png_header(1, 1)).unwrap();
    let err = io::read_image(&path, ColorEncoding::Srgb).unwrap_err();
    assert!(matches!(err, Error::UnsupportedFormat { .. }), "{err:?}");
    assert!(err.to_string().contains("x.bmp") && err.to_string().contains("png"), "{err}");

    let out = dir.path().join("y.webp");
    let err = io::write_image(&out, &smooth(false), &WriteOptions::default()).unwrap_err();
    assert!(matches!(err, Error::UnsupportedFormat { .. }), "{err:?}");
    assert!(!out.exists());
}

#[test]
fn writing_into_a_missing_directory_fails_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/dir/x.png");
    let err = io::write_image(&path, &smooth(false), &WriteOptions::default()).unwrap_err();
    assert!(matches!(err, Error::Write { .. }) && err.to_string().contains("x.png"), "{err}");
    assert!(dir_entries(dir.path()).is_empty());
}

#[test]
fn a_failed_write_leaves_the_old_file_and_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("keep.png");
    fs::write(&path, b"old contents").unwrap();

    // Refused options: nothing is created or changed.
    let bad_depth = WriteOptions { depth: Some(SampleDepth::F32), ..WriteOptions::default() };
    let err = io::write_image(&path, &smooth(true), &bad_depth).unwrap_err();
    assert!(err.to_string().starts_with("depth:"), "{err}");
    let bad_channels = WriteOptions { channels: 5, ..WriteOptions::default() };
    assert!(io::write_image(&path, &smooth(true), &bad_channels)
        .unwrap_err()
        .to_string()
        .starts_with("channels:"));
    assert_eq!(fs::read(&path).unwrap(), b"old contents");
    assert_eq!(dir_entries(dir.path()), ["keep.png"]);

    // A failure after the temporary file exists: the destination is a directory, so the final
    // rename fails; the temporary file must be gone and the directory untouched.
    let blocked = dir.path().join("blocked.png");
    fs::create_dir(&blocked).unwrap();
    fs::write(blocked.join("inside"), b"x").unwrap();
    let err = io::write_image(&blocked, &smooth(true), &WriteOptions::default()).unwrap_err();
    assert!(matches!(err, Error::Write { .. }) && err.to_string().contains("blocked.png"), "{err}");
    assert_eq!(dir_entries(dir.path()), ["blocked.png", "keep.png"]);
    assert_eq!(dir_entries(&blocked), ["inside"]);

    // A successful write replaces the old file whole.
    io::write_image(&path, &smooth(true), &WriteOptions::default()).unwrap();
    assert_eq!(io::read_image(&path, ColorEncoding::Srgb).unwrap().1.channels, 4);
    assert_eq!(dir_entries(dir.path()), ["blocked.png", "keep.png"]);
}

#[test]
fn every_format_writes_every_channel_count_it_accepts() {
    let dir = tempfile::tempdir().unwrap();
    let img = smooth(true);
    for format in Format::ALL {
        for &depth in format.depths() {
            for channels in 1..=4u8 {
                let path: PathBuf =
                    dir.path().join(format!("x_{depth}_{channels}.{}", format.extensions()[0]));
                let o = WriteOptions { channels, depth: Some(depth), encoding: ColorEncoding::Srgb };
                io::write_image(&path, &img, &o)
                    .unwrap_or_else(|e| panic!("{format} {depth} {channels}: {e}"));
                let (back, info) = io::read_image(&path, ColorEncoding::Srgb).unwrap();
                assert_eq!(
                    info.channels,
                    format.stored_channels(channels, depth),
                    "{format} {depth} {channels}"
                );
                assert_eq!(info.format, format);
                assert_eq!((back.width(), back.height()), (W, H));
            }
        }
    }
}
