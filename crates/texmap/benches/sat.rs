//! Benchmarks of the summed-area-table filters (`sat`, `sat-bilinear`, `glassner`) on the
//! survey's figure-5 view (2048² checkerboard warped to 1024×768 in perspective, as
//! `benches/warp.rs` does for `point` and `bilinear`), with `bilinear` as the baseline measured
//! in the same run, and of building the tables for that texture.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use texmap::filter::{
    Bilinear, Filter, Glassner, GlassnerOptions, Sat, SatBilinear, SatBilinearOptions, SatOptions,
};
use texmap::prefilter::{no_progress, SummedAreaTable, SummedSquaresTable};
use texmap::probe::NoProbe;
use texmap::scan::{self, Target};
use texmap::scene::{self, Scene};

fn warp_with<F: Filter>(
    c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    filter: &F,
    scene: &Scene,
) {
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    c.bench_function(name, |b| {
        b.iter(|| scan::scan::<_, _, NoProbe>(filter, &scene.mapping, &target).expect("warp"));
    });
}

fn lookups(c: &mut Criterion) {
    let scene = scene::figure5(1024, 768).expect("built-in scene");
    let mut group = c.benchmark_group("figure5_1024x768");
    group.throughput(Throughput::Elements(u64::from(scene.width * scene.height)));
    group.sample_size(20);
    let texture = &scene.texture;
    warp_with(&mut group, "bilinear", &Bilinear::new(texture), &scene);
    warp_with(&mut group, "sat", &Sat::new(texture, &SatOptions::default()).expect("builds"), &scene);
    let bilinear = SatBilinearOptions::default();
    warp_with(&mut group, "sat-bilinear", &SatBilinear::new(texture, &bilinear).expect("builds"), &scene);
    let glassner = GlassnerOptions::default();
    warp_with(&mut group, "glassner", &Glassner::new(texture, &glassner).expect("builds"), &scene);
    group.finish();
}

fn builds(c: &mut Criterion) {
    let scene = scene::figure5(64, 48).expect("built-in scene");
    let texture = &scene.texture;
    let mut group = c.benchmark_group("build_2048x2048");
    group.throughput(Throughput::Elements(u64::from(texture.width() * texture.height())));
    group.sample_size(10);
    group.bench_function("summed-area-table", |b| {
        b.iter(|| SummedAreaTable::build(texture, no_progress()).expect("builds"));
    });
    group.bench_function("summed-squares-table", |b| {
        b.iter(|| SummedSquaresTable::build(texture, no_progress()).expect("builds"));
    });
    group.finish();
}

criterion_group!(benches, lookups, builds);
criterion_main!(benches);
