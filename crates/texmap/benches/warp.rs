//! Benchmarks of every registered filter on the survey's figure-5 view (a 2048² checkerboard
//! warped to 1024×768 in perspective): destination pixels per second, `bilinear` among them as
//! the baseline of the same run.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use texmap::filter::FilterKind;
use texmap::scan::{self, Target};
use texmap::scene;

fn perspective_warp(c: &mut Criterion) {
    let scene = scene::figure5(1024, 768).expect("built-in scene");
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let mut group = c.benchmark_group("figure5_1024x768");
    group.throughput(Throughput::Elements(u64::from(scene.width * scene.height)));
    group.sample_size(10);
    for kind in FilterKind::all() {
        let filter = kind.build(&scene.texture).expect("filter builds");
        group.bench_function(kind.name(), |b| {
            b.iter(|| scan::warp(&filter, &scene.mapping, &target).expect("warp"));
        });
    }
    group.finish();
}

criterion_group!(benches, perspective_warp);
criterion_main!(benches);
