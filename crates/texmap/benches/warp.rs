//! Benchmark: the `bilinear` (and `point`) warp of a 2048² texture to 1024×768 in perspective
//! (the survey's figure-5 view).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use texmap::filter::FilterKind;
use texmap::scan::{self, Target};
use texmap::scene;

fn perspective_warp(c: &mut Criterion) {
    let scene = scene::figure5(1024, 768).expect("built-in scene");
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let mut group = c.benchmark_group("figure5_1024x768");
    group.throughput(Throughput::Elements(u64::from(scene.width * scene.height)));
    group.sample_size(20);
    for kind in [FilterKind::Point, FilterKind::Bilinear] {
        let filter = kind.build(&scene.texture).expect("filter builds");
        group.bench_function(kind.name(), |b| {
            b.iter(|| scan::warp(&filter, &scene.mapping, &target).expect("warp"));
        });
    }
    group.finish();
}

criterion_group!(benches, perspective_warp);
criterion_main!(benches);
