//! `texmap compare`: the main job — the survey's figure 5 rendered with every filter.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressStyle};

use texmap::compare::{self, Options};
use texmap::filter::FilterKind;
use texmap::io::{self, ColorEncoding, SampleDepth, WriteOptions};
use texmap::scene;

use crate::parse;

/// Arguments of `texmap compare`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Directory for the sheet (figure5.png), the table (report.md) and the scene's geometry
    /// (scene.json); created if missing.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Screen size WxH (default 1024x768; 256x192 with --quick).
    #[arg(long, value_parser = parse::size)]
    pub size: Option<(u32, u32)>,
    /// Comma-separated filters to run (default: all).
    #[arg(long, value_delimiter = ',', value_parser = parse::filter)]
    pub filters: Option<Vec<FilterKind>>,
    /// Timed renders per filter; the median is reported.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub repeats: u32,
    /// A small, fast variant (for tests): 256x192, one timed render.
    #[arg(long)]
    pub quick: bool,
}

/// Run `texmap compare`.
pub fn run(args: &Args) -> Result<()> {
    let (width, height) = args.size.unwrap_or(if args.quick { (256, 192) } else { (1024, 768) });
    let scene = scene::figure5(width, height)?;
    let filters = args.filters.clone().unwrap_or_else(|| FilterKind::all().collect());
    let options = Options { filters, repeats: if args.quick { 1 } else { args.repeats as usize } };

    let bar = ProgressBar::new(options.filters.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("compare {bar:30} {pos}/{len} {msg}").expect("valid template"),
    );
    let runs = compare::run(&scene, &options, &|kind| {
        bar.set_message(kind.to_string());
        bar.inc(1);
    })?;
    bar.finish_and_clear();

    let sheet = compare::sheet(&runs)?;
    let table = compare::table_markdown(&scene, &runs);
    std::fs::create_dir_all(&args.out).with_context(|| format!("--out {}", args.out.display()))?;
    let sheet_path = args.out.join(format!("{}.png", scene.name));
    let sheet_options =
        WriteOptions { channels: 3, depth: Some(SampleDepth::U8), encoding: ColorEncoding::Srgb };
    io::write_image(&sheet_path, &sheet, &sheet_options)?;
    let report_path = args.out.join("report.md");
    std::fs::write(&report_path, &table).with_context(|| format!("{}", report_path.display()))?;
    // The scene's geometry, so peer benchmarks can render exactly the same view.
    let scene_path = args.out.join("scene.json");
    let rows = scene.mapping.rows().map(|r| format!("[{:?}, {:?}, {:?}]", r[0], r[1], r[2])).join(", ");
    let json = format!(
        "{{\"name\": \"{}\", \"width\": {}, \"height\": {}, \"texture_width\": {}, \"texture_height\": {}, \"wrap\": \"{}\", \"texture_from_screen\": [{rows}], \"convention\": \"pixel centres at +0.5\"}}\n",
        scene.name,
        scene.width,
        scene.height,
        scene.texture.width(),
        scene.texture.height(),
        scene.texture.wrap(),
    );
    std::fs::write(&scene_path, json).with_context(|| format!("{}", scene_path.display()))?;
    print!("{table}");
    println!("\nwrote {}, {} and {}", sheet_path.display(), report_path.display(), scene_path.display());
    Ok(())
}
