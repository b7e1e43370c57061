//! The survey's comparison, run: every registered filter on a scene, with its time and the
//! texel reads and multiplies the probe counted.
//!
//! `texmap compare` is a thin layer over [`run`], [`sheet`] and [`table_markdown`]; a filter
//! appears here as soon as it is in [`crate::filter::REGISTRY`].

use std::time::Instant;

use crate::error::Result;
use crate::filter::FilterKind;
use crate::probe::CountingProbe;
use crate::report;
use crate::scan::{self, Target};
use crate::scene::Scene;
use crate::texture::Image;

/// One filter's result on a scene.
#[derive(Clone, Debug)]
pub struct FilterRun {
    /// The filter.
    pub kind: FilterKind,
    /// The rendered image (premultiplied linear RGBA).
    pub image: Image,
    /// Seconds to build the filter (its prefiltered structures).
    pub build_seconds: f64,
    /// Median seconds of the timed renders (uncounted).
    pub render_seconds: f64,
    /// The work counted in one extra, counted render.
    pub probe: CountingProbe,
    /// Memory of what the filter reads, relative to the texture alone (the survey's MEMORY).
    pub memory_ratio: f64,
    /// Worker threads the renders used.
    pub threads: usize,
}

impl FilterRun {
    /// Destination megapixels per second of the median render.
    pub fn megapixels_per_second(&self) -> f64 {
        let pixels = f64::from(self.image.width()) * f64::from(self.image.height());
        pixels / self.render_seconds.max(1e-12) / 1e6
    }
}

/// How to run the comparison.
#[derive(Clone, Debug)]
pub struct Options {
    /// The filters to run, in order.
    pub filters: Vec<FilterKind>,
    /// Timed renders per filter; the median is reported (at least 1).
    pub repeats: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self { filters: FilterKind::all().collect(), repeats: 3 }
    }
}

/// Render `scene` with each filter: a counted render for the work and `repeats` timed ones.
/// `on_filter` is told which filter starts (for progress reports).
///
/// # Errors
/// Whatever building a filter or warping reports.
pub fn run(scene: &Scene, options: &Options, on_filter: &dyn Fn(FilterKind)) -> Result<Vec<FilterRun>> {
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let texture_bytes = scene.texture.image().memory_bytes() as f64;
    options
        .filters
        .iter()
        .map(|&kind| {
            on_filter(kind);
            let start = Instant::now();
            let filter = kind.build(&scene.texture)?;
            let build_seconds = start.elapsed().as_secs_f64();
            let (image, probe) = scan::warp_counted(&filter, &scene.mapping, &target)?;
            let mut times = Vec::with_capacity(options.repeats.max(1));
            for _ in 0..options.repeats.max(1) {
                let start = Instant::now();
                let timed = scan::warp(&filter, &scene.mapping, &target)?;
                times.push(start.elapsed().as_secs_f64());
                debug_assert_eq!(timed, image, "a counted and an uncounted render must agree");
            }
            times.sort_by(f64::total_cmp);
            Ok(FilterRun {
                kind,
                image,
                build_seconds,
                render_seconds: times[times.len() / 2],
                probe,
                memory_ratio: filter.structure_bytes() as f64 / texture_bytes,
                threads: rayon::current_num_threads(),
            })
        })
        .collect()
}

/// The labelled side-by-side sheet of every run, two per row.
///
/// # Errors
/// When the sheet would exceed texmap's image size limits.
pub fn sheet(runs: &[FilterRun]) -> Result<Image> {
    let tiles: Vec<(String, &Image)> = runs.iter().map(|r| (r.kind.to_string(), &r.image)).collect();
    report::contact_sheet(&tiles, 2)
}

/// The results as a Markdown table: filter, time, throughput, texel reads and multiplies per
/// pixel (mean and max), memory.
pub fn table_markdown(scene: &Scene, runs: &[FilterRun]) -> String {
    let mut out = format!(
        "# texmap compare: {}\n\n{}; texture {}×{}, screen {}×{}, {} thread(s).\n\n",
        scene.name,
        scene.description,
        scene.texture.width(),
        scene.texture.height(),
        scene.width,
        scene.height,
        runs.first().map_or(rayon::current_num_threads(), |r| r.threads),
    );
    out.push_str(
        "| filter | render ms | Mpix/s | texel reads/px (mean) | reads (max) | multiplies/px (mean) | memory × texture | build ms |\n",
    );
    out.push_str("|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in runs {
        out.push_str(&format!(
            "| {} | {:.1} | {:.1} | {:.2} | {} | {:.2} | {:.2} | {:.1} |\n",
            r.kind,
            r.render_seconds * 1e3,
            r.megapixels_per_second(),
            r.probe.mean_texel_reads(),
            r.probe.max_texel_reads,
            r.probe.mean_multiplies(),
            r.memory_ratio,
            r.build_seconds * 1e3,
        ));
    }
    out.push_str("\nTexel reads and multiplies are per destination pixel that has a pre-image (pixels past the horizon do no lookup).\n");
    out
}
