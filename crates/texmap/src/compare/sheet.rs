//! The comparison's pictures: one sheet per scene (the survey's figure 5 reproduced, with
//! error heat maps) and the quality-versus-cost plot.

use glam::Vec4;

use crate::compare::{summary, FilterRun, SceneRun};
use crate::error::Result;
use crate::metrics;
use crate::report;
use crate::texture::Image;

/// Tiles narrower than this are enlarged (by pixel replication, an integer factor) so the
/// labels fit and small `--quick` crops stay visible: 21 characters of the sheet's text.
pub const MIN_TILE_WIDTH: u32 = 21 * 16;

/// `image` enlarged `k`× by pixel replication.
fn enlarge(image: &Image, k: u32) -> Result<Image> {
    if k <= 1 {
        return Ok(image.clone());
    }
    Image::from_fn(image.width() * k, image.height() * k, |i, j| image.get(i / k, j / k))
}

/// The error (per-pixel RMS over R, G, B, linear light) that the heat maps show at full scale.
pub const HEAT_MAX: f32 = 0.25;

/// `image` cut to `[x0, y0, x1, y1)` (clipped to the image).
pub fn crop(image: &Image, [x0, y0, x1, y1]: [u32; 4]) -> Result<Image> {
    let (x1, y1) = (x1.min(image.width()), y1.min(image.height()));
    let (x0, y0) = (x0.min(x1.saturating_sub(1)), y0.min(y1.saturating_sub(1)));
    Image::from_fn(x1 - x0, y1 - y0, |i, j| image.get(x0 + i, y0 + j))
}

/// Values of a row-major `width`-wide map cut to `[x0, y0, x1, y1)`.
fn crop_values(values: &[f32], width: u32, [x0, y0, x1, y1]: [u32; 4]) -> Vec<f32> {
    (y0..y1).flat_map(|j| (x0..x1).map(move |i| values[(j * width + i) as usize])).collect()
}

/// Scene `run`'s sheet: the Gaussian reference and every filter over the scene's crop (the
/// distant part of the perspective scenes), each filter beside the heat map of its error
/// against the reference (0 to [`HEAT_MAX`]), labelled with its PSNR.
///
/// # Errors
/// When the sheet would exceed texmap's image size limits.
pub fn scene_sheet(run: &SceneRun) -> Result<Image> {
    let scene = &run.scene;
    let c = scene.crop;
    let reference = crop(&run.references.gaussian, c)?;
    let (w, h) = (reference.width(), reference.height());
    // The scale: a ramp from 0 to HEAT_MAX across the tile.
    let ramp: Vec<f32> =
        (0..h).flat_map(|_| (0..w).map(move |i| HEAT_MAX * i as f32 / (w.max(2) - 1) as f32)).collect();
    let mut tiles: Vec<(String, Image)> = vec![
        ("reference (gaussian)".to_string(), reference),
        (format!("error 0 to {HEAT_MAX}"), report::heat_map(&ramp, w, h, HEAT_MAX)?),
    ];
    for r in &run.runs {
        let error = metrics::error_map(&r.image, &run.references.gaussian)?;
        let heat = report::heat_map(&crop_values(&error, scene.width, c), w, h, HEAT_MAX)?;
        tiles.push((label(r), crop(&r.image, c)?));
        tiles.push((format!("{} error", r.kind), heat));
    }
    let k = MIN_TILE_WIDTH.div_ceil(w.max(1));
    let tiles = tiles.into_iter().map(|(l, t)| Ok((l, enlarge(&t, k)?))).collect::<Result<Vec<_>>>()?;
    let refs: Vec<(String, &Image)> = tiles.iter().map(|(l, t)| (l.clone(), t)).collect();
    report::contact_sheet(&refs, 4)
}

/// A tile's label: the filter and its PSNR against the Gaussian reference.
fn label(r: &FilterRun) -> String {
    format!("{} {:.1} dB", r.kind, r.scores.whole.psnr_db)
}

/// Mean of `f` over the scenes' runs of each filter, in the first scene's order.
fn per_filter(scenes: &[SceneRun], f: impl Fn(&FilterRun) -> f64) -> Vec<(String, f64)> {
    summary::filters(scenes)
        .into_iter()
        .map(|kind| (kind.to_string(), summary::mean_over_scenes(scenes, kind, &f)))
        .collect()
}

/// The quality-versus-cost plot: PSNR against the Gaussian reference (mean over the scenes)
/// against texel reads per pixel and against render time (means over the scenes), one point
/// per filter, log-scaled cost axes, two panels side by side.
///
/// # Errors
/// When the plot cannot be drawn at its size.
pub fn quality_vs_cost(scenes: &[SceneRun]) -> Result<Image> {
    let psnr = per_filter(scenes, |r| r.scores.whole.psnr_db);
    let reads = per_filter(scenes, |r| r.probe.mean_texel_reads());
    let ms = per_filter(scenes, |r| r.render_seconds * 1e3);
    let panel = |title: &str, x_label: &str, cost: &[(String, f64)]| -> Result<Image> {
        let mut plot =
            report::Plot::new(title, x_label, "PSNR dB (gaussian reference, mean over scenes)").with_log_x();
        for ((name, x), (_, y)) in cost.iter().zip(&psnr) {
            plot.point(*x, *y, name.as_str());
        }
        plot.draw(900, 640)
    };
    let left = panel("quality vs texel reads", "texel reads per pixel (mean over scenes)", &reads)?;
    let right = panel("quality vs time", "render ms (mean over scenes)", &ms)?;
    let mut out = Image::new(left.width() + right.width(), left.height().max(right.height()), Vec4::ONE)?;
    report::blit(&mut out, &left, 0, 0);
    report::blit(&mut out, &right, left.width(), 0);
    Ok(out)
}
