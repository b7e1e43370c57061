//! Built-in scenes: a texture, a screen → texture mapping and a screen size, the inputs of
//! `texmap compare` and of the tests and benchmarks.
//!
//! The five scenes of `texmap compare` ([`NAMES`], [`builtin`]):
//! 1. `figure5`: the survey's figure 5, a checkerboard plane receding to the horizon;
//! 2. `tilted45`: the survey's 45° case, the checkerboard on a plane tilted about 60° from
//!    the view direction and turned 45° in its plane, horizon above the screen;
//! 3. `zoneplate`: a zone plate `cos(π r²/N)` three times the screen's width, minified 2.37×
//!    and turned 7° (off the texel grid, so no filter degenerates to another), where aliasing
//!    shows as false rings;
//! 4. `natural`: fBm noise, hard edges and text-like strokes (natural image statistics) in
//!    perspective;
//! 5. `magnify`: a small texture of the same kind enlarged 8× (reconstruction quality).
//!
//! Each view is defined relative to the texture's size, so [`with_texture`] shows a user's
//! texture the same way. The perspective views keep their texels per pixel at any screen size
//! (a smaller screen sees less of the plane, with the same footprints); `zoneplate` and
//! `magnify` fit the texture to the screen.

mod procedural;

pub use self::procedural::{natural, zone_plate};

use glam::Vec4;

use crate::error::{Error, Result};
use crate::mapping::Homography;
use crate::texture::{Image, Rgba, Texture, Wrap, WrapMode};

/// A texture seen through a mapping on a screen of a given size.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Short lowercase name (used for file names).
    pub name: &'static str,
    /// One line on what the scene shows.
    pub description: &'static str,
    /// The texture, with its wrap modes; its border colour fills pixels with no pre-image.
    pub texture: Texture,
    /// Screen → texture.
    pub mapping: Homography,
    /// Screen width in pixels.
    pub width: u32,
    /// Screen height in pixels.
    pub height: u32,
    /// The part of the screen the comparison sheet shows, `[x0, y0, x1, y1)` in pixels.
    pub crop: [u32; 4],
}

/// A checkerboard of `size × size` texels with square checks `check` texels wide, starting
/// with `dark` at texel (0, 0).
///
/// # Errors
/// [`Error::InvalidArgument`] naming `check` when it is 0, or `size` when out of range.
pub fn checkerboard(size: u32, check: u32, dark: Rgba, light: Rgba) -> Result<Image> {
    if check == 0 {
        return Err(Error::invalid("check", "the check width must be at least 1 texel"));
    }
    Image::from_fn(
        size,
        size,
        |i, j| if ((i / check) + (j / check)).is_multiple_of(2) { dark } else { light },
    )
}

/// A camera over an infinite textured ground plane, looking level at the horizon.
///
/// The screen → texture map of a plane seen in perspective is a homography (survey,
/// "Perspective Projection"); this builds it from intuitive parameters. Rows below the horizon
/// see the plane; rows above it have `w ≤ 0` (no pre-image).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundPlane {
    /// Screen width in pixels.
    pub width: u32,
    /// Screen height in pixels.
    pub height: u32,
    /// The horizon's height on screen, as a fraction of the height from the top; negative puts
    /// it above the screen (the plane seen tilted, no horizon in view).
    pub horizon: f64,
    /// Texels per pixel at the centre of the bottom row (below 1 magnifies there).
    pub texels_per_pixel_at_bottom: f64,
    /// Rotation of the texture in the ground plane, degrees.
    pub rotation_degrees: f64,
    /// The texture point seen at the centre of the bottom row.
    pub look_at: [f64; 2],
}

impl GroundPlane {
    /// The screen → texture homography.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a horizon outside `[-4, 1)`, a non-positive scale, or a
    /// non-finite parameter.
    pub fn texture_from_screen(&self) -> Result<Homography> {
        let GroundPlane { width, height, horizon, texels_per_pixel_at_bottom: k, rotation_degrees, look_at } =
            *self;
        if !(-4.0..1.0).contains(&horizon) {
            return Err(Error::invalid("horizon", format!("{horizon} is outside [-4, 1)")));
        }
        if !(k.is_finite() && k > 0.0) {
            return Err(Error::invalid("texels_per_pixel_at_bottom", format!("{k} must be positive")));
        }
        if !(rotation_degrees.is_finite() && look_at.iter().all(|c| c.is_finite())) {
            return Err(Error::invalid("ground plane", "rotation and look_at must be finite"));
        }
        // Screen point (x, y), horizon row yh, centre column cx, focal length f (pixels). The ray
        // through (x, y) meets the ground, at eye height h, at X = h (x - cx) / W and
        // Z = h f / W with W = y - yh. Choosing f = W at the bottom row makes pixels square
        // there, and h·s = k·W_bottom gives k texels per pixel (s = texels per world unit).
        let yh = horizon * f64::from(height);
        let cx = f64::from(width) / 2.0;
        let w_bottom = f64::from(height) - 0.5 - yh;
        let f = w_bottom;
        let hs = k * w_bottom;
        let across = [hs, 0.0, -hs * cx]; // h·s·(x - cx)
        let depth = [0.0, 0.0, -hs * f]; // -h·s·f (far away is up the texture)
        let w_row = [0.0, 1.0, -yh];
        let (sin, cos) = rotation_degrees.to_radians().sin_cos();
        // (u, v) = look_at + R·(across, depth)/W, shifted so the bottom centre sees look_at.
        let v_shift = look_at[1] + hs * f / w_bottom * cos;
        let u_shift = look_at[0] - hs * f / w_bottom * sin;
        let row = |cu: f64, cd: f64, shift: f64| -> [f64; 3] {
            std::array::from_fn(|c| cu * across[c] + cd * depth[c] + shift * w_row[c])
        };
        Homography::from_rows([row(cos, -sin, u_shift), row(sin, cos, v_shift), w_row])
    }
}

/// The names of the built-in scenes, in the order `texmap compare` runs them.
pub const NAMES: [&str; 5] = ["figure5", "tilted45", "zoneplate", "natural", "magnify"];

/// The screen size `texmap compare` uses for scene `name`: 1024×768 for `figure5` and
/// `magnify` (the survey's figure and the benchmarks' size), 768×576 for the others, whose
/// slow direct methods would otherwise keep the default run from finishing within two
/// minutes; 256×192 for every scene with `--quick`.
pub fn default_size(name: &str, quick: bool) -> (u32, u32) {
    match (quick, name) {
        (true, _) => (256, 192),
        (false, "figure5" | "magnify") => (1024, 768),
        (false, _) => (768, 576),
    }
}

/// The figure-5 checkerboard: 2048² texels, 16-texel checks, black and white, repeating, with a
/// sky-blue border for the pixels past the horizon.
fn board() -> Result<Texture> {
    let sky = Vec4::new(0.35, 0.5, 0.8, 1.0);
    let board = checkerboard(2048, 16, Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::ONE)?;
    Ok(Texture::new(board, WrapMode::uniform(Wrap::Repeat).with_border(sky)))
}

/// The built-in scene `name` (one of [`NAMES`]) on a `width × height` screen.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `scene` for an unknown name (listing the known ones), or
/// `size` for a zero or too large screen.
pub fn builtin(name: &str, width: u32, height: u32) -> Result<Scene> {
    crate::texture::check_size("size", width, height)?;
    let texture = match name {
        "figure5" | "tilted45" => board()?,
        // Three times the screen's width, so every screen size sees the same picture.
        "zoneplate" => Texture::new(zone_plate((3 * width).min(8192))?, WrapMode::uniform(Wrap::Clamp)),
        "natural" => Texture::new(natural(2048, 2048, 1)?, WrapMode::uniform(Wrap::Repeat)),
        "magnify" => {
            let (w, h) = ((width / 8).max(1), (height / 8).max(1));
            Texture::new(natural(w, h, 2)?, WrapMode::uniform(Wrap::Clamp))
        }
        _ => return Err(unknown(name)),
    };
    with_texture(name, texture, width, height)
}

/// Scene `name`'s view of any `texture`, for `texmap compare --texture FILE`.
///
/// # Errors
/// As [`builtin`].
pub fn with_texture(name: &str, texture: Texture, width: u32, height: u32) -> Result<Scene> {
    crate::texture::check_size("size", width, height)?;
    let (tw, th) = (f64::from(texture.width()), f64::from(texture.height()));
    let (w, h) = (f64::from(width), f64::from(height));
    // Scales are per 2048 texels of texture width, so a texture of another size looks alike.
    let per = tw / 2048.0;
    let plane = |horizon: f64, k: f64, rotation_degrees: f64| {
        GroundPlane {
            width,
            height,
            horizon,
            texels_per_pixel_at_bottom: k * per,
            rotation_degrees,
            look_at: [tw / 2.0, th / 2.0],
        }
        .texture_from_screen()
    };
    // Texture centre at the screen centre, `s` texels per pixel, turned `degrees` in the screen.
    let centred = |s: f64, degrees: f64| {
        let (sin, cos) = degrees.to_radians().sin_cos();
        let (a, b, c, d) = (s * cos, -s * sin, s * sin, s * cos);
        let (cx, cy) = (w / 2.0, h / 2.0);
        Homography::from_rows([
            [a, b, tw / 2.0 - a * cx - b * cy],
            [c, d, th / 2.0 - c * cx - d * cy],
            [0.0, 0.0, 1.0],
        ])
    };
    let (description, mapping, crop): (&'static str, Homography, [f64; 4]) = match name {
        "figure5" => (
            "checkerboard plane receding to the horizon (survey, figure 5)",
            plane(0.125, 0.5, 0.0)?,
            [0.55, 0.125, 0.9, 0.33],
        ),
        "tilted45" => (
            "the 45° case: plane tilted ~60° from the view, turned 45° in its plane",
            plane(-0.18, 1.5, 45.0)?,
            [0.3, 0.0, 0.65, 0.25],
        ),
        // 0.79 × (texture width / screen width): 2.37× for the built-in texture, 3× the screen.
        "zoneplate" => (
            "zone plate cos(π r²/N) minified 2.37×, turned 7°",
            centred(0.79 * tw / w, 7.0)?,
            [0.5, 0.5, 0.85, 0.8],
        ),
        "natural" => (
            "fBm noise, hard edges and text-like strokes, in perspective",
            plane(0.2, 0.75, 30.0)?,
            [0.3, 0.2, 0.65, 0.42],
        ),
        "magnify" => ("a small texture enlarged 8×", centred(1.0 / 8.0, 0.0)?, [0.35, 0.35, 0.65, 0.65]),
        _ => return Err(unknown(name)),
    };
    let at = |f: f64, n: u32| ((f * f64::from(n)).round() as u32).min(n);
    let mut crop = [at(crop[0], width), at(crop[1], height), at(crop[2], width), at(crop[3], height)];
    crop[2] = crop[2].max(crop[0] + 1).min(width);
    crop[3] = crop[3].max(crop[1] + 1).min(height);
    crop[0] = crop[0].min(crop[2] - 1);
    crop[1] = crop[1].min(crop[3] - 1);
    let name = NAMES.iter().copied().find(|n| *n == name).expect("matched above");
    Ok(Scene { name, description, texture, mapping, width, height, crop })
}

fn unknown(name: &str) -> Error {
    Error::invalid("scene", format!("unknown scene {name:?}; the scenes are {}", NAMES.join(", ")))
}

/// The survey's figure 5: a high-contrast checkerboard (2048² texels, 16-texel checks,
/// repeating) on a ground plane in perspective receding to the horizon, 1024×768 by default.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `size` for a zero or too large screen.
pub fn figure5(width: u32, height: u32) -> Result<Scene> {
    builtin("figure5", width, height)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mapping::Mapping;

    #[test]
    fn ground_plane_has_the_stated_scale_and_horizon() {
        let plane = GroundPlane {
            width: 640,
            height: 480,
            horizon: 0.25,
            texels_per_pixel_at_bottom: 0.5,
            rotation_degrees: 30.0,
            look_at: [100.0, 200.0],
        };
        let h = plane.texture_from_screen().unwrap();
        let fp = h.footprint(320.0, 479.5).unwrap();
        // Square pixels of 0.5 texels at the bottom centre, rotated 30°, looking at (100, 200).
        assert!((fp.u - 100.0).abs() < 1e-3 && (fp.v - 200.0).abs() < 1e-3, "{fp:?}");
        let len_x = fp.du_dx.hypot(fp.dv_dx);
        let len_y = fp.du_dy.hypot(fp.dv_dy);
        assert!((len_x - 0.5).abs() < 1e-5 && (len_y - 0.5).abs() < 1e-5, "{fp:?}");
        // Above the horizon (row 120) there is nothing; just below it, huge minification.
        assert!(h.footprint(320.0, 119.0).is_none());
        assert!(h.footprint(320.0, 121.0).unwrap().du_dx.abs() > 50.0);
    }

    #[test]
    fn checkerboard_alternates() {
        let b = checkerboard(8, 2, Vec4::ZERO, Vec4::ONE).unwrap();
        assert_eq!(b.get(0, 0), Vec4::ZERO);
        assert_eq!(b.get(2, 0), Vec4::ONE);
        assert_eq!(b.get(2, 2), Vec4::ZERO);
        assert!(checkerboard(8, 0, Vec4::ZERO, Vec4::ONE).is_err());
    }
}
