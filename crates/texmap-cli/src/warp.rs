//! `texmap warp`: read, warp by a perspective map, write.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args as ClapArgs;
use glam::{DVec2, Vec4};
use indicatif::{ProgressBar, ProgressStyle};

use texmap::color;
use texmap::filter::{FilterKind, FilterOptions};
use texmap::io::{self, ColorEncoding, WriteOptions};
use texmap::mapping::{validate_quad, Homography};
use texmap::scan::{self, Target};
use texmap::{Texture, WrapMode};

use crate::parse;

/// Arguments of `texmap warp`.
#[derive(Debug, ClapArgs)]
#[command(group(clap::ArgGroup::new("map").required(true).args(["quad", "homography"])))]
pub struct Args {
    /// Input image (PNG, JPEG, TIFF, OpenEXR, Radiance HDR).
    pub input: PathBuf,
    /// Output image; the format comes from the extension.
    pub output: PathBuf,
    /// Where the input's corners (top-left, top-right, bottom-right, bottom-left) land in
    /// the output, in pixels with pixel edges at integers: "0,0 W,0 W,H 0,H" is the identity.
    #[arg(long, value_parser = parse::quad, allow_hyphen_values = true)]
    pub quad: Option<[[f64; 2]; 4]>,
    /// Row-major 3×3 matrix mapping input pixel coordinates to output pixel coordinates,
    /// exactly as OpenCV's warpPerspective matrix (pixel centres at integers).
    #[arg(long, value_parser = parse::homography, allow_hyphen_values = true)]
    pub homography: Option<Homography>,
    /// Output size WxH (default: the input's size).
    #[arg(long, value_parser = parse::size)]
    pub size: Option<(u32, u32)>,
    /// Filter (see `texmap filters`).
    #[arg(long, default_value = "ewa-mip", value_parser = parse::filter)]
    pub filter: FilterKind,
    /// A filter option KEY=VALUE, repeatable (e.g. max-anisotropy=8, kernel=lanczos:3,
    /// max-texels=none); `texmap filters` lists each filter's keys.
    #[arg(long = "option", short = 'o', value_name = "KEY=VALUE")]
    pub options: Vec<String>,
    /// Wrap mode for texels outside the input: repeat, clamp, mirror, border, or S,T.
    #[arg(long, default_value = "border", value_parser = parse::wrap)]
    pub wrap: WrapMode,
    /// Border colour R,G,B[,A] in 0..=1, in the output's encoding (sRGB for 8/16-bit files
    /// unless --linear), straight alpha; also fills pixels with no pre-image.
    #[arg(long, value_parser = parse::border, default_value = "0,0,0,0")]
    pub border: [f64; 4],
    /// Treat 8/16-bit input and output as linear data (no sRGB decode or encode).
    #[arg(long)]
    pub linear: bool,
}

/// Run `texmap warp`.
pub fn run(args: &Args) -> Result<()> {
    // Validate everything cheap before reading or writing anything.
    let out_format = io::format_from_path(&args.output)?;
    let mut filter_options = FilterOptions::default();
    for pair in &args.options {
        filter_options.set_pair(args.filter, pair).with_context(|| format!("--option {pair}"))?;
    }
    let encoding = if args.linear { ColorEncoding::Linear } else { ColorEncoding::Srgb };
    let (image, info) = io::read_image(&args.input, encoding)?;
    let (src_w, src_h) = (f64::from(image.width()), f64::from(image.height()));
    let (width, height) = args.size.unwrap_or((image.width(), image.height()));

    let (flag, screen_from_texture) = match (&args.quad, &args.homography) {
        (Some(quad), _) => {
            let quad = quad.map(|[x, y]| DVec2::new(x, y));
            validate_quad("--quad", &quad)?;
            (
                "--quad",
                Homography::rect_to_quad(DVec2::ZERO, DVec2::new(src_w, src_h), quad).context("--quad")?,
            )
        }
        (None, Some(h)) => {
            // OpenCV puts pixel centres at integers, texmap at +0.5: shift in, map, shift out.
            let h = Homography::translation(-0.5, -0.5).then(h).then(&Homography::translation(0.5, 0.5));
            ("--homography", orient(h, src_w, src_h)?)
        }
        (None, None) => unreachable!("clap requires --quad or --homography"),
    };
    let texture_from_screen = screen_from_texture.inverse().context(flag)?;

    let write_options = WriteOptions::like(&info, out_format, encoding);
    let border = border_colour(args.border, &write_options);
    let texture = Texture::new(image, args.wrap.with_border(border));
    // Prefiltered structures of large textures take a while: show their build too.
    let build_bar = ProgressBar::new(1000);
    build_bar.set_style(
        ProgressStyle::with_template(&format!("build {} {{bar:40}} {{percent}}%", args.filter))
            .expect("valid template"),
    );
    let build_progress = |f: f32| build_bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
    let filter = args.filter.build_with(&texture, &filter_options, &build_progress)?;
    build_bar.finish_and_clear();

    let bar = ProgressBar::new(u64::from(height));
    bar.set_style(
        ProgressStyle::with_template("warp {bar:40} {pos}/{len} rows {elapsed}").expect("valid template"),
    );
    let progress = |rows: u32| bar.inc(u64::from(rows));
    let target = Target::new(width, height).with_border(border).with_progress(&progress);
    let out = scan::warp(&filter, &texture_from_screen, &target)?;
    bar.finish_and_clear();

    io::write_image(&args.output, &out, &write_options)?;
    Ok(())
}

/// `h` scaled by ±1 so that `w > 0` (in front of the eye) on most of the input: the sign of
/// `w` at its centre and four corners decides, by majority (OpenCV ignores the sign; texmap
/// gives points behind the eye the border value, so the sign must say where the input is).
fn orient(h: Homography, width: f64, height: f64) -> Result<Homography> {
    let points = [(0.5, 0.5), (0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
    let ws = points.map(|(x, y)| h.apply_homogeneous(DVec2::new(x * width, y * height)).z);
    let positive = ws.iter().filter(|&&w| w > 0.0).count();
    let negative = ws.iter().filter(|&&w| w < 0.0).count();
    if positive == 0 && negative == 0 {
        anyhow::bail!("--homography: the matrix sends the whole input to infinity (w = 0)");
    }
    if positive >= negative {
        Ok(h)
    } else {
        let m = h.rows().map(|row| row.map(|c| -c));
        Homography::from_rows(m).context("--homography")
    }
}

/// The border colour as premultiplied linear RGBA, from straight components in the output's
/// encoding.
fn border_colour(c: [f64; 4], output: &WriteOptions) -> Vec4 {
    let srgb_coded = output.encoding == ColorEncoding::Srgb && !output.depth.is_some_and(|d| d.is_float());
    let lin = |v: f64| if srgb_coded { color::srgb_to_linear(v as f32) } else { v as f32 };
    let a = c[3] as f32;
    Vec4::new(lin(c[0]) * a, lin(c[1]) * a, lin(c[2]) * a, a)
}
