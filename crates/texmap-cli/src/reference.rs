//! `texmap reference`: the ground-truth image of a scene (box or Gaussian pixel filter).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressStyle};

use texmap::io::{self, ColorEncoding, WriteOptions};
use texmap::reference::{cache, PixelFilter, ReferenceOptions};
use texmap::scene::{self, Scene};
use texmap::{Texture, WrapMode};

use crate::parse;

/// Arguments of `texmap reference`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Output image; the format comes from the extension (.exr keeps full precision).
    pub output: PathBuf,
    /// The scene: figure5, tilted45, zoneplate, natural or magnify.
    #[arg(long, default_value = "figure5")]
    pub scene: String,
    /// Screen size WxH (default: the scene's size in `texmap compare`, e.g. 1024x768).
    #[arg(long, value_parser = parse::size)]
    pub size: Option<(u32, u32)>,
    /// Pixel filter: box (the pixel's square) or gaussian (σ = 0.5 px, truncated at 1.5 px).
    #[arg(long, default_value = "gaussian", value_parser = parse::pixel_filter)]
    pub pixel_filter: PixelFilter,
    /// Samples per texel along each axis of a pixel's footprint.
    #[arg(long, default_value_t = ReferenceOptions::default().samples_per_texel)]
    pub samples_per_texel: f64,
    /// The most samples per pixel.
    #[arg(long, default_value_t = ReferenceOptions::default().max_samples)]
    pub max_samples: u32,
    /// A texture of the user's for the scene.
    #[command(flatten)]
    pub texture: TextureArgs,
    /// Keep and reuse references in this directory.
    #[arg(long)]
    pub cache: Option<PathBuf>,
}

/// `--texture FILE` and `--wrap MODE`, shared by `reference` and `compare`.
#[derive(Debug, ClapArgs)]
pub struct TextureArgs {
    /// Use this texture (any readable image; 8/16-bit files are sRGB) in the scenes' views
    /// instead of their own.
    #[arg(long)]
    pub texture: Option<PathBuf>,
    /// Wrap mode for --texture: repeat, clamp, mirror, border, or S,T.
    #[arg(long, default_value = "repeat", value_parser = parse::wrap)]
    pub wrap: WrapMode,
}

impl TextureArgs {
    /// The scene `name` on a `size` screen, with the user's texture in place of its own when
    /// one was given.
    pub fn scene(&self, name: &str, size: (u32, u32)) -> Result<Scene> {
        let (w, h) = size;
        Ok(match &self.texture {
            None => scene::builtin(name, w, h)?,
            Some(path) => {
                let (image, _) = io::read_image(path, ColorEncoding::Srgb)
                    .with_context(|| format!("--texture {}", path.display()))?;
                scene::with_texture(name, Texture::new(image, self.wrap), w, h)?
            }
        })
    }
}

/// Run `texmap reference`.
pub fn run(args: &Args) -> Result<()> {
    io::format_from_path(&args.output)?;
    let options = ReferenceOptions {
        samples_per_texel: args.samples_per_texel,
        max_samples: args.max_samples,
        ..ReferenceOptions::default()
    };
    options.validate()?;
    let size = args.size.unwrap_or(scene::default_size(&args.scene, false));
    let scene = args.texture.scene(&args.scene, size)?;
    let bar = ProgressBar::new(u64::from(scene.height));
    bar.set_style(
        ProgressStyle::with_template("reference {bar:30} {pos}/{len} rows").expect("valid template"),
    );
    let (refs, _) = cache::cached(&scene, &options, args.cache.as_deref(), &|rows| bar.inc(u64::from(rows)))?;
    bar.finish_and_clear();
    let write = WriteOptions { channels: 4, depth: None, encoding: ColorEncoding::Srgb };
    io::write_image(&args.output, refs.get(args.pixel_filter), &write)
        .with_context(|| format!("writing {}", args.output.display()))?;
    println!(
        "{}: {} reference, {} samples per pixel on average (most {}), wrote {}",
        scene.name,
        args.pixel_filter.name(),
        refs.samples_mean.round(),
        refs.samples_max,
        args.output.display()
    );
    Ok(())
}
