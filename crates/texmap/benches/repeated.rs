//! Benchmarks for repeated integration: `repeated-2` and `repeated-3` lookups on the figure-5
//! view (a 2048² checkerboard warped to 1024×768 in perspective, as `benches/warp.rs`), and the
//! table build for that 2048² texture.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use texmap::filter::{Repeated, RepeatedOptions};
use texmap::prefilter::{no_progress, RepeatedIntegral};
use texmap::probe::NoProbe;
use texmap::scan::{self, Target};
use texmap::scene;

fn lookups(c: &mut Criterion) {
    let scene = scene::figure5(1024, 768).expect("built-in scene");
    let target = Target::new(scene.width, scene.height).with_border(scene.texture.wrap().border);
    let mut group = c.benchmark_group("figure5_1024x768");
    group.throughput(Throughput::Elements(u64::from(scene.width * scene.height)));
    group.sample_size(10);
    for order in [2, 3] {
        let filter = Repeated::new(&scene.texture, order, &RepeatedOptions::default()).expect("table builds");
        group.bench_function(format!("repeated-{order}"), |b| {
            b.iter(|| scan::scan::<_, _, NoProbe>(&filter, &scene.mapping, &target).expect("warp"));
        });
    }
    group.finish();
}

fn build(c: &mut Criterion) {
    let scene = scene::figure5(16, 16).expect("built-in scene");
    let mut group = c.benchmark_group("repeated_build_2048x2048");
    group.throughput(Throughput::Elements(u64::from(scene.texture.width() * scene.texture.height())));
    group.sample_size(10);
    for order in [2, 3] {
        group.bench_function(format!("order-{order}"), |b| {
            b.iter(|| RepeatedIntegral::build(&scene.texture, order, no_progress()).expect("table builds"));
        });
    }
    group.finish();
}

criterion_group!(benches, lookups, build);
criterion_main!(benches);
