//! Interleaved `H × W × C` sample arrays (NumPy's and OpenCV's layout) to and from texmap's
//! linear premultiplied [`Image`].
//!
//! Channels: 1 gray, 2 gray + alpha, 3 RGB, 4 RGBA, alpha straight (unassociated) in the
//! array as in OpenCV and PNG. Decoding goes through [`crate::io`]'s texel conversion (gray
//! spread to R = G = B, colour times alpha); encoding divides alpha out again (colour 0 where
//! alpha is 0) and writes gray from the red channel (filtering keeps R = G = B exactly).

use std::fmt;
use std::str::FromStr;

use rayon::prelude::*;

use crate::color::{
    decode_u16_linear, decode_u8_linear, encode_u16_linear, encode_u8_linear, linear_to_srgb, srgb_to_linear,
    ColorEncoding,
};
use crate::error::{Error, Result};
use crate::io::{premultiplied_texels_into, straight};
use crate::texture::{check_size, Image, Rgba};

/// Pixels per parallel decoding or encoding task.
const CHUNK: usize = 16 * 1024;

/// The element type of an array.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SampleType {
    /// `uint8`: codes `0..=255`.
    U8,
    /// `uint16`: codes `0..=65535`.
    U16,
    /// `float32`.
    F32,
    /// `float64` (filtered in f32, written back as f64).
    F64,
}

impl SampleType {
    /// Whether samples are integer codes (sRGB by default).
    pub fn is_integer(self) -> bool {
        matches!(self, SampleType::U8 | SampleType::U16)
    }

    /// NumPy's name of the type.
    pub fn name(self) -> &'static str {
        match self {
            SampleType::U8 => "uint8",
            SampleType::U16 => "uint16",
            SampleType::F32 => "float32",
            SampleType::F64 => "float64",
        }
    }
}

/// Row-major interleaved samples of one of the supported types.
#[derive(Clone, Copy, Debug)]
pub enum Samples<'a> {
    /// `uint8`.
    U8(&'a [u8]),
    /// `uint16`.
    U16(&'a [u16]),
    /// `float32`.
    F32(&'a [f32]),
    /// `float64`.
    F64(&'a [f64]),
}

/// [`Samples`] to write into.
#[derive(Debug)]
pub enum SamplesMut<'a> {
    /// `uint8`.
    U8(&'a mut [u8]),
    /// `uint16`.
    U16(&'a mut [u16]),
    /// `float32`.
    F32(&'a mut [f32]),
    /// `float64`.
    F64(&'a mut [f64]),
}

impl Samples<'_> {
    /// The element type.
    pub fn sample_type(&self) -> SampleType {
        match self {
            Samples::U8(_) => SampleType::U8,
            Samples::U16(_) => SampleType::U16,
            Samples::F32(_) => SampleType::F32,
            Samples::F64(_) => SampleType::F64,
        }
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        match self {
            Samples::U8(s) => s.len(),
            Samples::U16(s) => s.len(),
            Samples::F32(s) => s.len(),
            Samples::F64(s) => s.len(),
        }
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl SamplesMut<'_> {
    /// The element type.
    pub fn sample_type(&self) -> SampleType {
        match self {
            SamplesMut::U8(_) => SampleType::U8,
            SamplesMut::U16(_) => SampleType::U16,
            SamplesMut::F32(_) => SampleType::F32,
            SamplesMut::F64(_) => SampleType::F64,
        }
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        match self {
            SamplesMut::U8(s) => s.len(),
            SamplesMut::U16(s) => s.len(),
            SamplesMut::F32(s) => s.len(),
            SamplesMut::F64(s) => s.len(),
        }
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// How array samples are coded: `auto` (8/16-bit sRGB, floats linear), or forced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Colorspace {
    /// Integer types through the sRGB curve, floats linear.
    #[default]
    Auto,
    /// No curve for any type (data, normal maps, images already linear).
    Linear,
    /// The sRGB curve for every type (floats decoded without clamping).
    Srgb,
}

impl Colorspace {
    /// All values, in the order they are documented.
    pub const ALL: [Colorspace; 3] = [Colorspace::Auto, Colorspace::Linear, Colorspace::Srgb];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Colorspace::Auto => "auto",
            Colorspace::Linear => "linear",
            Colorspace::Srgb => "srgb",
        }
    }

    /// Whether colour samples of type `ty` go through the sRGB curve.
    pub fn is_srgb(self, ty: SampleType) -> bool {
        match self {
            Colorspace::Auto => ty.is_integer(),
            Colorspace::Linear => false,
            Colorspace::Srgb => true,
        }
    }
}

impl fmt::Display for Colorspace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Colorspace {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        Colorspace::ALL.into_iter().find(|c| c.name() == s).ok_or_else(|| {
            Error::invalid("colorspace", format!("unknown colorspace {s:?}; valid: auto, linear, srgb"))
        })
    }
}

/// An array's size: `height × width` pixels of `channels` samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape {
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Samples per pixel, 1 to 4.
    pub channels: u8,
}

impl Shape {
    /// A checked shape; `name` is the argument the errors name.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `name` for an empty or too large size, or a channel
    /// count outside 1..=4.
    pub fn new(name: &str, height: usize, width: usize, channels: usize) -> Result<Self> {
        if !(1..=4).contains(&channels) {
            return Err(Error::invalid(
                name,
                format!(
                    "has {channels} channels; texmap takes 1 (gray), 2 (gray+alpha), 3 (RGB) or 4 (RGBA)"
                ),
            ));
        }
        let side = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        let (w, h) = (side(width), side(height));
        check_size(name, w, h)?;
        Ok(Self { height: h, width: w, channels: channels as u8 })
    }

    /// `height × width × channels`.
    pub fn len(&self) -> usize {
        self.pixels() * usize::from(self.channels)
    }

    /// `height × width`.
    pub fn pixels(&self) -> usize {
        self.height as usize * self.width as usize
    }

    /// False: a checked shape holds at least one sample.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// Samples with their shape, checked to agree.
#[derive(Clone, Copy, Debug)]
pub struct Array<'a> {
    samples: Samples<'a>,
    shape: Shape,
}

impl<'a> Array<'a> {
    /// `samples` read as `shape`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `name` when the sample count is not the shape's.
    pub fn new(name: &str, samples: Samples<'a>, shape: Shape) -> Result<Self> {
        if samples.len() != shape.len() {
            return Err(Error::invalid(
                name,
                format!("holds {} samples, its shape {shape:?} needs {}", samples.len(), shape.len()),
            ));
        }
        Ok(Self { samples, shape })
    }

    /// The shape.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The element type.
    pub fn sample_type(&self) -> SampleType {
        self.samples.sample_type()
    }

    /// The array as linear premultiplied RGBA, decoded per `colorspace`.
    ///
    /// # Errors
    /// None in practice (the shape was checked); [`Image::from_texels`]'s, naming `size`.
    pub fn decode(&self, colorspace: Colorspace) -> Result<Image> {
        let texels = decode_samples(self.samples, self.shape.channels, colorspace);
        Image::from_texels(self.shape.width, self.shape.height, texels)
    }
}

/// Texels of interleaved `samples`, `channels` per texel.
fn decode_samples(samples: Samples<'_>, channels: u8, colorspace: Colorspace) -> Vec<Rgba> {
    let srgb = colorspace.is_srgb(samples.sample_type());
    let encoding = if srgb { ColorEncoding::Srgb } else { ColorEncoding::Linear };
    let c = usize::from(channels);
    let float = |v: f32| if srgb { srgb_to_linear(v) } else { v };
    match samples {
        Samples::U8(s) => read(s, c, |v| encoding.decode_u8(v), decode_u8_linear),
        Samples::U16(s) => read(s, c, |v| encoding.decode_u16(v), decode_u16_linear),
        Samples::F32(s) => read(s, c, float, |a| a),
        Samples::F64(s) => read(s, c, |v| float(v as f32), |a| a as f32),
    }
}

/// [`decode_samples`] for one sample type, in parallel over chunks of pixels.
fn read<T: Copy + Sync>(
    samples: &[T],
    c: usize,
    color: impl Fn(T) -> f32 + Sync,
    alpha: impl Fn(T) -> f32 + Sync,
) -> Vec<Rgba> {
    let mut texels = vec![Rgba::ZERO; samples.len() / c];
    texels.par_chunks_mut(CHUNK).zip(samples.par_chunks(CHUNK * c)).for_each(|(out, s)| {
        premultiplied_texels_into(out, s, c, &color, &alpha);
    });
    texels
}

/// The premultiplied linear colour of one pixel whose first `channels` samples are
/// `values` in the array's units (OpenCV's `borderValue`: a 4-tuple, unused entries ignored),
/// converted to `ty` first as OpenCV's `saturate_cast` would (integers rounded and clamped).
pub fn pixel_rgba(values: [f64; 4], ty: SampleType, channels: u8, colorspace: Colorspace) -> Rgba {
    let c = usize::from(channels.clamp(1, 4));
    let int = |v: f64, max: f64| if v.is_nan() { 0.0 } else { v.round().clamp(0.0, max) };
    let texels = match ty {
        SampleType::U8 => {
            let s = values.map(|v| int(v, 255.0) as u8);
            decode_samples(Samples::U8(&s[..c]), c as u8, colorspace)
        }
        SampleType::U16 => {
            let s = values.map(|v| int(v, 65535.0) as u16);
            decode_samples(Samples::U16(&s[..c]), c as u8, colorspace)
        }
        SampleType::F32 | SampleType::F64 => {
            let s = values.map(|v| v as f32);
            decode_samples(Samples::F32(&s[..c]), c as u8, colorspace)
        }
    };
    texels[0]
}

/// Write `texels` into `out` as `channels` samples per pixel of `out`'s type, coded per
/// `colorspace`; where `covered` is given, only the pixels it marks `true` are written (the
/// rest keep what `out` held).
///
/// Integers are rounded to nearest and clamped; floats are written unclamped.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `dst` when `out` does not hold `texels.len() × channels`
/// samples, or `covered` has another length than `texels`.
pub fn encode(
    texels: &[Rgba],
    channels: u8,
    colorspace: Colorspace,
    covered: Option<&[bool]>,
    out: SamplesMut<'_>,
) -> Result<()> {
    let c = usize::from(channels);
    if !(1..=4).contains(&c) || out.len() != texels.len() * c {
        return Err(Error::invalid(
            "dst",
            format!("holds {} samples, expected {} pixels × {c} channels", out.len(), texels.len()),
        ));
    }
    if covered.is_some_and(|m| m.len() != texels.len()) {
        return Err(Error::invalid("dst", "coverage mask does not match the image"));
    }
    let srgb = colorspace.is_srgb(out.sample_type());
    let encoding = if srgb { ColorEncoding::Srgb } else { ColorEncoding::Linear };
    let float = |v: f32| if srgb { linear_to_srgb(v) } else { v };
    match out {
        SamplesMut::U8(s) => write(texels, c, covered, s, |v| encoding.encode_u8(v), encode_u8_linear),
        SamplesMut::U16(s) => write(texels, c, covered, s, |v| encoding.encode_u16(v), encode_u16_linear),
        SamplesMut::F32(s) => write(texels, c, covered, s, float, |a| a),
        SamplesMut::F64(s) => write(texels, c, covered, s, |v| f64::from(float(v)), f64::from),
    }
    Ok(())
}

/// [`encode`] for one sample type, in parallel over chunks of pixels.
fn write<T: Send>(
    texels: &[Rgba],
    c: usize,
    covered: Option<&[bool]>,
    out: &mut [T],
    color: impl Fn(f32) -> T + Sync,
    alpha: impl Fn(f32) -> T + Sync,
) {
    out.par_chunks_mut(CHUNK * c).enumerate().for_each(|(chunk, out)| {
        let first = chunk * CHUNK;
        for (k, px) in out.chunks_exact_mut(c).enumerate() {
            let n = first + k;
            if covered.is_some_and(|m| !m[n]) {
                continue;
            }
            let t = texels[n];
            let rgb = straight(t);
            match px {
                [y] => *y = color(rgb.x),
                [y, a] => (*y, *a) = (color(rgb.x), alpha(t.w)),
                [r, g, b] => (*r, *g, *b) = (color(rgb.x), color(rgb.y), color(rgb.z)),
                [r, g, b, a] => (*r, *g, *b, *a) = (color(rgb.x), color(rgb.y), color(rgb.z), alpha(t.w)),
                _ => {}
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_type_and_channel_count_round_trips() {
        let u8s: Vec<u8> = (0..=255).collect();
        for c in 1..=4u8 {
            let n = 256 / usize::from(c) * usize::from(c);
            for colorspace in Colorspace::ALL {
                let shape = Shape::new("src", 1, n / usize::from(c), c.into()).unwrap();
                let a = Array::new("src", Samples::U8(&u8s[..n]), shape).unwrap();
                let image = a.decode(colorspace).unwrap();
                let mut out = vec![0u8; n];
                encode(image.texels(), c, colorspace, None, SamplesMut::U8(&mut out)).unwrap();
                // Alpha 0 loses the colour (straight colour 0 there): compare where alpha > 0.
                for (px_in, px_out) in u8s[..n].chunks(c.into()).zip(out.chunks(c.into())) {
                    if c % 2 == 1 || px_in[usize::from(c) - 1] > 0 {
                        assert_eq!(px_in, px_out, "{c} channels, {colorspace}");
                    }
                }
            }
        }
        let f: Vec<f64> = vec![0.25, -1.5, 3.0, 0.5, 0.0, 0.125, 1.0, 1.0];
        let a = Array::new("src", Samples::F64(&f), Shape::new("src", 2, 1, 4).unwrap()).unwrap();
        let mut out = vec![0f64; 8];
        encode(
            a.decode(Colorspace::Auto).unwrap().texels(),
            4,
            Colorspace::Auto,
            None,
            SamplesMut::F64(&mut out),
        )
        .unwrap();
        // Floats are linear and unclamped; f32 arithmetic: exact for these dyadic values.
        assert_eq!(out, f);
    }

    #[test]
    fn srgb_is_the_default_for_integers_only() {
        assert!(Colorspace::Auto.is_srgb(SampleType::U16) && !Colorspace::Auto.is_srgb(SampleType::F32));
        assert!(Colorspace::Srgb.is_srgb(SampleType::F64) && !Colorspace::Linear.is_srgb(SampleType::U8));
        let mid = pixel_rgba([128.0, 0.0, 0.0, 0.0], SampleType::U8, 1, Colorspace::Auto);
        // sRGB 128/255 is 0.2158605 linear (IEC 61966-2-1), f32 table.
        assert!((mid.x - 0.215_860_5).abs() < 1e-6 && mid.w == 1.0, "{mid}");
        let e = "gamma".parse::<Colorspace>().unwrap_err().to_string();
        assert!(e.starts_with("colorspace:") && e.contains("srgb"), "{e}");
    }

    #[test]
    fn border_values_follow_opencv_scalars() {
        // cv2: a scalar is (v, 0, 0, 0); 3 channels are opaque; values saturate.
        let b = pixel_rgba([300.0, 0.0, 0.0, 0.0], SampleType::U8, 3, Colorspace::Linear);
        assert_eq!(b, Rgba::new(1.0, 0.0, 0.0, 1.0));
        let b = pixel_rgba([255.0, 0.0, 0.0, 0.0], SampleType::U8, 4, Colorspace::Linear);
        assert_eq!(b, Rgba::ZERO, "alpha 0 premultiplies the colour away");
        let b = pixel_rgba([0.5, 0.25, 0.0, 0.0], SampleType::F32, 2, Colorspace::Auto);
        assert_eq!(b, Rgba::new(0.125, 0.125, 0.125, 0.25));
    }

    #[test]
    fn covered_pixels_only_are_written_and_sizes_are_checked() {
        let texels = [Rgba::ONE, Rgba::ONE];
        let mut out = [7u16, 7];
        encode(&texels, 1, Colorspace::Linear, Some(&[false, true]), SamplesMut::U16(&mut out)).unwrap();
        assert_eq!(out, [7, 65535]);
        let e = encode(&texels, 2, Colorspace::Linear, None, SamplesMut::U16(&mut out)).unwrap_err();
        assert!(e.to_string().starts_with("dst:"), "{e}");
        assert!(Shape::new("src", 2, 2, 5).unwrap_err().to_string().starts_with("src:"));
        assert!(Shape::new("src", 0, 2, 1).is_err());
        let e = Array::new("src", Samples::U8(&[0; 3]), Shape::new("src", 2, 1, 1).unwrap()).unwrap_err();
        assert!(e.to_string().starts_with("src:"), "{e}");
    }
}
