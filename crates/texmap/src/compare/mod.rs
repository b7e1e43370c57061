//! The survey's comparison, measured: every registered filter on every scene, scored against
//! the ground truth ([`crate::reference`]) for quality and counted by the probe for cost.
//!
//! The survey closes by asking for "quantifying texture filter quality and collecting
//! theoretical and practical comparisons of various methods"; its figure 5 and prefiltering
//! table compare by eye and by counting. [`run_scene`] measures, per filter:
//! - quality against the reference: PSNR against both the box and the Gaussian reference, and
//!   SSIM, FLIP and the spectral aliasing/blur split against the Gaussian one, over the whole
//!   image and over its distant top half ([`crate::metrics`] defines each);
//! - cost: texel reads and multiplies per pixel (mean and max, from one counted render), the
//!   memory of what the filter reads relative to the texture, build time, and the median time
//!   of uncounted renders with the threads they used.
//!
//! `texmap compare` is a thin layer over [`run_scene`], [`summary`] and [`sheet`]; a filter
//! appears here as soon as it is in [`crate::filter::REGISTRY`].

pub mod sheet;
pub mod summary;

use std::path::PathBuf;
use std::time::Instant;

use crate::error::Result;
use crate::filter::FilterKind;
use crate::metrics::{self, Quality, Region, Spectral};
use crate::probe::CountingProbe;
use crate::reference::{cache, ReferenceOptions, References};
use crate::scan::{self, Target};
use crate::scene::Scene;
use crate::texture::Image;

/// Quality of one render against the references.
#[derive(Clone, Debug)]
pub struct Scores {
    /// PSNR (dB) against the box reference, whole image.
    pub psnr_box: f64,
    /// PSNR (dB) against the box reference, distant top half.
    pub psnr_box_far: f64,
    /// Against the Gaussian reference, whole image.
    pub whole: Quality,
    /// Against the Gaussian reference, distant top half.
    pub far: Quality,
    /// Aliasing and blur against the Gaussian reference, whole image.
    pub spectral: Spectral,
    /// Aliasing and blur against the Gaussian reference, distant top half (where the filters
    /// differ most: the report's main figures).
    pub spectral_far: Spectral,
}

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
    /// Timed renders taken.
    pub renders: usize,
    /// The work counted in one extra, counted render.
    pub probe: CountingProbe,
    /// Memory of what the filter reads, relative to the texture alone (the survey's MEMORY).
    pub memory_ratio: f64,
    /// Worker threads the renders used.
    pub threads: usize,
    /// Quality against the references.
    pub scores: Scores,
}

impl FilterRun {
    /// Destination megapixels per second of the median render.
    pub fn megapixels_per_second(&self) -> f64 {
        let pixels = f64::from(self.image.width()) * f64::from(self.image.height());
        pixels / self.render_seconds.max(1e-12) / 1e6
    }
}

/// Every filter on one scene, with its references.
#[derive(Clone, Debug)]
pub struct SceneRun {
    /// The scene.
    pub scene: Scene,
    /// Its references.
    pub references: References,
    /// Whether the references came from the cache.
    pub reference_cached: bool,
    /// Seconds spent on the references (sampling or loading).
    pub reference_seconds: f64,
    /// One run per filter, in the order asked for.
    pub runs: Vec<FilterRun>,
}

/// How to run the comparison.
#[derive(Clone, Debug)]
pub struct Options {
    /// The filters to run, in order.
    pub filters: Vec<FilterKind>,
    /// The most timed renders per filter; the median is reported (at least 1).
    pub repeats: usize,
    /// Timed renders stop early once they have taken this many seconds in all (after the
    /// first), so slow direct methods do not dominate the run.
    pub time_budget_seconds: f64,
    /// How densely the references are sampled.
    pub reference: ReferenceOptions,
    /// Where references are cached (`None`: not cached).
    pub cache: Option<PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            filters: FilterKind::all().collect(),
            repeats: 3,
            time_budget_seconds: 0.5,
            reference: ReferenceOptions::default(),
            cache: None,
        }
    }
}

/// What [`run_scene`] is doing, for progress reports.
#[derive(Clone, Copy, Debug)]
pub enum Step {
    /// `rows` more rows of the reference sampled.
    ReferenceRows {
        /// Rows just finished.
        rows: u32,
    },
    /// Filter `index` of `count` starts.
    Filter {
        /// The filter.
        kind: FilterKind,
        /// Its place in the run, from 0.
        index: usize,
        /// Filters in the run.
        count: usize,
    },
}

/// Run every filter of `options` on `scene` and score it (see the module docs). `on_step` is
/// told what starts (from worker threads too, for reference rows).
///
/// # Errors
/// Whatever building a filter, warping, sampling the references or writing the cache reports.
pub fn run_scene(scene: &Scene, options: &Options, on_step: &(dyn Fn(Step) + Sync)) -> Result<SceneRun> {
    options.reference.validate()?;
    let start = Instant::now();
    let (references, reference_cached) =
        cache::cached(scene, &options.reference, options.cache.as_deref(), &|rows| {
            on_step(Step::ReferenceRows { rows })
        })?;
    let reference_seconds = start.elapsed().as_secs_f64();
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let texture_bytes = scene.texture.image().memory_bytes() as f64;
    let count = options.filters.len();
    let runs = options
        .filters
        .iter()
        .enumerate()
        .map(|(index, &kind)| {
            on_step(Step::Filter { kind, index, count });
            let start = Instant::now();
            let filter = kind.build(&scene.texture)?;
            let build_seconds = start.elapsed().as_secs_f64();
            let (image, probe) = scan::warp_counted(&filter, &scene.mapping, &target)?;
            let mut times = Vec::with_capacity(options.repeats.max(1));
            while times.len() < options.repeats.max(1) {
                let start = Instant::now();
                let timed = scan::warp(&filter, &scene.mapping, &target)?;
                times.push(start.elapsed().as_secs_f64());
                debug_assert_eq!(timed, image, "a counted and an uncounted render must agree");
                if times.iter().sum::<f64>() >= options.time_budget_seconds {
                    break;
                }
            }
            times.sort_by(f64::total_cmp);
            let scores = score(&image, &references)?;
            Ok(FilterRun {
                kind,
                build_seconds,
                render_seconds: times[times.len() / 2],
                renders: times.len(),
                probe,
                memory_ratio: filter.structure_bytes() as f64 / texture_bytes,
                threads: rayon::current_num_threads(),
                scores,
                image,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(SceneRun { scene: scene.clone(), references, reference_cached, reference_seconds, runs })
}

/// Score `image` against both references.
///
/// # Errors
/// When the sizes differ.
pub fn score(image: &Image, references: &References) -> Result<Scores> {
    let (whole, far) = (Region::whole(image), Region::top_half(image));
    let gaussian = &references.gaussian;
    // One FLIP run and one SSIM map serve both regions.
    let [whole_quality, far_quality]: [Quality; 2] =
        metrics::quality_regions(image, gaussian, &[whole, far])?.try_into().expect("one quality per region");
    Ok(Scores {
        psnr_box: metrics::psnr(image, &references.box_filter, whole)?,
        psnr_box_far: metrics::psnr(image, &references.box_filter, far)?,
        whole: whole_quality,
        far: far_quality,
        spectral: metrics::spectral(image, gaussian, whole)?,
        spectral_far: metrics::spectral(image, gaussian, far)?,
    })
}
