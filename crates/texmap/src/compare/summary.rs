//! The comparison's tables: `report.md` (Markdown) and `report.json`, with the survey's own
//! prefiltering table set beside texmap's measured reads and memory.

use std::fmt::Write;

use crate::compare::{FilterRun, SceneRun};
use crate::filter::FilterKind;
use crate::reference::{GAUSSIAN_RADIUS, GAUSSIAN_SIGMA};

/// One row of the survey's prefiltering table ("Prefiltering", the table after Williams,
/// Crow and Perlin), with the texmap filters that implement it.
#[derive(Clone, Copy, Debug)]
pub struct SurveyRow {
    /// The survey's REFERENCE column (the method).
    pub method: &'static str,
    /// FILTER: the cross-section.
    pub filter: &'static str,
    /// SHAPE: the 2-D filter shape.
    pub shape: &'static str,
    /// DOF: degrees of freedom of the shape.
    pub dof: &'static str,
    /// TIME: texture pixel accesses and multiplies per screen pixel.
    pub time: &'static str,
    /// MEMORY: relative to the unfiltered texture.
    pub memory: &'static str,
    /// The texmap filters measured for this row.
    pub texmap: &'static [&'static str],
}

/// The survey's table, row by row as printed.
pub const SURVEY_TABLE: [SurveyRow; 8] = [
    SurveyRow {
        method: "point sampling",
        filter: "impulse",
        shape: "point",
        dof: "2",
        time: "1,0",
        memory: "1",
        texmap: &["point"],
    },
    SurveyRow {
        method: "point sampled pyramid",
        filter: "box",
        shape: "square",
        dof: "3",
        time: "1,0",
        memory: "1.33",
        texmap: &["mip-point"],
    },
    SurveyRow {
        method: "trilinear interp. on pyramid",
        filter: "box",
        shape: "square",
        dof: "3",
        time: "8,7",
        memory: "1.33",
        texmap: &["trilinear"],
    },
    SurveyRow {
        method: "4-D pyramid (scaling u and v)",
        filter: "box",
        shape: "rectangle",
        dof: "4",
        time: "16,15",
        memory: "4",
        texmap: &["ripmap"],
    },
    SurveyRow {
        method: "EWA on pyramid",
        filter: "any",
        shape: "ellipse",
        dof: "5",
        time: "unlimited?",
        memory: "1.33",
        texmap: &["ewa-mip"],
    },
    SurveyRow {
        method: "summed area table",
        filter: "box",
        shape: "rectangle",
        dof: "4",
        time: "16,14; or 4,2",
        memory: "2-4",
        texmap: &["sat-bilinear", "sat"],
    },
    SurveyRow {
        method: "repeated integration (order 2)",
        filter: "triangle",
        shape: "rectangle",
        dof: "4",
        time: "36,31; or 9,4",
        memory: "2-6",
        texmap: &["repeated-2"],
    },
    SurveyRow {
        method: "direct convolution",
        filter: "any",
        shape: "any",
        dof: "5+",
        time: "unlimited",
        memory: "1",
        texmap: &["ewa", "feibush", "gangnet", "catmull", "blinn-newell"],
    },
];

/// What the whole run was.
#[derive(Clone, Debug)]
pub struct RunInfo {
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock seconds of the whole comparison.
    pub seconds: f64,
    /// Whether it was the small `--quick` variant.
    pub quick: bool,
}

/// Mean of `f` over the scenes where `kind` ran, skipping non-finite values.
pub(crate) fn mean_over_scenes(scenes: &[SceneRun], kind: FilterKind, f: impl Fn(&FilterRun) -> f64) -> f64 {
    let values: Vec<f64> = scenes
        .iter()
        .filter_map(|s| s.runs.iter().find(|r| r.kind == kind))
        .map(f)
        .filter(|v| v.is_finite())
        .collect();
    if values.is_empty() {
        f64::NAN
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

/// The run of `kind` on scene `name`, if any.
fn find<'a>(scenes: &'a [SceneRun], name: &str, kind: FilterKind) -> Option<&'a FilterRun> {
    scenes.iter().find(|s| s.scene.name == name)?.runs.iter().find(|r| r.kind == kind)
}

/// The filters in the order of the first scene.
pub(crate) fn filters(scenes: &[SceneRun]) -> Vec<FilterKind> {
    scenes.first().map(|s| s.runs.iter().map(|r| r.kind).collect()).unwrap_or_default()
}

fn num(x: f64, digits: usize) -> String {
    if x.is_nan() {
        "–".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "∞" } else { "−∞" }.to_string()
    } else {
        format!("{x:.digits$}")
    }
}

/// `report.md`: the main table (every filter over all scenes), one table per scene, the
/// survey's table beside the measured costs, and the definitions.
pub fn markdown(scenes: &[SceneRun], info: &RunInfo) -> String {
    let mut out = String::new();
    let kinds = filters(scenes);
    let _ = writeln!(out, "# texmap compare: the survey's filters, measured\n");
    let _ = writeln!(
        out,
        "{} scene(s), {} filter(s), {} thread(s){}, {:.0} s in all. Quality is measured against the \
         ground truth of each scene (see *Definitions*); cost by the texel-counting probe.\n",
        scenes.len(),
        kinds.len(),
        info.threads,
        if info.quick { ", quick variant" } else { "" },
        info.seconds
    );

    // --- The main table.
    let _ = writeln!(out, "## Main table\n");
    let _ = writeln!(
        out,
        "PSNR, SSIM and FLIP against the Gaussian reference, averaged over the scenes; aliasing on \
         `zoneplate` and blur on `tilted45`, both over the distant half; cost on `figure5`.\n"
    );
    let _ = writeln!(
        out,
        "| filter | PSNR dB | far PSNR dB | SSIM | FLIP | aliasing (zoneplate) | blur (tilted45) | reads/px | max reads | Mpix/s (figure5) | memory × |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &kind in &kinds {
        let figure5 = find(scenes, "figure5", kind);
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            kind,
            num(mean_over_scenes(scenes, kind, |r| r.scores.whole.psnr_db), 2),
            num(mean_over_scenes(scenes, kind, |r| r.scores.far.psnr_db), 2),
            num(mean_over_scenes(scenes, kind, |r| r.scores.whole.ssim), 4),
            num(mean_over_scenes(scenes, kind, |r| r.scores.whole.flip_mean), 4),
            num(find(scenes, "zoneplate", kind).map_or(f64::NAN, |r| r.scores.spectral_far.aliasing), 4),
            num(find(scenes, "tilted45", kind).map_or(f64::NAN, |r| r.scores.spectral_far.blur), 4),
            num(figure5.map_or(f64::NAN, |r| r.probe.mean_texel_reads()), 1),
            figure5.map_or("–".to_string(), |r| r.probe.max_texel_reads.to_string()),
            num(figure5.map_or(f64::NAN, FilterRun::megapixels_per_second), 1),
            num(figure5.map_or(f64::NAN, |r| r.memory_ratio), 2),
        );
    }

    // --- One table per scene.
    for s in scenes {
        let sc = &s.scene;
        let _ = writeln!(out, "\n## Scene `{}`\n", sc.name);
        let _ = writeln!(
            out,
            "{}; texture {}×{} ({}), screen {}×{}. Reference: {:.0} samples per pixel on average (most {}), {} in {:.1} s.\n",
            sc.description,
            sc.texture.width(),
            sc.texture.height(),
            sc.texture.wrap(),
            sc.width,
            sc.height,
            s.references.samples_mean,
            s.references.samples_max,
            if s.reference_cached { "loaded from the cache" } else { "sampled" },
            s.reference_seconds
        );
        let _ = writeln!(
            out,
            "| filter | PSNR box | PSNR gauss | far PSNR gauss | SSIM | far SSIM | FLIP | FLIP p95 | aliasing | blur | far aliasing | far blur | reads/px | max | mults/px | memory × | build ms | render ms | Mpix/s | renders |"
        );
        let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &s.runs {
            let q = &r.scores;
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.kind,
                num(q.psnr_box, 2),
                num(q.whole.psnr_db, 2),
                num(q.far.psnr_db, 2),
                num(q.whole.ssim, 4),
                num(q.far.ssim, 4),
                num(q.whole.flip_mean, 4),
                num(q.whole.flip_p95, 3),
                num(q.spectral.aliasing, 4),
                num(q.spectral.blur, 4),
                num(q.spectral_far.aliasing, 4),
                num(q.spectral_far.blur, 4),
                num(r.probe.mean_texel_reads(), 2),
                r.probe.max_texel_reads,
                num(r.probe.mean_multiplies(), 2),
                num(r.memory_ratio, 2),
                num(r.build_seconds * 1e3, 1),
                num(r.render_seconds * 1e3, 1),
                num(r.megapixels_per_second(), 1),
                r.renders,
            );
        }
    }

    // --- The survey's table beside the measurements.
    let _ = writeln!(out, "\n## The survey's prefiltering table, measured\n");
    let _ = writeln!(
        out,
        "The survey's columns (TIME: texel accesses, multiplies per screen pixel; MEMORY relative to the \
         texture) beside texmap's measured means on `figure5` (reads, multiplies per pixel, and the memory \
         of the structures each filter reads).\n"
    );
    let _ = writeln!(
        out,
        "| survey method | FILTER | SHAPE | DOF | TIME | MEMORY | texmap filter | reads/px | max reads | mults/px | memory × |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---:|---:|---:|---:|");
    for row in &SURVEY_TABLE {
        for (k, name) in row.texmap.iter().enumerate() {
            let run = name.parse::<FilterKind>().ok().and_then(|kind| find(scenes, "figure5", kind));
            let survey = if k == 0 {
                format!(
                    "{} | {} | {} | {} | {} | {}",
                    row.method, row.filter, row.shape, row.dof, row.time, row.memory
                )
            } else {
                " | | | | | ".to_string()
            };
            let _ = writeln!(
                out,
                "| {survey} | `{name}` | {} | {} | {} | {} |",
                num(run.map_or(f64::NAN, |r| r.probe.mean_texel_reads()), 1),
                run.map_or("–".to_string(), |r| r.probe.max_texel_reads.to_string()),
                num(run.map_or(f64::NAN, |r| r.probe.mean_multiplies()), 1),
                num(run.map_or(f64::NAN, |r| r.memory_ratio), 2),
            );
        }
    }

    // --- Definitions.
    let _ = writeln!(out, "\n## Definitions\n");
    let _ = writeln!(
        out,
        "- **Reference** (ground truth): each pixel's exact pre-image averaged over the continuous texture \
         (bilinear reconstruction of the array at level 0), by stratified supersampling through the exact \
         mapping with the strata set from the footprint (`texmap::reference`). *Box*: the pixel's square. \
         *Gaussian*: σ = {GAUSSIAN_SIGMA} px, truncated to |dx|, |dy| ≤ {GAUSSIAN_RADIUS} px and renormalised.\n\
         - **PSNR** over linear RGB with peak 1; *far* is the top half of the screen (the distant part of the \
         perspective scenes).\n\
         - **SSIM** (Wang et al. 2004): 11×11 Gaussian window σ = 1.5 on sRGB-encoded R, G, B, averaged.\n\
         - **FLIP** (Andersson et al. 2020): mean and 95th percentile of the per-pixel LDR-FLIP error on the \
         sRGB images, 67 pixels per degree.\n\
         - **Aliasing / blur** from the 2-D spectra of the luminance (Hann window): per cell of the spectrum, the \
         least-squares gain g of the reference's content in the test; *blur* is the reference energy lost, \
         Σ max(0, 1 − g)² E_ref / Σ E_ref; *aliasing* is the energy the reference does not have, \
         Σ |T − g R|² / Σ E_ref (includes noise). Both relative to the reference's AC energy, with the \
         gain fitted per band of 1/32 cycle/px and per 22.5° orientation sector (so anisotropic blur shows).\n\
         - **Cost**: texel reads and multiplies per destination pixel with a pre-image, counted by the probe \
         in one extra render; render time is the median of uncounted renders (at most the asked repeats, \
         fewer once they have taken half a second); memory is the bytes of the structures a filter reads over \
         the texture's."
    );
    out
}

/// A JSON number (`null` for non-finite values, which JSON cannot hold).
fn json_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".to_string()
    }
}

/// A JSON string literal.
fn json_str(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// `report.json`: everything in `report.md`, machine-readable. Non-finite numbers (an
/// infinite PSNR of an exact result) are `null`.
pub fn json(scenes: &[SceneRun], info: &RunInfo) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        "{{\n  \"threads\": {},\n  \"seconds\": {},\n  \"quick\": {},\n  \"reference\": {{\"gaussian_sigma_px\": {}, \"gaussian_truncation_px\": {}}},\n  \"scenes\": [",
        info.threads,
        json_num(info.seconds),
        info.quick,
        GAUSSIAN_SIGMA,
        GAUSSIAN_RADIUS
    );
    for (i, s) in scenes.iter().enumerate() {
        let sc = &s.scene;
        let rows = sc
            .mapping
            .rows()
            .map(|r| format!("[{}, {}, {}]", json_num(r[0]), json_num(r[1]), json_num(r[2])));
        let _ = write!(
            out,
            "{}\n    {{\"name\": {}, \"description\": {}, \"width\": {}, \"height\": {}, \"texture_width\": {}, \"texture_height\": {}, \"wrap\": {}, \"texture_from_screen\": [{}], \"convention\": \"pixel centres at +0.5\", \"reference_samples_mean\": {}, \"reference_samples_max\": {}, \"reference_cached\": {}, \"reference_seconds\": {},\n     \"filters\": [",
            if i == 0 { "" } else { "," },
            json_str(sc.name),
            json_str(sc.description),
            sc.width,
            sc.height,
            sc.texture.width(),
            sc.texture.height(),
            json_str(&sc.texture.wrap().to_string()),
            rows.join(", "),
            json_num(s.references.samples_mean),
            s.references.samples_max,
            s.reference_cached,
            json_num(s.reference_seconds),
        );
        for (k, r) in s.runs.iter().enumerate() {
            let q = &r.scores;
            let quality = |q: &crate::metrics::Quality| {
                format!(
                    "{{\"psnr_db\": {}, \"ssim\": {}, \"flip_mean\": {}, \"flip_p95\": {}}}",
                    json_num(q.psnr_db),
                    json_num(q.ssim),
                    json_num(q.flip_mean),
                    json_num(q.flip_p95)
                )
            };
            let _ = write!(
                out,
                "{}\n       {{\"filter\": {}, \"psnr_box_db\": {}, \"psnr_box_far_db\": {}, \"whole\": {}, \"far\": {}, \"aliasing\": {}, \"blur\": {}, \"far_aliasing\": {}, \"far_blur\": {}, \"texel_reads_mean\": {}, \"texel_reads_max\": {}, \"multiplies_mean\": {}, \"multiplies_max\": {}, \"lookups\": {}, \"memory_ratio\": {}, \"build_ms\": {}, \"render_ms\": {}, \"renders\": {}, \"mpix_per_s\": {}, \"threads\": {}}}",
                if k == 0 { "" } else { "," },
                json_str(r.kind.name()),
                json_num(q.psnr_box),
                json_num(q.psnr_box_far),
                quality(&q.whole),
                quality(&q.far),
                json_num(q.spectral.aliasing),
                json_num(q.spectral.blur),
                json_num(q.spectral_far.aliasing),
                json_num(q.spectral_far.blur),
                json_num(r.probe.mean_texel_reads()),
                r.probe.max_texel_reads,
                json_num(r.probe.mean_multiplies()),
                r.probe.max_multiplies,
                r.probe.lookups,
                json_num(r.memory_ratio),
                json_num(r.build_seconds * 1e3),
                json_num(r.render_seconds * 1e3),
                r.renders,
                json_num(r.megapixels_per_second()),
                r.threads,
            );
        }
        let _ = write!(out, "]}}");
    }
    let _ = write!(out, "\n  ],\n  \"survey_table\": [");
    for (i, row) in SURVEY_TABLE.iter().enumerate() {
        let names: Vec<String> = row.texmap.iter().map(|n| json_str(n)).collect();
        let _ = write!(
            out,
            "{}\n    {{\"method\": {}, \"filter\": {}, \"shape\": {}, \"dof\": {}, \"time\": {}, \"memory\": {}, \"texmap\": [{}]}}",
            if i == 0 { "" } else { "," },
            json_str(row.method),
            json_str(row.filter),
            json_str(row.shape),
            json_str(row.dof),
            json_str(row.time),
            json_str(row.memory),
            names.join(", ")
        );
    }
    let _ = writeln!(out, "\n  ]\n}}");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_strings_and_numbers_are_valid() {
        assert_eq!(json_str("a\"b\\c\n\u{1}"), "\"a\\\"b\\\\c\\n\\u0001\"");
        assert_eq!(json_num(f64::INFINITY), "null");
        assert_eq!(json_num(f64::NAN), "null");
        assert_eq!(json_num(1.5), "1.5");
    }

    #[test]
    fn every_survey_row_names_registered_filters() {
        for row in &SURVEY_TABLE {
            for name in row.texmap {
                assert!(name.parse::<FilterKind>().is_ok(), "{name}");
            }
        }
    }
}
