//! Benchmarks of the pyramid filters (`mip-point`, `mip-bilinear`, `trilinear`, `ripmap`) on
//! the survey's figure-5 view (2048² checkerboard warped to 1024×768 in perspective, as
//! `benches/warp.rs` does for `point` and `bilinear`), and of building the pyramid and the
//! rip-map for that texture.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use texmap::filter::{
    Bilinear, Filter, MipBilinear, MipPoint, NearestLevelOptions, RipMapFilter, RipMapFilterOptions,
    Trilinear, TrilinearOptions,
};
use texmap::prefilter::{no_progress, Pyramid, PyramidKernel, PyramidOptions, RipMap};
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
    let nearest = NearestLevelOptions::default();
    warp_with(&mut group, "mip-point", &MipPoint::new(texture, &nearest).expect("builds"), &scene);
    warp_with(&mut group, "mip-bilinear", &MipBilinear::new(texture, &nearest).expect("builds"), &scene);
    warp_with(
        &mut group,
        "trilinear",
        &Trilinear::new(texture, &TrilinearOptions::default()).expect("builds"),
        &scene,
    );
    let rip = RipMapFilterOptions::default();
    warp_with(&mut group, "ripmap", &RipMapFilter::new(texture, &rip).expect("builds"), &scene);
    group.finish();
}

fn builds(c: &mut Criterion) {
    let scene = scene::figure5(64, 48).expect("built-in scene");
    let texture = &scene.texture;
    let mut group = c.benchmark_group("build_2048x2048");
    group.throughput(Throughput::Elements(u64::from(texture.width() * texture.height())));
    group.sample_size(10);
    for kernel in PyramidKernel::ALL {
        let options = PyramidOptions { kernel };
        group.bench_function(format!("pyramid-{kernel}"), |b| {
            b.iter(|| Pyramid::build(texture, &options, no_progress()).expect("builds"));
        });
    }
    group.bench_function("ripmap-box", |b| {
        b.iter(|| RipMap::build(texture, &PyramidOptions::default(), no_progress()).expect("builds"));
    });
    group.finish();
}

criterion_group!(benches, lookups, builds);
criterion_main!(benches);
