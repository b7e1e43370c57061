//! sRGB transfer functions and 8/16-bit sample coding.
//!
//! The curve is the piecewise one of IEC 61966-2-1 (a linear toe below the knee, a 2.4 power
//! above it), evaluated in f64 so that every 8- and 16-bit code survives decode → encode
//! exactly. Alpha is never curved: it is coverage, coded linearly.

use std::fmt;
use std::str::FromStr;
use std::sync::OnceLock;

use crate::error::Error;

// Constants of IEC 61966-2-1. They are rounded in the standard, so the two pieces do not quite
// meet at the knee: the decoding pieces differ there by 2.3e-9, the encoding ones by 2.9e-8,
// both far below a 16-bit step (1.5e-5).
const KNEE_ENCODED: f64 = 0.04045;
const KNEE_LINEAR: f64 = 0.003_130_8;
const TOE_SLOPE: f64 = 12.92;
const OFFSET: f64 = 0.055;
const GAMMA: f64 = 2.4;

/// How 8- and 16-bit samples are coded: through the sRGB curve, or linearly.
///
/// Float samples (EXR, HDR, float TIFF) are always linear, whatever this says.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ColorEncoding {
    /// The sRGB transfer curve (what almost every 8-bit image uses).
    #[default]
    Srgb,
    /// No curve: code `c` stands for `c / max` (normal maps, masks, other data).
    Linear,
}

impl ColorEncoding {
    /// Both encodings, in the order they are documented.
    pub const ALL: [ColorEncoding; 2] = [ColorEncoding::Srgb, ColorEncoding::Linear];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            ColorEncoding::Srgb => "srgb",
            ColorEncoding::Linear => "linear",
        }
    }

    /// The linear value of 8-bit colour code `c`.
    #[inline]
    pub fn decode_u8(self, c: u8) -> f32 {
        match self {
            ColorEncoding::Srgb => decode_u8(c),
            ColorEncoding::Linear => decode_u8_linear(c),
        }
    }

    /// The linear value of 16-bit colour code `c`.
    #[inline]
    pub fn decode_u16(self, c: u16) -> f32 {
        match self {
            ColorEncoding::Srgb => decode_u16(c),
            ColorEncoding::Linear => decode_u16_linear(c),
        }
    }

    /// The 8-bit colour code nearest linear value `l` (clamped to `[0, 1]`, NaN → 0).
    #[inline]
    pub fn encode_u8(self, l: f32) -> u8 {
        match self {
            ColorEncoding::Srgb => encode_u8(l),
            ColorEncoding::Linear => encode_u8_linear(l),
        }
    }

    /// The 16-bit colour code nearest linear value `l` (clamped to `[0, 1]`, NaN → 0).
    #[inline]
    pub fn encode_u16(self, l: f32) -> u16 {
        match self {
            ColorEncoding::Srgb => encode_u16(l),
            ColorEncoding::Linear => encode_u16_linear(l),
        }
    }
}

impl fmt::Display for ColorEncoding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ColorEncoding {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        ColorEncoding::ALL
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| Error::invalid("encoding", format!("unknown encoding {s:?}; valid: srgb, linear")))
    }
}

/// sRGB-encoded value → linear light, exactly (computed in f64).
///
/// Not clamped: values below the knee (negatives included) follow the linear toe, values
/// above 1 the power segment; NaN stays NaN.
pub fn srgb_to_linear(c: f32) -> f32 {
    srgb_to_linear_f64(f64::from(c)) as f32
}

/// Linear light → sRGB-encoded value, exactly (computed in f64).
///
/// Not clamped, as [`srgb_to_linear`]; its inverse up to f32 rounding.
pub fn linear_to_srgb(l: f32) -> f32 {
    linear_to_srgb_f64(f64::from(l)) as f32
}

fn srgb_to_linear_f64(c: f64) -> f64 {
    if c <= KNEE_ENCODED {
        c / TOE_SLOPE
    } else {
        ((c + OFFSET) / (1.0 + OFFSET)).powf(GAMMA)
    }
}

fn linear_to_srgb_f64(l: f64) -> f64 {
    if l <= KNEE_LINEAR {
        l * TOE_SLOPE
    } else {
        (1.0 + OFFSET) * l.powf(1.0 / GAMMA) - OFFSET
    }
}

/// The linear value of sRGB 8-bit code `c` (a table lookup).
#[inline]
pub fn decode_u8(c: u8) -> f32 {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    let table = TABLE.get_or_init(|| std::array::from_fn(|c| srgb_to_linear_f64(c as f64 / 255.0) as f32));
    table[usize::from(c)]
}

/// The linear value of sRGB 16-bit code `c` (a 256 KiB table, built on first use).
#[inline]
pub fn decode_u16(c: u16) -> f32 {
    static TABLE: OnceLock<Box<[f32]>> = OnceLock::new();
    let table = TABLE
        .get_or_init(|| (0..=u16::MAX).map(|c| srgb_to_linear_f64(f64::from(c) / 65535.0) as f32).collect());
    table[usize::from(c)]
}

/// The sRGB 8-bit code nearest linear value `l`: clamped to `[0, 1]`, NaN → 0, rounded to
/// nearest in the encoded domain.
#[inline]
pub fn encode_u8(l: f32) -> u8 {
    quantize(linear_to_srgb_f64(unit(l)), 255.0) as u8
}

/// The sRGB 16-bit code nearest linear value `l`, as [`encode_u8`].
#[inline]
pub fn encode_u16(l: f32) -> u16 {
    quantize(linear_to_srgb_f64(unit(l)), 65535.0) as u16
}

/// The value of linearly coded 8-bit sample `c`: `c / 255`.
#[inline]
pub fn decode_u8_linear(c: u8) -> f32 {
    f32::from(c) / 255.0
}

/// The value of linearly coded 16-bit sample `c`: `c / 65535`.
#[inline]
pub fn decode_u16_linear(c: u16) -> f32 {
    f32::from(c) / 65535.0
}

/// The linearly coded 8-bit sample nearest `v`: clamped to `[0, 1]`, NaN → 0.
#[inline]
pub fn encode_u8_linear(v: f32) -> u8 {
    quantize(unit(v), 255.0) as u8
}

/// The linearly coded 16-bit sample nearest `v`: clamped to `[0, 1]`, NaN → 0.
#[inline]
pub fn encode_u16_linear(v: f32) -> u16 {
    quantize(unit(v), 65535.0) as u16
}

/// `v` clamped to `[0, 1]`, NaN → 0, widened to f64.
#[inline]
fn unit(v: f32) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        f64::from(v.clamp(0.0, 1.0))
    }
}

/// `x ∈ [0, 1]` scaled to `[0, max]` and rounded to nearest (ties away from zero).
#[inline]
fn quantize(x: f64, max: f64) -> f64 {
    (x * max).round().clamp(0.0, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_u8_code_round_trips() {
        for c in 0..=u8::MAX {
            assert_eq!(encode_u8(decode_u8(c)), c, "srgb {c}");
            assert_eq!(encode_u8_linear(decode_u8_linear(c)), c, "linear {c}");
            for e in ColorEncoding::ALL {
                assert_eq!(e.encode_u8(e.decode_u8(c)), c, "{e} {c}");
            }
        }
    }

    #[test]
    fn every_u16_code_round_trips() {
        for c in 0..=u16::MAX {
            assert_eq!(encode_u16(decode_u16(c)), c, "srgb {c}");
            assert_eq!(encode_u16_linear(decode_u16_linear(c)), c, "linear {c}");
        }
    }

    #[test]
    fn tables_match_the_curve() {
        for c in 0..=u8::MAX {
            // The table divides in f64, the f32 API in f32: they agree to about one f32 ulp.
            assert!((decode_u8(c) - srgb_to_linear(f32::from(c) / 255.0)).abs() <= 2e-7, "{c}");
            // The 16-bit code 257·c is the same value as the 8-bit code c.
            assert_eq!(decode_u16(u16::from(c) * 257), decode_u8(c), "{c}");
        }
        assert_eq!(decode_u8(0), 0.0);
        assert_eq!(decode_u8(255), 1.0);
        assert_eq!(decode_u16(65535), 1.0);
    }

    #[test]
    fn curve_is_continuous_at_the_knee() {
        // The standard's rounded constants leave gaps of 2.3e-9 (decoding) and 2.9e-8
        // (encoding) at the knee; allow 1e-8 and 1e-7, both far below a 16-bit step.
        let below = KNEE_ENCODED / TOE_SLOPE;
        let above = ((KNEE_ENCODED + OFFSET) / (1.0 + OFFSET)).powf(GAMMA);
        assert!((below - above).abs() < 1e-8, "decode: {below} vs {above}");
        let below = KNEE_LINEAR * TOE_SLOPE;
        let above = (1.0 + OFFSET) * KNEE_LINEAR.powf(1.0 / GAMMA) - OFFSET;
        assert!((below - above).abs() < 1e-7, "encode: {below} vs {above}");
        // And the two directions agree at the knee itself.
        assert!((srgb_to_linear_f64(KNEE_ENCODED) - KNEE_LINEAR).abs() < 1e-8);
    }

    #[test]
    fn curve_is_monotone_and_inverted() {
        let mut prev_lin = f32::NEG_INFINITY;
        let mut prev_enc = f32::NEG_INFINITY;
        for k in 0..=100_000 {
            let x = k as f32 / 100_000.0;
            let (lin, enc) = (srgb_to_linear(x), linear_to_srgb(x));
            assert!(lin >= prev_lin && enc >= prev_enc, "not monotone at {x}");
            (prev_lin, prev_enc) = (lin, enc);
            // f32 inputs and outputs: the inverse holds to a few f32 ulps.
            assert!((linear_to_srgb(lin) - x).abs() <= 4e-7, "inverse at {x}");
        }
        assert!((1..=255).all(|c| decode_u8(c) > decode_u8(c - 1)));
        assert!((1..=65535).all(|c| decode_u16(c) > decode_u16(c - 1)));
    }

    #[test]
    fn encoders_clamp_and_reject_nan() {
        assert_eq!(encode_u8(f32::NAN), 0);
        assert_eq!(encode_u8(-1.0), 0);
        assert_eq!(encode_u8(7.0), 255);
        assert_eq!(encode_u8(f32::INFINITY), 255);
        assert_eq!(encode_u16(f32::NAN), 0);
        assert_eq!(encode_u16(2.0), 65535);
        assert_eq!(encode_u8_linear(0.5), 128);
        assert_eq!(encode_u16_linear(f32::NEG_INFINITY), 0);
    }

    #[test]
    fn encoding_names_round_trip() {
        for e in ColorEncoding::ALL {
            assert_eq!(e.to_string().parse::<ColorEncoding>().unwrap(), e);
        }
        let err = "gamma".parse::<ColorEncoding>().unwrap_err().to_string();
        assert!(err.starts_with("encoding:"), "{err}");
    }
}
