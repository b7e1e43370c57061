//! `texmap compare`'s measurements (issue #5): the metrics separate aliasing from blur the way
//! the survey describes, and the report holds every registered filter.

use texmap::compare::{self, summary, Options};
use texmap::filter::{FilterKind, REGISTRY};
use texmap::scene;

fn quiet(_: compare::Step) {}

fn run(name: &str, filters: &[FilterKind]) -> compare::SceneRun {
    let (w, h) = scene::default_size(name, true);
    let scene = scene::builtin(name, w, h).unwrap();
    let options = Options { filters: filters.to_vec(), repeats: 1, ..Options::default() };
    compare::run_scene(&scene, &options, &quiet).unwrap()
}

fn find(run: &compare::SceneRun, kind: FilterKind) -> &compare::FilterRun {
    run.runs.iter().find(|r| r.kind == kind).unwrap()
}

/// On the zone plate, point sampling turns the rings above the pixel Nyquist limit into false
/// rings (aliasing); EWA on the pyramid removes them.
#[test]
fn point_aliases_more_than_ewa_mip_on_the_zone_plate() {
    let r = run("zoneplate", &[FilterKind::Point, FilterKind::EwaMip]);
    let (point, ewa) = (find(&r, FilterKind::Point), find(&r, FilterKind::EwaMip));
    assert!(
        point.scores.spectral_far.aliasing > 4.0 * ewa.scores.spectral_far.aliasing,
        "aliasing: point {} vs ewa-mip {}",
        point.scores.spectral_far.aliasing,
        ewa.scores.spectral_far.aliasing
    );
    assert!(point.scores.whole.psnr_db < ewa.scores.whole.psnr_db);
}

/// In the survey's 45° case, trilinear's square footprint blurs the elongated ellipses that
/// EWA follows.
#[test]
fn trilinear_blurs_more_than_ewa_mip_in_the_45_degree_case() {
    let r = run("tilted45", &[FilterKind::Trilinear, FilterKind::EwaMip]);
    let (tri, ewa) = (find(&r, FilterKind::Trilinear), find(&r, FilterKind::EwaMip));
    assert!(
        tri.scores.spectral_far.blur > 1.5 * ewa.scores.spectral_far.blur,
        "blur: trilinear {} vs ewa-mip {}",
        tri.scores.spectral_far.blur,
        ewa.scores.spectral_far.blur
    );
    assert!(tri.scores.far.psnr_db < ewa.scores.far.psnr_db);
}

/// Every registered filter appears in the Markdown and JSON reports, with the survey's table,
/// and the sheets and plot draw.
#[test]
fn the_report_holds_every_registered_filter() {
    let (w, h) = (64, 48);
    let scene = scene::builtin("figure5", w, h).unwrap();
    let options = Options { repeats: 1, ..Options::default() };
    let run = compare::run_scene(&scene, &options, &quiet).unwrap();
    let runs = [run];
    let info = summary::RunInfo { threads: 1, seconds: 1.0, quick: true };
    let md = summary::markdown(&runs, &info);
    let json = summary::json(&runs, &info);
    for kind in REGISTRY {
        assert!(md.contains(&format!("| {kind} |")), "{kind} missing from report.md");
        assert!(json.contains(&format!("\"filter\": \"{kind}\"")), "{kind} missing from report.json");
    }
    assert!(md.contains("EWA on pyramid") && md.contains("| `ewa-mip` |"));
    // The JSON is balanced (a cheap structural check; the CLI test parses it with Python).
    assert_eq!(json.matches('{').count(), json.matches('}').count());
    assert_eq!(json.matches('[').count(), json.matches(']').count());
    let sheet = compare::sheet::scene_sheet(&runs[0]).unwrap();
    assert!(sheet.width() > 4 * (scene.crop[2] - scene.crop[0]));
    let plot = compare::sheet::quality_vs_cost(&runs).unwrap();
    assert!(plot.width() > 0 && plot.height() > 0);
}
