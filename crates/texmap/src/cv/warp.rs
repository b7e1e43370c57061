//! OpenCV's warps on texmap's scanner: matrix conventions, border modes, the pipeline from
//! source samples to destination samples, and the point-pair solvers.

use glam::DVec2;
use rayon::prelude::*;

use super::array::{encode, pixel_rgba, Array, Colorspace, SamplesMut};
use super::{renamed, BorderMode};
use crate::error::{Error, Result};
use crate::filter::{FilterKind, FilterOptions};
use crate::mapping::{Affine, Homography, Mapping, Remap};
use crate::prefilter::no_progress;
use crate::scan::{self, Target};
use crate::texture::{check_size, Image, Rgba, Texture};

/// How a warp filters and what it reads outside the source.
#[derive(Clone, Debug)]
pub struct WarpOptions {
    /// The filter (see [`super::filter_for`]); `ewa-mip` by default.
    pub filter: FilterKind,
    /// Its options.
    pub filter_options: FilterOptions,
    /// What is read outside the source image; [`BorderMode::Constant`] by default.
    pub border: BorderMode,
    /// The constant border's value in the source's units, OpenCV's `borderValue` (only the
    /// first `channels` entries are used); 0 by default.
    pub border_value: [f64; 4],
    /// How samples are coded; [`Colorspace::Auto`] by default.
    pub colorspace: Colorspace,
}

impl Default for WarpOptions {
    fn default() -> Self {
        Self {
            filter: FilterKind::EwaMip,
            filter_options: FilterOptions::default(),
            border: BorderMode::Constant,
            border_value: [0.0; 4],
            colorspace: Colorspace::Auto,
        }
    }
}

/// A source array made into the texture a warp samples.
#[derive(Clone, Debug)]
pub struct Source {
    /// The texture: the decoded image (unfolded for [`BorderMode::Reflect101`]) with the
    /// border mode's wrap and the border colour.
    pub texture: Texture,
    /// The border value, premultiplied linear RGBA.
    pub border: Rgba,
    /// The source's width before any unfolding.
    pub width: u32,
    /// The source's height before any unfolding.
    pub height: u32,
}

/// The texture for `src` under `border` (see [`BorderMode`]).
///
/// [`BorderMode::Reflect101`] unfolds the image to `(2W−2) × (2H−2)` (`abcdefgh` becomes
/// `abcdefghgfedcb`, then repeats: `…cb|abcdefgh|gfedcb…`), so every filter and prefiltered
/// structure, exact for repeat, is exact for it; a side of 1 stays 1 (replicate).
///
/// # Errors
/// [`Error::InvalidArgument`] naming `src` when the unfolded image exceeds texmap's size limits.
pub fn source_texture(
    src: &Array<'_>,
    border: BorderMode,
    border_value: [f64; 4],
    colorspace: Colorspace,
) -> Result<Source> {
    let shape = src.shape();
    let mut image = src.decode(colorspace).map_err(|e| renamed(e, "src"))?;
    if border == BorderMode::Reflect101 {
        image = unfold_reflect_101(&image)?;
    }
    let value = pixel_rgba(border_value, src.sample_type(), shape.channels, colorspace);
    let texture = Texture::new(image, border.wrap_mode().with_border(value));
    Ok(Source { texture, border: value, width: shape.width, height: shape.height })
}

/// `image` unfolded for [`BorderMode::Reflect101`]; see [`source_texture`].
fn unfold_reflect_101(image: &Image) -> Result<Image> {
    let (w, h) = (image.width(), image.height());
    let unfolded = |n: u32| if n > 1 { 2 * n - 2 } else { 1 };
    let (uw, uh) = (unfolded(w), unfolded(h));
    check_size("src", uw, uh).map_err(|e| {
        Error::invalid("src", format!("BORDER_REFLECT_101 unfolds {w}×{h} to {uw}×{uh}, too large: {e}"))
    })?;
    let fold = |k: u32, n: u32| if k < n { k } else { 2 * n - 2 - k };
    Image::from_fn(uw, uh, |i, j| image.get(fold(i, w), fold(j, h)))
}

/// OpenCV's translation by `(d, d)` in texmap's homography form.
fn shift(d: f64) -> Homography {
    Homography::translation(d, d)
}

/// The screen → texture homography (texmap's conventions) of OpenCV's perspective matrix `m`
/// for a `src_width × src_height` source.
///
/// `m` maps source to destination pixels (centres at integers) unless `inverse`; the forward
/// map is converted as `T(+½)·M·T(−½)`, signed so that `w > 0` on most of the source (its
/// centre and corners vote: OpenCV ignores the sign of `w`, texmap gives points behind the eye
/// the border value), and inverted.
///
/// # Errors
/// [`Error::Singular`] naming `M` for a non-finite or singular matrix; naming `M` too when it
/// sends the whole source to infinity.
pub fn perspective_texture_from_screen(
    m: [[f64; 3]; 3],
    inverse: bool,
    src_width: u32,
    src_height: u32,
) -> Result<Homography> {
    let h = Homography::from_rows(m).map_err(|e| renamed(e, "M"))?;
    let forward = if inverse { h.inverse().map_err(|e| renamed(e, "M"))? } else { h };
    let forward = shift(-0.5).then(&forward).then(&shift(0.5));
    let (w, h) = (f64::from(src_width), f64::from(src_height));
    let votes = [(0.5, 0.5), (0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
        .map(|(x, y)| forward.apply_homogeneous(DVec2::new(x * w, y * h)).z);
    let positive = votes.iter().filter(|&&w| w > 0.0).count();
    let negative = votes.iter().filter(|&&w| w < 0.0).count();
    if positive == 0 && negative == 0 {
        return Err(Error::singular("M", "the matrix sends the whole source image to infinity (w = 0)"));
    }
    let forward = if positive >= negative {
        forward
    } else {
        Homography::from_rows(forward.rows().map(|row| row.map(|c| -c))).map_err(|e| renamed(e, "M"))?
    };
    forward.inverse().map_err(|e| renamed(e, "M"))
}

/// The screen → texture affine map (texmap's conventions) of OpenCV's 2×3 matrix `m`, which
/// maps source to destination pixels (centres at integers) unless `inverse`.
///
/// # Errors
/// [`Error::Singular`] naming `M` for a non-finite or singular matrix.
pub fn affine_texture_from_screen(m: [[f64; 3]; 2], inverse: bool) -> Result<Affine> {
    let a = Affine::from_rows(m).map_err(|e| renamed(e, "M"))?;
    let src_from_dst = if inverse { a } else { a.inverse().map_err(|e| renamed(e, "M"))? };
    let shift = |d: f64| Affine::from_rows([[1.0, 0.0, d], [0.0, 1.0, d]]);
    Ok(shift(-0.5)?.then(&src_from_dst).then(&shift(0.5)?))
}

/// `cv2.warpPerspective` anti-aliased: `src` warped by OpenCV matrix `m` into `out`, a
/// `dsize.0 × dsize.1` (width × height) array of `src`'s type and channels.
///
/// `out` holds the destination's previous content: [`BorderMode::Transparent`] keeps it where
/// the source point falls outside the source; every other pixel is overwritten.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `dsize` (empty or too large) or `dst` (wrong type or size);
/// as [`perspective_texture_from_screen`]; whatever building the filter reports.
pub fn warp_perspective(
    src: &Array<'_>,
    m: [[f64; 3]; 3],
    inverse: bool,
    dsize: (u32, u32),
    options: &WarpOptions,
    out: SamplesMut<'_>,
) -> Result<()> {
    check_size("dsize", dsize.0, dsize.1)?;
    let shape = src.shape();
    let mapping = perspective_texture_from_screen(m, inverse, shape.width, shape.height)?;
    run(src, &mapping, dsize, options, out)
}

/// `cv2.warpAffine` anti-aliased; as [`warp_perspective`] with a 2×3 matrix.
///
/// # Errors
/// As [`warp_perspective`], with [`affine_texture_from_screen`]'s errors.
pub fn warp_affine(
    src: &Array<'_>,
    m: [[f64; 3]; 2],
    inverse: bool,
    dsize: (u32, u32),
    options: &WarpOptions,
    out: SamplesMut<'_>,
) -> Result<()> {
    check_size("dsize", dsize.0, dsize.1)?;
    let mapping = affine_texture_from_screen(m, inverse)?;
    run(src, &mapping, dsize, options, out)
}

/// `cv2.remap` anti-aliased: `src` sampled through `map` (see [`Remap::from_cv`]), footprints
/// from differencing the map, into `out` of the map's size.
///
/// # Errors
/// As [`warp_perspective`], less the matrix.
pub fn remap(src: &Array<'_>, map: &Remap<'_>, options: &WarpOptions, out: SamplesMut<'_>) -> Result<()> {
    run(src, map, (map.width(), map.height()), options, out)
}

/// The pipeline shared by the warps: check `out`, make the texture, filter, scan, encode.
fn run<M: Mapping>(
    src: &Array<'_>,
    mapping: &M,
    (width, height): (u32, u32),
    options: &WarpOptions,
    out: SamplesMut<'_>,
) -> Result<()> {
    let shape = src.shape();
    if out.sample_type() != src.sample_type() {
        return Err(Error::invalid(
            "dst",
            format!("is {}; it must have src's type, {}", out.sample_type().name(), src.sample_type().name()),
        ));
    }
    let want = width as usize * height as usize * usize::from(shape.channels);
    if out.len() != want {
        return Err(Error::invalid(
            "dst",
            format!(
                "holds {} samples; the destination is {width}×{height} × {} channels = {want}",
                out.len(),
                shape.channels
            ),
        ));
    }
    let source = source_texture(src, options.border, options.border_value, options.colorspace)?;
    let filter = options.filter.build_with(&source.texture, &options.filter_options, no_progress())?;
    let target = Target::new(width, height).with_border(source.border);
    let image = scan::warp(&filter, mapping, &target)?;
    let covered = (options.border == BorderMode::Transparent)
        .then(|| coverage(mapping, width, height, source.width, source.height));
    encode(image.texels(), shape.channels, options.colorspace, covered.as_deref(), out)
}

/// Which of the `width × height` destination pixels have their source point (the mapping of
/// their centre) inside a `src_width × src_height` source, `[0, W) × [0, H)` in texel
/// coordinates: the test of [`BorderMode::Transparent`].
pub fn coverage<M: Mapping>(
    mapping: &M,
    width: u32,
    height: u32,
    src_width: u32,
    src_height: u32,
) -> Vec<bool> {
    let (w, h) = (f64::from(src_width), f64::from(src_height));
    let mut covered = vec![false; width as usize * height as usize];
    covered.par_chunks_mut(width as usize).enumerate().for_each(|(y, row)| {
        for (x, c) in row.iter_mut().enumerate() {
            let p = mapping.texture_point(x as f64 + 0.5, y as f64 + 0.5);
            *c = p.is_some_and(|p| (0.0..w).contains(&p.x) && (0.0..h).contains(&p.y));
        }
    });
    covered
}

/// `cv2.getPerspectiveTransform`: the matrix (OpenCV's conventions, `m22 = 1` where it is not
/// 0) taking `src_pts[k]` to `dst_pts[k]`, by [`Homography::from_point_pairs`].
///
/// # Errors
/// [`Error::Degenerate`] naming `src_pts` or `dst_pts` (collinear points, coincident points,
/// no unique map, a point sent to infinity).
pub fn get_perspective_transform(src_pts: [[f64; 2]; 4], dst_pts: [[f64; 2]; 4]) -> Result<[[f64; 3]; 3]> {
    let (src, dst) = (src_pts.map(DVec2::from), dst_pts.map(DVec2::from));
    let m = Homography::from_point_pairs(src, dst).map_err(points_renamed)?.rows();
    let max = m.iter().flatten().fold(0.0f64, |acc, c| acc.max(c.abs()));
    Ok(if m[2][2].abs() > 1e-12 * max { m.map(|row| row.map(|c| c / m[2][2])) } else { m })
}

/// `cv2.getAffineTransform`: the 2×3 matrix taking triangle `src_pts[k]` to `dst_pts[k]`.
///
/// # Errors
/// [`Error::Degenerate`] naming `src_pts` or `dst_pts` for a degenerate triangle.
pub fn get_affine_transform(src_pts: [[f64; 2]; 3], dst_pts: [[f64; 2]; 3]) -> Result<[[f64; 3]; 2]> {
    let (src, dst) = (src_pts.map(DVec2::from), dst_pts.map(DVec2::from));
    Ok(Affine::from_triangles(src, dst).map_err(points_renamed)?.rows())
}

/// The solvers' `src`/`dst` as the Python names, `src_pts`/`dst_pts`.
fn points_renamed(e: Error) -> Error {
    let is_dst = matches!(&e, Error::Degenerate { name, .. } | Error::InvalidArgument { name, .. }
        | Error::Singular { name, .. } if name == "dst");
    renamed(e, if is_dst { "dst_pts" } else { "src_pts" })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cv::{Samples, Shape};

    #[test]
    fn matrices_convert_to_texel_centres() {
        // cv2: dst(x, y) = src(x/2 + 3, y/2 − 1) for M = [[2, 0, −6], [0, 2, 2]].
        let m = [[2.0, 0.0, -6.0], [0.0, 2.0, 2.0]];
        let a = affine_texture_from_screen(m, false).unwrap();
        let h = perspective_texture_from_screen([m[0], m[1], [0.0, 0.0, 1.0]], false, 10, 10).unwrap();
        for (x, y) in [(0.0, 0.0), (5.0, 7.0), (-3.0, 2.5)] {
            // texmap's pixel (x, y) has its centre at +0.5 and reads texel coordinate cv + 0.5.
            let want = DVec2::new(x / 2.0 + 3.0 + 0.5, y / 2.0 - 1.0 + 0.5);
            for got in
                [a.texture_point(x + 0.5, y + 0.5).unwrap(), h.texture_point(x + 0.5, y + 0.5).unwrap()]
            {
                assert!((got - want).length() < 1e-12, "{got} vs {want}");
            }
        }
        let inv = affine_texture_from_screen([[0.5, 0.0, 3.0], [0.0, 0.5, -1.0]], true).unwrap();
        assert!((inv.texture_point(5.5, 7.5).unwrap() - DVec2::new(6.0, 3.0)).length() < 1e-12);
        // A matrix scaled by −1 is the same map to OpenCV: oriented to the same one here.
        let neg = m.map(|r| r.map(|c| -c));
        let hn = perspective_texture_from_screen([neg[0], neg[1], [0.0, 0.0, -1.0]], false, 10, 10).unwrap();
        assert!((hn.texture_point(3.5, 4.5).unwrap() - h.texture_point(3.5, 4.5).unwrap()).length() < 1e-12);
        let e = affine_texture_from_screen([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0]], false).unwrap_err();
        assert!(e.to_string().starts_with("M:"), "{e}");
        let e = perspective_texture_from_screen([[f64::NAN; 3]; 3], true, 4, 4).unwrap_err();
        assert!(e.to_string().starts_with("M:"), "{e}");
    }

    #[test]
    fn reflect_101_unfolds_exactly() {
        let row: Vec<f32> = (0..4).map(|k| k as f32).collect();
        let a = Array::new("src", Samples::F32(&row), Shape::new("src", 1, 4, 1).unwrap()).unwrap();
        let s = source_texture(&a, BorderMode::Reflect101, [0.0; 4], Colorspace::Linear).unwrap();
        let t = &s.texture;
        assert_eq!((t.width(), t.height(), s.width), (6, 1, 4));
        let mut p = crate::probe::NoProbe;
        let got: Vec<f32> = (-6..10).map(|i| t.fetch(i, 0, &mut p).x).collect();
        // gfedcb|abcdefgh|gfedcba for abcd = 0123: ...3 2 1 | 0 1 2 3 | 2 1 0 1 2 3...
        assert_eq!(got, [0., 1., 2., 3., 2., 1., 0., 1., 2., 3., 2., 1., 0., 1., 2., 3.]);
        // Side 1: replicate.
        let one = Array::new("src", Samples::F32(&row[..1]), Shape::new("src", 1, 1, 1).unwrap()).unwrap();
        let s = source_texture(&one, BorderMode::Reflect101, [0.0; 4], Colorspace::Linear).unwrap();
        assert_eq!((s.texture.width(), s.texture.fetch(-3, 5, &mut p).x), (1, 0.0));
    }

    #[test]
    fn transparent_pixels_keep_the_destination() {
        // A 1×4 source shifted 2 pixels right into a 1×6 destination pre-filled with 9.
        let src = [10.0f32, 20.0, 30.0, 40.0];
        let a = Array::new("src", Samples::F32(&src), Shape::new("src", 1, 4, 1).unwrap()).unwrap();
        let mut out = [9.0f32; 6];
        let options = WarpOptions {
            filter: FilterKind::Bilinear,
            border: BorderMode::Transparent,
            ..WarpOptions::default()
        };
        warp_affine(
            &a,
            [[1.0, 0.0, 2.0], [0.0, 1.0, 0.0]],
            false,
            (6, 1),
            &options,
            SamplesMut::F32(&mut out),
        )
        .unwrap();
        assert_eq!(out, [9.0, 9.0, 10.0, 20.0, 30.0, 40.0]);
        let e = warp_affine(
            &a,
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            false,
            (0, 1),
            &options,
            SamplesMut::F32(&mut out),
        );
        assert!(e.unwrap_err().to_string().starts_with("dsize:"));
        let mut wrong = [0u8; 6];
        let e = warp_affine(
            &a,
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            false,
            (6, 1),
            &options,
            SamplesMut::U8(&mut wrong),
        );
        assert!(e.unwrap_err().to_string().starts_with("dst:"));
    }

    #[test]
    fn point_pair_solvers_match_opencv_conventions() {
        let src = [[0.0, 0.0], [100.0, 0.0], [100.0, 80.0], [0.0, 80.0]];
        let dst = [[10.0, 5.0], [90.0, 12.0], [95.0, 70.0], [3.0, 60.0]];
        let m = get_perspective_transform(src, dst).unwrap();
        assert_eq!(m[2][2], 1.0);
        for (s, d) in src.iter().zip(dst) {
            let w = m[2][0] * s[0] + m[2][1] * s[1] + m[2][2];
            let x = (m[0][0] * s[0] + m[0][1] * s[1] + m[0][2]) / w;
            let y = (m[1][0] * s[0] + m[1][1] * s[1] + m[1][2]) / w;
            // Coordinates ~1e2 through a normalized DLT: 1e-9 absolute.
            assert!((x - d[0]).abs() < 1e-9 && (y - d[1]).abs() < 1e-9, "{x} {y} vs {d:?}");
        }
        let line = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.0, 5.0]];
        assert!(get_perspective_transform(src, line).unwrap_err().to_string().starts_with("dst_pts:"));
        assert!(get_perspective_transform(line, dst).unwrap_err().to_string().starts_with("src_pts:"));
        let a =
            get_affine_transform([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[1.0, 1.0], [3.0, 1.0], [1.0, 4.0]]);
        assert_eq!(a.unwrap(), [[2.0, 0.0, 1.0], [0.0, 3.0, 1.0]]);
        let e =
            get_affine_transform([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
        assert!(e.unwrap_err().to_string().starts_with("src_pts:"));
    }
}
