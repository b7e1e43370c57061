//! Built-in scenes: a texture, a screen → texture mapping and a screen size, the inputs of
//! `texmap compare` and of the tests and benchmarks.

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
    Image::from_fn(size, size, |i, j| if ((i / check) + (j / check)) % 2 == 0 { dark } else { light })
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
    /// The horizon's height on screen, as a fraction of the height from the top.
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
    /// [`Error::InvalidArgument`] for a horizon outside `[0, 1)`, a non-positive scale, or a
    /// non-finite parameter.
    pub fn texture_from_screen(&self) -> Result<Homography> {
        let GroundPlane { width, height, horizon, texels_per_pixel_at_bottom: k, rotation_degrees, look_at } =
            *self;
        if !(0.0..1.0).contains(&horizon) {
            return Err(Error::invalid("horizon", format!("{horizon} is outside [0, 1)")));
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

/// The survey's figure 5: a high-contrast checkerboard (2048² texels, 16-texel checks,
/// repeating) on a ground plane in perspective receding to the horizon, 1024×768 by default.
///
/// # Errors
/// [`Error::InvalidArgument`] naming `size` for a zero or too large screen.
pub fn figure5(width: u32, height: u32) -> Result<Scene> {
    crate::texture::check_size("size", width, height)?;
    let sky = Vec4::new(0.35, 0.5, 0.8, 1.0);
    let board = checkerboard(2048, 16, Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::ONE)?;
    let plane = GroundPlane {
        width,
        height,
        horizon: 0.125,
        texels_per_pixel_at_bottom: 0.5,
        rotation_degrees: 0.0,
        look_at: [1024.0, 1024.0],
    };
    Ok(Scene {
        name: "figure5",
        description: "checkerboard plane receding to the horizon (survey, figure 5)",
        texture: Texture::new(board, WrapMode::uniform(Wrap::Repeat).with_border(sky)),
        mapping: plane.texture_from_screen()?,
        width,
        height,
    })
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
