//! OpenCV's conventions on texmap's core: what the Python module's `warp_perspective`,
//! `warp_affine`, `remap` and `Texture` compute, so that the binding only converts.
//!
//! - Flags and border modes carry OpenCV's names and values ([`INTER_LINEAR`],
//!   [`BORDER_REFLECT_101`], ...); [`filter_for`] turns interpolation flags into texmap's
//!   anti-aliased filters (the table is on [`interpolation_filter`]).
//! - Matrices are OpenCV's: they map source to destination unless [`WARP_INVERSE_MAP`] is set,
//!   with pixel centres at integers; [`perspective_texture_from_screen`] and
//!   [`affine_texture_from_screen`] convert them to texmap's screen → texture maps with centres
//!   at `+0.5` (`T(+½) · M⁻¹ · T(−½)`).
//! - Arrays are interleaved `H × W × C` samples ([`Array`]): 8/16-bit sRGB or float linear by
//!   default ([`Colorspace`]), alpha straight in the array and premultiplied inside.
//! - [`warp_perspective`], [`warp_affine`] and [`remap`] run the whole pipeline: decode, border
//!   handling (OpenCV's `BORDER_REFLECT_101` by unfolding the image, `BORDER_TRANSPARENT` by a
//!   coverage test), filter, scan, encode.

mod array;
mod sample;
mod warp;

pub use self::array::{encode, pixel_rgba, Array, Colorspace, SampleType, Samples, SamplesMut, Shape};
pub use self::sample::sample_batch;
pub use self::warp::{
    affine_texture_from_screen, coverage, get_affine_transform, get_perspective_transform,
    perspective_texture_from_screen, remap, source_texture, warp_affine, warp_perspective, Source,
    WarpOptions,
};

use crate::error::{Error, Result};
use crate::filter::{FilterKind, FilterOptions};
use crate::kernel::Kernel;
use crate::texture::{Wrap, WrapMode};

/// Nearest neighbour (`cv2.INTER_NEAREST`).
pub const INTER_NEAREST: i32 = 0;
/// Bilinear (`cv2.INTER_LINEAR`), OpenCV's default.
pub const INTER_LINEAR: i32 = 1;
/// Bicubic (`cv2.INTER_CUBIC`).
pub const INTER_CUBIC: i32 = 2;
/// Pixel-area relation (`cv2.INTER_AREA`; OpenCV's warps treat it as bilinear).
pub const INTER_AREA: i32 = 3;
/// Lanczos over 8×8 neighbours (`cv2.INTER_LANCZOS4`).
pub const INTER_LANCZOS4: i32 = 4;
/// Bit-exact bilinear (`cv2.INTER_LINEAR_EXACT`): treated as [`INTER_LINEAR`].
pub const INTER_LINEAR_EXACT: i32 = 5;
/// Bit-exact nearest (`cv2.INTER_NEAREST_EXACT`): treated as [`INTER_NEAREST`].
pub const INTER_NEAREST_EXACT: i32 = 6;
/// The interpolation bits of a flags word (`cv2.INTER_MAX`).
pub const INTER_MAX: i32 = 7;
/// Fill destination pixels with no source (`cv2.WARP_FILL_OUTLIERS`): always done here.
pub const WARP_FILL_OUTLIERS: i32 = 8;
/// The matrix maps destination to source (`cv2.WARP_INVERSE_MAP`).
pub const WARP_INVERSE_MAP: i32 = 16;
/// A constant border value (`cv2.BORDER_CONSTANT`): `iiiiii|abcdefgh|iiiiiii`.
pub const BORDER_CONSTANT: i32 = 0;
/// The edge pixel repeated (`cv2.BORDER_REPLICATE`): `aaaaaa|abcdefgh|hhhhhhh`.
pub const BORDER_REPLICATE: i32 = 1;
/// Reflected, edge pixel repeated (`cv2.BORDER_REFLECT`): `fedcba|abcdefgh|hgfedcb`.
pub const BORDER_REFLECT: i32 = 2;
/// Periodic (`cv2.BORDER_WRAP`): `cdefgh|abcdefgh|abcdefg`.
pub const BORDER_WRAP: i32 = 3;
/// Reflected about the edge pixel (`cv2.BORDER_REFLECT_101`): `gfedcb|abcdefgh|gfedcba`.
pub const BORDER_REFLECT_101: i32 = 4;
/// Destination pixels whose source point lies outside the image are left as they are
/// (`cv2.BORDER_TRANSPARENT`).
pub const BORDER_TRANSPARENT: i32 = 5;

/// OpenCV's border modes: how a warp reads outside its source image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BorderMode {
    /// [`BORDER_CONSTANT`]: texmap's [`Wrap::Border`].
    Constant,
    /// [`BORDER_REPLICATE`]: [`Wrap::Clamp`].
    Replicate,
    /// [`BORDER_REFLECT`]: [`Wrap::Mirror`].
    Reflect,
    /// [`BORDER_WRAP`]: [`Wrap::Repeat`].
    Wrap,
    /// [`BORDER_REFLECT_101`]: the image unfolded to `(2W−2) × (2H−2)` and repeated, exact for
    /// every filter and prefiltered structure (a side of 1 degenerates to replicate).
    Reflect101,
    /// [`BORDER_TRANSPARENT`]: pixels whose source point (the footprint's centre) falls outside
    /// the image `[0, W) × [0, H)` (texel edges; OpenCV's `[−½, W−½)`) keep the destination's
    /// value; the others are filtered reading [`Wrap::Clamp`] past the edge.
    Transparent,
}

impl BorderMode {
    /// The mode with OpenCV's code `code`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming `border_mode` for any other code (listing the valid ones).
    pub fn from_cv(code: i32) -> Result<Self> {
        Ok(match code {
            BORDER_CONSTANT => BorderMode::Constant,
            BORDER_REPLICATE => BorderMode::Replicate,
            BORDER_REFLECT => BorderMode::Reflect,
            BORDER_WRAP => BorderMode::Wrap,
            BORDER_REFLECT_101 => BorderMode::Reflect101,
            BORDER_TRANSPARENT => BorderMode::Transparent,
            _ => {
                return Err(Error::invalid(
                    "border_mode",
                    format!(
                        "{code} is not a border mode; valid: BORDER_CONSTANT (0), BORDER_REPLICATE (1), \
                         BORDER_REFLECT (2), BORDER_WRAP (3), BORDER_REFLECT_101 (4), BORDER_TRANSPARENT (5)"
                    ),
                ))
            }
        })
    }

    /// The wrap mode the (possibly unfolded) source texture is read with.
    pub fn wrap(self) -> Wrap {
        match self {
            BorderMode::Constant => Wrap::Border,
            BorderMode::Replicate | BorderMode::Transparent => Wrap::Clamp,
            BorderMode::Reflect => Wrap::Mirror,
            BorderMode::Wrap | BorderMode::Reflect101 => Wrap::Repeat,
        }
    }

    /// [`BorderMode::wrap`] on both axes.
    pub fn wrap_mode(self) -> WrapMode {
        WrapMode::uniform(self.wrap())
    }
}

/// The texmap filter standing in for OpenCV interpolation `interpolation` (the low bits of a
/// flags word), with its options.
///
/// The point is that code ported from OpenCV stops aliasing, so each maps to the nearest
/// anti-aliased method:
///
/// | OpenCV | texmap |
/// |---|---|
/// | `INTER_NEAREST`, `INTER_NEAREST_EXACT` | `mip-point` (point-sampled pyramid: no blur, no aliasing) |
/// | `INTER_LINEAR` (default), `INTER_LINEAR_EXACT` | `ewa-mip` (Gaussian EWA on the pyramid) |
/// | `INTER_CUBIC` | `ewa-mip` with `kernel=bspline` (the cubic B-spline: sharper than the Gaussian) |
/// | `INTER_AREA` | `sat-bilinear` (exact box over the footprint's bounding rectangle, as `resize`'s area average) |
/// | `INTER_LANCZOS4` | `ewa-mip` with `kernel=lanczos:1` (Lanczos' main lobe, non-negative) |
///
/// EWA maps a kernel's whole support onto the pixel's ellipse, so the wider kernels come out
/// sharper there, not blurrier. Kernels with negative lobes (Catmull-Rom, Mitchell's ⅓/⅓,
/// Lanczos with `a ≥ 2`) are left out: EWA now keeps them bounded (within
/// [`crate::filter::EwaMip::overshoot_bound`] of the texels' range, 1.5 for Catmull-Rom), but
/// as radial kernels over the pixel's ellipse they ring and alias on figure 5 rather than
/// sharpen usefully: distant-band RMS from the reference 0.19 for Catmull-Rom, 0.31 for
/// Lanczos 3 and 0.19 for Lanczos 2, against 0.041 for the B-spline and 0.073 for the
/// Gaussian (256×192, `tests/ewa.rs`).
///
/// # Errors
/// [`Error::InvalidArgument`] naming `flags` for a value outside `0..=6`.
pub fn interpolation_filter(interpolation: i32) -> Result<(FilterKind, FilterOptions)> {
    let mut options = FilterOptions::default();
    let kind = match interpolation {
        INTER_NEAREST | INTER_NEAREST_EXACT => FilterKind::MipPoint,
        INTER_LINEAR | INTER_LINEAR_EXACT => FilterKind::EwaMip,
        INTER_CUBIC => {
            options.ewa_mip.kernel = Kernel::BSpline;
            FilterKind::EwaMip
        }
        INTER_AREA => FilterKind::SatBilinear,
        INTER_LANCZOS4 => {
            options.ewa_mip.kernel = Kernel::Lanczos { a: 1.0 };
            FilterKind::EwaMip
        }
        _ => {
            return Err(Error::invalid(
                "flags",
                format!(
                    "interpolation {interpolation} is not one of INTER_NEAREST (0), INTER_LINEAR (1), \
                     INTER_CUBIC (2), INTER_AREA (3), INTER_LANCZOS4 (4), INTER_LINEAR_EXACT (5), \
                     INTER_NEAREST_EXACT (6)"
                ),
            ))
        }
    };
    Ok((kind, options))
}

/// The filter for a call: `filter` by name when given (it wins over the interpolation bits),
/// else [`interpolation_filter`] of `interpolation`; then `options` (`(key, value)` text pairs,
/// as [`FilterOptions::set`] takes them) on top.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `filter` for an unknown name (listing the valid ones),
/// `flags` as [`interpolation_filter`], or the option at fault.
pub fn filter_for(
    interpolation: i32,
    filter: Option<&str>,
    options: &[(String, String)],
) -> Result<(FilterKind, FilterOptions)> {
    let (kind, mut filter_options) = match filter {
        Some(name) => (name.trim().parse::<FilterKind>()?, FilterOptions::default()),
        None => interpolation_filter(interpolation)?,
    };
    for (key, value) in options {
        filter_options.set(kind, key, value)?;
    }
    Ok((kind, filter_options))
}

/// The interpolation of a warp's flags word, and whether [`WARP_INVERSE_MAP`] is set.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `flags` for bits other than the interpolation,
/// [`WARP_FILL_OUTLIERS`] and [`WARP_INVERSE_MAP`], or a negative word.
pub fn split_warp_flags(flags: i32) -> Result<(i32, bool)> {
    let known = INTER_MAX | WARP_FILL_OUTLIERS | WARP_INVERSE_MAP;
    if flags < 0 || flags & !known != 0 {
        return Err(Error::invalid(
            "flags",
            format!(
                "{flags} has bits texmap's warps do not know; use an INTER_* value, optionally \
                 | WARP_INVERSE_MAP (16)"
            ),
        ));
    }
    Ok((flags & INTER_MAX, flags & WARP_INVERSE_MAP != 0))
}

/// `e` with its argument renamed to `name` (core constructors name their own parameters;
/// the Python functions name theirs).
pub(crate) fn renamed(e: Error, name: &str) -> Error {
    match e {
        Error::InvalidArgument { reason, .. } => Error::invalid(name, reason),
        Error::Singular { reason, .. } => Error::singular(name, reason),
        Error::Degenerate { reason, .. } => Error::degenerate(name, reason),
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_map_to_anti_aliased_filters() {
        let kind = |i| interpolation_filter(i).unwrap().0;
        assert_eq!(kind(INTER_NEAREST), FilterKind::MipPoint);
        assert_eq!(kind(INTER_LINEAR), FilterKind::EwaMip);
        assert_eq!(kind(INTER_AREA), FilterKind::SatBilinear);
        assert_eq!(interpolation_filter(INTER_CUBIC).unwrap().1.ewa_mip.kernel, Kernel::BSpline);
        assert_eq!(
            interpolation_filter(INTER_LANCZOS4).unwrap().1.ewa_mip.kernel,
            Kernel::Lanczos { a: 1.0 }
        );
        // Every mapped kernel is non-negative (see the table's note).
        for i in 0..=6 {
            let (_, o) = interpolation_filter(i).unwrap();
            assert!(o.ewa_mip.kernel.is_nonnegative(), "{i}");
        }
        assert!(interpolation_filter(7).unwrap_err().to_string().starts_with("flags:"));
        // A name wins over the bits; options apply to the chosen filter.
        let opts = [("max-anisotropy".to_string(), "4".to_string())];
        let (k, o) = filter_for(INTER_NEAREST, Some("ewa-mip"), &opts).unwrap();
        assert_eq!((k, o.ewa_mip.max_anisotropy), (FilterKind::EwaMip, 4.0));
        let e = filter_for(INTER_LINEAR, Some("bicubic"), &[]).unwrap_err().to_string();
        assert!(e.starts_with("filter:") && e.contains("ewa-mip"), "{e}");
        assert!(filter_for(INTER_LINEAR, None, &opts).is_ok());
        assert!(filter_for(INTER_NEAREST, None, &opts).unwrap_err().to_string().starts_with("option"));
    }

    #[test]
    fn warp_flags_split_and_unknown_bits_are_refused() {
        assert_eq!(split_warp_flags(INTER_CUBIC | WARP_INVERSE_MAP).unwrap(), (INTER_CUBIC, true));
        assert_eq!(split_warp_flags(INTER_LINEAR | WARP_FILL_OUTLIERS).unwrap(), (INTER_LINEAR, false));
        assert!(split_warp_flags(32).unwrap_err().to_string().starts_with("flags:"));
        assert!(split_warp_flags(-1).is_err());
    }

    #[test]
    fn border_codes_round_trip_to_wraps() {
        let modes = (0..6).map(|c| BorderMode::from_cv(c).unwrap().wrap()).collect::<Vec<_>>();
        use Wrap::*;
        assert_eq!(modes, [Border, Clamp, Mirror, Repeat, Repeat, Clamp]);
        let e = BorderMode::from_cv(6).unwrap_err().to_string();
        assert!(e.starts_with("border_mode:") && e.contains("BORDER_REFLECT_101"), "{e}");
    }
}
