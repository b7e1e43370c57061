//! `texmap compare`: the main job — every filter on every built-in scene, scored against the
//! ground truth and counted, written as sheets, a report and a plot.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressStyle};

use texmap::compare::{self, sheet, summary, Options, Step};
use texmap::filter::FilterKind;
use texmap::io::{self, ColorEncoding, SampleDepth, WriteOptions};
use texmap::reference::ReferenceOptions;
use texmap::scene;
use texmap::texture::Image;

use crate::parse;
use crate::reference::TextureArgs;

/// Arguments of `texmap compare`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Directory for the sheets (figure5.png and one per scene), report.md, report.json and
    /// quality_vs_cost.png; created if missing.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Comma-separated scenes (default: all of figure5, tilted45, zoneplate, natural,
    /// magnify).
    #[arg(long, value_delimiter = ',')]
    pub scenes: Option<Vec<String>>,
    /// Comma-separated filters to run (default: all).
    #[arg(long, value_delimiter = ',', value_parser = parse::filter)]
    pub filters: Option<Vec<FilterKind>>,
    /// Screen size WxH for every scene (default 1024x768 for figure5 and magnify, 768x576 for
    /// the others; 256x192 with --quick).
    #[arg(long, value_parser = parse::size)]
    pub size: Option<(u32, u32)>,
    /// The most timed renders per filter (fewer once they take half a second); the median is
    /// reported.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub repeats: u32,
    /// A small, fast variant (for tests): 256x192 screens, one timed render.
    #[arg(long)]
    pub quick: bool,
    /// A texture of the user's for every scene.
    #[command(flatten)]
    pub texture: TextureArgs,
    /// Where references are cached (default: OUT/cache).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Do not read or write the reference cache.
    #[arg(long, conflicts_with = "cache")]
    pub no_cache: bool,
    /// Reference samples per texel along each axis of a footprint.
    #[arg(long, default_value_t = ReferenceOptions::default().samples_per_texel)]
    pub samples_per_texel: f64,
}

/// Run `texmap compare`.
pub fn run(args: &Args) -> Result<()> {
    let started = Instant::now();
    let names: Vec<String> =
        args.scenes.clone().unwrap_or_else(|| scene::NAMES.iter().map(|s| s.to_string()).collect());
    let reference =
        ReferenceOptions { samples_per_texel: args.samples_per_texel, ..ReferenceOptions::default() };
    reference.validate()?;
    // Build every scene first: an unknown name or an unreadable texture fails before any work.
    let scenes = names
        .iter()
        .map(|name| args.texture.scene(name, args.size.unwrap_or(scene::default_size(name, args.quick))))
        .collect::<Result<Vec<_>>>()?;
    let options = Options {
        filters: args.filters.clone().unwrap_or_else(|| FilterKind::all().collect()),
        repeats: if args.quick { 1 } else { args.repeats as usize },
        reference,
        cache: if args.no_cache {
            None
        } else {
            Some(args.cache.clone().unwrap_or_else(|| args.out.join("cache")))
        },
        ..Options::default()
    };

    // One unit per reference row and per filter run.
    let per_scene: Vec<u64> =
        scenes.iter().map(|s| u64::from(s.height) + options.filters.len() as u64).collect();
    let bar = ProgressBar::new(per_scene.iter().sum());
    bar.set_style(
        ProgressStyle::with_template("compare {bar:30} {percent:>3}% {elapsed_precise} {msg}")
            .expect("valid template"),
    );
    let mut runs = Vec::with_capacity(scenes.len());
    let mut done = 0u64;
    for (k, scene) in scenes.iter().enumerate() {
        bar.set_message(format!("{}: reference", scene.name));
        let height = u64::from(scene.height);
        let run = compare::run_scene(scene, &options, &|step| match step {
            Step::ReferenceRows { rows } => bar.inc(u64::from(rows)),
            Step::Filter { kind, index, .. } => {
                bar.set_position(done + height + index as u64);
                bar.set_message(format!("{}: {kind}", scene.name));
            }
        })?;
        done += per_scene[k];
        bar.set_position(done);
        runs.push(run);
    }
    bar.finish_and_clear();

    // Write everything once all of it is computed.
    std::fs::create_dir_all(&args.out).with_context(|| format!("--out {}", args.out.display()))?;
    let png = WriteOptions { channels: 3, depth: Some(SampleDepth::U8), encoding: ColorEncoding::Srgb };
    let mut written = Vec::new();
    for run in &runs {
        let path = args.out.join(format!("{}.png", run.scene.name));
        write_png(&path, &sheet::scene_sheet(run)?, &png)?;
        written.push(path);
    }
    let plot_path = args.out.join("quality_vs_cost.png");
    write_png(&plot_path, &sheet::quality_vs_cost(&runs)?, &png)?;
    let info = summary::RunInfo {
        threads: rayon::current_num_threads(),
        seconds: started.elapsed().as_secs_f64(),
        quick: args.quick,
    };
    let md = summary::markdown(&runs, &info);
    let md_path = args.out.join("report.md");
    write_text(&md_path, &md)?;
    let json_path = args.out.join("report.json");
    write_text(&json_path, &summary::json(&runs, &info))?;
    print!("{md}");
    println!(
        "\nwrote {}, {}, {} and {}",
        written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
        plot_path.display(),
        md_path.display(),
        json_path.display()
    );
    Ok(())
}

fn write_png(path: &Path, image: &Image, options: &WriteOptions) -> Result<()> {
    io::write_image(path, image, options).with_context(|| format!("writing {}", path.display()))
}

/// Write `text` to `path` through a temporary file, so a failure leaves no half-written file.
fn write_text(path: &Path, text: &str) -> Result<()> {
    let temporary = path.with_extension("tmp");
    std::fs::write(&temporary, text).with_context(|| format!("writing {}", temporary.display()))?;
    std::fs::rename(&temporary, path).with_context(|| format!("writing {}", path.display()))
}
